"""Upper layer: incremental linear time-varying MPC (eq. 10-14, 17-18).

Augmented state ``x_bar = (x, u_prev)`` (8), input increment ``du`` (4)::

    x_bar[k+1] = A_bar x_bar[k] + B_bar du[k],   A_bar = [[A, B], [0, I]],  B_bar = [[B], [I]]
    y[k] = C x_bar[k],  C = [I 0]                                           (eq. 10)

Condensed over Np steps with Nc free increments (eq. 11): ``Y = Psi x_bar + Theta dU``.
Writing S_j = sum_{i<j} A^i, the blocks have closed forms used here:
C A_bar^j = [A^j, S_j B] and C A_bar^i B_bar = S_{i+1} B.

Cost (eq. 12) with Y_ref = 0 (all errors to zero)::

    J = || Y + D ||_Qbar^2 + || dU ||_Rbar^2  ->  H = 2 (Theta' Qbar Theta + Rbar),
    f = 2 Theta' Qbar (Psi x_bar + D_corr)                                   (eq. 13, 18)

Constraints (eq. 13): each increment within +-dF_max T, and at every control step
j < Nc each axle's body force (u_prev + sum of increments) inside the friction
octagon ``|n_k . (FX, FY)| <= r`` for the four directions n_k at 0, 45, 90, 135 deg.

The QP is dense, 4 Nc variables. Not in the paper: its unconstrained minimizer is tried first
and taken when it meets every constraint (then it is the exact optimum,
:mod:`driftlab.kernels.qp`); otherwise DAQP (dual active set), set up once and updated with
warm start, solves it and its exit flag is checked. ``qp_routes`` counts each route.

H and f are formed by the backward recursion of :mod:`driftlab.kernels.condense` (compiled),
equal to the explicit 2 (Theta' Qbar Theta + Rbar) and 2 Theta' Qbar (Psi x_bar + D_corr).

Not in the paper: a :class:`HorizonReference` (preview) makes the model time-varying over
the horizon, x[j+1] = A_j x[j] + B u[j] + c_j, with A_j at the curvature kappa_j the
vehicle is predicted to reach and c_j holding the known moves of the references; the
condensing is then the exact recursion of :func:`driftlab.kernels.qp.mpc_step` (docs/derivations.md,
section 8). Without it the paper's frozen form and its closed-form blocks are used. The error
state may have a fifth entry, e_beta (the sideslip-reference controller, ``nx = 5``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import daqp
import numpy as np

from driftlab.config import MPCParams, VehicleParams
from driftlab.errors import ConfigError
from driftlab.kernels import jit
from driftlab.kernels.condense import one_step, predict
from driftlab.kernels.qp import (F_A_IEQ, F_A_SEQ, F_BD, F_BLOWER, F_BUPPER, F_C_SEQ, F_DU_MAX, F_F, F_FREE, F_GAMMA_POW,
                                 F_GAMMA_ZOH, F_H, F_KEY, F_OCT_N, F_OCT_RADIUS, F_PARAMS, F_QBAR, F_RBAR, F_ROW_END, F_U,
                                 F_X_NEXT, F_Z, K_VALID, L_OFFSETS, N_PARAMS, NU_AXLES, NX_PAPER, P_A, P_AFFINE, P_B, P_IZ,
                                 P_KAPPA_SIGN, P_MASS, P_T, P_ZOH, step_kernel, workspace_layout, workspace_shapes)
from driftlab.models.tracking import E_PHI, U_FXF, U_FXR, U_FYF, U_FYR, kappa_sq_sign_of, state_matrix

NX = NX_PAPER
"""Error states of the paper's model (the sideslip controller has NX + 1)."""
NU = NU_AXLES
OCTAGON_ANGLES = (0.0, 0.25 * math.pi, 0.5 * math.pi, 0.75 * math.pi)
AXLE_INPUTS = ((U_FXF, U_FYF), (U_FXR, U_FYR))
"""(FX index, FY index) of the front and the rear axle."""
_FLOAT = np.dtype(float)
"""float64: the arrays solve() passes to the kernel without converting them."""


@dataclass
class MPCSolution:
    """One solve of the upper layer."""

    du: np.ndarray
    """First increment applied, (dFXf, dFXr, dFYf, dFYr), N."""
    u: np.ndarray
    """Commanded body-frame axle forces u_prev + du, N."""
    status: int
    """DAQP exit flag (1 optimal; < 0 failure)."""
    ok: bool
    """True when the QP solved; False means the fallback (hold u_prev) was used."""
    iterations: int
    """Active-set iterations."""
    x_next_nominal: np.ndarray
    """The nominal model's next error state A_d x + B_d u (+ affine term), without d: for eq. 17."""
    qp_seconds: float = 0.0
    """Wall time of DAQP (update and solve, and the soft retry if any) when the shortcut declined, s; the
    shortcut itself runs inside the condensing kernel."""


@dataclass(frozen=True)
class HorizonReference:
    """The references ahead over the horizon (preview; not in the paper). Step j maps x[j] to x[j+1].

    Arrays of ``Np + 1`` entries, index j = 0 the current step.
    """

    kappa: np.ndarray
    """Path curvature at the arc length the vehicle is predicted to reach at step j, 1/m (A_j, c_j)."""
    omega_r: np.ndarray
    """Yaw-rate reference at step j, rad/s; its moves enter the e_omega row as -(omega_r[j+1] - omega_r[j])."""
    beta_ref: np.ndarray | None = None
    """Sideslip reference at step j, rad (five-state model only); moves enter the e_beta row likewise."""
    u_tail: np.ndarray | None = None
    """Not in the paper: known moves of the input past the control horizon, shape (Np, NU), N: u[j] = u[Nc-1] +
    u_tail[j] for j >= Nc instead of the held u[Nc-1] (rows j < Nc are zero); they enter c_j as B_d u_tail[j]."""
    v_r: np.ndarray | None = None
    """Not in the paper: the planned speed at step j, m/s (a path's speed plan, :meth:`Reference.speed_ahead`): A_j and
    c_j at v_r[j], its moves on the e_v row as -(v_r[j+1] - v_r[j]) (docs/paths.md, eq. P8-P9); None: v_r frozen."""


class DisturbanceEstimator:
    """Error compensation (eq. 17-18): d_k from the measured state minus the nominal one-step prediction.

    ``mode``: ``none`` (d = 0), ``direct`` (raw d_k, no attenuation: gamma = 1),
    ``filtered`` (first-order low-pass with time constant ``lp_tau``, then gamma).
    """

    def __init__(self, mode: str, T: float, lp_tau: float, nx: int = NX):
        self.mode = mode
        self.nx = nx
        self.alpha = math.exp(-T / lp_tau) if lp_tau > 0 else 0.0
        self.reset()

    def reset(self) -> None:
        self.d_raw = np.zeros(self.nx)
        self.d_hat = np.zeros(self.nx)
        self._predicted: np.ndarray | None = None

    def start_at(self, d: np.ndarray) -> None:
        """Start from the disturbance ``d`` (raw and filtered) instead of zero: a run started in a steady state
        (docs/paths.md, eq. P15; not in the paper)."""
        self.d_raw[:] = d
        self.d_hat[:] = d

    def update(self, x_measured: np.ndarray) -> np.ndarray:
        """Take the measured error state; return the disturbance to feed the prediction."""
        if self._predicted is not None:  # d_raw, d_hat overwritten in place (no arrays handed back by the kernel)
            estimate(np.asarray(x_measured, dtype=float), self._predicted, self.alpha, self.d_raw, self.d_hat)
        if self.mode == "none":
            return np.zeros(self.nx)
        return self.d_raw if self.mode == "direct" else self.d_hat

    def remember_prediction(self, predicted_next: np.ndarray) -> None:
        """The nominal model's x[k+1] = A x[k] + B u[k] (+ affine term if used), without d."""
        self._predicted = predicted_next


@jit
def estimate(x_measured: np.ndarray, predicted: np.ndarray, alpha: float, d_raw: np.ndarray, d_hat: np.ndarray) -> None:
    """d_k = measured - predicted with e_phi's difference wrapped to [-pi, pi) (eq. 17) into ``d_raw``, and its
    low-pass alpha d_hat + (1 - alpha) d_k into ``d_hat``."""
    for r in range(d_raw.shape[0]):
        d_raw[r] = x_measured[r] - predicted[r]
    d_raw[E_PHI] = (d_raw[E_PHI] + math.pi) % (2.0 * math.pi) - math.pi
    for r in range(d_hat.shape[0]):
        d_hat[r] = alpha * d_hat[r] + (1.0 - alpha) * d_raw[r]


class LTVMPC:
    """The trajectory-tracking layer. Build once; call :meth:`solve` every control step.

    ``q``: output weights, one per error state (default ``mpc.Q``, the paper's four); five
    weights make the five-state model with e_beta (not in the paper).
    """

    def __init__(self, mpc: MPCParams, vehicle: VehicleParams, q=None):
        self.p = mpc
        self.veh = vehicle
        Np, Nc = mpc.Np, mpc.Nc
        self.Np, self.Nc = Np, Nc
        self.n = NU * Nc
        q = np.asarray(mpc.Q if q is None else q, dtype=float)
        if len(q) not in (NX, NX + 1):
            raise ConfigError(f"MPC output weights: {NX} or {NX + 1} entries, got {len(q)}")
        self.nx = nx = len(q)
        self.gamma = 1.0 if mpc.compensation == "direct" else mpc.gamma
        T = mpc.T
        self._build_constraints()
        m = self.A_ieq.shape[0]
        self._lay = workspace_layout(Np, Nc, nx, NU, m)
        self._step = step_kernel(nx)
        self._ws = np.zeros(int(self._lay[-1]))
        views = [self._ws[self._lay[L_OFFSETS + k]:self._lay[L_OFFSETS + k + 1]].reshape(sh)
                 for k, sh in enumerate(workspace_shapes(Np, Nc, nx, NU, m))]
        self._view = views
        views[F_QBAR][:] = np.tile(q, Np)
        views[F_RBAR][:] = np.tile(np.asarray(mpc.R, dtype=float), Nc)
        views[F_GAMMA_POW][:] = self.gamma ** np.arange(1, Np + 1)
        views[F_DU_MAX][:] = np.tile([mpc.dFX_max * T, mpc.dFX_max * T, mpc.dFY_max * T, mpc.dFY_max * T], Nc)
        views[F_A_IEQ][:], views[F_OCT_N][:], views[F_OCT_RADIUS][:] = self.A_ieq, self._oct_n, self._oct_radius
        views[F_ROW_END][:] = [np.flatnonzero(row)[-1] + 1 if row.any() else 0 for row in self.A_ieq]  # zeros past it
        self._zoh = mpc.discretization == "zoh"
        par = np.zeros(N_PARAMS)
        par[P_T], par[P_MASS], par[P_IZ], par[P_A], par[P_B] = T, vehicle.m, vehicle.Iz, vehicle.a, vehicle.b
        par[P_KAPPA_SIGN] = kappa_sq_sign_of(mpc.kappa_sq_sign)
        par[P_AFFINE], par[P_ZOH] = float(mpc.affine_term), float(self._zoh)
        views[F_PARAMS][:] = par
        self.qbar, self.rbar, self.du_max = views[F_QBAR], views[F_RBAR], views[F_DU_MAX]
        self._compensate = mpc.compensation != "none"
        self._zoh_key: tuple | None = None
        lay = self._lay
        assert F_U == F_Z + 1 and F_X_NEXT == F_U + 1  # the solution's span below
        self._solution_span = slice(int(lay[L_OFFSETS + F_Z]), int(lay[L_OFFSETS + F_X_NEXT + 1]))
        self._no_d = np.zeros(nx)
        self._no_seq = np.zeros(0)  # the horizon's sequences when the references are frozen
        self._no_tail = np.zeros((0, NU))  # no known input moves past the control horizon
        self._horizon_seen: HorizonReference | None = None  # the last horizon whose own arrays solve passed on
        self.reset()

    def reset(self) -> None:
        """A fresh start: solvers set up again on the next solve (no warm start from a previous run), counters zero."""
        self._solver: daqp.Model | None = None
        self._soft_solver: daqp.Model | None = None
        self.failures = 0
        """QP solves that failed; the last forces were held."""
        self.soft_solves = 0
        """Steps on which the hard QP was infeasible and the softened one was used."""
        self.qp_routes = {"unconstrained": 0, "daqp": 0, "soft": 0}
        """Solves by route: the feasible unconstrained minimizer, DAQP, DAQP with the octagon softened."""
        self._last_dU: np.ndarray | None = None  # the increments of the last solve (last_prediction)
        self._view[F_KEY][K_VALID] = 0.0  # the model over the horizon formed afresh
        self._zoh_key = None

    def _build_constraints(self) -> None:
        Nc = self.Nc
        fac = math.cos(math.pi / 8.0) if self.p.octagon == "inscribed" else 1.0
        radii = (self.veh.mu * self.veh.Fz_f * fac, self.veh.mu * self.veh.Fz_r * fac)
        rows, dirs, radius, loads = [], [], [], []
        for j in range(Nc):
            for axle, (ix, iy) in enumerate(AXLE_INPUTS):
                for th in OCTAGON_ANGLES:
                    n_u = np.zeros(NU)  # the face normal acting on one step's input
                    n_u[ix], n_u[iy] = math.cos(th), math.sin(th)
                    # the force at step j is u_prev + du_0 + ... + du_j
                    rows.append(np.concatenate((np.tile(n_u, j + 1), np.zeros(NU * (Nc - j - 1)))))
                    dirs.append(n_u)
                    radius.append(radii[axle])
                    loads.append((self.veh.Fz_f, self.veh.Fz_r)[axle])
        self.A_ieq = np.array(rows)
        self._oct_radius = np.array(radius)
        self._oct_load = np.array(loads)  # each row's axle load, N: the octagon of another mu (set_mu)
        self._oct_rear = np.array([axle == 1 for _ in range(Nc) for axle in range(2) for _ in OCTAGON_ANGLES])
        self._oct_mu = self.veh.mu
        self._oct_fac = fac
        self._oct_n = np.array(dirs)  # maps u_prev to n . u_prev per row

    @property
    def octagon_radius(self) -> np.ndarray:
        """A copy of the friction octagon's face distances (eq. 12), one per constraint row, N."""
        return self._view[F_OCT_RADIUS].copy()

    def set_mu(self, mu: float) -> None:
        """The friction octagon (eq. 12) of road mu ``mu`` from the next solve on (an online estimate; not in the
        paper, whose octagon is fixed by the belief's mu)."""
        self._oct_mu = mu
        self._view[F_OCT_RADIUS][:] = mu * self._oct_load * self._oct_fac

    def set_loads(self, Fz_f: float, Fz_r: float) -> None:
        """The friction octagon (eq. 12) on axle loads ``Fz_f``, ``Fz_r`` (N) from the next solve on, at the road mu
        last set (not in the paper, whose loads are static: the belief's load transfer, docs/derivations.md eq.
        17.1-17.3); the same loads on every step of the horizon."""
        self._oct_load[self._oct_rear] = Fz_r
        self._oct_load[~self._oct_rear] = Fz_f
        self.set_mu(self._oct_mu)

    def _zoh_model(self, kappa_r: float, v_r: float) -> None:
        """Under ZOH: A_d = e^{A T} repeated over the horizon and Gamma = int_0^T e^{As} ds into the workspace,
        formed once per (kappa_r, v_r); the kernel then forms W again (on the spiral, every step)."""
        key = (kappa_r, v_r)
        if key == self._zoh_key:
            return
        from scipy.linalg import expm

        nx = self.nx
        M = np.zeros((2 * nx, 2 * nx))
        M[:nx, :nx] = state_matrix(v_r, kappa_r, self.p.kappa_sq_sign, nx)
        M[:nx, nx:] = np.eye(nx)
        E = expm(M * self.p.T)
        self._view[F_A_SEQ][:] = E[:nx, :nx]
        self._view[F_GAMMA_ZOH][:] = E[:nx, nx:]
        self._view[F_KEY][K_VALID] = 0.0
        self._zoh_key = key

    def solve(self, x: np.ndarray, u_prev: np.ndarray, beta: float, v: float, kappa_r: float, v_r: float,
              d: np.ndarray, omega_r: float | None = None, horizon: HorizonReference | None = None) -> MPCSolution:
        """One control step.

        Parameters
        ----------
        x : error state (e_d, e_phi, e_v, e_omega[, e_beta]), SI units.
        u_prev : body-frame axle forces applied over the last step (FXf, FXr, FYf, FYr), N.
        beta, v : measured sideslip (rad) and speed (m/s), frozen over the horizon (eq. 8).
        kappa_r, v_r : reference curvature (1/m) and speed (m/s) at the projection point (eq. 7).
        d : disturbance estimate on x, one step (eq. 17); zeros for no compensation.
        omega_r : yaw-rate reference, rad/s (needed by the five-state model's affine term).
        horizon : the references ahead (preview, not in the paper); None freezes them (the paper).
        """
        kappa, omega_seq, beta_seq, u_tail, v_seq = self._horizon_inputs(horizon, kappa_r, v_r)
        use_d = d is not None and self._compensate
        # float arrays as they come (the controller's own), anything else converted
        if type(x) is not np.ndarray or x.dtype is not _FLOAT:
            x = np.asarray(x, dtype=float)
        if type(u_prev) is not np.ndarray or u_prev.dtype is not _FLOAT:
            u_prev = np.asarray(u_prev, dtype=float)
        if not use_d:
            d = self._no_d
        elif type(d) is not np.ndarray or d.dtype is not _FLOAT:
            d = np.asarray(d, dtype=float)
        ok = self._step(self._ws, self._lay, x, u_prev, d, use_d,
                        beta, v, v_r, kappa_r, 0.0 if omega_r is None else omega_r, kappa, omega_seq, beta_seq,
                        horizon is not None, u_tail, v_seq)
        if ok:  # the shortcut, inside the kernel: z, u, x_next are adjacent there, copied at once (the solution keeps them)
            self.qp_routes["unconstrained"] += 1
            out = self._ws[self._solution_span].copy()
            n = self.n
            dU = out[:n]
            self._last_dU = dU
            return MPCSolution(dU[:NU], out[n:n + NU], 1, True, 0, out[n + NU:])  # du, u, status, ok, iterations, x_next
        return self._solve_qp(x, u_prev)

    def _horizon_inputs(self, horizon: HorizonReference | None, kappa_r: float, v_r: float) -> tuple:
        """(kappa, omega_r, beta_ref, u_tail, v_r) over the horizon for the kernel: frozen (the paper; the ZOH model
        updated for kappa_r, v_r) without ``horizon``, else its arrays (taken as they are when they are its own)."""
        u_tail = self._no_tail
        if horizon is None:
            if self._zoh:
                self._zoh_model(kappa_r, v_r)
            return self._no_seq, self._no_seq, self._no_seq, u_tail, self._no_seq
        if horizon is self._horizon_seen:  # the caller's arrays, filled in place since the last step
            return self._horizon_arrays
        if self._zoh:
            raise ConfigError("mpc.preview needs mpc.discretization = \"euler\"")
        kappa = np.asarray(horizon.kappa, dtype=float)
        omega_seq = np.asarray(horizon.omega_r, dtype=float)
        beta_seq = self._no_seq if horizon.beta_ref is None else np.asarray(horizon.beta_ref, dtype=float)
        if horizon.u_tail is not None:
            u_tail = np.ascontiguousarray(horizon.u_tail, dtype=float)
        v_seq = self._no_seq if horizon.v_r is None else np.asarray(horizon.v_r, dtype=float)
        # the same horizon passed again (a controller that refills its arrays) is taken as is, when these are
        # its own arrays (not copies of lists, say, whose later changes a copy would miss)
        own = (kappa is horizon.kappa and omega_seq is horizon.omega_r
               and (horizon.beta_ref is None or beta_seq is horizon.beta_ref)
               and (horizon.u_tail is None or u_tail is horizon.u_tail)
               and (horizon.v_r is None or v_seq is horizon.v_r))
        self._horizon_seen = horizon if own else None
        self._horizon_arrays = (kappa, omega_seq, beta_seq, u_tail, v_seq)
        return self._horizon_arrays

    def _solve_qp(self, x: np.ndarray, u_prev: np.ndarray) -> MPCSolution:
        """The QP the kernel loaded, by DAQP (soft octagon rows when infeasible; the last forces held when it fails)."""
        view = self._view
        H, f, blower, bupper = view[F_H], view[F_F], view[F_BLOWER], view[F_BUPPER]
        t_qp = time.perf_counter()  # DAQP's time
        flag = self._load(H, f, bupper, blower)
        z, info = np.zeros(self.n), {}
        if flag >= 0:
            z, _, flag, info = self._solver.solve()
        ok = flag >= 1 and bool(np.all(np.isfinite(z)))
        self.qp_routes["daqp"] += 1
        if not ok and flag == -1:
            # Infeasible (the force already applied lies outside a shrunken octagon): the
            # octagon rows become soft constraints with a penalized slack; bounds stay hard.
            z, _, flag, info = self._solve_soft(H, f, bupper, blower)
            ok = flag >= 1 and bool(np.all(np.isfinite(z)))
            self.soft_solves += ok
            self.qp_routes["soft"] += 1
        iterations = int(info.get("iterations", 0))
        t_qp = time.perf_counter() - t_qp
        if ok:
            du = z[:NU].copy()
            dU = np.asarray(z)
        else:
            # Documented fallback: hold the forces of the last step (dU = 0), counted.
            self.failures += 1
            du = np.zeros(NU)
            dU = np.zeros(self.n)
        self._last_dU = dU
        u = u_prev + du  # the kernel writes u and x_next only for its own solution
        x_next = self.nominal_next(x, u)
        return MPCSolution(du=du, u=u, status=int(flag), ok=bool(ok), iterations=iterations,
                           x_next_nominal=x_next, qp_seconds=t_qp)

    def nominal_next(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The last solve's nominal model one step on: A_d x + B_d u + c_0, without d (eq. 17)."""
        view = self._view
        return one_step(view[F_A_SEQ][0], view[F_BD], view[F_C_SEQ][0], np.asarray(x, dtype=float),
                        np.asarray(u, dtype=float))

    def _load(self, H, f, bupper, blower) -> int:
        """Set up DAQP once, then update its data; DAQP's flag (< 0: it refused the data)."""
        if self._solver is None:
            self._solver = daqp.Model()
            flag, _ = self._solver.setup(H, f, self.A_ieq, bupper, blower)
            if flag < 0:
                self._solver = None  # set up afresh next step
            return int(flag)
        return int(self._solver.update(H=H, f=f, bupper=bupper, blower=blower))

    @property
    def last_prediction(self) -> np.ndarray | None:
        """Predicted outputs Psi x_bar + D_corr + Theta dU over the horizon of the last solve, shape (Np, nx)."""
        if self._last_dU is None:
            return None
        view = self._view
        return predict(view[F_A_SEQ], view[F_BD], view[F_FREE], np.asarray(self._last_dU, dtype=float), self.Nc)

    def _solve_soft(self, H, f, bupper, blower):
        sense = np.zeros(len(bupper), dtype=np.int32)
        sense[self.n:] = 8  # DAQP: soft constraint
        if self._soft_solver is None:
            self._soft_solver = daqp.Model()
            self._soft_solver.settings = {"rho_soft": 1e-6}
            flag, _ = self._soft_solver.setup(H, f, self.A_ieq, bupper, blower, sense)
        else:
            # sense only at setup: passing it again would discard DAQP's warm start
            flag = self._soft_solver.update(H=H, f=f, bupper=bupper, blower=blower)
        if flag < 0:
            self._soft_solver = None
            return np.zeros(self.n), 0.0, int(flag), {}
        return self._soft_solver.solve()

    def qp_data(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(H, f, A, blower, bupper) of the last QP, simple bounds first, for tests and benchmarks."""
        view = self._view
        return view[F_H], view[F_F], self.A_ieq, view[F_BLOWER], view[F_BUPPER]
