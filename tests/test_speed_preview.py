"""The planned speed over the MPC's horizon (docs/paths.md, eq. P8-P10; not in the paper): the Reference's v_r ahead
against speed_at read here, the time-varying model against stepping x[j+1] = A_d(kappa_j, v_j) x + B_d u + c_j built
here from the tracking model, and a constant plan giving exactly the QP of no plan."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from driftlab.config import MPCParams, VehicleParams, load_config
from driftlab.control.mpc import LTVMPC, HorizonReference
from driftlab.control.reference import Reference
from driftlab.models.tracking import E_V, continuous_matrices, discretize
from driftlab.paths import build_path, table_for

VEH = dataclasses.replace(VehicleParams(), mu=3.0)  # octagons far from the test points
MP = MPCParams(dFX_max=1e12, dFY_max=1e12)
X = np.array([0.4, -0.05, 0.6, 0.03])
U = np.array([-300.0, 500.0, 3000.0, 2500.0])


@pytest.fixture(scope="module")
def hairpin_reference():
    cfg = load_config(None, [], parts={"path": table_for("hairpin")})
    return cfg, Reference.of(cfg, build_path(cfg.path, cfg.controller.vehicle))


def test_speed_ahead_is_speed_at_the_arc_lengths_the_car_reaches(hairpin_reference):
    cfg, ref = hairpin_reference
    assert ref.has_speed_profile
    T, n = cfg.mpc.T, cfg.mpc.Np + 1
    for s in (0.0, 30.0, 38.5, 47.0, 100.0):
        v0 = ref.speed(s)
        want = [ref.path.speed_at(s + v0 * j * T, -1.0) for j in range(n)]
        np.testing.assert_array_equal(ref.speed_ahead(s, v0, n), want)
    drops = [ref.speed_ahead(s, ref.speed(s), n) for s in np.arange(0.0, ref.path.length, 1.0)]
    assert max(v[0] - v[-1] for v in drops) > 1.0  # braking into a hairpin: the plan falls over the horizon


def test_no_speed_profile_gives_none():
    cfg = load_config(None, [])
    ref = Reference.of(cfg, build_path(cfg.path, cfg.controller.vehicle))
    assert not ref.has_speed_profile and ref.speed_ahead(3.0, 10.0, 5) is None


def solve(horizon, mp=MP):
    mpc = LTVMPC(mp, VEH)
    mpc.solve(X, U, -0.3, 10.5, 1 / 20, 10.0, None, 0.5, horizon)
    return mpc


def test_constant_plan_is_exactly_no_plan():
    n = MP.Np + 1
    kappa = np.linspace(1 / 20, 1 / 10, n)
    omega = 10.0 * kappa
    for mp in (MP, dataclasses.replace(MP, affine_term=True)):
        a = solve(HorizonReference(kappa, omega), mp)
        b = solve(HorizonReference(kappa, omega, v_r=np.full(n, 10.0)), mp)
        for qa, qb in zip(a.qp_data(), b.qp_data()):
            np.testing.assert_array_equal(qa, qb)


@pytest.mark.parametrize("affine", [False, True])
def test_planned_speed_enters_A_c_and_the_speed_error(affine):
    mp = dataclasses.replace(MP, affine_term=affine)
    n = mp.Np + 1
    kappa = np.linspace(1 / 20, 1 / 12, n)
    v_plan = np.linspace(10.0, 7.0, n)
    omega = kappa * v_plan
    mpc = solve(HorizonReference(kappa, omega, v_r=v_plan), mp)
    H, f, *_ = mpc.qp_data()
    dU = -np.linalg.solve(H, f)
    xk, u, want = X.copy(), U.copy(), []
    for j in range(mp.Np):
        A, B = continuous_matrices(-0.3, 10.5, v_plan[j], kappa[j], VEH.m, VEH.Iz, VEH.a, VEH.b, mp.kappa_sq_sign)
        Ad, Bd = discretize(A, B, mp.T)
        c = np.zeros(4)
        if affine:
            c[1] = -mp.T * kappa[j] * v_plan[j]  # f(x0, 0) at v = v_r,j
        c[3] -= omega[j + 1] - omega[j]
        c[E_V] -= v_plan[j + 1] - v_plan[j]  # e_v = v - v_r: the plan's move (eq. P8)
        if j < mp.Nc:
            u = u + dU[4 * j:4 * j + 4]
        xk = Ad @ xk + Bd @ u + c
        want.append(xk)
    np.testing.assert_allclose(mpc.last_prediction, np.array(want), rtol=1e-7, atol=1e-9)


def measurement_near(path, s0):
    from driftlab.signals import Measurement

    p = path.point(s0)
    return Measurement(p.x, p.y + 0.2, p.psi_r + 0.05, -0.05, 0.3, 12.0)


@pytest.mark.parametrize("preview", [False, True])
def test_paper_controller_horizon_carries_the_plan(hairpin_reference, preview):
    """The paper's controller: the plan's v_r ahead on the horizon (eq. P8), eq. 9's feed-forward at kappa_j v_r,j
    (P10) with the preview, kappa_r and omega_r frozen without it (the paper's form but for the plan)."""
    from driftlab.control.hierarchical import HierarchicalController

    cfg, ref = hairpin_reference
    ctrl = HierarchicalController(cfg, ref.path, preview=preview)
    s0, T, n = 35.0, cfg.mpc.T, cfg.mpc.Np + 1
    meas = measurement_near(ref.path, s0)
    point = ctrl.reference.at(meas, s0)
    x, omega_r, hz = ctrl._tracking(meas, point)
    v0 = point.v_r
    v_want = np.array([ref.path.speed_at(point.s + v0 * j * T, -1.0) for j in range(n)])
    np.testing.assert_array_equal(hz.v_r, v_want)
    assert x[E_V] == pytest.approx(meas.v - v0)
    if preview:
        kappa = np.array([ref.path.kappa(point.s + v0 * j * T) for j in range(n)])
        np.testing.assert_allclose(hz.omega_r, omega_r + kappa * v_want - point.kappa_r * v0, rtol=0, atol=1e-12)
    else:
        assert np.all(hz.kappa == point.kappa_r) and np.all(hz.omega_r == omega_r)


def test_sideslip_horizon_carries_the_plan(hairpin_reference):
    from driftlab.control import build_controller

    cfg, ref = hairpin_reference
    cfg = load_config(None, ['controller.kind="sideslip-mpc"'], parts={"path": table_for("hairpin")})
    ctrl = build_controller(cfg, ref.path)
    s0, T, n = 35.0, cfg.mpc.T, cfg.mpc.Np + 1
    meas = measurement_near(ref.path, s0)
    point = ctrl.reference.at(meas, s0)
    _, _, hz = ctrl._tracking(meas, point)
    v_want = [ref.path.speed_at(point.s + point.v_r * j * T, -1.0) for j in range(n)]
    np.testing.assert_array_equal(hz.v_r, v_want)
