"""driftlab sweep --resume: the journal of finished runs beside --out, and a resumed sweep's output.

Interruptions are simulated deterministically: a run (or the journal, in the parent) raises
KeyboardInterrupt at a given point, as Ctrl-C does through the CLI's signal handler. Nothing is timed.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from driftlab import sweep as sw
from driftlab.cli import main
from cli_helpers import cli, one_line  # its one_line allows the cold kernel cache's notice line

GRID = ["sweep", "circle30", "--vary", "vehicle.mu=0.7:1.0:4", "--duration", "0.5", "--jobs", "1"]
MC = ["sweep", "circle30", "--samples", "4", "--seed", "3", "--duration", "0.5",
      "--set", "measurement.noise_position=0.02", "--set", "measurement.noise_psi=0.11459155902616465"]


def journal_of(out: Path) -> Path:
    return out.with_name(f".{out.name}.sweep-journal.jsonl")


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, bytes]:
    """sweep.csv of the uninterrupted sweeps, serially in this process."""
    base = tmp_path_factory.mktemp("reference")
    out = {}
    for name, argv in (("grid", GRID), ("mc", [*MC, "--jobs", "1"])):
        assert main([*argv, "--out", str(base / name)]) == 0
        out[name] = (base / name / "sweep.csv").read_bytes()
    return out


def counting(monkeypatch, stop_at: int | None = None) -> list[int]:
    """Make sw.run_one record the runs it is given (in this process: --jobs 1), and raise KeyboardInterrupt
    at run ``stop_at``."""
    ran: list[int] = []
    real = sw.run_one

    def run_one(task):
        if task["run"] == stop_at:
            raise KeyboardInterrupt
        ran.append(task["run"])
        return real(task)

    monkeypatch.setattr(sw.run, "run_one", run_one)  # the name sweep() maps
    return ran


def interrupt_grid(capsys, monkeypatch, out: Path, k: int) -> None:
    """The grid sweep into ``out``, interrupted when it starts run ``k``."""
    with monkeypatch.context() as m:
        counting(m, stop_at=k)
        rc, _, err = cli(capsys, [*GRID, "--out", out])
    assert rc == 130
    one_line(err, "interrupted", f"{k} of 4 runs finished", str(journal_of(out)), "--resume")
    assert not out.exists()  # nothing in --out until the sweep is written
    header, done, _ = sw.Journal.read(journal_of(out))
    assert header["runs"] == 4 and sorted(done) == list(range(k))


def test_interrupted_then_resumed_is_the_uninterrupted_sweep(tmp_path, capsys, monkeypatch, reference):
    out = tmp_path / "s"
    interrupt_grid(capsys, monkeypatch, out, 2)
    ran = counting(monkeypatch)
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--resume"])
    assert rc == 0, err
    one_line(err, "resuming", "2 of 4 runs finished before")
    assert ran == [2, 3]  # only the runs the journal did not hold
    assert (out / "sweep.csv").read_bytes() == reference["grid"]
    assert not journal_of(out).exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["summary"]["timing"]["runs_from_journal"] == 2
    assert [r["run"] for r in doc["rows"]] == [0, 1, 2, 3]


@pytest.mark.slow  # a process pool of full runs, twice: make check
def test_pool_interrupted_after_k_journal_rows_resumes_identically(tmp_path, capsys, monkeypatch, reference):
    """Monte Carlo with noise on a process pool, interrupted in the parent once the journal holds 2 rows."""
    out = tmp_path / "mc"
    real_add = sw.Journal.add

    def add(self, row):
        if len(self.done) == 2:
            raise KeyboardInterrupt
        real_add(self, row)

    with monkeypatch.context() as m:
        m.setattr(sw.Journal, "add", add)
        rc, _, err = cli(capsys, [*MC, "--jobs", "2", "--out", out])
    assert rc == 130
    one_line(err, "interrupted", "2 of 4 runs finished", "--resume")
    assert len(sw.Journal.read(journal_of(out))[1]) == 2
    rc, _, err = cli(capsys, [*MC, "--jobs", "2", "--out", out, "--resume"])
    assert rc == 0, err
    assert (out / "sweep.csv").read_bytes() == reference["mc"]
    assert not journal_of(out).exists()


def test_truncated_last_line_is_ignored_and_cut_before_the_next_row(tmp_path, capsys, monkeypatch, reference):
    out = tmp_path / "s"
    interrupt_grid(capsys, monkeypatch, out, 2)
    journal = journal_of(out)
    data = journal.read_bytes()
    journal.write_bytes(data[:-40])  # killed while writing run 1's row: no newline at its end
    header, done, size = sw.Journal.read(journal)
    assert sorted(done) == [0] and size == len(data[:-40].rsplit(b"\n", 1)[0]) + 1

    # resumed, and interrupted again after one more row: the cut line is gone, every line is whole
    with monkeypatch.context() as m:
        ran = counting(m, stop_at=2)
        rc, _, err = cli(capsys, [*GRID, "--out", out, "--resume"])
    assert rc == 130 and ran == [1]
    assert "2 of 4 runs finished" in err.strip().splitlines()[-1]  # after the line saying it resumes
    lines = journal.read_bytes().split(b"\n")
    assert lines[-1] == b"" and [json.loads(x).get("run") for x in lines[1:-1]] == [0, 1]

    ran = counting(monkeypatch)
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--resume"])
    assert rc == 0 and ran == [2, 3], err
    assert (out / "sweep.csv").read_bytes() == reference["grid"]


def test_a_broken_line_inside_the_journal_is_refused(tmp_path, capsys, monkeypatch):
    out = tmp_path / "s"
    interrupt_grid(capsys, monkeypatch, out, 2)
    lines = journal_of(out).read_bytes().split(b"\n")
    journal_of(out).write_bytes(b"\n".join([lines[0], lines[1][:30], *lines[2:]]))
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--resume"])
    assert rc == 2
    one_line(err, "line 2 is not a row", "--overwrite")
    ran = counting(monkeypatch)
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--overwrite"])  # as it says: the sweep starts afresh
    assert rc == 0 and ran == [0, 1, 2, 3], err
    assert not journal_of(out).exists()


@pytest.mark.parametrize("change, needle", [
    (["--vary", "vehicle.mu=0.7:1.0:5"], "vary.vehicle.mu is [0.7, 0.8, 0.9, 1.0] in the journal"),
    (["--set", "vehicle.m=1700"], "base_config.vehicle.m is 1600.0 in the journal, 1700.0 now"),
    (["--matched"], "matched is false in the journal, true now"),
    (["--duration", "0.6"], "duration is 0.5 in the journal, 0.6 now"),
], ids=["vary", "base-config", "matched", "duration"])
def test_another_sweep_definition_is_refused(tmp_path, capsys, monkeypatch, change, needle):
    out = tmp_path / "s"
    interrupt_grid(capsys, monkeypatch, out, 1)
    before = journal_of(out).read_bytes()
    argv = [*GRID, *change, "--out", out, "--resume"]
    if change[0] == "--vary":
        argv = [a for a in argv if a != "vehicle.mu=0.7:1.0:4"]
        argv.remove("--vary")  # the grid's own axis goes: only the changed one is left
    rc, _, err = cli(capsys, argv)
    assert rc == 2
    one_line(err, "--resume", "another sweep", needle, "--overwrite")
    assert journal_of(out).read_bytes() == before and not out.exists()


def test_a_journal_without_resume_is_refused_and_overwrite_starts_afresh(tmp_path, capsys, monkeypatch, reference):
    out = tmp_path / "s"
    interrupt_grid(capsys, monkeypatch, out, 2)
    before = journal_of(out).read_bytes()
    rc, _, err = cli(capsys, [*GRID, "--out", out])
    assert rc == 2
    one_line(err, "unfinished sweep", "2 of 4 runs finished", "--resume", "--overwrite")
    assert journal_of(out).read_bytes() == before

    ran = counting(monkeypatch)
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--overwrite"])
    assert rc == 0 and ran == [0, 1, 2, 3], err
    assert (out / "sweep.csv").read_bytes() == reference["grid"]
    assert not journal_of(out).exists()


def test_a_journal_is_checked_before_a_finished_sweep_in_out(tmp_path, capsys, monkeypatch):
    """--out holds a finished sweep and the journal of an interrupted --overwrite: the journal is named first,
    so that --overwrite is not passed for the sweep and discards the journal unasked."""
    out = tmp_path / "s"
    assert cli(capsys, [*GRID, "--out", out])[0] == 0
    with monkeypatch.context() as m:
        counting(m, stop_at=1)
        assert cli(capsys, [*GRID, "--out", out, "--overwrite"])[0] == 130
    rc, _, err = cli(capsys, [*GRID, "--out", out])
    assert rc == 2
    one_line(err, "unfinished sweep", "1 of 4")
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--resume"])  # the sweep in --out still needs --overwrite
    assert rc == 2
    one_line(err, "already holds a sweep", "--overwrite")
    ran = counting(monkeypatch)
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--resume", "--overwrite"])
    assert rc == 0 and ran == [1, 2, 3], err


def test_resume_without_a_journal_runs_the_whole_sweep(tmp_path, capsys, monkeypatch, reference):
    out = tmp_path / "s"
    ran = counting(monkeypatch)
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--resume"])
    assert rc == 0 and ran == [0, 1, 2, 3], err
    one_line(err, "--resume", "no unfinished sweep", "running all 4 runs")
    assert (out / "sweep.csv").read_bytes() == reference["grid"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]


def test_a_file_that_is_not_a_journal_is_never_removed(tmp_path, capsys):
    out = tmp_path / "s"
    journal_of(out).write_text("my notes\n")
    for extra in ([], ["--overwrite"], ["--resume"]):
        rc, _, err = cli(capsys, [*GRID, "--out", out, *extra])
        assert rc == 2
        one_line(err, "is not a driftlab sweep journal")
    assert journal_of(out).read_text() == "my notes\n"


def test_journal_rows_round_trip_exactly(tmp_path):
    """NaN, inf, numpy scalars, bools and None come back as the row had them (the CSV cells are the same)."""
    import numpy as np

    row = {"run": 0, "a": float("nan"), "b": float("inf"), "c": np.float64(0.1), "d": np.int64(3),
           "e": np.bool_(True), "f": None, "g": [1.5, 2], "status": "ok", "error": ""}
    journal = sw.Journal(tmp_path / ".s.sweep-journal.jsonl", {"mode": "grid"}, 1)
    journal.add(row)
    journal.add({"run": 1, "status": "lost", "error": "WorkerLost"})  # a lost run is run again on resume
    journal.close()
    _, done, _ = sw.Journal.read(journal.path)
    assert list(done) == [0]
    cols = list(row)
    assert sw.rows_to_csv([done[0]], cols) == sw.rows_to_csv([row], cols)


def test_a_journal_that_cannot_be_written_is_given_up_and_the_sweep_goes_on(capsys, monkeypatch, tmp_path, reference):
    """A full disk under the journal (OSError from its write, from the second row on): one warning, the sweep
    finishes with the same CSV, and no journal is left behind."""
    real, calls = sw.Journal._append, []

    def append(self, row):
        calls.append(row["run"])
        if len(calls) >= 2:
            raise OSError(28, "No space left on device")
        real(self, row)

    monkeypatch.setattr(sw.Journal, "_append", append)
    out = tmp_path / "s"
    rc, _, err = cli(capsys, [*GRID, "--out", out])
    assert rc == 0 and "cannot be written" in err and err.count("warning") == 1
    assert (out / "sweep.csv").read_bytes() == reference["grid"]
    assert not journal_of(out).exists() and calls == [0, 1]
