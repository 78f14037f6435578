"""mpc.terminal_cost (not in the paper; docs/derivations.md section 18): the DARE's terminal weight against the
infinite-horizon LQR computed independently (Riccati value iteration on the model in the inputs u, no change of
coordinates), and the speed loop's overshoot against its explicit condensing (eq. 18.7-18.9)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from driftlab.config import MPCParams, VehicleParams, load_config
from driftlab.control.mpc import LTVMPC
from driftlab.control.terminal import speed_loop, terminal_weight
from driftlab.models.tracking import E_V, input_matrix, state_matrix

Q5 = (2900.0, 2000.0, 1000.0, 7500.0, 3000.0)
"""sideslip-mpc's five output weights at its defaults (mpc.Q and beta_weight)."""


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, iterations: int = 20000) -> np.ndarray:
    """K of the infinite-horizon LQR (du = -K z) by the Riccati difference equation run to its fixed point."""
    P = Q.copy()
    for _ in range(iterations):
        K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        P_next = Q + A.T @ P @ (A - B @ K)
        P_next = 0.5 * (P_next + P_next.T)
        if np.max(np.abs(P_next - P)) <= 1e-15 * np.max(np.abs(P)):
            break
        P = P_next
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)


@pytest.mark.parametrize("kind, Np, Nc", [("dare", 12, 12), ("dare-nc", 30, 8)])
def test_first_move_is_the_infinite_horizon_lqr_gains(kind, Np, Nc):
    """Frozen model at beta -0.4 rad, kappa 0.05 1/m (every row coupled), no disturbance, no affine term, a start
    small enough that no bound is met: with nothing held within the horizon the first increment is -K z_0 of the
    LQR on z = (x, u_prev) (eq. 18.6), to 1e-8."""
    veh = VehicleParams()
    mp = MPCParams(Np=Np, Nc=Nc, terminal_cost=kind, compensation="none")
    mpc = LTVMPC(mp, veh, Q5)
    beta, v, kappa = -0.4, 10.0, 0.05
    x = np.array([0.02, -0.01, -0.05, 0.01, 0.005])
    u_prev = np.array([30.0, 10.0, 40.0, -20.0])
    sol = mpc.solve(x, u_prev, beta, v, kappa, v, None)
    assert mpc.qp_routes["unconstrained"] == 1 and mpc.terminal_failures == 0
    A = np.eye(5) + mp.T * state_matrix(v, kappa, mp.kappa_sq_sign, 5)
    B = mp.T * input_matrix(beta, v, veh.m, veh.Iz, veh.a, veh.b, 5)
    A_bar = np.block([[A, B], [np.zeros((4, 5)), np.eye(4)]])
    B_bar = np.vstack((B, np.eye(4)))
    K = lqr_gain(A_bar, B_bar, np.diag([*Q5, 0, 0, 0, 0]), np.diag(mp.R))
    du = -K @ np.concatenate((x, u_prev))
    np.testing.assert_allclose(sol.du, du, rtol=0, atol=1e-8 * np.max(np.abs(du)))
    # and the default horizon (input held from Nc = 8 to Np = 30) moves otherwise: the option is not the identity
    held = LTVMPC(dataclasses.replace(mp, Np=30, Nc=8, terminal_cost="none"), veh, Q5).solve(x, u_prev, beta, v, kappa,
                                                                                              v, None)
    assert np.max(np.abs(held.du - du)) > 1e-3 * np.max(np.abs(du))


def test_terminal_weight_is_the_lqr_cost_to_go_in_the_kernels_coordinates():
    """P_t of eq. 18.4 in (x, v = B_d u) equals P - blkdiag(Q, 0) of the LQR in (x, u) (value iteration): the
    change of coordinates of eq. 18.3 loses nothing, though the DARE in u has no stabilizing solution."""
    mp, veh = MPCParams(), VehicleParams()
    A = np.eye(5) + mp.T * state_matrix(10.0, 0.05, "paper", 5)
    B = mp.T * input_matrix(-0.4, 10.0, veh.m, veh.Iz, veh.a, veh.b, 5)
    Pt = terminal_weight(A, B, Q5, mp.R)
    A_bar = np.block([[A, B], [np.zeros((4, 5)), np.eye(4)]])
    B_bar = np.vstack((B, np.eye(4)))
    Qz, R = np.diag([*Q5, 0, 0, 0, 0]), np.diag(mp.R)
    P = Qz.copy()
    for _ in range(20000):
        P = Qz + A_bar.T @ P @ A_bar - A_bar.T @ P @ B_bar @ np.linalg.solve(R + B_bar.T @ P @ B_bar, B_bar.T @ P @ A_bar)
    P -= Qz
    T_xu = np.block([[np.eye(5), np.zeros((5, 4))], [np.zeros((5, 5)), B]])  # (x, u) -> (x, B u)
    lifted = T_xu.T @ np.block([[Pt[0], Pt[1]], [Pt[1].T, Pt[2]]]) @ T_xu
    np.testing.assert_allclose(lifted, P, rtol=0, atol=1e-8 * np.max(np.abs(P)))


def closed_loop_speed(mp: MPCParams, e_v0: float, steps: int = 200) -> float:
    """The MPC alone on its own model on a straight at beta 0 from e_v0 at zero force: max e_v / |e_v0|."""
    mpc, x, u, e_v = LTVMPC(mp, VehicleParams()), np.array([0.0, 0.0, e_v0, 0.0]), np.zeros(4), []
    for _ in range(steps):
        sol = mpc.solve(x, u, 0.0, 10.0, 0.0, 10.0, None)
        u, x = sol.u, sol.x_next_nominal
        e_v.append(x[E_V])
    assert mpc.qp_routes["unconstrained"] == steps
    return max(e_v) / abs(e_v0)


def test_speed_loop_overshoot_is_the_explicit_gains_and_the_lqrs_with_the_terminal_cost():
    """Eq. 18.7-18.9: the kernel's closed loop on a straight (the block windup's 38.3 %) is the explicit condensing's
    of the two-state subsystem (e_v, F_X) to 1e-9; with the DARE's weight and nothing held it is the LQR's (4.3 %);
    with the input held from Nc = 8 the loop does not overshoot."""
    mp = load_config(None, []).mpc
    veh = VehicleParams()
    ref = {(kind, nc): speed_loop(mp.T, veh.m, mp.Q[E_V], tuple(mp.R[:2]), mp.Np, nc, kind)
           for kind, nc in (("none", 8), ("dare", 30), ("dare", 8))}
    sigma = closed_loop_speed(mp, -1.0)
    assert sigma == pytest.approx(ref["none", 8]["mpc"]["overshoot"], abs=1e-9)
    assert round(100 * sigma, 1) == 38.3
    lqr = ref["dare", 30]["lqr"]["overshoot"]
    assert ref["dare", 30]["mpc"]["overshoot"] == pytest.approx(lqr, abs=1e-10)
    assert ref["dare", 8]["mpc"]["overshoot"] <= 0.0
    assert closed_loop_speed(dataclasses.replace(mp, Nc=30, terminal_cost="dare"), -1.0) == pytest.approx(lqr, abs=1e-9)
    assert closed_loop_speed(dataclasses.replace(mp, terminal_cost="dare-nc"), -1.0) == pytest.approx(lqr, abs=1e-9)
    assert 0.04 < lqr < 0.05
    assert closed_loop_speed(dataclasses.replace(mp, terminal_cost="dare"), -1.0) <= 0.0



@pytest.mark.parametrize("kind", ["dare", "dare-nc"])
def test_steady_state_with_an_offset_is_kept(kind):
    """Eq. 18.5's steady input: at x = 0 with u_prev the input that holds it against the affine term and the
    disturbance (B_d u = -(c + d)), every predicted output is zero, so the optimum is du = 0; a terminal weight taken
    about u = 0 instead would pull the forces off it (the drift's lateral forces are such an offset)."""
    veh = VehicleParams()
    mp = MPCParams(terminal_cost=kind, compensation="direct", gamma=1.0, affine_term=True)
    beta, v, kappa = -0.5, 10.0, 1 / 15.0
    B = mp.T * input_matrix(beta, v, veh.m, veh.Iz, veh.a, veh.b, 5)
    c = np.zeros(5)
    c[1], c[4] = -kappa * v * mp.T, -kappa * v * mp.T  # eq. 7's affine term (e_phi, e_beta rows), omega_r = kappa v
    w = np.array([200.0, 300.0, 2500.0, 3500.0])
    d = B @ w - c  # a disturbance that the input w cancels together with c
    mpc = LTVMPC(mp, veh, Q5)
    sol = mpc.solve(np.zeros(5), -w, beta, v, kappa, v, d, omega_r=kappa * v)
    assert mpc.qp_routes["unconstrained"] == 1
    np.testing.assert_allclose(sol.du, 0.0, atol=1e-9 * np.max(np.abs(w)))
    moved = LTVMPC(mp, veh, Q5).solve(np.zeros(5), np.zeros(4), beta, v, kappa, v, d, omega_r=kappa * v)
    assert np.max(np.abs(moved.du)) > 1.0  # and away from it the MPC does move


def test_profile_terminal_sets_the_mpc_key_and_the_default_stays_the_papers(capsys):
    """sideslip-mpc's profile 'terminal' is mpc.terminal_cost "dare" (a dotted key of a section it reads, set as it
    is; the kind's own keys keep their controller. prefix); the default stays none, and --set after it wins."""
    import tomllib

    from driftlab.cli import main
    from driftlab.control import profile_sets

    assert profile_sets("sideslip-mpc", "terminal") == ['mpc.terminal_cost="dare"']
    assert profile_sets("sideslip-mpc", "cautious") == ['controller.mu_plan="band"', "controller.speed_plan=true"]
    base = ['controller.kind="sideslip-mpc"']
    assert load_config(None, base).mpc.terminal_cost == "none"
    assert load_config(None, base + profile_sets("sideslip-mpc", "terminal")).mpc.terminal_cost == "dare"
    assert main(["config", "--controller", "sideslip-mpc", "--profile", "terminal",
                 "--set", 'mpc.terminal_cost="dare-nc"']) == 0
    assert tomllib.loads(capsys.readouterr().out)["mpc"]["terminal_cost"] == "dare-nc"
