"""Game and policy files: round trips, the documented examples, and every malformed input refused."""

from __future__ import annotations

import json
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import (
    examples,
    game_specs,
    games,
    invalid_game_objects,
    invalid_policy_objects,
    team_policies,
)

import teamgames as tg
from teamgames import io
from teamgames.errors import FormatError, GameValidationError, PolicyValidationError, ResourceLimitError

DOCS = Path(__file__).resolve().parent.parent / "docs" / "reference" / "formats.md"


def _exact_transition(game: tg.TeamGame) -> dict[tuple[int, int], Fraction]:
    assert game.exact is not None
    out: dict[tuple[int, int], Fraction] = {}
    for r, c, v in zip(game.exact.transition_rows.tolist(), game.exact.transition_cols.tolist(),
                       game.exact.transition_values, strict=True):
        out[(r, c)] = out.get((r, c), Fraction(0)) + v
    return {k: v for k, v in out.items() if v != 0}


def assert_same_game(a: tg.TeamGame, b: tg.TeamGame) -> None:
    """Same data, bit for bit (floats) and exactly (rationals)."""
    assert a.states == b.states and a.name == b.name
    assert a.team_actions == b.team_actions and a.adversary_actions == b.adversary_actions
    assert a.discount == b.discount
    assert np.array_equal(a.reward_matrix, b.reward_matrix)
    assert np.array_equal(a.initial, b.initial)
    assert (a.transition_matrix != b.transition_matrix).nnz == 0
    assert a.is_exact == b.is_exact
    if a.exact is not None and b.exact is not None:
        assert a.exact.discount == b.exact.discount
        assert a.exact.initial == b.exact.initial
        assert a.exact.reward.tolist() == b.exact.reward.tolist()
        assert _exact_transition(a) == _exact_transition(b)


# ---------------------------------------------------------------------------- round trips
@settings(max_examples=examples(100))
@given(game_specs(), st.sampled_from(["auto", "dense", "sparse"]))
def test_game_round_trip_is_exact(tmp_path_factory, spec, form):
    game = spec.build()
    path = tmp_path_factory.mktemp("rt") / "g.json"
    io.save_game(game, path, transition_form=form)
    back = io.load_game(path)
    assert_same_game(game, back)
    if spec.exact:
        # every number in an exact game's file is an int or a "p/q" string, never a float
        text = path.read_text()
        assert not re.search(r"\d\.\d|e-?\d", text.split('"states"')[1]), "float in an exact file"


@settings(max_examples=examples(100))
@given(game_specs())
def test_reader_agrees_with_the_constructor(spec):
    # the hand-written JSON object (not produced by the writer) reads as the constructor builds
    assert_same_game(io.game_from_json(spec.to_json()), spec.build())


def test_float_round_trip_keeps_awkward_floats_bit_exact(tmp_path):
    vals = [0.1, 1 / 3, 2.0**-1074 * 3, 9.876543210987654e14, -0.0, 123456789.123456789, np.nextafter(1.0, 0.0)]
    payoff = np.array(vals).reshape(1, len(vals))
    game = tg.normal_form(payoff)
    io.save_game(game, tmp_path / "f.json")
    back = io.load_game(tmp_path / "f.json")
    assert back.reward_matrix.tobytes() == game.reward_matrix.tobytes()
    assert not back.is_exact


def test_large_games_are_written_sparse_and_small_ones_dense():
    small = tg.chain(2, 3, 2, "1/2")
    assert isinstance(io.game_to_json(small)["transition"], list)
    big = tg.random_game(40, [3, 3, 3], 3, successors=2, rng=1)  # 40*27*3*40 dense entries
    assert 40 * 27 * 3 * 40 > io.DENSE_WRITE_LIMIT
    obj = io.game_to_json(big)
    assert set(obj["transition"]) == {"sparse"}
    assert len(obj["transition"]["sparse"]) == 40 * 27 * 3 * 2
    assert_same_game(io.game_from_json(io.loads_json(io.dumps_game(obj))), big)


def test_exact_chain_file_keeps_rationals(tmp_path):
    game = tg.chain(3, 4, 3, "9/10")
    io.save_game(game, tmp_path / "c.json")
    obj = json.loads((tmp_path / "c.json").read_text())
    assert obj["discount"] == "9/10" and obj["initial"] == "S1"
    back = io.load_game(tmp_path / "c.json")
    assert back.exact is not None and back.exact.discount == Fraction(9, 10)


@settings(max_examples=examples(100))
@given(st.data())
def test_policy_round_trip(tmp_path_factory, data):
    game = data.draw(games(max_states=3, max_members=3, max_actions=3))
    pol = data.draw(team_policies(game))
    path = tmp_path_factory.mktemp("pol") / "p.json"
    io.save_policy(pol, path, game)
    back = io.load_policy(path, game)
    assert back.kind == pol.kind and back.is_exact == pol.is_exact
    assert back.joint().tobytes() == pol.joint().tobytes()
    if pol.is_exact:
        assert back.joint(exact=True).tolist() == pol.joint(exact=True).tolist()
    # without the game as well: state names S1.. by default are not the game's, so write anew
    again = io.policy_from_json(io.policy_to_json(pol))
    assert again.joint().tobytes() == pol.joint().tobytes()


def test_policy_states_are_matched_by_name_not_order():
    game = tg.chain(2, 2, 2, "1/2")
    obj = {"format": "teamgames.policy/1", "kind": "product", "team_actions": [2],
           "probabilities": {"S2": [[1, 0]], "S1": [["1/4", "3/4"]]}}
    pol = io.policy_from_json(obj, game)
    assert pol.joint(exact=True).tolist() == [[Fraction(1, 4), Fraction(3, 4)], [1, 0]]


def test_run_file_policy_is_read(tmp_path):
    game = tg.prop1(2, 3, "1/2")
    pol = tg.uniform_product_policy(game)
    run = {"format": "teamgames.run/1", "steps": 10, "policy": io.policy_to_json(pol, game)}
    (tmp_path / "run.json").write_text(json.dumps(run))
    back = io.load_policy(tmp_path / "run.json", game)
    assert back.joint(exact=True).tolist() == pol.joint(exact=True).tolist()
    run["policy"]["kind"] = "nope"
    (tmp_path / "run.json").write_text(json.dumps(run))
    with pytest.raises(FormatError, match=r"policy\.kind"):
        io.load_policy(tmp_path / "run.json", game)


# ---------------------------------------------------------------------------- documented examples
def _doc_examples() -> list[dict]:
    blocks = re.findall(r"```json\n(.*?)```", DOCS.read_text(), re.S)
    assert len(blocks) >= 6
    return [io.loads_json(b) for b in blocks]


def test_every_documented_example_loads():
    kinds = set()
    for obj in _doc_examples():
        if obj["format"] == "teamgames.game/1":
            game = io.game_from_json(obj)
            kinds.add("sparse" if isinstance(obj["transition"], dict) else "dense")
            # writing it and reading it back changes nothing
            assert_same_game(io.game_from_json(io.loads_json(io.dumps_game(io.game_to_json(game)))), game)
        else:
            pol = io.policy_from_json(obj)
            kinds.add(pol.kind if obj["format"] == "teamgames.policy/1" else "run")
    assert kinds == {"dense", "sparse", "joint", "product", "signal", "run"}


def test_documented_dense_example_is_the_proposition_1_game():
    obj = next(o for o in _doc_examples() if o.get("name") == "prop1-m2-n2")
    assert_same_game(io.game_from_json(obj).replace(name="p"), tg.prop1(2, 2, "9/10").replace(name="p"))


def test_documented_sparse_example_means_what_the_text_says():
    obj = next(o for o in _doc_examples() if o.get("name") == "sparse-example")
    g = io.game_from_json(obj)
    assert not g.is_exact and g.discount == 0.95
    P = g.transition_dense()
    assert P[0, 1, 0, 1].tolist() == [0.0, 0.5]      # P(goal | start, (1, 0), 1) = 1/2
    assert P[1, 0, 0, 0].sum() == 0                  # an unlisted row ends the game
    assert g.initial.tolist() == [0.75, 0.25]


def test_documented_signal_example_induces_the_stated_joint():
    obj = next(o for o in _doc_examples() if o.get("kind") == "signal")
    pol = io.policy_from_json(obj)
    # S1: levels 1/2 each, (0,0) and (1,1): joint index 0 and 3
    assert pol.joint(exact=True)[0].tolist() == [Fraction(1, 2), 0, 0, Fraction(1, 2)]


# ---------------------------------------------------------------------------- invalid games
@settings(max_examples=examples(300))
@given(invalid_game_objects())
def test_every_game_violation_is_refused_naming_the_key(case):
    obj, kind, exc, fragment = case
    with pytest.raises(exc) as info:
        io.game_from_json(obj)
    msg = str(info.value)
    assert fragment in msg, (kind, msg)
    assert "\n" not in msg


@pytest.mark.parametrize("obj", [[], "game", 3, None])
def test_game_must_be_an_object(obj):
    with pytest.raises(FormatError, match="expected a JSON object"):
        io.game_from_json(obj)


def _prop1_obj() -> dict:
    return io.game_to_json(tg.prop1(2, 2, "1/2"))


def test_a_policy_file_read_as_a_game_is_named_by_its_format():
    obj = io.policy_to_json(tg.uniform_product_policy(tg.prop1(2, 2)))
    with pytest.raises(FormatError, match="^format: 'teamgames.policy/1' is not 'teamgames.game/1'"):
        io.game_from_json(obj)


def test_sizes_are_checked_before_the_arrays():
    obj = _prop1_obj()
    obj["team_actions"] = [1000, 1000, 1000]
    with pytest.raises(ResourceLimitError, match="rows exceed"):
        io.game_from_json(obj)
    obj = _prop1_obj()
    obj["states"] = [f"S{i + 1}" for i in range(20000)]
    obj["team_actions"] = [30]
    obj["adversary_actions"] = 30
    with pytest.raises(ResourceLimitError, match="sparse"):
        io.game_from_json(obj)


def test_absurd_team_sizes_are_refused():
    obj = _prop1_obj()
    obj["team_actions"] = [1] * 100_000  # one joint action, but 100,002 array axes
    with pytest.raises(ResourceLimitError, match="team_actions: 100000 team members"):
        io.game_from_json(obj)
    pol = {"format": "teamgames.policy/1", "kind": "joint", "team_actions": [1] * 5000,
           "probabilities": {"S1": 1}}
    with pytest.raises(ResourceLimitError, match="team_actions"):
        io.policy_from_json(pol)


def test_row_sum_above_one_names_the_row_in_sparse_form():
    obj = io.game_to_json(tg.prop1(2, 2, "1/2"), transition_form="sparse")
    obj["transition"]["sparse"].append([0, 0, 0, 0, "1/2"])  # row (0, 0, 0) already sends 1 to S2
    with pytest.raises(GameValidationError, match=r"transition\[0, 0, 0\]: probabilities sum"):
        io.game_from_json(obj)


def test_float_row_sum_slightly_above_one_is_refused():
    obj = _prop1_obj()
    obj["discount"] = 0.5
    obj["transition"][0][0][1] = [0.5, 0.500001]
    with pytest.raises(GameValidationError, match=r"transition\[0, 0, 1\]"):
        io.game_from_json(obj)


def test_empty_sparse_list_is_a_game_that_always_ends():
    obj = _prop1_obj()
    obj["transition"] = {"sparse": []}
    g = io.game_from_json(obj)
    assert g.transition_matrix.nnz == 0


# ---------------------------------------------------------------------------- malformed files
@pytest.mark.parametrize("text, fragment", [
    ("{", "not valid JSON"),
    ('{"a": NaN}', "NaN"),
    ('{"a": Infinity}', "Infinity"),
    ('{"a": -Infinity}', "-Infinity"),
    ('{"a": 1e999}', "out of the range"),
    ('{"a": 1, "a": 2}', "duplicate key 'a'"),
    ('{"a": ' + "1" * 5000 + "}", "digits"),
    ("[" * 100000 + "]" * 100000, "nested"),
    ("", "not valid JSON"),
])
def test_malformed_json_is_refused(tmp_path, text, fragment):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(FormatError) as info:
        io.read_json_file(path, what="game")
    assert fragment in str(info.value) and str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_refused_literals_are_located():
    text = '{\n  "name": "NaN",\n  "reward": [1,   NaN]\n}'
    with pytest.raises(FormatError, match="line 3 column 19: NaN is not a JSON number"):
        io.loads_json(text)
    with pytest.raises(FormatError, match="line 1 column 11: the number 1e400"):
        io.loads_json('["1e400", 1e400]')


def test_non_utf8_file_is_refused(tmp_path):
    path = tmp_path / "bin.json"
    path.write_bytes(b'{"a": "\xff\xfe"}')
    with pytest.raises(FormatError, match="UTF-8"):
        io.load_game(path)


def test_huge_file_is_refused_before_parsing(tmp_path):
    path = tmp_path / "big.json"
    path.write_text("[" + "0," * 5000 + "0]")
    with pytest.raises(ResourceLimitError, match="larger than"):
        io.read_json_file(path, what="game", max_bytes=1000)
    assert len(io.read_json_file(path, what="game")) == 5001


def test_load_game_message_names_the_file_and_the_key(tmp_path):
    obj = _prop1_obj()
    obj["reward"][1][0][1] = "one"
    path = tmp_path / "g.json"
    path.write_text(json.dumps(obj))
    with pytest.raises(FormatError) as info:
        io.load_game(path)
    assert str(info.value).startswith(str(path)) and "reward[1, 0, 1]" in str(info.value)


def test_strings_are_parsed_as_numbers_never_evaluated():
    obj = _prop1_obj()
    obj["discount"] = "__import__('os').getpid()"
    with pytest.raises(FormatError, match="discount"):
        io.game_from_json(obj)
    obj["discount"] = "0.5"
    assert io.game_from_json(obj).exact.discount == Fraction(1, 2)


def test_missing_file_is_an_oserror(tmp_path):
    with pytest.raises(FileNotFoundError):
        io.load_game(tmp_path / "nope.json")


# ---------------------------------------------------------------------------- invalid policies
@settings(max_examples=examples(200))
@given(invalid_policy_objects())
def test_every_policy_violation_is_refused_naming_the_key(case):
    obj, game, kind, exc, fragment = case
    with pytest.raises(exc) as info:
        io.policy_from_json(obj, game)
    assert fragment in str(info.value), (kind, str(info.value))
    assert "\n" not in str(info.value)


def test_policy_file_of_another_game_is_refused(tmp_path):
    g3 = tg.chain(2, 3, 3, "1/2")
    io.save_policy(tg.uniform_product_policy(g3), tmp_path / "p.json", g3)
    with pytest.raises(PolicyValidationError, match="team_actions"):
        io.load_policy(tmp_path / "p.json", tg.chain(2, 4, 3, "1/2"))
    with pytest.raises(PolicyValidationError, match="'S3'"):
        io.load_policy(tmp_path / "p.json", tg.chain(2, 3, 2, "1/2"))


# ---------------------------------------------------------------------------- package layout
def test_io_names_import_from_a_fresh_interpreter_in_any_order():
    """``teamgames.game`` uses parsers of ``teamgames.io`` while ``teamgames.io`` builds games: every
    entry point must import without a cycle, whichever is imported first."""
    import os
    import subprocess
    import sys

    script = "\n".join([
        "import importlib, sys",
        "entries = ['teamgames.game', 'teamgames.io.sparse', 'teamgames.io.numbers', 'teamgames.io',",
        "           'teamgames.io.game_format', 'teamgames.io.policy_format', 'teamgames.families']",
        "for entry in entries:",
        "    for name in [m for m in sys.modules if m.startswith('teamgames')]:",
        "        del sys.modules[name]",
        "    importlib.import_module(entry)",
        "    from teamgames.io import load_game, save_game, load_policy, save_policy, game_from_json",
        "    from teamgames.io import read_json_file, loads_json, policy_from_json, dumps_game",
        "    from teamgames.io import parse_number, RUN_FORMAT, DENSE_WRITE_LIMIT",
        "print('ok')",
    ])
    root = Path(__file__).resolve().parent.parent
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         cwd=root, env={**os.environ, "PYTHONPATH": str(root)})
    assert res.stdout.strip() == "ok", res.stderr[-2000:]


def test_metadata_round_trips_and_is_checked(tmp_path):
    """``metadata`` is kept as written (sorted pairs) and refused when it holds a non-string."""
    g = tg.TeamGame.from_arrays(reward=[[[1, 0], [0, 1]]], transition=[[[[0], [0]], [[0], [0]]]],
                                discount="1/2", metadata={"source": "by hand", "author": "x"})
    assert g.metadata == (("author", "x"), ("source", "by hand"))
    io.save_game(g, tmp_path / "g.json")
    back = io.load_game(tmp_path / "g.json")
    assert back.metadata == g.metadata
    obj = json.loads((tmp_path / "g.json").read_text())
    obj["metadata"] = {"source": 3}
    (tmp_path / "bad.json").write_text(json.dumps(obj))
    with pytest.raises(FormatError, match=r"^.*metadata\.source: expected a string"):
        io.load_game(tmp_path / "bad.json")
