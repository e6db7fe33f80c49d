"""End-to-end time of ``teamgames verify`` (interpreter start, imports, proofs, solves).

Each case runs the installed command in a fresh interpreter several times and reports the median and
the spread.  The first run of a case may fill the on-disk cache of the parameter-free proofs
(``TEAMGAMES_CACHE_DIR``); it is reported separately as ``cold`` (a fresh empty cache directory), the
others as ``warm``.  The target: ``teamgames verify prop2 --m 3 --n 4 --k 5`` under 5 s on 2 cores.

Usage::

    python bench/bench_verify.py                 # 5 warm runs per case
    python bench/bench_verify.py --runs 9

Writes ``bench/results/bench_verify.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from teamgames.commands._common import format_table  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_verify.json"
TARGET_SECONDS = 5.0
CASES = [
    ["verify", "prop2", "--m", "3", "--n", "4", "--k", "5"],
    ["verify", "prop1", "--m", "2", "--n", "3"],
    ["verify", "prop3", "--m", "2", "--n", "3", "--k", "2"],
    ["verify", "pou", "--m", "2", "--n", "3"],
]


def _run(argv: list[str], env: dict[str, str]) -> tuple[float, int, float]:
    """Wall seconds, exit code and CPU seconds (user + system) of one fresh-interpreter run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "teamgames.cli", *argv, "--format", "json"],
                         cwd=ROOT, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if res.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(argv)} failed with exit {res.returncode}: {res.stderr.strip()}")
    json.loads(res.stdout)  # the output must stay one valid JSON object
    return dt, res.returncode, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="warm runs per case (default 5)")
    args = ap.parse_args(argv)
    rows, out = [], []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, TEAMGAMES_CACHE_DIR=cache)
        for case in CASES:
            cold, code, cold_cpu = _run(case, env)
            runs = [_run(case, env) for _ in range(args.runs)]
            warm = [r[0] for r in runs]
            cpu = [r[2] for r in runs]
            med = statistics.median(warm)
            entry = {"command": "teamgames " + " ".join(case), "cold_seconds": cold, "cold_cpu_seconds": cold_cpu,
                     "warm_seconds": warm, "median_seconds": med, "min_seconds": min(warm),
                     "max_seconds": max(warm), "median_cpu_seconds": statistics.median(cpu), "exit_code": code}
            if case[1] == "prop2":
                entry["target_seconds"] = TARGET_SECONDS
                entry["meets_target"] = med < TARGET_SECONDS and cold < TARGET_SECONDS
            out.append(entry)
            rows.append([entry["command"], f"{cold:.2f}", f"{med:.2f}", f"{min(warm):.2f}-{max(warm):.2f}",
                         f"{statistics.median(cpu):.2f}", code])
    load = os.getloadavg()
    print(format_table(rows, ["command", "cold s", "median s", "range s", "median cpu s", "exit"]))
    print(f"load average during the run: {load[0]:.2f} (1 min), {load[1]:.2f} (5 min) on {os.cpu_count()} cpus")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({
        "benchmark": "bench_verify", "python": platform.python_version(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "load_average": list(load), "runs": args.runs, "cases": out},
        indent=2) + "\n")
    print(f"wrote {RESULTS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
