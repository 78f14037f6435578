"""docs/api.md is executed: its Python blocks run in order, in one namespace, in a temporary folder."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)


def test_the_page_has_the_examples_the_api_promises():
    text = "\n".join(blocks())
    for needle in ("simulate(", "controller.vehicle.mu", "CurvaturePath", "PATHS.register", "class SteerLimited",
                   "class OpenLoop", "ClosedLoop(", "loop.step()", "Sweep.grid(", "Sweep.draws(", "run_sweep("):
        assert needle in text, needle


def test_every_block_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    from driftlab import PATHS

    ns: dict = {"__name__": "__main__"}  # dataclasses look their module up in sys.modules
    try:
        for i, code in enumerate(blocks()):
            try:
                exec(compile(code, f"{DOC.name}[block {i}]", "exec"), ns)
            except Exception as exc:  # noqa: BLE001 - say which block failed
                pytest.fail(f"docs/api.md block {i} raised {type(exc).__name__}: {exc}")
    finally:
        PATHS.unregister("clothoid-entry")  # the page registers a kind: leave the registry as found
    assert (tmp_path / "runs" / "mismatch" / "config.toml").is_file()
