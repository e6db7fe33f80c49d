"""First facts about the model; fuller validation tests live in test_game.py."""

from fractions import Fraction

import numpy as np

import teamgames as tg


def test_chain_structure_matches_definition():
    g = tg.chain(2, 3, 3, "1/2")
    assert g.is_exact and g.exact is not None and g.exact.discount == Fraction(1, 2)
    # from S1, the agreeing joint action (1,1) against adversary 1 moves to S2; others stay
    j = g.joint_index([1, 1])
    row = (0 * g.n_joint + j) * g.adversary_actions + 1
    assert g.transition_matrix[[row], :].toarray().tolist() == [[0.0, 1.0, 0.0]]
    # in the last state agreement ends the game: the row is empty
    last = (2 * g.n_joint + j) * g.adversary_actions + 1
    assert g.transition_matrix[[last], :].sum() == 0
    assert np.array_equal(g.reward_matrix[2].sum(axis=0), np.ones(2))
