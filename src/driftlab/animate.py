"""``driftlab animate RUN_DIR``: an animated top view of a saved run.

Reads ``RUN_DIR/timeseries.csv``, ``path.csv`` (the reference's geometry),
``config.toml`` (the body's size) and ``metrics.json`` (the title: path, plant, controller,
compensation). Each frame shows, on the left, the whole scene (reference path,
the trace so far, the car to scale) and, on the right, a close-up that follows
the car: body outline (length a + b + overhangs, width ``CAR_WIDTH``) at its
heading, the four wheels as short bars at their steering angles (delta_f front,
delta_r rear), and the velocity vector at the centre of gravity, so the
sideslip angle between body axis and velocity is visible. Time, beta and e_d
are written on the frame.

Frame times: ``t0 + i * speedup / fps`` for ``i = 0 .. n-1`` with
``n = floor((t_end - t0) * fps / speedup) + 1`` where t0, t_end are the first
and last rows of the timeseries; each frame shows the last row at or before its
time; --fps is at most MAX_FPS and the frames at most MAX_FRAMES (more is refused with the --speedup that
fits: --fps 100000 drew for more than 300 s). Each frame is blitted: the figure is drawn once and only what moves is drawn
again (the close-up keeps fixed axes in metres from the car and moves the world under
it). GIF through Pillow with one palette for all frames; MP4 (H.264) through ``ffmpeg``
when the output ends in ``.mp4`` and ``ffmpeg`` is on PATH (or shipped by the imageio-ffmpeg
package). The file is written under a
temporary name in the destination folder and renamed into place; an existing file is
replaced only with ``overwrite``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np

from driftlab.errors import DriftlabInputError

CAR_WIDTH = 1.8
"""Body width drawn, m."""
OVERHANG_FRONT = 0.85
OVERHANG_REAR = 0.8
"""Body overhangs ahead of the front axle and behind the rear axle, m (drawing only)."""
WHEEL_LENGTH = 0.65
"""Length of a wheel bar, m (about a 14 in wheel with tire)."""
CLOSEUP_HALF = 7.0
"""Half-width of the close-up view, m."""
VELOCITY_SCALE = 0.35
"""Drawn length of the velocity arrow per m/s, m."""

REQUIRED_COLUMNS = ("t", "x", "y", "psi", "beta", "v", "e_d_true", "delta_f", "delta_r")


def frame_count(t0: float, t_end: float, fps: float, speedup: float) -> int:
    """Number of frames for a run from t0 to t_end (see the module docstring)."""
    return int(math.floor((t_end - t0) * fps / speedup + 1e-9)) + 1


def load_run_for_animation(run_dir: str | os.PathLike):
    """(columns, config, path geometry, title) of a run folder; DriftlabInputError naming what is wrong."""
    from driftlab.config import load_config
    from driftlab.results import read_timeseries, run_title

    d = Path(run_dir)
    if not d.exists():
        raise DriftlabInputError(f"RUN_DIR {d} does not exist")
    if not d.is_dir():
        raise DriftlabInputError(f"RUN_DIR {d} is not a folder")
    for name in ("timeseries.csv", "metrics.json", "path.csv"):
        if not (d / name).is_file():
            raise DriftlabInputError(f"RUN_DIR {d} is not a run folder: {name} is missing")
    try:
        metrics = json.loads((d / "metrics.json").read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DriftlabInputError(f"{d / 'metrics.json'} is not valid JSON: {exc}") from None
    if not isinstance(metrics, dict):
        raise DriftlabInputError(f"{d / 'metrics.json'} is not a table of metrics")
    # a run saved from a loop without a config (save_run of ClosedLoop.run()) has no config.toml: the car is drawn
    # with the default vehicle's dimensions
    has_config = (d / "config.toml").is_file()
    cfg = load_config(d / "config.toml" if has_config else None)
    title = run_title(metrics, cfg if has_config else None)
    try:
        geometry = read_timeseries(d / "path.csv")
    except (ValueError, OSError, IndexError) as exc:
        raise DriftlabInputError(f"{d / 'path.csv'} cannot be read: {exc}") from None
    try:
        c = read_timeseries(d / "timeseries.csv")
    except (ValueError, OSError, IndexError) as exc:
        raise DriftlabInputError(f"{d / 'timeseries.csv'} cannot be read: {exc}") from None
    missing = [k for k in REQUIRED_COLUMNS if k not in c]
    if missing:
        raise DriftlabInputError(f"{d / 'timeseries.csv'} lacks column(s) {', '.join(missing)}")
    if len(c["t"]) < 1:
        raise DriftlabInputError(f"{d / 'timeseries.csv'} has no rows: the run stopped at t = 0")
    finite = np.all([np.isfinite(c[k]) for k in REQUIRED_COLUMNS], axis=0)
    if not np.any(finite):
        raise DriftlabInputError(f"{d / 'timeseries.csv'} has no finite rows")
    c = {k: v[finite] for k, v in c.items()}
    return c, cfg, geometry, title


def _rot(psi: float) -> np.ndarray:
    cs, sn = math.cos(psi), math.sin(psi)
    return np.array([[cs, -sn], [sn, cs]])


def car_geometry(x: float, y: float, psi: float, delta_f: float, delta_r: float, a: float, b: float,
                 track_f: float, track_r: float):
    """Body polygon (5, 2) and four wheel segments [(2, 2)] in world coordinates."""
    R = _rot(psi)
    L_f, L_r, w = a + OVERHANG_FRONT, b + OVERHANG_REAR, 0.5 * CAR_WIDTH
    body = np.array([[L_f, w], [-L_r, w], [-L_r, -w], [L_f, -w], [L_f, w]])
    body = body @ R.T + (x, y)
    wheels = []
    for xa, half_track, delta in ((a, 0.5 * track_f, delta_f), (-b, 0.5 * track_r, delta_r)):
        d = 0.5 * WHEEL_LENGTH * np.array([math.cos(delta), math.sin(delta)])
        for side in (1.0, -1.0):
            centre = np.array([xa, side * half_track])
            seg = np.array([centre - d, centre + d]) @ R.T + (x, y)
            wheels.append(seg)
    return body, wheels


FIGSIZE, DPI = (9.0, 4.5), 96
"""Canvas: 864 x 432 pixels (even, as H.264 wants; 576 x 288 at 64 dpi was too small to read). With the defaults
(10 fps, 8x) an 80 s run is 101 frames; measured on circle30 (double-track), loaded machine: 3.6 s CPU and 1.7 MB
GIF, against 3.3 s and 1.0 MB at 64 dpi."""
CLOSEUP_TRACE = 8.0
"""Seconds of trace drawn in the close-up."""
MAX_FPS = 60.0
"""Highest --fps: players show no more (a GIF frame lasts at least 20 ms, so a GIF plays at 50 fps at most)."""
MAX_FRAMES = 3000
"""Most frames an animation may have (at about 0.1 s a frame, five minutes of drawing): more is refused, naming
the --speedup that fits, rather than drawn for hours."""


def find_ffmpeg() -> str | None:
    """``ffmpeg`` on PATH, else the binary the imageio-ffmpeg package ships, else None."""
    found = shutil.which("ffmpeg")
    if found is None:
        try:
            import imageio_ffmpeg

            found = imageio_ffmpeg.get_ffmpeg_exe()
        except Exception:  # noqa: BLE001 - not installed, or its binary missing: no MP4
            found = None
    return found


def animate(run_dir: str | os.PathLike, out: str | os.PathLike | None = None, fps: float = 10.0,
            speedup: float = 8.0, overwrite: bool = False, progress: bool | None = None) -> Path:
    """Write the animation of ``run_dir`` to ``out`` (default RUN_DIR/animation.gif); returns its path.

    An existing file is replaced only with ``overwrite``. ``progress``: a bar on stderr (None: when
    it is a terminal).
    """
    if not (0 < fps <= MAX_FPS):
        raise DriftlabInputError(f"--fps must be in (0, {MAX_FPS:g}], got {fps:g}")
    if not (speedup > 0 and math.isfinite(speedup)):
        raise DriftlabInputError(f"--speedup must be > 0, got {speedup}")
    c, cfg, geometry, title = load_run_for_animation(run_dir)
    from driftlab.results import atomic_file, check_out_file

    dest = check_out_file(Path(out) if out else Path(run_dir) / "animation.gif", overwrite, (".gif", ".mp4"))
    suffix = dest.suffix.lower()
    ffmpeg = find_ffmpeg()
    if suffix == ".mp4" and ffmpeg is None:
        raise DriftlabInputError(f"--out {dest}: writing .mp4 needs ffmpeg on PATH (or pip install imageio-ffmpeg); "
                                 "use a .gif name instead")

    from driftlab.parallel import ProgressBar

    t = c["t"]
    span = float(t[-1]) - float(t[0])
    if not span * fps / speedup < MAX_FRAMES - 1:  # also an overflow to inf
        raise DriftlabInputError(f"--fps {fps:g} --speedup {speedup:g}: {span * fps / speedup:.4g} frames for {span:g} s "
                                 f"of run, more than {MAX_FRAMES}; raise --speedup to {span * fps / (MAX_FRAMES - 1):.3g} "
                                 "or more, or lower --fps")
    n_frames = frame_count(float(t[0]), float(t[-1]), fps, speedup)
    frame_t = t[0] + np.arange(n_frames) * speedup / fps
    rows = np.clip(np.searchsorted(t, frame_t + 1e-9, side="right") - 1, 0, len(t) - 1)
    scene = _Scene(c, cfg, geometry, title)
    bar = ProgressBar(n_frames, "animate", enabled=progress)
    try:
        with atomic_file(dest) as tmp:
            frames = (scene.frame(int(k), float(tf)) for k, tf in zip(rows, frame_t))
            if suffix == ".mp4":
                _write_mp4(ffmpeg, tmp, frames, scene.size, fps, bar)
            else:
                # the last frame has every colour (the trace is empty in the first)
                _write_gif(tmp, frames, fps, bar, scene.frame(int(rows[-1]), float(frame_t[-1])))
    finally:
        scene.close()
    return dest


class _Scene:
    """The figure, drawn once; each frame redraws only what moves (blitting onto the saved background).

    The close-up keeps fixed axes in metres from the car and moves the world under it, so its
    background (grid, ticks) is static too.
    """

    def __init__(self, c: dict, cfg, geometry: dict, title: str):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from driftlab.plants.double_track import DoubleTrackParams

        self.c, self.veh = c, cfg.vehicle
        # the drawn track width: the plant's where it has one, else the double-track plant's default
        wide = cfg.plant.params if isinstance(cfg.plant.params, DoubleTrackParams) else DoubleTrackParams()
        self.track = (wide.track_f, wide.track_r)
        self.rx, self.ry = geometry["x"], geometry["y"]
        self.trace_rows = max(1, int(round(CLOSEUP_TRACE / (c["t"][1] - c["t"][0])))) if len(c["t"]) > 1 else 1
        self.plt = plt
        fig, (ax_all, ax_zoom) = plt.subplots(1, 2, figsize=FIGSIZE, dpi=DPI)
        self.fig, self.ax_all, self.ax_zoom = fig, ax_all, ax_zoom
        pad = 5.0
        xs, ys = np.concatenate((self.rx, c["x"])), np.concatenate((self.ry, c["y"]))
        ax_all.set_xlim(xs.min() - pad, xs.max() + pad)
        ax_all.set_ylim(ys.min() - pad, ys.max() + pad)
        ax_zoom.set_xlim(-CLOSEUP_HALF, CLOSEUP_HALF)
        ax_zoom.set_ylim(-CLOSEUP_HALF, CLOSEUP_HALF)
        for ax in (ax_all, ax_zoom):
            ax.set_aspect("equal", adjustable="box")
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
        ax_all.plot(self.rx, self.ry, "k--", lw=0.8)
        ax_all.set_xlabel("x [m]", fontsize=8)
        ax_all.set_ylabel("y [m]", fontsize=8)
        ax_zoom.set_xlabel("m from the car", fontsize=8)
        fig.suptitle(title, fontsize=9)
        ax_zoom.set_title("close-up", fontsize=8)

        def line(ax, *args, **kw):
            return ax.plot([], [], *args, animated=True, **kw)[0]

        self.ref_zoom = line(ax_zoom, "k--", lw=0.8, label="reference")
        self.parts = {}
        for key, ax in (("all", ax_all), ("zoom", ax_zoom)):
            trace = line(ax, "C0", lw=1.0, label="trace")
            body = line(ax, "C3", lw=1.5)
            wheels = [line(ax, "k", lw=3 if key == "zoom" else 1.5, solid_capstyle="butt") for _ in range(4)]
            self.parts[key] = (trace, body, wheels)
        self.vel = line(ax_zoom, "C2", lw=1.5, label="velocity")
        self.heading = line(ax_zoom, "C3:", lw=1, label="body axis")
        ax_zoom.legend(loc="upper right", fontsize=6)
        self.text = ax_all.text(0.02, 0.98, "", transform=ax_all.transAxes, va="top", family="monospace",
                                fontsize=7, animated=True, bbox=dict(facecolor="white", alpha=0.8, edgecolor="none"))
        fig.tight_layout()
        fig.canvas.draw()
        self.background = fig.canvas.copy_from_bbox(fig.bbox)
        w, h = fig.canvas.get_width_height()
        self.size = (w, h)
        self.animated = [self.ref_zoom, self.vel, self.heading, self.text,
                         *(a for trace, body, wheels in self.parts.values() for a in (trace, body, *wheels))]

    def frame(self, k: int, t: float) -> np.ndarray:
        """The RGBA pixels (h, w, 4) of the frame showing row ``k`` at time ``t``."""
        c = self.c
        x, y, psi, beta, v = (float(c[n][k]) for n in ("x", "y", "psi", "beta", "v"))
        body_xy, wheel_segs = car_geometry(x, y, psi, float(c["delta_f"][k]), float(c["delta_r"][k]),
                                           self.veh.a, self.veh.b, *self.track)
        near = np.hypot(self.rx - x, self.ry - y) < 2.0 * CLOSEUP_HALF
        self.ref_zoom.set_data(np.where(near, self.rx - x, np.nan), np.where(near, self.ry - y, np.nan))
        k0 = max(0, k + 1 - self.trace_rows)
        for key, (ox, oy, first) in (("all", (0.0, 0.0, 0)), ("zoom", (x, y, k0))):
            trace, body, wheels = self.parts[key]
            trace.set_data(c["x"][first:k + 1] - ox, c["y"][first:k + 1] - oy)
            body.set_data(body_xy[:, 0] - ox, body_xy[:, 1] - oy)
            for w, seg in zip(wheels, wheel_segs):
                w.set_data(seg[:, 0] - ox, seg[:, 1] - oy)
        L = VELOCITY_SCALE * v
        self.vel.set_data([0.0, L * math.cos(psi + beta)], [0.0, L * math.sin(psi + beta)])
        self.heading.set_data([0.0, 1.2 * L * math.cos(psi)], [0.0, 1.2 * L * math.sin(psi)])
        self.text.set_text(f"t    = {t:6.2f} s\nbeta = {math.degrees(beta):6.1f} deg\n"
                           f"e_d  = {float(c['e_d_true'][k]):6.2f} m\nv    = {v:6.2f} m/s")
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for a in self.animated:
            a.axes.draw_artist(a) if a.axes is not None else self.fig.draw_artist(a)
        return np.asarray(canvas.buffer_rgba()).copy()

    def close(self) -> None:
        self.plt.close(self.fig)


def _write_gif(tmp: Path, frames, fps: float, bar, palette_frame: np.ndarray) -> None:
    """GIF frames quantized to one palette of the figure's few colours, taken from ``palette_frame``."""
    from PIL import Image

    # thin lines are a few pixels: add swatches of the drawn colours (and their blends into white,
    # as antialiasing makes them) so that the palette keeps them
    from matplotlib.colors import to_rgb

    base = np.array([to_rgb(c) for c in ("C0", "C2", "C3", "k", "0.5")])
    blends = np.linspace(0.0, 1.0, 8)[:, None, None]
    colours = np.round(255 * (base[None] * (1 - blends) + blends)).astype(np.uint8).reshape(-1, 3)
    width = palette_frame.shape[1]
    strip = np.resize(np.repeat(colours, 10, axis=0), (width, 3))[None].repeat(10, axis=0)  # 10 px squares
    source = np.concatenate([palette_frame[:, :, :3], strip])
    palette = Image.fromarray(source).quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    images = []
    for rgba in frames:
        images.append(Image.fromarray(rgba[:, :, :3]).quantize(palette=palette, dither=Image.Dither.NONE))
        bar.tick()
    images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], loop=0,
                   duration=max(20, int(round(1000 / fps))), optimize=False)


def _write_mp4(ffmpeg: str, tmp: Path, frames, size: tuple[int, int], fps: float, bar) -> None:
    """Raw RGBA frames piped to ffmpeg (H.264, yuv420p: plays everywhere)."""
    import subprocess

    w, h = size
    cmd = [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba", "-s", f"{w}x{h}",
           "-r", f"{fps:g}", "-i", "-", "-vcodec", "h264", "-pix_fmt", "yuv420p", "-f", "mp4", str(tmp)]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        for rgba in frames:
            proc.stdin.write(rgba.tobytes())
            bar.tick()
        proc.stdin.close()
        err = proc.stderr.read().decode(errors="replace").strip()
        if proc.wait() != 0:
            raise DriftlabInputError(f"ffmpeg failed: {err.splitlines()[-1] if err else proc.returncode}")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
