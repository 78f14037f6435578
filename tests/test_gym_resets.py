"""Resets of the gym envs against Gymnasium's own SyncVectorEnv: the autoreset step's infos (the randomized truth
with its masks), the reset options each env knows, and the ControllerPolicy call."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import driftlab.gym as dgym
from driftlab.errors import DriftlabInputError
from driftlab.gym_vector import DriftVectorEnv

RANDOM = {"randomize": {"mu": (0.6, 1.0), "m": (1400.0, 1800.0)}, "episode_seconds": 0.4}  # 8 steps an episode


def _drawn_part(info: dict) -> dict:
    return {k: v for k, v in info.items() if k.startswith(("drawn_", "_drawn_"))}


def test_autoreset_infos_carry_the_drawn_truth_and_masks_as_sync_vector_env_gives_them():
    """Every autoreset (next-step) step's infos: the same drawn_<key> keys as SyncVectorEnv's, the same masks (True for
    the envs reset in that step), the same values under the mask; no drawn_<key> on a step that resets none."""
    n = 4
    venv = DriftVectorEnv(num_envs=n, **RANDOM)
    sync = SyncVectorEnv([lambda: dgym.DriftEnv(**RANDOM) for _ in range(n)])
    assert venv.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    venv.reset(seed=3)
    sync.reset(seed=3)
    rng = np.random.default_rng(5)
    autoresets = 0
    for _ in range(60):
        a = np.clip(rng.normal(0.0, 0.4, (n, 4)), -1.0, 1.0)  # some episodes lost, the rest truncated after 8 steps
        o, r, t, u, info = venv.step(a)
        o1, r1, t1, u1, info1 = sync.step(a)
        assert np.allclose(o, o1, rtol=0.0, atol=1e-9) and np.array_equal(t | u, t1 | u1)
        assert np.array_equal(info["status"], info1["status"].astype(str))
        ours, theirs = _drawn_part(info), _drawn_part(info1)
        assert set(ours) == set(theirs)
        for key in RANDOM["randomize"]:
            if f"drawn_{key}" not in theirs:
                continue
            mask = theirs[f"_drawn_{key}"]
            assert np.array_equal(ours[f"_drawn_{key}"], mask)
            assert np.array_equal(ours[f"drawn_{key}"][mask], theirs[f"drawn_{key}"][mask])
        autoresets += int(theirs.get("_drawn_mu", np.zeros(n, bool)).sum())
    assert autoresets >= 20  # 60 steps of 8-step (or shorter) episodes on 4 envs


def test_reset_mask_must_be_num_envs_booleans():
    venv = DriftVectorEnv(num_envs=4)
    venv.reset(seed=0)
    for bad, words in ((np.ones(3, bool), r"4 booleans .*shape \(3,\)"), (np.ones(5, bool), r"shape \(5,\)"),
                       (np.array([1, 0, 0, 0]), "dtype int"), (np.ones((4, 1), bool), r"shape \(4, 1\)"),
                       (np.zeros(4, bool), "selects no env")):
        with pytest.raises(DriftlabInputError, match=words):
            venv.reset(options={"reset_mask": bad})
    with pytest.raises(DriftlabInputError, match="3 seeds for 4 envs"):
        venv.reset(seed=[0, 1, 2])
    mask = np.array([False, True, False, False])
    obs, info = venv.reset(options={"reset_mask": mask})
    assert np.array_equal(info["_status"], mask)


def test_unknown_reset_options_are_refused_by_both_envs():
    venv = DriftVectorEnv(num_envs=2)
    with pytest.raises(DriftlabInputError, match="unknown option 'mask'; known: reset_mask"):
        venv.reset(options={"mask": np.ones(2, bool)})
    env = dgym.DriftEnv()
    with pytest.raises(DriftlabInputError, match="unknown option 'foo'; known: none"):
        env.reset(options={"foo": 1})
    env.reset(options={})  # what SyncVectorEnv passes on once it took reset_mask out; gymnasium's check_env too
    sync = SyncVectorEnv([lambda: dgym.DriftEnv() for _ in range(2)])
    sync.reset(seed=0)
    sync.reset(options={"reset_mask": np.array([True, False])})


def test_controller_policy_is_called_with_obs_and_info():
    """policy(obs, info) is the call (the observation holds no position: the controller reads info['measurement']);
    policy(obs) alone is one line saying so."""
    env = dgym.DriftEnv(episode_seconds=0.2)
    policy = dgym.ControllerPolicy(env)
    obs, info = env.reset(seed=0)
    a = policy(obs, info)
    assert a.shape == (4,) and np.all(np.abs(a) <= 1.0)
    with pytest.raises(DriftlabInputError, match=r"policy\(obs, info\).*measurement"):
        policy(obs)
    with pytest.raises(DriftlabInputError, match=r"policy\(obs, info\).*measurement"):
        policy(obs, {"status": "ok"})


def test_the_controller_policy_block_of_gym_md_runs_as_written():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "gym.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    block = next(b for b in blocks if "ControllerPolicy(env)" in b)
    scope: dict = {}
    exec(compile(block, "docs/gym.md", "exec"), scope)
    assert scope["done"] and scope["info"]["status"] == "ok"  # 2 s of the paper's MPC: truncated, the car held


def test_every_python_block_of_gym_md_runs_on_its_own():
    """Trial 3: the vector-env block had no imports and ran only after the first block. Each block runs standalone,
    in a fresh scope."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "gym.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    assert len(blocks) >= 3 and any("make_vec" in b for b in blocks)
    for block in blocks:
        exec(compile(block, "docs/gym.md", "exec"), {})
