"""The general stage solver on teams of three or more members: closed forms, vertex counts, brute force."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import pytest

import teamgames.decentralized as dec
from teamgames.decentralized.relaxations import VERTEX_GAME_LIMIT, VertexRelaxation, make_relaxation


def agreement(m: int, T: int) -> np.ndarray:
    """Payoff 1 iff every member plays the adversary's action."""
    Q = np.zeros([m] * T + [m])
    for b in range(m):
        Q[(b,) * (T + 1)] = 1.0
    return Q


@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
def test_vertex_count_bound_holds_on_random_boxes_and_is_attained(m):
    """A hyperplane cuts at most ceil(m/2) C(m, floor(m/2)) edges of an m-cube (O'Neil 1971), so no
    box meets the simplex in more vertices; the middle slice of a cube attains it."""
    bound = -(-m // 2) * math.comb(m, m // 2)
    vr = VertexRelaxation(np.zeros((m, 2)))
    assert vr.size() == bound
    rng = np.random.default_rng(m)
    for _ in range(300):
        lo = rng.uniform(0.0, 0.5, m) * rng.integers(0, 2, m)
        up = np.minimum(1.0, lo + rng.uniform(0.0, 0.8, m))
        if lo.sum() > 1 or up.sum() < 1:
            continue
        V = vr.vertices(lo, up)
        assert np.allclose(V.sum(axis=1), 1.0) and len(V) <= bound
    # the slice through the middle edges of the cube [0, w]^m: floor(m/2) coordinates at w, one
    # at w/2, the rest at 0, with w = 1 / (floor(m/2) + 1/2); m C(m - 1, floor(m/2)) vertices
    V = vr.vertices(np.zeros(m), np.full(m, 1.0 / (m // 2 + 0.5)))
    assert len(V) == m * math.comb(m - 1, m // 2) == bound


@pytest.mark.parametrize("dims", [(3, 3, 3), (4, 4, 4), (3, 3, 3, 3), (2, 3, 4), (2, 2, 2, 2, 2)])
def test_small_teams_get_the_vertex_game(dims):
    """Three or more members with up to four actions each stay within the vertex game's limit."""
    Q = np.zeros(dims + (3,))
    relax = make_relaxation(Q)
    assert relax.name == "vertex"
    assert math.prod(-(-m // 2) * math.comb(m, m // 2) for m in dims) <= VERTEX_GAME_LIMIT


@pytest.mark.slow
def test_three_by_four_agreement_stage_closed_form():
    """max_x min_b prod_i x_i(b) = m^-T at uniform play (AM-GM in every member), here 1/64."""
    tol = 1e-4
    sol = dec.solve_stage_decentralized(agreement(4, 3), tol=tol)
    assert sol.status == "optimal"
    assert sol.lower <= 1 / 64 <= sol.upper
    assert sol.upper - sol.lower <= tol
    assert sol.info["relaxation"] == "vertex"
    assert sol.exact_lower <= Fraction(1, 64)


@pytest.mark.slow
def test_four_member_noisy_agreement_brackets_every_grid_profile():
    """Brute force: no profile of a grid scores above the certified upper bound, and the returned
    strategies score the certified lower bound."""
    rng = np.random.default_rng(5)
    Q = rng.uniform(0.0, 0.1, (3, 3, 3, 3, 3))
    for a in range(3):
        Q[(a,) * 5] += 1.0
    sol = dec.solve_stage_decentralized(Q, tol=1e-6)
    assert sol.status == "optimal" and sol.upper - sol.lower <= 1e-6
    grid = [np.array(p) / 4 for p in itertools.product(range(5), repeat=3) if sum(p) == 4]
    best = -np.inf
    for xs in itertools.product(grid, repeat=4):
        best = max(best, dec.stage_value(Q, list(xs)))
    assert best <= sol.upper + 1e-12
    assert abs(dec.stage_value(Q, list(sol.strategies)) - sol.lower) <= 1e-9


def test_tightening_on_a_subset_of_vertex_profiles_keeps_every_profile_above_the_level():
    """The LPs over a few vertex profiles give multipliers whose bounds, evaluated over all of them,
    still hold every sampled profile of a three-member box that scores at least the level."""
    from teamgames.decentralized.lp import LPKernel
    from teamgames.decentralized.tightening import coordinate_ranges, tighten_simplex

    rng = np.random.default_rng(21)
    lp = LPKernel()
    dims = (3, 3, 3)
    checked = 0
    for _ in range(4):
        Q = rng.uniform(0.0, 1.0, size=(*dims, 3))
        centres = [rng.dirichlet(np.ones(m)) for m in dims]
        lows = [np.clip(c - rng.uniform(0.1, 0.4, c.size), 0, 1) for c in centres]
        ups = [np.clip(c + rng.uniform(0.1, 0.4, c.size), 0, 1) for c in centres]
        assert all(tighten_simplex(lo, up) for lo, up in zip(lows, ups, strict=True))
        vr = VertexRelaxation(Q)
        Vs, G = vr.game(lows, ups)
        # profiles of the box: random convex combinations of each member's vertices
        # 4000 profiles at once: member k's strategies are the rows of X[k] (n, m_k)
        X = [rng.dirichlet(np.full(V.shape[0], 0.3), size=4000) @ V for V in Vs]
        vals = np.einsum("na,nb,nc,abcd->nd", *X, Q).min(axis=1)
        i = int(np.argmax(vals))   # the batched value is the one-profile stage value
        assert abs(vals[i] - dec.stage_value(Q, [x[i] for x in X])) <= 1e-12
        level = float(np.quantile(vals, 0.9))
        columns = np.argsort(-G.sum(axis=1))[: max(8, G.shape[0] // 4)]
        coords = [(k, c) for k in range(3) for c in range(3)]
        ranges = coordinate_ranges(vr, lp, Vs, G, coords, level, columns=columns)
        keep = vals >= level
        for (k, c), r in zip(coords, ranges, strict=True):
            if r is None:
                continue  # a restricted LP without a feasible point: no tightening, nothing to check
            pts = X[k][keep, c]
            assert r[0] <= pts.min() and pts.max() <= r[1]
            checked += 1
    assert checked >= 9  # the restricted LPs were solved, so the check above did run


def test_kkt_check_of_the_polish():
    """Uniform play in the agreement stage is a KKT point (every adversary action ties and, against
    the uniform adversary, every action of every member pays the same); a lopsided profile is not,
    and polishing it moves it up (the local ascent SLSQP still runs there)."""
    from teamgames.decentralized.primal import Primal

    Q = agreement(3, 3)
    primal = Primal(Q)
    uniform = [np.full(3, 1 / 3)] * 3
    assert primal.is_kkt_point(uniform)
    assert primal.polish(uniform) == pytest.approx(1 / 27, abs=1e-15)
    lopsided = [np.array([0.5, 0.3, 0.2])] * 3
    assert not primal.is_kkt_point(lopsided)
    before = dec.stage_value(Q, lopsided)
    assert primal.polish(lopsided) > before + 1e-3


def test_vertex_game_by_column_generation_matches_the_full_game():
    """Weak duality: the bound from the generated columns' multipliers is at least the value that
    the full game's optimal mix guarantees; and once no profile beats them it equals the full
    game's bound (the same LP optimum)."""
    from teamgames.decentralized.lp import LPKernel

    rng = np.random.default_rng(8)
    lp = LPKernel()
    dims = (4, 4, 4)
    for _ in range(3):
        Q = rng.uniform(0.0, 1.0, size=(*dims, 4))
        vr = VertexRelaxation(Q)
        centres = [rng.dirichlet(np.ones(m)) for m in dims]
        Vs, G = vr.game([np.clip(c - 0.2, 0, 1) for c in centres], [np.clip(c + 0.2, 0, 1) for c in centres])
        assert G.shape[0] > 320
        mu_f, _, bound_f = vr.solve(lp, G)
        mu_c, lam_c, bound_c = vr.solve_by_columns(lp, G, np.full(4, 0.25))
        assert bound_c >= float((mu_f @ G).min())
        assert abs(bound_c - bound_f) <= 1e-9
        assert mu_c.shape == (G.shape[0],) and abs(mu_c.sum() - 1.0) <= 1e-9


def test_column_generation_stopped_early_is_still_sound(monkeypatch):
    """With one generation round (columns still violated), the mix lives on the solved columns and
    the bound, from multipliers over every profile, is still at least the game's value."""
    import teamgames.decentralized.relaxations.vertex as vertex_module
    from teamgames.decentralized.lp import LPKernel

    monkeypatch.setattr(vertex_module, "_GENERATION_ROUNDS", 1)
    rng = np.random.default_rng(9)
    lp = LPKernel()
    dims = (4, 4, 4)
    Q = rng.uniform(0.0, 1.0, size=(*dims, 4))
    vr = VertexRelaxation(Q)
    centres = [rng.dirichlet(np.ones(m)) for m in dims]
    Vs, G = vr.game([np.clip(c - 0.2, 0, 1) for c in centres], [np.clip(c + 0.2, 0, 1) for c in centres])
    mu_f, _, _ = vr.solve(lp, G)
    for lam0 in np.eye(4):  # poor starting multipliers: one adversary action only
        mu_c, _, bound_c = vr.solve_by_columns(lp, G, lam0)
        assert mu_c.shape == (G.shape[0],) and abs(mu_c.sum() - 1.0) <= 1e-9
        assert bound_c >= float((mu_f @ G).min())
