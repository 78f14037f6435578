"""Checks of a log before and after identification that say, in one line, why a fit would be wrong (not in the
paper; docs/identification.md, eq. I.45-I.47): torques in the wrong unit, and a yaw inertia the log (or the
axle model) cannot carry."""

from __future__ import annotations

import math

import numpy as np

from driftlab.errors import DriftlabInputError

TORQUE_SCALE_MAX = 10.0
"""The drive torques are refused where the force they imply explains m times the measured acceleration on the
straight steps only with a factor beyond this (either way): a unit slip is a factor of 100 or 1000 (eq. I.45);
a right unit gives 0.67-1.0 on every shipped car and plant (docs/identification.md)."""
STRAIGHT_STEER = math.radians(2.0)
"""A step is straight where both steering angles are within this (a steered axle's lateral force then adds at
most sin(2 deg) = 3.5 % of itself to the longitudinal sum, eq. I.45)."""
STRAIGHT_MIN, CORRELATION_MIN = 20, 0.5
"""The check judges only a log with at least STRAIGHT_MIN straight steps over which the torques' force and the
measured one correlate at least this well (otherwise the torques did not move the car there: no verdict)."""
UNIT_NAMES = {3: "kN m", 2: "hN m", 1: "daN m", -1: "dN m", -2: "N cm", -3: "N mm"}
"""A factor 10^k between the force the torques imply and the measured one, as the unit the log's torques are
likely in (N m expected)."""


def motion_forces(x0: np.ndarray, x1: np.ndarray, dt: np.ndarray, m: float) -> tuple[np.ndarray, ...]:
    """Eq. 1 inverted over each step (I.22), at the step's midpoint ``mid`` of the states (beta, omega, v):
    y_1 = m v (beta' + omega) (N), omega' (rad/s²) and y_3 = m v' (N), with the body-frame longitudinal and
    lateral sums F_X = y_3 cos beta - y_1 sin beta, F_Y = y_1 cos beta + y_3 sin beta. Returns (mid, y_1,
    omega', y_3, F_X, F_Y)."""
    mid = 0.5 * (x0 + x1)
    beta, omega, v = mid[:, 0], mid[:, 1], mid[:, 2]
    y1 = m * v * ((x1[:, 0] - x0[:, 0]) / dt + omega)
    omega_dot = (x1[:, 1] - x0[:, 1]) / dt
    y3 = m * (x1[:, 2] - x0[:, 2]) / dt
    cb, sb = np.cos(beta), np.sin(beta)
    return mid, y1, omega_dot, y3, y3 * cb - y1 * sb, y1 * cb + y3 * sb


def torque_scale(x0: np.ndarray, x1: np.ndarray, dt: np.ndarray, cmd: np.ndarray, vehicle) -> tuple[float, float, int]:
    """(slope, correlation, steps) of eq. I.45 on the straight steps: the body-frame longitudinal force the motion
    implies, F_X = m (v' cos beta - v (beta' + omega) sin beta) (eq. 1 inverted, I.22), against the torques' force
    (torque_f + torque_r) / r, fitted with an intercept (drag, rolling resistance). ``cmd`` as identify's samples
    (actuators the car lacks already zero)."""
    straight = (np.abs(cmd[:, 0]) <= STRAIGHT_STEER) & (np.abs(cmd[:, 1]) <= STRAIGHT_STEER)
    if straight.sum() < STRAIGHT_MIN:
        return math.nan, math.nan, int(straight.sum())
    FX = motion_forces(x0[straight], x1[straight], dt[straight], vehicle.m)[4]
    Ft = (cmd[straight, 2] + cmd[straight, 3]) / vehicle.r
    if np.std(Ft) <= 0 or np.std(FX) <= 0:
        return math.nan, 0.0, int(straight.sum())
    corr = float(np.corrcoef(Ft, FX)[0, 1])
    slope = float(np.linalg.lstsq(np.column_stack((Ft, np.ones_like(Ft))), FX, rcond=None)[0][0])
    return slope, corr, int(straight.sum())


def check_torque_units(x0, x1, dt, cmd, vehicle, driven: tuple[str, ...]) -> None:
    """Refuse, naming the columns ``driven`` and the unit they are likely in, torques whose force explains the
    straight steps' measured force only by a factor beyond TORQUE_SCALE_MAX (eq. I.45-I.46)."""
    slope, corr, n = torque_scale(x0, x1, dt, cmd, vehicle)
    if not (np.isfinite(slope) and corr >= CORRELATION_MIN) or 1 / TORQUE_SCALE_MAX <= slope <= TORQUE_SCALE_MAX:
        return
    k = round(math.log10(slope)) if slope > 0 else None
    cols = " and ".join(driven)
    evidence = (f"on its {n} straight steps m times the measured acceleration is {slope:.3g} times the force they "
                f"imply ((torque_f + torque_r) / r, correlation {corr:.2f})")
    body = f"the body (m {vehicle.m:g} kg, r {vehicle.r:g} m) is another car's than the log's"
    if k in UNIT_NAMES:  # a power of ten a unit names: most likely that unit, the body second
        raise DriftlabInputError(f"the log's {cols} are likely in {UNIT_NAMES[k]}, not N m: {evidence}; identify reads "
                                 f"axle torques in N m (or {body})")
    raise DriftlabInputError(f"the log's {cols} and the body do not agree: {evidence}; either {body}, or the torques "
                             "are not axle torques in N m")


IZ_SD_MAX = 0.05
"""A fitted I_z whose standard error (Newey-West, eq. I.43) is above this share of it is refused."""


def check_inertia(Iz: float, sd: float, yaw_misfit: float, inertial: float) -> None:
    """Refuse an I_z whose standard error is above IZ_SD_MAX of it, saying why (eq. I.47): where the log has yaw
    accelerations (the inertial moment I_z omega', RMS ``inertial`` N m, at least a tenth of the yaw moment the
    fitted model leaves unexplained, RMS ``yaw_misfit`` N m) and that misfit is above a tenth of them, the model's
    yaw equation does not explain the log; else the log lacks yaw accelerations. (The tenths choose the message,
    not the verdict.)"""
    if sd <= IZ_SD_MAX * Iz:
        return
    head = (f"I_z {Iz:.4g} +- {sd:.3g} kg m^2 ({100 * sd / Iz:.1f} %, more than {100 * IZ_SD_MAX:.0f} %) is not "
            "identifiable from this log")
    if 0.1 * inertial < yaw_misfit < 10.0 * inertial:
        raise DriftlabInputError(f"{head}: the model's yaw moment leaves {yaw_misfit:.0f} N m (RMS) unexplained against "
                                 f"an inertial moment I_z omega' of {inertial:.0f} N m; the axle model (eq. 1: a F_Yf - "
                                 "b F_Yr) lacks what a four-wheel car adds (left/right forces under load transfer): "
                                 "fit without --fit-Iz and give the car's I_z")
    raise DriftlabInputError(f"{head}: the log does not carry the yaw inertia; it needs yaw accelerations (steps, "
                             "reversals)")
