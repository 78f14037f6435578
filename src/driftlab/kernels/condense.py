"""Condensing of the incremental MPC (eq. 10-13, 18) by a backward recursion: one kernel for the frozen and the
time-varying model.

The prediction model over the horizon, step j = 0..Np-1 mapping x_j to x_{j+1}::

    x_{j+1} = A_j x_j + B_d u_j + c_j,   u_j = u_prev + du_0 + ... + du_min(j, Nc-1)

(A_j all equal: the paper's frozen model; varying: the preview). With the augmented state
z = (x, u) it is z_{j+1} = Abar_j z_j + Bbar du_j, Abar_j = [[A_j, B_d], [0, I]], Bbar = [[B_d], [I]]
(eq. 10). The cost sum_j ||x_{j+1} + D||^2_Q + ||dU||^2_R gives, with P_k the weight of the
outputs from step k on, seen from z_k (a backward Lyapunov recursion)::

    P_Np = Qbar_Np,   P_k = Qbar_k + Abar_k' P_{k+1} Abar_k                 (Qbar_k = blkdiag(Q, 0))
    H[l, m] = 2 Bbar' (Abar_{m} ... Abar_{l+1})' P_{m+1} Bbar  (l <= m),   H += 2 diag(R)
    f[l]    = 2 Bbar' lambda_{l+1},   lambda_k = Qbar_k y_k + Abar_k' lambda_{k+1}

where y_k is the free response (eq. 11's Psi x_bar, plus eq. 18's D_corr). Not in the paper: a terminal weight
z_kt' P_t z_kt at step kt (``mpc.terminal_cost``, docs/derivations.md section 18) enters as P_kt += P_t and
lambda_kt += P_t (y_kt, v_free) (v_free: B_d u_prev about the steady input), in the coordinates (x, v = B_d u) of the recursion. It equals
2 (Theta' Qbar Theta + Rbar) and 2 Theta' Qbar (Psi x_bar + D_corr) of the explicit condensing
(tests/test_compiled.py checks it against Theta formed column by column), in O(Np (nx+nu)^3)
instead of O(Np^2 Nc^2) and without forming Theta. Not in the paper (an implementation choice).
"""

from __future__ import annotations

import numpy as np

from driftlab.kernels import jit


@jit
def free_response(A_seq: np.ndarray, Bd: np.ndarray, c_seq: np.ndarray, x: np.ndarray, u_prev: np.ndarray,
                  d: np.ndarray, gamma_pow: np.ndarray, use_d: bool) -> np.ndarray:
    """The outputs with dU = 0, shape (Np, nx): x_{j+1} = A_j x_j + B_d u_prev + c_j, plus gamma^{j+1} D_{j+1}
    with D_{j+1} = A_j D_j + d (eq. 18; D_j = S_j d when A_j is constant). SI units of the error state."""
    free = np.empty((A_seq.shape[0], A_seq.shape[1]))
    free_response_sized(free, A_seq, Bd, c_seq, x, u_prev, d, gamma_pow, use_d, A_seq.shape[1], Bd.shape[1])
    return free


@jit
def free_response_sized(free: np.ndarray, A_seq: np.ndarray, Bd: np.ndarray, c_seq: np.ndarray, x: np.ndarray,
                        u_prev: np.ndarray, d: np.ndarray, gamma_pow: np.ndarray, use_d: bool, nx: int, nu: int) -> None:
    """:func:`free_response` written into ``free`` (Np, nx), with the sizes given (nx, nu): called with constants, as
    :func:`driftlab.kernels.qp.mpc_step` does, numba compiles it for those sizes and unrolls its short loops."""
    Np = A_seq.shape[0]
    Bu = np.zeros(nx)
    for k in range(nu):
        for r in range(nx):
            Bu[r] += Bd[r, k] * u_prev[k]
    xf = x.copy()
    xn = np.empty(nx)
    D = np.zeros(nx)
    Dn = np.empty(nx)
    for j in range(Np):
        for r in range(nx):
            xn[r] = Bu[r] + c_seq[j, r]
            Dn[r] = d[r]
        for k in range(nx):  # innermost over independent outputs (no add chains)
            for r in range(nx):
                a = A_seq[j, r, k]
                xn[r] += a * xf[k]
                Dn[r] += a * D[k]
        xf[:] = xn
        if use_d:
            D[:] = Dn
            for r in range(nx):
                free[j, r] = xf[r] + gamma_pow[j] * D[r]
        else:
            free[j, :] = xf


@jit
def horizon_weights(A_seq: np.ndarray, qbar: np.ndarray, Nc: int, terminal: np.ndarray, kt: int) -> np.ndarray:
    """The Hessian's blocks before B_d: W[l, m] (nx x nx) with H[l, m] = 2 B_d' W[l, m] B_d + 2 R [l = m].

    The module doc's recursion with the input v = B_d u (so Bbar = [I; I], Abar_k = [[A_k, I], [0, I]]):
    W depends on the A_j and Q only, so it is formed once while they stay (the frozen model on a
    circle) and every step when they change. Zeros of A_j are skipped (Euler's A_d is sparse).
    ``terminal`` (3 or more, nx, nx): the blocks xx, xv, vv of a terminal weight on z_kt = (x_kt, B_d u_kt-1), added at
    step ``kt`` (1..Np; 0: none).
    """
    W = np.empty((Nc, Nc, A_seq.shape[1], A_seq.shape[1]))
    horizon_weights_sized(W, A_seq, qbar, Nc, A_seq.shape[1], terminal, kt)
    return W


@jit
def horizon_weights_sized(W: np.ndarray, A_seq: np.ndarray, qbar: np.ndarray, Nc: int, nx: int, terminal: np.ndarray,
                          kt: int) -> None:
    """:func:`horizon_weights` written into ``W`` (Nc, Nc, nx, nx; every entry), with the sizes given (nx): called
    with constants, as
    :func:`driftlab.kernels.qp.mpc_step` does, numba compiles it for those sizes and unrolls its short loops."""
    Np = A_seq.shape[0]
    Pxx_s = np.empty((Nc, nx, nx))
    Pxu_s = np.empty((Nc, nx, nx))
    Puu_s = np.empty((Nc, nx, nx))
    Pxx = np.zeros((nx, nx))
    Pxu = np.zeros((nx, nx))
    Puu = np.zeros((nx, nx))
    T1 = np.empty((nx, nx))
    nxx = np.empty((nx, nx))
    nxu = np.empty((nx, nx))
    for k in range(Np, 0, -1):  # z_k, k = Np..1; Abar_k holds A_seq[k] (x_k -> x_{k+1})
        if k < Np:
            # xx = A' Pxx A, xu = A' (Pxx + Pxu), uu = Pxx + Pxu + Pxu' + Puu
            T1[:, :] = 0.0
            for i in range(nx):
                for c in range(nx):
                    a = A_seq[k, i, c]
                    if a != 0.0:
                        for r in range(nx):
                            T1[r, c] += Pxx[r, i] * a
            nxx[:, :] = 0.0
            nxu[:, :] = 0.0
            for i in range(nx):
                for r in range(nx):
                    a = A_seq[k, i, r]
                    if a != 0.0:
                        for c in range(nx):
                            nxx[r, c] += a * T1[i, c]
                            nxu[r, c] += a * (Pxx[i, c] + Pxu[i, c])
            for r in range(nx):
                for c in range(nx):
                    Puu[r, c] += Pxx[r, c] + Pxu[r, c] + Pxu[c, r]
            Pxx, nxx = nxx, Pxx  # the new values become current; the old buffers are zeroed before reuse
            Pxu, nxu = nxu, Pxu
        for r in range(nx):  # + Qbar_k: the weight of output x_k (qbar block k - 1)
            Pxx[r, r] += qbar[(k - 1) * nx + r]
        if k == kt:  # the terminal weight (not in the paper)
            for r in range(nx):
                for c in range(nx):
                    Pxx[r, c] += terminal[0, r, c]
                    Pxu[r, c] += terminal[1, r, c]
                    Puu[r, c] += terminal[2, r, c]
        if k <= Nc:
            Pxx_s[k - 1] = Pxx
            Pxu_s[k - 1] = Pxu
            Puu_s[k - 1] = Puu
    Zx = np.empty((nx, nx))
    Zu = np.empty((nx, nx))
    Zxn = np.empty((nx, nx))
    for m in range(Nc):
        for r in range(nx):  # Z = P_{m+1} Bbar
            for c in range(nx):
                Zx[r, c] = Pxx_s[m, r, c] + Pxu_s[m, r, c]
                Zu[r, c] = Pxu_s[m, c, r] + Puu_s[m, r, c]
        for l in range(m, -1, -1):
            # W[l, m] = Bbar' Z; then Z <- Abar_l' Z for l - 1 (its v block is Bbar' Z itself)
            for r in range(nx):
                for c in range(nx):
                    Zu[r, c] += Zx[r, c]
                    W[l, m, r, c] = Zu[r, c]
                    W[m, l, c, r] = Zu[r, c]
            if l > 0:
                Zxn[:, :] = 0.0
                for i in range(nx):
                    for r in range(nx):
                        a = A_seq[l, i, r]
                        if a != 0.0:
                            for c in range(nx):
                                Zxn[r, c] += a * Zx[i, c]
                Zx[:, :] = Zxn


@jit
def hessian(W: np.ndarray, Bd: np.ndarray, rbar: np.ndarray) -> np.ndarray:
    """H = 2 (Theta' Qbar Theta + Rbar) from :func:`horizon_weights`: blocks 2 B_d' W[l, m] B_d, N^-2."""
    H = np.empty((Bd.shape[1] * W.shape[0], Bd.shape[1] * W.shape[0]))
    hessian_sized(H, W, Bd, rbar, W.shape[2], Bd.shape[1])
    return H


@jit
def hessian_sized(H: np.ndarray, W: np.ndarray, Bd: np.ndarray, rbar: np.ndarray, nx: int, nu: int) -> None:
    """:func:`hessian` written into ``H`` (every entry), with the sizes given (nx, nu): called with constants, as
    :func:`driftlab.kernels.qp.mpc_step` does, numba compiles it for those sizes and unrolls its short loops."""
    Nc = W.shape[0]
    n = nu * Nc
    WB = np.empty((nx, nu))
    blk = np.empty((nu, nu))
    rows = np.zeros(nx, dtype=np.bool_)  # rows of B_d that are not all zero (e_d's is: eq. 8)
    for i in range(nx):
        for c in range(nu):
            if Bd[i, c] != 0.0:
                rows[i] = True
    # loops ordered so that the innermost one runs over independent outputs (no add chains); zeros of B_d skipped
    for l in range(Nc):
        for m in range(l, Nc):
            WB[:, :] = 0.0
            for r in range(nx):
                if rows[r]:
                    for i in range(nx):
                        if rows[i]:
                            w = W[l, m, r, i]
                            for c in range(nu):
                                WB[r, c] += w * Bd[i, c]
            blk[:, :] = 0.0
            for i in range(nx):
                for r in range(nu):
                    b = Bd[i, r]
                    if b != 0.0:
                        for c in range(nu):
                            blk[r, c] += b * WB[i, c]
            for r in range(nu):
                for c in range(nu):
                    H[l * nu + r, m * nu + c] = 2.0 * blk[r, c]
                    H[m * nu + c, l * nu + r] = 2.0 * blk[r, c]
    for i in range(n):
        H[i, i] += 2.0 * rbar[i]


@jit
def gradient(A_seq: np.ndarray, Bd: np.ndarray, free: np.ndarray, qbar: np.ndarray, Nc: int, terminal: np.ndarray,
             kt: int, v_free: np.ndarray) -> np.ndarray:
    """f = 2 Theta' Qbar y (y = ``free``, (Np, nx)) by the adjoint recursion of the module doc, in v = B_d u:
    lambda_x,k = A_k' lambda_x,k+1 + Q y_k, lambda_v,k = lambda_x,k+1 + lambda_v,k+1; f[l] = 2 B_d' (lambda_x + lambda_v)_{l+1}.
    ``terminal``, ``kt`` as :func:`horizon_weights`; ``v_free``: the free response's v at kt (nx; B_d u_prev, about the steady input in the MPC)."""
    f = np.empty(Bd.shape[1] * Nc)
    gradient_sized(f, A_seq, Bd, free, qbar, Nc, A_seq.shape[1], Bd.shape[1], terminal, kt, v_free)
    return f


@jit
def gradient_sized(f: np.ndarray, A_seq: np.ndarray, Bd: np.ndarray, free: np.ndarray, qbar: np.ndarray, Nc: int,
                   nx: int, nu: int, terminal: np.ndarray, kt: int, v_free: np.ndarray) -> None:
    """:func:`gradient` written into ``f`` (every entry), with the sizes given (nx, nu): called with constants, as
    :func:`driftlab.kernels.qp.mpc_step` does, numba compiles it for those sizes and unrolls its short loops."""
    Np = A_seq.shape[0]
    lx = np.zeros(nx)
    lv = np.zeros(nx)
    ln = np.empty(nx)
    for k in range(Np, 0, -1):
        if k < Np:
            ln[:] = 0.0
            for i in range(nx):
                for r in range(nx):
                    ln[r] += A_seq[k, i, r] * lx[i]
            for r in range(nx):
                lv[r] += lx[r]
            lx[:] = ln
        for r in range(nx):
            lx[r] += qbar[(k - 1) * nx + r] * free[k - 1, r]
        if k == kt:  # the terminal weight on the free z_kt = (y_kt, B_d u_prev) (not in the paper)
            for r in range(nx):
                for c in range(nx):
                    lx[r] += terminal[0, r, c] * free[k - 1, c] + terminal[1, r, c] * v_free[c]
                    lv[r] += terminal[1, c, r] * free[k - 1, c] + terminal[2, r, c] * v_free[c]
        if k <= Nc:
            for i in range(nx):
                g = lx[i] + lv[i]
                for c in range(nu):
                    if i == 0:
                        f[(k - 1) * nu + c] = 0.0
                    f[(k - 1) * nu + c] += 2.0 * Bd[i, c] * g


@jit
def predict(A_seq: np.ndarray, Bd: np.ndarray, free: np.ndarray, dU: np.ndarray, Nc: int) -> np.ndarray:
    """Predicted outputs free + Theta dU, shape (Np, nx): the forced part by the same recursion (dU in N)."""
    Np, nx = free.shape[0], free.shape[1]
    nu = Bd.shape[1]
    out = free.copy()
    xf = np.zeros(nx)
    xn = np.empty(nx)
    u = np.zeros(nu)
    for j in range(Np):
        if j < Nc:
            for k in range(nu):
                u[k] += dU[j * nu + k]
        for r in range(nx):
            acc = 0.0
            for k in range(nx):
                acc += A_seq[j, r, k] * xf[k]
            for k in range(nu):
                acc += Bd[r, k] * u[k]
            xn[r] = acc
        xf[:] = xn
        for r in range(nx):
            out[j, r] += xf[r]
    return out


@jit
def one_step(Ad: np.ndarray, Bd: np.ndarray, c: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """A_d x + B_d u + c: the model one step on (error-state units; u in N)."""
    out = c.copy()
    for k in range(x.shape[0]):
        for r in range(out.shape[0]):
            out[r] += Ad[r, k] * x[k]
    for k in range(u.shape[0]):
        for r in range(out.shape[0]):
            out[r] += Bd[r, k] * u[k]
    return out

