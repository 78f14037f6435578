"""A path through waypoints read from a CSV file: a cubic smoothing spline, parametrised by arc length.

Not in the paper. The file has a header naming its columns, ``x,y`` and optionally ``v`` and ``beta``
(m, m, m/s, deg), one waypoint a row, in driving order; blank lines and lines starting with ``#`` are
skipped. The
spline (``scipy.interpolate.splprep``, periodic when the path is closed) goes through every
waypoint when ``smoothing`` is 0, else within about ``smoothing`` m RMS of them. Its heading
and curvature are the spline's own (first and second derivatives), not finite differences.
A ``v`` column is the speed profile ``v_ref(s)``, linear in arc length between waypoints. A ``beta``
column is the drift profile (:class:`driftlab.paths.base.DriftProfile`): the sideslip the
``sideslip-mpc`` controller is asked to hold in a left turn there (mirrored in a right turn, 0: grip),
linear in arc length between waypoints.

Bad files raise :class:`driftlab.errors.DriftlabInputError` with one line naming the file, the
row (waypoints counted from 1) and its line in the file.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicHermiteSpline, splev, splprep

from driftlab.errors import DriftlabInputError
from driftlab.params import RADIANS_BELOW
from driftlab.paths.base import DriftProfile, LappedPath, PathPoint

LATERAL_FACTOR = 1.5
"""A ``v`` column asking more than this times mu g of lateral acceleration is likely in km/h (a warning)."""
BETA_RADIANS_BELOW = RADIANS_BELOW
"""A ``beta`` column whose nonzero values all lie within this (deg) is likely in radians (a warning), as a config's
drift angle (:data:`driftlab.params.RADIANS_BELOW`)."""
MIN_SPACING = 1e-3
"""Consecutive waypoints closer than this (m) are a repeated point."""
GL_NODES, GL_WEIGHTS = np.polynomial.legendre.leggauss(5)
SUBDIVISIONS = 8
"""Arc-length quadrature cells per spline interval (5-point Gauss-Legendre in each)."""


OPTIONAL_COLUMNS = ("v", "beta")
"""Columns a waypoint file may add to x, y: the speed (m/s) and the drift angle asked for (deg)."""
BETA_LIMIT = 60.0
"""Largest |beta| (deg) a waypoint file may ask for, as [controller] beta_ref."""
MAX_ROWS = 100_000
"""Most waypoints a file may hold (a 20 km track at 0.2 m spacing): counted while reading, so a runaway file is
refused at once, not after building a spline through millions of points."""
MAX_EXTENT = 100e3
"""Largest side (m) of the box around a file's waypoints, checked row by row: a drift path is a few km at most,
and the spline's tightest-turn check samples every 0.1 m of it."""
MAX_LENGTH = 2 * MAX_EXTENT
"""Longest path (m, the sum of its waypoint spacings) a file may describe (a bound on that check's samples)."""


class _Waypoints:
    """Waypoints checked as they come, a file row by row or an array point by point (the one owner of these
    checks): every value finite, at most :data:`MAX_ROWS`, all within a :data:`MAX_EXTENT` box, so a runaway
    input is refused at once. ``label(i)`` names waypoint ``i`` (from 0) in a message."""

    def __init__(self, label):
        self.label = label
        self.rows: list[list[float]] = []
        self.x_lo = self.y_lo = math.inf
        self.x_hi = self.y_hi = -math.inf

    def add(self, names, values: list[float], ix: int, iy: int) -> None:
        i = len(self.rows)
        for name, v in zip(names, values):
            if not math.isfinite(v):
                raise DriftlabInputError(f"{self.label(i)}: {name} = {v} is not a finite number")
        if i >= MAX_ROWS:
            raise DriftlabInputError(f"{self.label(i)}: more than {MAX_ROWS} waypoints")
        x, y = values[ix], values[iy]
        self.x_lo, self.x_hi = min(self.x_lo, x), max(self.x_hi, x)
        self.y_lo, self.y_hi = min(self.y_lo, y), max(self.y_hi, y)
        if self.x_hi - self.x_lo > MAX_EXTENT or self.y_hi - self.y_lo > MAX_EXTENT:
            raise DriftlabInputError(f"{self.label(i)}: ({x:g}, {y:g}) m takes the waypoints beyond a "
                                     f"{MAX_EXTENT / 1e3:g} km box (waypoints are in m)")
        self.rows.append(values)


def read_waypoints(file: str | Path) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """(xy of shape (n, 2) in m, the optional columns present (``v`` m/s, ``beta`` deg), the file line of each
    row) from a waypoint CSV."""
    from driftlab.errors import file_problem

    p = Path(file)
    if (why := file_problem(p)) is not None:
        raise DriftlabInputError(f"waypoint file {p} {why}")
    try:
        with open(p, encoding="utf-8") as fh:
            return _parse_waypoints(p, fh)
    except UnicodeDecodeError:
        raise DriftlabInputError(f"waypoint file {p} is not UTF-8 text") from None


def _parse_waypoints(p: Path, fh) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    header: list[str] | None = None
    lines: list[int] = []
    points = _Waypoints(lambda i: f"{p} row {i + 1} (line {lines[i]})")
    for lineno, raw in enumerate(fh, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if header is None:
            header = [f.lower() for f in fields]
            extra = set(header) - {"x", "y"}
            if (len(set(header)) != len(header) or not {"x", "y"} <= set(header)
                    or not extra <= set(OPTIONAL_COLUMNS)):
                raise DriftlabInputError(f"{p} line {lineno}: the header must name the columns x,y and optionally "
                                         f"v and beta, each once, got {line!r}")
            ix, iy = header.index("x"), header.index("y")
            continue
        lines.append(lineno)
        where = points.label(len(points.rows))
        if len(fields) != len(header):
            raise DriftlabInputError(f"{where}: {len(fields)} values, the header names {len(header)}")
        values = []
        for name, f in zip(header, fields):
            try:
                values.append(float(f))
            except ValueError:
                raise DriftlabInputError(f"{where}: {name} = {f!r} is not a number") from None
        points.add(header, values, ix, iy)
    if header is None:
        raise DriftlabInputError(f"waypoint file {p} is empty: expected a header x,y[,v][,beta] and at least 4 rows")
    data = np.array(points.rows, dtype=float).reshape(-1, len(header))
    col = {name: data[:, i] for i, name in enumerate(header)}
    return np.column_stack((col["x"], col["y"])), {k: col[k] for k in OPTIONAL_COLUMNS if k in col}, np.array(lines)


def _check_columns(extra: dict[str, np.ndarray], label) -> None:
    """A speed column > 0 and a drift column within +-:data:`BETA_LIMIT` deg (``label(i)`` names waypoint i)."""
    v = extra.get("v")
    if v is not None and len(bad := np.nonzero(v <= 0.0)[0]):
        i = int(bad[0])
        raise DriftlabInputError(f"{label(i)}: v = {v[i]:g} m/s must be > 0")
    beta = extra.get("beta")
    if beta is not None and len(bad := np.nonzero(np.abs(beta) > BETA_LIMIT)[0]):
        i = int(bad[0])
        raise DriftlabInputError(f"{label(i)}: beta = {beta[i]:g} deg must be within +-{BETA_LIMIT:g}")


def curvature(dx, dy, ddx, ddy):
    """Signed curvature (1/m) of a plane curve from its first and second derivatives in any parameter."""
    return (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3


class SplinePath(LappedPath):
    """The arc-length parametrised spline through waypoints ``xy`` (m), closed or open, with an optional
    speed ``v`` (m/s) and drift angle ``beta`` (deg, :class:`DriftProfile`) at each waypoint. The path starts at
    the first waypoint, heading along the spline. Build it with :func:`path_from_points` (arrays) or
    :func:`load_waypoint_path` (a CSV), which check the waypoints; this constructor refuses only what would crash
    the spline fit."""

    def __init__(self, name: str, xy: np.ndarray, closed: bool, smoothing: float = 0.0, v: np.ndarray | None = None,
                 default_duration: float = 100.0, beta: np.ndarray | None = None):
        xy = np.asarray(xy, dtype=float)
        if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 4 or not np.isfinite(xy).all():  # fitpack may crash on these
            raise DriftlabInputError(f"SplinePath {name}: the waypoints must be finite, of shape (N >= 4, 2), got "
                                     f"shape {xy.shape}; driftlab.paths.path_from_points builds it with every check")
        self.name = name
        self.default_duration = default_duration
        self.closed = closed
        pts = np.vstack((xy, xy[:1])) if closed else xy
        chord = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))))
        # parameter = chord length, so the spline's parameter is nearly arc length already
        n = len(pts)
        self._tck, _ = splprep(pts.T, u=chord, s=n * smoothing ** 2, k=3, per=int(closed), quiet=2)
        self._u_end = chord[-1]
        # arc length s(u) by Gauss-Legendre on fine cells; u(s) as a Hermite cubic (du/ds = 1/speed)
        edges = np.linspace(0.0, 1.0, SUBDIVISIONS + 1)
        u_nodes = np.concatenate([chord[i] + (chord[i + 1] - chord[i]) * edges[:-1] for i in range(n - 1)] + [chord[-1:]])
        lo, hi = u_nodes[:-1], u_nodes[1:]
        q = 0.5 * (lo + hi)[:, None] + 0.5 * (hi - lo)[:, None] * GL_NODES[None, :]
        speed_q = self._speed(q.ravel()).reshape(q.shape)
        cell = 0.5 * (hi - lo) * (speed_q @ GL_WEIGHTS)
        s_nodes = np.concatenate(([0.0], np.cumsum(cell)))
        self._u_of_s = CubicHermiteSpline(s_nodes, u_nodes, 1.0 / self._speed(u_nodes))
        self.length = float(s_nodes[-1])
        self.waypoint_s = s_nodes[::SUBDIVISIONS][: len(xy)]
        """Arc length of each waypoint's spline parameter, m."""
        d = np.array(splev(u_nodes, self._tck, der=1))
        self._s_nodes = s_nodes
        self._psi_nodes = np.unwrap(np.arctan2(d[1], d[0]))
        self.turn_per_lap = float(self._psi_nodes[-1] - self._psi_nodes[0]) if closed else 0.0
        if closed:
            self.turn_per_lap = 2.0 * math.pi * round(self.turn_per_lap / (2.0 * math.pi))
        self._v = None if v is None else np.asarray(v, dtype=float)
        self._beta_deg = beta
        self.file = name
        """The file it was read from (load_waypoint_path sets it), for its notes."""
        if beta is not None:
            self.drift = DriftProfile(self.waypoint_s, beta, steps=False, period=self.length if closed else None)

    def _speed(self, u: np.ndarray) -> np.ndarray:
        dx, dy = splev(u, self._tck, der=1)
        return np.hypot(dx, dy)

    def _derivs(self, s: float):
        u = float(self._u_of_s(s))
        x, y = splev(u, self._tck)
        dx, dy = splev(u, self._tck, der=1)
        ddx, ddy = splev(u, self._tck, der=2)
        return float(x), float(y), float(dx), float(dy), float(ddx), float(ddy)

    def _point_on(self, s: float) -> PathPoint:
        x, y, dx, dy, ddx, ddy = self._derivs(s)
        # the heading continuous with the tabulated unwrapped heading at the nearest node
        ref = float(np.interp(s, self._s_nodes, self._psi_nodes))
        psi = ref + math.remainder(math.atan2(dy, dx) - ref, 2.0 * math.pi)
        return PathPoint(s, x, y, psi, curvature(dx, dy, ddx, ddy))

    def _kappa_on(self, s: float) -> float:
        return curvature(*self._derivs(s)[2:])

    def kappa_table(self, s: np.ndarray) -> np.ndarray:
        """Curvature (1/m) at many arc lengths ``s`` in [0, length] at once."""
        u = self._u_of_s(np.asarray(s, dtype=float))
        dx, dy = (np.asarray(a) for a in splev(u, self._tck, der=1))
        ddx, ddy = (np.asarray(a) for a in splev(u, self._tck, der=2))
        return curvature(dx, dy, ddx, ddy)

    def kappa_ahead(self, s: float, ds) -> np.ndarray:
        """As :meth:`kappa` at ``s + ds``, evaluated at once (the MPC's preview calls it every step)."""
        at = s + np.atleast_1d(np.asarray(ds, dtype=float))
        if self.closed:
            return self.kappa_table(at - np.floor(at / self.length) * self.length)
        beyond = at > self.length
        k = self.kappa_table(np.clip(at, 0.0, self.length))
        k[beyond] = 0.0
        return k

    def unit_notes(self, mu: float, g: float) -> list[str]:
        """One-line warnings where the file's columns look like another unit (not errors; not in the paper): a ``v``
        asking a lateral acceleration v^2 |kappa| above :data:`LATERAL_FACTOR` times ``mu g`` at a waypoint (km/h for
        m/s?; not where an auto plan replaces it), a ``beta`` whose nonzero values all lie within
        :data:`BETA_RADIANS_BELOW` deg (radians for degrees?). ``mu``: the road's largest."""
        notes = []
        if self._v is not None and self.speed is None:
            a_y = self._v ** 2 * np.abs(self.kappa_table(self.waypoint_s))
            i = int(np.argmax(a_y))
            if a_y[i] > LATERAL_FACTOR * mu * g:
                notes.append(f"{self.file} row {i + 1}: v = {self._v[i]:g} m/s on a {1 / abs(self.kappa(self.waypoint_s[i])):.3g} "
                             f"m radius asks v^2 kappa = {a_y[i]:.3g} m/s^2, {a_y[i] / (mu * g):.3g} times mu g "
                             f"({mu * g:.3g} m/s^2), more than the road holds (v is in m/s: in km/h it would be "
                             f"{self._v[i] / 3.6:.3g} m/s; path.speed = \"auto\" caps it at the road's limit)")
        if self._beta_deg is not None:
            nonzero = np.abs(self._beta_deg[self._beta_deg != 0.0])
            if len(nonzero) and nonzero.max() < BETA_RADIANS_BELOW:
                i = int(np.argmax(np.abs(self._beta_deg)))
                notes.append(f"{self.file}: every nonzero beta lies within {BETA_RADIANS_BELOW:g} deg (largest "
                             f"{self._beta_deg[i]:g} at row {i + 1}): beta is in degrees (in radians that would be "
                             f"{math.degrees(self._beta_deg[i]):.3g} deg)")
        return notes

    def given_v_ref(self, s: float) -> float | None:
        if self._v is None:
            return None
        if self.closed:
            return float(np.interp(s, self.waypoint_s, self._v, period=self.length))
        return float(np.interp(s, self.waypoint_s, self._v))


def load_waypoint_path(file: str | Path, smoothing: float = 0.0, closed: str = "auto", min_radius: float = 3.0,
                       default_duration: float = 100.0) -> SplinePath:
    """The :class:`SplinePath` of a waypoint CSV, refused (DriftlabInputError, one line naming the row) when the
    file has fewer than 4 waypoints, a non-finite value, a waypoint repeating the previous one, a speed <= 0,
    or where the spline turns tighter than ``min_radius`` m.

    ``closed``: ``auto`` closes the path when the last waypoint is within 1.5 median spacings of the first;
    ``closed`` or ``open`` force it. On a closed path a last waypoint within half a spacing of the first is
    dropped as the first's repeat (the track closes through the first)."""
    p = Path(file)
    xy, extra, lines = read_waypoints(p)
    path = _spline_path(p.stem, xy, extra, lambda i: f"{p} row {i + 1} (line {lines[i]})", str(p), closed, smoothing,
                        min_radius, default_duration)
    path.file = str(p)
    return path


def path_from_points(x, y=None, closed: bool | str = "auto", v=None, beta=None, smoothing: float = 0.0,
                     min_radius: float = 3.0, name: str = "points", default_duration: float = 100.0) -> SplinePath:
    """The spline path through waypoints given as arrays (not in the paper): what a waypoint CSV gives
    (:func:`load_waypoint_path`), with the same checks, each refused with one line naming the point (from 0).

    ``x``, ``y``: N coordinates each (m), or ``x`` alone of shape (N, 2); N >= 4 distinct consecutive points, in
    driving order. ``closed``: True, False or ``"auto"`` (closed when the last point is within 1.5 median spacings
    of the first); on a closed path a last point within half a spacing of the first is dropped as its repeat.
    ``v``: the speed profile (m/s, > 0), ``beta``: the drift profile (deg, within +-60), one value per point, or None.
    ``smoothing`` (m RMS), ``min_radius`` (m): as ``[path] smoothing`` and ``min_radius`` of the waypoints kind."""
    xy = _points_array(x, y)
    n = len(xy)
    extra = {}
    for key, col in (("v", v), ("beta", beta)):
        if col is not None:
            arr = np.asarray(col, dtype=float)
            if arr.shape != (n,):
                raise DriftlabInputError(f"path_from_points: {key} must hold one value per point ({n}), got shape "
                                         f"{arr.shape}")
            extra[key] = arr
    names = ("x", "y", *extra)
    points = _Waypoints(lambda i: f"path_from_points: point {i}")
    for i in range(n):
        points.add(names, [float(xy[i, 0]), float(xy[i, 1]), *(float(c[i]) for c in extra.values())], 0, 1)
    mode = {True: "closed", False: "open"}.get(closed, closed) if isinstance(closed, bool) else closed
    if mode not in ("auto", "closed", "open"):
        raise DriftlabInputError(f"path_from_points: closed must be True, False or 'auto', got {closed!r}")
    return _spline_path(name, xy, extra, points.label, "path_from_points", mode, smoothing, min_radius,
                        default_duration)


def _points_array(x, y) -> np.ndarray:
    """(N, 2) float array of ``x``, ``y`` (N each) or of ``x`` alone shaped (N, 2); one line where not."""
    if y is not None and (np.ndim(x) != 1 or np.shape(x) != np.shape(y)):
        raise DriftlabInputError(f"path_from_points: x and y must be 1-D of the same length, got shapes "
                                 f"{np.shape(x)} and {np.shape(y)}")
    try:
        xy = np.asarray(x, dtype=float) if y is None else np.column_stack((np.asarray(x, dtype=float),
                                                                           np.asarray(y, dtype=float)))
    except (TypeError, ValueError) as exc:
        raise DriftlabInputError(f"path_from_points: the points must be numbers ({exc})") from None
    if xy.ndim != 2 or xy.shape[1] != 2:
        hint = " (transpose it: xy.T)" if xy.ndim == 2 and xy.shape[0] == 2 else ""
        raise DriftlabInputError(f"path_from_points: points must have shape (N, 2) or be given as x and y, got "
                                 f"shape {xy.shape}{hint}")
    return xy


def _spline_path(name: str, xy: np.ndarray, extra: dict[str, np.ndarray], label, source: str, closed: str,
                 smoothing: float, min_radius: float, default_duration: float) -> SplinePath:
    """The checks a set of waypoints passes after its values (:class:`_Waypoints`), then its spline: columns,
    N >= 4, total length, no repeated consecutive point, the closing point, the tightest turn. ``label(i)``
    names waypoint i, ``source`` the whole set (a file, ``path_from_points``)."""
    _check_columns(extra, label)
    if len(xy) < 4:
        raise DriftlabInputError(f"{source}: {len(xy)} waypoint(s); at least 4 are needed")
    gaps = np.hypot(*np.diff(xy, axis=0).T)
    if gaps.sum() > MAX_LENGTH:
        raise DriftlabInputError(f"{source}: the waypoints span {gaps.sum() / 1e3:.4g} km of path, more than "
                                 f"{MAX_LENGTH / 1e3:g} km (waypoints are in m)")
    rep = np.nonzero(gaps < MIN_SPACING)[0]
    end_gap, spacing = float(np.hypot(*(xy[-1] - xy[0]))), float(np.median(gaps))
    is_closed = closed == "closed" or (closed == "auto" and end_gap <= 1.5 * spacing)
    if is_closed and end_gap <= 0.5 * spacing:
        xy = xy[:-1]
        extra = {k: c[:-1] for k, c in extra.items()}
        rep = rep[rep < len(xy) - 1]
    if len(rep):
        i = int(rep[0]) + 1
        raise DriftlabInputError(f"{label(i)}: repeats the waypoint before it (consecutive waypoints must differ "
                                 f"by at least {MIN_SPACING * 1e3:g} mm)")
    if len(xy) < 4:
        raise DriftlabInputError(f"{source}: {len(xy)} distinct waypoint(s); at least 4 are needed")
    path = SplinePath(name, xy, is_closed, smoothing, extra.get("v"), default_duration, extra.get("beta"))
    s = np.linspace(0.0, path.length, max(int(path.length / 0.1), 10) + 1)
    k = np.abs(path.kappa_table(s))
    worst = int(np.argmax(k))
    if not k[worst] * min_radius <= 1.0:  # also catches a NaN curvature
        i = int(np.argmin(np.abs(path.waypoint_s - s[worst])))
        radius = 1.0 / k[worst] if k[worst] > 0 else math.nan
        raise DriftlabInputError(f"{label(i)}: the spline turns at radius {radius:.2g} m near this "
                                 f"waypoint, tighter than path.min_radius = {min_radius:g} m (smooth the waypoints, "
                                 f"raise path.smoothing, or for a smaller car lower path.min_radius: a --vehicle "
                                 f"preset scales it with the car, docs/vehicles.md)")
    return path
