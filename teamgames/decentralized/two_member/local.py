"""A second-order upper bound near the incumbent: the adversary's mix as a quadratic function of ``x``.

For every ``x`` and every ``lambda`` in the simplex over the adversary's actions, weak duality of the
inner matrix game gives

.. math::

    f(x) = \\max_{y \\in \\Delta} \\min_b x^{\\top} Q_b\\, y
    \\;\\le\\; \\max_{a_2} \\sum_b \\lambda_b\\, (x^{\\top} Q_b)_{a_2},

with equality when ``lambda`` is the adversary's optimal mix at ``x``.  The vertex-game bound of
:mod:`.bounds` uses one ``lambda`` for a whole region, so near a mixed optimum its error is of the
order of the region's size times the ``y``-box's, while ``f`` falls away from the optimum only
quadratically: boxes around the optimum close only when they are tiny (the cluster effect of Du &
Kearfott 1994).  Here ``lambda`` follows ``x``.  At the incumbent ``x*`` the optimal mix lies on a
basis: the support ``S`` of the best response ``y`` and the support ``T`` of ``lambda``,
``|S| = |T|``, with ``sum_{b in T} lambda_b (x^T Q_b)_{a_2} = w`` for ``a_2 in S`` and
``sum lambda = 1``, a linear system ``M(x) z = e`` whose matrix is affine in ``x``.  Its solution's
second-order Taylor polynomial in ``delta = x - x*`` (derivatives by implicit differentiation,
``z_i = -M^{-1} M_i z`` and ``z_ik = -M^{-1} (M_i z_k + M_k z_i)``),

.. math::

    \\tilde\\lambda(x) = \\lambda^* + L\\,\\delta + \\tfrac12 K[\\delta, \\delta],

is a valid multiplier wherever it is nonnegative (divided by its sum, which is 1 up to rounding).
Then ``p_{a_2}(x) = sum_b lambda~_b(x) (x^T Q_b)_{a_2}`` is the cubic
``c_0 + c_1 . delta + delta^T C_2 delta + C_3[delta, delta, delta]``, and on a region whose points
are within ``rho`` of ``x*`` (2-norm; the farthest point is a vertex)

.. math::

    p_{a_2}(x) \\le c_0 + \\max_{v \\in \\operatorname{vert}} c_1 . (v - x^*)
    + \\max\\big(0,\\; \\mu \\rho^2 + \\kappa \\rho^3\\big),

``mu`` the largest eigenvalue of ``C_2`` on the tangent space ``sum delta = 0`` and
``kappa`` the Frobenius norm of the cubic form's tensor ``1/2 sum_b K_b (x) Q_b[:, a_2]`` restricted to
the tangent space (so ``|C_3[delta, delta, delta]| <= kappa |delta|^3``; the sum is formed before
the norm is taken, so the cancellations of ``sum_b K_b = 0`` are kept).
At a nondegenerate interior optimum ``c_1`` vanishes on the tangent space, ``mu < 0`` (``C_2`` is
then half the Hessian of ``f``), and every region within ``-mu / kappa`` of ``x*`` is bounded by
``f(x*)`` plus rounding, whatever its size: one test closes the cluster.  Elsewhere the bound is
merely weaker than the vertex game's, and the search keeps the smaller of the two.

Soundness.  The polynomial is defined by the float coefficients actually stored, so only the
rounding of what is computed from them needs a margin: the coefficients ``c_0, c_1, C_2``
(sums of at most ``2 m_1 + B`` products), the vertex offsets, the eigenvalue (backward stable, with
an orthonormal tangent basis computed to ``O(eps)``), the sum of ``lambda~``, and the offset
``1 - sum x*`` of the centre from the simplex's plane.  Every margin below is a generous multiple
of the standard error bounds (Higham 2002, sections 3.1 and 3.5); payoffs are normalized to
``[0, 1]``.

References
----------
.. [DK94] K. Du and R. B. Kearfott, "The cluster problem in multivariate global optimization",
   Journal of Global Optimization 5 (1994) 253-265.
.. [Hig02] N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM (2002).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..lp import EPS

__all__ = ["LocalBound", "local_bound"]

# supports are read from the LP solution with this threshold
_SUPPORT = 1e-9
# the basis is refused as ill conditioned when the solution of its system exceeds this (its
# entries, a mix and a value in [0, 1], are O(1) on a well-conditioned basis)
_MAX_CONDITION = 1e8
# coordinates of the centre at most this are treated as on a face (their mass enters zeta)
_FACE = 1e-9


@dataclass(frozen=True, eq=False)
class LocalBound:
    """The cubic bounds ``p_{a_2}`` around ``centre`` (one row of coefficients per ``a_2``).

    Attributes
    ----------
    centre
        ``x*``.
    lam, L, K
        ``lambda*`` (length ``B``), ``L`` (``B x m_1``), ``K`` (``B x m_1 x m_1``); zero off ``T``.
    c0, c1
        ``c_0`` per ``a_2`` and ``c_1`` (``m_2 x m_1``).
    mu, kappa
        Rounding-safe ``mu`` and ``kappa`` per ``a_2``.
    margin
        Rounding margin of ``c_0 + c_1 . delta + delta^T C_2 delta`` for ``|delta|_1 <= 3`` and of
        the vertex offsets.
    offset, c2norm
        A bound on ``|n|_2`` for the normal part ``n`` of ``delta`` (the centre's distance from the
        plane ``sum x = 1``), and the largest ``||C_2||_F``: ``delta^T C_2 delta`` exceeds
        ``mu |delta|^2`` by at most ``(|mu| + ||C_2||) |n|^2 + 2 ||C_2|| |n| rho``.
    """

    centre: NDArray[np.float64]
    lam: NDArray[np.float64]
    L: NDArray[np.float64]
    K: NDArray[np.float64]
    c0: NDArray[np.float64]
    c1: NDArray[np.float64]
    mu: NDArray[np.float64]
    kappa: NDArray[np.float64]
    margin: float
    offset: float
    c2norm: float
    face: _Face | None = None

    def bound(self, V: NDArray[np.float64]) -> float:
        """A sound upper bound on ``f`` over ``conv(V)`` (vertices as rows), ``inf`` where ``lambda~``
        may turn negative or the bound does not apply."""
        D = V - self.centre                                    # (r, m1)
        m1 = D.shape[1]
        rho = float(np.sqrt((D * D).sum(axis=1)).max()) * (1 + 4 * m1 * EPS) + 4 * EPS
        # lambda~ >= 0 on the region: linear part at the vertices, quadratic part by its norm
        knorm = np.sqrt((self.K * self.K).sum(axis=(1, 2)))
        low = self.lam + (D @ self.L.T).min(axis=0) - 0.5 * knorm * rho**2 - self.margin
        support = self.lam > 0
        if (low[support] <= 0).any():
            return math.inf
        # the sum of lambda~ is 1 up to rounding: |s - 1| <= eps_s on the region
        eps_s = (abs(float(self.lam.sum()) - 1.0) + float(np.abs(self.L.sum(axis=0)).sum()) * rho
                 + 0.5 * float(np.abs(self.K.sum(axis=0)).sum()) * rho**2 + self.margin)
        if not eps_s < 0.5:
            return math.inf
        lin = (D @ self.c1.T).max(axis=0)                      # (m2,)
        curv = np.maximum(0.0, self.mu * rho**2 + self.kappa * rho**3)
        normal = ((float(np.abs(self.mu).max()) + self.c2norm) * self.offset**2
                  + 2 * self.c2norm * self.offset * rho)
        per_a2 = self.c0 + lin + curv + normal
        if self.face is not None:
            per_a2 = np.minimum(per_a2, self.face.bound(V, rho, self.c0, self.kappa, self.c2norm))
        upper = float(per_a2.max()) + self.margin
        upper = upper / (1.0 - eps_s) if upper >= 0 else upper / (1.0 + eps_s)
        return upper * (1 + 4 * EPS) + 4 * EPS


@dataclass(frozen=True, eq=False)
class _Face:
    """The bound's refinement when ``x*`` lies on a face: ``N`` the coordinates (nearly) zero at
    ``x*``, ``F = {delta : delta_N = 0, sum delta = 0}``.

    With ``sigma = sum_{i in N} x_i`` (linear: its largest value on a region is at a vertex),
    ``delta = delta_F + delta_perp`` with ``delta_F in F`` and ``|delta_perp| <= tau = 2 sigma + zeta'``
    (``zeta' = 2 sum_N x*_i + |1 - sum x*|``), ``c_1 . delta_perp <= -gamma sigma + err`` with
    ``gamma = min_{i in N} (mean_S c_1 - c_1(i))`` (positive under strict complementarity: ``f``
    falls at first order off the face), ``c_1 . delta_F <= |P_F c_1| |delta_F|`` and
    ``delta_F^T C_2 delta_F <= mu_F |delta_F|^2``.  The cubic term is at most
    ``kappa rho (2 |delta_F|^2 + 2 tau^2)``; with ``a = -(mu_F + 2 kappa rho) > 0`` the terms in
    ``|delta_F|`` are at most ``||C_2||^2 tau^2 / a``, so the bound is convex in ``sigma`` and its
    largest value on ``[0, sigma_R]`` is at an end.
    """

    N: NDArray[np.bool_]
    zeta: float
    cbar: NDArray[np.float64]
    gamma: NDArray[np.float64]
    gF: NDArray[np.float64]
    muF: NDArray[np.float64]
    c1inf: NDArray[np.float64]

    def bound(self, V: NDArray[np.float64], rho: float, c0: NDArray[np.float64],
              kappa: NDArray[np.float64], c2: float) -> NDArray[np.float64]:
        """Per ``a_2``: the bound on ``p_{a_2}`` over ``conv(V)`` (before the shared margins)."""
        m1 = V.shape[1]
        sig_r = float(V[:, self.N].sum(axis=1).max()) * (1 + 2 * m1 * EPS) + 2 * m1 * EPS
        tau_r = 2 * sig_r + self.zeta
        a = -(self.muF + 2 * kappa * rho)
        t_f = rho + tau_r                                      # |delta_F| <= rho + tau
        with np.errstate(divide="ignore", invalid="ignore"):
            beta = np.where(a > 0, c2 * c2 / np.where(a > 0, a, 1.0), 0.0) + c2 + 2 * kappa * rho
        lin_f = np.where(a > 0, 0.0, -a * t_f * t_f)           # a <= 0: mu_F t^2 + cubic share
        cross = np.where(a > 0, 0.0, 2 * c2 * t_f)             # ... and the cross term, per tau

        def h(sig: float) -> NDArray[np.float64]:
            tau = 2 * sig + self.zeta
            return -self.gamma * sig + beta * tau * tau + cross * tau

        base = c0 + self.gF * t_f + self.c1inf * self.zeta + np.abs(self.cbar) * self.zeta + lin_f
        out: NDArray[np.float64] = base + np.maximum(h(0.0), h(sig_r))
        return out


def _face(x: NDArray[np.float64], c1: NDArray[np.float64], C2s: list[NDArray[np.float64]],
          offset: float) -> _Face | None:
    """The face data of :class:`_Face` at ``x`` (None when ``x`` is interior or ``|S| = 0``)."""
    m1 = x.size
    N = x <= _FACE
    S = np.flatnonzero(~N)
    if not N.any() or S.size == 0:
        return None
    m2 = c1.shape[0]
    PF = np.zeros((m1, S.size - 1))
    if S.size > 1:
        PF[S] = _tangent_basis(S.size)
    cbar = c1[:, S].mean(axis=1)
    gamma = (cbar[:, None] - c1[:, N]).min(axis=1) - 4 * m1 * EPS * (1 + np.abs(c1).max(axis=1))
    gF = np.sqrt(((c1 @ PF) ** 2).sum(axis=1)) * (1 + 4 * m1 * EPS) + 4 * m1 * EPS * np.abs(c1).max(axis=1)
    muF = np.full(m2, -np.inf)
    if S.size > 1:
        for a in range(m2):
            c2norm = float(np.sqrt((C2s[a] * C2s[a]).sum()))
            muF[a] = float(np.linalg.eigvalsh(PF.T @ C2s[a] @ PF).max()) + 64 * m1 * EPS * c2norm
    zeta = (2 * float(x[N].sum()) + offset * math.sqrt(m1)) * (1 + 4 * m1 * EPS) + 4 * m1 * EPS
    return _Face(N, zeta, cbar, gamma, gF, muF, np.abs(c1).max(axis=1) * (1 + 4 * EPS))


def _cubic_norm(K: NDArray[np.float64], q: NDArray[np.float64], P: NDArray[np.float64]
                ) -> tuple[float, float]:
    """A rounding-safe bound on ``|1/2 sum_b (d^T K_b d)(q_b . d)| / |d|^3`` for ``sum d = 0``.

    The tensor ``T = 1/2 sum_b K_b (x) q_b`` is projected on the tangent basis ``P`` (orthonormal up
    to ``O(eps)``, covered by the ``m^2 eps`` terms); its Frobenius norm bounds its cubic form on
    unit tangent vectors.  Returns ``(kappa, ||T||_F)``: the caller covers the offset ``n`` of
    ``delta`` from the plane with the absolute margin ``16 ||T||_F |n|`` (``|delta| <= 2``).
    """
    T = 0.5 * np.einsum("bij,kb->ijk", K, q)
    Tp = np.einsum("ijk,ia,jc,kd->acd", T, P, P, P)
    full = float(np.sqrt((T * T).sum()))
    m = K.shape[1]
    kappa = float(np.sqrt((Tp * Tp).sum())) * (1 + 16 * m**2 * EPS) + 64 * m**2 * EPS * full
    return kappa, full * (1 + 4 * m**3 * EPS)


def _tangent_basis(m: int) -> NDArray[np.float64]:
    """An orthonormal basis of ``{d : sum d = 0}`` (columns), from a Householder reflection."""
    u = np.full(m, 1.0 / math.sqrt(m))
    u[0] -= 1.0
    H = np.eye(m) - 2.0 * np.outer(u, u) / float(u @ u)
    return H[:, 1:]


def local_bound(Q: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64],
                lam: NDArray[np.float64]) -> LocalBound | None:
    """The local bound around ``x`` on the normalized stage ``Q`` (shape ``(m_1, m_2, B)``).

    ``y`` and ``lam`` are the inner game's solution at ``x`` (the best response and the adversary's
    mix); only their supports are used.  None when the basis is not square or is ill conditioned
    (degenerate optima: the search then relies on the vertex game alone).
    """
    m1, m2, B = Q.shape
    S = np.flatnonzero(y > _SUPPORT)
    T = np.flatnonzero(lam > _SUPPORT)
    nS, nT = S.size, T.size
    if nS != nT or nS == 0:
        return None
    A = Q[:, S][:, :, T]                                       # (m1, nS, nT): dM/dx_i
    M = np.zeros((nS + 1, nT + 1))
    M[:nS, :nT] = np.einsum("i,ist->st", x, A)
    M[:nS, nT] = -1.0
    M[nS, :nT] = 1.0
    e = np.zeros(nT + 1)
    e[nT] = 1.0
    try:
        z = np.asarray(np.linalg.solve(M, e), dtype=np.float64)
    except np.linalg.LinAlgError:
        return None
    # an ill-conditioned basis shows in the size of the solution (its entries are O(1) otherwise)
    if not np.isfinite(z).all() or float(np.abs(z).max()) > _MAX_CONDITION or (z[:nT] <= 0).any():
        return None

    def dM(i: int, v: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.zeros(nS + 1)
        out[:nS] = A[i] @ v[:nT]
        return out

    Z1 = -np.asarray(np.linalg.solve(M, np.stack([dM(i, z) for i in range(m1)], axis=1)), dtype=np.float64)
    rhs = np.stack([dM(i, Z1[:, k]) + dM(k, Z1[:, i]) for i in range(m1) for k in range(m1)], axis=1)
    Z2 = -np.linalg.solve(M, rhs).reshape(nT + 1, m1, m1)
    lam_c = np.zeros(B)
    lam_c[T] = z[:nT]
    L = np.zeros((B, m1))
    L[T] = Z1[:nT]
    K = np.zeros((B, m1, m1))
    K[T] = 0.5 * (Z2[:nT] + Z2[:nT].transpose(0, 2, 1))
    ell0 = np.einsum("a,acb->cb", x, Q)                        # (m2, B): x^T Q_b, per a2
    c0 = ell0 @ lam_c
    c1 = np.einsum("acb,b->ca", Q, lam_c) + ell0 @ L           # (m2, m1)
    P = _tangent_basis(m1)
    mu = np.empty(m2)
    kappa = np.empty(m2)
    c2max = 0.0
    t3max = 0.0
    C2s = []
    for a in range(m2):
        q = Q[:, a, :]                                         # (m1, B): q_b = q[:, b]
        C2 = L.T @ q.T                                         # sum_b L_b q_b^T
        C2 = 0.5 * (C2 + C2.T) + 0.5 * np.einsum("b,bik->ik", ell0[a], K)
        C2s.append(C2)
        c2norm = float(np.sqrt((C2 * C2).sum()))
        c2max = max(c2max, c2norm * (1 + 4 * m1 * EPS))
        top = float(np.linalg.eigvalsh(P.T @ C2 @ P).max()) if m1 > 1 else 0.0
        mu[a] = top + 64 * m1 * EPS * c2norm
        kappa[a], tfull = _cubic_norm(K, q, P)
        t3max = max(t3max, tfull)
    # coefficient rounding (at most 13 gamma_{2 m1 + B} scale for |delta|_1 <= 3), and the float
    # vertex offsets and their products with c_1 (a few m1 eps |c_1| each)
    scale = 1.0 + float(np.abs(lam_c).sum() + np.abs(L).sum() + np.abs(K).sum())
    margin = 256 * (2 * m1 + B + 4) * EPS * scale + 16 * m1 * EPS * (1.0 + float(np.abs(c1).max()))
    # the centre's distance to the plane sum x = 1 (points of the simplex are on it exactly)
    offset = (abs(1.0 - float(x.sum())) + 2 * m1 * EPS) / math.sqrt(m1) * (1 + 4 * EPS)
    margin += 16 * t3max * (offset + EPS)   # the cubic term's share of the offset from the plane
    return LocalBound(x.copy(), lam_c, L, K, c0, c1, mu, kappa, margin, offset, c2max,
                      _face(x, c1, C2s, offset))
