"""``driftlab sweep``: grids and Monte Carlo studies. The arguments become a :class:`driftlab.sweep.Sweep`
given to :func:`driftlab.sweep.run_sweep`; what is checked, run and written is the library's."""

from __future__ import annotations

import math
import sys

from driftlab.cli.common import EXIT_FAILED, EXIT_NOT_HELD, add_config_args, add_part_args, load_from_args
from driftlab.errors import DriftlabInputError
from driftlab.sim import resolve_duration
from driftlab.sweep import Sweep, SweepResult, parse_spread, parse_vary, run_sweep


def cmd_sweep(args) -> int:
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise DriftlabInputError(f"--duration must be > 0 seconds, got {args.duration}")
    cfg = resolve_duration(load_from_args(args), args.duration)
    origin = {"config_file": args.config, "set": list(args.set)}
    if args.vary and args.samples is not None:
        raise DriftlabInputError("give either --vary (a grid) or --samples (Monte Carlo), not both")
    if args.vary:
        if args.spread or args.seed is not None:
            raise DriftlabInputError("--spread and --seed belong to Monte Carlo (--samples), not to a --vary grid")
        axes = [_flagged("--vary", parse_vary, cfg, t) for t in args.vary]
        spec = _in_flags(Sweep.grid, cfg, axes, matched=args.matched, origin=origin)
    elif args.samples is not None:
        if args.seed is None:
            raise DriftlabInputError("--samples needs --seed S (the Monte Carlo seed, an integer >= 0)")
        spreads = [_flagged("--spread", parse_spread, cfg, t) for t in args.spread]
        spec = _in_flags(Sweep.draws, cfg, args.samples, args.seed, spreads, matched=args.matched, origin=origin)
    else:
        raise DriftlabInputError("give --vary section.key=start:stop:count (a grid) or --samples N --seed S (Monte Carlo)")
    out = args.out if args.out is not None else f"runs/sweep-{spec.path_name}-{cfg.plant.kind}"
    result = _in_flags(run_sweep, spec, out, jobs=args.jobs, dask=args.dask, resume=args.resume, overwrite=args.overwrite,
                       yes=args.yes)
    return _report(result, out)


FLAG_OF = (("samples ", "--samples "), ("seed ", "--seed "), ("spread ", "--spread "), ("grid axis ", "--vary "),
           ("grid point ", "--vary: grid point "))
"""The library's words for what a sweep is given, and the flag that gave it here."""


def _in_flags(call, *args, **kwargs):
    """``call(...)``, an error naming a sweep's input in the library's words renamed to its flag."""
    try:
        return call(*args, **kwargs)
    except DriftlabInputError as exc:
        msg = str(exc)
        for words, flag in FLAG_OF:
            if msg.startswith(words):
                raise DriftlabInputError(flag + msg[len(words):]) from None
        raise


def _flagged(flag: str, parse, cfg, text: str):
    """``parse(cfg, text)``, its one-line error led by the flag that gave ``text``."""
    try:
        return parse(cfg, text)
    except DriftlabInputError as exc:
        raise DriftlabInputError(f"{flag} {exc}") from None


def _report(result: SweepResult, out: str) -> int:
    """The summary line on stdout, a warning for failed or lost runs; the exit code: 3 with a lost run, 1 when
    every run failed (status error)."""
    d, s, counts = result.definition, result.summary, result.counts
    timing = s["timing"]
    md = s["e_d_ok_runs"]["max_abs_lateral_error"]
    med = f", median max|e_d| {md['median']:.3f} m" if md["n"] else ""
    kind = "grid " + "x".join(map(str, d["shape"])) if d["mode"] == "grid" else "Monte Carlo"
    where = (f"on {timing['workers']} worker(s)" if timing["workers"] is not None
             else f"on the workers of {timing['executor']}")
    print(f"sweep of {len(result.rows)} runs ({kind}) of {d['path']} on {d['plant']}, controller {d['controller']}: "
          f"success {100 * s['success_rate']:.0f} %{med}; {timing['wall_s']:.1f} s {where} -> {out}")
    n_err, n_lost = counts.get("error", 0), counts.get("lost", 0)
    if n_err:
        first = result.first("error")
        print(f"driftlab: warning: {n_err} run(s) failed with status error (first, run {first['run']}: "
              f"{first['error']}); see the error column of sweep.csv", file=sys.stderr)
    if n_lost:
        first = result.first("lost")
        print(f"driftlab: {n_lost} run(s) lost: the worker process died (first, run {first['run']}: "
              f"{first['error']}); the other runs are in sweep.csv", file=sys.stderr)
        return EXIT_NOT_HELD
    if n_err == len(result.rows):
        return EXIT_FAILED
    return 0
def register(sub) -> None:
    p = sub.add_parser("sweep", help="many runs over a parameter grid (--vary) or Monte Carlo draws (--samples)",
                       description="Run the controller over a grid (--vary) or Monte Carlo draws (--samples, "
                                   "--seed, --spread); writes sweep.csv, sweep.json and sweep.png into --out. "
                                   "vehicle.* and tire.* keys change the truth (road, plant); controller.vehicle.* "
                                   "and controller.tire.* the controller's belief.")
    add_part_args(p)
    p.add_argument("--vary", action="append", default=[], metavar="SECTION.KEY=START:STOP:COUNT",
                   help="a grid axis: COUNT values from START to STOP (repeatable; the grid is their product); "
                        "a whole-number key (mpc.Np) takes whole START and STOP, its inner values rounded, and a "
                        "COUNT that rounds to a repeated value is refused")
    p.add_argument("--samples", type=int, metavar="N", help="Monte Carlo: number of draws")
    p.add_argument("--seed", type=int, metavar="S", help="Monte Carlo: seed of numpy SeedSequence(S).spawn(N)")
    p.add_argument("--spread", action="append", default=[], metavar="SECTION.KEY=LOW:HIGH",
                   help="Monte Carlo: draw this key uniformly in [LOW, HIGH] (repeatable; default the truth's "
                        "vehicle.mu 0.6:1.0 and vehicle.m, vehicle.Iz +-15 %%, the belief left nominal); "
                        "a whole-number key takes whole LOW and HIGH and its draws are rounded to the nearest")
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
