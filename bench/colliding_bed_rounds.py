#!/usr/bin/env python3
"""Repeats the colliding_bed benchmark in rounds and summarises its ratios over the rounds.

Each round is one `fiberdem bench --filter colliding_bed` invocation: every method at every
bond modulus (and thread count) and the LAMMPS twin, one after the other, so each round's
ratios come from one machine state, as the benchmark's own summary. On a shared machine whose
speed changes from minute to minute a single round's ratios move by 10 to 25 %; the median over
rounds, with the smallest and largest value, says what the ratio is and how sure that is.

Usage (from the repository root, after a Release build; the environment is passed on):
  OMP_NUM_THREADS=1 FIBERDEM_BENCH_DURATION=5e-3 FIBERDEM_BENCH_METHODS=imex,explicit \\
    python3 bench/colliding_bed_rounds.py --rounds 5 [--binary build/app/main/fiberdem]
Writes each round's colliding_bed.json under --output-dir (default out/bench/rounds/round<k>/)
and rounds.json (every ratio per round, with median, min and max) there. Exits 1 when a round
failed.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path


def run_round(binary, out_dir, k):
    round_dir = out_dir / f"round{k}"
    round_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, FIBERDEM_BENCH_OUTPUT_DIR=str(round_dir))
    done = subprocess.run([str(binary), "bench", "--filter", "colliding_bed"], env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    (round_dir / "stdout.txt").write_text(done.stdout)
    if done.returncode != 0:
        sys.stderr.write(done.stdout[-4000:])
        raise RuntimeError(f"round {k}: fiberdem bench exited with {done.returncode}")
    return json.loads((round_dir / "colliding_bed.json").read_text())


def wall_ratios(result):
    """name -> wall-time ratio of one round: the benchmark's ratios and thread speedups."""
    out = {}
    for r in result.get("ratios", []):
        if r.get("wall_per_ms") is not None:
            out[r["ratio"]] = r["wall_per_ms"]
    for name, value in list(out.items()):  # also as "explicit / imex": the goals
        if " / explicit at " in name and value > 0.0:
            method, rest = name.split(" / explicit at ", 1)
            out[f"explicit / {method} at {rest}"] = 1.0 / value
    for s in result.get("thread_speedups", []):
        if s.get("speedup") is not None:
            name = (f"{s['method']} speedup {s['threads_from']} -> {s['threads_to']} threads "
                    f"at E_b = {s['bond_modulus']:.0e}")
            out[name] = s["speedup"]
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--binary", default="build/app/main/fiberdem")
    parser.add_argument("--output-dir", default="out/bench/rounds")
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error("--rounds must be at least 1")
    binary = Path(args.binary)
    if not binary.is_file():
        parser.error(f"{binary}: no such executable (build first: ./fiberdem build)")
    out_dir = Path(args.output_dir)
    out_dir.mkdir(parents=True, exist_ok=True)

    per_round = []
    for k in range(1, args.rounds + 1):
        try:
            per_round.append(wall_ratios(run_round(binary, out_dir, k)))
        except (RuntimeError, OSError, json.JSONDecodeError) as e:
            print(f"colliding_bed_rounds: {e}", file=sys.stderr)
            return 1
        print(f"round {k} of {args.rounds} done", flush=True)

    names = sorted({n for r in per_round for n in r})
    summary = []
    print(f"\nwall-time ratios over {args.rounds} rounds (each round one benchmark run):")
    print(f"  {'ratio':<58} {'median':>8} {'min':>8} {'max':>8}  per round")
    for n in names:
        values = [r[n] for r in per_round if n in r]
        entry = {"ratio": n, "median": statistics.median(values), "min": min(values),
                 "max": max(values), "rounds": values}
        summary.append(entry)
        print(f"  {n:<58} {entry['median']:>8.3f} {entry['min']:>8.3f} {entry['max']:>8.3f}  "
              + " ".join(f"{v:.3f}" for v in values))
    (out_dir / "rounds.json").write_text(json.dumps({"rounds": args.rounds, "ratios": summary},
                                                    indent=2))
    print(f"written: {out_dir / 'rounds.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
