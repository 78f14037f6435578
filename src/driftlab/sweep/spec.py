"""What a sweep runs: :class:`Sweep` (base config, grid or draws, matched) and the parsing of its axes."""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass, field
from collections.abc import Iterable
from numbers import Integral, Real
from typing import Any, Mapping, Sequence

import numpy as np

from driftlab.config import BELIEF_TABLES, Config, config_from_dict, config_to_dict, key_type, set_nested
from driftlab.errors import ConfigError, DriftlabInputError

MAX_RUNS = 1_000_000
"""Most runs one sweep takes (its rows are held in memory)."""
DEFAULT_SPREADS = (("vehicle.mu", "abs", 0.6, 1.0), ("vehicle.m", "rel", 0.85, 1.15), ("vehicle.Iz", "rel", 0.85, 1.15))
GRID, MONTE_CARLO = "grid", "monte_carlo"
"""The two modes, as sweep.json's ``definition.mode`` names them."""


def apply_overrides(base: dict, overrides: dict[str, Any], matched: bool = False) -> dict:
    """A copy of the nested config dict ``base`` with ``{"section.key": value}`` set.

    ``matched``: a truth key (``vehicle.*``, ``tire.*``) is set in the controller's belief too.
    """
    data = copy.deepcopy(base)
    for name, value in overrides.items():
        keys = name.split(".")
        set_nested(data, keys, value)
        if matched and keys[0] in BELIEF_TABLES:
            set_nested(data, ["controller", *keys], value)
    return data


# --------------------------------------------------------------------------- parsing


def _numeric_key(cfg: Config, name: Any, where: str) -> type:
    """The type (float or int) of config key ``name`` in ``cfg``; an input error (``where`` first) if unknown or not
    a number."""
    if not isinstance(name, str) or "." not in name:
        raise ConfigError(f"{where}: expected a key section.key, e.g. vehicle.mu, got {name!r}")
    try:
        tp = key_type(cfg, name)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if tp not in (float, int):
        raise ConfigError(f"{where}: {name} is not a number and cannot be swept")
    return tp


def _number(s: str, what: str, where: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise ConfigError(f"{where}: {what} {s.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise ConfigError(f"{where}: {what} must be finite")
    return v


def _check_value(where: str, what: str, v: Any, tp: type) -> None:
    """The one check of a swept value (a grid value, a --vary start or stop, a spread's end): a finite number, and
    a whole one for an int key (``mpc.Np``); else one line, ``where`` first."""
    if not (isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v)
            and (tp is float or float(v).is_integer())):
        raise ConfigError(f"{where}: {what} {v!r} is not {'a whole number' if tp is int else 'a finite number'}")


def _split_range(cfg: Config, text: str, fields: tuple[str, ...], example: str) -> tuple[str, type, list[str]]:
    """``section.key=a:b[:c]`` -> (key, its type, the ``len(fields)`` parts), with one-line errors."""
    form, where = ":".join(fields), repr(text)
    if "=" not in text:
        raise ConfigError(f"{where}: expected section.key={form}, e.g. {example}")
    name, rhs = (s.strip() for s in text.split("=", 1))
    tp = _numeric_key(cfg, name, where)
    parts = rhs.split(":")
    if len(parts) != len(fields):
        raise ConfigError(f"{where}: expected {form} after '=', e.g. {example}")
    return name, tp, parts


def parse_vary(cfg: Config, text: str) -> tuple[str, list]:
    """``section.key=start:stop:count`` -> (key, values); errors start with ``text`` (the CLI adds its flag)."""
    name, tp, parts = _split_range(cfg, text, ("start", "stop", "count"), "vehicle.mu=0.6:1.0:5")
    where = repr(text)
    start = _number(parts[0], "start", where)
    stop = _number(parts[1], "stop", where)
    for what, v in (("start", start), ("stop", stop)):
        _check_value(where, what, v, tp)
    try:
        count = int(parts[2])
    except ValueError:
        raise ConfigError(f"{where}: count {parts[2].strip()!r} is not a whole number") from None
    if count > MAX_RUNS:
        raise ConfigError(f"{where}: count {count} is more than {MAX_RUNS} runs per sweep")
    if count < 1:
        raise ConfigError(f"{where}: count must be >= 1, got {count}")
    grid = np.linspace(start, stop, count)
    if tp is int:  # the inner values rounded to whole numbers; a count that rounds to repeats: Sweep.grid refuses
        values = [int(round(v)) for v in grid]
    else:
        # 12 significant digits: the grid's values as written (0.7, not linspace's 0.7000000000000001; 0, not
        # -1.1e-16), in sweep.csv and in the runs alike
        scale = max(abs(start), abs(stop))
        values = [0.0 if abs(v) <= 1e-12 * scale else float(f"{v:.12g}") for v in grid]
    return name, values


def parse_spread(cfg: Config, text: str) -> tuple[str, float, float, type]:
    """``section.key=low:high`` -> (key, low, high, type); errors start with ``text`` (the CLI adds its flag).
    :meth:`Sweep.draws` checks the pair (low <= high)."""
    name, tp, parts = _split_range(cfg, text, ("low", "high"), "vehicle.mu=0.6:1.0")
    return name, _number(parts[0], "low", repr(text)), _number(parts[1], "high", repr(text)), tp


def _axis(cfg: Config, name: Any, values: Any) -> tuple[str, tuple]:
    """A grid axis (key, its values as numbers of the key's type), or one line naming what is wrong."""
    where = f"grid axis {name}"
    tp = _numeric_key(cfg, name, where)
    if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
        raise ConfigError(f"{where}: expected a list of values, got {values!r}")
    values = list(values)
    if not values:
        raise ConfigError(f"{where} has no values (an empty grid runs nothing)")
    for v in values:
        _check_value(where, "value", v, tp)
    out = tuple(int(v) if tp is int else float(v) for v in values)
    seen: set = set()
    if (twice := next((v for v in out if v in seen or seen.add(v)), None)) is not None:
        hint = (" (a whole-number key's start:stop:count rounds its values: count at most |stop - start| + 1)"
                if tp is int else "")
        raise ConfigError(f"{where}: value {twice:g} comes more than once, the same run twice{hint}")
    return name, out


def _spread(cfg: Config, spread: Any) -> tuple[str, float, float, type]:
    """A Monte Carlo spread (key, low, high, type) from (key, low, high[, type]), or one line naming what is wrong."""
    parts = tuple(spread) if isinstance(spread, (tuple, list)) else ()
    if len(parts) not in (3, 4):
        raise ConfigError(f"spread {spread!r}: expected (section.key, low, high) or (section.key, low, high, type)")
    name, low, high = parts[:3]
    where = f"spread {name}"
    tp = _numeric_key(cfg, name, where)
    if len(parts) == 4:
        if parts[3] not in (float, int):
            raise ConfigError(f"{where}: type must be float or int, got {parts[3]!r}")
        tp = parts[3]
    for end, v in (("low", low), ("high", high)):  # an int key's draws are rounded: its ends whole numbers
        _check_value(where, end, v, tp)
    if low > high:
        raise ConfigError(f"{where}: low {low:g} is above high {high:g}")
    return name, float(low), float(high), tp


# --------------------------------------------------------------------------- building the runs


def grid_runs(axes: list[tuple[str, list]]) -> list[dict[str, Any]]:
    """The Cartesian product of the axes, first axis slowest."""
    names = [a[0] for a in axes]
    return [dict(zip(names, combo)) for combo in itertools.product(*(a[1] for a in axes))]


def monte_carlo_runs(n: int, seed: int, spreads: list[tuple[str, float, float, type]]) -> list[dict[str, Any]]:
    """N draws; draw i from child i of ``SeedSequence(seed).spawn(n)``, its noise seed from the same child."""
    runs = []
    for child in np.random.SeedSequence(seed).spawn(n):
        rng = np.random.default_rng(child)
        draw: dict[str, Any] = {}
        for name, low, high, tp in spreads:
            v = float(rng.uniform(low, high))
            draw[name] = int(round(v)) if tp is int else v
        draw["measurement.seed"] = int(child.generate_state(1, dtype=np.uint32)[0])
        runs.append(draw)
    return runs


def default_spreads(base: dict) -> list[tuple[str, float, float, type]]:
    """The truth's road mu in [0.6, 1.0], mass and yaw inertia within +-15 % of ``base``'s."""
    out = []
    for name, kind, lo, hi in DEFAULT_SPREADS:
        if kind == "rel":
            section, key = name.split(".")
            v0 = float(base[section][key])
            lo, hi = lo * v0, hi * v0
        out.append((name, lo, hi, float))
    return out


TRUTH_SECTIONS = ("vehicle", "tire", "plant", "road")
"""The sections of the simulated car and road: the truth of a robustness study."""


def side_of(name: str) -> str:
    """sweep.json's side of a varied key: "truth" (vehicle.*, tire.*, plant.*, road.*), "belief" (the controller's
    controller.vehicle.*, controller.tire.*) or "setting" (any other: mpc.*, the controller's options, path.*, ...)."""
    keys = name.split(".")
    if keys[0] in TRUTH_SECTIONS:
        return "truth"
    return "belief" if keys[0] == "controller" and len(keys) > 2 and keys[1] in BELIEF_TABLES else "setting"


def _once(names: Sequence[str], what: str) -> None:
    dup = {n for n in names if list(names).count(n) > 1}
    if dup:
        raise DriftlabInputError(f"{what} {sorted(dup)[0]} given more than once")


# --------------------------------------------------------------------------- the definition


@dataclass(frozen=True)
class Sweep:
    """A sweep's definition: the resolved ``base`` config and the runs over it, a grid or Monte Carlo draws.

    Build it with :meth:`grid` or :meth:`draws`; :func:`driftlab.sweep.run_sweep` runs it. ``matched``
    mirrors each truth override (``vehicle.*``, ``tire.*``) into the controller's belief. ``origin`` says
    how the base was given (``config_file``, ``set``): recorded in sweep.json, not compared on --resume.
    """

    base: Config
    mode: str
    axes: tuple[tuple[str, tuple], ...] = ()
    samples: int = 0
    seed: int = 0
    spreads: tuple[tuple[str, float, float, type], ...] = ()
    spread_defaulted: bool = False
    matched: bool = False
    origin: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def grid(cls, base: Config, axes: Sequence[tuple[str, Sequence]] | Mapping[str, Sequence], matched: bool = False,
             origin: Mapping[str, Any] | None = None) -> "Sweep":
        """The Cartesian product of ``axes`` (``{"section.key": values}`` or (key, values) pairs), first slowest."""
        items = list(axes.items()) if isinstance(axes, Mapping) else list(axes)
        if not items:
            raise DriftlabInputError('a grid sweep needs at least one axis, e.g. {"vehicle.mu": [0.6, 0.8, 1.0]}')
        if not all(isinstance(a, (tuple, list)) and len(a) == 2 for a in items):
            raise DriftlabInputError("grid axes must be {section.key: values} or (section.key, values) pairs")
        _once([n for n, _ in items], "grid axis")
        checked = tuple(_axis(base, n, v) for n, v in items)
        total = math.prod(len(v) for _, v in checked)
        if total > MAX_RUNS:
            raise DriftlabInputError(f"the grid has {total} points; at most {MAX_RUNS} runs per sweep")
        return cls(base, GRID, axes=checked, matched=matched, origin=dict(origin or {}))

    @classmethod
    def draws(cls, base: Config, samples: int, seed: int, spreads: Sequence[tuple] | None = None,
              matched: bool = False, origin: Mapping[str, Any] | None = None) -> "Sweep":
        """``samples`` Monte Carlo draws seeded from ``seed``; ``spreads``: (key, low, high, type) each drawn
        uniformly (default :data:`DEFAULT_SPREADS`; an int key's draw rounded to the nearest whole number, its ends
        whole numbers); each draw's ``measurement.seed`` comes from ``seed``."""
        if not (isinstance(samples, Integral) and not isinstance(samples, bool) and 1 <= samples <= MAX_RUNS):
            raise DriftlabInputError(f"samples must be a whole number from 1 to {MAX_RUNS}, got {samples!r}")
        if not (isinstance(seed, Integral) and not isinstance(seed, bool) and seed >= 0):
            raise DriftlabInputError(f"seed must be a whole number >= 0, got {seed!r}")
        chosen = [_spread(base, s) for s in spreads] if spreads else default_spreads(config_to_dict(base))
        names = [s[0] for s in chosen]
        _once(names, "spread")
        if "measurement.seed" in names:
            raise DriftlabInputError("spread measurement.seed: the noise seed of each draw comes from the sweep's seed")
        return cls(base, MONTE_CARLO, samples=int(samples), seed=int(seed), spreads=tuple(chosen),
                   spread_defaulted=not spreads, matched=matched, origin=dict(origin or {}))

    @property
    def n_runs(self) -> int:
        return math.prod(len(v) for _, v in self.axes) if self.mode == GRID else self.samples

    @property
    def varied(self) -> list[str]:
        """The keys each row carries, in sweep.csv's order."""
        if self.mode == GRID:
            return [n for n, _ in self.axes]
        return [*(s[0] for s in self.spreads), "measurement.seed"]

    @property
    def path_name(self) -> str:
        from driftlab.paths import build_path

        return build_path(self.base.path, self.base.controller.vehicle).name

    def first(self) -> dict[str, Any]:
        """The overrides of run 0 (draw 0 alone is the first of N: child i of the seed's spawn, whatever N)."""
        if self.mode == GRID:
            return {n: v[0] for n, v in self.axes}
        return monte_carlo_runs(1, self.seed, list(self.spreads))[0]

    def runs(self) -> list[dict[str, Any]]:
        """Every run's overrides, in run order."""
        if self.mode == GRID:
            return grid_runs([(n, list(v)) for n, v in self.axes])
        return monte_carlo_runs(self.samples, self.seed, list(self.spreads))

    def definition(self) -> dict:
        """sweep.json's ``definition`` (and the journal's: what --resume compares)."""
        cfg = self.base
        if self.mode == GRID:
            head: dict = {"mode": GRID, "vary": {n: list(v) for n, v in self.axes}, "shape": [len(v) for _, v in self.axes]}
        else:
            head = {"mode": MONTE_CARLO, "samples": self.samples, "seed": self.seed,
                    "spread": {n: [lo, hi] for n, lo, hi, _ in self.spreads}, "spread_defaulted": self.spread_defaulted}
        return {**head, "path": self.path_name, "plant": cfg.plant.kind, "controller": cfg.controller.kind,
                "estimator": cfg.estimator.kind, "duration": cfg.scenario.duration, "matched": self.matched,
                "sides": {n: side_of(n) for n in self.varied if n != "measurement.seed"},
                **{"config_file": None, "set": [], **self.origin}, "base_config": config_to_dict(cfg)}

    def check(self, runs: list[dict[str, Any]] | None = None) -> None:
        """Refuse, before anything runs, a sweep with a point that is not a valid config: every grid point
        (each one chosen by the user), or a spread's low or high end. (A combination of drawn values that
        fails a check across keys is data: a row with status ``error``.)"""
        base = config_to_dict(self.base)
        if self.mode == GRID:
            for i, ov in enumerate(self.runs() if runs is None else runs):
                try:
                    config_from_dict(apply_overrides(base, ov, self.matched))
                except ConfigError as exc:
                    point = ", ".join(f"{k}={v:g}" for k, v in ov.items())
                    raise ConfigError(f"grid point {i} ({point}) is not a valid config: {exc}") from None
            return
        for name, low, high, tp in self.spreads:
            for end, v in (("low", low), ("high", high)):
                try:
                    config_from_dict(apply_overrides(base, {name: int(round(v)) if tp is int else v}, self.matched))
                except ConfigError as exc:
                    raise ConfigError(f"spread {name} from {low:g} to {high:g}: its {end} end {v:g} is not a valid "
                                      f"config: {exc}") from None
