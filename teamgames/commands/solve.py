"""``teamgames solve GAME_OR_FAMILY``: certified correlated and/or decentralized values.

Text output, answer first (:mod:`teamgames.commands._solve_text`): the game and its discount, one
row per quantity (``E_cor``, ``E_dec``, and with ``--equilibrium both`` ``E_cor - E_dec`` always and
``E_cor / E_dec`` where both values are certified positive) with the value, the certified interval,
the status and whether it is proven exactly; the exact check in one wording; the solvers' work;
then the per-state tables (for games of at most 20 states, or with ``--per-state``).

JSON output (``--format json``, or ``-o FILE``; ``-o -`` writes it to stdout instead of the text),
one object.  For one equilibrium it is :meth:`teamgames.results.SolveResult.to_json`
(``equilibrium``, ``value``, ``lower``, ``upper``, ``gap``, ``values``, ``values_lower``,
``values_upper``, ``exact``, ``exact_values``, ``status``, ``iterations``, ``seconds``, ``method``,
``backend``, ``lower_exact``, ``lower_exact_values``, ``parameters``) plus ``game`` (its name),
``discount`` (float) and ``discount_exact`` (``"p/q"`` or null), ``states``, ``info`` (solver
diagnostics), ``team_policy`` (a ``teamgames.policy/1`` object: joint probabilities per state for
``correlated``, product marginals per member for ``decentralized``) and ``adversary_policy``
(``{"probabilities": {state: [...]}}`` or null).  With ``--equilibrium both`` it is
``{"equilibrium": "both", "game": ..., "discount": ..., "discount_exact": ..., "correlated": {...},
"decentralized": {...}, "ratio": {...}, "difference": {...}}`` where ``ratio`` holds the certified
interval of ``E_cor / E_dec``: ``lower = cor.lower / dec.upper``, ``upper = cor.upper / dec.lower``
rounded outward (null with a ``reason`` unless both lower bounds are positive), ``exact`` and
``proven`` when both values are proven; ``difference`` holds ``E_cor - E_dec``: ``lower = cor.lower
- dec.upper``, ``upper = cor.upper - dec.lower`` rounded outward, ``value``, ``exact`` and
``proven``, for values of any sign.

``exact`` is a value *proven* in exact rationals (``lower == upper``); ``lower_exact`` is the exact
worst-case value of the returned team policy, a proven lower bound only.  A decentralized solve on a
rational game has ``lower_exact`` (its policy is evaluated exactly) but its upper bound comes from
floating-point relaxations, so its ``exact`` is null unless the two meet.

``--save-policy FILE`` writes the team policy (a ``teamgames.policy/1`` file) and confirms it in one
line on stderr.
"""

from __future__ import annotations

import argparse
import os
from typing import Any

from ..options import DEFAULT_TOL
from ._common import (
    Progress,
    add_format_option,
    add_game_source,
    emit,
    game_from_args,
    int_between,
    native_stdout_to_stderr,
    positive_float,
)
from ._progress import add_progress_option
from ._text import PER_STATE_LIMIT

#: The most outer iterations ``--max-iter`` may ask for (far beyond any solve that ends).
MAX_ITERATIONS = 10**9

__all__ = ["add_parser", "run", "ratio_interval", "difference_interval"]


def add_parser(sub: Any) -> None:
    """Register the ``solve`` command."""
    p = sub.add_parser(
        "solve",
        help="certified correlated / decentralized value of a game",
        description=(
            "Solve a team-minimax stochastic game for its correlated value E_cor (the team "
            "correlates its joint action), its decentralized value E_dec (independent stationary "
            "members), or both with their difference and ratio. Every value comes with a certified "
            "interval [lower, upper]; --exact proves the exact rational value on a rational game. "
            "The text output gives the answer first: the game, its discount, each value with its "
            "interval, status and proof; then the per-state tables."),
    )
    add_game_source(p)
    p.add_argument("--equilibrium", choices=("correlated", "decentralized", "both", "communication", "all"),
                   default="correlated",
                   help="which value to compute (default: correlated); communication and all (with "
                        "communication) apply to game trees (teamgames.tree/1 files), where "
                        "decentralized is TME (a team of 1 or 2)")
    p.add_argument("--exact", action="store_true",
                   help="prove the exact rational value (rational games only, e.g. --gamma 9/10)")
    p.add_argument("--tol", type=positive_float, default=DEFAULT_TOL,
                   help="absolute bound on upper - lower for every state's value, in reward units "
                        f"(default: {DEFAULT_TOL:g})")
    p.add_argument("--method", choices=("strategy", "value"), default=None,
                   help="correlated outer method: strategy iteration (Hoffman-Karp, Newton-accelerated) "
                        "or Shapley value iteration (default: strategy)")
    p.add_argument("--backend", choices=("simplex", "highs", "clarabel"), default="simplex",
                   help="correlated stage LP backend (default: simplex, a batched NumPy simplex "
                        "checked by its duality gap with HiGHS as fallback)")
    p.add_argument("--time-limit", type=positive_float, default=None, metavar="SECONDS",
                   help="opt-in: stop after this many seconds with the certified interval reached so "
                        "far (default: none; the solvers run to --tol under their work limits)")
    p.add_argument("--max-iter", type=int_between(1, MAX_ITERATIONS), default=None,
                   help="outer iterations: correlated strategy/value iterations, decentralized "
                        "policy-iteration sweeps (default: the solver's own, 200/100000 and 100); "
                        "on a game tree: TME's branch-and-bound nodes (default: 20000)")
    p.add_argument("-j", "--jobs", type=int, default=1, metavar="N",
                   help="decentralized: local worker processes for the stage solves of a sweep "
                        "(default: 1, in this process; -1: every core); the result is the same")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="decentralized: run the stage solves on this Dask scheduler "
                        "(PROTOCOL://HOST:PORT) instead; the result is the same")
    p.add_argument("--connect-timeout", type=positive_float, default=10.0, metavar="SECONDS",
                   help="seconds to connect to --scheduler and get its first answer (default: 10)")
    p.add_argument("--no-policy", action="store_true",
                   help="leave the policies out of the JSON output (large games)")
    p.add_argument("--per-state", action=argparse.BooleanOptionalAction, default=None,
                   help="list every state's value in the text output (default: for games of at most "
                        f"{PER_STATE_LIMIT} states; the JSON output always has them)")
    p.add_argument("-o", "--output", metavar="FILE", default=None,
                   help="also write the JSON result (what --format json prints, without its clock "
                        "readings) to FILE; '-': write it to stdout instead of the text report")
    p.add_argument("--save-policy", metavar="FILE", default=None,
                   help="write the team policy to a teamgames.policy/1 file (with --equilibrium "
                        "both: the correlated one); a line on stderr confirms it")
    add_progress_option(p)
    add_format_option(p)
    p.set_defaults(run=run)


def ratio_interval(cor: Any, dec: Any) -> dict[str, Any]:
    """The certified interval of ``E_cor / E_dec`` from two :class:`SolveResult` objects.

    ``[cor.lower / dec.upper, cor.upper / dec.lower]``, rounded outward, when both lower bounds are
    positive (:func:`teamgames.commands._result_view.ratio_of`); otherwise both ends are None and
    ``reason`` says why.  ``exact`` is ``cor.exact / dec.exact`` when both values are proven
    (``exact``, never ``lower_exact``), and ``proven`` says so.
    """
    from ..results import fraction_str
    from ._result_view import ratio_of

    out: dict[str, Any] = {"lower": None, "upper": None, "value": None, "exact": None,
                           "proven": False, "reason": None}
    if cor.exact is not None and dec.exact is not None and dec.exact != 0:
        out["exact"] = fraction_str(cor.exact / dec.exact)
        out["proven"] = True
    interval = ratio_of((cor.lower, cor.upper), (dec.lower, dec.upper))
    if interval is None:
        out["reason"] = (f"the decentralized lower bound {dec.lower:.6g} is not positive, so the "
                         f"ratio is unbounded or undefined" if not dec.lower > 0 else
                         f"the correlated lower bound {cor.lower:.6g} is not positive")
        return out
    out["lower"], out["upper"] = interval
    out["value"] = min(max(cor.value / dec.value, interval[0]), interval[1]) if dec.value > 0 else None
    return out


def difference_interval(cor: Any, dec: Any) -> dict[str, Any]:
    """The certified interval of ``E_cor - E_dec``: ``[cor.lower - dec.upper, cor.upper - dec.lower]``
    rounded outward (:func:`teamgames.commands._result_view.difference_of`), with ``exact`` when
    both values are proven.  Defined for values of any sign."""
    from ..results import fraction_str
    from ._result_view import difference_of

    lo, hi = difference_of((cor.lower, cor.upper), (dec.lower, dec.upper))
    proven = cor.exact is not None and dec.exact is not None
    return {"lower": lo, "upper": hi, "value": min(max(cor.value - dec.value, lo), hi),
            "exact": fraction_str(cor.exact - dec.exact) if proven else None, "proven": proven}


def _policy_json(res: Any, game: Any) -> dict[str, Any]:
    from ..io import policy_to_json

    out: dict[str, Any] = {"team_policy": policy_to_json(res.team_policy, game)}
    adv = res.adversary_policy
    if adv is None:
        out["adversary_policy"] = None
    else:
        probs = adv.exact_probs if adv.exact_probs is not None else adv.probs
        out["adversary_policy"] = {"probabilities": {nm: list(probs[s]) for s, nm in enumerate(game.states)}}
    return out


def _discount_json(game: Any) -> dict[str, Any]:
    from ..results import fraction_str

    ex = game.exact
    return {"discount": float(game.discount),
            "discount_exact": fraction_str(ex.discount) if ex is not None else None}


def _result_json(res: Any, game: Any, *, with_policy: bool) -> dict[str, Any]:
    data = res.to_json()
    data["game"] = game.name
    data.update(_discount_json(game))
    data["states"] = list(game.states)
    data["info"] = dict(res.info)
    if with_policy:
        data.update(_policy_json(res, game))
    return data


def _solve_one(game: Any, equilibrium: str, args: argparse.Namespace, progress: Progress) -> Any:
    if equilibrium == "correlated":
        from ..correlated import solve_correlated

        return solve_correlated(game, tol=args.tol, method=args.method, backend=args.backend,
                                exact=args.exact, max_iter=args.max_iter, time_limit=args.time_limit,
                                progress=progress)
    from ..decentralized import solve_decentralized

    kwargs: dict[str, Any] = {} if args.max_iter is None else {"max_iter": args.max_iter}
    if args.scheduler is not None:
        kwargs.update(scheduler=args.scheduler, connect_timeout=args.connect_timeout)
    elif args.jobs != 1:
        kwargs["n_jobs"] = args.jobs
    return solve_decentralized(game, tol=args.tol, time_limit=args.time_limit, exact=args.exact,
                               progress=progress, **kwargs)


def _check_workers(args: argparse.Namespace) -> None:
    """Refuse ``--jobs`` / ``--scheduler`` before the game is read (the sweep's checks)."""
    from ..errors import FormatError
    from ..workers import check_scheduler_address, max_jobs

    if args.scheduler is not None:
        try:
            check_scheduler_address(args.scheduler)
        except FormatError as exc:
            raise FormatError(f"--{exc}") from None
    elif args.jobs == 0 or args.jobs < -1 or args.jobs > max_jobs():
        raise FormatError(f"--jobs: {args.jobs} is not a number of processes (use 1 to {max_jobs()}, "
                          "4 per core, or -1 for every core)")


def _check_outputs(args: argparse.Namespace) -> list[str]:
    """Refuse a bad ``-o`` or ``--save-policy`` before anything is solved; the inputs."""
    from ..errors import OutputError
    from ._output import check_output

    inputs = [p for p in (args.game, args.payoff) if p]
    if args.save_policy:
        if args.save_policy == "-":
            raise OutputError("--save-policy: give a file name (-o - writes the JSON result to stdout)")
        check_output(args.save_policy, inputs=inputs, option="--save-policy")
    if args.output:
        check_output(args.output, inputs=inputs, option="--output")
        if args.save_policy and args.output != "-" and (
                os.path.abspath(args.output) == os.path.abspath(args.save_policy)):
            raise OutputError(f"--output and --save-policy name the same file ({args.output})")
    return inputs


def run(args: argparse.Namespace) -> int:
    """Solve and print; exit 0 on success (including a time-limited interval)."""
    import sys

    from ..errors import GameValidationError
    from ..tree.format import is_tree_file
    from ._solve_text import solve_text

    if args.game is not None and is_tree_file(args.game):
        from ._tree import run_solve as run_tree_solve

        return run_tree_solve(args)
    if args.equilibrium in ("communication", "all"):
        raise GameValidationError(f"--equilibrium {args.equilibrium}: applies to game trees "
                                  f"(teamgames.tree/1 files); on a stochastic game use both")
    if args.max_iter is not None and args.max_iter < 1:
        raise GameValidationError("--max-iter: must be at least 1")
    _check_workers(args)
    inputs = _check_outputs(args)
    game = game_from_args(args)
    if args.exact and not game.is_exact:
        raise GameValidationError(
            "--exact needs a rational game: give the discount as a fraction (e.g. --gamma 9/10) "
            "or a game file whose numbers are exact")
    with_policy = not args.no_policy
    eqs = ["correlated", "decentralized"] if args.equilibrium == "both" else [args.equilibrium]
    _check_solve_memory(game, decentralized="decentralized" in eqs, limit=args.memory_limit)
    results = {}
    for eq in eqs:
        progress = Progress.for_args(args, f"solve {eq}" + (" --exact" if args.exact else ""),
                                     unit="states" if eq == "decentralized" else "iteration")
        try:
            with native_stdout_to_stderr(args.format == "json" or args.output == "-"):
                results[eq] = _solve_one(game, eq, args, progress)
        finally:
            progress.close()
    if args.save_policy:
        from ..io import save_policy

        save_policy(results[eqs[0]].team_policy, args.save_policy, game)
        sys.stderr.write(f"{eqs[0]} team policy written to {args.save_policy}\n")

    if args.equilibrium != "both":
        res = results[eqs[0]]
        data = _result_json(res, game, with_policy=with_policy)
        ratio = difference = None
    else:
        cor, dec = results["correlated"], results["decentralized"]
        ratio, difference = ratio_interval(cor, dec), difference_interval(cor, dec)
        data = {"equilibrium": "both", "game": game.name, **_discount_json(game),
                "correlated": _result_json(cor, game, with_policy=with_policy),
                "decentralized": _result_json(dec, game, with_policy=with_policy),
                "ratio": ratio, "difference": difference}
    if args.output:
        from ._output import write_json_result

        if write_json_result(args.output, data, inputs=inputs):
            return 0
    emit(args, data, lambda: solve_text(game, results, ratio=ratio, difference=difference,
                                        per_state=args.per_state))
    return 0


def _check_solve_memory(game: Any, *, decentralized: bool, limit: int | None) -> None:
    """Refuse a solve whose estimated memory (:func:`teamgames.memory.solve_bytes`) passes the limit."""
    from ..decentralized.relaxations import VERTEX_GAME_LIMIT
    from ..memory import check_memory, solve_bytes

    rows = game.n_states * game.n_joint * game.adversary_actions
    check_memory(solve_bytes(rows=rows, entries=int(game.transition_matrix.nnz),
                             team_actions=tuple(game.team_actions),
                             adversary_actions=game.adversary_actions, decentralized=decentralized,
                             vertex_limit=VERTEX_GAME_LIMIT),
                 limit=limit, what="solve", detail=f"{rows} rows, {game.n_members} members"
                 f"{', decentralized' if decentralized else ''}")
