"""The same drift on 4WD-4WS, 4WD-FWS, RWD-FWS and FWD-FWS cars: tracking, tire utilization, tire wear (issue 14).

Not in the paper, which claims without showing it that on its 4WD-4WS car "the rear tire
utilization remains below 80 %", that on rear-wheel-drive cars "the rear wheels are almost
always saturated during drifting", and that the 4WD-4WS car "experiences lower tire wear".
Each run is on the double-track plant (it has the wheels); the measures (docs/drivetrains.md):

- utilization |F| / (mu F_z) of each wheel (the plant's ``util_*``) and of each axle (``util_f``,
  ``util_r``: the axle's force over its load), mean and maximum over the steady window;
- time at saturation: seconds of the steady window with utilization >= :data:`SATURATED`;
- frictional work of each tire, the integral of |F_x v_sx + F_y v_sy| dt (``pfric_*``), kJ per lap
  of the path's final circle, over the steady window.
"""

from __future__ import annotations

import math

import numpy as np

from driftlab.config import Config, load_config
from driftlab.errors import ConfigError
from driftlab.plants.double_track import WHEELS
from driftlab.sim import STEADY_WINDOW, simulate, steady_mask

SATURATED = 0.95
"""Utilization at and above which a tire (or axle) counts as saturated (issue 14)."""
AXLE_WHEELS = {"front": ("fl", "fr"), "rear": ("rl", "rr")}
AXLE_UTIL = {"front": "util_f", "rear": "util_r"}
PATHS = ("circle30", "spiral")
ROAD_MU = (1.0, 0.8)
SIDESLIP_KIND = "sideslip-mpc"
REFERENCE_CASE = ("4wd-4ws", "paper")
"""The paper's car and controller: the first row, whose steady sideslip the sideslip-mpc rows are asked for."""
CASES = (
    ("4wd-4ws", "paper"),
    ("4wd-4ws", "sideslip-mpc"),
    ("4wd-fws", "paper"),
    ("4wd-fws", "sideslip-mpc"),
    ("rwd-fws", "paper"),
    ("rwd-fws", "sideslip-mpc"),
    ("rwd-fws", "rwd-drift"),
    ("fwd-fws", "paper"),
    ("fwd-fws", "sideslip-mpc"),
)
"""(drivetrain, controller kind) of each row; a kind not registered (the sideslip-mpc before it lands) is skipped."""


def frictional_work(power: np.ndarray, T: float) -> float:
    """Integral of the sampled frictional power (W, one sample per controller step T, held) over the samples, J."""
    return float(np.sum(power) * T)


def tire_use(c: dict[str, np.ndarray], T: float) -> dict:
    """Utilization, time saturated and frictional work per wheel and per axle over the steady window of columns ``c``."""
    w = steady_mask(c["t"], T)
    ds = float(c["s_true"][w][-1] - c["s_true"][w][0]) + float(np.mean(c["v"][w])) * T
    kappa = float(np.mean(np.abs(c["kappa_r"][w]))) if "kappa_r" in c else float("nan")
    lap = 2.0 * math.pi / kappa if kappa > 0 else float("nan")
    laps = ds / lap if ds > 0 else float("nan")
    out: dict = {"window_s": float(np.sum(w) * T), "laps_in_window": laps, "wheels": {}, "axles": {}}
    for wn in WHEELS:
        u = c[f"util_{wn}"][w]
        work = frictional_work(c[f"pfric_{wn}"][w], T)
        out["wheels"][wn] = {"util_mean": float(np.mean(u)), "util_max": float(np.max(u)),
                             "saturated_s": float(np.sum(u >= SATURATED) * T),
                             "work_kJ_per_lap": work / 1e3 / laps}
    for axle, wheels in AXLE_WHEELS.items():
        u = c[AXLE_UTIL[axle]][w]
        out["axles"][axle] = {"util_mean": float(np.mean(u)), "util_max": float(np.max(u)),
                              "saturated_s": float(np.sum(u >= SATURATED) * T),
                              "work_kJ_per_lap": sum(out["wheels"][wn]["work_kJ_per_lap"] for wn in wheels)}
    return out


def case_config(drivetrain: str, kind: str, path: str, mu: float, base: Config | None = None,
                beta_ref: float | None = None, v_ref: float | None = None) -> Config:
    """The run of one row: the double-track plant, the road and the controller's belief at ``mu``;
    ``beta_ref`` (deg), the sideslip-mpc's reference (the 4WD-4WS car's steady sideslip, issue 14);
    ``v_ref`` (m/s), the speed (default: [scenario]'s, 10)."""
    from driftlab.paths import table_for

    sets = ['plant.kind="double-track"', f'vehicle.drivetrain="{drivetrain}"', f"vehicle.mu={mu}",
            f'controller.kind="{kind}"']
    if v_ref is not None:
        sets.append(f"scenario.v_ref={v_ref}")
    if kind == SIDESLIP_KIND and beta_ref is not None:
        sets.append(f"controller.beta_ref={beta_ref:.3f}")
    cfg = load_config(None, sets, parts={"path": table_for(path)})
    if base is not None:  # keep a user's other sections
        cfg = base.replace(vehicle=cfg.vehicle, path=cfg.path, plant=cfg.plant, controller=cfg.controller,
                           scenario=cfg.scenario if v_ref is not None else base.scenario)
    return cfg


def run_case(cfg: Config, duration: float | None = None) -> dict:
    """One row: status (with the cause when the controller refused), path errors, sideslip, tire use."""
    row = {"drivetrain": cfg.vehicle.drivetrain, "controller": cfg.controller.kind, "road_mu": cfg.vehicle.mu,
           "v_ref": cfg.scenario.v_ref}
    if cfg.controller.kind == SIDESLIP_KIND:
        row["beta_ref_deg"] = cfg.controller.params.beta_ref
    try:
        result = simulate(cfg, duration, prediction_times=())
    except ConfigError as exc:  # e.g. no drift equilibrium in the controller's model
        return {**row, "path": cfg.path.kind, "status": "refused", "cause": str(exc).splitlines()[0]}
    m, c = result.metrics, result.columns
    row.update({"path": m["path"], "status": m["status"], "stopped_at": m["stopped_at"],
                "max_abs_lateral_error": m["max_abs_lateral_error"], "rms_lateral_error": m["rms_lateral_error"],
                "steady_sideslip_deg": m["steady_sideslip_deg"], "steady_speed": m["steady_speed"],
                "steady_opposite_sign_fraction": m["steady_opposite_sign_fraction"],
                **tire_use(c, cfg.mpc.T)})
    return row


def available_cases() -> list[tuple[str, str]]:
    from driftlab.control import CONTROLLERS

    return [(d, k) for d, k in CASES if k in CONTROLLERS]


def compare(paths=PATHS, mus=ROAD_MU, cases=None, duration: float | None = None, base: Config | None = None,
            log=None) -> list[dict]:
    """Every row on every path and road mu, one run at a time."""
    rows = []
    for path in paths:
        for mu in mus:
            beta_ref = None  # the 4WD-4WS paper row's steady sideslip, for the sideslip-mpc rows after it
            # (where that row did not hold, the sideslip-mpc's default beta_ref)
            for drivetrain, kind in cases or available_cases():
                row = {**run_case(case_config(drivetrain, kind, path, mu, base, beta_ref), duration), "path": path}
                if (drivetrain, kind) == REFERENCE_CASE and row["status"] == "ok":
                    beta_ref = row["steady_sideslip_deg"]
                rows.append(row)
                if log is not None:
                    log(format_row(row))
    return rows


def format_row(r: dict) -> str:
    """One line of the table."""
    head = f"{r['path']:<9} mu {r['road_mu']:.1f} {r['drivetrain']:<8} {r['controller']:<12} {r['status']:<9}"
    if r["status"] == "refused":
        return f"{head} {r['cause']}"
    a, wh = r["axles"], r["wheels"]
    stop = f" at {r['stopped_at']:.1f} s" if r["stopped_at"] is not None else ""
    return (f"{head}{stop} max|e_d| {r['max_abs_lateral_error']:5.2f} m  RMS {r['rms_lateral_error']:5.2f} m  "
            f"beta {r['steady_sideslip_deg']:6.1f} deg  rear util mean/max {a['rear']['util_mean']:.2f}/{a['rear']['util_max']:.2f} "
            f"(rl {wh['rl']['util_mean']:.2f}/{wh['rl']['util_max']:.2f}, rr {wh['rr']['util_mean']:.2f}/{wh['rr']['util_max']:.2f})  "
            f"sat rear {a['rear']['saturated_s']:.1f} s (rl {wh['rl']['saturated_s']:.1f}, rr {wh['rr']['saturated_s']:.1f})  "
            f"work kJ/lap f {a['front']['work_kJ_per_lap']:.1f} r {a['rear']['work_kJ_per_lap']:.1f}")


def table(rows: list[dict]) -> str:
    """The rows as lines of text, with a header naming the measures."""
    head = (f"steady window: last {STEADY_WINDOW:g} s; util = |F| / (mu Fz) mean/max; sat = seconds with util >= "
            f"{SATURATED:g}; work = frictional work |Fx vsx + Fy vsy| dt per lap of the final circle")
    return "\n".join([head, *(format_row(r) for r in rows)])


WORK_AXIS_CAP = 3.0
"""The work axis ends at this multiple of the largest work of a run that ended ok; a spun-out run beyond it is
drawn to the edge with its value written (a spinning wheel does 100x a drift's work)."""


def figure(rows: list[dict], out) -> None:
    """One figure, a row per run (refused ones named, not dropped): rear utilization (axle and wheels, max bars,
    mean ticks) against the paper's 80 % claim, and the frictional work per axle per lap."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(rows)
    y = np.arange(n)[::-1]
    labels = [f"{r['path']} mu {r['road_mu']:g} | {r['drivetrain']} | {r['controller']}"
              + ("" if r["status"] in ("ok", "refused") else f" ({r['status'].replace('_', ' ')})") for r in rows]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(15, 1.6 + 0.27 * n), sharey=True, width_ratios=(1.3, 1))
    h = 0.26
    ok_work = [r["axles"][a]["work_kJ_per_lap"] for r in rows if r["status"] == "ok" for a in ("front", "rear")]
    cap = WORK_AXIS_CAP * max(ok_work) if ok_work else None
    for yi, r in zip(y, rows):
        if r["status"] == "refused" or "axles" not in r:
            for ax in (ax1, ax2):
                ax.text(0.01, yi, "refused: no drift equilibrium in the controller's model", va="center", fontsize=7,
                        color="0.4", style="italic", transform=ax.get_yaxis_transform())
            continue
        for i, (name, get) in enumerate((("rear axle", lambda k: r["axles"]["rear"][k]),
                                         ("wheel rl", lambda k: r["wheels"]["rl"][k]),
                                         ("wheel rr", lambda k: r["wheels"]["rr"][k]))):
            ax1.barh(yi + (1 - i) * h, get("util_max"), h, color=f"C{i}", alpha=0.5,
                     label=f"{name}: max" if yi == y[0] or r is rows[0] else None)
            ax1.plot([get("util_mean")] * 2, [yi + (1 - i) * h - h / 2, yi + (1 - i) * h + h / 2], "k-", lw=1.5)
        for i, axle in enumerate(("front", "rear")):
            w = r["axles"][axle]["work_kJ_per_lap"]
            shown = min(w, cap) if cap else w
            ax2.barh(yi + (0.5 - i) * h * 1.4, shown, h * 1.4, color=f"C{i + 3}")
            if cap and w > cap:
                ax2.text(cap, yi + (0.5 - i) * h * 1.4, f" {w:.0f} kJ ->", va="center", ha="right", fontsize=7,
                         color="w", weight="bold")
    ax1.axvline(0.8, color="r", lw=1, ls="--", label="80 % (the paper's claim for its 4WD-4WS car)")
    ax1.axvline(1.0, color="k", lw=0.8, ls=":", label="1: the road's mu Fz")
    ax1.plot([], [], "k-", lw=1.5, label="mean (steady window)")
    ax1.set_xlabel("rear tire utilization |F| / (mu Fz), steady window\n"
                   "(above 1: the MF 5.2 tire grips more than mu Fz at a light load, and plant.tire_scale_mu_y 1.05)",
                   fontsize=8)
    ax1.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, frameon=False)
    from matplotlib.patches import Patch

    ax2.legend(handles=[Patch(color=f"C{i + 3}", label=f"{axle} axle") for i, axle in enumerate(("front", "rear"))],
               fontsize=7, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False)
    ax2.set_xlabel("frictional work, kJ per lap of the final circle (the tire-wear proxy)", fontsize=8)
    if cap:
        ax2.set_xlim(0, cap)
    ax1.set_yticks(y, labels, fontsize=7.5)
    ax1.set_ylim(-0.7, n - 0.3)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, axis="x")
    fig.suptitle("The same drift on four drivetrains (double-track plant): rear tire use and wear, "
                 "circle30 and the spiral at road mu 1.0 and 0.8", fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def markdown_table(rows: list[dict]) -> str:
    """The rows as a Markdown table (docs/drivetrains.md): per axle and per rear wheel."""
    lines = ["| path | mu | drivetrain | controller | status | max / RMS e_d [m] | beta [deg] | rear axle util mean / max "
             "| rl util mean / max | rr util mean / max | saturated [s of 20]: rear axle / rl / rr "
             "| work [kJ/lap]: front / rear axle (rl, rr) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        head = f"| {r['path']} | {r['road_mu']:g} | {r['drivetrain']} | {r['controller']} "
        if r["status"] == "refused":
            lines.append(head + "| refused: no drift equilibrium in its model | | | | | | | |")
            continue
        a, w = r["axles"], r["wheels"]
        status = r["status"] if r["stopped_at"] is None else f"{r['status']} at {r['stopped_at']:.1f} s"
        lines.append(
            head + f"| {status} | {r['max_abs_lateral_error']:.2f} / {r['rms_lateral_error']:.2f} "
            f"| {r['steady_sideslip_deg']:.1f} | {a['rear']['util_mean']:.2f} / {a['rear']['util_max']:.2f} "
            f"| {w['rl']['util_mean']:.2f} / {w['rl']['util_max']:.2f} | {w['rr']['util_mean']:.2f} / {w['rr']['util_max']:.2f} "
            f"| {a['rear']['saturated_s']:.1f} / {w['rl']['saturated_s']:.1f} / {w['rr']['saturated_s']:.1f} "
            f"| {a['front']['work_kJ_per_lap']:.1f} / {a['rear']['work_kJ_per_lap']:.1f} "
            f"({w['rl']['work_kJ_per_lap']:.1f}, {w['rr']['work_kJ_per_lap']:.1f}) |")
    return "\n".join(lines)
