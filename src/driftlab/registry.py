"""One registry per kind of part (paths, plants, controllers): ``{name: Kind}``.

A part kind is one module that defines a frozen parameter dataclass (fields made
with :func:`driftlab.config.param`, so they carry units, docs and ranges) and a
factory, and registers both under a name::

    @PLANTS.register("my-plant", MyPlantParams, doc="...")
    def build_my_plant(cfg, params): ...

The config's ``[plant] kind = "my-plant"`` then selects it, its other keys fill
``MyPlantParams``, and ``driftlab config --explain`` lists them. Nothing else names
the kind.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from driftlab.errors import ConfigError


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


class Registry:
    """Kinds of one part, by name, in registration order."""

    def __init__(self, part: str, factory_doc: str):
        self.part = part
        self.factory_doc = factory_doc
        self._kinds: dict[str, Kind] = {}

    def register(self, name: str, params: type, doc: str, check: Callable[[Any], None] | None = None,
                 profiles: dict[str, dict[str, Any]] | None = None):
        """Decorator: register the decorated factory as kind ``name``."""

        def deco(build):
            if name in self._kinds:
                raise ValueError(f"{self.part} kind {name!r} registered twice")
            self._kinds[name] = Kind(name, params, build, doc, check, profiles)
            return build

        return deco

    def unregister(self, name: str) -> None:
        """Remove kind ``name`` (a plug-in that is unloaded; tests that register a kind)."""
        self._kinds.pop(name, None)

    def __getitem__(self, name: str) -> Kind:
        try:
            return self._kinds[name]
        except KeyError:
            raise ConfigError(f"unknown {self.part} kind {name!r}; known: {', '.join(self._kinds)}") from None

    def profile_sets(self, kind: str, name: str, section: str | None = None, flag: str = "--profile") -> list[str]:
        """Kind ``kind``'s named profile ``name`` as ``section.key=value`` overrides (``section``: the part's;
        ``flag``: the option that asked for it, for the error)."""
        import tomli_w

        profiles = self[kind].profiles or {}
        if name not in profiles:
            known = f"its profiles: {', '.join(profiles)}" if profiles else "it has none"
            raise ConfigError(f"{flag} {name!r}: {self.part} kind {kind!r} has no such profile; {known}")
        section = section or self.part
        return [f"{section}.{k}={tomli_w.dumps({'v': v}).split('=', 1)[1].strip()}" for k, v in profiles[name].items()]

    def __contains__(self, name: str) -> bool:
        return name in self._kinds

    def names(self) -> tuple[str, ...]:
        return tuple(self._kinds)
