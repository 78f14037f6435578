"""What each column of a run's ``timeseries.csv`` (and of ``SimResult.columns``) is: unit, writer, meaning.

One row per controller step (``driftlab.sim.COLUMNS`` says what a row's time means). A name with
``{w}`` stands for one column per wheel: ``fl, fr, rl, rr`` (front left, front right, rear left,
rear right). Angles are radians, never wrapped; SI units throughout. The loop's own columns are
:data:`LOOP_COLUMNS`; every other column is declared by the kind that writes it (its registration's
``columns``, :class:`driftlab.registry.Column`), so a new kind documents its columns where it is
written. ``tests/test_columns.py`` runs every plant, controller and estimator kind and checks that
each column it writes is declared; docs/columns.md is generated from :func:`column_rows`
(``benchmarks/readme_tables.py``).
"""

from __future__ import annotations

from driftlab.registry import Column
from driftlab.signals import WHEEL_NAMES

WHEEL = "{w}"
"""The placeholder of a per-wheel column's suffix."""

LOOP_COLUMNS: tuple[Column, ...] = (
    Column("t", "s", "start of the row's controller step"),
    Column("x", "m", "true position of the centre of gravity, global x (ISO 8855)"),
    Column("y", "m", "true position of the centre of gravity, global y"),
    Column("psi", "rad", "true yaw angle, unwrapped"),
    Column("beta", "rad", "true sideslip at the centre of gravity, atan2(v_y, v_x)"),
    Column("omega", "rad/s", "true yaw rate"),
    Column("v", "m/s", "true speed of the centre of gravity"),
    Column("delta_f", "rad", "front steering command the plant's actuators took over the step (after any actuator delay; 0 where the true drivetrain has no such actuator, whatever was commanded; the double-track plant's lags and rate limit act on it after)"),
    Column("delta_r", "rad", "rear steering command the plant's actuators took over the step (as delta_f)"),
    Column("torque_f", "N m", "front axle drive torque command the plant's actuators took over the step, both wheels (as delta_f; the double-track plant's motor lag and per-wheel torque_max act on it after)"),
    Column("torque_r", "N m", "rear axle drive torque command the plant's actuators took over the step, both wheels (as torque_f)"),
    Column("FXf", "N", "front axle force along the body x axis at the end of the step (plant)"),
    Column("FXr", "N", "rear axle force along the body x axis at the end of the step (plant)"),
    Column("FYf", "N", "front axle force along the body y axis at the end of the step (plant)"),
    Column("FYr", "N", "rear axle force along the body y axis at the end of the step (plant)"),
    Column("util_f", "-", "front axle tire utilization |F| / (mu Fz)"),
    Column("util_r", "-", "rear axle tire utilization |F| / (mu Fz)"),
    Column("e_d_true", "m", "lateral error of the true position, > 0 left of the path (the run's metrics use it)"),
    Column("s_true", "m", "arc length of the true position's projection on the path"),
)
"""The columns :class:`driftlab.sim.ClosedLoop` writes itself, whatever the kinds."""


def _registries():
    # imported here: the kinds' modules import driftlab.registry, which this module's users import first
    from driftlab.control import CONTROLLERS
    from driftlab.estimators import ESTIMATORS
    from driftlab.plants import PLANTS

    return (CONTROLLERS, PLANTS, ESTIMATORS)


def column_rows() -> list[tuple[str, str, str, str]]:
    """(name, unit, written by, meaning) of every column: the loop's, then each registered kind's (controllers,
    plants, estimators, in registration order). A column declared alike (same unit and meaning) by several kinds
    is one row naming them all; declared differently, one row per meaning."""
    rows: dict[tuple[str, str, str], list[str]] = {(c.name, c.unit, c.meaning): ["loop"] for c in LOOP_COLUMNS}
    for reg in _registries():
        for kind in reg.kinds.values():
            for c in kind.columns:
                rows.setdefault((c.name, c.unit, c.meaning), []).append(f"{reg.part} {kind.name}")
    out = []
    for (name, unit, meaning), writers in rows.items():
        parts: dict[str, list[str]] = {}
        for w in writers:  # "controller paper", "controller sideslip-mpc" -> "controller paper, sideslip-mpc"
            part, _, kind = w.partition(" ")
            parts.setdefault(part, []).append(kind)
        writer = "; ".join(f"{part} {', '.join(k)}".strip() for part, k in parts.items())
        out.append((name, unit, writer, meaning))
    return out


def column_docs() -> dict[str, tuple[str, str, str]]:
    """``{name: (unit, written by, meaning)}``: the first row of each column of :func:`column_rows`."""
    out: dict[str, tuple[str, str, str]] = {}
    for name, unit, writer, meaning in column_rows():
        out.setdefault(name, (unit, writer, meaning))
    return out


def __getattr__(name: str):
    if name == "COLUMN_DOCS":  # computed: a kind registered later (a user's) is documented too
        return column_docs()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def describe(name: str) -> tuple[str, str, str] | None:
    """(unit, written by, meaning) of column ``name``, a per-wheel one included; None if it is not documented."""
    docs = column_docs()
    if name in docs:
        return docs[name]
    stem, _, wheel = name.rpartition("_")
    if wheel in WHEEL_NAMES:
        return docs.get(f"{stem}_{WHEEL}")
    return None
