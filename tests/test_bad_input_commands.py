"""Bad input to the writing commands (learn, plot, sweep, game make, solve --save-policy).

Each case: exit 2, exactly one line on stderr, no traceback, and nothing written or changed.  The
cases are the ones of the issue on the researcher's surface (files destroyed, tracebacks, hangs and
memory blow-ups in plot and sweep); each would fail on the behaviour before the fix.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from cli_run import assert_parse_refused, assert_refused, run_main

import teamgames as tg
from teamgames import cli, io


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir()) if p.is_file()}


@pytest.fixture
def game_file(tmp_path: Path) -> Path:
    path = tmp_path / "G.json"
    io.save_game(tg.prop1(2, 3, "1/2"), path)
    return path


# ----------------------------------------------------------------------------- output safety


_LEARN = ["--learner", "q", "--steps", "200", "--n-envs", "4", "--eval-points", "2"]


@pytest.mark.parametrize("via", ["same", "symlink", "hardlink"])
def test_learn_refuses_to_overwrite_its_game(capsys, tmp_path, game_file, via):
    target = game_file
    if via == "symlink":
        target = tmp_path / "link.json"
        target.symlink_to(game_file)
    elif via == "hardlink":
        target = tmp_path / "hard.json"
        os.link(game_file, target)
    before = _snapshot(tmp_path)
    assert_refused(capsys, "learn", str(game_file), *_LEARN, "-o", str(target), fragment="input")
    assert _snapshot(tmp_path) == before


def test_solve_save_policy_refuses_to_overwrite_its_game(capsys, tmp_path, game_file):
    before = _snapshot(tmp_path)
    assert_refused(capsys, "solve", str(game_file), "--save-policy", str(game_file), fragment="--save-policy")
    assert _snapshot(tmp_path) == before


def test_evaluate_refuses_to_overwrite_its_policy(capsys, tmp_path):
    policy = tmp_path / "policy.json"
    code, _, err = run_main(capsys, "solve", "prop1", "--m", "2", "--n", "3", "--save-policy", str(policy))
    assert code == 0, err
    before = _snapshot(tmp_path)
    assert_refused(capsys, "evaluate", "prop1", "--m", "2", "--n", "3", str(policy), "-o", str(policy),
                   fragment="input")
    assert _snapshot(tmp_path) == before


def test_game_make_refuses_to_overwrite_its_payoff(capsys, tmp_path):
    payoff = tmp_path / "payoff.json"
    payoff.write_text("[[1, 0], [0, 1]]")
    assert_refused(capsys, "game", "make", "normal-form", "--payoff", str(payoff), "-o", str(payoff),
            fragment="input")
    assert payoff.read_text() == "[[1, 0], [0, 1]]"


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("argv", [
    ["game", "make", "prop1", "--m", "2", "--n", "3"],
    ["learn", "prop1", "--m", "2", "--n", "3", *_LEARN],
    ["solve", "prop1", "--m", "2", "--n", "3", "--save-policy"],
    ["verify", "prop1", "--m", "2", "--n", "3"],
])
def test_a_device_is_never_replaced(capsys, argv):
    """``-o /dev/full`` is refused before anything runs: no temporary file is renamed over it."""
    st = os.stat("/dev/full")
    assert_refused(capsys, *argv, *([] if argv[-1] == "--save-policy" else ["-o"]), "/dev/full",
            fragment="not a regular file")
    after = os.stat("/dev/full")
    assert (after.st_ino, after.st_rdev, after.st_mode) == (st.st_ino, st.st_rdev, st.st_mode)


def test_a_directory_is_not_an_output(capsys, tmp_path):
    assert_refused(capsys, "learn", "prop1", "--m", "2", "--n", "3", *_LEARN, "-o", str(tmp_path),
            fragment="directory")


# ------------------------------------------------------------------------------ sweep configs


def _prop1_config(**extra: object) -> dict:
    return {"solvers": ["correlated"], "family": [{"family": "prop1", "m": 2, "n": 3, "gamma": "1/2"}],
            **extra}


def _sweep_refused(capsys, tmp_path: Path, config_name: str, content: bytes | str, *extra: str,
                   fragment: str = "") -> str:
    cfg = tmp_path / config_name
    cfg.write_bytes(content.encode() if isinstance(content, str) else content)
    before = _snapshot(tmp_path)
    err = assert_refused(capsys, "sweep", str(cfg), "-j", "1", *extra, fragment=fragment)
    assert _snapshot(tmp_path) == before, "nothing may be written"
    return err


_GAMMA_JSON = '{"family": [{"family": "prop1", "m": 2, "n": 3, "gamma": GAMMA}]}'


@pytest.mark.parametrize("gamma", ["NaN", "Infinity", "-Infinity", "1e400", '"1e-100000000"', '"abc"',
                                   '"\u0661/2"', '"1/0"'])
def test_json_config_bad_discounts(capsys, tmp_path, gamma):
    _sweep_refused(capsys, tmp_path, "c.json", _GAMMA_JSON.replace("GAMMA", gamma))


@pytest.mark.parametrize("gamma", ["nan", "inf", "-inf", '"1e-100000000"'])
def test_toml_config_bad_discounts(capsys, tmp_path, gamma):
    text = f'[[family]]\nfamily = "prop1"\nm = 2\nn = 3\ngamma = {gamma}\n'
    _sweep_refused(capsys, tmp_path, "c.toml", text, fragment="gamma")


@pytest.mark.parametrize("name, text", [
    ("c.json", '{"time_limit": Infinity, "family": [{"m": 2, "n": 3, "k": 2}]}'),
    ("c.json", '{"time_limit": NaN, "family": [{"m": 2, "n": 3, "k": 2}]}'),
    ("c.toml", 'time_limit = inf\n[[family]]\nm = 2\nn = 3\nk = 2\n'),
    ("c.toml", 'time_limit = nan\n[[family]]\nm = 2\nn = 3\nk = 2\n'),
    ("c.toml", 'tol = nan\n[[family]]\nm = 2\nn = 3\nk = 2\n'),
])
def test_configs_with_infinite_or_nan_settings(capsys, tmp_path, name, text):
    _sweep_refused(capsys, tmp_path, name, text)


@pytest.mark.parametrize("name, text", [
    ("c.json", '{"family": [{"m": 2, "m": 3, "n": 3, "k": 2}]}'),
    ("c.toml", '[[family]]\nm = 2\nm = 3\nn = 3\nk = 2\n'),
])
def test_configs_with_duplicate_keys(capsys, tmp_path, name, text):
    _sweep_refused(capsys, tmp_path, name, text)


@pytest.mark.parametrize("name, text", [
    ("c.json", "[" * 100_000 + "]" * 100_000),
    ("c.json", '{"a": ' * 100_000 + "1" + "}" * 100_000),
    ("c.toml", "a = " + "[" * 100_000 + "]" * 100_000 + "\n"),
    ("c.toml", "a = " + "{b = " * 100_000 + "1" + "}" * 100_000 + "\n"),
])
def test_configs_nested_100000_deep(capsys, tmp_path, name, text):
    _sweep_refused(capsys, tmp_path, name, text, fragment="deep")


@pytest.mark.parametrize("name", ["c.json", "c.toml"])
def test_latin1_config(capsys, tmp_path, name):
    text = ('{"name": "caf\u00e9", "family": [{"m": 2, "n": 3, "k": 2}]}' if name.endswith("json")
            else 'name = "caf\u00e9"\n[[family]]\nm = 2\nn = 3\nk = 2\n')
    _sweep_refused(capsys, tmp_path, name, text.encode("latin-1"), fragment="UTF-8")


@pytest.mark.parametrize("text, fragment", [
    (json.dumps({"family": [{"m": list(range(1, 201)), "n": list(range(2, 202)),
                             "k": list(range(1, 201)), "gamma": [f"{i}/101" for i in range(100)]}]}),
     "800000000 tasks"),
    ('{"random": [{"states": 2, "team_actions": [2, 2], "adversary_actions": 2, "seeds": 1000000000}]}',
     "1000000000 tasks"),
], ids=["grid-200x200x200x100", "seeds-1e9"])
def test_huge_grids_are_counted_not_built(capsys, tmp_path, text, fragment):
    """A 200x200x200x100 grid and 10^9 seeds are refused, with --dry-run too, in little memory."""
    import time
    import tracemalloc

    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        for extra in ((), ("--dry-run",)):
            _sweep_refused(capsys, tmp_path, "c.json", text, *extra, fragment=fragment)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50 * 2**20 and time.perf_counter() - t0 < 20


def test_jobs_beyond_the_bound_are_refused(capsys, tmp_path):
    _sweep_refused(capsys, tmp_path, "c.json", json.dumps(_prop1_config()), "-j", "100000",
                   fragment="--jobs")


@pytest.mark.parametrize("address", ["not a url", "http://127.0.0.1:9", "tcp://", "tcp://host",
                                     "tcp://127.0.0.1:99999"])
def test_malformed_scheduler_addresses(capsys, tmp_path, address):
    _sweep_refused(capsys, tmp_path, "c.json", json.dumps(_prop1_config()), "--scheduler", address,
                   fragment="scheduler")


def _cli_subprocess(args: list[str], cwd: Path, timeout: float) -> tuple[int, str]:
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    proc = subprocess.run([sys.executable, "-m", "teamgames.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)
    return proc.returncode, proc.stderr


@pytest.mark.slow  # a CLI subprocess that imports dask and waits out its connect timeout
def test_scheduler_that_refuses_the_connection(tmp_path):
    pytest.importorskip("dask.distributed")
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps(_prop1_config()))
    code, err = _cli_subprocess(["sweep", str(cfg), "--scheduler", "tcp://127.0.0.1:9",
                                 "--connect-timeout", "1"], tmp_path, timeout=60)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert not (tmp_path / "c.csv").exists()


@pytest.mark.slow  # a CLI subprocess that imports dask and waits out its connect timeout
def test_scheduler_that_accepts_and_stays_silent(tmp_path):
    """A loopback socket that accepts every connection and never answers: refused within seconds."""
    import socket
    import threading
    import time

    pytest.importorskip("dask.distributed")
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps(_prop1_config()))
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held: list[socket.socket] = []

    def accept() -> None:
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    t0 = time.monotonic()
    try:
        code, err = _cli_subprocess(["sweep", str(cfg), "--scheduler",
                                     f"tcp://127.0.0.1:{server.getsockname()[1]}",
                                     "--connect-timeout", "1"], tmp_path, timeout=60)
    finally:
        server.close()
        for c in held:
            c.close()
    assert code == 2 and len(err.strip().splitlines()) == 1 and "no answer" in err, err
    assert time.monotonic() - t0 < 30
    assert not (tmp_path / "c.csv").exists()


# ------------------------------------------------------------------------------ sweep outputs


def test_sweep_output_that_is_its_config(capsys, tmp_path):
    _sweep_refused(capsys, tmp_path, "c.json", json.dumps(_prop1_config()), "-o",
                   str(tmp_path / "c.json"))


def test_sweep_output_that_is_a_hard_link_to_a_game_file(capsys, tmp_path, game_file):
    os.link(game_file, tmp_path / "out.csv")
    cfg = {"solvers": ["correlated"], "game": [{"file": game_file.name}]}
    _sweep_refused(capsys, tmp_path, "c.json", json.dumps(cfg), "-o", str(tmp_path / "out.csv"),
                   fragment="input")


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_sweep_output_device(capsys, tmp_path):
    _sweep_refused(capsys, tmp_path, "c.json", json.dumps(_prop1_config()), "-o", "/dev/full",
                   fragment="regular file")


@pytest.mark.parametrize("content", [b"my notes\nsecond line, no newline", b"a,b\n1,2\n", b"",
                                     b"# teamgames.sweep/4 sweep=abc\n"])
def test_a_file_that_is_not_a_sweep_csv_is_never_touched(capsys, tmp_path, content):
    notes = tmp_path / "notes.txt"
    notes.write_bytes(content)
    if not content:  # an empty file is a new sweep file; nothing else may be taken over
        return
    for extra in ((), ("--dry-run",)):
        _sweep_refused(capsys, tmp_path, "c.json", json.dumps(_prop1_config()), "-o", str(notes),
                       *extra, fragment="not a")
    assert notes.read_bytes() == content


def _placeholder(monkeypatch) -> None:
    import teamgames.sweep as sweep_module

    def fake(task):
        return {"cor_value": 1.0, "cor_status": "optimal"}

    monkeypatch.setattr(sweep_module.run_sweep, "__kwdefaults__",
                        {**sweep_module.run_sweep.__kwdefaults__, "task_function": fake})


def test_a_sweep_csv_with_an_invalid_utf8_row(capsys, tmp_path, monkeypatch):
    _placeholder(monkeypatch)
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps(_prop1_config(family=[{"family": "prop1", "m": 2, "n": 3,
                                                      "gamma": ["1/2", "1/3"]}])))
    assert run_main(capsys, "sweep", str(cfg), "-j", "1")[0] == 0
    out = tmp_path / "c.csv"
    lines = out.read_bytes().splitlines(keepends=True)
    lines[-1] = lines[-1].replace(b"prop1", b"pr\xe9p1")
    out.write_bytes(b"".join(lines))
    before = out.read_bytes()
    for extra in ((), ("--dry-run",)):
        assert_refused(capsys, "sweep", str(cfg), "-j", "1", *extra, fragment="UTF-8")
    assert_refused(capsys, "plot", str(out), "-o", str(tmp_path / "f.png"), fragment="UTF-8")
    assert out.read_bytes() == before and not (tmp_path / "f.png").exists()


def test_a_different_sweep_cannot_append(capsys, tmp_path, monkeypatch):
    _placeholder(monkeypatch)
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(_prop1_config()))
    b.write_text(json.dumps(_prop1_config(tol=1e-3)))  # same task ids, another tolerance
    out = tmp_path / "s.csv"
    assert run_main(capsys, "sweep", str(a), "-j", "1", "-o", str(out))[0] == 0
    before = out.read_bytes()
    assert_refused(capsys, "sweep", str(b), "-j", "1", "-o", str(out), fragment="different sweep")
    assert out.read_bytes() == before
    assert run_main(capsys, "sweep", str(a), "-j", "1", "-o", str(out))[0] == 0  # its own resumes
    assert out.read_bytes() == before


@pytest.mark.parametrize("via", ["symlink", "hardlink"])
def test_the_sweep_lock_is_per_file(tmp_path, via):
    """While one sweep writes, a second on the same file under another name is refused."""
    from teamgames.errors import FormatError
    from teamgames.sweep import SweepTask, run_sweep

    out = tmp_path / "s.csv"
    other = tmp_path / "other.csv"
    tasks = [SweepTask(f"t{i}", "random", {"seed": i}) for i in range(3)]
    seen: list[str] = []

    def task(t: SweepTask) -> dict:
        if t.task_id == "t1":
            if not other.exists():
                other.symlink_to(out) if via == "symlink" else os.link(out, other)
            try:
                run_sweep(tasks, other, n_jobs=1, task_function=lambda _t: {})
            except FormatError as exc:
                seen.append(str(exc))
        return {"cor_value": float(t.params["seed"])}

    run_sweep(tasks, out, n_jobs=1, task_function=task)
    assert len(seen) == 1 and "another sweep" in seen[0]
    rows = out.read_text().splitlines()
    assert len(rows) == 2 + 3  # the header and one row per task: no duplicate rows
    # no *.lock files: the results, their timings, and the other name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.csv", "s.csv", "s.timings.csv"]


# ------------------------------------------------------------------------------------- plot


@pytest.fixture
def sweep_csv(tmp_path: Path) -> Path:
    from teamgames.sweep import SweepTask, run_sweep

    def fake(task):
        return {"cor_value": 2.0, "cor_lower": 2.0, "cor_upper": 2.0, "cor_status": "optimal",
                "dec_value": 1.0, "dec_lower": 1.0, "dec_upper": 1.0, "dec_status": "optimal",
                "ratio": 2.0}

    out = tmp_path / "s.csv"
    tasks = [SweepTask(f"t{s}", "family", {"family": "chain", "m": 2, "n": 3, "k": 2, "gamma": g})
             for s, g in enumerate(["1/2", "9/10"])]
    run_sweep(tasks, out, n_jobs=1, task_function=fake)
    return out


@pytest.mark.parametrize("dpi", ["0", "-5", "1000000", "abc", "1" * 5000])
def test_plot_dpi_out_of_range(capsys, tmp_path, sweep_csv, dpi):
    assert_refused(capsys, "plot", str(sweep_csv), "-o", str(tmp_path / "f.png"), "--dpi", dpi, fragment="--dpi")
    assert not (tmp_path / "f.png").exists()


def _with_cell(path: Path, column: str, value: str) -> None:
    from teamgames.sweep import SWEEP_COLUMNS

    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    cells = lines[2].rstrip("\n").split(",")
    cells[SWEEP_COLUMNS.index(column)] = value
    lines[2] = ",".join(cells) + "\n"
    path.write_text("".join(lines), encoding="utf-8")


@pytest.mark.parametrize("column, value", [("gamma", "abc"), ("m", "x"), ("m", "9" * 5000),
                                           ("gamma", "1e-100000000"), ("gamma", "\u0661/2"),
                                           ("cor_value", "1e999999"), ("ratio", "two")])
def test_plot_of_bad_csv_cells(capsys, tmp_path, sweep_csv, column, value):
    _with_cell(sweep_csv, column, value)
    assert_refused(capsys, "plot", str(sweep_csv), "-o", str(tmp_path / "f.png"), fragment=column)
    assert not (tmp_path / "f.png").exists()


@pytest.mark.parametrize("content", [bytes(range(256)) * 4, b"\x89PNG\r\n\x1a\n\x00\x00",
                                     b"# teamgames.sweep/4 sweep=" + b"0" * 64 + b"\n\x00\x00\n"])
def test_plot_of_a_binary_csv(capsys, tmp_path, content):
    binary = tmp_path / "b.csv"
    binary.write_bytes(content)
    assert_refused(capsys, "plot", str(binary), "-o", str(tmp_path / "f.png"))
    assert not (tmp_path / "f.png").exists()


@pytest.mark.parametrize("curve", [{"steps": 5, "worst_case_value": [0.1]},
                                   {"steps": [0, 1], "worst_case_value": 5},
                                   {"steps": ["a", 1], "worst_case_value": [0.1, 0.2]},
                                   {"steps": [], "worst_case_value": []},
                                   {"steps": [True], "worst_case_value": [0.1]},
                                   "curve"])
def test_plot_of_a_run_with_a_broken_curve(capsys, tmp_path, curve):
    run = tmp_path / "r.json"
    run.write_text(json.dumps({"format": "teamgames.run/1", "learner": "q", "curve": curve}))
    assert_refused(capsys, "plot", str(run), "-o", str(tmp_path / "f.png"), fragment="r.json")
    assert not (tmp_path / "f.png").exists()


def test_plot_output_that_is_an_input(capsys, tmp_path, sweep_csv):
    link = tmp_path / "f.png"
    link.symlink_to(sweep_csv)
    before = sweep_csv.read_bytes()
    assert_refused(capsys, "plot", str(sweep_csv), "-o", str(link), fragment="input")
    assert sweep_csv.read_bytes() == before and link.is_symlink()


# ------------------------------------------------------------------------------------ learn


@pytest.mark.parametrize("option, value", [("--n-envs", "1000000000"), ("--eval-points", "1000000000"),
                                           ("--signal", "1000000000"), ("--seeds", "1000000000"),
                                           ("--steps", "1e30"), ("--n-envs", "0")])
def test_learn_counts_that_would_exhaust_memory_or_time(capsys, tmp_path, option, value):
    assert_refused(capsys, "learn", "prop1", "--m", "2", "--n", "3", *_LEARN, option, value,
            "-o", str(tmp_path / "r.json"), fragment=option)
    assert not (tmp_path / "r.json").exists()


@pytest.mark.parametrize("column, value", [("n", "9" * 18), ("m", "9" * 18), ("k", "9" * 18)])
def test_plot_of_absurd_but_parseable_sizes_ends_quickly(capsys, tmp_path, sweep_csv, column, value):
    """A count of 10^18 - 1 is read; the figure skips the reference curves instead of computing
    m^(k(n-2)) for it."""
    _with_cell(sweep_csv, column, value)
    code, _, err = run_main(capsys, "plot", str(sweep_csv), "-o", str(tmp_path / "f.png"))
    assert code == 0, err


def test_plot_of_a_count_beyond_10_to_the_18(capsys, tmp_path, sweep_csv):
    _with_cell(sweep_csv, "m", "9" * 19)
    assert_refused(capsys, "plot", str(sweep_csv), "-o", str(tmp_path / "f.png"), fragment="too large")


# ----------------------------------------------------------------------------- every option


def _typed_options() -> list[tuple[tuple[str, ...], str]]:
    """``(command path, option)`` for every option of every command that converts its value."""
    import argparse

    found: list[tuple[tuple[str, ...], str]] = []

    def walk(parser: argparse.ArgumentParser, path: tuple[str, ...]) -> None:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, (*path, name))
            elif action.option_strings and action.type is not None and action.nargs != 0:
                found.append((path, action.option_strings[-1]))

    walk(cli.build_parser(), ())
    return found


_TYPED = _typed_options()


def test_the_option_walk_sees_every_command():
    commands = {path[0] for path, _ in _TYPED}
    assert set(cli.COMMANDS) <= commands | {"game"}, commands
    assert (("solve",), "--max-iter") in _TYPED and (("sweep",), "--jobs") in _TYPED


@pytest.mark.parametrize("value", ["\u0661", "1_0", "nan", "1e-100000000", "9" * 5000, "0x10"])
def test_every_numeric_option_refuses_text_outside_the_number_grammar(capsys, value):
    """``int`` reads ``'1_0'`` as 10 and ``'١'`` as 1: no option of any command may do so."""
    parser = cli.build_parser()  # main's parser, built once for the 97 options
    for path, option in _TYPED:
        err = assert_parse_refused(capsys, parser, *path, f"{option}={value}", fragment=option)
        assert len(err) < 400, err


def test_every_option_refuses_an_empty_value(capsys, tmp_path, game_file):
    """``--save-policy ''`` used to exit 0 writing nothing, ``learn -o ''`` too."""
    before = _snapshot(tmp_path)
    for argv in (["solve", str(game_file), "--save-policy", ""],
                 ["learn", str(game_file), *_LEARN, "-o", ""],
                 ["sweep", str(game_file), "-o", ""],
                 ["game", "make", "prop1", "--m", "2", "--n", "3", "-o", ""],
                 ["solve", ""], ["game", "show", ""]):
        assert_refused(capsys, *argv, fragment="an empty value")
    assert _snapshot(tmp_path) == before


def test_connect_timeout_beyond_a_day_is_refused_before_connecting(capsys, tmp_path):
    """``--connect-timeout 1e300`` was an OverflowError traceback inside the connection thread."""
    _sweep_refused(capsys, tmp_path, "c.json", json.dumps(_prop1_config()),
                   "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1e300",
                   fragment="connect timeout")


@pytest.mark.parametrize("argv, fragment", [
    (["learn", "prop1", "--m", "2", "--n", "3", "--steps", "9" * 20], "--steps"),
    (["verify", "pou", "--samples", "1000000"], "--samples"),
    (["learn", "prop1", "--m", "2", "--n", "3", "--adversary", "mistake-fixed",
      "--mistake-member", "\u0661"], "--mistake-member"),
    (["plot", "x.csv", "-o", "f.png", "--dpi", "2_00"], "--dpi"),
])
def test_counts_beyond_their_work_limit_or_grammar_are_refused(capsys, argv, fragment):
    """--steps 10**20 ran for ever (and overflowed the curve's int64), --samples 10**6 too.

    Only the parser runs here, so that a regression fails at once instead of starting the work.
    """
    with pytest.raises(SystemExit) as exc:
        cli.build_parser().parse_args(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and len(err.strip().splitlines()) == 1 and fragment in err, err


# ------------------------------------------------------------------------- names and sizes


@pytest.mark.parametrize("value, item, shown", [("2,x", 2, "'x'"), ("x,2", 1, "'x'"),
                                                ("2,3,abc", 3, "'abc'"), ("2x0", 2, "'0'")])
def test_team_actions_name_the_bad_item_as_written(capsys, tmp_path, value, item, shown):
    """``--team-actions 2,x`` named its bad item ``''`` (the x was read as a separator)."""
    for argv in (["game", "make", "random", "--states", "2", "--adversary-actions", "2", "-o",
                  str(tmp_path / "g.json")],
                 ["game", "show", "--family", "random", "--states", "2", "--adversary-actions", "2"]):
        err = assert_refused(capsys, *argv, "--team-actions", value, fragment="--team-actions")
        assert f"item {item} " in err and shown in err, err
    assert not (tmp_path / "g.json").exists()


def test_duplicate_solvers_in_a_sweep_config_are_refused(capsys, tmp_path):
    for config, key in ((_prop1_config(solvers=["correlated", "correlated"]), "c.json.solvers[1]"),
                        ({"family": [{"family": "prop1", "m": 2, "n": 3,
                                      "solvers": ["decentralized", "correlated", "decentralized"]}]},
                         "c.json.family[0].solvers[2]")):
        for extra in ((), ("--dry-run",)):
            err = _sweep_refused(capsys, tmp_path, "c.json", json.dumps(config), *extra, fragment=key)
            assert "twice" in err


# 400 states x 36 joint actions x 8 adversary actions, dense rows: about 4.3 GiB to build, more than
# the default limit of 4 GiB (teamgames.memory); 100 x 16 x 4 dense rows: about 61 MiB.
_TOO_LARGE = {"solvers": ["correlated"], "random": [{"states": 400, "team_actions": [6, 6],
                                                       "adversary_actions": 8, "seeds": 1}]}
_MID_SIZE = {"solvers": ["correlated"], "random": [{"states": 100, "team_actions": [4, 4],
                                                      "adversary_actions": 4, "seeds": 1}]}


@pytest.mark.parametrize("extra", [(), ("--dry-run",)])
def test_a_sweep_task_too_large_to_build_is_refused_before_it_starts(capsys, tmp_path, extra):
    """It passed --dry-run, and the run recorded an error row after starting workers."""
    err = _sweep_refused(capsys, tmp_path, "c.json", json.dumps(_TOO_LARGE), *extra,
                         fragment="random:states=400:team=6x6")
    assert "more than the memory limit of 4.0 GiB" in err and "needs about" in err
    assert not (tmp_path / "c.csv").exists()


def test_sweep_memory_limit_decides_which_games_may_be_built(capsys, tmp_path):
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps(_MID_SIZE))
    assert run_main(capsys, "sweep", str(cfg), "--dry-run")[0] == 0
    err = assert_refused(capsys, "sweep", str(cfg), "--dry-run", "--memory-limit", "10M",
                         fragment="more than the memory limit of 10.0 MiB")
    assert "needs about" in err
    # the limit is not part of the sweep's identity: the same file resumes under another limit
    from teamgames.sweep import load_sweep_config, sweep_digest

    tasks = load_sweep_config(cfg).tasks
    limited = [type(t)(t.task_id, t.kind, {**t.params, "memory_limit": 10**9}) for t in tasks]
    assert sweep_digest(limited) == sweep_digest(tasks)


def test_game_import_never_replaces_a_fifo(capsys, tmp_path):
    """``game import -o`` renamed its temporary file over whatever stood at the output."""
    pytest.importorskip("pyspiel")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert_refused(capsys, "game", "import", "matching_pennies_3p", "--team", "0,1", "--adversary", "2",
                   "-o", str(fifo), fragment="not a regular file")
    import stat

    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
