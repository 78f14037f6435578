"""Command line: ``driftlab run | config | paths | sweep | reproduce | validate-model | fit-tire | animate | bench | export-fmu | equilibrium | compare-configurations``.

All argparse code lives in this package, one module per group of sub-commands, each
with ``register(subparsers)``. Exit codes: 0 done; 1 failed (a sweep whose every run ended in error); 2 bad input (one line on stderr
naming the problem); 3 the run was stopped because the vehicle could not be held
(see metrics.json), or a sweep lost a run (its worker died); 130 interrupted (SIGINT), 143
terminated (SIGTERM).
"""

from __future__ import annotations

import os
import sys

# The controller's matrices are at most a few hundred rows: a multi-threaded BLAS only adds
# overhead there (measured: 1.4 ms vs 2-20 ms per step at Np 60, Nc 32), and sweeps run
# in parallel across processes instead. Set before numpy is imported; the user's value wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

# argparse and the rest load inside main(), after its signal handlers are in place: a Ctrl-C before them is
# Python's own traceback, so the module that defines them imports as little as it can

MODULES = ("run", "sweep", "reproduce", "validation", "animate", "bench", "export_fmu", "equilibrium", "compare",
           "vehicles", "identify", "excite", "export_log")
"""driftlab.cli.<module>: each registers its sub-commands."""


COMMANDS = {"run": "run", "config": "run", "paths": "run", "sweep": "sweep", "reproduce": "reproduce",
            "validate-model": "validation", "fit-tire": "validation", "animate": "animate", "bench": "bench",
            "export-fmu": "export_fmu", "equilibrium": "equilibrium", "compare-configurations": "compare",
            "vehicles": "vehicles", "identify": "identify", "excite": "excite", "export-log": "export_log"}
"""Each sub-command and the module of MODULES that registers it (a test checks it against the registrations)."""


def build_parser(command: str | None = None) -> "driftlab.cli.common.Parser":  # noqa: F821 (imported inside)
    """The parser of every sub-command; ``command``: a known sub-command, for which only its module is imported
    (each module imports what its commands need: a run does not import the sweep, FMU or report code)."""
    import importlib

    from driftlab import __version__
    from driftlab.cli.common import Parser

    parser = Parser(prog="driftlab", description="Autonomous drift control: the 4WD-4WS controller of Xiao et al., and beyond it (any car, learned beliefs)")
    parser.add_argument("--version", action="version", version=f"driftlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in (COMMANDS[command],) if command in COMMANDS else MODULES:
        importlib.import_module(f"driftlab.cli.{name}").register(sub)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that it unwinds as SIGINT does: temporary folders
    removed, pool workers ended, nothing half-written left in place."""


def _importing(frame) -> bool:
    """Whether the main thread is inside an import (a frame of importlib's bootstrap on its stack)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


DEFER_S, DEFER_MAX_S = 0.01, 2.0
"""A signal inside an import is sent again every DEFER_S seconds, for at most DEFER_MAX_S (an import that hangs
is interrupted after all)."""
_resends: list = []
"""The pending resends (threading.Timer), cancelled when main() returns."""
_deferred_since: dict[int, float] = {}


def _send_again(signum: int) -> None:
    import threading

    timer = threading.Timer(DEFER_S, os.kill, (os.getpid(), signum))
    timer.daemon = True
    _resends.append(timer)
    timer.start()


def _on_signal(signum, frame):
    """SIGINT and SIGTERM: KeyboardInterrupt and :class:`Terminated`, but not inside an import.

    Raised inside a C extension's import (numpy's at start-up, matplotlib's when a run's figures
    are drawn), the interrupt can surface as an ImportError with a traceback and exit 1 ("PyCapsule_Import
    could not import module datetime"). Inside an import the signal is sent again 10 ms later
    instead, until the import is done (for at most 2 s), and then ends the run with its one line.
    """
    import signal
    import time

    now = time.monotonic()
    if _importing(frame) and now - _deferred_since.setdefault(signum, now) < DEFER_MAX_S:
        _send_again(signum)
        return
    _deferred_since.pop(signum, None)
    raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt


def _resend_swallowed_interrupt(previous_hook):
    """An unraisable-exception hook: a KeyboardInterrupt that a C callback swallowed (numba's object
    cache notifies llvmlite through one while kernels load) is sent again 10 ms later, when the
    main thread is back in Python, so Ctrl-C still ends the run cleanly instead of being lost."""
    import signal

    def hook(args):
        if args.exc_type is not None and issubclass(args.exc_type, KeyboardInterrupt):
            _send_again(signal.SIGTERM if issubclass(args.exc_type, Terminated) else signal.SIGINT)
            return
        previous_hook(args)

    return hook


GC_YOUNG = 100_000
"""Allocations between two collections of the youngest generation in a driftlab command (Python's default: 700).

The imports of numba and matplotlib make hundreds of thousands of objects that live as long as the process; at the
default the collector ran about 240 times in a run's parent and 200 times in its figure worker, walking them again
(0.1 s of CPU in the parent, 0.3 s over the run's three processes, measured by gc.callbacks and by whole runs,
issue 21 row 11). Cycles are still collected, only in larger batches."""


def console(argv: list[str] | None = None) -> int:
    """The ``driftlab`` command and ``python -m driftlab``: :func:`main` with a larger young generation of the
    garbage collector (:data:`GC_YOUNG`), then an exit without the interpreter's last garbage collections.

    Those walk every object numba and matplotlib made: 0.2-0.4 s of a run's wall time, measured (issue 21 row 11).
    The process ends right after, so its objects are frozen out of them (``gc.freeze``); the rest of an ordinary
    exit still happens (atexit handlers, streams flushed, modules torn down). Not for a caller that goes on:
    that calls :func:`main`."""
    import gc

    from driftlab.startup import console_start

    console_start()  # numba's set-up without scipy.linalg and cffi: this process only (driftlab.startup)
    gc.set_threshold(GC_YOUNG, *gc.get_threshold()[1:])
    code = main(argv)
    gc.freeze()
    return code


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    # a signal the caller ignores (SIG_IGN: `trap '' INT`, a background job of a script) stays ignored
    previous = {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)
                if signal.getsignal(sig) is not signal.SIG_IGN}
    previous_hook = sys.unraisablehook
    sys.unraisablehook = _resend_swallowed_interrupt(previous_hook)
    try:
        return _main(argv)
    finally:
        for timer in _resends:
            timer.cancel()
        _resends.clear()
        _deferred_since.clear()
        for sig, handler in previous.items():
            if handler is not None:  # None: a handler installed from C, which cannot be put back from Python
                signal.signal(sig, handler)
        sys.unraisablehook = previous_hook


def _unit_warnings_as_lines() -> None:
    """Show a :class:`~driftlab.errors.DriftlabUnitWarning` as one ``driftlab: warning:`` line (others as Python does)."""
    import warnings

    from driftlab.errors import DriftlabUnitWarning
    from driftlab.results import warn

    shown = warnings.showwarning
    if getattr(shown, "driftlab", False):
        return

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, DriftlabUnitWarning):
            warn(str(message))
        else:
            shown(message, category, filename, lineno, file, line)

    show.driftlab = True
    warnings.showwarning = show


def _main(argv: list[str] | None) -> int:
    from driftlab.cli.common import EXIT_BAD_INPUT
    from driftlab.errors import DriftlabInputError

    early = None
    _unit_warnings_as_lines()
    try:
        args_list = sys.argv[1:] if argv is None else list(argv)
        early = _early_figure_workers(args_list)
        parser = build_parser(args_list[0] if args_list else None)
        args = parser.parse_args(args_list)
        if early is not None:
            args.figure_workers = early
        return args.func(args)
    except DriftlabInputError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        print(msg if msg.startswith("driftlab") else f"driftlab: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        how = "terminated" if isinstance(exc, Terminated) else "interrupted"
        # a command may say more in the exception (a sweep: the runs kept for --resume)
        print(f"driftlab: {how}; {str(exc).splitlines()[0] if str(exc) else 'no partial result was left in place'}",
              file=sys.stderr)
        return 143 if isinstance(exc, Terminated) else 130
    except BrokenPipeError:  # the reader went away (driftlab config | head): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    finally:
        if early is not None:
            early.close()


def _early_figure_workers(args_list: list[str]):
    """``driftlab run`` with its figures: the figure worker (:mod:`driftlab.figure_workers`) forked before this
    process imports numba and the rest, so that matplotlib's import and the figures' empty axes in the worker
    overlap those imports as well as the run (issue 21 row 11); None for any other command."""
    if not args_list or args_list[0] != "run" or any(a in ("-h", "--help") or a.startswith("--no-p")
                                                    for a in args_list):
        return None
    from driftlab.figure_workers import FigureWorkers

    return FigureWorkers()


if __name__ == "__main__":
    sys.exit(main())
