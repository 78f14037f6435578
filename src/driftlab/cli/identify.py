"""``driftlab identify LOG --out belief.toml``: the belief's eq. 2 (mu, B and C per axle) fitted to a log
(not in the paper; docs/identification.md)."""

from __future__ import annotations

from driftlab.cli.common import add_config_args, load_from_args


def cmd_identify(args) -> int:
    import tomli_w

    from driftlab.config import load_config
    from driftlab.identify import belief_table, fit_tyre, read_log
    from driftlab.results import atomic_file, check_out_file

    dest = check_out_file(args.out, args.overwrite, (".toml",))
    log, run_config = read_log(args.log)
    given = args.config or args.set or args.vehicle
    cfg = load_from_args(args) if given or run_config is None else load_config(run_config)
    fit = fit_tyre(log, cfg.controller.vehicle)
    units = {"mu": "-", "B_f": "1/rad", "C_f": "-", "B_r": "1/rad", "C_r": "-"}
    print(f"identified from {fit.samples} steps of {args.log} (RMS residual {100 * fit.rms_residual:.2f} % of m g):")
    for name, value in fit.values.items():
        print(f"  {name:4s} {value:10.5f} +- {fit.sd[name]:.5f} {units[name]}")
    with atomic_file(dest) as tmp:
        tmp.write_text(tomli_w.dumps(belief_table(fit)), encoding="utf-8")
    print(f"belief -> {dest} (use: driftlab run --config {dest})")
    return 0


def register(sub) -> None:
    p = sub.add_parser("identify", help="fit the controller's belief (mu, B and C per axle of eq. 2) to a log: a run "
                                        "folder or a CSV of t, beta, omega, v, delta_f, delta_r, torque_f, torque_r")
    p.add_argument("log", metavar="LOG", help="a run folder or a CSV with those columns (SI units, rad)")
    p.add_argument("--out", required=True, metavar="FILE.toml", help="the belief's TOML ([controller.vehicle] mu, "
                                                                      "[controller.tire])")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    add_config_args(p)  # the body (m, Iz, a, b, r) of the belief; default a run folder's config.toml
    p.set_defaults(func=cmd_identify)
