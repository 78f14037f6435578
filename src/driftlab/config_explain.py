"""``driftlab config --explain``: the resolved config as valid TOML with every key's unit, meaning and range as a
comment (split from :mod:`driftlab.config`, which parses and checks; this only writes)."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from driftlab.config import (
    BELIEF_TABLES, SECTION_ORDER, Config, ControllerConfig, PartConfig, part_registries, toml_value,
)
from driftlab.params import UNITS_NOTE

RANGE_WORDS = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="), ("ne", "!="))


def range_text(meta: dict) -> str:
    """``"; range > 0, <= 2"``: the bounds a field's metadata checks (:func:`check_range`), empty where it has none."""
    bounds = [f"{word} {meta[key]:g}" for key, word in RANGE_WORDS if key in meta]
    return f"; range {', '.join(bounds)}" if bounds else ""


def explain(cfg: Config | None = None) -> str:
    """The resolved config as valid TOML, every key with its unit and meaning as a comment."""
    cfg = cfg if cfg is not None else Config()
    value = toml_value

    def table(header: str, doc: str, obj: Any, lead: dict[str, tuple[Any, str]] | None = None) -> list[str]:
        lines = [f"[{header}]  # {doc}"]
        for k, (v, comment) in (lead or {}).items():
            lines.append(f"{k} = {value(v)}  # {comment}")
        for f in fields(obj):
            lines.append(f"{f.name} = {value(getattr(obj, f.name))}  # [{f.metadata['unit']}] {f.metadata['doc']}"
                         + range_text(f.metadata))
        return lines + [""]

    regs = part_registries()
    lines: list[str] = [f"# {UNITS_NOTE}", ""]
    for section in SECTION_ORDER:
        obj = getattr(cfg, section)
        if isinstance(obj, (PartConfig, ControllerConfig)):
            reg = regs[section]
            kind = reg[obj.kind]
            reads = f"; it also reads {', '.join(kind.sections)}" if kind.sections else ""
            own = "".join(f"; {own} replaces {shared}" for shared, own in (kind.replaces or {}).items())
            lead = {"kind": (obj.kind, f"one of {', '.join(reg.names())}: {kind.doc}{reads}{own}")}
            lines += table(section, f"the {section}, chosen by kind ({reg.factory_doc})", obj.params, lead)
            if isinstance(obj, ControllerConfig):
                for t in BELIEF_TABLES:
                    lines += table(f"controller.{t}", f"the controller's belief of [{t}]; a key not given takes [{t}]'s value",
                                   getattr(obj, t))
        else:
            lines += table(section, type(obj).__doc__.splitlines()[0], obj)
    return "\n".join(lines)
