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
        out = []
        for delta, lever, Fz, torque in ((cmd.delta_f, veh.a, veh.Fz_f, cmd.torque_f),
                                         (cmd.delta_r, -veh.b, veh.Fz_r, cmd.torque_r)):
            alpha = math.atan2(vy + lever * omega, vx) - delta
            out.append(axle_body_force(delta, torque, alpha, Fz, mu, B, C, r))
        (FXf, FYf, uf), (FXr, FYr, ur) = out
        return FXf, FXr, FYf, FYr, uf, ur

    def _rhs(self, s: tuple) -> tuple:
        _, _, psi, beta, omega, v = s
        veh = self.veh
        FXf, FXr, FYf, FYr, _, _ = self._forces(beta, omega, v)
        FX, FY = FXf + FXr, FYf + FYr
        cb, sb = math.cos(beta), math.sin(beta)
        ve = v if v > _V_MIN else _V_MIN
        course = psi + beta
        return (v * math.cos(course), v * math.sin(course), omega,
                (FY * cb - FX * sb) / (veh.m * ve) - omega,
                (veh.a * FYf - veh.b * FYr) / veh.Iz,
                (FX * cb + FY * sb) / veh.m)

    def advance(self, command: ActuatorCommand, duration: float) -> None:
        self._cmd = command
        n = max(1, int(round(duration / self.dt)))
        h = duration / n
        s = self.state
        rhs = self._rhs
        for _ in range(n):
            k1 = rhs(s)
            k2 = rhs(tuple(si + 0.5 * h * ki for si, ki in zip(s, k1)))
            k3 = rhs(tuple(si + 0.5 * h * ki for si, ki in zip(s, k2)))
            k4 = rhs(tuple(si + h * ki for si, ki in zip(s, k3)))
            s = tuple(si + h / 6.0 * (a + 2.0 * b + 2.0 * c + d) for si, a, b, c, d in zip(s, k1, k2, k3, k4))
        self.state = s

    def measure(self) -> Measurement:
        return Measurement(*self.state)

    def axle_forces(self) -> AxleForces:
        _, _, _, beta, omega, v = self.state
        return AxleForces(*self._forces(beta, omega, v))

    def extra_columns(self) -> dict[str, float]:
        return {}
