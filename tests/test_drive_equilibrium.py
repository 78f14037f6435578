"""Drivetrain-aware drift equilibria (issue 22 item 1, docs/derivations.md section 14): the reported state and
inputs, put through the nominal plant's own axles, satisfy the closed-form steady-state force and moment balance
of a circle (total force m v^2 / R perpendicular to the velocity, no yaw moment) to 0.1 %; the missing actuators
are zero; the driven unsteered axle sits on its friction circle."""

from __future__ import annotations

import math

import pytest

from driftlab.config import load_config
from driftlab.errors import ConfigError
from driftlab.experiments.drive_equilibrium import steady_balance_error
from driftlab.experiments.equilibrium import equilibrium

P1 = ["vehicle.m=1724", "vehicle.Iz=1300", "vehicle.a=1.35", "vehicle.b=1.15", "vehicle.mu=0.55",
      'vehicle.drivetrain="rwd-fws"', "tire.B_f=-21.6", "tire.C_f=1.3", "tire.B_r=-26.8", "tire.C_r=1.3"]
"""Hindiyeh & Gerdes (JDSMC 2014) vehicle P1 on gravel, its tyre as eq. 2 of the same slope (issue 22)."""
FIALA = ['tire.kind="fiala"', "tire.C_alpha_f=120000", "tire.C_alpha_r=175000"]


@pytest.mark.parametrize("tire", [[], FIALA], ids=["mf", "fiala"])
def test_rwd_drift_of_the_p1_car_balances_with_the_rear_on_its_friction_circle(tire):
    cfg = load_config(None, P1 + tire)
    eq = equilibrium(cfg, 14.23, 8.54, -20.0)
    assert eq["delta_r_deg"] == 0.0 and eq["torque_f"] == 0.0 and eq["torque_r"] > 0
    assert steady_balance_error(cfg, eq) < 1e-3
    assert eq["util_r"] == pytest.approx(1.0, abs=1e-9)  # the drive force sets the rear's lateral capacity
    assert -23.0 < eq["beta_deg"] < -19.0  # a drift, counter-steered
    assert eq["delta_f_deg"] < 0 < eq["radius"]
    assert eq["exists"] == (abs(eq["beta_deg"] + 20.0) <= 1.0)


def test_rwd_fws_sideslip_is_set_by_radius_and_speed():
    """Two inputs for three balances: at one R and v the model holds isolated sideslips, not any."""
    cfg = load_config(None, P1 + FIALA)
    held = equilibrium(cfg, 14.23, 8.54, -20.0)
    far = equilibrium(cfg, 14.23, 8.54, -35.0)
    assert held["exists"] and not far["exists"] and "holds beta" in far["reason"]
    assert far["beta_deg"] == pytest.approx(held["beta_deg"], abs=1e-6)


@pytest.mark.parametrize("tire", [[], FIALA], ids=["mf", "fiala"])
def test_rwd_grip_of_the_paper_car_balances_inside_the_rear_friction_circle(tire):
    """The grip branch (derivations 14.3): a small positive sideslip, the rear well inside its circle, little drive."""
    cfg = load_config(None, ['vehicle.drivetrain="rwd-fws"'] + tire)
    eq = equilibrium(cfg, 30.0, 10.0, 2.5)
    assert eq["exists"], eq["reason"]
    assert 1.5 < eq["beta_deg"] < 3.5 and eq["util_r"] < 0.5 and 0 < eq["torque_r"] < 100.0
    assert steady_balance_error(cfg, eq) < 1e-3


@pytest.mark.parametrize("drivetrain,beta", [("4wd-fws", -20.0), ("4wd-fws", -5.0), ("fwd-fws", 2.0)])
def test_front_steered_drivetrains_balance_with_the_rear_unsteered(drivetrain, beta):
    cfg = load_config(None, [f'vehicle.drivetrain="{drivetrain}"'])
    eq = equilibrium(cfg, 30.0, 10.0, beta)
    assert eq["exists"], eq["reason"]
    assert eq["delta_r_deg"] == 0.0
    if drivetrain == "fwd-fws":
        assert eq["torque_r"] == 0.0
    assert steady_balance_error(cfg, eq) < 1e-3


def test_the_sideslip_refusal_honours_the_drivetrain():
    """sideslip-mpc's refusal reads the belief's drivetrain: the paper's car as rwd-fws asks a drift it has not."""
    from driftlab.control.sideslip import SideslipParams
    from driftlab.experiments.equilibrium import refuse_without_equilibrium
    from driftlab.paths import build_path

    cfg = load_config(None, ['controller.kind="sideslip-mpc"', "controller.beta_ref=-20"])
    refuse_without_equilibrium(cfg, cfg.controller.params, build_path(cfg.path))  # 4wd-4ws holds it
    rwd = load_config(None, ['controller.kind="sideslip-mpc"', "controller.beta_ref=-20", 'vehicle.drivetrain="rwd-fws"'])
    with pytest.raises(ConfigError) as exc:
        refuse_without_equilibrium(rwd, rwd.controller.params, build_path(rwd.path))
    assert "\n" not in str(exc.value) and "no drift equilibrium" in str(exc.value)
    assert isinstance(cfg.controller.params, SideslipParams)


def hold_on_plant(cfg, eq, seconds: float = 1.0):
    """The double-track plant settled in ``eq``'s steady state and run ``seconds`` under its command: the
    (beta rad, omega rad/s, v m/s) it ends at."""
    from driftlab.experiments.plant_equilibrium import settle
    from driftlab.plants.double_track import build_double_track
    from driftlab.signals import ActuatorCommand

    plant = build_double_track(cfg, cfg.plant.params)
    settle(plant, eq)
    plant.advance(ActuatorCommand(math.radians(eq["delta_f_deg"]), math.radians(eq["delta_r_deg"]), eq["torque_f"],
                                  eq["torque_r"]), seconds)
    m = plant.measure()
    return m.beta, m.omega, m.v


def test_plant_equilibrium_of_the_rwd_sedan_is_held_by_the_plant():
    """The double-track plant's own RWD drift (its section tyre, load transfer, rolling resistance): put in it, the
    plant stays there; delta_r 0, no front torque, the sideslip solved for within 1 deg of the request."""
    from driftlab.experiments.equilibrium import plant_equilibrium

    R, v = 14.23, 8.54
    cfg = load_config(None, ['vehicle.preset="rwd-sedan"', 'plant.kind="double-track"'])
    eq = plant_equilibrium(cfg, R, v, -31.0)
    assert eq["exists"], eq["reason"]
    assert eq["residual"] < 1e-7 and eq["delta_r_deg"] == 0.0 and eq["torque_f"] == 0.0
    b, om, speed = hold_on_plant(cfg, eq)
    assert math.degrees(abs(b - math.radians(eq["beta_deg"]))) < 0.05 and abs(om - v / R) < 1e-3
    assert abs(speed - v) < 5e-3


def test_the_plant_speed_of_a_requested_rwd_drift_is_where_the_plant_holds_it():
    """solve_speed (the plant's eq. 16.1): beta held at the request, the speed the unknown. Two independent checks:
    the plant's own solve at that speed, beta the unknown, returns the requested beta (the inverse of the map
    v -> beta; near it: the map has more than one branch at this speed),
    and the plant put in that state stays there (beta, omega = v / R, v)."""
    from driftlab.experiments.equilibrium import plant_equilibrium

    from driftlab.experiments.plant_equilibrium import settle
    from driftlab.plants.double_track import P_KD, build_double_track

    R, beta = 14.23, -20.0
    cfg = load_config(None, ['vehicle.preset="rwd-sedan"', 'plant.kind="double-track"'])
    eq = plant_equilibrium(cfg, R, 7.5, beta, solve_speed=True)  # from a first iterate 1 m/s off
    assert eq["exists"] and eq["speed_solved"] and eq["residual"] < 1e-7, eq["reason"]
    v = eq["speed"]
    assert abs(v - 7.5) > 0.5 and eq["omega"] == pytest.approx(v / R, rel=1e-12) and eq["beta_deg"] == beta
    # the plant's own forces at that state against the circle's closed form: tyres minus drag k v (vx, vy) give
    # m omega (-vy, vx), the drag at the solved speed (at the first iterate's it misses by k dv v, about 3 N)
    plant = build_double_track(cfg, cfg.plant.params)
    settle(plant, eq)
    f, m, kd = plant.axle_forces(), cfg.vehicle.m, plant.model_params[P_KD]
    vx, vy = v * math.cos(math.radians(beta)), v * math.sin(math.radians(beta))
    om = v / R
    assert f.FXf + f.FXr - kd * v * vx == pytest.approx(-m * om * vy, abs=1e-5 * m * 9.81)
    assert f.FYf + f.FYr - kd * v * vy == pytest.approx(m * om * vx, abs=1e-5 * m * 9.81)
    back = plant_equilibrium(cfg, R, v, beta)  # the other unknown: v given, beta solved for
    assert back["exists"] and back["beta_deg"] == pytest.approx(beta, abs=0.01)
    b, om, speed = hold_on_plant(cfg, eq)
    assert math.degrees(abs(b - math.radians(beta))) < 0.05 and abs(om - v / R) < 1e-3 and abs(speed - v) < 5e-3


def test_solve_speed_leaves_a_car_with_inputs_to_spare_at_its_speed():
    from driftlab.experiments.equilibrium import plant_equilibrium

    cfg = load_config(None, ['plant.kind="double-track"'])
    eq = plant_equilibrium(cfg, 30.0, 10.0, -30.0, solve_speed=True)
    assert eq["speed"] == 10.0 and "speed_solved" not in eq
