"""Plants (simulated vehicles), by kind (the ``[plant]`` table: ``kind`` and the kind's parameters).

Each kind's factory is ``build(cfg, params) -> Plant``; a plant is the truth, so it is
built from ``cfg.vehicle`` and ``cfg.tire``, never from the controller's belief.
"""

from __future__ import annotations

from driftlab.registry import Registry

PLANTS = Registry("plant", "build(cfg, params) -> Plant", package=__name__)
"""A kind is one module of this package that registers itself (the registry imports every module here on first use)."""

from driftlab.plants.base import Plant  # noqa: E402


def build_plant(cfg, path=None) -> Plant:
    """The plant of ``cfg.plant``, for the true vehicle of ``cfg``, with only the actuators of its drivetrain, on
    the road of ``cfg.road`` (not in the paper; ``path``: the path that road lies along, built from ``cfg.path``
    where None and needed)."""
    from driftlab.drivetrain import DrivetrainPlant, drivetrain_of
    from driftlab.road import RoadPlant, build_road

    plant = PLANTS[cfg.plant.kind].build(cfg, cfg.plant.params)
    road = build_road(cfg, path)
    if road is not None:
        plant = RoadPlant(plant, road)
    drivetrain = drivetrain_of(cfg.vehicle)
    return plant if drivetrain.full else DrivetrainPlant(plant, drivetrain)


from driftlab.plants.batch import BatchPlant, drivetrain_mask  # noqa: E402 - N cars of any kind with a batch kernel

__all__ = ["PLANTS", "BatchPlant", "Plant", "build_plant", "drivetrain_mask"]
