"""The run's figures: drawn by the forked figure worker exactly as in-process, failures reported, the worker
ending with its parent (issue 21 rows 11, 16)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from driftlab import figure_workers, plots
from driftlab.config import load_config
from driftlab.paths import path_table
from driftlab.results import run_title
from driftlab.sim import simulate

needs_fork = pytest.mark.skipif(not figure_workers.usable(), reason="no fork, one CPU or other threads")


@pytest.fixture(scope="module")
def dt_run():
    return simulate(load_config(None, ['plant.kind="double-track"']), 3.0, progress=False)


def _args(r):
    return (r.columns, path_table(r.path, float(r["s_true"][-1])), run_title(r.metrics, r.config))


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
@needs_fork
def test_the_worker_draws_the_same_figures_as_in_process(tmp_path, dt_run):
    c, geometry, title = _args(dt_run)
    serial, forked = tmp_path / "serial", tmp_path / "forked"
    serial.mkdir(), forked.mkdir()
    plots.plot_run(c, geometry, title, serial, dt_run.metrics, dt_run.config)
    with figure_workers.FigureWorkers() as w:
        assert w.started
        plots.plot_run(c, geometry, title, forked, dt_run.metrics, dt_run.config, workers=w)
        w.wait()
        assert not w.started  # done: ended
    names = sorted(p.name for p in serial.iterdir())
    assert names == sorted(plots.figures_for(c)) == sorted(p.name for p in forked.iterdir())
    assert {"path.png", "states.png", "wheels.png", "forces.png"} <= set(names)
    for n in names:
        assert (serial / n).read_bytes() == (forked / n).read_bytes(), n


@pytest.mark.parametrize("drawn", [True, False])
def test_a_prebuilt_figure_draws_the_same_png_as_a_fresh_one(tmp_path, dt_run, monkeypatch, drawn):
    """plots.prebuild builds the figures before the data (the worker's head start), and with ``draw_empty`` draws
    them once, empty: what it leaves must not show in the PNG (limits, ticks, labels of the data are set at the real
    draw), byte for byte."""
    c, geometry, title = _args(dt_run)
    fresh, early = tmp_path / "fresh", tmp_path / "early"
    fresh.mkdir(), early.mkdir()
    monkeypatch.setattr(plots, "_POOL", {})
    names = plots.figures_for(c)
    for n in names:
        plots.draw(n, c, geometry, fresh, title, dt_run.metrics, dt_run.config)
    asked = []
    assert plots.prebuild(names, stop=lambda: bool(asked.append(1)), draw_empty=drawn) == len(names)
    assert len(asked) == len(names) * (2 if drawn else 1)  # drawn: asked again before each empty draw
    for n in names:
        plots.draw(n, c, geometry, early, title, dt_run.metrics, dt_run.config)
    assert not any(plots._POOL.values())  # each drawn on the figure made for it
    for n in names:
        assert (fresh / n).read_bytes() == (early / n).read_bytes(), n


def test_prebuild_stops_when_told_and_an_unmatched_layout_is_not_used(tmp_path, monkeypatch):
    monkeypatch.setattr(plots, "_POOL", {})
    assert plots.prebuild(stop=lambda: True) == 0
    calls = iter((False, True))
    assert plots.prebuild(stop=lambda: next(calls)) == 1  # the first, then told to stop
    assert plots.PREBUILD[0] == "path.png" and set(plots.PREBUILD) <= set(plots.LAYOUTS)
    assert len(plots._POOL[plots._layout_key(plots.LAYOUTS["path.png"])]) == 1
    fig, _ = plots._figure(**{**plots.LAYOUTS["path.png"], "wspace": 0.3})  # another layout: a new figure
    assert len(plots._POOL[plots._layout_key(plots.LAYOUTS["path.png"])]) == 1


def test_figures_for_skips_what_the_run_has_no_columns_for():
    c = {"t": np.zeros(2), "kappa_fl": np.zeros(2)}
    assert "forces.png" not in plots.figures_for(c) and "wheels.png" in plots.figures_for(c)
    assert plots.figures_for(c)[0] == "path.png"  # the costliest first


@needs_fork
def test_a_figure_that_fails_in_the_worker_raises_in_the_parent(tmp_path, dt_run, monkeypatch):
    c, geometry, title = _args(dt_run)
    monkeypatch.setitem(plots.DRAW, "states.png", lambda *a: 1 / 0)  # the fork inherits the patched table
    with figure_workers.FigureWorkers() as w:
        with pytest.raises(figure_workers.FigureWorkerError, match="states.png: ZeroDivisionError"):
            plots.plot_run(c, geometry, title, tmp_path, dt_run.metrics, dt_run.config, workers=w)
            w.wait()


@needs_fork
def test_the_worker_ends_with_its_parent_even_killed(tmp_path):
    # a parent that starts the worker and dies by SIGKILL without a word: the worker must not outlive it
    code = ("import os, signal, sys; from driftlab.figure_workers import FigureWorkers; w = FigureWorkers(); "
            "print(w._child[0], flush=True); os.kill(os.getpid(), signal.SIGKILL)")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(plots.__file__).parents[1]),
                                                        os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    pid = int(out.stdout.split()[0])
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        with open(f"/proc/{pid}/stat") as f:  # a zombie waiting for init to reap it counts as ended
            if f.read().split(")")[-1].split()[0] == "Z":
                return
        time.sleep(0.1)
    pytest.fail(f"figure worker {pid} outlived its parent")


def test_window_labels_are_rounded_and_abut():
    t = np.arange(0.0, 15.15, 0.05)  # a figure-8's odd duration: 15.15 s
    w = plots.windows(t, paper=False)
    assert all(round(a, 1) == a and round(b, 1) == b for a, b in w)
    assert all(w[i][1] == w[i + 1][0] for i in range(3))
    assert w[0][0] == 0.0 and abs(w[-1][1] - 15.2) < 1e-9


def test_the_cold_compile_reports_its_progress(monkeypatch, capsys):
    # fed numba's compile events by hand (a real cold compile takes minutes): the first announces, later ones count
    from types import SimpleNamespace

    from driftlab import kernels

    notice = kernels._CompileNotice()
    monkeypatch.setattr(kernels, "PROGRESS_EVERY_S", 0.0)

    def event(name):
        fn = SimpleNamespace(__module__="driftlab.kernels.qp", __name__=name)
        return SimpleNamespace(data={"dispatcher": SimpleNamespace(py_func=fn)})

    for name in ("a", "b", "a"):  # a kernel compiled twice counts once
        notice.on_start(event(name))
        notice.on_end(event(name))
    notice.on_start(SimpleNamespace(data={"dispatcher": SimpleNamespace(py_func=SimpleNamespace(
        __module__="numpy.x", __name__="c"))}))  # not ours: silent
    lines = capsys.readouterr().err.splitlines()
    total = len(kernels.KERNELS)
    assert lines[0] == kernels.NOTICE_TEXT
    assert [ln.split("... ")[1].split(",")[0] for ln in lines[1:]] == [f"1/{total}", f"2/{total}", f"2/{total}"]
    assert all(ln.startswith(kernels.NOTICE_TEXT) for ln in lines)  # so that one filter drops them all


def test_the_early_worker_is_started_only_for_a_run_with_figures(monkeypatch):
    from driftlab import cli

    started = []
    monkeypatch.setattr(figure_workers, "FigureWorkers", lambda: started.append(1) or "workers")
    for argv in (["run", "--no-plots"], ["run", "--no-p"], ["run", "-h"], ["sweep", "circle30"], []):
        assert cli._early_figure_workers(argv) is None, argv
    assert cli._early_figure_workers(["run", "circle30"]) == "workers" and started == [1]


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
@needs_fork
def test_a_run_through_the_cli_draws_every_figure_with_the_early_worker(tmp_path):
    from driftlab import cli

    out = tmp_path / "run"
    assert cli.main(["run", "circle30", "--plant", "double-track", "--duration", "2", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.glob("*.png")) == sorted(
        plots.figures_for({**{k: 0 for k in ("FXf_cmd", "kappa_fl")}, "t": 0}))


def test_the_worker_prebuilds_only_with_a_cpu_to_spare(monkeypatch):
    monkeypatch.setattr(figure_workers.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(figure_workers.os, "getloadavg", lambda: (1.2, 1.0, 1.0))
    assert figure_workers.spare_cpu()  # one run on two CPUs: the other is free
    monkeypatch.setattr(figure_workers.os, "getloadavg", lambda: (1.6, 1.0, 1.0))
    assert not figure_workers.spare_cpu()
    monkeypatch.setattr(figure_workers.os, "cpu_count", lambda: 8)
    assert figure_workers.spare_cpu()


def test_the_worker_splits_the_figures_into_the_two_sets_of_closest_cost(monkeypatch):
    """Against every partition enumerated by itertools: the split the figure worker draws in parallel is the one
    whose two costs differ least, and every figure is drawn once."""
    import itertools
    from types import SimpleNamespace

    from driftlab import figure_workers

    rng = np.random.default_rng(7)
    names = [f"f{i}.png" for i in range(7)]
    for _ in range(20):
        cost = dict(zip(names, rng.uniform(0.05, 0.4, len(names))))
        fake = SimpleNamespace(draw_cost=cost.get, figures_for=lambda c: list(names))
        mine, theirs = figure_workers._halves(fake, {})
        assert sorted(mine + theirs) == sorted(names)
        total = sum(cost.values())
        best = min(abs(total - 2 * sum(cost[n] for n in sub))
                   for k in range(len(names) + 1) for sub in itertools.combinations(names, k))
        assert abs(total - 2 * sum(cost[n] for n in mine)) == pytest.approx(best, abs=1e-12)


def test_a_figure_the_prebuild_did_not_make_counts_as_costlier(monkeypatch):
    """The split weighs each figure by what it costs now: a prebuilt one its COST, one the run arrived before
    UNBUILT times that; drawn (its prebuilt figure used), it is unbuilt again."""
    monkeypatch.setattr(plots, "_POOL", {})
    assert plots.UNBUILT > 1
    assert plots.draw_cost("path.png") == pytest.approx(plots.COST["path.png"] * plots.UNBUILT)
    assert plots.prebuild(["path.png"]) == 1
    assert plots.draw_cost("path.png") == pytest.approx(plots.COST["path.png"])
    assert plots.draw_cost("wheels.png") == pytest.approx(plots.COST["wheels.png"] * plots.UNBUILT)
    plots._figure(**plots.LAYOUTS["path.png"])
    assert plots.draw_cost("path.png") == pytest.approx(plots.COST["path.png"] * plots.UNBUILT)


def test_the_figures_references_are_the_configs_numbers():
    """The worker is handed FigureRefs instead of the Config: each field is the config's own number."""
    from driftlab.config import load_config

    cfg = load_config(None, ["mpc.delta_max=31", "vehicle.mu=0.7"])
    refs = plots.FigureRefs.of(cfg)
    assert (refs.delta_max, refs.mu_road) == (31.0, 0.7)
    assert plots.FigureRefs.of(refs) is refs and plots.FigureRefs.of(None) == plots.FigureRefs()


def test_a_figure_png_holds_the_canvas_pixels_and_matplotlibs_metadata(tmp_path):
    """plots.png_bytes (the figures' own PNG writer): decoded by Pillow, the very pixels Agg drew, the DPI, the
    Software text savefig writes; and the same pixels as savefig's PNG of the same figure."""
    from PIL import Image

    plots.preload()
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig, axes = plots._new_figure(**plots.LAYOUTS["commands.png"])
    t = np.linspace(0.0, 80.0, 1600)
    axes[0, 0].plot(t, np.sin(t), label="front")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[1, 0].set_xlabel("t [s]")
    plots._save(fig, tmp_path / "own.png")
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    drawn = np.asarray(canvas.buffer_rgba())
    with Image.open(tmp_path / "own.png") as img:
        img.verify()  # chunk CRCs and structure
    with Image.open(tmp_path / "own.png") as img:
        assert img.mode == "RGBA" and img.size == (800, 550)
        assert np.array_equal(np.asarray(img), drawn)
        assert img.info["dpi"] == pytest.approx((plots.DPI, plots.DPI), abs=0.01)
        assert img.info["Software"] == f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/"
    fig.savefig(tmp_path / "savefig.png", dpi=plots.DPI)
    with Image.open(tmp_path / "savefig.png") as ref:
        assert np.array_equal(np.asarray(ref), drawn)
        assert ref.info["Software"] == img.info["Software"]


def test_png_bytes_of_a_small_image_decode_exactly():
    """A random RGBA image of odd size, every byte value: decoded back bit for bit."""
    import io

    from PIL import Image

    rgba = np.random.default_rng(5).integers(0, 256, size=(7, 13, 4), dtype=np.uint8)
    with Image.open(io.BytesIO(plots.png_bytes(rgba, 72.0))) as img:
        assert np.array_equal(np.asarray(img), rgba)
        assert img.info["dpi"] == pytest.approx((72.0, 72.0), abs=0.01)


def test_the_text_cache_draws_the_pixels_plain_agg_draws(tmp_path):
    """plot_text.TextCachedCanvas (text sizes and glyphs kept across every figure of the process): two figures of
    different sizes sharing strings, drawn twice each (the second time from the caches), rotated and mathtext
    labels among them, are pixel for pixel what matplotlib's own Agg canvas draws of the same figures."""
    plots.preload()
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from driftlab import plot_text

    def figure(size):
        fig, axes = plots._new_figure(rows=2, cols=1, size=size, sharex=True)
        t = np.linspace(0.0, 80.0, 400)
        axes[0, 0].plot(t, np.cos(t / 7), label="front")
        axes[0, 0].legend(fontsize=8, loc="best")
        axes[0, 0].set_ylabel("beta [deg]")
        axes[1, 0].set_ylabel(r"$\beta_{ref}$ [deg]")
        axes[1, 0].text(10, 0.2, "rotated 30", rotation=30)
        axes[1, 0].text(40, 0.5, "front", fontsize=12, ha="center", va="center")  # the legend's, larger
        axes[1, 0].set_xlabel("t [s]")
        fig.suptitle("circle30 on double-track", fontsize=9)
        return fig

    def pixels(fig, canvas):
        canvas(fig).draw()
        return np.asarray(fig.canvas.buffer_rgba()).copy()

    plot_text._SIZES.clear(), plot_text._GLYPHS.clear(), plot_text._HEIGHTS.clear()
    for size in ((8, 5.5), (6, 4), (8, 5.5)):
        plain = pixels(figure(size), FigureCanvasAgg)
        assert np.array_equal(pixels(figure(size), plot_text.TextCachedCanvas), plain), size
    assert plot_text._SIZES and plot_text._HEIGHTS and (plot_text._GLYPHS or not plot_text.SHAPES)
