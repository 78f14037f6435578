"""Registry of sub-commands defined outside cli.py (fit-tire, validate-model, reproduce, ...).

Each entry is ``register(subparsers, add_config_args, load_config_from_args)``;
modules append to :data:`REGISTRY` when imported below.
"""

from __future__ import annotations

REGISTRY: list = []
