"""Running the jobs of ``driftlab reproduce`` (in workers) and reading back the run folders they wrote."""

from __future__ import annotations

import json
import time
import traceback
from pathlib import Path

from driftlab.results import json_safe


def _run_one(job: dict) -> dict:
    """Worker: one closed-loop run saved to job['out']. Returns a small status record."""
    t0 = time.perf_counter()
    try:
        from driftlab.results import save_run
        from driftlab.sim import simulate

        res = simulate(job["cfg"], job["duration"], progress=False, prediction_times=tuple(job["prediction_times"]))
        save_run(job["out"], res, plots=True)
        return {"name": job["name"], "ok": True, "wall_s": time.perf_counter() - t0}
    except Exception as exc:  # reported, never hidden
        return {"name": job["name"], "ok": False, "error": f"{type(exc).__name__}: {exc}",
                "trace": traceback.format_exc(), "wall_s": time.perf_counter() - t0}



def _run_validation(job: dict) -> dict:
    from driftlab.experiments.validation import validate_model

    t0 = time.perf_counter()
    try:
        out = Path(job["out"])
        out.mkdir(parents=True, exist_ok=True)
        res = validate_model(job["cfg"], out)
        (out / "validation.json").write_text(json.dumps(json_safe(res, nonfinite="keep"), indent=2) + "\n", encoding="utf-8")
        return {"name": "validation", "ok": True, "wall_s": time.perf_counter() - t0}
    except Exception as exc:
        return {"name": "validation", "ok": False, "error": f"{type(exc).__name__}: {exc}",
                "trace": traceback.format_exc(), "wall_s": time.perf_counter() - t0}



def _dispatch(job: dict) -> dict:
    return _run_validation(job) if job["kind"] == "validation" else _run_one(job)

def _failed(job: dict, exc: BaseException) -> dict:
    return {"name": job["name"], "ok": False, "error": f"{type(exc).__name__}: {exc}", "wall_s": 0.0}


def execute(jobs: list[dict], n_jobs: int) -> dict[str, dict]:
    """Run the jobs (a process pool when n_jobs > 1, :func:`driftlab.parallel.map_tasks`); status by name."""
    from driftlab.parallel import map_tasks
    from driftlab.plants import PLANTS

    # The long runs first so the pool's tail is short: a plant that simulates each wheel is the slow one.
    order = sorted(jobs, key=lambda j: 0 if "plant" in j and PLANTS[j["plant"]].has("wheels") else 1)
    results = map_tasks(_dispatch, order, n_jobs, _failed, label="reproduce")
    return {r["name"]: r for r in results}


def load_run(folder: Path) -> dict:
    from driftlab.results import read_timeseries

    run = {"dir": folder, "metrics": json.loads((folder / "metrics.json").read_text(encoding="utf-8")),
           "c": read_timeseries(folder / "timeseries.csv"), "predictions": None}
    pj = folder / "predictions.json"
    if pj.exists():
        run["predictions"] = json.loads(pj.read_text(encoding="utf-8"))
    return run

