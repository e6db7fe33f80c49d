"""Benchmark of the decentralized solver against SCIP, and the decentralized performance floors.

Run from the repository root (SCIP through PySCIPOpt, the ``bench`` extra)::

    python bench/bench_decentralized.py            # the full benchmark (hours on 2 cores)
    python bench/bench_decentralized.py --parts stages --sizes 2x3,3x3 --seeds 1 --scip-time-limit 30
    python bench/bench_decentralized.py --parts stochastic --states 200 --workers 2
    python bench/bench_decentralized.py --parts chain44 --chain-k 1,2

Every measurement is printed as a table and written to ``bench/results/bench_decentralized.json``
(``--output`` for another file); a full run (every part, size and state count, 3 seeds) also
replaces the "Decentralized solver" section of ``docs/benchmarks.md`` (``--docs`` forces it,
``--no-docs`` prevents it).  Our solver runs under its node limit (``--max-nodes``), never a wall
clock; SCIP has a time limit (``--scip-time-limit``, 300 s by default).

1. **Stage problems** ``max_{x_1..x_T} min_b sum_a prod_i x_i(a_i) Q(a, b)`` for (members x actions,
   the adversary with as many actions) 2x3, 2x4, 2x6, 2x8, 3x3, 3x4, 4x3, 5x2 and the
   heterogeneous team [2, 3, 4] with adversary 3; each with random U[0, 1] payoffs (``random``) and
   as the agreement game plus U[0, 0.1] noise (``agreement``: payoff 1 when all agents, the
   adversary included, play the same action).  Both solvers are asked for the absolute gap
   ``1e-7``: :func:`teamgames.solve_stage_decentralized` and SCIP on the polynomial program written
   directly (``max v`` subject to ``v <= sum_a Q(a, b) prod_i x_i(a_i)`` for every ``b`` and the
   simplices), single thread; SCIP's answer is re-evaluated exactly at its strategies (renormalized
   onto the simplices) so both lower bounds mean the same thing.  Medians over the seeds.
2. **The chain game** m = 3, n = 4, k = 5, gamma = 9/10: the whole certified decentralized solve
   (part ``chain``); and chain(4, 4, k) for k = 1..6 at gamma 1/2 and 9/10 (part ``chain44``,
   ``--chain-k`` for fewer), each checked against the closed-form E_dec.
3. **Stochastic games**: :func:`teamgames.random_game` with 200, 1,000 and 5,000 states (team [2, 3],
   adversary 3, 3 successors per row, gamma = 0.9), the whole certified solve at ``--tol`` (default
   ``1e-6``, the gap of the 1,000-state floor) serially and with ``--workers`` local processes
   (``n_jobs``), whose result must be identical.  The floors' runs::

       python bench/bench_decentralized.py --parts stochastic --states 1000 --seeds 3 --workers 1
       python bench/bench_decentralized.py --parts stochastic --states 5000 --seeds 3 --workers 2
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _docs import replace_section  # noqa: E402  (bench/ is the script's directory)

import teamgames as tg  # noqa: E402
from teamgames.decentralized import (  # noqa: E402
    solve_decentralized,
    solve_stage_decentralized,
    stage_value,
)
from teamgames.decentralized.stage import DEFAULT_MAX_NODES  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_decentralized.json"
PARTIAL = ROOT / "bench" / "results" / "bench_decentralized_partial.json"
DOCS = ROOT / "docs" / "benchmarks.md"
HEADING = "## Decentralized solver"
TOL = 1e-7


@dataclass(frozen=True)
class StageSize:
    """A stage shape: the members' action counts and the adversary's."""

    team: tuple[int, ...]
    adversary: int

    @property
    def label(self) -> str:
        if len(set(self.team)) == 1:
            return f"{len(self.team)}x{self.team[0]}"
        return "[" + ", ".join(map(str, self.team)) + f"] vs {self.adversary}"

    @property
    def key(self) -> str:
        return self.label if len(set(self.team)) == 1 else "h" + "".join(map(str, self.team))


SIZES = tuple(StageSize((m,) * n, m) for n, m in ((2, 3), (2, 4), (2, 6), (2, 8), (3, 3), (3, 4),
                                                   (4, 3), (5, 2))) + (StageSize((2, 3, 4), 3),)
KINDS = ("random", "agreement")
STATES = (200, 1000, 5000)
PARTS = ("stages", "chain", "chain44", "stochastic")
CHAIN44_K = (1, 2, 3, 4, 5, 6)
CHAIN44_GAMMAS = (Fraction(1, 2), Fraction(9, 10))
#: The issue's floors (benchmarks, not timed tests).
FLOOR_TWO_MEMBER_SPEEDUP = 20.0
FLOOR_AGREEMENT = {"3x3": 1.0, "2x8": 10.0, "3x4": 10.0, "4x3": 10.0}
FLOOR_1000_SECONDS = 60.0
FLOOR_1000_GAP = 1e-6
FLOOR_5000_SPEEDUP = 1.6
FLOOR_CHAIN44_SECONDS = 10.0


def stage_payoffs(size: StageSize, kind: str, seed: int) -> np.ndarray:
    """Seeded payoffs of shape ``team + (adversary,)``: U[0, 1], or agreement plus U[0, 0.1] noise."""
    rng = np.random.default_rng(seed)
    shape = size.team + (size.adversary,)
    if kind == "random":
        return rng.uniform(0.0, 1.0, size=shape)
    Q = rng.uniform(0.0, 0.1, size=shape)
    for a in range(min(shape)):
        Q[(a,) * len(shape)] += 1.0
    return Q


def scip_stage(Q: np.ndarray, *, abs_gap: float, time_limit: float, feastol: float = 1e-9
               ) -> dict[str, Any]:
    """Solve the stage problem with SCIP; every status is reported, never hidden."""
    from pyscipopt import Model, quicksum

    dims = Q.shape[:-1]
    B = Q.shape[-1]
    model = Model()
    model.hideOutput()
    x = [[model.addVar(lb=0.0, ub=1.0, name=f"x{i}_{a}") for a in range(m)] for i, m in enumerate(dims)]
    v = model.addVar(lb=float(Q.min()), ub=float(Q.max()), name="v")
    for xi in x:
        model.addCons(quicksum(xi) == 1)
    for b in range(B):
        terms = []
        for a in itertools.product(*[range(m) for m in dims]):
            mono = Q[a + (b,)]
            for i, ai in enumerate(a):
                mono = mono * x[i][ai]
            terms.append(mono)
        model.addCons(v <= quicksum(terms))
    model.setObjective(v, "maximize")
    model.setParam("limits/absgap", abs_gap)
    model.setParam("limits/gap", 0.0)
    model.setParam("limits/time", time_limit)
    model.setParam("parallel/maxnthreads", 1)
    # SCIP's default feasibility tolerance (1e-6) lets its incumbent's true value fall short of
    # its primal bound by more than the gap asked for; tighten it so its certified gap (dual
    # bound minus the exact value of its strategies) can reach the same level as ours
    model.setParam("numerics/feastol", feastol)
    t0 = time.perf_counter()
    model.optimize()
    seconds = time.perf_counter() - t0
    status = model.getStatus()
    out: dict[str, Any] = {"status": status, "seconds": seconds, "dual_bound": model.getDualbound(),
                           "primal_bound": None, "exact_lower": None, "certified_gap": None}
    if model.getNSols() > 0:
        sol = model.getBestSol()
        xs = []
        for xi in x:
            p = np.clip(np.array([model.getSolVal(sol, var) for var in xi]), 0.0, None)
            xs.append(p / p.sum())
        out["primal_bound"] = model.getPrimalbound()
        out["exact_lower"] = stage_value(Q, xs)
        out["certified_gap"] = out["dual_bound"] - out["exact_lower"]
    return out


def bench_stages(sizes: list[StageSize], kinds: list[str], seeds: list[int], scip_limit: float,
                 max_nodes: int | None) -> list[dict[str, Any]]:
    # the solver imports SciPy's optimizer on its first SLSQP polish; importing it here keeps that
    # one-off cost (~0.4 s) out of whichever stage happens to be solved first
    import scipy.optimize  # noqa: F401

    rows = []
    for size, kind, seed in itertools.product(sizes, kinds, seeds):
        Q = stage_payoffs(size, kind, seed)
        t0 = time.perf_counter()
        ours = solve_stage_decentralized(Q, tol=TOL, max_nodes=max_nodes)
        ours_s = time.perf_counter() - t0
        scip = scip_stage(Q, abs_gap=TOL, time_limit=scip_limit)
        rows.append({
            "size": size.label, "team": list(size.team), "adversary": size.adversary, "kind": kind,
            "seed": seed, "abs_gap": TOL, "ours_seconds": ours_s, "ours_status": str(ours.status),
            "ours_lower": ours.lower, "ours_upper": ours.upper, "ours_gap": ours.upper - ours.lower,
            "ours_nodes": ours.nodes, "scip": scip, "speedup": scip["seconds"] / ours_s,
            "values_agree": (scip["exact_lower"] is not None
                             and scip["exact_lower"] <= ours.upper + 1e-9
                             and ours.lower <= scip["dual_bound"] + 1e-9),
        })
        print(f"  {size.label} {kind} seed {seed}: ours {ours_s:.3f}s ({ours.status}, {ours.nodes} nodes, "
              f"gap {ours.upper - ours.lower:.2g}), SCIP {scip['seconds']:.2f}s ({scip['status']})", flush=True)
    return rows


def summarize_stages(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Medians over the seeds of each (size, kind)."""
    out = []
    for (label, kind), group in itertools.groupby(rows, key=lambda r: (r["size"], r["kind"])):
        g = list(group)
        out.append({
            "size": label, "kind": kind, "seeds": len(g), "team": g[0]["team"],
            "ours_median": statistics.median(r["ours_seconds"] for r in g),
            "scip_median": statistics.median(r["scip"]["seconds"] for r in g),
            "speedup_median": statistics.median(r["speedup"] for r in g),
            "ours_certified": sum(r["ours_status"] == "optimal" for r in g),
            "ours_max_gap": max(r["ours_gap"] for r in g),
            "scip_optimal": sum(r["scip"]["status"] == "optimal" for r in g),
            "agree": all(r["values_agree"] for r in g),
        })
    return out


def bench_chain(repeats: int) -> dict[str, Any]:
    game = tg.chain(3, 4, 5, Fraction(9, 10))
    q = Fraction(1, 27)
    closed = Fraction(9, 10) ** 4 * q**5 / (1 - (1 - q) * Fraction(9, 10)) ** 5
    times, res = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = solve_decentralized(game)
        times.append(time.perf_counter() - t0)
    assert res is not None
    return {"seconds": times, "median": statistics.median(times), "status": res.status,
            "lower": res.lower, "upper": res.upper, "exact": str(res.lower_exact), "closed_form": str(closed),
            "contains_closed_form": res.lower <= float(closed) <= res.upper}


def bench_chain44(ks: list[int], gammas: list[Fraction], max_nodes: int | None) -> list[dict[str, Any]]:
    """chain(4, 4, k): the whole certified decentralized solve, default tolerance, per (k, gamma)."""
    from teamgames.audit.closed_forms import chain_value

    rows = []
    for k, g in itertools.product(ks, gammas):
        game = tg.chain(4, 4, k, g)
        closed = chain_value(4, 4, k, g, equilibrium="decentralized")
        t0, c0 = time.perf_counter(), time.process_time()
        res = solve_decentralized(game, max_nodes=max_nodes)
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
        rows.append({"k": k, "gamma": str(g), "seconds": seconds, "cpu_seconds": cpu,
                     "status": str(res.status), "lower": res.lower, "upper": res.upper, "gap": res.gap,
                     "nodes": res.info["nodes"], "stage_solves": res.info["stage_solves"],
                     "closed_form": str(closed),
                     "contains_closed_form": res.lower <= float(closed) <= res.upper})
        print(f"  chain(4, 4, {k}) gamma {g}: {seconds:.1f}s ({cpu:.1f}s CPU), {res.status}, gap {res.gap:.2g}, "
              f"{res.info['nodes']} nodes, {res.info['stage_solves']} stage solves", flush=True)
    return rows


def bench_stochastic(states: list[int], seeds: list[int], workers: int, max_iter: int,
                     max_nodes: int | None, tol: float) -> list[dict[str, Any]]:
    rows = []
    for n, seed in itertools.product(states, seeds):
        game = tg.random_game(n, [2, 3], 3, gamma=0.9, successors=3, rng=seed)
        runs = {}
        for jobs in (1, workers) if workers > 1 else (1,):
            t0, c0 = time.perf_counter(), time.process_time()
            res = solve_decentralized(game, tol=tol, max_iter=max_iter, max_nodes=max_nodes, n_jobs=jobs)
            seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
            runs[jobs] = res
            rows.append({"states": n, "seed": seed, "jobs": jobs, "tol": tol, "seconds": seconds,
                         "parent_cpu_seconds": cpu, "stage_moved": res.info["stage_moved"],
                         "status": str(res.status), "lower": res.lower, "upper": res.upper,
                         "gap": res.gap, "max_state_gap": float(np.max(res.values_upper - res.values_lower)),
                         "sweeps": res.info["sweeps"], "stage_solves": res.info["stage_solves"],
                         "nodes": res.info["nodes"], "stage_status": res.info["stage_status"],
                         "dispatched": res.info["workers"]["dispatched"],
                         "identical_to_serial": (res.lower, res.upper, res.info["nodes"])
                         == (runs[1].lower, runs[1].upper, runs[1].info["nodes"])
                         and bool(np.array_equal(res.values_upper, runs[1].values_upper))})
            print(f"  {n} states seed {seed}, {jobs} job(s): {seconds:.1f}s ({cpu:.1f} CPU s in this process), "
                  f"{res.status}, gap {res.gap:.2g}, sweeps {res.info['sweeps']}, "
                  f"{res.info['stage_solves']} stage solves ({res.info['stage_moved']} moved certificates), "
                  f"{res.info['nodes']} nodes", flush=True)
    return rows


def _median_by(rows: list[dict[str, Any]], **match: Any) -> float | None:
    vals = [r["seconds"] for r in rows if all(r[k] == v for k, v in match.items())]
    return statistics.median(vals) if vals else None


def floors(summary: list[dict[str, Any]], stoch: list[dict[str, Any]], workers: int,
           chain44: list[dict[str, Any]] | None = None) -> list[tuple[str, str]]:
    """Each floor of the issue with ``met``, ``MISSED`` and the figure, or ``not run``."""
    out = []
    two = [s for s in summary if s["kind"] == "random" and s["size"] in ("2x3", "2x4", "2x6")]
    if two:
        worst = min(s["speedup_median"] for s in two)
        ok = worst >= FLOOR_TWO_MEMBER_SPEEDUP and all(s["ours_certified"] == s["seeds"] for s in two)
        out.append((f"two-member random stages >= {FLOOR_TWO_MEMBER_SPEEDUP:.0f}x SCIP",
                    f"{'met' if ok else 'MISSED'} (smallest median {worst:.1f}x)"))
    else:
        out.append((f"two-member random stages >= {FLOOR_TWO_MEMBER_SPEEDUP:.0f}x SCIP", "not run"))
    for label, limit in FLOOR_AGREEMENT.items():
        hit = [s for s in summary if s["kind"] == "agreement" and s["size"] == label]
        name = f"agreement {label} certified <= {limit:g} s"
        if not hit:
            out.append((name, "not run"))
            continue
        s = hit[0]
        ok = s["ours_median"] <= limit and s["ours_certified"] == s["seeds"]
        out.append((name, f"{'met' if ok else 'MISSED'} (median {s['ours_median']:.2f} s, "
                          f"{s['ours_certified']}/{s['seeds']} certified)"))
    name = f"chain(4, 4, k), k = 1..6, gamma 1/2 and 9/10: each certified <= {FLOOR_CHAIN44_SECONDS:g} s"
    if chain44:
        worst = max(r["seconds"] for r in chain44)
        ok = worst <= FLOOR_CHAIN44_SECONDS and all(r["status"] == "optimal" for r in chain44)
        full = len(chain44) == len(CHAIN44_K) * len(CHAIN44_GAMMAS)
        out.append((name, f"{'met' if ok else 'MISSED'}{'' if full else ' on the configurations run'} "
                          f"(slowest {worst:.1f} s, {sum(r['status'] == 'optimal' for r in chain44)}/"
                          f"{len(chain44)} certified)"))
    else:
        out.append((name, "not run"))
    k = [r for r in stoch if r["states"] == 1000 and r["jobs"] == 1]
    name = f"1,000 states certified (gap <= {FLOOR_1000_GAP:g}) <= {FLOOR_1000_SECONDS:.0f} s serial"
    if k:
        med = statistics.median(r["seconds"] for r in k)
        ok = med <= FLOOR_1000_SECONDS and all(r["status"] == "optimal" and r["max_state_gap"] <= FLOOR_1000_GAP
                                                for r in k)
        out.append((name, f"{'met' if ok else 'MISSED'} (median {med:.1f} s, statuses "
                          f"{sorted({r['status'] for r in k})})"))
    else:
        out.append((name, "not run"))
    serial, par = _median_by(stoch, states=5000, jobs=1), _median_by(stoch, states=5000, jobs=workers)
    name = f"5,000 states: {workers} workers >= {FLOOR_5000_SPEEDUP:g}x serial"
    if serial is None or par is None or workers == 1:
        out.append((name, "not run"))
    else:
        out.append((name, f"{'met' if serial / par >= FLOOR_5000_SPEEDUP else 'MISSED'} ({serial / par:.2f}x)"))
    return out


def render(rows: list[dict[str, Any]], chain: dict[str, Any] | None, stoch: list[dict[str, Any]],
           meta: dict[str, Any], chain44: list[dict[str, Any]] | None = None) -> str:
    lines = [
        f"Machine: {meta['cpus']} CPUs, {meta['platform']}, Python {meta['python']}, NumPy "
        f"{meta['numpy']}, PySCIPOpt {meta['pyscipopt']} (SCIP {meta['scip']}); run {meta['date']} "
        f"(1-minute load average {meta['load_before']:.1f} before, {meta['load_after']:.1f} after: "
        "the machine was shared). Command: `" + meta["command"] + "`.",
    ]
    summary = summarize_stages(rows)
    if summary:
        lines += [
            "",
            f"Stage problems, absolute gap {TOL:g} for both solvers (ours under its node limit of "
            f"{meta['max_nodes']}, SCIP single thread with a {meta['scip_time_limit']:g} s limit, its "
            "strategies re-evaluated exactly); medians over the seeds:",
            "",
            "| stage | payoffs | seeds | teamgames (s) | certified | largest gap | SCIP (s) | SCIP optimal | "
            "speed-up | bounds agree |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
        ]
        for s in summary:
            lines.append(
                f"| {s['size']} | {s['kind']} | {s['seeds']} | {s['ours_median']:.3f} | "
                f"{s['ours_certified']}/{s['seeds']} | {s['ours_max_gap']:.1e} | {s['scip_median']:.2f} | "
                f"{s['scip_optimal']}/{s['seeds']} | {s['speedup_median']:.1f}x | {'yes' if s['agree'] else 'NO'} |")
        lines += ["", "Where SCIP stopped at its time limit the speed-up is a lower bound."]
    if chain is not None:
        lines += ["",
                  f"Chain m=3, n=4, k=5, gamma=9/10 (`solve_decentralized`, default tol 1e-7): median "
                  f"{chain['median']:.2f} s over {len(chain['seconds'])} runs, status {chain['status']}, "
                  f"interval [{chain['lower']:.12g}, {chain['upper']:.12g}], exact {chain['exact']} "
                  f"(closed form {chain['closed_form']})."]
    if chain44:
        lines += ["",
                  "chain(4, 4, k) (3 members x 4 actions, `solve_decentralized` with its defaults: tol 1e-7, "
                  f"node limit {meta['max_nodes']} per stage):",
                  "",
                  "| k | gamma | seconds | CPU s | status | lower | upper | nodes | stage solves | "
                  "contains closed-form E_dec |",
                  "|---:|---|---:|---:|---|---:|---:|---:|---:|---|"]
        for r in chain44:
            lines.append(f"| {r['k']} | {r['gamma']} | {r['seconds']:.1f} | {r['cpu_seconds']:.1f} | {r['status']} | "
                         f"{r['lower']:.10g} | {r['upper']:.10g} | {r['nodes']} | {r['stage_solves']} | "
                         f"{'yes' if r['contains_closed_form'] else 'NO'} |")
    if stoch:
        lines += ["",
                  "Random sparse games (team [2, 3], adversary 3, 3 successors, gamma 0.9), "
                  f"`solve_decentralized(tol={meta['tol']:g}, max_iter={meta['max_iter']})`:",
                  "",
                  "| states | seed | jobs | seconds | status | gap | sweeps (improve, certify) | stage solves | "
                  "nodes | same as serial |",
                  "|---:|---:|---:|---:|---|---:|---|---:|---:|---|"]
        for r in stoch:
            sw = r["sweeps"]
            lines.append(f"| {r['states']} | {r['seed']} | {r['jobs']} | {r['seconds']:.1f} | {r['status']} | "
                         f"{r['gap']:.2g} | {sw['improve']}, {sw['certify']} | {r['stage_solves']} | "
                         f"{r['nodes']} | {'yes' if r['identical_to_serial'] else 'NO'} |")
    lines += ["", "Floors (issue 10):", ""]
    lines += [f"- {name}: {verdict}" for name, verdict in floors(summary, stoch, meta["workers"], chain44)]
    return "\n".join(lines)


def write_docs_section(text: str) -> None:
    """Replace (or append) the section of ``docs/benchmarks.md`` that this benchmark owns."""
    intro = (f"{HEADING}\n\nProduced by `python bench/bench_decentralized.py` (JSON: "
             "`bench/results/bench_decentralized.json`), teamgames and SCIP on the same stage "
             "problems in the same run.\n\n")
    replace_section(HEADING, intro + text + "\n", DOCS)


def _csv(kind: Any, choices: tuple[Any, ...]):  # noqa: ANN202 - an argparse type
    def parse(text: str) -> list[Any]:
        items = [t.strip() for t in text.split(",") if t.strip()]
        names = {str(c): c for c in choices}
        bad = [t for t in items if t not in names]
        if bad or not items:
            raise argparse.ArgumentTypeError(f"{bad or text!r}: choose from {', '.join(names)}")
        return [names[t] for t in items]
    parse.__name__ = kind
    return parse


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    size_keys = tuple(s.key for s in SIZES)
    ap.add_argument("--parts", type=_csv("parts", PARTS), default=list(PARTS),
                    help=f"comma-separated parts to run (default: all of {', '.join(PARTS)})")
    ap.add_argument("--sizes", type=_csv("sizes", size_keys), default=list(size_keys),
                    help=f"stage sizes (default: all of {', '.join(size_keys)})")
    ap.add_argument("--kinds", type=_csv("kinds", KINDS), default=list(KINDS),
                    help="stage payoffs: random, agreement (default: both)")
    ap.add_argument("--states", type=_csv("states", tuple(str(n) for n in STATES)),
                    default=[str(n) for n in STATES], help="stochastic game sizes (default: 200,1000,5000)")
    ap.add_argument("--chain-k", type=_csv("chain-k", tuple(str(k) for k in CHAIN44_K)),
                    default=[str(k) for k in CHAIN44_K], help="chain(4, 4, k) sizes (default: 1..6)")
    ap.add_argument("--seeds", type=int, default=3, help="instances per configuration (default 3)")
    ap.add_argument("--workers", type=int, default=2, help="local processes of the parallel run (default 2)")
    ap.add_argument("--scip-time-limit", type=float, default=300.0, help="seconds per SCIP solve (default 300)")
    ap.add_argument("--max-nodes", type=int, default=DEFAULT_MAX_NODES,
                    help=f"our node limit per stage solve (default {DEFAULT_MAX_NODES})")
    ap.add_argument("--max-iter", type=int, default=100, help="policy-iteration sweeps (default 100)")
    ap.add_argument("--tol", type=float, default=FLOOR_1000_GAP,
                    help=f"tol of the stochastic solves (default {FLOOR_1000_GAP:g}, the gap of the 1,000-state floor)")
    ap.add_argument("--output", type=Path, default=None,
                    help=f"the JSON file (default: {RESULTS.relative_to(ROOT)} after a full run, "
                         f"{PARTIAL.relative_to(ROOT)} after a reduced one)")
    ap.add_argument("--docs", action=argparse.BooleanOptionalAction, default=None,
                    help="write the docs section (default: only after a full run)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    import pyscipopt

    seeds = list(range(args.seeds))
    sizes = [s for s in SIZES if s.key in args.sizes]
    load_before = os.getloadavg()[0]
    rows: list[dict[str, Any]] = []
    chain = None
    stoch: list[dict[str, Any]] = []
    if "stages" in args.parts:
        print("stage problems (teamgames vs SCIP):", flush=True)
        rows = bench_stages(sizes, args.kinds, seeds, args.scip_time_limit, args.max_nodes)
    if "chain" in args.parts:
        print("chain m=3 n=4 k=5:", flush=True)
        chain = bench_chain(3)
    chain44: list[dict[str, Any]] = []
    if "chain44" in args.parts:
        print("chain(4, 4, k):", flush=True)
        chain44 = bench_chain44([int(k) for k in args.chain_k], list(CHAIN44_GAMMAS), args.max_nodes)
    if "stochastic" in args.parts:
        print("stochastic games:", flush=True)
        stoch = bench_stochastic([int(n) for n in args.states], seeds, args.workers, args.max_iter,
                                 args.max_nodes, args.tol)
    meta = {
        "cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
        "numpy": np.__version__, "pyscipopt": pyscipopt.__version__,
        "scip": str(pyscipopt.Model().version()),
        "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        "load_before": load_before, "load_after": os.getloadavg()[0],
        "command": "python bench/bench_decentralized.py" + "".join(f" {a}" for a in (argv or sys.argv[1:])),
        "scip_time_limit": args.scip_time_limit, "max_nodes": args.max_nodes, "max_iter": args.max_iter,
        "tol": args.tol,
        "workers": args.workers, "seeds": seeds,
    }
    text = render(rows, chain, stoch, meta, chain44)
    print()
    print(text)
    full = (set(args.parts) == set(PARTS) and len(sizes) == len(SIZES) and set(args.kinds) == set(KINDS)
            and len(args.states) == len(STATES) and args.seeds >= 3 and len(args.chain_k) == len(CHAIN44_K))
    output = args.output if args.output is not None else RESULTS if full else PARTIAL
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(json.dumps({"meta": meta, "tol": TOL, "stages": rows,
                                       "stage_summary": summarize_stages(rows), "chain": chain,
                                       "chain44": chain44,
                                       "stochastic": stoch}, indent=2, default=str) + "\n")
    if args.docs or (args.docs is None and full):
        write_docs_section(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
