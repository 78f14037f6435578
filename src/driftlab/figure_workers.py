"""A forked process that draws a run's figures, in parallel with the run and with itself (not in the paper;
issue 21 row 11).

Started before the simulation (by ``driftlab.cli.main`` before its own imports, for ``driftlab run``), the
worker imports matplotlib while the run computes (the import is about a third of the figures' cost) and builds
the figures' empty axes (:func:`driftlab.plots.prebuild`, where a CPU is idle: :func:`spare_cpu`) until the run
arrives, then receives the run's columns, forks once more (the copy has matplotlib already) and the two draw
half of the figures each, split by their cost, into the run's temporary folder. The
parent waits for every figure before the folder is committed, so a result is never half-drawn; a figure that
fails raises :class:`FigureWorkerError` in the parent.

The worker ends with its parent however the parent ends: the parent kills it when done or interrupted, it
exits on EOF of its pipe (the parent died, even by SIGKILL), and on Linux the kernel kills it (and its copy)
when its parent dies (PR_SET_PDEATHSIG). It ignores SIGINT (a Ctrl-C reaches the whole process group; the
parent answers it). Used only where ``os.fork`` exists, with at least two CPUs, in a process with no other
thread (a fork copies the locks another thread may hold); elsewhere the figures are drawn in-process.
"""

from __future__ import annotations

import os
import pickle
import signal
import struct
import sys
import threading

_HEADER = struct.Struct("!Q")


class FigureWorkerError(RuntimeError):
    """A figure could not be drawn (the worker's exception, in one line), or the worker died."""


def _send(fd: int, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    try:
        while view:
            view = view[os.write(fd, view):]
    except BrokenPipeError:
        raise FigureWorkerError("the figure worker died") from None


def _read_exactly(fd: int, n: int) -> bytes | None:
    chunks, left = [], n
    while left:
        chunk = os.read(fd, min(left, 1 << 20))
        if not chunk:
            return None
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def _recv(fd: int):
    """The next message; EOFError when the other end closed."""
    head = _read_exactly(fd, _HEADER.size)
    body = _read_exactly(fd, _HEADER.unpack(head)[0]) if head is not None else None
    if body is None:
        raise EOFError
    return pickle.loads(body)


def spare_cpu() -> bool:
    """Whether a CPU is idle beside the run (1-min load average below the CPUs less one, plus a half): only
    then does :func:`driftlab.plots.prebuild` pay. It costs about as much CPU before the run arrives as it saves
    after it (benchmarks/bench_figures.py: 0.65 s for 0.49 s, loaded machine); with no idle CPU it would slow the
    run it overlaps."""
    try:
        load = os.getloadavg()[0]
    except (OSError, AttributeError):
        return False
    return load < (os.cpu_count() or 1) - 0.5


def _ready(fd: int) -> bool:
    """Whether ``fd`` has something to read (the run has arrived), without waiting."""
    import select

    return bool(select.select([fd], [], [], 0)[0])


def _die_with_parent() -> None:
    """Linux: SIGKILL this process when its parent dies (best effort; elsewhere the pipe's EOF does it)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


def _draw_all(plots, names, job) -> str | None:
    """Draw ``names``; the first failure in one line, or None."""
    for name in names:
        try:
            plots.draw(name, *job)
        except Exception as exc:  # reported to the parent, which raises it
            return f"{name}: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    return None


def _halves(plots, c: dict) -> tuple[list[str], list[str]]:
    """The run's figures in the two sets whose costs (plots.draw_cost: more for a figure the prebuild did not make
    before the run arrived) are the closest: every split is tried (a run has at most eight figures: 128 splits)."""
    names = plots.figures_for(c)
    cost = {n: plots.draw_cost(n) for n in names}
    total = sum(cost.values())
    best = min(range(1 << max(len(names) - 1, 0)),  # the last figure always in the second set: each split once
               key=lambda bits: abs(total - 2 * sum(cost[n] for i, n in enumerate(names) if bits >> i & 1)))
    mine = [n for i, n in enumerate(names) if best >> i & 1]
    return mine, [n for n in names if n not in mine]


def _worker(inbox: int, outbox: int) -> None:
    """The worker's whole life; never returns."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        _die_with_parent()
        from driftlab import plots

        plots.preload()  # the point of starting early: this import overlaps the simulation,
        if spare_cpu():  # and so does a part of each figure's cost, where a CPU is idle for it
            plots.prebuild(stop=lambda: _ready(inbox))
        job = _recv(inbox)
        mine, theirs = _halves(plots, job[0])
        back_r, back_w = os.pipe()
        pid = os.fork()
        if pid == 0:  # the copy: the other half
            os.close(back_r)
            _die_with_parent()
            _send(back_w, _draw_all(plots, theirs, job))
            os._exit(0)
        os.close(back_w)
        error = _draw_all(plots, mine, job)
        try:
            error = error or _recv(back_r)
        except EOFError:
            error = error or "the figure worker's copy died"
        os.waitpid(pid, 0)
        _send(outbox, error)
    except BaseException:  # noqa: BLE001  (EOF: the parent is gone; any other end is the parent's to report)
        pass
    finally:
        os._exit(0)


def usable() -> bool:
    """Whether figures can be drawn in a forked worker here (see the module doc)."""
    return hasattr(os, "fork") and (os.cpu_count() or 1) >= 2 and threading.active_count() == 1


class FigureWorkers:
    """The figure worker, started at once where :func:`usable` (and ``enabled``).

    ``started``: whether it runs; :meth:`submit` hands it a run, :meth:`wait` waits for its figures;
    :meth:`close` ends it (also as a context manager).
    """

    def __init__(self, enabled: bool = True) -> None:
        self._child: tuple[int, int, int] | None = None  # (pid, to it, from it)
        self.submitted = False
        if enabled and usable():
            to_r, to_w = os.pipe()
            from_r, from_w = os.pipe()
            pid = os.fork()
            if pid == 0:
                os.close(to_w)
                os.close(from_r)
                _worker(to_r, from_w)
            os.close(to_r)
            os.close(from_w)
            self._child = (pid, to_w, from_r)

    @property
    def started(self) -> bool:
        return self._child is not None

    def submit(self, c: dict, geometry: dict, out, title: str, metrics: dict | None = None, refs=None) -> None:
        """Hand the worker a run to draw into folder ``out``; returns at once (:meth:`wait` for the figures).
        ``refs``: the figures' references (:class:`driftlab.plots.FigureRefs`: plain numbers, whose unpickling
        imports nothing in the worker)."""
        if self._child is None:
            raise FigureWorkerError("the figure worker is not running")
        _send(self._child[1], (c, geometry, str(out), title, metrics, refs))
        self.submitted = True

    def wait(self) -> None:
        """Wait until every figure handed over by :meth:`submit` is drawn, then end the worker."""
        if self._child is None:
            raise FigureWorkerError("the figure worker is not running")
        try:
            error = _recv(self._child[2])
        except EOFError:
            error = "the figure worker died"
        finally:
            self.close()
        if error:
            raise FigureWorkerError(f"drawing the figures failed: {error}")

    def close(self) -> None:
        """End the worker now (done or not) and reap it."""
        if self._child is None:
            return
        pid, to_w, from_r = self._child
        self._child = None
        for fd in (to_w, from_r):
            os.close(fd)
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except (ProcessLookupError, ChildProcessError):
            pass

    def __enter__(self) -> "FigureWorkers":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
