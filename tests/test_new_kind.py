"""A controller kind added from one module (this file) runs through simulate, a sweep, the gym env and save_run,
its columns documented (issue 20 item 4): nothing else in driftlab names it.

The kind: kinematic front steering delta_f = atan(L kappa_r) plus feedback on eq. 4's errors, and a drive torque
proportional to the speed error, all read from the shared reference (driftlab.control.reference). The routes are
checked against each other: the same config gives the same trajectory and metrics through every one of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from driftlab import ActuatorCommand, ControlOutput, Params, param
from driftlab.columns import column_rows, describe
from driftlab.config import config_to_dict, load_config
from driftlab.control import CONTROLLERS
from driftlab.control.reference import Reference
from driftlab.registry import Column
from driftlab.results import read_timeseries, save_run
from driftlab.signals import COMMAND_NAMES, STATE_NAMES
from driftlab.sim import simulate

KIND = "test-kinematic-steer"


@dataclass(frozen=True)
class KinematicSteerParams(Params):
    """Kinematic steering with feedback (a test kind)."""

    SECTION = "controller"

    k_e: float = param(0.05, "rad/m", "steering per metre of lateral error", ge=0)
    k_phi: float = param(0.5, "-", "steering per radian of course error", ge=0)
    k_v: float = param(400.0, "N m s/m", "drive torque per m/s of speed error, each axle", ge=0)


COLUMNS = (Column("delta_ff", "rad", "feed-forward steering atan(L kappa_r) (a test kind)"),
           Column("e_d", "m", "lateral error as the controller computed it (eq. 4)"))


class KinematicSteer:
    name = KIND

    def __init__(self, cfg, params: KinematicSteerParams, path):
        self.p, self.T = params, cfg.mpc.T
        self.L = cfg.controller.vehicle.L  # belief
        self.reference = Reference.of(cfg, path)
        self.reset()

    def reset(self) -> None:
        self.s = 0.0

    def step(self, meas) -> ControlOutput:
        ref = self.reference.at(meas, self.s)
        self.s = ref.s
        ff = math.atan(self.L * ref.kappa_r)
        delta = ff - self.p.k_e * ref.e_d - self.p.k_phi * ref.e_phi
        torque = -self.p.k_v * (meas.v - ref.v_r)
        return ControlOutput(ActuatorCommand(delta, 0.0, torque, torque), None, {"delta_ff": ff, "e_d": ref.e_d})

    def summary(self) -> dict:
        return {}


@pytest.fixture(scope="module")
def kind():
    CONTROLLERS.register(KIND, KinematicSteerParams, doc="kinematic steering (a test kind)", columns=COLUMNS,
                         sections=("mpc", "scenario"))(lambda cfg, params, path: KinematicSteer(cfg, params, path))
    try:
        yield KIND
    finally:
        CONTROLLERS.unregister(KIND)


def config(kind, *sets):
    return load_config(None, [f'controller.kind="{kind}"', "scenario.duration=4", *sets])


def test_simulate_and_save_run_with_its_columns_documented(kind, tmp_path):
    cfg = config(kind)
    r = simulate(cfg, progress=False, prediction_times=())
    assert r.metrics["status"] == "ok" and r.metrics["controller"] == KIND
    assert r.metrics["max_abs_lateral_error"] < 1.0  # it follows circle30
    assert describe("delta_ff") == ("rad", f"controller {KIND}", COLUMNS[0].meaning)
    assert all(describe(c) is not None for c in r.columns)
    assert any(row[0] == "delta_ff" and KIND in row[2] for row in column_rows())  # docs/columns.md's generator
    # at the circle's constant curvature the feed-forward is atan(L / R)
    np.testing.assert_allclose(r["delta_ff"], math.atan(cfg.controller.vehicle.L / 30.0), rtol=1e-12)
    out = save_run(tmp_path / "run", r, plots=False)
    saved = read_timeseries(out / "timeseries.csv")
    np.testing.assert_allclose(saved["delta_ff"], r["delta_ff"], rtol=1e-9)  # the CSV keeps 10 digits
    assert load_config(out / "config.toml").controller.kind == KIND


def test_a_sweep_over_its_own_parameter(kind):
    from driftlab import sweep

    base = config_to_dict(config(kind))
    rows, _ = sweep.sweep(base, [{}, {"controller.k_e": 0.1}], jobs=1)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    alone = simulate(config(kind), progress=False, prediction_times=()).metrics
    assert rows[0]["max_abs_lateral_error"] == alone["max_abs_lateral_error"]  # the sweep runs the same loop
    assert rows[1]["max_abs_lateral_error"] != alone["max_abs_lateral_error"]


def test_the_gym_env_runs_it_as_a_policy(kind):
    gym = pytest.importorskip("gymnasium")  # noqa: F841 - the [gym] extra
    from driftlab.errors import DriftlabInputError
    from driftlab.gym import ControllerPolicy, DriftEnv
    from driftlab.sim import build_loop

    cfg = config(kind)
    env = DriftEnv(config=cfg, action_mode="actuators")
    policy = ControllerPolicy(env)
    obs, info = env.reset(seed=0)
    got = []
    for _ in range(40):
        obs, _, terminated, truncated, info = env.step(policy(obs, info))
        got.append([info[n] for n in (*STATE_NAMES, *COMMAND_NAMES)])
        assert not terminated
    assert policy.clipped == 0
    loop = build_loop(cfg)
    loop.reset()
    ref = [[row[n] for n in (*STATE_NAMES, *COMMAND_NAMES)] for row in (loop.step() for _ in range(40))]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)  # the env's trajectory is the loop's
    with pytest.raises(DriftlabInputError, match="asks for no body forces"):  # it commands actuators only
        ControllerPolicy(DriftEnv(config=cfg, action_mode="forces"))(obs, info)
