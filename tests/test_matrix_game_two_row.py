"""Two-row matrix games in closed form (:func:`teamgames.matrix_game.two_row_strategies`).

Facts checked: the enumerated strategy's value equals the value HiGHS finds for the same LP (a
second algorithm) on random games, and is never beaten by any point of a fine grid over ``p``
(brute force); on games solved on paper it returns the paper's strategy and value; the correlated
stage bound built from the closed-form adversary mix (two adversary actions) is at least the
correlated value and within rounding of it.
"""

from __future__ import annotations

import numpy as np
import pytest

from teamgames.decentralized.parallel import correlated_upper_bounds
from teamgames.errors import GameValidationError
from teamgames.matrix_game import solve_matrix_games, two_column_strategies, two_row_strategies


@pytest.mark.parametrize("B", [1, 2, 3, 7])
def test_two_row_value_matches_highs_and_brute_force(B):
    rng = np.random.default_rng(B)
    Q = rng.integers(-5, 6, size=(40, 2, B)).astype(np.float64)
    x, lower = two_row_strategies(Q)
    assert np.allclose(x.sum(axis=1), 1.0) and (x >= 0).all()
    assert np.allclose(lower, np.einsum("sj,sjb->sb", x, Q).min(axis=1), atol=0)
    ref = solve_matrix_games(Q, backend="highs")
    assert np.allclose(lower, ref.lower, atol=1e-9)
    p = np.linspace(0.0, 1.0, 2001)
    grid = (Q[:, 1, None, :] + p[None, :, None] * (Q[:, 0, None, :] - Q[:, 1, None, :])).min(axis=2)
    assert (grid.max(axis=1) <= lower + 1e-12).all()


def test_two_row_games_solved_on_paper():
    # matching pennies; [[3, -1], [-1, 1]]: 3p - (1 - p) = -p + (1 - p) at p = 1/3, value 1/3;
    # a dominant first row; the row player alone (one column): the better row
    Q = np.array([[[1.0, 0.0], [0.0, 1.0]],
                  [[3.0, -1.0], [-1.0, 1.0]],
                  [[2.0, 5.0], [1.0, 1.0]]])
    x, lower = two_row_strategies(Q)
    assert np.allclose(x, [[0.5, 0.5], [1 / 3, 2 / 3], [1.0, 0.0]], atol=1e-15)
    assert np.allclose(lower, [0.5, 1 / 3, 2.0], atol=1e-15)
    x1, low1 = two_row_strategies(np.array([[[1.0], [4.0]]]))
    assert x1.tolist() == [[0.0, 1.0]] and low1.tolist() == [4.0]


def test_two_row_parallel_lines_have_no_crossing():
    # every column has the same slope: no crossing point, the better end wins
    Q = np.array([[[1.0, 3.0], [0.0, 2.0]]])
    x, lower = two_row_strategies(Q)
    assert x.tolist() == [[1.0, 0.0]] and lower.tolist() == [1.0]


def test_two_row_refuses_other_shapes():
    with pytest.raises(GameValidationError, match="Q"):
        two_row_strategies(np.zeros((3, 3, 2)))


def test_correlated_bound_with_two_adversary_actions_is_the_correlated_value():
    rng = np.random.default_rng(7)
    Q = rng.uniform(-1, 1, size=(30, 5, 2))
    bound = correlated_upper_bounds(Q)
    val = solve_matrix_games(Q, backend="highs")
    assert (bound >= val.lower - 1e-12).all()       # a proven bound on the correlated value
    assert np.allclose(bound, val.lower, atol=1e-9)


@pytest.mark.parametrize("K", [1, 2, 4, 8])
def test_two_column_strategies_match_highs(K):
    rng = np.random.default_rng(10 + K)
    for _ in range(25):
        G = rng.integers(-4, 5, size=(K, 2)).astype(np.float64)
        mu, lam = two_column_strategies(G)
        assert (mu >= 0).all() and (lam >= 0).all()
        assert abs(mu.sum() - 1) < 1e-15 and abs(lam.sum() - 1) < 1e-15
        ref = solve_matrix_games(G[None], backend="highs")
        lower = (mu @ G).min()             # the team's guarantee with mu
        upper = (G @ lam).max()            # the adversary's guarantee with lam
        assert abs(lower - ref.lower[0]) < 1e-9 and abs(upper - ref.upper[0]) < 1e-9


def test_two_column_strategies_on_paper():
    # rows (3, -1), (-1, 1), (0, 0): the first two mix as in [[3, -1], [-1, 1]], value 1/3 > 0
    mu, lam = two_column_strategies(np.array([[3.0, -1.0], [-1.0, 1.0], [0.0, 0.0]]))
    assert np.allclose(mu, [1 / 3, 2 / 3, 0.0], atol=1e-15)
    assert np.allclose(lam, [1 / 3, 2 / 3], atol=1e-15)
