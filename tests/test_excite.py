"""The excitation manoeuvre (controller kind ``excite``, ``driftlab excite``; not in the paper): its commands stay
within the limits, it drives both axles past eq. 2's peak slip (closed form tan(pi / 2C) / |B|), and the CLI
refuses bad input in one line and an existing run without --overwrite."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.cli import main
from driftlab.config import load_config
from driftlab.control import build_controller
from driftlab.control.excite import PHASE_RAMP, PHASE_SETTLE, PHASE_STEP, scaled
from driftlab.excite import run_excite
from driftlab.signals import Measurement

TRUTH = ["tire.B_f=-9.0", "tire.C_f=1.45", "tire.B_r=-14.0", "tire.C_r=1.70", "vehicle.mu=0.8"]
SHORT = ["controller.ramp_s=2.0", "controller.steps=2", "controller.settle_s=1.0", 'controller.scale="none"']
"""One speed's segment of 1 + 4 + 8 = 13 s as given (a fast test)."""


def excite_cfg(*sets: str, plant: str = "nominal"):
    return load_config(None, ['controller.kind="excite"', f'plant.kind="{plant}"', *sets])


def test_commands_stay_within_steering_rate_and_torque_limits_whatever_is_measured():
    cfg = excite_cfg("controller.vehicle.mu=0.8", "controller.drift_s=0")  # the drift's limits are its kind's
    ctl = build_controller(cfg, None)
    veh = cfg.controller.vehicle
    p = scaled(cfg.controller.params, veh)
    delta_max, rate = math.radians(cfg.mpc.delta_max), math.radians(p.steer_rate) * cfg.mpc.T
    caps = (p.torque_share * veh.mu * veh.Fz_f * veh.r, p.torque_share * veh.mu * veh.Fz_r * veh.r)
    rng = np.random.default_rng(1)
    prev, phases, widest = (0.0, 0.0), set(), 0.0
    n = int(round(1.2 * len(p.speeds) * p.segment_s() / cfg.mpc.T))  # past the schedule's end too
    for _ in range(n):
        # any speed above limits.v_min (1 m/s; at or below it every controller refuses the state, check_measurement)
        out = ctl.step(Measurement(0.0, 0.0, 0.0, rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(1.0 + 1e-9, 40)))
        c = out.command
        for d, d0 in ((c.delta_f, prev[0]), (c.delta_r, prev[1])):
            assert abs(d) <= delta_max + 1e-12
            assert abs(d - d0) <= rate + 1e-12
        assert abs(c.torque_f) <= caps[0] + 1e-9 and abs(c.torque_r) <= caps[1] + 1e-9
        prev, widest = (c.delta_f, c.delta_r), max(widest, abs(c.delta_f), abs(c.delta_r))
        phases.add(out.diagnostics["excite_phase"])
    assert phases == {PHASE_SETTLE, PHASE_RAMP, PHASE_STEP}
    # the ramp at 6 m/s reaches its cap (its kinematic top, atan(L mu g / v^2) = 32 deg, is above it)
    top = max(p.step_share, p.ramp_share) * delta_max  # within one step's ramp increment (ramp_s scaled: not k T)
    assert top - top * cfg.mpc.T / p.ramp_s <= widest <= top + 1e-12


def peak(B: float, C: float) -> float:
    """Eq. 2's peak slip in closed form: C atan(|B| alpha) = pi / 2."""
    return math.tan(math.pi / (2.0 * C)) / abs(B)


def reached_slip(c: dict, veh) -> tuple[float, float]:
    """Largest |alpha| per axle of a run, by eq. 3 (atan of the axle's lateral over longitudinal velocity)."""
    vx, vy = c["v"] * np.cos(c["beta"]), c["v"] * np.sin(c["beta"])
    af = np.arctan2(vy + veh.a * c["omega"], vx) - c["delta_f"]
    ar = np.arctan2(vy - veh.b * c["omega"], vx) - c["delta_r"]
    return float(np.max(np.abs(af))), float(np.max(np.abs(ar)))


def test_one_segment_passes_both_axles_peak_slip_and_stays_held():
    cfg = excite_cfg(*TRUTH, *SHORT)
    result = run_excite(cfg, cfg.controller.params.segment_s())
    assert result.metrics["status"] == "ok"
    veh, tire = cfg.vehicle, cfg.tire
    af, ar = reached_slip(result.columns, veh)
    assert af > peak(tire.B_f, tire.C_f) * 1.2 and ar > peak(tire.B_r, tire.C_r) * 1.2
    assert result.metrics["duration"] == pytest.approx(13.0)


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["nominal", "double-track"])
def test_the_default_manoeuvre_is_held_within_the_limits_and_past_both_peaks(plant):
    cfg = excite_cfg(*(TRUTH if plant == "nominal" else ()), plant=plant)
    result = run_excite(cfg)
    c, m = result.columns, result.metrics
    assert m["status"] == "ok" and m["duration"] <= 180.0
    assert np.max(np.abs(c["delta_f"])) <= math.radians(cfg.mpc.delta_max) + 1e-12
    assert np.max(np.abs(c["delta_r"])) <= math.radians(cfg.mpc.delta_max) + 1e-12
    if plant == "double-track":
        assert np.max(np.abs(c["torque_f"])) <= 2 * cfg.plant.params.torque_max + 1e-9  # two wheels an axle
    if plant == "nominal":
        af, ar = reached_slip(c, cfg.vehicle)
        assert af > peak(cfg.tire.B_f, cfg.tire.C_f) and ar > peak(cfg.tire.B_r, cfg.tire.C_r)


def cli(capsys, argv):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.mark.parametrize("argv, needle", [
    (["--duration", "-1"], "--duration"),
    (["--duration", "nan"], "--duration"),
    (["--set", "controller.speeds=[6.0, 9.0]"], "speeds"),
    (["--set", "controller.step_share=1.5"], "step_share"),
    (["--plant", "nosuch"], "--plant"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, argv, needle):
    rc, _, err = cli(capsys, ["excite", "--out", tmp_path / "run", "--no-plots", *argv])
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err and needle in lines[0], err
    assert not (tmp_path / "run").exists()


def test_writes_a_run_folder_and_refuses_to_overwrite_it(capsys, tmp_path):
    out = tmp_path / "run"
    argv = ["excite", "--out", out, "--no-plots", "--duration", "1.0"]
    rc, text, _ = cli(capsys, argv)
    assert rc == 0 and "status ok" in text
    assert (out / "timeseries.csv").is_file() and (out / "config.toml").is_file()
    before = (out / "timeseries.csv").read_bytes()
    rc, _, err = cli(capsys, argv)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--overwrite" in err
    assert (out / "timeseries.csv").read_bytes() == before
    rc, _, _ = cli(capsys, [*argv, "--overwrite", "--set", "controller.settle_s=0.5"])
    assert rc == 0 and load_config(out / "config.toml").controller.kind == "excite"
    assert not [p for p in tmp_path.iterdir() if p.name != "run"]  # nothing half-written beside it


def test_run_of_the_excite_kind_on_a_path_summarizes_in_one_line_without_lateral_metrics(capsys, tmp_path):
    """excite drives its own course, so its lateral metrics are None where it never follows one (sim's own-course
    rule); run's summary says so instead of formatting None (a TypeError traceback before), and exits 3 (off_path)."""
    rc, out, err = cli(capsys, ["run", "circle30", "--controller", "excite", "--duration", "5", "--no-plots",
                                "--out", tmp_path / "run"])
    assert rc == 3 and "Traceback" not in err
    line, = out.strip().splitlines()
    assert "status off_path" in line and "no lateral metrics" in line
    assert (tmp_path / "run" / "metrics.json").is_file()


def test_the_lifted_keys_are_exactly_what_excite_config_changes_and_the_note_names_them():
    """excite.LIFTED is kept in step with excite_config by this test: the keys that differ between a config and its
    excitation run's are LIFTED's (no more); identify's note on such a run folder names each."""
    from driftlab.config import config_to_dict
    from driftlab.excite import LIFTED, excite_config, lifted_note

    cfg = load_config(None, ['controller.kind="excite"', "scenario.duration=30"])
    before, after = config_to_dict(cfg), config_to_dict(excite_config(cfg, 12.0))

    def flat(d, head=""):
        return {k2: v2 for k, v in d.items() for k2, v2 in
                (flat(v, f"{head}{k}.").items() if isinstance(v, dict) else [(f"{head}{k}", v)])}

    changed = {k for k, v in flat(after).items() if flat(before).get(k) != v}
    assert changed == set(LIFTED)  # every key of this config differs from what the manoeuvre sets
    note = lifted_note(cfg)
    assert all(k in note for k in LIFTED) and lifted_note(load_config(None)) is None


def test_a_run_cut_short_of_the_schedule_is_noted_with_what_it_left_out():
    from driftlab.control.excite import drift_kind_of, scaled
    from driftlab.excite import schedule_cut_note

    cfg = load_config(None, ['controller.kind="excite"'])
    p = scaled(cfg.controller.params, cfg.controller.vehicle)
    whole = p.schedule_s(drift_kind_of(p, cfg.controller.vehicle) != "none")
    assert schedule_cut_note(cfg, whole) is None
    note = schedule_cut_note(cfg, 1.5 * p.segment_s())  # one segment whole, the second cut, no drift
    assert f"schedule of {whole:g} s" in note and f"1 of its {len(p.speeds)} speed segments" in note
