"""What the ``driftlab`` console process leaves out of numba's one-time set-up (issue 21 row 11; not in the paper):
scipy.linalg as a whole, of which numba needs only its BLAS extension, and cffi, which no kernel calls.

Both change what the process imports, so they apply only to the console process (:func:`console_start`, called by
``driftlab.cli.console`` before :func:`driftlab.cli.main`), never to a program that imports driftlab: there
``scipy.linalg`` and cffi stay as they are. Imports nothing heavy (the console calls it before numba is loaded)."""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

CONSOLE = False
"""Whether this process is the ``driftlab`` console (set by :func:`console_start`)."""


def console_start() -> None:
    """Mark this process as the console and load numba's BLAS extension alone (:func:`blas_without_scipy_linalg`)."""
    global CONSOLE
    CONSOLE = True
    blas_without_scipy_linalg()


def blas_without_scipy_linalg() -> bool:
    """Load ``scipy.linalg.cython_blas`` alone, before numba's set-up imports it with the whole of scipy.linalg;
    returns whether it did. Not in the paper (issue 21 row 11).

    numba's first kernel load sets up its CPU target, and that probes for BLAS by importing
    ``scipy.linalg.cython_blas``: the package ``scipy.linalg`` first, 0.15-0.25 s of CPU measured (most of it
    scipy's array-API layer, whose ``from numpy import *`` imports numpy.testing and numpy.f2py), though no driftlab
    kernel calls BLAS. The extension module alone (the same file under its own name, which numba and scipy's
    Cython modules find in ``sys.modules``) costs 0.01 s; ``scipy.linalg`` imports as usual where code uses it
    (it then has no ``cython_blas`` attribute: ``import scipy.linalg.cython_blas`` still gives the module).
    Nothing is done where scipy.linalg is imported already, and any failure leaves numba's own import to happen."""
    import importlib.machinery
    import importlib.util

    name = "scipy.linalg.cython_blas"
    if "scipy.linalg" in sys.modules or name in sys.modules:
        return False
    try:
        scipy = importlib.util.find_spec("scipy")
        folder = Path(scipy.origin).parent / "linalg"
        path = next(folder / f"cython_blas{s}" for s in importlib.machinery.EXTENSION_SUFFIXES
                    if (folder / f"cython_blas{s}").is_file())
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        return True
    except Exception:  # noqa: BLE001  (an unusual scipy: numba imports it its own way)
        sys.modules.pop(name, None)
        return False


@contextmanager
def without_cffi() -> Iterator[None]:
    """numba's set-up, where it happens inside, without its cffi support: for a process that calls no cffi function
    from a kernel (``driftlab run``). Not in the paper (issue 21 row 11).

    The first kernel load sets up numba's typing, which builds a ``cffi.FFI()`` and with it cffi's C parser
    (pycparser's tables): about 0.1 s of CPU measured, for functions driftlab never compiles. Inside, ``import cffi``
    fails, so numba records cffi as missing for this process; after it, cffi imports again for any other code.
    Nothing changes where cffi or numba's cffi support was loaded already, nor outside the console process
    (:data:`CONSOLE`): a program that calls ``driftlab.cli.main`` keeps numba's cffi support."""
    if not CONSOLE or "cffi" in sys.modules or "numba.core.typing.cffi_utils" in sys.modules:
        yield
        return
    sys.modules["cffi"] = None  # type: ignore[assignment]  (None: the import fails, as for a missing package)
    try:
        yield
    finally:
        if "cffi" in sys.modules and sys.modules["cffi"] is None:
            del sys.modules["cffi"]
