"""The compiled kernels (driftlab.kernels): each checked against something independent of it, and the whole
closed loop compiled against the same source run uncompiled (NUMBA_DISABLE_JIT=1, the reference route)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import quadprog

from driftlab.kernels.condense import free_response, gradient, hessian, horizon_weights, predict
from driftlab.kernels.qp import unconstrained_if_feasible

SRC = str(Path(__file__).resolve().parents[1] / "src")
NU = 4


def rollout(A_seq, Bd, c_seq, x, u_prev, d, gamma_pow, dU, Nc):
    """x_{j+1} = A_j x_j + Bd u_j + c_j stepped one by one (u_j = u_prev + cumulative du), plus gamma^{j+1} D_{j+1}."""
    nx = len(x)
    xs, D, u, out = np.array(x, float), np.zeros(nx), np.array(u_prev, float), []
    for j in range(len(A_seq)):
        if j < Nc:
            u = u + dU[j * NU:(j + 1) * NU]
        xs = A_seq[j] @ xs + Bd @ u + c_seq[j]
        D = A_seq[j] @ D + d
        out.append(xs + gamma_pow[j] * D)
    return np.array(out)


@pytest.mark.parametrize("nx, varying, kt", [(4, False, 0), (4, True, 0), (5, True, 0), (4, False, 30), (5, True, 8),
                                             (5, True, 13)])
def test_condensing_equals_the_explicit_theta_of_stepped_rollouts(nx, varying, kt):
    """The recursion against Theta column by column; with a terminal weight z_kt' P_t z_kt on z_kt = (x_kt, B_d u_kt-1)
    at step kt (mpc.terminal_cost, docs/derivations.md eq. 18.2) added to the explicit cost the same way."""
    rng = np.random.default_rng(nx + 10 * varying)
    Np, Nc = 30, 8
    A0 = np.eye(nx) + 0.05 * rng.standard_normal((nx, nx))
    A_seq = np.eye(nx) + 0.05 * rng.standard_normal((Np, nx, nx)) if varying else np.repeat(A0[None], Np, 0)
    A_seq[:, 2, :] = 0.0  # exact zeros, as in Euler's A_d (the kernel skips them)
    A_seq[:, 2, 2] = 1.0
    Bd = 1e-3 * rng.standard_normal((nx, NU))
    c_seq = 0.01 * rng.standard_normal((Np, nx))
    x, u_prev, d = rng.standard_normal(nx), 100 * rng.standard_normal(NU), 0.01 * rng.standard_normal(nx)
    gp = 0.9 ** np.arange(1, Np + 1)
    qbar = np.tile(rng.uniform(1, 10, nx), Np)
    rbar = np.tile(rng.uniform(1e-6, 1e-5, NU), Nc)
    y0 = rollout(A_seq, Bd, c_seq, x, u_prev, d, gp, np.zeros(NU * Nc), Nc)
    Theta = np.column_stack([(rollout(A_seq, Bd, c_seq, x, u_prev, d, gp, e, Nc) - y0).ravel()
                             for e in np.eye(NU * Nc)])
    H_ref = 2 * (Theta.T * qbar) @ Theta + 2 * np.diag(rbar)
    f_ref = 2 * (Theta.T * qbar) @ y0.ravel()
    terminal = np.zeros((3, nx, nx))
    if kt:
        M = rng.standard_normal((2 * nx, 2 * nx))
        Pt = M @ M.T
        terminal[:] = Pt[:nx, :nx], Pt[:nx, nx:], Pt[nx:, nx:]
        # z_kt = z0 + G dU: x_kt from the rollouts, v_kt = B_d (u_prev + the increments up to step kt - 1)
        G = np.vstack((Theta.reshape(Np, nx, -1)[kt - 1],
                       np.hstack([Bd if j < min(kt, Nc) else 0 * Bd for j in range(Nc)])))
        z0 = np.concatenate((y0[kt - 1], Bd @ u_prev))
        H_ref = H_ref + 2 * G.T @ Pt @ G
        f_ref = f_ref + 2 * G.T @ Pt @ z0
    free = free_response(A_seq, Bd, c_seq, x, u_prev, d, gp, True)
    np.testing.assert_allclose(free, y0, rtol=1e-12, atol=1e-12)
    H = hessian(horizon_weights(A_seq, qbar, Nc, terminal, kt), Bd, rbar)
    np.testing.assert_allclose(H, H_ref, rtol=1e-9, atol=1e-12 * np.abs(H_ref).max())
    np.testing.assert_allclose(gradient(A_seq, Bd, free, qbar, Nc, terminal, kt, Bd @ u_prev), f_ref, rtol=1e-9,
                               atol=1e-12 * np.abs(f_ref).max())
    dU = rng.standard_normal(NU * Nc)
    np.testing.assert_allclose(predict(A_seq, Bd, free, dU, Nc), y0 + (Theta @ dU).reshape(Np, nx), rtol=1e-12, atol=1e-12)
    assert np.array_equal(H, H.T)


def _qp(rng, n=12, m=20, scale=1.0):
    M = rng.standard_normal((n, n))
    H = M @ M.T + n * np.eye(n)
    f = scale * rng.standard_normal(n)
    A = rng.standard_normal((m, n))
    lo = -np.concatenate((np.full(n, 1.0), np.full(m, 2.0)))
    return H, f, A, lo, -lo


def test_the_shortcut_is_the_constrained_optimum_when_it_is_feasible_and_declines_otherwise():
    """Against quadprog (KKT): taken -> equal to the constrained optimum; declined -> a bound or row is violated."""
    rng = np.random.default_rng(3)
    taken = declined = 0
    for k in range(200):
        H, f, A, lo, up = _qp(rng, scale=10.0 ** rng.uniform(-1, 2))
        z, ok = unconstrained_if_feasible(H, f, A, lo, up)
        M = np.vstack((np.eye(len(f)), A))
        z_qp = quadprog.solve_qp(H, -f, np.vstack((M, -M)).T, np.concatenate((lo, -up)), 0)[0]
        np.testing.assert_allclose(H @ z, -f, rtol=1e-10, atol=1e-10)  # z is the unconstrained minimizer
        if ok:
            taken += 1
            np.testing.assert_allclose(z, z_qp, rtol=1e-8, atol=1e-10)
        else:
            declined += 1
            Mz = M @ z
            assert np.any(Mz < lo) or np.any(Mz > up)
    assert taken > 20 and declined > 20  # both routes exercised


def test_the_shortcut_declines_a_matrix_that_is_not_positive_definite():
    H = np.diag([1.0, -1.0])
    z, ok = unconstrained_if_feasible(H, np.zeros(2), np.zeros((0, 2)), -np.ones(2), np.ones(2))
    assert not ok


def _run_in_subprocess(code: str, env_extra: dict) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), **env_extra}
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)


TRAJ = """
import json, sys
import numpy as np
from driftlab.config import load_config, with_parts
from driftlab.paths import PRESETS
from driftlab.sim import simulate
out = {}
for plant in ("nominal", "double-track"):
    r = simulate(with_parts(load_config(), path=PRESETS["circle30"], plant={"kind": plant}), progress=False,
                 prediction_times=())
    out[plant] = {"x": r["x"].tolist(), "y": r["y"].tolist(), "status": r.metrics["status"],
                  "max_abs_lateral_error": r.metrics["max_abs_lateral_error"]}
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def trajectories():
    compiled = json.loads(_run_in_subprocess(TRAJ, {}).stdout.splitlines()[-1])
    reference = json.loads(_run_in_subprocess(TRAJ, {"NUMBA_DISABLE_JIT": "1"}).stdout.splitlines()[-1])
    return compiled, reference


@pytest.mark.parametrize("plant", ["nominal", "double-track"])
@pytest.mark.slow  # circle30 in full, on the uncompiled route too: make check
def test_compiled_and_reference_routes_drive_the_same_circle30(trajectories, plant):
    """The README's circle30 on both plants: the compiled kernels and the same source uncompiled agree to 1e-6 m."""
    compiled, reference = trajectories[0][plant], trajectories[1][plant]
    assert compiled["status"] == reference["status"] == "ok"
    assert len(compiled["x"]) == len(reference["x"]) == 1600
    gap = np.hypot(np.subtract(compiled["x"], reference["x"]), np.subtract(compiled["y"], reference["y"]))
    assert gap.max() <= 1e-6
    assert f"{compiled['max_abs_lateral_error']:.3f}" == f"{reference['max_abs_lateral_error']:.3f}"


NOTICE = "from driftlab.models.bicycle import body_rates; body_rates(0.1, 0.2, 10.0, 1.0, 2.0, 3.0, 4.0, 1500.0, 2500.0, 1.2, 1.4)"


@pytest.mark.slow  # a system test of processes, clusters or the CLI end to end: make check
def test_a_cold_cache_prints_the_compile_notice_once_then_the_cache_is_used(tmp_path):
    env = {"NUMBA_CACHE_DIR": str(tmp_path)}
    first = _run_in_subprocess(NOTICE, env)
    assert "driftlab: compiling kernels (cached for the next runs) ..." in first.stderr
    assert any(tmp_path.rglob("*.nbi"))  # numba's index files: the compiled code was kept
    second = _run_in_subprocess(NOTICE, env)
    assert "compiling" not in second.stderr


def test_the_kept_source_hash_is_the_content_hash_and_follows_an_edit(tmp_path, monkeypatch):
    """The cache's name read back from its memo equals the hash of the kernel files' contents; an edit of a kernel
    file (its size or time changes) gives the new content hash, and a damaged memo is not believed."""
    import os

    from driftlab import kernels

    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "a.py").write_text("@jit\ndef f(x):\n    return x\n")
    (pkg / "b.py").write_text("def g(x):\n    return x\n")
    monkeypatch.setattr(kernels, "_PKG", pkg)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    content = kernels._content_hash(kernels.kernel_sources(pkg))
    assert kernels.kernel_sources(pkg) == ("a.py",)
    assert kernels._source_hash() == content  # computed and kept
    assert kernels._source_hash() == content  # read back
    assert len(list((tmp_path / "cache").glob("sources-*"))) == 1
    (pkg / "a.py").write_text("@jit\ndef f(x):\n    return x + 1\n")
    edited = kernels._content_hash(kernels.kernel_sources(pkg))
    assert edited != content and kernels._source_hash() == edited
    memo = next(p for p in (tmp_path / "cache").glob("sources-*") if p.read_text() == edited)
    memo.write_text("not a hash")
    assert kernels._source_hash() == edited
    (pkg / "a.py").write_text("@jit\ndef f(x):\n    return x + 2\n")  # the same size: its time tells
    os.utime(pkg / "a.py", ns=(10**18, 10**18))
    assert kernels._source_hash() == kernels._content_hash(("a.py",)) != edited
    (pkg / "b.py").write_text("@jit\ndef g(x):\n    return x\n")  # a file gains a kernel: it joins the hash
    os.utime(pkg / "b.py", ns=(1, 1))
    assert kernels._source_hash() == kernels._content_hash(("a.py", "b.py"))
