#!/usr/bin/env python3
"""One-parameter sensitivity of the wave metrics of an impact case (README, Impact study).

For each value of KEY: packs the bed (`fiberdem pack`: a bed settles with its own parameters),
runs the impact from that packing (`fiberdem run --set bed.file=...`), and prints one table row
with phi, H_0, F_S^p, F_R^p, v_w, v_pk, alpha and the chain; also writes sensitivity.csv.

usage: sensitivity.py FIBERDEM CASE KEY V1,V2,... [--out DIR] [--set key=value ...]
  e.g. analysis/sensitivity.py build/app/main/fiberdem cases/impact.toml \\
           materials.resin.youngs_modulus 5e7,1e8,2e8 --set packing.count=120
"""
import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("fiberdem")
    p.add_argument("case")
    p.add_argument("key")
    p.add_argument("values")
    p.add_argument("--out", default="out/sensitivity")
    p.add_argument("--set", action="append", default=[], dest="overrides")
    a = p.parse_args()
    out = Path(a.out)
    rows = []
    for value in a.values.split(","):
        tag = f"{a.key.split('.')[-1]}_{value}"
        sets = [x for o in a.overrides + [f"{a.key}={value}"] for x in ("--set", o)]
        pack_dir = out / tag / "pack"
        run_dir = out / tag / "run"
        subprocess.run([a.fiberdem, "pack", a.case, "-q", "--set", f"output.dir={pack_dir}"] + sets,
                       check=True, stdout=subprocess.DEVNULL)
        subprocess.run([a.fiberdem, "run", a.case, "-q", "--set", f"output.dir={run_dir}",
                        "--set", f"bed.file={pack_dir / 'packing.json'}"] + sets, check=True)
        s = json.loads((run_dir / "summary.json").read_text())
        w = s["waves"]
        row = {"value": value, "phi": s["packing"]["phi"], "H0": s["packing"]["H0"],
               "chain": s["chain"]["fibers"]}
        for k in ("F_S_peak", "F_R_peak", "v_w", "v_pk", "alpha"):
            row[k] = w.get(k, float("nan"))
        row["error"] = w.get("error", "")
        rows.append(row)
        print(f"{a.key} = {value}: phi {row['phi']:.3f}, H0 {1e3 * row['H0']:.2f} mm, "
              f"F_S^p {row['F_S_peak']:.4g} N, F_R^p {row['F_R_peak']:.4g} N, "
              f"v_w {row['v_w']:.4g} m/s, v_pk {row['v_pk']:.4g} m/s, alpha {row['alpha']:.3f}, "
              f"chain {row['chain']} {row['error']}", flush=True)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "sensitivity.csv", "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
