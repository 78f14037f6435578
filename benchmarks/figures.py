"""The run figures the README shows, regenerated from the current code (no figure is kept by hand).

    python benchmarks/figures.py [--out docs/figures]

circle30 and the spiral on the double-track plant (path, states; circle30's commands), the model
validation, a frame of `driftlab animate` at t = 40 s, the paper's and the sideslip controller's runs
on the figure-8 and the sample track, and the sideslip controller on track-sections (its drift profile). figure8_beta.png comes from benchmarks/beyond_runs.py,
drivetrains.png from benchmarks/drivetrains.py, equilibrium_map.png from `driftlab equilibrium
--map`, bench.png from benchmarks/plot_bench.py.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

RUNS = (
    # (run name, [path] preset, controller kind, profile, figures to keep as (file in the run folder, name))
    ("circle30_double-track", "circle30", "paper", None,
     (("path.png", "circle30_double-track_path.png"), ("states.png", "circle30_double-track_states.png"),
      ("commands.png", "circle30_double-track_commands.png"))),
    ("spiral_double-track", "spiral", "paper", None,
     (("path.png", "spiral_double-track_path.png"), ("states.png", "spiral_double-track_states.png"))),
    ("figure8_double-track", "figure8", "paper", None, (("path.png", "figure8_double-track_path.png"),)),
    ("track_double-track", "track", "paper", None, (("path.png", "track_double-track_path.png"),)),
    ("track_double-track_sideslip", "track", "sideslip-mpc", "reversal",
     (("path.png", "track_double-track_sideslip_path.png"),)),
    ("track-sections_double-track_sideslip", "track-sections", "sideslip-mpc", "reversal",
     (("states.png", "track-sections_double-track_sideslip_states.png"),)),
)
ANIMATION_FRAME_S = 40.0
FPS, SPEEDUP = 10.0, 8.0
"""The animation's frames per second and simulated seconds per animation second (frame i shows t = i SPEEDUP / FPS)."""


def main(argv: list[str] | None = None) -> int:
    from PIL import Image

    from driftlab.animate import animate
    from driftlab.control import profile_sets
    from driftlab.config import load_config
    from driftlab.experiments.validation import validate_model
    from driftlab.paths import PRESETS
    from driftlab.results import save_run
    from driftlab.sim import simulate

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, preset, kind, profile, keep in RUNS:
            sets = profile_sets(kind, profile) if profile else []
            cfg = load_config(None, sets, parts={"path": PRESETS[preset], "plant": {"kind": "double-track"},
                                                 "controller": {"kind": kind}})
            run_dir = tmp / name
            save_run(run_dir, simulate(cfg, progress=False), plots=True)
            for src, dst in keep:
                shutil.copyfile(run_dir / src, out / dst)
            if name == "circle30_double-track":
                gif = animate(run_dir, fps=FPS, speedup=SPEEDUP, progress=False)
                with Image.open(gif) as im:
                    im.seek(int(round(ANIMATION_FRAME_S * FPS / SPEEDUP)))
                    im.convert("RGB").save(out / "animation_frame_40s.png")
        validate_model(load_config(), tmp / "validation")
        shutil.copyfile(tmp / "validation" / "model_validation.png", out / "model_validation.png")
    print(f"-> {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
