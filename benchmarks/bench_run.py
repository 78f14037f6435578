"""Wall time of whole CLI runs, start-up included, and the controller step inside them.

    python benchmarks/bench_run.py [--repeat 5] [--plants nominal,double-track] [--out bench/runs.json]
    python benchmarks/bench_run.py --figures [--baseline-src OLD/src] [--repeat 5] [--cold] [--out bench/run_figures.json]

``--figures`` (issue 21 row 11): `driftlab run circle30 --plant double-track` with its figures, warm
kernel cache, target <= 1.5 s on a quiet machine; with ``--baseline-src`` the same run of another source
tree (e.g. ``git archive d196325 src | tar -x -C /tmp/old``) is timed alternately with it, so the two see the
same load. Each sample records wall and CPU seconds (the process and its children) and the load average
(1 min) before it: the machine is shared, and a wall time means little without its load. Before each round
the DAQP yardstick is read: the median of one warm DAQP solve over the QPs of the paper's controller on circle30
(nominal plant), the number benchmarks/results/bench.json's ``qp_solvers.daqp`` holds for the machine that wrote
it (the "quiet machine"); the ratio of the two says how much slower this machine was at the time. The runs are
started with their bytecode written and cached (``PYTHONDONTWRITEBYTECODE`` removed), as an installed package
has it. ``--cold``: one run of each tree with an empty kernel cache (a fresh ``NUMBA_CACHE_DIR``) as well, its
wall and CPU seconds and the progress lines it printed.

Targets (issue 2, 3): circle30 80 s on the nominal plant <= 1 s wall; on the
double-track plant <= 3 s; controller step median <= 150 us. Medians over
repeats: the machine is shared and noisy. Writes bench/runs.json (untracked);
``--out benchmarks/results/runs.json`` refreshes the numbers the README shows.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS_S = {"nominal": 1.0, "double-track": 3.0}


def driftlab_exe() -> str:
    exe = Path(sys.executable).with_name("driftlab")
    return str(exe) if exe.exists() else "driftlab"


def time_run(plant: str, scenario: str = "circle30") -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        t0 = time.perf_counter()
        subprocess.run([driftlab_exe(), "run", scenario, "--plant", plant, "--no-plots", "--out", out],
                       check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        metrics = json.loads(Path(out, "metrics.json").read_text())
    return wall, metrics


FIGURES_TARGET_S = 1.5
"""Issue 21's acceptance: circle30 on the double-track plant with its figures, warm cache, quiet machine."""


def busy_cpu_s() -> float | None:
    """CPU seconds the whole machine has spent busy since boot (every process, /proc/stat), or None off Linux."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except OSError:
        return None
    user, nice, system, _idle, _iowait, irq, softirq, steal = (int(f) for f in fields[:8])
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def time_source(src: str, plant: str = "double-track", scenario: str = "circle30", plots: bool = True,
                cache_dir: str | None = None) -> dict:
    """One whole run by ``python -m driftlab`` of the source tree ``src``: wall and CPU s, load before it;
    ``cache_dir``: the kernel cache to use (an empty one: a cold compile, whose progress lines are counted)."""
    import resource

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (src, os.environ.get("PYTHONPATH")) if p)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # an installed package has its bytecode
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        load = os.getloadavg()[0]
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        busy0 = busy_cpu_s()
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "driftlab", "run", scenario, "--plant", plant, "--out", out,
                               *(() if plots else ("--no-plots",))], check=True, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True, env=env)
        wall = time.perf_counter() - t0
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        busy1 = busy_cpu_s()
        figures = len(list(Path(out).glob("*.png")))
    own = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    sample = {"wall_s": wall, "cpu_s": own, "load_1min_before": load, "figures": figures}
    if busy0 is not None:  # the share of the machine other processes used meanwhile (the load average counts this
        # benchmark's own runs: back to back, they hold it near 1 on a machine nothing else uses)
        sample["others_cpu_share"] = max(0.0, (busy1 - busy0 - own) / (wall * (os.cpu_count() or 1)))
    if cache_dir is not None:
        sample["progress_lines"] = [ln for ln in done.stderr.splitlines() if "compiling kernels" in ln]
    return sample


def yardstick_qps() -> list:
    """The QPs the yardstick solves: the paper's controller on circle30, nominal plant, 80 s (bench.py's)."""
    from driftlab.bench import record_run
    from driftlab.config import load_config

    return record_run(load_config(None), 80.0)["qps"][1:]


def yardstick_us(qps: list) -> float:
    """Median us of one warm DAQP solve over ``qps`` (bench.json's qp_solvers.daqp median on the quiet machine)."""
    from driftlab.bench import solve_daqp

    return statistics.median(solve_daqp(qps)[1][1:])


def quiet_yardstick() -> dict:
    """The yardstick of the machine benchmarks/results/bench.json was measured on, and that machine."""
    bench = json.loads((Path(__file__).resolve().parent / "results" / "bench.json").read_text())
    return {"daqp_us": bench["qp_solvers"]["daqp"]["median_us"], "cpu": bench["machine"]["cpu"],
            "load_1_5_15": bench["machine"].get("loadavg_1_5_15")}


def _summary(samples: list[dict]) -> dict:
    return {"wall_s_median": statistics.median(s["wall_s"] for s in samples),
            "cpu_s_median": statistics.median(s["cpu_s"] for s in samples),
            "wall_s_min": min(s["wall_s"] for s in samples), "figures": samples[0]["figures"], "samples": samples}


def main_figures(args) -> int:
    """--figures: this source tree's run with figures (and --baseline-src's, alternately)."""
    here = str(Path(__file__).resolve().parents[1] / "src")
    trees = {"new": here, **({"baseline": args.baseline_src} if args.baseline_src else {})}
    for src in trees.values():  # warm the kernel cache (and the OS file cache) of each tree
        time_source(src, plots=False)
    qps = yardstick_qps()
    samples: dict[str, list] = {k: [] for k in trees}
    samples["new_no_figures"] = []  # what the figures add, under the same load
    yardstick = []
    for _ in range(args.repeat):
        yardstick.append(yardstick_us(qps))
        for key, src in trees.items():
            samples[key].append(time_source(src))
        samples["new_no_figures"].append(time_source(here, plots=False))
    yardstick.append(yardstick_us(qps))
    results = {"machine": {"cpu": _cpu(), "cores": os.cpu_count(), "python": platform.python_version()},
               "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "target_s": FIGURES_TARGET_S,
               "case": "driftlab run circle30 --plant double-track (80 s, 7 figures), warm kernel cache",
               "yardstick": {"daqp_us_median": statistics.median(yardstick), "daqp_us": yardstick,
                             "quiet_machine": quiet_yardstick()},
               "runs": {k: _summary(v) for k, v in samples.items()}}
    if args.cold:
        results["cold"] = {}
        for key, src in trees.items():
            with tempfile.TemporaryDirectory() as cache:
                results["cold"][key] = time_source(src, plots=False, cache_dir=cache)
            c = results["cold"][key]
            print(f"{key:9s} cold compile: wall {c['wall_s']:.1f} s, CPU {c['cpu_s']:.1f} s, "
                  f"{len(c['progress_lines'])} progress lines, load {c['load_1min_before']:.1f}")
    if args.baseline_src:
        results["baseline_src"] = args.baseline_label or args.baseline_src
    for key, r in results["runs"].items():
        loads = [s["load_1min_before"] for s in r["samples"]]
        print(f"{key:9s} wall median {r['wall_s_median']:.2f} s (min {r['wall_s_min']:.2f}), CPU median "
              f"{r['cpu_s_median']:.2f} s, {r['figures']} figures, load {min(loads):.1f}-{max(loads):.1f}")
    from driftlab.results import write_json_atomic

    write_json_atomic(args.out, results)
    print(f"-> {args.out}")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--plants", default="nominal,double-track")
    ap.add_argument("--out", help="where to write the results (default bench/runs.json, with --figures "
                                  "bench/run_figures.json)")
    ap.add_argument("--figures", action="store_true", help="time circle30 on the double-track plant with its figures")
    ap.add_argument("--baseline-src", help="with --figures: another source tree to time alternately (old vs new)")
    ap.add_argument("--baseline-label", help="what --baseline-src is (e.g. a commit), recorded in the JSON")
    ap.add_argument("--cold", action="store_true", help="with --figures: also one run of each tree on an empty "
                                                         "kernel cache (the cold compile)")
    args = ap.parse_args()
    if args.figures:
        args.out = args.out or "bench/run_figures.json"
        return main_figures(args)
    args.out = args.out or "bench/runs.json"
    results = {"machine": {"cpu": _cpu(), "cores": os.cpu_count(), "python": platform.python_version()}, "runs": {}}
    for plant in args.plants.split(","):
        walls, steps = [], []
        for _ in range(args.repeat):
            wall, m = time_run(plant)
            walls.append(wall)
            steps.append(m["controller_step_us_median"])
        med = statistics.median(walls)
        results["runs"][plant] = {
            "wall_s_median": med, "wall_s_all": walls, "target_s": TARGETS_S.get(plant),
            "meets_target": med <= TARGETS_S.get(plant, float("inf")),
            "controller_step_us_median": statistics.median(steps), "realtime_factor": 80.0 / med,
        }
        print(f"{plant:13s} circle30 80 s: wall median {med:.2f} s (target {TARGETS_S.get(plant)} s), "
              f"controller step median {statistics.median(steps):.0f} us, {80.0 / med:.0f}x real time")
    from driftlab.results import write_json_atomic

    write_json_atomic(args.out, results)
    print(f"-> {args.out}")
    return 0


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == "__main__":
    sys.exit(main())
