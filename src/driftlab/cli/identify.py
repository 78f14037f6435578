"""``driftlab identify LOG --out belief.toml``: the belief's tyre (mu and the kind's constants per axle) and,
with ``--fit-Iz``, the yaw inertia fitted to a log (not in the paper; docs/identification.md)."""

from __future__ import annotations

from driftlab.cli.common import add_config_args, load_from_args
from driftlab.errors import DriftlabInputError


def cmd_identify(args) -> int:
    from pathlib import Path

    import tomli_w

    from driftlab.identify import belief_table, draw_fit, fit_tyre, read_log
    from driftlab.results import atomic_file, check_out_file

    dest = check_out_file(args.out, args.overwrite, (".toml",))
    figure = None if args.no_figure else check_out_file(
        args.figure or Path(args.out).with_name(Path(args.out).stem + "_fit.png"), args.overwrite, (".png",), "--figure")
    log, run_config = read_log(args.log)
    given = args.config or args.set or args.vehicle
    if not given and run_config is None:  # the fit's forces are m, I_z, a, b times the motion: a body is needed
        raise DriftlabInputError(f"log {args.log} carries no body (a CSV has no config): give the car's --vehicle NAME "
                                 "(driftlab vehicles) or --config CAR.toml with its [vehicle] m, Iz, a, b, r")
    cfg = load_from_args(args) if given else run_config
    body = cfg.controller.vehicle
    print(f"body of the fit ({'given' if given else 'the log config'}): m {body.m:g} kg, I_z {body.Iz:g} kg m^2, "
          f"a {body.a:g} m, b {body.b:g} m, r {body.r:g} m, drivetrain {body.drivetrain}")
    method = args.method or ("prediction" if args.fit_Iz else "rates")
    fit = fit_tyre(log, cfg.controller.vehicle, kind=args.tire, fit_Iz=args.fit_Iz, method=method,
                   tire=cfg.controller.tire)
    print(f"identified from {fit.samples} steps of {args.log} (RMS residual {100 * fit.rms_residual:.2f} % of m g; "
          f"+- Newey-West standard errors over {fit.lags} lags: a log's residuals are serially correlated):")
    for name, value in fit.values.items():
        print(f"  {name:9s} {value:12.5f} +- {fit.sd[name]:.5f} {fit.units[name]}")
    with atomic_file(dest) as tmp:
        tmp.write_text(tomli_w.dumps(belief_table(fit)), encoding="utf-8")
    print(f"belief -> {dest}: the controller's belief only; run it on the same car (the log's --vehicle or its "
          f"tables added to the file), e.g. driftlab run --config {dest}" + ("" if _default_body(body) else " --vehicle NAME"))
    if figure is not None:
        with atomic_file(figure) as tmp:
            draw_fit(log, cfg.controller.vehicle, fit, tmp)
        print(f"fit (force against slip per axle) -> {figure}")
    return 0


def _default_body(body) -> bool:
    """Whether ``body`` is the paper car's (so that the belief file alone runs on the right car)."""
    from driftlab.config import Config

    default = Config().vehicle
    return all(getattr(body, k) == getattr(default, k) for k in ("m", "a", "b", "r", "drivetrain"))


def register(sub) -> None:
    p = sub.add_parser("identify", help="fit the controller's belief (mu and the tyre per axle; I_z with --fit-Iz) "
                                        "to a log: a run folder, an MCAP file (export-log) or a CSV of t, beta, "
                                        "omega, v, delta_f, delta_r, torque_f, torque_r")
    p.add_argument("log", metavar="LOG", help="a run folder, an MCAP file (.mcap, extra [ros]) or a CSV with those "
                                              "columns (SI units, rad)")
    p.add_argument("--out", required=True, metavar="FILE.toml", help="the belief's TOML ([controller.vehicle] mu, "
                                                                      "[controller.tire])")
    p.add_argument("--tire", choices=("mf", "fiala"), default="mf",
                   help="the tyre kind to fit: mf (eq. 2: B, C per axle) or fiala (C_alpha per axle); default mf")
    p.add_argument("--fit-Iz", action="store_true", help="fit the yaw inertia too (refused if the log lacks yaw "
                                                         "accelerations)")
    p.add_argument("--method", choices=("rates", "prediction"), default=None,
                   help="the residual: rates (the online estimate's measurement at the middle of each step, exact to "
                        "O(T^2)) or prediction (each step's one-step prediction by eq. 1, exact whatever the step); "
                        "default rates, prediction with --fit-Iz (the rates' O(T^2) error reaches I_z through omega')")
    p.add_argument("--figure", metavar="FILE.png", help="the fit's figure (default: beside --out, <stem>_fit.png)")
    p.add_argument("--no-figure", action="store_true", help="draw no figure")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file (and the figure)")
    add_config_args(p)  # the body (m, Iz, a, b, r) of the belief; default a run folder's config.toml
    p.set_defaults(func=cmd_identify)
