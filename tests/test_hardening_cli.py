"""Issue 13's rows 11 on: config --explain, bench --out, figures, animate and the rest of what a new user hits
(tests/test_hardening.py has the sweep, signal and save rows)."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from cli_helpers import cli, dead_pid, one_line, reaped, wait_for

from driftlab import sweep as sw
from driftlab.config import load_config
from driftlab.errors import ConfigError
from driftlab.results import save_run
from driftlab.sim import simulate

SHORT = ["--duration", "0.5", "--no-plots"]


# --------------------------------------------------------------------------- row 11: config --explain


def test_explain_is_toml_of_the_resolved_values(tmp_path, capsys):
    cfg_file = tmp_path / "c.toml"
    cfg_file.write_text("[vehicle]\nm = 1700.0\n")
    rc, stdout, err = cli(capsys, ["config", "--explain", "--config", cfg_file, "--set", "vehicle.mu=0.7",
                                   "--compensation", "none"])
    assert rc == 0, err
    doc = tomllib.loads(stdout)
    assert doc["vehicle"]["mu"] == 0.7 and doc["vehicle"]["m"] == 1700.0 and doc["mpc"]["compensation"] == "none"
    assert "#" in stdout  # the explanations, as comments
    rc, _, err = cli(capsys, ["config", "--explain", "--set", "vehicle.mu=-5"])
    assert rc == 2
    one_line(err, "vehicle.mu")


# --------------------------------------------------------------------------- row 12: bench --out


def test_bench_out_follows_the_folder_rules(tmp_path, capsys):
    run = tmp_path / "run"
    assert cli(capsys, ["run", "circle30", "--out", run, *SHORT])[0] == 0
    before = {p.name: p.read_bytes() for p in run.iterdir()}
    rc, _, err = cli(capsys, ["bench", "--quick", "--out", run])
    assert rc == 2
    one_line(err, "--out")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("x")
    rc, _, err = cli(capsys, ["bench", "--quick", "--out", mine, "--overwrite"])
    assert rc == 2
    one_line(err, "--out")
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before and (mine / "notes.txt").read_text() == "x"


# --------------------------------------------------------------------------- row 16 and the rest


ROOT = Path(__file__).resolve().parents[1]


def test_make_bench_runs_what_exists_into_an_untracked_folder():
    import re
    import shlex

    recipe = ROOT.joinpath("Makefile").read_text().split("\nbench:", 1)[1].split("\n\n", 1)[0]
    lines = [shlex.split(ln.strip()) for ln in recipe.splitlines()[1:] if ln.strip()]
    assert lines
    ignored = {ln.strip().rstrip("/") for ln in ROOT.joinpath(".gitignore").read_text().splitlines()}
    for argv in lines:
        scripts = [a for a in argv if a.endswith(".py")]
        assert all((ROOT / a).is_file() for a in scripts), argv
        out = argv[argv.index("--out") + 1]
        assert re.split(r"[/\\]", out)[0] in ignored, f"{out} is not in .gitignore"


def test_reproduce_default_folder_is_ignored():
    assert "reproduce" in {ln.strip().rstrip("/") for ln in ROOT.joinpath(".gitignore").read_text().splitlines()}


def test_absurd_gravity_names_the_config_key(tmp_path, capsys):
    rc, _, err = cli(capsys, ["run", "circle30", "--plant", "double-track", "--set", "vehicle.g=1e6",
                              "--out", tmp_path / "o", *SHORT])
    assert rc == 2
    line = one_line(err, "vehicle.g")
    assert "with these coefficients" not in line  # the .tir file is fine: the loads are not


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_version_and_python_m_driftlab():
    from driftlab import __version__

    p = subprocess.run([sys.executable, "-m", "driftlab", "--version"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == f"driftlab {__version__}"


def test_config_folder_is_named(tmp_path, capsys):
    rc, _, err = cli(capsys, ["run", "circle30", "--config", tmp_path, "--out", tmp_path / "o", *SHORT])
    assert rc == 2
    one_line(err, "is a folder")


def test_dataclasses_built_in_python_are_range_checked():
    cfg = load_config()
    with pytest.raises(ConfigError, match="mu"):
        dataclasses.replace(cfg.vehicle, mu=-1)


def test_overwrite_names_the_animation_it_drops(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli(capsys, ["run", "circle30", "--out", out, *SHORT])[0] == 0
    assert cli(capsys, ["animate", out, "--fps", "4"])[0] == 0
    rc, _, err = cli(capsys, ["animate", out, "--fps", "4"])
    assert rc == 2
    one_line(err, "animation.gif", "--overwrite")
    rc, _, err = cli(capsys, ["run", "circle30", "--out", out, "--overwrite", *SHORT])
    assert rc == 0
    one_line(err, "warning", "animation.gif")


# --------------------------------------------------------------------------- figures


@pytest.fixture(scope="module")
def double_track_run():
    return simulate(load_config(None, ['plant.kind="double-track"']), 4.0, progress=False)


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_every_run_figure_is_titled_and_shows_the_references(tmp_path, monkeypatch, double_track_run):
    import driftlab.plots as plots
    from driftlab.paths import path_table
    from driftlab.results import run_title

    saved = {}
    real_save = plots._save

    def capture(fig, path):
        saved[Path(path).name] = (fig._suptitle.get_text() if fig._suptitle else "",
                                  [[ln.get_label() for ln in ax.get_lines()] for ax in fig.axes], len(fig.axes))
        real_save(fig, path)

    monkeypatch.setattr(plots, "_save", capture)
    r = double_track_run
    r.metrics["drift_onset_time"] = 1.0  # a short run has none; the marker is what is tested
    title = run_title(r.metrics, r.config)
    assert title == "circle30 on double-track, controller paper, compensation filtered"
    plots.plot_run(r.columns, path_table(r.path, float(r["s_true"][-1])), title, tmp_path, r.metrics,
                   r.config)
    assert set(saved) == set(plots.figures_for(r.columns))  # friction.png only where a friction estimate ran
    assert all(t == title for t, _, _ in saved.values())
    states = saved["states.png"][1]
    assert "omega_r (controller)" in states[1] and "v_ref (controller)" in states[2]  # the v_ref column tracked
    assert all("drift onset 1.0 s" in labels for labels in states)
    errors = saved["errors.png"]
    assert errors[2] == 4 and "e_d (controller)" in errors[1][0]
    assert {"wheel fl", "wheel fr", "wheel rl", "wheel rr"} <= set(saved["utilization.png"][1][0])


def test_sweep_histogram_counts_are_whole(tmp_path, monkeypatch):
    import matplotlib.figure
    from matplotlib.ticker import MaxNLocator

    figs = []
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda self, *a, **k: figs.append(self))
    rows = [{"run": i, "status": "ok", "max_abs_lateral_error": 0.1 * i, "rms_lateral_error": 0.05 * i}
            for i in range(7)]
    definition = {"mode": "monte_carlo", "path": "circle30", "plant": "nominal", "controller": "paper"}
    sw.plot_sweep(rows, definition, sw.summarize(rows), tmp_path / "s.png")
    for ax in figs[0].axes:
        loc = ax.yaxis.get_major_locator()
        assert isinstance(loc, MaxNLocator) and loc._integer
        assert all(float(t).is_integer() for t in ax.get_yticks())


# --------------------------------------------------------------------------- row 15: animate


def test_animate_defaults_progress_and_title(tmp_path, capsys):
    from PIL import Image

    from driftlab.animate import animate, frame_count, load_run_for_animation

    out = tmp_path / "run"
    save_run(out, simulate(load_config(), 4.0, progress=False), plots=False)
    gif = animate(out, progress=True)
    err = capsys.readouterr().err
    assert "animate [" in err and f"{frame_count(0.0, 3.95, 10, 8)}/{frame_count(0.0, 3.95, 10, 8)}" in err
    with Image.open(gif) as im:
        assert im.n_frames == frame_count(0.0, 3.95, 10, 8) == 5
        assert im.size == (864, 432)  # animate.py: the canvas, raised from 576 x 288 (issue 21 row 16)
    title = load_run_for_animation(out)[3]
    assert "run" not in title.split(",")[0].split() and title.startswith("circle30 on nominal")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def _ffmpeg():
    from driftlab.animate import find_ffmpeg

    return find_ffmpeg()


@pytest.mark.skipif(_ffmpeg() is None, reason="no ffmpeg: not on PATH, imageio-ffmpeg not installed")
def test_animate_mp4(tmp_path):
    from driftlab.animate import animate

    out = tmp_path / "run"
    save_run(out, simulate(load_config(), 2.0, progress=False), plots=False)
    mp4 = animate(out, tmp_path / "a.mp4")
    assert mp4.stat().st_size > 0 and mp4.read_bytes()[4:8] == b"ftyp"


def _catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` (its SigCgt mask in /proc)."""
    with contextlib.suppress(OSError):
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    return False


@pytest.mark.parametrize("delay", [0.0, 0.05, 0.2])
def test_sigint_during_start_up_is_one_line(delay, tmp_path):
    """Ctrl-C while Python is still importing driftlab (the top-level API is lazy) gives one line, no traceback.

    The readiness signal: driftlab's handlers are in place once the child catches SIGTERM (Python's own start-up
    catches SIGINT only); before that a Ctrl-C is Python's traceback, whatever driftlab does. ``delay`` counts
    from there: the imports of argparse, the sub-commands and the run still lie ahead."""
    import signal
    import time

    exe = Path(sys.executable).with_name("driftlab")
    p = subprocess.Popen([str(exe), "run", "circle30", "--no-plots", "--out", str(tmp_path / "o")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with reaped(p):
        wait_for(lambda: _catches(p.pid, signal.SIGTERM) or p.poll() is not None, 60, "driftlab's signal handlers")
        time.sleep(delay)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
    assert "Traceback" not in err
    assert p.returncode in (130, -signal.SIGINT) or p.returncode == 0  # 0: it finished before the signal


@pytest.mark.parametrize("sig, code", [("SIGTERM", 143), ("SIGINT", 130)])
def test_signal_inside_an_import_waits_for_the_import(sig, code, tmp_path):
    """A signal that arrives while a module is being imported ends the run after the import, not inside it
    (inside a C extension's import it would surface as an ImportError with a traceback)."""
    (tmp_path / "slow_module.py").write_text(
        "import os, signal, time\n"
        f"os.kill(os.getpid(), signal.{sig})\n"
        "time.sleep(0.2)\n"
        "DONE = True\n")
    script = ("import sys, signal\n"
              "from driftlab.cli import _on_signal, Terminated\n"
              f"signal.signal(signal.{sig}, _on_signal)\n"
              "try:\n"
              "    import slow_module\n"
              "    import time; time.sleep(5)\n"
              "except KeyboardInterrupt as exc:\n"
              "    print('after import' if getattr(sys.modules.get('slow_module'), 'DONE', False) else 'inside import')\n"
              f"    sys.exit({code} if isinstance(exc, Terminated) else 130)\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=30, env=env)
    assert (p.returncode, p.stdout.strip()) == (code, "after import"), p.stderr


def test_the_version_is_the_package_metadata_version():
    """driftlab --version and pyproject.toml's [project] version are one number."""
    import tomllib

    from driftlab import __version__

    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    assert tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]["version"] == __version__


def test_a_run_without_a_config_is_saved_with_a_warning_and_animates(tmp_path, capsys):
    """A loop run from Python without config= has no config.toml: save_run says so, animate still draws it."""
    from driftlab.animate import animate
    from driftlab.sim import build_loop

    result = build_loop(load_config()).run(1.0, progress=False)
    save_run(tmp_path / "r", result, plots=False)
    line = one_line(capsys.readouterr().err, "warning", "no config.toml")
    assert "config=cfg" in line and not (tmp_path / "r" / "config.toml").exists()
    gif = animate(tmp_path / "r", progress=False)
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_an_import_that_hangs_is_interrupted_after_all(tmp_path):
    """The deferral inside an import is bounded: a module that takes 20 s to import is interrupted within seconds."""
    (tmp_path / "hung_module.py").write_text("import os, signal, time\nos.kill(os.getpid(), signal.SIGINT)\n"
                                             "time.sleep(20)\n")
    script = ("import sys, signal, time\n"
              "from driftlab.cli import _on_signal\n"
              "signal.signal(signal.SIGINT, _on_signal)\n"
              "t0 = time.monotonic()\n"
              "try:\n"
              "    import hung_module\n"
              "except KeyboardInterrupt:\n"
              "    print(round(time.monotonic() - t0))\n"
              "    sys.exit(130)\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=30, env=env)
    assert p.returncode == 130 and 1 <= int(p.stdout) <= 5, (p.stdout, p.stderr)


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_a_sigint_the_caller_ignores_stays_ignored(tmp_path):
    """driftlab started with SIGINT ignored (a background job of a script, trap '' INT) is not ended by SIGINT."""
    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.SIG_IGN); from driftlab.cli import main; "
            f"sys.exit(main(['run', 'circle30', '--duration', '3', '--no-plots', '--out', {str(tmp_path / 'o')!r}]))")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with reaped(p):  # ready: driftlab's main() has installed its handlers (SIGTERM caught), SIGINT left ignored
        wait_for(lambda: _catches(p.pid, signal.SIGTERM) or p.poll() is not None, 60, "driftlab's signal handlers")
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert (tmp_path / "o" / "metrics.json").is_file()


def test_only_this_outputs_stale_temps_are_removed(tmp_path, capsys):
    """Cleaning up after a killed driftlab touches the temporaries of the name being written, and no number
    that cannot be a pid (a backup's date) counts as a dead writer."""
    backup = tmp_path / ".emacs.d.old-20190101"
    backup.mkdir()
    (backup / "init.el").write_text("mine")
    huge = tmp_path / ".x.old-99999999999"
    huge.write_text("mine too")
    other_stale = tmp_path / f".other.old-{dead_pid()}"  # another name's leftover: not ours to judge
    other_stale.mkdir()
    rc, _, err = cli(capsys, ["run", "circle30", "--out", tmp_path / "run", *SHORT])
    assert rc == 0, err
    assert (backup / "init.el").read_text() == "mine" and huge.read_text() == "mine too" and other_stale.is_dir()
    stale = tmp_path / f".run.old-{dead_pid()}"
    stale.mkdir()
    too_big = tmp_path / ".run.old-20190101"
    too_big.mkdir()
    rc, _, err = cli(capsys, ["run", "circle30", "--out", tmp_path / "run", "--overwrite", *SHORT])
    assert rc == 0, err
    assert not stale.exists() and too_big.is_dir()
