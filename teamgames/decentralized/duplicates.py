"""Duplicate actions of a stage merged before its search, and the strategies mapped back.

If two actions ``a, a'`` of member ``i`` have equal payoffs against everything,
``Q(.., a, .., b) = Q(.., a', .., b)`` for every other member's action and every ``b``, then any
strategy's payoff vector ``g_b(x)`` depends on ``x_i(a) + x_i(a')`` only: merging them into one
action changes no strategy's value, so ``val`` is the same, and a strategy of the merged stage
is one of the original with the merged probability on ``a`` (and 0 on ``a'``).  Equal adversary
columns are the same constraint of ``min_b`` twice, and one is dropped.  A stage with duplicate
actions has a continuum of optimal strategies (any split of the merged probability), which a
branch and bound must close around; on pursuit every move into a wall duplicates *stay*.

The comparisons are exact (the floats of the stage solved); nothing is approximated.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from numpy.typing import NDArray

__all__ = ["Merged", "merge_duplicates"]


@dataclass(frozen=True, eq=False)
class Merged:
    """A stage with its duplicate actions merged.

    Attributes
    ----------
    stage
        The merged payoffs, shape ``(J', B')`` over the merged members' flat joint actions.
    dims
        The merged members' action counts.
    groups
        Per member, per merged action: the original actions it stands for (the first is kept).
    """

    stage: NDArray[np.float64]
    dims: tuple[int, ...]
    groups: tuple[tuple[tuple[int, ...], ...], ...]

    def reduce(self, xs: tuple[NDArray[np.float64], ...]) -> tuple[NDArray[np.float64], ...]:
        """Strategies of the original stage as strategies of the merged one (probabilities added)."""
        return tuple(np.array([float(np.sum(x[list(g)])) for g in gs]) for x, gs in zip(xs, self.groups, strict=True))

    def expand(self, xs: tuple[tuple[Fraction, ...], ...], dims: tuple[int, ...]) -> tuple[tuple[Fraction, ...], ...]:
        """Exact strategies of the merged stage on the original actions (``dims``)."""
        out = []
        for x, gs, m in zip(xs, self.groups, dims, strict=True):
            full = [Fraction(0)] * m
            for p, g in zip(x, gs, strict=True):
                full[g[0]] = p
            out.append(tuple(full))
        return tuple(out)


def _classes(slices: NDArray[np.float64]) -> tuple[tuple[int, ...], ...]:
    """Indices of equal rows of ``slices`` (shape ``(n, k)``), grouped, in order of first appearance."""
    seen: dict[bytes, list[int]] = {}
    for a in range(slices.shape[0]):
        seen.setdefault(np.ascontiguousarray(slices[a]).tobytes(), []).append(a)
    return tuple(tuple(g) for g in seen.values())


def merge_duplicates(stage: NDArray[np.float64], dims: tuple[int, ...]) -> Merged | None:
    """The stage ``(J, B)`` with duplicate member actions and adversary columns merged, or None when
    it has none.  One pass suffices: dropping a copy of a row or column makes no two others equal."""
    B = stage.shape[-1]
    Qt = stage.reshape(*dims, B)
    T = len(dims)
    groups = []
    for i in range(T):
        groups.append(_classes(np.moveaxis(Qt, i, 0).reshape(dims[i], -1)))
    cols = _classes(stage.T)
    if all(len(g) == m for g, m in zip(groups, dims, strict=True)) and len(cols) == B:
        return None
    red = Qt
    for i, gs in enumerate(groups):
        red = np.take(red, [g[0] for g in gs], axis=i)
    red = np.take(red, [g[0] for g in cols], axis=T)
    new_dims = tuple(len(g) for g in groups)
    return Merged(np.ascontiguousarray(red.reshape(-1, len(cols))), new_dims, tuple(groups))
