"""Sweeps through the real executable (CTest): expansion, resume, failures and conflicts on the
fast cantilever case; two launcher ranks splitting the points; a tiny impact sweep whose two
points share one packing, aggregated into sweep.csv.

usage: sweep_cases.py FIBERDEM_EXE SOURCE_DIR WORK_DIR {resume|ranks|impact}
"""
import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

exe, source, work, part = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[4]
failures = []


def expect(ok, what):
    print(f"{'ok  ' if ok else 'FAIL'} {what}")
    if not ok:
        failures.append(what)


def sweep_file(name, body):
    d = work / name
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    f = d / "sweep.toml"
    f.write_text(f'[sweep]\nbase = "{source / "cases"}/{{base}}"\ndir = "{d / "out"}"\n'
                 .replace("{base}", body[0]) + body[1])
    return f, d / "out"


def sweep(f, *extra, launcher=()):
    r = subprocess.run([*launcher, exe, "sweep", str(f), *extra], capture_output=True, text=True)
    print(r.stderr)
    return r


def table(out):
    with open(out / "sweep.csv", newline="") as fh:
        return {row["point"]: row for row in csv.DictReader(fh)}


CANTILEVER = """
[set]
"run.duration" = 0.01
"run.output_interval" = 1e-3
[[vary]]
"materials.resin.bond_modulus" = [7.9e8, 7.9e9]
[[vary]]
"integrator.method" = ["cvode", "imex"]
"""

if part == "resume":
    f, out = sweep_file("resume", ("cantilever.toml", CANTILEVER))
    r = sweep(f)
    expect(r.returncode == 0, f"first sweep exits 0 (got {r.returncode})")
    rows = table(out)
    expect(len(rows) == 4 and all(x["status"] == "finished" for x in rows.values()),
           "four points finished")
    expect(all(float(x["wall_time_s"]) > 0 for x in rows.values()), "wall times aggregated")
    expect(rows["bond_modulus=7.9e+08_method=cvode"]["integrator.method"] == "cvode",
           "varied values in the table")
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "points").glob("*/summary.json")}
    r = sweep(f)
    expect(r.returncode == 0 and "4 of 4 points done (4 earlier)" in r.stderr,
           "a second invocation skips the finished points")
    expect(stamps == {p.name: p.stat().st_mtime_ns for p in (out / "points").glob("*/summary.json")},
           "finished points are not run again")

    # A point that fails at run time is reported and skipped; the others finish.
    f2, out2 = sweep_file("failing", ("cantilever.toml", CANTILEVER.replace(
        '"integrator.method" = ["cvode", "imex"]',
        '"integrator.method" = ["cvode", "explicit"]\n"integrator.dt" = [1e-6, 1e-4]')))
    r = sweep(f2)
    rows = table(out2)
    expect(r.returncode == 2, f"a sweep with a failed point exits 2 (got {r.returncode})")
    bad = [k for k, x in rows.items() if x["status"] == "failed"]
    expect(sorted(bad) == ["bond_modulus=7.9e+08_method=explicit_dt=0.0001",
                           "bond_modulus=7.9e+09_method=explicit_dt=0.0001"],
           f"the two explicit points with dt = 1e-4 failed ({bad})")
    expect(sum(x["status"] == "finished" for x in rows.values()) == 2, "the other two finished")
    rec = json.loads((out2 / "records" / (bad[0] + ".json")).read_text())
    expect("above the stable step" in rec.get("error", ""), "the record gives the run's error")

    # A point directory made with other settings is never overwritten.
    victim = out / "records" / "bond_modulus=7.9e+08_method=imex.json"
    rec = json.loads(victim.read_text())
    rec["overrides"][0] = "run.duration=0.5"
    victim.write_text(json.dumps(rec))
    before = (out / "points" / "bond_modulus=7.9e+08_method=imex" / "summary.json").read_bytes()
    r = sweep(f)
    expect(r.returncode == 2 and "holds results made with other settings" in r.stderr,
           "a conflicting point is reported")
    expect(before == (out / "points" / "bond_modulus=7.9e+08_method=imex" / "summary.json")
           .read_bytes(), "and left alone")

    # Bad sweep files: exit 1 before anything runs, naming the file, line and key.
    f3, out3 = sweep_file("bad", ("cantilever.toml", '[[vary]]\n"materials.resin.bond_modulus" = [1e6, "x"]\n'))
    r = sweep(f3)
    expect(r.returncode == 1 and "point bond_modulus=x" in r.stderr and not out3.exists(),
           "a value the case reader refuses stops the sweep before it starts")

elif part == "ranks":
    f, out = sweep_file("ranks", ("cantilever.toml", CANTILEVER))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    r = subprocess.run(["mpirun", "-np", "2", exe, "sweep", str(f), "--jobs", "1"],
                       capture_output=True, text=True, env=env)
    print(r.stdout, r.stderr)
    expect(r.returncode == 0, f"mpirun -np 2 exits 0 (got {r.returncode})")
    finished = [line.split("point ")[1].split(" finished")[0]
                for line in (r.stdout + r.stderr).splitlines() if " finished in " in line]
    ranks = {line.split("rank ")[1].split(":")[0] for line in r.stderr.splitlines()
             if " finished in " in line}
    expect(sorted(finished) == sorted(table(out)) and len(finished) == 4,
           f"every point ran exactly once ({finished})")
    expect(ranks == {"0", "1"}, f"both ranks ran points ({ranks})")
    expect(all(x["status"] == "finished" for x in table(out).values()), "the table is complete")

elif part == "impact":
    f, out = sweep_file("impact", ("impact.toml", """
[set]
"packing.count" = 30
"packing.height" = 0.015
"run.duration" = 3e-3
[[vary]]
"impact.ball_speed" = [0.2, 0.4]
"""))
    r = sweep(f)
    expect(r.returncode == 0, f"the impact sweep exits 0 (got {r.returncode})")
    expect(len(list((out / "packings").glob("*/packing.json"))) == 1,
           "the two points share one packing (its inputs do not depend on the ball speed)")
    rows = table(out)
    for name, x in rows.items():
        expect(x["status"] == "finished" and float(x["packing.phi"]) > 0.05, f"{name}: phi")
        shares = sum(float(x[f"energy_split.{k}"]) for k in
                     ("kinetic", "bond_stored", "contact_stored", "contact_dissipated",
                      "bond_dissipated"))
        work = float(x["energy_split.external_work"])
        balance = float(x["final.energy.balance"]) / float(x["energy_split.impact_energy_J"])
        expect(abs(shares - 1.0 - work - balance) < 1e-3,
               f"{name}: the energy shares sum to {shares:.5f} = 1 + the work of gravity "
               f"{work:.5f} + the energy balance {balance:.5f}")
    slow, fast = rows["ball_speed=0.2"], rows["ball_speed=0.4"]
    ratio = float(fast["energy_split.impact_energy_J"]) / float(slow["energy_split.impact_energy_J"])
    expect(abs(ratio - 4.0) < 1e-9, f"twice the ball speed, four times the impact energy ({ratio})")
    expect((out / "sweep_ball_speed.png").exists(), "the plots are made")
elif part == "compare":
    # The comparison's two references (cvode at rtol 1e-7, explicit velocity Verlet) agree, and
    # the default is judged against them, on a small bed where the wave metrics exist: 50 fibers
    # in a container 20 mm wide (a 18 mm ball), about 2 cm high. (In the case's 44 mm container
    # they lie 2 diameters high, and the receiver's arrival came within 0.3 % of the source's,
    # before or after it as the packing fell.)
    f, out = sweep_file("compare", ("impact.toml", """
[set]
"packing.count" = 50
"packing.container_radius" = 0.01
"packing.height" = 0.06
"impact.ball_diameter" = 0.018
"run.duration" = 2.5e-3
[[vary]]
"materials.resin.bond_modulus" = [1e6]
[[vary]]
"integrator.method" = ["explicit", "cvode", "imex"]
"integrator.rtol" = [1e-4, 1e-7, 1e-4]
[compare]
group = "materials.resin.bond_modulus"
reference = { "integrator.method" = "cvode" }
check = { "integrator.method" = "explicit" }
default = { "integrator.method" = "imex" }
"""))
    r = subprocess.run([exe, "compare", str(f)], capture_output=True, text=True)
    print(r.stderr)
    expect(r.returncode == 0, f"fiberdem compare exits 0 (got {r.returncode})")
    rows = {row["setting"]: row for row in csv.DictReader(open(out / "compare.csv"))}
    check_row = next(x for x in rows.values() if x["role"] == "check")
    for label in ("F_S^p", "F_R^p", "t_R", "v_w"):
        err = float(check_row[f"error.{label}"])
        expect(err < 0.02, f"reference and check agree in {label} to {100 * err:.3f} % (< 2 %)")
    default_row = next(x for x in rows.values() if x["role"] == "default")
    expect(float(default_row["error.F_R^p"]) < 0.02,
           f"the default is within 2 % of the reference's F_R^p "
           f"({100 * float(default_row['error.F_R^p']):.3f} %)")
    expect(float(default_row["damping_per_period"]) == 0.0, "imex has no numerical damping")
    ref_row = next(x for x in rows.values() if x["role"] == "reference")
    expect(0 < float(ref_row["damping_per_period"]) < 0.05,
           f"cvode's BDF damping at f_w is small and positive ({ref_row['damping_per_period']})")
    expect("Reference and check" in (out / "compare.md").read_text(), "compare.md is written")
else:
    sys.exit(f"unknown part {part}")

if failures:
    print(f"{len(failures)} check(s) failed", file=sys.stderr)
    sys.exit(1)
