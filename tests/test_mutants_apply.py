"""Every mutant of benchmarks/mutation.py still applies to the current source (no test runs).

A mutant whose fragment no longer occurs exactly once is reported ``invalid`` by the tool and
silently drops out of the score; this keeps the list from going stale when code moves.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from script_modules import load_script

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "src" / "driftlab"


MUTANTS = load_script(Path("benchmarks/mutation.py"), "driftlab_benchmarks_mutation").MUTANTS


def test_ids_unique():
    ids = [m.id for m in MUTANTS]
    assert len(ids) == len(set(ids))


@pytest.mark.parametrize("m", MUTANTS, ids=[m.id for m in MUTANTS])
def test_mutant_applies(m):
    path = PACKAGE / m.file
    assert path.is_file(), f"{m.id}: no file src/driftlab/{m.file}"
    text = path.read_text()
    assert m.new != m.old, f"{m.id}: new == old"
    count = text.count(m.old)
    assert count == 1, f"{m.id}: fragment occurs {count} times in {m.file}"
    mutated = text.replace(m.old, m.new)
    assert mutated != text
    compile(mutated, str(path), "exec")
