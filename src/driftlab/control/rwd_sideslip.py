"""A sideslip-reference drift controller for a rear-driven, front-steered car (kind ``rwd-sideslip``). Not in the paper.

A RWD-FWS car has two inputs, the front steering delta and the rear drive force F_xr; its model is
:class:`driftlab.control.rwd_drift.RwdDriftModel` (eq. 1, the front tyre of eq. 2 or Fiala, the rear lateral
force bounded by the friction circle under F_xr). On a circle of curvature kappa a steady state has three balances
for the unknowns among (beta, v, delta, F_xr): with two inputs one of beta and v is held, the other follows
(docs/derivations.md section 16). Where a drift is asked for (beta_ref's target is not 0) this controller holds
beta and the path and lets the speed float to the drift's own (the choice of the Stanford drift controllers,
Goh and Gerdes): the steady state at (kappa, beta_ref) with the speed free (eq. 16.1). In grip (target 0: a
straight, a grip section) it holds the path's speed and the sideslip follows (eq. 16.2), braking with the rear within
its friction circle (eq. 16.14). On a path with a speed profile a drift is held only where its own speed is within
the plan, grip at the plan elsewhere (eq. 16.15; both not in the paper). Each step:

- beta_ref as sideslip-mpc's (:func:`driftlab.control.sideslip.ramp_target`, :func:`~driftlab.control.sideslip.ramp`):
  ``beta_ref`` in a left turn, mirrored in a right one, 0 on a straight, a path's drift profile instead of the
  constant, moved at most ``beta_rate``; the yaw rate held is kappa v* - d beta_ref/dt (the course held while the
  sideslip turns);
- the steady state (x*, u*) of the model there, kept while (kappa, beta_ref) or (kappa, v_r) stay;
- u = u* - K z: a discrete LQR (zero-order hold at T) on the tracking model linearized there (e_d, e_phi of eq. 4-5
  and beta, omega, v about x*; eq. 16.3-16.5) with integral action on e_d and on the held output (beta - beta_ref
  in a drift, v - v_r in grip), so the steady state is the plant's own, not the belief's.

The belief is one axle on its static load each (the default) or, with ``h_cg`` > 0, two wheels per axle on
quasi-static loads with the drive split equally (eq. 16.8): the preset's double-track plant needs the second, and a
vehicle preset gives it (:func:`driftlab.vehicles.controller_beliefs`). The profile 'entry' (eq. 16.9-16.11) enters a
drift from grip at the friction limit: it waits for the turn-in, ramps slower and weighs the path harder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from driftlab.config import Config, Params, param
from driftlab.control import CONTROLLERS
from driftlab.control.reference import KAPPA_STRAIGHT, REFERENCE_COLUMNS, Reference
from driftlab.control.rwd_drift import (MIN_DRIFT_BETA, RWD_COLUMNS, S_BETA, RwdDriftModel, WheelLoads, lqr_gain,
                                        require_rwd_belief)
from driftlab.control.sideslip import SIDESLIP_COLUMNS, ramp, ramp_target
from driftlab.errors import ConfigError
from driftlab.paths import ReferencePath
from driftlab.registry import Column
from driftlab.signals import ActuatorCommand, ControlOutput, Measurement, check_measurement
from driftlab.tires.axle import peak_slip

PROFILES: dict[str, dict[str, object]] = {
    "entry": {"entry_turn_in": True, "beta_rate": 12.0, "q_d": 100.0, "q_int_d": 10.0},
}
"""Named parameter sets, not defaults (chosen on measured runs of issue 22's P1 case, docs/derivations.md section 16,
"Drift entry"). 'entry', for a drift entered from grip at the start on a circle at the friction limit: the ramp waits
for the turn-in (eq. 16.9), beta_ref moves at 12 deg/s (the yaw rate asked during the ramp, kappa v + |beta_ref
rate|, within 35 % of the drift's; 60 asks 2.7 times it), and the path weighs in Bryson's terms with e_d 0.1 m and
its integral 0.32 m s (the defaults' 1 m and 1 m s let the beta terms, 1 deg, take the whole of the inputs in the
entry). Measured, double-track plant with the wheel-load belief: RMS e_d 0.27 m for beta_rate 10-15 deg/s, 0.47 m at
8 deg/s (benchmarks/results/rwd_sideslip.json)."""

Z_D, Z_PHI, Z_BETA, Z_OMEGA, Z_V, Z_ID, Z_IY = range(7)
"""Indices of the LQR state: e_d, e_phi, the deviations of (beta, omega, v) from the steady state, the integrals of
e_d and of the held output."""
U_DELTA, U_FX = 0, 1
"""Indices of the inputs: the front steering delta, the rear drive force F_xr."""
DRIFT, GRIP = 0, 1
"""Modes: beta held (the speed free), or the speed held (the sideslip free)."""
F_YR = 3
"""Index of the rear lateral force F_Yr in :meth:`RwdDriftModel.forces`' (F_Xf, F_Xr, F_Yf, F_Yr)."""
EQ_BETA, EQ_V, EQ_DELTA, EQ_FX = range(4)
"""Indices of a steady state (beta*, v*, delta*, F_xr*), rad, m/s, rad, N (:meth:`RwdSideslipController.steady_state`)."""


@dataclass(frozen=True)
class RwdSideslipParams(Params):
    """The RWD sideslip controller (not in the paper); T and delta_max are [mpc]'s. The LQR weights are Bryson's
    1 / (largest wanted deviation)^2 (the units say of what), not tuned on runs."""

    SECTION = "controller"

    beta_ref: float = param(-20.0, "deg", "sideslip held in a left (kappa > 0) turn, mirrored in a right turn; a "
                            "path's drift profile replaces it (-20: issue 22's P1 case)", ge=-60, le=60, radians_hint=True)
    beta_rate: float = param(60.0, "deg/s", "rate limit of beta_ref (sideslip-mpc's default)", gt=0)
    kappa_straight: float = param(KAPPA_STRAIGHT, "1/m", "beta_ref = 0 where |kappa| is below this", ge=0)
    beta_accel: float = param(0.0, "deg/s^2", "acceleration limit of beta_ref (0: none; sideslip-mpc's)", ge=0)
    q_d: float = param(1.0, "1/m^2", "LQR weight on e_d (1 m)", ge=0)
    q_phi: float = param(100.0, "1/rad^2", "LQR weight on e_phi (0.1 rad)", ge=0)
    q_beta: float = param(3283.0, "1/rad^2", "LQR weight on beta - beta* (1 deg)", ge=0)
    q_omega: float = param(100.0, "s^2/rad^2", "LQR weight on omega - omega* (0.1 rad/s)", ge=0)
    q_v: float = param(1.0, "s^2/m^2", "LQR weight on v - v* (1 m/s: in a drift the speed is let float)", ge=0)
    q_int_d: float = param(1.0, "1/(m s)^2", "LQR weight on the integral of e_d (1 m s)", ge=0)
    q_int_y: float = param(3283.0, "-", "LQR weight on the integral of the held output: beta - beta_ref in a drift "
                           "(1 deg s, 1/(rad s)^2), v - v_r in grip (as 1/(m/s s)^2)", ge=0)
    r_delta: float = param(100.0, "1/rad^2", "LQR weight on the steering deviation (0.1 rad)", gt=0)
    r_fx: float = param(1e-6, "1/N^2", "LQR weight on the drive-force deviation (1 kN)", gt=0)
    fx_margin: float = param(0.98, "-", "the rear drive force is held below this share of mu F_zr (and braking in grip "
                                "within this share of the rear's friction circle, eq. 16.14)", gt=0, lt=1)
    h_cg: float = param(0.0, "m", "the belief's CG height for quasi-static wheel loads (eq. 16.8; 0: one axle on its "
                        "static load each, the single-track belief)", ge=0, le=10)
    track_f: float = param(1.55, "m", "the belief's front track width (with h_cg > 0)", gt=0, le=10)
    track_r: float = param(1.55, "m", "the belief's rear track width (with h_cg > 0)", gt=0, le=10)
    roll_stiffness_front: float = param(0.55, "-", "the belief's front share of the roll stiffness (with h_cg > 0)",
                                        gt=0, lt=1)
    entry_turn_in: bool = param(False, "-", "a drift entry from grip (beta_ref at rest at 0, a target that is not) "
                                "starts once the yaw rate has reached the course rate kappa v of the path in the turn's "
                                "direction (docs/derivations.md eq. 16.9; profile 'entry')")
    check_equilibrium: bool = param(True, "-", "refuse, before the run, a drift whose steady state (the speed free) "
                                    "the controller's model does not have at the path's start")


class RwdSideslipController:
    """beta_ref along the path, the model's steady state there, LQR with integral action about it."""

    name = "rwd-sideslip"

    def __init__(self, cfg: Config, path: ReferencePath, params: RwdSideslipParams):
        veh = cfg.controller.vehicle  # belief
        require_rwd_belief(veh, self.name)
        self.cfg, self.p, self.veh = cfg, params, veh
        self._v_min = cfg.limits.v_min  # a state at or below it is refused (check_measurement)
        self.reference = Reference.of(cfg, path)
        loads = (WheelLoads(params.h_cg, params.track_f, params.track_r, params.roll_stiffness_front)
                 if params.h_cg > 0.0 else None)
        self.model = RwdDriftModel(veh, cfg.controller.tire, loads)
        self.T = cfg.mpc.T
        self.delta_max = math.radians(cfg.mpc.delta_max)
        self.fx_max = params.fx_margin * veh.mu * veh.Fz_r  # the drive bound; the belief has no motor limit
        self.beta_star = math.radians(params.beta_ref)
        self.alpha_peak = peak_slip(self.model.kind, veh.Fz_f, veh.mu, self.model.Bf, self.model.Cf)
        self.rate_step = math.radians(params.beta_rate) * self.T
        self.accel_step = math.radians(params.beta_accel) * self.T
        p = params
        self.Q = np.diag((p.q_d, p.q_phi, p.q_beta, p.q_omega, p.q_v, p.q_int_d, p.q_int_y))
        self.R = np.diag((p.r_delta, p.r_fx))
        self.reset()

    def reset(self) -> None:
        self.s = 0.0
        self.beta_ref, self.beta_ref_rate = 0.0, 0.0  # the run starts in grip: beta_ref ramps in
        self.integral = np.zeros(2)  # of e_d (m s) and of the held output
        self._key: tuple | None = None
        self._drift_key: tuple | None = None  # (kappa, beta) of the drift steady state kept in self._drift_eq
        self._drift_eq: np.ndarray | None = None
        self.eq: np.ndarray | None = None  # (beta*, v*, delta*, F_xr*)
        self.K: np.ndarray | None = None
        self.mode = GRIP
        self.equilibrium_failures = self.lqr_failures = 0

    def target(self, s: float, kappa: float) -> float:
        """beta_ref's target (rad) at arc length ``s`` (m) and curvature ``kappa`` (1/m), before the rate limit."""
        star = self.reference.drift_ahead(s, 0.0, 1)
        return ramp_target(kappa, self.beta_star if star is None else float(star[0]), self.p.kappa_straight)

    def steady_state(self, mode: int, kappa: float, beta_ref: float, v_r: float) -> np.ndarray | None:
        """(beta*, v*, delta*, F_xr*) of the model: beta_ref held, the speed free (DRIFT, eq. 16.1), or v_r held,
        the sideslip free (GRIP, eq. 16.2); from the last one, else from a first guess; None if none."""
        veh, last = self.veh, self.eq
        if mode == DRIFT:
            guesses = [] if last is None else [last[1:]]
            v0 = math.sqrt(veh.mu * veh.g / max(abs(kappa), 1e-6))
            guesses += [np.array((v0, beta_ref + veh.a * kappa, math.copysign(s * self.fx_max, -beta_ref * kappa)))
                        for s in (0.5, 0.2, 0.9)]
            for g in guesses:
                z = self.model.steady_at_beta(kappa, beta_ref, g, self.delta_max, self.fx_max)
                if z is not None and self.front_below_peak(beta_ref, kappa * z[0], z[0], z[1]):
                    return np.array((beta_ref, *z))
            return None
        # the grip branch: from the last grip state, else from kinematic steering; a drift root (sideslip against
        # the turn beyond MIN_DRIFT_BETA) is not one
        guesses = ([np.array((last[0], last[2], last[3]))] if last is not None and self.mode == GRIP else []) \
            + [np.array((0.0, veh.L * kappa, 0.0))]
        for g in guesses:
            z = self.model.drift_equilibrium(kappa * v_r, v_r, g, self.delta_max, self.fx_max)
            if z is not None and -math.copysign(1.0, kappa) * z[0] <= MIN_DRIFT_BETA:
                return np.array((z[0], v_r, z[1], z[2]))
        return None

    def brake_bound(self, eq: np.ndarray, kappa: float) -> float:
        """Eq. 16.14 (not in the paper): the largest braking force (N, >= 0) the rear axle takes in grip about the
        steady state ``eq`` on curvature ``kappa``: within ``fx_margin`` of its friction circle at the load its own
        braking leaves it (the belief's h_cg; 0: the static load), with the steady state's lateral force F_Yr*."""
        veh = self.veh
        k = self.p.fx_margin * veh.mu
        beta, v, delta, fx = eq
        fyr = self.model.forces(beta, kappa * v, v, delta, fx)[F_YR]
        c, w = k * self.p.h_cg / veh.L, k * veh.Fz_r  # F^2 + F_Yr*^2 = (w - c F)^2
        # the root (sqrt(root) - c w) / (1 - c^2) rationalized: no pole at c = 1 (h_cg = L / (k mu), a tall belief)
        room = w * w - fyr * fyr
        if room <= 0.0:
            return 0.0
        return room / (c * w + math.sqrt(c * c * w * w + (1.0 - c * c) * room))

    def drift_within_plan(self, kappa: float, beta: float, v_r: float) -> bool:
        """Eq. 16.15 (not in the paper): whether a drift at (``kappa``, ``beta``) may be held at planned speed
        ``v_r`` (m/s): always without a speed profile on the path; with one, where the drift's own speed (16.1) is not
        above the plan (which is the road's limit there); not where 16.1 has no root. The root is kept for
        :meth:`_hold`."""
        if not self.reference.has_speed_profile:
            return True
        key = (round(kappa, 6), round(beta, 6))
        if key != self._drift_key:
            self._drift_key, self._drift_eq = key, self.steady_state(DRIFT, kappa, beta, v_r)
        return self._drift_eq is not None and self._drift_eq[EQ_V] <= v_r

    def turning_in(self, target: float, kappa: float, meas: Measurement) -> bool:
        """Eq. 16.9: beta_ref at rest at 0, a drift asked for, and the yaw rate short of the course rate kappa v
        (rad/s) in the turn's direction: the entry waits (a ramp under way, e.g. a reversal, never does)."""
        return (self.beta_ref == 0.0 and self.beta_ref_rate == 0.0 and target != 0.0
                and kappa * (meas.omega - kappa * meas.v) < 0.0)

    def drive_bounds(self, kappa: float, fx_eq: float) -> tuple[float, float]:
        """(lower, upper) bound of F_xr (N) about the steady state held on curvature ``kappa`` (eq. 16.6): in a
        drift on F_xr*'s side of 0 (the lateral capacity is monotone in F_xr only there) within ``fx_margin`` mu
        F_zr; in grip braking too, down to eq. 16.14's bound (not in the paper)."""
        if self.mode == GRIP:
            return -self.brake_bound(self.eq, kappa), self.fx_max
        return (0.0, self.fx_max) if fx_eq > 0.0 else (-self.fx_max, 0.0) if fx_eq < 0.0 else (-self.fx_max,
                                                                                                 self.fx_max)

    def front_below_peak(self, beta: float, omega: float, v: float, delta: float) -> bool:
        """The front tyre's slip below its peak (the steering still acts) at this state and steering; always, with
        wheel loads, whose drift may have the front wheels sliding (docs/derivations.md eq. 16.8)."""
        if self.model.loads is not None:
            return True
        theta_f = math.atan2(v * math.sin(beta) + self.veh.a * omega, v * math.cos(beta))
        return abs(theta_f - delta) <= self.alpha_peak

    def gain(self, mode: int, kappa: float, eq: np.ndarray):
        """The LQR design (K 2 x 7, H, G of :func:`~driftlab.control.rwd_drift.lqr_gain`) about the steady state
        ``eq`` on curvature ``kappa``: :func:`tracking_matrices` with the integrals of e_d and of the held output
        (eq. 16.5); None without a stabilizing solution."""
        A5, B5 = tracking_matrices(self.model, kappa, eq)
        A, B = np.zeros((7, 7)), np.zeros((7, 2))
        A[:5, :5], B[:5] = A5, B5
        A[Z_ID, Z_D] = 1.0
        A[Z_IY, Z_BETA if mode == DRIFT else Z_V] = 1.0
        return lqr_gain(A, B, self.Q, self.R, self.T, value=True)

    def _hold(self, mode: int, kappa: float, v_r: float, target: float) -> None:
        """The steady state and gain for (mode, kappa, beta_ref or v_r), recomputed when these change; where
        beta_ref's has none, the last one held, or at the start the target's (the one the build checked)."""
        key = (mode, round(kappa, 6), round(self.beta_ref, 6) if mode == DRIFT else round(v_r, 4))
        if key == self._key:
            return
        drift_key = (round(kappa, 6), round(self.beta_ref, 6))
        eq = (self._drift_eq if mode == DRIFT and drift_key == self._drift_key
              else self.steady_state(mode, kappa, self.beta_ref, v_r))
        if eq is None:
            self.equilibrium_failures += 1
            if self.eq is not None:
                return  # hold the last one (counted)
            eq = self.steady_state(mode, kappa, target, v_r)
            if eq is None:
                raise ConfigError(no_steady_state_message(self.veh, kappa, self.beta_ref, v_r))
        design = self.gain(mode, kappa, eq)
        if design is None:
            self.lqr_failures += 1
            if self.K is None:
                raise ConfigError(f"rwd-sideslip: no stabilizing LQR gain about the steady state at radius "
                                  f"{1.0 / abs(kappa) if kappa else math.inf:.1f} m, beta {math.degrees(eq[EQ_BETA]):.1f} deg")
            design = (self.K, self.H, self.G)
        if mode != self.mode:
            self.integral[1] = 0.0  # the held output changed
        self.eq, (self.K, self.H, self.G), self.mode, self._key = eq, design, mode, key

    def step(self, meas: Measurement) -> ControlOutput:
        check_measurement(meas, self._v_min)
        proj = self.reference.at(meas, self.s)  # e_d, e_phi of eq. 4 at the projection
        self.s = proj.s
        kappa, v_r = proj.kappa_r, proj.v_r
        target = self.target(proj.s, kappa)
        if self.p.entry_turn_in and self.turning_in(target, kappa, meas):
            target = 0.0  # eq. 16.9: grip (v_r held) until the turn-in has built the yaw rate
        before = self.beta_ref, self.beta_ref_rate
        self.beta_ref, self.beta_ref_rate = ramp(*before, target, self.rate_step, self.accel_step, self.T)
        mode = DRIFT if (target != 0.0 or self.beta_ref != 0.0) else GRIP
        # judged on the drift asked for, not the ramp's way there: a shallower drift's own speed is higher (16.1)
        if mode == DRIFT and not self.drift_within_plan(kappa, target if target != 0.0 else self.beta_ref, v_r):
            mode = GRIP  # eq. 16.15: the plan's speed held, beta_ref back towards 0
            self.beta_ref, self.beta_ref_rate = ramp(*before, 0.0, self.rate_step, self.accel_step, self.T)
        self._hold(mode, kappa, v_r, target)
        beta_eq, v_eq, delta_eq, fx_eq = self.eq
        omega_eq = kappa * v_eq - self.beta_ref_rate  # the course held while beta_ref moves
        held = meas.beta - self.beta_ref if self.mode == DRIFT else meas.v - v_r
        z = np.array((proj.e_d, proj.e_phi, meas.beta - beta_eq, meas.omega - omega_eq, meas.v - v_eq, *self.integral))
        # the input bounds (eq. 16.6): past its peak the front tyre gives no more force (eq. 2 less, Fiala none), so
        # the steering stays within the peak slip of the axle's velocity angle; the lateral capacity
        # sqrt((mu F_zr)^2 - F_xr^2) is monotone in F_xr only on F_xr*'s side of 0, where the linearization holds
        # (a drift; in grip braking down to eq. 16.14's bound)
        theta_f = math.atan2(meas.v * math.sin(meas.beta) + self.veh.a * meas.omega, meas.v * math.cos(meas.beta))
        d_lo, d_hi = max(theta_f - self.alpha_peak, -self.delta_max), min(theta_f + self.alpha_peak, self.delta_max)
        if d_lo > d_hi:
            d_lo, d_hi = -self.delta_max, self.delta_max
        f_lo, f_hi = self.drive_bounds(kappa, fx_eq)
        u_eq = np.array((delta_eq, fx_eq))
        lo, hi = np.array((d_lo, f_lo)) - u_eq, np.array((d_hi, f_hi)) - u_eq
        du, _ = box_qp_2(self.H, self.G @ z, lo, hi)  # the LQR's one-step cost under the bounds (eq. 16.7)
        delta, fxr = (float(q) for q in u_eq + du)
        step = self.T * np.array((proj.e_d, held))
        gate = integrates(self.K[:, Z_ID:], step, du, lo, hi)
        if self.mode == GRIP:  # the speed is held through the drive: its integral stops with the drive at its bound
            gate[Z_IY - Z_ID] = integrates(self.K[U_FX:, Z_IY:], step[Z_IY - Z_ID:], du[U_FX:], lo[U_FX:], hi[U_FX:])[0]
        self.integral += step * gate
        cmd = ActuatorCommand(delta, 0.0, 0.0, fxr * self.veh.r)
        diag = {"e_d": proj.e_d, "e_phi": proj.e_phi, "e_v": meas.v - v_r, "e_omega": meas.omega - omega_eq,
                "omega_r": omega_eq, "kappa_r": kappa, "s_path": proj.s, "v_ref": v_r, "e_beta": meas.beta - self.beta_ref,
                "beta_ref": self.beta_ref, "beta_eq": float(beta_eq), "v_eq": float(v_eq), "delta_eq": float(delta_eq),
                "FXr_eq": float(fx_eq), "FXr_cmd": fxr}
        return ControlOutput(cmd, None, diag)  # no body forces asked for: it commands the actuators

    def summary(self) -> dict:
        """The failure counts, and where beta_ref's target came from: ``"path"`` (its drift profile) or
        ``"beta_ref"`` (the constant), as sideslip-mpc's."""
        return {"equilibrium_failures": int(self.equilibrium_failures), "lqr_failures": int(self.lqr_failures),
                "failed_steps": int(self.lqr_failures),
                "beta_star_source": "path" if self.reference.has_drift_profile else "beta_ref"}


def tracking_matrices(model: RwdDriftModel, kappa: float, eq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A (5 x 5) and B (5 x 2) of the tracking model in (e_d, e_phi, beta, omega, v) and (delta, F_xr), linearized at
    the steady state ``eq`` = (beta*, v*, delta*, F_xr*) on curvature ``kappa`` (1/m): eq. 4-5's path rows (the true
    partial -kappa^2 v of e_phi_dot in e_d) over :meth:`RwdDriftModel.linearize`'s body rows (eq. 16.3-16.5)."""
    beta, v = eq[EQ_BETA], eq[EQ_V]
    Ab, Bb = model.linearize(np.array((beta, kappa * v, v)), eq[EQ_DELTA:])
    A, B = np.zeros((5, 5)), np.zeros((5, 2))
    A[Z_D, Z_PHI] = v  # e_d_dot = v sin(e_phi)
    A[Z_PHI, Z_D] = -kappa * kappa * v  # e_phi_dot = omega + beta_dot - kappa v cos(e_phi) / (1 - kappa e_d)
    A[Z_PHI, Z_BETA:] = Ab[S_BETA] + (0.0, 1.0, -kappa)
    B[Z_PHI] = Bb[S_BETA]
    A[Z_BETA:, Z_BETA:], B[Z_BETA:] = Ab, Bb
    return A, B


def integrates(K_int: np.ndarray, step: np.ndarray, du: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Anti-windup by conditional integration: per integrator (columns of ``K_int``, the gain's on the integrals), 1
    if some input it acts on (u = -K z) is free to move the way ``step`` pushes it, 0 if every such input is at
    the bound it pushes against."""
    out = np.ones(len(step))
    for i in range(len(step)):
        push = -K_int[:, i] * step[i]
        blocked = [(p > 0.0 and d >= h) or (p < 0.0 and d <= low) for p, d, low, h in zip(push, du, lo, hi) if p != 0.0]
        if blocked and all(blocked):
            out[i] = 0.0
    return out


def box_qp_2(H: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, bool]:
    """The minimizer of u' H u + 2 g' u (H 2 x 2 positive definite) over the box lo <= u <= hi, exactly: the
    unconstrained one if inside, else the best of each edge's minimizer (one input at a bound, the other clipped)
    and the corners; and whether a bound is active."""
    u = -np.linalg.solve(H, g)
    if np.all(u >= lo) and np.all(u <= hi):
        return u, False
    best, cost = None, math.inf
    for i in (0, 1):
        j = 1 - i
        for b in (lo[i], hi[i]):
            c = np.empty(2)
            c[i] = b
            c[j] = min(max(-(g[j] + H[j, i] * b) / H[j, j], lo[j]), hi[j])
            q = c @ H @ c + 2.0 * g @ c
            if q < cost:
                best, cost = c, q
    return best, True


def no_steady_state_message(vehicle, kappa: float, beta: float, v_r: float) -> str:
    radius = 1.0 / abs(kappa) if kappa else math.inf
    return (f"rwd-sideslip: the controller's model has no RWD-FWS steady state with beta {math.degrees(beta):.1f} deg "
            f"on radius {radius:.1f} m at mu = {vehicle.mu:g} (any speed; grip: at v_r {v_r:g} m/s) within the "
            "steering limit and the front tyre's peak (docs/derivations.md section 16)")


def check_start(cfg: Config, params: RwdSideslipParams, path: ReferencePath) -> None:
    """ConfigError (one line) when the model has no steady state for what the path asks at its start."""
    ctrl = RwdSideslipController(cfg, path, params)
    kappa = path.point(0.0).kappa_r
    target = ctrl.target(0.0, kappa)
    v_r = ctrl.reference.speed(0.0)
    mode = DRIFT if target != 0.0 and ctrl.drift_within_plan(kappa, target, v_r) else GRIP  # eq. 16.15
    if ctrl.steady_state(mode, kappa, target, v_r) is None:
        raise ConfigError(no_steady_state_message(ctrl.veh, kappa, target, v_r))


RWD_SIDESLIP_COLUMNS = (
    Column("omega_r", "rad/s", "yaw rate of the steady state held: kappa v* - d beta_ref / dt (not in the paper)"),
    *(c for c in SIDESLIP_COLUMNS if c.name in ("e_beta", "beta_ref")),
    *RWD_COLUMNS,
    Column("v_eq", "m/s", "speed of the steady state held (in a drift the model's drift speed, not v_r)"),
)
"""The columns rwd-sideslip writes beyond (or, omega_r, other than) the reference's."""


@CONTROLLERS.register("rwd-sideslip", RwdSideslipParams, profiles=PROFILES, capabilities=("drift-profile", "rwd-fws-drift"),
                      columns=(*(c for c in REFERENCE_COLUMNS if c.name != "omega_r"), *RWD_SIDESLIP_COLUMNS),
                      sections=("mpc.T", "mpc.delta_max", "scenario"),
                      doc="not in the paper: RWD-FWS drift holding beta_ref and the path with the speed free (front "
                          "steer, rear drive force; LQR with integral action about the model's steady state)")
def build_rwd_sideslip(cfg: Config, params: RwdSideslipParams, path: ReferencePath) -> RwdSideslipController:
    if params.check_equilibrium:
        check_start(cfg, params, path)
    return RwdSideslipController(cfg, path, params)
