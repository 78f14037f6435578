"""Standard errors of a least-squares fit whose residuals are serially correlated (not in the paper;
docs/identification.md, eq. I.40-I.44).

Successive steps of a closed-loop log are not independent draws: the misfit of one step is nearly that of
the next (measured on an excite log: lag-1 autocorrelation 0.76-0.89 per equation). The textbook s^2 (J'J)^-1
assumes white residuals and is then too small by about sqrt((1 + rho) / (1 - rho)) (eq. I.42). Here: the
Newey-West sandwich (Bartlett weights, eq. I.43) of the steps' scores, lags only within a contiguous stretch of
the log, its bandwidth by Andrews' AR(1) plug-in rule (eq. I.44).
"""

from __future__ import annotations

import math

import numpy as np

BARTLETT_CONSTANT = 1.1447
"""Andrews (1991, eq. 6.2) for the Bartlett kernel: L = 1.1447 (alpha n)^(1/3)."""
RHO_MAX = 0.97
"""An AR(1) coefficient of a score is held at most here (Andrews and Monahan 1992) so that L stays finite."""


def step_scores(J: np.ndarray, r: np.ndarray, rows: int) -> np.ndarray:
    """Each step's score g_k = sum of J_i' r_i over its ``rows`` consecutive residual rows (eq. I.41), (n, p)."""
    n = len(r) // rows
    return (J * r[:, None]).reshape(n, rows, J.shape[1]).sum(axis=1)


def lag_products(G: np.ndarray, new: np.ndarray, lag: int) -> np.ndarray:
    """sum_k g_k g_{k-lag}' over the steps k whose stretch (``new`` marks a stretch's first step) holds k - lag."""
    n = G.shape[0]
    if lag >= n:
        return np.zeros((G.shape[1], G.shape[1]))
    stretch = np.cumsum(new)
    same = stretch[lag:] == stretch[:-lag] if lag else np.ones(n, bool)
    return G[lag:][same].T @ G[:n - lag][same]


def bartlett_lags(G: np.ndarray, new: np.ndarray) -> int:
    """Andrews' AR(1) plug-in bandwidth (eq. I.44): each score's rho_a, sigma_a^2 of an AR(1) fitted within the
    stretches, alpha = sum 4 rho^2 s^4 / ((1 - rho)^6 (1 + rho)^2) / sum s^4 / (1 - rho)^4, L = 1.1447 (alpha n)^(1/3)."""
    stretch = np.cumsum(new)
    same = stretch[1:] == stretch[:-1]
    if not same.any():
        return 0
    a, b = G[1:][same], G[:-1][same]
    den = np.sum(b * b, axis=0)
    seen = den > 0
    if not seen.any():
        return 0
    rho = np.clip(np.sum(a * b, axis=0)[seen] / den[seen], -RHO_MAX, RHO_MAX)
    s2 = np.mean((a[:, seen] - rho * b[:, seen]) ** 2, axis=0)
    top = np.sum(4 * rho ** 2 * s2 ** 2 / ((1 - rho) ** 6 * (1 + rho) ** 2))
    bottom = np.sum(s2 ** 2 / (1 - rho) ** 4)
    if bottom <= 0:
        return 0
    return int(min(math.ceil(BARTLETT_CONSTANT * (top / bottom * G.shape[0]) ** (1 / 3)), G.shape[0] - 1))


def hac_covariance(J: np.ndarray, r: np.ndarray, rows: int, new: np.ndarray,
                   lags: int | None = None) -> tuple[np.ndarray, int]:
    """The Newey-West covariance of a least-squares estimate (eq. I.43) and its bandwidth: the residuals ``r``
    (``rows`` a step) and their Jacobian ``J`` at the optimum, ``new`` True at each contiguous stretch's first
    step (lags never cross a gap), ``lags`` the bandwidth L (default: eq. I.44). Columns of J that are zero (a
    parameter the residuals do not see) get an infinite variance."""
    G = step_scores(J, r, rows)
    n, p = G.shape
    L = bartlett_lags(G, new) if lags is None else int(lags)
    S = lag_products(G, new, 0)
    for lag in range(1, L + 1):
        Gl = lag_products(G, new, lag)
        S += (1.0 - lag / (L + 1.0)) * (Gl + Gl.T)
    return _sandwich(J, S * n / max(n - p, 1)), L


def iid_covariance(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """s^2 (J'J)^-1 with s^2 the residuals' mean square over m - p degrees of freedom (eq. I.40): right only for
    white residuals; the sandwich of eq. I.43 with the meat s^2 J'J."""
    m, p = J.shape
    return _sandwich(J, float(r @ r) / max(m - p, 1) * (J.T @ J))


def _sandwich(J: np.ndarray, M: np.ndarray) -> np.ndarray:
    """(J'J)^-1 M (J'J)^-1 over the columns J sees, computed on J's columns scaled to unit norm (conditioning); a
    zero column (a parameter the residuals do not see) gets an infinite variance (pinv would report 0: known
    exactly, the opposite of the truth)."""
    p = J.shape[1]
    norms = np.linalg.norm(J, axis=0)
    seen = norms > 1e-12 * max(float(norms.max()), 1e-300)
    Js = J[:, seen] / norms[seen]
    scale = np.outer(norms[seen], norms[seen])
    A = np.linalg.pinv(Js.T @ Js)
    cov = np.full((p, p), np.nan)
    cov[np.ix_(seen, seen)] = A @ (M[np.ix_(seen, seen)] / scale) @ A / scale
    cov[~seen, ~seen] = np.inf
    return cov


def standard_errors(cov: np.ndarray) -> np.ndarray:
    """sqrt of the covariance's diagonal (infinite where the parameter is not seen)."""
    d = np.diag(cov).copy()
    return np.sqrt(np.maximum(np.where(np.isfinite(d), d, np.inf), 0.0))
