"""A terminal cost for the incremental MPC from the discrete algebraic Riccati equation (not in the paper).

``mpc.terminal_cost`` (docs/derivations.md, section 18, eq. 18.1-18.9). The MPC's state is z = (x, u_prev) and its
input the increment du (eq. 10); the infinite-horizon LQR of that model with the MPC's weights, stage cost
x' Q x + du' R du, has the cost-to-go z' P z with P the DARE's solution (eq. 18.1). Added past the horizon as
z_kt' (P - blkdiag(Q, 0)) z_kt (the MPC already weighs x_kt with Q), it makes the MPC's unconstrained first move the
LQR's when nothing is held within the horizon (kt = Np = Nc, or kt = Nc: eq. 18.6).

The cost-to-go depends on u only through B_d u (u moves x only so, eq. 18.3): the DARE is solved in the coordinates
w = V_r' u of B_d's row space (B_d's columns of FXf and FXr are equal: rank 3 of 4, and the direction FXf - FXr is
an unobservable integrator at eigenvalue 1 where the DARE in u has no stabilizing solution), with the increment weight
R_w the Schur complement of R on the null space (eq. 18.3), and mapped to the coordinates (x, v = B_d u) in which
:mod:`driftlab.kernels.condense` runs its recursion.
"""

from __future__ import annotations

import numpy as np

TERMINAL_COSTS = ("none", "dare", "dare-nc")
"""``mpc.terminal_cost``: none (the paper), dare (P at step Np, the input held from Nc: eq. 18.6), dare-nc (P at step
Nc, the outputs past Nc left to it: eq. 18.6)."""


def terminal_step(kind: str, Np: int, Nc: int) -> int:
    """The step kt whose augmented state carries the terminal weight (0: none)."""
    return {"none": 0, "dare": Np, "dare-nc": Nc}[kind]


def row_space(Bd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V_r, N): orthonormal bases of B_d's row space (nu x r) and of its null space (nu x (nu - r)) (eq. 18.3)."""
    _, s, vt = np.linalg.svd(Bd)
    rank = int(np.sum(s > max(Bd.shape) * np.finfo(float).eps * s[0]))
    return vt[:rank].T, vt[rank:].T


def terminal_weight(Ad: np.ndarray, Bd: np.ndarray, q, r) -> np.ndarray:
    """The terminal weight P_t = P - blkdiag(Q, 0) (eq. 18.2, mapped by 18.4; the steady input of 18.5) in the
    kernel's coordinates (x, v = B_d u): blocks (xx, xv, vv), and the projector Pi = B_r B_r^+ onto B_d's range,
    shape (4, nx, nx). ``Ad`` (nx, nx) and ``Bd`` (nx, nu): the model held past the horizon;
    ``q`` (nx), ``r`` (nu): the MPC's weights. Raises ``numpy.linalg.LinAlgError`` or ``ValueError`` (scipy's) where the
    DARE has no stabilizing solution (a zero weight on a state that is not stable, say)."""
    from scipy.linalg import solve_discrete_are  # here: scipy.linalg slows every start-up (docs/benchmarks.md)

    nx = Ad.shape[0]
    Vr, N = row_space(Bd)
    R = np.diag(np.asarray(r, dtype=float))
    Rw = Vr.T @ R @ Vr
    if N.shape[1]:  # the increment on the null space, free of cost to x, chosen to minimise du' R du (eq. 18.3)
        Rw -= Vr.T @ R @ N @ np.linalg.solve(N.T @ R @ N, N.T @ R @ Vr)
    Br = Bd @ Vr
    rank = Br.shape[1]
    A_aug = np.block([[Ad, Br], [np.zeros((rank, nx)), np.eye(rank)]])
    B_aug = np.vstack((Br, np.eye(rank)))
    Q_aug = np.zeros((nx + rank, nx + rank))
    Q_aug[:nx, :nx] = np.diag(np.asarray(q, dtype=float))
    P = solve_discrete_are(A_aug, B_aug, Q_aug, 0.5 * (Rw + Rw.T)) - Q_aug
    P = 0.5 * (P + P.T)
    Brp = np.linalg.pinv(Br)  # w = Br^+ v on v = B_d u (eq. 18.3)
    out = np.empty((4, nx, nx))
    out[0] = P[:nx, :nx]
    out[1] = P[:nx, nx:] @ Brp
    out[2] = Brp.T @ P[nx:, nx:] @ Brp
    out[3] = Br @ Brp  # the projector onto B_d's range: the steady input's v of an offset (eq. 18.5)
    return out


def speed_loop(T: float, m: float, q_v: float, r_x: tuple[float, float], Np: int, Nc: int, terminal: str = "none",
               steps: int = 4000) -> dict:
    """The longitudinal subsystem on a straight at beta = 0 (eq. 18.7): s = (e_v, F_X), F_X = F_Xf + F_Xr, by explicit
    condensing (Theta column by column, independent of the kernel's recursion): the unconstrained MPC's gain K (first
    increment -K s), the closed loop's poles, and the response from s = (-1, 0): its overshoot max e_v,k (eq. 18.8-18.9).
    ``r_x``: the increment weights of dFXf, dFXr (effective rho = r_f r_r / (r_f + r_r) on dF_X)."""
    from scipy.linalg import solve_discrete_are  # here: scipy.linalg slows every start-up

    tau = T / m
    rho = r_x[0] * r_x[1] / (r_x[0] + r_x[1])
    A = np.array([[1.0, tau], [0.0, 1.0]])
    B = np.array([tau, 1.0])
    Q = np.diag([q_v, 0.0])
    P_lqr = solve_discrete_are(A, B[:, None], Q, np.array([[rho]]))
    K_lqr = (B @ P_lqr @ A) / (rho + B @ P_lqr @ B)
    kt = terminal_step(terminal, Np, Nc)
    horizon = Nc if terminal == "dare-nc" else Np

    def roll(s0, dU):
        s, out = np.array(s0, dtype=float), []
        for j in range(horizon):
            s = A @ s + B * (dU[j] if j < Nc else 0.0)
            out.append(s.copy())
        return np.array(out)

    free = [roll(e, np.zeros(Nc)) for e in np.eye(2)]
    theta = np.stack([roll((0.0, 0.0), e) for e in np.eye(Nc)], -1)  # (horizon, 2, Nc)
    psi = np.stack(free, -1)  # (horizon, 2, 2)
    H = rho * np.eye(Nc) + sum(theta[j].T @ Q @ theta[j] for j in range(horizon))
    F = sum(theta[j].T @ Q @ psi[j] for j in range(horizon))
    if kt:
        Pt = P_lqr - Q
        H, F = H + theta[kt - 1].T @ Pt @ theta[kt - 1], F + theta[kt - 1].T @ Pt @ psi[kt - 1]
    K = np.linalg.solve(H, F)[0]
    out = {}
    for name, gain in (("mpc", K), ("lqr", K_lqr)):
        M = A - np.outer(B, gain)
        s, e_v = np.array([-1.0, 0.0]), []
        for _ in range(steps):
            s = M @ s
            e_v.append(s[0])
        lam = np.linalg.eigvals(M)
        out[name] = {"gain": gain.tolist(), "poles": [complex(x) for x in lam], "overshoot": float(max(e_v)),
                     "overshoot_step": int(np.argmax(e_v)) + 1}
    return out
