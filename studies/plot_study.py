#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""The figure of an sslbpinn-sim study: SS-LbPINN's improvement over the baseline against one axis.

Usage: plot_study.py STATISTICS_CSV OUT_PNG --x AXIS [--metrics C,F] [--title TEXT] [--log-x]

STATISTICS_CSV is what `sslbpinn-sim study` (or `merge`) writes (DIR/statistics.csv): one row
per point and metric. One panel per metric: the mean per-seed improvement (baseline - SS-LbPINN)
/ baseline in % with its 95 % t interval as a band, and the improvement of the means as markers;
points where runs diverged say how many (baseline / SS-LbPINN), whose pairs are left out.
Points that differ in other axes than AXIS are drawn as separate lines, labelled by those axes.
"""
import argparse
import csv
import math
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as exc:  # the C++ side checks first; this is for direct use
    sys.exit(f"plot_study.py needs matplotlib ({exc}); install python3-matplotlib")

LABELS = {
    "e": "tracking |e| [rad]",
    "tau": "effort |tau| [N m]",
    "ftilde": "|f~| (plant qdd)",
    "ftilde_avg": "|f~| (qdd 10 ms avg)",
    "ftilde_des": "|f~| (qdd_d)",
    "M": "|M - Phi_M|_F",
    "C": "|C - Phi_C|_F",
    "F": "|F - Phi_F|",
    "Etilde": "|Etilde|",
    "skew": "|skew residual|",
}


def number(text):
    return float(text) if text not in ("", None) else math.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("statistics")
    ap.add_argument("out")
    ap.add_argument("--x", required=True, help="the axis along x (its column name)")
    ap.add_argument("--metrics", default="ftilde,M,C,F")
    ap.add_argument("--title", default="")
    ap.add_argument("--log-x", action="store_true")
    a = ap.parse_args()

    with open(a.statistics, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        columns = reader.fieldnames or []
    if a.x not in columns:
        sys.exit(f"plot_study.py: no axis {a.x!r} in {a.statistics}")
    # Axes are the column pairs NAME, NAME:x before "metric".
    axes = [c for c in columns[1 : columns.index("metric")] if not c.endswith(":x")]
    others = [c for c in axes if c != a.x]
    metrics = [m for m in a.metrics.split(",") if m]

    cols = 2 if len(metrics) > 2 else len(metrics)
    nrows = (len(metrics) + cols - 1) // cols
    fig, panels = plt.subplots(nrows, cols, figsize=(5.0 * cols, 3.4 * nrows), squeeze=False)
    flat = [ax for row in panels for ax in row]
    for ax in flat[len(metrics):]:
        ax.set_visible(False)
    for ax, metric in zip(flat, metrics):
        series = {}
        for r in rows:
            if r["metric"] != metric:
                continue
            key = ", ".join(f"{o} = {r[o]}" for o in others)
            series.setdefault(key, []).append(r)
        for key, rs in sorted(series.items()):
            rs.sort(key=lambda r: number(r[a.x + ":x"]))
            x = [number(r[a.x + ":x"]) for r in rs]
            mean = [number(r["improvement_mean"]) for r in rs]
            low = [number(r["improvement_ci_low"]) for r in rs]
            high = [number(r["improvement_ci_high"]) for r in rs]
            of_means = [number(r["improvement_of_means"]) for r in rs]
            (line,) = ax.plot(x, mean, marker="o", ms=3.5, lw=1.3, label=(key or "per seed") + " (95 % CI)")
            ax.fill_between(x, low, high, color=line.get_color(), alpha=0.2, lw=0)
            ax.plot(x, of_means, ls="none", marker="x", ms=5, color=line.get_color(),
                    label="of the means" if not key else None)
            # Points where some runs diverged: their pairs are left out of the statistics.
            for xi, yi, r in zip(x, mean, rs):
                lost = int(r["diverged_baseline"]) + int(r["diverged_sslbpinn"])
                if lost and math.isfinite(yi):
                    ax.annotate(f"diverged: {r['diverged_baseline']} / {r['diverged_sslbpinn']}", (xi, yi),
                                textcoords="offset points", xytext=(4, 6), fontsize=6.5, color="0.3")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xlabel(a.x)
        if a.log_x:
            ax.set_xscale("log")
        ax.set_ylabel("improvement [%]")
        ax.set_title(LABELS.get(metric, metric), fontsize=10)
        ax.grid(True, alpha=0.3)
    flat[0].legend(fontsize=7)
    if a.title:
        fig.suptitle(a.title, fontsize=11)
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)


if __name__ == "__main__":
    main()
