"""Bad input that used to escape: each is refused at once, with exit 2 and one stderr line.

The CLI cases call :func:`teamgames.cli.main` in-process.  Cases that used to hang run under a
guard (an alarm, or a subprocess timeout where the hang was inside C code), and the cases that used
to take gigabytes run in one subprocess whose address space is capped, so a regression fails fast
instead of hanging the suite or exhausting the machine.
"""

from __future__ import annotations

import contextlib
import json
import os
import resource
import signal
import subprocess
import sys
from fractions import Fraction
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import pytest
from cli_run import assert_refused, run_main

import teamgames as tg
from teamgames import io
from teamgames.errors import (
    MAX_MESSAGE_CHARS,
    FormatError,
    GameValidationError,
    ResourceLimitError,
    printable,
)
from teamgames.io.numbers import parse_float, parse_integer, parse_number
from teamgames.memory import check_memory, game_bytes, parse_memory_size

ROOT = Path(__file__).resolve().parent.parent




@contextlib.contextmanager
def deadline(seconds: int) -> Iterator[None]:
    """Fail (instead of hanging) if the block runs longer than ``seconds`` (blocking calls too)."""
    def expire(signum: int, frame: Any) -> None:
        raise TimeoutError(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _prop1_obj() -> dict[str, Any]:
    return io.game_to_json(tg.prop1(2, 2, "1/2"))


def _write(path: Path, obj: Any) -> str:
    path.write_text(json.dumps(obj))
    return str(path)


# ---------------------------------------------------------------------------- numbers
@pytest.mark.parametrize("text, value", [
    ("9/10", Fraction(9, 10)), ("0.9", Fraction(9, 10)), (" -2.5e-3 ", Fraction(-1, 400)),
    (".5", Fraction(1, 2)), ("7.", Fraction(7)), ("+3", Fraction(3)), ("1e2", Fraction(100)),
    ("1e-400", Fraction(1, 10**400)), ("4" * 300, Fraction(int("4" * 300))),
])
def test_numbers_in_the_grammar_are_read_exactly(text, value):
    assert parse_number(text, where="x") == value


@pytest.mark.parametrize("text, fragment", [
    ("\u0661", "ASCII digits"),              # Arabic-Indic one: int() and Fraction() accept it
    ("\u0661/2", "ASCII digits"),
    ("1_0/2_0", "ASCII digits"),             # Fraction() accepts underscores
    ("nan", "not a number"), ("inf", "not a number"), ("-Infinity", "not a number"),
    ("0x10", "not a number"), ("1/0", "zero denominator"), ("", "not a number"),
    ("1e-100000000", "exponent"),            # Fraction() would build a 10**100000000
    ("1e999", "exponent"), ("2e308", "larger than the largest float"),
    ("1" + "0" * 400 + "/1", "larger than the largest float"),
    ("1" * 1001, "digits"),
    ("9" * 100_000, "digits"),
])
def test_numbers_outside_the_grammar_are_refused_naming_the_field(text, fragment):
    with pytest.raises(FormatError, match="^discount: ") as info:
        parse_number(text, where="discount")
    assert fragment in str(info.value) and len(str(info.value)) <= MAX_MESSAGE_CHARS


def test_integer_and_float_readings_share_the_bounds():
    assert parse_integer("42", where="n", low=1) == 42
    assert parse_float("1/3", where="x") == 1 / 3
    for bad in ("1_0", "\u0661", "1e3", "2.0"):
        with pytest.raises(FormatError, match="^--states: "):
            parse_integer(bad, where="--states")
    with pytest.raises(FormatError, match="at least 1"):
        parse_integer("0", where="n", low=1)


def test_over_long_json_floats_are_refused():
    with pytest.raises(FormatError, match="longer than 1000 digits"):
        io.loads_json("[0." + "1" * 5000 + "]")


def test_huge_json_integers_are_refused_in_a_game():
    obj = _prop1_obj()
    obj["reward"][0][0][0] = 10**400  # a JSON integer larger than any float
    with pytest.raises(FormatError, match=r"^reward\[0, 0, 0\]: .*largest float"):
        io.game_from_json(obj)


# ---------------------------------------------------------------------------- CLI numbers
def test_discount_1e999_in_a_game_file_exits_2(capsys, tmp_path):
    obj = _prop1_obj()
    obj["discount"] = "1e999"
    assert_refused(capsys, "game", "show", _write(tmp_path / "g.json", obj), fragment="discount:")


def test_arabic_indic_digit_in_a_game_file_exits_2(capsys, tmp_path):
    obj = _prop1_obj()
    obj["reward"][1][0][0] = "\u0661"
    assert_refused(capsys, "game", "show", _write(tmp_path / "g.json", obj),
                   fragment="reward[1, 0, 0]:")


@pytest.mark.parametrize("argv, fragment", [
    (["--gamma", "1" + "0" * 400 + "/1"], "largest float"),
    (["--gamma", "1_0/2_0"], "ASCII digits"),
    (["--gamma", "nan"], "not a number"),
    (["--gamma", "1e-100000000"], "exponent"),
    (["--m", "\u0662"], "ASCII digits"),
    (["--m", "1_0"], "ASCII digits"),
])
def test_bad_numbers_as_arguments_exit_2(capsys, argv, fragment):
    base = {"--m": "2", "--gamma": "1/2"}
    base.update(dict(zip(argv[::2], argv[1::2], strict=True)))
    args = [x for kv in base.items() for x in kv]
    assert_refused(capsys, "game", "show", "--family", "chain", "--n", "3", "--k", "2", *args,
                   fragment=fragment)


def test_team_actions_with_a_non_number_exit_2(capsys):
    for bad in ("2,x", "2,,3", "2,y", "2,-1"):
        assert_refused(capsys, "game", "show", "--family", "random", "--states", "2",
                       "--team-actions", bad, "--adversary-actions", "2", fragment="--team-actions")


def test_tiny_exponent_does_not_hang_the_cli():
    """Today ``Fraction('1e-100000000')`` computes 10**100000000 in C: only a subprocess can time out."""
    res = subprocess.run([sys.executable, "-m", "teamgames.cli", "game", "show", "--family", "chain",
                          "--m", "2", "--n", "3", "--k", "2", "--gamma", "1e-100000000"],
                         capture_output=True, text=True, timeout=60, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "exponent" in res.stderr


# ---------------------------------------------------------------------------- files that are not files
@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_as_game_or_policy_is_refused_at_once(capsys, tmp_path):
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    game = tmp_path / "g.json"
    io.save_game(tg.prop1(2, 2, "1/2"), game)
    with deadline(10):
        assert_refused(capsys, "game", "show", str(fifo), fragment="not a regular file (a FIFO")
        assert_refused(capsys, "evaluate", str(game), str(fifo), fragment="not a regular file (a FIFO")
    with deadline(10), pytest.raises(FormatError, match="FIFO"):
        io.load_policy(fifo)


def test_a_directory_or_a_device_as_game_is_refused(capsys, tmp_path):
    assert_refused(capsys, "game", "show", str(tmp_path), fragment="not a regular file (a directory)")
    if os.path.exists("/dev/zero"):  # reading it would never end
        with deadline(10):
            assert_refused(capsys, "game", "show", "/dev/zero", fragment="a character device")


# ---------------------------------------------------------------------------- memory
def test_file_too_big_to_decode_is_refused_before_parsing(tmp_path):
    path = tmp_path / "zeros.json"
    # 200 kB of zeros that would be invalid JSON at its end: refused by size, never parsed
    path.write_text("[" + "0," * 100_000 + "x")
    with pytest.raises(ResourceLimitError, match="memory limit of 1.0 MiB") as info:
        io.read_json_file(path, what="game", memory_limit=2**20)
    assert "bytes per byte" in str(info.value)


def test_dense_file_of_zeros_is_refused_from_its_size(capsys, tmp_path):
    """The 450 MB file of zeros in miniature: the same refusal with the limit scaled down."""
    S, J, B = 40, 4, 4
    obj = _prop1_obj()
    obj.update(states=[f"S{i}" for i in range(S)], team_actions=[J], adversary_actions=B,
               initial="S0", reward=np.zeros((S, J, B), int).tolist(),
               transition=np.zeros((S, J, B, S), int).tolist())
    path = _write(tmp_path / "zeros.json", obj)
    assert tg.load_game(path).n_states == S  # a valid game under the default limit
    err = assert_refused(capsys, "game", "show", path, "--memory-limit", "1M",
                         fragment="more than the memory limit of 1.0 MiB")
    assert "needs about" in err


def test_declared_sizes_are_checked_before_the_arrays():
    obj = _prop1_obj()
    obj.update(states=[f"S{i}" for i in range(300)], team_actions=[30], adversary_actions=30,
               initial="S0", reward="not even a list", transition={"sparse": []})
    with pytest.raises(ResourceLimitError, match=r"^game: needs about .* \(300 states x 30 joint actions x 30 "):
        io.game_from_json(obj, memory_limit=2**20)
    with pytest.raises(FormatError, match="^reward"):  # under a large enough limit: the arrays
        io.game_from_json(obj, memory_limit=2**34)


@pytest.mark.parametrize("argv", [
    ["--family", "chain", "--m", "2", "--n", "12", "--k", "1"],
    ["--family", "random", "--states", "64", "--team-actions", "1", "--adversary-actions", "1"],
    ["--family", "random", "--states", "4096", "--team-actions", "2", "--adversary-actions", "4",
     "--successors", "8"],
])
def test_families_are_refused_before_allocating(capsys, argv):
    """The smallest inputs of the reported blow-ups' shapes trip a 64 KiB limit (estimated, not built)."""
    assert_refused(capsys, "game", "show", *argv, "--memory-limit", "64K",
                   fragment="more than the memory limit of 64.0 KiB")


def test_reported_blow_ups_are_refused_under_an_address_space_cap():
    """The reported commands, in one subprocess limited to 3 GiB: today they take 7 to 12 GB."""
    script = "\n".join([
        "import sys",
        "from teamgames import cli",
        "for argv in [",
        "    'solve --family chain --m 2 --n 27 --k 1',",
        "    'game show --family random --states 16384 --team-actions 1 --adversary-actions 1',",
        "    'game show --family random --states 1048576 --team-actions 2 --adversary-actions 64 "
        "--successors 8']:",
        "    print(cli.main(argv.split()), flush=True)",
    ])
    cap = 3 * 2**30

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, preexec_fn=limit)
    assert res.stdout.split() == ["2", "2", "2"], res.stdout + res.stderr[-2000:]
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 3 and all("more than the memory limit of 4.0 GiB" in ln for ln in lines)


@pytest.mark.slow  # builds of 4,000 states under tracemalloc; the file-reading estimate below stays fast
def test_memory_estimate_bounds_the_measured_peak():
    """The estimate is an upper bound of what building really allocates (measured by tracemalloc)."""
    import tracemalloc

    tg.random_game(3, [2], 2, rng=0)  # warm the imports
    cases = [
        (lambda: tg.random_game(300, [2], 2, rng=0), 300 * 4, 300 * 4 * 300, False),
        (lambda: tg.random_game(4000, [2, 2], 2, successors=3, rng=0), 4000 * 8, 4000 * 8 * 3, False),
        (lambda: tg.chain(2, 12, 2, "9/10"), 2 * 2**12, 2 * 2**12, True),
    ]
    for build, rows, entries, exact in cases:
        tracemalloc.start()
        build()
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert game_bytes(rows=rows, entries=entries, exact=exact) >= peak


def test_file_memory_estimate_bounds_the_measured_peak_of_load_game(tmp_path):
    """Reading a file is budgeted at 16 bytes per file byte plus the game's build estimate."""
    import tracemalloc

    from teamgames.memory import JSON_BYTES_PER_FILE_BYTE

    for game, form in [(tg.chain(2, 12, 1, "9/10"), "dense"), (tg.chain(2, 12, 1, "9/10"), "sparse"),
                       (tg.random_game(40, [2], 2, rng=0), "dense")]:
        path = tmp_path / f"{form}.json"
        io.save_game(game, path, transition_form=form)
        rows = game.n_states * game.n_joint * game.adversary_actions
        entries = rows * game.n_states if form == "dense" else game.transition_matrix.nnz
        budget = (path.stat().st_size * JSON_BYTES_PER_FILE_BYTE
                  + game_bytes(rows=rows, entries=entries, exact=True))
        tracemalloc.start()
        io.load_game(path)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert budget >= peak, (form, budget, peak)


def test_memory_limit_option_parses_sizes_and_the_api_takes_it():
    assert parse_memory_size("8G") == 8 * 2**30 and parse_memory_size("500MB") == 500 * 10**6
    assert parse_memory_size("1.5K") == 1536
    for bad in ("", "0", "8Q", "-1G", "nan"):
        with pytest.raises(FormatError, match="^--memory-limit"):
            parse_memory_size(bad)
    with pytest.raises(ResourceLimitError, match="^chain: needs about"):
        tg.chain(2, 3, 2, memory_limit=100)
    check_memory(10, limit=10, what="x")  # at the limit: accepted
    assert tg.chain(2, 3, 2, memory_limit=10**9).n_states == 2


# ---------------------------------------------------------------------------- rows within the slack
def _slack_game() -> tg.TeamGame:
    """Two identical states; every row sends 0.5 and 0.5 + 9e-10 (sum inside the 1e-9 slack)."""
    R = np.array([[3.0, 1.0], [0.0, 2.0]])
    T = np.zeros((2, 2, 2, 2))
    T[..., 0], T[..., 1] = 0.5, 0.5 + 9e-10
    return tg.TeamGame.from_arrays(reward=np.stack([R, R]), transition=T, discount=0.999)


def test_rows_within_the_slack_are_renormalized_and_counted():
    g = _slack_game()
    assert g.renormalized_rows == 8
    assert float(g.continue_probability.max()) <= 1.0
    # the rows keep their proportions (0.5 : 0.5 + 9e-10)
    P = g.transition_matrix.toarray()
    assert np.allclose(P[:, 1] / P[:, 0], (0.5 + 9e-10) / 0.5, rtol=1e-15, atol=0)
    # a row further above 1 is still refused
    T = np.zeros((2, 1, 1, 2))
    T[..., 0], T[..., 1] = 0.5, 0.5 + 2e-9
    with pytest.raises(GameValidationError, match=r"^transition\[0, 0, 0\]: probabilities sum"):
        tg.TeamGame.from_arrays(reward=np.zeros((2, 1, 1)), transition=T, discount=0.5)


def test_solve_at_gamma_0999_on_rows_within_the_slack_certifies_the_renormalized_value():
    """Both states have value v = val(R) / (1 - gamma s), s the stored row sum, val(R) = 3/2.

    ``R = [[3, 1], [0, 2]]`` has no saddle point; its mixed value is (3*2 - 1*0) / (3 + 2 - 1 - 0).
    """
    from teamgames.correlated import solve_correlated

    g = _slack_game()
    P = g.transition_matrix
    sums = {sum(Fraction(float(x)) for x in P.data[P.indptr[r]:P.indptr[r + 1]]) for r in range(8)}
    assert len(sums) == 1
    v = Fraction(3, 2) / (1 - Fraction(0.999) * sums.pop())
    res = solve_correlated(g)
    # the certified interval holds the stored game's exact value (rounding bounds: teamgames.rounding)
    assert Fraction(res.lower) <= v <= Fraction(res.upper)
    assert res.upper - res.lower <= 1e-8


def test_renormalized_game_round_trips_bit_exactly(tmp_path):
    g = _slack_game()
    io.save_game(g, tmp_path / "g.json")
    back = io.load_game(tmp_path / "g.json")
    assert back.renormalized_rows == 0  # already at most 1: not touched again
    assert (back.transition_matrix != g.transition_matrix).nnz == 0


# ---------------------------------------------------------------------------- names and long lines
def test_state_names_with_control_characters_are_escaped(capsys, tmp_path):
    obj = _prop1_obj()
    obj["states"] = ["S1\n\x1b[2J", "S2\r"]
    obj["initial"] = "S1\n\x1b[2J"
    game = _write(tmp_path / "g.json", obj)
    pol = {"format": "teamgames.policy/1", "kind": "joint", "team_actions": [2],
           "probabilities": {"elsewhere": [1, 0]}}
    # the message lists the game's states: escaped, on one line, with no escape code
    err = assert_refused(capsys, "evaluate", game, _write(tmp_path / "p.json", pol),
                         fragment="unknown state")
    assert "\x1b" not in err and "\r" not in err and "\\x1b[2J" in err
    assert printable("a\u2028b\x00") == "a\\u2028b\\x00"


def test_long_error_lines_are_shortened_keeping_field_and_index(capsys, tmp_path):
    obj = _prop1_obj()
    obj["reward"][1][1][0] = "7" * 900 + "x"
    err = assert_refused(capsys, "game", "show", _write(tmp_path / "g.json", obj),
                         fragment="reward[1, 1, 0]: '7777")
    assert len(err) <= MAX_MESSAGE_CHARS + 1 and "...'" in err
    obj = _prop1_obj()
    obj["states"] = ["A" * 5000, "A" * 5000]
    err = assert_refused(capsys, "game", "show", _write(tmp_path / "g.json", obj),
                         fragment="states[1]: duplicate state name")
    assert len(err) <= MAX_MESSAGE_CHARS + 1


# ---------------------------------------------------------------------------- one sparse parser
@pytest.mark.parametrize("entries", [
    [[0, 0, 0, 1]],                              # too short
    [[0, 2, 0, 1, 1]],                           # index out of range
    [[0, 0.0, 0, 1, 1]],                         # a float index
    [[0, 0, 0, 1, "1/2"], [0, 0, 0, 1, "1/2"]],  # duplicate
    [[0, 0, 0, 1, "-1/2"]],                      # negative probability
    [[0, 0, 0, 1, "\u0661"]],                    # not a number
    "entries",                                   # not a list
])
def test_constructor_and_file_refuse_sparse_entries_alike(entries):
    """Same entries, same exception type and message, whether they come from a file or the API."""
    obj = _prop1_obj()
    obj["transition"] = {"sparse": entries}
    with pytest.raises(GameValidationError) as from_file:
        io.game_from_json(obj)
    with pytest.raises(GameValidationError) as from_api:
        tg.TeamGame.from_arrays(reward=np.zeros((2, 2, 2)), transition={"sparse": entries},
                                discount=Fraction(1, 2))
    assert type(from_file.value) is type(from_api.value)
    assert str(from_file.value) == str(from_api.value)
    assert str(from_file.value).startswith("transition.sparse")


@pytest.mark.parametrize("discount", [Fraction(10**400), 10**400, "1e999", Fraction(10**400 - 1, 10**400),
                                      float("inf"), np.float64("nan")])
def test_discount_outside_the_range_never_overflows(discount):
    """An exact discount is checked before it becomes a float; one that rounds to 1.0 is refused too."""
    with pytest.raises(GameValidationError, match="^discount: "):
        tg.TeamGame.from_arrays(reward=np.zeros((1, 1, 1)), transition={"sparse": []}, discount=discount)


def test_game_show_says_rows_were_renormalized_and_escapes_names(capsys, tmp_path):
    g = _slack_game().replace(states=["A\x1b[2J", "B\nC"])
    path = tmp_path / "g.json"
    io.save_game(g, path)
    obj = json.loads(path.read_text())
    obj["transition"] = np.where(np.asarray(obj["transition"]) > 0.5, 0.5 + 9e-10, 0.5).tolist()
    path.write_text(json.dumps(obj))
    code, out, err = run_main(capsys, "game", "show", str(path))
    assert code == 0 and err == ""
    assert "renormalized       8 float rows" in out
    assert "\x1b" not in out and "A\\x1b[2J, B\\nC" in out
    code, out, _ = run_main(capsys, "game", "show", str(path), "--format", "json")
    assert code == 0 and json.loads(out)["renormalized_rows"] == 8


# ---------------------------------------------------------------------------- found in acceptance


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_or_a_device_as_sweep_configuration_or_sweep_game_is_refused_at_once(capsys, tmp_path):
    """A FIFO configuration blocked the reader; a FIFO game in ``[[game]]`` too; /dev/zero ran out of
    memory (MemoryError traceback)."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    for name, target in (("f.toml", "pipe.toml"), ("z.toml", "/dev/zero")):
        (tmp_path / name).write_text(f'[[game]]\nfile = "{target}"\n')
    with deadline(10):
        assert_refused(capsys, "sweep", str(fifo), "--dry-run", fragment="not a regular file (a FIFO")
        assert_refused(capsys, "sweep", str(tmp_path / "f.toml"), "--dry-run", fragment="a FIFO")
        assert_refused(capsys, "sweep", str(tmp_path / "z.toml"), "--dry-run",
                       fragment="a character device")


def test_float_literals_of_json_and_toml_are_never_silently_zero(capsys, tmp_path):
    """As a string ``"1e-100000000"`` was refused, as a JSON or TOML number it was silently 0."""
    with pytest.raises(FormatError, match="read as 0"):
        io.loads_json('{"x": 1e-100000000}')
    with pytest.raises(FormatError, match="read as 0"):
        io.loads_json("[1e-400]")
    assert io.loads_json("[0e-5, -0.0, 2.5e-3]") == [0.0, -0.0, 0.0025]  # true zeros stay
    obj = _prop1_obj()
    text = json.dumps(obj).replace(json.dumps(obj["discount"]), "1e-100000000")
    (tmp_path / "g.json").write_text(text)
    assert_refused(capsys, "game", "show", str(tmp_path / "g.json"), fragment="read as 0")
    (tmp_path / "c.json").write_text(
        '{"family": [{"family": "prop1", "m": 2, "n": 3, "gamma": 1e-100000000}]}')
    assert_refused(capsys, "sweep", str(tmp_path / "c.json"), "--dry-run", fragment="read as 0")
    (tmp_path / "c.toml").write_text('[[family]]\nfamily = "prop1"\nm = 2\nn = 3\ngamma = 1e-100000000\n')
    assert_refused(capsys, "sweep", str(tmp_path / "c.toml"), "--dry-run", fragment="read as 0")


@pytest.mark.parametrize("big", ["1e308", "1e18"])
def test_rewards_beyond_the_certifiable_value_scale_are_refused(capsys, tmp_path, big):
    """Rewards +-1e308 were a ValueError traceback from linprog, 1e18 a HiGHS 'model error' (exit 1)."""
    obj = _prop1_obj()
    obj["reward"][0][0][0] = big
    obj["reward"][0][1][1] = "-" + big
    assert_refused(capsys, "solve", _write(tmp_path / "g.json", obj), "--equilibrium", "both",
                   fragment="reward[0, 0, 0]")


def test_rewards_within_the_value_scale_still_solve_and_scale_the_value():
    """Below the bound nothing changes: rewards times 1e12 give the value times 1e12 (r -> a r)."""
    obj = _prop1_obj()
    g = io.game_from_json(obj)
    obj["reward"] = (np.vectorize(lambda x: float(Fraction(x)))(np.array(obj["reward"], dtype=object))
                     * 1e12).tolist()
    v, w = tg.solve_correlated(g).value, tg.solve_correlated(io.game_from_json(obj)).value
    assert w == pytest.approx(1e12 * v, rel=1e-9)


def test_solve_table_escapes_state_names(capsys, tmp_path):
    """The per-state table of ``solve`` printed a state's newline and terminal escape raw."""
    obj = _prop1_obj()
    obj["states"] = ["S1\n\x1b[2J", "S2"]
    obj["initial"] = "S1\n\x1b[2J"
    code, out, err = run_main(capsys, "solve", _write(tmp_path / "g.json", obj))
    assert code == 0, err
    assert "\x1b" not in out and "S1\\n\\x1b[2J" in out


def test_reward_scale_of_a_game_that_surely_ends_uses_its_horizon():
    """With gamma = 1 (an acyclic game) the horizon is the number of states, not 1 / (1 - gamma)."""
    one_shot = {"transition": [[[[0], [0]], [[0], [0]]]], "discount": 1}
    assert tg.TeamGame.from_arrays(reward=[[[1e14, 0], [0, 1]]], **one_shot).discount == 1
    with pytest.raises(GameValidationError, match="horizon 1"):
        tg.TeamGame.from_arrays(reward=[[[1e16, 0], [0, 1]]], **one_shot)
