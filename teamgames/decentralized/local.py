"""A local upper bound around the incumbent for teams of any size: the adversary's mix follows ``x``.

For every profile ``x = (x_1, .., x_T)`` and every ``lambda`` in the simplex over the adversary's
actions, ``f(x) = min_b g_b(x) <= sum_b lambda_b g_b(x)``.  The relaxations of :mod:`.relaxations`
bound a box with one ``lambda`` for the whole box; near a mixed optimum ``f`` falls away only
quadratically, so their boxes close only when they are about ``sqrt(tol)`` small (the cluster effect
of Du & Kearfott 1994).  Here ``lambda`` moves with ``x``: with ``delta = x - x*`` around the
incumbent ``x*``,

.. math::

    \\lambda(x) = \\lambda^* + L\\,\\delta, \\qquad L = -c\\,\\tilde J^{\\top},

on the adversary's actions ``A`` that tie at ``x*`` (``g_b(x*) = f(x*)``), where ``lambda*`` minimizes
the tangential part of ``sum_b lambda_b grad g_b(x*)`` (zero at a KKT point) and the columns of
``tilde J`` are the gradients ``grad g_b(x*)``, ``b in A``, minus their mean, projected on the tangent
space ``sum_a delta_i(a) = 0`` (so ``sum_b L_b = 0``).  Since ``g_b`` is multilinear,
``g_b(x* + delta) = sum_{S subset of members} G_b^S[delta_S]`` exactly (``G_b^S`` is ``Q(., b)``
contracted with ``x*_k`` for ``k`` outside ``S``), and ``p(x) = sum_b lambda_b(x) g_b(x)`` is a
polynomial:

.. math::

    p = c_0 + c_1 \\cdot \\delta + \\delta^{\\top} C_2 \\delta + \\sum_{|S| \\ge 3} W^S[\\delta_S]
        + \\sum_{|S| \\ge 2} V^S[\\delta, \\delta_S],

``C_2 = H_0 - c\\, \\mathrm{sym}(\\tilde J J^{\\top})`` with ``H_0`` the pair terms of
``sum lambda*_b G_b``.  On the tangent space ``delta^T tilde J J^T delta = sum_b ((J_b - bar J) .
delta)^2 >= 0``, so a large enough ``c`` makes ``C_2`` negative definite exactly when the incumbent is
a nondegenerate local maximum (the directions that move the tied ``g_b`` apart lose to first order,
the others to second order).  With ``|T[u, v, ..]| <= ||T||_F |u| |v| ..`` and
``prod_{i in S} |delta_i| <= (s^2 / |S|)^{|S|/2}`` for ``|delta| <= s``, on a box whose points lie
within ``rho`` of ``x*``,

.. math::

    f(x) \\le \\frac{c_0 + \\max_{\\text{box}} c_1 \\cdot \\delta
        + \\max(0, \\mu \\rho^2 + \\sum_k \\kappa_k \\rho^k) + \\text{margins}}{\\min \\sum_b \\lambda_b(x)}

whenever ``lambda(x) >= 0`` on the box (``mu`` the largest eigenvalue of ``C_2`` on the tangent
space).  Every box within ``-mu / kappa_3`` (roughly) of a nondegenerate optimum is then bounded by
``f(x*)`` plus rounding, whatever its size.  ``c`` is chosen from a geometric grid to maximize the
radius that closes.  Elsewhere the bound is merely weaker than the relaxation's, and the search
keeps the smaller of the two.

Soundness.  ``lambda*`` and ``L`` are whatever floats are stored: ``p`` is defined by them, so no
property of theirs (optimality, exact zero column sums) is assumed; only nonnegativity on the box is
checked, and the column sums enter through the division by ``sum_b lambda_b(x)``.  The computed
coefficients carry rounding errors bounded by generous multiples of the standard bounds for sums of
products (Higham 2002, section 3.1) of numbers in ``[0, 1]`` (payoffs are normalized) and of the
entries of ``L``; the eigenvalue's by the backward stability of the symmetric eigensolver; the
centre's distance from the simplices' planes enters as a normal part of ``delta``.

References
----------
.. [DK94] K. Du and R. B. Kearfott, "The cluster problem in multivariate global optimization",
   Journal of Global Optimization 5 (1994) 253-265.
.. [Hig02] N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM (2002).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .local_forms import HigherForms, closing_radius, contract
from .lp import EPS
from .payoff import payoff_vector

__all__ = ["IncumbentBound", "MultiLocalBound", "multi_local_bound"]

# adversary actions within this of the minimum at the centre count as tied (payoffs in [0, 1])
_TIE = 1e-10
# coordinates of the centre above this count as played
_SUPPORT = 1e-9
# the local bound is not built for stages with more than this many joint team actions
_MAX_PROFILES = 4096
# the grid of the multiplier's gain ``c`` (steps of 2^(1/4)), relative to ``||H_0|| / ||tilde J tilde J^T||``
_GAINS = tuple(2.0 ** (k / 4) for k in range(-12, 44))
# the search cuts boxes holding the incumbent at this share of the largest window the bound closes
_WINDOW_SHARE = 0.95
# the share theta of the gain's quadratic term spent on the cross terms (:mod:`.local_forms`)
_SPLITS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)


@dataclass(frozen=True, eq=False)
class MultiLocalBound:
    """The polynomial bound around ``centre`` (flattened profile, members in order).

    Attributes
    ----------
    centre
        ``x*``, the members' strategies concatenated (length ``N``).
    offsets
        Member ``i`` holds ``centre[offsets[i]:offsets[i + 1]]``.
    lam, L
        ``lambda*`` on the tied actions and the gain matrix ``L`` (tied actions x ``N``).
    c0, c1
        The constant and linear coefficients of ``p``.
    mu
        A rounding-safe upper bound on the largest eigenvalue of ``C_2`` on the tangent space
        (negative: the bound is built only then).
    kappa
        ``kappa[k]`` bounds the terms of total degree ``k >= 3`` by ``kappa[k] |delta|^k``.
    margin
        Rounding margin of ``c_0 + c_1 . delta + delta^T C_2 delta`` on the simplices.
    normal, c2norm
        A bound on the normal part of ``delta`` (the centre's distance from the planes
        ``sum x_i = 1``) and ``||C_2||_F``.
    lsum
        ``|sum_b L_b|`` computed, with its rounding, per coordinate.
    lam_sum
        A lower bound on ``sum_b lambda*_b``.
    off_support
        The coordinates the centre does not play (``Z``); ``mu`` is taken on the face's tangent
        space (support coordinates only), and the part ``e`` of ``delta`` that leaves the face
        (``|e| <= sqrt 2 sum_{a in Z} |delta_a|``) is charged linearly (see :meth:`bound`).
    face_dim
        The dimension of the face's tangent space (0: the centre is a pure profile).
    split
        The share ``theta`` of the gain's quadratic term spent on the cross terms: ``C_2`` is
        ``H_0 + (1 - theta) sym(L^T J^T)`` with ``J`` the tied gradients at the centre.
    """

    centre: NDArray[np.float64]
    offsets: tuple[int, ...]
    lam: NDArray[np.float64]
    L: NDArray[np.float64]
    c0: float
    c1: NDArray[np.float64]
    mu: float
    kappa: tuple[float, ...]
    margin: float
    normal: float
    c2norm: float
    lsum: NDArray[np.float64]
    lam_sum: float
    off_support: NDArray[np.bool_]
    face_dim: int
    split: float = 0.5

    def bound(self, lows: Sequence[NDArray[np.float64]], ups: Sequence[NDArray[np.float64]]) -> float:
        """A sound upper bound on ``f`` over the box ``lows <= x <= ups`` (within the simplices);
        ``inf`` where ``lambda(x)`` may turn negative on the box.

        Write the tangent ``delta = t_0 + e`` with ``t_0`` on the face's tangent space
        (``|t_0| = s <= rho + E_max``) and ``e`` the part leaving it, ``|e| <= E = sqrt 2 sum_Z
        |delta_a|``.  Then ``delta^T C_2 delta <= mu s^2 + E (2 ||C_2|| (rho + E_max) + ||C_2||
        E_max)`` and ``sum_k kappa_k |delta|^k <= sum_k kappa_k s^k + E sum_k k kappa_k (rho +
        2 E_max)^(k-1)``; ``E`` is linear in ``x`` (``|delta_a| <= x_a + x*_a``), so its terms join the
        linear part, maximized over the box exactly, and the rest is ``max(0, mu s^2 + sum_k
        kappa_k s^k)`` at ``s = rho + E_max``."""
        lo = np.concatenate(lows)
        up = np.concatenate(ups)
        dlo = lo - self.centre
        dup = up - self.centre
        # lambda_b(x) >= 0 on the box, and sum_b lambda_b(x) from below
        Lpos = np.maximum(self.L, 0.0)
        Lneg = np.minimum(self.L, 0.0)
        lam_min = self.lam + Lpos @ dlo + Lneg @ dup
        lam_err = 4 * self.L.shape[1] * EPS * (np.abs(self.L) @ np.maximum(-dlo, dup) + self.lam)
        if (lam_min - lam_err < 0).any():
            return math.inf
        dmax = np.maximum(-dlo, dup)
        s_lo = self.lam_sum - float(self.lsum @ dmax) * (1 + 4 * EPS)
        if not s_lo > 0.5:
            return math.inf
        rho2 = 0.0
        for i in range(len(self.offsets) - 1):
            sl = slice(self.offsets[i], self.offsets[i + 1])
            rho2 += _max_sq_distance(self.centre[sl], lo[sl], up[sl])
        rho = math.sqrt(rho2) * (1 + 8 * EPS) + 8 * EPS
        n = self.normal
        Z = self.off_support
        c1 = self.c1
        beta = 0.0
        if Z.any():
            zc = float(self.centre[Z].sum()) + n * math.sqrt(self.centre.size)
            e_max = math.sqrt(2.0) * (float(up[Z].sum()) + zc) * (1 + 4 * EPS)
            reach = rho + 2 * e_max
            beta = math.sqrt(2.0) * (self.c2norm * (2 * (rho + e_max) + e_max) + sum(
                k * kap * reach ** (k - 1) for k, kap in enumerate(self.kappa) if kap)) * (1 + 8 * EPS)
            c1 = c1 + beta * Z
            rho = rho + e_max
        # the charge is beta (sum_Z x_a + sum_Z x*_a + normal slack); maximizing (c1 + beta 1_Z) . x
        # and subtracting its value at x* leaves beta (sum_Z x_a - sum_Z x*_a): add the rest
        lin = beta * (zc + float(self.centre[Z].sum())) if Z.any() else 0.0
        for i in range(len(self.offsets) - 1):
            sl = slice(self.offsets[i], self.offsets[i + 1])
            lin += _max_linear(c1[sl], lo[sl], up[sl]) - float(c1[sl] @ self.centre[sl])
        lin += 8 * self.centre.size * EPS * (float(np.abs(c1).sum()) + abs(lin))
        kterms = sum(kap * rho ** k for k, kap in enumerate(self.kappa) if kap)
        h = (self.mu * rho * rho if self.face_dim else 0.0) + kterms
        h += abs(self.mu) * n * n + self.c2norm * (2 * rho * n + n * n)
        p_up = self.c0 + lin + max(0.0, h) + self.margin
        p_up *= 1 + 4 * EPS
        return max(p_up, 0.0) / s_lo * (1 + 4 * EPS)


def _max_linear(c: NDArray[np.float64], lo: NDArray[np.float64], up: NDArray[np.float64]) -> float:
    """``max c . x`` over ``lo <= x <= up``, ``sum x = 1`` (greedy), or over the box alone when the
    box misses the plane (a superset either way)."""
    rest = 1.0 - float(lo.sum())
    if rest < 0 or float(up.sum()) < 1.0:
        return float(np.maximum(c * lo, c * up).sum())
    x = lo.copy()
    for k in np.argsort(-c, kind="stable"):
        if rest <= 0:
            break
        add = min(float(up[k] - lo[k]), rest)
        x[k] += add
        rest -= add
    return float(c @ x)


# boxes of members with more actions than this are measured by their box alone (the enumeration
# below has m 2^(m-1) candidates)
_ENUMERATE = 10


@functools.lru_cache(maxsize=16)
def _corner_patterns(m: int) -> tuple[NDArray[np.bool_], NDArray[np.intp]]:
    """Every choice of one free coordinate and lower/upper ends for the others (``m 2^(m-1)`` rows)."""
    ends = np.array(list(itertools.product((False, True), repeat=m - 1)), dtype=bool).reshape(-1, m - 1)
    pats, free = [], []
    for k in range(m):
        pats.append(np.insert(ends, k, False, axis=1))
        free.append(np.full(len(ends), k))
    return np.vstack(pats), np.concatenate(free)


def _max_sq_distance(c: NDArray[np.float64], lo: NDArray[np.float64], up: NDArray[np.float64]) -> float:
    """An upper bound on ``max |x - c|^2`` over ``lo <= x <= up``, ``sum x = 1``.

    The maximum of a convex function over a polytope is attained at a vertex, and every vertex of a
    box cut by a hyperplane has at most one coordinate strictly inside its range: the candidates
    are enumerated (the free coordinate is what the others leave of the sum, kept when it lies in
    its range up to a rounding slack), and the box's own corner bound is the fallback.
    """
    box = float(np.maximum((up - c) ** 2, (c - lo) ** 2).sum())
    m = c.size
    if m > _ENUMERATE or m < 2:
        return box
    pats, free = _corner_patterns(m)
    X = np.where(pats, up, lo)
    rows = np.arange(len(free))
    X[rows, free] = 0.0
    xf = 1.0 - X.sum(axis=1)
    slack = 4 * m * EPS
    ok = (xf >= lo[free] - slack) & (xf <= up[free] + slack)
    if not ok.any():
        return box
    X[rows, free] = np.clip(xf, lo[free], up[free])
    D = X[ok] - c
    # the clipped coordinate moved by at most the slack: |x - c| grows by at most slack
    best = math.sqrt(float((D * D).sum(axis=1).max())) + 2 * slack
    return min(box, best * best)


@functools.lru_cache(maxsize=64)
def _tangent_basis(m: int) -> NDArray[np.float64]:
    """An orthonormal basis (columns) of ``{d in R^m : sum d = 0}``."""
    proj = np.eye(m) - np.full((m, m), 1.0 / m)
    u, s, _ = np.linalg.svd(proj)
    return np.ascontiguousarray(u[:, : m - 1])


def _multiplier(J: NDArray[np.float64], offsets: tuple[int, ...], support: NDArray[np.bool_]
                ) -> NDArray[np.float64]:
    """``lambda >= 0``, ``sum lambda = 1``, making ``sum_b lambda_b J_b`` as flat as it can on every
    member's support (least squares, clipped): a KKT multiplier at a KKT point."""
    A = J.shape[1]
    if A == 1:
        return np.ones(1)
    rows = []
    for i in range(len(offsets) - 1):
        sl = slice(offsets[i], offsets[i + 1])
        Ji = J[sl][support[sl]]
        if Ji.shape[0] > 1:
            rows.append(Ji - Ji.mean(axis=0))
    if not rows:
        return np.full(A, 1.0 / A)
    M = np.vstack(rows)
    kkt = np.zeros((A + 1, A + 1))
    kkt[:A, :A] = M.T @ M
    kkt[:A, A] = kkt[A, :A] = 1.0
    rhs = np.zeros(A + 1)
    rhs[A] = 1.0
    z = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:A]
    z = np.clip(z, 0.0, None)
    return z / z.sum() if z.sum() > 0 else np.full(A, 1.0 / A)


def multi_local_bound(Qt: NDArray[np.float64], xs: Sequence[NDArray[np.float64]]) -> MultiLocalBound | None:
    """The local bound around ``xs`` on payoffs ``Qt`` in ``[0, 1]``, or None where it cannot close
    anything (``C_2`` not negative definite on the tangent space for any gain, or a stage too large).
    """
    dims = tuple(int(d) for d in Qt.shape[:-1])
    T = len(dims)
    if T < 2 or math.prod(dims) > _MAX_PROFILES:
        return None
    x = [np.asarray(v, dtype=np.float64) for v in xs]
    offsets = tuple(int(v) for v in np.concatenate([[0], np.cumsum(dims)]))
    N = offsets[-1]
    g = payoff_vector(Qt, x)
    cols = np.flatnonzero(g <= float(g.min()) + _TIE)
    A = cols.size
    centre = np.concatenate(x)
    J = np.vstack([contract(Qt, x, (i,), cols) for i in range(T)])           # (N, A)
    lam = _multiplier(J, offsets, centre > _SUPPORT)
    # tilde J: the tied gradients minus their mean, projected member by member on sum = 0
    Jt = J - J.mean(axis=1, keepdims=True)
    for i in range(T):
        sl = slice(offsets[i], offsets[i + 1])
        Jt[sl] -= Jt[sl].mean(axis=0, keepdims=True)
    # H_0: the pair terms of sum_b lambda*_b G_b, symmetric
    H0 = np.zeros((N, N))
    for i, j in itertools.combinations(range(T), 2):
        W = (contract(Qt, x, (i, j), cols) @ lam).reshape(dims[i], dims[j])
        H0[offsets[i]:offsets[i + 1], offsets[j]:offsets[j + 1]] = 0.5 * W
        H0[offsets[j]:offsets[j + 1], offsets[i]:offsets[i + 1]] = 0.5 * W.T
    S2 = Jt @ J.T
    S2 = 0.5 * (S2 + S2.T)
    U = _block_basis(dims, offsets)
    support = centre > _SUPPORT
    Uf = _face_basis(support, offsets)
    forms = HigherForms.of(Qt, x, cols, lam, offsets, U)
    choice = _best_gain(H0, S2, Uf, forms, lam, Jt)
    if choice is None:
        return None
    c, theta, mu_num = choice
    L = -c * Jt.T                                                               # (A, N)
    C2 = H0 - (1.0 - theta) * c * S2
    # rounding: coefficients are sums of at most K products of numbers in [0, 1] and entries of L
    K = math.prod(dims) * A + A + N
    gain = 1.0 + float(np.abs(L).max(initial=0.0))
    c2norm = float(np.linalg.norm(C2)) * (1 + 4 * EPS) + 4 * K * EPS * gain
    mu = mu_num + 16 * N * EPS * c2norm + 4 * K * EPS * gain * N if Uf.shape[1] else -1.0
    if not mu < 0:
        return None
    c0 = float(lam @ g[cols])
    c1 = J @ lam + L.T @ g[cols]
    margin = 8 * K * EPS * gain * (1 + 2 * T + 2 * T * N)
    sums = np.array([abs(1.0 - float(v.sum())) + v.size * EPS for v in x])
    normal = float(np.sqrt((sums ** 2 / np.array(dims)).sum()))
    smax = math.sqrt(2 * T)
    jt_norm = float(np.linalg.norm(Jt)) * (1 + 4 * EPS)
    # delta^T S2 delta = |tilde J^T delta|^2 + (a term with a factor |n|), times theta c
    jc = float(np.linalg.norm(J - J.mean(axis=1, keepdims=True)))
    margin += forms.normal_margin(c, theta, jt_norm, normal, smax) + theta * c * jt_norm * smax * jc * normal
    lsum = np.abs(L.sum(axis=0)) + A * EPS * np.abs(L).sum(axis=0)
    lam_sum = float(lam.sum()) - 2 * A * EPS
    kappa = tuple((kap * (1 + 8 * K * EPS) + 8 * K * EPS * gain) if k >= 3 else 0.0
                  for k, kap in enumerate(forms.coefficients(c, theta)))
    return MultiLocalBound(centre=centre, offsets=offsets, lam=lam, L=L, c0=c0 + 4 * K * EPS, c1=c1,
                           mu=mu, kappa=kappa, margin=margin, normal=normal, c2norm=c2norm,
                           lsum=lsum, lam_sum=lam_sum, off_support=~support, face_dim=int(Uf.shape[1]),
                           split=theta)


def _block_basis(dims: tuple[int, ...], offsets: tuple[int, ...]) -> NDArray[np.float64]:
    """The tangent space's orthonormal basis, block diagonal over the members (``N x (N - T)``)."""
    N = offsets[-1]
    U = np.zeros((N, N - len(dims)))
    col = 0
    for i, m in enumerate(dims):
        U[offsets[i]:offsets[i + 1], col:col + m - 1] = _tangent_basis(m)
        col += m - 1
    return U


def _face_basis(support: NDArray[np.bool_], offsets: tuple[int, ...]) -> NDArray[np.float64]:
    """An orthonormal basis of the face's tangent space: per member, the vectors supported on the
    centre's support that sum to zero (``N x sum_i (|S_i| - 1)``)."""
    N = offsets[-1]
    blocks = []
    for i in range(len(offsets) - 1):
        idx = np.flatnonzero(support[offsets[i]:offsets[i + 1]]) + offsets[i]
        if idx.size > 1:
            B = np.zeros((N, idx.size - 1))
            B[idx] = _tangent_basis(int(idx.size))
            blocks.append(B)
    return np.hstack(blocks) if blocks else np.zeros((N, 0))


def _best_gain(H0: NDArray[np.float64], S2: NDArray[np.float64], U: NDArray[np.float64],
               forms: HigherForms, lam: NDArray[np.float64], Jt: NDArray[np.float64]
               ) -> tuple[float, float, float] | None:
    """The gain ``c`` and split ``theta`` of the grid whose bound closes the largest ball, with
    ``mu`` (the largest tangent eigenvalue of ``H_0 - (1 - theta) c S_2``, not yet rounding-safe)."""
    Hu = U.T @ H0 @ U
    Su = U.T @ S2 @ U
    sn = float(np.linalg.norm(Su))
    # the grid is centred where c S_u matches H_u in size (where H_u vanishes, a hundredth of S_u)
    base = (float(np.linalg.norm(Hu)) or 0.01 * sn) / sn if sn > 0 else 1.0
    grid = [(0.0, 0.5)] if sn == 0 else [(base * k, t) for k in _GAINS for t in _SPLITS]
    jn = np.linalg.norm(Jt, axis=0)
    best: tuple[float, float, float, float] | None = None
    for c, theta in grid:
        mu = float(np.linalg.eigvalsh(Hu - (1.0 - theta) * c * Su)[-1]) if Hu.size else -math.inf
        if not mu < 0:
            continue
        radius = closing_radius(-mu, forms.coefficients(c, theta))
        with np.errstate(divide="ignore"):
            valid = float(np.min(np.where(jn > 0, lam / (c * jn), np.inf))) if c > 0 else math.inf
        r = min(radius, valid)
        if best is None or r > best[0]:
            best = (r, c, theta, mu)
    return None if best is None else best[1:]


class IncumbentBound:
    """The local bound around the search's current incumbent, rebuilt when the incumbent changes.

    ``bound(incumbent, lows, ups)`` is ``inf`` when no local bound exists around ``incumbent``.
    """

    def __init__(self, Qt: NDArray[np.float64]) -> None:
        self.Qt = Qt
        self.builds = 0
        self.closes = 0
        self._centre: Sequence[NDArray[np.float64]] | None = None
        self._bound: MultiLocalBound | None = None
        self._window: tuple[float, float] | None = None   # (level, half-width)

    def bound(self, incumbent: Sequence[NDArray[np.float64]] | None,
              lows: Sequence[NDArray[np.float64]], ups: Sequence[NDArray[np.float64]]) -> float:
        if incumbent is None:
            return math.inf
        self._refresh(incumbent)
        return math.inf if self._bound is None else self._bound.bound(lows, ups)

    def stamp(self, incumbent: Sequence[NDArray[np.float64]] | None) -> int:
        """The build count of the bound around ``incumbent`` (it changes when the incumbent does)."""
        if incumbent is None:
            return -1
        self._refresh(incumbent)
        return self.builds

    def _refresh(self, incumbent: Sequence[NDArray[np.float64]]) -> None:
        if incumbent is not self._centre:
            self._centre = incumbent
            self._bound = multi_local_bound(self.Qt, incumbent)
            self._window = None
            self.builds += 1

    def window(self, incumbent: Sequence[NDArray[np.float64]] | None, level: float) -> float:
        """A share (:data:`_WINDOW_SHARE`) of the largest half-width ``r`` (to about 1%) for which the
        box ``|x - x*| <= r`` (coordinatewise, within ``[0, 1]``) is bounded at or below ``level``;
        0 when there is none (the bound only grows with the box, so every smaller box closes too).  The search cuts boxes that hold the incumbent at this distance from
        it, so that the box left around the incumbent closes in one test."""
        if incumbent is None:
            return 0.0
        self._refresh(incumbent)
        if self._bound is None or self._bound.off_support.any():
            # on a face the window is thin across the unplayed coordinates, and cutting there
            # multiplies the boxes around it (measured: more nodes, not fewer)
            return 0.0
        if self._window is not None and self._window[0] == level:
            return self._window[1]
        centre = [np.asarray(v, dtype=np.float64) for v in incumbent]
        bound = self._bound

        def closes(r: float) -> bool:
            lows = [np.clip(v - r, 0.0, 1.0) for v in centre]
            ups = [np.clip(v + r, 0.0, 1.0) for v in centre]
            return bound.bound(lows, ups) <= level

        r, found = 0.5, 0.0
        for _ in range(30):
            if closes(r):
                found = r
                break
            r *= 0.5
        if found > 0:  # refine between found and 2 found
            hi = 2 * found
            for _ in range(6):
                mid = 0.5 * (found + hi)
                found, hi = (mid, hi) if closes(mid) else (found, mid)
        share = _WINDOW_SHARE * found
        self._window = (level, share)
        return share

