r"""TMECom: the team's value when its members communicate, a sequence-form LP, certified.

With communication the team acts as one player who knows what any member knows: its information
set at a team node is the acting member together with every member's information key there (the
team observation; :func:`~teamgames.tree.sequence_form.team_as_one_form`).  Against the adversary
this is a two-player zero-sum game with perfect recall, whose value is the sequence-form LP of
Koller, Megiddo and von Stengel (1994) (von Stengel 1996, Theorem 4.4): with the team's plan ``x``
(``E x = e``), the adversary's ``y`` (``F y = f``) and ``A[s, t] = sum_z pi_c(z) u(z)`` over the leaves
with team sequence ``s`` and adversary sequence ``t``,

.. math::

    \max_{x, v}\ f^\top v \quad \text{s.t.}\quad F^\top v \le A^\top x,\quad E x = e,\quad x \ge 0,

whose dual (the adversary's problem) has ``y`` as the multipliers of ``F^T v <= A^T x``.  TMECom is
the largest team value: every other device (none, ex-ante) is a restriction of this player.

The certificate does not trust the LP: ``lower`` is the exact worst case of the returned team
strategy (rounded to rationals, its adversary best response computed exactly; Fractions where the
data are rational), ``upper`` the exact value of the team's best response to the returned adversary
plan; the value is proven where the two meet.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import GameValidationError, NotCertifiedError, SolverError
from ..exact import rationalize_distribution
from ..numerics import float_down, float_up
from ..results import SolveParameters, Status
from ._options import check_flag, check_tolerances
from .best_response import best_response, best_response_exact, float_margin, leaf_weights, leaf_weights_exact
from .model import TreeGame
from .results import TreeSolveResult
from .sequence_form import ADVERSARY, TEAM, SequenceForm, team_as_one_form
from .strategy import Behavioral, behavioral_from_plan, realization_plan, realization_plan_exact

__all__ = ["solve_communication", "zero_sum_lp", "LPSolution", "IPM_NONZEROS", "payoff_matrix", "exact_plan",
           "DENOMINATORS"]

#: The denominators tried when rounding a float plan to rationals (None: the floats' own value).
DENOMINATORS: tuple[int | None, ...] = (10**4, 10**8, None)


@dataclass(frozen=True, eq=False)
class LPSolution:
    """A solve of ``max f.v s.t. F^T v <= M z, G z = g, z >= 0``: ``z``, ``v``, the multipliers ``y``
    of the inequalities (the adversary's plan) and the objective ``f.v``."""

    z: NDArray[np.float64]
    v: NDArray[np.float64]
    y: NDArray[np.float64]
    value: float
    method: str = "highs"


#: Constraint-matrix nonzeros from which the sequence-form LP goes to HiGHS's interior-point method
#: (with crossover) instead of its default (simplex). Measured on 2026-12-23 (quiet 2-core machine):
#: goofspiel 3p with 4 hidden cards (107,042 columns, 0.39 M nonzeros) took 4.3 s by simplex and
#: 13.4 s by interior point; Leduc poker 3p (245,258 columns, 1.41 M nonzeros) had not finished by
#: simplex after 9.6 min and took 259 s by interior point. The certificate does not depend on the
#: method: it is recomputed from the returned plans (:func:`_bounds`).
IPM_NONZEROS = 1_000_000


def zero_sum_lp(M: sp.csr_array, G: sp.csr_array, g: NDArray[np.float64], F: sp.csr_array,
                f: NDArray[np.float64]) -> LPSolution:
    """Solve ``max f.v s.t. F^T v - M z <= 0, G z = g, z >= 0, v free`` with HiGHS.

    Raises
    ------
    SolverError
        If HiGHS does not report an optimal solution.
    """
    from scipy.optimize import linprog

    nz, nv = M.shape[1], F.shape[0]
    c = np.concatenate([np.zeros(nz), -np.asarray(f, dtype=np.float64)])
    A_ub = sp.hstack([-M, F.T], format="csc")
    A_eq = sp.hstack([G, sp.csr_array((G.shape[0], nv))], format="csc")
    bounds = [(0, None)] * nz + [(None, None)] * nv
    method = "highs-ipm" if A_ub.nnz + A_eq.nnz >= IPM_NONZEROS else "highs"
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(A_ub.shape[0]), A_eq=A_eq, b_eq=g, bounds=bounds,
                  method=method, options={"primal_feasibility_tolerance": 1e-10,
                                          "dual_feasibility_tolerance": 1e-10})
    if res.status != 0 or res.x is None:
        raise SolverError("sequence-form LP: HiGHS did not solve it", status=res.message)
    y = -np.asarray(res.ineqlin.marginals, dtype=np.float64)
    return LPSolution(z=res.x[:nz], v=res.x[nz:], y=np.maximum(y, 0.0), value=float(-res.fun),
                      method=method)


def payoff_matrix(sf: SequenceForm, row: int, col: int) -> sp.csr_array:
    """``A[s, t] = sum_z pi_c(z) u(z)`` over leaves with ``row``'s sequence ``s``, ``col``'s ``t``."""
    w = sf.leaf_reach * sf.leaf_payoff
    return sp.csr_array((w, (sf.leaf_seq[row], sf.leaf_seq[col])),
                        shape=(sf.n_sequences[row], sf.n_sequences[col]))


def exact_plan(sf: SequenceForm, owner: int, r: NDArray[np.float64], denominator: int | None
               ) -> tuple[dict[int, NDArray[np.float64]], dict[int, tuple[Fraction, ...]], list[Fraction]]:
    """A float plan of ``owner`` rounded to an exact behavioral strategy and its exact plan.

    Returns ``(probs, exact probs, exact realization plan)``; ``denominator=None`` keeps each float's
    own binary value (renormalized exactly).
    """
    probs = behavioral_from_plan(sf, owner, r)
    exact: dict[int, tuple[Fraction, ...]] = {}
    for i, p in probs.items():
        if denominator is None:
            q = [Fraction(float(x)) for x in p]
            tot = sum(q, Fraction(0))
            exact[i] = tuple(x / tot for x in q)
        else:
            exact[i] = tuple(rationalize_distribution(p, max_denominator=denominator))
    return probs, exact, realization_plan_exact(sf, owner, exact)


def _bounds(sf: SequenceForm, x: NDArray[np.float64], y: NDArray[np.float64], *, exact: bool,
            prove: bool) -> tuple[float, float, Fraction | None, Fraction | None, Behavioral,
                                  NDArray[np.float64], tuple[Fraction, ...] | None, int | None]:
    """Lower (team plan ``x``) and upper (adversary plan ``y``) certificates, best over the roundings."""
    best_lo = best_up = None
    best: dict[str, object] = {}
    if exact:
        for den in (DENOMINATORS if prove else DENOMINATORS[1:2]):
            probs, probs_q, plan_q = exact_plan(sf, TEAM, x, den)
            lo, _ = best_response_exact(sf, ADVERSARY, leaf_weights_exact(sf, {TEAM: plan_q}), maximize=False)
            if best_lo is None or lo > best_lo:
                best_lo, best["team"] = lo, (probs, probs_q)
            _, _, y_q = exact_plan(sf, ADVERSARY, y, den)
            up, _ = best_response_exact(sf, TEAM, leaf_weights_exact(sf, {ADVERSARY: y_q}), maximize=True)
            if best_up is None or up < best_up:
                best_up, best["adv"], best["den"] = up, y_q, den
            if best_lo == best_up:
                break
        assert best_lo is not None and best_up is not None
        probs, probs_q = best["team"]  # type: ignore[misc]
        y_q = best["adv"]  # type: ignore[assignment]
        y_f = np.asarray([float(q) for q in y_q], dtype=np.float64)
        team = _behavioral(sf, probs, probs_q)
        return (float_down(best_lo), float_up(best_up), best_lo, best_up, team, y_f, tuple(y_q),
                best["den"])  # type: ignore[return-value]
    probs = behavioral_from_plan(sf, TEAM, x)
    w = leaf_weights(sf, {TEAM: realization_plan(sf, TEAM, probs)})
    lo_f, _ = best_response(sf, ADVERSARY, w, maximize=False)
    adv = behavioral_from_plan(sf, ADVERSARY, y)
    y_f = realization_plan(sf, ADVERSARY, adv)
    wy = leaf_weights(sf, {ADVERSARY: y_f})
    up_f, _ = best_response(sf, TEAM, wy, maximize=True)
    return (lo_f - float_margin(sf, w), up_f + float_margin(sf, wy), None, None,
            _behavioral(sf, probs, None), y_f, None, None)


def _behavioral(sf: SequenceForm, probs: dict[int, NDArray[np.float64]],
                exact: dict[int, tuple[Fraction, ...]] | None) -> Behavioral:
    isets = sf.infosets_of(TEAM)
    return Behavioral(owner=TEAM, infosets=isets, probs=tuple(probs[int(i)] for i in isets),
                      exact=None if exact is None else tuple(exact[int(i)] for i in isets))


def solve_communication(game: TreeGame, *, tol: float = 1e-9, rtol: float = 0.0,
                        exact: bool = False) -> TreeSolveResult:
    """TMECom: the team-as-one's value against the adversary, certified.

    Parameters
    ----------
    game
        A tree with the team observation (:attr:`~teamgames.tree.model.TreeGame.team_keys`).
    tol, rtol
        The certificate must reach ``upper - lower <= tol + rtol * (payoff range)``.
    exact
        Prove the value in exact rationals (the game must have exact data): the LP's plans are
        rounded with several denominators until ``lower == upper`` exactly.

    Returns
    -------
    TreeSolveResult
        ``equilibrium="communication"``; ``team_strategy`` a behavioral strategy of the team as one
        (view :func:`~teamgames.tree.sequence_form.team_as_one_form`), ``adversary_plan`` the
        adversary's realization plan.

    Raises
    ------
    GameValidationError
        Without the team observation, on bad options, or ``exact=True`` on a float game.
    SolverError
        If HiGHS fails.
    NotCertifiedError
        If the certificate does not reach the tolerance (a numerical failure of the LP).

    Examples
    --------
    Matching pennies with the team (one member) as the matcher: the value is 0.

    >>> from teamgames.tree import TreeBuilder
    >>> b = TreeBuilder(n_team=1)
    >>> r = b.decision(player=0, infoset="t", actions=2, team_keys=("t",))
    >>> for a in range(2):
    ...     h = b.decision(player=1, infoset="adv", actions=2, parent=r, action=a)
    ...     for c in range(2):
    ...         _ = b.leaf(payoff=1 if a == c else -1, parent=h, action=c)
    >>> res = solve_communication(b.build(), exact=True)
    >>> res.exact, res.status
    (Fraction(0, 1), 'optimal')
    """
    t0 = time.perf_counter()
    tol, rtol = check_tolerances(tol, rtol)
    check_flag("exact", exact)
    if exact and not game.is_exact:
        raise GameValidationError("exact: exact=True needs a tree with exact rational data ('p/q')")
    sf = team_as_one_form(game)
    E, e = sf.constraints(TEAM)
    F, f = sf.constraints(ADVERSARY)
    lp = zero_sum_lp(payoff_matrix(sf, TEAM, ADVERSARY).T.tocsr(), E, e, F, f)
    lo, up, lo_q, up_q, team, y_f, y_q, den = _bounds(sf, lp.z, lp.y, exact=game.is_exact, prove=exact)
    eps = tol + rtol * game.payoff_range
    if lo > up + max(1e-9, 1e-9 * abs(up)):
        raise NotCertifiedError(f"communication: lower {lo!r} above upper {up!r} (a bug in the certificate)")
    proven = lo_q if lo_q is not None and lo_q == up_q else None
    if up - lo > eps and proven is None:
        raise NotCertifiedError(f"communication: certified gap {up - lo:.3g} above tol {eps:.3g} "
                                f"(interval [{lo!r}, {up!r}]; the LP solution is not accurate enough)")
    value = float(proven) if proven is not None else min(max(lp.value, lo), up)
    return TreeSolveResult(
        equilibrium="communication", value=value, lower=lo, upper=up, team_strategy=team,
        adversary_plan=y_f, status=Status.OPTIMAL, iterations=1, seconds=time.perf_counter() - t0,
        method="sequence-form LP", backend="highs",
        parameters=SolveParameters(tol=tol, rtol=rtol, exact=exact), exact=proven, lower_exact=lo_q,
        upper_exact=up_q, adversary_plan_exact=y_q,
        info={"lp_value": lp.value, "lp_method": lp.method, "team_sequences": sf.n_sequences[TEAM],
              "adversary_sequences": sf.n_sequences[ADVERSARY], "denominator": den})
