"""``driftlab vehicles``: the vehicle presets (``--vehicle NAME``) with their published sources."""

from __future__ import annotations


def _value(v) -> str:
    from driftlab.config import toml_value

    return f"{v:.6g}" if isinstance(v, float) else toml_value(v)


def _lines(tables: dict) -> list[str]:
    """``[section] key = value, ...`` per table; a per-kind section's table per kind as ``[plant] where kind =
    "double-track": ...`` (the keys go in the section itself, with that kind chosen)."""
    from driftlab.vehicles import KIND_TABLES

    out = []
    for section, table in tables.items():
        rows = table.items() if section in KIND_TABLES else [(None, table)]
        for kind, keys in rows:
            where = f' where kind = "{kind}":' if kind else ""
            out.append(f"  [{section}]{where} " + ", ".join(f"{k} = {_value(v)}" for k, v in keys.items()))
    return out


def _defaults_of(tables: list[dict]) -> dict:
    """The default [vehicle] and [tire], and the default values of every other key that ``tables`` (the presets')
    set, in the same layout: what a preset that sets nothing (``paper``) runs with."""
    from driftlab.config import Config, config_to_dict, with_parts
    from driftlab.vehicles import KIND_TABLES

    base = config_to_dict(Config())
    out: dict = {"vehicle": dict(base["vehicle"]), "tire": dict(base["tire"])}
    for t in tables:
        for section, table in t.items():
            if section in KIND_TABLES:
                for kind, keys in table.items():
                    default = config_to_dict(with_parts(Config(), **{section: {"kind": kind}}))[section]
                    out.setdefault(section, {}).setdefault(kind, {}).update({k: default[k] for k in keys})
            else:
                out.setdefault(section, {}).update({k: base[section][k] for k in table})
    return out


def cmd_vehicles(args) -> int:
    from driftlab.vehicles import FROUDE, FROUDE_DOC, VEHICLES, preset_tables

    tables = {name: preset_tables(name) for name in VEHICLES.names()}
    for name, own in tables.items():
        print(f"{name}: {VEHICLES[name].doc}")
        if not args.tables:
            continue
        if not own:
            print(f"  {name} sets nothing: it is the defaults, [vehicle] and [tire] of the paper's Table 2 and the "
                  f"defaults of the keys the other presets set:")
            own = _defaults_of([t for t in tables.values() if t])
        print("\n".join(_lines(own)))
    print(f"{FROUDE}: {FROUDE_DOC}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("vehicles", help="list the vehicle presets (--vehicle NAME, [vehicle] preset) and their sources")
    p.add_argument("--tables", action="store_true", help="also print the config tables each preset sets (for the "
                                                          "default, paper, the defaults of the keys the others set)")
    p.set_defaults(func=cmd_vehicles)
