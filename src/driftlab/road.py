"""Roads whose adhesion varies along the path (``[road] mu``, ``mu_from``). Not in the paper.

The paper's road has one mu everywhere (``vehicle.mu``, still the default). ``[road] mu`` gives one mu per
section, each held from its start ``mu_from`` (m of arc length, per lap on a closed path), the same
:class:`driftlab.paths.base.ArcSchedule` as ``[path] beta``/``beta_from``. The plant's truth is the mu at the
car's position: :class:`Road` projects the true centre of gravity onto the path (as the loop does for
``s_true``, from the same hint, so it finds the same arc length) and reads the schedule there;
:class:`RoadPlant` sets that mu on the wrapped plant at the start of every :meth:`advance`, held over it
(docs/identification.md: one controller step, 0.5 m at 10 m/s, is the resolution of a patch's edge).
"""

from __future__ import annotations

from driftlab.config import RoadParams
from driftlab.errors import ConfigError
from driftlab.paths.base import ArcSchedule, ReferencePath
from driftlab.registry import Column
from driftlab.signals import ActuatorCommand, Measurement

MU_COLUMN = "mu_road"
"""The column of the true road mu applied over each step (written where [road] mu is given)."""
ROAD_COLUMN = Column(MU_COLUMN, "-", "true road mu applied over the step, the section's at the car's position at its "
                     "start (where [road] mu is given; not in the paper)")
"""Declared by each plant kind that can be put on a road (its ``set_road_mu``)."""


def road_schedule(road: RoadParams, path: ReferencePath) -> ArcSchedule:
    """``[road] mu``/``mu_from`` along ``path`` as a per-section schedule; ConfigError naming what is not physical."""
    period = path.length if path.closed else None
    try:
        return ArcSchedule(road.mu_from, road.mu, steps=True, period=period, what="road.mu_from")
    except ValueError as e:
        raise ConfigError(f"{e} (path {path.name})") from None


class Road:
    """The road's mu at a position: the schedule at the arc length of the position's projection on ``path``."""

    def __init__(self, path: ReferencePath, schedule: ArcSchedule):
        self.path, self.schedule = path, schedule
        self.reset()

    def reset(self) -> None:
        """Back to the start of the path (the projection's hint at s = 0)."""
        self.s = 0.0

    def mu_at(self, x: float, y: float) -> float:
        """mu at the global position (x, y), m; moves the projection's hint along, as a driven car does."""
        self.s = self.path.project(x, y, self.s).s
        return self.schedule.at(self.s)


def build_road(cfg, path: ReferencePath | None = None) -> Road | None:
    """The :class:`Road` of ``cfg.road`` along ``path`` (built from ``cfg.path`` when None); None where the road
    has one mu (``vehicle.mu``)."""
    if not cfg.road.varies:
        return None
    if path is None:
        from driftlab.paths import build_path

        path = build_path(cfg.path, cfg.controller.vehicle)
    return Road(path, road_schedule(cfg.road, path))


class RoadPlant:
    """A plant on a :class:`Road`: before each :meth:`advance` the wrapped plant's road mu is set to the mu at the
    car's position (its ``set_road_mu(mu)``). Everything else is the wrapped plant's (attributes passed through)."""

    def __init__(self, plant, road: Road):
        if not callable(getattr(plant, "set_road_mu", None)):
            raise ConfigError(f"plant kind {getattr(plant, 'name', type(plant).__name__)!r} has no road mu to vary: "
                              "[road] mu needs a plant with set_road_mu (nominal, double-track)")
        self._plant = plant
        self.road = road
        self.mu = road.schedule.at(0.0)

    def reset(self, start: Measurement) -> None:
        self._plant.reset(start)
        self.road.reset()
        self._set(start.x, start.y)

    def advance(self, command: ActuatorCommand, duration: float) -> None:
        m = self._plant.measure()
        self._set(m.x, m.y)
        self._plant.advance(command, duration)

    def _set(self, x: float, y: float) -> None:
        self.mu = self.road.mu_at(x, y)
        self._plant.set_road_mu(self.mu)

    def extra_columns(self) -> dict[str, float]:
        return {**self._plant.extra_columns(), MU_COLUMN: self.mu}

    def __getattr__(self, name: str):
        return getattr(self._plant, name)
