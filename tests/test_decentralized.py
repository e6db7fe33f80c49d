"""The decentralized solver, checked by closed forms, brute force, a second algorithm and invariances."""

from __future__ import annotations

import itertools
import json
import time
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

import teamgames as tg
import teamgames.decentralized as dec
from teamgames.correlated import solve_correlated, solve_stage_correlated
from teamgames.decentralized.lp import LPKernel, safe_dual_bound
from teamgames.decentralized.primal import Primal
from teamgames.decentralized.relaxations import McCormickRelaxation, VertexRelaxation
from teamgames.decentralized.store import StageCache, StageStore, StoreEntry
from teamgames.decentralized.symmetry import symmetry_orders
from teamgames.decentralized.tightening import coordinate_ranges, tighten_simplex
from teamgames.errors import GameValidationError, ParameterError
from teamgames.evaluate import worst_case_value
from teamgames.policy import ProductPolicy


def agreement(m: int, T: int) -> np.ndarray:
    """The paper's agreement stage: payoff 1 iff every member plays the adversary's action."""
    Q = np.zeros([m] * T + [m])
    for b in range(m):
        Q[(b,) * (T + 1)] = 1.0
    return Q


def chain_dec_value(m: int, n: int, k: int, g: Fraction) -> Fraction:
    """E_dec of the chain, derived on paper.

    Under independent play the members all play the adversary's action with probability
    ``prod_i x_i(b)``; by AM-GM ``min_b prod_i x_i(b) <= prod_i (prod_b x_i(b))^(1/m) <= m^-(n-1)``,
    with equality at uniform play, so each stage's agreement probability is at most
    ``q = m^-(n-1)`` whatever the adversary does, and the adversary cannot lower it below ``q``
    against uniform play.  As in the correlated case ``V_k = q / (1 - (1 - q) g)`` and
    ``V_1 = g^(k-1) q^k / (1 - (1 - q) g)^k``.
    """
    q = Fraction(1, m ** (n - 1))
    return g ** (k - 1) * q**k / (1 - (1 - q) * g) ** k


def random_stage(rng: np.random.Generator, dims: tuple[int, ...], B: int) -> np.ndarray:
    """Random payoffs with a coordination bonus on the diagonal joint actions."""
    Q = rng.uniform(0, 1, size=(*dims, B))
    for c in range(min(*dims, B)):
        Q[(c,) * len(dims) + (c,)] += 1.5
    return Q


# ============================================================================ stage solver
@pytest.mark.parametrize("m,T", [(2, 2), (3, 2), (4, 2), (2, 3), (2, 4),
                                 pytest.param(3, 3, marks=pytest.mark.slow)])  # 27 joint actions, 1-1.5 s
def test_agreement_stage_closed_form(m, T):
    sol = dec.solve_stage_decentralized(agreement(m, T), tol=1e-6 if T == 3 and m == 3 else 1e-7)
    v = Fraction(1, m**T)
    assert sol.status == "optimal"
    assert sol.lower <= float(v) <= sol.upper
    assert sol.upper - sol.lower <= (1e-6 if T == 3 and m == 3 else 1e-7)
    # the general search's root relaxation is the correlated value 1/m: the tree, not the root,
    # proves m^-T (the default path may take the two-member search, whose root is tighter)
    general = dec.solve_stage_decentralized(agreement(m, T), method="general", max_nodes=1)
    assert general.info["root_bound"] >= 1 / m - 1e-9
    assert sol.exact_lower == v


def test_team_of_one_is_the_matrix_game():
    rng = np.random.default_rng(3)
    for _ in range(8):
        R = rng.normal(size=(int(rng.integers(1, 6)), int(rng.integers(1, 6))))
        sol = dec.solve_stage_decentralized(R, tol=1e-9)
        ref = solve_stage_correlated(R)
        assert sol.nodes == 1 and sol.status == "optimal"
        assert sol.lower <= ref.upper + 1e-12 and ref.lower <= sol.upper + 1e-12
        assert abs(sol.lower - ref.value) <= 1e-8


@settings(max_examples=examples(15), deadline=None)
@given(st.integers(0, 10**6), st.sampled_from([(2, 2), (2, 3), (3, 2), (2, 2, 2), (3, 3), (2, 2, 3)]),
       st.integers(1, 4))
def test_stage_below_correlated_and_certified(seed, dims, B):
    Q = random_stage(np.random.default_rng(seed), dims, B)
    sol = dec.solve_stage_decentralized(Q, tol=1e-7)
    ref = solve_stage_correlated(Q.reshape(-1, B))
    assert sol.status == "optimal"
    assert sol.upper - sol.lower <= 1e-7 * max(1.0, float(Q.max() - Q.min()))
    assert sol.lower <= ref.upper + 1e-12                      # E_dec <= E_cor
    # the strategies are exact distributions and their value is what lower says
    for x, m in zip(sol.exact_strategies, dims, strict=True):
        assert len(x) == m and sum(x) == 1 and min(x) >= 0
    assert abs(dec.stage_value(Q, sol.strategies) - sol.lower) <= 1e-12
    assert float(sol.exact_lower) >= sol.lower


def _grid_max(Q: np.ndarray, steps: int) -> float:
    """max over a grid of two 2-action members of min_b (brute force, vectorized)."""
    p = np.linspace(0, 1, steps + 1)
    x1 = np.stack([p, 1 - p], axis=1)          # (G, 2)
    vals = np.einsum("ga,hc,acb->ghb", x1, x1, Q)
    return float(vals.min(axis=2).max())


@settings(max_examples=examples(20), deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4))
def test_brute_force_grid_two_by_two(seed, B):
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-1, 1, size=(2, 2, B))
    sol = dec.solve_stage_decentralized(Q, tol=1e-8)
    steps = 400
    grid = _grid_max(Q, steps)
    # no grid point beats the certified upper bound ...
    assert grid <= sol.upper + 1e-12
    # ... and the optimum is within the grid's resolution of it: moving x_i by h in l1 changes each
    # payoff by at most (range / 2) * h per member
    slack = float(Q.max() - Q.min()) / 2 * (2 * 2.0 / steps)
    assert sol.lower <= grid + slack
    assert sol.lower >= grid - 1e-9 - 1e-8 * max(1.0, float(Q.max() - Q.min()))


def test_heterogeneous_action_counts_by_grid():
    rng = np.random.default_rng(11)
    Q = random_stage(rng, (2, 3), 3)
    sol = dec.solve_stage_decentralized(Q, tol=1e-8)
    steps = 60
    p = np.linspace(0, 1, steps + 1)
    x1 = np.stack([p, 1 - p], axis=1)
    x2 = np.array([(a / steps, b / steps, 1 - (a + b) / steps)
                   for a in range(steps + 1) for b in range(steps + 1 - a)])
    grid = float(np.einsum("ga,hc,acb->ghb", x1, x2, Q).min(axis=2).max())
    assert grid <= sol.upper + 1e-12
    assert sol.lower <= grid + float(Q.max() - Q.min()) / 2 * (2 * 2.0 / steps)
    # three members with 3, 2, 2 actions: flat input with explicit team_actions
    Q3 = random_stage(rng, (3, 2, 2), 2)
    sol3 = dec.solve_stage_decentralized(Q3.reshape(12, 2), (3, 2, 2), tol=1e-7)
    assert sol3.status == "optimal" and [len(x) for x in sol3.strategies] == [3, 2, 2]
    assert sol3.lower <= solve_stage_correlated(Q3.reshape(12, 2)).upper + 1e-12


def test_relabelling_and_affine_invariance():
    rng = np.random.default_rng(5)
    Q = random_stage(rng, (3, 2, 2), 3)
    base = dec.solve_stage_decentralized(Q, tol=1e-8)
    variants = [
        Q[[2, 0, 1]][:, [1, 0]],                        # relabel members' actions
        np.transpose(Q, (1, 0, 2, 3)),                  # swap members 1 and 2
        np.transpose(Q, (2, 1, 0, 3))[..., [2, 0, 1]],  # swap members 1 and 3, relabel adversary
    ]
    for V in variants:
        s = dec.solve_stage_decentralized(V, tol=1e-8)
        assert s.lower <= base.upper and base.lower <= s.upper
    a, c = 2.5, -0.75
    s = dec.solve_stage_decentralized(a * Q + c, tol=1e-8)
    assert s.lower <= a * base.upper + c + 1e-12 and a * base.lower + c <= s.upper + 1e-12


def test_symmetry_orders_keep_the_optimum():
    # all members' actions symmetric: the orders hold at uniform play, the optimum
    orders = symmetry_orders(agreement(3, 3))
    assert orders
    u = [np.full(3, 1 / 3)] * 3
    for (i, a), (k, c) in orders:
        assert u[i][a] >= u[k][c]
    # a payoff without symmetry gets no orders
    assert symmetry_orders(random_stage(np.random.default_rng(0), (3, 3), 3)) == []


def test_safe_dual_bound_is_valid_for_any_multipliers():
    # weak duality holds for every y: the bound never falls below the value of a feasible point
    rng = np.random.default_rng(2)
    Q = random_stage(rng, (2, 2), 2)
    relax = McCormickRelaxation(Q)
    lows = [np.array([0.2, 0.0]), np.array([0.0, 0.3])]
    ups = [np.array([1.0, 0.8]), np.array([0.7, 1.0])]
    problem = relax.build(lows, ups)
    x1, x2 = np.array([0.5, 0.5]), np.array([0.4, 0.6])
    v = float(np.einsum("a,c,acb->b", x1, x2, Q).min())
    for _ in range(20):
        y = rng.normal(size=problem.A.shape[0]) * rng.choice([1e-3, 1.0, 10.0])
        assert safe_dual_bound(problem, y) >= v


def test_stage_time_and_node_limits_are_reported():
    t = time.perf_counter()
    sol = dec.solve_stage_decentralized(agreement(3, 3), tol=1e-13, time_limit=0.3)
    assert time.perf_counter() - t < 30  # a hang guard: the limit stopped it (the status says so)
    assert sol.status == "time_limit"
    assert sol.lower <= 1 / 27 <= sol.upper and sol.gap > 0
    sol = dec.solve_stage_decentralized(agreement(2, 3), tol=1e-13, max_nodes=5)
    assert sol.status == "node_limit" and sol.nodes <= 7
    assert sol.lower <= 1 / 8 <= sol.upper


@pytest.mark.parametrize("bad,kw,match", [
    ([[np.nan, 1.0]], {}, "Q"),
    (np.zeros((2, 3, 2)), {"team_actions": (3, 3)}, "team_actions"),
    (np.zeros((4,)), {}, "shape"),
    (np.zeros((2, 2, 2)), {"tol": 0.0}, "tol"),
    (np.zeros((2, 2, 2)), {"time_limit": -1.0}, "time_limit"),
    (np.zeros((2, 2, 2)), {"incumbent": [[1.0, 0.0]]}, "incumbent"),
])
def test_stage_rejects_bad_input(bad, kw, match):
    # a bad option is a ParameterError (teamgames.options), bad payoffs a GameValidationError
    with pytest.raises(ParameterError if match in ("tol", "time_limit") else GameValidationError, match=match):
        dec.solve_stage_decentralized(bad, **kw)


# ============================================================================ stochastic solver
@pytest.mark.parametrize("m,n,k,g", [
    (1, 3, 2, Fraction(1, 2)), (2, 2, 1, Fraction(1, 2)), (2, 3, 2, Fraction(9, 10)),
    (2, 3, 4, Fraction(99, 100)), (3, 3, 3, Fraction(4, 5)), (2, 4, 3, Fraction(4, 5)),
    (4, 3, 2, Fraction(3, 4)), (3, 2, 3, Fraction(1, 3)), (2, 5, 2, Fraction(7, 8)),
    pytest.param(3, 4, 5, Fraction(9, 10), marks=pytest.mark.slow),  # 1.5-2 s; (3, 3, 3) stays fast
    (2, 2, 6, Fraction(0)),
])
def test_chain_decentralized_closed_form(m, n, k, g):
    res = dec.solve_decentralized(tg.chain(m, n, k, g))
    v = chain_dec_value(m, n, k, g)
    assert res.status == "optimal"
    assert res.lower <= float(v) <= res.upper
    assert res.upper - res.lower <= 1e-7
    assert res.lower_exact == v                        # the returned policy attains it exactly
    assert res.exact is None                           # ... but the float upper bound proves nothing exact
    for i in range(k):                                 # state S_i is the chain with k - i + 1 states
        assert res.values_lower[i] <= float(chain_dec_value(m, n, k - i, g)) <= res.values_upper[i]


def test_returned_policy_is_a_valid_product_policy_attaining_lower():
    game = tg.random_game(6, [2, 3], 2, gamma=0.8, rng=4)
    res = dec.solve_decentralized(game, tol=1e-7)
    pol = res.team_policy
    assert isinstance(pol, ProductPolicy) and pol.team_actions == (2, 3)
    assert pol.exact_marginals is not None
    for m in pol.exact_marginals:
        for row in m:
            assert sum(row) == 1 and min(row) >= 0
    wc = worst_case_value(game, pol)                   # an independent re-evaluation
    assert np.all(res.values_lower <= wc.values + 1e-12)
    assert abs(float(game.initial @ wc.values) - res.lower) <= 1e-9
    assert np.all(res.values_lower <= res.values_upper)
    assert res.adversary_policy is None and res.equilibrium == "decentralized"


@pytest.mark.parametrize("seed,team,adv,gamma", [
    (0, [2, 2], 2, 0.9), (1, [3, 2], 3, 0.8), (2, [2, 2, 2], 2, 0.5), (3, [3], 3, 0.9), (4, [2], 4, 0.7),
])
def test_decentralized_below_correlated(seed, team, adv, gamma):
    game = tg.random_game(5, team, adv, gamma=gamma, rng=seed, end_probability=0.05)
    d = dec.solve_decentralized(game, tol=1e-7)
    c = solve_correlated(game, tol=1e-9)
    assert d.status == "optimal" and c.status == "optimal"
    assert np.all(d.values_lower <= c.values_upper + 1e-12)     # E_dec <= E_cor per state
    if len(team) == 1:                                         # a team of one: E_dec = E_cor
        assert np.all(c.values_lower <= d.values_upper + 1e-12)
        assert abs(d.lower - c.lower) <= 2e-7


def _permute_game(game: tg.TeamGame, states: list[int], member_perm: list[int]) -> tg.TeamGame:
    """The same game with states renamed by ``states`` (new s = old states[s]) and members permuted."""
    T = game.n_members
    R = game.reward_tensor()[states]
    P = game.transition_dense()[states][..., states]
    R = np.transpose(R, [0, *(1 + p for p in member_perm), T + 1])
    P = np.transpose(P, [0, *(1 + p for p in member_perm), T + 1, T + 2])
    return tg.TeamGame.from_arrays(reward=R, transition=P, discount=game.discount,
                                   initial=game.initial[states])


def test_stochastic_relabelling_invariance():
    game = tg.random_game(4, [2, 3], 2, gamma=0.8, rng=9)
    base = dec.solve_decentralized(game, tol=1e-7)
    perm = [2, 0, 3, 1]
    other = dec.solve_decentralized(_permute_game(game, perm, [1, 0]), tol=1e-7)
    assert np.all(other.values_lower <= base.values_upper[perm] + 1e-12)
    assert np.all(base.values_lower[perm] <= other.values_upper + 1e-12)


def test_affine_rewards_move_the_value_affinely():
    game = tg.random_game(3, [2, 2], 2, gamma=0.5, rng=1)
    a, c = 3.0, 1.0
    base = dec.solve_decentralized(game, tol=1e-8)
    moved = dec.solve_decentralized(game.replace(reward=a * game.reward_tensor() + c), tol=1e-8)
    shift = c / (1 - game.discount)
    assert moved.lower <= a * base.upper + shift + 1e-9 and a * base.lower + shift <= moved.upper + 1e-9


def test_stochastic_time_limit_is_honoured_and_sound():
    game = tg.chain(3, 4, 5, Fraction(9, 10))
    t = time.perf_counter()
    res = dec.solve_decentralized(game, tol=1e-12, time_limit=0.3)
    assert time.perf_counter() - t < 30  # a hang guard: the limit stopped it (the status says so)
    assert res.status == "time_limit"
    v = float(chain_dec_value(3, 4, 5, Fraction(9, 10)))
    assert res.lower <= v <= res.upper


def test_stochastic_rejects_bad_options():
    game = tg.chain(2, 3, 2, "1/2")
    with pytest.raises(ParameterError, match="^tol: "):
        dec.solve_decentralized(game, tol=-1.0)
    with pytest.raises(ParameterError, match="^time_limit: "):
        dec.solve_decentralized(game, time_limit=0)
    with pytest.raises(ParameterError, match="^exact: "):
        dec.solve_decentralized(tg.random_game(2, [2], 2, rng=0), exact=True)


# ============================================================================ CLI
def test_cli_both_reports_certified_intervals(capsys):
    from teamgames.cli import main

    code = main(["solve", "--family", "chain", "--m", "2", "--n", "3", "--k", "3", "--gamma", "4/5",
                 "--equilibrium", "both", "--format", "json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    data = json.loads(out.out)
    d = data["decentralized"]
    v = chain_dec_value(2, 3, 3, Fraction(4, 5))
    assert d["lower"] <= float(v) <= d["upper"] and d["lower_exact"] == str(v)
    assert d["exact"] is None                    # the policy's value is exact, the value is not proven
    assert d["team_policy"]["kind"] == "product"
    assert data["ratio"]["lower"] <= data["ratio"]["upper"]
    for key in ("value", "lower", "upper", "gap", "values", "status", "seconds"):
        assert key in d and key in data["correlated"]


def test_cli_time_limit_reaches_the_solver(capsys):
    from teamgames.cli import main

    code = main(["solve", "--family", "chain", "--m", "3", "--n", "4", "--k", "5", "--gamma", "9/10",
                 "--equilibrium", "decentralized", "--tol", "1e-13", "--time-limit", "0.3",
                 "--format", "json", "--no-policy"])
    out = capsys.readouterr()
    assert code == 0, out.err
    data = json.loads(out.out)
    assert data["status"] == "time_limit"
    assert data["lower"] <= float(chain_dec_value(3, 4, 5, Fraction(9, 10))) <= data["upper"]


def test_every_pure_profile_is_below_the_upper_bound():
    # a second brute force: the pure profiles of a 3-member team never beat the certified upper
    rng = np.random.default_rng(8)
    Q = random_stage(rng, (2, 2, 2), 3)
    sol = dec.solve_stage_decentralized(Q, tol=1e-8)
    for a in itertools.product(range(2), repeat=3):
        assert float(Q[a].min()) <= sol.upper + 1e-12


# ============================================================================ the vertex game bound
def _box_grid(lo: np.ndarray, up: np.ndarray, steps: int) -> np.ndarray:
    """Grid points of ``{x in the simplex : lo <= x <= up}`` for 2 or 3 actions."""
    if lo.size == 2:
        p = np.linspace(lo[0], up[0], steps + 1)
        pts = np.stack([p, 1 - p], axis=1)
    else:
        g = [(a / steps, b / steps, 1 - (a + b) / steps)
             for a in range(steps + 1) for b in range(steps + 1 - a)]
        pts = np.array(g)
    keep = ((pts >= lo - 1e-15) & (pts <= up + 1e-15)).all(axis=1)
    return pts[keep]


def test_box_vertices_closed_form():
    vr = VertexRelaxation(np.zeros((3, 3, 2)))
    # the full simplex: the pure strategies
    V = vr.vertices(np.zeros(3), np.ones(3))
    assert sorted(map(tuple, V)) == [(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]
    # 0.1 <= x <= 0.5: a hexagon, the permutations of (0.1, 0.4, 0.5)
    V = vr.vertices(np.full(3, 0.1), np.full(3, 0.5))
    expect = sorted(itertools.permutations((0.1, 0.4, 0.5)))
    assert len(V) == 6
    for v, e in zip(sorted(map(tuple, V)), expect, strict=True):
        assert np.allclose(v, e, atol=1e-15, rtol=0)


@pytest.mark.parametrize("dims", [(2, 2), (2, 3), (3, 2)])
def test_vertex_bound_beats_a_grid_for_any_multipliers(dims):
    # max over the box of min_b g_b <= the bound for every lambda, and the LP's lambda is at
    # least as tight as the McCormick/RLT relaxation (the vertex game is the convex hull)
    rng = np.random.default_rng(sum(dims))
    for _ in range(6):
        Q = rng.uniform(-1, 1, size=(*dims, 3))
        lows, ups = [], []
        for m in dims:
            centre = rng.dirichlet(np.ones(m))
            lo = np.clip(centre - rng.uniform(0.05, 0.4, m), 0, 1)
            up = np.clip(centre + rng.uniform(0.05, 0.4, m), 0, 1)
            assert tighten_simplex(lo, up)
            lows.append(lo)
            ups.append(up)
        grids = [_box_grid(lo, up, 40) for lo, up in zip(lows, ups, strict=True)]
        vals = np.einsum("ga,hc,acb->ghb", grids[0], grids[1], Q)
        grid_max = float(vals.min(axis=2).max())
        vr = VertexRelaxation(Q)
        _, G = vr.game(lows, ups)
        lp = LPKernel()
        res = vr.solve(lp, G)
        assert res is not None
        mu, lam, bound = res
        assert bound >= grid_max
        assert abs(mu.sum() - 1) < 1e-9 and (mu >= 0).all()
        for _ in range(5):  # any multipliers give a valid (weaker) bound
            assert vr.bound(G, rng.dirichlet(np.ones(3))) >= grid_max
        mc = McCormickRelaxation(Q)
        mres = lp.solve(mc.build(lows, ups), safe=True)
        assert mres is not None and bound <= mres.bound + 1e-9


def test_polish_never_lowers_the_incumbent():
    rng = np.random.default_rng(4)
    for dims in [(2, 3), (3, 3), (2, 2, 2)]:
        Q = random_stage(rng, dims, 3)
        primal = Primal(Q)
        start = [rng.dirichlet(np.ones(m)) for m in dims]
        v0 = primal.value(start)
        v1 = primal.polish(start)
        assert primal.best_value >= v0
        assert v1 <= primal.best_value
        # the best profile's value is what it claims to be
        assert primal.best is not None
        assert dec.stage_value(Q, primal.best) == primal.best_value


# ============================================================================ the stage-certificate store
def test_stage_store_reuse_is_identical_to_a_fresh_solve():
    # three actions per member: no member with two actions, so no stage is certified by the
    # interval bisection of a two-action member and every stage goes to the store
    game = tg.chain(3, 3, 2, Fraction(1, 2))
    store = dec.StageStore()
    fresh = dec.solve_decentralized(game, store=store)
    again = dec.solve_decentralized(game, store=store)   # every stage now comes from the store
    assert fresh.info["stage_solves"] >= 1
    assert again.info["stage_solves"] == 0 and again.info["stage_cache_hits"] >= 1
    cold = dec.solve_decentralized(game)                  # a fresh store of its own
    assert cold.info["stage_solves"] == fresh.info["stage_solves"]
    for res in (again, cold):
        assert (res.lower, res.upper, res.lower_exact, res.status) == (
            fresh.lower, fresh.upper, fresh.lower_exact, fresh.status)
        for a, b in zip(res.team_policy.marginals, fresh.team_policy.marginals, strict=True):
            assert np.array_equal(np.asarray(a), np.asarray(b))
    # another discount of the same chain: its stages are affine images of the same stage
    other = dec.solve_decentralized(tg.chain(3, 3, 2, Fraction(3, 4)), store=store)
    assert other.info["stage_solves"] == 0
    assert other.lower <= float(chain_dec_value(3, 3, 2, Fraction(3, 4))) <= other.upper


def test_stage_store_is_bounded_and_keeps_only_tight_entries_across_solves():
    store = StageStore(max_entries=2)
    for k in range(3):
        store.put(((2,), bytes([k])), StoreEntry(1.0, 0.0, ((Fraction(1), Fraction(0)),), "optimal", None))
    assert len(store) == 2 and store.get(((2,), bytes([0]))) is None
    # a time-limited entry of another solve is not reused: the stage is solved again
    Q = agreement(2, 2).reshape(4, 2)
    loose = StoreEntry(1.0, 0.5, ((Fraction(1), Fraction(0)), (Fraction(1), Fraction(0))), "time_limit",
                       object())
    qn = np.round((Q - Q.min()) / (Q.max() - Q.min()), 10)
    store.put(((2, 2), qn.tobytes()), loose)
    cache = StageCache((2, 2), np.random.default_rng(0), store)
    out = cache.solve(Q, tol=1e-8, incumbent=[np.full(2, 0.5)] * 2, deadline=float("inf"), repeat_tol=1e-8)
    assert cache.solves == 1 and out.status == "optimal"
    assert out.lower <= 0.25 <= out.upper and out.upper - out.lower <= 1e-7


@pytest.mark.parametrize("dims", [(2, 2), (2, 3), (3, 2)])
def test_bound_tightening_keeps_every_profile_above_the_level(dims):
    # the tightened ranges hold every grid profile of the box that scores at least the level
    rng = np.random.default_rng(10 + sum(dims))
    lp = LPKernel()
    for _ in range(5):
        Q = rng.uniform(-1, 1, size=(*dims, 3))
        lows, ups = [], []
        for m in dims:
            centre = rng.dirichlet(np.ones(m))
            lo = np.clip(centre - rng.uniform(0.1, 0.5, m), 0, 1)
            up = np.clip(centre + rng.uniform(0.1, 0.5, m), 0, 1)
            assert tighten_simplex(lo, up)
            lows.append(lo)
            ups.append(up)
        grids = [_box_grid(lo, up, 40) for lo, up in zip(lows, ups, strict=True)]
        vals = np.einsum("ga,hc,acb->ghb", grids[0], grids[1], Q).min(axis=2)
        level = float(np.quantile(vals, 0.8))     # a level that a fifth of the grid reaches
        vr = VertexRelaxation(Q)
        Vs, G = vr.game(lows, ups)
        coords = [(k, c) for k in range(2) for c in range(dims[k])]
        ranges = coordinate_ranges(vr, lp, Vs, G, coords, level)
        g0, g1 = np.nonzero(vals >= level)
        shrunk = False
        for (k, c), r in zip(coords, ranges, strict=True):
            assert r is not None
            pts = grids[k][g0 if k == 0 else g1, c]
            assert r[0] <= pts.min() and pts.max() <= r[1]
            shrunk |= r[0] > lows[k][c] + 1e-9 or r[1] < ups[k][c] - 1e-9
        assert shrunk  # and the tightening does something


def test_two_action_best_response_matches_the_matrix_game_lp():
    # the closed form for two actions (lower envelope of lines) against the LP of the matrix game
    rng = np.random.default_rng(8)
    for _ in range(40):
        B = int(rng.integers(1, 6))
        Q = rng.uniform(-1, 1, size=(3, 2, B))      # the second member has two actions
        primal = Primal(Q)
        xs = [rng.dirichlet(np.ones(3)), np.array([0.5, 0.5])]
        x = primal.best_response(xs, 1)
        R = primal.reduced(xs, 1)
        assert x.shape == (2,) and abs(x.sum() - 1) < 1e-15 and (x >= 0).all()
        lp = solve_stage_correlated(R)
        assert float((x @ R).min()) >= lp.lower - 1e-12


# ============================================================================ payoff scale
@pytest.mark.slow  # a (4, 4, 4) search twice; the affine tests below and in test_two_member stay fast
def test_stage_search_is_the_same_at_every_payoff_scale():
    # Q' = 2^20 Q - 3 2^19 is exact in binary for dyadic Q with min 0 and max 1, so the stage solver's
    # normalized problem is Q itself: the same search (nodes, exact strategies), and the certificate
    # moves affinely: exact_lower' = a exact_lower + c exactly, upper' = a upper + c up to rounding
    rng = np.random.default_rng(21)
    # agreement of two members with four actions plus dyadic noise: a mixed optimum, a real search
    Q = (agreement(4, 2) * 896 + rng.integers(0, 128, size=(4, 4, 4))) / 1024
    Q.flat[0], Q.flat[1] = 1.0, 0.0
    a, c = 2.0**20, -3.0 * 2.0**19
    base = dec.solve_stage_decentralized(Q, tol=1e-7)
    big = dec.solve_stage_decentralized(a * Q + c, tol=1e-7 * a)
    assert base.status == big.status == "optimal"
    assert base.nodes > 3                          # the search branched
    assert big.nodes == base.nodes and big.exact_strategies == base.exact_strategies
    assert big.exact_lower == Fraction(a) * base.exact_lower + Fraction(c)
    assert abs(big.upper - (a * base.upper + c)) <= 1e-12 * a
    assert big.gap <= 1e-7 * a


def test_stage_with_payoffs_spanning_sixteen_orders_of_magnitude_is_certified():
    rng = np.random.default_rng(5)
    Q = 10.0 ** rng.uniform(-8, 8, size=(3, 3, 3, 3)) * rng.choice([-1.0, 1.0], size=(3, 3, 3, 3))
    sol = dec.solve_stage_decentralized(Q, rtol=1e-7)
    span = float(Q.max() - Q.min())
    assert sol.status == "optimal" and sol.gap <= 1e-7 + 1e-7 * span
    # lower is the exact value of the returned strategies; upper bounds every profile's value
    assert sol.exact_strategies is not None
    x = [np.array([float(p) for p in s]) for s in sol.exact_strategies]
    assert abs(dec.stage_value(Q, x) - sol.lower) <= 1e-12 * span
    profiles = [[np.eye(3)[a] for a in pure] for pure in itertools.product(range(3), repeat=3)]
    profiles += [[rng.dirichlet(np.ones(3)) for _ in range(3)] for _ in range(200)]
    assert max(dec.stage_value(Q, p) for p in profiles) <= sol.upper


def test_stage_work_limit_is_the_default_safety_net():
    # no clock in the defaults: a node limit stops the search with its own status and an interval
    from teamgames.decentralized.stage import DEFAULT_MAX_NODES

    assert DEFAULT_MAX_NODES > 0
    sol = dec.solve_stage_decentralized(agreement(3, 3), tol=1e-13, max_nodes=20)
    assert sol.status == "node_limit" and sol.nodes <= 22
    assert sol.lower <= 1 / 27 <= sol.upper


@pytest.mark.parametrize("m,T", [(2, 2), (3, 2), (2, 3)])
def test_vertex_game_survives_highs_giving_up(monkeypatch, m, T):
    # HiGHS may end with status "unknown" on nearly degenerate stages (seen at a root); the vertex
    # game is then solved as a matrix game by the shared kernel and still certified by its bound.
    # Here every HiGHS LP "fails": the agreement stage's value m^-T (AM-GM, uniform play) must
    # still be certified
    def give_up(self):
        self.failures += 1
        return False

    monkeypatch.setattr(LPKernel, "optimal", give_up)
    sol = dec.solve_stage_decentralized(agreement(m, T), max_nodes=2000)
    v = Fraction(1, m**T)
    assert sol.status == "optimal" and sol.info["lp_failures"] > 0
    assert sol.exact_lower == v and sol.lower <= float(v) <= sol.upper and sol.gap <= 1e-7


# ============================================================================ outer convergence
def _slow_mixing_game() -> tg.TeamGame:
    """Two states, rewards in {0, 1}, gamma = 0.99, a team of two with two actions, adversary 3.

    State 1 pays 1 forever, so V*(1) = 100.  In state 0, member 1's action 1 with member 2's
    action 1 pays 1 against every adversary action and stays in {0, 1}, so V*(0) = 100 = r_max /
    (1 - gamma) as well.  Member 2's action 0 (with member 1's action 1) pays [1, 1, 0] and moves to
    state 1: while V(0) < 100 it is attractive against two adversary actions, so the stage optimum
    at the policy's own value is mixed and the plain policy iteration creeps up at a rate near gamma.
    """
    R = np.zeros((2, 2, 2, 3))
    P = np.zeros((2, 2, 2, 3, 2))
    R[1] = 1.0
    P[1, ..., 1] = 1.0
    P[0, ..., 0] = 1.0                                  # member 1's action 0: nothing, stay
    R[0, 1, 0] = [1, 1, 0]
    P[0, 1, 0] = 0.0
    P[0, 1, 0, :, 1] = 1.0
    R[0, 1, 1] = [1, 1, 1]
    P[0, 1, 1] = 0.0
    P[0, 1, 1, :2, 0] = 1.0
    P[0, 1, 1, 2, 1] = 1.0
    return tg.TeamGame.from_arrays(reward=R, transition=P, discount=0.99, initial=[1.0, 0.0])


def test_outer_iteration_certifies_a_mixing_game_within_the_default_sweeps():
    game = _slow_mixing_game()
    res = dec.solve_decentralized(game)
    assert res.status == "optimal" and res.iterations < 100
    v = float(1 / (1 - Fraction(game.discount)))          # r_max / (1 - gamma) for the float gamma
    assert np.all(res.values_lower <= v) and np.all(v <= res.values_upper)
    assert res.gap <= 1e-7


@pytest.mark.slow
def test_plain_iteration_reaches_the_mixing_game_value_in_more_sweeps():
    # the plain iteration (no Newton points) reaches the same certified value when given the sweeps
    # it needs, about a thousand (30 s): slow-marked, the accelerated run above stays fast
    game = _slow_mixing_game()
    res = dec.solve_decentralized(game, tol=1e-7)
    v = float(1 / (1 - Fraction(game.discount)))
    plain = dec.solve_decentralized(game, tol=1e-7, accelerate=False, max_iter=5000)
    assert plain.status == "optimal" and plain.lower <= v <= plain.upper
    assert plain.iterations > res.iterations


def test_a_policy_that_gains_away_from_the_initial_state_is_kept():
    # seed 0 of the acyclic test games: the sweeps find better strategies in states 1-3, which the
    # initial state weighs almost nothing, while losing ~1e-10 there to rounding; a run that kept
    # only the policy best at the initial distribution never closed those states' gaps (it ended at
    # iteration_limit with per-state gaps of 3e-3). The state-by-state switch keeps both gains.
    from test_acyclic import _random_acyclic

    game = _random_acyclic(6, (2, 2), 2, 0).replace(discount=Fraction(999, 1000))
    res = dec.solve_decentralized(game, tol=1e-6)
    assert res.status == "optimal"
    assert np.max(res.values_upper - res.values_lower) <= 1e-6
    wc = worst_case_value(game, res.team_policy)  # the lower bounds are the policy's own values
    assert np.all(res.values_lower <= wc.values + wc.error_bound + 1e-12)
    assert np.all(wc.values - wc.error_bound <= res.values_upper + 1e-12)
