"""Mutation testing on demand (not in CI): plant one-line bugs in a copy of the tree, one at a time, run the tests.

    python benchmarks/mutation.py                      # every mutant, results to benchmarks/results/mutation.json
    python benchmarks/mutation.py --only alloc-tol,sim-window --out /tmp/m.json
    python benchmarks/mutation.py --list
    python benchmarks/mutation.py --only rear-load --all-failures --out /tmp/m.json   # every test that catches it

The project is copied once to a temporary directory (the working tree is never
written); each mutant replaces exactly one occurrence of a line fragment in one file
of the copy, ``python -m pytest -x -q`` runs there with ``PYTHONPATH`` at the copy's
``src``, and the file is restored before the next mutant. Byte-code is not written
(``PYTHONDONTWRITEBYTECODE``), so a restored file is never shadowed by a stale ``.pyc``.

Baseline first: the test files are run unmutated; files that fail to collect are left
out, and tests that fail unmutated are deselected (both recorded in the output), so a
mutant is judged only by tests that pass without it. A mutant is ``caught`` when the
run fails (or exceeds ``--timeout``), ``survived`` when it passes.

See docs/testing.md for the score measured and the survivors.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
IGNORE = shutil.ignore_patterns(".git", ".hypothesis", ".pytest_cache", "__pycache__", "*.pyc", "runs", "bench", ".venv")


from mutants import MUTANTS, Mutant  # noqa: E402  (the catalogue, beside this file)



def _commit() -> str | None:
    """The checked-out commit (short), '+' when the working tree differs from it; None outside git."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "src", "tests"], cwd=ROOT, capture_output=True,
                               text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+" if dirty else "")


def copy_tree(dst: Path) -> Path:
    tree = dst / "tree"
    shutil.copytree(ROOT, tree, ignore=IGNORE)
    return tree


REFERENCE = False
"""``--reference``: the tests run on the reference route (NUMBA_DISABLE_JIT=1, the kernels' very source uncompiled),
so a mutant of a kernel file costs no compile of every kernel; for test files without long closed loops."""


def env_for(tree: Path) -> dict:
    env = dict(os.environ)
    env.update(PYTHONPATH=str(tree / "src"), PYTHONDONTWRITEBYTECODE="1", OPENBLAS_NUM_THREADS="1",
               MPLBACKEND="Agg", NUMBA_CACHE_DIR=str(tree / "numba-cache"))  # private: a mutant's kernels stay here
    if REFERENCE:
        env["NUMBA_DISABLE_JIT"] = "1"
    return env


def pytest_cmd(args: list[str]) -> list[str]:
    return [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args]


def baseline(tree: Path, files: list[str], timeout: float) -> tuple[list[str], list[str], list[str]]:
    """(test files that collect, failing test ids to deselect, files left out) of the unmutated copy."""
    keep, deselect, left_out = [], [], []
    for f in files:
        xml = tree / "baseline.xml"
        r = subprocess.run(pytest_cmd([f, f"--junitxml={xml}"]), cwd=tree, env=env_for(tree),
                           capture_output=True, text=True, timeout=timeout)
        if r.returncode in (2, 3, 4) or not xml.exists():  # interrupted / internal / usage: did not collect
            left_out.append(f)
            continue
        keep.append(f)
        for case in ET.parse(xml).getroot().iter("testcase"):
            if case.find("failure") is not None or case.find("error") is not None:
                module = case.get("classname", "").split(".")
                deselect.append(f"{'/'.join(module)}.py::{case.get('name')}")
    return keep, deselect, left_out


def run_mutant(tree: Path, m: Mutant, files: list[str], deselect: list[str], timeout: float, stop_first: bool = True) -> dict:
    path = tree / "src" / "driftlab" / m.file
    original = path.read_text()
    count = original.count(m.old)
    if count != 1:
        return {"id": m.id, "batch": m.batch, "status": "invalid", "detail": f"fragment occurs {count} times in {m.file}"}
    path.write_text(original.replace(m.old, m.new))
    t0 = time.perf_counter()
    try:
        args = [*(["-x"] if stop_first else []), *files, *(x for d in deselect for x in ("--deselect", d))]
        r = subprocess.run(pytest_cmd(args), cwd=tree, env=env_for(tree), capture_output=True, text=True, timeout=timeout)
        status = "survived" if r.returncode == 0 else "caught"
        lines = [ln for ln in r.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
        detail = lines[0] if lines else r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
        failing = [ln.split(" - ")[0].split(" ", 1)[1] for ln in lines]
    except subprocess.TimeoutExpired:
        status, detail, failing = "caught", f"timeout after {timeout:.0f} s", []
    finally:
        path.write_text(original)
    out = {"id": m.id, "batch": m.batch, "file": m.file, "why": m.why, "status": status, "detail": detail[:300],
           "seconds": round(time.perf_counter() - t0, 1)}
    if not stop_first:
        out["failing_tests"] = failing
    return out


def summarize(results: list[dict]) -> dict:
    """Score, counts and survivors per batch of mutant results (``caught``/``survived``; others not judged)."""
    judged = [r for r in results if r["status"] in ("caught", "survived")]
    caught = sum(r["status"] == "caught" for r in judged)
    by_batch = {}
    for b in sorted({r["batch"] for r in judged}):
        rs = [r for r in judged if r["batch"] == b]
        by_batch[b] = {"caught": sum(r["status"] == "caught" for r in rs), "judged": len(rs),
                       "survived": [r["id"] for r in rs if r["status"] == "survived"]}
    return {"score": caught / len(judged) if judged else None, "caught": caught, "judged": len(judged),
            "by_batch": by_batch}


def merge(paths: list[str], out: str) -> int:
    """Several runs' JSON (each on its own test files, e.g. each module's mutants on that module's tests) as one:
    every mutant with the test files that judged it."""
    results, files, runs = [], set(), []
    for p in paths:
        d = json.loads(Path(p).read_text())
        for r in d["mutants"]:
            results.append({**r, "test_files": d["test_files"]})
        files.update(d["test_files"])
        runs.append({k: d.get(k) for k in ("date_utc", "commit", "reference_route", "test_files")})
    order = {m.id: i for i, m in enumerate(MUTANTS)}
    results.sort(key=lambda r: order.get(r["id"], len(order)))
    merged = {**summarize(results), "mutants": results, "test_files": sorted(files), "runs": runs,
              "python": sys.version.split()[0], "date_utc": max(r["date_utc"] for r in runs),
              "commit": runs[-1]["commit"], "reference_route": all(r.get("reference_route") for r in runs)}
    Path(out).write_text(json.dumps(merged, indent=1) + "\n")
    print(f"score {merged['caught']}/{merged['judged']} merged from {len(paths)} runs -> {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="comma-separated mutant ids (default: all)")
    ap.add_argument("--batch", default="", help="comma-separated batches (A, B, round3-issue, round3; default: all)")
    ap.add_argument("--tests", nargs="*", default=None, help="test files (default: every tests/test_*.py but test_mutants_apply.py)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "mutation.json"))
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per test run")
    ap.add_argument("--all-failures", action="store_true", help="run every test on each mutant (no -x) and record all that fail")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--reference", action="store_true", help="run the tests with NUMBA_DISABLE_JIT=1 (no compile per mutant)")
    ap.add_argument("--merge", nargs="+", metavar="JSON", help="merge these runs' results into --out and exit")
    ap.add_argument("--mutants", metavar="JSON", help="judge the mutants of this file instead of the curated list "
                    "(a list of {id, file, old, new, why}: a held-out set written apart from the tests)")
    a = ap.parse_args(argv)
    if a.merge:
        return merge(a.merge, a.out)
    global REFERENCE
    REFERENCE = a.reference
    if a.list:
        for m in MUTANTS:
            print(f"{m.batch} {m.id:18s} {m.file:26s} {m.why}")
        return 0
    pool = MUTANTS
    if a.mutants:
        pool = tuple(Mutant(d["id"], d["file"], d["old"], d["new"], d["why"], d.get("batch", Path(a.mutants).stem))
                     for d in json.loads(Path(a.mutants).read_text()))
    batches = set(filter(None, a.batch.split(",")))
    chosen = [m for m in pool if (not a.only or m.id in a.only.split(",")) and (not batches or m.batch in batches)]
    unknown = set(filter(None, a.only.split(","))) - {m.id for m in pool}
    if unknown:
        print(f"mutation.py: unknown mutant id(s): {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    # test_mutants_apply.py checks that each mutant's fragment is in the source: under a mutant it fails on that
    # mutant's own fragment whatever the bug, so it never judges one (unless named in --tests)
    files = a.tests or sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests").glob("test_*.py")
                              if p.name != "test_mutants_apply.py")
    with tempfile.TemporaryDirectory(prefix="driftlab-mutation-") as tmp:
        tree = copy_tree(Path(tmp))
        keep, deselect, left_out = baseline(tree, files, a.timeout)
        print(f"baseline: {len(keep)} test files, {len(deselect)} failing tests deselected, "
              f"{len(left_out)} files left out: {', '.join(left_out) or '-'}", flush=True)
        results = []
        for m in chosen:
            res = run_mutant(tree, m, keep, deselect, a.timeout, stop_first=not a.all_failures)
            results.append(res)
            print(f"{res['status']:9s} {m.id:18s} {res.get('seconds', 0):6.1f} s  {res.get('detail', '')[:110]}", flush=True)
    summary = summarize(results)
    score, caught, judged, by_batch = summary["score"], summary["caught"], summary["judged"], summary["by_batch"]
    out = {**summary, "mutants": results,
           "test_files": keep, "deselected_failing_unmutated": deselect, "left_out_files": left_out,
           "python": sys.version.split()[0], "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
           "commit": _commit(), "reference_route": a.reference}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"score {caught}/{judged}" + (f" = {100 * score:.1f} %" if score is not None else "") + f"  -> {a.out}")
    for b, v in by_batch.items():
        print(f"  batch {b}: {v['caught']}/{v['judged']}, survived: {', '.join(v['survived']) or '-'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
