"""Identification of the belief from a log: mu and the tyre's constants per axle (eq. 2's B, C for the ``mf``
kind; C_alpha for ``fiala``), and the yaw inertia I_z where the log carries it (issue 23 item 2). Not in the
paper; docs/identification.md.

The model is the online estimate's (:mod:`driftlab.friction`): eq. 1 with the belief's axle forces at eq.
3's slip under the applied steering and torques, h(theta) (I.2), with theta = (mu, the tyre's constants[,
I_z]) all free; nonlinear least squares over the whole log, each equation scaled by its force scale (m g,
the moment's (a + b)/2 m g), of one of two residuals (:data:`METHODS`): ``rates``, the online estimate's
measurement y = (m v (beta' + omega), I_z omega', m v') (I.1) of each step's differences at its middle
against h there (exact to O(T^2)); or ``prediction``, each step's one-step prediction error (I.20): the
logged state (beta, omega, v) at t_k carried to t_k+1 by eq. 1 under the command held (RK4, ``SUBSTEPS``),
minus the logged state at t_k+1, in force units, exact for a log of eq. 1 whatever its step. I_z divides
only the moment in omega' (I.21): it is seen where the log has yaw accelerations (steps, reversals), not in
a steady drift. Uncertainty: the Newey-West covariance of the estimate (eq. I.43, :mod:`driftlab.covariance`):
a closed-loop log's residuals are serially correlated, and s^2 (J' J)^-1, which assumes them white, was too
small by up to 15 times against the truth (docs/identification.md); for ``rates``, with the bias of its O(T^2)
differences in quadrature (eq. I.48-I.51, :mod:`driftlab.identify_bias`), a systematic error no covariance of
the residuals sees.

What a log cannot give: below its peak a tyre shows only its slope (eq. 2: mu C B Fz; Fiala: C_alpha) and,
for eq. 2, its curvature, so mu (and eq. 2's C) of an axle whose slip never passes its peak is not
identifiable (refused, naming the axle); an I_z whose standard error exceeds 5 % of it is refused, saying
whether the log lacks yaw accelerations or the axle model's yaw moment misfits it; torques in another unit
than N m are refused by name (:mod:`driftlab.identify_checks`); the rest of the body (m, a, b, r) is known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from driftlab.covariance import hac_covariance, iid_covariance, standard_errors
from driftlab.errors import DriftlabInputError
from driftlab.identify_checks import check_inertia, check_torque_units, motion_forces
from driftlab.friction import F_IZ, F_M, F_P1F, F_P1R, F_P2F, F_P2R, generalized_forces
from driftlab.kernels import jit
from driftlab.log_checks import LINE, checked, completed, read_csv, within_segments
from driftlab.models.bicycle import axle_velocity_angles
from driftlab.tires.axle import TIRE_KIND_CODES, peak_slip

LOG_COLUMNS = ("t", "beta", "omega", "v", "delta_f", "delta_r", "torque_f", "torque_r")
"""What a log must have (SI units, rad): time, sideslip, yaw rate, speed, steering angles, axle drive torques
(row k: the state at t_k and the command held over [t_k, t_k+1], as a run's timeseries.csv)."""
TYRE_CONSTANTS = {"mf": (("B_f", F_P1F, "1/rad"), ("C_f", F_P2F, "-"), ("B_r", F_P1R, "1/rad"), ("C_r", F_P2R, "-")),
                  "fiala": (("C_alpha_f", F_P1F, "N/rad"), ("C_alpha_r", F_P1R, "N/rad"))}
"""Each tyre kind's identified constants: (name in [tire], its slot in the belief vector, unit)."""


def parameter_names(kind: str = "mf", fit_Iz: bool = False) -> tuple[str, ...]:
    """The identified parameters, in order: mu, the kind's constants, then Iz if fitted."""
    return ("mu", *(c[0] for c in TYRE_CONSTANTS[kind])) + (("Iz",) if fit_Iz else ())


NAMES = parameter_names()
"""The default fit's parameters (eq. 2, I_z known)."""


@dataclass(frozen=True)
class TyreFit:
    """The identified belief and its standard errors (Newey-West, eq. I.43: the log's residuals are serially
    correlated)."""

    values: dict[str, float]
    sd: dict[str, float]
    samples: int
    rms_residual: float
    """RMS of the scaled residuals (share of m g)."""
    kind: str = "mf"
    """The tyre kind fitted."""
    units: dict[str, str] | None = None
    """Each value's unit."""
    method: str = "rates"
    """The residuals minimised (:data:`METHODS`)."""
    sd_iid: dict[str, float] | None = None
    """The standard errors white residuals would have, s^2 (J'J)^-1 (eq. I.40): too small on a closed-loop log."""
    lags: int = 0
    """The Newey-West bandwidth of ``sd`` (eq. I.44), steps."""
    bias: dict[str, float] | None = None
    """Method ``rates``: each value's differencing bias, signed (eq. I.48-I.50: the value less the one exact
    derivatives would give, to first order); None for ``prediction`` (exact for a log of eq. 1)."""

    def uncertainty(self, name: str) -> float:
        """What is printed after +-: the standard error ``sd`` and the differencing bias in quadrature (I.51)."""
        return math.hypot(self.sd[name], self.bias[name]) if self.bias else self.sd[name]


SUBSTEPS = 10
"""RK4 substeps of the one-step prediction over a log's step: h = T / 10, the nominal plant's default 5 ms at
the paper's T = 50 ms."""


@jit
def _rates(x: np.ndarray, u: np.ndarray, mu: float, Q: np.ndarray) -> np.ndarray:
    """(beta', omega', v') of eq. 1 under the belief Q at mu: h of (I.2) over (m v, I_z, m), the rates (I.1)."""
    h = generalized_forces(x[0], x[1], x[2], u[0], u[1], u[2], u[3], mu, mu, Q)
    return np.array((h[0] / (Q[F_M] * x[2]) - x[1], h[1] / Q[F_IZ], h[2] / Q[F_M]))


@jit
def _belief(theta: np.ndarray, slots: np.ndarray, fit_Iz: bool, P: np.ndarray) -> np.ndarray:
    """The belief vector P with theta[1 + i] at P[slots[i]] and, when ``fit_Iz``, theta's last entry as I_z."""
    Q = P.copy()
    for i in range(slots.shape[0]):
        Q[slots[i]] = theta[1 + i]
    if fit_Iz:
        Q[F_IZ] = theta[theta.shape[0] - 1]
    return Q


@jit
def step_measurement(x0: np.ndarray, x1: np.ndarray, dt: float, m: float, Iz: float):
    """The rates' filter over one step (I.1): the mean state (beta, omega, v) of its ends and the measurement
    y = (m v (beta' + omega), I_z omega', m v') of its differences there; each off the step's middle by O(T^2)
    (eq. I.48)."""
    b, w, v = 0.5 * (x0[0] + x1[0]), 0.5 * (x0[1] + x1[1]), 0.5 * (x0[2] + x1[2])
    return (b, w, v), (m * v * ((x1[0] - x0[0]) / dt + w), Iz * (x1[1] - x0[1]) / dt, m * (x1[2] - x0[2]) / dt)


@jit
def _rate_residuals(theta: np.ndarray, slots: np.ndarray, fit_Iz: bool, x0: np.ndarray, x1: np.ndarray,
                    dt: np.ndarray, cmd: np.ndarray, P: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Method ``rates``: (y - h(theta)) of (I.1)-(I.2) at the middle of each step over ``1 / weight``'s force
    scale (the body's m, I_z as given over s), flattened (3 a step)."""
    Q = _belief(theta, slots, fit_Iz, P)
    n = x0.shape[0]
    out = np.empty(3 * n)
    for k in range(n):
        (b, w, v), y = step_measurement(x0[k], x1[k], dt[k], Q[F_M], Q[F_IZ])
        h = generalized_forces(b, w, v, cmd[k, 0], cmd[k, 1], cmd[k, 2], cmd[k, 3], theta[0], theta[0], Q)
        for i in range(3):
            out[3 * k + i] = (y[i] - h[i]) * weight[i] / (P[F_M] if i != 1 else P[F_IZ])
    return out


@jit
def _model_steps(theta: np.ndarray, slots: np.ndarray, fit_Iz: bool, x0: np.ndarray, dt: np.ndarray,
                 cmd: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Phi_theta of (I.20): each step's start state carried over its dt by eq. 1 under its command held and
    theta (classic RK4, SUBSTEPS), (n, 3)."""
    Q = _belief(theta, slots, fit_Iz, P)
    mu = theta[0]
    n = x0.shape[0]
    out = np.empty((n, 3))
    for k in range(n):
        h = dt[k] / SUBSTEPS
        u = cmd[k]
        x = x0[k].copy()
        for _ in range(SUBSTEPS):
            k1 = _rates(x, u, mu, Q)
            k2 = _rates(x + 0.5 * h * k1, u, mu, Q)
            k3 = _rates(x + 0.5 * h * k2, u, mu, Q)
            k4 = _rates(x + h * k3, u, mu, Q)
            x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[k] = x
    return out


@jit
def _prediction_residuals(theta: np.ndarray, slots: np.ndarray, fit_Iz: bool, x0: np.ndarray, x1: np.ndarray,
                          dt: np.ndarray, cmd: np.ndarray, P: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Method ``prediction``: the one-step prediction errors (I.20): each step's start state carried over its dt
    by eq. 1 (:func:`_model_steps`) under its command and theta, minus the logged end state, times ``weight`` / dt
    (a force scale), flattened (3 a step)."""
    x = _model_steps(theta, slots, fit_Iz, x0, dt, cmd, P)
    n = x0.shape[0]
    out = np.empty(3 * n)
    for k in range(n):
        vm = 0.5 * (x0[k, 2] + x1[k, 2])
        for i in range(3):
            out[3 * k + i] = (x[k, i] - x1[k, i]) * weight[i] * (vm if i == 0 else 1.0) / dt[k]
    return out


def log_samples(log: dict[str, np.ndarray], v_min: float = 3.0):
    """The log's steps at or above ``v_min`` m/s (mean speed): start states (n, 3) of (beta, omega, v), end
    states (n, 3), durations (n,) s, commands held (n, 4) of (delta_f, delta_r, torque_f, torque_r)."""
    missing = [c for c in LOG_COLUMNS if c not in log]
    if missing:
        raise DriftlabInputError(f"the log has no column {missing[0]!r}; a log needs {', '.join(LOG_COLUMNS)}")
    t = np.asarray(log["t"], dtype=float)
    x = np.column_stack([np.asarray(log[c], dtype=float) for c in ("beta", "omega", "v")])
    cmd = np.column_stack([np.asarray(log[c], dtype=float)[:-1] for c in ("delta_f", "delta_r", "torque_f", "torque_r")])
    dt = np.diff(t)
    keep = (0.5 * (x[1:, 2] + x[:-1, 2]) >= v_min) & np.all(np.isfinite(x[1:]) & np.isfinite(x[:-1]), axis=1) \
        & np.all(np.isfinite(cmd), axis=1) & within_segments(dt)
    return x[:-1][keep], x[1:][keep], dt[keep], cmd[keep]


def belief_vector(vehicle, tire) -> np.ndarray:
    """The belief vector of :mod:`driftlab.friction`'s kernels for a body ``vehicle`` and a ``tire``."""
    return np.array((vehicle.m, vehicle.Iz, vehicle.a, vehicle.b, vehicle.Fz_f, vehicle.Fz_r, *tire.axle_tire(False),
                     *tire.axle_tire(True), vehicle.r), dtype=float)


METHODS = {"rates": _rate_residuals, "prediction": _prediction_residuals}
"""The residuals ``fit_tyre`` can minimise (docs/identification.md): the online estimate's measurement (I.1)
against (I.2) at the middle of each step (the default: one measurement model offline and online), or the
one-step prediction error (I.20), exact for a log of eq. 1 whatever its step."""


RESIDUAL_MAX = 0.1
"""A fit whose RMS scaled residual is above this share of m g is refused: the model does not explain the log
(wrong units, a wrong body, another car); the double-track plant's log, MF 5.2 per wheel fitted as eq. 2 per
axle, leaves a few per cent (docs/identification.md)."""
V_MIN, L_PAPER = 3.0, 2.91
"""Steps below V_MIN m/s (mean speed) are left out for the paper's wheelbase L_PAPER m; for another car the
speed scales as sqrt(L) (Froude: the same share of the drift speed sqrt(mu g R) on a geometrically scaled
path), 0.74 m/s for the 0.35 m of a 1/10-scale car."""


def fit_tyre(log: dict[str, np.ndarray], vehicle, start=None, kind: str = "mf", fit_Iz: bool = False,
             method: str = "rates", tire=None) -> TyreFit:
    """mu, the constants of tyre ``kind`` per axle (:data:`TYRE_CONSTANTS`) and, if ``fit_Iz``, I_z fitted to
    ``log`` (columns LOG_COLUMNS) for the body ``vehicle`` (a VehicleParams: m, Iz, a, b, r, static loads,
    drivetrain: the log's commands on actuators the car lacks count as zero), from ``start`` (a sequence in
    :func:`parameter_names` order; default mu 1, the constants of ``tire`` (a TireParams, the belief's) where
    it is of ``kind``, else [tire]'s defaults, and the body's I_z). ``method``: a key of :data:`METHODS`.
    Refuses, in one line, a log in which an axle's slip never passes its fitted peak, one that does not carry
    I_z, and a fit the model does not explain (:data:`RESIDUAL_MAX`, or a parameter on its bound)."""
    from scipy.optimize import least_squares

    from driftlab.config import TireParams

    if kind not in TYRE_CONSTANTS:
        raise DriftlabInputError(f"tyre kind {kind!r} cannot be identified; known: {', '.join(TYRE_CONSTANTS)}")
    if method not in METHODS:
        raise DriftlabInputError(f"identification method {method!r} is unknown; known: {', '.join(METHODS)}")
    consts = TYRE_CONSTANTS[kind]
    names = parameter_names(kind, fit_Iz)
    default = tire if tire is not None and tire.kind == kind else TireParams(kind=kind)
    x0 = np.array(start if start is not None else
                  (1.0, *(getattr(default, c[0]) for c in consts), *((vehicle.Iz,) if fit_Iz else ())), dtype=float)
    v_min, (x0s, x1s, dt, cmd) = vehicle_samples(log, vehicle)
    if len(dt) < 2 * len(names):
        raise DriftlabInputError(f"the log has {len(dt)} usable steps (speed >= {v_min:.2f} m/s); too few to fit "
                                 f"{len(names)} parameters")
    act = _actuated(vehicle)
    check_torque_units(x0s, x1s, dt, cmd, vehicle, tuple(c for c, on in zip(LOG_COLUMNS[6:], act[2:]) if on))
    P = belief_vector(vehicle, default)
    w = vehicle.m * vehicle.g
    weight = np.array((vehicle.m, vehicle.Iz, vehicle.m)) / np.array((w, 0.5 * (vehicle.a + vehicle.b) * w, w))
    lo, hi = _bounds(kind, fit_Iz)
    slots = np.array([c[1] for c in consts])
    sol = least_squares(METHODS[method], x0, args=(slots, fit_Iz, x0s, x1s, dt, cmd, P, weight),
                        method="trf", x_scale=np.abs(x0), bounds=(lo, hi), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    th = sol.x
    _check_peaks(th, kind, 0.5 * (x0s + x1s), cmd, vehicle, float(np.sqrt(np.mean(sol.fun ** 2))))
    s2 = float(sol.fun @ sol.fun) / max(len(sol.fun) - len(th), 1)
    cov, lags = hac_covariance(sol.jac, sol.fun, 3, stretch_starts(x0s, x1s))
    sd, sd_iid = standard_errors(cov), standard_errors(iid_covariance(sol.jac, sol.fun))
    if fit_Iz:
        check_inertia(th[-1], sd[-1], *_yaw_moments(sol.fun, th[-1], x0s, x1s, dt, vehicle))
    _check_explained(th, names, lo, hi, math.sqrt(s2))
    units = {"mu": "-", **{c[0]: c[2] for c in consts}, "Iz": "kg m^2"}
    bias = None
    if method == "rates":  # its differences' O(T^2) error, which no covariance of the residuals sees (I.48-I.50)
        from driftlab.identify_bias import differencing_bias

        bias = dict(zip(names, map(float, differencing_bias(th, slots, fit_Iz, x0s, dt, cmd, P, weight, sol.jac))))
    return TyreFit(dict(zip(names, map(float, th))), dict(zip(names, map(float, sd))), len(dt), math.sqrt(s2), kind,
                   {n: units[n] for n in names}, method, dict(zip(names, map(float, sd_iid))), lags, bias)


def _yaw_moments(r: np.ndarray, Iz: float, x0: np.ndarray, x1: np.ndarray, dt: np.ndarray, vehicle):
    """(RMS of the yaw moment the fit leaves unexplained, RMS of the inertial moment I_z omega'), N m: the yaw rows
    of the scaled residuals (both methods: a moment over (a + b)/2 m g) times that scale."""
    scale = 0.5 * (vehicle.a + vehicle.b) * vehicle.m * vehicle.g
    return (float(np.sqrt(np.mean((r[1::3] * scale) ** 2))),
            float(np.sqrt(np.mean((Iz * (x1[:, 1] - x0[:, 1]) / dt) ** 2))))


def stretch_starts(x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    """True at each step that does not continue the one before it (its start state is not that step's end
    state: the log's first step, and each step after rows a reader left out): where a contiguous stretch starts."""
    new = np.ones(len(x0), dtype=bool)
    new[1:] = ~np.all(x0[1:] == x1[:-1], axis=1)
    return new


def vehicle_samples(log: dict[str, np.ndarray], vehicle):
    """(v_min m/s, :func:`log_samples` at it) for the body ``vehicle``: V_MIN scaled by sqrt(L / L_PAPER), and the
    logged commands on actuators its drivetrain lacks set to zero (what the plant applied there)."""
    v_min = V_MIN * math.sqrt((vehicle.a + vehicle.b) / L_PAPER)
    x0, x1, dt, cmd = log_samples(completed(log, vehicle), v_min)
    return v_min, (x0, x1, dt, cmd * _actuated(vehicle))


def _actuated(vehicle) -> np.ndarray:
    """1 for each command (delta_f, delta_r, torque_f, torque_r) the body's drivetrain has, else 0."""
    from driftlab.drivetrain import FRONT, REAR, drivetrain_of

    d = drivetrain_of(vehicle)
    return np.array([d.steered[FRONT], d.steered[REAR], d.driven[FRONT], d.driven[REAR]], dtype=float)


def _check_explained(th: np.ndarray, names: tuple[str, ...], lo: list[float], hi: list[float], rms: float) -> None:
    """Refuse a fit the model does not explain: an RMS residual above RESIDUAL_MAX, or a parameter on a bound."""
    if rms > RESIDUAL_MAX:
        raise DriftlabInputError(f"the fit does not explain the log (RMS residual {100 * rms:.0f} % of m g, more than "
                                 f"{100 * RESIDUAL_MAX:.0f} %): check the log's units (SI, rad), the body and the tyre kind")
    for name, x, a, b in zip(names, th, lo, hi):
        if min(abs(x - a), abs(x - b)) <= 1e-6 * max(abs(x), 1.0):
            # eq. 2's shape factor sets the curve past its peak: a log that never gets there leaves it to a bound
            shape = (" (a shape factor: a log whose slips stay short of the tyre's peak does not fix it; driftlab "
                     "excite --profile limit-pulse drives the axles onto their limit)" if name.startswith("C_")
                     and not name.startswith("C_alpha") else "")
            raise DriftlabInputError(f"the fit puts {name} on its bound ({x:.6g}): the model does not explain the "
                                     f"log{shape}; check its units (SI, rad), the body and the tyre kind")


def _bounds(kind: str, fit_Iz: bool) -> tuple[list[float], list[float]]:
    """Bounds of theta: 0.05 <= mu <= 3; eq. 2: B < 0, 1 < C < 2; Fiala: C_alpha > 0; I_z > 0."""
    per = {"mf": ([-np.inf, 1.0 + 1e-6] * 2, [-1e-3, 2.0 - 1e-6] * 2), "fiala": ([1.0, 1.0], [np.inf, np.inf])}[kind]
    return [0.05, *per[0], *([1e-6] if fit_Iz else [])], [3.0, *per[1], *([np.inf] if fit_Iz else [])]


LIMIT_UTIL = 1.0 - 1e-9
"""An axle whose force, under the fitted belief, is at this share of mu F_z at a step is at its friction circle there
(combined slip: the drive force leaves the lateral force less than the peak)."""


def _check_peaks(th: np.ndarray, kind: str, mid: np.ndarray, cmd: np.ndarray, vehicle, rms: float = 0.0) -> None:
    """Refuse, naming the axle, a log in which an axle is never at its friction limit: its |alpha| never past its
    fitted peak (pure slip) and its force never on the friction circle mu F_z under the logged drive torque
    (combined slip, eq. I.33). A fit whose RMS residual ``rms`` is above RESIDUAL_MAX is left to
    :func:`_check_explained`: its peaks say nothing of the log."""
    if rms > RESIDUAL_MAX:
        return
    from driftlab.tires.axle import axle_force

    code = TIRE_KIND_CODES[kind]
    n = len(TYRE_CONSTANTS[kind]) // 2
    for rear in (0, 1):
        p = th[1 + rear * n: 1 + (rear + 1) * n]
        p2 = p[1] if n > 1 else 0.0
        Fz = vehicle.Fz_r if rear else vehicle.Fz_f
        a0 = np.array([axle_velocity_angles(b, om, v, vehicle.a, vehicle.b)[rear] for b, om, v in mid]) - cmd[:, rear]
        peak = peak_slip(code, Fz, th[0], p[0], p2)
        if np.max(np.abs(a0)) > peak:
            continue
        util = max(axle_force(code, d, q, al, Fz, th[0], p[0], p2, vehicle.r)[2]
                   for d, q, al in zip(cmd[:, rear], cmd[:, 2 + rear], a0))
        if util >= LIMIT_UTIL:
            continue
        axle = "rear" if rear else "front"
        what = f"mu and C_{axle[0]} are" if kind == "mf" else "mu is"
        seen = "the cornering stiffness mu C B Fz" if kind == "mf" else f"C_alpha_{axle[0]}"
        at = (f"the peak {math.degrees(peak):.1f} deg" if peak < 0.5 * math.pi else
              "no peak below 90 deg: the fitted curve never turns over, its shape on a bound")
        raise DriftlabInputError(f"the log has no slip past the {axle} tyre's fitted peak (largest |alpha| "
                                 f"{math.degrees(np.max(np.abs(a0))):.1f} deg, {at} at "
                                 f"the fitted mu {th[0]:.3g}) nor a step on its friction circle (largest |F| / mu F_z "
                                 f"{_below_one(util)}, the circle 1): {what} not identifiable from it (only {seen}); "
                                 "a car whose tyre slides only past its steering reach: driftlab excite --profile "
                                 "limit-pulse drives the axles onto their friction circle")


def _below_one(u: float) -> str:
    """``u`` < 1 with the digits that keep it below 1 when printed (0.99999 is not "1.00")."""
    digits = 2
    while digits < 12 and round(u, digits) >= 1.0:
        digits += 1
    return f"{u:.{digits}f}"


def axle_lateral_forces(log: dict[str, np.ndarray], vehicle, fit: TyreFit) -> dict[str, np.ndarray]:
    """Per axle: slip alpha (rad), the body-frame lateral force the motion implies (N) and the fitted model's.
    Measured: eq. 1 inverted for the body-frame sums, FX = y_3 cos beta - y_1 sin beta, FY = y_1 cos beta +
    y_3 sin beta, and split by the moment y_2 = a FYf - b FYr: FYf = (y_2 + b FY) / (a + b), FYr = FY - FYf
    (I.22)."""
    from driftlab.config import TireParams
    from driftlab.tires.axle import axle_force

    _, (x0, x1, dt, cmd) = vehicle_samples(log, vehicle)
    v = fit.values
    tire = TireParams(kind=fit.kind, **{c[0]: v[c[0]] for c in TYRE_CONSTANTS[fit.kind]})
    Iz, a, b = v.get("Iz", vehicle.Iz), vehicle.a, vehicle.b
    mid, _, omega_dot, _, _, FY = motion_forces(x0, x1, dt, vehicle.m)
    FYf = (Iz * omega_dot + b * FY) / (a + b)
    out = {"FY_f": FYf, "FY_r": FY - FYf}
    for rear, axle in enumerate(("f", "r")):
        theta = np.array([axle_velocity_angles(bb, om, vv, a, b)[rear] for bb, om, vv in mid])
        alpha = theta - cmd[:, rear]
        k, p1, p2 = tire.axle_tire(bool(rear))
        Fz = vehicle.Fz_r if rear else vehicle.Fz_f
        out[f"alpha_{axle}"] = alpha
        out[f"FY_{axle}_fit"] = np.array([axle_force(k, d, q, al, Fz, v["mu"], p1, p2, vehicle.r)[1]
                                          for d, q, al in zip(cmd[:, rear], cmd[:, 2 + rear], alpha)])
    return out


def draw_fit(log: dict[str, np.ndarray], vehicle, fit: TyreFit, path) -> None:
    """The fit's figure: per axle, the lateral force the motion implies against slip (grey) and the fitted
    model's at the same steps (colour), :func:`axle_lateral_forces`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = axle_lateral_forces(log, vehicle, fit)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, axle, name, colour in zip(axes, "fr", ("front", "rear"), ("tab:blue", "tab:red")):
        ax.plot(np.degrees(f[f"alpha_{axle}"]), f[f"FY_{axle}"] / 1e3, ".", ms=5, color="0.65", label="from the motion (I.22)")
        ax.plot(np.degrees(f[f"alpha_{axle}"]), f[f"FY_{axle}_fit"] / 1e3, ".", ms=1.5, color=colour,
                label=f"fitted {fit.kind}, mu {fit.values['mu']:.3f}")
        ax.set(title=f"{name} axle", xlabel="slip alpha [deg]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[0].set_ylabel("body-frame lateral force [kN]")
    fig.suptitle(f"identified from {fit.samples} steps (RMS residual {100 * fit.rms_residual:.2f} % of m g)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def read_log(path, notes: list[str] | None = None):
    """A log's columns and the run's Config (whose belief body the fit takes; None where the log has none): a run
    folder (its timeseries.csv and config.toml), an MCAP file (``.mcap``, :mod:`driftlab.export_log`'s topics and
    config record; the optional extra [ros]) or a CSV with a header row naming LOG_COLUMNS (SI units, rad), each
    through :func:`driftlab.log_checks.checked` (what it drops or splits appended to ``notes``). One-line errors."""
    log, cfg = _read_log(path)
    return checked(log, path, notes if notes is not None else []), cfg


def _read_log(path):
    import tomllib
    from pathlib import Path

    from driftlab.config import config_from_dict, load_config
    from driftlab.results import read_timeseries

    p = Path(path)
    if p.is_dir():
        if not (p / "timeseries.csv").is_file():
            raise DriftlabInputError(f"{p} is a folder without timeseries.csv: not a run folder")
        cfg = p / "config.toml"
        log = read_timeseries(p / "timeseries.csv")  # written by driftlab: a header and one line per row
        log[LINE] = np.arange(2, len(next(iter(log.values()), ())) + 2)
        return log, (load_config(cfg) if cfg.is_file() else None)
    if not p.is_file():
        raise DriftlabInputError(f"log {p}: no such file or folder")
    if p.suffix == ".mcap":
        from driftlab.export_log import read_mcap

        log, text = read_mcap(p)
        try:
            return log, (config_from_dict(tomllib.loads(text)) if text is not None else None)
        except tomllib.TOMLDecodeError as exc:
            raise DriftlabInputError(f"log {p}: its config record is not TOML ({exc})") from None
    try:
        return read_csv(p), None
    except UnicodeDecodeError as exc:
        raise DriftlabInputError(f"log {p} is not a CSV with a header row of {', '.join(LOG_COLUMNS)} ({exc})") from None


def belief_table(fit: TyreFit) -> dict:
    """The TOML tables of the identified belief, ``[controller.vehicle] mu`` (and ``Iz`` if fitted) and
    ``[controller.tire]`` (the truth's sections are never written)."""
    v = fit.values
    body = {"mu": v["mu"], **({"Iz": v["Iz"]} if "Iz" in v else {})}
    return {"controller": {"vehicle": body,
                           "tire": {"kind": fit.kind, **{c[0]: v[c[0]] for c in TYRE_CONSTANTS[fit.kind]}}}}
