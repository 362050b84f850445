"""Smoke runs of the shipped cases (CTest): each case runs through the real executable and its
summary is checked against ranges, not diffed as text.

usage: smoke_cases.py FIBERDEM_EXE SOURCE_DIR WORK_DIR
"""
import json
import subprocess
import sys
from pathlib import Path

exe, source, work = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
failures = []


def run(case, name, *overrides):
    out = work / name
    cmd = [exe, "run", str(source / "cases" / case), "-q", "--set", f"output.dir={out}"]
    for o in overrides:
        cmd += ["--set", o]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        failures.append(f"{name}: exit {r.returncode}: {r.stderr.strip()}")
        return None
    return json.loads((out / "summary.json").read_text())


def check(name, what, value, lo, hi):
    ok = lo <= value <= hi
    print(f"{'ok  ' if ok else 'FAIL'} {name}: {what} = {value:.6g} in [{lo:g}, {hi:g}]")
    if not ok:
        failures.append(f"{name}: {what} = {value} not in [{lo}, {hi}]")


for method in ["cvode", "explicit", "ida", "arkode"]:
    s = run("cantilever.toml", f"cantilever_{method}", f"integrator.method={method}")
    if s:
        f = s["final"]
        # exact elastica at P L^2/(EI) = 1: y/L = -0.301721, (L - x)/L = 0.056433
        check(f"cantilever {method}", "tip y/L", f["fiber0.tip.y"] / 0.1, -0.3047, -0.2987)
        check(f"cantilever {method}", "tip (L-x)/L", 1 - f["fiber0.tip.x"] / 0.1, 0.0550, 0.0579)
        check(f"cantilever {method}", "|energy balance| / work",
              abs(f["energy.balance"]) / f["energy.external_work"], 0.0, 0.05)
        steps = s["solver_statistics"]["steps"]
        if method == "explicit":
            check("cantilever explicit", "steps", steps, 5e4, 2e5)
        else:
            check(f"cantilever {method}", "steps", steps, 50, 2000)

for method in ["cvode", "explicit"]:
    s = run("impact_demo.toml", f"impact_{method}", f"integrator.method={method}")
    if s:
        f = s["final"]
        check(f"impact {method}", "ball rebound vz", f["sphere0.vz"], 0.27, 0.30)
        check(f"impact {method}", "|energy balance| (J)", abs(f["energy.balance"]), 0.0, 4e-4)

# The impact study. The default case (README's first command) from its shipped packing.
s = run("impact.toml", "impact_default")
if s:
    w = s.get("waves", {})
    if "error" in w:
        failures.append(f"impact default: no wave metrics: {w['error']}")
    else:
        check("impact default", "F_S_peak (N)", w["F_S_peak"], 1.0, 1e4)
        check("impact default", "F_R_peak (N)", w["F_R_peak"], 0.1, 1e4)
        check("impact default", "v_w (m/s)", w["v_w"], 1.0, 1e4)
        check("impact default", "alpha", w["alpha"], -1.0, 1.0)
    check("impact default", "packing.phi", s["packing"]["phi"], 0.2, 0.8)
    check("impact default", "chain fibers", s["chain"]["fibers"], 1, 100)
    check("impact default", "layer sum mismatch", s["layers"]["sum_mismatch"], 0.0, 1e-9)
    for f in ["layers.csv", "chain.csv", "packing.json", "forces.png", "layers.png", "chain.png"]:
        if not (work / "impact_default" / f).exists():
            failures.append(f"impact default: {f} missing")

# A packing made from scratch (small), and an impact run that starts from it.
small = ["--set", "packing.count=30", "--set", "packing.height=0.015"]
out = work / "pack_small"
r = subprocess.run([exe, "pack", str(source / "cases" / "impact.toml"), "-q", "--set",
                    f"output.dir={out}"] + small, capture_output=True, text=True)
if r.returncode != 0:
    failures.append(f"pack small: exit {r.returncode}: {r.stderr.strip()}")
else:
    report = json.loads(r.stdout)
    check("pack small", "phi", report["phi"], 0.05, 0.8)
    check("pack small", "H0 (m)", report["H0"], 2e-3, 0.015)
    s = run("impact.toml", "impact_small", f"bed.file={out / 'packing.json'}", "packing.count=30",
            "packing.height=0.015", "run.duration=1e-3")
    if s:
        check("impact small", "ball.force max (N)",
              max(0.0, s["final"]["ball.force"]), 0.0, 1e5)
        check("impact small", "|energy balance| (J)", abs(s["final"]["energy.balance"]), 0.0,
              1e-3)
    # a packing made from other inputs is refused, naming the key
    bad = subprocess.run([exe, "run", str(source / "cases" / "impact.toml"), "-q", "--set",
                          f"bed.file={out / 'packing.json'}", "--set",
                          f"output.dir={work / 'mismatch'}"], capture_output=True, text=True)
    if bad.returncode == 0 or "packing.count" not in bad.stderr:
        failures.append(f"mismatched packing not refused: {bad.returncode} {bad.stderr}")
    else:
        print("ok   mismatched packing refused:", bad.stderr.strip())

# bad input: clear error, non-zero exit, nothing written
bad = subprocess.run([exe, "run", str(source / "cases" / "cantilever.toml"), "-q", "--set",
                      "materials.resin.density=-1", "--set", f"output.dir={work / 'bad'}"],
                     capture_output=True, text=True)
if bad.returncode == 0 or "materials.resin.density" not in bad.stderr or (work / "bad").exists():
    failures.append(f"bad input not rejected cleanly: {bad.returncode} {bad.stderr}")
else:
    print("ok   bad input rejected:", bad.stderr.strip())

print(f"smoke: {'FAILED' if failures else 'passed'}")
for f in failures:
    print("  " + f)
sys.exit(1 if failures else 0)
