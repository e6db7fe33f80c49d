"""Many parallel episodes of one game, stepped together in numpy.

Rows of the flat transition matrix may be sub-stochastic: the missing mass ends the episode.  A
next state is sampled for every episode at once with one ``searchsorted`` on row-offset cumulative
sums (row ``r``'s cumulative probabilities live in ``[2 r, 2 r + 1]``), so the cost does not grow
with the number of states in a row.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..game import TeamGame

__all__ = ["BatchSimulator"]


class BatchSimulator:
    """Sample rewards, next states and terminations for ``(state, joint, adversary)`` batches."""

    def __init__(self, game: TeamGame) -> None:
        self.game = game
        P = game.transition_matrix.tocsr()
        P.sort_indices()
        self._indptr = np.asarray(P.indptr, dtype=np.int64)
        self._indices = np.asarray(P.indices, dtype=np.int64)
        data = np.asarray(P.data, dtype=np.float64)
        n_rows = P.shape[0]
        row_of = np.repeat(np.arange(n_rows), np.diff(self._indptr))
        cum = np.cumsum(data)
        start = np.concatenate([[0.0], cum])[self._indptr[:-1]]
        within = cum - start[row_of]
        self._keys = 2.0 * row_of + np.minimum(within, 1.0)
        self._init_cdf = np.cumsum(game.initial)
        self.reward = game.reward_matrix.reshape(-1)
        self.J = game.n_joint
        self.B = game.adversary_actions

    def initial_states(self, n: int, rng: np.random.Generator) -> NDArray[np.int64]:
        """``n`` draws from the initial distribution."""
        u = rng.random(n) * self._init_cdf[-1]
        return np.minimum(np.searchsorted(self._init_cdf, u, side="right"), len(self._init_cdf) - 1)

    def step(self, s: NDArray[np.int64], j: NDArray[np.int64], b: NDArray[np.int64],
             rng: np.random.Generator) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.bool_]]:
        """Return ``(reward, next_state, ended)``; ``next_state`` is 0 where the episode ended."""
        row = (s * self.J + j) * self.B + b
        r = self.reward[row]
        u = rng.random(row.shape[0])
        pos = np.searchsorted(self._keys, 2.0 * row + u, side="right")
        ended = pos >= self._indptr[row + 1]
        nxt = np.where(ended, 0, self._indices[np.minimum(pos, len(self._indices) - 1)])
        return r, nxt, ended
