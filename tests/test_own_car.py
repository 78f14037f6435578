"""A user's own car and road (the new-user trial's items 1, 2, 8, 9, 13, 16; not in the paper): the plan's mu is
the controller's belief, the limits follow the car, the plant's geometry is physical, waypoint units are checked,
and a rear-driven car's equilibrium is reported as what it is. Checked against closed forms: sqrt(mu g R), the
Froude scaling of a length, the static stability factor, the steady force and moment balance."""

from __future__ import annotations

import math

import pytest

from driftlab.config import config_to_toml, load_config
from driftlab.paths import build_path
from driftlab.paths.speed import G


def _circle_plan(*sets: str) -> float:
    """The auto plan's speed on a 20 m circle of a config with ``sets``, its path built as a run builds it."""
    cfg = load_config(None, list(sets), parts={"path": {"kind": "circle", "radius": 20.0, "speed": "auto",
                                                        "speed_max": 50.0}})
    return build_path(cfg.path, cfg.controller.vehicle).v_ref(10.0)


# ---------------------------------------------------------------- item 2: the plan's mu is the belief's by default
@pytest.mark.parametrize("sets, mu", [((), 1.0), (("vehicle.mu=0.6",), 0.6),
                                      (("vehicle.mu=0.6", "controller.vehicle.mu=0.8"), 0.8),
                                      (('vehicle.preset="rwd-sedan"',), 0.55),
                                      (("vehicle.mu=0.6", "path.speed_mu=1.0"), 1.0)])
def test_the_auto_plan_takes_the_controllers_belief_of_mu_unless_given(sets, mu):
    v = _circle_plan(*sets)
    assert v == pytest.approx(math.sqrt(mu * G * 20.0), rel=1e-9)  # (P1) on a circle: v^2 / R = mu g


def test_the_plan_follows_a_belief_changed_after_loading(tmp_path):
    """The config keeps speed_mu = 0 (one owner: the belief), so a belief changed later (a sweep's override of the
    written config, an FMU parameter) reaches the plan; the written config reloads equal."""
    from driftlab.config import config_from_dict, config_to_dict
    from driftlab.errors import ConfigError
    from driftlab.sweep.spec import apply_overrides

    cfg = load_config(None, ["vehicle.mu=0.6"], parts={"path": {"kind": "circle", "speed": "auto", "speed_max": 50.0}})
    f = tmp_path / "config.toml"
    f.write_text(config_to_toml(cfg))
    again = load_config(f)
    assert again == cfg and again.path.params.speed_mu == 0
    varied = config_from_dict(apply_overrides(config_to_dict(cfg), {"controller.vehicle.mu": 0.9}))
    radius = varied.path.params.radius
    v = build_path(varied.path, varied.controller.vehicle).v_ref(1.0)
    assert v == pytest.approx(math.sqrt(0.9 * G * radius), rel=1e-9)
    with pytest.raises(ConfigError, match="built without"):
        build_path(varied.path)


# ---------------------------------------------------------------- item 9: path.min_radius follows the car
def _circle_csv(tmp_path, radius: float, n: int = 48) -> str:
    f = tmp_path / "small_circle.csv"
    f.write_text("x,y\n" + "".join(f"{radius * math.sin(2 * math.pi * i / n):.9f},"
                                    f"{radius * (1 - math.cos(2 * math.pi * i / n)):.9f}\n" for i in range(n)))
    return str(f)


@pytest.mark.parametrize("preset", ["paper", "rwd-sedan", "rc-10"])
def test_a_preset_carries_min_radius_scaled_as_a_length(preset):
    from driftlab.config import VehicleParams

    cfg = load_config(None, [f'vehicle.preset="{preset}"'], parts={"path": {"kind": "waypoints", "file": "x.csv"}})
    assert cfg.path.params.min_radius == pytest.approx(3.0 * cfg.vehicle.L / VehicleParams().L, rel=1e-12)


def test_a_small_track_is_driven_by_the_small_car_and_refused_for_the_paper_car_naming_min_radius(tmp_path):
    from driftlab.errors import DriftlabInputError

    table = {"kind": "waypoints", "file": _circle_csv(tmp_path, 1.0)}
    path = build_path(load_config(None, ['vehicle.preset="rc-10"'], parts={"path": table}).path)
    assert path.kappa(1.0) == pytest.approx(1.0, rel=1e-3)  # the unit circle's curvature
    with pytest.raises(DriftlabInputError, match=r"lower path\.min_radius"):
        build_path(load_config(None, [], parts={"path": table}).path)


# ---------------------------------------------------------------- item 16: the double-track plant's geometry is physical
@pytest.mark.parametrize("sets, match", [(["plant.h_cg=5"], r"plant\.h_cg = 5 m .* static stability factor .* 0\.15"),
                                         (["plant.h_cg=0.8"], r"plant\.h_cg"),
                                         (["plant.track_f=15.5"], r"plant\.track_f = 15\.5 m .* 5\.33 wheelbases"),
                                         (["plant.track_r=0.2", "plant.h_cg=0.1"], r"plant\.track_r = 0\.2 m .* 0\.0687 wheelbases"),
                                         (["plant.rolling_resistance=2"], r"plant\.rolling_resistance")])
def test_the_plant_geometry_outside_its_range_is_refused_in_one_line(sets, match):
    from driftlab.errors import ConfigError

    with pytest.raises(ConfigError, match=match):
        load_config(None, sets, parts={"plant": {"kind": "double-track"}})


def test_the_static_stability_bound_is_where_the_inner_wheels_of_a_rigid_car_lift_at_1_g():
    """The bound h_cg <= t / 2 against the plant's own quasi-static loads: at h_cg = t / 2 a lateral 1 g unloads the
    inner wheels exactly (sum of both axles' transfer m a_y h / t over the static m g / 2 of one side)."""
    from driftlab.plants.double_track import DoubleTrackParams

    p = DoubleTrackParams(h_cg=0.775, track_f=1.55, track_r=1.55)  # the bound itself: accepted
    m, g = 1600.0, 9.81
    transfer = m * g * p.h_cg / p.track_f  # total lateral transfer of both axles at a_y = g (same tracks)
    assert transfer == pytest.approx(m * g / 2, rel=1e-12)  # all of the inner side's static load


@pytest.mark.parametrize("preset", ["paper", "rwd-sedan", "rc-10"])
def test_every_preset_loads_with_the_double_track_plant(preset):
    cfg = load_config(None, [f'vehicle.preset="{preset}"'], parts={"plant": {"kind": "double-track"}})
    assert cfg.plant.params.h_cg <= 0.5 * min(cfg.plant.params.track_f, cfg.plant.params.track_r)


def test_explain_shows_the_plant_keys_ranges():
    from driftlab.config_explain import explain

    text = explain(load_config(None, [], parts={"plant": {"kind": "double-track"}}))
    line = next(x for x in text.splitlines() if x.startswith("rolling_resistance ="))
    assert "range >= 0, <= 0.5" in line
    assert "static stability" in next(x for x in text.splitlines() if x.startswith("h_cg ="))


# ---------------------------------------------------------------- item 1: your own car's absolute limits
RC = ["vehicle.m=2.6", "vehicle.Iz=0.028", "vehicle.a=0.13", "vehicle.b=0.13", "vehicle.r=0.045"]
"""The trial's own 1/10-scale car (rc.toml), no preset."""


def test_preset_froude_scales_every_absolute_limit_to_the_given_body_and_explicit_keys_win():
    cfg = load_config(None, [*RC, 'vehicle.preset="froude"', "limits.v_min=0.5"],
                      parts={"plant": {"kind": "double-track"}})
    ell, force = 0.26 / 2.91, 2.6 / 1600.0
    assert cfg.limits.e_d_max == pytest.approx(10.0 * ell, rel=1e-12)  # a length
    assert cfg.limits.omega_max == pytest.approx(load_config(None).limits.omega_max / math.sqrt(ell), rel=1e-12)
    assert cfg.mpc.dFX_max == pytest.approx(1500.0 * force / math.sqrt(ell), rel=1e-12)  # N/s: force over time
    assert cfg.plant.params.torque_max == pytest.approx(1500.0 * force * 0.045 / 0.325, rel=1e-12)
    assert cfg.plant.params.track_f == pytest.approx(1.55 * ell, rel=1e-12) and cfg.plant.params.tire == "section"
    assert cfg.limits.v_min == 0.5  # given: wins over the scaled 1 m/s x sqrt(l)
    assert (cfg.vehicle.m, cfg.vehicle.L) == (2.6, 0.26)  # the body is the user's


def test_preset_froude_scales_a_wheel_radius_left_out_as_a_length():
    """r is a length of the body: left out, it is the paper's 0.325 m times l = L / 2.91 m, and the torques and the
    wheel inertia follow it (torque ~ force r, inertia ~ m r^2); given, it wins."""
    body = ["vehicle.m=3.2", "vehicle.Iz=0.05", "vehicle.a=0.16", "vehicle.b=0.16", 'vehicle.preset="froude"']
    dt = {"plant": {"kind": "double-track"}}
    cfg = load_config(None, body, parts=dt)
    ell, force = 0.32 / 2.91, 3.2 / 1600.0
    assert cfg.vehicle.r == pytest.approx(0.325 * ell, rel=1e-12)
    assert cfg.plant.params.torque_max == pytest.approx(1500.0 * force * ell, rel=1e-12)
    wheel = load_config(None, parts=dt).plant.params.wheel_inertia
    assert cfg.plant.params.wheel_inertia == pytest.approx(wheel * force * ell ** 2, rel=1e-12)
    given = load_config(None, [*body, "vehicle.r=0.03"], parts=dt)
    assert given.vehicle.r == 0.03 and given.plant.params.torque_max == pytest.approx(1500.0 * force * 0.03 / 0.325)


def test_a_small_body_keeping_the_paper_wheel_radius_is_warned_of_it():
    from driftlab.vehicles import scale_warning

    small = ["vehicle.m=3.2", "vehicle.Iz=0.05", "vehicle.a=0.16", "vehicle.b=0.16"]
    assert "vehicle.r" in scale_warning(load_config(None, small))
    assert "vehicle.r" not in scale_warning(load_config(None, [*small, "vehicle.r=0.03"]))


def test_preset_froude_of_the_paper_body_is_the_paper_car():
    paper, froude = load_config(None), load_config(None, ['vehicle.preset="froude"'])
    assert (froude.mpc, froude.limits) == (paper.mpc, paper.limits)


@pytest.mark.parametrize("sets, source", [(RC, "the paper car"),
                                          (["vehicle.m=6000", "vehicle.Iz=9000"], "the paper car"),
                                          (['vehicle.preset="rc-10"', "vehicle.m=1450", "vehicle.Iz=2300",
                                            "vehicle.a=1.25", "vehicle.b=1.475", "vehicle.r=0.31", "tire.C_alpha_f=110000",
                                            "tire.C_alpha_r=130000"], "preset rc-10")])
def test_a_body_of_another_size_keeping_anothers_absolute_limits_is_warned(sets, source):
    from driftlab.vehicles import scale_warning

    note = scale_warning(load_config(None, sets))
    assert note is not None and source in note and "limits.e_d_max" in note and 'preset = "froude"' in note


@pytest.mark.parametrize("sets", [[], ["vehicle.m=1450", "vehicle.Iz=2300", "vehicle.a=1.25", "vehicle.b=1.475"],
                                  ['vehicle.preset="rc-10"'], ['vehicle.preset="rwd-sedan"'],
                                  [*RC, 'vehicle.preset="froude"']])
def test_a_body_with_limits_of_its_own_size_is_not_warned(sets):
    from driftlab.vehicles import scale_warning

    assert scale_warning(load_config(None, sets)) is None


def test_the_cli_warns_in_one_line_on_stderr_and_goes_on(tmp_path, capsys):
    from driftlab.cli import main

    f = tmp_path / "rc.toml"
    f.write_text("[vehicle]\nm = 2.6\nIz = 0.028\na = 0.13\nb = 0.13\nr = 0.045\n")
    assert main(["config", "--config", str(f)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("driftlab: warning: the car (m 2.6 kg")


# ---------------------------------------------------------------- item 13: a waypoint file's units
def _csv(tmp_path, radius: float, v: float | None = None, beta=None, n: int = 72) -> str:
    f = tmp_path / "w.csv"
    head = "x,y" + (",v" if v is not None else "") + (",beta" if beta is not None else "")
    rows = []
    for i in range(n):
        a = 2 * math.pi * i / n
        row = f"{radius * math.sin(a):.9f},{radius * (1 - math.cos(a)):.9f}"
        row += f",{v}" if v is not None else ""
        row += f",{beta(i)}" if beta is not None else ""
        rows.append(row)
    f.write_text(head + "\n" + "\n".join(rows) + "\n")
    return str(f)


def _notes(file: str, *sets: str) -> list[str]:
    from driftlab.paths import unit_notes

    cfg = load_config(None, list(sets), parts={"path": {"kind": "waypoints", "file": file}})
    return unit_notes(build_path(cfg.path, cfg.controller.vehicle), cfg)


def test_a_v_column_past_the_roads_lateral_limit_is_warned_naming_the_row_and_value(tmp_path):
    radius, g = 9.0, 9.81
    v_limit = math.sqrt(1.5 * g * radius)  # v^2 / R = 1.5 mu g at mu 1: the bound
    assert _notes(_csv(tmp_path, radius, v=round(0.98 * v_limit, 3))) == []
    notes = _notes(_csv(tmp_path, radius, v=43.2))  # 12 m/s written in km/h
    assert len(notes) == 1 and "v = 43.2 m/s" in notes[0] and "row " in notes[0]
    import re

    ratio = float(re.search(r"([0-9.]+) times mu g", notes[0]).group(1))
    assert ratio == pytest.approx(43.2 ** 2 / radius / g, rel=0.01)  # v^2 kappa / (mu g), kappa of the spline ~ 1/R
    assert _notes(_csv(tmp_path, radius, v=12.0), "vehicle.mu=0.6") != []  # 1.6 g on mu 0.6: 2.7 times
    assert _notes(_csv(tmp_path, radius, v=43.2), 'path.speed="auto"') == []  # the plan caps it: no warning


def test_a_beta_column_in_radians_is_warned_and_one_in_degrees_is_not(tmp_path):
    rad = _notes(_csv(tmp_path, 20.0, beta=lambda i: -0.4363 if i > 10 else 0.0))
    assert len(rad) == 1 and "-0.4363" in rad[0] and "-25 deg" in rad[0]
    assert _notes(_csv(tmp_path, 20.0, beta=lambda i: -25.0 if i > 10 else 0.0)) == []
    assert _notes(_csv(tmp_path, 20.0, beta=lambda i: 0.0)) == []  # grip everywhere: nothing to judge


# ---------------------------------------------------------------- item 8: a two-input car's equilibrium
P1_EQ2 = ["vehicle.m=1724", "vehicle.Iz=1300", "vehicle.a=1.35", "vehicle.b=1.15", "vehicle.mu=0.55",
          'vehicle.drivetrain="rwd-fws"', "tire.B_f=-21.6", "tire.C_f=1.3", "tire.B_r=-26.8", "tire.C_r=1.3"]
"""Issue 22's P1 with eq. 2's tyre (the trial's p1.toml)."""


@pytest.mark.parametrize("sets", [P1_EQ2, ['vehicle.preset="rwd-sedan"']])
@pytest.mark.parametrize("radius, beta", [(14.23, -20.0), (20.0, -30.0), (-14.23, 20.0)])
def test_the_speed_free_drift_satisfies_the_steady_force_and_moment_balance(sets, radius, beta):
    """eq. 16.1 solved for v: the nominal plant's own axles at the reported state and inputs give m v^2 / R normal to
    the velocity and no yaw moment (closed form), and the fixed-speed solve at that v holds the requested beta."""
    from driftlab.experiments.drive_equilibrium import speed_free_equilibrium, steady_balance_error
    from driftlab.experiments.equilibrium import equilibrium

    cfg = load_config(None, sets)
    e = speed_free_equilibrium(cfg, radius, beta)
    assert e["exists"] and e["values"] == "steady" and e["beta_deg"] == beta
    assert 0.5 < e["speed"] / math.sqrt(0.55 * 9.81 * abs(radius)) < 1.5  # near sqrt(mu g R), section 16
    assert steady_balance_error(cfg, e) < 1e-8
    again = equilibrium(cfg, radius, e["speed"], beta)
    assert again["exists"] and again["beta_deg"] == pytest.approx(beta, abs=1e-6)
    assert "split" not in e and e["drive"] == "rear axle"


def test_the_speed_free_drift_agrees_with_the_rwd_controllers_own_eq_16_1_solve():
    """Another solver of eq. 16.1 (rwd-sideslip's damped Newton on its model, driftlab.control.rwd_drift)."""
    import numpy as np

    from driftlab.control.rwd_drift import RwdDriftModel
    from driftlab.experiments.drive_equilibrium import speed_free_equilibrium

    cfg = load_config(None, ['vehicle.preset="rwd-sedan"'])
    e = speed_free_equilibrium(cfg, 14.23, -20.0)
    veh = cfg.controller.vehicle
    z = RwdDriftModel(veh, cfg.controller.tire).steady_at_beta(
        1 / 14.23, math.radians(-20.0), np.array((8.5, math.radians(-10.0), 2000.0)), math.radians(cfg.mpc.delta_max),
        0.98 * veh.mu * veh.Fz_r)
    assert z is not None
    assert e["speed"] == pytest.approx(z[0], rel=1e-6)
    assert e["delta_f_deg"] == pytest.approx(math.degrees(z[1]), abs=1e-4)
    assert e["torque_r"] / veh.r == pytest.approx(z[2], rel=1e-5)


def test_the_cli_says_what_the_values_are_and_solves_the_speed(capsys):
    from driftlab.cli import main

    case = ["equilibrium", "--radius", "14.23", "--beta", "-20", *sum((["--set", s] for s in P1_EQ2), [])]
    assert main([*case, "--speed", "8.54"]) == 3
    out = capsys.readouterr().out
    assert "the steady state rwd-fws holds at this R and v, at beta -21.06 deg" in out
    assert "request's" not in out and "nan" not in out and "rear axle only" in out
    assert main([*case, "--speed", "auto"]) == 0
    out = capsys.readouterr().out
    assert "(solved for, eq. 16.1)" in out and "exists" in out
    assert main(case) == 0  # --speed omitted: the same


@pytest.mark.parametrize("args, match", [(["--speed", "auto"], "two-input drivetrain"),
                                         (["--speed", "fast"], "--speed must be a number")])
def test_the_cli_refuses_bad_speeds_in_one_line(capsys, args, match):
    from driftlab.cli import main

    assert main(["equilibrium", "--radius", "30", "--beta", "-20", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]


def test_a_preset_under_a_controller_that_reads_none_of_its_rate_bounds_is_not_warned():
    """rc-10 under the excite controller: the preset's mpc rate bounds are dropped (no kind reads them), so the paper's
    defaults left there are no limit of this car."""
    from driftlab.vehicles import scale_warning

    cfg = load_config(None, ['vehicle.preset="rc-10"', 'controller.kind="excite"'])
    assert cfg.mpc.dFX_max == 1500.0 and scale_warning(cfg) is None
