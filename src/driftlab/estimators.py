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
from driftlab.registry import Registry
from driftlab.signals import STATE_NAMES, Measurement

ESTIMATORS = Registry("estimator", "build(cfg, params) -> Estimator")

FORCE_NAMES = ("FXf", "FXr", "FYf", "FYr")
"""The commanded axle forces (body frame, N) the loop hands to :meth:`Estimator.update`, from the
controller's diagnostics ``FXf_cmd`` ...; None where the controller logs none."""
RATE_NAMES = ("r_beta", "r_omega", "r_v")
"""The filter's rate states: rad/s, rad/s^2, m/s^2 (model kinematic: the rates; belief: the rate error of eq. 1)."""
NX = 9


class Estimator(Protocol):
    """What :class:`driftlab.sim.ClosedLoop` calls between ``sensor.read`` and ``controller.step``."""

    def reset(self) -> None:
        """Forget everything of a previous run."""

    def update(self, meas: Measurement, forces: tuple[float, float, float, float] | None) -> Measurement:
        """One sample: the estimate at the time of ``meas``. ``forces``: the axle forces commanded for the
        step that just ended (None on the first step, or from a controller that logs none)."""

    def columns(self) -> dict[str, float]:
        """What the last update adds to the run's row (same keys every step; none for the pass-through)."""


@dataclass(frozen=True)
class NoEstimatorParams(Params):
    """No estimator: the controller sees the measurement."""

    SECTION = "estimator"


class PassThrough:
    """Kind ``none``: the measurement, unchanged."""

    def reset(self) -> None:
        pass

    def update(self, meas: Measurement, forces=None) -> Measurement:
        return meas

    def columns(self) -> dict[str, float]:
        return {}


@ESTIMATORS.register("none", NoEstimatorParams, doc="the controller sees the measurement (the paper)")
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


PROFILES: dict[str, dict[str, object]] = {}
"""Named parameter sets of kind ``kalman`` (none yet; values chosen on results would go here, not in the defaults)."""


def jerk_bounds(model: str, veh, dFX_max: float, dFY_max: float, v: float) -> tuple[float, float, float]:
    """The largest d/dt of the rate states (beta, omega, v), rad/s^2, rad/s^3, m/s^3 (docs/estimator.md).

    ``veh``: the belief vehicle (m, Iz, a, b, mu, g); ``v``: the speed, m/s (floored at 1 m/s).
    """
    v = max(v, 1.0)
    m, Iz, L, mu_g = veh.m, veh.Iz, veh.a + veh.b, veh.mu * veh.g
    if model == "belief":
        # the rate error is (delivered - commanded force) / inertia: each side moving at the bound, oppositely
        eX, eY = 2.0 * dFX_max, 2.0 * dFY_max
        return 2.0 * (eX + eY) / (m * v), L * eY / Iz, 2.0 * (eX + eY) / m
    # the rates themselves: the forces at their rate bounds plus eq. 1's coupling terms at the friction limit
    beta_dot_max, omega_dot_max, _ = rate_bounds(veh, v)
    return (2.0 * (dFX_max + dFY_max) / (m * v) + omega_dot_max,
            L * dFY_max / Iz,
            2.0 * (dFX_max + dFY_max) / m + mu_g * beta_dot_max)


def rate_bounds(veh, v: float) -> tuple[float, float, float]:
    """The largest |beta'|, |omega'|, |v'| at the belief's friction limit, rad/s, rad/s^2, m/s^2: the spread of
    the rate states at the first measurement (docs/estimator.md)."""
    L, mu_g = veh.a + veh.b, veh.mu * veh.g
    return 2.0 * mu_g / max(v, 1.0), 2.0 * mu_g * veh.m * veh.a * veh.b / (L * veh.Iz), mu_g


class KalmanFilter:
    """Kind ``kalman``: the EKF of docs/estimator.md. State (x, y, psi, beta, omega, v, r_beta, r_omega, r_v)."""

    def __init__(self, T: float, sd: tuple[float, ...], veh, dFX_max: float, dFY_max: float,
                 params: KalmanParams = KalmanParams()):
        self.T = float(T)
        self.R = np.diag(np.square(np.asarray(sd, dtype=float)))
        self.passthrough = not np.any(self.R > 0.0)  # an exact sensor: nothing to filter
        self.veh, self.dFX_max, self.dFY_max = veh, float(dFX_max), float(dFY_max)
        self.model = params.model
        self.scale = params.process_scale
        self.reset()

    def reset(self) -> None:
        self.z: np.ndarray | None = None
        self.P = np.zeros((NX, NX))
        self.K = np.zeros((NX, 6))
        self._last = (math.nan,) * NX

    def process_noise(self, v: float) -> np.ndarray:
        """Q of one step: white jerk j_i on each rate, held over the step, std = the jerk bound (times process_scale)."""
        T = self.T
        Q = np.zeros((NX, NX))
        for i, j in enumerate(jerk_bounds(self.model, self.veh, self.dFX_max, self.dFY_max, v)):
            q = (self.scale * j) ** 2
            s, r = 3 + i, 6 + i  # the state and its rate
            Q[s, s] = q * T ** 4 / 4.0
            Q[s, r] = Q[r, s] = q * T ** 3 / 2.0
            Q[r, r] = q * T ** 2
        return Q

    def transition(self, z: np.ndarray, forces) -> tuple[np.ndarray, np.ndarray]:
        """(z at the next step, its Jacobian F): Euler over T of the model above."""
        T = self.T
        x, y, psi, beta, omega, v, rb, rw, rv = z
        c, s = math.cos(psi + beta), math.sin(psi + beta)
        F = np.eye(NX)
        F[0, 2] = F[0, 3] = -T * v * s
        F[0, 5] = T * c
        F[1, 2] = F[1, 3] = T * v * c
        F[1, 5] = T * s
        F[2, 4] = T
        F[3, 6] = F[4, 7] = F[5, 8] = T
        fb = fw = fv = 0.0
        if self.model == "belief":
            if forces is None:
                forces = (0.0, 0.0, 0.0, 0.0)
            veh = self.veh
            FXf, FXr, FYf, FYr = forces
            FX, FY = FXf + FXr, FYf + FYr
            cb, sb = math.cos(beta), math.sin(beta)
            vv = max(v, 1.0)
            lat = (FY * cb - FX * sb) / (veh.m * vv)
            fb = lat - omega
            fw = (veh.a * FYf - veh.b * FYr) / veh.Iz
            fv = (FX * cb + FY * sb) / veh.m
            F[3, 3] += T * (-FY * sb - FX * cb) / (veh.m * vv)
            F[3, 4] += -T
            if v > 1.0:
                F[3, 5] += -T * lat / v
            F[5, 3] += T * (-FX * sb + FY * cb) / veh.m
        zn = np.array((x + T * v * c, y + T * v * s, psi + T * omega, beta + T * (fb + rb), omega + T * (fw + rw),
                       v + T * (fv + rv), rb, rw, rv))
        return zn, F

    def update(self, meas: Measurement, forces=None) -> Measurement:
        y = np.array((meas.x, meas.y, meas.psi, meas.beta, meas.omega, meas.v))
        if self.passthrough:
            self._last = (*y, 0.0, 0.0, 0.0)
            return meas
        if self.z is None:  # the first measurement: the state as measured, the rates broadly unknown
            self.z = np.concatenate((y, np.zeros(3)))
            self.P = np.zeros((NX, NX))
            self.P[:6, :6] = self.R
            self.P[6:, 6:] = np.diag(np.square(rate_bounds(self.veh, meas.v)))
        else:
            z, F = self.transition(self.z, forces)
            self.P = F @ self.P @ F.T + self.process_noise(self.z[5])
            self.z = z
        P = self.P
        S = P[:6, :6] + self.R
        K = np.linalg.solve(S, P[:6, :]).T  # P H' S^-1, H = [I 0]
        self.z = self.z + K @ (y - self.z[:6])
        P = P - K @ P[:6, :]
        self.P = 0.5 * (P + P.T)
        self.K = K
        self._last = tuple(self.z)
        return Measurement(*(float(v) for v in self.z[:6]))

    def columns(self) -> dict[str, float]:
        z = self._last
        return {**{f"{n}_est": float(z[i]) for i, n in enumerate(STATE_NAMES)},
                **{n: float(z[6 + i]) for i, n in enumerate(RATE_NAMES)}}


@ESTIMATORS.register("kalman", KalmanParams, profiles=PROFILES,
                     doc="not in the paper: extended Kalman filter on the planar kinematics, R from [measurement], "
                         "process noise from the force-rate bounds (docs/estimator.md)")
def build_kalman(cfg, params: KalmanParams) -> KalmanFilter:
    m = cfg.measurement
    sd = (m.noise_position, m.noise_position, m.noise_psi, m.noise_beta, m.noise_omega, m.noise_v)
    return KalmanFilter(cfg.mpc.T, sd, cfg.controller.vehicle, cfg.mpc.dFX_max, cfg.mpc.dFY_max, params)


def build_estimator(cfg) -> Estimator:
    """The estimator of ``cfg.estimator``."""
    return ESTIMATORS[cfg.estimator.kind].build(cfg, cfg.estimator.params)


__all__ = ["ESTIMATORS", "Estimator", "KalmanFilter", "KalmanParams", "PassThrough", "build_estimator", "jerk_bounds", "rate_bounds"]
