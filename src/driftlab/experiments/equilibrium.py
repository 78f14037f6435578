"""Steady circular drift of the controller's model for a requested (R, v, beta). Not in the paper
(whose point is to need no precomputed equilibrium; the sideslip-reference controller asks for a
beta, and this says whether the controller's own model can hold it).

The controller's model is eq. 1 with the lower layer's tire (eq. 2, the belief's per-axle B, C,
static loads (or, with the belief's ``controller.h_cg``, those of eq. 17.1 at the circle's a_x; not in the
paper), longitudinal force torque / r, the pair scaled onto the friction circle) and
steering limits. A steady circle of radius R (R > 0 left) at speed v and sideslip beta has
omega = v / R, beta_dot = omega_dot = v_dot = 0 (docs/derivations.md, section 9):

    total force  (FX, FY) = m v^2 / R (-sin beta, cos beta)   (perpendicular to the velocity)
    FYf = b / L FY,  FYr = a / L FY                            (no yaw moment)
    FXf = lam FX,    FXr = (1 - lam) FX                        (the drive split lam is free)

For each split the lower layer's Newton-Raphson (Algorithm 1) gives each axle's steering; the
equilibrium exists if some split has both axles inside the MPC's friction octagon and
steering within +-delta_max on the tire's linear branch (the branch Algorithm 1 uses). The
split reported is the one with the smallest larger octagon utilization.
"""

from __future__ import annotations

import math

import numpy as np

from driftlab.config import Config
from driftlab.control.allocation import solve_axle_steering
from driftlab.control.mpc import OCTAGON_ANGLES
from driftlab.drivetrain import drivetrain_of
from driftlab.errors import ConfigError
from driftlab.models.bicycle import axle_velocity_angles
from driftlab.models.loads import axle_loads
from driftlab.tires.axle import peak_slip

SPLITS = np.linspace(-1.0, 2.0, 301)
"""Front share lam of the total longitudinal force searched (beyond [0, 1]: one axle brakes)."""


def _octagon_factor(octagon: str) -> float:
    return math.cos(math.pi / 8.0) if octagon == "inscribed" else 1.0


def axle_forces(m: float, a: float, b: float, radius: float, speed: float, beta: float,
                split: float) -> tuple[float, float, float, float]:
    """Body-frame axle forces (FXf, FXr, FYf, FYr), N, of the steady circle with front drive share ``split``."""
    Fn = m * speed * speed / radius
    FX, FY = -Fn * math.sin(beta), Fn * math.cos(beta)
    L = a + b
    return split * FX, (1.0 - split) * FX, b / L * FY, a / L * FY


def check_request(radius: float, beta_deg: float, speed: float | None = None) -> None:
    """A one-line ConfigError unless the request is a steady circle: finite |radius| > 0 m (as ``path.radius``: a car
    of any scale), |beta| < 89 deg and, where given, a finite speed > 0 m/s."""
    if not (math.isfinite(radius) and radius != 0.0 and abs(beta_deg) < 89
            and (speed is None or (speed > 0 and math.isfinite(speed)))):
        need, got = ("", "") if speed is None else (", speed > 0", f", {speed}")
        raise ConfigError(f"equilibrium: need |radius| > 0 m{need} and |beta| < 89 deg, got {radius}{got}, {beta_deg}")


def equilibrium(cfg: Config, radius: float, speed: float, beta_deg: float) -> dict:
    """The controller's steady drift for (R, v, beta): steering, torques, forces, utilizations, existence.

    ``radius`` m (> 0 turning left, < 0 right), ``speed`` m/s, ``beta_deg`` the sideslip, deg.
    Keys: ``exists``, ``reason`` (why not, or ''), ``delta_f_deg``, ``delta_r_deg``, ``torque_f``,
    ``torque_r`` (N m), ``FXf``, ``FXr``, ``FYf``, ``FYr`` (N), ``util_f``, ``util_r`` (|F| / mu Fz),
    ``octagon_util_f``, ``octagon_util_r`` (share of the MPC's octagon), ``alpha_f_deg``,
    ``alpha_r_deg``, ``split`` (front share of FX), ``omega`` (rad/s), ``values`` (``steady``: the numbers are a
    steady state's; ``request``: the request's forces, none being steady within the limits).
    """
    check_request(radius, beta_deg, speed)
    dt = drivetrain_of(cfg.controller.vehicle)
    if not dt.full:  # not in the paper: the actuators the controller believes in (docs/derivations.md section 14)
        from driftlab.experiments.drive_equilibrium import drivetrain_equilibrium

        return drivetrain_equilibrium(cfg, dt, radius, speed, beta_deg)
    veh, tire, alloc = cfg.controller.vehicle, cfg.controller.tire, cfg.allocation
    delta_max = math.radians(cfg.mpc.delta_max)
    fac = _octagon_factor(cfg.mpc.octagon)
    beta = math.radians(beta_deg)
    omega = speed / radius
    theta = axle_velocity_angles(beta, omega, speed, veh.a, veh.b)  # eq. 3
    # not in the paper: a belief with a CG height (controller.h_cg) has the loads of eq. 17.1 at the circle's a_x,
    # the same for every split: a_x = FX / m = -(v^2 / R) sin beta (docs/derivations.md eq. 17.4)
    h_cg = getattr(cfg.controller.params, "h_cg", 0.0)
    loads = (axle_loads(veh.m, veh.g, veh.a, veh.b, h_cg, -speed * omega * math.sin(beta)) if h_cg > 0.0
             else (veh.Fz_f, veh.Fz_r))
    best, best_key, fallback, fallback_key = None, math.inf, None, math.inf
    for lam in SPLITS:
        u = axle_forces(veh.m, veh.a, veh.b, radius, speed, beta, float(lam))
        axles = []
        for rear, (FX, FY) in enumerate(((u[0], u[2]), (u[1], u[3]))):
            Fz = loads[rear]
            kind, B, C = tire.axle_tire(bool(rear))
            cap = veh.mu * Fz
            util = math.hypot(FX, FY) / cap
            oct_util = max(abs(math.cos(t) * FX + math.sin(t) * FY) for t in OCTAGON_ANGLES) / (cap * fac)
            st = solve_axle_steering(FX, FY, theta[rear], Fz, veh.mu, B, C, alloc, delta_max, veh.r, kind=kind)
            F_lat = -FX * math.sin(st.delta) + FY * math.cos(st.delta)
            alpha = theta[rear] - st.delta
            problem = ""
            if oct_util > 1.0:
                problem = f"{'rear' if rear else 'front'} axle needs {100 * oct_util:.0f} % of the friction octagon"
            elif abs(st.delta) >= delta_max - 1e-9 or not st.converged:
                problem = f"{'rear' if rear else 'front'} steering beyond +-{cfg.mpc.delta_max:g} deg"
            elif abs(F_lat) >= (1.0 - alloc.epsilon) * cap or abs(alpha) > peak_slip(kind, Fz, veh.mu, B, C) + 1e-9:
                problem = f"{'rear' if rear else 'front'} tire past its peak"
            axles.append((st, util, oct_util, alpha, problem))
        worst = max(axles[0][2], axles[1][2])
        problems = [ax[4] for ax in axles if ax[4]]
        if not problems and worst < best_key:
            best, best_key = (lam, u, axles), worst
        if worst < fallback_key:
            fallback, fallback_key = (lam, u, axles), worst
    chosen = best if best is not None else fallback
    lam, u, axles = chosen
    (sf, uf, of, af, pf), (sr, ur, orr, ar, pr) = axles
    reason = "" if best is not None else (pf or pr or "no split with both axles steerable inside the octagon")
    return {
        "exists": best is not None, "values": "steady" if best is not None else "request", "reason": reason,
        "radius": radius, "speed": speed, "beta_deg": beta_deg,
        "omega": omega, "split": float(lam),
        "FXf": u[0], "FXr": u[1], "FYf": u[2], "FYr": u[3],
        "delta_f_deg": math.degrees(sf.delta), "delta_r_deg": math.degrees(sr.delta),
        "torque_f": sf.torque, "torque_r": sr.torque,
        "alpha_f_deg": math.degrees(af), "alpha_r_deg": math.degrees(ar),
        "util_f": uf, "util_r": ur, "octagon_util_f": of, "octagon_util_r": orr,
    }


def _run_speeds(path, cfg: Config, s: np.ndarray) -> np.ndarray:
    """The reference speed (m/s) at arc lengths ``s``: the path's speed profile where it has one, else [scenario] v_ref."""
    v = path.v_ref_ahead(0.0, s)
    return np.full(len(s), cfg.scenario.v_ref) if v is None else v


def _run_samples(path, cfg: Config, n: int) -> np.ndarray:
    """Arc lengths (m) over what the run can drive: its duration at the fastest reference speed (the path's speed
    profile or [scenario] v_ref), one lap of a closed path at most."""
    duration = cfg.scenario.duration or path.default_duration
    lap = path.length if math.isfinite(path.length) else 0.0
    v_path = _run_speeds(path, cfg, np.linspace(0.0, lap, 200)) if lap else np.array([cfg.scenario.v_ref])
    v_max = max(cfg.scenario.v_ref, float(np.max(v_path)))
    return np.linspace(0.0, min(v_max * duration, path.length), n)


def drift_demands(path, cfg: Config, params, n: int = 2000) -> list[tuple[float, float, float]]:
    """(|kappa| 1/m, beta deg, v m/s) to check for a run of the sideslip controller: at each reference speed of the
    run (to 0.1 m/s: [scenario] v_ref, or the path's speed profile), each sideslip asked for (its constant beta_ref,
    or, on a path with a drift profile, not in the paper, each value of the profile to 1 deg) at the tightest
    curvature where it is asked for. Straights and grip (beta 0) ask for no drift."""
    s = _run_samples(path, cfg, n)
    kappa = np.abs([path.point(si).kappa_r for si in s])
    beta = np.full(len(s), params.beta_ref) if path.drift is None else np.degrees(path.beta_star_ahead(0.0, s))
    speed = _run_speeds(path, cfg, s)
    worst: dict[tuple[float, float], tuple[float, float, float]] = {}
    for k, b, v in zip(kappa, beta, speed):
        if k < params.kappa_straight or b == 0.0:
            continue
        key = (float(round(b)), round(float(v), 1))
        if key not in worst or k > worst[key][0]:
            worst[key] = (float(k), float(b), float(v))
    return sorted(worst.values(), key=lambda kbv: (kbv[1], kbv[2]))


def refuse_without_equilibrium(cfg: Config, params, path) -> None:
    """ConfigError (one line) if the sideslip controller's request has no equilibrium in its own model.

    Checked at the tightest curvature of the run (the steering and grip demands both grow with
    |kappa| at a given beta and v), for each sideslip a path's drift profile asks for and each speed of
    its speed profile; a path with no curve asks for no drift.
    """
    for kappa, beta, v in drift_demands(path, cfg, params):
        R = 1.0 / kappa
        eq = equilibrium(cfg, R, v, beta)
        if not eq["exists"]:
            where = " (the path's drift profile)" if path.drift is not None else ""
            raise ConfigError(f"sideslip-mpc: no drift equilibrium at R {R:.1f} m, v {v:g} m/s, beta {beta:g} deg{where} "
                              f"in the controller's model ({eq['reason']}); controller.check_equilibrium=false runs anyway")


BETA_STEP_DEG = 2.5
"""Step (deg) by which :func:`largest_drift` lowers a sideslip that has no equilibrium."""


def largest_drift(cfg: Config, radius: float, speed: float, beta_deg: float) -> float | None:
    """Not in the paper: the sideslip (deg, the sign of ``beta_deg``) nearest ``beta_deg`` in steps of BETA_STEP_DEG
    toward 0, grip (0) included, whose drift on ``radius`` (m, > 0 left) at ``speed`` (m/s) has an equilibrium in the
    controller's model (:func:`equilibrium`); None where none has, grip included (the speed is more than the
    model's road holds on that radius at any sideslip in reach; docs/identification.md eq. I.5)."""
    b = abs(beta_deg)
    while b > 0.0:
        if equilibrium(cfg, radius, speed, math.copysign(b, beta_deg))["exists"]:
            return math.copysign(b, beta_deg)
        b -= BETA_STEP_DEG
    return 0.0 if equilibrium(cfg, radius, speed, 0.0)["exists"] else None


def equilibrium_map(cfg: Config, radii, speeds, betas_deg=None) -> dict:
    """Which sideslips the controller's model can hold, over a grid of radius and speed.

    Returns ``{"radii", "speeds", "betas_deg", "exists"}`` with ``exists[i, j, k]`` for radius i,
    speed j, beta k (left turns; right turns mirror), and ``beta_min_deg``/``beta_max_deg`` (i, j):
    the range of feasible beta (NaN where none).
    """
    radii, speeds = np.asarray(radii, float), np.asarray(speeds, float)
    betas = np.arange(-45.0, 0.01, 1.0) if betas_deg is None else np.asarray(betas_deg, float)
    exists = np.zeros((len(radii), len(speeds), len(betas)), dtype=bool)
    for i, R in enumerate(radii):
        for j, v in enumerate(speeds):
            for k, b in enumerate(betas):
                exists[i, j, k] = equilibrium(cfg, float(R), float(v), float(b))["exists"]
    lo = np.full((len(radii), len(speeds)), np.nan)
    hi = np.full_like(lo, np.nan)
    for i in range(len(radii)):
        for j in range(len(speeds)):
            held = betas[exists[i, j]]
            if len(held):
                lo[i, j], hi[i, j] = held.min(), held.max()
    return {"radii": radii, "speeds": speeds, "betas_deg": betas, "exists": exists,
            "beta_min_deg": lo, "beta_max_deg": hi}


def plot_equilibrium_map(emap: dict, out_path=None):
    """Figure: one panel per speed, the band of sideslip the controller's model holds against radius (shaded
    between its two ends; a radius with none held is marked). Returns the figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    speeds, radii = emap["speeds"], emap["radii"]
    fig, axes = plt.subplots(1, len(speeds), figsize=(2.6 * len(speeds) + 0.8, 4.2), sharey=True, squeeze=False)
    for j, (ax, v) in enumerate(zip(axes[0], speeds)):
        lo, hi = emap["beta_min_deg"][:, j], emap["beta_max_deg"][:, j]
        ax.fill_between(radii, lo, hi, color=f"C{j}", alpha=0.3, lw=0, label="held")
        ax.plot(radii, lo, "o-", ms=3, color=f"C{j}", label="most negative beta held")
        ax.plot(radii, hi, "s--", ms=3, color=f"C{j}", lw=0.8, label="least negative beta held")
        none = np.isnan(lo)
        if none.any():
            ax.plot(radii[none], np.zeros(none.sum()), "kx", ms=7, label="none held")
        ax.set_title(f"v = {v:g} m/s", fontsize=10)
        ax.set_xlabel("radius R [m]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("sideslip beta held [deg]")
    axes[0, 0].legend(fontsize=7, loc="center right")
    fig.suptitle("Steady drifts of the controller's model (left turns; right turns mirror): "
                 "every beta in the shaded band has an equilibrium", fontsize=10)
    fig.tight_layout()
    if out_path is not None:
        fig.savefig(out_path, dpi=120)
    return fig


from driftlab.experiments.plant_equilibrium import plant_equilibrium  # noqa: E402,F401  (uses equilibrium)
