"""The regions of the two-member search: simplices of the first member's strategy, held exactly.

A region is ``conv(e_1, .., e_r)`` with rational vertices (the root is the whole simplex) and a box
``l <= y <= u`` on the other member's strategy.  Splitting and shrinking happen in exact rational
arithmetic, so the children always cover exactly what they replace:

* :func:`bisect` halves a simplex across its longest edge;
* :func:`split_at` subdivides it at an interior point, the omega-subdivision of Horst & Tuy (1996);
* :func:`shrink` replaces it by the sub-simplex where the barycentric weights have given lower
  bounds.

References
----------
.. [HT96] R. Horst and H. Tuy, *Global Optimization: Deterministic Approaches*, 3rd ed.,
   Springer (1996), chapter on simplicial branch and bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

__all__ = ["Region", "root_region", "bisect", "split_at", "shrink"]

# the incumbent splits a region when all its nonzero barycentric weights are at least this
_STELLAR_MIN = 0.02
# barycentric weights below this count as zero (the point is moved onto that face)
_STELLAR_ZERO = 1e-9
# barycentric weights are rounded down to multiples of this, so the vertices stay short rationals
_GRID = 2**40


@dataclass(frozen=True, eq=False)
class Region:
    """A simplex of ``x`` with its ``y``-box.

    ``E`` holds the vertices exactly (Fractions, one vertex per row; the region *is* their convex
    hull); :attr:`V` gives their nearest floats (within ``eps / 2`` per entry, which the bounds'
    rounding margins cover).
    """

    E: NDArray[np.object_]
    ylo: NDArray[np.float64]
    yup: NDArray[np.float64]

    @cached_property
    def V(self) -> NDArray[np.float64]:
        """The vertices as floats, one per row (converted once: read-only)."""
        V = np.asarray(self.E, dtype=np.float64)
        V.flags.writeable = False
        return V


def root_region(m1: int, m2: int) -> Region:
    """The whole simplex ``Delta(m1)`` with the unit box on ``y``.

    Examples
    --------
    >>> root_region(2, 3).E.tolist()
    [[Fraction(1, 1), Fraction(0, 1)], [Fraction(0, 1), Fraction(1, 1)]]
    """
    eye = np.array([[Fraction(int(i == j)) for j in range(m1)] for i in range(m1)], dtype=object)
    return Region(eye, np.zeros(m2), np.ones(m2))


def bisect(E: NDArray[np.object_]) -> tuple[NDArray[np.object_], NDArray[np.object_]] | None:
    """The two halves of ``conv(E)`` across its longest edge (exact midpoint), or None (a point).

    Examples
    --------
    >>> halves = bisect(root_region(2, 2).E)
    >>> [h.tolist() for h in halves]  # doctest: +NORMALIZE_WHITESPACE
    [[[Fraction(1, 2), Fraction(1, 2)], [Fraction(0, 1), Fraction(1, 1)]],
     [[Fraction(1, 1), Fraction(0, 1)], [Fraction(1, 2), Fraction(1, 2)]]]
    """
    V = np.asarray(E, dtype=np.float64)
    r = V.shape[0]
    length, i, j = max(((float(np.abs(V[i] - V[j]).sum()), i, j)
                        for i in range(r) for j in range(i + 1, r)), default=(0.0, 0, 0))
    if not length > 0:
        return None
    mid = (E[i] + E[j]) / 2
    A, B = E.copy(), E.copy()
    A[i] = mid
    B[j] = mid
    return A, B


def _combination(E: NDArray[np.object_], q: list[Fraction]) -> NDArray[np.object_]:
    """``sum_j q_j E[j]`` in exact arithmetic."""
    return sum((q[j] * E[j] for j in range(len(q))), np.zeros(E.shape[1], dtype=object) + Fraction(0))


def split_at(E: NDArray[np.object_], x: NDArray[np.float64]) -> list[NDArray[np.object_]] | None:
    """The stellar subdivision of ``conv(E)`` at (a rational point next to) ``x``, or None.

    When every barycentric weight of ``x`` is either at least ``_STELLAR_MIN`` or below
    ``_STELLAR_ZERO`` (``x`` well inside the simplex or inside one of its faces), the children
    ``conv(E with e_i replaced by p)`` for the ``i`` with ``p_i > 0`` (Horst & Tuy's
    omega-subdivision) cover it exactly, ``p`` being ``x``'s barycentric weights rounded to
    multiples of ``2^-40``, the tiny ones to zero (then ``p in conv(E)`` exactly).  The incumbent
    becomes a vertex of every child, where the relaxation is tight; far from it, bisection keeps
    the simplices from flattening.

    Examples
    --------
    >>> kids = split_at(root_region(2, 2).E, np.array([0.25, 0.75]))
    >>> [k.tolist() for k in kids]  # doctest: +NORMALIZE_WHITESPACE
    [[[Fraction(1, 4), Fraction(3, 4)], [Fraction(0, 1), Fraction(1, 1)]],
     [[Fraction(1, 1), Fraction(0, 1)], [Fraction(1, 4), Fraction(3, 4)]]]
    """
    V = np.asarray(E, dtype=np.float64)
    try:
        mu = np.linalg.solve(V.T, x)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(mu)):
        return None
    zero = mu < _STELLAR_ZERO   # the incumbent on a face: the split keeps to that face
    if zero.all() or mu[~zero].min() < _STELLAR_MIN or int((~zero).sum()) < 2:
        return None
    k = int(np.argmax(mu))
    q = [Fraction(0) if zero[j] else Fraction(math.floor(float(mu[j]) * _GRID), _GRID)
         for j in range(mu.size)]
    q[k] = Fraction(0)
    q[k] = 1 - sum(q, Fraction(0))
    p = _combination(E, q)
    out = []
    for i in range(E.shape[0]):
        if q[i] > 0:   # p's weight on e_i: the child replacing e_i by p is full-dimensional
            C = E.copy()
            C[i] = p
            out.append(C)
    return out


def shrink(E: NDArray[np.object_], low: NDArray[np.float64]) -> NDArray[np.object_]:
    """The sub-simplex ``{sum_j mu_j e_j : mu in Delta, mu >= low}`` of ``conv(E)``, exactly.

    Its vertices are ``sum_j low_j e_j + (1 - sum low) e_i``.  ``low`` is first rounded down to
    multiples of ``2^-40`` (smaller lower bounds keep it sound) so the vertices stay short rationals.

    Examples
    --------
    >>> shrink(root_region(2, 2).E, np.array([0.5, 0.25])).tolist()
    [[Fraction(3, 4), Fraction(1, 4)], [Fraction(1, 2), Fraction(1, 2)]]
    """
    k = [math.floor(float(v) * _GRID) if v > 0 else 0 for v in low]
    if sum(k) < _GRID:
        # in integers over a common denominator D of the vertices: with q_j = k_j / 2^40 the
        # vertex i is (sum_j k_j N_j + (2^40 - sum k) N_i) / (2^40 D), N = D E
        F = [[Fraction(f) for f in row] for row in E]
        D = math.lcm(*(f.denominator for row in F for f in row))
        N = [[f.numerator * (D // f.denominator) for f in row] for row in F]
        cols = range(E.shape[1])
        base = [sum(kj * Nj[c] for kj, Nj in zip(k, N, strict=True)) for c in cols]
        rest, den = _GRID - sum(k), _GRID * D
        return np.array([[Fraction(base[c] + rest * Ni[c], den) for c in cols] for Ni in N], dtype=object)
    q = [Fraction(kj, _GRID) for kj in k]
    total = sum(q, Fraction(0))
    q = [v * Fraction(_GRID - 1, _GRID) / total for v in q]
    total = sum(q, Fraction(0))
    base_f = _combination(E, q)
    return np.array([base_f + (1 - total) * E[i] for i in range(E.shape[0])], dtype=object)
