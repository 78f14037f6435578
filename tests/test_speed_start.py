"""Where the controller starts on a planned path (docs/paths.md, eq. P15; not in the paper): the paper's hierarchy
starts holding the plan's steady corner (the forces of its force and moment balance in the belief, the plan's
a_x) and with the compensation d_k of that corner, so the steady corner is the controller's steady state; the
paper's start (no plan) unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.control import build_controller
from driftlab.models.tracking import U_FXF, U_FXR, U_FYF, U_FYR
from driftlab.paths import build_path, table_for
from driftlab.paths.speed import G, start_acceleration
from driftlab.sim import start_state


def controller(table: dict, sets: list[str] = ()):
    cfg = load_config(None, list(sets), parts={"path": table})
    path = build_path(cfg.path, cfg.controller.vehicle)
    return cfg, path, build_controller(cfg, path)


CIRCLE = {"kind": "circle", "radius": 9.0, "speed": "auto", "speed_max": 12.0, "speed_region": "octagon"}


def test_the_start_forces_are_the_steady_corners_balance():
    cfg, path, ctrl = controller(CIRCLE)
    veh, v = cfg.controller.vehicle, path.speed.at(0.0)
    u = ctrl.u_prev
    L = veh.a + veh.b
    assert u[U_FYF] + u[U_FYR] == pytest.approx(veh.m * v * v / 9.0, rel=1e-6)  # m v^2 kappa: the corner's pull
    assert veh.a * u[U_FYF] - veh.b * u[U_FYR] == pytest.approx(0.0, abs=1e-6)  # no yaw moment
    assert u[U_FYF] == pytest.approx(np.cos(np.pi / 8) * veh.mu * veh.m * G * veh.b / L, rel=1e-6)  # the face
    assert u[U_FXF] == u[U_FXR] == pytest.approx(0.0, abs=1e-6)  # constant speed on the circle


def test_the_start_forces_carry_the_plans_deceleration():
    cfg, path, ctrl = controller({**table_for("hairpin"), "speed_region": "octagon", "speed_jerk": 1.875})
    a_x = start_acceleration(path)
    assert a_x < 0  # the hairpin's start is on its braking
    assert ctrl.u_prev[U_FXF] + ctrl.u_prev[U_FXR] == pytest.approx(cfg.controller.vehicle.m * a_x, rel=1e-9)


@pytest.mark.parametrize("kind", ["paper", "sideslip-mpc"])
def test_the_paper_start_is_unchanged(kind):
    _, _, ctrl = controller({"kind": "circle"}, [f'controller.kind="{kind}"'])
    assert np.all(ctrl.u_prev == 0.0)


def test_the_steady_corner_is_the_controllers_steady_state():
    # with the model's affine term the steady corner is the model's equilibrium: from the start, the first
    # command holds the start forces (an increment within the QP's tolerance) and the prediction stays at zero
    cfg, path, ctrl = controller(CIRCLE, ["mpc.affine_term=true"])
    u0 = ctrl.u_prev.copy()
    out = ctrl.step(start_state(path, cfg.scenario.v_ref))
    u1 = np.array([out.forces.FXf, out.forces.FXr, out.forces.FYf, out.forces.FYr])
    assert np.max(np.abs(u1 - u0)) < 1e-3 * np.max(np.abs(u0))
    # without it (the paper's model) d_k starts at what the model misses there: the prediction plus d is zero
    cfg, path, ctrl = controller(CIRCLE)
    ctrl.step(start_state(path, cfg.scenario.v_ref))
    d = ctrl.estimator.d_hat
    assert abs(d[1]) > 1e-3  # the missing -kappa v_r T on e_phi
    assert d[1] == pytest.approx(-path.speed.at(0.0) / 9.0 * cfg.mpc.T, rel=0.05)
