"""What ``driftlab reproduce`` runs: every job of the report, as picklable records."""

from __future__ import annotations

import dataclasses
from pathlib import Path

PLANTS_DEFAULT = ("nominal", "double-track")
MODES = ("none", "direct", "filtered")
PRED_TIME = 40.0
"""s: when the MPC's prediction over its horizon is recorded (circle30)."""
QUICK_DURATIONS = {"circle30": 12.0, "spiral": 8.0}
QUICK_BEYOND = {"circle30": 3.0, "spiral": 3.0, "figure-8 R 20 m, 9 m/s": 3.0, "track": 3.0}
"""Quick mode's seconds per beyond-the-paper case (by path label)."""
QUICK_PRED_TIME = 5.0


def plan_jobs(cfg, root: Path, plants: list[str], quick: bool) -> list[dict]:
    """Every run of the report, as picklable job records (each with its whole config)."""
    from driftlab.config import with_parts
    from driftlab.paths import PRESETS

    jobs: list[dict] = [{"kind": "validation", "name": "validation", "cfg": cfg, "out": str(root / "validation")}]
    for plant in plants:
        dur = QUICK_DURATIONS["circle30"] if quick else None
        pred = QUICK_PRED_TIME if quick else PRED_TIME
        for mode in MODES:
            name = f"circle30-{plant}-{mode}"
            c = with_parts(cfg, path=PRESETS["circle30"], plant={"kind": plant})
            c = c.replace(mpc=dataclasses.replace(c.mpc, compensation=mode))
            jobs.append({"kind": "run", "name": name, "cfg": c, "plant": plant, "duration": dur,
                         "prediction_times": [pred], "out": str(root / "runs" / name)})
        name = f"spiral-{plant}-filtered"
        c = with_parts(cfg, path=PRESETS["spiral"], plant={"kind": plant})
        c = c.replace(mpc=dataclasses.replace(c.mpc, compensation="filtered"))
        jobs.append({"kind": "run", "name": name, "cfg": c, "plant": plant,
                     "duration": QUICK_DURATIONS["spiral"] if quick else None,
                     "prediction_times": [], "out": str(root / "runs" / name)})
    return jobs
