"""Write the training car (``trained_on``, ``trained_ranges``) into examples/policies/ppo_circle30.npz, its weights
bit-identical.

    PYTHONPATH=src python benchmarks/stamp_policy_car.py [--check]

The policy was trained (commit 54119db) before a policy file kept its car. Where the car comes from:
benchmarks/results/policy_training.json records the run (64 envs, seed 0, obs+reward normalization) but not the car;
examples/train_policy.py built its env as ``DriftVectorEnv(num_envs=64, path="circle30")`` with no config and no
``randomize`` (``git show 54119db:examples/train_policy.py``), so the car was the default [vehicle] and [tire] (the
paper's Table 2), none of it randomized, and those defaults are unchanged since 54119db
(``git show 54119db:src/driftlab/params.py``: m 1600, Iz 1536.7, a 1.015, b 1.895, r 0.325, mu 1, g 9.81,
4wd-4ws; mf, B -11.52, C 1.62 per axle). The script checks that the file is that run's (its env's spaces,
preview and beta_ref equal the default circle30 env's; the summary's env count and normalization), adds what is
missing of ``trained_on`` (that env's car) and ``trained_ranges`` (no key randomized), and checks every array of
the file is the same to the bit afterwards. ``--check`` only checks that the file holds what it would write.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
POLICY = ROOT / "examples" / "policies" / "ppo_circle30.npz"
TRAINING = ROOT / "benchmarks" / "results" / "policy_training.json"


def training_car() -> dict[str, str]:
    """The arrays ``trained_on`` and ``trained_ranges`` (JSON text) of the env examples/train_policy.py trained in,
    after checking the file is its."""
    import driftlab.gym as dgym
    from driftlab.control.policy import MLP, car_of, ranges_of

    summary = json.loads(TRAINING.read_text())
    if summary["envs"] != 64 or summary["normalize"] != "obs+reward":
        raise SystemExit(f"{TRAINING}: not the run this script knows (envs {summary['envs']}, {summary['normalize']})")
    env = dgym.DriftEnv(path="circle30")
    mlp = MLP(POLICY)
    with np.load(POLICY, allow_pickle=False) as z:
        beta_ref = float(z["beta_ref"])
    same = (mlp.action_mode == env.action_mode and mlp.preview == tuple(env.preview) and beta_ref == env.beta_ref
            and np.array_equal(mlp.obs_low, env.observation_space.low)
            and np.array_equal(mlp.obs_high, env.observation_space.high))
    if not same:
        raise SystemExit(f"{POLICY} does not fit the default circle30 env: not the policy trained on the defaults")
    return {"trained_on": json.dumps(car_of(env.cfg.vehicle, env.cfg.tire)),
            "trained_ranges": json.dumps(ranges_of(env.randomize))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only check the file holds the training car")
    args = ap.parse_args(argv)
    want = training_car()
    with np.load(POLICY, allow_pickle=False) as z:
        before = {k: z[k] for k in z.files}
    wrong = [k for k in want if k in before and json.loads(str(before[k])) != json.loads(want[k])]
    missing = [k for k in want if k not in before]
    for k in want:
        state = "DIFFERS from the training car" if k in wrong else "missing" if k in missing else "matches the training car"
        print(f"{POLICY.name}: {k} {state}")
    if wrong or not missing or args.check:
        return 1 if wrong or missing else 0
    tmp = POLICY.with_name(POLICY.stem + ".tmp.npz")
    np.savez(tmp, **before, **{k: np.array(want[k]) for k in missing})
    with np.load(tmp, allow_pickle=False) as z:
        after = {k: z[k] for k in z.files}
    for k, v in before.items():
        if after[k].dtype != v.dtype or after[k].shape != v.shape or after[k].tobytes() != v.tobytes():
            tmp.unlink()
            raise SystemExit(f"{k} changed in the rewrite: {POLICY} left as it was")
    os.replace(tmp, POLICY)
    print(f"{POLICY.name}: {', '.join(missing)} written ({len(before)} arrays bit-identical, "
          f"{POLICY.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
