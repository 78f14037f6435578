"""The paper's hierarchical drift controller: tracking errors -> MPC (upper) -> inverse tire (lower).

Registered as controller kind ``paper``. Its model of the vehicle is the belief
``cfg.controller.vehicle`` / ``cfg.controller.tire``; its parameters are [mpc] and
[allocation].
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from driftlab.config import Config, MPCParams, Params, param
from driftlab.control import CONTROLLERS
from driftlab.control.allocation import A_FZ_F, A_FZ_R, A_IZ, A_LF, A_LR, A_MASS, A_MU, AxleSteering, allocate_at, \
    allocation_params, allocation_state
from driftlab.control.base import FORCE_COMMAND_COLUMNS
from driftlab.control.mpc import NU, DisturbanceEstimator, HorizonReference, LTVMPC, MPCSolution
from driftlab.control.reference import REFERENCE_COLUMNS, Reference, ReferencePoint
from driftlab.drivetrain import drivetrain_of
from driftlab.kernels import jit
from driftlab.models.loads import axle_loads
from driftlab.models.tracking import ERROR_NAMES, ERROR_NAMES_BETA, INPUT_NAMES, U_FXF, U_FXR, U_FYF, U_FYR
from driftlab.paths import ReferencePath
from driftlab.paths.speed import start_acceleration, starts_in_corner
from driftlab.registry import Column
from driftlab.signals import ActuatorCommand, BodyForces, ControlOutput, FrictionEstimate, Measurement, check_measurement
from driftlab.tires.axle import axle_force, lateral

AXLES = (("front", U_FXF, U_FYF), ("rear", U_FXR, U_FYR))
"""(name, FX index, FY index) of each axle in the MPC's input vector."""
COMMAND_COLUMNS = tuple(f"{n}_cmd" for n in INPUT_NAMES)
MPC_COLUMNS = (
    *FORCE_COMMAND_COLUMNS,
    Column("qp_status", "-", "QP exit flag: 1 solved (the unconstrained shortcut or DAQP); < 0 failed"),
    Column("qp_iterations", "-", "DAQP's active-set iterations (0 on the shortcut)"),
    Column("nr_converged_f", "-", "1 if the front axle's Newton-Raphson (Algorithm 1) converged"),
    Column("nr_converged_r", "-", "1 if the rear axle's Newton-Raphson converged"),
    Column("time_tracking_us", "us", "wall time of the tracking stage (profiling: driftlab bench only)"),
    Column("time_linearize_condense_us", "us", "wall time of linearizing and condensing (profiling)"),
    Column("time_qp_us", "us", "wall time of DAQP when the shortcut declined (profiling)"),
    Column("time_newton_raphson_us", "us", "wall time of the lower layer (profiling)"),
)
"""The columns of the paper's hierarchy beyond the reference's: its MPC, its lower layer, its stage times."""


class ControlStep(NamedTuple):
    """Everything one controller step produced, by name. Inside the step (:meth:`HierarchicalController._advance`)
    each axle's result is the plain tuple (delta, torque, iterations, converged) of :class:`AxleSteering`, built as
    one only by :meth:`~HierarchicalController.step_detail` (the step stays cheap)."""

    command: ActuatorCommand
    """Steering angles and axle torques sent to the plant."""
    u_cmd: np.ndarray
    """Commanded body-frame axle forces (FXf, FXr, FYf, FYr), N."""
    errors: np.ndarray
    """(e_d, e_phi, e_v, e_omega) at this step (and e_beta for the sideslip controller)."""
    omega_r: float
    """Yaw-rate reference of eq. 9, rad/s."""
    s: float
    """Arc length of the projection point, m."""
    kappa_r: float
    """Reference curvature there, 1/m."""
    v_r: float
    """Reference speed tracked (e_v = v - v_r), m/s."""
    mpc: MPCSolution
    front: AxleSteering | tuple
    """Algorithm 1's result for the front axle."""
    rear: AxleSteering | tuple
    """And for the rear axle."""
    stage_s: tuple[float, float, float, float]
    """Wall time of (tracking, linearize + condense, QP, Newton-Raphson), s; zeros unless profiling."""


@dataclass(frozen=True)
class PaperControllerParams(Params):
    """The paper's controller: its parameters are [mpc] and [allocation]; the keys here are options
    that are not in the paper, off by default."""

    SECTION = "controller"

    preview: bool = param(False, "-", "not in the paper (which freezes kappa_r over the horizon): the MPC sees the "
                          "curvature at s + v_r j T and the matching yaw-rate reference at each predicted step j")
    saturation: str = param("projected", "-", "torque of an axle at its steering limit, which the paper leaves open: "
                            "projected (the default; not in the paper: eq. 20 of the commanded force projected onto the "
                            "forces the axle can deliver at the limit, eq. 2's lateral force within the friction circle "
                            "mu Fz, as Algorithm 1 holds F_y within mu F_z; the default because it holds the spiral on "
                            "the double-track plant while circle30 stays inside the paper's bounds and every circle30 "
                            "reproduction unchanged, issue 10 item 4, docs/paper-gaps.md) | command (eq. 20 of the "
                            "commanded force as written, even outside the friction circle) | delivered-lateral (not in "
                            "the paper: the commanded body FX with the lateral force the tire delivers at the limit)",
                            choices=("command", "delivered-lateral", "projected"))
    h_cg: float = param(0.0, "m", "not in the paper (whose axle loads are static): the belief's CG height for "
                        "longitudinal load transfer, the axle loads m (g b -+ a_x h) / L at a_x of the last step's "
                        "command in the friction octagon and the lower layer each step (docs/derivations.md eq. "
                        "17.1-17.3); 0: the paper's static loads, bit for bit", ge=0, le=10)


class HierarchicalController:
    """The paper's controller (eq. 4-20). Build once per run; call :meth:`step` every ``T`` seconds.

    ``profile=True`` adds the wall time of each stage to the diagnostics (``driftlab bench``). ``preview`` and
    ``saturation`` not given take :class:`PaperControllerParams`' defaults (the registered kind's); ``mpc``: [mpc]
    as the kind reads it (None: ``cfg.mpc``); ``q``: the output weights (None: ``mpc.Q``); ``h_cg``: the belief's
    CG height, m (not in the paper; 0, the default, the paper's static axle loads; :meth:`set_acceleration`).
    """

    name = "paper"

    def __init__(self, cfg: Config, path: ReferencePath, profile: bool = False, preview: bool | None = None,
                 mpc: MPCParams | None = None, q=None, saturation: str | None = None, h_cg: float | None = None):
        defaults = PaperControllerParams()  # the defaults live there only
        preview = defaults.preview if preview is None else preview
        saturation = defaults.saturation if saturation is None else saturation
        self.h_cg = defaults.h_cg if h_cg is None else float(h_cg)
        self.cfg = cfg
        self.path = path
        self._v_min = cfg.limits.v_min  # a state at or below it is refused (check_measurement)
        self.reference = Reference.of(cfg, path)  # speed, curvature, drift and yaw rate ahead: shared by every kind
        self.vehicle = cfg.controller.vehicle  # belief, not truth
        self.tire = cfg.controller.tire
        self.mp = cfg.mpc if mpc is None else mpc
        self.T = self.mp.T
        self.profile = profile
        self.preview = preview
        self._saturation_code = SATURATION_CODES[saturation]  # controller.saturation, as the kernel takes it
        self.mpc = LTVMPC(self.mp, self.vehicle, q)
        self.error_names = ERROR_NAMES if self.mpc.nx == len(ERROR_NAMES) else ERROR_NAMES_BETA
        self.estimator = DisturbanceEstimator(self.mp.compensation, self.mp.T, self.mp.lp_tau, self.mpc.nx)
        self.delta_max = math.radians(self.mp.delta_max)
        self._at_limit = self.delta_max - AT_LIMIT_TOL  # |delta| at or above this: the axle is at its steering limit
        self.drivetrain = drivetrain_of(self.vehicle)  # belief: the actuators the controller thinks there are
        self._alloc_par = allocation_params(self.vehicle, self.tire, cfg.allocation, self.delta_max)
        self.mu = self.vehicle.mu
        """The road mu the controller uses on this step: the belief's, or an online estimate it was handed (kind
        ``friction``, not in the paper: the estimate's owner is the estimator; see :meth:`set_road_mu`)."""
        self._half_step = 0.0  # the lower layer on the measurement (Algorithm 1); see _allocation_state
        self._axle_tires = (self.tire.axle_tire(False), self.tire.axle_tire(True))  # (kind, p1, p2) per axle
        self._loads = (self.vehicle.Fz_f, self.vehicle.Fz_r)
        self._full = self.drivetrain.full
        self._complete = (self.drivetrain.complete(0), self.drivetrain.complete(1))
        self._diag_keys = (*self.error_names, *COMMAND_COLUMNS, "omega_r", "kappa_r", "s_path", "v_ref", "qp_status",
                           "qp_iterations", "nr_converged_f", "nr_converged_r", *self.REFERENCE_NAMES)
        self.reset()

    def reset(self) -> None:
        if self.mu != self.vehicle.mu:  # back to the belief's mu where an estimate had moved it
            self.set_road_mu(self.vehicle.mu)
        self.u_prev = self.start_forces()
        if self.h_cg > 0.0:  # not in the paper: the loads of the start's forces
            self.set_acceleration(self.command_acceleration(self.u_prev))
        self._settle = starts_in_corner(self.path)  # (P15): d_k of the corner the run starts in, at the first step
        self.s = 0.0
        self.estimator.reset()
        self.mpc.reset()
        self.nr_failures = 0
        self._iterations: list[int] = []

    def start_forces(self) -> np.ndarray:
        """The axle forces (FXf, FXr, FYf, FYr) the run starts with, N: none (the paper's start), or on a planned
        path the plan's steady corner in the belief (docs/paths.md, eq. P15; not in the paper): F_Y = m v² kappa
        split for no yaw moment, F_Yf = F_Y b / L, F_Yr = F_Y a / L, and F_X = m a_x of the plan, half per axle."""
        u = np.zeros(NU)
        if starts_in_corner(self.path):
            veh, v = self.vehicle, self.reference.speed(0.0)
            f_y = veh.m * v * v * self.reference.kappa(0.0)
            u[U_FYF], u[U_FYR] = f_y * veh.b / (veh.a + veh.b), f_y * veh.a / (veh.a + veh.b)
            u[U_FXF] = u[U_FXR] = 0.5 * veh.m * start_acceleration(self.path)
        return u

    def set_road_mu(self, mu: float) -> None:
        """Not in the paper: use road mu ``mu`` from this step on, in the friction octagon (eq. 12), the lower layer
        (Algorithm 1's clamp and inverse tire, eq. 15-16) and the saturated-axle and anti-windup forces (eq. 2).
        A :class:`FrictionEstimate` handed to :meth:`step` calls it with its ``mu``."""
        self.mu = float(mu)
        self._alloc_par[A_MU] = self.mu
        self.mpc.set_mu(self.mu)

    def command_acceleration(self, u: np.ndarray) -> float:
        """Not in the paper: the body x acceleration a_x = (FXf + FXr) / m (m/s^2) of eq. 1 under axle forces ``u``
        (N) in the belief: what the load transfer of eq. 17.2 is taken at."""
        return float(u[U_FXF] + u[U_FXR]) / self.vehicle.m

    def set_acceleration(self, a_x: float) -> None:
        """Not in the paper (``h_cg`` > 0): the belief's axle loads at body acceleration ``a_x`` (m/s^2), eq. 17.1,
        from this step on, in every place the step uses them (eq. 17.3): the friction octagon (eq. 12), the lower
        layer's inverse tire and clamp (Algorithm 1), the saturated-axle and anti-windup forces (eq. 2)."""
        veh = self.vehicle
        Fz_f, Fz_r = axle_loads(veh.m, veh.g, veh.a, veh.b, self.h_cg, a_x)
        self._loads = (Fz_f, Fz_r)
        self._alloc_par[A_FZ_F], self._alloc_par[A_FZ_R] = Fz_f, Fz_r
        self.mpc.set_loads(Fz_f, Fz_r)

    @property
    def loads(self) -> tuple[float, float]:
        """The belief's axle loads (F_zf, F_zr) of this step, N: static (the paper) or of eq. 17.2."""
        return self._loads

    def step(self, meas: Measurement) -> ControlOutput:
        a = self._advance(meas)
        forces = a.u_cmd.tolist()
        sol = a.mpc
        diag = dict(zip(self._diag_keys, (*a.errors.tolist(), *forces, a.omega_r, a.kappa_r, a.s, a.v_r,
                                          float(sol.status), float(sol.iterations), float(a.front[3]),
                                          float(a.rear[3]), *self._references_logged())))
        if self.profile:
            for name, sec in zip(("tracking", "linearize_condense", "qp", "newton_raphson"), a.stage_s):
                diag[f"time_{name}_us"] = sec * 1e6
        return ControlOutput(a.command, BodyForces(*forces), diag)

    REFERENCE_NAMES: tuple[str, ...] = ()
    """References beyond eq. 9's omega_r logged each step (none for the paper's controller)."""

    def _references_logged(self) -> tuple[float, ...]:
        """The values of :attr:`REFERENCE_NAMES` at this step."""
        return ()

    def summary(self) -> dict:
        its = self._iterations
        return {"qp_failures": int(self.mpc.failures), "qp_soft_solves": int(self.mpc.soft_solves),
                "qp_iterations_median": float(np.median(its)) if its else None,
                "nr_nonconverged": int(self.nr_failures), "failed_steps": int(self.mpc.failures),
                "compensation": self.mp.compensation,
                **{f"qp_route_{k}": int(v) for k, v in self.mpc.qp_routes.items()}}

    def horizon_prediction(self) -> tuple[tuple[str, ...], np.ndarray] | None:
        pred = self.mpc.last_prediction
        return None if pred is None else (self.error_names, pred)

    def qp_data(self):
        """(H, f, A, blower, bupper) of the last step's QP (for solver benchmarks)."""
        return self.mpc.qp_data()

    def step_detail(self, meas: Measurement) -> ControlStep:
        """One step with everything it computed (:meth:`step` returns the command and a flat digest)."""
        a = self._advance(meas)
        return a._replace(front=AxleSteering(*a.front), rear=AxleSteering(*a.rear))

    def _advance(self, meas: Measurement) -> ControlStep:
        """One step: what it computed, by name (:class:`ControlStep`)."""
        check_measurement(meas, self._v_min)
        clock = time.perf_counter if self.profile else _no_clock
        t0 = clock()
        if isinstance(meas, FrictionEstimate) and meas.mu != self.mu:  # an online mu (not in the paper)
            self.set_road_mu(meas.mu)
        if self.h_cg > 0.0:  # eq. 17.2 (not in the paper): the loads under the command applied over the last step
            self.set_acceleration(self.command_acceleration(self.u_prev))
        veh, mp = self.vehicle, self.mp
        ref = self.reference.at(meas, self.s)  # a path's speed profile (waypoint files) wins over [scenario] v_ref
        self.s = ref.s
        ref = self._limit_reference(ref)
        v_r = ref.v_r
        x, omega_r, horizon = self._tracking(meas, ref)
        d = self.estimator.update(x)
        if self._settle:  # (P15): what the model misses of the steady corner, x = 0 staying 0 under u_prev
            self._settle = False
            self.mpc.solve(x, self.u_prev, meas.beta, meas.v, ref.kappa_r, v_r, d, omega_r, horizon)  # its model
            self.estimator.start_at(-self.mpc.nominal_next(np.zeros_like(x), self.u_prev))
            d = self.estimator.update(x)
        t1 = clock()
        sol = self.mpc.solve(x, self.u_prev, meas.beta, meas.v, ref.kappa_r, v_r, d, omega_r, horizon)
        t2 = clock()
        self.estimator.remember_prediction(sol.x_next_nominal)
        self._iterations.append(sol.iterations)
        u = sol.u  # the MPC's command: logged as F*_cmd even when anti-windup changes u_prev
        self.u_prev = u
        # eq. 3 at _allocation_state, then Algorithm 1 for both axles
        theta_f, theta_r, df, tf, itf, cf, dr, tr, itr, cr = allocate_at(u, meas.beta, meas.omega, meas.v,
                                                                        self._half_step, self._alloc_par)
        theta = (theta_f, theta_r)
        loads = self._loads
        steer = [(df, tf, itf, cf), (dr, tr, itr, cr)]
        full = self._full
        if self._saturation_code:  # not in the paper: an axle at its steering limit gets another torque
            at_limit = self._at_limit
            for rear, (_, ix, iy) in enumerate(AXLES):
                delta, torque, its, conv = steer[rear]
                if abs(delta) >= at_limit:
                    steer[rear] = (delta, self.saturated_torque(delta, torque, u[ix], u[iy], theta[rear], loads[rear],
                                                                rear), its, conv)
        if not full:  # not in the paper: only the actuators of the drivetrain (docs/drivetrains.md)
            axles = [self.drivetrain.restrict(rear, AxleSteering(*st)) for rear, st in enumerate(steer)]
            steer = [(st.delta, st.torque, st.iterations, st.converged) for st in axles]
        front, rear_s = steer
        self.nr_failures += (not front[3]) + (not rear_s[3])
        t3 = clock()
        if mp.anti_windup or not full:
            # Not in the paper: remember what the tires can deliver at the steering actually
            # commanded (saturated or not), so the incremental MPC does not integrate an
            # unattainable force through its u_prev (docs/paper-gaps.md, "wind-up"); likewise
            # on an axle lacking an actuator, whose force is confined to the lower layer's
            # feasible set (docs/drivetrains.md)
            at_limit = self._at_limit
            windup = mp.anti_windup
            held = ((windup and abs(front[0]) >= at_limit) or not self._complete[0],
                    (windup and abs(rear_s[0]) >= at_limit) or not self._complete[1])
            if held[0] or held[1]:  # otherwise u_prev and the nominal prediction stand as the MPC left them
                delivered = u.copy()
                for rear, (_, ix, iy) in enumerate(AXLES):
                    if held[rear]:
                        delta, torque = steer[rear][0], steer[rear][1]
                        kind, B, C = self._axle_tires[rear]
                        delivered[ix], delivered[iy], _ = axle_force(kind, delta, torque, theta[rear] - delta,
                                                                     loads[rear], self.mu, B, C, veh.r)
                self.u_prev = delivered
                # d_k must compare with what the model was told was applied (eq. 17)
                self.estimator.remember_prediction(self.mpc.nominal_next(x, delivered))
        cmd = ActuatorCommand(front[0], rear_s[0], front[1], rear_s[1])
        qp = sol.qp_seconds if self.profile else 0.0
        # in ControlStep's field order (keywords cost a microsecond per step)
        return ControlStep(cmd, sol.u, x, omega_r, ref.s, ref.kappa_r, v_r, sol, front, rear_s,
                       (t1 - t0, t2 - t1 - qp, qp, t3 - t2))

    def _allocation_state(self, meas: Measurement, u: np.ndarray) -> tuple[float, float, float]:
        """(beta, omega, v) at which the lower layer evaluates eq. 3 under the command ``u``: the measurement
        (Algorithm 1), or moved to the middle of the held step when ``_half_step`` is not 0 (:func:`allocation_state`)."""
        par = self._alloc_par
        return allocation_state(meas.beta, meas.omega, meas.v, np.asarray(u, dtype=float), self._half_step, par[A_MASS],
                                par[A_IZ], par[A_LF], par[A_LR])

    def saturated_torque(self, delta: float, torque: float, FX: float, FY: float, theta: float, Fz: float,
                         rear: int) -> float:
        """Not in the paper: the torque, N m, of an axle steered at ``delta`` (rad) under ``saturation``
        (docs/paper-gaps.md, "wind-up"), from the commanded body force (FX, FY), N, and the lateral force the tire
        delivers there (eq. 2 at the axle's velocity angle ``theta``, rad, and load ``Fz``, N, of the belief).
        ``delivered-lateral``: the torque that gives the commanded body FX together with that lateral force.
        ``projected``: eq. 20's torque of the commanded force projected onto the forces the axle can deliver at
        the limit (:func:`projected_wheel_fx`). Off the steering limit, or with ``command``, ``torque`` (eq. 20's)."""
        veh = self.vehicle
        kind, B, C = self._axle_tires[rear]
        return saturated_axle_torque(self._saturation_code, delta, torque, FX, FY, theta, Fz, self.mu, B, C,
                                     veh.r, self.delta_max, kind)

    def _limit_reference(self, ref: ReferencePoint) -> ReferencePoint:
        """The reference point this step tracks: ``ref`` as the path gives it (kind sideslip-mpc may lower its speed
        under an online mu; not in the paper)."""
        return ref

    def _tracking(self, meas: Measurement, ref: ReferencePoint) -> tuple[np.ndarray, float, HorizonReference | None]:
        """Error state (eq. 4-5) at the reference point ``ref`` (its e_phi of eq. 4, omega_r of eq. 9), the yaw-rate
        reference, and the references ahead (None: frozen, the paper)."""
        v_r, omega_r = ref.v_r, ref.omega_r
        x = np.array((ref.e_d, ref.e_phi, meas.v - v_r, meas.omega - omega_r))
        n = self.mp.Np + 1
        # not in the paper: a path's speed plan ahead (eq. P8), also without the curvature preview (under ZOH frozen)
        v_seq = self.reference.speed_ahead(ref.s, v_r, n) if self.preview or self.mp.discretization == "euler" else None
        if not self.preview and v_seq is None:
            return x, omega_r, None
        # eq. 9's feed-forward part follows the curvature ahead; its feedback part stays frozen
        kappa = self.reference.kappa_ahead(ref.s, v_r, n) if self.preview else np.full(n, ref.kappa_r)
        omega_h = self.reference.yaw_rate_ahead(ref, kappa, v_seq) if self.preview else np.full(n, omega_r)
        return x, omega_r, HorizonReference(kappa, omega_h, v_r=v_seq)


AT_LIMIT_TOL = 1e-9
"""An axle steered within this (rad) of delta_max is at its steering limit (Algorithm 1 saturates it there)."""
SATURATION_CODES = {"command": 0, "delivered-lateral": 1, "projected": 2}
"""``controller.saturation`` as the code :func:`saturated_axle_torque` takes."""


@jit
def saturated_axle_torque(mode: int, delta: float, torque: float, FX: float, FY: float, theta: float, Fz: float,
                          mu: float, B: float, C: float, r: float, delta_max: float, kind: int) -> float:
    """:meth:`HierarchicalController.saturated_torque` compiled: ``mode`` a :data:`SATURATION_CODES` value, the axle's
    tire (mu, B, C; ``kind`` its code, :mod:`driftlab.tires.axle`) and wheel radius ``r`` (m) of the belief,
    ``delta_max`` (rad). The Fiala tyre's lateral force is taken at zero drive (its chord, as eq. 2's)."""
    if mode == 0 or abs(delta) < delta_max - AT_LIMIT_TOL:
        return torque
    fy_wheel = lateral(kind, theta - delta, Fz, mu, B, C, 0.0)  # eq. 2 at the saturated steering
    if mode == 2:
        return r * projected_wheel_fx(FX, FY, delta, fy_wheel, mu * Fz)
    # body FX = Fx cos(delta) - Fy sin(delta) (eq. 17 inverted), solved for the wheel's Fx
    return r * (FX + fy_wheel * math.sin(delta)) / math.cos(delta)


@jit
def projected_wheel_fx(FX: float, FY: float, delta: float, fy_wheel: float, cap: float) -> float:
    """Not in the paper (``saturation = "projected"``): the wheel-frame Fx, N, of the point nearest the commanded
    body force (FX, FY), N, among the forces an axle steered at ``delta`` (rad) can deliver while keeping eq. 2's
    lateral force ``fy_wheel`` at the limit: wheel Fx free within the friction circle ``cap`` = mu Fz, N. (A tire
    asked for more also reaches the circle's arcs past the chord's ends, with less lateral force; the chord is
    kept, as Algorithm 1 clips only F_y.)

    Those forces are a chord of the circle along the wheel's x axis; the nearest point of the chord is the
    command's wheel Fx (eq. 20's, FX cos delta + FY sin delta) clipped to the chord's half length
    sqrt(cap^2 - fy_wheel^2). Inside the chord eq. 20's torque is kept; past it eq. 20 asks the tire for a force
    outside its friction circle, which costs it lateral force as well (docs/paper-gaps.md, issue 10 item 4)."""
    half = math.sqrt(max(cap * cap - fy_wheel * fy_wheel, 0.0))
    fx = FX * math.cos(delta) + FY * math.sin(delta)
    return min(max(fx, -half), half)


def _no_clock() -> float:
    return 0.0


@CONTROLLERS.register("paper", PaperControllerParams, columns=(*REFERENCE_COLUMNS, *MPC_COLUMNS),
                      sections=("mpc", "allocation", "scenario"), capabilities=("online-mu",),
                      doc="the paper's hierarchical LTV-MPC (eq. 10-18) with the inverse-tire lower layer (Algorithm 1, eq. 19-20)")
def build_paper_controller(cfg: Config, params: PaperControllerParams, path: ReferencePath) -> HierarchicalController:
    return HierarchicalController(cfg, path, preview=params.preview, saturation=params.saturation, h_cg=params.h_cg)
