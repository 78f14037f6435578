"""Trial 3, item 9: the sweep's Python API refuses bad grids and spreads with one line in library words (no CLI
flag names), before anything runs or is written."""

from __future__ import annotations

import numpy as np
import pytest

from driftlab import load_config
from driftlab.errors import DriftlabInputError
from driftlab.sweep import Sweep, run_sweep


@pytest.fixture(scope="module")
def base():
    return load_config(None, ["scenario.duration=0.5"])


def _one_line(make) -> str:
    with pytest.raises(DriftlabInputError) as got:
        make()
    msg = str(got.value)
    assert "\n" not in msg and "--" not in msg, msg  # library words: no --vary, --spread, --samples
    return msg


@pytest.mark.parametrize(("axes", "needle"), (
    ({"vehicle.mu": []}, "grid axis vehicle.mu has no values"),
    ({"vehicle.mu": ["0.8"]}, "grid axis vehicle.mu: value '0.8' is not a finite number"),
    ({"vehicle.mu": [0.8, float("nan")]}, "value nan is not a finite number"),
    ({"vehicle.mu": 0.8}, "grid axis vehicle.mu: expected a list of values, got 0.8"),
    ({"vehicle.mu": "0.8"}, "expected a list of values"),
    ({"vehicle.mass": [1500.0]}, "grid axis vehicle.mass: unknown key vehicle.mass; known keys: m, "),
    ({"controller.kind": ["paper"]}, "controller.kind is not a number and cannot be swept"),
    ({"mu": [0.8]}, "expected a key section.key"),
    ({}, "a grid sweep needs at least one axis"),
    ([("vehicle.mu", [0.7]), ("vehicle.mu", [0.8])], "grid axis vehicle.mu given more than once"),
    ([("vehicle.mu",)], "grid axes must be"),
))
def test_a_bad_grid_is_refused_when_it_is_built(base, axes, needle):
    assert needle in _one_line(lambda: Sweep.grid(base, axes))


def test_grid_values_become_numbers_of_the_key_s_type(base):
    g = Sweep.grid(base, {"vehicle.mu": np.array([0.7, 1.0]), "mpc.Np": [10, 20.0]})
    assert g.axes == (("vehicle.mu", (0.7, 1.0)), ("mpc.Np", (10, 20)))
    assert all(type(v) is float for v in g.axes[0][1]) and all(type(v) is int for v in g.axes[1][1])
    assert "is not a whole number" in _one_line(lambda: Sweep.grid(base, {"mpc.Np": [10.5]}))


@pytest.mark.parametrize(("spreads", "needle"), (
    ([("vehicle.mu", 1.0, 0.7, float)], "spread vehicle.mu: low 1 is above high 0.7"),
    ([("vehicle.mu", 0.7)], "expected (section.key, low, high) or (section.key, low, high, type)"),
    ([("vehicle.mu", 0.6, 0.8, 0.9, 1.0)], "expected (section.key, low, high)"),
    (["vehicle.mu"], "expected (section.key, low, high)"),
    ([("vehicle.mu", "0.7", 1.0)], "spread vehicle.mu: low '0.7' is not a finite number"),
    ([("vehicle.mu", 0.7, float("inf"))], "high inf is not a finite number"),
    ([("vehicle.mu", 0.7, 1.0, str)], "type must be float or int"),
    ([("vehicle.mass", 1.0, 2.0)], "spread vehicle.mass: unknown key vehicle.mass"),
    ([("measurement.seed", 1, 2)], "spread measurement.seed: the noise seed of each draw comes from the sweep's seed"),
))
def test_a_bad_spread_is_refused_when_the_draws_are_built(base, spreads, needle):
    assert needle in _one_line(lambda: Sweep.draws(base, 2, 1, spreads))


def test_samples_and_seed_are_whole_numbers_in_range(base):
    for samples in (0, -3, 2.5, True):
        assert "samples must be a whole number from 1 to" in _one_line(lambda: Sweep.draws(base, samples, 1))
    for seed in (-1, 1.5):
        assert "seed must be a whole number >= 0" in _one_line(lambda: Sweep.draws(base, 2, seed))
    d = Sweep.draws(base, 3, 5, [("vehicle.mu", 0.7, 1.0)])  # (key, low, high): the key's type
    assert d.spreads == (("vehicle.mu", 0.7, 1.0, float),)
    assert all(0.7 <= r["vehicle.mu"] <= 1.0 for r in d.runs())


def test_an_invalid_point_is_named_in_library_words_and_nothing_is_written(base, tmp_path):
    out = tmp_path / "sw"
    msg = _one_line(lambda: run_sweep(Sweep.grid(base, {"vehicle.mu": [0.8, -1.0]}), out))
    assert msg.startswith("grid point 1 (vehicle.mu=-1) is not a valid config: vehicle.mu = -1.0 is not allowed")
    msg = _one_line(lambda: run_sweep(Sweep.draws(base, 2, 1, [("vehicle.mu", -1.0, 0.6)]), out))
    assert msg.startswith("spread vehicle.mu from -1 to 0.6: its low end -1 is not a valid config")
    assert not out.exists()


def test_a_sweep_with_no_runs_writes_nothing(base, tmp_path):
    out = tmp_path / "empty"
    hand_built = Sweep(base, "grid", axes=(("vehicle.mu", ()),))
    assert _one_line(lambda: run_sweep(hand_built, out)) == "the sweep has no runs: nothing is run or written"
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_the_cli_adds_its_flag_to_a_parse_error(capsys):
    from driftlab.cli import main

    assert main(["sweep", "circle30", "--vary", "vehicle.mu=0.6:1:x"]) == 2
    err = capsys.readouterr().err
    assert err == "driftlab: error: --vary 'vehicle.mu=0.6:1:x': count 'x' is not a whole number\n"


def test_a_whole_number_key_has_one_check_in_the_api_and_the_cli(base, capsys):
    """trial 3: --vary mpc.Np=10.5:20:2 ran 10 and 20 while Sweep.grid refused 10.5; 10:11:3 ran 10 twice; a spread
    mpc.Np=10.5:20 was taken by both."""
    from driftlab.cli import main

    twice = _one_line(lambda: Sweep.grid(base, {"mpc.Np": [10, 10]}))
    assert "grid axis mpc.Np: value 10 comes more than once" in twice
    assert "spread mpc.Np: low 10.5 is not a whole number" in _one_line(
        lambda: Sweep.draws(base, 2, 1, [("mpc.Np", 10.5, 20)]))
    draws = Sweep.draws(base, 50, 1, [("mpc.Np", 10, 12)]).runs()  # drawn uniformly, rounded to the nearest
    assert {r["mpc.Np"] for r in draws} == {10, 11, 12} and all(type(r["mpc.Np"]) is int for r in draws)
    for argv, line in (
            (["--vary", "mpc.Np=10.5:20:2"], "--vary 'mpc.Np=10.5:20:2': start 10.5 is not a whole number"),
            (["--vary", "mpc.Np=10:20.5:2"], "--vary 'mpc.Np=10:20.5:2': stop 20.5 is not a whole number"),
            (["--vary", "mpc.Np=10:11:3"], "--vary mpc.Np: value 10 comes more than once, the same run twice"),
            (["--samples", "2", "--seed", "1", "--spread", "mpc.Np=10.5:20"],
             "--spread mpc.Np: low 10.5 is not a whole number")):
        assert main(["sweep", "circle30", "--out", "unused", *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"driftlab: error: {line}") and err.count("\n") == 1, err


def test_sides_are_truth_belief_or_setting(base):
    """trial 3: sweep.json marked mpc.Np "truth" and controller.beta_ref "belief" (decided by the prefix)."""
    sideslip = load_config(None, ['controller.kind="sideslip-mpc"', "scenario.duration=0.5"])
    axes = {"vehicle.mu": [0.8], "plant.dt": [0.001], "tire.B_f": [-11.0], "controller.vehicle.mu": [0.9],
            "controller.tire.C_r": [1.6], "mpc.Np": [20], "controller.beta_ref": [-25.0], "path.radius": [30.0]}
    assert Sweep.grid(sideslip, axes).definition()["sides"] == {
        "vehicle.mu": "truth", "plant.dt": "truth", "tire.B_f": "truth", "controller.vehicle.mu": "belief",
        "controller.tire.C_r": "belief", "mpc.Np": "setting", "controller.beta_ref": "setting",
        "path.radius": "setting"}
