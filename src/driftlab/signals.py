"""The signals that pass between the parts of a closed loop: measurement, actuator command, axle forces, and a
controller's typed output (:class:`ControlOutput`).

Plants, sensors and controllers all import these from here, so none of them depends
on another's module. Conventions: ISO 8855 (x forward, y left, yaw counter-clockwise
positive), SI units, radians; angles are never wrapped.
"""

from __future__ import annotations

import math

from dataclasses import MISSING, dataclass, fields
from collections.abc import Mapping

STATE_NAMES = ("x", "y", "psi", "beta", "omega", "v")
"""Field order of :class:`Measurement`."""
COMMAND_NAMES = ("delta_f", "delta_r", "torque_f", "torque_r")
"""Field order of :class:`ActuatorCommand`."""
AXLE_FORCE_NAMES = ("FXf", "FXr", "FYf", "FYr", "util_f", "util_r")
"""Field order of :class:`AxleForces`."""
BODY_FORCE_NAMES = ("FXf", "FXr", "FYf", "FYr")
"""Field order of :class:`BodyForces` (the MPC's input vector, eq. 10)."""
WHEEL_NAMES = ("fl", "fr", "rl", "rr")
"""Suffixes of per-wheel columns: front left, front right, rear left, rear right."""


def record(cls):
    """``@dataclass(frozen=True)`` for the small records a loop makes every step (not in the paper: speed).

    The same frozen dataclass (fields, ``replace``, ``asdict``, equality, hashing, pickling, assignment refused),
    with an ``__init__`` that fills the instance's ``__dict__`` directly instead of one ``object.__setattr__`` per
    field: 0.2 instead of 0.5 us for four fields, a few records per controller step. Fields may have plain
    defaults; a default factory, ``init=False``, ``kw_only``, ``__post_init__`` and ``__slots__`` are refused.
    """
    cls = dataclass(frozen=True)(cls)
    if "__post_init__" in vars(cls) or "__slots__" in vars(cls):
        raise TypeError(f"record {cls.__name__}: no __post_init__ or __slots__")
    env, params, annotations = {}, [], {}
    for f in fields(cls):
        if f.default_factory is not MISSING or not f.init or f.kw_only or f.name in ("self", "_record_dict"):
            raise TypeError(f"record {cls.__name__}.{f.name}: a default factory, init=False, kw_only and the names "
                            "self and _record_dict are not supported")
        annotations[f.name] = f.type
        if f.default is MISSING:
            params.append(f.name)
        else:
            env[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
    body = "".join(f"    _record_dict[{f.name!r}] = {f.name}\n" for f in fields(cls))
    exec(f"def __init__(self, {', '.join(params)}):\n    _record_dict = self.__dict__\n{body}", env)  # noqa: S102
    init = env["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__module__ = cls.__module__
    init.__annotations__ = {**annotations, "return": None}
    cls.__init__ = init
    return cls


@record
class Measurement:
    """The vehicle state (the plant's truth, or what a sensor reports of it).

    Angles are not wrapped: ``psi`` accumulates over laps.
    """

    x: float
    """Global position of the centre of gravity, m."""
    y: float
    """Global position of the centre of gravity, m."""
    psi: float
    """Yaw angle, rad (unwrapped)."""
    beta: float
    """Sideslip angle at the centre of gravity, atan2(v_y, v_x), rad."""
    omega: float
    """Yaw rate, rad/s."""
    v: float
    """Speed of the centre of gravity, m/s."""


@record
class ActuatorCommand:
    """What a controller sends to the vehicle for one controller step."""

    delta_f: float
    """Front steering angle, rad."""
    delta_r: float
    """Rear steering angle, rad."""
    torque_f: float
    """Front axle drive torque (sum of both wheels), N m."""
    torque_r: float
    """Rear axle drive torque (sum of both wheels), N m."""


ZERO_COMMAND = ActuatorCommand(0.0, 0.0, 0.0, 0.0)


@record
class AxleForces:
    """Axle forces in the body frame, N, and each axle's tire utilization |F| / (mu Fz)."""

    FXf: float
    FXr: float
    FYf: float
    FYr: float
    util_f: float
    util_r: float


@record
class BodyForces:
    """Body-frame axle forces a controller asks for (the paper's MPC output u = (FXf, FXr, FYf, FYr), eq. 10), N."""

    FXf: float
    FXr: float
    FYf: float
    FYr: float


ZERO_FORCES = BodyForces(0.0, 0.0, 0.0, 0.0)
"""The body forces of ZERO_COMMAND (what fills an actuator delay at the start)."""


class _NoDiagnostics(Mapping):
    """An empty, immutable, hashable mapping: the default diagnostics of a :class:`ControlOutput`."""

    __slots__ = ()
    __hash__ = object.__hash__

    def __getitem__(self, key):
        raise KeyError(key)

    def __iter__(self):
        return iter(())

    def __len__(self) -> int:
        return 0


NO_DIAGNOSTICS: Mapping[str, float] = _NoDiagnostics()


@record
class ControlOutput:
    """What a controller's ``step`` returns: one typed record, read by the loop, the estimator, the gym env and the FMUs.

    Nothing outside the controller reads a kind's module or a diagnostics key: the command is applied, the body
    forces go to a model-driven estimator, the diagnostics are logged as columns (the kind declares them,
    :mod:`driftlab.columns`).
    """

    command: ActuatorCommand
    """Steering angles and axle torques to hold over the next step."""
    forces: BodyForces | None = None
    """The body-frame axle forces the controller asked for (its upper layer's command); None if it asks for none
    (a controller acting on the actuators directly)."""
    diagnostics: Mapping[str, float] = NO_DIAGNOSTICS
    """Per-step values logged as the run's columns (the same keys every step)."""


@record
class FrictionEstimate(Measurement):
    """A state estimate with the road's mu estimated online (estimator kind ``friction``, not in the paper): what
    a controller that reads it uses as its belief's mu on this step (docs/identification.md)."""

    mu: float
    """Estimated road adhesion coefficient, -."""
    mu_sd: float
    """Its standard deviation, -."""
    mu_low: float
    """The lower edge of what is known of mu (eq. I.8 of docs/identification.md): its band's, raised to the grip
    bound the car has shown and to the prior's lower edge, at most mu, -."""


_isfinite = math.isfinite
STEER_PLAUSIBLE = math.pi / 2
"""Largest |steering angle| (rad) a command may hold: a road wheel turned past 90 deg rolls backwards, so a larger
value is a unit mistake (degrees where radians are expected; 90 deg given as 90.0), refused by every plant."""


def non_finite_field(rec) -> str | None:
    """The name of the first field of the flat float record ``rec`` that is not finite, or None."""
    d = rec.__dict__
    return next((k for k, v in d.items() if not math.isfinite(v)), None)


def check_measurement(meas: Measurement, v_min: float, what: str = "measurement") -> None:
    """Refuse (:class:`~driftlab.errors.MeasurementError`, one line naming the field) a state a controller cannot act
    on: a non-finite field, or v <= ``v_min`` m/s (``limits.v_min``; the model divides by v, eq. 1). The one owner
    of that check: every controller kind's step and the controller FMU call it."""
    v = meas.v
    if v > v_min and v > 0.0 and _isfinite(meas.x + meas.y + meas.psi + meas.beta + meas.omega + v):
        return  # the usual case in one sum (a NaN or an infinity anywhere makes it non-finite); cheap per step
    from driftlab.errors import MeasurementError

    bad = non_finite_field(meas)
    if bad is not None:
        raise MeasurementError(f"{what} {bad} = {getattr(meas, bad)} is not finite", bad)
    if not (meas.v > v_min and meas.v > 0.0):
        raise MeasurementError(f"{what} v = {meas.v:g} m/s: the controller needs v > limits.v_min = {max(v_min, 0.0):g} "
                               "m/s (a car at rest is not drifting; the loop stops there as stalled)", "v")


def check_command(command: ActuatorCommand) -> None:
    """Refuse (:class:`~driftlab.errors.DriftlabInputError`, one line) a command a plant cannot hold: a non-finite
    field, or a steering angle beyond :data:`STEER_PLAUSIBLE` (radians expected)."""
    c = command
    if -STEER_PLAUSIBLE <= c.delta_f <= STEER_PLAUSIBLE and -STEER_PLAUSIBLE <= c.delta_r <= STEER_PLAUSIBLE \
            and _isfinite(c.torque_f + c.torque_r):
        return  # a NaN fails the comparisons
    from driftlab.errors import DriftlabInputError

    bad = non_finite_field(c)
    if bad is not None:
        raise DriftlabInputError(f"command {bad} = {getattr(c, bad)} is not finite")
    name = "delta_f" if abs(c.delta_f) > STEER_PLAUSIBLE else "delta_r"
    value = getattr(c, name)
    raise DriftlabInputError(f"command {name} = {value:g} rad is beyond +-pi/2: radians expected ({value:g} deg would "
                             f"be {math.radians(value):.4g} rad)")
