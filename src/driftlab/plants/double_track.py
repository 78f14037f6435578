"""Planar double-track (four-wheel) plant with the combined-slip MF 5.2 tyre.

States: global position X, Y and yaw psi; body-frame velocities v_x, v_y and
yaw rate omega; four wheel spin rates; the actuator states (front and rear
steering angle, four motor torques); optionally the relaxed slips (kappa',
tan alpha') of the four tyres. The equations, slip definitions, load transfer
and the integration scheme are in docs/double-track.md; in short:

- wheel i at body position (x_i, y_i): fl (a, t_f/2), fr (a, -t_f/2),
  rl (-b, t_r/2), rr (-b, -t_r/2); steered by delta_f (front pair) or
  delta_r (rear pair);
- wheel-frame velocity (u_i, w_i) = R(-delta) (v_x - omega y_i, v_y + omega x_i);
  slip ratio kappa = (Omega_i r - u_i) / max(|u_i|, v_eps),
  slip angle alpha = atan(w_i / max(|u_i|, v_eps)) (ISO: alpha > 0 gives F_y < 0);
- quasi-static loads from the body accelerations of the previous step
  (longitudinal m a_x h / L, lateral m a_y h / t split by roll-stiffness share),
  clamped to >= 0;
- fixed step h = plant.dt; per step: one tyre evaluation, then
  wheel spin by a linearly implicit Euler step in the slip velocity (the stiff mode), body by
  explicit Euler with the exact rotation of the body axes, actuators and
  relaxed slips by their exact exponential update (see the docs for the
  justification and the measured convergence).

The integrator, the loads and the per-wheel evaluation are compiled kernels
(:mod:`driftlab.kernels`) on a float64 state vector, with the tire's compiled
:func:`driftlab.tires.mf52.mf52_combined`.
"""

from __future__ import annotations

import dataclasses
import math
import types
from pathlib import Path

import numpy as np

from driftlab.config import VehicleParams
from driftlab.errors import DriftlabInputError
from driftlab.kernels import jit, jit_parallel, prange
from driftlab.plants import PLANTS
from driftlab.plants.base import CheckedPlant
from driftlab.plants.double_track_params import DoubleTrackParams, check_geometry, tire_source_note
from driftlab.road import ROAD_COLUMN
from driftlab.registry import Column
from driftlab.signals import WHEEL_NAMES, ActuatorCommand, AxleForces, Measurement
from driftlab.tires.combined import SectionTire, tir_constants, wheel_forces
from driftlab.tires.mf52 import MF52
from driftlab.tires.tir import Mf52Coefficients, load_mf52

WHEELS = WHEEL_NAMES

# State vector layout (a float64 array).
IX, IY, IPSI, IVX, IVY, IOM = range(6)
IW = 6  # 4 wheel spin rates, rad/s
IDF, IDR = 10, 11  # steering angles, rad
IT = 12  # 4 motor torques, N m
IK = 16  # 4 relaxed slip ratios
IA = 20  # 4 relaxed tan(slip angle)
IAX, IAY = 24, 25  # body accelerations of the last step (for the load transfer)
IOMD = 26  # yaw acceleration of the last step (for the wheel-spin predictor)
NSTATE = 27

(P_M, P_IZ, P_R, P_G, P_L, P_A, P_B, P_MU, P_H, P_TF, P_TR, P_KF, P_IW, P_KD, P_FR, P_RATE, P_TAU_S, P_TMAX, P_TAU_M,
 P_VEPS, P_RELAX) = range(21)
"""Indices of the kernels' parameter vector: mass kg, yaw inertia kg m^2, wheel radius m, g m/s^2, L, a, b m,
road mu, CG height m, track widths m, front roll-stiffness share, wheel inertia kg m^2, 0.5 rho cd A kg/m,
rolling resistance -, steering rate limit rad/s, steering lag s, torque limit N m, motor lag s, slip v_eps m/s,
relaxation on (1) / off (0)."""

WHEEL_VALUES = ("Fz", "kappa", "alpha", "util", "Fx", "Fy", "Fxb", "Fyb")
"""Rows of :func:`_evaluate`: load N, slip ratio, slip angle rad, utilization, wheel-frame and body-frame forces N."""
V_FZ, V_KAPPA, V_ALPHA, V_UTIL, V_FX, V_FY, V_FXB, V_FYB = range(len(WHEEL_VALUES))


def plant_tire_coefficients(plant: DoubleTrackParams) -> Mf52Coefficients:
    """The plant's tire: ``plant.tir_file`` (or the shipped file) with the [plant] scale factors applied."""
    c = load_mf52(plant.tir_file or None)
    return c.replace(LKY=c.LKY * plant.tire_scale_ky, LMUY=c.LMUY * plant.tire_scale_mu_y)


def _check_tire(tire: MF52, coeffs: Mf52Coefficients, loads: tuple[float, ...]) -> None:
    """Evaluate the tire once over its working range, so a bad .tir, or wheel loads it cannot
    take, fail here with one line naming which."""

    def finite_at(fz_values) -> str | None:
        try:
            for Fz in fz_values:
                for kappa in (-0.5, 0.0, 0.1, 0.5):
                    for tan_alpha in (-0.5, 0.0, 0.1, 0.5):
                        if not all(math.isfinite(v) for v in tire.combined(kappa, tan_alpha, Fz)):
                            return "non-finite force"
        except (ArithmeticError, ValueError) as exc:
            return str(exc)
        return None

    err = finite_at((coeffs.FNOMIN,))
    if err:
        raise DriftlabInputError(f"{coeffs.source}: the tire model gives no finite force with these coefficients ({err})")
    err = finite_at((*loads, 2 * max(loads)))
    if err:
        raise DriftlabInputError(f"the static wheel loads from [vehicle] (vehicle.m, vehicle.g, vehicle.a, vehicle.b: "
                                 f"{min(loads):.0f} to {max(loads):.0f} N) are beyond what {coeffs.source} gives a "
                                 f"finite force for ({err}); its nominal load is {coeffs.FNOMIN:g} N")


class DoubleTrackPlant(CheckedPlant):
    """Four-wheel, four-wheel-steer, four-motor planar vehicle (see module doc)."""

    name = "double-track"

    def __init__(self, vehicle: VehicleParams, plant: DoubleTrackParams, tir: Mf52Coefficients | str | Path | None = None,
                 section=None) -> None:
        """``section``: the [tire] section (a TireParams), the wheels' tyre when ``plant.tire = "section"``."""
        self.vehicle = vehicle
        self.plant = plant
        if plant.tire == "section":
            if section is None:
                raise DriftlabInputError("plant.tire = \"section\" needs the [tire] section")
            self.tire = SectionTire(section, vehicle, plant.slip_stiffness_ratio)
            self._tire_k = self.tire.k
        else:
            if tir is None:
                coeffs = plant_tire_coefficients(plant)
            elif isinstance(tir, Mf52Coefficients):
                coeffs = tir
            else:
                coeffs = load_mf52(tir)
            self.tire = MF52(coeffs, mu=vehicle.mu, shifts=plant.tire_shifts)
            _check_tire(self.tire, coeffs, (vehicle.Fz_f / 2, vehicle.Fz_r / 2))
            self._tire_k = tir_constants(self.tire.k)
        self._section = section
        self._tires = {float(vehicle.mu): (self.tire, self._tire_k)}  # a tire per road mu (set_road_mu), formed once
        self.dt = float(plant.dt)
        v, p = vehicle, plant
        L = v.L
        self._geom = (
            (v.a, 0.5 * p.track_f, 0), (v.a, -0.5 * p.track_f, 0),
            (-v.b, 0.5 * p.track_r, 1), (-v.b, -0.5 * p.track_r, 1),
        )
        # Relaxation lengths at the static wheel loads (held constant; documented).
        Fz_static = (v.Fz_f / 2, v.Fz_f / 2, v.Fz_r / 2, v.Fz_r / 2)
        self._sigma = tuple(self.tire.relaxation_lengths(fz) for fz in Fz_static) if isinstance(self.tire, MF52) \
            else ()  # the section's tyre has no relaxation (refused with it)
        self._params = np.array((
            v.m, v.Iz, v.r, v.g, L, v.a, v.b, v.mu, p.h_cg, p.track_f, p.track_r, p.roll_stiffness_front,
            p.wheel_inertia, 0.5 * p.air_density * p.drag_coefficient_area, p.rolling_resistance,
            math.radians(p.steer_rate_max), p.steer_tau, p.torque_max, p.motor_tau, p.slip_v_eps,
            1.0 if p.tire_relaxation else 0.0), dtype=float)
        self._geom_arr = np.array(self._geom, dtype=float)
        self._sig_k = np.array([sg.sigma_kappa for sg in self._sigma] or [1.0] * 4)
        self._sig_a = np.array([sg.sigma_alpha for sg in self._sigma] or [1.0] * 4)
        self.state: list[float] = [0.0] * NSTATE
        """The state vector (layout ``I*``), a list of floats; the kernels work on a float64 copy."""
        self._command = ActuatorCommand(0.0, 0.0, 0.0, 0.0)
        self.t = 0.0
        self._cache: dict | None = None
        self.reset(Measurement(0.0, 0.0, 0.0, 0.0, 0.0, 0.0))

    # ------------------------------------------------------------------ protocol
    def _reset(self, start: Measurement) -> None:
        s = [0.0] * NSTATE
        s[IX], s[IY], s[IPSI] = start.x, start.y, start.psi
        s[IVX] = start.v * math.cos(start.beta)
        s[IVY] = start.v * math.sin(start.beta)
        s[IOM] = start.omega
        veps = self.plant.slip_v_eps
        for i, (xi, yi, _) in enumerate(self._geom):
            u = s[IVX] - s[IOM] * yi  # wheel-frame longitudinal speed at zero steer
            w = s[IVY] + s[IOM] * xi
            s[IW + i] = u / self.vehicle.r  # free rolling: zero slip ratio
            s[IK + i] = 0.0
            s[IA + i] = w / max(abs(u), veps)
        self.state = s
        self._command = ActuatorCommand(0.0, 0.0, 0.0, 0.0)
        self.t = 0.0
        self._cache = None

    def _advance(self, command: ActuatorCommand, duration: float) -> None:
        self._command = command
        n = int(duration / self.dt + 1e-9)
        rest = duration - n * self.dt
        s = np.array(self.state, dtype=float)
        run, K = self._kernel(_run)
        args = (float(command.delta_f), float(command.delta_r), float(command.torque_f), float(command.torque_r),
                self._geom_arr, self._sig_k, self._sig_a, self._params, K)
        if n:
            run(s, n, self.dt, *args)
        if rest > 1e-12:
            run(s, 1, rest, *args)
        self.state = s.tolist()
        self.t += duration
        self._cache = None
        if not np.isfinite(s[:IAY + 1]).all():
            raise FloatingPointError(f"double-track plant state became non-finite at t = {self.t:.3f} s")

    def measure(self) -> Measurement:
        s = self.state
        return Measurement(
            x=s[IX], y=s[IY], psi=s[IPSI], beta=math.atan2(s[IVY], s[IVX]),
            omega=s[IOM], v=math.hypot(s[IVX], s[IVY]),
        )

    def set_road_mu(self, mu: float) -> None:
        """The road's mu under the car from now on (a road whose mu varies, :mod:`driftlab.road`; not in the
        paper): the tyre as ``vehicle.mu`` makes it at that mu (MF 5.2: LMUX, LMUY scaled; the [tire] section's
        tyre: its mu); the relaxation lengths stay those at the start's mu."""
        mu = float(mu)
        if mu not in self._tires:
            if isinstance(self.tire, SectionTire):
                tire = SectionTire(self._section, dataclasses.replace(self.vehicle, mu=mu), self.plant.slip_stiffness_ratio)
                self._tires[mu] = (tire, tire.k)
            else:
                tire = MF52(self.tire.c, mu=mu, shifts=self.plant.tire_shifts)
                self._tires[mu] = (tire, tir_constants(tire.k))
        self.tire, self._tire_k = self._tires[mu]
        self._params[P_MU] = mu
        self._cache = None

    def axle_forces(self) -> AxleForces:
        w = self.wheel_values()
        FXf, FYf = w["Fxb"][0] + w["Fxb"][1], w["Fyb"][0] + w["Fyb"][1]
        FXr, FYr = w["Fxb"][2] + w["Fxb"][3], w["Fyb"][2] + w["Fyb"][3]
        mu = float(self._params[P_MU])
        Fzf, Fzr = w["Fz"][0] + w["Fz"][1], w["Fz"][2] + w["Fz"][3]
        util_f = math.hypot(FXf, FYf) / (mu * Fzf) if Fzf > 0 else 0.0
        util_r = math.hypot(FXr, FYr) / (mu * Fzr) if Fzr > 0 else 0.0
        return AxleForces(FXf=FXf, FXr=FXr, FYf=FYf, FYr=FYr, util_f=util_f, util_r=util_r)

    def axle_loads(self) -> tuple[float, float]:
        """Current (front, rear) axle loads, N."""
        fz = self.wheel_values()["Fz"]
        return fz[0] + fz[1], fz[2] + fz[3]

    def extra_columns(self) -> dict[str, float]:
        w = self.wheel_values()
        out: dict[str, float] = {}
        for key, name in (("kappa", "kappa"), ("alpha", "alpha"), ("util", "util"), ("Fz", "Fz"), ("Fx", "Fx"), ("Fy", "Fy")):
            for i, wn in enumerate(WHEELS):
                out[f"{name}_{wn}"] = w[key][i]
        # slip velocities and frictional power of each tire (docs/drivetrains.md: the tire-wear proxy)
        for i, (wn, (vsx, vsy)) in enumerate(zip(WHEELS, self.slip_velocities())):
            out[f"vsx_{wn}"], out[f"vsy_{wn}"] = vsx, vsy
            out[f"pfric_{wn}"] = frictional_power(w["Fx"][i], w["Fy"][i], vsx, vsy)
        return out

    def slip_velocities(self) -> list[tuple[float, float]]:
        """Per wheel, the contact patch's sliding velocity over the road in the wheel frame (u - Omega r, w), m/s."""
        s, r = self.state, self.vehicle.r
        out = []
        for i, (xi, yi, axle) in enumerate(self._geom):
            d = s[IDF] if axle == 0 else s[IDR]
            ub, wb = s[IVX] - s[IOM] * yi, s[IVY] + s[IOM] * xi  # the wheel centre's body-frame velocity
            u = math.cos(d) * ub + math.sin(d) * wb
            w = -math.sin(d) * ub + math.cos(d) * wb
            out.append((u - s[IW + i] * r, w))
        return out

    # ------------------------------------------------------------------ helpers
    def wheel_values(self) -> dict[str, list[float]]:
        """Per-wheel loads, slips and forces at the current state and last command."""
        if self._cache is None:
            evaluate, K = self._kernel(_evaluate)
            vals = evaluate(np.array(self.state, dtype=float), self._geom_arr, self._params, K)
            self._cache = {name: vals[i].tolist() for i, name in enumerate(WHEEL_VALUES)}
        return self._cache

    def _kernel(self, kernel):
        """(function, tire constants) to run ``kernel`` with this plant's tire: the compiled kernel for the MF 5.2
        tire and the section's; for another tire object (tests' idealized tires: ``combined(kappa, tan_alpha, Fz)``)
        the same kernels' Python code, uncompiled, with that tire in place of :func:`wheel_forces`."""
        if isinstance(self.tire, (MF52, SectionTire)):
            return kernel, self._tire_k
        tire = self.tire
        scope = {**_run.py_func.__globals__,
                 "wheel_forces": lambda kappa, tan_alpha, Fz, K, rear: tire.combined(kappa, tan_alpha, Fz)}
        for name in _KERNEL_CHAIN:  # the kernels call each other by name: each runs uncompiled in this scope
            code = scope[name].py_func
            scope[name] = types.FunctionType(code.__code__, scope, code.__name__, code.__defaults__, code.__closure__)
        return scope[kernel.__name__], None

    def wheel_tire(self, kappa: float, tan_alpha: float, Fz: float, rear: bool) -> tuple[float, ...]:
        """(F_x, F_y, dF_x/dkappa), N, of a wheel of the front or ``rear`` axle (wheel frame)."""
        if isinstance(self.tire, SectionTire):
            return self.tire.combined(kappa, tan_alpha, Fz, rear)
        return self.tire.combined(kappa, tan_alpha, Fz)[:3]

    @property
    def model_params(self) -> np.ndarray:
        """The plant's parameters as the kernels take them (indices ``P_*`` of this module); read only."""
        return self._params

    @property
    def wheel_geometry(self) -> tuple[tuple[float, float, int], ...]:
        """Per wheel (fl, fr, rl, rr): body position x, y (m) and axle (0 front, 1 rear)."""
        return self._geom

    # ------------------------------------------------------------------ batches (driftlab.plants.batch)
    def batch_row(self) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """This car as one row of a batch: (state, (geometry, relaxation lengths, parameters, tire constants))."""
        if not isinstance(self.tire, (MF52, SectionTire)):
            raise DriftlabInputError("a batch of double-track plants needs a compiled tire (the .tir file's or the section's)")
        return np.array(self.state, dtype=float), (self._geom_arr, self._sig_k, self._sig_a, self._params, self._tire_k)

    def advance_batch(self, states: np.ndarray, params: tuple[np.ndarray, ...], commands: np.ndarray,
                      active: np.ndarray, duration: float) -> np.ndarray:
        """:meth:`advance` of every active row of ``states`` (rows of :meth:`batch_row`, stacked; this plant's ``dt``)
        with ``commands`` (delta_f, delta_r rad, torque_f, torque_r N m per row), in place; returns which rows left
        the reals (where :meth:`advance` raises)."""
        n = int(duration / self.dt + 1e-9)
        bad = np.zeros(len(states), dtype=bool)
        run_batch(states, commands, active, n, self.dt, duration - n * self.dt, *params, bad)
        return bad

    @staticmethod
    def measure_batch(states: np.ndarray) -> np.ndarray:
        """:meth:`measure` of every row of ``states``: (x, y, psi, beta, omega, v) per row."""
        out = np.empty((len(states), 6))
        _measure_rows(states, out)
        # CPython's math.hypot is not libm's (numba's differs in the last bit now and then): v as measure() has it
        out[:, 5] = [math.hypot(vx, vy) for vx, vy in states[:, IVX:IVY + 1].tolist()]
        return out

    def static_loads(self) -> list[float]:
        """The four wheel loads at zero acceleration, N."""
        return list(_loads(0.0, 0.0, self._params))


def frictional_power(Fx: float, Fy: float, vsx: float, vsy: float) -> float:
    """|F_x v_sx + F_y v_sy|, W: the power the road's force on a tire dissipates in the sliding contact."""
    return abs(Fx * vsx + Fy * vsy)


@jit
def _loads(ax: float, ay: float, P: np.ndarray) -> tuple[float, float, float, float]:
    """Quasi-static wheel loads (fl, fr, rl, rr), N, at body accelerations ``ax``, ``ay`` (m/s^2), clamped to >= 0.

    The only copy of the load formulas: the integrator, :meth:`DoubleTrackPlant.wheel_values`
    and :meth:`DoubleTrackPlant.static_loads` all call it.
    """
    m, g, L, a, b, h = P[P_M], P[P_G], P[P_L], P[P_A], P[P_B], P[P_H]
    Fzf = m * (g * b - ax * h) / L
    Fzr = m * (g * a + ax * h) / L
    dF = P[P_KF] * m * ay * h / P[P_TF]
    dR = (1.0 - P[P_KF]) * m * ay * h / P[P_TR]
    f0, f1, f2, f3 = 0.5 * Fzf - dF, 0.5 * Fzf + dF, 0.5 * Fzr - dR, 0.5 * Fzr + dR
    return max(f0, 0.0), max(f1, 0.0), max(f2, 0.0), max(f3, 0.0)


@jit
def _evaluate(s: np.ndarray, geom: np.ndarray, P: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Loads, slips and forces of each wheel at state ``s`` (no integration): rows ``WHEEL_VALUES``, one column a wheel."""
    veps, r, mu, relax = P[P_VEPS], P[P_R], P[P_MU], P[P_RELAX] != 0.0
    Fz = _loads(s[IAX], s[IAY], P)
    out = np.empty((len(WHEEL_VALUES), 4))
    vx, vy, om = s[IVX], s[IVY], s[IOM]
    for i in range(4):
        xi, yi = geom[i, 0], geom[i, 1]
        d = s[IDF] if geom[i, 2] == 0.0 else s[IDR]
        cd, sd = math.cos(d), math.sin(d)
        ub, wb = vx - om * yi, vy + om * xi
        u = cd * ub + sd * wb
        w = -sd * ub + cd * wb
        den = max(abs(u), veps)
        if relax:
            kap, ta = s[IK + i], s[IA + i]
        else:
            kap, ta = (s[IW + i] * r - u) / den, w / den
        f = wheel_forces(kap, ta, Fz[i], K, geom[i, 2] != 0.0)
        fx, fy = f[0], f[1]
        out[V_FZ, i] = Fz[i]
        out[V_KAPPA, i] = kap
        out[V_ALPHA, i] = math.atan(ta)
        out[V_UTIL, i] = math.hypot(fx, fy) / (mu * Fz[i]) if Fz[i] > 0 else 0.0
        out[V_FX, i] = fx
        out[V_FY, i] = fy
        out[V_FXB, i] = cd * fx - sd * fy
        out[V_FYB, i] = sd * fx + cd * fy
    return out


@jit
def _wheels_step(W: np.ndarray, TQ: np.ndarray, KR: np.ndarray, AR: np.ndarray, vx: float, vy: float, om: float,
                 df: float, dr: float, axp: float, ayp: float, omd: float, h: float, geom: np.ndarray,
                 sig_k: np.ndarray, sig_a: np.ndarray, P: np.ndarray, K: np.ndarray) -> tuple[float, float, float]:
    """One step of the four wheels at body state (vx, vy m/s, om rad/s), steering df, dr (rad) and the previous
    step's accelerations (axp, ayp m/s^2, omd rad/s^2): tire forces at the current slips, then the wheel spin
    ``W`` (rad/s) and relaxed slips ``KR``, ``AR`` updated in place. Returns the body-frame force sum (N) and yaw
    moment (N m) of the tire forces."""
    exp, sqrt = math.exp, math.sqrt
    r, Iw, fr, veps, relax = P[P_R], P[P_IW], P[P_FR], P[P_VEPS], P[P_RELAX] != 0.0
    x1, y1 = geom[0, 0], geom[0, 1]
    x3, y3 = geom[2, 0], geom[2, 1]
    r_Iw = r / Iw
    rr_w = 0.1  # m/s: width of the smooth sign of the rolling-resistance torque
    Fz = _loads(axp, ayp, P)  # quasi-static, from the previous step's accelerations
    cf, sf = math.cos(df), math.sin(df)
    cr, sr = math.cos(dr), math.sin(dr)
    sFx = sFy = Mz = 0.0
    for i in range(4):
        fz = Fz[i]
        if i < 2:
            xi = x1
            yi = y1 if i == 0 else -y1
            cd, sd = cf, sf
        else:
            xi = x3
            yi = y3 if i == 2 else -y3
            cd, sd = cr, sr
        ub = vx - om * yi
        wb = vy + om * xi
        u = cd * ub + sd * wb
        w = cd * wb - sd * ub
        den = u if u > veps else (-u if -u > veps else veps)
        wi = W[i]
        slipv = wi * r - u
        if relax:
            # sigma dk'/dt = (Omega r - u) - |u| k', exact over the step
            e = exp(-den * h / sig_k[i])
            KR[i] = slipv / den + (KR[i] - slipv / den) * e
            e = exp(-den * h / sig_a[i])
            AR[i] = w / den + (AR[i] - w / den) * e
            out = wheel_forces(KR[i], AR[i], fz, K, i >= 2)
            fx, fy, dfx = out[0], out[1], 0.0  # the relaxed slip, not Omega, carries the stiffness: explicit step
        else:
            out = wheel_forces(slipv / den, w / den, fz, K, i >= 2)
            fx, fy, dfx = out[0], out[1], out[2]
        # wheel spin: Iw dOmega/dt = T - r Fx - Mrr, linearly implicit Euler in the
        # slip velocity s = Omega r - u (the stiff variable), with du/dt predicted
        # from the previous step's body accelerations (no lag error in steady ramps)
        vr = wi * r
        Mrr = fr * fz * r * vr / sqrt(vr * vr + rr_w * rr_w)
        acc = (TQ[i] - r * fx - Mrr) / Iw
        if dfx > 0.0:
            udot = cd * (axp + om * vy - omd * yi) + sd * (ayp - om * vx + omd * xi)
            snew = slipv + h * (r * acc - udot) / (1.0 + h * r_Iw * dfx * r / den)
            W[i] = (snew + u + h * udot) / r
        else:
            W[i] = wi + h * acc
        # body-frame force of this wheel
        fxb = cd * fx - sd * fy
        fyb = sd * fx + cd * fy
        sFx += fxb
        sFy += fyb
        Mz += xi * fyb - yi * fxb
    return sFx, sFy, Mz


@jit
def _body_step(X: float, Y: float, psi: float, vx: float, vy: float, om: float, sFx: float, sFy: float, Mz: float,
               h: float, P: np.ndarray) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The body over one step under tire forces (sFx, sFy N, Mz N m) and drag: explicit Euler on the inertial
    accelerations, exact rotation of the body axes. Returns (X, Y, psi, vx, vy, om) after, then the step's
    accelerations (ax, ay m/s^2, omega_dot rad/s^2) for the next step's load transfer."""
    inv_m, inv_Iz, kd = 1.0 / P[P_M], 1.0 / P[P_IZ], P[P_KD]
    v = math.sqrt(vx * vx + vy * vy)
    axp = (sFx - kd * v * vx) * inv_m
    ayp = (sFy - kd * v * vy) * inv_m
    vx1 = vx + h * axp
    vy1 = vy + h * ayp
    dpsi = om * h
    c, sn = math.cos(dpsi), math.sin(dpsi)
    vx = c * vx1 + sn * vy1
    vy = c * vy1 - sn * vx1
    omd = Mz * inv_Iz
    om += h * omd
    psi += h * om
    cp, sp = math.cos(psi), math.sin(psi)
    X += h * (cp * vx - sp * vy)
    Y += h * (sp * vx + cp * vy)
    return X, Y, psi, vx, vy, om, axp, ayp, omd


@jit
def _run(s: np.ndarray, n: int, h: float, delta_f: float, delta_r: float, torque_f: float, torque_r: float,
         geom: np.ndarray, sig_k: np.ndarray, sig_a: np.ndarray, P: np.ndarray, K: np.ndarray) -> None:
    """Integrate ``n`` steps of ``h`` seconds in place with the command (rad, N m per axle) held.

    ``geom``: (x_i, y_i, axle) per wheel, m; ``sig_k``, ``sig_a``: relaxation lengths per wheel, m;
    ``P``: the ``P_*`` parameters; ``K``: the tire's constants (:mod:`driftlab.tires.combined`).
    """
    exp = math.exp
    # Actuator targets and their exact per-step update factors.
    Tmax = P[P_TMAX]
    tq = (
        max(-Tmax, min(Tmax, 0.5 * torque_f)), max(-Tmax, min(Tmax, 0.5 * torque_f)),
        max(-Tmax, min(Tmax, 0.5 * torque_r)), max(-Tmax, min(Tmax, 0.5 * torque_r)),
    )
    gs = 1.0 - exp(-h / P[P_TAU_S]) if P[P_TAU_S] > 0 else 1.0
    gm = 1.0 - exp(-h / P[P_TAU_M]) if P[P_TAU_M] > 0 else 1.0
    dmax = P[P_RATE] * h
    dcf, dcr = delta_f, delta_r
    X, Y, psi, vx, vy, om = s[IX], s[IY], s[IPSI], s[IVX], s[IVY], s[IOM]
    W = s[IW:IW + 4].copy()
    TQ = s[IT:IT + 4].copy()
    KR = s[IK:IK + 4].copy()
    AR = s[IA:IA + 4].copy()
    df, dr = s[IDF], s[IDR]
    axp, ayp, omd = s[IAX], s[IAY], s[IOMD]
    for _ in range(n):
        sFx, sFy, Mz = _wheels_step(W, TQ, KR, AR, vx, vy, om, df, dr, axp, ayp, omd, h, geom, sig_k, sig_a, P, K)
        X, Y, psi, vx, vy, om, axp, ayp, omd = _body_step(X, Y, psi, vx, vy, om, sFx, sFy, Mz, h, P)
        # --- actuators: exact first-order lag, then the steering rate limit
        dd = (dcf - df) * gs
        df += dmax if dd > dmax else (-dmax if dd < -dmax else dd)
        dd = (dcr - dr) * gs
        dr += dmax if dd > dmax else (-dmax if dd < -dmax else dd)
        TQ[0] += (tq[0] - TQ[0]) * gm
        TQ[1] += (tq[1] - TQ[1]) * gm
        TQ[2] += (tq[2] - TQ[2]) * gm
        TQ[3] += (tq[3] - TQ[3]) * gm
    s[IX], s[IY], s[IPSI], s[IVX], s[IVY], s[IOM] = X, Y, psi, vx, vy, om
    s[IW:IW + 4] = W
    s[IT:IT + 4] = TQ
    s[IK:IK + 4] = KR
    s[IA:IA + 4] = AR
    s[IDF], s[IDR] = df, dr
    s[IAX], s[IAY], s[IOMD] = axp, ayp, omd


@jit_parallel
def run_batch(S: np.ndarray, U: np.ndarray, active: np.ndarray, n: int, h: float, rest: float, geom: np.ndarray,
              sig_k: np.ndarray, sig_a: np.ndarray, P: np.ndarray, K: np.ndarray, bad: np.ndarray) -> None:
    """:meth:`DoubleTrackPlant.advance` for many cars at once: car c (row c of every array; ``U``: delta_f, delta_r
    rad, torque_f, torque_r N m) advances ``n`` steps of ``h`` s, then one of ``rest`` s, if ``active[c]``, by
    :func:`_run` itself; ``bad[c]``: its state left the reals (the single plant raises there)."""
    for c in prange(S.shape[0]):
        if not active[c]:
            continue
        s = S[c]
        if n:
            _run(s, n, h, U[c, 0], U[c, 1], U[c, 2], U[c, 3], geom[c], sig_k[c], sig_a[c], P[c], K[c])
        if rest > 1e-12:
            _run(s, 1, rest, U[c, 0], U[c, 1], U[c, 2], U[c, 3], geom[c], sig_k[c], sig_a[c], P[c], K[c])
        ok = True
        for j in range(IAY + 1):
            ok = ok and math.isfinite(s[j])
        bad[c] = not ok


@jit
def _measure_rows(S: np.ndarray, out: np.ndarray) -> None:
    """(x, y, psi, beta = atan2(v_y, v_x), omega) of each row of ``S`` into ``out[:, :5]``, as :meth:`DoubleTrackPlant.measure`."""
    for c in range(S.shape[0]):
        out[c, 0], out[c, 1], out[c, 2] = S[c, IX], S[c, IY], S[c, IPSI]
        out[c, 3] = math.atan2(S[c, IVY], S[c, IVX])
        out[c, 4] = S[c, IOM]


_KERNEL_CHAIN = ("_loads", "_evaluate", "_wheels_step", "_body_step", "_run")
"""The kernels :meth:`DoubleTrackPlant._kernel` runs uncompiled with another tire."""


WHEEL_COLUMNS = (
    Column("kappa_{w}", "-", "longitudinal slip ratio of the wheel (not the path curvature kappa_r)"),
    Column("alpha_{w}", "rad", "slip angle of the wheel"),
    Column("util_{w}", "-", "tire utilization of the wheel, |F| / (mu Fz)"),
    Column("Fz_{w}", "N", "normal load of the wheel (load transfer included)"),
    Column("Fx_{w}", "N", "longitudinal tire force in the wheel frame"),
    Column("Fy_{w}", "N", "lateral tire force in the wheel frame"),
    Column("vsx_{w}", "m/s", "sliding velocity of the contact patch along the wheel"),
    Column("vsy_{w}", "m/s", "sliding velocity of the contact patch across the wheel"),
    Column("pfric_{w}", "W", "frictional power |Fx vsx + Fy vsy| (the tire-wear proxy, docs/drivetrains.md)"),
)
"""The plant's extra columns, one per wheel ({w}: fl, fr, rl, rr)."""


# [tire]: the wheels' tyre with plant.tire = "section"
@PLANTS.register("double-track", DoubleTrackParams, columns=(*WHEEL_COLUMNS, ROAD_COLUMN), sections=("vehicle", "tire"),
                 capabilities=("wheels",), check=check_geometry, notes=tire_source_note,
                 doc="four wheels, each steered and driven, MF 5.2 combined-slip tire from a .tir file, load transfer, actuator lags")
def build_double_track(cfg, params: DoubleTrackParams) -> DoubleTrackPlant:
    """The double-track plant of the true vehicle ``cfg.vehicle`` (its tire the .tir file, or [tire] with
    ``plant.tire = "section"``)."""
    return DoubleTrackPlant(cfg.vehicle, params, section=cfg.tire)
