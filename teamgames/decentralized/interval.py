"""Certified upper bounds of two-member stages with a two-action member, every stage at once.

Let member ``k`` have two actions and play ``(p, 1 - p)``, and let the other member play
``x in Delta(m)``.  For ``p`` in an interval ``[a, b]`` write ``p = lam a + (1 - lam) b``; then

.. math::

    (p, 1 - p) \\otimes x = \\lambda\\, (a, 1 - a) \\otimes x + (1 - \\lambda)\\, (b, 1 - b) \\otimes x,

so every joint play of the interval is a mixture ``z`` of the ``2m`` rows ``(a, 1-a) \\otimes e_j``
and ``(b, 1-b) \\otimes e_j``, and the stage value restricted to the interval is at most the value
of the ``2m x B`` matrix game ``G_{[a,b]}`` with those rows (the vertex game of the interval; Basilico
et al. 2017 and Zhang & An 2020 branch over one member's simplex with an LP in each leaf).  That
value has an LP certificate (:func:`~.parallel.correlated_upper_bounds`).

That bound holds one adversary mix over the whole interval, so it exceeds the interval's maximum
by an amount of the order of its width, and at a smooth interior peak of the stage value the
intervals near the peak would have to shrink to the tolerance itself.  A second bound lets the
mix move with ``p``: for adversary mixes ``y_a, y_b`` (any two will do; here those of the games
``R(a)`` and ``R(b)``, ``R(p) = p Q_{k=0} + (1 - p) Q_{k=1}`` the other member's game) and ``p = a
+ t (b - a)``, the mix ``y(t) = y_a + t (y_b - y_a)`` is a distribution, and for any fixed mix the
team's value is at most its best reply, so

.. math::

    \\max_{p \\in [a, b]} \\mathrm{val}\\, R(p) \\le \\max_j \\max_{t \\in [0, 1]} \\big(R(p(t))\\,
    y(t)\\big)_j, \\qquad \\big(R(p(t))\\, y(t)\\big)_j = c_{0j} + c_{1j} t + c_{2j} t^2,

with ``c_0 = R_a y_a``, ``c_1 = R_a (y_b - y_a) + (R_b - R_a) y_a`` and ``c_2 = (R_b - R_a) (y_b
- y_a)``, a quadratic whose maximum on ``[0, 1]`` is at an end or at ``t = -c_1 / (2 c_2)``.
Where the optimal mix moves smoothly with ``p`` this bound exceeds the interval's maximum by the
order of the width squared, so the intervals around a smooth peak close once their width is of
the order of the square root of the tolerance, and their number stays bounded.  Each interval
takes the smaller of the two bounds (:func:`_moving_mix_bounds`).

The intervals of ``[0, 1]`` are bisected, in every state at once (batched solves per round over
all open intervals), until each interval's bound is at most the ``level`` asked for (the value of
the strategies in hand plus the tolerance): then ``max`` over the intervals' bounds is a proven
upper bound on the stage value within the tolerance of those strategies.  A state whose intervals
do not all close within the round and interval limits is left to the general stage solver.

References
----------
.. [BCDG17] N. Basilico, A. Celli, G. De Nittis and N. Gatti, "Team-maxmin equilibrium: efficiency
   bounds and algorithms", AAAI 2017.
.. [ZA20] Y. Zhang and B. An, "Computing team-maxmin equilibria in zero-sum multiplayer
   extensive-form games", AAAI 2020.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..matrix_game import adversary_mix_estimates
from .lp import EPS
from .parallel import correlated_upper_bounds

__all__ = ["interval_upper_bounds"]

#: Intervals per state at the start, the most a state may hold open, and the bisection rounds.
_START = 16
_MAX_OPEN = 64
_MAX_ROUNDS = 48


def interval_upper_bounds(Qt: NDArray[np.float64], k: int, level: NDArray[np.float64]
                          ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Proven upper bounds on the stage values of ``Qt`` (shape ``(S, m_1, m_2, B)``, ``m_k = 2``).

    Returns ``(upper, closed)``: ``upper[s] >= val_dec(Qt[s])`` always (``max Q`` where the search
    gave up), and ``closed[s]`` when every interval's bound is at most ``level[s]``, i.e. ``upper[s]
    <= level[s]``.
    """
    S = Qt.shape[0]
    Q0, Q1 = np.take(Qt, 0, axis=1 + k), np.take(Qt, 1, axis=1 + k)   # (S, m, B)
    margin = 4 * EPS * np.abs(Qt).reshape(S, -1).max(axis=1)          # forming the rows in floats
    st = np.repeat(np.arange(S), _START)
    a = np.tile(np.arange(_START) / _START, S)
    b = np.tile(np.arange(1, _START + 1) / _START, S)
    leaf = np.full(S, -np.inf)          # the largest bound of a closed interval, per state
    failed = np.zeros(S, dtype=bool)
    for _ in range(_MAX_ROUNDS):
        if st.size == 0:
            break
        Ra = a[:, None, None] * Q0[st] + (1 - a)[:, None, None] * Q1[st]
        Rb = b[:, None, None] * Q0[st] + (1 - b)[:, None, None] * Q1[st]
        bound = correlated_upper_bounds(np.concatenate([Ra, Rb], axis=1)) + margin[st]
        bound = np.minimum(bound, _moving_mix_bounds(Ra, Rb) + margin[st])
        close = bound <= level[st]
        np.maximum.at(leaf, st[close], bound[close])
        st, a, b = st[~close], a[~close], b[~close]
        counts = np.bincount(st, minlength=S)
        failed |= counts > _MAX_OPEN // 2       # halving would leave more than the limit open
        keep = ~failed[st]
        st, a, b = st[keep], a[keep], b[keep]
        mid = 0.5 * (a + b)
        st, a, b = np.concatenate([st, st]), np.concatenate([a, mid]), np.concatenate([mid, b])
    failed[st] = True                           # intervals still open after the last round
    closed = ~failed
    top = Qt.reshape(S, -1).max(axis=1)
    upper = np.where(closed, np.minimum(leaf, top), top)
    return upper, closed


def _moving_mix_bounds(Ra: NDArray[np.float64], Rb: NDArray[np.float64]) -> NDArray[np.float64]:
    """``max_j max_t (R(t) y(t))_j`` per interval (module docstring), rounded up.

    ``Ra, Rb`` (shape ``(n, m, B)``) are the other member's games at the interval's ends, formed in
    floats (their rounding is the caller's ``margin``).  With ``M = max |R|``: the three
    coefficients are sums of at most ``B`` products of entries of size ``M`` (``2 M`` for the
    differences) and mix weights of total at most ``2``, each within ``4 (B + 3) eps M`` of its
    exact value for the float mixes, so the quadratic's maximum on ``[0, 1]`` moves by at most
    ``12 (B + 3) eps M``; its closed form costs ``12 eps M`` more (the vertex is used only where
    ``|c_1| < 2 |c_2|``, so ``c_1^2 / (4 |c_2|) < |c_1| / 2 <= 2 M``); and the mixes, normalized
    in floats, sum to one within ``B eps``, which a distribution's reply differs from by at most
    ``2 B eps M``.  The margin added is twice the sum.
    """
    n, _, B = Ra.shape
    ya = adversary_mix_estimates(Ra)
    yb = adversary_mix_estimates(Rb)
    dR, dy = Rb - Ra, yb - ya
    c0 = np.einsum("njb,nb->nj", Ra, ya)
    c1 = np.einsum("njb,nb->nj", Ra, dy) + np.einsum("njb,nb->nj", dR, ya)
    c2 = np.einsum("njb,nb->nj", dR, dy)
    top = np.maximum(c0, c0 + c1 + c2)                                 # the two ends
    inner = (c2 < 0) & (np.abs(c1) < -2 * c2)                          # a vertex inside (0, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        peak = np.where(inner, c0 - c1 * c1 / (4 * np.where(inner, c2, -1.0)), -np.inf)
    M = np.maximum(np.maximum(np.abs(Ra).reshape(n, -1).max(axis=1),
                              np.abs(Rb).reshape(n, -1).max(axis=1)), 1e-300)
    return np.maximum(top, peak).max(axis=1) + 2 * (12 * (B + 3) + 12 + 2 * B) * EPS * M
