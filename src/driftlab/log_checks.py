"""Checks of a log before identification: its CSV cells, its time base, its units, its columns (not in the paper;
docs/identification.md, "What a log may hold"). Each refusal is one line (DriftlabInputError); what is dropped or
split is said in a note. A row is named by its line of the file, 1-based, the header line 1 (blank lines counted
as the file has them); a log without lines (an MCAP file's messages) by its sample, 1-based.
"""

from __future__ import annotations

import csv
import math

import numpy as np

from driftlab.errors import DriftlabInputError

MISSING = frozenset({"", "nan", "na", "n/a", "null", "none"})
"""Cells (stripped, any case) read as missing: their row is dropped, as a NaN's."""
GAP_FACTOR = 1.5
"""A step longer than this many median steps is a gap: the log is split there and no step is fitted across it."""
STEP_MAX = 0.5
"""s: a vehicle log's median step at most (2 Hz); a longer one is refused (eq. 1's transients are shorter)."""
TIME_UNITS = (("milliseconds", 1e3), ("microseconds", 1e6), ("nanoseconds", 1e9))
STEP_MIN = 1e-4
"""s: the shortest median step a t in another unit is taken to mean (10 kHz)."""
ACCEL_MAX_G = 2.0
"""The log's resultant acceleration, in g, that no tyre on a flat road gives (|a| <= mu g, (I.6), mu < 2)."""
ACCEL_QUANTILE = 0.95
"""The share of steps whose |a| is compared with ACCEL_MAX_G (a few noisy differences do not refuse a log)."""
SPEED_UNITS = (("km/h", 3.6), ("mph", 2.23694))
"""Speed units told apart by the distance x, y cover (the speed's integral over it is the factor)."""
DEG = math.degrees(1.0)
UNIT_FIXES = (("v looks like km/h", "v in km/h", 3.6, 1.0, 1.0),
              ("omega looks like deg/s", "omega in deg/s", 1.0, 1.0, DEG),
              ("beta and omega look like degrees", "beta, omega in deg", 1.0, DEG, DEG),
              ("beta looks like degrees", "beta in deg", 1.0, DEG, 1.0))
"""(what, the unit read, divisor of v, of beta, of omega): the unit mistakes the acceleration check tries, in this
order (km/h first: a CAN bus's speed); the first that brings the log within ACCEL_MAX_G is named."""
ANGLE_MAX = {"beta": math.pi, "delta_f": 0.5 * math.pi, "delta_r": 0.5 * math.pi}
"""rad: |beta| of atan2(v_y, v_x) and a wheel's steering angle cannot exceed these; a log beyond reads degrees."""
G = 9.81
PATH_TOL = 0.15
"""The share by which the speed's integral may differ from the distance x, y cover before v is refused."""
LINE = "_line"
"""The column :func:`read_csv` adds: each row's line of the file (1-based, the header line 1); :func:`checked`
names rows by it and drops it. A log's own column of this name is refused."""
WHERE = "lines of the file, the header line 1"
"""What a row's number in a message counts (said in the message)."""
WHEELS = {"torque_f": ("torque_fl", "torque_fr"), "torque_r": ("torque_rl", "torque_rr")}
"""Per-wheel torques (columns.py's ``{w}`` names) summed into the axle's, where the axle's is not logged."""


RESAMPLE_TOL = 1e-7
"""A second difference of a column within this share of its largest |value| is zero (a CSV's 10 significant digits
round at 5e-10 of it): the column is a straight line over those three samples."""
RESAMPLE_MOVING = 1e3
"""...counted only where the column moves, both its steps over RESAMPLE_MOVING x that tolerance (a held value or
a constant is a straight line in any log)."""
RESAMPLE_SHARE = 0.95
"""A log is linearly resampled at ratio p where this share of its kinks (a nonzero second difference of a moving
column) fall on one phase of every p-th sample (a sampled log's kinks fall on every phase)..."""
RESAMPLE_STRAIGHT = 0.5
"""...and most of its moving steps are straight (an interpolation at ratio p is straight on (p - 1) / p of them)..."""
RESAMPLE_MIN_KINKS = 20
"""...from at least this many kinks."""
RESAMPLE_MAX_RATIO = 50
"""The largest ratio tried (a 2 Hz log at 100 Hz)."""
WARNING = "warning: "
"""A note that starts so is a warning (the CLI prints it as one)."""


def resampled(log: dict[str, np.ndarray], dt: np.ndarray) -> str | None:
    """One warning line where ``log`` (steps ``dt``, s) looks linearly interpolated from a lower rate: the kinks of
    its moving columns (RESAMPLE_TOL, RESAMPLE_MOVING) on one phase of every p-th sample (RESAMPLE_SHARE), most
    steps straight (RESAMPLE_STRAIGHT): an original rate of about 1 / (p median dt). None otherwise. The fit's
    rates and one-step predictions between two original samples are then the interpolation's, not the car's."""
    kinks, straight = [], 0
    for c in _fit_columns(log):
        x = np.asarray(log[c], dtype=float)
        top = float(np.max(np.abs(x))) if len(x) > 2 else 0.0
        if c == "t" or top == 0.0:
            continue
        tol = RESAMPLE_TOL * top
        d1 = np.diff(x)
        moving = (np.abs(d1[:-1]) > RESAMPLE_MOVING * tol) & (np.abs(d1[1:]) > RESAMPLE_MOVING * tol)
        kink = moving & (np.abs(np.diff(d1)) > tol)
        kinks.append(np.flatnonzero(kink) + 1)
        straight += int(np.count_nonzero(moving & ~kink))
    k = np.concatenate(kinks) if kinks else np.empty(0, dtype=int)
    if len(k) < RESAMPLE_MIN_KINKS or straight < RESAMPLE_STRAIGHT * (straight + len(k)):
        return None
    # the largest ratio on one phase: kinks every 10th sample are on one phase of every 2nd and 5th too. The phase is
    # of the sample's time on the median step's grid, not of its row: a few dropped rows shift every later row
    step = float(np.median(dt))
    slot = np.rint((np.asarray(log["t"], dtype=float)[k] - float(log["t"][0])) / step).astype(int)
    ratios = [p for p in range(2, RESAMPLE_MAX_RATIO + 1) if np.bincount(slot % p).max() >= RESAMPLE_SHARE * len(k)]
    if not ratios:
        return None
    p = ratios[-1]
    share = straight / (straight + len(k))
    return (f"{WARNING}the log looks resampled from about {1 / (p * step):.3g} Hz: its moving columns bend at one "
            f"sample in {p} only ({100 * share:.0f} % of their steps have a zero second difference), a linear "
            f"interpolation to {1 / step:.3g} Hz; the fit then reads the interpolation's rates, not the car's: give "
            "the log at its original rate")


def _fit_columns(names) -> list[str]:
    from driftlab.identify import LOG_COLUMNS

    wanted = {*LOG_COLUMNS, "vx", "vy", *(w for pair in WHEELS.values() for w in pair)}
    return [n for n in names if n in wanted]


def read_csv(path) -> dict[str, np.ndarray]:
    """A CSV log's columns (header names stripped; a MISSING cell as NaN). One line for a header that is not
    comma-separated, a repeated name, a row of another length or a cell that is not a number."""
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        rows, lines = [], []
        for row in reader:  # line_num: the file's line where the row ends (a quoted cell may span lines)
            rows.append(row)
            lines.append(reader.line_num)
    if not rows:
        raise DriftlabInputError(f"log {path} is empty: a CSV needs a header row")
    header = [h.strip() for h in rows[0]]
    if len(header) == 1 and any(s in header[0] for s in ";\t"):
        raise DriftlabInputError(f"log {path}: its header {header[0][:60]!r} is one cell; columns must be "
                                 "separated by commas")
    dup = next((h for i, h in enumerate(header) if h in header[:i]), None)
    if dup is not None:
        raise DriftlabInputError(f"log {path}: column {dup!r} appears twice in the header")
    if LINE in header:
        raise DriftlabInputError(f"log {path}: column {LINE!r} is reserved (the reader's line numbers); rename it")
    data = np.full((len(rows) - 1, len(header)), np.nan)
    at = np.zeros(len(rows) - 1)
    n = 0
    for row, k in zip(rows[1:], lines[1:]):
        if not any(c.strip() for c in row):
            continue  # a blank line
        if len(row) != len(header):
            raise DriftlabInputError(f"log {path}: line {k} has {len(row)} cells, the header {len(header)} "
                                     f"({WHERE})")
        for j, cell in enumerate(row):
            c = cell.strip()
            if c.lower() in MISSING:
                continue
            try:
                data[n, j] = float(c)
            except ValueError:
                raise DriftlabInputError(f"log {path}: line {k}, column {header[j]!r}: {c[:30]!r} is not a number "
                                         f"(SI units, rad; {WHERE})") from None
        at[n] = k
        n += 1
    return {**{h: data[:n, j] for j, h in enumerate(header)}, LINE: at[:n]}


def checked(log: dict[str, np.ndarray], source, notes: list[str]) -> dict[str, np.ndarray]:
    """``log`` ready to fit: body velocities and per-wheel torques turned into the fit's columns; rows with a
    missing or non-finite cell in a column the fit reads dropped, and exact repeats of the previous row; t
    refused where it is not increasing, repeats with other values, or looks like another unit than s; gaps
    noted (:func:`within_segments` leaves them out); v refused where it looks like another unit than m/s.
    What was dropped or split is appended to ``notes``."""
    log = _derived(log)
    names = _fit_columns(log)
    if "t" not in log:
        from driftlab.identify import LOG_COLUMNS

        raise DriftlabInputError(f"log {source} has no column 't' (s); its columns: {', '.join(sorted(c for c in log if c != LINE)) or 'none'}; "
                                 f"a log needs {', '.join(LOG_COLUMNS)} (SI units, rad; docs/identification.md)")
    lines = log.pop(LINE, None)
    rows = np.arange(1, len(log["t"]) + 1) if lines is None else np.asarray(lines, dtype=int)
    row, where = ("sample", "") if lines is None else ("line", f"; {WHERE}")
    table = np.column_stack([np.asarray(log[c], dtype=float) for c in names]) if names else np.empty((0, 0))
    bad = ~np.all(np.isfinite(table), axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        notes.append(f"dropped {int(bad.sum())} row(s) with a missing or non-finite cell (first: {row} {rows[k]}, "
                     f"column {names[int(np.argmax(~np.isfinite(table[k])))]!r}{where}); no step is fitted across them")
    log, rows, table = {c: np.asarray(v)[~bad] for c, v in log.items()}, rows[~bad], table[~bad]
    if len(rows) < 2:
        raise DriftlabInputError(f"log {source} has {len(rows)} complete row(s): nothing to fit")
    t = log["t"]
    dt = np.diff(t)
    if (dt < 0).any():
        k = int(np.argmax(dt < 0))
        raise DriftlabInputError(f"t is not increasing at {row} {rows[k + 1]} of {source} ({t[k + 1]:g} s after "
                                 f"{t[k]:g} s at {row} {rows[k]}{where}): the rows must be in time order")
    same = np.concatenate(([False], dt == 0))
    if same.any():
        k = int(np.argmax(same))
        if not np.all(table[same] == table[np.flatnonzero(same) - 1]):
            diff = next(i for i in np.flatnonzero(same) if np.any(table[i] != table[i - 1]))
            raise DriftlabInputError(f"t repeats at {row} {rows[diff]} of {source} ({t[diff]:g} s, as {row} "
                                     f"{rows[diff - 1]}{where}) with other values: one time, two states")
        notes.append(f"dropped {int(same.sum())} row(s) repeating the previous row (first: {row} {rows[k]}{where})")
        log, rows = {c: np.asarray(v)[~same] for c, v in log.items()}, rows[~same]
        t, dt = log["t"], np.diff(log["t"])
        if len(rows) < 2:
            raise DriftlabInputError(f"log {source} has {len(rows)} distinct row(s): nothing to fit")
    _check_step(float(np.median(dt)), source)
    gaps = np.flatnonzero(~within_segments(dt))
    if len(gaps):
        k = gaps[int(np.argmax(dt[gaps]))]
        notes.append(f"{len(gaps)} gap(s) (a step over {GAP_FACTOR:g} x the median {np.median(dt):.4g} s) split "
                     f"the log into {len(gaps) + 1} segments, no step fitted across one (largest: {dt[k]:.4g} s "
                     f"from {t[k] - t[0]:.4g} s into the log, {row} {rows[k]}{where})")
    _check_speed(log, dt, source)
    if (note := resampled(log, dt)) is not None:
        notes.append(note)
    return log


def within_segments(dt: np.ndarray) -> np.ndarray:
    """Whether each step of durations ``dt`` (s) lies within a segment: 0 < dt <= GAP_FACTOR times the median of
    the positive steps (a longer one is a gap: eq. 1 is not carried across missing rows)."""
    dt = np.asarray(dt, dtype=float)
    pos = dt[dt > 0]
    if not len(pos):
        return np.zeros(len(dt), dtype=bool)
    return (dt > 0) & (dt <= GAP_FACTOR * float(np.median(pos)))


def _check_step(step: float, source) -> None:
    """Refuse a median step over STEP_MAX s, naming the unit in which it is a vehicle log's."""
    if step <= STEP_MAX:
        return
    for name, factor in TIME_UNITS:
        if STEP_MIN <= step / factor <= STEP_MAX:
            raise DriftlabInputError(f"t looks like {name} (median step {step:g}: {step / factor:g} s in {name}; in "
                                     f"seconds a log below {1 / STEP_MAX:g} Hz): give t of {source} in seconds")
    raise DriftlabInputError(f"the median step of {source} is {step:g} s: a vehicle log needs at least "
                             f"{1 / STEP_MAX:g} Hz (t in seconds)")


def _check_speed(log: dict[str, np.ndarray], dt: np.ndarray, source) -> None:
    """Refuse a log in other units than m/s and rad: angles beyond ANGLE_MAX, a speed whose integral is not the
    distance x, y cover (where logged), a resultant acceleration of the centre of gravity |(v', v (beta' + omega))|
    (eq. 1's rates over m) beyond ACCEL_MAX_G g, naming the first of UNIT_FIXES that explains it."""
    if not all(c in log for c in ("v", "beta", "omega")):
        return
    for c, bound in ANGLE_MAX.items():
        if c in log and len(log[c]) and float(np.max(np.abs(log[c]))) > bound:
            raise DriftlabInputError(f"{c} looks like degrees ({source}: |{c}| reaches {np.max(np.abs(log[c])):.4g}, "
                                     f"beyond {bound:.4g} rad); give angles in rad")
    v, beta, omega = (np.asarray(log[c], dtype=float) for c in ("v", "beta", "omega"))
    seg = within_segments(dt)
    if not seg.any():
        return
    if "x" in log and "y" in log:
        dist = float(np.sum(np.hypot(np.diff(log["x"]), np.diff(log["y"]))[seg]))
        travel = float(np.sum((0.5 * np.abs(v[1:] + v[:-1]) * dt)[seg]))
        if dist > 0 and abs(travel / dist - 1.0) > PATH_TOL:
            ratio = travel / dist
            unit = next((f"v looks like {n}" for n, f in SPEED_UNITS if abs(ratio / f - 1.0) <= PATH_TOL),
                        "v disagrees with x, y")
            raise DriftlabInputError(f"{unit} ({source}: the speed's integral is {ratio:.2f} times the distance x, y "
                                     "cover); give v in m/s")
    top = _top_accel(v, beta, omega, dt, seg)
    if top <= ACCEL_MAX_G:
        return
    fixes = [(name, unit, _top_accel(v / fv, beta / fa, omega / fw, dt, seg)) for name, unit, fv, fa, fw in UNIT_FIXES]
    what = next((name for name, _, a in fixes if a <= ACCEL_MAX_G), "the log's units look wrong")
    tried = ", ".join(f"{a:.2f} g with {unit}" for _, unit, a in fixes)
    raise DriftlabInputError(f"{what} ({source}: the centre of gravity's acceleration |(v', v (beta' + omega))| reaches "
                             f"{top:.2f} g on {100 * (1 - ACCEL_QUANTILE):.0f} % of the steps, beyond the "
                             f"{ACCEL_MAX_G:g} g no tyre gives; {tried}): give v in m/s, beta in rad, omega in rad/s")


def _top_accel(v, beta, omega, dt, seg) -> float:
    """The ACCEL_QUANTILE of |(v', v (beta' + omega))| over the steps within segments, in g (eq. 1's rates)."""
    d = np.where(seg, dt, 1.0)
    vm = 0.5 * (v[1:] + v[:-1])
    a = np.hypot(np.diff(v) / d, vm * (np.diff(beta) / d + 0.5 * (omega[1:] + omega[:-1])))[seg]
    return float(np.quantile(a, ACCEL_QUANTILE)) / G


def _derived(log: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``log`` with beta, v from the body velocity (vx, vy) and axle torques from per-wheel ones, where the fit's
    own columns are not logged."""
    out = dict(log)
    if "vx" in out and "vy" in out and "v" not in out and "beta" not in out:
        vx, vy = np.asarray(out["vx"], dtype=float), np.asarray(out["vy"], dtype=float)
        out["v"], out["beta"] = np.hypot(vx, vy), np.arctan2(vy, vx)
    for axle, wheels in WHEELS.items():
        if axle not in out and all(w in out for w in wheels):
            out[axle] = np.asarray(out[wheels[0]], dtype=float) + np.asarray(out[wheels[1]], dtype=float)
    return out


def completed(log: dict[str, np.ndarray], vehicle) -> dict[str, np.ndarray]:
    """``log`` with the commands the body's drivetrain lacks (a rwd-fws car's delta_r and torque_f) as zeros where
    they are not logged (the plant applies zero there); one line naming a column the car needs and the log lacks."""
    from driftlab.drivetrain import FRONT, REAR, drivetrain_of
    from driftlab.identify import LOG_COLUMNS

    d = drivetrain_of(vehicle)
    has = {"delta_f": d.steered[FRONT], "delta_r": d.steered[REAR], "torque_f": d.driven[FRONT],
           "torque_r": d.driven[REAR]}
    out = dict(_derived(log))
    n = len(out["t"]) if "t" in out else 0
    for c, present in has.items():
        if c not in out and not present:
            out[c] = np.zeros(n)
    need = [c for c in LOG_COLUMNS if has.get(c, True)]
    missing = [c for c in need if c not in out]
    if missing:
        alt = {"beta": " (or vx, vy)", "v": " (or vx, vy)", **{a: f" (or {' + '.join(w)})" for a, w in WHEELS.items()}}
        raise DriftlabInputError(f"the log has no column {missing[0]!r}; a {d.name} car's log needs "
                                 + ", ".join(c + alt.get(c, "") for c in need))
    return out



METHOD_Z = 3.0
"""Two methods' estimates of a parameter further apart than this many standard errors of their difference (the two
fits' errors combined as independent) disagree beyond their uncertainty."""
METHOD_REL = 1e-3
"""...and by more than this share of the estimate: a smaller difference is below what a belief is used for."""


def method_disagreement(log: dict[str, np.ndarray], vehicle, fit, tire=None) -> str | None:
    """One line where the other residual of :data:`driftlab.identify.METHODS` fits ``log`` to a parameter beyond
    both fits' uncertainty (METHOD_Z, METHOD_REL): the largest such, else None (also where the other refuses).
    The standard errors are the residuals' noise, not a method's own error (rates: O(T^2) differences)."""
    from driftlab.identify import METHODS, fit_tyre

    other = next(m for m in METHODS if m != fit.method)
    try:
        alt = fit_tyre(log, vehicle, start=list(fit.values.values()), kind=fit.kind, fit_Iz="Iz" in fit.values,
                       method=other, tire=tire)  # from this fit: the same optimum sought, fewer iterations
    except DriftlabInputError:
        return None
    return disagreement(fit, alt)


def disagreement(fit, alt) -> str | None:
    """One line naming the parameter on which two fits of one log (two TyreFit of the same names) are furthest
    apart in standard errors of their difference, where beyond METHOD_Z and METHOD_REL; else None."""
    worst = None
    for name, a in fit.values.items():
        b = alt.values[name]
        sd = math.hypot(fit.uncertainty(name), alt.uncertainty(name))  # the bars identify prints (I.51)
        z = 0.0 if not math.isfinite(sd) or a == b else abs(a - b) / sd if sd > 0 else math.inf
        if z > METHOD_Z and abs(a - b) > METHOD_REL * abs(a) and (worst is None or z > worst[0]):
            worst = (z, name, a, b)
    if worst is None:
        return None
    z, name, a, b = worst
    return (f"--method {alt.method} gives {name} {b:.6g} +- {alt.uncertainty(name):.2g} where {fit.method} gives {a:.6g} "
            f"+- {fit.uncertainty(name):.2g} ({100 * (b / a - 1):+.1f} %, {z:.0f} standard errors apart): the standard errors "
            "are the residuals' noise, not the method's error (rates: the log's differences, exact to O(T^2), worst in "
            "fast transients; prediction: exact for a log of eq. 1); see docs/identification.md")
