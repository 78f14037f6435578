"""Blocks of mutation testing (docs/testing.md)."""

from __future__ import annotations

import re

from doc_blocks.common import RESULTS, _load, _optional_statuses, _statuses


def _mutation_sentence(name: str, what: str) -> str:
    """One measured mutation run (a benchmarks/results JSON of benchmarks/mutation.py) in a sentence."""
    d = _load(name)
    b = d["by_batch"]
    survived = [m["id"] for m in d["mutants"] if m.get("status") != "caught"]
    commit = f" at commit {d['commit']}" if d.get("commit") else ""
    return (f"**{d['caught']} of {d['judged']} {what} caught** (batch A {b['A']['caught']}/{b['A']['judged']}, "
            f"batch B {b['B']['caught']}/{b['B']['judged']}; survived: {', '.join(survived) or 'none'}), measured "
            f"{d['date_utc'][:10]}{commit} on the {len(d['test_files'])} test files above "
            f"(`benchmarks/results/{name}`).")


def block_mutation_retargeted() -> str:
    """The mutants retargeted to the compiled kernels, as measured (mutation_retargeted.json; docs/testing.md)."""
    return _mutation_sentence("mutation_retargeted.json", "retargeted mutants")


def block_mutation_rest() -> str:
    """The other mutants measured again after the kernels (mutation_rest.json), and the whole list's score."""
    rest, ret = _load("mutation_rest.json"), _load("mutation_retargeted.json")
    caught, judged = rest["caught"] + ret["caught"], rest["judged"] + ret["judged"]
    return (_mutation_sentence("mutation_rest.json", "other mutants") +
            f" With the retargeted ones: **{caught} of {judged} mutants caught, {100 * caught / judged:.1f} %**.")


def _union_count(ids: list[str], *runs: dict[str, str]) -> int:
    """Mutants among ``ids`` caught by at least one of the runs (the suite fails when any of its files fails)."""
    return sum(any(r.get(i) == "caught" for r in runs) for i in ids)


def block_mutation_round3() -> str:
    """Issue 21 row 17 (docs/testing.md): the round-3 mutants on the existing tests of their modules before the new
    tests, on the new test files, and the held-out batches first measured (mutation_round3*.json)."""
    after = _load("mutation_round3.json")
    b, a = _statuses("mutation_round3_before.json"), _statuses("mutation_round3.json")
    hb = _statuses("mutation_round3_heldout_existing.json")
    planted = [m["id"] for m in after["mutants"] if m["batch"] in ("round3", "round3-issue")]
    issue = [m["id"] for m in after["mutants"] if m["batch"] == "round3-issue"]
    judged_b = sum(b.get(i) in ("caught", "survived") for i in planted)
    n_u = _union_count(planted, a, b)
    route = "on the reference route, NUMBA_DISABLE_JIT=1" if after.get("reference_route") else "compiled"
    out = [f"- **Before**: the existing tests of each mutant's module (compiled) caught **{_union_count(planted, b)} of "
           f"{judged_b}** measured (the issue's five: {_union_count(issue, b)} of {len(issue)}"
           f"{f'; {len(planted) - judged_b} not measured in time' if judged_b < len(planted) else ''}).",
           f"- **After**: the two new files alone ({route}) catch **{_union_count(planted, a)} of {len(planted)}**; with "
           f"the existing module files **{n_u} of {len(planted)}, {100 * n_u / len(planted):.1f} %**."]
    for name, label in (("mutation_round3_heldout.json", "first held-out batch"),
                        ("mutation_round3_heldout2.json", "second held-out batch")):
        h = _statuses(name)
        ids = list(h)
        first = _union_count(ids, h)
        suite = _union_count(ids, h, hb)
        judged_old = sum(hb.get(i) in ("caught", "survived") for i in ids)
        with_old = (f"; with the existing module files (run on the new files' survivors, {judged_old} measured) "
                    f"**{suite} of {len(ids)}, {100 * suite / len(ids):.1f} %**" if judged_old else "")
        out.append(f"- **{label[0].upper() + label[1:]}** ({len(ids)} mutants written after the tests, first measured "
                   f"before any test was written for them): the new files caught **{first} of {len(ids)}, "
                   f"{100 * first / len(ids):.1f} %**{with_old}. With the tests then written for their survivors the "
                   f"new files catch {_union_count(ids, a)} of {len(ids)}.")
    late = [i for i in a if not any(r.get(i) == "caught" for r in (a, b, hb))]
    out.append(f"- Not caught now by any of the files run: {', '.join(late) or 'none'}.")
    out.append(f"- Measured {after['date_utc'][:10]} ({', '.join(sorted({str(r.get('commit')) for r in after.get('runs', [after])}))}; "
               "`benchmarks/results/mutation_round3.json`, `mutation_round3_before.json`, `mutation_round3_heldout.json`, "
               "`mutation_round3_heldout2.json`, `mutation_round3_heldout_existing.json`).")
    return "\n".join(out)


def _first_failing(detail: str) -> str:
    """``file::test`` of a FAILED/ERROR line of pytest's summary, shortened."""
    m = re.match(r"(?:FAILED|ERROR) tests/(\S+?)(?:\[[^\]]*\])?(?: - .*)?$", detail or "")
    return f"`{m.group(1)}`" if m else (detail or "-")


def block_mutation_round3_table() -> str:
    """Per round-3 mutant: the bug, the module's existing tests (before), the first new test failing now."""
    before = {**_statuses("mutation_round3_heldout_existing.json"), **_statuses("mutation_round3_before.json")}
    lines = ["| id | batch | planted bug | existing tests | new tests: first failing |", "|---|---|---|---|---|"]
    for m in _load("mutation_round3.json")["mutants"]:
        b = before.get(m["id"], "not run")
        now = _first_failing(m.get("detail", "")) if m.get("status") == "caught" else f"**{m.get('status')}**"
        lines.append(f"| `{m['id']}` | {m['batch']} | {m.get('why', '')} (`{m.get('file', '')}`) | {b} | {now} |")
    return "\n".join(lines)


ROUND4 = ("mutation_round4_before.json", "mutation_round4_after.json", "mutation_round4_dev2.json",
          "mutation_round4_dev2_after.json", "mutation_round4_survivors.json")
"""Issue 21 row 17, second session (docs/testing.md): the dev batch on its modules' tests before the new tests and
after, the second dev batch first measured and after, and the four survivors of round 3 on the new tests."""


def block_mutation_round4() -> str:
    """The round-4 measurements of :data:`ROUND4` in a few lines."""
    before, after, dev2, dev2_after, surv = (_optional_statuses(n) for n in ROUND4)
    d4 = list(before)
    judged = [i for i in d4 if before[i] in ("caught", "survived")]
    out = [f"- **round4-dev** ({len(d4)} mutants, written before the new tests): the existing tests of each mutant's "
           f"module caught **{_union_count(d4, before)} of {len(judged)}** measured"
           f"{f' ({len(d4) - len(judged)} not measured in time on the slow compiled gym tests)' if len(judged) < len(d4) else ''}"
           f"; with the new files **{_union_count(d4, before, after)} of {len(d4)}, "
           f"{100 * _union_count(d4, before, after) / len(d4):.1f} %**."]
    if dev2:
        d5 = list(dev2)
        first = _union_count(d5, dev2)
        out.append(f"- **round4-dev2** ({len(d5)} mutants written after the new tests, first measured before any test was "
                   f"written for them, on each module's tests and the new files): **{first} of {len(d5)}, "
                   f"{100 * first / len(d5):.1f} %**" + (f"; with the tests then written for its survivors "
                   f"{_union_count(d5, dev2, dev2_after)} of {len(d5)}." if dev2_after else "."))
    if surv:
        ids = list(surv)
        out.append(f"- The survivors round 3 left ({', '.join(ids)}): **{_union_count(ids, surv)} of {len(ids)}** caught by "
                   "the new files.")
    late = [i for i in {**before, **dev2, **surv} if not any(r.get(i) == "caught" for r in (before, after, dev2,
                                                                                            dev2_after, surv))]
    out.append(f"- Not caught by any of the files run: {', '.join(late) or 'none'}.")
    if (RESULTS / "mutation_round4_final.json").is_file():
        final = _load("mutation_round4_final.json")
        out.append(f"- Both batches again on the final code (after merging main), on the new files and the modules' "
                   f"{len(final['test_files']) - 4} test files at once: **{final['caught']} of {final['judged']}** "
                   f"(survived: {', '.join(m['id'] for m in final['mutants'] if m['status'] == 'survived') or 'none'}).")
    runs = [_load(n) for n in (*ROUND4, "mutation_round4_final.json") if (RESULTS / n).is_file()]
    out.append(f"- Measured {max(r['date_utc'] for r in runs)[:10]} "
               f"({', '.join(sorted({str(r.get('commit')) for r in runs}))}; `benchmarks/results/mutation_round4_*.json`).")
    return "\n".join(out)


def block_mutation_round4_table() -> str:
    """Per round-4 mutant: the bug, its first measurement, the first failing test of the later one."""
    before, after, dev2, dev2_after, surv = (_optional_statuses(n) for n in ROUND4)
    detail = {}
    for n in ROUND4[1:]:
        if (RESULTS / n).is_file():
            for m in _load(n)["mutants"]:
                if m.get("status") == "caught":
                    detail.setdefault(m["id"], _first_failing(m.get("detail", "")))
    lines = ["| id | batch | planted bug | first measured | first failing test (the later run's, else the first's) |",
             "|---|---|---|---|---|"]
    for n in ROUND4:
        if not (RESULTS / n).is_file() or n in ("mutation_round4_after.json", "mutation_round4_dev2_after.json"):
            continue
        for m in _load(n)["mutants"]:
            first = {**before, **dev2, **surv}.get(m["id"], "-")
            lines.append(f"| `{m['id']}` | {m['batch']} | {m.get('why', '')} (`{m.get('file', '')}`) | {first} | "
                         f"{detail.get(m['id'], '**survived**' if first != 'caught' else '(existing tests)')} |")
    return "\n".join(lines)


HELDOUT4 = "mutation_round4_heldout.json"
"""Issue 21 row 17's measure: a set written by someone who saw no tests, judged by the whole default suite."""


def block_mutation_round4_heldout() -> str:
    """The held-out set's score (``benchmarks/mutation.py --mutants``), each survivor with the bug it stands for."""
    if not (RESULTS / HELDOUT4).is_file():
        return "Not measured yet."
    d = _load(HELDOUT4)
    survivors = [m for m in d["mutants"] if m["status"] == "survived"]
    other = [m for m in d["mutants"] if m["status"] not in ("caught", "survived")]
    out = [f"**Held out**: {len(d['mutants'])} one-line bugs in the newest code, written by a helper who read only the "
           f"source (never the tests) and measured on commit {d['commit'][:7]} by the whole default suite "
           f"(`python benchmarks/mutation.py --mutants FILE`): caught **{d['caught']} of {d['judged']}, "
           f"{100 * d['score']:.1f} %** (issue 21's target: 90 %, "
           f"{'met' if d['score'] >= 0.9 else '**not met**'})."]
    if d.get("rejudged_without_test_mutants_apply"):
        out.append("Judged again without `test_mutants_apply.py` (their first run failed only there): "
                   + ", ".join(f"`{i}`" for i in d["rejudged_without_test_mutants_apply"]) + ".")
    if other:
        out.append("Not judged: " + ", ".join(f"`{m['id']}` ({m['status']})" for m in other) + ".")
    if survivors:
        out += ["", "| survivor | file | the bug it stands for |", "|---|---|---|"]
        out += [f"| `{m['id']}` | `{m.get('file', '')}` | {m.get('why', '')} |" for m in survivors]
    return "\n".join(out)


def _mutation_batch(batch: str) -> str:
    """A batch's mutants as measured on the test files named (mutation_<batch>.json), and judged again where an
    ``_after`` file exists (tests written for the survivors)."""
    d = _load(f"mutation_{batch}.json")
    lines = ["| mutant | file | the bug it stands for | result | the first test that failed |", "|---|---|---|---|---|"]
    for m in d["mutants"]:
        test = (re.sub(r"^FAILED ", "", m.get("detail") or "").split(" - ")[0] or "—") if m["status"] == "caught" else "—"
        lines.append(f"| `{m['id']}` | {m['file']} | {m['why']} | {m['status']} | `{test}` |")
    files = ", ".join(f"`{f.removeprefix('tests/')}`" for f in d["test_files"])
    out = "\n".join(lines) + (f"\n\n**{d['caught']} of {d['judged']} caught**, measured {d['date_utc'][:10]} on {files} "
                              f"(`python benchmarks/mutation.py --batch {batch} --tests ...`, "
                              f"`benchmarks/results/mutation_{batch}.json`).")
    if (RESULTS / f"mutation_{batch}_after.json").is_file():
        after = _load(f"mutation_{batch}_after.json")
        judged = "; ".join(f"`{m['id']}` {m['status']} by `{re.sub(r'^FAILED ', '', m.get('detail') or '').split(' - ')[0]}`"
                           for m in after["mutants"])
        out += (f"\n\nJudged again after tests were written for the survivors and after the merges moved lines "
                f"(`benchmarks/results/mutation_{batch}_after.json`, each on the test files of its module): "
                f"**{after['caught']} of {after['judged']} caught**: {judged}.")
    return out + "\n"


def block_mutation_round6() -> str:
    """Batch round6 (the fourth session of round 5's changes)."""
    return _mutation_batch("round6")


def block_mutation_round7() -> str:
    """Batch round7 (stop 30's fixes of a new user's two trials)."""
    return _mutation_batch("round7")
