"""Trial 3, items 1-3 and 5: the library's input contract (plants, controllers, config units).

Each test fed a plant or a controller what the trial's new user fed it and got silent garbage, a NaN counted as a
QP success or a bare ZeroDivisionError; now one line naming the problem (driftlab.errors types)."""

from __future__ import annotations

import math
import warnings

import pytest

from driftlab import ActuatorCommand, ClosedLoop, Measurement, build_controller, build_path, build_plant, load_config
from driftlab.errors import DriftlabInputError, DriftlabUnitWarning, MeasurementError
from driftlab.plants.base import CheckedPlant
from driftlab.plants.double_track import DoubleTrackPlant
from driftlab.plants.nominal import NominalPlant
from driftlab.signals import STATE_NAMES, STEER_PLAUSIBLE

PLANT_KINDS = ("nominal", "double-track")
CONTROLLERS = {"paper": [], "sideslip-mpc": ['controller.kind="sideslip-mpc"'],
               "rwd-drift": ['vehicle.drivetrain="rwd-fws"', "vehicle.mu=0.38", 'controller.kind="rwd-drift"'],
               "rwd-sideslip": ['vehicle.drivetrain="rwd-fws"', 'controller.kind="rwd-sideslip"']}


def _plant(kind):
    plant = build_plant(load_config(None, [f'plant.kind="{kind}"']))
    plant.reset(Measurement(0.0, 0.0, 0.0, 0.0, 0.0, 10.0))
    return plant


def test_both_plants_take_their_input_contract_from_one_owner():
    """Item 1: the checks live in CheckedPlant alone; no shipped plant writes its own reset or advance."""
    for cls in (NominalPlant, DoubleTrackPlant):
        assert issubclass(cls, CheckedPlant)
        assert "reset" not in vars(cls) and "advance" not in vars(cls)


@pytest.mark.parametrize("kind", PLANT_KINDS)
@pytest.mark.parametrize("duration", (-0.05, math.nan, math.inf))
def test_plant_refuses_a_duration_not_finite_and_nonnegative(kind, duration):
    plant = _plant(kind)
    before = plant.measure()
    with pytest.raises(DriftlabInputError, match=r"^duration must be a finite number of seconds >= 0, got"):
        plant.advance(ActuatorCommand(0.0, 0.0, 0.0, 0.0), duration)
    assert plant.measure() == before  # refused before integrating: the nominal plant used to go backwards


@pytest.mark.parametrize("kind", PLANT_KINDS)
@pytest.mark.parametrize("field", ("delta_f", "delta_r", "torque_f", "torque_r"))
@pytest.mark.parametrize("bad", (math.nan, -math.inf))
def test_plant_refuses_a_non_finite_command_naming_the_field(kind, field, bad):
    values = {**dict(delta_f=0.0, delta_r=0.0, torque_f=0.0, torque_r=0.0), field: bad}
    with pytest.raises(DriftlabInputError, match=rf"^command {field} = {bad} is not finite$"):
        _plant(kind).advance(ActuatorCommand(**values), 0.05)


@pytest.mark.parametrize("kind", PLANT_KINDS)
@pytest.mark.parametrize("field", STATE_NAMES)
def test_plant_refuses_a_non_finite_start_naming_the_field(kind, field):
    values = {**dict(zip(STATE_NAMES, (0.0, 0.0, 0.0, 0.0, 0.0, 10.0))), field: math.nan}
    with pytest.raises(DriftlabInputError, match=rf"^plant start state {field} = nan is not finite$"):
        _plant(kind).reset(Measurement(**values))


@pytest.mark.parametrize("kind", PLANT_KINDS)
def test_steering_in_degrees_is_refused_as_radians_expected(kind):
    """Item 3: 90 (degrees meant) is refused; the bound is a road wheel at 90 deg, pi/2 rad (a limit, accepted)."""
    plant = _plant(kind)
    with pytest.raises(DriftlabInputError, match=r"command delta_f = 90 rad is beyond \+-pi/2: radians expected"):
        plant.advance(ActuatorCommand(90.0, 0.0, 0.0, 0.0), 0.05)
    with pytest.raises(DriftlabInputError, match=r"command delta_r = -3.5 rad .*radians expected"):
        plant.advance(ActuatorCommand(0.0, -3.5, 0.0, 0.0), 0.05)
    assert STEER_PLAUSIBLE == pytest.approx(math.pi / 2)
    plant.advance(ActuatorCommand(0.1, -0.1, 10.0, 10.0), 0.05)  # a plausible command still runs
    m = plant.measure()
    assert all(math.isfinite(getattr(m, n)) for n in STATE_NAMES) and m.x > 0.4  # about v T = 0.5 m ahead


def _controller(kind):
    cfg = load_config(None, CONTROLLERS[kind])
    path = build_path(cfg.path)
    ctrl = build_controller(cfg, path)
    ctrl.reset()
    p = path.point(0.0)
    return cfg, ctrl, dict(zip(STATE_NAMES, (p.x, p.y, p.psi_r, 0.0, 0.0, 10.0)))


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_controller_refuses_a_non_finite_measurement_naming_the_field(kind):
    """Item 2: a NaN state used to give NaN commands with qp_status 1 and no failed step in the summary."""
    _, ctrl, start = _controller(kind)
    for field in STATE_NAMES:
        with pytest.raises(MeasurementError, match=rf"^measurement {field} = nan is not finite$") as got:
            ctrl.step(Measurement(**{**start, field: math.nan}))
        assert got.value.field == field
    out = ctrl.step(Measurement(**start))  # the refusals left nothing behind
    assert all(math.isfinite(v) for v in out.command.__dict__.values())


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_controller_at_rest_names_v_and_limits_v_min(kind):
    """Item 5: v = 0 used to raise a bare ZeroDivisionError (the model divides by v, eq. 1)."""
    cfg, ctrl, start = _controller(kind)
    v_min = cfg.limits.v_min
    for v in (0.0, -1.0, v_min):
        with pytest.raises(MeasurementError, match=rf"^measurement v = {v:g} m/s: the controller needs "
                                                   rf"v > limits.v_min = {v_min:g} m/s") as got:
            ctrl.step(Measurement(**{**start, "v": v}))
        assert got.value.field == "v"
    ctrl.step(Measurement(**{**start, "v": 1.5 * v_min}))  # above it: a command


class _Sensor:
    """Reports the truth with one field replaced from step ``k_bad`` on."""

    def __init__(self, field, value, k_bad=3):
        self.field, self.value, self.k_bad, self.k = field, value, k_bad, 0

    def reset(self, seed=None):
        self.k = 0

    def read(self, truth):
        self.k += 1
        return Measurement(**{**truth.__dict__, self.field: self.value}) if self.k > self.k_bad else truth


@pytest.mark.parametrize(("field", "value", "status"), (("beta", math.nan, "diverged"), ("v", 0.0, "stalled")))
def test_closed_loop_ends_a_run_whose_measurement_the_controller_refuses(field, value, status):
    """A sensor or an estimator going bad mid-run ends the run (kept so far), as a bad truth does."""
    cfg = load_config()
    path = build_path(cfg.path)
    loop = ClosedLoop(build_plant(cfg), build_controller(cfg, path), path, sensor=_Sensor(field, value))
    result = loop.run(1.0)
    assert result.metrics["status"] == status and len(result["t"]) == 3


@pytest.mark.parametrize("kind", ("sideslip-mpc", "rwd-sideslip"))
def test_a_beta_ref_that_looks_like_radians_warns_once_and_is_kept(kind):
    """Item 3: the config's angles are degrees (docs/usage.md); -0.52 (radians meant) is kept, with one warning."""
    sets = [*CONTROLLERS[kind], "controller.beta_ref=-0.52"]
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("default")
        cfg = load_config(None, sets)
        load_config(None, sets)
    units = [w for w in got if issubclass(w.category, DriftlabUnitWarning)]
    assert len(units) == 1 and "controller.beta_ref = -0.52 deg" in str(units[0].message)
    assert "-29.8 deg" in str(units[0].message)  # -0.52 rad, said in degrees
    assert cfg.controller.params.beta_ref == -0.52
    with warnings.catch_warnings():
        warnings.simplefilter("error", DriftlabUnitWarning)
        for beta in (-30.0, 0.0, -1.5, 2.0):
            load_config(None, [*CONTROLLERS[kind], f"controller.beta_ref={beta}"])
