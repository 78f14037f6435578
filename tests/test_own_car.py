"""A user's own car and road (the new-user trial's items 1, 2, 8, 9, 13, 16; not in the paper): the plan's mu is
the controller's belief, the limits follow the car, the plant's geometry is physical, waypoint units are checked,
and a rear-driven car's equilibrium is reported as what it is. Checked against closed forms: sqrt(mu g R), the
Froude scaling of a length, the static stability factor, the steady force and moment balance."""

from __future__ import annotations

import math

import pytest

from driftlab.config import config_to_toml, load_config
from driftlab.paths import build_path
from driftlab.paths.speed import G


def _circle_plan(*sets: str) -> tuple[float, float]:
    """(the auto plan's speed on a 20 m circle, the resolved path.speed_mu) of a config with ``sets``."""
    cfg = load_config(None, list(sets), parts={"path": {"kind": "circle", "radius": 20.0, "speed": "auto",
                                                        "speed_max": 50.0}})
    return build_path(cfg.path).v_ref(10.0), cfg.path.params.speed_mu


# ---------------------------------------------------------------- item 2: the plan's mu is the belief's by default
@pytest.mark.parametrize("sets, mu", [((), 1.0), (("vehicle.mu=0.6",), 0.6),
                                      (("vehicle.mu=0.6", "controller.vehicle.mu=0.8"), 0.8),
                                      (('vehicle.preset="rwd-sedan"',), 0.55),
                                      (("vehicle.mu=0.6", "path.speed_mu=1.0"), 1.0)])
def test_the_auto_plan_takes_the_controllers_belief_of_mu_unless_given(sets, mu):
    v, speed_mu = _circle_plan(*sets)
    assert speed_mu == mu
    assert v == pytest.approx(math.sqrt(mu * G * 20.0), rel=1e-9)  # (P1) on a circle: v^2 / R = mu g


def test_the_resolved_plan_mu_is_written_out_and_reloads_equal(tmp_path):
    cfg = load_config(None, ["vehicle.mu=0.6"], parts={"path": {"kind": "circle", "speed": "auto", "speed_max": 50.0}})
    f = tmp_path / "config.toml"
    f.write_text(config_to_toml(cfg))
    again = load_config(f)
    assert again == cfg and again.path.params.speed_mu == 0.6
