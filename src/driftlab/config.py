"""Typed, frozen parameter objects; TOML in, resolved TOML out.

Every section of a config file is one frozen dataclass below. Each field carries
its unit and meaning in ``metadata`` (shown by ``driftlab config --explain``) and
the allowed range is checked once, at load time, with a message that names the
key. Nothing is read with a silent default: a key missing from a file takes the
documented default of its field, which the resolved ``config.toml`` of every run
writes out in full.

The defaults are the paper's Table 2, "Vehicle and control parameters"
(Xiao et al.); constants the paper leaves unstated are marked "not in the paper"
and discussed in docs/paper-gaps.md.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, get_origin, get_type_hints

from driftlab.errors import ConfigError


def _f(default: Any, unit: str, doc: str, **check: Any) -> Any:
    """A dataclass field with its unit, doc and range check in metadata."""
    kw = {"default_factory": (lambda d=default: d)} if isinstance(default, (list, tuple)) else {"default": default}
    return field(metadata={"unit": unit, "doc": doc, **check}, **kw)


@dataclass(frozen=True)
class VehicleParams:
    """Body parameters of the 3-DoF bicycle model (the paper's Table 2, 'Vehicle and control parameters')."""

    m: float = _f(1600.0, "kg", "vehicle mass", ge=1, le=1e5)
    Iz: float = _f(1536.7, "kg m^2", "yaw moment of inertia about the vertical axis", ge=0.1, le=1e6)
    a: float = _f(1.015, "m", "distance from the centre of gravity to the front axle", gt=0, le=20)
    b: float = _f(1.895, "m", "distance from the centre of gravity to the rear axle", gt=0, le=20)
    r: float = _f(0.325, "m", "wheel (rolling) radius", ge=0.05, le=3)
    mu: float = _f(1.0, "-", "road adhesion coefficient (not in the paper's table)", gt=0, le=3)
    g: float = _f(9.81, "m/s^2", "gravitational acceleration", gt=0)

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
class TireParams:
    """Simplified lateral Magic Formula F = mu Fz sin(C arctan(B alpha)) (eq. 2)."""

    B: float = _f(-11.52, "1/rad", "stiffness factor; negative: ISO sign, positive slip gives negative force", ne=0)
    C: float = _f(1.62, "-", "shape factor; the inverse tire (eq. 15) needs a peak at mu Fz: 1 < C < 2", gt=1, lt=2)


@dataclass(frozen=True)
class MPCParams:
    """Upper layer: incremental LTV-MPC (eq. 10-14) and its error compensation (eq. 17-18)."""

    T: float = _f(0.05, "s", "controller sample time", ge=1e-3, le=1)
    Np: int = _f(30, "-", "prediction horizon, steps", ge=1, le=400)
    Nc: int = _f(8, "-", "control horizon, steps (<= Np)", ge=1, le=200)
    Q: list = _f([2900.0, 2000.0, 1000.0, 7500.0], "-", "output weights on e_d, e_phi, e_v, e_omega", len=4, ge=0, le=1e12)
    R: list = _f([1.0, 1.0, 0.01, 0.01], "-", "increment weights on dFXf, dFXr, dFYf, dFYr", len=4, gt=0, le=1e12)
    dFX_max: float = _f(1500.0, "N/s", "rate bound on each axle's longitudinal body force", gt=0)
    dFY_max: float = _f(14000.0, "N/s", "rate bound on each axle's lateral body force", gt=0)
    delta_max: float = _f(35.0, "deg", "steering angle limit, front and rear", gt=0, lt=90)
    k1: float = _f(0.15, "1/(m s)", "yaw-rate reference feedback gain on e_d (eq. 9)")
    k2: float = _f(0.1, "1/s", "yaw-rate reference feedback gain on e_phi (eq. 9)")
    gamma: float = _f(0.98, "-", "attenuation of the disturbance over the horizon (D_corr, eq. 18)", gt=0, le=1)
    compensation: str = _f("filtered", "-", "error compensation: none | direct | filtered", choices=("none", "direct", "filtered"))
    lp_tau: float = _f(0.45, "s", "time constant of the first-order low-pass on d_k (not in the paper)", ge=0)
    octagon: str = _f("inscribed", "-", "friction octagon: inscribed (conservative) | circumscribed (not in the paper)", choices=("inscribed", "circumscribed"))
    affine_term: bool = _f(False, "-", "add the linearization's constant term (the paper has none; option, off by default)")
    discretization: str = _f("euler", "-", "sampling of eq. 7-8: euler (A_d = I + T A) | zoh (exact, held input)", choices=("euler", "zoh"))
    anti_windup: bool = _f(False, "-", "not in the paper: on a saturated steering axle, feed the MPC the force the tire model says it delivers instead of the command")
    kappa_sq_sign: str = _f("paper", "-", "sign of the kappa_r^2 v_r entry of A (eq. 7): paper (+) | jacobian (-)", choices=("paper", "jacobian"))


@dataclass(frozen=True)
class AllocationParams:
    """Lower layer: inverse tire by Newton-Raphson (Algorithm 1, eq. 15-20). Not in the paper's table."""

    tol: float = _f(1e-6, "rad", "Newton-Raphson step tolerance", gt=0)
    max_iter: int = _f(20, "-", "Newton-Raphson iteration limit", ge=1, le=1000)
    epsilon: float = _f(1e-3, "-", "friction clamp margin: |F_y| is held below (1 - epsilon) mu Fz (eq. 16)", gt=0, lt=0.5)


@dataclass(frozen=True)
class ScenarioParams:
    """The reference and the start."""

    v_ref: float = _f(10.0, "m/s", "reference speed; also the initial speed", gt=0, le=60)
    duration: float = _f(0.0, "s", "simulated time; 0 means the path's default (circle30 80 s, spiral 60 s)", ge=0)


@dataclass(frozen=True)
class LimitsParams:
    """When a run is stopped because the vehicle cannot be held (status in metrics.json, CLI exit 3)."""

    beta_max: float = _f(80.0, "deg", "spun_out when |beta| exceeds this", gt=0)
    omega_max: float = _f(3.0, "rad/s", "spun_out when |omega| exceeds this", gt=0)
    e_d_max: float = _f(10.0, "m", "off_path when |e_d| exceeds this", gt=0)
    v_min: float = _f(1.0, "m/s", "stalled when the speed falls below this", ge=0)
    qp_failure_fraction: float = _f(0.1, "-", "qp_failed when more than this share of the QPs failed (forces held)", ge=0, le=1)


@dataclass(frozen=True)
class MeasurementParams:
    """Measurement realism for robustness studies: Gaussian noise on what the controller sees, and delay."""

    noise_position: float = _f(0.0, "m", "standard deviation on x and y", ge=0)
    noise_psi: float = _f(0.0, "rad", "standard deviation on the yaw angle", ge=0)
    noise_beta: float = _f(0.0, "rad", "standard deviation on the sideslip angle", ge=0)
    noise_omega: float = _f(0.0, "rad/s", "standard deviation on the yaw rate", ge=0)
    noise_v: float = _f(0.0, "m/s", "standard deviation on the speed", ge=0)
    seed: int = _f(0, "-", "seed of the noise generator", ge=0)
    actuator_delay_steps: int = _f(0, "-", "controller steps between a command and its application", ge=0, le=100)


@dataclass(frozen=True)
class PlantParams:
    """The simulated vehicle. Body parameters come from [vehicle]; these are the plant's own."""

    dt: float = _f(0.005, "s", "nominal plant: fixed RK4 step (must divide the controller step)", ge=1e-5)
    dt_double_track: float = _f(0.001, "s", "double-track plant: fixed integration step", ge=1e-5, le=0.005)
    h_cg: float = _f(0.55, "m", "height of the centre of gravity", gt=0)
    track_f: float = _f(1.55, "m", "front track width", gt=0)
    track_r: float = _f(1.55, "m", "rear track width", gt=0)
    roll_stiffness_front: float = _f(0.55, "-", "front share of total roll stiffness", gt=0, lt=1)
    wheel_inertia: float = _f(1.2, "kg m^2", "spin inertia of one wheel with its motor", gt=0)
    tir_file: str = _f("", "-", "path of a .tir file; empty means the shipped one")
    tire_scale_ky: float = _f(1.75, "-", "multiplies the .tir file's LKY (cornering stiffness); 1.75 with tire_scale_mu_y 1.05 makes the paper's B, C the best single fit to both axles (docs/double-track.md)", gt=0)
    tire_scale_mu_y: float = _f(1.05, "-", "multiplies the .tir file's LMUY (lateral peak friction)", gt=0)
    tire_relaxation: bool = _f(False, "-", "first-order slip lag with the .tir relaxation lengths")
    drag_coefficient_area: float = _f(0.7, "m^2", "aerodynamic drag coefficient times frontal area (cd A)", ge=0)
    air_density: float = _f(1.2, "kg/m^3", "air density", ge=0)
    rolling_resistance: float = _f(0.012, "-", "rolling resistance coefficient", ge=0)
    steer_rate_max: float = _f(360.0, "deg/s", "steering angle rate limit per axle", gt=0)
    steer_tau: float = _f(0.02, "s", "steering first-order lag time constant", ge=0)
    torque_max: float = _f(1500.0, "N m", "motor torque limit per wheel", gt=0)
    motor_tau: float = _f(0.01, "s", "motor torque first-order lag time constant", ge=0)
    slip_v_eps: float = _f(0.5, "m/s", "double-track plant: floor of |v_x| in the slip denominators (finite slip near standstill)", gt=0, le=5)
    tire_shifts: bool = _f(False, "-", "double-track plant: keep the .tir pure-slip shifts (ply-steer, conicity; the car pulls at zero steer)")


@dataclass(frozen=True)
class Config:
    """The whole configuration of one run."""

    vehicle: VehicleParams = field(default_factory=VehicleParams)
    tire: TireParams = field(default_factory=TireParams)
    mpc: MPCParams = field(default_factory=MPCParams)
    allocation: AllocationParams = field(default_factory=AllocationParams)
    scenario: ScenarioParams = field(default_factory=ScenarioParams)
    plant: PlantParams = field(default_factory=PlantParams)
    limits: LimitsParams = field(default_factory=LimitsParams)
    measurement: MeasurementParams = field(default_factory=MeasurementParams)

    def __post_init__(self) -> None:
        if self.mpc.Nc > self.mpc.Np:
            raise ConfigError(f"mpc.Nc = {self.mpc.Nc} must not exceed mpc.Np = {self.mpc.Np}")
        ratio = self.mpc.T / self.plant.dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ConfigError(f"plant.dt = {self.plant.dt} must divide mpc.T = {self.mpc.T} into a whole number of steps")
        if ratio > 1000:
            raise ConfigError(f"plant.dt = {self.plant.dt} gives more than 1000 plant steps per mpc.T = {self.mpc.T}")
        if self.plant.tir_file and not Path(self.plant.tir_file).is_file():
            raise ConfigError(f"plant.tir_file = {self.plant.tir_file!r}: no such file")

    def replace(self, **sections: Any) -> "Config":
        """A copy with whole sections replaced (each a dataclass of its kind)."""
        return dataclasses.replace(self, **sections)


SECTIONS: dict[str, type] = dict(get_type_hints(Config))


def _type_name(tp: Any) -> str:
    return {float: "a number", int: "an integer", bool: "true or false", str: "a string", list: "a list"}.get(tp, str(tp))


def _coerce(section: str, key: str, value: Any, tp: Any, meta: dict) -> Any:
    name = f"{section}.{key}"
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{name} must be finite, got {value!r}")
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ConfigError(f"{name} must be an integer, got {value!r}")
    elif tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} must be true or false, got {value!r}")
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name} must be a string, got {value!r}")
    elif tp is list or get_origin(tp) is list:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name} must be a list of numbers, got {value!r}")
        if "len" in meta and len(value) != meta["len"]:
            raise ConfigError(f"{name} must have {meta['len']} entries, got {len(value)}")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"{name} must be a list of finite numbers, got {value!r}")
            out.append(float(v))
        value = out
    _check_range(name, value, meta)
    return value


def _check_range(name: str, value: Any, meta: dict) -> None:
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


def _build_section(section: str, cls: type, values: dict) -> Any:
    hints = get_type_hints(cls)
    known = {f.name: f for f in fields(cls)}
    kwargs = {}
    for key, value in values.items():
        if key not in known:
            raise ConfigError(f"unknown key {section}.{key}; known keys: {', '.join(known)}")
        kwargs[key] = _coerce(section, key, value, hints[key], dict(known[key].metadata))
    # Defaults are checked too: a default is a value like any other.
    for key, f in known.items():
        if key not in kwargs:
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
            _check_range(f"{section}.{key}", default, dict(f.metadata))
    return cls(**kwargs)


def config_from_dict(data: dict) -> Config:
    """Build a checked Config from nested ``{section: {key: value}}``."""
    if not isinstance(data, dict):
        raise ConfigError("config must be a table of sections")
    sections = {}
    for section, values in data.items():
        if section not in SECTIONS:
            raise ConfigError(f"unknown section [{section}]; known sections: {', '.join(SECTIONS)}")
        if not isinstance(values, dict):
            raise ConfigError(f"[{section}] must be a table of keys, got {values!r}")
        sections[section] = _build_section(section, SECTIONS[section], values)
    for section, cls in SECTIONS.items():
        sections.setdefault(section, _build_section(section, cls, {}))
    return Config(**sections)


def parse_override(text: str) -> tuple[str, str, Any]:
    """Parse ``section.key=value``; the value is read as TOML, else as a bare string."""
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise ConfigError(f"--set {text!r}: expected section.key=value, e.g. vehicle.mu=0.8")
    lhs, rhs = text.split("=", 1)
    section, key = lhs.strip().split(".", 1)
    rhs = rhs.strip()
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs
    return section, key, value


def load_config(path: str | os.PathLike | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """Load a TOML config (or the defaults when ``path`` is None) and apply ``--set`` overrides."""
    data: dict = {}
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"config file not found: {p}")
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"malformed TOML in {p}: {exc}") from None
        except UnicodeDecodeError:
            raise ConfigError(f"config file {p} is not UTF-8 text") from None
    for text in overrides:
        section, key, value = parse_override(text)
        data.setdefault(section, {})
        if not isinstance(data[section], dict):
            raise ConfigError(f"[{section}] must be a table of keys")
        data[section][key] = value
    return config_from_dict(data)


def config_to_dict(cfg: Config) -> dict:
    """Nested plain dict of every resolved value."""
    return {f.name: dataclasses.asdict(getattr(cfg, f.name)) for f in fields(Config)}


def config_to_toml(cfg: Config) -> str:
    """The fully resolved config as TOML text; loading it gives an equal Config."""
    import tomli_w

    return tomli_w.dumps(config_to_dict(cfg))


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def explain() -> str:
    """Every key with its default, unit and meaning, as TOML comments."""
    lines = []
    for section, cls in SECTIONS.items():
        lines.append(f"[{section}]  # {cls.__doc__.splitlines()[0]}")
        for f in fields(cls):
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
            lines.append(f"{f.name} = {default!r}  # [{f.metadata['unit']}] {f.metadata['doc']}")
        lines.append("")
    return "\n".join(lines)
