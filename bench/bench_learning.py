"""Benchmark of the tabular team learners: reaching E_cor with a signal, E_dec without, and the paper's
NP/VA/GV/GM robustness experiment.

Run from the repository root::

    python bench/bench_learning.py                  # both parts (about 10 minutes on 2 cores)
    python bench/bench_learning.py --part reach     # part 1 only
    python bench/bench_learning.py --quick          # a smoke run: 2 seeds, short runs, no files

1. **Reaching each equilibrium** (``bench/results/bench_learning.json``): on every game of
   :func:`teamgames.learning.experiment.benchmark_games`, five seeds of

   * ``NP``  -- independent Q-learning, no signal (``train_q(signal=1)``);
   * ``GV``  -- with the signal ``z`` (``K`` levels), no MI term;
   * ``GM``  -- with the signal and the MI term, ``lambda_I = 0.1``;
   * ``GM-raw`` -- the same with the raw, unnormalized MI weight (``normalize_mi=False``);
   * ``GV-pure``, ``GM-pure`` -- GV and GM against the *pure* best response (ties broken by action
     order, as policy iteration returns it) instead of the uniform mixture of tied best responses;
   * ``GV-learn``, ``GM-learn`` -- GV and GM trained against the tabular learning adversary;
   * ``PG``  -- independent policy gradient against the exact best response (IPGmax), no signal;

   Q-learners against the exact best-response adversary unless stated, 1,000,000 environment steps; PG 3000
   iterations.  Every final policy is measured with the exact worst-case value and compared with
   ``E_cor`` (:func:`teamgames.solve_correlated`) and ``E_dec`` (:func:`teamgames.solve_decentralized`,
   certified interval).  Targets: GM >= 95 % of ``E_cor``; PG >= 95 % of ``E_dec`` and never above
   its certified upper bound (+1e-9); each run within 30 s of training.

2. **The paper's experiment** (``bench/results/bench_learning_experiment.json``, figures
   ``docs/figures/learning_fig2_eq2.png`` and ``docs/figures/learning_fig3_random.png``):
   :func:`teamgames.learning.experiment.run_experiment` with training mistake rate 0.3, five seeds,
   tested at 0-50 %.

Tables are printed and written into ``docs/learning.md`` between its ``bench_learning`` markers.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "bench" / "results" / "bench_learning.json"
RESULTS_EXP = ROOT / "bench" / "results" / "bench_learning_experiment.json"
DOCS = ROOT / "docs" / "learning.md"
FIG2 = ROOT / "docs" / "figures" / "learning_fig2_eq2.png"
FIG3 = ROOT / "docs" / "figures" / "learning_fig3_random.png"
FIG_CURVES = ROOT / "docs" / "figures" / "learning_curves.png"
LEARNERS = ("NP", "GV", "GM", "GM-raw", "GV-pure", "GM-pure", "GV-learn", "GM-learn", "PG")
ADVERSARY_OF = {"learn": "learning", "pure": "best-response-pure"}
TRAIN_SECONDS_LIMIT = 30.0
TARGET = 0.95


def _run_one(label: str, learner: str, seed: int, q_steps: int, pg_iters: int) -> dict[str, Any]:
    from teamgames.learning import train_pg, train_q
    from teamgames.learning.experiment import benchmark_games

    eg = next(g for g in benchmark_games() if g.label == label)
    if learner == "PG":
        res = train_pg(eg.game, iterations=pg_iters, rng=seed)
    else:
        K = 1 if learner == "NP" else eg.signal  # GV, GM and their variants use the signal
        res = train_q(eg.game, signal=K, mi=0.1 if learner.startswith("GM") else 0.0, steps=q_steps,
                      normalize_mi=learner != "GM-raw",
                      adversary=ADVERSARY_OF.get(learner.rsplit("-", 1)[-1], "best-response"), rng=seed)
    return {"game": label, "learner": learner, "seed": seed, "value": res.value,
            "seconds": res.seconds, "steps": res.steps,
            "curve_steps": res.curve_steps.tolist(), "curve_values": res.curve_values.tolist()}


def _equilibria() -> dict[str, dict[str, float]]:
    from teamgames.learning import equilibrium_values
    from teamgames.learning.experiment import benchmark_games

    out = {}
    for eg in benchmark_games():
        c, d, du = equilibrium_values(eg.game)
        out[eg.label] = {"e_cor": c, "e_dec": d, "e_dec_upper": du, "signal": eg.signal,
                         "name": eg.game.name}
    return out


def _fmt(vals: list[float]) -> str:
    return f"{np.median(vals):.3f} [{min(vals):.3f}, {max(vals):.3f}]"


def reach(seeds: list[int], q_steps: int, pg_iters: int, n_jobs: int) -> dict[str, Any]:
    from joblib import Parallel, delayed

    eq = _equilibria()
    tasks = [(g, ln, s) for g in eq for ln in LEARNERS for s in seeds]
    runs = Parallel(n_jobs=n_jobs)(delayed(_run_one)(g, ln, s, q_steps, pg_iters) for g, ln, s in tasks)
    summary = []
    for g, e in eq.items():
        for ln in LEARNERS:
            rs = [r for r in runs if r["game"] == g and r["learner"] == ln]
            fc = [r["value"] / e["e_cor"] for r in rs]
            fd = [r["value"] / e["e_dec"] for r in rs]
            pos = [(r["value"] - e["e_dec"]) / (e["e_cor"] - e["e_dec"]) for r in rs]
            over = max(r["value"] - e["e_dec_upper"] for r in rs)
            row = {"game": g, "learner": ln, "signal": 1 if ln in ("NP", "PG") else e["signal"],
                   "frac_e_cor": fc, "frac_e_dec": fd, "position": pos,
                   "max_above_e_dec_upper": over,
                   "max_seconds": max(r["seconds"] for r in rs),
                   "median_seconds": float(np.median([r["seconds"] for r in rs]))}
            if ln == "GM":
                row["target"] = f">= {TARGET:.0%} of E_cor"
                row["met"] = bool(min(fc) >= TARGET)
            elif ln == "PG":
                row["target"] = f">= {TARGET:.0%} of E_dec, <= E_dec upper"
                row["met"] = bool(min(fd) >= TARGET and over <= 1e-9)
            else:
                row["target"] = "measured"
                row["met"] = None
            row["within_time"] = bool(row["max_seconds"] <= TRAIN_SECONDS_LIMIT)
            summary.append(row)
    return {"equilibria": eq, "runs": runs, "summary": summary, "seeds": seeds,
            "q_steps": q_steps, "pg_iterations": pg_iters}


def reach_table(res: dict[str, Any]) -> str:
    lines = ["| game | E_cor | E_dec | learner | K | value / E_cor, median [min, max] | "
             "value / E_dec | (value - E_dec) / (E_cor - E_dec) | train s (max) | target | met |",
             "|" + "---|" * 11]
    for r in res["summary"]:
        e = res["equilibria"][r["game"]]
        met = "" if r["met"] is None else ("yes" if r["met"] else "**no**")
        lines.append(f"| {r['game']} | {e['e_cor']:.4f} | {e['e_dec']:.4f} | {r['learner']} | {r['signal']} | "
                     f"{_fmt(r['frac_e_cor'])} | {_fmt(r['frac_e_dec'])} | {_fmt(r['position'])} | "
                     f"{r['median_seconds']:.1f} ({r['max_seconds']:.1f}) | {r['target']} | {met} |")
    return "\n".join(lines)


def curves_figure(res: dict[str, Any], path: Path) -> None:
    """Learning curves (teamgames.plot.learning_curves): Q-learners on top, PG below, one column per game."""
    from matplotlib.figure import Figure

    from teamgames.plot import learning_curves, save_figure

    games = list(res["equilibria"])
    fig = Figure(figsize=(4.2 * len(games), 7.5))
    axes = fig.subplots(2, len(games), squeeze=False)
    for col, g in enumerate(games):
        e = res["equilibria"][g]
        for row, learners in enumerate((("NP", "GV", "GM", "GV-learn", "GM-learn"), ("PG",))):
            runs = [r for r in res["runs"] if r["game"] == g and r["learner"] in learners]
            objs = [{"format": "teamgames.run/1", "e_cor": e["e_cor"], "e_dec": e["e_dec"],
                     "curve": {"steps": r["curve_steps"], "worst_case_value": r["curve_values"]}}
                    for r in runs]
            ax = axes[row][col]
            learning_curves(objs, labels=[r["learner"] for r in runs], ax=ax)
            ax.set_title(f"{g}: " + ("Q-learners" if row == 0 else "IPGmax"), fontsize=9)
            ax.set_xlabel("environment steps" if row == 0 else "gradient iterations", fontsize=8)
            ax.set_ylabel("exact worst-case value", fontsize=8)
            ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, path)


def experiment(seeds: list[int], q_steps: int, n_jobs: int) -> dict[str, Any]:
    from teamgames.learning.experiment import benchmark_games, run_experiment

    return run_experiment(benchmark_games(), seeds=seeds, steps=q_steps, n_jobs=n_jobs, horizon=10)


def update_docs(section: str, text: str) -> None:
    doc = DOCS.read_text(encoding="utf-8")
    start, end = f"<!-- bench_learning:{section} -->", f"<!-- /bench_learning:{section} -->"
    pat = re.compile(re.escape(start) + ".*?" + re.escape(end), re.S)
    if not pat.search(doc):
        raise SystemExit(f"{DOCS}: markers {start} .. {end} not found")
    DOCS.write_text(pat.sub(lambda _: f"{start}\n{text}\n{end}", doc), encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--part", choices=("reach", "experiment", "all"), default="all")
    p.add_argument("--quick", action="store_true", help="2 seeds, short runs, no files written")
    p.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    args = p.parse_args(argv)
    seeds = [0, 1] if args.quick else [0, 1, 2, 3, 4]
    q_steps = 200_000 if args.quick else 1_000_000
    pg_iters = 500 if args.quick else 3000
    machine = {"cpus": os.cpu_count(), "platform": platform.platform(),
               "python": platform.python_version(), "numpy": np.__version__}
    ok = True
    if args.part in ("reach", "all"):
        t0 = time.perf_counter()
        res = reach(seeds, q_steps, pg_iters, args.jobs)
        res.update({"benchmark": "bench_learning", "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
                    "machine": machine, "wall_seconds": time.perf_counter() - t0})
        text = reach_table(res)
        print(text, flush=True)
        ok = all(r["met"] is not False and r["within_time"] for r in res["summary"])
        if not args.quick:
            RESULTS.write_text(json.dumps(res, indent=1) + "\n")
            curves_figure(res, FIG_CURVES)
            update_docs("reach", text)
            print(f"wrote {RESULTS.relative_to(ROOT)}, {FIG_CURVES.relative_to(ROOT)}")
    if args.part in ("experiment", "all"):
        from teamgames.learning.experiment import experiment_figures, experiment_tables
        from teamgames.plot import save_figure

        t0 = time.perf_counter()
        data = experiment(seeds, q_steps, args.jobs)
        eq = _equilibria()
        data.update({"benchmark": "bench_learning_experiment", "machine": machine,
                     "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
                     "wall_seconds": time.perf_counter() - t0, "equilibria": eq})
        e_cor = {g: e["e_cor"] for g, e in eq.items()}
        e_dec = {g: e["e_dec"] for g, e in eq.items()}
        tables = experiment_tables(data, e_cor=e_cor)
        for k, v in tables.items():
            print(f"\n{k}\n{v}", flush=True)
        if not args.quick:
            RESULTS_EXP.write_text(json.dumps(data, indent=1) + "\n")
            figs = experiment_figures(data, e_cor=e_cor, e_dec=e_dec)
            save_figure(figs["figure2"], FIG2)
            save_figure(figs["figure3"], FIG3)
            for k, v in tables.items():
                update_docs(k, v)
            print(f"wrote {RESULTS_EXP.relative_to(ROOT)}, {FIG2.relative_to(ROOT)}, {FIG3.relative_to(ROOT)}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
