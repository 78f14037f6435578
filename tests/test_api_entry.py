"""Trial 3, item 10: the library's entry points given the wrong kind of thing say what to call instead."""

from __future__ import annotations

import pytest

import driftlab
from driftlab.errors import DriftlabInputError


@pytest.mark.parametrize(("given", "needle"), (
    ({"vehicle": {"mu": 0.7}}, "got dict: driftlab.load_config(that_dict) reads a dict of tables"),
    ("circle30", "got str: a path preset is a part of the config: driftlab.load_config(parts={'path': "),
    (None, "got NoneType"),
))
def test_simulate_and_build_loop_need_a_config(given, needle):
    for call, who in ((driftlab.simulate, "simulate"), (driftlab.build_loop, "build_loop")):
        with pytest.raises(DriftlabInputError) as got:
            call(given)
        msg = str(got.value)
        assert msg.startswith(f"{who} needs a Config (driftlab.load_config), ") and needle in msg and "\n" not in msg


def test_the_hints_of_the_message_work_as_written():
    """What the message says to call gives the Config the user meant (the dict, the preset)."""
    from driftlab.paths import table_for

    cfg = driftlab.load_config({"vehicle": {"mu": 0.7}})
    assert cfg.vehicle.mu == 0.7
    fig8 = driftlab.load_config(parts={"path": table_for("figure8")})
    assert fig8.path.kind == "figure8"


def test_env_render_says_there_is_no_render_mode():
    pytest.importorskip("gymnasium")
    from driftlab.gym import DriftEnv
    from driftlab.gym_vector import DriftVectorEnv

    for env in (DriftEnv(), DriftVectorEnv(num_envs=2)):
        assert env.metadata["render_modes"] == []
        with pytest.raises(NotImplementedError, match="no render mode"):
            env.render()
