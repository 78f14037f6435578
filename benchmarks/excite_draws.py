"""Issue 23's "drift on what was learned" over drawn cars, not one: excite -> identify -> drift (not in the paper).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/excite_draws.py [--draws 6] [--seed 2024] [--out FILE]

The acceptance's second half is "the same on a tyre and a mass that no one here tuned to" (kept back). One draw
(``benchmarks/excite_runs.py --only cars``, seed 2323) says little about the next one, so this measures the chain on
``--draws`` cars drawn before any result, on the double-track plant with the shipped MF 5.2 ``.tir`` (the
acceptance's "shipped tyre" plant) scaled per draw:

- ``plant.tire_scale_ky`` uniform in [1.2, 2.3] (its default 1.75: the cornering stiffness, about +-30 %),
- ``plant.tire_scale_mu_y`` uniform in [0.9, 1.15] (its default 1.05: the lateral peak),
- the road's ``vehicle.mu`` uniform in [0.7, 1.0],
- the mass ``vehicle.m`` and the yaw inertia ``vehicle.Iz`` times one share uniform in [0.8, 1.2].

The controller's belief knows the car's mass and geometry (a user weighs the car) but nothing of its tyre or road:
``[controller.tire]`` is the paper's and ``[controller.vehicle] mu`` 1.0 until identify replaces them. Each draw:
the default excitation, identify's default fit (kind mf, method rates), then circle30, sideslip-mpc at
beta_ref -30 deg with the TOML identify wrote, against issue 23's bounds (ok, RMS <= 0.08 m, max <= 0.5 m,
|ss| <= 0.02 m, steady |beta - beta_ref| <= 0.5 deg). Nothing is tuned: a refusal or a lost run is a result.

Run folders go to benchmarks/rows/excite_cars_draw_* (untracked); the summary to benchmarks/results/excite_draws.json,
rendered in docs/identification.md (block ``excite-draws``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
OUT = ROOT / "benchmarks" / "results" / "excite_draws.json"
RANGES = {"plant.tire_scale_ky": (1.2, 2.3), "plant.tire_scale_mu_y": (0.9, 1.15), "vehicle.mu": (0.7, 1.0),
          "share": (0.8, 1.2)}
"""The drawn quantities and their uniform ranges (module doc); ``share`` multiplies the mass and the yaw inertia."""


def draws(n: int, seed: int) -> list[dict]:
    """``n`` cars drawn from RANGES with ``seed``, as --set values (the paper car's m and I_z times the share)."""
    from driftlab.config import load_config

    v = load_config(None, []).vehicle
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        d = {k: float(rng.uniform(*r)) for k, r in RANGES.items()}
        share = d.pop("share")
        d["vehicle.m"], d["vehicle.Iz"] = v.m * share, v.Iz * share
        out.append(d)
    return out


def main(argv: list[str] | None = None) -> int:
    import argparse

    from excite_runs import ROWS, machine_load, measure_car

    from driftlab.config import TireParams
    from driftlab.results import write_json_atomic

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=6)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    ROWS.mkdir(parents=True, exist_ok=True)
    default = TireParams()
    belief = ["controller.vehicle.mu=1.0", *(f"controller.tire.{k}={getattr(default, k)}"
                                             for k in ("B_f", "C_f", "B_r", "C_r"))]
    plant = ['plant.kind="double-track"']
    drift = ['controller.kind="sideslip-mpc"', "controller.beta_ref=-30", *plant]
    bounds = {"rms": 0.08, "max": 0.5, "ss": 0.02, "beta": 0.5}
    rows = []
    for i, d in enumerate(draws(args.draws, args.seed)):
        truth = [f"{k}={v}" for k, v in d.items()]
        row = measure_car(f"draw {i}", [*plant, *truth, *belief], None, "mf", [*drift, *truth], bounds, None)
        row["truth"] = d
        rows.append(row)
        print(i, d, row["fits"]["rates"].get("values", row["fits"]["rates"].get("reason")), row["drift"],
              file=sys.stderr, flush=True)
    write_json_atomic(args.out, {"seed": args.seed, "ranges": RANGES, "bounds": bounds, "rows": rows,
                                 "machine": machine_load()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
