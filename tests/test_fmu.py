"""FMU export (extra [fmu]): fmpy validates both model descriptions, and the two FMUs coupled step by step
reproduce the in-process closed loop's circle30 run on the double-track plant."""

from __future__ import annotations

import dataclasses
import importlib
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from driftlab.config import load_config
from driftlab.errors import DriftlabInputError
from driftlab.errors import MissingExtraError
from driftlab.fmu import export_fmu
from driftlab.fmu.master import COLUMNS, FmuSlave, run_coupled
from driftlab.signals import AXLE_FORCE_NAMES, COMMAND_NAMES, STATE_NAMES
from driftlab.sim import build_loop

STEPS = 60  # 3 s of circle30 at mpc.T = 0.05 s


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    cfg = load_config(None, ['plant.kind="double-track"'])
    return cfg, export_fmu("controller", cfg, out), export_fmu("plant", cfg, out)


def _in_process(sets):
    cfg = load_config(None, ['plant.kind="double-track"', *sets])
    return build_loop(cfg).run(STEPS * cfg.mpc.T)


def _assert_same(got, ref):
    assert len(ref["t"]) == STEPS and ref.metrics["status"] == "ok"
    for name in COLUMNS:
        np.testing.assert_allclose(got[name], ref[name], rtol=0, atol=1e-9, err_msg=name)


def test_model_descriptions_validate(fmus):
    _, controller, plant = fmus
    assert validate_fmu(str(controller)) == []
    assert validate_fmu(str(plant)) == []
    import fmpy

    md_c = fmpy.read_model_description(str(controller), validate=True)
    md_p = fmpy.read_model_description(str(plant), validate=True)
    io = lambda md, c: tuple(v.name for v in md.modelVariables if v.causality == c)  # noqa: E731
    assert io(md_c, "input") == STATE_NAMES and io(md_c, "output") == COMMAND_NAMES
    assert io(md_p, "input") == COMMAND_NAMES and io(md_p, "output") == STATE_NAMES + AXLE_FORCE_NAMES
    params_c = {v.name: v for v in md_c.modelVariables if v.causality == "parameter"}
    assert params_c["controller.vehicle.mu"].start == "1.0" and params_c["mpc.Q[4]"].start == "7500.0"
    assert params_c["path.radius"].start == "30.0"
    assert md_c.coSimulation.canHandleVariableCommunicationStepSize is False
    assert md_c.defaultExperiment.stepSize == "0.05"
    # the kinds: FMI 2.0 has no structural parameter; a constant is local (or output), never a parameter (docs/fmu.md)
    kinds = {v.name: (v.causality, v.variability) for md in (md_c, md_p) for v in md.modelVariables
             if v.name in ("path.kind", "controller.kind", "plant.kind")}
    assert kinds == dict.fromkeys(("path.kind", "controller.kind", "plant.kind"), ("local", "constant"))


def test_coupled_fmus_match_in_process_loop(fmus, tmp_path):
    cfg, controller, plant = fmus
    got = run_coupled(controller, plant, STEPS, cfg.mpc.T, unzip_dir=tmp_path)
    ref = _in_process([])
    _assert_same(got, ref)
    assert np.ptp(ref["psi"]) > 0.5 and np.abs(ref["delta_r"]).max() > 1e-3  # a real run: it turned, steering


def test_parameters_reach_truth_and_belief(fmus, tmp_path):
    """The plant FMU's vehicle.mu is the road, the controller FMU's controller.vehicle.mu its belief."""
    cfg, controller, plant = fmus
    got = run_coupled(controller, plant, STEPS, cfg.mpc.T, controller_parameters={"controller.vehicle.mu": 0.9},
                      plant_parameters={"vehicle.mu": 0.7}, unzip_dir=tmp_path)
    ref = _in_process(["vehicle.mu=0.7", "controller.vehicle.mu=0.9"])
    _assert_same(got, ref)
    assert np.abs(got["x"] - _in_process([])["x"]).max() > 1e-3  # the mismatch changed the run


def test_fmpy_simulates_each_fmu_alone(fmus):
    """fmpy's own master, one FMU with constant inputs, against the in-process object."""
    import fmpy

    from driftlab.control import build_controller
    from driftlab.paths import build_path
    from driftlab.plants import build_plant
    from driftlab.signals import ActuatorCommand, Measurement

    cfg, controller, plant = fmus
    command = {"delta_f": 0.05, "delta_r": -0.02, "torque_f": 300.0, "torque_r": 500.0}
    got = fmpy.simulate_fmu(str(plant), stop_time=1.0, start_values=command, output=list(STATE_NAMES))
    ref = build_plant(cfg)
    start = build_path(cfg.path).point(0.0)
    ref.reset(Measurement(start.x, start.y, start.psi_r, 0.0, 0.0, cfg.scenario.v_ref))
    for _ in range(20):
        ref.advance(ActuatorCommand(**command), cfg.mpc.T)
    assert [got[n][-1] for n in STATE_NAMES] == list(dataclasses.astuple(ref.measure()))

    meas = {"x": 1.0, "y": 0.2, "psi": 0.05, "beta": -0.1, "omega": 0.3, "v": 9.5}
    got = fmpy.simulate_fmu(str(controller), stop_time=0.5, start_values=meas, output=list(COMMAND_NAMES))
    ctrl = build_controller(cfg, build_path(cfg.path))
    for _ in range(10):
        cmd = ctrl.step(Measurement(**meas)).command
    assert [got[n][-1] for n in COMMAND_NAMES] == list(dataclasses.astuple(cmd))


def test_plant_fmu_ships_a_user_tir_file(tmp_path):
    import fmpy

    from driftlab.paths import build_path
    from driftlab.plants import build_plant
    from driftlab.signals import ActuatorCommand, Measurement
    from driftlab.tires.tir import shipped_tir_path

    text = Path(shipped_tir_path()).read_text(encoding="latin-1")
    assert "PDX1                     = 1.09 " in text
    text = text.replace("PDX1                     = 1.09 ", "PDX1                     = 0.80 ")  # less grip
    user_tir = tmp_path / "my_tire.tir"
    user_tir.write_text(text, encoding="latin-1")
    cfg = load_config(None, ['plant.kind="double-track"', f'plant.tir_file="{user_tir}"', "plant.tire_scale_mu_y=0.9"])
    fmu = export_fmu("plant", cfg, tmp_path / "out")
    user_tir.unlink()  # the FMU must not need it any more
    md = fmpy.read_model_description(str(fmu))
    assert {v.name: v.start for v in md.modelVariables}["plant.tir_file"] == "driftlab_tire.tir"
    got = fmpy.simulate_fmu(str(fmu), stop_time=0.5, start_values={"torque_f": 300.0}, output=list(STATE_NAMES))
    user_tir.write_text(text, encoding="latin-1")
    ref = build_plant(cfg)
    start = build_path(cfg.path).point(0.0)
    ref.reset(Measurement(start.x, start.y, start.psi_r, 0.0, 0.0, cfg.scenario.v_ref))
    for _ in range(10):
        ref.advance(ActuatorCommand(0.0, 0.0, 300.0, 0.0), cfg.mpc.T)
    assert [got[n][-1] for n in STATE_NAMES] == list(dataclasses.astuple(ref.measure()))
    shipped = build_plant(load_config(None, ['plant.kind="double-track"', "plant.tire_scale_mu_y=0.9"]))
    shipped.reset(Measurement(start.x, start.y, start.psi_r, 0.0, 0.0, cfg.scenario.v_ref))
    for _ in range(10):
        shipped.advance(ActuatorCommand(0.0, 0.0, 300.0, 0.0), cfg.mpc.T)
    assert shipped.measure().v != ref.measure().v  # the user's tire is the one that ran


def test_jacobi_master_is_one_step_of_actuator_delay(fmus, tmp_path):
    cfg, controller, plant = fmus
    got = run_coupled(controller, plant, STEPS, cfg.mpc.T, unzip_dir=tmp_path, order="jacobi")
    _assert_same(got, _in_process(["measurement.actuator_delay_steps=1"]))


def test_controller_refuses_another_step_size(fmus, tmp_path):
    cfg, controller, _ = fmus
    slave = FmuSlave(controller, "c", unzip_dir=tmp_path)
    try:
        with pytest.raises(FMICallException):
            slave.do_step(0.0, 2 * cfg.mpc.T)
        assert any("mpc.T = 0.05" in m for m in slave.messages)
    finally:
        slave.close()


def test_bad_parameter_is_logged_and_the_fmu_does_not_step(fmus, tmp_path):
    cfg, controller, _ = fmus
    logged = []
    slave = FmuSlave(controller, "c", {"mpc.Nc": 99}, unzip_dir=tmp_path, log=lambda s, m: logged.append((s, m)))
    try:
        assert (3, "driftlab: mpc.Nc = 99 must not exceed mpc.Np = 30") in logged  # status 3: fmi2Error
        with pytest.raises(FMICallException):
            slave.do_step(0.0, cfg.mpc.T)
        assert "mpc.Nc = 99 must not exceed mpc.Np = 30 (the FMU cannot step)" in logged[-1][1]
    finally:
        slave.close()


def test_a_parameter_set_after_initialization_is_refused(fmus, tmp_path):
    """FMI 2.0: a parameter of variability "fixed" is set in initialization mode only (trial 3: vehicle.mu = 0.3 set
    after exitInitializationMode read back 0.3 while the run kept mu 1.0)."""
    cfg, _, plant = fmus
    logged = []
    slave = FmuSlave(plant, "p", unzip_dir=tmp_path, log=lambda s, m: logged.append((s, m)))
    try:
        slave.set("vehicle.mu", 0.3)
        assert logged[-1][0] == 3 and "vehicle.mu = 0.3 set after initialization; refused" in logged[-1][1]
        assert slave.get_reals(["vehicle.mu"]) == [cfg.vehicle.mu]  # the value in use
        with pytest.raises(FMICallException):
            slave.do_step(0.0, cfg.mpc.T)
    finally:
        slave.close()


def test_missing_pythonfmu_is_one_clear_error(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pythonfmu", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'driftlab\[fmu\]'"):
        export_fmu("plant", load_config(None), tmp_path)


def test_export_fmu_command(tmp_path, capsys):
    from driftlab.cli import main

    assert main(["export-fmu", "plant", "--out", str(tmp_path), "--set", "vehicle.mu=0.8"]) == 0
    md = importlib.import_module("fmpy").read_model_description(str(tmp_path / "DriftlabPlant.fmu"))
    starts = {v.name: v.start for v in md.modelVariables}
    assert starts["vehicle.mu"] == "0.8" and starts["plant.kind"] == "double-track"
    assert main(["export-fmu", "wing", "--out", str(tmp_path)]) == 2
    assert "invalid choice: 'wing'" in capsys.readouterr().err
    file = tmp_path / "a_file"
    file.write_text("")
    with pytest.raises(DriftlabInputError, match="a file is in the way"):
        export_fmu("plant", load_config(None), file)


C_HOST = r"""
/* A bare C co-simulation host: no Python of its own (what CarSim, CarMaker or Simulink are to the FMU). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2FunctionTypes.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    printf("log %s\n", m);
}
#define LOAD(f) fmi2##f##TYPE *f = (fmi2##f##TYPE *)dlsym(h, "fmi2" #f); if (!f) return 2;
int main(int argc, char **argv) {  /* argv: binary, resources URI, 4 input refs, 6 output refs */
    void *h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!h) { printf("dlopen: %s\n", dlerror()); return 1; }
    LOAD(Instantiate) LOAD(SetupExperiment) LOAD(EnterInitializationMode) LOAD(ExitInitializationMode)
    LOAD(DoStep) LOAD(GetReal) LOAD(SetReal) LOAD(Terminate) LOAD(FreeInstance)
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = Instantiate("plant", fmi2CoSimulation, "", argv[2], &cb, fmi2False, fmi2True);
    if (!c || SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0) || EnterInitializationMode(c)
        || ExitInitializationMode(c)) { printf("initialization failed\n"); return 1; }
    fmi2ValueReference in[4], out[6];
    for (int i = 0; i < 4; i++) in[i] = atoi(argv[3 + i]);
    for (int i = 0; i < 6; i++) out[i] = atoi(argv[7 + i]);
    fmi2Real cmd[4] = {0.05, 0.0, 200.0, 200.0}, st[6];
    for (int k = 0; k < 20; k++) {
        SetReal(c, in, 4, cmd);
        if (DoStep(c, k * 0.05, 0.05, fmi2True) != fmi2OK) { printf("doStep failed\n"); return 1; }
    }
    GetReal(c, out, 6, st);
    for (int i = 0; i < 6; i++) printf("%.17g\n", st[i]);
    Terminate(c);
    FreeInstance(c);
    return 0;
}
"""


@pytest.mark.skipif(not __import__("os").environ.get("DRIFTLAB_FMU_C_HOST"),
                    reason="on demand (DRIFTLAB_FMU_C_HOST=1): compiles a C host; it segfaulted in 1 of 3 runs "
                           "before the exit-crash patch, 3 of 3 clean after (docs/fmu.md)")
def test_plant_fmu_in_a_c_host(fmus, tmp_path):
    """docs/fmu.md's host requirements, checked: libpython loaded (LD_PRELOAD), driftlab on PYTHONPATH."""
    import os
    import shutil
    import subprocess
    import sysconfig
    import zipfile
    from pathlib import Path

    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    libpython = Path(sysconfig.get_config_var("LIBDIR") or "", sysconfig.get_config_var("INSTSONAME") or "")
    if cc is None or not sysconfig.get_config_var("Py_ENABLE_SHARED") or not libpython.is_file():
        pytest.skip("needs a C compiler and a shared libpython")
    cfg, _, plant = fmus
    with zipfile.ZipFile(plant) as z:
        z.extractall(tmp_path / "plant")
    (tmp_path / "host.c").write_text(C_HOST)
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-I", str(headers), str(tmp_path / "host.c"), "-o", str(tmp_path / "host"), "-ldl"], check=True)
    md = fmpy.read_model_description(str(plant))
    vr = {v.name: str(v.valueReference) for v in md.modelVariables}
    argv = [str(tmp_path / "host"), str(tmp_path / "plant/binaries/linux64/DriftlabPlant.so"),
            (tmp_path / "plant/resources").as_uri(), *(vr[n] for n in COMMAND_NAMES), *(vr[n] for n in STATE_NAMES)]
    # the interpreter pythonfmu starts in the host has no venv: it is given driftlab's import path
    import driftlab

    paths = [str(Path(driftlab.__file__).parents[1]), *(p for p in sys.path if p)]  # this driftlab first
    env = {**os.environ, "LD_PRELOAD": str(libpython), "PYTHONPATH": os.pathsep.join(paths)}
    run = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    got = [float(line) for line in run.stdout.split()[-6:]]

    from driftlab.paths import build_path
    from driftlab.plants import build_plant
    from driftlab.signals import ActuatorCommand, Measurement

    ref = build_plant(cfg)
    start = build_path(cfg.path).point(0.0)
    ref.reset(Measurement(start.x, start.y, start.psi_r, 0.0, 0.0, cfg.scenario.v_ref))
    for _ in range(20):
        ref.advance(ActuatorCommand(0.05, 0.0, 200.0, 200.0), 0.05)
    m = ref.measure()
    assert got == [m.x, m.y, m.psi, m.beta, m.omega, m.v]
    # without libpython the binary does not load: the first thing docs/fmu.md tells a host
    env.pop("LD_PRELOAD")
    bare = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=60)
    assert bare.returncode == 1 and "undefined symbol" in bare.stdout


def test_export_replaces_an_fmu_only_with_overwrite(tmp_path):
    pytest.importorskip("pythonfmu")
    from driftlab.config import load_config
    from driftlab.errors import DriftlabInputError
    from driftlab.fmu import export_fmu

    fmu = export_fmu("plant", load_config(None), tmp_path)
    before = fmu.read_bytes()
    with pytest.raises(DriftlabInputError, match="already holds DriftlabPlant.fmu; pass --overwrite"):
        export_fmu("plant", load_config(None), tmp_path)
    assert fmu.read_bytes() == before
    assert export_fmu("plant", load_config(None), tmp_path, overwrite=True) == fmu
    assert sorted(p.name for p in tmp_path.iterdir()) == ["DriftlabPlant.fmu"]  # no temporary left


HOST = """import sys, fmpy
rows = fmpy.simulate_fmu(sys.argv[1], stop_time=1.0)
print(len(rows))
"""


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_fmus_exit_clean_in_fresh_interpreters(fmus, tmp_path):
    """Issue 21 row 1: a plain fmpy host, one fresh interpreter per run, ended with exit status 0 and all its rows.

    Unpatched, pythonfmu's binary corrupted the heap at exit (docs/fmu.md): "corrupted double-linked list",
    exit 134, in 4 of 8 runs of the plant FMU here; each FMU runs in 3 interpreters at once."""
    import os
    import subprocess
    import zipfile

    from driftlab.fmu import FINALIZER, _elf_symbol_offset

    _, controller, plant = fmus
    for fmu in (controller, plant):
        with zipfile.ZipFile(fmu) as z:
            so = z.read(f"binaries/linux64/{fmu.stem}.so")
        assert so[_elf_symbol_offset(so, FINALIZER)] == 0xC3  # the destructor returns at once
    import driftlab

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(driftlab.__file__).parents[1]), *sys.path])}
    runs = [(fmu, subprocess.Popen([sys.executable, "-c", HOST, str(fmu)], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path))
            for fmu in (controller, plant) for _ in range(3)]
    for fmu, p in runs:
        out, err = p.communicate(timeout=300)
        assert (p.returncode, out.split()[-1:]) == (0, ["21"]), f"{fmu.name}: exit {p.returncode}\n{out}{err}"


def test_exit_crash_patch_is_one_byte_of_that_function():
    """The patch changes only the first byte of the exported destructor function, and only once."""
    import pythonfmu

    from driftlab.fmu import FINALIZER, _elf_symbol_offset, patch_exit_crash

    raw = (Path(pythonfmu.__file__).parent / "resources/binaries/linux64/libpythonfmu-export.so").read_bytes()
    at = _elf_symbol_offset(raw, FINALIZER)
    patched = patch_exit_crash(raw)
    assert raw[at] != 0xC3 and patched[at] == 0xC3 and len(patched) == len(raw)
    assert sum(a != b for a, b in zip(raw, patched)) == 1
    assert patch_exit_crash(patched) == patched and patch_exit_crash(b"not an ELF file") == b"not an ELF file"


def test_controller_starts_at_the_paths_start_and_refuses_rest(fmus, tmp_path):
    """Issue 21 row 2: the controller FMU's default inputs are the loop's start (the path's start at v_ref), so
    fmpy's default run is the in-process controller's; v = 0 is a logged error naming the input, not a bare
    ZeroDivisionError."""
    import fmpy

    from driftlab.control import build_controller
    from driftlab.paths import build_path
    from driftlab.signals import Measurement

    cfg, controller, _ = fmus
    got = fmpy.simulate_fmu(str(controller), stop_time=0.5, output=list(COMMAND_NAMES))
    start = build_path(cfg.path).point(0.0)
    meas = Measurement(start.x, start.y, start.psi_r, 0.0, 0.0, cfg.scenario.v_ref)
    ctrl = build_controller(cfg, build_path(cfg.path))
    for _ in range(10):
        cmd = ctrl.step(meas).command
    assert len(got) == 11 and [got[n][-1] for n in COMMAND_NAMES] == list(dataclasses.astuple(cmd))
    for name, value, needle in (("v", 0.0, "input at t = 0 s: measurement v = 0 m/s: the controller needs v > limits.v_min = 1"),
                                ("omega", float("nan"), "input at t = 0 s: measurement omega = nan is not finite")):
        slave = FmuSlave(controller, "c", unzip_dir=tmp_path / name)
        try:
            slave.set(name, value)
            with pytest.raises(FMICallException):
                slave.do_step(0.0, cfg.mpc.T)
            assert any(needle in m for m in slave.messages), slave.messages
        finally:
            slave.close()


def _fresh_python(code: str, args: list[str], cwd: Path):
    """``code`` run by a fresh interpreter (a host process) that imports this driftlab."""
    import os
    import subprocess

    import driftlab

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(driftlab.__file__).parents[1]), *sys.path])}
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, cwd=cwd,
                          timeout=300)


REFUSED_HOST = """import sys, fmpy
rows = fmpy.simulate_fmu(sys.argv[1], stop_time=0.5, start_values={"v": 0.0})
print("rows", len(rows), rows["time"][-1])
"""


def test_a_refused_input_is_said_under_fmpys_defaults(fmus, tmp_path):
    """Trial 3 item 8: a plain fmpy.simulate_fmu (debug logging off, its default) on v = 0 printed nothing and
    returned 2 rows. pythonfmu 0.7.0 drops the FMU's log unless logging is on, so the refusal is said on the
    host's stderr too (a fresh interpreter, as a host). The run still ends at t = 0 (fmi2Discard with
    fmi2Terminated: pythonfmu's only failure status that does not free the slave, docs/fmu.md)."""
    _, controller, _ = fmus
    p = _fresh_python(REFUSED_HOST, [str(controller)], tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[-3:] == ["rows", "2", "0.0"]
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("driftlab:")]
    assert lines == ["driftlab: input at t = 0 s: measurement v = 0 m/s: the controller needs v > limits.v_min = 1 m/s (a car at "
                     "rest is not drifting; the loop stops there as stalled)"], p.stderr


EXPORT_AFTER_RUN_HOST = """import sys, zipfile, fmpy
from driftlab.config import load_config
from driftlab.fmu import export_fmu
fmpy.simulate_fmu(sys.argv[1], stop_time=0.1)  # before anything imported pythonfmu: the FMU's copy is imported
import pythonfmu
print("copy", "resources" in pythonfmu.__file__)
fmu = export_fmu("controller", load_config(None), sys.argv[2])
names = zipfile.ZipFile(fmu).namelist()
print("binary", "binaries/linux64/DriftlabController.so" in names, "rows", len(fmpy.simulate_fmu(str(fmu), stop_time=0.5)))
"""


def test_export_after_an_fmu_ran_in_the_process(fmus, tmp_path):
    """Trial 3 item 11: export_fmu in a process that had run an FMU with fmpy said "pythonfmu 0.7.0 ships no FMU
    binary for this platform": the FMU's resources carry a pythonfmu copy without binaries, which its module's
    import made the process's pythonfmu. The export builds from the installed package's files now."""
    _, controller, _ = fmus
    p = _fresh_python(EXPORT_AFTER_RUN_HOST, [str(controller), str(tmp_path / "out")], tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[-6:] == ["copy", "True", "binary", "True", "rows", "11"], p.stdout + p.stderr


def test_every_real_variable_has_a_defined_unit(fmus):
    """Issue 21 row 3: every Real of both FMUs carries a unit of <UnitDefinitions>, with the SI exponents of its
    symbol (N m = kg m^2 s^-2; deg = pi/180 rad; '-' is FMI's 1)."""
    import math

    import fmpy

    _, controller, plant = fmus
    for fmu in (controller, plant):
        md = fmpy.read_model_description(str(fmu), validate=True)
        units = {u.name: u for u in md.unitDefinitions}
        reals = {v.name: v.unit for v in md.modelVariables if v.type == "Real"}
        assert reals and all(u in units for u in reals.values()), reals
    md_p = fmpy.read_model_description(str(plant))
    by = {v.name: v.unit for v in md_p.modelVariables}
    units = {u.name: u.baseUnit for u in md_p.unitDefinitions}
    assert by["torque_f"] == "N m" and (units["N m"].kg, units["N m"].m, units["N m"].s) == (1, 2, -2)
    assert by["vehicle.Iz"] == "kg m^2" and by["util_f"] == "1" and by["omega"] == "rad/s"
    md_c = fmpy.read_model_description(str(controller))
    deg = [u.baseUnit for u in md_c.unitDefinitions if u.name.startswith("deg")]
    assert deg and all(math.isclose(b.factor, math.pi / 180) and b.rad == 1 for b in deg)


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_example_refuses_an_fmu_in_the_way_with_one_line(tmp_path):
    """Issue 21 row 3: examples/fmu_cosim.py with an FMU already in --out: exit 2 and one line (was exit 1)."""
    import subprocess

    (tmp_path / "fmus").mkdir()
    (tmp_path / "fmus" / "DriftlabController.fmu").write_bytes(b"")
    example = Path(__file__).resolve().parents[1] / "examples" / "fmu_cosim.py"
    p = subprocess.run([sys.executable, str(example), "--out", str(tmp_path / "fmus")], capture_output=True,
                       text=True, cwd=tmp_path, timeout=300)
    lines = [ln for ln in p.stderr.splitlines() if "compiling kernels" not in ln]
    assert p.returncode == 2 and len(lines) == 1 and "pass --overwrite" in lines[0], p.stderr


def test_export_fmu_plant_keeps_the_configs_plant_and_set(tmp_path, monkeypatch):
    """trial 3: --set plant.dt was lost, an explicit nominal [plant] became double-track, and a double-track key was
    refused as "not of the nominal plant" (the CLI swapped in a fresh double-track table after loading)."""
    import driftlab.fmu
    from driftlab.cli import main

    built = {}
    monkeypatch.setattr(driftlab.fmu, "export_fmu",
                        lambda which, cfg, out, overwrite=False: built.setdefault("cfg", cfg))
    assert main(["export-fmu", "plant", "--out", str(tmp_path), "--set", "plant.dt=0.002",
                 "--set", "plant.torque_max=2000"]) == 0
    assert (built["cfg"].plant.kind, built["cfg"].plant.params.dt) == ("double-track", 0.002)
    assert built.pop("cfg").plant.params.torque_max == 2000
    cfg_file = tmp_path / "nom.toml"
    cfg_file.write_text('[plant]\nkind = "nominal"\ndt = 0.002\n')
    assert main(["export-fmu", "plant", "--out", str(tmp_path), "--config", str(cfg_file)]) == 0
    assert (built["cfg"].plant.kind, built.pop("cfg").plant.params.dt) == ("nominal", 0.002)
    cfg_file.write_text('[plant]\ndt = 0.002\n')  # names no kind: double-track, its dt kept
    assert main(["export-fmu", "plant", "--out", str(tmp_path), "--config", str(cfg_file)]) == 0
    assert (built["cfg"].plant.kind, built.pop("cfg").plant.params.dt) == ("double-track", 0.002)
    assert main(["export-fmu", "plant", "--out", str(tmp_path), "--config", str(cfg_file),
                 "--set", 'plant.kind="nominal"']) == 0
    assert (built["cfg"].plant.kind, built.pop("cfg").plant.params.dt) == ("nominal", 0.002)


def test_nominal_plant_fmu_is_the_nominal_plant(tmp_path):
    fmpy = importlib.import_module("fmpy")
    cfg = load_config(None, ['plant.kind="nominal"', "plant.dt=0.002"])
    md = fmpy.read_model_description(str(export_fmu("plant", cfg, tmp_path)))
    starts = {v.name: v.start for v in md.modelVariables}
    assert (starts["plant.kind"], starts["plant.dt"]) == ("nominal", "0.002") and "tire.B_f" in starts
