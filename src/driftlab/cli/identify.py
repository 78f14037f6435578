"""``driftlab identify LOG --out belief.toml``: the belief's tyre (mu and the kind's constants per axle) and,
with ``--fit-Iz``, the yaw inertia fitted to a log (not in the paper; docs/identification.md)."""

from __future__ import annotations

from driftlab.cli.common import add_config_args, load_from_args
from driftlab.errors import DriftlabInputError


def cmd_identify(args) -> int:
    from pathlib import Path

    import tomli_w

    from driftlab.config import as_given
    from driftlab.excite import lifted_note
    from driftlab.identify import belief_table, draw_fit, fit_tyre, read_log
    from driftlab.log_checks import WARNING, method_disagreement
    from driftlab.results import atomic_file, check_out_file

    _refuse_out_on_an_input(args)
    dest = check_out_file(args.out, args.overwrite, (".toml",))
    figure = None if args.no_figure else check_out_file(
        args.figure or Path(args.out).with_name(Path(args.out).stem + "_fit.png"), args.overwrite, (".png",), "--figure")
    notes: list[str] = []
    log, run_config = read_log(args.log, notes)
    for note in notes:  # a warning's text carries its own "warning: "
        print(f"driftlab: {note}" if note.startswith(WARNING) else f"driftlab: note: {note}")
    given = args.config or args.set or args.vehicle
    if not given and run_config is None:  # the fit's forces are m, I_z, a, b times the motion: a body is needed
        raise DriftlabInputError(f"log {args.log} carries no body (a CSV has no config): give the car's --vehicle NAME "
                                 "(driftlab vehicles) or --config CAR.toml with its [vehicle] m, Iz, a, b, r")
    on_log = run_config is not None and not args.config and not args.vehicle  # --set on the log's own config
    cfg = load_from_args(args, as_given(run_config) if on_log else None) if given else run_config
    body = cfg.controller.vehicle
    whose = "the log's config" + (" with --set" if args.set else "") if on_log else "given"
    print(f"body of the fit ({whose}): m {body.m:g} kg, I_z {body.Iz:g} kg m^2, "
          f"a {body.a:g} m, b {body.b:g} m, r {body.r:g} m, drivetrain {body.drivetrain}")
    method = args.method or ("prediction" if args.fit_Iz else "rates")
    fit = fit_tyre(log, cfg.controller.vehicle, kind=args.tire, fit_Iz=args.fit_Iz, method=method,
                   tire=cfg.controller.tire)
    bars = ("+- Newey-West standard error over {} lags (a log's residuals are serially correlated) and the rates' "
            "differencing bias in quadrature" if fit.bias else "+- Newey-West standard errors over {} lags: a log's "
            "residuals are serially correlated").format(fit.lags)
    print(f"identified from {fit.samples} steps of {args.log} (RMS residual {100 * fit.rms_residual:.2f} % of m g; "
          f"{bars}):")
    for name, value in fit.values.items():
        parts = f" (sd {fit.sd[name]:.3g}, bias {fit.bias[name]:+.3g})" if fit.bias else ""
        print(f"  {name:9s} {value:12.5f} +- {fit.uncertainty(name):.5f} {fit.units[name]}{parts}")
    disagreement = None if args.no_method_check else method_disagreement(log, cfg.controller.vehicle, fit,
                                                                            cfg.controller.tire)
    if disagreement:
        print(f"driftlab: warning: {disagreement}")
    table = belief_table(fit)
    _check_loads(table, cfg.controller.vehicle, cfg.controller.tire)
    with atomic_file(dest) as tmp:
        tmp.write_text(tomli_w.dumps(table), encoding="utf-8")
    print(f"belief -> {dest}: the controller's belief only; run it on the same car: {_run_hint(args, body, dest, on_log)}")
    if on_log and (lifted := lifted_note(run_config)) is not None:
        print(f"driftlab: note: {lifted}")
    if figure is not None:
        with atomic_file(figure) as tmp:
            draw_fit(log, cfg.controller.vehicle, fit, tmp)
        print(f"fit (force against slip per axle) -> {figure}")
    return 0


def _check_loads(table: dict, body, tire) -> None:
    """DriftlabInputError (one line; nothing written) where the identified belief is one that ``driftlab run
    --config`` would refuse (a parameter's range, the tyre's stiffness against load): a file that cannot be used."""
    import dataclasses

    from driftlab.errors import ConfigError

    belief = table["controller"]
    try:
        vehicle = dataclasses.replace(body, **belief["vehicle"])
        dataclasses.replace(tire, **belief["tire"]).check_stiffness(vehicle, "controller.tire")
    except ConfigError as exc:
        raise DriftlabInputError(f"the identified belief would be refused by driftlab run, so it is not written: {exc}")


def _run_hint(args, body, dest, on_log: bool) -> str:
    """The run command of the belief on the car it was fitted for: the body's own --vehicle / --config (a run
    folder's config.toml, or CAR.toml where the car is no preset and was given no file), then the belief, then
    the --set given."""
    import shlex
    from pathlib import Path

    cars = [f"--vehicle {shlex.quote(args.vehicle)}"] if args.vehicle else []
    cars += [f"--config {shlex.quote(str(c))}" for c in args.config or []]
    if on_log:
        cars = [f"--config {shlex.quote(str(Path(args.log) / 'config.toml'))}" if Path(args.log).is_dir() else "--config CAR.toml"]
    elif not cars and not _default_body(body):
        cars = ["--config CAR.toml"]
    return " ".join(["driftlab run", *cars, f"--config {shlex.quote(str(dest))}", *(f"--set {shlex.quote(x)}" for x in args.set)])


def _default_body(body) -> bool:
    """Whether ``body`` is the paper car's (so that the belief file alone runs on the right car)."""
    from driftlab.config import Config

    default = Config().vehicle
    return all(getattr(body, k) == getattr(default, k) for k in ("m", "a", "b", "r", "drivetrain"))


def _refuse_out_on_an_input(args) -> None:
    """One line (exit 2) where --out or --figure names a file identify reads: the log, a file of its run folder
    (results.MARKER_FILES), a --config file; --overwrite would have replaced the car's own config with the belief."""
    from pathlib import Path

    from driftlab.results import MARKER_FILES

    log = Path(args.log)
    inputs = {log.resolve(), *((log / f).resolve() for f in MARKER_FILES if log.is_dir()),
              *(Path(c).resolve() for c in (args.config or []))}
    for flag, name in (("--out", args.out), ("--figure", args.figure)):
        if name is not None and Path(name).resolve() in inputs:
            raise DriftlabInputError(f"identify: {flag} {name} is one of its inputs (the log, its run folder's files "
                                     "or a --config): write the belief to a file of its own")


def register(sub) -> None:
    p = sub.add_parser("identify", help="fit the controller's belief (mu and the tyre per axle; I_z with --fit-Iz) "
                                        "to a log: a run folder, an MCAP file (export-log) or a CSV of t, beta, "
                                        "omega, v, delta_f, delta_r, torque_f, torque_r")
    p.add_argument("log", metavar="LOG", help="a run folder, an MCAP file (.mcap, extra [ros]) or a CSV with those "
                                              "columns (SI units, rad; or vx, vy for beta, v, per-wheel torque_fl ... "
                                              "for the axles'; docs/identification.md: what a log may hold)")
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
    p.add_argument("--no-method-check", action="store_true",
                   help="do not fit by the other --method too (a warning where the two disagree beyond their error "
                        "bars; it takes about as long as the fit)")
    p.add_argument("--figure", metavar="FILE.png", help="the fit's figure (default: beside --out, <stem>_fit.png)")
    p.add_argument("--no-figure", action="store_true", help="draw no figure")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file (and the figure)")
    add_config_args(p)  # the body (m, Iz, a, b, r) of the belief; default a run folder's config.toml
    p.set_defaults(func=cmd_identify)
