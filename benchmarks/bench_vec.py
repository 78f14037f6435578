"""Speed of the vector env (issue 24): env steps/s with 256 envs per plant, the single env beside it, memory per env.

    python benchmarks/bench_vec.py [--quick] [--threads 1,2] [--out benchmarks/results/bench_vec.json]

What is measured: :mod:`driftlab.bench_vec` (also part of ``driftlab bench``). The summary records the
machine's load (``uptime``) before and after: the targets (>= 100k env steps/s nominal, >= 20k
double-track) are for the quiet 2-core machine; numbers taken on a shared machine must be taken again.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a few steps (seconds), for a smoke test")
    ap.add_argument("--threads", default="1,2", help="numba thread counts to time, comma separated")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "bench_vec.json"))
    args = ap.parse_args(argv)
    from driftlab.bench import machine_info
    from driftlab.bench_vec import format_vector, vector_env_speed

    uptime_before = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    r = vector_env_speed(args.quick, tuple(int(t) for t in args.threads.split(",")))
    r["uptime_before"] = uptime_before
    r["uptime_after"] = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    r["machine"] = machine_info()
    r["quiet"] = r["loadavg_before"][0] < 1.5 and r["loadavg_after"][0] < 1.5
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(r, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, out)
    print("\n".join(format_vector(r)))
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
