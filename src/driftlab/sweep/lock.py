"""One sweep at a time into one ``--out``: an OS lock on a file beside it, released however its holder ends."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from pathlib import Path
from typing import Iterator

from driftlab.errors import DriftlabInputError

LOCK_NAME = ".{}.sweep-lock"
"""The lock file of the sweep into folder NAME, beside it (with the journal)."""


def lock_path(out: str | os.PathLike) -> Path:
    dest = Path(out).resolve()
    return dest.with_name(LOCK_NAME.format(dest.name))


def _holder(fd: int) -> str:
    with contextlib.suppress(OSError, ValueError):
        pid = int(os.pread(fd, 32, 0).decode("ascii").strip() or "x")
        return f" (process {pid})"
    return ""


@contextlib.contextmanager
def out_lock(out: str | os.PathLike) -> Iterator[Path]:
    """Hold the lock of the sweep into ``out`` while the block runs; refuse with one line if another holds it.

    ``flock`` on an open file: the kernel drops it when its holder's last descriptor closes, so a sweep ended
    by SIGKILL leaves no stale lock (the file may stay; it is never trusted, only locked). The descriptor is
    not inherited by the spawned workers (``os.open`` makes it non-inheritable), so a worker that outlives
    its parent does not hold it either. The file is removed on release, while still locked; a process that
    locked the removed file meanwhile sees it is no longer the one at the path and takes the new one.
    """
    path = lock_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            who = _holder(fd)
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise DriftlabInputError(f"--out {out}: another sweep is running into it{who} (lock {path}); "
                                         "wait for it to end or give another --out") from None
            raise DriftlabInputError(f"--out {out}: its lock {path} cannot be taken: {exc.strerror or exc}") from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the file was removed by its last holder after we opened it: lock the one there now
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield path
    finally:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
        os.close(fd)
