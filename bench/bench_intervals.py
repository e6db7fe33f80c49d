"""Interval audit: the certified decentralized intervals of the old and the new solver, side by side.

Run from the repository root::

    python bench/bench_intervals.py --docs         # every problem (about 3.5 min of CPU), rewrites the docs
    python bench/bench_intervals.py --groups chain,games       # a subset, docs untouched

Issue 10's Done-when asks that "the certified intervals of every previous test and benchmark are
unchanged or tighter".  This script computes, for a fixed list of problems, the certified interval
``[lower, upper]`` of the decentralized value with the OLD code (commit ``bd9c134``, the state when
the issue was filed, checked out read-only by ``git worktree add --detach /tmp/tg_old bd9c134``)
and with the NEW code (this checkout).  Each version runs in its own subprocess (this file with
``--worker old|new`` and ``PYTHONPATH`` set to that tree), which reads the problem specs as JSON
on stdin, builds every game itself (the chains with that version's ``chain``; the random games from
dense arrays made once by the current ``random_game``, whose bd9c134 version normalizes transition
rows in another order, an ulp apart) and prints one JSON result per problem; the games'
fingerprints (SHA-256 of the dense rewards, transitions, discount and initial distribution) must
agree between the versions.

Both versions get the same ``tol``, an absolute bound on ``upper - lower`` in reward units.  The old
stochastic solver's ``tol`` was relative (``tol * max(1, reward range)``); every stochastic game here
has rewards in ``[0, 1]``, where the two meanings coincide (the effective absolute tolerance of
each run is recorded).  The new code never gets a wall-clock limit; the old code, whose verify
command had a 3.5 s budget by default, gets ``--old-time-limit`` seconds (120 by default) per solve,
and an old result stopped by it is marked.

Problems (groups):

* ``stages_old``: the stage problems of ``bench/bench_decentralized.py`` at ``bd9c134`` (agreement
  of every member with the adversary plus U[0, 0.2] noise; 2x3, 2x4, 3x3, 4x2; seeds 0-2), tol 1e-7.
* ``stages_new``: stage sizes of the current benchmark (2x3, 2x4, 3x3, 4x3, 5x2, [2, 3, 4] against
  3; random U[0, 1] and agreement plus U[0, 0.1]; seeds 0-2), tol 1e-7 (the larger sizes of that
  benchmark, 2x6, 2x8 and 3x4, are left out: the old code needs minutes for their agreement stages).
* ``chain``: chain(m, n, k) for (m, n) in {(2, 3), (3, 3), (3, 4)}, k = 1..3, gamma 1/2 and 9/10,
  and the old benchmark's chain(3, 4, 5) at 9/10, the stochastic solver at its default tol 1e-7;
  each interval is also checked against the closed-form E_dec.
* ``verify``: ``teamgames verify prop2 --m 3 --n 4 --k 5 --format json``, its E_dec intervals at
  both discounts.
* ``games``: five small random games of the test suite (each at the test's tol), the 200-state game
  of the old benchmark, and the {0, 1}-reward gamma = 0.99 game of ``bench/bench_binary_rewards.py``
  (seed 0).

Verdicts per problem: ``new ⊆ old`` (new lower >= old lower and new upper <= old upper), whether the
intervals overlap (two sound enclosures of one value must), and the widening
``max(new upper - old upper, old lower - new lower, 0)`` compared with ``tol``.  Writes
``bench/results/bench_intervals.json``; ``--docs`` rewrites the section "Interval audit" of
``docs/benchmarks.md`` from it.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import os
import resource
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "bench_intervals.json"
DOCS_HEADING = "## Interval audit"
OLD_COMMIT = "bd9c134"
OLD_TREE = Path("/tmp/tg_old")
TOL = 1e-7
#: a widening at most this fraction of tol is at the level of floating-point rounding (1e-10 at tol 1e-7)
ROUNDING_LEVEL = 1e-3
GROUPS = ("stages_old", "stages_new", "chain", "verify", "games")
VERIFY_ARGV = ("verify", "prop2", "--m", "3", "--n", "4", "--k", "5", "--format", "json")


# ============================================================================ worker (either version)
def _fingerprint(game: Any) -> str:
    import numpy as np

    h = hashlib.sha256()
    h.update(np.ascontiguousarray(game.reward_tensor(), dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(game.transition_dense(), dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(game.initial, dtype=np.float64).tobytes())
    h.update(str(game.discount).encode())
    return h.hexdigest()[:16]


def _build_game(spec: dict[str, Any]) -> Any:
    import teamgames as tg

    if spec["family"] == "chain":
        return tg.chain(spec["m"], spec["n"], spec["k"], Fraction(spec["gamma"]))
    if spec["family"] == "arrays":
        return tg.TeamGame.from_arrays(reward=spec["reward"], transition=spec["transition"],
                                       discount=spec["discount"], initial=spec["initial"])
    raise ValueError(f"family: unknown game family {spec['family']!r}")


def _solve_stage(version: str, spec: dict[str, Any], time_limit: float) -> dict[str, Any]:
    import numpy as np

    from teamgames.decentralized import solve_stage_decentralized

    Q = np.asarray(spec["payoffs"], dtype=np.float64)
    if version == "old":   # bd9c134: ``tol`` was relative, ``abs_tol`` the absolute tolerance
        sol = solve_stage_decentralized(Q, abs_tol=spec["tol"], time_limit=time_limit)
    else:                  # ``tol`` is absolute; never a wall clock
        sol = solve_stage_decentralized(Q, tol=spec["tol"])
    h = hashlib.sha256(Q.tobytes()).hexdigest()[:16]
    return {"lower": float(sol.lower), "upper": float(sol.upper), "status": str(sol.status),
            "tol_abs": spec["tol"], "nodes": int(sol.nodes), "fingerprint": h}


def _solve_game(version: str, spec: dict[str, Any], time_limit: float) -> dict[str, Any]:
    from teamgames.decentralized import solve_decentralized

    game = _build_game(spec["game"])
    kwargs: dict[str, Any] = {"tol": spec["tol"]}
    if version == "old":
        from teamgames.decentralized import _STAGE_STORE  # bd9c134: a process-wide stage store

        _STAGE_STORE.clear()   # each problem solved cold, as in a fresh process
        kwargs["time_limit"] = time_limit
    res = solve_decentralized(game, **kwargs)
    return {"lower": float(res.lower), "upper": float(res.upper), "status": str(res.status),
            "tol_abs": float(res.info.get("tol_abs", spec["tol"])), "nodes": int(res.info["nodes"]),
            "sweeps": res.info["sweeps"], "fingerprint": _fingerprint(game)}


def _run_verify(version: str, spec: dict[str, Any], time_limit: float) -> list[dict[str, Any]]:
    """The CLI of this version; one result per discount of its E_dec numerics."""
    argv = list(spec["argv"]) + (["--dec-time", str(time_limit)] if version == "old" else [])
    proc = subprocess.run([sys.executable, "-m", "teamgames.cli", *argv], capture_output=True,
                          text=True, check=False, cwd=os.environ["PYTHONPATH"])
    if proc.returncode not in (0, 1):   # 1: a claim disagrees, still a report
        raise RuntimeError(f"verify exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
    rep = json.loads(proc.stdout)
    out = []
    for row in rep["numerics"]:
        d = row["decentralized_solver"]
        upper = d["upper"] if d["upper"] is not None else float("inf")
        out.append({"key": f"{spec['key']} gamma={row['gamma_exact']}", "lower": float(d["lower"]),
                    "upper": float(upper), "status": str(d["status"]),
                    "capped_upper": float(d["upper_with_correlated_cap"]), "tol_abs": TOL,
                    "closed_form": row["e_dec_exact"]})
    return out


def worker(version: str, time_limit: float) -> int:
    """Read the problem specs (a JSON list) on stdin, print one JSON result per line."""
    import teamgames

    specs = json.load(sys.stdin)
    print(f"[{version}] teamgames from {teamgames.__file__}", file=sys.stderr, flush=True)
    for spec in specs:
        c0 = time.process_time()
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        try:
            if spec["kind"] == "verify":
                rows = _run_verify(version, spec, time_limit)
            else:
                solve = _solve_stage if spec["kind"] == "stage" else _solve_game
                rows = [{"key": spec["key"], **solve(version, spec, time_limit)}]
        except Exception as exc:  # noqa: BLE001 - recorded as the problem's outcome, never hidden
            rows = [{"key": spec["key"], "error": f"{type(exc).__name__}: {exc}"}]
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = time.process_time() - c0 + (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)
        for row in rows:
            row["cpu_seconds"] = cpu / len(rows)
            print(json.dumps(row), flush=True)
        print(f"[{version}] {spec['key']}: {rows[0].get('status', rows[0].get('error'))} "
              f"({cpu:.1f} s CPU)", file=sys.stderr, flush=True)
    return 0


# ============================================================================ the problems
@dataclass(frozen=True)
class Problem:
    """One audited problem: its key, group, tolerance and the worker's JSON spec."""

    key: str
    group: str
    tol: float
    spec: dict[str, Any]


def _old_coordination_stage(members: int, actions: int, seed: int) -> Any:
    """``coordination_stage`` of ``bench/bench_decentralized.py`` at bd9c134 (that file's generator).

    U[0, 0.2] noise plus 1 where every member plays the adversary's action.
    """
    import numpy as np

    rng = np.random.default_rng(seed)
    Q = rng.uniform(0.0, 0.2, size=(actions,) * members + (actions,))
    for b in range(actions):
        Q[(b,) * members + (b,)] += 1.0
    return Q


def _stage(key: str, group: str, Q: Any) -> Problem:
    return Problem(key, group, TOL, {"kind": "stage", "key": key, "tol": TOL, "payoffs": Q.tolist()})


def _game(key: str, tol: float, game: dict[str, Any], group: str = "games") -> Problem:
    return Problem(key, group, tol, {"kind": "game", "key": key, "tol": tol, "game": game})


def _arrays(game: Any) -> dict[str, Any]:
    """A game as dense arrays, so that both versions solve the very same numbers."""
    shape = (game.n_states, *game.team_actions, game.adversary_actions)
    return {"family": "arrays", "discount": float(game.discount), "initial": game.initial.tolist(),
            "reward": game.reward_tensor().reshape(shape).tolist(),
            "transition": game.transition_dense().reshape(*shape, game.n_states).tolist()}


def _random(key: str, tol: float, *args: Any, **kwargs: Any) -> Problem:
    # built once by the current generator: bd9c134's random_game normalizes the transition rows
    # in another order (entries differ by an ulp), which would make the two games differ
    import teamgames as tg

    return _game(key, tol, _arrays(tg.random_game(*args, **kwargs)))


def problems(groups: list[str]) -> list[Problem]:
    """The fixed list of problems of the chosen groups."""
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_binary_rewards import binary_game
    from bench_decentralized import StageSize, stage_payoffs

    out: list[Problem] = []
    if "stages_old" in groups:
        for (mem, act), seed in itertools.product(((2, 3), (2, 4), (3, 3), (4, 2)), range(3)):
            out.append(_stage(f"bd9c134 coordination {mem}x{act} seed {seed}", "stages_old",
                              _old_coordination_stage(mem, act, seed)))
    if "stages_new" in groups:
        sizes = [StageSize((m,) * n, m) for n, m in ((2, 3), (2, 4), (3, 3), (4, 3), (5, 2))]
        for size, kind, seed in itertools.product(sizes + [StageSize((2, 3, 4), 3)],
                                                  ("random", "agreement"), range(3)):
            out.append(_stage(f"stage {size.label} {kind} seed {seed}", "stages_new",
                              stage_payoffs(size, kind, seed)))
    if "chain" in groups:
        for (m, n), k, g in itertools.product(((2, 3), (3, 3), (3, 4)), (1, 2, 3), ("1/2", "9/10")):
            out.append(_game(f"chain({m}, {n}, {k}) gamma={g}", TOL,
                             {"family": "chain", "m": m, "n": n, "k": k, "gamma": g}, "chain"))
        out.append(_game("chain(3, 4, 5) gamma=9/10 (bd9c134 bench)", TOL,
                         {"family": "chain", "m": 3, "n": 4, "k": 5, "gamma": "9/10"}, "chain"))
    if "verify" in groups:
        out.append(Problem("verify prop2 m3 n4 k5", "verify", TOL,
                           {"kind": "verify", "key": "verify prop2 m3 n4 k5", "argv": list(VERIFY_ARGV)}))
    if "games" in groups:
        out += [
            _random("random_game(6, [2, 3], 2, gamma=0.8, rng=4)", 1e-7, 6, [2, 3], 2, gamma=0.8, rng=4),
            _random("random_game(5, [3, 2], 3, gamma=0.8, rng=1, end 0.05)", 1e-7, 5, [3, 2], 3,
                    gamma=0.8, rng=1, end_probability=0.05),
            _random("random_game(5, [2, 2, 2], 2, gamma=0.5, rng=2, end 0.05)", 1e-7, 5, [2, 2, 2], 2,
                    gamma=0.5, rng=2, end_probability=0.05),
            _random("random_game(20, [2, 3], 3, gamma=0.9, succ 3, rng=1)", 1e-7, 20, [2, 3], 3,
                    gamma=0.9, successors=3, rng=1),
            _random("random_game(40, [2, 3], 3, gamma=0.9, succ 3, rng=4)", 1e-6, 40, [2, 3], 3,
                    gamma=0.9, successors=3, rng=4),
            _random("random_game(200, [3, 3], 3, gamma=0.9, rng=0) (bd9c134 bench)", 1e-7, 200, [3, 3], 3,
                    gamma=0.9, rng=0),
        ]
        out.append(_game("binary_game(0), {0, 1} rewards, gamma 0.99", TOL, _arrays(binary_game(0))))
    return out


def _closed_forms(probs: list[Problem]) -> dict[str, str]:
    """Closed-form E_dec of the chain problems (``teamgames.audit.closed_forms``, derived on paper)."""
    from teamgames.audit.closed_forms import chain_value

    out = {}
    for p in probs:
        g = p.spec.get("game", {})
        if g.get("family") == "chain":
            v = chain_value(g["m"], g["n"], g["k"], Fraction(g["gamma"]), equilibrium="decentralized")
            out[p.key] = str(v)
    return out


# ============================================================================ running and comparing
def ensure_old_tree(tree: Path, commit: str) -> None:
    """Check out ``commit`` read-only at ``tree`` (a detached worktree) unless it is there already."""
    if (tree / "teamgames").is_dir():
        head = subprocess.run(["git", "-C", str(tree), "rev-parse", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        want = subprocess.run(["git", "-C", str(ROOT), "rev-parse", commit], capture_output=True,
                              text=True, check=True).stdout.strip()
        if head != want:
            raise SystemExit(f"{tree} holds {head[:12]}, not {commit}; remove it or pass --old-tree")
        return
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), commit], check=True)


def run_worker(version: str, tree: Path, probs: list[Problem], time_limit: float) -> dict[str, Any]:
    """Run this file as the worker of ``version`` with ``PYTHONPATH=tree``; results by key."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", version,
           "--old-time-limit", str(time_limit)]
    proc = subprocess.run(cmd, input=json.dumps([p.spec for p in probs]), stdout=subprocess.PIPE,
                          text=True, env=env, cwd=str(tree), check=False)
    if proc.returncode != 0:
        raise SystemExit(f"the {version} worker exited {proc.returncode}")
    rows = [json.loads(line) for line in proc.stdout.splitlines() if line.strip()]
    return {r["key"]: r for r in rows}


@dataclass(frozen=True)
class Verdict:
    """How the new interval relates to the old one."""

    subset: bool          # new lower >= old lower and new upper <= old upper
    overlap: bool         # max(lowers) <= min(uppers): two sound enclosures of one value must
    widen_upper: float    # max(0, new upper - old upper)
    widen_lower: float    # max(0, old lower - new lower)
    old_time_limited: bool

    @property
    def widening(self) -> float:
        return max(self.widen_upper, self.widen_lower)

    @property
    def label(self) -> str:
        if not self.overlap:
            return "DISJOINT"
        if self.subset:
            return "new ⊆ old"
        return "wider (overlap)"


def compare(old: dict[str, Any], new: dict[str, Any]) -> Verdict | None:
    """The verdict, or None when either side has no interval (an error)."""
    if "error" in old or "error" in new:
        return None
    return Verdict(
        subset=new["lower"] >= old["lower"] and new["upper"] <= old["upper"],
        overlap=max(old["lower"], new["lower"]) <= min(old["upper"], new["upper"]),
        widen_upper=max(0.0, new["upper"] - old["upper"]),
        widen_lower=max(0.0, old["lower"] - new["lower"]),
        old_time_limited=old.get("status") == "time_limit",
    )


def audit(probs: list[Problem], old: dict[str, Any], new: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per result key (a verify problem gives one per discount)."""
    closed = _closed_forms(probs)
    rows = []
    for p in probs:
        keys = [k for k in new if k == p.key or k.startswith(p.key + " gamma=")] or [p.key]
        for key in keys:
            o = old.get(key, {"key": key, "error": "no result"})
            n = new.get(key, {"key": key, "error": "no result"})
            v = compare(o, n)
            row: dict[str, Any] = {"problem": key, "group": p.group, "tol": p.tol, "old": o, "new": n,
                                   "verdict": None if v is None else {**asdict(v), "label": v.label,
                                                                      "widening": v.widening,
                                                                      "widening_over_tol": v.widening / p.tol}}
            if n.get("fingerprint") is not None and o.get("fingerprint") is not None:
                row["same_game"] = n["fingerprint"] == o["fingerprint"]
            cf = closed.get(key) or n.get("closed_form")
            if cf is not None:
                f = float(Fraction(cf))
                row["closed_form"] = cf
                row["contains_closed_form"] = {side: "error" not in r and r["lower"] <= f <= r["upper"]
                                               for side, r in (("old", o), ("new", n))}
            rows.append(row)
    return rows


# ============================================================================ report
def _interval(r: dict[str, Any]) -> str:
    if "error" in r:
        return f"error: {r['error'][:60]}"
    return f"[{r['lower']:.12g}, {r['upper']:.12g}] {r['status']}"


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts of the verdicts and the largest widening relative to tol."""
    judged = [r for r in rows if r["verdict"] is not None]
    wider = [r for r in judged if not r["verdict"]["subset"]]
    worst = max(wider, key=lambda r: r["verdict"]["widening_over_tol"], default=None)
    return {
        "problems": len(rows), "judged": len(judged), "errors": len(rows) - len(judged),
        "subset": sum(r["verdict"]["subset"] for r in judged), "wider": len(wider),
        "wider_at_rounding_level": sum(r["verdict"]["widening_over_tol"] <= ROUNDING_LEVEL for r in wider),
        "wider_beyond_tol": sum(r["verdict"]["widening_over_tol"] > 1.0 for r in wider),
        "wider_above_rounding": {r["problem"]: r["verdict"]["widening_over_tol"] for r in wider
                                 if r["verdict"]["widening_over_tol"] > ROUNDING_LEVEL},
        "certified": {side: sum("error" not in r[side] and r[side]["upper"] - r[side]["lower"]
                                <= r[side]["tol_abs"] for r in rows) for side in ("old", "new")},
        "disjoint": sum(not r["verdict"]["overlap"] for r in judged),
        "old_time_limited": sum(r["verdict"]["old_time_limited"] for r in judged),
        "max_widening_over_tol": None if worst is None else worst["verdict"]["widening_over_tol"],
        "max_widening_problem": None if worst is None else worst["problem"],
        "different_games": [r["problem"] for r in rows if r.get("same_game") is False],
        "closed_form_missed": [f"{r['problem']} ({side})" for r in rows
                               for side, ok in r.get("contains_closed_form", {}).items() if not ok],
    }


def render(data: dict[str, Any]) -> str:
    """The markdown table and the summary."""
    lines = ["| problem | tol | old (bd9c134) [lower, upper] status | new [lower, upper] status | verdict | "
             "widening / tol | CPU s old, new |", "|---|---:|---|---|---|---:|---:|"]
    for r in data["rows"]:
        v = r["verdict"]
        verdict = "-" if v is None else v["label"] + (" (old: time limit)" if v["old_time_limited"] else "")
        widen = "-" if v is None or v["subset"] else f"{v['widening_over_tol']:.3g}"
        cpu = f"{r['old'].get('cpu_seconds', float('nan')):.1f}, {r['new'].get('cpu_seconds', float('nan')):.1f}"
        lines.append(f"| {r['problem']} | {r['tol']:g} | {_interval(r['old'])} | {_interval(r['new'])} | "
                     f"{verdict} | {widen} | {cpu} |")
    s = data["summary"]
    above = ", ".join(f"{k} {v:.3g}" for k, v in s["wider_above_rounding"].items()) or "none"
    lines += ["", f"{s['subset']} of {s['judged']} problems: new ⊆ old (unchanged or tighter); {s['wider']} "
              f"wider: {s['wider_at_rounding_level']} by at most {ROUNDING_LEVEL:g} x tol (rounding of the "
              f"exact strategies and of the dual bounds), above that (widening / tol): {above}; "
              f"{s['wider_beyond_tol']} by more than tol (largest widening "
              f"{'-' if s['max_widening_over_tol'] is None else format(s['max_widening_over_tol'], '.3g')}"
              f" x tol, {s['max_widening_problem'] or '-'}); {s['disjoint']} disjoint; "
              f"{s['errors']} without an interval; {s['old_time_limited']} old results stopped by the old "
              f"code's time limit ({data['meta']['old_time_limit']:g} s).  Certified to tol (gap <= tol): "
              f"old {s['certified']['old']}, new {s['certified']['new']} of {s['problems']}."]
    if s["different_games"]:
        lines.append(f"Games built differently by the two versions: {', '.join(s['different_games'])}.")
    if s["closed_form_missed"]:
        lines.append(f"Intervals missing the closed-form E_dec: {', '.join(s['closed_form_missed'])}.")
    return "\n".join(lines)


def docs_section(data: dict[str, Any]) -> str:
    """The section "Interval audit" of ``docs/benchmarks.md``, from the JSON."""
    m = data["meta"]
    return (f"{DOCS_HEADING}\n\nProduced by `{m['command']}` (JSON: `bench/results/bench_intervals.json`; "
            f"run {m['date']}, new code at {m['new_commit']}).  Issue 10 asks that the certified "
            "decentralized intervals of every earlier test and benchmark be unchanged or tighter: each "
            f"problem is solved by the code of commit {OLD_COMMIT} (the state when the issue was filed) "
            "and by the current code, each in its own process, with the same absolute `tol` (the games "
            "have rewards in [0, 1], where the old relative `tol` means the same).  The new code has no "
            f"wall-clock limit; the old one had {m['old_time_limit']:g} s per solve (marked where it "
            "stopped there).  `new ⊆ old`: new lower >= old lower and new upper <= old upper; otherwise "
            "the widening `max(new upper - old upper, old lower - new lower)` is given in units of tol.  "
            "Groups: " + ", ".join(m["groups"]) + ".\n\n" + render(data) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--groups", default=",".join(GROUPS), help=f"comma-separated subset of {GROUPS}")
    ap.add_argument("--old-tree", type=Path, default=OLD_TREE, help=f"checkout of {OLD_COMMIT}")
    ap.add_argument("--old-time-limit", type=float, default=120.0, help="seconds per old solve (default 120)")
    ap.add_argument("--output", type=Path, default=RESULTS, help="the JSON written")
    ap.add_argument("--docs", action="store_true", help=f"rewrite the section {DOCS_HEADING!r} from the JSON")
    ap.add_argument("--worker", choices=("old", "new"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker is not None:
        return worker(args.worker, args.old_time_limit)
    groups = [g for g in args.groups.split(",") if g]
    if unknown := set(groups) - set(GROUPS):
        ap.error(f"--groups: unknown {sorted(unknown)}")
    sys.path.insert(0, str(ROOT))
    ensure_old_tree(args.old_tree, OLD_COMMIT)
    probs = problems(groups)
    print(f"{len(probs)} problems; old code at {args.old_tree}, new at {ROOT}", flush=True)
    old = run_worker("old", args.old_tree, probs, args.old_time_limit)
    new = run_worker("new", ROOT, probs, args.old_time_limit)
    rows = audit(probs, old, new)
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, check=True).stdout.strip()
    command = "python bench/bench_intervals.py" + ("" if args.groups == ",".join(GROUPS) else
                                                   f" --groups {args.groups}") + (" --docs" if args.docs else "")
    meta = {"command": command, "old_commit": OLD_COMMIT, "new_commit": commit, "groups": groups,
            "old_time_limit": args.old_time_limit, "tol_default": TOL, "cpus": os.cpu_count(),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    data = {"meta": meta, "rows": rows, "summary": summary(rows)}
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    print(render(data))
    if args.docs:
        from _docs import replace_section

        replace_section(DOCS_HEADING, docs_section(json.loads(args.output.read_text(encoding="utf-8"))))
        print(f"rewrote the section {DOCS_HEADING!r} of docs/benchmarks.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
