"""Load a script of benchmarks/ or examples/ (not a package) as a module, for the tests that call its functions."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_script(path: Path, name: str | None = None):
    """The module of the script at ``path`` (relative to the repository's root, or absolute), registered in
    sys.modules under ``name`` (default: its stem; a dataclass of it resolves its module by that name)."""
    path = path if path.is_absolute() else ROOT / path
    spec = importlib.util.spec_from_file_location(name or path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module
