"""The Fiala brush tyre (docs/derivations.md section 13) against its closed form, and in the lower layer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from driftlab.config import AllocationParams, TireParams, VehicleParams
from driftlab.control.allocation import solve_axle_steering
from driftlab.tires import fiala
from driftlab.tires.axle import FIALA, MF, axle_force, inverse, lateral, lateral_slope, peak_slip

VEH = VehicleParams()
CA = 190750.0  # N/rad, the slope of eq. 2 at the paper's front load
FZ = VEH.Fz_f
CAP = VEH.mu * FZ


def polynomial(alpha: float, Fmax: float, Ca: float) -> float:
    """Eq. 13.1 as the textbook writes it (Pacejka 2012, eq. 3.16): the cubic in tan(alpha), saturated."""
    z = math.tan(alpha)
    if abs(z) >= 3 * Fmax / Ca:
        return -math.copysign(Fmax, z)
    return -Ca * z + Ca ** 2 / (3 * Fmax) * abs(z) * z - Ca ** 3 / (27 * Fmax ** 2) * z ** 3


@settings(max_examples=200, deadline=None)
@given(alpha=st.floats(-1.2, 1.2), share=st.floats(0.05, 1.0))
def test_force_is_the_textbook_cubic(alpha, share):
    Fmax = share * CAP
    assert fiala.lateral_force(alpha, Fmax, CA) == pytest.approx(polynomial(alpha, Fmax, CA), rel=1e-12, abs=1e-9 * CAP)


def test_slope_at_zero_slip_is_minus_C_alpha_and_sliding_begins_at_atan_3muFz_over_C_alpha():
    h = 1e-9  # the central difference's error is C_alpha^2 h / (3 F_max) (the |z| z term)
    slope = (fiala.lateral_force(h, CAP, CA) - fiala.lateral_force(-h, CAP, CA)) / (2 * h)
    assert slope == pytest.approx(-CA, rel=1e-6)
    assert lateral_slope(FIALA, 0.0, FZ, VEH.mu, CA, 0.0, 0.0) == pytest.approx(-CA, rel=1e-15)
    a_sl = math.atan(3 * CAP / CA)
    assert peak_slip(FIALA, FZ, VEH.mu, CA, 0.0) == pytest.approx(a_sl, rel=1e-15)
    assert fiala.lateral_force(a_sl * (1 + 1e-9), CAP, CA) == -CAP
    # continuous, with zero slope, at the sliding limit
    assert fiala.lateral_force(a_sl * (1 - 1e-6), CAP, CA) == pytest.approx(-CAP, rel=1e-12)
    assert lateral_slope(FIALA, a_sl * (1 - 1e-6), FZ, VEH.mu, CA, 0.0, 0.0) == pytest.approx(0.0, abs=1e-6 * CA)
    # below sliding the force is strictly less than the capacity
    assert abs(fiala.lateral_force(a_sl * 0.99, CAP, CA)) < CAP


@settings(max_examples=200, deadline=None)
@given(alpha=st.floats(-1.2, 1.2), Fx_share=st.floats(-0.95, 0.95))
def test_slope_is_the_finite_difference(alpha, Fx_share):
    Fx = Fx_share * CAP
    h = 1e-6
    fd = (lateral(FIALA, alpha + h, FZ, 1.0, CA, 0.0, Fx) - lateral(FIALA, alpha - h, FZ, 1.0, CA, 0.0, Fx)) / (2 * h)
    Fmax = fiala.capacity(Fx, FZ, 1.0)
    a_sl = math.atan(3 * Fmax / CA)
    if abs(abs(alpha) - a_sl) > 1e-4:  # not across the kink of full sliding
        # the |z| z term's curvature jumps at zero slip: there the difference is off by C_alpha^2 h / (3 F_max)
        tol = CA ** 2 * h / (3 * Fmax) + 1e-6 * CA
        assert lateral_slope(FIALA, alpha, FZ, 1.0, CA, 0.0, Fx) == pytest.approx(fd, rel=1e-5, abs=tol)


@settings(max_examples=300, deadline=None)
@given(s=st.floats(-0.999, 0.999), Fx_share=st.floats(-0.9, 0.9))
def test_forward_of_inverse_is_identity_below_sliding(s, Fx_share):
    Fx = Fx_share * CAP
    Fmax = fiala.capacity(Fx, FZ, VEH.mu)
    F = s * Fmax
    alpha, _, _ = inverse(FIALA, F, Fx, FZ, VEH.mu, CA, 0.0, 0.0)
    assert abs(alpha) < math.atan(3 * Fmax / CA)
    assert lateral(FIALA, alpha, FZ, VEH.mu, CA, 0.0, Fx) == pytest.approx(F, abs=1e-9 * CAP)


@settings(max_examples=300, deadline=None)
@given(s=st.floats(-0.99, 0.99), Fx_share=st.floats(-0.9, 0.9))
def test_inverse_derivatives_are_finite_differences(s, Fx_share):
    Fx = Fx_share * CAP
    F = s * fiala.capacity(Fx, FZ, VEH.mu)
    _, dF, dFx = inverse(FIALA, F, Fx, FZ, VEH.mu, CA, 0.0, 1e-3)
    h = 1e-5 * CAP * (1 - abs(s)) ** 2
    fd_F = (inverse(FIALA, F + h, Fx, FZ, VEH.mu, CA, 0.0, 1e-3)[0] - inverse(FIALA, F - h, Fx, FZ, VEH.mu, CA, 0.0, 1e-3)[0]) / (2 * h)
    fd_x = (inverse(FIALA, F, Fx + h, FZ, VEH.mu, CA, 0.0, 1e-3)[0] - inverse(FIALA, F, Fx - h, FZ, VEH.mu, CA, 0.0, 1e-3)[0]) / (2 * h)
    if abs(s) < 0.98:  # away from the clamp of (1 - epsilon) of the capacity
        kink = h / (CA * fiala.capacity(Fx, FZ, VEH.mu))  # the |F| kink of the inverse at zero force
        assert dF == pytest.approx(fd_F, rel=1e-4, abs=kink)
        assert dFx == pytest.approx(fd_x, rel=1e-4, abs=1e-12 + kink)


def test_inverse_is_continuous_at_the_sliding_limit():
    """As |F| -> F_max the inverse's slip tends to atan(3 F_max / C_alpha), where the forward curve saturates."""
    a_sl = math.atan(3 * CAP / CA)
    alpha, _, _ = inverse(FIALA, (1 - 1e-12) * CAP, 0.0, FZ, VEH.mu, CA, 0.0, 0.0)
    assert alpha == pytest.approx(-a_sl, rel=1e-3)


def test_drive_force_derates_the_lateral_capacity_to_the_friction_circle():
    Fx = 0.6 * CAP
    deep = math.radians(60)  # fully sliding
    FX, FY, util = axle_force(FIALA, 0.0, Fx * VEH.r, deep, FZ, VEH.mu, CA, 0.0, VEH.r)
    assert FX == pytest.approx(Fx, rel=1e-12)
    assert FY == pytest.approx(-math.sqrt(CAP ** 2 - Fx ** 2), rel=1e-12)
    assert util == pytest.approx(1.0, rel=1e-12)
    # beyond the circle: the drive force held at mu Fz, no lateral force left
    FX, FY, util = axle_force(FIALA, 0.0, 2 * CAP * VEH.r, deep, FZ, VEH.mu, CA, 0.0, VEH.r)
    assert (FX, FY, util) == (pytest.approx(CAP), 0.0, pytest.approx(1.0))


def test_mf_kind_is_eq_2_unchanged():
    from driftlab.tires.simple_mf import axle_body_force, lateral_force

    B, C = TireParams().axle(False)
    for alpha in np.linspace(-0.6, 0.6, 13):
        assert lateral(MF, alpha, FZ, 0.8, B, C, 500.0) == lateral_force(alpha, FZ, 0.8, B, C)
        assert axle_force(MF, 0.1, 900.0, alpha, FZ, 0.8, B, C, VEH.r) == axle_body_force(0.1, 900.0, alpha, FZ, 0.8, B, C, VEH.r)
    assert TireParams().axle_tire(True) == (MF, TireParams().B_r, TireParams().C_r)
    assert TireParams(kind="fiala", C_alpha_r=1e5).axle_tire(True) == (FIALA, 1e5, 0.0)


@settings(max_examples=100, deadline=None)
@given(FX=st.floats(-3000, 3000), FY=st.floats(-7000, 7000), theta=st.floats(-0.3, 0.3))
def test_lower_layer_delivers_the_commanded_body_force(FX, FY, theta):
    """Algorithm 1 with the Fiala inverse (13.3, 13.6): the steering it returns, with eq. 20's torque, gives back
    the commanded body force through the forward tyre, the drive force derating the capacity."""
    wheel = math.hypot(FX, FY)
    if wheel > 0.9 * CAP:
        return
    alloc = AllocationParams()
    st_ = solve_axle_steering(FX, FY, theta, FZ, VEH.mu, CA, 0.0, alloc, math.radians(60), VEH.r, kind=FIALA)
    assert st_.converged
    FXb, FYb, _ = axle_force(FIALA, st_.delta, st_.torque, theta - st_.delta, FZ, VEH.mu, CA, 0.0, VEH.r)
    assert FXb == pytest.approx(FX, abs=1e-3 * CAP) and FYb == pytest.approx(FY, abs=1e-3 * CAP)
