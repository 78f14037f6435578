"""Per-lap and per-section lateral errors of a run on any path (not in the paper, which reports whole runs).

A section is a stretch of the path that is straight (|kappa| < ``straight_kappa``) or a curve turning
one way (left or right); a curve is split where its curvature changes sign (the figure-8's crossing,
a chicane), and a straight shorter than ``min_straight`` is shared by its neighbours, split at its middle
(at either end of the path it goes whole to its one neighbour).

Not in the paper: both thresholds are for the paper's car; a run of another car has them scaled as every other
length of it is (dynamic similarity, :func:`driftlab.vehicles.froude_scaled`), by its ``scale`` l = L / L_paper
of the wheelbases: straight below STRAIGHT_KAPPA / l, shortest straight MIN_STRAIGHT l (:func:`scaled_thresholds`),
so a track drawn for a 1/10-scale car is cut as the full-size track is, and a full-size path with a tight hairpin
keeps the paper car's thresholds (docs/paths.md).
"""

from __future__ import annotations

import math

import numpy as np

STRAIGHT_KAPPA = 1.0 / 200.0
"""Curvature below which the path counts as straight, 1/m (radius above 200 m)."""
MIN_STRAIGHT = 5.0
"""Shorter straights (m) are not sections of their own (a curvature reversal passes through zero)."""
DS = 0.1
"""Spacing (m) the curvature is sampled at, at the paper's scale (scaled like MIN_STRAIGHT)."""


def scaled_thresholds(scale: float = 1.0) -> tuple[float, float, float]:
    """(straight_kappa 1/m, min_straight m, sample spacing m) for a car of ``scale`` = L / L_paper (its wheelbase
    over the paper car's): the module's constants as lengths of that car (module doc)."""
    return STRAIGHT_KAPPA / scale, MIN_STRAIGHT * scale, DS * scale


def sections(path, s_end: float | None = None, straight_kappa: float | None = None, min_straight: float | None = None,
             ds: float | None = None, scale: float = 1.0) -> list[dict]:
    """The sections of ``path`` over ``[0, s_end]`` (default: one lap of a closed path, the whole of a finite
    one), in driving order: dicts with ``kind`` ("straight" | "curve"), ``turn`` ("left" | "right" | None),
    ``s_start`` and ``s_end`` (m), ``max_abs_kappa`` (1/m). Thresholds not given: :func:`scaled_thresholds` of the
    car's ``scale`` (L / L_paper)."""
    if s_end is None:
        s_end = path.length
    if not math.isfinite(s_end):
        raise ValueError("sections of an unending path need s_end")
    scaled = scaled_thresholds(scale)
    straight_kappa, min_straight, ds = (scaled[i] if v is None else v for i, v in enumerate((straight_kappa,
                                                                                               min_straight, ds)))
    s = np.linspace(0.0, s_end, max(int(math.ceil(s_end / ds)), 1) + 1)
    k = path.kappa_ahead(0.0, s)
    cls = np.where(np.abs(k) < straight_kappa, 0, np.sign(k)).astype(int)
    # runs of one class: [start index, end index)
    cuts = np.concatenate(([0], np.nonzero(np.diff(cls))[0] + 1, [len(s)]))
    runs = [[int(cls[a]), s[a], s[b] if b < len(s) else s[-1]] for a, b in zip(cuts[:-1], cuts[1:])]
    # a short straight is shared by its neighbours (split at its middle), or given whole to its only one
    merged: list[list] = []
    for i, (c, a, b) in enumerate(runs):
        if c == 0 and b - a < min_straight and len(runs) > 1:
            if i == 0:
                runs[1][1] = a
                continue
            mid = 0.5 * (a + b) if i < len(runs) - 1 else b
            merged[-1][2] = mid
            if i < len(runs) - 1:
                runs[i + 1][1] = mid
            continue
        if merged and merged[-1][0] == c:
            merged[-1][2] = b
        else:
            merged.append([c, a, b])
    out = []
    for c, a, b in merged:
        inside = (s >= a) & (s <= b)
        out.append({"kind": "straight" if c == 0 else "curve", "turn": {0: None, 1: "left", -1: "right"}[c],
                    "s_start": float(a), "s_end": float(b), "max_abs_kappa": float(np.max(np.abs(k[inside])))})
    return out


def _errors(e: np.ndarray) -> dict:
    if len(e) == 0:
        return {"rms_lateral_error": None, "max_abs_lateral_error": None}
    return {"rms_lateral_error": float(np.sqrt(np.mean(e ** 2))), "max_abs_lateral_error": float(np.max(np.abs(e)))}


def arc_length_of_run(columns: dict, path) -> np.ndarray:
    """Arc length (m) of the true position's projection at every row, projected in driving order from s = 0
    (as the closed loop does; equal to its ``s_true``)."""
    s_prev, out = 0.0, np.empty(len(columns["x"]))
    for i, (x, y) in enumerate(zip(columns["x"], columns["y"])):
        s_prev = path.project(float(x), float(y), s_prev).s
        out[i] = s_prev
    return out


def path_metrics(columns: dict, path, straight_kappa: float | None = None, min_straight: float | None = None,
                 scale: float = 1.0) -> dict:
    """Lateral error of a run by lap and by section of ``path``.

    ``columns``: the run's arrays ``t`` (s) and ``e_d_true`` (m), and either ``s_true`` (m, the arc length of
    the true position's projection, as :class:`driftlab.sim.ClosedLoop` tracks it) or ``x``, ``y`` (m), from
    which it is recomputed by :func:`arc_length_of_run`. Rows whose e_d_true is not finite are ignored.
    Call it as ``metrics.update(path_metrics(result.columns, result.path)["summary"])`` and keep ``laps`` and
    ``sections`` as lists in metrics.json if wanted. ``scale``: the car's L / L_paper (:func:`sections`).

    Returns ``{"summary": {...}, "laps": [...], "sections": [...]}``:

    - ``summary``: ``laps_completed``, ``lap_times`` (s, complete laps only; [] on an open path),
      ``straight_rms_lateral_error``, ``straight_max_abs_lateral_error``, ``curve_rms_lateral_error``,
      ``curve_max_abs_lateral_error`` (m; None where the run never was on such a section), ``straight_time``,
      ``curve_time`` (s spent on each).
    - ``laps`` (closed paths): per lap driven, ``lap`` (from 1), ``t_start``, ``t_end`` (s, when the lap's
      end was first reached, else the run's last row), ``lap_time`` (s, None if incomplete), ``complete``,
      ``rms_lateral_error``, ``max_abs_lateral_error`` (m).
    - ``sections``: per section driven (each lap again), the :func:`sections` fields plus ``lap`` (None on an
      open path), ``t_start``, ``t_end`` (s) and the section's RMS and max |e_d| (m).
    """
    t = np.asarray(columns["t"], dtype=float)
    e = np.asarray(columns["e_d_true"], dtype=float)
    s = np.asarray(columns["s_true"], dtype=float) if "s_true" in columns else arc_length_of_run(columns, path)
    ok = np.isfinite(e) & np.isfinite(s)
    t, e, s = t[ok], e[ok], s[ok]
    if len(t) == 0:
        empty = {"rms_lateral_error": None, "max_abs_lateral_error": None}
        summary = {"laps_completed": 0, "lap_times": []}
        for name in ("straight", "curve"):
            summary.update({f"{name}_{k}": v for k, v in empty.items()} | {f"{name}_time": 0.0})
        return {"summary": summary, "laps": [], "sections": []}
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    lap_len = path.length if path.closed else math.inf
    lap_of = np.floor(s / lap_len).astype(int) if path.closed else np.zeros(len(s), dtype=int)
    s_in_lap = s - lap_of * lap_len if path.closed else s
    s_reach = path.length if path.closed else (float(np.max(s)) if len(s) else 0.0)
    secs = sections(path, s_reach if math.isfinite(s_reach) else float(np.max(s)), straight_kappa, min_straight,
                    scale=scale)
    bounds = np.array([sec["s_end"] for sec in secs])
    sec_of = np.minimum(np.searchsorted(bounds, s_in_lap, side="left"), len(secs) - 1) if secs else np.zeros(0, int)

    laps = []
    if path.closed and len(s):
        for n in range(int(lap_of.max()) + 1):
            done = np.nonzero(s >= (n + 1) * lap_len)[0]
            began = np.nonzero(s >= n * lap_len)[0]
            t0 = 0.0 if n == 0 else float(t[began[0]])
            t1 = float(t[done[0]]) if len(done) else float(t[-1]) + dt
            laps.append({"lap": n + 1, "t_start": t0, "t_end": t1, "complete": bool(len(done)),
                         "lap_time": t1 - t0 if len(done) else None, **_errors(e[lap_of == n])})

    driven = []
    for key in dict.fromkeys(zip(lap_of.tolist(), sec_of.tolist())):
        rows = (lap_of == key[0]) & (sec_of == key[1])
        driven.append({**secs[key[1]], "lap": key[0] + 1 if path.closed else None, "t_start": float(t[rows][0]),
                       "t_end": float(t[rows][-1]) + dt, **_errors(e[rows])})

    kind = np.array([secs[i]["kind"] for i in sec_of]) if len(sec_of) else np.array([], dtype=str)
    summary = {"laps_completed": sum(lap["complete"] for lap in laps),
               "lap_times": [lap["lap_time"] for lap in laps if lap["complete"]]}
    for name in ("straight", "curve"):
        part = _errors(e[kind == name])
        summary[f"{name}_rms_lateral_error"] = part["rms_lateral_error"]
        summary[f"{name}_max_abs_lateral_error"] = part["max_abs_lateral_error"]
        summary[f"{name}_time"] = float(np.sum(kind == name) * dt)
    return {"summary": summary, "laps": laps, "sections": driven}
