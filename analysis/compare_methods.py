#!/usr/bin/env python3
"""The method comparison of `fiberdem compare`: every point against the reference point of its
group (compare.group, e.g. E_b), from a sweep directory with sweep.json and compare_roles.json.

    python3 analysis/compare_methods.py SWEEP_DIR

Writes SWEEP_DIR/compare.md and compare.csv (per point: relative errors in F_S^p, F_R^p, t_R
and v_w against the reference, the energy-budget error max|balance|/E_s, wall time, steps,
right-hand sides, Newton iterations, factorisations, and the numerical damping per period at the
wave's frequency), and compare_<group value>.png (F_R^p error against wall time).

Numerical damping: the amplitude that a method's own step rule takes from an undamped
oscillation at the frequency f_w that carries the stress wave (the peak of the spectrum of the
reference's receiver force), per period, at the run's mean step (duration / steps). Velocity
Verlet and the imex scheme (Newmark average acceleration for the bonds) are free of amplitude
error on a linear oscillator; BDF of order q (cvode, ida) and ARKODE's default ESDIRK 3(2)4L[2]SA damp it,
computed from their stability functions.
"""
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

METRICS = [("waves.F_S_peak", "F_S^p"), ("waves.F_R_peak", "F_R^p"), ("waves.t_R", "t_R"),
           ("waves.v_w", "v_w")]
COST = [("wall_time_s", "wall s"), ("solver_statistics.steps", "steps"),
        ("solver_statistics.rhs_evaluations", "rhs"),
        ("solver_statistics.newton_iterations", "Newton"),
        ("solver_statistics.linear_setups", "factorisations")]

# Fixed-step BDF coefficients alpha_0..alpha_q: sum_j alpha_j y_{n+1-j} = h f(y_{n+1}).
BDF = {1: [1, -1], 2: [3 / 2, -2, 1 / 2], 3: [11 / 6, -3, 3 / 2, -1 / 3],
       4: [25 / 12, -4, 3, -4 / 3, 1 / 4], 5: [137 / 60, -5, 5, -10 / 3, 5 / 4, -1 / 5]}
# ARK3(2)4L[2]SA, implicit (ESDIRK) part (Kennedy and Carpenter 2003): ARKODE's default order 3.
G = 1767732205903 / 4055673282236
ESDIRK_A = np.array([[0, 0, 0, 0], [G, G, 0, 0],
                     [2746238789719 / 10658868560708, -640167445237 / 6845629431997, G, 0],
                     [1471266399579 / 7840856788654, -4482444167858 / 7529755066697,
                      11266239266428 / 11593286722821, G]])
ESDIRK_B = ESDIRK_A[3]


def amplification(method, order, z):
    """|amplification| per step of y' = z y / h for a method (z = i omega h)."""
    if method in ("explicit", "imex"):
        return 1.0
    if method in ("cvode", "ida"):
        a = BDF[max(1, min(5, order))]
        poly = [a[0] - z] + a[1:]
        roots = np.roots(poly)
        return float(abs(roots[np.argmin(abs(roots - np.exp(z)))]))
    if method == "arkode":
        n = len(ESDIRK_B)
        r = 1 + z * ESDIRK_B @ np.linalg.solve(np.eye(n) - z * ESDIRK_A, np.ones(n))
        return float(abs(r))
    return float("nan")


def step_loss(method, order, theta):
    """1 - |amplification| per step at omega h = theta. Below theta = 0.02 the deficit is under
    the round-off of |amplification| (1e-16 against 1e-10 or less), so it is extrapolated with
    the power law through theta = 0.02 and 0.04 (the methods' leading error term)."""
    loss = lambda x: 1.0 - amplification(method, order, 1j * x)  # noqa: E731
    if theta >= 0.02:
        return loss(theta)
    l1, l2 = loss(0.02), loss(0.04)
    if not (l1 > 0 and l2 > 0):
        return 0.0
    p = math.log(l2 / l1) / math.log(2.0)
    return l1 * (theta / 0.02) ** p


def damping_per_period(method, order, f, h):
    if not (f > 0 and h > 0):
        return float("nan")
    theta = 2 * math.pi * f * h
    steps = 2 * math.pi / theta
    return -math.expm1(steps * math.log1p(-step_loss(method, order, theta)))


def wave_frequency(point_dir):
    """Hz: the peak of the spectrum of the receiver force over the record (mean removed)."""
    with open(point_dir / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t"]) for r in rows])
    y = np.array([float(r["plane.receiver.force"]) for r in rows])
    y = y - y.mean()
    spectrum = abs(np.fft.rfft(y * np.hanning(len(y))))
    freq = np.fft.rfftfreq(len(y), d=(t[-1] - t[0]) / (len(t) - 1))
    k = 1 + int(np.argmax(spectrum[1:]))
    return float(freq[k])


def value(p, key):
    v = p.get("metrics", {}).get(key)
    return float(v) if isinstance(v, (int, float)) else float("nan")


def rel(a, b):
    return abs(a - b) / abs(b) if b and math.isfinite(a) and math.isfinite(b) else float("nan")


def setting(p, group):
    """The point's varied inputs other than the group key: its method and accuracy setting."""
    return ", ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in p["inputs"].items() if k != group)


def fmt(x, spec=".3g"):
    return "" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def main(directory):
    d = Path(directory)
    sweep = json.loads((d / "sweep.json").read_text())
    roles = json.loads((d / "compare_roles.json").read_text())
    group_key = roles["group"]
    points = {p["point"]: p for p in sweep["points"]}
    rows, md = [], []
    agree_lines, by_setting = [], {}
    for g in roles["groups"]:
        members = [n for n, r in roles["points"].items() if r["group"] == g]
        ref = next(points[n] for n in members if roles["points"][n]["role"] == "reference")
        chk = next(points[n] for n in members if roles["points"][n]["role"] == "check")
        if ref["status"] != "finished":
            md.append(f"\n{group_key} = {g}: the reference {ref['point']} did not finish.\n")
            continue
        f_w = wave_frequency(d / "points" / ref["point"])
        if chk["status"] == "finished":
            diffs = ", ".join(f"{label} {fmt(100 * rel(value(chk, k), value(ref, k)), '.2f')} %"
                              for k, label in METRICS)
            agree_lines.append(f"- {group_key} = {g}: check ({setting(chk, group_key)}) against "
                               f"reference ({setting(ref, group_key)}): {diffs}")
        md.append(f"\n### {group_key} = {g}\n\nWave frequency f_w = {f_w:.4g} Hz (spectrum "
                  f"peak of the reference's receiver force).\n")
        head = (["setting", "role"] + [f"err {label} %" for _, label in METRICS] +
                ["energy err"] + [label for _, label in COST] + ["damping/period at f_w"])
        md.append("| " + " | ".join(head) + " |")
        md.append("|" + "---|" * len(head))
        for n in members:
            p = points[n]
            role = roles["points"][n]["role"]
            method = p["inputs"].get("integrator.method", "")
            row = {"group": g, "point": n, "setting": setting(p, group_key), "role": role,
                   "status": p["status"], "wave_frequency_Hz": f_w}
            if p["status"] == "finished":
                for k, label in METRICS:
                    row[f"error.{label}"] = rel(value(p, k), value(ref, k))
                row["energy_error"] = value(p, "max_energy_balance_over_scale")
                for k, label in COST:
                    row[label] = value(p, k)
                summary = json.loads((d / "points" / n / "summary.json").read_text())
                stats = summary.get("solver_statistics", {})
                order = int(stats.get("last_order", 2) or 2)
                steps = float(stats.get("steps", 0))
                mean_step = summary.get("final_time_s", 0) / steps if steps > 0 else 0.0
                row["damping_per_period"] = damping_per_period(method, order, f_w, mean_step)
                by_setting.setdefault(row["setting"], []).append(row)
            rows.append(row)
            cells = [row["setting"], role or ""]
            cells += [fmt(100 * row.get(f"error.{label}", float("nan")), ".2f")
                      for _, label in METRICS]
            cells += [fmt(row.get("energy_error", float("nan")), ".2e")]
            cells += [fmt(row.get(label, float("nan")), ".4g") for _, label in COST]
            cells += [fmt(row.get("damping_per_period", float("nan")), ".2e")
                      if p["status"] == "finished" else p["status"]]
            md.append("| " + " | ".join(cells) + " |")
        plot(d, g, group_key, [r for r in rows if r["group"] == g and r["status"] == "finished"])

    # The defaults: the settings within 1 % of F_R^p at every group value, cheapest first.
    groups = len(roles["groups"])
    within = []
    for s, rs in by_setting.items():
        worst = max(r["error.F_R^p"] for r in rs)
        if len(rs) == groups and worst <= 0.01:
            within.append((sum(r["wall s"] for r in rs), worst, s))
    within.sort()
    default = next((roles["points"][n] for n in roles["points"]
                    if roles["points"][n]["role"] == "default"), None)
    head = [f"# Method comparison ({sweep['sweep']})", "",
            f"Each point against the reference of its {group_key}: relative errors of the wave "
            "metrics, the energy-budget error max|energy.balance| / E_s, the cost, and the "
            "numerical damping per period of an undamped oscillation at the wave frequency f_w at "
            "the run's mean step.", "", "## Reference and check", ""] + agree_lines
    head += ["", "## Settings within 1 % of the reference's F_R^p at every value, cheapest first",
             ""]
    head += [f"- {s}: total wall {w:.4g} s, worst F_R^p error {100 * e:.3f} %"
             for w, e, s in within] or ["- none"]
    if default:
        d_setting = next(r["setting"] for r in rows if roles["points"][r["point"]]["role"] ==
                         "default")
        place = [s for _, _, s in within].index(d_setting) + 1 if d_setting in \
            [s for _, _, s in within] else None
        head += ["", f"Default ({d_setting}): " + (f"rank {place} of {len(within)} by cost "
                                                    "among those" if place else
                                                    "NOT within 1 % everywhere")]
    (d / "compare.md").write_text("\n".join(head + md) + "\n")
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in ("group", "point"), k))
    with open(d / "compare.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    print(f"compare_methods: wrote {d / 'compare.md'}", file=sys.stderr)
    return 0


def plot(d, g, group_key, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for r in rows:
        if r["role"] == "reference":
            continue
        err = max(r["error.F_R^p"], 1e-6)
        ax.loglog(r["wall s"], 100 * err, "o")
        ax.annotate(r["setting"].replace("contact_fraction", "cf"), (r["wall s"], 100 * err),
                    fontsize=6)
    ax.axhline(1.0, color="gray", ls="--", lw=0.8)
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("F_R^p error against the reference (%)")
    ax.set_title(f"{group_key.rsplit('.', 1)[-1]} = {g}")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(d / f"compare_{g}.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
