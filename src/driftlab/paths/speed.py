"""A friction-limited speed profile along any path: ``[path] speed = "auto"`` (not in the paper).

The fastest speed v(s) the road allows under a cap v_cap(s) (a waypoint file's ``v`` column, or
``[path] speed_max``), by the classic three passes over a grid of arc length (docs/paths.md,
"A friction-limited speed profile", eq. P1-P4):

- (P1) the lateral limit of a share ``c`` of the friction circle, v² |kappa| <= c mu g:
  v(s) = min(v_cap(s), sqrt(c mu g / |kappa(s)|));
- (P2) the longitudinal capacity left at each point by the friction circle of radius c mu g,
  a_x(v, kappa) = sqrt((c mu g)² - (v² kappa)²), capped by the drive (``speed_a_drive``) and
  braking (``speed_a_brake``) limits where they are given (> 0);
- (P3) forward (drive): v(s + ds)² <= v(s)² + 2 a_x(v(s), kappa(s)) ds;
- (P4) backward (brake): v(s)² <= v(s + ds)² + 2 a_x(v(s + ds), kappa(s + ds)) ds.

A closed path is planned over three laps and its middle lap kept, so the profile is periodic and
the braking before the start line sees the first corner of the next lap. The plan assumes
``speed_mu``: its own assumption of the road, stated in ``[path]`` (a planner may assume less
than the controller's belief; no other parameter is read or overridden).
"""

from __future__ import annotations

import math

import numpy as np

G = 9.81
"""Gravity, m/s² (the value the whole package uses)."""
DS = 0.25
"""Grid step of the plan, m."""


class SpeedProfile:
    """v_ref(s) (m/s) linear between the grid's points ``s`` (m); periodic with ``period`` (m) on a closed path,
    else the last value past the end."""

    def __init__(self, s: np.ndarray, v: np.ndarray, period: float | None = None):
        self.s, self.v, self.period = np.asarray(s, float), np.asarray(v, float), period

    def at(self, s: float) -> float:
        return float(np.interp(s, self.s, self.v, period=self.period))


def longitudinal_capacity(v: float, kappa: float, a_total: float, a_cap: float) -> float:
    """(P2): what the friction circle of radius ``a_total`` (m/s²) leaves along the path at speed ``v`` (m/s) on
    curvature ``kappa`` (1/m), capped by ``a_cap`` (m/s², <= 0: no cap)."""
    a_y = v * v * abs(kappa)
    a_x = math.sqrt(max(a_total * a_total - a_y * a_y, 0.0))
    return min(a_x, a_cap) if a_cap > 0 else a_x


def friction_limited(kappa: np.ndarray, v_cap: np.ndarray, ds: float, a_total: float, a_drive: float = 0.0,
                     a_brake: float = 0.0) -> np.ndarray:
    """(P1)-(P4) on a grid of step ``ds`` (m): curvature ``kappa`` (1/m) and cap ``v_cap`` (m/s) at each point;
    ``a_total`` = c mu g, m/s². Returns v (m/s) at each point, open at both ends (no speed asked at either)."""
    with np.errstate(divide="ignore"):
        v = np.minimum(v_cap, np.sqrt(a_total / np.abs(kappa)))
    for i in range(len(v) - 1):  # (P3)
        reach = math.sqrt(v[i] ** 2 + 2.0 * longitudinal_capacity(v[i], kappa[i], a_total, a_drive) * ds)
        v[i + 1] = min(v[i + 1], reach)
    for i in range(len(v) - 2, -1, -1):  # (P4)
        reach = math.sqrt(v[i + 1] ** 2 + 2.0 * longitudinal_capacity(v[i + 1], kappa[i + 1], a_total, a_brake) * ds)
        v[i] = min(v[i], reach)
    return v


def plan(path, v_cap, mu: float, share: float, a_drive: float, a_brake: float, plan_length: float) -> SpeedProfile:
    """The friction-limited :class:`SpeedProfile` of ``path`` (its ``kappa_ahead``) under ``v_cap(s)`` (m/s, a
    callable), planned over one lap of a closed path, else over ``plan_length`` m."""
    a_total = share * mu * G
    if path.closed:
        n = max(int(math.ceil(path.length / DS)), 8)
        s = np.linspace(0.0, path.length, n, endpoint=False)
        s3 = np.concatenate((s - path.length, s, s + path.length))
        v3 = friction_limited(path.kappa_ahead(0.0, s3), np.array([v_cap(x) for x in s3]), path.length / n,
                              a_total, a_drive, a_brake)
        return SpeedProfile(s, v3[n:2 * n], period=path.length)
    n = max(int(math.ceil(plan_length / DS)), 8) + 1
    s = np.linspace(0.0, plan_length, n)
    v = friction_limited(path.kappa_ahead(0.0, s), np.array([v_cap(x) for x in s]), plan_length / (n - 1),
                         a_total, a_drive, a_brake)
    return SpeedProfile(s, v)
