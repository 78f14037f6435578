"""Regenerate the per-run rows of every Monte Carlo summary in benchmarks/results/ (untracked, benchmarks/rows/).

    python benchmarks/regenerate_rows.py [--only robustness_paper_circle30_none] [--dry-run]

git keeps only summaries (what the README and docs tables read). Each robustness summary names
the exact command that made it (``definition.command``); this reruns that command with its
``--out`` pointed into benchmarks/rows/, so the tracked summary is not touched and the
regenerated one can be compared with it: ``benchmarks/rows/NAME.json`` (the summary) and
``benchmarks/rows/NAME.rows.json`` (every run's metrics). The full set takes hours on two cores.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS, ROWS = HERE / "results", HERE / "rows"


def summary_command(summary: Path, out: Path) -> list[str]:
    """The command that made the robustness ``summary`` (its ``definition.command``, run from the repository's
    root), its ``--out`` moved to ``out``."""
    argv = shlex.split(json.loads(summary.read_text(encoding="utf-8"))["definition"]["command"])
    if "--out" in argv:
        i = argv.index("--out")
        del argv[i:i + 2]
    return [sys.executable, *argv[1:], "--out", str(out)]


def commands(only: set[str] | None = None) -> list[list[str]]:
    """The command of each robustness summary, its --out moved into benchmarks/rows/."""
    return [summary_command(f, ROWS / f.name) for f in sorted(RESULTS.glob("robustness*.json"))
            if not only or f.stem in only]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="", help="comma-separated summary names (file stems); default all")
    ap.add_argument("--dry-run", action="store_true", help="print the commands only")
    args = ap.parse_args(argv)
    only = set(filter(None, args.only.split(","))) or None
    cmds = commands(only)
    if only and len(cmds) != len(only):
        print(f"regenerate_rows: unknown summary among {sorted(only)}", file=sys.stderr)
        return 2
    for cmd in cmds:
        print(" ".join(shlex.quote(c) for c in cmd), flush=True)
        if not args.dry_run and subprocess.run(cmd, cwd=HERE.parent).returncode != 0:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
