"""A drift profile along the path (not in the paper): beta* per section ([path] beta) or per waypoint (a CSV's beta
column), read by sideslip-mpc in place of its constant beta_ref."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.errors import ConfigError, DriftlabInputError
from driftlab.paths import SAMPLE_TRACK, SAMPLE_TRACK_SECTIONS, DriftProfile, make_path, path_table
from driftlab.sim import simulate

LAP30 = 2.0 * math.pi * 30.0
SIDESLIP_DT = ['plant.kind="double-track"', 'controller.kind="sideslip-mpc"']


def test_profile_in_steps_holds_each_value_from_its_knot_and_repeats_every_lap():
    p = DriftProfile([0.0, 10.0, 30.0], [0.0, -20.0, 5.0], steps=True, period=50.0)
    got = np.degrees(p.ahead(0.0, [0.0, 9.999, 10.0, 29.999, 30.0, 49.999, 50.0, 60.0, 85.0]))
    assert got == pytest.approx([0, 0, -20, -20, 5, 5, 0, -20, 5])
    assert p.at(110.0) == pytest.approx(math.radians(-20.0))  # two laps on


def test_linear_profile_interpolates_and_closes_the_lap_back_to_its_first_knot():
    closed = DriftProfile([0.0, 10.0, 30.0], [0.0, -20.0, 5.0], steps=False, period=50.0)
    got = np.degrees(closed.ahead(0.0, [5.0, 20.0, 40.0, 55.0]))
    assert got == pytest.approx([-10.0, -7.5, 2.5, -10.0])
    opened = DriftProfile([0.0, 10.0], [0.0, -20.0], steps=False)
    assert math.degrees(opened.at(500.0)) == pytest.approx(-20.0)  # past the last knot: held


@pytest.mark.parametrize("s, beta, period, needle", [
    ([5.0, 10.0], [0.0, -20.0], None, "start at 0"),
    ([0.0, 10.0, 10.0], [0.0, -20.0, 0.0], None, "increase"),
    ([0.0, 60.0], [0.0, -20.0], 50.0, "within the lap"),
    ([0.0], [0.0, 1.0], None, "as many"),
])
def test_profile_refuses_knots_that_do_not_describe_one(s, beta, period, needle):
    with pytest.raises(ValueError, match=needle):
        DriftProfile(s, beta, steps=True, period=period)


@pytest.mark.parametrize("sets, needle", [
    (["path.beta=[-30, 0]", "path.beta_from=[0]"], "path.beta has 2 value(s) and path.beta_from 1"),
    (["path.beta=[-30, 0]", "path.beta_from=[10, 20]"], "start at 0"),
    (["path.beta=[-30, 0]", f"path.beta_from=[0, {LAP30 + 1:.1f}]"], "within the lap"),
    (["path.beta=[-70]", "path.beta_from=[0]"], "path.beta"),
])
def test_bad_sections_are_one_config_error(sets, needle):
    with pytest.raises(ConfigError, match=re_escape(needle)):
        make_path({"kind": "circle", **dict(_pair(s) for s in sets)})


def _pair(text: str):
    key, value = text.split("=", 1)
    return key.split(".", 1)[1], [float(v) for v in value.strip("[]").split(",")]


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


def test_waypoint_beta_column_is_read_refused_out_of_range_and_not_given_twice(tmp_path):
    rows = [(20 * math.sin(t), 20 - 20 * math.cos(t)) for t in np.linspace(0, 2 * math.pi, 60, endpoint=False)]
    f = tmp_path / "ring.csv"
    f.write_text("x,y,beta\n" + "".join(f"{x:.4f},{y:.4f},{-25 if i < 30 else 0}\n" for i, (x, y) in enumerate(rows)))
    path = make_path(str(f))
    assert path.closed and path.drift is not None and not path.drift.steps
    assert math.degrees(path.beta_star(path.waypoint_s[10])) == pytest.approx(-25.0)
    assert math.degrees(path.beta_star(path.waypoint_s[45])) == pytest.approx(0.0)
    with pytest.raises(ConfigError, match="given twice"):
        make_path({"kind": "waypoints", "file": str(f), "beta": [0.0], "beta_from": [0.0]})
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,beta\n" + "".join(f"{x:.4f},{y:.4f},{-61 if i == 4 else 0}\n" for i, (x, y) in enumerate(rows)))
    with pytest.raises(DriftlabInputError, match=r"row 5 \(line 6\): beta = -61 deg must be within \+-60"):
        make_path(str(bad))
    twice = tmp_path / "twice.csv"
    twice.write_text("x,y,beta,beta\n1,2,3,4\n")
    with pytest.raises(DriftlabInputError, match="each once"):
        make_path(str(twice))


def test_path_csv_records_the_profile_in_degrees():
    tab = path_table(make_path({"kind": "circle", "beta": [-30.0, 0.0], "beta_from": [0.0, 50.0]}))
    s, b = tab["s"], tab["beta_star"]
    assert np.all(b[s < 50.0] == pytest.approx(-30.0)) and np.all(b[(s >= 50.0) & (s < LAP30)] == 0.0)
    assert b[-1] == pytest.approx(-30.0)  # the sample at one lap is the next lap's start
    assert np.all(np.isnan(path_table(make_path("circle30"))["beta_star"]))


def test_sample_track_sections_is_the_sample_track_with_the_designed_beta():
    """track_sections.csv: the waypoints of track.csv, and beta -20 in the 20 m corners and the sweeper, 0 elsewhere."""
    from driftlab.paths.sample_track import section_beta
    from driftlab.paths.waypoints import read_waypoints

    xy, extra, _ = read_waypoints(SAMPLE_TRACK_SECTIONS)
    xy0, extra0, _ = read_waypoints(SAMPLE_TRACK)
    assert np.array_equal(xy, xy0) and "beta" not in extra0
    track = make_path("track-sections")
    k = track.kappa_ahead(0.0, track.waypoint_s)
    beta = extra["beta"][:len(k)]
    assert set(beta) == {0.0, -20.0}
    assert np.all(k[beta == -20.0] > 0.0)  # drift only in the left-hand corners and the sweeper
    assert np.any(k < -1 / 45) and np.all(beta[k < 0.0] == 0.0)  # the chicane's right-hand arc is grip
    assert np.any((beta == 0.0) & (k > 1 / 45))  # and so are its left-hand arcs
    assert np.array_equal(beta, section_beta(np.asarray(track.waypoint_s)))


def run(sets, duration):
    cfg = load_config(None, SIDESLIP_DT + [f"scenario.duration={duration}"] + sets)
    return simulate(cfg)


def test_a_constant_profile_is_the_constant_beta_ref_bit_for_bit():
    plain = run([], 6.0)
    profiled = run(["path.beta=[-30]", "path.beta_from=[0]"], 6.0)
    for name in ("x", "y", "beta", "beta_ref", "delta_f", "delta_r"):
        assert np.array_equal(plain[name], profiled[name]), name


@pytest.mark.parametrize("direction, sign", [("ccw", 1.0), ("cw", -1.0)])
def test_sections_command_grip_and_drift_by_arc_length_through_the_rate_limiter(direction, sign):
    """On a 30 m circle drifting half a lap (-30 deg) and gripping the other half: beta_ref moves toward the section's
    value (mirrored on the clockwise circle) by at most beta_rate T a step and reaches it; beta follows."""
    half = LAP30 / 2
    res = run([f'path.direction="{direction}"', "path.beta=[-30, 0]", f"path.beta_from=[0, {half}]"], 40.0)
    T = 0.05
    rate_step = math.radians(60.0) * T
    s, beta_ref, beta = res["s_path"], res["beta_ref"], res["beta"]
    target = sign * np.where((s % LAP30) < half, math.radians(-30.0), 0.0)
    # the controller's target at step k is the section at its projection; the limiter starts at 0 at t = 0
    moves = np.diff(np.concatenate(([0.0], beta_ref)))
    assert np.max(np.abs(moves)) <= rate_step + 1e-12
    switch = np.concatenate(([0], np.nonzero(np.diff(target))[0] + 1))
    settled = np.ones(len(s), dtype=bool)
    for k0 in switch:  # from 0.5 s after each section start (|30 deg| / 60 deg/s), beta_ref is the section's value
        settled[k0:k0 + int(0.5 / T) + 1] = False
    assert np.max(np.abs(beta_ref - target)[settled]) < 1e-12
    assert len(switch) >= 5  # the start, then drift -> grip and grip -> drift twice each
    # the car follows: 3 s into each section, and before the horizon (1.5 s) sees the next one, it drifts within
    # 3 deg of beta_ref on average (measured 1.8-2.4) or grips with |beta| below 7 deg (measured 4.5-4.9)
    ends = np.append(switch[1:], len(s))
    for k0, k1 in zip(switch, ends):
        w = slice(k0 + int(3.0 / T), k1 - int(1.5 / T))
        if k1 - k0 < int(5.0 / T):
            continue  # the run's last, cut-short section
        if target[k0] != 0.0:
            assert np.degrees(np.mean(np.abs(beta[w] - beta_ref[w]))) < 3.0, (k0, k1)
        else:
            assert np.degrees(np.max(np.abs(beta[w]))) < 7.0, (k0, k1)
    assert res.metrics["status"] == "ok" and res.metrics["max_abs_lateral_error"] < 0.6


def test_a_profile_asking_for_a_drift_without_equilibrium_is_refused_naming_the_profile():
    with pytest.raises(ConfigError, match=r"beta -40 deg \(the path's drift profile\)"):
        run(["path.beta=[0, -40]", "path.beta_from=[0, 50]"], 10.0)  # reached at 5 s: refused before the run
    run(["path.beta=[0, -40]", "path.beta_from=[0, 50]", "controller.check_equilibrium=false"], 0.2)


def test_cli_names_a_bad_section_list_in_one_line(capsys):
    from driftlab.cli import main

    rc = main(["run", "circle30", "--controller", "sideslip-mpc", "--set", "path.beta=[-30, 0]", "--set",
               "path.beta_from=[0]", "--duration", "0.5", "--no-plots", "--out", "/nonexistent/never-written"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "path.beta has 2 value(s) and path.beta_from 1" in err[0]


def _ring(tmp_path, name: str, columns: str, value) -> str:
    """A closed waypoint circle of R 25 m with extra columns (``value(i)`` their text for waypoint i)."""
    rows = [(25 * math.sin(t), 25 - 25 * math.cos(t)) for t in np.linspace(0, 2 * math.pi, 72, endpoint=False)]
    f = tmp_path / name
    f.write_text(f"x,y,{columns}\n" + "".join(f"{x:.4f},{y:.4f},{value(i)}\n" for i, (x, y) in enumerate(rows)))
    return str(f)


def test_the_equilibrium_check_reads_the_paths_speed_profile(tmp_path):
    """beta -35 deg on R 25 m has no equilibrium at 10 m/s and has one at 14 m/s (equilibrium()): a file asking for
    it at v 14 runs, the same file without its v column is refused at [scenario] v_ref 10."""
    from driftlab.experiments.equilibrium import drift_demands, equilibrium

    cfg0 = load_config(None, ['controller.kind="sideslip-mpc"'])
    assert not equilibrium(cfg0, 25.0, 10.0, -35.0)["exists"] and equilibrium(cfg0, 25.0, 14.0, -35.0)["exists"]
    fast = _ring(tmp_path, "fast.csv", "v,beta", lambda i: "14,-35")
    slow = _ring(tmp_path, "slow.csv", "beta", lambda i: "-35")
    sets = ['controller.kind="sideslip-mpc"', 'path.kind="waypoints"', "scenario.duration=5"]
    cfg = load_config(None, sets + [f'path.file="{fast}"'])
    demands = drift_demands(make_path(fast), cfg, cfg.controller.params)
    assert {round(v) for _, _, v in demands} == {14} and {round(b) for _, b, _ in demands} == {-35}
    run([f'path.kind="waypoints"', f'path.file="{fast}"'], 0.2)
    with pytest.raises(ConfigError, match=r"v 10 m/s, beta -35 deg \(the path's drift profile\)"):
        run([f'path.kind="waypoints"', f'path.file="{slow}"'], 5.0)


def test_a_section_past_the_end_of_an_open_path_is_refused():
    with pytest.raises(ConfigError, match="past the end of the open path"):
        make_path({"kind": "clothoid", "hold": False, "beta": [-20.0, 0.0], "beta_from": [0.0, 5000.0]})
    make_path({"kind": "spiral", "beta": [-20.0, 0.0], "beta_from": [0.0, 5000.0]})  # the spiral never ends


@pytest.mark.parametrize("controller, needle", [("sideslip-mpc", "replaced controller.beta_ref"),
                                                ("paper", "controller paper does not read the path's drift profile")])
def test_run_notes_who_reads_the_drift_profile(capsys, tmp_path, controller, needle):
    from driftlab.cli import main

    rc = main(["run", "circle30", "--controller", controller, "--set", "path.beta=[-30, 0]", "--set",
               "path.beta_from=[0, 50]", "--duration", "0.5", "--no-plots", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert rc == 0 and needle in err and "Traceback" not in err
