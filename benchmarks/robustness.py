"""Monte Carlo robustness of the paper's controller: the README's robustness tables.

    python benchmarks/robustness.py [N] [--seed 1] [--jobs J] [--dask local|ADDRESS]
                                    [--plants nominal,double-track] [--studies mismatch,matched]
                                    [--path circle30] [--controller paper] [--profile NAME] [--noise low,high]
                                    [--estimator none|kalman] [--set KEY=VALUE ...] [--out FILE.json]

Two studies. ``mismatch`` (the robustness study): the TRUTH (road mu, mass, yaw
inertia) is drawn and the controller keeps its nominal belief (mu 1.0, the paper's
m and I_z), exactly ``driftlab sweep circle30 --samples N --seed S``. ``matched``
(a parameter study): the controller is told each drawn value, ``--matched``.

For each study, each plant (nominal and double-track) and each noise level (low,
high = 5 x low) it runs N draws (default 40) of the full 80 s circle30 with
vehicle.mu uniform in [0.6, 1.0] and vehicle.m, vehicle.Iz uniform within +-15 %
of the paper's values. Every cell uses the same seed, so the draws (mu, m, Iz and
the noise seed) are the same across studies, plants and noise levels.

``--estimator kalman`` puts the state estimator of docs/estimator.md (not in the paper)
between the sensor and the controller; its R is each level's noise.

Writes benchmarks/results/robustness.json (the definition, per-cell summary and
rows) and prints a Markdown table. The e_d statistics are over the runs that
held (status ok); a run that was stopped has a truncated, not comparable, e_d.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from driftlab.plants import PLANTS

LOW_NOISE = {"noise_position": 0.02, "noise_psi": 0.002, "noise_beta": 0.005, "noise_omega": 0.005, "noise_v": 0.02}
NOISE_LEVELS = {"low": LOW_NOISE, "high": {k: 5 * v for k, v in LOW_NOISE.items()}}
STUDIES = {"mismatch": False, "matched": True}
"""Study name -> whether the controller's belief follows each drawn truth value."""


def run_cell(study: str, plant: str, level: str, n: int, seed: int, jobs: int, dask: str | None,
             duration: float | None, path: str = "circle30", controller: str = "paper", sets: tuple[str, ...] = ()) -> dict:
    from driftlab.config import config_to_dict, load_config
    from driftlab.paths import PRESETS
    from driftlab.sim import resolve_duration
    from driftlab.sweep import default_spreads, monte_carlo_runs, summarize, sweep

    cfg = load_config(None, [f"measurement.{k}={v!r}" for k, v in NOISE_LEVELS[level].items()] + list(sets),
                      parts={"path": PRESETS[path], "plant": {"kind": plant}, "controller": {"kind": controller}})
    base = config_to_dict(resolve_duration(cfg, duration))
    spreads = default_spreads(base)
    runs = monte_carlo_runs(n, seed, spreads)
    rows, timing = sweep(base, runs, jobs, dask, matched=STUDIES[study])
    summary = summarize(rows)
    summary["timing"] = timing
    return {"study": study, "path": path, "controller": controller, "plant": plant, "noise": level, "noise_values": NOISE_LEVELS[level],
            "spread": {name: [lo, hi] for name, lo, hi, _ in spreads}, "summary": summary, "rows": rows}


def _fmt(x: float | None, spec: str = ".3f") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def table(cells: list[dict], study: str) -> str:
    """The Markdown table of one study."""
    lines = ["| plant | noise | runs | success rate | median max\\|e_d\\| [m] | p90 max\\|e_d\\| [m] | median RMS e_d [m] |",
             "|---|---|---|---|---|---|---|"]
    for c in (c for c in cells if c.get("study", "mismatch") == study):
        s = c["summary"]
        mx, rms = s["e_d_ok_runs"]["max_abs_lateral_error"], s["e_d_ok_runs"]["rms_lateral_error"]
        lines.append(f"| {c['plant']} | {c['noise']} | {s['runs']} | {100 * s['success_rate']:.0f} % | "
                     f"{_fmt(mx.get('median'))} | {_fmt(mx.get('p90'))} | {_fmt(rms.get('median'))} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("samples", nargs="?", type=int, default=40, help="draws per cell (default 40)")
    ap.add_argument("--seed", type=int, default=1, help="Monte Carlo seed, the same for every cell (default 1)")
    ap.add_argument("--jobs", type=int, default=None, help="parallel workers (default: the number of CPUs)")
    ap.add_argument("--dask", default=None, help="run on Dask: local, or a scheduler address")
    ap.add_argument("--plants", default=None, help="comma-separated plants (default: nominal and, if available, "
                                                   "double-track)")
    ap.add_argument("--studies", default=",".join(STUDIES), help="comma-separated: mismatch, matched (default both)")
    ap.add_argument("--path", default="circle30", help="path preset (default circle30)")
    ap.add_argument("--controller", default="paper", help="controller kind (default paper)")
    ap.add_argument("--set", action="append", default=[], help="config override for every run, e.g. controller.beta_ref=-30")
    ap.add_argument("--profile", default=None, help="a named profile of the controller kind (e.g. reversal)")
    ap.add_argument("--noise", default=",".join(NOISE_LEVELS), help="comma-separated noise levels (default low,high)")
    ap.add_argument("--estimator", default="none", help="estimator kind between sensor and controller (default none)")
    ap.add_argument("--estimator-profile", default=None, help="a named profile of the estimator kind (e.g. belief)")
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated seconds; default the full 80 s circle30 (shorter only for a smoke check)")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "robustness.json"))
    args = ap.parse_args(argv)
    if args.samples < 1:
        ap.error("N must be >= 1")
    import os

    jobs = args.jobs or os.cpu_count() or 1
    plants = args.plants.split(",") if args.plants else list(PLANTS.names())
    if args.profile:
        from driftlab.control import profile_sets

        args.set = [*profile_sets(args.controller, args.profile), *args.set]
    if args.estimator != "none":
        from driftlab.estimators import ESTIMATORS

        est = ESTIMATORS.profile_sets(args.estimator, args.estimator_profile) if args.estimator_profile else []
        args.set = [f'estimator.kind="{args.estimator}"', *est, *args.set]
    levels = args.noise.split(",")
    unknown = sorted(set(levels) - set(NOISE_LEVELS))
    if unknown:
        ap.error(f"unknown noise level {unknown[0]!r}; known: {', '.join(NOISE_LEVELS)}")
    studies = args.studies.split(",")

    t0 = time.perf_counter()
    cells = []
    for study in studies:
        for plant in plants:
            for level in levels:
                t = time.perf_counter()
                cell = run_cell(study, plant, level, args.samples, args.seed, jobs, args.dask, args.duration,
                                args.path, args.controller, tuple(args.set))
                cells.append(cell)
                tm = cell["summary"]["timing"]
                print(f"robustness: {study:8s} {plant:12s} noise {level:4s}: {args.samples} runs in "
                      f"{time.perf_counter() - t:6.1f} s "
                      f"({tm['wall_s_per_run']:.2f} s per run on {jobs} workers, {tm['run_s_median']:.2f} s per run "
                      f"single-core), success {100 * cell['summary']['success_rate']:.0f} %", file=sys.stderr)
    wall = time.perf_counter() - t0
    total_runs = sum(c["summary"]["runs"] for c in cells)

    doc = {
        "definition": {"command": "python benchmarks/robustness.py " + " ".join(sys.argv[1:] if argv is None else argv),
                       "path": args.path, "controller": args.controller, "profile": args.profile,
                       "estimator": args.estimator, "estimator_profile": args.estimator_profile, "set": args.set,
                       "duration": args.duration or "the path's default",
                       "samples_per_cell": args.samples, "seed": args.seed, "plants": plants,
                       "noise_levels": {k: NOISE_LEVELS[k] for k in levels}, "controller_config": "defaults (driftlab config) with --set",
                       "studies": {k: ("belief follows each drawn truth value" if v else
                                       "truth drawn, controller belief nominal (mu 1.0, the paper's m, I_z)")
                                   for k, v in STUDIES.items() if k in studies},
                       "workers": jobs, "executor": f"dask {args.dask}" if args.dask else "process pool",
                       "e_d_statistics_over": "runs with status ok"},
        "wall_s": wall, "wall_s_per_run": wall / total_runs if total_runs else None,
        "table_markdown": {study: table(cells, study) for study in studies},
        "cells": cells,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    from driftlab.results import write_json_atomic

    write_json_atomic(out, doc)
    for study in studies:
        print(f"{study}:\n{table(cells, study)}\n")
    print(f"\n{total_runs} runs in {wall:.1f} s ({wall / total_runs:.2f} s per run on {jobs} workers) -> {out}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
