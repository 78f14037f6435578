"""``driftlab bench``: timing of the controller and of QP solvers on the controller's own QPs.

What is measured (all on a closed-loop circle30 run on the nominal plant, default config):

controller_step_us
    The whole controller step as the closed loop times it (median, p99), and its stages as the
    controller times them itself when built with ``profile=True``: ``tracking`` (projection on
    the path, eq. 4 and 9, disturbance estimate), ``linearize_condense`` (``LTVMPC.solve``
    minus DAQP: the compiled condensing and the QP's unconstrained-then-check shortcut, one kernel),
    ``qp`` (DAQP update + solve, on the steps where the shortcut declined; 0 elsewhere),
    ``newton_raphson`` (both axles' Algorithm 1).
    The stage clocks add about 0.5 us to the whole step.
qp_solvers
    The QPs ``LTVMPC.qp_data()`` returned at each step of that run (H changes with beta),
    solved in sequence by: ``daqp`` (one ``daqp.Model``, update + solve, warm), ``osqp``
    (set up once; ``update(q, l, u, Px)`` each step; warm started; eps 1e-8, no polishing),
    ``quadprog`` (``solve_qp``, cold), ``cvxpy`` (written as a typical user writes the MPC:
    a DPP problem with Parameters for a Cholesky factor of H, f and the bounds, built once,
    ``problem.solve()`` each step with its default QP solver; the factorization is timed too).
    ``max_rel_error`` = max over the QPs of ||z - z_daqp||_inf / max(||z_daqp||_inf, 1 N).
    QPs on which DAQP did not return optimal (flag 1) are left out and counted.
scaling
    Median controller step of circle30 runs for Nc in 4, 8, 16, 32 and Np in 30, 60.
realtime_factor
    Simulated seconds per wall-clock second of a whole circle30 run (controller + plant +
    logging), for every registered plant.
routes
    The compiled route against the reference route in the same ``driftlab bench`` call (with
    ``--reference``): the controller step (median, p99, first step left out) of every registered
    controller on circle30 and on the spiral, and the closed-loop real-time factor of every
    plant on circle30, each measured once compiled and once with ``NUMBA_DISABLE_JIT=1`` in a
    subprocess. The reference route is the same source run by the interpreter
    (:mod:`driftlab.kernels`), not a second implementation; it is slower than the numpy code
    it replaced, which ``benchmarks/bench_compiled.py --baseline`` times from a checkout.
vector_env
    Env steps per second of the vector env with 256 envs on each plant, the single env beside it, and the
    memory per env (:mod:`driftlab.bench_vec`; needs the ``[gym]`` extra, else skipped).
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import time
from pathlib import Path

import numpy as np


NC_LIST = (4, 8, 16, 32)
NP_LIST = (30, 60)

FULL = {"record_s": 80.0, "qp_max": None, "cvxpy_max": 400, "scaling_s": 40.0, "rt_s": 80.0, "route_s": None}
QUICK = {"record_s": 10.0, "qp_max": 100, "cvxpy_max": 10, "scaling_s": 4.0, "rt_s": 8.0, "route_s": 8.0}
"""Seconds simulated by each part; ``route_s`` None: each path's own duration (circle30 80 s, spiral 60 s)."""
ROUTE_PATHS = ("circle30", "spiral")
"""Paths of the compiled-against-reference comparison: the horizon cache hits every step on circle30, misses on the spiral."""


# --------------------------------------------------------------------------- machine

def machine_info() -> dict:
    import importlib.metadata as md

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass

    def ver(name):
        try:
            return md.version(name)
        except md.PackageNotFoundError:
            return None

    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
            "numpy": np.__version__, "numba": ver("numba"), "daqp": ver("daqp"), "osqp": ver("osqp"),
            "quadprog": ver("quadprog"), "cvxpy": ver("cvxpy"), "loadavg_1_5_15": load}


def _stats(us: np.ndarray) -> dict:
    us = np.asarray(us, dtype=float)
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)), "n": int(len(us))}


# --------------------------------------------------------------------------- recording

STAGES = ("tracking", "linearize_condense", "qp", "newton_raphson")


def record_run(cfg, duration: float) -> dict:
    """One closed loop of ``cfg`` (its path and plant) through :class:`driftlab.sim.ClosedLoop`, with the
    paper's controller built to time its own stages; keeps each whole-step time, each stage time and each QP."""
    from driftlab.sim import build_loop

    loop = build_loop(cfg)
    ctrl = loop.controller
    ctrl.profile = True  # the controller times its own stages
    step_us, qps = [], []
    stages: dict[str, list[float]] = {k: [] for k in STAGES}
    for _ in range(int(round(duration / cfg.mpc.T))):
        row = loop.step()
        if row is None:
            break
        step_us.append(loop.last_step_us)
        for k in STAGES:
            stages[k].append(row[f"time_{k}_us"])
        H, f, A, bl, bu = ctrl.qp_data()
        qps.append((H.copy(), f.copy(), A, bl.copy(), bu.copy()))
    return {"step_us": np.array(step_us), "stages_us": {k: np.array(v) for k, v in stages.items()}, "qps": qps,
            "status": loop.status}


def breakdown(rec: dict) -> dict:
    """Median and p99 of each stage of the controller step (the first step, which sets DAQP up, left out)."""
    out = {k: _stats(v[1:]) for k, v in rec["stages_us"].items()}
    out["total"] = _stats(sum(rec["stages_us"].values())[1:])
    return out


# --------------------------------------------------------------------------- QP solvers

def solve_daqp(qps: list) -> tuple[list, list, list]:
    """(solutions, times in us, flags) with one warm daqp.Model, update + solve per QP."""
    import daqp

    model = None
    zs, us, flags = [], [], []
    for H, f, A, bl, bu in qps:
        if model is None:
            model = daqp.Model()
            model.setup(H, f, A, bu, bl)
            t0 = time.perf_counter()
        else:
            t0 = time.perf_counter()
            model.update(H=H, f=f, bupper=bu, blower=bl)
        z, _, flag, _ = model.solve()
        us.append((time.perf_counter() - t0) * 1e6)
        zs.append(np.array(z))
        flags.append(int(flag))
    return zs, us, flags


def _stack(A: np.ndarray) -> np.ndarray:
    """Constraint matrix with the simple bounds as identity rows first, as qp_data() orders the bounds."""
    n = A.shape[1]
    return np.vstack((np.eye(n), A))


def solve_osqp(qps: list) -> tuple[list, list]:
    import osqp
    import scipy.sparse as sp

    H0, f0, A, bl0, bu0 = qps[0]
    n = H0.shape[0]
    M = sp.csc_matrix(_stack(A))
    # Full upper-triangular pattern (H is dense but may hold exact zeros that change with beta),
    # and the (row, col) of each stored entry in CSC order, for Px.
    pattern = sp.triu(sp.csc_matrix(np.ones((n, n))), format="csc")
    pattern.sort_indices()
    order_c = np.repeat(np.arange(n), np.diff(pattern.indptr))
    order_r = pattern.indices.copy()
    P0 = sp.csc_matrix((H0[order_r, order_c], pattern.indices, pattern.indptr), shape=(n, n))
    solver = osqp.OSQP()
    solver.setup(P0, f0, M, bl0, bu0, verbose=False, warm_starting=True, polishing=False,
                 eps_abs=1e-8, eps_rel=1e-8, max_iter=20000)
    zs, us = [], []
    for i, (H, f, _, bl, bu) in enumerate(qps):
        t0 = time.perf_counter()
        if i:
            solver.update(q=f, l=bl, u=bu, Px=H[order_r, order_c])
        try:
            res = solver.solve(raise_error=False)
        except TypeError:  # osqp < 1.0
            res = solver.solve()
        us.append((time.perf_counter() - t0) * 1e6)
        zs.append(np.array(res.x) if res.x is not None else np.full(n, np.nan))
    return zs, us


def solve_quadprog(qps: list) -> tuple[list, list]:
    import quadprog

    zs, us = [], []
    for H, f, A, bl, bu in qps:
        t0 = time.perf_counter()
        M = _stack(A)
        C = np.vstack((M, -M)).T
        b = np.concatenate((bl, -bu))
        try:
            z = quadprog.solve_qp(H, -f, C, b, 0)[0]
        except ValueError:
            z = np.full(H.shape[0], np.nan)
        us.append((time.perf_counter() - t0) * 1e6)
        zs.append(np.array(z))
    return zs, us


def solve_cvxpy(qps: list) -> tuple[list, list, str]:
    """A typical user's Parameter-based CVXPY MPC: build once, problem.solve() every step."""
    import cvxpy as cp

    H0, _, A, bl0, _ = qps[0]
    n, m = H0.shape[0], A.shape[0]
    z = cp.Variable(n)
    Lt = cp.Parameter((n, n))
    fp = cp.Parameter(n)
    lb, ub = cp.Parameter(n), cp.Parameter(n)
    cl, cu = cp.Parameter(m), cp.Parameter(m)
    prob = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(Lt @ z) + fp @ z),
                      [z >= lb, z <= ub, A @ z >= cl, A @ z <= cu])
    zs, us = [], []
    name = ""
    for H, f, _, bl, bu in qps:
        t0 = time.perf_counter()
        Lt.value = np.linalg.cholesky(H).T
        fp.value = f
        lb.value, ub.value = bl[:n], bu[:n]
        cl.value, cu.value = bl[n:], bu[n:]
        try:
            prob.solve()
            zz = np.array(z.value) if z.value is not None else np.full(n, np.nan)
        except cp.error.SolverError:
            zz = np.full(n, np.nan)
        us.append((time.perf_counter() - t0) * 1e6)
        zs.append(zz)
        name = name or (prob.solver_stats.solver_name if prob.solver_stats else "")
    return zs, us, name


def rel_errors(zs: list, ref: list) -> np.ndarray:
    return np.array([np.max(np.abs(z - r)) / max(np.max(np.abs(r)), 1.0) for z, r in zip(zs, ref)])


def qp_solver_bench(qps: list, cvxpy_max: int | None = None, skip: tuple[str, ...] = ()) -> dict:
    """Every installed solver on the same recorded QPs; solutions compared with DAQP's."""
    ref, d_us, flags = solve_daqp(qps)
    good = [i for i, fl in enumerate(flags) if fl == 1]
    out: dict = {"n_qps": len(qps), "n_compared": len(good), "daqp_not_optimal": len(qps) - len(good),
                 "n_vars": int(qps[0][0].shape[0]), "n_constraint_rows": int(qps[0][2].shape[0])}
    sub = [qps[i] for i in good]
    ref_g = [ref[i] for i in good]
    out["daqp"] = {**_stats(np.array(d_us)[good][1:] if len(good) > 1 else d_us), "max_rel_error": 0.0,
                   "note": "warm: one daqp.Model, update + solve; the first (setup) QP not counted"}
    runners = {
        "osqp": (solve_osqp, "setup once, update q/l/u/Px, warm start, eps_abs = eps_rel = 1e-8, no polish"),
        "quadprog": (solve_quadprog, "solve_qp cold each step (bounds stacked as inequalities)"),
        "cvxpy": (solve_cvxpy, "DPP Parameters (Cholesky of H, f, bounds), problem.solve() per step"),
    }
    for name, (fn, note) in runners.items():
        if name in skip:
            out[name] = {"skipped": "not requested"}
            continue
        try:
            __import__(name)
        except ImportError:
            out[name] = {"skipped": "not installed"}
            continue
        qs, rs = sub, ref_g
        if name == "cvxpy" and cvxpy_max is not None:
            qs, rs = sub[:cvxpy_max], ref_g[:cvxpy_max]
        res = fn(qs)
        zs, us = res[0], res[1]
        err = rel_errors(zs, rs)
        first = 1 if name in ("osqp", "cvxpy") and len(us) > 1 else 0  # setup/compile in the first
        rec = {**_stats(np.array(us)[first:]), "max_rel_error": float(np.nanmax(err)) if np.any(np.isfinite(err)) else None,
               "failed": int(np.sum(~np.isfinite(err))), "note": note}
        if name == "cvxpy":
            rec["solver"] = res[2]
            rec["note"] = note + f" ({res[2]})"
        out[name] = rec
    return out


# --------------------------------------------------------------------------- scaling and real time

def _with_mpc(cfg, **kw):
    return cfg.replace(mpc=dataclasses.replace(cfg.mpc, **kw))


def scaling(cfg, duration: float) -> list[dict]:
    from driftlab.sim import simulate

    rows = []
    for Np in NP_LIST:
        for Nc in NC_LIST:
            if Nc > Np:
                rows.append({"Np": Np, "Nc": Nc, "n_vars": 4 * Nc, "median_us": None, "p99_us": None,
                             "status": "not run: Nc > Np is not a valid config", "qp_iterations_median": None})
                continue
            c = _with_mpc(cfg, Nc=Nc, Np=Np)
            res = simulate(c, duration, progress=False, prediction_times=())
            m = res.metrics
            rows.append({"Np": Np, "Nc": Nc, "n_vars": 4 * Nc, "median_us": m["controller_step_us_median"],
                         "p99_us": m["controller_step_us_p99"], "status": m["status"],
                         "qp_iterations_median": m["qp_iterations_median"]})
    return rows


def realtime(cfg, duration: float, repeat: int = 7) -> dict:
    """Real-time factor of each plant: median wall time of ``repeat`` whole runs of ``duration`` s."""
    from driftlab.config import with_parts
    from driftlab.plants import PLANTS
    from driftlab.sim import simulate

    out = {}
    for plant in PLANTS.names():
        c = with_parts(cfg, plant={"kind": plant})
        simulate(c, 2 * c.mpc.T, progress=False, prediction_times=())  # kernels compiled or loaded outside the timing
        walls = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            res = simulate(c, duration, progress=False, prediction_times=())
            walls.append(time.perf_counter() - t0)
        wall = float(np.median(walls))
        sim_s = len(res["t"]) * cfg.mpc.T
        out[plant] = {"sim_s": sim_s, "wall_s": wall, "realtime_factor": sim_s / wall, "status": res.metrics["status"],
                      "repeats": repeat}
    return out


# --------------------------------------------------------------------------- compiled vs reference

def route_bench(cfg, duration: float | None, repeat: int = 7) -> dict:
    """This process's route (compiled, or the reference when ``NUMBA_DISABLE_JIT=1``): the controller step of every
    registered controller on each of :data:`ROUTE_PATHS` (nominal plant), and each plant's real-time factor.

    Each controller and path is run ``repeat`` times; its median and p99 are the medians of the runs' (a run of
    circle30 takes a tenth of a second, so one burst of the shared machine's load would otherwise set it)."""
    from driftlab.config import with_parts
    from driftlab.control import CONTROLLERS
    from driftlab.kernels import DISABLED, NOTICE
    from driftlab.paths import PRESETS
    from driftlab.sim import simulate

    from driftlab.errors import DriftlabInputError

    out: dict = {"route": "reference" if DISABLED else "compiled", "controller_step_us": {}, "repeats": repeat}
    for kind in CONTROLLERS.names():
        for name in ROUTE_PATHS:
            c = with_parts(cfg, path=PRESETS[name], plant={"kind": "nominal"}, controller={"kind": kind})
            try:
                simulate(c, 2 * c.mpc.T, progress=False, prediction_times=())  # compile (or load) outside the timing
            except DriftlabInputError as exc:  # a controller that refuses this vehicle (e.g. another drivetrain's)
                out["controller_step_us"][f"{kind}/{name}"] = {"skipped": str(exc).splitlines()[0]}
                continue
            runs = [simulate(c, duration, progress=False, prediction_times=()) for _ in range(repeat)]
            m = runs[-1].metrics
            medians = [r.metrics["controller_step_us_median"] for r in runs]
            out["controller_step_us"][f"{kind}/{name}"] = {
                "median_us": float(np.median(medians)),
                "p99_us": float(np.median([r.metrics["controller_step_us_p99"] for r in runs])),
                "median_us_runs": medians, "n": int(runs[-1]["t"].size),
                "status": m["status"], **{k: v for k, v in m.items() if k.startswith("qp_route_")}}
    rt = realtime(with_parts(cfg, path=PRESETS["circle30"]), 80.0 if duration is None else duration)
    out["realtime_factor"] = rt
    out["compile_s"] = NOTICE.seconds
    return out


def reference_bench(cfg, duration: float | None) -> dict:
    """:func:`route_bench` of the reference route, each run once: a subprocess with ``NUMBA_DISABLE_JIT=1`` (same
    source, uncompiled; two hundred times slower, so its noise does not matter for the ratio)."""
    import subprocess
    import sys
    import tempfile

    from driftlab.config import config_to_toml

    with tempfile.TemporaryDirectory() as tmp:
        cfg_file = Path(tmp) / "config.toml"
        cfg_file.write_text(config_to_toml(cfg), encoding="utf-8")
        code = ("import json, sys; from driftlab.bench import route_bench; from driftlab.config import load_config; "
                f"print(json.dumps(route_bench(load_config({str(cfg_file)!r}), {duration!r}, repeat=1)))")
        env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------- command

def run_bench(cfg, quick: bool = False, echo=print, reference: bool = False) -> dict:
    """Every measurement of the module doc on ``cfg`` with its path set to circle30 and the nominal plant;
    ``reference``: also the reference route (``routes``), in a subprocess."""
    from driftlab.config import with_parts
    from driftlab.paths import PRESETS

    cfg = with_parts(cfg, path=PRESETS["circle30"], plant={"kind": "nominal"})
    p = QUICK if quick else FULL
    t_start = time.perf_counter()
    echo(f"bench: recording circle30 ({p['record_s']:g} s) ...")
    rec = record_run(cfg, p["record_s"])
    result: dict = {"quick": quick, "machine": machine_info(),
                    "config": {"Np": cfg.mpc.Np, "Nc": cfg.mpc.Nc, "T": cfg.mpc.T}}
    result["controller_step_us"] = {**_stats(rec["step_us"][1:]), "breakdown": breakdown(rec)}
    qps = rec["qps"][1:] if p["qp_max"] is None else rec["qps"][1:1 + p["qp_max"]]
    echo(f"bench: {len(qps)} recorded QPs through the solvers ...")
    result["qp_solvers"] = qp_solver_bench(qps, cvxpy_max=p["cvxpy_max"])
    echo("bench: horizon scaling ...")
    result["scaling"] = scaling(cfg, p["scaling_s"])
    echo("bench: real-time factor ...")
    result["realtime_factor"] = realtime(cfg, p["rt_s"])
    echo("bench: compiled route, every controller on circle30 and the spiral ...")
    result["routes"] = {"compiled": route_bench(cfg, p["route_s"])}
    if reference:
        echo("bench: reference route (NUMBA_DISABLE_JIT=1, a subprocess) ...")
        result["routes"]["reference"] = reference_bench(cfg, p["route_s"])
    echo("bench: vector env (256 envs, each plant) ...")
    result["vector_env"] = _vector_env(quick)
    result["wall_s"] = time.perf_counter() - t_start
    return result


def _vector_env(quick: bool) -> dict:
    """:func:`driftlab.bench_vec.vector_env_speed`, or why it was skipped (the ``[gym]`` extra is optional)."""
    from driftlab.errors import MissingExtraError

    try:
        from driftlab.bench_vec import vector_env_speed
        return vector_env_speed(quick)
    except MissingExtraError as exc:
        return {"skipped": str(exc)}


def format_table(r: dict) -> str:
    m = r["machine"]
    lines = [f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, numpy {m['numpy']}, daqp {m['daqp']}",
             "", f"controller step (Np {r['config']['Np']}, Nc {r['config']['Nc']}):  median {r['controller_step_us']['median_us']:.0f} us,"
             f"  p99 {r['controller_step_us']['p99_us']:.0f} us  ({r['controller_step_us']['n']} steps)"]
    lines.append(f"  {'piece':<20}{'median us':>10}{'p99 us':>10}")
    for k, v in r["controller_step_us"]["breakdown"].items():
        lines.append(f"  {k:<20}{v['median_us']:>10.1f}{v['p99_us']:>10.1f}")
    q = r["qp_solvers"]
    lines += ["", f"QP solvers on {q['n_compared']} recorded QPs ({q['n_vars']} variables, {q['n_constraint_rows']} rows + bounds):",
              f"  {'solver':<10}{'median us':>10}{'p99 us':>10}{'max rel err':>13}  n"]
    for name in ("daqp", "osqp", "quadprog", "cvxpy"):
        v = q.get(name, {})
        if "skipped" in v:
            lines.append(f"  {name:<10} skipped: {v['skipped']}")
        elif v:
            err = v.get("max_rel_error")
            lines.append(f"  {name:<10}{v['median_us']:>10.1f}{v['p99_us']:>10.1f}{(f'{err:.1e}' if err is not None else 'n/a'):>13}  {v['n']}")
    lines += ["", "controller step median (us) by horizon:", "  " + "Np \\ Nc".ljust(8) + "".join(f"{nc:>9}" for nc in NC_LIST)]
    for Np in NP_LIST:
        row = [s for s in r["scaling"] if s["Np"] == Np]
        lines.append("  " + f"{Np:<8}" + "".join(f"{s['median_us']:>9.0f}" if s["median_us"] is not None else f"{'n/a':>9}" for s in row))
    lines += ["", "real-time factor (simulated s per wall s, circle30):"]
    for plant, v in r["realtime_factor"].items():
        lines.append(f"  {plant:<14}" + (f"skipped: {v['skipped']}" if "skipped" in v else
                                          f"{v['realtime_factor']:.1f}  ({v['sim_s']:.0f} s in {v['wall_s']:.2f} s, {v['status']})"))
    lines += format_routes(r.get("routes", {}))
    from driftlab.bench_vec import format_vector

    lines += format_vector(r.get("vector_env", {}))
    return "\n".join(lines)


def format_routes(routes: dict) -> list[str]:
    """The compiled-against-reference table (empty without ``routes``)."""
    if not routes:
        return []
    comp, ref = routes.get("compiled", {}), routes.get("reference")
    lines = ["", "controller step by route (nominal plant; us):",
             f"  {'controller/path':<24}{'compiled p50':>13}{'p99':>8}" + (f"{'reference p50':>15}{'p99':>8}{'ratio':>8}" if ref else "")]
    for key, v in comp.get("controller_step_us", {}).items():
        if "skipped" in v:
            lines.append(f"  {key:<24} skipped: {v['skipped'][:80]}")
            continue
        line = f"  {key:<24}{v['median_us']:>13.1f}{v['p99_us']:>8.1f}"
        if ref and "median_us" in ref["controller_step_us"].get(key, {}):
            w = ref["controller_step_us"][key]
            line += f"{w['median_us']:>15.1f}{w['p99_us']:>8.1f}{w['median_us'] / v['median_us']:>7.1f}x"
        lines.append(line)
    lines += ["", "real-time factor by route (circle30):"]
    for plant, v in comp.get("realtime_factor", {}).items():
        line = f"  {plant:<14} compiled {v['realtime_factor']:.0f}x ({v['wall_s']:.3f} s)"
        if ref and plant in ref["realtime_factor"]:
            w = ref["realtime_factor"][plant]
            line += f"   reference {w['realtime_factor']:.0f}x ({w['wall_s']:.3f} s)"
        lines.append(line)
    return lines
