"""An equilibrium-based drift controller for a rear-driven, front-steered car (kind ``rwd-drift``). Not in the paper.

The paper's model (eq. 1) makes every axle force an input; a car with one steered front
axle and a driven rear one has two inputs, the front steering delta and the rear drive
force F_xr, and drifts because the drive force uses up the rear tires' friction and so
lowers their lateral capacity (the friction circle). The model here (docs/drivetrains.md):

- front axle, undriven: wheel-frame force (0, F_y(alpha_f)), alpha_f = theta_f - delta (eq. 2, 3);
- rear axle, unsteered, alpha_r = theta_r, under the drive command F_xr (torque / r): the force the nominal
  plant's axle delivers, :func:`driftlab.tires.axle.wheel_force` (docs/derivations.md eq. 16.12): eq. 2's pair
  scaled onto the friction circle, on which the drive leaves the lateral capacity sqrt((mu F_zr)^2 - F_x^2), or the
  Fiala tyre at that capacity (the coupled model of Hindiyeh & Gerdes 2014, eq. 13.4);
- the body by eq. 1 with static axle loads (or, for rwd-sideslip's optional belief, two wheels per axle on
  quasi-static loads: :class:`WheelLoads`, docs/derivations.md eq. 16.8).

Each step: the yaw-rate reference of eq. 9 (path tracking through the course, as the paper),
then the steady drift of the model at that yaw rate and the reference speed (the equilibrium
(beta*, delta*, F_xr*) with beta of the opposite sign to the turn: the drift branch), then an
LQR on the model linearized there, sampled at T, plus integral action on the yaw-rate and speed
errors (the belief is not the plant's tire). The LQR weights are named parameters.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from driftlab.config import Config, Params, param
from driftlab.control import CONTROLLERS
from driftlab.drivetrain import DRIVETRAINS, drivetrain_of
from driftlab.errors import ConfigError
from driftlab.models.bicycle import axle_velocity_angles, body_rates
from driftlab.models.loads import axle_loads
from driftlab.control.base import FORCE_COMMAND_COLUMNS
from driftlab.control.reference import KAPPA_STRAIGHT, REFERENCE_COLUMNS, Reference
from driftlab.paths import ReferencePath
from driftlab.registry import Column
from driftlab.signals import ActuatorCommand, ControlOutput, Measurement, check_measurement
from driftlab.models.tracking import E_BETA, E_OMEGA, E_V, input_matrix
from driftlab.tires.axle import MF, lateral, lateral_slope, wheel_force, wheel_force_slopes

S_BETA, S_OMEGA, S_V = 0, 1, 2
"""Indices of the model state (beta, omega, v)."""
I_DELTA, I_FXR = 0, 1
"""Indices of the model input (front steering, rear drive force)."""


@dataclass(frozen=True)
class RwdDriftParams(Params):
    """The RWD drift controller (not in the paper); k1, k2 of eq. 9 and delta_max are [mpc]'s."""

    SECTION = "controller"

    q_beta: float = param(1.0, "1/rad^2", "LQR weight on the sideslip error", ge=0)
    q_omega: float = param(10.0, "s^2/rad^2", "LQR weight on the yaw-rate error", ge=0)
    q_v: float = param(1.0, "s^2/m^2", "LQR weight on the speed error", ge=0)
    q_int: float = param(1.0, "-", "LQR weight on the integrals of the yaw-rate and speed errors (0: no integral action)", ge=0)
    r_delta: float = param(10.0, "1/rad^2", "LQR weight on the steering deviation", gt=0)
    r_fx: float = param(1e-7, "1/N^2", "LQR weight on the drive-force deviation", gt=0)
    fx_margin: float = param(0.98, "-", "the rear drive command is held below this share of mu F_zr (some lateral capacity stays)", gt=0, lt=1)


@dataclass(frozen=True)
class WheelLoads:
    """The belief's geometry for quasi-static wheel loads (not in the paper; docs/derivations.md eq. 16.8): CG
    height h (m), track widths (m), front share of the roll stiffness (-), as the double-track plant's."""

    h_cg: float
    track_f: float
    track_r: float
    roll_stiffness_front: float


class RwdDriftModel:
    """The two-input bicycle model of the module doc, on the belief ``vehicle``/``tire``; with ``loads`` (a
    :class:`WheelLoads`) each axle is two wheels on quasi-static loads sharing the axle's drive equally (eq. 16.8),
    else one axle on its static load."""

    def __init__(self, vehicle, tire, loads: WheelLoads | None = None):
        self.v = vehicle
        self.kind, self.Bf, self.Cf = tire.axle_tire(False)
        _, self.Br, self.Cr = tire.axle_tire(True)
        self.loads = loads

    def wheel_loads(self, beta: float, omega: float, v: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """((left, right) front, (left, right) rear) loads, N, at the accelerations of the steady turn the state is
        on, a_x = -omega v sin beta, a_y = omega v cos beta: the double-track plant's transfer (eq. 16.8)."""
        veh, L = self.v, self.loads
        ax, ay = -omega * v * math.sin(beta), omega * v * math.cos(beta)
        Fzf, Fzr = axle_loads(veh.m, veh.g, veh.a, veh.b, L.h_cg, ax)  # eq. 17.1
        dF = L.roll_stiffness_front * veh.m * ay * L.h_cg / L.track_f
        dR = (1.0 - L.roll_stiffness_front) * veh.m * ay * L.h_cg / L.track_r
        return ((max(0.5 * Fzf - dF, 0.0), max(0.5 * Fzf + dF, 0.0)),
                (max(0.5 * Fzr - dR, 0.0), max(0.5 * Fzr + dR, 0.0)))

    def _wheel_pair(self, alpha: float, Fz: tuple[float, float], Fz0: float, p1: float, p2: float, Fx: float) -> float:
        """The lateral force of an axle's two wheels at slip ``alpha`` (rad) on loads ``Fz`` (N), each with drive
        ``Fx`` / 2 (N): (F_x, F_y) summed, per wheel the axle's :func:`~driftlab.tires.axle.wheel_force` at its load
        (Fiala's C_alpha in proportion to it, of the axle's at its static load ``Fz0``, as the plant's section tyre)."""
        mu, fx, fy = self.v.mu, 0.0, 0.0
        for F in Fz:
            c1 = p1 * F / Fz0 if self.kind != MF else p1
            w = wheel_force(self.kind, 0.5 * Fx, alpha, F, mu, c1, p2)
            fx, fy = fx + w[0], fy + w[1]
        return fx, fy

    def forces(self, beta: float, omega: float, v: float, delta: float, fxr: float) -> tuple[float, float, float, float]:
        """Body-frame axle forces (FXf, FXr, FYf, FYr), N."""
        veh = self.v
        th_f, th_r = axle_velocity_angles(beta, omega, v, veh.a, veh.b)  # eq. 3
        if self.loads is not None:  # eq. 16.8: the wheels on their loads
            front, rear = self.wheel_loads(beta, omega, v)
            fyf = self._wheel_pair(th_f - delta, front, veh.Fz_f, self.Bf, self.Cf, 0.0)[1]
            fxr_d, fyr = self._wheel_pair(th_r, rear, veh.Fz_r, self.Br, self.Cr, fxr)
            return -fyf * math.sin(delta), fxr_d, fyf * math.cos(delta), fyr
        fyf = lateral(self.kind, th_f - delta, veh.Fz_f, veh.mu, self.Bf, self.Cf, 0.0)  # eq. 2 (or Fiala's)
        fxr_d, fyr, _ = wheel_force(self.kind, fxr, th_r, veh.Fz_r, veh.mu, self.Br, self.Cr)  # eq. 16.12
        return -fyf * math.sin(delta), fxr_d, fyf * math.cos(delta), fyr

    def rates(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(beta_dot, omega_dot, v_dot) by eq. 1."""
        veh = self.v
        F = self.forces(x[S_BETA], x[S_OMEGA], x[S_V], u[I_DELTA], u[I_FXR])
        return np.array(body_rates(x[S_BETA], x[S_OMEGA], x[S_V], *F, veh.m, veh.Iz, veh.a, veh.b))

    def jacobians(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Central differences of :meth:`rates` in x and u."""
        steps_x, steps_u = (1e-5, 1e-5, 1e-4), (1e-5, 1.0)
        A, B = np.empty((3, 3)), np.empty((3, 2))
        for j, h in enumerate(steps_x):
            e = np.zeros(3)
            e[j] = h
            A[:, j] = (self.rates(x + e, u) - self.rates(x - e, u)) / (2 * h)
        for j, h in enumerate(steps_u):
            e = np.zeros(2)
            e[j] = h
            B[:, j] = (self.rates(x, u + e) - self.rates(x, u - e)) / (2 * h)
        return A, B

    def drift_equilibrium(self, omega: float, v: float, guess: np.ndarray, delta_max: float, fx_max: float):
        """(beta, delta, F_xr) of the steady state at (omega, v), from ``guess``; None when the solve fails."""

        def residual(z):
            r = self.rates(np.array((z[0], omega, v)), z[1:])
            # scaled to comparable sizes: rad/s, and rad/s^2 and m/s^2 times Iz / (m v) and 1 / v
            return np.array((r[S_BETA], r[S_OMEGA] * self.v.Iz / (self.v.m * v), r[S_V] / v))

        lo, hi = np.array((-1.4, -delta_max, -fx_max)), np.array((1.4, delta_max, fx_max))
        return damped_newton(residual, guess, lo, hi, np.array((1e-6, 1e-6, 1e-2)))

    def steady_at_beta(self, kappa: float, beta: float, guess: np.ndarray, delta_max: float, fx_max: float):
        """(v, delta, F_xr) of the steady circle of curvature ``kappa`` (1/m) at sideslip ``beta`` (rad), the speed
        free (omega = kappa v): docs/derivations.md eq. 16.1; None when the solve fails."""

        def residual(z):
            v = z[0]
            r = self.rates(np.array((beta, kappa * v, v)), z[1:])
            return np.array((r[S_BETA], r[S_OMEGA] * self.v.Iz / (self.v.m * v), r[S_V] / v))

        lo, hi = np.array((V_FLOOR, -delta_max, -fx_max)), np.array((V_CEIL, delta_max, fx_max))
        return damped_newton(residual, guess, lo, hi, np.array((1e-5, 1e-6, 1e-2)))

    def force_jacobian(self, beta: float, omega: float, v: float, delta: float, fxr: float) -> np.ndarray:
        """d(FXf, FXr, FYf, FYr)/d(beta, omega, v, delta, F_xr), 4 x 5, from the tyres' slopes (docs/derivations.md
        eq. 16.3-16.4; not finite differences: :meth:`jacobians` is the check)."""
        veh = self.v
        th_f, th_r = axle_velocity_angles(beta, omega, v, veh.a, veh.b)  # eq. 3
        g_f, g_r = angle_gradient(beta, omega, v, veh.a), angle_gradient(beta, omega, v, -veh.b)
        fyf = lateral(self.kind, th_f - delta, veh.Fz_f, veh.mu, self.Bf, self.Cf, 0.0)
        kf = lateral_slope(self.kind, th_f - delta, veh.Fz_f, veh.mu, self.Bf, self.Cf, 0.0)
        xa, xx, ya, yx = wheel_force_slopes(self.kind, fxr, th_r, veh.Fz_r, veh.mu, self.Br, self.Cr)  # eq. 16.13
        sd, cd = math.sin(delta), math.cos(delta)
        J = np.zeros((4, 5))
        J[0, :3], J[0, 3] = -sd * kf * g_f, kf * sd - fyf * cd  # FXf = -F_yf sin delta
        J[1, :3], J[1, 4] = xa * g_r, xx
        J[2, :3], J[2, 3] = cd * kf * g_f, -kf * cd - fyf * sd  # FYf = F_yf cos delta
        J[3, :3], J[3, 4] = ya * g_r, yx
        return J

    def linearize(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A = d(beta_dot, omega_dot, v_dot)/d(beta, omega, v) and B = d(...)/d(delta, F_xr) of eq. 1 with these
        forces, analytic (docs/derivations.md eq. 16.3); with wheel loads, :meth:`jacobians`' central differences."""
        if self.loads is not None:
            return self.jacobians(np.asarray(x, dtype=float), np.asarray(u, dtype=float))
        beta, omega, v = (float(q) for q in x)
        veh = self.v
        FXf, FXr, FYf, FYr = self.forces(beta, omega, v, float(u[I_DELTA]), float(u[I_FXR]))
        FX, FY = FXf + FXr, FYf + FYr
        G = input_matrix(beta, v, veh.m, veh.Iz, veh.a, veh.b, 5)[[E_BETA, E_OMEGA, E_V]]  # eq. 1's d/dF
        D = G @ self.force_jacobian(beta, omega, v, float(u[I_DELTA]), float(u[I_FXR]))
        sb, cb = math.sin(beta), math.cos(beta)
        A = D[:, :3].copy()
        A[S_BETA] += ((-FY * sb - FX * cb) / (veh.m * v), -1.0, -(FY * cb - FX * sb) / (veh.m * v * v))
        A[S_V, S_BETA] += (FY * cb - FX * sb) / veh.m
        return A, D[:, 3:]

    def search_drift_equilibrium(self, omega: float, v: float, delta_max: float, fx_max: float):
        """The drift-branch steady state (beta against the turn, |beta| > 3 deg) at (omega, v) by a multi-start
        solve over a grid of sideslips, steering angles and drive forces; None if there is none."""
        turn = math.copysign(1.0, omega) if omega else 1.0
        for beta0 in np.radians((10.0, 20.0, 30.0, 40.0, 50.0)):
            for delta0 in np.radians((5.0, 20.0, -5.0, -20.0)):
                for share in (0.3, 0.6, 0.9):
                    eq = self.drift_equilibrium(omega, v, np.array((-turn * beta0, -turn * delta0, share * fx_max)),
                                                delta_max, fx_max)
                    if eq is not None and -turn * eq[0] > MIN_DRIFT_BETA:
                        return eq
        return None


MIN_DRIFT_BETA = math.radians(3.0)
"""A steady state with less sideslip (against the turn) than this is grip cornering, not a drift."""
V_FLOOR, V_CEIL = 0.5, 150.0
"""Bounds of the speed of a speed-free steady state, m/s."""


def angle_gradient(beta: float, omega: float, v: float, x: float) -> np.ndarray:
    """d theta / d(beta, omega, v) of the axle velocity angle theta = atan2(v sin beta + x omega, v cos beta) (eq. 3)
    of an axle at body x = ``x`` (m: a, or -b)."""
    N, D = v * math.sin(beta) + x * omega, v * math.cos(beta)
    den = N * N + D * D
    return np.array((D * v * math.cos(beta) + N * v * math.sin(beta), D * x,
                     D * math.sin(beta) - N * math.cos(beta))) / den


def damped_newton(residual, guess: np.ndarray, lo: np.ndarray, hi: np.ndarray, steps: np.ndarray, tol: float = 1e-9):
    """A root of the 3 x 3 ``residual`` from ``guess`` within the box [lo, hi] by damped Newton with central-difference
    Jacobians of ``steps``; None when it fails."""
    z = np.clip(np.asarray(guess, float), lo, hi)
    res = residual(z)
    for _ in range(40):
        if np.max(np.abs(res)) < tol:
            return z
        J = np.empty((3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = steps[j]
            J[:, j] = (residual(z + e) - residual(z - e)) / (2 * steps[j])
        try:
            dz = np.linalg.solve(J, -res)
        except np.linalg.LinAlgError:
            return None
        lam = 1.0
        while lam > 1e-3:
            z_new = np.clip(z + lam * dz, lo, hi)
            res_new = residual(z_new)
            if np.max(np.abs(res_new)) < np.max(np.abs(res)):
                break
            lam *= 0.5
        else:
            return None
        z, res = z_new, res_new
    return z if np.max(np.abs(res)) < tol else None


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, T: float, value: bool = False):
    """The discrete LQR gain K (u = -K x) of x_dot = A x + B u sampled at ``T`` with a zero-order hold; None when
    the Riccati equation has no stabilizing solution. ``value``: (K, H, G) with the one-step cost of u given x,
    u' H u + 2 x' G' u + const, H = R + B_d' P B_d, G = B_d' P A_d (P the Riccati solution), so K = H^-1 G."""
    from scipy.linalg import expm, solve_discrete_are  # here: scipy.linalg slows every start-up

    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * T, B * T
    E = expm(M)
    Ad, Bd = E[:n, :n], E[:n, n:]
    try:
        P = solve_discrete_are(Ad, Bd, Q, R)
    except (np.linalg.LinAlgError, ValueError):
        return None
    H, G = R + Bd.T @ P @ Bd, Bd.T @ P @ Ad
    K = np.linalg.solve(H, G)
    return (K, H, G) if value else K


def require_rwd_belief(vehicle, kind: str) -> None:
    """ConfigError unless the belief ``vehicle`` is rear-driven and front-steered (the model's two inputs)."""
    if drivetrain_of(vehicle) != DRIVETRAINS["rwd-fws"]:
        raise ConfigError(f"controller kind {kind} needs controller.vehicle.drivetrain = \"rwd-fws\", "
                          f"got {vehicle.drivetrain!r}")


class RwdDriftController:
    """Eq. 9's yaw-rate reference, the model's drift equilibrium there, LQR with integral action about it."""

    name = "rwd-drift"

    def __init__(self, cfg: Config, path: ReferencePath, params: RwdDriftParams):
        veh = cfg.controller.vehicle  # belief
        require_rwd_belief(veh, "rwd-drift")  # the model's inputs are front steer and rear drive
        self.cfg, self.path, self.p = cfg, path, params
        self._v_min = cfg.limits.v_min  # a state at or below it is refused (check_measurement)
        self.reference = Reference.of(cfg, path)
        self.veh = veh
        self.model = RwdDriftModel(veh, cfg.controller.tire)
        self.T = cfg.mpc.T
        self.delta_max = math.radians(cfg.mpc.delta_max)
        self.fx_max = params.fx_margin * veh.mu * veh.Fz_r
        self.Q = np.diag((params.q_beta, params.q_omega, params.q_v, params.q_int, params.q_int))
        self.R = np.diag((params.r_delta, params.r_fx))
        self.reset()

    def reset(self) -> None:
        self.s = 0.0
        self.integral = np.zeros(2)  # of the yaw-rate and speed errors, rad and m
        self.eq: np.ndarray | None = None
        self._eq_omega: float | None = None
        self.equilibrium_failures = 0
        self.lqr_failures = 0
        self.K: np.ndarray | None = None

    def _gain(self, x_eq: np.ndarray, u_eq: np.ndarray) -> np.ndarray | None:
        A, B = self.model.jacobians(x_eq, u_eq)
        # augmented with the integrals of the omega and v errors
        Aa = np.zeros((5, 5))
        Aa[:3, :3] = A
        Aa[3, S_OMEGA] = Aa[4, S_V] = 1.0
        Ba = np.zeros((5, 2))
        Ba[:3] = B
        K = lqr_gain(Aa, Ba, self.Q, self.R, self.T)
        return K

    def step(self, meas: Measurement) -> ControlOutput:
        check_measurement(meas, self._v_min)
        proj = self.reference.at(meas, self.s)  # e_phi of eq. 4 and omega_r of eq. 9 at the path's speed there
        self.s = proj.s
        v_r, e_phi, omega_r = proj.v_r, proj.e_phi, proj.omega_r
        omega_path = proj.kappa_r * v_r  # the drift is that of the path's circle; eq. 9's feedback is tracked about it
        if omega_path != self._eq_omega:
            eq = None
            if self.eq is not None:  # follow the drift branch from the last equilibrium
                eq = self.model.drift_equilibrium(omega_path, v_r, self.eq, self.delta_max, self.fx_max)
            if eq is None:
                eq = self.model.search_drift_equilibrium(omega_path, v_r, self.delta_max, self.fx_max)
            if eq is None:
                self.equilibrium_failures += 1
                if self.eq is None:
                    raise ConfigError(no_equilibrium_message(self.veh, v_r, omega_path))
                eq = self.eq  # hold the last one (counted)
            self.eq, self._eq_omega = eq, omega_path
            self.K = None
        eq = self.eq
        x_eq, u_eq = np.array((eq[0], omega_r, v_r)), eq[1:]
        if self.K is None:  # the gain of the path's equilibrium, once per curvature
            K = self._gain(np.array((eq[0], omega_path, v_r)), u_eq)
            if K is None:
                self.lqr_failures += 1
                K = np.zeros((2, 5))
            self.K = K
        K = self.K
        x = np.array((meas.beta, meas.omega, meas.v))
        err = x - x_eq
        z = np.concatenate((err, self.integral))
        u = u_eq - K @ z
        delta = float(np.clip(u[I_DELTA], -self.delta_max, self.delta_max))
        fxr = float(np.clip(u[I_FXR], -self.fx_max, self.fx_max))
        # integrate only while the input is not clipped (anti-windup)
        if delta == u[I_DELTA] and fxr == u[I_FXR]:
            self.integral += self.T * err[[S_OMEGA, S_V]]
        cmd = ActuatorCommand(delta, 0.0, 0.0, fxr * self.veh.r)
        diag = {"e_d": proj.e_d, "e_phi": e_phi, "e_v": meas.v - v_r, "e_omega": meas.omega - omega_r,
                "omega_r": omega_r, "kappa_r": proj.kappa_r, "s_path": proj.s, "v_ref": v_r,
                "beta_eq": float(eq[0]), "delta_eq": float(eq[1]), "FXr_eq": float(eq[2]), "FXr_cmd": fxr}
        return ControlOutput(cmd, None, diag)  # no body forces asked for: it commands the actuators

    def summary(self) -> dict:
        return {"equilibrium_failures": int(self.equilibrium_failures), "lqr_failures": int(self.lqr_failures),
                "failed_steps": int(self.lqr_failures)}


def no_equilibrium_message(vehicle, v: float, omega: float) -> str:
    return (f"rwd-drift: the controller's model has no RWD-FWS drift equilibrium at v = {v:g} m/s, "
            f"yaw rate {omega:.3f} rad/s (radius {v / abs(omega) if omega else math.inf:.1f} m), mu = {vehicle.mu:g}: "
            "the saturated rear gives more force than the turn needs (docs/drivetrains.md)")


def equilibrium_scan(cfg: Config, radius: float, speeds, mus) -> list[dict]:
    """Where the model has an RWD-FWS drift on a circle of ``radius``: per (mu, v), the drift
    equilibrium (beta, delta in deg, F_xr in N) or None (the belief ``cfg.controller`` at each mu)."""
    out = []
    for mu in mus:
        veh = dataclasses.replace(cfg.controller.vehicle, mu=float(mu))
        model = RwdDriftModel(veh, cfg.controller.tire)
        params = cfg.controller.params if isinstance(cfg.controller.params, RwdDriftParams) else RwdDriftParams()
        fx_max = params.fx_margin * veh.mu * veh.Fz_r
        for v in speeds:
            eq = model.search_drift_equilibrium(v / radius, float(v), math.radians(cfg.mpc.delta_max), fx_max)
            out.append({"mu": float(mu), "v": float(v), "radius": float(radius), "lateral_accel_g": v * v / radius / veh.g,
                        "equilibrium": None if eq is None else {"beta_deg": math.degrees(eq[0]),
                                                               "delta_deg": math.degrees(eq[1]), "FXr_N": float(eq[2])}})
    return out


def check_drift_equilibrium(cfg: Config, path: ReferencePath) -> None:
    """ConfigError (one line) when the model has no drift at the path's start curvature and reference speed."""
    veh, v = cfg.controller.vehicle, Reference.of(cfg, path).speed(0.0)
    kappa = path.point(0.0).kappa_r
    if abs(kappa) < KAPPA_STRAIGHT:  # a spline's straight is not exactly 0
        raise ConfigError(f"rwd-drift: the path starts on a straight (|kappa| {abs(kappa):.1e} 1/m at s = 0): this "
                          "controller holds the drift equilibrium of the circle it starts on; start the path in its turn")
    omega = kappa * v
    model = RwdDriftModel(veh, cfg.controller.tire)
    fx_max = cfg.controller.params.fx_margin * veh.mu * veh.Fz_r
    if model.search_drift_equilibrium(omega, v, math.radians(cfg.mpc.delta_max), fx_max) is None:
        raise ConfigError(no_equilibrium_message(veh, v, omega))


RWD_COLUMNS = (
    Column("beta_eq", "rad", "sideslip of the drift equilibrium the controller holds"),
    Column("delta_eq", "rad", "front steering of that equilibrium"),
    Column("FXr_eq", "N", "rear drive force of that equilibrium"),
    next(c for c in FORCE_COMMAND_COLUMNS if c.name == "FXr_cmd"),
)
"""The columns rwd-drift writes beyond the reference's."""


@CONTROLLERS.register("rwd-drift", RwdDriftParams, columns=(*REFERENCE_COLUMNS, *RWD_COLUMNS), capabilities=("rwd-fws-drift",),
                      sections=("mpc.T", "mpc.k1", "mpc.k2", "mpc.delta_max", "scenario"),
                      doc="not in the paper: RWD-FWS drift by the drift equilibrium of a friction-circle rear axle "
                          "(front steer, rear drive force) with LQR and integral action about it")
def build_rwd_drift(cfg: Config, params: RwdDriftParams, path: ReferencePath) -> RwdDriftController:
    require_rwd_belief(cfg.controller.vehicle, "rwd-drift")  # before the equilibrium, which assumes it
    check_drift_equilibrium(cfg, path)
    return RwdDriftController(cfg, path, params)
