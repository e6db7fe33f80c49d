"""Lumping states whose stages agree up to relabelling actions (teamgames.decentralized.lumping).

Facts checked, each for a reason of its own: a game built as two relabelled copies of a random game
(members exchanged, actions permuted) has every state lumped with its copy; the geometric symmetries
of pursuit's grid (its eight reflections and rotations and the exchange of the pursuers, computed
here from the cells' coordinates) map every state into its own class; the quotient's correlated
value, a second solver whose Bellman operator is invariant under the same relabellings, is the full
game's (within the certified intervals); a lifted policy's exact worst-case value is the quotient policy's, state by state;
the decentralized solve with and without lumping gives overlapping certified intervals; data equal
as floats but not as rationals are not lumped; bad options are refused by name.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest

import teamgames as tg
from teamgames.decentralized.lumping import find_lumping
from teamgames.errors import ParameterError
from teamgames.evaluate import worst_case_value
from teamgames.policy import ProductPolicy


def _doubled(n: int, seed: int, *, bump: Fraction | None = None) -> tg.TeamGame:
    """A random game on states ``0..n-1`` and its copy ``n..2n-1``, in which the members are exchanged
    and every action relabelled; from either copy of a state play moves to either copy of the next
    state with half the probability (so the copies are symmetric but not disconnected)."""
    rng = np.random.default_rng(seed)
    m, B = 2, 3
    R = [[[[Fraction(int(rng.integers(0, 7)), 6) for _ in range(B)] for _ in range(m)] for _ in range(m)]
         for _ in range(n)]
    nxt = rng.integers(0, n, size=(n, m, m, B, 2))
    pi, rho = [1, 0], [2, 0, 1]  # action relabelling (both members) and the adversary's
    reward = np.empty((2 * n, m, m, B), dtype=object)
    entries: dict[tuple[int, ...], Fraction] = {}
    for s, a0, a1, b in itertools.product(range(n), range(m), range(m), range(B)):
        reward[s, a0, a1, b] = R[s][a0][a1][b]
        # the copy: member 1 plays pi[a0] where member 0 played a0 (members exchanged)
        reward[n + s, pi[a1], pi[a0], rho[b]] = R[s][a0][a1][b]
        for t in nxt[s, a0, a1, b].tolist():
            for base, (c0, c1, cb) in ((0, (a0, a1, b)), (n, (pi[a1], pi[a0], rho[b]))):
                for copy in (0, n):
                    key = (base + s, c0, c1, cb, copy + t)
                    entries[key] = entries.get(key, Fraction(0)) + Fraction(1, 4)
    if bump is not None:
        reward[n, 0, 0, 0] += bump
    return tg.TeamGame.from_arrays(reward=reward, transition={"sparse": [[*k, p] for k, p in entries.items()]}, discount=Fraction(1, 2))


def test_a_relabelled_copy_is_lumped_with_its_original():
    n = 4
    game = _doubled(n, 0)
    lumping = find_lumping(game)
    assert lumping is not None and lumping.n_classes <= n
    for s in range(n):
        assert lumping.classes[s] == lumping.classes[n + s]
    # the quotient holds the representatives' stages and sums the transitions over classes
    q = lumping.quotient(game)
    assert q.n_states == lumping.n_classes and q.is_exact
    assert np.allclose(q.transition_matrix.sum(axis=1), 1.0)


def test_quotient_has_the_full_games_correlated_value():
    game = _doubled(4, 1)
    lumping = find_lumping(game)
    assert lumping is not None
    full = tg.solve_correlated(game, tol=1e-10)
    part = tg.solve_correlated(lumping.quotient(game), tol=1e-10)
    k = lumping.classes
    # state by state, the two certified intervals of the correlated value meet
    assert np.all(full.values_lower <= part.values_upper[k]) and np.all(part.values_lower[k] <= full.values_upper)
    assert full.lower <= part.upper and part.lower <= full.upper


def test_lifted_policy_has_the_quotient_policys_exact_worst_case_value():
    game = _doubled(5, 2)
    lumping = find_lumping(game)
    assert lumping is not None
    q = lumping.quotient(game)
    rng = np.random.default_rng(7)
    marg = []
    for m in q.team_actions:
        w = rng.integers(1, 5, size=(q.n_states, m))
        marg.append([[Fraction(int(v), int(row.sum())) for v in row] for row in w])
    policy = ProductPolicy.from_arrays(marg)
    on_q = worst_case_value(q, policy, exact_arithmetic=True).exact_values
    lifted = worst_case_value(game, lumping.lift_policy(policy), exact_arithmetic=True).exact_values
    assert on_q is not None and lifted is not None
    assert tuple(lifted) == tuple(on_q[k] for k in lumping.classes)


@pytest.mark.slow  # about 2 s: two solves
def test_decentralized_solve_with_and_without_lumping_agree():
    game = _doubled(2, 3)
    a = tg.solve_decentralized(game)
    b = tg.solve_decentralized(game, symmetry=False)
    assert a.status == b.status == "optimal"
    assert a.info["lumping"]["classes"] <= 2 and "lumping" not in b.info
    assert a.lower <= b.upper and b.lower <= a.upper
    # the lifted policy's value, evaluated again here, is the certified lower bound
    again = worst_case_value(game, a.team_policy, exact_arithmetic=True)
    assert again.exact == a.lower_exact and a.lower <= float(again.exact) <= a.upper


def test_equal_floats_but_unequal_rationals_are_not_lumped():
    n = 3
    game = _doubled(n, 4, bump=Fraction(1, 10**30))   # below the resolution of a float
    assert float(game.exact.reward[n, 0, 0]) == float(game.exact.reward[n, 0, 0] - Fraction(1, 10**30))
    lumping = find_lumping(game)
    assert lumping is None or lumping.classes[0] != lumping.classes[n]
    same = find_lumping(_doubled(n, 4))  # without the bump the copies are lumped
    assert same is not None and same.classes[0] == same.classes[n]


def _grid_maps(rows: int, cols: int) -> list:
    """The symmetries of the grid as maps of (row, col): the square's eight, the rectangle's four."""
    maps = [lambda r, c: (r, c), lambda r, c: (rows - 1 - r, c), lambda r, c: (r, cols - 1 - c),
            lambda r, c: (rows - 1 - r, cols - 1 - c)]
    if rows == cols:
        maps += [lambda r, c: (c, r), lambda r, c: (cols - 1 - c, r), lambda r, c: (c, rows - 1 - r),
                 lambda r, c: (cols - 1 - c, rows - 1 - r)]
    return maps


@pytest.mark.parametrize("shape", [(2, 3), pytest.param((3, 3), marks=pytest.mark.slow)])
def test_pursuit_grid_symmetries_map_each_state_into_its_class(shape):
    rows, cols = shape
    game = tg.pursuit_game(rows, cols, pursuers=2, gamma=Fraction(9, 10))
    lumping = find_lumping(game)
    assert lumping is not None
    index = {name: s for s, name in enumerate(game.states)}

    def cell(text: str) -> tuple[int, int]:
        r, c = text.strip("()").split(",")
        return int(r), int(c)

    orbits = set()
    for name, s in index.items():
        _, p1, p2, _, e = name.split()
        images = []
        for f in _grid_maps(rows, cols):
            q1, q2, ev = (f(*cell(x)) for x in (p1, p2, e))
            for a, b in ((q1, q2), (q2, q1)):  # and the pursuers exchanged
                image = f"P ({a[0]},{a[1]}) ({b[0]},{b[1]}) E ({ev[0]},{ev[1]})"
                assert lumping.classes[index[image]] == lumping.classes[s]
                images.append(index[image])
        orbits.add(min(images))
    assert lumping.n_classes <= len(orbits)


def test_bad_symmetry_option_is_refused_by_name():
    game = tg.prop1(2, 3, "1/2")
    with pytest.raises(ParameterError, match="symmetry"):
        tg.solve_decentralized(game, symmetry="yes")
    ends = tg.pursuit_game(1, 3, pursuers=1, max_steps=2, start=[0, 2])
    with pytest.raises(ParameterError, match="symmetry"):
        tg.solve_decentralized(ends, symmetry=True)


def test_dense_ids_by_counting_equal_numpy_unique_inverse():
    from teamgames.decentralized.lumping import _inverse

    rng = np.random.default_rng(5)
    for lo, hi, n in ((0, 10, 1000), (-50, 50, 300), (0, 10**12, 500), (7, 8, 20)):
        key = rng.integers(lo, hi, size=n)
        assert np.array_equal(_inverse(key), np.unique(key, return_inverse=True)[1].reshape(-1))
    rows = rng.integers(0, 3, size=(40, 4))
    assert np.array_equal(_inverse(rows, axis=0), np.unique(rows, axis=0, return_inverse=True)[1].reshape(-1))
