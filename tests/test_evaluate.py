"""Worst-case evaluation of team policies, checked by independent facts.

Policy iteration is compared with brute force over the adversary's pure stationary policies, with
value iteration, with its own exact rational re-check, across the dense/sparse code paths, and on
closed forms.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import adversary_policies, examples, joint_policies, rational_games, solver_games

import teamgames as tg
from teamgames import evaluate as ev
from teamgames import exact as ex
from teamgames.errors import GameValidationError, NotCertifiedError, ParameterError, PolicyValidationError


def _value_iteration_min(game: tg.TeamGame, pi: np.ndarray, iters: int = 5000) -> np.ndarray:
    """Reference: the adversary's optimal value by plain value iteration on dense arrays."""
    S, J, B = game.n_states, game.n_joint, game.adversary_actions
    P = game.transition_matrix.toarray().reshape(S, J, B, S)
    r = np.einsum("sj,sjb->sb", pi, game.reward_matrix)
    Pp = np.einsum("sj,sjbt->sbt", pi, P)
    V = np.zeros(S)
    for _ in range(iters):
        nV = (r + game.discount * Pp @ V).min(axis=1)
        if np.max(np.abs(nV - V)) < 1e-13:
            return nV
        V = nV
    return V


@settings(max_examples=examples(25))
@given(st.data())
def test_worst_case_equals_brute_force_over_pure_adversaries(data):
    game = data.draw(solver_games(max_states=3, max_members=2, max_actions=2, max_adversary=3))
    pol = data.draw(joint_policies(game))
    res = ev.worst_case_value(game, pol)
    B = game.adversary_actions
    pair = [ev.policy_pair_value(game, pol, tg.AdversaryPolicy.pure(list(bs), B)).values
            for bs in itertools.product(range(B), repeat=game.n_states)]
    best = np.min(np.array(pair), axis=0)  # an optimal stationary policy is optimal in every state
    np.testing.assert_allclose(res.values, best, atol=1e-9)
    # the reported best response attains it
    att = ev.policy_pair_value(game, pol, tg.AdversaryPolicy.pure(res.best_response.tolist(), B))
    np.testing.assert_allclose(att.values, res.values, atol=1e-9)
    assert res.value == pytest.approx(float(game.initial @ res.values))
    assert res.residual <= 1e-9


@settings(max_examples=examples(25))
@given(st.data())
def test_worst_case_equals_value_iteration(data):
    game = data.draw(solver_games(max_states=4))
    pol = data.draw(joint_policies(game))
    res = ev.worst_case_value(game, pol)
    np.testing.assert_allclose(res.values, _value_iteration_min(game, pol.joint()), atol=1e-8)


@settings(max_examples=examples(20))
@given(st.data())
def test_exact_worst_case_matches_float_and_bellman_exactly(data):
    game = data.draw(rational_games())
    pol = data.draw(joint_policies(game, exact=True))
    res = ev.worst_case_value(game, pol, exact_arithmetic=True)
    assert res.exact is not None and res.exact_values is not None
    assert abs(float(res.exact) - ev.worst_case_value(game, pol).value) <= 1e-9
    # exact Bellman optimality, recomputed here from the raw exact data
    ed = game.exact
    S, J, B = game.n_states, game.n_joint, game.adversary_actions
    rows = ed.transition_row_lists(S * J * B)
    pi = pol.joint(exact=True)
    V = res.exact_values
    for s in range(S):
        qs = []
        for b in range(B):
            q = Fraction(0)
            for j in range(J):
                cont = sum((p * V[t] for t, p in rows[(s * J + j) * B + b]), Fraction(0))
                q += pi[s, j] * (ed.reward[s, j, b] + ed.discount * cont)
            qs.append(q)
        assert min(qs) == V[s]
        assert qs[int(res.best_response[s])] == V[s]


@settings(max_examples=examples(20))
@given(st.data())
def test_team_best_response_bounds_every_policy_value(data):
    game = data.draw(solver_games(max_states=3, max_members=2, max_actions=2, max_adversary=2))
    pol = data.draw(joint_policies(game))
    adv = data.draw(adversary_policies(game))
    wc = ev.worst_case_value(game, pol)
    pair = ev.policy_pair_value(game, pol, adv)
    br = ev.team_best_response_value(game, adv)
    # min_y V(pi, y) <= V(pi, y0) <= max_pi V(pi, y0)
    assert np.all(wc.values <= pair.values + 1e-9)
    assert np.all(pair.values <= br.values + 1e-9)
    att = ev.policy_pair_value(
        game, tg.JointPolicy.from_array(np.eye(game.n_joint)[br.best_response], game.team_actions), adv)
    np.testing.assert_allclose(att.values, br.values, atol=1e-9)


@settings(max_examples=examples(15))
@given(st.data())
def test_exact_pair_and_team_best_response(data):
    game = data.draw(rational_games())
    pol = data.draw(joint_policies(game, exact=True))
    adv = data.draw(adversary_policies(game, exact=True))
    pair = ev.policy_pair_value(game, pol, adv, exact_arithmetic=True)
    br = ev.team_best_response_value(game, adv, exact_arithmetic=True)
    wc = ev.worst_case_value(game, pol, exact_arithmetic=True)
    assert pair.exact is not None and br.exact is not None and wc.exact is not None
    assert wc.exact <= pair.exact <= br.exact
    assert abs(float(pair.exact) - pair.value) <= 1e-9


def test_chain_closed_form_of_the_uniform_agreement_policy():
    # the team plays each agreeing joint action with probability 1/m: V(S1) = g^(k-1) p^k / (1-(1-p)g)^k
    for m, n, k, g in [(2, 3, 2, Fraction(9, 10)), (3, 4, 5, Fraction(9, 10)), (2, 2, 3, Fraction(1, 2))]:
        game = tg.chain(m, n, k, g)
        pi = np.full((k, game.n_joint), Fraction(0), dtype=object)
        for c in range(m):
            pi[:, game.joint_index([c] * (n - 1))] = Fraction(1, m)
        res = ev.worst_case_value(game, tg.JointPolicy.from_array(pi, game.team_actions), exact_arithmetic=True)
        p = Fraction(1, m)
        assert res.exact == g ** (k - 1) * p**k / (1 - (1 - p) * g) ** k


def test_uniform_product_policy_on_the_chain():
    # every member uniform: agreement with the adversary's action has probability m^-(n-1)
    m, n, k, g = 2, 3, 3, Fraction(4, 5)
    game = tg.chain(m, n, k, g)
    res = ev.worst_case_value(game, tg.uniform_product_policy(game), exact_arithmetic=True)
    p = Fraction(1, m ** (n - 1))
    assert res.exact == g ** (k - 1) * p**k / (1 - (1 - p) * g) ** k


def test_product_signal_and_joint_forms_agree():
    game = tg.random_game(5, [2, 3], 2, gamma=0.9, rng=4)
    rng = np.random.default_rng(0)
    m1 = rng.dirichlet(np.ones(2), size=5)
    m2 = rng.dirichlet(np.ones(3), size=5)
    prod = tg.ProductPolicy.from_arrays([m1, m2])
    joint = tg.JointPolicy.from_array(prod.joint(), game.team_actions)
    assert ev.worst_case_value(game, prod).value == pytest.approx(ev.worst_case_value(game, joint).value,
                                                                    abs=1e-12)
    acts = rng.integers(0, [2, 3], size=(5, 4, 2))
    sig = tg.SignalPolicy.from_arrays([0.1, 0.2, 0.3, 0.4], acts, [2, 3])
    joint2 = tg.JointPolicy.from_array(sig.joint(), game.team_actions)
    assert ev.worst_case_value(game, sig).value == pytest.approx(ev.worst_case_value(game, joint2).value,
                                                                   abs=1e-12)


@pytest.mark.parametrize("successors", [1, 3])
def test_sparse_and_dense_paths_agree(monkeypatch, successors):
    game = tg.random_game(60, [2, 2], 3, gamma=0.95, successors=successors, rng=7)
    pol = tg.uniform_product_policy(game)
    adv = tg.AdversaryPolicy.from_array(np.full((60, 3), 1 / 3))
    dense = (ev.worst_case_value(game, pol), ev.team_best_response_value(game, adv),
             ev.policy_pair_value(game, pol, adv))
    # the limits are read where the code lives (documented in teamgames.evaluate's docstring)
    monkeypatch.setattr(ev.mdp, "DENSE_TRANSITION_LIMIT", 0)
    monkeypatch.setattr(ev.linear, "DENSE_SOLVE_LIMIT", 0)   # sparse LU or GMRES
    assert not isinstance(ev.adversary_mdp(game, pol.joint())[1], np.ndarray)  # the sparse path runs
    sparse = (ev.worst_case_value(game, pol), ev.team_best_response_value(game, adv),
              ev.policy_pair_value(game, pol, adv))
    for a, b in zip(dense, sparse, strict=True):
        np.testing.assert_allclose(a.values, b.values, atol=1e-10)
    assert sparse[0].residual <= 1e-10


def test_large_sparse_game_is_fast_and_certified():
    import time

    game = tg.random_game(3000, [3, 3], 3, gamma=0.95, successors=3, rng=1)
    pol = tg.uniform_product_policy(game)
    t0 = time.perf_counter()
    res = ev.worst_case_value(game, pol, max_error=1e-9)
    assert time.perf_counter() - t0 < 20  # generous: not a benchmark, a guard against O(S^3)
    assert res.error_bound <= 1e-9


def test_errors():
    game = tg.random_game(3, [2, 2], 2, rng=0)
    other = tg.random_game(4, [2, 2], 2, rng=0)
    with pytest.raises(PolicyValidationError):
        ev.worst_case_value(game, tg.uniform_product_policy(other))
    with pytest.raises(PolicyValidationError):
        ev.worst_case_value(game, "not a policy")  # type: ignore[arg-type]
    with pytest.raises(GameValidationError, match="exact"):
        ev.worst_case_value(game, tg.uniform_product_policy(game), exact_arithmetic=True)
    exact_game = tg.chain(2, 3, 2, "1/2")
    float_pol = tg.JointPolicy.from_array(np.full((2, 4), 0.25), (2, 2))
    with pytest.raises(PolicyValidationError, match="exact"):
        ev.worst_case_value(exact_game, float_pol, exact_arithmetic=True)
    with pytest.raises(PolicyValidationError):
        ev.policy_pair_value(game, tg.uniform_product_policy(game), tg.AdversaryPolicy.pure([0, 0], 2))
    with pytest.raises(NotCertifiedError):  # the rounding margin alone exceeds the smallest float
        ev.worst_case_value(game, tg.uniform_product_policy(game), max_error=5e-324)
    with pytest.raises(ParameterError, match="^max_error: "):
        ev.worst_case_value(game, tg.uniform_product_policy(game), max_error=-1.0)


def test_one_shot_game():
    # gamma = 0: the worst case is the stage minimum
    game = tg.normal_form([[3, 0], [0, 1]])
    pol = tg.JointPolicy.from_array([[Fraction(1, 4), Fraction(3, 4)]], (2,))
    res = ev.worst_case_value(game, pol, exact_arithmetic=True)
    assert res.exact == Fraction(3, 4)


# ---------------------------------------------------------------------------- exact.py
def test_exact_system_solve_matches_dense_fraction_solve():
    rng = np.random.default_rng(3)
    for n in (1, 2, 5, 8):
        P = rng.integers(0, 3, size=(n, n + 1))
        P[:, -1] += 1
        rows = [{c: Fraction(int(P[i, c]), int(P[i].sum())) for c in range(n) if P[i, c]} for i in range(n)]
        r = [Fraction(int(v), 7) for v in rng.integers(-5, 5, size=n)]
        g = Fraction(9, 10)
        V = ex.solve_discounted_system(rows, r, g)
        for i in range(n):
            assert V[i] == r[i] + g * sum((p * V[c] for c, p in rows[i].items()), Fraction(0))


def test_exact_mdp_from_a_bad_start_still_optimal():
    # two actions: stay with reward 1, or move to an absorbing state with reward 0
    reward = [[Fraction(1), Fraction(5)], [Fraction(0), Fraction(0)]]
    rows = [[{0: Fraction(1)}, {1: Fraction(1)}], [{1: Fraction(1)}, {1: Fraction(1)}]]
    sol = ex.solve_mdp_exact(reward, rows, Fraction(1, 2), sense="max", start=[1, 0])
    assert sol.values == [Fraction(5), Fraction(0)]
    sol = ex.solve_mdp_exact(reward, rows, Fraction(9, 10), sense="max", start=[1, 0])
    assert sol.values[0] == Fraction(10) and sol.policy[0] == 0


@given(st.lists(st.floats(0, 1), min_size=1, max_size=8))
def test_rationalize_distribution_is_exact(w):
    arr = np.array(w) + 1e-3
    arr /= arr.sum()
    q = ex.rationalize_distribution(arr, max_denominator=1000)
    assert sum(q) == 1 and all(v >= 0 for v in q)
    assert max(abs(float(a) - b) for a, b in zip(q, arr, strict=True)) <= 0.05
