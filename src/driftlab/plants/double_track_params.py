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
    h_cg: float = param(0.55, "m", "height of the centre of gravity", gt=0)
    track_f: float = param(1.55, "m", "front track width", gt=0)
    track_r: float = param(1.55, "m", "rear track width", gt=0)
    roll_stiffness_front: float = param(0.55, "-", "front share of total roll stiffness", gt=0, lt=1)
    wheel_inertia: float = param(1.2, "kg m^2", "spin inertia of one wheel with its motor", gt=0)
    tir_file: str = param("", "-", "path of a .tir file; empty means the shipped one", resource="driftlab_tire.tir")
    tire_scale_ky: float = param(1.75, "-", "multiplies the .tir file's LKY (cornering stiffness); 1.75 with tire_scale_mu_y 1.05 makes the paper's B, C the best single fit to both axles (docs/double-track.md)", gt=0)
    tire_scale_mu_y: float = param(1.05, "-", "multiplies the .tir file's LMUY (lateral peak friction)", gt=0)
    tire_relaxation: bool = param(False, "-", "first-order slip lag with the .tir relaxation lengths")
    drag_coefficient_area: float = param(0.7, "m^2", "aerodynamic drag coefficient times frontal area (cd A)", ge=0)
    air_density: float = param(1.2, "kg/m^3", "air density", ge=0)
    rolling_resistance: float = param(0.012, "-", "rolling resistance coefficient", ge=0)
    steer_rate_max: float = param(360.0, "deg/s", "steering angle rate limit per axle", gt=0)
    steer_tau: float = param(0.02, "s", "steering first-order lag time constant", ge=0)
    torque_max: float = param(1500.0, "N m", "motor torque limit per wheel", gt=0)
    motor_tau: float = param(0.01, "s", "motor torque first-order lag time constant", ge=0)
    slip_v_eps: float = param(0.5, "m/s", "floor of |v_x| in the slip denominators (finite slip near standstill)", gt=0, le=5)
    tire_shifts: bool = param(False, "-", "keep the .tir pure-slip shifts (ply-steer, conicity; the car pulls at zero steer)")
    tire: str = param("tir", "-", "the wheels' tyre: tir (MF 5.2 from tir_file) | section (not in the paper: the [tire] "
                      "section's eq. 2 or Fiala tyre, per axle, with combined slip by the brush model's theoretical "
                      "slips; for a car without a .tir, docs/derivations.md section 15)", choices=("tir", "section"))
    slip_stiffness_ratio: float = param(1.0, "-", "tire = section: longitudinal slip stiffness over cornering stiffness "
                                        "(1: an isotropic brush)", gt=0, le=20)

    def __post_init__(self) -> None:
        super().__post_init__()
        from driftlab.errors import ConfigError, file_problem

        if self.tir_file and (why := file_problem(self.tir_file)) is not None:
            raise ConfigError(f"plant.tir_file = {self.tir_file!r}: {why}")
        if self.tire == "section" and (self.tir_file or self.tire_shifts):  # they would be ignored
            key = "tir_file" if self.tir_file else "tire_shifts"
            raise ConfigError(f"plant.{key} = {getattr(self, key)!r} does not apply: plant.tire = \"section\" (the "
                              f"[tire] section is the wheels' tyre); set plant.tire = \"tir\" for the .tir file")
        if self.tire == "section" and self.tire_relaxation:
            raise ConfigError("plant.tire_relaxation needs plant.tire = \"tir\" (the .tir file's relaxation lengths)")
