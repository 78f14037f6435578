"""Blocks of the paper's reproduction: circle30, spiral, ablation, validation, paths, drivetrains, columns."""

from __future__ import annotations


from doc_blocks.common import PLANTS, _load, _signed, f3, run, steady_or_stop, stopped


def block_circle30() -> str:
    from driftlab.paper import CIRCLE30 as P

    n, d = run("circle30", "nominal"), run("circle30", "double-track")
    nn, dn = run("circle30", "nominal", "none"), run("circle30", "double-track", "none")
    rows = [
        ("max abs lateral error [m]", P["max_abs_lateral_error"], f3(n["max_abs_lateral_error"]), f3(d["max_abs_lateral_error"])),
        ("RMS lateral error [m]", P["rms_lateral_error"], f3(n["rms_lateral_error"]), f3(d["rms_lateral_error"])),
        ("steady-state lateral error [m] (mean, last 20 s)", f"{P['steady_state_lateral_error']:+.2f}".replace("-", "−"),
         f3(n["steady_state_lateral_error"]), f3(d["steady_state_lateral_error"])),
        ("sideslip, steady [deg]", f"{P['steady_sideslip_deg_magnitude']:g} (sign opposite to ω)",
         f"{n['steady_sideslip_deg']:.1f}", f"{d['steady_sideslip_deg']:.1f}"),
        ("yaw rate, steady [rad/s]", P["steady_yaw_rate"], f3(n["steady_yaw_rate"]), f3(d["steady_yaw_rate"])),
        ("speed, steady [m/s]", f"{P['speed']:g}", f"{n['steady_speed']:.2f}", f"{d['steady_speed']:.2f}"),
        ("rear axle utilization, max in the last 20 s", f"< {P['max_util_rear_steady_below']}",
         f"{n['max_util_rear_steady']:.2f}", f"{d['max_util_rear_steady']:.2f}"),
        ("rear wheels' utilization (left / right), max in the last 20 s", "—", "— (no wheels)",
         f"{d['max_util_rl_steady']:.2f} / {d['max_util_rr_steady']:.2f}"),
        ("drift onset (β opposite to ω from then on) [s]", f"~{P['drift_onset_time']:g}",
         f"{n['drift_onset_time']:.1f}", f"{d['drift_onset_time']:.1f}" if d["drift_onset_time"] is not None else "—"),
        ("steady-state error without compensation (`--compensation none`) [m]",
         f"≈ {P['steady_state_lateral_error_no_compensation']:g}".replace("-", "−"),
         steady_or_stop(nn, "steady_state_lateral_error"), steady_or_stop(dn, "steady_state_lateral_error")),
        ("QP failures / Newton-Raphson non-converged", "—", f"{n['qp_failures']} / {n['nr_nonconverged']}",
         f"{d['qp_failures']} / {d['nr_nonconverged']}"),
    ]
    out = ["| metric | paper (CarSim) | driftlab, nominal plant | driftlab, double-track plant |", "|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | {e} |" for a, b, c, e in rows]
    return "\n".join(out)


def block_spiral() -> str:
    out = ["| metric | paper | driftlab, nominal | driftlab, double-track |", "|---|---|---|---|"]
    ms = [run("spiral", p) for p in PLANTS]

    def status(m):
        if m["status"] != "ok":
            return f"**{stopped(m)}**"
        held = "sustained drift" if m.get("held_drift_from_20s") else "no sustained drift"
        return f"ok: {held}, \\|β\\| ≥ {m['min_abs_beta_deg_from_20s']:.1f}° from 20 s on"

    out.append("| status | sustained drift | " + " | ".join(status(m) for m in ms) + " |")
    out.append("| max abs lateral error [m] | \"minor deviations\" | " + " | ".join(
        f3(m["max_abs_lateral_error"]) + ("" if m["status"] == "ok" else " (until the stop)") for m in ms) + " |")
    out.append("| sideslip / yaw rate, last 20 s | — | " + " | ".join(
        f"{m['steady_sideslip_deg']:.1f}° / {m['steady_yaw_rate']:.3f} rad/s" if m["status"] == "ok" else "—" for m in ms) + " |")
    out.append("| rear axle utilization, max in the last 20 s | — | " + " | ".join(
        f"{m['max_util_rear_steady']:.2f}" if m["status"] == "ok" else "—" for m in ms) + " |")
    return "\n".join(out)


def block_ablation() -> str:
    out = ["| compensation | nominal: steady e_d, β | double-track: steady e_d, β |", "|---|---|---|"]
    for mode in ("none", "direct", "filtered"):
        cells = []
        for p in PLANTS:
            m = run("circle30", p, mode)
            if m["status"] != "ok":
                cells.append(stopped(m))
            else:
                drift = "drifts" if m["steady_opposite_sign_fraction"] > 0.99 else "no drift"
                cells.append(f"{m['steady_state_lateral_error']:.3f} m, {m['steady_sideslip_deg']:+.1f}° ({drift})")
        out.append(f"| {mode}{' (paper)' if mode == 'filtered' else ''} | {cells[0]} | {cells[1]} |")
    return "\n".join(out)


def block_validation() -> str:
    from driftlab.config import load_config
    from driftlab.experiments.validation import validate_model
    from driftlab.paper import MODEL_VALIDATION as P

    v = validate_model(load_config())
    r = v["forces_replay"]
    out = ["| state | RMSE paper | RMSE eq. 1-3, same inputs | RMSE eq. 1, plant forces | max paper | max eq. 1-3 | max eq. 1, forces |",
           "|---|---|---|---|---|---|---|"]
    for key, label in (("beta_deg", "sideslip [deg]"), ("omega", "yaw rate [rad/s]"), ("v", "speed [m/s]")):
        out.append(f"| {label} | {P[key]['rmse']:g} | {v[key]['rmse']:.3f} | {r[key]['rmse']:.3f} | "
                   f"{P[key]['max_error']:g} | {v[key]['max_error']:.3f} | {r[key]['max_error']:.3f} |")
    return "\n".join(out)


PATH_CASES = (
    ("circle, R 20 m", {"kind": "circle", "radius": 20.0}),
    ("circle, R 30 m (circle30)", "circle30"),
    ("circle, R 40 m", {"kind": "circle", "radius": 40.0}),
    ("figure-8, R 20 m (`figure8`)", "figure8"),
    ("sample track (`track`, driftlab/data/track.csv)", "track"),
)


def block_paths() -> str:
    """The paper's controller, unchanged, on other paths (issue 9); beside it with curvature preview on."""
    out = ["| path | plant | status | max \\|e_d\\| [m] | RMS e_d [m] | laps completed | notes | with preview "
           "(`controller.preview = true`): status, max / RMS [m] |", "|---|---|---|---|---|---|---|---|"]
    for label, path in PATH_CASES:
        for plant in PLANTS:
            m = run(path, plant)
            pv = run(path, plant, sets=("controller.preview=true",))
            preview = ("ok" if pv["status"] == "ok" else f"**{stopped(pv)}**") + \
                f", {f3(pv['max_abs_lateral_error'])} / {f3(pv['rms_lateral_error'])}"
            status = "ok" if m["status"] == "ok" else f"**{stopped(m)}**"
            notes = []
            if m.get("lap_times"):
                notes.append("lap times " + ", ".join(f"{t:.1f}" for t in m["lap_times"]) + " s")
            if m.get("straight_max_abs_lateral_error") is not None:
                notes.append(f"max \\|e_d\\| on straights {m['straight_max_abs_lateral_error']:.2f} m, "
                             f"in curves {m['curve_max_abs_lateral_error']:.2f} m")
            out.append(f"| {label} | {plant} | {status} | {f3(m['max_abs_lateral_error'])} | {f3(m['rms_lateral_error'])} | "
                       f"{m.get('laps_completed', '—')} | {'; '.join(notes)} | {preview} |")
    return "\n".join(out)


PATHS_RUN_LABELS = {"circle30": "circle30 (paper)", "spiral": "spiral (paper)", "circle20": "circle R 20",
                    "circle40": "circle R 40", "figure8": "figure8 R 20", "track": "track"}


def block_paths_runs() -> str:
    """The paper's controller on every path kind, both plants (benchmarks/paths_runs.py, docs/paths.md)."""
    out = ["| path | plant | status | max \\|e_d\\| m | RMS \\|e_d\\| m | β last 20 s, deg | laps (s) |",
           "|---|---|---|---|---|---|---|"]
    for r in _load("paths_runs.json")["runs"]:
        status = "ok" if r["status"] == "ok" else f"{r['status']} at {r['stopped_at']:.2f} s (s = {r['stopped_where']['s']:.1f} m)"
        laps = ", ".join(f"{t:.2f}" for t in r["lap_times"]) if r["status"] == "ok" and r["lap_times"] else "—"
        out.append(f"| {PATHS_RUN_LABELS.get(r['run'], r['run'])} | {r['plant']} | {status} | {f3(r['max_abs_lateral_error'])} | "
                   f"{f3(r['rms_lateral_error'])} | {r['steady_sideslip_deg']:.2f} | {laps} |".replace("| -", "| −"))
    return "\n".join(out)


def block_saturation_handling() -> str:
    """The paper controller's handlings of a saturated steering axle (benchmarks/sideslip_runs.py --only paper4)."""
    from driftlab.paper import CIRCLE30_BOUNDS as BOUNDS

    rows = _load("sideslip_runs.json")["paper_saturation"]
    cases = list(dict.fromkeys(r["case"] for r in rows))
    labels = {"mpc.anti_windup": "`mpc.anti_windup`", "saturation delivered-lateral": '`saturation = "delivered-lateral"`',
              "delivered-lateral + anti_windup": "both", "saturation projected": '`saturation = "projected"`'}
    out = ["| handling | " + " | ".join(c + (" max / RMS / ss [m]" if i == 0 else "") for i, c in enumerate(cases)) + " |",
           "|---|" + "---|" * len(cases)]
    for handling in dict.fromkeys(r["handling"] for r in rows):
        cells = []
        for case in cases:
            r = next(x for x in rows if x["handling"] == handling and x["case"] == case)
            if r["status"] != "ok":
                cells.append(f"{r['status']} at {r['stopped_at']:.2f} s")
                continue
            rms = f"{r['rms_lateral_error']:.3f}"
            if case == "circle30 nominal" and r["rms_lateral_error"] > BOUNDS["rms_lateral_error"]:
                rms = f"**{rms}**"  # outside the paper's bound
            cells.append(f"{'ok, ' if case.startswith('spiral') else ''}{r['max_abs_lateral_error']:.3f} / {rms} / "
                         f"{r['steady_state_lateral_error']:.3f}")
        out.append(f"| {labels.get(handling, handling)} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def block_lp_tau() -> str:
    """The paper's controller against mpc.lp_tau on the nominal plant, with each handling of a saturated steering
    axle (benchmarks/lp_tau_sensitivity.py; docs/paper-gaps.md, item 14)."""
    from driftlab.config import MPCParams

    runs = {sat: {(r["lp_tau"], r["path"]): r for r in _load(f"lp_tau_nominal_{sat}.json")["rows"]}
            for sat in ("command", "projected")}

    def spiral(r: dict) -> str:
        if r["status"] != "ok":
            return f"**{r['status']} at {r['stopped_at']:.1f} s**"
        return (f"ok, {f3(r['max_abs_lateral_error'])} / {f3(r['rms_lateral_error'])} m, ω {r['steady_yaw_rate']:.3f} rad/s, "
                f"RMS Δω {r['omega_step_rms_steady']:.0e} rad/s")

    out = ["| lp_tau [s] | circle30 max / RMS / steady e_d [m] (both handlings) | spiral, `saturation = \"command\"` | "
           "spiral, `saturation = \"projected\"` (the default) |", "|---|---|---|---|"]
    for tau in sorted({k[0] for k in runs["command"]}):
        c, cp = runs["command"][(tau, "circle30")], runs["projected"][(tau, "circle30")]
        same = all(c[k] == cp[k] for k in ("max_abs_lateral_error", "rms_lateral_error", "steady_state_lateral_error"))
        circle = (f"{f3(c['max_abs_lateral_error'])} / {f3(c['rms_lateral_error'])} / {_signed(c['steady_state_lateral_error'])}"
                  + ("" if same else " (differ)"))
        label = f"**{tau:g}**" if tau == MPCParams.lp_tau else f"{tau:g}"  # bold: driftlab's default
        out.append(f"| {label} | {circle} | {spiral(runs['command'][(tau, 'spiral')])} | "
                   f"{spiral(runs['projected'][(tau, 'spiral')])} |")
    return "\n".join(out)


def block_noise_attribution() -> str:
    """Which noise channel loses the paper's controller at low road mu (benchmarks/noise_attribution.py)."""
    d = _load("noise_attribution_paper.json")
    mu = d["road_mu"]
    out = [f"| noise (high level, one channel changed; {len(mu)} roads, μ {mu[0]:.2f}-{mu[-1]:.2f}) | runs held |", "|---|---|"]
    out += [f"| {name} | {v['ok']} of {v['runs']} |" for name, v in d["variants"].items()]
    return "\n".join(out)


def block_beyond() -> str:
    return _load("beyond.json")["table_markdown"]


def block_drivetrains(only_circle30_dry: bool) -> str:
    """The drivetrain comparison of benchmarks/drivetrains.py (docs/drivetrains.md)."""
    from driftlab.experiments.drivetrains import markdown_table

    rows = _load("drivetrains.json")["rows"]
    if only_circle30_dry:
        rows = [r for r in rows if r["path"] == "circle30" and r["road_mu"] == 1.0]
    return markdown_table(rows)


PAPER_REAR_UTIL_CLAIM = 0.80
"""The paper's claim: the 4WD-4WS vehicle's rear tire utilization stays below 80 % while it drifts."""


def block_drivetrains_claim() -> str:
    """The paper's rear-utilization and tire-wear claims against drivetrains.json: every held run of the 4WD-4WS and
    RWD-FWS cars, rear axle and each rear wheel, and the frictional work (docs/drivetrains.md, section 6)."""
    rows = [r for r in _load("drivetrains.json")["rows"] if r["status"] == "ok" and r["drivetrain"] in ("4wd-4ws", "rwd-fws")]
    out = ["| path | road μ | drivetrain | controller | β [°] | rear axle util max | inner rear (rl) util max, s saturated | "
           "outer rear (rr) util max | work front / rear [kJ/lap] |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        a, w = r["axles"], r["wheels"]
        mark = lambda u: f"**{u:.2f}**" if u >= PAPER_REAR_UTIL_CLAIM else f"{u:.2f}"  # noqa: E731 - bold: the claim fails
        out.append(f"| {r['path']} | {r['road_mu']:g} | {r['drivetrain']} | {r['controller']} | "
                   f"{_signed(r['steady_sideslip_deg'], '.1f')} | {mark(a['rear']['util_max'])} | "
                   f"{mark(w['rl']['util_max'])}, {w['rl']['saturated_s']:.0f} | {mark(w['rr']['util_max'])} | "
                   f"{a['front']['work_kJ_per_lap']:.1f} / {a['rear']['work_kJ_per_lap']:.1f} |")
    return "\n".join(out)


def block_columns() -> str:
    """The loop's columns and every registered kind's declared ones (driftlab.columns.column_rows; docs/columns.md)."""
    from driftlab.columns import column_rows

    lines = ["| column | unit | written by | meaning |", "|---|---|---|---|"]
    lines += [f"| `{name}` | {unit} | {writer} | {meaning} |" for name, unit, writer, meaning in column_rows()]
    return "\n".join(lines)


def block_rwd_drift_equilibria() -> str:
    """Where the rwd-drift model has a drift equilibrium on the 30 m circle (benchmarks/drivetrains.py's scan;
    docs/drivetrains.md section 3). F_xr is the rear drive command, torque / r (docs/derivations.md eq. 16.12)."""
    out = ["| road mu | v [m/s] | a_y / (mu g) | drift equilibrium: beta, delta, F_xr |", "|---|---|---|---|"]
    for e in _load("drivetrains.json")["rwd_drift_equilibria_circle30"]:
        q = e["equilibrium"]
        cell = "none" if q is None else f"{q['beta_deg']:.1f}°, {q['delta_deg']:.1f}°, {q['FXr_N']:.0f} N"
        out.append(f"| {e['mu']:g} | {e['v']:g} | {e['lateral_accel_g'] / e['mu']:.2f} | {cell} |")
    return "\n".join(out)


def block_rwd_drift_runs() -> str:
    """rwd-drift run at each equilibrium of its model's scan (benchmarks/drivetrains.py; docs/drivetrains.md
    section 5)."""
    out = ["| road mu | v [m/s] | status | max e_d [m] | beta, mean of the run [deg] | rear axle util max |",
           "|---|---|---|---|---|---|"]
    for r in _load("drivetrains.json")["rwd_drift_where_an_equilibrium_exists"]:
        stop = f" at {r['stopped_at']:.1f} s" if r["stopped_at"] is not None else ""
        out.append(f"| {r['road_mu']:g} | {r['v_ref']:g} | {r['status']}{stop} | {r['max_abs_lateral_error']:.2f} | "
                   f"{r['steady_sideslip_deg']:.1f} | {r['axles']['rear']['util_max']:.2f} |")
    return "\n".join(out)


def _deg(x: float, fmt: str) -> str:
    return f"{x:{fmt}}".replace("-", "−")


def block_sideslip_equilibrium(plant: bool) -> str:
    """The drift equilibria of docs/sideslip-mpc.md, sentences from sideslip_runs.json's ``equilibrium``
    (benchmarks/sideslip_runs.py --only equilibrium): the controller model's band on the 30 m circle at 10 m/s,
    the refused β −40° and the spiral's tightest point; or (``plant``) the double-track plant's points at R 30 m, 10 m/s."""
    eq = _load("sideslip_runs.json")["equilibrium"]
    if plant:
        dt = {p["beta_deg"]: p for p in eq["double_track_points"] if (p["radius"], p["speed"]) == (30.0, 10.0)}
        a, b, c, d = dt[-20.0], dt[-30.0], dt[-33.0], dt[-34.0]
        assert a["exists"] and b["exists"] and c["exists"] and not d["exists"]
        return (f"Measured at R 30 m, 10 m/s: β −20° and −30° exist (δ_r {_deg(a['delta_r_deg'], '.1f')}°, "
                f"{_deg(b['delta_r_deg'], '.1f')}°); β −33° exists only\nwith the front braking (share "
                f"{_deg(c['split'], 'g')}, δ_r {_deg(c['delta_r_deg'], '.2f')}°); β −34° needs δ_r "
                f"{_deg(d['delta_r_deg'], '.1f')}° and has none.")
    i, j = eq["radii"].index(30.0), eq["speeds"].index(10.0)
    pts = {(p["radius"], p["speed"], p["beta_deg"]): p for p in eq["points"]}
    no, sp = pts[(30.0, 10.0, -40.0)], pts[(18.0, 10.0, -30.0)]
    assert not no["exists"] and sp["exists"]
    return (f"On the defaults (belief μ 1.0, 1° steps) the 30 m circle at 10 m/s holds β from "
            f"{_deg(eq['beta_min_deg'][i][j], '.0f')}° to {_deg(eq['beta_max_deg'][i][j], '.0f')}°;\n"
            f"β −40° has none (\"{no['reason'].replace('+-', '±')}\"). The spiral's R 18 m at 10 m/s with a\n"
            f"belief of μ 0.6 and β −30° exists, with {100 * sp['octagon_util_f']:.1f} % (front) and "
            f"{100 * sp['octagon_util_r']:.1f} % (rear) of the MPC's\nfriction octagon.")


def block_kappa_sq_sign() -> str:
    """circle30 on the nominal plant with the paper's sign of the κ² v_r entry and with the Jacobian's
    (docs/derivations.md section 2): two runs of the default config."""
    p, j = run("circle30", "nominal"), run("circle30", "nominal", sets=('mpc.kappa_sq_sign="jacobian"',))
    assert p["status"] == j["status"] == "ok"
    return (f"On circle30 with the nominal plant the two signs give steady-state e_d "
            f"{_signed(p['steady_state_lateral_error'])} m (paper) and\n{_signed(j['steady_state_lateral_error'])} m "
            f"(Jacobian), and max |e_d| {f3(p['max_abs_lateral_error'])} m and {f3(j['max_abs_lateral_error'])} m "
            f"(measured with `driftlab run circle30\n--set mpc.kappa_sq_sign=jacobian`).")


def block_tire_fit() -> str:
    """eq. 2 fitted to the shipped .tir's pure lateral axle curve at the paper car's static axle loads, the file
    as published (scale 1; docs/double-track.md, "Relation to the paper's B, C"): ``driftlab.tires.fit``."""
    from driftlab.config import load_config
    from driftlab.tires.fit import axle_lateral_curve, fit_simple_tire
    from driftlab.tires.mf52 import MF52

    v = load_config(None, []).vehicle
    L = v.a + v.b
    loads = (("front", v.m * v.g * v.b / L), ("rear", v.m * v.g * v.a / L))
    out = ["| axle load | fitted B | fitted C | fit RMS / max error | paper B, C: RMS / max error | MF peak / (mu Fz) |",
           "|---|---|---|---|---|---|"]
    for name, Fz in loads:
        r = fit_simple_tire(None, Fz)
        out.append(f"| {name} {Fz:.0f} N | {r.B:.2f} | {r.C:.2f} | {r.rms:.0f} N ({100 * r.rms_frac:.1f} %) / "
                   f"{r.max_err:.0f} N ({100 * r.max_frac:.1f} %) | {r.paper_rms:.0f} N ({100 * r.paper_rms_frac:.1f} %) / "
                   f"{r.paper_max_err:.0f} N ({100 * r.paper_max_frac:.1f} %) | {r.peak_ratio:.2f} |")
    tire, h = MF52(None, mu=1.0, shifts=False), 1e-5
    k = []  # the normalised cornering stiffness -dF/dα / Fz at α = 0, central difference
    for _, Fz in loads:
        F = axle_lateral_curve(tire, Fz, (-h, h))
        k.append(float(F[0] - F[1]) / (2 * h) / Fz)
    P = fit_simple_tire(None, loads[0][1])
    out += ["", f"(percentages of mu Fz). The paper's values imply a normalised axle cornering stiffness\n"
            f"B C = {abs(P.paper_B * P.paper_C):.1f} /rad at both axles; this tyre has {k[0]:.1f} /rad (front wheel load) "
            f"and {k[1]:.1f} /rad\n(rear)."]
    return "\n".join(out)


def block_tir_ellipse() -> str:
    """circle30 on the double-track plant with the shipped .tir less its combined-slip lines (the friction ellipse
    of docs/double-track.md) beside the full file: two runs of the default config."""
    import re
    import tempfile
    from pathlib import Path

    from driftlab.tires.tir import shipped_tir_path

    lines = [ln for ln in shipped_tir_path().read_text().splitlines() if not re.match(r"\s*R[BCEHV][XY]\d+\s*=", ln)]
    n = len(shipped_tir_path().read_text().splitlines()) - len(lines)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "no_combined.tir"
        path.write_text("\n".join(lines) + "\n")
        e = dict(run("circle30", "double-track", sets=(f'plant.tir_file="{path}"',)))
    f = run("circle30", "double-track")
    return (f"circle30 on the double-track plant with the shipped file minus its {n} combined-slip lines\n"
            f"(80 s, default config otherwise): status {e['status']}, max |e_d| {f3(e['max_abs_lateral_error'])} m, "
            f"RMS {f3(e['rms_lateral_error'])} m, steady-state\n{f3(e['steady_state_lateral_error'])} m, steady sideslip "
            f"{e['steady_sideslip_deg']:.2f} deg (full PAC2002 file: {f3(f['max_abs_lateral_error'])} / "
            f"{f3(f['rms_lateral_error'])} / {f3(f['steady_state_lateral_error'])} m,\n{f['steady_sideslip_deg']:.2f} deg).")


TRACK_SECTION_NAMES = ("start/finish straight (2nd half)", "corner 1", "straight", "corner 2", "straight after corner 2",
                       "chicane, left", "chicane, right", "chicane, left", "straight after the chicane", "sweeper",
                       "start/finish straight (1st half)")
"""The sample track's sections in driving order (docs/paths.md, "The sample track"), as metrics.sections cuts them."""


def block_paths_figure8() -> str:
    """The paper's controller on the figure-8 (paths_runs.json's sections): the first lobe, the reversal, the stop."""
    runs = {r["plant"]: r for r in _load("paths_runs.json")["runs"] if r["run"] == "figure8"}
    n, d = runs["nominal"], runs["double-track"]
    lobe = [r["sections"][0] for r in (n, d)]
    assert all(s["kind"] == "curve" and s["turn"] == "left" for s in lobe)
    into = [r["stopped_where"]["s"] - r["sections"][0]["s_end"] for r in (n, d)]
    return (f"It holds the first lobe (max |e_d| {lobe[0]['max_abs_lateral_error']:.2f} m nominal, "
            f"{lobe[1]['max_abs_lateral_error']:.2f} m double-track); the reversal\nstarts at the lobe's end "
            f"(s = {lobe[0]['s_end']:.1f} m, t {lobe[0]['t_end']:.2f} s nominal, {lobe[1]['t_end']:.2f} s double-track), "
            f"and the car leaves\nthe path {into[0]:.1f} m (nominal) and {into[1]:.1f} m (double-track) into the right "
            f"lobe ({n['status']} at {n['stopped_at']:.2f} s and {d['stopped_at']:.2f} s).")


def block_paths_track() -> str:
    """The paper's controller on the sample track (paths_runs.json's sections): max |e_d| per section and lap."""
    runs = [r for r in _load("paths_runs.json")["runs"] if r["run"] == "track"]
    cols = [(r, lap) for r in runs for lap in sorted({s["lap"] for s in r["sections"]})]
    out = ["| section | " + " | ".join(f"{r['plant']}, lap {lap}" for r, lap in cols) + " |",
           "|---|" + "---|" * len(cols)]
    for i, name in enumerate(TRACK_SECTION_NAMES):
        cells = []
        for r, lap in cols:
            secs = [s for s in r["sections"] if s["lap"] == lap]
            cells.append(f"{secs[i]['max_abs_lateral_error']:.2f}" if i < len(secs) else "—")
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    stops = []
    for r in runs:
        if r["status"] != "ok":
            last = len([s for s in r["sections"] if s["lap"] == r["sections"][-1]["lap"]]) - 1
            stops.append(f"{r['plant']}: {r['status']} at {r['stopped_at']:.1f} s, s = {r['stopped_where']['s']:.0f} m, "
                         f"in the {TRACK_SECTION_NAMES[last]}")
    out += ["", "Max |e_d| [m] per section; each run's last section is cut where the run ends."
            + "".join(f" {x}." for x in stops)]
    return "\n".join(out)
