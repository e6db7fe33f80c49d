"""Team policies: the joint distribution each kind induces, exactness, and validation."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples, games, team_policies

import teamgames as tg
from teamgames.errors import PolicyValidationError

F = Fraction


@settings(max_examples=examples(30))
@given(st.data())
def test_joint_of_a_product_policy_is_the_outer_product(data):
    game = data.draw(games(max_states=3, max_members=4, max_actions=3))
    pol = data.draw(team_policies(game, kind="product"))
    joint = pol.joint()
    for s in range(game.n_states):
        # the outer product of the members' marginals, member 0 slowest (C order)
        outer = pol.marginals[0][s]
        for m in pol.marginals[1:]:
            outer = np.multiply.outer(outer, m[s])
        np.testing.assert_allclose(joint[s], outer.reshape(-1), atol=1e-15)
        for j, a in enumerate(itertools.product(*map(range, game.team_actions))):
            assert joint[s, j] == pytest.approx(np.prod([pol.marginals[i][s, ai] for i, ai in enumerate(a)]))
    np.testing.assert_allclose(joint.sum(axis=1), 1.0, atol=1e-12)


def test_exact_product_joint_is_exact():
    pol = tg.ProductPolicy.from_arrays([[[F(1, 3), F(2, 3)]], [[F(1, 4), F(1, 4), F(1, 2)]]])
    assert pol.is_exact
    assert pol.joint(exact=True).tolist() == [[F(1, 12), F(1, 12), F(1, 6), F(1, 6), F(1, 6), F(1, 3)]]


@settings(max_examples=examples(30))
@given(st.data())
def test_signal_policy_joint_by_enumeration(data):
    game = data.draw(games(max_states=3, max_members=3, max_actions=3))
    pol = data.draw(team_policies(game, kind="signal", exact=True))
    joint = pol.joint(exact=True)
    combos = list(itertools.product(*map(range, game.team_actions)))
    for s in range(game.n_states):
        for j, a in enumerate(combos):
            expected = sum((pol.exact_level_probs[k] for k in range(pol.n_levels)
                            if tuple(pol.actions[s, k]) == a), F(0))
            assert joint[s, j] == expected
    np.testing.assert_allclose(pol.joint(), joint.astype(float), atol=1e-15)


def test_signal_policy_with_a_fair_coin_correlates_the_team():
    pol = tg.SignalPolicy.from_arrays([F(1, 2), F(1, 2)], [[[0, 0], [1, 1]]], [2, 2])
    assert pol.joint(exact=True).tolist() == [[F(1, 2), 0, 0, F(1, 2)]]
    assert pol.kind == "signal" and pol.n_levels == 2


def test_joint_policy_exact_and_float():
    ex = tg.JointPolicy.from_array([[F(1, 2), F(1, 2)]], [2])
    assert ex.is_exact and ex.joint(exact=True).tolist() == [[F(1, 2), F(1, 2)]]
    fl = tg.JointPolicy.from_array(np.array([[0.5, 0.5]]), [2])
    assert not fl.is_exact
    with pytest.raises(PolicyValidationError, match="no exact probabilities"):
        fl.joint(exact=True)


@pytest.mark.parametrize("build, pattern", [
    (lambda: tg.JointPolicy.from_array([[0.5, 0.6]], [2]), r"joint policy\[0\]: probabilities sum to 1\.1"),
    (lambda: tg.JointPolicy.from_array([[F(1, 2), F(1, 3)]], [2]), r"joint policy\[0\]: probabilities sum to 5/6"),
    (lambda: tg.JointPolicy.from_array([[1.5, -0.5]], [2]), r"joint policy\[0, 0\]: probability 1\.5"),
    (lambda: tg.JointPolicy.from_array([[0.5, float("nan")]], [2]), r"joint policy\[0, 1\]: not a finite"),
    (lambda: tg.JointPolicy.from_array([[0.5, 0.5]], [3]), r"joint policy: expected shape \[S, 3\]"),
    (lambda: tg.ProductPolicy.from_arrays([]), "at least one member"),
    (lambda: tg.ProductPolicy.from_arrays([[[1, 0]], [[1], [1]]]), "disagree on the number of states"),
    (lambda: tg.ProductPolicy.from_arrays([[[1, 0]], [[F(1, 2), F(1, 3), F(1, 3)]]]),
     r"product policy member 1\[0\]: probabilities sum"),
    (lambda: tg.SignalPolicy.from_arrays([0.5, 0.4], [[[0], [1]]], [2]), "signal level probabilities"),
    (lambda: tg.SignalPolicy.from_arrays([0.5, 0.5], [[[0], [2]]], [2]),
     r"signal policy actions\[0\]\[1\]\[0\]: action 2 not in \[0, 2\)"),
    (lambda: tg.SignalPolicy.from_arrays([1], [[[0.5]]], [2]), "must be integers"),
    (lambda: tg.SignalPolicy.from_arrays([1], [[0, 1]], [2]), r"expected shape \[S, 1, 1\]"),
])
def test_policy_validation(build, pattern):
    with pytest.raises(PolicyValidationError, match=pattern):
        build()


def test_check_fits_refuses_another_games_policy():
    g = tg.chain(2, 3, 2, "1/2")
    tg.uniform_product_policy(g).check_fits(g)
    with pytest.raises(PolicyValidationError, match="the game needs"):
        tg.uniform_product_policy(tg.chain(2, 3, 3, "1/2")).check_fits(g)
    with pytest.raises(PolicyValidationError, match="team_actions"):
        tg.JointPolicy.from_array(np.full((2, 4), 0.25), [4]).check_fits(g)


def test_uniform_product_policy_is_exactly_uniform():
    g = tg.random_game(2, [2, 3], 2, rng=0)
    pol = tg.uniform_product_policy(g)
    assert pol.is_exact and pol.joint(exact=True).tolist() == [[F(1, 6)] * 6] * 2


def test_policies_are_read_only():
    pol = tg.JointPolicy.from_array(np.array([[0.5, 0.5]]), [2])
    with pytest.raises(ValueError):
        pol.probs[0, 0] = 1.0


def test_adversary_policy_pure_and_validation():
    adv = tg.AdversaryPolicy.pure([1, 0], 3)
    assert adv.exact_probs.tolist() == [[0, 1, 0], [1, 0, 0]]
    with pytest.raises(PolicyValidationError, match=r"adversary policy\[1\]"):
        tg.AdversaryPolicy.from_array([[1, 0], [F(1, 2), F(1, 3)]])
    g = tg.chain(2, 2, 2, "1/2")
    with pytest.raises(PolicyValidationError, match="adversary policy: shape"):
        adv.check_fits(g)
