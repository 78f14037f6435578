"""Speed of the exported FMUs (docs/fmu.md "Speed"): one coupled communication step, beside the in-process loop.

    python benchmarks/fmu_speed.py [--steps 400] [--out benchmarks/results/fmu_speed.json]

What is measured: :func:`driftlab.bench_vec.fmu_step_times` on circle30, paper controller, double-track plant: per
step the controller FMU's share (get the state, set it, doStep, get the command) and the plant FMU's (set the
command, doStep, get the axle forces), and ``ClosedLoop.step`` of the same config in process. OpenBLAS is held to
one thread. The machine's load average is recorded before and after: on a shared machine these are loaded numbers.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: the controller's linear algebra on this thread

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "fmu_speed.json"))
    args = ap.parse_args(argv)
    from driftlab.bench import machine_info
    from driftlab.bench_vec import fmu_step_times
    from driftlab.results import write_json_atomic

    fmu_step_times(5)  # compile and import before timing
    load_before = [round(x, 2) for x in os.getloadavg()]
    t = fmu_step_times(args.steps)
    both = t.coupled
    us = {k: round(float(np.median(v)) * 1e6, 1) for k, v in (("coupled", both), ("controller", t.controller),
                                                              ("plant", t.plant), ("loop", t.loop))}
    r = {"date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "steps": args.steps,
         "case": "circle30, paper controller, double-track plant", "T_s": t.T,
         "median_us": us, "coupled_p90_us": round(float(np.percentile(both, 90)) * 1e6, 1),
         "loadavg_before": load_before, "loadavg_after": [round(x, 2) for x in os.getloadavg()],
         "machine": machine_info()}
    write_json_atomic(args.out, r)
    print(f"coupled {us['coupled']:.0f} us (controller {us['controller']:.0f}, plant {us['plant']:.0f}); "
          f"ClosedLoop.step {us['loop']:.0f} us; load {load_before} -> {r['loadavg_after']}\n-> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
