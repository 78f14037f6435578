"""Sideslip-reference MPC (not in the paper): the time-varying condensing against stepping the model,
its agreement with the paper's closed form when nothing varies, the beta_ref profile, the yaw
reference consistent with it, the refusal of a request without equilibrium, one short closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
import quadprog

from driftlab.config import MPCParams, VehicleParams, load_config
from driftlab.control import build_controller
from driftlab.control.mpc import LTVMPC, HorizonReference
from driftlab.control.sideslip import SideslipController
from driftlab.errors import ConfigError
from driftlab.models.tracking import E_BETA, E_OMEGA, E_PHI, input_matrix, state_matrix, yaw_rate_reference
from driftlab.paths.base import CurvaturePath
from driftlab.signals import Measurement
from driftlab.sim import simulate

VEH = VehicleParams()
Q5 = (2900.0, 2000.0, 1000.0, 7500.0, 3000.0)


def solve_qp(mpc: LTVMPC) -> np.ndarray:
    """The last QP re-solved by quadprog from qp_data (independent of DAQP)."""
    H, f, A, lo, up = mpc.qp_data()
    M = np.vstack((np.eye(H.shape[0]), A))
    return quadprog.solve_qp(H, -f, np.vstack((M, -M)).T, np.concatenate((lo, -up)), 0)[0]


def step_model(mp: MPCParams, x, u_prev, dU, beta, v, v_r, ref: HorizonReference, d=None, gamma=1.0, u_tail=None):
    """x[j+1] = A_j x + B u + c_j stepped one step at a time, every matrix built here from eq. 7-8
    and the e_beta row; c_j written out by hand (the exact affine term and the references' moves)."""
    nx = len(x)
    Bd = mp.T * input_matrix(beta, v, VEH.m, VEH.Iz, VEH.a, VEH.b, nx)
    u = np.array(u_prev, float)
    dU = np.asarray(dU).reshape(mp.Nc, 4)
    xs, D = [], np.zeros(nx)
    for j in range(mp.Np):
        Ad = np.eye(nx) + mp.T * state_matrix(v_r, ref.kappa[j], mp.kappa_sq_sign, nx)
        c = np.zeros(nx)
        if mp.affine_term:
            c[E_PHI] = -mp.T * ref.kappa[j] * v_r
        c[E_OMEGA] = -(ref.omega_r[j + 1] - ref.omega_r[j])
        if nx == 5:
            c[E_BETA] = -mp.T * ref.omega_r[j] - (ref.beta_ref[j + 1] - ref.beta_ref[j])
        if j < mp.Nc:
            u = u + dU[j]
        x = Ad @ x + Bd @ (u if u_tail is None or j < mp.Nc else u + u_tail[j]) + c
        if d is not None:
            D = Ad @ D + d
            xs.append(x + gamma ** (j + 1) * D)
        else:
            xs.append(x)
    return np.array(xs)


def varying_reference(Np: int, nx: int) -> HorizonReference:
    """A curvature switching sign mid-horizon, the yaw and sideslip references moving with it."""
    j = np.arange(Np + 1)
    kappa = np.where(j < Np // 2, 1 / 20, -1 / 20) + 1e-3 * np.sin(j)
    beta_ref = np.clip(-0.35 + 0.04 * np.maximum(j - Np // 2 + 3, 0), -0.35, 0.35)
    omega_r = 9.0 * kappa - np.append(np.diff(beta_ref), 0.0) / 0.05
    return HorizonReference(kappa, omega_r, beta_ref if nx == 5 else None)


@pytest.mark.parametrize("nx,affine", [(4, False), (4, True), (5, True)])
def test_varying_condensing_equals_stepping_the_model(nx, affine):
    mp = MPCParams(affine_term=affine, compensation="direct")
    mpc = LTVMPC(mp, VEH, Q5[:nx])
    ref = varying_reference(mp.Np, nx)
    x = np.array([0.3, -0.05, 0.2, 0.1, -0.02][:nx])
    u_prev = np.array([800.0, 1500.0, 3000.0, 2000.0])
    beta, v, v_r = -0.3, 9.2, 9.0
    d = np.array([0.002, -0.001, 0.01, 0.003, 0.004][:nx])
    sol = mpc.solve(x, u_prev, beta, v, ref.kappa[0], v_r, d, float(ref.omega_r[0]), ref)
    assert sol.ok
    dU = solve_qp(mpc)
    np.testing.assert_allclose(dU[:4], sol.du, atol=1e-5 * (1 + np.abs(dU).max()))
    expect = step_model(mp, x, u_prev, dU, beta, v, v_r, ref, d)
    np.testing.assert_allclose(mpc.last_prediction, expect, rtol=1e-6, atol=1e-8)
    # the estimator's one-step prediction (eq. 17) includes the known moves of the references
    first = step_model(mp, x, u_prev, np.concatenate((sol.du, np.zeros(4 * (mp.Nc - 1)))), beta, v, v_r, ref)[0]
    np.testing.assert_allclose(sol.x_next_nominal, first, rtol=1e-10, atol=1e-12)


def test_input_moves_past_the_control_horizon_enter_as_stepping_the_model_says():
    mp = MPCParams(affine_term=True, compensation="direct")
    mpc = LTVMPC(mp, VEH, Q5)
    ref = varying_reference(mp.Np, 5)
    rng = np.random.default_rng(3)
    u_tail = np.zeros((mp.Np, 4))
    u_tail[mp.Nc:] = rng.normal(0.0, 500.0, (mp.Np - mp.Nc, 4))
    ref = HorizonReference(ref.kappa, ref.omega_r, ref.beta_ref, u_tail)
    x, u_prev = np.array([0.3, -0.05, 0.2, 0.1, -0.02]), np.array([800.0, 1500.0, 3000.0, 2000.0])
    d = np.array([0.002, -0.001, 0.01, 0.003, 0.004])
    sol = mpc.solve(x, u_prev, -0.3, 9.2, ref.kappa[0], 9.0, d, float(ref.omega_r[0]), ref)
    assert sol.ok
    dU = solve_qp(mpc)
    expect = step_model(mp, x, u_prev, dU, -0.3, 9.2, 9.0, ref, d, u_tail=u_tail)
    np.testing.assert_allclose(mpc.last_prediction, expect, rtol=1e-6, atol=1e-8)
    # the one-step prediction of eq. 17 does not see them (row 0 is inside the control horizon)
    first = step_model(mp, x, u_prev, np.concatenate((sol.du, np.zeros(4 * (mp.Nc - 1)))), -0.3, 9.2, 9.0, ref)[0]
    np.testing.assert_allclose(sol.x_next_nominal, first, rtol=1e-10, atol=1e-12)


def test_tail_feedforward_turns_the_models_course_at_the_rate_asked_without_yaw_moment():
    """Unbounded, each tail move changes the course rate of the model (B of eq. 8, built here) by the asked-for
    change, and the speed and the yaw rate not at all; rows before Nc are zero. With eq. 13's rate bounds each
    component moves toward that move by at most its bound per row and reaches it where the bound does not cut in."""
    from driftlab.control.sideslip import tail_feedforward

    mp = MPCParams()
    beta, v = math.radians(-20.0), 9.1
    Np, Nc = mp.Np, mp.Nc
    course = np.full(Np + 1, 0.45)
    course[18:] = np.linspace(0.45, -0.45, 6).tolist() + [-0.45] * (Np + 1 - 24)  # a curvature reversal
    B = input_matrix(beta, v, VEH.m, VEH.Iz, VEH.a, VEH.b, 5)
    free = tail_feedforward(beta, v, course, VEH.m, VEH.a, VEH.b, Nc, np.full(4, 1e12))
    assert free.shape == (Np, 4) and np.all(free[:Nc] == 0.0)
    rates = free @ B.T  # the change of each error's rate
    np.testing.assert_allclose(rates[Nc:, E_PHI], course[Nc:Np] - course[Nc - 1], atol=1e-9)
    np.testing.assert_allclose(rates[:, E_BETA], rates[:, E_PHI], atol=1e-12)  # the same force term
    np.testing.assert_allclose(rates[:, 2], 0.0, atol=1e-9)  # e_v: no along-velocity force
    np.testing.assert_allclose(rates[:, 3], 0.0, atol=1e-9)  # e_omega: no yaw moment
    du_max = np.array([mp.dFX_max, mp.dFX_max, mp.dFY_max, mp.dFY_max]) * mp.T
    tail = tail_feedforward(beta, v, course, VEH.m, VEH.a, VEH.b, Nc, du_max)
    steps = np.diff(np.vstack((np.zeros(4), tail)), axis=0)
    assert np.all(np.abs(steps) <= du_max * (1 + 1e-12)) and np.all(tail[:Nc] == 0.0)
    short = free - tail  # what the bounds have not let through yet: never overshot, zero where not cut
    assert np.all(short * free >= -1e-9)
    assert np.any(np.abs(short[:, 2:]) > 1.0)  # the reversal asks for more than dFY_max T per step
    reached = np.abs(steps) < du_max * (1 - 1e-9)
    np.testing.assert_allclose(tail[reached], free[reached], atol=1e-9)


@pytest.mark.parametrize("comp,gamma", [("direct", 1.0), ("filtered", 0.9), ("none", 0.98)])
def test_varying_condensing_with_frozen_references_is_the_paper_form(comp, gamma):
    """Constant references: the recursion gives the closed-form blocks of eq. 11 and D_corr of eq. 18."""
    mp = MPCParams(affine_term=True, compensation=comp, gamma=gamma)
    x = np.array([0.3, -0.05, 0.2, 0.1, -0.02])
    u_prev = np.array([800.0, 1500.0, 3000.0, 2000.0])
    d = np.array([0.002, -0.001, 0.01, 0.003, 0.004])
    n = mp.Np + 1
    ref = HorizonReference(np.full(n, 1 / 30), np.full(n, 0.31), np.full(n, -0.4))
    frozen, varying = LTVMPC(mp, VEH, Q5), LTVMPC(mp, VEH, Q5)
    frozen.solve(x, u_prev, -0.45, 9.8, 1 / 30, 10.0, d, 0.31)
    varying.solve(x, u_prev, -0.45, 9.8, 1 / 30, 10.0, d, 0.31, ref)
    for a, b in zip(frozen.qp_data(), varying.qp_data()):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(a).max())
    np.testing.assert_allclose(frozen.last_prediction, varying.last_prediction, rtol=1e-8, atol=1e-10)


def test_preview_needs_euler():
    mp = MPCParams(discretization="zoh")
    ref = varying_reference(mp.Np, 4)
    with pytest.raises(ConfigError):
        LTVMPC(mp, VEH).solve(np.zeros(4), np.zeros(4), 0.0, 10.0, 0.0, 10.0, None, 0.0, ref)


class StraightCurve(CurvaturePath):
    """Straight, then a left turn, then a right turn: kappa 0 | +1/20 | -1/20."""

    def __init__(self):
        super().__init__("test", 10.0, lambda s: 0.0 if s < 30 else (1 / 20 if s < 60 else -1 / 20), length=200.0)


def controller(**kw) -> SideslipController:
    cfg = load_config(None, ['controller.kind="sideslip-mpc"', *(f"controller.{k}={v}" for k, v in kw.items())])
    return SideslipController(cfg, StraightCurve(), cfg.controller.params)


def test_beta_ref_profile_sign_zero_on_straights_and_rate_limit():
    ctrl = controller(beta_ref=-25.0, beta_rate=50.0)
    s = np.arange(0.0, 120.0, 0.5)
    kappa = np.array([ctrl.path.point(si).kappa_r for si in s])
    ref = ctrl.beta_ref_ahead(kappa)
    step = math.radians(50.0) * ctrl.T
    assert np.all(np.abs(np.diff(ref)) <= step * (1 + 1e-12))
    target = np.array([ctrl.target(k) for k in kappa])
    assert np.all(target[s < 30] == 0.0)
    assert np.all(target[(s >= 30) & (s < 60)] == pytest.approx(math.radians(-25.0)))  # left turn: beta < 0
    assert np.all(target[s >= 60] == pytest.approx(math.radians(25.0)))  # mirrored in the right turn
    # the ramp reaches each target and then holds it (a reversal takes 2 beta* / rate)
    assert ref[np.searchsorted(s, 45.0)] == pytest.approx(math.radians(-25.0))
    assert ref[-1] == pytest.approx(math.radians(25.0))
    n_rev = 2 * 25.0 / 50.0 / ctrl.T
    i0 = np.searchsorted(s, 60.0)
    assert np.count_nonzero(np.abs(np.diff(ref[i0 - 1:])) > 0) == pytest.approx(n_rev, abs=1)


def test_beta_ref_acceleration_limit_stops_on_the_target():
    ctrl = controller(beta_ref=-25.0, beta_rate=50.0, beta_accel=300.0)
    s = np.arange(0.0, 120.0, 0.5)
    ref = ctrl.beta_ref_ahead(np.array([ctrl.path.point(si).kappa_r for si in s]))
    rate = np.diff(ref) / ctrl.T
    T = ctrl.T
    assert np.all(np.abs(rate) <= math.radians(50.0) * (1 + 1e-9))
    # the rate changes by at most accel T per step, except on the step that lands on the target
    jumps = np.abs(np.diff(rate)) > math.radians(300.0) * T * (1 + 1e-9)
    landed = np.isin(ref[2:], (0.0, math.radians(-25.0), math.radians(25.0)))
    assert np.all(landed[jumps])
    assert np.all(ref >= math.radians(-25.0) - 1e-12) and np.all(ref <= math.radians(25.0) + 1e-12)  # no overshoot
    assert ref[-1] == pytest.approx(math.radians(25.0))


def test_rate_bound_acceleration_limit_is_a_yaw_moment_step_the_axles_can_make_in_one_step():
    """beta_accel_auto: on a circle omega_r = kappa v - beta_ref_dot, so I_z times the change of d(omega_r)/dt per step
    is the yaw-moment step the reference asks for. A corner of the limiter changes beta_ref's acceleration by at most
    2 beta_accel (from speeding up to braking, the middle of a reversal), so that step is at most twice what the rate
    bounds of eq. 13 let a FYf - b FYr move in one step, (a + b) dFY_max T (front and rear moving oppositely), and at
    most once that from or to a constant rate; the landing on the target is exempt."""
    ctrl = controller(beta_ref=-20.0, beta_rate=30.0, beta_accel_auto="true")
    mp, veh = ctrl.mp, ctrl.vehicle
    moment_step = (veh.a + veh.b) * mp.dFY_max * mp.T  # N m, by hand
    assert ctrl.accel_step / mp.T == pytest.approx(moment_step / veh.Iz, rel=1e-12)
    assert math.degrees(ctrl.accel_step / mp.T) == pytest.approx(75.95, abs=0.01)  # the defaults
    s = np.arange(0.0, 160.0, 0.45)  # 9 m/s: one step
    kappa = np.array([ctrl.path.point(si).kappa_r for si in s])
    ref = ctrl.beta_ref_ahead(kappa)
    omega_r = 9.0 * kappa[:-1] - np.diff(ref) / mp.T
    step = veh.Iz * np.abs(np.diff(np.diff(omega_r) / mp.T))  # uses kappa[j..j+2], ref[j..j+3]
    n = len(step)
    same_kappa = (kappa[:n] == kappa[1:n + 1]) & (kappa[1:n + 1] == kappa[2:n + 2])
    on_target = np.isin(ref, (0.0, math.radians(-20.0), math.radians(20.0)))
    landing = on_target[1:n + 1] | on_target[2:n + 2] | on_target[3:n + 3]
    checked = same_kappa & ~landing
    assert np.count_nonzero(checked) > 20
    assert np.all(step[checked] <= 2.0 * moment_step * (1 + 1e-9))
    rate = np.abs(np.diff(ref)) / mp.T
    cruise = np.isclose(rate[1:n + 1], math.radians(30.0)) | np.isclose(rate[2:n + 2], math.radians(30.0))
    assert np.count_nonzero(checked & cruise) > 5  # beta_rate 30: the ramps reach the rate limit
    assert np.all(step[checked & cruise] <= moment_step * (1 + 1e-9))
    assert ref[-1] == pytest.approx(math.radians(20.0))  # lands on the right turn's target
    assert np.max(rate) <= math.radians(30.0) * (1 + 1e-12)
    # with the auto limit off, beta_accel is used as given
    assert controller(beta_accel=150.0).accel_step == pytest.approx(math.radians(150.0) * mp.T)


def test_turn_in_wait_only_holds_an_entry_from_rest_at_zero():
    from driftlab.control.sideslip import waits_for_turn_in

    left, b = 1 / 30, math.radians(-30.0)
    assert waits_for_turn_in(0.0, 0.0, b, left, 0.1, 0.33)  # still turning in: wait
    assert not waits_for_turn_in(0.0, 0.0, b, left, 0.34, 0.33)  # turned in: go
    assert waits_for_turn_in(0.0, 0.0, -b, -left, -0.1, -0.33)  # mirrored
    assert not waits_for_turn_in(0.0, 0.0, 0.0, 0.0, 0.0, 0.33)  # a straight: nothing to enter
    assert not waits_for_turn_in(0.0, 1.0, b, left, 0.1, 0.33)  # a reversal passing through 0 never waits
    assert not waits_for_turn_in(-0.01, 0.0, b, left, 0.1, 0.33)  # a drift under way never waits


def test_entry_turn_in_starts_the_ramp_when_the_yaw_rate_reaches_eq_9():
    """circle30 (nominal plant) from the start on the tangent, omega = 0: beta_ref stays 0 while omega is short of the
    logged omega_r (eq. 9 while beta_ref rests), and ramps from the step after it is reached."""
    r = simulate(load_config(None, ['controller.kind="sideslip-mpc"', "controller.entry_turn_in=true"]), duration=3.0,
                 prediction_times=())
    c = r.columns
    moving = np.nonzero(c["beta_ref"] != 0.0)[0]
    assert len(moving) and moving[0] > 2
    k = moving[0]
    assert np.all(c["omega"][:k] < c["omega_r"][:k])  # waiting: omega_r is eq. 9's (beta_ref at rest)
    assert c["beta_ref"][k] == pytest.approx(-math.radians(60.0) * 0.05)  # one step of the rate limit
    # from step k omega_r is eq. 9's minus the planned beta_ref_dot (one rate step on): eq. 9's was reached at k
    omega_9 = c["omega_r"][k] + (c["beta_ref"][k + 1] - c["beta_ref"][k]) / 0.05
    assert c["omega"][k] >= omega_9


def test_midstep_allocation_state_is_the_measurement_at_a_drift_equilibrium():
    """At the equilibrium of section 9 (total force m v^2/R perpendicular to the velocity, F_Y split b/L, a/L, omega
    = v/R) eq. 1's rates vanish, so the middle of the held step is the measurement; off it, the state moves by T/2
    times the rates of eq. 1 written out here."""
    ctrl = controller()
    veh = ctrl.vehicle
    assert ctrl.params.allocation_midstep
    R, v, beta = 30.0, 10.0, math.radians(-30.0)
    F = veh.m * v ** 2 / R
    FX, FY = -F * math.sin(beta), F * math.cos(beta)
    u = np.array((0.5 * FX, 0.5 * FX, veh.b / veh.L * FY, veh.a / veh.L * FY))
    meas = Measurement(0.0, 0.0, 0.0, beta, v / R, v)
    np.testing.assert_allclose(ctrl._allocation_state(meas, u), (beta, v / R, v), atol=1e-12)
    u2 = u + np.array((100.0, -50.0, 400.0, -300.0))
    got = ctrl._allocation_state(meas, u2)
    fx, fy = u2[0] + u2[1], u2[2] + u2[3]
    rates = ((fy * math.cos(beta) - fx * math.sin(beta)) / (veh.m * v) - v / R,
             (veh.a * u2[2] - veh.b * u2[3]) / veh.Iz, (fx * math.cos(beta) + fy * math.sin(beta)) / veh.m)
    np.testing.assert_allclose(got, np.array((beta, v / R, v)) + 0.5 * ctrl.T * np.array(rates), rtol=1e-12)


def test_yaw_reference_subtracts_beta_ref_rate_and_the_horizon_sees_it():
    ctrl = controller(beta_ref=-20.0, beta_rate=40.0)
    mp = ctrl.mp
    v_r = ctrl.cfg.scenario.v_ref
    # on the left turn just before the switch to the right one: the ramp ahead is in the horizon
    s0 = 60.0 - 0.3 * v_r * mp.Np * mp.T
    p = ctrl.path.point(s0)
    ctrl.s = s0
    ctrl.beta_ref = math.radians(-20.0)
    ctrl._started = True
    meas = Measurement(p.x, p.y, p.psi_r + 0.35, -0.35, 0.4, 9.8)
    x, omega_r, horizon = ctrl._tracking(meas, ctrl.reference.at(meas, s0))
    e_phi = x[E_PHI]
    b = horizon.beta_ref
    assert b[0] == pytest.approx(math.radians(-20.0)) and b[-1] > b[0]  # the reversal starts inside the horizon
    omega_9 = yaw_rate_reference(0.0, e_phi, 1 / 20, v_r, mp.k1, mp.k2)
    kappa = np.array([ctrl.path.point(s0 + v_r * j * mp.T).kappa_r for j in range(mp.Np + 1)])
    np.testing.assert_allclose(horizon.kappa, kappa)
    expect = omega_9 + v_r * (kappa - kappa[0]) - np.diff(np.append(b, ctrl._ramp(b[-1], 0.0, ctrl.target(
        ctrl.path.point(s0 + v_r * (mp.Np + 1) * mp.T).kappa_r))[0])) / mp.T
    np.testing.assert_allclose(horizon.omega_r, expect, atol=1e-12)
    assert omega_r == pytest.approx(expect[0])
    assert x[E_BETA] == pytest.approx(-0.35 - b[0])
    assert x[E_OMEGA] == pytest.approx(0.4 - expect[0])


def test_request_without_equilibrium_is_refused_in_one_line():
    # m v^2 / R = 5333 N on circle30 at 10 m/s; a belief of mu 0.3 gives 4709 N of grip in all
    cfg = load_config(None, ['controller.kind="sideslip-mpc"', "controller.vehicle.mu=0.3"])
    with pytest.raises(ConfigError) as exc:
        build_controller(cfg, StraightCurve())
    assert "no drift equilibrium" in str(exc.value) and "\n" not in str(exc.value)
    cfg = load_config(None, ['controller.kind="sideslip-mpc"', "controller.vehicle.mu=0.3",
                             "controller.check_equilibrium=false"])
    assert isinstance(build_controller(cfg, StraightCurve()), SideslipController)


def test_short_closed_loop_holds_the_commanded_sideslip():
    """10 s on circle30 (nominal plant): beta goes to beta_ref = -30 deg, not to the paper's emergent ~-35."""
    r = simulate(load_config(None, ['controller.kind="sideslip-mpc"']), duration=10.0, prediction_times=())
    c = r.columns
    assert r.metrics["status"] == "ok"
    last = c["t"] >= 8.0
    np.testing.assert_allclose(c["beta_ref"][last], math.radians(-30.0))
    assert np.max(np.abs(np.degrees(c["beta"][last]) + 30.0)) < 2.0
    assert np.all(c["beta"][last] * c["omega"][last] < 0)  # a drift: sideslip against the yaw rate
    assert np.max(np.abs(c["e_d_true"][last])) < 0.2
    assert set(("e_beta", "beta_ref")) <= set(c)


def test_paper_preview_follows_the_curvature_ahead():
    from driftlab.control.hierarchical import HierarchicalController

    cfg = load_config(None, ["controller.preview=true"])
    path = StraightCurve()
    ctrl = HierarchicalController(cfg, path, preview=True)
    s0, v_r, mp = 55.0, cfg.scenario.v_ref, cfg.mpc
    p = path.point(s0)
    meas = Measurement(p.x, p.y + 0.2, p.psi_r + 0.1, -0.1, 0.3, 10.2)
    x, omega_r, hz = ctrl._tracking(meas, ctrl.reference.at(meas, s0))
    kappa = np.array([path.point(s0 + v_r * j * mp.T).kappa_r for j in range(mp.Np + 1)])
    np.testing.assert_allclose(hz.kappa, kappa)
    assert kappa[0] > 0 > kappa[-1]  # the switch to the right turn is inside the horizon
    np.testing.assert_allclose(hz.omega_r, omega_r + v_r * (kappa - kappa[0]))
    assert x.shape == (4,) and hz.beta_ref is None


def test_delivered_lateral_torque_gives_the_commanded_body_fx():
    """At the steering limit the torque makes body FX = command with the lateral force the tire delivers."""
    from driftlab.control.hierarchical import HierarchicalController
    from driftlab.tires.simple_mf import axle_body_force

    cfg = load_config(None, ['controller.saturation="delivered-lateral"'])
    ctrl = HierarchicalController(cfg, StraightCurve(), saturation="delivered-lateral")
    veh, tire = cfg.controller.vehicle, cfg.controller.tire
    d_max = math.radians(cfg.mpc.delta_max)
    theta, FX = -0.64, 900.0  # alpha = theta + delta_max = -1.9 deg: well inside the friction circle
    torque = ctrl.saturated_torque(-d_max, 123.0, FX, -2000.0, theta, veh.Fz_r, 1)
    FXb, FYb, util = axle_body_force(-d_max, torque, theta + d_max, veh.Fz_r, veh.mu, *tire.axle(True), veh.r)
    assert util < 1.0 and FXb == pytest.approx(FX, abs=1e-6)
    # not at the limit: eq. 20's torque is kept
    assert ctrl.saturated_torque(-0.3, 123.0, FX, -2000.0, theta, veh.Fz_r, 1) == 123.0


def test_projected_torque_is_the_nearest_deliverable_force():
    """saturation = "projected": at the steering limit the wheel force is the point nearest the command among those
    the axle delivers there (eq. 2's lateral force, any wheel Fx within mu Fz), found here by brute force."""
    from driftlab.control.hierarchical import HierarchicalController
    from driftlab.tires.simple_mf import lateral_force

    cfg = load_config(None, ['controller.saturation="projected"'])
    ctrl = HierarchicalController(cfg, StraightCurve(), saturation="projected")
    veh, tire = cfg.controller.vehicle, cfg.controller.tire
    d_max = math.radians(cfg.mpc.delta_max)
    theta = -0.63  # alpha = theta + delta_max, about -1.3 deg at -delta_max
    cap = veh.mu * veh.Fz_r
    fy = lateral_force(theta + d_max, veh.Fz_r, veh.mu, *tire.axle(True))
    fx_grid = np.linspace(-cap, cap, 400001)
    fx_grid = fx_grid[np.hypot(fx_grid, fy) <= cap]  # the chord the axle can deliver at -delta_max
    cd, sd = math.cos(-d_max), math.sin(-d_max)
    bx, by = fx_grid * cd - fy * sd, fx_grid * sd + fy * cd  # eq. 17 inverted: body frame
    for FX, FY in ((300.0, -2600.0), (1300.0, -5000.0), (3000.0, -5000.0), (-800.0, 900.0), (-4000.0, 3500.0)):
        torque = ctrl.saturated_torque(-d_max, 123.0, FX, FY, theta, veh.Fz_r, 1)
        best = fx_grid[np.argmin(np.hypot(bx - FX, by - FY))]
        assert torque / veh.r == pytest.approx(best, abs=cap * 2.0 / 400000 * 2)
        eq20 = FX * cd + FY * sd  # eq. 20's wheel Fx, kept wherever it lies on the chord
        if abs(eq20) < fx_grid[-1]:
            assert torque == pytest.approx(eq20 * veh.r, rel=1e-12)
    clipped = ctrl.saturated_torque(-d_max, 0.0, 3000.0, -5000.0, theta, veh.Fz_r, 1)
    assert math.hypot(clipped / veh.r, fy) == pytest.approx(cap, rel=1e-12)  # on the friction circle
    # not at the limit: eq. 20's torque is kept
    assert ctrl.saturated_torque(-0.3, 123.0, 1300.0, -5000.0, theta, veh.Fz_r, 1) == 123.0


@pytest.mark.parametrize("slip", [0.5, 0.95, 1.5])  # alpha / peak slip: the chord long, short, and past the peak
def test_projected_torque_keeps_eq_2s_lateral_force_where_eq_20_loses_it(slip):
    """At the steering limit with a command whose eq. 20 wheel Fx leaves the friction circle: the nominal plant's
    axle (axle_body_force, which scales an over-circle force back onto the circle) delivers eq. 2's full lateral
    force under the projected torque, on the circle (utilization 1), and less lateral force under eq. 20's."""
    from driftlab.control.hierarchical import HierarchicalController
    from driftlab.tires.simple_mf import axle_body_force, lateral_force, peak_slip

    cfg = load_config(None, [])
    ctrl = HierarchicalController(cfg, StraightCurve(), saturation="projected")
    veh, tire = cfg.controller.vehicle, cfg.controller.tire
    B, C = tire.axle(True)
    d_max = math.radians(cfg.mpc.delta_max)
    alpha = -slip * peak_slip(B, C)
    theta = alpha - d_max  # the rear's velocity angle that puts alpha at delta = -delta_max
    fy = lateral_force(alpha, veh.Fz_r, veh.mu, B, C)
    FX, FY = 4000.0, -4000.0  # eq. 20's wheel Fx = FX cos d + FY sin d, about 5.6 kN: outside the circle
    eq20 = (FX * math.cos(-d_max) + FY * math.sin(-d_max)) * veh.r
    projected = ctrl.saturated_torque(-d_max, eq20, FX, FY, theta, veh.Fz_r, 1)

    def wheel_lateral(torque):
        FXb, FYb, util = axle_body_force(-d_max, torque, alpha, veh.Fz_r, veh.mu, B, C, veh.r)
        return -FXb * math.sin(-d_max) + FYb * math.cos(-d_max), util

    fy_projected, util_projected = wheel_lateral(projected)
    fy_eq20, util_eq20 = wheel_lateral(eq20)
    assert fy_projected == pytest.approx(fy, rel=1e-9) and util_projected == pytest.approx(1.0, abs=1e-9)
    assert util_eq20 == pytest.approx(1.0) and abs(fy_eq20) < abs(fy) * 0.999
