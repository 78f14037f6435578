"""Measures the report derives from saved runs: oscillation, drift-entry phases, the prediction check
(definitions in :mod:`driftlab.experiments.reproduce`'s docstring)."""

from __future__ import annotations

import math

import numpy as np

from driftlab.sim import steady_mask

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



def tail_window(c: dict, T: float, seconds: float) -> np.ndarray:
    """The last ``seconds`` of a run, or its last half when it is shorter than twice that."""
    t = c["t"]
    span = t[-1] + T - t[0]
    return steady_mask(t, T, seconds if span >= 2 * seconds else 0.5 * span)


def oscillation(c: dict, T: float) -> dict:
    """RMS of the first differences over the last OSC_WINDOW s (or the last half of the run)."""
    sel = tail_window(c, T, OSC_WINDOW)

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
    steady = tail_window(c, T, 20.0)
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

