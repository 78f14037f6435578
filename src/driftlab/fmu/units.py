"""FMI 2.0 units of the FMUs' Real variables, from the units driftlab writes (``"m/s"``, ``"N m"``, ``"1/(m s)"``,
``"deg/s^2"``, ``"-"``; not in the paper).

Each unit is a product of symbols with integer powers, ``a b^2/(c d)``; its ``<Unit>`` in
``<UnitDefinitions>`` gives the exponents of the SI base units (and rad) and, for degrees, the
factor to radians, as FMI 2.0 section 2.2.2 defines them. ``-`` (dimensionless) is FMI's ``1``.
"""

from __future__ import annotations

import math
from xml.etree import ElementTree as ET

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
"""The base units FMI 2.0's <BaseUnit> counts."""
SYMBOLS = {"kg": ({"kg": 1}, 1.0), "m": ({"m": 1}, 1.0), "s": ({"s": 1}, 1.0), "A": ({"A": 1}, 1.0),
           "K": ({"K": 1}, 1.0), "rad": ({"rad": 1}, 1.0), "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
           "deg": ({"rad": 1}, math.pi / 180.0), "1": ({}, 1.0)}
"""Symbol: (base exponents, factor to the base units)."""


def fmi_name(unit: str) -> str:
    """The FMI unit name of a driftlab unit (``-`` and an empty unit are dimensionless: ``1``)."""
    unit = unit.strip()
    return "1" if unit in ("", "-") else unit


def _side(text: str, sign: int, exps: dict, factor: float) -> float:
    for token in text.strip().strip("()").split():
        sym, _, power = token.partition("^")
        if sym not in SYMBOLS:
            raise ValueError(f"unit symbol {sym!r} unknown (known: {', '.join(SYMBOLS)})")
        base, f = SYMBOLS[sym]
        n = sign * int(power or 1)
        for k, e in base.items():
            exps[k] = exps.get(k, 0) + n * e
        factor *= f ** n
    return factor


def base_units(unit: str) -> tuple[dict[str, int], float]:
    """(exponents of the base units, factor) of ``unit``: ``"N m"`` -> ({kg: 1, m: 2, s: -2}, 1.0)."""
    num, _, den = fmi_name(unit).partition("/")
    exps: dict[str, int] = {}
    factor = _side(num, 1, exps, 1.0)
    if den:
        factor = _side(den, -1, exps, factor)
    return {k: v for k, v in exps.items() if v}, factor


def unit_definitions(names) -> ET.Element:
    """The ``<UnitDefinitions>`` element of the FMI unit ``names``."""
    node = ET.Element("UnitDefinitions")
    for name in sorted(set(names)):
        exps, factor = base_units(name)
        attrs = {k: str(exps[k]) for k in BASE if k in exps}
        if factor != 1.0:
            attrs["factor"] = repr(factor)
        ET.SubElement(ET.SubElement(node, "Unit", name=name), "BaseUnit", attrs)
    return node
