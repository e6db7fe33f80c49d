"""The fast OpenSpiel import (integer codes in the walk, arithmetic once on arrays) gives the same
game as a slow, independent path: a step-by-step Fraction recursion over OpenSpiel's own states
(:func:`test_openspiel_input._reference`), compared on every state (its order and name), legal
count, reward, transition entry and initial probability; on goofspiel, a Kuhn-like card game with
perfect information, chance-heavy games, and games whose integer sums leave ``int64``."""

from __future__ import annotations

import itertools
from fractions import Fraction as F

import numpy as np
import pytest

pyspiel = pytest.importorskip("pyspiel")

from test_openspiel_input import _reference  # noqa: E402

import teamgames as tg  # noqa: E402
from teamgames.openspiel import _state_names, import_openspiel  # noqa: E402


def _efg(path, chance_layers, payoff):
    """A perfect-information EFG file: a chain of chance nodes (``chance_layers``: a list of
    outcome probability strings per layer), then player 1 and player 2 each choose one of two
    actions; ``payoff(draws, a1, a2)`` is player 1's payoff as written in the file (player 2 gets
    its negative)."""
    lines = ['EFG 2 R "chain" { "P1" "P2" }', '""']
    counter = {"c": 0, "p1": 0, "p2": 0, "t": 0}

    def walk(draws):
        k = len(draws)
        if k < len(chance_layers):
            counter["c"] += 1
            probs = chance_layers[k]
            outs = " ".join(f'"o{i}" {p}' for i, p in enumerate(probs))
            lines.append(f'c "" {counter["c"]} "" {{ {outs} }} 0')
            for i in range(len(probs)):
                walk((*draws, i))
            return
        counter["p1"] += 1
        lines.append(f'p "" 1 {counter["p1"]} "" {{ "a" "b" }} 0')
        for a1 in range(2):
            counter["p2"] += 1
            lines.append(f'p "" 2 {counter["p2"]} "" {{ "c" "d" }} 0')
            for a2 in range(2):
                counter["t"] += 1
                u = payoff(draws, a1, a2)
                minus = u[1:] if u.startswith("-") else f"-{u}"
                lines.append(f't "" {counter["t"]} "" {{ {u}, {minus} }}')

    walk(())
    path.write_text("\n".join(lines) + "\n")
    return f"efg_game(filename={path})"


def _kuhn_perfect_information(path):
    """Kuhn poker with the cards shown: chance deals player 1 one of J, Q, K (1/3 each), then
    player 2 one of the other two (1/2 each); pass/bet as in Kuhn poker.  With the cards seen, the
    player holding the higher card wins 1 (the other folds or checks), so the value is 0 by hand:
    P1 holds the higher card with probability 1/2."""
    cards = "JQK"
    lines = ['EFG 2 R "kuhn, cards shown" { "P1" "P2" }', '""',
             'c "" 1 "" { "J" 1/3 "Q" 1/3 "K" 1/3 } 0']
    n = {1: 0, 2: 0, "t": 0}

    def node(p):
        n[p] += 1
        return f'p "" {p} {n[p]} "" {{ "p" "b" }} 0'

    def end(u):
        n["t"] += 1
        return f't "" {n["t"]} "" {{ {u}, {-u} }}'

    for i, c1 in enumerate(cards):
        rest = [c for c in cards if c != c1]
        lines.append(f'c "" {2 + i} "" {{ "{rest[0]}" 1/2 "{rest[1]}" 1/2 }} 0')
        for c2 in rest:
            w = 1 if cards.index(c1) > cards.index(c2) else -1
            lines += [node(1), node(2), end(w), node(1), end(-1), end(2 * w),
                      node(2), end(1), end(2 * w)]
    path.write_text("\n".join(lines) + "\n")
    return f"efg_game(filename={path})"


def _assert_same(spec, team, adversary):
    nodes, counts, reward, trans, init = _reference(spec, team, adversary)
    imp = import_openspiel(spec, team=team, adversary=adversary)
    g = imp.game
    # the same states in the same (breadth-first, OpenSpiel player order) order, same names
    assert g.states == tuple(_state_names([(str(st), st.move_number()) for st in nodes]))
    assert [*g.team_actions, g.adversary_actions] == counts
    agents = [*team, adversary]
    for s, st in enumerate(nodes):
        sim = st.is_simultaneous_node()
        expect = tuple(max(1, len(st.legal_actions(p)) if sim or st.current_player() == p else 1)
                       for p in agents)
        assert imp.legal_counts[s] == expect
    S, J, B = g.n_states, g.n_joint, g.adversary_actions
    got_r = g.exact.reward.reshape((S, *counts))
    assert all(got_r[k] == v for k, v in reward.items())
    got_t = {}
    for r, c, v in zip(g.exact.transition_rows.tolist(), g.exact.transition_cols.tolist(),
                       g.exact.transition_values, strict=True):
        s, rest = divmod(r, J * B)
        got_t[(s, *(int(i) for i in np.unravel_index(rest, counts)), c)] = v
    assert got_t == {k: v for k, v in trans.items() if v != 0}
    assert list(g.exact.initial) == [init.get(s, F(0)) for s in range(S)]
    # the float data are the exact data rounded
    assert np.array_equal(g.reward_matrix, np.vectorize(float)(g.exact.reward).astype(float))
    return imp


@pytest.mark.parametrize("spec, team, adversary", [
    ("goofspiel(players=3,num_cards=3,imp_info=False,points_order=random)", [1, 2], 0),
    ("oshi_zumo(coins=3,size=1,horizon=4)", [0], 1),
    ("pig(horizon=4,winscore=4)", [1], 0),
    ("blotto(players=3,coins=3,fields=2)", [0, 2], 1),
    # members out of player order: the agents-order radix differs from OpenSpiel's product order
    ("goofspiel(players=3,num_cards=3,imp_info=False,points_order=descending)", [2, 0], 1),
    ("matching_pennies_3p", [2, 1], 0),
    ("markov_soccer(horizon=2)", [1], 0),        # chance: the ball's place and the move order
    ("pig(players=3,horizon=3,winscore=3)", [2, 0], 1),  # a die roll after every roll action
    ("nim(pile_sizes=2;3)", [1], 0),             # turn-based, with transpositions
    # rewards on the way (8 nodes have nonzero returns): the reward is the change from the base
    pytest.param("laser_tag(horizon=3,grid=S.\n.S)", [1], 0, marks=pytest.mark.slow),  # 6 s
])
def test_the_import_equals_the_step_by_step_layout(spec, team, adversary):
    _assert_same(spec, team, adversary)


def test_kuhn_with_the_cards_shown(tmp_path):
    spec = _kuhn_perfect_information(tmp_path / "kuhn.efg")
    imp = _assert_same(spec, [0], 1)
    # two chance layers: the deals have probability 1/3 * 1/2 = 1/6 each
    assert sorted(set(imp.game.exact.initial)) == [F(0), F(1, 6)]
    assert tg.solve_correlated(imp.game, exact=True).exact == 0


def test_integer_sums_beyond_int64_stay_exact(tmp_path):
    # five chance layers of {1/9973, 9972/9973}: the common denominator 9973^5 ~ 9.9e19 is above
    # 2^62, so the sums are done in Python integers; the payoffs have denominator 7
    layer = ["1/9973", "9972/9973"]
    spec = _efg(tmp_path / "deep.efg", [layer] * 5,
                lambda d, a1, a2: f"{sum(d) + 2 * a1 - a2}/7")
    imp = _assert_same(spec, [0], 1)
    assert F(1, 9973) ** 5 in set(imp.game.exact.initial)


def test_a_float_game_matches_float_arithmetic(tmp_path):
    # a payoff that is no small-denominator rational makes a float game; its numbers are the
    # step-by-step products and sums of OpenSpiel's floats
    spec = _efg(tmp_path / "float.efg", [["1/3", "2/3"], ["1/2", "1/2"]],
                lambda d, a1, a2: f"{0.1234567891 * (1 + d[0] + 2 * d[1]) + a1 - a2:.10f}")
    g = import_openspiel(spec, team=[0], adversary=1).game
    assert g.exact is None
    game = pyspiel.load_game(spec)
    root = game.new_initial_state()
    expect_init, expect_reward = [], []
    for (a, p), (b, q) in itertools.product(root.chance_outcomes(),
                                            [(0, 0.5), (1, 0.5)]):
        st = root.child(a).child(b)
        expect_init.append(q * p)
        for a1, a2 in itertools.product(range(2), range(2)):
            end = st.child(st.legal_actions()[a1])
            end = end.child(end.legal_actions()[a2])
            expect_reward.append(end.returns()[0])
    assert sorted(g.initial[g.initial > 0].tolist()) == pytest.approx(sorted(expect_init), abs=1e-15)
    # the decision states of player 1 come first (breadth first); their rewards are 0, and the
    # states of player 2 hold the terminal payoffs
    got = sorted(set(g.reward_matrix[g.reward_matrix != 0].tolist()))
    assert got == pytest.approx(sorted({x for x in expect_reward if x != 0}), abs=1e-12)


def test_state_names_follow_the_documented_rule():
    # one line per string (stripped lines joined by " | "); a line shared by several nodes gets
    # " (move k)", and one still shared " #i" by rank in the order found (openspiel module docs)
    keys = [("a\n b ", 1), ("a | b", 2), ("c\n", 0), (" a \n  b", 1)]
    assert _state_names(keys) == ["a | b (move 1) #1", "a | b (move 2)", "c", "a | b (move 1) #2"]
    assert _state_names([("x\ny", 3), ("z", 3)]) == ["x | y", "z"]


def test_the_layout_hands_over_the_distinct_values_once_each():
    # an exact import gives from_arrays codes into its distinct values (the fast path of
    # teamgames.coded_values); decoded, they are the imported game's exact data
    from teamgames.coded_values import CodedValues
    from teamgames.openspiel_enumerate import Enumerator
    from teamgames.openspiel_layout import layout

    spec = "goofspiel(players=3,num_cards=3,imp_info=False,points_order=random)"
    g = import_openspiel(spec, team=[0, 1], adversary=2).game
    lay = layout(Enumerator(pyspiel.load_game(spec), (0, 1, 2), 10_000).run())
    assert isinstance(lay.reward, CodedValues) and isinstance(lay.values, CodedValues)
    assert len(lay.reward.table) == len(set(g.exact.reward.reshape(-1).tolist()))
    assert lay.reward.decode().reshape(g.exact.reward.shape).tolist() == g.exact.reward.tolist()
    assert tuple(lay.values.decode().tolist()) == g.exact.transition_values
    assert tuple(lay.initial.decode().tolist()) == g.exact.initial
