"""What the compiled kernels cost and buy (issue 11): compile time, today's route, the Monte Carlo sweep.

    python benchmarks/bench_compiled.py [--baseline DIR] [--mc-samples 1000] [--out bench/compiled.json]

- ``compile``: wall time of ``driftlab run circle30 --plant double-track --no-plots`` with a cold kernel
  cache (a fresh ``NUMBA_CACHE_DIR``), then again warm; and the seconds numba spent compiling
  driftlab's kernels in a process that runs both plants and every controller (``kernels.NOTICE``).
- ``baseline`` (with ``--baseline DIR``, a checkout of the code before the kernels, e.g.
  ``git worktree add /tmp/before 1710f26``, the last main before the kernels): the same closed-loop timings as ``driftlab bench``'s
  ``routes`` (controller step on circle30 and the spiral, real-time factor of each plant), measured
  on that checkout in a subprocess, beside this checkout's compiled route, in the same call.
- ``monte_carlo``: wall time of ``driftlab sweep circle30 --plant double-track --samples N --seed 1
  --jobs 2``, start-up included (target: N = 1000 in <= 6 min on the 2-core machine).

The machine's load average is recorded before and after each part: the machine is shared.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

MEASURE = """
import json, time, statistics
import numpy as np
from driftlab.config import load_config, with_parts
from driftlab.paths import PRESETS
from driftlab.sim import simulate
try:
    from driftlab.control import CONTROLLERS
    kinds = list(CONTROLLERS.names())
except ImportError:
    kinds = ["paper"]
cfg = load_config(None)
out = {"controller_step_us": {}, "realtime_factor": {}}
for kind in kinds:
    for name in ("circle30", "spiral"):
        c = with_parts(cfg, path=PRESETS[name], plant={"kind": "nominal"}, controller={"kind": kind})
        try:
            simulate(c, 0.1, progress=False, prediction_times=())
        except Exception as exc:  # a controller that refuses the default vehicle (another drivetrain's)
            out["controller_step_us"][f"{kind}/{name}"] = {"skipped": str(exc).splitlines()[0]}
            continue
        # None: the path's own duration; the medians of REPEAT runs' medians and p99s (as driftlab bench)
        ms = [simulate(c, DURATION, progress=False, prediction_times=()).metrics for _ in range(REPEAT)]
        out["controller_step_us"][f"{kind}/{name}"] = {
            "median_us": statistics.median(m["controller_step_us_median"] for m in ms),
            "p99_us": statistics.median(m["controller_step_us_p99"] for m in ms), "repeats": REPEAT}
for plant in ("nominal", "double-track"):
    c = with_parts(cfg, path=PRESETS["circle30"], plant={"kind": plant})
    simulate(c, 0.1, progress=False, prediction_times=())
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        r = simulate(c, DURATION or 80.0, progress=False, prediction_times=())
        walls.append(time.perf_counter() - t0)
    w = statistics.median(walls)
    out["realtime_factor"][plant] = {"wall_s": w, "realtime_factor": len(r["t"]) * c.mpc.T / w}
print(json.dumps(out))
"""

WARM_ALL = """
import json
from driftlab.config import load_config, with_parts
from driftlab.control import CONTROLLERS
from driftlab.paths import PRESETS
from driftlab.sim import simulate
from driftlab.kernels import NOTICE
cfg = load_config(None)
for plant in ("nominal", "double-track"):
    for kind in CONTROLLERS.names():
        for name in ("circle30", "spiral"):
            try:
                simulate(with_parts(cfg, path=PRESETS[name], plant={"kind": plant}, controller={"kind": kind}), 0.2,
                         progress=False, prediction_times=())
            except Exception:  # a controller that refuses the default vehicle (another drivetrain's)
                pass
print(json.dumps({"compile_s": NOTICE.seconds, "kernels_compiled": len(NOTICE.compiled)}))
"""


def load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def driftlab_cmd() -> list[str]:
    return [sys.executable, "-m", "driftlab"]


HERE = {"PYTHONPATH": str(ROOT / "src")}
"""This checkout first on the path (the venv may hold another editable install)."""


def run_py(code: str, env: dict) -> dict:
    done = subprocess.run([sys.executable, "-c", code], env={**os.environ, **HERE, **env}, capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def compile_cost() -> dict:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, **HERE, "NUMBA_CACHE_DIR": cache}
        walls = []
        notice = ""
        for i in range(2):
            t0 = time.perf_counter()
            done = subprocess.run(driftlab_cmd() + ["run", "circle30", "--plant", "double-track", "--no-plots",
                                                    "--out", str(Path(tmp) / f"r{i}")],
                                  env=env, capture_output=True, text=True, check=True)
            walls.append(time.perf_counter() - t0)
            notice = notice or ("compiling kernels" in done.stderr and done.stderr.splitlines()[0])
    with tempfile.TemporaryDirectory() as cache:
        every = run_py(WARM_ALL, {"NUMBA_CACHE_DIR": cache})
    return {"run_cold_s": walls[0], "run_warm_s": walls[1], "notice": notice, **every}


def monte_carlo(samples: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run(driftlab_cmd() + ["sweep", "circle30", "--plant", "double-track", "--samples", str(samples),
                                         "--seed", "1", "--jobs", "2", "--out", str(Path(tmp) / "sw"), "--yes"],
                       check=True, capture_output=True, text=True, env={**os.environ, **HERE})
        wall = time.perf_counter() - t0
    return {"samples": samples, "wall_s": wall, "target_s": 360.0 * samples / 1000}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="checkout of the code before the kernels (its src/ is used)")
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated seconds per timed run (default: each path's own, circle30 80 s, spiral 60 s)")
    ap.add_argument("--repeat", type=int, default=5, help="timed runs per controller and path (their medians)")
    ap.add_argument("--mc-samples", type=int, default=0, help="Monte Carlo runs to time (0: skip)")
    ap.add_argument("--skip-compile", action="store_true", help="skip the cold-cache measurement")
    ap.add_argument("--out", default="bench/compiled.json")
    args = ap.parse_args(argv)
    out: dict = {"load_before": load()}
    if not args.skip_compile:
        print("compile time (cold cache) ...", file=sys.stderr)
        out["compile"] = compile_cost()
    code = MEASURE.replace("DURATION", repr(args.duration)).replace("REPEAT", repr(args.repeat))
    print("compiled route ...", file=sys.stderr)
    out["compiled"] = run_py(code, {})
    if args.baseline:
        print(f"baseline {args.baseline} ...", file=sys.stderr)
        out["baseline"] = run_py(code, {"PYTHONPATH": str(Path(args.baseline) / "src")})
        out["baseline_dir"] = str(args.baseline)
    if args.mc_samples:
        print(f"Monte Carlo, {args.mc_samples} runs ...", file=sys.stderr)
        out["monte_carlo"] = monte_carlo(args.mc_samples)
    out["load_after"] = load()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
