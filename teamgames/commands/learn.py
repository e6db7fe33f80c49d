"""``teamgames learn GAME_OR_FAMILY``: train a tabular team learner and measure it exactly.

Learners (``--learner``): ``q`` -- independent epsilon-greedy Q-learning on ``Q_i(s, z, a_i)``;
``q-mi`` -- the same with the paper's mutual-information term (weight ``--mi``, default 0.1);
``pg`` -- independent policy gradient against the exact best response (IPGmax), no signal.

Training opposition (``--adversary``): ``best-response`` (exact best response to the team's current
policy, tied optimal actions mixed uniformly), ``best-response-pure`` (the deterministic best
response), ``learning`` (tabular Q-learning adversary), and the paper's mistake models, which keep the
best-responding adversary and add a team member's mistakes with probability ``--mistake-rate``:
``mistake-fixed`` (Eq. 2, member ``--mistake-member`` plays its argmin-Q action),
``mistake-random`` (Eq. 2, a uniformly random member each step) and ``random`` (member
``--mistake-member`` plays a uniformly random action; ``--mistake-member random`` for a random
member).  The signal ``z`` (``--signal K`` levels) is seen by the team only.

Every point of the learning curve and the final policy are measured with the exact worst-case value
(:func:`teamgames.evaluate.worst_case_value`) and compared with ``E_cor`` and ``E_dec`` from the
certified solvers.  ``--out RUN.json`` writes a ``teamgames.run/1`` object whose ``"policy"`` is a
``teamgames.policy/1`` object, so ``teamgames evaluate GAME RUN.json`` re-measures it.

JSON output (``--format json``): the run object (``format``, ``game``, ``learner``, ``adversary``,
``seed``, ``steps``, ``seconds``, ``settings``, ``value``, ``e_cor``, ``e_dec``, ``e_dec_upper``,
``fraction_of_e_cor``, ``fraction_of_e_dec``, ``curve`` {``steps``, ``worst_case_value``},
``policy``) plus ``within_5pct_of_e_cor`` and ``within_5pct_of_e_dec``.
"""

from __future__ import annotations

import argparse
from typing import Any

from ._common import (
    add_format_option,
    add_game_source,
    emit,
    native_stdout_to_stderr,
    nonnegative_float,
    positive_int,
)

__all__ = ["add_parser", "run"]

_ADVERSARIES = ("best-response", "best-response-pure", "learning", "mistake-fixed", "mistake-random",
                "random")


def _member(text: str) -> int | None:
    if text == "random":
        return None
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a member index or 'random'") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: a member index is at least 0")
    return v







def add_parser(sub: Any) -> None:
    """Register ``learn``."""
    p = sub.add_parser("learn", help="train a tabular team learner; measure it with the exact worst case",
                       description="Train team learners (with or without a shared signal z) and "
                                   "measure every learned policy with the exact worst-case value. "
                                   "--seed seeds the training run (and, with --family random, the "
                                   "game); the same seed gives the same run.")
    add_game_source(p)
    p.add_argument("--learner", choices=("q", "q-mi", "pg"), default="q",
                   help="q: independent Q-learning; q-mi: with the MI term; pg: IPGmax (default q)")
    p.add_argument("--adversary", choices=_ADVERSARIES, default="best-response",
                   help="training opposition (default best-response)")
    p.add_argument("--signal", type=positive_int, default=1, metavar="K",
                   help="levels of the shared signal z (1: no signal; default 1)")
    p.add_argument("--mi", type=nonnegative_float, default=0.0, metavar="LAMBDA",
                   help="weight lambda_I of the mutual-information term (default 0; q-mi: 0.1)")
    p.add_argument("--steps", type=positive_int, default=None,
                   help="environment steps (q, q-mi; default 1000000) or iterations (pg; default 3000)")
    p.add_argument("--mistake-rate", type=nonnegative_float, default=0.3,
                   help="probability of a mistake per step for the mistake models (default 0.3)")
    p.add_argument("--mistake-member", type=_member, default=0,
                   help="the mistaken member's index, or 'random' (default 0)")
    p.add_argument("--n-envs", type=positive_int, default=256, help="parallel episodes (default 256)")
    p.add_argument("--eval-points", type=positive_int, default=40,
                   help="points of the learning curve (default 40)")
    p.add_argument("--out", metavar="RUN.json", help="write the run (curve, values, policy) here")
    add_format_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Train, measure, report."""
    import json
    from pathlib import Path

    from ..errors import PolicyValidationError
    from ..learning import MistakeModel, learn
    from ._common import Progress, game_from_args, jsonable

    game = game_from_args(args)
    mistakes = None
    adversary = args.adversary
    if adversary in ("mistake-fixed", "mistake-random", "random"):
        if args.mistake_rate > 1:
            raise PolicyValidationError(f"--mistake-rate: {args.mistake_rate} is outside [0, 1]")
        member = None if adversary == "mistake-random" else args.mistake_member
        mistakes = MistakeModel(kind="random" if adversary == "random" else "worst",
                                rate=args.mistake_rate, member=member)
        mistakes.check_fits(game.n_members)
        adversary = "best-response"
    opts: dict[str, Any] = {"eval_points": args.eval_points}
    if args.learner != "pg":
        opts["n_envs"] = args.n_envs
    progress = Progress.for_args(args, f"learn {args.learner}")
    try:
        with native_stdout_to_stderr():
            res = learn(game, learner=args.learner, adversary=adversary, signal=args.signal,
                        mi=args.mi, steps=args.steps, mistakes=mistakes, rng=args.seed,
                        progress=progress, **opts)
    finally:
        progress.close()
    data = res.to_json(game)
    data["adversary"] = args.adversary
    if mistakes is not None:
        data["settings"]["mistakes"] = {"kind": mistakes.kind, "rate": mistakes.rate,
                                        "member": mistakes.member}
    frac_c, frac_d = res.fraction_of(res.e_cor), res.fraction_of(res.e_dec)
    data["within_5pct_of_e_cor"] = None if frac_c is None else bool(frac_c >= 0.95)
    data["within_5pct_of_e_dec"] = None if frac_d is None else bool(frac_d >= 0.95)
    if args.out:
        Path(args.out).write_text(json.dumps(jsonable(data), indent=1) + "\n", encoding="utf-8")

    def text() -> str:
        lines = [f"game {game.name}: learner {args.learner}, adversary {args.adversary}, "
                 f"signal K={args.signal}, mi={res.settings.get('mi', 0.0):g}, seed {args.seed}",
                 f"trained {res.steps} {'iterations' if args.learner == 'pg' else 'steps'} "
                 f"in {res.seconds:.1f}s",
                 f"worst-case value of the learned {res.policy.kind} policy: {res.value:.6g}"]
        if res.e_cor is not None:
            lines.append(f"E_cor = {res.e_cor:.6g}   E_dec = {res.e_dec:.6g}")
            lines.append(f"value / E_cor = {frac_c:.4f}: "
                         + ("within 5% of E_cor" if frac_c is not None and frac_c >= 0.95
                            else "NOT within 5% of E_cor"))
            lines.append(f"value / E_dec = {frac_d:.4f}")
        if args.out:
            lines.append(f"run written to {args.out} (teamgames evaluate GAME {args.out} re-measures it)")
        return "\n".join(lines)

    emit(args, data, text)
    return 0
