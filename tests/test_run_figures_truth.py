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
