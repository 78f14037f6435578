"""The paper's controller (default config) on the path kinds of issue 9, both plants, full default durations.

    PYTHONPATH=src python benchmarks/paths_runs.py [--out benchmarks/results/paths_runs.json]

Runs, one at a time, circle30 and the spiral (the paper's paths, as a check that their numbers
are unchanged), circles of radius 20 m and 40 m, the 20 m figure-8 and the sample track
(src/driftlab/data/track.csv), each on the nominal and the double-track plant, each for its path's
default duration. Records per run: status, stopped_at (s) and where on the path (arc length,
section), max and RMS |e_d| (m), steady sideslip (deg, mean over the last 20 s), and the
per-lap / per-section lateral errors of driftlab.paths.path_metrics. Nothing is tuned: a run
that the controller loses is reported as it ended.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import sys
import time
from pathlib import Path

from driftlab.config import load_config
from driftlab.paths import PRESETS, SAMPLE_TRACK
from driftlab.paths.metrics import arc_length_of_run, path_metrics
from driftlab.sim import simulate

RUNS = {
    "circle30": PRESETS["circle30"],
    "spiral": PRESETS["spiral"],
    "circle20": {"kind": "circle", "radius": 20.0},
    "circle40": {"kind": "circle", "radius": 40.0},
    "figure8": PRESETS["figure8"],
    "track": PRESETS["track"],
}
PLANTS = ("nominal", "double-track")


def run_one(table: dict, plant: str) -> dict:
    cfg = load_config(None, [f'plant.kind="{plant}"'], parts={"path": dict(table)})
    t0 = time.perf_counter()
    res = simulate(cfg, prediction_times=())
    wall = time.perf_counter() - t0
    m, c = res.metrics, res.columns
    pm = path_metrics(c, res.path)
    s = arc_length_of_run(c, res.path)
    s_end = float(s[-1]) if len(s) else 0.0
    where = None
    if m["status"] != "ok":
        lap_s = s_end % res.path.length if res.path.closed else s_end
        sec = [x for x in pm["sections"] if x["lap"] in (None, int(s_end // res.path.length) + 1)
               and x["s_start"] <= lap_s <= x["s_end"]] if res.path.closed else \
              [x for x in pm["sections"] if x["s_start"] <= lap_s <= x["s_end"]]
        where = {"s": s_end, "s_in_lap": lap_s, "section": sec[0]["kind"] + (f" {sec[0]['turn']}" if sec[0]["turn"] else "")
                 if sec else None, "kappa_r": res.path.kappa(s_end)}
    return {
        "path": {k: (str(Path(v).relative_to(SAMPLE_TRACK.parents[1])) if k == "file" else v) for k, v in table.items()},
        "path_name": res.path.name, "plant": plant, "duration": cfg.scenario.duration or res.path.default_duration,
        "status": m["status"], "stopped_at": m["stopped_at"], "stopped_where": where,
        "max_abs_lateral_error": m.get("max_abs_lateral_error"), "rms_lateral_error": m.get("rms_lateral_error"),
        "steady_state_lateral_error": m.get("steady_state_lateral_error"),
        "steady_sideslip_deg": m.get("steady_sideslip_deg"), "steady_yaw_rate": m.get("steady_yaw_rate"),
        "drift_onset_time": m.get("drift_onset_time"), "distance_along_path": s_end,
        **pm["summary"], "laps": pm["laps"], "sections": pm["sections"], "wall_s": wall,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "paths_runs.json"))
    args = ap.parse_args(argv)
    rows = []
    for name, table in RUNS.items():
        for plant in PLANTS:
            r = run_one(table, plant)
            rows.append({"run": name, **r})
            stop = f"{r['status']} at {r['stopped_at']:.2f} s" if r["stopped_at"] is not None else r["status"]
            print(f"{name:9s} {plant:12s} {stop:24s} max {r['max_abs_lateral_error']:.3f} rms {r['rms_lateral_error']:.3f} "
                  f"steady e_d {r['steady_state_lateral_error']:.3f} m, beta {r['steady_sideslip_deg']:.2f} deg, "
                  f"laps {r['lap_times']}", flush=True)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent).stdout.strip()
    out = {"command": "PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/paths_runs.py", "commit": commit,
           "python": platform.python_version(), "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
           "controller": "paper (default config)", "v_ref": load_config().scenario.v_ref, "runs": rows}
    Path(args.out).write_text(json.dumps(out, indent=1, default=lambda o: None if isinstance(o, float) and math.isnan(o) else o) + "\n",
                              encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
