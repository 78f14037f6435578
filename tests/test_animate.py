"""driftlab animate on a 3 s run: a GIF with the expected number of frames; clear errors."""

from __future__ import annotations

import pytest

from driftlab.animate import animate, frame_count
from driftlab.cli import main
from driftlab.config import load_config
from driftlab.errors import DriftlabInputError
from driftlab.results import save_run
from driftlab.sim import simulate


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("anim") / "run"
    save_run(out, simulate(load_config(), 3.0, progress=False), plots=False)
    return out


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_gif_has_expected_frames(run_dir, tmp_path):
    from PIL import Image

    gif = tmp_path / "a.gif"
    assert animate(run_dir, gif, fps=10, speedup=1.0) == gif
    expected = frame_count(0.0, 2.95, 10, 1.0)  # rows at 0, 0.05, ..., 2.95 s
    assert expected == 30
    with Image.open(gif) as im:
        assert im.format == "GIF"
        assert im.n_frames == expected
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp file left


def test_cli_default_out_and_speedup(run_dir, capsys):
    from PIL import Image

    assert main(["animate", str(run_dir), "--fps", "5", "--speedup", "2"]) == 0
    with Image.open(run_dir / "animation.gif") as im:
        assert im.n_frames == frame_count(0.0, 2.95, 5, 2.0) == 8


def test_bad_run_dir_exits_2(tmp_path, capsys):
    assert main(["animate", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["animate", str(tmp_path / "empty")]) == 2
    assert "not a run folder" in capsys.readouterr().err


def test_bad_options(run_dir, tmp_path):
    with pytest.raises(DriftlabInputError):
        animate(run_dir, tmp_path / "a.png")
    with pytest.raises(DriftlabInputError):
        animate(run_dir, tmp_path / "a.gif", fps=0)
