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

Speed: the plant evaluates 4 wheels per step. Measured on this machine
(see docs/double-track.md): ~1.7 us per wheel with scalar ``math`` in one
closure (~7 us for 4 wheels) vs ~29 us per 4-wheel call with numpy arrays
for a reduced formula (ufunc call overhead dominates for 4 elements), so the
scalar closure is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from driftlab.tires.tir import Mf52Coefficients, load_mf52


def _sgn(x: float) -> float:
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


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
        self.combined = self._build()

    # ------------------------------------------------------------------ fast path
    def _build(self):
        c = self.c
        Fz0 = self.Fz0
        on = 1.0 if self.shifts else 0.0
        PHX1, PHX2 = c.PHX1 * c.LHX * on, c.PHX2 * c.LHX * on
        PVX1, PVX2 = c.PVX1 * c.LVX * c.LMUX * self.mu * on, c.PVX2 * c.LVX * c.LMUX * self.mu * on
        PHY1, PHY2 = c.PHY1 * c.LHY * on, c.PHY2 * c.LHY * on
        PVY1, PVY2 = c.PVY1 * c.LVY * c.LMUY * self.mu * on, c.PVY2 * c.LVY * c.LMUY * self.mu * on
        LMUXm, LMUYm = c.LMUX * self.mu, c.LMUY * self.mu
        PDX1, PDX2 = c.PDX1 * LMUXm, c.PDX2 * LMUXm
        PDY1, PDY2 = c.PDY1 * LMUYm, c.PDY2 * LMUYm
        Cx, Cy = c.PCX1 * c.LCX, c.PCY1 * c.LCY
        PEX1, PEX2, PEX3, PEX4, LEX = c.PEX1, c.PEX2, c.PEX3, c.PEX4, c.LEX
        PKX1, PKX2, PKX3, LKX = c.PKX1, c.PKX2, c.PKX3, c.LKX
        PEY1, PEY2, PEY3, LEY = c.PEY1, c.PEY2, c.PEY3, c.LEY
        KY0 = c.PKY1 * Fz0 * c.LKY
        PKY2F = c.PKY2 * Fz0
        RBX1, RBX2, Cxa, REX1, REX2, SHxa = c.RBX1 * c.LXAL, c.RBX2, c.RCX1, c.REX1, c.REX2, c.RHX1
        RBY1, RBY2, RBY3, Cyk, REY1, REY2 = c.RBY1 * c.LYKA, c.RBY2, c.RBY3, c.RCY1, c.REY1, c.REY2
        RHY1, RHY2 = c.RHY1, c.RHY2
        RVY1, RVY2, RVY4, RVY5, RVY6, LVYKA = c.RVY1, c.RVY2, c.RVY4, c.RVY5, c.RVY6, c.LVYKA
        atan, sin, cos, exp, sqrt = math.atan, math.sin, math.cos, math.exp, math.sqrt

        def combined(kappa: float, tan_alpha: float, Fz: float) -> tuple[float, float, float]:
            """``(F_x, F_y, dF_x/dkappa)`` in the wheel frame; zero for ``Fz <= 0``.

            The slope is that of G_xa F_x0 with G_xa held constant (used by the
            plant's linearly implicit wheel-spin update).
            """
            if Fz <= 0.0:
                return 0.0, 0.0, 0.0
            dfz = (Fz - Fz0) / Fz0
            # pure longitudinal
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
            Bx = Fz * (PKX1 + PKX2 * dfz) * exp(PKX3 * dfz) * LKX / (Cx * Dx)
            u = Bx * kx
            phx = u - Ex * (u - atan(u))
            tx = Cx * atan(phx)
            Fx0 = Dx * sin(tx) + Fz * (PVX1 + PVX2 * dfz)
            dFx0 = Dx * cos(tx) * Cx / (1.0 + phx * phx) * Bx * (1.0 - Ex + Ex / (1.0 + u * u))
            # pure lateral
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
            By = KY0 * sin(2.0 * atan(Fz / PKY2F)) / (Cy * Dy)
            v = By * ay
            Fy0 = Dy * sin(Cy * atan(v - Ey * (v - atan(v)))) + Fz * (PVY1 + PVY2 * dfz)
            # combined: Fx weight
            Bxa = RBX1 / sqrt(1.0 + RBX2 * RBX2 * kappa * kappa)
            Exa = REX1 + REX2 * dfz
            if Exa > 1.0:
                Exa = 1.0
            s = Bxa * (tan_alpha + SHxa)
            s0 = Bxa * SHxa
            Gxa = cos(Cxa * atan(s - Exa * (s - atan(s)))) / cos(Cxa * atan(s0 - Exa * (s0 - atan(s0))))
            # combined: Fy weight and kappa-induced side force
            t = RBY2 * (tan_alpha - RBY3)
            Byk = RBY1 / sqrt(1.0 + t * t)
            Eyk = REY1 + REY2 * dfz
            if Eyk > 1.0:
                Eyk = 1.0
            SHyk = RHY1 + RHY2 * dfz
            s = Byk * (kappa + SHyk)
            s0 = Byk * SHyk
            Gyk = cos(Cyk * atan(s - Eyk * (s - atan(s)))) / cos(Cyk * atan(s0 - Eyk * (s0 - atan(s0))))
            Fy = Gyk * Fy0
            if RVY6 != 0.0 and RVY5 != 0.0:
                Fy += muy * Fz * (RVY1 + RVY2 * dfz) / sqrt(1.0 + (RVY4 * tan_alpha) ** 2) * sin(RVY5 * atan(RVY6 * kappa)) * LVYKA
            return Gxa * Fx0, Fy, Gxa * dFx0

        return combined

    # ------------------------------------------------------------------ readable API
    def forces(self, kappa: float, alpha: float, Fz: float) -> tuple[float, float]:
        """Combined-slip ``(F_x, F_y)``, N, for slip ratio ``kappa``, slip angle ``alpha`` (rad), load ``Fz``."""
        fx, fy, _ = self.combined(kappa, math.tan(alpha), Fz)
        return fx, fy

    def pure_longitudinal(self, kappa: float, Fz: float) -> float:
        """F_x0: the longitudinal force at zero slip angle (no combined reduction), N."""
        return self._pure(kappa, 0.0, Fz)[0]

    def pure_lateral(self, alpha: float, Fz: float) -> float:
        """F_y0: the lateral force at zero slip ratio, N."""
        return self._pure(0.0, math.tan(alpha), Fz)[1]

    def _pure(self, kappa: float, tan_alpha: float, Fz: float) -> tuple[float, float]:
        # Pure forces are the combined ones with the weights removed.
        gx, gy = self._weights(kappa, tan_alpha, Fz)
        fx, fy, _ = self.combined(kappa, tan_alpha, Fz)
        svyk = self._svyk(kappa, tan_alpha, Fz)
        return (fx / gx if gx != 0 else 0.0), ((fy - svyk) / gy if gy != 0 else 0.0)

    def _svyk(self, kappa: float, tan_alpha: float, Fz: float) -> float:
        c = self.c
        if Fz <= 0 or c.RVY5 == 0 or c.RVY6 == 0:
            return 0.0
        dfz = (Fz - self.Fz0) / self.Fz0
        muy = max((c.PDY1 + c.PDY2 * dfz) * c.LMUY * self.mu, 1e-3)
        return (muy * Fz * (c.RVY1 + c.RVY2 * dfz) / math.sqrt(1 + (c.RVY4 * tan_alpha) ** 2)
                * math.sin(c.RVY5 * math.atan(c.RVY6 * kappa)) * c.LVYKA)

    def _weights(self, kappa: float, tan_alpha: float, Fz: float) -> tuple[float, float]:
        c = self.c
        dfz = (Fz - self.Fz0) / self.Fz0

        def g(B: float, C: float, E: float, x: float, sh: float) -> float:
            E = min(E, 1.0)
            s, s0 = B * (x + sh), B * sh
            return math.cos(C * math.atan(s - E * (s - math.atan(s)))) / math.cos(C * math.atan(s0 - E * (s0 - math.atan(s0))))

        Bxa = c.RBX1 * math.cos(math.atan(c.RBX2 * kappa)) * c.LXAL
        Byk = c.RBY1 * math.cos(math.atan(c.RBY2 * (tan_alpha - c.RBY3))) * c.LYKA
        gx = g(Bxa, c.RCX1, c.REX1 + c.REX2 * dfz, tan_alpha, c.RHX1)
        gy = g(Byk, c.RCY1, c.REY1 + c.REY2 * dfz, kappa, c.RHY1 + c.RHY2 * dfz)
        return gx, gy

    def weights(self, kappa: float, alpha: float, Fz: float) -> tuple[float, float]:
        """Combined-slip weights ``(G_xa, G_yk)``; 1 at zero slip angle / zero slip ratio respectively."""
        return self._weights(kappa, math.tan(alpha), Fz)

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
