"""Tracking-error model (eq. 4-5), its linearization (eq. 7-8), discretization, yaw-rate reference (eq. 9).

Error state ``x = (e_d, e_phi, e_v, e_omega)``, indices :data:`E_D`, :data:`E_PHI`,
:data:`E_V`, :data:`E_OMEGA`:

- ``e_d``: signed lateral distance of the CG from the path, m, positive left of it;
- ``e_phi = psi - psi_r + beta`` (eq. 4): course angle minus path heading, rad;
- ``e_v = v - v_r``, m/s; ``e_omega = omega - omega_r``, rad/s.

Eq. 5 as printed reads ``e_phi_dot = omega - kappa v cos(e_phi)/(1 - e_d kappa) + beta``;
differentiating eq. 4 gives ``+ beta_dot`` instead, and substituting eq. 1 for beta_dot
cancels omega (docs/derivations.md)::

    e_phi_dot = ((FYf + FYr) cos beta - (FXf + FXr) sin beta) / (m v) - kappa v cos(e_phi) / (1 - e_d kappa)

which is what the paper's A and B (eq. 7-8) encode: no omega in row 2 of A, the
lateral-force terms in row 2 of B.

Not in the paper: the sideslip-reference controller (:mod:`driftlab.control.sideslip`)
tracks a fifth error ``e_beta = beta - beta_ref`` (index :data:`E_BETA`). Its rate is
eq. 1's beta_dot minus the reference's rate, and with ``omega = e_omega + omega_r``::

    e_beta_dot = ((FYf + FYr) cos beta - (FXf + FXr) sin beta) / (m v) - e_omega - omega_r - beta_ref_dot

exactly (eq. 1 is linear in omega): A gets -1 on (e_beta, e_omega), B the row of e_phi,
and the affine term ``-omega_r - beta_ref_dot`` (docs/derivations.md, section 7).
"""

from __future__ import annotations

import math

import numpy as np

from driftlab.kernels import jit
from driftlab.models.bicycle import body_rates

E_D, E_PHI, E_V, E_OMEGA = 0, 1, 2, 3
"""Indices of the error state."""
ERROR_NAMES = ("e_d", "e_phi", "e_v", "e_omega")
E_BETA = 4
"""Index of the sideslip error of the five-state model (not in the paper)."""
ERROR_NAMES_BETA = (*ERROR_NAMES, "e_beta")

U_FXF, U_FXR, U_FYF, U_FYR = 0, 1, 2, 3
"""Indices of the input (body-frame axle forces)."""
INPUT_NAMES = ("FXf", "FXr", "FYf", "FYr")


@jit
def wrap_angle(angle: float) -> float:
    """Angle wrapped to [-pi, pi); used only when forming errors."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@jit
def yaw_rate_reference(e_d: float, e_phi: float, kappa_r: float, v_r: float, k1: float, k2: float) -> float:
    """Feedback yaw-rate reference of eq. 9, rad/s.

    The paper prints a leading minus on the curvature term; with kappa_r > 0 for a
    left (counter-clockwise) turn and yaw positive counter-clockwise, the path's own
    yaw rate is +kappa_r v_r, which the paper's results (omega = +0.33 rad/s on a CCW
    30 m circle) confirm. See docs/paper-gaps.md.
    """
    return kappa_r * v_r * math.cos(e_phi) / (1.0 - e_d * kappa_r) - k1 * e_d - k2 * e_phi


def error_rates(e_d: float, e_phi: float, beta: float, omega: float, v: float, kappa_r: float,
                FXf: float, FXr: float, FYf: float, FYr: float,
                m: float, Iz: float, a: float, b: float, beta_ref_dot: float | None = None) -> tuple[float, ...]:
    """Nonlinear error dynamics (eq. 5 with beta_dot), with omega_r and v_r held constant.

    Returns (e_d_dot, e_phi_dot, e_v_dot, e_omega_dot), and e_beta_dot = beta_dot - beta_ref_dot
    as a fifth entry when ``beta_ref_dot`` is given (not in the paper).
    """
    beta_dot, omega_dot, v_dot = body_rates(beta, omega, v, FXf, FXr, FYf, FYr, m, Iz, a, b)
    e_d_dot = v * math.sin(e_phi)
    e_phi_dot = omega + beta_dot - kappa_r * v * math.cos(e_phi) / (1.0 - e_d * kappa_r)
    if beta_ref_dot is None:
        return e_d_dot, e_phi_dot, v_dot, omega_dot
    return e_d_dot, e_phi_dot, v_dot, omega_dot, beta_dot - beta_ref_dot


def continuous_matrices(beta: float, v: float, v_r: float, kappa_r: float, m: float, Iz: float,
                        a: float, b: float, kappa_sq_sign: str = "paper") -> tuple[np.ndarray, np.ndarray]:
    """A (eq. 7) and B (eq. 8) of the error model, continuous time.

    ``kappa_sq_sign = "jacobian"`` gives the true partial derivative
    d(e_phi_dot)/d(e_d) = -kappa_r^2 v_r at e_d = e_phi = 0; ``"paper"`` keeps the
    printed +kappa_r^2 v_r (docs/paper-gaps.md).
    """
    return state_matrix(v_r, kappa_r, kappa_sq_sign), input_matrix(beta, v, m, Iz, a, b)


def state_matrix(v_r: float, kappa_r, kappa_sq_sign: str = "paper", nx: int = 4) -> np.ndarray:
    """A of eq. 7: depends only on the reference (v_r, kappa_r). ``nx = 5`` adds the e_beta row
    (not in the paper): d(e_beta_dot)/d(e_omega) = -1.

    ``kappa_r`` may be an array of curvatures (the preview's horizon): the result is then one A
    per entry, shape ``kappa_r.shape + (nx, nx)``. (:func:`state_matrix_into` is the compiled fill.)
    """
    kappa = np.asarray(kappa_r, dtype=float)
    A = np.zeros(kappa.shape + (nx, nx))
    flat = A.reshape((-1, nx, nx))
    sign = kappa_sq_sign_of(kappa_sq_sign)
    for j, k in enumerate(kappa.reshape(-1)):
        state_matrix_into(flat[j], v_r, float(k), sign)
    return A


def kappa_sq_sign_of(kappa_sq_sign: str) -> float:
    """The sign of eq. 7's kappa_r^2 v_r entry: +1 as printed ("paper"), -1 the true partial ("jacobian")."""
    return 1.0 if kappa_sq_sign == "paper" else -1.0


@jit
def state_matrix_into(A: np.ndarray, v_r: float, kappa: float, sign: float) -> None:
    """Write A of eq. 7 at one curvature into the zeroed (nx, nx) ``A`` (``sign``: :func:`kappa_sq_sign_of`);
    a fifth row when nx = 5 (not in the paper)."""
    A[E_D, E_PHI] = v_r
    A[E_PHI, E_D] = sign * kappa * kappa * v_r
    A[E_PHI, E_V] = -kappa
    if A.shape[0] == 5:
        A[E_BETA, E_OMEGA] = -1.0


@jit
def input_matrix(beta: float, v: float, m: float, Iz: float, a: float, b: float, nx: int = 4) -> np.ndarray:
    """B of eq. 8: rows e_d, e_phi, e_v, e_omega (and e_beta if ``nx = 5``: the row of e_phi, as
    beta_dot + omega is the same force term); columns FXf, FXr, FYf, FYr. Compiled (:mod:`driftlab.kernels`)."""
    sb, cb = math.sin(beta), math.cos(beta)
    mv = m * v
    B = np.zeros((nx, 4))
    rows = (E_PHI, E_BETA) if nx == 5 else (E_PHI, E_PHI)
    for row in rows:
        B[row, U_FXF], B[row, U_FXR], B[row, U_FYF], B[row, U_FYR] = -sb / mv, -sb / mv, cb / mv, cb / mv
    B[E_V, U_FXF], B[E_V, U_FXR], B[E_V, U_FYF], B[E_V, U_FYR] = cb / m, cb / m, sb / m, sb / m
    B[E_OMEGA, U_FYF], B[E_OMEGA, U_FYR] = a / Iz, -b / Iz
    return B


def affine_term(beta: float, v: float, v_r: float, kappa_r, omega_r=None, beta_ref_dot: float = 0.0) -> np.ndarray:
    """The constant term the paper drops: f(x0, 0) at e = 0, v = v_r, i.e. -kappa_r v_r on e_phi_dot.

    With it, x_dot = A x + B u + c is exact to first order at the linearization point.
    ``omega_r`` given: five entries, the fifth -omega_r - beta_ref_dot on e_beta_dot (not in the paper).
    ``kappa_r`` (and ``omega_r``) may be arrays over the horizon: one row per entry.
    (:func:`affine_into` is the compiled fill.)
    """
    kappa = np.asarray(kappa_r, dtype=float)
    c = np.zeros(kappa.shape + (4 if omega_r is None else 5,))
    flat = c.reshape((-1, c.shape[-1]))
    om = np.broadcast_to(np.asarray(0.0 if omega_r is None else omega_r, dtype=float), kappa.shape).reshape(-1)
    for j, k in enumerate(kappa.reshape(-1)):
        affine_into(flat[j], v_r, float(k), float(om[j]), beta_ref_dot)
    return c


@jit
def affine_into(c: np.ndarray, v_r: float, kappa: float, omega_r: float, beta_ref_dot: float) -> None:
    """Write the affine term at one curvature into ``c`` (4 entries, or 5 with the e_beta row, not in the paper)."""
    c[E_PHI] = -kappa * v_r
    if c.shape[0] == 5:
        c[E_BETA] = -omega_r - beta_ref_dot


def discretize(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Forward-Euler discretization: A_d = I + T A, B_d = T B (eq. 6 as a sampled model)."""
    return np.eye(A.shape[0]) + T * A, T * B
