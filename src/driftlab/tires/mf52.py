"""Per-wheel combined-slip Magic Formula 5.2 / PAC2002 at zero camber.

Conventions (ISO-W / TNO, as in the .tir file and MFeval):

- slip ratio ``kappa = (omega r - v_x) / |v_x|`` (positive when driving);
- slip angle ``alpha = atan(v_y / |v_x|)`` of the wheel-centre velocity in the
  wheel frame; the formulas use ``alpha* = tan(alpha)`` as MF 5.2 does, so
  the fast entry point :attr:`MF52.combined` takes ``tan_alpha`` directly;
- forces in the wheel frame, x along the wheel heading, y to its left. With
  the file's negative ``PKY1`` a positive slip angle gives a negative ``F_y``
  (the restoring force), the sign of the paper's negative ``B``.

Pure slip (``dfz = (Fz - Fz0') / Fz0'``, ``Fz0' = FNOMIN LFZO``)::

    F_x0 = D_x sin(C_x atan(B_x k - E_x (B_x k - atan(B_x k)))) + S_Vx,  k = kappa + S_Hx
    D_x = (PDX1 + PDX2 dfz) LMUX mu Fz,   C_x = PCX1 LCX
    E_x = (PEX1 + PEX2 dfz + PEX3 dfz^2)(1 - PEX4 sgn k) LEX  (<= 1)
    K_x = Fz (PKX1 + PKX2 dfz) exp(PKX3 dfz) LKX,   B_x = K_x / (C_x D_x)
    S_Hx = (PHX1 + PHX2 dfz) LHX,   S_Vx = Fz (PVX1 + PVX2 dfz) LVX LMUX mu

    F_y0 = D_y sin(C_y atan(B_y a - E_y (B_y a - atan(B_y a)))) + S_Vy,  a = alpha* + S_Hy
    D_y = (PDY1 + PDY2 dfz) LMUY mu Fz,   C_y = PCY1 LCY
    E_y = (PEY1 + PEY2 dfz)(1 - PEY3 sgn a) LEY  (<= 1)
    K_y = PKY1 Fz0' sin(2 atan(Fz / (PKY2 Fz0'))) LKY,   B_y = K_y / (C_y D_y)
    S_Hy = (PHY1 + PHY2 dfz) LHY,   S_Vy = Fz (PVY1 + PVY2 dfz) LVY LMUY mu

Combined slip: ``F_x = G_xa F_x0``, ``F_y = G_yk F_y0 + S_Vyk`` with::

    G_xa = cos(C_xa atan(B_xa s - E_xa (B_xa s - atan(B_xa s)))) / (same at s = S_Hxa),  s = alpha* + S_Hxa
    B_xa = RBX1 cos(atan(RBX2 kappa)) LXAL,  C_xa = RCX1,  E_xa = REX1 + REX2 dfz (<= 1),  S_Hxa = RHX1
    G_yk = cos(C_yk atan(B_yk s - E_yk (B_yk s - atan(B_yk s)))) / (same at s = S_Hyk),  s = kappa + S_Hyk
    B_yk = RBY1 cos(atan(RBY2 (alpha* - RBY3))) LYKA,  C_yk = RCY1,  E_yk = REY1 + REY2 dfz (<= 1)
    S_Hyk = RHY1 + RHY2 dfz
    S_Vyk = D_Vyk sin(RVY5 atan(RVY6 kappa)) LVYKA,  D_Vyk = mu_y Fz (RVY1 + RVY2 dfz) cos(atan(RVY4 alpha*))

Files without combined-slip coefficients (no R* key; ``Mf52Coefficients.combined_slip``
is ``"friction-ellipse"``) -- not PAC2002: the pure-slip forces are combined by the
friction ellipse of ADAMS / Project Chrono's ``ChPac02Tire`` (docs/double-track.md)::

    s_x = |k + S_Vx / K_x|,   s_y = |sin(atan(a + S_Vy / K_y))|      (slips from the zero-force point)
    F_x = F_x0 D_y s_x / hypot(D_y s_x, |F_x0 - S_Vx| s_y)
    F_y = F_y0 D_x s_y / hypot(D_x s_y, |F_y0 - S_Vy| s_x)

(the limits D_y / hypot(D_y, K_x s_y), D_x / hypot(D_x, K_y s_x) where a hypot is 0).

Road friction: ``mu`` (the vehicle's road adhesion) multiplies LMUX and LMUY,
i.e. the file's own test surface is the reference mu = 1. Only the peak
(and the vertical shifts, which the standard scales with LMU*) change; the
slip stiffnesses do not.

Shifts: the pure-slip shifts S_Hx, S_Vx, S_Hy, S_Vy (ply-steer and conicity)
make a car with identical tyres on both sides pull at zero steer; they are
left out unless ``shifts=True``. The combined-slip shifts (RHX1, RHY*) and the
kappa-induced side force stay: they are part of the combined-slip shape.
Note PEY3 (curvature asymmetry in sgn(alpha)) is kept, so F_y is not exactly
odd beyond the peak for files with PEY3 != 0 (this one: 41.5).

Speed: the plant evaluates 4 wheels per step. :func:`mf52_combined` is a compiled
kernel (:mod:`driftlab.kernels`) on scalars, called by the double-track plant's compiled
integrator; :meth:`MF52.combined` calls the same kernel from Python.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from driftlab.kernels import jit, jit_inline
from driftlab.tires.tir import FRICTION_ELLIPSE, Mf52Coefficients, load_mf52

(K_FZ0, K_PHX1, K_PHX2, K_PVX1, K_PVX2, K_PHY1, K_PHY2, K_PVY1, K_PVY2, K_PDX1, K_PDX2, K_PDY1, K_PDY2, K_CX, K_CY, K_PEX1, K_PEX2, K_PEX3, K_PEX4, K_LEX, K_PKX1, K_PKX2, K_PKX3, K_LKX, K_PEY1, K_PEY2, K_PEY3, K_LEY, K_KY0, K_PKY2F, K_RBX1, K_RBX2, K_CXA, K_REX1, K_REX2, K_SHXA, K_RBY1, K_RBY2, K_RBY3, K_CYK, K_REY1, K_REY2, K_RHY1, K_RHY2, K_RVY1, K_RVY2, K_RVY4, K_RVY5, K_RVY6, K_LVYKA, K_ELLIPSE) = range(51)
"""Indices of :attr:`MF52.k`, the coefficients as :func:`mf52_combined` uses them (scaled by the
road mu and the .tir scale factors; shifts zeroed unless ``shifts=True``; K_ELLIPSE 1 for a file
without combined-slip coefficients)."""
N_CONSTANTS = K_ELLIPSE + 1


@dataclass(frozen=True)
class RelaxationLengths:
    """First-order slip relaxation lengths, m."""

    sigma_kappa: float
    sigma_alpha: float


class MF52:
    """The combined-slip Magic Formula of one tyre on a road of adhesion ``mu``."""

    def __init__(self, coeffs: Mf52Coefficients | None = None, mu: float = 1.0, shifts: bool = False) -> None:
        self.c = coeffs if coeffs is not None else load_mf52()
        self.mu = float(mu)
        self.shifts = bool(shifts)
        self.R0 = self.c.UNLOADED_RADIUS
        self.Fz0 = self.c.FNOMIN * self.c.LFZO
        self.k = self._constants()
        """The scaled coefficients the compiled :func:`mf52_combined` takes."""

    # ------------------------------------------------------------------ fast path
    def _constants(self) -> np.ndarray:
        """The coefficients of :func:`mf52_combined`, scaled and shifted once (indices ``K_*``)."""
        c = self.c
        Fz0 = self.Fz0
        on = 1.0 if self.shifts else 0.0
        LMUXm, LMUYm = c.LMUX * self.mu, c.LMUY * self.mu
        k = np.zeros(N_CONSTANTS)
        k[K_FZ0] = Fz0
        k[K_PHX1], k[K_PHX2] = c.PHX1 * c.LHX * on, c.PHX2 * c.LHX * on
        k[K_PVX1], k[K_PVX2] = c.PVX1 * c.LVX * c.LMUX * self.mu * on, c.PVX2 * c.LVX * c.LMUX * self.mu * on
        k[K_PHY1], k[K_PHY2] = c.PHY1 * c.LHY * on, c.PHY2 * c.LHY * on
        k[K_PVY1], k[K_PVY2] = c.PVY1 * c.LVY * c.LMUY * self.mu * on, c.PVY2 * c.LVY * c.LMUY * self.mu * on
        k[K_PDX1], k[K_PDX2] = c.PDX1 * LMUXm, c.PDX2 * LMUXm
        k[K_PDY1], k[K_PDY2] = c.PDY1 * LMUYm, c.PDY2 * LMUYm
        k[K_CX], k[K_CY] = c.PCX1 * c.LCX, c.PCY1 * c.LCY
        k[K_PEX1], k[K_PEX2], k[K_PEX3], k[K_PEX4], k[K_LEX] = c.PEX1, c.PEX2, c.PEX3, c.PEX4, c.LEX
        k[K_PKX1], k[K_PKX2], k[K_PKX3], k[K_LKX] = c.PKX1, c.PKX2, c.PKX3, c.LKX
        k[K_PEY1], k[K_PEY2], k[K_PEY3], k[K_LEY] = c.PEY1, c.PEY2, c.PEY3, c.LEY
        k[K_KY0] = c.PKY1 * Fz0 * c.LKY
        k[K_PKY2F] = c.PKY2 * Fz0
        k[K_RBX1], k[K_RBX2], k[K_CXA], k[K_REX1], k[K_REX2], k[K_SHXA] = c.RBX1 * c.LXAL, c.RBX2, c.RCX1, c.REX1, c.REX2, c.RHX1
        k[K_RBY1], k[K_RBY2], k[K_RBY3], k[K_CYK], k[K_REY1], k[K_REY2] = c.RBY1 * c.LYKA, c.RBY2, c.RBY3, c.RCY1, c.REY1, c.REY2
        k[K_RHY1], k[K_RHY2] = c.RHY1, c.RHY2
        k[K_RVY1], k[K_RVY2], k[K_RVY4], k[K_RVY5], k[K_RVY6], k[K_LVYKA] = c.RVY1, c.RVY2, c.RVY4, c.RVY5, c.RVY6, c.LVYKA
        k[K_ELLIPSE] = 1.0 if c.combined_slip == FRICTION_ELLIPSE else 0.0
        return k

    def combined(self, kappa: float, tan_alpha: float, Fz: float, full: bool = False) -> tuple[float, ...]:
        """``(F_x, F_y, dF_x/dkappa)`` in the wheel frame (N, N, N); zero for ``Fz <= 0`` (:func:`mf52_combined`).

        ``full`` appends ``(F_x0, F_y0, G_x, G_y, S_Vyk)``.
        """
        out = mf52_combined(float(kappa), float(tan_alpha), float(Fz), self.k)
        return out if full else out[:3]

    # ------------------------------------------------------------------ readable API
    def forces(self, kappa: float, alpha: float, Fz: float) -> tuple[float, float]:
        """Combined-slip ``(F_x, F_y)``, N, for slip ratio ``kappa``, slip angle ``alpha`` (rad), load ``Fz``."""
        fx, fy, _ = self.combined(kappa, math.tan(alpha), Fz)
        return fx, fy

    def pure_longitudinal(self, kappa: float, Fz: float) -> float:
        """F_x0: the longitudinal force at zero slip angle (no combined reduction), N."""
        return self.combined(kappa, 0.0, Fz, True)[3]

    def pure_lateral(self, alpha: float, Fz: float) -> float:
        """F_y0: the lateral force at zero slip ratio, N."""
        return self.combined(0.0, math.tan(alpha), Fz, True)[4]

    def weights(self, kappa: float, alpha: float, Fz: float) -> tuple[float, float]:
        """Combined-slip weights ``(G_x, G_y)`` = (F_x / F_x0, (F_y - S_Vyk) / F_y0).

        PAC2002: G_xa, G_yk, 1 at zero slip angle / zero slip ratio respectively;
        friction ellipse: its two factors (module doc). 0 for ``Fz <= 0``.
        """
        return self.combined(kappa, math.tan(alpha), Fz, True)[5:7]

    def cornering_stiffness(self, Fz: float) -> float:
        """K_y = dF_y0/dalpha at zero slip (closed form), N/rad; negative for this file."""
        c = self.c
        return c.PKY1 * self.Fz0 * math.sin(2.0 * math.atan(Fz / (c.PKY2 * self.Fz0))) * c.LKY

    def slip_stiffness(self, Fz: float) -> float:
        """K_x = dF_x0/dkappa at zero slip (closed form), N."""
        c = self.c
        dfz = (Fz - self.Fz0) / self.Fz0
        return Fz * (c.PKX1 + c.PKX2 * dfz) * math.exp(c.PKX3 * dfz) * c.LKX

    def peak_mu_y(self, Fz: float) -> float:
        """D_y / Fz: the lateral peak friction coefficient at load ``Fz`` (includes the road mu)."""
        c = self.c
        dfz = (Fz - self.Fz0) / self.Fz0
        return (c.PDY1 + c.PDY2 * dfz) * c.LMUY * self.mu

    def relaxation_lengths(self, Fz: float, default_kappa: float = 0.2, default_alpha: float = 0.5) -> RelaxationLengths:
        """PAC2002 relaxation lengths; the documented defaults when the file has no PTX1 / PTY1.

        sigma_kappa = Fz (PTX1 + PTX2 dfz) exp(-PTX3 dfz) R0 / Fz0' LSGKP
        sigma_alpha = PTY1 sin(2 atan(Fz / (PTY2 Fz0'))) R0 LFZO LSGAL
        """
        c = self.c
        Fz = max(Fz, 1.0)
        dfz = (Fz - self.Fz0) / self.Fz0
        if c.PTX1 != 0.0:
            sk = Fz * (c.PTX1 + c.PTX2 * dfz) * math.exp(-c.PTX3 * dfz) * self.R0 / self.Fz0 * c.LSGKP
        else:
            sk = default_kappa
        if c.PTY1 != 0.0 and c.PTY2 != 0.0:
            sa = c.PTY1 * math.sin(2.0 * math.atan(Fz / (c.PTY2 * self.Fz0))) * self.R0 * c.LFZO * c.LSGAL
        else:
            sa = default_alpha
        return RelaxationLengths(max(sk, 1e-3), max(sa, 1e-3))

    def lateral_curve(self, alphas, Fz: float) -> list[float]:
        """Pure lateral force at each slip angle of ``alphas`` (rad), N."""
        return [self.combined(0.0, math.tan(a), Fz)[1] for a in alphas]


@jit_inline
def _pure_longitudinal(kappa: float, dfz: float, Fz: float, k: np.ndarray) -> tuple:
    """Pure longitudinal slip: ``(kx, Dx, Kx, SVx, F_x0, dF_x0/dkappa)`` (shifted slip, peak, slope, shift; N)."""
    PHX1 = k[K_PHX1]
    PHX2 = k[K_PHX2]
    PVX1 = k[K_PVX1]
    PVX2 = k[K_PVX2]
    PDX1 = k[K_PDX1]
    PDX2 = k[K_PDX2]
    Cx = k[K_CX]
    PEX1 = k[K_PEX1]
    PEX2 = k[K_PEX2]
    PEX3 = k[K_PEX3]
    PEX4 = k[K_PEX4]
    LEX = k[K_LEX]
    PKX1 = k[K_PKX1]
    PKX2 = k[K_PKX2]
    PKX3 = k[K_PKX3]
    LKX = k[K_LKX]
    kx = kappa + PHX1 + PHX2 * dfz
    mux = PDX1 + PDX2 * dfz
    if mux < 1e-3:
        mux = 1e-3
    Dx = mux * Fz
    Ex = (PEX1 + (PEX2 + PEX3 * dfz) * dfz) * LEX
    if kx > 0.0:
        Ex *= 1.0 - PEX4
    elif kx < 0.0:
        Ex *= 1.0 + PEX4
    if Ex > 1.0:
        Ex = 1.0
    Kx = Fz * (PKX1 + PKX2 * dfz) * math.exp(PKX3 * dfz) * LKX
    Bx = Kx / (Cx * Dx)
    u = Bx * kx
    phx = u - Ex * (u - math.atan(u))
    tx = Cx * math.atan(phx)
    SVx = Fz * (PVX1 + PVX2 * dfz)
    Fx0 = Dx * math.sin(tx) + SVx
    dFx0 = Dx * math.cos(tx) * Cx / (1.0 + phx * phx) * Bx * (1.0 - Ex + Ex / (1.0 + u * u))
    return kx, Dx, Kx, SVx, Fx0, dFx0


@jit_inline
def _pure_lateral(tan_alpha: float, dfz: float, Fz: float, k: np.ndarray) -> tuple:
    """Pure lateral slip: ``(ay, muy, Dy, Ky, SVy, F_y0)`` (shifted slip, friction, peak, slope, shift; N)."""
    PHY1 = k[K_PHY1]
    PHY2 = k[K_PHY2]
    PVY1 = k[K_PVY1]
    PVY2 = k[K_PVY2]
    PDY1 = k[K_PDY1]
    PDY2 = k[K_PDY2]
    Cy = k[K_CY]
    PEY1 = k[K_PEY1]
    PEY2 = k[K_PEY2]
    PEY3 = k[K_PEY3]
    LEY = k[K_LEY]
    KY0 = k[K_KY0]
    PKY2F = k[K_PKY2F]
    ay = tan_alpha + PHY1 + PHY2 * dfz
    muy = PDY1 + PDY2 * dfz
    if muy < 1e-3:
        muy = 1e-3
    Dy = muy * Fz
    Ey = (PEY1 + PEY2 * dfz) * LEY
    if ay > 0.0:
        Ey *= 1.0 - PEY3
    elif ay < 0.0:
        Ey *= 1.0 + PEY3
    if Ey > 1.0:
        Ey = 1.0
    Ky = KY0 * math.sin(2.0 * math.atan(Fz / PKY2F))
    By = Ky / (Cy * Dy)
    v = By * ay
    SVy = Fz * (PVY1 + PVY2 * dfz)
    Fy0 = Dy * math.sin(Cy * math.atan(v - Ey * (v - math.atan(v)))) + SVy
    return ay, muy, Dy, Ky, SVy, Fy0


@jit_inline
def _friction_ellipse(kx: float, Dx: float, Kx: float, SVx: float, Fx0: float, dFx0: float,
                      ay: float, Dy: float, Ky: float, SVy: float, Fy0: float) -> tuple:
    """Not PAC2002: the file has no combined-slip coefficients. Friction ellipse of ADAMS / Project Chrono
    (ChPac02Tire, use_friction_ellipsis): slips measured from the zero-force point, the force of each
    direction scaled by the slip vector's direction (docs/double-track.md, "Files without combined-slip
    coefficients"). The 8-tuple of :func:`mf52_combined`."""
    kc = kx + SVx / Kx if Kx != 0.0 else kx
    sx = abs(kc)
    ya = ay + SVy / Ky
    sy = abs(ya) / math.sqrt(1.0 + ya * ya)  # sin of the shifted slip angle
    rx, ry = abs(Fx0 - SVx), abs(Fy0 - SVy)
    A = Dy * sx
    N = math.hypot(A, rx * sy)
    if N > 0.0:
        Gx = A / N
        # exact dF_x/dkappa of F_x0 A / N (A, rx both depend on kappa)
        sgx = 1.0 if kc >= 0.0 else -1.0
        drx = dFx0 if Fx0 >= SVx else -dFx0
        dFx = dFx0 * Gx + Fx0 * rx * sy * sy * (Dy * sgx * rx - A * drx) / (N * N * N)
    else:  # at the zero-force point: the limit kappa -> 0 of A / N
        Gx = Dy / math.hypot(Dy, Kx * sy)
        dFx = Gx * dFx0
    N = math.hypot(Dx * sy, ry * sx)
    Gy = Dx * sy / N if N > 0.0 else Dx / math.hypot(Dx, Ky * sx)
    return Gx * Fx0, Gy * Fy0, dFx, Fx0, Fy0, Gx, Gy, 0.0


@jit_inline
def _combined_weights(kappa: float, tan_alpha: float, dfz: float, Fz: float, muy: float, Fx0: float, Fy0: float,
                      dFx0: float, k: np.ndarray) -> tuple:
    """PAC2002 combined slip: the weights G_xa, G_yk and the kappa-induced side force S_Vyk; the 8-tuple of
    :func:`mf52_combined`."""
    RBX1 = k[K_RBX1]
    RBX2 = k[K_RBX2]
    Cxa = k[K_CXA]
    REX1 = k[K_REX1]
    REX2 = k[K_REX2]
    SHxa = k[K_SHXA]
    RBY1 = k[K_RBY1]
    RBY2 = k[K_RBY2]
    RBY3 = k[K_RBY3]
    Cyk = k[K_CYK]
    REY1 = k[K_REY1]
    REY2 = k[K_REY2]
    RHY1 = k[K_RHY1]
    RHY2 = k[K_RHY2]
    RVY1 = k[K_RVY1]
    RVY2 = k[K_RVY2]
    RVY4 = k[K_RVY4]
    RVY5 = k[K_RVY5]
    RVY6 = k[K_RVY6]
    LVYKA = k[K_LVYKA]
    # combined: Fx weight
    Bxa = RBX1 / math.sqrt(1.0 + RBX2 * RBX2 * kappa * kappa)
    Exa = REX1 + REX2 * dfz
    if Exa > 1.0:
        Exa = 1.0
    s = Bxa * (tan_alpha + SHxa)
    s0 = Bxa * SHxa
    Gxa = math.cos(Cxa * math.atan(s - Exa * (s - math.atan(s)))) / math.cos(Cxa * math.atan(s0 - Exa * (s0 - math.atan(s0))))
    # combined: Fy weight and kappa-induced side force
    t = RBY2 * (tan_alpha - RBY3)
    Byk = RBY1 / math.sqrt(1.0 + t * t)
    Eyk = REY1 + REY2 * dfz
    if Eyk > 1.0:
        Eyk = 1.0
    SHyk = RHY1 + RHY2 * dfz
    s = Byk * (kappa + SHyk)
    s0 = Byk * SHyk
    Gyk = math.cos(Cyk * math.atan(s - Eyk * (s - math.atan(s)))) / math.cos(Cyk * math.atan(s0 - Eyk * (s0 - math.atan(s0))))
    Fy = Gyk * Fy0
    Svyk = 0.0
    if RVY6 != 0.0 and RVY5 != 0.0:
        Svyk = muy * Fz * (RVY1 + RVY2 * dfz) / math.sqrt(1.0 + (RVY4 * tan_alpha) ** 2) * math.sin(RVY5 * math.atan(RVY6 * kappa)) * LVYKA
        Fy += Svyk
    return Gxa * Fx0, Fy, Gxa * dFx0, Fx0, Fy0, Gxa, Gyk, Svyk


@jit
def mf52_combined(kappa: float, tan_alpha: float, Fz: float, k: np.ndarray) -> tuple[float, float, float, float, float, float, float, float]:
    """The combined-slip forces of the module doc, compiled: ``(F_x, F_y, dF_x/dkappa, F_x0, F_y0, G_x, G_y, S_Vyk)``.

    Wheel frame, N (and -); zero for ``Fz <= 0``; ``k`` from :meth:`MF52._constants`. The slope is that
    of G_xa F_x0 with G_xa held constant (the plant's linearly implicit wheel-spin update); for the
    friction ellipse it is the exact slope. Split into the compiled helpers above (inlined: one kernel).
    """
    Fz0 = k[K_FZ0]
    ellipse = k[K_ELLIPSE]
    if Fz <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dfz = (Fz - Fz0) / Fz0
    kx, Dx, Kx, SVx, Fx0, dFx0 = _pure_longitudinal(kappa, dfz, Fz, k)
    ay, muy, Dy, Ky, SVy, Fy0 = _pure_lateral(tan_alpha, dfz, Fz, k)
    if ellipse != 0.0:
        return _friction_ellipse(kx, Dx, Kx, SVx, Fx0, dFx0, ay, Dy, Ky, SVy, Fy0)
    return _combined_weights(kappa, tan_alpha, dfz, Fz, muy, Fx0, Fy0, dFx0, k)
