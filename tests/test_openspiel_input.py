"""The OpenSpiel import: bad specs and files refused in one line, sizes refused before the walk,
and the step-by-step Fraction layout of OpenSpiel's own recursion that test_openspiel_layout
compares the import with."""

from __future__ import annotations

import itertools
import os
import time
from fractions import Fraction as F

import pytest

pyspiel = pytest.importorskip("pyspiel")

from teamgames import cli  # noqa: E402
from teamgames.errors import GameValidationError, ResourceLimitError  # noqa: E402
from teamgames.openspiel import import_openspiel, spec_files  # noqa: E402

_NFG = 'NFG 1 R "x" {{ "a" "b" }} {{ 2 2 }}\n\n1 -1 -1 1 -1 1 {x} -1\n'


def _one_line_refusal(exc_type, spec, team=(0,), adversary=1, match=None):
    with pytest.raises(exc_type, match=match) as info:
        import_openspiel(spec, team=list(team), adversary=adversary)
    assert "\n" not in str(info.value) and str(info.value).startswith(("openspiel", "team"))
    return str(info.value)


@pytest.mark.parametrize("spec", ["hex(board_size=1)", "hex(board_size=0)", "nim(pile_sizes=-1;2)",
                                  "dots_and_boxes(num_rows=0,num_cols=0)", "nfg_game"])
def test_games_openspiel_cannot_build_are_refused_in_one_line(spec):
    _one_line_refusal(GameValidationError, spec)


@pytest.mark.parametrize("kind", ["missing", "fifo", "directory", "sparse"])
def test_files_named_in_a_spec_get_the_file_checks(tmp_path, kind):
    path = tmp_path / "g.nfg"
    if kind == "fifo":
        os.mkfifo(path)  # OpenSpiel would block reading it forever
    elif kind == "directory":
        path.mkdir()
    elif kind == "sparse":
        with open(path, "wb") as fh:  # 6 GiB, no block written
            fh.truncate(6 * 2**30)
    exc = ResourceLimitError if kind == "sparse" else GameValidationError
    msg = _one_line_refusal(exc, f"nfg_game(filename={path})")
    assert "filename=" in msg
    assert spec_files(f"turn_based_simultaneous_game(game=nfg_game(filename={path}))") == [str(path)]


@pytest.mark.parametrize("payoff", ["nan", "inf", "1e400"])
def test_non_finite_payoffs_are_refused(tmp_path, payoff):
    path = tmp_path / "g.nfg"
    path.write_text(_NFG.format(x=payoff))
    assert "finite" in _one_line_refusal(GameValidationError, f"nfg_game(filename={path})")


def test_a_finite_nfg_file_imports(tmp_path):
    path = tmp_path / "g.nfg"
    path.write_text(_NFG.format(x=1))
    g = import_openspiel(f"nfg_game(filename={path})", team=[0], adversary=1).game
    # the row player's payoffs [[1, -1], [-1, 1]]: matching pennies, exact data
    assert g.exact.reward.reshape(2, 2).tolist() == [[F(1), F(-1)], [F(-1), F(1)]]


@pytest.mark.parametrize("spec, team, adversary", [
    ("blotto(players=6,coins=10,fields=3)", range(5), 5),   # 66^6 profiles at the root
    ("goofspiel(num_cards=1000000)", [0], 1),                # 10^12 profiles at the first state
    ("oshi_zumo", [0], 1),                                   # 51 x 51 bids, thousands of states
    ("blotto(players=40,coins=1,fields=1)", range(39), 39),  # more members than a file holds
    ("blotto(players=70,coins=1,fields=1)", range(69), 69),  # more than numpy's 64 dimensions
])
def test_sizes_are_refused_before_the_walk_ends(spec, team, adversary):
    t0 = time.perf_counter()
    _one_line_refusal(ResourceLimitError, spec, team, adversary)
    assert time.perf_counter() - t0 < 60


def test_openspiels_stderr_is_kept_out(capfd):
    code = cli.main(["game", "import", "dots_and_boxes(num_rows=0,num_cols=0)", "--team", "0",
                     "--adversary", "1"])
    err = capfd.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "num_rows" in err[0] and "OpenSpiel exception" not in err[0]


def test_import_refuses_to_overwrite_the_file_its_spec_reads(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "v.nfg").write_text(_NFG.format(x=1))
    before = (tmp_path / "v.nfg").read_bytes()
    code = cli.main(["game", "import", "nfg_game(filename=v.nfg)", "--team", "0", "--adversary", "1",
                     "-o", "v.nfg"])
    assert code == 2 and "input" in capsys.readouterr().err
    assert (tmp_path / "v.nfg").read_bytes() == before


def test_state_lines_that_differ_only_in_padding_get_distinct_names():
    imp = import_openspiel("dots_and_boxes(num_rows=1,num_cols=1)", team=[0], adversary=1)
    names = imp.game.states
    assert len(set(names)) == len(names) == len(_reference(
        "dots_and_boxes(num_rows=1,num_cols=1)", [0], 1)[0])


# ---------------------------------------------------------------------- the exact data, by hand
def _reference(spec, team, adversary):
    """A step-by-step Fraction layout of the documented import: breadth-first decision nodes keyed
    by (state string, move number) in OpenSpiel's player order, chance folded in, each agent's
    index ``a`` playing its legal action ``min(a, k - 1)``."""
    game = pyspiel.load_game(spec)
    agents = [*team, adversary]
    n = game.num_players()
    index, nodes = {}, []

    def key(st):
        k = (str(st), st.move_number())
        if k not in index:
            index[k] = len(nodes)
            nodes.append(st)
        return index[k]

    def reach(st, base):
        if st.is_chance_node():
            return [(t, F(p).limit_denominator(10_000) * q, r)
                    for a, p in st.chance_outcomes() for t, q, r in reach(st.child(a), base)]
        r = sum(F(st.returns()[p]).limit_denominator(10_000) - F(base[p]).limit_denominator(10_000)
                for p in team)
        return [(None if st.is_terminal() else key(st), F(1), r)]

    def legal(st, p):
        if st.is_simultaneous_node() or st.current_player() == p:
            return st.legal_actions(p)
        return []

    root = game.new_initial_state()
    init = {}
    for t, q, _ in reach(root, root.returns()):
        init[t] = init.get(t, 0) + q
    table = []
    s = 0
    while s < len(nodes):
        st = nodes[s]
        acts = [legal(st, p) or [-1] for p in range(n)]
        out = {}
        for prof in itertools.product(*acts):
            child = st.clone()
            if st.is_simultaneous_node():
                child.apply_actions(list(prof))
            else:
                child.apply_action(next(a for a in prof if a != -1))
            out[prof] = reach(child, st.returns())
        table.append(out)
        s += 1
    counts = [max(len(legal(st, p)) or 1 for st in nodes) for p in agents]
    reward, trans = {}, {}
    for s, st in enumerate(nodes):
        for idx in itertools.product(*(range(m) for m in counts)):
            prof = [-1] * n
            for p, a in zip(agents, idx, strict=False):
                la = legal(st, p)
                prof[p] = la[min(a, len(la) - 1)] if la else -1
            outs = table[s][tuple(prof)]
            reward[(s, *idx)] = sum((q * r for _, q, r in outs), F(0))
            for t, q, _ in outs:
                if t is not None:
                    trans[(s, *idx, t)] = trans.get((s, *idx, t), 0) + q
    return nodes, counts, reward, trans, init
