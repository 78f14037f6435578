"""Issue 22's friction-limited speed profile cases, driven with ``[path] speed = "auto"`` (docs/paths.md, eq. P1-P7),
the defaults otherwise, both plants, two controllers:

- ``circle9``: a waypoint circle of R 9 m whose file asks 12 m/s (issue 22's acceptance: ok, max |e_d| <= 1 m,
  v <= sqrt(mu g R));
- ``hairpin``: the shipped preset ``hairpin`` (two 6.5 m hairpins, grip everywhere; issue 22 item 7), 40 s.

    PYTHONPATH=src python benchmarks/speed_profile_runs.py [--out benchmarks/results/speed_profile.json]

Each case is planned twice: ``road`` (the defaults: the road's friction circle, no rate bound) and ``controller``
(docs/paths.md, eq. P11-P14: the paper's friction octagon, ``speed_region = "octagon"``, and its force-rate bound
as a jerk, ``speed_jerk = 2 mpc.dFX_max / m`` of the controller's belief, both derived from the config run, not
chosen per case); the controller plan on the double-track plant (the acceptance's), and for the paper's controller
with ``mpc.affine_term = true`` (its option: the model's constant term, docs/paths.md) on both plants; and the
hairpin with the named path profile ``hairpin-grip`` (``plan = "margin"``, docs/paths.md eq. P16-P17: a share of
the octagon and the plan led by a time, a margin for the speed loop's lag, chosen on this case), both controllers,
double-track plant, with the speed loop's first-order lag fitted on the controller plan's first braking (P17).
``--only margin`` reruns those rows alone and keeps the others of ``--out``.

Nothing is tuned: every run is the default config but for the path; a run the controller loses is reported as it
ended (status, time); a refusal (no drift equilibrium) is a result. Per run: how the car's speed followed the plan
(v - v_plan at the car's own arc length s_true), its top speed and the plan's bound sqrt(speed_mu g / |kappa|).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

R, V_FILE, POINTS = 9.0, 12.0, 72
CONTROLLERS = ("paper", "sideslip-mpc")
PLANTS = ("nominal", "double-track")
HAIRPIN_SECONDS = 40.0
AFFINE = "mpc.affine_term=true"


def circle_file(folder: Path) -> Path:
    """A closed waypoint circle of radius R through the origin, tangent to +x, its v column V_FILE."""
    f = folder / "circle9.csv"
    rows = [f"{R * math.sin(a):.9f},{R * (1 - math.cos(a)):.9f},{V_FILE}"
            for a in (2 * math.pi * i / POINTS for i in range(POINTS))]
    f.write_text("x,y,v\n" + "\n".join(rows) + "\n")
    return f


def controller_plan(table: dict, controller: str, plant: str, sets: list[str]) -> dict:
    """``table`` with the plan of the controller's limits (P11-P12), derived from the config it runs with."""
    from driftlab.config import load_config

    cfg = load_config(None, [f'controller.kind="{controller}"', *sets], parts={"path": table, "plant": {"kind": plant}})
    return {**table, "speed_region": "octagon", "speed_jerk": 2.0 * cfg.mpc.dFX_max / cfg.controller.vehicle.m}


MARGIN_PROFILE = "hairpin-grip"


def lag_fit(t, v, v_plan, end: int, taus) -> tuple[float, float]:
    """(P17): the first-order lag tau (s) of v' = (v_plan - v) / tau from v[0] that fits the car's speed ``v``
    (m/s) over the first ``end`` samples best (least RMS, over the grid ``taus``); returns (tau, RMS m/s)."""
    import numpy as np

    dt, best = float(t[1] - t[0]), (float("nan"), float("inf"))
    for tau in taus:
        vh = np.empty(end)
        vh[0] = v[0]
        for i in range(end - 1):
            vh[i + 1] = vh[i] + dt * (v_plan[i] - vh[i]) / tau
        e = float(np.sqrt(np.mean((vh - v[:end]) ** 2)))
        best = (float(tau), e) if e < best[1] else best
    return best


def run(case: str, table: dict, plant: str, controller: str, sets: list[str], plan: str = "road") -> dict:
    import numpy as np

    from driftlab.config import load_config
    from driftlab.errors import ConfigError
    from driftlab.paths import build_path
    from driftlab.paths.kinds import plan_mu
    from driftlab.paths.speed import G
    from driftlab.sim import simulate

    if plan == "controller":
        table = controller_plan(table, controller, plant, sets)
    elif plan == "margin":
        from driftlab.paths import PATHS

        sets = [*sets, *PATHS.profile_sets(table["kind"], MARGIN_PROFILE, section="path")]
    cfg = load_config(None, [f'controller.kind="{controller}"', *sets], parts={"path": table, "plant": {"kind": plant}})
    head = {"case": case, "plan": plan, "plant": plant, "controller": controller, "set": sets,
            "speed_region": cfg.path.params.speed_region, "speed_jerk": cfg.path.params.speed_jerk,
            "speed_share": cfg.path.params.speed_share, "speed_lead": cfg.path.params.speed_lead}
    try:
        r = simulate(cfg, progress=False, prediction_times=())
    except ConfigError as e:  # the controller's own refusal (no equilibrium at this R and v) is a result
        return {**head, "status": "refused", "reason": str(e)}
    m, path = r.metrics, build_path(cfg.path, cfg.controller.vehicle)
    v_plan = np.array([path.v_ref(float(s)) for s in r["s_true"]])
    dv = r["v"] - v_plan
    kappa = max(abs(path.kappa(float(s))) for s in np.linspace(0.0, path.length, 4000))
    lag = {}
    if plan == "controller":  # (P17) the lag the margin plan must make up for, up to the first full curvature
        k_car = np.abs([path.kappa(float(s)) for s in r["s_true"]])
        entry = int(np.argmax(k_car > 0.95 * kappa)) or len(k_car)
        tau, tau_rms = lag_fit(r["t"], r["v"], v_plan, entry, np.arange(0.1, 6.001, 0.05))
        lag = {"lag_tau": tau, "lag_fit_rms": tau_rms, "lag_fit_until": float(r["t"][entry - 1])}
    return {**head, **lag, "status": m["status"], "stopped_at": m.get("stopped_at"),
            "max_abs_lateral_error": m["max_abs_lateral_error"], "rms_lateral_error": m["rms_lateral_error"],
            "v_limit": math.sqrt(plan_mu(cfg.path.params, cfg.controller.vehicle.mu) * G / kappa), "v_max_driven": float(r["v"].max()),
            "v_plan_max": float(v_plan.max()), "v_over_plan_max": float(dv.max()),
            "v_minus_plan_rms": float(np.sqrt(np.mean(dv ** 2))),
            "max_abs_beta_deg": float(np.degrees(np.abs(r["beta"]).max()))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "speed_profile.json"))
    ap.add_argument("--only", choices=("margin",), help="rerun the margin rows alone; keep the other rows of --out")
    args = ap.parse_args(argv)
    import json
    from driftlab.paths import table_for

    with tempfile.TemporaryDirectory() as d:
        circle = {"kind": "waypoints", "file": str(circle_file(Path(d))), "speed": "auto"}
        cases = (("circle9", circle, []), ("hairpin", table_for("hairpin"), [f"scenario.duration={HAIRPIN_SECONDS}"]))
        margin = [run("hairpin", cases[1][1], "double-track", c, cases[1][2], "margin") for c in CONTROLLERS]
        if args.only == "margin":  # with the controller plan's hairpin rows, whose first braking gives the lag (P17)
            lag = {c: run("hairpin", cases[1][1], "double-track", c, cases[1][2], "controller") for c in CONTROLLERS}
            old = json.loads(Path(args.out).read_text())["rows"]
            rows = [lag[r["controller"]] if _is_lag_row(r) else r for r in old if r.get("plan") != "margin"]
            return finish(args.out, rows + margin)
        rows = [run(case, table, plant, c, sets) for case, table, sets in cases for c in CONTROLLERS for plant in PLANTS]
        rows += [run(case, table, "double-track", c, sets, "controller") for case, table, sets in cases
                 for c in CONTROLLERS]
        # the cause of the rest (docs/paths.md): the paper's MPC with its model's affine term (an option of the
        # kind, not a choice per case)
        rows += [run(case, table, plant, "paper", [*sets, AFFINE], "controller") for case, table, sets in cases
                 for plant in PLANTS]
    return finish(args.out, rows + margin)


def _is_lag_row(r: dict) -> bool:
    return (r["case"], r.get("plan"), r["plant"]) == ("hairpin", "controller", "double-track") and AFFINE not in r["set"]


def finish(out: str, rows: list[dict]) -> int:
    from driftlab.results import write_json_atomic

    write_json_atomic(Path(out), {"command": "python benchmarks/speed_profile_runs.py", "radius": R,
                                  "v_file": V_FILE, "hairpin_seconds": HAIRPIN_SECONDS, "rows": rows})
    for r in rows:
        print(r, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
