"""The belief's longitudinal load transfer (``controller.h_cg``; docs/derivations.md eq. 17.1-17.4, not in the paper)
against closed forms, the double-track plant's own load kernel and the static belief it reduces to."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.control import build_controller
from driftlab.control.allocation import A_FZ_F, A_FZ_R
from driftlab.experiments.equilibrium import equilibrium
from driftlab.models.loads import axle_loads
from driftlab.models.tracking import U_FXF, U_FXR, U_FYF, U_FYR
from driftlab.paths import build_path
from driftlab.signals import Measurement
from driftlab.sim import simulate

M, G, A, B, H = 1800.0, 9.81, 1.2, 1.6, 0.55
INSCRIBED = math.cos(math.pi / 8.0)


@pytest.mark.parametrize("ax", [-6.0, -1.0, 0.0, 2.5, 7.0])
def test_the_axle_loads_balance_the_weight_and_the_pitch_moment(ax):
    Fzf, Fzr = axle_loads(M, G, A, B, H, ax)
    assert Fzf + Fzr == pytest.approx(M * G, rel=1e-14)
    # moment about the CG: the road's longitudinal force m a_x acts h below it, the front axle a ahead
    assert Fzr * B - Fzf * A == pytest.approx(M * ax * H, abs=1e-9 * M * G)
    assert (Fzf > M * G * B / (A + B)) == (ax < 0.0) or ax == 0.0  # braking loads the front


def test_the_acceleration_is_clipped_where_one_axle_would_carry_more_than_the_car():
    for ax, lifted in ((-1e3, 1), (1e3, 0)):  # lifted: the axle whose load would go negative
        loads = axle_loads(M, G, A, B, H, ax)
        assert loads[lifted] == pytest.approx(0.0, abs=1e-9) and sum(loads) == pytest.approx(M * G, rel=1e-14)
    assert axle_loads(M, G, A, B, 0.0, 50.0) == pytest.approx((M * G * B / (A + B), M * G * A / (A + B)), rel=1e-15)


def test_the_belief_loads_are_the_double_track_plants_axle_sums_at_the_same_acceleration():
    """The plant's kernel (the truth's own copy, with its sign convention) at a_y = 0."""
    from driftlab.plants.double_track import DoubleTrackPlant, _loads

    cfg = load_config(None, ['plant.kind="double-track"'])
    P = DoubleTrackPlant(cfg.vehicle, cfg.plant.params).model_params
    v = cfg.vehicle
    for ax in (-5.0, -0.7, 3.0):
        fl, fr, rl, rr = _loads(ax, 0.0, P)
        np.testing.assert_allclose(axle_loads(v.m, v.g, v.a, v.b, cfg.plant.params.h_cg, ax), (fl + fr, rl + rr),
                                   rtol=1e-12)


def controller(sets, path=None):
    cfg = load_config(None, sets)
    return build_controller(cfg, build_path(cfg.path) if path is None else path), cfg


@pytest.mark.parametrize("kind", ["paper", "sideslip-mpc"])
def test_each_step_feeds_the_loads_of_the_last_command_to_the_octagon_and_the_lower_layer(kind):
    c, cfg = controller([f'controller.kind="{kind}"', "controller.h_cg=0.55"])
    veh = cfg.controller.vehicle
    meas = Measurement(0.0, 0.0, 0.0, 0.0, 0.0, 10.0)
    for _ in range(3):
        u_before = c.u_prev.copy()
        c.step(meas)
        ax = (u_before[U_FXF] + u_before[U_FXR]) / veh.m
        Fzf, Fzr = veh.m * (veh.g * veh.b - ax * 0.55) / veh.L, veh.m * (veh.g * veh.a + ax * 0.55) / veh.L
        assert c.loads == pytest.approx((Fzf, Fzr), rel=1e-14)
        radius = c.mpc.octagon_radius.reshape(c.mpc.Nc, 2, 4)  # step, axle, face
        np.testing.assert_allclose(radius[:, 0], veh.mu * Fzf * INSCRIBED, rtol=1e-14)
        np.testing.assert_allclose(radius[:, 1], veh.mu * Fzr * INSCRIBED, rtol=1e-14)
        par = c._alloc_par  # noqa: SLF001 (the controller's own packed lower-layer parameters)
        assert (par[A_FZ_F], par[A_FZ_R]) == pytest.approx((Fzf, Fzr), rel=1e-14)
        c.u_prev[U_FXF] = c.u_prev[U_FXR] = -2000.0  # braking: the next step's front load rises
    c.step(meas)
    assert c.loads[0] == pytest.approx(veh.Fz_f + 4000.0 * 0.55 / veh.L, rel=1e-12)


def test_an_online_mu_and_the_loads_make_one_octagon():
    c, cfg = controller(['controller.kind="sideslip-mpc"', "controller.h_cg=0.55"])
    c.set_road_mu(0.6)
    c.set_acceleration(-3.0)
    Fzf, Fzr = c.loads
    r = c.mpc.octagon_radius.reshape(c.mpc.Nc, 2, 4)
    np.testing.assert_allclose((r[0, 0, 0], r[0, 1, 0]), (0.6 * Fzf * INSCRIBED, 0.6 * Fzr * INSCRIBED), rtol=1e-14)


def test_the_linearization_does_not_involve_the_loads_only_the_octagon_does():
    """eq. 7-8 take the axle forces as inputs: H and f of the QP are the same under any loads (a_x frozen per step);
    only the octagon rows' bounds move, by mu dF_z cos(pi/8)."""
    x = np.array((0.3, -0.05, 0.4, 0.02, 0.01))
    u = np.array((-1500.0, -1500.0, 3000.0, 2500.0))
    data = []
    for h in (0.0, 0.55):
        c, cfg = controller(['controller.kind="sideslip-mpc"', f"controller.h_cg={h}", "controller.preview=false",
                             "controller.check_equilibrium=false"])
        if h:
            c.set_acceleration((u[U_FXF] + u[U_FXR]) / cfg.controller.vehicle.m)
        c.mpc.solve(x, u, -0.3, 10.0, 1 / 30, 10.0, np.zeros(5), 0.3)
        data.append([np.array(d, copy=True) for d in c.mpc.qp_data()])
    (H0, f0, A0, lo0, up0), (H1, f1, A1, lo1, up1) = data
    np.testing.assert_array_equal(H0, H1)
    np.testing.assert_array_equal(f0, f1)
    np.testing.assert_array_equal(A0, A1)
    n = H0.shape[0]
    np.testing.assert_array_equal(up0[:n], up1[:n])  # the rate bounds
    veh = cfg.controller.vehicle
    dF = veh.m * 3000.0 / veh.m * 0.55 / veh.L  # |a_x| m h / L, braking at 3000 N in all
    shift = (up1 - up0)[n:].reshape(-1, 2, 4)
    np.testing.assert_allclose(shift[:, 0], veh.mu * dF * INSCRIBED, rtol=1e-9)
    np.testing.assert_allclose(shift[:, 1], -veh.mu * dF * INSCRIBED, rtol=1e-9)


def test_the_equilibrium_check_uses_the_loads_of_the_steady_circles_acceleration():
    base = ['controller.kind="sideslip-mpc"']
    R, v, beta = 30.0, 10.0, -30.0
    static = equilibrium(load_config(None, base), R, v, beta)
    loaded = equilibrium(load_config(None, base + ["controller.h_cg=0.55"]), R, v, beta)
    veh = load_config(None, base).controller.vehicle
    ax = -v * v / R * math.sin(math.radians(beta))  # > 0: the drift's centripetal force has a forward part
    Fzf, Fzr = axle_loads(veh.m, veh.g, veh.a, veh.b, 0.55, ax)
    assert Fzf < veh.Fz_f
    for e, (lf, lr) in ((static, (veh.Fz_f, veh.Fz_r)), (loaded, (Fzf, Fzr))):
        assert e["util_f"] == pytest.approx(math.hypot(e["FXf"], e["FYf"]) / (veh.mu * lf), rel=1e-12)
        assert e["util_r"] == pytest.approx(math.hypot(e["FXr"], e["FYr"]) / (veh.mu * lr), rel=1e-12)
    # the forces of a split are the circle's alone (eq. 9.1): at its split the loads set the utilization
    assert (loaded["FXf"] + loaded["FXr"]) / veh.m == pytest.approx(ax, rel=1e-12)


def short_run(sets, plant="nominal", duration=1.0):
    cfg = load_config(None, ['controller.kind="sideslip-mpc"', f'plant.kind="{plant}"', *sets])
    return simulate(cfg, duration, progress=False, prediction_times=()).columns


COMMANDS = ("delta_f", "delta_r", "torque_f", "torque_r", "FXf_cmd", "FXr_cmd", "FYf_cmd", "FYr_cmd")


def test_h_cg_zero_is_the_static_belief_and_a_vanishing_one_tends_to_it():
    default, zero, tiny = short_run([]), short_run(["controller.h_cg=0"]), short_run(["controller.h_cg=1e-9"])
    for name in COMMANDS:
        a, b, c = (np.asarray(r[name]) for r in (default, zero, tiny))
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * max(1.0, np.abs(a).max()))
        np.testing.assert_allclose(c, a, rtol=0, atol=1e-5 * max(1.0, np.abs(a).max()))


def test_a_preset_with_a_plant_table_gives_sideslip_mpc_its_cg_height_and_the_paper_kind_none():
    from driftlab.vehicles import F1TENTH

    cfg = load_config(None, ['vehicle.preset="rc-10"', 'controller.kind="sideslip-mpc"'])
    assert cfg.controller.params.h_cg == F1TENTH["h_cg"]
    assert load_config(None, ['vehicle.preset="rc-10"']).controller.params.h_cg == 0.0
    assert load_config(None, ['controller.kind="sideslip-mpc"']).controller.params.h_cg == 0.0  # the paper car
    assert load_config(None, ['vehicle.preset="rc-10"', 'controller.kind="sideslip-mpc"',
                              "controller.h_cg=0"]).controller.params.h_cg == 0.0
