"""The parameter sections of a config: typed, frozen, range-checked dataclasses, each field with its unit and meaning.

The bottom of the import graph (it imports nothing of driftlab but its errors), so the config loader and the
registries of kinds import it without importing each other. :mod:`driftlab.config` re-exports every name here.
The defaults are the paper's Table 2 (Xiao et al.); constants the paper leaves unstated are marked "not in the
paper" and discussed in docs/paper-gaps.md.

Units (issue 21 row 15): every angle of the config is in degrees (steering limits, sideslips, tolerances, noise
on psi and beta) and every steering rate in deg/s; the yaw rate omega stays in rad/s (limits.omega_max,
measurement.noise_omega), as the paper and every output give it; tire stiffness factors are per radian (the
Magic Formula's B, the cornering stiffness). The code converts to radians where it reads a value
(``MeasurementParams.state_sd``, ``AllocationParams.tol_rad``, ``math.radians(mpc.delta_max)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

from driftlab.errors import ConfigError


UNITS_NOTE = ("units: every angle in deg, steering rates in deg/s; the yaw rate omega in rad/s (limits.omega_max, "
              "measurement.noise_omega); tire stiffness factors per rad")
"""The config's unit convention for angles, in one line (``driftlab config --explain`` starts with it)."""


def param(default: Any, unit: str, doc: str, **check: Any) -> Any:
    """A dataclass field with its unit, doc and range check (gt, ge, lt, le, ne, len, choices) in metadata; a key
    naming a file an exported FMU must carry gives ``resource``, the file's name in the FMU's resources folder."""
    kw = {"default_factory": (lambda d=default: d)} if isinstance(default, (list, tuple)) else {"default": default}
    return field(metadata={"unit": unit, "doc": doc, **check}, **kw)


@dataclass(frozen=True)
class Params:
    """Base of every parameter dataclass: the ranges in the fields' metadata are checked on construction."""

    def __post_init__(self) -> None:
        section = getattr(type(self), "SECTION", type(self).__name__)
        for f in fields(self):
            check_range(f"{section}.{f.name}", getattr(self, f.name), dict(f.metadata))
            if f.metadata.get("radians_hint"):
                radians_hint(f"{section}.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class VehicleParams(Params):
    """Body parameters of the 3-DoF bicycle model (the paper's Table 2, 'Vehicle and control parameters')."""

    SECTION = "vehicle"

    m: float = param(1600.0, "kg", "vehicle mass (down to a 1/28-scale model car)", ge=0.05, le=1e5)
    Iz: float = param(1536.7, "kg m^2", "yaw moment of inertia about the vertical axis; its radius of gyration "
                      "sqrt(Iz / m) must lie within RADIUS_OF_GYRATION of the wheelbase", gt=0, le=1e6)
    a: float = param(1.015, "m", "distance from the centre of gravity to the front axle", gt=0, le=20)
    b: float = param(1.895, "m", "distance from the centre of gravity to the rear axle", gt=0, le=20)
    r: float = param(0.325, "m", "wheel (rolling) radius", ge=0.005, le=3)
    mu: float = param(1.0, "-", "road adhesion coefficient (not in the paper's table)", gt=0, le=3)
    g: float = param(9.81, "m/s^2", "gravitational acceleration", gt=0)
    drivetrain: str = param("4wd-4ws", "-", "not in the paper (whose car is 4wd-4ws): which axles steer and which are "
                            "driven, 4wd-4ws | 4wd-fws | rwd-fws | fwd-fws (docs/drivetrains.md)",
                            choices=("4wd-4ws", "4wd-fws", "rwd-fws", "fwd-fws"))

    RADIUS_OF_GYRATION = (0.1, 1.0)
    """Not in the paper: the radius of gyration sqrt(Iz / m) over the wheelbase a + b that a car can have (cars of
    every scale lie near 0.35: the paper's 0.34, Hindiyeh & Gerdes' P1 0.35, F1TENTH 0.34); outside it the mass
    would lie at the centre of gravity or beyond a wheelbase from it."""

    def __post_init__(self) -> None:
        super().__post_init__()
        lo, hi = self.RADIUS_OF_GYRATION
        k = math.sqrt(self.Iz / self.m) / self.L
        if not lo <= k <= hi:
            raise ConfigError(f"vehicle.Iz = {self.Iz:g} is not physical with vehicle.m = {self.m:g}: its radius of "
                              f"gyration sqrt(Iz / m) is {k:.2f} wheelbases (a + b), allowed {lo:g} to {hi:g}")

    @property
    def L(self) -> float:
        """Wheelbase a + b, m."""
        return self.a + self.b

    @property
    def Fz_f(self) -> float:
        """Static front axle load m g b / L, N."""
        return self.m * self.g * self.b / self.L

    @property
    def Fz_r(self) -> float:
        """Static rear axle load m g a / L, N."""
        return self.m * self.g * self.a / self.L


@dataclass(frozen=True)
class TireParams(Params):
    """Simplified lateral Magic Formula F = mu Fz sin(C arctan(B alpha)) (eq. 2), one pair per axle, or the Fiala tyre.

    The paper gives one pair (B, C) for both axles; the per-axle split is not in the paper
    (``driftlab fit-tire`` fits each axle of a .tir tire)."""

    SECTION = "tire"

    B_f: float = param(-11.52, "1/rad", "front stiffness factor; negative: ISO sign, positive slip gives negative force; |B_f| C_f "
                   "within 2 to 40, widened below mu 1 (stiffness_range)", lt=0)
    C_f: float = param(1.62, "-", "front shape factor; the inverse tire (eq. 15) needs a peak at mu Fz: 1 < C < 2", gt=1, lt=2)
    B_r: float = param(-11.52, "1/rad", "rear stiffness factor; negative (ISO sign, as B_f); |B_r| C_r within 2 to 40, "
                       "widened below mu 1 as B_f's", lt=0)
    C_r: float = param(1.62, "-", "rear shape factor, 1 < C < 2", gt=1, lt=2)

    kind: str = param("mf", "-", "the tyre model: mf (eq. 2, the paper's) | fiala (not in the paper: the Fiala brush tyre "
                      "with C_alpha_f, C_alpha_r and mu from [vehicle], the drive force derating the lateral capacity; "
                      "docs/derivations.md section 13)", choices=("mf", "fiala"))
    C_alpha_f: float = param(190750.0, "N/rad", "front axle cornering stiffness of the fiala kind (default: the slope of "
                             "eq. 2, mu Fz C |B|, of the paper's tyre at its static front load, mu 1); over the axle's static load "
                             "within 2 to 40 /rad (CORNERING_COEFFICIENT)", gt=0, le=1e7)
    C_alpha_r: float = param(102170.0, "N/rad", "rear axle cornering stiffness of the fiala kind (default: the paper's "
                             "slope at its static rear load); over that load within 2 to 40 /rad", gt=0, le=1e7)

    CORNERING_COEFFICIENT = (2.0, 40.0)
    """Not in the paper: the range, 1/rad, of a tyre's cornering stiffness coefficient C_alpha / F_z that a config may
    give (docs/vehicles.md, "Tyre stiffness against load"): Gillespie's published range for car tyres, 0.08 to 0.30
    of the load per degree (4.6 to 17.2 /rad), widened to hold every shipped car (F1TENTH 4.9, the paper's 18.7)
    with margin; a stiffness ten times too large or too small on any of them falls outside."""

    def cornering_coefficient(self, rear: bool, vehicle: "VehicleParams") -> float:
        """C_alpha / F_z, 1/rad, of the axle at its static load: |B| C for ``mf`` (eq. 2's slope mu F_z |B| C over
        mu F_z: the tyre's own stiffness, which eq. 2 scales with the road's mu), C_alpha / F_z for ``fiala``."""
        if self.kind == "fiala":
            return (self.C_alpha_r if rear else self.C_alpha_f) / (vehicle.Fz_r if rear else vehicle.Fz_f)
        B, C = self.axle(rear)
        return abs(B) * C

    def stiffness_range(self, vehicle: "VehicleParams") -> tuple[float, float]:
        """The range, 1/rad, :meth:`cornering_coefficient` must lie in. ``fiala``: CORNERING_COEFFICIENT. ``mf``:
        eq. 2's |B| C is the slope over the load under either reading of its mu, the paper's (the slope scales
        with the road's mu: |B| C is the tyre's own, within the range) or a real tyre's (the slope does not:
        |B| C = (C_alpha / F_z) / mu, as a fit to a log on a road of that mu finds it), so the range is the union,
        (lo min(1, 1/mu), hi max(1, 1/mu)) (not in the paper; docs/vehicles.md)."""
        lo, hi = self.CORNERING_COEFFICIENT
        if self.kind == "fiala":
            return lo, hi
        return lo * min(1.0, 1.0 / vehicle.mu), hi * max(1.0, 1.0 / vehicle.mu)

    def check_stiffness(self, vehicle: "VehicleParams", section: str = "tire") -> None:
        """ConfigError (one line naming the key, its value, the coefficient and the range) where an axle's
        :meth:`cornering_coefficient` lies outside :meth:`stiffness_range` (e.g. a typo B_f = -216)."""
        lo, hi = self.stiffness_range(vehicle)
        for rear, axle in ((False, "f"), (True, "r")):
            k = self.cornering_coefficient(rear, vehicle)
            if lo <= k <= hi:
                continue
            name = "front" if axle == "f" else "rear"
            if self.kind == "fiala":
                key, load = f"C_alpha_{axle}", vehicle.Fz_r if rear else vehicle.Fz_f
                why = f"C_alpha / F_z = {k:.3g} /rad at the {name} axle's static load F_z = {load:.4g} N"
            else:
                key = f"B_{axle}"
                why = f"the {name} tyre's cornering stiffness coefficient |B| C = C_alpha / (mu F_z) (eq. 2) is {k:.3g} /rad"
            at = "" if (lo, hi) == self.CORNERING_COEFFICIENT else f" (at mu {vehicle.mu:g}, either reading of eq. 2)"
            raise ConfigError(f"{section}.{key} = {getattr(self, key):g} is not physical: {why}; published tyres "
                              f"lie within {lo:.3g} to {hi:.3g} /rad{at} (docs/vehicles.md)")

    KIND_KEYS = {"mf": ("B_f", "C_f", "B_r", "C_r"), "fiala": ("C_alpha_f", "C_alpha_r")}
    """The keys each tyre kind reads (the other kind's are not used)."""

    def axle(self, rear: bool) -> tuple[float, float]:
        """(B, C) of eq. 2 of the front (``rear=False``) or rear axle."""
        return (self.B_r, self.C_r) if rear else (self.B_f, self.C_f)

    def axle_tire(self, rear: bool) -> tuple[int, float, float]:
        """The axle's tyre as the kernels of :mod:`driftlab.tires.axle` take it: (kind code, p1, p2), (B, C) of
        eq. 2 for ``mf``, (C_alpha, 0) for ``fiala``."""
        from driftlab.tires.axle import TIRE_KIND_CODES

        if self.kind == "fiala":
            return TIRE_KIND_CODES["fiala"], (self.C_alpha_r if rear else self.C_alpha_f), 0.0
        return (TIRE_KIND_CODES["mf"], *self.axle(rear))


@dataclass(frozen=True)
class MPCParams(Params):
    """Upper layer: incremental LTV-MPC (eq. 10-14) and its error compensation (eq. 17-18)."""

    SECTION = "mpc"

    T: float = param(0.05, "s", "controller sample time", ge=1e-3, le=1)
    Np: int = param(30, "-", "prediction horizon, steps", ge=1, le=400)
    Nc: int = param(8, "-", "control horizon, steps (<= Np)", ge=1, le=200)
    Q: list = param([2900.0, 2000.0, 1000.0, 7500.0], "-", "output weights on e_d, e_phi, e_v, e_omega", len=4, ge=0, le=1e12)
    R: list = param([1.0, 1.0, 0.01, 0.01], "-", "increment weights on dFXf, dFXr, dFYf, dFYr", len=4, gt=0, le=1e12)
    dFX_max: float = param(1500.0, "N/s", "rate bound on each axle's longitudinal body force", gt=0)
    dFY_max: float = param(14000.0, "N/s", "rate bound on each axle's lateral body force", gt=0)
    delta_max: float = param(35.0, "deg", "steering angle limit, front and rear", gt=0, lt=90)
    k1: float = param(0.15, "1/(m s)", "yaw-rate reference feedback gain on e_d (eq. 9)")
    k2: float = param(0.1, "1/s", "yaw-rate reference feedback gain on e_phi (eq. 9)")
    gamma: float = param(0.98, "-", "attenuation of the disturbance over the horizon (D_corr, eq. 18)", gt=0, le=1)
    compensation: str = param("filtered", "-", "error compensation: none | direct | filtered", choices=("none", "direct", "filtered"))
    lp_tau: float = param(0.45, "s", "time constant of the first-order low-pass on d_k (not in the paper)", ge=0)
    octagon: str = param("inscribed", "-", "friction octagon: inscribed (conservative) | circumscribed (not in the paper)", choices=("inscribed", "circumscribed"))
    affine_term: bool = param(False, "-", "add the linearization's constant term (the paper has none; option, off by default)")
    discretization: str = param("euler", "-", "sampling of eq. 7-8: euler (A_d = I + T A) | zoh (exact, held input)", choices=("euler", "zoh"))
    anti_windup: bool = param(False, "-", "not in the paper: on a saturated steering axle, feed the MPC the force the tire model says it delivers instead of the command")
    kappa_sq_sign: str = param("paper", "-", "sign of the kappa_r^2 v_r entry of A (eq. 7): paper (+) | jacobian (-)", choices=("paper", "jacobian"))
    terminal_cost: str = param("none", "-", "not in the paper: a terminal weight from the DARE of the model at the "
                               "current linearization (docs/derivations.md section 18): none (the paper) | dare (at step "
                               "Np, the input held from Nc) | dare-nc (at step Nc, in place of the outputs past it)",
                               choices=("none", "dare", "dare-nc"))


@dataclass(frozen=True)
class AllocationParams(Params):
    """Lower layer: inverse tire by Newton-Raphson (Algorithm 1, eq. 15-20). Not in the paper's table."""

    SECTION = "allocation"

    tol: float = param(math.degrees(1e-6), "deg", "Newton-Raphson step tolerance on the steering angle (1e-6 rad)",
                       gt=0)
    max_iter: int = param(20, "-", "Newton-Raphson iteration limit", ge=1, le=1000)
    epsilon: float = param(1e-3, "-", "friction clamp margin: |F_y| is held below (1 - epsilon) mu Fz (eq. 16)", gt=0, lt=0.5)

    @property
    def tol_rad(self) -> float:
        """``tol`` in rad, as the Newton-Raphson iteration compares it."""
        return math.radians(self.tol)


@dataclass(frozen=True)
class ScenarioParams(Params):
    """The reference and the start."""

    SECTION = "scenario"

    v_ref: float = param(10.0, "m/s", "reference speed; also the initial speed", gt=0, le=60)
    duration: float = param(0.0, "s", "simulated time; 0 means the path's default (circle 80 s, spiral 60 s); a run's config.toml holds the value used", ge=0)


@dataclass(frozen=True)
class LimitsParams(Params):
    """When a run is stopped because the vehicle cannot be held (status in metrics.json, CLI exit 3)."""

    SECTION = "limits"

    beta_max: float = param(80.0, "deg", "spun_out when |beta| exceeds this", gt=0)
    omega_max: float = param(3.0, "rad/s", "spun_out when |omega| exceeds this", gt=0)
    e_d_max: float = param(10.0, "m", "off_path when |e_d| exceeds this", gt=0)
    e_d_share: float = param(1 / 3, "-", "not in the paper: off_path also when |e_d| exceeds this share of the path's "
                             "radius of curvature at the car's projection, 1 / |kappa_r| (the paper's 10 m on its "
                             "R 30 m circle: 1/3, so circle30 keeps e_d_max; docs/metrics.md eq. M.1); 0: e_d_max only",
                             ge=0)
    v_min: float = param(1.0, "m/s", "stalled when the speed falls below this", ge=0)
    qp_failure_fraction: float = param(0.1, "-", "qp_failed when more than this share of the QPs failed (forces held)", ge=0, le=1)


@dataclass(frozen=True)
class MeasurementParams(Params):
    """Measurement realism for robustness studies: Gaussian noise on what the controller sees, and delay."""

    SECTION = "measurement"

    noise_position: float = param(0.0, "m", "standard deviation on x and y", ge=0)
    noise_psi: float = param(0.0, "deg", "standard deviation on the yaw angle (beyond 180 deg no longer an angle's "
                             "spread: every reading uniform)", ge=0, le=180)
    noise_beta: float = param(0.0, "deg", "standard deviation on the sideslip angle (at most 180 deg, as noise_psi)",
                              ge=0, le=180)
    noise_omega: float = param(0.0, "rad/s", "standard deviation on the yaw rate", ge=0)
    noise_v: float = param(0.0, "m/s", "standard deviation on the speed", ge=0)
    seed: int = param(0, "-", "seed of the noise generator", ge=0)
    actuator_delay_steps: int = param(0, "-", "controller steps between a command and its application", ge=0, le=100)

    @property
    def state_sd(self) -> tuple[float, float, float, float, float, float]:
        """The standard deviations in the order of the state (x, y, psi, beta, omega, v), in the state's units
        (m, rad, rad/s, m/s: the angles converted from the config's degrees)."""
        return (self.noise_position, self.noise_position, math.radians(self.noise_psi),
                math.radians(self.noise_beta), self.noise_omega, self.noise_v)



@dataclass(frozen=True)
class RoadParams(Params):
    """Not in the paper: a road whose adhesion varies along the path (empty: vehicle.mu everywhere, the paper's road).

    Who owns the road's mu: with ``mu`` empty, ``vehicle.mu`` (one mu everywhere, as before); with ``mu`` given,
    ``[road] mu`` does, and ``vehicle.mu`` is the road's mu at the start (``mu[0]``): the loader sets it so where a
    file leaves it out, and a config setting both otherwise is refused (docs/identification.md)."""

    SECTION = "road"

    mu: list[float] = param([], "-", "road adhesion coefficient of each section, from its start (like [path] beta)",
                            gt=0, le=3)
    mu_from: list[float] = param([], "m", "arc lengths where each mu section starts, from 0, increasing (per lap "
                                 "on a closed path); with mu", ge=0)

    @property
    def varies(self) -> bool:
        """True where the road is given by sections (otherwise vehicle.mu holds everywhere)."""
        return bool(self.mu)


RADIANS_BELOW = 1.5
"""A drift angle (deg) whose nonzero values all lie within this is likely given in radians (a warning, not an
error): a drift of under 1.5 deg is no drift, and 1.5 rad is 86 deg, past any drift asked for."""


def radians_hint(name: str, value: Any, unit: str = "the config's angles are in degrees") -> None:
    """Warn (:class:`~driftlab.errors.DriftlabUnitWarning`, once per value) where an angle key of the config, which
    is in degrees (docs/usage.md, "Units of the config"), looks like radians: every nonzero value within
    :data:`RADIANS_BELOW`. A param asks for it with ``radians_hint=True``; a small value is still accepted.
    ``name`` and ``unit``: another angle in degrees (``driftlab equilibrium --beta``, "--beta is in degrees")."""
    items = [abs(v) for v in (value if isinstance(value, list) else [value]) if v != 0]
    if items and max(items) < RADIANS_BELOW:
        import warnings

        from driftlab.errors import DriftlabUnitWarning

        big = max(value if isinstance(value, list) else [value], key=abs)
        warnings.warn(f"{name} = {value!r} deg: {unit} (in radians {big:g} would be "
                      f"{math.degrees(big):.3g} deg); a drift under {RADIANS_BELOW:g} deg is taken as asked",
                      DriftlabUnitWarning, stacklevel=2)


def check_range(name: str, value: Any, meta: dict) -> None:
    items = value if isinstance(value, list) else [value]
    for v in items:
        if "gt" in meta and not v > meta["gt"]:
            raise ConfigError(f"{name} = {value!r} is not allowed: must be > {meta['gt']}")
        if "ge" in meta and not v >= meta["ge"]:
            raise ConfigError(f"{name} = {value!r} is not allowed: must be >= {meta['ge']}")
        if "lt" in meta and not v < meta["lt"]:
            raise ConfigError(f"{name} = {value!r} is not allowed: must be < {meta['lt']}")
        if "le" in meta and not v <= meta["le"]:
            raise ConfigError(f"{name} = {value!r} is not allowed: must be <= {meta['le']}")
        if "ne" in meta and v == meta["ne"]:
            raise ConfigError(f"{name} = {value!r} is not allowed: must be != {meta['ne']}")
    if "choices" in meta and value not in meta["choices"]:
        raise ConfigError(f"{name} = {value!r} is not allowed: must be one of {', '.join(meta['choices'])}")
