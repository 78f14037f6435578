"""The closed loop: plant -> sensor -> estimator -> controller -> actuator delay -> plant, one controller step at a time.

:class:`ClosedLoop` composes the parts (any plant, controller, path, sensor and state
estimator that follow their protocols; the estimator is not in the paper and is a
pass-through by default); :meth:`ClosedLoop.step` advances one sample and returns
its row, so a user can drive the loop and look inside it; :meth:`ClosedLoop.run`
does the whole run and returns a :class:`SimResult`, the labelled record that
:func:`driftlab.results.save_run` writes. :func:`simulate` builds every part from a
config through the registries.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from driftlab.config import Config, LimitsParams, MeasurementParams, ScenarioParams, VehicleParams
from driftlab.control import Controller, build_controller
from driftlab.errors import DriftlabInputError, MeasurementError
from driftlab.drift_metrics import drift_metrics
from driftlab.estimators import PassThrough, build_estimator
from driftlab.kernels import jit
from driftlab.paths import ReferencePath, build_path, path_metrics
from driftlab.paths.speed import starts_in_corner
from driftlab.plants import Plant, build_plant
from driftlab.signals import AXLE_FORCE_NAMES, COMMAND_NAMES, STATE_NAMES, WHEEL_NAMES, ZERO_COMMAND, ZERO_FORCES, \
    ActuatorCommand, Measurement

COLUMNS = ("t", *STATE_NAMES, *COMMAND_NAMES, *AXLE_FORCE_NAMES, "e_d_true", "s_true")
"""The loop's own timeseries.csv columns, one row per controller step, SI units and radians.

Row k: the true state at t_k; delta_*, torque_* the command the plant applied over [t_k, t_k + T]
(after any actuator delay; zero on an actuator the true drivetrain lacks, whatever the controller sent:
:meth:`driftlab.plants.Plant.applies`); F* and util_* the plant's axle forces and utilizations at the
end of that interval, i.e. what the applied command produced; e_d_true the lateral error
of the true position and s_true the arc length of its projection on the path. Then the controller's diagnostics at t_k (the paper's controller:
e_d, e_phi, e_v, e_omega as it computed them from its possibly noisy measurement, F*_cmd
its commanded body forces, the QP's status and iterations, ...), then the plant's
extra columns (the double-track plant: per-wheel slip, utilization, load), then the estimator's
(kind ``kalman``, not in the paper: x_est ... v_est, the estimate the controller saw, and its rate states).
Each column's unit and meaning: :mod:`driftlab.columns` (docs/columns.md).
"""

MAX_STEPS = 2_000_000
"""Longest run in controller steps (the log is held in memory)."""

STEADY_WINDOW = 20.0
"""Seconds at the end of a run over which the steady-state metrics are averaged."""


def steady_mask(t: np.ndarray, T: float, seconds: float = STEADY_WINDOW) -> np.ndarray:
    """The samples of the last ``seconds`` of a run sampled at ``t`` (one per controller step ``T``, s): the
    steady window of every steady-state metric (the one mask; a run shorter than it is all of it)."""
    return t >= t[-1] + T - seconds - 1e-9


@dataclass
class SimResult:
    """A closed-loop run: columns keyed by name, metrics, and the config that produced them."""

    columns: dict[str, np.ndarray]
    metrics: dict
    config: Config
    path: ReferencePath
    predictions: dict[float, np.ndarray] = field(default_factory=dict)
    """Controller horizon predictions at selected times, keyed by time, s."""
    prediction_names: tuple[str, ...] = ()
    """Column names of each prediction array."""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]


class GaussianSensor:
    """What the controller sees: the true state plus seeded Gaussian noise (none by default)."""

    def __init__(self, p: MeasurementParams = MeasurementParams()):
        self.sd = p.state_sd
        self.active = any(sd > 0 for sd in self.sd)
        self.seed = p.seed
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(self.seed if seed is None else seed)

    def read(self, truth: Measurement) -> Measurement:
        if not self.active:
            return truth
        n = self.rng.standard_normal(6) * self.sd
        return Measurement(truth.x + n[0], truth.y + n[1], truth.psi + n[2], truth.beta + n[3],
                           truth.omega + n[4], truth.v + n[5])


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
            sys.stderr.write(f"\r[{'#' * (pct // 4):<25}] {pct:3d}%")
            if i + 1 == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


class ClosedLoop:
    """Plant, controller, path and sensor in a loop sampled at the controller's ``T``.

    Parameters
    ----------
    plant, controller : objects following :class:`driftlab.plants.Plant` and :class:`driftlab.control.Controller`.
    path : the reference the run is judged against (e_d_true, limits, metrics).
    sensor : ``read(truth) -> Measurement`` and ``reset(seed)``; default: the truth, unchanged.
    estimator : ``update(meas, forces) -> Measurement``, ``reset()`` and ``columns()`` (:mod:`driftlab.estimators`,
        not in the paper); what the controller sees is its estimate. Default: a pass-through.
    delay_steps : controller steps between a command and its application (zero commands fill the gap).
    limits : when the run stops because the vehicle is lost.
    v0 : initial speed, m/s (the path's v_ref(0) where it has a speed profile); the vehicle starts at the
        path's start point, on its heading (:func:`start_state`).
    length_scale : the car's size against the paper car's, L / L_paper: the path's section thresholds are
        lengths of the car (:func:`driftlab.paths.metrics.sections`; not in the paper).
    """

    def __init__(self, plant: Plant, controller: Controller, path: ReferencePath, sensor=None, delay_steps: int = 0,
                 limits: LimitsParams = LimitsParams(), v0: float = ScenarioParams.v_ref, estimator=None,
                 length_scale: float = 1.0):
        self.plant, self.controller, self.path = plant, controller, path
        self.length_scale = float(length_scale)
        self.sensor = sensor if sensor is not None else GaussianSensor()
        self.estimator = estimator if estimator is not None else PassThrough()
        self._estimator_reads_command = getattr(self.estimator, "uses_command", False)  # optional (kind friction)
        self._plant_applies = getattr(plant, "applies", None) or _all_of  # optional (Plant.applies)
        self.delay_steps = int(delay_steps)
        self.limits = limits
        self.v0 = v0
        self.T = float(controller.T)
        self.reset()

    def reset(self, seed: int | None = None) -> Measurement:
        """Back to t = 0 (``seed`` reseeds the sensor); returns the initial true state."""
        self.plant.reset(start_state(self.path, self.v0))
        self.controller.reset()
        self.sensor.reset(seed)
        self.estimator.reset()
        self._queue = deque([(ZERO_COMMAND, ZERO_FORCES)] * self.delay_steps)
        self._forces = None
        self._sent: ActuatorCommand | None = None
        self.k = 0
        self.s_true = 0.0
        self.status = "ok"
        self.stop_state: dict | None = None
        return self.plant.measure()

    @property
    def t(self) -> float:
        """Time of the next step, s."""
        return self.k * self.T

    def _stop(self, status: str, truth: Measurement, e_d_true: float, kappa_true: float) -> None:
        """End the run with ``status``, keeping the true state it ended in (None: :meth:`step`'s 'stopped')."""
        self.status = status
        self.stop_state = {**dataclasses.asdict(truth), "e_d_true": e_d_true, "kappa_r_true": kappa_true}

    def step(self) -> dict[str, float] | None:
        """One controller step; the row logged for it, or None when the run has stopped (see ``status``)."""
        if self.status != "ok":
            return None
        truth = self.plant.measure()
        e_d_true, kappa_true = math.nan, 0.0
        if math.isfinite(truth.x) and math.isfinite(truth.y):
            proj = self.path.project(truth.x, truth.y, self.s_true)
            e_d_true, self.s_true, kappa_true = proj.e_d, proj.s, proj.kappa_r
        status = check_held(truth, e_d_true, self.limits, kappa_true)
        if status != "ok":
            return self._stop(status, truth, e_d_true, kappa_true)
        sensed = self.sensor.read(truth)
        meas = (self.estimator.update(sensed, self._forces, self._sent) if self._estimator_reads_command
                else self.estimator.update(sensed, self._forces))
        t0 = time.perf_counter()
        try:
            out = self.controller.step(meas)
        except MeasurementError as exc:  # what the controller sees left the reals or fell to v_min: the run ends there
            return self._stop("stalled" if exc.field == "v" else "diverged", truth, e_d_true, kappa_true)
        self.last_step_us = (time.perf_counter() - t0) * 1e6
        # the body forces asked for go to a model-driven estimator with the command they belong to
        self._queue.append((out.command, out.forces if self.estimator.uses_forces else None))
        sent: ActuatorCommand
        sent, self._forces = self._queue.popleft()  # the forces the estimator predicts the next step with
        self._sent = sent  # the controller's side knows what it sent, not what a truth without an actuator applied
        applied = self._plant_applies(sent)  # what is logged: zero on an actuator the true drivetrain lacks
        try:
            self.plant.advance(sent, self.T)
        except (FloatingPointError, OverflowError, ZeroDivisionError, ValueError):
            self.status = "diverged"  # the plant's state left the reals: keep the run so far
            return None
        f = self.plant.axle_forces()
        # the signals are flat frozen dataclasses of floats: their __dict__ is asdict() without its deep copy
        row = {"t": self.k * self.T, **truth.__dict__, **applied.__dict__, **f.__dict__,
               "e_d_true": e_d_true, "s_true": self.s_true, **out.diagnostics, **self.plant.extra_columns(),
               **self.estimator.columns()}
        self.k += 1
        return row

    def run(self, duration: float, progress: bool | None = None, prediction_times: tuple[float, ...] = (),
            config: Config | None = None) -> SimResult:
        """Reset, then step for ``duration`` seconds or until the vehicle is lost."""
        n = steps_for(duration, self.T)
        self.reset()
        pred_steps = {int(round(tp / self.T)): tp for tp in prediction_times}
        predict = getattr(self.controller, "horizon_prediction", None)
        predictions: dict[float, np.ndarray] = {}
        names: tuple[str, ...] = ()
        bar = _Progress(n, progress)
        rows: list[tuple] = []
        keys: tuple[str, ...] | None = None
        step_us = np.empty(n)
        for k in range(n):
            row = self.step()
            if row is None:
                break
            if keys is None:
                keys = tuple(row)
            rows.append(tuple(row.values()))
            step_us[k] = self.last_step_us
            if k in pred_steps and predict is not None:
                got = predict()
                if got is not None:
                    names, predictions[pred_steps[k]] = got[0], np.array(got[1])
            bar.update(k)
        k_end = len(rows)
        data = np.array(rows, dtype=float) if rows else np.empty((0, 0))
        columns = {name: data[:, i] for i, name in enumerate(keys)} if keys else {name: np.empty(0) for name in COLUMNS}
        status = self.status
        if status == "ok" and k_end and not all(math.isfinite(v) for v in rows[-1][:len(COLUMNS)]):
            status = "diverged"
        summary = self.controller.summary()
        if status == "ok" and summary.get("failed_steps", 0) > self.limits.qp_failure_fraction * n:
            status = "qp_failed"
        own = getattr(self.controller, "course", None) is not None  # excite: its own course, not the path
        judged = own_course_columns(columns) if own else columns
        metrics = compute_metrics(judged, self.T) if k_end > 0 else {}
        if k_end > 0:
            if own:  # no laps or sections of a path the run did not follow (docs/metrics.md, M.3)
                metrics["laps"], metrics["sections"] = [], []
            else:
                by_part = path_metrics(columns, self.path, scale=self.length_scale)  # not in the paper: per section
                metrics.update(by_part["summary"])
                metrics["laps"], metrics["sections"] = by_part["laps"], by_part["sections"]
            metrics.update(drift_metrics(judged, self.T, None if own else self.path, metrics))  # not in the paper
            if not self.path.closed and math.isfinite(self.path.length):
                # not in the paper: an open path continues straight past its end; how far the run went there, m
                metrics["past_path_end_m"] = max(0.0, float(np.nanmax(columns["s_true"])) - self.path.length)
        step_us = step_us[:k_end]
        metrics.update({
            "controller_step_us_median": float(np.median(step_us)) if k_end else None,
            "controller_step_us_p99": float(np.percentile(step_us, 99)) if k_end else None,
            **summary,
            "status": status,
            "stopped_at": float(k_end * self.T) if status != "ok" else None,
            "stop_state": self.stop_state,
            # a controller that drives its own course (excite's manoeuvre) names it: the run's path is not its reference
            "path": getattr(self.controller, "course", None) or self.path.name,
            "follows_path": getattr(self.controller, "course", None) is None,
            "plant": getattr(self.plant, "name", type(self.plant).__name__),
            "controller": getattr(self.controller, "name", type(self.controller).__name__),
            "duration": duration,
        })
        if config is not None:
            # a controller without error compensation (rwd-drift, a user's) reports none: None, not [mpc]'s
            metrics.update({"compensation": summary.get("compensation"),
                            "road_mu": config.vehicle.mu, "controller_mu": config.controller.vehicle.mu})
        return SimResult(columns, metrics, config, self.path, predictions, names)


def _all_of(command: ActuatorCommand) -> ActuatorCommand:
    """What a plant without :meth:`~driftlab.plants.Plant.applies` applies: the command sent."""
    return command


def start_state(path: ReferencePath, v0: float) -> Measurement:
    """Where a run starts: the path's start point, on its heading, no sideslip, at the path's speed there (its
    profile, else ``v0``, m/s: :meth:`ReferencePath.speed_at`), no yaw rate (the paper's start). Not in the paper:
    on a path whose speed is planned (``[path] speed = "auto"``) in the plan's steady corner, omega = v kappa(0)
    (docs/paths.md, eq. P5-P6: at the friction limit a car with no yaw rate cannot yaw into the corner)."""
    start = path.point(0.0)
    v = path.speed_at(0.0, v0)
    omega = v * start.kappa_r if starts_in_corner(path) else 0.0  # (P5)
    return Measurement(start.x, start.y, start.psi_r, 0.0, omega, v)


def steps_for(duration: float, T: float) -> int:
    """Controller steps in ``duration`` seconds; a one-line input error if it is not a usable run length."""
    if not (duration > 0 and math.isfinite(duration)):
        raise DriftlabInputError(f"duration must be a positive number of seconds, got {duration}")
    n = round(duration / T)
    if n < 1:
        raise DriftlabInputError(f"duration {duration} s is shorter than one controller step (mpc.T = {T} s)")
    if n > MAX_STEPS:
        raise DriftlabInputError(f"duration {duration} s is {n} controller steps; at most {MAX_STEPS} are allowed")
    return int(n)


def resolve_duration(cfg: Config, duration: float | None = None, path: ReferencePath | None = None) -> Config:
    """``cfg`` with [scenario] duration set to the seconds actually run (``duration``, the config's, or the
    default of ``path``, built from ``cfg.path`` when not given)."""
    if duration is None:
        duration = cfg.scenario.duration or (path or build_path(cfg.path, cfg.controller.vehicle)).default_duration
    steps_for(duration, cfg.mpc.T)
    return cfg.replace(scenario=dataclasses.replace(cfg.scenario, duration=float(duration)))


def require_config(cfg, who: str) -> None:
    """One line where ``cfg`` is not a :class:`Config` (a dict, a preset name): what to call to get one."""
    if isinstance(cfg, Config):
        return
    how = {dict: "driftlab.load_config(that_dict) reads a dict of tables",
           str: "a path preset is a part of the config: driftlab.load_config(parts={'path': "
                "driftlab.paths.table_for(name)}), a TOML file: driftlab.load_config(file)"}.get(type(cfg), "")
    raise DriftlabInputError(f"{who} needs a Config (driftlab.load_config), got {type(cfg).__name__}"
                             + (f": {how}" if how else ""))


def build_loop(cfg: Config, path: ReferencePath | None = None) -> ClosedLoop:
    """Every part of ``cfg`` built through its registry (``path``: already built from ``cfg.path``), composed
    into a :class:`ClosedLoop`."""
    require_config(cfg, "build_loop")
    path = path or build_path(cfg.path, cfg.controller.vehicle)
    plant = build_plant(cfg, path)
    controller = build_controller(cfg, path)
    return ClosedLoop(plant, controller, path, GaussianSensor(cfg.measurement),
                      cfg.measurement.actuator_delay_steps, cfg.limits, v0=cfg.scenario.v_ref,
                      estimator=build_estimator(cfg), length_scale=cfg.vehicle.L / VehicleParams().L)


def simulate(cfg: Config, duration: float | None = None, progress: bool | None = None,
             prediction_times: tuple[float, ...] = (40.0,), path: ReferencePath | None = None) -> SimResult:
    """Run ``cfg`` in closed loop (path, plant and controller built from their registries).

    ``duration``: simulated seconds; None takes [scenario] duration or, if that is 0, the
    path's default. The result's config records the duration used, so saving it and
    loading it back repeats the run exactly. ``path``: ``cfg.path`` already built, if the
    caller has it. Only a Config: a dict or a preset name is refused with what to call
    (:func:`driftlab.load_config` reads both).
    """
    require_config(cfg, "simulate")
    path = path or build_path(cfg.path, cfg.controller.vehicle)  # once: a waypoint spline or a figure-8 solve is not free
    cfg = resolve_duration(cfg, duration, path)
    loop = build_loop(cfg, path)
    return loop.run(cfg.scenario.duration, progress, prediction_times, config=cfg)


HELD_STATUS = ("ok", "diverged", "spun_out", "off_path", "stalled")
"""The statuses of :func:`check_held`, indexed by :func:`held_code`'s codes."""
HELD_OK, HELD_DIVERGED, HELD_SPUN_OUT, HELD_OFF_PATH, HELD_STALLED = range(len(HELD_STATUS))


def check_held(m: Measurement, e_d: float, lim: LimitsParams, kappa_r: float = 0.0) -> str:
    """``ok``, or why the run must stop: ``diverged``, ``spun_out``, ``off_path``, ``stalled``.

    ``m`` is the true state, ``e_d`` its true lateral error (not the measured one) and ``kappa_r`` (1/m) the path's
    curvature at its projection (:func:`e_d_bound`).
    """
    return HELD_STATUS[held_code(m.x, m.y, m.psi, m.beta, m.omega, m.v, e_d, kappa_r, math.radians(lim.beta_max),
                                 lim.omega_max, lim.e_d_max, lim.e_d_share, lim.v_min)]


@jit
def e_d_bound(kappa_r: float, e_d_max: float, e_d_share: float) -> float:
    """Not in the paper (docs/metrics.md eq. M.1): the |e_d| (m) beyond which a car is off its path where the path's
    curvature is ``kappa_r`` (1/m): min(e_d_max, e_d_share / |kappa_r|), e_d_max on a straight or with share 0."""
    k = abs(kappa_r)
    if e_d_share <= 0.0 or k == 0.0:
        return e_d_max
    return min(e_d_max, e_d_share / k)


@jit
def held_code(x: float, y: float, psi: float, beta: float, omega: float, v: float, e_d: float, kappa_r: float,
              beta_max: float, omega_max: float, e_d_max: float, e_d_share: float, v_min: float) -> int:
    """:func:`check_held`'s status as a ``HELD_*`` code, compiled (limits: beta_max rad, omega_max rad/s, e_d_max m,
    e_d_share -, v_min m/s; ``kappa_r`` 1/m at the projection), for one vehicle or, called in a loop, a batch."""
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(psi) and math.isfinite(beta)
            and math.isfinite(omega) and math.isfinite(v)):
        return HELD_DIVERGED
    if abs(beta) > beta_max or abs(omega) > omega_max:
        return HELD_SPUN_OUT
    if not math.isfinite(e_d):
        return HELD_DIVERGED
    if abs(e_d) > e_d_bound(kappa_r, e_d_max, e_d_share):
        return HELD_OFF_PATH
    if v < v_min:
        return HELD_STALLED
    return HELD_OK


def own_course_columns(c: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The columns a run whose controller drives its own course (excite) is judged on (docs/metrics.md, M.3):
    e_d_true the controller's e_d to the circle its held drift follows (NaN before it: no path), as its figures
    draw it; NaN throughout where the controller logs none."""
    return {**c, "e_d_true": c.get("e_d", np.full(len(c["t"]), np.nan))}


def compute_metrics(c: dict[str, np.ndarray], T: float) -> dict:
    """Tracking and drift metrics of a run (names as in metrics.json); e_d is the true position's error (or, on
    a controller's own course, :func:`own_course_columns`': the lateral metrics over the rows where it is finite,
    None where it is nowhere)."""
    t, e_d, beta, omega = c["t"], c["e_d_true"], c["beta"], c["omega"]
    steady = steady_mask(t, T)
    on = np.isfinite(e_d)  # every row on a path followed; the held drift's on excite's course
    opposite = beta * omega < 0.0
    # Drift onset: from this time on the sideslip stays opposite in sign to the yaw rate.
    onset = None
    if opposite[-1]:
        not_opp = np.nonzero(~opposite)[0]
        onset = float(t[not_opp[-1] + 1]) if len(not_opp) else float(t[0])
    return {
        **beta_reference_metrics(c, T),
        **wheel_load_metrics(c, T),
        "max_abs_lateral_error": float(np.max(np.abs(e_d[on]))) if on.any() else None,
        "rms_lateral_error": float(np.sqrt(np.mean(e_d[on] ** 2))) if on.any() else None,
        "steady_window_s": float(min(STEADY_WINDOW, t[-1] + T - t[0])),  # shorter: the whole run, transient included
        "steady_state_lateral_error": float(np.mean(e_d[steady & on])) if (steady & on).any() else None,
        "steady_sideslip_deg": float(np.degrees(np.mean(beta[steady]))),
        "steady_yaw_rate": float(np.mean(omega[steady])),
        "steady_speed": float(np.mean(c["v"][steady])),
        "steady_opposite_sign_fraction": float(np.mean(opposite[steady])),
        "drift_onset_time": onset,
        "max_util_rear_steady": float(np.max(c["util_r"][steady])),
        "max_util_front_steady": float(np.max(c["util_f"][steady])),
        # per wheel, where the plant has wheels (util_fl, util_fr, util_rl, util_rr): not in the paper
        **{f"max_util_{w}_steady": float(np.max(c[f"util_{w}"][steady])) for w in WHEEL_NAMES if f"util_{w}" in c},
    }


def wheel_load_metrics(c: dict[str, np.ndarray], T: float) -> dict:
    """Where the plant logs wheel loads (columns ``Fz_{w}``, N; the double-track plant, which clamps a load at 0):
    ``min_wheel_load_N``, the least over the run and the wheels, and where a wheel lifted (its load 0, the
    quasi-static load transfer past the wheel's share: a rollover's start, beyond what the plant models)
    ``wheel_lifted_s`` (s with at least one wheel at 0), ``wheel_lift_time`` (s, the first) and ``wheel_lifted``
    (the wheels that did). Not in the paper (docs/metrics.md, "A lifted wheel")."""
    names = [w for w in WHEEL_NAMES if f"Fz_{w}" in c]
    if not names or len(c["t"]) == 0:
        return {}
    fz = np.column_stack([c[f"Fz_{w}"] for w in names])
    lifted = fz <= 0.0
    any_lifted = lifted.any(axis=1)
    out = {"min_wheel_load_N": float(np.min(fz)), "wheel_lifted_s": float(np.count_nonzero(any_lifted) * T)}
    if any_lifted.any():
        out["wheel_lift_time"] = float(c["t"][int(np.argmax(any_lifted))])
        out["wheel_lifted"] = [w for j, w in enumerate(names) if lifted[:, j].any()]
    return out


REVERSAL_SETTLE = 2.0
"""Seconds after each reversal of a sideslip reference left out of the 'outside reversals' error, s."""


def beta_reference_metrics(c: dict[str, np.ndarray], T: float, since: float = -math.inf) -> dict:
    """Where the controller logs a sideslip reference (column ``beta_ref``, rad): how well beta follows it.

    Not in the paper (its controller has no sideslip reference). ``steady_beta_error_deg``: mean of
    beta - beta_ref over the steady window; ``mean_abs_beta_error_deg``: mean |beta - beta_ref| over the
    run; ``mean_abs_beta_error_outside_reversals_deg``: the same without the REVERSAL_SETTLE s after
    each sign change of beta_ref (a drift reversal), and ``beta_reversals`` their count. Rows whose beta_ref is NaN
    (no sideslip commanded there: excite before its held drift) are left out of each. ``since`` (s): only the rows
    from then on (the start-up left out: :func:`driftlab.drift_metrics.drift_metrics`); then also the seconds
    each of the first and the third is over (``steady_beta_error_s``, ``outside_reversals_s``).
    """
    if "beta_ref" not in c or len(c["t"]) == 0 or not np.isfinite(c["beta_ref"]).any():
        return {}
    t, err = c["t"], np.degrees(c["beta"] - c["beta_ref"])
    on = np.isfinite(c["beta_ref"]) & (t >= since - 1e-9)
    steady = steady_mask(t, T) & on
    sign = np.where(on, np.sign(c["beta_ref"]), 0.0)
    nonzero = np.nonzero(sign)[0]
    flips = [nonzero[i + 1] for i in range(len(nonzero) - 1) if sign[nonzero[i + 1]] != sign[nonzero[i]]]
    calm = on.copy()
    for k in flips:
        calm &= ~((t >= t[k]) & (t < t[k] + REVERSAL_SETTLE))
    out = {"steady_beta_error_deg": float(np.mean(err[steady])) if steady.any() else None,
           "mean_abs_beta_error_deg": float(np.mean(np.abs(err[on]))) if on.any() else None,
           "mean_abs_beta_error_outside_reversals_deg": float(np.mean(np.abs(err[calm]))) if calm.any() else None,
           "beta_reversals": len(flips)}
    if since > -math.inf:
        out.update(steady_beta_error_s=float(np.count_nonzero(steady) * T),
                   outside_reversals_s=float(np.count_nonzero(calm) * T))
    return out
