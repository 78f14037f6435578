"""``driftlab excite``: the excitation manoeuvre (controller kind ``excite``, :mod:`driftlab.control.excite`) run as
an ordinary closed-loop run (issue 23 item 1). Not in the paper; docs/identification.md."""

from __future__ import annotations

import dataclasses

from driftlab.config import Config
from driftlab.errors import ConfigError

FREE_E_D = 1e9
"""[limits] e_d_max of an excitation run, m: the manoeuvre is not judged against a path (it leaves it by design);
spin-out (beta_max, omega_max) and stall still stop it."""


def excite_config(cfg: Config, duration: float | None = None) -> Config:
    """``cfg`` (controller kind ``excite``) made an excitation run: e_d_max lifted (FREE_E_D), the start speed the
    first segment's, [scenario] duration ``duration``, else the config's, else the schedule's length (its numbers
    carried to the belief's car, :func:`driftlab.control.excite.scaled`)."""
    from driftlab.sim import resolve_duration

    if cfg.controller.kind != "excite":
        raise ConfigError(f"excite: controller.kind must be \"excite\", got {cfg.controller.kind!r}")
    check_limits_fit(cfg)
    p, drifts = schedule(cfg)
    if duration is None:
        duration = cfg.scenario.duration or p.schedule_s(drifts)
    cfg = cfg.replace(limits=dataclasses.replace(cfg.limits, e_d_max=FREE_E_D, e_d_share=0.0),
                      scenario=dataclasses.replace(cfg.scenario, v_ref=p.speeds[0]))
    return resolve_duration(cfg, duration)


LIFTED = ("limits.e_d_max", "limits.e_d_share", "scenario.v_ref", "scenario.duration")
"""The keys :func:`excite_config` sets for the manoeuvre: an excitation run's config.toml holds them as the manoeuvre
had them, not as the car's own runs need them (:func:`lifted_note`)."""


def lifted_note(cfg: Config) -> str | None:
    """For the config of an excitation run (controller kind ``excite``), the line that says which of its keys are
    the manoeuvre's (:data:`LIFTED`): a drift run on "the same car" from that file keeps them unless given."""
    if cfg.controller.kind != "excite":
        return None
    return (f"its config.toml is the excitation run's: controller.kind excite and {', '.join(LIFTED)} are the "
            "manoeuvre's (e_d_max lifted, the first segment's speed); give your own controller, path, those limits "
            "and speed after it (or a car file of your own)")


def schedule(cfg: Config):
    """(the manoeuvre's parameters carried to the belief's car, whether its schedule holds a drift there):
    :func:`driftlab.control.excite.scaled` and ``drift_kind_of``; ``schedule_s`` of them is the schedule's length."""
    from driftlab.control.excite import drift_kind_of, scaled

    p = scaled(cfg.controller.params, cfg.controller.vehicle)
    return p, drift_kind_of(p, cfg.controller.vehicle) != "none"


def schedule_cut_note(cfg: Config, duration: float) -> str | None:
    """The line that says a run of ``duration`` s (its stop where it stopped) cut the manoeuvre's schedule short
    (which parts it left out: speeds' segments, the held drift), None where it ran it whole."""
    p, drifts = schedule(cfg)
    whole = p.schedule_s(drifts)
    if duration >= whole - 1e-9:
        return None
    segments = min(int(duration // p.segment_s()), len(p.speeds))
    return (f"the run ({duration:g} s) cut the manoeuvre's schedule of {whole:g} s short: {segments} of its "
            f"{len(p.speeds)} speed segments whole{', no held drift' if drifts else ''}; identify refuses a log without "
            "slips past the tyres' peak (docs/identification.md)")


RUN_LIMITS = ("limits.v_min", "limits.omega_max")
"""The run limits that still judge an excitation run (e_d_max is lifted): in m/s and rad/s, they must be the car's."""


def check_limits_fit(cfg: Config) -> None:
    """Refuse in one line a schedule carried to the car (``scale = "froude"``, the default) under stall and spin-out
    limits kept absolute from a car of another size (the paper car's v_min 1 m/s against a 1/10-scale car's
    1.6 m/s segment: stalled in its first ramp): the fix is [vehicle] preset = "froude" (docs/vehicles.md)."""
    from driftlab.vehicles import FROUDE, kept_absolute

    if cfg.controller.params.scale != "froude":
        return
    found = kept_absolute(cfg)
    keys = [k for k in (found[2] if found else ()) if k in RUN_LIMITS]
    if not keys:
        return
    name, car, _ = found
    veh = cfg.vehicle
    values = ", ".join(f"{k} {_limit(cfg, k):g}" for k in keys)
    raise ConfigError(f"excite: its schedule is carried to this car (m {veh.m:g} kg, wheelbase {veh.L:g} m) but {values} "
                      f"are {name}'s absolute limits ({car.m:g} kg, {car.L:g} m), which stop it (stalled or spun out): "
                      f"set [vehicle] preset = \"{FROUDE}\" (limits carried to the car) or give those keys for this car")


def _limit(cfg: Config, dotted: str) -> float:
    return getattr(cfg.limits, dotted.removeprefix("limits."))


def run_excite(cfg: Config, duration: float | None = None):
    """The excitation run of ``cfg`` (:func:`excite_config`): a :class:`driftlab.sim.SimResult`."""
    from driftlab.sim import simulate

    cfg = excite_config(cfg, duration)
    return simulate(cfg, prediction_times=())
