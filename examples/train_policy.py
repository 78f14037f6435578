"""Train a PPO drifting policy on the vector env, save it as a numpy .npz, run it as the ``policy`` controller.

    pip install -e '.[rl]'                      # stable-baselines3 (and torch: a large download)
    python examples/train_policy.py --timesteps 2000000 --envs 64 --out runs/ppo
    driftlab run circle30 --controller policy --set controller.file=runs/ppo/policy.npz

Not in the paper (which has no learning). PPO (Stable-Baselines3, its MlpPolicy: two tanh layers of
64) on ``driftlab/Drift-circle30-v0`` batched by :class:`driftlab.gym_vector.DriftVectorEnv`
(``--envs`` cars, default config: nominal plant, forces actions, the env's default reward). Written to
``--out``: ``policy.npz`` (the actor's mean network: numpy only, :mod:`driftlab.control.policy`),
``learning_curve.json`` (mean episode return and length per rollout, env steps, wall seconds) and
``learning_curve.png``. The policy's action is the Gaussian's mean (deterministic), clipped to [-1, 1]
as the env clips it.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import driftlab.gym  # noqa: F401 - registers the ids
from driftlab.control.policy import save_policy
from driftlab.gym_vector import DriftVectorEnv

try:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv
except ModuleNotFoundError as exc:
    raise SystemExit(f"examples/train_policy.py needs the [rl] extra: pip install 'driftlab[rl]' ({exc.name} missing)")


class SB3VecEnv(VecEnv):
    """Stable-Baselines3's VecEnv over a :class:`DriftVectorEnv`: SB3 resets an env in the step that ends it
    (``terminal_observation`` in its info), so an ended env is reset at once with the env's ``reset_mask``."""

    def __init__(self, venv: DriftVectorEnv, seed: int = 0):
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.venv, self._seed, self._actions = venv, seed, None

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed)
        return obs

    def step_async(self, actions):
        self._actions = np.clip(actions, -1.0, 1.0)

    def step_wait(self):
        obs, reward, term, trunc, _ = self.venv.step(self._actions)
        done = term | trunc
        infos = [{"TimeLimit.truncated": bool(trunc[i] and not term[i])} for i in range(self.num_envs)]
        if done.any():
            for i in np.flatnonzero(done):
                infos[i]["terminal_observation"] = obs[i].copy()
            obs, _ = self.venv.reset(options={"reset_mask": done})
        return obs, reward.astype(np.float32), done, infos

    def close(self):
        self.venv.close()

    def get_attr(self, name, indices=None):
        return [getattr(self.venv, name)] * len(self._get_indices(indices))

    def set_attr(self, name, value, indices=None):
        setattr(self.venv, name, value)

    def env_method(self, name, *args, indices=None, **kwargs):
        return [getattr(self.venv, name)(*args, **kwargs)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._get_indices(indices))


class Curve(BaseCallback):
    """Mean return and length of the episodes that ended in each rollout."""

    def __init__(self):
        super().__init__()
        self.rows, self._ret, self._len, self._done = [], None, None, []
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        r, d = self.locals["rewards"], self.locals["dones"]
        if self._ret is None:
            self._ret, self._len = np.zeros(len(r)), np.zeros(len(r))
        self._ret += r
        self._len += 1
        for i in np.flatnonzero(d):
            self._done.append((self._ret[i], self._len[i]))
            self._ret[i] = self._len[i] = 0.0
        return True

    def _on_rollout_end(self) -> None:
        if self._done:
            ret, length = np.mean(self._done, axis=0)
            self.rows.append({"env_steps": int(self.num_timesteps), "mean_return": float(ret),
                              "mean_length": float(length), "episodes": len(self._done),
                              "wall_s": time.perf_counter() - self.t0})
            self._done = []


def export_layers(model) -> list[tuple[np.ndarray, np.ndarray]]:
    """The actor's layers (the shared-free MlpPolicy: policy_net's Linear layers, then action_net) as (W, b)."""
    import torch

    linears = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    linears.append(model.policy.action_net)
    return [(m.weight.detach().cpu().numpy().astype(float), m.bias.detach().cpu().numpy().astype(float)) for m in linears]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=2_000_000, help="env steps to train (default 2e6)")
    ap.add_argument("--envs", type=int, default=64, help="cars in the vector env")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="runs/ppo", help="folder for policy.npz and the learning curve")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    venv = DriftVectorEnv(num_envs=args.envs, path="circle30")
    model = PPO("MlpPolicy", SB3VecEnv(venv, args.seed), n_steps=128, batch_size=2048, n_epochs=5, gamma=0.99,
                seed=args.seed, device="cpu", verbose=0)
    curve = Curve()
    t0 = time.perf_counter()
    model.learn(args.timesteps, callback=curve)
    wall = time.perf_counter() - t0
    policy = save_policy(out / "policy.npz", export_layers(model), venv.template, activation="tanh", output="none")
    (out / "learning_curve.json").write_text(json.dumps({"timesteps": args.timesteps, "envs": args.envs,
                                                         "wall_s": wall, "rows": curve.rows}, indent=1) + "\n")
    if curve.rows:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot([r["env_steps"] for r in curve.rows], [r["mean_return"] for r in curve.rows])
        ax.set_xlabel("env steps")
        ax.set_ylabel("mean episode return")
        ax.set_title(f"PPO on Drift-circle30-v0, {args.envs} envs ({wall / 60:.1f} min)")
        fig.tight_layout()
        fig.savefig(out / "learning_curve.png", dpi=120)
    print(f"{args.timesteps} env steps in {wall:.0f} s -> {policy}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
