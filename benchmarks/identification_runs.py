"""Issue 23's acceptance for the road's mu, measured: a wet patch and a friction the controller does not know.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/identification_runs.py [--only wet,track,circle,unknown,unknown-estimate,windup] [--jobs 2]

- ``wet``: circle30, double-track plant, sideslip-mpc (beta_ref -30 deg), ``road.mu = [1.0, 0.6, 1.0]`` from
  ``[0, 60, 100]`` m every lap, belief mu 1.0; with no estimator, with the online estimate (kind friction), and
  with it under sideslip-mpc's profile 'cautious' (as ``track``).
  Its figure: docs/figures/friction_wet.png (the estimate and its band against the truth).
- ``track``: track-sections at road mu 0.55 (belief 1.0), without and with the estimate; its figure
  docs/figures/friction_track.png.
- ``circle``: circle30 at road mu 1.0 (belief 1.0), without and with the estimate, and with profile 'cautious'.
- ``unknown``: 40 Monte Carlo draws of the road's mu (vehicle.mu) uniform in [0.5, 1.0] (seed 23) on
  track-sections, double-track plant, sideslip-mpc (profile 'cautious'), belief mu 1.0, with the online
  estimate (``unknown-estimate``: the same on the defaults, the estimate's mu); the wall time
  of the sweep is recorded (the machine is shared: a figure of load, not of speed).
- ``windup``: the speed after the first R 20 m corner of track-sections (docs/identification.md, eq. I.34-I.36):
  at road mu 1.0 and at the sweep's draw mu 0.515, on the defaults, with compensation none (eq. 17's d_k off) and
  under profile 'cautious'; per run the speed's dip in the corner, its overshoot on the straight after it, and on
  every step from the corner's entry to the next corner's whether a bound of the longitudinal channel held the
  command (eq. 13's rate bound, the friction octagon of eq. 12 at the online mu, DAQP's active set, the steering limit).

Writes benchmarks/results/identification.json (the parts run replace theirs, the others are kept); the
per-draw rows go to benchmarks/rows/identification_unknown.json (untracked). docs/identification.md renders
the summary (benchmarks/readme_tables.py, block ``friction``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from driftlab.config import config_to_dict, load_config
from driftlab.control import profile_sets
from driftlab.control.mpc import LTVMPC, OCTAGON_ANGLES
from driftlab.models.tracking import E_V
from driftlab.paths import PRESETS
from driftlab.sim import simulate

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "identification.json"
ROWS = ROOT / "benchmarks" / "rows"
FIGURE = ROOT / "docs" / "figures" / "friction_wet.png"
FIGURE_TRACK = ROOT / "docs" / "figures" / "friction_track.png"
TRACK_MU = 0.55
"""The road mu of the one track-sections run drawn (``--only track``): one the defaults lose (issue 23)."""
BASE = ['plant.kind="double-track"', 'controller.kind="sideslip-mpc"', "controller.vehicle.mu=1.0"]
WET = ["road.mu=[1.0, 0.6, 1.0]", "road.mu_from=[0, 60, 100]"]
FRICTION = ['estimator.kind="friction"']
CAUTIOUS = profile_sets("sideslip-mpc", "cautious")
"""sideslip-mpc's profile 'cautious' (docs/identification.md eq. I.8-I.9) as overrides: the friction-unknown sweep's."""
DRAWS, SEED, MU_LOW, MU_HIGH = 40, 23, 0.5, 1.0
TERMINAL = profile_sets("sideslip-mpc", "terminal")
"""sideslip-mpc's profile 'terminal' (docs/derivations.md section 18) as overrides."""
VARIANTS = (("none", []), ("friction", FRICTION), ("friction, profile cautious", FRICTION + CAUTIOUS),
            ("friction, profile terminal", FRICTION + TERMINAL))
"""The estimator column of the wet-patch, one-road and circle rows: without, with the estimate, and with the
sweep's controller profile."""


def circle() -> dict:
    """circle30 at road mu 1.0 (belief 1.0): what the estimate and profile 'cautious' change where nothing is wet."""
    rows = {}
    for name, est in VARIANTS:
        t0 = time.time()
        r = simulate(load_config(None, BASE + est), progress=False, prediction_times=())
        rows[name] = {**summarize(r), "seconds": round(time.time() - t0, 1)}
        print(name, rows[name], file=sys.stderr)
    return {"case": "circle30 double-track sideslip-mpc beta_ref -30 deg, road mu 1.0, belief 1.0", "runs": rows}


def summarize(r) -> dict:
    m = r.metrics
    out = {k: m.get(k) for k in ("status", "stopped_at", "duration", "max_abs_lateral_error", "rms_lateral_error",
                                  "steady_state_lateral_error", "steady_beta_error_deg")}
    c = r.columns
    if "mu_est" in c and len(c["t"]):
        truth = c["mu_road"] if "mu_road" in c else np.full(len(c["t"]), r.config.vehicle.mu)
        excited = c["mu_excited"] > 0
        out["mu_excited_share"] = float(np.mean(excited))
        out["mu_est_min"], out["mu_est_final"] = float(np.min(c["mu_est"])), float(c["mu_est"][-1])
        if excited.any():
            err = c["mu_est"][excited] - truth[excited]
            out["mu_error_when_excited_mean"] = float(np.mean(err))
            out["mu_error_when_excited_max_abs"] = float(np.max(np.abs(err)))
    return out


def wet() -> dict:
    from driftlab.plots import plot_friction

    rows = {}
    for name, est in VARIANTS:
        t0 = time.time()
        r = simulate(load_config(None, BASE + WET + est), progress=False, prediction_times=())
        rows[name] = {**summarize(r), "seconds": round(time.time() - t0, 1)}
        print(name, rows[name], file=sys.stderr)
        if name == "friction":
            FIGURE.parent.mkdir(parents=True, exist_ok=True)
            plot_friction(r.columns, FIGURE, "wet patch: circle30, double-track, sideslip-mpc, road mu 1.0 / 0.6 "
                          "from 60 m / 1.0 from 100 m, belief 1.0")
    return {"case": "circle30 double-track sideslip-mpc beta_ref -30 deg, road.mu [1.0, 0.6, 1.0] from "
                    "[0, 60, 100] m, belief 1.0", "runs": rows}


def track() -> dict:
    """One track-sections run at road mu TRACK_MU, belief 1.0, with and without the estimate; the figure of it."""
    from driftlab.plots import plot_friction

    rows = {}
    for name, est in VARIANTS:
        t0 = time.time()
        r = simulate(load_config(None, BASE + est + [f"vehicle.mu={TRACK_MU}"], parts={"path": PRESETS["track-sections"]}),
                     progress=False, prediction_times=())
        rows[name] = {**summarize(r), "seconds": round(time.time() - t0, 1)}
        print(name, rows[name], file=sys.stderr)
        if name == "friction":
            plot_friction(r.columns, FIGURE_TRACK, f"track-sections, double-track, sideslip-mpc, road mu {TRACK_MU}, "
                          "belief 1.0", TRACK_MU)
    return {"case": f"track-sections double-track sideslip-mpc, road mu {TRACK_MU}, belief 1.0", "runs": rows}


def unknown(jobs: int, cautious: bool) -> dict:
    from driftlab.sweep import monte_carlo_runs, sweep

    cfg = load_config(None, BASE + FRICTION + (CAUTIOUS if cautious else []), parts={"path": PRESETS["track-sections"]})
    runs = monte_carlo_runs(DRAWS, SEED, [("vehicle.mu", MU_LOW, MU_HIGH, float)])
    load, t0 = os.getloadavg()[0], time.time()
    rows, timing = sweep(config_to_dict(cfg), runs, jobs)
    wall = time.time() - t0
    ROWS.mkdir(exist_ok=True)
    rows_file = ROWS / f"identification_unknown{'' if cautious else '_estimate'}.json"
    rows_file.write_text(json.dumps(rows, indent=1, default=str), encoding="utf-8")
    done = [r for r in rows if r["status"] == "ok"]
    lost = sorted((round(r["vehicle.mu"], 3), r["status"], r.get("stopped_at")) for r in rows if r["status"] != "ok")
    return {"case": f"track-sections double-track sideslip-mpc, {DRAWS} draws of road mu uniform in "
                    f"[{MU_LOW}, {MU_HIGH}] (seed {SEED}), belief 1.0, estimator friction"
                    + (", sideslip-mpc profile cautious" if cautious else ""),
            "draws": DRAWS, "completed": len(done), "completed_share": len(done) / DRAWS, "not_completed": lost,
            "max_abs_lateral_error_median": float(np.median([r["max_abs_lateral_error"] for r in done])) if done else None,
            "max_abs_lateral_error_max": float(max(r["max_abs_lateral_error"] for r in done)) if done else None,
            "wall_s": round(wall, 1), "jobs": jobs,
            "machine": f"shared, loaded (2 cores, load average {load:.1f} at the start)"}


CORNER_1, CORNER_2 = (53.0, 94.5), 123.5
"""Arc lengths (m) of track-sections' first R 20 m corner (|kappa| above KAPPA_STRAIGHT) and of the next corner's
entry: the straight between is where the speed overshoots."""
WINDUP_MU = (1.0, 0.5149532611561645)
"""Road mu of the windup rows: a dry road, and the sweep's lowest draw (seed 23), which the defaults lose."""
WINDUP_VARIANTS = (("defaults", []), ("compensation none", ['controller.compensation="none"']),
                   ("profile cautious", CAUTIOUS))


def windup() -> dict:
    """The speed's dip and overshoot about the first corner, and what limited the longitudinal command there."""
    rows = []
    for mu in WINDUP_MU:
        for name, ov in WINDUP_VARIANTS:
            cfg = load_config(None, BASE + FRICTION + ov + [f"vehicle.mu={mu}"], parts={"path": PRESETS["track-sections"]})
            r = simulate(cfg, duration=16.0, progress=False, prediction_times=())
            rows.append({"mu": mu, "controller": name, "status": r.metrics["status"], "stopped_at": r.metrics.get("stopped_at"),
                         **longitudinal_limits(r.columns, cfg)})
            print(rows[-1], file=sys.stderr)
    return {"case": "track-sections double-track sideslip-mpc, belief 1.0, estimator friction, first corner "
                    f"(s {CORNER_1[0]:g}-{CORNER_1[1]:g} m) and the straight after it (to {CORNER_2:g} m)", "rows": rows,
            "speed_loop": [speed_loop_overshoot(e0) for e0 in (-1.0, -10.0)]}


def speed_loop_overshoot(e_v0: float, steps: int = 200) -> dict:
    """The upper layer alone (the MPC of the defaults on its own model, eq. 7-8 at beta = 0 on a straight, where the
    speed row is a pure integrator) from a speed error ``e_v0`` (m/s) at zero force: its overshoot as a share of
    ``e_v0`` and the steps its rate bound held (eq. I.36)."""
    cfg = load_config(None, [])
    mp, veh = cfg.mpc, cfg.controller.vehicle
    mpc, x, u = LTVMPC(mp, veh), np.array([0.0, 0.0, e_v0, 0.0]), np.zeros(4)
    e_v, held = [], 0
    for _ in range(steps):
        sol = mpc.solve(x, u, 0.0, cfg.scenario.v_ref, 0.0, cfg.scenario.v_ref, None)
        held += bool(np.any(np.abs(sol.du[:2]) >= mp.dFX_max * mp.T - 1e-9))
        u = sol.u
        x = sol.x_next_nominal
        e_v.append(x[E_V])
    return {"e_v0": e_v0, "overshoot_share": float(max(e_v) / abs(e_v0)), "rate_bound_steps": held,
            "seconds": steps * mp.T}


def longitudinal_limits(c: dict, cfg) -> dict:
    """From a run's columns: min e_v in the first corner, max e_v on the straight after it (m/s), and over both the
    steps whose longitudinal command met a bound: |dFX_cmd| of an axle at eq. 13's dFX_max T (and, to name what
    else DAQP met, |dFY_cmd| at dFY_max T), the command's largest share of the octagon of eq. 12 at the online mu,
    DAQP used (the unconstrained optimum broke a bound), an axle steered at delta_max."""
    s, e_v = c["s_path"], c["e_v"]
    corner, after = (s >= CORNER_1[0]) & (s < CORNER_1[1]), (s >= CORNER_1[1]) & (s < CORNER_2)
    span = np.flatnonzero(corner | after)
    mp, veh = cfg.mpc, cfg.controller.vehicle
    step_max = mp.dFX_max * mp.T
    dfx = np.maximum(np.abs(np.diff(c["FXf_cmd"])), np.abs(np.diff(c["FXr_cmd"])))[span - 1]
    dfy = np.maximum(np.abs(np.diff(c["FYf_cmd"])), np.abs(np.diff(c["FYr_cmd"])))[span - 1]
    fac, occupancy = math.cos(math.pi / 8) if mp.octagon == "inscribed" else 1.0, 0.0
    for ax, load in (("f", veh.Fz_f), ("r", veh.Fz_r)):
        fx, fy = c[f"FX{ax}_cmd"][span], c[f"FY{ax}_cmd"][span]
        faces = [np.abs(math.cos(a) * fx + math.sin(a) * fy) for a in OCTAGON_ANGLES]
        occupancy = max(occupancy, float(np.max(np.max(faces, axis=0) / (c["mu_est"][span] * load * fac))))
    steered = np.maximum(np.abs(c["delta_f"]), np.abs(c["delta_r"]))[span] >= math.radians(mp.delta_max) - 1e-9
    exit_at = int(np.flatnonzero(after)[0])
    return {"e_v_min_corner": float(e_v[corner].min()), "e_v_max_after": float(e_v[after].max()),
            "fx_cmd_at_exit": float(c["FXf_cmd"][exit_at] + c["FXr_cmd"][exit_at]), "steps": int(len(span)),
            "rate_share_max": float(dfx.max() / step_max), "rate_steps": int(np.sum(dfx >= step_max - 1e-6)),
            "lateral_rate_steps": int(np.sum(dfy >= mp.dFY_max * mp.T - 1e-6)),
            "octagon_share_max": occupancy, "daqp_steps": int(np.sum(c["qp_iterations"][span] > 0)),
            "steering_limit_steps": int(np.sum(steered))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="wet,track,circle,unknown")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    parts = set(args.only.split(","))
    data = json.loads(OUT.read_text(encoding="utf-8")) if OUT.is_file() else {}
    if "wet" in parts:
        data["wet"] = wet()
    if "track" in parts:
        data["track"] = track()
    if "circle" in parts:
        data["circle"] = circle()
    if "unknown" in parts:
        data["unknown"] = unknown(args.jobs, True)
    if "windup" in parts:
        data["windup"] = windup()
    if "unknown-estimate" in parts:  # the same sweep on the estimate's mu (the profile's defaults)
        data["unknown_estimate"] = unknown(args.jobs, False)
    tmp = OUT.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    tmp.replace(OUT)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
