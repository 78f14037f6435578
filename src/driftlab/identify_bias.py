"""The differencing bias of the ``rates`` fit (not in the paper; docs/identification.md, eq. I.48-I.51).

The rates' filter (:func:`driftlab.identify.step_measurement`) takes each step's mean state and the differences
of its ends; against the step's middle both are off by O(T^2), T^2/8 x'' and T^2/24 x''' (I.48). On a log without
noise that is what is left in the residuals, and it is systematic: a smooth function of the manoeuvre, the same
sign through a transient, so no covariance of the residuals (eq. I.40-I.44) measures it. Here it is computed from
the fitted model itself: each logged step's start state carried over its step by eq. 1 at the fitted theta under
its command held (the model's own motion, :func:`driftlab.identify._model_steps`), whose rates residual is then
the filter's error alone (I.49), carried to the estimate by the fit's normal equations (I.50).

Why not Richardson (fit at T and at 2 T, bias (theta_T - theta_2T)/3): a log's command is held over one step
and changes at every step, so a 2 T window straddles a change of command; its error is O(T |Delta u|), not
4 times the O(T^2) of one step, and the extrapolation does not hold (docs/identification.md).
"""

from __future__ import annotations

import numpy as np


def differencing_errors(theta: np.ndarray, slots: np.ndarray, fit_Iz: bool, x0: np.ndarray, dt: np.ndarray,
                        cmd: np.ndarray, P: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """epsilon of (I.49): the rates residuals (scaled, 3 a step) of the steps eq. 1 makes at ``theta`` from the
    logged start states ``x0`` over ``dt`` under ``cmd`` (the arguments of :data:`driftlab.identify.METHODS`):
    zero where the model's motion over a step is a straight line in (beta, omega, v)."""
    from driftlab.identify import _model_steps, _rate_residuals

    x1 = _model_steps(theta, slots, fit_Iz, x0, dt, cmd, P)
    return _rate_residuals(theta, slots, fit_Iz, x0, x1, dt, cmd, P, weight)


def propagated_bias(J: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """b = -(J'J)^-1 J' epsilon (I.50): the shift of a least-squares estimate by a residual error ``eps`` (to first
    order), J the residuals' Jacobian; solved on J's columns scaled to unit norm (conditioning), 0 for a column
    J does not see (its standard error is infinite: :func:`driftlab.covariance.hac_covariance`)."""
    norms = np.linalg.norm(J, axis=0)
    seen = norms > 1e-12 * max(float(norms.max()), 1e-300)
    b = np.zeros(J.shape[1])
    b[seen] = -np.linalg.lstsq(J[:, seen] / norms[seen], eps, rcond=None)[0] / norms[seen]
    return b


def differencing_bias(theta: np.ndarray, slots: np.ndarray, fit_Iz: bool, x0: np.ndarray, dt: np.ndarray,
                      cmd: np.ndarray, P: np.ndarray, weight: np.ndarray, J: np.ndarray) -> np.ndarray:
    """The ``rates`` estimate ``theta``'s bias (I.49-I.50): theta less what exact derivatives would give, J the
    fit's Jacobian at theta; the estimate corrected for it is theta - b (one Gauss-Newton step of the
    ``prediction`` fit, to leading order in T)."""
    return propagated_bias(J, differencing_errors(theta, slots, fit_Iz, x0, dt, cmd, P, weight))
