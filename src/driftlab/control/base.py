"""What every controller offers the closed loop (:class:`driftlab.sim.ClosedLoop`).

A controller is built once per run (by its registered factory, with the path it
follows) and then called once per sample time ``T``. It sees a
:class:`~driftlab.signals.Measurement` (possibly noisy) and returns one typed
:class:`~driftlab.signals.ControlOutput`: the :class:`~driftlab.signals.ActuatorCommand`
to hold over the next step, the body forces it asked for (None if it asks for none),
and a flat dict of per-step diagnostics that the loop logs as columns, the way it
logs a plant's ``extra_columns``. Nothing outside a controller reads its attributes.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from driftlab.registry import Column
from driftlab.signals import ControlOutput, Measurement

FORCE_COMMAND_COLUMNS = (
    Column("FXf_cmd", "N", "commanded front body-frame force along x (the MPC's output)"),
    Column("FXr_cmd", "N", "commanded rear body-frame force along x"),
    Column("FYf_cmd", "N", "commanded front body-frame force along y"),
    Column("FYr_cmd", "N", "commanded rear body-frame force along y"),
)
"""The columns of a controller that logs the body forces it asks for (:attr:`ControlOutput.forces`)."""


@runtime_checkable
class Controller(Protocol):
    """The interface of a controller."""

    T: float
    """Sample time, s: the loop calls :meth:`step` every T seconds."""

    def reset(self) -> None:
        """Forget everything of a previous run."""

    def step(self, measurement: Measurement) -> ControlOutput:
        """One sample: the command to hold for T seconds, the body forces asked for, and diagnostics (same keys
        every step)."""

    def summary(self) -> dict:
        """Counters of the run so far, for metrics.json. ``failed_steps`` (int), if present, is the
        number of steps on which no fresh command could be computed (the loop's ``qp_failed`` status)."""


class HorizonPredictor(Protocol):
    """Optional: a controller that predicts over a horizon says so here (kept in predictions.json)."""

    def horizon_prediction(self) -> tuple[tuple[str, ...], np.ndarray] | None:
        """(output names, predicted outputs of shape (N, len(names))) of the last step, or None."""
