"""FMI 2.0 co-simulation FMUs of the controller and of the plant (extra ``[fmu]``: pythonfmu; not in the paper).

:func:`export_fmu` writes ``DriftlabController.fmu`` or ``DriftlabPlant.fmu``: a pythonfmu
wrapper (its prebuilt binaries, no compiler needed) around :mod:`driftlab.fmu.slaves`, with
the resolved config embedded as a resource and exposed as FMI parameters, and every file the config names (a
policy's .npz, a .tir, a waypoint CSV) copied into its resources. The FMU runs driftlab in the host's Python: the
host needs Python with driftlab installed (docs/fmu.md).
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
        _build_from_installed(pythonfmu)
    if not pythonfmu.FmuBuilder.has_binary():
        raise DriftlabInputError(f"pythonfmu {pythonfmu.__version__} ships no FMU binary for this platform")
    return pythonfmu


def _build_from_installed(pythonfmu) -> None:
    """When the imported pythonfmu is the copy an FMU carries (no binaries), build from the installed one's files.

    An FMU run in this process (fmpy) puts its ``resources`` folder first on ``sys.path``; its module imports
    driftlab.fmu.slaves and with it that folder's pythonfmu (.py files only; fmpy deletes the folder after the
    run), which then stays the process's ``pythonfmu``: ``has_binary`` looks for binaries beside it and finds none
    (trial 3 item 11). The builder finds the binaries and the .py files it packs through ``builder.HERE``; pointed
    at the installed package of the same version, the FMU is built from the same files, while the classes (the
    slaves' ``Fmi2Slave``) stay the ones already imported, so the builder still recognizes them."""
    import importlib.metadata as md

    from pythonfmu import builder

    try:
        dist = md.distribution("pythonfmu")
    except md.PackageNotFoundError:
        return
    home = Path(dist.locate_file("pythonfmu"))
    if dist.version == pythonfmu.__version__ and (home / "resources" / "binaries").is_dir():
        builder.HERE = home


def plant_kind_default(tables: dict, overrides=()) -> str | None:
    """The plant kind ``export-fmu plant`` builds for config ``tables`` (:func:`driftlab.config.read_tables`'s) and
    ``--set`` ``overrides`` that name no plant kind: the first plant kind that simulates each wheel (the double-track
    plant). None where the ``[plant]`` or a ``plant.kind=`` override names one: that kind is kept (the nominal
    plant's FMU included; its [tire] is exposed too), and so is the table's every key (``dt``, ...)."""
    from driftlab.config import parse_override
    from driftlab.plants import PLANTS

    plant = tables.get("plant")
    if isinstance(plant, dict) and "kind" in plant or any(parse_override(o)[0] == ["plant", "kind"] for o in overrides):
        return None
    return PLANTS.with_capability("wheels")[0]


def _check_builds(which: str, cfg) -> None:
    """Build the FMU's part once from ``cfg`` as its slave will: a config that cannot run (a policy controller
    without its file) is refused here with its one line, not by the host at initialization."""
    if which == "controller":
        from driftlab.control import build_controller
        from driftlab.paths import build_path

        build_controller(cfg, build_path(cfg.path, cfg.controller.vehicle))
    else:
        from driftlab.plants import build_plant

        build_plant(cfg)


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
    _check_builds(which, cfg)
    pythonfmu = _require_pythonfmu()
    from driftlab.results import atomic_file
    from driftlab.config import config_to_dict
    from driftlab.fmu import slaves
    from driftlab.fmu.slaves import CONFIG_RESOURCE, carried_files, unflatten_into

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
        carried = carried_files(data, getattr(slaves, _BASE_CLASS[which]).reads(cfg))
        for key, (given, resource) in carried.items():  # the policy, a .tir, a CSV: found in the FMU's resources
            shutil.copyfile(given, tmp / resource)
            data = unflatten_into(data, {key: resource})
            files.append(tmp / resource)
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


FINALIZER = "finalizePythonInterpreter"
"""The exported function of pythonfmu's binary that its ELF destructor calls (see :func:`patch_exit_crash`)."""
_PROLOGUES = (b"\xf3\x0f\x1e\xfa", b"\x55", b"\x41", b"\x48")  # endbr64, push rbp / r12..r15, sub rsp


def _elf_symbol_offset(blob: bytes, name: str) -> int | None:
    """File offset of the code of the exported (``.dynsym``) function ``name`` of an x86-64 ELF shared object."""
    import struct

    if blob[:6] != b"\x7fELF\x02\x01":  # 64-bit little-endian only
        return None
    phoff, shoff = struct.unpack_from("<QQ", blob, 0x20)
    phentsize, phnum, shentsize, shnum = struct.unpack_from("<HHHH", blob, 0x36)
    sections = [struct.unpack_from("<IIQQQQIIQQ", blob, shoff + i * shentsize) for i in range(shnum)]
    dynsym = next((sec for sec in sections if sec[1] == 11), None)  # SHT_DYNSYM
    if dynsym is None:
        return None
    names = sections[dynsym[6]][4]
    for off in range(dynsym[4], dynsym[4] + dynsym[5], dynsym[9]):
        st_name, _, _, _, value, _ = struct.unpack_from("<IBBHQQ", blob, off)
        if value and blob[names + st_name:blob.index(b"\0", names + st_name)] == name.encode():
            for i in range(phnum):  # the PT_LOAD segment holding it maps its address to the file
                kind, _, offset, vaddr, _, filesz = struct.unpack_from("<IIQQQQ", blob, phoff + i * phentsize)
                if kind == 1 and vaddr <= value < vaddr + filesz:
                    return value - vaddr + offset
    return None


def patch_exit_crash(blob: bytes) -> bytes:
    """pythonfmu's Linux binary with its exit-time heap corruption removed (not in the paper; issue 21 row 1).

    The binary keeps its interpreter state in a global ``std::shared_ptr<PyState> pyState`` and
    also resets it from an ELF destructor, ``finalizePythonInterpreter()`` (``pyState = nullptr``).
    At process exit the C++ runtime destroys the global first (an ``atexit`` handler, freeing the
    128-byte block of the PyState and its reference counts), then ``_dl_fini`` runs the destructor,
    which releases the dead shared_ptr again: a ``lock xadd -1`` into the freed block (valgrind:
    "Invalid read ... 8 bytes inside a block of size 128 free'd" in finalizePythonInterpreter).
    When glibc holds that block in a bin, the word decremented is its ``bk`` pointer, and the next
    free consolidating the heap (libgfortran's at exit) aborts: "corrupted double-linked list",
    exit 134, in a fresh interpreter as often as not, depending on the heap's history. Returning at
    once from that function leaves the work to the global's own destructor, which resets the same
    pointer (and ends an interpreter the FMU started, in a C host); nothing else calls it.
    """
    at = _elf_symbol_offset(blob, FINALIZER)
    if at is None or blob[at] == 0xC3:  # not this binary, or patched already
        return blob
    if not blob[at:at + 4].startswith(_PROLOGUES):
        raise DriftlabInputError(f"pythonfmu's binary: {FINALIZER} does not start as expected; cannot patch it")
    return blob[:at] + b"\xc3" + blob[at + 1:]  # ret


def _add_units(root: ET.Element) -> None:
    """A unit on every Real variable, the one its description opens with (``[m/s] ...``), and their definitions."""
    import re

    from driftlab.fmu.units import fmi_name, unit_definitions

    names = []
    for sv in root.find("ModelVariables"):
        real = sv.find("Real")
        if real is not None:
            found = re.match(r"\[([^\]]*)\]", sv.get("description") or "")
            if found is None:
                raise RuntimeError(f"FMU variable {sv.get('name')} has no [unit] in its description")
            real.set("unit", fmi_name(found.group(1)))
            names.append(real.get("unit"))
    after = next(i for i, child in enumerate(root) if child.tag in ("CoSimulation", "ModelExchange")) + 1
    root.insert(after, unit_definitions(names))


def _finish_model_description(fmu: Path, which: str, resources: Path) -> None:
    """What pythonfmu leaves out of modelDescription.xml: InitialUnknowns, and Real start values to full precision;
    and its Linux binary's exit crash (:func:`patch_exit_crash`).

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
    _add_units(root)
    structure = root.find("ModelStructure")
    if unknowns and structure.find("InitialUnknowns") is None:
        node = ET.SubElement(structure, "InitialUnknowns")
        for i in unknowns:
            ET.SubElement(node, "Unknown", index=str(i))
    ET.indent(root)
    members[xml_info] = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    for info in members:
        if info.filename.startswith("binaries/linux64/") and info.filename.endswith(".so"):
            members[info] = patch_exit_crash(members[info])
    tmp = fmu.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for info, blob in members.items():
            z.writestr(info.filename, blob)
    tmp.replace(fmu)


__all__ = ["export_fmu", "FMU_KINDS", "plant_kind_default"]
