"""Which measurement channel's noise makes a controller lose the car at low road mu (docs/robustness.md).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/noise_attribution.py [--controller paper] [--jobs 2]

Not in the paper.

circle30, double-track plant, 12 roads with mu evenly from 0.60 to 0.70 (the paper's m and I_z, belief
nominal: mu 1.0), noise seed i + 1 on road i. Variants: every channel at the high noise level of
docs/robustness.md; the high level with one channel set back to the low level; the low level with only
omega at the high level; and the high level with the belief-model Kalman filter at several process_scale
values (a diagnostic of how much filtering the controller would need: values chosen here are no default).
Writes benchmarks/results/noise_attribution_CONTROLLER.json.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from robustness import NOISE_LEVELS  # noqa: E402

LOW, HIGH = NOISE_LEVELS["low"], NOISE_LEVELS["high"]
MUS = np.linspace(0.6, 0.7, 12)
KALMAN = ['estimator.kind="kalman"', 'estimator.model="belief"']
VARIANTS = {
    "high": (HIGH, []),
    **{f"high, {ch} low": ({**HIGH, ch: LOW[ch]}, []) for ch in LOW},
    "low, noise_omega high": ({**LOW, "noise_omega": HIGH["noise_omega"]}, []),
    **{f"high, kalman belief, process_scale {sc:g}": (HIGH, [*KALMAN, f"estimator.process_scale={sc}"])
       for sc in (1.0, 0.2, 0.1, 0.03, 0.01)},
}


def one(task: tuple[str, int, float, str]) -> str:
    from driftlab.config import load_config
    from driftlab.paths import PRESETS
    from driftlab.sim import simulate

    name, i, mu, ctrl = task
    noise, extra = VARIANTS[name]
    sets = [f"measurement.{k}={v}" for k, v in noise.items()] + [
        f"vehicle.mu={mu}", "controller.vehicle.mu=1.0", f"measurement.seed={i + 1}", f'controller.kind="{ctrl}"', *extra]
    cfg = load_config(None, sets, parts={"path": PRESETS["circle30"], "plant": {"kind": "double-track"}})
    return simulate(cfg, prediction_times=()).metrics["status"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="paper")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    from multiprocessing import Pool

    from driftlab.results import write_json_atomic

    t0 = time.perf_counter()
    rows = {}
    with Pool(args.jobs) as pool:
        for name in VARIANTS:
            status = pool.map(one, [(name, i, float(mu), args.controller) for i, mu in enumerate(MUS)])
            rows[name] = {"ok": sum(s == "ok" for s in status), "runs": len(status), "status": status}
            print(f"{args.controller} {name:40s} ok {rows[name]['ok']}/{len(status)}", file=sys.stderr)
    out = Path(__file__).resolve().parent / "results" / f"noise_attribution_{args.controller}.json"
    write_json_atomic(out, {"command": "python benchmarks/noise_attribution.py " + " ".join(sys.argv[1:]),
                            "controller": args.controller, "road_mu": MUS.tolist(), "wall_s": time.perf_counter() - t0,
                            "variants": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
