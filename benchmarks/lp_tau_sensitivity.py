"""Sensitivity of the paper's controller to the one constant the paper leaves out of the
compensation: the low-pass time constant mpc.lp_tau. circle30 and the spiral, on one plant,
with one handling of a saturated steering axle (``controller.saturation``; docs/paper-gaps.md).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/lp_tau_sensitivity.py [--plant nominal] [--saturation command]

Writes benchmarks/results/lp_tau_<plant>_<saturation>.json (the runs' metrics.json, one row per
lp_tau and path); docs/paper-gaps.md's table is generated from it (benchmarks/readme_tables.py).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

TAUS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.5, 0.7, 1.0)
"""The time constants measured, s (0.45: driftlab's default)."""
PATHS = ("circle30", "spiral")


def one(task: dict) -> dict:
    """One run's metrics, and the RMS of the yaw rate's step-to-step change over the steady window (an oscillation)."""
    from driftlab.config import load_config
    from driftlab.paths import PRESETS
    from driftlab.sim import simulate

    sets = [f"mpc.lp_tau={task['lp_tau']}", f'plant.kind="{task["plant"]}"', f'controller.saturation="{task["saturation"]}"']
    r = simulate(load_config(None, sets, parts={"path": PRESETS[task["path"]]}), prediction_times=())
    m = dict(r.metrics)
    st = r["t"] >= r["t"][-1] - 20.0
    m["omega_step_rms_steady"] = float(np.sqrt(np.mean(np.diff(r["omega"][st]) ** 2))) if st.sum() > 2 else None
    return {**task, **m}


def main(argv: list[str] | None = None) -> int:
    from driftlab.control.hierarchical import PaperControllerParams
    from driftlab.parallel import map_tasks

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plant", default="nominal")
    ap.add_argument("--saturation", default=PaperControllerParams.saturation)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    tasks = [{"lp_tau": tau, "path": p, "plant": args.plant, "saturation": args.saturation} for tau in TAUS for p in PATHS]
    rows = map_tasks(one, tasks, args.jobs, on_error=lambda task, e: {**task, "status": "error", "error": repr(e)})
    out = Path(__file__).resolve().parent / "results" / f"lp_tau_{args.plant}_{args.saturation}.json"
    out.write_text(json.dumps({"command": "PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/lp_tau_sensitivity.py "
                                          + " ".join(sys.argv[1:] if argv is None else argv), "rows": rows}, indent=1) + "\n")
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
