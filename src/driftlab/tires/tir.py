"""Reader for ``.tir`` tyre property files (MF 5.2 / PAC2002 family).

The format: ``[SECTION]`` headers, ``KEY = value`` lines, values numbers or
quoted strings, comments after ``$`` (anywhere outside quotes) and lines that
start with ``!``. Table sections such as ``[SHAPE]`` hold rows of bare numbers
(and a ``{column names}`` line); those rows are kept but not interpreted.

:func:`read_tir` returns a :class:`TirFile` (every key of every section);
:func:`mf52_coefficients` picks the coefficients the combined-slip Magic
Formula of :mod:`driftlab.tires.mf52` needs into a frozen :class:`Mf52Coefficients`.

Defaults follow the standard: a missing scaling factor (``L*``) is 1; a
missing higher-order coefficient (load variation, shift, curvature, combined
slip curvature/shift, kappa-induced side force, relaxation) is 0, as Adams
and MFeval do. The basic coefficients of each characteristic (see
``REQUIRED``) have no default: a file without them is an error, as is a file
without the sections that must hold them. Every error is a
:class:`~driftlab.errors.DriftlabInputError` with a one-line message naming
the file and the key, section or line.

Combined slip: a file with none of the combined-slip coefficients (no ``R*``
key, common in public sets) is accepted; its coefficients say
``combined_slip = "friction-ellipse"`` and :mod:`driftlab.tires.mf52` combines
the pure-slip forces by a friction ellipse (not PAC2002; docs/double-track.md).
Loading such a file logs one warning line (logger ``driftlab``, once per file
and process). A file with some but not all of ``COMBINED_REQUIRED`` is an error
(most likely truncated or edited by hand).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, fields
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from driftlab.errors import DriftlabInputError, file_problem

#: Sections a usable file must contain.
REQUIRED_SECTIONS = ("DIMENSION", "VERTICAL", "LONGITUDINAL_COEFFICIENTS", "LATERAL_COEFFICIENTS")

#: Keys with no default (basic coefficients of each characteristic).
REQUIRED = (
    "FNOMIN", "UNLOADED_RADIUS",
    "PCX1", "PDX1", "PDX2", "PEX1", "PKX1", "PKX2", "PKX3",
    "PCY1", "PDY1", "PDY2", "PEY1", "PEY2", "PKY1", "PKY2",
)

#: Basic combined-slip coefficients: all of them, or none (then the friction ellipse).
COMBINED_REQUIRED = ("RBX1", "RBX2", "RCX1", "RBY1", "RBY2", "RCY1")

#: Values of :attr:`Mf52Coefficients.combined_slip`.
PAC2002 = "pac2002"
FRICTION_ELLIPSE = "friction-ellipse"

_log = logging.getLogger("driftlab")
_warned: set[str] = set()  # files already reported as lacking combined-slip coefficients

#: Units the reader accepts (no conversion is done).
_UNITS = {
    "LENGTH": ("meter", "metre", "m"),
    "FORCE": ("newton", "n"),
    "ANGLE": ("radian", "radians", "rad"),
    "MASS": ("kg", "kilogram"),
    "TIME": ("second", "sec", "s"),
}

_TABLE_SECTIONS = ("SHAPE",)


@dataclass(frozen=True)
class TirFile:
    """Every ``KEY = value`` of a ``.tir`` file, by section (upper-case names)."""

    path: str
    sections: Mapping[str, Mapping[str, float | str]]

    def find(self, key: str) -> tuple[str, float | str] | None:
        """``(section, value)`` of ``key`` in whichever section holds it, or None."""
        key = key.upper()
        for name, items in self.sections.items():
            if key in items:
                return name, items[key]
        return None

    def number(self, key: str, default: float | None = None) -> float:
        """The numeric value of ``key``; ``default`` if absent (error if no default)."""
        hit = self.find(key)
        if hit is None:
            if default is None:
                raise DriftlabInputError(f"{self.path}: missing key {key.upper()}")
            return float(default)
        section, value = hit
        if isinstance(value, str):
            raise DriftlabInputError(f"{self.path}: key {key.upper()} in [{section}] must be a number, got '{value}'")
        return value


def _strip_comment(line: str) -> str:
    """Drop a ``$`` comment that is outside quotes; ``!`` lines are dropped by the caller."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "$":
            return line[:i]
    return line


def _is_number_row(text: str) -> bool:
    try:
        [float(t) for t in text.split()]
    except ValueError:
        return False
    return True


def parse_tir(text: str, path: str = "<string>") -> TirFile:
    """Parse ``.tir`` text; ``path`` is used in error messages only."""
    sections: dict[str, dict[str, float | str]] = {}
    current: str | None = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped or stripped.startswith("!") or stripped.startswith("$"):
            continue
        line = _strip_comment(raw).strip()
        if not line:
            continue
        if line.startswith("["):
            if not line.endswith("]") or len(line) < 3:
                raise DriftlabInputError(f"{path}: line {lineno}: malformed section header {line!r}")
            current = line[1:-1].strip().upper()
            if current in sections:
                raise DriftlabInputError(f"{path}: line {lineno}: section [{current}] appears twice")
            sections[current] = {}
            continue
        if current is None:
            raise DriftlabInputError(f"{path}: line {lineno}: {line!r} before the first [SECTION] header")
        if "=" not in line:
            if current in _TABLE_SECTIONS and (line.startswith("{") or _is_number_row(line)):
                continue
            raise DriftlabInputError(f"{path}: line {lineno}: expected KEY = value in [{current}], got {line!r}")
        key, value_text = (s.strip() for s in line.split("=", 1))
        key = key.upper()
        if not key or not all(c.isalnum() or c == "_" for c in key):
            raise DriftlabInputError(f"{path}: line {lineno}: malformed key {key!r} in [{current}]")
        if not value_text:
            raise DriftlabInputError(f"{path}: line {lineno}: key {key} in [{current}] has no value")
        value: float | str
        if value_text[0] in "'\"":
            q = value_text[0]
            if len(value_text) < 2 or value_text[-1] != q:
                raise DriftlabInputError(f"{path}: line {lineno}: key {key} in [{current}]: unterminated string {value_text!r}")
            value = value_text[1:-1]
        else:
            try:
                value = float(value_text)
            except ValueError:
                raise DriftlabInputError(
                    f"{path}: line {lineno}: key {key} in [{current}]: value {value_text!r} is neither a number nor a quoted string"
                ) from None
            if not math.isfinite(value):
                raise DriftlabInputError(f"{path}: line {lineno}: key {key} in [{current}] is not finite: {value_text!r}")
        if key in sections[current]:
            raise DriftlabInputError(f"{path}: line {lineno}: key {key} appears twice in [{current}]")
        sections[current][key] = value
    frozen = MappingProxyType({k: MappingProxyType(v) for k, v in sections.items()})
    return TirFile(path=path, sections=frozen)


def read_tir(path: str | Path) -> TirFile:
    """Read and parse a ``.tir`` file."""
    p = Path(path)
    if (why := file_problem(p)) is not None:
        raise DriftlabInputError(f"tyre file {p} {why}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        text = p.read_text(encoding="latin-1")
    return parse_tir(text, str(p))


def shipped_tir_path() -> Path:
    """The ``.tir`` file shipped with driftlab (see its header for the source)."""
    return Path(__file__).resolve().parent.parent / "data" / "mf_185_80R14.tir"


@dataclass(frozen=True)
class Mf52Coefficients:
    """The coefficients of the combined-slip MF 5.2 / PAC2002 at zero camber (SI units)."""

    source: str
    FNOMIN: float
    UNLOADED_RADIUS: float
    # scaling factors (default 1)
    LFZO: float = 1.0
    LCX: float = 1.0
    LMUX: float = 1.0
    LEX: float = 1.0
    LKX: float = 1.0
    LHX: float = 1.0
    LVX: float = 1.0
    LCY: float = 1.0
    LMUY: float = 1.0
    LEY: float = 1.0
    LKY: float = 1.0
    LHY: float = 1.0
    LVY: float = 1.0
    LXAL: float = 1.0
    LYKA: float = 1.0
    LVYKA: float = 1.0
    LSGKP: float = 1.0
    LSGAL: float = 1.0
    # pure longitudinal
    PCX1: float = 0.0
    PDX1: float = 0.0
    PDX2: float = 0.0
    PEX1: float = 0.0
    PEX2: float = 0.0
    PEX3: float = 0.0
    PEX4: float = 0.0
    PKX1: float = 0.0
    PKX2: float = 0.0
    PKX3: float = 0.0
    PHX1: float = 0.0
    PHX2: float = 0.0
    PVX1: float = 0.0
    PVX2: float = 0.0
    # pure lateral
    PCY1: float = 0.0
    PDY1: float = 0.0
    PDY2: float = 0.0
    PEY1: float = 0.0
    PEY2: float = 0.0
    PEY3: float = 0.0
    PKY1: float = 0.0
    PKY2: float = 0.0
    PHY1: float = 0.0
    PHY2: float = 0.0
    PVY1: float = 0.0
    PVY2: float = 0.0
    # combined slip
    RBX1: float = 0.0
    RBX2: float = 0.0
    RCX1: float = 0.0
    REX1: float = 0.0
    REX2: float = 0.0
    RHX1: float = 0.0
    RBY1: float = 0.0
    RBY2: float = 0.0
    RBY3: float = 0.0
    RCY1: float = 0.0
    REY1: float = 0.0
    REY2: float = 0.0
    RHY1: float = 0.0
    RHY2: float = 0.0
    RVY1: float = 0.0
    RVY2: float = 0.0
    RVY4: float = 0.0
    RVY5: float = 0.0
    RVY6: float = 0.0
    # relaxation
    PTX1: float = 0.0
    PTX2: float = 0.0
    PTX3: float = 0.0
    PTY1: float = 0.0
    PTY2: float = 0.0
    combined_slip: str = PAC2002
    """How F_x0, F_y0 are combined: ``PAC2002`` (the R* coefficients) or ``FRICTION_ELLIPSE``."""

    def replace(self, **changes: float) -> "Mf52Coefficients":
        """A copy with some coefficients changed."""
        return dataclasses.replace(self, **changes)


#: The combined-slip coefficients (the R* fields above).
COMBINED_KEYS = tuple(f.name for f in fields(Mf52Coefficients) if f.name.startswith("R"))


def mf52_coefficients(tir: TirFile) -> Mf52Coefficients:
    """Check ``tir`` and pick the MF 5.2 coefficients (defaults as in the module doc)."""
    for section in REQUIRED_SECTIONS:
        if section not in tir.sections:
            raise DriftlabInputError(f"{tir.path}: missing section [{section}]")
    units = tir.sections.get("UNITS", {})
    for key, allowed in _UNITS.items():
        if key in units and str(units[key]).strip().lower() not in allowed:
            raise DriftlabInputError(f"{tir.path}: [UNITS] {key} = '{units[key]}' is not supported (SI only: {allowed[0]})")
    ellipse = not any(tir.find(key) is not None for key in COMBINED_KEYS)
    if not ellipse:
        for key in COMBINED_REQUIRED:
            if tir.find(key) is None:
                raise DriftlabInputError(f"{tir.path}: missing key {key} (a file with combined-slip coefficients "
                                         f"needs all of {', '.join(COMBINED_REQUIRED)}; with none, a friction ellipse is used)")
    values: dict[str, float] = {}
    for f in fields(Mf52Coefficients):
        if f.name in ("source", "combined_slip"):
            continue
        if f.name in REQUIRED:
            values[f.name] = tir.number(f.name)
        else:
            values[f.name] = tir.number(f.name, f.default)
    for key, low, high in (("FNOMIN", 100.0, 1e5), ("UNLOADED_RADIUS", 0.05, 3.0), ("LFZO", 0.1, 10.0)):
        if not low <= values[key] <= high:
            raise DriftlabInputError(f"{tir.path}: key {key} = {values[key]} is not plausible (allowed {low:g} to {high:g})")
    if values["PDX1"] == 0 or values["PDY1"] == 0 or values["PCX1"] == 0 or values["PCY1"] == 0:
        raise DriftlabInputError(f"{tir.path}: keys PCX1, PDX1, PCY1, PDY1 must be non-zero")
    if values["PKY2"] == 0:
        raise DriftlabInputError(f"{tir.path}: key PKY2 must be non-zero")
    if ellipse and tir.path not in _warned:
        _warned.add(tir.path)
        _log.warning(f"driftlab: warning: {tir.path} has no combined-slip coefficients (RBX1, RCX1, RBY1, ...): "
                     "its pure-slip forces are combined by a friction ellipse (docs/double-track.md)")
    return Mf52Coefficients(source=tir.path, combined_slip=FRICTION_ELLIPSE if ellipse else PAC2002, **values)


def load_mf52(path: str | Path | None = None) -> Mf52Coefficients:
    """Read ``path`` (the shipped file when None or empty) and return its MF 5.2 coefficients."""
    return mf52_coefficients(read_tir(path if path else shipped_tir_path()))
