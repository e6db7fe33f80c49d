"""Game trees in and out: the teamgames.tree/1 format, perfect recall, the OpenSpiel importer, the CLI.

The Kuhn poker counts are derived on paper (3 players, OpenSpiel's deck of 4 cards): chance deals
1 + 4 + 4*3 = 17 chance nodes and 4*3*2 = 24 deals; per deal the betting has 13 terminal
histories (``ppp``; ``b`` then two replies; ``pb`` then two; ``ppb`` then two: 1 + 3*4) and 12
decision nodes (1 + 1+2 after ``b`` + 1 + 1+2 after ``pb`` + 1 + 1+2 after ``ppb``); each player
decides at 4 histories per card (player 0: ``-``, ``pbp``, ``pbb``, ``ppb``), so 16 information
sets of 2 actions (33 sequences) per player, each holding the 3*2 deals of the other two cards.
"""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest
from cli_run import assert_refused, run_main

from teamgames.errors import FormatError, GameValidationError, ResourceLimitError, TeamGamesError
from teamgames.tree import NodeKind, TreeBuilder, TreeGame
from teamgames.tree.format import (
    TREE_FORMAT,
    is_tree_file,
    load_tree,
    save_tree,
    tree_from_json,
    tree_to_json,
)
from teamgames.tree.recall import check_perfect_recall, last_sequences

_FIELDS = ("kind", "player", "infoset", "parent", "edge_action", "edge_prob", "child_start", "child",
           "payoff", "infoset_player", "infoset_actions")


def assert_same_tree(a: TreeGame, b: TreeGame) -> None:
    for f in _FIELDS:
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert a.edge_prob.tobytes() == b.edge_prob.tobytes() and a.payoff.tobytes() == b.payoff.tobytes()
    assert (a.infoset_names, a.action_labels, a.exact_prob, a.exact_payoff, a.team_keys, a.name,
            dict(a.metadata), a.n_team) == (b.infoset_names, b.action_labels, b.exact_prob,
                                            b.exact_payoff, b.team_keys, b.name, dict(b.metadata), b.n_team)


def coin_and_guess(*, prob: object = "1/3", payoff: object = 1) -> TreeGame:
    """Chance flips a coin (heads with ``prob``); the member guesses blind; the adversary moves."""
    b = TreeBuilder(n_team=1, name="guess", metadata={"source": "test"})
    r = b.chance()
    for k, p in enumerate((prob, "2/3" if prob == "1/3" else 1 - prob)):  # type: ignore[operator]
        h = b.decision(player=0, infoset="guess", actions=("H", "T"), parent=r, prob=p,
                       team_keys=("blind",))
        for a in range(2):
            z = b.decision(player=1, infoset=f"adv{a}", actions=("x", "y"), parent=h, action=a)
            for c in range(2):
                b.leaf(payoff=payoff if a == k else 0, parent=z, action=c)
    return b.build()


def forgetful() -> TreeGame:
    b = TreeBuilder(n_team=1)
    r = b.decision(player=1, infoset="adv", actions=2)
    for a in range(2):
        h = b.decision(player=0, infoset="m0", actions=2, parent=r, action=a)
        for c in range(2):
            g = b.decision(player=0, infoset="m1", actions=2, parent=h, action=c)
            for d in range(2):
                b.leaf(payoff=a + c + d, parent=g, action=d)
    return b.build()


# ---------------------------------------------------------------------------- the format
def test_round_trip_exact_and_float(tmp_path):
    for game in (coin_and_guess(), coin_and_guess(prob=0.25, payoff=0.1)):
        path = tmp_path / "t.json"
        save_tree(game, path)
        assert is_tree_file(path)
        back = load_tree(path)
        assert_same_tree(game, back)
        assert back.is_exact == (game.exact_prob is not None)
    assert coin_and_guess().exact_prob[1] == Fraction(1, 3)
    assert coin_and_guess(prob=0.25, payoff=0.1).exact_prob is None


def test_written_file_is_strict_json_of_the_format(tmp_path):
    path = tmp_path / "t.json"
    save_tree(coin_and_guess(), path)
    obj = json.loads(path.read_text())
    assert obj["format"] == TREE_FORMAT and obj["team_size"] == 1
    assert obj["nodes"][0] == {"chance": True}
    assert obj["nodes"][1] == {"parent": 0, "prob": "1/3", "infoset": 0, "team_keys": ["blind"]}


def _bad(mutate, match):
    obj = tree_to_json(coin_and_guess())
    mutate(obj)
    with pytest.raises(GameValidationError, match=match):
        tree_from_json(obj)


@pytest.mark.parametrize("mutate, match", [
    (lambda o: o.update(format="teamgames.game/1"), r"^format: 'teamgames.game/1' is not"),
    (lambda o: o.update(extra=1), r"^extra: unknown key"),
    (lambda o: o.pop("team_size"), r"^team_size: missing"),
    (lambda o: o.update(team_size=0), r"^team_size: expected an integer 1 \.\. 64"),
    (lambda o: o["nodes"][3].update(colour="red"), r"^nodes\[3\]\.colour: unknown key"),
    (lambda o: o["infosets"][1].update(actions=[]), r"^infosets\[1\]\.actions: expected a non-empty"),
    (lambda o: o["infosets"][1].pop("player"), r"^infosets\[1\]\.player: missing"),
    (lambda o: o["infosets"][2].update(name=o["infosets"][1]["name"]), r"^infosets\[2\]\.name: .* also"),
    (lambda o: o["infosets"][1].update(player=2), r"^infosets\[1\]\.player: expected an integer 0 \.\. 1"),
    (lambda o: o["nodes"][1].update(prob="1/0"), r"^nodes\[1\]\.prob: '1/0' has a zero denominator"),
    (lambda o: o["nodes"][1].update(prob="4/3"), r"nodes\[1\].*not in \[0, 1\]"),
    (lambda o: o["nodes"][1].update(prob="1/2"), r"chance node 0: probabilities sum to 7/6"),
    (lambda o: o["nodes"][1].update(prob=True), r"^nodes\[1\]\.prob: expected a number"),
    (lambda o: o["nodes"][3].update(parent=5), r"^nodes\[3\]\.parent: expected an integer 0 \.\. 2"),
    (lambda o: o["nodes"][3].update(action=7), r"nodes\[3\].*action.*7"),
    (lambda o: o["nodes"][2].update(payoff=1), r"^nodes\[2\]: a node has exactly one of"),
    (lambda o: o["nodes"][0].update(parent=0), r"^nodes\[0\]\.parent: the root"),
    (lambda o: o["nodes"][3].pop("parent"), r"^nodes\[3\]\.parent: missing"),
    (lambda o: o["nodes"][1].update(team_keys=["a", "b"]), r"^nodes\[1\]\.team_keys: expected 1 strings"),
    (lambda o: o["nodes"][2].update(team_keys=["a"]), r"^nodes\[2\]\.team_keys: node of the adversary"),
    (lambda o: o["nodes"][3].update(team_keys=["a"]), r"^nodes\[3\]\.team_keys: only team decision"),
    (lambda o: o["nodes"][4].update(payoff="nan"), r"^nodes\[4\]\.payoff: 'nan' is not a number"),
    (lambda o: o["nodes"][1].update(prob=0.5), r"chance node 0: probabilities sum to"),
    (lambda o: o["infosets"].append({"player": 0, "name": "unused", "actions": ["a"]}),
     r"^infosets\[3\]: no node lies in this information set"),
    (lambda o: o.update(nodes=o["nodes"][:-1]), r"action 1 has no child"),
    (lambda o: o.update(nodes=[]), r"^nodes: expected a non-empty list"),
])
def test_malformed_files_are_refused_naming_key_and_index(mutate, match):
    _bad(mutate, match)


def test_imperfect_recall_refused_with_the_infoset_named():
    with pytest.raises(GameValidationError, match=r"^infoset 'm1' of player 0: nodes 2 and 5 "):
        check_perfect_recall(forgetful())
    with pytest.raises(GameValidationError, match=r"infoset 'm1' of player 0"):
        tree_from_json(tree_to_json(forgetful()))


def test_last_sequences_against_walking_every_path():
    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree

    g = import_openspiel_tree("kuhn_poker(players=3)", team=[0, 1], adversary=2)
    seq = last_sequences(g)
    offset = np.concatenate([[0], np.cumsum(g.infoset_actions)])
    for h in range(g.n_nodes):
        want = [0] * g.n_players
        path = []
        c = h
        while g.parent[c] >= 0:
            path.append(c)
            c = g.parent[c]
        for c in reversed(path):  # top-down: the last own move of each player wins
            q = g.parent[c]
            if g.kind[q] == NodeKind.DECISION:
                want[g.player[q]] = 1 + offset[g.infoset[q]] + g.edge_action[c]
        assert list(seq[:, h]) == want


def test_size_is_checked_before_building():
    obj = tree_to_json(coin_and_guess())
    with pytest.raises(ResourceLimitError, match="tree"):
        tree_from_json(obj, memory_limit=1000)


def test_not_a_tree_file(tmp_path):
    (tmp_path / "g.json").write_text('{"format": "teamgames.game/1"}')
    assert not is_tree_file(tmp_path / "g.json") and not is_tree_file(tmp_path / "missing.json")
    with pytest.raises(FormatError, match="format"):
        load_tree(tmp_path / "g.json")


# ---------------------------------------------------------------------------- OpenSpiel
def test_kuhn_sizes_match_the_counts_on_paper():
    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree

    g = import_openspiel_tree("kuhn_poker(players=3)", team=[0, 1], adversary=2)
    kinds = np.bincount(g.kind, minlength=3)
    assert (kinds[NodeKind.CHANCE], kinds[NodeKind.DECISION], kinds[NodeKind.LEAF]) == (17, 288, 312)
    assert [g.infosets_of(p).size for p in range(3)] == [16, 16, 16]
    assert all(g.infoset_actions == 2)
    assert all(np.bincount(g.infoset[g.infoset >= 0]) == 6)
    assert g.is_exact and g.has_team_keys
    # the root deals each of the 4 cards with probability 1/4, then 1/3, then 1/2
    assert {g.exact_prob[c] for c in g.children(0)} == {Fraction(1, 4)}
    # every team node records both members' information, the mover's equal to its infoset's key
    for h in np.flatnonzero((g.kind == NodeKind.DECISION) & (g.player < 2)):
        keys = g.team_keys[h]
        assert len(keys) == 2 and g.infoset_names[g.infoset[h]] == f"{g.player[h]}:{keys[g.player[h]]}"


def test_simultaneous_moves_become_consecutive_hidden_moves():
    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree

    g = import_openspiel_tree("matching_pennies_3p", team=[0, 1], adversary=2)
    # one information set per player (each hides the earlier moves): 1 + 2 + 4 decision nodes
    assert g.n_nodes == 15 and [g.infosets_of(p).size for p in range(3)] == [1, 1, 1]
    assert list(np.bincount(g.infoset[g.infoset >= 0])) == [1, 2, 4]
    # member 1's team keys tell the team what member 0 just played (the team as one knows it)
    keys = {g.team_keys[h][0] for h in np.flatnonzero(g.player == 1) if g.kind[h] == NodeKind.DECISION}
    assert len(keys) == 2


def test_player_split_is_checked():
    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree

    for team, adv, match in (([0, 1], 1, "distinct"), ([0], 2, "player 1 is neither"),
                             ([0, 5], 2, "player 5 is not a player"), ([], 2, "at least one")):
        with pytest.raises(GameValidationError, match=match):
            import_openspiel_tree("kuhn_poker(players=3)", team=team, adversary=adv)
    with pytest.raises(ResourceLimitError, match="more than 100 tree nodes"):
        import_openspiel_tree("kuhn_poker(players=3)", team=[0, 1], adversary=2, max_nodes=100)


# ---------------------------------------------------------------------------- the command line
def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "teamgames.cli", *args], capture_output=True, text=True,
                          cwd=cwd)


@pytest.mark.slow
def test_cli_import_show_solve_kuhn(tmp_path):
    pytest.importorskip("pyspiel")
    r = _cli("game", "import", "kuhn_poker(players=3)", "--team", "0,1", "--adversary", "2", "-o", "k.json",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = _cli("game", "show", "k.json", "--format", "json", cwd=tmp_path)
    info = json.loads(r.stdout)
    assert (info["nodes"], info["leaves"], [p["sequences"] for p in info["players"]]) == (617, 312, [33] * 3)
    r = _cli("solve", "k.json", "--equilibrium", "all", "--format", "json", cwd=tmp_path)
    data = json.loads(r.stdout)
    cor, com = data["correlated"], data["communication"]
    assert cor["status"] == com["status"] == data["decentralized"]["status"] == "optimal"
    assert cor["upper"] - cor["lower"] <= 1e-9 and com["upper"] - com["lower"] <= 1e-9
    assert cor["lower"] <= com["upper"] + 1e-12
    r = _cli("solve", "k.json", "--equilibrium", "all", cwd=tmp_path)
    lines = r.stdout.splitlines()
    assert lines[0].startswith("TMECor (correlated): ") and lines[1].startswith("TMECom (communication): ")
    assert lines[2].startswith("TME (decentralized): ") and "not certified" not in "".join(lines[:3])
    assert max(map(len, lines)) <= 100


def test_cli_refusals_are_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    save_tree(coin_and_guess(), tmp_path / "t.json")
    bad = tree_to_json(coin_and_guess())
    bad["nodes"][1]["prob"] = "x"
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    assert_refused(capsys, "solve", "t.json", "--equilibrium", "communication", "--max-iter", "5",
                   fragment="--max-iter")
    assert_refused(capsys, "solve", "t.json", "--backend", "highs", fragment="--backend")
    assert_refused(capsys, "solve", "bad.json", "--equilibrium", "communication", fragment="nodes[1].prob")
    assert_refused(capsys, "game", "show", "bad.json", fragment="nodes[1].prob")


@pytest.mark.slow
def test_cli_show_and_solve_small_tree(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    save_tree(coin_and_guess(), tmp_path / "t.json")
    code, out, _ = run_main(capsys, "solve", "t.json", "--equilibrium", "all", "--format", "json")
    data = json.loads(out)
    # the blind member guesses heads (1/3) or tails (2/3) for payoff 1: its best blind guess wins 2/3
    assert code == 0 and data["correlated"]["exact"] == data["communication"]["exact"] == "2/3"
    assert data["difference"]["lower"] <= 0 <= data["difference"]["upper"] + 1e-15
    assert data["ratio"]["lower"] <= 1 <= data["ratio"]["upper"] + 1e-12
    code, out, _ = run_main(capsys, "game", "show", "t.json")
    assert code == 0 and "1 information sets, 3 sequences" in out and "(1 decision" not in out


# ---------------------------------------------------------------------------- Gambit .efg
PENNIES = '''EFG 2 R "matching pennies" { "Member" "Adversary" } "a comment"
p "" 1 1 "m" { "H" "T" } 0
p "" 2 1 "a" { "H" "T" } 0
t "" 1 "same" { 1, -1 }
t "" 2 "differ" { -1 1 }
p "" 2 1 0
t "" 2
t "" 1
'''


def test_gambit_reader_builds_the_tree():
    from teamgames.gambit import read_gambit

    g = read_gambit(PENNIES, team=[1], adversary=2)
    assert g.n_nodes == 7 and [g.infosets_of(p).size for p in range(2)] == [1, 1]
    assert [g.exact_payoff[h] for h in g.leaves] == [1, -1, -1, 1]
    # outcomes on inner nodes add to every leaf below; chance probabilities as rationals
    text = ('EFG 2 R "t" { "A" "B" }\nc "" 1 "" { "x" 1/3 "y" 2/3 } 1 "bonus" { 1/2 0 }\n'
            't "" 2 "o" { 1 5 }\np "" 2 1 "" { "l" } 0\nt "" 2\n')
    g = read_gambit(text, team=[1], adversary=2)
    assert g.exact_prob[1:3] == (Fraction(1, 3), Fraction(2, 3))
    assert [g.exact_payoff[h] for h in g.leaves] == [Fraction(3, 2), Fraction(3, 2)]


@pytest.mark.parametrize("text, match", [
    ("EFG 3 R \"t\" { \"A\" }", r"line 1: expected 'EFG 2 R'"),
    (PENNIES.replace('p "" 2 1 0', 'x "" 2 1 0'), r"line 6: 'x' is not a node type"),
    (PENNIES.replace("{ 1, -1 }", "{ 1 }"), r"line 4: outcome 1 has 1 payoffs for 2 players"),
    (PENNIES.replace('p "" 2 1 "a" { "H" "T" } 0', 'p "" 2 1 0'), r"line 3: information set 1 of "
     r"player 2 first appears without its actions"),
    (PENNIES + 't "" 1\n', r"line 9: text after the last node"),
    (PENNIES.replace('"same"', '"same'), r"unexpected"),
    (PENNIES.replace("{ 1, -1 }", "{ 1, 1e-100000000 }"), r"line 4: a payoff: .* exponent"),
    (PENNIES.replace('p "" 2 1 0', 'p "" 2 1 { "H" "X" } 0'), r"line 6: information set 1 of player 2 "
     r"is given other actions"),
    (PENNIES[:PENNIES.index('t "" 2\n')], r"the file ends where a node"),
    ('EFG 2 R "c" { "A" "B" }\nc "" 1 "" { "x" .3333333333333333 "y" .3333333333333333 '
     '"z" .3333333333333333 } 0\nt "" 0\nt "" 0\nt "" 0\n', r"probabilities sum to .*, not 1 \(write p/q"),
])
def test_gambit_malformed_refused_naming_the_line(text, match):
    from teamgames.gambit import read_gambit

    with pytest.raises(GameValidationError, match=match):
        read_gambit(text, team=[1], adversary=2)


def test_gambit_imperfect_recall_refused():
    from teamgames.gambit import read_gambit

    forget = ('EFG 2 R "f" { "A" "B" }\np "" 1 1 "first" { "l" "r" } 0\np "" 1 2 "again" { "l" "r" } 0\n'
              't "" 1 "o" { 1 0 }\nt "" 1\np "" 1 2 0\nt "" 1\nt "" 1\n')
    with pytest.raises(GameValidationError, match=r"infoset '0:1.2 again' of player 0"):
        read_gambit(forget, team=[1], adversary=2)


def test_gambit_export_of_kuhn_gives_the_same_tree_as_the_openspiel_import():
    pytest.importorskip("pyspiel")
    import pyspiel
    from open_spiel.python.algorithms.gambit import export_gambit

    from teamgames.gambit import read_gambit
    from teamgames.openspiel_tree import import_openspiel_tree

    text = export_gambit(pyspiel.load_game("kuhn_poker(players=3)")).replace("0.3333333333333333", "1/3")
    g = read_gambit(text, team=[1, 2], adversary=3)
    o = import_openspiel_tree("kuhn_poker(players=3)", team=[0, 1], adversary=2)
    for f in ("kind", "player", "parent", "edge_action", "child_start", "child"):
        assert np.array_equal(getattr(g, f), getattr(o, f)), f
    assert g.exact_prob == o.exact_prob and g.exact_payoff == o.exact_payoff
    # the same partition into information sets (numbered in order of first appearance in both)
    assert np.array_equal(g.infoset, o.infoset)


def _documented_tree() -> dict:
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "reference" / "formats.md").read_text()
    block = re.search(r"```\{code-block\} json\n:caption: bet.json\n\n(.*?)```", text, re.S)
    assert block is not None
    from teamgames.io import loads_json

    return loads_json(block.group(1))


def test_documented_tree_example_loads_and_round_trips():
    game = tree_from_json(_documented_tree())
    assert game.n_nodes == 11 and game.is_exact and game.has_team_keys
    assert_same_tree(tree_from_json(tree_to_json(game)), game)


@pytest.mark.slow
def test_documented_tree_example_has_the_value_derived_on_paper():
    from teamgames.tree.communication import solve_communication
    from teamgames.tree.correlated import solve_correlated

    game = tree_from_json(_documented_tree())
    assert solve_communication(game, exact=True).exact == Fraction(-1, 9)
    assert solve_correlated(game, exact=True).exact == Fraction(-1, 9)


# ---------------------------------------------------------------------------- strategy files
def test_strategy_files_are_checked_against_the_game():
    from teamgames.tree.strategy_format import STRATEGY_FORMAT, strategy_from_json

    game = coin_and_guess()
    ok = {"format": STRATEGY_FORMAT, "kind": "profiles",
          "profiles": [{"weight": "1/2", "actions": {"guess": 0}}, {"weight": "1/2", "actions": {"guess": 1}}]}
    dist = strategy_from_json(ok, game)
    assert dist.exact_weights == (Fraction(1, 2), Fraction(1, 2)) and dist.plans[:, 0].tolist() == [0, 1]
    for mutate, match in (
        (lambda o: o["profiles"][0].update(weight="1/3"), r"sum to 5/6, not 1"),
        (lambda o: o["profiles"][1]["actions"].update(guess=2), r"^profiles\[1\]\.actions\.guess: expected an action"),
        (lambda o: o["profiles"][1]["actions"].update(adv0=0), r"adv0: not a team information set"),
        (lambda o: o["profiles"][1].update(actions={}), r"^profiles\[1\]\.actions: no action at"),
        (lambda o: o.update(kind="mixed"), r"^kind: 'mixed'"),
        (lambda o: o.update(extra=1), r"^extra: unknown key"),
    ):
        bad = json.loads(json.dumps(ok))
        mutate(bad)
        with pytest.raises(TeamGamesError, match=match):
            strategy_from_json(bad, game)


@pytest.mark.slow
def test_cli_solve_writes_a_strategy_that_evaluate_reads_back(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    save_tree(coin_and_guess(), tmp_path / "t.json")
    code, _, _ = run_main(capsys, "solve", "t.json", "--save-policy", "s.json")
    assert code == 0
    code, out, _ = run_main(capsys, "evaluate", "t.json", "s.json", "--format", "json")
    assert code == 0 and json.loads(out)["exact"] == "2/3"
    # a blind guess of heads, written by hand, is worth 1/3 whatever the adversary does
    (tmp_path / "h.json").write_text(json.dumps({"format": "teamgames.tree-strategy/1", "kind": "behavioral",
                                                 "probabilities": {"guess": [1, 0]}}))
    code, out, _ = run_main(capsys, "evaluate", "t.json", "h.json", "--format", "json")
    assert code == 0 and json.loads(out)["exact"] == "1/3"


@pytest.mark.slow
def test_perfect_information_games_keep_perfect_recall():
    # goofspiel's information state string with imp_info=False is the state (hands and points):
    # two bid orders reach the same string; the importer keys such games by their history instead
    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree

    g = import_openspiel_tree("goofspiel(players=3,imp_info=False,num_cards=4)", team=[0, 1], adversary=2)
    assert g.metadata["infosets"].startswith("history_str")
    assert g.n_nodes == 653141  # the same tree as with hidden bids: only the information sets differ


@pytest.mark.slow
def test_documented_behavioral_strategy_is_worth_minus_one_ninth():
    from teamgames.tree.evaluate import worst_case
    from teamgames.tree.strategy_format import strategy_from_json

    game = tree_from_json(_documented_tree())
    s = strategy_from_json({"format": "teamgames.tree-strategy/1", "kind": "behavioral",
                            "probabilities": {"0:high": [0, 1], "0:low": ["5/6", "1/6"]}}, game)
    assert worst_case(game, s).exact == Fraction(-1, 9)
    bluff_more = strategy_from_json({"format": "teamgames.tree-strategy/1", "kind": "behavioral",
                                     "probabilities": {"0:high": [0, 1], "0:low": ["1/2", "1/2"]}}, game)
    assert worst_case(game, bluff_more).exact == Fraction(-1, 3)  # q = 1/2: c = 1 gives -2q/3


def test_cli_solve_of_a_tree_writes_its_json_result_with_o(tmp_path, capsys, monkeypatch):
    """``-o`` is the command's JSON result for a tree too (it was dropped on tree files)."""
    monkeypatch.chdir(tmp_path)
    save_tree(coin_and_guess(), tmp_path / "t.json")
    code, out, err = run_main(capsys, "solve", "t.json", "--exact", "-o", "r.json")
    assert code == 0, err
    res = json.loads((tmp_path / "r.json").read_text())
    assert res["correlated"]["lower"] <= 2 / 3 <= res["correlated"]["upper"]
