"""Where the gap of the agreement + noise 2 x m stages stays open: a measurement, not a solver.

Run from the repository root::

    python bench/bench_two_member_gap.py                    # 2x8, seeds 0-2, 60 s per search
    python bench/bench_two_member_gap.py --cap 20 --seeds 1 # a shorter look
    python bench/bench_two_member_gap.py --cap 10 --top 0 --starts 1 --out \
        bench/results/bench_two_member_cluster_session5.json   # only the cluster around the incumbent
    python bench/bench_two_member_gap.py --seeds 1 --cap 600 --slices 10 30 60 120 240 480 --general-only \
        --out bench/results/bench_two_member_gap_long_session5.json   # the long run of seed 0

For each stage ``bench_two_member.stage("agreement+noise", m, seed)`` (payoffs normalized to
``[0, 1]`` as the solvers do; every gap below is mapped back to payoff units by the range) it records

* the trajectory of the general search (``method="general"``: McCormick/RLT boxes over both members,
  :mod:`teamgames.decentralized.search`) and of the two-member search (simplices of one member with an
  exact LP in the other, :mod:`teamgames.decentralized.two_member`): nodes, nodes per second, open
  nodes and the gap ``max(open, closed bounds) - incumbent`` at 5, 10, 30 and 60 s;
* whether the incumbent is optimal as far as sampling can tell: the best of ``--starts`` random
  multistart local searches (alternating exact best responses and SLSQP, :class:`..primal.Primal`);
* the open boxes of the general search at the cap: how far their bounds are above the incumbent,
  how far they lie from it (L1 distance from the incumbent to the box), their edge lengths, and, for
  the ``--top`` boxes of largest bound, each bound that could close them -- the McCormick LP on the
  box, the vertex game on the box (the convex hull of the box's joint play,
  :class:`..relaxations.VertexRelaxation`), the local bound around the incumbent
  (:class:`..local.IncumbentBound`) and the vertex game after optimality-based tightening against
  the incumbent -- beside a sampled lower estimate of the box's true maximum (alternating box-restricted
  best-response LPs from random points of the box);
* the cluster around the incumbent: the local bound and the McCormick LP on the boxes
  ``incumbent +- r`` (clipped to ``[0, 1]``), ``r`` in ``CLUSTER_RADII``;
* branching on those boxes: the larger child bound of the search's own split
  (:meth:`..search.BranchAndBound._choice`) against the best split at the midpoint of any one edge
  (strong branching over all ``2 m`` coordinates, two LPs each).

Results go to ``bench/results/bench_two_member_gap_session5.json`` (``--out`` to change).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import linprog

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bench_two_member import stage  # noqa: E402

from teamgames.decentralized import stage as stage_mod  # noqa: E402
from teamgames.decentralized.lp import LPKernel  # noqa: E402
from teamgames.decentralized.primal import Primal  # noqa: E402
from teamgames.decentralized.relaxations import VertexRelaxation, make_relaxation  # noqa: E402
from teamgames.decentralized.symmetry import symmetry_orders  # noqa: E402
from teamgames.decentralized.tightening import propagate  # noqa: E402
from teamgames.decentralized.two_member.bounds import RegionBounds  # noqa: E402
from teamgames.decentralized.two_member.search import RegionSearch  # noqa: E402

OUT = ROOT / "bench" / "results" / "bench_two_member_gap_session5.json"
TOL = 1e-7
SLICES = (5.0, 10.0, 30.0, 60.0)
CLUSTER_RADII = (1e-4, 1e-3, 1e-2)


def _slices(cap: float, slices: tuple[float, ...] = SLICES) -> list[float]:
    return [t for t in slices if t < cap] + [cap]


def general_trace(Qn: np.ndarray, scale: float, cap: float, slices: tuple[float, ...] = SLICES
                  ) -> tuple[dict[str, Any], Any, Primal]:
    """The general search on ``Qn`` (as :func:`..stage._solve_normalized` opens it), in time slices."""
    m1, m2 = Qn.shape[:2]
    t0 = time.perf_counter()
    lp = LPKernel()
    relax = make_relaxation(Qn, symmetry_orders(Qn))
    primal = Primal(Qn)
    stage_mod._primal_starts(primal, (m1, m2), None)
    search = stage_mod._root(relax, lp, primal, TOL / scale, starts=6, gen=np.random.default_rng(0),
                             deadline=t0 + cap)
    trace = []
    for t in _slices(cap, slices):
        status = search.run(deadline=t0 + t, max_nodes=None)
        el = time.perf_counter() - t0
        gap = max(search.open_max(), search.pruned_max) - primal.best_value
        trace.append({"seconds": el, "nodes": int(search.nodes), "open": len(search.heap),
                      "gap": max(gap, 0.0) * scale, "status": str(status)})
        if status == "optimal":
            break
    out = {"relaxation": relax.name, "trace": trace, "incumbent": primal.best_value * scale,
           "nodes_per_second": trace[-1]["nodes"] / trace[-1]["seconds"],
           "local_closes": int(search.local.closes), "tightened": int(search.tightened),
           "local_window": float(search.local.window(primal.best, search.prune_level())),
           "x": [float(v) for v in primal.best[0]], "y": [float(v) for v in primal.best[1]]}
    return out, search, primal


def two_member_trace(Qn: np.ndarray, scale: float, cap: float) -> dict[str, Any]:
    """The two-member search on ``Qn`` in time slices (regions and LPs per second)."""
    t0 = time.perf_counter()
    bounds = RegionBounds(Qn)
    search = RegionSearch(bounds, target=0.5 * TOL / scale, max_nodes=None, deadline=t0 + cap)
    search.start([])
    trace = []
    for t in _slices(cap):
        search.deadline = t0 + t
        status = search.run()
        el = time.perf_counter() - t0
        trace.append({"seconds": el, "nodes": int(search.nodes), "lps": int(bounds.lps),
                      "open": len(search.heap), "gap": (search.upper() - search.best_value) * scale,
                      "status": str(status)})
        if status == "optimal":
            break
    last = trace[-1]
    diam = [max(float(np.abs(R.V[i] - R.V[j]).sum()) for i in range(len(R.V)) for j in range(i))
            for _, _, _, R, _ in search.heap[:200]]
    return {"trace": trace, "incumbent": search.best_value * scale,
            "nodes_per_second": last["nodes"] / last["seconds"],
            "lps_per_second": last["lps"] / last["seconds"], "local_closes": int(bounds.local_closes),
            "open_region_diameter_median": statistics.median(diam) if diam else None}


def multistart(Q: np.ndarray, starts: int, seed: int) -> float:
    """The best value of ``starts`` random local searches (with one polish at the end)."""
    m1, m2 = Q.shape[:2]
    primal = Primal(Q)
    rng = np.random.default_rng(1000 + seed)
    for k in range(starts):
        alpha = (1.0, 0.3, 3.0)[k % 3]
        primal.local_search([rng.dirichlet(np.full(m1, alpha)), rng.dirichlet(np.full(m2, alpha))])
    primal.polish(primal.best)
    return float(primal.best_value)


def _box_response(Qn: np.ndarray, other: np.ndarray, lo: np.ndarray, up: np.ndarray, member: int
                  ) -> tuple[float, np.ndarray]:
    """``max_{z in box, simplex} min_b`` of the payoff with the other member fixed (an LP)."""
    R = np.einsum("b,abc->ac", other, Qn) if member == 0 else np.einsum("a,abc->bc", other, Qn)
    n, B = R.shape
    A = np.hstack([-R.T, np.ones((B, 1))])
    res = linprog(np.r_[np.zeros(n), -1.0], A_ub=A, b_ub=np.zeros(B), A_eq=np.r_[np.ones(n), 0.0][None],
                  b_eq=[1.0], bounds=[*zip(lo, up, strict=True), (None, None)], method="highs")
    if res.status != 0:
        return -math.inf, other
    return float(-res.fun), np.asarray(res.x[:n])


def sampled_box_max(Qn: np.ndarray, lows: list[np.ndarray], ups: list[np.ndarray], vertex: VertexRelaxation,
                    rng: np.random.Generator, starts: int = 6, rounds: int = 4) -> float:
    """A lower estimate of the box's maximum: alternating box-restricted best responses."""
    Vx, Vy = (vertex.vertices(lo, up) for lo, up in zip(lows, ups, strict=True))
    best = -math.inf
    for _ in range(starts):
        x = rng.dirichlet(np.full(len(Vx), 0.5)) @ Vx
        y = rng.dirichlet(np.full(len(Vy), 0.5)) @ Vy
        for _ in range(rounds):
            v, y = _box_response(Qn, x, lows[1], ups[1], 1)
            best = max(best, v)
            v, x = _box_response(Qn, y, lows[0], ups[0], 0)
            best = max(best, v)
    return best


def _child_bounds(search: Any, lp: LPKernel, n: Any, i: int, a: int, cut: float) -> float:
    """The larger relaxation bound of the two children of ``n`` split at ``x_i(a) = cut``."""
    out = -math.inf
    for side in (0, 1):
        lo = [v.copy() for v in n.lows]
        up = [v.copy() for v in n.ups]
        (up if side == 0 else lo)[i][a] = cut
        if propagate(lo, up, search.relax.orders):
            res = search.relax.bound_box(lp, lo, up, None, -math.inf)
            out = max(out, math.inf if res is None else min(res.bound, n.bound))
    return out


def branching(search: Any, n: Any, lp: LPKernel) -> dict[str, float]:
    """The search's own split of ``n`` against the best midpoint split of a single edge."""
    i, a, cut = search._choice(n.joint, n.lows, n.ups)
    own = _child_bounds(search, lp, n, i, a, cut)
    best = min((_child_bounds(search, lp, n, k, c, 0.5 * (n.lows[k][c] + n.ups[k][c]))
                for k in range(len(n.lows)) for c in range(n.lows[k].size)
                if n.ups[k][c] - n.lows[k][c] > 1e-6), default=math.inf)
    return {"own_split": own, "best_midpoint_split": best}


def cluster(search: Any, primal: Primal, scale: float) -> list[dict[str, float]]:
    """The local bound and the McCormick LP on the boxes ``incumbent +- r``, above the incumbent."""
    inc, lp, out = primal.best_value, LPKernel(), []
    for r in CLUSTER_RADII:
        lo = [np.clip(v - r, 0.0, 1.0) for v in primal.best]
        up = [np.clip(v + r, 0.0, 1.0) for v in primal.best]
        mc = search.relax.bound_box(lp, lo, up, None, -math.inf)
        out.append({"radius": r, "local": (search.local.bound(primal.best, lo, up) - inc) * scale,
                    "relaxation": math.inf if mc is None else (mc.bound - inc) * scale})
    return out


def open_boxes(Qn: np.ndarray, scale: float, search: Any, primal: Primal, top: int,
               rng: np.random.Generator) -> dict[str, Any]:
    """Statistics of the general search's open boxes and the bounds on its ``top`` largest."""
    inc = primal.best_value
    nodes = sorted((h[2] for h in search.heap), key=lambda n: -n.bound)
    if not nodes:
        return {"open": 0}

    def dist(n: Any) -> float:
        return sum(float(np.maximum(0.0, np.maximum(lo - c, c - up)).sum())
                   for c, lo, up in zip(primal.best, n.lows, n.ups, strict=True))

    def q(v: list[float]) -> list[float]:
        return [float(t) for t in np.quantile(v, [0.0, 0.5, 0.9, 1.0])]

    out: dict[str, Any] = {
        "open": len(nodes), "bound_minus_incumbent_q0_50_90_100": q([(n.bound - inc) * scale for n in nodes]),
        "l1_distance_to_incumbent_q0_50_90_100": q([dist(n) for n in nodes]),
        "edge_sum_x_q0_50_90_100": q([float((n.ups[0] - n.lows[0]).sum()) for n in nodes]),
        "edge_sum_y_q0_50_90_100": q([float((n.ups[1] - n.lows[1]).sum()) for n in nodes]),
        "holding_incumbent": sum(dist(n) == 0.0 for n in nodes)}
    vertex = VertexRelaxation(Qn)
    lp = LPKernel()
    mcc = make_relaxation(Qn)
    rows = []
    for n in nodes[:top]:
        vg = vertex.bound_box(lp, n.lows, n.ups, None, -math.inf)
        mc = mcc.bound_box(lp, n.lows, n.ups, None, -math.inf)
        tight = vertex.tighten(lp, n.lows, n.ups, inc)
        tb = -math.inf if tight.empty else vertex.bound_box(lp, tight.lows, tight.ups, None, -math.inf).bound
        shrink = sum(float((u - lo).sum()) for lo, u in zip(tight.lows, tight.ups, strict=True)) / sum(
            float((u - lo).sum()) for lo, u in zip(n.lows, n.ups, strict=True))
        rows.append({k: (v - inc) * scale if k != "obbt_edge_ratio" else v for k, v in {
            "node_bound": n.bound, "mccormick": mc.bound if mc is not None else math.inf,
            "vertex_game": vg.bound if vg is not None else math.inf,
            "local": search.local.bound(primal.best, n.lows, n.ups),
            "vertex_game_after_obbt": tb, "obbt_edge_ratio": shrink,
            "sampled_max": sampled_box_max(Qn, n.lows, n.ups, vertex, rng),
            **branching(search, n, lp)}.items()})
    out["top"] = rows
    if rows:
        out["top_median"] = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--m", type=int, default=8, help="actions of every player")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--cap", type=float, default=60.0, help="seconds per search")
    ap.add_argument("--starts", type=int, default=300, help="random multistart local searches")
    ap.add_argument("--top", type=int, default=20, help="open boxes whose bounds are compared")
    ap.add_argument("--slices", type=float, nargs="+", default=list(SLICES),
                    help="seconds at which the trajectories are recorded")
    ap.add_argument("--general-only", action="store_true",
                    help="only the general search's trajectory (no boxes, two-member or multistart)")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    load_before = os.getloadavg()
    rows = []
    for seed in range(args.seeds):
        Q = stage("agreement+noise", args.m, seed)
        qmin, scale = float(Q.min()), float(Q.max() - Q.min())
        Qn = (Q - qmin) / scale
        gen, search, primal = general_trace(Qn, scale, args.cap, tuple(args.slices))
        gen["incumbent"] += qmin
        if args.general_only:
            rows.append({"seed": seed, "general": gen})
            print(f"2x{args.m} seed {seed}: general {gen['nodes_per_second']:.0f} nodes/s, incumbent "
                  f"{gen['incumbent']:.7f}", flush=True)
            for r in gen["trace"]:
                print(f"  {r['seconds']:.0f} s: gap {r['gap']:.2e}, {r['nodes']} nodes, {r['open']} open",
                      flush=True)
            continue
        boxes = open_boxes(Qn, scale, search, primal, args.top, np.random.default_rng(seed))
        boxes["cluster"] = cluster(search, primal, scale)
        tm = two_member_trace(Qn, scale, args.cap)
        tm["incumbent"] += qmin
        ms = multistart(Q, args.starts, seed)
        rows.append({"seed": seed, "general": gen, "open_boxes": boxes, "two_member": tm,
                     "multistart_best": ms, "multistart_starts": args.starts})
        g, t = gen["trace"], tm["trace"]
        print(f"2x{args.m} seed {seed}: general {gen['nodes_per_second']:.0f} nodes/s, gaps "
              + ", ".join(f"{r['gap']:.1e}@{r['seconds']:.0f}s" for r in g), flush=True)
        print(f"  two-member {tm['nodes_per_second']:.0f} regions/s, gaps "
              + ", ".join(f"{r['gap']:.1e}@{r['seconds']:.0f}s" for r in t), flush=True)
        print(f"  incumbents: general {gen['incumbent']:.7f}, two-member {tm['incumbent']:.7f}, "
              f"best of {args.starts} multistarts {ms:.7f}", flush=True)
        cl = boxes["cluster"]
        print(f"  local window {gen['local_window']:.1e}; on incumbent +- r, r = "
              + ", ".join(f"{c['radius']:.0e}" for c in cl) + ", above the incumbent:", flush=True)
        print("    local " + " ".join(f"{c['local']:+.1e}" for c in cl) + "; relaxation "
              + " ".join(f"{c['relaxation']:+.1e}" for c in cl), flush=True)
        if boxes.get("top"):
            med = boxes["top_median"]
            print(f"  {boxes['open']} open boxes; the top {len(boxes['top'])} (medians above the "
                  "incumbent):", flush=True)
            items = [f"{k} {v:+.1e}" for k, v in med.items()]
            for k in range(0, len(items), 3):
                print("    " + ", ".join(items[k:k + 3]), flush=True)
    meta = {"date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()), "cpus": os.cpu_count(),
            "platform": platform.platform(), "python": platform.python_version(),
            "command": "python bench/bench_two_member_gap.py " + " ".join(sys.argv[1:] if argv is None else argv),
            "load_average_before": load_before, "load_average_after": os.getloadavg(), "tol": TOL}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2, default=str) + "\n")
    print(f"load average before {load_before[0]:.2f}, after {meta['load_average_after'][0]:.2f}; "
          f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
