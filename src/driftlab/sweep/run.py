"""Running a sweep: the worker (:func:`run_one`), the runs on a pool (:func:`sweep`) and the whole of it with
its checks, lock, journal and output (:func:`run_sweep`)."""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from driftlab.config import config_from_dict, config_to_dict
from driftlab.errors import DriftlabInputError
from driftlab.parallel import WorkerLost, import_distributed, map_tasks
from driftlab.signals import STATE_NAMES
from driftlab.sweep.journal import Journal
from driftlab.sweep.lock import out_lock
from driftlab.sweep.output import check_sweep_out, columns_of, summarize, write_sweep
from driftlab.sweep.spec import Sweep, apply_overrides

TIMING_KEYS = ("controller_step_us_median", "controller_step_us_p99")
"""Metrics that measure the machine, not the vehicle: kept out of the rows (they differ between runs)."""
STOP_STATE_KEYS = (*STATE_NAMES, "e_d_true")
"""metrics.json's stop_state, one sweep.csv column each (``stop_x`` ...)."""
BYTES_PER_RUN = 4096
"""Parent memory per run: measured 2.4 kB (its task, its row, its sweep.csv text) with 36 columns; the
rest for sweep.json's copy of the rows."""
CONFIRM_SECONDS = 3600.0
"""A sweep estimated to take longer than this, or to need more than half the free memory, needs --yes."""
ESTIMATE_FROM = 200
"""Sweeps of this many runs or more are estimated (short probe runs) before they start."""
JOBS_PER_CPU = 4
"""At most this many local workers per CPU (a run is CPU-bound: more only share the CPUs, at ~220 MB each)."""


# --------------------------------------------------------------------------- the worker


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



# --------------------------------------------------------------------------- running


def estimate(base: dict, first: dict[str, Any], n: int, jobs: int, matched: bool = False,
             cpus: int | None = None) -> dict:
    """Wall time and parent memory a sweep of ``n`` runs will take, from short probe runs of its
    first point (overrides ``first``), on ``jobs`` workers sharing ``cpus`` CPUs (None: one CPU per worker, a
    remote cluster's).

    A run costs a fixed part (building the controller) plus a part proportional to its simulated
    time: probes of 0.5 s and 8 s give both (one probe when the runs are shorter). The long probe is 8 s, not
    less: with the compiled kernels 1.5 s of simulated time cost about as much as the noise of the short probe,
    and the slope came out near zero. Only ``min(jobs, cpus)`` runs go on at once (a run is CPU-bound: more
    workers share the CPUs), and each worker first pays what the first run of a process pays (imports, kernel
    loads: ``start_s``, the first probe less the second, measured 4x a short run), all at once. The estimate
    assumes the CPUs free of other work (``busy_workers`` of them in use).
    """
    duration = float(base["scenario"]["duration"])

    def wall(d: float) -> float:
        probe = {**base, "scenario": {**base["scenario"], "duration": d}}
        task = {"run": 0, "base": probe, "overrides": first, "matched": matched}
        return run_one(task)["_timing"]["wall_s"]

    d1, d2 = min(duration, 0.5), min(duration, 8.0)
    t0 = wall(d1)  # the first run in a process pays for imports and caches
    t1 = wall(d1)
    per_run = t1 if d2 <= d1 else t1 + max(0.0, wall(d2) - t1) / (d2 - d1) * (duration - d1)
    busy = max(1, min(jobs, n, cpus if cpus is not None else jobs))
    start = max(0.0, t0 - t1)
    return {"runs": n, "run_s": per_run, "start_s": start, "busy_workers": busy,
            "wall_s": start + per_run * math.ceil(n / busy), "memory_bytes": n * BYTES_PER_RUN}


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


def workers_used(jobs: int, tasks: int, dask: str | None) -> int | None:
    """The workers a sweep of ``tasks`` runs on ``jobs`` starts: never more than it has runs (None: a remote
    Dask scheduler's own workers)."""
    if dask and dask != "local":
        return None
    return min(max(1, jobs), tasks)


class Remeasure:
    """The estimate measured from the sweep's own first runs: once ``after`` runs have finished, ``say`` gets
    the time they took and what the rest will take at that pace (the probes of :func:`estimate` run alone in the
    parent; the sweep's runs share the CPUs with each other and with whatever else runs)."""

    def __init__(self, total: int, say: Callable[[str], None], after: int | None = None) -> None:
        self.total, self.say, self.done = total, say, 0
        self.after = after if after is not None else max(5, total // 20)
        self.t0 = time.perf_counter()

    def __call__(self, i: int, row: dict) -> None:
        self.done += 1
        if self.done == self.after and self.done < self.total:
            el = time.perf_counter() - self.t0
            rest = el / self.done * (self.total - self.done)
            self.say(f"sweep: {self.done} of {self.total} runs in {duration_text(el)}: about "
                     f"{duration_text(rest)} more at this pace (measured)")


def sweep(base: dict, runs: list[dict[str, Any]], jobs: int, dask: str | None = None,
          matched: bool = False, journal: Journal | None = None,
          on_done: Callable[[int, dict], None] | None = None) -> tuple[list[dict], dict]:
    """Run every override set of ``runs`` on top of ``base``; rows in run order, and timing.

    With a ``journal``, the runs it holds are not run again (their rows are its rows) and every row that
    finishes is added to it; ``on_done(i, row)`` is called as each row arrives (e.g. a :class:`Remeasure`)."""
    done = dict(journal.done) if journal is not None else {}  # journal.done grows as the runs finish
    tasks = [{"run": i, "base": base, "overrides": ov, "matched": matched} for i, ov in enumerate(runs)
             if i not in done]
    t0 = time.perf_counter()

    def arrived(i: int, row: dict) -> None:
        if journal is not None:
            journal.add(row)
        if on_done is not None:
            on_done(i, row)

    new = map_tasks(run_one, tasks, jobs, error_row, dask=dask, label="sweep", on_done=arrived)
    wall = time.perf_counter() - t0
    by_run = {**done, **{r["run"]: r for r in new}}
    rows = [by_run[i] for i in range(len(runs))]
    timings = [r.pop("_timing", {}) for r in rows]
    per_run = [t.get("wall_s") for t in timings if t.get("wall_s") is not None]
    steps = [t.get("controller_step_us_median") for t in timings if t.get("controller_step_us_median") is not None]
    timing = {
        "executor": f"dask {dask}" if dask else "process pool",
        "workers": workers_used(jobs, len(tasks), dask),
        "wall_s": wall,
        "wall_s_per_run": wall / len(new) if new else None,
        "runs_from_journal": len(done),
        "run_s_median": float(np.median(per_run)) if per_run else None,
        "controller_step_us_median": float(np.median(steps)) if steps else None,
    }
    return rows, timing


# --------------------------------------------------------------------------- the whole sweep


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` wrote into ``out``: the rows in run order, sweep.csv's columns, the summary
    (with its ``timing``) and the definition."""

    out: Path
    rows: list[dict]
    columns: list[str]
    summary: dict
    definition: dict

    @property
    def counts(self) -> dict[str, int]:
        """Runs per status (ok, error, lost, and the stop reasons)."""
        return self.summary["status_counts"]

    def first(self, status: str) -> dict | None:
        """The first row with ``status``, or None."""
        return next((r for r in self.rows if r["status"] == status), None)


def check_jobs(jobs: int | None, dask: str | None) -> int:
    """The worker count asked for (default: the CPUs), refused with one line outside 1 ..
    ``JOBS_PER_CPU`` x CPUs (a remote Dask scheduler: any number >= 1); ``dask`` checked for its form."""
    cpus = os.cpu_count() or 1
    if jobs is not None and jobs < 1:
        raise DriftlabInputError(f"--jobs must be >= 1, got {jobs}")
    if dask is not None and dask != "local" and "://" not in dask:
        raise DriftlabInputError(f"--dask {dask!r}: expected 'local' or a scheduler address like tcp://host:8786")
    if jobs is not None and jobs > JOBS_PER_CPU * cpus and (dask is None or dask == "local"):
        raise DriftlabInputError(f"--jobs {jobs}: at most {JOBS_PER_CPU * cpus} local workers on this machine's "
                                 f"{cpus} CPU(s) ({JOBS_PER_CPU} a CPU)")
    return jobs or cpus


def _say(text: str) -> None:
    print(f"driftlab: {text}", file=sys.stderr)


def run_sweep(spec: Sweep, out: str | os.PathLike, jobs: int | None = None, dask: str | None = None,
              resume: bool = False, overwrite: bool = False, yes: bool = False,
              say: Callable[[str], None] = _say) -> SweepResult:
    """Run the sweep ``spec`` into the folder ``out`` (sweep.csv, sweep.json, sweep.png, written atomically).

    Checked before anything runs: ``jobs`` and ``dask``, ``out`` (refused if it holds a result, without
    ``overwrite``), no other sweep running into ``out`` (an OS lock beside it), every grid point or
    spread end a valid config, and from :data:`ESTIMATE_FROM` runs the estimated time and memory (a sweep
    over :data:`CONFIRM_SECONDS` or half the free memory needs ``yes``). Each finished row goes to the
    journal beside ``out``; ``resume`` continues the unfinished sweep it holds (the same definition).
    ``say`` gets the lines a user should read (resuming, the estimate). On KeyboardInterrupt nothing is
    left in ``out``; the message says how many runs the journal keeps.
    """
    if spec.n_runs < 1:  # Sweep.grid and Sweep.draws refuse it; a Sweep built by hand is checked here
        raise DriftlabInputError("the sweep has no runs: nothing is run or written")
    jobs = check_jobs(jobs, dask)
    definition = spec.definition()
    check_sweep_out(out, True)  # the place itself, before a lock or journal is made beside it
    with out_lock(out):
        # the journal first: --overwrite for a finished sweep in --out would otherwise discard it unasked
        journal = Journal.open(out, definition, spec.n_runs, resume, overwrite)
        check_sweep_out(out, overwrite)
        if dask:
            import_distributed()
        n_runs = spec.n_runs
        if resume:
            say(f"resuming the sweep into {out}: {journal.resumed} of {n_runs} runs finished before, "
                f"{n_runs - journal.resumed} to run" if journal.resumed else
                f"--resume: no unfinished sweep into {out}; running all {n_runs} runs")
        _confirm_size(spec, n_runs - journal.resumed, min(jobs, max(1, n_runs - journal.resumed)), yes, say,
                      None if dask and dask != "local" else os.cpu_count() or 1)
        runs = spec.runs()
        spec.check(runs)
        left = n_runs - journal.resumed
        return _run_and_write(spec, out, runs, jobs, dask, journal, definition,
                              Remeasure(left, say) if left >= ESTIMATE_FROM else None)


def _run_and_write(spec: Sweep, out, runs: list[dict], jobs: int, dask: str | None, journal: Journal,
                   definition: dict, on_done=None) -> SweepResult:
    written = False
    try:
        rows, timing = sweep(config_to_dict(spec.base), runs, jobs, dask, matched=spec.matched, journal=journal,
                             on_done=on_done)
        cols = columns_of(rows, spec.varied)
        summary = summarize(rows)
        summary["timing"] = timing
        write_sweep(out, rows, cols, definition, summary)
        written = True
        journal.remove()
    except KeyboardInterrupt as exc:
        journal.close()
        if written:  # interrupted between the sweep's write and the journal's removal: the sweep is whole
            journal.remove()
            raise
        if not journal.done:
            raise
        # one line: what is kept, and how to go on
        raise type(exc)(f"no partial result was left in {out}; {len(journal.done)} of {len(runs)} runs finished "
                        f"and are kept in {journal.path}: the same command with --resume continues") from None
    finally:
        journal.close()
    return SweepResult(Path(out), rows, cols, summary, definition)


def duration_text(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min" if s < 7200 else f"{s / 3600:.1f} h"


def _confirm_size(spec: Sweep, n_runs: int, jobs: int, yes: bool, say: Callable[[str], None],
                  cpus: int | None = None) -> None:
    """From ESTIMATE_FROM runs: say what the sweep will take (:func:`estimate`, on ``cpus`` CPUs); refuse one
    that does not fit this machine (more than half its free memory, or over CONFIRM_SECONDS) unless ``yes``."""
    if n_runs < ESTIMATE_FROM:
        return
    base = config_to_dict(spec.base)
    est = estimate(base, spec.first(), n_runs, jobs, spec.matched, cpus)
    free = free_memory_bytes()
    mb = est["memory_bytes"] / 2 ** 20
    at_once = f", {est['busy_workers']} at a time on {cpus} CPU(s)" if cpus is not None and est["busy_workers"] < jobs \
        else ""
    text = (f"{n_runs} runs of {base['scenario']['duration']:g} s: about {duration_text(est['wall_s'])} "
            f"on {jobs} worker(s){at_once} ({est['run_s']:.2f} s a run, {est['start_s']:.1f} s to start a worker; "
            f"longer while other work shares the CPUs) and {mb:.0f} MB of memory"
            + (f" of {free / 2 ** 30:.1f} GB free" if free else ""))
    too_big = (free is not None and est["memory_bytes"] > free / 2) or est["wall_s"] > CONFIRM_SECONDS
    if too_big and not yes:
        raise DriftlabInputError(f"sweep of {text}: pass --yes to start it")
    say(f"sweep of {text}")
