"""Parallel stage solves of the decentralized solver: the same result as the serial run, refused bad input.

The fact asserted is an invariance: the certified stage solves of a sweep are functions of their
inputs (their random starts seeded by the solve's seed, the sweep and the state; BLAS on one
thread) and the store is read and written by the parent in state order, so where the stages are
solved cannot change any field of the result.  Each test also checks that work was really sent to
the workers (else the comparison would be of the serial run with itself) and that the certificate
holds against an independent fact (the chain's closed form, ``E_dec <= E_cor``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from cli_run import assert_refused
from test_decentralized import chain_dec_value

import teamgames as tg
from teamgames.correlated import solve_correlated
from teamgames.decentralized import Workers, solve_decentralized
from teamgames.decentralized.parallel import StageJob, solve_stage_job, solve_stage_jobs
from teamgames.errors import FormatError, ParameterError
from teamgames.results import SolveResult

_TIMINGS = ("seconds",)


def _signature(res: SolveResult) -> dict[str, object]:
    """Every field of a result except the clock's (``seconds``, the trace's timings, the backend)."""
    info = {k: v for k, v in res.info.items() if k not in ("trace", "workers")}
    trace = [{k: v for k, v in row.items() if k not in _TIMINGS} for row in res.info["trace"]]
    return {
        "value": res.value, "lower": res.lower, "upper": res.upper, "status": str(res.status),
        "values_lower": res.values_lower.tolist(), "values_upper": res.values_upper.tolist(),
        "iterations": res.iterations, "lower_exact": res.lower_exact, "exact": res.exact,
        "lower_exact_values": res.lower_exact_values,
        "policy": [np.asarray(m, dtype=object).tolist() for m in res.team_policy.marginals],
        "info": info, "trace": trace,
    }


def _assert_same(serial: SolveResult, other: SolveResult) -> None:
    a, b = _signature(serial), _signature(other)
    assert a.keys() == b.keys()
    for key in a:
        assert a[key] == b[key], key


@pytest.mark.slow  # starts worker processes (several seconds)
def test_two_processes_give_the_serial_result_on_a_random_sparse_game():
    game = tg.random_game(20, [2, 3], 3, gamma=0.9, successors=3, rng=1)
    serial = solve_decentralized(game)
    par = solve_decentralized(game, workers=Workers(n_jobs=2, min_batch=2, min_improve=2))
    assert serial.info["workers"] == {"backend": "serial", "dispatched": 0}
    assert par.info["workers"]["backend"] == "processes" and par.info["workers"]["dispatched"] > 0
    _assert_same(serial, par)
    assert serial.status == "optimal" and serial.gap <= 1e-7
    # an independent bound: product policies cannot beat the correlated team
    cor = solve_correlated(game)
    assert serial.lower <= cor.upper + 1e-9
    assert np.all(serial.values_lower <= cor.values_upper + 1e-9)


@pytest.mark.slow  # starts worker processes (several seconds)
def test_two_processes_give_the_serial_result_on_the_chain():
    g = Fraction(9, 10)
    game = tg.chain(3, 4, 5, g)
    serial = solve_decentralized(game)
    par = solve_decentralized(game, workers=Workers(n_jobs=2, min_batch=1, min_improve=1))
    assert par.info["workers"]["dispatched"] > 0
    _assert_same(serial, par)
    assert serial.lower <= float(chain_dec_value(3, 4, 5, g)) <= serial.upper


@pytest.mark.slow  # starts worker processes (several seconds)
def test_two_processes_give_the_serial_result_on_a_lumped_pursuit():
    # 3 x 3 pursuit lumps 576 states into 50 classes: the workers start during the lumping
    # search and solve the quotient's stages and improvement blocks; the lifted result is the same
    game = tg.pursuit_game(3, 3, pursuers=2, gamma=Fraction(9, 10))
    serial = solve_decentralized(game)
    par = solve_decentralized(game, workers=Workers(n_jobs=2, min_batch=1, min_improve=1))
    assert serial.info["lumping"]["classes"] < game.n_states
    assert par.info["workers"]["backend"] == "processes" and par.info["workers"]["dispatched"] > 0
    info = {k: v for k, v in par.info["lumping"].items() if k != "seconds"}
    assert info == {k: v for k, v in serial.info["lumping"].items() if k != "seconds"}
    for res in (serial, par):
        res.info["lumping"].pop("seconds")
    _assert_same(serial, par)
    # an independent bound: product policies cannot beat the correlated team
    assert serial.status == "optimal" and serial.lower <= solve_correlated(game).upper + 1e-9


def test_the_certified_jobs_go_in_small_chunks_and_come_back_in_order():
    from teamgames.decentralized.parallel import _chunks

    jobs = list(range(37))
    chunks = _chunks(jobs, 32)
    assert len(chunks) == 32 and sorted(j for c in chunks for j in c) == jobs
    assert all(c == jobs[i::32] for i, c in enumerate(chunks))
    assert _chunks(jobs[:3], 32) == [[0], [1], [2]]


@pytest.mark.slow  # starts worker processes (several seconds)
def test_improvements_of_a_small_game_stay_in_this_process():
    # 20 states < min_improve = 21: only the certified stages go out; with min_improve = 1 the
    # improvement sweeps' blocks (two for 20 states) go out as well, and the result is the same
    game = tg.random_game(20, [2, 3], 3, gamma=0.9, successors=3, rng=1)
    here = solve_decentralized(game, max_iter=3, workers=Workers(n_jobs=2, min_batch=1, min_improve=21))
    out = solve_decentralized(game, max_iter=3, workers=Workers(n_jobs=2, min_batch=1, min_improve=1))
    improve_sweeps = out.info["sweeps"]["improve"]
    assert improve_sweeps > 0
    assert out.info["workers"]["dispatched"] - here.info["workers"]["dispatched"] == 2 * improve_sweeps
    _assert_same(here, out)


def test_min_improve_is_checked():
    with pytest.raises(ParameterError, match="min_improve"):
        Workers(n_jobs=2, min_improve=0)


def test_a_small_game_stays_in_this_process():
    # five states, one distinct stage per sweep: not worth starting workers
    res = solve_decentralized(tg.chain(2, 3, 5, Fraction(1, 2)), n_jobs=2)
    assert res.info["workers"] == {"backend": "processes", "dispatched": 0}
    assert res.lower <= float(chain_dec_value(2, 3, 5, Fraction(1, 2))) <= res.upper


def test_a_stage_job_does_not_depend_on_what_ran_before_it():
    rng = np.random.default_rng(3)
    jobs = []
    for k in range(4):
        Q = rng.uniform(size=(6, 3))
        Q = (Q - Q.min()) / (Q.max() - Q.min())
        jobs.append(StageJob(Q, (2, 3), 1e-9, (np.full(2, 0.5), np.full(3, 1 / 3)), 10_000, None, (0, 1, k)))
    forward = solve_stage_jobs(jobs)
    backward = solve_stage_jobs(jobs[::-1])[::-1]
    alone = [solve_stage_job(j) for j in jobs]
    for f, b, a in zip(forward, backward, alone, strict=True):
        assert (f.upper, f.strategies, f.nodes, f.status) == (b.upper, b.strategies, b.nodes, b.status)
        assert (f.upper, f.strategies, f.nodes) == (a.upper, a.strategies, a.nodes)


@pytest.mark.slow
def test_two_processes_give_the_serial_result_on_a_60_state_game():
    game = tg.random_game(60, [2, 3], 3, gamma=0.9, successors=3, rng=1)
    serial = solve_decentralized(game)
    # its certified sweeps have fewer than min_batch stages to solve: the improvement sweeps go out
    par = solve_decentralized(game, workers=Workers(n_jobs=2, min_improve=16))
    assert par.info["workers"]["dispatched"] > 0
    _assert_same(serial, par)


@pytest.mark.slow
def test_a_dask_cluster_gives_the_serial_result():
    distributed = pytest.importorskip("dask.distributed")
    game = tg.random_game(20, [2, 3], 3, gamma=0.9, successors=3, rng=1)
    serial = solve_decentralized(game, workers=Workers(min_batch=2))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        par = solve_decentralized(game, workers=Workers(scheduler=cluster.scheduler_address, min_batch=2,
                                                               min_improve=2))
    assert par.info["workers"]["backend"] == "dask" and par.info["workers"]["dispatched"] > 0
    _assert_same(serial, par)


@pytest.mark.parametrize("kwargs, field, error", [
    ({"n_jobs": 0}, "n_jobs", ParameterError), ({"n_jobs": -2}, "n_jobs", ParameterError),
    ({"n_jobs": 10**6}, "n_jobs", ParameterError), ({"n_jobs": 1.5}, "n_jobs", ParameterError),
    ({"scheduler": "localhost:8786"}, "scheduler", FormatError),
    ({"scheduler": "http://host:8786"}, "scheduler", FormatError), ({"scheduler": "tcp://host"}, "scheduler", FormatError),
])
def test_bad_workers_are_refused_before_any_work(kwargs, field, error):
    with pytest.raises(error, match=f"^{field}: "):
        solve_decentralized(tg.prop1(2, 3, "1/2"), **kwargs)


def test_workers_and_n_jobs_together_are_refused():
    with pytest.raises(ParameterError, match="^workers: "):
        solve_decentralized(tg.prop1(2, 3, "1/2"), n_jobs=2, workers=Workers())
    with pytest.raises(ParameterError, match="^connect_timeout: "):
        Workers(connect_timeout=0)
    with pytest.raises(ParameterError, match="^connect_timeout: does not apply"):
        solve_decentralized(tg.prop1(2, 3, "1/2"), connect_timeout=5.0)


def _cli(*args: str) -> tuple[int, str]:
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, "-m", "teamgames.cli", "solve", "--family", "prop1", "--m", "2",
                           "--n", "3", "--gamma", "1/2", "--equilibrium", "decentralized", *args],
                          capture_output=True, text=True, timeout=120, cwd=root,
                          env=dict(os.environ, PYTHONPATH=str(root)))
    return proc.returncode, proc.stdout + proc.stderr


@pytest.mark.parametrize("args, word", [
    (("-j", "0"), "--jobs"), (("--jobs", "-5"), "--jobs"), (("--jobs", "100000"), "--jobs"),
    (("--jobs", "two"), "--jobs"), (("--scheduler", "tcp:/x:1"), "--scheduler"),
    (("--scheduler", "ftp://host:1"), "--scheduler"),
])
def test_the_cli_refuses_bad_jobs_and_schedulers_with_one_line(capsys, args, word):
    # in this process (the refusal contract of tests/cli_run.py); test_the_cli_solves_with_two_jobs
    # runs the entry point in a new interpreter
    assert_refused(capsys, "solve", "--family", "prop1", "--m", "2", "--n", "3", "--gamma", "1/2",
                   "--equilibrium", "decentralized", *args, fragment=word)


def test_the_cli_solves_with_two_jobs():
    code, out = _cli("-j", "2", "--format", "json")
    assert code == 0, out
    data = json.loads(out)
    # Proposition 1, uniform play: gamma q^2 / (1 - (1 - q) gamma)^2 with q = 1/4, gamma = 1/2
    assert data["lower_exact"] == "2/25" and data["status"] == "optimal"
    assert data["lower"] <= 2 / 25 <= data["upper"]
