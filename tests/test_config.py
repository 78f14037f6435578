"""Config: the shipped file is the paper's table, TOML round trips, checks name the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from driftlab.cli import main
from driftlab.config import Config, config_to_toml, load_config
from driftlab.errors import ConfigError
from driftlab.results import read_timeseries

ROOT = Path(__file__).resolve().parents[1]


def test_shipped_config_is_the_default_and_the_papers_table():
    cfg = load_config(ROOT / "configs" / "paper.toml")
    assert cfg == Config()
    v, t, m = cfg.vehicle, cfg.tire, cfg.mpc
    assert (v.m, v.Iz, v.a, v.b, v.r) == (1600.0, 1536.7, 1.015, 1.895, 0.325)
    assert (t.B, t.C) == (-11.52, 1.62)
    assert (m.T, m.Np, m.Nc, m.delta_max, m.dFX_max, m.dFY_max) == (0.05, 30, 8, 35.0, 1500.0, 14000.0)
    assert (m.k1, m.k2, m.gamma) == (0.15, 0.1, 0.98)
    assert m.Q == [2900.0, 2000.0, 1000.0, 7500.0] and m.R == [1.0, 1.0, 0.01, 0.01]


def test_static_axle_loads_sum_to_weight():
    v = load_config().vehicle
    assert v.Fz_f + v.Fz_r == pytest.approx(v.m * v.g)
    assert v.Fz_f * v.a == pytest.approx(v.Fz_r * v.b)  # moment balance about the CG


def test_resolved_toml_round_trips(tmp_path):
    cfg = load_config(None, ["vehicle.mu=0.8", "mpc.Np=40", "mpc.compensation=none", "plant.tire_relaxation=true"])
    p = tmp_path / "c.toml"
    p.write_text(config_to_toml(cfg))
    assert load_config(p) == cfg


@pytest.mark.parametrize("override, key", [
    ("vehicle.m=0", "vehicle.m"), ("vehicle.mu=-1", "vehicle.mu"), ("mpc.Nc=40", "mpc.Nc"),
    ("mpc.Q=[1, 2]", "mpc.Q"), ("mpc.Np=2.5", "mpc.Np"), ("tire.C=abc", "tire.C"),
    ("mpc.compensation=full", "mpc.compensation"), ("vehicle.wheels=4", "vehicle.wheels"),
])
def test_bad_values_name_the_key(override, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_config(None, [override])


def test_resolved_config_repeats_the_run_exactly(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["run", "circle30", "--duration", "2", "--no-plots", "--out", str(a), "--set", "vehicle.mu=0.9"]) == 0
    assert main(["run", "circle30", "--duration", "2", "--no-plots", "--out", str(b), "--config", str(a / "config.toml")]) == 0
    ca, cb = read_timeseries(a / "timeseries.csv"), read_timeseries(b / "timeseries.csv")
    assert ca.keys() == cb.keys()
    for k in ca:
        assert (ca[k] == cb[k]).all(), k
