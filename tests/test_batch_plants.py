"""Batched plants: each car of a batch follows the single plant of its own parameters bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.plants import build_plant
from driftlab.plants.batch import BatchPlant
from driftlab.signals import ActuatorCommand, Measurement

CARS = ({"mu": 1.0}, {"mu": 0.6, "m": 1500.0}, {"mu": 0.8, "Iz": 2500.0, "a": 1.3},
        {"mu": 1.1, "r": 0.33, "drivetrain": "rwd-fws"})


def configs(kind: str, **plant):
    base = load_config(None, [f"plant.{k}={v}" for k, v in plant.items()], parts={"plant": {"kind": kind}})
    return [base.replace(vehicle=dataclasses.replace(base.vehicle, **car)) for car in CARS]


def commands(rng, n):
    return rng.uniform(-1.0, 1.0, (n, 4)) * (0.4, 0.4, 1500.0, 1500.0)


@pytest.mark.parametrize("kind,plant", [("nominal", {}), ("double-track", {}),
                                        ("double-track", {"tire_relaxation": "true"}),
                                        ("double-track", {"tire": '"section"'})])
def test_each_car_of_a_batch_is_its_single_plant_bit_for_bit(kind, plant):
    cfgs = configs(kind, **plant)
    singles = [build_plant(c) for c in cfgs]
    starts = [Measurement(0.0, 0.0, 0.1 * i, 0.05 * i, 0.1, 8.0 + 2 * i) for i in range(len(cfgs))]
    for p, s in zip(singles, starts):
        p.reset(s)
    batch = BatchPlant.build(cfgs)
    for i, p in enumerate(singles):
        batch.load(i, p, batch.mask[i])
    rng = np.random.default_rng(3)
    for k in range(30):
        U = commands(rng, len(cfgs))
        active = np.array([True, k % 3 != 0, True, True])  # a paused car keeps its state
        duration = 0.05 if k % 5 else 0.0503  # a step with a remainder (double-track: the rest step)
        bad = batch.advance(U, duration, active)
        assert not bad.any()
        for i, p in enumerate(singles):
            if active[i]:
                p.advance(ActuatorCommand(*U[i]), duration)
            ref = np.array(p.batch_row()[0])
            assert np.array_equal(batch.states[i], ref), (k, i)
            m = p.measure()
            assert np.array_equal(batch.measure()[i], (m.x, m.y, m.psi, m.beta, m.omega, m.v))


def test_the_batch_differs_per_car_and_a_missing_actuator_gets_zero():
    cfgs = configs("nominal")
    batch = BatchPlant.build(cfgs)
    assert batch.mask[3].tolist() == [True, False, False, True]  # rwd-fws: front steer, rear drive
    for i in range(len(cfgs)):
        batch.states[i] = (0.0, 0.0, 0.0, 0.0, 0.0, 10.0)
    U = np.tile((0.1, 0.05, 400.0, 400.0), (len(cfgs), 1))
    batch.advance(U, 0.5)
    assert len({tuple(s) for s in batch.states}) == len(cfgs)  # each car its own parameters
    alone = build_plant(cfgs[3].replace(vehicle=dataclasses.replace(cfgs[3].vehicle, drivetrain="4wd-4ws")))
    alone.reset(Measurement(0.0, 0.0, 0.0, 0.0, 0.0, 10.0))
    alone.advance(ActuatorCommand(0.1, 0.0, 0.0, 400.0), 0.5)
    assert np.array_equal(batch.states[3], alone.batch_row()[0])


def test_a_double_track_car_that_leaves_the_reals_is_flagged():
    cfgs = configs("double-track")[:2]
    batch = BatchPlant.build(cfgs)
    for i in range(2):
        batch.states[i, 3] = 10.0  # v_x
        batch.states[i, 6:10] = 10.0 / cfgs[i].vehicle.r
    batch.states[1, 3] = np.nan
    bad = batch.advance(np.zeros((2, 4)), 0.05)
    assert bad.tolist() == [False, True]
