"""Vehicle presets: a published car as the config tables it sets (``--vehicle NAME``, ``[vehicle] preset``). Not in the
paper, whose car is the default (``paper``). ``driftlab vehicles`` lists them with their sources; docs/vehicles.md.

A preset is a registered function returning ``{section: {key: value}}`` for [vehicle], [tire], [mpc] and [limits],
and ``{"plant": {kind: {key: value}}}`` for the plant kinds it fits (applied when that kind is chosen; likewise
``{"path": {"waypoints": {"min_radius": ...}}}``), and
``{"controller": {kind: {key: value}}}`` for the controller kinds whose parameters hold a belief about the car
(applied when that kind is chosen): :func:`controller_beliefs` derives them from the preset's own plant table, so a
number has one owner (the car's), the belief a copy of it that a user may change apart from the truth. Values given
in the config file or by ``--set`` win over the preset's. The limits that are absolute numbers in the paper's config
(rate bounds in N/s, limits in m, rad/s, the double-track plant's wheel inertia, motor and steering limits, a
waypoint path's min_radius) follow
the car by :func:`froude_scaled`, unless the source gives them.
"""

from __future__ import annotations

import math

from driftlab.config import DEFAULT_KINDS, LimitsParams, MPCParams, VehicleParams
from driftlab.errors import ConfigError
from driftlab.registry import Registry

VEHICLES = Registry("vehicle preset", "a function returning the config tables of a published car")
"""The presets by name; :attr:`Kind.doc` is the source."""


def froude_scaled(m: float, L: float, r: float) -> dict:
    """The paper's absolute limits carried to a car of mass ``m`` (kg), wheelbase ``L`` (m) and wheel radius ``r`` (m)
    by dynamic similarity (equal Froude number v^2 / (g L), equal g; not in the paper, docs/vehicles.md): lengths
    scale by l = L / L_paper, times by sqrt(l), forces by m / m_paper, so N/s by (m / m_paper) / sqrt(l), torques
    by force times r / r_paper, wheel inertia by m r^2; the tightest turn a waypoint file may ask for
    (``path.min_radius``, 3 m for the paper's car) is a length."""
    from driftlab.plants.double_track import DoubleTrackParams

    from driftlab.paths.kinds import MIN_RADIUS

    paper, mp, lp, pp = VehicleParams(), MPCParams(), LimitsParams(), DoubleTrackParams()
    ell, force = L / paper.L, m / paper.m
    time, rr = math.sqrt(ell), r / paper.r
    return {
        "mpc": {"dFX_max": mp.dFX_max * force / time, "dFY_max": mp.dFY_max * force / time},
        "limits": {"e_d_max": lp.e_d_max * ell, "v_min": lp.v_min * time, "omega_max": lp.omega_max / time},
        "plant": {"double-track": {
            "wheel_inertia": pp.wheel_inertia * force * rr * rr, "torque_max": pp.torque_max * force * rr,
            "steer_rate_max": pp.steer_rate_max / time, "steer_tau": pp.steer_tau * time, "motor_tau": pp.motor_tau * time,
            "drag_coefficient_area": pp.drag_coefficient_area * ell * ell, "h_cg": pp.h_cg * ell,
            "track_f": pp.track_f * ell, "track_r": pp.track_r * ell, "tire": "section"}},
        "path": {"waypoints": {"min_radius": MIN_RADIUS * ell}},
    }


KIND_TABLES = ("plant", "controller", "path")
"""Sections whose preset tables are per kind, applied when that kind is chosen."""
WHEEL_LOAD_BELIEF = ("h_cg", "track_f", "track_r", "roll_stiffness_front")
"""The double-track plant's geometry that rwd-sideslip's belief on the wheel loads reads (its eq. 16.8); sideslip-mpc
reads ``h_cg`` of it (eq. 17.1)."""


def controller_beliefs(tables: dict) -> dict:
    """``{"controller": {kind: {key: value}}}``: the beliefs about the car that controller kinds take from a preset's
    ``tables``, here rwd-sideslip's wheel loads (docs/derivations.md eq. 16.8) and sideslip-mpc's axle loads under
    longitudinal load transfer (its ``h_cg``, eq. 17.1; the paper kind keeps the paper's static loads) from its
    double-track plant's table
    (the plant's defaults for the keys the table leaves out): truth and belief from the same parameters. Empty
    without a double-track table (the paper car: the single-track belief, as the paper)."""
    from driftlab.plants.double_track import DoubleTrackParams

    plant = tables.get("plant", {}).get("double-track")
    if not plant:
        return {}
    default = DoubleTrackParams()
    # sideslip-mpc's belief holds the axle loads only (docs/derivations.md eq. 17.1): the CG height alone
    return {"controller": {"rwd-sideslip": {k: plant.get(k, getattr(default, k)) for k in WHEEL_LOAD_BELIEF},
                           "sideslip-mpc": {"h_cg": plant.get("h_cg", default.h_cg)}}}


def _merge(base: dict, top: dict) -> dict:
    """``base`` with ``top``'s tables merged over it, one level of tables deep (plant, controller: per kind)."""
    out = {k: dict(v) for k, v in base.items()}
    for section, table in top.items():
        if section in KIND_TABLES:
            out[section] = {kind: {**base.get(section, {}).get(kind, {}), **t} for kind, t in
                            {**base.get(section, {}), **table}.items()}
        else:
            out[section] = {**out.get(section, {}), **table}
    return out


@VEHICLES.register("paper", dict, doc="Xiao et al., the paper's Table 2: the 4WD-4WS sedan, tyre eq. 2 "
                                      "(the defaults; the double-track plant's MF 5.2 .tir)")
def paper() -> dict:
    return {}


@VEHICLES.register("rwd-sedan", dict, doc="Hindiyeh & Gerdes, J. Dyn. Sys. Meas. Control 136 (2014) 051015, vehicle "
                                          "P1 on gravel: m 1724 kg, Iz 1300 kg m^2, a 1.35 m, b 1.15 m, Fiala tyre "
                                          "C_alpha 120 / 175 kN/rad, mu 0.55; rear-driven, front-steered")
def rwd_sedan() -> dict:
    veh = {"m": 1724.0, "Iz": 1300.0, "a": 1.35, "b": 1.15, "mu": 0.55, "drivetrain": "rwd-fws"}
    own = {"vehicle": veh, "tire": {"kind": "fiala", "C_alpha_f": 120000.0, "C_alpha_r": 175000.0}}
    return _merge(froude_scaled(veh["m"], veh["a"] + veh["b"], VehicleParams().r), own)


F1TENTH = {"m": 3.74, "Iz": 0.04712, "a": 0.15875, "b": 0.17145, "mu": 1.0489, "C_Sf": 4.718, "C_Sr": 5.4562,
           "h_cg": 0.074}
"""The F1TENTH car's published single-track parameters (f1tenth_gym's defaults; O'Kelly et al., F1TENTH: an
open-source evaluation environment, NeurIPS 2019 competition track, 2020): kg, kg m^2, m, -, 1/rad (F_y = mu C_S F_z
alpha), m."""


@VEHICLES.register("rc-10", dict, doc="F1TENTH 1/10-scale car (f1tenth_gym parameters, O'Kelly et al. 2020): m 3.74 kg, "
                                      "Iz 0.04712 kg m^2, a 0.15875 m, b 0.17145 m, mu 1.0489, C_S 4.718 / 5.4562 1/rad "
                                      "as a Fiala tyre, h_cg 0.074 m; wheel radius 0.05 m and track 0.27 m estimated; "
                                      "the 4WD-4WS actuation is the paper's")
def rc_10() -> dict:
    p = F1TENTH
    veh = {"m": p["m"], "Iz": p["Iz"], "a": p["a"], "b": p["b"], "mu": p["mu"], "r": 0.05}
    v = VehicleParams(**veh)
    tire = {"kind": "fiala", "C_alpha_f": p["mu"] * p["C_Sf"] * v.Fz_f, "C_alpha_r": p["mu"] * p["C_Sr"] * v.Fz_r}
    own = {"vehicle": veh, "tire": tire, "plant": {"double-track": {"h_cg": p["h_cg"], "track_f": 0.27, "track_r": 0.27}}}
    return _merge(froude_scaled(v.m, v.L, v.r), own)


def paper_radius_scaled(L: float) -> float:
    """The paper car's wheel radius carried to a wheelbase ``L`` (m) by the length scale l = L / L_paper of
    :func:`froude_scaled`, m (not in the paper)."""
    paper = VehicleParams()
    return paper.r * L / paper.L


FROUDE = "froude"
"""Not a published car: ``[vehicle] preset = "froude"`` keeps the config's own [vehicle] and derives every absolute
limit from it by :func:`froude_scaled` (docs/vehicles.md, "Your own car's limits"), the file's and --set's keys
still winning."""
FROUDE_DOC = ("your own car: the [vehicle] you give, every absolute limit of the paper's car (rate bounds, limits, the "
              "double-track plant's inertia, motors, CG height, tracks, path.min_radius) scaled to it by froude_scaled")


def preset_tables(name: str, vehicle: dict | None = None) -> dict:
    """The tables of preset ``name`` with the controller beliefs they imply (:func:`controller_beliefs`; the preset's
    own controller tables win); for :data:`FROUDE`, the tables :func:`froude_scaled` derives from ``vehicle`` (the
    config's [vehicle] table, the paper's values for the keys it leaves out). ConfigError naming the known presets
    if there is none."""
    if name == FROUDE:
        # only numbers: a wrong type is refused by name when [vehicle] itself is built
        given = {k: x for k, x in (vehicle or {}).items() if k in ("m", "Iz", "a", "b", "r")
                 and isinstance(x, (int, float)) and not isinstance(x, bool)}
        v = VehicleParams(**given)
        # the wheel radius is a length of the body: left out, it scales with the wheelbase like the others
        r = v.r if "r" in given else paper_radius_scaled(v.L)
        tables = _merge(froude_scaled(v.m, v.L, r), {} if "r" in given else {"vehicle": {"r": r}})
    elif not isinstance(name, str) or name not in VEHICLES:
        raise ConfigError(f"vehicle.preset = {name!r}: unknown vehicle preset; known: "
                          f"{', '.join((*VEHICLES.names(), FROUDE))}")
    else:
        tables = VEHICLES[name].build()
    return _merge(controller_beliefs(tables), tables)


def apply_preset(data: dict, plant_kind: str) -> None:
    """Put the tables of ``data``'s ``[vehicle] preset`` under ``data``'s own values (in place; the key removed): the
    per-kind tables of :data:`KIND_TABLES` for the plant kind ``plant_kind`` and for ``data``'s controller kind."""
    vehicle = data.get("vehicle")
    if not isinstance(vehicle, dict) or "preset" not in vehicle:
        return
    tables = preset_tables(vehicle.pop("preset"), vehicle)
    controller = data.get("controller", {})
    path = data.get("path", {})
    kinds = {"plant": plant_kind,
             "controller": controller.get("kind", DEFAULT_KINDS["controller"]) if isinstance(controller, dict) else None,
             "path": path.get("kind", DEFAULT_KINDS["path"]) if isinstance(path, dict) else None}
    for section, table in tables.items():
        if section in KIND_TABLES:
            table = table.get(kinds[section], {})
            if not table:
                continue
        given = data.get(section, {})
        if isinstance(given, dict):
            data[section] = {**table, **given}


SCALE_FACTORS = (2.0, 1.5)
"""Not in the paper: (mass, wheelbase) ratios beyond which two cars are of another size, so that absolute limits of
one do not fit the other (:func:`scale_warning`; docs/vehicles.md)."""


def _absolute_keys(tables: dict, cfg) -> dict[str, float]:
    """``{dotted key: value}`` of the numbers of ``tables`` (a :func:`froude_scaled` layout) that apply to ``cfg``:
    the per-kind tables of its own plant and path kinds, the shared tables' keys only where a kind of it reads them."""
    from driftlab.config import is_read

    out = {}
    for section, table in tables.items():
        if section in KIND_TABLES:
            table = table.get(getattr(cfg, section).kind, {})
        out.update({f"{section}.{k}": v for k, v in table.items() if isinstance(v, float)})
    return {k: v for k, v in out.items() if is_read(cfg, k)}


def _value(cfg, dotted: str):
    section, key = dotted.split(".")
    obj = getattr(cfg, section)
    return getattr(getattr(obj, "params", obj), key)


def _sources() -> list[tuple[str, VehicleParams, dict]]:
    """(name, body, absolute numbers in froude_scaled's layout) of the cars whose limits ship: the paper's, the presets'."""
    paper = VehicleParams()
    # the paper's wheel radius is one of its absolute lengths: a small car keeping it is warned of it too
    out = [("the paper car", paper, _merge(froude_scaled(paper.m, paper.L, paper.r), {"vehicle": {"r": paper.r}}))]
    for name in VEHICLES.names():
        tables = VEHICLES[name].build()
        if tables:
            out.append((f"preset {name}", VehicleParams(**tables.get("vehicle", {})), tables))
    return out


def kept_absolute(cfg) -> tuple[str, VehicleParams, list[str]] | None:
    """(name, body, keys) of the car whose absolute limits ``cfg`` keeps although its body differs in size from
    that car's (:data:`SCALE_FACTORS`): the paper car's defaults, or a preset's applied over another [vehicle].
    None where they fit."""
    body = cfg.vehicle
    for name, car, tables in _sources():
        ratios = (body.m / car.m, body.L / car.L)
        if all(1.0 / f <= q <= f for q, f in zip(ratios, SCALE_FACTORS)):
            continue
        kept = [k for k, v in _absolute_keys(tables, cfg).items() if math.isclose(_value(cfg, k), v, rel_tol=1e-9)]
        if kept:
            return name, car, kept
    return None


def scale_warning(cfg) -> str | None:
    """One line where :func:`kept_absolute` finds limits of another car's size: which keys stay that car's, and
    how to get this car's (``[vehicle] preset = "froude"``, or the nearest preset). None where they fit."""
    body, found = cfg.vehicle, kept_absolute(cfg)
    if found is None:
        return None
    name, car, kept = found
    near = min(_sources()[1:], key=lambda x: abs(math.log(body.m / x[1].m)) + abs(math.log(body.L / x[1].L)))
    return (f"the car (m {body.m:g} kg, wheelbase {body.L:g} m) is not of the size of {name} ({car.m:g} kg, "
            f"{car.L:g} m), yet {', '.join(kept)} keep its absolute values: [vehicle] preset = \"{FROUDE}\" "
            f"scales them to this car (froude_scaled; your keys still win), or start from the nearest preset, "
            f"{near[0].removeprefix('preset ')} (docs/vehicles.md)")
