"""Tests against the plausible one-line bugs of issue 21 row 17 (the code written in round 2: the sideslip
controller, drift profiles, waypoints, the equilibrium check, the estimator, the MPC kernel, the sweep journal,
metrics, gym, the double-track plant). Each checks the code against something independent of it: a closed form,
central differences of the code's own model, a fresh uncached build, brute force over the path, a definition
written out here. docs/testing.md ("round 3") lists the mutants each one catches."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.config import MPCParams, VehicleParams, load_config
from driftlab.control import build_controller
from driftlab.control.mpc import LTVMPC, HorizonReference
from driftlab.estimators import NX as EKF_NX, ekf_step
from driftlab.models.tracking import E_BETA, E_OMEGA, wrap_angle
from driftlab.paths import make_path
from driftlab.signals import Measurement

VEH = VehicleParams()
SIDESLIP = 'controller.kind="sideslip-mpc"'


# --------------------------------------------------------------------------- sideslip controller

def test_e_beta_is_measured_against_the_present_beta_ref_of_the_rate_limiter():
    """e_beta = beta - beta_ref(t_k): the horizon's step 0 is now (HorizonReference's definition), and beta_ref(t_k) is
    the rate limiter's closed form from rest, -min(k rate T, |beta*|) in a left turn (step 0 does not move it)."""
    cfg = load_config(None, [SIDESLIP, "controller.check_equilibrium=false"])
    path = make_path("circle30")
    ctrl = build_controller(cfg, path)
    rate_step = math.radians(ctrl.params.beta_rate) * cfg.mpc.T
    star = math.radians(ctrl.params.beta_ref)
    beta, omega, v = -0.3, 0.35, cfg.scenario.v_ref
    for k in range(4):
        s = 0.5 * k
        p = path.point(s)
        meas = Measurement(p.x, p.y, p.psi_r - beta, beta, omega, v)  # on the path, course along it
        out = ctrl.step_detail(meas)
        beta_ref_k = math.copysign(min(k * rate_step, abs(star)), star)
        assert ctrl.beta_ref == pytest.approx(beta_ref_k, abs=1e-12)
        assert out.errors[E_BETA] == pytest.approx(beta - beta_ref_k, abs=1e-12)
        # omega_r[0] = eq. 9 (on the path, e_d = e_phi = 0: kappa v) - beta_ref's coming move / T
        move = math.copysign(min((k + 1) * rate_step, abs(star)), star) - beta_ref_k
        assert out.omega_r == pytest.approx(v / 30.0 - move / cfg.mpc.T, abs=1e-9)
        assert out.errors[E_OMEGA] == pytest.approx(omega - out.omega_r, abs=1e-12)


# --------------------------------------------------------------------------- equilibrium check

def test_drift_demand_is_checked_at_the_tightest_curvature_found_by_brute_force():
    """drift_demands gives, per (beta, v), the largest |kappa| over the run's reach (docs: steering and grip demands
    grow with |kappa|); here against a dense scan of the spiral, whose curvature grows along it."""
    from driftlab.experiments.equilibrium import drift_demands

    cfg = load_config(None, [SIDESLIP], parts={"path": {"kind": "spiral"}})
    path = make_path({"kind": "spiral"})
    params = cfg.controller.params
    demands = drift_demands(path, cfg, params)
    assert len(demands) == 1  # one beta_ref, one speed
    kappa, beta, v = demands[0]
    assert (beta, v) == (params.beta_ref, cfg.scenario.v_ref)
    reach = min(cfg.scenario.v_ref * (cfg.scenario.duration or path.default_duration), path.length)
    scan = np.abs([path.kappa(s) for s in np.linspace(0.0, reach, 20001)])
    assert scan.max() > 1.5 * scan[scan > params.kappa_straight].min()  # the test can tell tight from loose
    assert kappa == pytest.approx(scan.max(), rel=2e-3)


# --------------------------------------------------------------------------- gym

def test_gym_observed_e_phi_is_eq4_of_the_measured_state():
    """obs e_phi = wrap(psi + beta - psi_r) (eq. 4) with psi_r of the path at the measurement's projection; the
    vehicle driven into a sideslip first, so the beta term is not zero."""
    import driftlab.gym as dgym

    env = dgym.DriftEnv("circle30", plant="nominal")
    obs, info = env.reset(seed=0)
    seen = 0.0
    for _ in range(12):
        obs, _, terminated, truncated, info = env.step(np.array((0.0, 0.3, 0.2, -0.4)))
        m = info["measurement"]
        proj = env.path.project(m.x, m.y, 0.0)
        assert obs[env.obs_names.index("e_phi")] == pytest.approx(wrap_angle(m.psi + m.beta - proj.psi_r), abs=1e-9)
        assert obs[env.obs_names.index("e_d")] == pytest.approx(proj.e_d, abs=1e-9)
        assert obs[env.obs_names.index("beta")] == pytest.approx(m.beta, abs=1e-12)
        seen = max(seen, abs(m.beta))
        assert not (terminated or truncated)
    assert seen > 0.02


# --------------------------------------------------------------------------- MPC kernel's model cache

def _solve(mpc: LTVMPC, v_r: float, kappa_r: float, horizon=None, nx: int = 4):
    x = np.array((0.3, -0.05, 0.4, 0.02, -0.01)[:nx])
    u_prev = np.array((300.0, 900.0, 4000.0, 3500.0))
    mpc.solve(x, u_prev, -0.4, 10.0, kappa_r, v_r, np.zeros(nx), v_r * kappa_r, horizon)
    H, f, *_ = mpc.qp_data()
    return H.copy(), f.copy()


@pytest.mark.parametrize("discretization", ["euler", "zoh"])
def test_mpc_model_cache_follows_v_r_and_kappa_r_as_a_fresh_build_does(discretization):
    """The kernel keeps A_j and the horizon weights while (v_r, kappa) stay; a QP after a change of either must be the
    QP of a controller built afresh at the new values."""
    mp = MPCParams(discretization=discretization)
    warm = LTVMPC(mp, VEH)
    _solve(warm, 10.0, 1 / 30)
    for v_r, kappa_r in ((12.0, 1 / 30), (12.0, 1 / 20), (12.0, 1 / 20)):
        H, f = _solve(warm, v_r, kappa_r)
        H0, f0 = _solve(LTVMPC(mp, VEH), v_r, kappa_r)
        np.testing.assert_allclose(H, H0, rtol=1e-12, atol=1e-12 * np.abs(H0).max())
        np.testing.assert_allclose(f, f0, rtol=1e-12, atol=1e-12 * np.abs(f0).max())


def test_mpc_model_cache_with_a_preview_follows_v_r_and_the_curvatures_ahead():
    mp = MPCParams(affine_term=True)
    Np = mp.Np
    q = (*mp.Q, 3000.0)

    def horizon(k0):
        kappa = k0 + 1e-3 * np.arange(Np + 1)
        return HorizonReference(kappa, 10.0 * kappa, -0.4 + 0.01 * np.arange(Np + 1))

    warm = LTVMPC(mp, VEH, q)
    _solve(warm, 10.0, 1 / 30, horizon(1 / 30), nx=5)
    for v_r, k0 in ((12.0, 1 / 30), (12.0, 1 / 25)):
        H, f = _solve(warm, v_r, k0, horizon(k0), nx=5)
        H0, f0 = _solve(LTVMPC(mp, VEH, q), v_r, k0, horizon(k0), nx=5)
        np.testing.assert_allclose(H, H0, rtol=1e-12, atol=1e-12 * np.abs(H0).max())
        np.testing.assert_allclose(f, f0, rtol=1e-12, atol=1e-12 * np.abs(f0).max())


# --------------------------------------------------------------------------- EKF

HUGE_R = np.full(6, 1e30)  # the measurement update leaves the prediction as it is (K ~ 1e-30)


def _ekf_predict(z, forces, belief=True, T=0.05, P=None):
    """(z, P) after ekf_step's prediction (the update made inert by HUGE_R)."""
    z = np.array(z, dtype=float)
    P = np.zeros((EKF_NX, EKF_NX)) if P is None else np.array(P, dtype=float)
    veh = np.array((VEH.m, VEH.Iz, VEH.a, VEH.b, VEH.mu * VEH.g))
    ekf_step(z, P, np.zeros((EKF_NX, 6)), np.zeros(6), HUGE_R, np.asarray(forces, float), belief, veh,
             MPCParams().dFX_max, MPCParams().dFY_max, T, 1.0)
    return z, P


def _ekf_jacobian(z, forces, belief=True):
    """F of the filter's covariance prediction P' = F P F' + Q, read column by column: P = eps e_j e_j'."""
    _, Q = _ekf_predict(z, forces, belief)
    F = np.empty((EKF_NX, EKF_NX))
    for j in range(EKF_NX):
        P = np.zeros((EKF_NX, EKF_NX))
        P[j, j] = 1.0
        M = _ekf_predict(z, forces, belief, P=P)[1] - Q
        F[:, j] = M[:, j] / math.sqrt(M[j, j])  # F[j, j] = 1 + O(T) > 0
    return F


@pytest.mark.parametrize("belief", [True, False])
@pytest.mark.parametrize("forces", [(2500.0, -1800.0, 5200.0, 6100.0), (-900.0, 3000.0, -4000.0, 2500.0)])
def test_ekf_jacobian_is_the_central_difference_of_its_own_prediction(belief, forces):
    """The EKF's F (eq. 1 of the belief under the commanded forces, Euler over T, the course at mid-step) against
    central differences of the prediction ekf_step itself makes; a drift state with every force term non-zero."""
    z0 = np.array((3.0, -2.0, 0.7, -0.45, 0.6, 9.0, 0.3, -0.2, 0.5))
    F = _ekf_jacobian(z0, forces, belief)
    num = np.empty_like(F)
    for j in range(EKF_NX):
        h = 1e-6 * max(1.0, abs(z0[j]))
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        num[:, j] = (_ekf_predict(zp, forces, belief)[0] - _ekf_predict(zm, forces, belief)[0]) / (2 * h)
    np.testing.assert_allclose(F, num, atol=1e-6, rtol=1e-5)


def test_ekf_prediction_is_eq1_of_the_belief_over_one_step():
    """The predicted (beta, omega, v) = Euler step of eq. 1 (written out here) plus the rate states."""
    z0 = np.array((0.0, 0.0, 0.2, -0.45, 0.6, 9.0, 0.3, -0.2, 0.5))
    forces = (2500.0, -1800.0, 5200.0, 6100.0)
    T = 0.05
    z, _ = _ekf_predict(z0, forces, T=T)
    FX, FY = forces[0] + forces[1], forces[2] + forces[3]
    beta, omega, v = z0[3], z0[4], z0[5]
    beta_dot = (FY * math.cos(beta) - FX * math.sin(beta)) / (VEH.m * v) - omega + z0[6]
    omega_dot = (VEH.a * forces[2] - VEH.b * forces[3]) / VEH.Iz + z0[7]
    v_dot = (FX * math.cos(beta) + FY * math.sin(beta)) / VEH.m + z0[8]
    chi = z0[2] + beta + 0.5 * T * (omega + beta_dot)
    expect = (v * T * math.cos(chi), v * T * math.sin(chi), z0[2] + T * omega, beta + T * beta_dot,
              omega + T * omega_dot, v + T * v_dot, *z0[6:])
    np.testing.assert_allclose(z, expect, rtol=1e-12, atol=1e-12)
