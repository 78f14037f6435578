"""Steady metrics only where a steady state exists, the drift onset from the commanded drift, a beta_ref the car
cannot hold (issue 21 row 12): against closed forms and synthetic signals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab import drift_metrics as dm
from driftlab.cli.run import _state_summary
from driftlab.config import load_config
from driftlab.paths import build_path, table_for

T = 0.05


def _path(name: str):
    return build_path(load_config(None, parts={"path": table_for(name)}).path)


def _columns(duration: float, beta_deg, beta_ref_deg=None, v: float = 10.0) -> dict:
    t = np.arange(0.0, duration, T)
    c = {"t": t, "s_true": v * t, "beta": np.radians(np.broadcast_to(beta_deg(t) if callable(beta_deg) else beta_deg,
                                                                    t.shape).astype(float))}
    if beta_ref_deg is not None:
        ref = beta_ref_deg(t) if callable(beta_ref_deg) else np.full(t.shape, float(beta_ref_deg))
        c["beta_ref"] = np.radians(ref)
    return c


def _metrics(c: dict, window: float = 20.0) -> dict:
    t = c["t"]
    m = {"steady_window_s": min(window, t[-1] + T - t[0]), "sections": []}
    if "beta_ref" in c:
        steady = t >= t[-1] + T - m["steady_window_s"] - 1e-9
        err = np.degrees(c["beta"] - c["beta_ref"])
        m["steady_beta_error_deg"] = float(np.mean(err[steady]))
        m["mean_abs_beta_error_outside_reversals_deg"] = float(np.mean(np.abs(err)))
    return m


def test_a_circle_has_a_steady_state_a_figure8_and_a_track_do_not():
    for name, exists in (("circle30", True), ("figure8", False), ("track-sections", False)):
        path = _path(name)
        c = _columns(80.0, -30.0)
        assert dm.drift_metrics(c, T, path, _metrics(c))["steady_state_exists"] is exists, name


def test_steady_state_needs_constant_curvature_and_command():
    k = np.full(400, 1 / 30)
    assert dm.steady_state_exists(k)
    assert not dm.steady_state_exists(k * np.linspace(1.0, 1.05, 400))  # a 5 % curvature ramp (a spiral's)
    assert dm.steady_state_exists(k * np.linspace(1.0, 1.005, 400))  # within 1 %
    assert dm.steady_state_exists(np.zeros(400))  # a straight holds a state too
    assert not dm.steady_state_exists(k, np.radians(np.linspace(-30, -29, 400)))  # the command still moving
    assert not dm.steady_state_exists(np.empty(0))


@pytest.mark.parametrize("tau", [0.4, 1.0, 2.5])
def test_onset_of_a_first_order_response_to_a_commanded_step(tau):
    # beta_ref steps to -30 deg at 6 s; beta = beta_ref (1 - exp(-(t - 6) / tau)) reaches half of it at 6 + tau ln 2
    step = 6.0
    c = _columns(40.0, lambda t: np.where(t >= step, -30.0 * (1 - np.exp(-(t - step) / tau)), 0.0),
                 lambda t: np.where(t >= step, -30.0, 0.0))
    onset = dm.drift_metrics(c, T, _path("circle30"), _metrics(c))["drift_onset_time"]
    assert step + tau * math.log(2) <= onset < step + tau * math.log(2) + T + 1e-9


def test_onset_ignores_grip_sideslip_and_the_wrong_sign():
    t = np.arange(0.0, 20.0, T)
    small = np.radians(np.full(t.shape, -3.0))  # a 3 deg command is grip, not a drift
    assert dm.commanded_drift_onset(t, small, small) is None
    ref = np.radians(np.full(t.shape, -30.0))
    assert dm.commanded_drift_onset(t, -ref, ref) is None  # beta of the other sign never begins the drift
    # a sideslip that crosses zero at each reversal (the sign rule's undoing) still begins once, at the first
    beta = np.radians(-30.0 * np.sign(np.sin(2 * np.pi * (t - 2.0) / 8.0)) * (t >= 2.0))
    assert dm.commanded_drift_onset(t, beta, beta) == pytest.approx(2.0 + T, abs=1e-9)


@pytest.mark.parametrize("error,held", [(0.5, True), (-1.9, True), (3.0, False), (-8.0, False)])
def test_a_beta_ref_the_car_cannot_hold_is_a_metric(error, held):
    c = _columns(80.0, -30.0 + error, -30.0)
    m = dm.drift_metrics(c, T, _path("circle30"), _metrics(c))
    assert m["beta_ref_held"] is held
    assert m["steady_beta_ref_deg"] == pytest.approx(-30.0)


def test_section_beta_is_the_mean_over_each_kind():
    c = _columns(10.0, lambda t: np.where(t < 4.0, -20.0, 2.0))
    sections = [{"kind": "curve", "t_start": 0.0, "t_end": 4.0}, {"kind": "straight", "t_start": 4.0, "t_end": 10.0}]
    out = dm.section_beta(c, sections)
    assert out["curve_mean_abs_beta_deg"] == pytest.approx(20.0) and out["straight_mean_abs_beta_deg"] == pytest.approx(2.0)


def test_the_summary_line_shows_steady_values_only_where_they_exist():
    m = {"steady_state_exists": True, "steady_window_s": 20.0, "steady_state_lateral_error": 0.01,
         "steady_sideslip_deg": -22.0, "steady_beta_ref_deg": -30.0, "steady_beta_error_deg": 8.0,
         "steady_yaw_rate": 0.33, "steady_speed": 10.0}
    line = _state_summary(m, 20.0)
    assert "beta -22.0 deg (beta_ref -30.0, steady beta - beta_ref +8.0 deg)" in line
    m2 = {**m, "steady_state_exists": False, "curve_rms_lateral_error": 0.2, "curve_mean_abs_beta_deg": 15.0,
          "straight_rms_lateral_error": 0.1, "straight_mean_abs_beta_deg": 1.0}
    line2 = _state_summary(m2, 20.0)
    assert "steady" not in line2.replace("no steady state", "") and "curves RMS 0.200 m mean|beta| 15.0 deg" in line2
