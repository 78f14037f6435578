"""bench's QP comparison: every installed solver agrees with DAQP on recorded QPs of the controller."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from driftlab import bench
from driftlab.config import load_config


@pytest.fixture(scope="module")
def qps():
    rec = bench.record_run(load_config(), 9.0)
    # the drift entry: a few QPs from the transient and the steady drift, the first (setup) left out
    return [rec["qps"][i] for i in (5, 40, 80, 120, 160)]


def test_recorded_qps_have_bounds_first(qps):
    H, f, A, bl, bu = qps[0]
    n = H.shape[0]
    assert A.shape[1] == n and len(bl) == len(bu) == n + A.shape[0]
    assert np.allclose(H, H.T)


@pytest.mark.parametrize("name", ["osqp", "quadprog", "cvxpy"])
def test_solver_agrees_with_daqp(qps, name):
    if importlib.util.find_spec(name) is None:
        pytest.skip(f"{name} not installed")
    others = tuple(s for s in ("osqp", "quadprog", "cvxpy") if s != name)
    r = bench.qp_solver_bench(qps, skip=others)
    assert r["daqp_not_optimal"] == 0
    assert r["n_compared"] == len(qps)
    assert r[name]["failed"] == 0
    assert r[name]["max_rel_error"] < 1e-4


def test_daqp_reference_is_feasible(qps):
    zs, _, flags = bench.solve_daqp(qps)
    for (H, f, A, bl, bu), z in zip(qps, zs):
        Mz = np.concatenate((z, A @ z))
        scale = np.maximum(1.0, np.abs(bu))
        assert np.all(Mz <= bu + 1e-6 * scale) and np.all(Mz >= bl - 1e-6 * scale)
