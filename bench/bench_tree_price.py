"""The price of uncorrelation with hidden information: TME against TMECor and TMECom, and TME by SCIP.

For each game tree (3-player Kuhn poker with each seat as the adversary, goofspiel with 3 players
and hidden bids, tiny random trees) the three team values, each certified:

* **TMECom** (:func:`teamgames.tree.communication.solve_communication`, tol 1e-9),
* **TMECor** (:func:`teamgames.tree.correlated.solve_correlated`, tol 1e-9),
* **TME** (:func:`teamgames.tree.uncorrelated.solve_uncorrelated`, tol 1e-6 under ``--tme-seconds``),

with the differences TMECor - TME and TMECom - TME (intervals from the certified bounds), the ratio
TMECor / TME where both lower bounds are positive, the tree's size (nodes, information sets,
sequences per player) and the seconds of each solve.

**SCIP** (``pyscipopt``, the ``bench`` extra) gets the same bilinear TME program, written out as

.. math::

    \\max_{x_1, x_2, v} f^\\top v \\quad \\text{s.t.} \\quad (F^\\top v)_t \\le
        \\sum_{z:\\, \\sigma_{adv}(z) = t} c_z\\, x_1(\\sigma_1(z))\\, x_2(\\sigma_2(z)),
    \\quad E_1 x_1 = e_1,\\; E_2 x_2 = e_2,\\; x \\ge 0,

(the adversary's best response dualized, as in :mod:`teamgames.tree.uncorrelated`), with the
absolute gap limit set to the gap our solver certified; the time each needs and the ratio are
recorded.  SCIP's nonconvex quadratic constraints are handled by its spatial branch-and-bound
(Vigerske and Gleixner 2018, "SCIP: global optimization of mixed-integer nonlinear programs in a
branch-and-cut framework", Optimization Methods and Software 33).

**Leduc poker with 3 players** (``--leduc``, about ``--leduc-seconds`` of machine time after the
import) gets the best interval: its TME program has one product variable per pair of the members'
sequences (19,688 x 19,688 = 3.9e8), far beyond a relaxation, so the lower bound is the exact worst
case of the best profile found by alternating best responses of the members (the uniform profile,
then random ones, each member's best response an LP of 0.9 M nonzeros), and the upper bound is
TMECom's certified value (``TME <= TMECor <= TMECom``), read with TMECor's interval from
``bench/results/bench_tree_leduc.json`` (``bench/bench_tree.py``: 516 s by the interior-point LP).
**Goofspiel with 4 hidden cards** (``--goofspiel4``) runs the three solvers as the other rows; its
TME program is also past :data:`~teamgames.tree.uncorrelated.MAX_PRODUCTS`, so TME is proven only
where a profile's exact worst case meets TMECor's exact value.

Usage::

    python bench/bench_tree_price.py                  # Kuhn seats, goofspiel 3 cards, random trees
    python bench/bench_tree_price.py --skip-goofspiel --scip-seconds 60
    python bench/bench_tree_price.py --only Leduc --leduc --leduc-seconds 480

Prints a table, writes ``bench/results/bench_tree_price.json`` (with the 1-minute load average) and
draws ``docs/figures/tree_price.png``.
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from teamgames.commands._common import format_table  # noqa: E402
from teamgames.tree import TreeGame  # noqa: E402
from teamgames.tree.communication import solve_communication  # noqa: E402
from teamgames.tree.correlated import solve_correlated  # noqa: E402
from teamgames.tree.sequence_form import sequence_form  # noqa: E402
from teamgames.tree.strategy import realization_plan  # noqa: E402
from teamgames.tree.team_ascent import (  # noqa: E402
    MemberResponse,
    improve,
    profile_value,
    rounded_profile,
    uniform_plans,
)
from teamgames.tree.uncorrelated import solve_uncorrelated  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_tree_price.json"
LEDUC_SAVED = ROOT / "bench" / "results" / "bench_tree_leduc.json"
LEDUC = "Leduc 3p, adversary 2"
FIGURE = ROOT / "docs" / "figures" / "tree_price.png"


def random_tree(seed: int) -> TreeGame:
    """A fair coin c that member 0 sees, a blind member 1 and a blind adversary; integer payoffs in
    [-3, 3] from ``numpy.random.default_rng(seed)`` (``chance_game`` of tests/test_tree_uncorrelated.py)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_tree_uncorrelated import chance_game

    return chance_game(np.random.default_rng(seed).integers(-3, 4, size=(2, 2, 2, 2)))


def _sizes(tree: TreeGame) -> dict[str, Any]:
    sf = sequence_form(tree)
    members = list(tree.team)
    return {"nodes": tree.n_nodes, "infosets": tree.n_infosets,
            "sequences": [int(sf.n_sequences[p]) for p in range(tree.n_players)],
            "products": int((sf.n_sequences[members[0]] - 1) * (sf.n_sequences[members[1]] - 1))}


def _row(res: Any, seconds: float) -> dict[str, Any]:
    return {"lower": res.lower, "upper": res.upper, "gap": res.gap, "status": str(res.status),
            "exact": None if res.exact is None else str(res.exact), "iterations": res.iterations,
            "seconds": seconds}


def _values(tree: TreeGame, *, tme_seconds: float) -> dict[str, Any]:
    out: dict[str, Any] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        t = time.perf_counter()
        com = solve_communication(tree, tol=1e-9)
        out["TMECom"] = _row(com, time.perf_counter() - t)
        t = time.perf_counter()
        cor = solve_correlated(tree, tol=1e-9)
        out["TMECor"] = _row(cor, time.perf_counter() - t)
        t = time.perf_counter()
        tme = solve_uncorrelated(tree, tol=1e-6, time_limit=tme_seconds, max_nodes=10**7, correlated=cor)
        out["TME"] = _row(tme, time.perf_counter() - t)  # without the TMECor solve it reuses
        out["TME"]["upper_from"] = tme.info["upper_from"]
    for high in ("TMECor", "TMECom"):
        a, b = out[high], out["TME"]
        out[f"{high}-TME"] = [a["lower"] - b["upper"], a["upper"] - b["lower"]]
        out[f"{high}/TME"] = ([a["lower"] / b["upper"], a["upper"] / b["lower"]]
                              if a["lower"] > 0 and b["lower"] > 0 else None)
    return out


def scip_tme(tree: TreeGame, *, absgap: float, seconds: float) -> dict[str, Any]:
    """The TME bilinear program solved by SCIP to the absolute gap ``absgap`` (or its time limit)."""
    from pyscipopt import Model, quicksum

    sf = sequence_form(tree)
    m1, m2 = tree.team
    adv = tree.adversary
    model = Model("tme")
    model.hideOutput()
    x = {p: [model.addVar(lb=0.0, ub=1.0, name=f"x{p}_{s}") for s in range(sf.n_sequences[p])]
         for p in (m1, m2)}
    for p in (m1, m2):
        E, e = sf.constraints(p)
        E = E.tocsr()
        for k in range(E.shape[0]):
            lo, hi = E.indptr[k], E.indptr[k + 1]
            model.addCons(quicksum(float(a) * x[p][int(s)] for s, a in zip(E.indices[lo:hi], E.data[lo:hi], strict=True))
                          == float(e[k]))
    F, f = sf.constraints(adv)
    bound = float(np.abs(sf.leaf_reach * sf.leaf_payoff).sum()) + 1.0
    v = [model.addVar(lb=-bound, ub=bound, name=f"v{k}") for k in range(F.shape[0])]
    c = sf.leaf_reach * sf.leaf_payoff
    terms: dict[int, list[Any]] = {}
    for z in range(c.size):
        if c[z] != 0:
            t = int(sf.leaf_seq[adv][z])
            terms.setdefault(t, []).append(float(c[z]) * x[m1][int(sf.leaf_seq[m1][z])]
                                           * x[m2][int(sf.leaf_seq[m2][z])])
    FT = F.tocsc()
    for t in range(F.shape[1]):
        lo, hi = FT.indptr[t], FT.indptr[t + 1]
        lhs = quicksum(float(a) * v[int(k)] for k, a in zip(FT.indices[lo:hi], FT.data[lo:hi], strict=True))
        model.addCons(lhs <= quicksum(terms.get(t, [])))
    model.setObjective(quicksum(float(f[k]) * v[k] for k in range(len(v)) if f[k] != 0), "maximize")
    model.setParam("limits/absgap", absgap)
    model.setParam("limits/time", seconds)
    model.setParam("parallel/maxnthreads", 1)
    t0 = time.perf_counter()
    model.optimize()
    secs = time.perf_counter() - t0
    return {"status": model.getStatus(), "seconds": secs, "primal": model.getPrimalbound(),
            "dual": model.getDualbound(), "gap": model.getDualbound() - model.getPrimalbound(),
            "absgap": absgap, "nodes": model.getNNodes()}


def leduc_row(*, seconds: float, seed: int = 0) -> dict[str, Any]:
    """Leduc poker 3p (player 2 the adversary): TME's best interval in about ``seconds`` of ascent.

    The lower bound is the worst case of the best profile of alternating best responses (from the
    uniform profile, then from random behavioral profiles drawn by ``default_rng(seed)``), each
    profile scored by its float worst case minus the proven margin, the best one re-scored exactly
    (:func:`~teamgames.tree.team_ascent.rounded_profile`); the upper bound is the certified TMECom
    of ``bench/results/bench_tree_leduc.json``.
    """
    from teamgames.openspiel_tree import import_openspiel_tree

    load = os.getloadavg()[0]
    t = time.perf_counter()
    tree = import_openspiel_tree("leduc_poker(players=3)", team=[0, 1], adversary=2)
    row: dict[str, Any] = {"case": LEDUC, "game": tree.name, "load_start": load,
                           "build_seconds": time.perf_counter() - t,
                           "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), **_sizes(tree)}
    sf = sequence_form(tree)
    members = tuple(tree.team)
    t0 = time.perf_counter()
    responses = [MemberResponse(sf, members, k) for k in range(2)]
    rng = np.random.default_rng(seed)
    best, best_v, starts, history = None, -np.inf, 0, []
    while time.perf_counter() - t0 < seconds:
        plans = uniform_plans(sf, members) if starts == 0 else [
            realization_plan(sf, m, {int(i): rng.dirichlet(np.ones(int(sf.infoset_actions[i])))
                                     for i in sf.infosets_of(m)}) for m in members]
        v = profile_value(sf, members, plans)
        while time.perf_counter() - t0 < seconds:  # one sweep at a time, to keep to the budget
            plans, nv = improve(responses, plans, v, rounds=1)
            if nv <= v + 1e-12:
                break
            v = nv
        history.append({"start": starts, "value": v, "seconds": time.perf_counter() - t0})
        print(f"  Leduc start {starts}: {v:.6g} ({time.perf_counter() - t0:.0f} s)", flush=True)
        if v > best_v:
            best, best_v = plans, v
        starts += 1
    assert best is not None
    lo, lo_q, _ = rounded_profile(tree, sf, members, best, prove=False)
    ascent_seconds = time.perf_counter() - t0
    saved = {s_["value"]: s_ for s_ in json.loads(LEDUC_SAVED.read_text())["cases"][0]["solves"]}
    for name in ("TMECom", "TMECor"):
        r = saved[name]
        row[name] = {"lower": r["lower"], "upper": r["upper"], "gap": r["upper"] - r["lower"],
                     "status": r["status"], "exact": r["exact"], "iterations": r["iterations"],
                     "seconds": r["seconds"], "source": "bench/results/bench_tree_leduc.json"}
    up = min(row["TMECom"]["upper"], row["TMECor"]["upper"])
    exact = None if lo_q is None else (str(lo_q) if lo_q.denominator.bit_length() < 1000 else
                                       f"a rational of {lo_q.denominator.bit_length()}-bit denominator")
    row["TME"] = {"lower": lo, "upper": up, "gap": up - lo, "status": "interval", "exact": exact,
                  "iterations": starts, "seconds": ascent_seconds,
                  "upper_from": "communication", "starts": history,
                  "reason": f"{row['products']:.2g} product variables: no relaxation; lower = exact worst "
                            "case of the best profile of alternating best responses, upper = TMECom"}
    for high in ("TMECor", "TMECom"):
        a, b = row[high], row["TME"]
        row[f"{high}-TME"] = [a["lower"] - b["upper"], a["upper"] - b["lower"]]
        row[f"{high}/TME"] = ([a["lower"] / b["upper"], a["upper"] / b["lower"]]
                              if a["lower"] > 0 and b["lower"] > 0 else None)
    row["load_end"] = os.getloadavg()[0]
    return row


def _cases(args: argparse.Namespace) -> list[tuple[str, Any, bool]]:
    """(label, a function building the tree, whether SCIP is run on it)."""
    from teamgames.openspiel_tree import import_openspiel_tree

    cases: list[tuple[str, Any, bool]] = []
    for adv in (0, 1, 2):
        team = [p for p in range(3) if p != adv]
        cases.append((f"Kuhn 3p, adversary {adv}",
                      lambda team=team, adv=adv: import_openspiel_tree("kuhn_poker(players=3)", team=team,
                                                                       adversary=adv), True))
    if not args.skip_goofspiel:
        spec = "goofspiel(players=3,imp_info=True,num_cards=3)"
        cases.append(("goofspiel 3p hidden, 3 cards",
                      lambda: import_openspiel_tree(spec, team=[0, 1], adversary=2), False))
    if args.goofspiel4:
        spec4 = "goofspiel(players=3,imp_info=True,num_cards=4)"
        cases.append(("goofspiel 3p hidden, 4 cards",
                      lambda: import_openspiel_tree(spec4, team=[0, 1], adversary=2), False))
    for seed in (19, 20, 21):
        cases.append((f"random tree {seed}", lambda seed=seed: random_tree(seed), True))
    return cases


def _rank(case: str) -> int:
    """The place of a row in the tables: the order of :func:`_cases` with every game on, then Leduc."""
    every = argparse.Namespace(skip_goofspiel=False, goofspiel4=True)
    order = [label for label, _, _ in _cases(every)] + [LEDUC]
    return order.index(case) if case in order else len(order)


def _boxes(r: dict[str, Any]) -> str:
    """TME's branch-and-bound nodes ("-" for an interval found without boxes, as Leduc's)."""
    return "-" if r["TME"]["status"] == "interval" else str(r["TME"]["iterations"])


def _figure(rows: list[dict[str, Any]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [[r for r in rows if r["case"].startswith("Kuhn")],
              [r for r in rows if not r["case"].startswith("Kuhn")]]
    groups = [g for g in groups if g]
    fig, axes = plt.subplots(1, len(groups), figsize=(10, 4),
                             gridspec_kw={"width_ratios": [len(g) for g in groups]}, squeeze=False)
    for ax, group in zip(axes[0], groups, strict=True):
        x = np.arange(len(group))
        for k, (name, colour) in enumerate((("TME", "tab:red"), ("TMECor", "tab:blue"),
                                            ("TMECom", "tab:green"))):
            lo = np.array([r[name]["lower"] for r in group])
            up = np.array([r[name]["upper"] for r in group])
            ax.bar(x + (k - 1) * 0.27, up, width=0.25, color=colour, alpha=0.8, label=name)
            ax.errorbar(x + (k - 1) * 0.27, up, yerr=[up - lo, np.zeros_like(up)], fmt="none",
                        ecolor="k", capsize=2)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xticks(x, [_short(r["case"]) for r in group], rotation=20, ha="right", fontsize=8)
    axes[0][0].set_ylabel("team value (certified interval; whisker: lower bound)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle("The price of uncorrelation with hidden information: TME <= TMECor <= TMECom")
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=120)


def _iv(pair: list[float] | None, digits: int = 6) -> str:
    return "-" if pair is None else f"[{pair[0]:.{digits}g}, {pair[1]:.{digits}g}]"


def _value(t: dict[str, Any]) -> str:
    """A value certified to its tolerance by its lower bound; any other result by its interval."""
    if t["status"] == "optimal":
        return f"{t['lower']:.7g}"
    return f"[{t['lower']:.7g}, {t['upper']:.7g}] ({t['status']})"


def _short(case: str) -> str:
    return (case.replace("Kuhn 3p, adversary ", "Kuhn, adv ").replace("goofspiel 3p hidden, 3 cards", "goofspiel 3")
            .replace("goofspiel 3p hidden, 4 cards", "goofspiel 4").replace(LEDUC, "Leduc, adv 2")
            .replace("random tree", "random"))


def _print(rows: list[dict[str, Any]]) -> None:
    """Two tables that fit 100 columns (values; sizes and seconds), SCIP's, then a Markdown table."""
    rows = [{**r, "case": _short(r["case"])} for r in rows]
    print(format_table([[r["case"], _value(r["TME"]), _value(r["TMECor"]), _value(r["TMECom"]),
                         _iv(r["TMECor/TME"], 4)] for r in rows],
                       header=["game", "TME", "TMECor", "TMECom", "TMECor/TME"]))
    print()
    print(format_table([[r["case"], _iv(r["TMECor-TME"], 3), _iv(r["TMECom-TME"], 3),
                         _boxes(r), str(r["nodes"]), str(r["infosets"]),
                         "/".join(map(str, r["sequences"])), f"{r['TME']['seconds']:.1f}",
                         f"{r['TMECor']['seconds']:.1f}"] for r in rows],
                       header=["game", "TMECor-TME", "TMECom-TME", "boxes", "nodes", "infosets",
                               "sequences", "TME s", "Cor s"]))
    scip = [r for r in rows if "scip" in r]
    if scip:
        print()
        print(format_table([[r["case"], f"{r['TME']['gap']:.2g}", f"{_ours(r):.2f}", r["scip"]["status"],
                             f"{r['scip']['gap']:.2g}", f"{r['scip']['seconds']:.1f}", _speedup(r)]
                            for r in scip],
                           header=["game", "our gap", "our s", "SCIP", "SCIP gap", "SCIP s", "SCIP/ours"]))
    print("\nMarkdown:\n")
    print("| game | TME | TMECor | TMECom | TMECor - TME | TMECom - TME | TMECor / TME | boxes | nodes "
          "| infosets | sequences | TME s | TMECor s | SCIP (gap, s) | SCIP s / ours |")
    print("|---|---|---|---|---|---|---|---:|---:|---:|---|---:|---:|---|---|")
    for r in rows:
        sc = (f"{r['scip']['status']}, {r['scip']['gap']:.2g}, {r['scip']['seconds']:.1f}"
              if "scip" in r else "-")
        print(f"| {r['case']} | {_value(r['TME'])} | {_value(r['TMECor'])} | {_value(r['TMECom'])} "
              f"| {_iv(r['TMECor-TME'], 3)} | {_iv(r['TMECom-TME'], 3)} | {_iv(r['TMECor/TME'], 4)} "
              f"| {_boxes(r)} | {r['nodes']} | {r['infosets']} | "
              f"{'/'.join(map(str, r['sequences']))} | {r['TME']['seconds']:.1f} | "
              f"{r['TMECor']['seconds']:.1f} | {sc} | {_speedup(r) if 'scip' in r else '-'} |")


def _ours(r: dict[str, Any]) -> float:
    """Our TME seconds including the TMECor solve its cap and candidates come from."""
    return float(r["TME"]["seconds"] + r["TMECor"]["seconds"])


def _speedup(r: dict[str, Any]) -> str:
    """SCIP's seconds over ours; a lower bound ('>') when SCIP stopped short of our gap."""
    ratio = r["scip"]["seconds"] / max(_ours(r), 1e-9)
    if r["scip"]["gap"] > max(r["TME"]["gap"], r["scip"]["absgap"]) + 1e-12:
        return f"> {ratio:.1f}"
    return f"{ratio:.2g}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tme-seconds", type=float, default=120.0, help="TME's time budget per tree")
    ap.add_argument("--scip-seconds", type=float, default=300.0, help="SCIP's time limit per tree")
    ap.add_argument("--skip-goofspiel", action="store_true")
    ap.add_argument("--skip-scip", action="store_true")
    ap.add_argument("--goofspiel4", action="store_true", help="add goofspiel with 4 hidden cards")
    ap.add_argument("--leduc", action="store_true", help="add Leduc poker 3p (TME's best interval)")
    ap.add_argument("--leduc-seconds", type=float, default=480.0,
                    help="Leduc's budget for alternating best responses, after the import")
    ap.add_argument("--only", metavar="TEXT", default=None,
                    help="run only the cases whose label contains TEXT and replace those rows of the "
                         "saved results (the other rows are kept)")
    ap.add_argument("--from-json", action="store_true",
                    help="print the tables and draw the figure from bench/results/bench_tree_price.json")
    args = ap.parse_args()
    if args.from_json:
        saved = json.loads(RESULTS.read_text())
        print("\n".join(saved["commands"]))
        rows = sorted(saved["rows"], key=lambda r: _rank(r["case"]))
        _print(rows)
        _figure(rows)
        return 0
    rows = []
    for label, build, with_scip in _cases(args):
        if args.only is not None and args.only not in label:
            continue
        load = os.getloadavg()[0]
        t = time.perf_counter()
        tree = build()
        row: dict[str, Any] = {"case": label, "game": tree.name, "load_start": load,
                               "build_seconds": time.perf_counter() - t, "date": time.strftime(
                                   "%Y-%m-%d %H:%M UTC", time.gmtime()), **_sizes(tree)}
        row.update(_values(tree, tme_seconds=args.tme_seconds))
        if with_scip and not args.skip_scip:
            row["scip"] = scip_tme(tree, absgap=max(row["TME"]["gap"], 1e-9), seconds=args.scip_seconds)
        row["load_end"] = os.getloadavg()[0]
        rows.append(row)
        print(f"{label}: TME [{row['TME']['lower']:.7g}, {row['TME']['upper']:.7g}] {row['TME']['status']}"
              f" {row['TME']['seconds']:.1f} s, load {load:.2f}", flush=True)
    if args.leduc and (args.only is None or args.only in LEDUC):
        row = leduc_row(seconds=args.leduc_seconds)
        rows.append(row)
        print(f"{LEDUC}: TME [{row['TME']['lower']:.7g}, {row['TME']['upper']:.7g}] "
              f"{row['TME']['seconds']:.0f} s, load {row['load_start']:.2f}", flush=True)
    command = " ".join(["python", *sys.argv])
    date = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    saved: dict[str, Any] = {"commands": [], "rows": []}
    if args.only is not None and RESULTS.exists():
        saved = json.loads(RESULTS.read_text())
    new = {r["case"] for r in rows}
    rows = [r for r in saved["rows"] if r["case"] not in new] + rows
    rows.sort(key=lambda r: _rank(r["case"]))
    _print(rows)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"commands": [*saved["commands"], f"{date}: {command}"],
                                   "python": platform.python_version(), "cpus": os.cpu_count(),
                                   "tme_seconds": args.tme_seconds, "scip_seconds": args.scip_seconds,
                                   "rows": rows}, indent=1) + "\n")
    _figure(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
