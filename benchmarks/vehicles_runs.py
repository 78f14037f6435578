"""Issue 22's acceptance cases for other cars: benchmarks/results/vehicles.json (docs/vehicles.md).

    python benchmarks/vehicles_runs.py [--out benchmarks/results/vehicles.json]

Runs: ``--vehicle rc-10`` on a 2 m circle at 2 m/s with sideslip-mpc beta_ref -25 deg on both plants; circle30 on
the nominal plant with Fiala tyres of the paper's slope (C_alpha 190.75 / 102.17 kN/rad), sideslip-mpc beta_ref
-30 deg. Equilibria: the P1 car (Hindiyeh & Gerdes 2014) at R 14.23 m, v 8.54 m/s, beta -20 deg, as issue 22's
TOML keys (eq. 2 tyre) and as ``--vehicle rwd-sedan`` (Fiala), in the controller's model (with the error of the
closed-form steady balance through the nominal plant's axles) and on the double-track plant.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from driftlab.config import load_config
from driftlab.experiments.drive_equilibrium import steady_balance_error
from driftlab.experiments.equilibrium import equilibrium, plant_equilibrium
from driftlab.sim import simulate

ROOT = Path(__file__).resolve().parents[1]
RC10 = ['vehicle.preset="rc-10"', 'controller.kind="sideslip-mpc"', "controller.beta_ref=-25", "path.radius=2",
        "scenario.v_ref=2"]
RUNS = {
    "rc-10 nominal": (RC10 + ['plant.kind="nominal"'], {"rms": 0.03, "beta": 1.0}),
    "rc-10 double-track": (RC10 + ['plant.kind="double-track"'], {"rms": 0.03, "beta": 1.0}),
    "circle30 nominal, Fiala of the paper's slope": (
        ['tire.kind="fiala"', "tire.C_alpha_f=190750", "tire.C_alpha_r=102170", 'controller.kind="sideslip-mpc"',
         "controller.beta_ref=-30"], {"rms": 0.08, "beta": 0.3}),
}
"""name: (--set overrides, issue 22's bounds: RMS e_d m, steady |beta - beta_ref| deg)."""
P1_TOML = ["vehicle.m=1724", "vehicle.Iz=1300", "vehicle.a=1.35", "vehicle.b=1.15", "vehicle.mu=0.55",
           'vehicle.drivetrain="rwd-fws"', "tire.B_f=-21.6", "tire.C_f=1.3", "tire.B_r=-26.8", "tire.C_r=1.3"]
EQUILIBRIA = {"P1, eq. 2 tyre (issue 22's TOML)": P1_TOML, "P1, Fiala (--vehicle rwd-sedan)": ['vehicle.preset="rwd-sedan"']}
"""name: --set overrides (the double-track rows add plant.tire = "section": the car has no .tir)."""
P1_REQUEST = (14.23, 8.54, -20.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "vehicles.json"))
    args = ap.parse_args()
    t0 = time.time()
    runs = []
    for name, (sets, bounds) in RUNS.items():
        m = simulate(load_config(None, sets), progress=False, prediction_times=()).metrics
        ok = (m["status"] == "ok" and m["rms_lateral_error"] <= bounds["rms"]
              and abs(m["steady_beta_error_deg"]) <= bounds["beta"])
        runs.append({"case": name, "sets": sets, "status": m["status"], "duration": m["duration"],
                     "rms_lateral_error": m["rms_lateral_error"], "max_abs_lateral_error": m["max_abs_lateral_error"],
                     "steady_beta_error_deg": m["steady_beta_error_deg"], "bounds": bounds, "meets": bool(ok)})
        print(runs[-1])
    eqs = []
    for name, sets in EQUILIBRIA.items():
        for plant in ("model", "double-track"):
            cfg = load_config(None, sets + ([f'plant.kind="{plant}"', 'plant.tire="section"'] if plant != "model" else []))
            e = equilibrium(cfg, *P1_REQUEST) if plant == "model" else plant_equilibrium(cfg, *P1_REQUEST)
            row = {"case": name, "where": plant, "exists": e["exists"], "reason": e["reason"],
                   "beta_deg": e["beta_deg"], "delta_f_deg": e["delta_f_deg"], "torque_r": e["torque_r"],
                   "torque_f": e["torque_f"], "delta_r_deg": e["delta_r_deg"]}
            if plant == "model":
                row.update({"util_r": e["util_r"], "balance_error": steady_balance_error(cfg, e)})
            eqs.append(row)
            print(row)
    out = {"runs": runs, "equilibria": eqs, "request": P1_REQUEST, "seconds": time.time() - t0}
    from driftlab.results import write_json_atomic

    write_json_atomic(args.out, out)  # never half-written
    print(f"-> {args.out} ({time.time() - t0:.0f} s)")


if __name__ == "__main__":
    main()
