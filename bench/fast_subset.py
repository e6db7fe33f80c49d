"""Time the edit-test loop (``python -m pytest -m "not slow"``) and keep it near its 30 s budget.

Runs the fast subset once with ``--durations=0``, prints its wall time, the total time of its cases
and the slowest cases, and writes ``bench/results/fast_subset.json``.  With ``--extend`` it appends
to ``tests/slow_cases.txt`` every case that took at least ``--threshold`` seconds, except that a
parametrized check whose remaining fast cases would all be listed keeps its cheapest one fast when
that case is under ``--keep-below`` seconds, so that each fact keeps a fast test.  The full suite
(``python -m pytest``) still runs every listed case.

Usage::

    python bench/fast_subset.py                    # measure only
    python bench/fast_subset.py --extend           # measure, then list the slow cases
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "tests" / "slow_cases.txt"
OUT = ROOT / "bench" / "results" / "fast_subset.json"
_LINE = re.compile(r"^(\d+(?:\.\d+)?)s (call|setup|teardown)\s+(.+?)\s*$")


def _measure() -> tuple[float, dict[str, float], str]:
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "pytest", "-m", "not slow", "--durations=0", "-q"],
                         cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    times: dict[str, float] = defaultdict(float)
    for line in out.stdout.splitlines():
        m = _LINE.match(line)
        if m:
            times[m.group(3)] += float(m.group(1))
    summary = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else out.stderr[-300:]
    if out.returncode != 0:
        raise SystemExit(f"the fast subset failed ({out.returncode}): {summary}")
    return wall, dict(times), summary


def _to_list(times: dict[str, float], threshold: float, keep_below: float) -> list[tuple[str, float]]:
    by_function: dict[str, list[tuple[float, str]]] = defaultdict(list)
    for node, sec in times.items():
        by_function[node.split("[", 1)[0]].append((sec, node))
    chosen: list[tuple[str, float]] = []
    for cases in by_function.values():
        cases.sort()
        over = [(node, sec) for sec, node in cases if sec >= threshold]
        if len(over) == len(cases) > 1 and cases[0][0] < keep_below:
            over = over[1:]
        chosen += over
    return sorted(chosen)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--extend", action="store_true", help="append the slow cases to the list")
    p.add_argument("--threshold", type=float, default=0.5, help="seconds (default 0.5)")
    p.add_argument("--keep-below", type=float, default=1.5, help="seconds (default 1.5)")
    a = p.parse_args(argv)
    load = os.getloadavg()[0]
    wall, times, summary = _measure()
    total = sum(times.values())
    print(f"fast subset: {summary}; wall {wall:.1f} s; cases {total:.1f} s in all; load {load:.2f}")
    for node, sec in sorted(times.items(), key=lambda kv: -kv[1])[:15]:
        print(f"  {sec:6.2f} s  {node}")
    added = _to_list(times, a.threshold, a.keep_below) if a.extend else []
    if added:
        with CASES.open("a", encoding="utf-8") as f:
            f.writelines(f"{node}  # {sec:.2f} s\n" for node, sec in added)
        print(f"listed {len(added)} more cases in {CASES.relative_to(ROOT)}")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"wall_seconds": wall, "case_seconds": total, "summary": summary,
                               "load_1min": load, "cpus": os.cpu_count(),
                               "python": platform.python_version(), "listed": len(added),
                               "slowest": dict(sorted(times.items(), key=lambda kv: -kv[1])[:30]),
                               "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())},
                              indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
