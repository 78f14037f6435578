"""Issue 21 row 15: one unit convention for the config's angles (degrees), tidy TOML, the paths listing."""

from __future__ import annotations

import math
import tomllib
from dataclasses import fields

import numpy as np

from driftlab.config import Config, config_to_toml, load_config, one_line_lists, toml_value
from driftlab.config_explain import explain
from driftlab.control.allocation import A_TOL, allocation_params
from driftlab.params import MeasurementParams, Params
from driftlab.sim import GaussianSensor, Measurement


def _all_params():
    import driftlab.control  # noqa: F401  (the kinds' parameter classes)
    import driftlab.estimators  # noqa: F401
    import driftlab.paths  # noqa: F401
    import driftlab.plants  # noqa: F401

    seen, todo = set(), [Params]
    while todo:
        cls = todo.pop()
        for sub in cls.__subclasses__():
            if sub not in seen:
                seen.add(sub)
                todo.append(sub)
    return seen


def test_no_key_of_the_config_is_an_angle_in_radians():
    units = {f"{cls.__name__}.{f.name}": f.metadata["unit"] for cls in _all_params() for f in fields(cls)
             if "unit" in f.metadata}
    assert len(units) > 50
    assert not [k for k, u in units.items() if u == "rad"]
    assert units["MeasurementParams.noise_beta"] == units["LimitsParams.beta_max"] == "deg"


def test_angle_noise_in_degrees_reaches_the_sensor_as_the_same_radians():
    cfg = load_config(None, ["measurement.noise_psi=2.0", "measurement.noise_beta=0.5",
                             "measurement.noise_omega=0.01", "measurement.seed=3"])
    sd = cfg.measurement.state_sd
    assert sd[2] == math.radians(2.0) and sd[3] == math.radians(0.5) and sd[4] == 0.01  # omega: rad/s as before
    sensor = GaussianSensor(cfg.measurement)
    truth = Measurement(0.0, 0.0, 0.0, 0.0, 0.0, 10.0)
    draws = np.array([[m.psi, m.beta] for m in (sensor.read(truth) for _ in range(4000))])
    # the sample standard deviation of 4000 draws is within 5 % of sigma (its own sd is sigma / sqrt(2 n), 1.1 %)
    np.testing.assert_allclose(draws.std(axis=0), np.radians([2.0, 0.5]), rtol=0.05)


def test_an_old_value_in_radians_written_in_degrees_gives_the_identical_sensor():
    """The same physics: a noise of 0.01 rad is now written 0.5729577951308232 deg, and draws the same."""
    rad = 0.01
    sd = MeasurementParams(noise_beta=math.degrees(rad)).state_sd
    assert sd[3] == rad  # this value round-trips exactly


def test_the_newton_raphson_tolerance_is_still_1e_6_rad():
    cfg = Config()
    assert cfg.allocation.tol == math.degrees(1e-6) and cfg.allocation.tol_rad == 1e-6
    par = allocation_params(cfg.vehicle, cfg.tire, cfg.allocation, math.radians(cfg.mpc.delta_max))
    assert par[A_TOL] == 1e-6


def test_config_toml_writes_each_list_on_one_line_and_reads_back_equal(tmp_path):
    cfg = load_config(None, ['path.beta=[-30.0, 0.0]', 'path.beta_from=[0.0, 40.0]'])
    text = config_to_toml(cfg)
    (tmp_path / "c.toml").write_text(text, encoding="utf-8")
    assert load_config(tmp_path / "c.toml") == cfg
    assert "Q = [2900.0, 2000.0, 1000.0, 7500.0]\n" in text and "beta = [-30.0, 0.0]\n" in text
    assert not any(line.strip() in ("]", "[") for line in text.splitlines())
    assert tomllib.loads(text)["mpc"]["Q"] == cfg.mpc.Q and tomllib.loads(text)["path"]["beta"] == [-30.0, 0.0]
    assert "Q = [2900.0, 2000.0, 1000.0, 7500.0]  # [" in explain(cfg)


def test_one_line_lists_keeps_strings_and_leaves_nested_lists_alone():
    import tomli_w

    data = {"t": {"names": ["a, b", "c]"], "x": [1.5, -2.0], "s": "= [", "nested": [[1, 2], [3]]}}
    text = tomli_w.dumps(data)
    once = one_line_lists(text)
    assert tomllib.loads(once) == data
    flat = {"t": {"names": ["a, b", "c]"], "x": [1.5, -2.0], "s": "= ["}}
    out = one_line_lists(tomli_w.dumps(flat))
    assert tomllib.loads(out) == flat and 'names = ["a, b", "c]"]\n' in out
    assert toml_value("ccw") == '"ccw"' and toml_value([1.0, 2]) == "[1.0, 2]"


def test_paths_lists_defaults_as_toml_and_package_files_by_name(capsys):
    from driftlab.cli import main

    assert main(["paths"]) == 0
    out = capsys.readouterr().out
    assert 'direction = "ccw"' in out and "'ccw'" not in out
    assert "driftlab/data/track.csv (package data)" in out and "{" not in out


def test_explain_states_the_unit_convention_first():
    from driftlab.params import UNITS_NOTE

    text = explain(Config())
    assert text.splitlines()[0] == f"# {UNITS_NOTE}" and "angle in deg" in UNITS_NOTE
    assert tomllib.loads(text)["measurement"]["noise_beta"] == 0.0  # still TOML
