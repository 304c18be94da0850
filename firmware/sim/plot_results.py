#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Plots of an sslbpinn-sim run in the manner of the paper's figures.

Usage: plot_results.py PLOT_DATA_CSV OUT_DIR [--preset NAME]

PLOT_DATA_CSV is what `sslbpinn-sim --plots DIR` writes (DIR/plot_data.csv): one row per
(method, 10 ms block) of the first seed's runs, with the block means of the per-tick norms. The
time plots show one run per method, as the paper does; improvement_over_seeds.png shows the
difference baseline - SS-LbPINN over all seeds (mean and +- 1 sd per block), from plot_seeds.csv
beside it.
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


def first_seed(data):
    return min(s for _, s in data)


def panel(ax, data, column, ylabel, title, log=False, note_shadow=False):
    seed = first_seed(data)
    top = []
    for method in ORDER:
        if (method, seed) not in data:
            continue
        run = data[(method, seed)]
        st = dict(STYLE[method])
        label = st.pop("label")
        if note_shadow and method == "baseline":
            label += ", shadow filter (not fed back)"
        ax.plot(run["t"], run[column], label=label, **st)
        top.append(np.percentile(run[column], 99.5))
    if log:
        ax.set_yscale("log")
    elif top:
        # The first second's transient would flatten the rest: clip it (noted in the title).
        full = max(np.max(data[(m, seed)][column]) for m in ORDER if (m, seed) in data)
        lim = 1.15 * max(top)
        if full > 1.5 * lim:
            ax.set_ylim(0, lim)
            title += f"  (initial transient up to {full:.3g} clipped)"
        else:
            ax.set_ylim(0, 1.05 * full)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10, loc="left")
    ax.grid(True, which="major", alpha=0.3)
    ax.margins(x=0)


def finish(fig, axes, path, suptitle, nseeds):
    axes[-1].set_xlabel("time t [s]")
    axes[0].legend(loc="upper right", fontsize=8, framealpha=0.9)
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
    sub = f"(seed {first_seed(data)}, {plant}; 10 ms block means)"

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

    bands = os.path.join(os.path.dirname(os.path.abspath(a.csv)), "plot_seeds.csv")
    if os.path.exists(bands):
        improvement_over_seeds(bands, os.path.join(a.out_dir, "improvement_over_seeds.png"), plant)


def improvement_over_seeds(bands_csv, path, plant):
    """Mean +- sd over seeds of baseline - SS-LbPINN: above zero, SS-LbPINN has the smaller error."""
    with open(bands_csv, newline="") as f:
        rows_in = list(csv.DictReader(f))
    if not rows_in or int(rows_in[0]["seeds"]) < 2:
        return
    nseeds = int(rows_in[0]["seeds"])
    band = {k: np.array([float(r[k]) for r in rows_in]) for k in rows_in[0]}
    rows = [("M", "|M - Phi_M|_F [kg m^2]"), ("C", "|C - Phi_C|_F [kg m^2/s]"), ("F", "|F - Phi_F| [N m]"),
            ("ftilde_avg", "|f~| (qdd 10 ms avg) [N m]")]
    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 9.5), sharex=True)
    t = band["t"]
    for ax, (col, label) in zip(axes, rows):
        mean, sd = band[col + "_mean"], band[col + "_sd"]
        ax.fill_between(t, mean - sd, mean + sd, color="#2ca02c", alpha=0.25, lw=0, label="+- 1 sd over seeds")
        ax.plot(t, mean, color="#2ca02c", lw=1.0, label="mean over seeds")
        ax.axhline(0.0, color="k", lw=0.7)
        lim = np.percentile(np.abs(np.concatenate([mean - sd, mean + sd])[len(t) // 50:]), 99.5) * 1.2
        if lim > 0:
            ax.set_ylim(-lim, lim)
        ax.set_ylabel("baseline - SS-LbPINN")
        ax.set_title(f"{label}: baseline minus SS-LbPINN (> 0: SS-LbPINN smaller)", fontsize=10, loc="left")
        ax.grid(True, alpha=0.3)
        ax.margins(x=0)
    axes[-1].set_xlabel("time t [s]")
    axes[0].legend(loc="upper right", fontsize=8, framealpha=0.9)
    fig.suptitle(f"Improvement of SS-LbPINN over the baseline, {nseeds} seeds ({plant}; 10 ms block means)",
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    main()
