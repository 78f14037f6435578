"""Lower layer (Algorithm 1, eq. 15-20): the Newton-Raphson steering angle reproduces the commanded force."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given, settings, strategies as st

from driftlab.config import AllocationParams, MPCParams, TireParams, VehicleParams
from driftlab.control.allocation import solve_axle_steering
from driftlab.models.bicycle import axle_velocity_angles
from driftlab.models.bicycle import body_to_tire, slip_angles
from driftlab.tires.simple_mf import inverse_lateral, lateral_force

VEH = VehicleParams()
TIRE = TireParams()
ALLOC = AllocationParams()
DMAX = math.radians(MPCParams().delta_max)
R = VEH.r
AXLES = st.sampled_from([VEH.Fz_f, VEH.Fz_r])


@settings(max_examples=300, deadline=None)
@given(Fz=AXLES, rho=st.floats(0.0, 0.9), phi=st.floats(-math.pi, math.pi), delta_true=st.floats(-0.9 * DMAX, 0.9 * DMAX))
def test_steering_reproduces_commanded_lateral_force(Fz, rho, phi, delta_true):
    """Build (FX, FY, theta) from a known solution delta*, solve, feed delta back through eq. 3 and eq. 2."""
    muFz = VEH.mu * Fz
    FX, FY = rho * muFz * math.cos(phi), rho * muFz * math.sin(phi)  # inside the friction circle
    F_lat = body_to_tire(FX, FY, delta_true)[1]
    theta = delta_true + inverse_lateral(F_lat, Fz, VEH.mu, TIRE.B_f, TIRE.C_f)  # alpha = theta - delta
    res = solve_axle_steering(FX, FY, theta, Fz, VEH.mu, TIRE.B_f, TIRE.C_f, ALLOC, DMAX, R)
    assert res.converged and res.iterations <= ALLOC.max_iter
    assert abs(res.delta) <= DMAX
    alpha = theta - res.delta
    F_tire = lateral_force(alpha, Fz, VEH.mu, TIRE.B_f, TIRE.C_f)
    F_cmd = body_to_tire(FX, FY, res.delta)[1]
    assert F_tire == pytest.approx(F_cmd, abs=1e-3 * muFz)
    # eq. 20: the torque is the wheel-frame longitudinal force times r, at the returned angle.
    assert res.torque == pytest.approx((FX * math.cos(res.delta) + FY * math.sin(res.delta)) * R, rel=1e-12, abs=1e-9)
    assert res.torque == pytest.approx(body_to_tire(FX, FY, res.delta)[0] * R, rel=1e-12, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(beta=st.floats(-0.8, 0.8), omega=st.floats(-0.6, 0.6), v=st.floats(5, 20), front=st.booleans(),
       rho=st.floats(0.0, 0.85), phi=st.floats(-math.pi, math.pi))
def test_identity_through_the_vehicle_slip_angles(beta, omega, v, front, rho, phi):
    """At a vehicle state: theta from axle_velocity_angles, slip from eq. 3, force from eq. 2 = command."""
    Fz = VEH.Fz_f if front else VEH.Fz_r
    muFz = VEH.mu * Fz
    FX, FY = rho * muFz * math.cos(phi), rho * muFz * math.sin(phi)
    th_f, th_r = axle_velocity_angles(beta, omega, v, VEH.a, VEH.b)
    theta = th_f if front else th_r
    res = solve_axle_steering(FX, FY, theta, Fz, VEH.mu, TIRE.B_f, TIRE.C_f, ALLOC, DMAX, R)
    assume(abs(res.delta) < DMAX - 1e-6)  # the required angle is within the limits
    assert res.converged
    af, ar = slip_angles(beta, omega, v, res.delta if front else 0.0, 0.0 if front else res.delta, VEH.a, VEH.b)
    alpha = af if front else ar
    assert lateral_force(alpha, Fz, VEH.mu, TIRE.B_f, TIRE.C_f) == pytest.approx(body_to_tire(FX, FY, res.delta)[1], abs=1e-3 * muFz)


def test_axle_velocity_angles_are_eq3_arctan_terms():
    beta, omega, v = -0.5, 0.33, 10.0
    tf, tr = axle_velocity_angles(beta, omega, v, VEH.a, VEH.b)
    assert tf == pytest.approx(math.atan((v * math.sin(beta) + VEH.a * omega) / (v * math.cos(beta))))
    assert tr == pytest.approx(math.atan((v * math.sin(beta) - VEH.b * omega) / (v * math.cos(beta))))


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("Fz", [VEH.Fz_f, VEH.Fz_r])
def test_steering_saturates_at_delta_max(sign, Fz):
    """Velocity direction far beyond the limit: the unconstrained root lies past delta_max; the result is the limit."""
    FX, FY = 500.0, 0.3 * VEH.mu * Fz * sign
    theta = sign * (DMAX + 0.5)
    res = solve_axle_steering(FX, FY, theta, Fz, VEH.mu, TIRE.B_f, TIRE.C_f, ALLOC, DMAX, R)
    assert res.delta == pytest.approx(sign * DMAX, abs=1e-12)
    assert res.torque == pytest.approx((FX * math.cos(res.delta) + FY * math.sin(res.delta)) * R)
    # The required angle really is outside: L has no zero inside the limits (its sign is constant there).
    def L(d):
        return inverse_lateral(-FX * math.sin(d) + FY * math.cos(d), Fz, VEH.mu, TIRE.B_f, TIRE.C_f, ALLOC.epsilon) - theta + d
    samples = [L(-DMAX + 2 * DMAX * k / 200) for k in range(201)]
    assert all(s * samples[0] > 0 for s in samples)


@pytest.mark.parametrize("over", [1.05, 1.5, 3.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_friction_clamp_beyond_mu_Fz(over, sign):
    """|F| > mu Fz: a finite angle within the limits, the one that gives the clamped force (1 - eps) mu Fz."""
    Fz = VEH.Fz_r
    FY = sign * over * VEH.mu * Fz
    theta = -0.2 * sign
    res = solve_axle_steering(0.0, FY, theta, Fz, VEH.mu, TIRE.B_f, TIRE.C_f, ALLOC, DMAX, R)
    assert math.isfinite(res.delta) and math.isfinite(res.torque)
    assert abs(res.delta) <= DMAX
    assert res.converged
    F_lat = body_to_tire(0.0, FY, res.delta)[1]
    if abs(F_lat) > (1 - ALLOC.epsilon) * VEH.mu * Fz:
        # Clamped: the tire gives the clamped force at the returned angle.
        F_tire = lateral_force(theta - res.delta, Fz, VEH.mu, TIRE.B_f, TIRE.C_f)
        assert F_tire == pytest.approx(math.copysign((1 - ALLOC.epsilon) * VEH.mu * Fz, F_lat), rel=1e-6)


def test_zero_force_means_zero_slip():
    res = solve_axle_steering(0.0, 0.0, 0.1, VEH.Fz_f, VEH.mu, TIRE.B_f, TIRE.C_f, ALLOC, DMAX, R)
    assert res.delta == pytest.approx(0.1, abs=1e-9)  # alpha = theta - delta = 0
    assert res.torque == 0.0


@settings(max_examples=100, deadline=None)
@given(beta=st.floats(-0.7, 0.7), omega=st.floats(-0.5, 0.5), v=st.floats(5, 20),
       rf=st.floats(0, 0.8), pf=st.floats(-math.pi, math.pi), rr=st.floats(0, 0.8), pr=st.floats(-math.pi, math.pi))
def test_lower_layer_then_nominal_plant_returns_the_commanded_body_forces(beta, omega, v, rf, pf, rr, pr):
    """The whole lower layer: both axles' angles and torques, applied to the nominal plant at the same state,
    give back the body-frame forces the upper layer asked for (eq. 2, 3, 17, 20 closed into one identity)."""
    from driftlab.signals import ActuatorCommand, Measurement
    from driftlab.plants.nominal import NominalPlant

    u = (rf * VEH.Fz_f * math.cos(pf), rr * VEH.Fz_r * math.cos(pr), rf * VEH.Fz_f * math.sin(pf), rr * VEH.Fz_r * math.sin(pr))
    th_f, th_r = axle_velocity_angles(beta, omega, v, VEH.a, VEH.b)
    fr = solve_axle_steering(u[0], u[2], th_f, VEH.Fz_f, VEH.mu, TIRE.B_f, TIRE.C_f, ALLOC, DMAX, R)
    rr_ = solve_axle_steering(u[1], u[3], th_r, VEH.Fz_r, VEH.mu, TIRE.B_r, TIRE.C_r, ALLOC, DMAX, R)
    assume(abs(fr.delta) < DMAX - 1e-6 and abs(rr_.delta) < DMAX - 1e-6)
    plant = NominalPlant(VEH, TIRE)
    plant.reset(Measurement(0.0, 0.0, 0.0, beta, omega, v))
    plant.advance(ActuatorCommand(fr.delta, rr_.delta, fr.torque, rr_.torque), 0.0)  # sets the command, moves nothing
    f = plant.axle_forces()
    got = (f.FXf, f.FXr, f.FYf, f.FYr)
    for g, want, Fz in zip(got, u, (VEH.Fz_f, VEH.Fz_r, VEH.Fz_f, VEH.Fz_r)):
        assert g == pytest.approx(want, abs=2e-3 * VEH.mu * Fz)


@settings(max_examples=200, deadline=None)
@given(beta=st.floats(-0.8, 0.8), omega=st.floats(-0.6, 0.6), v=st.floats(5, 20),
       rf=st.floats(0.0, 0.9), pf=st.floats(-math.pi, math.pi), rr=st.floats(0.0, 0.9), pr=st.floats(-math.pi, math.pi))
def test_both_axles_in_one_call_solve_eq19_as_brentq_does(beta, omega, v, rf, pf, rr, pr):
    """allocate_axles (one compiled call for both axles) against an independent root of eq. 19 by bisection
    (scipy brentq) on [-delta_max, delta_max], and eq. 20's torque at that root."""
    from scipy.optimize import brentq

    from driftlab.control.allocation import allocate_axles

    loads = (VEH.Fz_f, VEH.Fz_r)
    u = [rf * VEH.mu * loads[0] * math.cos(pf), rr * VEH.mu * loads[1] * math.cos(pr),
         rf * VEH.mu * loads[0] * math.sin(pf), rr * VEH.mu * loads[1] * math.sin(pr)]  # FXf, FXr, FYf, FYr
    theta = axle_velocity_angles(beta, omega, v, VEH.a, VEH.b)
    for rear, st_ in enumerate(allocate_axles(u, theta, VEH, TIRE, ALLOC, DMAX)):
        FX, FY, Fz = u[rear], u[2 + rear], loads[rear]
        B, C = TIRE.axle(bool(rear))

        def eq19(d):
            return inverse_lateral(-FX * math.sin(d) + FY * math.cos(d), Fz, VEH.mu, B, C, ALLOC.epsilon) - theta[rear] + d

        lo, hi = eq19(-DMAX), eq19(DMAX)
        assume(lo < 0.0 < hi)  # one root inside the limits (L increases through it)
        root = brentq(eq19, -DMAX, DMAX, xtol=1e-14)
        assume(abs(root) < DMAX - 1e-3)
        assert st_.converged
        assert st_.delta == pytest.approx(root, abs=1e-8)
        assert st_.torque == pytest.approx((FX * math.cos(root) + FY * math.sin(root)) * R, rel=1e-7, abs=1e-6)
