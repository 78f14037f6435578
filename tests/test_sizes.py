"""The project's size rules (docs: files <= 600 lines, functions <= 80), checked with ast over src/ and over the
scripts a user reads beside it (benchmarks/, examples/, tests/), so they stay so."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "driftlab"
TREES = (SRC, ROOT / "benchmarks", ROOT / "examples", ROOT / "tests")
MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 80
NOT_YET: set[tuple[str, str]] = set()
"""(file, function) pairs another change is splitting (issue 20 item 8); the entry goes when it lands."""
NOT_YET_FILES: set[str] = set()
"""Files another change is splitting (config.py: Params to params.py, issue 20's layout); the entry goes then."""


def sizes() -> tuple[dict[str, int], dict[tuple[str, str, int], int]]:
    """Lines per source file, and per function or method (``def`` to its last line; nested ones apart)."""
    files, functions = {}, {}
    for path in sorted(p for tree in TREES for p in tree.rglob("*.py")):
        rel = path.relative_to(SRC if path.is_relative_to(SRC) else ROOT).as_posix()
        text = path.read_text(encoding="utf-8")
        files[rel] = len(text.splitlines())
        for node in ast.walk(ast.parse(text, rel)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions[(rel, node.name, node.lineno)] = node.end_lineno - node.lineno + 1
    return files, functions


def test_no_source_file_over_600_lines():
    files, _ = sizes()
    assert len(files) > 50  # the tree was found
    over = {f: n for f, n in files.items() if n > MAX_FILE_LINES and f not in NOT_YET_FILES}
    assert not over, f"files over {MAX_FILE_LINES} lines: {over}"


def test_no_function_over_80_lines():
    _, functions = sizes()
    over = {f"{f}:{line} {name}": n for (f, name, line), n in functions.items()
            if n > MAX_FUNCTION_LINES and (f, name) not in NOT_YET}
    assert not over, f"functions over {MAX_FUNCTION_LINES} lines: {over}"


def test_the_measure_counts_a_function_to_its_last_line():
    tree = ast.parse("def f(x):\n    '''doc'''\n\n    y = x\n    return (y +\n            1)\n")
    node = tree.body[0]
    assert node.end_lineno - node.lineno + 1 == 6
