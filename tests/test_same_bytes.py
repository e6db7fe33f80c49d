"""The same input (and seed) gives the same bytes, for every file a command writes.

Each writing command runs twice in this process on small games and the two files are compared
byte for byte; a result file that held a time, a date, a process id or the order in which workers
finished would differ.  For sweeps also: one worker against two, and a run interrupted (rows cut,
out of order, a partial line) then resumed against an uninterrupted one.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest
from cli_run import run_main

_LEARN = ["--steps", "300", "--n-envs", "2", "--eval-points", "2", "--seed", "3"]


def _twice(capsys, tmp_path: Path, name: str, *argv: str, flag: str = "-o") -> bytes:
    """Run ``teamgames ARGV -o FILE`` twice to two files; both succeed with the same bytes."""
    outs = []
    for i in (1, 2):
        path = tmp_path / f"run{i}" / name
        path.parent.mkdir(exist_ok=True)
        code, _, err = run_main(capsys, *argv, flag, str(path))
        assert code == 0, err
        outs.append(path.read_bytes())
    assert outs[0] and outs[0] == outs[1]
    return outs[0]


@pytest.mark.parametrize("family", [
    ["prop1", "--m", "2", "--n", "3", "--gamma", "1/2"],
    ["chain", "--m", "2", "--n", "3", "--k", "3"],
    ["random", "--states", "3", "--team-actions", "2,2", "--adversary-actions", "2", "--seed", "7"],
    ["random", "--states", "6", "--team-actions", "2,2", "--adversary-actions", "2", "--seed", "7",
     "--successors", "2", "--transition-form", "sparse"],
    ["pursuit", "--rows", "2", "--cols", "2"],
])
def test_game_make(capsys, tmp_path, family):
    _twice(capsys, tmp_path, "g.json", "game", "make", *family)


def test_game_make_normal_form(capsys, tmp_path):
    payoff = tmp_path / "payoff.json"
    payoff.write_text("[[[1, 0], [0, 0]], [[0, 0], [0, 1]]]")
    _twice(capsys, tmp_path, "g.json", "game", "make", "normal-form", "--payoff", str(payoff))


def test_game_import(capsys, tmp_path):
    pytest.importorskip("pyspiel")
    _twice(capsys, tmp_path, "g.json", "game", "import", "matching_pennies_3p", "--team", "0,1",
           "--adversary", "2")


def test_random_games_of_two_seeds_differ(capsys, tmp_path):
    """The comparison can fail: another seed, other bytes."""
    files = []
    for seed in ("7", "8"):
        path = tmp_path / f"g{seed}.json"
        code, _, err = run_main(capsys, "game", "make", "random", "--states", "3", "--team-actions", "2,2",
                                "--adversary-actions", "2", "--seed", seed, "-o", str(path))
        assert code == 0, err
        files.append(path.read_bytes())
    assert files[0] != files[1]


@pytest.mark.parametrize("equilibrium", ["correlated", "decentralized"])
def test_solve_policy(capsys, tmp_path, equilibrium):
    _twice(capsys, tmp_path, "policy.json", "solve", "chain", "--m", "2", "--n", "3", "--k", "2",
           "--equilibrium", equilibrium, flag="--save-policy")


def test_solve_result(capsys, tmp_path):
    data = _twice(capsys, tmp_path, "result.json", "solve", "chain", "--m", "2", "--n", "3", "--k", "2",
                  "--equilibrium", "both")
    assert b'"seconds"' not in data and json.loads(data)["equilibrium"] == "both"


def test_verify_report(capsys, tmp_path):
    data = _twice(capsys, tmp_path, "report.json", "verify", "prop1", "--m", "2", "--n", "3")
    report = json.loads(data)
    assert report["proposition"] == "prop1" and "seconds" not in report and report["consistent"]


def test_verify_report_of_all_parts_has_no_time(capsys, tmp_path):
    path = tmp_path / "all.json"
    code, _, err = run_main(capsys, "verify", "all", "--m", "2", "--n", "3", "--k", "2", "--samples", "1",
                            "-o", str(path))
    report = json.loads(path.read_text())
    assert code == 0, err
    assert "seconds" not in report and all("seconds" not in part for part in report["parts"].values())


def test_evaluate_result(capsys, tmp_path):
    policy = tmp_path / "policy.json"
    game = ["chain", "--m", "2", "--n", "3", "--k", "2", "--gamma", "1/2"]
    code, _, err = run_main(capsys, "solve", *game, "--equilibrium", "decentralized", "--save-policy", str(policy))
    assert code == 0, err
    data = json.loads(_twice(capsys, tmp_path, "value.json", "evaluate", *game, str(policy), "--exact"))
    assert data["exact"] is not None and data["value"] == pytest.approx(float(Fraction(data["exact"])))


@pytest.mark.parametrize("learner", [["--learner", "q"], ["--learner", "pg"],
                                     ["--learner", "q-mi", "--signal", "2"]])
def test_learn_run(capsys, tmp_path, learner):
    data = _twice(capsys, tmp_path, "run.json", "learn", "prop1", "--m", "2", "--n", "3", *learner,
                  *_LEARN)
    assert "seconds" not in json.loads(data)


def test_learn_runs_of_several_seeds(capsys, tmp_path):
    for i in (1, 2):
        (tmp_path / f"run{i}").mkdir()
        code, _, err = run_main(capsys, "learn", "prop1", "--m", "2", "--n", "3", "--learner", "q",
                                *_LEARN, "--seeds", "2", "-o", str(tmp_path / f"run{i}" / "r.json"))
        assert code == 0, err
    names = sorted(p.name for p in (tmp_path / "run1").iterdir())
    assert len(names) == 2
    for name in names:
        assert (tmp_path / "run1" / name).read_bytes() == (tmp_path / "run2" / name).read_bytes()


# ---------------------------------------------------------------------------------- sweeps


_SWEEP = {"solvers": ["correlated", "decentralized"],
          "family": [{"family": "chain", "m": 2, "n": 3, "k": [1, 2], "gamma": ["1/2", "9/10"]}],
          "random": [{"states": 2, "team_actions": [2, 2], "adversary_actions": 2, "seeds": 2}]}


@pytest.fixture
def sweep_config(tmp_path: Path) -> Path:
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps(_SWEEP))
    return cfg


def _sweep(capsys, cfg: Path, out: Path, *extra: str) -> bytes:
    code, _, err = run_main(capsys, "sweep", str(cfg), "-o", str(out), *extra)
    assert code == 0, err
    return out.read_bytes()


def test_sweep_twice(capsys, tmp_path, sweep_config, sweep_csv):
    # the first run is the module's (``sweep_csv``, with ``--format json``: stdout, not the file)
    a = sweep_csv.read_bytes()
    assert _sweep(capsys, sweep_config, tmp_path / "b.csv", "-j", "1") == a
    header = a.decode().splitlines()[1].split(",")
    assert not {"seconds", "cor_seconds", "dec_seconds", "worker"} & set(header)


def test_sweep_interrupted_then_resumed(capsys, tmp_path, sweep_config, sweep_csv):
    """Rows left by a kill of a parallel run (two of them, out of task order, and a partial line):
    the resumed run ends with the bytes of an uninterrupted one (the module's ``sweep_csv``)."""
    whole = sweep_csv.read_bytes()
    lines = whole.decode().splitlines(keepends=True)
    cut = tmp_path / "cut.csv"
    cut.write_text("".join(lines[:2] + [lines[5], lines[3]]) + lines[4][:30], encoding="utf-8")
    code, out, err = run_main(capsys, "sweep", str(sweep_config), "-o", str(cut), "-j", "1")
    assert code == 0 and "2 already done" in out, err
    assert cut.read_bytes() == whole


@pytest.mark.slow
def test_sweep_one_worker_or_two(capsys, tmp_path, sweep_config):
    """Worker processes finish in any order; the file does not show it."""
    one = _sweep(capsys, sweep_config, tmp_path / "one.csv", "-j", "1")
    assert _sweep(capsys, sweep_config, tmp_path / "two.csv", "-j", "2") == one


# ----------------------------------------------------------------------------------- plots


@pytest.fixture(scope="module")
def sweep_csv(tmp_path_factory) -> Path:
    from teamgames import cli

    directory = tmp_path_factory.mktemp("sweep")
    (directory / "c.json").write_text(json.dumps(_SWEEP))
    assert cli.main(["sweep", str(directory / "c.json"), "-j", "1", "--format", "json"]) == 0
    return directory / "c.csv"


def _plot_twice(capsys, tmp_path: Path, sweep_csv: Path, figure: str, suffix: str) -> dict[str, bytes]:
    """The files of ``plot --figure FIGURE`` run twice; each figure the same bytes both times."""
    for i in (1, 2):
        code, _, err = run_main(capsys, "plot", str(sweep_csv), "--figure", figure, "-o",
                                str(tmp_path / f"run{i}.{suffix}"))
        assert code == 0, err
    first = {p.name[len("run1"):]: p.read_bytes() for p in tmp_path.glob(f"run1*.{suffix}")}
    second = {p.name[len("run2"):]: p.read_bytes() for p in tmp_path.glob(f"run2*.{suffix}")}
    assert first and first == second
    for data in first.values():
        assert b"CreationDate" not in data and b"<dc:date>" not in data
    return first


@pytest.mark.parametrize("suffix", [  # svg stays in the edit-test loop; each writer takes ~1 s
    pytest.param("png", marks=pytest.mark.slow), "svg", pytest.param("pdf", marks=pytest.mark.slow)])
def test_plot_of_a_sweep(capsys, tmp_path, sweep_csv, suffix):
    _plot_twice(capsys, tmp_path, sweep_csv, "value-intervals", suffix)


@pytest.mark.slow
@pytest.mark.parametrize("suffix", ["png", "svg", "pdf"])
def test_plot_of_every_sweep_figure(capsys, tmp_path, sweep_csv, suffix):
    files = _plot_twice(capsys, tmp_path, sweep_csv, "all", suffix)
    # solve-time too: the same timings file gives the same figure
    assert len(files) == 4 and f"-solve-time.{suffix}" in files


@pytest.mark.slow  # two learning runs first; test_plot_of_a_sweep[svg] checks the same writer fast
def test_plot_of_learning_runs(capsys, tmp_path):
    runs = []
    for learner in ("q", "pg"):
        path = tmp_path / f"{learner}.json"
        code, _, err = run_main(capsys, "learn", "prop1", "--m", "2", "--n", "3", "--learner", learner,
                                *_LEARN, "-o", str(path))
        assert code == 0, err
        runs.append(str(path))
    _twice(capsys, tmp_path, "curves.svg", "plot", *runs)
