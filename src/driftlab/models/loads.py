"""Quasi-static axle loads of a belief under longitudinal load transfer (not in the paper; docs/derivations.md
eq. 16.8 and 17.1).

A rigid car of mass m (kg), CG height h (m) above the ground and axle distances a (front), b (rear) from the CG
(m), accelerating at a_x (m/s^2, body x forward) with its road forces acting at the ground: the moment balance
about the CG and the vertical balance give

    F_zf = m (g b - a_x h) / L,   F_zr = m (g a + a_x h) / L,   L = a + b                    (17.1)

so F_zf + F_zr = m g and F_zr b - F_zf a = m a_x h (braking, a_x < 0, loads the front). a_x is clipped to
[-g a / h, g b / h], where one axle carries the whole car: both loads stay >= 0 and their sum m g. The one copy
of the axle loads of every belief: rwd-sideslip's wheel loads (eq. 16.8) split them over the wheels, the
4WD-4WS hierarchy (kinds paper and sideslip-mpc, ``controller.h_cg``) feeds them to its friction octagon and its
lower layer. (The double-track plant's truth has its own kernel, ``plants.double_track._loads``, kept apart from
any belief.)
"""

from __future__ import annotations


def axle_loads(m: float, g: float, a: float, b: float, h: float, ax: float) -> tuple[float, float]:
    """(F_zf, F_zr), N, of eq. 17.1 at body acceleration ``ax`` (m/s^2), CG height ``h`` (m; 0: the static loads
    m g b / L, m g a / L to the formula's rounding), ``ax`` clipped so both are >= 0."""
    if h > 0.0:
        ax = min(max(ax, -g * a / h), g * b / h)
    L = a + b
    return m * (g * b - ax * h) / L, m * (g * a + ax * h) / L
