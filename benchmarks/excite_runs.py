"""Issue 23's Recovery acceptance, measured: ``driftlab excite`` then ``driftlab identify`` (not in the paper).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/excite_runs.py

- ``nominal``: the nominal plant with the issue's truth (tire.B_f -9.0, C_f 1.45, B_r -14.0, C_r 1.70,
  vehicle.mu 0.8), the default manoeuvre (controller kind excite, its defaults), then the fit of
  :func:`driftlab.identify.fit_tyre` on the run folder; bounds: B and C within 3 %, mu within 2 %.
- ``nominal-T0.01``: the same sampled at mpc.T 0.01 s (plant.dt 0.001 s): not an acceptance case, the cause of
  the error at 0.05 s (identify's rates are differences of the log over a step, exact only to O(T^2)).
- ``double-track``: the double-track plant on its shipped .tir (road mu 1.0), the same manoeuvre and fit; no
  B, C truth exists (the plant's tyre is MF 5.2 per wheel with load transfer, not eq. 2): the values are reported
  with their standard errors and the fit's residual.

- ``drift``: then the drift on what was learned (issue 23's second acceptance, its shipped-tyre half): circle30,
  double-track, sideslip-mpc at beta_ref -30 deg with the belief identified in ``double-track`` alone (its
  [controller.vehicle] mu and [controller.tire], the TOML identify writes); bounds: ok, RMS <= 0.08 m,
  max <= 0.5 m, |ss| <= 0.02 m, steady |beta - beta_ref| <= 0.5 deg.

The run folders go to benchmarks/rows/excite_* (untracked); the summary to benchmarks/results/excite.json,
rendered in docs/identification.md (benchmarks/readme_tables.py, block ``excite-recovery``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from driftlab.config import load_config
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
CASES = {
    "nominal": TRUTH_SETS,
    "nominal-T0.01": [*TRUTH_SETS, "mpc.T=0.01", "plant.dt=0.001"],
    "double-track": ['plant.kind="double-track"'],
}


def measure(name: str, sets: list[str]) -> dict:
    cfg = load_config(None, ['controller.kind="excite"', *sets])
    result = run_excite(cfg)
    folder = save_run(ROWS / f"excite_{name}", result, plots=False, overwrite=True)
    log, run_config = read_log(folder)
    fit = fit_tyre(log, run_config.controller.vehicle)
    import tomli_w

    (folder / "belief.toml").write_text(tomli_w.dumps(belief_table(fit)), encoding="utf-8")
    m = result.metrics
    row = {"case": name, "plant": cfg.plant.kind, "status": m["status"], "duration_s": m["duration"],
           "samples": fit.samples, "rms_residual_share_mg": fit.rms_residual, "values": fit.values, "sd": fit.sd}
    row["T"] = cfg.mpc.T
    if name.startswith("nominal"):
        err = {k: fit.values[k] / TRUTH[k] - 1.0 for k in TRUTH}
        row.update(truth=TRUTH, bound=BOUND, relative_error=err,
                   within={k: abs(err[k]) <= BOUND[k] for k in TRUTH})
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


def main() -> int:
    ROWS.mkdir(parents=True, exist_ok=True)
    rows = {name: measure(name, sets) for name, sets in CASES.items()}
    drift = drift_on_learned()
    OUT.write_text(json.dumps({"cases": rows, "drift": drift, "machine": "shared, loaded (8 helpers on 2 cores)"},
                              indent=1) + "\n", encoding="utf-8")
    print("drift", drift)
    for name, r in rows.items():
        print(name, r["status"], {k: round(v, 5) for k, v in r["values"].items()}, r.get("within", ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
