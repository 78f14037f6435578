"""Blocks of speed: whole runs, compiled kernels, the QP, the vector env, the targets."""

from __future__ import annotations

import statistics

from doc_blocks.common import _load


def block_speed() -> str:
    """Whole CLI runs (benchmarks/bench_run.py) and `driftlab bench --reference` (benchmarks/results/*.json)."""
    runs, bench = _load("runs.json")["runs"], _load("bench.json")
    rt = bench["realtime_factor"]
    out = ["| what | target (issue) | measured (median) |", "|---|---|---|",
           f"| circle30, 80 s, nominal plant, whole CLI run, start-up included | ≤ 1 s (2) | "
           f"{runs['nominal']['wall_s_median']:.2f} s |",
           f"| circle30, 80 s, double-track plant, whole CLI run, start-up included | ≤ 3 s (3) | "
           f"{runs['double-track']['wall_s_median']:.2f} s |",
           f"| closed loop, nominal plant, real-time factor | ≥ 1000× (11) | {rt['nominal']['realtime_factor']:.0f}× |",
           f"| closed loop, double-track plant, real-time factor | ≥ 250× (11) | {rt['double-track']['realtime_factor']:.0f}× |"]
    routes = bench.get("routes", {})
    comp, ref = routes.get("compiled", {}).get("controller_step_us", {}), routes.get("reference", {}).get("controller_step_us", {})
    targets = {"circle30": "≤ 25 µs, p99 ≤ 100 µs (11)", "spiral": "≤ 40 µs, p99 ≤ 100 µs (11)"}
    for key, v in comp.items():
        if "median_us" not in v:
            continue
        r = ref.get(key, {})
        before = f"; uncompiled, same source: {r['median_us']:.0f} µs" if "median_us" in r else ""
        out.append(f"| controller step, {key.replace('/', ' on ')} | {targets[key.split('/')[1]]} | "
                   f"{v['median_us']:.1f} µs (p99 {v['p99_us']:.0f} µs){before} |")
    q = bench["qp_solvers"]
    solvers = ", ".join(f"{name} {q[name]['median_us']:.0f} µs" for name in ("daqp", "quadprog", "osqp", "cvxpy")
                        if name in q and "median_us" in q[name])
    out.append(f"| one recorded QP of the paper's controller, by solver | — | {solvers} |")
    return "\n".join(out)


QUIET_SLOWDOWN = 1.25
"""A machine whose DAQP yardstick is within this factor of the quiet machine's counts as quiet."""
OTHERS_QUIET = 0.10
"""Other processes using less than this share of the machine (all cores) during every sample count as quiet."""



def block_run_figures() -> str:
    """Issue 21 row 11: a whole run with its figures, this source beside the baseline, with the machine's load
    (benchmarks/bench_run.py --figures, benchmarks/results/run_figures.json)."""
    d = _load("run_figures.json")
    runs = d["runs"]
    out = [f"Measured {d['date_utc']} UTC: `{d['case']}`, {len(runs['new']['samples'])} runs of each source, "
           "alternating. Target: ≤ "
           f"{d['target_s']:g} s on the quiet machine.", "",
           "| source | wall median (min) | CPU median, process and children | figures | load (1 min) during |",
           "|---|---|---|---|---|"]
    names = {"new": "this branch", "baseline": f"baseline {d.get('baseline_src', '')}".strip(),
             "new_no_figures": "this branch, --no-plots"}
    for key in ("baseline", "new", "new_no_figures"):
        if key not in runs:
            continue
        r = runs[key]
        loads = [s["load_1min_before"] for s in r["samples"]]
        out.append(f"| {names[key]} | {r['wall_s_median']:.2f} s ({r['wall_s_min']:.2f} s) | {r['cpu_s_median']:.2f} s "
                   f"| {r['figures']} | {min(loads):.1f}-{max(loads):.1f} |")
    # quiet: the yardstick within 25 % of the quiet machine's (a busy host shows in the yardstick, not in this
    # guest's load average) and, in this guest, other processes using under OTHERS_QUIET of the machine during
    # every sample (measured from /proc/stat; older results without it: every sample under load 1, which counts
    # the benchmark's own back-to-back runs too)
    y = d.get("yardstick")
    slow = y["daqp_us_median"] / y["quiet_machine"]["daqp_us"] if y else 1.0
    samples = [s for r in runs.values() for s in r["samples"]]
    load_max = max(s["load_1min_before"] for s in samples)
    if all("others_cpu_share" in s for s in samples):
        others = max(s["others_cpu_share"] for s in samples)
        busy = f"other processes up to {100 * others:.0f} % of the machine"
        quiet = others < OTHERS_QUIET and slow <= QUIET_SLOWDOWN
    else:
        busy = f"load up to {load_max:.1f}"
        quiet = load_max < 1.0 and slow <= QUIET_SLOWDOWN
    verdict = (("is met" if runs["new"]["wall_s_median"] <= d["target_s"] else "is missed") +
               f" on this quiet machine ({busy}, yardstick {slow:.2f}x the quiet machine's)") if quiet else \
        (f"cannot be judged from these walls ({busy}, yardstick {slow:.1f}x the quiet machine's; "
         "compare the CPU seconds)")
    out += ["", f"The target {verdict}."]
    if "new_no_figures" in runs:
        extra = runs["new"]["cpu_s_median"] - runs["new_no_figures"]["cpu_s_median"]
        out[-1] += (f" The figures add {extra:.2f} s of CPU to the run (matplotlib's import once, the drawing, the "
                    "hand-over), shared by two processes.")
    if y:
        q = y["quiet_machine"]
        ratio = y["daqp_us_median"] / q["daqp_us"]
        out += ["", f"DAQP yardstick (one warm solve of the paper's QP, median) during these runs: "
                f"{y['daqp_us_median']:.0f} µs ({min(y['daqp_us']):.0f}-{max(y['daqp_us']):.0f}) on this "
                f"{d['machine']['cpu']}, against {q['daqp_us']:.0f} µs on the quiet machine of "
                f"benchmarks/results/bench.json ({q['cpu']}): this machine ran {ratio:.1f}x slower at one thread. "
                "Scaled by that ratio (an estimate, not a measurement; the walls of a loaded machine do not scale, "
                "and its CPU seconds are inflated by the shared caches too), the CPU seconds would read "
                + ", ".join(f"{names[k]} {runs[k]['cpu_s_median'] / ratio:.2f} s" for k in ("baseline", "new",
                                                                                          "new_no_figures")
                            if k in runs) + " there."]
    cold = d.get("cold")
    if cold:
        rows = [f"{names[k]}: {c['wall_s']:.0f} s wall, {c['cpu_s']:.0f} s CPU, {len(c['progress_lines'])} "
                f"progress lines, load {c['load_1min_before']:.1f}" for k, c in cold.items()]
        out += ["", "Cold compile (an empty kernel cache, --no-plots): " + "; ".join(rows) + "."]
    return "\n".join(out)


def block_figure_costs() -> str:
    """Issue 21 row 11: the figures' CPU by stage and candidate, fresh processes in turns
    (benchmarks/bench_figures.py, benchmarks/results/figure_costs.json)."""
    d = _load("figure_costs.json")
    v = d["variants"]
    out = [f"Measured {d['date_utc']} UTC on this {d['cpu']} ({d['cores']} cores, shared: 1-min load "
           f"{min(min(r['load_1min']) for r in v.values()):.1f}-{max(max(r['load_1min']) for r in v.values()):.1f}), "
           f"the {d['figures']} figures of circle30 on the double-track plant drawn in one fresh process per sample, "
           f"the variants in turns, {d['pairs']} samples each; CPU seconds, median.", "",
           "| variant | matplotlib import | prebuild (before the run arrives) | drawing (after it) | PNGs identical |",
           "|---|---|---|---|---|"]
    for name, r in v.items():
        out.append(f"| {name} | {r['import_s_median']:.2f} s | {r['prebuild_s_median']:.2f} s | "
                   f"{r['draw_s_median']:.2f} s | {'yes' if r['pixels_identical_to_first'] else 'NO'} |")
    def saved(a: str, b: str) -> str:  # the median of the per-round differences of the drawing, a less b
        return f"{statistics.median(x - y for x, y in zip(v[a]['draw_s'], v[b]['draw_s'])):+.2f} s"

    built, full = v["text cache, built"], v["text cache, built and drawn"]
    out += ["", "Saved by each candidate (CPU of the drawing after the run arrives, median of the "
            f"{d['pairs']} paired differences, one per round): the text caches "
            f"{saved('plain agg', 'text cache')} with nothing prebuilt, "
            f"{saved('plain agg, built and drawn', 'text cache, built and drawn')} after the prebuild; "
            f"building the figures ahead {saved('text cache', 'text cache, built')} for "
            f"{built['prebuild_s_median']:.2f} s of prebuild (what the figure worker does while the run simulates); "
            f"drawing them once empty as well {saved('text cache, built', 'text cache, built and drawn')} for "
            f"{full['prebuild_s_median'] - built['prebuild_s_median']:.2f} s more prebuild (not done: "
            "`plots.prebuild` only builds)."]
    prof = d.get("profiles", {})
    if prof:
        names = list(prof)
        out += ["", "Where the drawing goes (one sample each under cProfile; cumulative shares of the profiled time, "
                "so nested rows overlap: the glyphs are a part of the text, the text a part of the legends):", "",
                "| part of the drawing | " + " | ".join(f"{n} ({prof[n]['profiled_s']:.1f} s profiled)" for n in names)
                + " |", "|---|" + "---|" * len(names)]
        for part in prof[names[0]]["shares"]:
            out.append(f"| {part} | " + " | ".join(f"{100 * prof[n]['shares'][part]:.0f} %" for n in names) + " |")
    return "\n".join(out)


def block_speed_compiled() -> str:
    """benchmarks/bench_compiled.py: compile cost, the pre-kernel code beside the kernels, the 1000-run Monte Carlo."""
    d = _load("compiled.json")
    c, mc = d["compile"], d["monte_carlo"]
    out = ["| what | target (issue 11) | measured |", "|---|---|---|",
           f"| first run, cold kernel cache (`driftlab run circle30 --plant double-track`) | paid once | "
           f"{c['run_cold_s']:.1f} s ({c['kernels_compiled']} kernels, {c['compile_s']:.1f} s compiling); warm {c['run_warm_s']:.1f} s |",
           f"| `driftlab sweep circle30 --plant double-track --samples {mc['samples']} --jobs 2`, wall | ≤ {mc['target_s'] / 60:.0f} min | "
           f"{mc['wall_s']:.0f} s |"]
    for key, v in d["compiled"]["controller_step_us"].items():
        b = d["baseline"]["controller_step_us"].get(key, {})
        if "median_us" not in v or "median_us" not in b:
            continue
        out.append(f"| controller step, {key.replace('/', ' on ')}: before the kernels → compiled | — | "
                   f"{b['median_us']:.0f} µs → {v['median_us']:.1f} µs |")
    out.append(f"| machine load (1 min) before / after | — | {d['load_before'][0]:.2f} / {d['load_after'][0]:.2f} |")
    return "\n".join(out)


def block_bench_vec() -> str:
    """benchmarks/bench_vec.py: the vector env's env steps/s per plant and thread count, memory per env, the load."""
    d = _load("bench_vec.json")
    threads = sorted({th for v in d["plants"].values() for th in v["env_steps_per_s"]}, key=int)
    out = ["| plant | target (issue 24) | " + " | ".join(f"{th} numba thread{'s' if th != '1' else ''}" for th in threads)
           + " | single env | plants alone (best) | memory per env |",
           "|---|---|" + "---|" * len(threads) + "---|---|---|"]
    for plant, v in d["plants"].items():
        rates = " | ".join(f"{v['env_steps_per_s'][th]:,.0f}" for th in threads)
        out.append(f"| {plant} | ≥ {d['targets'][plant]:,.0f} | {rates} | {v['single_env_steps_per_s']:,.0f} | "
                   f"{max(v['plant_steps_per_s'].values()):,.0f} | {v['memory_per_env_bytes'] / 1024:.1f} kB |")
    quiet = "quiet" if d.get("quiet") else "NOT quiet: shared with other jobs, to be measured again on a quiet machine"
    out.append(f"\n{d['num_envs']} envs, circle30, env steps per second (best of the repeats). Machine: "
               f"{d['machine']['cpu']}, {d['machine']['cores']} cores; `uptime` before: {d['uptime_before']}; "
               f"after: {d['uptime_after']} ({quiet}).")
    return "\n".join(out)


def block_bench_breakdown() -> str:
    b = _load("bench.json")["controller_step_us"]
    names = {"tracking": "tracking errors (projection, eq. 4, 9, disturbance estimate)",
             "linearize_condense": "linearize + condense + the QP's exact shortcut (one kernel)",
             "qp": "DAQP, on the steps where the shortcut's check finds a violated row",
             "newton_raphson": "Newton-Raphson, both axles", "total": "sum of the stages"}
    out = ["| piece | median (µs) | p99 (µs) |", "|---|---|---|",
           f"| whole step, {b['n']} steps of an 80 s run | {b['median_us']:.1f} | {b['p99_us']:.1f} |"]
    out += [f"| {names[k]} | {v['median_us']:.1f} | {v['p99_us']:.1f} |" for k, v in b["breakdown"].items()]
    return "\n".join(out)


def block_bench_qp() -> str:
    q = _load("bench.json")["qp_solvers"]
    how = {"daqp": "warm: one `daqp.Model`, update + solve; the setup QP not counted",
           "osqp": "set up once; update q, l, u, Px; warm start; eps 1e-8; no polish",
           "quadprog": "`solve_qp` cold each step (bounds stacked as inequalities)",
           "cvxpy": "DPP Parameters (Cholesky of H, f, bounds), `problem.solve()` per step"}
    out = ["| solver | how | median (µs) | p99 (µs) | max rel. error vs DAQP | QPs |", "|---|---|---|---|---|---|"]
    for name in ("daqp", "osqp", "quadprog", "cvxpy"):
        v = q.get(name, {})
        if "median_us" in v:
            err = v.get("max_rel_error")
            out.append(f"| {name} | {how[name]} | {v['median_us']:.1f} | {v['p99_us']:.1f} | "
                       f"{'0' if not err else f'{err:.1e}'} | {v['n']} |")
        elif v:
            out.append(f"| {name} | {how[name]} | skipped: {v.get('skipped', '?')} | | | |")
    return "\n".join(out)


def block_bench_scaling() -> str:
    rows = _load("bench.json")["scaling"]
    ncs = sorted({r["Nc"] for r in rows})
    out = ["| Np \\ Nc | " + " | ".join(str(n) for n in ncs) + " |", "|---|" + "---|" * len(ncs)]
    for Np in sorted({r["Np"] for r in rows}):
        cells = []
        for nc in ncs:
            r = next((r for r in rows if r["Np"] == Np and r["Nc"] == nc), None)
            cells.append("n/a (Nc > Np is not allowed)" if r is None or r["median_us"] is None else f"{r['median_us']:.0f}")
        out.append(f"| {Np} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def block_bench_realtime() -> str:
    rt = _load("bench.json")["realtime_factor"]
    out = ["| plant | factor |", "|---|---|"]
    out += [f"| {k} | {v['realtime_factor']:.0f} (80 s in {v['wall_s']:.2f} s) |" for k, v in rt.items() if "realtime_factor" in v]
    return "\n".join(out)


def block_bench_routes() -> str:
    routes = _load("bench.json")["routes"]
    comp, ref = routes["compiled"]["controller_step_us"], routes.get("reference", {}).get("controller_step_us", {})
    out = ["| | compiled median (p99) | reference route median (p99) |", "|---|---|---|"]
    for key, v in comp.items():
        if "median_us" not in v:
            continue
        r = ref.get(key, {})
        rs = f"{r['median_us']:.0f} µs ({r['p99_us']:.0f})" if "median_us" in r else "—"
        out.append(f"| {key.replace('/', ', ')} | {v['median_us']:.1f} µs ({v['p99_us']:.0f}) | {rs} |")
    rtc, rtr = routes["compiled"].get("realtime_factor", {}), routes.get("reference", {}).get("realtime_factor", {})
    for plant, v in rtc.items():
        r = rtr.get(plant, {})
        rs = f"{r['realtime_factor']:.0f}× ({r['wall_s']:.1f} s)" if "realtime_factor" in r else "—"
        out.append(f"| {plant} closed loop | {v['realtime_factor']:.0f}× real time ({v['wall_s']:.3f} s) | {rs} |")
    return "\n".join(out)


STEP_TARGETS_US = {"circle30": 25.0, "spiral": 40.0}
"""Issue 11's controller-step targets (median, µs) by path; p99 <= 100 µs on every one."""


def block_bench_targets() -> str:
    """Issue 11's targets against bench.json (the quiet `driftlab bench --reference` run) and compiled.json."""
    d = _load("bench.json")
    comp = d["routes"]["compiled"]["controller_step_us"]

    def verdict(ok: bool) -> str:
        return "reached" if ok else "**not reached**"

    out = ["| target | measured (median) | |", "|---|---|---|"]
    for key, v in comp.items():
        if "median_us" not in v:
            continue
        ctrl, path = key.split("/")
        target = STEP_TARGETS_US[path]
        out.append(f"| {ctrl} step ≤ {target:.0f} µs, p99 ≤ 100 µs, {path} | {v['median_us']:.1f} µs, p99 {v['p99_us']:.0f} µs | "
                   f"{verdict(v['median_us'] <= target and v['p99_us'] <= 100.0)} |")
    for plant, target in (("nominal", 1000.0), ("double-track", 250.0)):
        rt = d["realtime_factor"][plant]["realtime_factor"]
        out.append(f"| {plant} closed loop ≥ {target:.0f}× real time | {rt:.0f}× | {verdict(rt >= target)} |")
    mc = _load("compiled.json")["monte_carlo"]
    out.append(f"| {mc['samples']}-run Monte Carlo ≤ {mc['target_s'] / 60:.0f} min | {mc['wall_s']:.0f} s | "
               f"{verdict(mc['wall_s'] <= mc['target_s'])} |")
    return "\n".join(out)


QUIET_LOAD = 1.5
"""A 1-minute load average below this, before and after, counts as a quiet machine (as benchmarks/bench_vec.py)."""


def block_gym_speed() -> str:
    """docs/gym.md "Speed": the single env's step per plant and action mode (benchmarks/gym_speed.py,
    benchmarks/results/gym_speed.json), with the machine's load."""
    d = _load("gym_speed.json")
    out = ["| plant | action mode | `env.step` median (p90), wall | CPU time median (p90) | steps/s (wall median) "
           "| MPC policy median |", "|---|---|---|---|---|---|"]
    for r in d["rows"]:
        out.append(f"| {r['plant']} | {r['action_mode']} | {r['env_wall_median_us']:.0f} µs ({r['env_wall_p90_us']:.0f} µs) "
                   f"| {r['env_cpu_median_us']:.0f} µs ({r['env_cpu_p90_us']:.0f} µs) | {1e6 / r['env_wall_median_us']:,.0f} "
                   f"| {r['policy_wall_median_us']:.0f} µs |")
    before, after = d["loadavg_before"][0], d["loadavg_after"][0]
    m = d["machine"]
    if before < QUIET_LOAD and after < QUIET_LOAD:
        machine = "a quiet machine"
    else:
        machine = ("a machine loaded by other work, so these are loaded numbers, not a quiet machine's (the wall "
                   "p90 shows the waits for a core most)")
    out.append(f"\nMeasured {d['date_utc']} UTC by `python benchmarks/gym_speed.py`: {d['steps']} steps of "
               f"{d['path']} per row (seed 0), `env.step` alone, the policy timed apart; {m['cpu']}, {m['cores']} "
               f"cores; load average (1 min) {before:.1f} before, {after:.1f} after; {machine}.")
    return "\n".join(out)


def block_fmu_speed() -> str:
    """docs/fmu.md "Speed": one coupled communication step of the two FMUs beside the in-process loop
    (benchmarks/fmu_speed.py, benchmarks/results/fmu_speed.json), with the machine's load."""
    d = _load("fmu_speed.json")
    us, m = d["median_us"], d["machine"]
    before, after = d["loadavg_before"][0], d["loadavg_after"][0]
    machine = "a quiet machine" if before < QUIET_LOAD and after < QUIET_LOAD else \
        "a machine loaded by other work, so these are loaded numbers"
    return (f"| step of {d['case']} | median |\n|---|---|\n"
            f"| coupled communication step (both FMUs with their get/set calls; p90 {d['coupled_p90_us']:.0f} µs) "
            f"| {us['coupled']:.0f} µs, {1e6 * d['T_s'] / us['coupled']:.0f} times faster than real time |\n"
            f"| of it, the controller FMU | {us['controller']:.0f} µs |\n"
            f"| of it, the plant FMU | {us['plant']:.0f} µs |\n"
            f"| `ClosedLoop.step` of the same config, in process | {us['loop']:.0f} µs |\n\n"
            f"Measured {d['date_utc']} UTC by `python benchmarks/fmu_speed.py`: {d['steps']} steps; {m['cpu']}, "
            f"{m['cores']} cores; load average (1 min) {before:.1f} before, {after:.1f} after; {machine}.")
