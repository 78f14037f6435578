"""``driftlab sweep``: grids and Monte Carlo studies (the library is :mod:`driftlab.sweep`)."""

from __future__ import annotations

import functools
import math
import os
import sys

from driftlab.cli.common import EXIT_NOT_HELD, add_config_args, add_part_args, load_from_args
from driftlab.config import config_from_dict, config_to_dict
from driftlab.errors import ConfigError, DriftlabInputError
from driftlab.parallel import import_distributed
from driftlab.paths import build_path
from driftlab.sim import resolve_duration
from driftlab.sweep import (CONFIRM_SECONDS, MAX_RUNS, Journal, apply_overrides, check_sweep_out, columns_of,
                            default_spreads, estimate, free_memory_bytes, grid_runs, monte_carlo_runs, parse_spread,
                            parse_vary, summarize, sweep, write_sweep)

ESTIMATE_FROM = 200
"""Sweeps of this many runs or more are estimated (short probe runs) before they start."""


def cmd_sweep(args) -> int:
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise DriftlabInputError(f"--duration must be > 0 seconds, got {args.duration}")
    cfg = resolve_duration(load_from_args(args), args.duration)
    base = config_to_dict(cfg)
    if args.jobs is not None and args.jobs < 1:
        raise DriftlabInputError(f"--jobs must be >= 1, got {args.jobs}")
    jobs = args.jobs or os.cpu_count() or 1
    if args.dask is not None and args.dask != "local" and "://" not in args.dask:
        raise DriftlabInputError(f"--dask {args.dask!r}: expected 'local' or a scheduler address like tcp://host:8786")

    if args.vary and args.samples is not None:
        raise DriftlabInputError("give either --vary (a grid) or --samples (Monte Carlo), not both")
    if args.vary:
        if args.spread or args.seed is not None:
            raise DriftlabInputError("--spread and --seed belong to Monte Carlo (--samples), not to a --vary grid")
        axes = [parse_vary(cfg, t) for t in args.vary]
        names = [a[0] for a in axes]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise DriftlabInputError(f"--vary {sorted(dup)[0]} given more than once")
        total = math.prod(len(v) for _, v in axes)
        if total > MAX_RUNS:
            raise DriftlabInputError(f"--vary: the grid has {total} points; at most {MAX_RUNS} runs per sweep")
        n_runs, first = total, {n: v[0] for n, v in axes}
        make_runs = functools.partial(grid_runs, axes)  # built once the size is confirmed
        definition = {"mode": "grid", "vary": {n: v for n, v in axes},
                      "shape": [len(v) for _, v in axes]}
        varied = names
    elif args.samples is not None:
        if not 1 <= args.samples <= MAX_RUNS:
            raise DriftlabInputError(f"--samples must be from 1 to {MAX_RUNS}, got {args.samples}")
        if args.seed is None:
            raise DriftlabInputError("--samples needs --seed S (the Monte Carlo seed, an integer >= 0)")
        if args.seed < 0:
            raise DriftlabInputError(f"--seed must be >= 0, got {args.seed}")
        spreads = [parse_spread(cfg, t) for t in args.spread] if args.spread else default_spreads(base)
        names = [s[0] for s in spreads]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise DriftlabInputError(f"--spread {sorted(dup)[0]} given more than once")
        if "measurement.seed" in names:
            raise DriftlabInputError("--spread measurement.seed: the noise seed of each draw comes from --seed")
        # Keys and types are checked by parse_spread; a draw outside a parameter's range is data
        # (a row with status 'error'), not bad input.
        # draw i comes from child i of the seed's spawn, whatever N: draw 0 alone is the first of N
        n_runs, first = args.samples, monte_carlo_runs(1, args.seed, spreads)[0]
        make_runs = functools.partial(monte_carlo_runs, args.samples, args.seed, spreads)
        definition = {"mode": "monte_carlo", "samples": args.samples, "seed": args.seed,
                      "spread": {n: [lo, hi] for n, lo, hi, _ in spreads},
                      "spread_defaulted": not args.spread}
        varied = [*names, "measurement.seed"]
    else:
        raise DriftlabInputError("give --vary section.key=start:stop:count (a grid) or --samples N --seed S (Monte Carlo)")

    path_name = build_path(cfg.path).name
    definition.update({"path": path_name, "plant": cfg.plant.kind, "controller": cfg.controller.kind,
                       "estimator": cfg.estimator.kind,
                       "duration": cfg.scenario.duration, "matched": args.matched,
                       "sides": {n: ("belief" if n.startswith("controller.") else "truth") for n in varied
                                 if n != "measurement.seed"},
                       "config_file": args.config, "set": list(args.set), "base_config": base})
    out = args.out if args.out is not None else f"runs/sweep-{path_name}-{cfg.plant.kind}"
    # the journal first: --overwrite for a finished sweep in --out would otherwise discard it unasked
    if not str(out).strip():
        check_sweep_out(out, args.overwrite)  # its one-line refusal of a blank --out, before a journal is named
    journal = Journal.open(out, definition, n_runs, args.resume, args.overwrite)
    check_sweep_out(out, args.overwrite)
    if args.dask:
        import_distributed()
    if args.resume:
        print(f"driftlab: resuming the sweep into {out}: {journal.resumed} of {n_runs} runs finished before, "
              f"{n_runs - journal.resumed} to run" if journal.resumed else
              f"driftlab: --resume: no unfinished sweep into {out}; running all {n_runs} runs", file=sys.stderr)
    _confirm_size(base, first, n_runs - journal.resumed, jobs, args)
    runs = make_runs()
    if definition["mode"] == "grid":
        # Every grid point is chosen by the user: an invalid one is bad input, found before anything runs.
        for i, ov in enumerate(runs):
            try:
                config_from_dict(apply_overrides(base, ov, args.matched))
            except ConfigError as exc:
                point = ", ".join(f"{k}={v:g}" for k, v in ov.items())
                raise ConfigError(f"--vary: grid point {i} ({point}) is not a valid config: {exc}") from None

    written = False
    try:
        rows, timing = sweep(base, runs, jobs, args.dask, matched=args.matched, journal=journal)
        cols = columns_of(rows, varied)
        summary = summarize(rows)
        summary["timing"] = timing
        write_sweep(out, rows, cols, definition, summary)
        written = True
        journal.remove()
    except KeyboardInterrupt as exc:
        journal.close()
        if written:  # interrupted between the sweep's write and the journal's removal: the sweep is whole
            journal.remove()
            raise
        if not journal.done:
            raise
        # the CLI's one line: what is kept, and how to go on
        raise type(exc)(f"no partial result was left in {out}; {len(journal.done)} of {n_runs} runs finished "
                        f"and are kept in {journal.path}: the same command with --resume continues") from None
    finally:
        journal.close()

    n_err = summary["status_counts"].get("error", 0)
    n_lost = summary["status_counts"].get("lost", 0)
    md = summary["e_d_ok_runs"]["max_abs_lateral_error"]
    med = f", median max|e_d| {md['median']:.3f} m" if md["n"] else ""
    print(f"sweep of {len(rows)} runs ({'grid ' + 'x'.join(map(str, definition['shape'])) if definition['mode'] == 'grid' else 'Monte Carlo'}) "
          f"of {path_name} on {cfg.plant.kind}, controller {cfg.controller.kind}: success {100 * summary['success_rate']:.0f} %{med}; "
          f"{timing['wall_s']:.1f} s on {jobs} worker(s) -> {out}")
    if n_err:
        first = next(r for r in rows if r["status"] == "error")
        print(f"driftlab: warning: {n_err} run(s) failed with status error (first, run {first['run']}: "
              f"{first['error']}); see the error column of sweep.csv", file=sys.stderr)
    if n_lost:
        first = next(r for r in rows if r["status"] == "lost")
        print(f"driftlab: {n_lost} run(s) lost: the worker process died (first, run {first['run']}: "
              f"{first['error']}); the other runs are in sweep.csv", file=sys.stderr)
        return EXIT_NOT_HELD
    return 0


def _duration_text(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min" if s < 7200 else f"{s / 3600:.1f} h"


def _confirm_size(base: dict, first: dict, n_runs: int, jobs: int, args) -> None:
    """Above ESTIMATE_FROM runs: say what the sweep will take; refuse one that does not fit this
    machine (more than half its free memory, or over CONFIRM_SECONDS) unless --yes."""
    if n_runs < ESTIMATE_FROM:
        return
    est = estimate(base, first, n_runs, jobs, args.matched)
    free = free_memory_bytes()
    mb = est["memory_bytes"] / 2 ** 20
    text = (f"{n_runs} runs of {base['scenario']['duration']:g} s: about {_duration_text(est['wall_s'])} "
            f"on {jobs} worker(s) ({est['run_s']:.2f} s a run) and {mb:.0f} MB of memory"
            + (f" of {free / 2 ** 30:.1f} GB free" if free else ""))
    too_big = (free is not None and est["memory_bytes"] > free / 2) or est["wall_s"] > CONFIRM_SECONDS
    if too_big and not args.yes:
        raise DriftlabInputError(f"sweep of {text}: pass --yes to start it")
    print(f"driftlab: sweep of {text}", file=sys.stderr)


def register(sub) -> None:
    p = sub.add_parser("sweep", help="many runs over a parameter grid (--vary) or Monte Carlo draws (--samples)",
                       description="Run the controller over a grid (--vary) or Monte Carlo draws (--samples, "
                                   "--seed, --spread); writes sweep.csv, sweep.json and sweep.png into --out. "
                                   "vehicle.* and tire.* keys change the truth (road, plant); controller.vehicle.* "
                                   "and controller.tire.* the controller's belief.")
    add_part_args(p)
    p.add_argument("--vary", action="append", default=[], metavar="SECTION.KEY=START:STOP:COUNT",
                   help="a grid axis: COUNT values from START to STOP (repeatable; the grid is their product)")
    p.add_argument("--samples", type=int, metavar="N", help="Monte Carlo: number of draws")
    p.add_argument("--seed", type=int, metavar="S", help="Monte Carlo: seed of numpy SeedSequence(S).spawn(N)")
    p.add_argument("--spread", action="append", default=[], metavar="SECTION.KEY=LOW:HIGH",
                   help="Monte Carlo: draw this key uniformly in [LOW, HIGH] (repeatable; default the truth's "
                        "vehicle.mu 0.6:1.0 and vehicle.m, vehicle.Iz +-15 %%, the belief left nominal)")
    p.add_argument("--matched", action="store_true",
                   help="set each varied truth key (vehicle.*, tire.*) in the controller's belief too "
                        "(a parameter study instead of a robustness study)")
    p.add_argument("--jobs", type=int, metavar="N", help="parallel workers (default: the number of CPUs)")
    p.add_argument("--dask", metavar="local|ADDRESS",
                   help="run on Dask distributed: 'local' starts a loopback LocalCluster of --jobs workers, "
                        "or the address of a scheduler, tcp://host:port (needs driftlab[dask])")
    p.add_argument("--duration", type=float, help="simulated seconds per run (default: the config's, else the path's)")
    p.add_argument("--out", help="result folder (default runs/sweep-PATH-PLANT)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a sweep already in --out (and start afresh over an unfinished one's journal)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted sweep into the same --out: the runs its journal holds are not run "
                        "again (the sweep's options must be the same; without a journal every run is run)")
    p.add_argument("--yes", action="store_true",
                   help="start a sweep estimated to need over an hour or half the free memory (it is refused "
                        "otherwise; from 200 runs the estimate is printed before it starts)")
    add_config_args(p)
    p.set_defaults(func=cmd_sweep)
