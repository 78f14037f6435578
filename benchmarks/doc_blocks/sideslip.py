"""Blocks of sideslip-mpc (drift on demand), the speed plan, friction and identification."""

from __future__ import annotations

import math

from doc_blocks.common import _case_label, _controller_label, _fmt, _load, _signed, f3, stopped


def block_speed_auto() -> str:
    """Issue 22's friction-limited speed profile cases (benchmarks/speed_profile_runs.py, docs/paths.md)."""
    d = _load("speed_profile.json")
    out = ["| case | plan | controller | plant | result | max\\|e_d\\| [m] | RMS e_d [m] | max \\|β\\| [°] | "
           "top speed [m/s] | plan's top [m/s] | max v − v_plan [m/s] | RMS v − v_plan [m/s] | √(μ g / max κ) [m/s] |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["rows"]:
        plan = r.get("plan", "road")
        if plan == "margin":
            plan = (f"margin (hairpin-grip: {r['speed_share']:g} of the octagon, j {r['speed_jerk']:.3g} m/s³, "
                    f"led {r['speed_lead']:g} s)")
        elif plan != "road":
            plan = f"{plan} (octagon, j {r['speed_jerk']:.3g} m/s³)"
        ctrl = r["controller"] + (" (mpc.affine_term)" if "mpc.affine_term=true" in r["set"] else "")
        head = f"| {r['case']} | {plan} | {ctrl} | {r['plant']} |"
        if r["status"] == "refused":
            out.append(f"{head} refused: {r['reason'].split(': ', 1)[1]} |" + " — |" * 8)
            continue
        res = "ok" if r["status"] == "ok" else stopped(r)
        out.append(f"{head} {res} | {f3(r['max_abs_lateral_error'])} | {f3(r['rms_lateral_error'])} | "
                   f"{r['max_abs_beta_deg']:.1f} | {r['v_max_driven']:.2f} | {r['v_plan_max']:.2f} | "
                   f"{_signed(r['v_over_plan_max'], '.2f')} | {r['v_minus_plan_rms']:.2f} | {r['v_limit']:.2f} |")
    return "\n".join(out) + (f"\n\ncircle9: the waypoint circle of R {d['radius']:g} m whose file asks {d['v_file']:g} m/s, "
                             f"the default duration; hairpin: the preset, {d['hairpin_seconds']:g} s. v_plan: the plan at "
                             "the car's own arc length. plan road: the friction circle, no rate bound (the defaults); controller: the paper's "
                             "friction octagon and its jerk 2 dFX_max / m (eq. P11-P12); margin: the named path "
                             "profile hairpin-grip (eq. P16-P17, chosen on this case)." + _lags(d["rows"]))


def _lags(rows: list[dict]) -> str:
    """(P17): the speed loop's first-order lag fitted on the hairpin's controller plan, per controller."""
    fits = [f"{r['controller']} τ = {r['lag_tau']:.2f} s (RMS {r['lag_fit_rms']:.2f} m/s over the first "
            f"{r['lag_fit_until']:.2f} s)" for r in rows if r.get("lag_tau") is not None]
    return (" Speed loop's lag fitted on the hairpin's controller plan up to the first hairpin's full curvature "
            f"(eq. P17): {'; '.join(fits)}.") if fits else ""


def block_sideslip_circle_spiral() -> str:
    """Issue 10's circle30 and spiral cases (benchmarks/sideslip_runs.py --only circle, docs/sideslip-mpc.md)."""
    out = ["| case | controller | status | max abs e_d [m] | RMS e_d [m] | steady e_d [m] | steady β − β_ref [°] | "
           "t of max [s] | max after 5 s [m] |", "|---|---|---|---|---|---|---|---|---|"]
    for r in _load("sideslip_runs.json")["circle_spiral"]:
        ok = r["status"] == "ok"
        status = "ok" if ok else f"{r['status']} at {r['stopped_at']:.2f} s"
        beta = (_signed(r.get("steady_beta_error_deg")) if "steady_beta_error_deg" in r
                else f"(β {_signed(r['steady_sideslip_deg'], '.2f')})") if ok else "—"
        t_max = r.get("t_of_max_abs_lateral_error")
        out.append(f"| {_case_label(r['case'])} | {_controller_label(r['controller'])} | {status} | "
                   f"{f3(r['max_abs_lateral_error'])} | {f3(r['rms_lateral_error'])} | "
                   f"{_signed(r['steady_state_lateral_error']) if ok else '—'} | {beta} | "
                   f"{'' if t_max is None else f'{t_max:.2f}'} | {_signed(r.get('max_abs_lateral_error_after_5s'))} |")
    return "\n".join(out)


def block_sideslip_figure8() -> str:
    """Issue 10's figure-8 and track cases (benchmarks/sideslip_runs.py --only figure8, docs/sideslip-mpc.md)."""
    out = ["| case | controller | status | max abs e_d [m] | RMS e_d [m] | β err [°] | t of max [s] | max after 5 s [m] | "
           "RMS after 5 s [m] |", "|---|---|---|---|---|---|---|---|---|"]
    for r in _load("sideslip_runs.json")["figure8"]:
        ok = r["status"] == "ok"
        head = f"| {_case_label(r['case'])} | {_controller_label(r['controller'])} |"
        if not ok:
            out.append(f"{head} {r['status']} at {r['stopped_at']:.2f} s | — | — | — | | | |")
            continue
        err = r.get("mean_abs_beta_error_outside_reversals_deg")
        out.append(f"{head} ok | {f3(r['max_abs_lateral_error'])} | {f3(r['rms_lateral_error'])} | "
                   f"{'' if err is None else f'{err:.2f}'} | {r['t_of_max_abs_lateral_error']:.2f} | "
                   f"{f3(r['max_abs_lateral_error_after_5s'])} | {f3(r['rms_lateral_error_after_5s'])} |")
    return "\n".join(out)


def block_sideslip_exit() -> str:
    """Drift -> grip on a 30 m circle (benchmarks/sideslip_runs.py --only exit, docs/sideslip-mpc.md)."""
    out = ["| case | controller | status | grip section from [s] | β_ref at 0 from [s] | β from the section's start, max / min [°] | "
           "settled (\\|β\\| < 0.5° to the end) at [s] | max abs e_d [m] |", "|---|---|---|---|---|---|---|---|"]
    for r in _load("sideslip_runs.json")["exit"]:
        status = "ok" if r["status"] == "ok" else f"**{r['status']} at {r['stopped_at']:.2f} s**"
        settled = "—" if r["settled_at_s"] is None else f"{r['settled_at_s']:.1f}"
        out.append(f"| {r['case'].replace('circle exit mu', 'circle R 30 m, μ')} | {_controller_label(r['controller'])} | "
                   f"{status} | {r['exit_s']:.2f} | {r['beta_ref_zero_from_s']:.2f} | {_signed(r['beta_max_after_exit_deg'], '.1f')} / "
                   f"{_signed(r['beta_min_after_exit_deg'], '.1f')} | {settled} | {f3(r['max_abs_lateral_error'])} |")
    return "\n".join(out)


def _friction_rows(label: str, part: dict | None) -> list[str]:
    """Table rows of one case of identification.json (its runs without and with the estimate)."""
    out = []
    for name, r in (part or {}).get("runs", {}).items():
        status = "ok" if r["status"] == "ok" else f"**{r['status']} at {r['stopped_at']:.2f} s**"
        exc = "—" if "mu_excited_share" not in r else f"{100 * r['mu_excited_share']:.1f} %"
        err = ("—" if "mu_error_when_excited_mean" not in r else
               f"{r['mu_error_when_excited_mean']:+.3f} / {r['mu_error_when_excited_max_abs']:.3f}")
        out.append(f"| {label}: {part['case']} | {name} | {status} over {r['duration']:g} s | "
                   f"{f3(r['max_abs_lateral_error'])} | {f3(r['rms_lateral_error'])} | {exc} | {err} | {r['seconds']:.0f} |")
    return out


def block_friction() -> str:
    """Issue 23's road-mu acceptance (benchmarks/identification_runs.py, docs/identification.md)."""
    data = _load("identification.json")
    out = ["| case | estimator | status | max abs e_d [m] | RMS e_d [m] | excited share | estimate − truth when excited, "
           "mean / max abs | wall [s] |", "|---|---|---|---|---|---|---|---|"]
    for label, part in (("wet patch", "wet"), ("one road", "track"), ("dry", "circle")):
        out += _friction_rows(label, data.get(part))
    for u in (data.get("unknown"), data.get("unknown_estimate")):
        if not u:
            continue
        lost = ", ".join(f"μ {mu:g}: {st}" + ("" if t is None else f" at {t:.1f} s")
                         for mu, st, t in u["not_completed"]) or "none"
        out += ["", f"Friction unknown: {u['case']}: **{u['completed']}/{u['draws']} completed "
                f"({100 * u['completed_share']:.1f} %)**; not completed: {lost}; max abs e_d of the completed runs: "
                f"median {f3(u['max_abs_lateral_error_median'])} m, largest {f3(u['max_abs_lateral_error_max'])} m. "
                f"Sweep wall time {u['wall_s']:.0f} s on {u['jobs']} workers ({u['machine']}). Issue 23 asks "
                f"≥ 98 %: **{'met' if u['completed_share'] >= 0.98 else 'not met'}**."]
    ex = [r for r in _load("sideslip_runs.json").get("exit", []) if "estimator friction" in r["controller"]]
    for r in ex:  # the drift-exit study's row with the estimate (benchmarks/sideslip_runs.py --only exit-friction)
        status = "held (ok)" if r["status"] == "ok" else f"**{r['status']} at {r['stopped_at']:.2f} s**"
        how = next((f"profile {p}, " for p in ("cautious", "terminal") if f"profile {p}" in r["controller"]), "")
        out += ["", f"Drift exit of docs/sideslip-mpc.md, {r['case'].replace('circle exit mu', 'circle R 30 m, road μ')}, "
                f"{how}belief 1.0 with the estimate: {status} over 50 s, max abs e_d {f3(r['max_abs_lateral_error'])} m, "
                f"β after the exit {_signed(r['beta_max_after_exit_deg'], '.1f')} / "
                f"{_signed(r['beta_min_after_exit_deg'], '.1f')}°."]
    return "\n".join(out)


def block_windup() -> str:
    """The speed about track-sections' first corner and what held the longitudinal command there (benchmarks/
    identification_runs.py --only windup; docs/identification.md eq. I.34-I.36)."""
    w = _load("identification.json").get("windup")
    if not w:
        return "(not measured: benchmarks/identification_runs.py --only windup)"
    out = [f"{w['case']}:", "", "| road μ | sideslip-mpc | run (16 s) | min e_v in the corner [m/s] | max e_v after it [m/s] | "
           "F_X command at the exit [N] | steps | largest \\|ΔF_X\\| / (dFX_max T) | steps at the F_X rate bound | "
           "largest octagon share | steps on DAQP (F_Y rate bound) | steps at δ_max |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in w["rows"]:
        run = "ok" if r["status"] == "ok" else f"{r['status']} at {r['stopped_at']:.2f} s"
        out.append(f"| {r['mu']:.3f} | {r['controller']} | {run} | {r['e_v_min_corner']:+.2f} | {r['e_v_max_after']:+.2f} | "
                   f"{r['fx_cmd_at_exit']:.0f} | {r['steps']} | {r['rate_share_max']:.2f} | {r['rate_steps']} | "
                   f"{r['octagon_share_max']:.2f} | {r['daqp_steps']} ({r['lateral_rate_steps']}) | {r['steering_limit_steps']} |")
    loops = "; ".join(f"from e_v {s['e_v0']:+g} m/s: overshoot {100 * s['overshoot_share']:.1f} % of it, "
                      f"{s['rate_bound_steps']} steps at the rate bound" for s in w["speed_loop"])
    return "\n".join(out + ["", f"The upper layer alone on a straight (the defaults' MPC on its own model, zero force at the "
                                 f"start, {w['speed_loop'][0]['seconds']:g} s): {loops}."])


def block_excite_recovery() -> str:
    """Issue 23's Recovery acceptance: excite, then identify (benchmarks/excite_runs.py, docs/identification.md)."""
    cases = _load("excite.json")["cases"]
    out = ["| case | T [s] | excite | fitted, method | estimates ± standard error (error against the truth) | "
           "RMS residual [% m g] |", "|---|---|---|---|---|---|"]
    for case, r in cases.items():
        fitted = r.get("kind", "mf") + (" + I_z" if "Iz" in r.get("values", {}) else "") + ", " + r.get("method", "rates")
        if r["status"] == "refused":
            out.append(f"| {case} | {r['T']:g} | — | {fitted} | refused: {r['reason'].replace('|', chr(92) + '|')} | — |")
            continue
        cells = []
        for k, value in r["values"].items():
            cell = f"{k} {value:.6g} ± {r['sd'][k]:.2g}"
            if "relative_error" in r:
                err = f"{100 * r['relative_error'][k]:+.2f} %"
                cell += f" ({err if r['within'][k] else '**' + err + '**'})"
            cells.append(cell)
        out.append(f"| {case} | {r['T']:g} | {r['status']}, {r['duration_s']:g} s | {fitted} | " + "; ".join(cells)
                   + f" | {100 * r['rms_residual_share_mg']:.2f} |")
    truths = [f"{case}: " + ", ".join(f"{k} {v:g}" for k, v in r["truth"].items()) for case, r in cases.items()
              if r.get("truth") and not case.endswith("T0.01")]
    if truths:
        out += ["", "Truths: " + "; ".join(truths) + ". Bounds: B, C, C_alpha and I_z within 3 %, mu within 2 % "
                "(bold: outside). double-track: its shipped .tir, road mu "
                f"{cases['double-track']['road_mu']:g}; no eq. 2 truth exists."]
    d = _load("excite.json").get("drift")
    if d:
        out += ["", f"Drift on what was learned (circle30, double-track, sideslip-mpc β_ref −30°, the double-track "
                f"case's identified belief alone): status {d['status']} over {d['duration']:g} s, RMS e_d "
                f"{f3(d['rms_lateral_error'])} m, max {f3(d['max_abs_lateral_error'])} m, steady e_d "
                f"{d['steady_state_lateral_error']:+.3f} m, steady β − β_ref {d['steady_beta_error_deg']:+.2f}°: "
                f"issue 23's bounds {'met' if d['held'] else '**not met**'}."]
    return "\n".join(out)


def _robustness_cells(name: str):
    """Each Monte Carlo cell of one robustness_*.json: (controller label, estimator label, definition, cell, runs held)."""
    doc = _load(name)
    d = doc["definition"]
    ctrl = d["controller"] + (f", profile `{d['profile']}`" if d.get("profile") else "")
    est = d.get("estimator", "none")
    est += f", profile `{d['estimator_profile']}`" if d.get("estimator_profile") else ""
    for c in doc["cells"]:
        yield ctrl, est, d, c, c["held"]


def _success(ok: int, summary: dict) -> str:
    return f"{ok} ({100 * summary['success_rate']:.1f} %)"


def _check(measured, op: str, bound) -> bool:
    """``measured op bound`` (op "≤", "≥" or "=="); a missing measurement fails."""
    if measured is None or (isinstance(measured, float) and not math.isfinite(measured)):
        return False
    return {"≤": measured <= bound, "≥": measured >= bound, "==": measured == bound}[op]


def _acceptance_row(criterion: str, checks: list[tuple], extra: bool = False) -> str:
    """One row: ``checks`` are (quantity, measured, op, bound, measured text, bound text); the verdict is computed,
    naming the quantities outside their bound. ``extra``: shown beside the criterion, not part of it."""
    bad = [q for q, m, op, b, _, _ in checks if not _check(m, op, b)]
    verdict = "met" if not bad else "**not met**: " + ", ".join(bad)
    names = " / ".join(q for q, *_ in checks)
    return (f"| {criterion}: {names} | {' / '.join(bt for *_, bt in checks)} | "
            f"{' / '.join(mt for *_, mt, _ in checks)} | {f'({verdict})' if extra else verdict} |")


def _le(quantity: str, x, bound: float, unit: str, spec: str) -> tuple:
    """A (quantity, measured, "≤", bound, texts) check, the measurement formatted as ``spec`` (".3f" m, ".2f" deg)."""
    return quantity, x, "≤", bound, ("—" if x is None else f"{x:{spec}}{unit}"), f"≤ {bound:g}{unit}"


def _status(r: dict) -> tuple:
    ok = r["status"] == "ok"
    return "status", r["status"], "==", "ok", "ok" if ok else f"**{r['status']} at {r['stopped_at']:.1f} s**", "ok"

# Issue 10's bounds (double-track plant, controller belief nominal, road mu on the truth).
ACCEPTANCE_CIRCLE = {"steady_beta_deg": 0.2, "rms": 0.08, "max": 0.5, "steady_e_d": 0.01}


ACCEPTANCE_SPIRAL = {"rms": 0.1, "steady_beta_deg": 0.3}


ACCEPTANCE_FIGURE8 = {"laps": 3, "rms": 0.15, "max": 0.6, "beta_outside_reversals_deg": 1.5}


ACCEPTANCE_FIGURE8_TIGHT = {"rms": 0.25}


ACCEPTANCE_TRACK = {"max": 1.0}


ACCEPTANCE_MONTE_CARLO = {"circle30": 200, "figure8": 100, "success_pct": 98.0}
"""Runs at least, by path; and the success rate at least, %."""


ACCEPTANCE_MONTE_CARLO_FILES = ("robustness_sideslip_circle30_kalman-belief.json", "robustness_sideslip_figure8_kalman-belief.json",
                                "robustness_sideslip_circle30_none.json", "robustness_sideslip_figure8_none.json")
"""The configuration that meets issue 10's Monte Carlo (the extended Kalman filter on the belief model), then the same
controller without a filter."""


def block_sideslip_acceptance() -> str:
    """Issue 10's acceptance, criterion by criterion, from sideslip_runs.json, beyond.json and the Monte Carlo JSON."""
    runs = _load("sideslip_runs.json")

    def row(table: str, case: str, controller: str) -> dict:
        return next(r for r in runs[table] if r["case"] == case and r["controller"] == controller)

    out = ["| criterion | bound | measured | verdict |", "|---|---|---|---|"]
    b = ACCEPTANCE_CIRCLE
    for beta in (-20, -30):
        for mu in ("1.0", "0.6"):
            r = row("circle_spiral", f"circle mu {mu}", f"sideslip-mpc beta_ref {beta}")
            out.append(_acceptance_row(f"circle30, β_ref {_signed(beta, 'd')}°, road μ {mu}", [
                _le("steady \\|β − β_ref\\|", abs(r["steady_beta_error_deg"]), b["steady_beta_deg"], "°", ".2f"),
                _le("RMS e_d", r["rms_lateral_error"], b["rms"], " m", ".3f"),
                _le("max \\|e_d\\|", r["max_abs_lateral_error"], b["max"], " m", ".3f"),
                _le("\\|steady e_d\\|", abs(r["steady_state_lateral_error"]), b["steady_e_d"], " m", ".3f")]))
    b = ACCEPTANCE_SPIRAL
    for mu in ("1.0", "0.8"):
        r = row("circle_spiral", f"spiral mu {mu}", "sideslip-mpc beta_ref -30")
        out.append(_acceptance_row(f"spiral, β_ref −30°, road μ {mu}", [
            _status(r), _le("RMS e_d", r["rms_lateral_error"], b["rms"], " m", ".3f"),
            _le("steady \\|β − β_ref\\|", abs(r["steady_beta_error_deg"]), b["steady_beta_deg"], "°", ".2f")]))
    for radius, b in (("20", ACCEPTANCE_FIGURE8), ("17.5", ACCEPTANCE_FIGURE8_TIGHT)):
        for mu in ("1.0", "0.8"):
            r = row("figure8", f"figure8 R {radius} v 9 mu {mu}", "sideslip-mpc profile reversal")
            checks = [_status(r), _le("RMS e_d", r["rms_lateral_error"], b["rms"], " m", ".3f")]
            if radius == "20":
                # a figure-8 lap has two crossings; the run starts at one and its last lap ends at one, so
                # the switches inside the run are 2 * laps - 1; the vehicle's drift must reverse at each
                # (benchmarks/sideslip_runs.py drift_reversals: beta's sign before and after the switch)
                switches = round(2 * r["laps"]) - 1
                checks = [("laps", r["laps"], "≥", b["laps"], f"{r['laps']:g}", f"≥ {b['laps']}"),
                          ("switches the drift reversed at", r["drift_reversals"], "==", switches,
                           f"{r['drift_reversals']} of {r['switches_passed']}", f"every switch ({switches})"), *checks,
                          _le("max \\|e_d\\|", r["max_abs_lateral_error"], b["max"], " m", ".3f"),
                          _le("mean \\|β − β_ref\\| outside 2 s after each reversal",
                              r.get("mean_abs_beta_error_outside_reversals_deg"), b["beta_outside_reversals_deg"], "°", ".2f")]
            out.append(_acceptance_row(f"figure-8 R {radius} m, 9 m/s, profile `reversal`, road μ {mu}", checks))
    b = ACCEPTANCE_TRACK
    r = row("figure8", "track mu 1.0", "sideslip-mpc profile reversal")
    out.append(_acceptance_row("track (grip and drift sections), profile `reversal`, road μ 1.0",
                               [_status(r), _le("max \\|e_d\\|", r["max_abs_lateral_error"], b["max"], " m", ".3f")]))
    for mu in ("1.0", "0.8", "0.6"):  # the same track with a drift profile: grip through the chicane as well
        r = row("figure8", f"track-sections mu {mu}", "sideslip-mpc profile reversal")
        out.append(_acceptance_row(f"track-sections (drift in the corners, grip through the chicane), profile `reversal`, "
                                   f"road μ {mu}{'' if mu == '1.0' else ' (beyond the criterion)'}",
                                   [_status(r), _le("max \\|e_d\\|", r["max_abs_lateral_error"], b["max"], " m", ".3f")],
                                   extra=mu != "1.0"))
    for r in _load("beyond.json")["rows"]:
        if r["path"] == "track" and r["controller"] == "sideslip-mpc" and r["road_mu"] < 1.0:
            out.append(_acceptance_row(f"track, road μ {r['road_mu']:g} (beyond the criterion; beyond.json)",
                                       [_status(r), _le("max \\|e_d\\|", r["max_abs_lateral_error"], b["max"], " m", ".3f")],
                                       extra=True))
    b = ACCEPTANCE_MONTE_CARLO
    for name in ACCEPTANCE_MONTE_CARLO_FILES:
        for ctrl, est, d, c, ok in _robustness_cells(name):
            (mu_lo, mu_hi), (m_lo, m_hi) = c["spread"]["vehicle.mu"], c["spread"]["vehicle.m"]
            filtered = est != "none"
            how = f"with the extended Kalman filter ({est})" if filtered else "**without a filter** (beside the criterion)"
            s = c["summary"]
            out.append(_acceptance_row(
                f"Monte Carlo {d['path'].replace('figure8', 'figure-8')}, {ctrl} {how}, noise {c['noise']} (road μ {mu_lo:.1f}-{mu_hi:.1f}, "
                f"m and I_z ±{100 * (m_hi - m_lo) / (m_hi + m_lo):.0f} %)",
                [("runs", s["runs"], "≥", b[d["path"]], f"{s['runs']}", f"≥ {b[d['path']]}"),
                 ("success", 100 * s["success_rate"], "≥", b["success_pct"], _success(ok, s), f"≥ {b['success_pct']:g} %")],
                extra=not filtered))
    return "\n".join(out)



def block_racing_proxy() -> str:
    """Proxies of issue 22/23's kept-back racing-drift map (benchmarks/racing_proxy.py, docs/paths.md)."""
    d = _load("racing_proxy.json")
    maps = "; ".join(f"seed {m['seed']}: {m['length']:.0f} m, {m['hairpins']} hairpins, {m['drift_corners']} drift "
                     f"corners, v {m['v_min']:.1f}-{m['v_max']:.1f} m/s, file lap {m['lap_time']:.1f} s"
                     for m in d["maps"])
    out = ["| seed | speed | run | result | first lap [s] | max \\|e_d\\| [m] | RMS e_d [m] | worst \\|e_d\\| at: section, "
           "R [m], β_ref [°], β [°], v / v_ref [m/s] |", "|---|---|---|---|---|---|---|---|"]
    for r in sorted(d["rows"], key=lambda r: (r["seed"], r["variant"], r["run"])):
        w = r["worst"]
        where = (f"{w['section']} {w['turn'] or ''}, {w['radius']:.1f}" if w["radius"] else w["section"]) + (
            f", {_fmt(w['beta_ref_deg'], '.1f')}, {w['beta_deg']:.1f}, {w['v']:.1f} / {w['v_ref']:.1f}")
        res = "ok" if r["status"] == "ok" else stopped(r)
        lap = f"{r['lap_time']:.1f}" if r.get("lap_time") else "—"
        out.append(f"| {r['seed']} | {r['variant']} | {r['run']} | {res} | {lap} | {f3(r['max_abs_lateral_error'])} | "
                   f"{f3(r['rms_lateral_error'])} | {where} |")
    return "\n".join(out) + (f"\n\nMaps: {maps}. Double-track plant; the road's μ 1.0 but where the run says 0.8 "
                             "(belief 1.0, estimator friction). Errors and the worst point over the first lap; the result "
                             "over the whole run (a little more than a lap: a stop after a first lap time came after the "
                             "lap). defaults: the file's v as given; hairpin-grip: "
                             "path.speed = \"auto\" under the named waypoints profile (P11-P18); "
                             f"{d['before_label']}: the same at commit {d['before_commit']}, before (P18).")


def _richardson_cell(r: dict) -> str:
    """Richardson's bias by decimation over the true error per parameter, or the refusal of the decimated log."""
    rich = r["richardson"]
    if "refused" in rich:
        return f"refused: {rich['refused'].split(' (')[0]}"
    return "; ".join(f"{k} {rich['bias'][k] / r['error'][k]:+.2f}" for k in r["truth"])


def _double_track_line(d: dict) -> str:
    """The double-track log's rates fit, its bias, and the prediction fit, per parameter."""
    cells = "; ".join(f"{k} {v:.4g} ± {d['sd'][k]:.2g}, bias {d['bias'][k]:+.2g} → {v - d['bias'][k]:.4g}, "
                      f"prediction {d['prediction'][k]:.4g}" for k, v in d["values"].items())
    return ("The double-track plant's excite log (no eq. 2 truth), rates fit ± Newey-West sd, its bias → θ − b, "
            f"and the prediction fit: {cells}.")


def block_identify_calibration() -> str:
    """identify's error bars against the truth: white-noise (eq. I.40), Newey-West (eq. I.43) and with the rates'
    differencing bias (eq. I.51) on noise-free nominal logs; the bias-corrected estimate and Richardson's by
    decimation beside (benchmarks/excite_runs.py --only calibration, docs/identification.md)."""
    doc = _load("excite_calibration.json")
    out = ["| log (nominal plant, excite, rates fit) | steps, L | abs(error) / uncertainty per parameter: white (I.40) "
           "→ Newey-West (I.43) → with the differencing bias, printed (I.51) | abs(error) of θ − b over the rates' "
           "| Richardson by decimation, (θ_T − θ_2T)/3 over the error |", "|---|---|---|---|---|"]
    for case, r in doc["cases"].items():
        cells = "; ".join(f"{k} {r['z_iid'][k]:.1f} → {r['z'][k]:.2f} → {r['z_total'][k]:.2f}" for k in r["truth"])
        left = "; ".join(f"{k} {abs(r['corrected_error'][k] / r['error'][k]):.2f}" for k in r["truth"])
        how = "" if r["status"] == "ok" else f"; excite {r['status']} at {r['stopped_at']:.1f} s, its log to there"
        out.append(f"| {case} ({r['kind']}{how}) | {r['samples']}, {r['lags']} | {cells} | {left} | "
                   f"{_richardson_cell(r)} |")
    s = doc["summary"]
    z = [s[k] for k in ("z_iid", "z", "z_total")]
    rms, top = " → ".join(f"{x['rms']:.2f}" for x in z), " → ".join(f"{x['max']:.2f}" for x in z)
    within = " → ".join(f"{100 * x['within_2']:.0f} %" for x in z)
    acc = s["acceptance"]
    both = "; ".join(f"{k} {100 * acc['rates'][k]:+.2f} % → {100 * acc['corrected'][k]:+.3f} %" for k in acc["rates"])
    out += ["", f"Over the {s['parameters']} parameters, abs(error) / uncertainty: RMS "
            f"{rms} (white → Newey-West → with the bias; 1 if the errors were "
            f"Gaussian with that uncertainty); the largest {top}; within 2 "
            f"{within} (95 % for a Gaussian). The estimate corrected "
            f"for its bias, θ − b, against the Newey-West sd alone: RMS {s['z_corrected']['rms']:.2f}, the largest "
            f"{s['z_corrected']['max']:.2f}. Issue 23's acceptance case (the first row; bounds: B, C 3 %, μ 2 %), "
            f"error of the rates fit → of θ − b: {both}. The bias took {s['bias_s']:.2f} s of the seven fits' "
            f"{s['fit_s']:.2f} s ({doc['machine']}).", "", _double_track_line(doc["double_track"]) + " Measured by "
            "`python benchmarks/excite_runs.py --only calibration`."]
    return "\n".join(out)


def block_grip_limit() -> str:
    """Issue 22's row 4: the four-wheel grip limit and what the paper's controller does at it
    (benchmarks/grip_limit_runs.py, docs/paths.md eq. G1-G5)."""
    d = _load("grip_limit.json")
    lim = d["limit"]
    out = [f"Closed form (G5), R {d['radius']:g} m: front axle a_y ≤ {lim['a_y_front']:.3f} m/s², rear ≤ "
           f"{lim['a_y_rear']:.3f} m/s²: a_y* = {lim['a_y']:.3f} m/s² = {lim['share_of_mu_g']:.3f} μ g "
           f"({lim['limiting_axle']} axle), v* = {lim['v']:.2f} m/s against √(μ g R) = {lim['v_mu_g']:.2f} m/s. "
           "The plant's own steady corner (bisection on its steady state): "
           + "; ".join(f"β {_signed(s['beta_deg'], 'g')}°: v ≤ {s['v']:.2f} m/s (a_y {s['a_y']:.2f} m/s²)" for s in d["solved"])
           + ".", "",
           "| plan (path.speed_mu) | plant | start | result | max\\|e_d\\| [m] | max \\|β\\| [°] | top speed [m/s] | "
           "plan's top [m/s] | last 5 s: e_d [m] | β [°] | δ_r [°] | \\|β\\| ≥ 20° at [s] | max \\|e_d\\| at [s] | β then [°] |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = [(r["plan_mu"], r["plant"], "plan's corner (P5, P15)", r) for r in d["runs"]]
    s = d["settled"]
    rows.append((s["set"][-1].split("=")[1], "double-track", f"truth's steady corner (δ_f {_signed(s['start_delta_f_deg'], '.1f')}°, "
                 f"δ_r {_signed(s['start_delta_r_deg'], '.1f')}°)", s))
    for plan, plant, start, r in rows:
        res = "ok" if r["status"] == "ok" else stopped(r)
        top = f"{r['v_plan_max']:.2f}" if "v_plan_max" in r else f"{s['v0']:.2f}"
        out.append(f"| {plan} | {plant} | {start} | {res} | {f3(r['max_abs_lateral_error'])} | "
                   f"{r['max_abs_beta_deg']:.1f} | {r['v_max_driven']:.2f} | {top} | {_signed(r['late_e_d'], '.2f')} | "
                   f"{_signed(r['late_beta_deg'], '.1f')} | {_signed(r['late_delta_r_deg'], '.1f')} | "
                   f"{_fmt(r.get('t_beta_entry'), '.2f')} | {r['t_max_abs_e_d']:.2f} | {_signed(r['beta_at_max_abs_e_d_deg'], '.1f')} |")
    out += ["", "| option tried (not offered for row 4) | plan (path.speed_mu) | result | max \\|e_d\\| [m] | max \\|β\\| [°] | "
            "\\|β\\| ≥ 20° at [s] | last 5 s: β [°] | δ_r [°] |", "|---|---|---|---|---|---|---|---|"]
    out += [f"| {r['option']} | {r['plan_mu']} | {'ok' if r['status'] == 'ok' else stopped(r)} | "
            f"{f3(r['max_abs_lateral_error'])} | {r['max_abs_beta_deg']:.1f} | {_fmt(r.get('t_beta_entry'), '.2f')} | "
            f"{_signed(r['late_beta_deg'], '.1f') if r['status'] == 'ok' else '—'} | "
            f"{_signed(r['late_delta_r_deg'], '.1f') if r['status'] == 'ok' else '—'} |" for r in d.get("options", [])]
    out += ["", "| drift (β, v) | from | controller's model (eq. 1-2) | plant's steady state |", "|---|---|---|---|"]
    for r in d["drifts"]:
        belief = "exists" if r["belief_exists"] else f"none: {r['belief_reason']}"
        truth = (f"exists (δ_r {_signed(r['truth_delta_r_deg'], '.1f')}°)" if r["truth_exists"]
                 else f"none: {r['truth_reason']}")
        out.append(f"| {_signed(r['beta_deg'], '.1f')}°, {r['v']:.2f} m/s | {r['from']} | {belief} | {truth} |")
    return "\n".join(out) + (f"\n\nThe paper's controller, circle9 (the waypoint circle of R {d['radius']:g} m whose "
                             f"file asks 12 m/s, path.speed = \"auto\"), {d['seconds']:g} s per run (not the path's "
                             "100 s: a shared machine); the four-wheel plan's speed_mu is a_y* / g of (G5), derived "
                             "from the car, not chosen.")


LOAD_TRANSFER_CASES = {
    "hairpin": "hairpin preset, hairpin-grip, 40 s",
    "circle30": "circle30, β_ref −30°",
    "track-mu0.515": "track-sections, road μ 0.515, belief 1.0, estimator friction, 100 s",
    "proxy-1": "racing proxy seed 1, hairpin-grip, one lap",
    "proxy-2": "racing proxy seed 2, hairpin-grip, one lap",
    "proxy-3": "racing proxy seed 3, hairpin-grip, one lap",
    "rc-10 nominal": "rc-10, R 2 m, 2 m/s, β_ref −25°, nominal plant",
    "rc-10 double-track": "rc-10, R 2 m, 2 m/s, β_ref −25°",
}
"""The cases of benchmarks/load_transfer_runs.py as the block names them."""


def block_load_transfer() -> str:
    """sideslip-mpc with and without the belief's longitudinal load transfer (benchmarks/load_transfer_runs.py,
    docs/derivations.md eq. 17.1-17.4)."""
    d = _load("load_transfer.json")
    out = ["| case | belief h_cg [m] | result | max \\|e_d\\| [m] | RMS e_d [m] | max \\|β\\| [°] | steady β − β_ref [°] "
           "| truth: largest wheel \\|F\\| / μF_z, steps past 1 | least rear load: truth / belief [kN] "
           "| command's largest share of its octagon: front / rear "
           "| worst \\|e_d\\| at: section, β [°], v / v_ref [m/s] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["rows"]:
        res = "ok" if r["status"] == "ok" else stopped(r)
        if r.get("lap_time"):
            res += f", lap {r['lap_time']:.1f} s"
        w = r.get("worst")
        where = f"{w['section']}, {w['beta_deg']:.1f}, {w['v']:.1f} / {w['v_ref']:.1f}" if w else "—"
        beta = r.get("steady_beta_error_deg")
        steady = _signed(beta, ".3f") if r["status"] == "ok" and beta is not None else "—"
        util = (f"{r['wheel_util_max']:.2f} ({r['wheel_util_max_at']}), {r['steps_past_friction']} of {r['steps']}"
                if "wheel_util_max" in r else "—")
        loads = (f"{r['rear_load_min_truth'] / 1e3:.3g} / {r['rear_load_min_belief'] / 1e3:.3g}"
                 if "rear_load_min_truth" in r else "—")
        share = (f"{r['octagon_share_max'][0]:.2f} / {r['octagon_share_max'][1]:.2f}" if r.get("octagon_share_max")
                 else "—")
        out.append(f"| {LOAD_TRANSFER_CASES[r['case']]} | {r['h_cg']:g} | {res} | {f3(r['max_abs_lateral_error'])} | "
                   f"{f3(r['rms_lateral_error'])} | {_fmt(r.get('max_abs_beta_deg'), '.1f')} | {steady} | {util} | "
                   f"{loads} | {share} | {where} |")
    return "\n".join(out) + (
        f"\n\nDouble-track plant (its h_cg {d['plant_h_cg']:g} m; the rc-10 preset's {d['rc10_h_cg']:g} m), sideslip-mpc "
        "defaults but for controller.h_cg: 0, the static axle loads (the defaults), or the plant's own (truth and "
        "belief from the same parameters; eq. 17.1-17.4). Wheel utilization and loads over the run, the belief's at "
        "eq. 17.2's a_x of the logged commands, as is the octagon (eq. 12, its own mu; not given under an online "
        "estimate); the proxies' errors and worst point over the first lap (their rows "
        "from benchmarks/racing_proxy.py's drive). Measured by `python benchmarks/load_transfer_runs.py` (then "
        "`--only summary`).")


def block_identify_calibration_read() -> str:
    """The reading of the calibration table, its numbers from the same JSON (benchmarks/excite_runs.py --only
    calibration, docs/identification.md)."""
    doc = _load("excite_calibration.json")
    s, cases = doc["summary"], doc["cases"]
    z = [(abs(r["z"][k]), case) for case, r in cases.items() for k in r["truth"]]
    top, top_case = max(z)
    where = f" on the {top_case}" + (" (its step of 0.05 s is 0.15 s on the paper car's time scale, I.30)"
                                      if top_case == "rc-10" else "")
    left = [(abs(r["corrected_error"][k] / r["error"][k]), case, k) for case, r in cases.items() for k in r["truth"]]
    kept = [x for x, _, _ in left if x < 1]
    worse = "; ".join(f"{k} of the row {case}, whose error is {100 * abs(cases[case]['error'][k] / cases[case]['truth'][k]):.2f} %"
                      for x, case, k in left if x >= 1)
    beyond = 100 * (1 - s["z_total"]["within_2"])
    return (f"Read: the white error was short by up to {s['z_iid']['max']:.0f} times (RMS of |error| / sd "
            f"{s['z_iid']['rms']:.1f}); Newey-West's was still short, {s['z']['rms']:.1f} times in RMS and up to "
            f"{top:.1f} times{where}, since what is left on these logs is not noise (they have none) but the "
            f"differencing bias (I.49). With the bias in quadrature (I.51, what identify prints) the RMS is "
            f"{s['z_total']['rms']:.2f} and no error is beyond {s['z_total']['max']:.1f} of its bar. θ − b leaves "
            f"{100 * min(kept):.0f}-{100 * max(kept):.0f} % of each error (the fourth column"
            + (f"; {worse}, excepted" if worse else "") + "), so on a log of eq. 1 the bar is about the error's size "
            f"rather than a spread around it: a little wide against a Gaussian's (RMS {s['z_total']['rms']:.2f} for 1, "
            + ("none" if beyond == 0 else f"{beyond:.0f} %") + " beyond 2 for 5 %), since the bias, which it counts "
            "in full, is nearly all of the error.\n")


def block_friction_gate() -> str:
    """Where the estimate's gate (I.4) sits on the double-track plant's MF 5.2 curve (computed here, as
    tests/test_friction.py::test_the_gate_is_reached_later_on_a_low_road_than_on_the_belief_s does)."""
    import numpy as np

    from driftlab.config import TireParams
    from driftlab.friction import FrictionParams
    from driftlab.tires.mf52 import MF52
    from driftlab.tires.simple_mf import peak_slip
    from driftlab.tires.tir import load_mf52

    tire, Fz, alphas = TireParams(), 4000.0, np.radians(np.linspace(0.05, 20.0, 800))
    gate = FrictionParams().gate * peak_slip(tire.B_f, tire.C_f)
    peaks = {mu: float(alphas[int(np.argmax(np.abs(MF52(load_mf52(), mu=mu).lateral_curve(alphas, Fz))))])
             for mu in (1.0, 0.5)}
    return (f"The double-track plant's MF 5.2 tyre (shipped `.tir`, F_z {Fz / 1e3:g} kN) peaks at "
            f"{np.degrees(peaks[1.0]):.1f}° at μ 1.0 and {np.degrees(peaks[0.5]):.1f}° at μ 0.5: the gate "
            f"({np.degrees(gate):.2f}°) is {gate / peaks[1.0]:.2f} of the road's peak slip at μ 1.0 and "
            f"{gate / peaks[0.5]:.2f} of it at μ 0.5 (`test_the_gate_is_reached_later_on_a_low_road_than_on_the_belief_s`). "
            "On a low road the gate opens only close to the road's limit.\n")
