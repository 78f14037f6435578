"""Are the tracked results still what the code gives? Re-run the cheap deterministic scripts and compare.

    python benchmarks/results_fresh.py [--only rwd_sideslip vehicles ...]   # exit 1 naming each stale result

``readme_tables --check`` compares every generated block with its JSON; nothing compared the JSON with the code
that wrote it. A changed metric (the off_path rule M.1 of docs/metrics.md) or estimator (the Newey-West sd) left
results measured under the old code in git, and every check stayed green. This re-runs each script of ``FRESH``
(each under a minute on two cores, each deterministic: fixed seeds, no timing in what it decides) with ``--out``
in a temporary folder and compares the two JSONs: every key but ``VOLATILE`` (timings, the machine, the command
line), floats to ``RTOL`` (a stale result differs by far more: a stop time, a count, a status). ``make check`` runs
it (tests/test_results_fresh.py, marked slow). The long sweeps (robustness, racing proxies, policy training) are
not re-run here: ``regenerate_rows.py`` re-runs those on request.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from regenerate_rows import RESULTS, summary_command  # noqa: E402  (a robustness summary's own command)
ROBUSTNESS_PAPER_FIGURE8 = "robustness_paper_figure8_none"

FRESH = {
    "rwd_sideslip": ["rwd_runs.py"],
    "vehicles": ["vehicles_runs.py"],
    "drivetrains": ["drivetrains.py"],
    "excite_draws": ["excite_draws.py"],
    ROBUSTNESS_PAPER_FIGURE8: None,
}
"""Result name (benchmarks/results/NAME.json) -> its script and arguments (``--out`` added); None: the command
its own ``definition.command`` names (a robustness summary)."""
VOLATILE = frozenset({"date_utc", "wall_s", "wall_s_per_run", "seconds", "machine", "commit", "command", "fit_s",
                      "bias_s", "timing", "loadavg_before", "loadavg_after"})
"""Keys whose values are the run's circumstances, not its result (wall times, the host, the command line)."""
RTOL = 1e-3
ATOL = 1e-9


def differences(tracked, fresh, where: str = "") -> list[str]:
    """Where two JSON values differ (keys of VOLATILE skipped at any depth; floats to RTOL, ATOL); [] if they agree."""
    if isinstance(tracked, dict) and isinstance(fresh, dict):
        out = [f"{where}{k}: only in one" for k in sorted(set(tracked) ^ set(fresh)) if k not in VOLATILE]
        for k in sorted(set(tracked) & set(fresh)):
            if k not in VOLATILE:
                out += differences(tracked[k], fresh[k], f"{where}{k}.")
        return out
    if isinstance(tracked, list) and isinstance(fresh, list):
        if len(tracked) != len(fresh):
            return [f"{where}: {len(tracked)} entries, now {len(fresh)}"]
        return [d for i, (a, b) in enumerate(zip(tracked, fresh)) for d in differences(a, b, f"{where}{i}.")]
    numbers = (int, float)
    if isinstance(tracked, numbers) and isinstance(fresh, numbers) and not isinstance(tracked, bool):
        same = math.isclose(tracked, fresh, rel_tol=RTOL, abs_tol=ATOL) or (math.isnan(tracked) and math.isnan(fresh))
        return [] if same else [f"{where}: {tracked!r}, now {fresh!r}"]
    return [] if tracked == fresh else [f"{where}: {tracked!r}, now {fresh!r}"]


def command(name: str, out: Path) -> list[str]:
    """The command that rewrites result ``name`` into ``out`` (run from the repository's root)."""
    args = FRESH[name]
    if args is None:
        return summary_command(RESULTS / f"{name}.json", out)
    return [sys.executable, str(HERE / args[0]), *args[1:], "--out", str(out)]


def stale(name: str) -> list[str]:
    """Re-run result ``name`` in a temporary folder; its differences from the tracked JSON."""
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / f"{name}.json"
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, (str(HERE.parent / "src"),
                                                                          os.environ.get("PYTHONPATH"))))}
        run = subprocess.run(command(name, out), cwd=HERE.parent, env=env, capture_output=True, text=True)
        if run.returncode != 0:
            return [f"the script failed ({run.returncode}): {run.stderr.strip().splitlines()[-1:]}"]
        return differences(json.loads((RESULTS / f"{name}.json").read_text(encoding="utf-8")),
                           json.loads(out.read_text(encoding="utf-8")))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="+", choices=sorted(FRESH), default=sorted(FRESH))
    bad = 0
    for name in ap.parse_args(argv).only:
        diffs = stale(name)
        bad += bool(diffs)
        print(f"{name}: " + ("current" if not diffs else f"STALE ({len(diffs)} values), re-run "
                             f"{shlex.join(command(name, RESULTS / f'{name}.json')[1:])}: " + "; ".join(diffs[:5])))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
