#!/usr/bin/env python3
"""One bed over two MPI ranks (`mpirun -np 2 fiberdem run`, oversubscribed where the machine has
fewer cores), against the same run on one rank, on the first 0.3 ms of the impact case (300
fibers, ball, load cells):

- the default (bonds explicit where their stable step allows) and the bond solve in every step
  with the block-tridiagonal LU give the 1-rank results bit for bit;
- with PETSc (block Jacobi, a block per rank) they agree to round-off;
- only rank 0 writes: one output folder, one set of progress lines, no private folder left;
- a linear solver that cannot converge stops both ranks (exit 2, message, checkpoint), with no
  hang, and the run continues from that checkpoint on two ranks; methods other than imex, and `pack`, are refused on two ranks, writing nothing.

Usage: distributed_runs.py FIBERDEM SOURCE_DIR WORK_DIR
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
scratch = work / "tmp"  # the ranks' private folders go here (TMPDIR)
scratch.mkdir()
case = source / "cases" / "impact.toml"
failures = []
if not shutil.which("mpirun"):
    print("skip mpirun is not installed")
    sys.exit(0)


def expect(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def run(out, *sets, ranks=1, command="run", quiet=True, restart=None):
    args = ["mpirun", "-np", str(ranks)] if ranks > 1 else []
    args += [exe, command, str(case), "--set", f"output.dir={out}", "--set", "run.duration=3e-4",
             "--set", "output.vtk=false"]
    if quiet:
        args.append("-q")
    if restart:
        args += ["--restart", str(restart)]
    for s in sets:
        args += ["--set", s]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", OMP_NUM_THREADS="1", TMPDIR=str(scratch))
    try:
        return subprocess.run(args, capture_output=True, text=True, env=env, timeout=240)
    except subprocess.TimeoutExpired:
        expect(False, f"{' '.join(args)} finishes (it hung)")
        return subprocess.CompletedProcess(args, -1, "", "")


def series(out):
    lines = (out / "timeseries.csv").read_text().splitlines()
    return lines[0], [[float(x) for x in line.split(",")] for line in lines[1:]]


def largest_difference(a, b):
    """The largest difference of two timeseries, relative to each column's largest value, and
    its column."""
    (ha, x), (hb, y) = series(a), series(b)
    if ha != hb or len(x) != len(y):
        return float("inf"), "(the files differ in shape)"
    worst, where = 0.0, ""
    for j, name in enumerate(ha.split(",")):
        scale = max(abs(r[j]) for r in x) or 1.0
        d = max(abs(r[j] - s[j]) for r, s in zip(x, y)) / scale
        if d > worst:
            worst, where = d, name
    return worst, where


for label, sets in [("default", []),
                    ("bond solve in every step", ['integrator.implicit_bonds="always"'])]:
    one, two = work / f"one-{len(sets)}", work / f"two-{len(sets)}"
    r1 = run(one, *sets)
    r2 = run(two, *sets, ranks=2, quiet=False)
    expect(r1.returncode == 0 and r2.returncode == 0,
           f"{label}: 1 and 2 ranks exit 0" + ("" if r1.returncode == r2.returncode == 0 else
                                              f" ({r1.returncode}, {r2.returncode}: {r2.stderr[-300:]})"))
    if r1.returncode == 0 and r2.returncode == 0:
        same = (one / "timeseries.csv").read_bytes() == (two / "timeseries.csv").read_bytes()
        expect(same, f"{label}: 2 ranks give the 1-rank timeseries bit for bit")
        expect(r2.stderr.count("[fiberdem] done in") == 1 and r2.stderr.count("impact on a bed") == 1,
               f"{label}: one set of progress lines (rank 0's)")
        ranks = [json.loads((d / "summary.json").read_text())["parallel"]["mpi_ranks"]
                 for d in (one, two)]
        expect(ranks == [1, 2], f"{label}: the summaries say how many ranks ran ({ranks})")
        expect(sorted(p.name for p in work.iterdir() if p.name.startswith("two-"))
               == sorted(f"two-{k}" for k in range(len(sets) + 1)),
               f"{label}: one output folder, no staging or failed folder")

sets = ['integrator.implicit_bonds="always"', 'integrator.linear_solver="petsc"']
one, two = work / "petsc-one", work / "petsc-two"
r1, r2 = run(one, *sets), run(two, *sets, ranks=2)
expect(r1.returncode == 0 and r2.returncode == 0,
       "PETSc: 1 and 2 ranks exit 0" + ("" if r1.returncode == r2.returncode == 0 else
                                        f" ({r1.returncode}, {r2.returncode}: {r2.stderr[-300:]})"))
if r1.returncode == 0 and r2.returncode == 0:
    d, where = largest_difference(one, two)
    expect(d < 1e-6, f"PETSc: 2 ranks agree with 1 to the Krylov tolerance (largest difference "
           f"{d:.2g}, in {where})")

failed = work / "petsc-fails"
r = run(failed, *sets, 'integrator.petsc.options="-pc_type none -ksp_max_it 2"', ranks=2)
expect(r.returncode == 2 and "did not converge in the linear solver" in r.stderr
       and (work / "petsc-fails.failed" / "checkpoint.json").exists(),
       f"a linear solver that cannot converge stops both ranks: exit 2, message, checkpoint "
       f"({r.returncode})")

# ... and continues from rank 0's checkpoint, again on two ranks, to the run that never failed.
r = run(failed, *sets, ranks=2, restart=work / "petsc-fails.failed" / "checkpoint.json")
expect(r.returncode == 0, "the failed run continues from its checkpoint on two ranks"
       + ("" if r.returncode == 0 else f" ({r.returncode}: {r.stderr[-300:]})"))
if r.returncode == 0 and (two / "timeseries.csv").exists():
    d, where = largest_difference(two, failed)
    expect(d < 1e-6, f"to the results of the run that did not fail ({d:.2g}, in {where})")

refused = work / "cvode"
r = run(refused, 'integrator.method="cvode"', ranks=2)
expect(r.returncode == 1 and "runs on one MPI rank" in r.stderr and not refused.exists()
       and not (work / "cvode.partial").exists(),
       f"cvode on two ranks is refused with the reason, writing nothing ({r.returncode})")
packed = work / "pack"
r = run(packed, ranks=2, command="pack")
expect(r.returncode == 1 and "pack runs on one MPI rank" in r.stderr and not packed.exists(),
       f"pack on two ranks is refused with the reason ({r.returncode})")

left = sorted(p.name for p in scratch.iterdir())
expect(not left, f"the ranks' private folders are removed ({left})")
sys.exit(1 if failures else 0)
