"""``driftlab equilibrium``: the steady drift a (R, v, beta) request needs, or why there is none."""

from __future__ import annotations

import json
import math

from driftlab.cli.common import add_config_args, load_from_args, note
from driftlab.errors import DriftlabInputError

SHOWN = (("delta_f_deg", "deg"), ("delta_r_deg", "deg"), ("torque_f", "N m"), ("torque_r", "N m"), ("FXf", "N"),
         ("FXr", "N"), ("FYf", "N"), ("FYr", "N"), ("util_f", "-"), ("util_r", "-"), ("octagon_util_f", "-"),
         ("octagon_util_r", "-"), ("alpha_f_deg", "deg"), ("alpha_r_deg", "deg"), ("split", "-"), ("omega", "rad/s"))


MAP_SUFFIXES = (".png", ".pdf", ".svg")
"""The map's file formats."""


def _positive_list(text: str, flag: str) -> list[float]:
    """Comma-separated finite numbers > 0 (radii, m; speeds, m/s)."""
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise DriftlabInputError(f"{flag} must be comma-separated numbers, got {text!r}") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise DriftlabInputError(f"{flag} must be comma-separated finite numbers > 0, got {text!r}")
    return values


def _speed(text: str | None) -> float | None:
    """--speed: a finite number > 0 (m/s), or None for ``auto`` or none given (the speed-free solve)."""
    if text is None or text.strip().lower() == "auto":
        return None
    try:
        v = float(text)
    except ValueError:
        raise DriftlabInputError(f"--speed must be a number of m/s or auto, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise DriftlabInputError(f"--speed must be a finite number of m/s > 0 (or auto), got {text}")
    return v


def _note(e: dict, radius: float, hint: bool) -> str | None:
    """What the printed values are where the request is not held: a steady state at another sideslip (a two-input
    drivetrain), one outside a limit, or the request's own forces (none steady)."""
    from driftlab.experiments.drive_equilibrium import BETA_MATCH_DEG

    if e["exists"]:
        return None
    req = e.get("beta_requested_deg")
    if e.get("values") != "steady":
        return "(no steady state: the values below are the request's; another speed or radius may hold one)"
    if req is not None and abs(e["beta_deg"] - req) > BETA_MATCH_DEG:
        auto = (f"; --speed auto solves the speed at which it holds beta {req:g} deg on R {radius:g} m" if hint
                else "")
        return (f"(not held: the values below are the steady state {e['drivetrain']} holds at this R and v, at beta "
                f"{e['beta_deg']:.2f} deg{auto})")
    return f"(the values below are a steady state outside a limit: {e['reason']})"


def cmd_equilibrium(args) -> int:
    from driftlab.experiments.drive_equilibrium import speed_free_equilibrium
    from driftlab.experiments.equilibrium import equilibrium, equilibrium_map, plant_equilibrium, plot_equilibrium_map
    from driftlab.params import radians_hint

    args.speed = _speed(args.speed)
    for name in ("radius", "beta"):
        v = getattr(args, name)
        if v is not None and not math.isfinite(v):
            raise DriftlabInputError(f"--{name} must be a finite number, got {v}")
    if args.on_plant:
        args.plant = "double-track"  # the plant solved is the double-track's, with a preset's parameters for it
    cfg = load_from_args(args)
    if args.map:
        from driftlab.results import atomic_file, check_out_file

        if any(getattr(args, n) is not None for n in ("radius", "speed", "beta")) or args.on_plant:
            raise DriftlabInputError("equilibrium: --map draws its own grid (--map-radii, --map-speeds) of the "
                                     "controller's model; --radius, --speed, --beta and --on-plant are for one point")
        if cfg.controller.vehicle.drivetrain != "4wd-4ws":
            raise DriftlabInputError(f"equilibrium: --map is of the 4WD-4WS model's held beta range; a "
                                     f"{cfg.controller.vehicle.drivetrain} car holds one isolated beta at each R and v: "
                                     f"ask each point with --radius R --speed V --beta B")

        radii = _positive_list(args.map_radii, "--map-radii")
        speeds = _positive_list(args.map_speeds, "--map-speeds")
        dest = check_out_file(args.map, args.overwrite, MAP_SUFFIXES, flag="--map")
        emap = equilibrium_map(cfg, radii, speeds)
        with atomic_file(dest) as tmp:
            plot_equilibrium_map(emap, tmp)
        print(f"equilibrium map of the controller's model over R {radii} m, v {speeds} m/s -> {dest}")
        return 0
    if args.radius is None or args.beta is None:
        raise DriftlabInputError("equilibrium: give --radius R --speed V --beta B (or --map FILE.png)")
    radians_hint("--beta", args.beta, "--beta is in degrees")  # once, --on-plant or not (as a config's drift angle)
    if args.on_plant:
        from driftlab.plants import PLANTS

        note(PLANTS[cfg.plant.kind].note(cfg))
    model = "controller's model (eq. 1-3, belief)"
    if args.speed is None:  # eq. 16.1: the speed at which a two-input car holds beta on this radius
        models = {model: speed_free_equilibrium(cfg, args.radius, args.beta)}
        speed = models[model]["speed"]
        if args.on_plant and math.isfinite(speed):  # the plant's own speed for that beta, from the model's
            models["double-track plant (truth)"] = plant_equilibrium(cfg, args.radius, speed, args.beta,
                                                                     solve_speed=True)
    else:
        models = {model: equilibrium(cfg, args.radius, args.speed, args.beta)}
        if args.on_plant:
            models["double-track plant (truth)"] = plant_equilibrium(cfg, args.radius, args.speed, args.beta)
    for name, e in models.items():
        solved = "" if args.speed is not None else (" (solved for, eq. 16.1)" if name == model or e.get("speed_solved")
                                                    else " (the model's: a truth with inputs to spare holds it there)")
        head = f"{name}: R {args.radius:g} m, v {e['speed']:g} m/s{solved}, beta {args.beta:g} deg: "
        print(head + ("exists" if e["exists"] else f"no equilibrium ({e.get('reason', '')})"))
        if "beta_requested_deg" in e and e.get("values") == "steady":  # a two-input drivetrain: beta solved for
            print(f"  {'beta_deg':16s} {e['beta_deg']:10.3f} deg (the sideslip {e['drivetrain']} holds)")
        if (held := _note(e, args.radius, hint=name == model)) is not None:
            print(f"  {held}")
        if "drive" in e:  # one driven axle: no split
            print(f"  {'drive':16s} {e['drive']} only ({e['drivetrain']}: no split)")
        for key, unit in SHOWN:
            if key in e:
                print(f"  {key:16s} {e[key]:10.3f} {unit}")
    if args.json:
        print(json.dumps(models, indent=2, default=float))
    return 0 if all(e["exists"] for e in models.values()) else 3


def register(sub) -> None:
    p = sub.add_parser("equilibrium", help="the steady drift (steering, torques, forces, utilizations) for a radius, "
                                           "speed and sideslip, or why none exists; --map draws the held beta range")
    p.add_argument("--radius", type=float, help="circle radius, m (> 0 turning left)")
    p.add_argument("--speed", help="speed, m/s; auto (or none given, for a two-input drivetrain: rwd-fws, fwd-fws): "
                                   "the speed at which the car holds --beta on --radius (docs/derivations.md eq. 16.1)")
    p.add_argument("--beta", type=float, help="sideslip, deg")
    p.add_argument("--on-plant", action="store_true", help="also solve the double-track plant's own steady state")
    p.add_argument("--json", action="store_true", help="also print the results as JSON")
    p.add_argument("--map", metavar="FILE.png", help="draw the beta range the controller's model holds vs R and v "
                                                     "(.png, .pdf or .svg; its folder must exist)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --map file")
    p.add_argument("--map-radii", default="15,20,30,40,60", help="radii of the map, m (comma-separated)")
    p.add_argument("--map-speeds", default="6,8,10,12", help="speeds of the map, m/s (comma-separated)")
    add_config_args(p)
    p.set_defaults(func=cmd_equilibrium)
