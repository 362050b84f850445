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
