"""Many cars of one plant kind stepped together: one compiled call advances the whole batch (not in the paper).

:class:`BatchPlant` holds, per car, the state and parameter arrays of a single plant (its
``batch_row()``) stacked into one array each, and advances them with the kind's own batch
kernel (its ``advance_batch``), which runs the single car's compiled kernel on each row: a car of
the batch follows, bit for bit, the single plant built from the same config. Each car has its own
parameters (a randomized truth: :meth:`BatchPlant.load` puts another car in a row). The actuators
a car's drivetrain lacks get zero, as :class:`driftlab.drivetrain.DrivetrainPlant` gives them.

A plant kind joins by offering ``batch_row()``, ``advance_batch(states, params, commands, active,
duration)`` and ``measure_batch(states)`` (the nominal and double-track plants do).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from driftlab.drivetrain import drivetrain_of
from driftlab.errors import DriftlabInputError
from driftlab.plants import build_plant


class BatchPlant:
    """N cars of one plant kind; row i of :attr:`states` is car i (the kind's state layout).

    ``plants``: one plant per car, all of one kind and one integration step (built by
    :func:`driftlab.plants.build_plant`); ``drivetrains``: per car, (steered front, steered rear,
    driven front, driven rear); None: every actuator.
    """

    def __init__(self, plants: Sequence, drivetrains: Sequence[Sequence[bool]] | None = None):
        if not plants:
            raise DriftlabInputError("a batch of plants needs at least one car")
        self.kernel = plants[0]
        """The plant whose ``advance_batch`` and ``measure_batch`` step every row (all rows share its kind and dt)."""
        self.name = self.kernel.name
        for p in plants:
            if p.name != self.name or getattr(p, "dt", None) != getattr(self.kernel, "dt", None):
                raise DriftlabInputError(f"a batch of plants needs one kind and one step: {self.name} and {p.name}")
        rows = [p.batch_row() for p in plants]
        self.states = np.stack([r[0] for r in rows])
        """State of every car, one row each (the plant kind's layout), float64."""
        self.params = tuple(np.stack(arrs) for arrs in zip(*(r[1] for r in rows)))
        """The kind's parameter arrays, each stacked over the cars (first axis: car)."""
        self.mask = np.ones((len(plants), 4), dtype=bool) if drivetrains is None else np.array(drivetrains, dtype=bool)
        """Per car, which of (delta_f, delta_r, torque_f, torque_r) its drivetrain has."""

    @classmethod
    def build(cls, cfgs: Sequence) -> BatchPlant:
        """The batch of one car per config (each car's truth its config's [vehicle], [tire], [plant])."""
        return cls([build_plant(c) for c in cfgs], [drivetrain_mask(c.vehicle) for c in cfgs])

    def __len__(self) -> int:
        return len(self.states)

    def load(self, i: int, plant, drivetrain: Sequence[bool] | None = None) -> None:
        """Put ``plant`` (same kind and step; its current state and parameters) in row ``i``."""
        if plant.name != self.name:
            raise DriftlabInputError(f"a batch of {self.name} plants cannot hold a {plant.name} plant")
        state, params = plant.batch_row()
        self.states[i] = state
        for arr, p in zip(self.params, params):
            arr[i] = p
        self.mask[i] = True if drivetrain is None else drivetrain

    def advance(self, commands: np.ndarray, duration: float, active: np.ndarray | None = None) -> np.ndarray:
        """Integrate every active car (all: ``active`` None) for ``duration`` s with its row of ``commands``
        (delta_f, delta_r rad, torque_f, torque_r N m) held; returns which cars' states left the reals."""
        cmd = np.where(self.mask, np.asarray(commands, dtype=np.float64), 0.0)
        act = np.ones(len(self), dtype=bool) if active is None else np.asarray(active, dtype=bool)
        return self.kernel.advance_batch(self.states, self.params, cmd, act, float(duration))

    def measure(self) -> np.ndarray:
        """(x, y, psi, beta, omega, v) of every car, one row each."""
        return self.kernel.measure_batch(self.states)


def drivetrain_mask(vehicle) -> tuple[bool, bool, bool, bool]:
    """(steered front, steered rear, driven front, driven rear) of ``vehicle``'s drivetrain."""
    return drivetrain_of(vehicle).mask()


__all__ = ["BatchPlant", "drivetrain_mask"]
