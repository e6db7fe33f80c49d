"""The same workloads on several checkouts of the toolkit, in one session: is anything slower?

    python bench/bench_releases.py                        # 83fdfc0, d27c6a3 and this tree, 3 repeats
    python bench/bench_releases.py --refs 83fdfc0 --repeats 5 --only "stochastic 1000"

Every workload runs in a fresh child process with ``PYTHONPATH`` set to one checkout (a detached
worktree under the temporary directory; this tree itself for ``HEAD``), so each checkout is
timed with its own code and nothing is shared between runs.  The repeats go round the checkouts
in turn (``A B C A B C ...``), so that a change of the machine's load hits every checkout alike.
Each child reports its wall and CPU seconds (``time.process_time``) and what it computed; the
table gives the median CPU seconds per checkout (wall seconds for the workload on workers, whose
CPU time is mostly not the parent's) and the ratio to this tree's, and the results
(the certified intervals) so that a faster checkout can be seen to compute the same thing.
Each workload's second line is its whole process (the CPU seconds since the process started;
wall seconds since the toolkit's import, for the workload on workers): a module that one
checkout imports on first use is paid inside the workload's own clock, where another pays it
with the package's import, before that clock starts; the whole process counts both alike.
Results go to ``bench/results/bench_releases.json``.  Only the public API that every listed
checkout has is used: the workloads are the decentralized solver on random stochastic games
(the 1,000-state floor's game, and 5,000 states on 2 workers), the chain of the audit at m = n
= 4, the correlated solver on a sparse 2,000-state game, random two-member stages, the
agreement stage of a team of three, and ``teamgames verify prop2 --m 3 --n 4 --k 5``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

from _trees import checkout

#: The child's wall clock for its whole process: taken before the toolkit is imported (only the
#: standard library is loaded by then, the same for every checkout).
T_START = time.perf_counter()

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "bench_releases.json"
#: The release the issue's figures come from, and the state of 2026-12-15 whose figures
#: ``docs/benchmarks.md`` quotes for the decentralized solver.
REFS = ("83fdfc0", "d27c6a3")


# ---------------------------------------------------------------------- the workloads (in a child)
def _stochastic(states: int, n_jobs: int) -> dict[str, Any]:
    import teamgames as tg

    game = tg.random_game(states, [2, 3], 3, gamma=0.9, successors=3, rng=0)
    t0, c0 = time.perf_counter(), time.process_time()
    res = tg.solve_decentralized(game, tol=1e-6, n_jobs=n_jobs) if n_jobs > 1 else \
        tg.solve_decentralized(game, tol=1e-6)
    return {"seconds": time.perf_counter() - t0, "cpu": time.process_time() - c0,
            "result": [str(res.status), res.lower, res.upper]}


def _chain44() -> dict[str, Any]:
    from fractions import Fraction

    import teamgames as tg

    game = tg.chain(4, 4, 2, Fraction(9, 10))
    t0, c0 = time.perf_counter(), time.process_time()
    res = tg.solve_decentralized(game)
    return {"seconds": time.perf_counter() - t0, "cpu": time.process_time() - c0,
            "result": [str(res.status), res.lower, res.upper]}


def _correlated() -> dict[str, Any]:
    import teamgames as tg

    game = tg.random_game(2000, [3, 3, 3], 3, gamma=0.95, successors=3, rng=0)
    t0, c0 = time.perf_counter(), time.process_time()
    res = tg.solve_correlated(game, tol=1e-8)
    return {"seconds": time.perf_counter() - t0, "cpu": time.process_time() - c0,
            "result": [str(res.status), res.lower, res.upper]}


def _stages(kind: str, dims: tuple[int, ...], B: int) -> dict[str, Any]:
    import numpy as np

    from teamgames.decentralized import solve_stage_decentralized

    out = []
    t0, c0 = time.perf_counter(), time.process_time()
    for seed in range(3):
        rng = np.random.default_rng(seed)
        if kind == "random":
            Q = rng.uniform(0.0, 1.0, size=(*dims, B))
        else:  # agreement plus U[0, 0.1] noise: 1 when every agent plays the same action
            Q = rng.uniform(0.0, 0.1, size=(*dims, B))
            for b in range(B):
                Q[(b,) * (len(dims) + 1)] += 1.0
        r = solve_stage_decentralized(Q, tol=1e-7)
        out.append([str(r.status), r.lower, r.upper])
    return {"seconds": time.perf_counter() - t0, "cpu": time.process_time() - c0, "result": out}


def _verify() -> dict[str, Any]:
    import contextlib
    import io

    from teamgames.cli import main

    t0, c0 = time.perf_counter(), time.process_time()
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["verify", "prop2", "--m", "3", "--n", "4", "--k", "5"])
    return {"seconds": time.perf_counter() - t0, "cpu": time.process_time() - c0,
            "result": [code, buf.getvalue().splitlines()[1:3]]}


WORKLOADS: dict[str, Callable[[], dict[str, Any]]] = {
    "stochastic 1000, serial": lambda: _stochastic(1000, 1),
    "stochastic 5000, 2 workers": lambda: _stochastic(5000, 2),
    "chain(4, 4, 2), gamma 9/10": _chain44,
    "correlated, 2000 states": _correlated,
    "random stages 2x4 vs 4": lambda: _stages("random", (4, 4), 4),
    "agreement stages 3x3 vs 3": lambda: _stages("agreement", (3, 3, 3), 3),
    "verify prop2 m3 n4 k5": _verify,
}


#: Workloads timed by their wall seconds (they run on worker processes).
WALL = frozenset({"stochastic 5000, 2 workers"})


# ---------------------------------------------------------------------- the parent
def _run(name: str, tree: Path, cap: float) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    try:
        proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--case", name], env=env,
                              capture_output=True, text=True, timeout=cap, check=False)
    except subprocess.TimeoutExpired:
        return {"seconds": None, "cpu": None, "result": f"> {cap:.0f} s cap"}
    lines = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or not lines:
        err = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"seconds": None, "cpu": None, "result": f"error: {err[:70]}"}
    return dict(json.loads(lines[-1]))


def _medians(runs: dict[str, list[dict[str, Any]]], key: str) -> dict[str, float | None]:
    """Per checkout, the median of ``key`` over its runs (None when a run has none)."""
    return {ref: (statistics.median(r[key] for r in rs) if all(r.get(key) is not None for r in rs)
                  else None) for ref, rs in runs.items()}


def _line(name: str, refs: list[str], med: dict[str, float | None],
          runs: dict[str, list[dict[str, Any]]]) -> str:
    """One table row, within 100 columns: the median per checkout and its ratio to this tree's."""
    here = med["HEAD"]
    cells = []
    for ref in refs:
        m = med[ref]
        if m is None:
            cells.append(f"{str(runs[ref][0]['result'])[:13]:>15}")
        else:
            ratio = f" {m / here:4.2f}x" if here else ""
            cells.append(f"{m:7.2f}{ratio:>7}" .rjust(15))
    return f"{name[:27]:27}" + "".join(cells)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", help=argparse.SUPPRESS)
    ap.add_argument("--refs", nargs="+", default=list(REFS), help="git refs to compare with this tree")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cap", type=float, default=300.0, help="seconds per run")
    ap.add_argument("--only", nargs="*", help="workload names (default: all)")
    args = ap.parse_args(argv)
    if args.case:
        out = WORKLOADS[args.case]()
        # the whole process as well: a module imported on first use is paid inside the workload's
        # clock, one imported with the package outside it; the process total counts both alike
        out["process_seconds"], out["process_cpu"] = time.perf_counter() - T_START, time.process_time()
        print(json.dumps(out))
        return 0
    refs = [*args.refs, "HEAD"]
    trees = {ref: checkout(ref) for ref in refs}
    load0, started = os.getloadavg()[0], time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    rows = []
    print(f"{'median CPU s (x this tree)':27}" + "".join(f"{ref[:13]:>15}" for ref in refs))
    print("(wall seconds for the workloads on workers, whose CPU time is not the parent's; each")
    print(" second line: the whole process, interpreter start and imports included)")
    for name in WORKLOADS:
        if args.only and name not in args.only:
            continue
        runs: dict[str, list[dict[str, Any]]] = {ref: [] for ref in refs}
        for _ in range(args.repeats):
            for ref in refs:
                runs[ref].append(_run(name, trees[ref], args.cap))
        key = "seconds" if name in WALL else "cpu"   # a parent's CPU misses its workers' share
        med = _medians(runs, key)
        whole = _medians(runs, f"process_{key}")
        rows.append({"workload": name, "runs": runs, f"median_{key}": med,
                     f"median_process_{key}": whole})
        print(_line(name, refs, med, runs), flush=True)
        print(_line("  whole process", refs, whole, runs), flush=True)
    load1 = os.getloadavg()[0]
    print(f"{args.repeats} runs each; load average (1 min) {load0:.2f} before, {load1:.2f} after")
    meta = {"started": started, "load_1min_before": load0, "load_1min_after": load1,
            "cpus": os.cpu_count(), "python": platform.python_version(), "refs": refs,
            "repeats": args.repeats, "command": " ".join(["python bench/bench_releases.py", *(argv or sys.argv[1:])])}
    RESULTS.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
