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
    from driftlab.control.excite import drift_kind_of, scaled
    from driftlab.sim import resolve_duration

    if cfg.controller.kind != "excite":
        raise ConfigError(f"excite: controller.kind must be \"excite\", got {cfg.controller.kind!r}")
    veh = cfg.controller.vehicle
    p = scaled(cfg.controller.params, veh)
    if duration is None:
        duration = cfg.scenario.duration or p.schedule_s(drift_kind_of(p, veh) != "none")
    cfg = cfg.replace(limits=dataclasses.replace(cfg.limits, e_d_max=FREE_E_D, e_d_share=0.0),
                      scenario=dataclasses.replace(cfg.scenario, v_ref=p.speeds[0]))
    return resolve_duration(cfg, duration)


def run_excite(cfg: Config, duration: float | None = None):
    """The excitation run of ``cfg`` (:func:`excite_config`): a :class:`driftlab.sim.SimResult`."""
    from driftlab.sim import simulate

    cfg = excite_config(cfg, duration)
    return simulate(cfg, prediction_times=())
