"""Waypoint paths: the spline reproduces a sampled circle, speed profile, closed/open, bad files refused
with the row named; the shipped sample track against its design."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.errors import DriftlabInputError
from driftlab.paths import SAMPLE_TRACK, make_path, path_table, sections
from driftlab.paths.sample_track import TRANSITION, design, free_straights, pieces


def write_csv(tmp_path, rows, header="x,y", name="wp.csv", pre=()):
    f = tmp_path / name
    f.write_text("\n".join([*pre, header, *(",".join(str(v) for v in r) for r in rows)]) + "\n", encoding="utf-8")
    return f


def circle_rows(R=25.0, n=48, start=0.0, stop=2 * math.pi, repeat_first=True):
    th = np.linspace(start, stop, n + 1 if repeat_first else n, endpoint=repeat_first)
    return [(R * math.sin(t), R * (1 - math.cos(t))) for t in th]


def waypoints(f, **kw):
    return make_path({"kind": "waypoints", "file": str(f), **kw})


@pytest.mark.parametrize("repeat_first", [True, False])
def test_spline_reproduces_a_sampled_circle(tmp_path, repeat_first):
    """48 points on a circle of 25 m: closed (the ends meet), curvature within 1 % of 1/R everywhere,
    heading s/R, lap length 2 pi R, positions on the circle."""
    R = 25.0
    path = waypoints(write_csv(tmp_path, circle_rows(R, repeat_first=repeat_first)))
    assert path.closed
    assert path.length == pytest.approx(2 * math.pi * R, rel=1e-4)
    assert path.turn_per_lap == pytest.approx(2 * math.pi)
    s = np.linspace(0, 2 * path.length, 1001)
    k = np.array([path.kappa(si) for si in s])
    np.testing.assert_allclose(k, 1 / R, rtol=0.01)
    for si in s[::20]:
        p = path.point(si)
        assert math.hypot(p.x, p.y - R) == pytest.approx(R, abs=2e-3)
        assert p.psi_r == pytest.approx(si / R, abs=2e-4)  # unwrapped over two laps
        assert p.kappa_r == path.kappa(si)


def test_spline_is_parametrised_by_arc_length(tmp_path):
    path = make_path("track")
    h = 1e-3
    for s in np.linspace(1.0, path.length - 1.0, 120):
        a, b = path.point(s - h), path.point(s + h)
        dx, dy = (b.x - a.x) / (2 * h), (b.y - a.y) / (2 * h)
        assert math.hypot(dx, dy) == pytest.approx(1.0, abs=1e-5)
        assert math.atan2(dy, dx) == pytest.approx(math.remainder(path.point(s).psi_r, 2 * math.pi), abs=1e-5)
        # curvature is the derivative of the heading
        dpsi = (b.psi_r - a.psi_r) / (2 * h)
        assert dpsi == pytest.approx(path.kappa(s), abs=1e-4)


def test_open_arc_is_open_and_continues_straight(tmp_path):
    R = 30.0
    path = waypoints(write_csv(tmp_path, circle_rows(R, n=20, stop=math.pi / 2)))
    assert not path.closed
    assert path.length == pytest.approx(R * math.pi / 2, rel=1e-4)
    mid = np.linspace(0.2, 0.8, 31) * path.length  # away from the free ends of the spline
    np.testing.assert_allclose([path.kappa(s) for s in mid], 1 / R, rtol=0.01)
    e = path.point(path.length)
    p = path.point(path.length + 5.0)
    assert (p.x, p.y, p.kappa_r) == pytest.approx((e.x + 5 * math.cos(e.psi_r), e.y + 5 * math.sin(e.psi_r), 0.0))
    ahead = path.kappa_ahead(path.length - 5.0, [0.0, 4.0, 6.0, 20.0])
    np.testing.assert_allclose(ahead, [path.kappa(path.length - 5.0), path.kappa(path.length - 1.0), 0.0, 0.0], rtol=1e-12)
    # forced open, a sampled full circle is an open path ending one spacing short of its start
    full = waypoints(write_csv(tmp_path, circle_rows(R, n=20, repeat_first=False)), closed="open")
    assert not full.closed and full.length == pytest.approx(2 * math.pi * R * 19 / 20, rel=1e-3)


def test_speed_column_gives_v_ref(tmp_path):
    rows = [(x, y, 8.0 + 0.1 * i) for i, (x, y) in enumerate(circle_rows(25.0, n=40, repeat_first=False))]
    path = waypoints(write_csv(tmp_path, rows, header="x,y,v"))
    assert path.closed
    for i in (0, 7, 39):
        assert path.v_ref(path.waypoint_s[i]) == pytest.approx(8.0 + 0.1 * i)
    half = 0.5 * (path.waypoint_s[3] + path.waypoint_s[4])
    assert path.v_ref(half) == pytest.approx(8.35)
    # closed: the last waypoint's speed runs back into the first's over the closing interval, then laps
    tail = 0.5 * (path.waypoint_s[39] + path.length)
    assert path.v_ref(tail) == pytest.approx(0.5 * (11.9 + 8.0))
    assert path.v_ref(path.length + path.waypoint_s[5]) == pytest.approx(8.5)
    ahead = path.v_ref_ahead(path.waypoint_s[3], [0.0, half - path.waypoint_s[3]])
    np.testing.assert_allclose(ahead, [8.3, 8.35])
    tab = path_table(path, n=50)
    np.testing.assert_allclose(tab["v_ref"], [path.v_ref(s) for s in tab["s"]])


def test_smoothing_removes_survey_noise(tmp_path):
    R, rng = 25.0, np.random.default_rng(0)
    rows = [(x + rng.normal(0, 0.02), y + rng.normal(0, 0.02)) for x, y in circle_rows(R, n=100, repeat_first=False)]
    f = write_csv(tmp_path, rows)
    s = np.linspace(0, 2 * math.pi * R, 500, endpoint=False)
    raw = waypoints(f)
    smooth = waypoints(f, smoothing=0.03)
    err_raw = np.max(np.abs(np.array([raw.kappa(si) for si in s]) * R - 1))
    err_smooth = np.max(np.abs(np.array([smooth.kappa(si) for si in s]) * R - 1))
    assert err_smooth < 0.1 < err_raw


def one_line_error(f, match, **kw):
    with pytest.raises(DriftlabInputError, match=match) as exc:
        waypoints(f, **kw)
    assert "\n" not in str(exc.value) and str(f) in str(exc.value)


def test_bad_files_are_refused_naming_the_row(tmp_path):
    good = circle_rows(25.0, n=12, repeat_first=False)
    one_line_error(write_csv(tmp_path, good[:3]), "3 waypoint\\(s\\); at least 4")
    rows = list(good)
    rows[2] = (float("nan"), rows[2][1])
    one_line_error(write_csv(tmp_path, rows, pre=["# a comment"]), r"row 3 \(line 5\): x = nan is not a finite number")
    rows = list(good)
    rows[4] = rows[3]
    one_line_error(write_csv(tmp_path, rows), r"row 5 \(line 6\): repeats the waypoint before it")
    rows = [(float(i), 0.0) for i in range(10)]
    rows[5] = (5.0, 1.5)  # a kink no car turns: radius well under a metre
    one_line_error(write_csv(tmp_path, rows), r"row 6 \(line 7\): the spline turns at radius .* tighter than path.min_radius = 3 m")
    one_line_error(write_csv(tmp_path, good, header="east,north"), "line 1: the header must name the columns x,y")
    rows = [list(r) for r in good]
    rows[6][1] = "abc"
    one_line_error(write_csv(tmp_path, rows), r"row 7 \(line 8\): y = 'abc' is not a number")
    one_line_error(write_csv(tmp_path, [(x, y, 10.0 - 2 * i) for i, (x, y) in enumerate(good)], header="x,y,v"),
                   r"row 6 \(line 7\): v = 0 m/s must be > 0")
    one_line_error(write_csv(tmp_path, [(1.0, 2.0, 3.0)] + good[1:]), r"row 1 \(line 2\): 3 values, the header names 2")
    one_line_error(tmp_path / "missing.csv", "not found")


def test_sample_track_follows_its_design():
    """src/driftlab/data/track.csv (waypoints every 2.5 m, to the mm) through the spline: closed, one turn a lap,
    the lap length and the curvature of the design, its sections in the designed order."""
    track, plan = make_path("track"), design()
    assert SAMPLE_TRACK.is_file() and track.closed and track.turn_per_lap == pytest.approx(2 * math.pi)
    assert track.length == pytest.approx(plan.length, rel=1e-4)
    s = np.linspace(0, plan.length, 2000, endpoint=False)
    k_design = np.array([plan.kappa(si) for si in s])
    k_track = track.kappa_ahead(0.0, s * track.length / plan.length)
    assert np.max(np.abs(k_track - k_design)) < 0.002  # 1/m; 1/500 against corners of 1/20 and 1/40
    secs = sections(track)
    got = [(x["kind"], x["turn"]) for x in secs]
    S, L, Rt = ("straight", None), ("curve", "left"), ("curve", "right")
    assert got == [S, L, S, L, S, L, Rt, L, S, L, S]
    assert [round(1 / x["max_abs_kappa"]) for x in secs if x["kind"] == "curve"] == pytest.approx(
        [20, 20, 40, 40, 40, 40], rel=0.05)
    # section boundaries lie within the design's curvature ramps (centred on the joints of its pieces)
    joints = np.cumsum([p[1] for p in pieces(*free_straights())])[:-1]
    for sec in secs[1:]:
        assert np.min(np.abs(joints - sec["s_start"])) <= TRANSITION / 2


def test_sample_track_closes_and_has_positive_straights():
    a, b = free_straights()
    assert a > 2 * TRANSITION and b > 2 * TRANSITION
    plan = design()
    end = plan.point(plan.length - 1e-9)
    assert math.hypot(end.x, end.y) < 1e-6


def test_a_run_past_an_open_paths_end_says_how_far(tmp_path):
    """An open path continues straight past its end; the metrics say how far the run went there."""
    from driftlab.config import load_config
    from driftlab.sim import simulate

    f = tmp_path / "open.csv"
    f.write_text("x,y\n0,0\n10,0\n20,1\n30,3\n40,6\n")
    cfg = load_config(None, ['path.kind="waypoints"', f'path.file="{f}"'])
    r = simulate(cfg, 6.0, progress=False, prediction_times=())
    past = r.metrics["past_path_end_m"]
    assert past == pytest.approx(max(0.0, r["s_true"].max() - r.path.length))
    assert past > 10.0  # about 60 m driven on a path of about 41 m
    closed = simulate(load_config(None), 1.0, progress=False, prediction_times=())
    assert "past_path_end_m" not in closed.metrics
