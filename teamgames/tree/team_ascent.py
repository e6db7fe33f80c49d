r"""Profiles of behavioral strategies for TME's lower bound: alternating best responses of the members.

With every member's plan but member ``k``'s fixed, the team's guaranteed value is linear in ``x_k``
against the adversary's best response, so member ``k``'s best plan is the sequence-form LP

.. math::

    \max_{x_k \in Q_k,\, v} f^\top v \quad \text{s.t.} \quad F^\top v \le M_k x_k, \qquad
    (M_k)_{t s} = \sum_{z:\ \sigma_{adv}(z) = t,\ \sigma_k(z) = s} c_z \prod_{j \ne k} x_j(\sigma_j(z))

(Koller, Megiddo and von Stengel 1996).  Each member in turn plays its best plan against the others'
(a block-coordinate ascent of the TME objective; every step is an exact maximization, so the value
never decreases; it ends at a profile where no member alone can improve, a local optimum of the
"team best response" kind, Basilico et al. 2017, "Team-maxmin equilibrium: efficiency bounds and
algorithms", AAAI).  Every profile is scored by its float worst case minus the proven rounding margin
of :func:`~teamgames.tree.best_response.float_margin`, so the scores are lower bounds.

:class:`MemberResponse` keeps one HiGHS model per member whose coefficients ``M_k`` are replaced
between calls (the structure does not change) and warm-starts from the previous basis.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any, Sequence

import highspy
import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import SolverError
from .best_response import best_response, float_margin, leaf_weights, pure_plans_reach
from .bilinear import BilinearProgram
from .communication import DENOMINATORS, IPM_NONZEROS, exact_plan
from .evaluate import worst_case
from .model import TreeGame
from .results import TreeSolveResult
from .sequence_form import SequenceForm
from .strategy import Behavioral, behavioral_from_plan, realization_plan

__all__ = ["MemberResponse", "plans_of", "profile_value", "improve", "correlated_candidates", "rounded_profile",
           "uniform_plans"]

_INF = highspy.kHighsInf


def plans_of(P: BilinearProgram, x: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Each member's realization plan of the behavioral strategy read from the joint vector ``x``."""
    out = []
    for m, off in zip(P.members, P.offsets, strict=True):
        r = x[off:off + P.sf.n_sequences[m]]
        out.append(realization_plan(P.sf, m, behavioral_from_plan(P.sf, m, r)))
    return out


def uniform_plans(sf: SequenceForm, members: Sequence[int]) -> list[NDArray[np.float64]]:
    """Each member's realization plan of the uniform behavioral strategy."""
    return [realization_plan(sf, m, {int(i): np.full(int(sf.infoset_actions[i]), 1.0 / int(sf.infoset_actions[i]))
                                     for i in sf.infosets_of(m)}) for m in members]


def profile_value(sf: SequenceForm, members: Sequence[int], plans: Sequence[NDArray[np.float64]]
                  ) -> float:
    """The float worst case of the members' profile of plans, minus its proven rounding margin (a
    lower bound of the profile's exact worst case)."""
    w = leaf_weights(sf, dict(zip(members, plans, strict=True)))
    v, _ = best_response(sf, sf.game.adversary, w, maximize=False)
    return v - float_margin(sf, w)


class MemberResponse:
    """Member ``k``'s best plan against the adversary, the other members' plans fixed (an LP).

    One persistent HiGHS model: columns ``(x_k, v)``, rows ``F^T v - M_k x_k <= 0`` and
    ``E_k x_k = e_k``; only ``M_k``'s values change between calls.
    """

    def __init__(self, sf: SequenceForm, members: Sequence[int], k: int) -> None:
        adv = sf.game.adversary
        self.sf, self.members, self.k, self.m = sf, tuple(members), k, members[k]
        c = sf.leaf_reach * sf.leaf_payoff
        self._leaves = np.flatnonzero(c != 0)
        self._c = c[self._leaves]
        t, s = sf.leaf_seq[adv][self._leaves], sf.leaf_seq[self.m][self._leaves]
        n_adv, n_k = sf.n_sequences[adv], sf.n_sequences[self.m]
        key = s * n_adv + t  # column-major order of the entries of -M_k
        uniq, self._entry = np.unique(key, return_inverse=True)
        E, e = sf.constraints(self.m)
        F, f = sf.constraints(adv)
        nv = F.shape[0]
        self.n_k, self.n_adv = n_k, n_adv
        Mpat = sp.csc_array((np.ones(uniq.size), (uniq % n_adv, uniq // n_adv)), shape=(n_adv, n_k))
        A = sp.vstack([sp.hstack([-Mpat, F.T]), sp.hstack([E, sp.csr_array((E.shape[0], nv))])],
                      format="csc")
        A.sort_indices()
        # where each entry of -M_k sits in A's data: the M block's entries come first in each column
        # (rows 0 .. n_adv - 1), in the order of ``uniq``
        cols = uniq // n_adv
        rank = np.arange(uniq.size) - np.searchsorted(cols, cols)  # place within its column
        self._pos = (A.indptr[cols] + rank).astype(np.int64)
        self._A = A
        self._uniq = uniq
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = n_k + nv, A.shape[0]
        lp.col_cost_ = np.concatenate([np.zeros(n_k), -f])
        lp.col_lower_ = np.concatenate([np.zeros(n_k), np.full(nv, -_INF)])
        lp.col_upper_ = np.full(n_k + nv, _INF)
        lp.row_lower_ = np.concatenate([np.full(n_adv, -_INF), e])
        lp.row_upper_ = np.concatenate([np.zeros(n_adv), e])
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_ = A.indptr, A.indices
        self._lp = lp
        h = highspy.Highs()
        h.silent()
        # large LPs (Leduc poker 3p: 0.23 M nonzeros) go to the interior-point method, as the
        # sequence-form LP does (:data:`~teamgames.tree.communication.IPM_NONZEROS`); the plan need
        # not be a vertex, it is scored afterwards
        self.ipm = A.nnz >= IPM_NONZEROS // 10
        opts: tuple[tuple[str, Any], ...] = (("solver", "ipm"), ("run_crossover", "off")) if self.ipm else (
            ("solver", "simplex"), ("presolve", "off"), ("primal_feasibility_tolerance", 1e-10),
            ("dual_feasibility_tolerance", 1e-10))
        for key_, val in (*opts, ("threads", 1)):
            h.setOptionValue(key_, val)
        self.h = h
        self._basis: Any = None

    def solve(self, plans: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
        """Member ``k``'s best realization plan against the others' ``plans`` (its own is ignored).

        Raises
        ------
        SolverError
            If HiGHS does not report an optimum.
        """
        sf = self.sf
        w = self._c.copy()
        for j, other in enumerate(self.members):
            if j != self.k:
                w = w * np.asarray(plans[j], dtype=np.float64)[sf.leaf_seq[other][self._leaves]]
        vals = np.bincount(self._entry, weights=w, minlength=self._uniq.size)
        data = self._A.data.copy()
        data[self._pos] = -vals
        self._lp.a_matrix_.value_ = data
        h = self.h
        h.passModel(self._lp)
        if self._basis is not None and not self.ipm:
            h.setBasis(self._basis)
        h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal and not self.ipm:
            h.clearSolver()
            h.run()
        status = h.getModelStatus()
        sol = h.getSolution()
        # an interior point short of HiGHS's tolerances is still a nonnegative plan-like vector; it
        # is normalized into a behavioral strategy and scored, so only its quality is at stake
        usable = status == highspy.HighsModelStatus.kOptimal or (
            self.ipm and status == highspy.HighsModelStatus.kUnknown and sol.value_valid)
        if not usable:
            raise SolverError("uncorrelated: HiGHS did not solve a member's best-response LP",
                              status=h.modelStatusToString(status))
        if not self.ipm:
            self._basis = h.getBasis()
        return np.asarray(sol.col_value[:self.n_k], dtype=np.float64)


def improve(responses: Sequence[MemberResponse], plans: list[NDArray[np.float64]], value: float, *,
            rounds: int) -> tuple[list[NDArray[np.float64]], float]:
    """Alternating best responses from ``plans`` (at most ``rounds`` sweeps over the members, ending
    early when a sweep gains nothing), keeping the best profile seen and its score."""
    best, best_v = plans, value
    cur = list(plans)
    for _ in range(rounds):
        before = best_v
        for k, resp in enumerate(responses):
            sf, m = resp.sf, resp.m
            cur[k] = realization_plan(sf, m, behavioral_from_plan(sf, m, resp.solve(cur)))
            v = profile_value(sf, resp.members, cur)
            if v > best_v:
                best, best_v = list(cur), v
        if best_v <= before + 1e-12:
            break
    return best, best_v


def correlated_candidates(sf: SequenceForm, members: Sequence[int], cor: TreeSolveResult | None, *,
                          limit: int = 20) -> list[list[NDArray[np.float64]]]:
    """The pure profiles of largest weight in TMECor's support, as plans (candidates for TME)."""
    if cor is None or not hasattr(cor.team_strategy, "plans"):
        return []
    plans = np.asarray(cor.team_strategy.plans)  # type: ignore[union-attr]
    out = []
    for row in plans[np.argsort(-np.asarray(cor.team_strategy.weights))[:limit]]:  # type: ignore[union-attr]
        out.append([pure_plans_reach(sf, m, row[None, sf.infosets_of(m)])[0].astype(np.float64)
                    for m in members])
    return out


def rounded_profile(game: TreeGame, sf: SequenceForm, members: Sequence[int],
                    plans: Sequence[NDArray[np.float64]], *, prove: bool
                    ) -> tuple[float, Fraction | None, tuple[Behavioral, ...]]:
    """The members' plans as behavioral strategies and their worst case, in exact rationals where
    the game is exact (the probabilities rounded to rationals, the best of a few roundings; more of
    them with ``prove``): ``(value, exact value or None, profile)``."""
    best: tuple[float, Fraction | None, tuple[Behavioral, ...]] | None = None
    dens: tuple[int | None, ...] = (DENOMINATORS if prove else (10**8, None)) if game.is_exact else (None,)
    for den in dens:
        profile = []
        for m, r in zip(members, plans, strict=True):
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
