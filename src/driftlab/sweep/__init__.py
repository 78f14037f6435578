"""Sweeps: many closed-loop runs over a parameter grid or Monte Carlo draws.

Two ways of choosing the runs:

* grid: ``--vary section.key=start:stop:count`` (repeatable) gives the Cartesian
  product of the axes, each ``numpy.linspace(start, stop, count)`` (integer keys
  rounded);
* Monte Carlo: ``--samples N --seed S [--spread section.key=low:high ...]`` gives N
  draws. Draw i takes the i-th child of ``numpy.random.SeedSequence(S).spawn(N)``,
  samples every spread key uniformly in [low, high] from it, in the order given,
  and sets ``measurement.seed`` from it, so the noise of every run is reproducible.
  Without ``--spread``: vehicle.mu in [0.6, 1.0], vehicle.m and vehicle.Iz within
  +-15 % of the config's value.

Keys name their side: ``vehicle.*`` and ``tire.*`` are the truth (the road and the
plant), ``controller.vehicle.*`` and ``controller.tire.*`` the controller's belief.
Overrides are applied over the fully resolved base config, so varying the truth
leaves the belief at its nominal value (a robustness study); ``matched`` mirrors
each truth override into the belief (a parameter study).

The runs go to a process pool (default) or to Dask distributed (``--dask local``
or ``--dask tcp://host:port``), through :func:`driftlab.parallel.map_tasks`. Each
task is plain data; the worker (:func:`run_one`) builds the Config itself and never raises: a run that throws
is a row with ``status = "error"`` and the message in ``error``. Rows are sorted
by run index and hold only deterministic values, so the same sweep gives the same
rows whichever executor ran it; wall-clock figures (controller step time, run
time) go to the ``timing`` block of sweep.json instead.

A run whose worker process died (killed, out of memory) is a row with status ``lost``;
the other runs go on in a fresh pool.

Output, written atomically into ``--out``: ``sweep.csv`` (one row per run),
``sweep.json`` (the definition, a summary and the same rows) and ``sweep.png``.

While the runs go on, each finished row is appended to a journal beside ``--out``
(:class:`Journal`, ``.OUT.sweep-journal.jsonl``), so that an interrupted sweep resumes
(``--resume``) with the runs it has not finished; it is removed once the sweep is written. A lock
beside it (:func:`out_lock`, ``.OUT.sweep-lock``) refuses a second sweep into the same ``--out`` while the
first runs; the OS drops it however the first ends (SIGKILL included).

From Python: build a :class:`Sweep` (:meth:`Sweep.grid` or :meth:`Sweep.draws` over a resolved Config) and
give it to :func:`run_sweep`, which does what ``driftlab sweep`` does (the CLI only parses its arguments
into these two calls). The parts: :mod:`.spec` (the definition), :mod:`.run` (worker, pool, the whole
sweep), :mod:`.journal`, :mod:`.lock`, :mod:`.output`.
"""

from driftlab.sweep.journal import JOURNAL_FORMAT, JOURNAL_NAME, JOURNAL_VERSION, Journal, journal_path
from driftlab.sweep.lock import lock_path, out_lock
from driftlab.sweep.output import (E_D_METRICS, SWEEP_FILES, check_sweep_out, columns_of, plot_sweep, rows_to_csv,
                                   summarize, write_sweep)
from driftlab.sweep.run import (BYTES_PER_RUN, CONFIRM_SECONDS, ESTIMATE_FROM, JOBS_PER_CPU, STOP_STATE_KEYS,
                                TIMING_KEYS, SweepResult, check_jobs, error_row, estimate, free_memory_bytes, run_one,
                                run_sweep, sweep, workers_used)
from driftlab.sweep.spec import (DEFAULT_SPREADS, MAX_RUNS, Sweep, apply_overrides, default_spreads, grid_runs,
                                 monte_carlo_runs, parse_spread, parse_vary)

__all__ = ["BYTES_PER_RUN", "CONFIRM_SECONDS", "DEFAULT_SPREADS", "ESTIMATE_FROM", "E_D_METRICS", "JOBS_PER_CPU",
           "JOURNAL_FORMAT", "JOURNAL_NAME", "JOURNAL_VERSION", "Journal", "MAX_RUNS", "STOP_STATE_KEYS",
           "SWEEP_FILES", "Sweep", "SweepResult", "TIMING_KEYS", "apply_overrides", "check_jobs", "check_sweep_out",
           "columns_of", "default_spreads", "error_row", "estimate", "free_memory_bytes", "grid_runs", "journal_path",
           "lock_path", "monte_carlo_runs", "out_lock", "parse_spread", "parse_vary", "plot_sweep", "rows_to_csv",
           "run_one", "run_sweep", "summarize", "sweep", "workers_used", "write_sweep"]
