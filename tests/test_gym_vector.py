"""The vector env: each env of the batch is the single DriftEnv (same seed, same actions), Gymnasium's vector API."""

from __future__ import annotations

import re

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import batch_space

import driftlab.gym as dgym
from driftlab.gym_vector import DriftVectorEnv

NOISY = {"randomize": {"mu": (0.6, 1.0), "m": (1400.0, 1800.0)},
         "overrides": ["measurement.noise_position=0.1", "measurement.noise_beta=0.5729577951308232", "measurement.actuator_delay_steps=1"]}


def actions(rng, n):
    return np.clip(rng.normal(0.0, 0.2, (n, 4)) + (0.0, 0.2, 0.0, -0.2), -1.0, 1.0)


@pytest.mark.parametrize("plant", ["nominal", "double-track"])
def test_env0_of_256_is_the_single_env_over_100_steps(plant):
    venv = DriftVectorEnv(num_envs=256, plant=plant)
    env = dgym.DriftEnv(plant=plant)
    obs, _ = venv.reset(seed=7)
    obs1, _ = env.reset(seed=7)
    assert np.allclose(obs[0], obs1, rtol=0.0, atol=1e-9)
    rng = np.random.default_rng(0)
    done = False
    for _ in range(100):
        a = actions(rng, 256)
        obs, rew, term, trunc, _ = venv.step(a)
        if done:  # next-step autoreset: this step resets env 0
            obs1, r1, t1, u1 = *env.reset()[:1], 0.0, False, False
        else:
            obs1, r1, t1, u1, _ = env.step(a[0])
        done = t1 or u1
        assert np.allclose(obs[0], obs1, rtol=0.0, atol=1e-9) and abs(rew[0] - r1) <= 1e-9
        assert (term[0], trunc[0]) == (t1, u1)
    assert len({tuple(o) for o in obs}) > 200  # the cars went their own ways


@pytest.mark.parametrize("kwargs", [{}, NOISY, {"path": "figure8", "action_mode": "actuators", "plant": "double-track"},
                                    {"path": "track-sections"}, {"path": "spiral"},
                                    {"path": {"kind": "circle", "radius": 25.0, "direction": "cw"}}])
def test_matches_sync_vector_env_of_the_single_env_across_episode_ends(kwargs):
    kw = {**kwargs, "episode_seconds": 0.4}  # 8 steps: truncations, autoresets, new draws
    n = 3
    venv = DriftVectorEnv(num_envs=n, **kw)
    sync = SyncVectorEnv([lambda: dgym.DriftEnv(**kw) for _ in range(n)])
    assert sync.metadata["autoreset_mode"] == venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    o, info = venv.reset(seed=11)
    o1, info1 = sync.reset(seed=11)
    assert np.allclose(o, o1, rtol=0.0, atol=1e-9)
    for key in kw.get("randomize", {}):
        assert np.array_equal(info[f"drawn_{key}"], info1[f"drawn_{key}"])  # env i seeded with 11 + i
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(20):
        a = actions(rng, n)
        o, r, t, u, _ = venv.step(a)
        o1, r1, t1, u1, _ = sync.step(a)
        assert np.allclose(o, o1, rtol=0.0, atol=1e-9) and np.allclose(r, r1, rtol=0.0, atol=1e-9)
        assert np.array_equal(t, t1) and np.array_equal(u, u1)
        ends += int(np.sum(t | u))
    assert ends >= n  # every env ended at least once and was reset


def test_a_terminated_env_is_reset_on_the_next_step_with_zero_reward():
    venv = DriftVectorEnv(num_envs=2)
    obs0, _ = venv.reset(seed=0)
    a = np.zeros((2, 4))
    a[0] = (1.0, 1.0, -1.0, -1.0)  # env 0: full force one way, off the path soon
    for _ in range(200):
        obs, r, t, u, info = venv.step(a)
        if t[0]:
            break
    assert t[0] and info["status"][0] != "ok" and r[0] < 0  # the termination penalty
    obs, r, t, u, info = venv.step(a)
    assert r[0] == 0.0 and not t[0] and not u[0] and np.array_equal(obs[0], obs0[0])


def test_spaces_and_the_vector_api():
    venv = DriftVectorEnv(num_envs=4, path="spiral")
    single = dgym.DriftEnv(path="spiral")
    assert venv.single_observation_space == single.observation_space
    assert venv.observation_space == batch_space(single.observation_space, 4)
    assert venv.action_space == batch_space(single.action_space, 4)
    with pytest.raises(gymnasium.error.ResetNeeded):
        venv.step(np.zeros((4, 4)))
    obs, info = venv.reset(seed=1)
    assert obs.dtype == np.float64 and obs in venv.observation_space and isinstance(info, dict)
    for _ in range(5):
        obs, r, t, u, info = venv.step(venv.action_space.sample())
        assert obs in venv.observation_space and r.shape == t.shape == u.shape == (4,)
        assert t.dtype == u.dtype == np.bool_ and info["status"].shape == (4,)
    obs2, _ = venv.reset(seed=1, options={"reset_mask": np.array([True, False, False, False])})
    assert np.array_equal(obs2[1:], obs[1:])
    bad = np.zeros((4, 4))
    bad[2, 1] = 1.5
    with pytest.raises(dgym.InvalidDriftAction, match="env 2: action FXr"):
        venv.step(bad)


@pytest.mark.parametrize("env_id", dgym.env_ids())
def test_make_vec_takes_the_vector_entry_point_of_every_id(env_id):
    venv = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(venv.unwrapped, DriftVectorEnv)
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (2, venv.single_observation_space.shape[0])
    venv.close()


def test_a_road_whose_mu_varies_is_refused_by_name():
    with pytest.raises(dgym.DriftlabInputError, match=r"\[road\] whose mu varies"):
        DriftVectorEnv(num_envs=2, overrides=["road.mu=[1.0, 0.6]", "road.mu_from=[0.0, 50.0]"])


def test_bad_construction_is_refused_at_construction():
    """A randomize range outside [vehicle]'s (road mu below 0) and num_envs 0: refused when built, not at the first
    reset whose seed happens to draw there."""
    from driftlab.errors import DriftlabInputError
    from driftlab.gym_vector import DriftVectorEnv

    with pytest.raises(DriftlabInputError, match="randomize.mu.*must be > 0"):
        DriftVectorEnv(num_envs=2, randomize={"mu": (-1.0, 0.6)})
    with pytest.raises(DriftlabInputError, match="num_envs"):
        DriftVectorEnv(num_envs=0)


@pytest.mark.parametrize("actions, shape", [(np.zeros(8), "(8,)"), (np.full((4, 2), 0.1), "(4, 2)"),
                                            (np.zeros((3, 4)), "(3, 4)"), (np.zeros((2, 4, 1)), "(2, 4, 1)"),
                                            (np.zeros((1, 4)), "(1, 4)")])
def test_actions_of_another_shape_are_refused_with_the_shape_passed(actions, shape):
    """Trial 3: (8,) and (4, 2) were reshaped to (2, 4) and taken (entries reassigned to other envs); (3, 4) said
    'got shape (2, 6)'. Only (num_envs, 4) is taken, the refusal names the shape given; no env is stepped."""
    for venv in (DriftVectorEnv(num_envs=2),
                 gymnasium.make_vec("driftlab/Drift-v0", num_envs=2, vectorization_mode="vector_entry_point")):
        obs, _ = venv.reset(seed=0)
        with pytest.raises(dgym.InvalidDriftAction, match=rf"one row of 4 numbers \(FXf, FXr, FYf, FYr\) per env, "
                                                          rf"shape \(2, 4\); got shape {re.escape(shape)}$"):
            venv.step(actions)
        obs2, *_ = venv.step(np.zeros((2, 4)))  # the refused step left every env where it was
        assert not np.array_equal(obs2, obs) and venv.unwrapped._k.tolist() == [1, 1]


def test_the_single_env_takes_shape_4_only():
    env = dgym.DriftEnv()
    env.reset(seed=0)
    for bad, shape in ((np.zeros((4, 1)), r"\(4, 1\)"), (np.zeros((2, 2)), r"\(2, 2\)"), (np.zeros(3), r"\(3,\)")):
        with pytest.raises(dgym.InvalidDriftAction, match=rf"action must be 4 numbers .*; got shape {shape}$"):
            env.step(bad)
    env.step([0.0, 0.0, 0.0, 0.0])
