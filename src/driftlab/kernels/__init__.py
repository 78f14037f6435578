"""Compiled numeric kernels: the one place that decides how driftlab's hot functions are compiled.

Not in the paper. Every hot numeric function (the nominal plant's RK4, the inverse-tire
Newton-Raphson, the bicycle model, the MPC's condensing and QP shortcut, the double-track
plant and its tire) is written once, in plain Python on floats and numpy arrays, and
decorated with :func:`jit`. That function is the code: numba compiles it to machine code
on first use and keeps the result on disk (``cache=True``), so the cost is paid once per
machine and source version.

- ``NUMBA_DISABLE_JIT=1`` runs the very same source uncompiled. That is the *reference
  route* ``driftlab bench --reference`` times and ``tests/test_compiled.py`` compares
  trajectories with; it is not a second implementation.
- The cache lives under ``NUMBA_CACHE_DIR`` (default: ``~/.cache/driftlab``), in a folder
  named after a hash of every source file that holds kernels (:func:`kernel_sources` finds them). numba checks only the
  timestamp of the file a kernel is defined in, not of the kernels it calls; the hash makes
  an edit anywhere recompile everything. The hash is kept in a small file beside the cache, named after the
  package files' sizes and times (:func:`_source_hash`), so a process reads no source to find its cache.
- When a kernel has to be compiled (cold cache), one line goes to stderr first:
  ``driftlab: compiling kernels (cached for the next runs) ...``, then the progress, ``... 12/59, 23 s``
  (kernels compiled of those defined so far; not every run needs all), a line every PROGRESS_EVERY_S seconds.
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

_PKG = Path(__file__).resolve().parents[1]
_KERNEL_MARK = re.compile(rb"^\s*@jit(_inline|_parallel)?\b|\bnumba\.njit\(", re.M)
"""A line that compiles a kernel: ``@jit``, ``@jit_inline``, ``@jit_parallel`` (or numba itself, as in this module)."""


def kernel_sources(root: Path | None = None) -> tuple[str, ...]:
    """Files of the driftlab package (relative to it, sorted) that define kernels: their hash names the cache.

    Derived from the package's files, not kept by hand: a module with a ``@jit`` is in it from its first kernel
    on. (A kernel's callees are kernels too, so they are defined in files of this list.)"""
    root = _PKG if root is None else root
    found = []
    for p in sorted(root.rglob("*.py")):
        if _KERNEL_MARK.search(p.read_bytes()):
            found.append(p.relative_to(root).as_posix())
    return tuple(found)


DISABLED = os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")
"""True on the reference route: every kernel runs as the plain Python it is written in."""


def _cache_base() -> Path:
    return Path(os.environ.get("NUMBA_CACHE_DIR") or str(Path.home() / ".cache" / "driftlab"))


def _content_hash(sources: tuple[str, ...]) -> str:
    h = hashlib.sha1()
    for rel in sources:
        p = _PKG / rel
        h.update(rel.encode())
        h.update(p.read_bytes() if p.is_file() else b"")
    return h.hexdigest()[:12]


def _stat_signature() -> str:
    """A hash of every package file's path, size and modification time (ns): what numba itself checks of a
    kernel's own file. Unchanged, the package's sources are unchanged, so their content hash is the one kept."""
    h = hashlib.sha1()
    for p in sorted(_PKG.rglob("*.py")):
        st = p.stat()
        h.update(f"{p.relative_to(_PKG).as_posix()}:{st.st_size}:{st.st_mtime_ns};".encode())
    return h.hexdigest()[:16]


def _source_hash() -> str:
    """The hash of the kernel files' contents (:func:`kernel_sources`), which names the cache.

    Reading and searching every file costs 40-90 ms per process (measured), so the hash is kept beside the cache,
    under the package's :func:`_stat_signature`, and read from there while no file changed (an edit, a checkout
    or an install changes a file's size or time, and with it the signature)."""
    memo = _cache_base() / f"sources-{_stat_signature()}"
    try:
        kept = memo.read_text(encoding="ascii").strip()
        if re.fullmatch(r"[0-9a-f]{12}", kept):
            return kept
    except (OSError, UnicodeDecodeError):
        pass
    digest = _content_hash(kernel_sources())
    try:  # written whole or not at all (two processes may race: both write the same digest)
        memo.parent.mkdir(parents=True, exist_ok=True)
        tmp = memo.with_name(f"{memo.name}.{os.getpid()}.tmp")
        tmp.write_text(digest, encoding="ascii")
        os.replace(tmp, memo)
    except OSError:  # a read-only cache folder: the hash is computed again next time
        pass
    return digest


def __getattr__(name: str):
    if name == "KERNEL_SOURCES":  # computed when asked for (a test does): not on every import
        return kernel_sources()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def cache_dir() -> Path:
    """Where the compiled kernels of this source version are kept."""
    return _cache_base() / f"kernels-{_source_hash()}"


import numba  # noqa: E402  (after the cache folder is known)
from numba.core import event as _event  # noqa: E402

numba.config.CACHE_DIR = str(cache_dir())


KERNELS: list = []
"""Every function :func:`jit` has compiled or will (the ones of the modules imported so far)."""
NOTICE_TEXT = "driftlab: compiling kernels (cached for the next runs) ..."
PROGRESS_EVERY_S = 5.0
"""Away from a terminal, a progress line at most this often, s."""


class _CompileNotice(_event.Listener):
    """Prints one line before the first compilation in this process, then the progress; counts compile seconds."""

    def __init__(self) -> None:
        self.announced = False
        self.depth = 0
        self.t0 = 0.0
        self.seconds = 0.0
        self.compiled: list[str] = []
        self._started = 0.0
        self._shown = 0.0

    def _progress(self) -> None:
        now = time.perf_counter()
        if now - self._shown < PROGRESS_EVERY_S:
            return
        self._shown = now
        print(f"{NOTICE_TEXT} {len(set(self.compiled))}/{len(KERNELS)}, {now - self._started:.0f} s", file=sys.stderr,
              flush=True)

    def on_start(self, event) -> None:
        disp = event.data.get("dispatcher") if isinstance(event.data, dict) else None
        mod = getattr(getattr(disp, "py_func", None), "__module__", "") or ""
        if not mod.startswith("driftlab"):
            return
        if not self.announced:
            self.announced = True
            self._started = self._shown = time.perf_counter()
            print(NOTICE_TEXT, file=sys.stderr, flush=True)
        if self.depth == 0:
            self.t0 = time.perf_counter()
        self.depth += 1
        self.compiled.append(f"{mod}.{disp.py_func.__name__}")
        self._progress()

    def on_end(self, event) -> None:
        disp = event.data.get("dispatcher") if isinstance(event.data, dict) else None
        mod = getattr(getattr(disp, "py_func", None), "__module__", "") or ""
        if not mod.startswith("driftlab") or self.depth == 0:
            return
        self.depth -= 1
        if self.depth == 0:
            self.seconds += time.perf_counter() - self.t0


NOTICE = _CompileNotice()
"""``NOTICE.seconds``: wall time spent compiling driftlab kernels in this process; ``NOTICE.compiled``: which."""
_event.register("numba:compile", NOTICE)


def jit(fn):
    """Compile ``fn`` with numba in nopython mode, cached on disk (see the module doc).

    The decorated object is called like ``fn``; ``.py_func`` is ``fn`` itself (uncompiled).
    """
    KERNELS.append(fn)
    return numba.njit(cache=True)(fn)


def jit_inline(fn):
    """:func:`jit`, and inlined into the kernels that call it: for small helpers called with constant
    arguments (a field index), which numba would otherwise compile once for every constant."""
    KERNELS.append(fn)
    return numba.njit(cache=True, inline="always")(fn)


def jit_parallel(fn):
    """:func:`jit` with its ``numba.prange`` loops spread over the cores: for batches of independent cars, each
    row the same arithmetic as alone (bit for bit), whatever thread runs it."""
    return numba.njit(cache=True, parallel=True)(fn)


prange = numba.prange
"""``range`` that :func:`jit_parallel` spreads over the cores (plain ``range`` on the reference route)."""


@contextmanager
def threads(n: int | None) -> Iterator[None]:
    """Run the :func:`jit_parallel` kernels called inside with ``n`` numba threads (the caller's own count
    restored after; numba keeps it per calling thread). ``None`` leaves numba's count as it is."""
    if n is None:
        yield
        return
    before = numba.get_num_threads()
    numba.set_num_threads(n)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def check_threads(n: int | None, name: str = "num_threads") -> int | None:
    """``n`` if it is None or a whole number from 1 to numba's thread pool (NUMBA_NUM_THREADS); else one line."""
    from driftlab.errors import DriftlabInputError

    most = numba.config.NUMBA_NUM_THREADS
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= most):
        raise DriftlabInputError(f"{name} must be None or a whole number from 1 to {most} (NUMBA_NUM_THREADS), got {n!r}")
    return n
