"""The QP's exact shortcut (not in the paper): the unconstrained minimizer when it is feasible.

The MPC's QP, min 0.5 z' H z + f' z subject to blower <= (z, A z) <= bupper, is strictly convex
(H positive definite). If the unconstrained minimizer z* = -H^-1 f satisfies every bound and
row, it is the constrained optimum (the KKT conditions hold with all multipliers zero), so no
active-set iteration can improve on it. The check is strict (no tolerance): otherwise the
caller hands the QP to DAQP. Cholesky factorization, two triangular solves, one pass over
the rows.
"""

from __future__ import annotations

import numpy as np

from driftlab.kernels import jit, jit_inline
from driftlab.kernels.condense import free_response_sized, gradient_sized, hessian_sized, horizon_weights_sized, one_step
from driftlab.models.tracking import E_BETA, E_OMEGA, E_V, affine_into, input_matrix, state_matrix_into


@jit
def unconstrained_if_feasible(H: np.ndarray, f: np.ndarray, A: np.ndarray, blower: np.ndarray,
                              bupper: np.ndarray) -> tuple[np.ndarray, bool]:
    """(z*, feasible): z* = -H^-1 f and whether it meets ``blower <= (z*, A z*) <= bupper`` (bounds first).

    ``feasible`` is False also when H is not numerically positive definite (z* is then zeros).
    """
    n = H.shape[0]
    z = np.empty(n)
    ok = unconstrained_into(z, np.empty((n, n)), H, f, A, blower, bupper, np.full(A.shape[0], float(n)))
    return z, ok


@jit
def unconstrained_into(z: np.ndarray, L: np.ndarray, H: np.ndarray, f: np.ndarray, A: np.ndarray, blower: np.ndarray,
                       bupper: np.ndarray, row_end: np.ndarray) -> bool:
    """:func:`unconstrained_if_feasible` with z* written into ``z`` (n) and ``L`` (n, n) the scratch of its
    Cholesky factor (only its lower triangle is written and read); returns ``feasible``. ``row_end[r]``: the columns
    of row r of ``A`` past which it is zero (the MPC's octagon rows of control step j end at 4 (j + 1)); the row's
    sum stops there, which leaves its value as it was (only exact zeros are left out)."""
    n = H.shape[0]
    for j in range(n):  # Cholesky, H = L L'
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            z[:] = 0.0
            return False
        d = np.sqrt(s)
        L[j, j] = d
        i = j + 1
        while i + 3 < n:  # four rows at once: their sums overlap, each in the order of k as one row alone
            s0, s1, s2, s3 = H[i, j], H[i + 1, j], H[i + 2, j], H[i + 3, j]
            for k in range(j):
                ljk = L[j, k]
                s0 -= L[i, k] * ljk
                s1 -= L[i + 1, k] * ljk
                s2 -= L[i + 2, k] * ljk
                s3 -= L[i + 3, k] * ljk
            L[i, j], L[i + 1, j], L[i + 2, j], L[i + 3, j] = s0 / d, s1 / d, s2 / d, s3 / d
            i += 4
        for i in range(i, n):
            s = H[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    for i in range(n):  # L w = -f
        s = -f[i]
        for k in range(i):
            s -= L[i, k] * z[k]
        z[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):  # L' z = w
        s = z[i]
        for k in range(i + 1, n):
            s -= L[k, i] * z[k]
        z[i] = s / L[i, i]
    for i in range(n):
        if z[i] < blower[i] or z[i] > bupper[i]:
            return False
    m = A.shape[0]
    r = 0
    while r + 3 < m:  # four rows at once, as in the Cholesky: each sum in the order of k as one row alone
        s0 = s1 = s2 = s3 = 0.0
        end = int(max(max(row_end[r], row_end[r + 1]), max(row_end[r + 2], row_end[r + 3])))
        for k in range(end):
            zk = z[k]
            s0 += A[r, k] * zk
            s1 += A[r + 1, k] * zk
            s2 += A[r + 2, k] * zk
            s3 += A[r + 3, k] * zk
        if (s0 < blower[n + r] or s0 > bupper[n + r] or s1 < blower[n + r + 1] or s1 > bupper[n + r + 1]
                or s2 < blower[n + r + 2] or s2 > bupper[n + r + 2] or s3 < blower[n + r + 3] or s3 > bupper[n + r + 3]):
            return False
        r += 4
    for r in range(r, m):
        s = 0.0
        for k in range(int(row_end[r])):
            s += A[r, k] * z[k]
        if s < blower[n + r] or s > bupper[n + r]:
            return False
    return True


WS_FIELDS = ("qbar", "rbar", "gamma_pow", "A_ieq", "oct_n", "oct_radius", "du_max", "params", "A_seq", "W", "gamma_zoh",
             "key_kappa", "key", "Bd", "c_seq", "free", "H", "f", "blower", "bupper", "z", "u", "x_next", "chol",
             "row_end", "key_v_r", "terminal")
"""The MPC's workspace, one float64 array (not in the paper): constants set at construction, the model kept while
the curvatures ahead stay, each step's outputs, and the scratch of the shortcut's Cholesky factor. One array, so the
kernel's call passes few arguments."""
(F_QBAR, F_RBAR, F_GAMMA_POW, F_A_IEQ, F_OCT_N, F_OCT_RADIUS, F_DU_MAX, F_PARAMS, F_A_SEQ, F_W, F_GAMMA_ZOH, F_KEY_KAPPA,
 F_KEY, F_BD, F_C_SEQ, F_FREE, F_H, F_F, F_BLOWER, F_BUPPER, F_Z, F_U, F_X_NEXT, F_CHOL, F_ROW_END,
 F_KEY_V_R, F_TERMINAL) = range(len(WS_FIELDS))
P_T, P_MASS, P_IZ, P_A, P_B, P_KAPPA_SIGN, P_AFFINE, P_ZOH, P_TERMINAL_STEP = range(9)
"""Entries of the ``params`` field: T (s), m (kg), Iz (kg m^2), a, b (m), eq. 7's kappa^2 sign, affine term on (1/0),
ZOH (1: A_seq and Gamma are set by the caller; 0: Euler, formed here), the step kt of the terminal weight held in
the ``terminal`` field (0: none, the paper; not in the paper: docs/derivations.md section 18)."""
N_PARAMS = 9
K_VALID, K_V_R = range(2)
"""Entries of the ``key`` field: 1.0 while A_seq and W hold for ``key_kappa`` and v_r, and that v_r."""
NX_PAPER, NU_AXLES = 4, 4
"""Error states of the paper's model (the sideslip controller's has one more) and inputs (two axles' FX, FY)."""
L_NP, L_NC, L_NX, L_NU, L_M, L_OFFSETS = range(6)
"""Entries of the layout (int64): Np, Nc, nx, nu, octagon rows, then the offset of each field (and the end)."""


def workspace_shapes(Np: int, Nc: int, nx: int, nu: int, m: int) -> tuple[tuple[int, ...], ...]:
    """The shape of each field of :data:`WS_FIELDS`, in order."""
    n = nu * Nc
    return ((Np * nx,), (n,), (Np,), (m, n), (m, nu), (m,), (n,), (N_PARAMS,), (Np, nx, nx), (Nc, Nc, nx, nx),
            (nx, nx), (Np,), (2,), (nx, nu), (Np, nx), (Np, nx), (n, n), (n,), (n + m,), (n + m,), (n,), (nu,), (nx,), (n, n), (m,),
            (Np,), (4, nx, nx))


def workspace_layout(Np: int, Nc: int, nx: int, nu: int, m: int) -> np.ndarray:
    """The layout array of a workspace for these sizes (:data:`L_NP`, ...)."""
    sizes = [int(np.prod(sh)) for sh in workspace_shapes(Np, Nc, nx, nu, m)]
    return np.array([Np, Nc, nx, nu, m, *np.concatenate(([0], np.cumsum(sizes)))], dtype=np.int64)


@jit_inline
def field(ws: np.ndarray, lay: np.ndarray, k: int) -> np.ndarray:
    """Field ``k`` of the workspace, flat (a view)."""
    return ws[lay[L_OFFSETS + k]:lay[L_OFFSETS + k + 1]]


@jit
def mpc_step(ws: np.ndarray, lay: np.ndarray, x: np.ndarray, u_prev: np.ndarray, d: np.ndarray, use_d: bool,
             beta: float, v: float, v_r: float, kappa_r: float, omega_r: float, kappa: np.ndarray,
             omega_seq: np.ndarray, beta_seq: np.ndarray, varying: bool, u_tail: np.ndarray, v_seq: np.ndarray) -> bool:
    """One MPC step's numerics in one call (eq. 7-8, 10-13, 18), written into the workspace ``ws``:

    - the model over the horizon: A_j = I + T A(kappa_j) (Euler; under ZOH the caller's A_seq), kept with its
      horizon weights W while v_r and the curvatures stay (``varying``: kappa_j = ``kappa[j]``, else ``kappa_r``);
    - B_d = T B (or Gamma B), B at the measured (beta, v); c_j = T c (or Gamma c), the affine term at kappa_j if on,
      and with ``varying`` the known moves of the references, -(omega_seq[j+1] - omega_seq[j]) on e_omega and
      -(beta_seq[j+1] - beta_seq[j]) on e_beta (the preview, not in the paper), and B_d u_tail[j] for the known
      input moves past the control horizon when ``u_tail`` has rows (shape (Np, nu), N; not in the paper);
    - with ``varying`` and a speed plan ahead ``v_seq`` (Np + 1 entries, m/s; empty: v_r at every step): A_j and c_j
      at v_r,j = ``v_seq[j]``, and its move -(v_seq[j+1] - v_seq[j]) on e_v (docs/paths.md, eq. P8-P9; not in the
      paper);
    - the free response, H, f (:mod:`driftlab.kernels.condense`), the bounds (increments within +-du_max;
      octagon rows ``-r - n.u_prev <= A dU <= r - n.u_prev``, N) and the shortcut's z; when z is feasible also
      the command u = u_prev + z[:nu] (N) and the model's next state A_0 x + B_d u + c_0.

    Returns whether z is feasible. ``d``: the disturbance (eq. 17), used when ``use_d``.
    """
    # the sizes as constants, so that numba compiles the step for the paper's model and unrolls its short loops;
    # the other sizes have their own entry (mpc_step_other), so a run compiles only the one it uses
    return mpc_step_sized(ws, lay, x, u_prev, d, use_d, beta, v, v_r, kappa_r, omega_r, kappa, omega_seq, beta_seq,
                          varying, u_tail, v_seq, NX_PAPER, NU_AXLES)


@jit
def mpc_step_other(ws: np.ndarray, lay: np.ndarray, x: np.ndarray, u_prev: np.ndarray, d: np.ndarray, use_d: bool,
                   beta: float, v: float, v_r: float, kappa_r: float, omega_r: float, kappa: np.ndarray,
                   omega_seq: np.ndarray, beta_seq: np.ndarray, varying: bool, u_tail: np.ndarray, v_seq: np.ndarray) -> bool:
    """:func:`mpc_step` for the models with the sideslip error as a fifth state (sideslip-mpc)."""
    return mpc_step_sized(ws, lay, x, u_prev, d, use_d, beta, v, v_r, kappa_r, omega_r, kappa, omega_seq, beta_seq,
                          varying, u_tail, v_seq, NX_PAPER + 1, NU_AXLES)


def step_kernel(nx: int):
    """The compiled MPC step for ``nx`` error states: :func:`mpc_step` (the paper's 4) or :func:`mpc_step_other`.
    Two entries, not one that branches on the size: numba compiles every branch of a kernel, so a run of the
    paper's controller would compile the sideslip model's step too (about a fifth of a cold start)."""
    return mpc_step if nx == NX_PAPER else mpc_step_other


@jit
def terminal_free_v(c_seq: np.ndarray, Bd: np.ndarray, u_prev: np.ndarray, terminal: np.ndarray, gamma_pow: np.ndarray,
                    d: np.ndarray, use_d: bool, kt: int, nx: int, nu: int) -> np.ndarray:
    """Not in the paper (mpc.terminal_cost): the free z_kt's v about the steady input, B_d u_prev + Pi (c_kt-1 +
    gamma^kt d) (eq. 18.5); zeros without a terminal weight (``kt`` 0)."""
    v_free = np.zeros(nx)
    if kt > 0:
        e = c_seq[kt - 1].copy()
        if use_d:
            for r in range(nx):
                e[r] += gamma_pow[kt - 1] * d[r]
        for r in range(nx):
            for k in range(nu):
                v_free[r] += Bd[r, k] * u_prev[k]
            for k in range(nx):
                v_free[r] += terminal[3, r, k] * e[k]
    return v_free


@jit
def mpc_step_sized(ws: np.ndarray, lay: np.ndarray, x: np.ndarray, u_prev: np.ndarray, d: np.ndarray, use_d: bool,
                   beta: float, v: float, v_r: float, kappa_r: float, omega_r: float, kappa: np.ndarray,
                   omega_seq: np.ndarray, beta_seq: np.ndarray, varying: bool, u_tail: np.ndarray, v_seq: np.ndarray, nx: int,
                   nu: int) -> bool:
    """:func:`mpc_step` for ``nx`` error states and ``nu`` inputs (the layout's, given as constants)."""
    Np, Nc, m = lay[L_NP], lay[L_NC], lay[L_M]
    n = nu * Nc
    par = field(ws, lay, F_PARAMS)
    T = par[P_T]
    A_seq = field(ws, lay, F_A_SEQ).reshape((Np, nx, nx))
    W = field(ws, lay, F_W).reshape((Nc, Nc, nx, nx))
    Gz = field(ws, lay, F_GAMMA_ZOH).reshape((nx, nx))
    key_kappa = field(ws, lay, F_KEY_KAPPA)
    key = field(ws, lay, F_KEY)
    zoh = par[P_ZOH] != 0.0
    key_v = field(ws, lay, F_KEY_V_R)
    planned = varying and v_seq.shape[0] > 0  # a speed plan ahead (not in the paper)
    kt = int(par[P_TERMINAL_STEP])
    terminal = field(ws, lay, F_TERMINAL).reshape((4, nx, nx))  # P_t's xx, xv, vv; the projector onto B_d's range
    hit = key[K_VALID] != 0.0 and key[K_V_R] == v_r and kt == 0  # a terminal weight is the caller's, every step
    for j in range(Np):
        if key_kappa[j] != (kappa[j] if varying else kappa_r) or key_v[j] != (v_seq[j] if planned else v_r):
            hit = False
    if not hit:  # on the spiral's ramp every step; once on a circle
        Ac = np.zeros((nx, nx))
        for j in range(Np):
            kj = kappa[j] if varying else kappa_r
            vj = v_seq[j] if planned else v_r
            key_kappa[j], key_v[j] = kj, vj
            if not zoh:
                Ac[:, :] = 0.0
                state_matrix_into(Ac, vj, kj, par[P_KAPPA_SIGN])
                for r in range(nx):
                    for c in range(nx):
                        A_seq[j, r, c] = (1.0 if r == c else 0.0) + T * Ac[r, c]
        horizon_weights_sized(W, A_seq, field(ws, lay, F_QBAR), Nc, nx, terminal, kt)
        key[K_VALID], key[K_V_R] = 1.0, v_r
    B = input_matrix(beta, v, par[P_MASS], par[P_IZ], par[P_A], par[P_B], nx)  # beta, v frozen (eq. 8)
    Bd = field(ws, lay, F_BD).reshape((nx, nu))
    c_seq = field(ws, lay, F_C_SEQ).reshape((Np, nx))
    Bd[:, :] = B
    _sample_rows(Bd.T, Gz, T, zoh)  # each column of B
    c_seq[:, :] = 0.0
    if par[P_AFFINE] != 0.0:
        for j in range(Np):
            affine_into(c_seq[j], v_seq[j] if planned else v_r, kappa[j] if varying else kappa_r,
                        omega_seq[j] if varying else omega_r, 0.0)
        _sample_rows(c_seq, Gz, T, zoh)
    if varying:
        reference_moves_into(c_seq, Bd, omega_seq, beta_seq, v_seq, u_tail)
    free = field(ws, lay, F_FREE).reshape((Np, nx))
    H = field(ws, lay, F_H).reshape((n, n))
    f = field(ws, lay, F_F)
    blower, bupper = field(ws, lay, F_BLOWER), field(ws, lay, F_BUPPER)
    qbar, du_max = field(ws, lay, F_QBAR), field(ws, lay, F_DU_MAX)
    oct_n, oct_radius = field(ws, lay, F_OCT_N).reshape((m, nu)), field(ws, lay, F_OCT_RADIUS)
    free_response_sized(free, A_seq, Bd, c_seq, x, u_prev, d, field(ws, lay, F_GAMMA_POW), use_d, nx, nu)
    hessian_sized(H, W, Bd, field(ws, lay, F_RBAR), nx, nu)
    v_free = terminal_free_v(c_seq, Bd, u_prev, terminal, field(ws, lay, F_GAMMA_POW), d, use_d, kt, nx, nu)
    gradient_sized(f, A_seq, Bd, free, qbar, Nc, nx, nu, terminal, kt, v_free)
    for i in range(n):
        blower[i] = -du_max[i]
        bupper[i] = du_max[i]
    for r in range(m):
        s = 0.0
        for k in range(nu):
            s += oct_n[r, k] * u_prev[k]
        blower[n + r] = -oct_radius[r] - s
        bupper[n + r] = oct_radius[r] - s
    z = field(ws, lay, F_Z)
    ok = unconstrained_into(z, field(ws, lay, F_CHOL).reshape((n, n)), H, f, field(ws, lay, F_A_IEQ).reshape((m, n)),
                            blower, bupper, field(ws, lay, F_ROW_END))
    if ok:
        u = field(ws, lay, F_U)
        for k in range(nu):
            u[k] = u_prev[k] + z[k]
        field(ws, lay, F_X_NEXT)[:] = one_step(A_seq[0], Bd, c_seq[0], x, u)
    return ok


@jit
def reference_moves_into(c_seq: np.ndarray, Bd: np.ndarray, omega_seq: np.ndarray, beta_seq: np.ndarray,
                         v_seq: np.ndarray, u_tail: np.ndarray) -> None:
    """The known moves over the horizon added to c_j (Np, nx): -(omega_seq[j+1] - omega_seq[j]) on e_omega, likewise
    beta_seq on e_beta (five states), v_seq on e_v when it has entries (eq. P8), and B_d u_tail[j] when ``u_tail``
    has rows (not in the paper)."""
    nx, nu = Bd.shape
    for j in range(c_seq.shape[0]):
        c_seq[j, E_OMEGA] -= omega_seq[j + 1] - omega_seq[j]  # e_omega = omega - omega_r: the reference's move
        if v_seq.shape[0] > 0:  # e_v = v - v_r: the plan's move (eq. P8)
            c_seq[j, E_V] -= v_seq[j + 1] - v_seq[j]
        if nx > E_BETA:
            c_seq[j, E_BETA] -= beta_seq[j + 1] - beta_seq[j]
        if u_tail.shape[0] > 0:  # the known input moves past the control horizon enter as B_d u_tail[j]
            for r in range(nx):
                s = 0.0
                for k in range(nu):
                    s += Bd[r, k] * u_tail[j, k]
                c_seq[j, r] += s


@jit
def _sample_rows(M: np.ndarray, Gz: np.ndarray, T: float, zoh: bool) -> None:
    """Each row m of ``M`` (a continuous-time vector) sampled in place: T m (Euler) or Gamma m (ZOH,
    Gamma = int_0^T e^{As} ds)."""
    tmp = np.empty(M.shape[1])
    for j in range(M.shape[0]):
        if zoh:
            tmp[:] = M[j]
            for r in range(M.shape[1]):
                acc = 0.0
                for k in range(M.shape[1]):
                    acc += Gz[r, k] * tmp[k]
                M[j, r] = acc
        else:
            for r in range(M.shape[1]):
                M[j, r] = T * M[j, r]
