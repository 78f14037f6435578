"""Export the controller and the double-track plant as FMI 2.0 FMUs, couple them with fmpy, compare with the in-process loop.

    pip install -e '.[fmu]'
    python examples/fmu_cosim.py [--seconds 10] [--out fmus] [--plot fmu_cosim.png] [--overwrite]

The same as `driftlab export-fmu controller --out fmus` and `driftlab export-fmu plant --out fmus`,
then a Gauss-Seidel master (driftlab.fmu.master.run_coupled: plant outputs -> controller,
controller step, controller outputs -> plant, plant step; docs/fmu.md). A master in CarSim,
CarMaker, Simulink or a Modelica tool wires the same signals.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from driftlab.config import load_config  # noqa: E402
from driftlab.errors import DriftlabInputError  # noqa: E402
from driftlab.fmu import export_fmu  # noqa: E402
from driftlab.sim import build_loop, steps_for  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--out", default="fmus", help="folder for the two .fmu files")
    ap.add_argument("--plot", default="fmu_cosim.png")
    ap.add_argument("--overwrite", action="store_true", help="replace the .fmu files already in --out")
    args = ap.parse_args()

    cfg = load_config(None, ['plant.kind="double-track"'])  # the paper's controller, circle30, double-track plant
    controller = export_fmu("controller", cfg, args.out, overwrite=args.overwrite)
    plant = export_fmu("plant", cfg, args.out, overwrite=args.overwrite)
    print(f"-> {controller}, {plant}")
    n = steps_for(args.seconds, cfg.mpc.T)
    try:
        from driftlab.fmu.master import COLUMNS, run_coupled
    except ModuleNotFoundError as exc:
        raise DriftlabInputError(f"the co-simulation master needs fmpy ({exc}): pip install 'driftlab[fmu]'") from None

    t0 = time.perf_counter()
    fmu = run_coupled(controller, plant, n, cfg.mpc.T)
    t_fmu = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = build_loop(cfg).run(n * cfg.mpc.T)
    t_ref = time.perf_counter() - t0
    k = min(n, len(ref["t"]))
    diff = max(float(np.max(np.abs(fmu[c][:k] - ref[c][:k]))) for c in COLUMNS)
    print(f"{n} steps: FMUs {t_fmu:.2f} s wall ({n * cfg.mpc.T / t_fmu:.1f}x real time), "
          f"in-process {t_ref:.2f} s; largest difference over every column {diff:.3g}")

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(ref["x"], ref["y"], lw=3, color="tab:gray", label="in-process ClosedLoop")
    ax.plot(fmu["x"], fmu["y"], lw=1, color="tab:red", label="controller FMU + plant FMU")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(args.plot, dpi=120)
    print(f"-> {args.plot}")


if __name__ == "__main__":
    try:
        main()
    except DriftlabInputError as exc:  # bad input or a missing extra: one line, no traceback, exit 2 (as driftlab's)
        print(f"{Path(__file__).name}: error: {exc}", file=sys.stderr)
        sys.exit(2)
