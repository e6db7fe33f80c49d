"""The best-bound search over regions of the first member's simplex, upper bounds kept sound.

Regions (:class:`~.simplices.Region`) are queued by their certified bound (:mod:`.bounds`).  A child
whose bound under its parent's multipliers is already below the pruning level is closed without an
LP; everything closed or cut away by tightening leaves its bound in ``pruned_max``, so that
``max(open bounds, pruned_max, incumbent)`` is a sound upper bound at any time.  When the incumbent
lies well inside a region the region is split at it (:func:`~.simplices.split_at`), else bisected
(:func:`~.simplices.bisect`).  At every region the relaxation's ``x``-marginal is completed by
exact best responses; a candidate that beats the incumbent by the target is polished by SLSQP
(:meth:`..primal.Primal.polish`, Kraft 1988).

References
----------
.. [Kra88] D. Kraft, "A software package for sequential quadratic programming", DFVLR-FB 88-28
   (1988).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ...results import Status
from .bounds import SLACK, RegionBounds
from .simplices import Region, bisect, root_region, split_at

__all__ = ["RegionSearch"]

# alternating best-response rounds of the primal heuristic at each region, and from the starts:
# one round from uniform play, none from pure play (the best response alone) but the full rounds
# from the best pure action; the root relaxation's candidate follows at once
_LOCAL_ROUNDS = 3
_START_ROUNDS = 1
# SLSQP iterations of one polish
_POLISH_ITER = 20

_Entry = tuple[float, int, float, Region, NDArray[np.float64] | None]


class RegionSearch:
    """Best-bound branch and bound over simplices of ``x`` on :class:`~.bounds.RegionBounds`.

    Attributes
    ----------
    nodes
        Regions whose relaxation was evaluated.
    pruned_max
        The largest bound of anything closed or cut away.
    root_bound
        The root region's bound (``inf`` when tightening closed the root).
    """

    def __init__(self, bounds: RegionBounds, *, target: float, max_nodes: int | None,
                 deadline: float) -> None:
        self.p = bounds
        self.primal = bounds.primal
        self.target = target
        self.max_nodes = max_nodes
        self.deadline = deadline
        self.heap: list[_Entry] = []
        self.pruned_max = -math.inf
        self.nodes = 0
        self.root_bound = math.inf
        self._counter = itertools.count()
        self._centre_value = -math.inf

    @property
    def best(self) -> list[NDArray[np.float64]]:
        """The incumbent ``[x, y]`` (uniform play before any evaluation)."""
        if self.primal.best is None:
            return [np.full(self.p.m1, 1.0 / self.p.m1), np.full(self.p.m2, 1.0 / self.p.m2)]
        return self.primal.best

    @property
    def best_value(self) -> float:
        """The incumbent's (float) value."""
        return float(self.primal.best_value)

    def offer(self, x: NDArray[np.float64]) -> None:
        """A candidate ``x``: completed by best responses, polished when it beats the incumbent."""
        before = self.best_value
        val, x, y = self.p.local_search(x, _LOCAL_ROUNDS)
        if val > before + self.target and not self.p.stationary([x, y]):
            self.primal.polish([x, y], max_iter=_POLISH_ITER)
        self._recentre()

    def _recentre(self) -> None:
        """Move the local bound to the incumbent when the incumbent has improved."""
        if self.primal.best is not None and self.best_value > self._centre_value:
            self._centre_value = self.best_value
            self.p.recentre(np.asarray(self.best[0], dtype=np.float64))

    def start(self, starts: Sequence[NDArray[np.float64]] = ()) -> None:
        """Local searches from ``starts``, uniform play and the pure actions; the root region."""
        p = self.p
        seen: list[NDArray[np.float64]] = []
        for x in [*starts, np.full(p.m1, 1.0 / p.m1)]:
            x = np.asarray(x, dtype=np.float64)
            if any(np.array_equal(x, s) for s in seen):
                continue   # a repeated start repeats the same deterministic search: nothing new
            seen.append(x)
            p.local_search(x, _START_ROUNDS)
        kkt = self.best_value if p.stationary(self.best) else -math.inf
        if kkt == -math.inf:
            pure = [p.local_search(x, 0) for x in np.eye(p.m1)]
            k = int(np.argmax([v for v, _, _ in pure]))
            p.local_search(pure[k][1], _LOCAL_ROUNDS, pure[k][2])   # from the best of them
        self.push(root_region(p.m1, p.m2), None, math.inf)
        if self.heap and self.heap[0][2] - self.best_value > self.target and not (
                self.best_value == kkt or self.p.stationary(self.best)):
            # the best responses did not close the root: polish the best point found (unless it
            # is a KKT point, where the local ascent cannot move)
            self.primal.polish(self.best, max_iter=_POLISH_ITER)
        self._recentre()

    def push(self, region: Region, parent_lam: NDArray[np.float64] | None, parent_bound: float) -> None:
        """Tighten, relax and queue (or close) one region."""
        level = self.best_value
        tight = self.p.tighten_y(region, level, parent_lam)
        if tight is None or not np.array_equal(tight.ylo, region.ylo) or not np.array_equal(
                tight.yup, region.yup):
            self.pruned_max = max(self.pruned_max, level + SLACK)   # what was cut scores below it
        if tight is None:
            return
        self.nodes += 1
        rel = self.p.relax(tight, parent_lam, self.prune_level())
        bound = min(rel.bound, parent_bound)
        if parent_lam is None:
            self.root_bound = bound
        if rel.x is not None:
            self.offer(rel.x)
        if bound <= self.prune_level():
            self.pruned_max = max(self.pruned_max, bound)
            return
        heapq.heappush(self.heap, (-bound, next(self._counter), bound, tight, rel.lam))

    def prune_level(self) -> float:
        """Regions bounded at or below this are closed."""
        return self.best_value + self.target * 0.5

    def upper(self) -> float:
        """The certified upper bound: ``max(open bounds, pruned_max, incumbent)``."""
        open_max = max((h[2] for h in self.heap), default=-math.inf)
        return max(open_max, self.pruned_max, self.best_value)

    def _closed(self) -> bool:
        top = self.heap[0][2] if self.heap else -math.inf
        return max(top, self.pruned_max) - self.best_value <= self.target

    def run(self) -> Status:
        """Process regions until the gap is at most the target or a limit is hit."""
        while self.heap:
            if self._closed():
                return Status.OPTIMAL
            if self.max_nodes is not None and self.nodes >= self.max_nodes:
                return Status.NODE_LIMIT
            if time.perf_counter() > self.deadline:
                return Status.TIME_LIMIT
            _, _, bound, region, lam = heapq.heappop(self.heap)
            if bound <= self.prune_level():
                self.pruned_max = max(self.pruned_max, bound)
                continue
            local = self.p.local_bound(region)   # the incumbent may have moved since the push
            if local <= self.prune_level():
                self.p.local_closes += 1
                self.pruned_max = max(self.pruned_max, local)
                continue
            shrunk = self.p.obbt(region, self.best_value, self.prune_level())
            tight = shrunk.region
            if tight is not region:
                self.pruned_max = max(self.pruned_max, self.best_value + SLACK)
            if tight is None:
                continue
            if shrunk.bound <= self.prune_level():   # the tightened region's vertex game closes it
                self.pruned_max = max(self.pruned_max, shrunk.bound)
                continue
            bound = min(bound, shrunk.bound)
            local = self.p.local_bound(tight)
            if local <= self.prune_level():
                self.p.local_closes += 1
                self.pruned_max = max(self.pruned_max, local)
                continue
            halves = split_at(tight.E, self.best[0]) or bisect(tight.E)
            if halves is None:   # a single point: its bound is the exact LP's
                self.pruned_max = max(self.pruned_max, bound)
                continue
            for E in halves:
                self.push(Region(E, tight.ylo, tight.yup), lam, bound)
        return Status.OPTIMAL if self._closed() else Status.NODE_LIMIT
