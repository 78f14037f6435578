"""The double-track plant's [tire]-section tyre (docs/derivations.md section 15): its pure-slip curves are eq. 2 and
the Fiala tyre, its resultant stays in the friction circle, its slope dF_x/dkappa is the finite difference."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings, strategies as st

from driftlab.config import TireParams, VehicleParams
from driftlab.tires import fiala
from driftlab.tires.combined import SectionTire
from driftlab.tires.simple_mf import lateral_force

VEH = VehicleParams(mu=0.9)
TIRES = {"mf": TireParams(), "fiala": TireParams(kind="fiala")}
FZ = 0.5 * VEH.Fz_f


@pytest.mark.parametrize("kind", TIRES)
@pytest.mark.parametrize("alpha", [-0.5, -0.1, -0.01, 0.0, 0.03, 0.2, 0.7])
def test_pure_lateral_is_the_sections_curve(kind, alpha):
    tire = SectionTire(TIRES[kind], VEH, 1.0)
    fx, fy, _ = tire.combined(0.0, math.tan(alpha), FZ, rear=False)
    t = TIRES[kind]
    if kind == "mf":
        expect = lateral_force(math.tan(alpha), FZ, VEH.mu, t.B_f, t.C_f)  # eq. 2 with tan(alpha) as the slip
    else:
        expect = fiala.lateral_force(alpha, VEH.mu * FZ, t.C_alpha_f * FZ / VEH.Fz_f)
    assert fx == pytest.approx(0.0, abs=1e-9) and fy == pytest.approx(expect, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("kind", TIRES)
def test_longitudinal_slope_at_zero_slip_is_the_ratio_times_the_cornering_stiffness(kind):
    tire = SectionTire(TIRES[kind], VEH, 0.7)
    C_alpha = (TIRES[kind].C_alpha_r / VEH.Fz_r if kind == "fiala"
               else VEH.mu * TIRES[kind].C_r * abs(TIRES[kind].B_r)) * FZ
    h = 1e-8
    assert (tire.combined(h, 0.0, FZ, True)[0] - tire.combined(-h, 0.0, FZ, True)[0]) / (2 * h) == \
        pytest.approx(0.7 * C_alpha, rel=1e-5)
    assert tire.combined(0.0, 0.0, FZ, True)[2] == pytest.approx(0.7 * C_alpha, rel=1e-12)


@settings(max_examples=300, deadline=None)
@given(kappa=st.floats(-0.95, 2.0), ta=st.floats(-1.5, 1.5), kind=st.sampled_from(list(TIRES)), rear=st.booleans())
def test_resultant_in_the_friction_circle_and_slope_is_the_finite_difference(kappa, ta, kind, rear):
    tire = SectionTire(TIRES[kind], VEH, 1.0)
    fx, fy, dfx = tire.combined(kappa, ta, FZ, rear)
    assert math.hypot(fx, fy) <= VEH.mu * FZ * (1 + 1e-12)
    assert fx * kappa >= 0 and fy * ta <= 0  # against the sliding
    h = 1e-7
    fd = (tire.combined(kappa + h, ta, FZ, rear)[0] - tire.combined(kappa - h, ta, FZ, rear)[0]) / (2 * h)
    C_alpha = tire.k[6 if not rear else 9] * FZ
    psi = math.hypot(C_alpha * kappa, C_alpha * ta) / (1 + kappa)
    if kind == "fiala" and abs(psi - 3 * VEH.mu * FZ) < 1e-3 * VEH.mu * FZ:
        return  # the kink of full sliding
    assert dfx == pytest.approx(fd, rel=1e-4, abs=1e-6 * C_alpha)
