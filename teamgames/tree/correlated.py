r"""TMECor: the team's value with ex-ante correlation, by column generation, certified.

Before play the team draws one profile of pure plans ``(pi_0, .., pi_{T-1})`` -- one pure plan per
member -- from a distribution ``lambda`` the adversary does not see, and each member then follows its
plan: the seed's shared signal ``z``, drawn once and kept.  Against the adversary's realization plan
``y`` (``F y = f``) the value is

.. math::

    \mathrm{TMECor} = \max_{\lambda \in \Delta(\Pi)} \min_{y} \sum_k \lambda_k \sum_z \pi_c(z) u(z)
        \rho_k(z)\, y(\sigma_{adv}(z)),

``rho_k(z) in {0, 1}`` being whether profile ``k``'s own choices lead to ``z``: a two-player zero-sum
game between the distribution and the adversary's sequence form.  Column generation (Farina, Celli,
Gatti and Sandholm 2018, "Ex ante coordination and collusion in zero-sum multi-player extensive-form
games", NeurIPS; Celli and Gatti 2018): a **master LP** over the profiles found so far
(:func:`~teamgames.tree.communication.zero_sum_lp` with ``z = lambda``), whose multipliers are the
adversary's plan ``y``; an **oracle**, the team's best profile against ``y``
(:func:`~teamgames.tree.team_oracle.team_best_response`), whose profile enters the master when it
beats the master's value.  Each round first bounds the team's best response by a cheap
relaxation (below) and stops when that bound, or TMECom's certified upper bound solved first
(``TMECor <= TMECom``), meets the master's value; with the MILP oracle a heuristic profile (members
best-responding in turn) enters while it beats the master's value, and HiGHS runs only when the
heuristic stalls.  On goofspiel with 4 hidden cards (653,141 nodes) the first heuristic profile
already attains TMECom's bound, so TMECor is certified without any MILP.

Certificate: ``lower`` is the exact worst case of the returned distribution (its weights rounded to
rationals, the adversary's best response computed exactly; :func:`teamgames.tree.evaluate.worst_case`);
``upper`` is the team's best response to the adversary plan that gave the smallest one during the
run -- any ``y`` bounds the value from above -- computed by the oracle: exactly (enumeration,
exact rationals where the data are) or as HiGHS's MILP dual bound plus a margin (reported in
``info["upper_proven"]``), each capped by a cheap relaxation (the team as one against the same
``y``).  When the interval is still open and the game has the team observation, the communication
certificate is used where it is lower (``TMECor <= TMECom <= `` its upper bound, proven by its own
adversary plan; ``info["upper_from"]``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import GameValidationError, NotCertifiedError
from ..exact import rationalize_distribution
from ..numerics import float_down, float_up
from ..results import SolveParameters, Status
from ._options import check_flag, check_positive_int, check_time_limit, check_tolerances
from .best_response import best_response, float_margin, leaf_weights, leaf_weights_exact
from .communication import DENOMINATORS, exact_plan, zero_sum_lp
from .evaluate import profile_columns, worst_case
from .model import TreeGame
from .results import TreeSolveResult
from .sequence_form import TEAM, SequenceForm, sequence_form, team_as_one_form
from .strategy import ProfileDistribution, behavioral_from_plan, realization_plan
from .team_oracle import (
    MAX_ENUMERATION,
    OracleTimeLimit,
    TeamBestResponse,
    alternating_profile,
    relaxed_upper,
)

__all__ = ["solve_correlated", "ORACLES"]

#: The team best-response oracles (see :func:`~teamgames.tree.team_oracle.team_best_response`).
ORACLES = ("auto", "enumerate", "milp", "alternating")


def _column(sf: SequenceForm, actions: NDArray[np.int64]) -> NDArray[np.float64]:
    """``B[t] = sum_z pi_c(z) u(z) rho(z)`` over leaves with adversary sequence ``t``."""
    adv = sf.game.adversary
    rho = profile_columns(sf, actions[None, :])[0]
    return np.bincount(sf.leaf_seq[adv], weights=sf.leaf_reach * sf.leaf_payoff * rho,
                       minlength=sf.n_sequences[adv]).astype(np.float64)


def _adversary_plan(sf: SequenceForm, y: NDArray[np.float64]) -> NDArray[np.float64]:
    adv = sf.game.adversary
    return realization_plan(sf, adv, behavioral_from_plan(sf, adv, y))


def _lower(game: TreeGame, sf: SequenceForm, plans: NDArray[np.int64], lam: NDArray[np.float64],
           *, exact: bool, prove_with: Fraction | None) -> tuple[float, Fraction | None, ProfileDistribution]:
    """The best certified worst case over the roundings of the master's distribution."""
    keep = lam > 1e-12
    lam, plans = lam[keep] / lam[keep].sum(), plans[keep]
    if not exact:
        dist = ProfileDistribution(weights=lam, plans=plans)
        return worst_case(game, dist).value, None, dist
    best: tuple[Fraction, ProfileDistribution] | None = None
    for den in DENOMINATORS:
        if den is None:
            q = [Fraction(float(x)) for x in lam]
            tot = sum(q, Fraction(0))
            w_q = [x / tot for x in q]
        else:
            w_q = rationalize_distribution(lam, max_denominator=den)
        dist = ProfileDistribution(weights=np.array([float(x) for x in w_q]), plans=plans,
                                   exact_weights=tuple(w_q))
        ev = worst_case(game, dist, exact=True)
        assert ev.exact is not None
        if best is None or ev.exact > best[0]:
            best = (ev.exact, dist)
        if prove_with is not None and best[0] == prove_with:
            break
    assert best is not None
    return float_down(best[0]), best[0], best[1]


class _Relaxation:
    """A cheap upper bound on the team's best profile against ``c``: the team as one (when the game
    has the team observation: the communication best response) or the team seeing the history."""

    def __init__(self, game: TreeGame, sf: SequenceForm) -> None:
        self.sf = sf
        self.one = team_as_one_form(game) if game.has_team_keys else None

    def __call__(self, c: NDArray[np.float64]) -> float:
        if self.one is None:
            return relaxed_upper(self.sf, c)
        v, _ = best_response(self.one, TEAM, c, maximize=True)  # same leaves, same order
        return v + float_margin(self.one, c)


def _upper(sf: SequenceForm, y: NDArray[np.float64], *, exact: bool, oracle: TeamBestResponse,
           relax: _Relaxation) -> tuple[float, Fraction | None, bool, NDArray[np.float64],
                                        tuple[Fraction, ...] | None]:
    """The team's best response to ``y`` (rounded to an exact plan where the data are exact)."""
    adv = sf.game.adversary
    if not exact:
        y_f = _adversary_plan(sf, y)
        c = leaf_weights(sf, {adv: y_f})
        orc = oracle(c)
        rel = relax(c)
        return min(orc.upper, rel), None, orc.proven or rel <= orc.upper, y_f, None
    best: tuple[float, Fraction | None, bool, NDArray[np.float64], tuple[Fraction, ...] | None] | None = None
    for den in DENOMINATORS[1:2]:
        _, _, y_q = exact_plan(sf, adv, y, den)
        c_q = leaf_weights_exact(sf, {adv: y_q})
        c_f = np.array([float(x) for x in c_q])
        orc = oracle(c_f, c_q)
        up = orc.upper
        proven = orc.proven
        if orc.upper_exact is None:
            rel = relax(c_f)
            up, proven = min(up, rel), proven or rel <= up
        if best is None or up < best[0]:
            best = (up, orc.upper_exact, proven, np.array([float(q) for q in y_q]), tuple(y_q))
    assert best is not None
    up, up_q = best[0], best[1]
    return (float_up(up_q) if up_q is not None else up), up_q, best[2], best[3], best[4]


@dataclass(frozen=True, eq=False)
class _Run:
    """What the column generation found: the profiles and the master's distribution over them, the
    adversary plan with the smallest upper bound, how it stopped."""

    plans: list[NDArray[np.int64]]
    lam: NDArray[np.float64]
    master_value: float
    best_up: float
    best_y: NDArray[np.float64]
    best_y_plan: NDArray[np.float64]
    proven: bool
    status: Status
    stop: str
    iterations: int
    oracle_method: str


def _column_generation(sf: SequenceForm, team_br: TeamBestResponse, relax: _Relaxation, *, eps: float,
                       max_iter: int, time_limit: float | None, t0: float, com_up: float) -> _Run:
    """Master LP over the profiles found so far; a profile enters while it beats the master's value.

    Each round first bounds the team's best response to the master's adversary plan by the cheap
    relaxation, and stops when that bound or ``com_up`` (TMECom's certified upper bound, which
    bounds TMECor) meets the master's value.  With the MILP oracle a heuristic profile (members
    best-responding in turn) enters when it beats the master's value; HiGHS runs only when it does
    not, and its dual bound (never its incumbent) bounds the round.  A MILP stopped by the time
    limit before it found a profile ends the run as ``time_limit``.
    """
    adv = sf.game.adversary
    F, f = sf.constraints(adv)
    base = sf.leaf_reach * sf.leaf_payoff

    def left() -> float | None:
        return None if time_limit is None else time_limit - (time.perf_counter() - t0)

    uniform = realization_plan(sf, adv, {int(i): np.full(int(sf.infoset_actions[i]), 1.0 / sf.infoset_actions[i])
                                         for i in sf.infosets_of(adv)})
    c0 = base * uniform[sf.leaf_seq[adv]]
    first = alternating_profile(sf, c0) if team_br.use_milp else team_br(c0, time_limit=left())
    best_up, proven = min(first.upper, relax(c0)), True
    plans, seen, cols = [first.actions], {first.actions.tobytes()}, [_column(sf, first.actions)]
    best_y, best_y_plan, method = uniform, uniform, first.method
    status, stop, it = Status.OPTIMAL, "converged", 0
    while True:
        it += 1
        lp = zero_sum_lp(sp.csr_array(np.column_stack(cols)), sp.csr_array(np.ones((1, len(cols)))),
                         np.ones(1), F, f)
        y_plan = _adversary_plan(sf, lp.y)
        c = base * y_plan[sf.leaf_seq[adv]]
        rel = relax(c)
        if rel < best_up:
            best_up, best_y, best_y_plan, proven = rel, lp.y, y_plan, True
        if min(best_up, com_up) - lp.value <= eps / 4:
            break
        orc = alternating_profile(sf, c) if team_br.use_milp else None
        if orc is None or orc.value <= lp.value + eps / 4 or orc.actions.tobytes() in seen:
            try:
                orc = team_br(c, time_limit=left())
            except OracleTimeLimit:
                status, stop = Status.TIME_LIMIT, "time_limit"
                break
            method = orc.method
            ub = min(orc.upper, rel)
            if ub < best_up:
                best_up, best_y, best_y_plan, proven = ub, lp.y, y_plan, orc.proven or ub < orc.upper
            if min(best_up, com_up) - lp.value <= eps / 4:
                break
        key = orc.actions.tobytes()
        if key in seen:
            stop = "no new profile"
            if team_br.use_alternating:  # a heuristic's stall: the work is done, the gap is not closed
                status = Status.ITERATION_LIMIT
            break
        if it >= max_iter:
            status, stop = Status.ITERATION_LIMIT, "max_iter"
            break
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            status, stop = Status.TIME_LIMIT, "time_limit"
            break
        seen.add(key)
        plans.append(orc.actions)
        cols.append(_column(sf, orc.actions))
    return _Run(plans=plans, lam=lp.z, master_value=lp.value, best_up=best_up, best_y=best_y,
                best_y_plan=best_y_plan, proven=proven, status=status, stop=stop, iterations=it,
                oracle_method=method)


def _communication_upper(game: TreeGame) -> tuple[float, Fraction | None, NDArray[np.float64],
                                                  tuple[Fraction, ...] | None] | None:
    """TMECom's certified upper bound and adversary plan (None without the team observation, or if
    its LP is not certified): ``TMECor <= TMECom``, so it bounds TMECor too."""
    from .communication import solve_communication

    if not game.has_team_keys:
        return None
    try:
        com = solve_communication(game, exact=False)
    except NotCertifiedError:
        return None
    return com.upper, com.upper_exact, com.adversary_plan, com.adversary_plan_exact


def _start_upper(sf: SequenceForm, relax: _Relaxation, start_plan: NDArray[np.float64]
                 ) -> tuple[float, None, NDArray[np.float64], None]:
    """The proven bound of a given adversary plan (made consistent through its behavioral form)."""
    adv = sf.game.adversary
    y = np.asarray(start_plan, dtype=np.float64)
    if y.shape != (sf.n_sequences[adv],) or not np.all(np.isfinite(y)) or np.any(y < 0):
        raise GameValidationError(f"start_plan: expected {sf.n_sequences[adv]} finite nonnegative "
                                  f"numbers (the adversary's sequences), got shape {y.shape}")
    y_plan = _adversary_plan(sf, y)
    return relax(sf.leaf_reach * sf.leaf_payoff * y_plan[sf.leaf_seq[adv]]), None, y_plan, None


def solve_correlated(game: TreeGame, *, tol: float = 1e-9, rtol: float = 0.0, exact: bool = False,
                     max_iter: int = 10_000, oracle: str = "auto", max_enumeration: int = MAX_ENUMERATION,
                     time_limit: float | None = None,
                     start_plan: NDArray[np.float64] | None = None) -> TreeSolveResult:
    """TMECor: the ex-ante correlated team value of a game tree, by column generation, certified.

    Parameters
    ----------
    game
        The tree (perfect recall for every player).
    tol, rtol
        Stop when ``upper - lower <= tol + rtol * (payoff range)``.
    exact
        Prove the value in exact rationals (needs exact data): the distribution is rounded with
        several denominators to meet the exact upper bound.
    max_iter
        The most master LPs (columns added); the work limit.
    oracle
        ``"auto"``, ``"enumerate"`` or ``"milp"`` (:func:`~teamgames.tree.team_oracle.team_best_response`),
        or ``"alternating"``: a heuristic (members best-respond in turn) for trees too large for
        both, whose run ends as ``iteration_limit`` when it finds no new profile, with the interval
        its columns and the communication bound certify.
    max_enumeration
        The most profiles the enumeration oracle visits (``"auto"`` switches to the MILP beyond).
    time_limit
        An opt-in wall-clock limit in seconds (None: no clock).
    start_plan
        An adversary realization plan (over its sequences) whose bound starts the run, such as a
        TMECom solve's ``adversary_plan`` (``TMECor <= TMECom``); its bound is recomputed here (the
        relaxation against it), so any plan is safe, but that float bound carries a rounding margin
        (on a tree of 653,141 nodes a few 1e-9) that TMECom's own certificate does not.  None:
        TMECom is solved first when the game has the team observation (with a ``time_limit``:
        at the end, if time is left, as its LP has no clock).

    Returns
    -------
    TreeSolveResult
        ``equilibrium="correlated"``; ``team_strategy`` a
        :class:`~teamgames.tree.strategy.ProfileDistribution`; ``status`` ``optimal`` or the limit
        that stopped the run (the interval is certified either way).

    Raises
    ------
    GameValidationError
        On bad options, or ``exact=True`` on a float game.
    SolverError
        If HiGHS fails.
    NotCertifiedError
        If the run converged but its certificate does not reach the tolerance.
    """
    t0 = time.perf_counter()
    tol, rtol = check_tolerances(tol, rtol)
    check_flag("exact", exact)
    max_iter = check_positive_int("max_iter", max_iter)
    max_enumeration = check_positive_int("max_enumeration", max_enumeration)
    time_limit = check_time_limit(time_limit)
    if oracle not in ORACLES:
        raise GameValidationError(f"oracle: {oracle!r} is not one of {', '.join(ORACLES)}")
    if exact and not game.is_exact:
        raise GameValidationError("exact: exact=True needs a tree with exact rational data ('p/q')")
    eps = tol + rtol * game.payoff_range
    sf = sequence_form(game)
    team_br = TeamBestResponse(sf, method=oracle, max_enumeration=max_enumeration)
    relax = _Relaxation(game, sf)
    # the starting upper bound: TMECom first, unless a clock is set (its LP has no time limit: on a
    # big tree it is solved at the end, if time is left) or a plan is given
    com = (_start_upper(sf, relax, start_plan) if start_plan is not None
           else _communication_upper(game) if time_limit is None else None)
    run = _column_generation(sf, team_br, relax, eps=eps, max_iter=max_iter, time_limit=time_limit, t0=t0,
                             com_up=np.inf if com is None else com[0])
    status, stop, it, plans = run.status, run.stop, run.iterations, run.plans
    best_up, best_y, best_y_plan, proven_loop = run.best_up, run.best_y, run.best_y_plan, run.proven
    lam = np.maximum(run.lam, 0.0)
    if team_br.use_milp:  # not re-solved: the run's best bound, against that float plan
        up, up_q, proven_up, y_f, y_q = best_up, None, proven_loop, best_y_plan, None
    else:
        up, up_q, proven_up, y_f, y_q = _upper(sf, best_y, exact=game.is_exact, oracle=team_br, relax=relax)
    lo, lo_q, dist = _lower(game, sf, np.asarray(plans), lam, exact=game.is_exact,
                            prove_with=up_q if exact else None)
    upper_from = "oracle"
    if com is None and start_plan is None and (up_q is None or up_q != lo_q) and (
            time_limit is None or time.perf_counter() - t0 < time_limit):
        com = _communication_upper(game)
    if com is not None and (up_q is None or up_q != lo_q) and com[0] < up:
        # TMECor <= TMECom: the communication certificate's adversary plan bounds TMECor too
        up, up_q, y_f, y_q, proven_up = (*com, True)
        upper_from = "communication" if start_plan is None else "start_plan"
    if lo > up + max(1e-9, 1e-9 * abs(up)):
        raise NotCertifiedError(f"correlated: lower {lo!r} above upper {up!r} (a bug in the certificate)")
    proven = lo_q if lo_q is not None and lo_q == up_q else None
    if status == Status.OPTIMAL and up - lo > eps and proven is None:
        raise NotCertifiedError(f"correlated: certified gap {up - lo:.3g} above tol {eps:.3g} after "
                                f"{it} master LPs ({stop}; interval [{lo!r}, {up!r}])")
    value = float(proven) if proven is not None else min(max(run.master_value, lo), up)
    return TreeSolveResult(
        equilibrium="correlated", value=value, lower=lo, upper=up, team_strategy=dist,
        adversary_plan=y_f, status=status, iterations=it, seconds=time.perf_counter() - t0,
        method="column generation", backend="highs",
        parameters=SolveParameters(tol=tol, rtol=rtol, exact=exact, max_iter=max_iter, time_limit=time_limit),
        exact=proven, lower_exact=lo_q, upper_exact=up_q, adversary_plan_exact=y_q,
        info={"master_value": run.master_value, "upper_from": upper_from, "profiles": len(plans), "support": dist.n_profiles,
              "oracle": run.oracle_method, "upper_proven": bool(proven_up), "stop": stop})
