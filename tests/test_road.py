"""A road whose mu varies ([road] mu, mu_from; not in the paper): the truth at the car's position, the plant on a
patch the same plant at that mu, the owner rule with vehicle.mu, and what is refused."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from driftlab.config import config_from_dict, config_to_dict, load_config
from driftlab.errors import ConfigError
from driftlab.paths import build_path
from driftlab.plants import build_plant
from driftlab.road import MU_COLUMN, build_road
from driftlab.signals import ActuatorCommand, Measurement

WET = ["road.mu=[1.0, 0.6, 0.9]", "road.mu_from=[0, 60, 100]"]
R = 30.0


def on_circle(s: float) -> tuple[float, float, float]:
    """(x, y, heading) of arc length s (m) on the 30 m counter-clockwise circle through the origin."""
    return R * math.sin(s / R), R * (1.0 - math.cos(s / R)), s / R


def expected_mu(s: float) -> float:
    lap = 2.0 * math.pi * R
    s = s % lap
    return 1.0 if s < 60.0 else (0.6 if s < 100.0 else 0.9)


def test_mu_at_the_cars_position_is_the_section_of_its_arc_length_every_lap():
    road = build_road(load_config(None, WET))
    s_values = np.arange(0.25, 3 * 2 * math.pi * R, 1.7)  # three laps, in the order driven
    got = [road.mu_at(*on_circle(s)[:2]) for s in s_values]
    assert got == [expected_mu(s) for s in s_values]
    # off the path, 2 m outside: the section of its projection
    x, y, _ = on_circle(80.0)
    road.reset()
    assert road.mu_at(x * 32 / 30, R - (R - y) * 32 / 30) == 0.6


@pytest.mark.parametrize("plant", ["nominal", "double-track"])
def test_a_plant_step_on_a_patch_is_the_same_plant_at_that_constant_mu(plant):
    x, y, psi = on_circle(80.0)  # inside the 0.6 patch
    start = Measurement(x, y, psi, -0.3, 0.4, 9.0)
    cmd = ActuatorCommand(0.05, -0.02, 300.0, 900.0)
    on_road = build_plant(load_config(None, WET + [f'plant.kind="{plant}"']))
    flat = build_plant(load_config(None, ["vehicle.mu=0.6", f'plant.kind="{plant}"']))
    for p in (on_road, flat):
        p.reset(start)
        p.advance(cmd, 0.05)
    assert on_road.measure() == flat.measure()
    assert on_road.axle_forces() == flat.axle_forces()
    assert on_road.extra_columns()[MU_COLUMN] == 0.6
    assert {k: v for k, v in on_road.extra_columns().items() if k != MU_COLUMN} == flat.extra_columns()


def test_a_run_logs_the_true_mu_of_the_section_at_s_true():
    from driftlab.sim import simulate

    r = simulate(load_config(None, WET), duration=12.0, progress=False, prediction_times=())
    assert r.metrics["status"] == "ok"
    s = r["s_true"]
    np.testing.assert_array_equal(r[MU_COLUMN], [expected_mu(v) for v in s])
    assert 0.6 in r[MU_COLUMN] and 0.9 in r[MU_COLUMN]


def test_default_road_is_vehicle_mu_everywhere_and_writes_no_column():
    cfg = load_config(None)
    assert not cfg.road.varies and build_road(cfg) is None
    assert MU_COLUMN not in build_plant(cfg).extra_columns()


def test_vehicle_mu_is_the_start_of_the_road_and_round_trips():
    cfg = load_config(None, ["road.mu=[0.7, 0.5]", "road.mu_from=[0, 40]"])
    assert cfg.vehicle.mu == 0.7 and cfg.controller.vehicle.mu == 0.7  # the belief takes the truth's, as before
    assert config_from_dict(config_to_dict(cfg)) == cfg
    belief = load_config(None, ["road.mu=[0.7, 0.5]", "road.mu_from=[0, 40]", "controller.vehicle.mu=1.0"])
    assert belief.controller.vehicle.mu == 1.0 and belief.vehicle.mu == 0.7


@pytest.mark.parametrize("overrides, needle", [
    (["road.mu=[1.0, -0.2]", "road.mu_from=[0, 40]"], "road.mu"),
    (["road.mu=[1.0, 4.0]", "road.mu_from=[0, 40]"], "road.mu"),
    (["road.mu=[1.0, 0.5]", "road.mu_from=[0]"], "one section start"),
    (["road.mu=[1.0, 0.5]", "road.mu_from=[5, 40]"], "start at 0"),
    (["road.mu=[1.0, 0.5]", "road.mu_from=[0, 0]"], "increase"),
    (["road.mu=[1.0, 0.5]", "road.mu_from=[0, -3]"], "road.mu_from"),
    (["road.mu=[1.0, 0.5]", "road.mu_from=[0, 40]", "vehicle.mu=0.8"], "both set the road's mu"),
    (["road.mu=[1.0, 0.5]", "road.mu_from=[0, 200]"], "within the lap"),
])
def test_what_is_not_physical_is_refused_naming_it(overrides, needle):
    with pytest.raises(ConfigError, match=needle):
        cfg = load_config(None, overrides)
        build_road(cfg)  # the lap's length is the path's


def test_the_cli_refuses_in_one_line(capsys):
    from driftlab.cli import main

    rc = main(["run", "circle30", "--duration", "0.1", "--no-plots", "--set", "road.mu=[1.0, 0.5]",
               "--set", "road.mu_from=[0, 500]"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "road.mu_from" in err[0]


def test_the_schedule_is_the_drift_profiles_mechanism():
    """[path] beta and [road] mu are one ArcSchedule: the same knots give the same section values."""
    from driftlab.paths.base import ArcSchedule, DriftProfile

    cfg = load_config(None, WET)
    path = build_path(cfg.path)
    prof = DriftProfile([0, 60, 100], [10.0, 6.0, 9.0], steps=True, period=path.length)
    sched = build_road(cfg, path).schedule
    assert isinstance(prof, ArcSchedule) and type(sched) is ArcSchedule
    s = np.linspace(0, 500, 997)
    np.testing.assert_allclose(np.degrees(prof.ahead(0.0, s)) / 10.0, sched.ahead(0.0, s), rtol=1e-15)
    assert dataclasses.replace(cfg.road, mu=[]).varies is False
