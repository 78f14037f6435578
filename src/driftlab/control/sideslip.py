"""A sideslip-reference drift controller (controller kind ``sideslip-mpc``). Not in the paper.

The paper's hierarchy (eq. 4-20: incremental LTV-MPC on body-frame axle forces with the
friction octagon and rate bounds, then the inverse tire of Algorithm 1) with the sideslip
as a fifth tracked output, ``e_beta = beta - beta_ref`` (docs/derivations.md, section 7),
so the drift angle is commanded instead of emerging from the model bias. What differs
from kind ``paper`` (docs/sideslip-mpc.md):

- the error model has the e_beta row and the exact affine term of the linearization
  (``mpc.affine_term`` forced on), so no model bias is left for the drift to come from;
- disturbance compensation with integral action: the raw one-step estimate d_k
  (``compensation = "direct"``, eq. 17 with gamma = 1), which also integrates the
  mismatch of the lower layer's per-axle tire belief against the road;
- anti-windup for saturated steering (``mpc.anti_windup`` forced on by default);
- beta_ref along the path: ``beta_ref`` degrees in a left turn, mirrored in a right one,
  0 where |kappa| < ``kappa_straight``, moved at most ``beta_rate`` deg/s, so
  grip -> drift -> grip and a reversal are commanded as ramps;
- the yaw-rate reference is eq. 9's minus d(beta_ref)/dt (holding the course while the
  sideslip turns needs omega = kappa v - beta_ref_dot), and, with ``preview``, the horizon
  sees kappa, beta_ref and omega_r at every predicted step (time-varying condensing).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from driftlab.config import Config, Params, param
from driftlab.control import CONTROLLERS
from driftlab.control.hierarchical import HierarchicalController, curvature_ahead
from driftlab.control.mpc import HorizonReference
from driftlab.kernels import jit
from driftlab.models.bicycle import body_rates
from driftlab.paths import ReferencePath
from driftlab.signals import Measurement


@dataclass(frozen=True)
class SideslipParams(Params):
    """The sideslip-reference MPC (not in the paper). The rest of its parameters are [mpc] and [allocation]."""

    SECTION = "controller"

    beta_ref: float = param(-30.0, "deg", "sideslip held in a left (kappa > 0) turn; mirrored in a right turn "
                            "(the drift of a CCW circle has beta < 0)", ge=-60, le=60)
    beta_weight: float = param(3000.0, "-", "output weight on e_beta (issue 10's prototype: 3000 on the circle "
                               "and spiral; profile 'reversal' for a figure-8)", ge=0, le=1e12)
    beta_rate: float = param(60.0, "deg/s", "rate limit of beta_ref (issue 10's prototype: 40-80)", gt=0)
    kappa_straight: float = param(1e-3, "1/m", "beta_ref = 0 where |kappa| is below this (straights)", ge=0)
    beta_accel: float = param(0.0, "deg/s^2", "acceleration limit of beta_ref (0: none, a ramp at beta_rate whose "
                              "corners jump omega_r by beta_rate)", ge=0)
    beta_lead: float = param(0.0, "s", "beta_ref's target is read at the curvature v_r beta_lead ahead (0: where the "
                             "vehicle is; |beta_ref| / beta_rate centres a reversal's ramp on the curvature switch)", ge=0, le=10)
    preview: bool = param(True, "-", "the horizon sees kappa, beta_ref and omega_r ahead (false: frozen, as the paper)")
    compensation: str = param("direct", "-", "error compensation (eq. 17-18) with gamma = 1 (integral action): direct, "
                              "the raw d_k; filtered, d_k through the low-pass of mpc.lp_tau (profile 'noisy')",
                              choices=("none", "direct", "filtered"))
    anti_windup: bool = param(True, "-", "on a saturated steering axle feed the MPC the force the tire delivers")
    allocation_midstep: bool = param(False, "-", "the lower layer evaluates eq. 3 at the middle of the held step "
                                     "(beta, omega moved by eq. 1 under the commanded forces) instead of at its start")
    check_equilibrium: bool = param(True, "-", "refuse, before the run, a request whose drift has no equilibrium "
                                    "in the controller's model (driftlab.experiments.equilibrium)")


PROFILES: dict[str, dict[str, object]] = {
    "reversal": {"beta_ref": -20.0, "beta_weight": 1e4, "beta_rate": 60.0, "allocation_midstep": True},
    "noisy": {"compensation": "filtered"},
}
"""Named parameter sets, not defaults (chosen on figure-8 runs, docs/sideslip-mpc.md). 'reversal', for a
figure-8: issue 10's prototype needed a beta weight >= 1e4, beta* 20 deg and a rate of 40-80 deg/s
(60: the middle); the lower layer aimed at the middle of the held step halved the RMS error there.
'noisy', for noisy measurements: the raw d_k of 'direct' accumulates the noise of every step over the
horizon; the low-pass of eq. 17 (mpc.lp_tau) keeps the integral action (gamma = 1) without it."""


class SideslipController(HierarchicalController):
    """The paper's hierarchy tracking (e_d, e_phi, e_v, e_omega, e_beta). Build once per run."""

    name = "sideslip-mpc"

    def __init__(self, cfg: Config, path: ReferencePath, params: SideslipParams, profile: bool = False):
        self.params = params
        # gamma = 1: the disturbance accumulates over the whole horizon, or the action is not integral
        mp = dataclasses.replace(cfg.mpc, affine_term=True, compensation=params.compensation,
                                 anti_windup=params.anti_windup, gamma=1.0)
        q = (*cfg.mpc.Q, params.beta_weight)
        self.beta_star = math.radians(params.beta_ref)
        self.rate_step = math.radians(params.beta_rate) * cfg.mpc.T  # largest move of beta_ref per step
        self.accel_step = math.radians(params.beta_accel) * cfg.mpc.T  # largest change of its rate per step
        super().__init__(cfg, path, profile=profile, preview=params.preview, mpc=mp, q=q)

    def reset(self) -> None:
        super().reset()
        self.beta_ref = 0.0  # the run starts in grip: beta_ref ramps in from 0
        self.beta_ref_rate = 0.0
        self._started = False

    def target(self, kappa: float) -> float:
        """The sideslip asked for at curvature ``kappa``, before the rate limit, rad."""
        return ramp_target(kappa, self.beta_star, self.params.kappa_straight)

    def _ramp(self, beta_ref: float, rate: float, target: float) -> tuple[float, float]:
        """One step of the limiter toward ``target``: (beta_ref, its rate) after T."""
        return ramp(beta_ref, rate, target, self.rate_step, self.accel_step, self.T)

    def beta_ref_ahead(self, kappa: np.ndarray) -> np.ndarray:
        """The limited beta_ref at steps 0..len(kappa)-1 from the present value, rad."""
        return ramp_ahead(self.beta_ref, self.beta_ref_rate, np.asarray(kappa, dtype=float), self.beta_star,
                          self.params.kappa_straight, self.rate_step, self.accel_step, self.T)

    def _tracking(self, meas: Measurement, proj, v_r: float):
        T, Np = self.T, self.mp.Np
        if self._started:
            k_now = self.path.kappa(proj.s + v_r * self.params.beta_lead)
            self.beta_ref, self.beta_ref_rate = self._ramp(self.beta_ref, self.beta_ref_rate, self.target(k_now))
        self._started = True
        e_phi, omega_9 = self._course_error_and_yaw_reference(meas, proj, v_r)  # eq. 4, eq. 9
        n_ahead = Np + 2 if self.preview else 2
        kappa = curvature_ahead(self.path, proj.s, v_r, T, n_ahead)
        lead = self.params.beta_lead
        kappa_target = kappa if lead == 0.0 else curvature_ahead(self.path, proj.s + v_r * lead, v_r, T, n_ahead)
        beta_ref = self.beta_ref_ahead(kappa_target)
        omega_r = yaw_rate_ahead(omega_9, v_r, kappa, proj.kappa_r, beta_ref, T)
        x = np.array((proj.e_d, e_phi, meas.v - v_r, meas.omega - omega_r[0], meas.beta - beta_ref[0]))
        horizon = None
        if self.preview:
            # B stays at the measured beta over the horizon (eq. 8); evaluating it at the sideslip asked
            # for at each step was measured worse on the figure-8 (docs/sideslip-mpc.md)
            horizon = HorizonReference(kappa[:-1], omega_r, beta_ref[:-1])
        return x, float(omega_r[0]), horizon

    def _allocation_state(self, meas: Measurement, u: np.ndarray) -> tuple[float, float, float]:
        if not self.params.allocation_midstep:
            return meas.beta, meas.omega, meas.v
        veh = self.vehicle
        rates = body_rates(meas.beta, meas.omega, meas.v, *u, veh.m, veh.Iz, veh.a, veh.b)  # eq. 1
        h = 0.5 * self.T  # the command is held over [t, t + T]: aim at its middle
        return meas.beta + h * rates[0], meas.omega + h * rates[1], meas.v + h * rates[2]

    def _references_logged(self) -> dict[str, float]:
        return {"beta_ref": float(self.beta_ref)}


@jit
def yaw_rate_ahead(omega_9: float, v_r: float, kappa: np.ndarray, kappa_r: float, beta_ref: np.ndarray, T: float
                   ) -> np.ndarray:
    """omega_r (rad/s) at steps 0..len(kappa)-2: eq. 9's omega_9 with its feed-forward at the curvature ahead,
    minus beta_ref's rate (beta_ref[j+1] - beta_ref[j]) / T: omega = kappa v - beta_ref_dot holds the course
    while the sideslip turns (not in the paper)."""
    out = np.empty(len(kappa) - 1)
    for j in range(len(out)):
        out[j] = omega_9 + v_r * (kappa[j] - kappa_r) - (beta_ref[j + 1] - beta_ref[j]) / T
    return out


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
def ramp_ahead(beta_ref: float, rate: float, kappa: np.ndarray, beta_star: float, kappa_straight: float,
               rate_step: float, accel_step: float, T: float) -> np.ndarray:
    """The limited beta_ref (rad) at steps 0..len(kappa)-1 from (beta_ref, rate) now, toward the targets at ``kappa``."""
    out = np.empty(len(kappa))
    b, r = beta_ref, rate
    out[0] = b
    for j in range(1, len(kappa)):
        b, r = ramp(b, r, ramp_target(kappa[j], beta_star, kappa_straight), rate_step, accel_step, T)
        out[j] = b
    return out


@CONTROLLERS.register("sideslip-mpc", SideslipParams, profiles=PROFILES,
                      doc="not in the paper: the paper's hierarchy with the sideslip as a fifth tracked output "
                          "(beta_ref along the path, exact affine term, direct compensation, preview)")
def build_sideslip_controller(cfg: Config, params: SideslipParams, path: ReferencePath) -> SideslipController:
    if params.check_equilibrium:
        from driftlab.experiments.equilibrium import refuse_without_equilibrium

        refuse_without_equilibrium(cfg, params, path)
    return SideslipController(cfg, path, params)
