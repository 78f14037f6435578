"""Closed loop: plant -> measurement -> controller -> command -> plant, one controller step at a time.

The result is a labelled record (:class:`SimResult`): named columns, metrics,
the resolved config. :func:`save_result` writes it as CSV + JSON + TOML into a
folder atomically (a temporary sibling folder renamed into place).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from collections import deque

from driftlab.config import Config, LimitsParams, MeasurementParams
from driftlab.control.hierarchical import HierarchicalController
from driftlab.errors import DriftlabInputError
from driftlab.paths import Path, make_path
from driftlab.plants.base import ActuatorCommand, Measurement, Plant

PLANT_NAMES = ("nominal", "double-track")

COLUMNS = ("t", "x", "y", "psi", "beta", "omega", "v", "e_d", "e_phi", "e_v", "e_omega",
           "delta_f", "delta_r", "torque_f", "torque_r", "FXf_cmd", "FXr_cmd", "FYf_cmd", "FYr_cmd",
           "FXf", "FXr", "FYf", "FYr", "util_f", "util_r", "e_d_true")
"""The timeseries.csv columns, one row per controller step, SI units and radians.

Row k: the true state at t_k; the errors e_* as the controller computed them at t_k from
its (possibly noisy) measurement; F*_cmd the MPC's commanded body forces at t_k;
delta_*, torque_* the command applied over [t_k, t_k + T] (after any actuator delay);
F* and util_* the plant's axle forces and utilizations at the end of that interval, i.e.
what the applied command produced; e_d_true the lateral error of the true position
(equal to e_d without measurement noise).
"""

MAX_STEPS = 2_000_000
"""Longest run in controller steps (the log is held in memory: 2e6 x 26 floats = 416 MB)."""

STEADY_WINDOW = 20.0
"""Seconds at the end of a run over which the steady-state metrics are averaged."""


@dataclass
class SimResult:
    """A closed-loop run: columns keyed by name, metrics, and what produced them."""

    columns: dict[str, np.ndarray]
    metrics: dict
    config: Config
    scenario: str
    plant: str
    predictions: dict[float, np.ndarray] = field(default_factory=dict)
    """MPC predicted outputs (Np, 4) at selected times, keyed by time, s."""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]


def make_plant(name: str, cfg: Config) -> Plant:
    """The plant called ``name`` (``nominal`` or ``double-track``) built from ``cfg``."""
    if name == "nominal":
        from driftlab.plants.nominal import NominalPlant

        return NominalPlant(cfg.vehicle, cfg.tire, cfg.plant)
    if name == "double-track":
        from driftlab.plants.double_track import DoubleTrackPlant

        return DoubleTrackPlant(cfg.vehicle, cfg.plant)
    raise DriftlabInputError(f"unknown plant {name!r}; known: {', '.join(PLANT_NAMES)}")


class _Progress:
    """A one-line progress bar on a terminal; silent otherwise."""

    def __init__(self, total: int, enabled: bool | None = None):
        self.total = total
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._last = -1

    def update(self, i: int) -> None:
        if not self.enabled:
            return
        pct = int(100 * (i + 1) / self.total)
        if pct != self._last:
            self._last = pct
            bar = "#" * (pct // 4)
            sys.stderr.write(f"\r[{bar:<25}] {pct:3d}%")
            if i + 1 == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


def simulate(cfg: Config, scenario: str, plant_name: str = "nominal", duration: float | None = None,
             progress: bool | None = None, prediction_times: tuple[float, ...] = (40.0,)) -> SimResult:
    """Run the paper's controller in closed loop.

    Parameters
    ----------
    cfg : the resolved configuration (``mpc.compensation`` selects the error compensation).
    scenario : path name, ``circle30`` or ``spiral``.
    plant_name : ``nominal`` or ``double-track``.
    duration : simulated seconds; None takes ``scenario.duration`` or, if that is 0, the path's default.
    progress : show a progress bar (None: only on a terminal).
    prediction_times : times (s) at which to keep the MPC's horizon prediction.
    """
    path = make_path(scenario)
    if duration is None:
        duration = cfg.scenario.duration or path.default_duration
    if not (duration > 0 and math.isfinite(duration)):
        raise DriftlabInputError(f"duration must be a positive number of seconds, got {duration}")
    steps = round(duration / cfg.mpc.T)
    if steps < 1:
        raise DriftlabInputError(f"duration {duration} s is shorter than one controller step (mpc.T = {cfg.mpc.T} s)")
    if steps > MAX_STEPS:
        raise DriftlabInputError(f"duration {duration} s is {steps} controller steps; at most {MAX_STEPS} are allowed")
    plant = make_plant(plant_name, cfg)
    ctrl = HierarchicalController(cfg, path)
    return run_loop(cfg, path, plant, ctrl, duration, progress, prediction_times)


def run_loop(cfg: Config, path: Path, plant: Plant, ctrl: HierarchicalController, duration: float,
             progress: bool | None = None, prediction_times: tuple[float, ...] = ()) -> SimResult:
    """The loop itself: measure, control, log, advance."""
    T = cfg.mpc.T
    n = int(round(duration / T))
    plant.reset(Measurement(0.0, 0.0, 0.0, 0.0, 0.0, cfg.scenario.v_ref))
    ctrl.reset()
    log = np.full((n, len(COLUMNS)), np.nan)
    extra_log: dict[str, list[float]] = {}
    step_us = np.empty(n)
    qp_iters = np.empty(n)
    predictions: dict[float, np.ndarray] = {}
    pred_steps = {int(round(tp / T)): tp for tp in prediction_times}
    bar = _Progress(n, progress)
    sensor = _Sensor(cfg.measurement)
    delay = deque([ActuatorCommand(0.0, 0.0, 0.0, 0.0)] * cfg.measurement.actuator_delay_steps)
    status = "ok"
    k_end = n
    s_true = 0.0
    stop_state = None
    for k in range(n):
        truth = plant.measure()
        e_d_true = math.nan
        if math.isfinite(truth.x) and math.isfinite(truth.y):
            proj = path.project(truth.x, truth.y, s_true)
            e_d_true, s_true = proj.e_d, proj.s
        status = check_held(truth, e_d_true, cfg.limits)
        if status != "ok":
            k_end = k
            stop_state = {**truth.__dict__, "e_d_true": e_d_true}
            break
        meas = sensor.read(truth)
        t0 = time.perf_counter()
        out = ctrl.step(meas)
        step_us[k] = (time.perf_counter() - t0) * 1e6
        qp_iters[k] = out.mpc.iterations
        if k in pred_steps:
            predictions[pred_steps[k]] = ctrl.mpc.last_prediction.copy()
        delay.append(out.command)
        applied = delay.popleft()
        try:
            plant.advance(applied, T)
        except (FloatingPointError, OverflowError, ZeroDivisionError, ValueError):
            status, k_end = "diverged", k  # the plant's state left the reals: keep the run so far
            break
        f = plant.axle_forces()
        c, u, e = applied, out.u_cmd, out.errors
        log[k] = (k * T, truth.x, truth.y, truth.psi, truth.beta, truth.omega, truth.v, e[0], e[1], e[2], e[3],
                  c.delta_f, c.delta_r, c.torque_f, c.torque_r, u[0], u[1], u[2], u[3],
                  f.FXf, f.FXr, f.FYf, f.FYr, f.util_f, f.util_r, e_d_true)
        for key, val in plant.extra_columns().items():
            extra_log.setdefault(key, []).append(val)
        bar.update(k)
    if status == "ok" and not np.all(np.isfinite(log[-1])):
        status = "diverged"
    if status == "ok" and ctrl.mpc.failures > cfg.limits.qp_failure_fraction * n:
        status = "qp_failed"
    log = log[:k_end]
    step_us = step_us[:k_end]
    qp_iters = qp_iters[:k_end]
    columns = {name: log[:, i] for i, name in enumerate(COLUMNS)}
    for key, vals in extra_log.items():
        columns[key] = np.asarray(vals[:k_end])
    metrics = compute_metrics(columns, T) if k_end > 0 else {}
    metrics.update({
        "controller_step_us_median": float(np.median(step_us)) if k_end else None,
        "controller_step_us_p99": float(np.percentile(step_us, 99)) if k_end else None,
        "qp_failures": int(ctrl.mpc.failures),
        "qp_soft_solves": int(ctrl.mpc.soft_solves),
        "qp_iterations_median": float(np.median(qp_iters)) if k_end else None,
        "nr_nonconverged": int(ctrl.nr_failures),
        "status": status,
        "stopped_at": float(k_end * T) if status != "ok" else None,
        "stop_state": stop_state,
        "scenario": path.name,
        "plant": plant.name,
        "compensation": cfg.mpc.compensation,
        "duration": duration,
    })
    return SimResult(columns, metrics, cfg, path.name, plant.name, predictions)


class _Sensor:
    """What the controller sees: the true state plus seeded Gaussian noise (none by default)."""

    def __init__(self, p: MeasurementParams):
        self.sd = (p.noise_position, p.noise_position, p.noise_psi, p.noise_beta, p.noise_omega, p.noise_v)
        self.active = any(sd > 0 for sd in self.sd)
        self.rng = np.random.default_rng(p.seed)

    def read(self, truth: Measurement) -> Measurement:
        if not self.active:
            return truth
        n = self.rng.standard_normal(6) * self.sd
        return Measurement(truth.x + n[0], truth.y + n[1], truth.psi + n[2], truth.beta + n[3],
                           truth.omega + n[4], truth.v + n[5])


def check_held(m: Measurement, e_d: float, lim: LimitsParams) -> str:
    """``ok``, or why the run must stop: ``diverged``, ``spun_out``, ``off_path``, ``stalled``.

    ``m`` is the true state and ``e_d`` its true lateral error (not the measured one).
    """
    vals = (m.x, m.y, m.psi, m.beta, m.omega, m.v)
    if not all(math.isfinite(v) for v in vals):
        return "diverged"
    if abs(m.beta) > math.radians(lim.beta_max) or abs(m.omega) > lim.omega_max:
        return "spun_out"
    if not math.isfinite(e_d):
        return "diverged"
    if abs(e_d) > lim.e_d_max:
        return "off_path"
    if m.v < lim.v_min:
        return "stalled"
    return "ok"


def compute_metrics(c: dict[str, np.ndarray], T: float) -> dict:
    """Tracking and drift metrics of a run (names as in metrics.json)."""
    t, e_d, beta, omega = c["t"], c["e_d_true"], c["beta"], c["omega"]
    steady = t >= t[-1] + T - STEADY_WINDOW - 1e-9
    opposite = beta * omega < 0.0
    # Drift onset: from this time on the sideslip stays opposite in sign to the yaw rate.
    onset = None
    if opposite[-1]:
        not_opp = np.nonzero(~opposite)[0]
        onset = float(t[not_opp[-1] + 1]) if len(not_opp) else float(t[0])
    return {
        "max_abs_lateral_error": float(np.max(np.abs(e_d))),
        "rms_lateral_error": float(np.sqrt(np.mean(e_d ** 2))),
        "steady_state_lateral_error": float(np.mean(e_d[steady])),
        "steady_sideslip_deg": float(np.degrees(np.mean(beta[steady]))),
        "steady_yaw_rate": float(np.mean(omega[steady])),
        "steady_speed": float(np.mean(c["v"][steady])),
        "steady_opposite_sign_fraction": float(np.mean(opposite[steady])),
        "drift_onset_time": onset,
        "max_util_rear_steady": float(np.max(c["util_r"][steady])),
        "max_util_front_steady": float(np.max(c["util_f"][steady])),
    }
