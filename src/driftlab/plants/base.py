"""What every plant offers the closed loop.

A plant is the simulated vehicle. It is never the controller's own prediction
model: it integrates more finely than the controller step and holds the
actuator command constant over that step (zero-order hold).
"""

from __future__ import annotations

import math
from typing import Protocol

from driftlab.errors import DriftlabInputError
from driftlab.signals import ActuatorCommand, AxleForces, Measurement, check_command, non_finite_field


class Plant(Protocol):
    """The interface the closed loop (driftlab.sim) uses."""

    name: str
    """Short name, as given to ``--plant``."""

    def reset(self, start: Measurement) -> None:
        """Put the vehicle at ``start`` (wheels rolling freely at that speed)."""

    def advance(self, command: ActuatorCommand, duration: float) -> None:
        """Integrate for ``duration`` seconds with ``command`` held."""

    def measure(self) -> Measurement:
        """The current state."""

    def applies(self, command: ActuatorCommand) -> ActuatorCommand:
        """What :meth:`advance` applies when given ``command`` (optional; default: ``command`` itself). The
        closed loop logs this, not what was sent (a plant without an actuator applies zero on it)."""

    def axle_forces(self) -> AxleForces:
        """Body-frame axle forces at the current state and the last command."""

    def extra_columns(self) -> dict[str, float]:
        """Plant-specific values to log each controller step (e.g. per-wheel slip); may be empty."""


class CheckedPlant:
    """Base of the shipped plants: the one owner of the input contract of :class:`Plant`. :meth:`reset` refuses a
    non-finite start state, :meth:`advance` a duration that is not a finite number >= 0 and a command that is not
    finite or steers beyond +-pi/2 rad (:func:`driftlab.signals.check_command`: radians expected), each with one
    line (:class:`~driftlab.errors.DriftlabInputError`); a subclass implements ``_reset`` and ``_advance``."""

    def reset(self, start: Measurement) -> None:
        """Put the vehicle at ``start`` (wheels rolling freely at that speed); a non-finite field is refused."""
        bad = non_finite_field(start)
        if bad is not None:
            raise DriftlabInputError(f"plant start state {bad} = {getattr(start, bad)} is not finite")
        self._reset(start)

    def applies(self, command: ActuatorCommand) -> ActuatorCommand:
        """What :meth:`advance` applies when given ``command``: all of it (the plant has every actuator)."""
        return command

    def advance(self, command: ActuatorCommand, duration: float) -> None:
        """Integrate for ``duration`` seconds (finite, >= 0) with ``command`` held."""
        if not 0.0 <= duration < math.inf:
            raise DriftlabInputError(f"duration must be a finite number of seconds >= 0, got {duration}")
        check_command(command)
        self._advance(command, duration)

    def _reset(self, start: Measurement) -> None:
        raise NotImplementedError

    def _advance(self, command: ActuatorCommand, duration: float) -> None:
        raise NotImplementedError
