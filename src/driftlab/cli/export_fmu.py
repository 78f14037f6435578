"""``driftlab export-fmu controller|plant --out DIR`` (needs the [fmu] extra; docs/fmu.md)."""

from __future__ import annotations

from driftlab.cli.common import add_config_args, add_part_args, load_from_args


def cmd_export_fmu(args) -> int:
    from driftlab.config import read_tables
    from driftlab.fmu import export_fmu, plant_kind_default

    if args.which == "plant" and not args.plant:  # the kind as --plant, so the config's [plant] and --set stay
        args.plant = plant_kind_default(read_tables(args.config), args.set)
    cfg = load_from_args(args)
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
                  plant_default="for the plant FMU, the kind the config's [plant] or --set plant.kind names "
                                "(nominal included), else double-track; the table's keys and --set's are kept")
    add_config_args(p)
    p.set_defaults(func=cmd_export_fmu)
