"""driftlab: autonomous drift control of 4WD-4WS vehicles (Xiao et al.), as parts that compose.

The parts, each chosen by kind from its registry and built from a config, or
written by you:

- paths (:data:`PATHS`): where to drive; ``ReferencePath`` is their interface;
- plants (:data:`PLANTS`): the simulated vehicle, the truth (``[vehicle]``, ``[tire]``, ``[plant]``);
- controllers (:data:`CONTROLLERS`): what drives it, with its own belief of the vehicle
  (``[controller.vehicle]``, ``[controller.tire]``); ``Controller`` is their interface;
- estimators (:data:`ESTIMATORS`, not in the paper): what sits between the sensor and the
  controller (``[estimator]``; default ``none``, the measurement as it is);
- :class:`ClosedLoop` composes them step by step; :func:`simulate` builds and runs a
  whole config; :func:`save_run` writes a :class:`SimResult` as a run folder.

See docs/api.md for worked examples.
"""

from __future__ import annotations

__version__ = "0.2.0"

# Imported on first use (PEP 562): ``import driftlab.cli`` stays light, so the CLI can set the BLAS
# thread count before numpy loads and turn Ctrl-C during start-up into one line.
_EXPORTS = {
    "driftlab.config": ("Config", "ControllerConfig", "PartConfig", "Params", "param", "load_config", "config_from_dict",
                        "config_to_dict", "config_to_toml", "explain", "with_parts"),
    "driftlab.paths": ("PATHS", "PRESETS", "ReferencePath", "build_path"),
    "driftlab.paths.base": ("PathPoint", "Projection"),
    "driftlab.plants": ("PLANTS", "Plant", "build_plant"),
    "driftlab.control": ("CONTROLLERS", "Controller", "build_controller"),
    "driftlab.control.hierarchical": ("HierarchicalController",),
    "driftlab.estimators": ("ESTIMATORS", "Estimator", "build_estimator"),
    "driftlab.signals": ("Measurement", "ActuatorCommand", "AxleForces", "BodyForces", "ControlOutput"),
    "driftlab.sim": ("ClosedLoop", "GaussianSensor", "SimResult", "build_loop", "simulate", "compute_metrics"),
    "driftlab.results": ("save_run", "read_timeseries"),
    "driftlab.errors": ("DriftlabInputError", "ConfigError"),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = ["__version__", *_WHERE]


def __getattr__(name: str):
    if name in _WHERE:
        import importlib

        value = getattr(importlib.import_module(_WHERE[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'driftlab' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
