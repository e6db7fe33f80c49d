"""Exact rational linear algebra: policy evaluation, MDP re-checks and rounding to rationals.

Every exact computation in teamgames goes through this module, so that the correlated and the
decentralized solvers and the proofs share one trusted implementation:

* :func:`solve_discounted_system` solves ``(I - gamma P) V = r`` in :class:`fractions.Fraction`
  arithmetic (sparse Gaussian elimination; no pivoting is needed because the matrix is strictly
  diagonally dominant by rows when ``gamma < 1`` and ``P`` is sub-stochastic, a property Gaussian
  elimination preserves);
* :func:`solve_mdp_exact` runs exact policy iteration (Howard 1960) from a starting policy, usually the
  float solution, and stops with a policy whose exact value satisfies the Bellman optimality equation
  exactly: the returned value *is* the MDP's optimal value, proven by that equation;
* :func:`rationalize` and :func:`rationalize_distribution` round floats to nearby rationals with small
  denominators (:meth:`fractions.Fraction.limit_denominator`), keeping distributions exact.

Sparse rows are ``dict[int, Fraction]`` mapping a column to a nonzero entry.

>>> from fractions import Fraction as F
>>> solve_discounted_system([{0: F(1)}], [F(1)], F(1, 2))   # V = 1 + V/2
[Fraction(2, 1)]
"""

from __future__ import annotations

from fractions import Fraction
from typing import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

from .errors import SolverError

__all__ = [
    "SparseRow",
    "solve_discounted_system",
    "evaluate_markov_chain_exact",
    "solve_mdp_exact",
    "ExactMDPSolution",
    "rationalize",
    "rationalize_distribution",
    "rationalize_policy_array",
    "mix_rows",
]

SparseRow = dict[int, Fraction]

_ZERO = Fraction(0)
_ONE = Fraction(1)


def solve_discounted_system(rows: Sequence[SparseRow], rhs: Sequence[Fraction],
                            gamma: Fraction) -> list[Fraction]:
    """Solve ``V = rhs + gamma * P V`` exactly, for a sub-stochastic sparse ``P``.

    Parameters
    ----------
    rows
        ``rows[s]`` maps ``s'`` to ``P(s' | s)`` (Fractions, row sums at most one).
    rhs
        The reward vector, Fractions.
    gamma
        The discount, a Fraction in ``[0, 1)``.

    Returns
    -------
    list of Fraction
        The unique solution.

    Notes
    -----
    The system matrix ``M = I - gamma P`` has ``M[s, s] >= 1 - gamma`` above the sum of the other
    absolute entries of its row; that strict row diagonal dominance survives every elimination step,
    so eliminating in natural order never meets a zero pivot.  Rows are kept sparse (dicts), which
    makes chain-like games linear-time.
    """
    n = len(rows)
    if len(rhs) != n:
        raise ValueError("rows and rhs differ in length")
    g = Fraction(gamma)
    # M rows as dicts, with the right-hand side kept separately
    mat: list[dict[int, Fraction]] = []
    for s, row in enumerate(rows):
        m: dict[int, Fraction] = {}
        for c, p in row.items():
            if p:
                m[c] = m.get(c, _ZERO) - g * p
        m[s] = m.get(s, _ZERO) + _ONE
        mat.append({c: v for c, v in m.items() if v})
    b = [Fraction(x) for x in rhs]
    # column -> set of rows (below the pivot) with a nonzero in that column
    col_rows: dict[int, set[int]] = {}
    for r, m in enumerate(mat):
        for c in m:
            col_rows.setdefault(c, set()).add(r)
    for k in range(n):
        piv_row = mat[k]
        piv = piv_row.get(k, _ZERO)
        if piv == 0:  # impossible for a valid discounted system
            raise SolverError("exact elimination met a zero pivot: the system is not discounted")
        targets = [r for r in col_rows.get(k, ()) if r > k]
        for r in targets:
            row = mat[r]
            f = row[k] / piv
            for c, v in piv_row.items():
                nv = row.get(c, _ZERO) - f * v
                if nv:
                    if c not in row:
                        col_rows.setdefault(c, set()).add(r)
                    row[c] = nv
                elif c in row:
                    del row[c]
                    col_rows[c].discard(r)
            b[r] -= f * b[k]
            row.pop(k, None)
            col_rows[k].discard(r)
    # back substitution
    x = [_ZERO] * n
    for k in range(n - 1, -1, -1):
        row = mat[k]
        acc = b[k]
        for c, v in row.items():
            if c != k:
                acc -= v * x[c]
        x[k] = acc / row[k]
    return x


def mix_rows(weights: Iterable[tuple[Fraction, SparseRow]]) -> SparseRow:
    """``sum_i w_i * row_i`` for sparse rows (zero weights skipped)."""
    out: dict[int, Fraction] = {}
    for w, row in weights:
        if not w:
            continue
        for c, p in row.items():
            out[c] = out.get(c, _ZERO) + w * p
    return {c: v for c, v in out.items() if v}


def evaluate_markov_chain_exact(reward: Sequence[Fraction], rows: Sequence[SparseRow],
                                gamma: Fraction) -> list[Fraction]:
    """The exact discounted value of a Markov reward process (alias of the system solve)."""
    return solve_discounted_system(rows, reward, gamma)


class ExactMDPSolution:
    """The exact optimal value of a finite discounted MDP and an optimal deterministic policy.

    Attributes
    ----------
    values
        Exact optimal values per state.
    policy
        The optimal action per state.
    iterations
        Exact policy-iteration steps taken (1 when the starting policy was already optimal).
    """

    __slots__ = ("values", "policy", "iterations")

    def __init__(self, values: list[Fraction], policy: list[int], iterations: int) -> None:
        self.values = values
        self.policy = policy
        self.iterations = iterations

    def __repr__(self) -> str:
        return f"ExactMDPSolution(values={self.values!r}, policy={self.policy!r})"


def solve_mdp_exact(reward: Sequence[Sequence[Fraction]], rows: Sequence[Sequence[SparseRow]],
                    gamma: Fraction, *, sense: str = "min", start: Sequence[int] | None = None,
                    max_iter: int = 10_000) -> ExactMDPSolution:
    """Exact policy iteration for a discounted MDP, proven optimal by the Bellman equation.

    Parameters
    ----------
    reward
        ``reward[s][a]``, Fractions.
    rows
        ``rows[s][a]``: the sparse sub-stochastic transition row ``P(. | s, a)``.
    gamma
        Exact discount in ``[0, 1)``.
    sense
        ``"min"`` (the adversary minimizes the team's reward) or ``"max"``.
    start
        A starting deterministic policy, e.g. the float solution's; default: greedy for ``V = 0``.
    max_iter
        Safety cap on the (always finite) number of improvement steps.

    Returns
    -------
    ExactMDPSolution
        On return, for every state ``s`` and action ``a``,
        ``reward[s][a] + gamma * P(.|s,a) . V  >= V[s]`` (``<=`` for ``"max"``), with equality at the
        returned policy's action: ``V`` is the optimal value, exactly.
    """
    if sense not in ("min", "max"):
        raise ValueError("sense must be 'min' or 'max'")
    sign = 1 if sense == "min" else -1
    g = Fraction(gamma)
    n = len(reward)
    if start is None:
        pol = []
        for s in range(n):
            keys = [sign * q for q in reward[s]]
            pol.append(keys.index(min(keys)))
    else:
        pol = [int(a) for a in start]
    for it in range(1, max_iter + 1):
        values = solve_discounted_system([rows[s][pol[s]] for s in range(n)],
                                         [reward[s][pol[s]] for s in range(n)], g)
        changed = False
        for s in range(n):
            best_a, best_q = pol[s], values[s]
            for a in range(len(reward[s])):
                if a == pol[s]:
                    continue
                q = reward[s][a] + g * sum((p * values[c] for c, p in rows[s][a].items()), _ZERO)
                if sign * q < sign * best_q:
                    best_a, best_q = a, q
            if best_a != pol[s]:
                pol[s] = best_a
                changed = True
        if not changed:
            return ExactMDPSolution(values, pol, it)
    raise SolverError(f"exact policy iteration did not terminate in {max_iter} steps")


# ---------------------------------------------------------------------------- rounding to rationals
def rationalize(x: float, *, max_denominator: int = 10**6) -> Fraction:
    """The closest Fraction to ``x`` with denominator at most ``max_denominator``.

    >>> rationalize(0.333333333333)
    Fraction(1, 3)
    """
    return Fraction(float(x)).limit_denominator(max_denominator)


def rationalize_distribution(p: Sequence[float] | NDArray[np.float64], *,
                             max_denominator: int = 10**6) -> list[Fraction]:
    """Round a float distribution to an exact one: nonnegative Fractions summing to exactly one.

    Each entry is rounded with :func:`rationalize` (negatives and tiny entries below
    ``1 / max_denominator`` become 0); the rounding error is then given to the largest entry.  If
    that would make it negative (never for a genuine distribution), the entries are renormalized.

    >>> rationalize_distribution([0.5, 0.25, 0.2500000001])
    [Fraction(1, 2), Fraction(1, 4), Fraction(1, 4)]
    """
    arr = np.asarray(p, dtype=np.float64).reshape(-1)
    if arr.size == 0:
        raise ValueError("empty distribution")
    q = [_ZERO if (not np.isfinite(v) or v <= 0.5 / max_denominator) else rationalize(
        float(v), max_denominator=max_denominator) for v in arr]
    total = sum(q, _ZERO)
    if total == 0:
        return [Fraction(1, len(q))] * len(q)
    k = max(range(len(q)), key=lambda i: q[i])
    fixed = q[k] + (_ONE - total)
    if fixed >= 0:
        q[k] = fixed
        return q
    return [v / total for v in q]


def rationalize_policy_array(probs: NDArray[np.float64], *,
                             max_denominator: int = 10**6) -> NDArray[np.object_]:
    """Round every row of a ``(S, K)`` array of distributions with :func:`rationalize_distribution`."""
    a = np.asarray(probs, dtype=np.float64)
    out = np.empty(a.shape, dtype=object)
    for s in range(a.shape[0]):
        out[s, :] = rationalize_distribution(a[s], max_denominator=max_denominator)
    return out
