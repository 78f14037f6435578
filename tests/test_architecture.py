"""The generic layers know no concrete kind: checked on their source (ast), not by running them (issue 20 item 4).

The loop, sweep, process pool, results, gym env and FMUs import no controller or plant module and compare
with no registered kind's name; the registries find their kinds' modules themselves; the kernel cache key
covers every module that defines a kernel.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

import driftlab
from driftlab.control import CONTROLLERS
from driftlab.estimators import ESTIMATORS
from driftlab.paths import PATHS
from driftlab.plants import PLANTS

PKG = Path(driftlab.__file__).resolve().parent


def modules_of(*names: str) -> tuple[str, ...]:
    """Each name's module file (``sim`` -> sim.py) or, where it is a package, every module of it (relative paths)."""
    out = []
    for name in names:
        if (PKG / f"{name}.py").is_file():
            out.append(f"{name}.py")
        else:
            out += sorted(p.relative_to(PKG).as_posix() for p in (PKG / name).rglob("*.py"))
    return tuple(out)


GENERIC = modules_of("sim", "sweep", "parallel", "results", "gym", "gym_vector", "plants/batch", "fmu")
"""The generic layers (issue 20's acceptance list), as modules or packages: a module split into a package stays checked."""
NAMING_NO_KIND = (*GENERIC, *modules_of("cli/run", "cli/export_fmu", "cli/common", "experiments/reproduce"))
"""Modules that must not compare with a kind's name (the generic layers, and the places issue 20 found doing it)."""
SHARED = {"driftlab.control", "driftlab.control.base", "driftlab.control.reference", "driftlab.plants",
          "driftlab.plants.base"}
"""The registries' facades and the protocols every kind shares: what a generic layer may import of control/plants."""


def module_name(rel: str) -> str:
    return "driftlab." + rel.removesuffix(".py").replace("/", ".").removesuffix(".__init__")


def imported_modules(rel: str) -> set[str]:
    """Every module ``rel`` imports, at the top or inside a function (``from a import b``: a, and a.b if b is a
    module)."""
    tree = ast.parse((PKG / rel).read_text(encoding="utf-8"))
    here = module_name(rel).split(".")
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package of this module (a package's __init__ is its own)
                keep = len(here) - node.level + (1 if rel.endswith("__init__.py") else 0)
                base = ".".join([*here[:keep], base] if base else here[:keep])
            out.add(base)
            for a in node.names:
                try:
                    importlib.import_module(f"{base}.{a.name}")
                except ImportError:
                    continue
                out.add(f"{base}.{a.name}")
    return out


def kind_modules() -> set[str]:
    """The modules that define a registered controller or plant kind (its factory or its parameters)."""
    return {m for reg in (CONTROLLERS, PLANTS) for k in reg.kinds.values()
            for m in (k.build.__module__, k.params.__module__)}


def concrete(mod: str) -> bool:
    """A controller or plant module: one of a kind, or any module of control/ and plants/ but the shared ones."""
    if mod in SHARED:
        return False
    return mod in kind_modules() or mod.startswith(("driftlab.control.", "driftlab.plants."))


@pytest.mark.parametrize("rel", GENERIC)
def test_generic_layers_import_no_controller_or_plant_module(rel):
    bad = sorted(m for m in imported_modules(rel) if concrete(m))
    assert not bad, f"{rel} imports {bad}"


def kind_names() -> set[str]:
    return {n for reg in (CONTROLLERS, PLANTS, ESTIMATORS, PATHS) for n in reg.names()}


def compared_strings(rel: str) -> list[tuple[int, str]]:
    """(line, string) of every string literal in a comparison (==, !=, in, not in, is) of ``rel``."""
    tree = ast.parse((PKG / rel).read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for operand in (node.left, *node.comparators):
                items = operand.elts if isinstance(operand, (ast.Tuple, ast.List, ast.Set)) else [operand]
                out += [(node.lineno, e.value) for e in items if isinstance(e, ast.Constant) and isinstance(e.value, str)]
        elif isinstance(node, ast.Match):
            out += [(c.pattern.lineno, c.pattern.value.value) for c in node.cases
                    if isinstance(c.pattern, ast.MatchValue) and isinstance(c.pattern.value, ast.Constant)]
    return out


@pytest.mark.parametrize("rel", NAMING_NO_KIND)
def test_no_generic_layer_compares_with_a_kind_name(rel):
    names = kind_names()
    bad = [(line, s) for line, s in compared_strings(rel) if s in names]
    assert not bad, f"{rel} compares with kind names (line, name): {bad}"


def test_the_checks_catch_what_they_look_for(tmp_path, monkeypatch):
    """The two source checks find an import of a kind's module and a comparison with a kind's name."""
    src = tmp_path / "generic_probe.py"
    src.write_text("from driftlab.control.hierarchical import COMMAND_COLUMNS\n"
                   "def f(cfg):\n    from driftlab.plants import nominal\n"
                   "    return cfg.plant.kind == 'nominal' or cfg.controller.kind in ('x', 'sideslip-mpc')\n")
    monkeypatch.setitem(globals(), "PKG", tmp_path)
    assert {"driftlab.control.hierarchical", "driftlab.plants.nominal"} <= {m for m in imported_modules(src.name)
                                                                            if concrete(m)}
    assert {s for _, s in compared_strings(src.name)} & kind_names() == {"nominal", "sideslip-mpc"}


@pytest.mark.parametrize("package", ["control", "plants"])
def test_registries_import_their_kinds_themselves(package):
    """control/__init__.py and plants/__init__.py list no kind module: the registry imports the package's modules."""
    imported = imported_modules(f"{package}/__init__.py")
    assert not (imported & kind_modules()), imported & kind_modules()
    reg = {"control": CONTROLLERS, "plants": PLANTS}[package]
    here = {m.name for m in pkgutil.iter_modules([str(PKG / package)])}
    # every kind of driftlab's own lives in one module of the package the registry loads
    own = [k for k in reg.kinds.values() if k.build.__module__.startswith("driftlab.")]
    assert own and all(k.build.__module__.rpartition(".")[2] in here for k in own)


def test_the_kernel_cache_key_covers_every_module_that_defines_a_kernel():
    """Every driftlab module holding a compiled kernel (a numba dispatcher defined there) is in KERNEL_SOURCES."""
    import numba.core.registry

    from driftlab.kernels import DISABLED, KERNEL_SOURCES

    if DISABLED:
        pytest.skip("NUMBA_DISABLE_JIT: no dispatchers to find")
    defining = set()
    for info in pkgutil.walk_packages([str(PKG)], "driftlab."):
        if info.name.startswith(("driftlab.gym", "driftlab.fmu", "driftlab.cli", "driftlab.__main__", "driftlab.animate")):
            continue  # optional extras; they define no kernel
        mod = importlib.import_module(info.name)
        for obj in vars(mod).values():
            if isinstance(obj, numba.core.registry.CPUDispatcher) and obj.py_func.__module__ == info.name:
                defining.add(Path(inspect.getfile(obj.py_func)).resolve().relative_to(PKG).as_posix())
    assert defining and defining <= set(KERNEL_SOURCES), sorted(defining - set(KERNEL_SOURCES))
