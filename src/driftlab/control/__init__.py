"""Controllers, by kind (the ``[controller]`` table: ``kind`` and the kind's parameters).

Each kind's factory is ``build(cfg, params, path) -> Controller``; the controller's
model of the vehicle is ``cfg.controller.vehicle`` and ``cfg.controller.tire`` (its
belief), never ``cfg.vehicle`` (the truth). A kind is one module of this package that
registers itself with :data:`CONTROLLERS` (the registry imports every module here on
first use); its step returns a :class:`~driftlab.signals.ControlOutput`.
"""

from __future__ import annotations

from driftlab.registry import Registry

CONTROLLERS = Registry("controller", "build(cfg, params, path) -> Controller", package=__name__)

from driftlab.control.base import Controller, HorizonPredictor  # noqa: E402
from driftlab.control.allocation import lower_layer  # noqa: E402 - the paper's lower layer (the gym's force actions)


def profile_sets(controller_kind: str, name: str) -> list[str]:
    """A controller kind's named profile (its registry entry's ``profiles``) as ``controller.key=value`` overrides."""
    return CONTROLLERS.profile_sets(controller_kind, name)


def build_controller(cfg, path) -> Controller:
    """The controller of ``cfg.controller`` following ``path``."""
    return CONTROLLERS[cfg.controller.kind].build(cfg, cfg.controller.params, path)


__all__ = ["CONTROLLERS", "Controller", "HorizonPredictor", "build_controller", "lower_layer", "profile_sets"]
