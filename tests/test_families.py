"""Built-in games against their definitions: the paper's chain (Appendix A.2), normal form, random."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

import teamgames as tg
from teamgames.errors import GameValidationError, ResourceLimitError


def _chain_by_definition(m: int, n: int, k: int):
    """Reward and transition of the k-step game, written out from Appendix A.2 of the paper.

    ``r(S_i, a) = 0`` for ``i < k``; ``r(S_k, a) = 1`` iff ``a_1 = .. = a_n``.  ``T(S_i, a) = S_{i+1}``
    on agreement (``S_{k+1}`` is the end of the game), otherwise ``S_i``.
    """
    reward = {}
    moves = {}
    for i in range(k):
        for a in itertools.product(range(m), repeat=n):  # a[-1] is the adversary
            agree = len(set(a)) == 1
            reward[(i, a)] = 1 if (agree and i == k - 1) else 0
            moves[(i, a)] = (i + 1 if i + 1 < k else None) if agree else i
    return reward, moves


@pytest.mark.parametrize("m, n, k", [(1, 2, 1), (2, 2, 2), (3, 2, 3), (2, 3, 2), (2, 4, 3), (3, 3, 1),
                                     (1, 5, 2)])
def test_chain_matches_the_papers_definition(m, n, k):
    g = tg.chain(m, n, k, "9/10")
    assert g.n_states == k and g.n_agents == n and g.team_actions == (m,) * (n - 1)
    assert g.adversary_actions == m and g.states == tuple(f"S{i + 1}" for i in range(k))
    assert g.initial.tolist() == [1.0] + [0.0] * (k - 1) and g.exact.discount == Fraction(9, 10)
    reward, moves = _chain_by_definition(m, n, k)
    R = g.reward_tensor()
    P = g.transition_dense()
    for (i, a), r in reward.items():
        assert R[(i, *a)] == r
        expected = np.zeros(k)
        if moves[(i, a)] is not None:
            expected[moves[(i, a)]] = 1
        assert P[(i, *a)].tolist() == expected.tolist()
    # exact data agree with the floats
    assert g.exact.reward.astype(float).tolist() == g.reward_matrix.tolist()


def test_prop1_is_the_two_state_chain():
    p, c = tg.prop1(3, 3, "1/2"), tg.chain(3, 3, 2, "1/2")
    assert p.name.startswith("prop1") and p.n_states == 2
    assert np.array_equal(p.reward_matrix, c.reward_matrix)
    assert (p.transition_matrix != c.transition_matrix).nnz == 0 and p.exact.discount == Fraction(1, 2)


@pytest.mark.parametrize("gamma, exact", [("9/10", True), (Fraction(1, 3), True), (0, True), (0.5, False)])
def test_chain_discount_forms(gamma, exact):
    g = tg.chain(2, 2, 2, gamma)
    assert g.is_exact == exact and g.discount == float(Fraction(gamma) if isinstance(gamma, str) else gamma)


@pytest.mark.parametrize("args, exc, pattern", [
    ((0, 2, 2), GameValidationError, "^m: expected an integer >= 1"),
    ((2, 1, 2), GameValidationError, "^n: expected an integer >= 2"),
    ((2, 2, 0), GameValidationError, "^k: expected an integer >= 1"),
    ((2.0, 2, 2), GameValidationError, "^m"),
    ((True, 2, 2), GameValidationError, "^m"),
    ((50, 6, 2), ResourceLimitError, "too large"),
])
def test_chain_refuses_bad_parameters(args, exc, pattern):
    with pytest.raises(exc, match=pattern):
        tg.chain(*args)


def test_chain_refuses_bad_discount():
    with pytest.raises(GameValidationError, match="^discount"):
        tg.chain(2, 2, 2, "1")
    with pytest.raises(GameValidationError, match="^discount"):
        tg.chain(2, 2, 2, "0.9.1")


# ---------------------------------------------------------------------------- normal form
def test_normal_form_is_one_shot():
    pay = np.array([[[1, 0], [0, 2]], [[3, 0], [-1, 1]]])  # two members with 2 actions, adversary 2
    g = tg.normal_form(pay)
    assert g.n_states == 1 and g.team_actions == (2, 2) and g.adversary_actions == 2
    assert g.discount == 0 and g.transition_matrix.nnz == 0 and g.is_exact
    assert g.reward_tensor()[0].tolist() == pay.tolist()


def test_normal_form_keeps_rationals_and_refuses_bad_payoffs():
    g = tg.normal_form([[1, "1/3"], [0, 1]])
    assert g.exact.reward[0, 0, 1] == Fraction(1, 3)
    with pytest.raises(GameValidationError, match="^payoff"):
        tg.normal_form([1, 2])
    with pytest.raises(GameValidationError, match="^payoff: nested lists are ragged"):
        tg.normal_form([[1, 2], [3]])


# ---------------------------------------------------------------------------- random games
@settings(max_examples=examples(20))
@given(st.integers(1, 6), st.lists(st.integers(1, 3), min_size=1, max_size=3), st.integers(1, 3),
       st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.25]))
def test_random_game_rows_and_reproducibility(n_states, team, adv, seed, end):
    g1 = tg.random_game(n_states, team, adv, rng=seed, end_probability=end)
    g2 = tg.random_game(n_states, team, adv, rng=np.random.default_rng(seed), end_probability=end)
    assert np.array_equal(g1.reward_matrix, g2.reward_matrix)
    assert (g1.transition_matrix != g2.transition_matrix).nnz == 0
    np.testing.assert_allclose(g1.continue_probability, 1 - end, atol=1e-12)
    assert g1.reward_matrix.min() >= 0 and g1.reward_matrix.max() <= 1
    assert not g1.is_exact and g1.discount == 0.9


@settings(max_examples=examples(15))
@given(st.integers(2, 40), st.data())
def test_random_game_successor_counts(n_states, data):
    succ = data.draw(st.integers(1, n_states))
    g = tg.random_game(n_states, [2, 2], 2, successors=succ, rng=data.draw(st.integers(0, 10**6)))
    P = g.transition_matrix.tocsr()
    counts = np.diff(P.indptr)
    assert np.all(counts == succ)          # exactly `succ` distinct successors in every row
    np.testing.assert_allclose(g.continue_probability, 1.0, atol=1e-12)


def test_random_game_seeds_differ_and_large_sparse_game_is_cheap():
    a, b = tg.random_game(5, [2], 2, rng=1), tg.random_game(5, [2], 2, rng=2)
    assert not np.array_equal(a.reward_matrix, b.reward_matrix)
    big = tg.random_game(2000, [3, 3, 3], 3, successors=3, rng=0)
    assert big.transition_matrix.nnz == 2000 * 27 * 3 * 3


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(n_states=0, team_actions=[2], adversary_actions=2), "^n_states"),
    (dict(n_states=2, team_actions=[], adversary_actions=2), "^team_actions"),
    (dict(n_states=2, team_actions=[2, 0], adversary_actions=2), r"^team_actions\[1\]"),
    (dict(n_states=2, team_actions=[2], adversary_actions=0), "^adversary_actions"),
    (dict(n_states=2, team_actions=[2], adversary_actions=2, successors=3), "^successors"),
    (dict(n_states=2, team_actions=[2], adversary_actions=2, end_probability=1.5), "^end_probability"),
    (dict(n_states=2, team_actions=[2], adversary_actions=2, gamma=1.0), "^discount"),
])
def test_random_game_refuses_bad_parameters(kwargs, pattern):
    with pytest.raises(GameValidationError, match=pattern):
        tg.random_game(**kwargs, rng=0)


def test_random_game_too_large_dense_is_refused():
    with pytest.raises(ResourceLimitError, match="successors"):
        tg.random_game(20000, [3, 3, 3], 3, rng=0)
