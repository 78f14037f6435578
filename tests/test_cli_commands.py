"""The CLI imports only the module of the sub-command asked for (issue 21 row 11: a run's start-up)."""

from __future__ import annotations

import argparse
import subprocess
import sys

from driftlab import cli


def _commands(parser) -> set[str]:
    return {name for a in parser._actions if isinstance(a, argparse._SubParsersAction) for name in a.choices}


def test_commands_names_each_sub_command_with_the_module_that_registers_it():
    assert _commands(cli.build_parser()) == set(cli.COMMANDS)
    for module in cli.MODULES:
        mine = {c for c, m in cli.COMMANDS.items() if m == module}
        assert _commands(cli.build_parser(next(iter(mine)))) == mine, module


def test_an_unknown_command_still_lists_every_command(capsys):
    assert cli.main(["rn"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice" in err and "export-fmu" in err and "sweep" in err


def test_a_run_does_not_import_the_sweep_or_fmu_code():
    probe = ("import sys, runpy; sys.argv = ['driftlab', 'paths']; from driftlab.cli import main; main(); "
             "print(sorted(m for m in sys.modules if m.startswith(('driftlab.sweep', 'driftlab.fmu', "
             "'driftlab.experiments.reproduce'))))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_the_console_command_is_main_then_frozen_out_of_the_last_collections():
    """`driftlab` and `python -m driftlab` run cli.console: main's exit code, with the collector's larger young
    generation, and the objects frozen so that the interpreter's exit does not walk them (the console script's entry
    point names it)."""
    import gc
    import tomllib
    from pathlib import Path

    from driftlab import cli

    root = Path(__file__).resolve().parents[1]
    assert tomllib.loads((root / "pyproject.toml").read_text())["project"]["scripts"]["driftlab"] == "driftlab.cli:console"
    assert "console()" in (root / "src" / "driftlab" / "__main__.py").read_text()
    before = gc.get_threshold()
    try:
        assert cli.console(["vehicles"]) == 0
        assert gc.get_freeze_count() > 0
        assert gc.get_threshold() == (cli.GC_YOUNG, *before[1:]) and cli.GC_YOUNG > before[0]
    finally:
        gc.unfreeze()
        gc.set_threshold(*before)
