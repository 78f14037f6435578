"""One registry per kind of part (paths, plants, controllers): ``{name: Kind}``.

A part kind is one module that defines a frozen parameter dataclass (fields made
with :func:`driftlab.config.param`, so they carry units, docs and ranges) and a
factory, and registers both under a name::

    @PLANTS.register("my-plant", MyPlantParams, doc="...")
    def build_my_plant(cfg, params): ...

The config's ``[plant] kind = "my-plant"`` then selects it, its other keys fill
``MyPlantParams``, and ``driftlab config --explain`` lists them. Nothing else names
the kind: a kind declares what it brings, and the generic layers (loop, sweep, results,
gym, FMU) read the declarations, never the name:

- ``columns``: the run's columns it writes, each a :class:`Column` with unit and meaning
  (docs/columns.md is generated from them, :mod:`driftlab.columns`);
- ``sections``: the config sections (``"mpc"``) or single keys (``"mpc.T"``) it reads besides its own table; a
  key of a shared table (:data:`driftlab.config.SHARED_TABLES`) that no part of a config reads is refused when it
  is set (:func:`driftlab.config.check_unread`);
- ``replaces``: ``{shared key: own key}`` where its own table holds the value (``{"mpc.compensation":
  "controller.compensation"}``: sideslip-mpc's own defaults; ``--compensation`` sets the key that owns it);
- ``profiles``: named parameter sets (not its defaults), ``--profile``: keys of its own table, or dotted keys of a
  section it reads (``"mpc.terminal_cost"``), which are set as they are;
- ``capabilities``: named traits the generic layers ask for (:data:`CAPABILITIES`);
- ``notes``: a function of the Config giving one line for the user, or None (the double-track plant's: its tyre is a
  .tir file's, not [tire]); the CLI prints :meth:`Kind.note` without naming the kind.

A registry made with ``package=`` imports every module of that package the first time it is
asked for a kind, so a kind module registers itself by being there: no list of imports to keep.
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass
from typing import Any, Callable, Iterable

from driftlab.errors import ConfigError


@dataclass(frozen=True)
class Column:
    """One column a part writes into a run's timeseries.csv: name (``{w}`` for one per wheel), unit, meaning."""

    name: str
    unit: str
    meaning: str


CAPABILITIES = {
    "wheels": "plant: simulates each wheel (per-wheel columns); the plant FMU's default",
    "drift-profile": "controller: reads the path's drift profile (a beta column, [path] beta)",
    "pass-through": "estimator: hands the controller the measurement unchanged",
    "online-mu": "estimator: hands the controller an online estimate of the road's mu; controller: uses it",
    "rwd-fws-drift": "controller: drifts a rear-driven, front-steered car (drivetrain rwd-fws)",
}
"""The capabilities a kind may declare, and what each means to the layers that ask for it."""


@dataclass(frozen=True)
class Kind:
    """One registered kind of a part."""

    name: str
    params: type
    """Frozen dataclass of the kind's parameters."""
    build: Callable[..., Any]
    """Factory; its arguments depend on the part (see each registry's doc)."""
    doc: str
    check: Callable[[Any], None] | None = None
    """Optional cross-section check called with the whole Config (raise ConfigError)."""
    profiles: dict[str, dict[str, Any]] | None = None
    """Named parameter sets of this kind (not its defaults), e.g. chosen for one class of path: ``--profile``."""
    columns: tuple[Column, ...] = ()
    """The columns it adds to a run's rows (its diagnostics, a plant's extra columns, an estimator's)."""
    sections: tuple[str, ...] = ()
    """Config sections it reads besides its own table (e.g. a controller's ``mpc``, a plant's ``tire``)."""
    capabilities: frozenset[str] = frozenset()
    """Names from :data:`CAPABILITIES`."""
    replaces: dict[str, str] | None = None
    """``{shared dotted key: key of its own table}`` for what it holds in its own table instead."""
    notes: Callable[[Any], str | None] | None = None
    """Optional: one line for the user about a Config of this kind (a choice it makes that the config may not
    expect, e.g. a plant that takes its tyre from a file, not from [tire]), or None; :meth:`note`."""

    def note(self, cfg) -> str | None:
        """The kind's line about ``cfg`` (:attr:`notes`), None where it has none."""
        return None if self.notes is None else self.notes(cfg)

    def reads(self, dotted: str) -> bool:
        """Whether ``section.key`` is among what :attr:`sections` declares it reads (and its own table does not
        replace)."""
        if dotted in (self.replaces or {}):
            return False
        return dotted.split(".", 1)[0] in self.sections or dotted in self.sections

    def owner_of(self, dotted: str) -> str | None:
        """The dotted key that holds ``dotted``'s value for this kind: its own table's where it replaces it,
        ``dotted`` where it reads it, None where it does not."""
        own = (self.replaces or {}).get(dotted)
        if own is not None:
            return own
        return dotted if self.reads(dotted) else None

    def has(self, capability: str) -> bool:
        """Whether the kind declares ``capability`` (one of :data:`CAPABILITIES`)."""
        if capability not in CAPABILITIES:
            raise ValueError(f"unknown capability {capability!r}; known: {', '.join(CAPABILITIES)}")
        return capability in self.capabilities


class Registry:
    """Kinds of one part, by name (the order: :attr:`kinds`)."""

    def __init__(self, part: str, factory_doc: str, package: str | None = None):
        self.part = part
        self.factory_doc = factory_doc
        self.package = package
        """Package whose modules are imported (they register the kinds) before the first look-up."""
        self._kinds: dict[str, Kind] = {}
        self._loaded = package is None

    def _load(self) -> None:
        """Import every module of :attr:`package` once, in name order (a module registers its kinds on import)."""
        if self._loaded:
            return
        self._loaded = True
        pkg = importlib.import_module(self.package)
        for mod in sorted(m.name for m in pkgutil.iter_modules(pkg.__path__) if not m.name.startswith("_")):
            importlib.import_module(f"{self.package}.{mod}")

    @property
    def kinds(self) -> dict[str, Kind]:
        """Every registered kind by name: those of :attr:`package` by module name (whatever order the modules were
        imported in), then in registration order; the kinds registered elsewhere (a user's) after them."""
        self._load()
        prefix = f"{self.package}."

        def rank(item: tuple[int, Kind]) -> tuple:
            i, kind = item
            mod = kind.build.__module__
            return (0, mod, i) if self.package and mod.startswith(prefix) else (1, "", i)

        return {k.name: k for _, k in sorted(enumerate(self._kinds.values()), key=rank)}

    def register(self, name: str, params: type, doc: str, check: Callable[[Any], None] | None = None,
                 profiles: dict[str, dict[str, Any]] | None = None, columns: Iterable[Column] = (),
                 sections: Iterable[str] = (), capabilities: Iterable[str] = (), replaces: dict[str, str] | None = None,
                 notes: Callable[[Any], str | None] | None = None):
        """Decorator: register the decorated factory as kind ``name`` with what it declares (see the module doc)."""
        caps = frozenset(capabilities)
        unknown = caps - set(CAPABILITIES)
        if unknown:
            raise ValueError(f"{self.part} kind {name!r}: unknown capability {sorted(unknown)[0]!r}; "
                             f"known: {', '.join(CAPABILITIES)}")

        def deco(build):
            if name in self._kinds:
                raise ValueError(f"{self.part} kind {name!r} registered twice")
            self._kinds[name] = Kind(name, params, build, doc, check, profiles, tuple(columns), tuple(sections), caps,
                                     dict(replaces) if replaces else None, notes)
            return build

        return deco

    def with_capability(self, capability: str) -> tuple[str, ...]:
        """The kinds that declare ``capability``, in registration order."""
        return tuple(k.name for k in self.kinds.values() if k.has(capability))

    def unregister(self, name: str) -> None:
        """Remove kind ``name`` (a plug-in that is unloaded; tests that register a kind)."""
        self._kinds.pop(name, None)

    def __getitem__(self, name: str) -> Kind:
        self._load()
        try:
            return self._kinds[name]
        except KeyError:
            raise ConfigError(f"unknown {self.part} kind {name!r}; known: {', '.join(self.names())}") from None

    def profile_sets(self, kind: str, name: str, section: str | None = None, flag: str = "--profile") -> list[str]:
        """Kind ``kind``'s named profile ``name`` as ``section.key=value`` overrides (``section``: the part's, for a
        key without a dot; a dotted key, of a section the kind reads, as it is; ``flag``: the option that asked for
        it, for the error)."""
        import tomli_w

        profiles = self[kind].profiles or {}
        if name not in profiles:
            known = f"its profiles: {', '.join(profiles)}" if profiles else "it has none"
            raise ConfigError(f"{flag} {name!r}: {self.part} kind {kind!r} has no such profile; {known}")
        section = section or self.part
        return [f"{k if '.' in k else f'{section}.{k}'}={tomli_w.dumps({'v': v}).split('=', 1)[1].strip()}"
                for k, v in profiles[name].items()]

    def __contains__(self, name: str) -> bool:
        self._load()
        return name in self._kinds

    def names(self) -> tuple[str, ...]:
        return tuple(self.kinds)
