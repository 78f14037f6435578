"""Helpers of the CLI and signal tests (tests/test_hardening*.py, tests/test_new_user_fixes.py): the CLI in-process
with its output, the one-line refusal rule, children of a process, bounded waits."""

from __future__ import annotations

import contextlib
import csv
import subprocess
import sys
import time
from pathlib import Path

from driftlab.cli import main


def cli(capsys, argv):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def one_line(err: str, *needles: str) -> str:
    # a cold kernel cache adds its one documented notice line before the message
    lines = [ln for ln in err.strip().splitlines() if "compiling kernels (cached for the next runs)" not in ln]
    assert len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


@contextlib.contextmanager
def reaped(p: subprocess.Popen):
    """The block with the child ``p``; killed on the way out if it is still running (a failed assertion)."""
    try:
        yield p
    finally:
        if p.poll() is None:
            p.kill()


def spawn(*argv, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "driftlab", *map(str, argv)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def read_rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (zombies count as gone)."""
    parent_of = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            with contextlib.suppress(OSError):
                stat = (d / "stat").read_text()
                fields = stat.rsplit(")", 1)[1].split()
                if fields[0] != "Z":
                    parent_of[int(d.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parent_of.items() if p in frontier} - found
        found |= frontier
    return found


def wait_for(cond, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        got = cond()
        if got:
            return got
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def dead_pid() -> int:
    """The pid of a process that has ended (and was reaped)."""
    p = subprocess.Popen(["true"])
    p.wait()
    return p.pid
