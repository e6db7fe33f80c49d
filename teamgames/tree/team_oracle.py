r"""The team's best response over profiles of pure plans: the oracle of the correlated value.

Against a fixed adversary realization plan ``y`` each leaf carries ``c(z) = pi_c(z) u(z)
y(sigma_adv(z))`` and the team's best correlated response is a single profile of pure plans
(a linear objective over the convex hull of the profiles is maximized at a vertex):

.. math::

    \mathrm{BR}(y) = \max_{(\pi_0, .., \pi_{T-1})\ \text{pure}} \sum_z c(z) \prod_i \pi_i(\sigma_i(z)).

It is NP-hard in general (von Stengel and Forges 2008; Celli and Gatti 2018).  Two exact methods:

* **enumeration** -- every reduced pure plan of the members but one (the largest), the last member
  best-responding by one bottom-up pass, vectorized over the enumerated profiles.  The float pass has
  a proven rounding margin ``m`` (:func:`~teamgames.tree.best_response.float_margin`); every profile
  whose float value is within ``2 m`` of the best is re-evaluated in exact rationals where the data
  are, so the maximum is exact (a profile below ``max - 2m`` cannot be the maximizer).
* **MILP** -- binary sequence variables per member (``E_i r_i = e_i``), one variable per group of
  leaves with the same team sequences, linearized as ``w <= r_i`` (``c > 0``) or
  ``w >= sum_i r_i - (T - 1)`` (``c < 0``) (Farina, Celli, Gatti and Sandholm 2018, section 4), solved by
  HiGHS; its upper bound is HiGHS's dual bound -- never the incumbent's value, which is below the
  maximum when HiGHS stops with a gap (a time limit, a relative gap) -- plus
  ``mip_feasibility_tolerance`` times ``sum |c|`` (a margin for the integrality and feasibility
  slack HiGHS accepts; not a proof), and no bound at all when HiGHS reports none.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import lcm
from typing import Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import ResourceLimitError, SolverError
from .best_response import best_response, best_response_exact, float_margin
from .sequence_form import SequenceForm, node_levels

__all__ = ["OracleResult", "OracleTimeLimit", "TeamBestResponse", "alternating_profile",
           "team_best_response", "relaxed_upper", "reduced_plan_count", "reduced_plans",
           "MAX_ENUMERATION"]

#: The most profiles enumeration visits before the MILP is used instead.
MAX_ENUMERATION = 200_000
_MIP_FEAS_TOL = 1e-10  # the smallest value HiGHS accepts
_CHUNK = 4_000_000  # entries of the (profiles x leaves) block evaluated at once


class OracleTimeLimit(SolverError):
    """The MILP oracle's time limit passed before HiGHS found a profile (no column, no bound)."""


@dataclass(frozen=True, eq=False)
class OracleResult:
    """A best profile against ``c``: its actions, its value, and a proven (or MILP) upper bound.

    ``actions[i]`` is the action at the game's information set ``i`` (``-1`` at the adversary's);
    ``value`` the float value of the profile; ``upper`` a bound on every profile's value (exact
    ``upper_exact`` where computed); ``proven`` whether ``upper`` is proven (enumeration) or the
    MILP's dual bound.
    """

    actions: NDArray[np.int64]
    value: float
    upper: float
    upper_exact: Fraction | None
    proven: bool
    method: str


def _children(sf: SequenceForm, owner: int) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {}
    for i in sf.infosets_of(owner).tolist():
        out.setdefault(int(sf.infoset_parent_seq[i]), []).append(i)
    return out


def reduced_plan_count(sf: SequenceForm, owner: int) -> int:
    """The number of reduced pure plans of ``owner`` (actions only where its own play can arrive)."""
    kids = _children(sf, owner)
    memo: dict[int, int] = {}
    for i in sf.bottom_up(owner).tolist():
        s0 = int(sf.infoset_seq_start[i])
        memo[-1 - i] = sum(_seq_count(s0 + a, kids, memo) for a in range(int(sf.infoset_actions[i])))
    return _seq_count(0, kids, memo)


def _seq_count(s: int, kids: dict[int, list[int]], memo: dict[int, int]) -> int:
    out = 1
    for i in kids.get(s, []):
        out *= memo[-1 - i]
    return out


def reduced_plans(sf: SequenceForm, owner: int) -> NDArray[np.int64]:
    """Every reduced pure plan of ``owner``: ``(K, n)`` actions at its ``n`` information sets (in
    :meth:`~teamgames.tree.sequence_form.SequenceForm.infosets_of` order; 0 where unreached)."""
    isets = sf.infosets_of(owner)
    pos = {int(i): j for j, i in enumerate(isets)}
    kids = _children(sf, owner)
    n = isets.size
    at_set: dict[int, NDArray[np.int64]] = {}
    for i in sf.bottom_up(owner).tolist():
        s0 = int(sf.infoset_seq_start[i])
        blocks = []
        for a in range(int(sf.infoset_actions[i])):
            blk = _seq_plans(s0 + a, kids, at_set, n).copy()
            blk[:, pos[i]] = a
            blocks.append(blk)
        at_set[i] = np.vstack(blocks)
    return _seq_plans(0, kids, at_set, n)


def _seq_plans(s: int, kids: dict[int, list[int]], at_set: dict[int, NDArray[np.int64]], n: int
               ) -> NDArray[np.int64]:
    out = np.zeros((1, n), dtype=np.int64)
    for i in kids.get(s, []):  # the sets below s are disjoint: a product of their plans
        b = at_set[i]
        out = (np.repeat(out, b.shape[0], axis=0) + np.tile(b, (out.shape[0], 1)))
    return out


class TeamBestResponse:
    """The team's best profile of pure plans against leaf coefficients ``c`` (see the module).

    Built once per game (the enumerated plans and their leaf reach do not depend on ``c``), then
    called with each adversary plan's coefficients.

    Parameters
    ----------
    sf
        The game's own sequence form.
    method
        ``"auto"`` (enumeration when at most ``max_enumeration`` profiles, else the MILP),
        ``"enumerate"`` or ``"milp"``.
    max_enumeration
        The most profiles enumeration may visit.

    Raises
    ------
    ResourceLimitError
        ``method="enumerate"`` with more profiles than ``max_enumeration``.
    """

    def __init__(self, sf: SequenceForm, *, method: str = "auto", max_enumeration: int = MAX_ENUMERATION
                 ) -> None:
        from .best_response import pure_plans_reach

        self.sf = sf
        team = list(sf.game.team)
        counts = {i: reduced_plan_count(sf, i) for i in team}
        self.last = last = max(team, key=lambda i: counts[i])
        total = 1
        for i in team:
            if i != last:
                total *= counts[i]
        self.n_profiles = total
        self.use_alternating = method == "alternating"
        self.use_milp = method == "milp" or (method == "auto" and total > max_enumeration)
        if self.use_milp or self.use_alternating:
            return
        if total > max_enumeration:
            raise ResourceLimitError(
                f"enumeration: {total} profiles, more than max_enumeration={max_enumeration}")
        self.others = [i for i in team if i != last]
        self.plans = [reduced_plans(sf, i) for i in self.others]
        grids = np.meshgrid(*[np.arange(p.shape[0]) for p in self.plans], indexing="ij") if self.plans else []
        self.idx = [gr.reshape(-1) for gr in grids]  # every profile of the others, as plan rows
        self.K = self.idx[0].size if self.idx else 1
        self.reach = [pure_plans_reach(sf, i, p) for i, p in zip(self.others, self.plans, strict=True)]
        L = sf.leaves.size
        # the others' joint reach of every leaf, leaves by profiles (kept when it fits)
        self.RT: NDArray[np.float64] | None = None
        if L * self.K <= _CHUNK * 4:
            self.RT = np.ascontiguousarray(self._reach_rows(slice(0, self.K)).T, dtype=np.float64)

    def _reach_rows(self, rows: slice) -> NDArray[np.bool_]:
        out = np.ones((rows.stop - rows.start, self.sf.leaves.size), dtype=bool)
        for j, r in enumerate(self.reach):
            out &= r[self.idx[j][rows]][:, self.sf.leaf_seq[self.others[j]]]
        return out

    def __call__(self, c: NDArray[np.float64], c_exact: Sequence[Fraction] | None = None, *,
                 time_limit: float | None = None, rel_gap: float = 0.0) -> OracleResult:
        """The best profile against ``c`` (exact upper bound when ``c_exact`` is given).

        ``time_limit`` (seconds) bounds the MILP, and ``rel_gap`` lets it stop at that relative gap;
        cut short, its incumbent and its dual bound (never the incumbent's value) are returned.
        """
        if self.use_alternating:
            return alternating_profile(self.sf, c)
        if self.use_milp:
            return _milp(self.sf, c, time_limit=time_limit, rel_gap=rel_gap)
        sf, last, K = self.sf, self.last, self.K
        L, n_b = sf.leaves.size, sf.n_sequences[last]
        C = sp.csr_array((c, (sf.leaf_seq[last], np.arange(L))), shape=(n_b, L))  # C[s, z] = c(z) [sigma(z) = s]
        vals = np.empty(K)
        order = sf.bottom_up(last)
        chunk = K if self.RT is not None else max(1, _CHUNK // max(1, L))
        for k0 in range(0, K, chunk):
            rows = slice(k0, min(K, k0 + chunk))
            RT = self.RT if self.RT is not None else self._reach_rows(rows).T.astype(np.float64)
            VT = np.asarray(C @ RT)  # (sequences of the last member) x (profiles)
            for i in order:
                s0, m = int(sf.infoset_seq_start[i]), int(sf.infoset_actions[i])
                VT[sf.infoset_parent_seq[i]] += VT[s0:s0 + m].max(axis=0)
            vals[rows] = VT[0]
        margin = float_margin(sf, c, factors=sf.depth + sf.game.n_team + 4)
        best = int(np.argmax(vals))
        upper_q = None
        if c_exact is not None:
            cand = np.flatnonzero(vals >= vals[best] - 2 * margin)
            upper_q, best = _exact_max(sf, c_exact, self.reach, self.idx, self.others, last, cand, best)
        w = c * self._reach_rows(slice(best, best + 1))[0]
        vb, acts_b = best_response(sf, last, w, maximize=True)
        actions = np.full(sf.game.n_infosets, -1, dtype=np.int64)
        for j, i in enumerate(self.others):
            actions[sf.infosets_of(i)] = self.plans[j][self.idx[j][best]]
        for i, a in acts_b.items():
            actions[i] = a
        upper = float(vals.max()) + margin
        if upper_q is not None:
            upper = min(upper, float(upper_q) + abs(float(upper_q)) * 2.0**-52 + 1e-300)
        return OracleResult(actions=actions, value=vb, upper=upper, upper_exact=upper_q, proven=True,
                            method=f"enumeration ({K} profiles)")


def team_best_response(sf: SequenceForm, c: NDArray[np.float64], *, c_exact: Sequence[Fraction] | None = None,
                       method: str = "auto", max_enumeration: int = MAX_ENUMERATION) -> OracleResult:
    """One call of :class:`TeamBestResponse` (see there)."""
    return TeamBestResponse(sf, method=method, max_enumeration=max_enumeration)(c, c_exact)


def _exact_max(sf: SequenceForm, c_exact: Sequence[Fraction], reach: list[NDArray[np.bool_]],
               idx: list[NDArray[np.int64]], others: list[int], last: int, cand: NDArray[np.int64],
               best: int) -> tuple[Fraction, int]:
    """The exact maximum over the candidate profiles (the last member best-responding exactly).

    Candidates reaching the same leaves (of nonzero coefficient) have the same value and are
    evaluated once; the pass runs in integers over the coefficients' common denominator.
    """
    den = lcm(*(q.denominator for q in c_exact if q))
    ints = [int(q * den) for q in c_exact]
    nonzero = np.array([q != 0 for q in c_exact], dtype=bool)
    seen: dict[bytes, int] = {}
    best_v: int | None = None
    for k in cand.tolist():
        mask = nonzero.copy()
        for j, r in enumerate(reach):
            mask &= r[idx[j][k]][sf.leaf_seq[others[j]]]
        key = np.packbits(mask).tobytes()
        if key in seen:
            continue
        wq = [x if m else 0 for x, m in zip(ints, mask.tolist(), strict=True)]
        v, _ = best_response_exact(sf, last, wq, maximize=True, zero=0)
        seen[key] = int(v)
        if best_v is None or v > best_v:
            best_v, best = int(v), k
    assert best_v is not None
    return Fraction(best_v, den), best


def _milp(sf: SequenceForm, c: NDArray[np.float64], *, time_limit: float | None = None,
          rel_gap: float = 0.0, node_limit: int | None = None) -> OracleResult:
    """The MILP oracle (see the module); its ``upper`` is HiGHS's dual bound, never its incumbent.

    ``rel_gap`` (HiGHS's ``mip_rel_gap``) and ``node_limit`` (``mip_max_nodes``) let HiGHS stop
    early with a gap: the incumbent still enters the master as a column, and the bound stays valid.
    """
    import warnings

    from scipy.optimize import Bounds, LinearConstraint, milp

    g = sf.game
    team = list(g.team)
    offs = np.cumsum([0] + [sf.n_sequences[i] for i in team])
    # leaves grouped by their team sequences, coefficients summed
    key = np.stack([sf.leaf_seq[i] for i in team], axis=1)
    nz = c != 0
    uniq, inv = np.unique(key[nz], axis=0, return_inverse=True)
    coef = np.bincount(inv.reshape(-1), weights=c[nz], minlength=uniq.shape[0])
    n_r, n_w = int(offs[-1]), uniq.shape[0]
    rows, cols, vals, lo, hi = [], [], [], [], []
    r = 0
    for j, i in enumerate(team):  # E_i r_i = e_i
        E, e = sf.constraints(i)
        Ec = E.tocoo()
        rows.append(Ec.row + r)
        cols.append(Ec.col + offs[j])
        vals.append(Ec.data)
        lo.append(e)
        hi.append(e)
        r += E.shape[0]
    T = len(team)
    seqs = uniq + offs[:-1][None, :]  # (groups, members): each group's sequence variables
    pos = np.flatnonzero(coef > 0)
    if pos.size:  # w_g <= r_i(sigma_i) for every member: T rows per group
        rr = r + np.arange(pos.size * T)
        rows += [rr, rr]
        cols += [np.repeat(n_r + pos, T), seqs[pos].reshape(-1)]
        vals += [np.ones(rr.size), -np.ones(rr.size)]
        lo.append(np.full(rr.size, -np.inf))
        hi.append(np.zeros(rr.size))
        r += rr.size
    neg = np.flatnonzero(coef < 0)
    if neg.size:  # w_g >= sum_i r_i(sigma_i) - (T - 1): one row per group
        rr = r + np.arange(neg.size)
        rows += [rr, np.repeat(rr, T)]
        cols += [n_r + neg, seqs[neg].reshape(-1)]
        vals += [np.ones(neg.size), -np.ones(neg.size * T)]
        lo.append(np.full(neg.size, -(T - 1.0)))
        hi.append(np.full(neg.size, np.inf))
        r += neg.size
    A = sp.csr_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                     shape=(r, n_r + n_w))
    obj = np.concatenate([np.zeros(n_r), -coef])
    integrality = np.concatenate([np.ones(n_r), np.zeros(n_w)])
    options: dict[str, object] = {"mip_rel_gap": rel_gap, "mip_feasibility_tolerance": _MIP_FEAS_TOL,
                                  "presolve": True}
    if node_limit is not None:
        options["mip_max_nodes"] = int(node_limit)
    if time_limit is not None:
        options["time_limit"] = max(1.0, float(time_limit))
    with warnings.catch_warnings():  # scipy passes HiGHS's own option names on, with a warning
        warnings.filterwarnings("ignore", message="Unrecognized options detected")
        res = milp(obj, integrality=integrality, bounds=Bounds(0, 1),
                   constraints=LinearConstraint(A, np.concatenate(lo), np.concatenate(hi)), options=options)
    if res.status == 1 and res.x is None:
        raise OracleTimeLimit("team best response MILP: stopped by the time limit before a profile",
                              status=res.message)
    if res.status not in (0, 1) or res.x is None:
        raise SolverError("team best response MILP: HiGHS did not solve it", status=res.message)
    x = np.rint(res.x[:n_r])
    actions = np.full(g.n_infosets, -1, dtype=np.int64)
    for j, i in enumerate(team):
        xi = x[offs[j]:offs[j + 1]]
        for s in sf.infosets_of(i).tolist():
            s0, m = int(sf.infoset_seq_start[s]), int(sf.infoset_actions[s])
            actions[s] = int(np.argmax(xi[s0:s0 + m]))
    # the bound is HiGHS's dual bound (an incumbent stopped with a gap is below the maximum); none
    # reported: no bound at all (the caller caps it by a relaxation)
    dual = getattr(res, "mip_dual_bound", None)
    upper = np.inf
    if dual is not None and np.isfinite(dual):
        upper = -float(dual) + _MIP_FEAS_TOL * float(np.abs(coef).sum()) * (T + 1) + float_margin(sf, c)
    return OracleResult(actions=actions, value=-float(res.fun), upper=upper, upper_exact=None,
                        proven=False, method="milp" if res.status == 0 else "milp (stopped with a gap)")


def alternating_profile(sf: SequenceForm, c: NDArray[np.float64], *, max_rounds: int = 100) -> OracleResult:
    """A heuristic profile: each member in turn best-responds exactly to the others' pure plans.

    Starts with each member best-responding to the others playing uniformly, then improves one
    member at a time until no member's best response raises the value (a local optimum: no proof
    of optimality, so ``upper`` is infinite and ``proven`` False; the caller bounds it otherwise).
    """
    from .best_response import pure_plans_reach

    g = sf.game
    team = list(g.team)
    reach: dict[int, NDArray[np.float64]] = {}
    for i in team:  # uniform behavior of each member, as a realization plan
        r = np.zeros(sf.n_sequences[i])
        r[0] = 1.0
        for s in sf.bottom_up(i)[::-1]:
            s0, m = int(sf.infoset_seq_start[s]), int(sf.infoset_actions[s])
            r[s0:s0 + m] = r[sf.infoset_parent_seq[s]] / m
        reach[i] = r
    actions = np.full(g.n_infosets, -1, dtype=np.int64)
    value = -np.inf
    for rnd in range(max_rounds):
        improved = False
        for i in team:
            w = c.copy()
            for j in team:
                if j != i:
                    w *= reach[j][sf.leaf_seq[j]]
            v, acts = best_response(sf, i, w, maximize=True)
            if rnd == 0 or v > value + 1e-12 * max(1.0, abs(value)):  # the first round sets every plan
                improved = improved or rnd > 0
                value = v
                for s, a in acts.items():
                    actions[s] = a
                isets = sf.infosets_of(i)
                reach[i] = pure_plans_reach(sf, i, actions[isets][None, :])[0].astype(np.float64)
        if rnd > 0 and not improved:
            break
    w = c.copy()
    for i in team:
        w *= reach[i][sf.leaf_seq[i]]
    return OracleResult(actions=actions, value=float(w.sum()), upper=np.inf, upper_exact=None,
                        proven=False, method="alternating best responses")


def relaxed_upper(sf: SequenceForm, c: NDArray[np.float64]) -> float:
    """An upper bound on every profile's value: the team choosing at each node as if it saw the history.

    ``max_profiles sum_z c(z) rho(z) <= V(root)`` for ``V(z) = c(z)``, ``V(h) = max`` over the
    children at a team node and the sum elsewhere (``c`` already carries chance and adversary
    reach): one bottom-up pass, plus its rounding margin.  A cheap, valid, usually loose bound.
    """
    g = sf.game
    V = np.zeros(g.n_nodes)
    V[sf.leaves] = c
    team = (g.kind == 1) & (g.player < g.n_team)
    levels = node_levels(g)
    for lvl in reversed(levels[:-1]):
        inner = lvl[g.child_start[lvl + 1] > g.child_start[lvl]]
        if not inner.size:
            continue
        counts = g.child_start[inner + 1] - g.child_start[inner]
        rel = np.cumsum(counts) - counts
        idx = np.repeat(g.child_start[inner], counts) + np.arange(int(counts.sum())) - np.repeat(rel, counts)
        vals = V[g.child[idx]]
        mx = np.maximum.reduceat(vals, rel)
        sm = np.add.reduceat(vals, rel)
        V[inner] = np.where(team[inner], mx, sm)
    return float(V[0]) + float_margin(sf, c)

