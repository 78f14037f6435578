"""The env's construction arguments (trial 3): each bad value is one DriftlabInputError line naming the argument and
the value, the same through ``gymnasium.make``/``make_vec`` (Gymnasium passes a ValueError on unwrapped) as from
``DriftEnv``/``DriftVectorEnv`` directly; the vector env's checks are the single env's (its template)."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import driftlab.gym as dgym
from driftlab.errors import DriftlabInputError
from driftlab.gym_vector import DriftVectorEnv

NAN = float("nan")


def _refused(match: str, **kwargs) -> None:
    """Refused in one line by every way of building the env: the single env, make, the vector env, make_vec."""
    makers = (lambda: dgym.DriftEnv(**kwargs), lambda: gymnasium.make("driftlab/Drift-v0", **kwargs),
              lambda: DriftVectorEnv(num_envs=2, **kwargs),
              lambda: gymnasium.make_vec("driftlab/Drift-v0", num_envs=2, vectorization_mode="vector_entry_point",
                                         **kwargs))
    for make in makers:
        with pytest.raises(DriftlabInputError, match=match) as exc:
            make()
        assert type(exc.value) is DriftlabInputError and "\n" not in str(exc.value)


ACT = {"action_mode": "actuators"}


@pytest.mark.parametrize("value, match", [
    (2000, r"torque_limit must be a \(front, rear\) pair .*one number is not taken for both axles.*got 2000$"),
    ((2000,), r"torque_limit must be a \(front, rear\) pair .*got \(2000,\): 1 value$"),
    ((-5, -5), r"torque_limit must be a \(front, rear\) pair of axle torques > 0.*got \(-5, -5\) \(front -5\)"),
    ((1.0, 0), r"torque_limit .*got \(1.0, 0\) \(rear 0\)"),
    ((0, 0), r"torque_limit .*> 0.*got \(0, 0\)"),
    ((NAN, 1.0), r"torque_limit front must be a finite number \(N m\), got nan"),
    (("a", 1.0), r"torque_limit front must be a finite number \(N m\), got 'a'"),
])
def test_torque_limit_is_a_pair_of_finite_torques_above_zero(value, match):
    _refused(match, **ACT, torque_limit=value)


def test_a_torque_limit_scales_the_torque_actions_with_its_sign():
    env = dgym.DriftEnv(**ACT, torque_limit=(2000, 1000.0))
    assert tuple(env.action_scale[2:]) == (2000.0, 1000.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.0, 0.0, 0.5, 1.0]))
    assert (info["torque_f"], info["torque_r"]) == (1000.0, 1000.0)  # action times the limit, forward


@pytest.mark.parametrize("value, match", [(0, r"episode_seconds must be > 0 s, got 0$"),
                                          (0.0, r"episode_seconds must be > 0 s, got 0.0$"),
                                          (-1, r"episode_seconds must be > 0 s, got -1$"),
                                          (NAN, r"episode_seconds must be a finite number \(s\), got nan$"),
                                          ("80", r"episode_seconds must be a finite number \(s\), got '80'$")])
def test_episode_seconds_zero_is_refused_not_the_default(value, match):
    _refused(match, episode_seconds=value)


def test_episode_seconds_none_is_the_paths_default():
    env = dgym.DriftEnv()
    assert env.max_steps == round(80.0 / env.T)  # circle30: 80 s
    assert dgym.DriftEnv(episode_seconds=0.5).max_steps == 10


@pytest.mark.parametrize("value, match", [
    ("x", r"beta_ref must be a finite number \(rad\), got 'x'$"),
    (NAN, r"beta_ref must be a finite number \(rad\), got nan$"),
    (None, r"beta_ref must be a finite number \(rad\), got None$"),
    (100.0, r"beta_ref = 100.0 rad \(5730 deg\) is past the run limit limits.beta_max = 80 deg"),
    (30, r"beta_ref = 30 rad \(1719 deg\) is past .*beta_ref is in radians.*if degrees were meant: beta_ref=0.5236\)$"),
    (-0.6, r"beta_ref = -0.6 rad: the drift target is a magnitude"),
])
def test_beta_ref_is_a_finite_angle_in_radians_inside_the_run_limit(value, match):
    _refused(match, beta_ref=value)


def test_beta_ref_in_radians_is_the_rewards_target():
    env = dgym.DriftEnv(beta_ref=math.radians(30))
    assert env.beta_target(10.0, 1 / 30) == pytest.approx(-math.radians(30))
    assert dgym.DriftEnv(beta_ref=0).beta_target(10.0, 1 / 30) == 0.0  # a grip target is allowed
    # the run limit is the env's own: a wider limit admits a wider target
    assert dgym.DriftEnv(beta_ref=1.5, overrides=["limits.beta_max=89"]).beta_ref == 1.5


@pytest.mark.parametrize("kwargs, match", [
    ({"termination_penalty": NAN}, r"termination_penalty must be a finite number, got nan$"),
    ({"termination_penalty": "big"}, r"termination_penalty must be a finite number, got 'big'$"),
    ({"preview": (0, -5)}, r"preview = \(0, -5\): -5 m is behind the car; .* >= 0 m$"),
    ({"preview": (0, NAN)}, r"preview must be a finite number \(m\), got nan$"),
    ({"preview": 5.0}, r"preview must be a sequence of distances ahead, m, got 5.0$"),
])
def test_penalty_and_preview_are_finite_and_the_preview_ahead(kwargs, match):
    _refused(match, **kwargs)


def test_a_finite_penalty_is_the_losing_steps_reward_addend():
    env = dgym.DriftEnv(termination_penalty=-3, preview=(0, 7.5))
    assert env.termination_penalty == -3.0 and env.obs_names[6:8] == ("kappa_0m", "kappa_7.5m")
