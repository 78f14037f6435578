"""The path kinds: each a parameter dataclass and a factory registered in ``PATHS``.

Every path starts at the origin heading +x (the vehicle starts there, on that heading).
Only ``circle`` (radius 30 m) and ``spiral`` are the paper's; the other kinds, the
clockwise direction and every parameter beyond those two paths' are not in the paper
(docs/paths.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from driftlab.config import Params, param
from driftlab.errors import ConfigError
from driftlab.paths import PATHS
from driftlab.paths.base import (CirclePath, ClothoidThenCirclePath, CurvaturePath, DriftProfile, MirroredPath,
                                 ReferencePath)

DIRECTIONS = ("ccw", "cw")
SPEED_MU_BELIEF = 0.0
"""``[path] speed_mu``'s default: the plan takes the controller's belief of mu (``controller.vehicle.mu``), read where
the path is built (:func:`driftlab.paths.build_path`'s ``belief``, its mu; the config keeps the 0, so a belief varied
later, by a sweep or an FMU parameter, still reaches the plan; not in the paper)."""


@dataclass(frozen=True)
class PathParams(Params):
    """What every path kind takes: the drift asked for along it, per section (not in the paper). A kind whose
    parameters derive from this gets ``beta_from``/``beta`` applied by :func:`driftlab.paths.build_path`."""

    SECTION = "path"

    beta_from: list[float] = param([], "m", "not in the paper: arc lengths where each drift section starts, from 0, "
                                   "increasing (per lap on a closed path); with beta", ge=0)
    beta: list[float] = param([], "deg", "not in the paper: the sideslip sideslip-mpc holds in each section's left "
                              "turns, mirrored in right turns (0: grip); empty: the controller's beta_ref everywhere",
                              ge=-60, le=60, radians_hint=True)
    speed: str = param("given", "-", "not in the paper: given: the speed profile as given (a waypoint file's v "
                       "column, else [scenario] v_ref) | auto: the fastest profile the road allows under it "
                       "(docs/paths.md, eq. P1-P4; a run then starts in the plan's corner, eq. P5)",
                       choices=("given", "auto"))
    speed_mu: float = param(SPEED_MU_BELIEF, "-", "not in the paper: the road friction the auto speed plan assumes; 0 "
                            "(default): the controller's belief of it, controller.vehicle.mu, read where the path is built "
                            "(driftlab.paths.build_path); > 0: the plan's own assumption", ge=0, le=2)
    speed_share: float = param(1.0, "-", "not in the paper: share of speed_mu g the auto plan uses of the friction "
                               "circle (1: the limit itself)", gt=0, le=1)
    speed_max: float = param(0.0, "m/s", "not in the paper: the auto plan's cap where the path gives no speed "
                             "(0: none; then a waypoint file's v column must cap it)", ge=0, le=150)
    speed_a_drive: float = param(0.0, "m/s^2", "not in the paper: the auto plan's drive limit (0: the friction "
                                 "circle of the axles the belief's drivetrain drives, docs/paths.md eq. P2a: the circle "
                                 "only for a car driving both)", ge=0, le=50)
    speed_a_brake: float = param(0.0, "m/s^2", "not in the paper: the auto plan's braking limit (0: as speed_a_drive, "
                                 "the driven axles' circle: the controller brakes with them)", ge=0, le=50)
    speed_region: str = param("circle", "-", "not in the paper: the force region of the auto plan (docs/paths.md, "
                              "eq. P11): circle (the road's friction circle) | octagon (the paper's inscribed friction "
                              "octagon of eq. 12: the forces its MPC may command)", choices=("circle", "octagon"))
    speed_jerk: float = param(0.0, "m/s^3", "not in the paper: the auto plan's bound on the rate of its longitudinal "
                              "acceleration (eq. P12-P14; the paper's MPC: 2 mpc.dFX_max / m; 0: none)", ge=0, le=1e4)
    speed_lead: float = param(0.0, "s", "not in the paper: the auto plan led by this time, a margin for the speed "
                              "loop's lag (docs/paths.md, eq. P16-P17; 0: none)", ge=0, le=30)


def with_drift_sections(path: ReferencePath, p: PathParams) -> ReferencePath:
    """``path`` with ``[path] beta_from``/``beta`` as its drift profile (held from each section's start), checked."""
    if not p.beta and not p.beta_from:
        return path
    if len(p.beta) != len(p.beta_from):
        raise ConfigError(f"path.beta has {len(p.beta)} value(s) and path.beta_from {len(p.beta_from)}: "
                          f"give one section start (m) for each sideslip (deg)")
    if path.drift is not None:
        raise ConfigError("path.beta is given twice: the waypoint file has a beta column; drop one of them")
    if not path.closed and math.isfinite(path.length) and p.beta_from[-1] >= path.length:
        raise ConfigError(f"path.beta_from: a section starts at {p.beta_from[-1]:g} m, past the end of the open path "
                          f"({path.length:g} m; straight after it, where sideslip-mpc asks for grip)")
    try:
        path.drift = DriftProfile(p.beta_from, p.beta, steps=True, period=path.length if path.closed else None)
    except ValueError as e:
        raise ConfigError(f"path.beta_from: {e}") from None
    return path


def plan_mu(p: PathParams, belief_mu: float | None) -> float:
    """The road friction (-) the auto speed plan of ``p`` assumes: ``speed_mu``, or ``belief_mu`` (the controller's
    belief of mu) where speed_mu is 0 (:data:`SPEED_MU_BELIEF`); refused where that belief is not given."""
    mu = belief_mu if p.speed_mu == SPEED_MU_BELIEF else p.speed_mu
    if mu is None:  # a path built apart from a config: no belief to take the plan's mu from
        raise ConfigError("path.speed_mu = 0 plans at the controller's belief of mu, which this path was built "
                          "without: give path.speed_mu > 0, or build it with its config's belief")
    return mu


def axle_limits(p: PathParams, belief, mu: float) -> tuple[float, float]:
    """(a_drive, a_brake), m/s², of the auto plan (P2; not in the paper): ``speed_a_drive`` / ``speed_a_brake``
    where given (> 0); where 0, the friction circle of the axles the belief's drivetrain drives (and so brakes: the
    controller's longitudinal force is theirs alone), c mu g times their share of the static load (eq. P2a; 0, the
    circle alone, for a car driving both axles, or without a belief)."""
    from driftlab.paths.speed import G

    share = 1.0 if belief is None else axle_share(belief)
    own = 0.0 if share >= 1.0 else p.speed_share * mu * G * share
    return p.speed_a_drive or own, p.speed_a_brake or own


def axle_share(belief) -> float:
    """The share of the static load on the axles ``belief``'s drivetrain drives (a / L for the rear alone, b / L for
    the front alone, 1 for both), -."""
    from driftlab.drivetrain import FRONT, REAR, drivetrain_of

    driven = drivetrain_of(belief).driven
    return (driven[FRONT] * belief.Fz_f + driven[REAR] * belief.Fz_r) / (belief.Fz_f + belief.Fz_r)


def axle_limits_note(p: PathParams, belief) -> str | None:
    """The line where an auto plan's given ``speed_a_drive`` / ``speed_a_brake`` (> 0) asks more than the axles the
    belief drives give, mu g times their load share (eq. P2a at c = 1; docs/derivations.md eq. 16.14 for a
    rear-driven car); None where none is given or each is within it."""
    from driftlab.paths.speed import G

    if getattr(p, "speed", None) != "auto":
        return None
    share = axle_share(belief)
    if share >= 1.0:  # both axles driven: the plan's friction circle is theirs
        return None
    limit = belief.mu * G * share
    over = [k for k in ("speed_a_drive", "speed_a_brake") if getattr(p, k) > limit * (1.0 + 1e-9)]
    if not over:
        return None
    return (f"{', '.join('path.' + k for k in over)} of the auto speed plan asks more than the car's driven axles "
            f"give: its controller brakes and drives with them only ({belief.drivetrain}), at most mu g times "
            f"their load share = {limit:.2f} m/s^2 (docs/paths.md eq. P2a): leave them 0 (that limit) or set them at "
            "most that")


def with_speed_plan(path: ReferencePath, p: PathParams, belief=None) -> ReferencePath:
    """``path`` with the friction-limited speed profile of :mod:`driftlab.paths.speed` when ``[path] speed`` is
    ``auto`` (capped by the profile the path was given, else by ``speed_max``), checked; planned at ``speed_mu``,
    or at the mu of ``belief`` (the controller's belief of the car, a VehicleParams) where speed_mu is 0
    (:data:`SPEED_MU_BELIEF`), with the drive and braking limits of :func:`axle_limits`."""
    if p.speed != "auto":
        return path
    from driftlab.paths.speed import plan

    mu = plan_mu(p, None if belief is None else belief.mu)
    a_drive, a_brake = axle_limits(p, belief, mu)
    given = path.given_v_ref(0.0) is not None
    if not given and p.speed_max <= 0:
        raise ConfigError("path.speed = \"auto\" needs a cap: a waypoint file's v column or path.speed_max (m/s)")
    cap = path.given_v_ref if given else (lambda s: p.speed_max)
    # an endless path (the spiral's final circle) is planned as far as its default run can go at the cap
    length = path.length if math.isfinite(path.length) else (p.speed_max or cap(0.0)) * path.default_duration + 100.0
    path.speed = plan(path, cap, mu, p.speed_share, a_drive, a_brake, length, p.speed_region, p.speed_jerk, p.speed_lead)
    return path


def _turning(path: ReferencePath, direction: str) -> ReferencePath:
    """``path`` as built (counter-clockwise, turning left first) or mirrored to turn right first."""
    return path if direction == "ccw" else MirroredPath(path, f"{path.name}-cw")


@dataclass(frozen=True)
class CircleParams(PathParams):
    """A circle through the origin, tangent to +x."""

    SECTION = "path"

    radius: float = param(30.0, "m", "radius (the paper's circle: 30 m); any > 0, a car of any scale (a radius the car "
                          "cannot hold at its speed is the run's result, not a refusal)", gt=0, le=1e4)
    direction: str = param("ccw", "-", "ccw: counter-clockwise, turning left (the paper's) | cw: clockwise (not in the paper)",
                           choices=DIRECTIONS)
    duration: float = param(80.0, "s", "default run length on this path (the paper's: 80 s)", gt=0)


@PATHS.register("circle", CircleParams, doc="a circle of any radius, either direction (circle30: the paper's 30 m, ccw)")
def build_circle(p: CircleParams) -> ReferencePath:
    return _turning(CirclePath(f"circle{p.radius:g}", p.radius, default_duration=p.duration), p.direction)


@dataclass(frozen=True)
class SpiralParams(PathParams):
    """The paper's variable-curvature spiral: curvature linear in arc length, then held as a circle."""

    SECTION = "path"

    kappa_start: float = param(1.0 / 30.0, "1/m", "curvature at the start (the paper: 1/30)", gt=0)
    kappa_end: float = param(1.0 / 18.0, "1/m", "curvature reached at s_ramp and held after (the paper: 1/18)", gt=0)
    s_ramp: float = param(240.0, "m", "arc length of the curvature ramp", gt=0)
    duration: float = param(60.0, "s", "default run length on this path (the paper's: 60 s)", gt=0)


@PATHS.register("spiral", SpiralParams, doc="the paper's spiral: curvature ramped from 1/30 to 1/18 1/m over 240 m, then held")
def build_spiral(p: SpiralParams) -> ClothoidThenCirclePath:
    return ClothoidThenCirclePath("spiral", p.duration, p.kappa_start, p.kappa_end, p.s_ramp)


MIN_RADIUS = 3.0
"""The tightest turn a waypoint file may ask for by default, m (``path.min_radius``: about a passenger car's turning
circle; a vehicle preset scales it by its wheelbase; not in the paper). The radii a path kind asks for itself
(circle, figure8, clothoid) are any > 0: a car of any scale."""


def _curvature_of_radius(name: str, radius: float) -> float:
    """1/radius, with 0 meaning a straight (the param's own bound refuses a negative radius)."""
    if radius == 0.0:
        return 0.0
    if not radius > 0.0:
        raise ConfigError(f"{name} = {radius:g} is not allowed: must be 0 (straight) or > 0 m")
    return 1.0 / radius


@dataclass(frozen=True)
class ClothoidParams(PathParams):
    """A clothoid: curvature linear in arc length from 1/radius_start to 1/radius_end over ``length``,
    then (``hold``) held as a circle, or the path ends (and continues straight past its end). Not in the paper
    (its spiral is this kind with 30 m -> 18 m over 240 m, held)."""

    SECTION = "path"

    radius_start: float = param(0.0, "m", "radius at the start; 0: straight (zero curvature)", ge=0, le=1e4)
    radius_end: float = param(20.0, "m", "radius reached at the end of the ramp; 0: straight", ge=0, le=1e4)
    length: float = param(100.0, "m", "arc length of the curvature ramp", gt=0, le=1e5)
    hold: bool = param(True, "-", "after the ramp, hold the final curvature (a circle) for ever; false: the path ends there")
    direction: str = param("ccw", "-", "ccw: turning left | cw: turning right", choices=DIRECTIONS)
    duration: float = param(60.0, "s", "default run length on this path", gt=0)


@PATHS.register("clothoid", ClothoidParams, doc="a curvature ramp between two radii (0: straight), optionally then held as a circle")
def build_clothoid(p: ClothoidParams) -> ReferencePath:
    k0 = _curvature_of_radius("path.radius_start", p.radius_start)
    k1 = _curvature_of_radius("path.radius_end", p.radius_end)
    if p.hold:
        path = ClothoidThenCirclePath("clothoid", p.duration, k0, k1, p.length)
    else:
        path = CurvaturePath("clothoid", p.duration, lambda s: k0 + (k1 - k0) * min(max(s / p.length, 0.0), 1.0), p.length)
    return _turning(path, p.direction)


def figure8_lobe(radius: float, transition: float) -> tuple[float, float]:
    """(hold, lobe) lengths, m, of one lobe of the figure-8: curvature ramped from 0 to 1/radius over
    ``transition``/2, held for ``hold``, ramped back to 0 over ``transition``/2. ``hold`` is solved so the
    lobe ends where it starts (its chord vanishes); the lobe then turns by (hold + transition/2)/radius,
    a little less than 2 pi, and the two passes through the crossing meet at that angle's excess."""
    k, a = 1.0 / radius, 0.5 * transition

    x, w = np.polynomial.legendre.leggauss(64)  # exact to round-off for these smooth pieces

    def half_chord(hold: float) -> float:
        # the lobe is symmetric about its middle, so the chord is along the middle's tangent
        mid = a + 0.5 * hold
        psi_mid = 0.5 * k * a + k * (mid - a)
        ramp = 0.5 * a * (x + 1.0)  # nodes on [0, a]: psi = k s^2 / (2 a)
        arc = a + 0.5 * (mid - a) * (x + 1.0)  # nodes on [a, mid]: psi = k a / 2 + k (s - a)
        return (0.5 * a * w @ np.cos(0.5 * k / a * ramp ** 2 - psi_mid)
                + 0.5 * (mid - a) * w @ np.cos(0.5 * k * a + k * (arc - a) - psi_mid))

    full = 2.0 * math.pi * radius
    from scipy.optimize import brentq  # here: scipy.optimize costs a quarter second at start-up

    hold = brentq(half_chord, full - 3.0 * transition, full + transition, xtol=1e-12)
    return hold, hold + transition


@dataclass(frozen=True)
class Figure8Params(PathParams):
    """Two circles of ``radius`` meeting at the start point, driven left lobe then right lobe (``ccw``; ``cw``:
    right first), the curvature ramped linearly from +1/radius to -1/radius over ``transition`` centred on
    each crossing, so the drift reverses there. Not in the paper."""

    SECTION = "path"

    radius: float = param(20.0, "m", "radius of each lobe; any > 0 (a car of any scale), at least path.transition",
                          gt=0, le=1e4)
    transition: float = param(10.0, "m", "arc length of each curvature reversal (+1/radius to -1/radius), centred on the crossing",
                              gt=0)
    direction: str = param("ccw", "-", "ccw: the first lobe turns left | cw: it turns right", choices=DIRECTIONS)
    duration: float = param(60.0, "s", "default run length on this path", gt=0)


@PATHS.register("figure8", Figure8Params, doc="two tangent circles driven in turn, the curvature (and drift) reversing at the crossing; laps")
def build_figure8(p: Figure8Params) -> ReferencePath:
    if p.transition > p.radius:
        raise ConfigError(f"path.transition = {p.transition:g} is not allowed: must be <= path.radius ({p.radius:g} m)")
    _, lobe = figure8_lobe(p.radius, p.transition)
    k, a = 1.0 / p.radius, 0.5 * p.transition

    def kappa(s: float) -> float:
        sign = 1.0 if s < lobe else -1.0
        h = s if s < lobe else s - lobe
        return sign * k * min(h / a, 1.0, (lobe - h) / a)

    path = CurvaturePath(f"figure8-{p.radius:g}", p.duration, kappa, 2.0 * lobe, closed=True,
                         knots=(a, lobe - a, lobe, lobe + a, 2.0 * lobe - a))
    return _turning(path, p.direction)


@dataclass(frozen=True)
class WaypointsParams(PathParams):
    """A path through the waypoints of a CSV file (columns x, y in m, optional v in m/s and beta in deg), smoothed by
    a cubic spline and parametrised by arc length. Not in the paper."""

    SECTION = "path"

    file: str = param("", "-", "CSV file of waypoints: header x,y[,v][,beta]; relative paths from the working directory",
                      resource="driftlab_waypoints.csv")
    smoothing: float = param(0.0, "m", "RMS distance the spline may stray from the waypoints (0: through every point)", ge=0)
    closed: str = param("auto", "-", "auto: closed when the last point is within 1.5 spacings of the first | closed | open",
                        choices=("auto", "closed", "open"))
    min_radius: float = param(MIN_RADIUS, "m", "the file is refused where the spline turns tighter than this (3 m "
                        "for the paper's car; a vehicle preset carries it scaled by its wheelbase, docs/vehicles.md)", gt=0)
    duration: float = param(100.0, "s", "default run length on this path", gt=0)


PROFILES = {
    # not in the paper; chosen on the hairpin preset with sideslip-mpc on the double-track plant (docs/paths.md,
    # eq. P16-P17): the paper car's jerk 2 dFX_max / m, 0.7 of the octagon's lateral face, led by 2 s
    "hairpin-grip": {"speed_region": "octagon", "speed_share": 0.7, "speed_jerk": 1.875, "speed_lead": 2.0},
}
"""Named ``[path]`` profiles of the waypoints kind (``PATHS.profile_sets("waypoints", NAME)``), not its defaults."""


@PATHS.register("waypoints", WaypointsParams, profiles=PROFILES,
                doc="a CSV of waypoints (x, y, optional v and beta) through a smoothing spline; closed if the ends meet")
def build_waypoints(p: WaypointsParams) -> ReferencePath:
    from driftlab.paths.waypoints import load_waypoint_path

    if not p.file:
        raise ConfigError("path.file must name a CSV file of waypoints (columns x,y[,v][,beta])")
    return load_waypoint_path(p.file, smoothing=p.smoothing, closed=p.closed, min_radius=p.min_radius,
                              default_duration=p.duration)
