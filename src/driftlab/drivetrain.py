"""Vehicle configurations: which axles steer and which are driven (not in the paper, whose car is 4WD-4WS).

``[vehicle] drivetrain`` is the truth (the plant enforces it: :class:`DrivetrainPlant`, applied by
:func:`driftlab.plants.build_plant`); ``[controller.vehicle] drivetrain`` is the controller's belief
(its lower layer restricts the command to the actuators there are, and feeds the force they can
deliver back to the MPC: :meth:`Drivetrain.restrict`, docs/drivetrains.md).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from driftlab.signals import COMMAND_NAMES, ActuatorCommand

FRONT, REAR = 0, 1
"""Axle indices of :attr:`Drivetrain.steered` and :attr:`Drivetrain.driven`."""


@dataclass(frozen=True)
class Drivetrain:
    """One configuration: per axle (front, rear), whether it has a steering actuator and a drive motor."""

    name: str
    steered: tuple[bool, bool]
    driven: tuple[bool, bool]

    @property
    def full(self) -> bool:
        """Every axle steered and driven (the paper's 4WD-4WS)."""
        return all(self.steered) and all(self.driven)

    def complete(self, axle: int) -> bool:
        """Axle ``axle`` has both actuators."""
        return self.steered[axle] and self.driven[axle]

    def enforce(self, cmd: ActuatorCommand) -> ActuatorCommand:
        """``cmd`` with zero steer on an unsteered axle and zero torque on an undriven one."""
        if self.full:
            return cmd
        return ActuatorCommand(**{n: getattr(cmd, n) if h else 0.0 for n, h in zip(COMMAND_NAMES, self.mask())})

    def restrict(self, axle: int, steering):
        """An axle's lower-layer result (an ``AxleSteering``) without the actuators this axle lacks."""
        if self.complete(axle):
            return steering
        return dataclasses.replace(steering, delta=steering.delta if self.steered[axle] else 0.0,
                                   torque=steering.torque if self.driven[axle] else 0.0)

    def mask(self) -> tuple[bool, bool, bool, bool]:
        """Whether each field of :class:`ActuatorCommand` (``signals.COMMAND_NAMES``' order: steered front, steered
        rear, driven front, driven rear) has an actuator."""
        return (*self.steered, *self.driven)

    def actuators(self) -> tuple[str, ...]:
        """The command fields (:class:`ActuatorCommand`) this configuration has an actuator for."""
        return tuple(name for name, h in zip(COMMAND_NAMES, self.mask()) if h)


def mismatch_note(truth, belief) -> str | None:
    """One line naming how the true drivetrain (``[vehicle]``'s, a ``VehicleParams``) and the controller's belief
    (``[controller.vehicle]``'s) differ, or None where they are the same: the actuators the truth ignores (it
    applies zero there, and the log holds that zero) and those the belief leaves unused."""
    if truth.drivetrain == belief.drivetrain:
        return None
    have, believed = drivetrain_of(truth).actuators(), drivetrain_of(belief).actuators()
    ignored = [n for n in believed if n not in have]
    unused = [n for n in have if n not in believed]
    parts = [f"the plant ignores the commanded {', '.join(ignored)} (applies and logs 0)"] if ignored else []
    parts += [f"the controller leaves the car's {', '.join(unused)} at 0"] if unused else []
    return (f"the true drivetrain (vehicle.drivetrain) is {truth.drivetrain}, the controller's belief "
            f"(controller.vehicle.drivetrain) {belief.drivetrain}: " + "; ".join(parts))


DRIVETRAINS = {d.name: d for d in (
    Drivetrain("4wd-4ws", (True, True), (True, True)),
    Drivetrain("4wd-fws", (True, False), (True, True)),
    Drivetrain("rwd-fws", (True, False), (False, True)),
    Drivetrain("fwd-fws", (True, False), (True, False)),
)}
"""The configurations by name (``[vehicle] drivetrain``)."""


def drivetrain_of(vehicle) -> Drivetrain:
    """The :class:`Drivetrain` a ``VehicleParams`` names."""
    return DRIVETRAINS[vehicle.drivetrain]


class DrivetrainPlant:
    """A plant that only has the actuators of ``drivetrain``: the others get zero whatever is commanded.

    Everything else is the wrapped plant's (attributes are passed through).
    """

    def __init__(self, plant, drivetrain: Drivetrain):
        self._plant = plant
        self.drivetrain = drivetrain

    def applies(self, command: ActuatorCommand) -> ActuatorCommand:
        """What this plant applies when ``command`` is sent: zero on the actuators its drivetrain lacks."""
        return self.drivetrain.enforce(command)

    def advance(self, command: ActuatorCommand, duration: float) -> None:
        self._plant.advance(self.applies(command), duration)

    def __getattr__(self, name: str):
        return getattr(self._plant, name)
