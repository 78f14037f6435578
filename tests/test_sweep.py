"""driftlab sweep: grid and Monte Carlo, process pool and Dask, failed runs as rows, atomic output."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from driftlab import sweep as sw
from driftlab.cli import main
from driftlab.config import config_to_dict, load_config
from driftlab.sim import simulate

GRID = ["sweep", "circle30", "--plant", "nominal", "--vary", "vehicle.mu=0.6:1.0:2", "--vary", "mpc.k1=0.1:0.2:2",
        "--duration", "3", "--jobs", "2"]
NOISE = ["--set", "measurement.noise_position=0.02", "--set", "measurement.noise_psi=0.11459155902616465",
         "--set", "measurement.noise_beta=0.2864788975654116", "--set", "measurement.noise_omega=0.005",
         "--set", "measurement.noise_v=0.02"]
MC = ["sweep", "circle30", "--samples", "3", "--seed", "7", "--duration", "3", "--jobs", "2", *NOISE]


def cli(capsys, argv):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def read_csv(path: Path) -> tuple[list[str], list[dict]]:
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames), list(reader)


def metric_names() -> list[str]:
    """Every scalar metric simulate() reports, minus the wall-clock ones (kept out of the rows), status last;
    stop_state as one column per state variable, where it was; the per-lap and per-section lists left out."""
    m = simulate(load_config(None, []), 0.5, progress=False).metrics
    names = [k for k in m if k not in sw.TIMING_KEYS and k != "status"
             and (k == "stop_state" or not isinstance(m[k], (list, dict)))]
    i = names.index("stop_state")
    return [*names[:i], *names[i + 1:], *(f"stop_{k}" for k in sw.STOP_STATE_KEYS)]


@pytest.mark.slow  # a process pool of full runs: make check
def test_grid_through_process_pool(tmp_path, capsys):
    out = tmp_path / "grid"
    rc, stdout, err = cli(capsys, [*GRID, "--out", out])
    assert rc == 0, err
    assert "4 runs" in stdout
    assert {p.name for p in out.iterdir()} == {"sweep.csv", "sweep.json", "sweep.png"}
    cols, rows = read_csv(out / "sweep.csv")
    assert cols == ["run", "vehicle.mu", "mpc.k1", *metric_names(), "status", "error"]
    assert [int(r["run"]) for r in rows] == [0, 1, 2, 3]
    assert [(float(r["vehicle.mu"]), float(r["mpc.k1"])) for r in rows] == [(0.6, 0.1), (0.6, 0.2), (1.0, 0.1), (1.0, 0.2)]
    assert all(r["status"] == "ok" and r["error"] == "" for r in rows)
    # A row is the run itself: the same point run here, serially, gives the same metric to the last digit.
    direct = simulate(load_config(None, ["vehicle.mu=1.0", "mpc.k1=0.2"]), 3.0, progress=False)
    assert float(rows[3]["max_abs_lateral_error"]) == direct.metrics["max_abs_lateral_error"]
    assert float(rows[3]["rms_lateral_error"]) == direct.metrics["rms_lateral_error"]
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["definition"]["mode"] == "grid"
    assert doc["definition"]["vary"] == {"vehicle.mu": [0.6, 1.0], "mpc.k1": [0.1, 0.2]}
    s = doc["summary"]
    assert s["runs"] == 4 and s["success_rate"] == 1.0
    e = s["e_d_ok_runs"]["max_abs_lateral_error"]
    assert e["n"] == 4 and e["median"] == pytest.approx(np.median([float(r["max_abs_lateral_error"]) for r in rows]))
    # An existing sweep is refused without --overwrite, replaced with it.
    rc, _, err = cli(capsys, [*GRID, "--out", out])
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--overwrite" in err
    rc, _, err = cli(capsys, [*GRID, "--out", out, "--overwrite"])
    assert rc == 0, err


def test_integer_keys_inner_values_are_rounded(tmp_path, capsys):
    """Whole START and STOP (a 10.4 is refused as Sweep.grid refuses it: test_sweep_api), inner values rounded."""
    out = tmp_path / "int"
    rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "mpc.Np=10:21:3", "--duration", "0.5", "--jobs", "1",
                              "--out", out])
    assert rc == 0, err
    _, rows = read_csv(out / "sweep.csv")
    assert [r["mpc.Np"] for r in rows] == ["10", "16", "21"]  # 15.5 rounds half to even: 16


@pytest.mark.slow  # a process pool and a Dask cluster of full runs: make check
def test_monte_carlo_pool_and_dask_identical(tmp_path, capsys):
    pytest.importorskip("distributed")
    a, b = tmp_path / "pool", tmp_path / "dask"
    rc, _, err = cli(capsys, [*MC, "--out", a])
    assert rc == 0, err
    rc, _, err = cli(capsys, [*MC, "--out", b, "--dask", "local"])
    assert rc == 0, err
    assert (a / "sweep.csv").read_bytes() == (b / "sweep.csv").read_bytes()
    cols, rows = read_csv(a / "sweep.csv")
    assert cols == ["run", "vehicle.mu", "vehicle.m", "vehicle.Iz", "measurement.seed", *metric_names(),
                    "status", "error"]
    children = np.random.SeedSequence(7).spawn(3)
    assert [int(r["measurement.seed"]) for r in rows] == [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]
    assert len({r["measurement.seed"] for r in rows}) == 3
    for r in rows:  # the default spreads
        assert 0.6 <= float(r["vehicle.mu"]) <= 1.0
        assert 0.85 * 1600.0 <= float(r["vehicle.m"]) <= 1.15 * 1600.0
        assert 0.85 * 1536.7 <= float(r["vehicle.Iz"]) <= 1.15 * 1536.7
    # A row is the truth drawn and the belief left nominal (a robustness study), with the draw's noise seed:
    # that config run directly gives the row's numbers exactly; without noise it tracks differently.
    r0 = rows[0]
    truth = [f"vehicle.mu={r0['vehicle.mu']}", f"vehicle.m={r0['vehicle.m']}", f"vehicle.Iz={r0['vehicle.Iz']}"]
    belief = ["controller.vehicle.mu=1.0", "controller.vehicle.m=1600.0", "controller.vehicle.Iz=1536.7"]
    noisy = [a for a in NOISE if a != "--set"] + [f"measurement.seed={r0['measurement.seed']}"]
    same = simulate(load_config(None, truth + belief + noisy), 3.0, progress=False)
    assert same.metrics["max_abs_lateral_error"] == float(r0["max_abs_lateral_error"])
    quiet = simulate(load_config(None, truth + belief), 3.0, progress=False)
    assert quiet.metrics["max_abs_lateral_error"] != float(r0["max_abs_lateral_error"])
    da = json.loads((a / "sweep.json").read_text())
    db = json.loads((b / "sweep.json").read_text())
    assert da["definition"] == db["definition"]
    assert db["summary"]["timing"]["executor"] == "dask local"


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_invalid_draw_is_a_row_not_a_lost_sweep(tmp_path, capsys):
    """Each spread's ends are valid (checked before the first run), but a draw of mpc.Nc above its draw of
    mpc.Np is not (the check across keys, config.py): that run is a row with status error, the rest run."""
    out = tmp_path / "bad"
    rc, _, err = cli(capsys, ["sweep", "circle30", "--samples", "4", "--seed", "1", "--spread", "mpc.Np=8:30",
                              "--spread", "mpc.Nc=8:30", "--duration", "1", "--jobs", "2", "--out", out])
    assert rc == 0, err
    assert "warning" in err and "error" in err
    _, rows = read_csv(out / "sweep.csv")
    assert len(rows) == 4
    statuses = [r["status"] for r in rows]
    assert "error" in statuses and "ok" in statuses
    for r in rows:
        if int(r["mpc.Nc"]) > int(r["mpc.Np"]):
            assert r["status"] == "error" and "mpc.Nc" in r["error"] and r["max_abs_lateral_error"] == ""
        else:
            assert r["status"] == "ok" and r["error"] == ""
    s = json.loads((out / "sweep.json").read_text())["summary"]
    assert s["success_rate"] == pytest.approx(statuses.count("ok") / 4)
    assert s["status_counts"]["error"] == statuses.count("error")


def test_worker_never_raises(monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("solver exploded\nsecond line")

    monkeypatch.setattr("driftlab.sim.simulate", boom)
    base = config_to_dict(load_config(None, []))
    row = sw.run_one({"run": 5, "base": base, "overrides": {"vehicle.mu": 0.8}})
    assert row["run"] == 5 and row["vehicle.mu"] == 0.8
    assert row["status"] == "error" and row["error"] == "RuntimeError: solver exploded"
    # Garbage in is a row too.
    row = sw.run_one({"run": 1, "base": {"nope": {}}, "overrides": {}})
    assert row["status"] == "error" and "unknown section" in row["error"]


def _die(task):  # a worker process that dies outright (module level: the spawned child imports it)
    import os

    os._exit(1)


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_dead_worker_is_a_lost_row():
    from driftlab.parallel import map_tasks

    base = config_to_dict(load_config(None, ["scenario.duration=0.2"]))
    tasks = [{"run": i, "base": base, "overrides": {"vehicle.mu": 0.9}} for i in range(2)]
    rows = map_tasks(_die, tasks, 2, sw.error_row)
    assert [r["run"] for r in rows] == [0, 1]
    assert all(r["status"] == "lost" and r["error"] == "WorkerLost: its worker process exited with code 1"
               and r["vehicle.mu"] == 0.9 for r in rows)


@pytest.mark.parametrize("extra, needle", [
    (["--vary", "vehicle.mux=1:2:2"], "vehicle.mux"),
    (["--vary", "vehicle.mu=1:2"], "start:stop:count"),
    (["--vary", "vehicle.mu=0.5:1:0"], "count"),
    (["--vary", "vehicle.mu=x:1:2"], "not a number"),
    (["--vary", "mpc.compensation=1:2:2"], "not a number"),
    (["--vary", "vehicle.mu=0:1:2"], "vehicle.mu"),
    (["--vary", "vehicle.mu=1:1:1", "--set", "vehicle.zz=1"], "vehicle.zz"),
    (["--samples", "3"], "--seed"),
    (["--samples", "0", "--seed", "1"], "--samples"),
    (["--samples", "2", "--seed", "1", "--spread", "vehicle.mu=1:0.5"], "above"),
    (["--samples", "2", "--seed", "1", "--spread", "foo.mu=1:2"], "[foo]"),
    (["--vary", "vehicle.mu=1:1:1", "--samples", "2", "--seed", "1"], "not both"),
    ([], "--vary"),
    (["--vary", "vehicle.mu=1:1:1", "--duration", "-1"], "--duration"),
    (["--vary", "vehicle.mu=1:1:1", "--jobs", "0"], "--jobs"),
    (["--vary", "vehicle.mu=1:1:1", "--dask", "nowhere"], "--dask"),
])
def test_bad_sweep_input_exits_2(tmp_path, capsys, extra, needle):
    out = tmp_path / "never"
    rc, _, err = cli(capsys, ["sweep", "circle30", *extra, "--out", out])
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert needle in err
    assert not out.exists()


def test_out_under_a_file_exits_2(tmp_path, capsys):
    f = tmp_path / "FILE"
    f.write_text("x")
    rc, _, err = cli(capsys, ["sweep", "circle30", "--vary", "vehicle.mu=1:1:1", "--duration", "0.2", "--out", f / "sub"])
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "FILE" in err


def test_interrupted_sweep_leaves_the_old_one(tmp_path, capsys, monkeypatch):
    out = tmp_path / "s"
    args = ["sweep", "circle30", "--vary", "vehicle.mu=0.8:1.0:2", "--duration", "0.5", "--jobs", "1", "--out", out]
    assert cli(capsys, args)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(sw.output, "plot_sweep", interrupted)  # the name write_sweep calls
    rc, _, err = cli(capsys, [*args, "--overwrite", "--set", "vehicle.m=1700"])
    assert rc == 130 and "interrupted" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # no temporary folder left behind; the runs, all finished, are in the journal for --resume
    assert sorted(p.name for p in tmp_path.iterdir()) == [".s.sweep-journal.jsonl", "s"]
    assert "2 of 2 runs finished" in err and "--resume" in err


def test_matched_sets_the_belief_too_and_unmatched_leaves_it_nominal():
    base = config_to_dict(load_config(None, []))
    plain = sw.apply_overrides(base, {"vehicle.mu": 0.7, "mpc.k1": 0.2})
    assert (plain["vehicle"]["mu"], plain["controller"]["vehicle"]["mu"], plain["mpc"]["k1"]) == (0.7, 1.0, 0.2)
    matched = sw.apply_overrides(base, {"vehicle.mu": 0.7, "mpc.k1": 0.2}, matched=True)
    assert (matched["vehicle"]["mu"], matched["controller"]["vehicle"]["mu"]) == (0.7, 0.7)
    assert "k1" not in matched["controller"]  # only [vehicle] and [tire] have a belief
    belief = sw.apply_overrides(base, {"controller.vehicle.mu": 0.8})
    assert (belief["vehicle"]["mu"], belief["controller"]["vehicle"]["mu"]) == (1.0, 0.8)
