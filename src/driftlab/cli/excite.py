"""``driftlab excite``: the excitation manoeuvre for identification, written as an ordinary run folder (not in the
paper; docs/identification.md)."""

from __future__ import annotations

from driftlab.cli.common import EXIT_NOT_HELD, add_config_args, load_from_args, note
from driftlab.errors import DriftlabInputError


def cmd_excite(args) -> int:
    from driftlab.excite import check_limits_fit, run_excite, schedule_cut_note
    from driftlab.results import check_out_dir, save_run

    if args.duration is not None and not 0 < args.duration <= 3600:
        raise DriftlabInputError(f"--duration must be seconds in (0, 3600], got {args.duration}")
    args.controller = "excite"
    cfg = load_from_args(args, refuse=check_limits_fit)
    check_out_dir(args.out, args.overwrite)
    result = run_excite(cfg, args.duration)
    save_run(args.out, result, plots=not args.no_plots, overwrite=args.overwrite)
    m = result.metrics
    print(f"excite on {cfg.plant.kind}: {m['duration']:g} s, status {m['status']}"
          + (f" at t = {m['stopped_at']:.2f} s" if m["status"] != "ok" else "") + f" -> {args.out}")
    note(schedule_cut_note(cfg, m["stopped_at"] if m["status"] != "ok" else m["duration"]))
    return 0 if m["status"] == "ok" else EXIT_NOT_HELD


def register(sub) -> None:
    from driftlab.plants import PLANTS

    p = sub.add_parser("excite", help="drive the excitation manoeuvre for identification (ramp steer, crab-steer "
                                      "steps, torque pulses at three speeds, a held drift) and write a run folder")
    p.add_argument("--plant", choices=PLANTS.names(), help="simulated vehicle (default: the config's, nominal)")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the schedule's, 125 s for the paper "
                                                  "car, its numbers carried to the car by dynamic similarity)")
    p.add_argument("--profile", metavar="NAME", help="a named parameter set of the excite kind (limit-pulse: pulses "
                                                     "past the believed capacity, for a tyre that slides only near "
                                                     "the steering limit); applied before --set")
    p.add_argument("--out", required=True, metavar="DIR", help="the run folder")
    p.add_argument("--overwrite", action="store_true", help="replace a run already in --out")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_config_args(p)
    p.set_defaults(func=cmd_excite)
