"""Online estimate of the road's mu (estimator kind ``friction``). Not in the paper; docs/identification.md.

The forces the motion implies against the forces the belief's tyre model gives at mu: over each controller
step [t_{k-1}, t_k] the sensor's (beta, omega, v) at both ends give the mean rates, and eq. 1 solved for its
forces gives the measured generalized forces at the middle of the step,

    y = (m v (beta' + omega),  I_z omega',  m v')                                   (eq. 1, inverted)

The belief's model of them, h(mu), is eq. 1's right-hand side with the axle forces of eq. 2 at the slip of
eq. 3 under the steering and wheel torques applied over the step (a real car's steering-angle and torque
sensors; the lower layer's ``axle_body_force``: torque / r, the pair on the friction circle mu Fz):

    h(mu) = (FY cos beta - FX sin beta,  a FYf - b FYr,  FX cos beta + FY sin beta)

mu is a random walk (rate ``mu_rate``), updated by the extended Kalman filter of the scalar state (information
form: 1/P+ = 1/P- + H' R^-1 H, mu+ = mu- + P+ H' R^-1 (y - h(mu-))). The excitation gate: eq. 2 with a fixed
B scales the cornering stiffness with mu, a real tyre's stiffness does not depend on the road's mu, so an axle
in its linear range says nothing about mu: H holds only the axles whose |alpha| is at least ``gate`` times
their peak slip (where the force is near mu Fz whatever the stiffness). Without excitation H = 0: mu holds
and its variance grows by the random walk, up to the prior's (what is known of a road without data). R: the sensor's declared noise carried through the differences,
plus the belief model's error ``model_sd`` m g per equation (a moment: times (a + b) / 2).

The grip bound (eq. I.6-I.7): whatever the tyre, each tyre's force is within its friction circle mu Fz_i and the
loads sum to m g, so the resultant the motion implies, |(y_1, y_3)|, is at most mu m g: mu >= |y| / (m g), a
bound the car has shown in grip as well as at the limit, less ``bound_k`` standard deviations of the sensor's noise,
and held under the random walk less ``bound_k`` times its spread since. The estimate is held at or above it. The
record's ``mu_low`` (eq. I.8) is the lower edge of what is known: the band's, raised to the grip bound and to the
prior's lower edge (the prior's information about a road, which the capped random walk would otherwise forget),
at most mu.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from driftlab.config import Params, param
from driftlab.estimators import ESTIMATORS
from driftlab.kernels import jit
from driftlab.models.bicycle import axle_velocity_angles
from driftlab.registry import Column
from driftlab.signals import ActuatorCommand, FrictionEstimate, Measurement
from driftlab.tires.axle import axle_force, peak_slip

MU_MIN, MU_MAX = 0.05, 3.0
"""The estimate is held within these (the range of vehicle.mu: a road that still grips, at most 3)."""
DMU = 1e-4
"""Step of the central difference of h in mu."""
BAND_SD = 2.0
"""The band of the estimate is mu +- BAND_SD mu_sd (docs/identification.md), its lower edge eq. I.8's."""

F_M, F_IZ, F_A, F_B, F_FZF, F_FZR, F_KF, F_P1F, F_P2F, F_KR, F_P1R, F_P2R, F_R = range(13)
"""Indices of the belief vector the kernels take: m kg, Iz kg m^2, a, b m, static axle loads N, each axle's tyre
as :mod:`driftlab.tires.axle` takes it (kind code, p1, p2: B, C of eq. 2 for mf), wheel radius m."""


@dataclass(frozen=True)
class FrictionParams(Params):
    """Online road-mu estimate (not in the paper; docs/identification.md)."""

    SECTION = "estimator"

    mu_sd0: float = param(0.3, "-", "prior standard deviation of mu about the belief's controller.vehicle.mu", gt=0, le=3)
    mu_rate: float = param(0.2, "1/s", "random-walk rate of the road's mu: process variance mu_rate^2 T a step",
                           ge=0, le=100)
    model_sd: float = param(0.03, "-", "the belief model's force error as a share of the weight m g, per equation "
                            "of eq. 1 (the moment's: times (a + b) / 2)", gt=0, le=1)
    gate: float = param(0.5, "-", "excitation gate: an axle informs mu only where |alpha| >= gate x its peak slip "
                        "of eq. 2", ge=0, le=5)
    v_min: float = param(3.0, "m/s", "no update below this mean speed over the step", ge=0)
    bound_k: float = param(2.0, "-", "the grip bound (eq. I.6-I.7): standard deviations of the sensor's noise taken "
                           "off the force the car has shown, and of the random walk since", ge=0, le=10)


@jit
def generalized_forces(beta: float, omega: float, v: float, delta_f: float, delta_r: float, torque_f: float,
                       torque_r: float, mu_f: float, mu_r: float, P: np.ndarray) -> tuple[float, float, float]:
    """h of the module doc: (lateral N, yaw moment N m, longitudinal N) of eq. 1 under the belief's axle forces
    (eq. 2 at eq. 3's slip, each axle at its own mu: the gate's Jacobian moves only the excited axles)."""
    theta_f, theta_r = axle_velocity_angles(beta, omega, v, P[F_A], P[F_B])  # eq. 3
    FXf, FYf, _ = axle_force(int(P[F_KF]), delta_f, torque_f, theta_f - delta_f, P[F_FZF], mu_f, P[F_P1F], P[F_P2F],
                             P[F_R])
    FXr, FYr, _ = axle_force(int(P[F_KR]), delta_r, torque_r, theta_r - delta_r, P[F_FZR], mu_r, P[F_P1R], P[F_P2R],
                             P[F_R])
    FX, FY = FXf + FXr, FYf + FYr
    cb, sb = math.cos(beta), math.sin(beta)
    return FY * cb - FX * sb, P[F_A] * FYf - P[F_B] * FYr, FX * cb + FY * sb


@jit
def friction_update(mu: float, var: float, y: np.ndarray, r_var: np.ndarray, beta: float, omega: float, v: float,
                    delta_f: float, delta_r: float, torque_f: float, torque_r: float, P: np.ndarray,
                    gate: float) -> tuple[float, float, int]:
    """One measurement update of (mu, its variance) on the generalized forces ``y`` (3) of variances ``r_var`` at
    the mean state (beta rad, omega rad/s, v m/s) under the command held; (mu, variance, excited axles: bit 0
    front, bit 1 rear). ``gate``: the share of each axle's peak slip its |alpha| must reach."""
    theta_f, theta_r = axle_velocity_angles(beta, omega, v, P[F_A], P[F_B])
    ex_f = abs(theta_f - delta_f) >= gate * peak_slip(int(P[F_KF]), P[F_FZF], mu, P[F_P1F], P[F_P2F])
    ex_r = abs(theta_r - delta_r) >= gate * peak_slip(int(P[F_KR]), P[F_FZR], mu, P[F_P1R], P[F_P2R])
    if not (ex_f or ex_r):
        return mu, var, 0
    h = generalized_forces(beta, omega, v, delta_f, delta_r, torque_f, torque_r, mu, mu, P)
    up_f, up_r = mu + DMU if ex_f else mu, mu + DMU if ex_r else mu
    dn_f, dn_r = mu - DMU if ex_f else mu, mu - DMU if ex_r else mu
    hu = generalized_forces(beta, omega, v, delta_f, delta_r, torque_f, torque_r, up_f, up_r, P)
    hd = generalized_forces(beta, omega, v, delta_f, delta_r, torque_f, torque_r, dn_f, dn_r, P)
    info, score = 1.0 / var, 0.0
    for i in range(3):
        H = (hu[i] - hd[i]) / (2.0 * DMU)
        info += H * H / r_var[i]
        score += H * (y[i] - h[i]) / r_var[i]
    var = 1.0 / info
    mu = min(max(mu + var * score, MU_MIN), MU_MAX)
    return mu, var, int(ex_f) + 2 * int(ex_r)


class FrictionEstimator:
    """Kind ``friction``: the state as measured, with the road's mu estimated (a :class:`FrictionEstimate`)."""

    uses_forces = False
    uses_command = True
    """:meth:`update` reads the command applied over the step that ended (the loop hands it on only then)."""

    def __init__(self, T: float, sd: tuple[float, ...], veh, tire, params: FrictionParams = FrictionParams()):
        self.T = float(T)
        self.p = params
        self.mu0 = float(veh.mu)
        self.P = np.array((veh.m, veh.Iz, veh.a, veh.b, veh.Fz_f, veh.Fz_r, *tire.axle_tire(False), *tire.axle_tire(True),
                           veh.r), dtype=float)
        self._sd = tuple(float(s) for s in sd)  # x, y, psi, beta, omega, v
        self._mg = veh.m * veh.g
        self._model_sd = params.model_sd * self._mg
        self.q = params.mu_rate ** 2 * self.T
        self.reset()

    def reset(self) -> None:
        self.mu, self.var = self.mu0, self.p.mu_sd0 ** 2
        self.excited = 0
        self.mu_shown = 0.0
        self._shown: deque[tuple[float, float]] = deque()  # (time s, shown mu) of the bounds that may still matter
        self._t = 0.0
        self._last: Measurement | None = None

    def grip_bound(self, y: np.ndarray, r_sensor: np.ndarray) -> float:
        """Eq. I.6: the mu the generalized forces ``y`` (N, N m, N) show, |(y_1, y_3)| / (m g) less ``bound_k``
        standard deviations of its sensor noise (variances ``r_sensor`` of y_1, y_3, linearized); >= 0."""
        mag = math.hypot(y[0], y[2])
        if mag <= 0.0:
            return 0.0
        sd = math.sqrt((y[0] ** 2 * r_sensor[0] + y[2] ** 2 * r_sensor[2])) / mag
        return max(mag - self.p.bound_k * sd, 0.0) / self._mg

    def _hold_bound(self, shown: float) -> float:
        """Eq. I.7: the largest bound shown, each less ``bound_k`` mu_rate sqrt(its age): what the random walk keeps
        of it. Bounds that no longer matter (below a newer one, or decayed to 0) are dropped."""
        t, k, rate = self._t, self.p.bound_k, self.p.mu_rate
        while self._shown and self._shown[-1][1] <= shown:  # a newer, larger bound decays no faster
            self._shown.pop()
        self._shown.append((t, shown))
        held = [(m_k - k * rate * math.sqrt(t - t_k), (t_k, m_k)) for t_k, m_k in self._shown]
        self._shown = deque(bound for h, bound in held if h > 0.0)
        return max([0.0, *(h for h, _ in held)])

    def measurement_variances(self, v: float, model: bool = True) -> np.ndarray:
        """Variances of y (N^2, N^2 m^2, N^2) at speed ``v``: the sensor's noise through the differences over T,
        plus the model's error (module doc; ``model`` False: the sensor's part alone)."""
        m, Iz, a, b = self.P[F_M], self.P[F_IZ], self.P[F_A], self.P[F_B]
        sb, so, sv = self._sd[3], self._sd[4], self._sd[5]
        rate = math.sqrt(2.0) / self.T
        model = self._model_sd if model else 0.0
        return np.array((model ** 2 + (m * v) ** 2 * ((rate * sb) ** 2 + so ** 2 / 2.0),
                         (model * 0.5 * (a + b)) ** 2 + (Iz * rate * so) ** 2,
                         model ** 2 + (m * rate * sv) ** 2))

    def update(self, meas: Measurement, forces=None, command: ActuatorCommand | None = None) -> FrictionEstimate:
        last, self._last = self._last, meas
        self.excited = 0
        if last is not None and command is not None:
            self.var = min(self.var + self.q, self.p.mu_sd0 ** 2)  # the random walk, up to the prior's spread
            T = self.T
            beta, omega, v = 0.5 * (last.beta + meas.beta), 0.5 * (last.omega + meas.omega), 0.5 * (last.v + meas.v)
            self._t += T
            shown = 0.0
            if v >= max(self.p.v_min, 0.1):
                m, Iz = self.P[F_M], self.P[F_IZ]
                y = np.array((m * v * ((meas.beta - last.beta) / T + omega), Iz * (meas.omega - last.omega) / T,
                              m * (meas.v - last.v) / T))
                self.mu, self.var, self.excited = friction_update(
                    self.mu, self.var, y, self.measurement_variances(v), beta, omega, v, float(command.delta_f),
                    float(command.delta_r), float(command.torque_f), float(command.torque_r), self.P, self.p.gate)
                shown = self.grip_bound(y, self.measurement_variances(v, model=False))
            self.mu_shown = self._hold_bound(shown)
            self.mu = max(self.mu, self.mu_shown)  # the estimate is held at or above what the car has shown
        return FrictionEstimate(meas.x, meas.y, meas.psi, meas.beta, meas.omega, meas.v, self.mu, math.sqrt(self.var),
                                self.lower_edge())

    def lower_edge(self) -> float:
        """Eq. I.8: min(mu, max(mu - BAND_SD sd, the grip bound, the prior's mu0 - BAND_SD mu_sd0)), -: the band's
        lower edge, never below what the car has shown nor, unless the estimate itself is lower, the prior's."""
        prior = self.mu0 - BAND_SD * self.p.mu_sd0
        return min(self.mu, max(self.mu - BAND_SD * math.sqrt(self.var), self.mu_shown, prior))

    def columns(self) -> dict[str, float]:
        return {"mu_est": self.mu, "mu_sd": math.sqrt(self.var), "mu_excited": float(self.excited),
                "mu_shown": self.mu_shown, "mu_low": self.lower_edge()}


COLUMNS = (
    Column("mu_est", "-", "estimated road mu the controller used on this step"),
    Column("mu_sd", "-", "standard deviation of mu_est (its band: +-2 mu_sd)"),
    Column("mu_excited", "-", "axles past the excitation gate on this step: bit 0 front, bit 1 rear"),
    Column("mu_shown", "-", "the grip bound: the mu the car has shown, held under the random walk (eq. I.6-I.7)"),
    Column("mu_low", "-", "the lower edge of what is known of mu: the band's, the grip bound's, the prior's (eq. I.8)"),
)
"""The columns kind friction adds to a run (docs/identification.md)."""


@ESTIMATORS.register("friction", FrictionParams, columns=COLUMNS, capabilities=("online-mu",),
                     doc="not in the paper: the road's mu online, eq. 1's forces from the measured motion against the "
                         "belief's eq. 2 at and near the limit (EKF of a random-walk mu, excitation gate; "
                         "docs/identification.md); the state passes as measured")
def build_friction(cfg, params: FrictionParams) -> FrictionEstimator:
    return FrictionEstimator(cfg.mpc.T, cfg.measurement.state_sd, cfg.controller.vehicle, cfg.controller.tire, params)
