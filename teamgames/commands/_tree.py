"""The command line on game trees (``teamgames.tree/1`` files): import, show, solve.

* ``game import SPEC --team 0,1 --adversary 2 -o FILE`` writes a tree file for an OpenSpiel game
  with hidden information (or any game with ``--model tree``), or for a Gambit ``.efg`` file
  (``SPEC`` ending in ``.efg``; players numbered from 1 as in the file);
* ``game show FILE`` on a tree file: players, information sets, sequences, nodes and leaves;
* ``solve FILE --equilibrium correlated|communication|decentralized|both|all`` on a tree file:
  TMECor (``correlated``), TMECom (``communication``), TME (``decentralized``: the members'
  independent behavioral strategies, :func:`teamgames.tree.uncorrelated.solve_uncorrelated`, a team
  of one or two members; a larger team is refused); ``both`` is TMECor and TME, ``all`` the three;
  ``--max-iter`` is TME's branch-and-bound node limit; ``--save-policy FILE`` writes the TMECor
  distribution as a ``teamgames.tree-strategy/1`` file;
* ``evaluate FILE STRATEGY`` on a tree file: the exact worst case of a ``teamgames.tree-strategy/1``
  team strategy (profiles or behavioral).

JSON output of ``solve`` (``--format json``): ``{"game": name, "equilibrium": ..., "correlated":
{...}, "communication": {...}, "decentralized": {...}, "difference": {...}, "ratio": {...},
"versus_decentralized": {...}}`` with the values asked for, each
:meth:`teamgames.tree.results.TreeSolveResult.to_json` (``lower``, ``upper``, ``status``,
``exact``, ...); ``difference`` (TMECom - TMECor: ``lower``, ``upper``) and ``ratio`` (TMECom /
TMECor, null with a ``reason`` unless both lower bounds are positive) when both values are
computed; ``versus_decentralized`` when TME and another value are computed: per other value
(``"correlated"``, ``"communication"``) its ``difference`` (that value - TME) and ``ratio`` (that
value / TME), in the same form.
"""

from __future__ import annotations

import argparse
from typing import Any

from ._common import emit, format_table

__all__ = ["add_import_options", "wants_tree", "run_import", "run_show", "run_solve", "run_evaluate",
           "tree_summary", "TREE_EQUILIBRIA"]

#: The values each ``--equilibrium`` asks for on a tree, in the order they are printed.
TREE_EQUILIBRIA = {"correlated": ("correlated",), "communication": ("communication",),
                   "decentralized": ("decentralized",), "both": ("correlated", "decentralized"),
                   "all": ("correlated", "communication", "decentralized")}
_LABEL = {"correlated": "TMECor", "communication": "TMECom", "decentralized": "TME"}


def add_import_options(p: argparse.ArgumentParser) -> None:
    """``--model`` and ``--max-nodes`` of ``game import``."""
    p.add_argument("--model", choices=("stochastic", "tree"), default=None,
                   help="write a teamgames.game/1 stochastic game or a teamgames.tree/1 game tree "
                        "(default: tree for a game with hidden information, else stochastic)")
    p.add_argument("--max-nodes", type=int, default=None,
                   help="tree model: refuse games with more tree nodes (default: 5000000)")


def wants_tree(args: argparse.Namespace) -> bool:
    """Whether ``game import`` writes a tree: ``--model tree``, or a game with hidden information."""
    if args.spec.endswith(".efg"):
        return True
    if args.model is not None:
        return bool(args.model == "tree")
    from ..openspiel import _load, _pyspiel

    pyspiel = _pyspiel()
    info = _load(pyspiel, args.spec).get_type().information
    return bool(info not in (pyspiel.GameType.Information.PERFECT_INFORMATION,
                             pyspiel.GameType.Information.ONE_SHOT))


def run_import(args: argparse.Namespace) -> int:
    """Import the OpenSpiel game as a tree and write it."""
    import sys

    from ..errors import GameValidationError
    from ..openspiel_tree import MAX_IMPORT_NODES, import_openspiel_tree
    from ..tree.format import dumps_tree, save_tree, tree_to_json
    from ._output import check_output

    if args.max_nodes is not None and args.max_nodes < 1:
        raise GameValidationError("--max-nodes: must be at least 1")
    if args.output != "-":
        check_output(args.output)
    limit = MAX_IMPORT_NODES if args.max_nodes is None else args.max_nodes
    if args.spec.endswith(".efg"):
        from ..gambit import load_gambit

        if args.model == "stochastic":
            raise GameValidationError("--model stochastic: a .efg file is imported as a game tree")
        tree = load_gambit(args.spec, team=args.team, adversary=args.adversary)
    else:
        tree = import_openspiel_tree(args.spec, team=args.team, adversary=args.adversary,
                                     max_nodes=limit)
    if args.output == "-":
        sys.stdout.write(dumps_tree(tree_to_json(tree)))
        return 0
    save_tree(tree, args.output)
    info = {"written": args.output, **tree_summary(tree)}
    emit(args, info, lambda: f"wrote {args.output}: {tree.name}, {tree.n_nodes} nodes, "
                             f"{tree.n_infosets} information sets, "
                             f"{'exact' if tree.is_exact else 'float'}")
    return 0


def tree_summary(tree: Any) -> dict[str, Any]:
    """The JSON summary of a tree (``game show --format json``).

    Keys: ``name``, ``format`` (``"teamgames.tree/1"``), ``team_size``, ``players`` (one entry per
    player: ``player``, ``role``, ``infosets``, ``sequences``), ``nodes``, ``leaves``,
    ``chance_nodes``, ``decision_nodes``, ``exact``, ``team_observations``, ``payoff_min``,
    ``payoff_max``, ``metadata``.
    """
    import numpy as np

    from ..tree.model import NodeKind

    players = []
    for p in range(tree.n_players):
        isets = tree.infosets_of(p)
        players.append({"player": p, "role": "adversary" if p == tree.adversary else "member",
                        "infosets": int(isets.size),
                        "sequences": 1 + int(tree.infoset_actions[isets].sum())})
    leaves = tree.leaves
    pay = tree.payoff[leaves]
    return {
        "name": tree.name, "format": "teamgames.tree/1", "team_size": tree.n_team, "players": players,
        "nodes": tree.n_nodes, "leaves": int(leaves.size),
        "chance_nodes": int(np.count_nonzero(tree.kind == NodeKind.CHANCE)),
        "decision_nodes": int(np.count_nonzero(tree.kind == NodeKind.DECISION)),
        "exact": tree.is_exact, "team_observations": tree.has_team_keys,
        "payoff_min": float(pay.min()) if pay.size else 0.0,
        "payoff_max": float(pay.max()) if pay.size else 0.0,
        "metadata": dict(tree.metadata),
    }


def _summary_text(info: dict[str, Any]) -> str:
    from ..errors import printable

    rows: list[list[Any]] = [
        ["name", printable(info["name"])[:80]],
        ["model", f"game tree ({info['format']}), team of {info['team_size']} against one adversary"],
    ]
    for p in info["players"]:
        rows.append([f"player {p['player']} ({p['role']})",
                     f"{p['infosets']} information sets, {p['sequences']} sequences"])
    rows += [
        ["nodes", f"{info['nodes']} ({info['decision_nodes']} decision, {info['chance_nodes']} chance, "
                  f"{info['leaves']} leaves)"],
        ["exact", "yes (rational data)" if info["exact"] else "no (floats)"],
        ["team observations", "yes (the communication value applies)" if info["team_observations"]
         else "no (the communication value needs them)"],
        ["payoff range", f"{info['payoff_min']:.6g} .. {info['payoff_max']:.6g}"],
    ]
    if "source" in info["metadata"]:
        rows.append(["source", printable(info["metadata"]["source"])[:80]])
    return format_table(rows)


def run_show(args: argparse.Namespace) -> int:
    """``game show`` on a tree file."""
    from ..tree.format import load_tree

    tree = load_tree(args.game, memory_limit=getattr(args, "memory_limit", None))
    info = tree_summary(tree)
    emit(args, info, lambda: _summary_text(info))
    return 0


def _check_solve_options(args: argparse.Namespace) -> None:
    """Refuse by name the ``solve`` options that do not apply to a tree."""
    from ..errors import GameValidationError

    eqs = TREE_EQUILIBRIA[args.equilibrium]
    fixed = {"method": None, "backend": "simplex", "jobs": 1, "scheduler": None, "family": None}
    if "decentralized" not in eqs:
        fixed["max_iter"] = None
    if args.save_policy is not None and "correlated" not in eqs:
        raise GameValidationError("--save-policy: writes a tree's TMECor distribution; use "
                                  "--equilibrium correlated, both or all")
    for name, default in fixed.items():
        if getattr(args, name, default) != default:
            if name == "max_iter":
                raise GameValidationError("--max-iter: on a game tree it is TME's node limit "
                                          "(--equilibrium decentralized, both or all)")
            raise GameValidationError(f"--{name.replace('_', '-')}: does not apply to a game tree")


def _check_team(tree: Any, eqs: tuple[str, ...]) -> None:
    """TME is computed for a team of one or two members: refuse a larger team in one line."""
    from ..errors import GameValidationError

    if "decentralized" in eqs and tree.n_team > 2:
        raise GameValidationError(
            f"--equilibrium: the decentralized value (TME) of a tree is computed for a team of 1 or 2 "
            f"members (a bilinear program); this tree's team has {tree.n_team}; use correlated or "
            f"communication")


def _interval(a: Any, b: Any) -> dict[str, Any]:
    """``a - b`` and ``a / b`` (e.g. TMECom - TMECor) from the two certified intervals."""
    diff = {"lower": a.lower - b.upper, "upper": a.upper - b.lower}
    ratio: dict[str, Any] = {"lower": None, "upper": None, "reason": None}
    if a.lower > 0 and b.lower > 0:
        ratio.update(lower=a.lower / b.upper, upper=a.upper / b.lower)
    else:
        ratio["reason"] = "a lower bound is not positive, so the ratio is not meaningful"
    return {"difference": diff, "ratio": ratio}


def _line(label: str, res: Any) -> str:
    from ..numerics import fraction_str

    ex = f", exact {fraction_str(res.exact)}" if res.exact is not None else ""
    status = "certified" if res.certified else f"not certified: {res.status}"
    return f"{label}: {res.value:.10g} in [{res.lower:.10g}, {res.upper:.10g}] ({status}{ex})"


def _solve_all(args: argparse.Namespace, tree: Any, eqs: tuple[str, ...]) -> dict[str, Any]:
    """The values asked for, each certified (TME reuses the TMECor result for its cap)."""
    from ..tree.communication import solve_communication
    from ..tree.correlated import solve_correlated
    from ..tree.uncorrelated import MAX_NODES, solve_uncorrelated
    from ._common import native_stdout_to_stderr

    results: dict[str, Any] = {}
    with native_stdout_to_stderr(args.format == "json"):
        for eq in eqs:
            if eq == "correlated":
                results[eq] = solve_correlated(tree, tol=args.tol, exact=args.exact,
                                               time_limit=args.time_limit)
            elif eq == "communication":
                results[eq] = solve_communication(tree, tol=args.tol, exact=args.exact)
            else:
                nodes = MAX_NODES if args.max_iter is None else args.max_iter
                results[eq] = solve_uncorrelated(tree, tol=args.tol, exact=args.exact, max_nodes=nodes,
                                                 time_limit=args.time_limit,
                                                 correlated=results.get("correlated"))
    return results


def _compare_lines(results: dict[str, Any], high: str, low: str, cmp: dict[str, Any]) -> list[str]:
    """``HIGH - LOW`` always, ``HIGH / LOW`` only where both lower bounds are positive."""
    from ..numerics import fraction_str

    a, b = results[high], results[low]
    d, r = cmp["difference"], cmp["ratio"]
    exact = (f", exact {fraction_str(a.exact - b.exact)}"
             if a.exact is not None and b.exact is not None else "")
    lines = [f"{_LABEL[high]} - {_LABEL[low]}: in [{d['lower']:.6g}, {d['upper']:.6g}]{exact}"]
    if r["lower"] is not None:
        lines.append(f"{_LABEL[high]} / {_LABEL[low]}: in [{r['lower']:.6g}, {r['upper']:.6g}]")
    return lines


def run_solve(args: argparse.Namespace) -> int:
    """``solve`` on a tree file: TMECor, TMECom and/or TME, certified."""
    from ..errors import GameValidationError
    from ..tree.format import load_tree

    _check_solve_options(args)
    eqs = TREE_EQUILIBRIA[args.equilibrium]
    tree = load_tree(args.game, memory_limit=getattr(args, "memory_limit", None))
    if args.exact and not tree.is_exact:
        raise GameValidationError("--exact needs a tree whose probabilities and payoffs are exact")
    _check_team(tree, eqs)
    results = _solve_all(args, tree, eqs)
    data: dict[str, Any] = {"game": tree.name, "equilibrium": args.equilibrium}
    for eq, res in results.items():
        data[eq] = res.to_json()
    pairs = [(h, lo) for h, lo in (("communication", "correlated"), ("correlated", "decentralized"),
                                   ("communication", "decentralized")) if h in results and lo in results]
    compared = {pair: _interval(results[pair[0]], results[pair[1]]) for pair in pairs}
    if ("communication", "correlated") in compared:
        data.update(compared[("communication", "correlated")])
    versus = {h: c for (h, lo), c in compared.items() if lo == "decentralized"}
    if versus:
        data["versus_decentralized"] = versus

    def text() -> str:
        labels = {"correlated": "TMECor (correlated)", "communication": "TMECom (communication)",
                  "decentralized": "TME (decentralized)"}
        lines = [_line(labels[eq], res) for eq, res in results.items()]
        for pair, cmp in compared.items():
            lines += _compare_lines(results, *pair, cmp)
        if any(cmp["ratio"]["lower"] is None for cmp in compared.values()):
            lines.append("ratios: shown only where both lower bounds are positive")
        rows = [[eq, str(res.status), f"{res.gap:.3g}", res.method, str(res.iterations),
                 f"{res.seconds:.3f}"] for eq, res in results.items()]
        lines += ["", format_table(rows, header=["value", "status", "gap", "method", "iterations",
                                                 "seconds"]),
                  f"game: {tree.name[:70]} ({tree.n_nodes} nodes, {tree.n_infosets} information sets)"]
        return "\n".join(lines)

    if args.save_policy is not None:
        from ..tree.strategy_format import save_strategy

        save_strategy(results["correlated"].team_strategy, tree, args.save_policy)
    if args.output:  # -o: the command's JSON result, as for a stochastic game
        from ._output import write_json_result

        if write_json_result(args.output, data, inputs=[args.game]):
            return 0
    emit(args, data, text)
    return 0


def run_evaluate(args: argparse.Namespace) -> int:
    """``evaluate TREE STRATEGY``: the exact worst case of a team strategy on a tree."""
    from ..errors import GameValidationError
    from ..numerics import fraction_str
    from ..tree.evaluate import worst_case
    from ..tree.format import load_tree
    from ..tree.strategy_format import load_strategy

    tree = load_tree(args.game, memory_limit=getattr(args, "memory_limit", None))
    if args.exact and not tree.is_exact:
        raise GameValidationError("--exact needs a tree whose probabilities and payoffs are exact")
    strategy = load_strategy(args.policy, tree, memory_limit=getattr(args, "memory_limit", None))
    res = worst_case(tree, strategy, exact=True if args.exact else None)
    kind = "behavioral" if isinstance(strategy, list) else "profiles"
    data = {"game": tree.name, "kind": kind, "value": res.value, "exact": fraction_str(res.exact),
            "best_response": {tree.infoset_names[i]: tree.action_labels[i][a]
                              for i, a in res.adversary_actions.items()}}
    exact = f" (exact {fraction_str(res.exact)})" if res.exact is not None else " (a proven lower bound)"
    emit(args, data, lambda: f"worst-case value: {res.value:.10g}{exact}\nstrategy: {kind}, "
                             f"adversary best response at {len(res.adversary_actions)} information sets")
    if args.output is not None:
        import json

        from ..io.writing import write_text
        from ._common import jsonable

        write_text(args.output, json.dumps(jsonable(data), indent=2) + "\n")
    return 0
