"""Certified upper bounds of two-member stages with a two-action member, every stage at once.

Let member ``k`` have two actions and play ``(p, 1 - p)``, and let the other member play
``x in Delta(m)``.  For ``p`` in an interval ``[a, b]`` write ``p = lam a + (1 - lam) b``; then

.. math::

    (p, 1 - p) \\otimes x = \\lambda\\, (a, 1 - a) \\otimes x + (1 - \\lambda)\\, (b, 1 - b) \\otimes x,

so every joint play of the interval is a mixture ``z`` of the ``2m`` rows ``(a, 1-a) \\otimes e_j``
and ``(b, 1-b) \\otimes e_j``, and the stage value restricted to the interval is at most the value
of the ``2m x B`` matrix game ``G_{[a,b]}`` with those rows (the vertex game of the interval; Basilico
et al. 2017 and Zhang & An 2020 branch over one member's simplex with an LP in each leaf).  That
value has an LP certificate (:func:`~.parallel.correlated_upper_bounds`).  The intervals of ``[0,
1]`` are bisected, in every state at once (one batched simplex per round over all open intervals),
until each interval's bound is at most the ``level`` asked for (the value of the strategies in hand
plus the tolerance): then ``max`` over the intervals' bounds is a proven upper bound on the stage
value within the tolerance of those strategies.  A state whose intervals do not all close within
the round and interval limits is left to the general stage solver.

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
        G = np.concatenate([a[:, None, None] * Q0[st] + (1 - a)[:, None, None] * Q1[st],
                            b[:, None, None] * Q0[st] + (1 - b)[:, None, None] * Q1[st]], axis=1)
        bound = correlated_upper_bounds(G) + margin[st]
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
