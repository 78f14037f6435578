"""Bad input: exit 2 with one line on stderr naming the problem; runs the vehicle cannot hold: exit 3;
an interrupted run never damages a good result."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from driftlab.cli import main
from driftlab.results import read_timeseries

SHORT = ["--duration", "0.5", "--no-plots"]


def cli(capsys, argv):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def assert_one_line(err: str, *needles: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], lines[0]


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize("toml, needles", [
    ("[vehicle\nm = 1600\n", ("malformed TOML",)),
    ("x = [1,\n", ("malformed TOML",)),
    ("[engine]\npower = 1\n", ("unknown section", "engine")),
    ("[vehicle]\nmass = 1600\n", ("unknown key", "vehicle.mass")),
    ("[vehicle]\nm = \"heavy\"\n", ("vehicle.m", "number")),
    ("[mpc]\nNp = 2.5\n", ("mpc.Np", "integer")),
    ("[vehicle]\nm = 0\n", ("vehicle.m", ">= 0.05")),
    ("[vehicle]\nm = -5.0\n", ("vehicle.m",)),
    ("[vehicle]\nmu = 0.0\n", ("vehicle.mu", "> 0")),
    ("[mpc]\nNp = 5\nNc = 8\n", ("mpc.Nc", "mpc.Np")),
])
def test_bad_config_file(tmp_path, capsys, toml, needles):
    cfg = write(tmp_path, "c.toml", toml)
    out = tmp_path / "out"
    rc, _, err = cli(capsys, ["run", "circle30", "--config", cfg, "--out", out, *SHORT])
    assert rc == 2
    assert_one_line(err, *needles)
    assert not out.exists()


@pytest.mark.parametrize("sets, needles", [
    (["vehicle.m=0"], ("vehicle.m",)),
    (["vehicle.mu=-1"], ("vehicle.mu",)),
    (["mpc.Nc=40"], ("mpc.Nc", "mpc.Np")),
    (["vehicle.m=heavy"], ("vehicle.m", "number")),
    (["nosuch.key=1"], ("unknown section", "nosuch")),
    (["vehicle.mass=1"], ("unknown key", "vehicle.mass")),
    (["vehicle"], ("section.key=value",)),
    (["tire.B_f=11.52"], ("tire.B_f", "< 0")),  # issue 21 row 13: the docs' (ISO) sign is negative
    (["tire.B_r=3"], ("tire.B_r", "< 0")),
    (["plant.tire_scale_ky=1"], ("plant.tire_scale_ky", "double-track plant", "nominal plant")),  # issue 21 row 14
])
def test_bad_set(tmp_path, capsys, sets, needles):
    argv = ["run", "circle30", "--out", tmp_path / "out", *SHORT]
    for s in sets:
        argv += ["--set", s]
    rc, _, err = cli(capsys, argv)
    assert rc == 2
    assert_one_line(err, *needles)


@pytest.mark.parametrize("argv, needles", [
    (["run", "circle30", "--config", "/nonexistent/c.toml"], ("not found", "c.toml")),
    (["run", "figure9"], ("figure9",)),
    (["run", "circle30", "--plant", "hovercraft"], ("hovercraft",)),
    (["run", "circle30", "--duration", "-3"], ("--duration",)),
    (["run", "circle30", "--duration", "0"], ("--duration",)),
    (["run", "circle30", "--duration", "soon"], ("--duration",)),
    (["run", "circle30", "--compensation", "magic"], ("magic",)),
    (["frobnicate"], ("frobnicate",)),
    ([], ("command",)),
])
def test_bad_arguments(tmp_path, capsys, argv, needles):
    rc, _, err = cli(capsys, [*argv, "--out", tmp_path / "out"] if argv else argv)
    assert rc == 2
    assert_one_line(err, *needles)
    assert not (tmp_path / "out").exists()


def test_out_is_a_file(tmp_path, capsys):
    f = write(tmp_path, "FILE", "not a folder")
    rc, _, err = cli(capsys, ["run", "circle30", "--out", f, *SHORT])
    assert rc == 2
    assert_one_line(err, "--out", "not a folder")
    assert f.read_text() == "not a folder"


def test_out_under_a_file_cannot_be_written(tmp_path, capsys):
    # Tests run as root, which ignores permissions: a path under a regular file is unwritable for anyone.
    f = write(tmp_path, "FILE", "x")
    rc, _, err = cli(capsys, ["run", "circle30", "--out", f / "sub", *SHORT])
    assert rc == 2
    assert_one_line(err, "--out", "FILE")


def test_out_already_holds_a_run(tmp_path, capsys):
    out = tmp_path / "run"
    rc, _, err = cli(capsys, ["run", "circle30", "--out", out, *SHORT])
    assert rc == 0, err
    before = (out / "metrics.json").read_bytes()
    rc, _, err = cli(capsys, ["run", "circle30", "--out", out, *SHORT, "--set", "vehicle.mu=0.8"])
    assert rc == 2
    assert_one_line(err, "already holds a run", "--overwrite")
    assert (out / "metrics.json").read_bytes() == before
    rc, _, err = cli(capsys, ["run", "circle30", "--out", out, *SHORT, "--set", "vehicle.mu=0.8", "--overwrite"])
    assert rc == 0, err
    assert (out / "metrics.json").read_bytes() != before


def test_module_entry_point_one_line(tmp_path):
    """The same through ``python -m driftlab.cli``: exit 2, one line, no traceback."""
    bad = write(tmp_path, "c.toml", "[vehicle]\nm = -1\n")
    p = subprocess.run([sys.executable, "-m", "driftlab.cli", "run", "circle30", "--config", str(bad)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert_one_line(p.stderr, "vehicle.m")
    assert p.stdout == ""


# --------------------------------------------------------------------------- interrupted runs


@pytest.fixture
def good_run(tmp_path, capsys):
    out = tmp_path / "good"
    rc, _, err = cli(capsys, ["run", "circle30", "--out", out, "--duration", "0.5"])
    assert rc == 0, err
    snapshot = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "metrics.json" in snapshot and any(n.endswith(".png") for n in snapshot)
    return out, snapshot


def _assert_untouched(out: Path, snapshot: dict) -> None:
    assert {p.name: p.read_bytes() for p in out.iterdir()} == snapshot
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name], "a temporary folder was left behind"


@pytest.mark.parametrize("exc", [KeyboardInterrupt, RuntimeError])
def test_interrupted_while_plotting(good_run, capsys, monkeypatch, exc):
    out, snapshot = good_run
    calls = []

    def plot_then_fail(*a, **k):
        calls.append(1)
        raise exc("midway")

    monkeypatch.setattr("driftlab.plots.plot_run", plot_then_fail)
    argv = ["run", "circle30", "--out", out, "--duration", "0.5", "--overwrite", "--set", "vehicle.mu=0.7"]
    if exc is KeyboardInterrupt:
        rc, _, err = cli(capsys, argv)
        assert rc == 130
        assert_one_line(err, "interrupted")
    else:
        with pytest.raises(RuntimeError, match="midway"):
            main([str(a) for a in argv])
    assert calls, "the plotting step was not reached"
    _assert_untouched(out, snapshot)


@pytest.mark.parametrize("exc", [KeyboardInterrupt, RuntimeError])
def test_interrupted_while_simulating(good_run, capsys, monkeypatch, exc):
    out, snapshot = good_run

    def sim_fails(*a, **k):
        raise exc("midway")

    monkeypatch.setattr("driftlab.sim.simulate", sim_fails)
    argv = ["run", "circle30", "--out", out, "--duration", "0.5", "--overwrite"]
    if exc is KeyboardInterrupt:
        assert cli(capsys, argv)[0] == 130
    else:
        with pytest.raises(RuntimeError):
            main([str(a) for a in argv])
    _assert_untouched(out, snapshot)


def test_interrupted_between_files(good_run, capsys, monkeypatch):
    """timeseries.csv already written into the temporary folder, then the JSON step fails."""
    out, snapshot = good_run
    import driftlab.results as results

    def json_fails(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(results, "write_json", json_fails)
    rc, _, _ = cli(capsys, ["run", "circle30", "--out", out, "--duration", "0.5", "--overwrite", "--no-plots"])
    assert rc == 130
    _assert_untouched(out, snapshot)


# --------------------------------------------------------------------------- runs the vehicle cannot hold


@pytest.mark.parametrize("sets", [["limits.e_d_max=0.2"], ["vehicle.mu=0.3", "limits.e_d_max=0.5"]])
def test_not_held_exits_3_with_truncated_result(tmp_path, capsys, sets):
    out = tmp_path / "lost"
    duration, T = 3.0, 0.05
    argv = ["run", "circle30", "--out", out, "--duration", duration, "--no-plots"]
    for s in sets:
        argv += ["--set", s]
    rc, stdout, err = cli(capsys, argv)
    assert rc == 3, err
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "off_path"
    assert m["stopped_at"] is not None and 0 < m["stopped_at"] < duration
    assert "off_path" in stdout
    ts = read_timeseries(out / "timeseries.csv")
    n = len(ts["t"])
    assert 0 < n < round(duration / T)
    assert n == round(m["stopped_at"] / T)
    assert np.all(np.isfinite(ts["e_d"]))
    limit = float(sets[-1].split("=")[1])
    # the logged rows are all within the limit; the state that broke it is in metrics.json
    assert np.max(np.abs(ts["e_d_true"])) <= limit
    assert abs(m["stop_state"]["e_d_true"]) > limit


def test_compensation_reaches_the_sideslip_controller_or_is_refused(tmp_path, capsys):
    """--compensation sets sideslip-mpc's own key; an mpc.compensation it would ignore is one line, exit 2."""
    import json

    rc = main(["run", "circle30", "--controller", "sideslip-mpc", "--compensation", "none", "--duration", "0.3",
               "--no-plots", "--out", str(tmp_path / "a")])
    assert rc == 0
    assert json.loads((tmp_path / "a" / "metrics.json").read_text())["compensation"] == "none"
    capsys.readouterr()
    rc = main(["run", "circle30", "--controller", "sideslip-mpc", "--set", 'mpc.compensation="none"', "--duration",
               "0.3", "--no-plots", "--out", str(tmp_path / "b")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "controller.compensation" in err
    assert not (tmp_path / "b").exists()


# --------------------------------------------------------------------------- issue 21: the corpus grows


def _rows(header: str, rows) -> str:
    return header + "\n" + "".join(f"{x!r},{y!r}\n" for x, y in rows)


def _circle(radius: float, n: int):
    import math

    return [(radius * math.cos(2 * math.pi * i / n), radius * math.sin(2 * math.pi * i / n)) for i in range(n)]


BAD_FILES = {  # name: (text, needles of the one line)
    "huge.csv": (_rows("x,y", [(i * 1e300, i * 1e300) for i in range(50)]), ("row 2", "100 km box")),
    "wide.csv": (_rows("x,y", _circle(5e7, 50)), ("row 2", "100 km box")),
    "long.csv": (_rows("x,y", [((-1) ** i * 4e4, 4e4 * (i % 3)) for i in range(8)]), ("km of path", "200 km")),
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_waypoint_file_out_of_bounds(tmp_path, capsys, name):
    """Issue 21 rows 5-6: coordinates of 1e300 m (an overflow in the spline) or a 1e8 m span (a 36.5 GiB sampling
    of the curvature) are refused while the file is read, with one line naming the row."""
    text, needles = BAD_FILES[name]
    rc, _, err = cli(capsys, ["run", write(tmp_path, name, text), "--out", tmp_path / "out", *SHORT])
    assert rc == 2
    assert_one_line(err, name, *needles)


def test_waypoint_rows_are_bounded_while_reading(tmp_path, monkeypatch):
    """Issue 21 row 6: the row bound stops the reader at the first row too many (the 2-million-row file took 49 s
    and 3.9 GB), the line counted in the file."""
    from driftlab.errors import DriftlabInputError
    from driftlab.paths import waypoints

    monkeypatch.setattr(waypoints, "MAX_ROWS", 10)
    f = write(tmp_path, "many.csv", "# a comment\n" + _rows("x,y", _circle(50.0, 12)))
    with pytest.raises(DriftlabInputError, match=r"many.csv row 11 \(line 13\): more than 10 waypoints"):
        waypoints.read_waypoints(f)
    monkeypatch.setattr(waypoints, "MAX_ROWS", 12)
    assert len(waypoints.read_waypoints(f)[0]) == 12  # the bound itself is allowed


def test_a_folder_given_as_a_file_is_named_a_folder(tmp_path, capsys):
    """Issue 21 row 14: a folder where a CSV or a .tir belongs is a folder, not "not found"."""
    (tmp_path / "track.csv").mkdir()
    (tmp_path / "tyre.tir").mkdir()
    for argv in (["run", tmp_path / "track.csv"],
                 ["run", "circle30", "--plant", "double-track", "--set", f'plant.tir_file="{tmp_path / "tyre.tir"}"'],
                 ["fit-tire", tmp_path / "tyre.tir"]):
        rc, _, err = cli(capsys, [*argv, "--out", tmp_path / "out", *SHORT] if argv[0] == "run" else argv)
        assert rc == 2
        assert_one_line(err, "is a folder, not a file")
    from driftlab.errors import DriftlabInputError
    from driftlab.paths.waypoints import read_waypoints
    from driftlab.tires.tir import read_tir

    for read, f in ((read_waypoints, "track.csv"), (read_tir, "tyre.tir")):
        with pytest.raises(DriftlabInputError, match="is a folder, not a file"):
            read(tmp_path / f)


@pytest.mark.parametrize("argv, needles", [
    (["--fps", "100000"], ("--fps", "60")),  # issue 21 row 7: was still drawing after 300 s
    (["--fps", "nan"], ("--fps",)),
    (["--fps", "50", "--speedup", "0.001"], ("frames", "raise --speedup")),
    (["--speedup", "1e-320"], ("frames", "raise --speedup")),
])
def test_animate_frames_are_bounded(tmp_path, capsys, argv, needles):
    run = tmp_path / "run"
    assert cli(capsys, ["run", "circle30", "--duration", "1", "--no-plots", "--out", run])[0] == 0
    rc, _, err = cli(capsys, ["animate", run, "--out", tmp_path / "a.gif", *argv])
    assert rc == 2
    assert_one_line(err, *needles)
    assert not (tmp_path / "a.gif").exists()
