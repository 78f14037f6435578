"""Tests against plausible one-line bugs (issue 21 row 17) in drift profiles, waypoint files, the equilibrium
check's demands, run metrics, gym observations, the sweep journal and the double-track plant's columns. Each
checks the code against an independent statement: a definition written out here, a brute-force scan, a known
answer built into synthetic columns, a rigid-body identity. docs/testing.md ("round 3") lists the mutants."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.errors import ConfigError, DriftlabInputError
from driftlab.paths import DriftProfile, make_path
from driftlab.signals import Measurement

SIDESLIP = 'controller.kind="sideslip-mpc"'


# --------------------------------------------------------------------------- drift profiles

def test_a_section_holds_its_value_from_its_own_knot():
    """[path] beta per section: beta* at a section's start is that section's value (held from its knot)."""
    prof = DriftProfile([0.0, 50.0, 120.0], [-30.0, 0.0, 20.0], steps=True, period=200.0)
    for s, want in ((0.0, -30.0), (49.999, -30.0), (50.0, 0.0), (120.0, 20.0), (199.9, 20.0), (250.0, 0.0)):
        assert math.degrees(prof.at(s)) == pytest.approx(want), s


def test_a_linear_profile_closes_the_lap_linearly_to_its_first_knot():
    """A closed path's linear profile between the last knot and the lap's end runs to the first knot's value."""
    prof = DriftProfile([0.0, 40.0, 80.0], [-30.0, -10.0, 10.0], steps=False, period=100.0)
    assert math.degrees(prof.at(90.0)) == pytest.approx(0.5 * (10.0 - 30.0))
    assert math.degrees(prof.at(100.0)) == pytest.approx(-30.0)


def test_an_open_paths_sections_are_all_checked_against_its_end():
    table = {"kind": "clothoid", "radius_start": 0.0, "radius_end": 30.0, "length": 100.0, "hold": False}
    make_path({**table, "beta_from": [0.0, 60.0], "beta": [0.0, -20.0]})
    with pytest.raises(ConfigError, match="past the end of the open path"):
        make_path({**table, "beta_from": [0.0, 150.0], "beta": [0.0, -20.0]})


# --------------------------------------------------------------------------- waypoint files

def _ring_rows(n: int = 40, R: float = 25.0):
    t = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.column_stack((R * np.sin(t), R - R * np.cos(t)))


def _write(tmp_path, name: str, header: str, rows) -> str:
    f = tmp_path / name
    f.write_text(header + "\n" + "".join(",".join(f"{v:.6f}" for v in row) + "\n" for row in rows))
    return str(f)


@pytest.mark.parametrize("beta", [61.0, -61.0])
def test_a_waypoint_beta_beyond_60_deg_either_way_is_refused(tmp_path, beta):
    xy = _ring_rows()
    rows = [(x, y, beta if i == 7 else -20.0) for i, (x, y) in enumerate(xy)]
    with pytest.raises(DriftlabInputError, match=r"row 8 .*beta = -?61 deg must be within \+-60"):
        make_path(_write(tmp_path, "b.csv", "x,y,beta", rows))


@pytest.mark.parametrize("v", [0.0, -1.0])
def test_a_waypoint_speed_not_above_zero_is_refused(tmp_path, v):
    rows = [(x, y, v if i == 5 else 10.0) for i, (x, y) in enumerate(_ring_rows())]
    with pytest.raises(DriftlabInputError, match=r"row 6 .*v = -?\d+ m/s must be > 0"):
        make_path(_write(tmp_path, "v.csv", "x,y,v", rows))


def test_a_closed_waypoint_file_keeps_each_rows_values_at_that_waypoint(tmp_path):
    """A ring whose last row repeats the first (dropped): the spline passes through every waypoint (smoothing 0) at
    its waypoint_s, and the v and beta columns give each row's own value there."""
    xy = _ring_rows()
    v = 9.0 + 0.1 * np.arange(len(xy))
    beta = -40.0 + 0.5 * np.arange(len(xy))
    rows = [(*p, vi, bi) for p, vi, bi in zip(xy, v, beta)] + [(*xy[0], v[0], beta[0])]
    path = make_path(_write(tmp_path, "ring.csv", "x,y,v,beta", rows))
    assert path.closed and len(path.waypoint_s) == len(xy)
    for i in range(len(xy)):
        p = path.point(path.waypoint_s[i])
        assert math.hypot(p.x - xy[i, 0], p.y - xy[i, 1]) < 1e-6, i
        assert path.v_ref(path.waypoint_s[i]) == pytest.approx(v[i], abs=1e-9)
        assert math.degrees(path.beta_star(path.waypoint_s[i])) == pytest.approx(beta[i], abs=1e-9)
    # between the last waypoint and the lap's end the speed runs linearly back to the first's
    mid = 0.5 * (path.waypoint_s[-1] + path.length)
    assert path.v_ref(mid) == pytest.approx(0.5 * (v[-1] + v[0]), abs=1e-9)


def test_a_closed_splines_preview_is_its_curvature_across_the_lap(tmp_path):
    """kappa_ahead(s, ds) is kappa(s + ds) on a closed spline too, the lap's end crossed (an ellipse: kappa varies)."""
    t = np.linspace(0.0, 2 * math.pi, 48, endpoint=False)
    path = make_path(_write(tmp_path, "ellipse.csv", "x,y", np.column_stack((40 * np.sin(t), 20 - 20 * np.cos(t)))))
    assert path.closed
    ds = np.linspace(0.0, 60.0, 61)
    s0 = path.length - 25.0
    k = path.kappa_ahead(s0, ds)
    np.testing.assert_allclose(k, [path.kappa(s0 + d) for d in ds], atol=1e-12)
    np.testing.assert_allclose(k[40], path.kappa(15.0), atol=1e-12)  # a lap on
    assert np.ptp(k) > 0.02


def test_an_open_waypoint_file_keeps_each_rows_values_and_holds_the_last_past_it(tmp_path):
    """An open file: v and beta linear between waypoints, each row's own at its waypoint; past the last waypoint its
    values hold (nothing wraps round to the first)."""
    t = np.linspace(0.0, 0.6 * math.pi, 20)
    xy = np.column_stack((30 * np.sin(t), 30 - 30 * np.cos(t)))
    v, beta = 8.0 + 0.3 * np.arange(20), -35.0 + 1.5 * np.arange(20)
    path = make_path(_write(tmp_path, "open.csv", "x,y,v,beta", [(*p, vi, bi) for p, vi, bi in zip(xy, v, beta)]))
    assert not path.closed
    for i in range(20):
        assert path.v_ref(path.waypoint_s[i]) == pytest.approx(v[i], abs=1e-9)
        assert math.degrees(path.beta_star(path.waypoint_s[i])) == pytest.approx(beta[i], abs=1e-9)
    assert path.v_ref(path.length + 20.0) == pytest.approx(v[-1]) and math.degrees(path.beta_star(path.length + 20.0)) == pytest.approx(beta[-1])


def test_an_open_splines_preview_is_its_curvature_also_past_the_end(tmp_path):
    """kappa_ahead(s, ds) is kappa(s + ds) (its doc), also on the straight an open path continues on (0)."""
    t = np.linspace(0.0, 0.5 * math.pi, 12)
    path = make_path(_write(tmp_path, "arc.csv", "x,y", np.column_stack((30 * np.sin(t), 30 - 30 * np.cos(t)))))
    assert not path.closed
    ds = np.linspace(0.0, 30.0, 31)
    s0 = path.length - 10.0
    np.testing.assert_allclose(path.kappa_ahead(s0, ds), [path.kappa(s0 + d) for d in ds], atol=1e-12)
    assert path.kappa(path.length + 5.0) == 0.0 and abs(path.kappa(s0)) > 0.02


# --------------------------------------------------------------------------- the equilibrium check's demands

def test_grip_sections_ask_for_no_drift_equilibrium():
    """track-sections has grip sections (beta 0) in curves: none of the demands checked is a beta of 0, and its
    strongest drift is among them."""
    from driftlab.experiments.equilibrium import drift_demands

    cfg = load_config(None, [SIDESLIP])
    path = make_path("track-sections")
    demands = drift_demands(path, cfg, cfg.controller.params)
    betas = [b for _, b, _ in demands]
    assert betas and 0.0 not in betas
    s = np.linspace(0.0, path.length, 1500)
    asked = [math.degrees(path.beta_star(si)) for si in s if abs(path.kappa(si)) >= cfg.controller.params.kappa_straight]
    assert 0.0 in asked  # the profile does ask for grip in curves (the chicane)
    assert min(betas) == pytest.approx(min(asked), abs=0.5)


def test_the_reach_is_the_duration_at_the_fastest_reference_speed(tmp_path):
    """A ring whose speed profile rises from 8 to 16 m/s, [scenario] v_ref 10 and 5 s: the demands cover the speeds
    met over 16 m/s x 5 s of the profile (brute force), not only over 10 m/s x 5 s."""
    from driftlab.experiments.equilibrium import drift_demands

    xy = _ring_rows(72)
    v = 8.0 + 8.0 * np.minimum(np.arange(72) / 32.0, 1.0)  # 16 m/s from 70 m on: beyond 10 m/s x 5 s
    f = _write(tmp_path, "ramp.csv", "x,y,v,beta", [(*p, vi, -20.0) for p, vi in zip(xy, v)])
    cfg = load_config(None, [SIDESLIP, "scenario.duration=5"])
    path = make_path(f)
    demands = drift_demands(path, cfg, cfg.controller.params)
    reach = min(16.0 * 5.0, path.length)
    top = max(path.v_ref(s) for s in np.linspace(0.0, reach, 2001))
    assert top > max(path.v_ref(s) for s in np.linspace(0.0, 10.0 * 5.0, 2001)) + 1.0  # the test tells the two apart
    assert max(dv for _, _, dv in demands) == pytest.approx(top, abs=0.06)


def test_equilibrium_forces_and_steering_are_a_steady_circle_of_eq1_to_eq3():
    """The steady circle: total force m v^2 / R perpendicular to the velocity, no yaw moment (a FYf = b FYr); each
    axle's steering gives, by eq. 3 at (beta, v/R) written out here and eq. 2, the wheel-frame lateral force asked."""
    from driftlab.experiments.equilibrium import equilibrium
    from driftlab.tires.simple_mf import lateral_force

    cfg = load_config(None, [SIDESLIP])
    veh, tire = cfg.controller.vehicle, cfg.controller.tire
    R, v, beta_deg = 30.0, 10.0, -20.0
    eq = equilibrium(cfg, R, v, beta_deg)
    assert eq["exists"], eq["reason"]
    beta, omega = math.radians(beta_deg), v / R
    FX, FY = eq["FXf"] + eq["FXr"], eq["FYf"] + eq["FYr"]
    assert math.hypot(FX, FY) == pytest.approx(veh.m * v * v / R, rel=1e-9)
    assert FX * math.cos(beta) + FY * math.sin(beta) == pytest.approx(0.0, abs=1e-6)
    assert veh.a * eq["FYf"] - veh.b * eq["FYr"] == pytest.approx(0.0, abs=1e-6)
    fac = math.cos(math.pi / 8)  # the MPC's inscribed octagon (eq. 13)
    for name, (fx, fy), Fz in (("f", (eq["FXf"], eq["FYf"]), veh.Fz_f), ("r", (eq["FXr"], eq["FYr"]), veh.Fz_r)):
        face = max(abs(math.cos(k * math.pi / 4) * fx + math.sin(k * math.pi / 4) * fy) for k in range(4))
        assert eq[f"octagon_util_{name}"] == pytest.approx(face / (veh.mu * Fz * fac), rel=1e-9)
        assert eq[f"util_{name}"] == pytest.approx(math.hypot(fx, fy) / (veh.mu * Fz), rel=1e-9)
    for rear, (fx, fy, d_deg, arm) in enumerate(((eq["FXf"], eq["FYf"], eq["delta_f_deg"], veh.a),
                                                  (eq["FXr"], eq["FYr"], eq["delta_r_deg"], -veh.b))):
        theta = math.atan2(v * math.sin(beta) + arm * omega, v * math.cos(beta))  # eq. 3
        d = math.radians(d_deg)
        B, C = tire.axle(bool(rear))
        Fz = veh.Fz_r if rear else veh.Fz_f
        assert lateral_force(theta - d, Fz, veh.mu, B, C) == pytest.approx(-fx * math.sin(d) + fy * math.cos(d), rel=1e-6)


# --------------------------------------------------------------------------- metrics

def _columns(T=0.05, duration=60.0):
    t = np.arange(0.0, duration, T)
    beta_ref = np.where(t < 30.0, 0.3, -0.3)
    err_deg = np.where(t < 40.0, 1.0, -2.0)
    err_deg = np.where((t >= 30.0) & (t < 32.0), 10.0, err_deg)  # the settling after the reversal
    return {"t": t, "beta_ref": beta_ref, "beta": beta_ref + np.radians(err_deg)}, t, err_deg


def test_beta_reference_metrics_on_columns_with_known_answers():
    """One reversal at 30 s; beta - beta_ref = 1 deg before 40 s (10 deg over the 2 s after the reversal), -2 deg
    after: steady (last 20 s) -2, mean |.| and the mean without the 2 s after the reversal by hand."""
    from driftlab.sim import beta_reference_metrics

    c, t, err = _columns()
    m = beta_reference_metrics(c, 0.05)
    n = len(t)
    assert m["beta_reversals"] == 1
    assert m["steady_beta_error_deg"] == pytest.approx(-2.0)
    n10, n1 = round(2.0 / 0.05), round(40.0 / 0.05) - round(2.0 / 0.05)
    assert m["mean_abs_beta_error_deg"] == pytest.approx((10.0 * n10 + 1.0 * n1 + 2.0 * (n - n10 - n1)) / n)
    assert m["mean_abs_beta_error_outside_reversals_deg"] == pytest.approx((1.0 * n1 + 2.0 * (n - n10 - n1)) / (n - n10))


@pytest.mark.parametrize("second, reversals", [(-0.3, 1), (0.3, 0)])
def test_a_pass_through_grip_is_a_reversal_only_when_the_drift_changes_sign(second, reversals):
    """beta_ref: drift 0.3, grip (0) for 5 s, then drift ``second``: one reversal if the sign changes, none if not."""
    from driftlab.sim import beta_reference_metrics

    t = np.arange(0.0, 40.0, 0.05)
    beta_ref = np.where(t < 15.0, 0.3, np.where(t < 20.0, 0.0, second))
    m = beta_reference_metrics({"t": t, "beta_ref": beta_ref, "beta": beta_ref}, 0.05)
    assert m["beta_reversals"] == reversals and m["mean_abs_beta_error_deg"] == 0.0


def test_section_times_tile_the_run():
    """path_metrics on a figure-8 driven at 10 m/s along the path (e_d 0): the sections' time spans follow one
    another without gap or overlap, [t_start, t_end) each, the last ending one sample after the last row."""
    from driftlab.paths import path_metrics

    path = make_path({"kind": "figure8", "radius": 20.0})
    T = 0.05
    t = np.arange(0.0, 30.0, T)
    m = path_metrics({"t": t, "e_d_true": np.zeros(len(t)), "s_true": 10.0 * t}, path)
    secs = m["sections"]
    assert len(secs) >= 3 and secs[0]["t_start"] == 0.0
    for a, b in zip(secs[:-1], secs[1:]):
        assert b["t_start"] == pytest.approx(a["t_end"], abs=1e-9)
    assert secs[-1]["t_end"] == pytest.approx(t[-1] + T)
    assert sum(sc["t_end"] - sc["t_start"] for sc in secs) == pytest.approx(len(t) * T)


def test_figure8_sections_are_its_two_lobes_split_at_the_crossing():
    """The figure-8's curvature passes through 0 over a short stretch at the crossing: two curves (left, right)
    meeting at the lobe length, each with max |kappa| = 1/R."""
    from driftlab.paths import sections
    from driftlab.paths.kinds import figure8_lobe

    path = make_path({"kind": "figure8", "radius": 20.0})
    _, lobe = figure8_lobe(20.0, 10.0)
    secs = sections(path)
    assert [(sc["kind"], sc["turn"]) for sc in secs] == [("curve", "left"), ("curve", "right")]
    assert secs[0]["s_end"] == pytest.approx(lobe, abs=0.06) and secs[1]["s_start"] == pytest.approx(lobe, abs=0.06)
    for sc in secs:
        assert sc["max_abs_kappa"] == pytest.approx(1 / 20.0, rel=1e-6)


# --------------------------------------------------------------------------- gym

def test_gym_observation_bounds_are_the_run_limits():
    """The documented bounds: e_d, beta, omega within +- the run limits, v in [0, 100] m/s, e_phi within +-pi."""
    import driftlab.gym as dgym

    env = dgym.DriftEnv("circle30", plant="nominal")
    lim, low, high, names = env.cfg.limits, env.observation_space.low, env.observation_space.high, env.obs_names
    for name, bound in (("e_d", lim.e_d_max), ("omega", lim.omega_max), ("beta", math.radians(lim.beta_max)),
                        ("e_phi", math.pi)):
        assert (low[names.index(name)], high[names.index(name)]) == pytest.approx((-bound, bound)), name
    assert (low[names.index("v")], high[names.index("v")]) == (0.0, 100.0)


def test_gym_observes_speed_error_and_curvature_preview_at_the_measured_projection():
    """obs e_v = v - v_ref and kappa_<d>m = kappa(s + d) at the projection s of the measured position (the spiral's
    curvature grows along the path, so a preview read from elsewhere shows)."""
    import driftlab.gym as dgym

    env = dgym.DriftEnv("spiral", plant="nominal", preview=(0.0, 40.0))
    env.reset(seed=0)
    s = 0.0
    for _ in range(15):
        obs, _, terminated, truncated, info = env.step(np.array((0.2, 0.2, 0.1, 0.1)))
        m = info["measurement"]
        s = env.path.project(m.x, m.y, s).s
        assert obs[env.obs_names.index("e_v")] == pytest.approx(m.v - env.cfg.scenario.v_ref, abs=1e-9)
        for d in (0.0, 40.0):
            assert obs[env.obs_names.index(f"kappa_{d:g}m")] == pytest.approx(env.path.kappa(s + d), abs=1e-12)
    assert s > 5.0 and not (terminated or truncated)


# --------------------------------------------------------------------------- the sweep journal

def _row(i: int, status: str = "ok") -> dict:
    return {"run": i, "status": status, "rms_lateral_error": 0.1 * i, "_timing": {"wall_s": 1.0}}


def test_journal_keeps_every_finished_row_and_not_the_lost_ones(tmp_path):
    from driftlab.sweep import Journal, journal_path

    out = tmp_path / "sw"
    definition = {"path": "circle30", "runs": 4}
    j = Journal.open(out, definition, 4, resume=False, overwrite=False)
    for row in (_row(0), _row(1, "lost"), _row(2, "spun_out")):
        j.add(row)
    j.close()
    header, done, size = Journal.read(journal_path(out))
    assert header["runs"] == 4 and sorted(done) == [0, 2]
    assert done[2]["status"] == "spun_out" and done[0]["rms_lateral_error"] == 0.0
    assert size == journal_path(out).stat().st_size  # every line complete


def test_a_resumed_journal_cuts_a_partial_line_and_keeps_the_complete_rows(tmp_path):
    """A process killed while writing leaves a line without its newline: read ignores it, and the next row is
    appended after the last complete line, so the journal holds every complete row once."""
    from driftlab.sweep import Journal, journal_path

    out = tmp_path / "sw"
    definition = {"path": "circle30"}
    j = Journal.open(out, definition, 3, resume=False, overwrite=False)
    j.add(_row(0))
    j.add(_row(1))
    j.close()
    with open(journal_path(out), "ab") as fh:
        fh.write(b'{"run": 2, "sta')
    j = Journal.open(out, definition, 3, resume=True, overwrite=False)
    assert sorted(j.done) == [0, 1]
    j.add(_row(2))
    j.close()
    _, done, size = Journal.read(journal_path(out))
    assert sorted(done) == [0, 1, 2] and size == journal_path(out).stat().st_size
    assert journal_path(out).read_bytes().count(b"\n") == 4  # header and three rows


def test_a_journal_holding_a_run_the_sweep_does_not_have_is_refused(tmp_path):
    """Runs are numbered 0..N-1: a journal (of the same definition and N) holding run N is not this sweep's."""
    from driftlab.sweep import Journal, journal_path

    out = tmp_path / "sw"
    j = Journal.open(out, {"d": 1}, 4, resume=False, overwrite=False)
    j.add(_row(3))
    j.close()
    assert sorted(Journal.open(out, {"d": 1}, 4, resume=True, overwrite=False).done) == [3]
    head, *rest = journal_path(out).read_bytes().split(b"\n")
    header = json.loads(head)
    header["runs"] = 3  # as if written by a 3-run sweep
    journal_path(out).write_bytes(b"\n".join([json.dumps(header).encode(), *rest]))
    with pytest.raises(DriftlabInputError, match="holds run 3, but the sweep has 3 runs"):
        Journal.open(out, {"d": 1}, 3, resume=True, overwrite=False)


def test_resume_with_overwrite_keeps_the_journal(tmp_path):
    """--overwrite replaces a journal only when the sweep does not resume it."""
    from driftlab.sweep import Journal

    out = tmp_path / "sw"
    j = Journal.open(out, {"d": 1}, 3, resume=False, overwrite=False)
    j.add(_row(0))
    j.close()
    assert sorted(Journal.open(out, {"d": 1}, 3, resume=True, overwrite=True).done) == [0]
    assert Journal.open(out, {"d": 1}, 3, resume=False, overwrite=True).done == {}


def test_a_resumed_sweep_does_not_run_the_journalled_runs(tmp_path, monkeypatch):
    import driftlab.sweep as sw

    ran = []

    def no_run(task):  # map_tasks turns an exception into an error row: count the calls instead
        ran.append(task["run"])
        return {"run": task["run"], "status": "ran again"}

    out = tmp_path / "sw"
    j = sw.Journal.open(out, {"d": 1}, 3, resume=False, overwrite=False)
    for i in range(3):
        j.add(_row(i))
    j.close()
    monkeypatch.setattr(sw.run, "run_one", no_run)  # the name sweep() maps (driftlab.sweep is a package)
    j = sw.Journal.open(out, {"d": 1}, 3, resume=True, overwrite=False)
    rows, timing = sw.sweep({}, [{}, {}, {}], jobs=1, journal=j)
    assert ran == [] and timing["runs_from_journal"] == 3
    assert [(r["run"], r["status"], r["rms_lateral_error"]) for r in rows] == [(i, "ok", 0.1 * i) for i in range(3)]


# --------------------------------------------------------------------------- double-track columns

def test_slip_velocities_of_free_rolling_wheels_are_the_rigid_body_lateral_velocities():
    """After reset the wheels roll freely (Omega r = u, no longitudinal slip) at zero steering: v_sx = 0 and
    v_sy = v_y + omega x_i of the rigid body at each wheel."""
    from driftlab.plants import build_plant

    cfg = load_config(None, ['plant.kind="double-track"'])
    plant = build_plant(cfg)
    beta, omega, v = -0.4, 0.5, 10.0
    plant.reset(Measurement(0.0, 0.0, 0.0, beta, omega, v))
    for (vsx, vsy), (xi, _yi, _axle) in zip(plant.slip_velocities(), plant.wheel_geometry):
        assert vsx == pytest.approx(0.0, abs=1e-12)
        assert vsy == pytest.approx(v * math.sin(beta) + omega * xi, abs=1e-12)


def test_slip_velocities_of_steered_driven_wheels_are_rigid_body_kinematics():
    """After 0.3 s of steering and torque: each wheel's contact velocity (v_sx + Omega r, v_sy), turned by its steering
    angle, is the rigid body's velocity at the wheel, (v_x - omega y_i, v_y + omega x_i)."""
    from driftlab.plants import build_plant
    from driftlab.plants.double_track import IDF, IDR, IOM, IVX, IVY, IW
    from driftlab.signals import ActuatorCommand

    cfg = load_config(None, ['plant.kind="double-track"'])
    plant = build_plant(cfg)
    plant.reset(Measurement(0.0, 0.0, 0.0, -0.3, 0.4, 10.0))
    plant.advance(ActuatorCommand(0.2, -0.1, 300.0, 600.0), 0.3)
    st, r = plant.state, cfg.vehicle.r
    assert abs(st[IDF]) > 0.05 and abs(st[IDR]) > 0.02
    for i, ((vsx, vsy), (xi, yi, axle)) in enumerate(zip(plant.slip_velocities(), plant.wheel_geometry)):
        d = st[IDF] if axle == 0 else st[IDR]
        u, w = vsx + st[IW + i] * r, vsy
        body = (math.cos(d) * u - math.sin(d) * w, math.sin(d) * u + math.cos(d) * w)
        assert body == pytest.approx((st[IVX] - st[IOM] * yi, st[IVY] + st[IOM] * xi), abs=1e-9)
    assert max(abs(vsx) for vsx, _ in plant.slip_velocities()) > 0.01  # the wheels slip: torque and steering


def test_frictional_power_is_the_dot_product_whatever_the_frame():
    """|F . v_s| is the same in any frame: rotating force and slip velocity together leaves it unchanged."""
    from driftlab.plants.double_track import frictional_power

    rng = np.random.default_rng(3)
    for _ in range(20):
        F, vs, th = rng.normal(size=2) * 3000.0, rng.normal(size=2) * 2.0, rng.uniform(0, 2 * math.pi)
        c, s = math.cos(th), math.sin(th)
        Fr, vr = (c * F[0] - s * F[1], s * F[0] + c * F[1]), (c * vs[0] - s * vs[1], s * vs[0] + c * vs[1])
        assert frictional_power(*Fr, *vr) == pytest.approx(frictional_power(*F, *vs), rel=1e-9, abs=1e-9)
        assert frictional_power(*F, *vs) == pytest.approx(abs(F @ vs), rel=1e-12)
