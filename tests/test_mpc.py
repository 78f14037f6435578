"""Upper layer (eq. 10-14, 17-18): condensed prediction, unconstrained optimum, constrained optimality, octagon,
disturbance estimator. Everything is checked against quantities rebuilt here by stepping the model."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import quadprog
from scipy.optimize import nnls

from driftlab.config import MPCParams, VehicleParams
from driftlab.control.mpc import LTVMPC, DisturbanceEstimator
from driftlab.models.tracking import continuous_matrices, discretize

VEH = VehicleParams()
BIG_VEH = dataclasses.replace(VEH, mu=3.0)  # the largest mu allowed: octagons far from the test points
BIG_MPC = MPCParams(dFX_max=1e12, dFY_max=1e12)


def model(mp: MPCParams, veh: VehicleParams, beta, v, kappa, v_r):
    A, B = continuous_matrices(beta, v, v_r, kappa, veh.m, veh.Iz, veh.a, veh.b, mp.kappa_sq_sign)
    return discretize(A, B, mp.T)


def rollout(Ad, Bd, x, u_prev, dU, Np, Nc):
    """Step x[k+1] = Ad x + Bd u, u = u_prev + cumulative du (du = 0 after Nc). Returns (Np, 4)."""
    dU = np.asarray(dU).reshape(Nc, 4)
    u = np.array(u_prev, float)
    xs = []
    for k in range(Np):
        if k < Nc:
            u = u + dU[k]
        x = Ad @ x + Bd @ u
        xs.append(x)
    return np.array(xs)


def batch(Ad, Bd, x, u_prev, Np, Nc):
    """free response and Theta by superposition of rollouts (independent of the MPC's closed forms)."""
    free = rollout(Ad, Bd, x, u_prev, np.zeros(4 * Nc), Np, Nc).ravel()
    Theta = np.empty((4 * Np, 4 * Nc))
    for i in range(4 * Nc):
        e = np.zeros(4 * Nc)
        e[i] = 1.0
        Theta[:, i] = rollout(Ad, Bd, np.zeros(4), np.zeros(4), e, Np, Nc).ravel()
    return free, Theta


def solve_quadprog(H, f, A, lo, up):
    n = H.shape[0]
    M = np.vstack((np.eye(n), A))
    C = np.vstack((M, -M)).T
    b = np.concatenate((lo, -up))
    return quadprog.solve_qp(H, -f, C, b, 0)[0]


def qp_dU(mpc: LTVMPC):
    """The full dU of the last solve, re-solved from qp_data with an independent solver."""
    H, f, A, lo, up = mpc.qp_data()
    return solve_quadprog(H, f, A, lo, up)


CASES = [
    # x, u_prev, beta, v, kappa, v_r
    (np.array([0.5, -0.1, 0.3, 0.05]), np.array([200.0, 800.0, 3000.0, 2500.0]), -0.5, 9.5, 1 / 30, 10.0),
    (np.array([-1.0, 0.2, -0.5, -0.1]), np.array([-300.0, 1500.0, 4000.0, 5000.0]), 0.1, 12.0, 1 / 18, 11.0),
]


@pytest.mark.parametrize("sign", ["paper", "jacobian"])
@pytest.mark.parametrize("case", range(len(CASES)))
def test_prediction_equals_stepping_the_model(case, sign):
    x, u_prev, beta, v, kappa, v_r = CASES[case]
    mp = MPCParams(kappa_sq_sign=sign)
    mpc = LTVMPC(mp, VEH)
    sol = mpc.solve(x, u_prev, beta, v, kappa, v_r, np.zeros(4))
    assert sol.ok
    dU = qp_dU(mpc)
    np.testing.assert_allclose(dU[:4], sol.du, atol=1e-5 * (1 + np.abs(dU).max()))
    Ad, Bd = model(mp, VEH, beta, v, kappa, v_r)
    ref = rollout(Ad, Bd, x, u_prev, dU, mp.Np, mp.Nc)
    assert mpc.last_prediction.shape == (mp.Np, 4)
    np.testing.assert_allclose(mpc.last_prediction, ref, rtol=1e-6, atol=1e-8)
    # One-step nominal prediction for the estimator (eq. 17): A_d x + B_d (u_prev + du).
    np.testing.assert_allclose(sol.x_next_nominal, Ad @ x + Bd @ sol.u, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sol.u, u_prev + sol.du)


@pytest.mark.parametrize("comp,gamma", [("filtered", 0.98), ("filtered", 0.9), ("direct", 1.0)])
def test_disturbance_correction_blocks(comp, gamma):
    """With d, the prediction gains D_corr block j = gamma^j sum_{i<j} A_d^i d (eq. 18); direct means gamma = 1.

    Uses unconstrained problems so the optimal dU is known in closed form for both solves.
    """
    x, u_prev, beta, v, kappa, v_r = CASES[0]
    mp = dataclasses.replace(BIG_MPC, compensation=comp, gamma=0.98 if comp == "direct" else gamma)
    Ad, Bd = model(mp, BIG_VEH, beta, v, kappa, v_r)
    d = np.array([0.01, -0.004, 0.02, 0.003])
    mpc = LTVMPC(mp, BIG_VEH)
    mpc.solve(x, u_prev, beta, v, kappa, v_r, d)
    H, f, *_ = mpc.qp_data()
    dU = -np.linalg.solve(H, f)
    base = rollout(Ad, Bd, x, u_prev, dU, mp.Np, mp.Nc)
    corr = mpc.last_prediction - base
    acc = np.zeros(4)
    P = np.eye(4)
    for j in range(1, mp.Np + 1):
        acc = acc + P @ d
        P = Ad @ P
        np.testing.assert_allclose(corr[j - 1], gamma ** j * acc, rtol=1e-6, atol=1e-10)


def test_affine_term_adds_accumulated_constant():
    x, u_prev, beta, v, kappa, v_r = CASES[0]
    mp = dataclasses.replace(BIG_MPC, affine_term=True)
    mpc = LTVMPC(mp, BIG_VEH)
    sol = mpc.solve(x, u_prev, beta, v, kappa, v_r, None)
    H, f, *_ = mpc.qp_data()
    dU = -np.linalg.solve(H, f)
    Ad, Bd = model(mp, BIG_VEH, beta, v, kappa, v_r)
    c = mp.T * np.array([0.0, -kappa * v_r, 0.0, 0.0])
    xk, u, ref = x.copy(), u_prev.copy(), []
    for k in range(mp.Np):
        if k < mp.Nc:
            u = u + dU[4 * k:4 * k + 4]
        xk = Ad @ xk + Bd @ u + c
        ref.append(xk)
    np.testing.assert_allclose(mpc.last_prediction, np.array(ref), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(sol.x_next_nominal, Ad @ x + Bd @ sol.u + c, atol=1e-12)


@pytest.mark.parametrize("case", range(len(CASES)))
def test_unconstrained_optimum_is_batch_least_squares(case):
    x, u_prev, beta, v, kappa, v_r = CASES[case]
    x = 0.05 * x
    mp = BIG_MPC
    mpc = LTVMPC(mp, BIG_VEH)
    sol = mpc.solve(x, u_prev, beta, v, kappa, v_r, np.zeros(4))
    assert sol.ok
    Ad, Bd = model(mp, BIG_VEH, beta, v, kappa, v_r)
    free, Theta = batch(Ad, Bd, x, u_prev, mp.Np, mp.Nc)
    qbar = np.tile(mp.Q, mp.Np)
    rbar = np.tile(mp.R, mp.Nc)
    # H and f of eq. 13 against the independently built Theta.
    H, f, A, lo, up = mpc.qp_data()
    np.testing.assert_allclose(H, 2 * (Theta.T @ (qbar[:, None] * Theta) + np.diag(rbar)), rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(f, 2 * Theta.T @ (qbar * free), rtol=1e-8, atol=1e-12)
    # Closed-form unconstrained optimum and the stacked least-squares one agree with the QP's.
    z_closed = -np.linalg.solve(H, f)
    lhs = np.vstack((np.sqrt(qbar)[:, None] * Theta, np.diag(np.sqrt(rbar))))
    rhs = -np.concatenate((np.sqrt(qbar) * free, np.zeros(4 * mp.Nc)))
    z_ls = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    np.testing.assert_allclose(z_closed, z_ls, rtol=1e-6, atol=1e-9 * np.abs(z_ls).max())
    np.testing.assert_allclose(sol.du, z_ls[:4], rtol=1e-5, atol=1e-6 * np.abs(z_ls).max())
    # No constraint is active at the solution (the premise of the test).
    M = np.vstack((np.eye(len(z_ls)), A))
    assert np.all(M @ z_ls < up) and np.all(M @ z_ls > lo)
    np.testing.assert_allclose(mpc.last_prediction.ravel(), free + Theta @ z_ls, rtol=1e-6, atol=1e-9)


def octagon_check(mpc, u_prev, dU, rel=1e-6):
    """Every bound of eq. 13, rebuilt here: increments and each axle's octagon at every control step."""
    mp, veh = mpc.p, mpc.veh
    Nc, T = mp.Nc, mp.T
    dU = dU.reshape(Nc, 4)
    lim = np.array([mp.dFX_max, mp.dFX_max, mp.dFY_max, mp.dFY_max]) * T
    assert np.all(np.abs(dU) <= lim * (1 + rel))
    fac = math.cos(math.pi / 8) if mp.octagon == "inscribed" else 1.0
    u = np.array(u_prev, float)
    n_active = int(np.sum(np.abs(np.abs(dU) - lim) <= lim * rel))
    for j in range(Nc):
        u = u + dU[j]
        for (ix, iy), Fz in (((0, 2), veh.Fz_f), ((1, 3), veh.Fz_r)):
            r = veh.mu * Fz * fac
            for k in range(4):
                th = k * math.pi / 4
                val = abs(math.cos(th) * u[ix] + math.sin(th) * u[iy])
                assert val <= r * (1 + rel), (j, ix, k, val, r)
                n_active += val >= r * (1 - rel)
    return n_active


def kkt_residual(H, f, A, lo, up, z, tol):
    """Stationarity with sign-correct multipliers on the active bounds (NNLS); relative residual."""
    M = np.vstack((np.eye(len(z)), A))
    Mz = M @ z
    scale = np.maximum(np.abs(up), 1.0)
    act_u = np.nonzero(up - Mz <= tol * scale)[0]
    act_l = np.nonzero(Mz - lo <= tol * scale)[0]
    g = H @ z + f
    G = np.hstack((M[act_u].T, -M[act_l].T))
    if G.shape[1] == 0:
        return np.linalg.norm(g) / max(np.linalg.norm(f), 1e-300), 0
    lam, res = nnls(G, -g)
    return res / max(np.linalg.norm(f), 1e-300), len(act_u) + len(act_l)


def cost(H, f, z):
    return 0.5 * z @ H @ z + f @ z


@pytest.mark.parametrize("octagon", ["inscribed", "circumscribed"])
def test_constrained_solution_feasible_and_optimal(octagon):
    mp = MPCParams(octagon=octagon)
    mpc = LTVMPC(mp, VEH)
    fac = math.cos(math.pi / 8) if octagon == "inscribed" else 1.0
    states = [
        # Large errors, axle forces near the octagon: increments and friction both bind.
        (np.array([3.0, 0.4, -2.0, 0.6]), np.array([0.0, 500.0, 0.97 * fac * VEH.mu * VEH.Fz_f, 0.95 * fac * VEH.mu * VEH.Fz_r]),
         -0.6, 8.0, 1 / 30, 10.0),
        (np.array([-2.0, -0.3, 1.5, -0.4]), np.array([1000.0, -2000.0, -0.8 * fac * VEH.mu * VEH.Fz_f, 5000.0]),
         0.3, 11.0, 1 / 18, 10.0),
        (np.array([1.0, 0.1, 0.5, 0.2]), np.array([3000.0, 2000.0, 6000.0, 0.6 * fac * VEH.mu * VEH.Fz_r]),
         -0.4, 10.0, 1 / 30, 10.0),
    ]
    # Consecutive solves also exercise the warm-started update path of the solver.
    for x, u_prev, beta, v, kappa, v_r in states:
        sol = mpc.solve(x, u_prev, beta, v, kappa, v_r, np.zeros(4))
        assert sol.ok and sol.status >= 1
        H, f, A, lo, up = mpc.qp_data()
        z = qp_dU(mpc)
        np.testing.assert_allclose(sol.du, z[:4], atol=1e-4 * (1 + np.abs(z).max()))
        n_act = octagon_check(mpc, u_prev, z)
        assert n_act > 0, "test premise: some constraint must be active"
        # Optimality: against quadprog's cost, and KKT with nonnegative multipliers.
        z_ref = solve_quadprog(H, f, A, lo, up)
        J, Jref = cost(H, f, z), cost(H, f, z_ref)
        assert J == pytest.approx(Jref, rel=1e-5)
        res, n_kkt = kkt_residual(H, f, A, lo, up, z, 1e-7)
        assert n_kkt > 0 and res < 1e-5
        # The QP cost plus the constant ||free||^2_Q is the full cost J of eq. 12, which is >= 0.
        Ad, Bd = model(mp, VEH, beta, v, kappa, v_r)
        free, Theta = batch(Ad, Bd, x, u_prev, mp.Np, mp.Nc)
        qbar, rbar = np.tile(mp.Q, mp.Np), np.tile(mp.R, mp.Nc)
        Y = free + Theta @ z
        assert J + free @ (qbar * free) == pytest.approx(Y @ (qbar * Y) + z @ (rbar * z), rel=1e-8)


def test_infeasible_qp_uses_soft_octagon_with_hard_increment_bounds():
    """u_prev outside the octagon by more than one step of increments can reach: the hard QP is infeasible.

    The documented fallback softens the octagon rows only: increments stay within +-dF_max T, and the
    solution pushes the violating axle back towards the octagon as fast as the rate bounds allow.
    """
    mp = MPCParams()
    mpc = LTVMPC(mp, VEH)
    r_r = VEH.mu * VEH.Fz_r * math.cos(math.pi / 8)
    u_prev = np.array([3000.0, 3500.0, 6000.0, 0.9 * r_r])  # rear: (FX + FY)/sqrt(2) > r_r
    n45 = np.array([1.0, 1.0]) / math.sqrt(2)
    excess = n45 @ u_prev[[1, 3]] - r_r
    assert excess > (mp.dFX_max + mp.dFY_max) * mp.T / math.sqrt(2)  # unreachable in one step
    with pytest.raises(ValueError):
        qp = LTVMPC(mp, VEH)
        qp.solve(np.zeros(4), u_prev, -0.4, 10.0, 1 / 30, 10.0, np.zeros(4))
        solve_quadprog(*qp.qp_data())
    sol = mpc.solve(np.array([1.0, 0.1, 0.5, 0.2]), u_prev, -0.4, 10.0, 1 / 30, 10.0, np.zeros(4))
    assert sol.ok and mpc.soft_solves == 1 and mpc.failures == 0
    lim = np.array([mp.dFX_max, mp.dFX_max, mp.dFY_max, mp.dFY_max]) * mp.T
    assert np.all(np.abs(sol.du) <= lim * (1 + 1e-6))
    # Rear axle moves straight down the 45-degree normal: both its increments at their lower bounds.
    np.testing.assert_allclose(sol.du[[1, 3]], -lim[[1, 3]], rtol=1e-6)


def test_daqp_solution_itself_is_kkt_point():
    """The solution DAQP applied (first block) must coincide with the KKT point; checked on a fresh DAQP solve too."""
    import daqp

    mp = MPCParams()
    mpc = LTVMPC(mp, VEH)
    x = np.array([2.0, 0.3, -1.0, 0.3])
    u_prev = np.array([0.0, 0.0, 0.97 * math.cos(math.pi / 8) * VEH.Fz_f, 4000.0])
    sol = mpc.solve(x, u_prev, -0.4, 9.0, 1 / 30, 10.0, np.zeros(4))
    H, f, A, lo, up = mpc.qp_data()
    z, _, flag, _ = daqp.solve(H, f, A, up, lo, np.zeros(len(up), dtype=np.int32))
    assert flag >= 1
    np.testing.assert_allclose(sol.du, z[:4], atol=1e-6 * (1 + np.abs(z).max()))
    res, n = kkt_residual(H, f, A, lo, up, np.asarray(z), 1e-7)
    assert n > 0 and res < 1e-5


def octagon_faces(mpc):
    """Face normals and radii of the first control step's octagon for each axle, as the QP holds them."""
    n = mpc.n
    H, f, A, lo, up = mpc.qp_data()
    rows = A[: 8]  # j = 0: front (4 directions) then rear
    radii = up[n: n + 8]
    out = []
    for axle, (ix, iy) in enumerate(((0, 2), (1, 3))):
        normals = rows[4 * axle: 4 * axle + 4][:, [ix, iy]]
        out.append((normals, radii[4 * axle: 4 * axle + 4]))
        np.testing.assert_allclose(-lo[n + 4 * axle: n + 4 * axle + 4], radii[4 * axle: 4 * axle + 4])
    return out


def vertices(normals, radii):
    """Intersections of adjacent faces n_k . F = r_k over the 8 half-planes +-n_k."""
    ns = np.vstack((normals, -normals))
    rs = np.concatenate((radii, radii))
    ang = np.arctan2(ns[:, 1], ns[:, 0])
    order = np.argsort(ang)
    ns, rs = ns[order], rs[order]
    V = []
    for k in range(8):
        M = np.vstack((ns[k], ns[(k + 1) % 8]))
        V.append(np.linalg.solve(M, [rs[k], rs[(k + 1) % 8]]))
    return np.array(V), ns, rs


@pytest.mark.parametrize("octagon", ["inscribed", "circumscribed"])
def test_octagon_geometry(octagon):
    mpc = LTVMPC(MPCParams(octagon=octagon), VEH)
    mpc.solve(np.zeros(4), np.zeros(4), 0.0, 10.0, 1 / 30, 10.0, np.zeros(4))
    for (normals, radii), Fz in zip(octagon_faces(mpc), (VEH.Fz_f, VEH.Fz_r)):
        R = VEH.mu * Fz
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-14)
        V, ns, rs = vertices(normals, radii)
        # Regular: 8 unit normals 45 deg apart.
        ang = np.sort(np.arctan2(ns[:, 1], ns[:, 0]))
        np.testing.assert_allclose(np.diff(ang), math.pi / 4, atol=1e-12)
        dist = rs / np.linalg.norm(ns, axis=1)  # distance of each face from the origin
        if octagon == "inscribed":
            np.testing.assert_allclose(np.linalg.norm(V, axis=1), R, rtol=1e-12)
            assert np.all(dist < R)
        else:
            np.testing.assert_allclose(dist, R, rtol=1e-12)  # tangent to the circle
            # The tangent point R n_k lies on the face and on the circle; vertices lie outside.
            for nk, rk in zip(ns, rs):
                assert nk @ (R * nk) == pytest.approx(rk, rel=1e-12)
            np.testing.assert_allclose(np.linalg.norm(V, axis=1), R / math.cos(math.pi / 8), rtol=1e-12)


def test_inscribed_octagon_lies_inside_friction_circle():
    mpc = LTVMPC(MPCParams(octagon="inscribed"), VEH)
    mpc.solve(np.zeros(4), np.zeros(4), 0.0, 10.0, 1 / 30, 10.0, np.zeros(4))
    rng = np.random.default_rng(0)
    for (normals, radii), Fz in zip(octagon_faces(mpc), (VEH.Fz_f, VEH.Fz_r)):
        pts = rng.uniform(-1.2, 1.2, (20000, 2)) * VEH.mu * Fz
        inside = np.all(np.abs(pts @ normals.T) <= radii, axis=1)
        assert inside.sum() > 1000
        assert np.all(np.linalg.norm(pts[inside], axis=1) <= VEH.mu * Fz * (1 + 1e-12))


def test_estimator_none_returns_zeros():
    est = DisturbanceEstimator("none", 0.05, 0.5)
    est.update(np.ones(4))
    est.remember_prediction(np.zeros(4))
    out = est.update(np.array([1.0, 2.0, 3.0, 4.0]))
    assert np.array_equal(out, np.zeros(4))


def test_estimator_direct_is_raw_difference_with_wrapped_angle():
    est = DisturbanceEstimator("direct", 0.05, 0.5)
    assert np.array_equal(est.update(np.ones(4)), np.zeros(4))  # nothing predicted yet
    pred = np.array([0.1, 3.1, -0.2, 0.05])
    est.remember_prediction(pred)
    xm = np.array([0.3, -3.1, 0.1, 0.0])
    d = est.update(xm)
    raw = xm - pred
    raw[1] = math.remainder(raw[1], 2 * math.pi)
    np.testing.assert_allclose(d, raw, atol=1e-12)
    assert abs(d[1]) < 0.1  # -6.2 rad wrapped to the small physical difference


@pytest.mark.parametrize("T,tau", [(0.05, 0.5), (0.05, 0.2), (0.02, 1.0)])
def test_estimator_filtered_converges_geometrically(T, tau):
    est = DisturbanceEstimator("filtered", T, tau)
    d_true = np.array([0.02, -0.01, 0.3, 0.004])
    x = np.zeros(4)
    est.update(x)
    errs = []
    for _ in range(60):
        est.remember_prediction(x - d_true)  # the plant always lands d_true away from the prediction
        errs.append(np.linalg.norm(est.update(x) - d_true))
    errs = np.array(errs)
    ratio = errs[1:] / errs[:-1]
    np.testing.assert_allclose(ratio, math.exp(-T / tau), rtol=1e-9)
    assert errs[0] == pytest.approx(math.exp(-T / tau) * np.linalg.norm(d_true), rel=1e-12)


def test_estimator_filtered_zero_tau_is_direct():
    est = DisturbanceEstimator("filtered", 0.05, 0.0)
    est.update(np.zeros(4))
    est.remember_prediction(np.zeros(4))
    np.testing.assert_allclose(est.update(np.array([1.0, 0.1, 2.0, 3.0])), [1.0, 0.1, 2.0, 3.0])


def test_hard_solver_recovers_after_a_soft_step():
    """feasible -> infeasible (soft) -> feasible: the warm-started hard QP is optimal again afterwards."""
    mp = MPCParams()
    mpc = LTVMPC(mp, VEH)
    r_r = VEH.mu * VEH.Fz_r * math.cos(math.pi / 8)
    seq = [np.array([500.0, 800.0, 3000.0, 2000.0]), np.array([3000.0, 3500.0, 6000.0, 0.9 * r_r]),
           np.array([-500.0, 1000.0, 5000.0, 0.7 * r_r])]
    x = np.array([1.5, 0.2, -0.5, 0.3])
    for i, u_prev in enumerate(seq):
        sol = mpc.solve(x, u_prev, -0.5, 10.0, 1 / 30, 10.0, np.zeros(4))
        assert sol.ok
        if i == 1:
            assert mpc.soft_solves == 1
            continue
        H, f, A, lo, up = mpc.qp_data()
        z = solve_quadprog(H, f, A, lo, up)
        np.testing.assert_allclose(sol.du, z[:4], atol=1e-4 * (1 + np.abs(z).max()))
        octagon_check(mpc, u_prev, z)
        Ad, Bd = model(mp, VEH, -0.5, 10.0, 1 / 30, 10.0)
        np.testing.assert_allclose(mpc.last_prediction, rollout(Ad, Bd, x, u_prev, z, mp.Np, mp.Nc), rtol=1e-5, atol=1e-7)
    assert mpc.soft_solves == 1 and mpc.failures == 0


HAS_ZOH = "discretization" in {f.name for f in dataclasses.fields(MPCParams)}


def zoh_model(mp, veh, beta, v, kappa, v_r):
    """Exact sampling: A_d = e^{AT} (scaling and squaring of a Taylor series), Gamma = int_0^T e^{As} ds (quadrature)."""
    from scipy.integrate import quad_vec
    from scipy.linalg import expm

    A, B = continuous_matrices(beta, v, v_r, kappa, veh.m, veh.Iz, veh.a, veh.b, mp.kappa_sq_sign)
    Gamma = quad_vec(lambda s: expm(A * s), 0.0, mp.T, epsabs=1e-14, epsrel=1e-12)[0]
    # e^{AT} = I + A Gamma (exact identity), checked against expm.
    Ad = np.eye(4) + A @ Gamma
    np.testing.assert_allclose(Ad, expm(A * mp.T), rtol=1e-12, atol=1e-14)
    return Ad, Gamma @ B, Gamma


@pytest.mark.skipif(not HAS_ZOH, reason="no mpc.discretization option")
def test_zoh_prediction_equals_exact_sampling():
    x, u_prev, beta, v, kappa, v_r = CASES[0]
    mp = dataclasses.replace(BIG_MPC, discretization="zoh")
    mpc = LTVMPC(mp, BIG_VEH)
    sol = mpc.solve(x, u_prev, beta, v, kappa, v_r, np.zeros(4))
    H, f, *_ = mpc.qp_data()
    dU = -np.linalg.solve(H, f)
    Ad, Bd, _ = zoh_model(mp, BIG_VEH, beta, v, kappa, v_r)
    np.testing.assert_allclose(mpc.last_prediction, rollout(Ad, Bd, x, u_prev, dU, mp.Np, mp.Nc), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(sol.x_next_nominal, Ad @ x + Bd @ sol.u, rtol=1e-9, atol=1e-12)


@pytest.mark.skipif(not HAS_ZOH, reason="no mpc.discretization option")
def test_zoh_affine_term_is_sampled_exactly():
    x, u_prev, beta, v, kappa, v_r = CASES[0]
    mp = dataclasses.replace(BIG_MPC, discretization="zoh", affine_term=True)
    mpc = LTVMPC(mp, BIG_VEH)
    sol = mpc.solve(x, u_prev, beta, v, kappa, v_r, np.zeros(4))
    Ad, Bd, Gamma = zoh_model(mp, BIG_VEH, beta, v, kappa, v_r)
    c = Gamma @ np.array([0.0, -kappa * v_r, 0.0, 0.0])
    np.testing.assert_allclose(sol.x_next_nominal, Ad @ x + Bd @ sol.u + c, rtol=1e-9, atol=1e-12)


def speed_loop(mpc: LTVMPC, x: np.ndarray, u_prev: np.ndarray, steps: int):
    """The MPC in closed loop with its model on a straight at beta = 0 (eq. 7-8 stepped by this file's own
    Euler model, eq. 17's d_k of the direct estimator fed back): (states, commands, increments) per step."""
    mp = mpc.p
    est = DisturbanceEstimator("direct", mp.T, mp.lp_tau)
    Ad, Bd = model(mp, VEH, 0.0, 10.0, 0.0, 10.0)
    xs, us, dus = [], [], []
    for _ in range(steps):
        d = est.update(x)
        sol = mpc.solve(x, u_prev, 0.0, 10.0, 0.0, 10.0, d)
        est.remember_prediction(sol.x_next_nominal)
        dus.append(sol.du)
        u_prev = sol.u
        x = Ad @ x + Bd @ u_prev
        xs.append(x)
        us.append(u_prev)
    return np.array(xs), np.array(us), np.array(dus)


def test_speed_loop_at_the_rate_bound_is_the_closed_form_and_keeps_no_state():
    """docs/identification.md eq. I.34-I.36: the incremental MPC's only integrator is its command u_prev, held by the
    QP within eq. 13's rate bound, so nothing winds up past it. On a straight at beta = 0 the speed row is a pure
    integrator, e_v' = e_v + T (FXf + FXr) / m. From e_v = -10 m/s the unconstrained optimum asks for more than
    dFX_max T: while the bound holds each axle's force rises by exactly dFX_max T a step, and the speed follows the
    closed form e_v,n = e_v,0 + (T / m) 2 dFX_max T n (n + 1) / 2. Once it releases, the rest of the run is that of a
    fresh controller started at the state (x, u_prev) reached: no integral of the speed error is kept apart from the
    force (a wound-up one would make the two differ). From -1 and -3 m/s, where no bound is met, the loop is linear
    (the responses scale); its overshoot, a share of the initial error, is the weights' (Q, R), and the bound's
    run overshoots by no larger a share."""
    mp = MPCParams()
    step = mp.dFX_max * mp.T
    x0 = np.array([0.0, 0.0, -10.0, 0.0])
    xs, us, dus = speed_loop(LTVMPC(mp, VEH), x0, np.zeros(4), 160)
    at_bound = np.isclose(dus[:, 0], step, rtol=0, atol=1e-9) & np.isclose(dus[:, 1], step, rtol=0, atol=1e-9)
    n = int(np.argmin(at_bound))  # the first step off the bound
    assert n >= 10 and not at_bound[n:].any() and np.all(np.abs(dus[:, :2]) <= step + 1e-9)
    k = np.arange(1, n + 1)
    np.testing.assert_allclose(us[:n, 0] + us[:n, 1], 2 * step * k, rtol=0, atol=1e-9)
    np.testing.assert_allclose(xs[:n, 2], x0[2] + mp.T / VEH.m * 2 * step * k * (k + 1) / 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(xs[:, [0, 1, 3]], 0.0, atol=1e-9)  # the lateral rows stay at rest: a speed loop alone
    fresh_x, fresh_u, _ = speed_loop(LTVMPC(mp, VEH), xs[n - 1], us[n - 1], 160 - n)
    np.testing.assert_allclose(fresh_x, xs[n:], rtol=0, atol=1e-9)
    np.testing.assert_allclose(fresh_u, us[n:], rtol=0, atol=1e-6)
    small = [speed_loop(LTVMPC(mp, VEH), np.array([0.0, 0.0, e0, 0.0]), np.zeros(4), 160) for e0 in (-1.0, -3.0)]
    assert np.all(np.abs(small[1][2][:, :2]) < step)  # no bound met
    np.testing.assert_allclose(small[1][0], 3.0 * small[0][0], rtol=0, atol=1e-9)
    share = small[0][0][:, 2].max() / 1.0
    assert 0.0 < xs[:, 2].max() / abs(x0[2]) <= share
