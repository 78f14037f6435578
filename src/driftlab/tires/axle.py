"""One axle's tyre of ``[tire]``, by kind: the simple MF of eq. 2 (``mf``, code 0) or the Fiala brush tyre
(``fiala``, code 1; not in the paper, docs/derivations.md section 13).

Every kernel takes the kind's code and two constants per axle (:meth:`driftlab.config.TireParams.axle_tire`):
(B, C) of eq. 2 for ``mf``; (C_alpha N/rad, unused) for ``fiala``. The ``mf`` branch calls
:mod:`driftlab.tires.simple_mf` exactly as before the Fiala kind was added (the same numbers to the bit);
the ``fiala`` branch has the friction-circle coupling of the drive force F_x and the lateral capacity
(eq. 13.4), where eq. 2's axle scales the pair (F_x, F_y) back onto the circle instead.
"""

from __future__ import annotations

import math

from driftlab.kernels import jit
from driftlab.tires import fiala, simple_mf

MF, FIALA = 0, 1
"""Codes of the tyre kinds in the kernels."""
TIRE_KIND_CODES = {"mf": MF, "fiala": FIALA}
"""``[tire] kind`` to its code."""


@jit
def lateral(kind: int, alpha: float, Fz: float, mu: float, p1: float, p2: float, Fx: float) -> float:
    """Lateral force F_y, N, at slip ``alpha`` (rad), load ``Fz`` (N) and wheel-frame drive force ``Fx`` (N):
    eq. 2 (``mf``, which ignores Fx: the axle scales the pair afterwards) or eq. 13.1 at the capacity 13.4."""
    if kind == MF:
        return simple_mf.lateral_force(alpha, Fz, mu, p1, p2)
    return fiala.lateral_force(alpha, fiala.capacity(Fx, Fz, mu), p1)


@jit
def lateral_slope(kind: int, alpha: float, Fz: float, mu: float, p1: float, p2: float, Fx: float) -> float:
    """dF_y/d(alpha), N/rad, of :func:`lateral`."""
    if kind == MF:
        return simple_mf.lateral_force_slope(alpha, Fz, mu, p1, p2)
    return fiala.lateral_force_slope(alpha, fiala.capacity(Fx, Fz, mu), p1)


@jit
def peak_slip(kind: int, Fz: float, mu: float, p1: float, p2: float) -> float:
    """|alpha|, rad, where |F_y| first reaches its largest value at zero drive: eq. 2's peak, or full sliding
    atan(3 mu Fz / C_alpha) (13.2)."""
    if kind == MF:
        return simple_mf.peak_slip(p1, p2)
    return fiala.sliding_slip(mu * Fz, p1)


@jit
def axle_force(kind: int, delta: float, torque: float, alpha: float, Fz: float, mu: float, p1: float, p2: float,
               r: float) -> tuple[float, float, float]:
    """Body-frame axle force (F_X, F_Y), N, and utilization |F| / (mu Fz) of an axle steered at ``delta`` (rad)
    with drive ``torque`` (N m) at slip ``alpha`` (rad): :func:`driftlab.tires.simple_mf.axle_body_force` for
    ``mf``; for ``fiala`` F_x = torque / r held within the circle and F_y of eq. 13.1 at the capacity it leaves."""
    if kind == MF:
        return simple_mf.axle_body_force(delta, torque, alpha, Fz, mu, p1, p2, r)
    cap = mu * Fz
    Fx = min(max(torque / r, -cap), cap)
    Fy = fiala.lateral_force(alpha, fiala.capacity(Fx, Fz, mu), p1)
    cd, sd = math.cos(delta), math.sin(delta)
    return Fx * cd - Fy * sd, Fx * sd + Fy * cd, math.hypot(Fx, Fy) / cap


@jit
def inverse(kind: int, F: float, Fx: float, Fz: float, mu: float, p1: float, p2: float, epsilon: float
            ) -> tuple[float, float, float]:
    """The slip (rad) on the branch the lower layer uses that gives lateral force ``F`` (N) with drive ``Fx``
    (N), |F| clamped to (1 - epsilon) of the capacity; returns (alpha, d alpha/dF, d alpha/dFx), rad/N. ``mf``:
    eq. 15 and its slope (no dependence on Fx); ``fiala``: eq. 13.3 at the capacity 13.4."""
    if kind == MF:
        return (simple_mf.inverse_lateral(F, Fz, mu, p1, p2, epsilon),
                simple_mf.inverse_lateral_slope(F, Fz, mu, p1, p2, epsilon), 0.0)
    cap = mu * Fz
    Fmax = fiala.capacity(Fx, Fz, mu)
    floor = fiala.CAP_FLOOR * cap
    if Fmax < floor:
        alpha, dF, _ = fiala.inverse_lateral(F, floor, p1, epsilon)
        return alpha, dF, 0.0
    alpha, dF, dcap = fiala.inverse_lateral(F, Fmax, p1, epsilon)
    return alpha, dF, dcap * (-Fx / Fmax)  # dF_max/dFx = -Fx / F_max (13.4)
