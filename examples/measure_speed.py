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
import tempfile
import time

import numpy as np

from driftlab.config import load_config
from driftlab.signals import AXLE_FORCE_NAMES, COMMAND_NAMES, STATE_NAMES
from driftlab.sim import build_loop


def env_speed(steps: int) -> None:
    from driftlab.bench_vec import single_env_step_times

    for plant in ("nominal", "double-track"):
        for mode in ("forces", "actuators"):
            t = single_env_step_times(plant, mode, steps)
            m = float(np.median(t["env_wall"]))
            print(f"env {plant:12s} {mode:9s}: env.step median {m * 1e6:7.0f} us = {1 / m:6.0f} steps/s "
                  f"(p90 {np.percentile(t['env_wall'], 90) * 1e6:.0f} us; CPU median {np.median(t['env_cpu']) * 1e6:.0f} us); "
                  f"MPC policy median {np.median(t['policy_wall']) * 1e6:.0f} us")


def loop_step_times(cfg, steps: int) -> np.ndarray:
    loop = build_loop(cfg)
    loop.reset()
    out = np.empty(steps)
    for k in range(steps):
        t0 = time.perf_counter()
        assert loop.step() is not None
        out[k] = time.perf_counter() - t0
    return out


def fmu_speed(steps: int) -> None:
    from driftlab.fmu import export_fmu
    from driftlab.fmu.master import FmuSlave

    cfg = load_config(None, ['plant.kind="double-track"'])
    T = cfg.mpc.T
    with tempfile.TemporaryDirectory() as tmp:
        c = FmuSlave(export_fmu("controller", cfg, tmp), "controller")
        p = FmuSlave(export_fmu("plant", cfg, tmp), "plant")
        t_c, t_p = np.empty(steps), np.empty(steps)
        for k in range(steps):
            t0 = time.perf_counter()
            state = p.get_reals(STATE_NAMES)
            c.set_reals(STATE_NAMES, state)
            c.do_step(k * T, T)
            command = c.get_reals(COMMAND_NAMES)
            t1 = time.perf_counter()
            p.set_reals(COMMAND_NAMES, command)
            p.do_step(k * T, T)
            p.get_reals(AXLE_FORCE_NAMES)
            t_c[k], t_p[k] = t1 - t0, time.perf_counter() - t1
        c.close()
        p.close()
    both = t_c + t_p
    ref = loop_step_times(cfg, steps)
    print(f"fmu circle30 double-track: coupled step median {np.median(both) * 1e6:.0f} us "
          f"({T / np.median(both):.1f}x real time; controller FMU {np.median(t_c) * 1e6:.0f} us, "
          f"plant FMU {np.median(t_p) * 1e6:.0f} us); in-process ClosedLoop.step median {np.median(ref) * 1e6:.0f} us")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    args = ap.parse_args()
    env_speed(args.steps)
    fmu_speed(args.steps)


if __name__ == "__main__":
    main()
