"""The moving-mix bound of the interval bisection (:mod:`teamgames.decentralized.interval`).

Facts checked: the bound of an interval is at least the stage value at every sampled point of the
interval (the value's certified lower end from the batched simplex, a second algorithm), for random stages and random
intervals; on the agreement stage of two members with two actions, whose value ``p (1 - p)`` and
optimal adversary mix ``(1 - p, p)`` are derived on paper, the bound equals the interval's maximum
(the mix is linear in ``p``, so the bound is exact), while the fixed-mix vertex bound exceeds it by
a quarter of the width; the bisection then closes that smooth peak at a level ``1e-9`` above the
value, which the vertex bound alone cannot; and the two-state game of Proposition 1 is certified by
the bisection without a stage search.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

import teamgames as tg
from teamgames.audit.closed_forms import chain_value
from teamgames.decentralized.interval import _moving_mix_bounds, interval_upper_bounds
from teamgames.decentralized.parallel import correlated_upper_bounds
from teamgames.matrix_game import solve_matrix_games
from teamgames.results import Status


@pytest.mark.parametrize("m,B", [(2, 2), (3, 3), (4, 5), (2, 6)])
def test_moving_mix_bound_is_at_least_the_value_at_every_sampled_point(m, B):
    rng = np.random.default_rng(10 * m + B)
    n = 12
    Q0, Q1 = rng.uniform(-1, 1, size=(n, m, B)), rng.uniform(-1, 1, size=(n, m, B))
    a = rng.uniform(0, 1, size=n) * rng.choice([1.0, 0.1, 0.01], size=n)
    b = np.minimum(1.0, a + rng.choice([1.0, 0.1, 1e-3], size=n))
    Ra = a[:, None, None] * Q0 + (1 - a)[:, None, None] * Q1
    Rb = b[:, None, None] * Q0 + (1 - b)[:, None, None] * Q1
    bound = _moving_mix_bounds(Ra, Rb)
    t = np.linspace(0.0, 1.0, 41)
    p = a[:, None] + (b - a)[:, None] * t[None, :]                      # (n, 41) sampled points
    R = p[:, :, None, None] * Q0[:, None] + (1 - p)[:, :, None, None] * Q1[:, None]
    # every sampled game's value, from below (its duality-gap certificate's lower end)
    top = solve_matrix_games(R.reshape(-1, m, B)).lower.reshape(n, -1).max(axis=1)
    assert np.all(bound >= top - 1e-12), (bound - top).min()


def test_moving_mix_bound_is_exact_on_the_agreement_stage_and_the_vertex_bound_is_not():
    # R(p) = [[p, 0], [0, 1 - p]]: value p (1 - p), adversary mix (1 - p, p), linear in p
    A = np.zeros((2, 2, 2))
    A[0, 0, 0] = A[1, 1, 1] = 1.0
    a = np.array([0.0, 0.25, 0.375, 0.5])
    b = np.array([1.0, 0.5, 0.625, 0.75])
    Ra = a[:, None, None] * A[0] + (1 - a)[:, None, None] * A[1]
    Rb = b[:, None, None] * A[0] + (1 - b)[:, None, None] * A[1]
    peak = np.array([max(p * (1 - p) for p in (lo, hi, min(max(0.5, lo), hi)))
                     for lo, hi in zip(a, b, strict=True)])
    moving = _moving_mix_bounds(Ra, Rb)
    assert np.all(moving >= peak) and np.all(moving <= peak + 1e-13)
    vertex = correlated_upper_bounds(np.concatenate([Ra, Rb], axis=1))
    assert np.all(vertex >= peak + 0.2 * (b - a) ** 2)     # first order in the width: looser


def test_bisection_closes_a_smooth_peak_at_a_tight_level():
    A = np.zeros((1, 2, 2, 2))
    A[0, 0, 0, 0] = A[0, 1, 1, 1] = 1.0
    upper, closed = interval_upper_bounds(A, 0, np.array([0.25 + 1e-9]))
    assert closed[0] and Fraction(1, 4) <= Fraction(float(upper[0])) <= Fraction(1, 4) + Fraction(1, 10**9)
    upper, closed = interval_upper_bounds(A, 0, np.array([0.25 - 1e-12]))   # below the value
    assert not closed[0] and upper[0] >= 0.25


def test_two_state_game_is_certified_by_the_bisection_alone():
    g = tg.prop1(2, 3, "1/2")
    res = tg.solve_decentralized(g)
    assert res.status == Status.OPTIMAL
    # E_dec = a / (1 - (1 - a) gamma) gamma a / (1 - (1 - a) gamma) with a = 1/4, gamma = 1/2: 2/25
    value = chain_value(2, 3, 2, Fraction(1, 2), equilibrium="decentralized")
    assert value == Fraction(2, 25)
    assert res.lower <= float(value) <= res.upper and res.upper - res.lower <= 1e-6
    assert res.info["stage_intervals"] == 2 and res.info["stage_solves"] == 0


@pytest.mark.parametrize("tol", [1e-5, 1e-7])
def test_improvement_with_a_tolerance_is_within_an_eighth_of_it_of_the_certified_optimum(tol):
    # 300 states: the zoom runs with its fewest points per level (the batch is large); the
    # bisection (a proven upper bound) must close every state at the improvement's value + tol / 8
    from teamgames.decentralized.improve import improve_batch

    rng = np.random.default_rng(3)
    Qt = rng.uniform(0, 1, size=(300, 2, 3, 3))
    res = improve_batch(Qt, [np.full((300, 2), 0.5), np.full((300, 3), 1 / 3)], mixes=False, tol=tol)
    upper, closed = interval_upper_bounds(Qt, 0, res.values + tol / 8 + 1e-12)
    assert closed.all() and np.all(upper >= res.values - 1e-12)
