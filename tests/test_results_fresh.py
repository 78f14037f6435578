"""The tracked results are what the code gives today (benchmarks/results_fresh.py): re-run and compared."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from script_modules import load_script


def _fresh():
    return load_script(Path("benchmarks/results_fresh.py"))


def test_differences_finds_a_changed_result_and_skips_the_circumstances():
    rf = _fresh()
    tracked = {"runs": [{"status": "off_path", "stopped_at": 26.35, "wall_s": 3.0}], "machine": "a", "n": 4}
    assert rf.differences(tracked, json.loads(json.dumps(tracked))) == []
    # the run's own circumstances (a wall time, the host) are not its result
    assert rf.differences(tracked, {**tracked, "machine": "b", "runs": [{**tracked["runs"][0], "wall_s": 9.0}]}) == []
    # what the M.1 rule changed in rwd_sideslip.json: a stop time; and a float within RTOL is the same number
    moved = {**tracked, "runs": [{**tracked["runs"][0], "stopped_at": 10.3}]}
    assert rf.differences(tracked, moved) == ["runs.0.stopped_at.: 26.35, now 10.3"]
    assert rf.differences({"x": 1.0}, {"x": 1.0 + 0.1 * rf.RTOL}) == []
    assert rf.differences({"x": 1.0}, {"x": 1.0 + 10 * rf.RTOL}) != []
    # a row more or less, a key gone, a status changed
    assert rf.differences({"r": [1, 2]}, {"r": [1]}) == ["r.: 2 entries, now 1"]
    assert rf.differences({"a": 1, "b": 2}, {"a": 1}) == ["b: only in one"]
    assert rf.differences({"s": "ok"}, {"s": "spun_out"}) == ["s.: 'ok', now 'spun_out'"]
    assert rf.differences({"v": float("nan")}, {"v": float("nan")}) == []


def test_every_fresh_result_is_tracked_and_has_a_command():
    rf = _fresh()
    for name in rf.FRESH:
        assert (rf.RESULTS / f"{name}.json").is_file(), name
        argv = rf.command(name, Path("/tmp/x.json"))
        assert (rf.HERE / Path(argv[1]).name).is_file(), argv
        assert argv[-2:] == ["--out", "/tmp/x.json"], argv


@pytest.mark.slow  # re-runs five result scripts, about a minute on two cores: make check
@pytest.mark.parametrize("name", sorted(_fresh().FRESH))
def test_the_tracked_result_is_current(name):
    diffs = _fresh().stale(name)
    assert not diffs, f"benchmarks/results/{name}.json is stale (python benchmarks/results_fresh.py --only {name}): {diffs[:5]}"
