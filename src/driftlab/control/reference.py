"""The reference every controller follows: speed profile, curvature, drift profile and yaw-rate reference ahead.

One object per controller (:class:`Reference`, built from the path and the config by
:meth:`Reference.of`), read by every kind, so no controller re-derives what the path asks
for: the speed (the path's speed profile where it has one, else [scenario] v_ref, the
speed the loop also starts the car at), the course error of eq. 4 and the yaw-rate
reference of eq. 9 at the projection point, and the curvature and drift asked for at the
arc lengths the car reaches at the reference speed over a horizon (not in the paper, which
freezes kappa_r over the horizon).
"""

from __future__ import annotations

import numpy as np

from driftlab.kernels import jit
from driftlab.models.tracking import wrap_angle, yaw_rate_reference
from driftlab.paths import ReferencePath
from driftlab.registry import Column
from driftlab.signals import Measurement, record

KAPPA_STRAIGHT = 1e-3
"""|kappa| below which a path is a straight, 1/m (a waypoint spline's straights have |kappa| of 1e-14 to 1e-9, not
0): no drift is asked for there (sideslip-mpc's default ``kappa_straight``, the gym reward's grip, rwd-drift's
refusal of a start on a straight)."""


REFERENCE_COLUMNS = (
    Column("e_d", "m", "lateral error as the controller computed it (eq. 4)"),
    Column("e_phi", "rad", "course error psi + beta - psi_r (eq. 4)"),
    Column("e_v", "m/s", "speed error v - v_r (eq. 5)"),
    Column("e_omega", "rad/s", "yaw-rate error omega - omega_r (eq. 5)"),
    Column("omega_r", "rad/s", "yaw-rate reference (eq. 9)"),
    Column("kappa_r", "1/m", "path curvature at the controller's projection point (not a slip ratio)"),
    Column("s_path", "m", "arc length of the controller's projection point"),
    Column("v_ref", "m/s", "reference speed v_r the controller tracked (e_v = v - v_ref): the path's speed profile at "
                           "s_path, else [scenario] v_ref; lowered where the kind caps it (sideslip-mpc's online mu)"),
)
"""The columns of a controller that logs its tracking errors against this reference (every kind of driftlab's)."""


@record
class ReferencePoint:
    """The reference at the car's projection on the path, one controller step."""

    s: float
    """Arc length of the projection point, m."""
    e_d: float
    """Lateral error, m, > 0 left of the path (eq. 4)."""
    psi_r: float
    """Path heading there, rad."""
    kappa_r: float
    """Path curvature there, 1/m."""
    v_r: float
    """Reference speed there, m/s."""
    e_phi: float
    """Course error psi + beta - psi_r (eq. 4), rad, wrapped."""
    omega_r: float
    """Yaw-rate reference of eq. 9, rad/s."""


@jit
def offsets_ahead(v_r: float, T: float, n: int) -> np.ndarray:
    """v_r j T (m), j = 0..n-1: the arc length covered at the reference speed by each step ahead."""
    out = np.empty(n)
    for j in range(n):
        out[j] = v_r * j * T
    return out


class Reference:
    """What the path asks of a controller sampled at ``T`` (s): speed, curvature, drift and yaw rate.

    ``v_ref``: the speed where the path has no speed profile, m/s; ``k1`` (1/(m s)), ``k2`` (1/s): the
    feedback gains of eq. 9.
    """

    def __init__(self, path: ReferencePath, v_ref: float, k1: float, k2: float, T: float):
        self.path, self.v_ref, self.k1, self.k2, self.T = path, float(v_ref), k1, k2, float(T)
        self.has_drift_profile = path.drift is not None
        """Whether the path carries a drift profile (a waypoint file's beta column, [path] beta)."""
        self.has_speed_profile = path.v_ref(0.0) is not None
        """Whether the path carries a speed profile (a plan, ``[path] speed = "auto"``, or a waypoint file's v)."""
        self._offsets_key: tuple[float, int] | None = None  # (v_r, n) of the offsets kept in self._offsets

    @classmethod
    def of(cls, cfg, path: ReferencePath) -> "Reference":
        """The reference of ``path`` under ``cfg``: [scenario] v_ref, [mpc] k1, k2 and T."""
        return cls(path, cfg.scenario.v_ref, cfg.mpc.k1, cfg.mpc.k2, cfg.mpc.T)

    def speed(self, s: float) -> float:
        """Reference speed at arc length ``s``, m/s: the path's speed profile wins over ``v_ref``."""
        return self.path.speed_at(s, self.v_ref)

    def at(self, meas: Measurement, s_guess: float) -> ReferencePoint:
        """The reference at the projection of ``meas`` on the path (searched from ``s_guess``, m)."""
        proj = self.path.project(meas.x, meas.y, s_guess)
        v_r = self.speed(proj.s)
        e_phi = wrap_angle(meas.psi + meas.beta - proj.psi_r)  # eq. 4
        omega_r = yaw_rate_reference(proj.e_d, e_phi, proj.kappa_r, v_r, self.k1, self.k2)  # eq. 9
        return ReferencePoint(proj.s, proj.e_d, proj.psi_r, proj.kappa_r, v_r, e_phi, omega_r)

    def kappa(self, s: float) -> float:
        """Curvature at arc length ``s``, 1/m."""
        return self.path.kappa(s)

    def offsets(self, v_r: float, n: int) -> np.ndarray:
        """:func:`offsets_ahead` (m), kept while v_r and n stay (read-only)."""
        if self._offsets_key != (v_r, n):
            self._offsets = offsets_ahead(v_r, self.T, n)
            self._offsets_key = (v_r, n)
        return self._offsets

    def kappa_ahead(self, s: float, v_r: float, n: int) -> np.ndarray:
        """kappa_r at s + v_r j T, j = 0..n-1: where the car is predicted to be at each step (not in the paper)."""
        return self.path.kappa_ahead(s, self.offsets(v_r, n))

    def drift_ahead(self, s: float, v_r: float, n: int) -> np.ndarray | None:
        """The drift profile's beta* (rad) at s + v_r j T, j = 0..n-1; None if the path has none."""
        return self.path.beta_star_ahead(s, self.offsets(v_r, n))

    def speed_ahead(self, s: float, v_r: float, n: int) -> np.ndarray | None:
        """The planned speed v_r (m/s) at s + v_r j T, j = 0..n-1, the arc lengths of :meth:`kappa_ahead` (not in the
        paper; docs/paths.md, eq. P8); None where the path has no speed profile (v_r is then [scenario] v_ref)."""
        return self.path.v_ref_ahead(s, self.offsets(v_r, n))

    def yaw_rate_ahead(self, point: ReferencePoint, kappa: np.ndarray, v_r: np.ndarray | None = None) -> np.ndarray:
        """Eq. 9's reference over the horizon: its feed-forward at the curvature ahead ``kappa`` (and the planned speed
        ahead ``v_r``, m/s, if given: eq. P10), its feedback frozen at ``point`` (not in the paper)."""
        if v_r is None:
            return point.omega_r + point.v_r * (kappa - point.kappa_r)
        return point.omega_r + (kappa * v_r - point.kappa_r * point.v_r)
