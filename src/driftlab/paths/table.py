"""A path's sampled geometry, for the run folder's path.csv (figures and animations draw the path from it)."""

from __future__ import annotations

import math

import numpy as np

PATH_COLUMNS = ("s", "x", "y", "psi_r", "kappa_r", "v_ref", "beta_star")
"""Columns of :func:`path_table`: arc length (m), position (m), heading (rad, unwrapped), curvature (1/m),
reference speed (m/s; NaN where the path has no speed profile), the drift angle the path asks for (deg, the
value in a left turn; NaN where the path has no drift profile; not in the paper)."""


def path_table(path, s_max: float | None = None, n: int = 2000) -> dict[str, np.ndarray]:
    """``n`` samples, evenly spaced in arc length, of ``path`` from its start over
    ``path.extent(s_max)``: one lap of a closed path, the whole of a finite one, else the
    ``s_max`` m a run covered (the spiral: at least its ramp and one turn of its final circle).

    Columns: :data:`PATH_COLUMNS`. ``driftlab.results.write_timeseries`` writes it as path.csv and
    ``read_timeseries`` reads it back.
    """
    s = np.linspace(0.0, path.extent(0.0 if s_max is None else s_max), n)
    pts = [path.point(float(si)) for si in s]
    v = [path.v_ref(float(si)) for si in s]
    beta = path.beta_star_ahead(0.0, s)
    return {"s": s, "x": np.array([p.x for p in pts]), "y": np.array([p.y for p in pts]),
            "psi_r": np.array([p.psi_r for p in pts]), "kappa_r": np.array([p.kappa_r for p in pts]),
            "v_ref": np.array([math.nan if vi is None else vi for vi in v]),
            "beta_star": np.full(len(s), math.nan) if beta is None else np.degrees(beta)}
