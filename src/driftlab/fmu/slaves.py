"""The FMI 2.0 co-simulation slaves (pythonfmu) of the controller and of the plant.

Both wrap the existing objects (:func:`driftlab.control.build_controller`,
:func:`driftlab.plants.build_plant`); nothing of the loop or of the equations is
copied here. Each FMU carries the resolved config it was exported with as the
resource ``driftlab_config.toml``; its keys that matter to the FMU are FMI parameters
(structured names, ``mpc.Q[1]`` for list entries), so a master can change them
before initialization; the part kinds (``path.kind``, ...) are constants (export again
for another kind). The objects are built in ``exitInitializationMode`` from the
parameters as set then.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability
from pythonfmu import Boolean, Integer, Real, String
from pythonfmu.enums import Fmi2Status

CONFIG_RESOURCE = "driftlab_config.toml"
"""The resolved config inside each FMU's resources folder."""
KIND_KEYS = ("path.kind", "plant.kind", "controller.kind")
CONTROLLER_SECTIONS = ("controller", "mpc", "allocation", "path", "scenario.v_ref", "limits.v_min")
"""What the controller FMU exposes: its kind and belief, [mpc], [allocation], the path, the reference speed, the
speed below which it refuses to step (the loop's "stalled")."""
PLANT_SECTIONS = ("vehicle", "plant")
"""What the plant FMU exposes: the true vehicle and the plant kind's table (and the sections the kind declares it
reads, e.g. the nominal plant's [tire])."""
INITIAL_NAMES = ("x", "y", "psi", "beta", "omega", "v")
INITIAL_UNITS = ("m", "m", "rad", "rad", "rad/s", "m/s")


def flatten(data: dict, selection: tuple[str, ...]) -> dict[str, object]:
    """``{"mpc.Q[1]": 2900.0, "path.kind": "circle", ...}`` of the selected tables (or single keys) of a config dict."""
    out: dict[str, object] = {}

    def walk(prefix: str, node) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(f"{prefix}.{k}", v)
        elif isinstance(node, list):
            for i, v in enumerate(node, start=1):
                out[f"{prefix}[{i}]"] = v
        else:
            out[prefix] = node

    for sel in selection:
        node = data
        for k in sel.split("."):
            node = node[k]
        walk(sel, node)
    return out


def unflatten_into(data: dict, flat: dict[str, object]) -> dict:
    """``data`` (a config dict) with the flat values written back (lists rebuilt from their entries)."""
    import copy

    out = copy.deepcopy(data)
    for name, value in flat.items():
        keys = name.split(".")
        last = keys[-1]
        node = out
        for k in keys[:-1]:
            node = node[k]
        if last.endswith("]"):
            key, idx = last[:-1].split("[")
            node[key][int(idx) - 1] = value
        else:
            node[last] = value
    return out


def _value(data: dict, dotted: str):
    """The value of a dotted key of a config dict, None where it has none."""
    node = data
    for k in dotted.split("."):
        if not isinstance(node, dict) or k not in node:
            return None
        node = node[k]
    return node


def carried_files(data: dict, tables: tuple[str, ...]) -> dict[str, tuple[str, str]]:
    """``{dotted key: (the file it names, its resource name)}``: the file keys (:func:`driftlab.config.resource_keys`)
    of ``data``'s ``tables`` that name a file, which the FMU carries in its resources folder (the policy's .npz, a user
    .tir, a waypoint CSV): the FMU then runs where they are not."""
    from driftlab.config import resource_keys

    return {key: (given, resource) for key, resource in resource_keys(data).items()
            if key.split(".")[0] in tables and (given := _value(data, key))}


def _describe(cfg, name: str) -> str:
    from driftlab.config import field_of

    base = name.split("[")[0]
    if base in KIND_KEYS:
        return f"{base.split('.')[0]} kind (a constant: export again for another kind)"
    try:
        f = field_of(cfg, base)
    except Exception:  # a key the config module does not describe: leave it undocumented
        return ""
    return f"[{f.metadata.get('unit', '-')}] {f.metadata.get('doc', '')}"


_PINNED: list = []


def pin_namespace(namespace: dict) -> None:
    """Hold one more reference to an FMU module's namespace (its ``globals()``).

    Works around pythonfmu 0.7.0's binary, which loses a reference to the slave module's
    ``__dict__`` when it loads the FMU in a Python host (fmpy): measured with a generated
    one-class module, the namespace's refcount fell from 1 to 0 at the first fmi2Instantiate,
    the dict was freed under its module (valgrind: a freed dict read by the garbage collector)
    and the host crashed at its next collection. Pinned once at import (the generated module
    calls this before the loader looks for its class) and once more by each instance, the
    refcount stayed constant over 5 instantiations and the host ran clean. A pin costs nothing:
    the module lives as long as the process anyway.
    """
    _PINNED.append(namespace)


class _ConfigSlave(Fmi2Slave):
    """Common part: the embedded config as FMI parameters; the objects built at initialization."""

    author = "driftlab"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        import sys

        from driftlab.config import config_from_dict, config_to_dict, read_toml
        from driftlab.paths import build_path

        module = sys.modules.get(type(self).__module__)
        if module is not None:  # for the next fmi2Instantiate (see pin_namespace)
            pin_namespace(vars(module))
        self._init_error: str | None = "driftlab: exitInitializationMode was not called"
        self._built = False  # after exitInitializationMode: the parameters are fixed (FMI 2.0, variability fixed)
        self._resources = Path(self.resources) if self.resources else None
        if self._resources is None or not (self._resources / CONFIG_RESOURCE).is_file():
            raise RuntimeError(f"{CONFIG_RESOURCE} missing from the FMU's resources; export the FMU again")
        data = read_toml(self._resources / CONFIG_RESOURCE)
        from driftlab.config import resource_keys

        self._carried = {k: str(self._resources / r) for k, r in resource_keys(data).items() if _value(data, k) == r}
        """The keys naming a file the FMU carries (their value its resource name), and where it lies here."""
        self._base_cfg = config_from_dict(unflatten_into(data, self._carried))
        self._base = config_to_dict(self._base_cfg)
        self._params = flatten(self._base, self.sections(self._base_cfg))
        for key in self._carried.keys() & self._params.keys():
            self._params[key] = _value(data, key)  # the parameter names it; where it lies differs per host
        try:
            from importlib.metadata import version

            self.version = version("driftlab")
        except Exception:  # driftlab run from a source tree without metadata
            self.version = None
        cfg = self._base_cfg
        self._path = build_path(cfg.path, cfg.controller.vehicle)
        stop = cfg.scenario.duration or self._path.default_duration  # what `driftlab run` would run
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=stop, step_size=cfg.mpc.T)
        for name, value in self._params.items():
            self._register_param(name, value)

    @classmethod
    def sections(cls, cfg) -> tuple[str, ...]:
        """The config tables (or single keys) this FMU exposes as parameters."""
        raise NotImplementedError

    @classmethod
    def reads(cls, cfg) -> tuple[str, ...]:
        """The config tables this FMU builds from: its parameters' and the path's (both FMUs start on it)."""
        return tuple(dict.fromkeys((*(s.split(".")[0] for s in cls.sections(cfg)), "path")))

    def _register_param(self, name: str, value, desc: str | None = None) -> None:
        get = lambda n=name: self._params[n]  # noqa: E731

        def put(v, n=name):
            if self._built:
                self._refuse_set(n, v)
            else:
                self._params[n] = v

        desc = desc or _describe(self._base_cfg, name) or None
        if name in KIND_KEYS:
            self.register_variable(String(name, causality=Fmi2Causality.local, variability=Fmi2Variability.constant,
                                          initial=Fmi2Initial.exact, description=desc, getter=get))
            return
        cls = Boolean if isinstance(value, bool) else Integer if isinstance(value, int) else \
            Real if isinstance(value, float) else String
        self.register_variable(cls(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                   description=desc, getter=get, setter=put))

    def _register_io(self, name: str, causality: Fmi2Causality, description: str, initial=None,
                     start: float = 0.0) -> None:
        setattr(self, name, float(start))
        self.register_variable(Real(name, causality=causality, description=description, initial=initial,
                                    variability=Fmi2Variability.continuous), nested=False)

    def _located(self, flat: dict) -> dict:
        """``flat`` with each key that names a file the FMU carries pointing into the resources."""
        from pathlib import PurePath

        return {**flat, **{k: path for k, path in self._carried.items() if flat.get(k) == PurePath(path).name}}

    def _config(self):
        """The Config of the parameters as the master set them (ConfigError names a bad one)."""
        from driftlab.config import config_from_dict

        return config_from_dict(unflatten_into(self._base, self._located(self._params)))

    def _fail(self, msg: str) -> bool:
        """Refuse the step: log ``msg`` (status error), also on the host's stderr, and return False."""
        self.log(msg, Fmi2Status.error)
        # FMI 2.0 (2.1.3): an fmi2Error's message is shown to the user, debug mode or not; pythonfmu 0.7.0
        # forwards log messages only when the host turned logging on (fmpy's default: off), so say it here too
        print(msg, file=sys.stderr, flush=True)
        return False

    # pythonfmu 0.7.0 corrupts the host's memory when a Python exception escapes a slave call
    # (measured: a refused parameter raised from exitInitializationMode crashed the host at a
    # later garbage collection; its handler frees the slave's objects and returns fmi2Fatal). So
    # nothing escapes: a failure is logged with status error, and doStep returns false, which
    # pythonfmu turns into fmi2Discard with fmi2Terminated true, until the FMU is set up again.
    def _refuse_set(self, name: str, value) -> None:
        """A parameter set after initialization: FMI 2.0 (variability "fixed") allows it only in initialization
        mode. The value is not taken (getReal reads the one in use), and, as pythonfmu 0.7.0 gives a setter no status
        but by an exception (which corrupts the host, see below), the refusal is logged with status error and every
        doStep after it fails with it (fmi2Discard): the run does not go on silently with another value."""
        self._init_error = (f"driftlab: parameter {name} = {value!r} set after initialization; refused (a fixed "
                            f"parameter: set it between enterInitializationMode and exitInitializationMode)")
        self._fail(self._init_error)

    def exit_initialization_mode(self):
        self._built = True
        self._init_error = None
        try:
            self._build()
        except Exception as exc:  # DriftlabInputError names the bad key; anything else is a bug, logged as such
            from driftlab.errors import DriftlabInputError

            text = str(exc).splitlines()[0] if isinstance(exc, DriftlabInputError) else repr(exc)
            self._init_error = f"driftlab: {text}"
            self.log(self._init_error, Fmi2Status.error)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._init_error is not None:
            return self._fail(f"{self._init_error} (the FMU cannot step)")
        try:
            return self._step(current_time, step_size)
        except Exception as exc:
            return self._fail(f"driftlab: step at t = {current_time:.6g} s failed: {exc!r}")

    def _build(self) -> None:
        """Build the driftlab object from the parameters (exitInitializationMode)."""
        raise NotImplementedError

    def _step(self, current_time: float, step_size: float) -> bool:
        raise NotImplementedError


class ControllerSlave(_ConfigSlave):
    """The controller of the embedded config (default: the paper's) as a sampled FMU.

    Inputs: the measured state x, y [m], psi, beta [rad], omega [rad/s], v [m/s] at the
    communication point t. ``doStep(t, T)`` runs one controller sample (T = mpc.T, the only
    step size accepted) and sets the outputs delta_f, delta_r [rad], torque_f, torque_r
    [N m]: the command to hold over [t, t + T]. A master that steps this FMU before the
    plant at each communication point (Gauss-Seidel) reproduces the in-process loop; one
    that steps both at once (Jacobi) adds one sample of actuator delay.
    """

    @classmethod
    def sections(cls, cfg) -> tuple[str, ...]:
        return CONTROLLER_SECTIONS
    description = "driftlab controller (Xiao et al. hierarchical drift MPC): measured state in, actuator commands out"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        from driftlab.signals import COMMAND_NAMES, STATE_NAMES

        from driftlab.sim import start_state

        initial = dataclasses.astuple(start_state(self._path, self._base_cfg.scenario.v_ref))  # the inputs start where the loop starts
        for n, unit, value in zip(STATE_NAMES, INITIAL_UNITS, initial):
            self._register_io(n, Fmi2Causality.input, f"[{unit}] measured {n} (start: the path's start)", start=value)
        for n, unit in zip(COMMAND_NAMES, ("rad", "rad", "N m", "N m")):
            self._register_io(n, Fmi2Causality.output, f"[{unit}] command held over the next step",
                              initial=Fmi2Initial.exact)

    def _build(self) -> None:
        from driftlab.control import build_controller
        from driftlab.paths import build_path

        cfg = self._config()
        self._ctrl = build_controller(cfg, build_path(cfg.path, cfg.controller.vehicle))
        self._ctrl.reset()
        self.T = float(self._ctrl.T)

    def _step(self, current_time: float, step_size: float) -> bool:
        from driftlab.errors import MeasurementError
        from driftlab.signals import Measurement

        if abs(step_size - self.T) > 1e-9 * self.T:
            return self._fail(f"driftlab: communication step {step_size} s; the controller samples at mpc.T = {self.T} s only")
        meas = Measurement(self.x, self.y, self.psi, self.beta, self.omega, self.v)
        try:
            cmd = self._ctrl.step(meas).command  # the controller refuses a state it cannot act on (check_measurement)
        except MeasurementError as exc:
            return self._fail(f"driftlab: input at t = {current_time:.6g} s: {exc}")
        self.delta_f, self.delta_r, self.torque_f, self.torque_r = cmd.delta_f, cmd.delta_r, cmd.torque_f, cmd.torque_r
        return True


class PlantSlave(_ConfigSlave):
    """The plant of the embedded config (``export-fmu plant``: double-track unless the config names a kind) as an FMU.

    Parameters also hold the initial state ``initial.x`` ... ``initial.v`` (default: the
    start of the config's path at [scenario] v_ref, as the in-process loop starts).
    Inputs: delta_f, delta_r [rad], torque_f, torque_r [N m], held over each step. Outputs:
    the state x, y [m], psi, beta [rad], omega [rad/s], v [m/s] and the body-frame axle
    forces FXf, FXr, FYf, FYr [N] with the utilizations util_f, util_r [-], at the end of
    the step. Any communication step size is accepted (the plant integrates at plant.dt and
    takes a shorter last step for a remainder).
    """

    @classmethod
    def sections(cls, cfg) -> tuple[str, ...]:
        from driftlab.plants import PLANTS

        # and the config sections the plant kind declares it reads (the nominal plant: [tire])
        return PLANT_SECTIONS + tuple(s for s in PLANTS[cfg.plant.kind].sections if s not in PLANT_SECTIONS)
    description = "driftlab plant (4WD-4WS vehicle): actuator commands in, state and axle forces out"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        from driftlab.signals import AXLE_FORCE_NAMES, COMMAND_NAMES, STATE_NAMES

        from driftlab.sim import start_state

        initial = dataclasses.astuple(start_state(self._path, self._base_cfg.scenario.v_ref))  # where the loop starts
        for n, unit, value in zip(INITIAL_NAMES, INITIAL_UNITS, initial):
            name = f"initial.{n}"
            self._params[name] = float(value)
            self._register_param(name, float(value), f"[{unit}] initial {n} (default: the path's start)")
        for n, unit in zip(COMMAND_NAMES, ("rad", "rad", "N m", "N m")):
            self._register_io(n, Fmi2Causality.input, f"[{unit}] actuator command, held over the step")
        for n, unit in zip(STATE_NAMES, INITIAL_UNITS):
            self._register_io(n, Fmi2Causality.output, f"[{unit}] state", initial=Fmi2Initial.calculated)
        for n in AXLE_FORCE_NAMES:
            unit = "-" if n.startswith("util") else "N"
            self._register_io(n, Fmi2Causality.output, f"[{unit}] body-frame axle force / tire utilization",
                              initial=Fmi2Initial.calculated)

    def _config(self):
        from driftlab.config import config_from_dict

        flat = {k: v for k, v in self._params.items() if not k.startswith("initial.")}
        return config_from_dict(unflatten_into(self._base, self._located(flat)))

    def _build(self) -> None:
        from driftlab.plants import build_plant
        from driftlab.signals import Measurement

        self._plant = build_plant(self._config())
        self._plant.reset(Measurement(*(self._params[f"initial.{n}"] for n in INITIAL_NAMES)))
        self._publish()

    def _publish(self) -> None:
        m, f = self._plant.measure(), self._plant.axle_forces()
        for obj in (m, f):
            for k, v in dataclasses.asdict(obj).items():
                setattr(self, k, v)

    def _step(self, current_time: float, step_size: float) -> bool:
        from driftlab.signals import ActuatorCommand

        try:
            self._plant.advance(ActuatorCommand(self.delta_f, self.delta_r, self.torque_f, self.torque_r), step_size)
        except (FloatingPointError, OverflowError, ZeroDivisionError, ValueError) as exc:
            return self._fail(f"driftlab: the plant diverged at t = {current_time + step_size:.6g} s ({exc})")
        self._publish()
        return all(math.isfinite(getattr(self, n)) for n in INITIAL_NAMES) or \
            self._fail(f"driftlab: the plant state is not finite at t = {current_time + step_size:.6g} s")
