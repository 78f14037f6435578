"""The double-track plant's wheel tyre: the MF 5.2 ``.tir`` tyre, or the ``[tire]`` section's tyre (eq. 2 or Fiala)
extended to combined slip. The second is not in the paper (docs/derivations.md section 15).

Combined slip by the brush model's theoretical slips (Pacejka, Tyre and Vehicle Dynamics, 2012, section 3.2.3):
with the slip ratio kappa and z = tan(alpha),

    sigma_x = kappa / (1 + kappa),  sigma_y = z / (1 + kappa)                                   (15.1)
    psi = sqrt((C_kappa sigma_x)^2 + (C_alpha sigma_y)^2)                                       (15.2)
    F_x = F(psi) C_kappa sigma_x / psi,  F_y = -F(psi) C_alpha sigma_y / psi                     (15.3)

where F(psi) is the axle's pure-slip curve as a function of the "stiffness times slip" psi: for eq. 2,
mu Fz sin(C atan(psi / (mu Fz C))) (then C_alpha = mu Fz C |B|, so F_y(kappa = 0) is eq. 2 at tan(alpha));
for the Fiala tyre, mu Fz (1 - (1 - psi / (3 mu Fz))^3) up to psi = 3 mu Fz, then mu Fz (13.1). So the resultant
stays inside the friction circle mu Fz (a friction ellipse of equal axes), pointing against the sliding.
Per wheel C_alpha is proportional to the wheel's load (eq. 2's is: B and C are load-free; the Fiala tyre's axle
C_alpha is divided by the static axle load), and C_kappa = ``slip_stiffness_ratio`` C_alpha (1 for an isotropic
brush, whose tread is as stiff along as across).
"""

from __future__ import annotations

import math

import numpy as np

from driftlab.kernels import jit
from driftlab.tires.mf52 import mf52_combined

SOURCE_TIR, SOURCE_SECTION = 0.0, 1.0
"""First entry of the plant's tyre constants: which tyre the rest describes."""
(S_SOURCE, S_KIND, S_MU, S_RATIO, S_F_P1, S_F_P2, S_F_CN, S_R_P1, S_R_P2, S_R_CN) = range(10)
"""Entries of :func:`section_constants`: source, tyre kind code, mu, C_kappa / C_alpha, then per axle (front,
rear) the kind's two constants and C_alpha per newton of load (1/rad)."""
N_SECTION = 10
PSI_SMALL = 1e-12
"""Share of mu Fz below which the slip is taken as zero (the linear limit of 15.3)."""


def tir_constants(k: np.ndarray) -> np.ndarray:
    """The plant's tyre constants for an MF 5.2 tyre of constants ``k`` (:attr:`MF52.k`)."""
    return np.concatenate(([SOURCE_TIR], np.asarray(k, dtype=float)))


def section_constants(tire, vehicle, slip_stiffness_ratio: float) -> np.ndarray:
    """The plant's tyre constants for the ``[tire]`` section ``tire`` on ``vehicle`` (its mu and static axle loads)."""
    K = np.zeros(N_SECTION)
    K[S_SOURCE], K[S_MU], K[S_RATIO] = SOURCE_SECTION, vehicle.mu, slip_stiffness_ratio
    for rear, (i1, i2, icn), Fz in ((False, (S_F_P1, S_F_P2, S_F_CN), vehicle.Fz_f),
                                    (True, (S_R_P1, S_R_P2, S_R_CN), vehicle.Fz_r)):
        kind, p1, p2 = tire.axle_tire(rear)
        K[S_KIND], K[i1], K[i2] = kind, p1, p2
        K[icn] = vehicle.mu * p2 * abs(p1) if kind == 0 else p1 / Fz  # C_alpha / Fz: eq. 2's mu C |B|
    return K


@jit
def wheel_forces(kappa: float, tan_alpha: float, Fz: float, K: np.ndarray, rear: bool
                 ) -> tuple[float, float, float, float, float, float, float, float]:
    """A wheel's (F_x, F_y, dF_x/dkappa, ...) as :func:`driftlab.tires.mf52.mf52_combined` returns them: of the
    MF 5.2 tyre, or of the section's tyre (15.3) on the front or ``rear`` axle (the last five entries 0)."""
    if K[S_SOURCE] == SOURCE_TIR:
        return mf52_combined(kappa, tan_alpha, Fz, K[1:])
    fx, fy, dfx = section_combined(kappa, tan_alpha, Fz, K, rear)
    return fx, fy, dfx, 0.0, 0.0, 0.0, 0.0, 0.0


@jit
def _curve(kind: int, psi: float, cap: float, C: float) -> tuple[float, float]:
    """F(psi) and dF/dpsi of the module doc: eq. 2's (shape ``C``) or Fiala's, capacity ``cap`` = mu Fz."""
    if kind == 0:
        u = psi / (cap * C)
        return cap * math.sin(C * math.atan(u)), math.cos(C * math.atan(u)) / (1.0 + u * u)
    if psi >= 3.0 * cap:
        return cap, 0.0
    q = 1.0 - psi / (3.0 * cap)
    return cap * (1.0 - q * q * q), q * q


@jit
def section_combined(kappa: float, tan_alpha: float, Fz: float, K: np.ndarray, rear: bool
                     ) -> tuple[float, float, float]:
    """(F_x, F_y, dF_x/dkappa), N, of 15.1-15.3 (wheel frame, ISO: positive slip angle, negative F_y)."""
    if Fz <= 0.0:
        return 0.0, 0.0, 0.0
    kind = int(K[S_KIND])
    p1, p2, cn = (K[S_R_P1], K[S_R_P2], K[S_R_CN]) if rear else (K[S_F_P1], K[S_F_P2], K[S_F_CN])
    cap = K[S_MU] * Fz
    Ca = cn * Fz
    Ck = K[S_RATIO] * Ca
    lat_sign = -1.0 if (kind != 0 or p1 < 0.0) else 1.0  # eq. 2 with B > 0 pushes along the slip
    d = 1.0 + kappa
    clamped = d < 0.01  # a locked wheel: the theoretical slip is held finite
    if clamped:
        d = 0.01
    px, py = Ck * kappa / d, Ca * tan_alpha / d
    psi = math.hypot(px, py)
    if psi < PSI_SMALL * cap:
        return px, lat_sign * py, (0.0 if clamped else Ck / (d * d))
    F, dF = _curve(kind, psi, cap, p2)
    fx, fy = F * px / psi, lat_sign * F * py / psi
    if clamped:
        return fx, fy, 0.0
    dpx, dpy = Ck / (d * d), -Ca * tan_alpha / (d * d)
    dpsi = (px * dpx + py * dpy) / psi
    return fx, fy, dF * dpsi * px / psi + F * (dpx * psi - px * dpsi) / (psi * psi)


class SectionTire:
    """The section's tyre for the plant, per axle: ``combined(kappa, tan_alpha, Fz, rear)`` (wheel frame, N)."""

    def __init__(self, tire, vehicle, slip_stiffness_ratio: float):
        self.k = section_constants(tire, vehicle, slip_stiffness_ratio)

    def combined(self, kappa: float, tan_alpha: float, Fz: float, rear: bool = False) -> tuple[float, float, float]:
        """(F_x, F_y, dF_x/dkappa) of 15.3 on the front or ``rear`` axle."""
        return section_combined(float(kappa), float(tan_alpha), float(Fz), self.k, bool(rear))
