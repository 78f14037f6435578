"""``driftlab reproduce``: every experiment of the paper's Section 4, one report.

Runs (in parallel over a process pool, ``--jobs``), each saved as a run folder
under ``DIR/runs/`` with :func:`driftlab.results.save_run`:

* model validation (Table 3, 'Model error analysis'), through ``driftlab.experiments.validation.validate_model``;
* ``circle30`` on every plant asked for (error compensation ``filtered``, the paper's);
* the compensation ablation ``none`` / ``direct`` / ``filtered`` on circle30, every plant;
* ``spiral`` on every plant.

The report (``DIR/report.md`` and a self-contained ``DIR/report.html`` with the
figures embedded as base64 PNG) is built only from what those runs wrote: every
number is read back from their ``metrics.json``, ``timeseries.csv`` and
``predictions.json`` after the pool has finished. The paper's numbers are
printed beside ours and labelled as the paper's. The whole folder is written
under a temporary name and renamed into place when complete.
The package: :mod:`.plan` (the jobs), :mod:`.runs` (running them, reading the folders back),
:mod:`.analysis` (the derived measures below), :mod:`.figures`, :mod:`.report` (Markdown and HTML).

Derived measures (documented here and in the report):

Oscillation (ablation)
    Over the last ``OSC_WINDOW`` seconds (or the second half of a shorter run): RMS of the
    first difference (per controller step) of the yaw rate, and of the commanded lateral
    axle forces FYf_cmd, FYr_cmd. A mode is called oscillating when its RMS first difference
    of the commanded lateral forces (front and rear summed) exceeds ``OSC_RATIO`` times the
    ``filtered`` run's and ``OSC_FLOOR`` N per step.

Drift-entry phases (circle30), with s = sign of the reference curvature, delta_min = 0.5 deg:
    phase 1: the first step at which both axles steer into the turn (s*delta > delta_min,
             front and rear) and the net axle torque torque_f + torque_r is positive (driving).
    phase 2: the first step (after phase 1's start, if there is one) at which both axles
             counter-steer (s*delta < -delta_min) while the rear torque rises and the front
             torque falls (slopes from a least-squares line over a centred 0.5 s window, beyond
             +-10 N m/s).
    phase 3: the start of the last uninterrupted stretch, running to the end of the run and
             at least 2 s long, in which both axles counter-steer with |delta_f| < |delta_r|,
             and beta and omega stay within 2 deg and 0.03 rad/s of their means over the
             steady window (the metrics' last 20 s).
"""


from __future__ import annotations

import json
import os
import time
from pathlib import Path

from driftlab.errors import DriftlabInputError
from driftlab.experiments.reproduce.analysis import (OSC_FLOOR, OSC_RATIO, OSC_WINDOW, detect_phases, oscillation,
                                                     prediction_check)
from driftlab.experiments.reproduce.plan import MODES, PLANTS_DEFAULT, PRED_TIME, QUICK_BEYOND, plan_jobs
from driftlab.experiments.reproduce.report import CIRCLE_ROWS, SPIRAL_ROWS, Report, build_report, fmt_value
from driftlab.experiments.reproduce.runs import execute, load_run

__all__ = ["CIRCLE_ROWS", "MODES", "OSC_FLOOR", "OSC_RATIO", "OSC_WINDOW", "PLANTS_DEFAULT", "PRED_TIME", "Report",
           "SPIRAL_ROWS", "build_report", "detect_phases", "execute", "fmt_value", "load_run", "oscillation",
           "plan_jobs", "prediction_check", "reproduce"]


def reproduce(cfg, out: str | os.PathLike, plants: list[str], jobs: int = 1, quick: bool = False,
              overwrite: bool = False, echo=print) -> Path:
    """Run everything and write the report folder atomically; returns its path."""
    from driftlab.config import DEFAULT_KINDS
    from driftlab.plants import PLANTS
    from driftlab.results import atomic_dir

    for p in plants:
        if p not in PLANTS:
            raise DriftlabInputError(f"--plants: unknown plant {p!r}; known: {', '.join(PLANTS.names())}")
    if not plants:
        raise DriftlabInputError("--plants: give at least one plant")
    if cfg.controller.kind != DEFAULT_KINDS["controller"]:  # the paper's: its sections are the paper's results
        raise DriftlabInputError(f"reproduce runs the paper's controller; the config's [controller] kind is "
                                 f"{cfg.controller.kind!r} (its section 'beyond the paper' runs sideslip-mpc itself)")
    dest = Path(out)
    if dest.exists() and not dest.is_dir():
        raise DriftlabInputError(f"--out {dest} exists and is not a folder")
    if dest.is_dir() and any(dest.iterdir()) and not overwrite:
        raise DriftlabInputError(f"--out {dest} is not empty; pass --overwrite to replace it")
    t0 = time.perf_counter()
    with atomic_dir(dest) as tmp:
        job_list = plan_jobs(cfg, tmp, plants, quick)
        echo(f"reproduce: {len(job_list)} jobs on {jobs} process(es) ...")
        status = execute(job_list, jobs)
        for name, st in status.items():
            if not st.get("ok"):
                echo(f"reproduce: {name} failed: {st.get('error')}")
        # status in plan order
        status = {j["name"]: status[j["name"]] for j in job_list}
        echo("reproduce: beyond the paper (the sideslip-reference controller beside the paper's) ...")
        from driftlab.experiments.beyond import run_all

        beyond = run_all(jobs, QUICK_BEYOND if quick else None)
        (tmp / "beyond.json").write_text(json.dumps(beyond, indent=1, default=float) + "\n", encoding="utf-8")
        rep = build_report(tmp, plants, status, quick, jobs, time.perf_counter() - t0, beyond)
        (tmp / "report.md").write_text(rep.markdown(), encoding="utf-8")
        (tmp / "report.html").write_text(rep.html("driftlab reproduce"), encoding="utf-8")
        (tmp / "status.json").write_text(json.dumps({n: {k: v for k, v in s.items() if k != "trace"}
                                                     for n, s in status.items()}, indent=2) + "\n", encoding="utf-8")
    echo(f"reproduce: report in {dest / 'report.md'} and {dest / 'report.html'} ({time.perf_counter() - t0:.1f} s)")
    return dest
