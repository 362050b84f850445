#!/usr/bin/env python3
"""The PETSc back-end and MPI through the executable: a run with linear_solver = "petsc", the
same under `mpirun -np 1`, a linear solver that cannot converge (exit 2, message, checkpoint, earlier results untouched) and bad PETSc options (exit 1,
nothing written). Runs over two ranks: distributed_runs.py.

Usage: petsc_runs.py FIBERDEM SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

exe, source, work = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
shutil.rmtree(work, ignore_errors=True)
work.mkdir(parents=True)
case = source / "cases" / "cantilever.toml"
failures = []


def expect(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def run(out, *sets, launcher=()):
    args = [*launcher, exe, "run", str(case), "-q", "--set", f"output.dir={out}",
            "--set", "run.duration=0.02"]
    for s in sets:
        args += ["--set", s]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", OMP_NUM_THREADS="1")
    return subprocess.run(args, capture_output=True, text=True, env=env)


def stats(out):
    return json.loads((out / "summary.json").read_text())["solver_statistics"]


good = work / "good"
r = run(good, "integrator.linear_solver=petsc")
expect(r.returncode == 0, f"a petsc run exits 0 ({r.returncode}: {r.stderr.strip()[-300:]})")
expect(r.returncode == 0 and stats(good)["linear_iterations"] > 0,
       "its summary counts the Krylov iterations")

if shutil.which("mpirun"):
    one = work / "one-rank"
    r = run(one, "integrator.linear_solver=petsc", launcher=("mpirun", "-np", "1"))
    expect(r.returncode == 0, f"mpirun -np 1 with petsc exits 0 ({r.returncode}: {r.stderr[-300:]})")
    if r.returncode == 0 and good.exists():
        same = (one / "timeseries.csv").read_bytes() == (good / "timeseries.csv").read_bytes()
        expect(same, "and gives the run without mpirun, bit for bit")
else:
    print("skip mpirun is not installed")

# A KSP that cannot converge: imex halves the step, then stops as a solver failure.
before = (good / "timeseries.csv").read_bytes()
r = run(good, "integrator.method=imex", "integrator.linear_solver=petsc",
        'integrator.petsc.options="-pc_type none -ksp_max_it 2"')
expect(r.returncode == 2, f"a linear solver that cannot converge exits 2 ({r.returncode})")
expect("did not converge in the linear solver" in r.stderr and "DIVERGED_ITS" in r.stderr,
       "the message names the linear solver and PETSc's reason")
expect((work / "good.failed" / "checkpoint.json").exists(), "a checkpoint is left")
expect((good / "timeseries.csv").read_bytes() == before, "the earlier results are untouched")

bad = work / "bad"
r = run(bad, "integrator.linear_solver=petsc", 'integrator.petsc.options="-ksp_type nope"')
expect(r.returncode == 1 and "integrator.petsc.options" in r.stderr and "nope" in r.stderr
       and not bad.exists(), "bad PETSc options: exit 1 naming the key, nothing written")

sys.exit(1 if failures else 0)
