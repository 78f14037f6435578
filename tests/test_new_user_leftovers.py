"""The new user's defects left open after the last round (/work/newuser_report.md, prompts/leftovers.md): the
controller step's named fields, log line numbers, the run verdict on a car far off its path or on a lifted wheel,
excite's metrics, a small car's excite, resampled logs, beta_ref judged on short runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.control import build_controller
from driftlab.control.hierarchical import ControlStep
from driftlab.paths import make_path
from driftlab.signals import Measurement


# ---------------------------------------------------------------- 1. the controller step by name

@pytest.mark.parametrize("kind", ["paper", "sideslip-mpc"])
def test_the_step_is_named_and_its_digest_agrees_with_the_detail_field_by_field(kind):
    """_advance gives a ControlStep (its fields by name); step()'s flat digest and step_detail() agree on each, and
    e_d of a car 1 m outside circle30 (on its tangent course) is the closed form -1 m or +1 m (sign convention:
    left of the path positive; the car outside a left turn is on its right)."""
    cfg = load_config(None, [f'controller.kind="{kind}"', "controller.check_equilibrium=false"]
                      if kind != "paper" else [])
    path = make_path("circle30")
    p = path.point(3.0)
    # 1 m to the right of the path (outside the left-hand circle)
    x, y = p.x + math.sin(p.psi_r), p.y - math.cos(p.psi_r)
    meas = Measurement(x, y, p.psi_r, 0.0, 0.3, cfg.scenario.v_ref)
    a = build_controller(cfg, path)._advance(meas)
    assert isinstance(a, ControlStep) and isinstance(a.front, tuple)
    detail = build_controller(cfg, path).step_detail(meas)
    digest = build_controller(cfg, path).step(meas)
    assert abs(detail.errors[0]) == pytest.approx(1.0, abs=1e-3)
    for name, value in zip(("e_d", "e_phi", "e_v", "e_omega"), detail.errors):
        assert digest.diagnostics[name] == pytest.approx(value, abs=1e-12)
    for key, value in (("omega_r", detail.omega_r), ("kappa_r", detail.kappa_r), ("s_path", detail.s),
                       ("v_ref", detail.v_r), ("nr_converged_f", float(detail.front.converged)),
                       ("nr_converged_r", float(detail.rear.converged))):
        assert digest.diagnostics[key] == pytest.approx(value, abs=1e-12)
    assert detail.kappa_r == pytest.approx(1 / 30.0, rel=1e-6)
    assert digest.command.delta_f == pytest.approx(detail.front.delta, abs=1e-12)
    assert digest.command == detail.command

