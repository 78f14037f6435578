"""An excitation manoeuvre for identification (controller kind ``excite``; issue 23 item 1). Not in the paper;
docs/identification.md.

What :mod:`driftlab.identify` needs from a log is eq. 2 seen over its whole curve on both axles: the linear
range, the peak and past it. The manoeuvre, at each speed of ``speeds`` in turn (a schedule in time, open loop
in steering, closed loop only in speed):

1. settle: straight ahead while the speed loop brings v to the segment's speed (``settle_s``);
2. ramp steer: the front axle from 0 to ``ramp_share`` x delta_max over ``ramp_s`` and back (the rear at 0): the
   grip range, up to the steer at which the kinematic (Ackermann) turn asks ``ramp_g`` x the belief's mu g:
   delta_top = min(ramp_share delta_max, atan(L ramp_g mu g / v^2)) (an open-loop ramp to 28 deg at 16 m/s
   saturates both axles and spins the car on the way back);
3. steps in crab steering: both axles to +-``step_share`` x delta_max together, held ``hold_s``, then straight
   for ``hold_s``, ``steps`` times with alternating sign: at the step both axles' slip is about the step angle
   (past each axle's peak), then decays through the linear range as the velocity turns onto the wheels' heading;
   the return to straight is a ramp of ``return_s`` (a step back at 16 m/s spins the car); once straight, a
   torque pulse of ``pulse_share`` x the axle's capacity, drive and brake in turn (the longitudinal equation; a
   brake pulse during the step saturates the front and spins the car at 16 m/s).

Commands stay within the limits by construction: steering within [mpc] delta_max and moved at most
``steer_rate`` deg/s, each axle's drive torque within ``torque_share`` x mu F_z r of the belief (the friction
capacity the plant can transmit). The speed loop: torque = k_v m (v_seg - v) r shared by the driven axles, clipped. Only the actuators of the
belief's drivetrain move (a rear-driven, front-steered car gets no rear steer and no front torque), so the
log is the command the car applied.
4. a held drift (``drift_s``, after the last speed): a drift controller of the registry (``drift_kind``; by the
   drivetrain: ``sideslip-mpc`` for 4WD-4WS, ``rwd-sideslip`` for RWD-FWS, whose drift is a power-over: the rear
   axle at its friction circle under the drive force) holds ``drift_beta`` on a circle of ``drift_radius`` at
   ``drift_speed``, the circle laid from the car's pose at the drift's start (the measurement handed to it in the
   circle's frame); the kind's own defaults otherwise.

Speeds, times, rates and the drift's circle are the paper car's (L 2.91 m, mu 1), carried to the belief's car
by dynamic similarity (``scale = "froude"``, eq. I.30-I.32 of docs/identification.md): lengths by
l = L / L_paper, speeds by sqrt(l mu / mu_paper), times by sqrt(l mu_paper / mu); steering angles and the
torques' shares of mu F_z r are dimensionless and stay. ``scale = "none"`` drives the numbers as given.
The manoeuvre leaves any reference path; the ``excite`` command lifts [limits] e_d_max for it
(:func:`driftlab.excite.excite_config`).
"""

from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass

from driftlab.config import Config, Params, PartConfig, VehicleParams, param
from driftlab.control import CONTROLLERS
from driftlab.drivetrain import drivetrain_of
from driftlab.errors import ConfigError
from driftlab.registry import Column
from driftlab.signals import ActuatorCommand, ControlOutput, Measurement, check_measurement

PHASE_SETTLE, PHASE_RAMP, PHASE_STEP, PHASE_DRIFT = 0, 1, 2, 3
"""Phase codes of the ``excite_phase`` column."""
L_PAPER, MU_PAPER = VehicleParams().L, VehicleParams().mu
"""The car the manoeuvre's numbers are given for (the paper's: wheelbase 2.91 m, mu 1)."""
DRIFT_KINDS = {"4wd-4ws": "sideslip-mpc", "rwd-fws": "rwd-sideslip"}
"""``drift_kind = "auto"``: the drift controller of each drivetrain (none for the others: no drift segment)."""
TIMES = ("settle_s", "ramp_s", "hold_s", "return_s", "pulse_s", "drift_s")
"""The parameters that are durations (scaled by the time factor)."""
DRIFT_COLUMNS = ("beta_ref", "e_d", "e_phi")
"""The drift controller's columns excite passes on in its held drift (NaN before it)."""
NO_DRIFT = dict.fromkeys(DRIFT_COLUMNS, math.nan)


@dataclass(frozen=True)
class ExciteParams(Params):
    """The excitation manoeuvre (not in the paper; docs/identification.md)."""

    SECTION = "controller"

    speeds: list = param([6.0, 9.0, 12.0], "m/s", "segment speeds, driven in turn (about the project's drift speed, "
                         "v_ref 10 m/s; at 16 m/s the open-loop crab step spins the car, measured)", len=3, gt=0, le=60)
    settle_s: float = param(3.0, "s", "straight ahead at the start of each segment", ge=0, le=60)
    ramp_s: float = param(8.0, "s", "front ramp steer from 0 to its top (and as long back)", gt=0, le=120)
    ramp_share: float = param(0.8, "-", "top of the ramp steer at most this share of [mpc] delta_max", gt=0, le=1)
    ramp_g: float = param(1.0, "-", "top of the ramp steer: the kinematic turn's lateral acceleration, share of "
                          "the belief's mu g", gt=0, le=3)
    step_share: float = param(0.5, "-", "crab-steer step angle as a share of [mpc] delta_max", gt=0, le=1)
    hold_s: float = param(2.0, "s", "each step held, then straight for as long", gt=0, le=60)
    return_s: float = param(1.0, "s", "each step's return to straight as a ramp of this length (a step back at "
                            "16 m/s spins the car)", gt=0, le=60)
    steps: int = param(4, "-", "crab-steer steps per segment (sign alternating)", ge=0, le=50)
    steer_rate: float = param(180.0, "deg/s", "steering rate limit of the commands", gt=0)
    torque_share: float = param(0.5, "-", "each axle's torque within this share of the belief's mu F_z r", gt=0, le=1)
    pulse_share: float = param(0.3, "-", "torque pulse after each step (once straight; drive and brake in turn), "
                               "share of the belief's mu F_z r (above 1: past the capacity believed, the wheels spin or lock)", ge=0, le=2)
    pulse_s: float = param(0.0, "s", "length of each torque pulse (0: the whole straight half of the step)", ge=0,
                           le=60)
    k_v: float = param(0.5, "1/s", "speed loop gain: axle force (k_v m (v_seg - v)) / 2", ge=0, le=1000)
    drift_s: float = param(20.0, "s", "the held drift after the last speed (0: none)", ge=0, le=600)
    drift_kind: str = param("auto", "-", "the drift controller: a controller kind with a beta_ref, or auto (by the "
                            "drivetrain: sideslip-mpc for 4wd-4ws, rwd-sideslip for rwd-fws, else none), or none")
    drift_beta: float = param(-30.0, "deg", "the drift's beta_ref (the paper's circle30 drift)", ge=-60, le=60)
    drift_radius: float = param(30.0, "m", "the drift's circle (the paper's 30 m)", gt=0, le=1e4)
    drift_speed: float = param(10.0, "m/s", "the drift's reference speed (the paper's 10 m/s; rwd-sideslip lets it "
                               "float)", gt=0, le=100)
    scale: str = param("froude", "-", "froude: the numbers are the paper car's, carried to the belief's L and mu by "
                       "dynamic similarity (docs/identification.md, eq. I.30-I.32); none: as given",
                       choices=("froude", "none"))

    def segment_s(self) -> float:
        """Length of one speed's segment, s."""
        return self.settle_s + 2.0 * self.ramp_s + 2.0 * self.hold_s * self.steps

    def schedule_s(self, drifts: bool) -> float:
        """Length of the whole schedule, s: the speeds' segments and, if ``drifts``, the held drift."""
        return len(self.speeds) * self.segment_s() + (self.drift_s if drifts else 0.0)


def similarity(vehicle) -> tuple[float, float, float]:
    """(length, speed, time) factors from the paper car to ``vehicle`` (eq. I.30): l = L / L_paper,
    sqrt(l mu / mu_paper), sqrt(l mu_paper / mu). Not in the paper."""
    ell, m = vehicle.L / L_PAPER, vehicle.mu / MU_PAPER
    return ell, math.sqrt(ell * m), math.sqrt(ell / m)


def scaled(p: ExciteParams, vehicle) -> ExciteParams:
    """``p`` carried to ``vehicle`` by :func:`similarity` (``scale = "froude"``), else ``p``: speeds and the drift's
    speed times the speed factor, durations times the time factor, the steering rate and k_v over it, the drift's
    radius times the length factor (eq. I.31)."""
    if p.scale == "none":
        return p
    ell, sv, st = similarity(vehicle)
    return dataclasses.replace(p, speeds=[v * sv for v in p.speeds], **{k: getattr(p, k) * st for k in TIMES},
                               steer_rate=p.steer_rate / st, k_v=p.k_v / st, drift_radius=p.drift_radius * ell,
                               drift_speed=p.drift_speed * sv, scale="none")


def drift_kind_of(p: ExciteParams, vehicle) -> str:
    """The drift controller's kind (``drift_kind``, ``auto`` resolved by the belief's drivetrain), or "none"."""
    kind = DRIFT_KINDS.get(vehicle.drivetrain, "none") if p.drift_kind == "auto" else p.drift_kind
    if kind == "excite" or (kind != "none" and kind not in CONTROLLERS):
        raise ConfigError(f"controller.drift_kind = {p.drift_kind!r}: not a drift controller; known: auto, none, "
                          + ", ".join(k for k in CONTROLLERS.names() if k != "excite"))
    return "none" if p.drift_s <= 0 else kind


def schedule(p: ExciteParams, delta_max: float, t: float, grip: float,
             drifts: bool = False) -> tuple[int, float, float, float, float]:
    """(phase, front steer target rad, rear steer target rad, segment speed m/s, torque pulse share) at time t, s;
    after the last segment the held drift if ``drifts`` (PHASE_DRIFT, the drift's speed), else its steps repeat.
    ``grip``: L mu g of the belief, m^2/s^2 (the ramp's top)."""
    seg = p.segment_s()
    if drifts and t >= len(p.speeds) * seg:
        return PHASE_DRIFT, 0.0, 0.0, p.drift_speed, 0.0
    i = int(t // seg)
    i = min(i, len(p.speeds) - 1)
    v_seg = p.speeds[i]
    tau = t - i * seg
    cycle = 2.0 * p.hold_s * p.steps
    if tau >= seg and cycle > 0:  # past the last segment: its steps repeat
        tau = seg - cycle + (tau - seg) % cycle
    elif tau >= seg:
        return PHASE_SETTLE, 0.0, 0.0, v_seg, 0.0
    if tau < p.settle_s:
        return PHASE_SETTLE, 0.0, 0.0, v_seg, 0.0
    tau -= p.settle_s
    top = min(p.ramp_share * delta_max, math.atan(p.ramp_g * grip / (v_seg * v_seg)))
    if tau < 2.0 * p.ramp_s:
        up = tau / p.ramp_s
        return PHASE_RAMP, top * (up if up <= 1.0 else 2.0 - up), 0.0, v_seg, 0.0
    tau -= 2.0 * p.ramp_s
    k = int(tau // (2.0 * p.hold_s))
    d = (1.0 if k % 2 == 0 else -1.0) * p.step_share * delta_max
    back = (tau - 2.0 * k * p.hold_s - p.hold_s) / p.return_s
    if back >= 0.0:  # the straight half of the step, reached by a ramp
        on = back >= 1.0 and (p.pulse_s <= 0.0 or (back - 1.0) * p.return_s < p.pulse_s)
        pulse = p.pulse_share * (1.0 if k % 2 == 0 else -1.0) if on else 0.0
        return PHASE_STEP, d * max(0.0, 1.0 - back), d * max(0.0, 1.0 - back), v_seg, pulse
    return PHASE_STEP, d, d, v_seg, 0.0


class ExciteController:
    """The schedule of the module doc with a rate-limited steering and a speed loop in the torques, then the held
    drift by a controller of the registry."""

    name = "excite"
    course = "excite manoeuvre"
    """What it drives instead of the run's path (the loop's metrics name it as the run's path; figures draw no path
    reference and no e_d against it, only the held drift's circle where it applies)."""

    def __init__(self, cfg: Config, params: ExciteParams):
        veh = cfg.controller.vehicle  # the belief: the capacities the torques stay within
        self.p, self.veh = scaled(params, veh), veh
        self.T = cfg.mpc.T
        self._v_min = cfg.limits.v_min  # a state at or below it is refused (check_measurement)
        self.delta_max = math.radians(cfg.mpc.delta_max)
        self.grip = (veh.a + veh.b) * veh.mu * veh.g
        self.cap = (veh.mu * veh.Fz_f * veh.r, veh.mu * veh.Fz_r * veh.r)  # N m per axle
        self.drivetrain = drivetrain_of(veh)  # only the actuators the car has: the log is what was applied
        kind = drift_kind_of(self.p, veh)
        self.drift = None if kind == "none" else drift_controller(cfg, kind, self.p)
        self.reset()

    def reset(self) -> None:
        self.k = 0
        self.delta = [0.0, 0.0]
        self.origin = None

    def step(self, meas: Measurement) -> ControlOutput:
        check_measurement(meas, self._v_min)
        p = self.p
        phase, df, dr, v_seg, pulse = schedule(p, self.delta_max, self.k * self.T, self.grip, self.drift is not None)
        self.k += 1
        if phase == PHASE_DRIFT:
            inner = self._drift_step(meas)
            return ControlOutput(self.drivetrain.enforce(inner.command), None,
                                 {"excite_phase": float(phase), "v_seg": v_seg,
                                  "v_ref": inner.diagnostics.get("v_ref", v_seg),
                                  **{k: inner.diagnostics.get(k, math.nan) for k in DRIFT_COLUMNS}})
        dmax = math.radians(p.steer_rate) * self.T
        for i, target in enumerate((df, dr)):
            move = min(max(target - self.delta[i], -dmax), dmax)
            self.delta[i] = min(max(self.delta[i] + move, -self.delta_max), self.delta_max)
        driven = self.drivetrain.driven
        force = (1.0 / sum(driven)) * p.k_v * self.veh.m * (v_seg - meas.v)  # per driven axle, N (as 0.5 * ... on 4WD)
        torques = []
        for cap, has in zip(self.cap, driven):
            lim = max(p.torque_share, p.pulse_share) * cap
            torques.append(min(max(force * self.veh.r + pulse * cap, -lim), lim) if has else 0.0)
        cmd = self.drivetrain.enforce(ActuatorCommand(self.delta[0], self.delta[1], torques[0], torques[1]))
        return ControlOutput(cmd, None, {"excite_phase": float(phase), "v_seg": v_seg, "v_ref": v_seg, **NO_DRIFT})

    def _drift_step(self, meas: Measurement) -> ControlOutput:
        """The drift controller's output, the measurement handed to it in the frame of its circle: origin at the
        car's position at the drift's start, x along its velocity then (the circle's start tangent)."""
        if self.origin is None:
            self.origin = (meas.x, meas.y, meas.psi + meas.beta)
            self.drift.reset()
        x0, y0, chi = self.origin
        c, s = math.cos(chi), math.sin(chi)
        dx, dy = meas.x - x0, meas.y - y0
        local = Measurement(c * dx + s * dy, -s * dx + c * dy, meas.psi - chi, meas.beta, meas.omega, meas.v)
        return self.drift.step(local)

    def summary(self) -> dict:
        return {}


def drift_controller(cfg: Config, kind: str, p: ExciteParams):
    """A controller of ``kind`` (its defaults, beta_ref ``drift_beta``) on a circle of ``drift_radius`` at
    ``drift_speed``, built through the registry as a run builds it (its own start checks included)."""
    from driftlab.paths import PATHS, build_path

    entry = CONTROLLERS[kind]
    defaults = entry.params()
    if not hasattr(defaults, "beta_ref"):
        raise ConfigError(f"controller.drift_kind = {kind!r}: the kind holds no beta_ref; give a drift controller")
    params = dataclasses.replace(defaults, beta_ref=p.drift_beta)
    path = PartConfig("circle", PATHS["circle"].params(radius=p.drift_radius))
    inner = cfg.replace(controller=dataclasses.replace(cfg.controller, kind=kind, params=params), path=path,
                        scenario=dataclasses.replace(cfg.scenario, v_ref=p.drift_speed))
    return entry.build(inner, params, build_path(path, cfg.controller.vehicle))


PROFILES: dict[str, dict[str, object]] = {
    "limit-pulse": {"pulse_share": 1.2, "pulse_s": 0.3},
}
"""Named parameter sets, not defaults (docs/identification.md). 'limit-pulse', for a tyre whose full sliding lies
near the steering limit (the rc-10 preset's Fiala tyre slides at 32.5 deg front, 28.8 deg rear, with delta_max 35
deg: no step passes it, measured): the pulses on the straight asked 20 % past the believed capacity mu F_z r (a
truth up to 1.2 times the belief's mu still saturates), for 0.3 s at the paper car's scale (a pulse over the
whole straight stops the car at the first speed, measured), so the axles reach the friction circle in
longitudinal slip (eq. I.33)."""


EXCITE_COLUMNS = (
    Column("excite_phase", "-", "excite's phase: 0 settle, 1 front ramp steer, 2 crab-steer steps, 3 held drift"),
    Column("v_seg", "m/s", "excite's segment speed (the speed loop's target)"),
    Column("v_ref", "m/s", "the speed excite tracked: v_seg, in the held drift the drift controller's v_ref"),
    Column("beta_ref", "rad", "the held drift's sideslip reference (its controller's); NaN before: none commanded"),
    Column("e_d", "m", "the held drift's lateral error to its circle (eq. 4, its controller's); NaN before: no path"),
    Column("e_phi", "rad", "the held drift's course error to its circle (eq. 4); NaN before"),
)


@CONTROLLERS.register("excite", ExciteParams, columns=EXCITE_COLUMNS, profiles=PROFILES, sections=("mpc.T", "mpc.delta_max"),
                      doc="not in the paper: an excitation manoeuvre for identification (ramp steer, crab-steer "
                          "steps with torque pulses at three speeds, a held drift; docs/identification.md)")
def build_excite(cfg: Config, params: ExciteParams, path) -> ExciteController:
    return ExciteController(cfg, params)
