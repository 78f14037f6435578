"""identify's error bars and its refusals of what a log cannot say (not in the paper; docs/identification.md eq.
I.40-I.47): the Newey-West standard error against a Monte Carlo of a regression with AR(1) noise of known rho (the
white-noise one too small by the closed form), torques in the wrong unit refused by name on every shipped car,
and a yaw inertia the axle model cannot carry on the double-track plant refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from driftlab.covariance import hac_covariance, iid_covariance, standard_errors
from driftlab.errors import DriftlabInputError


def _ar1(rng, n: int, rho: float) -> np.ndarray:
    """A stationary AR(1) series of unit innovations: e_k = rho e_(k-1) + w_k, e_0 of the stationary variance."""
    w = rng.normal(size=n)
    w[0] /= math.sqrt(1.0 - rho * rho)
    return lfilter([1.0], [1.0, -rho], w)


RHO, PHI, N, DRAWS = 0.8, 0.5, 2000, 300
"""The noise's and the regressor's AR(1) coefficients (the excite logs' residuals: 0.76-0.89 at lag 1), steps,
Monte Carlo draws (the spread's own relative error 1 / sqrt(2 DRAWS) = 4 %)."""


def test_the_newey_west_error_matches_the_spread_over_draws_and_the_white_one_is_short_by_the_closed_form():
    """y = 1 + 2 x + e, e AR(1) rho, x AR(1) phi. Var of the estimate of a regressor with AR(1) coefficient phi is
    the white one times (1 + rho phi) / (1 - rho phi) (eq. I.42): the intercept (phi = 1) by sqrt((1 + rho) /
    (1 - rho)) = 3, the slope by sqrt(1.4 / 0.6). The Bartlett weights bias the sandwich low by about
    2 rho / ((1 - rho^2)(L + 1)) of the variance (6 % of the standard error at L ~ 38; the fitted intercept takes a
    further (L + 1) / n, 1 %) and the spread of 300 draws is itself known to 4 %: the reported error within 15 %
    (measured 0.87-0.94 of the spread for the intercept over six seeds, 0.95-1.05 for the slope)."""
    rng = np.random.default_rng(23)
    est, hac, iid, lags = [], [], [], []
    new = np.zeros(N, dtype=bool)
    new[0] = True
    for _ in range(DRAWS):
        x = _ar1(rng, N, PHI)
        X = np.column_stack((np.ones(N), x))
        y = X @ (1.0, 2.0) + _ar1(rng, N, RHO)
        b = np.linalg.lstsq(X, y, rcond=None)[0]
        r = X @ b - y  # identify's sign: model minus measurement
        cov, L = hac_covariance(X, r, 1, new)
        est.append(b)
        hac.append(standard_errors(cov))
        iid.append(standard_errors(iid_covariance(X, r)))
        lags.append(L)
    spread = np.std(est, axis=0, ddof=1)
    reported = np.sqrt(np.mean(np.square(hac), axis=0))
    white = np.sqrt(np.mean(np.square(iid), axis=0))
    np.testing.assert_allclose(reported / spread, 1.0, atol=0.15)
    closed = np.sqrt([(1 - RHO) / (1 + RHO), (1 - RHO * PHI) / (1 + RHO * PHI)])
    np.testing.assert_allclose(white / spread, closed, rtol=0.08)
    assert 20 < np.mean(lags) < 80  # Andrews' rule (I.44): 1.1447 (alpha n)^(1/3) = 38 at rho 0.8, n 2000


def test_white_noise_gets_the_textbook_error_and_lags_never_cross_a_gap():
    """With white residuals the sandwich is s^2 (J'J)^-1 to its sampling error; a log of separate pairs (every
    step its own stretch) gets no lag at all, so a gap between two stretches is never read as correlation."""
    rng = np.random.default_rng(5)
    n = 4000
    X = np.column_stack((np.ones(n), rng.normal(size=n)))
    r = rng.normal(size=n)
    one = np.zeros(n, dtype=bool)
    one[0] = True
    cov, _ = hac_covariance(X, r, 1, one)
    np.testing.assert_allclose(standard_errors(cov), standard_errors(iid_covariance(X, r)), rtol=0.1)
    cov, L = hac_covariance(X, np.repeat(r[::2], 2), 1, np.ones(n, dtype=bool))
    assert L == 0
    cov_lagged, _ = hac_covariance(X, np.repeat(r[::2], 2), 1, np.ones(n, dtype=bool), lags=10)
    np.testing.assert_allclose(cov_lagged, cov)


def test_a_parameter_the_residuals_do_not_see_has_an_infinite_error():
    X = np.column_stack((np.ones(50), np.zeros(50)))
    sd = standard_errors(hac_covariance(X, np.linspace(-1, 1, 50), 1, np.eye(1, 50, dtype=bool)[0])[0])
    assert np.isfinite(sd[0]) and sd[1] == np.inf


def test_the_inertia_refusal_says_why():
    from driftlab.identify_checks import check_inertia

    check_inertia(1500.0, 70.0, 300.0, 300.0)  # 4.7 %: accepted
    with pytest.raises(DriftlabInputError, match="yaw moment leaves 300 N m.*four-wheel car"):
        check_inertia(1500.0, 700.0, 300.0, 250.0)
    with pytest.raises(DriftlabInputError, match="does not carry the yaw inertia; it needs yaw accelerations"):
        check_inertia(1500.0, 700.0, 300.0, 0.0)


CARS = [("paper", "nominal", ()), ("paper", "double-track", ()), ("rwd-sedan", "nominal", ()),
        ("rwd-sedan", "double-track", ()), ("rc-10", "nominal", ("limit-pulse",)), ("rc-10", "double-track", ("limit-pulse",))]
"""Every shipped preset on both plants (the rc-10 with the profile its identification needs)."""


def _excite_log(preset: str, plant: str, profile=(), duration=None, extra=()):
    from driftlab.config import load_config
    from driftlab.control import profile_sets
    from driftlab.excite import run_excite

    sets = ['controller.kind="excite"', f'vehicle.preset="{preset}"', f'plant.kind="{plant}"', *extra,
            *(s for p in profile for s in profile_sets("excite", p))]
    cfg = load_config(None, sets)
    return run_excite(cfg, duration).columns, cfg


@pytest.mark.slow
@pytest.mark.parametrize("preset, plant, profile", CARS)
def test_right_torque_units_pass_on_every_car_and_a_factor_of_1000_is_refused_by_name(preset, plant, profile):
    """The manoeuvre's first speed segment (its straights: settle and the drive and brake pulses) is enough: the
    force the torques imply explains m times the measured acceleration there (eq. I.45) in N m, within a factor of
    2 (measured 0.67-1.0), and is 1000 times off in kN m or N mm."""
    from driftlab.identify import vehicle_samples
    from driftlab.identify_checks import check_torque_units, torque_scale

    log, cfg = _excite_log(preset, plant, profile, cfg_segment(preset, plant, profile))
    body = cfg.controller.vehicle
    _, samples = vehicle_samples(log, body)
    driven = ("torque_r",) if preset == "rwd-sedan" else ("torque_f", "torque_r")
    slope, corr, n = torque_scale(*samples, body)
    assert 0.5 < slope < 1.1 and corr > 0.9 and n >= 20
    check_torque_units(*samples, body, driven)
    for factor, unit in ((1e-3, "kN m"), (1e3, "N mm")):
        x0, x1, dt, cmd = samples
        wrong = cmd * np.array((1.0, 1.0, factor, factor))
        with pytest.raises(DriftlabInputError, match=f"{' and '.join(driven)} are likely in {unit}, not N m"):
            check_torque_units(x0, x1, dt, wrong, body, driven)
    # a factor no unit is (k_tau is also m_given / m_true: another car's body reads so): named as a disagreement
    x0, x1, dt, cmd = samples
    with pytest.raises(DriftlabInputError, match=f"{' and '.join(driven)} and the body do not agree: .*another car's"):
        check_torque_units(x0, x1, dt, cmd * np.array((1.0, 1.0, 3333.0, 3333.0)), body, driven)


def cfg_segment(preset: str, plant: str, profile=()) -> float:
    """The duration of the manoeuvre's first speed segment for that car (its scaled ``segment_s``)."""
    from driftlab.config import load_config
    from driftlab.control import profile_sets

    sets = ['controller.kind="excite"', f'vehicle.preset="{preset}"', f'plant.kind="{plant}"',
            *(s for p in profile for s in profile_sets("excite", p))]
    return load_config(None, sets).controller.params.segment_s()


@pytest.mark.slow
def test_the_cli_refuses_torques_in_kn_m_in_one_line(tmp_path, capsys):
    from driftlab.cli import main

    log, _ = _excite_log("paper", "nominal", duration=cfg_segment("paper", "nominal"))
    csv = tmp_path / "kNm.csv"
    cols = ("t", "beta", "omega", "v", "delta_f", "delta_r", "torque_f", "torque_r")
    rows = zip(*(np.asarray(log[c]) * (1e-3 if c.startswith("torque") else 1.0) for c in cols))
    csv.write_text(",".join(cols) + "\n" + "\n".join(",".join(repr(float(x)) for x in row) for row in rows) + "\n")
    assert main(["identify", str(csv), "--vehicle", "paper", "--out", str(tmp_path / "b.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "torque_f and torque_r are likely in kN m" in err[0]
    assert not (tmp_path / "b.toml").exists()


@pytest.mark.slow
@pytest.mark.parametrize("preset, kind", [("paper", "mf"), ("rwd-sedan", "fiala")])
def test_a_double_track_log_does_not_give_the_axle_model_an_inertia(preset, kind):
    """The excite log of the double-track plant (four wheels, load transfer): the axle model's yaw moment misfits
    it and the fit's I_z is far off (measured: paper 10459 against 1536.7 kg m^2; rwd-sedan 2104 against 1300, the
    new-user trial's 62 %, whose white error of 1.3 % had let it through); its Newey-West error (54 %, 6.1 %) says
    so: refused, naming the misfit."""
    from driftlab.identify import fit_tyre

    log, cfg = _excite_log(preset, "double-track")
    with pytest.raises(DriftlabInputError, match="not identifiable from this log: the model's yaw moment leaves"):
        fit_tyre(log, cfg.controller.vehicle, kind=kind, fit_Iz=True, method="prediction")


@pytest.mark.slow
def test_an_eq1_log_gives_its_inertia():
    """The paper car's first two speed segments on the nominal plant (eq. 1) with I_z 1.3 times the body's:
    recovered from the body's value to 1e-4, its error within the 5 %."""
    from driftlab.identify import fit_tyre

    body = 1536.7
    Iz = 1.3 * body
    log, cfg = _excite_log("paper", "nominal", extra=(f"vehicle.Iz={Iz}", f"controller.vehicle.Iz={body}"),
                           duration=2 * cfg_segment("paper", "nominal"))
    fit = fit_tyre(log, cfg.controller.vehicle, fit_Iz=True, method="prediction")
    assert fit.values["Iz"] == pytest.approx(Iz, rel=1e-4) and fit.sd["Iz"] < 0.05 * Iz


@pytest.mark.parametrize("L", [1, 2, 3, 5, 8])
def test_the_bartlett_weights_keep_the_variance_of_an_alternating_residual_at_its_closed_form(L):
    """The mean of a residual alternating +-1 (the most negative autocorrelation): the lag sums are
    (n - l)(-1)^l, so eq. I.43's meat is n + 2 sum_l (1 - l / (L + 1)) (n - l)(-1)^l, never negative (the Bartlett
    kernel's Fourier transform, Fejer's, is >= 0: Newey and West 1987); uniform weights would give n - 2 (n - 1) < 0
    at L = 1."""
    n = 400
    r = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    J = np.ones((n, 1))
    new = np.zeros(n, dtype=bool)
    new[0] = True
    meat = n + 2 * sum((1 - lag / (L + 1)) * (n - lag) * (-1) ** lag for lag in range(1, L + 1))
    assert meat >= 0
    cov, lags = hac_covariance(J, r, 1, new, lags=L)
    assert lags == L
    assert cov[0, 0] == pytest.approx(meat * n / (n - 1) / n ** 2, rel=1e-12, abs=1e-18)


def test_the_newey_west_covariance_is_positive_semidefinite_on_any_scores():
    rng = np.random.default_rng(5)
    for _ in range(20):
        n, p = 60, 3
        J = rng.normal(size=(n, p))
        r = rng.normal(size=n) * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)  # negatively correlated scores
        new = np.zeros(n, dtype=bool)
        new[0] = True
        cov, _ = hac_covariance(J, r, 1, new, lags=int(rng.integers(1, 10)))
        assert np.linalg.eigvalsh(0.5 * (cov + cov.T)).min() >= -1e-12 * np.abs(cov).max()


def _straight_log(scale: float):
    """A straight run of eq. 1 (beta = omega = 0, steering 0): v' = ((torque_f + torque_r) / r - drag) / m with
    torques swinging between drive and brake, the torques then written ``scale`` times their N m values."""
    from driftlab.config import VehicleParams

    vehicle = VehicleParams()
    n, dt, drag = 400, 0.05, 150.0
    t = np.arange(n) * dt
    torque = 600.0 * np.sin(0.7 * t) + 200.0 * np.sin(2.3 * t)  # N m per axle
    v = np.empty(n + 1)
    v[0] = 12.0
    for k in range(n):
        v[k + 1] = v[k] + dt * (2 * torque[k] / vehicle.r - drag) / vehicle.m
    x = np.column_stack((np.zeros(n + 1), np.zeros(n + 1), v))
    cmd = np.column_stack((np.zeros(n), np.zeros(n), scale * torque, scale * torque))
    return x[:-1], x[1:], np.full(n, dt), cmd, vehicle


@pytest.mark.parametrize("scale, unit", [(1e-3, "kN m"), (1e3, "N mm"), (1e-2, "hN m")])
def test_torques_in_another_unit_are_refused_by_the_force_they_imply(scale, unit):
    """On a straight of eq. 1 the torques' force explains m v' exactly (slope 1 after the drag's intercept): in
    N m the check passes; written 1000x smaller (kN m) the slope is 1000, and so on, each refused by its unit."""
    from driftlab.identify_checks import check_torque_units, torque_scale

    x0, x1, dt, cmd, vehicle = _straight_log(1.0)
    slope, corr, steps = torque_scale(x0, x1, dt, cmd, vehicle)
    assert slope == pytest.approx(1.0, rel=1e-9) and corr > 0.999 and steps == 400
    check_torque_units(x0, x1, dt, cmd, vehicle, ("torque_f", "torque_r"))
    x0, x1, dt, cmd, vehicle = _straight_log(scale)
    assert torque_scale(x0, x1, dt, cmd, vehicle)[0] == pytest.approx(1 / scale, rel=1e-9)
    with pytest.raises(DriftlabInputError, match=f"likely in {unit}, not N m"):
        check_torque_units(x0, x1, dt, cmd, vehicle, ("torque_f", "torque_r"))


def test_a_shape_factor_on_its_bound_is_named_as_the_curve_never_turning_over():
    """eq. 2's peak slip tan(pi / 2C) / |B| runs to infinity as C -> 1: the refusal says there is no peak below 90
    deg instead of printing an angle of 10^5 deg; a C on its bound is named as a shape factor the log does not fix."""
    from driftlab.config import load_config
    from driftlab.identify import _check_explained, _check_peaks

    body = load_config(None).controller.vehicle
    mid = np.array([[-0.01, 0.3, 10.0]] * 30)  # a gentle turn: slips of a degree
    cmd = np.zeros((30, 4))
    th = np.array([1.0, -200.0, 1.5, -10.0, 1.0 + 1e-7])  # the front past its peak; C_r a hair above its bound 1
    with pytest.raises(DriftlabInputError, match="no peak below 90 deg: the fitted curve never turns over"):
        _check_peaks(th, "mf", mid, cmd, body)
    names = ("mu", "B_f", "C_f", "B_r", "C_r")
    with pytest.raises(DriftlabInputError, match=r"C_r on its bound \(1\).*a shape factor"):
        _check_explained(th, names, [0.05, -np.inf, 1.0 + 1e-6, -np.inf, 1.0 + 1e-7], [3.0, -1e-3, 2.0, -1e-3, 2.0], 0.01)
