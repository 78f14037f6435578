"""Blocks of any car and learning: vehicle presets, rwd-sideslip, the trained policy, the README's headline."""

from __future__ import annotations


from doc_blocks.common import _fmt, _load, f3


def block_vehicles_runs() -> str:
    """Issue 22's closed-loop acceptance for other cars (benchmarks/vehicles_runs.py -> vehicles.json)."""
    d = _load("vehicles.json")
    lines = ["| case | status | RMS e_d [m] | max abs e_d [m] | steady beta - beta_ref [deg] | issue 22's bound | met |",
             "|---|---|---:|---:|---:|---|---|"]
    for r in d["runs"]:
        b = r["bounds"]
        lines.append(f"| {r['case']} | {r['status']} ({r['duration']:g} s) | {_fmt(r['rms_lateral_error'], '.4f')} | "
                     f"{_fmt(r['max_abs_lateral_error'], '.3f')} | {_fmt(r['steady_beta_error_deg'], '.3f')} | "
                     f"RMS <= {b['rms']:g} m, abs <= {b['beta']:g} deg | {'yes' if r['meets'] else 'no'} |")
    return "\n".join(lines) + "\n\nMeasured by `python benchmarks/vehicles_runs.py`.\n"


def block_vehicles_equilibria() -> str:
    """The P1 car's drift equilibria (benchmarks/vehicles_runs.py -> vehicles.json)."""
    d = _load("vehicles.json")
    R, v, beta = d["request"]
    lines = [f"Requested: R {R:g} m, v {v:g} m/s, beta {beta:g} deg.", "",
             "| car | where | beta held [deg] | delta_f [deg] | T_r [N m] | rear on its circle | balance error | "
             "within 1 deg of the request |", "|---|---|---:|---:|---:|---|---:|---|"]
    for e in d["equilibria"]:
        circle = _fmt(e.get("util_r"), ".4f") if "util_r" in e else "-"
        err = f"{e['balance_error']:.1e}" if "balance_error" in e else "-"
        lines.append(f"| {e['case']} | {e['where']} | {_fmt(e['beta_deg'], '.2f')} | {_fmt(e['delta_f_deg'], '.2f')} | "
                     f"{_fmt(e['torque_r'], '.0f')} | {circle} | {err} | {'yes' if e['exists'] else 'no: ' + e['reason']} |")
    return "\n".join(lines) + "\n\nMeasured by `python benchmarks/vehicles_runs.py`.\n"


POLICY_LABELS = {"policy": "`policy` (PPO, trained)", "sideslip-mpc": "`sideslip-mpc`", "paper": "`paper`"}


def block_policy_training() -> str:
    """The PPO training's learning curve in numbers (examples/train_policy.py -> policy_training.json, docs/gym.md)."""
    t = _load("policy_training.json")
    rows, n = t["rows"], len(t["rows"])
    picks = sorted({min(n - 1, round(f * (n - 1))) for f in (0.0, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0)})
    full = next((r for r in rows if r["mean_length"] >= max(x["mean_length"] for x in rows) and
                 set(r["status"]) == {"ok"}), None)
    out = ["| env steps | wall, min | mean return | best return | mean length, s | episodes ended: status |",
           "|---|---|---|---|---|---|"]
    for r in (rows[i] for i in picks):
        status = ", ".join(f"{k} {v}" for k, v in sorted(r["status"].items()))
        out.append(f"| {r['env_steps']:,} | {r['wall_s'] / 60:.1f} | {r['mean_return']:.1f} | {r['max_return']:.1f} | "
                   f"{r['mean_length'] * 0.05:.1f} | {status} |")
    la0, la1 = t["loadavg_start"][0], t["loadavg_end"][0]
    first = (f" The first rollout whose ended episodes all ran the whole 80 s (`ok`): {full['env_steps']:,} env steps, "
             f"{full['wall_s'] / 60:.1f} min." if full else " No rollout had all its ended episodes run the whole 80 s.")
    return ("\n".join(out) + f"\n\n{t['env_steps']:,} env steps in {t['wall_s'] / 60:.1f} min of wall time "
            f"({t['env_steps_per_s']:,.0f} env steps/s with PPO's updates; {t['envs']} envs, torch "
            f"{t['torch_threads']} thread, numba {t['numba_threads']}; `--normalize {t['normalize']}`, "
            f"`--log-std-init {t['log_std_init']}`, seed {t['seed']}) on {t['cpus']} cores shared with other work "
            f"(load average {la0:.1f} at the start, {la1:.1f} at the end).{first} Measured by "
            f"`python examples/train_policy.py --minutes {t['minutes']:g}`.\n")


def block_policy_runs() -> str:
    """The trained policy beside the MPCs on circle30 through driftlab run (benchmarks/policy_runs.py, docs/gym.md)."""
    d = _load("policy_runs.json")
    out = ["| plant | controller | status | max \\|e_d\\| m | RMS \\|e_d\\| m | steady e_d m | steady β deg | steady ω rad/s | "
           "steady v m/s | drift onset s | steady max utilization rear / front | laps (s) | env return (80 s) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["runs"]:
        status = r["status"] if r["status"] == "ok" else f"{r['status']} at {r['stopped_at']:.2f} s"
        laps = ", ".join(f"{x:.2f}" for x in r["lap_times"] or []) or "—"
        ep = r["env_episode"]
        ret = f"{ep['return']:.1f}" + ("" if ep["status"] == "ok" else f" ({ep['status']})") + \
            (f", {ep['clipped']} clipped" if ep["clipped"] else "")
        out.append(f"| {r['plant']} | {POLICY_LABELS.get(r['controller'], r['controller'])} | {status} | {f3(r['max_abs_lateral_error'])} | "
                   f"{f3(r['rms_lateral_error'])} | {f3(r['steady_state_lateral_error'])} | "
                   f"{_fmt(r['steady_sideslip_deg'], '.2f')} | {f3(r['steady_yaw_rate'])} | {f3(r['steady_speed'])} | "
                   f"{_fmt(r['drift_onset_time'], '.2f')} | {_fmt(r['max_util_rear_steady'], '.2f')} / "
                   f"{_fmt(r['max_util_front_steady'], '.2f')} | {laps} | {ret} |".replace("| -", "| −"))
    return ("\n".join(out) + f"\n\nThe policy: `{d['policy']}` ({d['policy_bytes'] / 1e3:.0f} kB). Measured by "
            "`python benchmarks/policy_runs.py` (run folders in benchmarks/rows/policy_runs/).\n")


def block_policy_randomized() -> str:
    """The policy and an MPC on circle30 with randomized truth (benchmarks/policy_runs.py, docs/gym.md)."""
    d = _load("policy_runs.json")["randomized"]
    rng = ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in d["ranges"].items())
    out = ["| controller | held 80 s | lost (μ drawn: status at s) | return, mean of held | max \\|e_d\\| m, worst held | "
           "β last 20 s deg, held |", "|---|---|---|---|---|---|"]
    for name, eps in d["episodes"].items():
        held = [e for e in eps if e["status"] == "ok"]
        lost = "; ".join(f"μ {e['drawn']['mu']:.2f}: {e['status']} at {e['seconds']:.1f}" for e in eps
                         if e["status"] != "ok") or "—"
        betas = [e["beta_last_20s_deg"] for e in held]
        beta = f"{min(betas):.2f} to {max(betas):.2f}".replace("-", "−") if betas else "—"
        ret = f"{sum(e['return'] for e in held) / len(held):.1f}" if held else "—"
        worst = f3(max(e["max_abs_e_d"] for e in held)) if held else "—"
        out.append(f"| {POLICY_LABELS.get(name, name)} | {len(held)} of {len(eps)} | {lost} | {ret} | {worst} | {beta} |")
    n = len(next(iter(d["episodes"].values()), []))
    return ("\n".join(out) + f"\n\n{n} episodes of `Drift-circle30-v0` per controller (episode i seeded i, the same "
            f"roads for both), truth drawn per episode: {rng}; the controller's belief (and the policy's action "
            "scale) nominal. Measured by `python benchmarks/policy_runs.py`.\n")


def block_rwd_sideslip() -> str:
    """Issue 22's RWD acceptance row: the P1 car with rwd-sideslip (benchmarks/rwd_runs.py -> rwd_sideslip.json)."""
    d = _load("rwd_sideslip.json")
    b = d["bounds"]
    lines = [f"R {d['radius']:g} m, scenario.v_ref {d['v_ref']:g} m/s, beta_ref -20 deg, 60 s; issue 22's bound: ok, "
             f"RMS e_d <= {b['rms']:g} m, steady abs(beta - beta_ref) <= {b['beta']:g} deg.", "",
             "| case | status | RMS e_d [m] | max abs e_d [m] | steady e_d [m] | steady beta - beta_ref [deg] | "
             "steady v [m/s] | met |", "|---|---|---:|---:|---:|---:|---:|---|"]
    for r in d["runs"]:
        status = r["status"] if r["stopped_at"] is None else f"{r['status']} at {r['stopped_at']:.1f} s"
        lines.append(f"| {r['case']} | {status} | {_fmt(r['rms_lateral_error'], '.3f')} | "
                     f"{_fmt(r['max_abs_lateral_error'], '.2f')} | {_fmt(r['steady_state_lateral_error'], '.3f')} | "
                     f"{_fmt(r['steady_beta_error_deg'], '.3f')} | {_fmt(r['steady_speed'], '.3f')} | "
                     f"{'yes' if r['meets'] else 'no'} |")
    lines += ["", f"The controller's single-track model's drift on R {d['radius']:g} m, the speed free (eq. 16.1):", "",
              "| beta [deg] | v* [m/s] | delta_f [deg] | F_xr [N] |", "|---:|---:|---:|---:|"]
    lines += [f"| {e['beta_deg']:g} | {e['speed']:.3f} | {e['delta_f_deg']:.2f} | {e['FXr']:.0f} |" for e in d["model_drift"]]
    lines += ["", f"The preset's double-track plant's own drift on R {d['radius']:g} m (wheels fl, fr, rl, rr):", "",
              "| v [m/s] | beta held [deg] | delta_f [deg] | T_r [N m] | wheel utilization | slip ratio |",
              "|---:|---:|---:|---:|---|---|"]
    for e in d["plant_drift"]:
        lines.append(f"| {e['speed']:g} | {e['beta_deg']:.2f} | {e['delta_f_deg']:.2f} | {e['torque_r']:.0f} | "
                     f"{' / '.join(format(u, '.3f') for u in e['wheel_util'])} | "
                     f"{' / '.join(format(k, '.3f') for k in e['kappa'])} |")
    return "\n".join(lines) + "\n\nMeasured by `python benchmarks/rwd_runs.py` (steady: the run's last 20 s before it stopped).\n"


def block_headline_beyond() -> str:
    """README: one measured line per feature beyond the paper, each from its own summary (the docs have the rest)."""
    runs = {(r["plant"], r["controller"]): r for r in _load("policy_runs.json")["runs"]}
    side, pol = runs[("double-track", "sideslip-mpc")], runs[("double-track", "policy")]
    veh = {r["case"]: r for r in _load("vehicles.json")["runs"]}
    rc = veh["rc-10 double-track"]
    ex = _load("excite.json")
    pred = ex["cases"]["nominal-prediction"]
    drift = ex["drift"]
    rwd = next(r for r in _load("rwd_sideslip.json")["runs"] if "acceptance" in r["case"])
    ident = _load("identification.json")
    unk, unk_default = ident["unknown"], ident["unknown_estimate"]
    from driftlab.control.sideslip import PROFILES

    term = _load("terminal_cost.json")["sweep"]["kinds"][PROFILES["terminal"]["mpc.terminal_cost"]]  # the profile's
    rwd_default = next(r for r in _load("rwd_sideslip.json")["runs"] if r["case"] == "double-track, the preset's belief, defaults")
    training = _load("policy_runs.json")["training"]
    worst = max(abs(v) for v in pred["relative_error"].values())
    draws = _load("excite_draws.json")
    held_draws = sum(bool(r.get("drift") and r["drift"]["held"]) for r in draws["rows"])
    met = lambda ok: "met" if ok else "**not met**"  # noqa: E731
    rows = [
        ("drift on demand: `sideslip-mpc`, β_ref −30°, circle30, double-track",
         f"{side['status']}, RMS e_d {f3(side['rms_lateral_error'])} m, max {f3(side['max_abs_lateral_error'])} m, "
         f"steady β {side['steady_sideslip_deg']:.2f}°"),
        (f"a PPO policy trained {training.get('wall_s', 0) / 60:.0f} min on the vector env, run as a controller "
         "(circle30, double-track: a plant it never saw)",
         f"{pol['status']}, RMS e_d {f3(pol['rms_lateral_error'])} m, max {f3(pol['max_abs_lateral_error'])} m, "
         f"steady β {pol['steady_sideslip_deg']:.2f}°"),
        ("a 1/10-scale car (`--vehicle rc-10`), 2 m circle, β_ref −25°, double-track",
         f"{rc['status']}, RMS e_d {1000 * rc['rms_lateral_error']:.1f} mm (bound 30 mm)"),
        ("the belief learned from a log: `excite` then `identify --method prediction`, nominal plant",
         f"every parameter within {100 * worst:.1e} % of the truth"),
        ("drifting on the belief identified on the double-track plant (circle30, β_ref −30°)",
         f"{drift['status']}, RMS e_d {f3(drift['rms_lateral_error'])} m, max {f3(drift['max_abs_lateral_error'])} m: "
         f"issue 23's bounds {met(drift['held'])}"),
        ("the same chain on cars drawn before any run (the .tir's stiffness and peak, road μ, mass and I_z)",
         f"{held_draws} of {len(draws['rows'])} draws drift within issue 23's bounds"),
        (f"road μ unknown: {unk['draws']} draws in [0.5, 1] on track-sections, belief 1.0, `--estimator friction`, "
         "sideslip-mpc profile cautious",
         f"{unk['completed']}/{unk['draws']} completed ({100 * unk['completed_share']:.1f} %; target 98 %: "
         f"{met(unk['completed_share'] >= 0.98)}); under profile terminal {term['completed']}/{term['draws']} "
         f"(max abs e_d at most {f3(term['max_abs_lateral_error_max'])} m); on sideslip-mpc's defaults "
         f"{unk_default['completed']}/{unk_default['draws']} ({100 * unk_default['completed_share']:.1f} %: "
         f"{met(unk_default['completed_share'] >= 0.98)})"),
        ("a rear-driven car holding its drift: `rwd-sideslip`, Stanford's P1, β_ref −20°, 60 s, double-track "
         "(`--vehicle rwd-sedan --profile entry`: the preset's belief on the plant's wheel loads)",
         f"{rwd['status']}, steady β − β_ref {rwd['steady_beta_error_deg']:.1e}°, RMS e_d "
         f"{f3(rwd['rms_lateral_error'])} m (target 0.3 m: {met(rwd['rms_lateral_error'] <= 0.3)}); on the "
         f"controller's defaults {rwd_default['status']}, RMS e_d {f3(rwd_default['rms_lateral_error'])} m "
         f"({met(rwd_default['rms_lateral_error'] <= 0.3)})"),
    ]
    return "\n".join(["| beyond the paper | measured |", "|---|---|", *(f"| {a} | {b} |" for a, b in rows)])


def _fit_cell(f: dict | None) -> str:
    """One fit: its estimates ± standard error and, where a truth exists, the error against it."""
    if f is None:
        return "—"
    if f["status"] == "refused":
        return "refused: " + f["reason"].replace("|", "\\|")
    cells = []
    for k, value in f["values"].items():
        cell = f"{k} {value:.6g} ± {f['sd'][k]:.2g}"
        if "relative_error" in f:
            cell += f" ({100 * f['relative_error'][k]:+.2f} %)"
        cells.append(cell)
    return "; ".join(cells) + f" (residual {100 * f['rms_residual_share_mg']:.2f} % m g)"


def _drift_cell(d: dict | None) -> str:
    if d is None:
        return "—"
    stop = f" at {d['stopped_at']:.2f} s" if d.get("stopped_at") is not None else ""
    return (f"{d['status']}{stop} ({d['duration']:g} s), RMS {f3(d['rms_lateral_error'])} m, max "
            f"{f3(d['max_abs_lateral_error'])} m, steady e_d {_fmt(d.get('steady_state_lateral_error'), '+.3f')} m, "
            f"steady β − β_ref {_fmt(d.get('steady_beta_error_deg'), '+.3f')}°")


def block_excite_cars() -> str:
    """Issue 23 for issue 22's cars and the paper car on a drawn truth: excite -> identify -> drift
    (benchmarks/excite_runs.py --only cars -> excite_cars.json)."""
    d = _load("excite_cars.json")
    bound_text = {"rms": "RMS ≤ {:g} m", "max": "max ≤ {:g} m", "ss": "abs(ss) ≤ {:g} m", "beta": "abs(β − β_ref) ≤ {:g}°"}
    lines = ["| case | excite | identified (rates: the CLI's default), error against the truth | prediction (nominal) | "
             "drift on the identified belief alone | bounds | met | issue 22's row (the preset's belief) |",
             "|---|---|---|---|---|---|---|---|"]
    for name, r in d["cases"].items():
        stop = f" at {r['excite_stopped_at']:.2f} s" if r.get("excite_stopped_at") is not None else ""
        excite = f"{r['excite_status']}{stop}, {r['excite_duration_s']:.1f} s" + (
            f", profile `{r['profile']}`" if r.get("profile") else "")
        drift = r.get("drift")
        bounds = ", ".join(bound_text[k].format(v) for k, v in (drift or {}).get("bounds", {}).items()) or "—"
        met = "—" if drift is None else ("yes" if drift["held"] else "**no**")
        i22 = r.get("issue22")
        ref = "—" if i22 is None else (f"{i22['status']}, RMS {f3(i22['rms_lateral_error'])} m, max "
                                        f"{f3(i22['max_abs_lateral_error'])} m, steady β − β_ref "
                                        f"{i22['steady_beta_error_deg']:+.3f}°")
        lines.append(f"| {name} | {excite} | {_fit_cell(r['fits'].get('rates'))} | "
                     f"{_fit_cell(r['fits'].get('prediction'))} | {_drift_cell(drift)} | {bounds} | {met} | {ref} |")
    t = d["draw"]["truth"]
    lines += ["", f"The paper car's kept-back truth, drawn once with seed {d['draw']['seed']} before any run "
              f"(`kept_back()`: abs(B) uniform in [8, 16] 1/rad, C in [1.3, 1.9], μ in [0.7, 1.0], m ± 20 % and I_z "
              f"2900 kg m² times the same share (2900: not the paper's 1536.7, a slip of the script kept as drawn: "
              f"the truth's I_z is 2.2 times the paper's)): B_f {t['B_f']:.4f}, C_f {t['C_f']:.4f}, B_r {t['B_r']:.4f}, C_r {t['C_r']:.4f}, "
              f"μ {t['mu']:.4f}, m {t['m']:.1f} kg, I_z {t['Iz']:.1f} kg m²; the belief before identification the "
              "defaults (μ 1, the paper's tyre). On the double-track plant (`plant.tire = \"section\"`: that tyre on "
              "each wheel under its transferred load, with combined slip) the errors are those of the effective "
              "eq. 2 per axle at static loads that the fit finds, not of a recovery. Issue 22's rows: "
              "results/vehicles.json and results/rwd_sideslip.json, the same drift with the preset's (true) belief."]
    return "\n".join(lines) + "\n\nMeasured by `python benchmarks/excite_runs.py --only cars`.\n"


def block_excite_draws() -> str:
    """Issue 23's drift on what was learned over drawn cars on the .tir double-track plant
    (benchmarks/excite_draws.py -> excite_draws.json)."""
    d = _load("excite_draws.json")
    names = {"plant.tire_scale_ky": "LKY scale", "plant.tire_scale_mu_y": "LMUY scale", "vehicle.mu": "road μ",
             "vehicle.m": "m [kg]", "vehicle.Iz": "I_z [kg m²]"}
    keys = list(names)
    lines = ["| draw | " + " | ".join(names[k] for k in keys) + " | identified μ, B_f, C_f, B_r, C_r | drift on it "
             "(circle30, sideslip-mpc, β_ref −30°) | met |", "|---|" + "---:|" * len(keys) + "---|---|---|"]
    for r in d["rows"]:
        fit = r["fits"]["rates"]
        got = (", ".join(f"{fit['values'][k]:.3f}" for k in ("mu", "B_f", "C_f", "B_r", "C_r"))
               if fit["status"] == "identified" else f"refused: {fit['reason']}")
        drift = r.get("drift")
        cell = "—" if drift is None else (f"refused: {drift['reason']}" if drift["status"] == "refused"
                                          else _drift_cell(drift))
        met = "—" if drift is None else ("yes" if drift["held"] else "**no**")
        lines.append(f"| {r['case']} | " + " | ".join(_fmt(r["truth"][k], ".3f" if k.startswith("plant")
                                                               or k == "vehicle.mu" else ".0f") for k in keys)
                     + f" | {got} | {cell} | {met} |")
    held = sum(bool(r.get("drift") and r["drift"]["held"]) for r in d["rows"])
    lines += ["", f"Held within issue 23's bounds: **{held} of {len(d['rows'])}** draws (seed {d['seed']})."]
    return "\n".join(lines) + "\n\nMeasured by `python benchmarks/excite_draws.py`.\n"


def block_estimator_posterior() -> str:
    """The Kalman filter's steady posterior standard deviation over the measured one on a noiseless circle30 drift
    (computed here, about a second: docs/estimator.md, "What it does to the noise")."""
    import math

    import numpy as np
    from robustness import NOISE_LEVELS  # benchmarks/robustness.py: the two noise levels of docs/robustness.md

    from driftlab.config import load_config
    from driftlab.estimators import KalmanFilter, KalmanParams
    from driftlab.signals import BodyForces, Measurement

    R, v, beta, steps = 30.0, 10.0, -0.5, 1500
    out = ["| noise | model | x | y | ψ | β | ω | v |", "|---|---|---|---|---|---|---|---|"]
    for level, noise in NOISE_LEVELS.items():
        cfg = load_config(None, [f"measurement.{k}={x!r}" for k, x in noise.items()])
        veh, sd = cfg.controller.vehicle, np.asarray(cfg.measurement.state_sd, dtype=float)
        for model in ("kinematic", "belief"):
            f = KalmanFilter(cfg.mpc.T, tuple(sd), veh, cfg.mpc.dFX_max, cfg.mpc.dFY_max, KalmanParams(model=model))
            omega, forces = v / R, None
            FY = veh.m * v * omega * math.cos(beta)  # the axle forces that hold the drift in eq. 1
            FX, L = -FY * math.tan(beta), veh.a + veh.b
            for k in range(steps):
                chi = omega * k * cfg.mpc.T
                f.update(Measurement(R * math.sin(chi), R * (1 - math.cos(chi)), chi - beta, beta, omega, v), forces)
                forces = BodyForces(FX / 2, FX / 2, FY * veh.b / L, FY * veh.a / L)
            share = np.sqrt(np.diag(f.P)[:6]) / sd
            out.append(f"| {level} | {model} | " + " | ".join(f"{s:.2f}" for s in share) + " |")
    return "\n".join(out) + (f"\n\nβ {beta:g} rad on R {R:g} m at {v:g} m/s, each filter fed the exact drift and the "
                             f"forces that hold it, P after {steps} steps (x and y at that step's point of the circle: they trade places as "
                             "the heading turns). Computed by `benchmarks/readme_tables.py`.\n")


def block_mutation_score() -> str:
    """The mutation score of batches A and B on main (benchmarks/mutation.py -> mutation.json, docs/testing.md)."""
    d = _load("mutation.json")
    batches = ", ".join(f"batch {k} {b['caught']}/{b['judged']}" for k, b in sorted(d["by_batch"].items()))
    return (f"**{d['caught']} of {d['judged']} mutants caught, {100 * d['score']:.1f} %** ({batches}; measured "
            f"{d['date_utc'][:10]}, Python {d['python']}, `benchmarks/results/mutation.json`).\n")


def _crosscheck() -> dict:
    return _load("commonroad_crosscheck.json")


def _measured_by_crosscheck() -> str:
    v = _crosscheck()["versions"]
    return (f"\n\nMeasured by `python benchmarks/commonroad_crosscheck.py` (commonroad-vehicle-models "
            f"{v['commonroad-vehicle-models']}, numpy {v['numpy']}, scipy {v['scipy']}).\n")


def block_commonroad_st() -> str:
    """ST against driftlab, speed-matched 1 deg step steers (benchmarks/commonroad_crosscheck.py)."""
    out = ["| set, v | ω_ss driftlab / ST / closed form, rad/s | β_ss driftlab / ST / closed form, deg | "
           "max \\|Δω\\| over the trace, % of ω_ss | max \\|Δβ\\|, deg |", "|---|---|---|---|---|"]
    for r in _crosscheck()["st"]:
        out.append(f"| {r['set']}, {r['v']:g} m/s | {' / '.join(f'{x:.6f}' for x in r['omega_ss'])} | "
                   f"{' / '.join(f'{x:.4f}' for x in r['beta_ss_deg'])} | {r['omega_trace_pct']:.2f} | "
                   f"{r['beta_trace_deg']:.4f} |")
    return "\n".join(out) + _measured_by_crosscheck()


STD_LABELS = {"step8deg": ("`step8deg`: 8 deg at 15 m/s, 3 s", "front slip starts past the peak (7.25 deg)"),
              "spin_out": ("`spin_out`: v 12 m/s, β0 -20 deg, ω0 0.8 rad/s, δ -10 deg, 1 s",
                           "rear far past the peak; \\|β\\| grows to {:.0f} deg")}


def block_commonroad_std() -> str:
    """STD against driftlab past the tyre's peak (benchmarks/commonroad_crosscheck.py)."""
    out = ["| case | what the tires see | max \\|Δω\\| | max \\|Δβ\\| | max \\|Δv\\| |", "|---|---|---|---|---|"]
    for r in _crosscheck()["std"]:
        case, sees = STD_LABELS[r["case"]]
        out.append(f"| {case} | {sees.format(r['abs_beta_max_deg'])} | {r['omega']:.1e} rad/s (ω up to "
                   f"{r['omega_max']:.2f}) | {r['beta_deg']:.4f} deg | {r['v']:.1e} m/s |")
    return "\n".join(out) + _measured_by_crosscheck()


def block_commonroad_sensitivity() -> str:
    """What each check catches: driftlab's side 5 % off, CommonRoad at the nominal match (bold: the check fails)."""
    checks = (("ss_yaw_pct", 2.0, "{:+.2g} %"), ("ss_beta_deg", 0.1, "{:+.3f} deg"), ("yaw_trace_pct", 2.0, "{:.2f} %"),
              ("std_omega", 5e-4, "{:.2g}"), ("std_beta_deg", 0.02, "{:.2g} deg"))
    out = ["| driftlab perturbed | ST: ss yaw (tol 2 %) | ST: ss β (tol 0.1 deg) | ST: yaw trace (tol 2 %) | "
           "STD 8 deg step: max \\|Δω\\| (tol 5e-4) | max \\|Δβ\\| (tol 0.02 deg) |", "|---|---|---|---|---|---|"]
    for r in _crosscheck()["sensitivity"]:
        cells = [(f"**{spec.format(r[k])}**" if abs(r[k]) > tol else spec.format(r[k])) for k, tol, spec in checks]
        out.append(f"| {r['change']} | " + " | ".join(cells) + " |")
    return "\n".join(out) + _measured_by_crosscheck()


def block_commonroad_mb() -> str:
    """DoubleTrackPlant against MB, vehicle 2, 1 deg step steers (benchmarks/commonroad_crosscheck.py)."""
    out = ["| v | ω_ss DT / its bicycle | ω_ss MB / its bicycle | DT/MB ratio measured / predicted | β_ss DT / MB, deg |",
           "|---|---|---|---|---|"]
    for r in _crosscheck()["mb"]:
        out.append(f"| {r['v']:g} m/s | {r['dt'][0]:.6f} / {r['dt'][1]:.6f} | {r['mb'][0]:.6f} / {r['mb'][1]:.6f} | "
                   f"{r['ratio'][0]:.4f} / {r['ratio'][1]:.4f} | {r['beta_deg'][0]:.4f} / {r['beta_deg'][1]:.4f} |")
    lower = " and ".join(f"{100 * (1 - 1 / r['ratio'][0]):.1f} %" for r in _crosscheck()["mb"])
    return "\n".join(out) + f"\n\nMB's yaw rate is {lower} lower than DT's." + _measured_by_crosscheck()


def block_commonroad_details(part: str) -> str:
    """One measured sentence of docs/commonroad-crosscheck.md's prose, from commonroad_crosscheck.json."""
    d = _crosscheck()
    if part == "literal":
        x = d["literal"]
        return (f"Measured: driftlab loses {x['speed_loss']:.3f} m/s in 3 s at 15 m/s and 1 deg; the yaw rates differ by "
                f"{x['yaw_pct']:.3f} %, the path curvature ω/v by {x['curvature_pct']:.3f} %.\n")
    if part == "linear":
        (y0, y1), (b0, b1) = d["linear_limit"]["yaw_trace_pct"], d["linear_limit"]["beta_trace_deg"]
        return (f"Measured: the residuals shrink {y0 / y1:.1f}× (yaw trace {y0:.2f} % → {y1:.3f} %) and {b0 / b1:.1f}× "
                f"(β {b0:.4f} → {b1:.5f} deg); at a 2 deg step the yaw trace differs by "
                f"{d['step_2deg_yaw_trace_pct']:.1f} %.\n")
    if part == "wheel":
        w = d["wheel_inertia"]
        return (f"Measured: the 8 deg step loses {w['less_pct']:.1f} % less speed in STD than in driftlab "
                f"({w['speed_loss'][0]:.3f} vs {w['speed_loss'][1]:.3f} m/s); the yaw rate moves by "
                f"{w['yaw_pct_of_peak']:.2f} % of its peak.\n")
    x = d["defects"]
    (lo, hi) = x["st_switch"]
    return (f"Measured on {d['versions']['commonroad-vehicle-models']}: the free-rolling tyre's force at Fz = 5000 N "
            f"{x['free_rolling_fx_5kN']:.0f} N (defect 3); the camber sign's jump at Fz = 4000 N "
            f"{abs(x['camber_jump_4kN']):.0f} N (defect 4); ST's (ψ̈, β̇) ({lo[0]:.0f}, {lo[1]:.0f}) at 0.099 m/s, "
            f"({hi[0]:.0f}, {hi[1]:.0f}) at 0.101 m/s (defect 6). By `python benchmarks/commonroad_crosscheck.py`.\n")
