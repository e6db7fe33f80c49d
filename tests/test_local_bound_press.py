"""Checks that press on the local bounds (issue 22): the bound of the one-point box at the centre
against the exact ``f(x*)`` (catches any shift of ``c0``), local maximizations of ``f - bound``
(Nelder-Mead on one-point boxes, SLSQP on boxes), the two audit stages where the bounds are tight,
and a face stage whose centre puts mass 2^-31 on its unplayed coordinate.

Every reference value is computed independently of the bound: ``f`` exactly in rationals at exact
points (multi-member), or by SciPy's LP made exact on its basis (two members); the bounds must
dominate it with no tolerance other than that of the float evaluation of ``f``.
"""

from __future__ import annotations

import functools
from fractions import Fraction

import numpy as np
import pytest
from local_press import (
    dyadic,
    exact_f,
    exact_inner_lower,
    inner_value,
    maximize_excess,
    maximize_on_box,
    read_case,
    tangent_basis,
    tied_stage,
)
from scipy.optimize import minimize

from teamgames.decentralized.local import multi_local_bound
from teamgames.decentralized.payoff import payoff_vector
from teamgames.decentralized.two_member.local import local_bound
from teamgames.matrix_game import solve_matrix_game

_MULTI = [((2, 2), 3), ((2, 3), 4), ((3, 3), 3), ((2, 2, 2), 3), ((3, 2, 2), 4)]


@functools.cache
def _multi_cases(dims, B, face, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        Q, xs = tied_stage(rng, dims, B, face=face)
        lb = multi_local_bound(Q, xs)
        if lb is not None:
            out.append((Q, xs, lb))
    return out


def _agreement(m: int, T: int, noise: float, seed: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Agreement of T members (plus noise): uniform play is the optimum of the noiseless stage;
    the centre is the uniform profile (dyadic for m = 2, 4)."""
    Q = np.random.default_rng(seed).uniform(0, noise, size=(m,) * (T + 1))
    for a in range(m):
        Q[(a,) * (T + 1)] += 1.0
    Q /= Q.max()
    return Q, [np.full(m, 1.0 / m)] * T


@pytest.mark.parametrize("dims,B", _MULTI[:3] + [pytest.param(*d, marks=pytest.mark.slow) for d in _MULTI[3:]])
@pytest.mark.parametrize("face", [False, True])
def test_multi_member_bound_at_the_centre_is_at_least_f(dims, B, face):
    cases = _multi_cases(dims, B, face, 5, 3 * sum(dims) + B)
    assert len(cases) >= 1
    for Q, xs, lb in cases:
        assert lb.bound(xs, xs) >= exact_f(Q, xs)


@pytest.mark.parametrize("m,T", [(2, 2), (4, 2), (2, 3)])
def test_multi_member_bound_at_the_agreement_optimum_is_at_least_its_value(m, T):
    Q, xs = _agreement(m, T, 0.0, 0)
    lb = multi_local_bound(Q, xs)
    assert lb is not None and lb.bound(xs, xs) >= exact_f(Q, xs) == Fraction(1, m**T)


def _tangent_point(centre: list[np.ndarray], z: np.ndarray) -> list[np.ndarray] | None:
    out, k = [], 0
    for c in centre:
        U = tangent_basis(c.size)
        x = c + U @ z[k:k + c.size - 1]
        k += c.size - 1
        if x.min() < 0:
            return None
        out.append(x)
    return out


@pytest.mark.parametrize("dims,B", [_MULTI[0]] + [pytest.param(*d, marks=pytest.mark.slow) for d in _MULTI[1:]])
@pytest.mark.parametrize("face", [False, True])
def test_multi_member_bound_dominates_f_at_its_local_maxima(dims, B, face):
    """Nelder-Mead maximizes ``f(x) - bound({x})`` around the centre, from many seeded starts."""
    rng = np.random.default_rng(5 * sum(dims) + B + face)
    cases = list(_multi_cases(dims, B, face, 5, 3 * sum(dims) + B))[:2]
    cases.append((*_agreement(2, len(dims), 0.05, 1), None))
    n = sum(dims) - len(dims)
    for Q, xs, lb in cases:
        lb = lb or multi_local_bound(Q, xs)
        if lb is None:
            continue

        def excess(z, Q=Q, xs=xs, lb=lb):
            x = _tangent_point(xs, z)
            if x is None:
                return -np.inf
            b = lb.bound(x, x)
            return float(payoff_vector(Q, x).min()) - b if np.isfinite(b) else -np.inf

        assert maximize_excess(excess, n, rng) <= 1e-15


@pytest.mark.slow
@pytest.mark.parametrize("dims,B", _MULTI[:3])
def test_multi_member_bound_dominates_the_maximum_of_f_on_boxes(dims, B):
    """SLSQP maximizes ``f`` over boxes near the centre: the box's bound must be above it."""
    rng = np.random.default_rng(sum(dims) + 7 * B)
    for Q, xs, lb in _multi_cases(dims, B, False, 5, 3 * sum(dims) + B)[:2]:
        for r in (1e-3, 1e-2, 0.1):
            shift = [rng.uniform(-r, r, size=c.size) for c in xs]
            lows = [np.clip(c + s - r, 0, 1) for c, s in zip(xs, shift, strict=True)]
            ups = [np.clip(c + s + r, 0, 1) for c, s in zip(xs, shift, strict=True)]
            assert maximize_on_box(Q, lows, ups, rng, starts=4) <= lb.bound(lows, ups) + 1e-15


def test_kappa_case_regression():
    """The audit stage where halving or quartering kappa, or doubling mu, puts the bound below f
    (0.29564907738 against 0.29564907839); today it is 0.29564909052."""
    case = read_case("kappa_case.json")
    Q = case["Q"]
    centre = [np.array(x) for x in case["centre"]]
    point = [np.array(x) for x in case["point"]]
    lb = multi_local_bound(Q, centre)
    assert lb is not None
    assert lb.bound(point, point) >= exact_f(Q, point)


# ---------------------------------------------------------------- two members


def _two_member_case(Q: np.ndarray, x: np.ndarray):
    _, y, lam = inner_value(Q, x)
    return local_bound(Q, x, y, lam)


def _two_member_stages():
    gen = np.random.default_rng(3)
    out = []
    for m1, m2, B, noise in ((2, 2, 2, None), (2, 3, 3, None), (3, 3, 3, 0.1), (3, 4, 3, None), (2, 3, 2, None)):
        if noise is None:
            Q = gen.uniform(size=(m1, m2, B))
        else:
            Q = gen.uniform(0, noise, size=(m1, m2, B))
            for b in range(B):
                Q[b, b, b] += 1.0
            Q /= Q.max()
        out.append(Q)
    return out


def _optimum(Q: np.ndarray) -> np.ndarray:
    """Member 0's optimum by a fine grid and Nelder-Mead on ``f`` (SciPy's LP inside): an
    independent estimate, made dyadic so that it sums to 1 exactly."""
    from scipy.optimize import minimize

    m1 = Q.shape[0]
    U = tangent_basis(m1)
    c = np.full(m1, 1.0 / m1)

    def neg(z):
        x = c + U @ z
        return 1.0 if x.min() < 0 else -inner_value(Q, x)[0]

    best = min((minimize(neg, z0, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14})
                for z0 in np.random.default_rng(0).normal(scale=0.2, size=(3, m1 - 1))),
               key=lambda r: r.fun)
    return dyadic(np.clip(c + U @ best.x, 0, None))


@pytest.mark.parametrize("k", [0] + [pytest.param(k, marks=pytest.mark.slow) for k in range(1, 5)])
def test_two_member_bound_at_the_centre_is_at_least_f(k):
    Q = _two_member_stages()[k]
    centres = [_optimum(Q), dyadic(np.random.default_rng(k).dirichlet(np.ones(Q.shape[0])))]
    built = 0
    for x in centres:
        cert = _two_member_case(Q, x)
        if cert is None:
            continue
        built += 1
        assert cert.bound(x[None]) >= exact_inner_lower(Q, x)
    assert built >= 1


@pytest.mark.slow
@pytest.mark.parametrize("k", range(5))
def test_two_member_bound_dominates_f_at_its_local_maxima(k):
    """Nelder-Mead maximizes ``f(x) - bound({x})`` (``f`` by SciPy's LP) around the centre; the
    largest excess found is then re-checked with the exact lower value of ``f``."""
    Q = _two_member_stages()[k]
    x0 = _optimum(Q)
    cert = _two_member_case(Q, x0)
    if cert is None:
        pytest.skip("degenerate basis at the optimum: no local bound is built")
    m1 = Q.shape[0]
    U = tangent_basis(m1)
    rng = np.random.default_rng(k)
    found = {}

    def excess(z):
        x = x0 + U @ z
        if x.min() < 0:
            return -np.inf
        b = cert.bound(x[None])
        if not np.isfinite(b):
            return -np.inf
        e = inner_value(Q, x)[0] - b
        if e > found.get("e", -np.inf):
            found.update(e=e, x=x)
        return e

    assert maximize_excess(excess, m1 - 1, rng, radii=(1e-3, 1e-2, 0.05)) <= 1e-12
    if "x" in found:
        x = dyadic(found["x"])
        b = cert.bound(x[None])
        assert not np.isfinite(b) or b >= exact_inner_lower(Q, x)


def test_tm_case1_regression():
    """The audit stage where halving kappa breaks the two-member bound by 8e-8 (quartering, 5.6e-3)."""
    case = read_case("tm_case1.json")
    Q = case["Q"]
    centre, point = np.array(case["centre"]), np.array(case["point"])
    mg = solve_matrix_game(np.einsum("a,abc->bc", centre, Q))
    cert = local_bound(Q, centre, mg.team, mg.adversary)
    assert cert is not None
    assert sum(Fraction(float(v)) for v in point) == 1
    assert cert.bound(point[None]) >= exact_inner_lower(Q, point)


def test_multi_member_face_stage_with_a_large_charge():
    """Both members leave their last action out up to a mass of 2^-31 (about 4.7e-10, so the centre
    lies on a face within 1e-9): points that move that mass onto the support leave the face by
    ``|e| ~ 1e-9``, which the bound must charge (``|delta_a| <= x_a + x*_a``).  Nelder-Mead
    maximizes ``f - bound`` over such points (the support coordinates free), on the stages of a
    seeded search whose bound has the largest face charge ``||C_2||``."""
    rng = np.random.default_rng(29)
    cases = []
    for _ in range(12):
        Q = rng.uniform(0.2, 0.8, size=(3, 3, 3))
        xs = [rng.dirichlet(np.full(3, 4.0)) for _ in range(2)]
        for x in xs:
            x[:2] *= (1 - 2.0**-31) / x[:2].sum()
            x[2] = 2.0**-31
        xs = [dyadic(x) for x in xs]
        g = payoff_vector(Q, xs)
        Q = (Q + (g.min() - g))
        Q = (Q - Q.min()) / (Q.max() - Q.min())
        lb = multi_local_bound(Q, xs)
        if lb is not None and lb.off_support.sum() == 2:
            cases.append((lb.c2norm, Q, xs, lb))
    assert cases
    _, Q, xs, lb = max(cases, key=lambda c: c[0])
    assert lb.bound(xs, xs) >= exact_f(Q, xs)

    def excess(z):
        pts = []
        for i, x in enumerate(xs):
            v = np.array([x[0] + x[2] + z[i], x[1] - z[i], 0.0])
            if v.min() < 0:
                return -np.inf
            pts.append(v)
        b = lb.bound(pts, pts)
        return float(payoff_vector(Q, pts).min()) - b if np.isfinite(b) else -np.inf

    assert maximize_excess(excess, 2, rng, radii=(1e-5, 1e-4, 1e-3, 1e-2), starts=3) <= 1e-15


def _face_fix_stage() -> tuple[np.ndarray, list[np.ndarray]]:
    """Member 0 plays ``(1/2, 1/2 - eta, eta)`` (``eta = 2^-30``, below the support threshold 1e-9),
    member 1 ``(1/2, 1/2)``; ``Q_0 = 1/2 + P`` with ``P = h [[1, -1], [-1, 1]]`` on the support
    (``h = 2^-22``) and ``P(2, .) = (w, -w)`` (``w = 15/32``), ``Q_1 = Q_0 - d(a_0) - k(a_1)`` with
    ``d = (7/16, -7/16, 0)`` and ``k = (2^-7, -2^-7) - (7/16) eta``: every entry is a dyadic float
    and the two adversary actions tie exactly at the centre (``d . x_0 + k . x_1 = 0``)."""
    eta, h, w, dd, k = 2.0**-30, 2.0**-22, 15 / 32, 7 / 16, 2.0**-7
    P = np.zeros((3, 2))
    P[:2, :2] = h * np.array([[1, -1], [-1, 1]])
    P[2] = (w, -w)
    Q0 = 0.5 + P
    D = np.array([dd, -dd, 0.0])[:, None] + np.array([k - dd * eta, -k - dd * eta])[None, :]
    return np.stack([Q0, Q0 - D], axis=-1), [np.array([0.5, 0.5 - eta, eta]), np.array([0.5, 0.5])]


def test_multi_member_face_charge_pins_the_centre_mass_on_unplayed_actions():
    """The stage where the face charge must count the centre's own mass on the unplayed action
    (``|delta_a| <= x_a + x*_a``, commit 0cd1af3; the old charge, ``beta`` times the normal slack
    only, leaves the bound 5.9e-12 below the exact ``f`` here).

    Derivation.  ``g_0 - g_1 = d . x_0 + k . x_1`` is affine, so on the plane ``d . x_0 + k . x_1
    = 0`` both actions pay the same, ``f = g_0`` there, and ``lambda(x) = lambda*`` (``L delta``
    is a multiple of ``d . delta_0 + k . delta_1``).  The points ``x_0 = (1/2 + eta/2 + s_0,
    1/2 - eta/2 - s_0, 0)``, ``x_1 = (1/2 + s_1, 1/2 - s_1)`` with ``s_0 = -(k / d) s_1`` lie on it
    and empty the unplayed action: ``delta = t + e`` with ``t`` on the face and ``e`` the mass
    ``eta`` moved onto the support.  The pair term of ``f`` along them is ``delta_0^T P delta_1 =
    -4 h (k / d) s_1^2 - 2 eta w s_1``: the face's curvature is tiny (``mu ~ -7e-10``), so for
    ``s_1 ~ -1e-2`` the cross term ``2 eta w |s_1|`` between ``t`` and ``e`` (about 1e-11) is what
    the face charge has to pay, and the coefficient margin (8.4e-13) cannot.  Nelder-Mead
    maximizes ``f - bound`` over the face's two directions from the best point of a scan of that
    path; the maximizer is re-checked with the exact ``f``."""
    Q, xs = _face_fix_stage()
    lb = multi_local_bound(Q, xs)
    assert lb is not None and list(lb.off_support) == [False, False, True, False, False]
    assert exact_f(Q, xs) == Fraction(1, 2)
    eta, ratio = 2.0**-30, 2.0**-7 / (7 / 16)

    def point(z):
        x0 = np.array([0.5 + eta / 2 + z[0], 0.5 - eta / 2 - z[0], 0.0])
        x1 = np.array([0.5 + z[1], 0.5 - z[1]])
        return None if min(x0.min(), x1.min()) < 0 else [x0, x1]

    def excess(z):
        x = point(z)
        if x is None:
            return -np.inf
        b = lb.bound(x, x)
        return float(payoff_vector(Q, x).min()) - b if np.isfinite(b) else -np.inf

    path = [np.array([-ratio * s, s]) for s in -np.geomspace(1e-4, 0.1, 60)]
    z0 = max(path, key=excess)
    res = minimize(lambda z: -excess(z), z0, method="Nelder-Mead",
                   options={"xatol": 1e-9, "fatol": 1e-18, "maxiter": 200,
                            "initial_simplex": z0 + np.array([[0, 0], [1e-4, 0], [0, 1e-3]])})
    for z in (z0, res.x):
        x = [dyadic(v) for v in point(z)]
        assert lb.bound(x, x) >= exact_f(Q, x)
