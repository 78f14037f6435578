"""driftlab run's default result folder (issue 21 row 10)."""

from __future__ import annotations

import pytest

from driftlab.cli import build_parser
from driftlab.cli.common import load_from_args
from driftlab.cli.run import default_out
from driftlab.paths import build_path
from driftlab.sim import resolve_duration


def _out(argv: list[str]) -> str:
    args = build_parser().parse_args(["run", *argv])
    cfg = load_from_args(args)
    path = build_path(cfg.path)
    return default_out(path.name, resolve_duration(cfg, args.duration, path))


REQUESTS = (
    ["circle30"],
    ["circle30", "--set", "vehicle.mu=0.7"],
    ["circle30", "--compensation", "direct"],
    ["circle30", "--estimator", "kalman"],
    ["circle30", "--estimator", "kalman", "--estimator-profile", "belief"],
    ["circle30", "--controller", "sideslip-mpc"],
    ["circle30", "--controller", "sideslip-mpc", "--profile", "reversal"],
    ["circle30", "--set", "scenario.duration=10"],
)


def test_different_requests_never_share_the_default_folder():
    outs = [_out(r) for r in REQUESTS]
    assert len(set(outs)) == len(outs), outs
    assert all(o.startswith("runs/circle30-nominal-") for o in outs[:5])


@pytest.mark.parametrize("argv", REQUESTS[:3])
def test_the_same_request_finds_its_own_folder(argv):
    # the same resolved config, however it was spelled, names the same folder
    assert _out(argv) == _out(list(argv))
    assert _out(["circle30", "--set", "vehicle.mu=0.7"]) == _out(["circle30", "--set", "vehicle.mu=0.70"])
    assert _out(["circle30", "--duration", "10"]) == _out(["circle30", "--set", "scenario.duration=10"])


def test_two_runs_by_default_do_not_collide_and_the_folder_is_printed(tmp_path, monkeypatch, capsys):
    from driftlab.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["run", "circle30", "--duration", "0.3", "--no-plots"]) == 0
    first = capsys.readouterr()
    assert main(["run", "circle30", "--duration", "0.3", "--no-plots", "--set", "vehicle.mu=0.7"]) == 0
    second = capsys.readouterr()
    folders = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(folders) == 2
    for out, folder in zip((first, second), (_out(["circle30", "--duration", "0.3"]),
                                             _out(["circle30", "--duration", "0.3", "--set", "vehicle.mu=0.7"]))):
        assert f"-> {folder}" in out.out and f"writing to {folder}" in out.err
    # the same request again is refused by name (no silent overwrite)
    assert main(["run", "circle30", "--duration", "0.3", "--no-plots"]) == 2
    assert "--overwrite" in capsys.readouterr().err


def test_explain_writes_lists_on_one_line_and_stays_toml(capsys):
    import tomllib

    from driftlab.cli import main
    from driftlab.config import Config

    assert main(["config", "--explain"]) == 0
    text = capsys.readouterr().out
    q = next(line for line in text.splitlines() if line.startswith("Q = "))
    assert q.startswith("Q = [2900.0, 2000.0, 1000.0, 7500.0]  # ")
    assert tomllib.loads(text)["mpc"]["Q"] == list(Config().mpc.Q)


def test_paths_lists_presets_readably(capsys):
    from driftlab.cli import main
    from driftlab.paths import PRESETS

    assert main(["paths"]) == 0
    out = capsys.readouterr().out
    listing = out[out.index("presets"):].splitlines()[1:]
    assert [line.split()[0] for line in listing] == list(PRESETS)
    from pathlib import Path

    import driftlab

    assert "{" not in out[out.index("presets"):] and "driftlab/data/track.csv" in out
    assert str(Path(driftlab.__file__).resolve().parent) not in out  # no absolute paths
