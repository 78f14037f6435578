"""Trial 3, items 4 and 13: a spline path from (x, y) arrays, with the waypoint file's checks (one owner)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from driftlab.errors import DriftlabInputError
from driftlab.paths import path_from_points
from driftlab.paths.waypoints import load_waypoint_path

R, N = 30.0, 60


def _circle(n=N, r=R):
    t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return r * np.cos(t), r * np.sin(t)


def test_a_circle_through_points_has_the_circle_s_length_and_curvature():
    """Closed form: a periodic cubic spline through 60 points of a circle of 30 m is within 1e-5 of 2 pi R long,
    and its curvature within 1e-3 of 1 / R everywhere (its heading starts along the circle's tangent)."""
    x, y = _circle()
    path = path_from_points(x, y, closed=True)
    assert path.closed and path.length == pytest.approx(2 * math.pi * R, rel=1e-5)
    k = path.kappa_table(np.linspace(0.0, path.length, 400))
    assert np.max(np.abs(k * R - 1.0)) < 1e-3
    assert path.point(0.0).psi_r == pytest.approx(math.pi / 2, abs=1e-4)
    assert path_from_points(np.column_stack((x, y))).length == path.length  # (N, 2) and "auto" closing alike


def test_arrays_and_a_csv_of_the_same_points_give_the_same_path(tmp_path):
    x, y = _circle()
    v = 10.0 + np.sin(np.linspace(0.0, 2 * math.pi, N, endpoint=False))
    beta = np.full(N, -25.0)
    f = tmp_path / "c.csv"
    rows = zip(x.tolist(), y.tolist(), v.tolist(), beta.tolist())
    f.write_text("x,y,v,beta\n" + "".join(f"{a!r},{b!r},{c!r},{d!r}\n" for a, b, c, d in rows))
    a, b = path_from_points(x, y, v=v, beta=beta), load_waypoint_path(f)
    s = np.linspace(0.0, a.length, 50)
    assert a.length == b.length and np.array_equal(a.kappa_table(s), b.kappa_table(s))
    assert a.given_v_ref(a.waypoint_s[7]) == pytest.approx(v[7], abs=1e-12)
    assert a.beta_star(a.waypoint_s[3]) == pytest.approx(math.radians(-25.0))


def test_a_repeated_closing_point_is_dropped():
    x, y = _circle()
    closed_twice = path_from_points(np.r_[x, x[0]], np.r_[y, y[0]])
    assert closed_twice.closed and closed_twice.length == path_from_points(x, y).length


def _bad(x, y=None, **kw):
    with pytest.raises(DriftlabInputError) as got:
        path_from_points(x, y, **kw)
    msg = str(got.value)
    assert "\n" not in msg and msg.startswith("path_from_points: ")
    return msg


def test_bad_points_are_refused_with_one_line_each():
    x, y = _circle()
    xn = x.copy()
    xn[7] = np.nan
    assert _bad(xn, y) == "path_from_points: point 7: x = nan is not a finite number"
    yi = y.copy()
    yi[2] = np.inf
    assert "point 2: y = inf is not a finite number" in _bad(x, yi)
    assert "got shape (2, 60) (transpose it: xy.T)" in _bad(np.vstack((x, y)))
    assert "3 waypoint(s); at least 4 are needed" in _bad(x[:3], y[:3])
    assert "point 5: repeats the waypoint before it" in _bad(np.r_[x[:5], x[4:]], np.r_[y[:5], y[4:]])
    assert "x and y must be 1-D of the same length" in _bad(x, y[:-1])
    assert "must be numbers" in _bad(["a"] * 5, [1.0] * 5)
    assert "v must hold one value per point (60)" in _bad(x, y, v=[10.0] * 3)
    assert "point 0: v = -1 m/s must be > 0" in _bad(x, y, v=-np.ones(N))
    assert "point 0: beta = 90 deg must be within +-60" in _bad(x, y, beta=np.full(N, 90.0))
    assert "closed must be True, False or 'auto'" in _bad(x, y, closed="yes")
    assert "beyond a 100 km box" in _bad(x * 1e5, y)
    assert "tighter than path.min_radius = 3 m" in _bad(*_circle(8, 1.0))


def test_a_nan_waypoint_no_longer_kills_the_interpreter():
    """The trial's exit 139 (a segfault in the spline fit): both constructors now refuse it with one line."""
    code = ("import numpy as np\n"
            "from driftlab.errors import DriftlabInputError\n"
            "from driftlab.paths import path_from_points\n"
            "from driftlab.paths.waypoints import SplinePath\n"
            "t = np.linspace(0, 6.2, 60); xy = np.column_stack((30 * np.cos(t), 30 * np.sin(t))); xy[7, 0] = np.nan\n"
            "for make in (lambda: SplinePath('t', xy, True), lambda: path_from_points(xy)):\n"
            "    try:\n"
            "        make()\n"
            "    except DriftlabInputError as exc:\n"
            "        print(exc)\n")
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert got.returncode == 0, got.stderr
    lines = got.stdout.splitlines()
    assert len(lines) == 2 and "must be finite" in lines[0] and "point 7: x = nan" in lines[1]
