"""End-to-end time of ``teamgames verify`` (interpreter start, imports, proofs, solves).

Each case runs the installed command in a fresh interpreter several times and reports the median and
the spread.  The first run of a case may fill the on-disk cache of the parameter-free proofs
(``TEAMGAMES_CACHE_DIR``); it is reported separately as ``cold`` (a fresh empty cache directory), the
others as ``warm``.  The target: ``teamgames verify prop2 --m 3 --n 4 --k 5`` under 5 s on 2 cores.

Usage::

    python bench/bench_verify.py                 # 5 warm runs per case
    python bench/bench_verify.py --runs 9
    python bench/bench_verify.py --busy 2       # and prop2 again beside two CPU-bound processes

With ``--busy N`` the prop2 case is run again while ``N`` CPU-bound processes run beside it, and its
JSON output (everything but the timings) is compared with the quiet run's: the audit's results must
not depend on the clock.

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
#: The floor of the decentralized-scale issue: the quiet median of prop2.
FAST_TARGET_SECONDS = 2.0
CASES = [
    ["verify", "prop2", "--m", "3", "--n", "4", "--k", "5"],
    ["verify", "prop1", "--m", "2", "--n", "3"],
    ["verify", "prop3", "--m", "2", "--n", "3", "--k", "2"],
    ["verify", "pou", "--m", "2", "--n", "3"],
]


def _untimed(obj: object) -> object:
    """A verify JSON object without its timings (every key naming seconds)."""
    if isinstance(obj, dict):
        return {k: _untimed(v) for k, v in obj.items() if "seconds" not in k}
    if isinstance(obj, list):
        return [_untimed(v) for v in obj]
    return obj


def _run(argv: list[str], env: dict[str, str], outputs: list[object] | None = None) -> tuple[float, int, float]:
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
    data = json.loads(res.stdout)  # the output must stay one valid JSON object
    if outputs is not None:
        outputs.append(_untimed(data))
    return dt, res.returncode, cpu


def _busy(case: list[str], env: dict[str, str], runs: int, hogs: int) -> tuple[list[float], list[object]]:
    """``runs`` runs of ``case`` beside ``hogs`` CPU-bound processes (always ended)."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(hogs)]
    try:
        time.sleep(0.5)
        outputs: list[object] = []
        return [_run(case, env, outputs)[0] for _ in range(runs)], outputs
    finally:
        for proc in procs:
            proc.kill()
            proc.wait()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="warm runs per case (default 5)")
    ap.add_argument("--output", type=Path, default=RESULTS,
                    help="where the JSON goes (default bench/results/bench_verify.json)")
    ap.add_argument("--busy", type=int, default=0,
                    help="also run prop2 beside this many CPU-bound processes and compare (default 0)")
    args = ap.parse_args(argv)
    rows, out = [], []
    busy: dict[str, object] | None = None
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, TEAMGAMES_CACHE_DIR=cache)
        for case in CASES:
            cold, code, cold_cpu = _run(case, env)
            quiet: list[object] = []
            runs = [_run(case, env, quiet) for _ in range(args.runs)]
            warm = [r[0] for r in runs]
            cpu = [r[2] for r in runs]
            med = statistics.median(warm)
            entry = {"command": "teamgames " + " ".join(case), "cold_seconds": cold, "cold_cpu_seconds": cold_cpu,
                     "warm_seconds": warm, "median_seconds": med, "min_seconds": min(warm),
                     "max_seconds": max(warm), "median_cpu_seconds": statistics.median(cpu), "exit_code": code}
            if case[1] == "prop2":
                entry["target_seconds"] = TARGET_SECONDS
                entry["meets_target"] = med < TARGET_SECONDS and cold < TARGET_SECONDS
                entry["fast_target_seconds"] = FAST_TARGET_SECONDS
                entry["meets_fast_target"] = med <= FAST_TARGET_SECONDS
                entry["quiet_runs_identical"] = all(o == quiet[0] for o in quiet)
                if args.busy > 0:
                    times, outputs = _busy(case, env, max(1, args.runs // 2), args.busy)
                    busy = {"command": entry["command"], "hogs": args.busy, "seconds": times,
                            "median_seconds": statistics.median(times),
                            "same_result_as_quiet": all(o == quiet[0] for o in outputs)}
                    entry["busy"] = busy
            out.append(entry)
            rows.append([entry["command"], f"{cold:.2f}", f"{med:.2f}", f"{min(warm):.2f}-{max(warm):.2f}",
                         f"{statistics.median(cpu):.2f}", code])
    load = os.getloadavg()
    print(format_table(rows, ["command", "cold s", "median s", "range s", "median cpu s", "exit"]))
    print(f"load average during the run: {load[0]:.2f} (1 min), {load[1]:.2f} (5 min) on {os.cpu_count()} cpus")
    if busy is not None:
        print(f"beside {busy['hogs']} CPU-bound processes: {busy['command']} median "
              f"{busy['median_seconds']:.2f} s; same result (all but timings) as the quiet runs: "
              f"{busy['same_result_as_quiet']}")
    target = args.output.resolve()
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps({
        "benchmark": "bench_verify", "python": platform.python_version(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "load_average": list(load), "runs": args.runs, "cases": out},
        indent=2) + "\n")
    print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
