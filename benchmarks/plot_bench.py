"""The README's benchmark figure from a bench.json written by `driftlab bench`.

    python benchmarks/plot_bench.py [BENCH_JSON] [OUT_PNG]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from readme_tables import STEP_TARGETS_US  # noqa: E402 - issue 11's targets, one copy (this folder)

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    src = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "benchmarks" / "results" / "bench.json"
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "docs" / "figures" / "bench.png"
    d = json.loads(src.read_text())
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    qp = d["qp_solvers"]
    names = [n for n in ("daqp", "quadprog", "osqp", "cvxpy") if isinstance(qp.get(n), dict) and qp[n].get("median_us")]
    axes[0].bar(names, [qp[n]["median_us"] for n in names], color="C0")
    axes[0].set_yscale("log")
    axes[0].set_ylabel("median solve time [us]")
    axes[0].set_title(f"the paper's QP ({qp['n_vars']} variables), {qp['n_qps']} recorded QPs")
    for i, n in enumerate(names):
        axes[0].text(i, qp[n]["median_us"] * 1.1, f"{qp[n]['median_us']:.0f}", ha="center", fontsize=9)
    br = d["controller_step_us"]["breakdown"]
    pieces = [k for k in br if k != "total"]
    axes[1].bar(pieces, [br[k]["median_us"] for k in pieces], color="C1")
    axes[1].set_ylabel("median [us]")
    axes[1].set_title(f"controller step: median {d['controller_step_us']['median_us']:.0f} us "
                      f"(target {STEP_TARGETS_US['circle30']:.0f}, circle30)")
    axes[1].tick_params(axis="x", labelrotation=15)
    for Np in sorted({r["Np"] for r in d["scaling"]}):
        rows = [r for r in d["scaling"] if r["Np"] == Np and r["median_us"]]
        axes[2].plot([r["Nc"] for r in rows], [r["median_us"] for r in rows], "o-", label=f"Np = {Np}")
    axes[2].set_xscale("log", base=2)
    axes[2].set_yscale("log")
    axes[2].set_xlabel("Nc")
    axes[2].set_ylabel("median controller step [us]")
    axes[2].set_title("scaling with the horizons")
    axes[2].legend()
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    fig.suptitle(f"{d['machine']['cpu']}, {d['machine']['cores']} cores, Python {d['machine']['python']}", fontsize=9)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
