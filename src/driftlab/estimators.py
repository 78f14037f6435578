"""State estimators between the sensor and the controller, by kind (the ``[estimator]`` table). Not in the paper.

The paper's controller reads the measured state directly; so does every run whose
``[estimator] kind`` is ``none`` (the default: a pass-through, every existing result is
unchanged). Kind ``kalman`` is an extended Kalman filter on the planar kinematics with the
rates of (beta, omega, v) as states (docs/estimator.md derives it):

    x' = v cos(psi + beta),  y' = v sin(psi + beta),  psi' = omega,
    beta' = f_beta + r_beta,  omega' = f_omega + r_omega,  v' = f_v + r_v,  r' = white jerk

with ``model = "kinematic"``: f = 0 (r are the rates, a constant-rate model), or
``model = "belief"``: f is eq. 1 of the controller's belief vehicle under the axle forces it
commanded on the step before (r then absorbs what the plant delivers differently).

Measurement covariance R: the sensor's declared noise ([measurement] noise_*), the sensor
spec, not a tuning. Process noise: white jerk on each rate whose standard deviation is the
largest jerk the vehicle can reach, the axle forces moving at the MPC's rate bounds
([mpc] dFX_max, dFY_max, eq. 13) at the belief's friction limit; ``process_scale``
multiplies it (1 by default; other values only in a named profile).

Each kind's factory is ``build(cfg, params) -> Estimator``; an estimator has ``reset()``,
``update(meas, forces) -> Measurement`` (do-mpc's ``make_step``) and ``columns()`` (what it
adds to the run's row).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from driftlab.config import Params, param
from driftlab.errors import DriftlabInputError
from driftlab.kernels import jit
from driftlab.registry import Column, Registry
from driftlab.signals import STATE_NAMES, BodyForces, Measurement

ESTIMATORS = Registry("estimator", "build(cfg, params) -> Estimator")

RATE_NAMES = ("r_beta", "r_omega", "r_v")
"""The filter's rate states: rad/s, rad/s^2, m/s^2 (model kinematic: the rates; belief: the rate error of eq. 1)."""
NX = 9
EXACT_VAR = 1e-12
"""Variance given a channel the sensor declares exact (its noise 0): a micro-unit standard deviation."""


class Estimator(Protocol):
    """What :class:`driftlab.sim.ClosedLoop` calls between ``sensor.read`` and ``controller.step``."""

    uses_forces: bool
    """Whether :meth:`update` reads ``forces`` (the loop hands them on only then)."""

    def reset(self) -> None:
        """Forget everything of a previous run."""

    def update(self, meas: Measurement, forces: BodyForces | None) -> Measurement:
        """One sample: the estimate at the time of ``meas``. ``forces``: the body forces the controller asked for
        (:attr:`driftlab.signals.ControlOutput.forces`) with the command of the step that just ended (None on the
        first step, or from a controller that asks for none). An estimator whose ``uses_command`` is True
        (optional, kind ``friction``) is called ``update(meas, forces, command)`` with the
        :class:`ActuatorCommand` sent over that step (after any actuator delay; what the controller's side knows,
        not what a truth lacking an actuator applied; None on the first)."""

    def columns(self) -> dict[str, float]:
        """What the last update adds to the run's row (same keys every step; none for the pass-through)."""


@dataclass(frozen=True)
class NoEstimatorParams(Params):
    """No estimator: the controller sees the measurement."""

    SECTION = "estimator"


class PassThrough:
    """Kind ``none``: the measurement, unchanged."""

    uses_forces = False

    def reset(self) -> None:
        pass

    def update(self, meas: Measurement, forces=None) -> Measurement:
        return meas

    def columns(self) -> dict[str, float]:
        return {}


@ESTIMATORS.register("none", NoEstimatorParams, capabilities=("pass-through",), doc="the controller sees the measurement (the paper)")
def build_none(cfg, params) -> PassThrough:
    return PassThrough()


@dataclass(frozen=True)
class KalmanParams(Params):
    """Extended Kalman filter on the planar kinematics (not in the paper; docs/estimator.md)."""

    SECTION = "estimator"

    model: str = param("kinematic", "-", "rates of beta, omega, v: kinematic (random-walk rates, no model) | belief "
                       "(eq. 1 of the controller's belief under its commanded axle forces, plus a random-walk error)",
                       choices=("kinematic", "belief"))
    process_scale: float = param(1.0, "-", "multiplies the process noise derived from the force-rate bounds "
                                 "(docs/estimator.md); 1: the derivation, other values only in a named profile",
                                 gt=0, le=1e3)


PROFILES: dict[str, dict[str, object]] = {"belief": {"model": "belief"}}
"""Named parameter sets of kind ``kalman``, not its defaults. 'belief': the rates driven by eq. 1 under the
commanded forces; chosen on the Monte Carlo of docs/robustness.md (the default, ``kinematic``, needs nothing
from the controller and was chosen before any run)."""


@jit
def jerk_bounds(belief: bool, m: float, Iz: float, a: float, b: float, mu_g: float, dFX_max: float, dFY_max: float,
                v: float) -> tuple[float, float, float]:
    """The largest d/dt of the rate states (beta, omega, v), rad/s^2, rad/s^3, m/s^3 (docs/estimator.md).

    ``m, Iz, a, b, mu_g``: the belief vehicle and its friction limit mu g; ``v``: the speed, m/s (floored at 1 m/s).
    """
    v = max(v, 1.0)
    L = a + b
    if belief:
        # the rate error is (delivered - commanded force) / inertia: each side moving at the bound, oppositely
        eX, eY = 2.0 * dFX_max, 2.0 * dFY_max
        return 2.0 * (eX + eY) / (m * v), L * eY / Iz, 2.0 * (eX + eY) / m
    # the rates themselves: the forces at their rate bounds plus eq. 1's coupling terms at the friction limit
    beta_dot_max, omega_dot_max, _ = rate_bounds(m, Iz, a, b, mu_g, v)
    return (2.0 * (dFX_max + dFY_max) / (m * v) + omega_dot_max,
            L * dFY_max / Iz,
            2.0 * (dFX_max + dFY_max) / m + mu_g * beta_dot_max)


@jit
def rate_bounds(m: float, Iz: float, a: float, b: float, mu_g: float, v: float) -> tuple[float, float, float]:
    """The largest |beta'|, |omega'|, |v'| at the friction limit mu g, rad/s, rad/s^2, m/s^2: the spread of the
    rate states at the first measurement (docs/estimator.md)."""
    return 2.0 * mu_g / max(v, 1.0), 2.0 * mu_g * m * a * b / ((a + b) * Iz), mu_g


@jit
def ekf_step(z: np.ndarray, P: np.ndarray, K: np.ndarray, y: np.ndarray, R: np.ndarray, forces: np.ndarray,
             belief: bool, veh: np.ndarray, dFX_max: float, dFY_max: float, T: float, scale: float) -> None:
    """One predict (from z, P of the last step, under ``forces``) and update (on ``y``) of the EKF, in place.

    z (9), P (9, 9), K (9, 6): state, covariance and gain; y (6): the measurement; R (6): its variances;
    forces (4): the axle forces commanded over the step (belief model); veh: m, Iz, a, b, mu g of the belief.
    """
    m, Iz, a, b, mu_g = veh[0], veh[1], veh[2], veh[3], veh[4]
    beta, omega, v = z[3], z[4], z[5]
    # the rates and their Jacobian D = d(beta', omega', v')/dz (docs/estimator.md)
    D = np.zeros((3, NX))
    D[0, 6] = 1.0
    D[1, 7] = 1.0
    D[2, 8] = 1.0
    fb = 0.0
    fw = 0.0
    fv = 0.0
    if belief:
        FX = forces[0] + forces[1]
        FY = forces[2] + forces[3]
        cb = math.cos(beta)
        sb = math.sin(beta)
        vv = max(v, 1.0)
        lat = (FY * cb - FX * sb) / (m * vv)
        fb = lat - omega  # eq. 1
        fw = (a * forces[2] - b * forces[3]) / Iz
        fv = (FX * cb + FY * sb) / m
        D[0, 3] = (-FY * sb - FX * cb) / (m * vv)
        D[0, 4] = -1.0
        if v > 1.0:
            D[0, 5] = -lat / v
        D[2, 3] = (-FX * sb + FY * cb) / m
    beta_dot = fb + z[6]
    chi = z[2] + beta + 0.5 * T * (omega + beta_dot)  # course angle at the middle of the step
    c = math.cos(chi)
    s = math.sin(chi)
    F = np.eye(NX)
    for j in range(NX):
        dchi = 0.5 * T * D[0, j]
        if j == 2 or j == 3:
            dchi += 1.0
        elif j == 4:
            dchi += 0.5 * T
        F[0, j] += -T * v * s * dchi
        F[1, j] += T * v * c * dchi
        for i in range(3):
            F[3 + i, j] += T * D[i, j]
    F[0, 5] += T * c
    F[1, 5] += T * s
    F[2, 4] += T
    # the prediction
    z[0] += T * v * c
    z[1] += T * v * s
    z[2] += T * omega
    z[3] = beta + T * beta_dot
    z[4] = omega + T * (fw + z[7])
    z[5] = v + T * (fv + z[8])
    P[:, :] = _product(_product(F, P, NX, False), F, NX, True)  # F P F'
    # white jerk held over the step on each rate (Q of docs/estimator.md), at the speed of the last estimate
    jerks = jerk_bounds(belief, m, Iz, a, b, mu_g, dFX_max, dFY_max, v)
    for i in range(3):
        q = (scale * jerks[i]) ** 2
        st, rt = 3 + i, 6 + i
        P[st, st] += q * T ** 4 / 4.0
        P[st, rt] += q * T ** 3 / 2.0
        P[rt, st] += q * T ** 3 / 2.0
        P[rt, rt] += q * T ** 2
    kalman_update(z, P, K, y, R)


@jit
def _product(A: np.ndarray, B: np.ndarray, inner: int, b_transposed: bool) -> np.ndarray:
    """A B (or A B' with ``b_transposed``) over the first ``inner`` columns of A, as a new NX x NX array."""
    C = np.zeros((NX, NX))
    for i in range(NX):
        for j in range(NX):
            acc = 0.0
            for k in range(inner):
                acc += A[i, k] * (B[j, k] if b_transposed else B[k, j])
            C[i, j] = acc
    return C


@jit
def kalman_update(z: np.ndarray, P: np.ndarray, K: np.ndarray, y: np.ndarray, R: np.ndarray) -> None:
    """The measurement update for H = [I 0], in place: K = P H' S^-1 (S = H P H' + R, by Cholesky),
    z += K (y - H z), P -= K H P (symmetrized)."""
    n = 6
    S = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            S[i, j] = P[i, j] + (R[i] if i == j else 0.0)
    Lc = np.zeros((n, n))  # S = Lc Lc'
    for i in range(n):
        for j in range(i + 1):
            acc = S[i, j]
            for k in range(j):
                acc -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = math.sqrt(acc) if i == j else acc / Lc[j, j]
    # K' = S^-1 H P: solve S X = P[:6, :] column by column
    for c in range(NX):
        w = np.empty(n)
        for i in range(n):
            acc = P[i, c]
            for k in range(i):
                acc -= Lc[i, k] * w[k]
            w[i] = acc / Lc[i, i]
        for i in range(n - 1, -1, -1):
            acc = w[i]
            for k in range(i + 1, n):
                acc -= Lc[k, i] * w[k]
            w[i] = acc / Lc[i, i]
        for i in range(n):
            K[c, i] = w[i]
    innov = np.empty(n)
    for i in range(n):
        innov[i] = y[i] - z[i]
    for i in range(NX):
        acc = 0.0
        for k in range(n):
            acc += K[i, k] * innov[k]
        z[i] += acc
    KP = _product(K, P, n, False)  # K H P
    for i in range(NX):
        for j in range(i, NX):
            pij = 0.5 * ((P[i, j] - KP[i, j]) + (P[j, i] - KP[j, i]))
            P[i, j] = pij
            P[j, i] = pij


class KalmanFilter:
    """Kind ``kalman``: the EKF of docs/estimator.md. State (x, y, psi, beta, omega, v, r_beta, r_omega, r_v).

    The arithmetic is the compiled kernel :func:`ekf_step`; this object holds its arrays between steps.
    """

    def __init__(self, T: float, sd: tuple[float, ...], veh, dFX_max: float, dFY_max: float,
                 params: KalmanParams = KalmanParams()):
        self.T = float(T)
        var = np.square(np.asarray(sd, dtype=float))
        self.passthrough = not np.any(var > 0.0)  # an exact sensor: nothing to filter
        # a channel declared exact gets a variance of EXACT_VAR (a micro-unit), so that S stays invertible
        self.R = np.maximum(var, EXACT_VAR)
        self.veh = np.array((veh.m, veh.Iz, veh.a, veh.b, veh.mu * veh.g))
        self.dFX_max, self.dFY_max = float(dFX_max), float(dFY_max)
        self.belief = params.model == "belief"
        self.uses_forces = self.belief  # the kinematic model needs none
        self.scale = float(params.process_scale)
        self.reset()

    def reset(self) -> None:
        self.z = np.zeros(NX)
        self.P = np.zeros((NX, NX))
        self.K = np.zeros((NX, 6))
        self._forces = np.zeros(4)
        self.started = False

    def update(self, meas: Measurement, forces=None) -> Measurement:
        y = np.array((meas.x, meas.y, meas.psi, meas.beta, meas.omega, meas.v))
        if self.passthrough:
            self.z[:6] = y
            return meas
        if not self.started:  # the first measurement: the state as measured, the rates broadly unknown
            self.started = True
            self.z[:6] = y
            self.P[:6, :6] = np.diag(self.R)
            self.P[6:, 6:] = np.diag(np.square(rate_bounds(*self.veh, meas.v)))
            kalman_update(self.z, self.P, self.K, y, self.R)
        else:
            if forces is not None:
                f = self._forces
                f[0], f[1], f[2], f[3] = forces.FXf, forces.FXr, forces.FYf, forces.FYr
            elif self.belief:
                raise DriftlabInputError('estimator.model = "belief" needs the body forces the controller asks for '
                                         '(ControlOutput.forces); this controller asks for none: use "kinematic"')
            else:
                self._forces[:] = 0.0
            ekf_step(self.z, self.P, self.K, y, self.R, self._forces, self.belief, self.veh, self.dFX_max,
                     self.dFY_max, self.T, self.scale)
        z = self.z
        return Measurement(float(z[0]), float(z[1]), float(z[2]), float(z[3]), float(z[4]), float(z[5]))

    def columns(self) -> dict[str, float]:
        z = self.z
        return {**{f"{n}_est": float(z[i]) for i, n in enumerate(STATE_NAMES)},
                **{n: float(z[6 + i]) for i, n in enumerate(RATE_NAMES)}}


KALMAN_COLUMNS = (
    Column("x_est", "m", "estimated x: what the controller saw"),
    Column("y_est", "m", "estimated y"),
    Column("psi_est", "rad", "estimated yaw angle"),
    Column("beta_est", "rad", "estimated sideslip"),
    Column("omega_est", "rad/s", "estimated yaw rate"),
    Column("v_est", "m/s", "estimated speed"),
    Column("r_beta", "rad/s", "rate state of beta (model kinematic: d beta/dt; belief: its error)"),
    Column("r_omega", "rad/s^2", "rate state of omega"),
    Column("r_v", "m/s^2", "rate state of v"),
)


@ESTIMATORS.register("kalman", KalmanParams, profiles=PROFILES, columns=KALMAN_COLUMNS,
                     sections=("measurement", "mpc.T", "mpc.dFX_max", "mpc.dFY_max"),
                     doc="not in the paper: extended Kalman filter on the planar kinematics, R from [measurement], "
                         "process noise from the force-rate bounds (docs/estimator.md)")
def build_kalman(cfg, params: KalmanParams) -> KalmanFilter:
    return KalmanFilter(cfg.mpc.T, cfg.measurement.state_sd, cfg.controller.vehicle, cfg.mpc.dFX_max, cfg.mpc.dFY_max, params)


def build_estimator(cfg) -> Estimator:
    """The estimator of ``cfg.estimator``."""
    return ESTIMATORS[cfg.estimator.kind].build(cfg, cfg.estimator.params)


from driftlab import friction  # noqa: E402,F401 - registers kind friction (not in the paper)

__all__ = ["ESTIMATORS", "Estimator", "KalmanFilter", "KalmanParams", "PassThrough", "build_estimator", "ekf_step", "jerk_bounds", "kalman_update", "rate_bounds"]
