"""Issue 21 row 17, second round: the road-mu estimate, the identification and the excitation schedule against
hand-computed references.

- friction: the measurement (eq. 1 inverted) formed from two measurements by its definition, the variances of a
  difference of two noisy samples (2 sd^2 / T^2) and of a mean of two (sd^2 / 2), the random walk's growth up to the
  prior, one information-form update written out on a model linear in mu (zero drive: eq. 2 is mu times a shape),
  the excitation gate of each axle at its own load (the Fiala peak depends on it);
- identification: a log's samples by definition (row k's command held over [t_k, t_k+1]), the truth recovered
  from a noise-free log whose commands change at every row;
- excitation: the schedule's segment length, phases, ramp top atan(ramp_g L mu g / v^2), crab steps and pulses.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab import friction as fr
from driftlab.config import TireParams, VehicleParams, load_config
from driftlab.friction import FrictionEstimator, FrictionParams, friction_update, generalized_forces
from driftlab.models.bicycle import axle_velocity_angles
from driftlab.signals import ActuatorCommand, Measurement

T = 0.05
VEH = VehicleParams()
SD = (0.1, 0.1, 0.01, 0.004, 0.02, 0.05)  # x, y, psi, beta, omega, v


def test_friction_measurement_is_eq1_inverted_from_two_measurements_at_their_mean(monkeypatch):
    seen = {}

    def record(mu, var, y, r_var, beta, omega, v, df, dr, tf, tr, P, gate):
        seen.update(mu=mu, var=var, y=np.array(y), r_var=np.array(r_var), state=(beta, omega, v), cmd=(df, dr, tf, tr),
                    gate=gate)
        return mu, var, 3

    monkeypatch.setattr(fr, "friction_update", record)
    p = FrictionParams(mu_rate=0.4, gate=0.7)
    est = FrictionEstimator(T, SD, VEH, TireParams(), p)
    m0 = Measurement(1.0, 2.0, 0.3, -0.30, 0.40, 9.0)
    m1 = Measurement(1.4, 2.1, 0.32, -0.32, 0.46, 9.3)
    cmd = ActuatorCommand(0.1, -0.2, 150.0, 800.0)
    assert est.update(m0, None, cmd).mu == VEH.mu and not seen  # the first measurement has nothing to difference
    est.update(m1, None, cmd)
    bm, wm, vm = -0.31, 0.43, 9.15
    y = (VEH.m * vm * ((-0.32 + 0.30) / T + wm), VEH.Iz * (0.46 - 0.40) / T, VEH.m * (9.3 - 9.0) / T)
    np.testing.assert_allclose(seen["y"], y, rtol=1e-12)
    np.testing.assert_allclose(seen["state"], (bm, wm, vm), rtol=1e-12)
    assert seen["cmd"] == (0.1, -0.2, 150.0, 800.0) and seen["gate"] == 0.7
    assert seen["var"] == pytest.approx(p.mu_sd0 ** 2, rel=1e-12)  # the walk's growth is capped at the prior's
    # the variances: a difference of two samples over T has 2 sd^2 / T^2, a mean of two sd^2 / 2
    model = p.model_sd * VEH.m * VEH.g
    sb, so, sv = SD[3], SD[4], SD[5]
    r = ((model ** 2 + (VEH.m * vm) ** 2 * (2 * sb ** 2 / T ** 2 + so ** 2 / 2)),
         (model * (VEH.a + VEH.b) / 2) ** 2 + VEH.Iz ** 2 * 2 * so ** 2 / T ** 2,
         model ** 2 + VEH.m ** 2 * 2 * sv ** 2 / T ** 2)
    np.testing.assert_allclose(seen["r_var"], r, rtol=1e-12)
    # below v_min no update at all, yet the walk still grows the variance
    slow = Measurement(0.0, 0.0, 0.0, 0.0, 0.0, 2.0)
    est.update(slow, None, cmd)  # mean v (9.3 + 2) / 2: still updated
    seen.clear()
    est.var = 0.01
    est.update(slow, None, cmd)  # mean v 2 m/s
    assert not seen and est.var == pytest.approx(0.01 + p.mu_rate ** 2 * T, rel=1e-12)


def drift_state(tire: TireParams, share_f: float, share_r: float):
    """(beta, omega, v, delta_f, delta_r) with each axle's slip at the given share of its peak slip."""
    from driftlab.tires.axle import peak_slip

    beta, omega, v = -0.45, 0.33, 10.0
    tf, tr = axle_velocity_angles(beta, omega, v, VEH.a, VEH.b)
    kf, pf1, pf2 = tire.axle_tire(False)
    kr, pr1, pr2 = tire.axle_tire(True)
    af = share_f * peak_slip(kf, VEH.Fz_f, VEH.mu, pf1, pf2)
    ar = share_r * peak_slip(kr, VEH.Fz_r, VEH.mu, pr1, pr2)
    return beta, omega, v, tf - af, tr - ar


@pytest.mark.parametrize("shares, bits", [((1.3, 0.9), 3), ((0.8, 0.2), 1), ((0.1, 1.4), 2)])
def test_one_friction_update_is_the_information_form_on_a_model_linear_in_mu(shares, bits):
    """Zero drive: eq. 2's force is mu times a shape, so h(mu_f, mu_r) = mu_f h(1, 0) + mu_r h(0, 1); from a nearly
    flat prior one update lands on the truth, and its variance is 1 / (1/P + sum H_i^2 / R_i) with H the excited
    axles' h(1, 0) and h(0, 1)."""
    tire = TireParams()
    est = FrictionEstimator(T, SD, VEH, tire)
    beta, omega, v, df, dr = drift_state(tire, *shares)
    mu_true, mu0, var0 = 0.62, 0.9, 1e6
    y = np.array(generalized_forces(beta, omega, v, df, dr, 0.0, 0.0, mu_true, mu_true, est.P))
    r_var = est.measurement_variances(v)
    mu, var, ex = friction_update(mu0, var0, y, r_var, beta, omega, v, df, dr, 0.0, 0.0, est.P, 0.5)
    assert ex == bits
    def h(mu_f, mu_r):
        return np.array(generalized_forces(beta, omega, v, df, dr, 0.0, 0.0, mu_f, mu_r, est.P))

    H = np.zeros(3)  # linear in each axle's mu: the secant is the derivative
    if bits & 1:
        H += h(1.0, 1.0) - h(0.5, 1.0)
    if bits & 2:
        H += h(1.0, 1.0) - h(1.0, 0.5)
    H *= 2.0
    var_expect = 1.0 / (1.0 / var0 + np.sum(H ** 2 / r_var))
    assert var == pytest.approx(var_expect, rel=1e-6)
    mu_expect = mu0 + var_expect * np.sum(H * (y - np.array(generalized_forces(
        beta, omega, v, df, dr, 0.0, 0.0, mu0, mu0, est.P))) / r_var)
    assert mu == pytest.approx(mu_expect, rel=1e-7)
    if bits == 3:
        assert mu == pytest.approx(mu_true, rel=1e-6)
    # nothing excited: nothing changes
    beta, omega, v, df, dr = drift_state(tire, 0.2, 0.2)
    assert friction_update(mu0, 0.04, y, r_var, beta, omega, v, df, dr, 0.0, 0.0, est.P, 0.5) == (mu0, 0.04, 0)


def test_the_gate_of_each_fiala_axle_is_at_its_own_loads_sliding_slip():
    """atan(3 mu Fz / C_alpha) per axle (13.2): an axle is excited once |alpha| >= gate x its own, which differs
    between axles of different load even for the same C_alpha."""
    tire = TireParams(kind="fiala", C_alpha_f=120000.0, C_alpha_r=120000.0)
    est = FrictionEstimator(T, SD, VEH, tire)
    gate = 0.5
    own_f = math.atan(3 * VEH.mu * VEH.Fz_f / 120000.0)
    own_r = math.atan(3 * VEH.mu * VEH.Fz_r / 120000.0)
    assert own_r < own_f
    beta, omega, v = -0.3, 0.3, 10.0
    tf, tr = axle_velocity_angles(beta, omega, v, VEH.a, VEH.b)
    y, r_var = np.zeros(3), np.ones(3)
    for a_f, a_r, bits in ((0.9 * gate * own_f, 1.1 * gate * own_r, 2), (1.1 * gate * own_f, 0.9 * gate * own_r, 1),
                           (0.9 * gate * own_r, 0.9 * gate * own_r, 0)):
        out = friction_update(1.0, 0.04, y, r_var, beta, omega, v, tf - a_f, tr - a_r, 0.0, 0.0, est.P, gate)
        assert out[2] == bits, (a_f, a_r)


# ------------------------------------------------------------------ identification


def test_log_samples_are_each_steps_ends_its_duration_and_the_command_held_over_it():
    from driftlab.identify import log_samples

    t = np.array([0.0, 0.05, 0.11, 0.11, 0.18, 0.24])  # one step of dt = 0 (dropped), none over 1.5 x the median (a gap)
    log = {"t": t, "beta": np.array([-0.1, -0.12, -0.15, -0.15, -0.2, -0.22]),
           "omega": np.array([0.3, 0.31, 0.33, 0.33, 0.35, 0.36]), "v": np.array([9.0, 9.1, 2.0, 2.0, 9.4, 9.5]),
           "delta_f": np.arange(6) * 0.01, "delta_r": -np.arange(6) * 0.02, "torque_f": np.arange(6) * 10.0,
           "torque_r": np.arange(6) * 100.0}
    x0, x1, dt, cmd = log_samples(log, v_min=3.0)
    mid_v = np.array([0.5 * (log["v"][k] + log["v"][k + 1]) for k in range(5)])
    keep = [k for k in range(5) if mid_v[k] >= 3.0 and t[k + 1] > t[k]]
    assert keep == [0, 1, 3, 4] and len(x0) == len(x1) == len(dt) == len(cmd) == 4  # step 2: dt = 0, mean v 2 m/s
    for row, k in enumerate(keep):
        np.testing.assert_array_equal(x0[row], [log[c][k] for c in ("beta", "omega", "v")])
        np.testing.assert_array_equal(x1[row], [log[c][k + 1] for c in ("beta", "omega", "v")])
        assert dt[row] == t[k + 1] - t[k]
        # row k's command is the one held over [t_k, t_k+1]
        np.testing.assert_array_equal(cmd[row], [log[c][k] for c in ("delta_f", "delta_r", "torque_f", "torque_r")])


def test_the_truth_is_recovered_from_a_noise_free_log_whose_command_changes_every_row():
    """Pairs of rows whose differences are eq. 1's rates at their mean under the first row's command (the one held
    over the step); the second row carries another command (the next step's), as a real log does."""
    from driftlab.identify import fit_tyre
    from driftlab.models.bicycle import body_rates
    from driftlab.tires.simple_mf import axle_body_force, peak_slip

    truth = {"mu": 0.75, "B_f": -10.0, "C_f": 1.5, "B_r": -13.0, "C_r": 1.65}
    rng = np.random.default_rng(11)
    cols = {c: [] for c in ("t", "beta", "omega", "v", "delta_f", "delta_r", "torque_f", "torque_r")}
    for _ in range(150):
        beta, v = math.radians(rng.uniform(-35, 5)), rng.uniform(6, 14)
        omega = v / rng.uniform(15, 60)
        tf, tr = axle_velocity_angles(beta, omega, v, VEH.a, VEH.b)
        af = peak_slip(truth["B_f"], truth["C_f"]) * rng.uniform(-2, 2)
        ar = peak_slip(truth["B_r"], truth["C_r"]) * rng.uniform(-2, 2)
        c = (tf - af, tr - ar, rng.uniform(-300, 300), rng.uniform(-300, 1200))
        f = axle_body_force(c[0], c[2], af, VEH.Fz_f, truth["mu"], truth["B_f"], truth["C_f"], VEH.r)
        r = axle_body_force(c[1], c[3], ar, VEH.Fz_r, truth["mu"], truth["B_r"], truth["C_r"], VEH.r)
        rates = body_rates(beta, omega, v, f[0], r[0], f[1], r[1], VEH.m, VEH.Iz, VEH.a, VEH.b)
        nxt = (c[0] + rng.uniform(-0.1, 0.1), c[1] + rng.uniform(-0.1, 0.1), rng.uniform(-500, 500), rng.uniform(-500, 500))
        for sign, t, cmd in ((-0.5, 0.0, c), (0.5, T, nxt)):
            cols["t"].append(t)
            for name, x, rate in (("beta", beta, rates[0]), ("omega", omega, rates[1]), ("v", v, rates[2])):
                cols[name].append(x + sign * T * rate)
            for name, x in zip(("delta_f", "delta_r", "torque_f", "torque_r"), cmd):
                cols[name].append(x)
    fit = fit_tyre({k: np.array(v) for k, v in cols.items()}, VEH)
    for name, value in truth.items():
        assert fit.values[name] == pytest.approx(value, rel=1e-6), name
    assert fit.rms_residual < 1e-8


# ------------------------------------------------------------------ the excitation schedule

from driftlab.control.excite import PHASE_RAMP, PHASE_SETTLE, PHASE_STEP, ExciteParams, schedule  # noqa: E402

P = ExciteParams(speeds=[6.0, 9.0, 12.0], settle_s=1.0, ramp_s=2.0, hold_s=1.5, return_s=0.5, steps=3,
                 ramp_share=0.8, ramp_g=0.6, step_share=0.5, pulse_share=0.3)
DMAX = math.radians(35.0)
GRIP = VEH.L * 0.8 * VEH.g


def test_excite_segment_is_settle_two_ramps_and_two_holds_per_step():
    assert P.segment_s() == pytest.approx(1.0 + 2 * 2.0 + 2 * 1.5 * 3)
    seg = P.segment_s()
    for i, v in enumerate(P.speeds):
        assert schedule(P, DMAX, i * seg + 0.5, GRIP) == (PHASE_SETTLE, 0.0, 0.0, v, 0.0)
        assert schedule(P, DMAX, i * seg + seg - 1e-6, GRIP)[0] == PHASE_STEP
        assert schedule(P, DMAX, i * seg + seg - 1e-6, GRIP)[3] == v


@pytest.mark.parametrize("i", [0, 1, 2])
def test_excite_ramp_is_a_triangle_up_to_the_kinematic_turns_lateral_acceleration(i):
    seg, v = P.segment_s(), P.speeds[i]
    top = min(0.8 * DMAX, math.atan(0.6 * GRIP / v ** 2))  # L / R = tan(delta), a_y = v^2 / R
    for frac in (0.1, 0.5, 0.9, 1.0, 1.4, 1.9):
        phase, df, dr, vs, pulse = schedule(P, DMAX, i * seg + 1.0 + frac * 2.0, GRIP)
        assert phase == PHASE_RAMP and dr == 0.0 and vs == v and pulse == 0.0
        assert df == pytest.approx(top * (frac if frac <= 1 else 2 - frac), rel=1e-9)


def test_excite_steps_alternate_hold_return_and_pulse():
    base = 1.0 + 4.0
    for k in range(3):
        sign = 1.0 if k % 2 == 0 else -1.0
        d = sign * 0.5 * DMAX
        t0 = base + 3.0 * k  # each step: hold 1.5 s, then 1.5 s back to straight
        assert schedule(P, DMAX, t0 + 0.7, GRIP) == (PHASE_STEP, d, d, 6.0, 0.0)
        ph, df, dr, _, pulse = schedule(P, DMAX, t0 + 1.5 + 0.2, GRIP)  # 40 % into the 0.5 s return ramp
        assert df == pytest.approx(0.6 * d) and dr == pytest.approx(0.6 * d) and pulse == 0.0
        ph, df, dr, _, pulse = schedule(P, DMAX, t0 + 1.5 + 0.8, GRIP)  # straight: the pulse, drive then brake
        assert (df, dr) == (0.0, 0.0) and pulse == pytest.approx(sign * 0.3)
    # past the last segment its steps repeat
    end = 3 * P.segment_s()
    assert schedule(P, DMAX, end + 0.7, GRIP) == (PHASE_STEP, 0.5 * DMAX, 0.5 * DMAX, 12.0, 0.0)
    assert schedule(P, DMAX, end + 3.7, GRIP) == (PHASE_STEP, -0.5 * DMAX, -0.5 * DMAX, 12.0, 0.0)


def test_excite_speed_loop_torque_is_k_v_m_error_r_per_axle_plus_the_pulse():
    from driftlab.control import build_controller

    cfg = load_config(None, ['controller.kind="excite"', "controller.vehicle.mu=0.8", "controller.k_v=0.7",
                             "controller.torque_share=0.9", 'controller.scale="none"'])  # the numbers as given
    ctl = build_controller(cfg, None)
    veh, p = cfg.controller.vehicle, cfg.controller.params
    out = ctl.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.0, 5.0))  # settle phase at t = 0: v_seg 6 m/s
    force = 0.5 * 0.7 * veh.m * (6.0 - 5.0)
    assert out.command.torque_f == pytest.approx(min(force * veh.r, 0.9 * veh.mu * veh.Fz_f * veh.r), rel=1e-12)
    assert out.command.torque_r == pytest.approx(min(force * veh.r, 0.9 * veh.mu * veh.Fz_r * veh.r), rel=1e-12)
    assert out.diagnostics["v_seg"] == p.speeds[0]


def test_excite_steering_follows_the_schedule_at_the_rate_limit_and_lands_on_it():
    """The command moves toward the schedule's target by at most steer_rate T a step, and by exactly that while far:
    from the ramp's end into the first crab step (a jump of step_share delta_max) it climbs at the limit and lands."""
    from driftlab.control import build_controller

    cfg = load_config(None, ['controller.kind="excite"', "controller.settle_s=0.5", "controller.ramp_s=0.5",
                             "controller.steer_rate=60"])
    ctl = build_controller(cfg, None)
    p, T = cfg.controller.params, cfg.mpc.T
    dmax, step = math.radians(cfg.mpc.delta_max), math.radians(60.0) * T
    grip = cfg.controller.vehicle.L * cfg.controller.vehicle.mu * cfg.controller.vehicle.g
    meas = Measurement(0.0, 0.0, 0.0, 0.0, 0.0, p.speeds[0])
    prev = (0.0, 0.0)
    for k in range(int((p.settle_s + 2 * p.ramp_s + p.hold_s) / T)):
        _, df_t, dr_t, _, _ = schedule(p, dmax, k * T, grip)
        c = ctl.step(meas).command
        for got, target, last in ((c.delta_f, df_t, prev[0]), (c.delta_r, dr_t, prev[1])):
            want = last + max(-step, min(step, target - last))  # the rate limiter written out
            assert got == pytest.approx(want, abs=1e-12), k
        prev = (c.delta_f, c.delta_r)
    assert prev[0] == pytest.approx(p.step_share * dmax) and prev[1] == pytest.approx(p.step_share * dmax)


def test_friction_estimate_returned_is_the_measurement_with_mu_and_its_sd():
    est = FrictionEstimator(T, SD, VEH, TireParams())
    cmd = ActuatorCommand(0.1, -0.2, 150.0, 800.0)
    m0 = Measurement(1.0, 2.0, 0.3, -0.30, 0.40, 9.0)
    m1 = Measurement(1.4, 2.1, 0.32, -0.5, 0.46, 9.3)
    est.update(m0, None, cmd)
    e = est.update(m1, None, cmd)
    assert (e.x, e.y, e.psi, e.beta, e.omega, e.v) == (1.4, 2.1, 0.32, -0.5, 0.46, 9.3)
    assert e.mu == est.mu and e.mu_sd == pytest.approx(math.sqrt(est.var), rel=1e-15)
    cols = est.columns()
    assert {k: cols[k] for k in ("mu_est", "mu_sd", "mu_excited")} == {
        "mu_est": est.mu, "mu_sd": math.sqrt(est.var), "mu_excited": float(est.excited)}
    # eq. I.8: the lower edge is the band's, raised to the grip bound and the prior's edge, never above the estimate
    prior = FrictionParams().mu_sd0
    band = est.mu - 2.0 * math.sqrt(est.var)
    assert cols["mu_shown"] == est.mu_shown <= est.mu
    assert cols["mu_low"] == pytest.approx(min(est.mu, max(band, est.mu_shown, VEH.mu - 2.0 * prior)), rel=1e-15)
    est.reset()
    assert (est.mu, est.var) == (VEH.mu, FrictionParams().mu_sd0 ** 2)
