"""Issue 10's acceptance table, measured: the sideslip-reference MPC beside the paper's controller.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/sideslip_runs.py [--only circle,exit,exit-friction,figure8,paper4,equilibrium]

The Monte Carlo of issue 10 is benchmarks/robustness.py's (docs/robustness.md).

Double-track plant, controller belief at the nominal values (road mu set on the truth only).
Writes benchmarks/results/sideslip_runs.json. The figure-8 is the registered path kind ``figure8``
(two tangent circles of radius R, the curvature ramped linearly over 4 m at each switch, driven
from the crossing); ``figure8_local`` is the earlier local test path, kept to measure the start
that differs (it starts at full curvature, a curvature step at s = 0).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from driftlab.config import load_config
from driftlab.paths.base import CurvaturePath
from driftlab.paths.kinds import figure8_lobe
from driftlab.sim import build_loop, simulate

OUT = Path(__file__).resolve().parent / "results" / "sideslip_runs.json"
DT = ['plant.kind="double-track"']
SIDESLIP = ['controller.kind="sideslip-mpc"']
RAMP = 4.0
"""Length of the curvature ramp at each switch of the figure-8, m."""


def profile(name: str) -> list[str]:
    """A named sideslip-mpc profile as --set overrides (the registry's, one owner)."""
    from driftlab.control import profile_sets

    return profile_sets("sideslip-mpc", name)


def figure8(radius: float, laps: float) -> tuple[list[str], list[float]]:
    """The registered ``figure8`` kind (R ``radius``, the curvature reversed over RAMP m): its [path] overrides and
    the arc lengths of its switches over ``laps`` figure-8 laps. Its lobe is 2 pi R to 3 mm; unlike
    :func:`figure8_local` the start, at the crossing, has half a switch's ramp (kappa from 0 to 1/R over RAMP/2)."""
    _, lobe = figure8_lobe(radius, RAMP)
    sets = ['path.kind="figure8"', f"path.radius={radius}", f"path.transition={RAMP}"]
    return sets, [j * lobe for j in range(1, int(2 * laps) + 1)]


def figure8_local(radius: float, laps: float) -> CurvaturePath:
    """Two tangent circles driven as a figure-8 from the crossing: CCW circle, then CW, ...; kappa
    ramped linearly over RAMP m centred on each switch (the first circle starts at full curvature)."""
    lap = 2.0 * math.pi * radius  # one circle; a figure-8 lap is two

    def kappa(s: float) -> float:
        k = 1.0 / radius
        i = round(s / lap)  # the nearest switch
        if i >= 1 and abs(s - i * lap) < 0.5 * RAMP:
            before = k if (i - 1) % 2 == 0 else -k
            return before - 2.0 * before * (s - i * lap + 0.5 * RAMP) / RAMP
        return k if int(s // lap) % 2 == 0 else -k

    p = CurvaturePath(f"figure8-R{radius:g}", 0.0, kappa, length=2.0 * lap * laps + 20.0, ds=0.05)
    p.switches = [j * lap for j in range(1, int(2 * laps) + 1)]
    return p


def run_on(cfg, path, duration):
    """A closed loop on ``path`` (None: the config's [path]; else one built here that the registries do not know)."""
    cfg = cfg.replace(scenario=dataclasses.replace(cfg.scenario, duration=float(duration)))
    return build_loop(cfg, path).run(duration, prediction_times=(), config=cfg)


METRIC_KEYS = ("status", "stopped_at", "max_abs_lateral_error", "rms_lateral_error", "steady_state_lateral_error",
               "steady_sideslip_deg", "failed_steps", "qp_soft_solves", "nr_nonconverged", "steady_beta_error_deg",
               "mean_abs_beta_error_outside_reversals_deg", "beta_reversals")
"""What a row takes from the run's metrics.json as it is (beta's errors: driftlab.sim.beta_reference_metrics)."""


def summarize(res, reversal_times=()) -> dict:
    """The run's metrics (METRIC_KEYS) and, with the times the car passed the path's switches, how many of them the
    vehicle's drift reversed at (:func:`drift_reversals`) and the largest |beta - beta_ref|."""
    c, m = res.columns, res.metrics
    out = {k: m.get(k) for k in METRIC_KEYS if k in m}
    if len(c["t"]) and "beta_ref" in c and reversal_times:
        out["drift_reversals"] = drift_reversals(c, reversal_times, math.radians(abs(res.config.controller.params.beta_ref)))
        out["max_abs_beta_err_deg"] = float(np.max(np.abs(np.degrees(c["beta"] - c["beta_ref"]))))
    return out


def drift_reversals(c: dict, switch_times, beta_star: float, before=(-1.5, -0.5), after=(1.5, 2.5)) -> int:
    """How many of the path's switches (times, s) the vehicle's drift reversed at: its mean beta over ``before`` and
    over ``after`` the switch (s) of opposite signs, each at least half the commanded drift ``beta_star`` (rad)."""
    t, beta = c["t"], c["beta"]
    n = 0
    for ts in switch_times:
        pre = beta[(t >= ts + before[0]) & (t < ts + before[1])]
        post = beta[(t >= ts + after[0]) & (t < ts + after[1])]
        if len(pre) and len(post):
            b0, b1 = float(np.mean(pre)), float(np.mean(post))
            n += b0 * b1 < 0.0 and min(abs(b0), abs(b1)) >= 0.5 * beta_star
    return n


def reversal_times(res, switches):
    s, t = res.columns["s_path"], res.columns["t"]
    return [float(t[np.argmax(s >= sw)]) for sw in switches if len(s) and s[-1] >= sw]


ENTRY_VARIANTS = (("", []), (", allocation_midstep false", ["controller.allocation_midstep=false"]),
                  (" profile entry", profile("entry")), (", tail_feedforward", ["controller.tail_feedforward=true"]))
"""The defaults; the lower layer on the measurement (the default before allocation_midstep became one); the
entry that waits for the turn-in."""


def cases_circle_spiral():
    rows = []
    for path, dur in (("circle", 80.0), ("spiral", 60.0)):
        mus = (1.0, 0.6) if path == "circle" else (1.0, 0.8)
        for mu in mus:
            road = [f'path.kind="{path}"', f"vehicle.mu={mu}", "controller.vehicle.mu=1.0"]
            r = simulate(load_config(None, DT + road), duration=dur, prediction_times=())
            rows.append({"case": f"{path} mu {mu}", "controller": "paper", **summarize(r)})
            betas = (-20.0, -30.0) if path == "circle" else (-30.0,)
            for b in betas:
                for name, ov in ENTRY_VARIANTS:
                    r = simulate(load_config(None, DT + road + SIDESLIP + [f"controller.beta_ref={b}"] + ov), duration=dur,
                                 prediction_times=())
                    rows.append({"case": f"{path} mu {mu}", "controller": f"sideslip-mpc beta_ref {b:g}{name}",
                                 **summarize(r), **entry_and_laps(r)})
                    print(rows[-1], file=sys.stderr)
            if path == "circle":  # the same start in grip: how much of the entry error is not the drift's
                r = simulate(load_config(None, DT + road + SIDESLIP + ["controller.beta_ref=0", "controller.check_equilibrium=false"]),
                             duration=dur, prediction_times=())
                rows.append({"case": f"{path} mu {mu}", "controller": "sideslip-mpc beta_ref 0 (grip)",
                             **summarize(r), **entry_and_laps(r)})
    return rows


EXIT_SETTLED_DEG = 0.5
"""|beta| (deg) that a drift exit has settled below, from then to the end of the run."""


EXIT_FRICTION = "sideslip-mpc belief mu 1.0 + estimator friction"
"""The exit study's row of issue 23 (docs/identification.md): belief 1.0 with the online road-mu estimate."""
EXIT_CAUTIOUS = "sideslip-mpc profile cautious, belief mu 1.0 + estimator friction"
"""The same with profile 'cautious' (docs/identification.md eq. I.8-I.9): the friction-unknown sweep's controller."""
EXIT_TERMINAL = "sideslip-mpc profile terminal, belief mu 1.0 + estimator friction"
"""The same with profile 'terminal' (docs/derivations.md section 18)."""
EXIT_ESTIMATED = (EXIT_FRICTION, EXIT_CAUTIOUS, EXIT_TERMINAL)
"""The exit study's rows with the online estimate (``--only exit-friction``)."""


def cases_exit(only: str | None = None):
    """Drift -> grip on a 30 m circle (a clothoid of equal radii, held): the drift profile asks for -30 deg over the
    first half lap (94.25 m) and for grip after it; 50 s. How far beta swings past 0, and when it settles.
    ``only``: the variants of these names (at road mu 0.6)."""
    circle = ['path.kind="clothoid"', "path.radius_start=30", "path.radius_end=30", "path.length=10",
              "path.beta=[-30, 0]", "path.beta_from=[0, 94.25]"]
    rows = []
    variants = (("sideslip-mpc default", []), ("sideslip-mpc beta_weight 1e4", ["controller.beta_weight=10000.0"]))
    low_mu = (("sideslip-mpc beta_rate 15", ["controller.beta_rate=15"]),
              ("sideslip-mpc beta_accel_auto", ["controller.beta_accel_auto=true"]),
              ("sideslip-mpc belief mu 0.6", ["controller.vehicle.mu=0.6"]),
              (EXIT_FRICTION, ['estimator.kind="friction"']),
              (EXIT_CAUTIOUS, ['estimator.kind="friction"', *profile("cautious")]),
              (EXIT_TERMINAL, ['estimator.kind="friction"', *profile("terminal")]))
    for mu in (1.0, 0.6):
        for name, ov in variants + (low_mu if mu < 1.0 else ()):
            if only is not None and (name not in only or mu == 1.0):
                continue
            r = simulate(load_config(None, DT + SIDESLIP + circle + [f"vehicle.mu={mu}", "controller.vehicle.mu=1.0"] + ov),
                         duration=50.0, prediction_times=())
            c = r.columns
            t, beta, beta_ref = c["t"], np.degrees(c["beta"]), c["beta_ref"]
            exit_at = float(t[np.argmax((c["s_path"] >= 94.25))])  # where the grip section starts
            late = t >= exit_at
            calm = np.abs(beta) < EXIT_SETTLED_DEG
            unsettled = np.nonzero(late & ~calm)[0]
            settled = float(t[unsettled[-1] + 1]) if len(unsettled) and unsettled[-1] + 1 < len(t) else None
            rows.append({"case": f"circle exit mu {mu}", "controller": name, **summarize(r), "exit_s": exit_at,
                         "beta_max_after_exit_deg": float(beta[late].max()), "beta_min_after_exit_deg": float(beta[late].min()),
                         "beta_ref_zero_from_s": float(t[np.argmax(late & (beta_ref == 0.0))]),
                         "settled_below_deg": EXIT_SETTLED_DEG, "settled_at_s": settled})
            print(rows[-1], file=sys.stderr)
    return rows


REVERSAL_VARIANTS = (
    ("sideslip-mpc profile reversal without tail_feedforward (the profile before)", ["controller.tail_feedforward=false"]),
    ("sideslip-mpc profile reversal + beta_accel_auto", ["controller.beta_accel_auto=true"]),
    ("sideslip-mpc profile reversal without tail_feedforward, + beta_accel_auto",
     ["controller.tail_feedforward=false", "controller.beta_accel_auto=true"]),
    ("sideslip-mpc profile reversal without tail_feedforward, beta_accel 150",
     ["controller.tail_feedforward=false", "controller.beta_accel=150"]),
    ("sideslip-mpc profile reversal without tail_feedforward, beta_rate 40",
     ["controller.tail_feedforward=false", "controller.beta_rate=40"]),
    ("sideslip-mpc profile reversal + entry", profile("entry")),
)
"""What each part of profile 'reversal' does (docs/sideslip-mpc.md), on R 20 and 17.5 m."""


def cases_figure8(laps=3.0):
    rows = []
    for R in (20.0, 17.5):
        v = 9.0
        dur = laps * 4.0 * math.pi * R / v
        for start, (sets, switches) in (("", figure8(R, laps + 0.5)), (" local path", (None, None))):
            path = None if sets is not None else figure8_local(R, laps + 0.5)
            switches = switches if sets is not None else path.switches
            for mu in (1.0, 0.8):
                base = DT + [f"scenario.v_ref={v}", f"vehicle.mu={mu}", "controller.vehicle.mu=1.0"] + (sets or [])
                variants = [("paper", []), ("paper preview", ["controller.preview=true"]),
                            ("paper delivered-lateral", ['controller.saturation="delivered-lateral"']),
                            ("sideslip-mpc default", SIDESLIP),
                            ("sideslip-mpc profile reversal", SIDESLIP + profile("reversal"))]
                if start:  # the local path: only what its different start changes
                    variants = variants[-1:] + [(REVERSAL_VARIANTS[-1][0], SIDESLIP + profile("reversal")
                                                 + REVERSAL_VARIANTS[-1][1])]
                else:
                    variants += [(name, SIDESLIP + profile("reversal") + ov) for name, ov in REVERSAL_VARIANTS]
                for name, ov in variants:
                    t0 = time.time()
                    r = run_on(load_config(None, base + ov), path, dur)
                    rev = reversal_times(r, switches)
                    row = {"case": f"figure8{start} R {R:g} v {v:g} mu {mu}", "controller": name, "laps": laps,
                           "switches_passed": len(rev), **summarize(r, rev), **entry_and_laps(r),
                           "seconds": round(time.time() - t0, 1)}
                    rows.append(row)
                    print(row, file=sys.stderr)
    from driftlab.paths import PRESETS

    for name, ov in (("sideslip-mpc profile reversal", []), *REVERSAL_VARIANTS[:3]):
        t0 = time.time()
        r = simulate(load_config(None, DT + ["vehicle.mu=1.0", "controller.vehicle.mu=1.0"] + SIDESLIP
                                 + profile("reversal") + ov, parts={"path": PRESETS["track"]}), prediction_times=())
        rows.append({"case": "track mu 1.0", "controller": name, **summarize(r), **entry_and_laps(r),
                     "seconds": round(time.time() - t0, 1)})
        print(rows[-1], file=sys.stderr)
    # the same track with a drift profile (grip through the chicane): the profile replaces beta_ref
    for mu in (1.0, 0.8, 0.6):
        for name, ov in (("sideslip-mpc profile reversal", profile("reversal")), ("sideslip-mpc default", [])):
            t0 = time.time()
            r = simulate(load_config(None, DT + [f"vehicle.mu={mu}", "controller.vehicle.mu=1.0"] + SIDESLIP + ov,
                                     parts={"path": PRESETS["track-sections"]}), prediction_times=())
            rows.append({"case": f"track-sections mu {mu}", "controller": name, **summarize(r), **entry_and_laps(r),
                         "seconds": round(time.time() - t0, 1)})
            print(rows[-1], file=sys.stderr)
    return rows


def entry_and_laps(res, entry=5.0) -> dict:
    """When the largest |e_d| is, and the largest and RMS |e_d| over t >= ``entry`` s (the start left out)."""
    c = res.columns
    if not len(c["t"]):
        return {}
    t, e = c["t"], c["e_d"]
    late = t >= entry
    return {"t_of_max_abs_lateral_error": float(t[np.argmax(np.abs(e))]),
            "max_abs_lateral_error_after_5s": float(np.max(np.abs(e[late]))) if late.any() else None,
            "rms_lateral_error_after_5s": float(np.sqrt(np.mean(e[late] ** 2))) if late.any() else None}


PAPER_CASES = (("circle30 nominal", []), ("circle30 double-track", DT), ("spiral nominal", ['path.kind="spiral"']),
               ("spiral double-track", DT + ['path.kind="spiral"']),
               ("spiral double-track mu 0.8", DT + ['path.kind="spiral"', "vehicle.mu=0.8", "controller.vehicle.mu=1.0"]))
"""The cases of :func:`paper_saturation`: the paper's circle and spiral, each on both plants, and the spiral at road mu 0.8."""
PAPER_HANDLINGS = (("paper (eq. 20 of the command)", ['controller.saturation="command"']),
                   ("mpc.anti_windup", ['controller.saturation="command"', "mpc.anti_windup=true"]),
                   ("saturation delivered-lateral", ['controller.saturation="delivered-lateral"']),
                   ("delivered-lateral + anti_windup", ['controller.saturation="delivered-lateral"', "mpc.anti_windup=true"]),
                   ("saturation projected", ['controller.saturation="projected"']))
"""(name, --set overrides) of each handling of saturated steering :func:`paper_saturation` measures."""


def paper_saturation(handlings=PAPER_HANDLINGS):
    """Issue 10 item 4: the paper's controller with each handling of saturated steering, on the paper's cases."""
    rows = []
    for hname, hov in handlings:
        for cname, cov in PAPER_CASES:
            r = simulate(load_config(None, cov + hov), prediction_times=())
            rows.append({"handling": hname, "case": cname, **summarize(r)})
            print(rows[-1], file=sys.stderr)
    return rows


def equilibria():
    """The band of sideslip the controller's model holds vs R and v; figure docs/figures/equilibrium_map.png."""
    from driftlab.experiments.equilibrium import equilibrium, equilibrium_map, plant_equilibrium, plot_equilibrium_map

    cfg = load_config(None, [])
    emap = equilibrium_map(cfg, np.arange(10.0, 61.0, 5.0), (6.0, 8.0, 10.0, 12.0), np.arange(-45.0, 0.1, 1.0))
    fig_path = Path(__file__).resolve().parents[1] / "docs" / "figures" / "equilibrium_map.png"
    plot_equilibrium_map(emap, fig_path)
    checks = [equilibrium(load_config(None, ov), R, v, b) for ov, R, v, b in
              (([], 30.0, 10.0, -30.0), ([], 30.0, 10.0, -40.0), (["controller.vehicle.mu=0.6"], 18.0, 10.0, -30.0),
               ([], 20.0, 9.0, -20.0))]
    return {"radii": emap["radii"].tolist(), "speeds": list(emap["speeds"]),
            "beta_min_deg": np.where(np.isnan(emap["beta_min_deg"]), None, emap["beta_min_deg"]).tolist(),
            "beta_max_deg": np.where(np.isnan(emap["beta_max_deg"]), None, emap["beta_max_deg"]).tolist(),
            "figure": "docs/figures/equilibrium_map.png", "points": checks,
            "double_track_points": [plant_equilibrium(load_config(None, DT), R, v, b) for R, v, b in
                                    ((30.0, 10.0, -20.0), (30.0, 10.0, -30.0), (30.0, 10.0, -33.0), (30.0, 10.0, -34.0),
                                     (20.0, 9.0, -20.0), (18.0, 10.0, -30.0))]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="circle,exit,paper4,figure8,equilibrium")
    args = ap.parse_args(argv)
    only = set(args.only.split(","))
    data = json.loads(OUT.read_text()) if OUT.exists() else {}
    if "circle" in only:
        data["circle_spiral"] = cases_circle_spiral()
    if "figure8" in only:
        data["figure8"] = cases_figure8()
    if "exit" in only:
        data["exit"] = cases_exit()
    elif "exit-friction" in only:  # the estimator's rows alone, in the place the full study gives them
        rows = [r for r in data.get("exit", []) if r["controller"] not in EXIT_ESTIMATED]
        data["exit"] = rows + cases_exit(EXIT_ESTIMATED)
    if "paper4" in only:
        data["paper_saturation"] = paper_saturation()
    if "equilibrium" in only:
        data["equilibrium"] = equilibria()
    data.setdefault("commands", {})[args.only] = ("PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/sideslip_runs.py "
                                                  + " ".join(sys.argv[1:]))
    data.pop("command", None)
    data.pop("monte_carlo", None)  # the Monte Carlo is benchmarks/robustness.py's (docs/robustness.md)
    data["commands"].pop("mc", None)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(data, indent=1))


if __name__ == "__main__":
    main()
