"""Cross-checks between the tree model and the stochastic model, and against outside solvers.

Facts that hold for independent reasons:

* where every member sees the state (perfect information, moves hidden only within a step), the
  team correlates as well ex ante as with communication, and both equal the stochastic model's
  ``E_cor`` (backward induction of the stage correlated LPs): a game imported both ways, or a
  stochastic game unfolded into its tree, gives TMECom = TMECor = E_cor exactly;
* a team of one is a two-player zero-sum game: both team values are its value, which OpenSpiel's
  own sequence-form LP computes independently, and which for Kuhn poker is -1/18 (Kuhn 1950);
* TMECor <= TMECom always (communication can imitate any ex-ante correlation).
"""

from __future__ import annotations

import random
import warnings
from fractions import Fraction

import pytest

from teamgames.correlated import solve_correlated as solve_stochastic
from teamgames.game import TeamGame
from teamgames.tree.communication import solve_communication
from teamgames.tree.correlated import solve_correlated
from teamgames.tree.from_stochastic import tree_from_stochastic, tree_size

pyspiel = pytest.importorskip("pyspiel")


def _both(tree):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # HiGHS option notices
        return solve_communication(tree, exact=True), solve_correlated(tree, exact=True)


def two_step_game(seed: int) -> TeamGame:
    """An acyclic exact game: two members x 2 actions, adversary 2; S0 -> S1/S2 -> end.

    From S0 the next state depends on the joint action, with some mass ending the game; S1 and S2
    end after one more step (their rows are all zero).
    """
    rng = random.Random(seed)
    S, J, B = 3, 4, 2
    reward = [[[[Fraction(rng.randint(-4, 4), rng.choice((1, 2, 3))) for _ in range(B)]
                for _ in range(2)] for _ in range(2)] for _ in range(S)]
    entries = []
    for a1 in range(2):
        for a2 in range(2):
            for b in range(B):
                p1 = Fraction(rng.randint(0, 4), 8)
                p2 = Fraction(rng.randint(0, 4), 8)
                entries += [[0, a1, a2, b, 1, p1], [0, a1, a2, b, 2, p2]]
    del J
    return TeamGame.from_arrays(reward=reward, transition={"sparse": entries}, discount=1,
                                initial=[Fraction(2, 3), Fraction(1, 3), 0], states=["S0", "S1", "S2"],
                                name=f"two-step {seed}")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_unfolded_stochastic_game_has_tmecom_tmecor_equal_to_ecor(seed):
    game = two_step_game(seed)
    tree = tree_from_stochastic(game)
    assert tree.n_nodes == tree_size(game)
    e_cor = solve_stochastic(game, exact=True).exact
    com, cor = _both(tree)
    assert com.exact == cor.exact == e_cor


def test_unfolded_pursuit_with_a_horizon():
    from teamgames.pursuit import pursuit_game

    for rows, cols, steps, pursuers in ((2, 2, 2, 1), (1, 3, 2, 1)):
        game = pursuit_game(rows, cols, max_steps=steps, pursuers=pursuers)
        com, cor = _both(tree_from_stochastic(game))
        assert com.exact == cor.exact == solve_stochastic(game, exact=True).exact


@pytest.mark.slow
def test_unfolded_pursuit_two_pursuers():
    from teamgames.pursuit import pursuit_game

    game = pursuit_game(1, 3, max_steps=2, pursuers=2)
    com, cor = _both(tree_from_stochastic(game))
    assert com.exact == cor.exact == solve_stochastic(game, exact=True).exact


def _goofspiel_both_ways(cards: int) -> None:
    from teamgames.openspiel import from_openspiel
    from teamgames.openspiel_tree import import_openspiel_tree

    spec = f"goofspiel(players=3,imp_info=False,num_cards={cards})"
    e_cor = solve_stochastic(from_openspiel(spec, team=[0, 1], adversary=2), exact=True).exact
    com, cor = _both(import_openspiel_tree(spec, team=[0, 1], adversary=2))
    assert com.exact == cor.exact == e_cor


@pytest.mark.slow
def test_goofspiel_perfect_information_three_cards_both_ways():
    _goofspiel_both_ways(3)


@pytest.mark.slow  # about 3 minutes: 653,141 tree nodes and the stochastic import, all exact
def test_goofspiel_perfect_information_four_cards_both_ways():
    _goofspiel_both_ways(4)


@pytest.mark.slow
def test_team_of_one_is_the_zero_sum_value_of_kuhn_poker():
    from open_spiel.python.algorithms import sequence_form_lp

    from teamgames.openspiel_tree import import_openspiel_tree

    for team, adversary, value in (([0], 1, Fraction(-1, 18)), ([1], 0, Fraction(1, 18))):
        com, cor = _both(import_openspiel_tree("kuhn_poker", team=team, adversary=adversary))
        assert com.exact == cor.exact == value
        lp = sequence_form_lp.solve_zero_sum_game(pyspiel.load_game("kuhn_poker"))
        assert abs(float(lp[team[0]]) - float(value)) < 1e-6  # OpenSpiel's LP (ECOS, floats)


@pytest.mark.slow
@pytest.mark.parametrize("adversary", [0, 1, 2])
def test_kuhn_three_players_correlated_at_most_communication(adversary):
    from teamgames.openspiel_tree import import_openspiel_tree

    team = [p for p in range(3) if p != adversary]
    com, cor = _both(import_openspiel_tree("kuhn_poker(players=3)", team=team, adversary=adversary))
    assert com.gap <= 1e-9 and cor.gap <= 1e-9
    assert cor.exact is not None and com.exact is not None and cor.exact <= com.exact
