"""Train a PPO drifting policy on the vector env, save it as a numpy .npz, run it as the ``policy`` controller.

    pip install -e '.[rl]'                      # stable-baselines3 (and torch: a large download)
    python examples/train_policy.py --minutes 30 --envs 64 --out runs/ppo
    driftlab run circle30 --controller policy --set controller.file=runs/ppo/policy.npz

Not in the paper (which has no learning). PPO (Stable-Baselines3, its MlpPolicy: two tanh layers of
64) on ``driftlab/Drift-circle30-v0`` batched by :class:`driftlab.gym_vector.DriftVectorEnv`
(``--envs`` cars, default config: nominal plant, forces actions, the env's default reward). Training
stops at ``--timesteps`` env steps or after ``--minutes`` of wall time, whichever comes first.
Written to ``--out``: ``policy.npz`` (the actor's mean network, with the observation normalization
folded in: numpy only, :mod:`driftlab.control.policy`), ``learning_curve.json`` (per rollout: mean
return, length and end statuses of the episodes that ended in it, in the env's own reward, env
steps, wall seconds; the load average at start and end) and ``learning_curve.png``. The policy's
action is the Gaussian's mean (deterministic), clipped to [-1, 1] as the env clips it.

Learning choices of this trainer (the env's reward, observation and action stay the env's):

- ``--normalize`` (default ``obs+reward``): SB3's VecNormalize running mean/std of the observation
  (exported into the .npz as ``obs_mean``/``obs_std``, never clipped) and of the discounted return
  (training only; the curve is in the env's reward). ``none`` feeds the raw observation.
- ``--log-std-init`` (default -0.5: std 0.61 of an action in [-1, 1]; SB3's default 0 gives std 1,
  whose clipped random forces lose the car within ~3 s).
- ``--randomize KEY=LOW:HIGH`` (repeatable; default none): domain randomization, the true [vehicle] KEY (mu, m,
  Iz, a, b, r) drawn uniformly in [LOW, HIGH] at each episode (DriftEnv's ``randomize``; the belief stays
  nominal). ``policy.npz`` records the ranges as ``trained_ranges``, and the ``policy`` kind accepts a car whose
  truth lies inside them.
- ``--torch-threads`` / ``--numba-threads`` (default 1 each): the env and the network run one after
  the other, never together; on the shared 2-core machine 2 numba threads gave 2.8k env steps/s
  against 24.7k with 1 (64 envs, load 4.6), and torch's 64-env forward pass took 12x longer on 2
  threads than on 1.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from driftlab.errors import DriftlabInputError, MissingExtraError


def _missing_extra(msg: str):
    """A missing extra: one line, no traceback, exit 2 (as driftlab's and examples/fmu_cosim.py's)."""
    print(f"{Path(__file__).name}: error: {msg}", file=sys.stderr)
    sys.exit(2)


try:
    import driftlab.gym  # noqa: F401 - registers the ids
except MissingExtraError as exc:
    _missing_extra(str(exc))
from driftlab.control.policy import save_policy  # noqa: E402
from driftlab.gym_vector import DriftVectorEnv  # noqa: E402

try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv, VecNormalize
except ModuleNotFoundError as exc:
    _missing_extra(f"needs the [rl] extra: pip install 'driftlab[rl]' ({exc.name} missing)")

NORM_EPS = 1e-2
"""VecNormalize's epsilon (std = sqrt(var + eps)): 0.1 floor for an entry that never varies on circle30 (kappa)."""


class SB3VecEnv(VecEnv):
    """Stable-Baselines3's VecEnv over a :class:`DriftVectorEnv`: SB3 resets an env in the step that ends it
    (``terminal_observation`` in its info), so an ended env is reset at once with the env's ``reset_mask``.
    Keeps the env's own return, length and end status of each ended episode in ``ended`` (the trainer's curve
    reads them there, before any reward normalization)."""

    def __init__(self, venv: DriftVectorEnv, seed: int = 0):
        self.venv, self._seed, self._actions = venv, seed, None  # first: SB3's __init__ asks it for render_mode
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._ret, self._len = np.zeros(venv.num_envs), np.zeros(venv.num_envs, dtype=int)
        self.ended: list[tuple[float, int, str]] = []

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed)
        self._ret[:], self._len[:] = 0.0, 0
        return obs

    def step_async(self, actions):
        self._actions = np.clip(actions, -1.0, 1.0)

    def step_wait(self):
        obs, reward, term, trunc, info = self.venv.step(self._actions)
        self._ret += reward
        self._len += 1
        done = term | trunc
        infos = [{"TimeLimit.truncated": bool(trunc[i] and not term[i])} for i in range(self.num_envs)]
        if done.any():
            for i in np.flatnonzero(done):
                infos[i]["terminal_observation"] = obs[i].copy()
                self.ended.append((float(self._ret[i]), int(self._len[i]), str(info["status"][i])))
            self._ret[done], self._len[done] = 0.0, 0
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
    """Per rollout, the mean return and length and the end statuses of the episodes that ended in it; stops the
    training once ``budget_s`` of wall time has passed."""

    def __init__(self, adapter: SB3VecEnv, budget_s: float):
        super().__init__()
        self.adapter, self.budget_s, self.rows = adapter, budget_s, []
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        return time.perf_counter() - self.t0 < self.budget_s

    def _on_rollout_end(self) -> None:
        ended, self.adapter.ended = self.adapter.ended, []
        if ended:
            ret, length, _ = zip(*ended)
            self.rows.append({"env_steps": int(self.num_timesteps), "mean_return": float(np.mean(ret)),
                              "max_return": float(np.max(ret)), "mean_length": float(np.mean(length)),
                              "episodes": len(ended), "status": dict(Counter(s for *_, s in ended)),
                              "wall_s": time.perf_counter() - self.t0})


def export_layers(model) -> list[tuple[np.ndarray, np.ndarray]]:
    """The actor's layers (the shared-free MlpPolicy: policy_net's Linear layers, then action_net) as (W, b)."""
    linears = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    linears.append(model.policy.action_net)
    return [(m.weight.detach().cpu().numpy().astype(float), m.bias.detach().cpu().numpy().astype(float)) for m in linears]


def plot_curve(rows: list[dict], file: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    steps = [r["env_steps"] / 1e6 for r in rows]
    ax.plot(steps, [r["mean_return"] for r in rows], label="mean return")
    ax.set_xlabel("env steps (millions)")
    ax.set_ylabel("mean episode return")
    ax2 = ax.twinx()
    ax2.plot(steps, [r["mean_length"] * 0.05 for r in rows], color="tab:orange", alpha=0.6, label="mean length")
    ax2.set_ylabel("mean episode length (s)", color="tab:orange")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(file, dpi=110)
    plt.close(fig)


def parse(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=50_000_000, help="env steps at most (default 5e7)")
    ap.add_argument("--minutes", type=float, default=30.0, help="wall-time budget of the training (default 30)")
    ap.add_argument("--envs", type=int, default=64, help="cars in the vector env")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--normalize", choices=("none", "obs", "obs+reward"), default="obs+reward")
    ap.add_argument("--log-std-init", type=float, default=-0.5, help="initial log std of the Gaussian policy")
    ap.add_argument("--randomize", action="append", default=[], metavar="KEY=LOW:HIGH",
                    help="draw the true [vehicle] KEY uniformly in [LOW, HIGH] per episode (repeatable)")
    ap.add_argument("--torch-threads", type=int, default=1)
    ap.add_argument("--numba-threads", type=int, default=1)
    ap.add_argument("--out", default="runs/ppo", help="folder for policy.npz and the learning curve")
    args = ap.parse_args(argv)
    try:
        args.randomize = {k: tuple(float(x) for x in span.split(":", 1))
                          for k, span in (item.split("=", 1) for item in args.randomize)}
    except ValueError:
        ap.exit(2, f"train_policy.py: --randomize {' '.join(args.randomize)!r}: expected KEY=LOW:HIGH, e.g. mu=0.6:1.0\n")
    return args


def main(argv=None) -> int:
    args = parse(argv)
    import numba

    torch.set_num_threads(args.torch_threads)
    numba.set_num_threads(args.numba_threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        venv = DriftVectorEnv(num_envs=args.envs, path="circle30", num_threads=args.numba_threads,
                              randomize=args.randomize)
    except DriftlabInputError as exc:  # a --randomize key or range the env refuses: its one line
        print(f"train_policy.py: {exc}", file=sys.stderr)
        return 2
    adapter = SB3VecEnv(venv, args.seed)
    env = adapter
    if args.normalize != "none":
        env = VecNormalize(adapter, norm_obs=True, norm_reward=args.normalize == "obs+reward", clip_obs=1e9,
                           gamma=0.99, epsilon=NORM_EPS)
    model = PPO("MlpPolicy", env, n_steps=128, batch_size=2048, n_epochs=5, gamma=0.99, seed=args.seed,
                policy_kwargs={"log_std_init": args.log_std_init}, device="cpu", verbose=0)
    curve = Curve(adapter, args.minutes * 60.0)
    load0, t0 = os.getloadavg(), time.perf_counter()
    model.learn(args.timesteps, callback=curve)
    wall, steps = time.perf_counter() - t0, int(model.num_timesteps)
    mean = std = None
    if isinstance(env, VecNormalize):
        mean, std = env.obs_rms.mean, np.sqrt(env.obs_rms.var + NORM_EPS)
    policy = save_policy(out / "policy.npz", export_layers(model), venv.template, activation="tanh", output="none",
                         obs_mean=mean, obs_std=std)
    summary = {"env_steps": steps, "envs": args.envs, "wall_s": wall, "env_steps_per_s": steps / wall,
               "minutes": args.minutes, "randomize": args.randomize, "normalize": args.normalize, "log_std_init": args.log_std_init,
               "torch_threads": args.torch_threads, "numba_threads": args.numba_threads, "seed": args.seed,
               "loadavg_start": load0, "loadavg_end": os.getloadavg(), "cpus": os.cpu_count(), "rows": curve.rows}
    (out / "learning_curve.json").write_text(json.dumps(summary, indent=1) + "\n")
    if curve.rows:
        plot_curve(curve.rows, out / "learning_curve.png",
                   f"PPO on Drift-circle30-v0, {args.envs} envs, {steps / 1e6:.1f}M steps in {wall / 60:.1f} min")
    print(f"{steps} env steps in {wall:.0f} s ({steps / wall:.0f}/s) -> {policy}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
