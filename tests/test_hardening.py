"""Issue 13: what a new user hits. Fake schedulers are socket servers on 127.0.0.1 started and stopped
here; signals go to subprocesses with bounded waits; a worker killed mid-sweep loses only its run."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import children, cli, dead_pid, one_line, reaped, read_rows, spawn, wait_for

from driftlab import sweep as sw
from driftlab.config import load_config
from driftlab.errors import DriftlabInputError
from driftlab.results import read_timeseries, save_run
from driftlab.sim import simulate

SHORT = ["--duration", "0.5", "--no-plots"]
_real_run_one = sw.run_one


# --------------------------------------------------------------------------- rows 1, 2: --dask at a non-scheduler


@contextlib.contextmanager
def fake_server(reply: bytes | None):
    """A TCP server on 127.0.0.1 that accepts, then sends ``reply`` and holds the line; None: says
    nothing; b"": hangs up at once."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    srv.settimeout(0.2)
    stop, conns = threading.Event(), []

    def serve():
        while not stop.is_set():
            try:
                conn, _ = srv.accept()
            except OSError:
                continue
            conns.append(conn)
            with contextlib.suppress(OSError):
                if reply == b"":
                    conn.close()
                elif reply is not None:
                    conn.sendall(reply)

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    try:
        yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    finally:
        stop.set()
        th.join(5)
        for c in conns:
            c.close()
        srv.close()


@pytest.mark.parametrize("reply, needle", [
    (None, "no Dask handshake"),  # silent: an HTTP server waiting for a request does the same
    (b"\xff" * 64, "not Dask's protocol"),  # distributed would try to allocate 2**64 bytes
    (b"HTTP/1.0 400 Bad request\r\n\r\n", "not Dask's protocol"),
    (b"", "closed the connection"),
], ids=["silent", "garbage", "http", "hangs-up"])
@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_dask_address_of_something_else_is_one_line(tmp_path, reply, needle):
    pytest.importorskip("distributed")
    with fake_server(reply) as address:
        t0 = time.monotonic()
        p = spawn("sweep", "circle30", "--vary", "vehicle.mu=1:1:1", "--duration", "0.2", "--out", tmp_path / "s",
                  "--dask", address)
        _, err = p.communicate(timeout=40)
        elapsed = time.monotonic() - t0
    assert p.returncode == 2, err
    one_line(err, "--dask", needle)
    assert elapsed < 20  # a bound, not a benchmark: it used to hang until killed
    assert not (tmp_path / "s").exists()


def test_dask_nothing_listening_is_one_line(tmp_path, capsys):
    pytest.importorskip("distributed")
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=1:1:1", "--duration", "0.2",
                              "--out", tmp_path / "s", "--dask", f"tcp://127.0.0.1:{port}"])
    assert rc == 2
    one_line(err, "cannot connect")


# --------------------------------------------------------------------------- row 3: SIGTERM to a sweep


SLOW_TASK = """import os, pathlib, time
def run_one(task):
    pathlib.Path(os.environ["DRIFTLAB_TEST_READY"], str(os.getpid())).write_text(str(task["run"]))
    time.sleep(600)  # a run that outlives any test: only the end of its worker stops it
"""


def spawn_busy_sweep(tmp_path, executor, jobs: int = 2) -> tuple[subprocess.Popen, Path]:
    """A sweep whose runs each write a file (its worker's pid) in ``ready/`` and then never finish: the readiness
    signal of a sweep mid-run, whatever the machine's load (a fixed sleep is not one)."""
    (tmp_path / "slow_task.py").write_text(SLOW_TASK)
    ready = tmp_path / "ready"
    ready.mkdir()
    argv = ["sweep", "circle30", "--samples", "60", "--seed", "1", "--jobs", str(jobs), "--out", str(tmp_path / "s"),
            *executor]
    script = ("import sys, slow_task\nimport driftlab.sweep.run as swr\nswr.run_one = slow_task.run_one\n"
              f"from driftlab.cli import main\nsys.exit(main({argv!r}))\n")
    env = {**os.environ, "DRIFTLAB_TEST_READY": str(ready),
           "PYTHONPATH": os.pathsep.join([str(tmp_path), *(p for p in sys.path if p)])}
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=env, cwd=tmp_path)
    return p, ready


def wait_busy(p: subprocess.Popen, ready: Path, jobs: int = 2) -> set[int]:
    """The sweep's live descendants once ``jobs`` workers are inside a run (workers, resource tracker, nannies)."""
    wait_for(lambda: len(list(ready.iterdir())) >= jobs or p.poll() is not None, 120, f"{jobs} workers in a run")
    assert p.poll() is None, p.communicate()
    busy = {int(f.name) for f in ready.iterdir()}
    tree = children(p.pid)
    assert busy <= tree, (busy, tree)
    return tree


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
@pytest.mark.parametrize("executor", [[], ["--dask", "local"]], ids=["pool", "dask-local"])
def test_sigterm_ends_the_sweep_and_its_workers(tmp_path, executor):
    if executor:
        pytest.importorskip("distributed")
    p, ready = spawn_busy_sweep(tmp_path, executor)
    with reaped(p):
        workers = wait_busy(p, ready)
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=30)
    assert p.returncode == 143, err
    one_line(err, "terminated", "no partial result")
    wait_for(lambda: not any(_alive(w) for w in workers), 15, f"workers {sorted(workers)} to end")
    # no run finished: nothing on disk but the journal's header, if any (for --resume)
    journal = tmp_path / ".s.sweep-journal.jsonl"
    assert not (tmp_path / "s").exists()
    if journal.exists():
        lines = journal.read_text().splitlines()
        assert json.loads(lines[0])["format"] == "driftlab sweep journal" and len(lines) == 1


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
@pytest.mark.parametrize("executor", [[], ["--dask", "local"]], ids=["pool", "dask-local"])
def test_sigkill_of_a_sweep_ends_its_workers(tmp_path, executor):
    """Issue 21 row 4: SIGKILL runs no handler of the parent; its workers (mid-run, each one sleeping in its task) and
    the resource tracker must end with it all the same, not live on under PID 1."""
    if executor:
        pytest.importorskip("distributed")
    p, ready = spawn_busy_sweep(tmp_path, executor)
    tree: set[int] = set()
    try:
        with reaped(p):
            tree = wait_busy(p, ready)
            p.kill()
            p.wait(timeout=30)
        wait_for(lambda: not any(_alive(w) for w in tree), 15, f"the sweep's processes {sorted(tree)} to end")
    finally:  # a failure leaves no sleeping orphan behind
        for pid in tree:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
    assert p.returncode == -signal.SIGKILL


def _alive(pid: int) -> bool:
    """The process runs (a zombie has ended)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


# --------------------------------------------------------------------------- fault injection: a worker killed mid-run


def _killed_at_run_1(task: dict) -> dict:
    """A sweep worker that is killed while it runs run 1 (module level: the workers import it)."""
    if task["run"] == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return _real_run_one(task)


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
@pytest.mark.parametrize("executor", [[], ["--dask", "local"]], ids=["pool", "dask-local"])
def test_killed_worker_loses_only_its_run(tmp_path, capsys, monkeypatch, executor):
    if executor:
        pytest.importorskip("distributed")
    monkeypatch.setattr(sw.run, "run_one", _killed_at_run_1)  # the name sweep() maps
    out = tmp_path / "s"
    rc, stdout, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=0.6:0.9:4", "--duration", "1",
                                   "--jobs", "2", "--out", out, *executor])
    assert rc == 3, err
    assert "lost" in err and "run 1" in err
    rows = read_rows(out / "sweep.csv")
    assert [r["run"] for r in rows] == ["0", "1", "2", "3"]
    assert rows[1]["status"] == "lost" and "WorkerLost" in rows[1]["error"] and float(rows[1]["vehicle.mu"]) == pytest.approx(0.7)
    if not executor:
        assert "SIGKILL" in rows[1]["error"]
    assert all(r["status"] == "ok" and r["max_abs_lateral_error"] for r in rows if r["run"] != "1")
    summary = json.loads((out / "sweep.json").read_text())["summary"]
    assert summary["status_counts"] == {"lost": 1, "ok": 3}


# --------------------------------------------------------------------------- rows 4, 5: leftovers of a killed save


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_killed_while_saving_leaves_a_temp_that_the_next_run_removes(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli(capsys, ["run", "circle30", "--out", out, "--duration", "0.5"])[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    p = spawn("run", "circle30", "--out", out, "--overwrite", "--duration", "5")
    with reaped(p):
        temp = wait_for(lambda: [d for d in tmp_path.iterdir() if d.name.startswith(f".run.{p.pid}-")], 60,
                        "the temporary folder")
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=30)
    assert {q.name: q.read_bytes() for q in out.iterdir()} == before  # the good run intact
    assert temp[0].exists()  # SIGKILL: nobody could clean up
    user_hidden = tmp_path / ".notes"
    user_hidden.mkdir()
    live = tmp_path / f".run.{os.getpid()}-inuse.tmp"  # a live writer's: kept
    live.mkdir()
    stale_old = tmp_path / f".run.old-{dead_pid()}"
    stale_old.mkdir()
    rc, _, err = cli(capsys, ["run", "circle30", "--out", out, "--overwrite", *SHORT])
    assert rc == 0, err
    assert sorted(q.name for q in tmp_path.iterdir()) == sorted([".notes", live.name, "run"])


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_sigterm_while_saving_leaves_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli(capsys, ["run", "circle30", "--out", out, "--duration", "0.5"])[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    p = spawn("run", "circle30", "--out", out, "--overwrite", "--duration", "5")
    with reaped(p):
        wait_for(lambda: [d for d in tmp_path.iterdir() if d.name.startswith(f".run.{p.pid}-")], 60,
                 "the temporary folder")
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=30)
    assert p.returncode == 143, err
    one_line(err, "terminated")
    assert {q.name: q.read_bytes() for q in out.iterdir()} == before
    assert [q.name for q in tmp_path.iterdir()] == ["run"]


def test_old_folder_that_cannot_be_removed_is_named(tmp_path, capsys, monkeypatch):
    import driftlab.results as results

    out = tmp_path / "run"
    assert cli(capsys, ["run", "circle30", "--out", out, *SHORT])[0] == 0
    real = results.shutil.rmtree
    monkeypatch.setattr(results.shutil, "rmtree",
                        lambda p, **kw: None if ".old-" in Path(p).name else real(p, **kw))
    rc, _, err = cli(capsys, ["run", "circle30", "--out", out, "--overwrite", *SHORT])
    assert rc == 0
    old = tmp_path / f".run.old-{os.getpid()}"
    line = one_line(err, "warning", "could not be removed")
    assert str(old) in line and old.is_dir()


# --------------------------------------------------------------------------- row 6: save_run keeps the folder rules


def test_save_run_refuses_a_folder_of_user_files(tmp_path):
    result = simulate(load_config(), 0.3, progress=False)
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "thesis.tex").write_text("precious")
    with pytest.raises(DriftlabInputError, match="other files"):
        save_run(folder, result, plots=False)
    save_run(tmp_path / "run", result, plots=False)
    (tmp_path / "run" / "thesis.tex").write_text("precious")
    with pytest.raises(DriftlabInputError, match="did not write"):
        save_run(tmp_path / "run", result, plots=False, overwrite=True)
    with pytest.raises(DriftlabInputError, match="--overwrite"):
        save_run(tmp_path / "run", result, plots=False)
    assert (folder / "thesis.tex").read_text() == (tmp_path / "run" / "thesis.tex").read_text() == "precious"


# --------------------------------------------------------------------------- rows 8, 13: runs that stop


def test_stop_at_t0_summary_and_animate(tmp_path, capsys):
    out = tmp_path / "stalled"
    rc, stdout, err = cli(capsys, ["run", "circle30", "--out", out, "--set", "limits.v_min=20", *SHORT])
    assert rc == 3, err
    assert "status stalled at t = 0.00 s" in stdout and "limits.v_min" in stdout
    assert "steady" not in stdout and "max|e_d|" not in stdout
    assert len(read_timeseries(out / "timeseries.csv")["t"]) == 0
    rc, _, err = cli(capsys, ["animate", out])
    assert rc == 2
    one_line(err, "has no rows", "t = 0")


def test_failed_run_summary_names_the_limit(tmp_path, capsys):
    rc, stdout, _ = cli(capsys, ["run", "circle30", "--out", tmp_path / "r", "--duration", "3", "--no-plots",
                                 "--set", "limits.e_d_max=0.2"])
    assert rc == 3
    m = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert f"status off_path at t = {m['stopped_at']:.2f} s" in stdout
    assert "> limits.e_d_max 0.2 m" in stdout and "steady" not in stdout


# --------------------------------------------------------------------------- row 9: stop_state columns, rows in JSON


def test_sweep_stop_state_columns_and_json_rows(tmp_path, capsys):
    out = tmp_path / "s"
    rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "limits.e_d_max=0.2:5:2", "--duration", "3",
                              "--jobs", "1", "--out", out])
    assert rc == 0, err
    rows = read_rows(out / "sweep.csv")
    stop_cols = [f"stop_{k}" for k in ("x", "y", "psi", "beta", "omega", "v", "e_d_true")]
    assert all(c in rows[0] for c in stop_cols) and "stop_state" not in rows[0]
    assert rows[0]["status"] == "off_path" and abs(float(rows[0]["stop_e_d_true"])) > 0.2
    assert all(np.isfinite(float(rows[0][c])) for c in stop_cols)
    assert rows[1]["status"] == "ok" and all(rows[1][c] == "" for c in stop_cols)
    doc = json.loads((out / "sweep.json").read_text())
    assert [r["run"] for r in doc["rows"]] == [0, 1]
    assert doc["rows"][0]["stop_e_d_true"] == float(rows[0]["stop_e_d_true"])
    assert doc["rows"][1]["max_abs_lateral_error"] == float(rows[1]["max_abs_lateral_error"])


# --------------------------------------------------------------------------- row 10: a sweep too big for the machine


def test_huge_sweep_needs_yes(tmp_path, capsys):
    out = tmp_path / "big"
    rc, _, err = cli(capsys, ["sweep", "circle30", "--samples", "1000000", "--seed", "1", "--out", out])
    assert rc == 2
    one_line(err, "1000000 runs", "MB of memory", "--yes")
    assert not out.exists()


def test_estimate_scales_with_runs_and_workers():
    from driftlab.config import config_to_dict

    base = config_to_dict(load_config(None, ["scenario.duration=1.0"]))
    est = sw.estimate(base, {"vehicle.mu": 0.9}, 10, 2)
    assert est["runs"] == 10 and est["run_s"] > 0
    assert est["wall_s"] == pytest.approx(est["start_s"] + 5 * est["run_s"])  # 10 runs 2 at a time, after start-up
    assert est["busy_workers"] == 2 and est["start_s"] >= 0
    assert est["memory_bytes"] == 10 * sw.BYTES_PER_RUN
