"""Nominal plant: the 3-DoF bicycle (eq. 1) with the Magic Formula lateral tire at the true state.

Per axle: lateral tire force from eq. 2 at the slip angle of eq. 3; longitudinal
tire force = axle torque / r; the pair scaled back onto the friction circle
mu Fz when it lies outside; rotated into the body frame by the steering angle.
Static axle loads. Fixed-step RK4 at ``plant.dt`` (finer than the controller
step), the command held over :meth:`advance`. Pure-``math`` right-hand side:
it runs 4 x (T / dt) times per controller step.
"""

from __future__ import annotations

import math

from driftlab.config import PlantParams, TireParams, VehicleParams
from driftlab.plants.base import ActuatorCommand, AxleForces, Measurement
from driftlab.tires.simple_mf import axle_body_force

_V_MIN = 0.5  # m/s: keeps the slip angles and beta_dot finite near standstill


class NominalPlant:
    """The 3-DoF model the controller is derived from, integrated finely. State (x, y, psi, beta, omega, v)."""

    name = "nominal"

    def __init__(self, vehicle: VehicleParams, tire: TireParams, plant: PlantParams):
        self.veh = vehicle
        self.tire = tire
        self.dt = plant.dt
        # plain attributes: the right-hand side runs 4 x (T / dt) times per controller step
        self._m, self._Iz, self._a, self._b = vehicle.m, vehicle.Iz, vehicle.a, vehicle.b
        self._Fz_f, self._Fz_r = vehicle.Fz_f, vehicle.Fz_r
        self._cmd = ActuatorCommand(0.0, 0.0, 0.0, 0.0)
        self.state = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def reset(self, start: Measurement) -> None:
        self.state = (start.x, start.y, start.psi, start.beta, start.omega, start.v)
        self._cmd = ActuatorCommand(0.0, 0.0, 0.0, 0.0)

    def _forces(self, beta: float, omega: float, v: float) -> tuple[float, float, float, float, float, float]:
        """Body-frame axle forces (FXf, FXr, FYf, FYr) and utilizations at this state and command."""
        veh, tire, cmd = self.veh, self.tire, self._cmd
        mu, B, C, r = veh.mu, tire.B, tire.C, veh.r
        ve = v if v > _V_MIN else _V_MIN
        vx = ve * math.cos(beta)
        vy = ve * math.sin(beta)
        FXf, FYf, uf = axle_body_force(cmd.delta_f, cmd.torque_f, math.atan2(vy + veh.a * omega, vx) - cmd.delta_f,
                                       self._Fz_f, mu, B, C, r)
        FXr, FYr, ur = axle_body_force(cmd.delta_r, cmd.torque_r, math.atan2(vy - veh.b * omega, vx) - cmd.delta_r,
                                       self._Fz_r, mu, B, C, r)
        return FXf, FXr, FYf, FYr, uf, ur

    def _rhs(self, psi: float, beta: float, omega: float, v: float) -> tuple[float, float, float, float, float, float]:
        """Time derivatives of (x, y, psi, beta, omega, v): eq. 1 and the planar kinematics."""
        FXf, FXr, FYf, FYr, _, _ = self._forces(beta, omega, v)
        FX, FY = FXf + FXr, FYf + FYr
        cb, sb = math.cos(beta), math.sin(beta)
        ve = v if v > _V_MIN else _V_MIN
        course = psi + beta
        return (v * math.cos(course), v * math.sin(course), omega,
                (FY * cb - FX * sb) / (self._m * ve) - omega,
                (self._a * FYf - self._b * FYr) / self._Iz,
                (FX * cb + FY * sb) / self._m)

    def advance(self, command: ActuatorCommand, duration: float) -> None:
        self._cmd = command
        n = max(1, int(round(duration / self.dt)))
        h = duration / n
        h2, h6 = 0.5 * h, h / 6.0
        x, y, psi, beta, omega, v = self.state
        rhs = self._rhs
        for _ in range(n):  # classic RK4; x, y do not feed back, so only (psi, beta, omega, v) are staged
            a1 = rhs(psi, beta, omega, v)
            a2 = rhs(psi + h2 * a1[2], beta + h2 * a1[3], omega + h2 * a1[4], v + h2 * a1[5])
            a3 = rhs(psi + h2 * a2[2], beta + h2 * a2[3], omega + h2 * a2[4], v + h2 * a2[5])
            a4 = rhs(psi + h * a3[2], beta + h * a3[3], omega + h * a3[4], v + h * a3[5])
            x += h6 * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0])
            y += h6 * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1])
            psi += h6 * (a1[2] + 2.0 * a2[2] + 2.0 * a3[2] + a4[2])
            beta += h6 * (a1[3] + 2.0 * a2[3] + 2.0 * a3[3] + a4[3])
            omega += h6 * (a1[4] + 2.0 * a2[4] + 2.0 * a3[4] + a4[4])
            v += h6 * (a1[5] + 2.0 * a2[5] + 2.0 * a3[5] + a4[5])
        self.state = (x, y, psi, beta, omega, v)

    def measure(self) -> Measurement:
        return Measurement(*self.state)

    def axle_forces(self) -> AxleForces:
        _, _, _, beta, omega, v = self.state
        return AxleForces(*self._forces(beta, omega, v))

    def extra_columns(self) -> dict[str, float]:
        return {}
