"""The report's own figures (the run folders' figures are :mod:`driftlab.plots`')."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _fig_setup():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fig_prediction(pc: dict, out: Path, title: str) -> None:
    plt = _fig_setup()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.plot(pc["t"], pc["pred"], "C1o-", ms=3, label=f"predicted at t = {pc['t0']:g} s")
    ax.plot(pc["t"], pc["meas"], "C0s-", ms=3, label="measured")
    ax.plot([pc["t0"]], [pc["e_d0"]], "k*", ms=9, label="e_d at prediction time")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("e_d [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_ablation(runs: dict[str, dict], out: Path, title: str) -> None:
    plt = _fig_setup()
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for mode, run in runs.items():
        c = run["c"]
        axes[0].plot(c["t"], c["e_d"], label=mode, lw=1)
        axes[1].plot(c["t"], c["omega"], lw=1)
        axes[2].plot(c["t"], c["FYf_cmd"], lw=1)
        axes[3].plot(c["t"], c["FYr_cmd"], lw=1)
    for ax, lab in zip(axes, ("e_d [m]", "omega [rad/s]", "FYf_cmd [N]", "FYr_cmd [N]")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_lateral_forces(c: dict, out: Path, title: str) -> None:
    plt = _fig_setup()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, name in zip(axes, ("FYf", "FYr")):
        ax.plot(c["t"], c[name + "_cmd"], label="commanded (MPC)", lw=1.2)
        ax.plot(c["t"], c[name], label="actual (plant)", lw=1, alpha=0.85)
        ax.set_ylabel(f"{name} [N]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_phases(c: dict, ph: dict, out: Path, title: str, t_max: float = 25.0) -> None:
    plt = _fig_setup()
    sel = c["t"] <= t_max
    t = c["t"][sel]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    axes[0].plot(t, np.degrees(c["delta_f"][sel]), label="delta_f")
    axes[0].plot(t, np.degrees(c["delta_r"][sel]), label="delta_r")
    axes[0].set_ylabel("steering [deg]")
    axes[1].plot(t, c["torque_f"][sel], label="torque_f")
    axes[1].plot(t, c["torque_r"][sel], label="torque_r")
    axes[1].set_ylabel("axle torque [N m]")
    axes[2].plot(t, np.degrees(c["beta"][sel]), label="beta [deg]")
    axes[2].plot(t, 100 * c["omega"][sel], label="100 omega [rad/s]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        for i, key in enumerate(("phase1", "phase2", "phase3")):
            if ph.get(key) is not None:
                ax.axvline(ph[key], color=f"C{i + 2}", ls="--", lw=1, label=f"phase {i + 1} start" if ax is axes[0] else None)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_spiral_errors(runs: dict[str, dict], out: Path) -> None:
    plt = _fig_setup()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for plant, run in runs.items():
        c = run["c"]
        axes[0].plot(c["t"], c["e_d"], label=plant, lw=1)
        axes[1].plot(c["t"], np.degrees(c["e_phi"]), lw=1)
    axes[0].set_ylabel("e_d [m]")
    axes[1].set_ylabel("e_phi [deg]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)

