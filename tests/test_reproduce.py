"""driftlab reproduce --quick on the nominal plant: files, numbers traceable to metrics.json, self-contained HTML."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from driftlab.config import load_config
from driftlab import paper as PAPER
from driftlab.experiments import reproduce as rp

pytestmark = pytest.mark.slow  # the module's fixture runs `driftlab reproduce --quick`: make check


def _tables(md: str) -> list[tuple[list[str], list[list[str]]]]:
    """Every Markdown table as (header cells, rows of cells), with escaped pipes restored."""
    out, block = [], []
    for line in md.splitlines() + [""]:
        if line.startswith("|"):
            block.append(line)
        elif block:
            cells = [[c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", ln)[1:-1]] for ln in block]
            out.append((cells[0], cells[2:]))
            block = []
    return out


def _find(tables, first_headers):
    for head, rows in tables:
        if head[: len(first_headers)] == first_headers:
            return head, rows
    raise AssertionError(f"no table with header {first_headers}")


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("rep") / "reproduce"
    rp.reproduce(load_config(), out, ["nominal"], jobs=2, quick=True, echo=lambda s: None)
    return out


def _metrics(root: Path, name: str) -> dict:
    return json.loads((root / "runs" / name / "metrics.json").read_text())


def test_files_exist(report_dir):
    assert (report_dir / "report.md").is_file()
    assert (report_dir / "report.html").is_file()
    for name in ("circle30-nominal-filtered", "circle30-nominal-none", "circle30-nominal-direct", "spiral-nominal-filtered"):
        for f in ("metrics.json", "timeseries.csv", "config.toml"):
            assert (report_dir / "runs" / name / f).is_file(), (name, f)
    # no temporary sibling left behind
    assert not [p for p in report_dir.parent.iterdir() if p.name.startswith(".")]


def test_circle_table_numbers_come_from_metrics(report_dir):
    md = (report_dir / "report.md").read_text()
    head, rows = _find(_tables(md), ["quantity", "paper", "ours, nominal"])
    m = _metrics(report_dir, "circle30-nominal-filtered")
    by_label = {r[0]: r for r in rows}
    for label, key, scale, dec, paper in rp.CIRCLE_ROWS:
        assert by_label[label][1] == paper
        assert by_label[label][2] == rp.fmt_value(m[key], scale, dec), label
    assert by_label["run status"][2] == m["status"]


def test_spiral_and_ablation_numbers_come_from_metrics(report_dir):
    tables = _tables((report_dir / "report.md").read_text())
    _, rows = _find(tables, ["quantity", "ours, nominal"])
    m = _metrics(report_dir, "spiral-nominal-filtered")
    by_label = {r[0]: r for r in rows}
    for label, key, scale, dec in rp.SPIRAL_ROWS:
        assert by_label[label][1] == rp.fmt_value(m[key], scale, dec), label
    head, rows = _find(tables, ["compensation", "paper", "steady e_d (m)"])
    assert [r[0] for r in rows] == list(rp.MODES)
    for r in rows:
        mm = _metrics(report_dir, f"circle30-nominal-{r[0]}")
        assert r[2] == rp.fmt_value(mm["steady_state_lateral_error"], 1, 3)
        assert r[3] == rp.fmt_value(mm["rms_lateral_error"], 1, 3)
        assert r[4] == rp.fmt_value(mm["steady_sideslip_deg"], 1, 2)
        assert r[head.index("status")] == mm["status"]


def test_validation_section_is_honest(report_dir):
    md = (report_dir / "report.md").read_text()
    v = json.loads((report_dir / "validation" / "validation.json").read_text())
    _, rows = _find(_tables(md), ["state", "RMSE paper", "RMSE ours, same inputs", "RMSE ours, force replay"])
    for row, key in zip(rows, ("beta_deg", "omega", "v")):
        assert row[1] == f"{PAPER.MODEL_VALIDATION[key]['rmse']:g}"
        assert row[2] == rp.fmt_value(v[key]["rmse"], 1, 3)
        assert row[3] == rp.fmt_value(v["forces_replay"][key]["rmse"], 1, 3)


def test_html_is_self_contained(report_dir):
    text = (report_dir / "report.html").read_text()
    srcs = re.findall(r"""src\s*=\s*["']?([^"'\s>]+)""", text, flags=re.I)
    assert srcs, "the report should embed figures"
    assert all(s.startswith("data:image/png;base64,") for s in srcs)
    assert not re.search(r"<link\b", text, flags=re.I)
    assert not re.search(r"""href\s*=\s*["']?https?:""", text, flags=re.I)


def test_phase_detection_on_synthetic_entry():
    import numpy as np

    T = 0.05
    t = np.arange(0, 30, T)
    d_f = np.where(t < 2, np.radians(5), np.where(t < 10, np.radians(-5 - 3 * (t - 2)), np.radians(-29)))
    d_r = np.where(t < 2, np.radians(3), np.where(t < 10, np.radians(-6 - 3 * (t - 2)), np.radians(-30)))
    tq_f = np.where(t < 3, 100.0, 100.0 - 20 * (t - 3))
    tq_r = np.where(t < 3, 100.0, 100.0 + 20 * (t - 3))
    beta = np.where(t < 10, -np.radians(3) * t, -np.radians(30))
    omega = np.full_like(t, 0.33)
    c = {"t": t, "delta_f": d_f, "delta_r": d_r, "torque_f": tq_f, "torque_r": tq_r, "beta": beta, "omega": omega}
    ph = rp.detect_phases(c, T, 1.0)
    assert ph["phase1"] == pytest.approx(0.0)
    assert 2.7 <= ph["phase2"] <= 3.3  # the 0.5 s slope window sees the ramp 0.25 s early
    assert 9.0 <= ph["phase3"] <= 10.5
