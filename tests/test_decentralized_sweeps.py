"""The uncertified sweeps of the stochastic decentralized solver and the moved stage certificates.

Facts checked: the batched improvement never scores below its incumbent and never above a
certified stage upper bound, and, for a team of two with a two-action member, it reaches the global
stage optimum certified by the branch and bound (a second algorithm); a moved certificate contains
the closed-form value of the moved stage and a fresh solve's interval, and is refused when the move
is too large; a whole solve's interval contains its policy's re-evaluated worst-case value and lies
below the correlated value.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

import teamgames as tg
import teamgames.decentralized as dec
from teamgames.correlated import solve_correlated
from teamgames.decentralized.improve import batch_improvable, improve_batch
from teamgames.decentralized.payoff import exact_value
from teamgames.decentralized.store import StageCache, StageStore
from teamgames.evaluate import worst_case_value


def _agreement(m: int, T: int) -> np.ndarray:
    """Payoff 1 iff every member plays the adversary's action: value ``m^-T`` (uniform play)."""
    Q = np.zeros([m] * T + [m])
    for b in range(m):
        Q[(b,) * (T + 1)] = 1.0
    return Q


@pytest.mark.parametrize("dims", [(2, 3), (3, 2), (2, 2)])
def test_batched_improvement_reaches_the_certified_stage_optimum(dims):
    rng = np.random.default_rng(sum(dims))
    S, B = 12, 3
    Qt = rng.uniform(0, 1, size=(S, *dims, B))
    incumbents = [np.full((S, m), 1.0 / m) for m in dims]
    assert batch_improvable(dims)
    res = improve_batch(Qt, incumbents, mixes=True)
    for s in range(S):
        sol = dec.solve_stage_decentralized(Qt[s], dims, tol=1e-9)
        xs = [res.strategies[i][s] for i in range(len(dims))]
        exact = float(exact_value(Qt[s], [[Fraction(float(p)) for p in x] for x in xs]))
        assert all(abs(x.sum() - 1) < 1e-12 and x.min() >= 0 for x in xs)
        assert abs(exact - res.values[s]) <= 1e-12            # the value reported is the strategies'
        assert exact <= sol.upper + 1e-12                      # never above a certified bound
        assert exact >= sol.lower - 1e-7                       # the global optimum, found
    assert np.allclose(res.mixes.sum(axis=1), 1.0) and res.mixes.min() >= -1e-12


def test_batched_improvement_never_scores_below_its_incumbent():
    # three members: best responses only (no global scan), from an incumbent that is already good
    rng = np.random.default_rng(3)
    S, dims = 10, (2, 2, 2)
    Qt = rng.uniform(-1, 1, size=(S, *dims, 2))
    assert not batch_improvable(dims)
    inc = [rng.dirichlet(np.ones(m), size=S) for m in dims]
    before = np.array([float(exact_value(Qt[s], [[Fraction(float(p)) for p in x[s]] for x in inc]))
                       for s in range(S)])
    res = improve_batch(Qt, inc, mixes=False)
    assert np.all(res.values >= before - 1e-12)
    # the agreement stage from uniform play: uniform play is optimal (AM-GM), value 1/8
    A = np.stack([_agreement(2, 3)] * 2)
    out = improve_batch(A, [np.full((2, 2), 0.5)] * 3, mixes=False)
    assert np.allclose(out.values, 1 / 8, atol=1e-15)


def test_moved_certificate_contains_the_moved_value_and_a_fresh_solve():
    # agreement(2, 2) has value 1/4; adding the constant c moves the value to exactly 1/4 + c
    Q = _agreement(2, 2).reshape(4, 2)
    cache = StageCache((2, 2), 0, StageStore())
    inc = [np.full(2, 0.5)] * 2
    first = cache.solve_all([Q], tol=1e-8, incumbents=[inc], deadline=float("inf"), repeat_tol=1e-8)[0]
    assert cache.solves == 1 and cache.moved == 0
    c = 3e-10
    moved_Q = Q + c
    out = cache.solve_all([moved_Q], tol=1e-8, incumbents=[inc], deadline=float("inf"), repeat_tol=1e-8,
                          current=[first.strategies])[0]
    assert cache.solves == 1 and cache.moved == 1              # answered without a solve
    v = Fraction(1, 4) + Fraction(c)                           # the moved stage's value, exactly
    assert Fraction(out.lower) <= v <= Fraction(out.upper)
    assert out.exact_lower == exact_value(moved_Q.reshape(2, 2, 2), out.strategies)
    fresh = StageCache((2, 2), 0, StageStore()).solve(moved_Q, tol=1e-8, incumbent=inc,
                                                       deadline=float("inf"), repeat_tol=1e-8)
    assert out.lower <= fresh.upper and fresh.lower <= out.upper
    # a random stage moved by a random perturbation: the moved bound stays above a fresh certificate's
    # proven lower bound (the exact value of the fresh optimum)
    rng = np.random.default_rng(5)
    R = rng.uniform(0, 1, size=(6, 3))
    cache = StageCache((2, 3), 0, StageStore())
    inc = [np.full(2, 0.5), np.full(3, 1 / 3)]
    first = cache.solve_all([R], tol=1e-9, incumbents=[inc], deadline=float("inf"), repeat_tol=1e-9)[0]
    R2 = R + rng.uniform(-1e-11, 1e-11, size=R.shape)
    out = cache.solve_all([R2], tol=1e-9, incumbents=[inc], deadline=float("inf"), repeat_tol=1e-9,
                          current=[first.strategies])[0]
    fresh = StageCache((2, 3), 1, StageStore()).solve(R2, tol=1e-12, incumbent=inc, deadline=float("inf"),
                                                      repeat_tol=1e-12)
    assert cache.moved == 1 and fresh.exact_lower <= Fraction(out.upper)
    assert out.exact_lower <= Fraction(fresh.upper)


def test_moved_certificate_is_refused_when_the_move_is_too_large():
    Q = _agreement(2, 2).reshape(4, 2)
    cache = StageCache((2, 2), 0, StageStore())
    inc = [np.full(2, 0.5)] * 2
    first = cache.solve_all([Q], tol=1e-8, incumbents=[inc], deadline=float("inf"), repeat_tol=1e-8)[0]
    # raise one payoff by 1e-3: max(Q' - Q) = 1e-3 leaves the moved interval 1e-3 wide, above tol
    bumped = Q.copy()
    bumped[0, 0] += 1e-3
    out = cache.solve_all([bumped], tol=1e-8, incumbents=[inc], deadline=float("inf"), repeat_tol=1e-8,
                          current=[first.strategies])[0]
    assert cache.moved == 0 and cache.solves == 2
    assert out.upper - out.lower <= 1e-7 and out.status == "optimal"


def test_random_game_interval_holds_its_policy_and_lies_below_the_correlated_value():
    game = tg.random_game(20, [2, 3], 3, gamma=0.9, successors=3, rng=4)
    res = dec.solve_decentralized(game, tol=1e-6)
    assert res.status == "optimal" and np.max(res.values_upper - res.values_lower) <= 1e-6
    wc = worst_case_value(game, res.team_policy)
    v = float(game.initial @ wc.values)
    assert res.lower <= v + wc.error_bound + 1e-9 and v - wc.error_bound - 1e-9 <= res.upper
    cor = solve_correlated(game)
    assert res.lower <= cor.upper + 1e-9                      # E_dec <= E_cor


@pytest.mark.slow  # starts worker processes and solves 600 states twice (about half a minute)
def test_improvement_blocks_on_two_processes_give_the_serial_result():
    # 600 states: three blocks of the batched improvement, sent to the workers in every uncertified
    # sweep; the blocks do not depend on the workers, so no field of the result may change
    from test_decentralized_parallel import _assert_same

    game = tg.random_game(600, [2, 3], 3, gamma=0.9, successors=3, rng=2)
    serial = dec.solve_decentralized(game, tol=1e-6)
    # below Workers.min_improve the improvement would stay in this process: ask for it to go out
    par = dec.solve_decentralized(game, tol=1e-6, workers=dec.Workers(n_jobs=2, min_improve=16))
    assert serial.info["sweeps"]["improve"] > 0
    assert par.info["workers"]["dispatched"] >= 3 * serial.info["sweeps"]["improve"]
    _assert_same(serial, par)
    assert serial.status == "optimal" and np.max(serial.values_upper - serial.values_lower) <= 1e-6


def test_a_stage_job_past_its_deadline_answers_with_the_sound_correlated_bound():
    import time

    from teamgames.decentralized.parallel import ImproveJob, StageJob, improve_stage_jobs, solve_stage_job

    # agreement(2, 2): decentralized value 1/4 (uniform play), correlated value 1/2 (the team agrees
    # on a fair coin), so the bound must lie in [1/4, 1/2] up to rounding
    Q = _agreement(2, 2).reshape(4, 2)
    inc = (np.full(2, 0.5), np.full(2, 0.5))
    late = StageJob(Q, (2, 2), 1e-9, inc, None, time.time() - 1.0, (0, 0, 0))
    ans = solve_stage_job(late)
    assert ans.status == "time_limit" and ans.nodes == 0
    assert 0.25 <= ans.upper <= 0.5 + 1e-12
    assert exact_value(Q.reshape(2, 2, 2), ans.strategies) == Fraction(1, 4)
    assert abs(ans.gap - (ans.upper - 0.25)) <= 1e-15
    # random stages: the late bound is above the exact value of a full solve's optimum
    rng = np.random.default_rng(8)
    for _ in range(5):
        R = rng.uniform(0, 1, size=(6, 3))
        start = (rng.dirichlet(np.ones(2)), rng.dirichlet(np.ones(3)))
        ans = solve_stage_job(StageJob(R, (2, 3), 1e-9, start, None, time.time() - 1.0, (0, 0, 0)))
        full = dec.solve_stage_decentralized(R.reshape(2, 3, 3), (2, 3), tol=1e-9)
        assert full.exact_lower <= Fraction(ans.upper)
        assert exact_value(R.reshape(2, 3, 3), ans.strategies) <= Fraction(full.upper)
    # an improvement job past its deadline keeps its incumbent
    job = ImproveJob(R.reshape(2, 3, 3), start, 1e-9, True, False, time.time() - 1.0)
    kept = improve_stage_jobs([job])[0]
    assert kept.mix is None
    assert np.allclose(np.concatenate([[float(p) for p in x] for x in kept.strategies]), np.concatenate(start),
                       atol=1e-15)


def test_interval_bisection_bounds_are_sound_and_close_at_the_optimum():
    from teamgames.decentralized.interval import interval_upper_bounds

    # agreement(2, 2): val(p) = p (1 - p), a smooth peak of 1/4 at p = 1/2; an interval's vertex
    # bound exceeds it by about a quarter of its width, so a level 1e-3 above closes
    A = _agreement(2, 2)[None]
    upper, closed = interval_upper_bounds(A, 0, np.array([0.25 + 1e-3]))
    assert closed[0] and 0.25 <= upper[0] <= 0.25 + 1e-3
    upper, closed = interval_upper_bounds(A, 0, np.array([0.25 - 1e-6]))   # below the value
    assert not closed[0] and upper[0] >= 0.25
    # random stages, the two-action member first or second: against the branch and bound
    rng = np.random.default_rng(11)
    for dims, k in (((2, 3), 0), ((3, 2), 1), ((2, 4), 0)):
        Qt = rng.uniform(0, 1, size=(6, *dims, 3))
        full = [dec.solve_stage_decentralized(Q, dims, tol=1e-10) for Q in Qt]
        lo = np.array([float(f.exact_lower) for f in full])
        upper, closed = interval_upper_bounds(Qt, k, lo + 1e-8)
        assert closed.any() and np.all(upper[closed] <= lo[closed] + 1e-8)
        assert all(Fraction(u) >= f.exact_lower for u, f in zip(upper, full, strict=True))
        upper, closed = interval_upper_bounds(Qt, k, lo - 1e-4)            # no interval can close there
        assert not closed.any() and np.all(upper >= lo)
