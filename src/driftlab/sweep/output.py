"""A sweep's output: sweep.csv (one row per run), sweep.json (definition, summary, rows) and sweep.png."""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

SWEEP_FILES = ("sweep.csv", "sweep.json", "sweep.png")
E_D_METRICS = ("max_abs_lateral_error", "rms_lateral_error", "steady_state_lateral_error")

def columns_of(rows: list[dict], varied: list[str]) -> list[str]:
    """``run``, the varied keys, every scalar metric (first-seen order), ``status``, ``error``.

    Per-lap and per-section lists (``laps``, ``sections``, ``lap_times``) are not CSV cells: they stay in
    sweep.json's per-run rows."""
    cols = ["run", *varied]
    nested = {k for r in rows for k, v in r.items() if isinstance(v, (list, tuple, dict))}
    seen = set(cols) | {"status", "error", "_timing"} | nested
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    return cols + ["status", "error"]


def _cell(v: Any) -> str:
    if isinstance(v, np.generic):  # the plant's state comes as numpy scalars: their repr is not a number
        v = v.item()
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def rows_to_csv(rows: list[dict], cols: list[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    return buf.getvalue()


def _stats(values: list[float]) -> dict:
    a = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"n": 0}
    return {"n": int(a.size), "mean": float(np.mean(a)), "median": float(np.median(a)),
            "p90": float(np.percentile(a, 90)), "min": float(np.min(a)), "max": float(np.max(a))}


def summarize(rows: list[dict]) -> dict:
    """Success rate (fraction with status ok), status counts and the e_d statistics of the ok runs."""
    n = len(rows)
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    ok = [r for r in rows if r["status"] == "ok"]
    return {
        "runs": n,
        "success_rate": (len(ok) / n) if n else None,
        "status_counts": dict(sorted(counts.items())),
        "e_d_ok_runs": {k: _stats([r.get(k) for r in ok]) for k in E_D_METRICS},
    }


def _metric_array(rows: list[dict], key: str) -> np.ndarray:
    return np.array([r.get(key) if r["status"] == "ok" and r.get(key) is not None else np.nan for r in rows], float)


def plot_sweep(rows: list[dict], definition: dict, summary: dict, path: Path) -> None:
    """Heat maps for two varied keys, lines for one (or more), histograms for Monte Carlo."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    metrics = (("max_abs_lateral_error", "max|e_d| (m)"), ("rms_lateral_error", "RMS e_d (m)"))
    rate = summary["success_rate"]
    title = f"{definition['path']} on {definition['plant']}, controller {definition['controller']}: {summary['runs']} runs, " \
            f"success {100 * rate:.0f} %" if rate is not None else "no runs"
    if definition["mode"] == "monte_carlo":
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for ax, (key, label) in zip(axes, metrics):
            a = _metric_array(rows, key)
            a = a[np.isfinite(a)]
            if a.size:
                ax.hist(a, bins=max(5, min(30, int(np.sqrt(a.size)) * 2)), color="C0", edgecolor="white")
                ax.axvline(np.median(a), color="k", ls="--", lw=1, label=f"median {np.median(a):.3f}")
                ax.legend(fontsize=8)
            ax.set_xlabel(label + " (ok runs)")
            ax.set_ylabel("runs")
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # a count
    else:
        axes_def = definition["vary"]
        names = list(axes_def)
        if len(names) == 2:
            fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
            xs, ys = axes_def[names[0]], axes_def[names[1]]
            for ax, (key, label) in zip(axes, metrics):
                grid = _metric_array(rows, key).reshape(len(xs), len(ys)).T
                im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap="viridis",
                               extent=_extent(xs) + _extent(ys))
                ax.set_facecolor("0.85")
                for i, x in enumerate(xs):
                    for j, y in enumerate(ys):
                        g = grid[j, i]
                        ax.text(x, y, f"{g:.2f}" if np.isfinite(g) else "x", ha="center", va="center",
                                fontsize=7, color=_text_on(im, g) if np.isfinite(g) else "r")
                ax.set_xlabel(_key_label(names[0], definition))
                ax.set_ylabel(_key_label(names[1], definition))
                ax.set_title(label + " (red x on grey: not held)", fontsize=9)
                fig.colorbar(im, ax=ax)
        else:
            fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 4), squeeze=False)
            for ax, name in zip(axes[0], names):
                x = np.array([r[name] for r in rows], float)
                for i, (key, label) in enumerate(metrics):
                    y = _metric_array(rows, key)
                    order = np.argsort(x, kind="stable")
                    style = "o-" if len(names) == 1 else "o"
                    ax.plot(x[order], y[order], style, color=f"C{i}", ms=4, label=label)
                bad = np.array([r["status"] != "ok" for r in rows])
                if np.any(bad):
                    ax.plot(x[bad], np.zeros(int(bad.sum())), "rx", label="not held")
                ax.set_xlabel(_key_label(name, definition))
                ax.set_ylabel("m")
                ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _text_on(im, value: float) -> str:
    """Black or white, whichever reads on the colour the map gives ``value`` (viridis: white on its purples,
    black on its yellows)."""
    r, g, b, _ = im.cmap(im.norm(value))
    return "k" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "w"


def _key_label(key: str, definition: dict) -> str:
    """A varied key with its unit, ``mpc.k1 [1/(m s)]`` (the key alone where the unit is not known)."""
    try:
        from driftlab.config import field_of, load_config

        parts = {"controller": {"kind": definition["controller"]}} if definition.get("controller") else None
        unit = field_of(load_config(None, parts=parts), key).metadata["unit"]
    except Exception:  # noqa: BLE001  (a label: the key alone is still right)
        return key
    return f"{key} [{unit}]"


def _extent(v: list) -> list[float]:
    if len(v) == 1:
        return [v[0] - 0.5, v[0] + 0.5]
    step = (v[-1] - v[0]) / (len(v) - 1)
    return [v[0] - step / 2, v[-1] + step / 2]


def check_sweep_out(out: str, overwrite: bool) -> Path:
    """Refuse an ``--out`` that is a file, cannot be written, holds a sweep or run (without
    ``--overwrite``), or holds anything else (it would be replaced as a whole)."""
    from driftlab.results import MARKER_FILES, check_out_dir

    return check_out_dir(out, overwrite, (("sweep", SWEEP_FILES), ("run", MARKER_FILES)))


def write_sweep(out: str | os.PathLike, rows: list[dict], cols: list[str], definition: dict, summary: dict) -> Path:
    """sweep.csv, sweep.json and sweep.png into ``out``, atomically."""
    from driftlab.results import atomic_dir, write_json

    with atomic_dir(out) as tmp:
        (tmp / "sweep.csv").write_text(rows_to_csv(rows, cols), encoding="utf-8")
        write_json(tmp / "sweep.json", {"definition": definition, "summary": summary,
                                        "rows": [{c: r.get(c) for c in cols} for r in rows]})
        plot_sweep(rows, definition, summary, tmp / "sweep.png")
    return Path(out)

