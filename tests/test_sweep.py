"""Sweeps: configuration expansion, resumable CSV output (with a real kill), local and Dask backends."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from teamgames.errors import FormatError
from teamgames.sweep import (
    SWEEP_COLUMNS,
    SweepTask,
    load_sweep_config,
    parse_sweep_config,
    read_sweep,
    run_sweep,
    summarize_sweep,
)

REPO = Path(__file__).resolve().parents[1]


def placeholder_task(task: SweepTask) -> dict:
    """A stand-in for the solvers: a value computable by hand from the task's parameters."""
    p = task.params
    if p.get("fail"):
        raise ValueError("boom\nsecond line")
    v = float(p.get("seed", 0)) + 1.0
    return {"cor_value": 2 * v, "dec_value": v, "ratio": 2.0, "cor_status": "optimal",
            "dec_status": "optimal"}


def _tasks(n: int) -> list[SweepTask]:
    return [SweepTask(f"t{i}", "random", {"states": 1, "team_actions": [2], "adversary_actions": 2,
                                          "gamma": 0.5, "seed": i}) for i in range(n)]


def _csv_ids(path: Path) -> list[str]:
    with open(path, newline="", encoding="utf-8") as f:
        identity = f.readline()
        recs = list(csv.reader(f))
    assert identity.startswith("# teamgames.sweep/4 sweep=")
    assert tuple(recs[0]) == SWEEP_COLUMNS
    return [r[0] for r in recs[1:]]


def _keep_rows(path: Path, n: int) -> None:
    """Cut the file after its header and ``n`` rows, as a kill after ``n`` rows would."""
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    path.write_text("".join(lines[: 2 + n]), encoding="utf-8")


# ---------------------------------------------------------------------------------- configuration


def test_config_expands_the_product_of_its_lists():
    cfg = parse_sweep_config({
        "solvers": ["correlated"],
        "family": [{"family": "chain", "m": [2, 3], "n": [3, 4], "k": [2, 3], "gamma": ["1/2", 0.9]}],
        "random": [{"states": [2, 3], "members": [2, 3], "actions": [2], "adversary_actions": 2,
                    "seeds": 4}],
    })
    kinds = [t.kind for t in cfg.tasks]
    assert kinds.count("family") == 2 * 2 * 2 * 2
    assert kinds.count("random") == 2 * 2 * 1 * 4
    assert len({t.task_id for t in cfg.tasks}) == len(cfg.tasks)
    r = [t for t in cfg.tasks if t.kind == "random"]
    assert {tuple(t.params["team_actions"]) for t in r} == {(2, 2), (2, 2, 2)}
    assert sorted({t.params["seed"] for t in r}) == [0, 1, 2, 3]
    assert all(t.params["solvers"] == ["correlated"] for t in cfg.tasks)


def test_toml_and_json_configs_agree(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text(textwrap.dedent("""
        name = "demo"
        tol = 1e-7
        [[random]]
        states = 3
        team_actions = [[2, 2], [3, 2]]
        adversary_actions = [2, 3]
        seeds = [5, 9]
        successors = 2
    """))
    js = tmp_path / "s.json"
    js.write_text(json.dumps({"name": "demo", "tol": 1e-7, "random": [{
        "states": 3, "team_actions": [[2, 2], [3, 2]], "adversary_actions": [2, 3], "seeds": [5, 9],
        "successors": 2}]}))
    a, b = load_sweep_config(toml), load_sweep_config(js)
    assert [t.task_id for t in a.tasks] == [t.task_id for t in b.tasks]
    assert len(a.tasks) == 8 and a.tol == 1e-7 and a.name == "demo"


@pytest.mark.parametrize("bad, where", [
    ({"family": [{"m": 2, "n": 3, "k": 2, "colour": 1}]}, "colour"),
    ({"family": [{"m": 2, "n": 1, "k": 2}]}, "family[0].n[0]"),
    ({"family": [{"m": 2, "n": 3, "k": 2, "gamma": 1}]}, "family[0].gamma[0]"),
    ({"family": [{"m": 2, "n": 3}]}, "'k'"),
    ({"random": [{"states": 2, "team_actions": [2], "adversary_actions": 2}]}, "'seeds'"),
    ({"random": [{"states": 2, "team_actions": [2], "adversary_actions": 2, "seeds": 1,
                  "successors": 3}]}, "successors"),
    ({"solvers": ["nash"], "family": [{"m": 2, "n": 3, "k": 2}]}, "solvers[0]"),
    ({"family": [{"m": 2, "n": 3, "k": 2}, {"m": 2, "n": 3, "k": 2}]}, "twice"),
    ({}, "no tasks"),
    ({"format": "other/1", "family": [{"m": 2, "n": 3, "k": 2}]}, "format"),
])
def test_bad_configs_are_refused_naming_the_key(bad, where):
    with pytest.raises(FormatError, match=None) as info:
        parse_sweep_config(bad)
    assert where in str(info.value) and "\n" not in str(info.value)


def test_unreadable_config_is_a_format_error(tmp_path):
    p = tmp_path / "x.toml"
    p.write_text("[[random]\n")
    with pytest.raises(FormatError, match="x.toml"):
        load_sweep_config(p)


# ------------------------------------------------------------------------------- output & resume


def test_serial_run_writes_one_row_per_task_and_resumes(tmp_path):
    out = tmp_path / "s.csv"
    tasks = _tasks(5)
    rep = run_sweep(tasks, out, n_jobs=1, task_function=placeholder_task)
    assert (rep.completed, rep.skipped, rep.backend) == (5, 0, "serial")
    _keep_rows(out, 3)
    rep = run_sweep(tasks, out, n_jobs=1, task_function=placeholder_task)
    assert (rep.completed, rep.skipped) == (2, 3)
    assert _csv_ids(out) == [t.task_id for t in tasks]
    rows = read_sweep(out)
    assert {r["task_id"]: r["dec_value"] for r in rows} == {f"t{i}": i + 1.0 for i in range(5)}
    assert all(r["gamma"] == 0.5 and r["team_actions"] == "2" for r in rows)


def test_partial_last_line_is_repaired_before_appending(tmp_path):
    out = tmp_path / "s.csv"
    tasks = _tasks(4)
    run_sweep(tasks, out, n_jobs=1, task_function=placeholder_task)
    _keep_rows(out, 2)
    with open(out, "a", encoding="utf-8") as f:
        f.write("t2,random,,,,0.5,1,2")  # a row cut by a kill, no newline
    assert [r["task_id"] for r in read_sweep(out)] == ["t0", "t1"]  # readers ignore it
    rep = run_sweep(tasks, out, n_jobs=1, task_function=placeholder_task)
    assert rep.completed == 2
    assert sorted(_csv_ids(out)) == ["t0", "t1", "t2", "t3"]


def test_a_failing_task_is_recorded_on_one_line_and_not_rerun(tmp_path):
    out = tmp_path / "s.csv"
    tasks = _tasks(2) + [SweepTask("bad", "random", {"fail": True})]
    rep = run_sweep(tasks, out, n_jobs=1, task_function=placeholder_task)
    assert rep.errors == 1
    rows = {r["task_id"]: r for r in read_sweep(out)}
    assert rows["bad"]["error"] == "ValueError: boom second line"
    assert run_sweep(tasks, out, n_jobs=1, task_function=placeholder_task).completed == 0


def test_foreign_csv_is_refused(tmp_path):
    out = tmp_path / "s.csv"
    out.write_text("a,b\n1,2\n")
    with pytest.raises(FormatError, match="header"):
        run_sweep(_tasks(1), out, n_jobs=1, task_function=placeholder_task)


def test_summary_groups_rows():
    rows = [{"kind": "random", "states": 1, "team_actions": "2", "adversary_actions": 2, "successors": None,
             "ratio": r, "seconds": 1.0, "error": "", "cor_status": "optimal", "dec_status": "optimal"}
            for r in (1.0, 3.0, 2.0)]
    (s,) = summarize_sweep(rows)
    assert (s["tasks"], s["ratio_min"], s["ratio_median"], s["ratio_max"], s["certified"]) == (3, 1.0, 2.0, 3.0, 3)


@pytest.mark.slow
def test_process_backend_matches_serial(tmp_path):
    tasks = _tasks(6)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    run_sweep(tasks, a, n_jobs=1, task_function=placeholder_task)
    rep = run_sweep(tasks, b, n_jobs=2, task_function=placeholder_task)
    assert rep.backend == "processes"
    key = ("task_id", "cor_value", "dec_value", "ratio")

    def vals(p):
        return sorted(tuple(r[k] for k in key) for r in read_sweep(p))
    assert vals(a) == vals(b)
    assert a.read_bytes() == b.read_bytes()  # no worker, no time, rows in task order
    # the workers are still known, from the timings files
    assert len({r["worker"] for r in read_sweep(b)} - {r["worker"] for r in read_sweep(a)}) >= 1


_KILL_SCRIPT = """
import sys, time
sys.path.insert(0, {repo!r})
from teamgames.sweep import SweepTask, run_sweep

def slow(task):
    time.sleep(0.05)
    return {{"cor_value": float(task.params["seed"]), "cor_status": "optimal"}}

tasks = [SweepTask(f"t{{i}}", "random", {{"seed": i}}) for i in range({n})]
run_sweep(tasks, sys.argv[1], n_jobs=2, task_function=slow)
"""


@pytest.mark.slow
def test_killed_sweep_resumes_without_loss_or_duplicates(tmp_path):
    n = 60
    script = tmp_path / "run.py"
    script.write_text(_KILL_SCRIPT.format(repo=str(REPO), n=n))
    out = tmp_path / "s.csv"
    proc = subprocess.Popen([sys.executable, str(script), str(out)], start_new_session=True)
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            if out.exists() and out.read_text().count("\n") >= 12:  # the two header lines and ten rows
                break
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker processes
    finally:
        proc.wait(timeout=30)
    first = _csv_ids(out)
    assert 10 <= len(first) < n, "the kill must land mid-sweep"
    with open(out, "a", encoding="utf-8") as f:  # and as if it had cut a row in half
        f.write("t59,random,,,")
    subprocess.run([sys.executable, str(script), str(out)], check=True, timeout=120)
    assert _csv_ids(out) == [f"t{i}" for i in range(n)]  # each task once, in task order at the end
    assert {r["task_id"]: r["cor_value"] for r in read_sweep(out)} == {f"t{i}": float(i) for i in range(n)}


@pytest.mark.slow
def test_dask_local_cluster_backend(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    out = tmp_path / "s.csv"
    tasks = _tasks(8)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        rep = run_sweep(tasks, out, scheduler=cluster.scheduler_address, task_function=placeholder_task)
        assert (rep.backend, rep.completed) == ("dask", 8)
        _keep_rows(out, 5)
        with distributed.Client(cluster) as client:  # a Client object works too, and resumes
            rep = run_sweep(tasks, out, scheduler=client, task_function=placeholder_task)
        assert (rep.completed, rep.skipped) == (3, 5)
    assert sorted(_csv_ids(out)) == sorted(t.task_id for t in tasks)


def test_retry_errors_reruns_only_the_failed_tasks(tmp_path):
    out = tmp_path / "s.csv"
    calls = []

    def flaky(task):
        calls.append(task.task_id)
        if task.task_id == "t1" and calls.count("t1") == 1:
            raise RuntimeError("transient")
        return placeholder_task(task)

    tasks = _tasks(3)
    assert run_sweep(tasks, out, n_jobs=1, task_function=flaky).errors == 1
    assert run_sweep(tasks, out, n_jobs=1, task_function=flaky).completed == 0
    rep = run_sweep(tasks, out, n_jobs=1, task_function=flaky, retry_errors=True)
    assert (rep.completed, rep.errors) == (1, 0)
    assert sorted(_csv_ids(out)) == ["t0", "t1", "t2"] and calls.count("t1") == 2
    assert all(not r["error"] for r in read_sweep(out))


def test_sweep_command_runs_a_config_and_resumes(tmp_path, capsys, monkeypatch):
    import teamgames.sweep as sweep_module
    from teamgames.cli import main

    monkeypatch.setattr(sweep_module, "run_task", placeholder_task)
    monkeypatch.setattr(sweep_module.run_sweep, "__kwdefaults__",
                        {**sweep_module.run_sweep.__kwdefaults__, "task_function": placeholder_task})
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps({"random": [{"states": 2, "team_actions": [2, 2], "adversary_actions": 2,
                                           "seeds": 3}]}))
    assert main(["sweep", str(cfg), "-j", "1", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["completed"], data["skipped"], data["output"]) == (3, 0, str(cfg.with_suffix(".csv")))
    assert data["summary"][0]["tasks"] == 3 and data["summary"][0]["ratio_median"] == 2.0
    assert main(["sweep", str(cfg), "-j", "1", "--dry-run"]) == 0
    assert "0 of 3 tasks to run" in capsys.readouterr().out
    assert main(["sweep", str(cfg), "-j", "1"]) == 0
    assert "0 tasks run (none), 3 already done" in capsys.readouterr().out
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"random": [{"states": 0}]}))
    assert main(["sweep", str(bad)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_verify_blocks_expand_without_duplicates():
    cfg = parse_sweep_config({"verify": [{"propositions": ["prop1", "prop2"], "m": 2, "n": [3, 4],
                                          "k": [2, 3], "gamma": "9/10"}]})
    ids = [t.task_id for t in cfg.tasks]
    # prop1 does not depend on k: one task per (m, n); prop2 one per (m, n, k)
    assert sorted(ids) == sorted(["verify:prop1:m=2:n=3:gamma=9/10", "verify:prop1:m=2:n=4:gamma=9/10"]
                                 + [f"verify:prop2:m=2:n={n}:k={k}:gamma=9/10" for n in (3, 4) for k in (2, 3)])
    with pytest.raises(FormatError, match=r"propositions\[0\]"):
        parse_sweep_config({"verify": [{"propositions": ["prop9"]}]})


def test_verify_task_records_the_values_and_every_claim():
    from teamgames.sweep import run_task

    (task,) = parse_sweep_config({"verify": [{"propositions": "prop1", "m": 2, "n": 3,
                                              "gamma": "9/10"}]}).tasks
    out = run_task(task)
    # Proposition 1's game, m = 2, gamma = 9/10: E_cor = gamma (1/m)^2 / (1 - (1 - 1/m) gamma)^2 = 90/121
    assert out["cor_value"] == pytest.approx(90 / 121, abs=1e-9)
    assert out["verify_status"] in ("consistent", "inconsistent")
    assert "prop1." in out["detail"]


def test_a_second_sweep_on_the_same_file_is_refused(tmp_path):
    from teamgames.sweep.csvfile import exclusive

    out = tmp_path / "s.csv"
    with exclusive(out):  # as if another sweep were running
        with pytest.raises(FormatError, match="another sweep"):
            run_sweep(_tasks(2), out, n_jobs=1, task_function=placeholder_task)
    assert run_sweep(_tasks(2), out, n_jobs=1, task_function=placeholder_task).completed == 2


@pytest.mark.slow
def test_sweep_command_on_a_dask_scheduler_solves_real_games(tmp_path, capsys):
    distributed = pytest.importorskip("dask.distributed")
    from teamgames.cli import main

    cfg = tmp_path / "c.toml"
    cfg.write_text('solvers = ["correlated"]\n[[family]]\nfamily = "prop1"\nm = 2\nn = 3\n'
                   'gamma = ["1/2", "9/10"]\n')
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        assert main(["sweep", str(cfg), "--scheduler", cluster.scheduler_address, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["backend"], data["completed"]) == ("dask", 2)
    # Proposition 1's game: E_cor = gamma (1/m)^2 / (1 - (1 - 1/m) gamma)^2, by hand
    got = {r["gamma_text"]: r["cor_value"] for r in read_sweep(cfg.with_suffix(".csv"))}
    assert got == pytest.approx({"1/2": 2 / 9, "9/10": 90 / 121}, abs=1e-7)


@pytest.mark.slow
def test_killed_cli_sweep_of_real_solves_resumes(tmp_path):
    cfg = tmp_path / "real.toml"
    cfg.write_text('solvers = ["correlated", "decentralized"]\ntime_limit = 20\n[[random]]\nstates = 2\n'
                   'team_actions = [2, 2]\nadversary_actions = 2\nseeds = 12\n')
    out = tmp_path / "real.csv"
    cmd = [sys.executable, "-m", "teamgames.cli", "sweep", str(cfg), "-j", "2"]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(cmd, start_new_session=True, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if out.exists() and out.read_text().count("\n") >= 4:  # the two header lines and two rows
                break
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    first = _csv_ids(out)
    assert 2 <= len(first) < 12, "the kill must land mid-sweep"
    subprocess.run(cmd, check=True, timeout=300, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ids = _csv_ids(out)
    assert ids == [t.task_id for t in load_sweep_config(cfg).tasks]  # each once, in task order
    rows = read_sweep(out)
    assert all(not r["error"] and r["dec_upper"] <= r["cor_upper"] + 1e-6 for r in rows)  # E_dec <= E_cor
    whole = tmp_path / "whole.csv"  # uninterrupted, one worker: the same bytes
    subprocess.run(cmd[:-2] + ["-j", "1", "-o", str(whole)], check=True, timeout=300, env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert whole.read_bytes() == out.read_bytes()


# ------------------------------------------------------------------------------------ game files


def _game_dir(tmp_path: Path) -> Path:
    import teamgames as tg
    from teamgames import io as tgio

    games = tmp_path / "games"
    games.mkdir()
    tgio.save_game(tg.prop1(2, 3, "1/2"), games / "p12.json")
    tgio.save_game(tg.prop1(2, 3, "9/10"), games / "p910.json")
    return games


@pytest.mark.parametrize("kind", ["json", "toml"])
def test_a_sweep_solves_game_files_relative_to_its_config(tmp_path, capsys, monkeypatch, kind):
    from teamgames.cli import main

    _game_dir(tmp_path)
    conf_dir = tmp_path / "conf"
    conf_dir.mkdir()
    if kind == "json":
        cfg = conf_dir / "c.json"
        cfg.write_text(json.dumps({"solvers": ["correlated"],
                                   "game": [{"file": ["../games/p12.json", "../games/p910.json"]}]}))
    else:
        cfg = conf_dir / "c.toml"
        cfg.write_text('solvers = ["correlated"]\n[[game]]\nfile = "../games/p12.json"\n'
                       '[[game]]\nfile = "../games/p910.json"\n')
    monkeypatch.chdir(tmp_path)  # the files are found from the config's directory, not the cwd
    assert main(["sweep", str(cfg), "-j", "1", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["completed"] == 2
    rows = {r["game"]: r for r in read_sweep(cfg.with_suffix(".csv"))}
    # Proposition 1's game: E_cor = gamma (1/m)^2 / (1 - (1 - 1/m) gamma)^2, by hand
    assert rows["../games/p12.json"]["cor_value"] == pytest.approx(2 / 9, abs=1e-7)
    assert rows["../games/p910.json"]["cor_value"] == pytest.approx(90 / 121, abs=1e-7)
    assert all(r["kind"] == "game" and r["states"] == 2 for r in rows.values())
    assert {s["group"] for s in data["summary"]} == {"game ../games/p12.json", "game ../games/p910.json"}


def test_game_file_blocks_are_checked_when_the_config_is_read(tmp_path):
    games = _game_dir(tmp_path)
    (games / "bad.json").write_text('{"format": "teamgames.game/1"}')
    for block, fragment in [({"file": "absent.json"}, "game[0].file[0]"),
                            ({"file": "games/bad.json"}, "game[0].file[0]"),
                            ({"file": 3}, "game[0].file[0]"),
                            ({"path": "games/p12.json"}, "unknown key 'path'"),
                            ({}, "missing key 'file'")]:
        cfg = tmp_path / "c.json"
        cfg.write_text(json.dumps({"game": [block]}))
        with pytest.raises(FormatError) as info:
            load_sweep_config(cfg)
        assert fragment in str(info.value) and "\n" not in str(info.value)


def test_a_game_file_that_changes_after_configuration_is_an_error_row(tmp_path):
    import teamgames as tg
    from teamgames import io as tgio
    from teamgames.sweep import run_task

    games = _game_dir(tmp_path)
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps({"solvers": ["correlated"], "game": [{"file": "games/p12.json"}]}))
    (task,) = load_sweep_config(cfg).tasks
    tgio.save_game(tg.prop1(2, 3, "1/3"), games / "p12.json")
    with pytest.raises(FormatError, match="changed"):
        run_task(task)



def test_openspiel_blocks_import_and_solve_as_the_api_does(tmp_path):
    """An ``[[openspiel]]`` task reports the certified values of the game ``from_openspiel`` builds."""
    pytest.importorskip("pyspiel")
    import teamgames as tg
    from teamgames.sweep import run_task

    cfg = tmp_path / "s.toml"
    cfg.write_text('[[openspiel]]\nspec = "matching_pennies_3p"\nteam = [0, 1]\nadversary = 2\n')
    (task,) = load_sweep_config(cfg).tasks
    assert task.kind == "openspiel" and task.params["game"].startswith("openspiel:matching_pennies_3p")
    row = run_task(task)
    game = tg.from_openspiel("matching_pennies_3p", team=[0, 1], adversary=2)
    cor, dec = tg.solve_correlated(game), tg.solve_decentralized(game)
    assert row["cor_lower"] <= cor.upper and cor.lower <= row["cor_upper"]
    assert row["dec_lower"] <= dec.upper and dec.lower <= row["dec_upper"]
    assert dec.upper <= cor.upper + 1e-9


def test_openspiel_block_errors_name_the_key():
    from teamgames.sweep import parse_sweep_config

    with pytest.raises(FormatError, match=r"openspiel\[0\]: missing key 'adversary'"):
        parse_sweep_config({"openspiel": [{"spec": "matching_pennies_3p", "team": [0, 1]}]})
    with pytest.raises(FormatError, match=r"openspiel\[0\]\.spec\[0\]"):
        parse_sweep_config({"openspiel": [{"spec": "x\n", "team": [0, 1], "adversary": 2}]})


# ------------------------------------------------------------------- task order, timings, format


def _swap_rows(path: Path, i: int, j: int) -> None:
    """Exchange two rows, as two workers finishing in the other order would have written them."""
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    lines[2 + i], lines[2 + j] = lines[2 + j], lines[2 + i]
    path.write_text("".join(lines), encoding="utf-8")


def test_rows_end_in_task_order_and_the_rewrite_keeps_every_name_locked(tmp_path):
    """The final rewrite is a rename (a new inode); while the sweep lasts, neither the new file nor
    the old one (still reachable through a hard link) can be taken by a second sweep."""
    from teamgames.sweep import sweep_digest
    from teamgames.sweep.csvfile import SweepFile, exclusive

    out, hard, soft = tmp_path / "s.csv", tmp_path / "hard.csv", tmp_path / "soft.csv"
    tasks = _tasks(4)
    run_sweep(tasks, out, n_jobs=1, task_function=placeholder_task)
    in_order = out.read_bytes()
    _swap_rows(out, 0, 3)
    os.link(out, hard)
    soft.symlink_to(out)
    old_inode = os.stat(out).st_ino
    with SweepFile(out, sweep_digest(tasks)) as f:
        f.finish([t.task_id for t in tasks])
        assert os.stat(out).st_ino != old_inode and soft.is_symlink()
        for name in (out, hard, soft):
            with pytest.raises(FormatError, match="another sweep"):
                with exclusive(name):
                    pass
    assert out.read_bytes() == in_order and _csv_ids(out) == [t.task_id for t in tasks]
    with exclusive(out), exclusive(hard):  # released at the end
        pass


def test_the_lock_follows_a_file_replaced_between_open_and_lock(tmp_path, monkeypatch):
    """A sweep that opened the file just before another's final rename locks the new file, not the
    old inode that the other one released."""
    import fcntl

    from teamgames.sweep import _files

    out = tmp_path / "s.csv"
    out.write_bytes(b"old\n")
    real_flock = fcntl.flock
    calls = []

    def flock_after_a_rename(fd, op):
        if not calls:  # the first attempt: the file is replaced under it
            (tmp_path / "new").write_bytes(b"new\n")
            os.replace(tmp_path / "new", out)
        calls.append(fd)
        return real_flock(fd, op)

    monkeypatch.setattr(fcntl, "flock", flock_after_a_rename)
    fd = _files.lock(out)
    try:
        assert len(calls) == 2 and os.fstat(fd).st_ino == os.stat(out).st_ino
    finally:
        os.close(fd)


def test_timings_are_kept_apart_and_joined_back(tmp_path):
    from teamgames.sweep import SWEEP_COLUMNS, TIMING_COLUMNS, sweep_timings, timings_path

    assert not set(TIMING_COLUMNS) & set(SWEEP_COLUMNS)
    out = tmp_path / "s.csv"
    tasks = _tasks(3)
    run_sweep(tasks, out, n_jobs=1, task_function=placeholder_task)
    side = timings_path(out)
    assert side == tmp_path / "s.timings.csv"
    header = out.read_text().splitlines()[1].split(",")
    assert "seconds" not in header and "worker" not in header
    rows = read_sweep(out)
    assert all(r["seconds"] >= 0 and r["worker"].endswith(f":{os.getpid()}") for r in rows)
    assert [ln.split(",")[0] for ln in side.read_text().splitlines()[2:]] == [t.task_id for t in tasks]
    side.unlink()
    rows = read_sweep(out)  # the results do not depend on the timings
    assert all(r["seconds"] is None and r["worker"] is None for r in rows)
    assert "missing" in sweep_timings(out).missing


@pytest.mark.parametrize("version, header", [(2, b"task_id,kind,seconds,worker"),
                                             (3, b"task_id,kind,cor_value")])
def test_a_file_of_a_previous_format_is_refused_and_left_alone(tmp_path, version, header):
    out = tmp_path / "s.csv"
    old = (b"# teamgames.sweep/%d sweep=" % version + b"0" * 64 + b"\n" + header + b"\n"
           b"t0,random,0.5,host:1\nt1,random,0.2,ho")
    out.write_bytes(old)
    for call in (lambda: run_sweep(_tasks(2), out, n_jobs=1, task_function=placeholder_task),
                 lambda: read_sweep(out)):
        with pytest.raises(FormatError, match=f"older format.*teamgames.sweep/{version}") as info:
            call()
        assert "\n" not in str(info.value)
    assert out.read_bytes() == old and sorted(p.name for p in tmp_path.iterdir()) == ["s.csv"]


def test_a_foreign_file_where_the_timings_go_is_never_touched(tmp_path):
    out = tmp_path / "s.csv"
    notes = tmp_path / "s.timings.csv"
    notes.write_bytes(b"my notes\n")
    with pytest.raises(FormatError, match="not a sweep's timings file"):
        run_sweep(_tasks(2), out, n_jobs=1, task_function=placeholder_task)
    assert notes.read_bytes() == b"my notes\n" and not out.exists()


# ------------------------------------------------------------------------------------- tree games
def _half_street_tree():
    """Half-street poker (tests/test_tree_solvers.py): a team of one, value 1/3 on paper."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from test_tree_solvers import half_street_poker

    return half_street_poker()


def _half_street_task(tmp_path):
    from teamgames.tree.format import save_tree

    save_tree(_half_street_tree(), tmp_path / "hs.json")
    cfg = tmp_path / "s.toml"
    cfg.write_text('[[game]]\nfile = "hs.json"\nsolvers = ["correlated", "communication", "decentralized"]\n')
    (task,) = load_sweep_config(cfg).tasks
    assert task.kind == "tree" and task.task_id == "tree:hs.json"
    return task


def _check_half_street_row(row):
    # half-street poker: a team of one, so TMECor = TMECom = TME = the zero-sum value 1/3
    for pre in ("cor", "com", "dec"):
        assert row[f"{pre}_status"] == "optimal"
        assert row[f"{pre}_lower"] - 1e-9 <= 1 / 3 <= row[f"{pre}_upper"] + 1e-9
        assert row[f"{pre}_upper"] - row[f"{pre}_lower"] <= 1e-8
    assert row["ratio_lower"] <= 1.0 <= row["ratio_upper"]


def test_tree_file_block_gives_every_tree_value(tmp_path):
    from teamgames.sweep import run_task

    _check_half_street_row(run_task(_half_street_task(tmp_path)))


@pytest.mark.slow
def test_tree_file_block_values_round_trip_through_the_csv(tmp_path):
    out = tmp_path / "out.csv"
    run_sweep([_half_street_task(tmp_path)], out, n_jobs=1)
    (row,) = read_sweep(out)
    _check_half_street_row(row)
    assert not row["error"] and row["kind"] == "tree"


def test_openspiel_tree_block_reports_what_the_tree_solvers_give(tmp_path):
    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree
    from teamgames.sweep import run_task
    from teamgames.tree.communication import solve_communication

    cfg = parse_sweep_config({"tol": 1e-9, "openspiel": [
        {"spec": "kuhn_poker(players=3)", "team": [0, 1], "adversary": 2, "model": "tree",
         "solvers": ["communication"]}]})
    (task,) = cfg.tasks
    assert task.kind == "tree" and task.task_id.endswith(":model=tree")
    row = run_task(task)
    com = solve_communication(import_openspiel_tree("kuhn_poker(players=3)", team=[0, 1], adversary=2))
    assert row["com_status"] == "optimal"
    assert row["com_lower"] <= com.upper and com.lower <= row["com_upper"]
    assert row["com_upper"] - row["com_lower"] <= 1e-9


def test_tree_blocks_refuse_what_does_not_apply_by_name(tmp_path):
    from teamgames.tree.format import save_tree

    with pytest.raises(FormatError, match=r"family\[0\]\.solvers: solver 'communication'.*tree games only"):
        parse_sweep_config({"family": [{"family": "chain", "m": 2, "n": 3, "k": 2,
                                        "solvers": ["communication"]}]})
    with pytest.raises(FormatError, match=r"family\[0\] \(the top-level solvers\).*tree games only"):
        parse_sweep_config({"solvers": ["communication"], "family": [{"family": "chain", "m": 2, "n": 3,
                                                                      "k": 2}]})
    with pytest.raises(FormatError, match=r"openspiel\[0\]\.solvers: solver 'decentralized' on a tree"
                                          r".* not 3"):
        parse_sweep_config({"openspiel": [{"spec": "kuhn_poker(players=4)", "team": [0, 1, 2],
                                           "adversary": 3, "model": "tree", "solvers": ["decentralized"]}]})
    with pytest.raises(FormatError, match=r"openspiel\[0\]\.model: expected 'stochastic' or 'tree'"):
        parse_sweep_config({"openspiel": [{"spec": "kuhn_poker", "team": [0], "adversary": 1,
                                           "model": "efg"}]})
    save_tree(_half_street_tree(), tmp_path / "hs.json")
    text = (tmp_path / "hs.json").read_text()
    (tmp_path / "hs.json").write_text(text.replace('"payoff": 2', '"payoff": "2/0"', 1))
    with pytest.raises(FormatError, match=r"game\[0\]\.file\[0\]"):
        parse_sweep_config({"game": [{"file": "hs.json"}]}, base_dir=tmp_path)
