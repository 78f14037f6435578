"""Measure the env's and the FMUs' speed (median wall time per step, one process; say how loaded the machine was).

    pip install -e '.[gym,fmu]'
    OPENBLAS_NUM_THREADS=1 python examples/measure_speed.py [--steps 400]

Env: ``DriftEnv.step`` alone (the policy, the paper's MPC, is timed apart), on circle30
(:func:`driftlab.bench_vec.single_env_step_times`; docs/gym.md's table is benchmarks/gym_speed.py's).
FMUs: one communication step of the Gauss-Seidel coupling (driftlab.fmu.master: get, set,
doStep of each FMU), beside ``ClosedLoop.step`` of the same config in process.
"""

from __future__ import annotations

import argparse

import numpy as np


def env_speed(steps: int) -> None:
    from driftlab.bench_vec import single_env_step_times

    for plant in ("nominal", "double-track"):
        for mode in ("forces", "actuators"):
            t = single_env_step_times(plant, mode, steps)
            m = float(np.median(t["env_wall"]))
            print(f"env {plant:12s} {mode:9s}: env.step median {m * 1e6:7.0f} us = {1 / m:6.0f} steps/s "
                  f"(p90 {np.percentile(t['env_wall'], 90) * 1e6:.0f} us; CPU median {np.median(t['env_cpu']) * 1e6:.0f} us); "
                  f"MPC policy median {np.median(t['policy_wall']) * 1e6:.0f} us")


def fmu_speed(steps: int) -> None:
    from driftlab.bench_vec import fmu_step_times

    t = fmu_step_times(steps)
    both, T = t.coupled, t.T
    print(f"fmu circle30 double-track: coupled step median {np.median(both) * 1e6:.0f} us "
          f"({T / np.median(both):.1f}x real time; controller FMU {np.median(t.controller) * 1e6:.0f} us, "
          f"plant FMU {np.median(t.plant) * 1e6:.0f} us); in-process ClosedLoop.step median "
          f"{np.median(t.loop) * 1e6:.0f} us")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    args = ap.parse_args()
    env_speed(args.steps)
    fmu_speed(args.steps)


if __name__ == "__main__":
    main()
