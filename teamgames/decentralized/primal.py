"""The primal side of the stage solver: exact best responses, local search, SLSQP polish, and the
exact evaluation of the incumbent that every lower bound is.

With the other members fixed, member ``i``'s problem is the matrix game
``max_{x_i} min_b x_i^T R_i`` with ``R_i(a_i, b) = sum_{a_{-i}} prod_{k != i} x_k(a_k) Q(a, b)``, an LP,
so alternating best responses never decrease the value.  They stop where no *single* member gains,
which for a max-min is rarely a local maximum, so the incumbent is polished by sequential quadratic
programming on ``max v  s.t.  v <= g_b(x)`` (SLSQP, Kraft 1988).  The returned strategies are
rounded to rationals and their value is evaluated in exact arithmetic (:func:`exact_strategies`):
``lower`` is that number, rounded down.

References
----------
.. [Kra88] D. Kraft, "A software package for sequential quadratic programming", DFVLR-FB 88-28
   (1988).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..exact import rationalize_distribution
from .payoff import exact_value, payoff_vector

__all__ = ["Primal", "ExactStrategies", "exact_strategies", "binary_distribution", "improve_stage", "adversary_mix"]

#: Exact strategies, one tuple of Fractions (summing to one) per member.
ExactStrategies = tuple[tuple[Fraction, ...], ...]


class Primal:
    """Exact best responses and alternating local search for the team's product strategies.

    Attributes
    ----------
    best, best_value
        The best profile evaluated so far and its (float) value ``min_b g_b``.
    evaluations
        Profiles evaluated.
    """

    def __init__(self, Qt: NDArray[np.float64]) -> None:
        self.Qt = Qt
        self.T = Qt.ndim - 1
        self.dims = Qt.shape[:-1]
        self.B = Qt.shape[-1]
        self.best_value = -math.inf
        self.best: list[NDArray[np.float64]] | None = None
        self.evaluations = 0

    def value(self, xs: Sequence[NDArray[np.float64]]) -> float:
        """``min_b g_b(xs)``, recorded as the incumbent when it is the best so far."""
        self.evaluations += 1
        v = float(payoff_vector(self.Qt, xs).min())
        if v > self.best_value:
            self.best_value = v
            self.best = [np.array(x) for x in xs]
        return v

    def reduced(self, xs: Sequence[NDArray[np.float64]], i: int) -> NDArray[np.float64]:
        """``R_i(a_i, b) = sum_{a_{-i}} prod_{k != i} x_k(a_k) Q(a, b)``, shape ``(m_i, B)``."""
        out = self.Qt
        for k in reversed(range(self.T)):
            if k != i:  # members above k are gone, so member k's axis is still axis k
                out = np.tensordot(out, xs[k], axes=([k], [0]))
        return out

    def best_response(self, xs: Sequence[NDArray[np.float64]], i: int) -> NDArray[np.float64]:
        """Member ``i``'s exact best response: the matrix game ``max_x min_b x^T R_i`` (an LP).

        Solved by :func:`teamgames.matrix_game.solve_matrix_game` (certified by its duality gap), in
        closed form for two actions; a pure action is kept when it is at least as good.
        """
        from ..matrix_game import solve_matrix_game

        R = self.reduced(xs, i)
        m = R.shape[0]
        cols = R.min(axis=1)
        k = int(np.argmax(cols))
        pure = np.zeros(m)
        pure[k] = 1.0
        if m == 1:
            return pure
        if m == 2:
            # max_p min_b p R[0, b] + (1 - p) R[1, b]: the maximum of a lower envelope of lines
            # is at p = 0, p = 1 or where two lines cross, so those candidates are checked exactly
            d = R[0] - R[1]
            num = R[1][None, :] - R[1][:, None]
            den = d[:, None] - d[None, :]
            with np.errstate(divide="ignore", invalid="ignore"):
                cross = num / den
            cand = np.concatenate([[0.0, 1.0], cross[np.isfinite(cross) & (cross > 0) & (cross < 1)]])
            vals = (cand[:, None] * R[0][None, :] + (1 - cand[:, None]) * R[1][None, :]).min(axis=1)
            p = float(cand[int(np.argmax(vals))])
            x2 = np.array([p, 1.0 - p])
            return x2 if float((x2 @ R).min()) >= float(cols[k]) else pure
        x = np.clip(solve_matrix_game(R).team, 0.0, None)
        s = x.sum()
        if not s > 0:
            return pure
        x = x / s
        return x if float((x @ R).min()) >= float(cols[k]) else pure

    def polish(self, xs: Sequence[NDArray[np.float64]], *, max_iter: int = 60) -> float:
        """Local ascent of ``min_b g_b(x)`` from ``xs`` by sequential quadratic programming.

        Alternating best responses stop at profiles where no *single* member gains, which for a
        max-min objective is usually not a local maximum (the optimum moves the members together
        along the set where several adversary actions tie).  SLSQP (Kraft 1988, through SciPy) on
        ``max v  s.t.  v <= g_b(x)  for all b,  x_i in Delta(m_i)`` converges to such a point; the
        result only matters through its evaluated value (the incumbent is kept if it is better).
        At a KKT point of that program (:meth:`is_kkt_point`) SLSQP's first step is zero, so the
        profile is evaluated as it is (and SciPy's optimizer is not even imported).
        """
        if self.is_kkt_point(xs):
            return self.value(xs)
        from scipy.optimize import minimize  # imported on first use: ~0.4 s, not always needed

        offs = np.concatenate([[0], np.cumsum(self.dims)]).astype(int)
        n = int(offs[-1])

        def unpack(z: NDArray[np.float64]) -> list[NDArray[np.float64]]:
            return [z[offs[i]:offs[i + 1]] for i in range(self.T)]

        def cons(z: NDArray[np.float64]) -> NDArray[np.float64]:
            return payoff_vector(self.Qt, unpack(z)) - z[n]

        def cons_jac(z: NDArray[np.float64]) -> NDArray[np.float64]:
            xs_ = unpack(z)
            jac = np.empty((self.B, n + 1))
            for i in range(self.T):
                jac[:, offs[i]:offs[i + 1]] = self.reduced(xs_, i).T
            jac[:, n] = -1.0
            return jac

        eq = np.zeros((self.T, n + 1))
        for i in range(self.T):
            eq[i, offs[i]:offs[i + 1]] = 1.0
        x0 = [np.asarray(x, dtype=np.float64) for x in xs]
        z0 = np.concatenate([*x0, [float(payoff_vector(self.Qt, x0).min())]])
        try:
            res = minimize(lambda z: -z[n], z0, jac=lambda z: -np.eye(n + 1)[n], method="SLSQP",
                           bounds=[(0.0, 1.0)] * n + [(None, None)],
                           constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac},
                                        {"type": "eq", "fun": lambda z: eq @ z - 1.0,
                                         "jac": lambda z: eq}],
                           options={"maxiter": max_iter, "ftol": 1e-15})
            z = np.asarray(res.x, dtype=np.float64)
        except (ValueError, ArithmeticError):  # pragma: no cover - a failed ascent changes nothing
            return self.best_value
        cand = []
        for x in unpack(z):
            x = np.clip(x, 0.0, None)
            tot = x.sum()
            cand.append(x / tot if tot > 0 else np.full(x.size, 1.0 / x.size))
        return self.value(cand)

    def is_kkt_point(self, xs: Sequence[NDArray[np.float64]], *, tol: float = 1e-12) -> bool:
        """Whether ``xs`` satisfies, to ``tol``, the first-order (KKT) conditions of
        ``max v  s.t.  v <= g_b(x), x_i in Delta(m_i)``.

        The multipliers of the adversary's rows are taken from the dual of the last member's
        best-response game (:func:`adversary_mix`); the conditions: they sit on the actions with
        ``g_b = min_b g_b`` only, and against them every member's payoff ``sum_b lambda_b R_i(., b)``
        is largest on the actions it plays.  A sufficient test (another multiplier may certify a
        point this one does not), used only to skip a local ascent that could not move.
        """
        x = [np.asarray(v, dtype=np.float64) for v in xs]
        g = payoff_vector(self.Qt, x)
        lam = adversary_mix(self.Qt, x)
        if (lam[g > float(g.min()) + tol] > tol).any():
            return False
        for i in range(self.T):
            r = self.reduced(x, i) @ lam
            if float(r.max()) - float(r[x[i] > tol].min()) > tol:
                return False
        return True

    def local_search(self, xs: Sequence[NDArray[np.float64]], *, rounds: int = 30,
                     members: Sequence[int] | None = None) -> float:
        """Alternating exact best responses from ``xs`` until a round gains nothing."""
        cur = [np.array(x, dtype=np.float64) for x in xs]
        val = self.value(cur)
        order = list(range(self.T)) if members is None else list(members)
        for _ in range(rounds):
            old = val
            for i in order:
                cur[i] = self.best_response(cur, i)
            val = self.value(cur)
            if val <= old + 1e-13 * max(1.0, abs(old)):
                break
        return val


def exact_strategies(Qt: NDArray[np.float64], xs: Sequence[NDArray[np.float64]],
                     max_denominator: int, tol: float) -> tuple[ExactStrategies, Fraction]:
    """Exact strategies near ``xs`` and their exact value.

    Two roundings are evaluated: to small denominators (``max_denominator``; recovers e.g. ``1/3``
    exactly) and to the floats' own binary values (with the sum fixed to one).  The first is kept
    unless the second is better by more than a hundredth of the (absolute) tolerance ``tol``.
    """
    small = tuple(tuple(rationalize_distribution(x, max_denominator=max_denominator)) for x in xs)
    v_small = exact_value(Qt, small)
    fine = [binary_distribution(x) for x in xs]
    fine_t = tuple(fine)
    v_fine = exact_value(Qt, fine_t)
    if v_fine - v_small > Fraction(0.01 * tol):
        return fine_t, v_fine
    return small, v_small


def binary_distribution(x: NDArray[np.float64]) -> tuple[Fraction, ...]:
    """The float distribution ``x`` as exact binary fractions, its largest entry fixed so they sum to one.

    Computed on integers: every positive float is ``n / d`` with ``d`` a power of two, so over the
    largest ``d`` the entries are integers and the sum is exact.  (If fixing the largest entry would
    make it negative, the entries divided by their sum are returned instead.)
    """
    ratios = [float(v).as_integer_ratio() if v > 0 else (0, 1) for v in np.asarray(x, dtype=np.float64)]
    den = max(d for _, d in ratios)
    nums = [n * (den // d) for n, d in ratios]
    k = max(range(len(nums)), key=lambda t: nums[t])
    total = sum(nums)
    fixed = nums[k] + den - total
    if fixed < 0:
        return tuple(Fraction(n, total) for n in nums)
    nums[k] = fixed
    return tuple(Fraction(n, den) for n in nums)


def improve_stage(Qt: NDArray[np.float64], incumbent: Sequence[NDArray[np.float64]], tol: float, *,
                  exact: bool = True) -> ExactStrategies:
    """Exact strategies at least as good as ``incumbent`` on ``Qt`` (alternating best responses).

    The policy-improvement step of an uncertified sweep: starting at the current policy's
    strategies, the value never decreases, which is all policy iteration needs.  ``exact`` rounds
    to small denominators unless that costs a visible part of ``tol`` (exact evaluation of
    policies with binary-fraction probabilities is slow on rational games); without it the floats'
    own binary values are kept, with no exact evaluation (float games).
    """
    primal = Primal(Qt)
    primal.local_search([np.asarray(x, dtype=np.float64) for x in incumbent], rounds=10)
    best = primal.best if primal.best is not None else list(incumbent)
    if exact:
        xs, _ = exact_strategies(Qt, best, 10**6, tol)
        return xs
    return tuple(binary_distribution(x) for x in best)


def adversary_mix(Qt: NDArray[np.float64], xs: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
    """An adversary mixed action that holds the last member to its best response against ``xs``.

    The dual of member ``T``'s best-response matrix game ``max_x min_b x^T R_T`` (the others fixed at
    ``xs``): at a stage equilibrium it makes that member indifferent, as the adversary's stage
    strategy does.  Used only to form Newton points of the outer iteration (never in a bound).
    """
    from ..matrix_game import solve_matrix_game

    R = Primal(Qt).reduced(xs, Qt.ndim - 2)
    y = solve_matrix_game(R).adversary
    assert y is not None  # a matrix game always carries the adversary's strategy
    return y
