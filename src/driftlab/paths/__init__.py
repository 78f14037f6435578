"""Reference paths, by kind (the ``[path]`` table: ``kind`` and the kind's parameters).

``PATHS`` is the registry; ``PRESETS`` are the names the CLI takes for whole ``[path]``
tables (``driftlab run circle30``). Each kind's factory is ``build(params) -> ReferencePath``.
:func:`path_table` samples a path's geometry for a run folder; :func:`path_metrics` gives a
run's per-lap and per-section lateral errors. docs/paths.md describes every kind.
"""

from __future__ import annotations

from pathlib import Path

from driftlab.registry import Registry

PATHS = Registry("path", "build(params) -> ReferencePath")

from driftlab.paths.base import (CirclePath, ClothoidThenCirclePath, CurvaturePath, DriftProfile, LappedPath,  # noqa: E402
                                 MirroredPath, PathPoint, Projection, ReferencePath)
from driftlab.paths import kinds  # noqa: E402,F401 - registers the kinds
from driftlab.paths.metrics import path_metrics, sections  # noqa: E402
from driftlab.paths.table import PATH_COLUMNS, path_table  # noqa: E402

SAMPLE_TRACK = Path(__file__).resolve().parents[1] / "data" / "track.csv"
"""The sample closed track, package data (driftlab/data/track.csv; docs/paths.md): found where driftlab is installed."""
SAMPLE_TRACK_SECTIONS = SAMPLE_TRACK.with_name("track_sections.csv")
"""The sample track with a drift profile (a ``beta`` column: drift in the corners and the sweeper, grip through
the chicane; :mod:`driftlab.paths.sample_track`), package data."""
HAIRPIN_TRACK = SAMPLE_TRACK.with_name("hairpin.csv")
"""Two straights and two 6.5 m hairpins, grip everywhere, asking more speed than the road allows
(:mod:`driftlab.paths.hairpin_track`; issue 22 item 7), package data."""

PRESETS: dict[str, dict] = {
    "circle30": {"kind": "circle", "radius": 30.0},
    "spiral": {"kind": "spiral"},
    "figure8": {"kind": "figure8", "radius": 20.0},
    "track": {"kind": "waypoints", "file": str(SAMPLE_TRACK)},
    "track-sections": {"kind": "waypoints", "file": str(SAMPLE_TRACK_SECTIONS)},
    "hairpin": {"kind": "waypoints", "file": str(HAIRPIN_TRACK), "speed": "auto"},
}
"""Named ``[path]`` tables: the paper's two paths, a 20 m figure-8 and the sample track, plain and with drift
and grip sections, and the hairpin track at the speed the road allows (not in the paper)."""


def build_path(part, belief=None) -> ReferencePath:
    """The path of a config's ``[path]`` (a :class:`driftlab.config.PartConfig`); ``belief``: the controller's belief
    of the car (``cfg.controller.vehicle``), whose mu an auto speed plan of ``speed_mu = 0`` assumes and whose driven
    axles bound its drive and braking (:func:`driftlab.paths.kinds.axle_limits`; without a belief, the plan's mu must
    be given, ``speed_mu`` > 0, and it drives and brakes with the whole friction circle, as a 4WD car)."""
    path = PATHS[part.kind].build(part.params)
    if isinstance(part.params, kinds.PathParams):
        path = kinds.with_drift_sections(path, part.params)
        path = kinds.with_speed_plan(path, part.params, belief)
    return path


def unit_notes(path: ReferencePath, cfg) -> list[str]:
    """One-line warnings where the data a path was read from looks like another unit (a waypoint file's v in km/h,
    its beta in radians; :meth:`driftlab.paths.waypoints.SplinePath.unit_notes`), judged on ``cfg``'s road (its
    largest mu); empty for a path kind that reads no data."""
    notes = getattr(path, "unit_notes", None)
    return [] if notes is None else notes(max([cfg.vehicle.mu, *cfg.road.mu]), cfg.vehicle.g)


def table_for(name: str) -> dict:
    """The ``[path]`` table a name stands for: a preset (``circle30``), a path kind (``figure8``, its
    defaults) or a waypoint CSV file (its absolute path, so a run's config.toml works from anywhere)."""
    from driftlab.errors import ConfigError

    if name in PRESETS:
        return dict(PRESETS[name])
    if name in PATHS:
        return {"kind": name}
    if name.lower().endswith(".csv") or Path(name).is_file():
        from driftlab.errors import file_problem

        if (why := file_problem(name)) is not None:
            raise ConfigError(f"path {name!r}: waypoint file {why}")
        return {"kind": "waypoints", "file": str(Path(name).resolve())}
    raise ConfigError(f"unknown path preset {name!r}: give a preset ({', '.join(PRESETS)}), "
                      f"a path kind ({', '.join(PATHS.names())}) or a waypoint .csv file")


def make_path(table: str | dict) -> ReferencePath:
    """The path of a name (see :func:`table_for`) or of a whole ``[path]`` table (``{"kind": "circle",
    "radius": 20.0}``), its values checked as the config loader checks them."""
    from driftlab.config import load_config

    cfg = load_config(None, [], parts={"path": table_for(table) if isinstance(table, str) else dict(table)})
    return build_path(cfg.path, cfg.controller.vehicle)


__all__ = ["PATHS", "PRESETS", "SAMPLE_TRACK", "SAMPLE_TRACK_SECTIONS", "HAIRPIN_TRACK", "build_path", "make_path", "path_from_points", "table_for", "unit_notes", "path_table", "path_metrics", "sections",
           "PATH_COLUMNS", "ReferencePath", "DriftProfile", "LappedPath", "CurvaturePath", "CirclePath", "ClothoidThenCirclePath",
           "MirroredPath", "PathPoint", "Projection"]


def __getattr__(name: str):
    # path_from_points (a spline path from (x, y) arrays) on first use: scipy's splines load only then
    if name == "path_from_points":
        from driftlab.paths.waypoints import path_from_points

        return path_from_points
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
