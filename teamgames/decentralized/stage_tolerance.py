"""How finely a stage can be solved, and a game's tolerance split over its stages accordingly.

The stage solver maps the payoffs onto ``[0, 1]`` (``Q = alpha Qn + beta``) and every bound it
certifies carries rounding margins proportional to the payoffs' scale: the map back
(``8 eps (|Q| + alpha + |beta|)``, :class:`..stage._Scale`) and, around the incumbent, the local bound's
coefficient margin ``8 K eps (1 + 2 T + 2 T N)`` with ``K = J B + B + N`` sums of products
(:mod:`.local`, at a gain of 1; Higham 2002, section 3.1).  The local bound closes the boxes around a
mixed optimum only while that margin is below the stage's tolerance; asked for less, the search
splits those boxes down to the rounding's scale and ends at its node limit (measured on a 2 x 2
against 4 stage with ``|Q|`` about 1e3: 20,000 nodes at 8.3e-10, 3 nodes at 2e-9).
:func:`rounding_floor` is twice that margin, in payoff units: no stage is asked for a gap below it.

A backward pass over ``H`` levels adds the stage gaps along a play, so it may spend ``tol / 2`` in
all (the other half covers the bounds' propagation): :class:`ToleranceSplit` gives each level
what is left divided by the levels left, or the largest floor of its stages where that is more, so
the levels after it get less.  The game's status is decided by the gaps reached, as before; the
split only says how far each stage is pushed.

A certified sweep of the discounted solver solves all its stages at once, at one tolerance: there
:func:`floored_tolerances` raises each stage's to its own floor.  Nothing is spent there: the stage
upper bounds reached (whatever their gaps) are what the contraction bound
``U + gamma (U - V)^+ / (1 - gamma)`` is formed from, so a raised stage widens the interval it
certifies and never makes it unsound.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .lp import EPS

__all__ = ["rounding_floor", "rounding_floors", "floored_tolerances", "ToleranceSplit"]


def rounding_floor(Qt: NDArray[np.float64]) -> float:
    """Twice the rounding margin of the stage solver's bounds on ``Qt`` (shape
    ``(m_1, .., m_T, B)``), in payoff units: the finest gap worth asking of it.

    >>> rounding_floor(np.zeros((2, 2, 3)))
    0.0
    >>> 1e-10 < rounding_floor(np.random.default_rng(0).uniform(0, 1000, (2, 2, 4))) < 1e-8
    True
    """
    return float(rounding_floors(Qt.reshape(1, -1, Qt.shape[-1]), tuple(int(d) for d in Qt.shape[:-1]))[0])


def rounding_floors(Q: NDArray[np.float64], dims: tuple[int, ...]) -> NDArray[np.float64]:
    """:func:`rounding_floor` of every stage of ``Q`` (shape ``(S, J, B)``, members ``dims``)."""
    T, B, N = len(dims), int(Q.shape[-1]), int(sum(dims))
    K = math.prod(dims) * B + B + N
    flat = Q.reshape(Q.shape[0], -1)
    lo, hi = flat.min(axis=1), flat.max(axis=1)
    alpha = hi - lo
    local = 8 * K * EPS * (1 + 2 * T + 2 * T * N) * alpha
    scale = 8 * EPS * (np.abs(flat).max(axis=1) + alpha + np.abs(lo))
    return np.where(alpha > 0, 2.0 * (local + scale), 0.0)


def floored_tolerances(tol: float, Q: NDArray[np.float64], dims: tuple[int, ...]
                       ) -> tuple[NDArray[np.float64], int]:
    """Each stage's tolerance in a batch asked for ``tol``: ``max(tol, floor)``, and how many were
    raised to their floor.

    >>> Q = np.stack([np.zeros((4, 3)), np.full((4, 3), 1e6) + np.eye(4, 3)])
    >>> tols, raised = floored_tolerances(1e-12, Q, (2, 2))
    >>> float(tols[0]), bool(tols[1] > 1e-9), raised
    (1e-12, True, 1)
    """
    floors = rounding_floors(Q, dims)
    return np.maximum(float(tol), floors), int((floors > tol).sum())


class ToleranceSplit:
    """A total tolerance spent level by level: each level gets the rest divided by the levels
    left, or its stages' largest :func:`rounding_floor` when that is more.

    >>> split = ToleranceSplit(6e-9, 3)
    >>> split.level([1e-10]), split.level([4e-9]), split.level([1e-10])
    (2e-09, 4e-09, 1e-10)
    >>> split.raised, split.summary()["smallest"]
    (2, 1e-10)
    """

    def __init__(self, total: float, levels: int) -> None:
        self.total, self.levels = float(total), max(1, int(levels))
        self.remaining, self.left = self.total, self.levels
        self.raised = 0          # stages asked for their floor rather than the share
        self.tols: list[float] = []

    def level(self, floors: Sequence[float]) -> float:
        """The tolerance of the next level, whose stages have these floors."""
        share = max(self.remaining, 0.0) / max(self.left, 1)
        top = max(floors, default=0.0)
        tol = max(share, top)
        if not tol > 0:          # the budget is spent and no stage has a floor: the even share
            tol = self.total / self.levels
        self.raised += sum(1 for f in floors if f > share)
        self.remaining -= tol
        self.left -= 1
        self.tols.append(tol)
        return tol

    def summary(self) -> dict[str, float | int]:
        """The split as JSON-ready numbers: the even share, the smallest and largest level
        tolerances, the stages raised to their floor and the total spent."""
        return {"even": self.total / self.levels, "smallest": min(self.tols, default=0.0),
                "largest": max(self.tols, default=0.0), "raised_to_floor": self.raised,
                "spent": float(sum(self.tols)), "budget": self.total}
