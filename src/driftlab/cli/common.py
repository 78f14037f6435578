"""What the sub-commands share: the parser class, the config arguments, the path and part shorthands."""

from __future__ import annotations

import argparse
import json
import sys

from driftlab.errors import DriftlabInputError

EXIT_BAD_INPUT = 2
EXIT_NOT_HELD = 3
EXIT_FAILED = 1
"""Every run of a sweep failed (status error): the command did nothing useful, though it wrote its rows."""


def note(text: str | None) -> None:
    """``text`` (a library's one-line note) on stderr as ``driftlab: note: ...``; nothing for None."""
    if text is not None:
        print(f"driftlab: note: {text}", file=sys.stderr)


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        command = self.prog.removeprefix("driftlab").strip()  # the sub-command's name; none for the top level
        raise DriftlabInputError(f"driftlab: error: {command + ': ' if command else ''}{message}{_dash_hint(message)}")


def _dash_hint(message: str) -> str:
    """argparse's 'expected one argument' also where the value was given but starts with '-' (``--map-radii
    -10,10``: argparse reads it as an option): how to give such a value."""
    import re

    found = re.match(r"argument (-[^ :/]+)(?:/[^ :]+)*: expected one argument$", message)
    if found is None:
        return ""
    return f" (a value that starts with '-' is given with '=': {found.group(1)}=-VALUE)"


def add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE.toml", action="append",
                   help="TOML config; keys not given take the paper's defaults; repeatable, a later file's keys over "
                        "an earlier's (--config car.toml --config belief.toml)")
    p.add_argument("--vehicle", metavar="NAME", help="a vehicle preset (driftlab vehicles lists them): its [vehicle], "
                                                    "[tire], [plant] and limits under the config's and --set's values")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override one config value, e.g. --set vehicle.mu=0.8 (the road), "
                        "--set controller.vehicle.mu=1.0 (the controller's belief) (repeatable)")


def add_part_args(p: argparse.ArgumentParser, path_positional: bool = True,
                  plant_default: str = "the config's, nominal") -> None:
    """PATH (a preset, a path kind or a waypoint CSV), --plant (``plant_default``: its help's default), --controller,
    --compensation."""
    from driftlab.control import CONTROLLERS
    from driftlab.plants import PLANTS

    if path_positional:
        p.add_argument("path", nargs="?", metavar="PATH",
                       help="reference path: a preset (circle30, spiral, ...), a path kind (circle, ...) or a "
                            "waypoint CSV file; default: the config's [path] (circle30)")
    p.add_argument("--plant", choices=PLANTS.names(), help=f"simulated vehicle (default: {plant_default})")
    p.add_argument("--controller", choices=CONTROLLERS.names(), help="controller kind (default: the config's, paper)")
    from driftlab.estimators import ESTIMATORS

    p.add_argument("--estimator", choices=ESTIMATORS.names(),
                   help="not in the paper: state estimator between the sensor and the controller (default: the "
                        "config's [estimator], none; kalman: docs/estimator.md)")
    p.add_argument("--compensation", choices=("none", "direct", "filtered"),
                   help="error compensation: mpc.compensation (default filtered), or the controller's own "
                        "controller.compensation for a kind that holds its own (sideslip-mpc: default direct); "
                        "refused for a kind without one")
    p.add_argument("--profile", metavar="NAME",
                   help="a named parameter set of the controller kind (e.g. sideslip-mpc's 'reversal' for a "
                        "figure-8); applied before --set; recorded in config.toml as the values it sets")
    p.add_argument("--estimator-profile", metavar="NAME",
                   help="a named parameter set of the estimator kind (kalman's 'belief'); applied before --set")
    p.add_argument("--path-profile", metavar="NAME",
                   help="a named parameter set of the path kind (waypoints' 'hairpin-grip': a speed plan with "
                        "margins, docs/paths.md); applied before --set")


def load_from_args(args, tables: dict | None = None, refuse=None):
    """The resolved Config: --config (or ``tables``, those of a config already read, where --config is not
    given), then the shorthands (PATH, --plant, --controller; the profiles, then --compensation), then --set.
    ``refuse(cfg)``: the command's check that raises its one-line refusal, before the config's warnings."""
    from driftlab.config import load_config
    from driftlab.control import profile_sets
    from driftlab.paths import table_for

    source = args.config if args.config or tables is None else tables
    parts = {}
    if getattr(args, "path", None):
        parts["path"] = table_for(args.path)
    if getattr(args, "plant", None):
        parts["plant"] = {"kind": args.plant}
    if getattr(args, "controller", None):
        parts["controller"] = {"kind": args.controller}
    if getattr(args, "estimator", None):
        parts["estimator"] = {"kind": args.estimator}
    sets = [f"vehicle.preset={json.dumps(args.vehicle)}"] if getattr(args, "vehicle", None) else []
    if any(getattr(args, name, None) for name in ("compensation", "profile", "estimator_profile", "path_profile")):
        base = load_config(source, [*sets, *args.set], parts=parts)  # the kinds, --set included
        controller = base.controller
        if getattr(args, "path_profile", None):
            from driftlab.paths import PATHS

            sets += PATHS.profile_sets(base.path.kind, args.path_profile, flag="--path-profile")
        if getattr(args, "profile", None):
            sets += profile_sets(controller.kind, args.profile)
        if getattr(args, "estimator_profile", None):
            from driftlab.estimators import ESTIMATORS

            sets += ESTIMATORS.profile_sets(base.estimator.kind, args.estimator_profile, flag="--estimator-profile")
        if getattr(args, "compensation", None):  # after the profiles: the flag wins; the key that owns it for the kind
            from driftlab.control import CONTROLLERS

            key = CONTROLLERS[controller.kind].owner_of("mpc.compensation")
            if key is None:
                raise DriftlabInputError(f"--compensation: controller kind {controller.kind!r} has no error compensation")
            sets.append(f'{key}="{args.compensation}"')
    cfg = load_config(source, [*sets, *args.set], parts=parts)
    if refuse is not None:  # the command's own refusal first: its one line, not a warning before it
        refuse(cfg)
    from driftlab.vehicles import scale_warning

    if (scale := scale_warning(cfg)) is not None:
        from driftlab.results import warn

        warn(scale)
    return cfg
