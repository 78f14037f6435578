"""A friction-limited speed profile along any path: ``[path] speed = "auto"`` (not in the paper).

The fastest speed v(s) the road allows under a cap v_cap(s) (a waypoint file's ``v`` column, or
``[path] speed_max``), by the classic three passes over a grid of arc length (docs/paths.md,
"A friction-limited speed profile", eq. P1-P4):

- (P1) the lateral limit of a share ``c`` of the friction circle, v² |kappa| <= c mu g:
  v(s) = min(v_cap(s), sqrt(c mu g / |kappa(s)|));
- (P2) the longitudinal capacity left at each point by the friction circle of radius c mu g,
  a_x(v, kappa) = sqrt((c mu g)² - (v² kappa)²), capped by the drive (``speed_a_drive``) and
  braking (``speed_a_brake``) limits where they are given (> 0);
- (P3) forward (drive): v(s + ds)² <= v(s)² + 2 a_x(v(s), kappa(s)) ds;
- (P4) backward (brake): v(s)² <= v(s + ds)² + 2 a_x(v(s + ds), kappa(s + ds)) ds.

A closed path is planned over three laps and its middle lap kept, so the profile is periodic and
the braking before the start line sees the first corner of the next lap. The plan assumes
``speed_mu``: its own assumption of the road, stated in ``[path]`` (a planner may assume less
than the controller's belief; no other parameter is read or overridden).

Two limits of the controller that drives the plan can be stated in ``[path]`` (docs/paths.md, eq. P11-P14):

- (P11) the force region ``speed_region``: ``circle`` (the road's, radius c mu g) or ``octagon`` (the paper's
  friction octagon of eq. 12, inscribed: faces at 0, 45, 90 and 135 deg at cos(pi/8) c mu g; the set of forces
  the paper's MPC may command, so a plan outside it is one the controller is forbidden to follow);
- (P12) the jerk ``speed_jerk`` j (m/s^3): |d a_x / dt| <= j, the longitudinal force's rate bound over the mass
  (the paper's eq. 13: j = 2 dFX_max / m for two axles). With it the plan is the linear programme (P13) in
  b = v^2 on the grid, solved by HiGHS, its rate bound per metre j / v(s) at the speed of the previous solve
  until that is a fixed point (P14).

A margin for the speed loop's lag (docs/paths.md, eq. P16-P17): ``speed_lead`` tau (s), the plan led by tau,
v_lead(s) = min of v over [s, s + v(s) tau] (a first-order lag tau follows a ramp of a_x tau a_x behind, i.e. the
plan delayed by tau; the led plan makes up for it). With a jerk too, the led plan is planned again under the
jerk with itself as the cap (P18): the window's least puts a corner into a_x at every peak of v. Not in the paper.
"""

from __future__ import annotations

import math

import numpy as np

G = 9.81
"""Gravity, m/s² (the value the whole package uses)."""
DS = 0.25
"""Grid step of the plan, m."""


def starts_in_corner(path) -> bool:
    """(P5): a run on a path whose speed is planned starts in the plan's steady corner (else as the paper's)."""
    return path.speed is not None


def start_acceleration(path) -> float:
    """(P15): the plan's longitudinal acceleration at s = 0, a_x = d(v²/2)/ds over one grid step, m/s²."""
    v0, v1 = path.speed.at(0.0), path.speed.at(DS)
    return (v1 * v1 - v0 * v0) / (2.0 * DS)


class SpeedProfile:
    """v_ref(s) (m/s) linear between the grid's points ``s`` (m); periodic with ``period`` (m) on a closed path,
    else the last value past the end."""

    def __init__(self, s: np.ndarray, v: np.ndarray, period: float | None = None):
        self.s, self.v, self.period = np.asarray(s, float), np.asarray(v, float), period

    def at(self, s: float) -> float:
        return float(np.interp(s, self.s, self.v, period=self.period))


OCTAGON_FACE = math.cos(math.pi / 8.0)
"""(P11): the inscribed friction octagon's face distance over the circle's radius (the paper's eq. 12)."""
REGIONS = ("circle", "octagon")


def lateral_limit(a_total: float, region: str) -> float:
    """(P1, P11): the largest lateral acceleration (m/s²) the region of radius ``a_total`` holds with no a_x."""
    return a_total * (OCTAGON_FACE if region == "octagon" else 1.0)


def longitudinal_capacity(v: float, kappa: float, a_total: float, a_cap: float, region: str = "circle") -> float:
    """(P2, P11): what the friction region of radius ``a_total`` (m/s²) leaves along the path at speed ``v`` (m/s)
    on curvature ``kappa`` (1/m), capped by ``a_cap`` (m/s², <= 0: no cap). The octagon's faces at 0 and 45 deg
    bound |a_x| by r and by sqrt(2) r - a_y (r = cos(pi/8) a_total)."""
    a_y = v * v * abs(kappa)
    if region == "octagon":
        r = OCTAGON_FACE * a_total
        a_x = max(min(r, math.sqrt(2.0) * r - a_y), 0.0) if a_y <= r else 0.0
    else:
        a_x = math.sqrt(max(a_total * a_total - a_y * a_y, 0.0))
    return min(a_x, a_cap) if a_cap > 0 else a_x


def friction_limited(kappa: np.ndarray, v_cap: np.ndarray, ds: float, a_total: float, a_drive: float = 0.0,
                     a_brake: float = 0.0, region: str = "circle") -> np.ndarray:
    """(P1)-(P4) on a grid of step ``ds`` (m): curvature ``kappa`` (1/m) and cap ``v_cap`` (m/s) at each point;
    ``a_total`` = c mu g, m/s²; ``region`` (P11). Returns v (m/s) at each point, open at both ends (no speed
    asked at either)."""
    with np.errstate(divide="ignore"):
        v = np.minimum(v_cap, np.sqrt(lateral_limit(a_total, region) / np.abs(kappa)))
    for i in range(len(v) - 1):  # (P3)
        reach = math.sqrt(v[i] ** 2 + 2.0 * longitudinal_capacity(v[i], kappa[i], a_total, a_drive, region) * ds)
        v[i + 1] = min(v[i + 1], reach)
    for i in range(len(v) - 2, -1, -1):  # (P4)
        a_x = longitudinal_capacity(v[i + 1], kappa[i + 1], a_total, a_brake, region)
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * a_x * ds))
    return v


def region_faces(a_total: float, region: str, sides: int = 16) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P11, P13): the region as half-planes n_x a_x + n_y a_y <= r over a_y >= 0: the octagon's five faces, or
    the polygon inscribed in the circle with vertices at k pi / ``sides`` (exact at pure a_x and pure a_y)."""
    if region == "octagon":
        th = np.arange(5) * math.pi / 4.0
        r = np.full(5, OCTAGON_FACE * a_total)
    else:
        th = (np.arange(sides) + 0.5) * math.pi / sides
        r = np.full(sides, a_total * math.cos(math.pi / (2 * sides)))
    return np.cos(th), np.sin(th), r


def _lp_rows(kappa, ds, faces, closed: bool, dt_next: np.ndarray, jerk: float, a_drive: float, a_brake: float):
    """(P13)'s inequality rows A b <= h in b = v² (sparse COO), segment k from point k to k + 1 (mod n if closed):
    a_k = (b_k+1 - b_k) / (2 ds); each end's (a_k, |kappa| b) inside the region; the drive and braking caps; and
    |a_k+1 - a_k| <= j dt_k (dt_k = ds / v at point k + 1, P14)."""
    n = len(kappa)
    nseg = n if closed else n - 1
    k = np.arange(nseg)
    k1 = (k + 1) % n
    nx, ny, r = faces
    rows, cols, vals, rhs = [], [], [], []
    row = 0

    def add(coef: list[tuple[np.ndarray, np.ndarray]], h: np.ndarray) -> None:
        nonlocal row
        idx = row + np.arange(len(h))
        for c, v in coef:
            rows.append(idx), cols.append(c), vals.append(v)
        rhs.append(h)
        row += len(h)

    one = np.ones(nseg) / (2.0 * ds)
    for end in (k, k1):  # (P13) the region at both ends of each segment
        lat = np.abs(kappa[end])
        for fx, fy, fr in zip(nx, ny, r):
            coef = [(k1, fx * one), (k, -fx * one), (end, fy * lat)]
            add(coef, np.full(nseg, fr))
    if a_drive > 0:
        add([(k1, one), (k, -one)], np.full(nseg, a_drive))
    if a_brake > 0:
        add([(k, one), (k1, -one)], np.full(nseg, a_brake))
    if jerk > 0:  # (P12) between segment k and segment k + 1
        m = nseg if closed else nseg - 1
        j = np.arange(m)
        a, b, c = j, (j + 1) % n, (j + 2) % n  # a_{j+1} - a_j = (b_c - 2 b_b + b_a) / (2 ds)
        w = np.ones(m) / (2.0 * ds)
        lim = jerk * dt_next[b]
        add([(c, w), (b, -2 * w), (a, w)], lim)
        add([(c, -w), (b, 2 * w), (a, -w)], lim)
    from scipy.sparse import coo_matrix

    A = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(row, n)).tocsr()
    return A, np.concatenate(rhs)


MAX_SOLVES = 30
"""(P14): the fixed point's iteration limit (it converges in a few on the shipped paths)."""


def rate_limited(kappa: np.ndarray, v_cap: np.ndarray, v_free: np.ndarray, ds: float, a_total: float, jerk: float,
                 a_drive: float = 0.0, a_brake: float = 0.0, region: str = "circle", closed: bool = False,
                 tol: float = 1e-4) -> np.ndarray:
    """(P13)-(P14): the profile of largest sum of v² on the grid within the region, the caps and the jerk ``jerk``
    (m/s³), periodic if ``closed``. ``v_free``: the plan without the jerk (P1-P4), an upper bound, where the rate
    bound per metre is first taken; then at the last solution's speed until it moves by less than ``tol``
    (relative). The last solve takes it at w = (1 + tol) times that speed and is bounded by w, so |da_x/dt| <= j
    holds exactly."""
    from scipy.optimize import linprog

    faces = region_faces(a_total, region)
    with np.errstate(divide="ignore"):
        b_max = np.minimum(v_cap, np.sqrt(lateral_limit(a_total, region) / np.abs(kappa))) ** 2

    def solve(w: np.ndarray, bounded: bool) -> np.ndarray:
        A, h = _lp_rows(kappa, ds, faces, closed, ds / np.maximum(w, 1e-3), jerk, a_drive, a_brake)
        upper = np.minimum(b_max, w ** 2) if bounded else b_max
        res = linprog(-1.0 / np.maximum(w, 0.5) ** 3, A_ub=A, b_ub=h, bounds=np.column_stack((np.zeros(len(kappa)), upper)),
                      method="highs")
        if res.status != 0:
            raise RuntimeError(f"rate-limited speed plan: {res.message}")
        return np.sqrt(np.maximum(res.x, 0.0))

    w = np.asarray(v_free, float)
    for _ in range(MAX_SOLVES):
        v = solve(w, False)
        moved = np.max(np.abs(v - w) / np.maximum(w, 1e-3))
        w = v
        if moved < tol:
            break
    return solve(w * (1.0 + tol), True)


def led(v: np.ndarray, ds: float, tau: float, closed: bool) -> np.ndarray:
    """(P16): ``v`` (m/s, grid of step ``ds`` m) led by ``tau`` (s): at each point the least of v over the next
    v tau metres (periodic if ``closed``, else the last value past the end). Never above ``v``."""
    if tau <= 0:
        return v
    reach = v * tau
    steps = int(math.ceil(reach.max() / ds)) if len(v) else 0
    out = v.copy()
    for k in range(1, steps + 1):
        ahead = np.roll(v, -k) if closed else np.concatenate((v[k:], np.full(min(k, len(v)), v[-1])))
        out = np.where(k * ds <= reach + 1e-12, np.minimum(out, ahead), out)
    return out


def plan(path, v_cap, mu: float, share: float, a_drive: float, a_brake: float, plan_length: float,
         region: str = "circle", jerk: float = 0.0, lead: float = 0.0) -> SpeedProfile:
    """The friction-limited :class:`SpeedProfile` of ``path`` (its ``kappa_ahead``) under ``v_cap(s)`` (m/s, a
    callable) in the force ``region`` (P11), with the jerk bound ``jerk`` (m/s³, 0: none; P12-P14), planned over one
    lap of a closed path, else over ``plan_length`` m; led by ``lead`` s (P16, 0: not; with a jerk P18)."""
    a_total = share * mu * G
    if path.closed:
        n = max(int(math.ceil(path.length / DS)), 8)
        s = np.linspace(0.0, path.length, n, endpoint=False)
        s3 = np.concatenate((s - path.length, s, s + path.length))
        kappa3, cap3 = path.kappa_ahead(0.0, s3), np.array([v_cap(x) for x in s3])
        v = friction_limited(kappa3, cap3, path.length / n, a_total, a_drive, a_brake, region)[n:2 * n]
        kappa, cap, ds = kappa3[n:2 * n], cap3[n:2 * n], path.length / n
        return SpeedProfile(s, jerk_led(kappa, cap, v, ds, a_total, a_drive, a_brake, region, jerk, lead, True),
                            period=path.length)
    n = max(int(math.ceil(plan_length / DS)), 8) + 1
    s = np.linspace(0.0, plan_length, n)
    kappa, cap = path.kappa_ahead(0.0, s), np.array([v_cap(x) for x in s])
    ds = plan_length / (n - 1)
    v = friction_limited(kappa, cap, ds, a_total, a_drive, a_brake, region)
    return SpeedProfile(s, jerk_led(kappa, cap, v, ds, a_total, a_drive, a_brake, region, jerk, lead, False))


def jerk_led(kappa, cap, v, ds, a_total, a_drive, a_brake, region, jerk, lead, closed) -> np.ndarray:
    """The plan (P1-P4) ``v`` bounded in jerk (P12-P14) and led by ``lead`` s (P16); where both are asked, the led
    plan is planned again under the jerk with its own values as the cap (P18: the lead's least over a window puts a
    corner into a_x at every peak of v, where braking follows driving)."""
    if jerk > 0:
        v = rate_limited(kappa, cap, v, ds, a_total, jerk, a_drive, a_brake, region, closed=closed)
    v = led(v, ds, lead, closed)
    if jerk > 0 and lead > 0:  # (P18)
        v = rate_limited(kappa, np.minimum(cap, v), v, ds, a_total, jerk, a_drive, a_brake, region, closed=closed)
    return v


def step_jerk(path, T: float, length: float) -> tuple[float, float]:
    """(P19): the largest rate of change of the longitudinal acceleration (m/s³) that following the path's speed
    profile asks of a controller stepping every ``T`` s, and the arc length (m) where, over the first ``length`` m:
    the car's arc lengths s_k+1 = s_k + v(s_k) T, each step's mean acceleration a_k = (v_k+1² − v_k²) / (2 (s_k+1 −
    s_k)) and the rate |a_k+1 − a_k| / T. (0, 0) without a speed profile. Not in the paper."""
    if path.v_ref(0.0) is None:
        return 0.0, 0.0
    s, v = [0.0], [path.v_ref(0.0)]
    while len(s) < 10 ** 6:
        nxt = s[-1] + max(v[-1], 0.1) * T  # a profile at rest still moves the walk on
        if nxt > length:
            break
        s.append(nxt)
        v.append(path.v_ref(nxt))
    s_a, v_a = np.array(s), np.array(v)
    a = np.diff(v_a ** 2) / (2.0 * np.diff(s_a))
    if len(a) < 2:
        return 0.0, 0.0
    rate = np.abs(np.diff(a)) / T
    k = int(np.argmax(rate))
    return float(rate[k]), float(s_a[k + 1])


def jerk_note(path, T: float, bound: float, auto: bool) -> str | None:
    """(P19): one line where following ``path``'s speed profile at steps of ``T`` s asks a rate of change of the
    acceleration beyond ``bound`` (m/s³, a controller's force-rate bound over its mass), naming the value, where and
    the plan that holds it (``auto``: the path's speed is planned already, without a jerk bound); None where it does
    not, or on an endless path. Not in the paper."""
    if not math.isfinite(path.length):
        return None
    jerk, s = step_jerk(path, T, path.length)
    if jerk <= bound:
        return None
    fix = (f"path.speed_jerk = {bound:.4g}" if auto else f"path.speed = \"auto\" with path.speed_jerk = {bound:.4g}")
    return (f"the path's speed profile changes its acceleration at up to {jerk:.3g} m/s^3 (at s = {s:.0f} m), beyond "
            f"the {bound:.3g} m/s^3 of the force-rate bound (2 mpc.dFX_max / m of the belief, eq. 13): the car cannot "
            f"follow it there; {fix} plans one it can (docs/paths.md eq. P12, P19)")
