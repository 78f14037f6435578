"""``driftlab compare-configurations``: the same drift on 4WD-4WS, 4WD-FWS, RWD-FWS and FWD-FWS cars (issue 14)."""

from __future__ import annotations

import json
from pathlib import Path

from driftlab.cli.common import add_config_args, load_from_args
from driftlab.errors import DriftlabInputError
from driftlab.results import atomic_dir, check_out_dir

COMPARISON_FILES = ("drivetrains.json",)
"""The file that marks a folder as holding a comparison (--overwrite replaces it)."""


def _list(text: str, name: str) -> list[str]:
    items = [x.strip() for x in text.split(",") if x.strip()]
    if not items:
        raise DriftlabInputError(f"{name} must name at least one value")
    return items


def cmd_compare(args) -> int:
    from driftlab.experiments.drivetrains import compare, figure, table

    if args.duration is not None and not 0 < args.duration < float("inf"):
        raise DriftlabInputError(f"--duration must be a finite number of seconds > 0, got {args.duration}")
    try:
        mus = [float(x) for x in _list(args.mu, "--mu")]
    except ValueError:
        raise DriftlabInputError(f"--mu must be comma-separated numbers, got {args.mu!r}") from None
    paths = _list(args.paths, "--paths")
    out = check_out_dir(args.out, args.overwrite, (("comparison", COMPARISON_FILES),))
    base = load_from_args(args)
    rows = compare(paths, mus, duration=args.duration, base=base, log=print)
    with atomic_dir(out) as tmp:
        (tmp / "drivetrains.json").write_text(json.dumps(rows, indent=1))
        (tmp / "drivetrains.md").write_text(f"```\n{table(rows)}\n```\n")
        figure(rows, tmp / "drivetrains.png")
    print(f"-> {out}/drivetrains.json, drivetrains.md, drivetrains.png")
    return 0


def register(sub) -> None:
    p = sub.add_parser("compare-configurations",
                       help="the drift on 4wd-4ws, 4wd-fws, rwd-fws, fwd-fws cars (double-track plant): "
                            "status, path errors, sideslip, tire utilization, time saturated, frictional work")
    p.add_argument("--paths", default="circle30,spiral", help="comma-separated paths (default circle30,spiral)")
    p.add_argument("--mu", default="1.0,0.8", help="comma-separated road mu, also the controller's belief (default 1.0,0.8)")
    p.add_argument("--duration", type=float, help="simulated seconds per run (default: the path's)")
    p.add_argument("--out", default="compare-configurations", help="result folder (default ./compare-configurations)")
    p.add_argument("--overwrite", action="store_true", help="replace a comparison already in --out")
    add_config_args(p)
    p.set_defaults(func=cmd_compare)
