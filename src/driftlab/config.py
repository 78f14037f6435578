"""Typed, frozen parameter objects; TOML in, resolved TOML out.

Every section of a config file is one frozen dataclass. Each field carries its
unit and meaning in ``metadata`` (shown by ``driftlab config --explain``) and its
allowed range, checked whenever the dataclass is built (from a file or from
Python), with a message that names the key. A key missing from a file takes the
documented default of its field; the resolved ``config.toml`` of every run writes
every value out, so it repeats the run.

Truth and belief are apart:

- ``[vehicle]`` and ``[tire]`` are the true vehicle and road (the plant's);
- ``[controller.vehicle]`` and ``[controller.tire]`` are the controller's belief of
  them. A key not given there takes the truth's value *of the same file*, so a
  belief differs from the truth only where it is set apart.

``[path]``, ``[plant]``, ``[controller]`` and ``[estimator]`` (not in the paper) each name a
``kind`` from their registry (:mod:`driftlab.registry`); their other keys are the kind's parameters.

The defaults are the paper's Table 2, "Vehicle and control parameters"
(Xiao et al.); constants the paper leaves unstated are marked "not in the paper"
and discussed in docs/paper-gaps.md.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, get_origin, get_type_hints

from driftlab.errors import ConfigError
from driftlab.params import (  # noqa: F401 - re-exported: config.Params, config.param etc. stay importable
    AllocationParams, LimitsParams, MeasurementParams, MPCParams, Params, RoadParams, ScenarioParams, TireParams,
    UNITS_NOTE, VehicleParams, check_range, param)




@dataclass(frozen=True)
class PartConfig:
    """A part chosen by kind from its registry, with the kind's parameters."""

    kind: str
    params: Any
    """The kind's frozen parameter dataclass."""


@dataclass(frozen=True)
class ControllerConfig:
    """The controller: its kind and parameters, and its belief of the vehicle and tire."""

    kind: str
    params: Any
    vehicle: "VehicleParams"
    """What the controller believes of [vehicle] (mass, inertia, geometry, road mu)."""
    tire: "TireParams"
    """What the controller believes of the tire (eq. 2's B, C per axle)."""


def part_registries() -> dict[str, Any]:
    """The registry of each part ({"path": PATHS, ...}), the one table of which kinds exist."""
    # imported here: the part modules import this module for param() and the sections
    from driftlab.control import CONTROLLERS
    from driftlab.estimators import ESTIMATORS
    from driftlab.paths import PATHS
    from driftlab.plants import PLANTS

    return {"path": PATHS, "plant": PLANTS, "controller": CONTROLLERS, "estimator": ESTIMATORS}


DEFAULT_KINDS = {"path": "circle", "plant": "nominal", "controller": "paper", "estimator": "none"}
"""The kinds of a config that names none: the paper's 30 m circle, the nominal plant, the paper's controller,
no state estimator (the controller sees the measurement, as in the paper)."""
PARTS = tuple(DEFAULT_KINDS)
"""The sections chosen by kind from a registry."""


def _default_part(part: str) -> PartConfig:
    kind = part_registries()[part][DEFAULT_KINDS[part]]
    return PartConfig(kind.name, kind.params())


def _default_controller() -> ControllerConfig:
    kind = part_registries()["controller"][DEFAULT_KINDS["controller"]]
    return ControllerConfig(kind.name, kind.params(), VehicleParams(), TireParams())


@dataclass(frozen=True)
class Config:
    """The whole configuration of one run."""

    vehicle: VehicleParams = field(default_factory=VehicleParams)
    tire: TireParams = field(default_factory=TireParams)
    path: PartConfig = field(default_factory=lambda: _default_part("path"))
    plant: PartConfig = field(default_factory=lambda: _default_part("plant"))
    controller: ControllerConfig = field(default_factory=_default_controller)
    mpc: MPCParams = field(default_factory=MPCParams)
    allocation: AllocationParams = field(default_factory=AllocationParams)
    scenario: ScenarioParams = field(default_factory=ScenarioParams)
    limits: LimitsParams = field(default_factory=LimitsParams)
    measurement: MeasurementParams = field(default_factory=MeasurementParams)
    estimator: PartConfig = field(default_factory=lambda: _default_part("estimator"))
    """Not in the paper: what sits between the sensor and the controller (default none, a pass-through)."""
    road: RoadParams = field(default_factory=RoadParams)
    """Not in the paper: the road's mu along the path (default: vehicle.mu everywhere)."""

    def __post_init__(self) -> None:
        check_road(self.road, self.vehicle)
        self.tire.check_stiffness(self.vehicle)
        self.controller.tire.check_stiffness(self.controller.vehicle, "controller.tire")
        if self.mpc.Nc > self.mpc.Np:
            raise ConfigError(f"mpc.Nc = {self.mpc.Nc} must not exceed mpc.Np = {self.mpc.Np}")
        regs = part_registries()
        for part in PARTS:
            kind = regs[part][getattr(self, part).kind]
            if not isinstance(getattr(self, part).params, kind.params):
                raise ConfigError(f"[{part}] params of kind {kind.name!r} must be a {kind.params.__name__}")
            if kind.check is not None:
                kind.check(self)
        check_unread(self)

    def replace(self, **sections: Any) -> "Config":
        """A copy with whole sections replaced (each a dataclass of its kind)."""
        return dataclasses.replace(self, **sections)

    def with_belief(self, **values: Any) -> "Config":
        """A copy whose controller believes ``values`` (keys of [vehicle] or [tire]) instead of the truth."""
        veh = {k: v for k, v in values.items() if k in _names(VehicleParams)}
        tire = {k: v for k, v in values.items() if k in _names(TireParams)}
        unknown = set(values) - set(veh) - set(tire)
        if unknown:
            raise ConfigError(f"unknown belief key {sorted(unknown)[0]}; keys of [vehicle] or [tire]")
        c = self.controller
        return self.replace(controller=dataclasses.replace(
            c, vehicle=dataclasses.replace(c.vehicle, **veh), tire=dataclasses.replace(c.tire, **tire)))


SHARED_TABLES = ("mpc", "allocation")
"""Tables that several kinds read a part of (the MPC's, the lower layer's): each kind declares what it reads
(its registration's ``sections``), and a key none of a config's kinds reads may not be set."""


def _default(f: dataclasses.Field) -> Any:
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]


def is_read(cfg: Config, dotted: str) -> bool:
    """Whether ``section.key`` is read by the config: a key of a :data:`SHARED_TABLES` table only where one of its
    kinds declares it; every other key always."""
    if dotted.split(".")[0] not in SHARED_TABLES:
        return True
    regs = part_registries()
    return any(regs[part][getattr(cfg, part).kind].reads(dotted) for part in PARTS)


def check_unread(cfg: Config) -> None:
    """ConfigError (one line) when a key of a :data:`SHARED_TABLES` table differs from its default while none of
    the config's kinds reads it: it would be ignored, or (a kind holding its own value) silently overridden."""
    regs = part_registries()
    kinds = {part: regs[part][getattr(cfg, part).kind] for part in PARTS}
    for section in SHARED_TABLES:
        obj = getattr(cfg, section)
        for f in fields(obj):
            dotted, value = f"{section}.{f.name}", getattr(obj, f.name)
            if value == _default(f) or is_read(cfg, dotted):
                continue
            ctrl = kinds["controller"]
            own = (ctrl.replaces or {}).get(dotted)
            why = (f"controller kind {ctrl.name!r} reads its own {own} (now {_value_of(cfg, own)!r}): set that instead"
                   if own else f"controller kind {ctrl.name!r} does not read it")
            raise ConfigError(f"{dotted} = {value!r} does not apply: {why}")


def _drop_unread(data: dict, given: dict[str, set[str]]) -> None:
    """Remove from ``data`` the keys of the shared tables that a preset put in (not in ``given``, the file's own) and
    that none of the config's kinds reads: the car's value of a key this config ignores (e.g. the MPC's rate bounds
    under rwd-drift), which :func:`check_unread` would otherwise refuse."""
    kinds = [_kind_of(part, data.get(part, {}) if isinstance(data.get(part, {}), dict) else {}) for part in PARTS]
    for section in SHARED_TABLES:
        for key in set(data.get(section, {})) - given[section]:
            if not any(k.reads(f"{section}.{key}") for k in kinds):
                del data[section][key]


def _value_of(cfg: Config, dotted: str) -> Any:
    obj, name = _owner(cfg, dotted)
    return getattr(obj, name)


def check_road(road: RoadParams, vehicle: VehicleParams) -> None:
    """ConfigError unless ``road`` is physical and agrees with ``vehicle.mu`` (its owner rule, :class:`RoadParams`)."""
    if not road.mu and not road.mu_from:
        return
    if len(road.mu) != len(road.mu_from):
        raise ConfigError(f"road.mu has {len(road.mu)} value(s) and road.mu_from {len(road.mu_from)}: "
                          f"give one section start (m) for each mu")
    if road.mu_from[0] != 0.0 or any(b <= a for a, b in zip(road.mu_from, road.mu_from[1:])):
        raise ConfigError(f"road.mu_from = {road.mu_from}: the sections must start at 0 m and increase")
    if vehicle.mu != road.mu[0]:
        raise ConfigError(f"vehicle.mu = {vehicle.mu:g} and road.mu = {road.mu} both set the road's mu: with [road] mu, "
                          f"vehicle.mu is the mu at the start, road.mu[0] = {road.mu[0]:g} (leave vehicle.mu out)")


def _names(cls: type) -> set[str]:
    return {f.name for f in fields(cls)}


PLAIN_SECTIONS: dict[str, type] = {
    "vehicle": VehicleParams, "tire": TireParams, "mpc": MPCParams, "allocation": AllocationParams,
    "scenario": ScenarioParams, "limits": LimitsParams, "measurement": MeasurementParams, "road": RoadParams,
}
"""Sections that are one parameter dataclass each (the others are chosen by kind)."""
SECTION_ORDER = tuple(f.name for f in fields(Config))
BELIEF_TABLES = {"vehicle": VehicleParams, "tire": TireParams}
"""Sub-tables of [controller]: the controller's belief, over the truth's section of the same name."""


def _coerce(name: str, value: Any, tp: Any, meta: dict) -> Any:
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{name} must be finite, got {value!r}")
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ConfigError(f"{name} must be an integer, got {value!r}")
    elif tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} must be true or false, got {value!r}")
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name} must be a string, got {value!r}")
    elif tp is list or get_origin(tp) is list:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name} must be a list of numbers, got {value!r}")
        if "len" in meta and len(value) != meta["len"]:
            raise ConfigError(f"{name} must have {meta['len']} entries, got {len(value)}")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"{name} must be a list of finite numbers, got {value!r}")
            out.append(float(v))
        value = out
    check_range(name, value, meta)
    return value




def _build_params(section: str, cls: type, values: dict, kind: str | None = None) -> Any:
    """``cls(**values)`` with every value type-checked and range-checked, errors naming ``section.key`` (and, for
    a part's ``kind``, the other kinds that have a key it lacks)."""
    if not isinstance(values, dict):
        raise ConfigError(f"[{section}] must be a table of keys, got {values!r}")
    hints = get_type_hints(cls)
    known = {f.name: f for f in fields(cls)}
    kwargs = {}
    for key, value in values.items():
        if key not in known:
            listed = ", ".join(known) or "none"
            owners = [] if kind is None else [
                k for k in part_registries()[section].names()
                if k != kind and key in {f.name for f in fields(part_registries()[section][k].params)}]
            if owners:
                raise ConfigError(f"{section}.{key} is a key of the {' and '.join(owners)} {section}, not of the "
                                  f"{kind} {section} (set {section}.kind = \"{owners[0]}\"); the {kind} {section}'s keys: {listed}")
            raise ConfigError(f"unknown key {section}.{key}; known keys: {listed}")
        kwargs[key] = _coerce(f"{section}.{key}", value, hints[key], dict(known[key].metadata))
    return cls(**kwargs)  # the ranges are checked above under the names the user wrote; again in __post_init__


def _kind_of(part: str, values: dict) -> Any:
    kind = values.get("kind", DEFAULT_KINDS[part])
    if not isinstance(kind, str):
        raise ConfigError(f"{part}.kind must be a string, got {kind!r}")
    return part_registries()[part][kind]


def _top_level_key(key: str, value: Any) -> str:
    """The refusal of a key given before any section header (``m = 1450`` at the top of a file): the sections that
    have that key, else [vehicle] as the example."""
    holders = [f"[{name}]" for name, cls in PLAIN_SECTIONS.items() if key in _names(cls)]
    where = " or ".join(holders) if holders else "its section (e.g. [vehicle])"
    return (f"{key} = {value!r} is a top-level key: every key belongs under a section; put it under {where} "
            f"(known sections: {', '.join(SECTION_ORDER)})")


def config_from_dict(data: dict) -> Config:
    """Build a checked Config from nested ``{section: {key: value}}`` (the TOML layout)."""
    if not isinstance(data, dict):
        raise ConfigError("config must be a table of sections")
    for section, values in data.items():
        if section not in SECTION_ORDER and not isinstance(values, dict):
            raise ConfigError(_top_level_key(section, values))
        if section not in SECTION_ORDER:
            raise ConfigError(f"unknown section [{section}]; known sections: {', '.join(SECTION_ORDER)}")
        if not isinstance(values, dict):
            raise ConfigError(f"[{section}] must be a table of keys, got {values!r}")
    own_tire = dict(data.get("tire", {}))  # the file's and --set's own, before a preset's
    if "preset" in data.get("vehicle", {}):  # not in the paper: a published car's tables under the file's own
        from driftlab.vehicles import apply_preset

        data = {k: dict(v) for k, v in data.items()}
        given = {section: set(data.get(section, {})) for section in SHARED_TABLES}
        apply_preset(data, data.get("plant", {}).get("kind", DEFAULT_KINDS["plant"]))
        _drop_unread(data, given)
    _check_tyre_keys(own_tire, "tire", data.get("tire", {}).get("kind", TireParams().kind))
    built: dict[str, Any] = {}
    for section, cls in PLAIN_SECTIONS.items():
        built[section] = _build_params(section, cls, _road_start(data, section))
    for part in ("path", "plant", "estimator"):
        values = dict(data.get(part, {}))
        kind = _kind_of(part, values)
        values.pop("kind", None)
        built[part] = PartConfig(kind.name, _build_params(part, kind.params, values, kind.name))
    values = dict(data.get("controller", {}))
    kind = _kind_of("controller", values)
    values.pop("kind", None)
    belief = {}
    for table, cls in BELIEF_TABLES.items():
        given = values.pop(table, {})
        if not isinstance(given, dict):
            raise ConfigError(f"[controller.{table}] must be a table of keys, got {given!r}")
        truth = dataclasses.asdict(built[table])
        if table == "tire":
            _check_tyre_keys(given, "controller.tire", given.get("kind", truth["kind"]))
        belief[table] = _build_params(f"controller.{table}", cls, {**truth, **given})
    built["controller"] = ControllerConfig(kind.name, _build_params("controller", kind.params, values, kind.name),
                                           **belief)
    return Config(**{s: built[s] for s in SECTION_ORDER})


def resource_keys(data: dict) -> dict[str, str]:
    """``{dotted key: resource name}`` of the file keys of ``data``'s sections and part kinds (a field whose
    metadata holds ``resource``: plant.tir_file, path.file, controller.file of the policy kind): the files an
    exported FMU carries in its resources folder under that name (driftlab.fmu)."""
    classes = {**PLAIN_SECTIONS, **{part: _kind_of(part, dict(data.get(part, {}))).params
                                    for part in ("path", "plant", "estimator", "controller")}}
    return {f"{section}.{f.name}": f.metadata["resource"] for section, cls in classes.items()
            for f in fields(cls) if "resource" in f.metadata}


def _check_tyre_keys(table: dict, section: str, kind: Any) -> None:
    """ConfigError (one line) for a key of ``table`` that only the other tyre kind reads, given with a value other than
    its default: it would be ignored without a word (``C_alpha_f`` with ``kind = "mf"``). A table that holds every
    key of both kinds is a resolved config (a run's config.toml), whose other kind's keys are not a choice."""
    every = {k for keys in TireParams.KIND_KEYS.values() for k in keys}
    if every <= set(table) or kind not in TireParams.KIND_KEYS:
        return
    defaults = dataclasses.asdict(TireParams())
    for other, keys in TireParams.KIND_KEYS.items():
        for key in keys if other != kind else ():
            if key in table and table[key] != defaults[key]:
                raise ConfigError(f"{section}.{key} = {table[key]!r} is a key of the {other} tyre, but {section}.kind is "
                                  f"{kind!r}: it would be ignored (set {section}.kind = \"{other}\", or give "
                                  f"{', '.join(TireParams.KIND_KEYS[kind])})")


def _road_start(data: dict, section: str) -> dict:
    """The table of ``section``; [vehicle] with ``mu`` taken from ``[road] mu[0]`` where only the road gives it."""
    table = data.get(section, {})
    road_mu = data.get("road", {}).get("mu") if isinstance(data.get("road"), dict) else None
    if section != "vehicle" or "mu" in table or not isinstance(road_mu, list) or not road_mu:
        return table
    return {**table, "mu": road_mu[0]}


def parse_override(text: str) -> tuple[list[str], Any]:
    """Parse ``section.key=value`` (or ``section.table.key=value``); the value is read as TOML, else as a bare string."""
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise ConfigError(f"--set {text!r}: expected section.key=value, e.g. vehicle.mu=0.8")
    lhs, rhs = text.split("=", 1)
    keys = [k.strip() for k in lhs.strip().split(".")]
    if any(not k for k in keys):
        raise ConfigError(f"--set {text!r}: empty name between dots")
    rhs = rhs.strip()
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs
    return keys, value


def set_nested(data: dict, keys: list[str], value: Any) -> None:
    """``data[k0][k1]...[kn] = value``, creating tables; a clear error if a scalar is in the way."""
    node = data
    for i, k in enumerate(keys[:-1]):
        node = node.setdefault(k, {})
        if not isinstance(node, dict):
            raise ConfigError(f"{'.'.join(keys[:i + 1])} is a value, not a table")
    node[keys[-1]] = value


def read_toml(path: str | os.PathLike) -> dict:
    """The tables of a TOML config file, with one-line errors."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"config {p} is a folder, not a TOML file")
    if not p.is_file():
        raise ConfigError(f"config file not found: {p}")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"malformed TOML in {p}: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"config file {p} is not UTF-8 text") from None


def read_tables(source) -> dict:
    """The tables of ``source``: none for None, a copy of a dict (a config already read, e.g. :func:`as_given`'s),
    a TOML file's, or those of a list of these merged in order, a later one's keys over an earlier's (repeated
    ``--config``: ``--config car.toml --config belief.toml``); a part that names another kind replaces the earlier
    one's (:func:`merge_part`)."""
    if isinstance(source, (list, tuple)):
        data: dict = {}
        for one in source:
            for section, table in read_tables(one).items():
                old = data.get(section, {})
                if section in DEFAULT_KINDS and isinstance(table, dict) and old.get("kind", table.get("kind")) != \
                        table.get("kind", old.get("kind")):
                    merge_part(data, section, table)  # another kind: its parameters would not fit
                else:
                    data[section] = _merged(old, table)
        return data
    return copy.deepcopy(source) if isinstance(source, dict) else read_toml(source) if source is not None else {}


def _merged(old, new):
    """``new`` over ``old``, tables merged key by key at every depth."""
    if not (isinstance(old, dict) and isinstance(new, dict)):
        return new
    return {**old, **{k: _merged(old.get(k), v) for k, v in new.items()}}


def load_config(path: str | os.PathLike | dict | list | None = None, overrides: list[str] | tuple[str, ...] = (),
                parts: dict[str, dict] | None = None) -> Config:
    """Load a TOML config (or the defaults when ``path`` is None; :func:`read_tables`: a dict, several files) and
    apply ``--set`` overrides.

    ``parts``: whole tables that replace the file's ``[path]``/``[plant]`` where they name
    another kind, or update it where they name the same kind (the CLI's shorthands
    ``run circle30``, ``--plant double-track``); applied before ``overrides``.
    """
    data = read_tables(path)
    for part, table in (parts or {}).items():
        merge_part(data, part, table)
    for text in overrides:
        keys, value = parse_override(text)
        if len(keys) == 2 and keys[0] in DEFAULT_KINDS and keys[1] == "kind":
            merge_part(data, keys[0], {"kind": value})
        else:
            set_nested(data, keys, value)
    return config_from_dict(data)


def merge_part(data: dict, part: str, table: dict) -> None:
    """Put ``table`` (with a ``kind``) into ``data[part]``: merged over the old table if it is of the same
    kind or names none (a file's ``[controller] h_cg = 0.3`` with ``--controller rwd-sideslip``: its keys are
    for the kind chosen, and refused in one line where that kind has no such key), replacing it where it names
    another kind (whose parameters would not fit)."""
    old = data.get(part, {})
    same = isinstance(old, dict) and ("kind" not in old or old["kind"] == table.get("kind"))
    if same:
        data[part] = {**old, **table}
    else:
        kept = {k: v for k, v in old.items() if k in BELIEF_TABLES} if part == "controller" and isinstance(old, dict) else {}
        data[part] = {**kept, **table}


def with_parts(cfg: Config, **tables: dict) -> Config:
    """``cfg`` with whole part tables put in by :func:`merge_part`, e.g. ``with_parts(cfg, plant={"kind": "double-track"})``."""
    data = config_to_dict(cfg)
    for part, table in tables.items():
        merge_part(data, part, table)
    return config_from_dict(data)


def as_given(cfg: Config) -> dict:
    """:func:`config_to_dict` of ``cfg`` with the belief's keys that equal the truth's left out: the tables of a
    file that, loaded with ``--set``, means what a fresh file does (``vehicle.Iz`` reaches a belief that followed
    the truth; ``controller.vehicle.Iz`` the belief alone)."""
    out = config_to_dict(cfg)
    for t in BELIEF_TABLES:
        truth = out[t]
        out["controller"][t] = {k: v for k, v in out["controller"][t].items() if truth.get(k) != v}
    return out


def config_to_dict(cfg: Config) -> dict:
    """Nested plain dict of every resolved value (the TOML layout)."""
    out: dict[str, Any] = {}
    for section in SECTION_ORDER:
        obj = getattr(cfg, section)
        if isinstance(obj, PartConfig):
            out[section] = {"kind": obj.kind, **dataclasses.asdict(obj.params)}
        elif isinstance(obj, ControllerConfig):
            out[section] = {"kind": obj.kind, **dataclasses.asdict(obj.params),
                            **{t: dataclasses.asdict(getattr(obj, t)) for t in BELIEF_TABLES}}
        else:
            out[section] = dataclasses.asdict(obj)
    return out


def config_to_toml(cfg: Config) -> str:
    """The fully resolved config as TOML text, each list on one line as written by hand
    (``Q = [2900.0, 2000.0, 1000.0, 7500.0]``); loading it gives an equal Config."""
    import tomli_w

    return one_line_lists(tomli_w.dumps(config_to_dict(cfg)))


def one_line_lists(text: str) -> str:
    """TOML text from tomli_w with each list of scalars on one line (tomli_w writes one item a line)."""
    out: list[str] = []
    items: list[str] | None = None
    for line in text.splitlines(keepends=True):
        if items is None and line.endswith(" = [\n"):
            out.append(line[:-1])
            items = []
        elif items is not None and line.strip() == "]":
            out.append(", ".join(items) + "]\n")
            items = None
        elif items is not None:
            if line.lstrip()[:1] in "[{":  # a nested list or table: left as tomli_w wrote it
                return text
            items.append(line.strip().removesuffix(","))
        else:
            out.append(line)
    return "".join(out)


def toml_value(v: Any) -> str:
    """One value as TOML writes it (a list on one line): ``1.0``, ``"ccw"``, ``[2900.0, 2000.0]``."""
    import tomli_w

    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return tomli_w.dumps({"v": v}).split("=", 1)[1].strip()


def _owner(cfg: Config, dotted: str) -> tuple[Any, str]:
    """(the parameter dataclass holding ``section.key`` or ``controller.vehicle.key``, the key); ConfigError if none."""
    keys = dotted.split(".")
    section = keys[0]
    if section not in SECTION_ORDER:
        raise ConfigError(f"unknown section [{section}]; known sections: {', '.join(SECTION_ORDER)}")
    obj = getattr(cfg, section)
    rest = keys[1:]
    if isinstance(obj, ControllerConfig) and len(rest) == 2 and rest[0] in BELIEF_TABLES:
        obj, rest = getattr(obj, rest[0]), rest[1:]
    elif isinstance(obj, (PartConfig, ControllerConfig)):
        if rest == ["kind"]:
            return obj, "kind"
        obj = obj.params
    if len(rest) != 1:
        raise ConfigError(f"{dotted}: expected section.key, e.g. vehicle.mu")
    if rest[0] not in {f.name for f in fields(obj)}:
        raise ConfigError(f"unknown key {dotted}; known keys: {', '.join(f.name for f in fields(obj))}")
    return obj, rest[0]


def field_of(cfg: Config, dotted: str) -> dataclasses.Field:
    """The dataclass field (with its unit, doc and range in ``metadata``) behind a dotted key of ``cfg``."""
    obj, name = _owner(cfg, dotted)
    return next(f for f in fields(obj) if f.name == name)


def key_type(cfg: Config, dotted: str) -> type:
    """The Python type of the value behind a dotted key of ``cfg`` (``kind`` keys are str)."""
    obj, name = _owner(cfg, dotted)
    return get_type_hints(type(obj))[name]
