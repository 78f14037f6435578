"""The numbers of docs/commonroad-crosscheck.md: benchmarks/results/commonroad_crosscheck.json.

    python benchmarks/commonroad_crosscheck.py [--out benchmarks/results/commonroad_crosscheck.json]

Runs the cases of tests/test_commonroad_crosscheck.py (its own bridge functions, imported, so the numbers are the
test's): the ST step steers speed-matched, the STD large-slip cases, the sensitivity of the checks to a 5 % error
of driftlab's side, and the DoubleTrackPlant against MB. About 10 s; needs the `test` extra (commonroad-vehicle-models).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from importlib import metadata
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import test_commonroad_crosscheck as cc  # noqa: E402  (the test's bridge: one implementation of each run)

SENSITIVITY = {  # driftlab's side perturbed, CommonRoad kept at the nominal match
    "none": lambda veh, tire: (veh, tire),
    "Iz +5 %": lambda veh, tire: (dataclasses.replace(veh, Iz=1.05 * veh.Iz), tire),
    "tire stiffness +5 % (B)": lambda veh, tire: (veh, dataclasses.replace(tire, B_f=1.05 * tire.B_f, B_r=1.05 * tire.B_r)),
    "m +5 %": lambda veh, tire: (dataclasses.replace(veh, m=1.05 * veh.m), tire),
    "front/rear axle loads swapped": lambda veh, tire: (_swapped_loads(veh), tire),
}


def _swapped_loads(veh):
    """The body with its static axle loads exchanged (m g a / L in front), its geometry kept."""
    class Swapped(type(veh)):
        Fz_f = property(lambda s: s.m * s.g * s.a / s.L)
        Fz_r = property(lambda s: s.m * s.g * s.b / s.L)

    return Swapped(**{f.name: getattr(veh, f.name) for f in dataclasses.fields(veh)})


def st_row(veh, tire, cr, v0: float, delta: float) -> dict:
    """A 3 s step steer, ST speed-matched to driftlab; the closed form at the run's final speed (the trace's largest
    difference over the closed form's omega, as the test, and over ST's, the reference of the sensitivity rows)."""
    dl = cc.run_driftlab(veh, tire, v0, delta, 3.0)
    st = cc.run_st(cr, v0, delta, 3.0, accel=(dl["t"], dl["vdot"]))
    om_cf, beta_cf = cc.closed_form(veh, tire, dl["v"][-1], delta)
    return {"omega_ss": [float(dl["omega"][-1]), float(st["omega"][-1]), float(om_cf)],
            "beta_ss_deg": [float(np.degrees(x)) for x in (dl["beta"][-1], st["beta"][-1], beta_cf)],
            "omega_trace_pct": 100 * cc.max_abs(dl["omega"], st["omega"]) / abs(om_cf),
            "omega_trace_pct_of_st": 100 * cc.max_abs(dl["omega"], st["omega"]) / abs(st["omega"][-1]),
            "beta_trace_deg": float(np.degrees(cc.max_abs(dl["beta"], st["beta"])))}


def std_row(veh, tire, cr, v0, delta, beta0=0.0, omega0=0.0, T=3.0) -> dict:
    dl = cc.run_driftlab(veh, tire, v0, delta, T, beta0=beta0, omega0=omega0)
    sd = cc.run_std(cr, v0, delta, T, beta0=beta0, omega0=omega0)
    return {"omega": cc.max_abs(dl["omega"], sd["omega"]), "omega_max": float(np.max(np.abs(dl["omega"]))),
            "beta_deg": float(np.degrees(cc.max_abs(dl["beta"], sd["beta"]))), "v": cc.max_abs(dl["v"], sd["v"]),
            "abs_beta_max_deg": float(np.degrees(np.max(np.abs(dl["beta"]))))}


def mb_row(v0: float) -> dict:
    p = cc.mb_params()
    plant, _ = cc.dt_for_mb(p)
    delta, g, L = cc.DEG, cc.G_CR, p.a + p.b
    dt, mb = cc.run_plant(plant, v0, delta, 3.0), cc.run_mb(p, v0, delta, 3.0)
    om_dt_cf, _ = cc.bicycle_steady(p, dt["v"][-1], delta, p.m * g * p.b / L, p.m * g * p.a / L)
    om_mb_cf, _ = cc.bicycle_steady(p, mb["v"][-1], delta, p.m_s * g * p.b / L + p.m_uf * g,
                                    p.m_s * g * p.a / L + p.m_ur * g)
    return {"v": v0, "dt": [float(dt["omega"][-1]), float(om_dt_cf)], "mb": [float(mb["omega"][-1]), float(om_mb_cf)],
            "ratio": [float(dt["omega"][-1] / mb["omega"][-1]), float(om_dt_cf / om_mb_cf)],
            "beta_deg": [float(np.degrees(dt["beta"][-1])), float(np.degrees(mb["beta"][-1]))]}


def details(veh, tire) -> dict:
    """The prose's numbers: the literal bridge, the near-linear tyre, the 2 deg step, the shipped wheel inertia and
    the defect probes of 3.0.2 (each the case of its test)."""
    dl = cc.run_driftlab(veh, tire, 15.0, cc.DEG, 3.0)
    st = cc.run_st(cc.cr_params(veh, tire), 15.0, cc.DEG, 3.0, accel=None)
    literal = {"speed_loss": float(15.0 - dl["v"][-1]),
               "yaw_pct": 100 * abs(dl["omega"][-1] / st["omega"][-1] - 1),
               "curvature_pct": 100 * abs((dl["omega"][-1] / dl["v"][-1]) / (st["omega"][-1] / st["v"][-1]) - 1)}
    lin_veh = dataclasses.replace(veh, mu=3.0)
    lin_tire = dataclasses.replace(tire, B_f=tire.B_f / 3.0, B_r=tire.B_r / 3.0)
    curved, linear = (st_row(v, tt, cc.cr_params(v, tt), 15.0, cc.DEG) for v, tt in ((veh, tire), (lin_veh, lin_tire)))
    two = st_row(veh, tire, cc.cr_params(veh, tire), 15.0, 2.0 * cc.DEG)
    dl8 = cc.run_driftlab(veh, tire, 15.0, 8.0 * cc.DEG, 3.0)
    sd8 = cc.run_std(cc.cr_params(veh, tire, pacejka=True, wheel_inertia=1.7), 15.0, 8.0 * cc.DEG, 3.0)
    loss_dl, loss_sd = 15.0 - dl8["v"][-1], 15.0 - sd8["v"][-1]
    tp = cc.parameters_vehicle2().tire
    p2 = cc.parameters_vehicle2()
    switch = [cc.vehicle_dynamics_st([0.0, 0.0, 0.02, v, 0.0, 0.3, 0.1], [0.0, 0.0], p2)[5:] for v in (0.099, 0.101)]
    return {"literal": literal,
            "linear_limit": {"yaw_trace_pct": [curved["omega_trace_pct"], linear["omega_trace_pct"]],
                             "beta_trace_deg": [curved["beta_trace_deg"], linear["beta_trace_deg"]]},
            "step_2deg_yaw_trace_pct": two["omega_trace_pct"],
            "wheel_inertia": {"speed_loss": [float(loss_sd), float(loss_dl)], "less_pct": 100 * (loss_dl - loss_sd) / loss_dl,
                              "yaw_pct_of_peak": 100 * cc.max_abs(dl8["omega"], sd8["omega"]) / float(np.max(np.abs(dl8["omega"])))},
            "defects": {"free_rolling_fx_5kN": float(cc.tire_mod.formula_longitudinal(0.0, 0.0, 5000.0, tp)),
                        "camber_jump_4kN": float(cc.tire_mod.formula_lateral(0.0, 1e-9, 4000.0, tp)[0]
                                                 - cc.tire_mod.formula_lateral(0.0, -1e-9, 4000.0, tp)[0]),
                        "st_switch": [[float(x) for x in s] for s in switch]}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "commonroad_crosscheck.json"))
    args = ap.parse_args(argv)
    st = [{"set": s, "v": v, **st_row(*cc.PARAM_SETS[s](), cc.cr_params(*cc.PARAM_SETS[s]()), v, d * cc.DEG)}
          for s, v, d in sorted(cc.ST_CASES, key=lambda c: (c[0] != "driftlab", c[1]))]
    veh, tire = cc.driftlab_defaults()
    std = [{"case": name, **std_row(veh, tire, cc.cr_params(veh, tire, pacejka=True), v0, d * cc.DEG, b * cc.DEG, w, T)}
           for name, v0, d, b, w, T in cc.STD_CASES]
    sens = []
    for name, change in SENSITIVITY.items():
        pv, pt = change(veh, tire)
        s = st_row(pv, pt, cc.cr_params(veh, tire), 15.0, cc.DEG)
        d = std_row(pv, pt, cc.cr_params(veh, tire, pacejka=True), 15.0, 8.0 * cc.DEG)
        sens.append({"change": name, "ss_yaw_pct": 100 * (s["omega_ss"][0] / s["omega_ss"][1] - 1),
                     "ss_beta_deg": s["beta_ss_deg"][0] - s["beta_ss_deg"][1], "yaw_trace_pct": s["omega_trace_pct_of_st"],
                     "std_omega": d["omega"], "std_beta_deg": d["beta_deg"]})
    out = {"versions": {n: metadata.version(n) for n in ("commonroad-vehicle-models", "numpy", "scipy")},
           "st": st, "std": std, "sensitivity": sens, "mb": [mb_row(v) for v in (15.0, 20.0)], **details(veh, tire)}
    from driftlab.results import write_json_atomic

    write_json_atomic(args.out, out)  # never half-written
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
