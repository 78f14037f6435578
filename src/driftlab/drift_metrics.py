"""Which of a run's metrics mean something on its path (not in the paper; issue 21 row 12).

The paper's metrics are for a circle: averages over the last seconds of a run, where the vehicle holds one
drift. On a path that changes under the vehicle (a figure-8, a track) there is no such state, and a
sideslip reference the vehicle cannot reach is still "followed" with an error nobody reads. This module adds,
in one place:

- ``steady_state_exists``: the path's curvature (and the commanded sideslip, if any) is constant over the
  steady window, so the ``steady_*`` metrics describe a state; else the CLI reports per-section ones
  (``curve_mean_abs_beta_deg``, ``straight_mean_abs_beta_deg`` with the section errors of path_metrics);
- where the controller commands a sideslip (column ``beta_ref``): ``drift_onset_time`` from the command
  (the first time beta reaches ONSET_FRACTION of a commanded drift of at least DRIFT_BETA_MIN_DEG, with its
  sign), replacing the sign rule of :func:`driftlab.sim.compute_metrics` (beta opposite to omega until the end),
  which a sideslip that crosses zero at every curve reversal pushes to the last reversal;
  ``steady_beta_ref_deg`` (mean commanded sideslip over the steady window) and ``beta_ref_held``: whether the
  error stays within BETA_HELD_DEG (steady error where a steady state exists, else the mean |error| outside
  the reversals: ``beta_ref_hold_measure`` names it, :func:`hold_measure` defines it); ``steady_state_missing``
  says why there is no steady state.
"""

from __future__ import annotations

import math

import numpy as np

KAPPA_STEADY_REL = 0.01
"""The path's curvature is constant over a window when it varies by at most this share of its largest |kappa|..."""
KAPPA_STEADY_ABS = 1e-4
"""... plus this, 1/m (a straight's curvature is zero to round-off)."""
BETA_REF_STEADY_DEG = 0.1
"""The commanded sideslip is constant over a window when it varies by at most this, deg."""
DRIFT_BETA_MIN_DEG = 5.0
"""A commanded sideslip of at least this (deg) is a drift; a smaller one is grip-level sideslip."""
ONSET_FRACTION = 0.5
"""The drift has begun when |beta| has reached this share of the commanded |beta_ref|, with its sign."""
HOLD_MIN_S = 2.0
"""s: the least time beta_ref_held is judged over once the start-up is left out (as long as a reversal's settle,
REVERSAL_SETTLE: a shorter mean is one of an error still settling); a shorter run is not judged (said so)."""
BETA_HELD_DEG = 2.0
"""A commanded sideslip counts as held when the error beta - beta_ref stays within this, deg (10x issue 10's
0.2 deg acceptance on the circle: beyond it the car holds another drift than asked)."""


def steady_state_missing(kappa: np.ndarray, beta_ref: np.ndarray | None = None) -> str | None:
    """Why curvature ``kappa`` (1/m) and commanded sideslip ``beta_ref`` (rad), sampled over the steady window,
    hold no steady state (see the constants above), in words; None where they are constant."""
    if len(kappa) == 0 or not np.all(np.isfinite(kappa)):
        return "the path is not followed over it"
    if np.ptp(kappa) > KAPPA_STEADY_REL * float(np.max(np.abs(kappa))) + KAPPA_STEADY_ABS:
        return "the path's curvature varies over it"
    if beta_ref is not None and not float(np.degrees(np.ptp(beta_ref))) <= BETA_REF_STEADY_DEG:
        return "beta_ref varies over it"
    return None


def steady_state_exists(kappa: np.ndarray, beta_ref: np.ndarray | None = None) -> bool:
    """Whether :func:`steady_state_missing` finds no reason: ``kappa`` and ``beta_ref`` are constant."""
    return steady_state_missing(kappa, beta_ref) is None


def hold_measure(exists: bool) -> tuple[str, str, str]:
    """The quantity ``beta_ref_held`` is judged on: (metrics key, short name, definition). With a steady state the
    steady error (signed), else the mean |error| outside the reversals."""
    from driftlab.sim import REVERSAL_SETTLE, STEADY_WINDOW  # here: sim imports this module

    if exists:
        return ("steady_beta_error_deg", "steady beta - beta_ref",
                f"the mean of beta - beta_ref over the steady window (the run's last {STEADY_WINDOW:g} s)")
    return ("mean_abs_beta_error_outside_reversals_deg", "mean|beta - beta_ref| outside reversals",
            f"the mean of |beta - beta_ref| over the run, the {REVERSAL_SETTLE:g} s after each reversal of beta_ref "
            "left out")


def commanded_drift_onset(t: np.ndarray, beta: np.ndarray, beta_ref: np.ndarray) -> float | None:
    """The first time (s) a drift was commanded (|beta_ref| >= DRIFT_BETA_MIN_DEG) and beta had reached
    ONSET_FRACTION of it with its sign; None if never."""
    ref = np.abs(beta_ref)
    hit = ((ref >= math.radians(DRIFT_BETA_MIN_DEG)) & (beta * beta_ref > 0)
           & (np.abs(beta) >= ONSET_FRACTION * ref))
    k = np.nonzero(hit)[0]
    return float(t[k[0]]) if len(k) else None


def steady_mean_deg(beta_ref: np.ndarray) -> float | None:
    """Mean of ``beta_ref`` (rad) in deg where it is commanded (not NaN); None where it is nowhere."""
    on = np.isfinite(beta_ref)
    return float(np.degrees(np.mean(beta_ref[on]))) if on.any() else None


def section_beta(c: dict, sections: list[dict]) -> dict:
    """Mean |beta| (deg) over the rows on curve and on straight sections (``sections``: path_metrics')."""
    t, beta = c["t"], np.abs(np.degrees(c["beta"]))
    out = {}
    for kind in ("curve", "straight"):
        rows = np.zeros(len(t), dtype=bool)
        for sec in sections:
            if sec["kind"] == kind:
                rows |= (t >= sec["t_start"] - 1e-9) & (t < sec["t_end"] - 1e-9)
        out[f"{kind}_mean_abs_beta_deg"] = float(np.mean(beta[rows])) if rows.any() else None
    return out


def drift_metrics(c: dict, T: float, path, metrics: dict) -> dict:
    """The metrics above for a run with columns ``c`` (t, beta, s_true, beta_ref where commanded) on ``path`` (None:
    the controller's own course, whose held drift's circle has one curvature where ``c``'s e_d_true is finite),
    controller step ``T`` (s); ``metrics``: the run's others (steady_window_s, sections,
    steady_beta_error_deg, mean_abs_beta_error_outside_reversals_deg)."""
    from driftlab.sim import steady_mask  # here: sim imports this module

    t = c["t"]
    steady = steady_mask(t, T, metrics["steady_window_s"])  # the rows compute_metrics averages over
    if path is None:  # a controller's own course (excite): its held drift's circle, where it logs e_d to one
        kappa_steady = np.where(np.isfinite(c["e_d_true"][steady]), 0.0, np.nan)
    else:
        kappa_steady = path.kappa_ahead(0.0, c["s_true"][steady])
    has_ref = "beta_ref" in c and len(c["beta_ref"]) == len(c["t"]) and bool(np.isfinite(c["beta_ref"]).any())
    missing = steady_state_missing(kappa_steady, c["beta_ref"][steady] if has_ref else None)
    out: dict = {"steady_state_exists": missing is None, "steady_state_missing": missing,
                 **section_beta(c, metrics.get("sections") or [])}
    if not has_ref:
        return out
    key = hold_measure(missing is None)[0]
    onset = commanded_drift_onset(c["t"], c["beta"], c["beta_ref"])
    since, error, span = start_up_left_out(c, T, onset, key)
    short = error is None or span < HOLD_MIN_S - 1e-9
    out.update({
        "beta_ref_hold_measure": key,
        "drift_onset_time": onset,
        "drift_onset_rule": "commanded",
        "steady_beta_ref_deg": steady_mean_deg(c["beta_ref"][steady]),
        "beta_ref_hold_since_s": since,
        "beta_ref_hold_error_deg": error,
        "beta_ref_held": None if short else bool(abs(error) <= BETA_HELD_DEG),
        "beta_ref_hold_tolerance_deg": BETA_HELD_DEG,
    })
    if short:
        out["beta_ref_hold_missing"] = hold_missing(onset, since, span)
    return out


def hold_missing(onset: float | None, since: float, span: float) -> str:
    """Why the hold of beta_ref is not judged: the ``span`` s judged, from ``since`` (s), are under HOLD_MIN_S; the
    start-up left out where the commanded drift began at ``onset`` (s), none where it never began (None)."""
    if onset is None:
        return (f"the commanded drift never began (beta never reached {ONSET_FRACTION:g} of beta_ref with its sign), "
                f"so no start-up is left out, and the run's {max(span, 0.0):.2f} s judged are under the "
                f"{HOLD_MIN_S:g} s the hold is judged over")
    from driftlab.sim import REVERSAL_SETTLE  # here: sim imports this module

    return (f"the commanded drift began at t = {onset:.2f} s and its start-up is left out until t = {since:.2f} s "
            f"(onset + {REVERSAL_SETTLE:g} s); the {max(span, 0.0):.2f} s after it are under the {HOLD_MIN_S:g} s "
            "the hold is judged over")


def start_up_left_out(c: dict, T: float, onset: float | None, key: str) -> tuple[float, float | None, float]:
    """(since, error, seconds): the measure ``key`` of :func:`hold_measure` over the rows from ``since`` on, the start-up
    left out (docs/metrics.md, M.4): until the commanded drift's ``onset`` plus REVERSAL_SETTLE s (a start from beta 0
    is the swing of half a reversal), the run's start where the drift never began (then it is judged whole)."""
    from driftlab.sim import REVERSAL_SETTLE, beta_reference_metrics  # here: sim imports this module

    since = float(c["t"][0]) if onset is None else onset + REVERSAL_SETTLE
    judged = beta_reference_metrics(c, T, since)
    seconds = judged["steady_beta_error_s" if key == "steady_beta_error_deg" else "outside_reversals_s"]
    return since, judged[key], seconds
