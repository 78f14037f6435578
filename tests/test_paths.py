"""Reference paths: start pose, curvature law, heading = integral of curvature, unit speed, projection."""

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
    pr = circle.project(0.0, 0.0, L - 0.3)
    assert pr.s == pytest.approx(L, abs=1e-9)
    assert pr.psi_r == pytest.approx(2 * math.pi, abs=1e-12)
