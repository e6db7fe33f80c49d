"""Upper (and lower) value bounds from a super-solution, sound whatever the discount.

Let ``T`` be a monotone Bellman operator of the game (the correlated Shapley operator, or the
decentralized one), and ``U >= T V`` a certified bound of its stages at a point ``V``.  The
contraction bound ``V* <= U + gamma delta / (1 - gamma)``, ``delta = max_s (U - V)^+``, grows like
``1 / (1 - gamma)`` and is useless near ``gamma = 1`` even on games that end fast.  A
*super-solution* ``W`` (``T W <= W``) gives ``V* <= W`` by monotonicity alone (``T^k W`` decreases
to ``V*``) [Put94]_.  Take

    ``h = 1 + gamma max_{a, b} sum_s' P(s' | s, a, b) h(s')``,

the longest discounted expected duration of play from ``s`` (every row's ending mass counts), and
``W = V + delta h``.  Each stage's payoff at ``W`` exceeds that at ``V`` by at most
``delta gamma max_{a,b} (P h)(s) = delta (h(s) - 1)``, so ``T W <= U + delta (h - 1) <= V + delta h
= W``: ``W`` is a super-solution, and one more application of ``T`` gives

    ``V* <= U + delta (h - 1)``.

Any ``h`` with ``1 + gamma max (P h) <= h`` will do (the inequality is all the derivation uses).
With no row ending the game ``h = 1 / (1 - gamma)`` and the bound is the contraction bound
(:func:`duration_bound` then returns that horizon at once, without a solve); on a
game that surely ends (its positive-probability graph acyclic) ``h`` is at most its longest path
for every ``gamma <= 1``, and the bound stays finite at ``gamma = 1 - 1e-9``.  The mirror
argument (``W = V - delta' h``, ``delta' = max_s (V - L)^+`` for stage lower bounds ``L <= T V``)
gives ``V* >= L - delta' (h - 1)``.

:func:`duration_bound` finds such an ``h`` (backward induction on an acyclic graph, else policy
iteration on the duration MDP) and *verifies* the inequality in floats with a margin for the
rounding of ``P h``; it returns the elementwise smaller of that ``h`` and ``1 / (1 - gamma)``
(which satisfies it too, up to its own rounding, covered by the same margin).

References
----------
.. [Put94] M. L. Puterman, *Markov Decision Processes*, Wiley 1994, Theorem 6.2.2 (a vector ``W``
   with ``L W <= W`` bounds the optimal value from above).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .game import TeamGame
from .rounding import UNIT_ROUNDOFF

__all__ = ["duration_bound", "super_solution_upper", "sub_solution_lower", "horizon"]

#: Relative inflation of a computed duration before it is verified (room for its rounding).
_INFLATE = 1e-9


def _row_max(game: TeamGame, h: NDArray[np.float64]) -> NDArray[np.float64]:
    """``max_{a,b} (P h)(s)`` per state."""
    S = game.n_states
    ph = game.transition_matrix @ h
    return ph.reshape(S, -1).max(axis=1) if S else ph


def _verified(game: TeamGame, h: NDArray[np.float64]) -> bool:
    """Whether ``1 + gamma max (P h) <= h`` holds, with a margin for the float rounding of ``P h``
    (a row of ``k`` entries: ``k + 2`` units in the last place of the sum of the terms)."""
    if not np.all(np.isfinite(h)):
        return False
    gamma = float(game.discount)
    P = game.transition_matrix
    k = int(np.max(np.diff(P.indptr))) if P.shape[0] else 0
    lhs = 1.0 + gamma * _row_max(game, h)
    return bool(np.all(lhs * (1.0 + (k + 4) * 2 * UNIT_ROUNDOFF) <= h))


def _never_ends(game: TeamGame) -> bool:
    """Whether every state has an action profile whose row keeps all its mass (sums to one up to
    the rounding of ``k`` terms): then the policy playing those rows never ends, its discounted
    duration is ``1 / (1 - gamma)`` everywhere, and no ``h`` below that horizon exists."""
    S = game.n_states
    P = game.transition_matrix
    k = int(np.max(np.diff(P.indptr))) if P.shape[0] else 0
    kept = np.asarray(P.sum(axis=1)).reshape(S, -1).max(axis=1)
    return bool(np.all(kept >= 1.0 - (k + 2) * UNIT_ROUNDOFF))


def _longest_duration(game: TeamGame) -> NDArray[np.float64] | None:
    """``h = 1 + gamma max_rows P h`` by policy iteration on the duration MDP (every agent
    maximizing the discounted number of steps); None if a solve fails (a probability-one cycle at
    ``gamma = 1``) or it does not settle."""
    import scipy.sparse.linalg as spla  # on first use: with scipy.linalg, about 30 ms of import

    S = game.n_states
    gamma = float(game.discount)
    P = sp.csr_array(game.transition_matrix)
    rows_per = P.shape[0] // S
    at = np.arange(S)
    choice = np.argmax(np.asarray(P.sum(axis=1)).reshape(S, rows_per), axis=1)
    for _ in range(100):
        A = sp.identity(S, format="csc") - gamma * sp.csc_array(P[at * rows_per + choice])
        try:
            h = np.asarray(spla.spsolve(A, np.ones(S)), dtype=np.float64).reshape(S)
        except (RuntimeError, ValueError):
            return None
        if not np.all(np.isfinite(h)) or np.any(h < 1.0 - 1e-6):
            return None
        ph = (P @ h).reshape(S, rows_per)
        cur = ph[at, choice]
        better = ph.max(axis=1) > cur + 1e-12 * np.maximum(1.0, cur)
        if not better.any():
            return h
        choice = np.where(better, np.argmax(ph, axis=1), choice)
    return None


def duration_bound(game: TeamGame) -> NDArray[np.float64]:
    """A verified ``h >= 1`` with ``1 + gamma max_{a,b} (P h)(s) <= h(s)`` (module docstring).

    Returns the duration found, inflated by ``1e-9`` and verified, elementwise at most the
    contraction horizon ``1 / (1 - gamma)`` (inflated likewise); when nothing is verified, that
    horizon itself (``inf`` at ``gamma = 1``, where the bounds using it are not finite).
    """
    S = game.n_states
    gamma = float(game.discount)
    plain = np.full(S, np.inf if gamma >= 1.0 else (1.0 / (1.0 - gamma)) * (1 + _INFLATE))
    if S == 0 or (gamma < 1.0 and _never_ends(game)):
        return plain  # some profile keeps every state's mass: the horizon is the longest duration
    h = _longest_duration(game)
    if h is None:
        return plain
    h = h * (1 + _INFLATE) + _INFLATE
    if not _verified(game, h):
        return plain
    return np.minimum(h, plain)


def horizon(h: NDArray[np.float64]) -> float:
    """The largest duration (the factor that stage errors are multiplied by), at least 1."""
    return max(1.0, float(np.max(h))) if h.size else 1.0


def super_solution_upper(stage_hi: NDArray[np.float64], V: NDArray[np.float64],
                         h: NDArray[np.float64]) -> NDArray[np.float64]:
    """``V* <= U + delta (h - 1)``, ``delta = max_s (U - V)^+``, for stage bounds ``U >= T V``
    (rounded up: a few units in the last place of each term)."""
    delta = max(0.0, float(np.max(stage_hi - V))) if V.size else 0.0
    tail = delta * (h - 1.0) if delta > 0 else np.zeros_like(h)
    return stage_hi + tail + 8 * UNIT_ROUNDOFF * (np.abs(stage_hi) + tail + delta)


def sub_solution_lower(stage_lo: NDArray[np.float64], V: NDArray[np.float64],
                       h: NDArray[np.float64]) -> NDArray[np.float64]:
    """``V* >= L - delta (h - 1)``, ``delta = max_s (V - L)^+``, for stage bounds ``L <= T V``."""
    delta = max(0.0, float(np.max(V - stage_lo))) if V.size else 0.0
    tail = delta * (h - 1.0) if delta > 0 else np.zeros_like(h)
    return stage_lo - tail - 8 * UNIT_ROUNDOFF * (np.abs(stage_lo) + tail + delta)
