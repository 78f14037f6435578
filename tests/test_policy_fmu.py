"""A policy controller's FMU carries its .npz (with trained_on and trained_ranges) in its resources: moved to another
folder with the original file deleted, it gives the in-process policy controller's commands and actions."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")
pytest.importorskip("gymnasium")

import driftlab.gym as dgym  # noqa: E402
from driftlab.config import load_config  # noqa: E402
from driftlab.control import build_controller  # noqa: E402
from driftlab.control.policy import ACTION_COLUMNS, save_policy  # noqa: E402
from driftlab.fmu import export_fmu  # noqa: E402
from driftlab.paths import build_path  # noqa: E402
from driftlab.signals import COMMAND_NAMES, STATE_NAMES, Measurement  # noqa: E402
from driftlab.sim import build_loop  # noqa: E402

SHIPPED = Path(__file__).resolve().parents[1] / "examples" / "policies" / "ppo_circle30.npz"
RESOURCE = "resources/driftlab_policy.npz"


def _sets(file):
    return ['controller.kind="policy"', f'controller.file="{file}"']


def _states(file, steps=40, every=8):
    """Measurements of the policy's own closed loop on circle30 (steps 0, 8, ...): states it meets while drifting."""
    loop = build_loop(load_config(None, _sets(file)))
    loop.reset()
    out = []
    for k in range(steps):
        if k % every == 0:
            out.append([float(v) for v in dataclasses.astuple(loop.plant.measure())])
        loop.step()
    return out


def _in_process(file, states):
    """The in-process policy controller's commands and actions on ``states``, one sample each, in order."""
    cfg = load_config(None, _sets(file))
    ctrl = build_controller(cfg, build_path(cfg.path))
    ctrl.reset()
    outs = [ctrl.step(Measurement(*x)) for x in states]
    commands = [[getattr(o.command, n) for n in COMMAND_NAMES] for o in outs]
    return np.array(commands), np.array([[o.diagnostics[c] for c in ACTION_COLUMNS] for o in outs]), cfg


def _exported_then_orphaned(tmp_path, source):
    """Export the controller FMU of a copy of ``source``, move the FMU to another folder, delete the copy."""
    here = tmp_path / "home"
    here.mkdir()
    file = here / "policy.npz"
    shutil.copyfile(source, file)
    fmu = export_fmu("controller", load_config(None, _sets(file)), here / "out")
    moved = tmp_path / "elsewhere" / fmu.name
    moved.parent.mkdir()
    shutil.move(fmu, moved)
    shutil.rmtree(here)
    return moved


def _actuator_policy(tmp_path):
    env = dgym.DriftEnv(action_mode="actuators")
    rng = np.random.default_rng(5)
    n = env.observation_space.shape[0]
    layers = [(rng.normal(0.0, 0.3, (8, n)), rng.normal(0.0, 0.3, 8)), (rng.normal(0.0, 0.5, (4, 8)), rng.normal(0.0, 0.3, 4))]
    return save_policy(tmp_path / "actuators.npz", layers, env)


def test_the_fmu_carries_the_policy_and_its_training_car(tmp_path):
    import fmpy

    fmu = _exported_then_orphaned(tmp_path, SHIPPED)
    with zipfile.ZipFile(fmu) as z:
        assert z.read(RESOURCE) == SHIPPED.read_bytes()  # trained_on and trained_ranges travel with the weights
    md = fmpy.read_model_description(str(fmu))
    assert {v.name: v.start for v in md.modelVariables}["controller.file"] == "driftlab_policy.npz"


def test_the_orphaned_fmu_gives_the_in_process_commands(tmp_path):
    from driftlab.fmu.master import FmuSlave

    states = _states(SHIPPED)
    commands, _, cfg = _in_process(SHIPPED, states)
    slave = FmuSlave(_exported_then_orphaned(tmp_path, SHIPPED), "c", unzip_dir=tmp_path / "unzipped")
    try:
        got = []
        for k, x in enumerate(states):
            slave.set_reals(STATE_NAMES, x)
            slave.do_step(k * cfg.mpc.T, cfg.mpc.T)
            got.append(slave.get_reals(COMMAND_NAMES))
    finally:
        slave.close()
    np.testing.assert_allclose(np.array(got), commands, rtol=0, atol=1e-9)
    assert np.abs(commands[:, 3]).max() > 10.0  # a real command: it drives


def test_the_fmu_checks_the_car_of_the_policy_it_carries(tmp_path):
    from fmpy.fmi1 import FMICallException

    from driftlab.fmu.master import FmuSlave

    logged = []
    fmu = _exported_then_orphaned(tmp_path, SHIPPED)
    slave = FmuSlave(fmu, "c", {"controller.vehicle.m": 1800.0}, unzip_dir=tmp_path / "u",
                     log=lambda s, m: logged.append(m))
    try:
        assert any("controller.vehicle.m = 1800.0 but the policy was trained on 1600.0" in m for m in logged)
        with pytest.raises(FMICallException):
            slave.do_step(0.0, 0.05)
    finally:
        slave.close()


HOST = """import json, sys
from driftlab.fmu.master import FmuSlave
from driftlab.signals import COMMAND_NAMES, STATE_NAMES
states, T, out = json.loads(sys.argv[2]), float(sys.argv[3]), []
slave = FmuSlave(sys.argv[1], "c")
for k, x in enumerate(states):
    slave.set_reals(STATE_NAMES, x)
    slave.do_step(k * T, T)
    out.append(slave.get_reals(COMMAND_NAMES))
slave.close()
print(json.dumps(out))
"""


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
@pytest.mark.parametrize("which", ["shipped", "actuators"])
def test_a_fresh_interpreter_runs_the_moved_fmu_as_the_in_process_policy(tmp_path, which):
    """fmpy in a new process, the .npz gone: the shipped PPO policy (forces) gives the in-process commands; a policy of
    actuator actions, whose command is its action times the scale, gives the in-process actions themselves."""
    import driftlab

    source = SHIPPED if which == "shipped" else _actuator_policy(tmp_path)
    states = _states(source)
    commands, actions, cfg = _in_process(source, states)
    fmu = _exported_then_orphaned(tmp_path, source)
    if which != "shipped":
        source.unlink()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(driftlab.__file__).parents[1]), *sys.path])}
    r = subprocess.run([sys.executable, "-c", HOST, str(fmu), json.dumps(states), repr(cfg.mpc.T)],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    got = np.array(json.loads(r.stdout.splitlines()[-1]))
    np.testing.assert_allclose(got, commands, rtol=0, atol=1e-9)
    if which == "actuators":
        scale = dgym.DriftEnv(action_mode="actuators").action_scale
        np.testing.assert_allclose(got / scale, actions, rtol=0, atol=1e-9)
        assert np.abs(actions).max() > 0.1


def test_a_controller_fmu_carries_its_waypoint_file(tmp_path):
    """The same mechanism for path.file: a waypoint CSV, deleted after the export, is read from the FMU."""
    import fmpy

    from driftlab.paths import SAMPLE_TRACK

    csv = tmp_path / "track.csv"
    shutil.copyfile(SAMPLE_TRACK, csv)
    cfg = load_config(None, ['path.kind="waypoints"', f'path.file="{csv}"', "scenario.v_ref=8.0"])
    fmu = export_fmu("controller", cfg, tmp_path / "out")
    ctrl = build_controller(cfg, build_path(cfg.path))
    start = build_path(cfg.path).point(0.0)
    meas = {"x": start.x, "y": start.y, "psi": start.psi_r, "beta": 0.0, "omega": 0.0, "v": 8.0}
    for _ in range(3):
        cmd = ctrl.step(Measurement(**meas)).command
    csv.unlink()
    got = fmpy.simulate_fmu(str(fmu), stop_time=0.15, start_values=meas, output=list(COMMAND_NAMES))
    assert [got[n][-1] for n in COMMAND_NAMES] == list(dataclasses.astuple(cmd))
