"""Drift equilibrium of the controller's model (not in the paper): the reported steering and torques put
through the tire give forces that make eq. 1's rates zero; existence against the friction bound."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.errors import ConfigError
from driftlab.experiments.equilibrium import equilibrium, equilibrium_map
from driftlab.models.bicycle import body_rates, slip_angles
from driftlab.tires.simple_mf import axle_body_force

CFG = load_config(None, [])


@pytest.mark.parametrize("R,v,beta", [(30.0, 10.0, -30.0), (30.0, 10.0, -20.0), (20.0, 9.0, -20.0),
                                      (-20.0, 9.0, 20.0), (50.0, 12.0, -10.0), (30.0, 10.0, 0.0)])
def test_equilibrium_forces_hold_the_circle_through_the_tire(R, v, beta):
    eq = equilibrium(CFG, R, v, beta)
    assert eq["exists"], eq["reason"]
    veh, tire = CFG.controller.vehicle, CFG.controller.tire
    b = math.radians(beta)
    omega = v / R
    af, ar = slip_angles(b, omega, v, math.radians(eq["delta_f_deg"]), math.radians(eq["delta_r_deg"]), veh.a, veh.b)
    # forward: the tire (eq. 2) at the slip the steering gives, the torque as longitudinal force
    FXf, FYf, uf = axle_body_force(math.radians(eq["delta_f_deg"]), eq["torque_f"], af, veh.Fz_f, veh.mu,
                                   *tire.axle(False), veh.r)
    FXr, FYr, ur = axle_body_force(math.radians(eq["delta_r_deg"]), eq["torque_r"], ar, veh.Fz_r, veh.mu,
                                   *tire.axle(True), veh.r)
    np.testing.assert_allclose((FXf, FXr, FYf, FYr), (eq["FXf"], eq["FXr"], eq["FYf"], eq["FYr"]), atol=1e-3)
    rates = body_rates(b, omega, v, FXf, FXr, FYf, FYr, veh.m, veh.Iz, veh.a, veh.b)
    np.testing.assert_allclose(rates, 0.0, atol=1e-6)
    assert eq["util_f"] == pytest.approx(uf, abs=1e-9) and eq["util_r"] == pytest.approx(ur, abs=1e-9)
    assert eq["omega"] == pytest.approx(omega)


def test_no_equilibrium_beyond_the_friction_bound():
    """m v^2 / R above mu m g: no force split can hold the circle, whatever the steering."""
    R, v = 30.0, 10.0
    mu_needed = v * v / R / CFG.vehicle.g  # 0.340
    low = load_config(None, [f"controller.vehicle.mu={0.95 * mu_needed}"])
    eq = equilibrium(low, R, v, -20.0)
    assert not eq["exists"] and "octagon" in eq["reason"]
    assert max(eq["util_f"], eq["util_r"]) > 1.0


def test_steering_limit_bounds_the_sideslip_held():
    """The rear must point near its velocity: beta with |theta_r| well past delta_max has no equilibrium."""
    eq = equilibrium(CFG, 30.0, 10.0, -45.0)
    assert not eq["exists"] and "steering" in eq["reason"]
    emap = equilibrium_map(CFG, [20.0, 30.0], [10.0], np.arange(-45.0, 0.1, 5.0))
    held = emap["exists"][1, 0]
    # feasible betas form one band ending at 0 (grip) and starting where the steering runs out
    assert held[-1] and not held[0]
    first = np.argmax(held)
    assert np.all(held[first:])
    assert emap["beta_min_deg"][1, 0] == emap["betas_deg"][first]


def test_bad_request_is_one_line():
    with pytest.raises(ConfigError) as exc:
        equilibrium(CFG, 0.0, 10.0, -30.0)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("beta", [-20.0, -30.0])
def test_plant_equilibrium_is_held_by_the_plant_itself(beta):
    """Put the double-track plant in the solved steady state and integrate it 1 s: beta, omega, v stay."""
    from driftlab.experiments.equilibrium import plant_equilibrium
    from driftlab.experiments.plant_equilibrium import settle
    from driftlab.plants.double_track import DoubleTrackParams, DoubleTrackPlant
    from driftlab.signals import ActuatorCommand

    cfg = load_config(None, ['plant.kind="double-track"'])
    R, v = 30.0, 10.0
    eq = plant_equilibrium(cfg, R, v, beta)
    assert eq["exists"], eq["reason"]
    plant = DoubleTrackPlant(cfg.vehicle, cfg.plant.params if isinstance(cfg.plant.params, DoubleTrackParams)
                             else DoubleTrackParams())
    b, om = math.radians(beta), v / R
    df, dr = math.radians(eq["delta_f_deg"]), math.radians(eq["delta_r_deg"])
    settle(plant, eq)  # state, actuators, wheel spins and the loads' accelerations of the solved circle
    plant.advance(ActuatorCommand(df, dr, eq["torque_f"], eq["torque_r"]), 1.0)
    m = plant.measure()
    assert math.degrees(abs(m.beta - b)) < 0.05 and abs(m.omega - om) < 1e-3 and abs(m.v - v) < 5e-3
