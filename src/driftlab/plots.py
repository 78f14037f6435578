"""Figures of a run (PNG, matplotlib's Agg backend)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from driftlab.signals import WHEEL_NAMES as WHEELS  # noqa: E402

WINDOWS = ((0, 20), (20, 40), (40, 60), (60, 80))
"""The paper's four path windows (Fig. 17), s; for circle30 only (other paths: four equal windows of the run)."""


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def windows(t: np.ndarray, paper: bool) -> tuple[tuple[float, float], ...]:
    """The paper's four 20 s windows, or four equal windows of the run."""
    if paper:
        return WINDOWS
    edges = np.linspace(float(t[0]), float(t[-1]) + (t[1] - t[0] if len(t) > 1 else 0.0), 5)
    return tuple((float(a), float(b)) for a, b in zip(edges[:-1], edges[1:]))


def plot_path(c: dict, geometry: dict, out: Path, title: str = "") -> None:
    """Path vs reference (drawn from the run's path.csv geometry), whole run and in four windows."""
    t = c["t"]
    fig, axes = plt.subplots(1, 5, figsize=(20, 4.4))
    rx, ry = geometry["x"], geometry["y"]
    axes[0].plot(rx, ry, "k--", lw=1, label="reference")
    axes[0].plot(c["x"], c["y"], "C0", lw=1.2, label="vehicle")
    axes[0].set_title("whole run")
    axes[0].legend(loc="best", fontsize=8)
    for ax, (t0, t1) in zip(axes[1:], windows(t, title.startswith("circle30 "))):
        sel = (t >= t0) & (t < t1)
        ax.plot(rx, ry, "k--", lw=1)
        if np.any(sel):
            ax.plot(c["x"][sel], c["y"][sel], "C0", lw=1.2)
        ax.set_title(f"{t0:g}-{t1:g} s")
    for ax in axes:
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("y [m]")
    fig.suptitle(title, fontsize=10)
    _save(fig, out / "path.png")


def _stacked(t: np.ndarray, series: list, path: Path, height: float, title: str = "",
             onset: float | None = None) -> None:
    """One panel per (values, y label[, references]), sharing the time axis; ``references``: a list of
    (values, label) drawn dashed on the same panel; ``onset``: the drift onset, marked on every panel."""
    fig, axes = plt.subplots(len(series), 1, figsize=(8, height), sharex=True)
    fig.suptitle(title, fontsize=9)
    for ax, (values, label, *refs) in zip(axes, series):
        ax.plot(t, values, label=label.split(" [")[0])
        for i, (ref, ref_label) in enumerate(refs[0] if refs else ()):
            ax.plot(t, np.broadcast_to(ref, t.shape), ls="--", lw=1, color=f"C{i + 1}", label=ref_label)
        if onset is not None:
            ax.axvline(onset, color="k", ls=":", lw=1, label=f"drift onset {onset:.1f} s")
        if refs or onset is not None:
            ax.legend(fontsize=7, loc="best")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    _save(fig, path)


def plot_states(c: dict, out: Path, title: str = "", metrics: dict | None = None, cfg=None) -> None:
    """Sideslip, yaw rate and speed over time, with their references where known: v_ref (the
    config's), the reference yaw rate (the controller's omega_r column, else v kappa_r), beta_ref
    where a column holds one; and the drift onset (metrics' drift_onset_time)."""
    beta_refs = [(np.degrees(c["beta_ref"]), "beta_ref")] if "beta_ref" in c else []
    if "omega_r" in c:
        omega_refs = [(c["omega_r"], "omega_r (controller)")]
    elif "kappa_r" in c:
        omega_refs = [(c["v"] * c["kappa_r"], "v kappa_r")]
    else:
        omega_refs = []
    v_refs = [(cfg.scenario.v_ref, "v_ref")] if cfg is not None else []
    onset = (metrics or {}).get("drift_onset_time")
    _stacked(c["t"], [(np.degrees(c["beta"]), "beta [deg]", beta_refs), (c["omega"], "omega [rad/s]", omega_refs),
                      (c["v"], "v [m/s]", v_refs)], out / "states.png", 7, title, onset)


def plot_errors(c: dict, out: Path, title: str = "") -> None:
    """The tracking errors: e_d of the true position, and those the controller computed where it logs
    them (e_d from its measurement on the same panel; e_phi, e_v, e_omega)."""
    measured = [(c["e_d"], "e_d (controller)")] if "e_d" in c else []
    series = [(c["e_d_true"], "e_d true [m]", measured)]
    for key, label, scale in (("e_phi", "e_phi [deg]", 180 / math.pi), ("e_v", "e_v [m/s]", 1.0), ("e_omega", "e_omega [rad/s]", 1.0)):
        if key in c:
            series.append((c[key] * scale, label))
    if len(series) == 1:
        series.append((np.degrees(c["beta"]), "beta [deg]"))
    _stacked(c["t"], series, out / "errors.png", 2 + 1.6 * len(series), title)


def plot_commands(c: dict, out: Path, title: str = "") -> None:
    """Steering angle and torque commands (the paper's Fig. 19)."""
    t = c["t"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    fig.suptitle(title, fontsize=9)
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



def plot_utilization(c: dict, out: Path, title: str = "") -> None:
    """Tire utilization |F| / (mu Fz) of each axle (the paper's Fig. 20) and, where the plant has
    wheels, of each wheel (an axle's figure can hide a wheel near its limit)."""
    t = c["t"]
    fig, ax = plt.subplots(figsize=(8, 3.8))
    fig.suptitle(title, fontsize=9)
    ax.plot(t, c["util_f"], label="front axle", lw=1.6)
    ax.plot(t, c["util_r"], label="rear axle", lw=1.6)
    if all(f"util_{w}" in c for w in WHEELS):
        for i, w in enumerate(WHEELS):
            ax.plot(t, c[f"util_{w}"], lw=0.8, ls="--", color=f"C{i + 2}", label=f"wheel {w}")
    ax.axhline(0.8, color="k", ls=":", lw=1, label="80 %")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("utilization [-]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=7, ncol=4, loc="lower right")
    ax.grid(alpha=0.3)
    _save(fig, out / "utilization.png")


def plot_forces(c: dict, out: Path, title: str = "") -> None:
    """Commanded vs actual body-frame axle forces (the paper's Fig. 12); only for a controller that logs F*_cmd."""
    if "FXf_cmd" not in c:
        return
    t = c["t"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    fig.suptitle(title, fontsize=9)
    for ax, name in zip(axes.ravel(), ("FXf", "FXr", "FYf", "FYr")):
        ax.plot(t, c[name + "_cmd"], label="commanded")
        ax.plot(t, c[name], label="actual", alpha=0.8)
        ax.set_ylabel(f"{name} [N]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    _save(fig, out / "forces.png")


def plot_wheels(c: dict, out: Path, title: str = "") -> None:
    """Per-wheel slip ratio, slip angle, utilization and normal load (double-track plant only)."""
    t = c["t"]
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    fig.suptitle(title, fontsize=9)
    for ax, (key, label, scale) in zip(axes, (("kappa", "slip ratio [-]", 1.0), ("alpha", "slip angle [deg]", 180 / math.pi),
                                              ("util", "utilization [-]", 1.0), ("Fz", "normal load [N]", 1.0))):
        for w in WHEELS:
            ax.plot(t, c[f"{key}_{w}"] * scale, label=w, lw=1)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=4)
    axes[-1].set_xlabel("t [s]")
    _save(fig, out / "wheels.png")


FIGURES = ("path.png", "states.png", "errors.png", "commands.png", "utilization.png", "forces.png", "wheels.png")
"""Every figure a run may have (forces: a controller that logs F*_cmd; wheels: a plant with wheels)."""


def plot_run(c: dict, geometry: dict, title: str, out: Path, metrics: dict | None = None, cfg=None) -> None:
    """Every figure of a run into folder ``out``, each titled ``title`` (results.run_title);
    ``geometry``: the path's sampled x, y (path.csv); ``metrics``, ``cfg``: for the states' references."""
    out = Path(out)
    plot_path(c, geometry, out, title)
    plot_states(c, out, title, metrics, cfg)
    plot_errors(c, out, title)
    plot_commands(c, out, title)
    plot_utilization(c, out, title)
    plot_forces(c, out, title)
    if "kappa_fl" in c:
        plot_wheels(c, out, title)
    if "mu_est" in c:
        plot_friction(c, out / "friction.png", title, None if cfg is None else cfg.vehicle.mu)


def plot_friction(c: dict, path: Path, title: str = "", mu_road: float | None = None) -> None:
    """Not in the paper: the online road-mu estimate (estimator kind friction) and its +-2 sd band against the
    truth (the ``mu_road`` column where the road varies, else ``mu_road``, the config's vehicle.mu), and when
    an axle was past the excitation gate."""
    t = c["t"]
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 4.6), sharex=True, gridspec_kw={"height_ratios": (3, 1)})
    fig.suptitle(title, fontsize=9)
    lo, hi = c["mu_est"] - 2.0 * c["mu_sd"], c["mu_est"] + 2.0 * c["mu_sd"]
    ax.fill_between(t, lo, hi, color="C0", alpha=0.2, lw=0, label="estimate +-2 sd")
    ax.plot(t, c["mu_est"], "C0", lw=1.2, label="estimate")
    truth = c.get("mu_road", None if mu_road is None else np.full(len(t), mu_road))
    if truth is not None:
        ax.plot(t, truth, "k--", lw=1, label="road (truth)")
    ax.set_ylabel("mu [-]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    exc = c["mu_excited"]
    bx.step(t, np.bitwise_and(exc.astype(int), 1), "C1", where="post", lw=1, label="front past the gate")
    bx.step(t, np.bitwise_and(exc.astype(int), 2) / 2 + 0.02, "C2", where="post", lw=1, label="rear past the gate")
    bx.set_ylim(-0.1, 1.15)
    bx.set_yticks((0, 1), ("no", "yes"))
    bx.set_ylabel("excited")
    bx.set_xlabel("t [s]")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7, loc="best")
    _save(fig, path)
