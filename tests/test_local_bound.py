"""The local bound of :mod:`teamgames.decentralized.local`: sound on every box it is asked about,
and tight at a nondegenerate mixed optimum (where it is meant to close boxes in one test)."""

from __future__ import annotations

import numpy as np
import pytest

from teamgames.decentralized.local import IncumbentBound, multi_local_bound
from teamgames.decentralized.payoff import payoff_vector


def _tied_stage(rng: np.random.Generator, dims: tuple[int, ...], B: int, *, face: bool = False
                ) -> tuple[np.ndarray, list[np.ndarray]]:
    """Random payoffs in [0, 1] and a random interior profile at which every adversary action ties
    (a column shifted by a constant shifts its g_b by that constant): the centre is generally not
    a local maximum, so f rises in some directions and the bound's linear part is exercised."""
    Q = rng.uniform(0.2, 0.8, size=dims + (B,))
    xs = [rng.dirichlet(np.full(m, 4.0)) for m in dims]
    if face:  # the first member (almost) leaves its last action out: the centre counts as on a face
        xs[0][-1] = 5e-10          # below the support threshold, but not zero
        xs[0] /= xs[0].sum()
    g = payoff_vector(Q, xs)
    Q = Q + (g.min() - g)          # every g_b equals min g at the centre (up to rounding)
    Q = (Q - Q.min()) / (Q.max() - Q.min())
    return Q, xs


def _bounds_at_tied_stages(rng, dims, B, face, n):
    """``(Q, centre, bound)`` for those of ``n`` tied stages that admit a local bound."""
    for _ in range(n):
        Q, centre = _tied_stage(rng, dims, B, face=face)
        lb = multi_local_bound(Q, centre)
        if lb is not None:
            yield Q, centre, lb


def _points_in_box(lo: np.ndarray, up: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray | None:
    """``n`` points of ``{lo <= x <= up, sum x = 1}``: uniform points of the box moved along the
    all-ones direction, ``clip(y + t, lo, up)`` with ``t`` found by bisection (None: empty)."""
    if lo.sum() > 1 or up.sum() < 1:
        return None
    y = rng.uniform(lo, up, size=(n, lo.size))
    a = np.full((n, 1), -2.0)
    b = np.full((n, 1), 2.0)
    for _ in range(60):
        t = 0.5 * (a + b)
        over = np.clip(y + t, lo, up).sum(axis=1, keepdims=True) > 1
        b = np.where(over, t, b)
        a = np.where(over, a, t)
    x = np.clip(y + 0.5 * (a + b), lo, up)
    return x / x.sum(axis=1, keepdims=True)


def _sampled_max(Q, lows, ups, rng, n=400) -> float:
    pts = [_points_in_box(lo, up, n, rng) for lo, up in zip(lows, ups, strict=True)]
    if any(p is None for p in pts):
        return -np.inf
    best = -np.inf
    for k in range(n):
        best = max(best, float(payoff_vector(Q, [p[k] for p in pts]).min()))
    return best


@pytest.mark.parametrize("dims,B", [((2, 2), 3), ((2, 3), 5), ((3, 3), 5), ((2, 2, 2), 4),
                                    pytest.param((3, 2, 2), 5, marks=pytest.mark.slow)])  # (2, 2, 2) fast
@pytest.mark.parametrize("face", [False, True])
def test_the_bound_dominates_every_sampled_point_of_its_box(dims, B, face):
    rng = np.random.default_rng(sum(dims) * 31 + B)
    built = 0
    for Q, centre, lb in _bounds_at_tied_stages(rng, dims, B, face, 12):
        built += 1
        for r in (1e-3, 1e-2, 5e-2, 0.2):
            shift = [rng.uniform(-r, r, size=m) for m in dims]   # boxes near, not always around, x*
            lows = [np.clip(c + s - r, 0, 1) for c, s in zip(centre, shift, strict=True)]
            ups = [np.clip(c + s + r, 0, 1) for c, s in zip(centre, shift, strict=True)]
            bound = lb.bound(lows, ups)
            assert bound >= _sampled_max(Q, lows, ups, rng) - 1e-15
    assert built >= 6, "the random stages should mostly admit a local bound"


@pytest.mark.parametrize("dims,B", [((2, 2), 3), ((2, 3), 5), ((3, 3), 5), ((2, 2, 2), 4), ((3, 2, 2), 5),
                                    ((2, 2, 2, 2), 5)])
@pytest.mark.parametrize("face", [False, True])
def test_at_single_points_the_bound_dominates_the_polynomial_it_bounds(dims, B, face):
    """A box shrunk to one point ``x``: the bound must dominate ``p(x) / sum_b lambda_b(x)`` with
    ``p = sum_b lambda_b(x) g_b(x)`` and ``lambda(x) = lambda* + L (x - x*)`` computed directly from
    the stored multipliers (``p >= f``, so this is the stronger check, and it exercises every term
    of the expansion: constant, linear, quadratic and the higher forms)."""
    rng = np.random.default_rng(7 * sum(dims) + B)
    checked = 0
    for Q, centre, lb in _bounds_at_tied_stages(rng, dims, B, face, 10):
        cols = np.flatnonzero(payoff_vector(Q, centre) <= payoff_vector(Q, centre).min() + 1e-10)
        for s in (1e-3, 1e-2, 0.05, 0.1, 0.2, 0.4):
            for _ in range(20):
                u = [rng.normal(size=m) for m in dims]
                u = [v - v.mean() for v in u]
                norm = np.sqrt(sum(float(v @ v) for v in u))
                xs = [c + s * v / norm for c, v in zip(centre, u, strict=True)]
                if min(float(x.min()) for x in xs) < 0:
                    continue
                xs = [x / x.sum() for x in xs]
                delta = np.concatenate(xs) - lb.centre
                lam = lb.lam + lb.L @ delta
                bound = lb.bound(xs, xs)
                if not np.isfinite(bound):
                    assert lam.min() < 1e-9     # only where lambda may leave the simplex
                    continue
                p_raw = float(lam @ payoff_vector(Q, xs)[cols])
                p = p_raw / float(lam.sum())
                assert bound >= p - 1e-14
                if not lb.off_support.any():
                    # the expansion's own inequality: p - c0 - c1 . delta <= mu s^2 + sum_k kappa_k s^k
                    r = float(np.linalg.norm(delta))
                    h = lb.mu * r * r + sum(kap * r ** k for k, kap in enumerate(lb.kappa))
                    assert p_raw - lb.c0 - float(lb.c1 @ delta) <= h + lb.margin + 1e-15
                assert bound >= float(payoff_vector(Q, xs).min()) - 1e-14
                checked += 1
    assert checked >= 50


@pytest.mark.parametrize("m,T", [(2, 2), (3, 2), (3, 3), (4, 3), (2, 4)])
def test_the_bound_closes_a_window_around_the_agreement_optimum(m, T):
    """Agreement of T members and the adversary: uniform play is the unique optimum, with value
    m^-T (whatever the adversary plays, all T members match it with probability m^-T); the local bound must
    prove that value, to rounding, on a box of fixed size around it (which the relaxations
    cannot without splitting it to the tolerance's scale)."""
    Q = np.zeros((m,) * (T + 1))
    for a in range(m):
        Q[(a,) * (T + 1)] = 1.0
    centre = [np.full(m, 1.0 / m)] * T
    lb = multi_local_bound(Q, centre)
    assert lb is not None
    r = 0.02
    lows = [np.clip(c - r, 0, 1) for c in centre]
    ups = [np.clip(c + r, 0, 1) for c in centre]
    value = float(m) ** (-T)
    bound = lb.bound(lows, ups)
    assert value <= bound <= value + 1e-9
    rng = np.random.default_rng(m * 10 + T)
    assert _sampled_max(Q, lows, ups, rng) <= value + 1e-15


def test_no_bound_where_the_centre_is_a_strict_minimum_of_a_tied_pair():
    """Matching pennies for one member against a copy (two members, the adversary choosing which
    of two payoffs counts): at a point where p is convex along the tangent no gain makes C_2
    negative definite, and then no bound is built (the search falls back to its relaxations)."""
    Q = np.zeros((2, 2, 1))
    Q[0, 0, 0] = Q[1, 1, 0] = 1.0        # g = x1(0) x2(0) + x1(1) x2(1): a saddle at uniform
    assert multi_local_bound(Q, [np.full(2, 0.5)] * 2) is None


def test_the_incumbent_bound_rebuilds_only_when_the_incumbent_changes():
    Q = np.zeros((3, 3, 3))
    for a in range(3):
        Q[a, a, a] = 1.0
    inc = IncumbentBound(Q)
    centre = [np.full(3, 1.0 / 3)] * 2
    box = ([np.full(3, 0.3)] * 2, [np.full(3, 0.37)] * 2)
    first = inc.bound(centre, *box)
    assert inc.bound(centre, *box) == first and inc.builds == 1
    inc.bound([c.copy() for c in centre], *box)
    assert inc.builds == 2
    assert inc.bound(None, *box) == np.inf


@pytest.mark.parametrize("dims,seed", [((2, 2, 2), 0), pytest.param((3, 3, 3), 1, marks=pytest.mark.slow),
                                       ((2, 3, 3), 2)])
def test_the_search_certifies_the_same_value_with_and_without_the_local_bound(dims, seed, monkeypatch):
    """A second algorithm: the branch and bound without the local bound (relaxations only) must
    certify an interval that meets the one found with it, on agreement stages plus noise (mixed
    optima, where the local bound does the most work)."""
    from teamgames.decentralized import local as local_mod
    from teamgames.decentralized import solve_stage_decentralized

    rng = np.random.default_rng(seed)
    Q = rng.uniform(0.0, 0.1, size=dims + (min(dims),))
    for a in range(min(dims)):
        Q[(a,) * (len(dims) + 1)] += 1.0
    with_local = solve_stage_decentralized(Q, tol=1e-8, method="general")
    monkeypatch.setattr(local_mod, "multi_local_bound", lambda *args: None)
    without = solve_stage_decentralized(Q, tol=1e-8, method="general")
    assert with_local.status == without.status == "optimal"
    assert with_local.info["local_closes"] > 0 and without.info["local_closes"] == 0
    assert max(with_local.lower, without.lower) <= min(with_local.upper, without.upper)
