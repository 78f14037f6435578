"""Independent cross-check of driftlab's vehicle model against CommonRoad's published models.

driftlab side: :class:`driftlab.plants.nominal.NominalPlant` (the paper's eq. 1-3: 3-DoF
bicycle, simplified lateral Magic Formula, static axle loads). Peer side: the PyPI package
``commonroad-vehicle-models`` (import name ``vehiclemodels``), its single-track model ST
(linear tire) and its single-track drift model STD (Pacejka tire, wheel spin states).

What is compared, why, every parameter bridge and every defect of the peer package that is
worked around here is written down in docs/commonroad-crosscheck.md; the numbers in the
comments below are the ones measured with commonroad-vehicle-models 3.0.2.

Conventions of the peer package (read from its source, 3.0.2):

- ST state  x = [sx, sy, delta_f, v, psi, psi_dot, beta]   (v: speed of the CoG)
- STD state x = ST state + [omega_wheel_front, omega_wheel_rear]
- input     u = [steering angle rate, longitudinal acceleration]
- ST: linear tire, per-axle cornering stiffness mu * C_S * Fz with mu = tire.p_dy1 and
  C_Sf = C_Sr = -tire.p_ky1 / tire.p_dy1 (there are no C_Sf / C_Sr / mu fields), loads
  m (g l_r -+ u2 h_s) / L, and v_dot = u2 exactly (no tire drag).
- STD / MB: Pacejka tire of utils/tire_model.py (ISO slip-angle sign, p_ky1 < 0 like
  driftlab's B < 0); MB's x4, x11 are the sprung mass's v_x, v_y (not the speed).

The optional last part compares driftlab's DoubleTrackPlant with CommonRoad's MB (skipped
when driftlab.plants.double_track cannot be imported).
"""

from __future__ import annotations

import dataclasses
import math
from importlib import metadata

import numpy as np
import pytest

pytest.importorskip("vehiclemodels")
st_mod = pytest.importorskip("vehiclemodels.vehicle_dynamics_st")
std_mod = pytest.importorskip("vehiclemodels.vehicle_dynamics_std")
pv2_mod = pytest.importorskip("vehiclemodels.parameters_vehicle2")
tire_mod = pytest.importorskip("vehiclemodels.utils.tire_model")
from scipy.integrate import solve_ivp  # noqa: E402

from driftlab.config import TireParams, VehicleParams  # noqa: E402
from driftlab.signals import ActuatorCommand, Measurement  # noqa: E402
from driftlab.plants.nominal import NominalPlant, NominalPlantParams  # noqa: E402

vehicle_dynamics_st = st_mod.vehicle_dynamics_st
vehicle_dynamics_std = std_mod.vehicle_dynamics_std
parameters_vehicle2 = pv2_mod.parameters_vehicle2

CR_VERSION = metadata.version("commonroad-vehicle-models")
G_CR = 9.81  # CommonRoad hard-codes g = 9.81 in every model
DT_LOG = 0.005  # s: sample grid of both sides (= driftlab's default plant step)
DEG = math.pi / 180.0


# --------------------------------------------------------------------------- parameter sets

def driftlab_defaults() -> tuple[VehicleParams, TireParams]:
    """driftlab's own defaults (the paper's table): B = -11.52, C = 1.62, mu = 1."""
    return VehicleParams(), TireParams()


def _bmw320i() -> tuple[VehicleParams, TireParams]:
    """CommonRoad's vehicle 2 (BMW 320i) body and its own Pacejka lateral B, C, D in driftlab's form."""
    p = parameters_vehicle2()
    t = p.tire
    return (VehicleParams(m=p.m, Iz=p.I_z, a=p.a, b=p.b, r=p.R_w, mu=t.p_dy1, g=G_CR),
            _one_pair(t.p_ky1 / (t.p_cy1 * t.p_dy1), t.p_cy1))


def _one_pair(B: float, C: float) -> TireParams:
    """The same (B, C) on both axles: CommonRoad's models have one tire."""
    return TireParams(B_f=B, C_f=C, B_r=B, C_r=C)


def _pair(tire: TireParams) -> tuple[float, float]:
    """The one (B, C) of a tire that is the same on both axles."""
    assert tire.axle(False) == tire.axle(True), "CommonRoad's models have one tire for both axles"
    return tire.axle(False)


PARAM_SETS = {"driftlab": driftlab_defaults, "bmw320i": _bmw320i}


def _set(obj, **values) -> None:
    """setattr that refuses names the dataclass does not have.

    CommonRoad's parameter objects are plain mutable dataclasses: assigning a field that does
    not exist (``p.C_Sf``, ``p.mu``: documented in its model paper, absent in 3.0.x) is
    silently accepted and silently ignored by the models.
    """
    names = {f.name for f in dataclasses.fields(obj)}
    for key, value in values.items():
        if key not in names:
            raise AttributeError(f"{type(obj).__name__} has no field {key!r}")
        setattr(obj, key, value)


def cr_params(veh: VehicleParams, tire: TireParams, *, pacejka: bool = False, wheel_inertia: float = 0.01):
    """A fresh CommonRoad parameter object matched to driftlab's (never shared between runs).

    ST reads only m, I_z, a, b, h_s and tire.p_dy1 / p_ky1: p_dy1 = mu and p_ky1 = mu B C give
    the same per-axle cornering stiffness mu |B C| Fz as driftlab's slope at zero slip. h_s = 0
    removes ST's and STD's load transfer (driftlab has static loads). With ``pacejka`` the STD
    tire is made identical to driftlab's eq. 2 in pure slip (C = p_cy1, E = 0, no shifts),
    free rolling gives zero longitudinal force (p_hx1 = p_vx1 = 0: the shipped values give a
    force at zero slip, p_vx1 even inside the sine), the combined-slip weight G_x_alpha stays
    positive (r_cx1 = 1: with the shipped 1.2568 it turns negative above ~26 deg slip angle
    and the free-rolling wheel becomes unstable) and the wheels are made nearly massless
    (driftlab's nominal plant has no wheel spin inertia).
    """
    assert veh.g == G_CR, "CommonRoad hard-codes g = 9.81"
    p = parameters_vehicle2()
    _set(p, m=veh.m, I_z=veh.Iz, a=veh.a, b=veh.b, h_s=0.0, h_cg=0.0, R_w=veh.r)
    B, C = _pair(tire)
    _set(p.tire, p_dy1=veh.mu, p_ky1=veh.mu * B * C)
    if pacejka:
        _set(p, I_y_w=wheel_inertia)
        _set(p.tire, p_cy1=C, p_ey1=0.0, p_hx1=0.0, p_vx1=0.0, r_vy1=0.0, r_cx1=1.0)
    return p


def axle_stiffness(veh: VehicleParams, tire: TireParams) -> tuple[float, float]:
    """driftlab's cornering stiffness per axle at zero slip, |d F_y / d alpha| = mu Fz |B C|, N/rad."""
    B, C = _pair(tire)
    k = veh.mu * abs(B * C)
    return k * veh.Fz_f, k * veh.Fz_r


def closed_form(veh: VehicleParams, tire: TireParams, v: float, delta: float) -> tuple[float, float]:
    """Steady state of the linear bicycle: yaw rate v delta / (L + K_us v^2) and sideslip."""
    Cf, Cr = axle_stiffness(veh, tire)
    L = veh.L
    K_us = veh.m / L * (veh.b / Cf - veh.a / Cr)
    omega = v * delta / (L + K_us * v * v)
    beta = delta * (veh.b - veh.m * veh.a * v * v / (L * Cr)) / (L + K_us * v * v)
    return omega, beta


# --------------------------------------------------------------------------- simulations

def run_driftlab(veh, tire, v0, delta, T, beta0=0.0, omega0=0.0):
    """Step steer (front only, rear steer 0, torque 0) from the given state; samples on DT_LOG."""
    plant = NominalPlant(veh, tire, NominalPlantParams())
    plant.reset(Measurement(0.0, 0.0, 0.0, beta0, omega0, v0))
    cmd = ActuatorCommand(delta, 0.0, 0.0, 0.0)
    plant.advance(cmd, 0.0)  # holds the command from t = 0 on; integrates nothing
    n = int(round(T / DT_LOG))
    rows = []
    for k in range(n + 1):
        if k:
            plant.advance(cmd, DT_LOG)
        m = plant.measure()
        f = plant.axle_forces()
        FX, FY = f.FXf + f.FXr, f.FYf + f.FYr
        vdot = (FX * math.cos(m.beta) + FY * math.sin(m.beta)) / veh.m  # eq. 1, third line
        rows.append((k * DT_LOG, m.omega, m.beta, m.v, vdot))
    a = np.array(rows)
    return {"t": a[:, 0], "omega": a[:, 1], "beta": a[:, 2], "v": a[:, 3], "vdot": a[:, 4]}


def run_st(p, v0, delta, T, accel=None):
    """CommonRoad ST with the steering step as initial condition (its steering rate is capped at
    0.4 rad/s) and steering rate 0; ``accel`` = (t, a) samples of the longitudinal
    acceleration input, linearly interpolated, or None for 0."""
    t_eval = np.linspace(0.0, T, int(round(T / DT_LOG)) + 1)

    def rhs(t, x):
        u2 = 0.0 if accel is None else float(np.interp(t, accel[0], accel[1]))
        return vehicle_dynamics_st(list(x), [0.0, u2], p)

    sol = solve_ivp(rhs, (0.0, T), [0.0, 0.0, delta, v0, 0.0, 0.0, 0.0], method="RK45",
                    rtol=1e-10, atol=1e-12, t_eval=t_eval, max_step=DT_LOG)
    assert sol.success, sol.message
    return {"t": sol.t, "omega": sol.y[5], "beta": sol.y[6], "v": sol.y[3]}


def run_std(p, v0, delta, T, beta0=0.0, omega0=0.0):
    """CommonRoad STD, coasting (u = 0), wheels started free-rolling.

    init_std() would start the front wheel at v cos(beta) cos(delta) / R, which drops the
    (v sin(beta) + a omega) sin(delta) part of the wheel-plane speed; the exact free-rolling
    speeds are used instead. The model writes into its state argument (clamps of negative
    wheel speeds), so it gets a copy; LSODA because the wheel-spin modes are stiff.
    """
    uwf = v0 * math.cos(beta0) * math.cos(delta) + (v0 * math.sin(beta0) + p.a * omega0) * math.sin(delta)
    uwr = v0 * math.cos(beta0)
    x0 = [0.0, 0.0, delta, v0, 0.0, omega0, beta0, uwf / p.R_w, uwr / p.R_w]
    t_eval = np.linspace(0.0, T, int(round(T / DT_LOG)) + 1)
    sol = solve_ivp(lambda t, x: vehicle_dynamics_std(list(x), [0.0, 0.0], p), (0.0, T), x0,
                    method="LSODA", rtol=1e-9, atol=1e-9, t_eval=t_eval)
    assert sol.success, sol.message
    return {"t": sol.t, "omega": sol.y[5], "beta": sol.y[6], "v": sol.y[3]}


def max_abs(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


# --------------------------------------------------------------------------- the bridge itself

@pytest.mark.parametrize("pset", sorted(PARAM_SETS))
def test_st_cornering_stiffness_matches(pset):
    """ST's effective per-axle stiffness, probed from its right-hand side, equals driftlab's mu Fz |B C|.

    Probing (instead of trusting the assignment) guards against settings the model ignores.
    """
    veh, tire = PARAM_SETS[pset]()
    p = cr_params(veh, tire)
    v, h = 15.0, 1e-6
    x = [0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0]

    def d(i):  # d(psi_ddot)/dx_i and d(beta_dot)/dx_i, central differences (ST is linear in x_i)
        xp, xm = list(x), list(x)
        xp[i] += h
        xm[i] -= h
        fp, fm = vehicle_dynamics_st(xp, [0.0, 0.0], p), vehicle_dynamics_st(xm, [0.0, 0.0], p)
        return (fp[5] - fm[5]) / (2 * h), (fp[6] - fm[6]) / (2 * h)

    dpsi_ddelta, dbeta_ddelta = d(2)
    Cf_st = dpsi_ddelta * p.I_z / p.a               # psi_ddot = a Fyf / Iz, Fyf = Cf delta
    Cf_st_2 = dbeta_ddelta * p.m * v                # beta_dot = Fyf / (m v)
    dpsi_dbeta, _ = d(6)
    Cr_st = (dpsi_dbeta * p.I_z + p.a * Cf_st) / p.b  # psi_ddot = (-a Cf + b Cr) beta / Iz
    Cf, Cr = axle_stiffness(veh, tire)
    assert Cf_st == pytest.approx(Cf, rel=1e-6)
    assert Cf_st_2 == pytest.approx(Cf, rel=1e-6)
    assert Cr_st == pytest.approx(Cr, rel=1e-6)


@pytest.mark.parametrize("pset", sorted(PARAM_SETS))
def test_std_pure_lateral_tire_is_driftlab_eq2(pset):
    """With the bridge of cr_params(pacejka=True), STD's pure-slip lateral Pacejka is eq. 2, also past the peak.

    driftlab's forces come from the plant's public API: at delta = 0, omega = 0 both slip
    angles equal beta (eq. 3), so FYf, FYr are eq. 2 at alpha = beta and the static loads.
    """
    veh, tire = PARAM_SETS[pset]()
    p = cr_params(veh, tire, pacejka=True)
    plant = NominalPlant(veh, tire, NominalPlantParams())
    for alpha_deg in (-40.0, -20.0, -8.0, -3.0, -0.5, 0.5, 3.0, 8.0, 20.0, 40.0):
        alpha = alpha_deg * DEG
        plant.reset(Measurement(0.0, 0.0, 0.0, alpha, 0.0, 15.0))  # command reset to all zero
        f = plant.axle_forces()
        Fyf_cr = tire_mod.formula_lateral(alpha, 0.0, veh.Fz_f, p.tire)[0]
        Fyr_cr = tire_mod.formula_lateral(alpha, 0.0, veh.Fz_r, p.tire)[0]
        # combined-slip weighting at zero longitudinal slip is exactly 1
        Fyf_comb = tire_mod.formula_lateral_comb(0.0, alpha, 0.0, veh.mu, veh.Fz_f, Fyf_cr, p.tire)
        assert f.FYf == pytest.approx(Fyf_cr, rel=1e-9, abs=1e-6)
        assert f.FYr == pytest.approx(Fyr_cr, rel=1e-9, abs=1e-6)
        assert Fyf_comb == pytest.approx(Fyf_cr, rel=1e-12)


# --------------------------------------------------------------------------- ST: linear step steer

ST_CASES = [  # (parameter set, speed m/s, front steer step deg): small steps, linear range
    ("driftlab", 15.0, 1.0),
    ("driftlab", 20.0, 1.0),
    ("driftlab", 10.0, 1.0),
    ("bmw320i", 15.0, 1.0),
]


@pytest.mark.parametrize("pset,v0,delta_deg", ST_CASES)
def test_st_step_steer_speed_matched(pset, v0, delta_deg):
    """3 s step steer; ST's acceleration input is driftlab's own v_dot (speed-matched bridge).

    Tolerances (docs/commonroad-crosscheck.md): steady yaw rate 2 %, steady sideslip 0.1 deg,
    yaw-rate trace 2 % of the steady value; both against ST and against the closed form.
    """
    veh, tire = PARAM_SETS[pset]()
    delta, T = delta_deg * DEG, 3.0
    dl = run_driftlab(veh, tire, v0, delta, T)
    st = run_st(cr_params(veh, tire), v0, delta, T, accel=(dl["t"], dl["vdot"]))

    # the bridge: same speed history (interpolation of v_dot on a 5 ms grid only)
    assert max_abs(dl["v"], st["v"]) < 1e-3
    assert dl["v"][-1] < v0  # driftlab does lose speed through the tire forces

    om_cf, beta_cf = closed_form(veh, tire, dl["v"][-1], delta)
    om_dl, om_st = dl["omega"][-1], st["omega"][-1]
    # steady state (the yaw mode has decayed long before 3 s: time constant < 0.1 s)
    assert om_dl == pytest.approx(om_st, rel=0.02)
    assert om_dl == pytest.approx(om_cf, rel=0.02)
    assert om_st == pytest.approx(om_cf, rel=1e-3)  # ST is the linear bicycle itself
    assert abs(dl["beta"][-1] - st["beta"][-1]) < 0.1 * DEG
    assert abs(dl["beta"][-1] - beta_cf) < 0.1 * DEG
    assert abs(st["beta"][-1] - beta_cf) < 0.005 * DEG
    # whole transient
    assert max_abs(dl["omega"], st["omega"]) < 0.02 * abs(om_cf)
    assert max_abs(dl["beta"], st["beta"]) < 0.1 * DEG


def test_st_linear_tire_limit_isolates_structure():
    """Same stiffness, 3x the friction and a third of |B|: driftlab's tire curvature at 1 deg shrinks ~9x.

    What remains is the model structure (eq. 1/3 with full trigonometry versus ST's small-angle
    linear bicycle): the residuals must shrink accordingly, which shows that the differences of
    test_st_step_steer_speed_matched come from the tire curve, not from the equations of motion.
    """
    veh0, tire0 = driftlab_defaults()
    v0, delta, T = 15.0, 1.0 * DEG, 3.0
    veh = dataclasses.replace(veh0, mu=3.0)
    tire = dataclasses.replace(tire0, B_f=tire0.B_f / 3.0, B_r=tire0.B_r / 3.0)
    assert axle_stiffness(veh, tire) == pytest.approx(axle_stiffness(veh0, tire0), rel=1e-12)
    res = {}
    for name, (vv, tt) in {"curved": (veh0, tire0), "near_linear": (veh, tire)}.items():
        dl = run_driftlab(vv, tt, v0, delta, T)
        st = run_st(cr_params(vv, tt), v0, delta, T, accel=(dl["t"], dl["vdot"]))
        om_cf, _ = closed_form(vv, tt, dl["v"][-1], delta)
        res[name] = (max_abs(dl["omega"], st["omega"]) / abs(om_cf), max_abs(dl["beta"], st["beta"]))
    assert res["near_linear"][0] < res["curved"][0] / 4
    assert res["near_linear"][1] < res["curved"][1] / 4
    assert res["near_linear"][0] < 0.002          # 0.2 % of the steady yaw rate
    assert res["near_linear"][1] < 0.002 * DEG


def test_st_zero_acceleration_bridge():
    """The literal bridge (ST u2 = 0 against driftlab torque 0): speeds part, path curvature does not.

    ST's v_dot is its input and nothing else, so it holds the speed exactly; driftlab's eq. 1
    decelerates by the tire forces' components along the velocity (front force turned by the
    steer, sideslip). The yaw rate then differs by the speed ratio, the curvature omega / v not.
    """
    veh, tire = driftlab_defaults()
    v0, delta, T = 15.0, 1.0 * DEG, 3.0
    dl = run_driftlab(veh, tire, v0, delta, T)
    st = run_st(cr_params(veh, tire), v0, delta, T, accel=None)
    assert max_abs(st["v"], v0) < 1e-9
    loss = v0 - dl["v"][-1]
    assert 0.0 < loss < 0.01 * v0
    # driftlab's speed loss is the integral of its own tire drag (trapezoid on the 5 ms grid)
    assert loss == pytest.approx(-np.trapezoid(dl["vdot"], dl["t"]) if hasattr(np, "trapezoid")
                                 else -np.trapz(dl["vdot"], dl["t"]), rel=1e-3)
    om_cf, _ = closed_form(veh, tire, v0, delta)
    kappa_dl = dl["omega"] / dl["v"]
    kappa_st = st["omega"] / st["v"]
    assert kappa_dl[-1] == pytest.approx(kappa_st[-1], rel=2e-3)
    assert max_abs(kappa_dl, kappa_st) < 0.02 * abs(om_cf) / v0


# --------------------------------------------------------------------------- STD: large slip

STD_CASES = [  # (name, v0, delta deg, beta0 deg, omega0 rad/s, duration s)
    ("step8deg", 15.0, 8.0, 0.0, 0.0, 3.0),        # front slip starts past the peak (7.3 deg)
    ("spin_out", 12.0, -10.0, -20.0, 0.8, 1.0),    # rear far past the peak, |beta| up to 66 deg
]


@pytest.mark.parametrize("name,v0,delta_deg,beta0_deg,omega0,T", STD_CASES)
def test_std_large_slip(name, v0, delta_deg, beta0_deg, omega0, T):
    """STD with eq. 2 as its pure-slip tire and near-massless wheels follows driftlab past the peak.

    Residual cause: STD's wheels are still states (slip settles at ~1e-6, not 0) and carry
    0.01 kg m^2 each. Measured (3.0.2): step8deg 7e-6 rad/s, 3e-4 deg, 1.5e-4 m/s; spin_out
    7e-5 rad/s, 4.5e-3 deg, 8e-4 m/s. The tolerances are 4-70x those, and 6-20x below what a
    5 % error in Iz, m or the tire stiffness of either side produces in step8deg.
    """
    veh, tire = driftlab_defaults()
    delta, beta0 = delta_deg * DEG, beta0_deg * DEG
    dl = run_driftlab(veh, tire, v0, delta, T, beta0=beta0, omega0=omega0)
    sd = run_std(cr_params(veh, tire, pacejka=True), v0, delta, T, beta0=beta0, omega0=omega0)
    assert max_abs(dl["omega"], sd["omega"]) < 5e-4
    assert max_abs(dl["beta"], sd["beta"]) < 0.02 * DEG
    assert max_abs(dl["v"], sd["v"]) < 5e-3
    assert np.max(np.abs(dl["beta"])) < 80 * DEG  # both models use different arctan branches past 90 deg


def test_std_shipped_wheel_inertia_only_slows_the_speed_loss():
    """With CommonRoad's own wheel inertia (1.7 kg m^2) the only visible change is a smaller speed loss.

    driftlab's nominal plant has no wheel spin: decelerating wheels push the car a little.
    """
    veh, tire = driftlab_defaults()
    v0, delta, T = 15.0, 8.0 * DEG, 3.0
    dl = run_driftlab(veh, tire, v0, delta, T)
    sd = run_std(cr_params(veh, tire, pacejka=True, wheel_inertia=1.7), v0, delta, T)
    loss_dl, loss_sd = v0 - dl["v"][-1], v0 - sd["v"][-1]
    assert 0.0 < loss_sd < loss_dl
    assert (loss_dl - loss_sd) / loss_dl < 0.03  # wheel spin inertia: 2 x 1.7 / R^2 = 29 kg of 1600
    assert max_abs(dl["omega"], sd["omega"]) < 0.01 * np.max(np.abs(dl["omega"]))


# --------------------------------------------------------------------------- the peer's defects

needs_302 = pytest.mark.skipif(CR_VERSION != "3.0.2", reason=(
    f"defect probes are pinned to commonroad-vehicle-models 3.0.2 (installed: {CR_VERSION}); "
    "re-check the defect list of docs/commonroad-crosscheck.md"))


@needs_302
def test_defect_parameters_mutable_and_unknown_fields_ignored():
    p = parameters_vehicle2()
    x = [0.0, 0.0, 0.02, 15.0, 0.0, 0.1, 0.01]
    f0 = vehicle_dynamics_st(x, [0.0, 0.0], p)
    p.C_Sf = 1.0  # documented ST parameter, no field in 3.0.x: accepted, ignored
    p.mu = 0.1
    assert vehicle_dynamics_st(x, [0.0, 0.0], p) == f0
    p.m = 1.0  # the loader sets the OmegaConf config read-only, to_object() drops that
    assert p.m == 1.0
    assert parameters_vehicle2().m != 1.0  # each call is a fresh object: the workaround
    with pytest.raises(AttributeError):
        _set(parameters_vehicle2(), C_Sf=1.0)


@needs_302
def test_defect_longitudinal_vertical_shift_inside_sine():
    """formula_longitudinal adds S_vx = p_vx1 Fz (a force, N) to the sine's argument (rad)."""
    t = parameters_vehicle2().tire
    t.p_hx1 = 0.0  # isolate the vertical shift
    Fz = 5000.0
    got = tire_mod.formula_longitudinal(0.0, 0.0, Fz, t)
    mf = t.p_vx1 * Fz  # Magic Formula: F_x0(kappa = 0) = S_vx
    inside = t.p_dx1 * Fz * math.sin(t.p_vx1 * Fz)
    assert got == pytest.approx(inside, rel=1e-12)
    assert abs(got - mf) > 100.0  # N


@needs_302
def test_defect_combined_slip_weight_turns_negative():
    """Shipped r_cx1 = 1.2568: G_x_alpha < 0 above ~26 deg slip angle, so Fx reverses sign at large slip."""
    t = parameters_vehicle2().tire
    F0x = 1000.0  # pure-slip longitudinal force, N
    assert tire_mod.formula_longitudinal_comb(0.0, 20 * DEG, F0x, t) > 0.0
    assert tire_mod.formula_longitudinal_comb(0.0, 30 * DEG, F0x, t) < 0.0
    assert tire_mod.formula_longitudinal_comb(0.0, 60 * DEG, F0x, t) < -0.1 * F0x
    _set(t, r_cx1=1.0)  # the workaround of cr_params(pacejka=True)
    assert tire_mod.formula_longitudinal_comb(0.0, 80 * DEG, F0x, t) > 0.0


@needs_302
def test_defect_lateral_shifts_switch_with_the_sign_of_camber():
    """S_Hy, S_Vy are multiplied by sign(gamma): p_hy1 / p_vy1 (camber-free ply-steer, conicity)
    jump on and off as the camber crosses zero (MF: S_Vy = Fz (p_vy1 + p_vy3 gamma) always)."""
    t = parameters_vehicle2().tire
    Fz = 4000.0
    at0 = tire_mod.formula_lateral(0.0, 0.0, Fz, t)[0]
    plus = tire_mod.formula_lateral(0.0, 1e-9, Fz, t)[0]
    minus = tire_mod.formula_lateral(0.0, -1e-9, Fz, t)[0]
    assert at0 == 0.0
    assert plus == pytest.approx(-minus, rel=1e-6)
    assert abs(plus - minus) > 0.03 * Fz  # 170 N (4 % of Fz) for a 2e-9 rad change of camber


@needs_302
def test_defect_st_hard_kinematic_switch_and_steering_rate_cap():
    p = parameters_vehicle2()
    lo = vehicle_dynamics_st([0.0, 0.0, 0.02, 0.099, 0.0, 0.3, 0.1], [0.0, 0.0], p)
    hi = vehicle_dynamics_st([0.0, 0.0, 0.02, 0.101, 0.0, 0.3, 0.1], [0.0, 0.0], p)
    assert lo[5:] == [0.0, 0.0] and abs(hi[5]) > 100.0  # yaw acceleration jumps by > 100 rad/s^2
    assert vehicle_dynamics_st([0.0] * 3 + [15.0] + [0.0] * 3, [10.0, 0.0], p)[2] == p.steering.v_max == 0.4


@needs_302
def test_defect_std_writes_into_its_state_and_init_std_needs_a_list():
    init_std = pytest.importorskip("vehiclemodels.init_std").init_std
    p = parameters_vehicle2()
    x = [0.0, 0.0, 0.0, 15.0, 0.0, 0.0, 0.0, -1.0, 15.0 / p.R_w]
    vehicle_dynamics_std(x, [0.0, 0.0], p)
    assert x[7] == 0.0  # the caller's state was modified
    with pytest.raises(AttributeError):
        init_std(np.zeros(7), p)


# --------------------------------------------------------------------------- optional: double track vs MB

MB_CAMBER_AND_SHIFTS = ("p_hx1", "p_vx1", "p_dx3", "p_hy1", "p_vy1", "p_hy3", "p_vy3", "p_dy3", "r_vy3")


def mb_params():
    """CommonRoad vehicle 2 for MB: its own suspension and tire, minus what a planar model cannot have.

    Zeroed: the longitudinal shifts (p_vx1 sits inside the sine), the lateral shifts that MB
    switches on and off with the sign of the camber (p_hy1, p_vy1) and every camber term
    (the double-track plant has no camber).
    """
    p = parameters_vehicle2()
    _set(p.tire, **{k: 0.0 for k in MB_CAMBER_AND_SHIFTS})
    return p


def dt_for_mb(p):
    """A DoubleTrackPlant with vehicle 2's body and CommonRoad's tire written as MF 5.2 coefficients.

    CommonRoad's simplified MF has K_y = p_ky1 Fz and D_y = p_dy1 Fz (no load degression);
    MF 5.2's K_y = PKY1 Fz0 sin(2 atan(Fz / (PKY2 Fz0))) equals that to 1e-6 with PKY2 = 1000,
    PKY1 = p_ky1 PKY2 / 2. Drag, rolling resistance and actuator lags off; wheel inertia,
    track widths, CG height and the front roll-stiffness share from vehicle 2.
    """
    import driftlab.plants.double_track as dt_mod
    import driftlab.tires.tir as tir_mod
    t = p.tire
    ones = {k: 1.0 for k in ("LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LCY", "LMUY", "LEY", "LKY",
                             "LHY", "LVY", "LXAL", "LYKA", "LVYKA")}
    pky2 = 1000.0
    coeffs = tir_mod.load_mf52().replace(
        **ones,
        PCX1=t.p_cx1, PDX1=t.p_dx1, PDX2=0.0, PEX1=t.p_ex1, PEX2=0.0, PEX3=0.0, PEX4=0.0, PKX1=t.p_kx1,
        PKX2=0.0, PKX3=0.0, PHX1=0.0, PHX2=0.0, PVX1=0.0, PVX2=0.0,
        PCY1=t.p_cy1, PDY1=t.p_dy1, PDY2=0.0, PEY1=t.p_ey1, PEY2=0.0, PEY3=0.0, PKY1=t.p_ky1 * pky2 / 2.0,
        PKY2=pky2, PHY1=0.0, PHY2=0.0, PVY1=0.0, PVY2=0.0,
        RBX1=t.r_bx1, RBX2=t.r_bx2, RCX1=t.r_cx1, REX1=t.r_ex1, REX2=0.0, RHX1=t.r_hx1,
        RBY1=t.r_by1, RBY2=t.r_by2, RBY3=t.r_by3, RCY1=t.r_cy1, REY1=t.r_ey1, REY2=0.0, RHY1=t.r_hy1, RHY2=0.0,
        RVY1=t.r_vy1, RVY2=0.0, RVY4=t.r_vy4, RVY5=t.r_vy5, RVY6=t.r_vy6)
    veh = VehicleParams(m=p.m, Iz=p.I_z, a=p.a, b=p.b, r=p.R_w, mu=1.0, g=G_CR)
    roll_f = 0.5 * p.K_sf * p.T_f ** 2 + p.K_tsf
    roll_r = 0.5 * p.K_sr * p.T_r ** 2 + p.K_tsr
    pp = dt_mod.DoubleTrackParams(h_cg=p.h_cg, track_f=p.T_f, track_r=p.T_r, roll_stiffness_front=roll_f / (roll_f + roll_r),
                     wheel_inertia=p.I_y_w, drag_coefficient_area=0.0, rolling_resistance=0.0,
                     steer_rate_max=1e6, steer_tau=0.0, motor_tau=0.0)
    return dt_mod.DoubleTrackPlant(veh, pp, tir=coeffs), coeffs


def run_plant(plant, v0, delta, T):
    plant.reset(Measurement(0.0, 0.0, 0.0, 0.0, 0.0, v0))
    cmd = ActuatorCommand(delta, 0.0, 0.0, 0.0)
    rows = []
    for k in range(int(round(T / 0.01)) + 1):
        if k:
            plant.advance(cmd, 0.01)
        m = plant.measure()
        rows.append((m.omega, m.beta, m.v))
    a = np.array(rows)
    return {"omega": a[:, 0], "beta": a[:, 1], "v": a[:, 2]}


def run_mb(p, v0, delta, T):
    init_mb = pytest.importorskip("vehiclemodels.init_mb").init_mb
    mb = pytest.importorskip("vehiclemodels.vehicle_dynamics_mb").vehicle_dynamics_mb
    x0 = init_mb([0.0, 0.0, delta, v0, 0.0, 0.0, 0.0], p)
    sol = solve_ivp(lambda t, x: mb(list(x), [0.0, 0.0], p), (0.0, T), x0, method="LSODA",
                    rtol=1e-8, atol=1e-8, t_eval=np.linspace(0.0, T, int(round(T / 0.01)) + 1))
    assert sol.success, sol.message
    vx, vy = sol.y[3], sol.y[10]  # MB: x4 = v_x, x11 = v_y of the sprung mass
    return {"omega": sol.y[5], "beta": np.arctan2(vy, vx), "v": np.hypot(vx, vy)}


def bicycle_steady(p, v, delta, Fzf, Fzr):
    """Linear bicycle about the sprung-mass CG (moment arms a, b) with axle loads Fzf, Fzr."""
    L = p.a + p.b
    Cf, Cr = -p.tire.p_ky1 * Fzf, -p.tire.p_ky1 * Fzr
    K_us = p.m / L * (p.b / Cf - p.a / Cr)
    omega = v * delta / (L + K_us * v * v)
    return omega, omega * (p.b / v - p.m * v * p.a / (L * Cr))


def test_double_track_tire_is_commonroads_pure_lateral_mf():
    import driftlab.tires.mf52 as mf52_mod
    p = mb_params()
    _, coeffs = dt_for_mb(p)
    tire = mf52_mod.MF52(coeffs, mu=1.0)
    for Fz in (1500.0, 3000.0, 4500.0):
        for alpha_deg in (-2.0, -0.5, 0.5, 1.0, 2.0):
            alpha = alpha_deg * DEG
            fy_dt = tire.forces(0.0, alpha, Fz)[1]
            fy_cr = tire_mod.formula_lateral(alpha, 0.0, Fz, p.tire)[0]
            assert fy_dt == pytest.approx(fy_cr, rel=1e-3)  # tan(alpha) vs alpha: < 4e-4 at 2 deg


@pytest.mark.parametrize("v0", [15.0, 20.0])
def test_double_track_against_mb_step_steer(v0):
    """1 deg step steer, 3 s: DoubleTrackPlant vs CommonRoad MB on vehicle 2 (optional).

    The two differ by a known, quantified effect: MB's yaw balance is taken about the sprung
    mass CG (a, b) with the tire forces only, while its axle loads carry the unsprung masses
    at the axles (m_uf = m_ur): this makes MB understeer (K_us = 1.13e-4 s^2/m, 1.0 % less
    yaw rate at 15 m/s, 1.7 % at 20 m/s). Each model is held to its own linear-bicycle
    steady state, and their ratio to the ratio of those.
    """
    p = mb_params()
    plant, _ = dt_for_mb(p)
    delta, T = 1.0 * DEG, 3.0
    dt = run_plant(plant, v0, delta, T)
    mb = run_mb(p, v0, delta, T)
    g, L = G_CR, p.a + p.b
    om_dt_cf, beta_dt_cf = bicycle_steady(p, dt["v"][-1], delta, p.m * g * p.b / L, p.m * g * p.a / L)
    om_mb_cf, beta_mb_cf = bicycle_steady(p, mb["v"][-1], delta, p.m_s * g * p.b / L + p.m_uf * g,
                                          p.m_s * g * p.a / L + p.m_ur * g)
    assert dt["omega"][-1] == pytest.approx(om_dt_cf, rel=5e-3)
    assert mb["omega"][-1] == pytest.approx(om_mb_cf, rel=5e-3)
    assert abs(dt["beta"][-1] - beta_dt_cf) < 0.03 * DEG
    assert abs(mb["beta"][-1] - beta_mb_cf) < 0.03 * DEG
    assert dt["omega"][-1] == pytest.approx(mb["omega"][-1], rel=0.025)
    assert dt["omega"][-1] / mb["omega"][-1] == pytest.approx(om_dt_cf / om_mb_cf, rel=3e-3)
    assert abs(dt["beta"][-1] - mb["beta"][-1]) < 0.05 * DEG
    assert abs(dt["v"][-1] - mb["v"][-1]) < 0.01
