"""The ``policy`` controller kind: a saved MLP drives the closed loop exactly as it drives the gym env."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("gymnasium")

import driftlab.gym as dgym  # noqa: E402
from driftlab.cli.common import EXIT_NOT_HELD  # noqa: E402
from driftlab.config import load_config  # noqa: E402
from driftlab.control.policy import MLP, save_policy  # noqa: E402
from driftlab.errors import ConfigError  # noqa: E402
from driftlab.sim import build_loop  # noqa: E402


def tiny_policy(env, tmp_path, seed=0, bias=(0.0, 0.35, 0.0, -0.35)):
    """A 2-layer tanh MLP with small random weights: it steers and drives, it does not stay on the path."""
    rng = np.random.default_rng(seed)
    n = env.observation_space.shape[0]
    layers = [(rng.normal(0.0, 0.1, (8, n)), rng.normal(0.0, 0.1, 8)), (rng.normal(0.0, 0.1, (4, 8)), np.array(bias))]
    return save_policy(tmp_path / "tiny.npz", layers, env)


@pytest.mark.parametrize("mode,plant", [("forces", "nominal"), ("actuators", "double-track")])
def test_the_policy_drives_the_loop_as_it_drives_the_env(tmp_path, mode, plant):
    env = dgym.DriftEnv(action_mode=mode, plant=plant)
    file = tiny_policy(env, tmp_path)
    mlp = MLP(file)
    obs, _ = env.reset(seed=0)
    env_rows = []
    for _ in range(40):
        obs, _, term, trunc, info = env.step(mlp(obs))
        env_rows.append([info[k] for k in ("x", "y", "beta", "omega", "v", "delta_f", "torque_r")])
        if term or trunc:
            break
    cfg = load_config(None, [f'controller.kind="policy"', f'controller.file="{file}"', f'plant.kind="{plant}"'])
    loop = build_loop(cfg)
    loop.reset()
    loop_rows = []
    for _ in range(len(env_rows)):
        row = loop.step()
        loop_rows.append([row[k] for k in ("x", "y", "beta", "omega", "v", "delta_f", "torque_r")])
    assert np.array_equal(np.array(env_rows), np.array(loop_rows))


def test_a_constant_policy_commands_its_action_times_the_scale(tmp_path):
    env = dgym.DriftEnv(action_mode="actuators")
    c = np.array((0.5, -0.25, 0.75, -1.0))
    n = env.observation_space.shape[0]
    file = save_policy(tmp_path / "const.npz", [(np.zeros((4, n)), c)], env, output="none")
    cfg = load_config(None, ['controller.kind="policy"', f'controller.file="{file}"'])
    loop = build_loop(cfg)
    loop.reset()
    out = loop.controller.step(loop.plant.measure())
    cmd, diag = out.command, out.diagnostics
    assert out.forces is None  # actuator actions ask for no body forces
    b = cfg.controller.vehicle
    dm = math.radians(cfg.mpc.delta_max)
    assert (cmd.delta_f, cmd.delta_r) == (0.5 * dm, -0.25 * dm)
    assert cmd.torque_f == pytest.approx(0.75 * b.mu * b.Fz_f * b.r, rel=1e-15)
    assert cmd.torque_r == pytest.approx(-1.0 * b.mu * b.Fz_r * b.r, rel=1e-15)
    assert [diag[f"policy_a{i}"] for i in range(4)] == c.tolist()
    big = save_policy(tmp_path / "big.npz", [(np.zeros((4, n)), 3.0 * c)], env)  # clipped to the action space
    assert np.array_equal(MLP(big)(np.zeros(n)), np.clip(3.0 * c, -1.0, 1.0))


def test_bad_policy_files_are_one_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="controller.file must name"):
        build_loop(load_config(None, ['controller.kind="policy"']))
    (tmp_path / "junk.npz").write_text("no")
    with pytest.raises(ConfigError, match="not a readable .npz"):
        MLP(tmp_path / "junk.npz")
    np.savez(tmp_path / "half.npz", W0=np.zeros((4, 3)))
    with pytest.raises(ConfigError, match="a policy needs"):
        MLP(tmp_path / "half.npz")


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_driftlab_run_with_a_policy_writes_a_run_folder(tmp_path):
    file = tiny_policy(dgym.DriftEnv(), tmp_path)
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "driftlab", "run", "circle30", "--controller", "policy", "--set",
                        f"controller.file={file}", "--duration", "2", "--no-plots", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode in (0, EXIT_NOT_HELD), r.stderr  # a random tiny policy may lose the car: still a run folder
    m = json.loads((out / "metrics.json").read_text())
    assert m["controller"] == "policy" and (out / "timeseries.csv").is_file()
    bad = subprocess.run([sys.executable, "-m", "driftlab", "run", "circle30", "--controller", "policy", "--set",
                          f"controller.file={tmp_path / 'none.npz'}", "--duration", "1", "--out", str(tmp_path / "r2")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "controller.file" in bad.stderr


def test_observation_normalization_is_the_affine_map_folded_into_the_first_layer(tmp_path):
    # W ((x - m) / s) + b == (W / s) x + (b - W (m / s)): the trainer's obs_mean/obs_std against the folded network
    env = dgym.DriftEnv()
    n = env.observation_space.shape[0]
    rng = np.random.default_rng(3)
    W0, b0, W1, b1 = rng.normal(size=(8, n)), rng.normal(size=8), rng.normal(size=(4, 8)), rng.normal(size=4)
    mean, std = rng.normal(size=n), rng.uniform(0.1, 3.0, n)
    normed = MLP(save_policy(tmp_path / "n.npz", [(W0, b0), (W1, b1)], env, obs_mean=mean, obs_std=std))
    folded = MLP(save_policy(tmp_path / "f.npz", [(W0 / std, b0 - W0 @ (mean / std)), (W1, b1)], env))
    for _ in range(5):
        x = rng.uniform(env.observation_space.low.clip(-5), env.observation_space.high.clip(max=5))
        np.testing.assert_allclose(normed(x), folded(x), rtol=1e-12, atol=1e-12)


def test_the_trained_policy_in_the_repo_fits_the_env_it_was_trained_on():
    # examples/policies/ppo_circle30.npz (examples/train_policy.py): trained on Drift-circle30-v0's defaults
    from pathlib import Path

    mlp = MLP(Path(__file__).resolve().parents[1] / "examples" / "policies" / "ppo_circle30.npz")
    env = dgym.DriftEnv(path="circle30")
    assert mlp.action_mode == env.action_mode and mlp.preview == tuple(env.preview)
    assert np.array_equal(mlp.obs_low, env.observation_space.low) and np.array_equal(mlp.obs_high, env.observation_space.high)
    assert np.all(mlp.obs_std > 0) and np.all(np.isfinite(mlp.obs_mean))


# ---------------------------------------------------------------- a policy trained on randomized cars

RANGES = {"mu": (0.6, 1.0), "m": (1500.0, 1700.0)}


@pytest.fixture(scope="module")
def randomized(tmp_path_factory):
    env = dgym.DriftEnv(randomize=RANGES)
    n = env.observation_space.shape[0]
    return env, save_policy(tmp_path_factory.mktemp("r") / "randomized.npz", [(np.zeros((4, n)), np.zeros(4))], env)


def _policy_loop(file, *sets):
    return build_loop(load_config(None, ['controller.kind="policy"', f'controller.file="{file}"', *sets]))


NOMINAL_BELIEF = ("controller.vehicle.mu=1.0", "controller.vehicle.m=1600.0")
"""The belief the randomized training kept (randomize draws the truth only): a key not given follows the truth."""


def test_the_file_records_the_ranges_the_env_draws_its_cars_from(randomized):
    env, file = randomized
    recorded = MLP(file).trained_ranges
    assert recorded == {"vehicle": {k: list(v) for k, v in RANGES.items()}, "tire": {}}
    for seed in range(20):  # what training saw: every drawn truth inside the recorded ranges
        _, info = env.reset(seed=seed)
        for key, (lo, hi) in recorded["vehicle"].items():
            assert lo <= info[f"drawn_{key}"] <= hi


@pytest.mark.parametrize("key", sorted(RANGES))
@pytest.mark.parametrize("end", [0, 1])
def test_a_truth_at_a_range_edge_runs_and_just_outside_is_refused(randomized, capsys, key, end):
    _, file = randomized
    edge = RANGES[key][end]
    _policy_loop(file, f"vehicle.{key}={edge!r}", *NOMINAL_BELIEF)
    assert capsys.readouterr().err == ""  # accepted without a warning
    outside = float(np.nextafter(edge, -np.inf if end == 0 else np.inf))
    with pytest.raises(ConfigError) as e:
        _policy_loop(file, f"vehicle.{key}={outside!r}", *NOMINAL_BELIEF)
    line = str(e.value)
    assert "\n" not in line
    assert f"vehicle.{key} = {outside!r} is outside the range the policy was trained on, " \
           f"[{RANGES[key][0]!r}, {RANGES[key][1]!r}]" in line and "controller.other_car = true" in line


def test_keys_not_randomized_still_count_to_the_tolerance(randomized):
    _, file = randomized
    _policy_loop(file, "vehicle.Iz=1567.0", *NOMINAL_BELIEF)  # +1.97 %
    with pytest.raises(ConfigError, match=r"vehicle.Iz = 1575.0 but the policy was trained on 1536.7 \(tolerance 2%\)"):
        _policy_loop(file, "vehicle.Iz=1575.0", *NOMINAL_BELIEF)  # +2.49 %


def test_the_belief_is_checked_against_the_nominal_car_the_training_kept(randomized):
    _, file = randomized
    with pytest.raises(ConfigError) as e:  # the belief follows the truth's 0.8: the training's belief was 1.0
        _policy_loop(file, "vehicle.mu=0.8")
    assert str(e.value).startswith("controller.vehicle.mu = 0.8 but the policy was trained on 1.0")
    assert "drew the truth's mu from [0.6, 1.0]" in str(e.value)
    _policy_loop(file, "vehicle.mu=0.8", "controller.vehicle.mu=1.0")


def test_other_car_runs_a_truth_outside_the_ranges_with_a_warning(randomized, capsys):
    _, file = randomized
    _policy_loop(file, "vehicle.mu=0.5", "controller.other_car=true", *NOMINAL_BELIEF)
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "vehicle.mu = 0.5 is outside" in err and "accepted" in err


def test_a_file_without_ranges_checks_the_nominal_car_and_says_why(randomized, tmp_path):
    _, file = randomized
    with np.load(file) as z:
        old = {k: z[k] for k in z.files if k != "trained_ranges"}
    np.savez(tmp_path / "old.npz", **old)
    assert MLP(tmp_path / "old.npz").trained_ranges is None
    with pytest.raises(ConfigError, match="does not say whether its training randomized the car"):
        _policy_loop(tmp_path / "old.npz", "vehicle.mu=0.8", *NOMINAL_BELIEF)


@pytest.mark.parametrize("text", ["not json", '{"vehicle": {"mu": [1.0, 0.6]}}', '{"vehicle": {"drivetrain": [0, 1]}}',
                                  '{"wheels": {}}', '{"vehicle": {"mu": [0.6, NaN]}}'])
def test_bad_ranges_are_one_line(randomized, tmp_path, text):
    _, file = randomized
    with np.load(file) as z:
        d = {k: z[k] for k in z.files}
    d["trained_ranges"] = np.array(text)
    np.savez(tmp_path / "bad.npz", **d)
    with pytest.raises(ConfigError, match="trained_ranges is not the JSON of ranges") as e:
        MLP(tmp_path / "bad.npz")
    assert "\n" not in str(e.value)


def test_the_cli_refuses_a_truth_outside_the_ranges_with_one_line(randomized, tmp_path, capsys):
    from driftlab.cli import main

    _, file = randomized
    rc = main(["run", "circle30", "--controller", "policy", "--set", f"controller.file={file}", "--set", "vehicle.m=1750",
               "--set", "controller.vehicle.m=1600", "--duration", "1", "--no-plots", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "Traceback" not in err and not (tmp_path / "r").exists()
    assert "vehicle.m = 1750.0 is outside the range the policy was trained on, [1500.0, 1700.0]" in err
