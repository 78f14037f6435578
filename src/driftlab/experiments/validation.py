"""Model validation (the paper's Table 3, 'Model error analysis') and the controller's tire fitted to the plant's.

``validate-model``: the paper's open-loop double-step test run on the double-track
plant, the same steering and torque fed to the 3-DoF model (eq. 1-3, the nominal
plant), and the errors of the 3-DoF model's beta, omega, v against the plant's.

The paper says only: "at 1 second, the front and rear wheels were steered oppositely
via a step input; at 2.5 seconds, a counter-steering step input was applied to the
front wheels, rapidly inducing drift", with driving torque. driftlab's profile
(:class:`DoubleStepProfile`, docs/model-validation.md): from 10 m/s, constant axle
torques from t = 0 (front 50 N m, rear 200 N m); at 1 s delta_f = +6.5 deg,
delta_r = -6.5 deg; at 2.5 s delta_f = -9 deg (counter-steer), delta_r stays; 5 s in all.
Larger steps spin the double-track plant (beta through 90 deg), which no 3-DoF model follows.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from driftlab.config import Config
from driftlab.signals import ActuatorCommand, Measurement

from driftlab.paper import MODEL_VALIDATION as PAPER_TABLE3


@dataclass(frozen=True)
class DoubleStepProfile:
    """The open-loop double-step input of the model validation."""

    v0: float = 10.0
    """Initial speed, m/s."""
    torque_f: float = 50.0
    """Front axle drive torque from t = 0, N m."""
    torque_r: float = 200.0
    """Rear axle drive torque from t = 0, N m."""
    t_step1: float = 1.0
    """First step: front and rear steered opposite, s."""
    delta1_deg: float = 6.5
    """First step amplitude: delta_f = +delta1, delta_r = -delta1, deg."""
    t_step2: float = 2.5
    """Second step: counter-steer on the front, s."""
    delta2_deg: float = -9.0
    """Front steering after the second step, deg."""
    duration: float = 5.0
    """Length of the test, s."""

    def command(self, t: float) -> ActuatorCommand:
        d1 = math.radians(self.delta1_deg)
        if t < self.t_step1:
            df, dr = 0.0, 0.0
        elif t < self.t_step2:
            df, dr = d1, -d1
        else:
            df, dr = math.radians(self.delta2_deg), -d1
        return ActuatorCommand(df, dr, self.torque_f, self.torque_r)


def _simulate_open_loop(plant, profile: DoubleStepProfile, dt: float) -> dict[str, np.ndarray]:
    plant.reset(Measurement(0.0, 0.0, 0.0, 0.0, 0.0, profile.v0))
    n = int(round(profile.duration / dt))
    out = np.empty((n + 1, 11))
    for k in range(n + 1):
        t = k * dt
        m = plant.measure()
        cmd = profile.command(t)
        if k < n:
            plant.advance(cmd, dt)
            f = plant.axle_forces()  # over [t, t + dt], at its end
        out[k] = (t, m.beta, m.omega, m.v, m.x, m.y, cmd.delta_f, f.FXf, f.FXr, f.FYf, f.FYr)
    names = ("t", "beta", "omega", "v", "x", "y", "delta_f", "FXf", "FXr", "FYf", "FYr")
    return {name: out[:, i] for i, name in enumerate(names)}


def replay_forces(ref: dict[str, np.ndarray], cfg: Config, substeps: int = 10) -> dict[str, np.ndarray]:
    """Eq. 1 driven by the plant's own body-frame axle forces (the paper's Fig. 15 -> Fig. 16).

    The forces logged for each interval are held over it; RK4 with ``substeps`` per interval.
    This tests the dynamics model alone, with no tire model in between.
    """
    from driftlab.models.bicycle import body_rates

    veh = cfg.vehicle
    t = ref["t"]
    x = np.array((ref["beta"][0], ref["omega"][0], ref["v"][0]))
    out = np.empty((len(t), 3))
    out[0] = x
    for k in range(len(t) - 1):
        # Forces at the interval's two ends, averaged (trapezoid in time).
        j = max(k - 1, 0)
        F = tuple(0.5 * (ref[n][j] + ref[n][k]) for n in ("FXf", "FXr", "FYf", "FYr"))
        h = (t[k + 1] - t[k]) / substeps

        def rhs(s):
            return np.array(body_rates(s[0], s[1], s[2], *F, veh.m, veh.Iz, veh.a, veh.b))

        for _ in range(substeps):
            k1 = rhs(x)
            k2 = rhs(x + 0.5 * h * k1)
            k3 = rhs(x + 0.5 * h * k2)
            k4 = rhs(x + h * k3)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = x
    return {"t": t, "beta": out[:, 0], "omega": out[:, 1], "v": out[:, 2]}


def error_stats(model: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    """RMSE and max absolute error of ``model`` against ``reference``."""
    e = np.asarray(model) - np.asarray(reference)
    return {"rmse": float(np.sqrt(np.mean(e ** 2))), "max_error": float(np.max(np.abs(e)))}


def validate_model(cfg: Config, out_dir: str | Path | None = None, profile: DoubleStepProfile = DoubleStepProfile(),
                   plots: bool = True) -> dict:
    """Run the double-step test on both models; return (and write) the Table 3 metrics.

    The reference is the double-track plant (its [plant] parameters if the config's plant is
    the double-track one, else their defaults); the model under test is the 3-DoF bicycle
    with the config's simplified tire ([tire] B, C per axle). Sampled every 10 ms.
    """
    from driftlab.plants.double_track import DoubleTrackParams, DoubleTrackPlant
    from driftlab.plants.nominal import NominalPlant

    dt = 0.01
    dt_params = cfg.plant.params if isinstance(cfg.plant.params, DoubleTrackParams) else DoubleTrackParams()
    ref = _simulate_open_loop(DoubleTrackPlant(cfg.vehicle, dt_params), profile, dt)
    mod = _simulate_open_loop(NominalPlant(cfg.vehicle, cfg.tire), profile, dt)
    rep = replay_forces(ref, cfg)

    def table(m: dict) -> dict:
        return {"beta_deg": error_stats(np.degrees(m["beta"]), np.degrees(ref["beta"])),
                "omega": error_stats(m["omega"], ref["omega"]), "v": error_stats(m["v"], ref["v"])}

    metrics = {
        **table(mod),
        "forces_replay": table(rep),
        "paper": PAPER_TABLE3,
        "profile": profile.__dict__,
        "tire": dataclasses.asdict(cfg.tire),
    }
    if out_dir is not None:
        from driftlab.results import atomic_dir, write_json, write_timeseries

        with atomic_dir(out_dir) as tmp:
            write_json(tmp / "metrics.json", metrics)
            cols = {"t": ref["t"]}
            for k in ("beta", "omega", "v"):
                cols[f"{k}_plant"] = ref[k]
                cols[f"{k}_model"] = mod[k]
                cols[f"{k}_forces_replay"] = rep[k]
            write_timeseries(tmp / "timeseries.csv", cols)
            from driftlab.config import config_to_toml

            (tmp / "config.toml").write_text(config_to_toml(cfg), encoding="utf-8")
            if plots:
                _plot(ref, mod, rep, metrics, tmp / "model_validation.png", profile)
    return metrics


def _plot(ref: dict, mod: dict, rep: dict, metrics: dict, path: Path,
          profile: DoubleStepProfile = DoubleStepProfile()) -> None:
    """The inputs both models get (steering steps, constant torques) over the three states they answer with."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(8, 9.5), sharex=True, height_ratios=(0.7, 1, 1, 1))
    cmds = [profile.command(float(t)) for t in ref["t"]]
    axes[0].step(ref["t"], [math.degrees(c.delta_f) for c in cmds], where="post", label="delta_f")
    axes[0].step(ref["t"], [math.degrees(c.delta_r) for c in cmds], where="post", label="delta_r")
    axes[0].set_ylabel("steering [deg]")
    axes[0].set_title(f"inputs, open loop: steering steps; axle torques constant, front {profile.torque_f:g} N m, "
                      f"rear {profile.torque_r:g} N m; from {profile.v0:g} m/s", fontsize=9)
    axes[0].legend(fontsize=8, loc="lower left")
    axes[0].grid(alpha=0.3)
    for ax, key, scale, label in zip(axes[1:], ("beta", "omega", "v"), (180.0 / math.pi, 1.0, 1.0),
                                     ("beta [deg]", "omega [rad/s]", "v [m/s]")):
        ax.plot(ref["t"], ref[key] * scale, label="double-track plant")
        ax.plot(mod["t"], mod[key] * scale, "--", label="3-DoF model, same steering and torque (eq. 1-3)")
        ax.plot(rep["t"], rep[key] * scale, ":", label="eq. 1 driven by the plant's axle forces")
        mk = "beta_deg" if key == "beta" else key
        ax.set_title(f"{label}: 3-DoF model vs the plant, RMSE {metrics[mk]['rmse']:.3g}, max {metrics[mk]['max_error']:.3g}", fontsize=9)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table3_markdown(metrics: dict) -> str:
    """The paper's Table 3 layout with the paper's values beside driftlab's two comparisons."""
    rows = [("Sideslip angle (deg)", "beta_deg"), ("Yaw rate (rad/s)", "omega"), ("Vehicle velocity (m/s)", "v")]
    lines = ["| State variable | RMSE (paper) | RMSE, eq. 1-3 same inputs | RMSE, eq. 1 plant forces "
             "| Max error (paper) | Max, eq. 1-3 same inputs | Max, eq. 1 plant forces |",
             "|---|---|---|---|---|---|---|"]
    for label, key in rows:
        p, d, f = PAPER_TABLE3[key], metrics[key], metrics["forces_replay"][key]
        lines.append(f"| {label} | {p['rmse']} | {d['rmse']:.3f} | {f['rmse']:.3f} | {p['max_error']} | "
                     f"{d['max_error']:.3f} | {f['max_error']:.3f} |")
    return "\n".join(lines)
