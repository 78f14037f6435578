"""Properties that catch plausible one-line bugs (issue 15), each against an independent reference.

docs/testing.md lists which planted bug each test catches.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from driftlab.config import AllocationParams, MPCParams, TireParams, VehicleParams, load_config
from driftlab.control.allocation import solve_axle_steering
from driftlab.tires.tir import parse_tir, read_tir, shipped_tir_path

# --------------------------------------------------------------------------- Newton-Raphson accuracy


@pytest.mark.parametrize("rear", [False, True])
def test_newton_raphson_recovers_a_known_steering_angle_to_1e_9(rear):
    """Built from a known delta*: |delta - delta*| < 1e-9 rad over 3000 random cases (the default tolerance).

    Construction (eq. 2, 3, 17 written out here): a body force (FX, FY) inside 0.9 mu Fz, a
    steering angle delta* within the limits, the wheel-frame lateral force
    F_lat = -FX sin delta* + FY cos delta*, the linear-branch slip alpha* with
    mu Fz sin(C atan(B alpha*)) = F_lat, and the axle velocity direction theta = alpha* + delta*.
    """
    veh, tire, alloc = VehicleParams(), TireParams(B_r=-9.0, C_r=1.45), AllocationParams()
    dmax = math.radians(MPCParams().delta_max)
    B, C = tire.axle(rear)
    Fz = veh.Fz_r if rear else veh.Fz_f
    rng = np.random.default_rng(15)
    worst = 0.0
    for _ in range(3000):
        mu = rng.uniform(0.3, 1.2)
        rho, phi, delta_true = rng.uniform(0.0, 0.9), rng.uniform(-math.pi, math.pi), rng.uniform(-0.9, 0.9) * dmax
        FX, FY = rho * mu * Fz * math.cos(phi), rho * mu * Fz * math.sin(phi)
        F_lat = -FX * math.sin(delta_true) + FY * math.cos(delta_true)
        alpha_true = math.tan(math.asin(F_lat / (mu * Fz)) / C) / B
        assert mu * Fz * math.sin(C * math.atan(B * alpha_true)) == pytest.approx(F_lat, abs=1e-9 * Fz)
        res = solve_axle_steering(FX, FY, alpha_true + delta_true, Fz, mu, B, C, alloc, dmax, veh.r)
        assert res.converged
        worst = max(worst, abs(res.delta - delta_true))
    assert worst < 1e-9


# --------------------------------------------------------------------------- controller-level round trip


def _circle_errors(cfg, start, meas) -> tuple[float, float, float, float]:
    """(e_d, e_phi, e_v, e_omega) on a counter-clockwise circle, from its centre (eq. 4, 9; e_d > 0 inside)."""
    R, v_r, k1, k2 = cfg.path.params.radius, cfg.scenario.v_ref, cfg.mpc.k1, cfg.mpc.k2
    cx, cy = start.x - R * math.sin(start.psi_r), start.y + R * math.cos(start.psi_r)
    e_d = R - math.hypot(meas.x - cx, meas.y - cy)
    psi_r = math.atan2(meas.y - cy, meas.x - cx) + math.pi / 2  # tangent, counter-clockwise
    e_phi = (meas.psi + meas.beta - psi_r + math.pi) % (2 * math.pi) - math.pi
    omega_r = v_r * math.cos(e_phi) / (R - e_d) - k1 * e_d - k2 * e_phi  # kappa / (1 - e_d kappa) = 1 / (R - e_d)
    return e_d, e_phi, meas.v - v_r, meas.omega - omega_r


def test_commanded_axle_forces_are_what_the_model_plant_produces():
    """step_detail(meas) -> command; the nominal plant (the controller's own model) at meas gives back u_cmd.

    When nothing saturates (Newton-Raphson converged, both angles inside the limits, both axles
    inside the friction circle and the clamp of eq. 16), the lower layer inverts the plant's
    tire exactly: (FXf, FXr, FYf, FYr) of the plant equal the MPC's commanded forces. The rear
    tire differs from the front one so an axle mix-up shows. States from the first 7 s of
    circle30 (the drift builds up, the rear steering saturates later).
    """
    from driftlab.control.hierarchical import HierarchicalController
    from driftlab.models.tracking import U_FXF, U_FXR, U_FYF, U_FYR
    from driftlab.paths import build_path
    from driftlab.plants.nominal import NominalPlant, NominalPlantParams
    from driftlab.signals import Measurement

    cfg = load_config(None, ["tire.B_r=-10.0", "tire.C_r=1.55"])
    path = build_path(cfg.path)
    ctrl = HierarchicalController(cfg, path)
    veh, eps = cfg.controller.vehicle, cfg.allocation.epsilon
    dmax = math.radians(cfg.mpc.delta_max)
    loop_plant = NominalPlant(cfg.vehicle, cfg.tire, NominalPlantParams())
    p0 = path.point(0.0)
    assert path.kappa(0.0) > 0  # counter-clockwise, as _circle_errors assumes
    loop_plant.reset(Measurement(p0.x, p0.y, p0.psi_r, 0.0, 0.0, cfg.scenario.v_ref))
    checked, worst, util_max = 0, 0.0, 0.0
    for k in range(140):
        meas = loop_plant.measure()
        out = ctrl.step_detail(meas)
        assert out.errors == pytest.approx(_circle_errors(cfg, p0, meas), rel=1e-9, abs=1e-9)
        if k % 5 == 4:
            model = NominalPlant(cfg.controller.vehicle, cfg.controller.tire, NominalPlantParams())
            model.reset(meas)
            model.advance(out.command, 0.0)
            assert model.measure() == meas  # the command is set, the state has not moved
            f = model.axle_forces()
            saturated = (not (out.front.converged and out.rear.converged)
                         or max(abs(out.command.delta_f), abs(out.command.delta_r)) > dmax - 1e-6
                         or max(f.util_f, f.util_r) > 1.0 - 2 * eps)
            if not saturated:
                got = (f.FXf, f.FXr, f.FYf, f.FYr)
                want = tuple(out.u_cmd[i] for i in (U_FXF, U_FXR, U_FYF, U_FYR))
                worst = max(worst, max(abs(g - w) for g, w in zip(got, want)))
                util_max = max(util_max, f.util_f, f.util_r)
                checked += 1
        loop_plant.advance(out.command, cfg.mpc.T)
    assert checked >= 20 and util_max > 0.3 * veh.mu  # enough states, and not only tiny forces
    assert worst < 1e-6


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_newton_raphson_saturates_at_either_limit(sign):
    """The velocity direction far past the limit: the result is sign * delta_max, and eq. 19 has no root inside."""
    veh, tire, alloc = VehicleParams(), TireParams(), AllocationParams()
    dmax = math.radians(MPCParams().delta_max)
    B, C = tire.axle(False)
    FX, FY, theta = 500.0, 0.3 * veh.mu * veh.Fz_f * sign, sign * (dmax + 0.5)
    res = solve_axle_steering(FX, FY, theta, veh.Fz_f, veh.mu, B, C, alloc, dmax, veh.r)
    assert res.delta == sign * dmax
    assert res.torque == pytest.approx((FX * math.cos(res.delta) + FY * math.sin(res.delta)) * veh.r, rel=1e-12)

    def residual(d):  # eq. 19 with eq. 15, written out
        F = -FX * math.sin(d) + FY * math.cos(d)
        return math.tan(math.asin(F / (veh.mu * veh.Fz_f)) / C) / B - theta + d

    signs = {math.copysign(1.0, residual(d)) for d in np.linspace(-dmax, dmax, 201)}
    assert len(signs) == 1


# --------------------------------------------------------------------------- MPC: the QP is the documented cost


def _mpc_case():
    from driftlab.control.mpc import LTVMPC

    cfg = load_config(None, [])
    mpc = LTVMPC(cfg.mpc, cfg.controller.vehicle)
    x = np.array([0.4, -0.06, 0.3, 0.02])
    u_prev = np.array([300.0, 900.0, 2500.0, 1800.0])
    d = np.array([0.01, -0.003, 0.02, 0.004])
    args = (-0.35, 10.2, 1 / 30, 10.0)  # beta, v, kappa_r, v_r
    return cfg, mpc, x, u_prev, d, args


def test_mpc_qp_is_the_documented_cost_of_the_prediction():
    """J(dU) = sum_j |y_j|_Q^2 + sum_i |du_i|_R^2 with y_j the Euler-sampled eq. 7-8 prediction plus
    gamma^j sum_{i<j} A_d^i d (eq. 18): J(dU) - J(0) = dU' H dU / 2 + f' dU for the QP's H, f."""
    from driftlab.models.tracking import input_matrix, state_matrix

    cfg, mpc, x, u_prev, d, (beta, v, kappa_r, v_r) = _mpc_case()
    mpc.solve(x, u_prev, beta, v, kappa_r, v_r, d)
    H, f, _, _, _ = mpc.qp_data()
    p, veh = cfg.mpc, cfg.controller.vehicle
    Ad = np.eye(4) + p.T * state_matrix(v_r, kappa_r, p.kappa_sq_sign)
    Bd = p.T * input_matrix(beta, v, veh.m, veh.Iz, veh.a, veh.b)
    Q, R = np.diag(p.Q), np.diag(p.R)

    def cost(dU):
        dU = dU.reshape(p.Nc, 4)
        xs, u, J, dist, Ai = x.copy(), u_prev.copy(), 0.0, np.zeros(4), np.eye(4)
        for j in range(1, p.Np + 1):
            if j <= p.Nc:
                u = u + dU[j - 1]
            xs = Ad @ xs + Bd @ u
            dist, Ai = dist + Ai @ d, Ai @ Ad  # sum_{i<j} A^i d
            y = xs + p.gamma ** j * dist
            J += y @ Q @ y
        return J + sum(du @ R @ du for du in dU)

    rng = np.random.default_rng(8)
    J0 = cost(np.zeros(4 * p.Nc))
    for _ in range(5):
        dU = rng.normal(0.0, 200.0, 4 * p.Nc)
        assert cost(dU) - J0 == pytest.approx(0.5 * dU @ H @ dU + f @ dU, rel=1e-8, abs=1e-8 * J0)


def test_mpc_octagon_is_inscribed_in_the_friction_circle_and_bounds_the_rates():
    """A force at a vertex direction (22.5 deg) is feasible just inside mu Fz, not just outside; at a face
    normal (0 deg) the limit is mu Fz cos(pi / 8); increments are bounded by dF_max T per input."""
    from driftlab.models.tracking import U_FXF, U_FXR, U_FYF, U_FYR

    cfg, mpc, x, u_prev, d, args = _mpc_case()
    mpc.solve(x, u_prev, *args, d)
    _, _, A, lo, hi = mpc.qp_data()
    n, p, veh = 4 * cfg.mpc.Nc, cfg.mpc, cfg.controller.vehicle
    rate = np.array([p.dFX_max, p.dFX_max, p.dFY_max, p.dFY_max]) * p.T  # FXf, FXr, FYf, FYr
    assert (U_FXF, U_FXR, U_FYF, U_FYR) == (0, 1, 2, 3)
    assert np.array_equal(hi[:n], np.tile(rate, p.Nc)) and np.array_equal(lo[:n], -np.tile(rate, p.Nc))

    def feasible(axle, angle, radius):
        target = u_prev.copy()
        ix, iy = (U_FXF, U_FYF) if axle == 0 else (U_FXR, U_FYR)
        target[ix], target[iy] = radius * math.cos(angle), radius * math.sin(angle)
        dU = np.zeros(n)
        dU[:4] = target - u_prev  # held over the control horizon
        g = A @ dU
        return bool(np.all(g >= lo[n:]) and np.all(g <= hi[n:]))

    for axle, Fz in enumerate((veh.Fz_f, veh.Fz_r)):
        muFz = veh.mu * Fz
        for k in range(8):
            vertex, face = math.pi / 8 + k * math.pi / 4, k * math.pi / 4
            assert feasible(axle, vertex, muFz * (1 - 1e-9)) and not feasible(axle, vertex, muFz * (1 + 1e-6))
            r = muFz * math.cos(math.pi / 8)
            assert feasible(axle, face, r * (1 - 1e-9)) and not feasible(axle, face, r * (1 + 1e-6))


@pytest.mark.parametrize("mode", ["none", "direct", "filtered"])
def test_disturbance_estimate_is_the_first_order_filter(mode):
    """A constant mismatch d: direct gives d, filtered gives (1 - a^k) d with a = exp(-T / tau), none gives 0."""
    from driftlab.control.mpc import DisturbanceEstimator

    T, tau = 0.05, 0.45
    est = DisturbanceEstimator(mode, T, tau)
    d = np.array([0.2, -0.1, 0.05, 0.3])
    a = math.exp(-T / tau)
    for k in range(1, 30):
        est.remember_prediction(np.zeros(4))
        out = est.update(d)
        want = {"none": 0.0 * d, "direct": d, "filtered": (1 - a ** k) * d}[mode]
        assert out == pytest.approx(want, rel=1e-12, abs=1e-15)
    # a heading error across +-pi: the mismatch is the short way round
    est = DisturbanceEstimator("direct", T, tau)
    est.remember_prediction(np.array([0.0, math.pi - 0.01, 0.0, 0.0]))
    assert est.update(np.array([0.0, -math.pi + 0.02, 0.0, 0.0]))[1] == pytest.approx(0.03, abs=1e-12)


# --------------------------------------------------------------------------- simplified tire, nominal plant, loop limits


def test_inverse_tire_clamp_and_the_friction_circle_of_an_axle():
    from driftlab.tires.simple_mf import axle_body_force, inverse_lateral, inverse_lateral_slope

    Fz, mu, B, C, eps, r = 5000.0, 0.9, -11.52, 1.62, 1e-3, 0.3
    clamp = math.tan(math.asin(1 - eps) / C) / B  # eq. 15 at (1 - eps) mu Fz
    for F in (mu * Fz * (1 - eps), mu * Fz, 1.5 * mu * Fz):
        assert inverse_lateral(F, Fz, mu, B, C, eps) == pytest.approx(clamp, rel=1e-12)
        assert inverse_lateral(-F, Fz, mu, B, C, eps) == pytest.approx(-clamp, rel=1e-12)
        assert inverse_lateral_slope(F, Fz, mu, B, C, eps) == 0.0
    F = 0.5 * mu * Fz  # inside: the finite-difference slope
    h = 1e-3
    fd = (inverse_lateral(F + h, Fz, mu, B, C, eps) - inverse_lateral(F - h, Fz, mu, B, C, eps)) / (2 * h)
    assert inverse_lateral_slope(F, Fz, mu, B, C, eps) == pytest.approx(fd, rel=1e-6)
    # an axle asked for a little more than mu Fz delivers mu Fz in the same direction, util 1
    delta, torque, alpha = 0.2, 0.9 * mu * Fz * r, -0.1
    assert 1.0 < math.hypot(torque / r, mu * Fz * math.sin(C * math.atan(B * alpha))) / (mu * Fz) < 1.5
    Fy = mu * Fz * math.sin(C * math.atan(B * alpha))
    FX, FY, util = axle_body_force(delta, torque, alpha, Fz, mu, B, C, r)
    assert math.hypot(FX, FY) == pytest.approx(mu * Fz, rel=1e-12) and util == pytest.approx(1.0, rel=1e-12)
    s = mu * Fz / math.hypot(torque / r, Fy)
    want = ((torque / r) * math.cos(delta) - Fy * math.sin(delta), (torque / r) * math.sin(delta) + Fy * math.cos(delta))
    assert (FX, FY) == pytest.approx((s * want[0], s * want[1]), rel=1e-12)


def test_eq2_slope_and_both_inverse_branches():
    """dF/dalpha of eq. 2 by finite differences; every branch of eq. 16 gives back the force through eq. 2."""
    from driftlab.tires.simple_mf import inverse_lateral_branches, lateral_force, lateral_force_slope, peak_slip

    Fz, mu = 4000.0, 0.9
    for B, C in ((-11.52, 1.62), (-8.0, 1.9), (9.0, 1.3)):
        for alpha in (-0.4, -0.05, 0.0, 0.02, 0.3):
            h = 1e-6
            fd = (lateral_force(alpha + h, Fz, mu, B, C) - lateral_force(alpha - h, Fz, mu, B, C)) / (2 * h)
            assert lateral_force_slope(alpha, Fz, mu, B, C) == pytest.approx(fd, rel=1e-6, abs=1e-3)
        post_peak_floor = abs(math.sin(C * math.pi / 2))
        for frac in (-0.99, -0.6, 0.3, 0.97):
            F = frac * mu * Fz
            branches = inverse_lateral_branches(F, Fz, mu, B, C)
            assert len(branches) == (2 if abs(frac) > post_peak_floor else 1)
            for a in branches:
                assert lateral_force(a, Fz, mu, B, C) == pytest.approx(F, rel=1e-9)
            assert abs(branches[0]) <= peak_slip(B, C) + 1e-12
            if len(branches) == 2:
                assert abs(branches[1]) > peak_slip(B, C)


def test_nominal_plant_coasts_in_a_straight_line():
    """Zero command, zero sideslip and yaw rate: eq. 1 gives no force, so x, y move at v along psi (RK4 exact)."""
    from driftlab.plants.nominal import NominalPlant, NominalPlantParams
    from driftlab.signals import ActuatorCommand, Measurement

    plant = NominalPlant(VehicleParams(), TireParams(), NominalPlantParams(dt=0.005))
    plant.reset(Measurement(1.0, -2.0, 0.3, 0.0, 0.0, 10.0))
    plant.advance(ActuatorCommand(0.0, 0.0, 0.0, 0.0), 1.0)
    m = plant.measure()
    assert (m.x, m.y) == pytest.approx((1.0 + 10.0 * math.cos(0.3), -2.0 + 10.0 * math.sin(0.3)), abs=1e-9)
    assert (m.psi, m.beta, m.omega, m.v) == pytest.approx((0.3, 0.0, 0.0, 10.0), abs=1e-12)


@pytest.mark.parametrize("delay", [0, 2])
def test_closed_loop_applies_each_command_after_the_configured_delay(delay):
    """Command k is applied over [t_(k+delay), t_(k+delay+1)]; zero commands fill the first ``delay`` steps."""
    from driftlab.paths import build_path
    from driftlab.plants.nominal import NominalPlant, NominalPlantParams
    from driftlab.signals import ActuatorCommand, ControlOutput
    from driftlab.sim import ClosedLoop

    class OpenLoop:  # a trivial controller: command k has delta_f = 1e-3 (k + 1)
        T = 0.05

        def reset(self):
            self.k = 0

        def step(self, meas):
            self.k += 1
            return ControlOutput(ActuatorCommand(1e-3 * self.k, 0.0, 0.0, 0.0))

        def summary(self):
            return {}

    cfg = load_config(None, [])
    plant = NominalPlant(cfg.vehicle, cfg.tire, NominalPlantParams())
    loop = ClosedLoop(plant, OpenLoop(), build_path(cfg.path), delay_steps=delay)
    loop.reset()
    applied = [loop.step()["delta_f"] for _ in range(6)]
    assert applied == pytest.approx([0.0] * delay + [1e-3 * (k + 1) for k in range(6 - delay)], abs=1e-15)


def test_anti_windup_feeds_back_what_a_saturated_axle_delivers():
    """mpc.anti_windup = true: on an axle at the steering limit the next u_prev is the tire model's force at the
    commanded steering and torque (eq. 2, 3); an axle inside the limits keeps the MPC's command."""
    from driftlab.control.hierarchical import HierarchicalController
    from driftlab.models.bicycle import axle_velocity_angles
    from driftlab.models.tracking import U_FXF, U_FXR, U_FYF, U_FYR
    from driftlab.paths import build_path
    from driftlab.plants.nominal import NominalPlant, NominalPlantParams
    from driftlab.signals import Measurement

    cfg = load_config(None, ["mpc.anti_windup=true"])
    path = build_path(cfg.path)
    ctrl = HierarchicalController(cfg, path)
    veh, dmax = cfg.controller.vehicle, math.radians(cfg.mpc.delta_max)
    plant = NominalPlant(cfg.vehicle, cfg.tire, NominalPlantParams())
    p0 = path.point(0.0)
    plant.reset(Measurement(p0.x, p0.y, p0.psi_r, 0.0, 0.0, cfg.scenario.v_ref))
    seen = {"saturated": 0, "free": 0}
    for k in range(240):
        meas = plant.measure()
        out = ctrl.step_detail(meas)
        theta = axle_velocity_angles(meas.beta, meas.omega, meas.v, veh.a, veh.b)
        for rear, (ix, iy, st) in enumerate(((U_FXF, U_FYF, out.front), (U_FXR, U_FYR, out.rear))):
            Fz = veh.Fz_r if rear else veh.Fz_f
            B, C = cfg.controller.tire.axle(bool(rear))
            if abs(st.delta) >= dmax - 1e-9:
                Fx, Fy = st.torque / veh.r, veh.mu * Fz * math.sin(C * math.atan(B * (theta[rear] - st.delta)))
                scale = min(1.0, veh.mu * Fz / math.hypot(Fx, Fy))
                want = (scale * (Fx * math.cos(st.delta) - Fy * math.sin(st.delta)),
                        scale * (Fx * math.sin(st.delta) + Fy * math.cos(st.delta)))
                seen["saturated"] += 1
            else:
                want = (out.u_cmd[ix], out.u_cmd[iy])
                seen["free"] += 1
            assert (ctrl.u_prev[ix], ctrl.u_prev[iy]) == pytest.approx(want, rel=1e-9, abs=1e-6)
        plant.advance(out.command, cfg.mpc.T)
    assert seen["saturated"] > 20 and seen["free"] > 20


def test_run_is_stopped_exactly_at_each_documented_limit():
    from driftlab.config import LimitsParams
    from driftlab.signals import Measurement
    from driftlab.sim import check_held

    lim = LimitsParams()
    ok = Measurement(0.0, 0.0, 0.0, 0.1, 0.3, 10.0)
    assert check_held(ok, 0.0, lim) == "ok"
    below, above = 1 - 1e-9, 1 + 1e-9
    for e_d in (lim.e_d_max * below, -lim.e_d_max * below):
        assert check_held(ok, e_d, lim) == "ok"
    for e_d in (lim.e_d_max * above, -lim.e_d_max * above):
        assert check_held(ok, e_d, lim) == "off_path"
    beta = math.radians(lim.beta_max)
    assert check_held(Measurement(0.0, 0.0, 0.0, beta * below, 0.3, 10.0), 0.0, lim) == "ok"
    assert check_held(Measurement(0.0, 0.0, 0.0, -beta * above, 0.3, 10.0), 0.0, lim) == "spun_out"
    assert check_held(Measurement(0.0, 0.0, 0.0, 0.1, lim.omega_max * above, 10.0), 0.0, lim) == "spun_out"
    assert check_held(Measurement(0.0, 0.0, 0.0, 0.1, 0.3, lim.v_min * below), 0.0, lim) == "stalled"
    assert check_held(Measurement(0.0, 0.0, 0.0, 0.1, 0.3, lim.v_min * above), 0.0, lim) == "ok"
    assert check_held(Measurement(math.nan, 0.0, 0.0, 0.1, 0.3, 10.0), 0.0, lim) == "diverged"


# --------------------------------------------------------------------------- .tir strings


@pytest.mark.parametrize("q", ["'", '"'])
def test_dollar_inside_either_quote_is_not_a_comment(q):
    text = f"[MODEL]\nNAME = {q}a $ b ! c{q}   $ the comment\nX = 2 $ {q}quoted in a comment{q}\n"
    tir = parse_tir(text, "q.tir")
    assert tir.sections["MODEL"]["NAME"] == "a $ b ! c"
    assert tir.sections["MODEL"]["X"] == 2.0


def test_round_trip_over_every_string_key_of_the_shipped_file():
    """Each string value of the shipped file, as the raw text has it; then rewritten with a '$' inside
    single or double quotes and a trailing comment, it parses back unchanged."""
    raw = shipped_tir_path().read_text()
    tir = read_tir(shipped_tir_path())
    strings = [(sec, key, val) for sec, items in tir.sections.items() for key, val in items.items() if isinstance(val, str)]
    assert len(strings) >= 8
    lines = []
    for i, (sec, key, val) in enumerate(strings):
        # the raw line, read with a pattern of its own: KEY, '=', a quoted value
        m = re.search(rf"^\s*{key}\s*=\s*(['\"])(.*?)\1", raw, flags=re.MULTILINE | re.IGNORECASE)
        assert m is not None and m.group(2) == val, key
        q = '"' if i % 2 else "'"
        lines += [f"[S{i}]", f"{key} = {q}{val} $ {i}{q}  $ comment {q}x{q}"]
    back = parse_tir("\n".join(lines), "rt.tir")
    for i, (sec, key, val) in enumerate(strings):
        assert back.sections[f"S{i}"][key] == f"{val} $ {i}"


# --------------------------------------------------------------------------- metrics


def test_compute_metrics_on_columns_with_known_answers():
    """e_d = t over 0-80 s at T = 0.05: max, RMS and the mean over the documented 20 s steady window in closed form."""
    from driftlab.sim import compute_metrics

    T, n, window = 0.05, 1600, 20.0  # window: the 20 s of README and docs, not read from the code
    k = np.arange(n)
    t = k * T
    onset = 30.0
    beta = np.where(t >= onset, -0.5, 0.1)
    omega = np.full(n, 0.3)
    cols = {"t": t, "e_d_true": t.copy(), "beta": beta, "omega": omega, "v": 10.0 + 0.01 * t,
            "util_r": np.where(t < 40.0, 0.95, t / 100.0), "util_f": 1.0 - t / 100.0}  # maxima outside the window
    m = compute_metrics(cols, T)
    # steady window: the last 20 s, i.e. k >= n - 20 / T = 1200 (t from 60.00 to 79.95)
    k0 = n - round(window / T)
    mean_last = T * (k0 + n - 1) / 2  # arithmetic series
    rms = T * math.sqrt((n - 1) * (2 * n - 1) / 6)  # sqrt(mean of T^2 k^2)
    assert m["max_abs_lateral_error"] == pytest.approx(T * (n - 1), rel=1e-12)
    assert m["rms_lateral_error"] == pytest.approx(rms, rel=1e-12)
    assert m["steady_state_lateral_error"] == pytest.approx(mean_last, rel=1e-12)
    assert mean_last == pytest.approx(70.0 - T / 2, rel=1e-12)
    assert m["steady_sideslip_deg"] == pytest.approx(math.degrees(-0.5), rel=1e-12)
    assert m["steady_yaw_rate"] == pytest.approx(0.3, rel=1e-12)
    assert m["steady_speed"] == pytest.approx(10.0 + 0.01 * mean_last, rel=1e-12)
    assert m["steady_opposite_sign_fraction"] == 1.0
    assert m["drift_onset_time"] == pytest.approx(onset, abs=1e-12)
    assert m["max_util_rear_steady"] == pytest.approx(T * (n - 1) / 100.0, rel=1e-12)
    assert m["max_util_front_steady"] == pytest.approx(1.0 - T * k0 / 100.0, rel=1e-12)


# --------------------------------------------------------------------------- Monte Carlo draws


def test_monte_carlo_draws_follow_the_documented_seed_sequence():
    """Draw i: child i of SeedSequence(seed).spawn(n) (= SeedSequence(seed, spawn_key=(i,))), one uniform
    per spread in the order given; the noise seed is the child's first uint32 state word."""
    from driftlab.sweep import monte_carlo_runs

    spreads = [("vehicle.mu", 0.6, 1.0, float), ("vehicle.m", 1300.0, 1700.0, float), ("mpc.N", 8.0, 20.0, int)]
    seed, n = 2024, 6
    runs = monte_carlo_runs(n, seed, spreads)
    assert len(runs) == n
    for i, run in enumerate(runs):
        child = np.random.SeedSequence(seed, spawn_key=(i,))
        u = np.random.Generator(np.random.PCG64(child)).random(len(spreads))  # U[0, 1) in order
        for (name, low, high, tp), ui in zip(spreads, u):
            want = low + (high - low) * ui
            if tp is int:
                assert run[name] == round(want) and isinstance(run[name], int)
            else:
                assert run[name] == pytest.approx(want, rel=1e-15)
        assert run["measurement.seed"] == int(child.generate_state(1, dtype=np.uint32)[0])
    assert len({r["vehicle.mu"] for r in runs}) == n  # the draws differ between runs


# --------------------------------------------------------------------------- MF 5.2 combined-slip weights


def _weights_by_hand(tir, kappa: float, alpha: float, Fz: float) -> tuple[float, float, float]:
    """G_xa, G_yk and S_Vyk of PAC2002 (zero camber), written out from the file's coefficients."""
    num = tir.number

    def lam(key):
        return num(key, 1.0)

    Fz0 = num("FNOMIN") * lam("LFZO")
    dfz = (Fz - Fz0) / Fz0
    a = math.tan(alpha)  # alpha*

    def weight(B, C, E, x, sh):
        E = min(E, 1.0)
        return (math.cos(C * math.atan(B * (x + sh) - E * (B * (x + sh) - math.atan(B * (x + sh)))))
                / math.cos(C * math.atan(B * sh - E * (B * sh - math.atan(B * sh)))))

    Bxa = num("RBX1") * math.cos(math.atan(num("RBX2") * kappa)) * lam("LXAL")
    Gxa = weight(Bxa, num("RCX1"), num("REX1") + num("REX2") * dfz, a, num("RHX1"))
    Byk = num("RBY1") * math.cos(math.atan(num("RBY2") * (a - num("RBY3")))) * lam("LYKA")
    Gyk = weight(Byk, num("RCY1"), num("REY1") + num("REY2") * dfz, kappa, num("RHY1") + num("RHY2") * dfz)
    mu_y = (num("PDY1") + num("PDY2") * dfz) * lam("LMUY")
    Dvyk = mu_y * Fz * (num("RVY1") + num("RVY2") * dfz) * math.cos(math.atan(num("RVY4") * a))
    Svyk = Dvyk * math.sin(num("RVY5") * math.atan(num("RVY6", 0.0) * kappa)) * lam("LVYKA")
    return Gxa, Gyk, Svyk


@pytest.mark.parametrize("Fz", [2737.0, 5110.0])
def test_mf52_combined_weights_against_their_closed_forms(Fz):
    """G_xa(kappa, alpha), G_yk(kappa, alpha) and the combined forces at points on both sides of zero."""
    from driftlab.tires.mf52 import MF52

    tir = read_tir(shipped_tir_path())
    t = MF52()
    for kappa in (-0.4, -0.08, -0.01, 0.015, 0.1, 0.5):
        for alpha_deg in (-20.0, -6.0, -1.0, 2.0, 9.0, 25.0):
            alpha = math.radians(alpha_deg)
            Gxa, Gyk, Svyk = _weights_by_hand(tir, kappa, alpha, Fz)
            assert t.weights(kappa, alpha, Fz) == pytest.approx((Gxa, Gyk), rel=1e-12)
            fx, fy = t.forces(kappa, alpha, Fz)
            assert fx == pytest.approx(Gxa * t.pure_longitudinal(kappa, Fz), rel=1e-12)
            assert fy == pytest.approx(Gyk * t.pure_lateral(alpha, Fz) + Svyk, rel=1e-12, abs=1e-9)
    # the asymmetry is real at these points: a sign slip in a shift would not cancel out
    g = [_weights_by_hand(tir, 0.1, math.radians(s * 9.0), Fz)[1] for s in (1, -1)]
    assert abs(g[0] - g[1]) > 1e-3
