"""Benchmark of the correlated solver against the common way, and the issue's performance floors.

Run from the repository root::

    python bench/bench_correlated.py                   # the full benchmark (about 10 minutes)
    python bench/bench_correlated.py --quick           # a smoke run: small sizes, no docs update

Three measurements, each printed as a table and written to ``bench/results/bench_correlated.json``;
the printed table also replaces the "Correlated solver" section of ``docs/benchmarks.md``.

1. **Random 50-state games** (team of 3 members x 3 actions, adversary 3 actions, gamma = 0.95,
   seeded dense :func:`teamgames.random_game`), solved to 1e-8 by

   * the *baseline*, implemented here the common way: Shapley value iteration in which every sweep
     builds and solves one cvxpy LP per state (``max v s.t. Q^T x >= v, sum x = 1, x >= 0``, solver
     HiGHS through cvxpy, whose vertex solutions are accurate enough to reach 1e-8; Clarabel's
     default accuracy is not), stopped when the contraction bound
     ``gamma / (1 - gamma) * ||V_{k+1} - V_k||`` is at most 1e-8;
   * :func:`teamgames.solve_correlated` (defaults: Newton-accelerated strategy iteration, batched
     simplex), which also certifies its answer (``upper - lower <= 1e-8``).

   Both run on the same games in the same process; the table reports per-game times, the medians
   and their ratio, and checks the two values agree.

2. **A sparse random 10,000-state game** (same action sets, 3 successors per state-action,
   gamma = 0.95) solved to 1e-8, in a fresh subprocess per seed so that its peak resident memory
   (``ru_maxrss``) is the solve's own; wall time of the game's construction and of the solve.

3. **CLI start-up**: wall time of ``teamgames --help`` in a subprocess (median of several runs).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _docs import replace_section  # noqa: E402  (bench/ is the script's directory)

import teamgames as tg  # noqa: E402
from teamgames.correlated import solve_correlated  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_correlated.json"
DOCS = ROOT / "docs" / "benchmarks.md"
SECTION = "## Correlated solver"

FLOOR_RATIO = 50.0
FLOOR_LARGE_SECONDS = 10.0
FLOOR_LARGE_BYTES = 2 * 1024**3
FLOOR_HELP_SECONDS = 1.0


# ---------------------------------------------------------------------------- the baseline
def baseline_value_iteration(game: tg.TeamGame, *, tol: float = 1e-8, solver: str = "HIGHS",
                             max_sweeps: int = 100_000) -> tuple[np.ndarray, int, int]:
    """Shapley value iteration with one freshly built cvxpy LP per state per sweep.

    Returns ``(V, sweeps, lp_solves)``.  Stops when ``gamma / (1 - gamma) * ||V_new - V||_inf <= tol``
    (then ``||V_new - V*|| <= tol``).  Every LP status is checked.
    """
    import cvxpy as cp

    S, J = game.n_states, game.n_joint
    gamma = float(game.discount)
    V = np.zeros(S)
    solves = 0
    for sweep in range(1, max_sweeps + 1):
        Q = game.q_values(V)
        new = np.empty(S)
        for s in range(S):
            x = cp.Variable(J, nonneg=True)
            v = cp.Variable()
            prob = cp.Problem(cp.Maximize(v), [Q[s].T @ x >= v, cp.sum(x) == 1])
            prob.solve(solver=solver)
            solves += 1
            if prob.status != cp.OPTIMAL:
                raise RuntimeError(f"baseline LP failed: {prob.status}")
            new[s] = float(v.value)
        diff = float(np.max(np.abs(new - V)))
        V = new
        if gamma / (1 - gamma) * diff <= tol:
            return V, sweep, solves
    raise RuntimeError("baseline did not converge")


# ---------------------------------------------------------------------------- measurements
def bench_small(n_games: int, *, repeats: int, n_states: int, tol: float) -> dict[str, Any]:
    rows = []
    for seed in range(n_games):
        game = tg.random_game(n_states, [3, 3, 3], 3, gamma=0.95, rng=seed)
        solve_correlated(game, tol=tol)  # warm-up (imports, caches) outside the timing
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = solve_correlated(game, tol=tol)
            times.append(time.perf_counter() - t0)
        ours = statistics.median(times)
        t0 = time.perf_counter()
        V, sweeps, solves = baseline_value_iteration(game, tol=tol)
        base = time.perf_counter() - t0
        rows.append({
            "seed": seed, "ours_seconds": ours, "ours_repeats": repeats, "ours_status": res.status,
            "ours_gap": res.gap, "ours_iterations": res.iterations, "ours_value": res.value,
            "baseline_seconds": base, "baseline_sweeps": sweeps, "baseline_lp_solves": solves,
            "baseline_value": float(game.initial @ V),
            "value_difference": abs(float(game.initial @ V) - res.value),
        })
        print(f"  game {seed}: ours {ours * 1e3:.1f} ms, baseline {base:.1f} s "
              f"({sweeps} sweeps, {solves} LPs), |dV| = {rows[-1]['value_difference']:.1e}", flush=True)
    med_ours = statistics.median(r["ours_seconds"] for r in rows)
    med_base = statistics.median(r["baseline_seconds"] for r in rows)
    return {"games": rows, "n_games": n_games, "n_states": n_states, "team_actions": [3, 3, 3],
            "adversary_actions": 3, "gamma": 0.95, "tol": tol, "median_ours_seconds": med_ours,
            "median_baseline_seconds": med_base, "ratio": med_base / med_ours,
            "baseline": "Shapley value iteration, one new cvxpy Problem per state per sweep, solver HiGHS"}


_LARGE_CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
import teamgames as tg
from teamgames.correlated import solve_correlated
n, seed, tol = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
t1 = time.perf_counter()
game = tg.random_game(n, [3, 3, 3], 3, gamma=0.95, successors=3, rng=seed)
t2 = time.perf_counter()
res = solve_correlated(game, tol=tol)
t3 = time.perf_counter()
print(json.dumps({"import_seconds": t1 - t0, "build_seconds": t2 - t1, "solve_seconds": t3 - t2,
                  "total_seconds": t3 - t0, "status": res.status, "gap": res.gap, "value": res.value,
                  "iterations": res.iterations, "maxrss_bytes": resource.getrusage(
                      resource.RUSAGE_SELF).ru_maxrss * 1024, "info": dict(res.info)}))
"""


def bench_large(seeds: list[int], *, n_states: int, tol: float) -> dict[str, Any]:
    runs = []
    for seed in seeds:
        proc = subprocess.run([sys.executable, "-c", _LARGE_CHILD, str(n_states), str(seed), str(tol)],
                              capture_output=True, text=True, cwd=ROOT, timeout=600,
                              env={**os.environ, "PYTHONPATH": str(ROOT)})
        if proc.returncode != 0:
            raise RuntimeError(f"large run failed: {proc.stderr}")
        d = json.loads(proc.stdout.strip().splitlines()[-1])
        d["seed"] = seed
        runs.append(d)
        print(f"  seed {seed}: build {d['build_seconds']:.2f} s, solve {d['solve_seconds']:.2f} s, "
              f"peak RSS {d['maxrss_bytes'] / 2**20:.0f} MiB, {d['status']}, gap {d['gap']:.1e}",
              flush=True)
    return {"runs": runs, "n_states": n_states, "successors": 3, "tol": tol,
            "median_solve_seconds": statistics.median(r["solve_seconds"] for r in runs),
            "max_solve_seconds": max(r["solve_seconds"] for r in runs),
            "median_build_plus_solve_seconds": statistics.median(
                r["build_seconds"] + r["solve_seconds"] for r in runs),
            "max_maxrss_bytes": max(r["maxrss_bytes"] for r in runs)}


def bench_help(repeats: int) -> dict[str, Any]:
    exe = shutil.which("teamgames")
    cmd = [exe, "--help"] if exe else [sys.executable, "-m", "teamgames.cli", "--help"]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        times.append(time.perf_counter() - t0)
        if proc.returncode != 0:
            raise RuntimeError(f"teamgames --help failed: {proc.stderr}")
    return {"command": " ".join(Path(c).name if i == 0 else c for i, c in enumerate(cmd)),
            "median_seconds": statistics.median(times), "max_seconds": max(times), "repeats": repeats}


# ---------------------------------------------------------------------------- report
def table(res: dict[str, Any]) -> str:
    s, lg, hp = res["small"], res["large"], res["help"]
    m = res["machine"]
    lines = [
        f"Machine: {m['cpus']} CPUs, {m['platform']}, Python {m['python']}, NumPy {m['numpy']}, "
        f"SciPy {m['scipy']}, cvxpy {m['cvxpy']}; run {res['date']}.",
        "",
        f"Random {s['n_states']}-state games, team 3x3x3, adversary 3, gamma 0.95, tol {s['tol']:g} "
        f"({s['n_games']} seeded games, the baseline run fully on each; ours: median of "
        f"{s['games'][0]['ours_repeats']} runs per game):",
        "",
        "| game | teamgames (ms) | status, gap | baseline (s) | sweeps | LPs | speed-up | value diff |",
        "|---:|---:|---|---:|---:|---:|---:|---:|",
    ]
    for g in s["games"]:
        lines.append(f"| {g['seed']} | {g['ours_seconds'] * 1e3:.1f} | {g['ours_status']}, "
                     f"{g['ours_gap']:.1e} | {g['baseline_seconds']:.1f} | {g['baseline_sweeps']} | "
                     f"{g['baseline_lp_solves']} | {g['baseline_seconds'] / g['ours_seconds']:.0f}x | "
                     f"{g['value_difference']:.1e} |")
    lines.append(f"| **median** | **{s['median_ours_seconds'] * 1e3:.1f}** | | "
                 f"**{s['median_baseline_seconds']:.1f}** | | | **{s['ratio']:.0f}x** "
                 f"(floor {FLOOR_RATIO:.0f}x) | |")
    lines += [
        "",
        f"Sparse random {lg['n_states']}-state game, {lg['successors']} successors, team 3x3x3, "
        f"adversary 3, gamma 0.95, tol {lg['tol']:g} (fresh subprocess per seed):",
        "",
        "| seed | build (s) | solve (s) | status, gap | peak RSS (MiB) |",
        "|---:|---:|---:|---|---:|",
    ]
    for r in lg["runs"]:
        lines.append(f"| {r['seed']} | {r['build_seconds']:.2f} | {r['solve_seconds']:.2f} | "
                     f"{r['status']}, {r['gap']:.1e} | {r['maxrss_bytes'] / 2**20:.0f} |")
    lines.append(f"| **max** | | **{lg['max_solve_seconds']:.2f}** (floor {FLOOR_LARGE_SECONDS:.0f}) | | "
                 f"**{lg['max_maxrss_bytes'] / 2**20:.0f}** (floor {FLOOR_LARGE_BYTES / 2**20:.0f}) |")
    lines += [
        "",
        f"CLI start-up: `{hp['command']}` median {hp['median_seconds']:.3f} s, max "
        f"{hp['max_seconds']:.3f} s over {hp['repeats']} runs (floor {FLOOR_HELP_SECONDS:.0f} s).",
        "",
        "Floors: " + ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in res["floors"].items()) + ".",
    ]
    return "\n".join(lines)


def update_docs(text: str) -> None:
    body = (f"{SECTION}\n\n"
            "Produced by `python bench/bench_correlated.py` (JSON: `bench/results/bench_correlated.json`). "
            "The baseline is Shapley value iteration with one new cvxpy LP (HiGHS) per state per sweep, "
            "implemented in the benchmark; teamgames runs `solve_correlated` with its defaults and "
            "certifies its interval.\n\n" + text + "\n")
    replace_section(SECTION, body, DOCS)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="small sizes, no docs update (a smoke run)")
    p.add_argument("--baseline-games", type=int, default=3, help="seeded 50-state games (default 3)")
    p.add_argument("--repeats", type=int, default=5, help="timed runs of our solver per game")
    p.add_argument("--large-seeds", type=int, default=3, help="10,000-state games (default 3)")
    p.add_argument("--no-docs", action="store_true", help="do not update docs/benchmarks.md")
    args = p.parse_args(argv)
    import cvxpy
    import scipy

    small_states, large_states = (10, 1000) if args.quick else (50, 10_000)
    print(f"[1/3] {small_states}-state games: teamgames vs the cvxpy-per-state baseline", flush=True)
    small = bench_small(args.baseline_games if not args.quick else 1, repeats=args.repeats,
                        n_states=small_states, tol=1e-8)
    print(f"[2/3] sparse {large_states}-state game", flush=True)
    large = bench_large(list(range(args.large_seeds if not args.quick else 1)), n_states=large_states,
                        tol=1e-8)
    print("[3/3] teamgames --help", flush=True)
    helpr = bench_help(7)
    res: dict[str, Any] = {
        "benchmark": "bench_correlated", "quick": args.quick,
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                    "numpy": np.__version__, "scipy": scipy.__version__, "cvxpy": cvxpy.__version__,
                    "loadavg_at_end": list(os.getloadavg())},
        "small": small, "large": large, "help": helpr,
    }
    res["floors"] = {
        f"speed-up >= {FLOOR_RATIO:.0f}x": small["ratio"] >= FLOOR_RATIO,
        f"10k-state solve < {FLOOR_LARGE_SECONDS:.0f} s": large["max_solve_seconds"] < FLOOR_LARGE_SECONDS,
        "10k-state peak RSS < 2 GiB": large["max_maxrss_bytes"] < FLOOR_LARGE_BYTES,
        f"--help < {FLOOR_HELP_SECONDS:.0f} s": helpr["median_seconds"] < FLOOR_HELP_SECONDS,
    }
    text = table(res)
    print()
    print(text)
    if not args.quick:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        RESULTS.write_text(json.dumps(res, indent=2) + "\n")
        print(f"\nwrote {RESULTS.relative_to(ROOT)}")
        if not args.no_docs:
            update_docs(text)
            print(f"updated {DOCS.relative_to(ROOT)} (section {SECTION!r})")
    return 0 if all(res["floors"].values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
