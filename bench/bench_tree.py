"""Benchmarks of the tree model: import speed, and TMECom / TMECor on the standard team benchmarks.

Cases (the floors of the issue "Games where members see only their own information (I)"):

* **import**: tree nodes per second of :func:`teamgames.openspiel_tree.import_openspiel_tree`, wall
  clock and process CPU time (the machine is shared: the CPU rate is what a quiet machine gets);
* **Kuhn poker, 3 players**, each seat as the adversary: TMECom and TMECor certified, seconds
  including the import (floor: each <= 10 s, width <= 1e-9);
* **goofspiel, 3 players, imp_info=True**, 3 and 4 cards: both values;
* **Leduc poker, 3 players**: TMECor within ``--leduc-seconds`` (default 600): the best certified
  interval reached and the reason it stopped; TMECom too;
* **cross-check, goofspiel 3 players imp_info=False 4 cards**: TMECom = TMECor = the stochastic
  model's E_cor, all three exact (the 3-card check is a test; this one is too slow for the suite).

On Leduc TMECor starts from the TMECom solve's adversary plan (``solve_correlated(start_plan=...)``),
so its time does not include a second TMECom LP; elsewhere TMECor solves TMECom itself, whose own
certified upper bound is tighter than the float margin of a recomputed bound on a big tree.

Usage::

    python bench/bench_tree.py                    # everything
    python bench/bench_tree.py --skip-leduc       # without Leduc (minutes)
    python bench/bench_tree.py --leduc-seconds 120
    python bench/bench_tree.py --only-crosscheck  # the perfect-information cross-check only
    python bench/bench_tree.py --only-leduc

Prints a table and writes ``bench/results/bench_tree.json`` (with the 1-minute load average at the
start and end of each case).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import warnings
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from teamgames.commands._common import format_table  # noqa: E402
from teamgames.errors import NotCertifiedError, SolverError  # noqa: E402
from teamgames.openspiel_tree import ImportStats, import_openspiel_tree  # noqa: E402
from teamgames.tree.communication import solve_communication  # noqa: E402
from teamgames.tree.correlated import solve_correlated  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_tree.json"


def _load() -> float:
    return os.getloadavg()[0]


def _solve(which: str, tree: Any, *, time_limit: float | None, start_plan: Any = None
           ) -> tuple[dict[str, Any], Any]:
    """One certified solve, or its failure, as a row of the JSON output (and the result)."""
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            if which == "TMECor":
                res = solve_correlated(tree, tol=1e-9, time_limit=time_limit, start_plan=start_plan)
            else:
                res = solve_communication(tree, tol=1e-9)
    except (NotCertifiedError, SolverError) as exc:
        return {"value": which, "status": "failed", "reason": str(exc)[:200],
                "seconds": time.perf_counter() - start}, None
    return {"value": which, "lower": res.lower, "upper": res.upper, "width": res.gap,
            "status": str(res.status), "exact": None if res.exact is None else str(res.exact),
            "iterations": res.iterations, "seconds": time.perf_counter() - start,
            "reason": res.info.get("stop"), "upper_from": res.info.get("upper_from")}, res


def _case(spec: str, team: list[int], adversary: int, *, values: tuple[str, ...],
          time_limit: float | None, start_from_com: bool = False) -> dict[str, Any]:
    load0 = _load()
    stats = ImportStats()
    cpu0, t0 = time.process_time(), time.perf_counter()
    tree = import_openspiel_tree(spec, team=team, adversary=adversary, stats=stats)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    out: dict[str, Any] = {"game": spec, "team": team, "adversary": adversary, "nodes": tree.n_nodes,
                           "infosets": tree.n_infosets, "import_seconds": wall, "import_cpu_seconds": cpu,
                           "nodes_per_second": tree.n_nodes / wall, "nodes_per_cpu_second": tree.n_nodes / cpu,
                           "load_start": load0, "solves": []}
    plan = None
    for v in values:
        row, res = _solve(v, tree, time_limit=time_limit, start_plan=plan)
        if v == "TMECom" and res is not None and start_from_com:
            plan = res.adversary_plan
        row["seconds_with_import"] = row["seconds"] + wall
        out["solves"].append(row)
    out["load_end"] = _load()
    print(f"{spec} adversary {adversary}: {tree.n_nodes} nodes, import {wall:.1f} s, "
          + "; ".join(f"{r['value']} {r['status']} {r.get('lower')}..{r.get('upper')}" for r in out["solves"]),
          file=sys.stderr, flush=True)
    return out


def _crosscheck(cards: int) -> dict[str, Any]:
    """goofspiel imp_info=False imported both ways: TMECom = TMECor = E_cor, each exact."""
    from teamgames.correlated import solve_correlated as solve_stochastic
    from teamgames.openspiel import from_openspiel

    spec = f"goofspiel(players=3,imp_info=False,num_cards={cards})"
    out: dict[str, Any] = {"game": spec, "load_start": _load()}
    t0 = time.perf_counter()
    e_cor = solve_stochastic(from_openspiel(spec, team=[0, 1], adversary=2), exact=True).exact
    t1 = time.perf_counter()
    tree = import_openspiel_tree(spec, team=[0, 1], adversary=2)
    t2 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        com = solve_communication(tree, exact=True)
        t3 = time.perf_counter()
        cor = solve_correlated(tree, exact=True)
    t4 = time.perf_counter()
    out.update(nodes=tree.n_nodes, e_cor=str(e_cor), tmecom=str(com.exact), tmecor=str(cor.exact),
               equal=e_cor is not None and com.exact == cor.exact == e_cor,
               seconds={"stochastic": t1 - t0, "import": t2 - t1, "TMECom": t3 - t2, "TMECor": t4 - t3,
                        "total": t4 - t0}, load_end=_load())
    print(f"cross-check {spec}: E_cor {e_cor}, TMECom {com.exact}, TMECor {cor.exact}, "
          f"{t4 - t0:.1f} s", file=sys.stderr, flush=True)
    return out


def _rows(cases: list[dict[str, Any]]) -> list[list[str]]:
    rows = []
    for c in cases:
        who = f"adv {c['adversary']}"
        for s in c["solves"]:
            if s["status"] == "failed":
                shown = f"failed: {s['reason'][:40]}"
                width = "-"
            else:
                shown = f"[{s['lower']:.9g}, {s['upper']:.9g}]"
                width = f"{s['width']:.2g}"
            rows.append([c["game"].replace("(players=3", "(3p").replace(",imp_info=True", ",imp"),
                         who, s["value"], shown, width, s["status"], f"{s['seconds_with_import']:.1f}"])
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-leduc", action="store_true")
    ap.add_argument("--skip-goofspiel4", action="store_true")
    ap.add_argument("--leduc-seconds", type=float, default=600.0)
    ap.add_argument("--skip-crosscheck", action="store_true")
    ap.add_argument("--only-crosscheck", action="store_true")
    ap.add_argument("--only-leduc", action="store_true")
    ap.add_argument("--output", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    only = args.only_crosscheck or args.only_leduc
    checks = [] if args.skip_crosscheck or args.only_leduc else [_crosscheck(4)]
    cases = []
    for adv in (() if only else (0, 1, 2)):
        team = [p for p in range(3) if p != adv]
        cases.append(_case("kuhn_poker(players=3)", team, adv, values=("TMECom", "TMECor"), time_limit=None))
    for cards in (() if only else (3, 4)):
        if cards == 4 and args.skip_goofspiel4:
            continue
        cases.append(_case(f"goofspiel(players=3,imp_info=True,num_cards={cards})", [0, 1], 2,
                           values=("TMECom", "TMECor"), time_limit=None))  # certified without a clock
    if not (args.skip_leduc or args.only_crosscheck):
        cases.append(_case("leduc_poker(players=3)", [0, 1], 2, values=("TMECom", "TMECor"),
                           time_limit=args.leduc_seconds, start_from_com=True))
    for ch in checks:
        secs = ch["seconds"]
        print(f"cross-check {ch['game']} ({ch['nodes']} tree nodes, load {ch['load_start']:.1f}): "
              f"{'equal' if ch['equal'] else 'DIFFERENT'}: E_cor {ch['e_cor']}, TMECom {ch['tmecom']}, "
              f"TMECor {ch['tmecor']}")
        print(f"  seconds: stochastic {secs['stochastic']:.1f}, import {secs['import']:.1f}, TMECom "
              f"{secs['TMECom']:.1f}, TMECor {secs['TMECor']:.1f}, total {secs['total']:.1f}")
        print()
    loads = ", ".join(f"{c['load_start']:.1f}" for c in cases)
    print(f"load average (1 min) at the start of each case: {loads}")
    print()
    print(format_table([[c["game"], str(c["nodes"]), f"{c['import_seconds']:.2f}",
                         f"{c['nodes_per_second']:.0f}", f"{c['nodes_per_cpu_second']:.0f}"] for c in cases],
                       header=["import", "nodes", "seconds", "nodes/s (wall)", "nodes/s (CPU)"]))
    print()
    print(format_table(_rows(cases), header=["game", "seat", "value", "certified interval", "width",
                                             "status", "s (+import)"]))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps({"command": "python bench/bench_tree.py " + " ".join(argv or sys.argv[1:]),
                                       "python": platform.python_version(), "cpus": os.cpu_count(),
                                       "cases": cases, "crosschecks": checks}, indent=2) + "\n")
    print(f"\nwrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
