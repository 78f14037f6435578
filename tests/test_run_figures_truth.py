"""What a run's figures and summary say is what the run did (new-user trial items 7, 12, 15): the speed drawn is
the speed the controller tracked, the windows cover the run, an excite run is drawn as the manoeuvre it drove, and
the summary's sideslip lines agree with metrics.json."""

from __future__ import annotations

import numpy as np
import pytest

from driftlab import plots


def straight_with_two_speeds(tmp_path, v_first=12.0, v_then=9.0, step=2.0, n=40, switch=7):
    """A straight along x (its arc length is x) whose waypoints ask ``v_first`` up to waypoint ``switch``, then
    ``v_then``."""
    f = tmp_path / "straight.csv"
    f.write_text("x,y,v\n" + "".join(f"{i * step},0,{v_first if i < switch else v_then}\n" for i in range(n)))
    return f, np.arange(n) * step, np.array([v_first if i < switch else v_then for i in range(n)])


def captured_figure(monkeypatch):
    """The figures :func:`plots._save` is handed, by file name, instead of writing them."""
    saved = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path: saved.__setitem__(path.name, fig))
    return saved


@pytest.mark.parametrize("kind", ["paper", "sideslip-mpc"])
def test_v_ref_is_the_waypoints_speed_at_the_cars_arc_length_and_states_draws_it(tmp_path, monkeypatch, kind):
    """Item 7: the column v_ref is the waypoint file's v at the controller's arc length (on a straight, s = x:
    piecewise linear between waypoints), v - v_ref is e_v, and states.png's dashed speed line is that column, not
    [scenario] v_ref (10 m/s here, asked by nobody)."""
    from driftlab.config import load_config
    from driftlab.sim import simulate

    f, s_wp, v_wp = straight_with_two_speeds(tmp_path)
    cfg = load_config(None, [f'controller.kind="{kind}"', "scenario.v_ref=10"],
                      parts={"path": {"kind": "waypoints", "file": str(f)}})
    r = simulate(cfg, duration=2.5, progress=False, prediction_times=())
    c = r.columns
    assert r.metrics["status"] == "ok"
    far = np.abs(c["s_path"] - s_wp[7]) > 4.0  # away from the speed step, where a smoothed profile may round it
    assert c["s_path"][far].max() > s_wp[7] + 4.0 and c["s_path"][far].min() < s_wp[7] - 4.0  # both speeds driven
    np.testing.assert_allclose(c["v_ref"][far], np.interp(c["s_path"][far], s_wp, v_wp), atol=1e-6)
    np.testing.assert_allclose(c["v"] - c["v_ref"], c["e_v"], atol=0.05)  # e_v is formed on the measurement
    saved = captured_figure(monkeypatch)
    plots.plot_states(c, tmp_path, "t", r.metrics, plots.FigureRefs.of(cfg))
    speed_axes = saved["states.png"].axes[2]
    line = next(ln for ln in speed_axes.get_lines() if ln.get_label().startswith("v_ref"))
    np.testing.assert_array_equal(line.get_ydata(), c["v_ref"])


# --- item 12: windows from the run, an excite run drawn as what it drove ------------------------------------------

@pytest.mark.parametrize("end, paper", [(79.95, True), (120.0, True), (20.0, True), (120.0, False), (7.3, False)])
def test_the_windows_cover_every_row_of_the_run(end, paper):
    """Every row lies in one window (circle30's fixed 0-80 s only for a run within them), whatever its length."""
    t = np.arange(0.0, end, 0.05)
    w = plots.windows(t, paper)
    inside = np.zeros(len(t), dtype=int)
    for t0, t1 in w:
        inside += (t >= t0) & (t < t1)
    assert len(w) == 4 and np.all(inside == 1)
    assert (w == plots.WINDOWS) == (paper and end <= 80.0)


def circle_run(radius=25.0, offset=0.7, n=200, follows=False):
    """Columns of a car driving a circle of ``radius`` + ``offset`` about (3, -4), its controller's reference being
    the circle of ``radius`` (e_d = -offset: outside a ccw circle is right of it), logged from row n/2 on only."""
    a = np.linspace(0.0, 1.5 * np.pi, n)
    r = radius + offset
    psi = a + np.pi / 2 + 0.1  # heading a little off the course: e_phi carries the difference
    beta = np.full(n, -0.1)
    c = {"t": np.arange(n) * 0.05, "x": 3.0 + r * np.cos(a), "y": -4.0 + r * np.sin(a), "psi": psi, "beta": beta,
         "e_d_true": np.zeros(n), "e_d": np.full(n, -offset), "e_phi": psi + beta - (a + np.pi / 2)}
    c["e_d"][: n // 2] = c["e_phi"][: n // 2] = np.nan
    return c, {"follows_path": follows, "path": "excite manoeuvre"}


def test_the_controllers_reference_points_lie_on_its_path():
    """controller_reference puts each logged row's reference point on the circle the controller followed
    (independent: the circle's centre and radius), and nowhere where it followed none."""
    c, _ = circle_run()
    x, y = plots.controller_reference(c)
    on = np.isfinite(c["e_d"])
    np.testing.assert_allclose(np.hypot(x[on] - 3.0, y[on] + 4.0), 25.0, atol=1e-9)
    assert not np.isfinite(x[~on]).any()


def test_a_run_off_its_path_draws_no_path_and_no_e_d_against_it(tmp_path, monkeypatch):
    """follows_path false (excite): path.png's reference is the controller's, per window (a window with none draws
    none), never path.csv's geometry; errors.png has no e_d_true panel."""
    c, m = circle_run()
    geometry = {"x": np.array([500.0, 600.0]), "y": np.array([500.0, 600.0])}  # the config's path: far away
    saved = captured_figure(monkeypatch)
    plots.plot_path(c, geometry, tmp_path, "excite manoeuvre on nominal", m)
    plots.plot_errors(c, tmp_path, "t", m)
    axes = saved["path.png"].axes
    refs = [next(ln for ln in ax.get_lines() if ln.get_linestyle() == "--") for ax in axes]
    for ref in refs:
        xs = np.asarray(ref.get_xdata(), dtype=float)
        assert not np.any(xs >= 500.0)
    assert not np.isfinite(np.asarray(refs[1].get_xdata(), dtype=float)).any()  # the first window: nothing followed
    assert np.isfinite(np.asarray(refs[4].get_xdata(), dtype=float)).all()
    labels = [ax.get_ylabel() for ax in saved["errors.png"].axes]
    assert "e_d true [m]" not in labels and "e_d (controller) [m]" in labels
    c2, m2 = circle_run(follows=True)
    plots.plot_errors(c2, tmp_path, "t", m2)
    assert "e_d true [m]" in [ax.get_ylabel() for ax in saved["errors.png"].axes]


@pytest.mark.slow
def test_a_short_excite_run_is_titled_drawn_and_timed_as_what_it_drove(tmp_path):
    """A short excite schedule (15 s, then 12 s of held drift, paper car): the run's metrics name the manoeuvre, not
    circle30; the drift onset is commanded (beta_ref) and lies in the held drift, where beta has reached half of
    the drift asked with its sign; the reference drawn is the drift's circle, radius drift_radius (30 m)."""
    from driftlab.config import load_config
    from driftlab.excite import run_excite
    from driftlab.results import run_title

    cfg = load_config(None, ['controller.kind="excite"', "controller.settle_s=1", "controller.ramp_s=1",
                             "controller.steps=1", "controller.hold_s=1", "controller.drift_s=12"])
    r = run_excite(cfg)
    c, m = r.columns, r.metrics
    assert m["status"] == "ok" and m["follows_path"] is False and "circle30" not in run_title(m, r.config)
    drift = c["excite_phase"] == 3
    t_drift = c["t"][np.argmax(drift)]
    assert t_drift == pytest.approx(15.0)
    onset = m["drift_onset_time"]
    k = int(np.searchsorted(c["t"], onset))
    assert m["drift_onset_rule"] == "commanded" and t_drift <= onset < c["t"][-1]
    assert c["beta"][k] < 0 and abs(c["beta"][k]) >= 0.5 * np.radians(30.0) * 0.999
    assert abs(c["beta"][k - 1]) < 0.5 * abs(c["beta_ref"][k - 1]) or not np.isfinite(c["beta_ref"][k - 1])
    x, y = plots.controller_reference(c)
    xd, yd = x[drift], y[drift]
    A = np.c_[2 * xd, 2 * yd, np.ones(len(xd))]
    cx, cy, k0 = np.linalg.lstsq(A, xd ** 2 + yd ** 2, rcond=None)[0]
    np.testing.assert_allclose(np.hypot(xd - cx, yd - cy), 30.0, atol=1e-6)
    assert not np.isfinite(x[~drift]).any()


# --- item 15: the summary says what is true; sections at the path's own scale ----------------------------------

def stadium(tmp_path, scale=1.0, name="stadium.csv"):
    """A closed stadium: two straights of 4 m and two half circles of radius 1.2 m (the new user's rcoval), every
    length times ``scale``; waypoints 0.2 m apart (times ``scale``)."""
    r, ls, step = 1.2 * scale, 4.0 * scale, 0.2 * scale
    pts = [(x, 0.0) for x in np.arange(0.0, ls, step)]
    pts += [(ls + r * np.sin(a), r - r * np.cos(a)) for a in np.arange(0.0, np.pi, step / r)]
    pts += [(x, 2 * r) for x in np.arange(ls, 0.0, -step)]
    pts += [(-r * np.sin(a), r + r * np.cos(a)) for a in np.arange(0.0, np.pi, step / r)]
    f = tmp_path / name
    f.write_text("x,y\n" + "".join(f"{x:.6f},{y:.6f}\n" for x, y in pts))
    return str(f)


def test_a_small_tracks_straights_are_straights_and_its_sections_are_the_large_ones_scaled(tmp_path):
    """The 1/25-scale stadium (4 m straights, R 1.2 m) cut for a 1/25-scale car has the sections of the same
    stadium at 25 times the size (100 m straights, R 30 m) cut for the paper's car: two straights of about 4 m
    and two left curves, each boundary the large one's over 25; the paper car's thresholds on the small one make
    its straights curves."""
    from driftlab.paths import make_path
    from driftlab.paths.metrics import sections

    small_path = make_path({"kind": "waypoints", "file": stadium(tmp_path), "min_radius": 0.5})
    small = sections(small_path, scale=1 / 25)
    assert len(sections(small_path)) != len(small)
    large = sections(make_path({"kind": "waypoints", "file": stadium(tmp_path, 25.0, "large.csv")}))
    kinds = [(s["kind"], s["turn"]) for s in small]
    assert kinds == [(s["kind"], s["turn"]) for s in large]
    straights = [s for s in small if s["kind"] == "straight"]
    assert len(straights) == 2 and {s["turn"] for s in small if s["kind"] == "curve"} == {"left"}
    for s in straights:
        assert 3.0 < s["s_end"] - s["s_start"] <= 4.0 + 0.2  # the spline eases into the corners
    for a, b in zip(small, large):
        assert a["s_end"] == pytest.approx(b["s_end"] / 25.0, abs=0.05)


@pytest.mark.parametrize("value, tol", [(2.04, 2.0), (1.96, 2.0), (2.0004, 2.0), (2.6, 2.0), (-2.04, 2.0), (0.3, 2.0)])
def test_a_printed_error_is_on_the_side_of_the_tolerance_it_is_on(value, tol):
    """The value printed against a tolerance reads right: as printed, its magnitude is beyond the tolerance
    exactly when it is."""
    from driftlab.cli.run import _deg_against

    shown = _deg_against(value, tol, signed=value < 0)
    assert (abs(float(shown)) > tol) == (abs(value) > tol)
    assert abs(float(shown) - value) <= 0.05 + 1e-12


def held_metrics(**kw) -> dict:
    m = {"steady_window_s": 20.0, "duration": 40.0, "steady_state_exists": False,
         "steady_state_missing": "the path's curvature varies over it", "steady_sideslip_deg": -25.0,
         "steady_yaw_rate": 0.37, "steady_speed": 9.5, "steady_state_lateral_error": 0.01,
         "mean_abs_beta_error_deg": 2.6, "mean_abs_beta_error_outside_reversals_deg": 2.04,
         "steady_beta_error_deg": 0.5, "beta_ref_hold_measure": "mean_abs_beta_error_outside_reversals_deg",
         "beta_ref_held": False, "beta_ref_hold_tolerance_deg": 2.0, "steady_beta_ref_deg": -30.0}
    return {**m, **kw}


def test_the_summary_and_the_warning_name_one_quantity_with_one_value():
    """rcoval's case: the summary and the warning print the same named quantity (the one beta_ref_held was judged
    on), unsigned as a mean |error|, with the digits that put 2.04 beyond 2; the warning defines it."""
    from driftlab.cli.run import _hold_warning, _state_summary

    m = held_metrics()
    line, warning = _state_summary(m, 20.0), _hold_warning(m)
    quantity = "mean|beta - beta_ref| outside reversals 2.04 deg"
    assert quantity in line and quantity in warning and "2.6" not in line and "+2" not in warning
    assert "the mean of |beta - beta_ref| over the run" in warning and "2 deg tolerance" in warning
    assert _hold_warning(held_metrics(beta_ref_held=True)) is None


def test_a_run_not_longer_than_the_steady_window_says_so_and_gives_its_averages():
    """A 10 s run on a constant circle whose beta_ref ramps at the start: the message says the window is the
    whole run, start included, names what varies and gives metrics.json's steady values, not 'the last 20 s'."""
    from driftlab.cli.run import _state_summary

    m = held_metrics(steady_window_s=10.0, duration=10.0, steady_state_missing="beta_ref varies over it")
    line = _state_summary(m, 20.0)
    assert "last" not in line and "whole 10 s run, start included" in line and "beta_ref varies" in line
    assert "beta -25.0 deg" in line and "v 9.50 m/s" in line
    steady = _state_summary(held_metrics(steady_window_s=10.0, duration=10.0, steady_state_exists=True,
                                         beta_ref_hold_measure="steady_beta_error_deg"), 20.0)
    assert steady.startswith("steady (the whole 10 s run, start included)") and "beta - beta_ref +0.5 deg" in steady
