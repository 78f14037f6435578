"""Issue 22's friction-limited speed profile case: a waypoint circle of R 9 m whose file asks 12 m/s, driven with
``[path] speed = "auto"`` (docs/paths.md, eq. P1-P4), the defaults otherwise, both plants, two controllers.

    PYTHONPATH=src python benchmarks/speed_profile_runs.py [--out benchmarks/results/speed_profile.json]

Nothing is tuned: every run is the default config but for the path; a run the controller loses is reported as it
ended (status, time). The bound of the issue: ok, max |e_d| <= 1 m, v_ref <= sqrt(mu g R).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

R, V_FILE, POINTS = 9.0, 12.0, 72
CASES = (("paper", []), ("sideslip-mpc", []))
PLANTS = ("nominal", "double-track")


def circle_file(folder: Path) -> Path:
    """A closed waypoint circle of radius R through the origin, tangent to +x, its v column V_FILE."""
    f = folder / "circle9.csv"
    rows = [f"{R * math.sin(a):.9f},{R * (1 - math.cos(a)):.9f},{V_FILE}"
            for a in (2 * math.pi * i / POINTS for i in range(POINTS))]
    f.write_text("x,y,v\n" + "\n".join(rows) + "\n")
    return f


def run(file: Path, plant: str, controller: str, sets: list[str]) -> dict:
    from driftlab.config import load_config
    from driftlab.paths.speed import G
    from driftlab.sim import simulate

    from driftlab.errors import ConfigError

    cfg = load_config(None, [f'controller.kind="{controller}"', *sets],
                      parts={"path": {"kind": "waypoints", "file": str(file), "speed": "auto"}, "plant": {"kind": plant}})
    try:
        r = simulate(cfg, progress=False, prediction_times=())
    except ConfigError as e:  # the controller's own refusal (no equilibrium at this R and v) is a result
        return {"plant": plant, "controller": controller, "set": sets, "status": "refused", "reason": str(e)}
    m = r.metrics
    return {"plant": plant, "controller": controller, "set": sets, "status": m["status"], "stopped_at": m.get("stopped_at"),
            "max_abs_lateral_error": m["max_abs_lateral_error"], "rms_lateral_error": m["rms_lateral_error"],
            "v_limit": math.sqrt(cfg.path.params.speed_mu * G * R), "v_max_driven": float(r["v"].max())}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "speed_profile.json"))
    args = ap.parse_args(argv)
    from driftlab.paths import make_path
    from driftlab.results import write_json_atomic

    with tempfile.TemporaryDirectory() as d:
        f = circle_file(Path(d))
        path = make_path({"kind": "waypoints", "file": str(f), "speed": "auto"})
        v_plan = max(path.v_ref(s) for s in path.speed.s)
        rows = [run(f, plant, c, sets) for c, sets in CASES for plant in PLANTS]
    write_json_atomic(Path(args.out), {"command": "python benchmarks/speed_profile_runs.py", "radius": R,
                                       "v_file": V_FILE, "v_plan_max": v_plan, "rows": rows})
    for r in rows:
        print(r, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
