"""The double-track plant's own parameters (``[plant]`` with ``kind = "double-track"``): a section of the config,
apart from the plant's kernels (:mod:`driftlab.plants.double_track` re-exports it)."""

from __future__ import annotations

from dataclasses import dataclass

from driftlab.params import Params, param


@dataclass(frozen=True)
class DoubleTrackParams(Params):
    """The double-track plant's own parameters ([plant] with kind = "double-track"); the body is [vehicle]."""

    SECTION = "plant"

    dt: float = param(0.001, "s", "fixed integration step", ge=1e-5, le=0.005)
    h_cg: float = param(0.55, "m", "height of the centre of gravity; at most half the narrower track (a static stability "
                        "factor t / (2 h_cg) of at least 1)",
                        gt=0)
    track_f: float = param(1.55, "m", "front track width; 0.1 to 3 wheelbases (vehicle.a + b)", gt=0)
    track_r: float = param(1.55, "m", "rear track width; 0.1 to 3 wheelbases (vehicle.a + b)", gt=0)
    roll_stiffness_front: float = param(0.55, "-", "front share of total roll stiffness", gt=0, lt=1)
    wheel_inertia: float = param(1.2, "kg m^2", "spin inertia of one wheel with its motor", gt=0)
    tir_file: str = param("", "-", "path of a .tir file; empty means the shipped one", resource="driftlab_tire.tir")
    tire_scale_ky: float = param(1.75, "-", "multiplies the .tir file's LKY (cornering stiffness); 1.75 with tire_scale_mu_y 1.05 makes the paper's B, C the best single fit to both axles (docs/double-track.md)", gt=0, le=10)
    tire_scale_mu_y: float = param(1.05, "-", "multiplies the .tir file's LMUY (lateral peak friction)", gt=0, le=3)
    tire_relaxation: bool = param(False, "-", "first-order slip lag with the .tir relaxation lengths")
    drag_coefficient_area: float = param(0.7, "m^2", "aerodynamic drag coefficient times frontal area (cd A; a truck's is about 6 m^2)", ge=0, le=20)
    air_density: float = param(1.2, "kg/m^3", "air density (1.2 at sea level, 20 C)", ge=0, le=2)
    rolling_resistance: float = param(0.012, "-", "rolling resistance coefficient (car tyres on asphalt about 0.01, on sand about 0.3)", ge=0, le=0.5)
    steer_rate_max: float = param(360.0, "deg/s", "steering angle rate limit per axle (a large value: no limit)", gt=0)
    steer_tau: float = param(0.02, "s", "steering first-order lag time constant", ge=0, le=1)
    torque_max: float = param(1500.0, "N m", "motor torque limit per wheel", gt=0)
    motor_tau: float = param(0.01, "s", "motor torque first-order lag time constant", ge=0, le=1)
    slip_v_eps: float = param(0.5, "m/s", "floor of |v_x| in the slip denominators (finite slip near standstill)", gt=0, le=5)
    tire_shifts: bool = param(False, "-", "keep the .tir pure-slip shifts (ply-steer, conicity; the car pulls at zero steer)")
    tire: str = param("tir", "-", "the wheels' tyre: tir (MF 5.2 from tir_file) | section (not in the paper: the [tire] "
                      "section's eq. 2 or Fiala tyre, per axle, with combined slip by the brush model's theoretical "
                      "slips; for a car without a .tir, docs/derivations.md section 15)", choices=("tir", "section"))
    slip_stiffness_ratio: float = param(1.0, "-", "tire = section: longitudinal slip stiffness over cornering stiffness "
                                        "(1: an isotropic brush)", gt=0, le=20)

    STATIC_STABILITY = 1.0
    """Not in the paper: the least static stability factor t / (2 h_cg) a config may give (the narrower track t):
    the lateral acceleration g t / (2 h_cg) at which a rigid car's inner wheels lift is then at least 1 g, so they
    stay loaded on every road up to mu 1 (light vehicles lie near 1.0 to 1.5)."""
    TRACK_PER_WHEELBASE = (0.1, 3.0)
    """Not in the paper: the track over the wheelbase a car may have (cars near 0.5 to 0.85: the paper's 0.53,
    F1TENTH's 0.82)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        from driftlab.errors import ConfigError, file_problem

        narrow = min(self.track_f, self.track_r)
        if narrow / (2.0 * self.h_cg) < self.STATIC_STABILITY:
            raise ConfigError(f"plant.h_cg = {self.h_cg:g} m is not physical with a {narrow:g} m track: its static "
                              f"stability factor t / (2 h_cg) is {narrow / (2 * self.h_cg):.2f}, allowed >= "
                              f"{self.STATIC_STABILITY:g} (h_cg <= {narrow * 0.5 / self.STATIC_STABILITY:g} m; the "
                              f"inner wheels would lift below 1 g)")

        if self.tir_file and (why := file_problem(self.tir_file)) is not None:
            raise ConfigError(f"plant.tir_file = {self.tir_file!r}: {why}")
        if self.tire == "section" and (self.tir_file or self.tire_shifts):  # they would be ignored
            key = "tir_file" if self.tir_file else "tire_shifts"
            raise ConfigError(f"plant.{key} = {getattr(self, key)!r} does not apply: plant.tire = \"section\" (the "
                              f"[tire] section is the wheels' tyre); set plant.tire = \"tir\" for the .tir file")
        if self.tire == "section" and self.tire_relaxation:
            raise ConfigError("plant.tire_relaxation needs plant.tire = \"tir\" (the .tir file's relaxation lengths)")


SCALED_HINT = " (for your own car: set it, or [vehicle] preset = \"froude\" scales the paper car's plant to the body, docs/vehicles.md)"


def check_geometry(cfg) -> None:
    """ConfigError (one line) where the double-track plant's tracks do not fit the body ``cfg.vehicle``: outside
    :attr:`DoubleTrackParams.TRACK_PER_WHEELBASE` wheelbases (not in the paper)."""
    from driftlab.errors import ConfigError

    p, veh = cfg.plant.params, cfg.vehicle
    lo, hi = p.TRACK_PER_WHEELBASE
    for key in ("track_f", "track_r"):
        ratio = getattr(p, key) / veh.L
        if not lo <= ratio <= hi:
            raise ConfigError(f"plant.{key} = {getattr(p, key):g} m is not physical with a {veh.L:g} m wheelbase "
                              f"(vehicle.a + b): {ratio:.3g} wheelbases, allowed {lo:g} to {hi:g}{SCALED_HINT}")


def tire_source_note(cfg) -> str | None:
    """One line where the double-track plant of ``cfg`` takes its wheels' tyre from a .tir file while the config's
    ``[tire]`` is another tyre (a Fiala tyre, or eq. 2 with B, C other than the paper's, which the shipped .tir's
    scale factors fit), which the plant would not use; else None (not in the paper). The double-track kind's
    registered note (``PLANTS["double-track"].note``)."""
    from driftlab.params import TireParams

    p, t, paper = cfg.plant.params, cfg.tire, TireParams()
    if p.tire != "tir" or (t.kind == "mf" and t.axle(False) == paper.axle(False)
                                                                 and t.axle(True) == paper.axle(True)):
        return None
    tir = repr(p.tir_file) if p.tir_file else "the shipped one"
    return (f"the double-track plant's tyre is the .tir file's MF 5.2 (plant.tir_file: {tir}), not the config's "
            f"[tire] (kind {t.kind}); plant.tire = \"section\" makes the plant use the [tire] section")
