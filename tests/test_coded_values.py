"""Arrays given as codes into a table of values (:class:`teamgames.coded_values.CodedValues`) build
the same game as the decoded array ``table[codes]`` given entry by entry: the same float bits, the
same exact data, the same refusals with the same messages (the elementwise conversion of
:mod:`teamgames.game_data` is the reference, an independent path: it never sees the codes)."""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest

from teamgames.coded_values import CodedValues
from teamgames.errors import GameValidationError
from teamgames.game import TeamGame


def _data(seed, n_values, *, floats=False):
    """A random acyclic game (state s moves to states > s), as coded data: rewards drawn from a
    table of ``n_values`` distinct rationals (or floats), transition probabilities from a table
    that holds exact zeros, an initial distribution from a table of three values."""
    rng = np.random.default_rng(seed)
    S, m, B = 6, (2, 3), 2
    if floats:
        r_table = [float(x) for x in rng.normal(size=n_values)]
    else:
        r_table = [F(int(rng.integers(-50, 50)), int(rng.integers(1, 40))) for _ in range(n_values)]
    r_codes = rng.integers(0, n_values, size=(S, *m, B))
    p_table = [F(0), F(1, 4), F(1, 3), F(1, 6), F(0)]  # two zeros, dropped from the exact data
    rows, cols, codes = [], [], []
    n_rows = S * 6 * B
    for row in range(n_rows):
        s = row // (6 * B)
        for t in range(s + 1, min(s + 4, S)):  # at most 3 successors: 1/3 * 3 <= 1
            rows.append(row)
            cols.append(t)
            codes.append(int(rng.integers(0, len(p_table))) if t < s + 3 else 0)
    # the initial distribution 1/2, 1/4, 1/4 on states 0, 1, 2
    i_table, i_codes = [F(0), F(1, 2), F(1, 4)], np.array([1, 2, 2, 0, 0, 0])
    return (CodedValues(r_codes, r_table), np.array(rows), np.array(cols),
            CodedValues(np.array(codes), p_table), CodedValues(i_codes, i_table))


def _build(reward, rows, cols, values, initial, *, decode):
    if decode:
        reward, values, initial = reward.decode(), list(values.decode()), list(initial.decode())
    return TeamGame.from_arrays(reward=reward, transition=(rows, cols, values), discount=1,
                                initial=initial)


def _assert_identical(a, b):
    assert a.reward_matrix.tobytes() == b.reward_matrix.tobytes()
    pa, pb = a.transition_matrix, b.transition_matrix
    assert pa.data.tobytes() == pb.data.tobytes()
    assert np.array_equal(pa.indices, pb.indices) and np.array_equal(pa.indptr, pb.indptr)
    assert a.initial.tobytes() == b.initial.tobytes()
    assert (a.exact is None) == (b.exact is None)
    if a.exact is not None:
        ea, eb = a.exact, b.exact
        assert ea.reward.tolist() == eb.reward.tolist()
        assert all(type(x) is F for x in ea.reward.reshape(-1).tolist())
        assert np.array_equal(ea.transition_rows, eb.transition_rows)
        assert np.array_equal(ea.transition_cols, eb.transition_cols)
        assert ea.transition_values == eb.transition_values
        assert ea.initial == eb.initial


@pytest.mark.parametrize("seed, n_values", [(0, 1), (1, 7), (2, 300)])
def test_coded_data_build_the_game_of_the_decoded_arrays(seed, n_values):
    data = _data(seed, n_values)
    coded, plain = _build(*data, decode=False), _build(*data, decode=True)
    _assert_identical(coded, plain)
    # the exact zeros of the table are not kept: every exact entry is positive, and the float
    # rewards are the exact ones rounded (float() of each Fraction)
    assert all(v > 0 for v in coded.exact.transition_values)
    expect = np.array([float(x) for x in data[0].decode().reshape(-1)]).reshape(coded.reward_matrix.shape)
    assert coded.reward_matrix.tobytes() == expect.tobytes()


def test_a_float_table_builds_the_float_game_of_the_decoded_arrays():
    data = _data(3, 40, floats=True)
    coded, plain = _build(*data, decode=False), _build(*data, decode=True)
    assert coded.exact is None
    _assert_identical(coded, plain)


def test_table_values_of_every_accepted_kind():
    # ints, Fractions, "p/q" strings and a float that makes the game a float game
    table = [0, F(1, 3), "2/7", -4]
    reward = CodedValues(np.array([[[0, 1], [2, 3]]]), table)
    trans = (np.array([0, 1]), np.array([0, 0]), CodedValues(np.array([0, 0]), ["0"]))
    g = TeamGame.from_arrays(reward=reward, transition=trans, discount="1/2")
    assert g.exact.reward.reshape(-1).tolist() == [0, F(1, 3), F(2, 7), -4]
    assert g.exact.transition_values == ()
    g2 = TeamGame.from_arrays(reward=CodedValues(reward.codes, [*table[:3], 0.5]),
                              transition=trans, discount="1/2")
    assert g2.exact is None and g2.reward_matrix.reshape(-1).tolist() == [0, 1 / 3, 2 / 7, 0.5]


def _message(**fields):
    with pytest.raises(GameValidationError) as info:
        TeamGame.from_arrays(discount="1/2", **fields)
    return str(info.value)


_TRANS = (np.array([0]), np.array([0]), [F(1, 2)])


@pytest.mark.parametrize("bad, other, named", [
    (float("nan"), float("-inf"), "reward[0, 1, 0]: nan is not a finite number"),
    (float("inf"), float("nan"), "reward[0, 1, 0]: inf is not a finite number"),
    ("1/0", "y", "reward[0, 1, 0]"),
    ("x", "y", "reward[0, 1, 0]"),
    (F(10**400), "y", "reward[0, 1, 0]: entry Fraction(1"),
])
def test_a_bad_table_value_is_refused_naming_its_first_entry(bad, other, named):
    # the bad value sits at table[3], held first (in C order) by entry [0, 1, 0]; table[2] is
    # also bad but held only later (entry [0, 1, 1]), and table[4] is bad and held by no entry
    codes = np.array([[[0, 1], [3, 2]]])
    table = [F(1), F(1, 2), other, bad, float("nan")]
    coded = _message(reward=CodedValues(codes, table), transition=_TRANS)
    plain = _message(reward=CodedValues(codes, table).decode(), transition=_TRANS)
    assert coded == plain
    assert named in coded


def test_an_unused_bad_table_value_is_never_read():
    reward = CodedValues(np.array([[[0, 1]]]), [F(1), F(2), float("nan"), "junk"])
    g = TeamGame.from_arrays(reward=reward, transition=(np.array([0]), np.array([0]), [F(0)]),
                             discount="1/2")
    assert g.exact.reward.reshape(-1).tolist() == [1, 2]


@pytest.mark.parametrize("p, named", [
    (F(3, 2), "transition[0, 0, 1, 0]: probability 1.5 is outside [0, 1]"),
    (-0.25, "transition[0, 0, 1, 0]: probability -0.25 is outside [0, 1]"),
    (float("nan"), "transition[1]: nan is not a finite number"),
])
def test_a_bad_probability_in_a_table_is_refused_as_elementwise(p, named):
    rows, cols = np.array([0, 1, 1]), np.array([0, 0, 0])
    values = CodedValues(np.array([0, 1, 0]), [F(1, 4), p])
    reward = np.zeros((1, 1, 2), dtype=np.int64)
    coded = _message(reward=reward, transition=(rows, cols, values))
    plain = _message(reward=reward, transition=(rows, cols, list(values.decode())))
    assert coded == plain == named


def test_rows_above_one_and_a_bad_initial_sum_are_refused_as_elementwise():
    rows, cols = np.array([0, 0, 0]), np.array([0, 0, 0])
    values = CodedValues(np.array([0, 1, 1]), [F(1, 2), F(1, 3)])  # 1/2 + 2/3 > 1
    reward = np.zeros((1, 1, 1), dtype=np.int64)
    coded = _message(reward=reward, transition=(rows, cols, values))
    assert coded == _message(reward=reward, transition=(rows, cols, list(values.decode())))
    assert coded == "transition[0, 0, 0]: probabilities sum to more than 1"
    init = CodedValues(np.array([0, 1, 1]), [F(1, 2), F(1, 3)])  # sums to 7/6
    reward3 = np.zeros((3, 1, 1), dtype=np.int64)
    coded = _message(reward=reward3, transition=_TRANS, initial=init)
    assert coded == _message(reward=reward3, transition=_TRANS, initial=list(init.decode()))
    assert coded == "initial: probabilities sum to 7/6, not 1"


@pytest.mark.parametrize("codes, named", [
    (np.array([[[0, 2]]]), "reward[0, 0, 1]: code 2 is not an index of the table of 2 values"),
    (np.array([[[-1, 0]]]), "reward[0, 0, 0]: code -1 is not an index of the table of 2 values"),
    (np.array([[[0.0, 1.0]]]), "reward: codes must be integers, got dtype float64"),
])
def test_bad_codes_are_refused_by_name(codes, named):
    assert _message(reward=CodedValues(codes, [F(0), F(1)]), transition=_TRANS) == named


def test_a_transition_table_of_another_shape_is_refused():
    values = CodedValues(np.array([[0], [0]]), [F(1, 2)])
    msg = _message(reward=np.zeros((1, 1, 2), dtype=np.int64),
                   transition=(np.array([0, 1]), np.array([0, 0]), values))
    assert msg == "transition: (rows, cols, values) must be 1-D of one length"


def test_an_empty_transition_table_builds_a_game_that_ends_at_once():
    g = TeamGame.from_arrays(reward=CodedValues(np.zeros((1, 1, 1), dtype=np.int64), ["1/3"]),
                             transition=(np.array([], dtype=np.int64), np.array([], dtype=np.int64),
                                         CodedValues([], [])), discount=1)
    assert g.exact.reward.reshape(-1).tolist() == [F(1, 3)] and g.transition_matrix.nnz == 0
