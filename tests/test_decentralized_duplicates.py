"""Duplicate stage actions merged before the search (teamgames.decentralized.duplicates).

Facts checked: a random stage with copied member actions and adversary columns has the value of the
stage without the copies (two certified solves, one of each); the merged stage's strategies, put
back on the original actions, have exactly the merged stage's payoffs (without the dropped column,
which repeats another); a stage job on a stage with copies returns strategies on the original
actions whose exact value lies in its certified interval; a stage without copies is left alone.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

import teamgames.decentralized as dec
from teamgames.decentralized.duplicates import merge_duplicates
from teamgames.decentralized.parallel import StageJob, solve_stage_job
from teamgames.decentralized.payoff import exact_value


def _with_copies(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A random (3, 2, 3) stage and the same stage with member 0's action 1 copied, member 1's action 0
    copied and the adversary's column 2 copied: shape (4, 3, 4)."""
    rng = np.random.default_rng(seed)
    Q = rng.uniform(0, 1, size=(3, 2, 3))
    C = Q[[0, 1, 2, 1]][:, [0, 1, 0]][:, :, [0, 1, 2, 2]]
    return Q, C


def test_copies_do_not_change_the_value_and_are_merged_back():
    for seed in range(2):
        Q, C = _with_copies(seed)
        merged = merge_duplicates(C.reshape(12, 4), (4, 3))
        assert merged is not None and merged.dims == (3, 2) and merged.stage.shape == (6, 3)
        a = dec.solve_stage_decentralized(Q.reshape(6, 3), (3, 2), tol=1e-10)
        b = dec.solve_stage_decentralized(C.reshape(12, 4), (4, 3), tol=1e-10, rng=1)
        assert a.lower <= b.upper + 1e-12 and b.lower <= a.upper + 1e-12
        x = merged.expand(a.exact_strategies, (4, 3))
        assert [len(v) for v in x] == [4, 3] and all(sum(v) == 1 for v in x)
        assert exact_value(C, x) == exact_value(Q, a.exact_strategies)


def test_stage_job_with_copies_returns_strategies_on_the_original_actions():
    _, C = _with_copies(5)
    job = StageJob(C.reshape(12, 4), (4, 3), 1e-9, (np.full(4, 0.25), np.full(3, 1 / 3)), None, None, (0, 0, 0))
    ans = solve_stage_job(job)
    assert [len(x) for x in ans.strategies] == [4, 3]
    v = exact_value(C, ans.strategies)
    assert Fraction(ans.upper) - v <= Fraction(2e-9) and v <= Fraction(ans.upper)


def test_a_stage_without_copies_is_left_alone():
    Q = np.random.default_rng(9).uniform(0, 1, size=(6, 3))
    assert merge_duplicates(Q, (3, 2)) is None
