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


# --------------------------------------------------------------------------- more of the sideslip controller

def test_right_turn_mirrors_beta_ref():
    """In a right turn (clockwise circle) the target is -beta*: beta_ref ramps up from 0 by rate T a step."""
    cfg = load_config(None, [SIDESLIP, "controller.check_equilibrium=false"])
    path = make_path({"kind": "circle", "radius": 30.0, "direction": "cw"})
    ctrl = build_controller(cfg, path)
    rate_step = math.radians(ctrl.params.beta_rate) * cfg.mpc.T
    for k in range(3):
        p = path.point(0.5 * k)
        ctrl.step_detail(Measurement(p.x, p.y, p.psi_r - 0.3, 0.3, -0.35, 10.0))
        assert ctrl.beta_ref == pytest.approx(k * rate_step, abs=1e-12)


def _ramp_run(accel_deg: float, steps: int = 200):
    from driftlab.control.sideslip import ramp

    T, rate = 0.05, math.radians(60.0)
    b, r, out = 0.0, 0.0, [(0.0, 0.0)]
    target = math.radians(-30.0)
    for _ in range(steps):
        b, r = ramp(b, r, target, rate * T, math.radians(accel_deg) * T, T)
        out.append((b, r))
    return np.array(out), target, T, rate, math.radians(accel_deg)


@pytest.mark.parametrize("accel_deg", [0.0, 76.0, 400.0])
def test_beta_ref_limiter_respects_its_rate_and_acceleration_and_lands_on_the_target(accel_deg):
    """From rest: beta_ref moves toward the target monotonically, its rate within beta_rate, its rate's change
    within beta_accel T (when set), each step's move equal to the rate it reports, and it ends on the target."""
    run, target, T, rate, accel = _ramp_run(accel_deg)
    b, r = run[:, 0], run[:, 1]
    assert np.all(np.diff(b) <= 1e-15) and b[-1] == pytest.approx(target, abs=1e-12)
    assert np.all(np.abs(r) <= rate + 1e-12)
    assert np.all(b >= target - 1e-12)
    assert np.all(np.abs(np.diff(b)) <= rate * T + 1e-12)  # no step moves faster than beta_rate
    moving = r[1:] != 0.0  # the landing step reports rate 0 and moves by what was left, no more than a step's
    np.testing.assert_allclose(np.diff(b)[moving], T * r[1:][moving], rtol=1e-9, atol=1e-15)
    land = np.nonzero(~moving & (np.diff(b) != 0.0))[0]
    assert len(land) <= 1 and all(abs(b[k + 1] - b[k]) <= (abs(r[k]) + accel * T) * T + 1e-12 for k in land)
    if accel:
        dr = np.abs(np.diff(r))[moving]  # (landing sets the rate to 0 at once)
        assert np.all(dr <= accel * T * (1 + 1e-9))
        assert dr.max() == pytest.approx(accel * T, rel=1e-9)  # the bound is reached


@pytest.mark.parametrize("accel_deg, distance_deg", [(76.0, 30.0), (40.0, 10.0), (200.0, 35.0)])
def test_beta_ref_limiter_is_as_fast_as_its_bounds_allow(accel_deg, distance_deg):
    """The limiter brakes at the last moment (its rate is the one that can still stop, sqrt(2 a e)): from rest it
    reaches the target no later than the continuous rest-to-rest minimum time under the rate bound r and the
    acceleration bound a, 2 sqrt(D / a) (or D / r + r / a when r is reached), and within 4 steps of it."""
    from driftlab.control.sideslip import ramp

    T, r, a, D = 0.05, math.radians(60.0), math.radians(accel_deg), math.radians(distance_deg)
    b, rate, n = 0.0, 0.0, 0
    while b != -D and n < 1000:
        b, rate = ramp(b, rate, -D, r * T, a * T, T)
        n += 1
    t_min = D / r + r / a if D >= r * r / a else 2.0 * math.sqrt(D / a)
    assert t_min - 4 * T <= n * T <= t_min + 1e-9


def test_beta_ref_ahead_starts_moving_at_the_step_whose_curvature_asks_for_drift():
    """The horizon's beta_ref: each step moves toward the target at that step's curvature; from rest on a straight
    whose turn begins at step 6, beta_ref ahead is 0 up to step 5 and -rate T at step 6."""
    cfg = load_config(None, [SIDESLIP, "controller.check_equilibrium=false"])
    ctrl = build_controller(cfg, make_path("circle30"))
    kappa = np.where(np.arange(20) >= 6, 1 / 30, 0.0)
    ahead = ctrl.beta_ref_ahead(kappa)
    rate_step = math.radians(ctrl.params.beta_rate) * cfg.mpc.T
    assert np.all(ahead[:6] == 0.0) and ahead[6] == pytest.approx(-rate_step, abs=1e-12)
    assert ahead[7] == pytest.approx(-2 * rate_step, abs=1e-12)


def test_beta_accel_auto_is_the_yaw_acceleration_the_axle_rate_bounds_give_in_one_step():
    """Not in the paper (docs/derivations.md eq. 10.1): the limiter's largest change of beta_ref's rate in a step,
    times I_z, is the yaw moment (a + b) dFY_max T the two axles add in one step at their rate bounds, per step."""
    cfg = load_config(None, [SIDESLIP, "controller.check_equilibrium=false", "controller.beta_accel_auto=true"])
    ctrl = build_controller(cfg, make_path("circle30"))
    T = cfg.mpc.T
    ahead = ctrl.beta_ref_ahead(np.full(60, 1 / 30))
    accel = abs(ahead[2] - 2.0 * ahead[1] + ahead[0]) / T ** 2  # from rest: the rate grows by accel T a step, rad/s^2
    veh = cfg.controller.vehicle
    assert veh.Iz * accel == pytest.approx((veh.a + veh.b) * cfg.mpc.dFY_max * T, rel=1e-9)


def test_tail_feedforward_turns_the_course_without_a_yaw_moment_within_the_rate_bounds():
    """Past the control horizon the input moves are the force m v d(course rate) perpendicular to the velocity
    (beta), split so that a FYf - b FYr = 0, each row within du_max of the last; a slow enough rise is followed
    exactly, though it sums to many du_max."""
    from driftlab.control.sideslip import tail_feedforward

    m, a, b, beta, v, Nc, Np = VEH.m, VEH.a, VEH.b, -0.5, 10.0, 5, 30
    du_max = np.array((150.0, 150.0, 150.0, 150.0))
    course = 0.3 + 0.004 * np.arange(Np + 1)  # rad/s
    out = tail_feedforward(beta, v, course, m, a, b, Nc, du_max)
    assert out.shape == (Np, 4) and np.all(out[:Nc] == 0.0)
    FX, FY = out[:, 0] + out[:, 1], out[:, 2] + out[:, 3]
    np.testing.assert_allclose(a * out[:, 2] - b * out[:, 3], 0.0, atol=1e-9)
    np.testing.assert_allclose(FX * math.cos(beta) + FY * math.sin(beta), 0.0, atol=1e-9)
    want = m * v * (course[:Np] - course[Nc - 1])
    np.testing.assert_allclose(np.hypot(FX, FY)[Nc:], want[Nc:], rtol=1e-9)
    assert np.abs(out).max() > 5 * du_max[0]
    fast = tail_feedforward(beta, v, 0.3 + 0.5 * np.arange(Np + 1), m, a, b, Nc, du_max)
    assert np.all(np.abs(np.diff(fast, axis=0)) <= du_max + 1e-9)


def test_a_drift_entry_waits_only_while_the_car_has_not_turned_in():
    from driftlab.control.sideslip import waits_for_turn_in

    star, kappa, omega_9 = -0.5, 1 / 30, 0.33
    assert waits_for_turn_in(0.0, 0.0, star, kappa, 0.1, omega_9)  # left turn, yaw rate short of eq. 9's
    assert not waits_for_turn_in(0.0, 0.0, star, kappa, 0.4, omega_9)  # turned in
    assert waits_for_turn_in(0.0, 0.0, -star, -kappa, -0.1, -omega_9)  # the mirror
    assert not waits_for_turn_in(0.0, 0.0, -star, -kappa, -0.4, -omega_9)
    assert not waits_for_turn_in(-0.1, -1.0, star, kappa, 0.1, omega_9)  # a ramp under way never waits
    assert not waits_for_turn_in(0.0, 0.0, 0.0, kappa, 0.1, omega_9)  # grip asked for: nothing to wait for


# --------------------------------------------------------------------------- more of the MPC kernel

def test_mpc_model_cache_sees_a_change_of_the_last_curvature_ahead():
    mp = MPCParams(affine_term=True)
    q = (*mp.Q, 3000.0)
    kappa = np.full(mp.Np + 1, 1 / 30)
    ref = HorizonReference(kappa, 10.0 * kappa, np.full(mp.Np + 1, -0.4))
    warm = LTVMPC(mp, VEH, q)
    _solve(warm, 10.0, 1 / 30, ref, nx=5)
    kappa2 = kappa.copy()
    kappa2[mp.Np - 1] = 1 / 15  # the last step's A only
    ref2 = HorizonReference(kappa2, 10.0 * kappa2, np.full(mp.Np + 1, -0.4))
    H, f = _solve(warm, 10.0, 1 / 30, ref2, nx=5)
    H0, f0 = _solve(LTVMPC(mp, VEH, q), 10.0, 1 / 30, ref2, nx=5)
    np.testing.assert_allclose(H, H0, rtol=1e-12, atol=1e-12 * np.abs(H0).max())
    np.testing.assert_allclose(f, f0, rtol=1e-12, atol=1e-12 * np.abs(f0).max())


def test_a_known_rise_of_beta_ref_lowers_the_predicted_e_beta_by_as_much():
    """e_beta = beta - beta_ref: with the preview, beta_ref rising by D over the first step, the model's next e_beta
    (under the same forces) is D lower than with beta_ref held; nothing else changes."""
    mp = MPCParams(affine_term=True)
    q = (*mp.Q, 3000.0)
    kappa = np.full(mp.Np + 1, 1 / 30)
    x, u = np.array((0.3, -0.05, 0.4, 0.02, -0.01)), np.array((300.0, 900.0, 4000.0, 3500.0))
    nxt = []
    for rise in (0.0, 0.02):
        mpc = LTVMPC(mp, VEH, q)
        beta_ref = -0.4 + rise * np.minimum(np.arange(mp.Np + 1), 1)
        mpc.solve(x, u, -0.4, 10.0, 1 / 30, 10.0, np.zeros(5), 1 / 3, HorizonReference(kappa, 10.0 * kappa, beta_ref))
        nxt.append(mpc.nominal_next(x, u))
    expect = np.zeros(5)
    expect[E_BETA] = -0.02
    np.testing.assert_allclose(nxt[1] - nxt[0], expect, atol=1e-12)


def test_the_next_steps_yaw_reference_enters_only_e_omegas_reference_move():
    """Step 0 of the prediction (eq. 7-8 with the affine term at omega_r[0], not in the paper's frozen form): moving
    omega_r[1] by W changes the model's next state by -W on e_omega alone (e_omega = omega - omega_r)."""
    mp = MPCParams(affine_term=True)
    q = (*mp.Q, 3000.0)
    kappa = np.full(mp.Np + 1, 1 / 30)
    x, u = np.array((0.3, -0.05, 0.4, 0.02, -0.01)), np.array((300.0, 900.0, 4000.0, 3500.0))
    nxt = []
    for w in (0.0, 0.03):
        omega_r = np.full(mp.Np + 1, 1 / 3) + w * (np.arange(mp.Np + 1) >= 1)
        mpc = LTVMPC(mp, VEH, q)
        mpc.solve(x, u, -0.4, 10.0, 1 / 30, 10.0, np.zeros(5), 1 / 3, HorizonReference(kappa, omega_r, np.full(mp.Np + 1, -0.4)))
        nxt.append(mpc.nominal_next(x, u))
    expect = np.zeros(5)
    expect[E_OMEGA] = -0.03
    np.testing.assert_allclose(nxt[1] - nxt[0], expect, atol=1e-12)


def test_qp_octagon_rows_are_the_friction_octagon_of_each_steps_force():
    """The QP's rows on dU say exactly: each axle's force at control step j, u_prev + du_0 + ... + du_j, inside the
    octagon |n_k . F| <= mu Fz cos(pi/8) (eq. 13), for a u_prev away from zero (so its sign in the bounds matters)."""
    mp = MPCParams()
    mpc = LTVMPC(mp, VEH)
    u_prev = np.array((2500.0, -1500.0, 3000.0, 2000.0))
    mpc.solve(np.array((0.2, 0.0, 0.0, 0.0)), u_prev, -0.3, 10.0, 1 / 30, 10.0, np.zeros(4), 1 / 3)
    _, _, A, lo, up = mpc.qp_data()
    n = 4 * mp.Nc
    radius = (VEH.mu * VEH.Fz_f * math.cos(math.pi / 8), VEH.mu * VEH.Fz_r * math.cos(math.pi / 8))
    rng = np.random.default_rng(5)
    agree = {True: 0, False: 0}
    for _ in range(400):
        dU = rng.normal(size=n) * 900.0
        F = u_prev + np.cumsum(dU.reshape(mp.Nc, 4), axis=0)  # (FXf, FXr, FYf, FYr) at each control step
        inside = all(abs(math.cos(t) * F[j, ix] + math.sin(t) * F[j, iy]) <= radius[axle]
                     for j in range(mp.Nc) for axle, (ix, iy) in enumerate(((0, 2), (1, 3)))
                     for t in (0.0, 0.25 * math.pi, 0.5 * math.pi, 0.75 * math.pi))
        rows = A @ dU
        assert bool(np.all((rows >= lo[n:]) & (rows <= up[n:]))) == inside
        agree[inside] += 1
    assert agree[True] > 20 and agree[False] > 20


def test_qp_shortcut_is_the_unconstrained_minimizer_and_checks_every_bound_and_row_to_its_end():
    """z* = -H^-1 f (numpy's solve) on an SPD H of 12 (the Cholesky's four-row blocks); feasible exactly when every
    bound and every row of A (each summed to its ``row_end``) holds, as numpy finds it."""
    from driftlab.kernels.qp import unconstrained_into

    rng = np.random.default_rng(7)
    n, m = 12, 8
    for trial in range(60):
        M = rng.normal(size=(n, n))
        H = M @ M.T + n * np.eye(n)
        f = rng.normal(size=n) * 5.0
        zs = -np.linalg.solve(H, f)
        row_end = rng.integers(1, n + 1, size=m).astype(float)
        A = rng.normal(size=(m, n))
        for r in range(m):
            A[r, int(row_end[r]):] = 0.0
        Az = A @ zs
        lo = np.concatenate((zs - rng.uniform(-0.05, 1.0, n) * np.abs(zs), Az - rng.uniform(-0.05, 1.0, m) * np.abs(Az)))
        up = np.concatenate((zs + rng.uniform(-0.05, 1.0, n) * np.abs(zs), Az + rng.uniform(-0.05, 1.0, m) * np.abs(Az)))
        z = np.empty(n)
        ok = unconstrained_into(z, np.empty((n, n)), H, f, A, lo, up, row_end)
        np.testing.assert_allclose(z, zs, rtol=1e-9, atol=1e-12)
        vals = np.concatenate((zs, Az))
        assert ok == bool(np.all((vals >= lo) & (vals <= up))), trial


# --------------------------------------------------------------------------- more of the EKF

def test_ekf_process_noise_is_a_white_jerk_held_over_the_step():
    """Q of each (state, rate) pair is q (T^2/2, T)(T^2/2, T)': a jerk held over T moves the rate by T and the state
    by T^2/2 (rank one, its ratio T/2), q the squared jerk bound."""
    from driftlab.estimators import jerk_bounds

    T = 0.05
    z0 = np.array((0.0, 0.0, 0.2, -0.45, 0.6, 9.0, 0.3, -0.2, 0.5))
    for belief in (True, False):
        _, Q = _ekf_predict(z0, (2500.0, -1800.0, 5200.0, 6100.0), belief, T)
        jerks = jerk_bounds(belief, VEH.m, VEH.Iz, VEH.a, VEH.b, VEH.mu * VEH.g, MPCParams().dFX_max,
                            MPCParams().dFY_max, z0[5])
        for i in range(3):
            st, rt = 3 + i, 6 + i
            g = np.array((T ** 2 / 2, T))
            np.testing.assert_allclose(Q[np.ix_((st, rt), (st, rt))], jerks[i] ** 2 * np.outer(g, g), rtol=1e-12)
