"""mpc.terminal_cost measured beside the defaults (docs/derivations.md section 18; not in the paper).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/terminal_cost_runs.py [--only straight,track,circle,sweep]
        [--sweep-kinds dare] [--jobs 2]

- ``straight``: the MPC alone on its own model on a straight from e_v -1 m/s at zero force (as block windup),
  beside the explicit condensing of the subsystem (e_v, F_X) and its LQR (eq. 18.7-18.9): overshoot share.
- ``track``: track-sections, double-track, sideslip-mpc, belief 1.0, estimator friction, 16 s, at road mu 1.0 and the
  sweep's draw 0.515 (block windup's setup): the speed's dip in the first corner and its overshoot after it.
- ``circle``: circle30, double-track, sideslip-mpc beta_ref -30 deg (80 s): ok, RMS, max, steady |beta - beta_ref|,
  against issue 23's bounds (RMS <= 0.08 m, max <= 0.5 m).
- ``sweep``: issue 23's friction-unknown sweep on the defaults' estimate (identification_runs.py --only
  unknown-estimate: 40 draws of road mu in [0.5, 1.0], seed 23) with each kind of ``--sweep-kinds``.

Per run: the DARE's wall time per step (terminal_seconds / steps) and the controller's median step (machine shared:
a figure of load). Writes benchmarks/results/terminal_cost.json (the parts run replace theirs); the per-draw rows
go to benchmarks/rows/terminal_cost_sweep_KIND.json (untracked). Rendered by benchmarks/readme_tables.py, block
``terminal-cost`` (docs/derivations.md).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from identification_runs import (  # noqa: E402
    BASE, CORNER_1, CORNER_2, DRAWS, FRICTION, MU_HIGH, MU_LOW, SEED, WINDUP_MU, longitudinal_limits, summarize,
)

from driftlab.config import MPCParams, VehicleParams, config_to_dict, load_config  # noqa: E402
from driftlab.control.mpc import LTVMPC  # noqa: E402
from driftlab.control.terminal import speed_loop  # noqa: E402
from driftlab.models.tracking import E_V  # noqa: E402
from driftlab.paths import PRESETS  # noqa: E402
from driftlab.results import write_json_atomic  # noqa: E402
from driftlab.sim import simulate  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "terminal_cost.json"
ROWS = ROOT / "benchmarks" / "rows"
KINDS = ("none", "dare", "dare-nc")


def overrides(kind: str) -> list[str]:
    return [] if kind == "none" else [f'mpc.terminal_cost="{kind}"']


def timing(r) -> dict:
    m = r.metrics
    steps = max(1, len(r.columns["t"]))
    return {"controller_step_us_median": m.get("controller_step_us_median"),
            "dare_us_per_step": None if "terminal_seconds" not in m else 1e6 * m["terminal_seconds"] / steps,
            "terminal_failures": m.get("terminal_failures")}


def straight() -> dict:
    """The kernel's closed loop from e_v -1 m/s (block windup's) beside eq. 18.7-18.9's explicit gains."""
    mp0, veh = MPCParams(), VehicleParams()
    rows = []
    for kind, nc in (("none", mp0.Nc), ("dare", mp0.Nc), ("dare-nc", mp0.Nc), ("dare", mp0.Np)):
        mp = MPCParams(terminal_cost=kind, Nc=nc)
        mpc, x, u, e_v = LTVMPC(mp, veh), np.array([0.0, 0.0, -1.0, 0.0]), np.zeros(4), []
        for k in range(200):
            if k == 1:  # the first step's loading of the compiled kernels left out of the timing
                t0, dare0 = time.perf_counter(), mpc.terminal_seconds
            sol = mpc.solve(x, u, 0.0, 10.0, 0.0, 10.0, None)
            u, x = sol.u, sol.x_next_nominal
            e_v.append(x[E_V])
        wall, dare = time.perf_counter() - t0, mpc.terminal_seconds - dare0
        ex = speed_loop(mp.T, veh.m, mp.Q[E_V], tuple(mp.R[:2]), mp.Np, nc, kind)
        rows.append({"terminal_cost": kind, "Np": mp.Np, "Nc": nc, "overshoot_share": max(0.0, float(max(e_v))),
                     "explicit_overshoot_share": max(0.0, ex["mpc"]["overshoot"]), "explicit_gain": ex["mpc"]["gain"],
                     "poles": [[p.real, p.imag] for p in ex["mpc"]["poles"]],
                     "lqr_overshoot_share": ex["lqr"]["overshoot"], "lqr_gain": ex["lqr"]["gain"],
                     "daqp_steps": mpc.qp_routes["daqp"], "step_us": 1e6 * wall / 199,
                     "dare_us": 1e6 * dare / 199})
        print(rows[-1], file=sys.stderr)
    return {"case": "the MPC alone on its own model, straight, beta 0, from e_v -1 m/s at zero force, 10 s", "rows": rows}


def track() -> dict:
    rows = []
    for mu in WINDUP_MU:
        for kind in KINDS:
            cfg = load_config(None, BASE + FRICTION + overrides(kind) + [f"vehicle.mu={mu}"],
                              parts={"path": PRESETS["track-sections"]})
            r = simulate(cfg, duration=16.0, progress=False, prediction_times=())
            lim = longitudinal_limits(r.columns, cfg)
            rows.append({"mu": mu, "terminal_cost": kind, "status": r.metrics["status"],
                         "stopped_at": r.metrics.get("stopped_at"), "e_v_min_corner": lim["e_v_min_corner"],
                         "e_v_max_after": lim["e_v_max_after"], "rate_steps": lim["rate_steps"],
                         "daqp_steps": lim["daqp_steps"],
                         "max_abs_lateral_error": r.metrics.get("max_abs_lateral_error"), **timing(r)})
            print(rows[-1], file=sys.stderr)
    return {"case": "track-sections double-track sideslip-mpc, belief 1.0, estimator friction, 16 s; first corner "
                    f"s {CORNER_1[0]:g}-{CORNER_1[1]:g} m, the straight after it to {CORNER_2:g} m", "rows": rows}


def circle() -> dict:
    rows = []
    for kind in KINDS:
        r = simulate(load_config(None, BASE + overrides(kind)), progress=False, prediction_times=())
        rows.append({"terminal_cost": kind, **summarize(r), **timing(r)})
        print(rows[-1], file=sys.stderr)
    return {"case": "circle30 double-track sideslip-mpc beta_ref -30 deg, road mu 1.0, belief 1.0, 80 s", "rows": rows,
            "bounds": {"rms": 0.08, "max": 0.5}}


def dare_us_per_step(rows: list[dict], T: float) -> float | None:
    """The DARE's wall time per controller step over all the draws' steps (duration / T each; machine shared)."""
    steps = sum(round(float(r["duration"]) / T) for r in rows if r.get("duration"))
    secs = [float(r["terminal_seconds"]) for r in rows if r.get("terminal_seconds") is not None]
    return 1e6 * sum(secs) / steps if secs and steps else None


def sweep_kind(kind: str, jobs: int) -> dict:
    from driftlab.sweep import monte_carlo_runs, sweep

    cfg = load_config(None, BASE + FRICTION + overrides(kind), parts={"path": PRESETS["track-sections"]})
    runs = monte_carlo_runs(DRAWS, SEED, [("vehicle.mu", MU_LOW, MU_HIGH, float)])
    load, t0 = os.getloadavg()[0], time.time()
    rows, _ = sweep(config_to_dict(cfg), runs, jobs)
    wall = time.time() - t0
    ROWS.mkdir(exist_ok=True)
    (ROWS / f"terminal_cost_sweep_{kind}.json").write_text(json.dumps(rows, indent=1, default=str), encoding="utf-8")
    done = [r for r in rows if r["status"] == "ok"]
    lost = sorted((round(r["vehicle.mu"], 3), r["status"], r.get("stopped_at")) for r in rows if r["status"] != "ok")
    return {"terminal_cost": kind, "draws": DRAWS, "completed": len(done), "not_completed": lost,
            "max_abs_lateral_error_median": float(np.median([r["max_abs_lateral_error"] for r in done])) if done else None,
            "max_abs_lateral_error_max": float(max(r["max_abs_lateral_error"] for r in done)) if done else None,
            "rms_lateral_error_median": float(np.median([r["rms_lateral_error"] for r in done])) if done else None,
            "rms_lateral_error_max": float(max(r["rms_lateral_error"] for r in done)) if done else None,
            "dare_us_per_step": dare_us_per_step(rows, cfg.mpc.T),
            "terminal_failures": sum(int(r.get("terminal_failures") or 0) for r in rows),
            "wall_s": round(wall, 1), "jobs": jobs, "machine": f"shared (2 cores, load average {load:.1f} at the start)"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="straight,track,circle")
    ap.add_argument("--sweep-kinds", default="dare")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    parts = set(args.only.split(","))
    data = json.loads(OUT.read_text(encoding="utf-8")) if OUT.is_file() else {}
    for name, fn in (("straight", straight), ("track", track), ("circle", circle)):
        if name in parts:
            data[name] = fn()
    if "sweep" in parts:
        data.setdefault("sweep", {"case": f"track-sections double-track sideslip-mpc, {DRAWS} draws of road mu uniform "
                                          f"in [{MU_LOW}, {MU_HIGH}] (seed {SEED}), belief 1.0, estimator friction "
                                          "(the defaults' estimate: identification_runs.py --only unknown-estimate)",
                                  "kinds": {}})
        for kind in args.sweep_kinds.split(","):
            data["sweep"]["kinds"][kind] = sweep_kind(kind, args.jobs)
            print(data["sweep"]["kinds"][kind], file=sys.stderr)
    data["controller_step_T_s"] = MPCParams().T  # the real-time budget the DARE's time per step is read against
    write_json_atomic(OUT, data)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
