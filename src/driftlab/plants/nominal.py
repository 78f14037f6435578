"""Nominal plant: the 3-DoF bicycle (eq. 1) with the Magic Formula lateral tire (or the Fiala tyre) at the true state.

Per axle: lateral tire force from eq. 2 at the slip angle of eq. 3; longitudinal
tire force = axle torque / r; the pair scaled back onto the friction circle
mu Fz when it lies outside; rotated into the body frame by the steering angle.
Static axle loads, one (B, C) pair per axle. Fixed-step RK4 at ``plant.dt`` (finer than the controller
step), the command held over :meth:`advance`. The right-hand side and the RK4 loop are compiled
kernels (:mod:`driftlab.kernels`): the right-hand side runs 4 x (T / dt) times per controller step.
"""

from __future__ import annotations

import math

from dataclasses import dataclass

import numpy as np

from driftlab.config import Params, TireParams, VehicleParams, param
from driftlab.errors import ConfigError
from driftlab.kernels import jit, jit_parallel, prange
from driftlab.models.bicycle import axle_velocity_angles, body_rates
from driftlab.plants import PLANTS
from driftlab.plants.base import CheckedPlant
from driftlab.road import ROAD_COLUMN
from driftlab.signals import ActuatorCommand, AxleForces, Measurement
from driftlab.tires.axle import axle_force

_V_MIN = 0.5  # m/s: keeps the slip angles and beta_dot finite near standstill

P_M, P_IZ, P_A, P_B, P_FZF, P_FZR, P_MU, P_BF, P_CF, P_BR, P_CR, P_R, P_TIRE = range(13)
"""Indices of the plant's parameter vector: m (kg), Iz (kg m^2), a, b (m), static axle loads (N),
road mu, front and rear tyre constants ((B, C) of eq. 2, or (C_alpha, 0) of the Fiala tyre), wheel radius r (m),
the tyre kind's code (:mod:`driftlab.tires.axle`)."""


@dataclass(frozen=True)
class NominalPlantParams(Params):
    """The nominal plant's own parameters ([plant] with kind = "nominal"); body [vehicle], tire [tire]."""

    SECTION = "plant"

    dt: float = param(0.005, "s", "fixed RK4 step (must divide the controller step mpc.T)", ge=1e-5)


def _check_nominal(cfg) -> None:
    dt, T = cfg.plant.params.dt, cfg.mpc.T
    ratio = T / dt
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ConfigError(f"plant.dt = {dt} must divide mpc.T = {T} into a whole number of steps")
    if ratio > 1000:
        raise ConfigError(f"plant.dt = {dt} gives more than 1000 plant steps per mpc.T = {T}")


class NominalPlant(CheckedPlant):
    """The 3-DoF model the controller is derived from, integrated finely. State (x, y, psi, beta, omega, v)."""

    name = "nominal"

    def __init__(self, vehicle: VehicleParams, tire: TireParams, plant: NominalPlantParams = NominalPlantParams()):
        self.veh = vehicle
        self.tire = tire
        self.dt = plant.dt
        # one float64 array for the kernels: the right-hand side runs 4 x (T / dt) times per controller step
        (kind, Bf, Cf), (_, Br, Cr) = tire.axle_tire(False), tire.axle_tire(True)
        self._P = np.array((vehicle.m, vehicle.Iz, vehicle.a, vehicle.b, vehicle.Fz_f, vehicle.Fz_r, vehicle.mu,
                            Bf, Cf, Br, Cr, vehicle.r, kind), dtype=float)
        self._cmd = ActuatorCommand(0.0, 0.0, 0.0, 0.0)
        self.state = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def _reset(self, start: Measurement) -> None:
        self.state = (start.x, start.y, start.psi, start.beta, start.omega, start.v)
        self._cmd = ActuatorCommand(0.0, 0.0, 0.0, 0.0)

    def _advance(self, command: ActuatorCommand, duration: float) -> None:
        self._cmd = command
        n = max(1, int(round(duration / self.dt)))
        self.state = nominal_rk4(*self.state, float(command.delta_f), float(command.delta_r), float(command.torque_f),
                                 float(command.torque_r), self._P, n, duration / n)

    def measure(self) -> Measurement:
        return Measurement(*self.state)

    def set_road_mu(self, mu: float) -> None:
        """The road's mu under the car from now on (a road whose mu varies, :mod:`driftlab.road`; not in the paper)."""
        self._P[P_MU] = mu

    def axle_forces(self) -> AxleForces:
        _, _, _, beta, omega, v = self.state
        c = self._cmd
        return AxleForces(*nominal_forces(beta, omega, v, float(c.delta_f), float(c.delta_r), float(c.torque_f),
                                          float(c.torque_r), self._P))

    def extra_columns(self) -> dict[str, float]:
        return {}

    # ------------------------------------------------------------------ batches (driftlab.plants.batch)
    def batch_row(self) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """This car as one row of a batch: (state (x, y, psi, beta, omega, v), (parameters P_*,))."""
        return np.array(self.state, dtype=float), (self._P,)

    def advance_batch(self, states: np.ndarray, params: tuple[np.ndarray, ...], commands: np.ndarray,
                      active: np.ndarray, duration: float) -> np.ndarray:
        """:meth:`advance` of every active row of ``states`` (rows of :meth:`batch_row`, stacked; this plant's ``dt``)
        with ``commands`` (delta_f, delta_r rad, torque_f, torque_r N m per row), in place; returns which rows left
        the reals (none is flagged: the state itself shows it, as :meth:`measure` does)."""
        n = max(1, int(round(duration / self.dt)))
        nominal_rk4_batch(states, commands, active, params[0], n, duration / n)
        return np.zeros(len(states), dtype=bool)

    @staticmethod
    def measure_batch(states: np.ndarray) -> np.ndarray:
        """:meth:`measure` of every row of ``states``: the state itself."""
        return states.copy()

    @property
    def model_params(self) -> np.ndarray:
        """The parameters as the kernels take them (indices ``P_*`` of this module); read only."""
        return self._P


@jit
def nominal_forces(beta: float, omega: float, v: float, delta_f: float, delta_r: float, torque_f: float,
                   torque_r: float, P: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Body-frame axle forces (FXf, FXr, FYf, FYr), N, and utilizations at this state and command (P: P_* indices)."""
    theta_f, theta_r = axle_velocity_angles(beta, omega, v if v > _V_MIN else _V_MIN, P[P_A], P[P_B])  # eq. 3
    kind = int(P[P_TIRE])
    FXf, FYf, uf = axle_force(kind, delta_f, torque_f, theta_f - delta_f, P[P_FZF], P[P_MU], P[P_BF], P[P_CF], P[P_R])
    FXr, FYr, ur = axle_force(kind, delta_r, torque_r, theta_r - delta_r, P[P_FZR], P[P_MU], P[P_BR], P[P_CR], P[P_R])
    return FXf, FXr, FYf, FYr, uf, ur


@jit
def nominal_rhs(psi: float, beta: float, omega: float, v: float, delta_f: float, delta_r: float, torque_f: float,
                torque_r: float, P: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Time derivatives of (x, y, psi, beta, omega, v): eq. 1 and the planar kinematics (m/s, rad/s, rad/s^2, m/s^2)."""
    FXf, FXr, FYf, FYr, _, _ = nominal_forces(beta, omega, v, delta_f, delta_r, torque_f, torque_r, P)
    beta_dot, omega_dot, v_dot = body_rates(beta, omega, v if v > _V_MIN else _V_MIN, FXf, FXr, FYf, FYr,
                                            P[P_M], P[P_IZ], P[P_A], P[P_B])
    course = psi + beta
    return v * math.cos(course), v * math.sin(course), omega, beta_dot, omega_dot, v_dot


@jit
def nominal_rk4(x: float, y: float, psi: float, beta: float, omega: float, v: float, delta_f: float, delta_r: float,
                torque_f: float, torque_r: float, P: np.ndarray, n: int, h: float
                ) -> tuple[float, float, float, float, float, float]:
    """``n`` classic RK4 steps of ``h`` seconds with the command held; the state (x, y, psi, beta, omega, v) after."""
    h2, h6 = 0.5 * h, h / 6.0
    for _ in range(n):  # x, y do not feed back, so only (psi, beta, omega, v) are staged
        a1 = nominal_rhs(psi, beta, omega, v, delta_f, delta_r, torque_f, torque_r, P)
        a2 = nominal_rhs(psi + h2 * a1[2], beta + h2 * a1[3], omega + h2 * a1[4], v + h2 * a1[5],
                         delta_f, delta_r, torque_f, torque_r, P)
        a3 = nominal_rhs(psi + h2 * a2[2], beta + h2 * a2[3], omega + h2 * a2[4], v + h2 * a2[5],
                         delta_f, delta_r, torque_f, torque_r, P)
        a4 = nominal_rhs(psi + h * a3[2], beta + h * a3[3], omega + h * a3[4], v + h * a3[5],
                         delta_f, delta_r, torque_f, torque_r, P)
        x += h6 * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0])
        y += h6 * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1])
        psi += h6 * (a1[2] + 2.0 * a2[2] + 2.0 * a3[2] + a4[2])
        beta += h6 * (a1[3] + 2.0 * a2[3] + 2.0 * a3[3] + a4[3])
        omega += h6 * (a1[4] + 2.0 * a2[4] + 2.0 * a3[4] + a4[4])
        v += h6 * (a1[5] + 2.0 * a2[5] + 2.0 * a3[5] + a4[5])
    return x, y, psi, beta, omega, v


@jit_parallel
def nominal_rk4_batch(X: np.ndarray, U: np.ndarray, active: np.ndarray, P: np.ndarray, n: int, h: float) -> None:
    """:func:`nominal_rk4` on every active row of ``X`` (state x, y, psi, beta, omega, v) in place, row c with
    command ``U[c]`` (delta_f, delta_r rad, torque_f, torque_r N m) and parameters ``P[c]``."""
    for c in prange(X.shape[0]):
        if active[c]:
            out = nominal_rk4(X[c, 0], X[c, 1], X[c, 2], X[c, 3], X[c, 4], X[c, 5], U[c, 0], U[c, 1], U[c, 2], U[c, 3],
                              P[c], n, h)
            for j in range(6):
                X[c, j] = out[j]


@PLANTS.register("nominal", NominalPlantParams, check=_check_nominal, sections=("vehicle", "tire"), columns=(ROAD_COLUMN,),
                 doc="the controller's own 3-DoF model (eq. 1-3) with the true [vehicle] and [tire], integrated by RK4")
def build_nominal(cfg, params: NominalPlantParams) -> NominalPlant:
    return NominalPlant(cfg.vehicle, cfg.tire, params)
