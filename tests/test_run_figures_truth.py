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
