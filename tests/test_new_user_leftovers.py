"""The new user's defects left open after the last round (/work/newuser_report.md, prompts/leftovers.md): the
controller step's named fields, log line numbers, the run verdict on a car far off its path or on a lifted wheel,
excite's metrics, a small car's excite, resampled logs, beta_ref judged on short runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from driftlab.config import load_config
from driftlab.control import build_controller
from driftlab.control.hierarchical import ControlStep
from driftlab.paths import make_path
from driftlab.signals import Measurement


# ---------------------------------------------------------------- 1. the controller step by name

@pytest.mark.parametrize("kind", ["paper", "sideslip-mpc"])
def test_the_step_is_named_and_its_digest_agrees_with_the_detail_field_by_field(kind):
    """_advance gives a ControlStep (its fields by name); step()'s flat digest and step_detail() agree on each, and
    e_d of a car 1 m outside circle30 (on its tangent course) is the closed form -1 m or +1 m (sign convention:
    left of the path positive; the car outside a left turn is on its right)."""
    cfg = load_config(None, [f'controller.kind="{kind}"', "controller.check_equilibrium=false"]
                      if kind != "paper" else [])
    path = make_path("circle30")
    p = path.point(3.0)
    # 1 m to the right of the path (outside the left-hand circle)
    x, y = p.x + math.sin(p.psi_r), p.y - math.cos(p.psi_r)
    meas = Measurement(x, y, p.psi_r, 0.0, 0.3, cfg.scenario.v_ref)
    a = build_controller(cfg, path)._advance(meas)
    assert isinstance(a, ControlStep) and isinstance(a.front, tuple)
    detail = build_controller(cfg, path).step_detail(meas)
    digest = build_controller(cfg, path).step(meas)
    assert abs(detail.errors[0]) == pytest.approx(1.0, abs=1e-3)
    for name, value in zip(("e_d", "e_phi", "e_v", "e_omega"), detail.errors):
        assert digest.diagnostics[name] == pytest.approx(value, abs=1e-12)
    for key, value in (("omega_r", detail.omega_r), ("kappa_r", detail.kappa_r), ("s_path", detail.s),
                       ("v_ref", detail.v_r), ("nr_converged_f", float(detail.front.converged)),
                       ("nr_converged_r", float(detail.rear.converged))):
        assert digest.diagnostics[key] == pytest.approx(value, abs=1e-12)
    assert detail.kappa_r == pytest.approx(1 / 30.0, rel=1e-6)
    assert digest.command.delta_f == pytest.approx(detail.front.delta, abs=1e-12)
    assert digest.command == detail.command


# ---------------------------------------------------------------- 2. a row named by its line of the file

def _line_of(text: str, needle: str) -> int:
    """The 1-based line of ``text`` (the header line 1) that starts with ``needle``: found independently of the
    reader, by scanning the file's own lines."""
    return next(i for i, ln in enumerate(text.splitlines(), start=1) if ln.startswith(needle))


BLANKS_HEADER = "t,beta,omega,v,delta_f,delta_r,torque_f,torque_r"


def _blank_csv(path, rows):
    """A log with three blank lines after the header and two more after its 4th row (a logger's pauses)."""
    body = [",".join(f"{x:g}" for x in r) for r in rows]
    text = "\n".join([BLANKS_HEADER, "", "", "", *body[:4], "", "", *body[4:]]) + "\n"
    path.write_text(text)
    return text


@pytest.mark.parametrize("bad", ["time", "cell", "cells"])
def test_a_bad_row_after_blank_lines_is_named_by_its_line_of_the_file(tmp_path, bad):
    from driftlab.errors import DriftlabInputError
    from driftlab.identify import read_log

    rows = [(0.05 * k, 0.0, 0.1, 8.0, 0.02, 0.0, 10.0, 10.0) for k in range(12)]
    if bad == "time":
        rows[7] = (0.01, *rows[7][1:])  # t falls back at the 8th row
        needle = "0.01,"
    path = tmp_path / "blank.csv"
    text = _blank_csv(path, rows)
    if bad == "cell":  # a word in the 9th row's omega
        needle = "0.4,"
        text = text.replace("0.4,0,0.1,", "0.4,0,abc,")
    elif bad == "cells":  # a cell missing from the 10th row
        needle = "0.45,"
        text = text.replace("0.45,0,0.1,8,0.02,0,10,10", "0.45,0,0.1,8,0.02,0,10")
    path.write_text(text)
    line = _line_of(text, needle)
    assert line == {"time": 14, "cell": 15, "cells": 16}[bad]  # 1 header + 3 blank + 4 rows + 2 blank + the rest
    with pytest.raises(DriftlabInputError) as err:
        read_log(path)
    msg = str(err.value)
    assert f"line {line}" in msg and "lines of the file, the header line 1" in msg, msg
    assert "\n" not in msg


def test_a_dropped_row_after_blank_lines_is_named_by_its_line(tmp_path):
    from driftlab.identify import read_log

    rows = [(0.05 * k, 0.0, 0.1, 8.0, 0.02, 0.0, 10.0, 10.0) for k in range(12)]
    path = tmp_path / "nan.csv"
    text = _blank_csv(path, rows).replace("0.3,0,0.1,", "0.3,0,nan,")
    path.write_text(text)
    notes = []
    got, _ = read_log(path, notes)
    assert len(got["t"]) == 11 and "_line" not in got
    assert f"first: line {_line_of(text, '0.3,')}, column 'omega'" in notes[0], notes
