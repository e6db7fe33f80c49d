"""Benchmark of the two-member stage solver against the general stage solver and SCIP.

Run from the repository root::

    python bench/bench_two_member.py              # 3 seeds per case, 15 s cap per solve
    python bench/bench_two_member.py --docs       # the same, and rewrite its docs section
    python bench/bench_two_member.py --quick      # one seed, 2x3 and 2x4 only, no JSON

Stage problems ``max_{x, y} min_b sum x(a_1) y(a_2) Q(a_1, a_2, b)`` of two members with ``m``
actions each and an adversary with ``m`` actions, ``m`` in 3, 4, 6, 8, in two kinds: random
``U[0, 1]`` payoffs, and the agreement stage (1 when both members play the adversary's action) plus
``U[0, 0.1]`` noise, whose optimum is mixed.  Every instance is solved in the same process by
:func:`teamgames.decentralized.two_member.solve_stage_two_member` ("ours"), by
:func:`teamgames.solve_stage_decentralized` with ``method="general"`` ("general") and with its
default ``method="auto"`` ("default": the two-member search under a small node budget first on
two-member stages of at most 6 actions per member) and, when PySCIPOpt is installed, by SCIP (the program
of ``bench/bench_decentralized.py``, whose code is imported), all at the same absolute gap
``1e-7`` and each under the same wall-clock cap, so that the whole run stays short on a shared
machine.  Results go to ``bench/results/bench_two_member.json`` (``--out`` to change); medians and
ratios are printed.
A ratio against a solve stopped by its cap is a bound, marked ``>=`` (the other solver was
slower than the cap) or ``<=``.  Wall and CPU seconds are both recorded (SCIP runs in this
process, single-threaded, so its CPU seconds are measured the same way): on a shared machine the
CPU seconds of a solve move far less with the load than its wall time, and the floors are judged
on them.  With ``--docs`` the section "Two-member stages: the portfolio" of
``docs/benchmarks.md`` is rewritten from the JSON just written (:func:`docs_section`).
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
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from teamgames.decentralized import solve_stage_decentralized  # noqa: E402
from teamgames.decentralized.two_member import solve_stage_two_member  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_two_member.json"
DOCS = ROOT / "docs" / "benchmarks.md"
DOCS_HEADING = "## Two-member stages: the portfolio"
# a measured subsection of that section written by hand (bench/bench_two_member_gap.py): --docs keeps it
KEPT_HEADING = "### Agreement + noise 2x8: where the gap stays"
SIZES = (3, 4, 6, 8)
KINDS = ("random", "agreement+noise")
TOL = 1e-7
# SCIP statuses that mean it reached the gap asked for ("gaplimit": the absolute gap was met)
SCIP_DONE = ("optimal", "gaplimit")


def stage(kind: str, m: int, seed: int) -> np.ndarray:
    """Seeded payoffs of shape ``(m, m, m)``."""
    rng = np.random.default_rng(seed)
    if kind == "random":
        return rng.uniform(0.0, 1.0, size=(m, m, m))
    Q = rng.uniform(0.0, 0.1, size=(m, m, m))
    for b in range(m):
        Q[b, b, b] += 1.0
    return Q


def run_ours(Q: np.ndarray, cap: float) -> dict[str, Any]:
    t0, c0 = time.perf_counter(), time.process_time()
    r = solve_stage_two_member(Q, tol=TOL, time_limit=cap)
    return {"seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0,
            "status": r.status, "lower": r.lower,
            "upper": r.upper, "nodes": r.nodes, "lps": r.info["lps"],
            "local_closes": r.info.get("local_closes", 0)}


def run_general(Q: np.ndarray, cap: float, method: str = "general") -> dict[str, Any]:
    """:func:`teamgames.solve_stage_decentralized` with ``method`` (``"auto"``: the default)."""
    t0, c0 = time.perf_counter(), time.process_time()
    r = solve_stage_decentralized(Q, tol=TOL, time_limit=cap, method=method)
    return {"seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0,
            "status": r.status, "lower": r.lower,
            "upper": r.upper, "nodes": r.nodes, "method": r.info["method"]}


def run_scip(Q: np.ndarray, cap: float) -> dict[str, Any]:
    from bench_decentralized import scip_stage

    c0 = time.process_time()
    out = scip_stage(Q, abs_gap=TOL, time_limit=cap)
    return {"seconds": out["seconds"], "cpu_seconds": time.process_time() - c0,
            "status": out["status"], "lower": out["exact_lower"],
            "upper": out["dual_bound"], "certified_gap": out["certified_gap"]}


def _ratio(other: list[dict[str, Any]], ours: list[dict[str, Any]], other_ok: tuple[str, ...],
           key: str = "seconds") -> str:
    """Median ``key`` of ``other`` over that of ours, marked when a cap cut a solve."""
    r = statistics.median(o[key] for o in other) / statistics.median(o[key] for o in ours)
    other_capped = any(o["status"] not in other_ok for o in other)
    ours_capped = any(o["status"] != "optimal" for o in ours)
    if other_capped and not ours_capped:
        return f">={r:.1f}x"
    if ours_capped and not other_capped:
        return f"<={r:.1f}x"
    if ours_capped and other_capped:
        return f"?{r:.1f}x (both capped)"
    return f"{r:.1f}x"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="one seed, sizes 3 and 4, no JSON")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--cap", type=float, default=15.0, help="seconds per solve, every solver")
    ap.add_argument("--no-scip", action="store_true", help="skip SCIP even if installed")
    ap.add_argument("--sizes", type=int, nargs="+", default=None, help="action counts (default 3 4 6 8)")
    ap.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    ap.add_argument("--out", type=Path, default=RESULTS,
                    help="where the JSON goes (default bench/results/bench_two_member.json)")
    ap.add_argument("--docs", action="store_true",
                    help=f"rewrite the section {DOCS_HEADING!r} of docs/benchmarks.md from the JSON")
    args = ap.parse_args(argv)
    try:
        import pyscipopt
        scip_version = f"PySCIPOpt {pyscipopt.__version__} (SCIP {pyscipopt.Model().version()})"
        use_scip = not args.no_scip
    except ImportError:
        scip_version, use_scip = "not installed", False
    seeds = [0] if args.quick else list(range(args.seeds))
    sizes = tuple(args.sizes) if args.sizes else ((3, 4) if args.quick else SIZES)
    kinds = tuple(args.kinds)
    load_before = os.getloadavg()
    cpu0 = time.process_time()
    rows: list[dict[str, Any]] = []
    for warm in ("two-member", "general"):  # imports and HiGHS start-up outside the timings
        solve_stage_decentralized(stage("random", 3, 99), tol=TOL, method=warm)
    for kind in kinds:
        for m in sizes:
            for seed in seeds:
                Q = stage(kind, m, seed)
                row: dict[str, Any] = {"kind": kind, "members": 2, "actions": m, "seed": seed,
                                       "ours": run_ours(Q, args.cap),
                                       "general": run_general(Q, args.cap),
                                       "portfolio": run_general(Q, args.cap, "auto")}
                if use_scip:
                    row["scip"] = run_scip(Q, args.cap)
                o, g, f = row["ours"], row["general"], row["portfolio"]
                row["intervals_overlap"] = all(
                    a["lower"] <= b["upper"] + 1e-12 for a in (o, g, f) for b in (o, g, f))
                rows.append(row)
                s = row.get("scip")
                print(f"  {kind:16s} 2x{m} seed {seed}: ours {o['seconds']:.3f}s {o['status']} "
                      f"({o['nodes']} nodes, gap {o['upper'] - o['lower']:.1e}); general "
                      f"{g['seconds']:.3f}s {g['status']} ({g['nodes']} nodes, gap "
                      f"{g['upper'] - g['lower']:.1e}); default {f['seconds']:.3f}s {f['status']} "
                      f"({f['method']})"
                      + (f"; SCIP {s['seconds']:.2f}s {s['status']}" if s else ""), flush=True)
    summary = [summarize([r for r in rows if r["kind"] == kind and r["actions"] == m], use_scip)
               for kind in kinds for m in sizes]
    print()
    print(_table(summary))
    meta = {"cpus": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__, "scip": scip_version,
            "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
            "command": "python bench/bench_two_member.py " + " ".join(sys.argv[1:] if argv is None else argv),
            "load_average_before": load_before, "load_average_after": os.getloadavg(),
            "cpu_seconds": time.process_time() - cpu0, "cap_seconds": args.cap, "tol": TOL}
    print(f"\nload average before {load_before}, after {meta['load_average_after']}; "
          f"{meta['cpu_seconds']:.0f} CPU seconds")
    if not args.quick:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"meta": meta, "summary": summary, "rows": rows}, indent=2,
                                       default=str) + "\n")
        if args.docs:
            write_docs(json.loads(args.out.read_text()))
            print(f"rewrote the section {DOCS_HEADING!r} of {DOCS.relative_to(ROOT)}")
    return 0


def summarize(sel: list[dict[str, Any]], use_scip: bool) -> dict[str, Any]:
    """Medians (wall and CPU seconds, nodes) and ratios of one stage kind and size."""
    med = statistics.median
    line: dict[str, Any] = {"kind": sel[0]["kind"], "actions": sel[0]["actions"]}
    for name in ("ours", "general", "portfolio") + (("scip",) if use_scip else ()):
        runs = [r[name] for r in sel]
        key = "default" if name == "portfolio" else name
        line[f"{key}_median_seconds"] = med(o["seconds"] for o in runs)
        line[f"{key}_median_cpu_seconds"] = med(o["cpu_seconds"] for o in runs)
        line[f"{key}_statuses"] = [o["status"] for o in runs]
        line[f"{key}_median_gap"] = med(o["upper"] - o["lower"] for o in runs)
        if "nodes" in runs[0]:
            line[f"{key}_median_nodes"] = med(o["nodes"] for o in runs)
    ours, gen, dflt = ([r[k] for r in sel] for k in ("ours", "general", "portfolio"))
    line["general_over_ours"] = _ratio(gen, ours, ("optimal",))
    line["general_over_default"] = _ratio(gen, dflt, ("optimal",))
    line["general_over_default_cpu"] = _ratio(gen, dflt, ("optimal",), "cpu_seconds")
    if use_scip:
        sc = [r["scip"] for r in sel]
        line["scip_over_ours"] = _ratio(sc, ours, SCIP_DONE)
        line["scip_over_default"] = _ratio(sc, dflt, SCIP_DONE)
        line["scip_over_default_cpu"] = _ratio(sc, dflt, SCIP_DONE, "cpu_seconds")
        line["scip_over_ours_cpu"] = _ratio(sc, ours, SCIP_DONE, "cpu_seconds")
    return line


def _cell(line: dict[str, Any], key: str) -> str:
    if f"{key}_median_cpu_seconds" not in line:
        return "-"
    capped = any(st not in ("optimal",) + (SCIP_DONE if key == "scip" else ())
                 for st in line[f"{key}_statuses"])
    return f"{line[f'{key}_median_cpu_seconds']:.3f}" + (" (capped)" if capped else "")


def _table(summary: list[dict[str, Any]]) -> str:
    """The markdown table of the summary: median CPU seconds and the ratios on them."""
    out = ["| stage | two-member CPU s (nodes) | general CPU s | default CPU s | general / default "
           "| SCIP CPU s | SCIP / default | SCIP / two-member |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for ln in summary:
        out.append(f"| {ln['kind']} 2x{ln['actions']} | {_cell(ln, 'ours')} ({ln['ours_median_nodes']:.0f}) "
                   f"| {_cell(ln, 'general')} | {_cell(ln, 'default')} | {ln['general_over_default_cpu']} "
                   f"| {_cell(ln, 'scip')} | {ln.get('scip_over_default_cpu', '-')} "
                   f"| {ln.get('scip_over_ours_cpu', '-')} |")
    return "\n".join(out)


def _floors(summary: list[dict[str, Any]]) -> str:
    """The issue's floors for two-member stages, each judged on the medians of CPU seconds."""
    by = {(ln["kind"], ln["actions"]): ln for ln in summary}
    words = []
    for m in (3, 4, 6):
        ln = by.get(("random", m))
        if ln is None or "scip_over_default_cpu" not in ln:
            continue
        ratio = ln["scip_over_default_cpu"]
        value = float(ratio.lstrip(">=<?").split("x")[0])
        met = value >= 20 and not ratio.startswith(("<=", "?"))
        words.append(f"random 2x{m} {ratio} ({'met' if met else 'MISSED'})")
    line1 = "Two-member random stages at least 20x SCIP (default solver, CPU seconds): " + "; ".join(words) + "."
    words = []
    for m in (3, 4, 6, 8):
        ln = by.get(("agreement+noise", m))
        if ln is None:
            continue
        ok = all(st == "optimal" for st in ln["default_statuses"])
        gaps = ", ".join(f"{k} {ln[f'{k}_median_gap']:.1e}" for k in ("default", "ours", "scip")
                         if f"{k}_median_gap" in ln)
        cert = f"certified, median {ln['default_median_cpu_seconds']:.2f} CPU s" if ok else (
            f"not certified by the default solver in the cap ({', '.join(ln['default_statuses'])}; "
            f"median gap at the cap: {gaps})")
        words.append(f"2x{m} {cert}")
    ln8 = by.get(("agreement+noise", 8))
    met8 = ln8 is not None and all(st == "optimal" for st in ln8["default_statuses"]) and \
        ln8["default_median_cpu_seconds"] <= 10
    line2 = ("Agreement plus noise, 2x8 certified within 10 s: " + ("met" if met8 else "MISSED")
             + "; " + "; ".join(words) + ". The two-member search's local bound (the adversary's "
             "mix followed to second order around the incumbent) closes the cluster of regions "
             "around a nondegenerate mixed optimum, which certifies 2x3 at the root; where a gap "
             "stays open at the cap it is of order 1e-3 .. 1e-2, far above a cluster's: the "
             "relaxations (vertex game, McCormick) stay loose over much of the simplex at these "
             "sizes, for SCIP's as well.")
    return line1 + "\n\n" + line2


def docs_section(data: dict[str, Any]) -> str:
    """The docs section "Two-member stages: the portfolio", from the benchmark's JSON."""
    meta, summary = data["meta"], data["summary"]
    overlap = ("Every interval overlaps the other solvers' intervals." if all(
        r["intervals_overlap"] for r in data["rows"]) else "Some intervals do NOT overlap (see the JSON).")
    load = f"load average {meta['load_average_before'][0]:.1f} before and {meta['load_average_after'][0]:.1f} after"
    return f"""{DOCS_HEADING}

Produced by `{meta['command'].strip()}` (JSON: `bench/results/bench_two_member.json`, {meta['date']}, \
{meta['cpu_seconds']:.0f} CPU seconds in all): {len({r['seed'] for r in data['rows']})} seeds per size, members \
with the same number of actions as the adversary, tol {meta['tol']:g} absolute, a {meta['cap_seconds']:g} s cap \
per solve for every solver, {meta['scip']}, {load} on {meta['cpus']} CPUs. Medians of CPU seconds (every \
solver runs single-threaded in the benchmark's process; wall seconds are in the JSON). "two-member" is \
`method="two-member"` (the search over one member's simplex with the local bound of \
`teamgames.decentralized.two_member.local`), "general" is `method="general"`, "default" is `method="auto"` \
(the two-member search under a 4-node budget on stages of at most 6 actions per member, then the general \
search from its strategies).

{_table(summary)}

"(capped)": at least one seed reached the cap (the median then includes it); SCIP stopping at its gap \
limit counts as certified. {overlap}

{_floors(summary)}
"""


def write_docs(data: dict[str, Any]) -> None:
    """Replace the section of ``docs/benchmarks.md`` (up to the next ``## `` heading) by :func:`docs_section`,
    keeping its subsection ``KEPT_HEADING`` (a measurement of its own) at the end when it has one."""
    text = DOCS.read_text()
    start = text.index(DOCS_HEADING)
    nxt = text.find("\n## ", start + len(DOCS_HEADING))
    end = len(text) if nxt < 0 else nxt + 1
    kept_at = text.find(KEPT_HEADING, start, end)
    kept = "" if kept_at < 0 else "\n" + text[kept_at:end].rstrip("\n") + "\n"
    DOCS.write_text(text[:start] + docs_section(data) + kept + ("\n" + text[end:] if nxt >= 0 else ""))


if __name__ == "__main__":
    raise SystemExit(main())
