"""The new user's defects left open after the last round (/work/newuser_report.md, prompts/leftovers.md): the
controller step's named fields, log line numbers, the run verdict on a car far off its path or on a lifted wheel,
excite's metrics, a small car's excite, resampled logs, beta_ref judged on short runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.control import build_controller
from driftlab.control.hierarchical import ControlStep
from driftlab.paths import make_path
from driftlab.signals import Measurement


# ---------------------------------------------------------------- 1. the controller step by name

@pytest.mark.parametrize("kind", ["paper", "sideslip-mpc"])
def test_the_step_is_named_and_its_digest_agrees_with_the_detail_field_by_field(kind):
    """_advance gives a ControlStep (its fields by name); step()'s flat digest and step_detail() agree on each, and
    e_d of a car 1 m outside circle30 (on its tangent course) is the closed form -1 m or +1 m (sign convention:
    left of the path positive; the car outside a left turn is on its right)."""
    cfg = load_config(None, [f'controller.kind="{kind}"', "controller.check_equilibrium=false"]
                      if kind != "paper" else [])
    path = make_path("circle30")
    p = path.point(3.0)
    # 1 m to the right of the path (outside the left-hand circle)
    x, y = p.x + math.sin(p.psi_r), p.y - math.cos(p.psi_r)
    meas = Measurement(x, y, p.psi_r, 0.0, 0.3, cfg.scenario.v_ref)
    a = build_controller(cfg, path)._advance(meas)
    assert isinstance(a, ControlStep) and isinstance(a.front, tuple)
    detail = build_controller(cfg, path).step_detail(meas)
    digest = build_controller(cfg, path).step(meas)
    assert abs(detail.errors[0]) == pytest.approx(1.0, abs=1e-3)
    for name, value in zip(("e_d", "e_phi", "e_v", "e_omega"), detail.errors):
        assert digest.diagnostics[name] == pytest.approx(value, abs=1e-12)
    for key, value in (("omega_r", detail.omega_r), ("kappa_r", detail.kappa_r), ("s_path", detail.s),
                       ("v_ref", detail.v_r), ("nr_converged_f", float(detail.front.converged)),
                       ("nr_converged_r", float(detail.rear.converged))):
        assert digest.diagnostics[key] == pytest.approx(value, abs=1e-12)
    assert detail.kappa_r == pytest.approx(1 / 30.0, rel=1e-6)
    assert digest.command.delta_f == pytest.approx(detail.front.delta, abs=1e-12)
    assert digest.command == detail.command


# ---------------------------------------------------------------- 2. a row named by its line of the file

def _line_of(text: str, needle: str) -> int:
    """The 1-based line of ``text`` (the header line 1) that starts with ``needle``: found independently of the
    reader, by scanning the file's own lines."""
    return next(i for i, ln in enumerate(text.splitlines(), start=1) if ln.startswith(needle))


BLANKS_HEADER = "t,beta,omega,v,delta_f,delta_r,torque_f,torque_r"


def _blank_csv(path, rows):
    """A log with three blank lines after the header and two more after its 4th row (a logger's pauses)."""
    body = [",".join(f"{x:g}" for x in r) for r in rows]
    text = "\n".join([BLANKS_HEADER, "", "", "", *body[:4], "", "", *body[4:]]) + "\n"
    path.write_text(text)
    return text


@pytest.mark.parametrize("bad", ["time", "cell", "cells"])
def test_a_bad_row_after_blank_lines_is_named_by_its_line_of_the_file(tmp_path, bad):
    from driftlab.errors import DriftlabInputError
    from driftlab.identify import read_log

    rows = [(0.05 * k, 0.0, 0.1, 8.0, 0.02, 0.0, 10.0, 10.0) for k in range(12)]
    if bad == "time":
        rows[7] = (0.01, *rows[7][1:])  # t falls back at the 8th row
        needle = "0.01,"
    path = tmp_path / "blank.csv"
    text = _blank_csv(path, rows)
    if bad == "cell":  # a word in the 9th row's omega
        needle = "0.4,"
        text = text.replace("0.4,0,0.1,", "0.4,0,abc,")
    elif bad == "cells":  # a cell missing from the 10th row
        needle = "0.45,"
        text = text.replace("0.45,0,0.1,8,0.02,0,10,10", "0.45,0,0.1,8,0.02,0,10")
    path.write_text(text)
    line = _line_of(text, needle)
    assert line == {"time": 14, "cell": 15, "cells": 16}[bad]  # 1 header + 3 blank + 4 rows + 2 blank + the rest
    with pytest.raises(DriftlabInputError) as err:
        read_log(path)
    msg = str(err.value)
    assert f"line {line}" in msg and "lines of the file, the header line 1" in msg, msg
    assert "\n" not in msg


def test_a_dropped_row_after_blank_lines_is_named_by_its_line(tmp_path):
    from driftlab.identify import read_log

    rows = [(0.05 * k, 0.0, 0.1, 8.0, 0.02, 0.0, 10.0, 10.0) for k in range(12)]
    path = tmp_path / "nan.csv"
    text = _blank_csv(path, rows).replace("0.3,0,0.1,", "0.3,0,nan,")
    path.write_text(text)
    notes = []
    got, _ = read_log(path, notes)
    assert len(got["t"]) == 11 and "_line" not in got
    assert f"first: line {_line_of(text, '0.3,')}, column 'omega'" in notes[0], notes


# ---------------------------------------------------------------- 3. the verdict: off a path by its radius, a lifted wheel

def test_the_off_path_bound_is_a_share_of_the_radius_and_the_papers_on_circle30():
    """(M.1) against its closed form: min(10 m, R / 3); the paper's circle30 keeps exactly its 10 m."""
    from driftlab.config import LimitsParams
    from driftlab.sim import check_held, e_d_bound

    lim = LimitsParams()
    assert lim.e_d_max == 10.0 and lim.e_d_share * 30.0 == pytest.approx(10.0)
    ok = Measurement(0.0, 0.0, 0.0, -0.3, 0.5, 10.0)
    for R, bound in ((30.0, 10.0), (20.0, 20.0 / 3), (6.5, 6.5 / 3), (100.0, 10.0), (math.inf, 10.0)):
        kappa = 0.0 if math.isinf(R) else 1.0 / R
        assert e_d_bound(kappa, lim.e_d_max, lim.e_d_share) == pytest.approx(bound, rel=1e-12)
        assert e_d_bound(-kappa, lim.e_d_max, lim.e_d_share) == pytest.approx(bound, rel=1e-12)  # a right turn
        assert check_held(ok, 0.999 * bound, lim, kappa) == "ok"
        assert check_held(ok, -1.001 * bound, lim, kappa) == "off_path"
    assert e_d_bound(1 / 20.0, 10.0, 0.0) == 10.0  # share 0: e_d_max only


SEDAN = {"vehicle": {"m": 1450.0, "Iz": 2300.0, "a": 1.25, "b": 1.475, "r": 0.31, "mu": 0.9, "drivetrain": "rwd-fws"},
         "tire": {"kind": "fiala", "C_alpha_f": 110000.0, "C_alpha_r": 130000.0}}
"""The new user's own rear-driven sedan (no preset): /tmp/nu/sedan.toml."""


@pytest.mark.slow
def test_the_sedan_8_m_outside_a_20_m_circle_is_off_path(tmp_path, capsys):
    """The report's run: `ok` before while it ran 8 m outside R 20 m; now stopped where |e_d| passes R / 3 = 6.67 m
    (the bound's closed form), its stop line naming the share and the radius, exit 3."""
    import tomli_w
    from cli_helpers import cli

    cfg = tmp_path / "sedan.toml"
    cfg.write_bytes(tomli_w.dumps(SEDAN).encode())
    out = tmp_path / "run"
    rc, stdout, err = cli(capsys, ["run", "circle", "--config", cfg, "--plant", "double-track", "--controller",
                                   "rwd-sideslip", "--set", "path.radius=20", "--set", "scenario.v_ref=12.8",
                                   "--duration", "6", "--no-plots", "--out", out])
    assert rc == 3, stdout + err
    assert "status off_path" in stdout and "limits.e_d_share 0.333 of the path's radius 20 m" in stdout
    import json
    m = json.loads((out / "metrics.json").read_text())
    assert abs(m["stop_state"]["e_d_true"]) > 20.0 / 3 and m["max_abs_lateral_error"] <= 20.0 / 3


def test_a_lifted_wheel_is_a_metric_against_a_log_with_known_lift():
    """wheel_load_metrics on loads with a known lift: rl at 0 over rows 30-49 (20 steps of T), rr at 0 over
    45-59 (15): together 30 steps (30-59), first at t = 30 T; the least load 0."""
    from driftlab.sim import wheel_load_metrics

    T, n = 0.05, 100
    t = np.arange(n) * T
    fz = {w: np.full(n, 3500.0) for w in ("fl", "fr", "rl", "rr")}
    fz["rl"][30:50] = 0.0
    fz["rr"][45:60] = 0.0
    fz["fl"][70] = 12.5
    m = wheel_load_metrics({"t": t, **{f"Fz_{w}": v for w, v in fz.items()}}, T)
    assert m["wheel_lifted_s"] == pytest.approx(30 * T) and m["wheel_lift_time"] == pytest.approx(30 * T)
    assert m["wheel_lifted"] == ["rl", "rr"] and m["min_wheel_load_N"] == 0.0
    fz["rl"][:] = fz["rr"][:] = 3500.0
    m = wheel_load_metrics({"t": t, **{f"Fz_{w}": v for w, v in fz.items()}}, T)
    assert m == {"min_wheel_load_N": 12.5, "wheel_lifted_s": 0.0}
    assert wheel_load_metrics({"t": t}, T) == {}  # no wheels (the nominal plant): nothing claimed



# ---------------------------------------------------------------- 4. excite's metrics describe its own course

EXCITE_SHORT = ['controller.kind="excite"', "controller.ramp_s=2.0", "controller.steps=2", "controller.settle_s=1.0",
                'controller.scale="none"', "controller.drift_s=10.0"]


def test_excite_metrics_are_against_its_held_drifts_circle_not_circle30():
    """The lateral metrics of an excite run are those of the controller's own e_d (the held drift's circle, NaN
    before: the column its errors figure draws), computed here from the log itself; no laps or sections of
    circle30, which it never followed (before: max|e_d| hundreds of metres against circle30)."""
    from driftlab.excite import run_excite

    result = run_excite(load_config(None, EXCITE_SHORT))
    c, m = result.columns, result.metrics
    assert m["status"] == "ok" and m["follows_path"] is False
    held = np.isfinite(c["e_d"])
    assert held.any() and not held[0]  # NaN before the held drift
    assert m["max_abs_lateral_error"] == pytest.approx(float(np.max(np.abs(c["e_d"][held]))), rel=1e-12)
    assert m["rms_lateral_error"] == pytest.approx(float(np.sqrt(np.mean(c["e_d"][held] ** 2))), rel=1e-12)
    assert m["max_abs_lateral_error"] < 10.0  # the held drift's own circle, metres, not circle30's hundreds
    assert m["laps"] == [] and m["sections"] == [] and "curve_rms_lateral_error" not in m
    assert "laps_completed" not in m
    # the 20 s steady window reaches back before the 10 s held drift: no steady state on its circle
    assert m["steady_window_s"] > 10.0 and m["steady_state_exists"] is False


def test_an_excite_run_without_its_held_drift_claims_no_lateral_error():
    from driftlab.excite import run_excite

    m = run_excite(load_config(None, EXCITE_SHORT), 2.0).metrics
    assert m["max_abs_lateral_error"] is None and m["rms_lateral_error"] is None
    assert m["steady_state_lateral_error"] is None and m["steady_state_exists"] is False
    assert m["sections"] == []


# ---------------------------------------------------------------- 5. excite on a small car without its limits

RC = {"vehicle": {"m": 2.6, "Iz": 0.028, "a": 0.13, "b": 0.13, "r": 0.045, "mu": 0.8, "drivetrain": "4wd-4ws"},
      "tire": {"kind": "fiala", "C_alpha_f": 60.0, "C_alpha_r": 70.0}}
"""The new user's 2.6 kg car, no preset (/tmp/nu/rc.toml)."""


def _toml(path, tables):
    import tomli_w

    path.write_bytes(tomli_w.dumps(tables).encode())
    return path


def test_excite_on_a_small_car_with_the_paper_cars_limits_is_refused_in_one_line(tmp_path, capsys):
    """Before: stalled at 9 s of 41.8 (v 0.99 m/s < the paper car's v_min 1 m/s, its schedule carried to a car of
    1.6-3.2 m/s). Now refused up front: one line naming the limits and the fix, exit 2, nothing written."""
    from cli_helpers import cli, one_line

    out = tmp_path / "ex"
    rc, _, err = cli(capsys, ["excite", "--config", _toml(tmp_path / "rc.toml", RC), "--out", out, "--no-plots"])
    assert rc == 2
    one_line(err, "limits.v_min 1", "paper car's absolute limits", 'preset = "froude"')
    assert not out.exists()


def test_the_refusal_names_only_limits_the_user_left_at_the_paper_cars(tmp_path):
    """The car's own limits (here froude_scaled's, given by hand) pass; the check is not the car's size alone."""
    from driftlab.excite import check_limits_fit
    from driftlab.vehicles import froude_scaled

    lim = froude_scaled(2.6, 0.26, 0.045)["limits"]
    own = {**RC, "controller": {"kind": "excite"}, "limits": {"v_min": lim["v_min"], "omega_max": lim["omega_max"]}}
    check_limits_fit(load_config(_toml(tmp_path / "own.toml", own)))


@pytest.mark.slow
def test_excite_on_the_small_car_with_preset_froude_is_held(tmp_path, capsys):
    from cli_helpers import cli

    tables = {**RC, "vehicle": {**RC["vehicle"], "preset": "froude"}}
    rc, text, err = cli(capsys, ["excite", "--config", _toml(tmp_path / "rcf.toml", tables), "--out", tmp_path / "ex",
                                 "--no-plots"])
    assert rc == 0 and "status ok" in text, text + err


# ---------------------------------------------------------------- 6. a log resampled from a lower rate

def _smooth_log(t: np.ndarray) -> dict[str, np.ndarray]:
    """Smooth signals of a drive (closed forms, so any rate samples the same motion): a slow weave in beta and
    omega, a speed that rises, a steering ramp held then released (straight pieces, as a real manoeuvre has),
    constant zero rear steer and torques."""
    ramp = np.clip(t - 2.0, 0.0, 3.0) * 0.05 - np.clip(t - 8.0, 0.0, 3.0) * 0.05
    return {"t": t, "beta": -0.2 * np.sin(0.7 * t) ** 2, "omega": 0.3 + 0.1 * np.sin(1.3 * t), "v": 8.0 + 0.2 * t,
            "delta_f": ramp, "delta_r": np.zeros_like(t), "torque_f": 100 + 20 * np.cos(0.9 * t),
            "torque_r": np.zeros_like(t)}


@pytest.mark.parametrize("rate, ratio", [(20.0, 5), (100.0 / 3, 3), (10.0, 10)])
def test_a_linearly_resampled_log_is_named_with_its_original_rate(rate, ratio):
    from driftlab.log_checks import resampled

    t = np.arange(0.0, 20.0 + 1e-9, 0.01)
    coarse = np.arange(0.0, 20.0 + 1e-9, 1.0 / rate)
    src = _smooth_log(coarse)
    log = {"t": t, **{c: np.interp(t, coarse, v) for c, v in src.items() if c != "t"}}
    note = resampled(log, np.diff(t))
    assert note is not None and f"about {rate:.3g} Hz" in note and f"one sample in {ratio} only" in note, note
    assert "\n" not in note
    keep = np.ones(len(t), dtype=bool)
    keep[[101, 457, 1203, 1650]] = False  # four dropped rows (a logger's): every later row's index shifts, its time not
    dropped = {c: v[keep] for c, v in log.items()}
    note = resampled(dropped, np.diff(dropped["t"]))
    assert note is not None and f"one sample in {ratio} only" in note, note


@pytest.mark.parametrize("dt", [0.01, 0.05, 0.002])
def test_a_genuinely_sampled_log_is_not_called_resampled(dt):
    """The same motion sampled at its own rate (ramps and held values included): no warning."""
    from driftlab.log_checks import resampled

    t = np.arange(0.0, 20.0 + 1e-9, dt)
    assert resampled(_smooth_log(t), np.diff(t)) is None
    noisy = {c: v + (0.0 if c == "t" else 1e-4) * np.random.default_rng(1).standard_normal(len(t))
             for c, v in _smooth_log(t).items()}
    assert resampled(noisy, np.diff(t)) is None


def test_the_warning_reaches_identify_and_not_an_excite_run_folder(tmp_path, capsys):
    """Through read_log, a resampled CSV gets the warning among its notes; an excite run folder (the nominal plant's
    own samples) none."""
    from driftlab.excite import run_excite
    from driftlab.identify import read_log
    from driftlab.results import save_run

    t = np.arange(0.0, 20.0 + 1e-9, 0.01)
    coarse = np.arange(0.0, 20.0 + 1e-9, 0.05)
    src = _smooth_log(coarse)
    cols = {"t": t, **{c: np.interp(t, coarse, v) for c, v in src.items() if c != "t"}}
    path = tmp_path / "r.csv"
    path.write_text(",".join(cols) + "\n" + "\n".join(",".join(repr(float(cols[c][i])) for c in cols)
                                                      for i in range(len(t))) + "\n")
    notes = []
    read_log(path, notes)
    assert any(n.startswith("warning: ") and "about 20 Hz" in n for n in notes), notes
    save_run(tmp_path / "ex", run_excite(load_config(None, EXCITE_SHORT)), plots=False)
    notes = []
    read_log(tmp_path / "ex", notes)
    assert not any(n.startswith("warning: ") for n in notes), notes


# ---------------------------------------------------------------- 7. beta_ref judged without the start-up

def _start_up(duration: float, tau: float = 1.5, T: float = 0.05):
    """A drift commanded at -30 deg from t = 0 that the car reaches as 1 - exp(-t / tau) (a first-order start-up)."""
    t = np.arange(0.0, duration - 1e-9, T)
    ref = np.full(len(t), math.radians(-30.0))
    return t, {"t": t, "s_true": 10.0 * t, "beta": ref * (1.0 - np.exp(-t / tau)), "beta_ref": ref}


def test_a_10_s_run_is_judged_after_its_start_up_against_the_closed_form():
    """onset: |beta| = |beta_ref| / 2 at tau ln 2; judged from onset + 2 s: the mean of 30 exp(-t / tau) deg there,
    summed here over the same samples. The whole run's mean (the old judgement) is beyond 2 deg; the judged one
    within."""
    from driftlab.drift_metrics import drift_metrics
    from driftlab.paths import make_path
    from driftlab.sim import compute_metrics

    T, tau = 0.05, 1.5
    t, c = _start_up(10.0, tau, T)
    base = compute_metrics({**c, "e_d_true": np.zeros(len(t)), "omega": np.full(len(t), 0.3), "v": np.full(len(t), 10.0),
                            "util_f": np.zeros(len(t)), "util_r": np.zeros(len(t))}, T)
    m = drift_metrics(c, T, make_path("circle30"), base)
    onset = m["drift_onset_time"]
    assert onset == pytest.approx(tau * math.log(2.0), abs=T)
    since = onset + 2.0
    rows = t >= since - 1e-9
    closed = float(np.mean(30.0 * np.exp(-t[rows] / tau)))
    assert m["beta_ref_hold_since_s"] == pytest.approx(since) and m["beta_ref_hold_error_deg"] == pytest.approx(closed)
    assert base["mean_abs_beta_error_outside_reversals_deg"] > 2.0 and closed < 2.0 and m["beta_ref_held"] is True


def test_a_run_too_short_to_leave_its_start_up_is_not_judged():
    from driftlab.drift_metrics import HOLD_MIN_S, drift_metrics
    from driftlab.paths import make_path

    T = 0.05
    t, c = _start_up(3.0)
    m = drift_metrics(c, T, make_path("circle30"), {"steady_window_s": 3.0, "sections": []})
    assert m["beta_ref_held"] is None and "under the 2 s" in m["beta_ref_hold_missing"] and HOLD_MIN_S == 2.0
    t, c = _start_up(3.0, tau=50.0)  # never reaches half its command: no onset, judged whole, not held
    m = drift_metrics(c, T, make_path("circle30"), {"steady_window_s": 3.0, "sections": []})
    assert m["drift_onset_time"] is None and m["beta_ref_held"] is False


@pytest.mark.slow
@pytest.mark.parametrize("duration, held", [(10, True), (5, None)])
def test_short_sideslip_runs_give_no_false_warning(tmp_path, capsys, duration, held):
    """The report: every run of <= 10 s warned 'beta_ref not held' from its start-up. 10 s: judged after it, held;
    5 s: one note line that it cannot judge, no warning."""
    import json

    from cli_helpers import cli

    out = tmp_path / "r"
    rc, _, err = cli(capsys, ["run", "circle30", "--controller", "sideslip-mpc", "--duration", duration, "--no-plots",
                              "--out", out])
    assert rc == 0 and "beta_ref not held" not in err, err
    m = json.loads((out / "metrics.json").read_text())
    assert m["beta_ref_held"] is held
    assert ("beta_ref not judged" in err) == (held is None)
