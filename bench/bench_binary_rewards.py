"""Outer convergence of the decentralized solver on {0, 1}-reward games at gamma = 0.99.

Run from the repository root::

    python bench/bench_binary_rewards.py            # seeds 0..4

Each game is ``teamgames.random_game(8, [3, 3], 3, gamma=0.99, rng=seed)`` with its rewards cut to
``{0, 1}`` at 1/2 (a team of two members with three actions each, adversary 3, dense transitions),
solved by :func:`teamgames.decentralized.solve_decentralized` with its default settings (tol 1e-7,
at most 100 policy-iteration sweeps, no time limit).  Slow mixing (gamma near 1, mixed stage
optima) is what makes plain policy iteration stall here; the floor of the issue is a certified
solve in 10 s with default settings.  Prints a table and writes
``bench/results/bench_binary_rewards.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import teamgames as tg  # noqa: E402
from teamgames.decentralized import solve_decentralized  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_binary_rewards.json"
FLOOR_SECONDS = 10.0


def binary_game(seed: int) -> tg.TeamGame:
    """The random 8-state game of ``seed`` with rewards cut to {0, 1}."""
    g = tg.random_game(8, [3, 3], 3, gamma=0.99, rng=seed)
    shape = (g.n_states, *g.team_actions, g.adversary_actions)
    reward = (g.reward_matrix > 0.5).astype(float).reshape(shape)
    transition = g.transition_matrix.toarray().reshape(*shape, g.n_states)
    return tg.TeamGame.from_arrays(reward=reward, transition=transition, discount=0.99,
                                   name=f"binary-rewards-{seed}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="games 0..N-1 (default 5)")
    args = ap.parse_args(argv)
    rows = []
    for seed in range(args.seeds):
        game = binary_game(seed)
        t, c = time.perf_counter(), time.process_time()
        res = solve_decentralized(game)
        rows.append({"seed": seed, "seconds": time.perf_counter() - t, "cpu_seconds": time.process_time() - c,
                     "status": str(res.status), "lower": res.lower, "upper": res.upper, "gap": res.gap,
                     "sweeps": res.info["sweeps"], "stage_solves": res.info["stage_solves"]})
    print("| seed | seconds | CPU s | status | gap | sweeps (improve, certify) | stage solves |")
    print("|---:|---:|---:|---|---:|---|---:|")
    for r in rows:
        print(f"| {r['seed']} | {r['seconds']:.2f} | {r['cpu_seconds']:.2f} | {r['status']} | {r['gap']:.1e} | "
              f"{r['sweeps']['improve']}, {r['sweeps']['certify']} | {r['stage_solves']} |")
    worst = max(r["seconds"] for r in rows)
    met = worst <= FLOOR_SECONDS and all(r["status"] == "optimal" for r in rows)
    print(f"\nfloor: certified with default settings <= {FLOOR_SECONDS:g} s: {'met' if met else 'MISSED'} "
          f"(median {statistics.median(r['seconds'] for r in rows):.2f} s, slowest {worst:.2f} s)")
    meta = {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
            "numpy": np.__version__, "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
            "load": os.getloadavg()[0]}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"meta": meta, "rows": rows, "floor_met": met}, indent=2) + "\n")
    print(f"wrote {RESULTS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
