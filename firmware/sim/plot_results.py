#!/usr/bin/python3
"""Plots of an sslbpinn-sim run in the manner of the paper's figures.

Usage: plot_results.py PLOT_DATA_CSV OUT_DIR [--preset NAME]

PLOT_DATA_CSV is what `sslbpinn-sim --plots DIR` writes (DIR/plot_data.csv): one row per
(method, seed, 10 ms block) with the block means of the per-tick norms. The lines show the first
seed in the file; the shaded band is the range over all seeds.
"""
import argparse
import csv
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as exc:  # the C++ side checks first; this is for direct use
    sys.exit(f"plot_results.py needs matplotlib and numpy ({exc}); install python3-matplotlib")

STYLE = {
    "baseline": dict(color="#1f77b4", label="baseline (Lb-PINN)", lw=1.1, ls="--"),
    "sslbpinn": dict(color="#d62728", label="SS-LbPINN (developed)", lw=1.1, ls="-"),
}
ORDER = ["baseline", "sslbpinn"]


def load(path):
    runs = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (row.pop("method"), int(row.pop("seed")))
            runs.setdefault(key, []).append({k: float(v) for k, v in row.items()})
    data = {}
    for key, rows in runs.items():
        data[key] = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    return data


def series(data, method, column):
    """(t, first-seed values, lower band, upper band) for one method; None if absent."""
    seeds = sorted(s for m, s in data if m == method)
    if not seeds:
        return None
    t = data[(method, seeds[0])]["t"]
    stack = np.vstack([data[(method, s)][column] for s in seeds])
    return t, data[(method, seeds[0])][column], stack.min(axis=0), stack.max(axis=0), seeds


def panel(ax, data, column, ylabel, title, log=False, note_shadow=False):
    for method in ORDER:
        s = series(data, method, column)
        if s is None:
            continue
        t, first, lo, hi, seeds = s
        st = dict(STYLE[method])
        label = st.pop("label")
        if note_shadow and method == "baseline":
            label += ", shadow filter (not fed back)"
        if len(seeds) > 1:
            ax.fill_between(t, lo, hi, color=st["color"], alpha=0.15, lw=0)
        ax.plot(t, first, label=f"{label}, seed {seeds[0]}", **st)
    if log:
        ax.set_yscale("log")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10, loc="left")
    ax.grid(True, which="major", alpha=0.3)
    ax.margins(x=0)


def finish(fig, axes, path, suptitle, nseeds):
    axes[-1].set_xlabel("time t [s]")
    handles, labels = axes[0].get_legend_handles_labels()
    if nseeds > 1:
        from matplotlib.patches import Patch

        handles.append(Patch(color="0.6", alpha=0.3))
        labels.append(f"range over {nseeds} seeds")
    axes[0].legend(handles, labels, loc="upper right", fontsize=8, framealpha=0.9)
    fig.suptitle(suptitle, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("out_dir")
    ap.add_argument("--preset", default="model")
    a = ap.parse_args()
    data = load(a.csv)
    if not data:
        sys.exit(f"{a.csv}: no rows")
    os.makedirs(a.out_dir, exist_ok=True)
    nseeds = len({s for _, s in data})
    plant = "plant without Coulomb friction" if a.preset == "paper-levels" else "plant as stated"
    sub = f"({plant}; 10 ms block means)"

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    panel(axes[0], data, "e", "|e| [rad]", "Tracking error |q - q_d|", log=True)
    panel(axes[1], data, "tau", "|tau| [N m]", "Control effort |tau|")
    finish(fig, axes, os.path.join(a.out_dir, "tracking_error.png"), f"Tracking {sub}", nseeds)

    fig, axes = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True)
    panel(axes[0], data, "M", "|M - Phi_M|_F [kg m^2]", "Inertia estimate error |M - Phi_M|_F")
    panel(axes[1], data, "C", "|C - Phi_C|_F [kg m^2/s]", "Coriolis/centripetal estimate error |C - Phi_C|_F")
    panel(axes[2], data, "F", "|F - Phi_F| [N m]", "Friction estimate error |F - Phi_F|")
    finish(fig, axes, os.path.join(a.out_dir, "approximation_errors.png"),
           f"Individual function approximation errors {sub}", nseeds)

    fig, axes = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True)
    panel(axes[0], data, "ftilde_avg", "|f~| [N m]", "|f~| with qdd averaged over 10 ms")
    panel(axes[1], data, "ftilde", "|f~| [N m]", "|f~| with the plant's instantaneous qdd (chatters with sgn(r))")
    panel(axes[2], data, "ftilde_des", "|f~| [N m]", "|f~| with the desired qdd_d")
    finish(fig, axes, os.path.join(a.out_dir, "ftilde.png"),
           "Overall function approximation error f~ = (M - Phi_M) qdd + (C - Phi_C) qd + (F - Phi_F)\n" + sub,
           nseeds)

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    panel(axes[0], data, "Etilde", "|Etilde| [kg m^2/s]", "Skew-symmetric prediction error |Etilde|",
          log=True, note_shadow=True)
    panel(axes[1], data, "skew", "|residual| [kg m^2/s]",
          "Skew residual (xi^T kron xi^T)((dPhi_M/dx) qd - 2 Phi_C), zero for a skew-consistent model", log=True)
    finish(fig, axes, os.path.join(a.out_dir, "etilde.png"), f"Prediction error {sub}", nseeds)


if __name__ == "__main__":
    main()
