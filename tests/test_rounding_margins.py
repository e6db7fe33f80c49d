"""The rounding margins of the float maps that certificates pass through, re-checked in exact
rationals on data whose rounding is visible (thirds and sevenths, payoffs near 1e8 plus a little,
magnitudes from 1e-8 to 1e8, discounts up to 0.99999).

* A stage normalized by ``Q = alpha Qn + beta`` maps an upper bound on ``val(Qn)`` back to one on
  ``val(Q)``.  A stage whose value is one of its entries (a one-entry sub-stage) makes the premise
  checkable entrywise: the map of ``Qn[k]`` must be at least ``Q[k]`` exactly.
* The contraction bounds ``T V + gamma (T V - V)^+ / (1 - gamma)`` (and its mirror) of the
  correlated iteration must hold for the exact arithmetic on the same floats.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from teamgames.correlated.iteration import _contraction_lower, _contraction_upper
from teamgames.decentralized.stage import _Scale
from teamgames.decentralized.two_member.stage import _to_payoff


def _stages(seed: int, n: int = 24) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    for t in range(n):
        kind = t % 3
        if kind == 0:
            Q = 1e8 + rng.integers(0, 1000, size=(3, 3, 3)) / 3.0
        elif kind == 1:
            Q = rng.integers(-10**6, 10**6, size=(3, 3, 3)) / 7.0
        else:
            Q = rng.uniform(-1, 1, size=(3, 3, 3)) * 10.0 ** float(rng.integers(-8, 9))
        out.append(Q)
    return out


def test_the_general_normalization_maps_every_entry_back_above_itself():
    for Q in _stages(0):
        sc = _Scale.of(Q)
        assert sc is not None
        for q, qn in zip(Q.ravel(), sc.normalized.ravel(), strict=True):
            assert Fraction(sc.upper(float(qn))) >= Fraction(float(q))


def test_the_two_member_normalization_maps_every_entry_back_above_itself():
    for Q in _stages(1):
        qmin, qmax = float(Q.min()), float(Q.max())
        qrange = Fraction(qmax) - Fraction(qmin)
        Qn = (Q - qmin) / float(qrange)       # as the two-member solver normalizes
        for q, qn in zip(Q.ravel(), Qn.ravel(), strict=True):
            assert _to_payoff(float(qn), qmin, qrange) >= q


@pytest.mark.parametrize("gamma", [1.0 / 3.0, 0.9, 0.999, 0.99999])
def test_the_contraction_bounds_hold_in_exact_arithmetic(gamma):
    rng = np.random.default_rng(int(gamma * 1e5))
    G = Fraction(gamma)
    for _ in range(40):
        V = rng.integers(-10**6, 10**6, size=4) / 3.0 * 10.0 ** float(rng.integers(-3, 4))
        TV = V + rng.uniform(-1, 1, size=4) * 10.0 ** float(rng.integers(-12, 2))
        diff = [Fraction(float(h)) - Fraction(float(v)) for h, v in zip(TV, V, strict=True)]
        up_tail = G * max(Fraction(0), *diff) / (1 - G)
        lo_tail = G * min(Fraction(0), *diff) / (1 - G)
        up, lo = _contraction_upper(TV, V, gamma), _contraction_lower(TV, V, gamma)
        for k in range(4):
            assert Fraction(float(up[k])) >= Fraction(float(TV[k])) + up_tail
            assert Fraction(float(lo[k])) <= Fraction(float(TV[k])) + lo_tail
