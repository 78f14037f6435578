"""The double-track plant's largest steady lateral acceleration in grip: closed form and solved. Not in the paper.

The speed plan (docs/paths.md, eq. P1) and the controller's belief (the paper's eq. 2, D = mu F_z per axle) put a
grip corner's limit at a_y = mu g. The double-track truth has four wheels whose loads move outward with a_y (the
plant's quasi-static transfer) and whose peak friction falls with load (the .tir's PDY2 < 0), so its limit is
lower. Closed form (docs/paths.md, eq. G1-G5): each axle's two wheels both at their load-dependent peak D_y(F_z),
the axle's share of m a_y (no yaw moment, a_x = 0, drag neglected): an upper bound of the truth's steady corner.
Solved: the largest speed at which :func:`~driftlab.experiments.plant_equilibrium.plant_equilibrium` (parallel steer,
drag, wheel torques and the combined slip of the plant itself) has a steady corner on a given radius.
"""

from __future__ import annotations

import math

from driftlab.config import Config
from driftlab.errors import ConfigError

AXLES = ("front", "rear")


def wheel_peak(cfg: Config) -> tuple[float, float, float]:
    """(q1, q2, F_z0) of the plant tyre's lateral peak (G2) D_y(F_z) = (q1 + q2 (F_z - F_z0) / F_z0) F_z, N: q1 =
    PDY1 LMUY mu, q2 = PDY2 LMUY mu of the .tir with [plant]'s scale and the road's mu, F_z0 = FNOMIN LFZO (N)."""
    from driftlab.experiments.plant_equilibrium import truth_plant
    from driftlab.tires.mf52 import MF52

    tire = truth_plant(cfg).tire
    if not isinstance(tire, MF52):
        raise ConfigError("the four-wheel grip limit's closed form needs the plant's .tir tyre (plant.tire = \"tir\")")
    c = tire.c
    return c.PDY1 * c.LMUY * tire.mu, c.PDY2 * c.LMUY * tire.mu, tire.Fz0


def axle_limit(m: float, share: float, F: float, transfer: float, q1: float, q2: float, F0: float) -> float:
    """(G4): the largest a_y (m/s^2) at which an axle of static load ``F`` (N) carrying ``share`` of m a_y (kg, -)
    holds it with both wheels at their peak (G2), its load transfer Delta = ``transfer`` a_y (N s^2/m, G1); past
    the inner wheel's lift (Delta = F / 2) the outer wheel alone, D_y(F)."""
    need = m * share
    a0 = (q1 - q2) * F + q2 * F * F / (2.0 * F0)  # (G3) at a_y = 0
    a2 = 2.0 * q2 * transfer * transfer / F0  # (G3)'s a_y^2 coefficient
    disc = need * need - 4.0 * a2 * a0
    a_lift = F / (2.0 * transfer) if transfer > 0 else math.inf
    # the root of a2 a^2 - need a + a0 = 0 that the capacity crosses first, in the form without 1 / a2
    a = 2.0 * a0 / (need + math.sqrt(disc)) if disc >= 0 else math.inf
    if a <= a_lift:
        return a
    return max(a_lift, (q1 + q2 * (F - F0) / F0) * F / need)  # the inner wheel lifted: the outer one's peak


def grip_limit(cfg: Config, radius: float | None = None) -> dict:
    """(G5) the closed form of the module doc for the double-track plant of ``cfg``: ``a_y`` (m/s^2, the smaller
    axle's), per axle ``a_y_front``/``a_y_rear``, ``share_of_mu_g`` (a_y / (mu g)) and, given ``radius`` (m), ``v``
    = sqrt(a_y R) (m/s) against ``v_mu_g`` = sqrt(mu g R)."""
    from driftlab.experiments.plant_equilibrium import truth_plant

    veh = cfg.vehicle
    p = truth_plant(cfg).plant
    q1, q2, F0 = wheel_peak(cfg)
    m, g, L, h = veh.m, veh.g, veh.L, p.h_cg
    axles = {"front": (veh.b / L, m * g * veh.b / L, p.roll_stiffness_front * m * h / p.track_f),
             "rear": (veh.a / L, m * g * veh.a / L, (1.0 - p.roll_stiffness_front) * m * h / p.track_r)}
    out = {f"a_y_{k}": axle_limit(m, share, F, tr, q1, q2, F0) for k, (share, F, tr) in axles.items()}
    a_y = min(out.values())
    out.update({"a_y": a_y, "share_of_mu_g": a_y / (veh.mu * g), "limiting_axle": min(AXLES, key=lambda k: out[f"a_y_{k}"])})
    if radius is not None:
        out.update({"radius": radius, "v": math.sqrt(a_y * radius), "v_mu_g": math.sqrt(veh.mu * g * radius)})
    return out


def solved_grip_limit(cfg: Config, radius: float, beta_deg: float = 0.0, tol: float = 0.005) -> dict:
    """The largest v (m/s, to ``tol``) at which the plant has a steady corner of sideslip ``beta_deg`` on ``radius``
    (m), by bisection between 0.5 and 1.001 times the closed form's v (an upper bound); ``exists_at_bound``: the
    steady state at that bound (False unless the closed form is not one)."""
    from driftlab.experiments.plant_equilibrium import plant_equilibrium

    hi = 1.001 * grip_limit(cfg, radius)["v"]
    lo = 0.5 * hi
    if not plant_equilibrium(cfg, radius, lo, beta_deg)["exists"]:
        return {"v": math.nan, "radius": radius, "beta_deg": beta_deg, "exists_at_bound": False}
    at_bound = plant_equilibrium(cfg, radius, hi, beta_deg)["exists"]
    while not at_bound and hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if plant_equilibrium(cfg, radius, mid, beta_deg)["exists"] else (lo, mid)
    v = hi if at_bound else lo
    return {"v": v, "a_y": v * v / radius, "radius": radius, "beta_deg": beta_deg, "exists_at_bound": at_bound}
