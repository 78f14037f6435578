"""FMI 2.0 co-simulation FMUs of the controller and of the plant (extra ``[fmu]``: pythonfmu; not in the paper).

:func:`export_fmu` writes ``DriftlabController.fmu`` or ``DriftlabPlant.fmu``: a pythonfmu
wrapper (its prebuilt binaries, no compiler needed) around :mod:`driftlab.fmu.slaves`, with
the resolved config embedded as a resource and exposed as FMI parameters. The FMU runs
driftlab in the host's Python: the host needs Python with driftlab installed (docs/fmu.md).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from driftlab.errors import DriftlabInputError, MissingExtraError

FMU_KINDS = {"controller": "DriftlabController", "plant": "DriftlabPlant"}
"""What ``export-fmu`` builds: ``{which: model identifier}`` (the FMU is ``<identifier>.fmu``)."""
_BASE_CLASS = {"controller": "ControllerSlave", "plant": "PlantSlave"}

_SCRIPT = """from driftlab.fmu.slaves import {base}, pin_namespace

pin_namespace(globals())  # before pythonfmu's loader looks for the class: see pin_namespace


class {model}({base}):
    pass
"""


def _require_pythonfmu():
    try:
        import pythonfmu
    except ModuleNotFoundError as exc:
        if exc.name != "pythonfmu":
            raise
        raise MissingExtraError("FMU export needs pythonfmu >= 0.7: pip install 'driftlab[fmu]'") from None
    if not pythonfmu.FmuBuilder.has_binary():
        raise DriftlabInputError(f"pythonfmu {pythonfmu.__version__} ships no FMU binary for this platform")
    return pythonfmu


def export_fmu(which: str, cfg, out_dir: str | Path, overwrite: bool = False) -> Path:
    """Build the FMU of ``which`` ("controller" or "plant") for config ``cfg`` into ``out_dir``; its path. An FMU
    already there is replaced only with ``overwrite``; the file appears whole or not at all.

    The controller FMU is ``cfg``'s controller (its belief, [mpc], [allocation], the path);
    the plant FMU is ``cfg``'s plant (the true [vehicle], the [plant] table). Both embed
    the whole resolved config (``config.toml`` of a run loads as it is).
    """
    if which not in FMU_KINDS:
        raise DriftlabInputError(f"unknown FMU {which!r}; known: {', '.join(FMU_KINDS)}")
    from driftlab.estimators import ESTIMATORS

    if which == "controller" and not ESTIMATORS[cfg.estimator.kind].has("pass-through"):
        raise DriftlabInputError(f"the controller FMU takes the measurement as it is: [estimator] kind must be none, "
                                 f"got {cfg.estimator.kind!r}")
    pythonfmu = _require_pythonfmu()
    from driftlab.results import atomic_file
    from driftlab.config import config_to_dict
    from driftlab.fmu.slaves import CONFIG_RESOURCE, TIR_RESOURCE

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise DriftlabInputError(f"--out {out}: a file is in the way; give a folder")
    model = FMU_KINDS[which]
    if (out / f"{model}.fmu").exists() and not overwrite:
        raise DriftlabInputError(f"--out {out} already holds {model}.fmu; pass --overwrite to replace it")
    out.mkdir(parents=True, exist_ok=True)
    data = config_to_dict(cfg)
    with tempfile.TemporaryDirectory(prefix="driftlab_fmu_") as tmp:
        tmp = Path(tmp)
        files = []
        tir = data.get("plant", {}).get("tir_file")
        if tir:  # ship the user's tire inside the FMU; the slave resolves the name in its resources
            shutil.copyfile(tir, tmp / TIR_RESOURCE)
            data["plant"]["tir_file"] = TIR_RESOURCE
            files.append(tmp / TIR_RESOURCE)
        import tomli_w

        (tmp / CONFIG_RESOURCE).write_text(
            "# the resolved config this FMU was exported with; its keys are the FMU's parameters\n"
            + tomli_w.dumps(data), encoding="utf-8")
        files.append(tmp / CONFIG_RESOURCE)
        script = tmp / f"{model}.py"
        script.write_text(_SCRIPT.format(which=which, model=model, base=_BASE_CLASS[which]), encoding="utf-8")
        dest = out / f"{model}.fmu"
        with atomic_file(dest) as target:
            try:
                pythonfmu.FmuBuilder.build_FMU(script, dest=target, project_files=files,
                                               canHandleVariableCommunicationStepSize=(which == "plant"))
            finally:
                # the builder leaves the script's folder on sys.path and its module imported
                while str(tmp) in sys.path:
                    sys.path.remove(str(tmp))
                sys.modules.pop(model, None)
            _finish_model_description(target, which, tmp)
    return dest


def _finish_model_description(fmu: Path, which: str, resources: Path) -> None:
    """What pythonfmu leaves out of modelDescription.xml: InitialUnknowns, and Real start values to full precision.

    FMI 2.0 requires every output with initial="calculated" under ModelStructure/InitialUnknowns
    (fmpy's validation checks it); pythonfmu writes Real starts with 16 digits, which does not
    round-trip every double, so a master that sets all start values would perturb the run.
    """
    from driftlab.fmu import slaves

    slave = getattr(slaves, _BASE_CLASS[which])(instance_name="export", resources=str(resources))
    by_name = {v.name: v for v in slave.vars.values()}
    with zipfile.ZipFile(fmu) as z:
        members = {info: z.read(info.filename) for info in z.infolist()}
    xml_info = next(info for info in members if info.filename == "modelDescription.xml")
    root = ET.fromstring(members[xml_info])
    unknowns = []
    for index, sv in enumerate(root.find("ModelVariables"), start=1):
        real = sv.find("Real")
        if real is not None and real.get("start") is not None:
            var = by_name[sv.get("name")]
            real.set("start", repr(float(slave.get_real([var.value_reference])[0])))
        if sv.get("causality") == "output" and sv.get("initial", "calculated") in ("calculated", "approx"):
            unknowns.append(index)
    structure = root.find("ModelStructure")
    if unknowns and structure.find("InitialUnknowns") is None:
        node = ET.SubElement(structure, "InitialUnknowns")
        for i in unknowns:
            ET.SubElement(node, "Unknown", index=str(i))
    ET.indent(root)
    members[xml_info] = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    tmp = fmu.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for info, blob in members.items():
            z.writestr(info.filename, blob)
    tmp.replace(fmu)


__all__ = ["export_fmu", "FMU_KINDS"]
