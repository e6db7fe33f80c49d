"""``discount = 1`` needs an acyclic state graph; a game whose transitions all go to later states
is accepted by the quick forward test, any other by the full search, and a cycle is refused
whichever order the states are in (the refusal names the cycle)."""

from __future__ import annotations

import numpy as np
import pytest

from teamgames.errors import GameValidationError
from teamgames.game import TeamGame


def _chain(edges, n_states):
    """One action each; state s moves to each listed successor with probability 1/2."""
    rows = [s for s, t in edges]
    cols = [t for s, t in edges]
    vals = ["1/2"] * len(edges)
    return TeamGame.from_arrays(reward=np.zeros((n_states, 1, 1), dtype=np.int64),
                                transition=(np.array(rows), np.array(cols), vals), discount=1)


def test_forward_and_backward_acyclic_graphs_are_accepted():
    forward = [(0, 1), (0, 2), (1, 2), (2, 3)]
    g = _chain(forward, 4)
    assert g.discount == 1.0
    # the same acyclic graph with the state order reversed: every edge goes backward
    backward = [(3 - s, 3 - t) for s, t in forward]
    assert _chain(backward, 4).discount == 1.0


@pytest.mark.parametrize("edges", [
    [(0, 1), (1, 2), (2, 0)],   # a cycle closed by one backward edge
    [(0, 1), (1, 1)],           # a self-loop (never forward)
])
def test_a_cycle_is_refused(edges):
    with pytest.raises(GameValidationError, match="the transitions have a cycle"):
        _chain(edges, 3)


def test_a_zero_probability_backward_entry_is_no_edge():
    # the exact zero is left out of the graph, so the forward-only rest is acyclic
    g = TeamGame.from_arrays(reward=np.zeros((2, 1, 1), dtype=np.int64),
                             transition=(np.array([0, 1]), np.array([1, 0]), ["1", "0"]),
                             discount=1)
    assert g.exact.transition_values == (1,)
