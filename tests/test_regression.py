"""Closed-loop regression on the full runs behind the README's headline rows.

Bounds: the paper's for circle30 on the nominal plant (driftlab.paper.CIRCLE30_BOUNDS);
issue 3's acceptance for the double-track plant (sustained drift, max |e_d| <= 2.41 m,
RMS <= 0.5 m, |steady state| <= 0.3 m) and for the nominal spiral (|beta| >= 20 deg from
25 s on, max |e_d| <= 3 m). The double-track spiral: held in drift with the default handling of a
saturated steering axle (``controller.saturation = "projected"``, issue 10 item 4), and, with eq. 20 of
the command as written (``"command"``), spun out at the time the docs report, so that a change to
either is seen and reported, not silently absorbed.
"""

from __future__ import annotations

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.paper import CIRCLE30_BOUNDS
from driftlab.sim import simulate

pytestmark = pytest.mark.slow  # full-length closed loops: make check


def run(path: str, plant: str):
    return simulate(load_config(None, [f'path.kind="{path}"', f'plant.kind="{plant}"']), progress=False, prediction_times=())


def drifting(r, t_from: float, beta_min_deg: float) -> bool:
    late = r["t"] >= t_from
    beta, omega = r["beta"][late], r["omega"][late]
    return bool(np.all(beta * omega < 0) and np.all(np.abs(np.degrees(beta)) >= beta_min_deg))


def test_circle30_nominal_within_the_papers_bounds():
    m = run("circle", "nominal").metrics
    assert m["status"] == "ok" and m["duration"] == 80.0
    assert m["max_abs_lateral_error"] <= CIRCLE30_BOUNDS["max_abs_lateral_error"]
    assert m["rms_lateral_error"] <= CIRCLE30_BOUNDS["rms_lateral_error"]
    assert abs(m["steady_state_lateral_error"]) <= CIRCLE30_BOUNDS["abs_steady_state_lateral_error"]


def test_circle30_double_track_holds_the_drift_within_issue_3s_bounds():
    r = run("circle", "double-track")
    m = r.metrics
    assert m["status"] == "ok" and m["qp_failures"] == 0
    assert drifting(r, 60.0, 25.0)
    assert m["max_abs_lateral_error"] <= 2.41 and m["rms_lateral_error"] <= 0.5
    assert abs(m["steady_state_lateral_error"]) <= 0.3


def test_spiral_nominal_held_in_drift():
    r = run("spiral", "nominal")
    assert r.metrics["status"] == "ok" and r.metrics["duration"] == 60.0
    assert drifting(r, 25.0, 20.0)
    assert r.metrics["max_abs_lateral_error"] <= 3.0


def test_spiral_double_track_held_in_drift_with_the_projected_handling():
    """Issue 10 item 4 (docs/paper-gaps.md): the wheel force projected onto the friction circle at the steering
    limit holds the spiral on the double-track plant in drift, max |e_d| within the paper's circle30 2.41 m (the
    paper gives the spiral no bound; its RMS and steady state are above issue 3's circle30 double-track bounds)."""
    r = run("spiral", "double-track")
    m = r.metrics
    assert m["status"] == "ok" and m["duration"] == 60.0
    assert drifting(r, 25.0, 20.0)
    assert m["max_abs_lateral_error"] <= 2.41  # the paper's circle30 bound
    # as reported (docs/paper-gaps.md's saturation table): RMS 0.633 m, steady state -0.505 m
    assert m["rms_lateral_error"] == pytest.approx(0.633, rel=0.1)
    assert m["steady_state_lateral_error"] == pytest.approx(-0.505, rel=0.1)


def test_spiral_double_track_with_eq_20_of_the_command_spins_as_reported():
    """eq. 20 of the commanded force as written: the rear wind-up spins the car (README, docs/paper-gaps.md)."""
    m = simulate(load_config(None, ['path.kind="spiral"', 'plant.kind="double-track"', 'controller.saturation="command"']),
                 progress=False, prediction_times=()).metrics
    assert m["status"] == "spun_out"
    assert m["stopped_at"] == pytest.approx(34.6, abs=0.5)
