"""The README's and docs' generated numbers are current: recomputed and compared (benchmarks/readme_tables.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from script_modules import load_script

ROOT = Path(__file__).resolve().parents[1]


def _tables():
    return load_script(Path("benchmarks/readme_tables.py"))


@pytest.mark.slow  # re-runs about 22 full-length closed loops: make check
def test_every_generated_block_is_current():
    rt = _tables()
    stale = []
    for f in rt.FILES:
        text = f.read_text(encoding="utf-8")
        names = [m.group("name") for m in rt.BLOCK.finditer(text)]
        assert names, f"{f.name} has no generated blocks"
        _, changed = rt.render(text)
        stale += [f"{f.name}: {c}" for c in changed]
    assert not stale, f"stale generated blocks (python benchmarks/readme_tables.py --write): {stale}"


def test_the_headline_blocks_are_in_the_readme_and_the_results_page():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in ("circle30", "bench-targets"):
        assert f"<!-- BEGIN generated: {name} -->" in readme, name
    results = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    for name in ("circle30", "spiral", "ablation", "validation", "speed", "robustness-mismatch", "sideslip-acceptance"):
        assert f"<!-- BEGIN generated: {name} -->" in results, name


def test_the_readme_stays_short():
    assert len((ROOT / "README.md").read_text(encoding="utf-8").splitlines()) <= 250


def test_the_acceptance_verdicts_are_computed_from_the_numbers():
    _tables()  # puts benchmarks/ on the path: its doc_blocks package
    import doc_blocks.sideslip as rt
    assert rt._acceptance_row("c", [rt._le("max", 0.499, 0.5, " m", ".3f")]) == "| c: max | ≤ 0.5 m | 0.499 m | met |"
    row = rt._acceptance_row("c", [rt._le("max", 0.501, 0.5, " m", ".3f"), rt._le("RMS", None, 0.1, " m", ".3f")])
    assert row.endswith("| 0.501 m / — | **not met**: max, RMS |")
    assert rt._acceptance_row("c", [rt._le("max", 0.6, 0.5, " m", ".3f")], extra=True).endswith("| (**not met**: max) |")


def test_gym_md_speed_is_the_generated_gym_speed_block_and_says_the_load(tmp_path, monkeypatch):
    """Trial 3 item 12: docs/gym.md's Speed table was pasted by hand. It is the gym-speed block now, current with
    benchmarks/results/gym_speed.json, and it calls a loaded machine's numbers loaded, a quiet one's quiet."""
    import json

    rt = _tables()
    text = (ROOT / "docs" / "gym.md").read_text(encoding="utf-8")
    assert ROOT / "docs" / "gym.md" in rt.FILES and "gym-speed" in rt.BLOCKS
    section = text[text.index("\n## Speed\n"):text.index("\n## Not done")]
    body = section.split("<!-- BEGIN generated: gym-speed -->")[1].split("<!-- END generated: gym-speed -->")[0]
    assert "|" not in section.replace(body, "")  # no table of the section outside the generated block
    assert rt.render(text, {"gym-speed"})[1] == []  # current
    import doc_blocks.bench as bench
    import doc_blocks.common as common

    d = json.loads((common.RESULTS / "gym_speed.json").read_text(encoding="utf-8"))
    for load, words in ((0.4, "a quiet machine"), (6.0, "loaded numbers, not a quiet machine's")):
        d["loadavg_before"][0] = d["loadavg_after"][0] = load
        (tmp_path / "gym_speed.json").write_text(json.dumps(d), encoding="utf-8")
        monkeypatch.setattr(common, "RESULTS", tmp_path)
        block = bench.block_gym_speed()
        assert words in block and f"load average (1 min) {load:.1f} before" in block
        assert block.count("\n| ") == len(d["rows"])  # one table row per measured case, after the header
