"""The terms of degree three and more of the local bound's polynomial (:mod:`.local`), bounded on
the tangent space.

With ``lambda(x) = lambda* - c tilde J^T delta`` the polynomial ``p = sum_b lambda_b g_b`` has two
kinds of higher terms:

* ``W_k[delta] = sum_{|S| = k} sum_b lambda*_b G_b^S[delta_S]`` (``k >= 3``), bounded by
  ``w_k |delta|^k``;
* ``-c sum_b (tilde J_b . delta) v_b(delta)`` with ``v_b = sum_{|S| >= 2} G_b^S[delta_S]``.  The
  quadratic part of the bound keeps ``-(1 - theta) c |tilde J^T delta|^2`` and spends
  ``-theta c y^2`` (``y = |tilde J^T delta|``) on the cross term:
  ``-theta c y^2 + c y |v| <= c |v|^2 / (4 theta)``, and ``|v(delta)| <= sum_k gamma_k |delta|^k``.

So the terms of degree three and more are at most ``sum_k w_k s^k + c / (4 theta) (sum_k gamma_k
s^k)^2`` for ``|delta| <= s``.  ``w_k`` and ``gamma_k`` are spectral norms of unfoldings of the
symmetrized tensors projected on the tangent space (``|F[d, .., d]| <= ||M||_2 |d|^k`` for the
unfolding ``M`` of ``F``: rows one axis, or two for ``k = 4``, columns the rest; for the vector
``v_k`` the rows are the adversary's actions), which are far below the Frobenius norms; for large
tensors the Frobenius norms with ``prod_{i in S} |delta_i| <= (s^2 / |S|)^{|S|/2}`` are used instead.
The normal part ``n`` of ``delta`` (the centre is off the planes ``sum x_i = 1`` by rounding) is
covered by :meth:`HigherForms.normal_margin`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["HigherForms", "contract"]

# tensors with more entries than this are bounded by Frobenius norms (no symmetrization, no SVD)
_DENSE_ENTRIES = 200_000


def contract(Qt: NDArray[np.float64], xs: Sequence[NDArray[np.float64]], keep: tuple[int, ...],
             cols: NDArray[np.intp]) -> NDArray[np.float64]:
    """``G^S``: ``Q(., b)`` for ``b`` in ``cols`` contracted with ``x_k`` for members outside ``keep``,
    shape ``(prod_{i in keep} m_i, len(cols))``."""
    out = Qt[..., cols]
    for k in reversed(range(len(xs))):
        if k not in keep:
            out = np.tensordot(out, xs[k], axes=([k], [0]))
    return out.reshape(-1, cols.size)


def _symmetrize(t: NDArray[np.float64], axes: int) -> NDArray[np.float64]:
    """The symmetric part of ``t`` in its first ``axes`` axes (the same form on ``d x .. x d``)."""
    perms = list(itertools.permutations(range(axes)))
    rest = tuple(range(axes, t.ndim))
    return sum((np.transpose(t, p + rest) for p in perms), np.zeros_like(t)) / len(perms)


def _project(t: NDArray[np.float64], U: NDArray[np.float64], axes: int) -> NDArray[np.float64]:
    """``t`` with its first ``axes`` axes mapped to tangent coordinates (``delta = U z``); the other
    axes come first in the result."""
    for _ in range(axes):
        t = np.tensordot(t, U, axes=([0], [0]))   # contracts the leading axis, appends the new one
    return t


def _spectral(M: NDArray[np.float64]) -> float:
    """``||M||_2`` with a margin for the SVD's rounding (backward stable: relative ``O(n eps)``)."""
    if M.size == 0:
        return 0.0
    return float(np.linalg.norm(M, 2)) * (1 + 1e-9) + 1e-15


@dataclass(frozen=True)
class HigherForms:
    """``w[k]`` and ``gamma[k]`` (index = degree), with the Frobenius norms on all of ``R^N``
    (``w_full``, ``gamma_full``) for the normal part."""

    w: tuple[float, ...]
    gamma: tuple[float, ...]
    w_full: tuple[float, ...]
    gamma_full: tuple[float, ...]

    @staticmethod
    def of(Qt: NDArray[np.float64], x: Sequence[NDArray[np.float64]], cols: NDArray[np.intp],
           lam: NDArray[np.float64], offsets: tuple[int, ...], U: NDArray[np.float64]) -> HigherForms:
        T = len(x)
        N = offsets[-1]
        A = cols.size
        w = [0.0] * (T + 1)
        gamma = [0.0] * (T + 1)
        w_full = [0.0] * (T + 1)
        gamma_full = [0.0] * (T + 1)
        for k in range(2, T + 1):
            subsets = list(itertools.combinations(range(T), k))
            dense = N ** k * A <= _DENSE_ENTRIES
            G = np.zeros((N,) * k + (A,)) if dense else None
            for S in subsets:
                Gs = contract(Qt, x, S, cols)                                   # (prod m_S, A)
                shape = tuple(offsets[i + 1] - offsets[i] for i in S)
                if G is not None:
                    G[tuple(slice(offsets[i], offsets[i + 1]) for i in S)] += Gs.reshape(shape + (A,))
                else:
                    amgm = (1.0 / k) ** (k / 2)
                    gamma[k] += float(np.linalg.norm(Gs)) * amgm
                    gamma_full[k] += float(np.linalg.norm(Gs))
                    if k >= 3:
                        w[k] += float(np.linalg.norm(Gs @ lam)) * amgm
                        w_full[k] += float(np.linalg.norm(Gs @ lam))
            if G is None:
                continue
            Gsym = _symmetrize(G, k)
            gamma_full[k] = float(np.linalg.norm(Gsym))
            P = _project(Gsym, U, k) if U.size else np.zeros((A,) + (0,) * k)   # (A, N', .., N')
            d = U.shape[1]
            gamma[k] = _spectral(P.reshape(A, -1))
            if k >= 3:
                Wk = np.tensordot(P, lam, axes=([0], [0]))                      # (N',) * k
                rows = d ** (k // 2) if k == 4 else d
                w[k] = _spectral(Wk.reshape(rows, -1)) if d else 0.0
                w_full[k] = float(np.linalg.norm(np.tensordot(Gsym, lam, axes=([k], [0]))))
        return HigherForms(tuple(w), tuple(gamma), tuple(w_full), tuple(gamma_full))

    def coefficients(self, c: float, theta: float) -> list[float]:
        """``kappa[k]`` (index = degree, ``0..2`` zero): the terms of degree three and more are at
        most ``sum_k kappa[k] s^k`` for tangent ``delta`` with ``|delta| <= s``."""
        T = len(self.w) - 1
        out = [0.0] * (2 * T + 1)
        for k in range(3, T + 1):
            out[k] += self.w[k]
        f = c / (4.0 * theta) if c > 0 else 0.0
        for j, k in itertools.product(range(2, T + 1), repeat=2):
            out[j + k] += f * self.gamma[j] * self.gamma[k]
        return out

    def normal_margin(self, c: float, theta: float, jt_norm: float, normal: float, smax: float) -> float:
        """What the normal part ``n`` (``|n| <= normal``) of ``delta`` (``|delta| <= smax``) may add:
        a degree-``k`` form changes by at most ``(2^k - 1) ||F||_F |n| max(s, |n|)^(k-1)``; the
        cross term's ``y`` is at most ``||tilde J||_F s``."""
        s = max(smax, normal)
        dw = sum((2 ** k) * self.w_full[k] * normal * s ** (k - 1) for k in range(3, len(self.w)))
        dv = sum((2 ** k) * self.gamma_full[k] * normal * s ** (k - 1) for k in range(2, len(self.gamma)))
        return dw + c * jt_norm * s * dv


def closing_radius(neg_mu: float, kappa: Sequence[float]) -> float:
    """The largest ``s <= 1`` with ``sum_{k >= 3} kappa_k s^(k-2) <= -mu`` (the sum is increasing)."""
    def excess(r: float) -> float:
        return sum(kap * r ** (k - 2) for k, kap in enumerate(kappa) if k >= 3) - neg_mu

    if excess(1.0) <= 0:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if excess(mid) <= 0:
            lo = mid
        else:
            hi = mid
    return lo if math.isfinite(lo) else 0.0
