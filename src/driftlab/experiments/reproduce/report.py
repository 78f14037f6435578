"""The report of ``driftlab reproduce``: Markdown and self-contained HTML, built only from the run folders."""

from __future__ import annotations

import base64
import html
import json
import math
import os
from pathlib import Path

import numpy as np

from driftlab.experiments.reproduce.analysis import (OSC_FLOOR, OSC_RATIO, OSC_WINDOW, detect_phases, oscillation,
                                                     prediction_check, tail_window)
from driftlab.experiments.reproduce.figures import (fig_ablation, fig_lateral_forces, fig_phases, fig_prediction,
                                                    fig_spiral_errors)
from driftlab.experiments.reproduce.plan import MODES
from driftlab.experiments.reproduce.runs import load_run
from driftlab.paper import CIRCLE30 as PAPER_CIRCLE30, MODEL_VALIDATION as PAPER_TABLE3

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
    """The report of the jobs ``status`` (by name) whose folders are under ``root``, section by section."""
    rep = Report(root)
    figs = root / "figures"
    figs.mkdir(exist_ok=True)
    runs: dict[str, dict] = {}
    for name, st in status.items():
        if st.get("ok") and name != "validation":
            runs[name] = load_run(root / "runs" / name)
    circ = {p: runs.get(f"circle30-{p}-filtered") for p in plants}
    _intro(rep, plants, status, quick, jobs, wall)
    _table3(rep, root, status)
    _circle30(rep, circ, status, figs)
    _prediction(rep, circ, figs)
    _ablation(rep, plants, runs, figs)
    _phases(rep, circ, figs)
    _spiral(rep, plants, runs, figs)
    if beyond is not None:
        _beyond(rep, beyond, quick)
    _runs_table(rep, status, runs)
    return rep


def _intro(rep: Report, plants: list[str], status: dict[str, dict], quick: bool, jobs: int, wall: float) -> None:
    """Title, where the numbers come from, the runs that failed."""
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


def _table3(rep: Report, root: Path, status: dict[str, dict]) -> None:
    """Model validation: the paper's Table 3 beside ours."""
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


def _circle30(rep: Report, circ: dict[str, dict | None], status: dict[str, dict], figs: Path) -> None:
    """circle30 on each plant: the metrics table, the run figures, the lateral force gap."""
    rep.h(2, "Constant curvature: circle30 (R = 30 m, v_ref = 10 m/s, compensation filtered)")
    header = ["quantity", "paper"] + [f"ours, {p}" for p in circ]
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
        sel = tail_window(r["c"], float(r["c"]["t"][1] - r["c"]["t"][0]), 20.0)
        gap_f = float(np.mean(r["c"]["FYf_cmd"][sel] - r["c"]["FYf"][sel]))
        gap_r = float(np.mean(r["c"]["FYr_cmd"][sel] - r["c"]["FYr"][sel]))
        dmax = math.radians(r_cfg_delta_max(d))
        sat_r = float(np.mean(np.abs(r["c"]["delta_r"][sel]) >= dmax - 1e-6))
        sat_f = float(np.mean(np.abs(r["c"]["delta_f"][sel]) >= dmax - 1e-6))
        rep.p(f"Mean commanded minus actual lateral force over the steady window: front {gap_f:+.0f} N, rear {gap_r:+.0f} N "
              f"(the paper reports deviations of a few hundred newtons on the front axle). Share of the steady window with "
              f"the steering at its limit ({math.degrees(dmax):g} deg): front {100 * sat_f:.0f} %, rear {100 * sat_r:.0f} %.")


def _prediction(rep: Report, circ: dict[str, dict | None], figs: Path) -> None:
    """The MPC's prediction over its horizon against what happened (cf. the paper's Fig. 11)."""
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


def _ablation(rep: Report, plants: list[str], runs: dict[str, dict], figs: Path) -> None:
    """Error compensation none / direct / filtered: oscillation measures per plant."""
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


def _phases(rep: Report, circ: dict[str, dict | None], figs: Path) -> None:
    """The three phases of drift entry, detected by the rules of the package docstring."""
    from driftlab.results import PATH_FILE, read_timeseries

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


def _spiral(rep: Report, plants: list[str], runs: dict[str, dict], figs: Path) -> None:
    """Variable curvature: the spiral on each plant."""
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


def _beyond(rep: Report, beyond: list[dict], quick: bool) -> None:
    """Beyond the paper: the sideslip-reference controller beside the paper's (not in the paper)."""
    from driftlab.experiments import beyond as bd

    rep.h(2, "Beyond the paper: a commanded sideslip (not in the paper)")
    rep.p("The sideslip-reference MPC (`sideslip-mpc`, docs/sideslip-mpc.md) beside the paper's controller, "
          "on the double-track plant with the controller's belief at mu = 1.0 and the road's mu as given. "
          + bd.__doc__.split("\n\n")[1].replace("\n", " ")
          + (" Quick mode: shortened runs, not the paper's durations." if quick else ""))
    rep.table(*_md_table(bd.table(beyond)))


def _runs_table(rep: Report, status: dict[str, dict], runs: dict[str, dict]) -> None:
    """Every job: its status, the run status of its metrics.json, its wall time and folder."""
    rep.h(2, "Runs")
    rep.table(["run", "job", "run status (metrics.json)", "wall time (s)", "folder"],
              [[n, "ok" if s.get("ok") else "failed",
                runs[n]["metrics"].get("status", "?") if n in runs else "-",
                f"{s.get('wall_s', 0):.1f}", f"runs/{n}" if n != "validation" else "validation"] for n, s in status.items()])
