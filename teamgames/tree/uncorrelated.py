r"""TME: the team's value when its members cannot correlate, by spatial branch-and-bound, certified.

Each member plays its own behavioral strategy, independently (the team-maxmin equilibrium of von
Stengel and Koller 1997, "Team-maxmin equilibria", Games and Economic Behavior 21).  For a team of two
with realization plans ``x1 in Q1``, ``x2 in Q2`` and the adversary's ``y`` (``F y = f``),

.. math::

    \mathrm{TME} = \max_{x_1 \in Q_1,\, x_2 \in Q_2} \min_{y \in Q_{adv}}
        \sum_z c_z\, x_1(\sigma_1(z))\, x_2(\sigma_2(z))\, y(\sigma_{adv}(z)),
    \qquad c_z = \pi_c(z) u(z).

The inner minimum is an LP whose dual is ``max f.v s.t. F^T v <= b(w)`` with
``b(w)_t = sum_{z: sigma_adv(z) = t} c_z w(z)`` (the sequence-form LP, as in
:mod:`teamgames.tree.communication`), so TME is ``max f.v`` over ``x1, x2, v`` and the products
``w_{st} = x1(s) x2(t)``, one per pair of nonempty sequences.  The products are tied together by
the reformulation-linearization rows of the two plan polytopes (Sherali and Adams 1990; each plan
equality of one member times a sequence variable of the other), and on a box ``[lo, hi]`` of the
sequence variables each product met at a leaf is relaxed by its McCormick envelope (McCormick 1976).
The result is an LP whose value bounds the box's best value from above.  At the root it is at least
TMECor: its products contain every distribution over pairs of pure plans.

**Branch-and-bound.** Boxes are explored best bound first.  Each box's LP (HiGHS through
:func:`scipy.optimize.linprog`, dual simplex, status checked) gives an upper bound; its ``x1, x2``, normalized
into behavioral strategies and improved by alternating best responses (fix ``x2``: the best ``x1``
against the adversary's best response is the sequence-form LP; then the other way), give
candidates whose float worst case (minus its proven margin) raises the incumbent, as do the pure
profiles in TMECor's support.  The sequence variable whose products violate their envelopes most
(``|w - x1(s) x2(t)|`` weighted by the products' ``sum |c_z|``, times its interval's width) is split
at its interval's midpoint; interval bounds are propagated through the sequence-form
equalities (``x(sigma) = sum_a x(sigma_I a)``).  A team of one has no products: the root LP is the
zero-sum value, found through the same path.

**Certificate.** ``lower`` is the worst case of the returned profile (exact rationals on a game with
exact data, its probabilities rounded to rationals; :func:`teamgames.tree.evaluate.worst_case`).
``upper`` is the largest bound over the boxes still open or closed, each box's bound computed not
from the LP's reported value but from its dual multipliers: for any multipliers the Lagrangian bound
of Neumaier and Shcherbina (2004, "Safe bounds in linear and mixed-integer linear programming",
Math. Programming 99) is valid, every variable being boxed (``|v| <= sum_z |c_z| + 1``, which the
bottom-up solution meets, so the LP's value is unchanged).  A margin covers (i) the rounding of that
bound's own evaluation, ``gamma_k`` times the sum of the absolute values of its terms, (ii) the
rounding of the envelopes' coefficients (products of numbers in ``[0, 1]``: a true product point
violates a row by at most ``8u``, weighted by the row's multiplier) and (iii) the rounding of
``c_z`` (at most ``gamma_depth * sum |c_z|``).  A box HiGHS reports infeasible is dropped (trusting
that report).  ``upper`` is also capped by TMECor's proven upper bound (``TME <= TMECor``).
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import GameValidationError, NotCertifiedError, SolverError
from ..results import SolveParameters, Status
from ._options import check_flag, check_positive_int, check_time_limit, check_tolerances
from .best_response import best_response, float_margin, leaf_weights, pure_plans_reach
from .communication import DENOMINATORS, exact_plan, zero_sum_lp
from .evaluate import worst_case
from .model import TreeGame
from .results import TreeSolveResult
from .sequence_form import SequenceForm, sequence_form
from .strategy import Behavioral, behavioral_from_plan, realization_plan

__all__ = ["solve_uncorrelated", "MAX_NODES"]

#: The default branch-and-bound node limit.
MAX_NODES = 20_000
_U = 2.0 ** -53


def _gamma(k: int) -> float:
    return k * _U / (1.0 - k * _U)


@dataclass(frozen=True, eq=False)
class _Program:
    """The bilinear program of a team of one or two on the sequence form (static data)."""

    sf: SequenceForm
    members: tuple[int, ...]
    offsets: tuple[int, ...]  # where each member's sequences start in the joint vector
    n_x: int
    pair_a: NDArray[np.int64]  # joint index of the first factor of each product
    pair_b: NDArray[np.int64]
    pair_weight: NDArray[np.float64]  # sum |c_z| over the product's leaves
    M: sp.csr_array  # adversary sequences x (x, w): the dual's right-hand side b = M (x, w)
    F: sp.csr_array
    f: NDArray[np.float64]
    G: sp.csr_array  # the members' plan constraints, block diagonal over x
    g: NDArray[np.float64]
    v_bound: float
    c_error: float
    top: sp.csr_array  # the dual rows [-M, F^T] of every box's LP (static)
    A_eq: sp.csr_array  # the plan and RLT rows [G, 0] of every box's LP (static)


def _program(game: TreeGame, sf: SequenceForm) -> _Program:
    members, adv = tuple(game.team), game.adversary
    n = [sf.n_sequences[i] for i in members]
    offsets = tuple(int(o) for o in np.concatenate([[0], np.cumsum(n)[:-1]]))
    n_x = int(sum(n))
    c = sf.leaf_reach * sf.leaf_payoff
    s1 = sf.leaf_seq[members[0]] + offsets[0]
    if len(members) == 1:
        col, pa, pb, pw = s1, np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    else:
        s2 = sf.leaf_seq[members[1]] + offsets[1]
        both = (s1 != offsets[0]) & (s2 != offsets[1])
        col = np.where(s1 == offsets[0], s2, s1).astype(np.int64)
        n2 = n[1] - 1  # every pair of nonempty sequences is a product variable (for the RLT rows)
        idx = (s1[both] - offsets[0] - 1) * n2 + (s2[both] - offsets[1] - 1)
        col[both] = n_x + idx
        grid = np.arange((n[0] - 1) * n2)
        pa, pb = (grid // n2 + offsets[0] + 1).astype(np.int64), (grid % n2 + offsets[1] + 1).astype(np.int64)
        pw = np.bincount(idx, weights=np.abs(c[both]), minlength=pa.size).astype(np.float64)
    nz = n_x + pa.size
    M = sp.csr_array((c, (sf.leaf_seq[adv], col)), shape=(sf.n_sequences[adv], nz))
    F, f = sf.constraints(adv)
    blocks = [sf.constraints(i) for i in members]
    G = sp.block_diag([E for E, _ in blocks], format="csr")
    G = sp.hstack([G, sp.csr_array((G.shape[0], pa.size))], format="csr")
    g = np.concatenate([e for _, e in blocks])
    if len(members) == 2:
        R = _rlt_rows(blocks[0][0], blocks[1][0], offsets, n_x)
        G = sp.vstack([G, R], format="csr")
        g = np.concatenate([g, np.zeros(R.shape[0])])
    total = float(np.abs(c).sum())
    nv = F.shape[0]
    top = sp.hstack([-M, F.T], format="csr")
    A_eq = sp.hstack([G, sp.csr_array((G.shape[0], nv))], format="csr")
    return _Program(sf=sf, members=members, offsets=offsets, n_x=n_x, pair_a=pa, pair_b=pb,
                    pair_weight=pw, M=M, F=F, f=f, G=G, g=g, v_bound=total + 1.0,
                    c_error=_gamma(sf.depth + 2) * total, top=top, A_eq=A_eq)


def _rlt_rows(E1: sp.csr_array, E2: sp.csr_array, offsets: tuple[int, ...], n_x: int) -> sp.csr_array:
    r"""The reformulation-linearization rows (Sherali and Adams 1990) of the two plan polytopes.

    Each member's plan row ``sum_s E1[k, s] x1(s) = 0`` (``k >= 1``) times ``x2(t)`` (``t >= 1``)
    gives ``sum_s E1[k, s] w(s, t) = 0`` with ``w(0, t) = x2(t)``, and symmetrically: rows met by every
    true product point, which tie the products of one plan's sequences together.
    """
    n1, n2 = E1.shape[1] - 1, E2.shape[1] - 1
    rows, cols, vals = [], [], []
    nrow = 0

    def var(s: int, t: int) -> int:  # s, t: member-local sequence numbers, not both 0
        if s == 0:
            return offsets[1] + t
        if t == 0:
            return offsets[0] + s
        return n_x + (s - 1) * n2 + (t - 1)

    for E, other, first in ((E1, n2, True), (E2, n1, False)):
        E = E.tocsr()
        for k in range(1, E.shape[0]):
            seqs, coef = E.indices[E.indptr[k]:E.indptr[k + 1]], E.data[E.indptr[k]:E.indptr[k + 1]]
            for t in range(1, other + 1):
                for s_, a in zip(seqs.tolist(), coef.tolist(), strict=True):
                    rows.append(nrow)
                    cols.append(var(s_, t) if first else var(t, s_))
                    vals.append(a)
                nrow += 1
    return sp.csr_array((vals, (rows, cols)), shape=(nrow, n_x + n1 * n2))


@dataclass(frozen=True, eq=False)
class _Relaxed:
    upper: float  # the proven bound of the box
    x: NDArray[np.float64]  # the relaxation's sequence variables (joint vector)
    violation: NDArray[np.float64]  # weighted |w - x_a x_b| per product


def _relax(P: _Program, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> _Relaxed | None:
    """The McCormick LP of the box ``[lo, hi]`` and its safe dual bound (None: infeasible box)."""
    from scipy.optimize import linprog

    n_x = P.n_x
    nz, nv = n_x + P.pair_a.size, P.F.shape[0]
    mcp = np.flatnonzero(P.pair_weight > 0)  # envelopes for the products met at a leaf
    npair = mcp.size
    a, b = P.pair_a[mcp], P.pair_b[mcp]
    la, ua, lb, ub = lo[a], hi[a], lo[b], hi[b]
    r = np.arange(npair)
    w = n_x + mcp
    # rows: la b + lb a - w <= la lb; ua b + ub a - w <= ua ub; w - ua b - lb a <= -ua lb;
    #       w - la b - ub a <= -la ub
    rows = np.concatenate([np.repeat(4 * r + k, 3) for k in range(4)])
    cols = np.concatenate([np.stack([b, a, w], axis=1).ravel()] * 4)
    vals = np.concatenate([np.stack([la, lb, -np.ones(npair)], axis=1).ravel(),
                           np.stack([ua, ub, -np.ones(npair)], axis=1).ravel(),
                           np.stack([-ua, -lb, np.ones(npair)], axis=1).ravel(),
                           np.stack([-la, -ub, np.ones(npair)], axis=1).ravel()])
    order = np.argsort(rows, kind="stable")
    mc = sp.csr_array((vals[order], (rows[order], cols[order])), shape=(4 * npair, nz + nv))
    rhs_mc = np.stack([la * lb, ua * ub, -ua * lb, -la * ub], axis=1).ravel()
    A_ub = sp.vstack([P.top, mc], format="csr")
    b_ub = np.concatenate([np.zeros(P.M.shape[0]), rhs_mc])
    A_eq = P.A_eq
    cost = np.concatenate([np.zeros(nz), -P.f])
    # the products' boxes, widened by 2u so that the rounded corner products hold every true product
    zlo = np.concatenate([lo, lo[P.pair_a] * lo[P.pair_b] * (1 - 2 * _U), np.full(nv, -P.v_bound)])
    zhi = np.concatenate([hi, hi[P.pair_a] * hi[P.pair_b] * (1 + 2 * _U), np.full(nv, P.v_bound)])
    res = linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=P.g, bounds=np.stack([zlo, zhi], axis=1),
                  method="highs-ds")
    if res.status == 2:
        return None
    if res.status != 0 or res.x is None:
        raise SolverError("uncorrelated: HiGHS did not solve a McCormick relaxation", status=res.message)
    # Neumaier-Shcherbina: for lam_ub <= 0 and any lam_eq, min cost.z >= lam.b + sum_j min(r_j z_j)
    lu = np.minimum(np.asarray(res.ineqlin.marginals, dtype=np.float64), 0.0)
    le = np.asarray(res.eqlin.marginals, dtype=np.float64)
    red = cost - A_ub.T @ lu - A_eq.T @ le
    terms = np.concatenate([lu * b_ub, le * P.g, np.minimum(red * zlo, red * zhi)])
    bound = -float(terms.sum())
    scale = np.maximum(np.abs(zlo), np.abs(zhi))
    absum = (float(np.abs(terms).sum()) + float(scale @ (np.abs(cost) + abs(A_ub).T @ np.abs(lu)
                                                          + abs(A_eq).T @ np.abs(le))))
    k = A_ub.shape[0] + A_eq.shape[0] + nz + nv + 4
    margin = 2.0 * _gamma(k) * absum + 8 * _U * float(np.abs(lu[P.M.shape[0]:]).sum()) + P.c_error
    x = np.clip(res.x[:n_x], lo, hi)
    viol = np.abs(res.x[n_x:nz] - x[P.pair_a] * x[P.pair_b]) * P.pair_weight
    return _Relaxed(upper=bound + margin + 1e-300, x=x, violation=viol)


def _tighten(P: _Program, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> bool:
    """Propagate ``x(sigma) = sum_a x(sigma_I a)`` into the box, in place; False if it is empty."""
    sf, slack = P.sf, 1e-12
    for _ in range(2):
        for m, off in zip(P.members, P.offsets, strict=True):
            for i in sf.bottom_up(m)[::-1]:
                s0, k = off + int(sf.infoset_seq_start[i]), int(sf.infoset_actions[i])
                p = off + int(sf.infoset_parent_seq[i])
                kids = slice(s0, s0 + k)
                hi[kids] = np.minimum(hi[kids], hi[p])
                others = hi[kids].sum() - hi[kids]
                lo[kids] = np.maximum(lo[kids], lo[p] - others - slack)
                hi[p] = min(hi[p], float(hi[kids].sum()) + slack)
                lo[p] = max(lo[p], float(lo[kids].sum()) - slack)
    return bool(np.all(lo <= hi + 1e-12))


def _plans(P: _Program, x: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Each member's realization plan of the behavioral strategy read from the joint vector."""
    out = []
    for m, off in zip(P.members, P.offsets, strict=True):
        r = x[off:off + P.sf.n_sequences[m]]
        out.append(realization_plan(P.sf, m, behavioral_from_plan(P.sf, m, r)))
    return out


def _value(P: _Program, plans: Sequence[NDArray[np.float64]]) -> float:
    """The float worst case of a profile of plans, minus its proven rounding margin."""
    w = leaf_weights(P.sf, dict(zip(P.members, plans, strict=True)))
    v, _ = best_response(P.sf, P.sf.game.adversary, w, maximize=False)
    return v - float_margin(P.sf, w)


def _best_member(P: _Program, plans: list[NDArray[np.float64]], k: int) -> NDArray[np.float64]:
    """Member ``k``'s best plan against the adversary when the others play ``plans``."""
    sf, adv = P.sf, P.sf.game.adversary
    m = P.members[k]
    c = sf.leaf_reach * sf.leaf_payoff
    for j, other in enumerate(P.members):
        if j != k:
            c = c * plans[j][sf.leaf_seq[other]]
    Mk = sp.csr_array((c, (sf.leaf_seq[adv], sf.leaf_seq[m])), shape=(sf.n_sequences[adv], sf.n_sequences[m]))
    E, e = sf.constraints(m)
    return np.asarray(zero_sum_lp(Mk, E, e, P.F, P.f).z, dtype=np.float64)


def _improve(P: _Program, plans: list[NDArray[np.float64]], value: float, *, rounds: int
             ) -> tuple[list[NDArray[np.float64]], float]:
    """Alternating best responses from ``plans``, keeping the best profile seen."""
    best, best_v = plans, value
    cur = list(plans)
    for _ in range(rounds):
        before = best_v
        for k in range(len(P.members)):
            m = P.members[k]
            cur[k] = realization_plan(P.sf, m, behavioral_from_plan(P.sf, m, _best_member(P, cur, k)))
            v = _value(P, cur)
            if v > best_v:
                best, best_v = list(cur), v
        if best_v <= before + 1e-12:
            break
    return best, best_v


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


def _profile_candidates(P: _Program, cor: TreeSolveResult | None) -> list[list[NDArray[np.float64]]]:
    """The pure profiles in TMECor's support, as plans (each a candidate profile for TME)."""
    if cor is None or not hasattr(cor.team_strategy, "plans"):
        return []
    plans = np.asarray(cor.team_strategy.plans)  # type: ignore[union-attr]
    out = []
    for row in plans[np.argsort(-np.asarray(cor.team_strategy.weights))[:20]]:  # type: ignore[union-attr]
        out.append([pure_plans_reach(P.sf, m, row[None, P.sf.infosets_of(m)])[0].astype(np.float64)
                    for m in P.members])
    return out


@dataclass
class _Search:
    """The state of a branch-and-bound run."""

    best: list[NDArray[np.float64]]
    best_v: float
    closed_up: float = -np.inf  # the largest bound of a box closed without reaching the incumbent
    nodes: int = 0
    open_up: float = -np.inf
    stop: str = "gap"


def _offer(P: _Program, S: _Search, plans: list[NDArray[np.float64]], *, rounds: int) -> None:
    v = _value(P, plans)
    if rounds:
        plans, v = _improve(P, plans, v, rounds=rounds)
    if v > S.best_v:
        S.best, S.best_v = plans, v


def _branch(P: _Program, rel: _Relaxed, lo: NDArray[np.float64], hi: NDArray[np.float64]
            ) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Two boxes splitting the sequence variable with the most weighted envelope violation (summed
    over its products, times its interval's width) at its interval's midpoint."""
    score = (np.bincount(P.pair_a, weights=rel.violation, minlength=P.n_x)
             + np.bincount(P.pair_b, weights=rel.violation, minlength=P.n_x)) * (hi - lo)
    j = int(np.argmax(score))
    # the midpoint, not the relaxed value: on 3-player Kuhn poker (player 1 the adversary) it closed
    # the gap four times faster per node (0.0005 after 160 boxes, against 0.0023 at the relaxed value)
    cut = 0.5 * float(lo[j] + hi[j])
    lo1, hi1, lo2, hi2 = lo.copy(), hi.copy(), lo.copy(), hi.copy()
    hi1[j], lo2[j] = cut, cut
    return [(lo1, hi1), (lo2, hi2)]


def _search(P: _Program, S: _Search, *, eps: float, cap: float, max_nodes: int,
            time_limit: float | None, t0: float) -> Status:
    """Best-bound-first spatial branch-and-bound; ``S`` holds the incumbent and the closed bounds."""
    lo, hi = np.zeros(P.n_x), np.ones(P.n_x)
    lo[list(P.offsets)] = 1.0
    heap: list[tuple[float, int, NDArray[np.float64], NDArray[np.float64], _Relaxed]] = []
    count = 0

    def visit(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> None:
        nonlocal count
        if not _tighten(P, lo, hi):
            return
        rel = _relax(P, lo, hi)
        S.nodes += 1
        if rel is None:
            return
        _offer(P, S, _plans(P, rel.x), rounds=3)
        up = min(rel.upper, cap)
        if up <= S.best_v + eps or rel.violation.size == 0 or float(rel.violation.max()) <= 1e-13:
            S.closed_up = max(S.closed_up, up)
            return
        count += 1
        heapq.heappush(heap, (-up, count, lo, hi, rel))

    visit(lo, hi)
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
        for blo, bhi in _branch(P, rel, lo, hi):
            visit(blo, bhi)
    S.open_up = max((-h[0] for h in heap), default=-np.inf)
    return status


def _final(game: TreeGame, P: _Program, plans: list[NDArray[np.float64]], *, prove: bool
           ) -> tuple[float, Fraction | None, tuple[Behavioral, ...]]:
    """The worst case of the profile, exactly where the game is exact (best over the roundings)."""
    sf = P.sf
    best: tuple[float, Fraction | None, tuple[Behavioral, ...]] | None = None
    dens: tuple[int | None, ...] = (DENOMINATORS if prove else (10**8, None)) if game.is_exact else (None,)
    for den in dens:
        profile = []
        for m, r in zip(P.members, plans, strict=True):
            isets = sf.infosets_of(m)
            if game.is_exact:
                probs, probs_q, _ = exact_plan(sf, m, r, den)
                ex: tuple[tuple[Fraction, ...], ...] | None = tuple(probs_q[int(i)] for i in isets)
            else:
                probs, ex = behavioral_from_plan(sf, m, r), None
            profile.append(Behavioral(owner=m, infosets=isets, probs=tuple(probs[int(i)] for i in isets),
                                      exact=ex))
        ev = worst_case(game, profile)
        if best is None or ev.value > best[0]:
            best = (ev.value, ev.exact, tuple(profile))
    assert best is not None
    return best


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
    P = _program(game, sf)
    eps = tol + rtol * game.payoff_range
    if correlated is not None and correlated.equilibrium != "correlated":
        raise GameValidationError("correlated: must be a TMECor result (equilibrium 'correlated'), "
                                  f"not {correlated.equilibrium!r}")
    cap, cap_q, cor = _correlated_cap(game, tol, time_limit, correlated)
    S = _Search(best=[np.ones(sf.n_sequences[m]) for m in P.members], best_v=-np.inf)
    S.best = _plans(P, np.ones(P.n_x))
    S.best_v = _value(P, S.best)
    for cand in _profile_candidates(P, cor):
        _offer(P, S, cand, rounds=3)
    status, searched = Status.OPTIMAL, cap - S.best_v > eps
    if searched:
        status = _search(P, S, eps=eps, cap=cap, max_nodes=max_nodes, time_limit=time_limit, t0=t0)
    lo, lo_q, profile = _final(game, P, S.best, prove=exact)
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
        info={"nodes": S.nodes, "products": int(P.pair_a.size), "upper_from": upper_from,
              "correlated_upper": cap, "branch_and_bound_upper": bb_up, "stop": S.stop if status != Status.OPTIMAL else "gap"})
