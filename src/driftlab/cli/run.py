"""``driftlab run``, ``driftlab config``, ``driftlab paths``."""

from __future__ import annotations

import math
import sys

from driftlab.cli.common import EXIT_NOT_HELD, add_config_args, add_part_args, load_from_args, note
from driftlab.errors import DriftlabInputError


def _stop_reason(m: dict, cfg) -> str:
    """Which limit the stop state broke, in words."""
    lim, st = cfg.limits, m.get("stop_state") or {}
    status = m["status"]
    if status == "spun_out" and st:
        if abs(st.get("beta", 0.0)) > math.radians(lim.beta_max):
            return f"|beta| {math.degrees(abs(st['beta'])):.0f} deg > limits.beta_max {lim.beta_max:g} deg"
        return f"|omega| {abs(st.get('omega', 0.0)):.2f} rad/s > limits.omega_max {lim.omega_max:g} rad/s"
    if status == "off_path" and st:
        from driftlab.sim import e_d_bound

        kappa = st.get("kappa_r_true", 0.0)
        bound = e_d_bound(kappa, lim.e_d_max, lim.e_d_share)
        if bound < lim.e_d_max:
            return (f"|e_d| {abs(st.get('e_d_true', 0.0)):.1f} m > {bound:.3g} m, limits.e_d_share {lim.e_d_share:.3g} "
                    f"of the path's radius {1 / abs(kappa):.3g} m there (limits.e_d_max {lim.e_d_max:g} m)")
        return f"|e_d| {abs(st.get('e_d_true', 0.0)):.1f} m > limits.e_d_max {lim.e_d_max:g} m"
    if status == "stalled" and st:
        return f"v {st.get('v', 0.0):.2f} m/s < limits.v_min {lim.v_min:g} m/s"
    if status == "qp_failed":
        return f"{m.get('failed_steps')} steps without a fresh command > limits.qp_failure_fraction {lim.qp_failure_fraction:g}"
    return "the state left the reals"


def _note_drift_profile(path, metrics: dict, kind: str) -> None:
    """A note on stderr when the path carries a drift profile: which controller read it, or that this one did not."""
    if path.drift is None:
        return
    if metrics.get("beta_star_source") == "path":
        print("driftlab: note: the path's drift profile (path.beta or a beta column) replaced controller.beta_ref",
              file=sys.stderr)
    else:
        from driftlab.control import CONTROLLERS

        readers = CONTROLLERS.with_capability("drift-profile")
        print(f"driftlab: note: controller {kind} does not read the path's drift profile (path.beta or a beta column); "
              f"{_kinds_that(readers)}", file=sys.stderr)


def _kinds_that(kinds: tuple[str, ...]) -> str:
    """'a and b do', 'a does' or 'no controller kind does'."""
    return (" and ".join(kinds) or "no controller kind") + (" do" if len(kinds) > 1 else " does")


def _note_online_mu(cfg) -> None:
    """A note on stderr when the estimator estimates the road's mu and the controller does not use it."""
    from driftlab.control import CONTROLLERS
    from driftlab.estimators import ESTIMATORS

    if ESTIMATORS[cfg.estimator.kind].has("online-mu") and not CONTROLLERS[cfg.controller.kind].has("online-mu"):
        print(f"driftlab: note: controller {cfg.controller.kind} does not use the online mu of estimator "
              f"{cfg.estimator.kind} (it is logged only); {_kinds_that(CONTROLLERS.with_capability('online-mu'))}",
              file=sys.stderr)


def _note_rwd_fws(cfg) -> None:
    """A note on stderr when a rear-driven, front-steered car runs a controller that does not drift one: the
    paper's commands rear steering and front drive, which such a car lacks, and drives it in grip."""
    from driftlab.control import CONTROLLERS

    if cfg.vehicle.drivetrain == "rwd-fws" and not CONTROLLERS[cfg.controller.kind].has("rwd-fws-drift"):
        print(f"driftlab: note: controller {cfg.controller.kind} does not drift a rwd-fws car (it drives it in grip, "
              f"docs/drivetrains.md); {_kinds_that(CONTROLLERS.with_capability('rwd-fws-drift'))}", file=sys.stderr)


def _lateral_summary(m: dict) -> str:
    """max and RMS of e_d, or why there are none: a controller on its own course (excite) has a lateral error only
    on the stretches it follows a path (sim.own_course_columns), and none where it never does."""
    if m.get("max_abs_lateral_error") is None:
        return "no lateral metrics (they are of the controller's own course, which it followed on no step)"
    return f"max|e_d| {m['max_abs_lateral_error']:.3f} m, RMS {m['rms_lateral_error']:.3f} m"


def _note_speed_jerk(cfg, path) -> None:
    """The note of :func:`driftlab.paths.speed.jerk_note` on stderr, for a controller bound by the MPC's force rate
    (eq. 13) on a speed profile not already planned under that jerk (P12-P14)."""
    from driftlab.control import CONTROLLERS
    from driftlab.paths.speed import jerk_note

    p = cfg.path.params
    if not CONTROLLERS[cfg.controller.kind].reads("mpc.dFX_max") or (p.speed == "auto" and p.speed_jerk > 0):
        return
    note(jerk_note(path, cfg.mpc.T, 2.0 * cfg.mpc.dFX_max / cfg.controller.vehicle.m, p.speed == "auto"))


def _deg_against(value: float, tol: float, signed: bool = False) -> str:
    """``value`` (deg) with the digits that put it, as printed, on the side of ``tol`` its magnitude is on (2.04
    beyond 2 prints 2.04, not 2.0)."""
    for digits in range(1, 7):
        shown = float(f"{abs(value):.{digits}f}")
        if (shown > tol) == (abs(value) > tol):
            break
    return f"{value:+.{digits}f}" if signed else f"{value:.{digits}f}"


def _hold_quantity(m: dict) -> tuple[str, str, str] | None:
    """(name, value as printed, definition) of the quantity beta_ref_held was judged on; None without one."""
    from driftlab.drift_metrics import BETA_HELD_DEG, hold_measure

    key = m.get("beta_ref_hold_measure") or hold_measure(m.get("steady_state_exists", True))[0]  # older metrics
    value = m.get("beta_ref_hold_error_deg", m.get(key))  # judged without the start-up (older metrics: with it)
    if value is None or m.get("beta_ref_hold_missing"):  # not judged: a note says why
        return None
    signed = key == "steady_beta_error_deg"  # a mean error has a sign; a mean |error| has none
    name, definition = hold_measure(signed)[1:]
    if m.get("beta_ref_hold_since_s", 0.0) > 0.0:
        definition += f", from t = {m['beta_ref_hold_since_s']:.2f} s (the start-up left out)"
    return name, _deg_against(value, m.get("beta_ref_hold_tolerance_deg", BETA_HELD_DEG), signed), definition


def _hold_warning(m: dict) -> str | None:
    """The warning line where beta_ref was not held: the summary's quantity, its value as printed there, its
    definition and the tolerance; None where it was held (or nothing was commanded)."""
    held = _hold_quantity(m)
    if m.get("beta_ref_held") is not False or held is None:
        return None
    name, shown, definition = held
    return (f"driftlab: warning: beta_ref not held: {name} {shown} deg, beyond the {m['beta_ref_hold_tolerance_deg']:g}"
            f" deg tolerance ({definition}; metrics.json {m['beta_ref_hold_measure']}); the car holds another drift "
            "than asked")


def _state_summary(m: dict, window_s: float) -> str:
    """The steady state where the path has one (circle), else the per-section figures (figure-8, track); a run not
    longer than the steady window is averaged whole, its start included (and said so)."""
    window = m.get("steady_window_s", window_s)
    whole = m.get("duration") is not None and window >= m["duration"] - 1e-6
    if not m.get("steady_state_exists", True):
        parts = []
        for kind, plural in (("curve", "curves"), ("straight", "straights")):
            if m.get(f"{kind}_rms_lateral_error") is not None:
                beta = m.get(f"{kind}_mean_abs_beta_deg")
                parts.append(f"{plural} RMS {m[f'{kind}_rms_lateral_error']:.3f} m"
                             + (f" mean|beta| {beta:.1f} deg" if beta is not None else ""))
        held = _hold_quantity(m)
        if held is not None:
            parts.append(f"{held[0]} {held[1]} deg")
        why = m.get("steady_state_missing") or "the path's curvature or beta_ref varies over it"
        if whole:  # the steady window is the whole run: its start (beta_ref's ramp from 0, say) is in it
            head = (f"no steady state: the run is not longer than the {window_s:g} s steady window, which is the "
                    f"whole {window:g} s run, start included, and {why} (its averages: beta "
                    f"{m['steady_sideslip_deg']:.1f} deg, omega {m['steady_yaw_rate']:.3f} rad/s, v "
                    f"{m['steady_speed']:.2f} m/s)")
        else:
            head = f"no steady state in the run's last {window:g} s ({why})"
        return "; ".join((head, ", ".join(parts))) if parts else head
    steady = f"steady (the whole {window:g} s run, start included)" if whole else "steady"
    beta = f"beta {m['steady_sideslip_deg']:.1f} deg"
    held = _hold_quantity(m)
    if "steady_beta_ref_deg" in m and m["steady_beta_ref_deg"] is not None and held is not None:
        beta += f" (beta_ref {m['steady_beta_ref_deg']:.1f}, {held[0]} {held[1]} deg)"
    return (f"{steady} {m['steady_state_lateral_error']:.3f} m, {beta}, omega {m['steady_yaw_rate']:.3f} rad/s, "
            f"v {m['steady_speed']:.2f} m/s")


def default_out(name: str, cfg) -> str:
    """``runs/PATH-PLANT-CONTROLLER-HASH``: HASH is the first 8 hex digits of the SHA-1 of the resolved config
    (config.toml's text), so two requests that differ anywhere (--set, --compensation, --estimator, --profile,
    --duration) never share a default folder, and the same request finds its own."""
    import hashlib

    from driftlab.config import config_to_toml

    digest = hashlib.sha1(config_to_toml(cfg).encode()).hexdigest()[:8]
    return f"runs/{name}-{cfg.plant.kind}-{cfg.controller.kind}-{digest}"


def cmd_run(args) -> int:
    from driftlab.figure_workers import FigureWorkers

    # started first, so that matplotlib's import in the workers overlaps the config, the kernels and the run
    # (by driftlab.cli.main before its imports, where it runs the command line)
    early = getattr(args, "figure_workers", None)
    if early is not None and (args.no_plots or not early.started):
        early.close()
        early = None
    with early or FigureWorkers(enabled=not args.no_plots) as workers:
        return _run(args, workers)


def _run(args, workers) -> int:
    from driftlab.drivetrain import mismatch_note
    from driftlab.paths import build_path, unit_notes
    from driftlab.paths.kinds import axle_limits_note
    from driftlab.plants import PLANTS
    from driftlab.results import check_out_dir, save_run, warn
    from driftlab.road import build_road
    from driftlab.sim import STEADY_WINDOW, resolve_duration, simulate
    from driftlab.startup import without_cffi

    if args.duration is not None and not 0 < args.duration < float("inf"):
        raise DriftlabInputError(f"--duration must be a finite number of seconds > 0, got {args.duration}")
    cfg = load_from_args(args)
    path = build_path(cfg.path, cfg.controller.vehicle)
    for unit_note in unit_notes(path, cfg):
        warn(unit_note)
    build_road(cfg, path)  # [road] mu along this path: refused before anything is written where it does not fit
    cfg = resolve_duration(cfg, args.duration, path)
    name = path.name
    out = args.out if args.out is not None else default_out(name, cfg)
    check_out_dir(out, args.overwrite)
    if args.out is None:
        print(f"driftlab: writing to {out}", file=sys.stderr)
    with without_cffi():  # numba's set-up happens in the run's first kernel call: ~0.1 s less without cffi
        result = simulate(cfg, progress=None, path=path)
    save_run(out, result, plots=not args.no_plots, overwrite=args.overwrite, figure_workers=workers)
    m = result.metrics
    _note_drift_profile(path, m, cfg.controller.kind)
    _note_online_mu(cfg)
    _note_rwd_fws(cfg)
    note(mismatch_note(cfg.vehicle, cfg.controller.vehicle))
    note(PLANTS[cfg.plant.kind].note(cfg))
    _note_speed_jerk(cfg, path)
    note(axle_limits_note(cfg.path.params, cfg.controller.vehicle))
    what = f"{name} on {cfg.plant.kind}, controller {cfg.controller.kind}" + (f" ({m['compensation']})"
                                                                              if m.get("compensation") else "")
    if m["status"] != "ok":
        done = (f"; over the steps logged before it, {_lateral_summary(m)}" if "max_abs_lateral_error" in m else "")
        print(f"{what}: status {m['status']} at t = {m['stopped_at']:.2f} s ({_stop_reason(m, cfg)}){done} -> {out}")
        return EXIT_NOT_HELD
    print(f"{what}: {_lateral_summary(m)}, {_state_summary(m, STEADY_WINDOW)}, status ok -> {out}")
    warning = _hold_warning(m)
    if warning:
        print(warning, file=sys.stderr)
    if m.get("beta_ref_hold_missing"):
        print(f"driftlab: note: beta_ref not judged: {m['beta_ref_hold_missing']}", file=sys.stderr)
    if m.get("wheel_lifted_s", 0.0) > 0.0:
        print(f"driftlab: warning: wheel {', '.join(m['wheel_lifted'])} lifted (load 0) from t = "
              f"{m['wheel_lift_time']:.2f} s, {m['wheel_lifted_s']:.2f} s in all: the load transfer exceeds the "
              "wheel's share, a rollover's start the plant does not model (metrics.json wheel_lifted_s)",
              file=sys.stderr)
    if m.get("past_path_end_m", 0.0) > 0.0:
        print(f"driftlab: note: the run went {m['past_path_end_m']:.1f} m past the end of the open path {name} "
              "(on its final heading); a shorter --duration ends it there", file=sys.stderr)
    return 0


def cmd_config(args) -> int:
    from driftlab.config import config_to_toml
    from driftlab.config_explain import explain

    cfg = load_from_args(args)
    print(explain(cfg) if args.explain else config_to_toml(cfg), end="" if not args.explain else "\n")
    return 0


def cmd_paths(args) -> int:
    import dataclasses

    from driftlab.config import toml_value
    from driftlab.paths import PATHS, PRESETS

    for name in PATHS.names():
        kind = PATHS[name]
        print(f"{name}: {kind.doc}")
        for f in dataclasses.fields(kind.params):
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
            print(f"    {f.name} = {toml_value(default)}  [{f.metadata['unit']}] {f.metadata['doc']}")
    print("presets (driftlab run NAME):")
    width = max(map(len, PRESETS))
    for n, table in PRESETS.items():
        print(f"    {n:<{width}}  {_preset_text(table)}")
    return 0


def _preset_text(table: dict) -> str:
    """A preset's [path] table in words: its kind and the values it sets, a package data file by its name."""
    from pathlib import Path

    import driftlab

    package = Path(driftlab.__file__).resolve().parent
    parts = []
    for key, value in table.items():
        if key == "kind":
            continue
        if key == "file" and Path(value).resolve().is_relative_to(package):
            value = f"{Path(value).resolve().relative_to(package.parent).as_posix()} (package data)"
        parts.append(f"{key} = {value:g}" if isinstance(value, float) else f"{key} = {value}")  # as --set takes it
    return table["kind"] + (f": {', '.join(parts)}" if parts else " (its defaults)")


def register(sub) -> None:
    p = sub.add_parser("run", help="run a controller in closed loop on a path and a plant")
    add_part_args(p)
    p.add_argument("--duration", type=float, help="simulated seconds (default: the config's, else the path's: circle 80, spiral 60)")
    p.add_argument("--out", help="result folder (default runs/PATH-PLANT-CONTROLLER-HASH, HASH: of the resolved config; printed)")
    p.add_argument("--overwrite", action="store_true", help="replace a run already in --out")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_config_args(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("config", help="print the resolved config as TOML (--explain: with every key's unit and meaning)")
    add_part_args(p)
    p.add_argument("--explain", action="store_true", help="the resolved values with each key's unit and meaning as comments")
    add_config_args(p)
    p.set_defaults(func=cmd_config)

    p = sub.add_parser("paths", help="list the path kinds, their parameters and the presets")
    p.set_defaults(func=cmd_paths)
