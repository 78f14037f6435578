"""Defects a new user met (issue 21's spirit: one clear line, exit 2, the real cause): a tyre stiffness off for its
load, a policy run on another car than its training car, ``vehicles --tables`` for the default preset,
``export-log``'s format from the suffix, the vector env's numba threads."""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import cli, one_line

from driftlab.config import Config, TireParams, VehicleParams, load_config
from driftlab.errors import ConfigError
from driftlab.vehicles import F1TENTH, VEHICLES

ROOT = Path(__file__).resolve().parents[1]
LO, HI = TireParams.CORNERING_COEFFICIENT


# ---------------------------------------------------------------- 1. tyre stiffness against load

def test_the_range_holds_gillespies_published_band():
    """Gillespie (Fundamentals of Vehicle Dynamics, pp. 347-355): 0.08 to 0.30 of the load per degree."""
    per_rad = 180.0 / math.pi
    assert LO <= 0.08 * per_rad and 0.30 * per_rad <= HI
    assert LO > 0.08 * per_rad / 10 and HI < 0.30 * per_rad * 10  # still catches an order of magnitude


@pytest.mark.parametrize("load", [0.5, 1.0, 2.0])
def test_the_shipped_mf52_tyre_lies_in_the_range_and_gillespies_band(load):
    """The TNO MF 5.2 sample tyre (a published peer model): its slope by central differences over the load."""
    from driftlab.tires.mf52 import MF52

    t = MF52()
    Fz, h = load * t.Fz0, 1e-5
    k = abs(t.combined(0.0, h, Fz)[1] - t.combined(0.0, -h, Fz)[1]) / (2 * h) / Fz
    assert 0.08 * 180 / math.pi <= k <= 0.30 * 180 / math.pi
    assert LO <= k <= HI
    kya = abs(t.c.PKY1) * math.sin(2 * math.atan(load / t.c.PKY2)) / load  # MF 5.2's K_ya / F_z in closed form
    assert k == pytest.approx(kya, rel=1e-6)


def test_the_coefficients_of_the_shipped_cars_in_closed_form():
    paper = Config()
    assert paper.tire.cornering_coefficient(False, paper.vehicle) == pytest.approx(11.52 * 1.62, rel=1e-12)
    rc = load_config(None, ['vehicle.preset="rc-10"'])
    for rear, cs in ((False, F1TENTH["C_Sf"]), (True, F1TENTH["C_Sr"])):
        assert rc.tire.cornering_coefficient(rear, rc.vehicle) == pytest.approx(F1TENTH["mu"] * cs, rel=1e-12)


def _preset_config(name: str, scale: float | None = None) -> Config:
    cfg = load_config(None, [f'vehicle.preset="{name}"'])
    if scale is None:
        return cfg
    t = cfg.tire
    keys = ("C_alpha_f", "C_alpha_r") if t.kind == "fiala" else ("B_f",)
    return load_config(None, [f'vehicle.preset="{name}"', *(f"tire.{k}={getattr(t, k) * scale!r}" for k in keys)])


@pytest.mark.parametrize("name", VEHICLES.names())
def test_every_preset_is_accepted_and_ten_times_off_is_not(name):
    cfg = _preset_config(name)
    for rear in (False, True):
        assert LO <= cfg.tire.cornering_coefficient(rear, cfg.vehicle) <= HI
    for scale in (10.0, 0.1):
        with pytest.raises(ConfigError, match="is not physical"):
            _preset_config(name, scale)


def test_the_shipped_config_file_is_accepted():
    load_config(ROOT / "configs" / "paper.toml")


def test_a_low_mu_road_is_not_a_soft_tyre():
    """eq. 2 scales its slope with mu; the check takes the tyre's own |B| C, so a mu sweep stays allowed."""
    assert load_config(None, ["vehicle.mu=0.01"]).vehicle.mu == 0.01


@pytest.mark.parametrize("sets, needles", [
    (["tire.B_f=-216"], ("tire.B_f = -216", "|B| C", "350 /rad", f"{LO:g} to {HI:g} /rad")),
    (["controller.tire.B_r=-1.1"], ("controller.tire.B_r = -1.1", "1.78 /rad")),
    (['tire.kind="fiala"', "tire.C_alpha_f=1.2e6"], ("tire.C_alpha_f = 1.2e+06", "C_alpha / F_z = 117 /rad",
                                                     "F_z = 1.022e+04 N")),
    (['--vehicle', 'rc-10'], None),  # accepted
])
def test_a_stiffness_off_for_its_load_is_one_line_exit_2(capsys, tmp_path, sets, needles):
    argv = ["run", "circle30", "--duration", "0.1", "--no-plots", "--out", tmp_path / "r"]
    for s in sets:
        argv += [s] if s.startswith("--") or sets[0] == "--vehicle" else ["--set", s]
    rc, _, err = cli(capsys, argv)
    if needles is None:
        assert rc == 0, err
        return
    assert rc == 2
    one_line(err, *needles)
    assert not (tmp_path / "r").exists()


# ---------------------------------------------------------------- 2. a policy on another car

SHIPPED = ROOT / "examples" / "policies" / "ppo_circle30.npz"
WEIGHTS_SHA256 = "6ab31a4a1c1396cce9f5a4f5eef5a9dd315baa1e9c0e60331368ede496feb9fc"
"""Every array of the file as committed at 54119db (before trained_on and trained_ranges were written in), hashed as
below."""


def test_the_shipped_policy_names_its_training_car_and_kept_its_weights():
    with np.load(SHIPPED, allow_pickle=False) as z:
        d = {k: z[k] for k in z.files}
    car = json.loads(str(d.pop("trained_on")))
    assert json.loads(str(d.pop("trained_ranges"))) == {"vehicle": {}, "tire": {}}  # stamped: trained unrandomized
    import dataclasses

    assert car == {"vehicle": dataclasses.asdict(VehicleParams()), "tire": dataclasses.asdict(TireParams())}
    h = hashlib.sha256()
    for k in sorted(d):
        h.update(k.encode())
        h.update(str(d[k].dtype).encode())
        h.update(d[k].tobytes())
    assert h.hexdigest() == WEIGHTS_SHA256


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    import driftlab.gym as dgym
    from driftlab.control.policy import save_policy

    env = dgym.DriftEnv()
    n = env.observation_space.shape[0]
    return save_policy(tmp_path_factory.mktemp("p") / "tiny.npz", [(np.zeros((4, n)), np.zeros(4))], env)


def _build(file, *sets):
    from driftlab.sim import build_loop

    return build_loop(load_config(None, ['controller.kind="policy"', f'controller.file="{file}"', *sets]))


@pytest.mark.parametrize("sets, key", [
    (["vehicle.m=1700"], "vehicle.m = 1700.0 but the policy was trained on 1600.0"),
    (["controller.vehicle.mu=0.9"], "controller.vehicle.mu = 0.9 but the policy was trained on 1.0"),
    (['vehicle.drivetrain="4wd-fws"'], "vehicle.drivetrain = '4wd-fws' but the policy was trained on '4wd-4ws'"),
    (['tire.kind="fiala"'], "tire.kind = 'fiala'"),
    (["tire.B_r=-12.0"], "tire.B_r = -12.0"),
])
def test_another_car_is_refused_naming_the_key(tiny, sets, key):
    with pytest.raises(ConfigError, match="controller.other_car = true") as e:
        _build(tiny, *sets)
    assert key in str(e.value) and "tolerance 2%" in str(e.value)


def test_within_the_tolerance_is_the_same_car(tiny):
    # (a key the tyre kind does not read, tire.C_alpha_f with kind "mf", is now refused by the config itself)
    _build(tiny, "vehicle.m=1615", 'plant.kind="double-track"')


def test_other_car_accepts_it_with_a_one_line_warning(tiny, capsys):
    _build(tiny, "vehicle.m=1700", "controller.other_car=true")
    one_line(capsys.readouterr().err, "warning", "vehicle.m = 1700.0", "accepted")


def test_a_file_without_its_car_warns_once(tiny, tmp_path, capsys):
    with np.load(tiny) as z:
        d = {k: z[k] for k in z.files if k != "trained_on"}
    old = tmp_path / "old.npz"
    np.savez(old, **d)
    _build(old, "vehicle.m=1700")
    one_line(capsys.readouterr().err, "does not say which car", "not checked")


def test_the_cli_refuses_the_shipped_policy_on_the_rc_car(capsys, tmp_path):
    rc, _, err = cli(capsys, ["run", "circle30", "--vehicle", "rc-10", "--controller", "policy", "--set",
                              f'controller.file="{SHIPPED}"', "--no-plots", "--out", tmp_path / "r"])
    assert rc == 2
    one_line(err, "vehicle.m = 3.74 but the policy was trained on 1600.0", "controller.other_car")


# ---------------------------------------------------------------- 3. vehicles --tables

def _printed_tables(out: str, name: str) -> dict:
    block = out.split(f"{name}: ", 1)[1].splitlines()[1:]
    tables = {}
    for line in block:
        if not line.startswith("  ["):
            if line.startswith("  "):
                continue
            break
        head, body = line.strip()[1:].split("]", 1)
        if body.startswith(" where kind = "):  # a per-kind table: [plant] where kind = "double-track": ...
            kind, body = body.removeprefix(" where kind = ").split(":", 1)
            head = f"{head}.{tomllib.loads('k = ' + kind)['k']}"
        tables[head] = tomllib.loads(body.strip().replace(", ", "\n"))
    return tables


def test_vehicles_tables_prints_the_defaults_for_paper(capsys):
    import dataclasses

    rc, out, _ = cli(capsys, ["vehicles", "--tables"])
    assert rc == 0
    paper = _printed_tables(out, "paper")
    assert "paper sets nothing" in out
    for section, cls in (("vehicle", VehicleParams), ("tire", TireParams)):
        for k, v in dataclasses.asdict(cls()).items():
            assert paper[section][k] == (pytest.approx(v, rel=1e-5) if isinstance(v, float) else v)
    assert paper["mpc"]["dFX_max"] == 1500 and "plant.double-track" in paper
    sedan = _printed_tables(out, "rwd-sedan")
    assert sedan["tire"] == {"kind": "fiala", "C_alpha_f": 120000, "C_alpha_r": 175000}
    assert set(paper["limits"]) == set(sedan["limits"])  # the keys the other presets set, at their defaults


# ---------------------------------------------------------------- 4. export-log's format

@pytest.mark.parametrize("argv, needles", [
    (["--out", "log.csv"], ("'.csv' names no log format", "mcap (.mcap)")),
    (["--out", "log"], ("'(none)'",)),
    (["--format", "mcap", "--out", "log.csv"], ("--format mcap and --out", "disagree", ".mcap")),
])
def test_export_log_format_from_the_suffix_or_one_line(capsys, tmp_path, argv, needles):
    argv = [a if not a.startswith("log") else str(tmp_path / a) for a in argv]
    rc, _, err = cli(capsys, ["export-log", tmp_path, *argv])
    assert rc == 2
    one_line(err, *needles)


def test_export_log_without_format_writes_the_suffixs_format(capsys, tmp_path):
    pytest.importorskip("mcap")
    from driftlab.export_log import read_mcap

    run = tmp_path / "run"
    assert cli(capsys, ["run", "circle30", "--duration", "0.5", "--no-plots", "--out", run])[0] == 0
    rc, _, err = cli(capsys, ["export-log", run, "--out", tmp_path / "log.mcap"])
    assert rc == 0, err
    cols, text = read_mcap(tmp_path / "log.mcap")
    assert len(cols["t"]) == 10 and "[vehicle]" in text


# ---------------------------------------------------------------- 5. the vector env's numba threads

def test_the_vector_env_steps_with_its_own_thread_count_and_restores_the_callers():
    numba = pytest.importorskip("numba")
    pytest.importorskip("gymnasium")
    from driftlab.gym_vector import DEFAULT_THREADS, DriftVectorEnv

    most = numba.config.NUMBA_NUM_THREADS
    venv = DriftVectorEnv(num_envs=4)
    assert venv.num_threads == DEFAULT_THREADS == 1
    seen = []
    advance = venv.plants.advance
    venv.plants.advance = lambda *a, **k: (seen.append(numba.get_num_threads()), advance(*a, **k))[1]
    caller = most
    numba.set_num_threads(caller)
    try:
        venv.reset(seed=0)
        a = np.tile((0.0, 0.2, 0.0, -0.2), (4, 1))
        obs1 = [venv.step(a)[0] for _ in range(3)]
        assert seen == [1, 1, 1] and numba.get_num_threads() == caller
        venv2 = DriftVectorEnv(num_envs=4, num_threads=None)
        venv2.reset(seed=0)
        obs2 = [venv2.step(a)[0] for _ in range(3)]
        assert all(np.array_equal(x, y) for x, y in zip(obs1, obs2))  # each car's arithmetic on any thread
    finally:
        numba.set_num_threads(caller)


@pytest.mark.parametrize("bad", [0, -1, 10_000, 1.5, True, "2"])
def test_a_bad_thread_count_is_one_line(bad):
    pytest.importorskip("gymnasium")
    from driftlab.errors import DriftlabInputError
    from driftlab.gym_vector import DriftVectorEnv

    with pytest.raises(DriftlabInputError, match="num_threads must be None or a whole number from 1 to"):
        DriftVectorEnv(num_envs=2, num_threads=bad)


# ---------------------------------------------------------------- found on the tour as a new user

@pytest.mark.parametrize("content, needle", [(b"a,b\n1,2\n", "not an .npz, a zip of numpy arrays"),
                                             (None, "not found"), ("dir", "is a folder, not a file")])
def test_a_policy_file_that_is_not_an_npz_names_the_real_cause(tmp_path, capsys, content, needle):
    f = tmp_path / "p.npz"
    if content == "dir":
        f.mkdir()
    elif content is not None:
        f.write_bytes(content)
    rc, _, err = cli(capsys, ["run", "circle30", "--controller", "policy", "--set", f'controller.file="{f}"',
                              "--no-plots", "--out", tmp_path / "r"])
    assert rc == 2
    assert "Python objects" not in one_line(err, needle)


@pytest.mark.parametrize("key, value", [("tir_file", None), ("tire_shifts", "true")])
def test_a_tir_key_under_the_section_tyre_is_refused(capsys, tmp_path, key, value):
    """rc-10 sets plant.tire = "section": a .tir file given with it was ignored without a word."""
    from driftlab.tires.tir import shipped_tir_path

    value = value or f'"{shipped_tir_path()}"'
    rc, _, err = cli(capsys, ["run", "circle30", "--vehicle", "rc-10", "--plant", "double-track", "--set",
                              f"plant.{key}={value}", "--no-plots", "--out", tmp_path / "r"])
    assert rc == 2
    one_line(err, f"plant.{key}", "does not apply", 'plant.tire = "tir"')


def test_the_range_is_stated_where_a_user_reads_it():
    """config --explain (the fields' docs) and docs/vehicles.md give the range the check uses."""
    from dataclasses import fields

    stated = f"{LO:g} to {HI:g}"
    docs = {f.name: f.metadata["doc"] for f in fields(TireParams)}
    assert all(stated in docs[k] for k in ("B_f", "B_r", "C_alpha_f", "C_alpha_r"))
    assert f"**{stated} /rad**" in (ROOT / "docs" / "vehicles.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("key", ["noise_beta", "noise_psi"])
def test_an_angle_noise_beyond_a_half_turn_is_refused(capsys, tmp_path, key):
    """A spread of 1e9 deg on beta ran "ok": every reading was a uniform angle, which no sensor is."""
    rc, _, err = cli(capsys, ["run", "circle30", "--set", f"measurement.{key}=1e9", "--no-plots", "--out", tmp_path / "r"])
    assert rc == 2
    one_line(err, f"measurement.{key} = 1000000000.0", "<= 180")
    assert load_config(None, [f"measurement.{key}=180"])  # a half turn is still a spread


def test_an_fmu_whose_controller_cannot_be_built_is_refused_at_export(capsys, tmp_path):
    """export-fmu controller with the policy kind and no file wrote an FMU that could only fail in its host."""
    rc, _, err = cli(capsys, ["export-fmu", "controller", "--out", tmp_path / "fmus", "--set",
                              'controller.kind="policy"'])
    assert rc == 2
    one_line(err, "controller.file must name the policy's .npz")
    assert not (tmp_path / "fmus").exists()


def test_a_tyre_key_of_the_other_kind_is_refused_not_ignored():
    """C_alpha_f given with kind "mf" (or B_f with "fiala") would be ignored without a word: one line naming it.
    The same key with the kind that reads it, a preset's kind switched by the user, and a resolved config (a run's
    config.toml, holding every key of both kinds) are accepted."""
    from driftlab.config import config_from_dict, config_to_dict, load_config
    from driftlab.errors import ConfigError

    for sets, key in ((["tire.C_alpha_f=150000"], "tire.C_alpha_f"), (['tire.kind="fiala"', "tire.B_f=-9.0"], "tire.B_f"),
                      (["controller.tire.C_alpha_r=90000"], "controller.tire.C_alpha_r")):
        with pytest.raises(ConfigError, match=rf"{key} = .* is a key of the (fiala|mf) tyre.*would be ignored"):
            load_config(None, sets)
    assert load_config(None, ['tire.kind="fiala"', "tire.C_alpha_f=150000"]).tire.C_alpha_f == 150000
    mf = load_config(None, ['vehicle.preset="rwd-sedan"', 'tire.kind="mf"', "tire.B_f=-21.6", "tire.C_f=1.3"])
    assert (mf.tire.kind, mf.tire.B_f, mf.tire.C_alpha_f) == ("mf", -21.6, 120000.0)  # the preset's, unused
    assert config_from_dict(config_to_dict(mf)) == mf  # its config.toml loads again


def test_a_rwd_fws_car_under_a_controller_that_does_not_drift_it_gets_a_note(tmp_path, capsys):
    """The paper controller on the rear-driven preset drives in grip: one note naming the kinds that drift it
    (those declaring the capability rwd-fws-drift); none for such a kind."""
    from driftlab.cli import main
    from driftlab.control import CONTROLLERS

    drifting = CONTROLLERS.with_capability("rwd-fws-drift")
    assert set(drifting) == {"rwd-sideslip", "rwd-drift"}
    main(["run", "--vehicle", "rwd-sedan", "--duration", "0.5", "--no-plots", "--out", str(tmp_path / "a")])
    notes = [ln for ln in capsys.readouterr().err.splitlines() if "does not drift a rwd-fws car" in ln]
    assert len(notes) == 1 and all(k in notes[0] for k in drifting)
    main(["run", "--vehicle", "rwd-sedan", "--controller", "rwd-sideslip", "--set", "path.radius=14.23",
          "--set", "scenario.v_ref=8.54", "--duration", "0.5", "--no-plots", "--out", str(tmp_path / "b")])
    assert "does not drift a rwd-fws car" not in capsys.readouterr().err


@pytest.mark.parametrize("mu", [0.3, 0.62, 1.0, 1.4])
def test_an_mf_coefficient_is_judged_under_either_reading_of_eq2s_mu(mu):
    """Eq. 2's slope is mu F_z |B| C: the paper's reading (|B| C the tyre's own) or a real tyre's (mu |B| C), each
    within the published range; a belief fitted to a log at road mu (|B| C = k / mu) loads, 10x off it does not."""
    v = VehicleParams(mu=mu)
    for k in (LO * (1 + 1e-9), HI * (1 - 1e-9)):  # a coefficient just inside either end
        TireParams(B_f=-k / mu / 1.3, C_f=1.3, B_r=-k / mu / 1.3, C_r=1.3).check_stiffness(v)  # a real tyre's
        TireParams(B_f=-k / 1.3, C_f=1.3, B_r=-k / 1.3, C_r=1.3).check_stiffness(v)  # the paper's reading
    lo, hi = TireParams().stiffness_range(v)
    assert lo == pytest.approx(min(LO, LO / mu)) and hi == pytest.approx(max(HI, HI / mu))
    for k in (lo / 1.01, hi * 1.01):
        with pytest.raises(ConfigError, match="B_f = .* is not physical"):
            TireParams(B_f=-k / 1.3, C_f=1.3).check_stiffness(v)


def test_a_fiala_coefficient_does_not_depend_on_mu():
    cfg = load_config(None, ['vehicle.preset="rc-10"'])
    assert cfg.tire.stiffness_range(VehicleParams(mu=0.3)) == TireParams.CORNERING_COEFFICIENT


def test_identify_writes_no_belief_that_run_refuses(tmp_path, capsys):
    """The identified belief goes through the config's own checks before it is written (a file run --config
    refuses is not a result): here the tyre's stiffness against load, checked by TireParams itself."""
    from driftlab.cli.identify import _check_loads
    from driftlab.errors import DriftlabInputError

    cfg = Config()
    good = {"controller": {"vehicle": {"mu": 0.7}, "tire": {"kind": "mf", "B_f": -30.0, "C_f": 1.3, "B_r": -30.0,
                                                             "C_r": 1.3}}}
    _check_loads(good, cfg.controller.vehicle, cfg.controller.tire)  # 39 /rad, within 40 / 0.7
    bad = {"controller": {"vehicle": {"mu": 1.0}, "tire": {**good["controller"]["tire"], "B_r": -40.0}}}
    with pytest.raises(DriftlabInputError, match="not written: controller.tire.B_r = -40 is not physical"):
        _check_loads(bad, cfg.controller.vehicle, cfg.controller.tire)
