"""Learners on information sets against the certified tree values TME, TMECor and TMECom.

For each game, the three values are solved first (:func:`teamgames.tree.uncorrelated.solve_uncorrelated`,
:func:`teamgames.tree.correlated.solve_correlated`, :func:`teamgames.tree.communication.solve_communication`,
each an interval), then the Monte-Carlo learners of :mod:`teamgames.learning.tree_learners` train
against the exact best-response adversary with no signal, a shared ``z`` per episode and a fresh
``z`` per decision, over several seeds; every point of every learning curve is the exact worst case
of the greedy team strategy at that point (:func:`teamgames.tree.evaluate.worst_case`).  On the
first game the paper's settings VA / GV / GM (a member's Eq. 2 mistakes in training) and the other
training adversaries (learning, uniform) are run too, with fewer seeds.

Games: Kuhn poker with 3 players, seat 2 as the adversary (TME certified in about a second) and seat 1
(TME within ``--tme-seconds``, its certified interval reported), and goofspiel with 3 players,
``imp_info=True``, 3 cards.

Usage::

    python bench/bench_tree_learning.py                 # about 5-10 minutes on 2 busy cores
    python bench/bench_tree_learning.py --quick         # a smoke run (seconds)
    python bench/bench_tree_learning.py --from-json bench/results/bench_tree_learning.json  # redraw

Writes ``bench/results/bench_tree_learning.json`` (with the 1-minute load average at the start and
end of each game), the figure ``docs/figures/tree_learning.png`` and prints a markdown table: the
final strategy's worst case over the seeds (median, min, max) and the median of the best worst case
met on each learning curve (every curve point is a strategy whose exact worst case is known).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from teamgames.learning.tree_learners import TreeQConfig, train_tree, train_tree_setting  # noqa: E402
from teamgames.openspiel_tree import import_openspiel_tree  # noqa: E402
from teamgames.tree.communication import solve_communication  # noqa: E402
from teamgames.tree.correlated import solve_correlated  # noqa: E402
from teamgames.tree.uncorrelated import solve_uncorrelated  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "bench_tree_learning.json"
FIGURE = ROOT / "docs" / "figures" / "tree_learning.png"
MODES = (("none", 1), ("shared", 8), ("each", 8))
GAMES = (("Kuhn 3p, adversary seat 2", "kuhn_poker(players=3)", [0, 1], 2),
         ("Kuhn 3p, adversary seat 1", "kuhn_poker(players=3)", [0, 2], 1),
         ("goofspiel 3p, 3 hidden cards", "goofspiel(players=3,imp_info=True,num_cards=3)", [0, 1], 2))


def _load() -> float:
    return os.getloadavg()[0]


def _values(game: Any, tme_seconds: float) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for name, solve, opts in (("TMECom", solve_communication, {}), ("TMECor", solve_correlated, {}),
                              ("TME", solve_uncorrelated, {"time_limit": tme_seconds})):
        t0 = time.perf_counter()
        r = solve(game, **opts)
        out[name] = {"lower": r.lower, "upper": r.upper, "status": str(r.status),
                     "seconds": round(time.perf_counter() - t0, 2)}
    return out


def _spread(xs: list[float]) -> dict[str, float]:
    return {"median": float(np.median(xs)), "min": float(min(xs)), "max": float(max(xs))}


def _runs(game: Any, label: str, *, seeds: int, episodes: int, extras: bool) -> list[dict[str, Any]]:
    rows = []
    jobs: list[tuple[str, str, str, Any]] = []
    for signal, k in MODES:
        jobs += [(signal, "best-response", "-", lambda s, sg=signal, kk=k: train_tree(
            game, TreeQConfig(signal=sg, levels=kk, episodes=episodes), rng=s))]
    if extras:
        for setting in ("VA", "GV", "GM"):
            jobs.append(("shared" if setting != "VA" else "none", "best-response", setting,
                         lambda s, st=setting: train_tree_setting(game, st, levels=8, member=None,
                                                                  episodes=episodes, rng=s)))
        for adv in ("learning", "uniform"):
            for signal, k in MODES[:2]:
                jobs.append((signal, adv, "-", lambda s, sg=signal, kk=k, a=adv: train_tree(
                    game, TreeQConfig(signal=sg, levels=kk, episodes=episodes), adversary=a, rng=s)))
    for signal, adv, setting, run in jobs:
        n = seeds if (adv == "best-response" and setting == "-") else max(1, seeds // 2 + 1)
        t0 = time.perf_counter()
        res = [run(s) for s in range(n)]
        rows.append({"game": label, "signal": signal, "levels": res[0].config.levels, "adversary": adv,
                     "setting": setting, "seeds": n, "episodes": episodes,
                     "final": _spread([r.value for r in res]),
                     "curve_episodes": res[0].curve_episodes.tolist(),
                     "curves": [r.curve_values.tolist() for r in res],
                     "seconds_per_run": round((time.perf_counter() - t0) / n, 2)})
        print(f"  {signal:6s} {adv:13s} {setting:2s} final {rows[-1]['final']}", flush=True)
    return rows


def _figure(cases: list[dict[str, Any]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(cases), figsize=(4.2 * len(cases), 3.6), squeeze=False)
    colors = {"none": "tab:blue", "shared": "tab:green", "each": "tab:orange"}
    for ax, case in zip(axes[0], cases, strict=True):
        for row in case["runs"]:
            if row["adversary"] != "best-response" or row["setting"] != "-":
                continue
            x = np.asarray(row["curve_episodes"])
            c = np.asarray(row["curves"])
            lab = row["signal"] if row["signal"] == "none" else f"{row['signal']} z, K={row['levels']}"
            ax.plot(x, np.median(c, axis=0), color=colors[row["signal"]], label=lab)
            ax.fill_between(x, c.min(axis=0), c.max(axis=0), color=colors[row["signal"]], alpha=0.2)
        for name, style in (("TME", ":"), ("TMECor", "--"), ("TMECom", "-.")):
            v = case["values"][name]
            lab = (f"{name} {v['lower']:.4f}" if v["upper"] - v["lower"] < 1e-6
                   else f"{name} in [{v['lower']:.4f}, {v['upper']:.4f}]")
            ax.axhline(v["lower"], color="k", ls=style, lw=1, label=lab)
        ax.set_title(case["label"], fontsize=9)
        ax.set_xlabel("episodes")
        ax.set_ylabel("exact worst case of the greedy team")
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=110)


def _table(cases: list[dict[str, Any]]) -> str:
    lines = ["| game | signal | adversary | setting | seeds | final worst case: median [min, max] "
             "| best on the curve: median | TME | TMECor | TMECom |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for case in cases:
        v = case["values"]
        vals = " | ".join(f"{v[n]['lower']:.4f}" + ("" if v[n]["upper"] - v[n]["lower"] < 1e-6
                                                     else f"..{v[n]['upper']:.4f}")
                          for n in ("TME", "TMECor", "TMECom"))
        for row in case["runs"]:
            f = row["final"]
            sig = row["signal"] if row["signal"] == "none" else f"{row['signal']} K={row['levels']}"
            best = float(np.median([max(c) for c in row["curves"]]))
            lines.append(f"| {case['label']} | {sig} | {row['adversary']} | {row['setting']} | {row['seeds']} | "
                         f"{f['median']:.4f} [{f['min']:.4f}, {f['max']:.4f}] | {best:.4f} | {vals} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--episodes", type=int, default=40_000)
    ap.add_argument("--tme-seconds", type=float, default=60.0)
    ap.add_argument("--quick", action="store_true", help="2 seeds, 2000 episodes, Kuhn seat 2 only")
    ap.add_argument("--output", type=Path, default=RESULTS)
    ap.add_argument("--from-json", type=Path, default=None,
                    help="redraw the figure and the table from a results file (no runs)")
    args = ap.parse_args(argv)
    if args.from_json is not None:
        cases = json.loads(args.from_json.read_text())["cases"]
        _figure(cases)
        print(_table(cases))
        return 0
    games = GAMES[:1] if args.quick else GAMES
    seeds, episodes = (2, 2000) if args.quick else (args.seeds, args.episodes)
    cases = []
    for j, (label, spec, team, adv) in enumerate(games):
        load0 = _load()
        game = import_openspiel_tree(spec, team=team, adversary=adv)
        print(f"{label}: {game.n_nodes} nodes, {game.n_infosets} information sets", flush=True)
        values = _values(game, args.tme_seconds)
        print("  values:", values, flush=True)
        t0 = time.perf_counter()
        runs = _runs(game, label, seeds=seeds, episodes=episodes, extras=j == 0)
        cases.append({"label": label, "spec": spec, "team": team, "adversary_seat": adv,
                      "nodes": game.n_nodes, "infosets": game.n_infosets, "values": values, "runs": runs,
                      "learning_seconds": round(time.perf_counter() - t0, 1),
                      "load_start": load0, "load_end": _load()})
    _figure(cases)
    table = _table(cases)
    print(table)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps({
        "command": "python bench/bench_tree_learning.py " + " ".join(argv or sys.argv[1:]),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": platform.machine(),
        "cpus": os.cpu_count(), "cases": cases, "table": table}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
