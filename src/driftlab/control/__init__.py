"""Controllers, by kind (the ``[controller]`` table: ``kind`` and the kind's parameters).

Each kind's factory is ``build(cfg, params, path) -> Controller``; the controller's
model of the vehicle is ``cfg.controller.vehicle`` and ``cfg.controller.tire`` (its
belief), never ``cfg.vehicle`` (the truth).
"""

from __future__ import annotations

from driftlab.registry import Registry

CONTROLLERS = Registry("controller", "build(cfg, params, path) -> Controller")

from driftlab.control.base import Controller, HorizonPredictor  # noqa: E402
from driftlab.control import hierarchical  # noqa: E402,F401 - registers "paper"
from driftlab.control import sideslip  # noqa: E402,F401 - registers "sideslip-mpc"
from driftlab.control import rwd_drift  # noqa: E402,F401 - registers "rwd-drift"


def profile_sets(controller_kind: str, name: str) -> list[str]:
    """A controller kind's named profile (its registry entry's ``profiles``) as ``controller.key=value`` overrides."""
    return CONTROLLERS.profile_sets(controller_kind, name)


def build_controller(cfg, path) -> Controller:
    """The controller of ``cfg.controller`` following ``path``."""
    return CONTROLLERS[cfg.controller.kind].build(cfg, cfg.controller.params, path)


from driftlab.control import policy  # noqa: E402,F401 - registers "policy" (after build_controller: it imports the loop)

__all__ = ["CONTROLLERS", "Controller", "HorizonPredictor", "build_controller", "profile_sets"]
