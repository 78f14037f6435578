"""Command line: ``driftlab run | config | paths | sweep | reproduce | validate-model | fit-tire | animate | bench | export-fmu | equilibrium | compare-configurations``.

All argparse code lives in this package, one module per group of sub-commands, each
with ``register(subparsers)``. Exit codes: 0 done; 2 bad input (one line on stderr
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

from driftlab.cli.common import EXIT_BAD_INPUT, Parser  # noqa: E402
from driftlab.errors import DriftlabInputError  # noqa: E402

MODULES = ("run", "sweep", "reproduce", "validation", "animate", "bench", "export_fmu", "equilibrium", "compare")
"""driftlab.cli.<module>: each registers its sub-commands."""


def build_parser() -> Parser:
    import importlib

    from driftlab import __version__

    parser = Parser(prog="driftlab", description="Autonomous drift control of 4WD-4WS vehicles (Xiao et al.)")
    parser.add_argument("--version", action="version", version=f"driftlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in MODULES:
        importlib.import_module(f"driftlab.cli.{name}").register(sub)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that it unwinds as SIGINT does: temporary folders
    removed, pool workers ended, nothing half-written left in place."""


def _on_sigterm(signum, frame):
    raise Terminated


class _StartUp:
    """SIGINT held back while the parser and the libraries load (main thread only), then let through.

    A KeyboardInterrupt raised inside a C extension's import can surface as an ImportError with a
    traceback (numpy's "PyCapsule_Import could not import module datetime"). Blocked, the signal
    waits; unblocked once the imports are done, it arrives between two Python statements and is
    reported in one line like any other interrupt.
    """

    def __enter__(self):
        import signal
        import threading

        self.blocked = threading.current_thread() is threading.main_thread() and hasattr(signal, "pthread_sigmask")
        if self.blocked:
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        return self

    def __exit__(self, *exc):
        import signal

        if self.blocked:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # a pending SIGINT is delivered here
        return False


def _resend_swallowed_interrupt(previous_hook):
    """An unraisable-exception hook: a KeyboardInterrupt that a C callback swallowed (numba's object
    cache notifies llvmlite through one while kernels load) is sent again 10 ms later, when the
    main thread is back in Python, so Ctrl-C still ends the run cleanly instead of being lost."""
    import signal
    import threading

    def hook(args):
        if args.exc_type is not None and issubclass(args.exc_type, KeyboardInterrupt):
            threading.Timer(0.01, os.kill, (os.getpid(), signal.SIGINT)).start()
            return
        previous_hook(args)

    return hook


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    previous_hook = sys.unraisablehook
    sys.unraisablehook = _resend_swallowed_interrupt(previous_hook)
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = previous_hook


def _main(argv: list[str] | None) -> int:
    try:
        with _StartUp():
            parser = build_parser()
            args = parser.parse_args(argv)
        return args.func(args)
    except DriftlabInputError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        print(msg if msg.startswith("driftlab") else f"driftlab: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        how = "terminated" if isinstance(exc, Terminated) else "interrupted"
        print(f"driftlab: {how}; no partial result was left in place", file=sys.stderr)
        return 143 if isinstance(exc, Terminated) else 130
    except BrokenPipeError:  # the reader went away (driftlab config | head): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
