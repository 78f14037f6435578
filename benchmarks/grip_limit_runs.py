"""Issue 22's row 4 (circle9 with ``path.speed = "auto"``, the paper's controller, double-track plant): why it is
not met, measured (docs/paths.md, "Row 4: the four-wheel grip limit", eq. G1-G5).

    PYTHONPATH=src python benchmarks/grip_limit_runs.py [--out benchmarks/results/grip_limit.json] [--seconds 30]

- the plant's grip limit on R 9 m: the closed form (G5) and the solved steady corner (bisection on the plant's
  own steady state) at beta -5, 0, 5 deg, against sqrt(mu g R) of the plan and the belief;
- the paper's controller on circle9 with the plan at the four-wheel limit (``path.speed_mu`` = a_y / g of G5:
  derived from the car, not chosen), on both plants, and at 0.8, 0.5, 0.3, 0.2 of the road's mu (the speed's share
  in the error);
- the start: the same plan started on the truth's own steady corner (``plant_equilibrium`` + ``settle``) instead
  of the plan's corner of P5/P15 (the run at 0.8 above is its like-for-like);
- per run, when |beta| first reaches 20 deg (the entry into the drift), when |e_d| is largest and beta then;
- options tried and not offered for row 4 (``OPTIONS``): the MPC's affine term, a belief mu at a_y* / g,
  sideslip-mpc in grip (beta_ref 0), the delivered-lateral saturation; and, as a diagnosis, the controller's steering
  limit beyond the car's (``mpc.delta_max``, both axles; the plant has no angle limit of its own);
- the drift the controller settles into (mean e_d, beta, delta_r, v of the last 5 s): its steady state in the
  controller's model (``equilibrium``) and on the plant (``plant_equilibrium``), and the drifts at sqrt(mu g R)
  (beta -10 to -40 deg).

Runs are ``--seconds`` long (30 s by default, not the path's 100 s: the machine is shared); nothing is tuned.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import speed_profile_runs as spr  # noqa: E402  (the circle9 file and the per-run row)

BETAS = (-5.0, 0.0, 5.0)
SETTLE_MU = 0.8
PLAN_MUS = (SETTLE_MU, 0.5, 0.3, 0.2)
BETA_ENTRY_DEG = 20.0
"""deg: |beta| past this and the car has left the grip corner for the drift (the entry's time per run)."""
FOUR = "four-wheel limit (G5)"
STEER_DIAGNOSIS_DEG = 50.0
"""deg: a steering limit beyond the car's (a diagnosis, not a car): is the rear limit what sets the error?"""
STEER_DIAGNOSIS = f"diagnosis: the steering limit raised to {STEER_DIAGNOSIS_DEG:g}° (not the car)"
OPTIONS = (("the MPC's affine term", ["mpc.affine_term=true"], "0.7"),
           ("belief mu at a_y* / g (the plan from it)", ["controller.vehicle.mu={share}"], None),
           ("sideslip-mpc in grip", ['controller.kind="sideslip-mpc"', "controller.beta_ref=0"], FOUR),
           ("sideslip-mpc in grip", ['controller.kind="sideslip-mpc"', "controller.beta_ref=0"], "0.8"),
           ("saturation delivered-lateral", ['controller.saturation="delivered-lateral"'], FOUR),
           (STEER_DIAGNOSIS, [f"mpc.delta_max={STEER_DIAGNOSIS_DEG:g}"], FOUR))
"""(label, --set overrides, plan: a speed_mu, FOUR or None for the plan from the belief) of the options tried;
{share} is a_y* / (mu g) of (G5) times the road's mu."""
DRIFT_BETAS_DEG = (-10.0, -20.0, -30.0, -40.0)


def config(table: dict, plant: str, sets: list[str]):
    from driftlab.config import load_config

    return load_config(None, ['controller.kind="paper"', *sets], parts={"path": table, "plant": {"kind": plant}})


def entry_times(t, e_d, beta) -> dict:
    """When |beta| first reaches BETA_ENTRY_DEG (s, None if never), when |e_d| is largest (s) and beta then (deg)."""
    import numpy as np

    past = np.flatnonzero(np.degrees(np.abs(beta)) >= BETA_ENTRY_DEG)
    worst = int(np.nanargmax(np.abs(e_d)))
    return {"t_beta_entry": float(t[past[0]]) if past.size else None, "t_max_abs_e_d": float(t[worst]),
            "beta_at_max_abs_e_d_deg": float(np.degrees(beta[worst]))}


def settled_run(table: dict, sets: list[str], seconds: float) -> dict:
    """circle9 on the double-track plant started on the truth's steady corner at the plan's v(0) (beta 0)."""
    import numpy as np

    from driftlab.experiments.plant_equilibrium import plant_equilibrium, settle
    from driftlab.paths import build_path
    from driftlab.sim import build_loop

    cfg = config(table, "double-track", sets)
    path = build_path(cfg.path, cfg.controller.vehicle)
    v0 = path.speed_at(0.0, cfg.scenario.v_ref)
    eq = plant_equilibrium(cfg, 1.0 / abs(path.point(0.0).kappa_r), v0, 0.0)
    loop = build_loop(cfg, path)
    loop.reset()
    settle(loop.plant, eq)
    rows = []
    for _ in range(round(seconds / loop.T)):
        row = loop.step()
        if row is None:
            break
        rows.append((row["t"], row["e_d_true"], row["beta"], row["v"], row["delta_r"]))
    t, e_d, beta, v, delta_r = np.array(rows).T
    late = t >= t[-1] - 5.0
    return {"start": "truth's steady corner", "v0": v0, "start_delta_f_deg": eq["delta_f_deg"],
            "start_delta_r_deg": eq["delta_r_deg"], "start_exists": eq["exists"], "status": loop.status,
            "stopped_at": len(rows) * loop.T if loop.status != "ok" else None,
            "max_abs_lateral_error": float(np.abs(e_d).max()), "max_abs_beta_deg": float(np.degrees(np.abs(beta)).max()),
            "v_max_driven": float(v.max()), "set": sets, "late_e_d": float(e_d[late].mean()),
            "late_beta_deg": float(np.degrees(beta[late].mean())), "late_delta_r_deg": float(np.degrees(delta_r[late].mean())),
            **entry_times(t, e_d, beta)}


def drift_of(cfg, r_run: dict, radius: float, beta_deg: float, v: float) -> dict:
    """The steady drift at (R, v, beta) in the controller's model and on the plant."""
    from driftlab.experiments.equilibrium import equilibrium
    from driftlab.experiments.plant_equilibrium import plant_equilibrium

    belief, truth = equilibrium(cfg, radius, v, beta_deg), plant_equilibrium(cfg, radius, v, beta_deg)
    return {**r_run, "beta_deg": beta_deg, "v": v,
            "belief_exists": bool(belief["exists"]), "belief_reason": belief.get("reason", ""),
            "belief_delta_r_deg": belief.get("delta_r_deg"), "truth_exists": bool(truth["exists"]),
            "truth_reason": truth["reason"], "truth_delta_r_deg": truth["delta_r_deg"],
            "truth_delta_f_deg": truth["delta_f_deg"]}


def run(table: dict, plant: str, sets: list[str], plan_mu: str) -> dict:
    """One run of the paper's controller: its result, and the mean of its last 5 s (the drift it settled into)."""
    import numpy as np

    from driftlab.sim import simulate

    r = simulate(config(table, plant, sets), progress=False, prediction_times=())
    m, late = r.metrics, r["t"] >= r["t"][-1] - 5.0
    v_plan = np.array([r.path.v_ref(float(s)) for s in r["s_true"]])
    return {"plan_mu": plan_mu, "plant": plant, "set": sets, "status": m["status"], "stopped_at": m.get("stopped_at"),
            "max_abs_lateral_error": m["max_abs_lateral_error"], "max_abs_beta_deg": float(np.degrees(np.abs(r["beta"]).max())),
            "v_max_driven": float(r["v"].max()), "v_plan_max": float(v_plan.max()),
            "late_e_d": float(r["e_d_true"][late].mean()), "late_beta_deg": float(np.degrees(r["beta"][late].mean())),
            "late_delta_r_deg": float(np.degrees(r["delta_r"][late].mean())), "late_v": float(r["v"][late].mean()),
            **entry_times(r["t"], r["e_d_true"], r["beta"])}


def option_sets(sets: list[str], plan: str | None, share: str) -> list[str]:
    """The --set overrides of one of OPTIONS: its own, then its plan's speed_mu (none: the plan from the belief)."""
    own = [x.format(share=share) for x in sets]
    if plan is None:
        return own
    return own + [f"path.speed_mu={share if plan == FOUR else plan}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "grip_limit.json"))
    ap.add_argument("--seconds", type=float, default=30.0)
    args = ap.parse_args(argv)
    from driftlab.experiments.grip_limit import grip_limit, solved_grip_limit
    from driftlab.results import write_json_atomic

    with tempfile.TemporaryDirectory() as d:
        table = {"kind": "waypoints", "file": str(spr.circle_file(Path(d))), "speed": "auto"}
        cfg = config(table, "double-track", [])
        limit = grip_limit(cfg, spr.R)
        solved = [solved_grip_limit(cfg, spr.R, b) for b in BETAS]
        dur = f"scenario.duration={args.seconds}"
        share = f"{limit['share_of_mu_g'] * cfg.controller.vehicle.mu:.6f}"
        four = f"path.speed_mu={share}"
        runs = [run(table, plant, [dur, four], FOUR) for plant in spr.PLANTS]
        runs += [run(table, "double-track", [dur, f"path.speed_mu={mu}"], f"{mu:g}") for mu in PLAN_MUS]
        settled = settled_run(table, [dur, f"path.speed_mu={SETTLE_MU}"], args.seconds)
        options = [{"option": label, **run(table, "double-track", [dur, *option_sets(sets, plan, share)],
                                           plan or "the belief's")} for label, sets, plan in OPTIONS]
    drifts = [drift_of(cfg, {"from": f"the four-wheel plan's run, {r['plant']}, last 5 s"}, spr.R, r["late_beta_deg"],
                       r["late_v"]) for r in runs[:2]]
    drifts += [drift_of(cfg, {"from": "sqrt(mu g R), the acceptance's bound"}, spr.R, b, limit["v_mu_g"])
               for b in DRIFT_BETAS_DEG]
    write_json_atomic(Path(args.out), {"command": "python benchmarks/grip_limit_runs.py", "seconds": args.seconds,
                                       "radius": spr.R, "limit": limit, "solved": solved, "runs": runs,
                                       "settled": settled, "drifts": drifts, "options": options})
    print(limit, solved, runs, settled, drifts, options, sep="\n", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
