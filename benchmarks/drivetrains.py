"""The drivetrain comparison of issue 14: benchmarks/results/drivetrains.json (docs/drivetrains.md).

    python benchmarks/drivetrains.py [--out benchmarks/results/drivetrains.json]

Rows: every (drivetrain, controller) of driftlab.experiments.drivetrains.CASES whose controller
kind is registered, on circle30 and the spiral, at road mu 1.0 and 0.8 (the controller told the
road), on the double-track plant (figure: docs/figures/drivetrains.png); then where the rwd-drift
model has a drift equilibrium on the 30 m circle (a scan over speed and mu), and the rwd-drift
controller run at each of those points, to report what it achieves there.
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import time
from pathlib import Path

from driftlab.config import load_config
from driftlab.control.rwd_drift import equilibrium_scan
from driftlab.experiments.drivetrains import case_config, compare, figure, run_case, table

ROOT = Path(__file__).resolve().parents[1]
FIGURE = ROOT / "docs" / "figures" / "drivetrains.png"
SCAN_SPEEDS = (8.0, 10.0, 12.0, 14.0, 15.0, 16.0, 17.0, 18.0)
SCAN_MU = (1.0, 0.8, 0.6, 0.4)
"""Where the rwd-drift model's drift equilibria on the 30 m circle are searched (docs/drivetrains.md)."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "drivetrains.json"))
    args = ap.parse_args()
    t0 = time.time()
    rows = compare(log=print)
    scan = equilibrium_scan(load_config(None, ['vehicle.drivetrain="rwd-fws"']), 30.0, SCAN_SPEEDS, SCAN_MU)
    for e in scan:
        print(f"rwd-drift model, R 30 m, mu {e['mu']:.1f}, v {e['v']:4.1f} m/s: {e['equilibrium']}")
    # what rwd-drift achieves where its model has a drift (circle30 at the speed and mu of each equilibrium)
    extra = []
    for e in scan:
        if e["equilibrium"] is not None:
            r = {**run_case(case_config("rwd-fws", "rwd-drift", "circle30", e["mu"], v_ref=e["v"])), "path": "circle30"}
            print(f"v {e['v']:g} m/s: " + table([r]).splitlines()[1])
            extra.append(r)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    doc = {"command": "python benchmarks/drivetrains.py", "commit": commit, "python": platform.python_version(),
           "wall_s": time.time() - t0, "rows": rows, "rwd_drift_where_an_equilibrium_exists": extra,
           "rwd_drift_equilibria_circle30": scan}
    from driftlab.results import write_json_atomic

    write_json_atomic(args.out, doc)  # never half-written
    figure(rows, FIGURE)
    print(f"-> {args.out}, {FIGURE}")


if __name__ == "__main__":
    main()
