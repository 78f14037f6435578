"""Path queries for a batch of vehicles, compiled (not in the paper): the kernels behind
:meth:`driftlab.paths.ReferencePath.project_many` and ``kappa_preview_many`` of the compiled path kinds,
each a loop over the single-point kernel of :mod:`driftlab.paths.base`."""

from __future__ import annotations

import math

import numpy as np

from driftlab.kernels import jit
from driftlab.paths.base import circle_project, curve_point, curve_project


@jit
def circle_project_many(X: np.ndarray, Y: np.ndarray, S: np.ndarray, rows: np.ndarray, R: float, out: np.ndarray) -> None:
    """:func:`circle_project` of each point (X[c], Y[c]) near S[c] for c in ``rows``, into ``out[c]``."""
    for c in rows:
        out[c, 0], out[c, 1], out[c, 2], out[c, 3] = circle_project(X[c], Y[c], S[c], R, math.hypot(X[c], Y[c] - R))


@jit
def curve_project_many(X: np.ndarray, Y: np.ndarray, S: np.ndarray, rows: np.ndarray, tab: np.ndarray, geo: np.ndarray,
                       out: np.ndarray) -> None:
    """:func:`curve_project` of each point (X[c], Y[c]) near S[c] for c in ``rows``, into ``out[c]``."""
    for c in rows:
        out[c, 0], out[c, 1], out[c, 2], out[c, 3] = curve_project(X[c], Y[c], S[c], tab, geo)


@jit
def curve_kappa_many(S: np.ndarray, ds: np.ndarray, rows: np.ndarray, tab: np.ndarray, geo: np.ndarray,
                     out: np.ndarray) -> None:
    """The curvature of :func:`curve_point` at S[c] + ds[j] into ``out[c, j]`` for c in ``rows``."""
    for c in rows:
        for j in range(ds.shape[0]):
            out[c, j] = curve_point(S[c] + ds[j], tab, geo)[3]
