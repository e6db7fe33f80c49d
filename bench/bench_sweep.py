"""Speed-up of the sweep backends over a serial run, on a sweep of random-game solves.

Runs the same sweep (by default 200 seeded random games, each solved for its correlated value)
three ways, each into a fresh CSV file:

* serially in this process (``n_jobs=1``);
* on local worker processes (joblib's loky backend, ``n_jobs=2``);
* on a Dask ``LocalCluster`` of 2 worker processes with one thread each, through its scheduler
  address on loopback, as a remote cluster would be used.

It prints a table, writes ``bench/results/bench_sweep.json`` and, with ``--update-docs``, replaces the
"Sweeps" section of ``docs/benchmarks.md`` with the table (other sections are left as they are).

Usage::

    python bench/bench_sweep.py                   # 200 games, 2 repeats, about 3 minutes on 2 cores
    python bench/bench_sweep.py --games 40        # quicker
    python bench/bench_sweep.py --update-docs
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import sys
import tempfile
import time
from pathlib import Path

# One BLAS thread per process in all three runs (loky and Dask workers set this for themselves;
# the serial run would otherwise use a multi-threaded BLAS and the comparison would not be fair).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _docs import replace_section  # noqa: E402  (bench/ is the script's directory)

from teamgames.commands._common import format_table  # noqa: E402
from teamgames.sweep import parse_sweep_config, read_sweep, run_sweep  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_sweep.json"
DOCS = ROOT / "docs" / "benchmarks.md"
SECTION = "## Sweeps"
LOAD_BEFORE: list[float] = []


def _config(args: argparse.Namespace) -> dict:
    return {
        "name": "bench-sweep",
        "solvers": args.solvers,
        "tol": 1e-6,
        "random": [{"states": args.states, "team_actions": [args.team_actions],
                    "adversary_actions": args.adversary_actions, "gamma": 0.9,
                    "successors": args.successors, "seeds": args.games}],
    }


def _timed(tasks, out: Path, **kwargs) -> tuple[float, int]:
    start = time.perf_counter()
    report = run_sweep(tasks, out, **kwargs)
    seconds = time.perf_counter() - start
    if report.completed != len(tasks) or report.errors:
        raise SystemExit(f"bench: {kwargs}: {report.completed} of {len(tasks)} tasks, {report.errors} errors")
    return seconds, report.completed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=200, help="random games (seeds 0..games-1)")
    ap.add_argument("--states", type=int, default=300)
    ap.add_argument("--team-actions", type=lambda s: [int(x) for x in s.split(",")], default=[4, 4])
    ap.add_argument("--adversary-actions", type=int, default=4)
    ap.add_argument("--successors", type=int, default=4)
    ap.add_argument("--solvers", nargs="+", default=["correlated"], choices=["correlated", "decentralized"])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=2, help="interleaved repeats; the best time is kept")
    ap.add_argument("--update-docs", action="store_true", help="rewrite the Sweeps section of docs/benchmarks.md")
    ap.add_argument("--docs-from-json", action="store_true",
                    help="only rewrite the Sweeps section from bench/results/bench_sweep.json (no run)")
    args = ap.parse_args(argv)
    if args.docs_from_json:
        result = json.loads(RESULTS.read_text(encoding="utf-8"))
        _update_docs(result, _table(result))
        print(f"updated the Sweeps section of {DOCS.relative_to(ROOT)} from {RESULTS.relative_to(ROOT)}")
        return 0

    from dask.distributed import LocalCluster

    global LOAD_BEFORE
    LOAD_BEFORE = list(os.getloadavg())
    config = parse_sweep_config(_config(args))
    tasks = list(config.tasks)
    backends = [("serial", "serial", 1, {"n_jobs": 1}),
                ("local", "local processes (joblib)", args.workers, {"n_jobs": args.workers}),
                ("dask", "Dask LocalCluster", args.workers, None)]
    best: dict[str, float] = {}
    all_seconds: dict[str, list[float]] = {k: [] for k, *_ in backends}
    task_mean: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp, LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None) as cluster:
        tmpdir = Path(tmp)
        # interleaved repeats, best of each: the machine's other load hits every backend alike
        for rep in range(args.repeats):
            for key, _name, _workers, kwargs in backends:
                out = tmpdir / f"{key}-{rep}.csv"
                kw = kwargs if kwargs is not None else {"scheduler": cluster.scheduler_address}
                secs, n = _timed(tasks, out, **kw)
                all_seconds[key].append(secs)
                if secs < best.get(key, float("inf")):
                    best[key] = secs
                    # the tasks' own wall time: it grows when the workers compete for the cores
                    task_mean[key] = sum(r["seconds"] for r in read_sweep(out)) / len(tasks)
        # the three backends computed the same rows
        values = [sorted((r["task_id"], round(r["cor_value"] or 0.0, 9)) for r in read_sweep(tmpdir / f"{k}-0.csv"))
                  for k in ("serial", "local", "dask")]
        if not values[0] == values[1] == values[2]:
            raise SystemExit("bench: the backends disagree on the values")
        task_seconds = sum(r["seconds"] for r in read_sweep(tmpdir / "serial-0.csv"))
    runs = [{"backend": name, "workers": workers, "seconds": best[key], "all_seconds": all_seconds[key],
             "mean_task_seconds": task_mean[key],
             "tasks": len(tasks)} for key, name, workers, _ in backends]
    serial = runs[0]["seconds"]
    for r in runs:
        r["tasks_per_second"] = r["tasks"] / r["seconds"]
        r["speedup"] = serial / r["seconds"]
    result = {
        "benchmark": "bench_sweep",
        "command": "python bench/bench_sweep.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "config": _config(args),
        "mean_task_seconds": task_seconds / len(tasks),
        "cpu_count": os.cpu_count(),
        "load_average_before": LOAD_BEFORE,
        "load_average_after": list(os.getloadavg()),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "runs": runs,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    table = _table(result)
    print(f"{len(tasks)} random games ({args.states} states, team {args.team_actions}, "
          f"adversary {args.adversary_actions}, {args.successors} successors), solvers {args.solvers}, "
          f"{result['mean_task_seconds']:.3f} s per task on {os.cpu_count()} cores\n")
    print(table)
    print(f"\nwrote {RESULTS.relative_to(ROOT)}")
    if args.update_docs:
        _update_docs(result, table)
        print(f"updated the Sweeps section of {DOCS.relative_to(ROOT)}")
    return 0


def _table(result: dict) -> str:
    return format_table(
        [[r["backend"], r["workers"], f"{r['seconds']:.1f}", f"{r['tasks_per_second']:.2f}",
          f"{r['mean_task_seconds']:.3f}" if "mean_task_seconds" in r else "-", f"{r['speedup']:.2f}"]
         for r in result["runs"]],
        ["backend", "workers", "wall s", "tasks/s", "s per task", "speed-up"])


def _update_docs(result: dict, table: str) -> None:
    cfg = result["config"]["random"][0]
    lines = [table.splitlines()[0], table.splitlines()[1]] + table.splitlines()[2:]
    md_rows = ["| " + " | ".join(c.strip() for c in re.split(r"\s{2,}", ln)) + " |" for ln in lines]
    md_rows[1] = "| " + " | ".join("---" for _ in md_rows[0].split("|")[1:-1]) + " |"
    section = "\n".join([
        SECTION,
        "",
        f"`{result['command'].strip()}` runs one sweep of {len(result['runs']) and result['runs'][0]['tasks']} "
        f"seeded random games ({cfg['states']} states, team actions {cfg['team_actions'][0]}, "
        f"{cfg['adversary_actions']} adversary actions, {cfg['successors']} successors per row, "
        f"$\\gamma = 0.9$), each solved for {' and '.join(result['config']['solvers'])} values "
        f"({result['mean_task_seconds']:.3f} s per task), three ways: serially, on local worker "
        f"processes (joblib), and on a Dask `LocalCluster` of worker processes reached through its "
        f"scheduler address. Measured {result['date']} on {result['cpu_count']} cores (1-minute load "
        f"average {result['load_average_before'][0]:.1f} before the run"
        + (f", {result['load_average_after'][0]:.1f} after" if result.get("load_average_after") else "")
        + f"), Python "
        f"{result['python']}; the raw numbers are in `bench/results/bench_sweep.json`.",
        "",
        *md_rows,
        "",
        *([f"The machine was shared with other jobs during the run (load average up to "
           f"{max(result.get('load_average_before', [0])[0], result.get('load_average_after', [0])[0]):.1f} "
           f"on {result['cpu_count']} cores): the backends "
           "competed with those jobs for the cores, and the speed-ups reflect it.", ""]
          if max(result.get("load_average_before", [0])[0], result.get("load_average_after", [0])[0])
          > result["cpu_count"]
          else []),
        "\"s per task\" is the mean wall time of one task inside its worker: when it grows with the "
        "number of workers, the workers were competing for the cores.",
        "",
        f"Wall times are the best of {len(result['runs'][0]['all_seconds'])} interleaved repeats; the "
        "speed-up is the serial wall time over the backend's; the backends are checked to produce the "
        "same rows. The Dask time includes the cluster's scheduling of each task but not its start-up.",
        "",
    ])
    replace_section(SECTION, section, DOCS)


if __name__ == "__main__":
    raise SystemExit(main())
