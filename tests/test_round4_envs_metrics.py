"""Issue 21 row 17, second round: the environments' shared core, the batch plant, the drivetrain equilibria and the
drift metrics against references written out here.

- envcore: the reward of DriftEnv's doc written out, the sideslip target's mirror, the observation's layout and
  clipping, the action scales, the batched lower layer equal to the single lower layer row by row;
- the batch plant: a car loaded with its drivetrain gets zero on the actuators it lacks, as the single plant does;
- the drivetrain equilibria: the closed-form balances of a steady circle (m v^2 / R perpendicular to the velocity, no
  yaw moment) with the nominal plant's own axle forces, over drivetrains and tyre kinds;
- drift metrics: section rows half-open [t_start, t_end), the onset by its definition on a ramp with a known answer.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab import envcore
from driftlab.config import load_config
from driftlab.signals import Measurement

R = envcore.reward_params({"e_d": 0.3, "beta": 0.5, "e_v": 0.15, "action_rate": 0.2},
                          {"e_d": 1.5, "beta": 0.2, "e_v": 0.8})


@pytest.mark.parametrize("e_d, beta, e_v, target", [(0.0, -0.6, 0.0, -0.6), (0.7, -0.3, -1.2, -0.5),
                                                    (-2.0, 0.4, 3.0, 0.35), (0.1, 0.0, 0.2, 0.0)])
def test_reward_is_the_doc_formula(e_d, beta, e_v, target):
    a = np.array([0.2, -0.1, 0.5, 0.9])
    prev = np.array([0.0, 0.3, 0.5, -0.1])
    expect = (0.3 * math.exp(-(e_d / 1.5) ** 2) + 0.5 * math.exp(-((beta - target) / 0.2) ** 2)
              + 0.15 * math.exp(-(e_v / 0.8) ** 2) - 0.2 * float(np.sum((a - prev) ** 2)) / 4.0)
    assert envcore.step_reward(e_d, beta, e_v, 0.03, target, a, prev, R) == pytest.approx(expect, rel=1e-13)
    assert envcore.step_reward(math.nan, beta, e_v, 0.03, target, a, prev, R) == 0.0
    assert envcore.step_reward(e_d, beta, e_v, math.inf, target, a, prev, R) == 0.0


def test_sideslip_target_opposes_the_turn_and_mirrors_beta_star():
    straight = 0.01
    for kappa in (0.0, 0.005, -0.009):
        assert envcore.sideslip_target(kappa, -0.5, True, 0.6, straight) == 0.0
        assert envcore.sideslip_target(kappa, -0.5, False, 0.6, straight) == 0.0
    # no profile: -sign(kappa) beta_ref (sideslip against the turn)
    assert envcore.sideslip_target(1 / 30, 0.0, False, 0.6, straight) == -0.6
    assert envcore.sideslip_target(-1 / 30, 0.0, False, 0.6, straight) == 0.6
    # a drift profile's beta* is that of a left turn, mirrored in a right one
    assert envcore.sideslip_target(1 / 30, -0.4, True, 0.6, straight) == -0.4
    assert envcore.sideslip_target(-1 / 30, -0.4, True, 0.6, straight) == 0.4


def test_observation_layout_is_errors_state_preview_action_clipped_to_its_bounds():
    meas = np.array([3.0, 4.0, 0.5, -0.3, 0.4, 9.0])
    proj = np.array([12.0, 0.8, 0.1, 1 / 30])  # s, e_d, psi_r, kappa_r
    err = np.empty(4)
    envcore.held_errors(meas, proj, 10.0, err)
    np.testing.assert_allclose(err, (0.8, 0.5 - 0.3 - 0.1, 9.0 - 10.0, 12.0), rtol=1e-15)  # eq. 4
    envcore.held_errors(np.array([0, 0, 3.0, 0.3, 0, 5.0]), np.array([0, 0, -3.0, 0]), 5.0, err)
    assert err[1] == pytest.approx(6.3 - 2 * math.pi)  # wrapped into [-pi, pi]
    envcore.held_errors(meas, proj, 10.0, err)
    kappa = np.array([0.03, -2.0, 0.5])
    action = np.array([0.1, -0.2, 0.3, -0.4])
    low = np.array([-1.0, -math.pi, -100, -1.0, -2.0, 0.0, -1, -1, -1, -1, -1, -1, -1])
    high = -low
    high[5] = 100.0
    out = np.empty(13)
    envcore.fill_observation(out, err, meas, kappa, action, low, high)
    np.testing.assert_allclose(out, [0.8, 0.1, -1.0, -0.3, 0.4, 9.0, 0.03, -1.0, 0.5, 0.1, -0.2, 0.3, -0.4])
    err[0] = math.nan
    envcore.fill_observation(out, err, meas, kappa, action, low, high)
    assert out[0] == 0.0  # not finite: 0


def test_action_scales_are_the_beliefs_axle_capacities():
    cfg = load_config(None, ["controller.vehicle.mu=0.7", "mpc.delta_max=30"])
    b = cfg.controller.vehicle
    np.testing.assert_allclose(envcore.action_scale(cfg, "forces"),
                               (0.7 * b.Fz_f, 0.7 * b.Fz_r, 0.7 * b.Fz_f, 0.7 * b.Fz_r), rtol=1e-15)
    np.testing.assert_allclose(envcore.action_scale(cfg, "actuators"),
                               (math.radians(30), math.radians(30), 0.7 * b.Fz_f * b.r, 0.7 * b.Fz_r * b.r), rtol=1e-15)
    np.testing.assert_allclose(envcore.action_scale(cfg, "actuators", (500.0, 900.0))[2:], (500.0, 900.0))


def test_batched_lower_layer_is_the_single_lower_layer_row_by_row():
    from driftlab.control.allocation import lower_layer

    cfg = load_config(None, ["controller.vehicle.mu=0.8"])
    c = cfg.controller
    dmax = math.radians(cfg.mpc.delta_max)
    scale = envcore.action_scale(cfg, "forces")
    rng = np.random.default_rng(5)
    n = 6
    actions = rng.uniform(-0.6, 0.6, (n, 4))
    meas = np.column_stack((np.zeros((n, 3)), rng.uniform(-0.5, 0.1, n), rng.uniform(-0.2, 0.6, n),
                            rng.uniform(5, 14, n)))
    out = np.full((n, 4), np.nan)
    rows = np.array([0, 2, 3, 5])
    envcore.lower_layer_batch(rows, actions, scale, meas, envcore.belief_allocation(cfg), True, out)
    for i in rows:
        cmd = lower_layer(actions[i] * scale, Measurement(*meas[i]), c.vehicle, c.tire, cfg.allocation, dmax)[0]
        np.testing.assert_allclose(out[i], (cmd.delta_f, cmd.delta_r, cmd.torque_f, cmd.torque_r), rtol=1e-12, atol=1e-12)
    assert np.isnan(out[1]).all() and np.isnan(out[4]).all()  # rows not asked for are not written
    envcore.lower_layer_batch(rows, actions, scale, meas, envcore.belief_allocation(cfg), False, out)
    np.testing.assert_allclose(out[rows], actions[rows] * scale)


# ------------------------------------------------------------------ the batch plant


@pytest.mark.parametrize("kind", ["nominal", "double-track"])
def test_a_car_loaded_with_its_drivetrain_gets_zero_on_the_actuators_it_lacks(kind):
    from driftlab.plants import build_plant
    from driftlab.plants.batch import BatchPlant
    from driftlab.signals import ActuatorCommand

    cfg = load_config(None, [f'plant.kind="{kind}"'])
    start = Measurement(0.0, 0.0, 0.0, -0.1, 0.2, 10.0)
    cars = [build_plant(cfg) for _ in range(3)]
    for p in cars:
        p.reset(start)
    batch = BatchPlant(cars)
    masks = ((True, False, False, True), (True, True, True, False), (False, True, True, True))
    for i, mask in enumerate(masks):
        p = build_plant(cfg)
        p.reset(start)
        batch.load(i, p, mask)
    u = np.array((0.08, -0.05, 300.0, 600.0))
    batch.advance(np.tile(u, (3, 1)), 0.2)
    for i, mask in enumerate(masks):
        alone = build_plant(cfg)
        alone.reset(start)
        alone.advance(ActuatorCommand(*np.where(mask, u, 0.0)), 0.2)
        assert np.array_equal(batch.states[i], alone.batch_row()[0]), mask
        np.testing.assert_array_equal(batch.measure()[i], [getattr(alone.measure(), k) for k in ("x", "y", "psi", "beta", "omega", "v")])


# ------------------------------------------------------------------ drivetrain equilibria


@pytest.mark.parametrize("drivetrain, tire, R, v, beta", [
    ("rwd-fws", [], 20.0, 8.0, -25.0),
    ("rwd-fws", ['tire.kind="fiala"'], 20.0, 8.0, -25.0),
    ("4wd-fws", [], 30.0, 10.0, -20.0),
    ("fwd-fws", [], 30.0, 8.0, 2.0),
])
def test_drivetrain_equilibria_satisfy_the_steady_circles_balances_with_the_plants_axles(drivetrain, tire, R, v, beta):
    from driftlab.drivetrain import drivetrain_of
    from driftlab.experiments.drive_equilibrium import drivetrain_equilibrium, steady_balance_error

    cfg = load_config(None, [f'vehicle.drivetrain="{drivetrain}"', "vehicle.mu=0.8", "controller.vehicle.mu=0.8", *tire,
                             *(f"controller.{s}" for s in tire)])
    eq = drivetrain_equilibrium(cfg, drivetrain_of(cfg.vehicle), R, v, beta)
    assert "delta_f_deg" in eq, eq.get("reason")
    assert steady_balance_error(cfg, eq) < 1e-6, eq
    assert eq["delta_r_deg"] == 0.0
    dt = drivetrain_of(cfg.vehicle)
    if not dt.driven[0]:
        assert eq["torque_f"] == 0.0
    if not dt.driven[1]:
        assert eq["torque_r"] == 0.0
    # the axle forces it reports are the balance itself: total m v^2 / R across the velocity, a FYf = b FYr
    veh = cfg.controller.vehicle
    Fn, b = veh.m * v * v / R, math.radians(eq["beta_deg"])
    assert eq["FXf"] + eq["FXr"] == pytest.approx(-Fn * math.sin(b), rel=1e-6, abs=1e-6 * Fn)
    assert eq["FYf"] + eq["FYr"] == pytest.approx(Fn * math.cos(b), rel=1e-6)
    assert veh.a * eq["FYf"] == pytest.approx(veh.b * eq["FYr"], rel=1e-6)
    # each axle's share of its friction circle mu Fz and of the MPC's inscribed octagon (faces at k pi / 4, apothem
    # mu Fz cos(pi / 8), eq. 13)
    fac = math.cos(math.pi / 8)
    for ax, Fz in (("f", veh.Fz_f), ("r", veh.Fz_r)):
        FX, FY = eq[f"FX{ax}"], eq[f"FY{ax}"]
        face = max(abs(math.cos(k * math.pi / 4) * FX + math.sin(k * math.pi / 4) * FY) for k in range(8))
        assert eq[f"octagon_util_{ax}"] == pytest.approx(face / (veh.mu * Fz * fac), rel=1e-9), ax
        assert eq[f"util_{ax}"] == pytest.approx(math.hypot(FX, FY) / (veh.mu * Fz), rel=1e-9), ax


# ------------------------------------------------------------------ drift metrics


def test_section_rows_are_half_open_at_each_sections_times():
    from driftlab.drift_metrics import section_beta

    t = np.arange(0.0, 4.0, 0.5)  # 0, 0.5, ..., 3.5
    beta = np.radians([1, 2, 3, 4, 10, 20, 30, 40])
    sections = [{"kind": "straight", "t_start": 0.0, "t_end": 2.0}, {"kind": "curve", "t_start": 2.0, "t_end": 4.0}]
    got = section_beta({"t": t, "beta": -beta}, sections)
    assert got["straight_mean_abs_beta_deg"] == pytest.approx(2.5, rel=1e-12)  # rows 0..1.5
    assert got["curve_mean_abs_beta_deg"] == pytest.approx(25.0, rel=1e-12)  # rows 2..3.5
    got = section_beta({"t": t, "beta": beta}, sections[:1])
    assert got["curve_mean_abs_beta_deg"] is None


def test_commanded_onset_is_the_first_time_beta_reaches_half_the_command_with_its_sign():
    from driftlab.drift_metrics import commanded_drift_onset

    t = np.arange(0.0, 10.0, 0.1)
    beta_ref = np.where(t >= 2.0, math.radians(-30.0), math.radians(-3.0))  # grip-level, then a drift
    beta = np.radians(-6.0) * np.minimum(np.maximum(t - 2.0, 0.0), 6.0)  # -6 deg/s from t = 2 s
    # |beta| >= 15 deg first at t = 2 + 2.5 s; the grip command before it never counts
    assert commanded_drift_onset(t, beta, beta_ref) == pytest.approx(4.5, abs=1e-9)
    assert commanded_drift_onset(t, -beta, beta_ref) is None  # the wrong sign never counts
    assert commanded_drift_onset(t, beta, np.full_like(t, math.radians(-4.9))) is None


# ------------------------------------------------------------------ batched path queries and the policy's network


@pytest.mark.parametrize("table", ["circle30", {"kind": "circle", "radius": 25.0, "direction": "cw"}, "figure8",
                                   "spiral", {"kind": "clothoid", "radius_start": 0.0, "radius_end": 20.0}])
def test_batched_projections_and_previews_are_the_single_paths_row_by_row(table):
    from driftlab.paths import make_path

    p = make_path(table)
    rng = np.random.default_rng(2)
    n = 7
    s0 = rng.uniform(0.0, 0.8 * p.length if p.closed else 60.0, n)
    pts = [p.point(float(s)) for s in s0]
    off = rng.uniform(-1.5, 1.5, n)  # off the path along the normal
    X = np.array([q.x - o * math.sin(q.psi_r) for q, o in zip(pts, off)])
    Y = np.array([q.y + o * math.cos(q.psi_r) for q, o in zip(pts, off)])
    S = s0 + rng.uniform(-0.5, 0.5, n)
    rows = np.array([0, 1, 3, 4, 6])
    got = p.project_many(X, Y, S, rows)
    for c in rows:
        q = p.project(float(X[c]), float(Y[c]), float(S[c]))
        np.testing.assert_allclose(got[c], (q.s, q.e_d, q.psi_r, q.kappa_r), rtol=1e-12, atol=1e-12)
        assert q.e_d == pytest.approx(off[c], abs=1e-6)  # the projection of a point put off the path by a normal offset
    assert np.isnan(got[2]).all() and np.isnan(got[5]).all()
    ds = np.array([0.0, 5.0, 20.0])
    prev = p.kappa_preview_many(S, ds, rows)
    for c in rows:
        np.testing.assert_allclose(prev[c], [p.point(float(S[c]) + d).kappa_r for d in ds], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("activation, output", [("tanh", "none"), ("relu", "tanh")])
def test_the_policys_network_is_the_layers_written_out(tmp_path, activation, output):
    import driftlab.gym as dgym
    from driftlab.control.policy import MLP, save_policy

    env = dgym.DriftEnv()
    n = env.observation_space.shape[0]
    rng = np.random.default_rng(4)
    W0, b0, W1, b1, W2, b2 = (rng.normal(0, 0.5, (16, n)), rng.normal(0, 0.5, 16), rng.normal(0, 0.5, (8, 16)),
                              rng.normal(0, 0.5, 8), rng.normal(0, 0.5, (4, 8)), rng.normal(0, 0.5, 4))
    mean, std = rng.normal(0, 1, n), rng.uniform(0.5, 2, n)
    file = save_policy(tmp_path / "p.npz", [(W0, b0), (W1, b1), (W2, b2)], env, activation=activation, output=output,
                       obs_mean=mean, obs_std=std)
    f = np.tanh if activation == "tanh" else (lambda x: np.maximum(x, 0.0))
    g = np.tanh if output == "tanh" else (lambda x: x)
    for _ in range(5):
        obs = rng.normal(0, 2, n)
        x = (obs - mean) / std
        expect = np.clip(g(W2 @ f(W1 @ f(W0 @ x + b0) + b1) + b2), -1.0, 1.0)
        np.testing.assert_allclose(MLP(file)(obs), expect, rtol=1e-13, atol=1e-15)


# ------------------------------------------------------------------ the survivors the first round left


def test_gym_follows_the_measured_projection_along_a_figure8_past_its_crossing():
    """The car carried along the figure-8 0.3 m left of it, half a metre a step (the plant reset there before each step):
    the observed e_d and curvature preview are those of the projection near the car's own arc length, on the second
    lobe too (a projection started afresh from the path's start lands on the first lobe there)."""
    import driftlab.gym as dgym

    env = dgym.DriftEnv(path="figure8", plant="nominal", episode_seconds=120.0)
    env.reset(seed=0)
    path, v, T = env.path, 10.0, env.T
    seen_second_lobe = 0
    for k in range(1, int(0.9 * path.length / (v * T))):
        s = (k - 1) * v * T
        q = path.point(s)
        env.loop.plant.reset(Measurement(q.x - 0.3 * math.sin(q.psi_r), q.y + 0.3 * math.cos(q.psi_r), q.psi_r, 0.0,
                                         q.kappa_r * v, v))
        obs, _, term, trunc, info = env.step(np.zeros(4))
        assert not (term or trunc), info["status"]
        m = info["measurement"]
        p = path.project(m.x, m.y, s + v * T)  # near where the car is: its own arc length
        assert obs[0] == pytest.approx(p.e_d, abs=1e-9)
        assert obs[6] == pytest.approx(path.point(p.s + env.preview[0]).kappa_r, abs=1e-12)
        seen_second_lobe += p.s > 0.55 * path.length
    assert seen_second_lobe > 20


def test_steady_window_is_the_runs_duration_when_shorter_than_20_s():
    from driftlab.sim import compute_metrics, steady_mask

    T = 0.05
    for n, window in ((100, 5.0), (1000, 20.0), (400, 20.0)):
        t = np.arange(n) * T  # n samples cover n T seconds (each row holds its step)
        cols = {"t": t, "e_d_true": np.zeros(n), "beta": np.full(n, -0.4), "omega": np.full(n, 0.3),
                "v": np.full(n, 10.0), "util_r": np.full(n, 0.9), "util_f": np.full(n, 0.8)}
        m = compute_metrics(cols, T)
        assert m["steady_window_s"] == pytest.approx(window, rel=1e-12)
        assert int(np.count_nonzero(steady_mask(t, T, m["steady_window_s"]))) == round(window / T)


def test_tail_feedforward_follows_the_course_rate_not_the_yaw_rate_reference():
    """With beta_ref accelerating over the horizon, the tail's input moves are those of the course rate
    omega_r + beta_ref_dot = eq. 9 + v_r (kappa_j - kappa_r) (sideslip.py), whatever beta_ref does."""
    from driftlab.control import sideslip as ss
    from driftlab.models.tracking import yaw_rate_reference

    Np, Nc, T = 12, 4, 0.05
    n = Np + 2
    ws = np.zeros(ss.N_REF_PARAMS + 3 * n - 2 + 4 * Np)
    k1, k2, m, a, b = 0.08, 0.9, 1500.0, 1.0, 1.9
    # an acceleration limit low enough that beta_ref's rate still grows past the control horizon (the tail's
    # moves are differences from step Nc - 1: a rate constant there would cancel)
    ws[ss.R_KAPPA_STRAIGHT], ws[ss.R_RATE_STEP], ws[ss.R_ACCEL_STEP], ws[ss.R_T] = 0.01, math.radians(40) * T, \
        math.radians(20) * T, T
    ws[ss.R_ENTRY], ws[ss.R_TAIL], ws[ss.R_MASS], ws[ss.R_A], ws[ss.R_B] = 0.0, 1.0, m, a, b
    ws[ss.R_NC], ws[ss.R_K1], ws[ss.R_K2] = Nc, k1, k2
    du = np.full(4, 1e12)  # rate bounds that never act
    ws[ss.R_DU_MAX:ss.R_DU_MAX + 4] = du
    kappa = 1.0 / np.linspace(30.0, 18.0, n)
    star = np.full(n, -0.6)
    x = np.zeros(5)
    e_d, psi_r, v_r, psi, v, omega, beta = 0.4, 0.2, 10.0, 0.25, 9.5, 0.3, -0.1
    ss.sideslip_references(ws, x, kappa, kappa, star, -0.05, -0.2, True, kappa[0], psi_r, kappa[0], v_r, e_d, psi, v,
                           omega, beta, np.zeros(0))  # no speed plan ahead
    _, omega_h, beta_h, tail = ss.reference_views(ws, n)
    assert np.ptp(np.diff(beta_h)[Nc - 1:]) > 1e-4  # beta_ref's rate changes past the control horizon
    omega_9 = yaw_rate_reference(e_d, ss.wrap_angle(psi + beta - psi_r), kappa[0], v_r, k1, k2)
    course = omega_9 + v_r * (kappa[:n - 1] - kappa[0])
    np.testing.assert_allclose(omega_h + np.diff(beta_h) / T, course, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(tail.reshape(Np, 4), ss.tail_feedforward(beta, v, course, m, a, b, Nc, du), rtol=1e-9,
                               atol=1e-6)


@pytest.mark.parametrize("beta, omega, cmd", [(-0.5, 0.35, (0.15, -0.1, 300.0, 1500.0)), (0.3, -0.2, (-0.2, 0.1, -800.0, 200.0))])
def test_frictional_power_columns_are_force_dot_slip_velocity_of_each_wheel(beta, omega, cmd):
    from driftlab.plants import build_plant
    from driftlab.plants.double_track import WHEELS
    from driftlab.signals import ActuatorCommand

    plant = build_plant(load_config(None, ['plant.kind="double-track"']))
    plant.reset(Measurement(0.0, 0.0, 0.0, beta, omega, 9.0))
    plant.advance(ActuatorCommand(*cmd), 0.15)
    c = plant.extra_columns()
    anisotropic = 0
    for wn in WHEELS:
        Fx, Fy, vsx, vsy = c[f"Fx_{wn}"], c[f"Fy_{wn}"], c[f"vsx_{wn}"], c[f"vsy_{wn}"]
        assert c[f"pfric_{wn}"] == pytest.approx(abs(Fx * vsx + Fy * vsy), rel=1e-12, abs=1e-9)
        anisotropic += abs(abs(Fx * vsx + Fy * vsy) - abs(Fx * vsy + Fy * vsx)) > 1.0
    assert anisotropic >= 2  # the case tells the pairing apart


@pytest.mark.parametrize("delay", [0, 2])
def test_vector_env_is_the_single_env_on_a_speed_profile_with_a_noisy_sensor(delay):
    """The reward's speed error is against v_ref at the true projection, the observation's at the measured one: they
    differ only where the path has a speed profile and the sensor adds noise, as here (the spiral's friction-limited
    plan, 17.1 m/s at the start falling 0.024 m/s a metre; position noise 0.3 m; the start 0.7 m/s below the plan, where
    the reward's speed term is steep); an actuator delay of two steps moves the queue (one step leaves it one slot)."""
    gymnasium = pytest.importorskip("gymnasium")
    import driftlab.gym as dgym
    from driftlab.gym_vector import DriftVectorEnv

    kw = {"path": {"kind": "spiral", "speed": "auto", "speed_max": 30.0, "speed_mu": 1.0}, "episode_seconds": 0.35,
          "overrides": ["scenario.v_ref=16.4", "measurement.noise_position=0.3", "measurement.noise_beta=0.01",
                        f"measurement.actuator_delay_steps={delay}"]}
    n = 2
    venv = DriftVectorEnv(num_envs=n, **kw)
    sync = gymnasium.vector.SyncVectorEnv([lambda: dgym.DriftEnv(**kw) for _ in range(n)])
    o, _ = venv.reset(seed=3)
    o1, _ = sync.reset(seed=3)
    np.testing.assert_allclose(o, o1, rtol=0.0, atol=1e-9)
    rng = np.random.default_rng(8)
    for _ in range(10):  # 7 steps an episode: a truncation and a reset inside
        a = np.clip(rng.normal(0.0, 0.1, (n, 4)) + (0.0, 0.2, 0.0, -0.2), -1, 1)
        o, r, t, u, _ = venv.step(a)
        o1, r1, t1, u1, _ = sync.step(a)
        np.testing.assert_allclose(o, o1, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(r, r1, rtol=0.0, atol=1e-12)
        assert np.array_equal(t, t1) and np.array_equal(u, u1)


def test_inactive_cars_of_a_batch_are_not_advanced():
    from driftlab.plants import build_plant
    from driftlab.plants.batch import BatchPlant

    cfg = load_config(None, ['plant.kind="double-track"'])
    cars = [build_plant(cfg) for _ in range(3)]
    for i, p in enumerate(cars):
        p.reset(Measurement(0.0, 0.0, 0.0, -0.1 * i, 0.1, 9.0 + i))
    batch = BatchPlant(cars)
    before = batch.states.copy()
    batch.advance(np.tile((0.05, 0.0, 200.0, 400.0), (3, 1)), 0.1, active=np.array([False, True, False]))
    assert np.array_equal(batch.states[0], before[0]) and np.array_equal(batch.states[2], before[2])
    assert not np.array_equal(batch.states[1], before[1])


def test_plant_equilibrium_of_the_4wd_4ws_car_is_held_by_the_plant_at_its_split():
    """The double-track plant's own 4WD-4WS drift (section tyre): settled in it and run 1 s under its command the plant
    stays (Newton: the state is steady), the front share of the torque is the split solved at, every wheel inside
    its friction circle."""
    from driftlab.experiments.plant_equilibrium import plant_equilibrium, settle
    from driftlab.plants.double_track import build_double_track
    from driftlab.signals import ActuatorCommand

    cfg = load_config(None, ['plant.kind="double-track"', 'plant.tire="section"'])
    R, v = 30.0, 10.0
    eq = plant_equilibrium(cfg, R, v, -30.0)
    assert eq["exists"], eq["reason"]
    assert eq["residual"] < 1e-9 and eq["beta_deg"] == -30.0
    assert eq["torque_f"] == pytest.approx(eq["split"] * (eq["torque_f"] + eq["torque_r"]), rel=1e-6, abs=1e-6)
    assert max(eq["wheel_util"]) <= 1.0 + 1e-9
    plant = build_double_track(cfg, cfg.plant.params)
    settle(plant, eq)
    plant.advance(ActuatorCommand(math.radians(eq["delta_f_deg"]), math.radians(eq["delta_r_deg"]), eq["torque_f"],
                                  eq["torque_r"]), 1.0)
    m = plant.measure()
    assert abs(math.degrees(m.beta) + 30.0) < 0.05 and abs(m.omega - v / R) < 1e-3 and abs(m.v - v) < 5e-3


def test_plant_equilibrium_imports_first_in_a_fresh_interpreter():
    """A real bug found here: importing plant_equilibrium before equilibrium failed (a circular import)."""
    module = "driftlab.experiments.plant_equilibrium"
    import os
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert r.returncode == 0, r.stderr.strip().splitlines()[-1:]


def test_drift_metrics_on_a_circle_average_the_command_over_the_steady_window_only():
    """beta_ref 0 for 30 s (grip), then -25 deg, on circle30 for 80 s: the steady window (the last 20 s) holds -25 deg,
    the whole run's mean would be -15.6 deg; the figure-8 has no steady state, and its hold is judged on the mean
    |error| outside the reversals instead (from the columns, the start-up to the onset + 2 s left out: an error of
    5 deg from 30 to 60 s, 0.5 deg in the last 20 s: 0.5 on the circle, (28 x 5 + 20 x 0.5) / 48 on the figure-8)."""
    from driftlab.drift_metrics import BETA_HELD_DEG, drift_metrics
    from driftlab.paths import make_path

    T = 0.05
    t = np.arange(0.0, 80.0, T)
    ref = np.radians(np.where(t < 30.0, 0.0, -25.0))
    c = {"t": t, "s_true": 10.0 * t, "beta": ref + np.radians(np.where(t < 60.0 - 1e-9, 5.0, 0.5)), "beta_ref": ref}
    metrics = {"steady_window_s": 20.0, "sections": [], "steady_beta_error_deg": 0.5,
               "mean_abs_beta_error_outside_reversals_deg": 5.0}
    m = drift_metrics(c, T, make_path("circle30"), metrics)
    assert m["steady_state_exists"] and m["steady_beta_ref_deg"] == pytest.approx(-25.0, rel=1e-12)
    assert m["beta_ref_held"] and m["beta_ref_hold_tolerance_deg"] == BETA_HELD_DEG
    assert m["drift_onset_time"] == pytest.approx(30.0, abs=1e-9)
    m8 = drift_metrics(c, T, make_path("figure8"), metrics)
    assert not m8["steady_state_exists"] and not m8["beta_ref_held"]  # 3.1 deg outside the reversals
    assert m8["beta_ref_hold_error_deg"] == pytest.approx((28 * 5 + 20 * 0.5) / 48, rel=2e-3)


def test_policy_controller_follows_its_projection_along_a_figure8_past_its_crossing(tmp_path):
    """As the gym env: measurements carried along the figure-8 0.3 m left of it, half a metre a step; the policy's
    observed e_d and arc length are the projection near the car's own arc length, on the second lobe too."""
    import driftlab.gym as dgym
    from driftlab.control import build_controller
    from driftlab.control.policy import save_policy
    from driftlab.paths import build_path

    env = dgym.DriftEnv(path="figure8", action_mode="actuators")
    n = env.observation_space.shape[0]
    file = save_policy(tmp_path / "zero.npz", [(np.zeros((4, n)), np.zeros(4))], env)
    from driftlab.paths import table_for

    cfg = load_config(None, ['controller.kind="policy"', f'controller.file="{file}"'], parts={"path": table_for("figure8")})
    path = build_path(cfg.path)
    ctl = build_controller(cfg, path)
    v, T, second = 10.0, cfg.mpc.T, 0
    for k in range(int(0.9 * path.length / (v * T))):
        s = k * v * T
        q = path.point(s)
        meas = Measurement(q.x - 0.3 * math.sin(q.psi_r), q.y + 0.3 * math.cos(q.psi_r), q.psi_r, 0.0, q.kappa_r * v, v)
        d = ctl.step(meas).diagnostics
        p = path.project(meas.x, meas.y, s)
        assert d["s_path"] == pytest.approx(p.s, abs=1e-6) and d["e_d"] == pytest.approx(p.e_d, abs=1e-9)
        second += p.s > 0.55 * path.length
    assert second > 20
