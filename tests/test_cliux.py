"""The second new-user trial's CLI and log defects (a rwd-fws coupe with a Fiala tyre, a 1/8-scale car): the log
holds what the plant applied, and each note or refusal is one line that says what it means."""

from __future__ import annotations

import numpy as np
import pytest
from cli_helpers import cli, one_line

from driftlab import ClosedLoop, build_controller, build_path, build_plant, load_config
from driftlab.drivetrain import DRIVETRAINS, DrivetrainPlant

class Spy:
    """A plant that records every command it integrates (what it applied), everything else the wrapped plant's."""

    def __init__(self, plant):
        self._plant, self.got = plant, []

    def advance(self, command, duration):
        self.got.append(command)
        self._plant.advance(command, duration)

    def __getattr__(self, name):
        return getattr(self._plant, name)


# ---------------------------------------------------------------- fix 1: the log's command is what the plant applied
def test_the_logged_command_is_what_a_truth_without_the_actuators_integrated():
    cfg = load_config(None, ["path.radius=20"])  # 4wd-4ws belief; the truth below lacks rear steer and front drive
    path = build_path(cfg.path)
    spy = Spy(build_plant(cfg))
    r = ClosedLoop(DrivetrainPlant(spy, DRIVETRAINS["rwd-fws"]), build_controller(cfg, path), path).run(1.0)
    for k, name in enumerate(("delta_f", "delta_r", "torque_f", "torque_r")):
        np.testing.assert_array_equal(r[name], [getattr(c, name) for c in spy.got], err_msg=name)
    np.testing.assert_array_equal(r["delta_r"], 0.0)
    np.testing.assert_array_equal(r["torque_f"], 0.0)
    assert np.abs(r["delta_f"]).max() > 0 and np.abs(r["torque_r"]).max() > 0  # the actuators it has were used


def test_a_drivetrain_mismatch_is_one_note(tmp_path, capsys):
    rc, out, err = cli(capsys, ["run", "--set", 'vehicle.drivetrain="rwd-fws"', "--set",
                                'controller.vehicle.drivetrain="4wd-4ws"', "--set", "path.radius=20", "--duration", "0.5", "--no-plots", "--out", tmp_path / "r"])
    assert rc == 0, err
    notes = [ln for ln in err.splitlines() if "true drivetrain" in ln]
    assert notes == ["driftlab: note: the true drivetrain (vehicle.drivetrain) is rwd-fws, the controller's belief "
                     "(controller.vehicle.drivetrain) 4wd-4ws: the plant ignores the commanded delta_r, torque_f "
                     "(applies and logs 0)"], err
    rc, out, err = cli(capsys, ["run", "--duration", "0.5", "--no-plots", "--out", tmp_path / "same"])
    assert rc == 0 and "true drivetrain" not in err, err


COUPE = """[vehicle]
m = 1450.0
Iz = 2100.0
a = 1.25
b = 1.35
mu = 0.9
drivetrain = "rwd-fws"

[tire]
kind = "fiala"
C_alpha_f = 95000.0
C_alpha_r = 120000.0
"""


def _coupe(tmp_path):
    f = tmp_path / "coupe.toml"
    f.write_text(COUPE)
    return f


def _notes(err: str, needle: str) -> list[str]:
    return [ln for ln in err.splitlines() if needle in ln]


# ---------------------------------------------------------------- fix 2: a Fiala car on the .tir plant is told so
TIRE_NOTE = ("driftlab: note: the double-track plant's tyre is the .tir file's MF 5.2 (plant.tir_file: the shipped "
             "one), not the config's [tire] (kind fiala); plant.tire = \"section\" makes the plant use the [tire] section")


def test_a_fiala_car_on_the_tir_plant_is_one_note_and_the_named_key_gives_its_tyre(tmp_path, capsys):
    from driftlab.tires.combined import SectionTire
    from driftlab.tires.mf52 import MF52

    car = _coupe(tmp_path)
    base = ["--config", car, "--plant", "double-track", "--set", "path.radius=20", "--duration", "0.5", "--no-plots"]
    rc, out, err = cli(capsys, ["run", *base, "--out", tmp_path / "tir"])
    assert rc == 0 and _notes(err, ".tir file") == [TIRE_NOTE], err
    rc, out, err = cli(capsys, ["equilibrium", "--config", car, "--radius", "20", "--beta", "-20", "--on-plant"])
    assert _notes(err, ".tir file") == [TIRE_NOTE], err
    rc, out, err = cli(capsys, ["run", *base, "--set", 'plant.tire="section"', "--out", tmp_path / "sec"])
    assert rc == 0 and not _notes(err, ".tir file"), err
    # what the note says of the plant, read from the plant itself
    assert isinstance(build_plant(load_config(car, [], parts={"plant": {"kind": "double-track"}})).tire, MF52)
    section = build_plant(load_config(car, ['plant.tire="section"'], parts={"plant": {"kind": "double-track"}}))
    assert isinstance(section.tire, SectionTire)


def test_the_tire_note_is_for_a_tyre_the_tir_does_not_stand_for():
    from driftlab.plants import PLANTS
    from driftlab.plants.double_track_params import tire_source_note

    dt = {"plant": {"kind": "double-track"}}
    assert tire_source_note(load_config(None, [], parts=dt)) is None  # the paper's B, C: the .tir's fit
    fiala = ['tire.kind="fiala"', "tire.C_alpha_f=95000", "tire.C_alpha_r=120000"]
    assert PLANTS["nominal"].note(load_config(None, fiala)) is None  # the nominal plant's tyre is [tire]
    assert PLANTS["double-track"].note(load_config(None, fiala, parts=dt)) == tire_source_note(
        load_config(None, fiala, parts=dt)) is not None  # the kind's registered note
    own = tire_source_note(load_config(None, ["tire.B_f=-21.6", "tire.C_f=1.3"], parts=dt))
    assert own is not None and "[tire] (kind mf)" in own
    assert tire_source_note(load_config(None, ['vehicle.preset="rwd-sedan"'], parts=dt)) is None  # its plant: section


# ---------------------------------------------------------------- fix 3: a radius is physical at any scale
def test_a_small_cars_radius_is_accepted_by_path_and_equilibrium_alike(capsys):
    import math

    import pytest

    from driftlab.experiments.equilibrium import equilibrium
    from driftlab.paths import make_path

    cfg = load_config(None, ['vehicle.preset="rc-10"', "path.radius=0.4"])
    path = build_path(cfg.path)
    p = path.point(0.3)
    assert p.kappa_r == pytest.approx(1 / 0.4, rel=1e-12) and math.hypot(p.x, p.y - 0.4) == pytest.approx(0.4)
    e = equilibrium(cfg, 0.4, 1.5, -20.0)
    assert e["omega"] == pytest.approx(1.5 / 0.4, rel=1e-12)  # a steady circle: omega = v / R
    lobe = make_path({"kind": "figure8", "radius": 0.7, "transition": 0.35})
    kappa = [lobe.point(s).kappa_r for s in np.linspace(0.0, lobe.length, 400)]
    assert max(kappa) == pytest.approx(1 / 0.7, rel=1e-12) and min(kappa) == pytest.approx(-1 / 0.7, rel=1e-12)
    for argv, line in ((["run", "--set", "path.radius=0", "--no-plots"],
                        "driftlab: error: path.radius = 0.0 is not allowed: must be > 0"),
                       (["equilibrium", "--radius", "0", "--speed", "5", "--beta", "-20"],
                        "driftlab: error: equilibrium: need |radius| > 0 m, speed > 0 and |beta| < 89 deg, got 0.0, "
                        "5.0, -20.0")):
        rc, out, err = cli(capsys, argv)
        assert rc == 2 and one_line(err) == line, err


# ---------------------------------------------------------------- fix 4: equilibrium's --beta has the config's warning
def test_equilibriums_beta_in_radians_warns_once_as_a_configs_drift_angle(tmp_path, capsys):
    import math

    car = _coupe(tmp_path)
    argv = ["equilibrium", "--config", car, "--radius", "20", "--on-plant"]
    rc, out, err = cli(capsys, [*argv, "--beta", "-0.35"])
    assert _notes(err, "warning") == [f"driftlab: warning: --beta = -0.35 deg: --beta is in degrees (in radians -0.35 "
                                      f"would be {math.degrees(-0.35):.3g} deg); a drift under 1.5 deg is taken as "
                                      "asked"], err
    rc, out, err = cli(capsys, [*argv, "--beta", "-20"])
    assert not _notes(err, "warning"), err
    rc, out, err = cli(capsys, ["run", "--controller", "rwd-sideslip", "--config", car, "--set",
                                "controller.beta_ref=-0.35", "--duration", "0.2", "--no-plots", "--out", tmp_path / "r"])
    assert _notes(err, "warning") == ["driftlab: warning: controller.beta_ref = -0.35 deg: the config's angles are in "
                                      f"degrees (in radians -0.35 would be {math.degrees(-0.35):.3g} deg); a drift "
                                      "under 1.5 deg is taken as asked"], err


# ---------------------------------------------------------------- fix 5: fit-tire's block pastes into a Fiala car
def test_fit_tires_block_pastes_into_a_fiala_config(tmp_path, capsys):
    import tomllib

    car = _coupe(tmp_path)
    rc, out, err = cli(capsys, ["fit-tire", "--config", car])
    assert rc == 0, err
    block = out[out.index("[controller.tire]"):]
    printed = tomllib.loads(block)["controller"]["tire"]
    assert printed["kind"] == "mf"
    pasted = tmp_path / "pasted.toml"
    pasted.write_text(COUPE + "\n" + block)
    cfg = load_config(pasted)
    assert cfg.tire.kind == "fiala" and cfg.controller.tire.kind == "mf"
    assert [cfg.controller.tire.B_f, cfg.controller.tire.C_f, cfg.controller.tire.B_r, cfg.controller.tire.C_r] == \
        [printed[k] for k in ("B_f", "C_f", "B_r", "C_r")]


# ---------------------------------------------------------------- fix 6a: why beta_ref is not judged, said as it is
def _start_up(duration: float, tau: float, T: float = 0.05):
    """A drift commanded at -30 deg from t = 0 that the car reaches as 1 - exp(-t / tau)."""
    import math

    t = np.arange(0.0, duration - 1e-9, T)
    ref = np.full(len(t), math.radians(-30.0))
    return {"t": t, "s_true": 10.0 * t, "beta": ref * (1.0 - np.exp(-t / tau)), "beta_ref": ref}


def test_the_not_judged_note_says_whether_the_drift_began():
    import math

    from driftlab.drift_metrics import drift_metrics
    from driftlab.paths import make_path

    judge = {"steady_window_s": 3.0, "sections": []}
    # never reaches half its command in 1 s (tau 50 s): no onset, the whole 1 s (20 steps of 0.05 s) judged
    m = drift_metrics(_start_up(1.0, 50.0), 0.05, make_path("circle30"), judge)
    assert m["beta_ref_hold_missing"] == ("the commanded drift never began (beta never reached 0.5 of beta_ref with its "
                                          "sign), so no start-up is left out, and the run's 1.00 s judged are under "
                                          "the 2 s the hold is judged over")
    # onset where 1 - exp(-t / tau) = 1/2, t = tau ln 2 (the first 0.05 s sample at or past it)
    tau = 1.5
    onset = math.ceil(tau * math.log(2) / 0.05) * 0.05
    m = drift_metrics(_start_up(3.0, tau), 0.05, make_path("circle30"), judge)
    assert m["drift_onset_time"] == pytest.approx(onset)
    assert m["beta_ref_hold_missing"].startswith(f"the commanded drift began at t = {onset:.2f} s and its start-up is "
                                                 f"left out until t = {onset + 2:.2f} s (onset + 2 s); the ")


# ---------------------------------------------------------------- fix 6b: a key above every section header
def test_a_top_level_key_is_named_as_one(tmp_path, capsys):
    import tomllib

    f = tmp_path / "top.toml"
    f.write_text("m = 1450\n\n[vehicle]\nIz = 2100.0\n")
    assert tomllib.loads(f.read_text())["m"] == 1450  # TOML's own reading: a key of the root table, not a section
    rc, out, err = cli(capsys, ["run", "--config", f, "--no-plots", "--out", tmp_path / "r"])
    assert rc == 2 and one_line(err) == (
        "driftlab: error: m = 1450 is a top-level key: every key belongs under a section; put it under [vehicle] "
        "(known sections: vehicle, tire, path, plant, controller, mpc, allocation, scenario, limits, measurement, "
        "estimator, road)")
    f.write_text("[vehicle]\nm = 1450\n[vehicel]\nIz = 1.0\n")  # a misspelt section stays one
    rc, out, err = cli(capsys, ["run", "--config", f, "--no-plots", "--out", tmp_path / "r"])
    assert rc == 2 and one_line(err).startswith("driftlab: error: unknown section [vehicel]"), err


# ---------------------------------------------------------------- fix 6c: a value that starts with '-'
def test_a_dash_value_gets_the_equals_form_and_that_form_reaches_the_value_check(capsys):
    rc, out, err = cli(capsys, ["equilibrium", "--map", "m.png", "--map-radii", "-10,10"])
    assert rc == 2 and one_line(err) == ("driftlab: error: equilibrium: argument --map-radii: expected one argument "
                                         "(a value that starts with '-' is given with '=': --map-radii=-VALUE)")
    rc, out, err = cli(capsys, ["equilibrium", "--map", "m.png", "--map-radii=-10,10"])  # as the hint says
    assert rc == 2 and one_line(err) == "driftlab: error: --map-radii must be comma-separated finite numbers > 0, " \
                                        "got '-10,10'"
