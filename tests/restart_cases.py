"""Checkpoints, restarts and failure paths through the real executable (CTest):

  interrupt  SIGINT during an impact run: exit 130, a checkpoint, the earlier results untouched;
             the restart (on another thread count) reproduces the uninterrupted run's files bit
             for bit (explicit)
  kill       SIGKILL during a run with checkpoints at every sample: the restart from the killed
             run's staging folder reproduces the uninterrupted run bit for bit
  failures   an energy-check failure (exit 2, message, checkpoint, earlier results untouched) and
             its continuation; an output folder that cannot be made (exit 1); a corrupt checkpoint
             (exit 1, file and entry named); a checkpoint of another case (exit 1, key named)
  sweep      SIGINT during a sweep: its running point leaves a checkpoint, and the resumed sweep
             continues that point from it, to the uninterrupted run's files
  dryrun     `run --dry-run`: the resolved case and estimates on stdout, nothing written; a bad
             case exits 1
  diskfull   results on a full file system (a 1 MiB tmpfs): exit 2, a clear message, the earlier
             results untouched (skipped, exit 77, where tmpfs cannot be mounted)

usage: restart_cases.py FIBERDEM_EXE SOURCE_DIR WORK_DIR PART
"""
import filecmp
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

exe, source, work, part = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[4]
work = work / part
shutil.rmtree(work, ignore_errors=True)
work.mkdir(parents=True)
failures = []
IMPACT = source / "cases" / "impact.toml"
# A short explicit impact with VTK frames; 160 samples.
SHORT = ["--set", "run.duration=8e-4", "--set", "integrator.method=explicit",
         "--set", "output.vtk=true"]


def expect(ok, what):
    print(f"{'ok  ' if ok else 'FAIL'} {what}", flush=True)
    if not ok:
        failures.append(what)


def run(*args, env=None, **kw):
    r = subprocess.run([exe, "run", *map(str, args)], capture_output=True, text=True,
                       env=env, **kw)
    print(f"$ fiberdem run {' '.join(map(str, args))}\n-> {r.returncode}\n{r.stderr[-1500:]}")
    return r


def same_files(a, b, names):
    """The first file of `names` (and of vtk/) that differs between folders a and b, or None."""
    for name in names:
        if not filecmp.cmp(a / name, b / name, shallow=False):
            return name
    frames_a = sorted(p.name for p in (a / "vtk").iterdir())
    frames_b = sorted(p.name for p in (b / "vtk").iterdir())
    if frames_a != frames_b:
        return "the vtk/ file list"
    for f in frames_a:
        if not filecmp.cmp(a / "vtk" / f, b / "vtk" / f, shallow=False):
            return "vtk/" + f
    return None


def checkpoint_at(folder, least_frame, process, timeout=120):
    """Waits until folder/checkpoint.json holds frame >= least_frame; its next_frame."""
    end = time.time() + timeout
    while time.time() < end and process.poll() is None:
        try:
            c = json.loads((folder / "checkpoint.json").read_text())
            if c["next_frame"] >= least_frame:
                return c["next_frame"]
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.05)
    return None


RESULT_FILES = ["timeseries.csv", "layers.csv", "chain.csv", "packing.json"]
full = work / "full"
if part in ("interrupt", "kill"):
    r = run(IMPACT, "-q", *SHORT, "--set", f"output.dir={full}")
    expect(r.returncode == 0, "the uninterrupted run exits 0")

if part == "interrupt":
    out = work / "r"
    out.mkdir()
    (out / "earlier.txt").write_text("an earlier good result\n")
    p = subprocess.Popen([exe, "run", IMPACT, "-q", *SHORT, "--set", f"output.dir={out}",
                          "--set", "run.checkpoint_interval=0"],
                         stderr=subprocess.PIPE, text=True)
    frame = checkpoint_at(work / "r.partial", 40, p)
    expect(frame is not None, f"a periodic checkpoint appears during the run (frame {frame})")
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    print(err)
    expect(p.returncode == 130, f"SIGINT: exit 130 (got {p.returncode})")
    expect("interrupted at t =" in err and "--restart" in err,
           "the message says when it stopped and how to continue")
    expect((out / "earlier.txt").exists() and not (out / "timeseries.csv").exists(),
           "the earlier output folder is untouched")
    ck = work / "r.failed" / "checkpoint.json"
    c = json.loads(ck.read_text()) if ck.exists() else {}
    expect(c.get("reason") == "interrupted", "r.failed/checkpoint.json is the interrupted state")
    expect(160 > c.get("next_frame", 0) >= frame, f"it is mid-run (next frame {c.get('next_frame')})")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    r = run(IMPACT, "-q", *SHORT, "--set", f"output.dir={out}", "--restart", ck, env=env)
    expect(r.returncode == 0, "the restart (one thread) exits 0")
    diff = same_files(full, out, RESULT_FILES)
    expect(diff is None, f"the restarted run's files equal the uninterrupted run's ({diff})")
    a = json.loads((full / "summary.json").read_text())
    b = json.loads((out / "summary.json").read_text())
    for key in ("waves", "chain", "energy_split", "final", "layers", "max_energy_balance_over_scale"):
        expect(a[key] == b[key], f"summary.json {key} equal")
    expect(a["solver_statistics"]["steps"] == b["solver_statistics"]["steps"], "same step count")
    expect(not (work / "r.failed").exists(), "a completed restart removes r.failed/")

if part == "kill":
    out = work / "k"
    p = subprocess.Popen([exe, "run", IMPACT, "-q", *SHORT, "--set", f"output.dir={out}",
                          "--set", "run.checkpoint_interval=0"], stderr=subprocess.DEVNULL)
    frame = checkpoint_at(work / "k.partial", 60, p)
    p.kill()
    p.wait()
    expect(frame is not None, f"killed after a checkpoint at frame {frame}")
    ck = work / "k.partial" / "checkpoint.json"
    r = run(IMPACT, "-q", *SHORT, "--set", f"output.dir={out}", "--restart", ck)
    expect(r.returncode == 0, "the restart from the killed run's staging folder exits 0")
    diff = same_files(full, out, RESULT_FILES)
    expect(diff is None, f"its files equal the uninterrupted run's ({diff})")
    expect(not (work / "k.restart").exists() and not (work / "k.partial").exists(),
           "no staging or restart folder is left behind")

if part == "failures":
    cantilever = source / "cases" / "cantilever.toml"
    out = work / "c"
    base = ["--set", "run.duration=0.02", "--set", "run.output_interval=1e-3"]
    r = run(cantilever, "-q", *base, "--set", f"output.dir={out}")
    expect(r.returncode == 0, "a good run exits 0")
    good = (out / "timeseries.csv").read_bytes()
    # An energy-check failure: continue from a checkpoint in which one body was given energy
    # that no ledger knows of (as an unstable step would).
    # (the checkpoint of a finished run of half the duration, continued to the full one).
    r = run(cantilever, "-q", "--set", "run.duration=0.01", "--set", "run.output_interval=1e-3",
            "--set", f"output.dir={work / 'half'}")
    ck = work / "half" / "checkpoint.json"
    c = json.loads(ck.read_text())
    for key in ("state", "output_state"):
        c["integrator"][key][7][7] += 200.0  # fiber 0 element 7: 200 m/s more
    tampered = work / "tampered.json"
    tampered.write_text(json.dumps(c))
    r = run(cantilever, "-q", *base, "--set", f"output.dir={out}", "--restart", tampered)
    expect(r.returncode == 2, f"energy-check failure: exit 2 (got {r.returncode})")
    expect("energy balance" in r.stderr and "at t =" in r.stderr and
           "largest kinetic energy in fiber 0 element" in r.stderr,
           "the message says what failed, when and where")
    expect((out / "timeseries.csv").read_bytes() == good, "the earlier results are untouched")
    ck = work / "c.failed" / "checkpoint.json"
    failed = json.loads(ck.read_text()) if ck.exists() else {}
    expect(failed.get("reason") == "failed" and failed.get("next_frame") == c["next_frame"],
           "c.failed/checkpoint.json holds the last good state (where the restart began)")
    expect((work / "c.failed" / "timeseries.csv").exists(), "the results so far are kept")
    r = run(cantilever, "-q", *base, "--set", f"output.dir={work / 'relaxed'}",
            "--set", "run.energy_tolerance=1e9", "--restart", ck)
    expect(r.returncode == 0, "the failed run's checkpoint continues (energy check relaxed)")
    # Interpenetration: a ball on a plane far too soft to stop it.
    r = run(source / "cases" / "sphere_impact.toml", "-q", "--set", f"output.dir={work / 'soft'}",
            "--set", "materials.ball.youngs_modulus=1e3", "--set",
            "materials.plate.youngs_modulus=1e3", "--set", "integrator.method=explicit",
            "--set", "run.duration=0.1", "--set", "run.output_interval=1e-3")
    expect(r.returncode == 2 and "interpenetration at t =" in r.stderr and
           "sphere 0 with plane 'floor'" in r.stderr and "run.max_overlap" in r.stderr,
           "interpenetration: exit 2, the contact, the time and the key named")
    expect((work / "soft.failed" / "checkpoint.json").exists(), "with a checkpoint")
    # A checkpoint of another case.
    r = run(cantilever, "-q", *base, "--set", f"output.dir={work / 'x'}",
            "--set", "materials.resin.bond_modulus=1e9", "--restart", out / "checkpoint.json")
    expect(r.returncode == 1 and "inputs.materials.resin.bond_modulus" in r.stderr,
           "a checkpoint of another case: exit 1, the key named")
    r = run(cantilever, "-q", *base, "--set", f"output.dir={work / 'x'}",
            "--set", "integrator.method=explicit", "--restart", out / "checkpoint.json")
    expect(r.returncode == 1 and "integrator.method" in r.stderr,
           "a checkpoint of another method: exit 1, the key named")
    # A corrupt checkpoint.
    broken = work / "broken.json"
    broken.write_text((out / "checkpoint.json").read_text()[:5000])
    r = run(cantilever, "-q", *base, "--set", f"output.dir={work / 'x'}", "--restart", broken)
    expect(r.returncode == 1 and str(broken) in r.stderr and "parse" in r.stderr,
           "a truncated checkpoint: exit 1, the file named")
    # An output folder that cannot be made: its parent is a file.
    blocker = work / "a_file"
    blocker.write_text("")
    r = run(cantilever, "-q", *base, "--set", f"output.dir={blocker / 'out'}")
    expect(r.returncode == 1 and "output.dir" in r.stderr and "a_file" in r.stderr,
           "an output folder under a file: exit 1, output.dir named")

if part == "sweep":
    d = work / "sw"
    d.mkdir()
    f = d / "sweep.toml"
    f.write_text(f'''[sweep]
base = "{IMPACT}"
dir = "{d / 'out'}"
jobs = 1
[set]
"run.duration" = 8e-4
"integrator.method" = "explicit"
"run.checkpoint_interval" = 0.0
[[vary]]
"impact.ball_speed" = [0.4, 0.5]
''')
    p = subprocess.Popen([exe, "sweep", str(f)], stderr=subprocess.PIPE, text=True)
    points = d / "out" / "points"
    frame = None
    end = time.time() + 300
    while frame is None and time.time() < end and p.poll() is None:
        for partial in points.glob("*.partial") if points.exists() else []:
            frame = checkpoint_at(partial, 40, p, timeout=0.1)
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=300)
    print(err)
    expect(frame is not None and p.returncode == 130,
           f"SIGINT mid-point: the sweep exits 130 (got {p.returncode}, frame {frame})")
    r = subprocess.run([exe, "sweep", str(f)], capture_output=True, text=True)
    print(r.stderr)
    expect(r.returncode == 0, f"the resumed sweep completes (exit {r.returncode})")
    expect("continues from" in r.stderr, "the stopped point continues from its checkpoint")
    # The continued point equals a run of the same point without interruption.
    name = next(n.name for n in points.iterdir() if n.is_dir() and n.name.endswith("=0.4"))
    ref = work / "ref"
    run(IMPACT, "-q", "--set", "run.duration=8e-4", "--set", "integrator.method=explicit",
        "--set", "impact.ball_speed=0.4", "--set", f"output.dir={ref}")
    expect(filecmp.cmp(ref / "timeseries.csv", points / name / "timeseries.csv", shallow=False),
           f"point {name}: its time series equals the uninterrupted run's")

if part == "dryrun":
    out = work / "never"
    r = subprocess.run([exe, "run", "--dry-run", str(IMPACT), "--set", f"output.dir={out}"],
                       capture_output=True, text=True)
    print(r.stderr)
    expect(r.returncode == 0, f"dry run of the impact case exits 0 (got {r.returncode})")
    d = json.loads(r.stdout) if r.returncode == 0 else {}
    expect(d.get("case", {}).get("integrator", {}).get("method") == "imex",
           "it prints the resolved case (defaults filled in)")
    e = d.get("estimate", {})
    expect(e.get("wall_s", 0) > 0 and e.get("memory_bytes", 0) > 1e6 and e.get("steps", 0) > 1000,
           f"it estimates wall time, steps and memory ({e})")
    expect(d.get("model", {}).get("fibers") == 300, "the model is the packed bed's")
    expect(not out.exists() and not Path(str(out) + ".partial").exists(), "nothing is written")
    r = subprocess.run([exe, "run", "--dry-run", str(IMPACT), "--set", "run.duration=-1"],
                       capture_output=True, text=True)
    expect(r.returncode == 1 and "run.duration" in r.stderr, "a bad case: exit 1, the key named")

if part == "diskfull":
    mnt = work / "small"
    mnt.mkdir()
    m = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if m.returncode != 0:
        print(f"SKIP: cannot mount a tmpfs here ({m.stderr.strip()})")
        sys.exit(77)
    try:
        cantilever = source / "cases" / "cantilever.toml"
        out = mnt / "c"
        r = run(cantilever, "-q", "--set", "run.duration=0.01", "--set",
                "run.output_interval=1e-3", "--set", f"output.dir={out}")
        expect(r.returncode == 0, "a small run fits")
        good = (out / "timeseries.csv").read_bytes()
        # 20,000 samples of the time series do not fit in what is left.
        r = run(cantilever, "-q", "--set", "run.duration=0.2", "--set",
                "run.output_interval=1e-5", "--set", f"output.dir={out}")
        expect(r.returncode == 2, f"a full disk: exit 2 (got {r.returncode})")
        expect("No space left on device" in r.stderr and "cannot write" in r.stderr,
               "the message says the disk is full")
        expect((out / "timeseries.csv").read_bytes() == good, "the earlier results are untouched")
    finally:
        subprocess.run(["umount", str(mnt)])

print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
