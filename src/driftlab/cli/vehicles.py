"""``driftlab vehicles``: the vehicle presets (``--vehicle NAME``) with their published sources."""

from __future__ import annotations


def cmd_vehicles(args) -> int:
    from driftlab.vehicles import VEHICLES, preset_tables

    for name in VEHICLES.names():
        print(f"{name}: {VEHICLES[name].doc}")
        if args.tables:
            for section, table in preset_tables(name).items():
                print(f"  [{section}] {table}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("vehicles", help="list the vehicle presets (--vehicle NAME, [vehicle] preset) and their sources")
    p.add_argument("--tables", action="store_true", help="also print the config tables each preset sets")
    p.set_defaults(func=cmd_vehicles)
