"""examples/train_policy.py's SB3 adapter against the single env (extra [rl]: skipped without stable-baselines3)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from script_modules import load_script

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "train_policy.py"
needs_rl = pytest.mark.skipif(importlib.util.find_spec("gymnasium") is None
                              or importlib.util.find_spec("stable_baselines3") is None,
                              reason="needs the [rl] extra (gymnasium, stable-baselines3)")


@pytest.mark.parametrize("blocked, says", ((("torch", "stable_baselines3"), "needs the [rl] extra: pip install "
                                                                           "'driftlab[rl]' (torch missing)"),
                                           (("gymnasium",), "driftlab.gym needs gymnasium")))
def test_a_missing_extra_is_one_line_and_exit_2(blocked, says):
    """trial 3: without stable-baselines3 the example exited 1 (SystemExit of a string); exit 2 as fmu_cosim.py's."""
    code = (f"import runpy, sys; sys.modules.update(dict.fromkeys({blocked!r})); sys.argv = [{str(EXAMPLE)!r}]; "
            f"runpy.run_path({str(EXAMPLE)!r}, run_name='__main__')")
    env = {**os.environ, "PYTHONPATH": str(EXAMPLE.parents[1] / "src")}
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert got.returncode == 2, got.stderr
    assert got.stderr.startswith("train_policy.py: error: ") and says in got.stderr and got.stderr.count("\n") == 1


def load_example():
    return load_script(EXAMPLE)


@needs_rl
def test_the_sb3_adapter_resets_in_the_ending_step_and_keeps_the_env_return():
    # three cars under constant actions that lose them at different steps, each against its own single DriftEnv
    import driftlab.gym as dgym
    from driftlab.gym_vector import DriftVectorEnv

    tp = load_example()
    actions = np.array([[0.2, 0.4, 0.9, -0.6], [0.0, 0.3, -0.2, 0.2], [-0.5, 0.8, 0.5, 0.5]])
    adapter = tp.SB3VecEnv(DriftVectorEnv(num_envs=3, path="circle30"), seed=5)
    singles = [dgym.DriftEnv(path="circle30") for _ in range(3)]
    obs = adapter.reset()
    ref = [env.reset(seed=5 + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_allclose(obs, np.array(ref), atol=1e-9)
    totals, lengths, ends = np.zeros(3), np.zeros(3, dtype=int), []
    for _ in range(400):
        adapter.step_async(actions)
        obs, reward, done, infos = adapter.step_wait()
        for i, env in enumerate(singles):
            o, r, term, trunc, info = env.step(actions[i])
            assert reward[i] == pytest.approx(r, abs=1e-6)  # SB3 takes float32 rewards
            totals[i] += r
            lengths[i] += 1
            assert done[i] == (term or trunc)
            if done[i]:
                np.testing.assert_allclose(infos[i]["terminal_observation"], o, atol=1e-9)
                assert infos[i]["TimeLimit.truncated"] == (trunc and not term)
                ends.append((totals[i], lengths[i], info["status"]))
                totals[i], lengths[i] = 0.0, 0
                o, _ = env.reset()
            np.testing.assert_allclose(obs[i], o, atol=1e-9)  # an ended env's next observation is its reset one
    assert len(ends) >= 3, "the constant actions should lose each car at least once"
    got = sorted(adapter.ended, key=lambda e: (e[1], e[0]))
    want = sorted(ends, key=lambda e: (e[1], e[0]))
    assert [(g[1], g[2]) for g in got] == [(int(w[1]), w[2]) for w in want]
    np.testing.assert_allclose([g[0] for g in got], [w[0] for w in want], rtol=1e-9)
