"""``driftlab export-log RUN --format mcap --out FILE.mcap``: a run folder as a car's logger writes it (not in the
paper; :mod:`driftlab.export_log`, docs/identification.md)."""

from __future__ import annotations

from driftlab.errors import DriftlabInputError


def cmd_export_log(args) -> int:
    from pathlib import Path

    from driftlab.export_log import write_mcap
    from driftlab.results import atomic_file, check_out_file, read_timeseries

    run = Path(args.run)
    if not (run / "timeseries.csv").is_file():
        raise DriftlabInputError(f"{run} is not a run folder (no timeseries.csv)")
    dest = check_out_file(args.out, args.overwrite, (".mcap",))
    config = run / "config.toml"
    text = config.read_text(encoding="utf-8") if config.is_file() else None
    with atomic_file(dest) as tmp:
        write_mcap(read_timeseries(run / "timeseries.csv"), text, tmp)
    print(f"{run} -> {dest} (MCAP: /driftlab/state, /driftlab/command, config record driftlab.config)")
    return 0


def register(sub) -> None:
    p = sub.add_parser("export-log", help="write a run folder as a log file a car's logger writes (MCAP; extra [ros])")
    p.add_argument("run", metavar="RUN", help="a run folder")
    p.add_argument("--format", required=True, choices=("mcap",), help="the file format")
    p.add_argument("--out", required=True, metavar="FILE.mcap", help="the log file")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    p.set_defaults(func=cmd_export_log)
