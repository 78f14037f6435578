"""Block of mpc.terminal_cost (docs/derivations.md section 18; benchmarks/terminal_cost_runs.py)."""

from __future__ import annotations

import math

from doc_blocks.common import _load


def _damping(pole: list[float]) -> str:
    """The damping ratio of a discrete pole pair, -ln r / sqrt(ln^2 r + theta^2) (real poles: '1 (real)')."""
    r, theta = math.hypot(*pole), abs(math.atan2(pole[1], pole[0]))
    return "real" if theta == 0.0 else f"{-math.log(r) / math.hypot(math.log(r), theta):.3f}"


def _run(r: dict) -> str:
    return "ok" if r["status"] == "ok" else f"{r['status']} at {r['stopped_at']:.2f} s"


def _us(value) -> str:
    return "—" if value is None else f"{value / 1000:.2f}"


def block_terminal_cost() -> str:
    """The option beside the defaults: the straight, track-sections' first corner, circle30, the 40-draw sweep."""
    d = _load("terminal_cost.json")
    s = d["straight"]
    out = [f"{s['case']}:", "", "| terminal_cost | N_p / N_c | overshoot, kernel [% of e_v,0] | overshoot, eq. 18.8-18.9 "
           "[%] | gain K (e_v, F_X) | damping ratio of the poles | LQR's overshoot [%] | LQR's gain |",
           "|---|---|---|---|---|---|---|---|"]
    for r in s["rows"]:
        out.append(f"| {r['terminal_cost']} | {r['Np']} / {r['Nc']} | {100 * r['overshoot_share']:.2f} | "
                   f"{100 * r['explicit_overshoot_share']:.2f} | {r['explicit_gain'][0]:.2f}, {r['explicit_gain'][1]:.4f} | "
                   f"{_damping(r['poles'][0])} | {100 * r['lqr_overshoot_share']:.2f} | "
                   f"{r['lqr_gain'][0]:.2f}, {r['lqr_gain'][1]:.4f} |")
    t = d["track"]
    out += ["", f"{t['case']}:", "", "| road μ | terminal_cost | run (16 s) | min e_v in the corner [m/s] | max e_v after "
            "it [m/s] | max \\|e_d\\| [m] | steps at the F_X rate bound | steps on DAQP | controller step, median [ms] | "
            "DARE per step [ms] |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in t["rows"]:
        out.append(f"| {r['mu']:.3f} | {r['terminal_cost']} | {_run(r)} | {r['e_v_min_corner']:+.2f} | "
                   f"{r['e_v_max_after']:+.2f} | {r['max_abs_lateral_error']:.3f} | {r['rate_steps']} | {r['daqp_steps']} | "
                   f"{_us(r['controller_step_us_median'])} | {_us(r['dare_us_per_step'])} |")
    c = d["circle"]
    out += ["", f"{c['case']} (issue 23's bounds: RMS ≤ {c['bounds']['rms']:g} m, max ≤ {c['bounds']['max']:g} m):", "",
            "| terminal_cost | run | RMS e_d [m] | max \\|e_d\\| [m] | steady e_d [m] | steady β − β_ref [°] | "
            "controller step, median [ms] | DARE per step [ms] |", "|---|---|---|---|---|---|---|---|"]
    for r in c["rows"]:
        out.append(f"| {r['terminal_cost']} | {_run(r)} | {r['rms_lateral_error']:.3f} | {r['max_abs_lateral_error']:.3f} | "
                   f"{r['steady_state_lateral_error']:+.4f} | {r['steady_beta_error_deg']:+.3f} | "
                   f"{_us(r['controller_step_us_median'])} | {_us(r['dare_us_per_step'])} |")
    sw = d.get("sweep")
    if sw:
        out += ["", f"{sw['case']}:", "", "| terminal_cost | completed | not completed (μ, status, at) | max \\|e_d\\| of the "
                "completed, median / largest [m] | RMS e_d of the completed, median / largest [m] | DARE per step [ms] | "
                "wall [s] |", "|---|---|---|---|---|---|---|"]
        base = _load("identification.json").get("unknown_estimate")
        order = ("none", "dare", "dare-nc")  # the defaults first, as measured here, then the kinds
        mine = {k: sw["kinds"][k] for k in sorted(sw["kinds"], key=lambda k: order.index(k) if k in order else len(order))}
        kinds = ({"none (identification_runs.py --only unknown-estimate)": base} if base else {}) | mine
        for kind, r in kinds.items():
            lost = "; ".join(f"{mu:.3f} {st} at {at:.2f} s" for mu, st, at in r["not_completed"]) or "—"
            rms = ("—" if r.get("rms_lateral_error_median") is None else
                   f"{r['rms_lateral_error_median']:.3f} / {r['rms_lateral_error_max']:.3f}")
            out.append(f"| {kind} | {r['completed']}/{r['draws']} | {lost} | {r['max_abs_lateral_error_median']:.3f} / "
                       f"{r['max_abs_lateral_error_max']:.3f} | {rms} | {_us(r.get('dare_us_per_step'))} | "
                       f"{r['wall_s']:g} ({r['jobs']} jobs, {r['machine']}) |")
    dare = [r["dare_us_per_step"] for part in ("track", "circle") for r in d[part]["rows"] if r.get("dare_us_per_step")]
    dare += [r["dare_us_per_step"] for r in (sw or {}).get("kinds", {}).values() if r.get("dare_us_per_step")]
    if dare and d.get("controller_step_T_s"):
        out += ["", f"The DARE's mean time per step (its total over a run's steps), largest of these rows: "
                f"{max(dare) / 1000:.2f} ms against the controller's step T {1000 * d['controller_step_T_s']:g} ms "
                f"({'within' if max(dare) < 1e6 * d['controller_step_T_s'] else '**beyond**'} it; a mean, not each "
                "step's: a step whose DARE took longer than T would not run in real time)."]
    out += ["", "Times on a shared machine (2 cores, other sessions running): a figure of load, not of speed."]
    return "\n".join(out)
