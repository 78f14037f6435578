"""The journal of a sweep: its finished rows, kept beside ``--out`` while it runs, so that --resume continues it."""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
from typing import Any

from driftlab.errors import DriftlabInputError
from driftlab.results import json_safe

JOURNAL_NAME = ".{}.sweep-journal.jsonl"
"""The journal of the sweep into folder NAME, beside it (not a temporary name: the next command keeps it)."""
JOURNAL_FORMAT = "driftlab sweep journal"
JOURNAL_VERSION = 1
NOT_COMPARED = ("config_file", "set")
"""Definition keys a resumed sweep may give differently: how the config was given, not what it resolves to
(``base_config``, compared)."""


def journal_path(out: str | os.PathLike) -> Path:
    dest = Path(out).resolve()
    return dest.with_name(JOURNAL_NAME.format(dest.name))



def _line(obj: dict) -> bytes:
    # NaN and inf as JSON's extension (NaN, Infinity), read back as such: a row's values round-trip exactly
    return (json.dumps(json_safe(obj, nonfinite="keep")) + "\n").encode("utf-8")

def _normal(definition: dict) -> dict:
    """``definition`` as the journal holds it: through JSON, without the keys that are not compared."""
    return {k: v for k, v in json.loads(_line(definition)).items() if k not in NOT_COMPARED}


def _first_difference(old: Any, new: Any, where: str = "") -> str | None:
    """The first key whose value differs between two JSON values, as ``key: OLD in the journal, NEW now``."""
    if isinstance(old, dict) and isinstance(new, dict):
        for k in [*old, *(k for k in new if k not in old)]:
            d = _first_difference(old.get(k, "(none)"), new.get(k, "(none)"), f"{where}{k}.")
            if d:
                return d
        return None
    if old == new:
        return None

    def short(v: Any) -> str:
        text = json.dumps(v)
        return text if len(text) <= 60 else text[:57] + "..."

    return f"{where.rstrip('.')} is {short(old)} in the journal, {short(new)} now"


class Journal:
    """The finished rows of one sweep, kept beside ``--out`` while it runs: JSON lines, the first a header
    (format, version, the number of runs, the definition), then one row a line (``_timing`` included) in the
    order the runs finish.

    The file appears (header and first row, written under a temporary name and renamed) when the first run
    finishes; each further row is one ``write`` of a whole line with its newline. A line without its newline
    (the process was killed while writing it) is no row: it is ignored when the journal is read, and cut off
    before the next row is appended. Rows with status ``lost`` are not kept: a resumed sweep runs them again.
    """

    def __init__(self, path: Path, definition: dict, runs: int, done: dict[int, dict] | None = None,
                 size: int | None = None):
        self.path, self.runs = path, runs
        self.header = {"format": JOURNAL_FORMAT, "version": JOURNAL_VERSION, "runs": runs, "definition": definition}
        self.done: dict[int, dict] = dict(done or {})
        self.resumed = len(self.done)
        self._size = size  # the length of the complete lines of the journal read, None for a new one
        self._fd: int | None = None
        self.failed: str | None = None  # why the journal could not be written; the sweep goes on without it

    @classmethod
    def open(cls, out: str | os.PathLike, definition: dict, runs: int, resume: bool, overwrite: bool) -> "Journal":
        """The journal of the sweep into ``out``: the one found there with ``resume`` (its definition
        must be ``definition``'s), else a new one. A journal found without ``resume`` is refused unless
        ``overwrite`` (it is then replaced when the first run finishes)."""
        path = journal_path(out)
        if overwrite and not resume and cls.is_journal(path):  # even one this driftlab cannot read
            return cls(path, definition, runs)
        found = cls.read(path)
        if found is None:
            return cls(path, definition, runs)
        header, done, size = found
        if not resume:
            raise DriftlabInputError(f"--out {out} has an unfinished sweep ({len(done)} of {header.get('runs')} "
                                     f"runs finished, in {path}): pass --resume to continue it or --overwrite to "
                                     "start afresh")
        diff = _first_difference(_normal(header.get("definition", {})), _normal(definition))
        if diff is None and header.get("runs") != runs:
            diff = f"runs is {header.get('runs')} in the journal, {runs} now"
        if diff:
            raise DriftlabInputError(f"--resume: the unfinished sweep in {path} is another sweep: {diff}; give "
                                     "its options again, or drop --resume and pass --overwrite to start afresh")
        if any(not 0 <= i < runs for i in done):
            raise DriftlabInputError(f"--resume: {path} holds run {max(done)}, but the sweep has {runs} runs")
        return cls(path, definition, runs, done, size)

    @staticmethod
    def is_journal(path: Path) -> bool:
        """Whether ``path`` is a file that starts with a journal's header (a file of any other kind is never replaced)."""
        try:
            with open(path, "rb") as fh:
                return json.loads(fh.readline()).get("format") == JOURNAL_FORMAT
        except (OSError, ValueError, AttributeError):
            return False

    @staticmethod
    def read(path: Path) -> tuple[dict, dict[int, dict], int] | None:
        """(header, {run: row}, length of its complete lines) of the journal at ``path``; None if there is none."""
        try:
            data = path.read_bytes()
        except (FileNotFoundError, NotADirectoryError):
            return None
        except OSError as exc:
            raise DriftlabInputError(f"sweep journal {path} cannot be read: {exc.strerror or exc}") from None
        *lines, _truncated = data.split(b"\n")  # the part after the last newline: a write cut short, ignored
        try:
            header = json.loads(lines[0]) if lines else None
        except ValueError:
            header = None
        if not isinstance(header, dict) or header.get("format") != JOURNAL_FORMAT:
            raise DriftlabInputError(f"{path} is not a driftlab sweep journal; move it away to run this sweep")
        if header.get("version") != JOURNAL_VERSION:
            raise DriftlabInputError(f"{path} is a sweep journal of version {header.get('version')}, this driftlab "
                                     f"reads version {JOURNAL_VERSION}; pass --overwrite to start afresh")
        done: dict[int, dict] = {}
        for n, line in enumerate(lines[1:], start=2):
            try:
                row = json.loads(line)
            except ValueError:
                row = None
            if not isinstance(row, dict) or not isinstance(row.get("run"), int) or "status" not in row:
                raise DriftlabInputError(f"sweep journal {path}: line {n} is not a row; pass --overwrite to "
                                         "start afresh")
            done[row["run"]] = row
        return header, done, sum(len(line) + 1 for line in lines)

    def add(self, row: dict) -> None:
        """Keep one finished row (not a lost one). A journal that cannot be written (a full disk) is given up with
        one warning: the sweep goes on, and only its resumability is lost."""
        if row.get("status") == "lost" or self.failed is not None:
            return
        try:
            self._append(row)
        except OSError as exc:
            from driftlab.results import warn

            self.failed = str(exc)
            self.close()
            warn(f"sweep journal {self.path} cannot be written ({exc}); the sweep goes on, but an interruption "
                 "from here on cannot be resumed")

    def _append(self, row: dict) -> None:
        line = _line(row)
        if self._fd is None:
            if self._size is None:
                from driftlab.results import atomic_file

                self.path.parent.mkdir(parents=True, exist_ok=True)
                with atomic_file(self.path) as tmp:
                    tmp.write_bytes(_line(self.header) + line)
                line = b""
            else:
                os.truncate(self.path, self._size)  # a last line cut short
            self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        view = memoryview(line)
        while view:  # a write to a file is whole but for a full disk: then the rest, or the error
            view = view[os.write(self._fd, view):]
        self.done[row["run"]] = row

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def remove(self) -> None:
        """The sweep is written: the journal goes."""
        self.close()
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()


