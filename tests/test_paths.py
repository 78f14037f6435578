"""Reference paths: start pose, curvature law, heading = integral of curvature, unit speed, projection,
laps, the clockwise mirror, the curvature preview, the sampled table."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from driftlab.paths import make_path

K0, K1, S1 = 1 / 30, 1 / 18, 240.0


def psi_closed(s):
    """Integral of the spiral's curvature from 0 to s."""
    if s <= S1:
        return K0 * s + 0.5 * (K1 - K0) / S1 * s * s
    return K0 * S1 + 0.5 * (K1 - K0) * S1 + K1 * (s - S1)


@pytest.fixture(scope="module")
def spiral():
    return make_path("spiral")


@pytest.fixture(scope="module")
def circle():
    return make_path("circle30")


@pytest.mark.parametrize("name", ["circle30", "spiral"])
def test_start_at_origin_heading_plus_x(name):
    p = make_path(name).point(0.0)
    assert (p.x, p.y, p.psi_r) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert p.kappa_r > 0  # turning left (counter-clockwise)


def test_spiral_curvature_law(spiral):
    s = np.linspace(0, S1, 97)
    k = np.array([spiral.kappa(si) for si in s])
    assert k[0] == pytest.approx(K0) and k[-1] == pytest.approx(K1)
    slope, icpt = np.polyfit(s, k, 1)
    np.testing.assert_allclose(k, icpt + slope * s, atol=1e-14)
    assert slope == pytest.approx((K1 - K0) / S1, rel=1e-10)
    for si in (240.0, 300.0, 1000.0, 2000.0):
        assert spiral.kappa(si) == pytest.approx(K1)
        assert spiral.point(si).kappa_r == pytest.approx(K1)


def test_spiral_heading_is_integral_of_curvature(spiral):
    for s in np.concatenate((np.linspace(0, 600, 241), [S1 - 1e-3, S1, S1 + 1e-3, 1234.567, 2200.0], np.random.default_rng(1).uniform(0, 2240, 50))):
        assert spiral.point(s).psi_r == pytest.approx(psi_closed(s), abs=1e-9)


def test_circle_heading_and_radius(circle):
    for s in np.linspace(0, 500, 101):
        p = circle.point(s)
        assert p.psi_r == pytest.approx(s / 30.0, abs=1e-12)
        assert math.hypot(p.x, p.y - 30.0) == pytest.approx(30.0, abs=1e-9)


@pytest.mark.parametrize("name", ["circle30", "spiral"])
def test_unit_speed_and_tangent_matches_heading(name):
    path = make_path(name)
    h = 1e-3
    for s in np.linspace(0.5, 600, 150):
        a, b = path.point(s - h), path.point(s + h)
        dx, dy = (b.x - a.x) / (2 * h), (b.y - a.y) / (2 * h)
        assert math.hypot(dx, dy) == pytest.approx(1.0, abs=2e-6)
        assert math.atan2(dy, dx) == pytest.approx(math.atan2(math.sin(path.point(s).psi_r), math.cos(path.point(s).psi_r)), abs=1e-5)
    # Coarser chords: chord length 2 R sin(ds/(2R)) ~ ds for a curve of unit speed; positions are consistent globally.
    pts = [path.point(s) for s in np.arange(0.0, 600.0, 0.5)]
    xy = np.array([(p.x, p.y) for p in pts])
    chord = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    np.testing.assert_allclose(chord, 0.5, rtol=2e-4)


def test_spiral_position_integrates_heading(spiral):
    """x(s), y(s) equal the integrals of cos psi, sin psi of the closed-form heading (fine quadrature)."""
    from scipy.integrate import quad

    for s_end in (50.0, 239.0, 400.0, 500.0):
        x = quad(lambda t: math.cos(psi_closed(t)), 0, s_end, limit=400, points=[S1] if s_end > S1 else None)[0]
        y = quad(lambda t: math.sin(psi_closed(t)), 0, s_end, limit=400, points=[S1] if s_end > S1 else None)[0]
        p = spiral.point(s_end)
        assert (p.x, p.y) == pytest.approx((x, y), abs=1e-3)


def offset(path, s, e):
    p = path.point(s)
    return p.x - e * math.sin(p.psi_r), p.y + e * math.cos(p.psi_r)


@settings(max_examples=150, deadline=None)
@given(name=st.sampled_from(["circle30", "spiral"]), s=st.floats(1.0, 700.0), e=st.floats(-5.0, 5.0),
       guess=st.floats(-1.5, 1.5))
def test_projection_of_normal_offset(name, s, e, guess):
    path = make_path(name)
    x, y = offset(path, s, e)
    pr = path.project(x, y, s + guess)
    assert pr.e_d == pytest.approx(e, abs=1e-6)
    assert pr.s == pytest.approx(s, abs=1e-6)
    assert pr.kappa_r == pytest.approx(path.kappa(s), abs=1e-9)
    assert pr.psi_r == pytest.approx(path.point(s).psi_r, abs=1e-6)


def test_projection_positive_left():
    """A point inside the CCW turn (to the left of the direction of travel) has e_d > 0."""
    for name in ("circle30", "spiral"):
        path = make_path(name)
        assert path.project(0.0, 1.0, 0.0).e_d == pytest.approx(1.0, abs=1e-9)
        assert path.project(0.0, -1.0, 0.0).e_d == pytest.approx(-1.0, abs=1e-9)


@pytest.mark.parametrize("name", ["circle30", "spiral"])
def test_projection_of_own_points(name):
    path = make_path(name)
    s_prev = 0.0
    for s in np.arange(0.0, 900.0, 0.5):  # several laps of the circle; spiral well past 240 m
        p = path.point(s)
        pr = path.project(p.x, p.y, s_prev)  # follow the path as it is driven
        assert abs(pr.e_d) < 1e-7
        assert pr.s == pytest.approx(s, abs=1e-6)
        s_prev = pr.s


def test_circle_projection_tracks_laps(circle):
    """After a lap the projection keeps counting arc length instead of jumping back to 0."""
    L = 2 * math.pi * 30.0
    assert circle.closed and circle.length == pytest.approx(L)
    pr = circle.project(0.0, 0.0, L - 0.3)
    assert pr.s == pytest.approx(L, abs=1e-9)
    assert pr.psi_r == pytest.approx(2 * math.pi, abs=1e-12)


@pytest.mark.parametrize("radius", [5.0, 20.0, 40.0, 250.0])
def test_circle_radius_param(radius):
    path = make_path({"kind": "circle", "radius": radius})
    assert path.name == f"circle{radius:g}"
    assert path.length == pytest.approx(2 * math.pi * radius)
    for s in np.linspace(0, 3 * path.length, 37):
        p = path.point(s)
        assert math.hypot(p.x, p.y - radius) == pytest.approx(radius, rel=1e-12)
        assert p.psi_r == pytest.approx(s / radius, rel=1e-12, abs=1e-12)
        assert p.kappa_r == path.kappa(s) == pytest.approx(1 / radius)


PATH_TABLES = {
    "circle20": {"kind": "circle", "radius": 20.0},
    "spiral": {"kind": "spiral"},
    "clothoid": {"kind": "clothoid", "radius_start": 0.0, "radius_end": 25.0, "length": 80.0},
    "clothoid-open": {"kind": "clothoid", "radius_start": 50.0, "radius_end": 15.0, "length": 60.0, "hold": False},
    "figure8": {"kind": "figure8", "radius": 20.0},
}


@pytest.mark.parametrize("name", [n for n in PATH_TABLES if n != "spiral"])  # the paper's spiral has no direction
def test_cw_is_the_mirror_of_ccw(name):
    """direction = "cw" reflects the path in its start tangent: y, heading, curvature and e_d change sign;
    arc length (and so the projection's s) is unchanged."""
    ccw = make_path(PATH_TABLES[name])
    cw = make_path({**PATH_TABLES[name], "direction": "cw"})
    rng = np.random.default_rng(3)
    for s in rng.uniform(0, 400, 40):
        a, b = ccw.point(s), cw.point(s)
        assert (b.x, b.y, b.psi_r, b.kappa_r) == pytest.approx((a.x, -a.y, -a.psi_r, -a.kappa_r), abs=1e-12)
        assert cw.kappa(s) == -ccw.kappa(s)
        x, y = offset(ccw, s, 0.7)
        pa, pb = ccw.project(x, y, s + 0.4), cw.project(x, -y, s + 0.4)
        assert (pb.s, pb.e_d, pb.psi_r, pb.kappa_r) == pytest.approx((pa.s, -pa.e_d, -pa.psi_r, -pa.kappa_r), abs=1e-9)
    assert cw.point(1.0).kappa_r < 0 < ccw.point(1.0).kappa_r
    assert cw.closed == ccw.closed and cw.length == ccw.length


@pytest.mark.parametrize("name", [*PATH_TABLES, "track"])
def test_kappa_ahead_is_kappa_at_the_offsets(name):
    path = make_path(PATH_TABLES.get(name, name))
    ds = np.linspace(0.0, 15.0, 31)
    for s in (0.0, 37.3, 125.0, 240.0, 450.0, 600.0):
        got = path.kappa_ahead(s, ds)
        assert got.shape == ds.shape
        np.testing.assert_allclose(got, [path.kappa(s + d) for d in ds], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got, [path.point(s + d).kappa_r for d in ds], rtol=1e-12, atol=1e-15)
    assert path.v_ref(10.0) is None and path.v_ref_ahead(10.0, ds) is None


@pytest.mark.parametrize("name", ["circle20", "figure8"])
def test_laps_continue_s_and_heading(name):
    """Driving a closed path for 2.5 laps, projecting each point from the previous s: s grows with no jump,
    and the heading keeps unwrapping (2 pi a lap on the circle, 0 on the figure-8)."""
    path = make_path(PATH_TABLES[name])
    L = path.length
    assert path.closed
    s_prev, psi_prev = 0.0, 0.0
    for s in np.arange(0.0, 2.5 * L, 0.5):
        x, y = offset(path, s, 0.8)
        pr = path.project(x, y, s_prev)
        assert pr.s == pytest.approx(s, abs=1e-6)
        assert pr.e_d == pytest.approx(0.8, abs=1e-6)
        assert abs(pr.psi_r - psi_prev) < 0.5 * 0.06  # |kappa| ds at most: no 2 pi jump at a lap
        s_prev, psi_prev = pr.s, pr.psi_r
    for s in (3.0, 100.0, L - 1e-6):
        a, b = path.point(s), path.point(s + L)
        assert (b.x, b.y, b.kappa_r) == pytest.approx((a.x, a.y, a.kappa_r), abs=1e-9)
    turn = path.point(L).psi_r - path.point(0.0).psi_r
    assert turn == pytest.approx(2 * math.pi if name == "circle20" else 0.0, abs=1e-9)


def test_open_finite_path_continues_straight():
    """Past the end of an open path (clothoid without hold) the path is the end tangent's straight."""
    path = make_path(PATH_TABLES["clothoid-open"])
    assert not path.closed and path.length == 60.0
    e = path.point(60.0)
    for h in (0.5, 10.0, 50.0):
        p = path.point(60.0 + h)
        assert (p.x, p.y, p.psi_r, p.kappa_r) == pytest.approx(
            (e.x + h * math.cos(e.psi_r), e.y + h * math.sin(e.psi_r), e.psi_r, 0.0), abs=1e-12)
        x, y = offset(path, 60.0 + h, -1.0)
        assert path.project(x, y, 60.0 + h - 0.5).s == pytest.approx(60.0 + h, abs=1e-8)


@pytest.mark.parametrize("name", ["circle30", "spiral", "figure8"])
def test_path_table_samples_the_path(name):
    from driftlab.paths import PATH_COLUMNS, path_table

    path = make_path(name)
    tab = path_table(path, s_max=400.0, n=501)
    assert tuple(tab) == PATH_COLUMNS and all(len(v) == 501 for v in tab.values())
    assert tab["s"][0] == 0.0 and np.all(np.diff(tab["s"]) > 0)
    for i in (0, 77, 500):
        p = path.point(tab["s"][i])
        assert (tab["x"][i], tab["y"][i], tab["psi_r"][i], tab["kappa_r"][i]) == (p.x, p.y, p.psi_r, p.kappa_r)
    assert np.all(np.isnan(tab["v_ref"]))
    if path.closed:  # one lap, which closes
        assert tab["s"][-1] == pytest.approx(path.length)
        assert (tab["x"][-1], tab["y"][-1]) == pytest.approx((tab["x"][0], tab["y"][0]), abs=1e-6)
    else:  # the spiral: what was driven and more, at least the ramp and one turn of its final circle
        assert tab["s"][-1] == pytest.approx(max(430.0, 240.0 + 2 * math.pi * 18.0))


def test_bad_kind_params_are_config_errors():
    from driftlab.errors import ConfigError

    with pytest.raises(ConfigError, match="path.radius_end = -2"):  # any radius > 0 is a car's of some scale
        make_path({"kind": "clothoid", "radius_end": -2.0})
    with pytest.raises(ConfigError, match="path.transition"):
        make_path({"kind": "figure8", "radius": 10.0, "transition": 12.0})
    with pytest.raises(ConfigError, match="path.direction"):
        make_path({"kind": "circle", "direction": "left"})
    with pytest.raises(ConfigError, match="path.file"):
        make_path({"kind": "waypoints"})


@pytest.mark.parametrize("name", ["spiral", "figure8", "clothoid", "track"])
def test_compiled_projection_is_the_nearest_point_of_a_dense_sampling(name):
    """The compiled projection of a tabulated path (the sample track's design for ``track``) against brute force:
    the point of the path, sampled every millimetre within 4 m of the answer, nearest to (x, y)."""
    from driftlab.paths.sample_track import design

    path = design() if name == "track" else make_path(name)
    rng = np.random.default_rng(7)
    for s in rng.uniform(1.0, 0.95 * path.extent(600.0), 12):
        e = rng.uniform(-3.0, 3.0)
        x, y = offset(path, s, e)
        pr = path.project(x, y, s + rng.uniform(-1.0, 1.0))
        grid = np.arange(pr.s - 4.0, pr.s + 4.0, 1e-3)
        pts = [path.point(si) for si in grid]
        dist = np.hypot(np.array([p.x for p in pts]) - x, np.array([p.y for p in pts]) - y)
        best = int(np.argmin(dist))
        assert 0 < best < len(grid) - 1  # a minimum inside the window, not at its edge
        assert pr.s == pytest.approx(grid[best], abs=1e-3)
        assert abs(pr.e_d) == pytest.approx(dist[best], abs=1e-6)
        assert pr.kappa_r == pytest.approx(path.kappa(pr.s), abs=1e-15)


def test_tabulated_curvature_is_the_law_between_grid_points():
    """The clothoid's curvature read from its table (linear interpolation) equals its law anywhere, knots or not."""
    k0, k1, length = 0.0, 1.0 / 20.0, 100.0  # the clothoid kind's defaults: a straight ramped to R 20 m, then held
    path = make_path("clothoid")
    s = np.concatenate((np.random.default_rng(3).uniform(0.0, 150.0, 500), [0.0, 0.05, 99.99, 100.0, 100.01]))
    law = k0 + (k1 - k0) * np.clip(s / length, 0.0, 1.0)
    np.testing.assert_allclose(path.kappa_ahead(0.0, s), law, rtol=0, atol=1e-15)
    np.testing.assert_allclose([path.kappa(si) for si in s], law, rtol=0, atol=1e-15)
