"""Exact re-checks of the premises the local bounds rest on (issue 22, mutation adequacy).

The bounds are only as good as a few stored numbers: ``mu`` must be at least the largest eigenvalue
of the quadratic form ``C_2`` on the (face's) tangent space, and the two-member face refinement's
``gamma`` at most the rate at which ``f`` falls off the face.  Here ``C_2`` is rebuilt in exact
rationals from the stored multipliers (``lambda*``, ``L``, ``K``: the polynomial is *defined* by
them) and the exact payoffs and centre, and its Rayleigh quotient at a rational tangent vector is a
lower bound on its largest eigenvalue (Courant-Fischer), so ``mu`` below it is wrong for a reason
that does not depend on the code's own eigensolver.  The face stage is built on paper: its value
off the face is linear with a known rate.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from local_press import dyadic, exact_inner_lower, inner_value, tied_stage

from teamgames.decentralized.local import multi_local_bound
from teamgames.decentralized.two_member.local import local_bound

Mat = list[list[Fraction]]


def _fr(a: np.ndarray) -> np.ndarray:
    return np.vectorize(lambda v: Fraction(float(v)), otypes=[object])(np.asarray(a))


def _contract(Q: np.ndarray, xs: list[np.ndarray], keep: tuple[int, ...], b: int) -> np.ndarray:
    """``Q(., b)`` contracted exactly with ``x*_k`` for the members ``k`` not in ``keep`` (an object
    array over the kept members' actions)."""
    dims = Q.shape[:-1]
    out = np.zeros(tuple(dims[i] for i in keep), dtype=object)
    out[...] = Fraction(0)
    for prof in itertools.product(*(range(d) for d in dims)):
        w = Fraction(float(Q[prof + (b,)]))
        for k, a in enumerate(prof):
            if k not in keep:
                w *= xs[k][a]
        out[tuple(prof[i] for i in keep)] += w
    return out


def _rayleigh(C: np.ndarray, v: np.ndarray) -> Fraction:
    return (v @ C @ v) / (v @ v)


def _exact_tangent(v: np.ndarray, blocks: list[np.ndarray]) -> np.ndarray:
    """``v`` rounded to rationals and projected exactly on ``{sum of each block = 0}`` (support only)."""
    out = np.array([Fraction(0)] * v.size, dtype=object)
    for idx in blocks:
        w = [Fraction(float(v[i])) for i in idx]
        mean = sum(w, Fraction(0)) / len(w)
        for i, wi in zip(idx, w, strict=True):
            out[i] = wi - mean
    return out


def _multi_c2(Q: np.ndarray, xs_f: list[np.ndarray], lb) -> np.ndarray:
    """``C_2 = H_0 + (1 - theta) sym(L^T J^T)`` exactly, from the stored ``lambda*`` and ``L``."""
    xs = [[Fraction(float(v)) for v in x] for x in xs_f]
    dims = Q.shape[:-1]
    T, N, off = len(dims), lb.centre.size, lb.offsets
    g = [_contract(Q, xs, (), b)[()] for b in range(Q.shape[-1])]
    fmin = min(g)
    cols = [b for b in range(Q.shape[-1]) if float(g[b]) <= float(fmin) + 1e-10]
    assert len(cols) == lb.lam.size
    lam, L = _fr(lb.lam), _fr(lb.L)
    J = np.zeros((N, len(cols)), dtype=object)
    H = np.zeros((N, N), dtype=object)
    J[...] = Fraction(0)
    H[...] = Fraction(0)
    for k, b in enumerate(cols):
        for i in range(T):
            J[off[i]:off[i + 1], k] = _contract(Q, xs, (i,), b)
        for i, j in itertools.combinations(range(T), 2):
            W = _contract(Q, xs, (i, j), b) * lam[k] / 2
            H[off[i]:off[i + 1], off[j]:off[j + 1]] += W
            H[off[j]:off[j + 1], off[i]:off[i + 1]] += W.T
    S = L.T @ J.T
    theta = Fraction(lb.split)
    return H + (1 - theta) * (S + S.T) / 2


_STAGES = [((2, 2), 3, False), pytest.param((2, 3), 3, True, marks=pytest.mark.slow), ((3, 3), 3, False),
           pytest.param((2, 2, 2), 3, False, marks=pytest.mark.slow)]


@pytest.mark.parametrize("dims,B,face", _STAGES)
def test_multi_member_mu_is_above_the_exact_rayleigh_quotient_of_c2(dims, B, face):
    """``mu`` against the exact Rayleigh quotient of ``C_2`` at the top eigenvector of its float
    copy on the face's tangent space (catches any ``mu`` a hair below the eigenvalue)."""
    rng = np.random.default_rng(11 * sum(dims) + B)
    built = 0
    for _ in range(8):
        Q, xs = tied_stage(rng, dims, B, face=face)
        lb = multi_local_bound(Q, xs)
        if lb is None or not lb.face_dim:
            continue
        built += 1
        C = _multi_c2(Q, xs, lb)
        support = ~lb.off_support
        blocks = [np.flatnonzero(support[o:p]) + o for o, p in zip(lb.offsets[:-1], lb.offsets[1:], strict=True)]
        blocks = [b for b in blocks if b.size > 1]
        # the float eigenvector of C_2 restricted to the face's tangent space
        Uf = np.zeros((lb.centre.size, sum(b.size - 1 for b in blocks)))
        col = 0
        for idx in blocks:
            u, _, _ = np.linalg.svd(np.eye(idx.size) - 1.0 / idx.size)
            Uf[idx, col:col + idx.size - 1] = u[:, : idx.size - 1]
            col += idx.size - 1
        Cf = np.array(C, dtype=np.float64)
        w, V = np.linalg.eigh(Uf.T @ Cf @ Uf)
        v = _exact_tangent(Uf @ V[:, -1], blocks)
        assert Fraction(lb.mu) >= _rayleigh(C, v)
        if built == 2:
            break
    assert built >= 1


# ---------------------------------------------------------------- two members


def _two_c2(Q: np.ndarray, cert) -> list[np.ndarray]:
    """Per ``a_2``: ``C_2 = sym(L^T q^T) + 1/2 sum_b (x*^T Q_b)_{a_2} K_b`` exactly."""
    m1, m2, B = Q.shape
    x = _fr(cert.centre)
    L, K, Qf = _fr(cert.L), _fr(cert.K), _fr(Q)
    out = []
    for a in range(m2):
        q = Qf[:, a, :]
        ell = x @ q
        C = L.T @ q.T
        C = (C + C.T) / 2
        for b in range(B):
            C = C + K[b] * ell[b] / 2
        out.append(C)
    return out


def _two_member_stages():
    gen = np.random.default_rng(17)
    out = [gen.uniform(size=(m1, m2, B)) for m1, m2, B in ((2, 2, 2), (3, 3, 3), (3, 2, 2), (4, 3, 3))]
    return out


@pytest.mark.parametrize("k", range(4))
def test_two_member_mu_is_above_the_exact_rayleigh_quotient_of_c2(k):
    Q = _two_member_stages()[k]
    rng = np.random.default_rng(k)
    built = 0
    for _ in range(6):
        x = dyadic(rng.dirichlet(np.ones(Q.shape[0])))
        _, y, lam = inner_value(Q, x)
        cert = local_bound(Q, x, y, lam)
        if cert is None:
            continue
        built += 1
        m1 = Q.shape[0]
        u, _, _ = np.linalg.svd(np.eye(m1) - 1.0 / m1)
        P = u[:, : m1 - 1]
        for a, C in enumerate(_two_c2(Q, cert)):
            w, V = np.linalg.eigh(P.T @ np.array(C, dtype=np.float64) @ P)
            v = _exact_tangent(P @ V[:, -1], [np.arange(m1)])
            assert Fraction(float(cert.mu[a])) >= _rayleigh(C, v)
    assert built >= 2


def _face_stage() -> np.ndarray:
    """Agreement of two members with two actions (payoff 1 when both play the adversary's action),
    plus a third action of member 0 that pays 1/8 whatever happens."""
    Q = np.zeros((3, 2, 2))
    for b in range(2):
        Q[b, b, b] = 1.0
    Q[2] = 0.125
    return Q


@pytest.mark.parametrize("sigma", [2.0**-12, 2.0**-9, 2.0**-6])
def test_two_member_face_bound_off_the_face_is_at_least_the_closed_form(sigma):
    """At ``x = ((1 - s)/2, (1 - s)/2, s)`` member 1 faces ``diag((1 - s)/2) + s/8``: its value is
    ``(1 - s)/4 + s/8 = 1/4 - s/8`` (a 2 x 2 game with equal diagonal entries d and off-diagonal o
    has value ``(d + o)/2``); the optimum ``x* = (1/2, 1/2, 0)`` lies on a face, from which ``f``
    falls at the rate 1/8.  The face refinement must not claim a faster fall."""
    Q = _face_stage()
    centre = np.array([0.5, 0.5, 0.0])
    _, y, lam = inner_value(Q, centre)
    cert = local_bound(Q, centre, y, lam)
    assert cert is not None and cert.face is not None
    x = np.array([(1 - sigma) / 2, (1 - sigma) / 2, sigma])
    assert sum(Fraction(v) for v in x) == 1
    value = Fraction(1, 4) - Fraction(sigma) / 8
    assert abs(inner_value(Q, x)[0] - float(value)) <= 1e-12      # the closed form, by SciPy's LP
    assert cert.bound(x[None]) >= value
    assert cert.bound(centre[None]) >= Fraction(1, 4)


def test_two_member_bound_at_the_centre_of_a_weakly_coupled_stage_is_at_least_f():
    """Payoffs that depend on member 0 only by 1/64 keep the multipliers' derivatives small, so the
    coefficient margin is a few 1e-13: the one-point box at the centre must still be bounded at or
    above the exact ``f`` (a shift of ``c0`` by 1e-12 shows)."""
    rng = np.random.default_rng(23)
    built = 0
    for _ in range(6):
        base = rng.uniform(size=(1, 2, 2))
        Q = base + rng.uniform(size=(2, 2, 2)) / 64
        Q = (Q - Q.min()) / (Q.max() - Q.min())
        x = dyadic(rng.dirichlet(np.ones(2)))
        _, y, lam = inner_value(Q, x)
        cert = local_bound(Q, x, y, lam)
        if cert is None:
            continue
        built += 1
        assert cert.bound(x[None]) >= exact_inner_lower(Q, x)
    assert built >= 2


# ---------------------------------------------------------------- the coefficient margin

_U = Fraction(1, 2**53)


def _gamma(n: int) -> Fraction:
    """Higham's ``gamma_n = n u / (1 - n u)`` (2002, Lemma 3.1), ``u = 2^-53``."""
    return n * _U / (1 - n * _U)


def _weakly_coupled(rng: np.random.Generator, dims: tuple[int, int], B: int) -> tuple[np.ndarray, list]:
    """Payoffs ``u_b(a_1) + v_b(a_2)`` in thirds plus a pair term of size 1e-2, tied at a dyadic
    profile and normalized to [0, 1]: the pair terms ``H_0`` are small, so the gain ``c`` and the
    multipliers' slopes ``L`` are small and the margin's other shares (the centre's normal part)
    are far below the coefficients' own rounding."""
    m1, m2 = dims
    Q = (rng.integers(1, 30, size=(m1, 1, B)) + rng.integers(1, 30, size=(1, m2, B))) / 3.0
    Q = Q + 1e-2 * rng.uniform(size=Q.shape)
    xs = [dyadic(rng.dirichlet(np.full(m, 4.0))) for m in dims]
    g = np.einsum("a,b,abc->c", xs[0], xs[1], Q)
    Q = Q + (g.min() - g)
    Q = (Q - Q.min()) / (Q.max() - Q.min())
    return Q, xs


@pytest.mark.parametrize("dims,B", [((2, 2), 3)] + [pytest.param(*d, marks=pytest.mark.slow)
                                                  for d in (((2, 3), 4), ((3, 3), 5))])
def test_multi_member_margin_covers_the_a_priori_rounding_of_c1(dims, B):
    """The bound adds the float ``c_1 . delta`` where the polynomial has the exact ``c_1``
    (``J lambda* + L^T g`` from the stored ``lambda*``, ``L`` and the exact data).  The float
    formula rounds each entry by at most ``gamma_{m_2 + A + 1} (|J| lambda*)_r +
    gamma_{m_1 + m_2 + A + 1} (|L|^T g)_r`` (a sum of ``m_k`` products per contraction, ``A`` per
    product with the multipliers, one addition; Higham 2002, section 3.1), and ``|delta_i|_1 <= 2``
    on each simplex, so the coefficient margin must be at least ``2 sum_i max_{r in i} eps_r``
    whatever the actual rounding (here far smaller).  The exact error is checked against the
    a-priori bound too (the derivation's own sanity)."""
    rng = np.random.default_rng(7 * sum(dims) + B)
    built = 0
    for _ in range(3):
        Q, xs_f = _weakly_coupled(rng, dims, B)
        lb = multi_local_bound(Q, xs_f)
        if lb is None:
            continue
        built += 1
        xs = [[Fraction(float(v)) for v in x] for x in xs_f]
        g = [_contract(Q, xs, (), b)[()] for b in range(B)]
        cols = [b for b in range(B) if float(g[b]) <= float(min(g)) + 1e-10]
        A, off, D = len(cols), lb.offsets, sum(dims)
        assert A == lb.lam.size
        lam, L = _fr(lb.lam), _fr(lb.L)
        J = np.zeros((lb.centre.size, A), dtype=object)
        for k, b in enumerate(cols):
            for i in range(2):
                J[off[i]:off[i + 1], k] = _contract(Q, xs, (i,), b)
        gc = np.array([g[b] for b in cols], dtype=object)
        c1 = J @ lam + L.T @ gc
        absL = np.vectorize(abs, otypes=[object])(L)
        err = np.concatenate([_gamma(dims[1 - i] + A + 1) * (J[off[i]:off[i + 1]] @ lam) for i in range(2)])
        err = err + _gamma(D + A + 1) * (absL.T @ gc)
        assert all(abs(Fraction(float(a)) - b) <= e for a, b, e in zip(lb.c1, c1, err, strict=True))
        need = 2 * sum(max(err[off[i]:off[i + 1]]) for i in range(2))
        assert Fraction(lb.margin) >= need
    assert built >= 2


def _exact_c1(Q: np.ndarray, cert) -> np.ndarray:
    """``c_1[a_2, i] = sum_b lambda*_b Q_b[i, a_2] + sum_b (x*^T Q_b)_{a_2} L_b[i]`` exactly, from the
    stored ``lambda*`` and ``L``."""
    x, lam, L, Qf = _fr(cert.centre), _fr(cert.lam), _fr(cert.L), _fr(Q)
    ell = np.einsum("a,acb->cb", x, Qf)                      # (m2, B)
    return np.einsum("acb,b->ca", Qf, lam) + ell @ L


@pytest.mark.parametrize("k", [0] + [pytest.param(k, marks=pytest.mark.slow) for k in (1, 2)])
def test_two_member_face_rate_is_at_most_the_exact_rate_off_the_face(k):
    """The face refinement rests on ``c_1 . delta_perp <= -gamma sigma + (terms in zeta)``, i.e.
    ``gamma <= min_{i in N} (mean_S c_1 - c_1(i))`` for the exact ``c_1`` of the polynomial (from
    the stored multipliers): ``gamma`` above the exact rate claims that ``p`` falls faster off the
    face than it does.  Checked on the face stage of :func:`_face_stage` (the closed-form rate of
    ``f`` is 1/8) and on random stages whose third action is dominated at the face's optimum."""
    if k == 0:
        Q, centre = _face_stage(), np.array([0.5, 0.5, 0.0])
    else:
        rng = np.random.default_rng(40 + k)
        for _ in range(20):
            Q = rng.uniform(size=(3, 2, 2))
            Q[2] *= 0.5
            grid = [dyadic(np.array([t, 1 - t, 0.0])) for t in np.linspace(0.02, 0.98, 49)]
            centre = max(grid, key=lambda x: inner_value(Q, x)[0])
            _, y, lam = inner_value(Q, centre)
            cert = local_bound(Q, centre, y, lam)
            if cert is not None and cert.face is not None and (cert.face.gamma > 1e-3).all():
                break
        else:
            pytest.fail("no stage with a face and a positive rate in 20 draws")
    _, y, lam = inner_value(Q, centre)
    cert = local_bound(Q, centre, y, lam)
    assert cert is not None and cert.face is not None
    c1 = _exact_c1(Q, cert)
    N, S = cert.face.N, ~cert.face.N
    for a in range(Q.shape[1]):
        cbar = sum(c1[a, S], Fraction(0)) / int(S.sum())
        rate = min(cbar - c1[a, i] for i in np.flatnonzero(N))
        assert Fraction(float(cert.face.gamma[a])) <= rate
        assert k > 0 or rate > 0                               # the paper stage falls off its face
