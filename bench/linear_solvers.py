#!/usr/bin/env python3
"""KLU against PETSc: wall time, Krylov iterations and peak memory of the implicit methods.

Two beds, each run with imex and cvode and each linear solver, one `fiberdem run` process per run
(so that the peak resident size, from /usr/bin/time, is the run's own):

  impact   the default impact study (cases/impact.toml: the committed 300-fiber packing, 1 200
           elements, ball, load cells), the first `--impact-duration` of the impact;
  bed16    a bed 16 times larger: 960 fibers x 20 elements (19 200 elements) standing in four
           layers in a cylinder, tilted at random, falling onto a floor (written by this script).

Usage:
  python3 bench/linear_solvers.py [--fiberdem build/app/main/fiberdem] [--out DIR]
      [--threads 1] [--impact-duration 5e-4] [--bed-duration 1e-3] [--only impact|bed16]

Prints one row per run and writes DIR/linear_solvers.csv and .json. Ratios compare runs of one
invocation (the same machine state); OMP_NUM_THREADS is set to --threads for every run.
"""
import argparse
import csv
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from falling_beds import falling_bed_case

HERE = Path(__file__).resolve().parent
SOURCE = HERE.parent


def bed16_case(path: Path, duration: float) -> None:
    """960 fibers x 20 elements (20 mm long, r = 0.5 mm) in a cylinder of radius 30 mm: four
    layers of upright fibers on a 3 mm grid (falling_beds.py)."""
    falling_bed_case(path, duration, fibers=960, layers=4, container_radius=0.03,
                     output_dir="out/bench/bed16")


def run(fiberdem, case, overrides, out_dir, threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    cmd = ["/usr/bin/time", "-f", "maxrss_kb=%M", fiberdem, "run", str(case), "-q",
           "--set", f"output.dir={out_dir}"]
    for o in overrides:
        cmd += ["--set", o]
    start = time.monotonic()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.monotonic() - start
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        raise SystemExit(f"linear_solvers: {' '.join(cmd)} failed ({p.returncode})")
    rss = int(re.search(r"maxrss_kb=(\d+)", p.stderr).group(1))
    summary = json.loads((Path(out_dir) / "summary.json").read_text())
    return wall, rss, summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fiberdem", default=str(SOURCE / "build/app/main/fiberdem"))
    ap.add_argument("--out", default="out/bench/linear_solvers")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--impact-duration", type=float, default=5e-4)
    ap.add_argument("--bed-duration", type=float, default=1e-3)
    ap.add_argument("--only", choices=["impact", "bed16"])
    ap.add_argument("--methods", default="imex,cvode")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    beds = []
    if args.only in (None, "impact"):
        beds.append(("impact", SOURCE / "cases/impact.toml", 1200, args.impact_duration))
    if args.only in (None, "bed16"):
        bed16_case(out / "bed16.toml", args.bed_duration)
        beds.append(("bed16", out / "bed16.toml", 19200, args.bed_duration))
    rows = []
    print(f"{'bed':7} {'method':6} {'solver':6} {'wall s':>8} {'s/sim ms':>9} {'steps':>7} "
          f"{'newton':>7} {'krylov':>7} {'kry/newt':>8} {'setups':>7} {'RSS MB':>7}")
    for bed, case, elements, duration in beds:
        for method in args.methods.split(","):
            for solver in ("klu", "petsc"):
                overrides = [f"integrator.method={method}", f"integrator.linear_solver={solver}",
                             f"run.duration={duration!r}"]
                if bed == "impact":
                    overrides.append("output.vtk=false")
                if method == "imex":
                    # This compares linear solvers: imex solves for the bonds in every step
                    # (by default its steps within the bonds' stable step take them explicitly).
                    overrides.append('integrator.implicit_bonds="always"')
                run_dir = out / f"{bed}-{method}-{solver}"
                wall, rss, summary = run(args.fiberdem, case, overrides, run_dir, args.threads)
                s = summary["solver_statistics"]
                row = {
                    "bed": bed, "elements": elements, "method": method, "linear_solver": solver,
                    "threads": args.threads, "duration_s": duration,
                    "process_wall_s": wall, "run_wall_s": summary["wall_time_s"],
                    "wall_s_per_sim_ms": summary["wall_time_s"] / (duration * 1e3),
                    "steps": s["steps"], "newton_iterations": s["newton_iterations"],
                    "linear_iterations": s["linear_iterations"], "linear_setups": s["linear_setups"],
                    "max_rss_mb": rss / 1024.0,
                }
                rows.append(row)
                per = (row["linear_iterations"] / row["newton_iterations"]
                       if row["newton_iterations"] else float("nan"))
                print(f"{bed:7} {method:6} {solver:6} {row['run_wall_s']:8.2f} "
                      f"{row['wall_s_per_sim_ms']:9.2f} {row['steps']:7d} "
                      f"{row['newton_iterations']:7d} {row['linear_iterations']:7d} {per:8.2f} "
                      f"{row['linear_setups']:7d} {row['max_rss_mb']:7.0f}", flush=True)
    ratios = {}
    for r in rows:
        if r["linear_solver"] != "petsc":
            continue
        k = next(x for x in rows if x["bed"] == r["bed"] and x["method"] == r["method"]
                 and x["linear_solver"] == "klu")
        key = f"{r['bed']}/{r['method']}"
        ratios[key] = {"wall_petsc_over_klu": r["run_wall_s"] / k["run_wall_s"],
                       "rss_petsc_over_klu": r["max_rss_mb"] / k["max_rss_mb"]}
        print(f"{key}: PETSc / KLU wall {ratios[key]['wall_petsc_over_klu']:.2f}, "
              f"memory {ratios[key]['rss_petsc_over_klu']:.2f}")
    with open(out / "linear_solvers.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (out / "linear_solvers.json").write_text(json.dumps({"rows": rows, "ratios": ratios}, indent=2))


if __name__ == "__main__":
    main()
