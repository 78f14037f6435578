"""The friction-limited speed profile of ``[path] speed = "auto"`` (docs/paths.md, eq. P1-P4; not in the paper)
against closed forms: the circle's sqrt(c mu g R), the braking and drive envelopes on a straight by brute force,
and the friction circle on a path of varying curvature."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.errors import ConfigError
from driftlab.paths import make_path
from driftlab.paths.speed import G, friction_limited


def straight_csv(tmp_path, v: list[float], step: float = 5.0):
    f = tmp_path / "straight.csv"
    f.write_text("x,y,v\n" + "".join(f"{i * step},0,{vi}\n" for i, vi in enumerate(v)))
    return str(f)


@pytest.mark.parametrize("radius, mu, share", [(9.0, 1.0, 1.0), (30.0, 0.55, 0.8), (2.0, 0.9, 0.6)])
def test_a_circle_is_driven_at_the_lateral_limit_everywhere(radius, mu, share):
    p = make_path({"kind": "circle", "radius": radius, "speed": "auto", "speed_max": 50.0, "speed_mu": mu,
                   "speed_share": share})
    for s in np.linspace(0.0, 3 * p.length, 17):
        assert p.v_ref(s) == pytest.approx(math.sqrt(share * mu * G * radius), rel=1e-12)


def test_the_cap_wins_where_it_is_lower():
    p = make_path({"kind": "circle", "radius": 30.0, "speed": "auto", "speed_max": 8.0})
    assert p.v_ref(12.0) == 8.0


@pytest.mark.parametrize("a_drive, a_brake", [(0.0, 0.0), (3.0, 6.0)])
def test_on_a_straight_the_profile_is_the_constant_acceleration_envelope(tmp_path, a_drive, a_brake):
    v = [6.0] * 3 + [25.0] * 30 + [5.0] * 10  # slow start, a fast stretch, a slow end
    p = make_path({"kind": "waypoints", "file": straight_csv(tmp_path, v), "speed": "auto", "speed_mu": 0.8,
                   "speed_a_drive": a_drive, "speed_a_brake": a_brake})
    s = p.speed.s  # the plan's own grid: on a straight the passes are exact there (constant acceleration)
    cap = np.array([p.given_v_ref(x) for x in s])
    got = np.array([p.v_ref(x) for x in s])
    a_d, a_b = (a_drive or 0.8 * G), (a_brake or 0.8 * G)
    # the exact profile on a straight, by brute force: the drive envelope from every point behind (v^2 grows by
    # 2 a_drive per metre at most), the braking envelope from every point ahead
    fwd = np.array([np.sqrt(cap[: i + 1] ** 2 + 2.0 * a_d * (s[i] - s[: i + 1])).min() for i in range(len(s))])
    bwd = np.array([np.sqrt(cap[i:] ** 2 + 2.0 * a_b * (s[i:] - s[i])).min() for i in range(len(s))])
    np.testing.assert_allclose(got, np.minimum(fwd, bwd), rtol=1e-12)
    assert got.min() < 25.0 and got.max() > 20.0  # it drove, and braked, somewhere
    assert np.all(got <= cap + 1e-9)


def test_on_varying_curvature_the_friction_circle_holds_and_the_profile_is_tight():
    kappa = 1.0 / np.concatenate((np.full(200, 1e9), np.linspace(40.0, 8.0, 200), np.full(200, 8.0)))
    ds, a = 0.25, 0.9 * G
    v = friction_limited(kappa, np.full(len(kappa), 30.0), ds, a)
    ax = np.diff(v ** 2) / (2.0 * ds)  # d(v^2/2)/ds
    ay = v[:-1] ** 2 * np.abs(kappa[:-1])
    ay_next = v[1:] ** 2 * np.abs(kappa[1:])
    # each step's acceleration is within the circle left at the end it was computed from
    ok = (ax <= np.sqrt(np.maximum(a ** 2 - ay ** 2, 0)) + 1e-9) & (-ax <= np.sqrt(np.maximum(a ** 2 - ay_next ** 2, 0)) + 1e-9)
    assert ok.all()
    assert np.all(v ** 2 * np.abs(kappa) <= a * (1 + 1e-12))
    # tight: the car brakes from the cap on the straight, and sits at the limit on the final circle
    assert v[0] == 30.0 and v[-1] == pytest.approx(math.sqrt(a * 8.0))


def test_a_closed_path_plan_is_periodic_and_sees_the_next_laps_corner():
    p = make_path({"kind": "figure8", "radius": 20.0, "speed": "auto", "speed_max": 30.0})
    for s in np.linspace(0.0, p.length, 13):
        assert p.v_ref(s) == pytest.approx(p.v_ref(s + p.length), abs=1e-12)
    assert max(p.v_ref(s) for s in np.linspace(0, p.length, 400)) <= 30.0


def test_auto_without_a_cap_is_refused_in_one_line():
    with pytest.raises(ConfigError, match="needs a cap"):
        make_path({"kind": "circle", "radius": 30.0, "speed": "auto"})


def test_given_is_the_profile_as_given(tmp_path):
    p = make_path({"kind": "waypoints", "file": straight_csv(tmp_path, [6.0] * 10 + [25.0] * 10)})
    assert p.speed is None and p.v_ref(10.0) == p.given_v_ref(10.0)
