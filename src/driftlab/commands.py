"""Sub-commands defined outside cli.py.

Each module named here defines ``register(subparsers, add_config_args, load_config_from_args)``
which adds its sub-command(s). A module not yet written is skipped.
"""

from __future__ import annotations

MODULES = (
    "driftlab.experiments.validation",  # fit-tire, validate-model
    "driftlab.experiments.reproduce",  # reproduce
    "driftlab.animate",  # animate
    "driftlab.bench",  # bench
    "driftlab.sweep",  # sweep
)
