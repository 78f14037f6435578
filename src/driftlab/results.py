"""Writing and reading run folders: timeseries.csv, metrics.json, config.toml, figures.

A run folder is written next to its destination under a temporary name and
renamed into place only when complete, so an interrupted run never leaves a
half-written result where a good one was.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import sys
import tempfile
import warnings
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Iterator

import numpy as np

from driftlab.config import config_to_toml
from driftlab.errors import DriftlabInputError
from driftlab.paths import path_table

MARKER_FILES = ("metrics.json", "timeseries.csv", "config.toml")


def json_safe(value, nonfinite: str = "null"):
    """``value`` as plain JSON data: numpy scalars and arrays as Python numbers and lists, tuples as lists.

    NaN and inf become None (``nonfinite="null"``: strict JSON) or stay (``"keep"``: JSON's NaN/Infinity
    extension, which ``json`` reads back exactly: the sweep journal's rows). The one sanitizer of the JSON
    driftlab writes."""
    if isinstance(value, float) and not math.isfinite(value):
        return None if nonfinite == "null" else value
    if isinstance(value, dict):
        return {k: json_safe(v, nonfinite) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v, nonfinite) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist(), nonfinite)
    if isinstance(value, np.generic):
        return json_safe(value.item(), nonfinite)
    return value


OUTPUT_SUFFIXES = (".csv", ".json", ".toml", ".png", ".gif", ".mp4", ".md", ".html")
"""What driftlab writes into a result folder; --overwrite replaces only folders made of these."""
OUTPUT_SUBFOLDERS = ("runs", "figures", "validation")
"""Sub-folders ``driftlab reproduce`` writes."""
OUTPUT_FILES_BEFORE = ("drivetrains.txt",)
"""Files earlier versions wrote under other suffixes (compare-configurations' table), replaced like the rest."""


def _only_driftlab_outputs(p: Path) -> bool:
    for entry in p.iterdir():
        if entry.is_dir():
            if entry.name not in OUTPUT_SUBFOLDERS:
                return False
        elif entry.suffix not in OUTPUT_SUFFIXES and entry.name not in OUTPUT_FILES_BEFORE:
            return False
    return True


def check_out_dir(out: str | os.PathLike, overwrite: bool,
                  kinds: tuple[tuple[str, tuple[str, ...]], ...] = (("run", MARKER_FILES),)) -> Path:
    """Refuse an ``--out`` that is a file, cannot be written, already holds a result of one of
    ``kinds`` (unless ``overwrite``), or holds anything else (it would be replaced as a whole)."""
    if not str(out).strip():
        raise DriftlabInputError("--out must name a folder, got an empty string")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise DriftlabInputError(f"--out {p} exists and is not a folder")
    resolved = p.resolve()
    cwd = Path.cwd().resolve()
    if resolved == cwd or resolved in cwd.parents:
        raise DriftlabInputError(f"--out {p} is the current folder or one above it; give a folder of its own")
    if p.is_dir():
        held = [kind for kind, markers in kinds if any((p / m).exists() for m in markers)]
        if held and not overwrite:
            raise DriftlabInputError(f"--out {p} already holds a {held[0]}; pass --overwrite (overwrite=True from "
                                     "Python) to replace it")
        if not held and any(p.iterdir()):
            raise DriftlabInputError(f"--out {p} is a folder with other files in it; give a new or empty folder")
        if held and not _only_driftlab_outputs(p):
            raise DriftlabInputError(f"--out {p} holds files driftlab did not write; --overwrite would delete them, "
                                     "so it is refused: give a new folder")
    probe = resolved.parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise DriftlabInputError(f"--out {p} cannot be written: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK):
        raise DriftlabInputError(f"--out {p} cannot be written: no write permission in {probe}")
    return p


TEMP_RE = re.compile(r"^\..+\.(?:(\d+)-[^.]+\.tmp(?:\.\w+)?|old-(\d+))$")
"""driftlab's own temporary names beside a result: ``.NAME.<pid>-<rand>.tmp[.ext]`` (being written) and
``.NAME.old-<pid>`` (the result it replaces); the pid tells whether the writer is still running."""


def temp_prefix(name: str) -> str:
    """The prefix of a temporary file or folder this process writes beside ``name`` (see TEMP_RE)."""
    return f".{name}.{os.getpid()}-"


PID_MAX = 1 << 22
"""Linux's largest pid (pid_max at most 2^22): a larger number in a name is not a writer's pid (a date, say)."""


def _alive(pid: int) -> bool:
    """Whether ``pid`` may be a running process (a number that cannot be a pid counts as alive: nothing removed)."""
    if not 0 < pid <= PID_MAX:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):  # someone else's process; not a pid
        return True
    return True


def remove_stale_temps(folder: Path, name: str) -> None:
    """Remove driftlab's temporary files and folders for ``name`` in ``folder`` (``.NAME.<pid>-...`` and
    ``.NAME.old-<pid>``) whose writer has gone (killed while saving); nothing of any other name."""
    try:
        entries = [e for e in folder.iterdir() if e.name.startswith(f".{name}.")]
    except OSError:
        return
    for entry in entries:
        m = TEMP_RE.match(entry.name)
        if m is None or _alive(int(m.group(1) or m.group(2))):
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            with suppress(OSError):
                entry.unlink()


def warn(message: str) -> None:
    print(f"driftlab: warning: {message}", file=sys.stderr)


@contextmanager
def atomic_dir(out: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary folder beside ``out``; on success replace ``out`` with it.

    Temporary folders left beside ``out`` by a driftlab that was killed are removed first. A
    warning names a file of the replaced result that the new one does not have (say an
    ``animation.gif``), and the replaced result if it could not be removed.
    """
    dest = Path(out).resolve()
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temps(dest.parent, dest.name)
        tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(dest.name), suffix=".tmp", dir=dest.parent))
    except OSError as exc:
        raise DriftlabInputError(f"--out {out} cannot be written: {exc.strerror or exc}") from None
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; a result folder is an ordinary folder
    try:
        yield tmp
        if dest.exists():
            dropped = sorted(e.name for e in dest.iterdir() if not (tmp / e.name).exists())
            old = dest.with_name(f".{dest.name}.old-{os.getpid()}")
            os.replace(dest, old)
            os.replace(tmp, dest)
            shutil.rmtree(old, ignore_errors=True)
            if dropped:
                warn(f"--overwrite replaced {out} and with it {', '.join(dropped)} of the previous result")
            if old.exists():
                warn(f"the previous result could not be removed: it is in {old}")
        else:
            os.replace(tmp, dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def check_out_file(out: str | os.PathLike, overwrite: bool, suffixes: tuple[str, ...], flag: str = "--out") -> Path:
    """Refuse an output file (option ``flag``) whose name does not end in one of ``suffixes``, that is a folder,
    that exists (unless ``overwrite``), or whose folder does not exist or cannot be written; the file's path."""
    dest = Path(out)
    if dest.suffix.lower() not in suffixes:
        raise DriftlabInputError(f"{flag} {dest}: the file must end in {' or '.join(suffixes)}")
    if dest.is_dir():
        raise DriftlabInputError(f"{flag} {dest} is a folder")
    if dest.exists() and not overwrite:
        raise DriftlabInputError(f"{flag} {dest} already exists; pass --overwrite to replace it")
    parent = dest.resolve().parent
    if not parent.is_dir():
        raise DriftlabInputError(f"{flag} {dest}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise DriftlabInputError(f"{flag} {dest}: no write permission in {parent}")
    return dest


@contextmanager
def atomic_file(dest: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary file name beside ``dest`` (same suffix); on success it is renamed onto ``dest``, otherwise
    removed. Temporary files left by a driftlab that was killed are removed first."""
    dest = Path(dest)
    parent = dest.resolve().parent
    remove_stale_temps(parent, dest.name)
    tmp = parent / f"{temp_prefix(dest.name)}{os.urandom(4).hex()}.tmp{dest.suffix}"
    try:
        yield tmp
        os.replace(tmp, dest)
    except BaseException:
        with suppress(OSError):
            tmp.unlink()
        raise


def write_timeseries(path: Path, columns: dict[str, np.ndarray]) -> None:
    """CSV with a header row; full float precision."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")


def read_timeseries(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a timeseries.csv back into named columns."""
    p = Path(path)
    with open(p, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a run stopped at t = 0 has a header and no rows
        data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        data = np.empty((0, len(header)))
    return {name: data[:, i] for i, name in enumerate(header)}


def write_json(path: Path, obj: dict) -> None:
    path.write_text(json.dumps(json_safe(obj), indent=2, sort_keys=False) + "\n", encoding="utf-8")


def write_json_atomic(path: str | os.PathLike, obj: dict) -> None:
    """One JSON file written under a temporary name beside it and renamed into place (a file is never half-written)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=temp_prefix(p.name), suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(json.dumps(json_safe(obj), indent=1) + "\n")
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


PATH_FILE = "path.csv"
"""The reference path's sampled geometry in a run folder: figures and animations draw it from here."""


def travelled_distance(c: dict[str, np.ndarray]) -> float:
    """Arc length the vehicle covered, m."""
    x, y = c.get("x", np.empty(0)), c.get("y", np.empty(0))
    return float(np.sum(np.hypot(np.diff(x), np.diff(y)))) if len(x) > 1 else 0.0


def save_run(out: str | os.PathLike, result, plots: bool = True, overwrite: bool = False,
             figure_workers=None) -> Path:
    """Write a :class:`driftlab.sim.SimResult` into ``out`` atomically; returns the folder.

    ``figure_workers``: a started :class:`driftlab.figure_workers.FigureWorkers` draws the figures in parallel.

    The same folder rules as the CLI: a folder holding another run is replaced only with
    ``overwrite``, and a folder with files driftlab did not write is never replaced.
    """
    check_out_dir(out, overwrite)
    s_true = result.columns.get("s_true")
    s_max = float(np.nanmax(s_true)) if s_true is not None and len(s_true) else travelled_distance(result.columns)
    geometry = path_table(result.path, s_max)
    with atomic_dir(out) as tmp:
        drawing = plots and len(result.columns.get("t", ())) > 1
        if drawing:  # first: a figure worker draws while the files below are written
            from driftlab.plots import plot_run

            plot_run(result.columns, geometry, run_title(result.metrics, result.config), tmp, result.metrics,
                     result.config, workers=figure_workers)
        write_timeseries(tmp / "timeseries.csv", result.columns)
        write_json(tmp / "metrics.json", result.metrics)
        write_timeseries(tmp / PATH_FILE, geometry)
        if result.config is not None:
            (tmp / "config.toml").write_text(config_to_toml(result.config), encoding="utf-8")
        else:
            warn(f"{out}: the run has no config (ClosedLoop.run(..., config=cfg) records one), so no config.toml: "
                 "it cannot be repeated with --config")
        if result.predictions:
            preds = {f"{t:g}": p.tolist() for t, p in result.predictions.items()}
            write_json(tmp / "predictions.json", {"columns": list(result.prediction_names),
                                                   "T": float(result.columns["t"][1] - result.columns["t"][0])
                                                   if len(result.columns["t"]) > 1 else None,
                                                   "by_time": preds})
        if drawing and figure_workers is not None and figure_workers.submitted:
            figure_workers.wait()
    return Path(out)


def run_title(metrics: dict, cfg=None) -> str:
    """What a figure shows: path, plant, controller, compensation, and the belief where it differs from the truth."""
    m = metrics
    parts = [f"{m.get('path')} on {m.get('plant')}", f"controller {m.get('controller')}"]
    if m.get("compensation"):  # a controller without error compensation reports none
        parts.append(f"compensation {m['compensation']}")
    if cfg is not None and (cfg.controller.vehicle != cfg.vehicle or cfg.controller.tire != cfg.tire):
        parts.append(f"road mu {cfg.vehicle.mu:g}, belief mu {cfg.controller.vehicle.mu:g}")
    if m.get("status") not in (None, "ok") and m.get("stopped_at") is not None:
        parts.append(f"{m['status']} at {m['stopped_at']:.1f} s")
    return ", ".join(parts)
