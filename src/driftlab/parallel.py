"""One runner for many independent tasks: a process pool (spawned workers) or Dask distributed.

Used by ``sweep`` and ``reproduce``. Each task is plain, picklable data; ``fn(task)``
runs in a worker; a task that raises becomes ``on_error(task, exc)``, and so does a task
whose worker process died under it, with ``exc`` a :class:`WorkerLost` naming how: the
other tasks still run. Results come back in task order; ``on_done(i, result)``, if given, is
called in this process as each one arrives (in the order they finish: a sweep's journal). On SIGINT or SIGTERM (raised as
KeyboardInterrupt by the CLI) the workers are ended before the exception goes on.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import sys
import threading
import time
from typing import Any, Callable

from driftlab.errors import DriftlabInputError


class ProgressBar:
    """Tasks done, on stderr when it is a terminal."""

    def __init__(self, total: int, label: str, enabled: bool | None = None):
        self.total, self.done, self.label = total, 0, label
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.t0 = time.perf_counter()

    def tick(self) -> None:
        self.done += 1
        if not self.enabled:
            return
        frac = self.done / self.total
        el = time.perf_counter() - self.t0
        eta = el / frac - el if frac > 0 else 0.0
        sys.stderr.write(f"\r{self.label} [{'#' * int(25 * frac):<25}] {self.done}/{self.total}, {el:5.0f} s, eta {eta:4.0f} s")
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def map_tasks(fn: Callable[[Any], Any], tasks: list, jobs: int, on_error: Callable[[Any, BaseException], Any],
              dask: str | None = None, label: str = "tasks",
              on_done: Callable[[int, Any], None] | None = None) -> list:
    """``[fn(t) for t in tasks]`` on ``jobs`` workers (in this process when jobs == 1 and no Dask);
    ``on_done(i, result)`` is called here as each result arrives."""
    if not tasks:
        return []
    bar = ProgressBar(len(tasks), label)
    results: list = [None] * len(tasks)

    def deliver(i: int, result: Any) -> None:
        results[i] = result
        if on_done is not None:
            on_done(i, result)
        bar.tick()

    if dask:
        _map_dask(fn, tasks, jobs, on_error, dask, deliver)
    elif jobs <= 1:
        for i, t in enumerate(tasks):
            try:
                result = fn(t)
            except Exception as exc:  # noqa: BLE001 - a failed task is a result, never a lost batch
                result = on_error(t, exc)
            deliver(i, result)
    else:
        _map_pool(fn, tasks, jobs, on_error, deliver)
    return results


class WorkerLost(RuntimeError):
    """A task whose worker process died while running it (killed, out of memory, a crash in C code)."""


def _exit_reason(code: int | None) -> str:
    if code is None:
        return "its worker process died"
    if code < 0:
        try:
            return f"its worker process was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"its worker process was killed by signal {-code}"
    return f"its worker process exited with code {code}"


_STARTED = None
"""In a pool worker: shared slots, one per task, holding the pid of the worker running it (0: none)."""


PARENT_POLL_S = 0.5
"""How often a worker's watchdog looks whether its parent still lives (where PR_SET_PDEATHSIG is missing)."""


def _die_with_parent(parent: int) -> None:
    """End this worker when the process that started it dies, however it dies (SIGKILL included).

    A killed parent closes no pipe a busy worker reads, so without this a worker computes its
    task to the end (and the pool's queue feeder keeps it alive) under PID 1. On Linux the kernel
    sends SIGKILL at the parent's death (prctl PR_SET_PDEATHSIG); everywhere a daemon thread
    polls the parent pid as a fallback. The check after prctl covers a parent dead before it.
    """
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # 1: PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="driftlab-parent-watchdog", daemon=True).start()


def _init_worker(started, parent: int) -> None:
    global _STARTED
    _STARTED = started
    _die_with_parent(parent)
    # SIGINT at a terminal reaches the whole process group: the parent alone decides what to do.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _tracked(fn, i, task):
    _STARTED[i] = os.getpid()  # shared memory, written at once: it survives the worker being killed next
    try:
        return fn(task)
    finally:
        _STARTED[i] = 0


def _map_pool(fn, tasks, jobs, on_error, deliver) -> None:
    """Spawned workers, fed a few tasks ahead (a million queued futures would hold gigabytes).

    When a worker dies, only its task is lost: that task becomes ``on_error(task, WorkerLost)``,
    and the tasks the broken pool had not finished run again in a fresh pool.
    """
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")
    pending = list(range(len(tasks)))
    stalled = 0
    while pending:
        started = ctx.RawArray("q", len(tasks))
        n_workers = max(1, min(jobs, len(pending)))
        ex = ProcessPoolExecutor(max_workers=n_workers, mp_context=ctx, initializer=_init_worker,
                                 initargs=(started, os.getpid()))
        todo, inflight, workers, done, broken = iter(pending), {}, {}, set(), False
        try:
            while True:
                while not broken and len(inflight) < 4 * n_workers and (i := next(todo, None)) is not None:
                    try:
                        inflight[ex.submit(_tracked, fn, i, tasks[i])] = i
                    except BrokenProcessPool:  # it broke since the last wait: i runs in the next pool
                        broken = True
                workers.update(ex._processes or {})  # pid -> Process: their exit codes name the one that died
                if not inflight:
                    break
                finished, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for fut in finished:
                    i = inflight.pop(fut)
                    exc = fut.exception()
                    if isinstance(exc, BrokenProcessPool):
                        broken = True
                        continue
                    done.add(i)
                    deliver(i, on_error(tasks[i], exc) if exc is not None else fut.result())
        except BaseException:
            _kill_pool(ex)
            raise
        ex.shutdown(wait=True)
        pending = [i for i in pending if i not in done]
        if not broken:
            break
        lost = _lost_tasks(started, workers, set(pending))
        stalled = 0 if done or lost else stalled + 1
        if stalled >= 2:  # workers that die before they start anything would be respawned forever
            lost = {i: "its worker processes die before they start a task" for i in pending}
        for i, reason in lost.items():
            deliver(i, on_error(tasks[i], WorkerLost(reason)))
        pending = [i for i in pending if i not in lost]


def _lost_tasks(started, workers: dict, unfinished: set[int]) -> dict[int, str]:
    """{task: reason} of the unfinished tasks whose worker died by itself (not terminated by
    the broken pool, which ends its other workers with SIGTERM). When no worker can be
    blamed, every unfinished task that had started is lost: a task is never run forever.
    Empty when the worker that died was between tasks."""
    in_flight = {i: started[i] for i in unfinished if started[i]}
    codes = {i: workers[pid].exitcode if pid in workers else None for i, pid in in_flight.items()}
    blamed = {i: _exit_reason(c) for i, c in codes.items() if c != -signal.SIGTERM}
    return blamed or {i: _exit_reason(c) for i, c in codes.items()}


def _kill_pool(ex) -> None:
    """End the workers now (SIGTERM to the parent does not reach them, and a running task would
    keep them computing after the parent is gone)."""
    for p in list((ex._processes or {}).values()):
        if p.is_alive():
            p.terminate()
    ex.shutdown(wait=True, cancel_futures=True)


def import_distributed():
    """Dask distributed, or a one-line input error naming the extra to install."""
    try:
        import distributed
    except ImportError:
        raise DriftlabInputError("--dask needs Dask distributed, which is not installed: "
                                 "pip install 'driftlab[dask]' (or 'dask[distributed]')") from None
    return distributed


CONNECT_TIMEOUT = 5.0
"""Seconds a scheduler has to accept the connection and to send its handshake; Client creation gets twice that."""


def _probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Refuse a ``tcp://`` address where no Dask scheduler listens, before distributed sees it.

    A Dask scheduler speaks first: on accepting a connection it sends its handshake, one
    message framed as distributed's tcp comm frames it (a little-endian uint64 byte count,
    then that many bytes: a uint64 frame count and the frame lengths, then the frames).
    A silent server, or one answering anything else, is refused here within ``timeout``:
    distributed itself would wait for it without end, or trust a garbage length and try
    to allocate exabytes.
    """
    import socket
    import struct
    from urllib.parse import urlsplit

    where = f"--dask {address}"
    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError as exc:
        raise DriftlabInputError(f"{where}: not a scheduler address: {exc}") from None
    if not host or port is None:
        raise DriftlabInputError(f"{where}: expected tcp://host:port")

    def read(sock, n: int) -> bytes:
        buf = b""
        while len(buf) < n:
            chunk = sock.recv(n - len(buf))
            if not chunk:
                raise DriftlabInputError(f"{where}: the server closed the connection without a Dask handshake; "
                                         "is this the scheduler's address?")
            buf += chunk
        return buf

    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            sock.settimeout(timeout)
            (size,) = struct.unpack("<Q", read(sock, 8))
            if not 16 <= size <= 1 << 20:
                raise DriftlabInputError(f"{where}: the server's reply is not Dask's protocol; is this the scheduler's address?")
            body = read(sock, size)
    except socket.timeout:
        raise DriftlabInputError(f"{where}: the server sent no Dask handshake within {timeout:g} s; "
                                 "is this the scheduler's address?") from None
    except OSError as exc:
        raise DriftlabInputError(f"{where}: cannot connect to a Dask scheduler: {exc.strerror or exc}") from None
    (n_frames,) = struct.unpack_from("<Q", body)
    if not 1 <= n_frames <= 64 or 8 * (1 + n_frames) > size or \
            sum(struct.unpack_from(f"<{n_frames}Q", body, 8)) > size - 8 * (1 + n_frames):
        raise DriftlabInputError(f"{where}: the server's reply is not Dask's protocol; is this the scheduler's address?")


def _connect(distributed, address: str):
    """A Client of the scheduler at ``address``, or a one-line input error within ~3 x CONNECT_TIMEOUT."""
    if address.startswith("tcp://"):
        _probe_scheduler(address)
    box: dict = {}

    def connect() -> None:
        try:
            box["client"] = distributed.Client(address, timeout=f"{2 * CONNECT_TIMEOUT:g}s")
        except BaseException as exc:  # noqa: BLE001 - incl. MemoryError from a garbage frame length
            box["error"] = exc

    # distributed's own timeout does not cover every stage of the handshake: bound it from outside.
    th = threading.Thread(target=connect, daemon=True)
    th.start()
    th.join(2 * CONNECT_TIMEOUT + 2)
    if th.is_alive():
        raise DriftlabInputError(f"--dask {address}: no Dask scheduler answered within {2 * CONNECT_TIMEOUT + 2:g} s")
    if "error" in box:
        exc = box["error"]
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DriftlabInputError(f"--dask {address}: cannot connect to a Dask scheduler: {msg}")
    return box["client"]


@contextlib.contextmanager
def _signals_deferred():
    """SIGINT and SIGTERM held back (in this thread and the threads it starts) until the block ends."""
    held = {signal.SIGINT, signal.SIGTERM}
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


_NO_DASHBOARD = {"dashboard": False, "dashboard_address": "127.0.0.1:0"}
"""The local scheduler's HTTP server on a free loopback port, without the dashboard: ``dashboard_address=None``
alone still binds port 8787 (and warns on stderr, over several lines, when another process holds it)."""


def _map_dask(fn, tasks, jobs, on_error, address, deliver) -> None:
    """A loopback LocalCluster (``local``) or the scheduler at ``address``."""
    import logging

    import dask

    distributed = import_distributed()
    cluster = None
    try:
        if address == "local":
            # A task whose worker dies is lost at once (as in the process pool), not retried elsewhere.
            # SIGINT/SIGTERM wait until the cluster exists: interrupted half-way, it cannot be closed
            # and distributed's exit hook fails on it with a traceback.
            with dask.config.set({"distributed.scheduler.allowed-failures": 0}), _signals_deferred():
                cluster = distributed.LocalCluster(n_workers=max(1, min(jobs, len(tasks))), threads_per_worker=1,
                                                   processes=True, host="127.0.0.1", dashboard_address=None,
                                                   scheduler_kwargs=_NO_DASHBOARD, silence_logs=logging.CRITICAL)
                client = distributed.Client(cluster)
        else:
            client = _connect(distributed, address)
        try:
            # Fed a window at a time: with local workers one task each, so a dead worker takes only
            # the task it was running (Dask would otherwise place several on it at once).
            threads = sum(client.nthreads().values()) or jobs
            window = threads if cluster is not None else 2 * threads
            index: dict = {}

            def submit(i: int):
                fut = client.submit(fn, tasks[i], pure=False)
                index[fut.key] = i
                return fut

            todo = iter(range(len(tasks)))
            queue = distributed.as_completed([submit(i) for i in itertools.islice(todo, window)])
            for fut in queue:
                i = index.pop(fut.key)
                if fut.status == "finished":
                    result = fut.result()
                else:
                    try:
                        exc = fut.exception()
                    except BaseException as e:  # noqa: BLE001 - cancelled and the like
                        exc = e
                    if isinstance(exc, distributed.KilledWorker):
                        exc = WorkerLost("its Dask worker died while running it")
                    result = on_error(tasks[i], exc)
                fut.release()
                deliver(i, result)
                nxt = next(todo, None)
                if nxt is not None:
                    queue.add(submit(nxt))
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
