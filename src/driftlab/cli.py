"""Command line: ``driftlab run | config | fit-tire | validate-model ...``.

Exit codes: 0 done; 2 bad input (one line on stderr naming the problem);
3 the run was stopped because the vehicle could not be held (see metrics.json).
"""

from __future__ import annotations

import argparse
import os
import sys

# The controller's matrices are at most a few hundred rows: a multi-threaded BLAS only adds
# overhead there (measured: 1.4 ms vs 2-20 ms per step at Np 60, Nc 32), and sweeps run
# in parallel across processes instead. Set before numpy is imported; the user's value wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from driftlab.errors import DriftlabInputError

EXIT_BAD_INPUT = 2
EXIT_NOT_HELD = 3


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        raise DriftlabInputError(f"driftlab: error: {self.prog.removeprefix('driftlab').strip() or 'usage'}: {message}")


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE.toml", help="TOML config; keys not given take the paper's defaults")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override one config value, e.g. --set vehicle.mu=0.8 (repeatable)")


def _load(args) -> "object":
    from driftlab.config import load_config

    sets = list(args.set)
    if getattr(args, "compensation", None):
        sets.append(f"mpc.compensation={args.compensation!r}".replace("'", '"'))
    return load_config(args.config, sets)


def cmd_run(args) -> int:
    from driftlab.results import check_out_dir, save_run
    from driftlab.sim import simulate

    cfg = _load(args)
    if args.duration is not None and not 0 < args.duration < float("inf"):
        raise DriftlabInputError(f"--duration must be a finite number of seconds > 0, got {args.duration}")
    out = args.out if args.out is not None else f"runs/{args.scenario}-{args.plant}"
    check_out_dir(out, args.overwrite)
    result = simulate(cfg, args.scenario, args.plant, args.duration, progress=None)
    save_run(out, result, plots=not args.no_plots)
    m = result.metrics
    if "max_abs_lateral_error" not in m:  # stopped before the first step
        print(f"{args.scenario} on {args.plant}: status {m['status']} at t = 0 -> {out}")
        return EXIT_NOT_HELD
    print(f"{args.scenario} on {args.plant} ({cfg.mpc.compensation}): max|e_d| {m['max_abs_lateral_error']:.3f} m, "
          f"RMS {m['rms_lateral_error']:.3f} m, steady {m['steady_state_lateral_error']:.3f} m, "
          f"beta {m['steady_sideslip_deg']:.1f} deg, omega {m['steady_yaw_rate']:.3f} rad/s, "
          f"v {m['steady_speed']:.2f} m/s, status {m['status']} -> {out}")
    return 0 if m["status"] == "ok" else EXIT_NOT_HELD


def cmd_config(args) -> int:
    from driftlab.config import config_to_toml, explain

    if args.explain:
        print(explain())
    else:
        print(config_to_toml(_load(args)), end="")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from driftlab.paths import PATH_NAMES
    from driftlab.sim import PLANT_NAMES

    parser = _Parser(prog="driftlab", description="Autonomous drift control of 4WD-4WS vehicles (Xiao et al.)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("run", help="run the paper's controller in closed loop on a scenario")
    p.add_argument("scenario", choices=PATH_NAMES, help="reference path")
    p.add_argument("--plant", choices=PLANT_NAMES, default="nominal", help="simulated vehicle (default nominal)")
    p.add_argument("--compensation", choices=("none", "direct", "filtered"),
                   help="error compensation (default: the config's mpc.compensation, filtered)")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the path's, circle30 80, spiral 60)")
    p.add_argument("--out", help="result folder (default runs/SCENARIO-PLANT)")
    p.add_argument("--overwrite", action="store_true", help="replace a run already in --out")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    _add_config_args(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("config", help="print the resolved config as TOML (or every key with --explain)")
    p.add_argument("--explain", action="store_true", help="list every key with its default, unit and meaning")
    _add_config_args(p)
    p.set_defaults(func=cmd_config)

    _register_optional(sub)
    return parser


def _register_optional(sub) -> None:
    """Commands that live in their own modules register themselves here."""
    import importlib

    from driftlab import commands

    for name in commands.MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(sub, _add_config_args, _load)


def main(argv: list[str] | None = None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return args.func(args)
    except DriftlabInputError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        print(f"driftlab: error: {msg}" if not msg.startswith("driftlab") else f"{msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("driftlab: interrupted; no partial result was left in place", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
