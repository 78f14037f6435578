"""The friction-limited speed profile of ``[path] speed = "auto"`` (docs/paths.md, eq. P1-P4; not in the paper)
against closed forms: the circle's sqrt(c mu g R), the braking and drive envelopes on a straight by brute force,
and the friction circle on a path of varying curvature."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.errors import ConfigError
from driftlab.paths import make_path
from driftlab.paths.speed import G, friction_limited


def straight_csv(tmp_path, v: list[float], step: float = 5.0):
    f = tmp_path / "straight.csv"
    f.write_text("x,y,v\n" + "".join(f"{i * step},0,{vi}\n" for i, vi in enumerate(v)))
    return str(f)


@pytest.mark.parametrize("radius, mu, share", [(9.0, 1.0, 1.0), (30.0, 0.55, 0.8), (2.0, 0.9, 0.6)])
def test_a_circle_is_driven_at_the_lateral_limit_everywhere(radius, mu, share):
    p = make_path({"kind": "circle", "radius": radius, "speed": "auto", "speed_max": 50.0, "speed_mu": mu,
                   "speed_share": share})
    for s in np.linspace(0.0, 3 * p.length, 17):
        assert p.v_ref(s) == pytest.approx(math.sqrt(share * mu * G * radius), rel=1e-12)


def test_the_cap_wins_where_it_is_lower():
    p = make_path({"kind": "circle", "radius": 30.0, "speed": "auto", "speed_max": 8.0})
    assert p.v_ref(12.0) == 8.0


@pytest.mark.parametrize("a_drive, a_brake", [(0.0, 0.0), (3.0, 6.0)])
def test_on_a_straight_the_profile_is_the_constant_acceleration_envelope(tmp_path, a_drive, a_brake):
    v = [6.0] * 3 + [25.0] * 30 + [5.0] * 10  # slow start, a fast stretch, a slow end
    p = make_path({"kind": "waypoints", "file": straight_csv(tmp_path, v), "speed": "auto", "speed_mu": 0.8,
                   "speed_a_drive": a_drive, "speed_a_brake": a_brake})
    s = p.speed.s  # the plan's own grid: on a straight the passes are exact there (constant acceleration)
    cap = np.array([p.given_v_ref(x) for x in s])
    got = np.array([p.v_ref(x) for x in s])
    a_d, a_b = (a_drive or 0.8 * G), (a_brake or 0.8 * G)
    # the exact profile on a straight, by brute force: the drive envelope from every point behind (v^2 grows by
    # 2 a_drive per metre at most), the braking envelope from every point ahead
    fwd = np.array([np.sqrt(cap[: i + 1] ** 2 + 2.0 * a_d * (s[i] - s[: i + 1])).min() for i in range(len(s))])
    bwd = np.array([np.sqrt(cap[i:] ** 2 + 2.0 * a_b * (s[i:] - s[i])).min() for i in range(len(s))])
    np.testing.assert_allclose(got, np.minimum(fwd, bwd), rtol=1e-12)
    assert got.min() < 25.0 and got.max() > 20.0  # it drove, and braked, somewhere
    assert np.all(got <= cap + 1e-9)


@pytest.mark.parametrize("drivetrain, driven", [("rwd-fws", "rear"), ("fwd-fws", "front"), ("4wd-fws", "both")])
def test_a_plan_for_one_driven_axle_drives_and_brakes_within_that_axles_circle(tmp_path, drivetrain, driven):
    """(P2a): with speed_a_drive = speed_a_brake = 0 the plan's along-path limit is c mu g times the static load
    share of the axles the belief drives (a / L for the rear, b / L for the front, 1: the circle alone), the
    straight's envelopes by brute force as above; a limit given wins."""
    from driftlab.config import load_config
    from driftlab.paths import build_path

    v = [6.0] * 3 + [25.0] * 30 + [5.0] * 10
    table = {"kind": "waypoints", "file": straight_csv(tmp_path, v), "speed": "auto", "speed_mu": 0.8}
    cfg = load_config(None, [f'vehicle.drivetrain="{drivetrain}"'], parts={"path": table})
    body = cfg.controller.vehicle
    share = {"rear": body.a / body.L, "front": body.b / body.L, "both": 1.0}[driven]  # static loads: m g (b, a) / L
    p = build_path(cfg.path, body)
    s = p.speed.s
    cap = np.array([p.given_v_ref(x) for x in s])
    a = 0.8 * G * share
    fwd = np.array([np.sqrt(cap[: i + 1] ** 2 + 2.0 * a * (s[i] - s[: i + 1])).min() for i in range(len(s))])
    bwd = np.array([np.sqrt(cap[i:] ** 2 + 2.0 * a * (s[i:] - s[i])).min() for i in range(len(s))])
    np.testing.assert_allclose([p.v_ref(x) for x in s], np.minimum(fwd, bwd), rtol=1e-12)
    given = load_config(None, [f'vehicle.drivetrain="{drivetrain}"', "path.speed_a_brake=7.0"], parts={"path": table})
    from driftlab.paths.kinds import axle_limits

    assert axle_limits(given.path.params, given.controller.vehicle, 0.8) == pytest.approx(
        (0.0 if driven == "both" else a, 7.0), rel=1e-12)


def test_on_varying_curvature_the_friction_circle_holds_and_the_profile_is_tight():
    kappa = 1.0 / np.concatenate((np.full(200, 1e9), np.linspace(40.0, 8.0, 200), np.full(200, 8.0)))
    ds, a = 0.25, 0.9 * G
    v = friction_limited(kappa, np.full(len(kappa), 30.0), ds, a)
    ax = np.diff(v ** 2) / (2.0 * ds)  # d(v^2/2)/ds
    ay = v[:-1] ** 2 * np.abs(kappa[:-1])
    ay_next = v[1:] ** 2 * np.abs(kappa[1:])
    # each step's acceleration is within the circle left at the end it was computed from
    ok = (ax <= np.sqrt(np.maximum(a ** 2 - ay ** 2, 0)) + 1e-9) & (-ax <= np.sqrt(np.maximum(a ** 2 - ay_next ** 2, 0)) + 1e-9)
    assert ok.all()
    assert np.all(v ** 2 * np.abs(kappa) <= a * (1 + 1e-12))
    # tight: the car brakes from the cap on the straight, and sits at the limit on the final circle
    assert v[0] == 30.0 and v[-1] == pytest.approx(math.sqrt(a * 8.0))


def test_a_closed_path_plan_is_periodic_and_sees_the_next_laps_corner():
    p = make_path({"kind": "figure8", "radius": 20.0, "speed": "auto", "speed_max": 30.0})
    for s in np.linspace(0.0, p.length, 13):
        assert p.v_ref(s) == pytest.approx(p.v_ref(s + p.length), abs=1e-12)
    assert max(p.v_ref(s) for s in np.linspace(0, p.length, 400)) <= 30.0


def test_auto_without_a_cap_is_refused_in_one_line():
    with pytest.raises(ConfigError, match="needs a cap"):
        make_path({"kind": "circle", "radius": 30.0, "speed": "auto"})


def test_given_is_the_profile_as_given(tmp_path):
    p = make_path({"kind": "waypoints", "file": straight_csv(tmp_path, [6.0] * 10 + [25.0] * 10)})
    assert p.speed is None and p.v_ref(10.0) == p.given_v_ref(10.0)


def circle9(tmp_path, radius=9.0, v=12.0, n=72):
    f = tmp_path / "circle9.csv"
    f.write_text("x,y,v\n" + "".join(f"{radius * math.sin(a)},{radius * (1 - math.cos(a))},{v}\n"
                                     for a in (2 * math.pi * i / n for i in range(n))))
    return make_path({"kind": "waypoints", "file": str(f), "speed": "auto"})


def test_every_reader_reads_the_one_planned_speed(tmp_path):
    from driftlab.config import load_config
    from driftlab.control.reference import Reference
    from driftlab.envcore import measured_errors
    from driftlab.signals import Measurement

    p = circle9(tmp_path)
    cfg = load_config(None, ["scenario.v_ref=12.0"])
    ref = Reference.of(cfg, p)
    for s in np.linspace(0.0, 2 * p.length, 11):
        v = p.speed.at(s)  # the plan itself
        assert v <= math.sqrt(G * 9.0) * 1.02  # the spline's radius is 9 m to about 1 %
        assert ref.speed(s) == p.speed_at(s, 12.0) == p.v_ref(s) == v
    pt = p.point(3.0)
    meas = Measurement(pt.x, pt.y, pt.psi_r, 0.0, 0.0, 11.0)
    assert measured_errors(p, meas, 3.0, 12.0)[2] == pytest.approx(11.0 - p.speed.at(3.0), abs=1e-9)  # e_v of eq. 5


def test_a_run_on_a_planned_path_starts_in_the_plans_corner(tmp_path):
    from driftlab.sim import start_state

    p = circle9(tmp_path)
    x0 = start_state(p, 12.0)  # [scenario] v_ref 12 m/s does not win over the plan
    assert x0.v == p.speed.at(0.0) < 12.0
    assert x0.omega == pytest.approx(x0.v * p.kappa(0.0), rel=1e-12)  # (P5): the steady corner's yaw rate
    assert x0.omega == pytest.approx(x0.v / 9.0, rel=0.02) and x0.beta == 0.0
    paper = start_state(make_path("circle30"), 10.0)  # the paper's start: 10 m/s, no yaw rate, unchanged
    assert (paper.v, paper.omega, paper.beta) == (10.0, 0.0, 0.0)


def test_the_shipped_hairpin_track_is_its_design():
    from driftlab.paths.hairpin_track import HAIRPIN_RADIUS, STRAIGHT, V_ASKED, design

    d, p = design(), make_path("hairpin")
    assert d.length == pytest.approx(2 * STRAIGHT + 2 * math.pi * HAIRPIN_RADIUS, rel=1e-12)
    end = d.point(d.length - 1e-9)
    assert math.hypot(end.x, end.y) < 1e-6  # closes
    assert p.closed and p.length == pytest.approx(d.length, rel=1e-4)
    s = np.linspace(0.0, p.length, 3000)
    k = np.abs([p.kappa(x) for x in s])
    assert 6.0 <= 1.0 / k.max() <= 7.0  # the spline's tightest turn: issue 22's 6-7 m hairpin
    assert np.allclose([d.kappa(x) for x in s], [p.kappa(x) for x in s], atol=0.01)
    assert p.given_v_ref(10.0) == V_ASKED and p.beta_star(p.length / 4) == 0.0  # asks 15 m/s, grip


def test_the_hairpin_plan_is_the_friction_limit_pointwise_and_brakes_at_mu_g():
    p = make_path("hairpin")  # speed_mu 1, share 1: a = g
    s = p.speed.s
    v = np.array([p.v_ref(x) for x in s])
    k = np.abs(p.kappa_ahead(0.0, s))
    assert np.all(v ** 2 * k <= G * (1 + 1e-12))  # (P1) pointwise
    assert v.max() == 15.0 and v.min() == pytest.approx(math.sqrt(G / k.max()), rel=1e-3)
    # braking into each hairpin happens on its curvature ramp (trail braking): where the plan brakes, the combined
    # acceleration, d(v^2/2)/ds along the path and v^2 kappa across it, is on the friction circle of radius mu g
    ds = s[1] - s[0]
    dec = (v[:-1] ** 2 - v[1:] ** 2) / (2 * ds)
    braking = (v[:-1] < 15.0) & (dec > 1.0)
    assert braking.sum() > 40
    np.testing.assert_allclose(np.hypot(dec, v[1:] ** 2 * k[1:])[braking], G, rtol=1e-9)


@pytest.mark.slow
def test_the_paper_controller_holds_the_r9_circle_without_exceeding_the_plan(tmp_path):
    """Issue 22's case, 20 s on the nominal plant: the car starts in the plan's corner (P5), stays on the path (ok)
    and its speed never passes the plan (so never sqrt(mu g R)): the speed rising past the plan on main (12.8 m/s)
    came from the car sliding out (P6-P7), not from another speed being read."""
    from driftlab.config import load_config
    from driftlab.sim import simulate

    f = tmp_path / "c.csv"
    f.write_text("x,y,v\n" + "".join(f"{9 * math.sin(a)},{9 * (1 - math.cos(a))},12\n"
                                     for a in (2 * math.pi * i / 72 for i in range(72))))
    cfg = load_config(None, ['controller.kind="paper"', "scenario.duration=20"],
                      parts={"path": {"kind": "waypoints", "file": str(f), "speed": "auto"}})
    r = simulate(cfg, progress=False, prediction_times=())
    p = circle9(tmp_path)
    v_plan = np.array([p.v_ref(float(s)) for s in r["s_true"]])
    assert r.metrics["status"] == "ok"
    assert r["v"][0] == v_plan[0] and r["omega"][0] == pytest.approx(v_plan[0] * p.kappa(0.0))
    assert np.all(r["v"] <= v_plan + 1e-6)
    assert r["v"].max() <= math.sqrt(G * 9.0) * 1.001


# --- the controller's limits in the plan: the octagon (P11) and the jerk bound (P12-P14) ---------------------------

from driftlab.paths.speed import OCTAGON_FACE, rate_limited  # noqa: E402


def jerk_onset(v0: float, j: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The closed form of braking from v0 (m/s) with the deceleration ramped up from 0 at ``j`` (m/s³): the
    distance s(t) = v0 t - j t³ / 6 (m) and the speed v(t) = v0 - j t² / 2 (m/s) at times ``t`` (s)."""
    return v0 * t - j * t ** 3 / 6.0, v0 - j * t ** 2 / 2.0


@pytest.mark.parametrize("region", ["circle", "octagon"])
def test_a_circle_in_the_octagon_is_driven_at_its_lateral_face(region):
    p = make_path({"kind": "circle", "radius": 9.0, "speed": "auto", "speed_max": 20.0, "speed_region": region,
                   "speed_jerk": 2.0})
    face = OCTAGON_FACE if region == "octagon" else 1.0
    for s in np.linspace(0.0, p.length, 7):
        assert p.v_ref(s) == pytest.approx(math.sqrt(face * G * 9.0), rel=1e-6)


@pytest.mark.parametrize("v0, v1, j, a_max", [(20.0, 8.0, 2.0, 9.81), (20.0, 8.0, 20.0, 5.0), (12.0, 11.0, 1.5, 9.81)])
def test_the_braking_of_the_rate_limited_plan_is_the_closed_form(v0, v1, j, a_max):
    ds, n_before = 0.05, 8000  # a long straight at v0, then a point asking v1 and a straight after it at v1
    cap = np.concatenate((np.full(n_before, v0), np.full(400, v1)))
    kappa = np.zeros(len(cap))
    v_free = np.minimum(cap, np.sqrt(cap[-1] ** 2 + 2.0 * a_max * (n_before - np.arange(len(cap))).clip(0) * ds))
    v = rate_limited(kappa, cap, v_free, ds, a_max, j)
    i0 = int(np.argmax(v < v0 - 1e-9)) - 1  # the last point at v0: braking starts there
    s = (np.arange(len(v)) - i0) * ds
    assert v[n_before] <= v1 + 1e-6 and np.all(v <= cap + 1e-9)
    # the onset: the deceleration rises at j until it reaches a_max, as the closed form in time says
    t_ramp = min(a_max / j, math.sqrt((v0 - v1) / j))
    t = np.linspace(0.0, 0.8 * t_ramp, 50)
    s_t, v_t = jerk_onset(v0, j, t)
    np.testing.assert_allclose(np.interp(s_t, s, v), v_t, atol=0.02)
    # the deceleration never above a_max, and at it where the closed form's plateau exists (dv > a_max² / j)
    a_x = np.diff(v ** 2) / (2.0 * ds)
    assert -a_x.min() <= a_max * (1 + 1e-6)
    if v0 - v1 > a_max ** 2 / j:
        assert -a_x.min() == pytest.approx(a_max, rel=1e-3)


def test_the_rate_limited_plan_never_exceeds_a_limit_on_the_hairpin():
    jerk = 1.875
    for region in ("circle", "octagon"):
        p = make_path({**_hairpin(), "speed_region": region, "speed_jerk": jerk})
        s, v = p.speed.s, p.speed.v
        ds = s[1] - s[0]
        kappa = np.abs(p.kappa_ahead(0.0, s))
        b = np.append(v, v[0]) ** 2  # periodic
        a_x = np.diff(b) / (2.0 * ds)  # each segment's acceleration
        a_y = np.concatenate(([kappa * v ** 2], [np.roll(kappa, -1) * np.roll(v, -1) ** 2]))
        r = G  # speed_mu 1, speed_share 1
        if region == "octagon":
            f = OCTAGON_FACE * r
            ok = (np.abs(a_x) <= f + 1e-6) & (a_y <= f + 1e-6) & ((np.abs(a_x) + a_y) / math.sqrt(2) <= f + 1e-6)
        else:
            ok = np.hypot(a_x, a_y) <= r * (1 + 1e-6)
        assert ok.all()
        # |da_x/dt| <= j: between segments, over the time ds / v at the point they share
        rate = np.abs(np.diff(np.append(a_x, a_x[0]))) * np.roll(v, -1) / ds
        assert rate.max() <= jerk * (1 + 1e-6)
        assert rate.max() >= 0.9 * jerk  # and it is used: the plan brakes at the bound somewhere
        assert np.all(v <= np.array([p.given_v_ref(x) for x in s]) + 1e-9)


def _hairpin() -> dict:
    from driftlab.paths import table_for

    return dict(table_for("hairpin"))


# -- the plan led by the speed loop's lag (P16-P17, not in the paper) ------------------------------------------------
from driftlab.paths import PATHS  # noqa: E402


def test_the_hairpin_grip_profile_on_a_circle_is_its_share_of_the_octagons_face():
    sets = dict(s.split("=", 1) for s in PATHS.profile_sets("waypoints", "hairpin-grip", section="path"))
    share, lead = float(sets["path.speed_share"]), float(sets["path.speed_lead"])
    assert lead > 0 and share < 1  # the profile has both margins
    p = make_path({"kind": "circle", "radius": 6.5, "speed": "auto", "speed_max": 20.0, "speed_region": "octagon",
                   "speed_share": share, "speed_jerk": float(sets["path.speed_jerk"]), "speed_lead": lead})
    for s in np.linspace(0.0, p.length, 7):  # a constant plan is its own lead: v = sqrt(c cos(pi/8) g R)
        assert p.v_ref(s) == pytest.approx(math.sqrt(share * OCTAGON_FACE * G * 6.5), rel=1e-6)


@pytest.mark.parametrize("tau", [0.5, 2.0])
def test_on_a_straight_braking_the_led_plan_is_the_braking_envelope_tau_ahead(tmp_path, tau):
    v = [25.0] * 30 + [5.0] * 10
    a_b = 6.0
    p = make_path({"kind": "waypoints", "file": straight_csv(tmp_path, v), "speed": "auto", "speed_mu": 0.8,
                   "speed_a_brake": a_b, "speed_lead": tau})
    s = p.speed.s
    ds = s[1] - s[0]
    cap = np.array([p.given_v_ref(x) for x in s])
    got = np.array([p.v_ref(x) for x in s])
    # the braking envelope by brute force (as above: the cap ahead, v^2 grows by 2 a_b per metre backwards)
    bwd = np.array([np.sqrt(cap[i:] ** 2 + 2.0 * a_b * (s[i:] - s[i])).min() for i in range(len(s))])
    env = np.minimum(cap, bwd)  # falls monotonically from the cap's 25 to its 5 and stays there
    assert np.all(np.diff(env) <= 1e-12)
    # (P16): the least of the envelope over the next v tau metres is its value there (on the grid: the last point
    # within reach)
    ahead = np.minimum(np.arange(len(s)) + np.floor(env * tau / ds + 1e-9).astype(int), len(s) - 1)
    np.testing.assert_allclose(got, env[ahead], rtol=1e-12)
    # so the led plan reaches the corner's 5 m/s tau seconds (at its own speed there) before the envelope does
    i_e, i_led = int(np.argmax(env <= 5.0 + 1e-9)), int(np.argmax(got <= 5.0 + 1e-9))
    assert (s[i_e] - s[i_led]) / env[i_led] == pytest.approx(tau, abs=ds / env[i_led] + 1e-9)


def _jerk(v: np.ndarray, ds: float) -> np.ndarray:
    """|d a_x / dt| (m/s³) between the segments of a periodic plan ``v`` (m/s, grid step ``ds`` m), over the time
    ds / v at the point they share (as the LP of P13 bounds it)."""
    a_x = np.diff(np.append(v, v[0]) ** 2) / (2.0 * ds)
    return np.abs(np.diff(np.append(a_x, a_x[0]))) * np.roll(v, -1) / ds


def test_the_led_plan_keeps_the_jerk_bound_and_stays_under_the_window_lead():
    """(P18): the least over a window (P16) alone puts a corner into a_x where braking follows driving; planned again
    under the jerk with it as the cap, the led plan keeps |da_x/dt| <= j and stays at or under both plans."""
    from driftlab.paths.speed import led

    sets = dict(s.split("=", 1) for s in PATHS.profile_sets("waypoints", "hairpin-grip", section="path"))
    table = {**_hairpin(), **{k.split(".", 1)[1]: (v.strip('"') if v.startswith('"') else float(v))
                              for k, v in sets.items()}}
    jerk, tau = table["speed_jerk"], table["speed_lead"]
    unled = make_path({**table, "speed_lead": 0.0}).speed
    ds = unled.s[1] - unled.s[0]
    window = led(unled.v, ds, tau, True)  # P16 alone
    assert _jerk(unled.v, ds).max() <= jerk * (1 + 1e-6)
    assert _jerk(window, ds).max() > 10.0 * jerk  # the corner at each peak of the straights
    got = make_path(table).speed
    np.testing.assert_array_equal(got.s, unled.s)
    assert _jerk(got.v, ds).max() <= jerk * (1 + 1e-6)
    assert np.all(got.v <= window * (1 + 1e-6)) and np.all(got.v <= unled.v * (1 + 1e-6))  # to the LP's tolerance
    # where the window's lead has no corner (the hairpins' held speed) the re-plan keeps it
    flat = np.abs(np.diff(np.append(window, window[0]))) < 1e-12
    assert np.median(np.abs(got.v - window)[flat]) < 1e-3


# -- the jerk a given speed profile asks of a controller stepping at T (P19, not in the paper) ------------------------
@pytest.mark.parametrize("j", [1.0, 4.0])
def test_step_jerk_of_a_braking_onset_is_its_jerk(tmp_path, j):
    """A straight whose v column is the closed form of a braking onset at jerk j (v = v0 - j t^2/2 at s = v0 t -
    j t^3/6), sampled every 0.1 m: the step jerk is j; a constant speed has none."""
    from driftlab.paths.speed import step_jerk

    v0, t_end = 20.0, 2.0
    t = np.linspace(0.0, t_end, 4000)
    s_t, v_t = jerk_onset(v0, j, t)
    s_w = np.arange(0.0, s_t[-1], 0.1)
    v_w = np.concatenate((np.full(200, v0), np.interp(s_w, s_t, v_t)))  # 20 m at v0 first
    f = tmp_path / "onset.csv"
    f.write_text("x,y,v\n" + "".join(f"{0.1 * i:.1f},0,{vi}\n" for i, vi in enumerate(v_w)))
    p = make_path({"kind": "waypoints", "file": str(f)})
    got, where = step_jerk(p, 0.05, 20.0 + 0.8 * s_t[-1])  # short of the last waypoint
    assert got == pytest.approx(j, rel=0.05)
    flat = make_path({"kind": "waypoints", "file": straight_csv(tmp_path, [12.0] * 10)})
    assert step_jerk(flat, 0.05, 40.0)[0] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("j, noted", [(1.0, False), (4.0, True)])
def test_run_notes_a_speed_profile_beyond_the_force_rate_bound(tmp_path, capsys, j, noted):
    """driftlab run's note (P19): the braking onset at j against 2 dFX_max / m = 1.875 m/s^3 of the defaults."""
    from driftlab.cli.run import _note_speed_jerk
    from driftlab.config import load_config
    from driftlab.paths import build_path

    v0 = 20.0
    t = np.linspace(0.0, 2.0, 4000)
    s_t, v_t = jerk_onset(v0, j, t)
    v_w = np.concatenate((np.full(200, v0), np.interp(np.arange(0.0, s_t[-1], 0.1), s_t, v_t)))  # ends braking
    f = tmp_path / "onset.csv"
    f.write_text("x,y,v\n" + "".join(f"{0.1 * i:.1f},0,{vi}\n" for i, vi in enumerate(v_w)))
    cfg = load_config(None, ['controller.kind="sideslip-mpc"', "controller.check_equilibrium=false"],
                      parts={"path": {"kind": "waypoints", "file": str(f)}})
    assert 2.0 * cfg.mpc.dFX_max / cfg.controller.vehicle.m == pytest.approx(1.875)
    _note_speed_jerk(cfg, build_path(cfg.path))
    assert ("speed profile changes its acceleration" in capsys.readouterr().err) == noted
