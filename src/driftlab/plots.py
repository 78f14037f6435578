"""Figures of a run (PNG, matplotlib's Agg backend).

Speed (issue 21 row 11): matplotlib is imported only when a figure is drawn (:func:`preload`), figures are
built on a bare :class:`matplotlib.figure.Figure` (no pyplot bookkeeping) with fixed margins instead of
``tight_layout`` (which lays every figure out twice), at DPI 100, and the PNGs are written with fast zlib
compression. :mod:`driftlab.figure_workers` draws them in forked processes, in parallel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from driftlab.signals import WHEEL_NAMES as WHEELS

WINDOWS = ((0, 20), (20, 40), (40, 60), (60, 80))
"""The paper's four path windows (Fig. 17), s; for a circle30 run within them only (others: four equal windows)."""
DPI = 100
"""Pixels per inch of every run figure (an 8-inch figure is 800 px wide)."""
PNG_COMPRESSION = 1
"""zlib level of the PNGs (:func:`png_bytes`): 1 writes a figure 4x faster than the default 6, for files ~1.3x
larger."""
TICKS = 6
"""At most this many intervals between the major ticks of an axis."""
TICK_STEPS = (1, 2, 2.5, 5, 10)
"""Tick spacings allowed (times a power of ten): 0, 20, 40 s rather than 0, 15, 30."""
PREBUILT_TICKS = TICKS + 2
"""Ticks :func:`prebuild` makes on each axis: as many as the locator gives (TICKS + 1 in view, one beyond an
edge), so that no tick is made after the data arrives (about 35 of a run's figures were, 1-2 ms of CPU each)."""


@dataclass(frozen=True)
class FigureRefs:
    """The numbers of a run's config that its figures draw as references: plain floats, so that handing a run to the
    figure worker imports nothing there (unpickling a Config imports the paths and with them numba: 0.3-0.6 s of
    the figures' wall time, measured)."""

    delta_max: float | None = None
    """The steering limit mpc.delta_max, deg (commands.png)."""
    mu_road: float | None = None
    """The road's vehicle.mu, - (friction.png, where the road's mu is not a column)."""

    @classmethod
    def of(cls, cfg) -> "FigureRefs":
        """The references of ``cfg`` (a :class:`driftlab.config.Config`; None: none; FigureRefs: itself)."""
        if cfg is None or isinstance(cfg, cls):
            return cfg or cls()
        return cls(cfg.mpc.delta_max, cfg.vehicle.mu)


def preload() -> None:
    """Import what drawing needs (matplotlib and its Agg backend): a figure worker calls it while the run simulates."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401


def _stacked_layout(panels: int, height: float) -> dict:
    """The layout of :func:`_stacked`: ``panels`` axes over each other, 8 in wide, ``height`` in tall."""
    return {"rows": panels, "cols": 1, "size": (8, height), "sharex": True}


STATES_HEIGHT = 7
"""Height of states.png, in (three panels)."""


def _errors_height(panels: int) -> float:
    return 2 + 1.6 * panels


LAYOUTS = {"path.png": {"rows": 1, "cols": 5, "size": (20, 4.6), "left": 0.6, "right": 0.15, "top": 0.6,
                        "bottom": 0.55, "wspace": 0.18},
           "wheels.png": {"rows": 4, "cols": 1, "size": (8, 9), "sharex": True},
           "errors.png": _stacked_layout(4, _errors_height(4)),  # a controller that logs e_phi, e_v, e_omega
           "forces.png": {"rows": 2, "cols": 2, "size": (11, 6), "sharex": True, "wspace": 0.28},
           "states.png": _stacked_layout(3, STATES_HEIGHT),
           "commands.png": {"rows": 2, "cols": 1, "size": (8, 5.5), "sharex": True},
           "utilization.png": {"rows": 1, "cols": 1, "size": (8, 3.8)},
           "friction.png": {"rows": 2, "cols": 1, "size": (8, 5.0), "sharex": True}}
"""Each figure's axes and margins (keyword arguments of :func:`_figure`; errors.png: its usual four panels)."""
_POOL: dict[tuple, list] = {}
"""Figures :func:`prebuild` made ahead of their data, by their layout (:func:`_layout_key`)."""


def _layout_key(layout: dict) -> tuple:
    return tuple(sorted(layout.items()))


def _figure(**layout):
    """A figure of ``rows`` x ``cols`` axes (a 2-D array): one :func:`prebuild` made for this layout, else a new one."""
    pooled = _POOL.get(_layout_key(layout))
    return pooled.pop() if pooled else _new_figure(**layout)


PREBUILD = ("path.png", "states.png", "errors.png", "forces.png", "commands.png", "utilization.png", "wheels.png")
"""What :func:`prebuild` makes by default, in this order: the figures of every run first (then forces.png, of the
controllers that log F*_cmd, and wheels.png, of a plant with wheels); friction.png is rare."""


def prebuild(names=PREBUILD, stop=lambda: False, draw_empty: bool = False) -> int:
    """Build the figures ``names`` ahead of their data until ``stop()``; returns how many were built.

    Building a figure (its axes, its renderer, the tick artists its draw will use) is most of what a figure costs
    beyond its data: the figure worker does it while the run simulates (benchmarks/bench_figures.py measures what
    it saves). ``draw_empty``: then also draw each once, empty, until ``stop()`` (measured: no gain beyond the
    noise, for about half the prebuild's cost again; kept for that benchmark). The figure drawn later with its data
    is pixel for pixel the one drawn from scratch (its limits, ticks and labels are set at that draw)."""
    from driftlab.plot_text import TextCachedCanvas

    built, told = [], False
    for name in names:
        told = stop()
        if told:
            break
        fig, axes = _new_figure(**LAYOUTS[name])
        TextCachedCanvas(fig).get_renderer()
        for ax in axes.ravel():  # made as the draw would make them (a copy of the first tick's properties)
            ax.xaxis.get_major_ticks(PREBUILT_TICKS)
            ax.yaxis.get_major_ticks(PREBUILT_TICKS)
        _POOL.setdefault(_layout_key(LAYOUTS[name]), []).append((fig, axes))
        built.append(fig)
    for fig in built if draw_empty else ():
        if told or stop():
            break
        fig.canvas.draw()
    return len(built)


def _new_figure(rows: int, cols: int, size: tuple[float, float], sharex: bool = False, left: float = 0.85,
                right: float = 0.2, top: float = 0.45, bottom: float = 0.5, hspace: float = 0.12, wspace: float = 0.25):
    """A figure of ``rows`` x ``cols`` axes (a 2-D array) with fixed margins in inches (no tight_layout pass)."""
    preload()
    from matplotlib.figure import Figure

    from matplotlib.ticker import MaxNLocator

    w, h = size
    fig = Figure(figsize=size, dpi=DPI)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False,
                        gridspec_kw={"left": left / w, "right": 1 - right / w, "top": 1 - top / h,
                                     "bottom": bottom / h, "hspace": hspace, "wspace": wspace})
    ax_w = (w - left - right) / (cols + wspace * (cols - 1))
    ax_h = (h - top - bottom) / (rows + hspace * (rows - 1))
    for ax in axes.ravel():  # fewer ticks: each costs a handful of artists, the bulk of a figure's time
        ax.xaxis.set_major_locator(MaxNLocator(TICKS, steps=TICK_STEPS))
        ax.yaxis.set_major_locator(MaxNLocator(TICKS, steps=TICK_STEPS))
        # axis labels at fixed places in the margins: no measuring of every tick label to place them
        ax.yaxis.set_label_coords(-(left - 0.22) / ax_w, 0.5)
        ax.xaxis.set_label_coords(0.5, -(bottom - 0.14) / ax_h)
    return fig, axes


def _save(fig, path: Path) -> None:
    """Draw ``fig`` (Agg, at its DPI) and write it to ``path`` as a PNG (:func:`png_bytes`)."""
    from driftlab.plot_text import TextCachedCanvas

    canvas = fig.canvas if isinstance(fig.canvas, TextCachedCanvas) else TextCachedCanvas(fig)
    canvas.draw()
    Path(path).write_bytes(png_bytes(np.asarray(canvas.buffer_rgba()), fig.dpi))


def _png_chunk(tag: bytes, data: bytes) -> bytes:
    import struct
    import zlib

    return struct.pack("!I", len(data)) + tag + data + struct.pack("!I", zlib.crc32(tag + data))


def png_bytes(rgba: np.ndarray, dpi: float) -> bytes:
    """An RGBA image (uint8, rows from the top) as a PNG file's bytes, with the Software text and the pixel density
    matplotlib writes, rows unfiltered and zlib at PNG_COMPRESSION.

    Not in the paper (issue 21 row 11): Pillow, which ``savefig`` writes with, filters the rows first; unfiltered,
    the mostly flat pixels of a plot compress nearly as well, and the seven figures of a run are written in 0.06 s
    of CPU instead of 0.15-0.17 s (measured; files 9 % larger). The pixels are the same."""
    import struct
    import zlib

    import matplotlib

    h, w, _ = rgba.shape
    rows = np.empty((h, 4 * w + 1), np.uint8)
    rows[:, 0] = 0  # filter type 0 (None) on every row
    rows[:, 1:] = rgba.reshape(h, 4 * w)
    per_m = round(dpi / 0.0254)
    software = f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/"
    return b"".join((b"\x89PNG\r\n\x1a\n", _png_chunk(b"IHDR", struct.pack("!IIBBBBB", w, h, 8, 6, 0, 0, 0)),
                     _png_chunk(b"tEXt", b"Software\0" + software.encode("latin-1")),
                     _png_chunk(b"pHYs", struct.pack("!IIB", per_m, per_m, 1)),
                     _png_chunk(b"IDAT", zlib.compress(rows, PNG_COMPRESSION)), _png_chunk(b"IEND", b"")))


def _round_edges(a: float, b: float) -> tuple[float, float]:
    return float(np.round(a, 1)), float(np.round(b, 1))


def windows(t: np.ndarray, paper: bool) -> tuple[tuple[float, float], ...]:
    """The paper's four 20 s windows where ``paper`` and the run ends within them, else four equal windows of the
    run, their edges rounded to 0.1 s: every row is in a window."""
    if paper and len(t) and float(t[0]) >= WINDOWS[0][0] and float(t[-1]) < WINDOWS[-1][1]:
        return WINDOWS
    edges = np.linspace(float(t[0]), float(t[-1]) + (t[1] - t[0] if len(t) > 1 else 0.0), 5)
    return tuple(_round_edges(a, b) for a, b in zip(edges[:-1], edges[1:]))


def _mark_start(ax, x: np.ndarray, y: np.ndarray, label: str | None = None) -> None:
    """A dot where the trajectory starts and an arrow along its first metres: where and which way it goes."""
    if len(x) < 2:
        return
    ax.plot(x[:1], y[:1], "o", color="C2", ms=6, zorder=5, label=label)
    d = np.hypot(x - x[0], y - y[0])
    k = int(np.argmax(d > 0.08 * max(float(np.ptp(x)), float(np.ptp(y)), 1.0)))
    if k > 0:
        ax.annotate("", xy=(x[k], y[k]), xytext=(x[0], y[0]), zorder=6,
                    arrowprops={"arrowstyle": "-|>", "color": "C2", "lw": 1.6})


def controller_reference(c: dict) -> tuple[np.ndarray, np.ndarray]:
    """Where the controller's reference point was at each row, m: the car's position less e_d along the path's left
    normal at psi_r = psi + beta - e_phi (eq. 4); NaN where the controller followed none (excite before its drift)."""
    psi_r = c["psi"] + c["beta"] - c["e_phi"]
    return c["x"] + c["e_d"] * np.sin(psi_r), c["y"] - c["e_d"] * np.cos(psi_r)


def plot_path(c: dict, geometry: dict, out: Path, title: str = "", metrics: dict | None = None) -> None:
    """Path vs reference (drawn from the run's path.csv geometry), whole run and in four windows; a green dot
    and arrow where (and which way) the vehicle starts, on the whole run and at each window's start. A run whose
    controller drives its own course (metrics' follows_path false: excite) is drawn against the reference the
    controller logged (:func:`controller_reference`), where it logged one, not against the path."""
    t = c["t"]
    fig, axes = _figure(**LAYOUTS["path.png"])
    axes = axes[0]
    rx, ry = geometry["x"], geometry["y"]
    own = not (metrics or {}).get("follows_path", True)  # the reference is per row: each window draws its own
    if own:
        rx, ry = controller_reference(c) if "e_d" in c and "e_phi" in c else (np.full(len(t), np.nan), np.full(len(t), np.nan))
    axes[0].plot(rx, ry, "k--", lw=1, label="reference")
    axes[0].plot(c["x"], c["y"], "C0", lw=1.2, label="vehicle")
    _mark_start(axes[0], c["x"], c["y"], "start, direction")
    axes[0].set_title("whole run", y=1.0)
    axes[0].legend(loc="best", fontsize=8)
    for ax, (t0, t1) in zip(axes[1:], windows(t, (metrics or {}).get("path", title.split(" on ")[0]) == "circle30")):
        sel = (t >= t0) & (t < t1)
        ax.plot(*((rx[sel], ry[sel]) if own else (rx, ry)), "k--", lw=1)
        if np.any(sel):
            ax.plot(c["x"][sel], c["y"][sel], "C0", lw=1.2)
            _mark_start(ax, c["x"][sel], c["y"][sel])
        ax.set_title(f"{t0:g}-{t1:g} s", y=1.0)  # a fixed y: no search for a place clear of the axis' labels
    for ax in axes:
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("y [m]")
    fig.suptitle(title, fontsize=10)
    _save(fig, out / "path.png")


def _stacked(t: np.ndarray, series: list, path: Path, height: float, title: str = "",
             onset: float | None = None) -> None:
    """One panel per (values, y label[, references]), sharing the time axis; ``references``: a list of
    (values, label) drawn dashed on the same panel; ``onset``: the drift onset, marked on every panel."""
    fig, axes = _figure(**_stacked_layout(len(series), height))
    fig.suptitle(title, fontsize=9)
    for ax, (values, label, *refs) in zip(axes[:, 0], series):
        ax.plot(t, values, label=label.split(" [")[0])
        for i, (ref, ref_label) in enumerate(refs[0] if refs else ()):
            ax.plot(t, np.broadcast_to(ref, t.shape), ls="--", lw=1, color=f"C{i + 1}", label=ref_label)
        if onset is not None:
            ax.axvline(onset, color="k", ls=":", lw=1, label=f"drift onset {onset:.1f} s")
        if refs or onset is not None:
            ax.legend(fontsize=7, loc="best")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    _save(fig, path)


def plot_states(c: dict, out: Path, title: str = "", metrics: dict | None = None,
                refs: FigureRefs = FigureRefs()) -> None:
    """Sideslip, yaw rate and speed over time, with their references where known: the speed the controller
    tracked (its v_ref column: a path's speed profile, a plan, excite's segments), the reference yaw rate (the
    controller's omega_r column, else v kappa_r), beta_ref where a column holds one; and the drift onset (metrics'
    drift_onset_time)."""
    beta_refs = [(np.degrees(c["beta_ref"]), "beta_ref")] if "beta_ref" in c else []
    if "omega_r" in c:
        omega_refs = [(c["omega_r"], "omega_r (controller)")]
    elif "kappa_r" in c:
        omega_refs = [(c["v"] * c["kappa_r"], "v kappa_r")]
    else:
        omega_refs = []
    v_refs = [(c["v_ref"], "v_ref (controller)")] if "v_ref" in c else []
    onset = (metrics or {}).get("drift_onset_time")
    _stacked(c["t"], [(np.degrees(c["beta"]), "beta [deg]", beta_refs), (c["omega"], "omega [rad/s]", omega_refs),
                      (c["v"], "v [m/s]", v_refs)], out / "states.png", STATES_HEIGHT, title, onset)


def plot_errors(c: dict, out: Path, title: str = "", metrics: dict | None = None,
                refs: FigureRefs = FigureRefs()) -> None:
    """The tracking errors: e_d of the true position, and those the controller computed where it logs
    them (e_d from its measurement on the same panel; e_phi, e_v, e_omega); a run whose controller drives its own
    course (metrics' follows_path false) only the controller's e_d, against the reference it logged."""
    measured = [(c["e_d"], "e_d (controller)")] if "e_d" in c else []
    series = [(c["e_d_true"], "e_d true [m]", measured)]
    if not (metrics or {}).get("follows_path", True):
        series = [(c["e_d"], "e_d (controller) [m]")] if "e_d" in c else []
    for key, label, scale in (("e_phi", "e_phi [deg]", 180 / math.pi), ("e_v", "e_v [m/s]", 1.0), ("e_omega", "e_omega [rad/s]", 1.0)):
        if key in c:
            series.append((c[key] * scale, label))
    if len(series) <= 1:
        series.append((np.degrees(c["beta"]), "beta [deg]"))
    _stacked(c["t"], series, out / "errors.png", _errors_height(len(series)), title)


def plot_commands(c: dict, out: Path, title: str = "", metrics: dict | None = None,
                refs: FigureRefs = FigureRefs()) -> None:
    """Steering angle and torque commands (the paper's Fig. 19), with the steering limit +-mpc.delta_max."""
    t = c["t"]
    fig, axes = _figure(**LAYOUTS["commands.png"])
    axes = axes[:, 0]
    fig.suptitle(title, fontsize=9)
    axes[0].plot(t, np.degrees(c["delta_f"]), label="front")
    axes[0].plot(t, np.degrees(c["delta_r"]), label="rear")
    if refs.delta_max is not None:
        lim = refs.delta_max
        axes[0].axhline(lim, color="r", ls="--", lw=1, label=f"limit +-{lim:g} deg (mpc.delta_max)")
        axes[0].axhline(-lim, color="r", ls="--", lw=1)
    axes[0].set_ylabel("steering [deg]")
    axes[0].legend(fontsize=8, loc="upper right", ncol=3)
    axes[1].plot(t, c["torque_f"], label="front")
    axes[1].plot(t, c["torque_r"], label="rear")
    axes[1].set_ylabel("axle torque [N m]")
    axes[1].set_xlabel("t [s]")
    axes[1].legend(fontsize=8, loc="center right", ncol=2)
    for ax in axes:
        ax.grid(alpha=0.3)
    _save(fig, out / "commands.png")


def plot_utilization(c: dict, out: Path, title: str = "", metrics: dict | None = None,
                refs: FigureRefs = FigureRefs()) -> None:
    """Tire utilization |F| / (mu Fz) of each axle (the paper's Fig. 20) and, where the plant has
    wheels, of each wheel (an axle's figure can hide a wheel near its limit)."""
    t = c["t"]
    fig, axes = _figure(**LAYOUTS["utilization.png"])
    ax = axes[0, 0]
    fig.suptitle(title, fontsize=9)
    ax.plot(t, c["util_f"], label="front axle", lw=1.6)
    ax.plot(t, c["util_r"], label="rear axle", lw=1.6)
    if all(f"util_{w}" in c for w in WHEELS):
        for i, w in enumerate(WHEELS):
            ax.plot(t, c[f"util_{w}"], lw=0.8, ls="--", color=f"C{i + 2}", label=f"wheel {w}")
    ax.axhline(0.8, color="k", ls=":", lw=1, label="80 %")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("utilization [-]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=7, ncol=4, loc="lower right")
    ax.grid(alpha=0.3)
    _save(fig, out / "utilization.png")


def plot_forces(c: dict, out: Path, title: str = "", metrics: dict | None = None,
                refs: FigureRefs = FigureRefs()) -> None:
    """Commanded vs actual body-frame axle forces (the paper's Fig. 12); for a controller that logs F*_cmd."""
    t = c["t"]
    fig, axes = _figure(**LAYOUTS["forces.png"])
    fig.suptitle(title, fontsize=9)
    for ax, name in zip(axes.ravel(), ("FXf", "FXr", "FYf", "FYr")):
        ax.plot(t, c[name + "_cmd"], label="commanded")
        ax.plot(t, c[name], label="actual", alpha=0.8)
        ax.set_ylabel(f"{name} [N]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    _save(fig, out / "forces.png")


def plot_wheels(c: dict, out: Path, title: str = "", metrics: dict | None = None,
                refs: FigureRefs = FigureRefs()) -> None:
    """Per-wheel slip ratio, slip angle, utilization and normal load (double-track plant only)."""
    t = c["t"]
    fig, axes = _figure(**LAYOUTS["wheels.png"])
    axes = axes[:, 0]
    fig.suptitle(title, fontsize=9)
    for ax, (key, label, scale) in zip(axes, (("kappa", "slip ratio [-]", 1.0), ("alpha", "slip angle [deg]", 180 / math.pi),
                                              ("util", "utilization [-]", 1.0), ("Fz", "normal load [N]", 1.0))):
        for w in WHEELS:
            ax.plot(t, c[f"{key}_{w}"] * scale, label=w, lw=1)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=4, loc="upper left")
    axes[-1].set_xlabel("t [s]")
    _save(fig, out / "wheels.png")


def _plot_path(c, geometry, out, title, metrics, refs):
    plot_path(c, geometry, out, title, metrics)


def _plot_states(c, geometry, out, title, metrics, refs):
    plot_states(c, out, title, metrics, refs)


def plot_friction(c: dict, path: Path, title: str = "", mu_road: float | None = None) -> None:
    """Not in the paper: the online road-mu estimate (estimator kind friction) and its +-2 sd band against the
    truth (the ``mu_road`` column where the road varies, else ``mu_road``, the config's vehicle.mu), the grip
    bound the car has shown, and when an axle was past the excitation gate."""
    t = c["t"]
    fig, axes = _figure(**LAYOUTS["friction.png"])
    ax, bx = axes[0, 0], axes[1, 0]
    fig.suptitle(title, fontsize=9)
    lo, hi = c["mu_est"] - 2.0 * c["mu_sd"], c["mu_est"] + 2.0 * c["mu_sd"]
    ax.fill_between(t, lo, hi, color="C0", alpha=0.2, lw=0, label="estimate +-2 sd")
    ax.plot(t, c["mu_est"], "C0", lw=1.2, label="estimate")
    if "mu_shown" in c:  # the grip bound (eq. I.6-I.7 of docs/identification.md)
        ax.plot(t, c["mu_shown"], "C3", lw=0.8, label="grip bound shown")
    truth = c.get("mu_road", None if mu_road is None else np.full(len(t), mu_road))
    if truth is not None:
        ax.plot(t, truth, "k--", lw=1, label="road (truth)")
    ax.set_ylabel("mu [-]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    exc = c["mu_excited"]
    bx.step(t, np.bitwise_and(exc.astype(int), 1), "C1", where="post", lw=1, label="front past the gate")
    bx.step(t, np.bitwise_and(exc.astype(int), 2) / 2 + 0.02, "C2", where="post", lw=1, label="rear past the gate")
    bx.set_ylim(-0.1, 1.15)
    bx.set_yticks((0, 1), ("no", "yes"))
    bx.set_ylabel("excited")
    bx.set_xlabel("t [s]")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7, loc="best")
    _save(fig, path)


def _plot_friction(c, geometry, out, title, metrics, refs):
    plot_friction(c, Path(out) / "friction.png", title, refs.mu_road)


def _drawer(fn):
    return lambda c, geometry, out, title, metrics, refs: fn(c, out, title, metrics, refs)


DRAW = {"path.png": _plot_path, "wheels.png": _drawer(plot_wheels), "errors.png": _drawer(plot_errors),
        "forces.png": _drawer(plot_forces), "states.png": _plot_states, "commands.png": _drawer(plot_commands),
        "utilization.png": _drawer(plot_utilization), "friction.png": _plot_friction}
"""Each figure's drawing function f(columns, geometry, out, title, metrics, refs: FigureRefs)."""
FIGURES = tuple(DRAW)
"""Every figure a run may have (forces: a controller that logs F*_cmd; wheels: a plant with wheels)."""
COST = {"path.png": 0.155, "wheels.png": 0.132, "errors.png": 0.120, "forces.png": 0.111, "states.png": 0.105,
        "commands.png": 0.079, "utilization.png": 0.072, "friction.png": 0.08}
"""Drawing time of each figure once :func:`prebuild` made it (CPU s, median of 5, circle30 on the double-track
plant, this project's 2-core AMD EPYC machine, load 0.6-0.8; friction.png: estimated): how the figure worker
splits them in two."""
UNBUILT = 1.6
"""How many times its COST a figure costs where :func:`prebuild` did not make it (the run arrived first): all seven
figures drawn unbuilt 1.34 s, built 0.85 s of CPU (benchmarks/bench_figures.py, text caches on, load 8-12)."""


def draw_cost(name: str) -> float:
    """What drawing the figure ``name`` costs now (CPU s): its COST, times UNBUILT where no prebuilt figure waits."""
    return COST[name] * (1.0 if _POOL.get(_layout_key(LAYOUTS[name])) else UNBUILT)


NEEDS = {"forces.png": "FXf_cmd", "wheels.png": "kappa_fl", "friction.png": "mu_est"}
"""The column a figure needs, where not every run has it."""


def figures_for(c: dict) -> list[str]:
    """The figures a run with columns ``c`` has, the costliest first."""
    return sorted((n for n in FIGURES if NEEDS.get(n, "t") in c), key=lambda n: -COST[n])


def draw(name: str, c: dict, geometry: dict, out, title: str, metrics: dict | None = None, refs=None) -> None:
    """Draw the one figure ``name`` (of FIGURES) of a run into folder ``out``; ``refs``: its references
    (:class:`FigureRefs`, or the run's config, whose references are taken)."""
    DRAW[name](c, geometry, Path(out), title, metrics, FigureRefs.of(refs))


def plot_run(c: dict, geometry: dict, title: str, out: Path, metrics: dict | None = None, cfg=None,
             workers=None) -> None:
    """Every figure of a run into folder ``out``, each titled ``title`` (results.run_title);
    ``geometry``: the path's sampled x, y (path.csv); ``metrics``, ``cfg``: for the references (:class:`FigureRefs`);
    ``workers``: a started :class:`driftlab.figure_workers.FigureWorkers` draws them in parallel (then this
    only hands the run over: ``workers.wait()`` waits for the figures)."""
    refs = FigureRefs.of(cfg)
    if workers is not None and workers.started:
        from driftlab.figure_workers import FigureWorkerError

        try:
            workers.submit(c, geometry, out, title, metrics, refs)
            return
        except FigureWorkerError:  # it died before it had the run: drawn here instead
            workers.close()
    for name in figures_for(c):
        draw(name, c, geometry, out, title, metrics, refs)
