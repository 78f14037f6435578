"""Steady circular drift of the controller's model for a drivetrain with fewer actuators than the paper's 4WD-4WS.
Not in the paper (docs/derivations.md section 14).

The body balance of a steady circle (R, v, beta) is :func:`driftlab.experiments.equilibrium.axle_forces`'s: total
force m v^2 / R (-sin beta, cos beta), FYf = b / L FY and FYr = a / L FY (no yaw moment). Each axle delivers what
the nominal plant's axle does (:func:`driftlab.tires.axle.axle_force`: eq. 2 with the pair scaled onto the friction
circle, or the Fiala tyre with the drive force derating the lateral capacity):

- an unsteered axle (delta = 0) has its slip fixed by the state, alpha = theta (eq. 3); its drive force F_x alone
  sets how much of the lateral force F_y(theta, 0) it keeps (its friction circle): F_x is the root of
  F_Y(F_x) = FY_axle (14.1), none if |F_y(theta, 0)| < |FY_axle| (the axle cannot give the force);
- an undriven steered axle can only push across its wheel: delta = atan(-FX_axle / FY_axle) and the wheel's
  lateral force is FY_axle / cos(delta) (14.2), which its tyre must give at alpha = theta - delta;
- a steered and driven axle is Algorithm 1's (the lower layer), as in the 4WD-4WS equilibrium.

4WD-FWS has three inputs for the three balances: (R, v, beta) is held or not. RWD-FWS (delta_f, F_xr) and FWD-FWS
(delta_f, F_xf) have two: at a given R and v only isolated sideslips are steady. There the residual of the last
balance (14.2 for RWD-FWS: what the front tyre gives less what it must; for FWD-FWS the rear's F_y(theta_r, 0) less
a / L FY) is a function of beta, whose roots are found on a grid and refined; the root nearest the requested beta is
reported, and it is "held" when it lies within :data:`BETA_MATCH_DEG` of the request. eq. 2's RWD axle has a grip
branch besides (:func:`grip_balance`, 14.3).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from driftlab.control.allocation import solve_axle_steering
from driftlab.control.mpc import OCTAGON_ANGLES
from driftlab.drivetrain import FRONT, REAR, Drivetrain
from driftlab.models.bicycle import axle_velocity_angles
from driftlab.tires.axle import MF, axle_force, peak_slip

BETA_MATCH_DEG = 1.0
"""An under-actuated drivetrain holds the requested sideslip when a steady root lies within this (deg): the
steady-state tolerance on beta of issue 22's acceptance."""
BETA_GRID_DEG = np.arange(-70.0, 70.01, 0.5)
"""Where the residual's sign changes are looked for (deg)."""


def _unsteered_axle(kind, p1, p2, theta, Fz, mu, r, FY_need, sign):
    """(wheel F_x N, body FX N, body FY N) of an unsteered axle giving FY_need (14.1), drive of sign ``sign``;
    None if it cannot."""
    FY0 = axle_force(kind, 0.0, 0.0, theta, Fz, mu, p1, p2, r)[1]
    if FY0 * FY_need < 0.0 or abs(FY0) < abs(FY_need):
        return None
    cap = mu * Fz
    if abs(FY0) == abs(FY_need):
        return 0.0, 0.0, FY0

    def g(Fx):
        return abs(axle_force(kind, 0.0, sign * Fx * r, theta, Fz, mu, p1, p2, r)[1]) - abs(FY_need)

    hi = cap
    while g(hi) > 0.0:  # eq. 2's axle keeps some lateral force beyond the circle (the pair is scaled)
        hi *= 2.0
        if hi > 1e3 * cap:
            return None
    Fx = brentq(g, 0.0, hi, xtol=1e-12 * cap, rtol=1e-14)
    FX, FY, _ = axle_force(kind, 0.0, sign * Fx * r, theta, Fz, mu, p1, p2, r)
    return sign * Fx, FX, FY


def _octagon_util(FX, FY, cap, fac):
    return max(abs(math.cos(t) * FX + math.sin(t) * FY) for t in OCTAGON_ANGLES) / (cap * fac)


def balance(ctx, radius, speed, beta, sign):
    """The axles at (R, v, beta) for drive sign ``sign`` of the unsteered rear: (residual N or None, result dict).
    The residual is 0 for 4WD-FWS (three inputs), the last balance's for two-input drivetrains."""
    veh, tires, dt, alloc, delta_max, fac = ctx
    m, a, b, L, mu, r = veh.m, veh.a, veh.b, veh.L, veh.mu, veh.r
    Fn = m * speed * speed / radius
    FX, FY = -Fn * math.sin(beta), Fn * math.cos(beta)
    FYf, FYr = b / L * FY, a / L * FY
    theta = axle_velocity_angles(beta, speed / radius, speed, a, b)  # eq. 3
    loads = (veh.Fz_f, veh.Fz_r)
    (kf, pf1, pf2), (kr, pr1, pr2) = tires
    if dt.driven[REAR]:
        rear = _unsteered_axle(kr, pr1, pr2, theta[REAR], loads[REAR], mu, r, FYr, sign)
        if rear is None:
            return None, {"reason": "rear tyre cannot give the lateral force at its slip"}
        Fxr, FXr, FYr_d = rear
        residual = 0.0
    else:  # fwd-fws: the rear rolls free; its F_y(theta_r, 0) must be a / L FY
        Fxr = 0.0
        FXr, FYr_d, _ = axle_force(kr, 0.0, 0.0, theta[REAR], loads[REAR], mu, pr1, pr2, r)
        residual = FYr_d - FYr
    FXf = FX - FXr
    out = {"FXf": FXf, "FXr": FXr, "FYf": FYf, "FYr": FYr_d, "torque_r": Fxr * r, "delta_r_deg": 0.0,
           "alpha_r_deg": math.degrees(theta[REAR]), "reason": ""}
    if dt.driven[FRONT]:
        st = solve_axle_steering(FXf, FYf, theta[FRONT], loads[FRONT], mu, pf1, pf2, alloc, delta_max, r, kind=kf)
        delta_f, torque_f = st.delta, st.torque
        F_lat = -FXf * math.sin(delta_f) + FYf * math.cos(delta_f)
        problems = [(_octagon_util(FXf, FYf, mu * loads[FRONT], fac) > 1.0, "front axle needs more than the octagon"),
                    (abs(delta_f) >= delta_max - 1e-9 or not st.converged, "front steering beyond the limit"),
                    (abs(F_lat) >= (1.0 - alloc.epsilon) * mu * loads[FRONT], "front tire past its peak")]
    else:  # rwd-fws: the front wheel pushes across itself only (14.2)
        delta_f = math.atan(-FXf / FYf) if FYf != 0.0 else 0.0
        need = FYf / math.cos(delta_f)
        give = axle_force(kf, 0.0, 0.0, theta[FRONT] - delta_f, loads[FRONT], mu, pf1, pf2, r)[1]
        residual, torque_f = give - need, 0.0
        problems = [(abs(delta_f) >= delta_max, "front steering beyond the limit")]
    alpha_f = theta[FRONT] - delta_f
    problems.append((abs(alpha_f) > peak_slip(kf, loads[FRONT], mu, pf1, pf2) + 1e-9, "front tire past its peak"))
    out.update({"delta_f_deg": math.degrees(delta_f), "torque_f": torque_f, "alpha_f_deg": math.degrees(alpha_f),
                "util_f": math.hypot(FXf, FYf) / (mu * loads[FRONT]),
                "util_r": math.hypot(out["FXr"], out["FYr"]) / (mu * loads[REAR]),
                "octagon_util_f": _octagon_util(FXf, FYf, mu * loads[FRONT], fac),
                "octagon_util_r": _octagon_util(out["FXr"], out["FYr"], mu * loads[REAR], fac),
                "reason": next((why for bad, why in problems if bad), "")})
    return residual, out


def grip_balance(ctx, radius, speed, beta):
    """eq. 2's RWD-FWS grip branch (14.3): the driven rear inside its circle keeps F_y(theta_r, 0) whatever F_x, so
    the residual is F_y(theta_r, 0) - a / L FY; the front's steering gives b / L FY across its wheel, F_xr closes
    the FX balance. (residual N, result dict)."""
    veh, tires, dt, alloc, delta_max, fac = ctx
    m, a, b, L, mu, r = veh.m, veh.a, veh.b, veh.L, veh.mu, veh.r
    Fn = m * speed * speed / radius
    FX, FY = -Fn * math.sin(beta), Fn * math.cos(beta)
    theta = axle_velocity_angles(beta, speed / radius, speed, a, b)  # eq. 3
    (kf, pf1, pf2), (kr, pr1, pr2) = tires
    FYr = axle_force(kr, 0.0, 0.0, theta[REAR], veh.Fz_r, mu, pr1, pr2, r)[1]
    residual = FYr - a / L * FY
    peak = peak_slip(kf, veh.Fz_f, mu, pf1, pf2)

    def across(delta):  # the front wheel's lateral force's body-y share less b / L FY
        return axle_force(kf, 0.0, 0.0, theta[FRONT] - delta, veh.Fz_f, mu, pf1, pf2, r)[1] * math.cos(delta) - b / L * FY

    lo, hi = theta[FRONT] - peak, theta[FRONT] + peak
    if across(lo) * across(hi) > 0.0:
        return residual, {"reason": "front tyre cannot give the lateral force below its peak"}
    delta_f = brentq(across, lo, hi, xtol=1e-14)
    Fyf = axle_force(kf, 0.0, 0.0, theta[FRONT] - delta_f, veh.Fz_f, mu, pf1, pf2, r)[1]
    FXf, FYf = -Fyf * math.sin(delta_f), Fyf * math.cos(delta_f)
    Fxr = FX - FXf
    util_r = math.hypot(Fxr, FYr) / (mu * veh.Fz_r)
    problems = [(abs(delta_f) >= delta_max, "front steering beyond the limit"),
                (util_r > 1.0, "rear outside its friction circle (the drift branch)")]
    out = {"FXf": FXf, "FXr": Fxr, "FYf": FYf, "FYr": FYr, "torque_r": Fxr * r, "delta_r_deg": 0.0, "torque_f": 0.0,
           "alpha_r_deg": math.degrees(theta[REAR]), "delta_f_deg": math.degrees(delta_f),
           "alpha_f_deg": math.degrees(theta[FRONT] - delta_f), "util_f": abs(Fyf) / (mu * veh.Fz_f), "util_r": util_r,
           "octagon_util_f": _octagon_util(FXf, FYf, mu * veh.Fz_f, fac),
           "octagon_util_r": _octagon_util(Fxr, FYr, mu * veh.Fz_r, fac),
           "reason": next((why for bad, why in problems if bad), "")}
    return residual, out


def _to_edge(res, b0, b1, r0, r1):
    """(b0, b1, r0, r1) with the undefined end moved by bisection to the last sideslip where ``res`` is defined (a
    root of the Fiala RWD grip branch lies within ~0.01 deg of where the rear's lateral force runs out)."""
    good, bad = (b0, b1) if r0 is not None else (b1, b0)
    r_good = r0 if r0 is not None else r1
    for _ in range(60):
        mid = 0.5 * (good + bad)
        if res(mid) is None:
            bad = mid
        else:
            good = mid
    r_edge = res(good)
    return (b0, good, r0, r_edge) if r0 is not None else (good, b1, r_edge, r1)


def _roots(res, grid=None):
    """Values on ``grid`` (default: sideslips, rad, of :data:`BETA_GRID_DEG`) between which the residual ``res``
    (None where undefined) changes sign, refined."""
    grid = np.radians(BETA_GRID_DEG) if grid is None else grid
    vals = [res(bt) for bt in grid]
    roots = []
    for b0, b1, r0, r1 in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if (r0 is None) != (r1 is None):  # the residual's domain ends inside: bracket up to its edge
            b0, b1, r0, r1 = _to_edge(res, b0, b1, r0, r1)
        if r0 is not None and r1 is not None and r0 * r1 <= 0.0 and abs(r0 - r1) < 1e6:
            try:
                roots.append(brentq(res, b0, b1, xtol=1e-13))
            except (ValueError, TypeError):  # the residual stops being defined inside the bracket
                continue
    return roots


def _branches(cfg, dt: Drivetrain, radius: float) -> list:
    """The steady balances of drivetrain ``dt`` on a circle of ``radius`` (m), each ``f(speed, beta) -> (residual N
    or None, result)``: :func:`balance` for each drive sign of a driven rear, and eq. 2's RWD grip branch."""
    veh, tire = cfg.controller.vehicle, cfg.controller.tire
    fac = math.cos(math.pi / 8.0) if cfg.mpc.octagon == "inscribed" else 1.0
    ctx = (veh, (tire.axle_tire(False), tire.axle_tire(True)), dt, cfg.allocation, math.radians(cfg.mpc.delta_max), fac)
    signs = (1.0, -1.0) if dt.driven[REAR] else (1.0,)
    branches = [(lambda v, bt, sg=sign: balance(ctx, radius, v, bt, sg)) for sign in signs]
    if dt.driven[REAR] and not dt.driven[FRONT] and tire.axle_tire(True)[0] == MF:
        branches.append(lambda v, bt: grip_balance(ctx, radius, v, bt))
    return branches


def _drive_split(dt: Drivetrain, out: dict) -> dict:
    """``out`` with ``split`` (the front share of FX, as the 4WD-4WS equilibrium's) where both axles are driven;
    a drivetrain with one driven axle has no split (``drive``: the axle that drives)."""
    if all(dt.driven):
        FX = out["FXf"] + out["FXr"]
        return {**out, "split": out["FXf"] / FX if FX else 0.0}
    return {**out, "drive": "rear axle" if dt.driven[REAR] else "front axle"}


def drivetrain_equilibrium(cfg, dt: Drivetrain, radius: float, speed: float, beta_deg: float) -> dict:
    """The controller's steady drift for drivetrain ``dt`` (not 4WD-4WS): keys as
    :func:`driftlab.experiments.equilibrium.equilibrium`'s, plus ``drivetrain``, ``beta_requested_deg`` and
    ``values`` (``steady``: the numbers are a steady state's, at ``beta_deg``; ``request``: none was found);
    ``beta_deg`` is the sideslip held (a root nearest the request for a two-input drivetrain)."""
    beta_req = math.radians(beta_deg)
    cands = []  # (not held, distance to the request, octagon use, result)
    for at_speed in _branches(cfg, dt, radius):
        def branch(bt, f=at_speed):
            return f(speed, bt)

        betas = [beta_req] if all(dt.driven) else _roots(lambda bt: branch(bt)[0])
        for beta in betas:
            residual, out = branch(beta)
            if residual is None:
                cands.append((True, math.inf, math.inf, beta, out))
                continue
            off = abs(math.degrees(beta - beta_req))
            out["reason"] = out["reason"] or ("" if off <= BETA_MATCH_DEG else
                                              f"{dt.name} holds beta {math.degrees(beta):.1f} deg at this R and v, "
                                              f"not {beta_deg:g}")
            cands.append((bool(out["reason"]), off, max(out["octagon_util_f"], out["util_r"]), beta, out))
    if not cands or all(c[4].get("delta_f_deg") is None for c in cands):
        why = cands[0][4]["reason"] if cands else f"{dt.name} has no steady drift at this R and v"
        return {"exists": False, "reason": why, "radius": radius, "speed": speed, "beta_deg": beta_deg,
                "beta_requested_deg": beta_deg, "omega": speed / radius, "drivetrain": dt.name, "values": "request"}
    bad, _, _, beta, out = min((c for c in cands if c[4].get("delta_f_deg") is not None), key=lambda c: c[:3])
    out.update({"exists": not bad, "radius": radius, "speed": speed, "beta_deg": math.degrees(beta),
                "beta_requested_deg": beta_deg, "omega": speed / radius, "drivetrain": dt.name, "values": "steady"})
    return _drive_split(dt, out)


SPEED_GRID = np.geomspace(0.2, 3.0, 81)
"""Where the speed-free solve looks for the residual's sign changes, times sqrt(mu g |R|) (a RWD drift's speed lies
near 1: docs/derivations.md section 16)."""


def speed_free_equilibrium(cfg, radius: float, beta_deg: float) -> dict:
    """The controller's steady drift of a two-input drivetrain (rwd-fws, fwd-fws) on a circle of ``radius`` (m) at
    the sideslip ``beta_deg`` (deg), the speed free: given kappa and beta, solve v, delta_f and the drive force
    (docs/derivations.md eq. 16.1; not in the paper) by the same balances as :func:`drivetrain_equilibrium`, whose
    residual is then a function of v, its roots found on :data:`SPEED_GRID`. Of several roots the one within the
    limits nearest sqrt(mu g R). Keys as :func:`drivetrain_equilibrium`'s, ``speed`` the speed solved for."""
    from driftlab.drivetrain import drivetrain_of
    from driftlab.errors import ConfigError

    from driftlab.experiments.equilibrium import check_request

    check_request(radius, beta_deg)
    veh = cfg.controller.vehicle
    dt = drivetrain_of(veh)
    if sum(dt.driven) + sum(dt.steered) >= 3:
        raise ConfigError(f"equilibrium: --speed auto is for a two-input drivetrain (rwd-fws, fwd-fws); a {dt.name} "
                          f"car holds a range of sideslips at each speed: give --speed")
    beta, v0 = math.radians(beta_deg), math.sqrt(veh.mu * veh.g * abs(radius))
    cands = []
    for branch in _branches(cfg, dt, radius):
        for v in _roots(lambda v, f=branch: f(v, beta)[0], v0 * SPEED_GRID):
            residual, out = branch(v, beta)
            if residual is not None and out.get("delta_f_deg") is not None:
                cands.append((bool(out["reason"]), abs(math.log(v / v0)), v, out))
    case = {"radius": radius, "beta_deg": beta_deg, "beta_requested_deg": beta_deg, "drivetrain": dt.name}
    if not cands:
        return {**case, "exists": False, "speed": math.nan, "omega": math.nan, "values": "request",
                "reason": f"{dt.name} holds beta {beta_deg:g} deg on R {radius:g} m at no speed from "
                          f"{v0 * SPEED_GRID[0]:.3g} to {v0 * SPEED_GRID[-1]:.3g} m/s"}
    bad, _, v, out = min(cands, key=lambda c: c[:2])
    return _drive_split(dt, {**out, **case, "exists": not bad, "speed": v, "omega": v / radius, "values": "steady"})


def steady_balance_error(cfg, eq: dict) -> float:
    """The largest error of a steady circle's closed-form balances (total force m v^2 / R perpendicular to the
    velocity, no yaw moment) with the forces the nominal plant's own axles give at ``eq``'s state and inputs (the
    truth ``cfg.vehicle``, ``cfg.tire``), as a share of m v^2 / R: the check of an equilibrium, not its solver."""
    from driftlab.plants.nominal import NominalPlant, nominal_forces

    veh = cfg.vehicle
    R, v = eq["radius"], eq["speed"]
    beta = math.radians(eq["beta_deg"])
    FXf, FXr, FYf, FYr, _, _ = nominal_forces(beta, v / R, v, math.radians(eq["delta_f_deg"]),
                                              math.radians(eq["delta_r_deg"]), eq["torque_f"], eq["torque_r"],
                                              NominalPlant(veh, cfg.tire).model_params)
    Fn = veh.m * v * v / R
    return max(abs(FXf + FXr + Fn * math.sin(beta)), abs(FYf + FYr - Fn * math.cos(beta)),
               abs(veh.a * FYf - veh.b * FYr) / veh.L) / abs(Fn)
