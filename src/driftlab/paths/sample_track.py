"""The design of the sample track, src/driftlab/data/track.csv (not in the paper).

A closed track driven counter-clockwise, built from straights and circular arcs, every change of
curvature a linear ramp over ``TRANSITION`` m centred on the joint (so each piece keeps its
turning angle): the start/finish straight, two 90 degree corners of radius 20 m joined by a
straight, a straight with a chicane of radius 40 m (left, right, left), a 180 degree sweeper of
radius 40 m, back onto the start/finish straight. The lengths of the start/finish straight and of
the straight between the 20 m corners are solved so the track closes.

At 10 m/s the straights are grip sections and the corners ask for 0.25 (R 40) and 0.5 (R 20) rad/s
of yaw rate, drift sections for the paper's controller; the chicane reverses the turn twice.

``python -m driftlab.paths.sample_track src/driftlab/data/track.csv`` rewrites the file;
``python -m driftlab.paths.sample_track --drift src/driftlab/data/track_sections.csv`` writes the same
track with a ``beta`` column (:data:`SECTION_BETA`): drift in the two 20 m corners and the sweeper,
grip through the chicane (preset ``track-sections``).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from driftlab.paths.base import CurvaturePath

TRANSITION = 10.0
"""Arc length of each curvature ramp, m."""
SPACING = 2.5
"""Waypoint spacing, m."""
CHICANE_ANGLE = math.radians(20.0)
"""Turn of the chicane's first and last arcs (its middle arc turns twice this the other way), rad."""
SECTION_BETA = {"corner": -20.0, "sweeper": -20.0, "chicane": 0.0}
"""The drift asked for (deg, as [controller] beta_ref: the value in a left turn) in each kind of piece of the
track_sections.csv variant: the drift of profile 'reversal' in the corners and the sweeper, grip in the
chicane; 0 on the straights, where sideslip-mpc asks for grip anyway. Chosen to show both kinds of section,
not tuned."""


def pieces(start_straight: float, mid_straight: float) -> list[tuple[str, float, float]]:
    """(name, length m, curvature 1/m) of each piece, in driving order from the middle of the start/finish straight."""
    def arc(name, radius, angle):
        return (name, radius * abs(angle), math.copysign(1.0 / radius, angle))

    return [("start/finish straight (2nd half)", 0.5 * start_straight, 0.0),
            arc("corner 1, R 20 m, 90 deg left", 20.0, math.pi / 2),
            ("straight between the 20 m corners", mid_straight, 0.0),
            arc("corner 2, R 20 m, 90 deg left", 20.0, math.pi / 2),
            ("straight before the chicane", 30.0, 0.0),
            arc("chicane left, R 40 m", 40.0, CHICANE_ANGLE),
            arc("chicane right, R 40 m", 40.0, -2.0 * CHICANE_ANGLE),
            arc("chicane left, R 40 m", 40.0, CHICANE_ANGLE),
            ("straight after the chicane", 30.0, 0.0),
            arc("sweeper, R 40 m, 180 deg left", 40.0, math.pi),
            ("start/finish straight (1st half)", 0.5 * start_straight, 0.0)]


def curvature_knots(pcs) -> tuple[np.ndarray, np.ndarray]:
    """Knots (s m, kappa 1/m) of the piecewise-linear curvature: a ramp of TRANSITION centred on each joint."""
    s, k = [0.0], [pcs[0][2]]
    at = 0.0
    for (_, length, k0), (_, _, k1) in zip(pcs[:-1], pcs[1:]):
        at += length
        s += [at - 0.5 * TRANSITION, at + 0.5 * TRANSITION]
        k += [k0, k1]
    at += pcs[-1][1]
    return np.array(s + [at]), np.array(k + [pcs[-1][2]])


def _build(start_straight: float, mid_straight: float) -> CurvaturePath:
    s, k = curvature_knots(pieces(start_straight, mid_straight))
    return CurvaturePath("track-design", 100.0, lambda x: float(np.interp(x, s, k)), float(s[-1]), closed=True, knots=s)


def free_straights() -> tuple[float, float]:
    """Lengths (m) of the start/finish straight and of the straight between the 20 m corners that close the track."""
    a0, b0 = 100.0, 40.0
    trial = _build(a0, b0)
    end = trial._point_on(trial.length)
    # the start/finish straight runs along +x and the other free straight along +y, so the
    # closure error is linear in their lengths
    return a0 - end.x, b0 - end.y


def design() -> CurvaturePath:
    """The track as a closed curvature path."""
    return _build(*free_straights())


def section_beta(s: np.ndarray) -> np.ndarray:
    """The drift asked for (deg, :data:`SECTION_BETA`) at arc lengths ``s`` (m) of one lap: each piece's value
    from the middle of the ramp before it to the middle of the ramp after it."""
    pcs = pieces(*free_straights())
    ends = np.cumsum([length for _, length, _ in pcs])
    values = [next((b for key, b in SECTION_BETA.items() if name.startswith(key)), 0.0) for name, _, _ in pcs]
    return np.array(values)[np.minimum(np.searchsorted(ends, s, side="right"), len(pcs) - 1)]


def write(file: str, drift: bool = False) -> None:
    """Sample the designed track every SPACING m into ``file`` (x, y in m, to the millimetre; with ``drift``, the
    ``beta`` column of :func:`section_beta`, deg)."""
    path = design()
    n = int(round(path.length / SPACING))
    s = path.length * np.arange(n) / n
    pts = [path._point_on(si) for si in s]
    lines = ["# driftlab sample track (not in the paper): closed, counter-clockwise, from the middle of the",
             "# start/finish straight; straights, two 90 deg corners of R 20 m, a chicane of R 40 m (left, right,",
             "# left), a 180 deg sweeper of R 40 m; curvature ramps of 10 m at every joint.",
             f"# {n} waypoints every {path.length / n:.4f} m of arc, lap {path.length:.3f} m; the last row repeats the first."]
    if drift:
        lines += ["# beta: the drift asked for (deg, in a left turn; mirrored in a right one): -20 in the 20 m corners",
                  "# and the sweeper, 0 (grip) through the chicane and on the straights.",
                  "# Generated by: python -m driftlab.paths.sample_track --drift src/driftlab/data/track_sections.csv",
                  "x,y,beta"]
    else:
        lines += ["# Generated by: python -m driftlab.paths.sample_track src/driftlab/data/track.csv", "x,y"]
    mm = lambda v: f"{round(float(v), 3) + 0.0:.3f}"  # noqa: E731 - "+ 0.0": no "-0.000"
    beta = section_beta(s)
    rows = [f"{mm(p.x)},{mm(p.y)}" + (f",{beta[i]:g}" if drift else "") for i, p in enumerate(pts)]
    lines += rows + rows[:1]
    with open(file, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--drift"]
    drift = "--drift" in sys.argv[1:]
    write(args[0] if args else f"src/driftlab/data/{'track_sections' if drift else 'track'}.csv", drift)
