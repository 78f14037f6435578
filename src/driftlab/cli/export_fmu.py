"""``driftlab export-fmu controller|plant --out DIR`` (needs the [fmu] extra; docs/fmu.md)."""

from __future__ import annotations

from driftlab.cli.common import add_config_args, add_part_args, load_from_args


def cmd_export_fmu(args) -> int:
    from driftlab.config import DEFAULT_KINDS, with_parts
    from driftlab.fmu import export_fmu
    from driftlab.plants import PLANTS

    cfg = load_from_args(args)
    if args.which == "plant" and not args.plant and cfg.plant.kind == DEFAULT_KINDS["plant"]:
        # the plant FMU's default: the first plant kind that simulates each wheel (the double-track plant)
        cfg = with_parts(cfg, plant={"kind": PLANTS.with_capability("wheels")[0]})
    fmu = export_fmu(args.which, cfg, args.out, overwrite=args.overwrite)
    print(f"{args.which} FMU -> {fmu}")
    return 0


def register(sub) -> None:
    from driftlab.fmu import FMU_KINDS

    p = sub.add_parser("export-fmu", help="build an FMI 2.0 co-simulation FMU of the controller or of the plant",
                       description="Build DriftlabController.fmu or DriftlabPlant.fmu (needs the [fmu] extra). "
                                   "The FMU runs driftlab in the host's Python; see docs/fmu.md.")
    p.add_argument("which", choices=tuple(FMU_KINDS), help="controller (measured state in, commands out) or "
                                                           "plant (commands in, state and axle forces out)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the .fmu (created if missing)")
    p.add_argument("--overwrite", action="store_true", help="replace the .fmu already in --out")
    p.add_argument("--path", dest="path", metavar="PATH", help="reference path: a preset, a kind or a waypoint file "
                                                               "(default: the config's [path])")
    add_part_args(p, path_positional=False,
                  plant_default="double-track for the plant FMU, unless the config's [plant] names another kind")
    add_config_args(p)
    p.set_defaults(func=cmd_export_fmu)
