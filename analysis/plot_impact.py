#!/usr/bin/env python3
"""Plots of an impact run (README, Impact study), written into the run's folder:

  forces.png  source and receiver force against time, relative to the first sample, with t_S,
              t_R (at 0.2 F_R^p) and the peaks marked (the paper's Fig. 2a-b)
  layers.png  space-time maps of dF_c, dK and dU over the layers (the paper's Fig. 3)
  chain.png   the fibers of the bed (side view x-z and top view x-y) at t = 0, the shortest
              percolating force chain before the impact in red, at the source peak in blue

Usage: plot_impact.py RUN_DIR   (reads timeseries.csv, layers.csv, chain.csv, summary.json)
"""
import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    cols = {h: [] for h in header}
    for row in rows[1:]:
        for h, v in zip(header, row):
            cols[h].append(float(v))
    return cols


def plot_forces(run, summary):
    ts = read_columns(run / "timeseries.csv")
    t = [1e3 * x for x in ts["t"]]
    fs = [x - ts["plane.source.force"][0] for x in ts["plane.source.force"]]
    fr = [x - ts["plane.receiver.force"][0] for x in ts["plane.receiver.force"]]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(t, fs, label="source $F_S$", color="tab:red")
    ax.plot(t, fr, label="receiver $F_R$", color="tab:blue")
    w = summary.get("waves", {})
    if "error" not in w and w:
        level = 0.2 * w["F_R_peak"]
        ax.axhline(level, color="grey", lw=0.6, ls=":")
        for key, color in (("t_S", "tab:red"), ("t_R", "tab:blue")):
            ax.axvline(1e3 * w[key], color=color, lw=0.8, ls="--")
        if "window_end" in w and w["window_end"] < ts["t"][-1]:
            ax.axvspan(1e3 * w["window_end"], t[-1], color="0.9", zorder=0,
                       label="after the ball's second hit")
        ax.plot([1e3 * w["t_S_peak"]], [w["F_S_peak"]], "v", color="tab:red")
        ax.plot([1e3 * w["t_R_peak"]], [w["F_R_peak"]], "v", color="tab:blue")
        def shown(key, fmt):  # an undefined metric is null in summary.json
            return "undefined" if w.get(key) is None else format(w[key], fmt)

        ax.set_title(
            f"$v_w$ = {shown('v_w', '.3g')} m/s, $v_{{pk}}$ = {shown('v_pk', '.3g')} m/s, "
            f"$\\alpha$ = {shown('alpha', '.3f')}",
            fontsize=10,
        )
    else:
        ax.set_title("no wave metrics: " + str(w.get("error", ""))[:80], fontsize=8)
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("force - first sample (N)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(run / "forces.png", dpi=130)
    plt.close(fig)


def plot_layers(run):
    cols = read_columns(run / "layers.csv")
    layers = int(max(cols["layer"])) + 1
    times = sorted(set(cols["t"]))
    index = {t: i for i, t in enumerate(times)}
    grids = {k: [[0.0] * len(times) for _ in range(layers)] for k in ("dF_c", "dK", "dU")}
    for i, t in enumerate(cols["t"]):
        layer = int(cols["layer"][i])
        for k in grids:
            grids[k][layer][index[t]] = cols[k][i]
    z_top = max(cols["z_top"])
    z_bottom = min(cols["z_bottom"])
    extent = [1e3 * times[0], 1e3 * times[-1], 1e3 * z_bottom, 1e3 * z_top]
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 8.0), sharex=True)
    labels = {"dF_c": "$\\Delta F_c$ (N)", "dK": "$\\Delta K$ (J)", "dU": "$\\Delta U$ (J)"}
    for ax, (k, grid) in zip(axes, grids.items()):
        im = ax.imshow(grid, origin="lower", aspect="auto", extent=extent, cmap="viridis")
        fig.colorbar(im, ax=ax, label=labels[k])
        ax.set_ylabel("z (mm)")
    axes[-1].set_xlabel("t (ms)")
    fig.tight_layout()
    fig.savefig(run / "layers.png", dpi=130)
    plt.close(fig)


def plot_chain(run, summary):
    cols = read_columns(run / "chain.csv")
    fig, (side, top) = plt.subplots(1, 2, figsize=(9.0, 4.2))
    n = len(cols["fiber"])
    for i in range(n):
        x = [1e3 * cols["x0"][i], 1e3 * cols["x1"][i]]
        y = [1e3 * cols["y0"][i], 1e3 * cols["y1"][i]]
        z = [1e3 * cols["z0"][i], 1e3 * cols["z1"][i]]
        if cols["in_chain"][i]:
            style = dict(color="tab:red", lw=3.0, zorder=3)
        elif cols["in_chain_at_source_peak"][i]:
            style = dict(color="tab:blue", lw=2.5, zorder=2)
        else:
            style = dict(color="0.75", lw=1.0, zorder=1)
        side.plot(x, z, **style)
        top.plot(x, y, **style)
    chain = summary.get("chain", {})
    side.set_title(
        f"chain before impact: {chain.get('fibers', '?')} fibers (red); "
        f"at source peak: {chain.get('at_source_peak', {}).get('fibers', '?')} (blue)",
        fontsize=9,
    )
    side.set_xlabel("x (mm)")
    side.set_ylabel("z (mm)")
    top.set_xlabel("x (mm)")
    top.set_ylabel("y (mm)")
    for ax in (side, top):
        ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(run / "chain.png", dpi=130)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    run = Path(sys.argv[1])
    summary = json.loads((run / "summary.json").read_text())
    plot_forces(run, summary)
    plot_layers(run)
    plot_chain(run, summary)
    # (the folder may be a run's staging folder, renamed when the run is written: no path)
    print("plots: forces.png, layers.png, chain.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
