"""The belief's longitudinal load transfer (``controller.h_cg``, docs/derivations.md eq. 17.1-17.4; not in the paper)
measured on the double-track plant with sideslip-mpc, without (h_cg 0, the static axle loads of the defaults) and
with the plant's own CG height (truth and belief from the same parameters):

- ``hairpin``: the hairpin preset under the named waypoints profile hairpin-grip, path.speed auto, 40 s;
- ``proxy-N``: the racing proxies of benchmarks/racing_proxy.py (seeds 1-3), variant hairpin-grip, one lap;
- ``circle30``: the paper's circle, beta_ref -30 deg, the default duration (RMS, max, steady beta error);
- ``rc-10 nominal`` / ``rc-10 double-track``: benchmarks/vehicles_runs.py's rc-10 case (2 m circle, 2 m/s, beta_ref
  -25 deg), h_cg 0 against the preset's 0.074 m (which sideslip-mpc's belief takes from the preset);
- ``track-mu0.515``: track-sections at road mu 0.515 (the draw issue 23's 40-draw sweep loses under the defaults,
  docs/identification.md), belief 1.0, estimator friction, 100 s.

    PYTHONPATH=src python benchmarks/load_transfer_runs.py [--cases hairpin proxy-1 ...] [--h 0 0.55]
    PYTHONPATH=src python benchmarks/load_transfer_runs.py --only summary

Each run writes its row to benchmarks/rows/load_transfer/ (untracked); ``--only summary`` gathers the rows into
benchmarks/results/load_transfer.json (the block ``load-transfer`` of docs/paths.md). Nothing is tuned: the runs
differ only in controller.h_cg.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
ROWS = HERE / "rows" / "load_transfer"
OUT = HERE / "results" / "load_transfer.json"
BASE = ['controller.kind="sideslip-mpc"']
CASES = ("hairpin", "circle30", "track-mu0.515", "proxy-1", "proxy-2", "proxy-3", "rc-10 nominal", "rc-10 double-track")
TRACK_MU = 0.515
"""The road mu of the track-sections draw the defaults lose in issue 23's sweep (docs/identification.md)."""


RC10 = ['vehicle.preset="rc-10"', "controller.beta_ref=-25", "path.radius=2", "scenario.v_ref=2"]
"""benchmarks/vehicles_runs.py's rc-10 case (issue 22: ok, RMS <= 0.03 m, steady |beta - beta_ref| <= 1 deg)."""


def plant_h_cg(case: str = "") -> float:
    """The CG height of the car of ``case``'s double-track plant, m: the paper car's (the plant's default) or the
    rc-10 preset's (which its sideslip-mpc belief takes, driftlab.vehicles.controller_beliefs)."""
    from driftlab.plants.double_track import DoubleTrackParams
    from driftlab.vehicles import F1TENTH

    return F1TENTH["h_cg"] if case.startswith("rc-10") else DoubleTrackParams().h_cg


def _metrics(r, cfg) -> dict:
    """The row's numbers of one simulated run ``r`` of config ``cfg``; on the double-track plant also the truth's
    largest wheel utilization (|F| / mu F_z per wheel), the steps with a wheel past it, and the least rear axle load
    of the truth and of the belief (eq. 17.1 at eq. 17.2's a_x of the logged commands)."""
    import numpy as np

    from driftlab.models.loads import axle_loads

    m, c = r.metrics, r.columns
    beta = np.degrees(np.asarray(c["beta"]))
    row = {"status": m["status"], "stopped_at": m.get("stopped_at"), "duration": m["duration"],
           "max_abs_lateral_error": m["max_abs_lateral_error"], "rms_lateral_error": m["rms_lateral_error"],
           "steady_beta_error_deg": m.get("steady_beta_error_deg"), "max_abs_beta_deg": float(np.abs(beta).max())}
    if "util_rl" in c:
        util = np.array([np.asarray(c[f"util_{w}"]) for w in ("fl", "fr", "rl", "rr")])
        veh, h = cfg.controller.vehicle, cfg.controller.params.h_cg  # the belief's own (0: static)
        fx = np.asarray(c["FXf_cmd"]) + np.asarray(c["FXr_cmd"])
        ax = np.concatenate(([fx[0]], fx[:-1])) / veh.m  # eq. 17.2: the command held over the step before
        row.update(wheel_util_max=float(util.max()), wheel_util_max_at=["fl", "fr", "rl", "rr"][int(util.max(1).argmax())],
                   steps_past_friction=int((util > 1.0).any(0).sum()), steps=int(util.shape[1]),
                   rear_load_min_truth=float((np.asarray(c["Fz_rl"]) + np.asarray(c["Fz_rr"])).min()),
                   rear_load_min_belief=float(min(axle_loads(veh.m, veh.g, veh.a, veh.b, h, a)[1] for a in ax)),
                   rear_load_static=veh.Fz_r)
    if cfg.estimator.kind == "none":  # the octagon of the belief's own mu (an online estimate moves it)
        row["octagon_share_max"] = _octagon_share(c, cfg)
    return row


def _octagon_share(c, cfg) -> list[float]:
    """The largest share (front, rear) of the friction octagon (eq. 12, on the belief's loads of eq. 17.1-17.2 or
    static) that the MPC's logged commands used over the run."""
    import math

    import numpy as np

    from driftlab.control.mpc import OCTAGON_ANGLES
    from driftlab.models.loads import axle_loads

    veh, h = cfg.controller.vehicle, cfg.controller.params.h_cg
    fx = np.asarray(c["FXf_cmd"]) + np.asarray(c["FXr_cmd"])
    ax = np.concatenate(([fx[0]], fx[:-1])) / veh.m
    loads = np.array([axle_loads(veh.m, veh.g, veh.a, veh.b, h, a) for a in ax])
    fac = math.cos(math.pi / 8.0) if cfg.mpc.octagon == "inscribed" else 1.0
    out = []
    for axle, (kx, ky) in enumerate((("FXf_cmd", "FYf_cmd"), ("FXr_cmd", "FYr_cmd"))):
        X, Y = np.asarray(c[kx]), np.asarray(c[ky])
        face = np.max([np.abs(math.cos(t) * X + math.sin(t) * Y) for t in OCTAGON_ANGLES], axis=0)
        out.append(float(np.max(face / (veh.mu * loads[:, axle] * fac))))
    return out


def run_case(case: str, h: float) -> dict:
    """One run of ``case`` (:data:`CASES`) with ``controller.h_cg`` = ``h`` (m)."""
    from driftlab.config import load_config
    from driftlab.paths import PATHS, PRESETS
    from driftlab.sim import simulate

    sets = [*BASE, f"controller.h_cg={h}"]
    t0 = time.time()
    if case.startswith("proxy-"):
        import racing_proxy as rp

        desc = rp.write_map(int(case.split("-")[1]), HERE / "rows" / "racing_proxy")
        row = rp.drive(desc, "sideslip-mpc", "hairpin-grip", [*rp.variant_sets("hairpin-grip"), f"controller.h_cg={h}"])
        return {"case": case, "h_cg": h, **row, "wall_s": time.time() - t0}
    if case == "hairpin":
        table = PRESETS["hairpin"]
        sets += ["scenario.duration=40", *PATHS.profile_sets("waypoints", "hairpin-grip", section="path")]
    elif case.startswith("rc-10"):
        cfg = load_config(None, [*sets, *RC10, f'plant.kind="{case.split()[1]}"'])
        r = simulate(cfg, progress=False, prediction_times=())
        return {"case": case, "h_cg": h, "set": sets + RC10, **_metrics(r, cfg), "wall_s": time.time() - t0}
    elif case == "circle30":
        table = PRESETS["circle30"]
        sets += ["controller.beta_ref=-30"]
    else:
        table = PRESETS["track-sections"]
        sets += [f"vehicle.mu={TRACK_MU}", "controller.vehicle.mu=1.0", 'estimator.kind="friction"',
                 "scenario.duration=100"]
    cfg = load_config(None, sets, parts={"path": table, "plant": {"kind": "double-track"}})
    r = simulate(cfg, progress=False, prediction_times=())
    return {"case": case, "h_cg": h, "set": sets, **_metrics(r, cfg), "wall_s": time.time() - t0}


def summary() -> int:
    """Gather the rows of :data:`ROWS` into :data:`OUT`."""
    from driftlab.results import write_json_atomic

    import racing_proxy as rp

    rows = [json.loads(p.read_text()) for p in sorted(ROWS.glob("*.json"))]
    rows.sort(key=lambda r: (CASES.index(r["case"]), r["h_cg"]))
    maps = {}
    for r in rows:  # a proxy's worst |e_d| located on its map as designed (as racing_proxy.py does)
        if "worst" in r:
            seed = int(r["case"].split("-")[1])
            maps.setdefault(seed, rp.write_map(seed, HERE / "rows" / "racing_proxy"))
            sec = rp.section_at(maps[seed]["sections"], r["worst"]["s"])
            r["worst"].update(section=sec["kind"], radius=sec["radius"], turn=sec["turn"])
    keep = ("case", "h_cg", "status", "stopped_at", "duration", "lap_time", "max_abs_lateral_error",
            "rms_lateral_error", "steady_beta_error_deg", "max_abs_beta_deg", "worst", "wheel_util_max",
            "wheel_util_max_at", "steps_past_friction", "steps", "rear_load_min_truth", "rear_load_min_belief",
            "rear_load_static", "octagon_share_max", "wall_s")
    write_json_atomic(OUT, {"command": "python benchmarks/load_transfer_runs.py", "plant_h_cg": plant_h_cg(),
                            "rc10_h_cg": plant_h_cg("rc-10"),
                            "track_mu": TRACK_MU, "rows": [{k: r[k] for k in keep if k in r} for r in rows]})
    print(f"-> {OUT} ({len(rows)} rows)")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=CASES)
    ap.add_argument("--h", nargs="+", type=float, default=None, help="controller.h_cg values (default: 0 and the "
                    "plant's own)")
    ap.add_argument("--only", choices=("summary",))
    args = ap.parse_args(argv)
    if args.only == "summary":
        return summary()
    ROWS.mkdir(parents=True, exist_ok=True)
    for case in args.cases:
        for h in args.h if args.h is not None else (0.0, plant_h_cg(case)):
            row = run_case(case, h)
            (ROWS / f"{case.replace(' ', '_')}_h{h:g}.json").write_text(json.dumps(row, indent=1, default=float))
            print(json.dumps({k: row.get(k) for k in ("case", "h_cg", "status", "stopped_at", "max_abs_lateral_error",
                                                       "rms_lateral_error", "wall_s")}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
