"""A learned policy as a controller (kind ``policy``; not in the paper): an MLP saved as .npz, run with numpy alone.

The controller forms :class:`driftlab.gym.DriftEnv`'s observation from its measurement (the same
functions, :mod:`driftlab.envcore`), runs the saved multilayer perceptron, clips its output to
[-1, 1] and turns it into a command as DriftEnv turns an action: ``forces``: body forces through
the paper's lower layer (eq. 3, Algorithm 1, eq. 20); ``actuators``: steering angles and torques.
So a policy trained on the env drives ``driftlab run circle30 --controller policy --set
controller.file=policy.npz`` as it drove the env (noise, delay and limits are the run's).

The file (:func:`save_policy` writes it; ``examples/train_policy.py`` from a Stable-Baselines3
PPO policy): ``W0, b0, W1, b1, ...`` (layer i: ``x <- W_i x + b_i``, W_i of shape (out, in)), the
hidden activation ``activation`` (``tanh`` | ``relu``), the output squashing ``output``
(``tanh`` | ``none``), optional ``obs_mean``/``obs_std`` (the observation normalized by them
first), and the env it was trained on: ``action_mode``, ``preview`` (m), ``obs_low``, ``obs_high``
(the observation space's bounds), ``beta_ref`` (rad, for the record), ``trained_on``: the car the env
simulated (JSON text, ``{"vehicle": {...}, "tire": {...}}``, the truth's [vehicle] and [tire]), and
``trained_ranges``: the keys the env randomized (its ``randomize``; JSON text, ``{"vehicle": {key: [low, high]},
"tire": {}}``, empty tables where nothing was).

Not in the paper: a policy knows only the car it was trained on. The controller refuses (one line naming the
key, both values and the tolerance) a run whose car, truth or belief, differs from ``trained_on`` by more than
:data:`CAR_TOLERANCE` in any [vehicle] key or any key of the tyre kind in use (a name such as the drivetrain or
the tyre kind must be equal), or whose truth lies outside ``trained_ranges`` in a randomized key (the range replaces
the tolerance there; the belief is checked against the nominal car, which randomized training kept);
``controller.other_car = true`` accepts it and warns with that line instead. A file without ``trained_on``
(written before it existed) runs with a one-line warning that the car is unchecked; one without ``trained_ranges``
is checked against its nominal car.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from driftlab.config import Config, Params, param
from driftlab.control import CONTROLLERS
from driftlab.errors import ConfigError
from driftlab.paths import ReferencePath
from driftlab.control.allocation import lower_layer
from driftlab.control.reference import REFERENCE_COLUMNS
from driftlab.registry import Column
from driftlab.signals import ActuatorCommand, BodyForces, ControlOutput, Measurement, check_measurement

ACTIVATIONS = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, 0.0), "none": lambda x: x}
ACTION_COLUMNS = ("policy_a0", "policy_a1", "policy_a2", "policy_a3")
"""The policy's action (clipped to [-1, 1]) in the env's action order, logged as columns."""
COLUMNS = (
    Column("e_d", "m", "lateral error as the policy observed it (eq. 4)"),
    Column("e_phi", "rad", "course error psi + beta - psi_r (eq. 4)"),
    Column("e_v", "m/s", "speed error v - v_r (eq. 5)"),
    Column("s_path", "m", "arc length of the policy's projection point"),
    *(c for c in REFERENCE_COLUMNS if c.name == "v_ref"),
    *(Column(name, "-", f"the learned policy's action, entry {i} (FXf, FXr, FYf, FYr or delta_f, delta_r, torque_f, "
                        f"torque_r, over its scale; in [-1, 1])") for i, name in enumerate(ACTION_COLUMNS)),
)
"""The policy controller's diagnostics columns."""


@dataclass(frozen=True)
class PolicyParams(Params):
    """The policy controller's parameters ([controller] with kind = "policy")."""

    SECTION = "controller"

    file: str = param("", "-", "the policy's .npz file (MLP weights and the env it was trained on; driftlab.control.policy)",
                      resource="driftlab_policy.npz")
    other_car: bool = param(False, "-", "run the policy on a car (truth or belief) that differs from the one it was "
                            "trained on beyond CAR_TOLERANCE: a one-line warning instead of the refusal")


CAR_TOLERANCE = 0.02
"""Not in the paper: the relative difference of a [vehicle] or tyre key from the policy's training car beyond which
the car counts as another one (2 %: a scale's reading, a tyre's spread within a batch)."""
TYRE_KEYS = {"mf": ("B_f", "C_f", "B_r", "C_r"), "fiala": ("C_alpha_f", "C_alpha_r")}
"""The [tire] keys each tyre kind reads (besides ``kind``)."""


def car_of(cfg_vehicle, cfg_tire) -> dict:
    """The ``trained_on`` record of a car: its [vehicle] and [tire] as plain dicts."""
    return {"vehicle": dataclasses.asdict(cfg_vehicle), "tire": dataclasses.asdict(cfg_tire)}


def ranges_of(randomize: dict) -> dict:
    """The ``trained_ranges`` record of a DriftEnv's ``randomize`` (``{key: (low, high)}`` over [vehicle] keys):
    ``{"vehicle": {key: [low, high]}, "tire": {}}``."""
    return {"vehicle": {k: [float(lo), float(hi)] for k, (lo, hi) in randomize.items()}, "tire": {}}


def car_difference(trained: dict, vehicle, tire, belief: bool = False, ranges: dict | None = None) -> str | None:
    """One line naming the first key where the car (``vehicle``, ``tire``: the truth, or with ``belief`` the
    controller's belief) differs from ``trained`` (a ``trained_on`` record) beyond :data:`CAR_TOLERANCE`, or where the
    truth's value of a key of ``ranges`` (a ``trained_ranges`` record: the keys its training randomized) lies outside
    its [low, high]; None where it is a training car. Ranges are of the truth: the belief keeps the nominal value."""
    car, section = car_of(vehicle, tire), "controller." if belief else ""
    ranges = ranges or {"vehicle": {}, "tire": {}}
    keys = [("vehicle", k) for k in car["vehicle"]] + [("tire", "kind")]
    if trained["tire"].get("kind") == tire.kind:
        keys += [("tire", k) for k in TYRE_KEYS.get(tire.kind, ())]
    for table, key in keys:
        ours, theirs, span = car[table][key], trained[table].get(key), ranges[table].get(key)
        if span is not None and not belief:
            if not span[0] <= ours <= span[1]:
                return (f"{table}.{key} = {ours!r} is outside the range the policy was trained on, "
                        f"[{span[0]!r}, {span[1]!r}] (its randomized truth): another car than its training cars")
            continue
        if isinstance(ours, str) or isinstance(theirs, str) or theirs is None:
            differs = ours != theirs
        else:
            differs = abs(ours - theirs) > CAR_TOLERANCE * max(abs(theirs), 1e-12)
        if differs:
            kept = "" if span is None else (f"; its training drew the truth's {key} from [{span[0]!r}, {span[1]!r}] "
                                            f"with this belief at {theirs!r} (a key not given in [controller.{table}] "
                                            f"takes [{table}]'s value)")
            return (f"{section}{table}.{key} = {ours!r} but the policy was trained on {theirs!r} (tolerance "
                    f"{CAR_TOLERANCE:.0%}): another car than its training car{kept}")
    return None


class MLP:
    """The saved multilayer perceptron: ``__call__(obs) -> action`` in [-1, 1]^4, numpy only."""

    def __init__(self, file: str | Path):
        import zipfile

        from driftlab.errors import file_problem

        if (why := file_problem(file)) is not None or not zipfile.is_zipfile(file):
            raise ConfigError(f"controller.file = {str(file)!r}: not a readable .npz policy "
                              f"({why or 'not an .npz, a zip of numpy arrays'})")
        try:
            with np.load(file, allow_pickle=False) as z:
                d = {k: z[k] for k in z.files}
        except (OSError, ValueError) as exc:
            why = "it holds Python objects, which a policy file never does" if "pickle" in str(exc) else str(exc)
            raise ConfigError(f"controller.file = {str(file)!r}: not a readable .npz policy ({why})") from None
        n = sum(1 for k in d if k.startswith("W"))
        missing = [k for k in ("action_mode", "preview", "obs_low", "obs_high", "activation", "output",
                               *(f"{p}{i}" for i in range(n) for p in "Wb")) if k not in d]
        if n == 0 or missing:
            raise ConfigError(f"controller.file = {str(file)!r}: a policy needs W0, b0, ... and "
                              f"{', '.join(missing) or 'its layers'}")
        self.layers = [(np.asarray(d[f"W{i}"], float), np.asarray(d[f"b{i}"], float)) for i in range(n)]
        self.activation, self.output = str(d["activation"]), str(d["output"])
        for name in (self.activation, self.output):
            if name not in ACTIVATIONS:
                raise ConfigError(f"controller.file = {str(file)!r}: unknown activation {name!r}; known: "
                                  f"{', '.join(ACTIVATIONS)}")
        self.action_mode = str(d["action_mode"])
        self.preview = tuple(float(x) for x in d["preview"])
        self.obs_low, self.obs_high = np.asarray(d["obs_low"], float), np.asarray(d["obs_high"], float)
        self.trained_on = _trained_on(d, file)
        """The training car (``{"vehicle": {...}, "tire": {...}}``), None in a file written before it was kept."""
        self.trained_ranges = _trained_ranges(d, file, self.trained_on)
        """The truth's randomized keys (``{"vehicle": {key: [low, high]}, "tire": {}}``, empty tables: none), None in
        a file written before they were kept."""
        self.obs_mean = np.asarray(d.get("obs_mean", np.zeros(len(self.obs_low))), float)
        self.obs_std = np.asarray(d.get("obs_std", np.ones(len(self.obs_low))), float)
        if self.layers[0][0].shape[1] != len(self.obs_low) or self.layers[-1][0].shape[0] != 4:
            raise ConfigError(f"controller.file = {str(file)!r}: the layers take {self.layers[0][0].shape[1]} inputs "
                              f"and give {self.layers[-1][0].shape[0]}; the observation has {len(self.obs_low)}, the action 4")

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = (obs - self.obs_mean) / self.obs_std
        hidden = ACTIVATIONS[self.activation]
        for W, b in self.layers[:-1]:
            x = hidden(W @ x + b)
        W, b = self.layers[-1]
        return np.clip(ACTIVATIONS[self.output](W @ x + b), -1.0, 1.0)


def _trained_on(d: dict, file) -> dict | None:
    if "trained_on" not in d:
        return None
    try:
        car = json.loads(str(d["trained_on"]))
        if isinstance(car.get("vehicle"), dict) and isinstance(car.get("tire"), dict):
            return car
    except (ValueError, AttributeError):
        pass
    raise ConfigError(f"controller.file = {str(file)!r}: trained_on is not the JSON of a car "
                      f"({{\"vehicle\": {{...}}, \"tire\": {{...}}}})")


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _trained_ranges(d: dict, file, car: dict | None) -> dict | None:
    if "trained_ranges" not in d:
        return None
    bad = f"controller.file = {str(file)!r}: trained_ranges is not the JSON of ranges ({{\"vehicle\": {{key: [low, high]}}}}"
    try:
        ranges = json.loads(str(d["trained_ranges"]))
    except ValueError:
        raise ConfigError(f"{bad})") from None
    if not isinstance(ranges, dict):
        raise ConfigError(f"{bad})")
    for table, keys in ranges.items():
        if table not in ("vehicle", "tire") or not isinstance(keys, dict):
            raise ConfigError(f"{bad}; got table {table!r})")
        for key, span in keys.items():
            nominal = None if car is None else car[table].get(key)
            ok = (isinstance(span, list) and len(span) == 2 and all(_number(x) and math.isfinite(x) for x in span)
                  and span[0] <= span[1] and (car is None or _number(nominal)))
            if not ok:
                raise ConfigError(f"{bad}; got {table}.{key} = {span!r})")
    return {"vehicle": {}, "tire": {}, **ranges}


def check_car(policy: "MLP", cfg: Config, params: PolicyParams) -> None:
    """Refuse (ConfigError, one line) a run whose truth or belief is another car than ``policy``'s training car,
    or warn with that line where ``params.other_car`` accepts it; warn where the file does not name its car."""
    from driftlab.results import warn

    if policy.trained_on is None:
        warn(f"controller.file = {params.file!r} does not say which car it was trained on (no trained_on, written "
             f"before it was kept): the car is not checked")
        return
    c, ranges = cfg.controller, policy.trained_ranges
    why = car_difference(policy.trained_on, cfg.vehicle, cfg.tire, ranges=ranges)
    if why is not None and ranges is None:
        why += " (the file does not say whether its training randomized the car: written before driftlab kept that)"
    why = why or car_difference(policy.trained_on, c.vehicle, c.tire, belief=True, ranges=ranges)
    if why is None:
        return
    if not params.other_car:
        raise ConfigError(f"{why}; set controller.other_car = true to run it anyway")
    warn(f"{why} (accepted: controller.other_car = true)")


class PolicyController:
    """Runs :class:`MLP` on DriftEnv's observation of each measurement (see the module doc)."""

    name = "policy"

    def __init__(self, cfg: Config, path: ReferencePath, params: PolicyParams):
        if not params.file:
            raise ConfigError("controller.file must name the policy's .npz (e.g. --set controller.file=policy.npz)")
        from driftlab import envcore  # here: envcore imports the loop, which imports this package

        self.core = envcore
        self.policy = MLP(params.file)
        check_car(self.policy, cfg, params)
        self.cfg, self.path, self.T = cfg, path, cfg.mpc.T
        self.scale = envcore.action_scale(cfg, self.policy.action_mode)
        self.delta_max = math.radians(cfg.mpc.delta_max)
        self.reset()

    def reset(self) -> None:
        self.s = 0.0
        self.last_action = np.zeros(4)

    def step(self, meas: Measurement) -> ControlOutput:
        check_measurement(meas, self.cfg.limits.v_min)
        p, core = self.policy, self.core
        err = core.measured_errors(self.path, meas, self.s, self.cfg.scenario.v_ref)
        self.s = float(err[core.E_S])
        v_ref = self.path.speed_at(self.s, self.cfg.scenario.v_ref)  # the speed e_v was formed against
        a = p(core.observation(self.path, err, meas, p.preview, self.last_action, p.obs_low, p.obs_high))
        self.last_action = a
        phys = a * self.scale
        forces = None
        if p.action_mode == "forces":
            c = self.cfg.controller
            cmd = lower_layer(phys, meas, c.vehicle, c.tire, self.cfg.allocation, self.delta_max)[0]
            forces = BodyForces(*(float(x) for x in phys))
        else:
            cmd = ActuatorCommand(*(float(x) for x in phys))
        diag = {"e_d": float(err[core.E_ED]), "e_phi": float(err[core.E_EPHI]), "e_v": float(err[core.E_EV]), "s_path": self.s,
                "v_ref": v_ref,
                **{k: float(v) for k, v in zip(ACTION_COLUMNS, a)}}
        return ControlOutput(cmd, forces, diag)

    def summary(self) -> dict:
        return {}


def save_policy(file: str | Path, layers: list[tuple[np.ndarray, np.ndarray]], env, activation: str = "tanh",
                output: str = "none", obs_mean=None, obs_std=None) -> Path:
    """Write the .npz of a policy: ``layers`` [(W, b), ...] and the DriftEnv ``env`` it acts in (its action mode,
    preview, observation bounds, beta_ref, its car as ``trained_on``, its ``randomize`` as ``trained_ranges``).
    Returns the file's path."""
    env = env.unwrapped
    d = {f"{p}{i}": np.asarray(x, float) for i, (W, b) in enumerate(layers) for p, x in (("W", W), ("b", b))}
    d.update(activation=np.array(activation), output=np.array(output), action_mode=np.array(env.action_mode),
             preview=np.array(env.preview), obs_low=env.observation_space.low, obs_high=env.observation_space.high,
             beta_ref=np.array(env.beta_ref), trained_on=np.array(json.dumps(car_of(env.cfg.vehicle, env.cfg.tire))),
             trained_ranges=np.array(json.dumps(ranges_of(env.randomize))))
    if obs_mean is not None:
        d["obs_mean"], d["obs_std"] = np.asarray(obs_mean, float), np.asarray(obs_std, float)
    file = Path(file)
    np.savez(file, **d)
    return file if file.suffix == ".npz" else file.with_name(file.name + ".npz")


@CONTROLLERS.register("policy", PolicyParams, columns=COLUMNS, sections=("mpc", "scenario", "allocation"),
                      doc="not in the paper: a learned MLP policy of the gym env (.npz, numpy only), its action "
                          "through the paper's lower layer")
def build_policy_controller(cfg: Config, params: PolicyParams, path: ReferencePath) -> PolicyController:
    return PolicyController(cfg, path, params)
