"""The stage tolerance against the rounding of large payoffs (issue 22): a backward pass asks no
stage for a gap below the rounding margin of its bounds (``rounding_floor``), and says so."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from local_press import maximize_on_box

import teamgames as tg
from teamgames.decentralized import solve_stage_decentralized
from teamgames.decentralized.payoff import payoff_vector
from teamgames.decentralized.stage_tolerance import ToleranceSplit, rounding_floor
from teamgames.io import load_game

DATA = Path(__file__).parent / "data"


def _stage() -> np.ndarray:
    raw = json.loads((DATA / "slow_stage_2x2x4.json").read_text())
    return np.array([float.fromhex(v) for v in raw["Q"]]).reshape(raw["shape"])


def test_floor_scales_with_the_payoffs_and_is_invariant_under_shifts() -> None:
    Q = np.random.default_rng(0).uniform(0, 1, (2, 2, 4))
    f = rounding_floor(Q)
    assert rounding_floor(1024.0 * Q) == pytest.approx(1024.0 * f, rel=1e-12)
    assert f < 1e-11                                   # payoffs in [0, 1]: far below any tol used
    assert rounding_floor(np.full((2, 2, 3), 7.0)) == 0.0


def test_split_spends_the_budget_evenly_unless_a_floor_is_larger() -> None:
    even = ToleranceSplit(1e-8, 4)
    assert [even.level([1e-12, 1e-13]) for _ in range(4)] == pytest.approx([2.5e-9] * 4, rel=1e-12)
    assert even.raised == 0
    split = ToleranceSplit(1e-8, 4)
    assert split.level([5e-9]) == 5e-9 and split.raised == 1
    assert split.level([0.0]) == pytest.approx(5e-9 / 3)
    assert split.summary()["raised_to_floor"] == 1


@pytest.mark.slow
def test_a_large_payoff_stage_closes_at_its_floor() -> None:
    # |Q| about 1e3: asked for 8.3e-10 the search ran to its node limit; at its floor it closes
    Q = _stage()
    floor = rounding_floor(Q)
    assert 8.3e-10 < floor < 1e-8
    sol = solve_stage_decentralized(Q, tol=floor, max_nodes=2000)
    assert sol.status == "optimal" and sol.nodes < 200
    assert sol.upper - sol.lower <= floor
    best = maximize_on_box(Q, [np.zeros(2)] * 2, [np.ones(2)] * 2, np.random.default_rng(0), starts=12)
    assert best <= sol.upper                               # a local maximum, found independently
    assert float(payoff_vector(Q, list(sol.strategies)).min()) >= sol.lower - 1e-9


@pytest.mark.slow
def test_the_sixty_state_game_is_certified_without_node_limits() -> None:
    game = load_game(DATA / "slow-stage-60-states.json")
    res = tg.solve_decentralized(game, tol=1e-8)
    assert res.status == "optimal" and res.upper - res.lower <= 1e-8
    assert res.info["node_limited"] == 0
    assert res.info["stage_tol_split"]["raised_to_floor"] > 0
    cor = tg.solve_correlated(game)
    assert res.lower <= cor.upper + 1e-9                  # E_dec <= E_cor


def _offset_agreement(offset: float, gamma: float) -> tg.TeamGame:
    """One state that repeats: agreement of two members with two actions (1 when both play the
    adversary's action) on top of ``offset``.  Its value per step is ``offset + 1/4`` (uniform play
    against uniform play), so the game's is ``(offset + 1/4) / (1 - gamma)``."""
    r = np.full((1, 2, 2, 2), offset)
    for a in range(2):
        r[0, a, a, a] += 1.0
    return tg.TeamGame.from_arrays(reward=r, transition=np.ones((1, 2, 2, 2, 1)), discount=gamma)


def test_discounted_stages_are_not_asked_below_their_floor() -> None:
    # Q_V is about 2e6 with a range of 1: its floor (about 1.4e-8) is above the stage target
    # 0.5 * 1e-8 * (1 - gamma) = 2.5e-9, so the certified sweeps ask each stage for its floor
    from fractions import Fraction

    gamma = 0.5
    res = tg.solve_decentralized(_offset_agreement(1e6, gamma), tol=1e-8, max_iter=3)
    split = res.info["stage_tol_split"]
    floor = rounding_floor(np.full((2, 2, 2), 2e6) + np.eye(2)[:, :, None] * np.eye(2)[None])
    assert split["even"] == pytest.approx(2.5e-9)
    assert split["raised_to_floor"] >= 1 and split["smallest"] >= 0.99 * floor > split["even"]
    value = (Fraction(1e6) + Fraction(1, 4)) / (1 - Fraction(gamma))
    assert Fraction(res.lower) <= value <= Fraction(res.upper)
    assert res.info["node_limited"] == 0


def _three_members() -> tg.TeamGame:
    return tg.random_game(2, [2, 2, 2], 2, rng=1, gamma=0.5)


def test_a_discounted_solve_says_when_its_stages_reached_the_node_limit() -> None:
    res = tg.solve_decentralized(_three_members(), tol=1e-9, max_nodes=1, max_iter=2)
    assert res.status == "node_limit"
    assert res.info["node_limited"] >= 1 and res.info["stage_status"]["node_limit"] >= 1
    cor = tg.solve_correlated(_three_members())
    assert res.lower <= cor.upper + 1e-12                 # E_dec <= E_cor


@pytest.mark.slow
def test_a_node_limited_discounted_interval_meets_the_fully_solved_one() -> None:
    game = _three_members()
    res = tg.solve_decentralized(game, tol=1e-9, max_nodes=1, max_iter=2)
    full = tg.solve_decentralized(game, tol=1e-9)
    assert full.status == "optimal" and full.info["node_limited"] == 0
    # two certified intervals of the same value, one far wider: they must intersect
    assert res.lower <= full.upper and full.lower <= res.upper
