"""Issue 23's Recovery acceptance, measured: ``driftlab excite`` then ``driftlab identify`` (not in the paper).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/excite_runs.py

- ``nominal``: the nominal plant with the issue's truth (tire.B_f -9.0, C_f 1.45, B_r -14.0, C_r 1.70,
  vehicle.mu 0.8), the default manoeuvre (controller kind excite, its defaults), then the fit of
  :func:`driftlab.identify.fit_tyre` on the run folder; bounds: B and C within 3 %, mu within 2 %.
- ``nominal-T0.01``: the same sampled at mpc.T 0.01 s (plant.dt 0.001 s): not an acceptance case, the cause of
  the error at 0.05 s (the default method's rates are differences of the log over a step, exact to O(T^2)); without
  the held drift (sideslip-mpc at T 0.01 s has a horizon of a fifth of its own: it spins the car, measured).
- ``nominal-prediction``: the nominal case fitted by method prediction (I.20), exact whatever the step.
- ``nominal-fiala``: the nominal plant with a Fiala truth unlike [tire]'s defaults (C_alpha_f 150, C_alpha_r
  120 kN/rad, mu 0.7), fitted as kind fiala (mu, C_alpha per axle) by prediction; same bounds.
- ``nominal-Iz``: the issue's truth with the yaw inertia 1.3 x the belief's (3770 kg m^2), I_z fitted too, by
  prediction (the rates' O(T^2) error reaches I_z through omega').
- ``double-track-prediction``: the double-track's log fitted by prediction (reported as measured, refusal
  included).
- ``double-track``: the double-track plant on its shipped .tir (road mu 1.0), the same manoeuvre and fit; no
  B, C truth exists (the plant's tyre is MF 5.2 per wheel with load transfer, not eq. 2): the values are reported
  with their standard errors and the fit's residual.

- ``drift``: then the drift on what was learned (issue 23's second acceptance, its shipped-tyre half): circle30,
  double-track, sideslip-mpc at beta_ref -30 deg with the belief identified in ``double-track`` alone (its
  [controller.vehicle] mu and [controller.tire], the TOML identify writes); bounds: ok, RMS <= 0.08 m,
  max <= 0.5 m, |ss| <= 0.02 m, steady |beta - beta_ref| <= 0.5 deg.

The run folders go to benchmarks/rows/excite_* (untracked); the summary to benchmarks/results/excite.json,
rendered in docs/identification.md (benchmarks/readme_tables.py, block ``excite-recovery``). ``--only cars``: the
chain excite -> identify -> drift for issue 22's cars and the paper car on a drawn tyre and mass
(:func:`measure_cars`, results/excite_cars.json, block ``excite-cars``). ``--only calibration``: the error bars
against the truth on seven noise-free nominal logs (:func:`measure_calibration`, results/excite_calibration.json,
block ``identify-calibration``; an excite log already in benchmarks/rows of the same config is fitted again, not rerun).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from driftlab.config import load_config
from driftlab.errors import DriftlabInputError
from driftlab.excite import run_excite
from driftlab.identify import belief_table, fit_tyre, read_log
from driftlab.results import save_run

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "excite.json"
ROWS = ROOT / "benchmarks" / "rows"
TRUTH = {"mu": 0.8, "B_f": -9.0, "C_f": 1.45, "B_r": -14.0, "C_r": 1.70}
BOUND = {"mu": 0.02, "B_f": 0.03, "C_f": 0.03, "B_r": 0.03, "C_r": 0.03}
"""The issue's bounds, relative."""
TRUTH_SETS = ['plant.kind="nominal"', *(f"tire.{k}={v}" for k, v in TRUTH.items() if k != "mu"),
              f"vehicle.mu={TRUTH['mu']}"]
FIALA = {"mu": 0.7, "C_alpha_f": 150e3, "C_alpha_r": 120e3}
IZ = 1.3 * 2900.0
CASES = {  # name: (--set of the truth, tyre kind fitted, I_z fitted, method, truth, bounds)
    "nominal": (TRUTH_SETS, "mf", False, "rates", TRUTH, BOUND),
    "nominal-T0.01": ([*TRUTH_SETS, "mpc.T=0.01", "plant.dt=0.001", "controller.drift_s=0"], "mf", False, "rates",
                      TRUTH, BOUND),
    "nominal-prediction": (TRUTH_SETS, "mf", False, "prediction", TRUTH, BOUND),
    "nominal-fiala": (['plant.kind="nominal"', 'tire.kind="fiala"', f"tire.C_alpha_f={FIALA['C_alpha_f']}",
                       f"tire.C_alpha_r={FIALA['C_alpha_r']}", f"vehicle.mu={FIALA['mu']}"], "fiala", False,
                      "prediction", FIALA, {"mu": 0.02, "C_alpha_f": 0.03, "C_alpha_r": 0.03}),
    "nominal-Iz": ([*TRUTH_SETS, f"vehicle.Iz={IZ}"], "mf", True, "prediction", {**TRUTH, "Iz": IZ},
                   {**BOUND, "Iz": 0.03}),
    "double-track": (['plant.kind="double-track"'], "mf", False, "rates", None, None),
    "double-track-prediction": (['plant.kind="double-track"'], "mf", False, "prediction", None, None),
}


def measure(name: str, sets: list[str], kind: str, fit_Iz: bool, method: str, truth: dict | None,
            bound: dict | None) -> dict:
    cfg = load_config(None, ['controller.kind="excite"', *sets])
    folder = ROWS / f"excite_{name}"
    earlier = list(CASES)[:list(CASES).index(name)]
    reuse = [c for c in earlier if CASES[c][0] == sets]
    if reuse:  # the same manoeuvre on the same truth, run earlier in this run: fit its log again
        folder = ROWS / f"excite_{reuse[0]}"
        result = None
    else:
        result = run_excite(cfg)
        folder = save_run(folder, result, plots=False, overwrite=True)
    log, run_config = read_log(folder)
    try:
        fit = fit_tyre(log, run_config.controller.vehicle, kind=kind, fit_Iz=fit_Iz, method=method)
    except DriftlabInputError as exc:
        return {"case": name, "plant": cfg.plant.kind, "method": method, "kind": kind, "T": cfg.mpc.T,
                "status": "refused", "reason": str(exc)}
    import tomli_w

    (folder / "belief.toml").write_text(tomli_w.dumps(belief_table(fit)), encoding="utf-8")
    m = result.metrics if result is not None else json.loads((folder / "metrics.json").read_text())
    row = {"case": name, "plant": cfg.plant.kind, "method": method, "status": m["status"], "duration_s": m["duration"],
           "samples": fit.samples, "rms_residual_share_mg": fit.rms_residual, "values": fit.values, "sd": fit.sd}
    row.update(T=cfg.mpc.T, kind=kind, units=fit.units)
    if truth:
        err = {k: fit.values[k] / truth[k] - 1.0 for k in truth}
        row.update(truth=truth, bound=bound, relative_error=err, within={k: abs(err[k]) <= bound[k] for k in truth})
    else:
        row["road_mu"] = cfg.vehicle.mu
    return row


DRIFT = ['plant.kind="double-track"', 'controller.kind="sideslip-mpc"',
         "controller.beta_ref=-30.0"]


def drift_on_learned() -> dict:
    """circle30 under the belief identified from the double-track's excitation (module doc, ``drift``)."""
    from driftlab.paths import table_for
    from driftlab.sim import simulate

    cfg = load_config(ROWS / "excite_double-track" / "belief.toml", DRIFT, parts={"path": table_for("circle30")})
    m = simulate(cfg, prediction_times=()).metrics
    keys = ("status", "duration", "rms_lateral_error", "max_abs_lateral_error", "steady_state_lateral_error",
            "steady_beta_error_deg")
    row = {k: m.get(k) for k in keys}
    row["held"] = bool(m["status"] == "ok" and m["rms_lateral_error"] <= 0.08 and m["max_abs_lateral_error"] <= 0.5
                       and abs(m["steady_state_lateral_error"]) <= 0.02 and abs(m["steady_beta_error_deg"]) <= 0.5)
    return row


# --- issue 22's cars and the paper car on a drawn tyre and mass: excite -> identify -> drift (``--only cars``) ---
CARS_OUT = ROOT / "benchmarks" / "results" / "excite_cars.json"
DRAW_SEED = 2323
"""The seed of the paper car's kept-back truth, drawn once in :func:`kept_back` (written before any result)."""


def kept_back(seed: int = DRAW_SEED) -> dict:
    """The paper car's truth no one here tuned to: eq. 2's |B| per axle uniform in [8, 16] 1/rad (the paper's 11.52
    +- 40 %), C uniform in [1.3, 1.9] (Pacejka's lateral shape factor about 1.3, the paper's 1.62), the road's mu
    uniform in [0.7, 1.0], the mass uniform in +-20 % of the paper's 1600 kg and I_z 2900 kg m^2 times the same share
    (2900 is not the paper's 1536.7: a slip kept as drawn, the truth's yaw inertia 2.2 times the paper's). Seed
    DRAW_SEED (``seed``: another draw of the same law)."""
    rng = np.random.default_rng(seed)
    B_f, B_r = -rng.uniform(8.0, 16.0, 2)
    C_f, C_r = rng.uniform(1.3, 1.9, 2)
    mu, share = rng.uniform(0.7, 1.0), rng.uniform(0.8, 1.2)
    return {"B_f": float(B_f), "C_f": float(C_f), "B_r": float(B_r), "C_r": float(C_r), "mu": float(mu),
            "m": 1600.0 * float(share), "Iz": 2900.0 * float(share)}


def drawn_sets(d: dict) -> tuple[list[str], list[str]]:
    """The --set of a drawn paper-car truth ``d`` (:func:`kept_back`) and of the belief that knows nothing of it (the
    paper's tyre and mu 1)."""
    from driftlab.config import TireParams

    default = TireParams()
    truth = [f"tire.{k}={d[k]}" for k in ("B_f", "C_f", "B_r", "C_r")] + [f"vehicle.{k}={d[k]}" for k in ("mu", "m", "Iz")]
    return truth, ["controller.vehicle.mu=1.0", *(f"controller.tire.{k}={getattr(default, k)}"
                                                  for k in ("B_f", "C_f", "B_r", "C_r"))]


def car_cases() -> dict:
    """name: (excite sets, profile, tyre kind, drift sets, drift bounds, the issue-22 row it is set against)."""
    paper_truth, paper_belief = drawn_sets(kept_back())
    rc, rwd = ['vehicle.preset="rc-10"'], ['vehicle.preset="rwd-sedan"']
    rc_drift = [*rc, 'controller.kind="sideslip-mpc"', "controller.beta_ref=-25", "path.radius=2", "scenario.v_ref=2"]
    from driftlab.control import profile_sets

    rwd_drift = [*rwd, 'controller.kind="rwd-sideslip"', "path.radius=14.23", "scenario.v_ref=8.54",
                 "scenario.duration=60", *profile_sets("rwd-sideslip", "entry")]  # issue 22's acceptance row
    rc_b = {"rms": 0.03, "beta": 1.0}
    rwd_b = {"rms": 0.3, "beta": 1.0}
    paper_b = {"rms": 0.08, "max": 0.5, "ss": 0.02, "beta": 0.5}
    drift30 = ['controller.kind="sideslip-mpc"', "controller.beta_ref=-30", *paper_truth]
    return {
        "rc-10 nominal": ([*rc, 'plant.kind="nominal"'], "limit-pulse", "fiala",
                          [*rc_drift, 'plant.kind="nominal"'], rc_b, ("vehicles.json", "rc-10 nominal")),
        "rc-10 double-track": ([*rc, 'plant.kind="double-track"'], "limit-pulse", "fiala",
                               [*rc_drift, 'plant.kind="double-track"'], rc_b, ("vehicles.json", "rc-10 double-track")),
        "rwd-sedan nominal": ([*rwd, 'plant.kind="nominal"'], None, "fiala", [*rwd_drift, 'plant.kind="nominal"'],
                              rwd_b, ("rwd_sideslip.json", "nominal plant, the preset's belief, profile 'entry'")),
        "rwd-sedan double-track": ([*rwd, 'plant.kind="double-track"'], None, "fiala",
                                   [*rwd_drift, 'plant.kind="double-track"'], rwd_b,
                                   ("rwd_sideslip.json", "double-track (the preset's plant), the preset's belief (its "
                                                         "wheel loads), profile 'entry': issue 22's acceptance")),
        "paper kept-back nominal": (['plant.kind="nominal"', *paper_truth, *paper_belief], None, "mf",
                                    [*drift30, 'plant.kind="nominal"'], paper_b, None),
        "paper kept-back double-track": (['plant.kind="double-track"', 'plant.tire="section"', *paper_truth,
                                          *paper_belief], None, "mf",
                                         [*drift30, 'plant.kind="double-track"', 'plant.tire="section"'], paper_b, None),
    }


def truth_of(cfg, kind: str) -> dict:
    """The values a fit of ``kind`` should find on the nominal plant: the truth's mu and [tire] constants."""
    from driftlab.identify import TYRE_CONSTANTS

    return {"mu": cfg.vehicle.mu, **{c[0]: getattr(cfg.tire, c[0]) for c in TYRE_CONSTANTS[kind]}}


def fit_start(cfg, kind: str):
    """mf: identify's default start (mu 1, [tire]'s defaults); fiala: mu 1 and the preset's C_alpha times 1.5."""
    return None if kind == "mf" else (1.0, 1.5 * cfg.tire.C_alpha_f, 1.5 * cfg.tire.C_alpha_r)


BOUND_KEYS = {"rms": "rms_lateral_error", "max": "max_abs_lateral_error", "ss": "steady_state_lateral_error",
              "beta": "steady_beta_error_deg"}
"""The drift's bounds (absolute values) by short name: the metric each bounds."""


def drift_row(belief: Path, sets: list[str], bounds: dict) -> dict:
    """The drift on the identified belief alone (the TOML identify writes) against ``bounds``."""
    from driftlab.sim import simulate

    try:
        cfg = load_config(belief, sets)
    except DriftlabInputError as exc:  # a belief the config refuses is a result, not a crash
        return {"status": "refused", "reason": str(exc), "bounds": bounds, "held": False}
    m = simulate(cfg, prediction_times=()).metrics
    keys = ("status", "stopped_at", "duration", "rms_lateral_error", "max_abs_lateral_error",
            "steady_state_lateral_error", "steady_beta_error_deg")
    row = {k: m.get(k) for k in keys}
    held = m["status"] == "ok"
    for b, bound in bounds.items():
        value = m.get(BOUND_KEYS[b])
        held = held and value is not None and abs(value) <= bound
    row.update(bounds=bounds, held=bool(held))
    return row


def measure_car(name: str, sets, profile, kind, drift_sets, bounds, issue22) -> dict:
    import tomli_w

    from driftlab.control import profile_sets

    cfg = load_config(None, ['controller.kind="excite"', *sets, *(profile_sets("excite", profile) if profile else [])])
    result = run_excite(cfg)
    folder = save_run(ROWS / f"excite_cars_{name.replace(' ', '_')}", result, plots=False, overwrite=True)
    m = result.metrics
    row = {"case": name, "plant": cfg.plant.kind, "profile": profile, "kind": kind, "excite_status": m["status"],
           "excite_stopped_at": m.get("stopped_at"), "excite_duration_s": m["duration"]}
    log, run_config = read_log(folder)
    if issue22:
        ref = json.loads((ROOT / "benchmarks" / "results" / issue22[0]).read_text())["runs"]
        row["issue22"] = next(r for r in ref if r["case"] == issue22[1])
    fits = {}
    for method in ("rates", "prediction") if cfg.plant.kind == "nominal" else ("rates",):
        try:
            fit = fit_tyre(log, run_config.controller.vehicle, start=fit_start(cfg, kind), kind=kind, method=method)
        except DriftlabInputError as exc:
            fits[method] = {"status": "refused", "reason": str(exc)}
            continue
        f = {"status": "identified", "values": fit.values, "sd": fit.sd, "samples": fit.samples,
             "rms_residual_share_mg": fit.rms_residual}
        if cfg.plant.kind == "nominal" or cfg.plant.params.tire == "section" and kind == "mf":
            truth = truth_of(cfg, kind)
            f["truth"] = truth
            f["relative_error"] = {k: fit.values[k] / truth[k] - 1.0 for k in truth}
        fits[method] = f
        if method == "rates":
            (folder / "belief.toml").write_text(tomli_w.dumps(belief_table(fit)), encoding="utf-8")
    row["fits"] = fits
    row["drift"] = (drift_row(folder / "belief.toml", drift_sets, bounds) if fits["rates"]["status"] == "identified"
                    else None)
    return row


def machine_load() -> str:
    """The machine as measured at the end of a part: its cores and 1-min load (the timings' context)."""
    from driftlab.bench import machine_info

    m = machine_info()
    load = m["loadavg_1_5_15"]
    return f"{m['cores']} cores, 1-min load {load[0]:.1f} at the end" if load else f"{m['cores']} cores"


def measure_cars(rows_dir: Path) -> None:
    out = {"draw": {"seed": DRAW_SEED, "truth": kept_back(), "how": kept_back.__doc__.split("\n")[0]}, "cases": {}}
    for name, case in car_cases().items():
        out["cases"][name] = measure_car(name, *case)
        print(name, json.dumps(out["cases"][name], default=str)[:600], file=sys.stderr)
    out["machine"] = machine_load()
    tmp = CARS_OUT.with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    tmp.replace(CARS_OUT)


# --- the error bars against the truth (``--only calibration``): eq. I.40, I.43 and I.51 on noise-free nominal logs ---
CALIBRATION_OUT = ROOT / "benchmarks" / "results" / "excite_calibration.json"
CALIBRATION_SEEDS = (2324, 2325)
"""Two more draws of :func:`kept_back`'s law, drawn for the calibration table before it was run."""


def calibration_cases() -> dict:
    """name: (excite sets, its profile, tyre kind): nominal plants whose truth is eq. 2's or Fiala's, so that every
    fitted value has an error against it."""
    def paper(d):
        return ['plant.kind="nominal"', *(s for part in drawn_sets(d) for s in part)]
    cases = {"paper, issue 23's truth": (TRUTH_SETS, None, "mf"),
             f"paper, kept-back (seed {DRAW_SEED})": (paper(kept_back()), None, "mf")}
    cases.update({f"paper, drawn (seed {s})": (paper(kept_back(s)), None, "mf") for s in CALIBRATION_SEEDS})
    cases["paper, Fiala truth"] = (CASES["nominal-fiala"][0], None, "fiala")
    cases["rc-10"] = (['vehicle.preset="rc-10"', 'plant.kind="nominal"'], "limit-pulse", "fiala")
    cases["rwd-sedan"] = (['vehicle.preset="rwd-sedan"', 'plant.kind="nominal"'], None, "fiala")
    return cases


def excite_log(folder: Path, cfg) -> tuple[Path, dict]:
    """The excite run of ``cfg`` in ``folder`` (its metrics): the one there where its config.toml is ``cfg``'s (the
    manoeuvre is deterministic), else run and saved."""
    if (folder / "config.toml").is_file() and (folder / "metrics.json").is_file() and \
            load_config(folder / "config.toml") == cfg:
        return folder, json.loads((folder / "metrics.json").read_text())
    result = run_excite(cfg)
    return save_run(folder, result, plots=False, overwrite=True), result.metrics


def timed_fit(log, vehicle, **kw):
    """fit_tyre and (its wall time s, the part of it the differencing bias took, s)."""
    import time

    import driftlab.identify_bias as ib

    spent = [0.0]
    inner = ib.differencing_bias

    def clocked(*a):
        t0 = time.perf_counter()
        out = inner(*a)
        spent[0] += time.perf_counter() - t0
        return out
    ib.differencing_bias = clocked
    try:
        t0 = time.perf_counter()
        fit = fit_tyre(log, vehicle, **kw)
        return fit, time.perf_counter() - t0, spent[0]
    finally:
        ib.differencing_bias = inner


def richardson(log, vehicle, fit, start, kind: str) -> dict:
    """The Richardson estimate tried and not kept: the rates fit of the log decimated to every other row (a step of
    2 T, the command of the window's first step held over it) and (theta_T - theta_2T) / 3 per parameter, or the
    one line the decimated log is refused with."""
    try:
        coarse = fit_tyre({c: v[::2] for c, v in log.items()}, vehicle, start=start, kind=kind)
    except DriftlabInputError as exc:
        return {"refused": str(exc)}
    return {"bias": {k: (fit.values[k] - coarse.values[k]) / 3.0 for k in fit.values}}


def calibration_row(name: str, sets, profile, kind: str, index: int) -> dict:
    """One case of :func:`measure_calibration`: excite (or its log), the rates fit, and per parameter its error
    against the truth over the white (I.40), the Newey-West (I.43) and the printed (I.51) uncertainty, the
    error left by the bias correction theta - b, and Richardson's bias by decimation."""
    from driftlab.control import profile_sets

    cfg = load_config(None, ['controller.kind="excite"', *sets, *(profile_sets("excite", profile) if profile else [])])
    folder, m = excite_log(ROWS / f"excite_calibration_{index}", cfg)
    log, run_config = read_log(folder)
    body = run_config.controller.vehicle
    fit, wall, spent = timed_fit(log, body, start=fit_start(cfg, kind), kind=kind)
    truth = truth_of(cfg, kind)
    err = {k: fit.values[k] - truth[k] for k in truth}
    left = {k: err[k] - fit.bias[k] for k in truth}
    return {"status": m["status"], "stopped_at": m.get("stopped_at"), "kind": kind, "samples": fit.samples,
            "lags": fit.lags, "truth": truth, "values": fit.values, "error": err, "sd_iid": fit.sd_iid, "sd": fit.sd,
            "bias": fit.bias, "z_iid": {k: abs(err[k]) / fit.sd_iid[k] for k in truth},
            "z": {k: abs(err[k]) / fit.sd[k] for k in truth},
            "z_total": {k: abs(err[k]) / fit.uncertainty(k) for k in truth},
            "corrected_error": left, "z_corrected": {k: abs(left[k]) / fit.sd[k] for k in truth},
            "richardson": richardson(log, body, fit, fit_start(cfg, kind), kind), "fit_s": wall, "bias_s": spent}


def _z_summary(rows: dict, key: str) -> dict:
    z = np.array([z for r in rows.values() for z in r[key].values()])
    return {"rms": float(np.sqrt(np.mean(z ** 2))), "max": float(z.max()), "within_2": float(np.mean(z <= 2))}


def double_track_bias() -> dict:
    """The double-track plant's excite log (no eq. 2 truth; the one sideslip-mpc drifts on): the rates fit's values,
    standard errors and differencing bias, and the prediction fit's values, to set the bias against the two
    methods' difference there."""
    cfg = load_config(None, ['controller.kind="excite"', *CASES["double-track"][0]])
    folder, _ = excite_log(ROWS / "excite_double-track", cfg)
    log, run_config = read_log(folder)
    rates = fit_tyre(log, run_config.controller.vehicle)
    pred = fit_tyre(log, run_config.controller.vehicle, method="prediction")
    return {"values": rates.values, "sd": rates.sd, "bias": rates.bias, "prediction": pred.values}


def measure_calibration() -> None:
    """Each case (:func:`calibration_row`), then over all parameters the RMS, largest and share within 2 of
    abs(error) / uncertainty for each uncertainty, and issue 23's acceptance case (the first) both ways."""
    rows = {}
    for name, (sets, profile, kind) in calibration_cases().items():
        rows[name] = calibration_row(name, sets, profile, kind, len(rows))
        print(name, {k: (round(rows[name]["z"][k], 2), round(rows[name]["z_total"][k], 2)) for k in rows[name]["truth"]},
              file=sys.stderr)
    summary = {"parameters": sum(len(r["truth"]) for r in rows.values()),
               **{key: _z_summary(rows, key) for key in ("z_iid", "z", "z_total", "z_corrected")},
               "fit_s": sum(r["fit_s"] for r in rows.values()), "bias_s": sum(r["bias_s"] for r in rows.values())}
    first = next(iter(rows.values()))
    summary["acceptance"] = {how: {k: e[k] / first["truth"][k] for k in first["truth"]}
                             for how, e in (("rates", first["error"]), ("corrected", first["corrected_error"]))}
    summary["bound"] = BOUND
    out = {"cases": rows, "summary": summary, "double_track": double_track_bias(),
           "machine": machine_load()}
    tmp = CALIBRATION_OUT.with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    tmp.replace(CALIBRATION_OUT)


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="recovery,cars,calibration",
                    help="recovery (excite.json), cars (excite_cars.json), calibration (excite_calibration.json)")
    parts = set(ap.parse_args(argv).only.split(","))
    ROWS.mkdir(parents=True, exist_ok=True)
    if "recovery" in parts:
        rows = {name: measure(name, *case) for name, case in CASES.items()}
        drift = drift_on_learned()
        OUT.write_text(json.dumps({"cases": rows, "drift": drift, "machine": machine_load()},
                                  indent=1) + "\n", encoding="utf-8")
        print("drift", drift)
        for name, r in rows.items():
            print(name, r["status"], {k: round(v, 5) for k, v in r.get("values", {}).items()},
                  r.get("within", r.get("reason")))
    if "cars" in parts:
        measure_cars(ROWS)
    if "calibration" in parts:
        measure_calibration()
    return 0


if __name__ == "__main__":
    sys.exit(main())
