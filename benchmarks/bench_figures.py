"""CPU seconds of a run's figures by stage and by candidate (issue 21 row 11), in fresh processes, alternating.

    python benchmarks/bench_figures.py [--pairs 7] [--run RUN_DIR] [--out benchmarks/results/figure_costs.json]

Each sample is one fresh interpreter that draws the seven figures of one run (``driftlab run circle30 --plant
double-track --no-plots``, made once into a temporary folder unless ``--run``) as a figure worker does, and
reports the CPU seconds (``time.process_time``) of matplotlib's import (:func:`driftlab.plots.preload`), of the
prebuild and of the drawing that follows; the variants take turns (each round starting with the next), so they
see the same load. The variants:

- ``plain agg``: matplotlib's own Agg renderer (no text caches), no prebuild: the drawing with nothing ahead;
- ``text cache``: :class:`driftlab.plot_text.TextCachedCanvas` (this source), no prebuild;
- ``text cache, built``: every figure built ahead (:func:`driftlab.plots.prebuild`, as the worker does);
- ``text cache, built and drawn``: built, then drawn once empty (``prebuild(draw_empty=True)``);
- ``plain agg, built and drawn``: the same without the text caches.

Every variant's PNGs are compared byte for byte with the first variant's. Also recorded: the wall and CPU
seconds of each stage's median and the 1-min load before each sample (the machine is shared)."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

from bench_run import _cpu  # noqa: E402  (beside this file)

SRC = Path(__file__).resolve().parents[1] / "src"
VARIANTS = {"plain agg": ("plain", "none"), "text cache": ("cache", "none"), "text cache, built": ("cache", "built"),
            "text cache, built and drawn": ("cache", "all"), "plain agg, built and drawn": ("plain", "all")}
"""Each variant's (renderer, prebuild): the renderer plain Agg or the text-cached one; prebuild none, built, or
built and drawn empty ("all")."""


def _columns(path: Path) -> dict:
    """A CSV's named columns (results.read_timeseries without importing driftlab.results, which imports numba:
    a figure worker has not)."""
    import numpy as np

    header = path.read_text(encoding="utf-8").split("\n", 1)[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def sample(text: str, prebuild: str, run: Path, out: Path, title: str, profile=None) -> dict:
    """One variant's costs in this (fresh) process: the figures of ``run`` drawn into ``out``, titled ``title``."""
    t0 = time.process_time()
    from driftlab import plots

    plots.preload()
    imported = time.process_time() - t0
    if text == "plain":
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        from driftlab.plot_text import TextCachedCanvas

        TextCachedCanvas.get_renderer = FigureCanvasAgg.get_renderer  # the renderer of plain Agg
    c, geometry = _columns(run / "timeseries.csv"), _columns(run / "path.csv")
    metrics = json.loads((run / "metrics.json").read_text())
    names = plots.figures_for(c)
    t1 = time.process_time()
    if prebuild != "none":
        plots.prebuild(names, draw_empty=prebuild == "all")
    built = time.process_time() - t1
    cfg = tomllib.loads((run / "config.toml").read_text())  # the references as the run's worker is handed them
    refs = plots.FigureRefs(float(cfg["mpc"]["delta_max"]), float(cfg["vehicle"]["mu"]))
    per = {}
    if profile is not None:
        profile.enable()
    for name in names:
        t = time.process_time()
        plots.draw(name, c, geometry, out, title, metrics, refs)
        per[name] = time.process_time() - t
    if profile is not None:
        profile.disable()
    return {"import_s": imported, "prebuild_s": built, "draw_s": sum(per.values()), "per_figure_s": per}


PROFILED = {"text drawn (Text.draw)": ("text.py", "draw"), "legends drawn (Legend.draw)": ("legend.py", "draw"),
            "lines drawn (Line2D.draw: data, grid, tick marks)": ("lines.py", "draw"),
            "Agg path rasterising (RendererAgg.draw_path)": ("backend_agg.py", "draw_path"),
            "glyphs rendered (_draw_text_glyphs_and_boxes)": ("backend_agg.py", "_draw_text_glyphs_and_boxes"),
            "ticks made (Axis.get_major_ticks)": ("axis.py", "get_major_ticks"),
            "axes made (Figure.subplots)": ("figure.py", "subplots"),
            "legend 'best' placement (Legend._find_best_position)": ("legend.py", "_find_best_position"),
            "PNG written (plots.png_bytes)": ("plots.py", "png_bytes")}
"""What :func:`profile_shares` reports: a label and the (file, function) whose cumulative time it is."""


def profile_shares(text: str, prebuild: str, run: Path, out: Path, title: str) -> dict:
    """The share of the drawing (after the prebuild) each of PROFILED takes, from cProfile's cumulative times."""
    import cProfile
    import pstats

    prof = cProfile.Profile()
    sample(text, prebuild, run, out, title, prof)
    stats = pstats.Stats(prof).stats
    total = sum(tt for (f, _, fn), (_, _, tt, _, _) in stats.items())
    cum = {label: sum(ct for (f, _, fn), (_, _, _, ct, _) in stats.items() if f.endswith(file) and fn == func)
           for label, (file, func) in PROFILED.items()}
    return {"profiled_s": total, "shares": {k: v / total for k, v in cum.items()}}


def _run_sample(variant: str, run: Path, out: Path, title: str, profile: bool = False) -> dict:
    text, prebuild = VARIANTS[variant]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(SRC), os.environ.get("PYTHONPATH")) if p)}
    load = os.getloadavg()[0]
    done = subprocess.run([sys.executable, __file__, "--sample", text, prebuild, str(run), str(out), title,
                           *(("--profile",) if profile else ())], check=True,
                          capture_output=True, text=True, env=env)
    return {**json.loads(done.stdout.splitlines()[-1]), "load_1min_before": load}


def _make_run(folder: Path) -> Path:
    run = folder / "run"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(SRC), os.environ.get("PYTHONPATH")) if p)}
    subprocess.run([sys.executable, "-m", "driftlab", "run", "circle30", "--plant", "double-track", "--no-plots",
                    "--out", str(run)], check=True, stdout=subprocess.DEVNULL, env=env)
    return run


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=7, help="samples of each variant, taken in turns")
    ap.add_argument("--run", help="a run folder to draw (default: circle30 on double-track, made once)")
    ap.add_argument("--out", default="bench/figure_costs.json")
    ap.add_argument("--sample", nargs=5, help=argparse.SUPPRESS)  # TEXT PREBUILD RUN OUT TITLE: one sample
    ap.add_argument("--profile", action="store_true", help=argparse.SUPPRESS)  # with --sample: the shares
    args = ap.parse_args()
    if args.sample:
        text, prebuild, run, out, title = args.sample
        fn = profile_shares if args.profile else sample
        print(json.dumps(fn(text, prebuild, Path(run), Path(out), title)))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run = Path(args.run) if args.run else _make_run(tmp)
        sys.path.insert(0, str(SRC))
        from driftlab.results import run_title

        title = run_title(json.loads((run / "metrics.json").read_text()))
        outs = {v: tmp / f"v{i}" for i, v in enumerate(VARIANTS)}
        for folder in outs.values():
            folder.mkdir()
        samples = {v: [] for v in VARIANTS}
        order = list(VARIANTS)
        for i in range(args.pairs):
            for v in order[i % len(order):] + order[:i % len(order)]:  # each round starts one later: no variant
                samples[v].append(_run_sample(v, run, outs[v], title))  # always sees the load of a round's end
        (tmp / "profiled").mkdir()
        profiles = {v: _run_sample(v, run, tmp / "profiled", title, profile=True)
                    for v in ("text cache", "text cache, built and drawn")}  # one each, under cProfile
        first = outs[next(iter(VARIANTS))]
        identical = {v: all((first / p.name).read_bytes() == p.read_bytes() for p in sorted(outs[v].glob("*.png")))
                     and len(list(outs[v].glob("*.png"))) == len(list(first.glob("*.png"))) for v in VARIANTS}
        figures = len(list(first.glob("*.png")))
    med = statistics.median
    results = {"date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "pairs": args.pairs, "figures": figures,
               "cpu": _cpu(), "cores": os.cpu_count(),
               "variants": {v: {"renderer": VARIANTS[v][0], "prebuild": VARIANTS[v][1],
                                "import_s_median": med(s["import_s"] for s in ss),
                                "prebuild_s_median": med(s["prebuild_s"] for s in ss),
                                "draw_s_median": med(s["draw_s"] for s in ss),
                                "draw_s": [round(s["draw_s"], 4) for s in ss],
                                "per_figure_s_median": {n: med(s["per_figure_s"][n] for s in ss)
                                                        for n in ss[0]["per_figure_s"]},
                                "load_1min": [round(s["load_1min_before"], 2) for s in ss],
                                "pixels_identical_to_first": identical[v]} for v, ss in samples.items()},
               "profiles": profiles}
    for v, r in results["variants"].items():
        print(f"{v:28s} import {r['import_s_median']:.3f} s, prebuild {r['prebuild_s_median']:.3f} s, draw "
              f"{r['draw_s_median']:.3f} s CPU (median of {args.pairs}), load {min(r['load_1min'])}-"
              f"{max(r['load_1min'])}, pixels identical: {r['pixels_identical_to_first']}")
    from driftlab.results import write_json_atomic

    write_json_atomic(args.out, results)
    print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
