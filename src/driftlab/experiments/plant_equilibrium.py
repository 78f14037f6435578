"""The double-track plant's steady drift for (R, v, beta), by root finding on its own equations. Not in the paper.

Body frame, steady circle: the inertial acceleration is omega x V, so the wheels' body forces minus drag give
m (-omega v_y, omega v_x) and no yaw moment; each wheel spins steadily, T_i = r F_x,i + M_rr,i, with the axle
torque split equally between its wheels (as the plant does); the loads follow from the same accelerations (the
plant's quasi-static transfer). Unknowns: the steering angles, four slip ratios and the axle torques the true
drivetrain (``[vehicle] drivetrain``) has. 4WD-4WS has one degree more than the balances: the front share of the
total torque is fixed per solve (``splits``). 4WD-FWS has none. RWD-FWS and FWD-FWS have one too few: the sideslip
is an unknown (docs/derivations.md section 14), started from the controller's model's.
"""

from __future__ import annotations

import math

from driftlab.config import Config
from driftlab.drivetrain import FRONT, REAR, drivetrain_of
from driftlab.experiments.drive_equilibrium import BETA_MATCH_DEG

Z_DF, Z_DR, Z_KAPPA, Z_TF, Z_TR = 0, 1, 2, 6, 7
"""Entries of the full unknown vector: steering angles (rad), four slip ratios, axle torques (N m)."""
KAPPA_STARTS = (0.0, 0.05, 0.1, 0.2, 0.4)
"""First iterates of the driven wheels' slip ratio for a drivetrain without the 4WD-4WS split (a drift spins them)."""


def _wheels(z, state, geom, tire, Fz, r, fr, veps):
    """Per wheel: (fx, fy, body fx, body fy, rolling-resistance torque, x_i, y_i, axle) at unknowns ``z``."""
    vx, vy, om = state
    out = []
    for i, (xi, yi, axle) in enumerate(geom):
        d = z[Z_DF] if axle == 0 else z[Z_DR]
        cd, sd = math.cos(d), math.sin(d)
        ub, wb = vx - om * yi, vy + om * xi
        u, w = cd * ub + sd * wb, -sd * ub + cd * wb
        den = max(abs(u), veps)
        fx, fy, _ = tire(z[Z_KAPPA + i], w / den, Fz[i], axle != 0)
        vr = u + z[Z_KAPPA + i] * den  # Omega r
        Mrr = fr * Fz[i] * r * vr / math.sqrt(vr * vr + 0.01)
        out.append((fx, fy, cd * fx - sd * fy, sd * fx + cd * fy, Mrr, xi, yi, axle))
    return out


def _first_iterate(dt, guess: dict, share, kappa0: float, T_tot: float, r: float) -> list[float]:
    """The full unknown vector to start from: the controller's model's steady state ``guess``; for 4WD-4WS the torque
    ``T_tot`` split by ``share``, otherwise the driven wheels spinning at slip ratios ``kappa0`` (a drift's do)."""
    if dt.full:
        return [math.radians(guess["delta_f_deg"]), math.radians(guess["delta_r_deg"]), 0.0, 0.0, 0.0, 0.0,
                share * T_tot, (1 - share) * T_tot]
    kf = math.copysign(kappa0, guess.get("torque_f", 0.0)) if dt.driven[FRONT] else 0.0
    kr = math.copysign(kappa0, guess.get("torque_r", 0.0)) if dt.driven[REAR] else 0.0
    # the unsteered rear's torque from the force it delivers (eq. 2's axle may be asked beyond its circle)
    return [math.radians(guess.get("delta_f_deg", 0.0)), 0.0, kf, kf, kr, kr, guess.get("torque_f", 0.0),
            guess.get("FXr", 0.0) * r]


def plant_equilibrium(cfg: Config, radius: float, speed: float, beta_deg: float,
                      splits=(-1.0, -0.5, 0.0, 0.2, 0.35, 0.5, 0.65, 0.8, 1.0, 1.5, 2.0), solve_speed: bool = False) -> dict:
    """The steady state of the module doc. Exists if a solve converges with the steering within +-delta_max and
    every wheel torque within the motor limit. Keys as :func:`driftlab.experiments.equilibrium.equilibrium` where
    they apply, plus ``wheel_util`` (four), ``kappa`` (four) and, for a two-input drivetrain, ``beta_requested_deg``
    (``beta_deg`` is then the sideslip solved for). ``solve_speed`` (a two-input drivetrain only; not in the paper):
    beta is held at ``beta_deg`` and the speed is the unknown instead, from ``speed`` as its first iterate (eq. 16.1
    on the truth: the speed at which the plant holds that drift); ``speed`` in the result is the one solved (and
    ``speed_solved`` says so)."""
    from scipy.optimize import least_squares

    from driftlab.experiments.equilibrium import equilibrium  # here: equilibrium re-exports this module's function
    from driftlab.plants.double_track import P_FR, P_KD, P_M, P_MU, P_R, P_TMAX, P_VEPS, _loads

    P, geom, tire = _truth_model(cfg)
    m, r, kd, fr, veps, Tmax = P[P_M], P[P_R], P[P_KD], P[P_FR], P[P_VEPS], P[P_TMAX]
    dt = drivetrain_of(cfg.vehicle)
    delta_max = math.radians(cfg.mpc.delta_max)
    guess = equilibrium(cfg, radius, speed, beta_deg)  # the controller's model as the first iterate
    beta_free = sum(dt.driven) + sum(dt.steered) < 3
    solve_speed = solve_speed and beta_free  # a car with inputs to spare holds any beta at any speed it reaches
    free = [Z_DF] + ([Z_DR] if dt.steered[REAR] else []) + list(range(Z_KAPPA, Z_KAPPA + 4)) \
        + ([Z_TF] if dt.driven[FRONT] else []) + ([Z_TR] if dt.driven[REAR] else [])

    def state_at(beta, v):
        om = v / radius
        vx, vy = v * math.cos(beta), v * math.sin(beta)
        ax, ay = -om * vy, om * vx
        return (vx, vy, om), ax, ay, _loads(ax, ay, P)

    beta_req = math.radians(beta_deg)

    def unpack(x):
        z = [0.0] * 8
        for k, j in enumerate(free):
            z[j] = x[k]
        if not beta_free:
            return z, state_at(beta_req, speed)
        return z, (state_at(beta_req, x[-1]) if solve_speed else state_at(x[-1], speed))

    def residual(x, share):
        z, (st, ax, ay, Fz) = unpack(x)
        vx, vy, _ = st
        v = x[-1] if solve_speed else speed
        w = _wheels(z, st, geom, tire, Fz, r, fr, veps)
        sFx = sum(q[2] for q in w) - kd * v * vx
        sFy = sum(q[3] for q in w) - kd * v * vy
        Mz = sum(q[5] * q[3] - q[6] * q[2] for q in w)
        res = [(sFx - m * ax) / (m * 9.81), (sFy - m * ay) / (m * 9.81), Mz / (m * 9.81 * 1.0)]
        for q in w:
            T_i = 0.5 * (z[Z_TF] if q[7] == 0 else z[Z_TR])
            res.append((T_i - r * q[0] - q[4]) / 1000.0)
        if dt.full:
            res.append((z[Z_TF] - share * (z[Z_TF] + z[Z_TR])) / 1000.0)
        return res

    last = [speed] if solve_speed else [math.radians(guess.get("beta_deg", beta_deg))] if beta_free else []
    best = None
    T_tot = guess.get("torque_f", 0.0) + guess.get("torque_r", 0.0)
    starts = [(share, 0.0) for share in splits] if dt.full else [(None, k) for k in KAPPA_STARTS]
    for share, kappa0 in starts:
        z0 = _first_iterate(dt, guess, share, kappa0, T_tot, r)
        sol = least_squares(residual, [z0[j] for j in free] + last, args=(share,), xtol=1e-12, ftol=1e-12, gtol=1e-12)
        z, (st, _, _, Fz) = unpack(sol.x)
        worst = float(max(abs(x) for x in sol.fun))  # (not `residual`: the function solved above)
        cand = _candidate(dt, z, _wheels(z, st, geom, tire, Fz, r, fr, veps), Fz, P[P_MU], share, worst,
                          abs(z[Z_DF]) <= delta_max and abs(z[Z_DR]) <= delta_max,
                          max(abs(z[Z_TF]), abs(z[Z_TR])) <= 2 * Tmax)
        if solve_speed:
            cand["speed_solved"] = float(sol.x[-1])  # kept in the result: the speed was an unknown
        elif beta_free:
            cand.update({"beta_deg": math.degrees(sol.x[-1]), "beta_requested_deg": beta_deg})
        key = (not cand["exists"], abs(cand.get("beta_deg", beta_deg) - beta_deg), max(cand["wheel_util"]))
        if best is None or key < best[0]:
            best = (key, cand)
    v = best[1]["speed_solved"] if solve_speed else speed
    return _verdict(best[1], radius, v, v / radius, dt.name, beta_deg)


def _candidate(dt, z, wheels, Fz, mu, share, worst: float, steer_ok: bool, torque_ok: bool) -> dict:
    """One solve's result: its steering, torques, slips, wheel utilizations and whether it is a steady state within
    the limits (the balances to 1e-7 in m g, the steering, the motors), with why not."""
    balanced = worst < 1e-7
    ok = bool(balanced and steer_ok and torque_ok)
    util = [math.hypot(q[0], q[1]) / (mu * Fz[i]) if Fz[i] > 0 else math.inf for i, q in enumerate(wheels)]
    drive = {"split": share} if dt.full else {"drive": "rear axle" if dt.driven[REAR] else "front axle"}
    return {"exists": ok, **drive, "delta_f_deg": math.degrees(z[Z_DF]), "delta_r_deg": math.degrees(z[Z_DR]),
            "torque_f": float(z[Z_TF]), "torque_r": float(z[Z_TR]), "kappa": [float(k) for k in z[Z_KAPPA:Z_KAPPA + 4]],
            "wheel_util": util, "residual": worst, "why": "" if ok else _why_not(balanced, steer_ok, worst)}


def truth_plant(cfg: Config):
    """The double-track plant of ``cfg`` (its [plant] section, or the defaults where ``cfg`` runs another plant):
    the truth, not the belief."""
    from driftlab.plants.double_track import DoubleTrackParams, DoubleTrackPlant

    params = cfg.plant.params if isinstance(cfg.plant.params, DoubleTrackParams) else DoubleTrackParams()
    return DoubleTrackPlant(cfg.vehicle, params, section=cfg.tire)


def _truth_model(cfg: Config) -> tuple:
    """(model parameters, wheel geometry, wheel tyre) of :func:`truth_plant`."""
    plant = truth_plant(cfg)
    return plant.model_params, plant.wheel_geometry, plant.wheel_tire


def _why_not(balanced: bool, steer_ok: bool, residual: float) -> str:
    """Why the best solve is no equilibrium, in the order that decides it: the balances first (then no steering or
    torque could hold the case), then the steering limit, then the motors'."""
    if not balanced:
        return (f"the force and moment balances do not close (best residual {residual:.2g}, forces in m g): no steady "
                "state at this R and v from any start tried")
    if not steer_ok:
        return "the steady state needs steering beyond mpc.delta_max"
    return "the steady state needs wheel torque beyond the motors' limit"


def _verdict(out: dict, radius: float, speed: float, om: float, drivetrain: str, beta_deg: float) -> dict:
    """The best solve ``out`` with the case (R m, v m/s, omega rad/s) and why it is no equilibrium, if it is not
    (no solve within the limits, or a drivetrain whose sideslip is not the one asked for)."""
    out.setdefault("beta_deg", beta_deg)
    why = out.pop("why", "")
    out.update({"radius": radius, "speed": speed, "omega": om, "drivetrain": drivetrain,
                "values": "steady" if out["residual"] < 1e-7 else "request",
                "reason": "" if out["exists"] else why or "no solve within the limits"})
    if out["exists"] and abs(out["beta_deg"] - beta_deg) > BETA_MATCH_DEG:
        out.update({"exists": False, "reason": f"{drivetrain} holds beta {out['beta_deg']:.1f} deg at this R and v, "
                                               f"not {beta_deg:g}"})
    return out


def settle(plant, eq: dict) -> None:
    """Put a double-track ``plant`` in the steady state ``eq`` of :func:`plant_equilibrium` (state, actuators
    settled at its command, wheel spins from its slip ratios, the loads' accelerations of the circle)."""
    from driftlab.plants.double_track import IAX, IAY, IDF, IDR, IT, IW
    from driftlab.signals import Measurement

    v, om = eq["speed"], eq["speed"] / eq["radius"]
    b = math.radians(eq["beta_deg"])
    plant.reset(Measurement(0.0, 0.0, 0.0, b, om, v))
    s = plant.state
    df, dr = math.radians(eq["delta_f_deg"]), math.radians(eq["delta_r_deg"])
    s[IDF], s[IDR] = df, dr
    vx, vy = v * math.cos(b), v * math.sin(b)
    s[IAX], s[IAY] = -om * vy, om * vx
    for i, (xi, yi, axle) in enumerate(plant.wheel_geometry):
        d = df if axle == 0 else dr
        u = math.cos(d) * (vx - om * yi) + math.sin(d) * (vy + om * xi)
        s[IW + i] = u * (1.0 + eq["kappa"][i]) / plant.vehicle.r
        s[IT + i] = 0.5 * (eq["torque_f"] if axle == 0 else eq["torque_r"])
