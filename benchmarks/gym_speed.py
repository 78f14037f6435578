"""Speed of the single gym env (docs/gym.md "Speed"): ``DriftEnv.step`` per plant and action mode, the MPC policy apart.

    python benchmarks/gym_speed.py [--steps 400] [--out benchmarks/results/gym_speed.json]

What is measured: :func:`driftlab.bench_vec.single_env_step_times` (circle30, seed 0, the paper's MPC as the
policy through ``ControllerPolicy``), per step: ``env.step``'s wall time and this thread's CPU time, and the
policy's wall time; the summary keeps medians and p90s. OpenBLAS is held to one thread (as the example asked).
The machine's load average is recorded before and after: on a shared machine these are loaded numbers.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: the policy's linear algebra on this thread

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = (("nominal", "forces"), ("nominal", "actuators"), ("double-track", "forces"), ("double-track", "actuators"))


def _us(x: np.ndarray, q: float) -> float:
    return round(float(np.percentile(x, q)) * 1e6, 1)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "gym_speed.json"))
    args = ap.parse_args(argv)
    from driftlab.bench import machine_info
    from driftlab.bench_vec import single_env_step_times

    single_env_step_times("nominal", "forces", 5)  # compile and import before timing
    load_before = [round(x, 2) for x in os.getloadavg()]
    rows = []
    for plant, mode in CASES:
        t = single_env_step_times(plant, mode, args.steps)
        rows.append({"plant": plant, "action_mode": mode,
                     "env_wall_median_us": _us(t["env_wall"], 50), "env_wall_p90_us": _us(t["env_wall"], 90),
                     "env_cpu_median_us": _us(t["env_cpu"], 50), "env_cpu_p90_us": _us(t["env_cpu"], 90),
                     "policy_wall_median_us": _us(t["policy_wall"], 50)})
        print(f"{plant:12s} {mode:9s} env.step wall {rows[-1]['env_wall_median_us']:.0f} us "
              f"(p90 {rows[-1]['env_wall_p90_us']:.0f}), CPU {rows[-1]['env_cpu_median_us']:.0f} us; "
              f"policy {rows[-1]['policy_wall_median_us']:.0f} us")
    r = {"date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "steps": args.steps, "path": "circle30",
         "loadavg_before": load_before, "loadavg_after": [round(x, 2) for x in os.getloadavg()],
         "machine": machine_info(), "rows": rows}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(r, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, out)
    print(f"load average (1, 5, 15 min) {load_before} -> {r['loadavg_after']}\n-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
