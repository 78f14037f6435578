"""Figures of a run (PNG, matplotlib's Agg backend)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from driftlab.paths import make_path  # noqa: E402

WINDOWS = ((0, 20), (20, 40), (40, 60), (60, 80))
"""The paper's four path windows (Fig. 17), s."""


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_path(c: dict, scenario: str, out: Path) -> None:
    """Path vs reference, whole run and in the paper's four 20 s windows."""
    path = make_path(scenario)
    t = c["t"]
    fig, axes = plt.subplots(1, 5, figsize=(20, 4.4))
    s_max = None if math.isinf(path.length) else float(np.max(np.cumsum(np.hypot(np.diff(c["x"]), np.diff(c["y"]))))) + 20
    rx, ry = path.sample(s_max)
    axes[0].plot(rx, ry, "k--", lw=1, label="reference")
    axes[0].plot(c["x"], c["y"], "C0", lw=1.2, label="vehicle")
    axes[0].set_title("whole run")
    axes[0].legend(loc="best", fontsize=8)
    for ax, (t0, t1) in zip(axes[1:], WINDOWS):
        sel = (t >= t0) & (t < t1)
        ax.plot(rx, ry, "k--", lw=1)
        if np.any(sel):
            ax.plot(c["x"][sel], c["y"][sel], "C0", lw=1.2)
        ax.set_title(f"{t0}-{t1} s")
    for ax in axes:
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("y [m]")
    _save(fig, out / "path.png")


def _stacked(t: np.ndarray, series: list[tuple[np.ndarray, str]], path: Path, height: float) -> None:
    """One panel per (values, y label), sharing the time axis."""
    fig, axes = plt.subplots(len(series), 1, figsize=(8, height), sharex=True)
    for ax, (values, label) in zip(axes, series):
        ax.plot(t, values)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    _save(fig, path)


def plot_states(c: dict, out: Path) -> None:
    """Sideslip, yaw rate and speed over time."""
    _stacked(c["t"], [(np.degrees(c["beta"]), "beta [deg]"), (c["omega"], "omega [rad/s]"), (c["v"], "v [m/s]")],
             out / "states.png", 7)


def plot_errors(c: dict, out: Path) -> None:
    """Lateral and course-angle errors."""
    _stacked(c["t"], [(c["e_d"], "e_d [m]"), (np.degrees(c["e_phi"]), "e_phi [deg]")], out / "errors.png", 5)


def plot_commands(c: dict, out: Path) -> None:
    """Steering angle and torque commands (the paper's Fig. 19)."""
    t = c["t"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    axes[0].plot(t, np.degrees(c["delta_f"]), label="front")
    axes[0].plot(t, np.degrees(c["delta_r"]), label="rear")
    axes[0].set_ylabel("steering [deg]")
    axes[0].legend(fontsize=8)
    axes[1].plot(t, c["torque_f"], label="front")
    axes[1].plot(t, c["torque_r"], label="rear")
    axes[1].set_ylabel("axle torque [N m]")
    axes[1].set_xlabel("t [s]")
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    _save(fig, out / "commands.png")


def plot_utilization(c: dict, out: Path) -> None:
    """Tire utilization |F| / (mu Fz) of each axle (the paper's Fig. 20)."""
    t = c["t"]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, c["util_f"], label="front")
    ax.plot(t, c["util_r"], label="rear")
    ax.axhline(0.8, color="k", ls=":", lw=1, label="80 %")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("utilization [-]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, out / "utilization.png")


def plot_forces(c: dict, out: Path) -> None:
    """Commanded vs actual body-frame axle forces (the paper's Fig. 12)."""
    t = c["t"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for ax, name in zip(axes.ravel(), ("FXf", "FXr", "FYf", "FYr")):
        ax.plot(t, c[name + "_cmd"], label="commanded")
        ax.plot(t, c[name], label="actual", alpha=0.8)
        ax.set_ylabel(f"{name} [N]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    _save(fig, out / "forces.png")


def plot_wheels(c: dict, out: Path) -> None:
    """Per-wheel slip ratio, slip angle, utilization and normal load (double-track plant only)."""
    wheels = ("fl", "fr", "rl", "rr")
    t = c["t"]
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for ax, (key, label, scale) in zip(axes, (("kappa", "slip ratio [-]", 1.0), ("alpha", "slip angle [deg]", 180 / math.pi),
                                              ("util", "utilization [-]", 1.0), ("Fz", "normal load [N]", 1.0))):
        for w in wheels:
            ax.plot(t, c[f"{key}_{w}"] * scale, label=w, lw=1)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=4)
    axes[-1].set_xlabel("t [s]")
    _save(fig, out / "wheels.png")


def plot_run(c: dict, cfg, scenario: str, out: Path) -> None:
    """Every figure of a run into folder ``out``."""
    out = Path(out)
    plot_path(c, scenario, out)
    plot_states(c, out)
    plot_errors(c, out)
    plot_commands(c, out)
    plot_utilization(c, out)
    plot_forces(c, out)
    if "kappa_fl" in c:
        plot_wheels(c, out)
