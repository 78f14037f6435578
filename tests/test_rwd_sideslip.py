"""rwd-sideslip (issue 22 item 3, not in the paper): the RWD-FWS model's analytic linearization against finite
differences, the speed-free steady state against the closed-form force and moment balance with the rear on its
friction circle, the bounded one-step QP against brute force, the refusals, and the closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.cli import main
from driftlab.config import load_config
from driftlab.control import CONTROLLERS
from driftlab.control.rwd_drift import RwdDriftModel
from driftlab.control.rwd_sideslip import DRIFT, F_YR, GRIP, RwdSideslipController, box_qp_2, tracking_matrices
from driftlab.errors import ConfigError
from driftlab.models.tracking import error_rates
from driftlab.paths import build_path
from driftlab.sim import build_loop, simulate

P1 = ['vehicle.preset="rwd-sedan"', 'controller.kind="rwd-sideslip"', "path.radius=14.23", "scenario.v_ref=8.54"]
P1_MF = ['tire.kind="mf"', "tire.B_f=-21.6", "tire.C_f=1.3", "tire.B_r=-26.8", "tire.C_r=1.3"]
"""Issue 22's P1 car (Hindiyeh & Gerdes 2014), with its Fiala tyre and as the simple MF of its TOML."""
KAPPA = 1.0 / 14.23
ST = ["controller.h_cg=0"]
"""The single-track belief (one axle on its static load each), instead of the preset's wheel loads."""
DT = ['plant.kind="double-track"', 'plant.tire="section"']
ENTRY = CONTROLLERS.profile_sets("rwd-sideslip", "entry")


def controller(sets):
    cfg = load_config(None, sets)
    return RwdSideslipController(cfg, build_path(cfg.path, cfg.controller.vehicle), cfg.controller.params)


@pytest.mark.parametrize("tire", [[], P1_MF], ids=["fiala", "mf"])
@pytest.mark.parametrize("x, u", [((-0.35, 0.6, 8.5), (-0.2, 2200.0)), ((-0.05, 0.55, 8.5), (0.05, 500.0)),
                                  ((0.02, 0.3, 10.0), (0.03, -800.0))], ids=["drift", "near-limit", "grip-braking"])
def test_the_analytic_linearization_matches_finite_differences_of_the_model(tire, x, u):
    cfg = load_config(None, P1 + ST + tire)
    model = RwdDriftModel(cfg.controller.vehicle, cfg.controller.tire)
    A, B = model.linearize(np.array(x), np.array(u))
    Af, Bf = model.jacobians(np.array(x), np.array(u))  # central differences of eq. 1 with the tyres
    np.testing.assert_allclose(A, Af, rtol=1e-5, atol=1e-6 * np.max(np.abs(Af)))
    np.testing.assert_allclose(B, Bf, rtol=1e-5, atol=1e-6 * np.max(np.abs(Bf)))


def test_the_tracking_rows_match_finite_differences_of_the_error_dynamics():
    """eq. 4-5 (driftlab.models.tracking.error_rates) with the model's forces, differenced about the steady state."""
    c = controller(P1)
    eq = c.steady_state(DRIFT, KAPPA, math.radians(-20.0), 8.54)
    A, B = tracking_matrices(c.model, KAPPA, eq)
    veh = c.veh

    def f(z, u):
        e_d, e_phi, beta, omega, v = z
        F = c.model.forces(beta, omega, v, u[0], u[1])
        r = error_rates(e_d, e_phi, beta, omega, v, KAPPA, *F, veh.m, veh.Iz, veh.a, veh.b, beta_ref_dot=0.0)
        return np.array((r[0], r[1], r[4], r[3], r[2]))  # e_d, e_phi, beta, omega, v

    z0, u0 = np.array((0.0, 0.0, eq[0], KAPPA * eq[1], eq[1])), eq[2:]
    np.testing.assert_allclose(f(z0, u0), 0.0, atol=1e-8)  # a steady state of the tracking model too
    hz, hu = np.array((1e-5, 1e-6, 1e-6, 1e-6, 1e-5)), np.array((1e-6, 1e-2))
    Af = np.column_stack([(f(z0 + h * e, u0) - f(z0 - h * e, u0)) / (2 * h) for h, e in zip(hz, np.eye(5))])
    Bf = np.column_stack([(f(z0, u0 + h * e) - f(z0, u0 - h * e)) / (2 * h) for h, e in zip(hu, np.eye(2))])
    np.testing.assert_allclose(A, Af, rtol=1e-5, atol=1e-7 * np.max(np.abs(Af)))
    np.testing.assert_allclose(B, Bf, rtol=1e-5, atol=1e-7 * np.max(np.abs(Bf)))


@pytest.mark.parametrize("tire", [[], P1_MF], ids=["fiala", "mf"])
@pytest.mark.parametrize("beta_deg", [-10.0, -20.0, -35.0])
def test_the_speed_free_drift_balances_forces_and_moment_with_the_rear_on_its_circle(tire, beta_deg):
    c = controller(P1 + ST + tire)
    beta = math.radians(beta_deg)
    eq = c.steady_state(DRIFT, KAPPA, beta, 8.54)
    assert eq is not None and eq[0] == beta
    v, delta, fxr = eq[1:]
    veh = c.veh
    FXf, FXr, FYf, FYr = c.model.forces(beta, KAPPA * v, v, delta, fxr)
    Fn = veh.m * v * v * KAPPA  # steady circle: m v^2 / R perpendicular to the velocity, no yaw moment
    assert FXf + FXr == pytest.approx(-Fn * math.sin(beta), abs=1e-6 * Fn)
    assert FYf + FYr == pytest.approx(Fn * math.cos(beta), abs=1e-6 * Fn)
    assert veh.a * FYf == pytest.approx(veh.b * FYr, abs=1e-6 * Fn * veh.L)
    assert FXf == pytest.approx(-FYf * math.tan(delta), abs=1e-6 * Fn)  # an undriven front pushes across its wheel
    # the rear on its friction circle: Fiala's slides (its slip beyond full sliding, 13.2), eq. 2's pair (F_xr, F_y0)
    # lies outside and is scaled onto it (16.12), delivering less than the command
    assert math.hypot(FXr, FYr) == pytest.approx(veh.mu * veh.Fz_r, rel=1e-9)
    assert 0.0 < FXr <= fxr < c.fx_max


def test_the_drift_speed_barely_moves_with_beta_but_fixes_it():
    """For RWD at a fixed radius the drift's speed is pinned near sqrt(mu g R) (the rear on its circle): why the
    controller lets the speed float instead of holding v_r (docs/derivations.md section 16)."""
    c = controller(P1 + ST)
    v = [c.steady_state(DRIFT, KAPPA, math.radians(b), 8.54)[1] for b in (-10.0, -20.0, -30.0)]
    assert np.all(np.diff(v) < 0.0) and v[0] - v[-1] < 0.2
    assert abs(v[1] - math.sqrt(c.veh.mu * c.veh.g / KAPPA)) < 0.05 * v[1]


def test_grip_mode_holds_the_speed_and_on_a_straight_the_steady_state_is_straight_driving():
    c = controller(P1 + ST)
    eq = c.steady_state(GRIP, 0.0, 0.0, 8.54)
    np.testing.assert_allclose(eq, (0.0, 8.54, 0.0, 0.0), atol=1e-9)
    g = c.steady_state(GRIP, 1.0 / 40.0, 0.0, 8.0)
    assert g[1] == 8.0 and np.max(np.abs(c.model.rates(np.array((g[0], 8.0 / 40.0, 8.0)), g[2:]))) < 1e-8
    # leaving a drift for grip: the grip branch, not the drift root at v_r that the drift's state is near
    c.eq, c.mode = c.steady_state(DRIFT, KAPPA, math.radians(-20.0), 8.54), DRIFT
    g = c.steady_state(GRIP, KAPPA, 0.0, 7.0)
    assert abs(math.degrees(g[0])) < 5.0 and np.max(np.abs(c.model.rates(np.array((g[0], 7.0 * KAPPA, 7.0)), g[2:]))) < 1e-8


def test_the_bounded_one_step_qp_is_the_brute_force_minimum():
    rng = np.random.default_rng(3)
    for _ in range(50):
        M = rng.normal(size=(2, 2))
        H = M @ M.T + 0.1 * np.eye(2)
        g = rng.normal(size=2) * 3
        lo, hi = -rng.uniform(0.1, 1.0, 2), rng.uniform(0.1, 1.0, 2)
        u, active = box_qp_2(H, g, lo, hi)
        X, Y = np.meshgrid(np.linspace(lo[0], hi[0], 401), np.linspace(lo[1], hi[1], 401))
        P = np.stack((X.ravel(), Y.ravel()), axis=1)
        costs = np.einsum("ij,jk,ik->i", P, H, P) + 2 * P @ g
        assert u @ H @ u + 2 * g @ u <= costs.min() + 1e-9
        assert np.all(u >= lo - 1e-12) and np.all(u <= hi + 1e-12)
        free = np.linalg.solve(H, -g)
        assert active == bool(np.any((free < lo) | (free > hi)))


def test_it_needs_a_rear_driven_belief():
    with pytest.raises(ConfigError, match="needs controller.vehicle.drivetrain"):
        build_loop(load_config(None, ['controller.kind="rwd-sideslip"']))


def test_a_drift_without_a_steady_state_is_refused_in_one_line(capsys, tmp_path):
    rc = main(["run", "--vehicle", "rwd-sedan", "--controller", "rwd-sideslip", "--set", "path.radius=14.23",
               "--set", "controller.beta_ref=-20", "--set", "mpc.delta_max=5", "--no-plots", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "no RWD-FWS steady state" in err


def test_it_enters_and_holds_the_drift_for_a_few_seconds_on_the_nominal_plant():
    r = simulate(load_config(None, P1 + ST + ['plant.kind="nominal"']), 3.0, progress=False, prediction_times=())
    assert r.metrics["status"] == "ok"
    beta = np.degrees(np.asarray(r.columns["beta"]))
    assert np.all(np.abs(beta[-10:] + 20.0) < 3.0)
    assert np.asarray(r.columns["torque_f"]).max() == 0.0 and np.asarray(r.columns["delta_r"]).max() == 0.0


@pytest.mark.slow
def test_on_the_nominal_plant_it_holds_beta_and_the_path_with_the_speed_floating():
    """The nominal plant's axles are on their static loads: its truth is the single-track belief's."""
    r = simulate(load_config(None, P1 + ST + ['plant.kind="nominal"']), 60.0, progress=False, prediction_times=())
    m = r.metrics
    assert m["status"] == "ok" and abs(m["steady_beta_error_deg"]) <= 1.0
    t, e_d = np.asarray(r.columns["t"]), np.asarray(r.columns["e_d_true"])
    assert np.max(np.abs(e_d[t > 40.0])) < 0.01


def test_the_wheel_loads_are_the_double_track_plants_at_the_steady_turns_accelerations():
    from driftlab.plants.double_track import DoubleTrackPlant, _loads

    cfg = load_config(None, P1 + DT)  # the preset's belief: its double-track plant's geometry
    c = RwdSideslipController(cfg, build_path(cfg.path), cfg.controller.params)
    P = DoubleTrackPlant(cfg.vehicle, cfg.plant.params, section=cfg.tire).model_params
    beta, omega, v = math.radians(-20.0), 0.6, 8.6
    (fl, fr), (rl, rr) = c.model.wheel_loads(beta, omega, v)
    ax, ay = -omega * v * math.sin(beta), omega * v * math.cos(beta)  # the steady turn's body accelerations
    np.testing.assert_allclose((fl, fr, rl, rr), _loads(ax, ay, P), rtol=1e-12)
    assert fl + fr + rl + rr == pytest.approx(c.veh.m * c.veh.g, rel=1e-12)


@pytest.mark.parametrize("tire", [[], P1_MF], ids=["fiala", "mf"])
def test_with_vanishing_load_transfer_the_wheels_are_the_axle(tire):
    flat = controller(P1 + tire + ["controller.h_cg=1e-9"])
    axle = controller(P1 + ST + tire)
    for x, u in (((-0.35, 0.6, 8.5), (-0.2, 2200.0)), ((0.02, 0.3, 10.0), (0.03, -800.0))):
        np.testing.assert_allclose(flat.model.forces(*x, *u), axle.model.forces(*x, *u), rtol=1e-7, atol=1e-6)


@pytest.mark.parametrize("tire", [[], P1_MF], ids=["fiala", "mf"])
def test_the_drift_on_wheel_loads_balances_with_each_rear_wheel_within_its_circle(tire):
    c = controller(P1 + tire)
    beta = math.radians(-20.0)
    eq = c.steady_state(DRIFT, KAPPA, beta, 8.54)
    v, delta, fxr = eq[1:]
    veh = c.veh
    FXf, FXr, FYf, FYr = c.model.forces(beta, KAPPA * v, v, delta, fxr)
    Fn = veh.m * v * v * KAPPA
    assert FXf + FXr == pytest.approx(-Fn * math.sin(beta), abs=1e-6 * Fn)
    assert FYf + FYr == pytest.approx(Fn * math.cos(beta), abs=1e-6 * Fn)
    assert veh.a * FYf == pytest.approx(veh.b * FYr, abs=1e-6 * Fn * veh.L)
    _, rear = c.model.wheel_loads(beta, KAPPA * v, v)
    assert rear[0] < rear[1]  # the inner (left) rear wheel is the lighter in a left turn
    assert 0.5 * fxr < veh.mu * rear[0]  # the drive each wheel gets stays within the lighter one's circle
    if not tire:  # both rear wheels slide: the pair gives sum sqrt((mu F_z,i)^2 - (F_xr / 2)^2)
        assert FYr == pytest.approx(sum(math.sqrt((veh.mu * F) ** 2 - (0.5 * fxr) ** 2) for F in rear), rel=1e-9)
    else:  # eq. 2's wheels on their circles (16.12), each delivering sqrt((mu F_z,i)^2 - F_y,i^2) of its command
        assert FXr < fxr


@pytest.mark.slow
def test_with_the_presets_wheel_loads_it_holds_beta_minus_20_for_60_s_on_the_double_track_plant():
    """Issue 22's first acceptance row with the defaults: ok and the steady sideslip (measured: 5e-6 deg), the speed
    floating to the plant's own drift speed, but the entry's RMS e_d (measured 0.89 m) above 0.3 m."""
    m = simulate(load_config(None, P1 + DT), 60.0, progress=False, prediction_times=()).metrics
    assert m["status"] == "ok" and abs(m["steady_beta_error_deg"]) <= 1.0
    assert abs(m["steady_state_lateral_error"]) < 0.01 and m["steady_speed"] != pytest.approx(8.54, abs=0.02)


@pytest.mark.slow
def test_issue_22_acceptance_p1_holds_beta_minus_20_for_60_s_on_the_double_track_plant():
    """Issue 22's first acceptance row under the profile 'entry' (measured: RMS 0.27 m, steady 1e-6 deg)."""
    m = simulate(load_config(None, P1 + DT + ENTRY), 60.0, progress=False, prediction_times=()).metrics
    assert m["status"] == "ok" and abs(m["steady_beta_error_deg"]) <= 1.0 and m["rms_lateral_error"] <= 0.3


@pytest.mark.slow
def test_the_single_track_belief_loses_the_path_on_the_presets_double_track_plant():
    """The cause of the gap the wheel loads close (docs/vehicles.md section 6)."""
    r = simulate(load_config(None, P1 + ST + DT), 60.0, progress=False, prediction_times=())
    assert r.metrics["status"] == "off_path"


def test_beta_ref_follows_the_paths_drift_profile_mirrored_in_a_right_turn_and_0_on_a_straight():
    c = controller(P1 + ["path.beta_from=[0, 60]", "path.beta=[-20, 0]"])
    assert c.target(10.0, KAPPA) == pytest.approx(math.radians(-20.0))
    assert c.target(10.0, -KAPPA) == pytest.approx(math.radians(20.0))
    assert c.target(70.0, KAPPA) == 0.0 and c.target(10.0, 0.0) == 0.0


@pytest.mark.slow
def test_drift_and_grip_sections_alternate_on_the_nominal_plant():
    """A circle whose profile asks for a drift on 60 m of each lap and grip on the rest, at v_r 7 m/s: in grip the
    speed is held, in the drift the sideslip (the speed rises to the drift's own)."""
    sets = P1[:-1] + ST + ["scenario.v_ref=7", "path.beta_from=[0, 60]", "path.beta=[-20, 0]", 'plant.kind="nominal"']
    r = simulate(load_config(None, sets), 40.0, progress=False, prediction_times=())
    assert r.metrics["status"] == "ok"
    e_beta = np.degrees(np.abs(np.asarray(r.columns["beta"]) - np.asarray(r.columns["beta_ref"])))
    grip = np.asarray(r.columns["beta_ref"]) == 0.0
    drift = np.asarray(r.columns["beta_ref"]) == math.radians(-20.0)
    assert grip.any() and drift.any()
    assert np.mean(e_beta[drift] < 1.0) > 0.5
    assert np.min(np.asarray(r.columns["v"])[grip]) < 7.5 < np.max(np.asarray(r.columns["v"])[drift])


def test_the_presets_belief_is_its_double_track_plants_geometry_and_what_the_user_sets_wins():
    """One owner: the preset's plant table; the belief a copy the truth's --set does not move, and a --set of the
    belief wins; kinds without that belief are not given the keys."""
    cfg = load_config(None, P1 + DT)
    c, pl = cfg.controller.params, cfg.plant.params
    assert (c.h_cg, c.track_f, c.track_r, c.roll_stiffness_front) == (pl.h_cg, pl.track_f, pl.track_r,
                                                                      pl.roll_stiffness_front)
    assert c.h_cg > 0.0 and controller(P1 + DT).model.loads is not None
    moved = load_config(None, P1 + DT + ["plant.h_cg=0.24"])
    assert moved.plant.params.h_cg == 0.24 and moved.controller.params.h_cg == pl.h_cg  # truth apart from belief
    assert load_config(None, P1 + DT + ["controller.h_cg=0.3"]).controller.params.h_cg == 0.3
    assert controller(P1 + ST).model.loads is None
    load_config(None, ['vehicle.preset="rwd-sedan"', 'controller.kind="sideslip-mpc"'])  # no h_cg key given to it
    assert load_config(None, ['controller.kind="rwd-sideslip"', 'vehicle.drivetrain="rwd-fws"']).controller.params.h_cg == 0.0


@pytest.mark.parametrize("tire", [[], P1_MF], ids=["fiala", "mf"])
def test_the_models_speed_free_drift_is_the_rwd_root_of_driftlab_equilibrium(tire):
    """Eq. 16.1 (damped Newton on eq. 1) against the drivetrain-aware equilibrium (docs/derivations.md section 14:
    the body balance, the rear's drive from its friction circle by root-finding, the front pushing across itself)
    at the speed 16.1 gives: the same sideslip, steering, rear drive command and delivered drive. Both use the
    nominal plant's combined slip (16.12; before it was shared, eq. 2's roots were at beta -4.4/-5.5/-5.9 deg)."""
    from driftlab.experiments.equilibrium import equilibrium

    cfg = load_config(None, P1 + ST + tire)
    c = RwdSideslipController(cfg, build_path(cfg.path), cfg.controller.params)
    for beta_deg in (-10.0, -20.0, -30.0):
        beta, v, delta, fxr = c.steady_state(DRIFT, KAPPA, math.radians(beta_deg), 8.54)
        e = equilibrium(cfg, 14.23, float(v), beta_deg)
        assert e["exists"], e["reason"]
        assert e["beta_deg"] == pytest.approx(beta_deg, abs=1e-4)
        assert e["delta_f_deg"] == pytest.approx(math.degrees(delta), abs=1e-4)
        assert e["torque_r"] / c.veh.r == pytest.approx(fxr, rel=1e-5)
        assert e["FXr"] == pytest.approx(c.model.forces(beta, KAPPA * v, v, delta, fxr)[1], rel=1e-5)
        assert e["delta_r_deg"] == 0.0 and e["torque_f"] == 0.0


def _at(beta, omega, v):
    from driftlab.signals import Measurement

    return Measurement(0.0, 0.0, 0.0, beta, omega, v)


def test_the_entry_waits_for_the_turn_in_and_a_ramp_under_way_never_does():
    """Eq. 16.9: beta_ref rests at 0 while the yaw rate is short of kappa v in the turn's direction (either turn)."""
    c = controller(P1 + ENTRY)
    star = math.radians(-20.0)
    assert c.turning_in(star, KAPPA, _at(0.0, 0.5 * KAPPA * 8.5, 8.5))
    assert not c.turning_in(star, KAPPA, _at(0.0, 1.01 * KAPPA * 8.5, 8.5))
    assert c.turning_in(-star, -KAPPA, _at(0.0, -0.5 * KAPPA * 8.5, 8.5))
    assert not c.turning_in(0.0, KAPPA, _at(0.0, 0.0, 8.5))  # grip asked: nothing to wait for
    c.beta_ref, c.beta_ref_rate = math.radians(-1.0), math.radians(-12.0)
    assert not c.turning_in(star, KAPPA, _at(0.0, 0.0, 8.5))


def test_it_reports_where_beta_ref_comes_from_and_the_cli_says_so(capsys, tmp_path):
    """beta_star_source as sideslip-mpc's: "path" under a drift profile (no note that it does not read it), else
    "beta_ref"."""
    assert controller(P1).summary()["beta_star_source"] == "beta_ref"
    profiled = P1 + ["path.beta_from=[0, 60]", "path.beta=[-20, 0]"]
    assert controller(profiled).summary()["beta_star_source"] == "path"
    args = ["run", "--no-plots", "--duration", "0.2", "--out", str(tmp_path / "r")]
    for s in profiled + ST + ['plant.kind="nominal"']:
        args += ["--set", s]
    main(args)
    err = capsys.readouterr().err
    assert "replaced controller.beta_ref" in err and "does not read the path's drift profile" not in err


@pytest.mark.parametrize("sets, kappa", [(ST, 0.0), (ST, KAPPA), (DT, 0.0), (DT, KAPPA)],
                         ids=["static-straight", "static-turn", "loads-straight", "loads-turn"])
def test_the_grip_braking_bound_is_on_the_rear_friction_circle_at_its_braking_load(sets, kappa):
    """Eq. 16.14: at the bound F the rear's pair (-F, F_Yr*) is on fx_margin of its circle at the load eq. 17.1 gives
    at a_x = -F / m (the static load with h_cg 0: F = fx_margin mu F_zr on a straight); the grip box brakes to it."""
    from driftlab.models.loads import axle_loads

    c = controller(P1[:-1] + ["scenario.v_ref=7"] + sets)
    eq = c.steady_state(GRIP, kappa, 0.0, 7.0)
    F, veh, k = c.brake_bound(eq, kappa), c.veh, c.p.fx_margin * c.veh.mu
    fyr = c.model.forces(eq[0], kappa * eq[1], eq[1], eq[2], eq[3])[F_YR]
    Fzr = axle_loads(veh.m, veh.g, veh.a, veh.b, c.p.h_cg, -F / veh.m)[1]
    assert math.hypot(F, fyr) == pytest.approx(k * Fzr, rel=1e-9)
    if c.p.h_cg == 0.0 and kappa == 0.0:
        assert F == pytest.approx(k * veh.Fz_r, rel=1e-12)
    c.eq, c.mode = eq, GRIP
    assert c.drive_bounds(kappa, eq[3]) == (-F, c.fx_max)
    c.mode = DRIFT  # a drift keeps F_xr*'s side of 0 (eq. 16.6)
    assert c.drive_bounds(kappa, 100.0) == (0.0, c.fx_max)


def test_the_braking_bound_has_no_pole_at_a_tall_belief():
    """Eq. 16.14 with c = fx_margin mu h_cg / L = 1 (h_cg = L / (fx_margin mu)): the quadratic's leading term
    vanishes and F = (w^2 - F_Yr*^2) / (2 w), w = fx_margin mu F_zr, on the circle at its braking load still."""
    from driftlab.models.loads import axle_loads

    base = controller(P1[:-1] + ["scenario.v_ref=7"] + ST)
    tall = base.veh.L / (base.p.fx_margin * base.veh.mu)
    c = controller(P1[:-1] + ["scenario.v_ref=7", f"controller.h_cg={tall!r}"])
    eq = c.steady_state(GRIP, KAPPA, 0.0, 7.0)
    F, w = c.brake_bound(eq, KAPPA), c.p.fx_margin * c.veh.mu * c.veh.Fz_r
    fyr = c.model.forces(eq[0], KAPPA * eq[1], eq[1], eq[2], eq[3])[F_YR]
    assert F == pytest.approx((w * w - fyr * fyr) / (2.0 * w), rel=1e-9)
    Fzr = axle_loads(c.veh.m, c.veh.g, c.veh.a, c.veh.b, c.p.h_cg, -F / c.veh.m)[1]
    assert math.hypot(F, fyr) == pytest.approx(c.p.fx_margin * c.veh.mu * Fzr, rel=1e-9)


def test_a_drift_is_held_only_where_its_own_speed_is_within_the_paths_plan():
    """Eq. 16.15: the drift's speed (16.1) against the plan; without a speed profile, always."""
    beta = math.radians(-20.0)
    free = controller(P1 + ST)
    v_star = free.steady_state(DRIFT, KAPPA, beta, 8.54)[1]
    assert free.drift_within_plan(KAPPA, beta, 0.5 * v_star)  # no plan on the path: the speed floats
    c = controller(P1 + ST + ['path.speed="auto"', "path.speed_max=20"])
    assert c.reference.has_speed_profile
    assert c.drift_within_plan(KAPPA, beta, v_star + 1e-6)
    assert not c.drift_within_plan(KAPPA, beta, v_star - 1e-3)
    assert not c.drift_within_plan(0.1 * KAPPA, beta, v_star)  # a transitional curvature: its drift is faster


def test_on_a_planned_circle_it_drifts_where_the_plan_allows_the_drifts_speed_and_grips_where_not():
    """Eq. 16.15 in closed loop on the nominal plant, P1's circle under an auto plan: capped at 20 m/s the plan is the
    road's limit, above the drift's speed v* (16.1), and the drift is entered and held with v_eq = v* within the plan;
    capped just above v* too (the ramp's shallower drifts are faster than the plan: the drift asked for is judged);
    capped just below v*, no drift is asked (beta_ref stays 0) and the plan's speed is held."""
    sets = P1 + ST + ['plant.kind="nominal"', 'path.speed="auto"']
    v_star = controller(sets + ["path.speed_max=20"]).steady_state(DRIFT, KAPPA, math.radians(-20.0), 8.54)[1]
    for cap, drifts in ((20.0, True), (v_star + 0.05, True), (v_star - 0.05, False)):
        r = simulate(load_config(None, sets + [f"path.speed_max={cap}"]), 3.0, progress=False, prediction_times=())
        col = {k: np.asarray(r.columns[k]) for k in ("beta", "beta_ref", "beta_eq", "v_eq", "v_ref")}
        drift = (col["beta_ref"] != 0.0) & (col["beta_eq"] == col["beta_ref"])
        assert r.metrics["status"] == "ok" and drift.any() == drifts
        # judged on the drift asked for: on the ramp's shallower way there the drift's own speed is higher (16.1)
        held = drift & (np.abs(np.degrees(col["beta_ref"]) + 20.0) < 1e-9)
        assert np.all(col["v_eq"][held] <= col["v_ref"][held] + 1e-9) and held.any() == drifts
        if drifts:
            assert np.all(np.abs(np.degrees(col["beta"][-10:]) + 20.0) < 3.0)
        else:
            assert np.all(col["beta_ref"] == 0.0) and np.all(col["v_eq"] == col["v_ref"])


def test_an_auto_plan_beyond_the_rear_axles_limits_gets_a_note(capsys, tmp_path):
    """mu g a / L of the belief (eq. 16.14 at h 0, fx_margin 1; paths eq. P2a): the note where a given plan limit is
    above it; unset (the plan's own rear limit), within it, or with a speed_mu above the belief's, none."""
    cfg = load_config(None, P1)
    rear = cfg.controller.vehicle.mu * 9.81 * cfg.controller.vehicle.a / cfg.controller.vehicle.L
    base = ["run", "--no-plots", "--duration", "0.1"]
    for s in P1 + ST + ['plant.kind="nominal"', 'path.speed="auto"', "path.speed_max=8.54"]:
        base += ["--set", s]
    main(base + ["--set", f"path.speed_a_brake={1.5 * rear}", "--out", str(tmp_path / "a")])
    err = capsys.readouterr().err
    assert f"load share = {rear:.2f} m/s^2" in err and "path.speed_a_brake" in err and "(rwd-fws)" in err
    assert "path.speed_a_drive" not in err
    for i, within in enumerate(([], [f"path.speed_a_brake={rear}", f"path.speed_a_drive={0.9 * rear}"],
                                ["path.speed_mu=1.3"])):
        main(base + sum((["--set", s] for s in within), []) + ["--out", str(tmp_path / f"b{i}")])
        assert "driven axles give" not in capsys.readouterr().err


def test_in_grip_the_speed_integral_stops_while_the_drive_is_at_its_bound():
    """Grip (the speed held) on a wide circle, the steering free: far above the plan the drive force sits at its
    braking bound (16.14) and the integral of v - v_r stays where it was (no wind-up through the free steering's
    share of it); just above the plan the drive is inside its box and the integral moves by T (v - v_r) a step."""
    kappa = 1.0 / 100.0
    sets = P1 + ST + ['path.speed="auto"', "path.speed_max=6.0", "controller.beta_ref=0", "path.radius=100"]
    c = controller(sets)
    c.step(_at(0.0, kappa * 6.0, 6.0))
    start = c.integral[1]
    for _ in range(5):
        out = c.step(_at(0.0, kappa * 12.0, 12.0))  # 6 m/s over the plan: brake as hard as the rear allows
        assert out.diagnostics["FXr_cmd"] == pytest.approx(-c.brake_bound(c.eq, kappa), rel=1e-9)
        assert abs(out.command.delta_f) < 0.9 * c.delta_max  # the steering inside its box
    assert c.integral[1] == start
    c2 = controller(sets)
    c2.step(_at(0.0, kappa * 6.0, 6.0))
    before = c2.integral[1]
    c2.step(_at(0.0, kappa * 6.01, 6.01))
    assert c2.integral[1] - before == pytest.approx(c2.T * 0.01, rel=1e-6)
