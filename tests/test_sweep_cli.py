"""driftlab sweep, issue 21 rows 8, 9 and 18: a spread outside a key's range refused before the first run, a
sweep whose every run failed is not exit 0, --jobs bounded and the workers used reported, one sweep at a
time into one --out (an OS lock, released however its holder dies)."""

from __future__ import annotations

import json
import os
import signal

import pytest

from driftlab import sweep as sw
from cli_helpers import children, cli, one_line, reaped, read_rows, spawn, wait_for

QUICK = ["--duration", "0.2", "--jobs", "1"]


@pytest.mark.parametrize("spread, end, why", [("vehicle.mu=-1:0.6", "low end -1", "must be > 0"),
                                              ("mpc.Nc=1:40", "high end 40", "must not exceed mpc.Np = 30")])
def test_a_spread_end_outside_its_range_is_refused_before_any_run(tmp_path, capsys, monkeypatch, spread, end, why):
    ran = []
    monkeypatch.setattr(sw.run, "run_one", lambda task: ran.append(task) or {})
    out = tmp_path / "s"
    rc, stdout, err = cli(capsys, ["sweep", "circle30", "--samples", "4", "--seed", "1", "--spread", spread,
                                   *QUICK, "--out", out])
    assert rc == 2
    one_line(err, "--spread", spread.split("=")[0], end, why)  # the key and its end, in the library's words
    assert ran == [] and stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no result, no journal, no lock left


def test_a_spread_inside_its_range_runs(tmp_path, capsys):
    rc, _, err = cli(capsys, ["sweep", "circle30", "--samples", "2", "--seed", "1", "--spread", "vehicle.mu=0.01:0.6",
                              *QUICK, "--out", tmp_path / "s"])
    assert rc == 0, err


def test_a_sweep_whose_every_run_failed_is_not_exit_0(tmp_path, capsys):
    """plant.dt in [1, 2] ms is valid at both ends (50 and 25 steps a controller step), but no draw between
    divides mpc.T = 50 ms (the check across keys): every run is a row with status error."""
    out = tmp_path / "s"
    rc, _, err = cli(capsys, ["sweep", "circle30", "--samples", "3", "--seed", "1", "--spread", "plant.dt=0.001:0.002",
                              *QUICK, "--out", out])
    assert rc == 1, err
    assert "3 run(s) failed with status error" in err and "plant.dt" in err
    assert [r["status"] for r in read_rows(out / "sweep.csv")] == ["error"] * 3  # the rows are still written


def test_jobs_beyond_the_machine_is_refused_with_one_line(tmp_path, capsys):
    rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=1:1:1", "--duration", "0.2",
                              "--jobs", "100000", "--out", tmp_path / "s"])
    assert rc == 2
    one_line(err, "--jobs 100000", f"at most {sw.JOBS_PER_CPU * (os.cpu_count() or 1)}")
    assert not (tmp_path / "s").exists()


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_the_workers_actually_used_are_reported(tmp_path, capsys):
    out = tmp_path / "s"
    rc, stdout, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=1:1:1", "--duration", "0.2",
                                   "--jobs", "2", "--out", out])
    assert rc == 0, err
    assert "on 1 worker(s)" in stdout  # one run: one worker, not the two asked for
    assert json.loads((out / "sweep.json").read_text())["summary"]["timing"]["workers"] == 1
    assert sw.workers_used(100000, 3, None) == 3 and sw.workers_used(2, 0, None) == 0
    assert sw.workers_used(8, 3, "local") == 3 and sw.workers_used(8, 3, "tcp://h:8786") is None


def _lock_holder(path) -> int | None:
    try:
        text = path.read_text().strip()
    except FileNotFoundError:
        return None
    return int(text) if text.isdigit() else None


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_a_second_sweep_into_the_same_out_is_refused_and_a_killed_one_leaves_no_lock(tmp_path, capsys):
    out = tmp_path / "s"
    lock = sw.lock_path(out)
    # long enough to be killed while it runs: two 60 s runs on two spawned workers
    first = spawn("sweep", "circle30", "--vary", "vehicle.mu=0.8:1.0:2", "--duration", "60", "--jobs", "2",
                  "--out", out)
    workers: set[int] = set()
    with reaped(first):
        wait_for(lambda: _lock_holder(lock) == first.pid or first.poll() is not None, 120, "the first sweep's lock")
        assert first.poll() is None, first.communicate()
        rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=1:1:1", *QUICK, "--out", out])
        assert rc == 2
        one_line(err, "another sweep is running", str(out), f"process {first.pid}")
        # the workers are spawned: none of them holds the lock's descriptor
        workers = wait_for(lambda: children(first.pid) if len(children(first.pid)) >= 2 else None, 120,
                           "the first sweep's workers")
        os.kill(first.pid, signal.SIGKILL)
        first.wait(30)
    try:
        assert lock.exists()  # SIGKILL: no clean-up ran; the file is left, but the kernel dropped the lock
        rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=1:1:1", *QUICK, "--out", out,
                                  "--overwrite"])
        assert rc == 0, err
        assert not lock.exists()  # removed on release
        assert [r["status"] for r in read_rows(out / "sweep.csv")] == ["ok"]
    finally:
        for pid in workers:  # what the killed sweep may have left (issue 21 row 4 is another change's)
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def test_the_lock_is_released_when_the_sweep_is_refused_or_fails(tmp_path, capsys):
    out = tmp_path / "s"
    with sw.out_lock(out) as path:  # held here: the CLI in this process is refused too (flock per open file)
        rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=1:1:1", *QUICK, "--out", out])
        assert rc == 2 and "another sweep is running" in err
        assert _lock_holder(path) == os.getpid()
    assert not path.exists()
    rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=-1:1:2", *QUICK, "--out", out])
    assert rc == 2 and "grid point 0" in err
    assert not path.exists()
