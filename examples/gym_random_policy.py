"""Random actions in driftlab's Gymnasium env: a few episodes, a plot of their returns (no RL library needed).

    pip install -e '.[gym]'
    python examples/gym_random_policy.py [--episodes 5] [--out gym_random_returns.png]

A random policy loses the car within seconds (the episode ends at a run limit): the baseline
any learned policy has to beat. See docs/gym.md for the spaces and the reward.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

from driftlab.errors import DriftlabInputError

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="driftlab/Drift-circle30-v0")
    ap.add_argument("--mode", choices=("forces", "actuators"), default="forces")
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="gym_random_returns.png")
    args = ap.parse_args()
    from driftlab.gym import rollout  # registers driftlab/Drift-*-v0; a clear error without the [gym] extra
    import gymnasium

    try:
        env = gymnasium.make(args.env, action_mode=args.mode)
    except gymnasium.error.Error as exc:  # an unknown id names the registered ones
        known = ", ".join(sorted(k for k in gymnasium.registry if k.startswith("driftlab/")))
        raise DriftlabInputError(f"--env {args.env}: {exc}; driftlab's: {known}") from None
    env.action_space.seed(args.seed)
    episodes = rollout(env, lambda obs, info: env.action_space.sample(), args.episodes, args.seed)
    for i, ep in enumerate(episodes):
        print(f"episode {i}: return {ep['return']:.2f} over {ep['seconds']:.2f} s, ended {ep['status']}")

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.bar(range(len(episodes)), [ep["return"] for ep in episodes], color="tab:gray")
    ax.set_xlabel("episode")
    ax.set_ylabel("return")
    ax.set_title(f"random policy on {args.env} ({args.mode})")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"-> {args.out}")


if __name__ == "__main__":
    try:
        main()
    except DriftlabInputError as exc:  # bad input or a missing extra: one line, no traceback
        sys.exit(f"{Path(__file__).name}: error: {exc}")
