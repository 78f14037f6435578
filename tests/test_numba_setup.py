"""What a run leaves out of numba's one-time set-up (issue 21 row 11): scipy.linalg as a whole (numba needs only its
BLAS extension) and cffi (no kernel calls a cffi function). Each check in a fresh interpreter, since both concern
what a process imports first."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import driftlab

SRC = str(Path(driftlab.__file__).resolve().parents[1])


def _python(code: str) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=300,
                          env=env)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_numba_gets_its_blas_without_importing_scipy_linalg():
    out = _python("""
        import sys
        import numpy as np
        from driftlab import startup
        startup.console_start()  # what driftlab.cli.console does first
        import driftlab.kernels
        import numba
        assert "scipy.linalg" not in sys.modules and "scipy.linalg.cython_blas" in sys.modules

        @numba.njit
        def product(a, b):
            return np.dot(a, b)  # numba's BLAS: function pointers taken from scipy.linalg.cython_blas

        rng = np.random.default_rng(3)
        a, b = rng.normal(size=(7, 5)), rng.normal(size=(5, 4))
        assert np.allclose(product(a, b), a @ b, rtol=1e-13, atol=1e-13)
        assert "scipy.linalg" not in sys.modules  # numba's set-up did not import it either
        import scipy.linalg  # later, as usual
        from scipy.linalg import cython_blas
        assert cython_blas is sys.modules["scipy.linalg.cython_blas"] and "dgemm" in cython_blas.__pyx_capi__
        m = np.array([[4.0, 1.0], [1.0, 3.0]])
        assert np.allclose(m @ scipy.linalg.solve(m, [1.0, 2.0]), [1.0, 2.0])
        print("ok")
    """)
    assert out.strip() == "ok"


def test_nothing_is_loaded_where_scipy_linalg_is_there_already():
    out = _python("""
        import sys
        import scipy.linalg
        real = sys.modules["scipy.linalg.cython_blas"]
        from driftlab import startup
        assert startup.blas_without_scipy_linalg() is False
        assert sys.modules["scipy.linalg.cython_blas"] is real is scipy.linalg.cython_blas
        print("ok")
    """)
    assert out.strip() == "ok"


def test_numba_set_up_without_cffi_and_cffi_importable_after():
    out = _python("""
        import sys
        from driftlab import startup
        from driftlab.startup import without_cffi
        from driftlab.models.tracking import wrap_angle
        startup.CONSOLE = True  # as driftlab.cli.console sets it
        with without_cffi():
            assert abs(wrap_angle(7.0) - (7.0 - 2 * 3.141592653589793)) < 1e-12  # the first kernel call: numba's set-up
        from numba.core.typing import cffi_utils
        assert not cffi_utils.SUPPORTED and "pycparser" not in sys.modules
        import cffi  # for any other code, as before
        assert sys.modules["cffi"] is cffi and cffi.FFI
        print("ok")
    """)
    assert out.strip() == "ok"


def test_without_cffi_changes_nothing_where_numba_has_cffi_already():
    out = _python("""
        import cffi
        from driftlab import startup
        from driftlab.startup import without_cffi
        startup.CONSOLE = True
        from driftlab.models.tracking import wrap_angle
        with without_cffi():
            wrap_angle(1.0)
        from numba.core.typing import cffi_utils
        assert cffi_utils.SUPPORTED
        print("ok")
    """)
    assert out.strip() == "ok"


def test_a_program_importing_driftlab_keeps_scipy_linalg_and_cffi_as_they_are():
    """Outside the console nothing is changed: scipy.linalg.cython_blas is the package's attribute, and numba
    keeps its cffi support through a run's without_cffi block."""
    out = _python("""
        from driftlab import simulate  # imports the kernels
        from driftlab.startup import without_cffi
        from driftlab.models.tracking import wrap_angle
        with without_cffi():
            wrap_angle(1.0)
        import scipy.linalg.cython_blas
        assert "dgemm" in scipy.linalg.cython_blas.__pyx_capi__
        from numba.core.typing import cffi_utils
        assert cffi_utils.SUPPORTED
        print("ok")
    """)
    assert out.strip() == "ok"


def test_a_run_of_either_plant_never_imports_scipy_linalg():
    # scipy.linalg costs every start-up 0.14-0.22 s of CPU (docs/benchmarks.md); the kinds that need it (the DARE
    # of mpc.terminal_cost, rwd-drift's design) import it where they use it
    out = _python("""
        import sys, tempfile
        from driftlab import startup
        startup.console_start()
        from driftlab.cli import main
        with tempfile.TemporaryDirectory() as tmp:
            for plant in ("nominal", "double-track"):
                assert main(["run", "circle30", "--plant", plant, "--no-plots", "--set", "scenario.duration=1",
                             "--out", f"{tmp}/{plant}"]) == 0
        assert "scipy.linalg" not in sys.modules, "a run imported scipy.linalg"
        print("ok")
    """)
    assert out.strip().endswith("ok")
