"""Issue 22's RWD acceptance row: the P1 car holding beta_ref -20 deg with rwd-sideslip, benchmarks/results/rwd_sideslip.json
(docs/vehicles.md, block rwd-sideslip).

    python benchmarks/rwd_runs.py [--out benchmarks/results/rwd_sideslip.json]

Runs (60 s each, ``--vehicle rwd-sedan``, circle R 14.23 m, scenario.v_ref 8.54 m/s, controller rwd-sideslip): the
double-track plant as the preset makes it with the preset's belief (the plant's wheel loads, controller.h_cg, track_f,
track_r from the preset: truth and belief from the same parameters, issue 22's acceptance) under the profile 'entry'
and under the defaults, and with the single-track belief (controller.h_cg = 0); the nominal plant (static loads: its
truth is the single-track belief's) with either belief; to locate the single-track belief's gap, the double-track
plant with the CG height halved (less load transfer) and near zero (none); and the profile's neighbours (its beta_rate
moved, its parts alone, other drifts and start speeds), and with eq. 2's tyre of issue 22's TOML instead of the
preset's Fiala (docs/derivations.md eq. 16.12: the belief's combined slip is the plant's). Then the preset's double-track plant's own RWD drift on that circle at speeds
around the drift's (driftlab.experiments.equilibrium.plant_equilibrium: the sideslip it holds, each wheel's
utilization and slip ratio).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from driftlab.config import load_config
from driftlab.control import build_controller, profile_sets
from driftlab.control.rwd_sideslip import DRIFT
from driftlab.paths import build_path
from driftlab.experiments.equilibrium import plant_equilibrium
from driftlab.sim import simulate

ROOT = Path(__file__).resolve().parents[1]
P1 = ['vehicle.preset="rwd-sedan"', 'controller.kind="rwd-sideslip"', "path.radius=14.23", "scenario.v_ref=8.54"]
DT = ['plant.kind="double-track"', 'plant.tire="section"']
BOUNDS = {"rms": 0.3, "beta": 1.0}
"""Issue 22's bounds: RMS e_d (m), steady |beta - beta_ref| (deg); status ok over 60 s."""
ST = ["controller.h_cg=0"]
"""The single-track belief (each axle on its static load) instead of the preset's wheel loads."""
ENTRY = profile_sets("rwd-sideslip", "entry")
NOMINAL = ['plant.kind="nominal"']
MF = ['tire.kind="mf"', "tire.B_f=-21.6", "tire.C_f=1.3", "tire.B_r=-26.8", "tire.C_r=1.3"]
"""Issue 22's TOML tyre of the P1 car: the simple MF of eq. 2 (truth and belief), instead of the preset's Fiala."""
RUNS = {
    "double-track (the preset's plant), the preset's belief (its wheel loads), profile 'entry': issue 22's acceptance":
        [*DT, *ENTRY],
    "double-track, the preset's belief, defaults": DT,
    "double-track, single-track belief, defaults": [*DT, *ST],
    "double-track, single-track belief, profile 'entry'": [*DT, *ST, *ENTRY],
    "nominal plant, single-track belief (the plant's own loads), defaults": [*NOMINAL, *ST],
    "nominal plant, single-track belief, profile 'entry'": [*NOMINAL, *ST, *ENTRY],
    "nominal plant, the preset's belief (wheel loads the plant lacks), defaults": NOMINAL,
    "nominal plant, the preset's belief, profile 'entry'": [*NOMINAL, *ENTRY],
    "double-track with h_cg halved (0.24 m), single-track belief, defaults": [*DT, *ST, "plant.h_cg=0.24"],
    "double-track without load transfer (h_cg 1e-4 m), single-track belief, defaults": [*DT, *ST, "plant.h_cg=0.0001"],
    "as the first row, beta_rate 8 deg/s": [*DT, *ENTRY, "controller.beta_rate=8"],
    "as the first row, beta_rate 10 deg/s": [*DT, *ENTRY, "controller.beta_rate=10"],
    "as the first row, beta_rate 15 deg/s": [*DT, *ENTRY, "controller.beta_rate=15"],
    "as the first row, beta_rate 20 deg/s": [*DT, *ENTRY, "controller.beta_rate=20"],
    "as the first row, beta_rate 60 deg/s (the default)": [*DT, *ENTRY, "controller.beta_rate=60"],
    "as the first row, no turn-in wait": [*DT, *ENTRY, "controller.entry_turn_in=false"],
    "as the first row, the default path weights (q_d 1, q_int_d 1)": [*DT, *ENTRY, "controller.q_d=1",
                                                                       "controller.q_int_d=1"],
    "as the first row, beta_ref -15 deg": [*DT, *ENTRY, "controller.beta_ref=-15"],
    "as the first row, beta_ref -25 deg": [*DT, *ENTRY, "controller.beta_ref=-25"],
    "as the first row, scenario.v_ref 8.0 m/s": [*DT, *ENTRY, "scenario.v_ref=8.0"],
    "as the first row, scenario.v_ref 8.3 m/s": [*DT, *ENTRY, "scenario.v_ref=8.3"],
    "as the first row, eq. 2's tyre of issue 22's TOML": [*DT, *ENTRY, *MF],
    "nominal plant, single-track belief, defaults, eq. 2's tyre": [*NOMINAL, *ST, *MF],
    "nominal plant, single-track belief, profile 'entry', eq. 2's tyre": [*NOMINAL, *ST, *ENTRY, *MF],
}
DURATION = 60.0
MODEL_BETAS = (-10.0, -20.0, -30.0)
"""deg: where the controller's model's drift speed is reported."""
PLANT_SPEEDS = (8.54, 8.6, 8.65)
"""m/s: where the plant's drift passes beta -20 deg on R 14.23 m."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "rwd_sideslip.json"))
    args = ap.parse_args()
    t0 = time.time()
    rows = []
    for name, sets in RUNS.items():
        m = simulate(load_config(None, P1 + sets), DURATION, progress=False, prediction_times=()).metrics
        ok = bool(m["status"] == "ok" and m["rms_lateral_error"] <= BOUNDS["rms"]
                  and abs(m["steady_beta_error_deg"]) <= BOUNDS["beta"])
        rows.append({"case": name, "sets": P1 + sets, "status": m["status"], "stopped_at": m["stopped_at"],
                     "duration": m["duration"], "rms_lateral_error": m["rms_lateral_error"],
                     "max_abs_lateral_error": m["max_abs_lateral_error"],
                     "steady_state_lateral_error": m["steady_state_lateral_error"],
                     "steady_beta_error_deg": m["steady_beta_error_deg"], "steady_speed": m["steady_speed"],
                     "meets": ok})
        print(rows[-1])
    cfg = load_config(None, ['vehicle.preset="rwd-sedan"', *DT])
    plant = []
    for v in PLANT_SPEEDS:
        e = plant_equilibrium(cfg, 14.23, v, -20.0)
        plant.append({"speed": v, "beta_deg": e["beta_deg"], "delta_f_deg": e["delta_f_deg"], "torque_r": e["torque_r"],
                      "wheel_util": e["wheel_util"], "kappa": e["kappa"], "residual": e["residual"]})
        print(plant[-1])
    model = []
    ctrl = build_controller(load_config(None, P1 + ST), build_path(load_config(None, P1).path))
    for beta in MODEL_BETAS:  # the single-track model's speed-free drift (eq. 16.1)
        eq = ctrl.steady_state(DRIFT, 1.0 / 14.23, math.radians(beta), 8.54)
        model.append({"beta_deg": beta, "speed": float(eq[1]), "delta_f_deg": math.degrees(eq[2]),
                      "FXr": float(eq[3])})
    out = {"runs": rows, "plant_drift": plant, "model_drift": model, "bounds": BOUNDS, "v_ref": 8.54, "radius": 14.23,
           "seconds": time.time() - t0}
    from driftlab.results import write_json_atomic

    write_json_atomic(args.out, out)  # never half-written
    print(f"-> {args.out} ({time.time() - t0:.0f} s)")


if __name__ == "__main__":
    main()
