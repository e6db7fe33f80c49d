r"""TME: the team's value when its members cannot correlate, by spatial branch-and-bound, certified.

Each member plays its own behavioral strategy, independently (the team-maxmin equilibrium of von
Stengel and Koller 1997, "Team-maxmin equilibria", Games and Economic Behavior 21).  For a team of two
with realization plans ``x1 in Q1``, ``x2 in Q2`` and the adversary's ``y`` (``F y = f``),

.. math::

    \mathrm{TME} = \max_{x_1 \in Q_1,\, x_2 \in Q_2} \min_{y \in Q_{adv}}
        \sum_z c_z\, x_1(\sigma_1(z))\, x_2(\sigma_2(z))\, y(\sigma_{adv}(z)),
    \qquad c_z = \pi_c(z) u(z),

a bilinear program once the adversary's LP is dualized (:mod:`teamgames.tree.bilinear`: the data,
the RLT rows, the box propagation).  On a box of the sequence variables its McCormick-RLT relaxation
(:mod:`teamgames.tree.mccormick`) bounds the box's best value from above; at the root the bound is at
least TMECor.

**Branch-and-bound.** Boxes are explored best bound first.  Each box's LP is solved by one persistent
HiGHS model, warm-started from the parent's basis; its ``x1, x2``, normalized into behavioral
strategies and improved by alternating best responses (:mod:`teamgames.tree.team_ascent`), give
candidates whose float worst case (minus its proven margin) raises the incumbent, as do the pure
profiles in TMECor's support.  The sequence variable whose products violate their envelopes most
(``|w - x1(s) x2(t)|`` weighted by the products' ``sum |c_z|``, times its interval's width) is split
at its relaxed value (kept in the middle 80% of its interval), which removes the relaxation's point
from both children.  A team of one has no products: the root LP is the zero-sum value, found
through the same path.

**Certificate.** ``lower`` is the worst case of the returned profile (exact rationals on a game with
exact data, its probabilities rounded to rationals; :func:`teamgames.tree.evaluate.worst_case`).
``upper`` is the largest bound over the boxes still open or closed, each box's bound the safe
Lagrangian bound of :meth:`~teamgames.tree.mccormick.BoxRelaxation.safe_bound` (recomputed from the
multipliers, so it does not depend on the warm start).  ``upper`` is also capped by TMECor's proven
upper bound (``TME <= TMECor``).
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from numpy.typing import NDArray

from ..errors import GameValidationError, NotCertifiedError
from ..results import SolveParameters, Status
from ._options import check_flag, check_positive_int, check_time_limit, check_tolerances
from .bilinear import BilinearProgram, bilinear_program, root_box, tighten
from .mccormick import BoxRelaxation, Relaxed
from .model import TreeGame
from .results import TreeSolveResult
from .sequence_form import SequenceForm, sequence_form
from .team_ascent import (
    MemberResponse,
    correlated_candidates,
    improve,
    plans_of,
    profile_value,
    rounded_profile,
    uniform_plans,
)

__all__ = ["solve_uncorrelated", "MAX_NODES", "MAX_PRODUCTS"]

#: The default branch-and-bound node limit.
MAX_NODES = 20_000
#: The most product variables (pairs of the members' nonempty sequences) of a relaxation.  Above it
#: (Leduc poker 3p: 3.9e8) no box is relaxed: the lower bound comes from alternating best responses
#: from the uniform profile and TMECor's support, the upper bound is TMECor's (``stop="products"``).
MAX_PRODUCTS = 2_000_000

def _correlated_cap(game: TreeGame, tol: float, time_limit: float | None,
                    given: TreeSolveResult | None) -> tuple[float, Fraction | None, TreeSolveResult | None]:
    """TMECor's proven upper bound (TME <= TMECor), or +inf when it cannot be had."""
    from .correlated import solve_correlated

    try:
        res = given if given is not None else solve_correlated(game, tol=tol, time_limit=time_limit)
    except NotCertifiedError:
        return float("inf"), None, None
    if not res.info.get("upper_proven", True):
        return float("inf"), None, res
    return res.upper, res.upper_exact, res


@dataclass
class _Search:
    """The state of a branch-and-bound run."""

    sf: SequenceForm
    members: tuple[int, ...]
    responses: list[MemberResponse]
    best: list[NDArray[np.float64]]
    best_v: float
    closed_up: float = -np.inf  # the largest bound of a box closed without reaching the incumbent
    nodes: int = 0
    open_up: float = -np.inf
    stop: str = "gap"
    lp_iterations: int = 0
    trace: list[tuple[int, float, float]] = field(default_factory=list)  # (boxes, lower, upper)

    def offer(self, plans: list[NDArray[np.float64]], *, rounds: int) -> None:
        """Score ``plans`` (after ``rounds`` sweeps of alternating best responses) as an incumbent."""
        v = profile_value(self.sf, self.members, plans)
        if rounds:
            plans, v = improve(self.responses, plans, v, rounds=rounds)
        if v > self.best_v:
            self.best, self.best_v = plans, v


def _branch(P: BilinearProgram, rel: Relaxed, lo: NDArray[np.float64], hi: NDArray[np.float64]
            ) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Two boxes splitting the sequence variable with the most weighted envelope violation (summed
    over its products, times its interval's width) at its relaxed value, kept in the middle 80% of
    its interval.

    At the relaxed value, the relaxation's point leaves both children: the variable sits at a bound
    of each, where its envelopes are exact.  At the midpoint it may stay feasible in one child when
    its violation is smaller than the child's envelope slack, and the bound does not move: on 3-player
    Kuhn poker (player 1 the adversary) the midpoint stalled at 0.02369048 for 6000 boxes while the
    relaxed value certified TME to 4e-7 in 593 boxes (seat 0 takes 71 boxes instead of 3).
    """
    score = (np.bincount(P.pair_a, weights=rel.violation, minlength=P.n_x)
             + np.bincount(P.pair_b, weights=rel.violation, minlength=P.n_x)) * (hi - lo)
    j = int(np.argmax(score))
    width = float(hi[j] - lo[j])
    cut = min(max(float(rel.x[j]), float(lo[j]) + 0.1 * width), float(hi[j]) - 0.1 * width)
    lo1, hi1, lo2, hi2 = lo.copy(), hi.copy(), lo.copy(), hi.copy()
    hi1[j], lo2[j] = cut, cut
    return [(lo1, hi1), (lo2, hi2)]


def _search(P: BilinearProgram, S: _Search, *, eps: float, cap: float, max_nodes: int, time_limit: float | None,
            t0: float) -> Status:
    """Best-bound-first spatial branch-and-bound; ``S`` holds the incumbent and the closed bounds.

    Each box's LP starts from its parent's optimal basis (:class:`~teamgames.tree.mccormick.
    BoxRelaxation`); the bound is recomputed from the multipliers, whatever the start."""
    lo, hi = root_box(P)
    relax = BoxRelaxation(P, lo, hi)
    heap: list[tuple[float, int, NDArray[np.float64], NDArray[np.float64], Relaxed]] = []
    count = 0

    def visit(lo: NDArray[np.float64], hi: NDArray[np.float64], basis: object) -> None:
        nonlocal count
        if not tighten(P, lo, hi):
            return
        rel = relax.solve(lo, hi, basis=basis)
        S.nodes += 1
        if rel is None:
            return
        S.lp_iterations += rel.iterations
        S.offer(plans_of(P, rel.x), rounds=3)
        up = min(rel.upper, cap)
        if up <= S.best_v + eps or rel.violation.size == 0 or float(rel.violation.max()) <= 1e-13:
            S.closed_up = max(S.closed_up, up)
            return
        count += 1
        heapq.heappush(heap, (-up, count, lo, hi, rel))

    visit(lo, hi, None)
    status = Status.OPTIMAL
    while heap:
        up = -heap[0][0]
        if up <= S.best_v + eps:
            break
        if S.nodes >= max_nodes:
            status, S.stop = Status.NODE_LIMIT, "max_nodes"
            break
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            status, S.stop = Status.TIME_LIMIT, "time_limit"
            break
        _, _, lo, hi, rel = heapq.heappop(heap)
        if S.nodes >= 2 * (S.trace[-1][0] if S.trace else 1):
            S.trace.append((S.nodes, S.best_v, up))
        for blo, bhi in _branch(P, rel, lo, hi):
            visit(blo, bhi, rel.basis)
    S.open_up = max((-h[0] for h in heap), default=-np.inf)
    return status


def solve_uncorrelated(game: TreeGame, *, tol: float = 1e-6, rtol: float = 0.0,
                       max_nodes: int = MAX_NODES, time_limit: float | None = None,
                       exact: bool = False, correlated: TreeSolveResult | None = None
                       ) -> TreeSolveResult:
    """TME: the value of a team whose members play independent behavioral strategies, certified.

    Parameters
    ----------
    game
        A tree with a team of one or two members.
    tol, rtol
        The certificate must reach ``upper - lower <= tol + rtol * (payoff range)``.
    max_nodes
        The most boxes whose relaxation is solved (the work limit; status ``"node_limit"``).
    time_limit
        An opt-in wall-clock limit in seconds (status ``"time_limit"``); None: no clock.
    exact
        Try harder to prove the value in exact rationals (more roundings of the profile; the game
        must have exact data).  The value is proven when the exact lower bound meets TMECor's exact
        upper bound (``TME = TMECor``).
    correlated
        A TMECor result of the same game already at hand (:func:`~teamgames.tree.correlated.
        solve_correlated`), used for the cap and the candidate profiles instead of solving it again.

    Returns
    -------
    TreeSolveResult
        ``equilibrium="uncorrelated"``; ``team_strategy`` a tuple of one
        :class:`~teamgames.tree.strategy.Behavioral` per member (view
        :func:`~teamgames.tree.sequence_form.sequence_form`) attaining ``lower``;
        ``adversary_plan`` the adversary plan of TMECor's upper bound (which bounds TME too; the
        tighter ``upper`` is proven by the branch-and-bound, ``info["upper_from"]``).  A run cut short
        by a limit still returns its certified interval.

    Raises
    ------
    GameValidationError
        On bad options, a team of three or more, or ``exact=True`` on a float game.
    SolverError
        If HiGHS fails on a relaxation.
    NotCertifiedError
        If the lower bound exceeds the upper (a bug in the certificate).
    """
    t0 = time.perf_counter()
    tol, rtol = check_tolerances(tol, rtol)
    max_nodes = check_positive_int("max_nodes", max_nodes)
    time_limit = check_time_limit(time_limit)
    check_flag("exact", exact)
    if exact and not game.is_exact:
        raise GameValidationError("exact: exact=True needs a tree with exact rational data ('p/q')")
    if game.n_team > 2:
        raise GameValidationError(f"n_team: the uncorrelated solver takes a team of 1 or 2 members, "
                                  f"not {game.n_team}")
    sf = sequence_form(game)
    members = tuple(game.team)
    n_products = int(np.prod([sf.n_sequences[m] - 1 for m in members])) if len(members) == 2 else 0
    P = bilinear_program(game, sf) if n_products <= MAX_PRODUCTS else None
    eps = tol + rtol * game.payoff_range
    if correlated is not None and correlated.equilibrium != "correlated":
        raise GameValidationError("correlated: must be a TMECor result (equilibrium 'correlated'), "
                                  f"not {correlated.equilibrium!r}")
    cap, cap_q, cor = _correlated_cap(game, tol, time_limit, correlated)
    start = uniform_plans(sf, members)
    S = _Search(sf=sf, members=members, responses=[MemberResponse(sf, members, k) for k in range(len(members))],
                best=start, best_v=profile_value(sf, members, start))
    cands = correlated_candidates(sf, members, cor)
    for cand in cands:  # scoring is one bottom-up pass; a pure profile may already meet TMECor
        S.offer(cand, rounds=0)
    if P is None:  # each best response is a large LP: ascend only from the best few candidates
        cands = sorted(cands, key=lambda c: -profile_value(sf, members, c))[:3]
    for cand in [start, *cands]:
        if cap - S.best_v > 1e-12 and (time_limit is None or time.perf_counter() - t0 <= time_limit):
            S.offer(cand, rounds=3)
    status, searched = Status.OPTIMAL, P is not None and cap - S.best_v > eps
    if P is not None and searched:
        status = _search(P, S, eps=eps, cap=cap, max_nodes=max_nodes, time_limit=time_limit, t0=t0)
    elif P is None:
        S.stop = "products"  # too many products for a relaxation: TMECor's bound stands
        status = Status.NODE_LIMIT
    lo, lo_q, profile = rounded_profile(game, sf, members, S.best, prove=exact)
    # the boxes' bounds cover the whole product of plan polytopes only when the search ran
    bb_up = max(S.closed_up, S.open_up, lo) if searched else float("inf")
    up = min(bb_up, cap)
    upper_from = "correlated" if cap <= bb_up else "branch-and-bound"
    up_q = cap_q if upper_from == "correlated" else None
    if lo > up + max(1e-9, 1e-9 * abs(up)):
        raise NotCertifiedError(f"uncorrelated: lower {lo!r} above upper {up!r} (a bug in the certificate)")
    up = max(up, lo)
    # TME <= TMECor <= cap_q: an exact lower bound equal to it proves the value, whichever float
    # upper bound is the tighter
    proven = lo_q if lo_q is not None and lo_q == cap_q else None
    if proven is not None or (P is None and up - lo <= eps):
        status = Status.OPTIMAL
    if up - lo > eps and proven is None and status == Status.OPTIMAL:
        status = Status.NODE_LIMIT  # the exact rounding lost what the floats had (kept honest)
    y = cor.adversary_plan if cor is not None else np.zeros(sf.n_sequences[game.adversary])
    return TreeSolveResult(
        equilibrium="uncorrelated", value=float(proven) if proven is not None else lo, lower=lo, upper=up,
        team_strategy=profile, adversary_plan=y, status=status, iterations=S.nodes,
        seconds=time.perf_counter() - t0, method="spatial branch-and-bound", backend="highs",
        parameters=SolveParameters(tol=tol, rtol=rtol, exact=exact, max_nodes=max_nodes,
                                   time_limit=time_limit),
        exact=proven, lower_exact=lo_q, upper_exact=up_q,
        info={"nodes": S.nodes, "products": n_products, "upper_from": upper_from,
              "correlated_upper": cap, "branch_and_bound_upper": bb_up,
              "lp_iterations": S.lp_iterations, "trace": S.trace, "stop": S.stop if status != Status.OPTIMAL else "gap"})
