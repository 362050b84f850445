#!/usr/bin/env python3
"""One bed over MPI ranks: wall time per simulated ms of `fiberdem run` on 1 and 2 ranks.

Two beds that fall onto a floor (falling_beds.py; the lowest layer lands after 0.4 ms, so the
contacts of the landing are in the measurement):

  bed4x    240 fibers x 20 elements (4 800 elements, 4 times the impact case's 1 200), one layer
           in a cylinder of radius 30 mm;
  bed1e5   5 000 fibers x 20 elements (100 000 elements), eight layers, radius 46 mm.

Each bed runs with imex as the case has it (integrator.implicit_bonds = "auto": steps within the
bonds' stable step take them explicitly), and with the bond solve in every step ("always") with
the block-tridiagonal LU (klu) and with PETSc, each on 1 and on 2 ranks (`mpirun -np 2`), one
thread per rank. The ranks share out the bond forces, the Newton iterations and the factorisation
of the bond matrix; every rank evaluates all contacts (README, Distributed runs).

Usage:
  python3 bench/distributed_runs.py [--fiberdem build/app/main/fiberdem] [--out DIR]
      [--duration-4x 2e-3] [--duration-1e5 2e-4] [--only bed4x|bed1e5] [--ranks 1,2]

Prints one row per run, the 1-rank / 2-rank wall ratio, and whether the 2-rank results equal
the 1-rank ones (bit for bit with klu; PETSc's block Jacobi has one block per rank, so its
solves differ in round-off); writes DIR/distributed_runs.csv and .json.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from falling_beds import falling_bed_case

HERE = Path(__file__).resolve().parent
SOURCE = HERE.parent
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1"}
CONFIGS = [("auto", "klu"), ("always", "klu"), ("always", "petsc")]


def run(fiberdem, case, overrides, out_dir, ranks):
    env = dict(os.environ, OMP_NUM_THREADS="1", **MPI_ENV)
    cmd = ["mpirun", "-np", str(ranks)] if ranks > 1 else []
    cmd += [fiberdem, "run", str(case), "-q", "--set", f"output.dir={out_dir}"]
    for o in overrides:
        cmd += ["--set", o]
    start = time.monotonic()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.monotonic() - start
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        raise SystemExit(f"distributed_runs: {' '.join(cmd)} failed ({p.returncode})")
    summary = json.loads((Path(out_dir) / "summary.json").read_text())
    return wall, summary


def largest_difference(a: Path, b: Path) -> float:
    """Largest difference between two timeseries.csv, relative to each column's largest value."""
    def rows(p):
        lines = p.read_text().splitlines()
        return [[float(x) for x in line.split(",")] for line in lines[1:]]
    x, y = rows(a), rows(b)
    if len(x) != len(y):
        return float("inf")
    worst = 0.0
    for j in range(len(x[0])):
        scale = max(abs(r[j]) for r in x) or 1.0
        worst = max(worst, max(abs(r[j] - s[j]) for r, s in zip(x, y)) / scale)
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fiberdem", default=str(SOURCE / "build/app/main/fiberdem"))
    ap.add_argument("--out", default="out/bench/distributed_runs")
    ap.add_argument("--duration-4x", type=float, default=2e-3)
    ap.add_argument("--duration-1e5", type=float, default=2e-4)
    ap.add_argument("--only", choices=["bed4x", "bed1e5"])
    ap.add_argument("--ranks", default="1,2")
    args = ap.parse_args()
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    beds = []
    if args.only in (None, "bed4x"):
        n = falling_bed_case(out / "bed4x.toml", args.duration_4x, fibers=240, layers=1,
                             container_radius=0.03, output_dir="out/bench/bed4x", gap=2e-4)
        beds.append(("bed4x", out / "bed4x.toml", n, args.duration_4x))
    if args.only in (None, "bed1e5"):
        n = falling_bed_case(out / "bed1e5.toml", args.duration_1e5, fibers=5000, layers=8,
                             container_radius=0.046, output_dir="out/bench/bed1e5", gap=2e-4)
        beds.append(("bed1e5", out / "bed1e5.toml", n, args.duration_1e5))
    ranks = [int(r) for r in args.ranks.split(",")]
    rows = []
    print(f"{'bed':7} {'bonds':6} {'solver':6} {'ranks':>5} {'wall s':>8} {'s/sim ms':>9} "
          f"{'steps':>7} {'newton':>7} {'expl.':>7} {'1/N':>5} {'differs':>9}")
    for bed, case, elements, duration in beds:
        for bonds, solver in CONFIGS:
            base = None
            for r in ranks:
                overrides = [f'integrator.implicit_bonds="{bonds}"',
                             f'integrator.linear_solver="{solver}"']
                run_dir = out / f"{bed}-{bonds}-{solver}-{r}"
                wall, summary = run(args.fiberdem, case, overrides, run_dir, r)
                s = summary["solver_statistics"]
                row = {"bed": bed, "elements": elements, "implicit_bonds": bonds,
                       "linear_solver": solver, "ranks": r, "duration_s": duration,
                       "process_wall_s": wall, "run_wall_s": summary["wall_time_s"],
                       "wall_s_per_sim_ms": summary["wall_time_s"] / (duration * 1e3),
                       "steps": s["steps"], "newton_iterations": s["newton_iterations"],
                       "explicit_bond_steps": s["explicit_bond_steps"]}
                if base is None:
                    base = row | {"dir": run_dir}
                    row["speedup"], row["differs"] = 1.0, 0.0
                else:
                    row["speedup"] = base["run_wall_s"] / row["run_wall_s"]
                    row["differs"] = largest_difference(base["dir"] / "timeseries.csv",
                                                        run_dir / "timeseries.csv")
                rows.append(row)
                print(f"{bed:7} {bonds:6} {solver:6} {r:5d} {row['run_wall_s']:8.2f} "
                      f"{row['wall_s_per_sim_ms']:9.2f} {row['steps']:7d} "
                      f"{row['newton_iterations']:7d} {row['explicit_bond_steps']:7d} "
                      f"{row['speedup']:5.2f} {row['differs']:9.2g}", flush=True)
    with open(out / "distributed_runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (out / "distributed_runs.json").write_text(json.dumps({"rows": rows}, indent=2))


if __name__ == "__main__":
    main()
