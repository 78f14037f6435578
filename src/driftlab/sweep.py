"""``driftlab sweep``: many closed-loop runs over a parameter grid or Monte Carlo draws.

Two ways of choosing the runs:

* grid: ``--vary section.key=start:stop:count`` (repeatable) gives the Cartesian
  product of the axes, each ``numpy.linspace(start, stop, count)`` (integer keys
  rounded);
* Monte Carlo: ``--samples N --seed S [--spread section.key=low:high ...]`` gives N
  draws. Draw i takes the i-th child of ``numpy.random.SeedSequence(S).spawn(N)``,
  samples every spread key uniformly in [low, high] from it, in the order given,
  and sets ``measurement.seed`` from it, so the noise of every run is reproducible.
  Without ``--spread``: vehicle.mu in [0.6, 1.0], vehicle.m and vehicle.Iz within
  +-15 % of the config's value.

Keys name their side: ``vehicle.*`` and ``tire.*`` are the truth (the road and the
plant), ``controller.vehicle.*`` and ``controller.tire.*`` the controller's belief.
Overrides are applied over the fully resolved base config, so varying the truth
leaves the belief at its nominal value (a robustness study); ``matched`` mirrors
each truth override into the belief (a parameter study).

The runs go to a process pool (default) or to Dask distributed (``--dask local``
or ``--dask tcp://host:port``), through :func:`driftlab.parallel.map_tasks`. Each
task is plain data; the worker (:func:`run_one`) builds the Config itself and never raises: a run that throws
is a row with ``status = "error"`` and the message in ``error``. Rows are sorted
by run index and hold only deterministic values, so the same sweep gives the same
rows whichever executor ran it; wall-clock figures (controller step time, run
time) go to the ``timing`` block of sweep.json instead.

A run whose worker process died (killed, out of memory) is a row with status ``lost``;
the other runs go on in a fresh pool.

Output, written atomically into ``--out``: ``sweep.csv`` (one row per run),
``sweep.json`` (the definition, a summary and the same rows) and ``sweep.png``.

While the runs go on, each finished row is appended to a journal beside ``--out``
(:class:`Journal`, ``.OUT.sweep-journal.jsonl``), so that an interrupted sweep resumes
(``--resume``) with the runs it has not finished; it is removed once the sweep is written.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import io
import itertools
import json
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from driftlab.config import BELIEF_TABLES, Config, config_from_dict, key_type, set_nested
from driftlab.errors import ConfigError, DriftlabInputError
from driftlab.parallel import WorkerLost, map_tasks
from driftlab.signals import STATE_NAMES

SWEEP_FILES = ("sweep.csv", "sweep.json", "sweep.png")
TIMING_KEYS = ("controller_step_us_median", "controller_step_us_p99")
"""Metrics that measure the machine, not the vehicle: kept out of the rows (they differ between runs)."""
DEFAULT_SPREADS = (("vehicle.mu", "abs", 0.6, 1.0), ("vehicle.m", "rel", 0.85, 1.15), ("vehicle.Iz", "rel", 0.85, 1.15))
E_D_METRICS = ("max_abs_lateral_error", "rms_lateral_error", "steady_state_lateral_error")
STOP_STATE_KEYS = (*STATE_NAMES, "e_d_true")
"""metrics.json's stop_state, one sweep.csv column each (``stop_x`` ...)."""
BYTES_PER_RUN = 4096
"""Parent memory per run: measured 2.4 kB (its task, its row, its sweep.csv text) with 36 columns; the
rest for sweep.json's copy of the rows."""
CONFIRM_SECONDS = 3600.0
"""A sweep estimated to take longer than this, or to need more than half the free memory, needs --yes."""


# --------------------------------------------------------------------------- the worker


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


def run_one(task: dict) -> dict:
    """Run one sweep task; plain data in, a plain dict row out. Never raises.

    ``task`` holds ``run`` (index), ``base`` (nested, resolved config dict: path, plant,
    controller and duration included), ``overrides`` (``{"section.key": value}``) and
    ``matched``. The row holds ``run``, the overrides under their own names, every
    metric, ``status`` and ``error``; the wall-clock figures are under ``_timing``.
    """
    row: dict[str, Any] = {"run": task.get("run")}
    row.update(task.get("overrides", {}))
    t0 = time.perf_counter()
    try:
        from driftlab.sim import simulate

        cfg = config_from_dict(apply_overrides(task["base"], task.get("overrides", {}), task.get("matched", False)))
        result = simulate(cfg, progress=False, prediction_times=())
        metrics = dict(result.metrics)
        timing = {k: metrics.pop(k, None) for k in TIMING_KEYS}
        status = metrics.pop("status")
        stop = metrics.pop("stop_state", None) or {}
        row.update(metrics)
        # one CSV column per state variable of the state that broke a limit (empty for a run held to the end)
        row.update({f"stop_{k}": stop.get(k) for k in STOP_STATE_KEYS})
        row["status"] = status
        row["error"] = ""
    except BaseException as exc:  # noqa: BLE001 - a failed run is a row, never a lost sweep
        if isinstance(exc, KeyboardInterrupt):
            raise
        msg = str(exc).splitlines()[0] if str(exc) else ""
        row["status"] = "error"
        row["error"] = f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__
        timing = {k: None for k in TIMING_KEYS}
    timing["wall_s"] = time.perf_counter() - t0
    row["_timing"] = timing
    return row


def error_row(task: dict, exc: BaseException) -> dict:
    """The row of a task whose worker itself failed: status ``lost`` when the process died
    (:class:`driftlab.parallel.WorkerLost`), else ``error``."""
    msg = str(exc).splitlines()[0] if str(exc) else ""
    return {"run": task["run"], **task["overrides"], "status": "lost" if isinstance(exc, WorkerLost) else "error",
            "error": f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__,
            "_timing": {**{k: None for k in TIMING_KEYS}, "wall_s": None}}


# --------------------------------------------------------------------------- parsing


def _numeric_key(cfg: Config, name: str, flag: str, text: str) -> type:
    """The type (float or int) of config key ``name`` in ``cfg``; an input error if unknown or not a number."""
    if "." not in name:
        raise ConfigError(f"{flag} {text!r}: expected section.key, e.g. vehicle.mu")
    try:
        tp = key_type(cfg, name)
    except ConfigError as exc:
        raise ConfigError(f"{flag} {text!r}: {exc}") from None
    if tp not in (float, int):
        raise ConfigError(f"{flag} {text!r}: {name} is not a number and cannot be swept")
    return tp


def _number(s: str, what: str, text: str, flag: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise ConfigError(f"{flag} {text!r}: {what} {s.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise ConfigError(f"{flag} {text!r}: {what} must be finite")
    return v


def _split_range(cfg: Config, text: str, flag: str, fields: tuple[str, ...], example: str) -> tuple[str, type, list[str]]:
    """``section.key=a:b[:c]`` -> (key, its type, the ``len(fields)`` parts), with one-line errors."""
    form = ":".join(fields)
    if "=" not in text:
        raise ConfigError(f"{flag} {text!r}: expected section.key={form}, e.g. {example}")
    name, rhs = (s.strip() for s in text.split("=", 1))
    tp = _numeric_key(cfg, name, flag, text)
    parts = rhs.split(":")
    if len(parts) != len(fields):
        raise ConfigError(f"{flag} {text!r}: expected {form} after '=', e.g. {example}")
    return name, tp, parts


def parse_vary(cfg: Config, text: str) -> tuple[str, list]:
    """``section.key=start:stop:count`` -> (key, values)."""
    flag = "--vary"
    name, tp, parts = _split_range(cfg, text, flag, ("start", "stop", "count"), "vehicle.mu=0.6:1.0:5")
    start = _number(parts[0], "start", text, flag)
    stop = _number(parts[1], "stop", text, flag)
    try:
        count = int(parts[2])
    except ValueError:
        raise ConfigError(f"{flag} {text!r}: count {parts[2].strip()!r} is not a whole number") from None
    if count > MAX_RUNS:
        raise ConfigError(f"{flag} {text!r}: count {count} is more than {MAX_RUNS} runs per sweep")
    if count < 1:
        raise ConfigError(f"{flag} {text!r}: count must be >= 1, got {count}")
    grid = np.linspace(start, stop, count)
    if tp is int:
        values = [int(round(v)) for v in grid]
    else:
        # 12 significant digits: the grid's values as written (0.7, not linspace's 0.7000000000000001; 0, not
        # -1.1e-16), in sweep.csv and in the runs alike
        scale = max(abs(start), abs(stop))
        values = [0.0 if abs(v) <= 1e-12 * scale else float(f"{v:.12g}") for v in grid]
    return name, values


def parse_spread(cfg: Config, text: str) -> tuple[str, float, float, type]:
    """``section.key=low:high`` -> (key, low, high, type)."""
    flag = "--spread"
    name, tp, parts = _split_range(cfg, text, flag, ("low", "high"), "vehicle.mu=0.6:1.0")
    low = _number(parts[0], "low", text, flag)
    high = _number(parts[1], "high", text, flag)
    if low > high:
        raise ConfigError(f"{flag} {text!r}: low {low:g} is above high {high:g}")
    return name, low, high, tp


# --------------------------------------------------------------------------- building the runs


MAX_RUNS = 1_000_000
"""Most runs one sweep takes (its rows are held in memory)."""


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


# --------------------------------------------------------------------------- writing


def columns_of(rows: list[dict], varied: list[str]) -> list[str]:
    """``run``, the varied keys, every scalar metric (first-seen order), ``status``, ``error``.

    Per-lap and per-section lists (``laps``, ``sections``, ``lap_times``) are not CSV cells: they stay in
    sweep.json's per-run rows."""
    cols = ["run", *varied]
    nested = {k for r in rows for k, v in r.items() if isinstance(v, (list, tuple, dict))}
    seen = set(cols) | {"status", "error", "_timing"} | nested
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    return cols + ["status", "error"]


def _cell(v: Any) -> str:
    if isinstance(v, np.generic):  # the plant's state comes as numpy scalars: their repr is not a number
        v = v.item()
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def rows_to_csv(rows: list[dict], cols: list[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    return buf.getvalue()


def _stats(values: list[float]) -> dict:
    a = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"n": 0}
    return {"n": int(a.size), "mean": float(np.mean(a)), "median": float(np.median(a)),
            "p90": float(np.percentile(a, 90)), "min": float(np.min(a)), "max": float(np.max(a))}


def summarize(rows: list[dict]) -> dict:
    """Success rate (fraction with status ok), status counts and the e_d statistics of the ok runs."""
    n = len(rows)
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    ok = [r for r in rows if r["status"] == "ok"]
    return {
        "runs": n,
        "success_rate": (len(ok) / n) if n else None,
        "status_counts": dict(sorted(counts.items())),
        "e_d_ok_runs": {k: _stats([r.get(k) for r in ok]) for k in E_D_METRICS},
    }


def _metric_array(rows: list[dict], key: str) -> np.ndarray:
    return np.array([r.get(key) if r["status"] == "ok" and r.get(key) is not None else np.nan for r in rows], float)


def plot_sweep(rows: list[dict], definition: dict, summary: dict, path: Path) -> None:
    """Heat maps for two varied keys, lines for one (or more), histograms for Monte Carlo."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    metrics = (("max_abs_lateral_error", "max|e_d| (m)"), ("rms_lateral_error", "RMS e_d (m)"))
    rate = summary["success_rate"]
    title = f"{definition['path']} on {definition['plant']}, controller {definition['controller']}: {summary['runs']} runs, " \
            f"success {100 * rate:.0f} %" if rate is not None else "no runs"
    if definition["mode"] == "monte_carlo":
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for ax, (key, label) in zip(axes, metrics):
            a = _metric_array(rows, key)
            a = a[np.isfinite(a)]
            if a.size:
                ax.hist(a, bins=max(5, min(30, int(np.sqrt(a.size)) * 2)), color="C0", edgecolor="white")
                ax.axvline(np.median(a), color="k", ls="--", lw=1, label=f"median {np.median(a):.3f}")
                ax.legend(fontsize=8)
            ax.set_xlabel(label + " (ok runs)")
            ax.set_ylabel("runs")
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # a count
    else:
        axes_def = definition["vary"]
        names = list(axes_def)
        if len(names) == 2:
            fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
            xs, ys = axes_def[names[0]], axes_def[names[1]]
            for ax, (key, label) in zip(axes, metrics):
                grid = _metric_array(rows, key).reshape(len(xs), len(ys)).T
                im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap="viridis",
                               extent=_extent(xs) + _extent(ys))
                ax.set_facecolor("0.85")
                for i, x in enumerate(xs):
                    for j, y in enumerate(ys):
                        g = grid[j, i]
                        ax.text(x, y, f"{g:.2f}" if np.isfinite(g) else "x", ha="center", va="center",
                                fontsize=7, color=_text_on(im, g) if np.isfinite(g) else "r")
                ax.set_xlabel(_key_label(names[0], definition))
                ax.set_ylabel(_key_label(names[1], definition))
                ax.set_title(label + " (red x on grey: not held)", fontsize=9)
                fig.colorbar(im, ax=ax)
        else:
            fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 4), squeeze=False)
            for ax, name in zip(axes[0], names):
                x = np.array([r[name] for r in rows], float)
                for i, (key, label) in enumerate(metrics):
                    y = _metric_array(rows, key)
                    order = np.argsort(x, kind="stable")
                    style = "o-" if len(names) == 1 else "o"
                    ax.plot(x[order], y[order], style, color=f"C{i}", ms=4, label=label)
                bad = np.array([r["status"] != "ok" for r in rows])
                if np.any(bad):
                    ax.plot(x[bad], np.zeros(int(bad.sum())), "rx", label="not held")
                ax.set_xlabel(_key_label(name, definition))
                ax.set_ylabel("m")
                ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _text_on(im, value: float) -> str:
    """Black or white, whichever reads on the colour the map gives ``value`` (viridis: white on its purples,
    black on its yellows)."""
    r, g, b, _ = im.cmap(im.norm(value))
    return "k" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "w"


def _key_label(key: str, definition: dict) -> str:
    """A varied key with its unit, ``mpc.k1 [1/(m s)]`` (the key alone where the unit is not known)."""
    try:
        from driftlab.config import field_of, load_config

        parts = {"controller": {"kind": definition["controller"]}} if definition.get("controller") else None
        unit = field_of(load_config(None, parts=parts), key).metadata["unit"]
    except Exception:  # noqa: BLE001  (a label: the key alone is still right)
        return key
    return f"{key} [{unit}]"


def _extent(v: list) -> list[float]:
    if len(v) == 1:
        return [v[0] - 0.5, v[0] + 0.5]
    step = (v[-1] - v[0]) / (len(v) - 1)
    return [v[0] - step / 2, v[-1] + step / 2]


def check_sweep_out(out: str, overwrite: bool) -> Path:
    """Refuse an ``--out`` that is a file, cannot be written, holds a sweep or run (without
    ``--overwrite``), or holds anything else (it would be replaced as a whole)."""
    from driftlab.results import MARKER_FILES, check_out_dir

    return check_out_dir(out, overwrite, (("sweep", SWEEP_FILES), ("run", MARKER_FILES)))


def write_sweep(out: str | os.PathLike, rows: list[dict], cols: list[str], definition: dict, summary: dict) -> Path:
    """sweep.csv, sweep.json and sweep.png into ``out``, atomically."""
    from driftlab.results import atomic_dir, write_json

    with atomic_dir(out) as tmp:
        (tmp / "sweep.csv").write_text(rows_to_csv(rows, cols), encoding="utf-8")
        write_json(tmp / "sweep.json", {"definition": definition, "summary": summary,
                                        "rows": [{c: r.get(c) for c in cols} for r in rows]})
        plot_sweep(rows, definition, summary, tmp / "sweep.png")
    return Path(out)


# --------------------------------------------------------------------------- the journal


JOURNAL_NAME = ".{}.sweep-journal.jsonl"
"""The journal of the sweep into folder NAME, beside it (not a temporary name: the next command keeps it)."""
JOURNAL_FORMAT = "driftlab sweep journal"
JOURNAL_VERSION = 1
NOT_COMPARED = ("config_file", "set")
"""Definition keys a resumed sweep may give differently: how the config was given, not what it resolves to
(``base_config``, compared)."""


def journal_path(out: str | os.PathLike) -> Path:
    dest = Path(out).resolve()
    return dest.with_name(JOURNAL_NAME.format(dest.name))


def _plain(value: Any) -> Any:
    """json.dumps' fallback: numpy scalars and arrays as Python numbers and lists."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON")


def _line(obj: dict) -> bytes:
    # NaN and inf as JSON's extension (NaN, Infinity), read back as such: a row's values round-trip exactly
    return (json.dumps(obj, default=_plain) + "\n").encode("utf-8")


def _normal(definition: dict) -> dict:
    """``definition`` as the journal holds it: through JSON, without the keys that are not compared."""
    return {k: v for k, v in json.loads(_line(definition)).items() if k not in NOT_COMPARED}


def _first_difference(old: Any, new: Any, where: str = "") -> str | None:
    """The first key whose value differs between two JSON values, as ``key: OLD in the journal, NEW now``."""
    if isinstance(old, dict) and isinstance(new, dict):
        for k in [*old, *(k for k in new if k not in old)]:
            d = _first_difference(old.get(k, "(none)"), new.get(k, "(none)"), f"{where}{k}.")
            if d:
                return d
        return None
    if old == new:
        return None

    def short(v: Any) -> str:
        text = json.dumps(v)
        return text if len(text) <= 60 else text[:57] + "..."

    return f"{where.rstrip('.')} is {short(old)} in the journal, {short(new)} now"


class Journal:
    """The finished rows of one sweep, kept beside ``--out`` while it runs: JSON lines, the first a header
    (format, version, the number of runs, the definition), then one row a line (``_timing`` included) in the
    order the runs finish.

    The file appears (header and first row, written under a temporary name and renamed) when the first run
    finishes; each further row is one ``write`` of a whole line with its newline. A line without its newline
    (the process was killed while writing it) is no row: it is ignored when the journal is read, and cut off
    before the next row is appended. Rows with status ``lost`` are not kept: a resumed sweep runs them again.
    """

    def __init__(self, path: Path, definition: dict, runs: int, done: dict[int, dict] | None = None,
                 size: int | None = None):
        self.path, self.runs = path, runs
        self.header = {"format": JOURNAL_FORMAT, "version": JOURNAL_VERSION, "runs": runs, "definition": definition}
        self.done: dict[int, dict] = dict(done or {})
        self.resumed = len(self.done)
        self._size = size  # the length of the complete lines of the journal read, None for a new one
        self._fd: int | None = None
        self.failed: str | None = None  # why the journal could not be written; the sweep goes on without it

    @classmethod
    def open(cls, out: str | os.PathLike, definition: dict, runs: int, resume: bool, overwrite: bool) -> "Journal":
        """The journal of the sweep into ``out``: the one found there with ``resume`` (its definition
        must be ``definition``'s), else a new one. A journal found without ``resume`` is refused unless
        ``overwrite`` (it is then replaced when the first run finishes)."""
        path = journal_path(out)
        if overwrite and not resume and cls.is_journal(path):  # even one this driftlab cannot read
            return cls(path, definition, runs)
        found = cls.read(path)
        if found is None:
            return cls(path, definition, runs)
        header, done, size = found
        if not resume:
            raise DriftlabInputError(f"--out {out} has an unfinished sweep ({len(done)} of {header.get('runs')} "
                                     f"runs finished, in {path}): pass --resume to continue it or --overwrite to "
                                     "start afresh")
        diff = _first_difference(_normal(header.get("definition", {})), _normal(definition))
        if diff is None and header.get("runs") != runs:
            diff = f"runs is {header.get('runs')} in the journal, {runs} now"
        if diff:
            raise DriftlabInputError(f"--resume: the unfinished sweep in {path} is another sweep: {diff}; give "
                                     "its options again, or drop --resume and pass --overwrite to start afresh")
        if any(not 0 <= i < runs for i in done):
            raise DriftlabInputError(f"--resume: {path} holds run {max(done)}, but the sweep has {runs} runs")
        return cls(path, definition, runs, done, size)

    @staticmethod
    def is_journal(path: Path) -> bool:
        """Whether ``path`` is a file that starts with a journal's header (a file of any other kind is never replaced)."""
        try:
            with open(path, "rb") as fh:
                return json.loads(fh.readline()).get("format") == JOURNAL_FORMAT
        except (OSError, ValueError, AttributeError):
            return False

    @staticmethod
    def read(path: Path) -> tuple[dict, dict[int, dict], int] | None:
        """(header, {run: row}, length of its complete lines) of the journal at ``path``; None if there is none."""
        try:
            data = path.read_bytes()
        except (FileNotFoundError, NotADirectoryError):
            return None
        except OSError as exc:
            raise DriftlabInputError(f"sweep journal {path} cannot be read: {exc.strerror or exc}") from None
        *lines, _truncated = data.split(b"\n")  # the part after the last newline: a write cut short, ignored
        try:
            header = json.loads(lines[0]) if lines else None
        except ValueError:
            header = None
        if not isinstance(header, dict) or header.get("format") != JOURNAL_FORMAT:
            raise DriftlabInputError(f"{path} is not a driftlab sweep journal; move it away to run this sweep")
        if header.get("version") != JOURNAL_VERSION:
            raise DriftlabInputError(f"{path} is a sweep journal of version {header.get('version')}, this driftlab "
                                     f"reads version {JOURNAL_VERSION}; pass --overwrite to start afresh")
        done: dict[int, dict] = {}
        for n, line in enumerate(lines[1:], start=2):
            try:
                row = json.loads(line)
            except ValueError:
                row = None
            if not isinstance(row, dict) or not isinstance(row.get("run"), int) or "status" not in row:
                raise DriftlabInputError(f"sweep journal {path}: line {n} is not a row; pass --overwrite to "
                                         "start afresh")
            done[row["run"]] = row
        return header, done, sum(len(line) + 1 for line in lines)

    def add(self, row: dict) -> None:
        """Keep one finished row (not a lost one). A journal that cannot be written (a full disk) is given up with
        one warning: the sweep goes on, and only its resumability is lost."""
        if row.get("status") == "lost" or self.failed is not None:
            return
        try:
            self._append(row)
        except OSError as exc:
            from driftlab.results import warn

            self.failed = str(exc)
            self.close()
            warn(f"sweep journal {self.path} cannot be written ({exc}); the sweep goes on, but an interruption "
                 "from here on cannot be resumed")

    def _append(self, row: dict) -> None:
        line = _line(row)
        if self._fd is None:
            if self._size is None:
                from driftlab.results import atomic_file

                self.path.parent.mkdir(parents=True, exist_ok=True)
                with atomic_file(self.path) as tmp:
                    tmp.write_bytes(_line(self.header) + line)
                line = b""
            else:
                os.truncate(self.path, self._size)  # a last line cut short
            self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        view = memoryview(line)
        while view:  # a write to a file is whole but for a full disk: then the rest, or the error
            view = view[os.write(self._fd, view):]
        self.done[row["run"]] = row

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def remove(self) -> None:
        """The sweep is written: the journal goes."""
        self.close()
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()



# --------------------------------------------------------------------------- running


def estimate(base: dict, first: dict[str, Any], n: int, jobs: int, matched: bool = False) -> dict:
    """Wall time and parent memory a sweep of ``n`` runs will take, from short probe runs of its
    first point (overrides ``first``).

    A run costs a fixed part (building the controller) plus a part proportional to its simulated
    time: probes of 0.5 s and 8 s give both (one probe when the runs are shorter), spread over
    ``jobs`` workers. The long probe is 8 s, not less: with the compiled kernels 1.5 s of simulated
    time cost about as much as the noise of the short probe, and the slope came out near zero.
    """
    duration = float(base["scenario"]["duration"])

    def wall(d: float) -> float:
        probe = {**base, "scenario": {**base["scenario"], "duration": d}}
        task = {"run": 0, "base": probe, "overrides": first, "matched": matched}
        return run_one(task)["_timing"]["wall_s"]

    d1, d2 = min(duration, 0.5), min(duration, 8.0)
    wall(d1)  # the first run in a process pays for imports and caches: measured, 4x the next one
    t1 = wall(d1)
    per_run = t1 if d2 <= d1 else t1 + max(0.0, wall(d2) - t1) / (d2 - d1) * (duration - d1)
    return {"runs": n, "run_s": per_run, "wall_s": per_run * math.ceil(n / max(1, jobs)),
            "memory_bytes": n * BYTES_PER_RUN}


def free_memory_bytes() -> int | None:
    """Memory available to new processes (Linux: MemAvailable), or None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None




def sweep(base: dict, runs: list[dict[str, Any]], jobs: int, dask: str | None = None,
          matched: bool = False, journal: Journal | None = None) -> tuple[list[dict], dict]:
    """Run every override set of ``runs`` on top of ``base``; rows in run order, and timing.

    With a ``journal``, the runs it holds are not run again (their rows are its rows) and every row that
    finishes is added to it."""
    done = dict(journal.done) if journal is not None else {}  # journal.done grows as the runs finish
    tasks = [{"run": i, "base": base, "overrides": ov, "matched": matched} for i, ov in enumerate(runs)
             if i not in done]
    t0 = time.perf_counter()
    new = map_tasks(run_one, tasks, jobs, error_row, dask=dask, label="sweep",
                    on_done=None if journal is None else lambda i, row: journal.add(row))
    wall = time.perf_counter() - t0
    by_run = {**done, **{r["run"]: r for r in new}}
    rows = [by_run[i] for i in range(len(runs))]
    timings = [r.pop("_timing", {}) for r in rows]
    per_run = [t.get("wall_s") for t in timings if t.get("wall_s") is not None]
    steps = [t.get("controller_step_us_median") for t in timings if t.get("controller_step_us_median") is not None]
    timing = {
        "executor": f"dask {dask}" if dask else "process pool",
        "workers": jobs,
        "wall_s": wall,
        "wall_s_per_run": wall / len(new) if new else None,
        "runs_from_journal": len(done),
        "run_s_median": float(np.median(per_run)) if per_run else None,
        "controller_step_us_median": float(np.median(steps)) if steps else None,
    }
    return rows, timing
