"""``driftlab reproduce``: every experiment of the paper's Section 4, one report.

Runs (in parallel over a process pool, ``--jobs``), each saved as a run folder
under ``DIR/runs/`` with :func:`driftlab.results.save_run`:

* model validation (Table 3, 'Model error analysis'), through ``driftlab.experiments.validation.validate_model``;
* ``circle30`` on every plant asked for (error compensation ``filtered``, the paper's);
* the compensation ablation ``none`` / ``direct`` / ``filtered`` on circle30, every plant;
* ``spiral`` on every plant.

The report (``DIR/report.md`` and a self-contained ``DIR/report.html`` with the
figures embedded as base64 PNG) is built only from what those runs wrote: every
number is read back from their ``metrics.json``, ``timeseries.csv`` and
``predictions.json`` after the pool has finished. The paper's numbers are
printed beside ours and labelled as the paper's. The whole folder is written
under a temporary name and renamed into place when complete.

Derived measures (documented here and in the report):

Oscillation (ablation)
    Over the last ``OSC_WINDOW`` seconds (or the second half of a shorter run): RMS of the
    first difference (per controller step) of the yaw rate, and of the commanded lateral
    axle forces FYf_cmd, FYr_cmd. A mode is called oscillating when its RMS first difference
    of the commanded lateral forces (front and rear summed) exceeds ``OSC_RATIO`` times the
    ``filtered`` run's and ``OSC_FLOOR`` N per step.

Drift-entry phases (circle30), with s = sign of the reference curvature, delta_min = 0.5 deg:
    phase 1: the first step at which both axles steer into the turn (s*delta > delta_min,
             front and rear) and the net axle torque torque_f + torque_r is positive (driving).
    phase 2: the first step (after phase 1's start, if there is one) at which both axles
             counter-steer (s*delta < -delta_min) while the rear torque rises and the front
             torque falls (slopes from a least-squares line over a centred 0.5 s window, beyond
             +-10 N m/s).
    phase 3: the start of the last uninterrupted stretch, running to the end of the run and
             at least 2 s long, in which both axles counter-steer with |delta_f| < |delta_r|,
             and beta and omega stay within 2 deg and 0.03 rad/s of their means over the
             steady window (the metrics' last 20 s).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import json
import math
import os
import time
import traceback
from pathlib import Path

import numpy as np

from driftlab.errors import DriftlabInputError

PLANTS_DEFAULT = ("nominal", "double-track")
MODES = ("none", "direct", "filtered")
OSC_WINDOW = 20.0
OSC_RATIO = 3.0
OSC_FLOOR = 10.0
"""N per controller step: below this summed RMS first difference of the lateral force commands nothing is called oscillating."""
PRED_TIME = 40.0
PHASE_DELTA_MIN = math.radians(0.5)
PHASE_SLOPE_WINDOW = 0.5
PHASE_SLOPE_MIN = 10.0
"""N m/s: a torque counts as rising (falling) when its slope is above (below) +- this."""
PHASE3_MIN_LEN = 2.0
PHASE3_BETA_TOL = math.radians(2.0)
PHASE3_OMEGA_TOL = 0.03

QUICK_DURATIONS = {"circle30": 12.0, "spiral": 8.0}
QUICK_BEYOND = {"circle30": 3.0, "spiral": 3.0, "figure-8 R 20 m, 9 m/s": 3.0, "track": 3.0}
"""Quick mode's seconds per beyond-the-paper case (by path label)."""
QUICK_PRED_TIME = 5.0

from driftlab.paper import CIRCLE30 as PAPER_CIRCLE30, MODEL_VALIDATION as PAPER_TABLE3  # noqa: E402

CIRCLE_ROWS = (
    # (label, metrics.json key, scale, decimals, the paper's value as printed)
    ("max |e_d| (m)", "max_abs_lateral_error", 1.0, 3,
     f"{PAPER_CIRCLE30['max_abs_lateral_error']} (printed -{PAPER_CIRCLE30['max_abs_lateral_error']}: outside the circle)"),
    ("RMS e_d (m)", "rms_lateral_error", 1.0, 3,
     f"{PAPER_CIRCLE30['rms_lateral_error']} (printed -{PAPER_CIRCLE30['rms_lateral_error']})"),
    ("steady-state e_d, mean of last 20 s (m; < 0 outside)", "steady_state_lateral_error", 1.0, 3,
     f"{PAPER_CIRCLE30['steady_state_lateral_error']} (outside the circle)"),
    ("steady sideslip beta (deg)", "steady_sideslip_deg", 1.0, 2,
     f"{PAPER_CIRCLE30['steady_sideslip_deg_magnitude']:g} in magnitude, opposite in sign to the yaw rate"),
    ("steady yaw rate omega (rad/s)", "steady_yaw_rate", 1.0, 3, f"{PAPER_CIRCLE30['steady_yaw_rate']}"),
    ("steady speed v (m/s)", "steady_speed", 1.0, 2, f"{PAPER_CIRCLE30['speed']:g} (reference)"),
    ("drift onset: beta opposite to omega from (s)", "drift_onset_time", 1.0, 2, f"{PAPER_CIRCLE30['drift_onset_time']:g}"),
    ("max rear tire utilization, steady window (%)", "max_util_rear_steady", 100.0, 1,
     f"below {100 * PAPER_CIRCLE30['max_util_rear_steady_below']:g}"),
    ("max front tire utilization, steady window (%)", "max_util_front_steady", 100.0, 1, "not given"),
    ("QP failures (held forces)", "qp_failures", 1.0, 0, "-"),
    ("controller step, median (us)", "controller_step_us_median", 1.0, 0, "-"),
)
"""Rows of the circle30 metrics table; every value of ours is metrics[key] * scale."""

SPIRAL_ROWS = (
    ("max |e_d| (m)", "max_abs_lateral_error", 1.0, 3),
    ("RMS e_d (m)", "rms_lateral_error", 1.0, 3),
    ("mean e_d, last 20 s (m)", "steady_state_lateral_error", 1.0, 3),
    ("mean beta, last 20 s (deg)", "steady_sideslip_deg", 1.0, 2),
    ("mean omega, last 20 s (rad/s)", "steady_yaw_rate", 1.0, 3),
    ("beta opposite to omega, fraction of last 20 s", "steady_opposite_sign_fraction", 1.0, 3),
)


def fmt_value(value, scale: float = 1.0, decimals: int = 3) -> str:
    """How a metrics.json value is printed in the report's tables."""
    if value is None:
        return "n/a"
    if isinstance(value, str):
        return value
    x = float(value) * scale
    if not math.isfinite(x):
        return "n/a"
    return f"{x:.{decimals}f}"


# --------------------------------------------------------------------------- runs (workers)

def _run_one(job: dict) -> dict:
    """Worker: one closed-loop run saved to job['out']. Returns a small status record."""
    t0 = time.perf_counter()
    try:
        from driftlab.results import save_run
        from driftlab.sim import simulate

        res = simulate(job["cfg"], job["duration"], progress=False, prediction_times=tuple(job["prediction_times"]))
        save_run(job["out"], res, plots=True)
        return {"name": job["name"], "ok": True, "wall_s": time.perf_counter() - t0}
    except Exception as exc:  # reported, never hidden
        return {"name": job["name"], "ok": False, "error": f"{type(exc).__name__}: {exc}",
                "trace": traceback.format_exc(), "wall_s": time.perf_counter() - t0}


def _run_validation(job: dict) -> dict:
    from driftlab.experiments.validation import validate_model

    t0 = time.perf_counter()
    try:
        out = Path(job["out"])
        out.mkdir(parents=True, exist_ok=True)
        res = validate_model(job["cfg"], out)
        (out / "validation.json").write_text(json.dumps(_plain(res), indent=2) + "\n", encoding="utf-8")
        return {"name": "validation", "ok": True, "wall_s": time.perf_counter() - t0}
    except Exception as exc:
        return {"name": "validation", "ok": False, "error": f"{type(exc).__name__}: {exc}",
                "trace": traceback.format_exc(), "wall_s": time.perf_counter() - t0}


def _plain(obj):
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def _dispatch(job: dict) -> dict:
    return _run_validation(job) if job["kind"] == "validation" else _run_one(job)


def plan_jobs(cfg, root: Path, plants: list[str], quick: bool) -> list[dict]:
    """Every run of the report, as picklable job records (each with its whole config)."""
    from driftlab.config import with_parts
    from driftlab.paths import PRESETS

    jobs: list[dict] = [{"kind": "validation", "name": "validation", "cfg": cfg, "out": str(root / "validation")}]
    for plant in plants:
        dur = QUICK_DURATIONS["circle30"] if quick else None
        pred = QUICK_PRED_TIME if quick else PRED_TIME
        for mode in MODES:
            name = f"circle30-{plant}-{mode}"
            c = with_parts(cfg, path=PRESETS["circle30"], plant={"kind": plant})
            c = c.replace(mpc=dataclasses.replace(c.mpc, compensation=mode))
            jobs.append({"kind": "run", "name": name, "cfg": c, "plant": plant, "duration": dur,
                         "prediction_times": [pred], "out": str(root / "runs" / name)})
        name = f"spiral-{plant}-filtered"
        c = with_parts(cfg, path=PRESETS["spiral"], plant={"kind": plant})
        c = c.replace(mpc=dataclasses.replace(c.mpc, compensation="filtered"))
        jobs.append({"kind": "run", "name": name, "cfg": c, "plant": plant,
                     "duration": QUICK_DURATIONS["spiral"] if quick else None,
                     "prediction_times": [], "out": str(root / "runs" / name)})
    return jobs


def _failed(job: dict, exc: BaseException) -> dict:
    return {"name": job["name"], "ok": False, "error": f"{type(exc).__name__}: {exc}", "wall_s": 0.0}


def execute(jobs: list[dict], n_jobs: int) -> dict[str, dict]:
    """Run the jobs (a process pool when n_jobs > 1, :func:`driftlab.parallel.map_tasks`); status by name."""
    from driftlab.parallel import map_tasks
    from driftlab.plants import PLANTS

    # The long runs first so the pool's tail is short: a plant that simulates each wheel is the slow one.
    order = sorted(jobs, key=lambda j: 0 if "plant" in j and PLANTS[j["plant"]].has("wheels") else 1)
    results = map_tasks(_dispatch, order, n_jobs, _failed, label="reproduce")
    return {r["name"]: r for r in results}


# --------------------------------------------------------------------------- analysis of saved runs

def load_run(folder: Path) -> dict:
    from driftlab.results import read_timeseries

    run = {"dir": folder, "metrics": json.loads((folder / "metrics.json").read_text(encoding="utf-8")),
           "c": read_timeseries(folder / "timeseries.csv"), "predictions": None}
    pj = folder / "predictions.json"
    if pj.exists():
        run["predictions"] = json.loads(pj.read_text(encoding="utf-8"))
    return run


def _window(c: dict, T: float, seconds: float) -> np.ndarray:
    t = c["t"]
    span = t[-1] + T - t[0]
    w = seconds if span >= 2 * seconds else 0.5 * span
    return t >= t[-1] + T - w - 1e-9


def oscillation(c: dict, T: float) -> dict:
    """RMS of the first differences over the last OSC_WINDOW s (or the last half of the run)."""
    sel = _window(c, T, OSC_WINDOW)

    def rms_diff(x):
        d = np.diff(x[sel])
        return float(np.sqrt(np.mean(d ** 2))) if len(d) else float("nan")

    t = c["t"][sel]
    return {"window_s": float(t[-1] + T - t[0]) if len(t) else 0.0,
            "omega": rms_diff(c["omega"]), "FYf_cmd": rms_diff(c["FYf_cmd"]), "FYr_cmd": rms_diff(c["FYr_cmd"])}


def _slope(t: np.ndarray, x: np.ndarray, half: int) -> np.ndarray:
    """Least-squares slope over a centred window of 2*half+1 samples."""
    n = len(x)
    out = np.full(n, np.nan)
    for k in range(n):
        i0, i1 = max(0, k - half), min(n, k + half + 1)
        if i1 - i0 >= 3:
            tt = t[i0:i1] - t[i0:i1].mean()
            out[k] = float(np.dot(tt, x[i0:i1] - x[i0:i1].mean()) / np.dot(tt, tt))
    return out


def detect_phases(c: dict, T: float, turn_sign: float) -> dict:
    """Start times of the three drift-entry phases (rules in the module docstring); None when not found."""
    t = c["t"]
    df, dr = turn_sign * c["delta_f"], turn_sign * c["delta_r"]
    tf, tr = c["torque_f"], c["torque_r"]
    n = len(t)
    out: dict = {"phase1": None, "phase2": None, "phase3": None, "notes": []}
    p1 = np.nonzero((df > PHASE_DELTA_MIN) & (dr > PHASE_DELTA_MIN) & (tf + tr > 0.0))[0]
    k1 = int(p1[0]) if len(p1) else None
    if k1 is not None:
        out["phase1"] = float(t[k1])
    else:
        into_f = np.nonzero(df > PHASE_DELTA_MIN)[0]
        into_r = np.nonzero(dr > PHASE_DELTA_MIN)[0]
        first_r = np.nonzero(np.abs(dr) > PHASE_DELTA_MIN)[0]
        note = "phase 1 not found: no step had both axles steered into the turn with net driving torque"
        if len(first_r):
            kr = int(first_r[0])
            note += (f"; the rear axle first steered {'into' if dr[kr] > 0 else 'against'} the turn "
                     f"(at {t[kr]:.2f} s)")
        if len(into_f):
            note += f"; the front axle steered into the turn from {t[into_f[0]]:.2f} s"
        if not len(into_r):
            note += "; the rear axle never steered into the turn"
        out["notes"].append(note)
    half = max(1, int(round(0.5 * PHASE_SLOPE_WINDOW / T)))
    s_tf, s_tr = _slope(t, tf, half), _slope(t, tr, half)
    counter = (df < -PHASE_DELTA_MIN) & (dr < -PHASE_DELTA_MIN)
    cond2 = counter & (s_tr > PHASE_SLOPE_MIN) & (s_tf < -PHASE_SLOPE_MIN)
    if k1 is not None:
        cond2[:k1] = False
    p2 = np.nonzero(cond2)[0]
    if len(p2):
        out["phase2"] = float(t[p2[0]])
    else:
        out["notes"].append("phase 2 not found: no step with both axles counter-steering while the rear torque "
                            "rose and the front torque fell")
    steady = _window(c, T, 20.0)
    beta_ss, omega_ss = float(np.mean(c["beta"][steady])), float(np.mean(c["omega"][steady]))
    cond3 = (counter & (np.abs(c["delta_f"]) < np.abs(c["delta_r"]))
             & (np.abs(c["beta"] - beta_ss) < PHASE3_BETA_TOL) & (np.abs(c["omega"] - omega_ss) < PHASE3_OMEGA_TOL))
    if n and cond3[-1]:
        bad = np.nonzero(~cond3)[0]
        k3 = int(bad[-1]) + 1 if len(bad) else 0
        if t[-1] + T - t[k3] >= PHASE3_MIN_LEN:
            out["phase3"] = float(t[k3])
            sel = slice(k3, n)
            out["phase3_mean_delta_f_deg"] = float(np.degrees(np.mean(c["delta_f"][sel])))
            out["phase3_mean_delta_r_deg"] = float(np.degrees(np.mean(c["delta_r"][sel])))
    if out["phase3"] is None:
        out["notes"].append("phase 3 not found: the run does not end in a stretch (>= 2 s) of counter-steer with "
                            "|delta_f| < |delta_r| and steady beta, omega")
    return out


def prediction_check(run: dict) -> dict | None:
    """The MPC's predicted e_d over its horizon at the recorded time, beside the measured e_d then."""
    pj = run["predictions"]
    if not pj or not pj.get("by_time"):
        return None
    key = sorted(pj["by_time"], key=float)[0]
    t0 = float(key)
    pred = np.asarray(pj["by_time"][key], dtype=float)
    T = float(pj["T"])
    c = run["c"]
    k0 = int(round((t0 - c["t"][0]) / T))
    np_ = pred.shape[0]
    idx = k0 + 1 + np.arange(np_)
    ok = idx < len(c["t"])
    return {"t0": t0, "T": T, "t": t0 + T * (1 + np.arange(np_))[ok], "pred": pred[ok, 0],
            "meas": c["e_d"][idx[ok]], "e_d0": float(c["e_d"][k0]) if k0 < len(c["t"]) else float("nan")}


# --------------------------------------------------------------------------- figures

def _fig_setup():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fig_prediction(pc: dict, out: Path, title: str) -> None:
    plt = _fig_setup()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.plot(pc["t"], pc["pred"], "C1o-", ms=3, label=f"predicted at t = {pc['t0']:g} s")
    ax.plot(pc["t"], pc["meas"], "C0s-", ms=3, label="measured")
    ax.plot([pc["t0"]], [pc["e_d0"]], "k*", ms=9, label="e_d at prediction time")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("e_d [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_ablation(runs: dict[str, dict], out: Path, title: str) -> None:
    plt = _fig_setup()
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for mode, run in runs.items():
        c = run["c"]
        axes[0].plot(c["t"], c["e_d"], label=mode, lw=1)
        axes[1].plot(c["t"], c["omega"], lw=1)
        axes[2].plot(c["t"], c["FYf_cmd"], lw=1)
        axes[3].plot(c["t"], c["FYr_cmd"], lw=1)
    for ax, lab in zip(axes, ("e_d [m]", "omega [rad/s]", "FYf_cmd [N]", "FYr_cmd [N]")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_lateral_forces(c: dict, out: Path, title: str) -> None:
    plt = _fig_setup()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, name in zip(axes, ("FYf", "FYr")):
        ax.plot(c["t"], c[name + "_cmd"], label="commanded (MPC)", lw=1.2)
        ax.plot(c["t"], c[name], label="actual (plant)", lw=1, alpha=0.85)
        ax.set_ylabel(f"{name} [N]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_phases(c: dict, ph: dict, out: Path, title: str, t_max: float = 25.0) -> None:
    plt = _fig_setup()
    sel = c["t"] <= t_max
    t = c["t"][sel]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    axes[0].plot(t, np.degrees(c["delta_f"][sel]), label="delta_f")
    axes[0].plot(t, np.degrees(c["delta_r"][sel]), label="delta_r")
    axes[0].set_ylabel("steering [deg]")
    axes[1].plot(t, c["torque_f"][sel], label="torque_f")
    axes[1].plot(t, c["torque_r"][sel], label="torque_r")
    axes[1].set_ylabel("axle torque [N m]")
    axes[2].plot(t, np.degrees(c["beta"][sel]), label="beta [deg]")
    axes[2].plot(t, 100 * c["omega"][sel], label="100 omega [rad/s]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        for i, key in enumerate(("phase1", "phase2", "phase3")):
            if ph.get(key) is not None:
                ax.axvline(ph[key], color=f"C{i + 2}", ls="--", lw=1, label=f"phase {i + 1} start" if ax is axes[0] else None)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_spiral_errors(runs: dict[str, dict], out: Path) -> None:
    plt = _fig_setup()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for plant, run in runs.items():
        c = run["c"]
        axes[0].plot(c["t"], c["e_d"], label=plant, lw=1)
        axes[1].plot(c["t"], np.degrees(c["e_phi"]), lw=1)
    axes[0].set_ylabel("e_d [m]")
    axes[1].set_ylabel("e_phi [deg]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


# --------------------------------------------------------------------------- report blocks

class Report:
    """A list of blocks rendered both as Markdown and as self-contained HTML."""

    def __init__(self, root: Path):
        self.root = root
        self.blocks: list[tuple] = []

    def h(self, level: int, text: str) -> None:
        self.blocks.append(("h", level, text))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def ul(self, items: list[str]) -> None:
        self.blocks.append(("ul", items))

    def table(self, header: list[str], rows: list[list[str]]) -> None:
        self.blocks.append(("table", header, rows))

    def fig(self, path: Path, caption: str) -> None:
        if Path(path).exists():
            self.blocks.append(("fig", Path(path), caption))

    def markdown(self) -> str:
        out: list[str] = []
        for b in self.blocks:
            if b[0] == "h":
                out.append("#" * b[1] + " " + b[2])
            elif b[0] == "p":
                out.append(b[1])
            elif b[0] == "ul":
                out.append("\n".join(f"- {it}" for it in b[1]))
            elif b[0] == "table":
                esc = lambda s: str(s).replace("|", "\\|")  # noqa: E731
                lines = ["| " + " | ".join(esc(h) for h in b[1]) + " |", "|" + "---|" * len(b[1])]
                lines += ["| " + " | ".join(esc(x) for x in row) + " |" for row in b[2]]
                out.append("\n".join(lines))
            elif b[0] == "fig":
                rel = os.path.relpath(b[1], self.root).replace(os.sep, "/")
                out.append(f"![{b[2]}]({rel})\n\n*{b[2]}*")
        return "\n\n".join(out) + "\n"

    def html(self, title: str) -> str:
        e = html.escape
        out = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">", f"<title>{e(title)}</title>",
               "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.4}"
               "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}"
               "th{background:#eee}img{max-width:100%}figure{margin:1em 0}figcaption{font-style:italic;color:#444}"
               "code{background:#f4f4f4}</style></head><body>"]
        for b in self.blocks:
            if b[0] == "h":
                out.append(f"<h{b[1]}>{e(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                out.append(f"<p>{e(b[1])}</p>")
            elif b[0] == "ul":
                out.append("<ul>" + "".join(f"<li>{e(it)}</li>" for it in b[1]) + "</ul>")
            elif b[0] == "table":
                rows = "".join("<tr>" + "".join(f"<td>{e(str(x))}</td>" for x in row) + "</tr>" for row in b[2])
                out.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in b[1]) + "</tr>" + rows + "</table>")
            elif b[0] == "fig":
                data = base64.b64encode(b[1].read_bytes()).decode("ascii")
                out.append(f"<figure><img alt=\"{e(b[2])}\" src=\"data:image/png;base64,{data}\">"
                           f"<figcaption>{e(b[2])}</figcaption></figure>")
        out.append("</body></html>")
        return "\n".join(out) + "\n"


def _md_table(md: str) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of a Markdown table, for Report.table."""
    lines = [ln for ln in md.splitlines() if ln.startswith("|")]
    cells = [[c.strip().replace("\\|", "|") for c in ln.strip("|").split(" | ")] for ln in lines]
    return cells[0], cells[2:]


def r_cfg_delta_max(run_dir: Path) -> float:
    """The steering limit (deg) from a run folder's resolved config.toml."""
    from driftlab.config import load_config

    return load_config(run_dir / "config.toml").mpc.delta_max


def _oscillating(a: float, b: float) -> bool:
    return math.isfinite(a) and math.isfinite(b) and a > OSC_RATIO * b and a > OSC_FLOOR


def _ratio(a: float, b: float) -> str:
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return "n/a"
    return f"{a / b:.2f}"


def build_report(root: Path, plants: list[str], status: dict[str, dict], quick: bool, jobs: int, wall: float,
                 beyond: list[dict] | None = None) -> Report:
    from driftlab.results import PATH_FILE, read_timeseries

    rep = Report(root)
    figs = root / "figures"
    figs.mkdir(exist_ok=True)
    runs: dict[str, dict] = {}
    for name, st in status.items():
        if st.get("ok") and name != "validation":
            runs[name] = load_run(root / "runs" / name)

    rep.h(1, "driftlab reproduce: Section 4 of Xiao et al., circular drift of a 4WD-4WS vehicle")
    rep.p("Figure numbers of the paper are counted in order of appearance in its source.")
    rep.p(f"Every number of ours below was read back from the run folders this command wrote under runs/ "
          f"(metrics.json, timeseries.csv, predictions.json). Numbers marked 'paper' are the paper's, copied from its text. "
          f"Plants: {', '.join(plants)}. Mode: {'--quick (shortened durations; not the paper setup)' if quick else 'full durations'}. "
          f"{len(status)} jobs on {jobs} worker process(es), {wall:.1f} s wall time.")
    failed = [f"{n}: {s.get('error')}" for n, s in status.items() if not s.get("ok")]
    if failed:
        rep.p("Runs that failed (their sections say so):")
        rep.ul(failed)

    # ---- Table 3
    rep.h(2, "Model validation (the paper's table 'Model error analysis', Table 3)")
    vst = status.get("validation", {})
    vfile = root / "validation" / "validation.json"
    if not vst.get("ok") or not vfile.exists():
        rep.p(f"Model validation failed in this run: {vst.get('error', 'no result')}. No numbers are shown.")
    else:
        v = json.loads(vfile.read_text(encoding="utf-8"))
        rows = []
        for key, label in (("beta_deg", "sideslip angle (deg)"), ("omega", "yaw rate (rad/s)"), ("v", "speed (m/s)")):
            pr, pm = PAPER_TABLE3[key]["rmse"], PAPER_TABLE3[key]["max_error"]
            ours = v.get(key, {})
            rep_ = v.get("forces_replay", {}).get(key, {})
            rows.append([label, f"{pr:g}", fmt_value(ours.get("rmse"), 1, 3), fmt_value(rep_.get("rmse"), 1, 3),
                         f"{pm:g}", fmt_value(ours.get("max_error"), 1, 3), fmt_value(rep_.get("max_error"), 1, 3)])
        rep.table(["state", "RMSE paper", "RMSE ours, same inputs", "RMSE ours, force replay", "max error paper",
                   "max ours, same inputs", "max ours, force replay"], rows)
        rep.p("Ours: driftlab.experiments.validation.validate_model, results in validation/validation.json. "
              "'Same inputs': the 3-DoF model (eq. 1-3, the paper's B, C) given the plant's steering and torque; "
              "'force replay': eq. 1 driven by the plant's own body-frame axle forces (docs/model-validation.md). "
              "The paper compares its 3-DoF model against CarSim.")
        for png in sorted((root / "validation").rglob("*.png")):
            rep.fig(png, f"model validation: {png.stem}")

    # ---- circle30
    rep.h(2, "Constant curvature: circle30 (R = 30 m, v_ref = 10 m/s, compensation filtered)")
    circ = {p: runs.get(f"circle30-{p}-filtered") for p in plants}
    header = ["quantity", "paper"] + [f"ours, {p}" for p in plants]
    rows = []
    for label, key, scale, dec, paper in CIRCLE_ROWS:
        rows.append([label, paper] + [fmt_value(r["metrics"].get(key), scale, dec) if r else "run failed" for r in circ.values()])
    rows.append(["run status", "-"] + [r["metrics"].get("status", "?") if r else "run failed" for r in circ.values()])
    rep.table(header, rows)
    rep.p("Sign convention: e_d > 0 is left of the path, i.e. inside this counter-clockwise circle; the paper prints "
          "its lateral errors negative (outside). RMS and max |e_d| are magnitudes. Steady values are means over the "
          "last 20 s of the run.")
    for plant, r in circ.items():
        if not r:
            rep.p(f"circle30 on {plant}: the run failed ({status[f'circle30-{plant}-filtered'].get('error')}).")
            continue
        d = r["dir"]
        rep.h(3, f"circle30 on {plant}")
        rep.fig(d / "path.png", f"circle30 on {plant}: path vs reference, whole run and the paper's four windows "
                                 f"0-20, 20-40, 40-60, 60-80 s (cf. paper Fig. 17)")
        rep.fig(d / "states.png", f"circle30 on {plant}: sideslip, yaw rate, speed (cf. paper Fig. 18)")
        rep.fig(d / "errors.png", f"circle30 on {plant}: lateral and course errors")
        rep.fig(d / "commands.png", f"circle30 on {plant}: steering angles and axle torques (cf. paper Fig. 19)")
        rep.fig(d / "utilization.png", f"circle30 on {plant}: tire utilization (cf. paper Fig. 20)")
        fl = figs / f"lateral-forces-{plant}.png"
        fig_lateral_forces(r["c"], fl, f"circle30 on {plant}: commanded vs actual lateral axle forces")
        rep.fig(fl, f"circle30 on {plant}: commanded vs actual lateral axle forces (cf. paper Fig. 12)")
        sel = _window(r["c"], float(r["c"]["t"][1] - r["c"]["t"][0]), 20.0)
        gap_f = float(np.mean(r["c"]["FYf_cmd"][sel] - r["c"]["FYf"][sel]))
        gap_r = float(np.mean(r["c"]["FYr_cmd"][sel] - r["c"]["FYr"][sel]))
        dmax = math.radians(r_cfg_delta_max(d))
        sat_r = float(np.mean(np.abs(r["c"]["delta_r"][sel]) >= dmax - 1e-6))
        sat_f = float(np.mean(np.abs(r["c"]["delta_f"][sel]) >= dmax - 1e-6))
        rep.p(f"Mean commanded minus actual lateral force over the steady window: front {gap_f:+.0f} N, rear {gap_r:+.0f} N "
              f"(the paper reports deviations of a few hundred newtons on the front axle). Share of the steady window with "
              f"the steering at its limit ({math.degrees(dmax):g} deg): front {100 * sat_f:.0f} %, rear {100 * sat_r:.0f} %.")

    # ---- prediction at 40 s
    rep.h(2, "MPC prediction over the horizon vs what happened (cf. paper Fig. 11)")
    for plant, r in circ.items():
        pc = prediction_check(r) if r else None
        if pc is None or not len(pc["t"]):
            rep.p(f"{plant}: no prediction recorded (run failed or too short).")
            continue
        fp = figs / f"prediction-{plant}.png"
        fig_prediction(pc, fp, f"circle30 on {plant}: predicted e_d at t = {pc['t0']:g} s over the horizon vs measured")
        rep.fig(fp, f"circle30 on {plant}: the MPC's predicted e_d over its next {len(pc['t'])} steps at t = {pc['t0']:g} s, "
                    f"and the measured e_d at those times")
        err = pc["pred"] - pc["meas"]
        rep.table(["quantity", "value"], [
            ["e_d at prediction time (m)", f"{pc['e_d0']:.3f}"],
            [f"predicted e_d at end of horizon, t = {pc['t'][-1]:.2f} s (m)", f"{pc['pred'][-1]:.3f}"],
            ["measured e_d then (m)", f"{pc['meas'][-1]:.3f}"],
            ["predicted change of e_d over the horizon (m)", f"{pc['pred'][-1] - pc['e_d0']:.3f}"],
            ["measured change of e_d over the horizon (m)", f"{pc['meas'][-1] - pc['e_d0']:.3f}"],
            ["RMS(predicted - measured) over the horizon (m)", f"{float(np.sqrt(np.mean(err ** 2))):.3f}"],
        ])
        rep.p("The paper observes that the predicted lateral error decreases over the horizon while the measured one does "
              "not, which it attributes to model error (inverse-tire force mismatch).")

    # ---- ablation
    rep.h(2, "Error compensation ablation: none / direct / filtered (cf. paper Figs. 10, 13, 14)")
    rep.p(f"Oscillation measure: RMS of the first difference per controller step of omega and of the commanded lateral "
          f"forces over the last {OSC_WINDOW:g} s (the last half of shorter runs; for a run stopped early, the last seconds before "
          f"it stopped). 'Oscillating' below means the summed RMS first difference of FYf_cmd and FYr_cmd exceeds "
          f"{OSC_RATIO:g} times that of the filtered run on the same plant and {OSC_FLOOR:g} N per step.")
    paper_mode = {"none": f"steady e_d about {PAPER_CIRCLE30['steady_state_lateral_error_no_compensation']} m",
                  "direct": "severe oscillation", "filtered": f"steady e_d {PAPER_CIRCLE30['steady_state_lateral_error']} m"}
    for plant in plants:
        ab = {m: runs.get(f"circle30-{plant}-{m}") for m in MODES}
        rows = []
        osc = {}
        for m, r in ab.items():
            if not r:
                rows.append([m, paper_mode[m], "run failed", "", "", "", "", "", "", "", ""])
                continue
            T = float(r["c"]["t"][1] - r["c"]["t"][0])
            o = oscillation(r["c"], T)
            osc[m] = o
            rows.append([m, paper_mode[m], fmt_value(r["metrics"].get("steady_state_lateral_error"), 1, 3),
                         fmt_value(r["metrics"].get("rms_lateral_error"), 1, 3),
                         fmt_value(r["metrics"].get("steady_sideslip_deg"), 1, 2),
                         f"{o['omega']:.3g}", f"{o['FYf_cmd']:.3g}", f"{o['FYr_cmd']:.3g}",
                         fmt_value(r["metrics"].get("steady_opposite_sign_fraction"), 1, 2),
                         r["metrics"].get("status", "?"), ""])
        ref = osc.get("filtered")
        for row in rows:
            m = row[0]
            if m in osc and ref is not None:
                a = osc[m]["FYf_cmd"] + osc[m]["FYr_cmd"]
                b = ref["FYf_cmd"] + ref["FYr_cmd"]
                row[10] = f"{_ratio(a, b)} ({'oscillating' if _oscillating(a, b) else 'not oscillating'})"
        rep.h(3, f"ablation on {plant}")
        rep.table(["compensation", "paper", "steady e_d (m)", "RMS e_d (m)", "steady beta (deg)",
                   "RMS d(omega) (rad/s)", "RMS d(FYf_cmd) (N)", "RMS d(FYr_cmd) (N)",
                   "drifting: beta opposite omega, fraction of steady window", "status",
                   "force-difference ratio to filtered"], rows)
        if "direct" in osc and ref is not None:
            a = osc["direct"]["FYf_cmd"] + osc["direct"]["FYr_cmd"]
            b = ref["FYf_cmd"] + ref["FYr_cmd"]
            verdict = "does" if _oscillating(a, b) else "does not"
            rep.p(f"Measured on {plant}: 'direct' {verdict} oscillate by this measure (ratio {_ratio(a, b)}; "
                  f"omega ratio {_ratio(osc['direct']['omega'], ref['omega'])}). The paper says it oscillates severely.")
        present = {m: r for m, r in ab.items() if r}
        if present:
            fa = figs / f"ablation-{plant}.png"
            fig_ablation(present, fa, f"circle30 on {plant}: error compensation none / direct / filtered")
            rep.fig(fa, f"circle30 on {plant}: e_d, omega and commanded lateral forces for the three compensation modes")

    # ---- phases
    rep.h(2, "Three phases of drift entry (paper Section 4.2)")
    rep.p("Rules (s = sign of the reference curvature, delta_min = 0.5 deg): phase 1 starts at the first step with both "
          "axles steered into the turn (s*delta > delta_min) and net driving torque (torque_f + torque_r > 0); phase 2 at "
          "the first later step with both axles counter-steering (s*delta < -delta_min) while the rear torque rises and the "
          "front torque falls (least-squares slopes over a centred 0.5 s window, beyond +-10 N m/s); phase 3 at the start of the final stretch "
          "(to the end of the run, at least 2 s) of counter-steer on both axles with |delta_f| < |delta_r| and beta, omega "
          "within 2 deg and 0.03 rad/s of their steady means.")
    rows = []
    notes = []
    for plant, r in circ.items():
        if not r:
            rows.append([plant, "run failed", "", "", "", ""])
            continue
        T = float(r["c"]["t"][1] - r["c"]["t"][0])
        sgn = math.copysign(1.0, read_timeseries(r["dir"] / PATH_FILE)["kappa_r"][0])
        ph = detect_phases(r["c"], T, sgn)
        f = lambda x: "not found" if x is None else f"{x:.2f}"  # noqa: E731
        rows.append([plant, f(ph["phase1"]), f(ph["phase2"]), f(ph["phase3"]),
                     fmt_value(ph.get("phase3_mean_delta_f_deg"), 1, 2), fmt_value(ph.get("phase3_mean_delta_r_deg"), 1, 2)])
        notes += [f"{plant}: {n}" for n in ph["notes"]]
        fp = figs / f"phases-{plant}.png"
        fig_phases(r["c"], ph, fp, f"circle30 on {plant}: drift entry")
        rep.fig(fp, f"circle30 on {plant}: steering, torques, beta and omega during drift entry with the detected phase starts")
    rep.table(["plant", "phase 1 start (s)", "phase 2 start (s)", "phase 3 start (s)",
               "mean delta_f in phase 3 (deg)", "mean delta_r in phase 3 (deg)"], rows)
    if notes:
        rep.ul(notes)
    rep.p("The paper gives no times for the phases; it reports the sideslip changing sign at about 10 s and a stable drift "
          "from 20 s to 80 s.")

    # ---- spiral
    rep.h(2, "Variable curvature: spiral (curvature 1/30 to 1/18 over 240 m, cf. paper Fig. 21)")
    sp = {p: runs.get(f"spiral-{p}-filtered") for p in plants}
    rows = []
    for label, key, scale, dec in SPIRAL_ROWS:
        rows.append([label] + [fmt_value(r["metrics"].get(key), scale, dec) if r else "run failed" for r in sp.values()])
    rows.append(["run status"] + [r["metrics"].get("status", "?") if r else "run failed" for r in sp.values()])
    rep.table(["quantity"] + [f"ours, {p}" for p in plants], rows)
    rep.p("The paper reports close tracking with minor deviations from the changing curvature and a sustained drift; "
          "it gives no numbers.")
    for plant, r in sp.items():
        if r:
            rep.fig(r["dir"] / "path.png", f"spiral on {plant}: path vs reference")
    present = {p: r for p, r in sp.items() if r}
    if present:
        fs = figs / "spiral-errors.png"
        fig_spiral_errors(present, fs)
        rep.fig(fs, "spiral: lateral and course errors")

    if beyond is not None:
        from driftlab.experiments import beyond as bd

        rep.h(2, "Beyond the paper: a commanded sideslip (not in the paper)")
        rep.p("The sideslip-reference MPC (`sideslip-mpc`, docs/sideslip-mpc.md) beside the paper's controller, "
              "on the double-track plant with the controller's belief at mu = 1.0 and the road's mu as given. "
              + bd.__doc__.split("\n\n")[1].replace("\n", " ")
              + (" Quick mode: shortened runs, not the paper's durations." if quick else ""))
        rep.table(*_md_table(bd.table(beyond)))

    rep.h(2, "Runs")
    rep.table(["run", "job", "run status (metrics.json)", "wall time (s)", "folder"],
              [[n, "ok" if s.get("ok") else "failed",
                runs[n]["metrics"].get("status", "?") if n in runs else "-",
                f"{s.get('wall_s', 0):.1f}", f"runs/{n}" if n != "validation" else "validation"] for n, s in status.items()])
    return rep


# --------------------------------------------------------------------------- command

def reproduce(cfg, out: str | os.PathLike, plants: list[str], jobs: int = 1, quick: bool = False,
              overwrite: bool = False, echo=print) -> Path:
    """Run everything and write the report folder atomically; returns its path."""
    from driftlab.config import DEFAULT_KINDS
    from driftlab.plants import PLANTS
    from driftlab.results import atomic_dir

    for p in plants:
        if p not in PLANTS:
            raise DriftlabInputError(f"--plants: unknown plant {p!r}; known: {', '.join(PLANTS.names())}")
    if not plants:
        raise DriftlabInputError("--plants: give at least one plant")
    if cfg.controller.kind != DEFAULT_KINDS["controller"]:  # the paper's: its sections are the paper's results
        raise DriftlabInputError(f"reproduce runs the paper's controller; the config's [controller] kind is "
                                 f"{cfg.controller.kind!r} (its section 'beyond the paper' runs sideslip-mpc itself)")
    dest = Path(out)
    if dest.exists() and not dest.is_dir():
        raise DriftlabInputError(f"--out {dest} exists and is not a folder")
    if dest.is_dir() and any(dest.iterdir()) and not overwrite:
        raise DriftlabInputError(f"--out {dest} is not empty; pass --overwrite to replace it")
    t0 = time.perf_counter()
    with atomic_dir(dest) as tmp:
        job_list = plan_jobs(cfg, tmp, plants, quick)
        echo(f"reproduce: {len(job_list)} jobs on {jobs} process(es) ...")
        status = execute(job_list, jobs)
        for name, st in status.items():
            if not st.get("ok"):
                echo(f"reproduce: {name} failed: {st.get('error')}")
        # status in plan order
        status = {j["name"]: status[j["name"]] for j in job_list}
        echo("reproduce: beyond the paper (the sideslip-reference controller beside the paper's) ...")
        from driftlab.experiments.beyond import run_all

        beyond = run_all(jobs, QUICK_BEYOND if quick else None)
        (tmp / "beyond.json").write_text(json.dumps(beyond, indent=1, default=float) + "\n", encoding="utf-8")
        rep = build_report(tmp, plants, status, quick, jobs, time.perf_counter() - t0, beyond)
        (tmp / "report.md").write_text(rep.markdown(), encoding="utf-8")
        (tmp / "report.html").write_text(rep.html("driftlab reproduce"), encoding="utf-8")
        (tmp / "status.json").write_text(json.dumps({n: {k: v for k, v in s.items() if k != "trace"}
                                                     for n, s in status.items()}, indent=2) + "\n", encoding="utf-8")
    echo(f"reproduce: report in {dest / 'report.md'} and {dest / 'report.html'} ({time.perf_counter() - t0:.1f} s)")
    return dest
