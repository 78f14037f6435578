"""A Gymnasium environment over the step-wise closed loop (extra ``[gym]``; not in the paper).

``DriftEnv`` drives :class:`driftlab.sim.ClosedLoop` with the policy's action in place
of the controller: one ``env.step`` is one controller step (``mpc.T``, 0.05 s by
default). The plant, path, sensor, actuator delay and run limits are the loop's own,
built from a config exactly as :func:`driftlab.sim.build_loop` builds them.

Registered ids (``import driftlab.gym`` registers them; or name the module in the id,
``gymnasium.make("driftlab.gym:driftlab/Drift-v0")``):

- ``driftlab/Drift-v0``: the config's path (the defaults: the paper's 30 m circle);
- ``driftlab/Drift-<preset>-v0`` for each named path of :data:`driftlab.paths.PRESETS`
  (``Drift-circle30-v0``, ``Drift-spiral-v0``, ...).

Spaces, reward and seeding are documented on :class:`DriftEnv` and in docs/gym.md.
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any

import numpy as np

from driftlab.errors import DriftlabInputError, MissingExtraError

try:
    import gymnasium
    from gymnasium import spaces
except ModuleNotFoundError as exc:
    if exc.name != "gymnasium":
        raise
    raise MissingExtraError("driftlab.gym needs gymnasium >= 1.0: pip install 'driftlab[gym]'") from None

from driftlab.config import Config, load_config, with_parts
from driftlab.control import build_controller, lower_layer
from driftlab.control.reference import KAPPA_STRAIGHT, Reference
from driftlab.envcore import action_scale, measured_errors, observation, reward_params, sideslip_target, step_reward
from driftlab.estimators import ESTIMATORS
from driftlab.paths import PRESETS, build_path, table_for
from driftlab.plants import build_plant
from driftlab.signals import ActuatorCommand, BodyForces, ControlOutput, Measurement
from driftlab.sim import ClosedLoop, GaussianSensor, check_held, steps_for

ACTION_MODES = ("forces", "actuators")
FORCE_ACTION_NAMES = ("FXf", "FXr", "FYf", "FYr")
"""Action order in ``forces`` mode (the MPC's input vector)."""
ACTUATOR_ACTION_NAMES = ("delta_f", "delta_r", "torque_f", "torque_r")
"""Action order in ``actuators`` mode (:class:`driftlab.signals.ActuatorCommand`)."""
RANDOMIZABLE = ("mu", "m", "Iz", "a", "b", "r")
"""Keys of the true [vehicle] that ``randomize`` may draw."""
RESET_OPTIONS: tuple[str, ...] = ()
"""The keys ``DriftEnv.reset(options=...)`` knows: none (an episode starts at the path's start, truth drawn)."""
V_CAP = 100.0
"""Bound of the observed speed and speed error, m/s (above the largest [scenario] v_ref, 60)."""
KAPPA_CAP = 1.0
"""Bound of the observed curvature, 1/m (radius 1 m; the circle kind allows radius > 1 m)."""
DEFAULT_BETA_REF = math.radians(35.0)
"""The paper's steady drift on circle30 (Sec. 4, "Constant Curvature Circular": sideslip 35 deg, opposite to the yaw rate)."""
STRAIGHT_KAPPA = KAPPA_STRAIGHT
"""Below this |kappa| (1/m) the reward asks for grip: the shared reference's straight (sideslip-mpc's default
``kappa_straight``; a waypoint spline's straights have |kappa| of 1e-14 to 1e-9, not 0)."""
DEFAULT_REWARD_WEIGHTS = {"e_d": 0.4, "beta": 0.4, "e_v": 0.2, "action_rate": 0.0}
DEFAULT_REWARD_SCALES = {"e_d": 1.0, "beta": 0.15, "e_v": 1.0}
"""Widths of the reward's Gaussian terms: m, rad, m/s (not in the paper: a design choice)."""


class _HeldReading:
    """The loop's sensor, read once per step ahead of the loop.

    The policy must act on the very measurement the loop hands its controller, and a
    noisy sensor draws anew at each read: the env reads it when it forms the observation,
    and the loop's own read inside :meth:`ClosedLoop.step` returns that same reading.
    """

    def __init__(self, inner: GaussianSensor):
        self.inner = inner
        self._held: Measurement | None = None

    def reset(self, seed: int | None = None) -> None:
        self.inner.reset(seed)
        self._held = None

    def take(self, truth: Measurement) -> Measurement:
        self._held = self.inner.read(truth)
        return self._held

    def read(self, truth: Measurement) -> Measurement:
        held, self._held = self._held, None
        return held if held is not None else self.inner.read(truth)


class _ActionController:
    """Stands in for the controller inside the loop: returns the command the env was given.

    In ``forces`` mode it runs the paper's lower layer (Algorithm 1, eq. 19-20) on the
    commanded body forces with the controller's belief, as the paper's controller does
    after its MPC.
    """

    name = "policy"

    def __init__(self, cfg: Config):
        self.T = cfg.mpc.T
        self.vehicle, self.tire = cfg.controller.vehicle, cfg.controller.tire
        self.alloc = cfg.allocation
        self.delta_max = math.radians(cfg.mpc.delta_max)
        self.pending: ActuatorCommand | np.ndarray | None = None

    def reset(self) -> None:
        self.pending = None

    def step(self, meas: Measurement) -> ControlOutput:
        if isinstance(self.pending, ActuatorCommand):
            return ControlOutput(self.pending)
        u = self.pending  # (FXf, FXr, FYf, FYr), N
        cmd, front, rear = lower_layer(u, meas, self.vehicle, self.tire, self.alloc, self.delta_max)
        return ControlOutput(cmd, BodyForces(*(float(x) for x in u)),
                             {"FXf_cmd": u[0], "FXr_cmd": u[1], "FYf_cmd": u[2], "FYr_cmd": u[3],
                              "nr_converged_f": float(front.converged), "nr_converged_r": float(rear.converged)})

    def summary(self) -> dict:
        return {}


class InvalidDriftAction(DriftlabInputError, gymnasium.error.InvalidAction):
    """An action outside the env's action space (or not finite)."""


def action_array(action, shape: tuple[int, ...], need: str) -> np.ndarray:
    """``action`` as a float64 array of exactly ``shape`` (never reshaped: a wrong shape is refused with the shape
    given), else :class:`InvalidDriftAction` with ``need`` and what was passed."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidDriftAction(f"{need}, got {action!r}") from None
    if a.shape != shape:
        raise InvalidDriftAction(f"{need}, shape {shape}; got shape {a.shape}")
    return a


def resolve_config(config: Config | str | os.PathLike | None = None, path: str | dict | None = None,
                   plant: str | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """The env's config: a Config as given, or a TOML file (None: the defaults) with ``overrides``.

    ``path``: a preset name of :data:`driftlab.paths.PRESETS` or a whole [path] table;
    ``plant``: a plant kind; both as the CLI's shorthands (``run circle30 --plant ...``).
    """
    parts: dict[str, dict] = {}
    if path is not None:
        if isinstance(path, str):
            parts["path"] = table_for(path)
        elif isinstance(path, dict):
            parts["path"] = dict(path)
        else:
            raise DriftlabInputError(f"path must be a preset name or a [path] table, got {path!r}")
    if plant is not None:
        parts["plant"] = {"kind": plant}
    if isinstance(config, Config):
        if overrides:
            raise DriftlabInputError("overrides apply to a config file or the defaults; change a Config with "
                                     "Config.replace / Config.with_belief")
        return with_parts(config, **parts) if parts else config
    return load_config(config, list(overrides), parts=parts)


NO_RENDER = ("driftlab's envs have no render mode (metadata render_modes is empty): log the infos of an episode and "
             "plot them, or run the same config with `driftlab run` for its figures and `driftlab animate` for a movie")
"""What :meth:`DriftEnv.render` and the vector env's say."""


class DriftEnv(gymnasium.Env):
    """Drift along a reference path with a 4WD-4WS vehicle; one step is one controller sample.

    Parameters
    ----------
    path : preset name (``"circle30"``, ``"spiral"``, ...) or a [path] table; None: the config's.
    action_mode : ``"forces"``: body-frame axle forces (FXf, FXr, FYf, FYr), each in [-1, 1] times
        mu Fz of its axle (the controller's belief: static load, belief mu), turned into steering
        and torques by the paper's lower layer (Algorithm 1, eq. 19-20); ``"actuators"``:
        (delta_f, delta_r, torque_f, torque_r), the angles in [-1, 1] times ``mpc.delta_max``, the
        torques in [-1, 1] times ``torque_limit``.
    config : a :class:`driftlab.config.Config`, or a TOML file, or None (the defaults, the paper's).
    overrides : ``"section.key=value"`` strings, as ``--set`` (with a file or the defaults only).
    plant : plant kind shorthand (``"nominal"``, ``"double-track"``); None: the config's.
    episode_seconds : episode length, s, > 0 (``truncated`` after it); None: [scenario] duration or the path's.
    beta_ref : drift target |beta|, rad (not degrees, unlike the config), in [0, limits.beta_max); the reward's target is -sign(kappa_r) beta_ref, sideslip
        opposite to the turn (default 35 deg, the paper's steady circle30 drift). On a path with a drift
        profile (not in the paper; docs/paths.md) the target is sign(kappa_r) beta*(s) instead.
    preview : arc lengths ahead of the vehicle's projection at which the curvature is observed, m, each >= 0.
    randomize : ``{key: (low, high)}`` over keys of the true [vehicle] (mu, m, Iz, a, b, r): drawn
        uniformly at each ``reset`` from the env's RNG (domain randomization of the truth only;
        the lower layer's belief stays as configured).
    reward_weights, reward_scales : see :meth:`reward`; keys as in :data:`DEFAULT_REWARD_WEIGHTS`,
        :data:`DEFAULT_REWARD_SCALES`.
    termination_penalty : added to the reward of the step on which the vehicle is lost (a finite number).
    torque_limit : (front, rear) axle torque at action 1 in ``actuators`` mode, N m, a pair of finite
        numbers > 0 (a single number is refused: the axles differ); None: mu Fz r of each axle (belief),
        the largest torque the axle's tires can transmit.

    Observation (float64, in this order; ``obs_names`` lists them)
        e_d [m], e_phi [rad, wrapped to [-pi, pi]], e_v [m/s], beta [rad], omega [rad/s],
        v [m/s], kappa_r at each preview distance [1/m], the last action [-, in [-1, 1]].
        Formed from the sensor's measurement (the truth unless [measurement] adds noise), projected
        on the path (eq. 4: e_phi = psi + beta - psi_r). Bounds: e_d +-limits.e_d_max, beta
        +-limits.beta_max, omega +-limits.omega_max (the run limits: a running episode stays inside),
        v in [0, 100], e_v +-100, kappa +-1; the observation is clipped to them (reached only on the
        losing step, or through sensor noise).
    Reward (not in the paper; a design choice), per step, from the true state after the step::

        r = w_ed exp(-(e_d/s_ed)^2) + w_beta exp(-((beta - beta*)/s_beta)^2) + w_ev exp(-(e_v/s_ev)^2)
            - w_rate |a - a_prev|^2 / 4  (+ termination_penalty on the losing step)

    ``terminated``: the true state breaks a run limit (spun_out, off_path, stalled, diverged; the
    reason in ``info["status"]``); ``truncated``: ``episode_seconds`` reached. ``info`` holds the
    loop's row for the step (state at its start, applied command, axle forces, diagnostics, plant
    columns), ``status``, and ``measurement`` (the :class:`Measurement` the next action acts on).
    """

    metadata = {"render_modes": []}

    def __init__(self, path: str | dict | None = None, action_mode: str = "forces", config=None,
                 overrides: list[str] | tuple[str, ...] = (), plant: str | None = None,
                 episode_seconds: float | None = None, beta_ref: float = DEFAULT_BETA_REF,
                 preview: tuple[float, ...] = (0.0, 5.0, 10.0, 20.0), randomize: dict | None = None,
                 reward_weights: dict | None = None, reward_scales: dict | None = None,
                 termination_penalty: float = -10.0, torque_limit: tuple[float, float] | None = None,
                 render_mode: str | None = None):
        if action_mode not in ACTION_MODES:
            raise DriftlabInputError(f"unknown action_mode {action_mode!r}; known: {', '.join(ACTION_MODES)}")
        if render_mode is not None:
            raise DriftlabInputError(f"render_mode {render_mode!r}: DriftEnv has no rendering")
        self.render_mode = None
        self.cfg = resolve_config(config, path, plant, overrides)
        if not ESTIMATORS[self.cfg.estimator.kind].has("pass-through"):
            raise DriftlabInputError(f"DriftEnv observes the sensor itself: [estimator] kind must be none, "
                                     f"got {self.cfg.estimator.kind!r}")
        self.action_mode = action_mode
        self.path = build_path(self.cfg.path, self.cfg.controller.vehicle)
        self._reference = Reference.of(self.cfg, self.path)
        self.T = self.cfg.mpc.T
        duration = _positive("episode_seconds", episode_seconds, "s") if episode_seconds is not None else None
        self.max_steps = steps_for(duration or self.cfg.scenario.duration or self.path.default_duration, self.T)
        self.beta_ref = _check_beta_ref(beta_ref, self.cfg.limits.beta_max)
        self.preview = _check_preview(preview)
        self.randomize = _check_ranges(randomize or {})
        self.reward_weights = _merge("reward_weights", DEFAULT_REWARD_WEIGHTS, reward_weights)
        self.reward_scales = _merge("reward_scales", DEFAULT_REWARD_SCALES, reward_scales, positive=True)
        self.termination_penalty = _number("termination_penalty", termination_penalty)
        self.reward_vector = reward_params(self.reward_weights, self.reward_scales)
        """The reward's parameters as :func:`driftlab.envcore.step_reward` takes them."""
        self.action_names = FORCE_ACTION_NAMES if action_mode == "forces" else ACTUATOR_ACTION_NAMES
        self.action_scale = action_scale(self.cfg, action_mode, _check_torque_limit(torque_limit))
        """Physical value at action 1, per action entry: N (forces), rad and N m (actuators)."""
        self.obs_names = ("e_d", "e_phi", "e_v", "beta", "omega", "v",
                          *(f"kappa_{d:g}m" for d in self.preview), *(f"last_{n}" for n in self.action_names))
        lim = self.cfg.limits
        beta_max = min(math.radians(lim.beta_max), math.pi)
        # the run limits bound what a running episode can show; the losing step's observation is clipped
        high = np.array([lim.e_d_max, math.pi, V_CAP, beta_max, lim.omega_max, V_CAP,
                         *([KAPPA_CAP] * len(self.preview)), 1.0, 1.0, 1.0, 1.0])
        low = -high
        low[5] = 0.0
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        # float64: the MPC policy's forces pass through exactly (test_gym matches the plain loop)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float64)
        self._actor = _ActionController(self.cfg)
        self._sensor = _HeldReading(GaussianSensor(self.cfg.measurement))
        self._nominal = self.cfg.vehicle
        self.drawn: dict[str, float] = {}
        self.loop: ClosedLoop | None = None
        self._done = True

    # ------------------------------------------------------------------ gymnasium API
    def render(self):
        """Refused: there is no render mode (``metadata["render_modes"]`` is empty)."""
        raise NotImplementedError(NO_RENDER)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """New episode at the path's start; draws the randomized truth, then the sensor's seed, from the env's RNG.

        ``options``: none known (:data:`RESET_OPTIONS`); None or ``{}`` (what ``SyncVectorEnv`` passes on)."""
        if options:
            raise DriftlabInputError(f"DriftEnv.reset: unknown option {sorted(options, key=str)[0]!r}; known: "
                                     f"{', '.join(RESET_OPTIONS) or 'none'}")
        super().reset(seed=seed)
        rng = self.np_random
        self.drawn = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in self.randomize.items()}
        cfg = self.cfg
        if self.drawn or self.loop is None:
            truth = dataclasses.replace(self._nominal, **self.drawn)
            plant = build_plant(cfg.replace(vehicle=truth))
            self.loop = ClosedLoop(plant, self._actor, self.path, self._sensor, cfg.measurement.actuator_delay_steps,
                                   cfg.limits, v0=cfg.scenario.v_ref)
        sensor_seed = int(rng.integers(2**31)) if self._sensor.inner.active else None
        truth = self.loop.reset(sensor_seed)
        self._s_meas = 0.0
        self._last_action = np.zeros(4)
        self._meas, self._meas_errors = truth, np.zeros(4)
        self._done = False
        obs, status, _ = self._observe(truth)
        return obs, {"status": status, "measurement": self._meas, **{f"drawn_{k}": v for k, v in self.drawn.items()}}

    def step(self, action):
        if self._done:
            raise gymnasium.error.ResetNeeded("DriftEnv: the episode has ended; call reset() first")
        a = self._check_action(action)
        if self.action_mode == "forces":
            self._actor.pending = a * self.action_scale
        else:
            phys = a * self.action_scale
            self._actor.pending = ActuatorCommand(*(float(x) for x in phys))
        row = self.loop.step()
        prev_action, self._last_action = self._last_action, a
        if row is None:  # the plant left the reals while advancing: no new state to observe
            self._done = True
            info = {"status": self.loop.status, "measurement": self._meas}
            return self._obs_vector(self._meas_errors), self.termination_penalty, True, False, info
        obs, status, truth_err = self._observe(self.loop.plant.measure())
        terminated = status != "ok"
        truncated = not terminated and self.loop.k >= self.max_steps
        self._done = terminated or truncated
        reward = self.reward(truth_err, a, prev_action) + (self.termination_penalty if terminated else 0.0)
        info = {**row, "status": status, "measurement": self._meas}
        return obs, reward, terminated, truncated, info

    # ------------------------------------------------------------------ pieces
    def reward(self, err: dict[str, float], action: np.ndarray, prev_action: np.ndarray) -> float:
        """The per-step reward (see the class doc) from the true errors ``err`` (e_d, beta, e_v, kappa_r, beta_target)."""
        return float(step_reward(err["e_d"], err["beta"], err["e_v"], err["kappa_r"], err["beta_target"], action,
                                 prev_action, self.reward_vector))

    def beta_target(self, s: float, kappa: float) -> float:
        """The reward's sideslip target at arc length ``s`` (m) and curvature ``kappa`` (1/m), rad: 0 on a straight
        (|kappa| below sideslip-mpc's default ``kappa_straight``, as that controller asks)."""
        star = self.path.beta_star(s) if abs(kappa) >= STRAIGHT_KAPPA else None
        return sideslip_target(kappa, 0.0 if star is None else star, star is not None, self.beta_ref, STRAIGHT_KAPPA)

    def _v_ref(self, s: float) -> float:
        return self._reference.speed(s)  # the reference every controller reads: a speed profile wins over v_ref

    def _observe(self, truth: Measurement) -> tuple[np.ndarray, str, dict[str, float]]:
        """Observation from the sensor's reading (held for the loop's next step), the true status and errors."""
        loop = self.loop
        e_d_true, s_true, kappa_true = math.nan, loop.s_true, 0.0
        if math.isfinite(truth.x) and math.isfinite(truth.y):
            proj = self.path.project(truth.x, truth.y, loop.s_true)  # what the loop's next step computes
            e_d_true, s_true, kappa_true = proj.e_d, proj.s, proj.kappa_r
        status = check_held(truth, e_d_true, loop.limits, kappa_true)
        truth_err = {"e_d": e_d_true, "beta": truth.beta, "e_v": truth.v - self._v_ref(s_true), "kappa_r": kappa_true,
                     "beta_target": self.beta_target(s_true, kappa_true)}
        if status == "diverged":  # nothing finite to observe: the last observation again
            return self._obs_vector(self._meas_errors), status, truth_err
        meas = self._sensor.take(truth)
        self._meas = meas
        self._meas_errors = measured_errors(self.path, meas, self._s_meas, self.cfg.scenario.v_ref)
        self._s_meas = float(self._meas_errors[3])
        return self._obs_vector(self._meas_errors), status, truth_err

    def _obs_vector(self, errors: np.ndarray) -> np.ndarray:
        return observation(self.path, errors, self._meas, self.preview, self._last_action, self.observation_space.low,
                           self.observation_space.high)

    def _check_action(self, action) -> np.ndarray:
        a = action_array(action, (4,), f"action must be 4 numbers ({', '.join(self.action_names)})")
        if not np.all(np.isfinite(a)) or np.any(np.abs(a) > 1.0):
            bad = int(np.argmax(~np.isfinite(a) | (np.abs(a) > 1.0)))
            raise InvalidDriftAction(f"action {self.action_names[bad]} = {float(a[bad]):g} is outside the action space [-1, 1]")
        return a.copy()


def _number(name: str, value, unit: str = "") -> float:
    """``value`` as a finite float, else one line naming ``name`` and the value (``unit``: for the message)."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        out = math.nan
    if isinstance(value, (bool, str)) or not math.isfinite(out):
        raise DriftlabInputError(f"{name} must be a finite number{f' ({unit})' if unit else ''}, got {value!r}")
    return out


def _positive(name: str, value, unit: str) -> float:
    """``value`` as a finite float > 0, else one line naming ``name`` and the value."""
    out = _number(name, value, unit)
    if out <= 0:
        raise DriftlabInputError(f"{name} must be > 0 {unit}, got {value!r}")
    return out


def _check_beta_ref(value, beta_max_deg: float) -> float:
    """The env's drift target |beta|, rad: finite, >= 0 (the turn gives its sign) and inside the run limit
    ``limits.beta_max`` (deg; past it the car counts as spun out). A value past the limit is refused with its
    reading in degrees, the config's angle unit: ``beta_ref=30`` is 30 rad, not 30 deg."""
    beta = _number("beta_ref", value, "rad")
    if beta < 0:
        raise DriftlabInputError(f"beta_ref = {value!r} rad: the drift target is a magnitude |beta| >= 0 (the turn "
                                 f"gives its sign)")
    limit = math.radians(beta_max_deg)
    if beta >= limit:
        raise DriftlabInputError(f"beta_ref = {value!r} rad ({math.degrees(beta):.4g} deg) is past the run limit "
                                 f"limits.beta_max = {beta_max_deg:g} deg ({limit:.4g} rad): beta_ref is in radians, "
                                 f"unlike the config's angles (if degrees were meant: beta_ref={math.radians(beta):.4g})")
    return beta


def _check_preview(preview) -> tuple[float, ...]:
    """The preview distances, m: finite and >= 0 (ahead of the car's projection; 0 is at it)."""
    try:
        items = tuple(preview)
    except TypeError:
        raise DriftlabInputError(f"preview must be a sequence of distances ahead, m, got {preview!r}") from None
    out = tuple(_number("preview", d, "m") for d in items)
    behind = [d for d in out if d < 0]
    if behind:
        raise DriftlabInputError(f"preview = {preview!r}: {behind[0]:g} m is behind the car; the distances are "
                                 f"ahead of its projection, >= 0 m")
    return out


def _check_torque_limit(torque_limit) -> tuple[float, float] | None:
    """``torque_limit`` as a (front, rear) pair of finite torques > 0, N m (None: the default, mu Fz r)."""
    if torque_limit is None:
        return None
    need = "torque_limit must be a (front, rear) pair of axle torques > 0, N m"
    try:
        pair = tuple(torque_limit)
    except TypeError:
        raise DriftlabInputError(f"{need} (one number is not taken for both axles), got {torque_limit!r}") from None
    if len(pair) != 2:
        raise DriftlabInputError(f"{need}, got {torque_limit!r}: {len(pair)} value{'s' * (len(pair) != 1)}")
    for axle, t in zip(("front", "rear"), pair):
        if _number(f"torque_limit {axle}", t, "N m") <= 0:
            raise DriftlabInputError(f"{need}, got {torque_limit!r} ({axle} {t!r})")
    return float(pair[0]), float(pair[1])


def _merge(name: str, defaults: dict, given: dict | None, positive: bool = False) -> dict:
    out = dict(defaults)
    for k, v in (given or {}).items():
        if k not in defaults:
            raise DriftlabInputError(f"unknown {name} key {k!r}; known: {', '.join(defaults)}")
        try:
            out[k] = float(v)
        except (TypeError, ValueError):
            raise DriftlabInputError(f"{name}.{k} must be a number, got {v!r}") from None
        if not math.isfinite(out[k]) or (positive and out[k] <= 0):
            raise DriftlabInputError(f"{name}.{k} = {v!r}: must be a finite number{' > 0' if positive else ''}")
    return out


def _check_ranges(ranges: dict) -> dict[str, tuple[float, float]]:
    out = {}
    for key in sorted(ranges):  # a fixed draw order: the same seed gives the same truth
        if key not in RANDOMIZABLE:
            raise DriftlabInputError(f"randomize: unknown key {key!r}; keys of the true [vehicle]: {', '.join(RANDOMIZABLE)}")
        try:
            lo, hi = (float(x) for x in ranges[key])
        except (TypeError, ValueError):
            raise DriftlabInputError(f"randomize.{key} must be (low, high), got {ranges[key]!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise DriftlabInputError(f"randomize.{key} = ({lo}, {hi}): need finite low <= high")
        from driftlab.config import VehicleParams
        from driftlab.errors import ConfigError

        for end in (lo, hi):  # both ends within [vehicle]'s range now, not at the first reset that draws there
            try:
                VehicleParams(**{key: end})
            except ConfigError as exc:
                raise DriftlabInputError(f"randomize.{key} = ({lo}, {hi}): {exc}") from None
        out[key] = (lo, hi)
    return out


class ControllerPolicy:
    """The config's controller (any registered kind) as a policy of a :class:`DriftEnv` (its belief: the env's config).

    ``policy(obs, info) -> action``: acts on ``info["measurement"]`` (the observation holds no
    position). In ``forces`` mode the action is the body forces the controller asks for
    (:attr:`driftlab.signals.ControlOutput.forces`; the paper's: its MPC's), which the env's lower
    layer turns into the same command the controller would send; in ``actuators`` mode, that command.
    ``clipped`` counts steps whose action had to be clipped to [-1, 1] (then the env's run
    differs from the plain closed loop's).
    """

    def __init__(self, env: DriftEnv):
        env = env.unwrapped
        self.mode, self.scale = env.action_mode, env.action_scale
        self.controller = build_controller(env.cfg, env.path)
        self.kind = env.cfg.controller.kind
        self.clipped = 0

    def reset(self) -> None:
        self.controller.reset()
        self.clipped = 0

    def __call__(self, obs, info: dict | None = None) -> np.ndarray:
        """The action for ``obs`` and the ``info`` of the same ``reset`` or ``step`` (its ``measurement`` is read)."""
        if not isinstance(info, dict) or "measurement" not in info:
            raise DriftlabInputError("ControllerPolicy is called as policy(obs, info) with the info of the same "
                                     "reset or step: the controller acts on info['measurement'] (the observation "
                                     "holds no position)")
        out = self.controller.step(info["measurement"])
        c, f = out.command, out.forces
        if self.mode == "forces":
            if f is None:
                raise DriftlabInputError(f"controller kind {self.kind!r} asks for no body forces: use "
                                         "action_mode='actuators'")
            phys = np.array((f.FXf, f.FXr, f.FYf, f.FYr))
        else:
            phys = np.array((c.delta_f, c.delta_r, c.torque_f, c.torque_r))
        a = np.asarray(phys, dtype=np.float64) / self.scale
        if np.any(np.abs(a) > 1.0):
            self.clipped += 1
            a = np.clip(a, -1.0, 1.0)
        return a


PaperMPCPolicy = ControllerPolicy
"""The name of :class:`ControllerPolicy` from when it ran the paper's controller only (the config's default kind)."""


def rollout(env, policy, episodes: int, seed: int = 0) -> list[dict]:
    """Run ``episodes`` episodes of ``policy(obs, info) -> action`` (``policy.reset()`` called if it has one).

    Episode i is reset with seed ``seed + i``. Returns per episode: ``return`` (sum of rewards),
    ``steps``, ``seconds`` (simulated), ``status`` (ok when truncated, else the limit that ended it).
    """
    out = []
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        if hasattr(policy, "reset"):
            policy.reset()
        total, steps, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(obs, info))
            total += reward
            steps += 1
            done = terminated or truncated
        out.append({"return": total, "steps": steps, "seconds": steps * env.unwrapped.T, "status": info["status"]})
    return out


def env_ids() -> tuple[str, ...]:
    """The ids this module registers: the default and one per path preset."""
    return ("driftlab/Drift-v0", *(f"driftlab/Drift-{name}-v0" for name in PRESETS))


def _register() -> None:
    for env_id in env_ids():
        if env_id in gymnasium.registry:
            continue
        preset = env_id.removeprefix("driftlab/Drift-").removesuffix("-v0")
        kwargs: dict[str, Any] = {} if env_id == "driftlab/Drift-v0" else {"path": preset}
        gymnasium.register(env_id, entry_point="driftlab.gym:DriftEnv", kwargs=kwargs, disable_env_checker=False,
                           vector_entry_point="driftlab.gym_vector:DriftVectorEnv")


_register()

__all__ = ["DriftEnv", "ControllerPolicy", "PaperMPCPolicy", "InvalidDriftAction", "MissingExtraError", "env_ids", "lower_layer", "rollout",
           "resolve_config", "ACTION_MODES"]
