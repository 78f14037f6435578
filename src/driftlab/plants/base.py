"""What every plant offers the closed loop.

A plant is the simulated vehicle. It is never the controller's own prediction
model: it integrates more finely than the controller step and holds the
actuator command constant over that step (zero-order hold).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol


@dataclass(frozen=True)
class Measurement:
    """The vehicle state the controller sees (ISO 8855: x forward, y left, yaw CCW positive).

    Angles are not wrapped: ``psi`` accumulates over laps.
    """

    x: float
    """Global position of the centre of gravity, m."""
    y: float
    """Global position of the centre of gravity, m."""
    psi: float
    """Yaw angle, rad (unwrapped)."""
    beta: float
    """Sideslip angle at the centre of gravity, atan2(v_y, v_x), rad."""
    omega: float
    """Yaw rate, rad/s."""
    v: float
    """Speed of the centre of gravity, m/s."""


@dataclass(frozen=True)
class ActuatorCommand:
    """What the lower layer sends to the vehicle for one controller step."""

    delta_f: float
    """Front steering angle, rad."""
    delta_r: float
    """Rear steering angle, rad."""
    torque_f: float
    """Front axle drive torque (sum of both wheels), N m."""
    torque_r: float
    """Rear axle drive torque (sum of both wheels), N m."""


@dataclass(frozen=True)
class AxleForces:
    """Axle forces in the body frame, and each axle's tire utilization |F| / (mu Fz)."""

    FXf: float
    FXr: float
    FYf: float
    FYr: float
    util_f: float
    util_r: float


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

    def axle_forces(self) -> AxleForces:
        """Body-frame axle forces at the current state and the last command."""

    def extra_columns(self) -> dict[str, float]:
        """Plant-specific values to log each controller step (e.g. per-wheel slip); may be empty."""
