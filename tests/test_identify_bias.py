"""The rates fit's differencing bias (not in the paper; docs/identification.md, eq. I.48-I.51): the filter's error
against its closed-form leading term on smooth laws, the predicted bias against the true error of fits to logs that
scipy's DOP853 integrated (not identify's RK4) at two steps, and no bias where the motion is a straight line."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_identify import TRUTH, VEH, spaced, synthetic_log
from test_log_checks import write_csv

from driftlab.config import TireParams
from driftlab.identify import TYRE_CONSTANTS, belief_vector, fit_tyre, step_measurement
from driftlab.identify_bias import differencing_errors, propagated_bias

A, WA, B, WB = 0.3, 2.0, 0.4, 3.0
V0, V1, V3 = 10.0, 0.5, 0.2
"""beta = A sin(WA t), omega = B cos(WB t), v = V0 + V1 t + V3 t^3 (rad, rad/s, m/s): a smooth law with closed-form
derivatives."""


def smooth_law(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x, x', x'', x''') of the law at t."""
    s, c, s2, c2 = math.sin(WA * t), math.cos(WA * t), math.sin(WB * t), math.cos(WB * t)
    return (np.array((A * s, B * c2, V0 + V1 * t + V3 * t ** 3)),
            np.array((A * WA * c, -B * WB * s2, V1 + 3 * V3 * t ** 2)),
            np.array((-A * WA ** 2 * s, -B * WB ** 2 * c2, 6 * V3 * t)),
            np.array((-A * WA ** 3 * c, B * WB ** 3 * s2, 6 * V3)))


def filter_errors(step: float, tm: float = 0.7):
    """The filter's errors over the step [tm - step/2, tm + step/2] (mean state less x(tm), measurement less y at
    tm), and their leading terms written out: T^2/8 x'' for the mean; the differences' T^2/24 x''' and the mean's
    T^2/8 x'' carried through y_1 = m v (beta' + omega) (I.48)."""
    m, Iz = VEH.m, VEH.Iz
    x, d1, d2, d3 = smooth_law(tm)
    x0, x1 = smooth_law(tm - step / 2)[0], smooth_law(tm + step / 2)[0]
    mean, y = step_measurement(x0, x1, step, m, Iz)
    exact_y = np.array((m * x[2] * (d1[0] + x[1]), Iz * d1[1], m * d1[2]))
    dmean, ddiff = step ** 2 / 8 * d2, step ** 2 / 24 * d3
    lead_y = np.array((m * (dmean[2] * (d1[0] + x[1]) + x[2] * (ddiff[0] + dmean[1])), Iz * ddiff[1], m * ddiff[2]))
    return np.array(mean) - x, np.array(y) - exact_y, dmean, lead_y


def test_the_filters_error_is_its_closed_form_leading_term():
    for step in (0.05, 0.025):
        dmean, dy, lead_mean, lead_y = filter_errors(step)
        assert dmean == pytest.approx(lead_mean, rel=(WB * step) ** 2)  # the next term: O(T^4) against T^2
        assert dy == pytest.approx(lead_y, rel=(WB * step) ** 2)
    coarse, fine = filter_errors(0.05)[1], filter_errors(0.025)[1]
    assert fine / coarse == pytest.approx(np.full(3, 0.25), rel=0.01)


def test_the_filter_is_exact_on_a_straight_line():
    x0, x1 = np.array((-0.2, 0.3, 8.0)), np.array((-0.25, 0.32, 8.4))
    mean, y = step_measurement(x0, x1, 0.05, VEH.m, VEH.Iz)
    rates = (x1 - x0) / 0.05
    exact = (VEH.m * mean[2] * (rates[0] + mean[1]), VEH.Iz * rates[1], VEH.m * rates[2])
    assert np.asarray(mean) == pytest.approx(0.5 * (x0 + x1), abs=1e-15)
    assert np.asarray(y) == pytest.approx(exact, rel=1e-14)


def test_a_straight_line_of_the_model_has_no_differencing_bias():
    """Straight ahead under a constant drive torque (beta = omega = 0, no steering): eq. 1 gives v' = F_x / m, a
    constant, so the motion is a straight line in (beta, omega, v) and its differences are exact."""
    n = 50
    x0 = np.column_stack((np.zeros(n), np.zeros(n), np.linspace(5.0, 15.0, n)))
    cmd = np.column_stack((np.zeros(n), np.zeros(n), np.full(n, 400.0), np.full(n, 700.0)))
    theta = np.array([TRUTH[k] for k in ("mu", "B_f", "C_f", "B_r", "C_r")])
    slots = np.array([c[1] for c in TYRE_CONSTANTS["mf"]])
    eps = differencing_errors(theta, slots, False, x0, np.full(n, 0.05), cmd, belief_vector(VEH, TireParams()),
                              np.ones(3))
    assert np.max(np.abs(eps)) < 1e-9  # N, of forces of 380 N
    J = np.random.default_rng(1).normal(size=(3 * n, 5))
    assert np.all(propagated_bias(J, eps) == pytest.approx(0.0, abs=1e-12))


STEPS = (0.02, 0.01)
"""Two steps in the asymptotic range: at 0.05 s, on these states up to twice the peak slip, the first-order bias
(I.50) explains two thirds of the error (measured: 0.248 of truth in norm, 0.083 left)."""


@pytest.fixture(scope="module")
def fits():
    """The rates fit of the same 200 random states and commands integrated over each of STEPS by DOP853."""
    return {step: fit_tyre(synthetic_log(200, 2.0, 2.0, step=step), VEH) for step in STEPS}


def relative(fit, what) -> np.ndarray:
    """The fit's errors against TRUTH (``what`` "error") or its predicted bias ("bias"), as shares of the truth."""
    return np.array([(fit.values[k] - v if what == "error" else fit.bias[k]) / v for k, v in TRUTH.items()])


def test_the_predicted_bias_is_the_rates_error_and_falls_with_t_squared(fits):
    """The bias explains the error to a tenth; both fall as T^2, about 4 times at half the step (measured 3.4 and
    3.2: the axles' friction circle under drive is a kink of the force, not smooth within a step, and adds some of
    a lower order); what the correction leaves falls faster (O(T^4) predicted, 16 times; measured 7)."""
    coarse, fine = STEPS
    err = {s: relative(f, "error") for s, f in fits.items()}
    bias = {s: relative(f, "bias") for s, f in fits.items()}
    left = {s: np.linalg.norm(err[s] - bias[s]) for s in STEPS}
    for s in STEPS:
        assert left[s] < 0.1 * np.linalg.norm(err[s])
    assert 0.2 < np.linalg.norm(err[fine]) / np.linalg.norm(err[coarse]) < 0.36
    assert 0.2 < np.linalg.norm(bias[fine]) / np.linalg.norm(bias[coarse]) < 0.36
    assert left[fine] < left[coarse] / 5


def test_the_printed_uncertainty_adds_the_bias_to_the_standard_error(fits):
    f = fits[STEPS[0]]
    for name in TRUTH:
        assert f.uncertainty(name) == pytest.approx(math.hypot(f.sd[name], f.bias[name]), rel=1e-15)
        assert abs(f.values[name] - TRUTH[name]) < 2 * f.uncertainty(name)
    pred = fit_tyre(synthetic_log(20, 2.0, 2.0), VEH, method="prediction")
    assert pred.bias is None and pred.uncertainty("mu") == pred.sd["mu"]


def test_the_cli_prints_one_line_an_estimate_with_the_bias_in_quadrature(tmp_path, capsys):
    import re

    from driftlab.cli import main

    log = spaced(synthetic_log(200, 2.0, 2.0))
    out = tmp_path / "belief.toml"
    assert main(["identify", write_csv(tmp_path / "log.csv", log), "--vehicle", "paper", "--out", str(out), "--no-figure",
                 "--no-method-check"]) == 0
    lines = {m.group(1): m.groups()[1:] for m in re.finditer(
        r"^  (\S+) +(\S+) \+- (\S+) \S+ \(sd (\S+), bias (\S+)\)$", capsys.readouterr().out, re.M)}
    assert set(lines) == set(TRUTH)
    for name, (value, u, sd, bias) in lines.items():
        assert float(u) == pytest.approx(math.hypot(float(sd), float(bias)), rel=2e-3)  # as printed, 3 digits
        assert abs(float(value) - TRUTH[name]) <= 2 * float(u)
