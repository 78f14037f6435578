"""The double-track plant's four-wheel grip limit (docs/paths.md, eq. G1-G5; not in the paper): the closed form
against the tyre's own force curve at the plant's own loads, its identities, and the plant's solved steady corner."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.experiments.grip_limit import axle_limit, grip_limit, solved_grip_limit, wheel_peak
from driftlab.experiments.plant_equilibrium import plant_equilibrium, settle, truth_plant
from driftlab.plants.double_track import IOM, IVX, IVY, P_KD, P_M, _loads

ALPHAS = np.radians(np.linspace(0.0, 30.0, 6001))


def cfg_of(sets=()):
    return load_config(None, list(sets), parts={"plant": {"kind": "double-track"}})


def numeric_peak(tire, Fz: float) -> float:
    """The largest |F_y0| of the tyre's pure lateral curve at load ``Fz`` over 0-30 deg of slip (grid 0.005 deg)."""
    return max(abs(tire.pure_lateral(float(a), Fz)) for a in ALPHAS)


def test_the_wheel_peak_is_the_tyres_largest_lateral_force():
    cfg = cfg_of()
    q1, q2, F0 = wheel_peak(cfg)
    tire = truth_plant(cfg).tire
    for Fz in (800.0, 2737.0, 3800.0, 5110.0, 7500.0):
        assert numeric_peak(tire, Fz) == pytest.approx((q1 + q2 * (Fz - F0) / F0) * Fz, rel=1e-5)  # (G2)


@pytest.mark.parametrize("sets", [(), ("plant.h_cg=0.4", "plant.roll_stiffness_front=0.7"), ("vehicle.mu=0.6",)])
def test_the_limiting_axle_is_at_its_wheels_peaks_at_the_plants_loads(sets):
    cfg = cfg_of(sets)
    plant = truth_plant(cfg)
    veh, P, tire = cfg.vehicle, plant.model_params, plant.tire
    lim = grip_limit(cfg)
    need = {"front": veh.b / veh.L, "rear": veh.a / veh.L}
    for a_y, below in ((lim["a_y"], None), (0.99 * lim["a_y"], True), (1.01 * lim["a_y"], False)):
        fl, fr, rl, rr = _loads(0.0, a_y, P)  # the plant's quasi-static loads (G1)
        cap = {"front": numeric_peak(tire, fl) + numeric_peak(tire, fr),
               "rear": numeric_peak(tire, rl) + numeric_peak(tire, rr)}
        k = lim["limiting_axle"]
        if below is None:
            assert cap[k] == pytest.approx(veh.m * a_y * need[k], rel=1e-4)  # (G4): on its peaks exactly
        else:
            assert (cap[k] > veh.m * a_y * need[k]) is below  # the first crossing, not a later one
    other = "rear" if lim["limiting_axle"] == "front" else "front"
    assert lim[f"a_y_{other}"] >= lim["a_y"]


def test_without_load_sensitivity_the_transfer_costs_nothing():
    # q2 = 0: D = q1 F_z is linear in the load, so each axle holds q1 g whatever its transfer (the belief's eq. 2)
    m, g, share = 1600.0, 9.81, 0.65
    for transfer in (0.0, 300.0, 900.0):
        assert axle_limit(m, share, m * g * share, transfer, 0.95, 0.0, 3800.0) == pytest.approx(0.95 * g, rel=1e-12)


def test_a_lifted_inner_wheel_leaves_the_outer_ones_peak():
    m, g, share, q1, q2, F0 = 1600.0, 9.81, 0.4, 1.0, -0.05, 3800.0
    F = m * g * share
    transfer = 5000.0  # lifts the inner wheel at a_y = F / (2 transfer), far below the peaks' limit
    a = axle_limit(m, share, F, transfer, q1, q2, F0)
    assert a > F / (2 * transfer)
    assert m * share * a == pytest.approx((q1 + q2 * (F - F0) / F0) * F, rel=1e-12)  # the outer wheel at F alone


def test_the_belief_limit_and_the_speed():
    cfg = cfg_of()
    lim = grip_limit(cfg, 9.0)
    assert lim["v"] == pytest.approx(math.sqrt(lim["a_y"] * 9.0), rel=1e-12)
    assert lim["v_mu_g"] == pytest.approx(math.sqrt(cfg.vehicle.mu * cfg.vehicle.g * 9.0), rel=1e-12)
    assert lim["v"] < lim["v_mu_g"]  # the paper car's front tyres peak below mu F_z (PDY1 LMUY < 1 at their load)


@pytest.mark.slow
def test_the_plants_own_steady_corner_ends_below_the_closed_form():
    cfg = cfg_of()
    lim = grip_limit(cfg, 9.0)
    sol = solved_grip_limit(cfg, 9.0, 0.0, tol=0.01)
    assert not sol["exists_at_bound"]  # (G5) is an upper bound of the plant's steady corner
    assert 0.97 * lim["v"] <= sol["v"] < lim["v"]  # parallel steer and drag cost a little of it
    eq = plant_equilibrium(cfg, 9.0, sol["v"], 0.0)
    assert eq["exists"] and eq["residual"] < 1e-7


def body_balance(cfg, eq: dict) -> float:
    """The largest of the steady circle's three body balances (force along x, y over m g, yaw moment over m g 1 m)
    at the solve ``eq``, from the plant's own kernel: the plant put in ``eq`` (``settle``), its wheel forces and
    loads as it computes them (``wheel_values``), Newton's law of a steady circle (inertial acceleration omega x V,
    drag k_d |V| V) written out here, not taken from ``plant_equilibrium``."""
    plant = truth_plant(cfg)
    settle(plant, eq)
    P, s, w = plant.model_params, plant.state, plant.wheel_values()
    m, kd, g = P[P_M], P[P_KD], cfg.vehicle.g
    vx, vy, om = s[IVX], s[IVY], s[IOM]
    speed = math.hypot(vx, vy)
    fx = sum(w["Fxb"]) - kd * speed * vx + m * om * vy  # m (dv_x/dt - omega v_y) = 0 on a steady circle
    fy = sum(w["Fyb"]) - kd * speed * vy - m * om * vx
    mz = sum(x * f_y - y * f_x for (x, y, _), f_x, f_y in zip(plant.wheel_geometry, w["Fxb"], w["Fyb"]))
    return max(abs(fx), abs(fy), abs(mz)) / (m * g)  # the moment per 1 m of arm, as plant_equilibrium's


@pytest.mark.slow
def test_no_steady_drift_at_sqrt_mu_g_R_is_what_the_plants_own_forces_say():
    # the grip-limit block's drift table: at sqrt(mu g R) on R 9 m no drift is a steady state of the truth. The
    # solver's best solve there leaves the body's balances off by a tenth of m g and more by the plant's own
    # forces, while a drift the solver calls steady (beta -30 deg at 8 m/s, below v*) balances to rounding. This
    # checks the verdict at the solver's best point; it does not prove that no other point balances (a bound of
    # the four wheels' peak forces in any direction, yaw and drag balanced, does not exclude one for this car)
    cfg = cfg_of()
    v = grip_limit(cfg, 9.0)["v_mu_g"]
    steady = plant_equilibrium(cfg, 9.0, 8.0, -30.0)
    assert steady["exists"] and body_balance(cfg, steady) < 1e-9
    for beta in (-10.0, -30.0):
        eq = plant_equilibrium(cfg, 9.0, v, beta)
        off = body_balance(cfg, eq)
        assert not eq["exists"] and off > 0.1
        assert eq["reason"].startswith("the force and moment balances do not close")  # not the steering or motors
        assert eq["residual"] >= off - 1e-12  # the solver's residual holds these three balances among its own


def test_the_reason_a_solve_is_no_steady_state_is_the_one_its_numbers_show():
    # plant_equilibrium names the first failed condition of its best solve: balances, then steering, then motors
    cfg = cfg_of()
    delta_max = cfg.mpc.delta_max  # deg, the steering limit the solve is held to
    steer = plant_equilibrium(cfg, 30.0, 10.0, -34.0)  # balanced, the rear steering past its limit, the front within
    assert steer["residual"] < 1e-7 and abs(steer["delta_r_deg"]) > delta_max >= abs(steer["delta_f_deg"])
    assert not steer["exists"] and steer["reason"] == "the steady state needs steering beyond mpc.delta_max"
    open_ = plant_equilibrium(cfg, 9.0, 8.5, -36.0)  # no start closes the balances
    assert open_["residual"] > 1e-4 and not open_["exists"]
    assert open_["reason"].startswith("the force and moment balances do not close")
    held = plant_equilibrium(cfg, 9.0, 7.0, -38.0)
    assert held["exists"] and held["reason"] == "" and held["residual"] < 1e-7
