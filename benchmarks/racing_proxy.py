"""Proxies of issue 22/23's kept-back racing-drift map, and how driftlab drives them (not in the paper; not presets).

The kept-back map is described (issue 22, 23) as: a closed public racing-drift map of about 1.2 km, hairpins of
R 6-7 m, a speed profile in the file of at most 0.55 g, drift sections as the file's ``beta`` column. We cannot
see it, so this script draws a few closed maps of that description from seeds (``generate``) and drives one lap of
each (``run``): sideslip-mpc with its defaults, sideslip-mpc at road mu 0.8 under a belief of 1.0 with the online
estimate (``--estimator friction``), and the paper's controller, all on the double-track plant.

    PYTHONPATH=src python benchmarks/racing_proxy.py [--seeds 1 2 3] [--rows benchmarks/rows/racing_proxy]
        [--out benchmarks/results/racing_proxy.json] [--only generate]

A map (:func:`design`): from the middle of a straight, counter-clockwise overall, corners drawn in turn: hairpins
(R 6-7 m, 150-180 deg) and faster corners (R 15-40 m, 35-120 deg, either direction), straights of 12-120 m
between them (sometimes none between two faster corners: a direct change of direction), every change of
curvature a linear ramp of TRANSITION m centred on the joint (clothoids; each piece keeps its turn, as on the
sample track). The last faster corner's turn closes the heading (2 pi), two straights of different heading are
solved so the map closes, and a map shorter than 1.1 km, longer than 1.3 km, or passing within CLEARANCE m of
itself is drawn again.

Columns: x, y every SPACING m; ``v`` from :func:`driftlab.paths.speed.plan` (docs/paths.md eq. P1-P4: the
friction circle at 0.55 g, lateral and longitudinal together, capped at V_MAX); ``beta`` (deg, docs/paths.md's
convention: the drift in a left turn, mirrored by the controller in a right one, so a drift is negative in
both directions) -20 to -35 deg in about half the faster corners, 0 in hairpins and on straights, ramped in
over the corner's entry clothoid and out over its exit clothoid (the drift follows the curvature's ramp).

Per run (the per-step log of the run): status, max and RMS |e_d| (true), and where the worst |e_d| is (section
kind and its radius, kappa_r, beta_ref, the file's beta, speed v and plan v_ref, beta of the car).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
TRANSITION = 10.0
"""Arc length of each curvature ramp, m (as the sample track and the hairpin preset)."""
SPACING = 1.0
"""Waypoint spacing, m."""
A_LAT = 0.55
"""The plan's friction circle, g (the map's description: a speed profile of at most 0.55 g)."""
V_MAX = 22.0
"""The plan's cap on the straights, m/s."""
CLEARANCE = 15.0
"""Least distance (m) between two parts of a map more than 80 m of arc apart."""
LENGTH_RANGE = (1100.0, 1300.0)
"""Lap length accepted, m (the description: about 1.2 km)."""
G = 9.81
_UNKNOWN_MU = ["vehicle.mu=0.8", "controller.vehicle.mu=1.0", 'estimator.kind="friction"']
RUNS = {"sideslip-mpc": ("sideslip-mpc", [], None),
        "sideslip-mpc mu 0.8 friction": ("sideslip-mpc", _UNKNOWN_MU, None),
        "paper": ("paper", [], None),
        "sideslip-mpc, profile terminal": ("sideslip-mpc", [], "terminal"),
        "sideslip-mpc mu 0.8 friction, profile terminal": ("sideslip-mpc", _UNKNOWN_MU, "terminal")}
"""Label: (controller kind, --set values, the kind's named profile or None). The road's mu is 1.0 (the default)
unless set. Profile ``terminal`` (mpc.terminal_cost = "dare", docs/derivations.md section 18) was built for issue
23's friction sweep, not on these maps."""


def draw_corners(rng) -> list[dict]:
    """The corners of one map in driving order: kind, radius (m), signed turn (rad), the drift asked (deg, 0 grip),
    and the straight before it (m)."""
    n_hair, n_fast = int(rng.integers(3, 5)), int(rng.integers(7, 10))
    kinds = ["hairpin"] * n_hair + ["fast"] * n_fast
    rng.shuffle(kinds)
    corners, heading = [], 0.0
    for i, kind in enumerate(kinds):
        if kind == "hairpin":
            c = {"kind": kind, "radius": float(rng.uniform(6.0, 7.0)), "turn": math.radians(rng.uniform(150.0, 180.0))}
        else:
            c = {"kind": kind, "radius": float(rng.uniform(15.0, 40.0)), "turn": math.radians(rng.uniform(35.0, 120.0))}
        # mostly the direction that keeps the heading near a steady 2 pi over the lap, sometimes the other
        target = 2.0 * math.pi * (i + 1) / len(kinds)
        toward = 1.0 if abs(heading + c["turn"] - target) < abs(heading - c["turn"] - target) else -1.0
        c["turn"] = float(c["turn"] * (toward if rng.random() < 0.75 else -toward))
        heading += c["turn"]
        c["beta"] = float(-rng.uniform(20.0, 35.0)) if kind == "fast" and rng.random() < 0.55 else 0.0
        direct = kind == "fast" and i > 0 and kinds[i - 1] == "fast" and rng.random() < 0.2
        c["straight"] = 0.0 if direct else float(rng.uniform(12.0, 120.0))
        corners.append(c)
    return corners


def pieces_of(corners: list[dict], main_straight: float) -> list[tuple[str, float, float, float]]:
    """(kind, length m, curvature 1/m, beta deg) of each piece from the middle of the main straight."""
    pcs = [("straight", 0.5 * main_straight, 0.0, 0.0)]
    for c in corners:
        if c["straight"] > 0.0 and len(pcs) > 1:
            pcs.append(("straight", c["straight"], 0.0, 0.0))
        pcs.append((c["kind"], c["radius"] * abs(c["turn"]), math.copysign(1.0 / c["radius"], c["turn"]), c["beta"]))
    pcs.append(("straight", 0.5 * main_straight, 0.0, 0.0))
    return pcs


def knots(pcs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knots (s m, kappa 1/m, beta deg) of the piecewise-linear curvature and drift: a ramp of TRANSITION centred on
    each joint, the drift ramped with it."""
    s, k, b = [0.0], [pcs[0][2]], [pcs[0][3]]
    at = 0.0
    for (_, length, k0, b0), (_, _, k1, b1) in zip(pcs[:-1], pcs[1:]):
        at += length
        s += [at - 0.5 * TRANSITION, at + 0.5 * TRANSITION]
        k += [k0, k1]
        b += [b0, b1]
    at += pcs[-1][1]
    return np.array(s + [at]), np.array(k + [pcs[-1][2]]), np.array(b + [pcs[-1][3]])


def trace(s_k: np.ndarray, k_k: np.ndarray, ds: float = 0.05) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(s, x, y) of the curve of piecewise-linear curvature (heading by the trapezoid rule, exact; position by the
    mean heading of each cell), from the origin heading +x."""
    s = np.unique(np.concatenate((np.arange(0.0, s_k[-1], ds), s_k)))
    kappa = np.interp(s, s_k, k_k)
    psi = np.concatenate(([0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * np.diff(s))))
    mid = 0.5 * (psi[1:] + psi[:-1])
    x = np.concatenate(([0.0], np.cumsum(np.cos(mid) * np.diff(s))))
    y = np.concatenate(([0.0], np.cumsum(np.sin(mid) * np.diff(s))))
    return s, x, y


def close_map(corners: list[dict], main: float):
    """The corners with the heading closed by the last faster corner's turn and the position by the main straight
    and the straight of the most different heading; None where that fails."""
    fast = [i for i, c in enumerate(corners) if c["kind"] == "fast"]
    rest = 2.0 * math.pi - sum(c["turn"] for i, c in enumerate(corners) if i != fast[-1])
    if not math.radians(30.0) <= abs(rest) <= math.radians(140.0):
        return None
    corners[fast[-1]]["turn"] = rest
    heading, headings = 0.0, []
    for c in corners:
        headings.append(heading)  # the heading of the straight before corner i
        heading += c["turn"]
    cand = [i for i, c in enumerate(corners) if c["straight"] > 0.0 and i > 0]
    j = max(cand, key=lambda i: abs(math.sin(headings[i])))
    if abs(math.sin(headings[j])) < 0.5:
        return None
    a = np.array([[1.0, math.cos(headings[j])], [0.0, math.sin(headings[j])]])
    for _ in range(3):  # the end moves by d_main (1, 0) + d_j (cos h_j, sin h_j): solve for the end at the origin
        s_k, k_k, _ = knots(pieces_of(corners, main))
        _, x, y = trace(s_k, k_k, 0.25)
        d_main, d_j = np.linalg.solve(a, [-x[-1], -y[-1]])
        main += d_main
        corners[j]["straight"] += d_j
    if main < 80.0 or corners[j]["straight"] < 12.0:
        return None
    return corners, main


def design(seed: int, tries: int = 20000):
    """(pieces, lap length m) of the map of ``seed``: drawn until it closes within LENGTH_RANGE and CLEARANCE."""
    rng = np.random.default_rng(seed)
    for _ in range(tries):
        got = close_map(draw_corners(rng), float(rng.uniform(120.0, 220.0)))
        if got is None:
            continue
        pcs = pieces_of(*got)
        s_k, k_k, _ = knots(pcs)
        s, x, y = trace(s_k, k_k, 0.25)
        if not LENGTH_RANGE[0] <= s[-1] <= LENGTH_RANGE[1] or math.hypot(x[-1], y[-1]) > 1e-3:
            continue
        if clear(s, x, y):
            return pcs, float(s[-1])
    raise RuntimeError(f"seed {seed}: no map within {tries} draws")


def clear(s, x, y) -> bool:
    """No two points more than 80 m of arc apart (around the lap) within CLEARANCE m."""
    i = np.arange(0, len(s), 8)  # every 2 m
    p = np.column_stack((x[i], y[i]))
    d = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))
    gap = np.abs(s[i][:, None] - s[i][None, :])
    gap = np.minimum(gap, s[-1] - gap)
    return bool(np.all(d[gap > 80.0] > CLEARANCE))


def write_map(seed: int, folder: Path) -> dict:
    """Write the map of ``seed`` as ``folder/racing-proxy-SEED.csv`` (x, y, v, beta); return its description."""
    from driftlab.paths.base import CurvaturePath
    from driftlab.paths.speed import plan

    pcs, length = design(seed)
    s_k, k_k, b_k = knots(pcs)
    path = CurvaturePath(f"racing-proxy-{seed}", 100.0, lambda x: float(np.interp(x, s_k, k_k)), length,
                         closed=True, knots=s_k)
    prof = plan(path, lambda s: V_MAX, 1.0, A_LAT, 0.0, 0.0, length)
    n = int(round(length / SPACING))
    s = length * np.arange(n) / n
    pts = [path._point_on(si) for si in s]
    v = np.array([prof.at(si) for si in s])
    beta = np.interp(s, s_k, b_k)
    mm = lambda q: f"{round(float(q), 3) + 0.0:.3f}"  # noqa: E731 - "+ 0.0": no "-0.000"
    rows = [f"{mm(p.x)},{mm(p.y)},{v[i]:.3f},{beta[i] + 0.0:.2f}" for i, p in enumerate(pts)]
    folder.mkdir(parents=True, exist_ok=True)
    f = folder / f"racing-proxy-{seed}.csv"
    head = [f"# racing-drift proxy, seed {seed} (benchmarks/racing_proxy.py; not a preset): closed, lap {length:.1f} m,",
            f"# v: friction-limited plan at {A_LAT} g (driftlab.paths.speed.plan, cap {V_MAX} m/s); beta: deg, "
            "in a left turn (mirrored in a right one).", "x,y,v,beta"]
    f.write_text("\n".join(head + rows) + "\n", encoding="utf-8")
    ends = np.cumsum([p[1] for p in pcs])
    sections = [{"kind": kind, "s_start": float(e - ln), "s_end": float(e), "radius": (1.0 / abs(k) if k else None),
                 "turn": ("left" if k > 0 else "right" if k < 0 else None), "beta": b}
                for (kind, ln, k, b), e in zip(pcs, ends)]
    lap_time = float(np.sum(SPACING / v))
    return {"seed": seed, "file": str(f), "length": length, "lap_time": lap_time, "sections": sections,
            "hairpins": sum(x["kind"] == "hairpin" for x in sections),
            "drift_corners": sum(x["beta"] != 0.0 for x in sections),
            "v_min": float(v.min()), "v_max": float(v.max()),
            "a_lat_max_g": float(np.max(v ** 2 * np.abs(path.kappa_ahead(0.0, s))) / G)}


def section_at(sections: list[dict], s: float) -> dict:
    """The designed section (kind, radius, turn, beta) at arc length ``s`` of a lap, m; within half a TRANSITION of a
    joint, the ramp between two pieces (kind "A -> B", the curved piece's radius, turn and beta)."""
    i = next((k for k, x in enumerate(sections) if x["s_start"] <= s < x["s_end"]), len(sections) - 1)
    here = sections[i]
    for j in (i - 1, i + 1):
        if 0 <= j < len(sections):
            a, b = (sections[j], here) if j < i else (here, sections[j])
            if abs(s - a["s_end"]) <= 0.5 * TRANSITION:
                curved = a if a["radius"] and (not b["radius"] or a["radius"] < b["radius"]) else b
                return {**curved, "kind": f"{a['kind']} -> {b['kind']}"}
    return here


def drive(desc: dict, label: str, variant: str, sets: list[str]) -> dict:
    """One lap of the map ``desc`` (:func:`write_map`) under the run ``label`` of RUNS with ``sets`` (the variant's),
    double-track plant: status, max/RMS |e_d| and where the worst |e_d| is."""
    from driftlab.config import load_config
    from driftlab.errors import ConfigError
    from driftlab.sim import simulate

    from driftlab.control import profile_sets

    kind, run_sets, profile = RUNS[label]
    run_sets = [*(profile_sets(kind, profile) if profile else []), *run_sets]
    # the file's lap time, longer under a plan of its own (a share of the road, a lead: VARIANTS)
    duration = math.ceil(desc["lap_time"] * (1.5 if any(x.startswith("path.speed=") for x in sets) else 1.05) + 2.0)
    table = {"kind": "waypoints", "file": desc["file"]}
    cfg = load_config(None, [f'controller.kind="{kind}"', f"scenario.duration={duration}", *run_sets, *sets],
                      parts={"path": table, "plant": {"kind": "double-track"}})
    head = {"seed": desc["seed"], "run": label, "variant": variant, "set": sets, "duration": duration}
    try:
        r = simulate(cfg, progress=False, prediction_times=())
    except ConfigError as e:  # a refusal before the run is a result
        return {**head, "status": "refused", "reason": str(e)}
    m = r.metrics
    lap = r["s_true"] < desc["length"]  # the first lap's steps
    e = np.abs(r["e_d_true"][lap])
    i = int(np.argmax(e))
    s_lap = float(r["s_true"][i]) % desc["length"]
    lap_done = not lap.all()
    worst = {"t": float(r["t"][i]), "s": s_lap, "kappa_r": float(r["kappa_r"][i]),
             "beta_ref_deg": float(np.degrees(r["beta_ref"][i])) if "beta_ref" in r.columns else None,
             "beta_deg": float(np.degrees(r["beta"][i])), "v": float(r["v"][i]), "v_ref": float(r["v"][i] - r["e_v"][i])}
    lap_time = float(r["t"][np.argmin(lap)]) if lap_done else None
    return {**head, "status": m["status"], "stopped_at": m.get("stopped_at"), "lap_completed": lap_done,
            "lap_time": lap_time,
            "max_abs_lateral_error": float(e.max()), "rms_lateral_error": float(np.sqrt(np.mean(e ** 2))),
            "max_abs_beta_deg": float(np.degrees(np.abs(r["beta"]).max())), "worst": worst}


VARIANTS = ("defaults", "hairpin-grip")
"""defaults: the file's v and beta as given; hairpin-grip: the file's v as the cap of the plan of the named
waypoints profile (docs/paths.md P11-P18, chosen on the hairpin preset), path.speed = "auto"."""


BEFORE = ("hairpin-grip before P18", "225ef18")
"""The label of the rows of variant hairpin-grip run at the commit before docs/paths.md's (P18) (the lead's
window alone), kept in the results as they were measured (``--runs sideslip-mpc`` there)."""


def variant_sets(name: str) -> list[str]:
    """The --set values of the variant ``name`` on top of every run's."""
    if name == "defaults":
        return []
    from driftlab.paths import PATHS

    return ['path.speed="auto"', *PATHS.profile_sets("waypoints", name, section="path")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--rows", default=str(HERE / "rows" / "racing_proxy"))
    ap.add_argument("--out", default=str(HERE / "results" / "racing_proxy.json"))
    ap.add_argument("--runs", nargs="+", default=list(RUNS), choices=list(RUNS))
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    ap.add_argument("--only", choices=("generate", "merge"), help="generate: write the maps and stop; merge: run "
                    "nothing, add --before's rows and locate every row's worst |e_d| on the maps again")
    ap.add_argument("--before", help=f"a results file of this script run at {BEFORE[1]}: its rows join --out as "
                    f"variant '{BEFORE[0]}'")
    args = ap.parse_args(argv)
    rows_dir = Path(args.rows)
    maps = [write_map(seed, rows_dir) for seed in args.seeds]
    (rows_dir / "maps.json").write_text(json.dumps(maps, indent=1))
    if args.only == "generate":
        return 0
    out = Path(args.out)
    old = json.loads(out.read_text())["rows"] if out.exists() else []
    rows = []
    if args.before:
        rows += [{**r, "variant": BEFORE[0]} for r in json.loads(Path(args.before).read_text())["rows"]]
    for desc in maps if args.only != "merge" else ():
        for variant in args.variants:
            for label in args.runs:
                row = drive(desc, label, variant, variant_sets(variant))
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    keep = [r for r in old if (r["seed"], r["run"], r["variant"]) not in {(x["seed"], x["run"], x["variant"]) for x in rows}]
    by_seed = {m["seed"]: m for m in maps}
    for r in keep + rows:  # where the worst |e_d| is, on the map as designed (ramps included)
        if "worst" in r and r["seed"] in by_seed:
            sec = section_at(by_seed[r["seed"]]["sections"], r["worst"]["s"])
            r["worst"].update(section=sec["kind"], radius=sec["radius"], turn=sec["turn"], section_beta=sec["beta"])
    from driftlab.results import write_json_atomic

    summary = [{k: m[k] for k in ("seed", "length", "lap_time", "hairpins", "drift_corners", "v_min", "v_max",
                                  "a_lat_max_g")} for m in maps]
    write_json_atomic(out, {"command": "python benchmarks/racing_proxy.py", "maps": summary, "before_label": BEFORE[0],
                            "before_commit": BEFORE[1], "rows": keep + rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
