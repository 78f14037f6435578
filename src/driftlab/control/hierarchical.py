"""The paper's hierarchical drift controller: tracking errors -> MPC (upper) -> inverse tire (lower)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from driftlab.config import Config
from driftlab.control.allocation import AxleSteering, axle_velocity_angles, solve_axle_steering
from driftlab.control.mpc import DisturbanceEstimator, LTVMPC, MPCSolution
from driftlab.models.tracking import wrap_angle, yaw_rate_reference
from driftlab.paths import Path
from driftlab.plants.base import ActuatorCommand, Measurement
from driftlab.tires.simple_mf import axle_body_force


@dataclass
class ControlStep:
    """Everything one controller step produced."""

    command: ActuatorCommand
    """Steering angles and axle torques sent to the plant."""
    u_cmd: np.ndarray
    """Commanded body-frame axle forces (FXf, FXr, FYf, FYr), N."""
    errors: np.ndarray
    """(e_d, e_phi, e_v, e_omega) at this step."""
    omega_r: float
    """Yaw-rate reference of eq. 9, rad/s."""
    s: float
    """Arc length of the projection point, m."""
    kappa_r: float
    """Reference curvature there, 1/m."""
    mpc: MPCSolution
    front: AxleSteering
    rear: AxleSteering


class HierarchicalController:
    """Build once per run; call :meth:`step` with each measurement."""

    def __init__(self, cfg: Config, path: Path):
        self.cfg = cfg
        self.path = path
        self.mpc = LTVMPC(cfg.mpc, cfg.vehicle)
        self.estimator = DisturbanceEstimator(cfg.mpc.compensation, cfg.mpc.T, cfg.mpc.lp_tau)
        self.delta_max = math.radians(cfg.mpc.delta_max)
        self.reset()

    def reset(self) -> None:
        self.u_prev = np.zeros(4)
        self.s = 0.0
        self.estimator.reset()
        self.nr_failures = 0

    def step(self, meas: Measurement) -> ControlStep:
        cfg = self.cfg
        veh, mp = cfg.vehicle, cfg.mpc
        v_r = cfg.scenario.v_ref
        proj = self.path.project(meas.x, meas.y, self.s)
        self.s = proj.s
        e_d = proj.e_d
        e_phi = wrap_angle(meas.psi + meas.beta - proj.psi_r)  # eq. 4
        omega_r = yaw_rate_reference(e_d, e_phi, proj.kappa_r, v_r, mp.k1, mp.k2)  # eq. 9
        x = np.array((e_d, e_phi, meas.v - v_r, meas.omega - omega_r))
        d = self.estimator.update(x)
        sol = self.mpc.solve(x, self.u_prev, meas.beta, meas.v, proj.kappa_r, v_r, d)
        self.estimator.remember_prediction(sol.x_next_nominal)
        u = sol.u  # the MPC's command: logged as F*_cmd even when anti-windup changes u_prev
        self.u_prev = u
        theta_f, theta_r = axle_velocity_angles(meas.beta, meas.omega, meas.v, veh.a, veh.b)
        front = solve_axle_steering(u[0], u[2], theta_f, veh.Fz_f, veh.mu, cfg.tire, cfg.allocation,
                                    self.delta_max, veh.r)
        rear = solve_axle_steering(u[1], u[3], theta_r, veh.Fz_r, veh.mu, cfg.tire, cfg.allocation,
                                   self.delta_max, veh.r)
        self.nr_failures += (not front.converged) + (not rear.converged)
        if mp.anti_windup:
            # Not in the paper: remember what the tires can deliver at the steering actually
            # commanded (saturated or not), so the incremental MPC does not integrate an
            # unattainable force through its u_prev (docs/paper-gaps.md, "wind-up").
            u = u.copy()
            for (ix, iy), steer, theta, Fz in (((0, 2), front, theta_f, veh.Fz_f), ((1, 3), rear, theta_r, veh.Fz_r)):
                if abs(steer.delta) >= self.delta_max - 1e-9:
                    FX, FY, _ = axle_body_force(steer.delta, steer.torque, theta - steer.delta, Fz, veh.mu,
                                                cfg.tire.B, cfg.tire.C, veh.r)
                    u[ix], u[iy] = FX, FY
            self.u_prev = u
            # d_k must compare with what the model was told was applied (eq. 17)
            self.estimator.remember_prediction(self.mpc.nominal_next(x, u))
        cmd = ActuatorCommand(front.delta, rear.delta, front.torque, rear.torque)
        return ControlStep(cmd, sol.u, x, omega_r, proj.s, proj.kappa_r, sol, front, rear)
