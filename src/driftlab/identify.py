"""Identification of the belief's tyre from a log: mu and (B, C) per axle of eq. 2 (issue 23 item 2, in part).
Not in the paper; docs/identification.md.

The same measurement as the online estimate (:mod:`driftlab.friction`): over each logged step the
generalized forces the motion implies, y = (m v (beta' + omega), I_z omega', m v') (I.1), against eq. 1's
right-hand side under the belief's eq. 2 at eq. 3's slip and the applied steering and torques, h(theta)
(I.2), now with theta = (mu, B_f, C_f, B_r, C_r) all free: nonlinear least squares over the whole log,
each equation scaled by its force scale (m g, the moment's (a + b)/2 m g). Uncertainty: the covariance
s^2 (J' J)^-1 of the scaled residuals at the optimum (s^2 their mean square over n - 5 degrees of freedom).

What a log cannot give: eq. 2 below its peak is mu Fz sin(C atan(B alpha)) with only the slope mu C B Fz
and the curvature seen, so mu and C of an axle whose slip never passes its peak are not identifiable
(refused, naming the axle); the body (m, I_z, a, b, r) is taken as known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from driftlab.errors import DriftlabInputError
from driftlab.friction import F_P1F, F_P1R, F_P2F, F_P2R, generalized_forces
from driftlab.kernels import jit
from driftlab.models.bicycle import axle_velocity_angles
from driftlab.tires.simple_mf import peak_slip

LOG_COLUMNS = ("t", "beta", "omega", "v", "delta_f", "delta_r", "torque_f", "torque_r")
"""What a log must have (SI units, rad): time, sideslip, yaw rate, speed, steering angles, axle drive torques
(row k: the state at t_k and the command held over [t_k, t_k+1], as a run's timeseries.csv)."""
NAMES = ("mu", "B_f", "C_f", "B_r", "C_r")
"""The identified parameters, in order."""


@dataclass(frozen=True)
class TyreFit:
    """The identified belief and its standard errors."""

    values: dict[str, float]
    sd: dict[str, float]
    samples: int
    rms_residual: float
    """RMS of the scaled residuals (share of m g)."""


@jit
def _residuals(theta: np.ndarray, mid: np.ndarray, cmd: np.ndarray, y: np.ndarray, P: np.ndarray,
               scale: np.ndarray) -> np.ndarray:
    """(y - h(theta)) / scale for every sample, flattened (3 a sample)."""
    Q = P.copy()
    Q[F_P1F], Q[F_P2F], Q[F_P1R], Q[F_P2R] = theta[1], theta[2], theta[3], theta[4]
    n = mid.shape[0]
    out = np.empty(3 * n)
    for k in range(n):
        h = generalized_forces(mid[k, 0], mid[k, 1], mid[k, 2], cmd[k, 0], cmd[k, 1], cmd[k, 2], cmd[k, 3],
                               theta[0], theta[0], Q)
        for i in range(3):
            out[3 * k + i] = (y[k, i] - h[i]) / scale[i]
    return out


def log_samples(log: dict[str, np.ndarray], m: float, Iz: float, v_min: float = 3.0):
    """(mean states (n, 3), commands (n, 4), generalized forces y (n, 3)) of a log's steps (module doc)."""
    missing = [c for c in LOG_COLUMNS if c not in log]
    if missing:
        raise DriftlabInputError(f"the log has no column {missing[0]!r}; a log needs {', '.join(LOG_COLUMNS)}")
    t, b, w, v = (np.asarray(log[c], dtype=float) for c in ("t", "beta", "omega", "v"))
    dt = np.diff(t)
    mid = np.column_stack((0.5 * (b[1:] + b[:-1]), 0.5 * (w[1:] + w[:-1]), 0.5 * (v[1:] + v[:-1])))
    cmd = np.column_stack([np.asarray(log[c], dtype=float)[:-1] for c in ("delta_f", "delta_r", "torque_f", "torque_r")])
    y = np.column_stack((m * mid[:, 2] * (np.diff(b) / dt + mid[:, 1]), Iz * np.diff(w) / dt, m * np.diff(v) / dt))
    keep = (mid[:, 2] >= v_min) & np.all(np.isfinite(y), axis=1) & (dt > 0)
    return mid[keep], cmd[keep], y[keep]


def fit_tyre(log: dict[str, np.ndarray], vehicle, start=None) -> TyreFit:
    """theta = (mu, B_f, C_f, B_r, C_r) of eq. 2 fitted to ``log`` (columns LOG_COLUMNS) for the body ``vehicle``
    (a VehicleParams: m, Iz, a, b, r, static loads), from ``start`` (default: mu 1, the paper's B, C). Refuses,
    in one line, a log in which an axle's slip never passes its fitted peak."""
    from scipy.optimize import least_squares

    from driftlab.config import TireParams

    x0 = np.array(start if start is not None else (1.0, TireParams.B_f, TireParams.C_f, TireParams.B_r, TireParams.C_r))
    mid, cmd, y = log_samples(log, vehicle.m, vehicle.Iz)
    if len(y) < 2 * len(NAMES):
        raise DriftlabInputError(f"the log has {len(y)} usable steps (speed >= 3 m/s); too few to fit {len(NAMES)} parameters")
    P = np.array((vehicle.m, vehicle.Iz, vehicle.a, vehicle.b, vehicle.Fz_f, vehicle.Fz_r, 0, x0[1], x0[2], 0, x0[3],
                  x0[4], vehicle.r), dtype=float)
    w = vehicle.m * vehicle.g
    scale = np.array((w, 0.5 * (vehicle.a + vehicle.b) * w, w))
    sol = least_squares(_residuals, x0, args=(mid, cmd, y, P, scale), method="trf", x_scale=np.abs(x0),
                        bounds=([0.05, -np.inf, 1.0 + 1e-6, -np.inf, 1.0 + 1e-6], [3.0, -1e-3, 2.0 - 1e-6, -1e-3, 2.0 - 1e-6]),
                        xtol=1e-14, ftol=1e-14, gtol=1e-14)
    th = sol.x
    for rear, (iB, iC) in enumerate(((1, 2), (3, 4))):
        a0 = np.array([axle_velocity_angles(b, om, v, vehicle.a, vehicle.b)[rear] for b, om, v in mid]) - cmd[:, rear]
        if np.max(np.abs(a0)) <= peak_slip(th[iB], th[iC]):
            axle = "rear" if rear else "front"
            raise DriftlabInputError(f"the log has no slip past the {axle} tyre's peak (largest |alpha| "
                                     f"{math.degrees(np.max(np.abs(a0))):.1f} deg): mu and C_{axle[0]} are not "
                                     f"identifiable from it (only the cornering stiffness mu C B Fz)")
    dof = max(len(sol.fun) - len(th), 1)
    s2 = float(sol.fun @ sol.fun) / dof
    cov = s2 * np.linalg.pinv(sol.jac.T @ sol.jac)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return TyreFit(dict(zip(NAMES, map(float, th))), dict(zip(NAMES, map(float, sd))), len(y), math.sqrt(s2))


def read_log(path) -> tuple[dict[str, np.ndarray], "Path | None"]:
    """A log's columns: a run folder (its timeseries.csv; and its config.toml, returned, whose belief body the fit
    takes) or a CSV with a header row naming LOG_COLUMNS (SI units, rad). One-line errors."""
    from pathlib import Path

    from driftlab.results import read_timeseries

    p = Path(path)
    if p.is_dir():
        if not (p / "timeseries.csv").is_file():
            raise DriftlabInputError(f"{p} is a folder without timeseries.csv: not a run folder")
        cfg = p / "config.toml"
        return read_timeseries(p / "timeseries.csv"), (cfg if cfg.is_file() else None)
    if not p.is_file():
        raise DriftlabInputError(f"log {p}: no such file or folder")
    try:
        return read_timeseries(p), None
    except (ValueError, UnicodeDecodeError, IndexError) as exc:
        raise DriftlabInputError(f"log {p} is not a CSV with a header row of {', '.join(LOG_COLUMNS)} ({exc})") from None


def belief_table(fit: TyreFit) -> dict:
    """The TOML tables of the identified belief, ``[controller.vehicle] mu`` and ``[controller.tire]`` (the truth's
    sections are never written)."""
    v = fit.values
    return {"controller": {"vehicle": {"mu": v["mu"]},
                           "tire": {"kind": "mf", "B_f": v["B_f"], "C_f": v["C_f"], "B_r": v["B_r"], "C_r": v["C_r"]}}}
