"""Speed of the vector env (issue 24): env steps per second of :class:`driftlab.gym_vector.DriftVectorEnv`.

For each plant, ``num_envs`` cars on circle30 (default config) are reset (seed 0) and stepped with
fixed random actions (seeded; a car that ends is reset by the next step, as in training), once with
each numba thread count asked for; the best of ``repeat`` timings of ``steps`` batch steps is kept
(the first step, and any compilation, left out). Beside it: the single :class:`DriftEnv` (one car
in Python, the same actions) and the plants alone (:class:`BatchPlant.advance`). Memory per env:
the bytes Python and numpy hold for a batch of ``num_envs`` cars less those of a batch of one
(tracemalloc), per added car. The machine's load average is recorded before and after: the
targets (>= 100k env steps/s nominal, >= 20k double-track, 256 envs) are for a quiet 2-core machine.

:func:`single_env_step_times`: the single env's ``step`` time, step by step, with the paper's MPC as the
policy (timed apart), wall and thread CPU time (docs/gym.md "Speed"; benchmarks/gym_speed.py and
examples/measure_speed.py). :func:`fmu_step_times`: one communication step of the two exported FMUs coupled as
driftlab.fmu.master couples them, beside the in-process ``ClosedLoop.step`` (docs/fmu.md "Speed";
benchmarks/fmu_speed.py).
"""

from __future__ import annotations

import gc
import os
import time
import tracemalloc
from dataclasses import dataclass

import numpy as np

TARGETS = {"nominal": 100_000.0, "double-track": 20_000.0}
"""Issue 24's env steps per second with 256 envs on the quiet 2-core machine."""
FULL = {"num_envs": 256, "steps": {"nominal": 100, "double-track": 20}, "repeat": 3, "single_steps": 200}
QUICK = {"num_envs": 256, "steps": {"nominal": 10, "double-track": 3}, "repeat": 1, "single_steps": 40}


def _actions(n_envs: int, steps: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    return np.clip(rng.normal(0.0, 0.2, (steps + 1, n_envs, 4)) + (0.0, 0.2, 0.0, -0.2), -1.0, 1.0)


def _rate(step, actions: np.ndarray, repeat: int) -> float:
    """Best steps per second over ``repeat`` runs of ``step(a)`` over ``actions[1:]`` (``actions[0]``: warm-up)."""
    step(actions[0])
    best = 0.0
    for _ in range(repeat):
        t = time.perf_counter()
        for a in actions[1:]:
            step(a)
        best = max(best, (len(actions) - 1) / (time.perf_counter() - t))
    return best


def single_env_step_times(plant: str, action_mode: str, steps: int) -> dict[str, np.ndarray]:
    """Seconds per step of :class:`DriftEnv` on circle30 driven by :class:`ControllerPolicy` (the paper's MPC):
    ``env_wall``/``env_cpu`` of ``env.step`` alone (wall clock; this thread's CPU time, which another job on the
    machine does not lengthen as much), ``policy_wall`` of the policy call. Seed 0; the car must hold ``steps``."""
    from driftlab.gym import ControllerPolicy, DriftEnv

    env = DriftEnv("circle30", action_mode, plant=plant, episode_seconds=steps * 0.05 + 1)
    policy = ControllerPolicy(env)
    obs, info = env.reset(seed=0)
    policy.reset()
    out = {k: np.empty(steps) for k in ("env_wall", "env_cpu", "policy_wall")}
    for k in range(steps):
        t0 = time.perf_counter()
        a = policy(obs, info)
        t1, c1 = time.perf_counter(), time.thread_time()
        obs, _, terminated, truncated, info = env.step(a)
        out["env_wall"][k], out["env_cpu"][k] = time.perf_counter() - t1, time.thread_time() - c1
        out["policy_wall"][k] = t1 - t0
        if terminated or truncated:
            raise RuntimeError(f"{plant}/{action_mode}: the MPC lost the car at step {k} ({info['status']})")
    return out


def memory_per_env(plant: str, num_envs: int) -> float:
    """Bytes held per added car (tracemalloc: a batch of ``num_envs`` less a batch of one, over num_envs - 1)."""
    from driftlab.gym_vector import DriftVectorEnv

    DriftVectorEnv(num_envs=1, plant=plant).reset(seed=0)  # caches (path, kernels, imports) are not per env
    held = []
    for n in (1, num_envs):
        gc.collect()
        tracemalloc.start()
        env = DriftVectorEnv(num_envs=n, plant=plant)
        env.reset(seed=0)
        env.step(np.zeros((n, 4)))
        held.append(tracemalloc.get_traced_memory()[0])
        tracemalloc.stop()
        del env
    return (held[1] - held[0]) / max(num_envs - 1, 1)


def vector_env_speed(quick: bool = False, threads: tuple[int, ...] = (1, 2), plants=("nominal", "double-track"),
                     num_envs: int | None = None) -> dict:
    """The measurements of the module doc, as a JSON-ready dict."""
    import numba

    from driftlab.gym import DriftEnv
    from driftlab.gym_vector import DriftVectorEnv

    p = QUICK if quick else FULL
    n = num_envs or p["num_envs"]
    out: dict = {"quick": quick, "num_envs": n, "loadavg_before": list(os.getloadavg()), "plants": {},
                 "numba_threads_max": numba.config.NUMBA_NUM_THREADS, "targets": TARGETS}
    default_threads = numba.get_num_threads()
    for plant in plants:
        steps = p["steps"][plant]
        acts = _actions(n, steps)
        venv = DriftVectorEnv(num_envs=n, plant=plant)
        venv.reset(seed=0)
        row: dict = {"env_steps_per_s": {}, "plant_steps_per_s": {}}
        for th in threads:
            if th > numba.config.NUMBA_NUM_THREADS:
                continue
            numba.set_num_threads(th)  # the plant's own timing below; the env's steps run with venv.num_threads
            venv.num_threads = th
            row["env_steps_per_s"][str(th)] = n * _rate(venv.step, acts, p["repeat"])
            cmd = np.zeros((n, 4))
            row["plant_steps_per_s"][str(th)] = n * _rate(lambda a: venv.plants.advance(cmd, venv.template.T),
                                                          acts, p["repeat"])
        numba.set_num_threads(default_threads)
        single = DriftEnv(plant=plant)
        single.reset(seed=0)

        def step_single(a, env=single):
            _, _, term, trunc, _ = env.step(a[0])
            if term or trunc:
                env.reset()

        row["single_env_steps_per_s"] = _rate(step_single, _actions(1, p["single_steps"]), p["repeat"])
        row["memory_per_env_bytes"] = memory_per_env(plant, n)
        best = max(row["env_steps_per_s"].values())
        row["best_env_steps_per_s"] = best
        row["meets_target"] = best >= TARGETS[plant]
        out["plants"][plant] = row
    out["loadavg_after"] = list(os.getloadavg())
    return out


def format_vector(r: dict) -> list[str]:
    """Lines for ``driftlab bench``'s table (empty without the measurement)."""
    if not r:
        return []
    if "skipped" in r:
        return ["", f"vector env: skipped ({r['skipped']})"]
    lines = ["", f"vector env ({r['num_envs']} envs, circle30; env steps/s by numba threads; load "
                 f"{r['loadavg_before'][0]:.1f} -> {r['loadavg_after'][0]:.1f}):"]
    for plant, v in r["plants"].items():
        rates = "  ".join(f"{th} thr {x:,.0f}" for th, x in v["env_steps_per_s"].items())
        lines.append(f"  {plant:<14}{rates}   single env {v['single_env_steps_per_s']:,.0f}   "
                     f"{v['memory_per_env_bytes'] / 1024:.1f} kB/env   target {TARGETS[plant]:,.0f}: "
                     f"{'met' if v['meets_target'] else 'NOT met'}")
    return lines


@dataclass(frozen=True)
class FmuStepTimes:
    """Wall seconds per step of :func:`fmu_step_times`, one entry per step."""

    controller: np.ndarray
    """Get the plant FMU's state, set it on the controller FMU, its doStep, get its command, s."""
    plant: np.ndarray
    """Set the command on the plant FMU, its doStep, get its axle forces, s."""
    loop: np.ndarray
    """``ClosedLoop.step`` of the same config in process, s."""
    T: float
    """The communication step (the config's ``mpc.T``), s."""

    @property
    def coupled(self) -> np.ndarray:
        """One Gauss-Seidel communication step: controller then plant, s."""
        return self.controller + self.plant


def fmu_step_times(steps: int, sets: tuple[str, ...] = ('plant.kind="double-track"',)) -> FmuStepTimes:
    """Wall seconds per step over ``steps`` steps of circle30 (config ``sets``): the two exported FMUs in the
    Gauss-Seidel coupling of driftlab.fmu.master, and ``ClosedLoop.step`` of the same config in process (which also
    projects on the path, checks the limits and logs every column); :class:`FmuStepTimes` names each."""
    import tempfile

    from driftlab.config import load_config
    from driftlab.fmu import export_fmu
    from driftlab.fmu.master import FmuSlave
    from driftlab.signals import AXLE_FORCE_NAMES, COMMAND_NAMES, STATE_NAMES
    from driftlab.sim import build_loop

    cfg = load_config(None, list(sets))
    T = cfg.mpc.T
    t_c, t_p, t_loop = np.empty(steps), np.empty(steps), np.empty(steps)
    with tempfile.TemporaryDirectory() as tmp:
        c = FmuSlave(export_fmu("controller", cfg, tmp), "controller")
        p = FmuSlave(export_fmu("plant", cfg, tmp), "plant")
        try:
            for k in range(steps):
                t0 = time.perf_counter()
                c.set_reals(STATE_NAMES, p.get_reals(STATE_NAMES))
                c.do_step(k * T, T)
                command = c.get_reals(COMMAND_NAMES)
                t1 = time.perf_counter()
                p.set_reals(COMMAND_NAMES, command)
                p.do_step(k * T, T)
                p.get_reals(AXLE_FORCE_NAMES)
                t_c[k], t_p[k] = t1 - t0, time.perf_counter() - t1
        finally:
            c.close()
            p.close()
    loop = build_loop(cfg)
    loop.reset()
    for k in range(steps):
        t0 = time.perf_counter()
        if loop.step() is None:
            raise RuntimeError(f"the in-process loop ended at step {k} of {steps}")
        t_loop[k] = time.perf_counter() - t0
    return FmuStepTimes(controller=t_c, plant=t_p, loop=t_loop, T=T)
