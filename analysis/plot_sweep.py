#!/usr/bin/env python3
"""Plots of a sweep (fiberdem sweep): metrics against each varied key, mean and standard
deviation over the repeat packings (the run.seed key), one line per combination of the other
varied keys.

    python3 analysis/plot_sweep.py SWEEP_DIR

Reads SWEEP_DIR/sweep.csv and sweep.json; writes, for each varied key K other than the seed,
SWEEP_DIR/sweep_<K>.png (v_w, v_pk, alpha, F_R^p, phi, chain length: the paper's Fig. 6 against
E_b, Fig. 2c-e against the aspect ratio) and SWEEP_DIR/energy_<K>.png (where the impact energy
went by the end of the record: stored in bonds, dissipated in contacts and in bonds, kinetic).
"""
import csv
import json
import math
import statistics
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METRICS = [
    ("waves.v_w", "$v_w$ (m/s)"),
    ("waves.v_pk", "$v_{pk}$ (m/s)"),
    ("waves.alpha", r"$\alpha$"),
    ("waves.F_R_peak", "$F_R^p$ (N)"),
    ("packing.phi", r"$\phi$"),
    ("chain.fibers", "$N$ (chain)"),
]
ENERGY = [
    ("energy_split.bond_stored", "stored in bonds"),
    ("energy_split.contact_dissipated", "dissipated in contacts"),
    ("energy_split.bond_dissipated", "dissipated in bonds"),
    ("energy_split.kinetic", "kinetic"),
    ("energy_split.contact_stored", "stored in contacts"),
]
LABELS = {"bond_modulus": "$E_b$ (Pa)", "aspect_ratio": "aspect ratio",
          "youngs_modulus": "$E_c$ (Pa)", "friction": r"$\mu$"}


def number(text):
    try:
        x = float(text)
    except ValueError:
        return None
    return x if math.isfinite(x) else None


def short(key):
    return key.rsplit(".", 1)[-1]


def grouped(rows, x_key, others, metric):
    """{line label: [(x, mean, std, n)]} over the rows, averaging over the seeds."""
    lines = {}
    for r in rows:
        x, y = number(r[x_key]), number(r.get(metric, ""))
        if x is None or y is None:
            continue
        label = ", ".join(f"{short(k)} = {r[k]}" for k in others)
        lines.setdefault(label, {}).setdefault(x, []).append(y)
    out = {}
    for label, points in lines.items():
        out[label] = [(x, statistics.fmean(v), statistics.stdev(v) if len(v) > 1 else 0.0, len(v))
                      for x, v in sorted(points.items())]
    return out


def axis_scale(ax, rows, x_key):
    xs = [number(r[x_key]) for r in rows]
    xs = [x for x in xs if x is not None]
    if xs and min(xs) > 0 and max(xs) / min(xs) >= 100:
        ax.set_xscale("log")


def figure(rows, x_key, others, metrics, path, title):
    cols = 3 if len(metrics) > 4 else len(metrics)
    nrows = math.ceil(len(metrics) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.3 * nrows), squeeze=False)
    for ax, (metric, ylabel) in zip(axes.flat, metrics):
        lines = grouped(rows, x_key, others, metric)
        for label, pts in lines.items():
            x, m, s = [p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts]
            ax.errorbar(x, m, yerr=s, marker="o", capsize=3, label=label or None)
        if not lines:
            ax.text(0.5, 0.5, "undefined at every point\n(see sweep.json)", ha="center",
                    va="center", transform=ax.transAxes, color="gray")
        else:
            axis_scale(ax, rows, x_key)
        ax.set_xlabel(LABELS.get(short(x_key), short(x_key)))
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(metrics):]:
        ax.set_visible(False)
    handles, labels = max((ax.get_legend_handles_labels() for ax in axes.flat),
                          key=lambda hl: len(hl[1]))
    if any(labels):
        fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=8)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.06 if any(labels) else 0, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(directory):
    d = Path(directory)
    meta = json.loads((d / "sweep.json").read_text())
    with open(d / "sweep.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "finished"]
    if not rows:
        print("plot_sweep: no finished points", file=sys.stderr)
        return 0
    varied = meta["varied"]
    seeds = [k for k in varied if k == "run.seed"]
    axes = [k for k in varied if k not in seeds]
    repeats = f" (mean and std over {len(set(r[seeds[0]] for r in rows))} seeds)" if seeds else ""
    for x_key in axes:
        others = [k for k in axes if k != x_key]
        name = short(x_key)
        figure(rows, x_key, others, METRICS, d / f"sweep_{name}.png",
               f"metrics against {name}{repeats}")
        figure(rows, x_key, others, ENERGY, d / f"energy_{name}.png",
               f"share of the impact energy at the end of the record{repeats}")
        print(f"plot_sweep: wrote sweep_{name}.png and energy_{name}.png", file=sys.stderr)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
