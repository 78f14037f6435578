"""A sideslip-reference drift controller (controller kind ``sideslip-mpc``). Not in the paper.

The paper's hierarchy (eq. 4-20: incremental LTV-MPC on body-frame axle forces with the
friction octagon and rate bounds, then the inverse tire of Algorithm 1) with the sideslip
as a fifth tracked output, ``e_beta = beta - beta_ref`` (docs/derivations.md, section 7),
so the drift angle is commanded instead of emerging from the model bias. What differs
from kind ``paper`` (docs/sideslip-mpc.md):

- the error model has the e_beta row and the exact affine term of the linearization
  (its own ``affine_term``, on), so no model bias is left for the drift to come from;
- disturbance compensation with integral action: the raw one-step estimate d_k
  (its own ``compensation = "direct"``, eq. 17 with its own ``gamma = 1``), which also integrates the
  mismatch of the lower layer's per-axle tire belief against the road;
- anti-windup for saturated steering (its own ``anti_windup``, on);
- these four keys are its own table's (with its own defaults): [mpc]'s ``compensation``, ``gamma``,
  ``affine_term`` and ``anti_windup`` are refused for this kind when set, never silently overridden;
- beta_ref along the path: ``beta_ref`` degrees in a left turn, mirrored in a right one,
  0 where |kappa| < ``kappa_straight``, moved at most ``beta_rate`` deg/s, so
  grip -> drift -> grip and a reversal are commanded as ramps; a path's drift profile (a
  waypoint file's ``beta`` column, or ``[path] beta`` per section) replaces the constant;
- the yaw-rate reference is eq. 9's minus d(beta_ref)/dt (holding the course while the
  sideslip turns needs omega = kappa v - beta_ref_dot), and, with ``preview``, the horizon
  sees kappa, beta_ref and omega_r at every predicted step (time-varying condensing);
- the lower layer evaluates eq. 3 at the middle of the held step (``allocation_midstep``);
  options for the drift transitions (docs/derivations.md, section 10): an acceleration limit of
  beta_ref from the lateral-force rate bound (``beta_accel_auto``), the forces past the control
  horizon following the curvature ahead (``tail_feedforward``), a drift entry from grip that waits
  for the turn-in (``entry_turn_in``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from driftlab.config import Config, Params, param
from driftlab.control import CONTROLLERS
from driftlab.control.hierarchical import MPC_COLUMNS, ControlStep, HierarchicalController
from driftlab.control.mpc import HorizonReference
from driftlab.control.reference import KAPPA_STRAIGHT, REFERENCE_COLUMNS, ReferencePoint
from driftlab.kernels import jit, jit_inline
from driftlab.models.tracking import E_BETA, E_D, E_OMEGA, E_PHI, E_V, wrap_angle, yaw_rate_reference
from driftlab.paths import ReferencePath
from driftlab.paths.speed import OCTAGON_FACE
from driftlab.registry import Column
from driftlab.signals import FrictionEstimate, Measurement


@dataclass(frozen=True)
class SideslipParams(Params):
    """The sideslip-reference MPC (not in the paper). The rest of its parameters are [mpc] and [allocation]."""

    SECTION = "controller"

    beta_ref: float = param(-30.0, "deg", "sideslip held in a left (kappa > 0) turn; mirrored in a right turn "
                            "(the drift of a CCW circle has beta < 0); a path's drift profile ([path] beta, a waypoint "
                            "file's beta column) replaces it", ge=-60, le=60, radians_hint=True)
    beta_weight: float = param(3000.0, "-", "output weight on e_beta (issue 10's prototype: 3000 on the circle "
                               "and spiral; profile 'reversal' for a figure-8)", ge=0, le=1e12)
    beta_rate: float = param(60.0, "deg/s", "rate limit of beta_ref (issue 10's prototype: 40-80)", gt=0)
    kappa_straight: float = param(KAPPA_STRAIGHT, "1/m", "beta_ref = 0 where |kappa| is below this (straights)", ge=0)
    beta_accel: float = param(0.0, "deg/s^2", "acceleration limit of beta_ref (0: none, a ramp at beta_rate whose "
                              "corners jump omega_r by beta_rate)", ge=0)
    beta_accel_auto: bool = param(False, "-", "not in the paper: beta_accel from the MPC's lateral-force rate bound, the "
                                  "yaw acceleration whose moment the two axles add in one step, (a + b) dFY_max T / I_z of "
                                  "the belief (76 deg/s^2 at the defaults; docs/derivations.md eq. 10.1); replaces beta_accel")
    beta_lead: float = param(0.0, "s", "beta_ref's target is read at the curvature v_r beta_lead ahead (0: where the "
                             "vehicle is; |beta_ref| / beta_rate centres a reversal's ramp on the curvature switch)", ge=0, le=10)
    preview: bool = param(True, "-", "the horizon sees kappa, beta_ref and omega_r ahead (false: frozen, as the paper)")
    compensation: str = param("direct", "-", "error compensation (eq. 17-18; replaces mpc.compensation): direct, the raw "
                              "d_k; filtered, d_k through the low-pass of mpc.lp_tau (profile 'noisy')",
                              choices=("none", "direct", "filtered"))
    gamma: float = param(1.0, "-", "attenuation of the disturbance over the horizon (eq. 18; replaces mpc.gamma): 1, "
                         "the disturbance accumulates over the whole horizon, or the action is not integral", gt=0, le=1)
    affine_term: bool = param(True, "-", "the linearization's exact constant term (replaces mpc.affine_term): on, so no "
                              "model bias is left for the drift to come from")
    anti_windup: bool = param(True, "-", "on a saturated steering axle feed the MPC the force the tire delivers "
                              "(replaces mpc.anti_windup)")
    saturation: str = param("command", "-", "torque of an axle at its steering limit, as the paper controller's "
                            "controller.saturation: command (eq. 20 as written; what every result of "
                            "docs/sideslip-mpc.md was measured with) | delivered-lateral | projected",
                            choices=("command", "delivered-lateral", "projected"))
    tail_feedforward: bool = param(False, "-", "not in the paper: past the control horizon the predicted forces follow "
                                   "the centripetal force of the curvature ahead (rate-bounded as eq. 13) instead of "
                                   "being held at the last free step's (docs/derivations.md eq. 10.3)")
    entry_turn_in: bool = param(False, "-", "not in the paper: a drift entry from grip (beta_ref at rest at 0, a target "
                                "that is not) starts only once the yaw rate has reached eq. 9's reference in the turn's "
                                "direction, so the drift is not asked for while the car is still turning in "
                                "(docs/sideslip-mpc.md)")
    allocation_midstep: bool = param(True, "-", "not in the paper: the lower layer evaluates eq. 3 at the middle of the "
                                     "held step (beta, omega moved by eq. 1 under the commanded forces) instead of at its "
                                     "start (false: the paper's Algorithm 1 on the measurement; docs/derivations.md eq. 10.2)")
    check_equilibrium: bool = param(True, "-", "refuse, before the run, a request whose drift has no equilibrium "
                                    "in the controller's model (driftlab.experiments.equilibrium)")
    mu_plan: str = param("estimate", "-", "not in the paper: the online mu the drift check and the speed plan act on: "
                         "estimate (the estimate's mu) | band (the lower edge of what is known of it: its band's, "
                         "raised to the grip bound the car has shown and to the prior's; docs/identification.md eq. I.8)",
                         choices=("estimate", "band"))
    h_cg: float = param(0.0, "m", "not in the paper: the belief's CG height for longitudinal load transfer, as the paper "
                        "controller's controller.h_cg (docs/derivations.md eq. 17.1-17.3; 0: static axle loads, bit for "
                        "bit); a vehicle preset with a double-track plant table gives its h_cg", ge=0, le=10)
    speed_plan: bool = param(False, "-", "not in the paper: under an online mu below the belief's, the path's speed is "
                             "capped by its friction-limited speed profile (docs/paths.md eq. P1-P4) at the planning mu, "
                             "on the octagon's inscribed circle cos(pi/8) (docs/identification.md eq. I.9)")


PROFILES: dict[str, dict[str, object]] = {
    "reversal": {"beta_ref": -20.0, "beta_weight": 1e4, "beta_rate": 60.0, "allocation_midstep": True,
                 "tail_feedforward": True},
    "noisy": {"compensation": "filtered"},
    "entry": {"entry_turn_in": True},
    "cautious": {"mu_plan": "band", "speed_plan": True},
}
"""Named parameter sets, not defaults (chosen on measured runs, docs/sideslip-mpc.md). 'reversal', for a
figure-8: issue 10's prototype needed a beta weight >= 1e4, beta* 20 deg and a rate of 40-80 deg/s
(60: the middle); the lower layer aimed at the middle of the held step halved the RMS error there
(now the default); the forces past the control horizon following the curvature ahead
(tail_feedforward) took the R 20 m figure-8 under issue 10's bounds, but change nothing on a circle
and leave the spiral 2-3 mm worse, so it is not a default. (The acceleration limit of the rate bounds,
beta_accel_auto, lowered the RMS of the figure-8 further but made its Monte Carlo worse, so it is in
no profile.) 'entry', for a drift entered from grip at the start: the entry waits for the turn-in;
better on the circle and the spiral, mixed elsewhere, so not a default. 'noisy', for noisy
measurements: the raw d_k of 'direct' accumulates the noise of every step over the horizon; the
low-pass of eq. 17 (mpc.lp_tau) keeps the integral action (gamma = 1) without it. 'cautious', for a road
whose mu is not known (with the online estimate, estimator kind friction): the drift check and the speed
act on the lower edge of the estimate's band until the estimate has narrowed it, and the path's speed
is capped by the friction-limited profile there (docs/identification.md eq. I.8-I.9); chosen for issue
23's friction-unknown sweep, not a default."""


class SideslipController(HierarchicalController):
    """The paper's hierarchy tracking (e_d, e_phi, e_v, e_omega, e_beta). Build once per run."""

    name = "sideslip-mpc"

    def __init__(self, cfg: Config, path: ReferencePath, params: SideslipParams, profile: bool = False):
        self.params = params
        # its own table holds these (REPLACES): [mpc]'s are refused when set (driftlab.config.check_unread)
        mp = dataclasses.replace(cfg.mpc, **{key.split(".")[1]: getattr(params, key.split(".")[1]) for key in REPLACES})
        q = (*cfg.mpc.Q, params.beta_weight)
        self.beta_star = math.radians(params.beta_ref)
        self.rate_step = math.radians(params.beta_rate) * cfg.mpc.T  # largest move of beta_ref per step
        veh = cfg.controller.vehicle
        accel = (yaw_feasible_accel(veh.a, veh.b, veh.Iz, cfg.mpc.dFY_max, cfg.mpc.T) if params.beta_accel_auto
                 else math.radians(params.beta_accel))
        self.accel_step = accel * cfg.mpc.T  # largest change of its rate per step
        super().__init__(cfg, path, profile=profile, preview=params.preview, mpc=mp, q=q, saturation=params.saturation,
                         h_cg=params.h_cg)
        if params.allocation_midstep:  # the command is held over [t, t + T]: eq. 3 aimed at its middle
            self._half_step = 0.5 * self.T
        Np = self.mp.Np
        # the references' workspace (written in place each step by sideslip_references): constants, then the
        # horizon's kappa, omega_r, beta_ref and the tail's input moves
        self._n_ahead = n = Np + 2 if self.preview else 2
        tail = self.preview and params.tail_feedforward
        ws = np.zeros(N_REF_PARAMS + 3 * n - 2 + (4 * Np if tail else 0))
        par = ws[:N_REF_PARAMS]
        par[R_KAPPA_STRAIGHT], par[R_RATE_STEP] = params.kappa_straight, self.rate_step
        par[R_ACCEL_STEP], par[R_T], par[R_ENTRY] = self.accel_step, self.T, float(params.entry_turn_in)
        par[R_TAIL], par[R_MASS], par[R_A], par[R_B] = float(tail), veh.m, veh.a, veh.b
        par[R_NC], par[R_DU_MAX:R_DU_MAX + 4] = self.mp.Nc, self.mpc.du_max[:4]
        par[R_K1], par[R_K2] = self.mp.k1, self.mp.k2
        self._ref_ws = ws
        self._beta_star_h = np.full(n, self.beta_star)  # the targets' beta* ahead; refilled from a drift profile
        self._profiled = self.reference.has_drift_profile
        kappa_h, self._ref_omega, beta_h, u_tail = reference_views(ws, n)
        u_tail = u_tail.reshape((Np, 4)) if tail else None
        # B stays at the measured beta over the horizon (eq. 8); evaluating it at the sideslip asked
        # for at each step was measured worse on the figure-8 (docs/sideslip-mpc.md)
        # not in the paper: a path's speed plan ahead (eq. P8), refilled in place each step
        self._v_h = (np.zeros(n - 1) if self.preview and (self.reference.has_speed_profile or params.speed_plan)
                     else None)
        self._no_v = np.zeros(0)
        self._horizon = (HorizonReference(kappa_h, self._ref_omega, beta_h[:-1], u_tail, v_r=self._v_h)
                         if self.preview else None)

    MU_GRID = 0.05
    """Not in the paper: the online mu is rounded down to this grid for the drift check (:meth:`drift_cap`)."""

    SPEED_STEP = 0.5
    """Not in the paper: m/s by which :meth:`drift_limits` lowers a speed at which no sideslip holds (eq. I.5)."""

    def drift_limits(self, kappa: float, v_r: float, beta_star: float) -> tuple[float, float]:
        """Not in the paper (docs/identification.md eq. I.5): (the largest |beta*| rad up to |``beta_star``|, the
        speed m/s) whose drift on the curvature ``kappa`` (1/m) has an equilibrium in the controller's model at its
        online mu (rounded down to MU_GRID): at ``v_r`` (m/s; the speed then inf, no cap) where a sideslip from the
        asked one to grip holds there, else at the fastest speed below it on SPEED_STEP's grid where one does.
        (inf, inf) where no check is asked for (``check_equilibrium`` off, a mu not below the belief's, that the
        check before the run passed, a straight, grip) or none holds at any speed. Kept per (mu, R, v, beta*)."""
        if not self._mu_lowered() or beta_star == 0.0 or abs(kappa) < self.params.kappa_straight:
            return math.inf, math.inf
        mu = self._mu_on_grid(self.mu_plan)
        target = self.target(kappa, beta_star)
        key = (mu, round(1.0 / kappa, 1), round(v_r, 1), round(target, 4))
        if key not in self._caps:
            from driftlab.experiments.equilibrium import largest_drift

            cfg, v, v_cap = self.cfg.with_belief(mu=key[0]), key[2], math.inf
            held = largest_drift(cfg, key[1], v, math.degrees(target))
            while held is None and v > 2.0 * self.SPEED_STEP:  # none holds, grip included: too fast (eq. I.5)
                v -= self.SPEED_STEP
                v_cap, held = v, largest_drift(cfg, key[1], v, math.degrees(target))
            self._caps[key] = (math.inf, math.inf) if held is None else (abs(math.radians(held)), v_cap)
        return self._caps[key]

    def drift_cap(self, kappa: float, v_r: float, beta_star: float) -> float:
        """The sideslip part of :meth:`drift_limits`, rad."""
        return self.drift_limits(kappa, v_r, beta_star)[0]

    def _mu_lowered(self) -> bool:
        """The equilibrium check is asked for and the planning mu is below the belief's: the only case that
        :meth:`drift_limits` can cap."""
        return self.params.check_equilibrium and self.mu_plan < self.vehicle.mu

    @property
    def mu_plan(self) -> float:
        """Not in the paper (docs/identification.md eq. I.8): the online mu the drift check and the speed plan act
        on, -: the estimate's (``mu_plan = "estimate"``), or the lower edge of what is known of it, the estimate's
        ``mu_low`` (``"band"``). The belief's mu without an estimate."""
        if self.params.mu_plan == "estimate" or self._mu_low is None:
            return self.mu
        return min(self.mu, self._mu_low)

    def _advance(self, meas: Measurement) -> ControlStep:
        if isinstance(meas, FrictionEstimate):  # the lower edge the planning mu is read from (not in the paper)
            self._mu_low = meas.mu_low
        return super()._advance(meas)

    def speed_cap(self, s: float) -> float:
        """Not in the paper (docs/identification.md eq. I.9): the friction-limited speed (m/s) at arc length ``s``
        (m) of the path's speed profile at the planning mu rounded down to MU_GRID, on the octagon's inscribed
        circle (share cos(pi/8) of mu g); inf without ``speed_plan`` or where the planning mu is not lowered."""
        prof = self._speed_profile()
        return math.inf if prof is None else prof.at(s)

    def _speed_profile(self):
        """The :class:`driftlab.paths.speed.SpeedProfile` of :meth:`speed_cap`, planned once per mu; None where none
        applies."""
        if not (self.params.speed_plan and self._mu_lowered()):
            return None
        mu = self._mu_on_grid(self.mu_plan)
        if mu not in self._plans:
            from driftlab.paths.speed import plan

            path, reference = self.reference.path, self.reference
            # an endless path is planned as far as its default run can go (as [path] speed = "auto" does)
            length = path.length if math.isfinite(path.length) else reference.v_ref * path.default_duration + 100.0
            # eq. I.9: the share of mu g is the octagon's inscribed circle (eq. 12), the plan's OCTAGON_FACE
            self._plans[mu] = plan(path, reference.speed, mu, OCTAGON_FACE, 0.0, 0.0, length)
        return self._plans[mu]

    def _mu_on_grid(self, mu: float) -> float:
        """``mu`` rounded down to MU_GRID (at least MU_GRID), to 4 decimals: the key of the checks kept."""
        return round(max(math.floor(mu / self.MU_GRID + 1e-9) * self.MU_GRID, self.MU_GRID), 4)

    def _limit_reference(self, ref: ReferencePoint) -> ReferencePoint:
        """Not in the paper: the path's reference with its speed lowered to :meth:`drift_limits`' where no sideslip
        holds at it under the online mu (eq. I.5); the sideslip cap of the same check is kept for :meth:`_tracking`."""
        if not self._mu_lowered():  # every step of a run without an online mu: no path lookups for a cap of inf
            self._cap = math.inf
            return ref
        v_path = ref.v_r
        v_r = min(v_path, self.speed_cap(ref.s))  # eq. I.9: the speed the planning mu allows here
        at = ref.s + v_r * self.params.beta_lead
        star = float(self.reference.drift_ahead(at, v_r, 1)[0]) if self._profiled else self.beta_star
        self._cap, v_cap = self.drift_limits(self.reference.kappa(at), v_r, star)
        v_r = min(v_r, v_cap)
        if v_r >= v_path:
            return ref
        return dataclasses.replace(ref, v_r=v_r, omega_r=ref.omega_r * v_r / v_path)  # eq. 9 scales with v_r

    def reset(self) -> None:
        super().reset()
        self._caps: dict[tuple, tuple[float, float]] = {}
        self._plans: dict[float, object] = {}  # speed profiles per planning mu (eq. I.9), kept over the run
        self._mu_low: float | None = None  # the last estimate's lower edge (eq. I.8)
        self._cap = math.inf
        self.beta_ref = 0.0  # the run starts in grip: beta_ref ramps in from 0
        self.beta_ref_rate = 0.0
        self._started = False

    def target(self, kappa: float, beta_star: float | None = None) -> float:
        """The sideslip asked for at curvature ``kappa`` (1/m) where the path asks for ``beta_star`` (rad; None:
        the constant ``beta_ref``), before the rate limit, rad."""
        return ramp_target(kappa, self.beta_star if beta_star is None else beta_star, self.params.kappa_straight)

    def _ramp(self, beta_ref: float, rate: float, target: float) -> tuple[float, float]:
        """One step of the limiter toward ``target``: (beta_ref, its rate) after T."""
        return ramp(beta_ref, rate, target, self.rate_step, self.accel_step, self.T)

    def beta_ref_ahead(self, kappa: np.ndarray, beta_star: np.ndarray | None = None) -> np.ndarray:
        """The limited beta_ref at steps 0..len(kappa)-1 from the present value, rad, toward the targets at ``kappa``
        (1/m) and ``beta_star`` (rad, one a step; None: the constant ``beta_ref``)."""
        kappa = np.asarray(kappa, dtype=float)
        star = np.full(len(kappa), self.beta_star) if beta_star is None else np.asarray(beta_star, dtype=float)
        return ramp_ahead(self.beta_ref, self.beta_ref_rate, kappa, star, self.params.kappa_straight, self.rate_step,
                          self.accel_step, self.T)

    def _tracking(self, meas: Measurement, ref: ReferencePoint):
        lead, v_r, reference, n = self.params.beta_lead, ref.v_r, self.reference, self._n_ahead
        k_now = reference.kappa(ref.s + v_r * lead)
        kappa = reference.kappa_ahead(ref.s, v_r, n)
        kappa_target = kappa if lead == 0.0 else reference.kappa_ahead(ref.s + v_r * lead, v_r, n)
        if self._profiled:  # the drift profile at the targets' arc lengths (those kappa_target was read at)
            self._beta_star_h = reference.drift_ahead(ref.s + v_r * lead, v_r, n)
        star, cap = self._beta_star_h, self._cap  # the check of _limit_reference, at the path's speed
        if cap < abs(float(star[0])):  # an online mu under which the drift asked for has no equilibrium
            star = np.clip(star, -cap, cap)
        v_ahead = self._no_v
        if self._v_h is not None:
            v_ahead = self._speed_ahead(ref.s, v_r, n)
            if v_ahead[0] > v_r:  # lowered under an online mu (_limit_reference): that speed the ceiling ahead
                v_ahead = np.minimum(v_ahead, v_r)
            self._v_h[:] = v_ahead[:n - 1]
        x = np.empty(len(self.error_names))
        # e_phi (eq. 4) and eq. 9 are computed again inside the kernel, with beta_ref's rate taken out
        self.beta_ref, self.beta_ref_rate = sideslip_references(
            self._ref_ws, x, kappa, kappa_target, star, self.beta_ref, self.beta_ref_rate, self._started,
            k_now, ref.psi_r, ref.kappa_r, v_r, ref.e_d, meas.psi, meas.v, meas.omega, meas.beta, v_ahead)
        self._started = True
        return x, float(self._ref_omega[0]), self._horizon

    def _speed_ahead(self, s: float, v_r: float, n: int) -> np.ndarray:
        """The path's planned speed at the n arc lengths ahead (m/s; [scenario] v_ref where it has no plan), capped by
        the speed profile at the planning mu (eq. I.9) where one applies."""
        reference = self.reference
        v_ahead = reference.speed_ahead(s, v_r, n)
        if v_ahead is None:
            v_ahead = np.full(n, reference.v_ref)
        prof = self._speed_profile()
        if prof is not None:
            v_ahead = np.minimum(v_ahead, np.interp(s + reference.offsets(v_r, n), prof.s, prof.v, period=prof.period))
        return v_ahead

    def summary(self) -> dict:
        """The paper controller's summary, and where beta* came from: ``"path"`` (its drift profile) or ``"beta_ref"``."""
        return {**super().summary(), "beta_star_source": "path" if self._profiled else "beta_ref"}

    REFERENCE_NAMES = ("beta_ref",)

    def _references_logged(self) -> tuple[float, ...]:
        return (float(self.beta_ref),)


def yaw_feasible_accel(a: float, b: float, Iz: float, dFY_max: float, T: float) -> float:
    """Not in the paper: the acceleration limit of beta_ref (rad/s^2) whose corners the MPC can follow within one
    step. A corner of the limiter steps omega_r's slope (omega_r = kappa v - beta_ref_dot) by beta_accel (twice that
    where speeding up turns into braking), i.e. the yaw moment by I_z beta_accel; the rate bounds of eq. 13 let
    a FYf - b FYr change by at most (a + b) dFY_max T per step (the axles moving oppositely). docs/derivations.md
    eq. 10.1."""
    return (a + b) * dFY_max * T / Iz


@jit
def tail_feedforward(beta: float, v: float, course_rate: np.ndarray, m: float, a: float, b: float, Nc: int,
                     du_max: np.ndarray) -> np.ndarray:
    """Not in the paper: the input moves past the control horizon, (Np, 4) N in (FXf, FXr, FYf, FYr), that turn the
    course of the MPC's own model (eq. 1 with B at the measured ``beta`` rad and ``v`` m/s, eq. 8) at
    ``course_rate[j]`` rad/s: the force m v course_rate perpendicular to the velocity, split between the axles
    without a yaw moment (FY b/L, a/L; FX halves). Row j is u_c[j] - u_c[Nc - 1] for j >= Nc, 0 before, moved at
    most ``du_max`` (eq. 13's rate bounds, N per step) from row to row. docs/derivations.md eq. 10.3."""
    out = np.zeros((len(course_rate) - 1, 4))
    tail_feedforward_into(out, beta, v, course_rate, m, a, b, Nc, du_max)
    return out


@jit
def tail_feedforward_into(out: np.ndarray, beta: float, v: float, course_rate: np.ndarray, m: float, a: float, b: float,
                          Nc: int, du_max: np.ndarray) -> None:
    """:func:`tail_feedforward` written into ``out`` (Np, 4), whose rows before Nc are zero."""
    Np = len(course_rate) - 1
    L = a + b
    dirs = np.array((-0.5 * math.sin(beta), -0.5 * math.sin(beta), b / L * math.cos(beta), a / L * math.cos(beta)))
    for j in range(Nc, Np):
        want = m * v * (course_rate[j] - course_rate[Nc - 1]) * dirs
        out[j] = np.minimum(np.maximum(want, out[j - 1] - du_max), out[j - 1] + du_max)


REF_PARAMS = ("kappa_straight", "rate_step", "accel_step", "T", "entry_turn_in", "tail_feedforward", "m",
              "a", "b", "Nc", "k1", "k2", "du_max")
"""The constants at the head of the references' workspace (:func:`sideslip_references`); du_max has four entries."""
(R_KAPPA_STRAIGHT, R_RATE_STEP, R_ACCEL_STEP, R_T, R_ENTRY, R_TAIL, R_MASS, R_A, R_B, R_NC, R_K1, R_K2,
 R_DU_MAX) = range(len(REF_PARAMS))
N_REF_PARAMS = R_DU_MAX + 4


@jit_inline
def reference_views(ws: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The views of the references' workspace for ``n`` curvatures ahead: the horizon's kappa (n - 1), omega_r
    (n - 1), beta_ref (n), and the tail's input moves (flat, 4 (n - 2) entries, or none)."""
    o = N_REF_PARAMS
    return ws[o:o + n - 1], ws[o + n - 1:o + 2 * n - 2], ws[o + 2 * n - 2:o + 3 * n - 2], ws[o + 3 * n - 2:]


@jit
def sideslip_references(ws: np.ndarray, x: np.ndarray, kappa: np.ndarray, kappa_target: np.ndarray,
                        beta_star: np.ndarray, beta_ref: float,
                        rate: float, started: bool, k_now: float, psi_r: float, kappa_r: float, v_r: float, e_d: float,
                        psi: float, v: float, omega: float, beta: float, v_ahead: np.ndarray) -> tuple[float, float]:
    """One step of the sideslip references (not in the paper), in one call: e_phi (eq. 4) and eq. 9's yaw-rate
    reference from the projection (psi_r rad, kappa_r 1/m, e_d m) and the measurement, beta_ref's limiter moved
    toward the target at ``k_now`` (1/m; unless it is the first step, or a drift entry waits for the turn-in), then into the
    workspace ``ws`` (its layout: :data:`REF_PARAMS`, then n - 1 curvatures, n - 1 yaw-rate references, n sideslip
    references, and the tail's (Np, 4) input moves with ``tail_feedforward``) the horizon's references from
    the ``n = len(kappa)`` curvatures ahead (``kappa_target`` and ``beta_star``, rad: the curvatures and the drift
    asked for where beta_ref's targets are read, ``k_now`` and ``beta_star[0]`` the first), and the error
    state (e_d, e_phi, e_v, e_omega, e_beta) into ``x``. ``v_ahead``: the planned speed at the n arc lengths ahead
    (m/s; empty: v_r throughout). Returns beta_ref (rad) and its rate (rad/s)."""
    T = ws[R_T]
    n = kappa.shape[0]
    e_phi = wrap_angle(psi + beta - psi_r)  # eq. 4
    omega_9 = yaw_rate_reference(e_d, e_phi, kappa_r, v_r, ws[R_K1], ws[R_K2])  # eq. 9
    target = ramp_target(k_now, beta_star[0], ws[R_KAPPA_STRAIGHT])
    # not in the paper: a drift entry from grip waits until the car has turned in (entry_turn_in)
    waiting = ws[R_ENTRY] != 0.0 and waits_for_turn_in(beta_ref, rate, target, k_now, omega, omega_9)
    if started and not waiting:
        beta_ref, rate = ramp(beta_ref, rate, target, ws[R_RATE_STEP], ws[R_ACCEL_STEP], T)
    kappa_h, omega_h, beta_h, tail = reference_views(ws, n)
    if waiting:  # the horizon sees beta_ref held at 0: when the entry will start is not known
        beta_h[:] = 0.0
    else:
        ramp_ahead_into(beta_h, beta_ref, rate, kappa_target, beta_star, ws[R_KAPPA_STRAIGHT], ws[R_RATE_STEP],
                        ws[R_ACCEL_STEP], T)
    yaw_rate_ahead(omega_h, omega_9, v_r, kappa, kappa_r, beta_h, T, v_ahead)
    kappa_h[:] = kappa[:n - 1]
    x[E_D], x[E_PHI], x[E_V], x[E_OMEGA], x[E_BETA] = e_d, e_phi, v - v_r, omega - omega_h[0], beta - beta_h[0]
    if ws[R_TAIL] != 0.0:
        # the course rate the references ahead ask for, omega_r + beta_ref_dot = eq. 9 + v_r (kappa_j - kappa_0)
        course = np.empty(n - 1)
        for j in range(n - 1):
            course[j] = omega_h[j] + (beta_h[j + 1] - beta_h[j]) / T
        tail = tail.reshape((n - 2, 4))
        tail[:, :] = 0.0
        tail_feedforward_into(tail, beta, v, course, ws[R_MASS], ws[R_A], ws[R_B], int(ws[R_NC]),
                              ws[R_DU_MAX:R_DU_MAX + 4])
    return beta_ref, rate


@jit
def waits_for_turn_in(beta_ref: float, rate: float, target: float, kappa: float, omega: float, omega_9: float) -> bool:
    """Not in the paper: True while a drift entry from grip must wait: beta_ref at rest at 0 (rad, rad/s), a
    ``target`` that is not 0, and the yaw rate ``omega`` short of eq. 9's ``omega_9`` (rad/s) in the direction of the
    turn of curvature ``kappa`` (1/m). A ramp under way (a reversal passing through 0) never waits."""
    return beta_ref == 0.0 and rate == 0.0 and target != 0.0 and kappa * (omega - omega_9) < 0.0


@jit
def yaw_rate_ahead(out: np.ndarray, omega_9: float, v_r: float, kappa: np.ndarray, kappa_r: float, beta_ref: np.ndarray,
                   T: float, v_ahead: np.ndarray) -> None:
    """omega_r (rad/s) at steps 0..len(kappa)-2 into ``out``: eq. 9's omega_9 with its feed-forward at the curvature
    ahead (and at the planned speed ahead ``v_ahead``, m/s, when it has entries: eq. P10), minus beta_ref's rate
    (beta_ref[j+1] - beta_ref[j]) / T: omega = kappa v - beta_ref_dot holds the course while the sideslip turns
    (not in the paper)."""
    for j in range(len(kappa) - 1):
        ff = v_r * (kappa[j] - kappa_r) if v_ahead.shape[0] == 0 else kappa[j] * v_ahead[j] - kappa_r * v_r
        out[j] = omega_9 + ff - (beta_ref[j + 1] - beta_ref[j]) / T


@jit
def ramp_target(kappa: float, beta_star: float, kappa_straight: float) -> float:
    """beta_ref's target at curvature ``kappa`` (1/m): 0 on a straight, ``beta_star`` (rad) in a left turn, mirrored."""
    if abs(kappa) < kappa_straight:
        return 0.0
    return beta_star if kappa > 0.0 else -beta_star


@jit
def ramp(beta_ref: float, rate: float, target: float, rate_step: float, accel_step: float, T: float
         ) -> tuple[float, float]:
    """One step of the limiter toward ``target``: (beta_ref rad, its rate rad/s) after T; ``rate_step``,
    ``accel_step``: the largest move of beta_ref and of its rate in one step (accel_step 0: no acceleration limit)."""
    e = target - beta_ref
    if accel_step == 0.0:
        moved = min(max(e, -rate_step), rate_step)
        return beta_ref + moved, moved / T
    # rate and acceleration limited: the rate that can still stop at the target, reached within a T
    r_max = rate_step / T
    wanted = math.copysign(min(r_max, math.sqrt(2.0 * accel_step / T * abs(e))), e)
    rate = rate + min(max(wanted - rate, -accel_step), accel_step)
    new = beta_ref + rate * T
    if e * (target - new) < 0.0:  # would pass the target: land on it
        return target, 0.0
    return new, rate


@jit
def ramp_ahead(beta_ref: float, rate: float, kappa: np.ndarray, beta_star: np.ndarray, kappa_straight: float,
               rate_step: float, accel_step: float, T: float) -> np.ndarray:
    """The limited beta_ref (rad) at steps 0..len(kappa)-1 from (beta_ref, rate) now, toward the targets at ``kappa``
    (1/m) and ``beta_star`` (rad, the drift asked for at each step)."""
    out = np.empty(len(kappa))
    ramp_ahead_into(out, beta_ref, rate, kappa, beta_star, kappa_straight, rate_step, accel_step, T)
    return out


@jit
def ramp_ahead_into(out: np.ndarray, beta_ref: float, rate: float, kappa: np.ndarray, beta_star: np.ndarray,
                    kappa_straight: float, rate_step: float, accel_step: float, T: float) -> None:
    """:func:`ramp_ahead` written into ``out`` (len(kappa) entries)."""
    b, r = beta_ref, rate
    out[0] = b
    for j in range(1, len(kappa)):
        b, r = ramp(b, r, ramp_target(kappa[j], beta_star[j], kappa_straight), rate_step, accel_step, T)
        out[j] = b


SIDESLIP_COLUMNS = (
    Column("e_beta", "rad", "sideslip error beta - beta_ref (not in the paper)"),
    Column("omega_r", "rad/s", "yaw-rate reference: eq. 9's minus d beta_ref / dt (not in the paper)"),
    Column("beta_ref", "rad", "the rate-limited sideslip reference (set in degrees as controller.beta_ref)"),
)
"""The columns sideslip-mpc writes beyond (or, omega_r, other than) the paper controller's."""


REPLACES = {f"mpc.{k}": f"controller.{k}" for k in ("compensation", "gamma", "affine_term", "anti_windup")}
"""The keys of [mpc] whose value sideslip-mpc holds in its own table, with its own defaults."""


@CONTROLLERS.register("sideslip-mpc", SideslipParams, profiles=PROFILES, capabilities=("drift-profile", "online-mu"),
                      replaces=REPLACES,
                      columns=(*(c for c in (*REFERENCE_COLUMNS, *MPC_COLUMNS) if c.name != "omega_r"),
                               *SIDESLIP_COLUMNS),
                      sections=("mpc", "allocation", "scenario"),
                      doc="not in the paper: the paper's hierarchy with the sideslip as a fifth tracked output "
                          "(beta_ref along the path, exact affine term, direct compensation, preview)")
def build_sideslip_controller(cfg: Config, params: SideslipParams, path: ReferencePath) -> SideslipController:
    if params.check_equilibrium:
        from driftlab.experiments.equilibrium import refuse_without_equilibrium

        refuse_without_equilibrium(cfg, params, path)
    return SideslipController(cfg, path, params)
