"""Where the time of a discounted pursuit solve goes, serially and on local workers (issue 19).

    python bench/bench_pursuit_phases.py --size 5 --jobs 1 2 --repeats 2

One JSON line per run: the whole solve, the lumping search, the quotient's improvement sweeps and
certified sweeps (from the solve's trace), the rest (the quotient built, the lifted policy
evaluated on the full game, the workers' start-up where it is not hidden behind the search),
the result's bounds and the 1-minute load average before and after.  Run the same command with
``PYTHONPATH`` pointing at another checkout for a baseline in the same session.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from fractions import Fraction
from typing import Any

import teamgames as tg
from teamgames.decentralized import Workers


def run(size: int, jobs: int, min_improve: int | None) -> dict[str, Any]:
    """One solve of pursuit ``size x size`` (two pursuers, gamma 9/10) and its phases."""
    game = tg.pursuit_game(size, size, pursuers=2, gamma=Fraction(9, 10))
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    if min_improve is None:
        res = tg.solve_decentralized(game, n_jobs=jobs)
    else:
        res = tg.solve_decentralized(game, workers=Workers(n_jobs=jobs, min_improve=min_improve))
    total = time.perf_counter() - t0
    improve = certify = previous = 0.0
    for row in res.info["trace"]:
        step, previous = row["seconds"] - previous, row["seconds"]
        if row["certified"]:
            certify += step
        else:
            improve += step
    lumping = res.info.get("lumping", {}).get("seconds", 0.0)
    quotient = res.info["trace"][-1]["seconds"] if res.info["trace"] else 0.0
    return {"size": size, "jobs": jobs, "min_improve": min_improve, "total": round(total, 2),
            "lumping": round(lumping, 2), "improve_sweeps": round(improve, 2),
            "certified_sweeps": round(certify, 2), "rest": round(total - lumping - quotient, 2),
            "status": str(res.status), "lower": res.lower, "upper": res.upper,
            "dispatched": res.info["workers"]["dispatched"], "load_before": round(load0, 2),
            "load_after": round(os.getloadavg()[0], 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=5)
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--min-improve", type=int, default=None, help="Workers.min_improve (default: its own)")
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    for _ in range(args.repeats):
        for jobs in args.jobs:
            print(json.dumps(run(args.size, jobs, args.min_improve)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
