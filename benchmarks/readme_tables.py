"""The numbers of README.md and docs/*.md, generated: never pasted.

    python benchmarks/readme_tables.py --write     # recompute and write every generated block
    python benchmarks/readme_tables.py --check     # exit 1 naming each block that is stale

A generated block sits between ``<!-- BEGIN generated: NAME -->`` and
``<!-- END generated: NAME -->``. Two kinds:

- simulation blocks (circle30, spiral, ablation, validation) are recomputed here by
  running the default config (about 15 s);
- measurement blocks (speed, robustness, ...) are rendered from the JSON that the
  benchmark scripts under benchmarks/ wrote into benchmarks/results/ (timings are not
  re-measured by a check; the scripts that measure them are named in each block).

``make check`` runs the check (tests/test_readme.py, marked slow), so a README number cannot go stale.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the doc_blocks package beside this file

from doc_blocks.bench import (  # noqa: E402
    block_bench_breakdown, block_bench_qp, block_bench_realtime, block_bench_routes, block_bench_scaling,
    block_bench_targets, block_bench_vec, block_figure_costs, block_fmu_speed, block_gym_speed, block_run_figures,
    block_speed, block_speed_compiled,
)
from doc_blocks.cars import (  # noqa: E402
    block_commonroad_details, block_commonroad_mb, block_commonroad_sensitivity, block_commonroad_st, block_commonroad_std,
    block_estimator_posterior, block_excite_cars, block_excite_draws, block_headline_beyond, block_policy_randomized,
    block_mutation_score, block_policy_runs, block_policy_training, block_rwd_sideslip, block_vehicles_equilibria, block_vehicles_runs,
)
from doc_blocks.common import (  # noqa: E402
    ROOT,
)
from doc_blocks.mutation import (  # noqa: E402
    block_mutation_rest, block_mutation_retargeted, block_mutation_round3, block_mutation_round3_table,
    block_mutation_round4, block_mutation_round4_heldout, block_mutation_round4_table, block_mutation_round6, block_mutation_round7,
)
from doc_blocks.paper import (  # noqa: E402
    block_ablation, block_beyond, block_circle30, block_columns, block_drivetrains, block_drivetrains_claim,
    block_kappa_sq_sign, block_lp_tau, block_noise_attribution, block_paths, block_paths_figure8, block_paths_runs,
    block_paths_track, block_rwd_drift_equilibria, block_rwd_drift_runs, block_saturation_handling, block_sideslip_equilibrium,
    block_spiral, block_tir_ellipse, block_tire_fit, block_validation,
)
from doc_blocks.robustness import (  # noqa: E402
    block_robustness, block_robustness_estimator, block_robustness_failures,
)
from doc_blocks.terminal import block_terminal_cost  # noqa: E402
from doc_blocks.sideslip import (  # noqa: E402
    block_excite_recovery, block_friction, block_friction_gate, block_grip_limit, block_identify_calibration,
    block_identify_calibration_read, block_load_transfer, block_racing_proxy, block_sideslip_acceptance,
    block_sideslip_circle_spiral, block_sideslip_exit, block_sideslip_figure8, block_speed_auto, block_windup,
)

FILES = (ROOT / "README.md", *(f for f in sorted((ROOT / "docs").glob("*.md"))
                               if "<!-- BEGIN generated: " in f.read_text(encoding="utf-8")))
"""Every page with a generated block (found, not listed: a block on a page left off a list would never be checked)."""


BLOCK = re.compile(r"(<!-- BEGIN generated: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- END generated: (?P=name) -->)", re.S)


BLOCKS = {
    "headline-beyond": block_headline_beyond,
    "circle30": block_circle30,
    "spiral": block_spiral,
    "ablation": block_ablation,
    "validation": block_validation,
    "paths": block_paths,
    "speed-auto": block_speed_auto,
    "grip-limit": block_grip_limit,
    "racing-proxy": block_racing_proxy,
    "load-transfer": block_load_transfer,
    "speed": block_speed,
    "speed-compiled": block_speed_compiled,
    "run-figures": block_run_figures,
    "figure-costs": block_figure_costs,
    "bench-breakdown": block_bench_breakdown,
    "bench-vec": block_bench_vec,
    "gym-speed": block_gym_speed,
    "fmu-speed": block_fmu_speed,
    "bench-qp": block_bench_qp,
    "bench-scaling": block_bench_scaling,
    "bench-realtime": block_bench_realtime,
    "bench-routes": block_bench_routes,
    "bench-targets": block_bench_targets,
    "saturation-handling": block_saturation_handling,
    "lp-tau": block_lp_tau,
    "noise-attribution": block_noise_attribution,
    "robustness-mismatch": lambda: block_robustness("mismatch"),
    "robustness-matched": lambda: block_robustness("matched"),
    "robustness-failures": block_robustness_failures,
    "beyond": block_beyond,
    "paths-runs": block_paths_runs,
    "sideslip-circle-spiral": block_sideslip_circle_spiral,
    "sideslip-figure8": block_sideslip_figure8,
    "sideslip-exit": block_sideslip_exit,
    "drivetrains-full": lambda: block_drivetrains(False),
    "drivetrains-claim": block_drivetrains_claim,
    "drivetrains-circle30": lambda: block_drivetrains(True),
    "rwd-drift-equilibria": block_rwd_drift_equilibria,
    "rwd-drift-runs": block_rwd_drift_runs,
    "robustness-estimator-circle30": lambda: block_robustness_estimator("circle30"),
    "robustness-estimator-figure8": lambda: block_robustness_estimator("figure8"),
    "columns": block_columns,
    "mutation-score": block_mutation_score,
    "mutation-retargeted": block_mutation_retargeted,
    "mutation-rest": block_mutation_rest,
    "mutation-round3": block_mutation_round3,
    "mutation-round3-table": block_mutation_round3_table,
    "mutation-round4": block_mutation_round4,
    "mutation-round4-table": block_mutation_round4_table,
    "mutation-round4-heldout": block_mutation_round4_heldout,
    "mutation-round6": block_mutation_round6,
    "mutation-round7": block_mutation_round7,
    "sideslip-acceptance": block_sideslip_acceptance,
    "commonroad-st": block_commonroad_st,
    "commonroad-std": block_commonroad_std,
    "commonroad-sensitivity": block_commonroad_sensitivity,
    "commonroad-mb": block_commonroad_mb,
    "commonroad-literal": lambda: block_commonroad_details("literal"),
    "commonroad-linear": lambda: block_commonroad_details("linear"),
    "commonroad-wheel": lambda: block_commonroad_details("wheel"),
    "commonroad-defects": lambda: block_commonroad_details("defects"),
    "vehicles-runs": block_vehicles_runs,
    "vehicles-equilibria": block_vehicles_equilibria,
    "rwd-sideslip": block_rwd_sideslip,
    "friction": block_friction,
    "friction-gate": block_friction_gate,
    "windup": block_windup,
    "terminal-cost": block_terminal_cost,
    "excite-recovery": block_excite_recovery,
    "excite-cars": block_excite_cars,
    "estimator-posterior": block_estimator_posterior,
    "excite-draws": block_excite_draws,
    "identify-calibration": block_identify_calibration,
    "identify-calibration-read": block_identify_calibration_read,
    "policy-training": block_policy_training,
    "policy-runs": block_policy_runs,
    "policy-randomized": block_policy_randomized,
    "sideslip-equilibrium": lambda: block_sideslip_equilibrium(False),
    "sideslip-equilibrium-plant": lambda: block_sideslip_equilibrium(True),
    "kappa-sq-sign": block_kappa_sq_sign,
    "tire-fit": block_tire_fit,
    "tir-ellipse": block_tir_ellipse,
    "paths-figure8": block_paths_figure8,
    "paths-track": block_paths_track,
}


def render(text: str, only: set[str] | None = None) -> tuple[str, list[str]]:
    """``text`` with every generated block recomputed; and the names of the blocks that changed."""
    changed = []

    def sub(mt: re.Match) -> str:
        name = mt.group("name")
        if name not in BLOCKS:
            raise KeyError(f"unknown generated block {name!r}")
        if only is not None and name not in only:
            return mt.group(0)
        body = BLOCKS[name]().rstrip("\n") + "\n"
        if body != mt.group("body"):
            changed.append(name)
        return mt.group(1) + body + mt.group(4)

    return BLOCK.sub(sub, text), changed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", action="store_true")
    g.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    stale = []
    for f in FILES:
        text = f.read_text(encoding="utf-8")
        new, changed = render(text)
        stale += [f"{f.relative_to(ROOT)}: {c}" for c in changed]
        if args.write and changed:
            f.write_text(new, encoding="utf-8")
    if args.check and stale:
        print("stale generated blocks (run python benchmarks/readme_tables.py --write):\n  " + "\n  ".join(stale))
        return 1
    print("written: " + ", ".join(stale) if args.write and stale else "all generated blocks are current")
    return 0


if __name__ == "__main__":
    sys.exit(main())
