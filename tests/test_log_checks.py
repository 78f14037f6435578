"""A log's checks before identification (not in the paper; docs/identification.md, "What a log may hold"): a gap
is never fitted across, a time base in ms, rows out of order, repeats, missing cells, units other than SI, and the
other columns a logger writes (body velocity, per-wheel torques, a rear-driven car without rear steer)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from test_identify import FIALA, T, VEH, eq1, fiala_force

from driftlab.config import VehicleParams
from driftlab.errors import DriftlabInputError
from driftlab.identify import LOG_COLUMNS, fit_tyre, log_samples, read_log
from driftlab.models.bicycle import axle_velocity_angles


def continuous_log(n: int, seed: int = 5, reach: float = 1.6, rwd: bool = False) -> dict[str, np.ndarray]:
    """n rows T apart of one trajectory of eq. 1 (FIALA's truth, DOP853 at 1e-12), the command held over each step:
    slips random within ``reach`` times each axle's sliding slip about those that pull the drift back to beta -0.2
    and omega v / 20; the drive holds v near 10 m/s. ``rwd``: no rear steer, no front drive."""
    rng = np.random.default_rng(seed)
    mu = FIALA["mu"]
    peaks = [math.atan(3 * mu * Fz / FIALA[c]) for Fz, c in ((VEH.Fz_f, "C_alpha_f"), (VEH.Fz_r, "C_alpha_r"))]
    forces = [lambda d, q, a_, Fz=VEH.Fz_f: fiala_force(d, q, a_, Fz, mu, FIALA["C_alpha_f"]),
              lambda d, q, a_, Fz=VEH.Fz_r: fiala_force(d, q, a_, Fz, mu, FIALA["C_alpha_r"])]
    x = np.array((-0.2, 0.5, 10.0))
    rows = []
    for k in range(n):
        beta, omega, v = x
        tf, tr = axle_velocity_angles(beta, omega, v, VEH.a, VEH.b)
        af = peaks[0] * (rng.uniform(-1, 1) * reach + 2.0 * (omega - v / 20.0))
        ar = peaks[1] * (rng.uniform(-1, 1) * reach + 2.0 * (beta + 0.2))
        q = VEH.m * VEH.r * 0.5 * (10.0 - v) + rng.uniform(-300, 300)
        u = (tf - af, 0.0 if rwd else tr - ar, 0.0 if rwd else q, 2 * q if rwd else q)
        rows.append((k * T, *x, *u))
        x = solve_ivp(lambda _t, s: eq1(s, u, forces, VEH.Iz), (0.0, T), x, method="DOP853", rtol=1e-12,
                      atol=1e-12).y[:, -1]
    a = np.array(rows)
    return {c: a[:, i] for i, c in enumerate(LOG_COLUMNS)}


@pytest.fixture(scope="module")
def log():
    return continuous_log(240)


def write_csv(path, cols: dict[str, np.ndarray], header_sep: str = ",") -> str:
    names = list(cols)
    lines = [header_sep.join(names)] + [",".join(repr(float(cols[c][i])) for c in names) for i in range(len(cols[names[0]]))]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(path)


def rel(fit) -> float:
    return max(abs(fit.values[k] / FIALA[k] - 1.0) for k in FIALA)


def take(log, rows) -> dict[str, np.ndarray]:
    return {c: v[rows] for c, v in log.items()}


def test_a_gap_splits_the_log_and_is_never_fitted_as_a_step(log, tmp_path):
    gap = np.r_[0:110, 130:240]  # 1 s of rows missing
    gapped = take(log, gap)
    x0, x1, dt, cmd = log_samples(gapped)
    assert len(dt) == 218 and dt.max() < 1.01 * T  # 109 steps in each half, none across the gap
    fit = fit_tyre(gapped, VEH, kind="fiala", method="prediction")
    # the two halves joined only within each: a row of NaN between them drops the junction by another path
    halves = {c: np.r_[v[:110], np.nan, v[130:]] for c, v in log.items()}
    halves["t"] = np.r_[log["t"][:110], log["t"][110], log["t"][130:]]
    same = fit_tyre(halves, VEH, kind="fiala", method="prediction")
    for k in fit.values:
        assert fit.values[k] == pytest.approx(same.values[k], rel=1e-12)
    assert rel(fit) < 1e-5  # the RK4 of the prediction over the kink at the sliding slip (test_identify: 1e-4)
    joined = dict(gapped, t=np.arange(len(gap)) * T)  # the gap closed: its one step fitted as eq. 1 over T
    assert rel(fit_tyre(joined, VEH, kind="fiala", method="prediction")) > 1e-3
    notes = []
    read_log(write_csv(tmp_path / "gap.csv", gapped), notes)
    assert any("1 gap(s)" in n and "2 segments" in n and "line 111" in n for n in notes)
    # on a logger's epoch time base the gap is placed in the log's own time: from its 110th row, 109 steps in
    notes = []
    read_log(write_csv(tmp_path / "epoch.csv", dict(gapped, t=gapped["t"] + 1.7e9)), notes)
    assert any(f"from {109 * T:.4g} s into the log" in n for n in notes), notes


def test_a_log_without_t_names_its_columns_and_the_ones_needed(log, tmp_path):
    renamed = {("time" if c == "t" else c): v for c, v in log.items()}
    with pytest.raises(DriftlabInputError) as e:
        read_log(write_csv(tmp_path / "mine.csv", renamed))
    assert "no column 't'" in str(e.value) and "its columns: " in str(e.value) and "time" in str(e.value)
    assert ", ".join(LOG_COLUMNS) in str(e.value)


def refused(path, match: str) -> None:
    with pytest.raises(DriftlabInputError, match=match) as exc:
        read_log(path)
    assert "\n" not in str(exc.value)


def test_a_time_base_in_milliseconds_or_nanoseconds_is_refused(log, tmp_path):
    refused(write_csv(tmp_path / "ms.csv", dict(log, t=log["t"] * 1e3)), "^t looks like milliseconds")
    refused(write_csv(tmp_path / "ns.csv", dict(log, t=log["t"] * 1e9 + 1.7e18)), "^t looks like nanoseconds")
    refused(write_csv(tmp_path / "slow.csv", dict(log, t=log["t"] * 2e11)), "median step .* is 1e.10 s: a vehicle log needs at least 2 Hz")
    read_log(write_csv(tmp_path / "epoch.csv", dict(log, t=log["t"] + 1.7e9)))  # seconds since 1970: fine


def test_rows_out_of_time_order_are_refused_with_the_line(log, tmp_path):
    refused(write_csv(tmp_path / "rev.csv", take(log, np.arange(239, -1, -1))), r"^t is not increasing at line 3 ")
    order = np.arange(240)
    order[[9, 10]] = order[[10, 9]]
    refused(write_csv(tmp_path / "swap.csv", take(log, order)), r"^t is not increasing at line 12 .*0\.45 s after 0\.5 s at line 11; lines of the file, the header line 1\)")


def test_repeats_missing_cells_and_nan_are_dropped_and_said(log, tmp_path):
    rows = np.r_[0:50, 49, 50:240]  # row 51 repeats row 50
    notes = []
    got, _ = read_log(write_csv(tmp_path / "dup.csv", take(log, rows)), notes)
    assert len(got["t"]) == 240 and notes == ["dropped 1 row(s) repeating the previous row (first: line 52; lines of the file, the header line 1)"]
    other = take(log, rows)
    other["omega"] = other["omega"].copy()
    other["omega"][50] += 0.01
    refused(write_csv(tmp_path / "dup2.csv", other), r"^t repeats at line 52 .*with other values")
    path = write_csv(tmp_path / "cells.csv", log)
    lines = (tmp_path / "cells.csv").read_text().splitlines()
    cells = lines[31].split(",")
    cells[2] = ""  # omega of row 31 empty
    lines[31] = ",".join(cells)
    lines[61] = lines[61].replace(lines[61].split(",")[0], "nan", 1)  # t of row 61 NaN
    (tmp_path / "cells.csv").write_text("\n".join(lines) + "\n")
    notes = []
    got, _ = read_log(path, notes)
    assert len(got["t"]) == 238 and "dropped 2 row(s)" in notes[0] and "line 32, column 'omega'" in notes[0]
    kept = take(log, np.r_[0:30, 31:60, 61:240])
    for c in LOG_COLUMNS:
        np.testing.assert_array_equal(got[c], kept[c])
    a, b = fit_tyre(got, VEH, kind="fiala", method="prediction"), fit_tyre(kept, VEH, kind="fiala", method="prediction")
    assert a.values == b.values and a.samples == 239 - 2 * 2  # each dropped row takes both its steps (a gap of 2 T)


def test_a_header_with_spaces_and_other_separators(log, tmp_path):
    path = tmp_path / "spaces.csv"
    write_csv(path, log)
    text = path.read_text().splitlines()
    path.write_text("\n".join([", ".join(text[0].split(","))] + [", ".join(r.split(",")) for r in text[1:]]) + "\n")
    got, _ = read_log(path)
    np.testing.assert_array_equal(got["omega"], log["omega"])
    semi = tmp_path / "semi.csv"
    semi.write_text(";".join(LOG_COLUMNS) + "\n" + "0;0;0;10;0;0;0;0\n")
    refused(semi, "is one cell; columns must be separated by commas")
    units = tmp_path / "units.csv"
    units.write_text(",".join(LOG_COLUMNS) + "\ns,rad,rad/s,m/s,rad,rad,Nm,Nm\n")
    refused(units, r"line 2, column 't': 's' is not a number")


def test_speed_and_angles_in_other_units_are_refused_by_name(log, tmp_path):
    refused(write_csv(tmp_path / "kmh.csv", dict(log, v=log["v"] * 3.6)), r"^v looks like km/h \(")
    refused(write_csv(tmp_path / "degps.csv", dict(log, omega=np.degrees(log["omega"]))), r"^omega looks like deg/s")
    refused(write_csv(tmp_path / "deg.csv", dict(log, beta=np.degrees(log["beta"]))), r"^beta looks like degrees")
    # with a position: the speed's integral against the distance covered (here along x)
    x = np.r_[0.0, np.cumsum(0.5 * (log["v"][1:] + log["v"][:-1]) * np.diff(log["t"]))]
    read_log(write_csv(tmp_path / "xy.csv", dict(log, x=x, y=np.zeros_like(x))))
    refused(write_csv(tmp_path / "mph.csv", dict(log, x=x, y=np.zeros_like(x), v=log["v"] * 2.23694)),
            r"^v looks like mph \(.*2\.24 times the distance")


def test_body_velocity_per_wheel_torques_and_a_rwd_car_without_its_missing_actuators(log, tmp_path):
    ref = fit_tyre(log, VEH, kind="fiala", method="prediction")
    alt = {"t": log["t"], "vx": log["v"] * np.cos(log["beta"]), "vy": log["v"] * np.sin(log["beta"]),
           "omega": log["omega"], "delta_f": log["delta_f"], "delta_r": log["delta_r"],
           **{f"torque_{w}": 0.5 * log[f"torque_{w[0]}"] for w in ("fl", "fr", "rl", "rr")}}
    got, _ = read_log(write_csv(tmp_path / "alt.csv", alt))
    fit = fit_tyre(got, VEH, kind="fiala", method="prediction")
    for k in ref.values:
        assert fit.values[k] == pytest.approx(ref.values[k], rel=1e-9)
    rwd_body = VehicleParams(drivetrain="rwd-fws")
    rwd = continuous_log(120, rwd=True)
    full = fit_tyre(rwd, rwd_body, kind="fiala", method="prediction")
    short = {c: v for c, v in rwd.items() if c not in ("delta_r", "torque_f")}
    assert fit_tyre(short, rwd_body, kind="fiala", method="prediction").values == full.values
    with pytest.raises(DriftlabInputError, match="no column 'delta_r'; a 4wd-4ws car's log needs"):
        fit_tyre(short, VEH, kind="fiala")


def test_a_fit_the_model_does_not_explain_is_not_blamed_on_the_manoeuvre(log):
    """v in km/h handed to the fit directly (past the reader's check): the message is the residual's, not "no slip
    past the peak" (whose fitted peak and circle mean nothing for a fit that does not explain the log)."""
    from driftlab.identify import _below_one

    with pytest.raises(DriftlabInputError, match="does not explain the log"):
        fit_tyre(dict(log, v=log["v"] * 3.6), VEH, kind="fiala")
    assert _below_one(0.999993) == "0.99999" and _below_one(0.93) == "0.93" and float(_below_one(1 - 1e-10)) < 1


def test_set_on_a_run_folder_overrides_one_key_of_the_run_s_own_config(tmp_path, capsys):
    """The run's body (a rwd-fws car, whose log has no delta_r, torque_f) is kept under --set; on the defaults the
    log would be refused for a 4wd-4ws body."""
    import tomli_w

    from driftlab.cli import main
    from driftlab.config import as_given, config_to_dict, load_config

    cfg = load_config(None, ['vehicle.drivetrain="rwd-fws"', f"controller.vehicle.Iz={2 * VEH.Iz}"])
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.toml").write_text(tomli_w.dumps(config_to_dict(cfg)), encoding="utf-8")
    log = {c: v for c, v in continuous_log(120, rwd=True).items() if c not in ("delta_r", "torque_f")}
    write_csv(run / "timeseries.csv", log)
    out = tmp_path / "b.toml"
    args = ["identify", str(run), "--tire", "fiala", "--method", "prediction", "--no-figure", "--out", str(out)]
    assert main([*args, "--set", f"controller.vehicle.Iz={VEH.Iz}"]) == 0
    text = capsys.readouterr().out
    assert f"the log's config with --set): m {VEH.m:g} kg, I_z {VEH.Iz:g}" in text and "rwd-fws" in text
    assert load_config(out).controller.vehicle.mu == pytest.approx(FIALA["mu"], rel=1e-5)
    # the tables as given: the belief that followed the truth follows a --set of the truth; one set apart stays
    assert load_config(as_given(cfg)) == cfg
    assert load_config(as_given(cfg), ["vehicle.m=1000"]).controller.vehicle.m == 1000
    assert load_config(as_given(cfg), ["vehicle.Iz=1000"]).controller.vehicle.Iz == 2 * VEH.Iz


def test_the_run_hint_names_the_car_s_file_and_run_takes_both_files(log, tmp_path, capsys):
    """identify's hint for a car that is no preset is --config CAR.toml --config belief.toml, and run reads both: the
    later file's keys over the earlier's, tables merged key by key; a part of another kind replaces the earlier."""
    from driftlab.cli import main
    from driftlab.config import load_config, read_tables

    car = tmp_path / "car.toml"
    car.write_text(f'[vehicle]\nm = {VEH.m}\nIz = 3000.0\na = {VEH.a}\nb = {VEH.b}\nr = {VEH.r}\n'
                   f'[controller]\nkind = "paper"\n[controller.vehicle]\nIz = {VEH.Iz}\n', encoding="utf-8")
    out = tmp_path / "belief.toml"
    assert main(["identify", write_csv(tmp_path / "log.csv", log), "--config", str(car), "--tire", "fiala",
                 "--method", "prediction", "--no-figure", "--out", str(out)]) == 0
    assert f"driftlab run --config {car} --config {out}" in capsys.readouterr().out
    both = load_config([str(car), str(out)])
    assert both.vehicle.Iz == 3000.0 and both.controller.vehicle.Iz == VEH.Iz  # the car's, under the belief's keys
    assert both.controller.vehicle.mu == load_config(out).controller.vehicle.mu
    assert both.controller.tire.kind == "fiala" and both.tire.kind == load_config(None).tire.kind
    other = tmp_path / "other.toml"
    other.write_text('[controller]\nkind = "sideslip-mpc"\n', encoding="utf-8")
    merged = read_tables([str(car), str(other)])["controller"]
    assert merged == {"kind": "sideslip-mpc", "vehicle": {"Iz": VEH.Iz}}  # the belief tables kept


def test_identify_warns_where_the_two_methods_disagree_beyond_their_error_bars(log):
    """The rates' O(T^2) differences on a log whose command changes every step: C_alpha 8-10 % off with standard
    errors of under 1 %; the printed bars (the differencing bias in quadrature, I.51) cover it and the methods agree
    within them; on the standard errors alone the other method's fit (prediction, exact on this log) is named, at
    the truth. The warning weighs the bars identify prints."""
    from dataclasses import replace

    from driftlab.identify import TyreFit
    from driftlab.log_checks import METHOD_REL, disagreement, method_disagreement

    rates = fit_tyre(log, VEH, kind="fiala", method="rates")
    # the printed bars carry the rates' differencing bias (I.51): there the two methods agree, the truth within them
    assert method_disagreement(log, VEH, rates) is None
    for name in ("C_alpha_f", "C_alpha_r"):
        assert abs(rates.values[name] - FIALA[name]) <= 3.0 * rates.uncertainty(name)
    rates = replace(rates, bias={})  # the Newey-West sd alone (the bars before I.51): the methods are beyond them
    text = method_disagreement(log, VEH, rates)
    import re

    name, value = re.match(r"--method prediction gives (C_alpha_[fr]) (\S+) \+- \S+ where rates gives", text).groups()
    assert float(value) == pytest.approx(FIALA[name], rel=1e-5)  # the other method's value: the truth
    assert abs(rates.values[name] / FIALA[name] - 1) > 0.05  # the rates' own, 5 % off or more
    # from the prediction fit, the rates' alternative carries its bias in its bars: within them, no warning
    assert method_disagreement(log, VEH, fit_tyre(log, VEH, kind="fiala", method="prediction")) is None
    a = TyreFit({"mu": 1.0, "C": 100.0}, {"mu": 0.01, "C": 3.0}, 10, 0.0, method="rates")
    b = replace(a, values={"mu": 1.0, "C": 100.0 + 3.1 * 5.0}, sd={"mu": 0.01, "C": 4.0}, method="prediction")
    assert "C 115.5" in disagreement(a, b) and "3 standard errors" in disagreement(a, b)  # |d| / hypot(3, 4) = 3.1
    assert disagreement(a, replace(b, values={"mu": 1.0, "C": 100.0 + 2.9 * 5.0})) is None
    tiny = replace(b, values={"mu": 1.0, "C": 100.0 * (1 + 0.9 * METHOD_REL)}, sd={"mu": 0.01, "C": 0.0})
    assert disagreement(replace(a, sd={"mu": 0.01, "C": 0.0}), tiny) is None  # below what a belief is used for
    assert disagreement(replace(a, sd={"mu": 0.01, "C": math.inf}), b) is None  # a parameter the log does not carry


def test_a_log_of_one_row_repeated_is_refused_in_one_line(tmp_path, capsys):
    """Two identical rows leave one after the repeat is dropped: no step, said so (not a median of nothing)."""
    import warnings

    from driftlab.errors import DriftlabInputError
    from driftlab.log_checks import checked

    log = {"t": np.array([0.0, 0.0]), "v": np.array([5.0, 5.0]), "beta": np.zeros(2), "omega": np.zeros(2)}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning on the way
        with pytest.raises(DriftlabInputError, match="1 distinct row"):
            checked(log, "x.csv", [])
