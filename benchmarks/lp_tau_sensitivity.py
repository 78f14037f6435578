"""Sensitivity of the paper's controller to the one constant the paper leaves out of the
compensation: the low-pass time constant mpc.lp_tau. Nominal plant, circle30 and spiral.

    python benchmarks/lp_tau_sensitivity.py [--plant nominal]

Prints a Markdown table and writes benchmarks/results/lp_tau_<plant>.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

TAUS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.5, 0.7, 1.0)


def one(args):
    tau, scenario, plant = args
    from driftlab.config import load_config
    from driftlab.sim import simulate

    r = simulate(load_config(None, [f"mpc.lp_tau={tau}"]), scenario, plant, progress=False)
    m = r.metrics
    st = r["t"] >= r["t"][-1] - 20.0
    m["omega_step_rms_steady"] = float(np.sqrt(np.mean(np.diff(r["omega"][st]) ** 2))) if st.sum() > 2 else None
    return tau, scenario, m


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--plant", default="nominal")
    args = ap.parse_args()
    jobs = [(tau, sc, args.plant) for tau in TAUS for sc in ("circle30", "spiral")]
    with ProcessPoolExecutor() as ex:
        rows = list(ex.map(one, jobs))
    print("| lp_tau [s] | scenario | status | max abs e_d [m] | RMS e_d [m] | steady e_d [m] | beta [deg] | omega [rad/s] | RMS d(omega) steady |")
    print("|---|---|---|---|---|---|---|---|---|")
    for tau, sc, m in rows:
        print(f"| {tau} | {sc} | {m['status']} | {m['max_abs_lateral_error']:.3f} | {m['rms_lateral_error']:.3f} | "
              f"{m['steady_state_lateral_error']:.3f} | {m['steady_sideslip_deg']:.1f} | {m['steady_yaw_rate']:.3f} | "
              f"{m['omega_step_rms_steady']:.1e} |")
    out = Path(__file__).resolve().parent / "results" / f"lp_tau_{args.plant}.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps([{"lp_tau": t, "scenario": s, **m} for t, s, m in rows], indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
