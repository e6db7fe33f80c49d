"""The spatial branch and bound over boxes of the members' mixed strategies.

Best-bound node selection (a max-heap on the bound); a node is a box with its relaxation's bound,
joint play and warm-start hint.  Branching is on the member-action ``(i, a_i)`` whose product
constraint the relaxation violates most, at the incumbent's coordinate when it lies inside the edge
(the incumbent becomes a vertex of the children, where McCormick envelopes are exact) or else at the
relaxation's value (kept inside the middle half of the edge).  Before a box is split it is
tightened against the incumbent (:meth:`~.relaxations.Relaxation.tighten`).  A box whose bound does
not beat the pruning level is closed, and its bound is kept in ``pruned_max``, so that the
certified upper bound is ``max(open bounds, pruned_max, lower)`` at any time.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..results import Status
from .local import IncumbentBound
from .lp import LPKernel
from .primal import Primal
from .relaxations import NodeBound, Relaxation, joint_marginals
from .tightening import Box, propagate

__all__ = ["Node", "BranchAndBound", "branching_choice"]

# the relaxation's marginals seed a primal heuristic every this many nodes (the root's polished
# local search usually finds the optimum already; the heuristic is a safety net)
_PRIMAL_EVERY = 16


@dataclass(frozen=True, eq=False)
class Node:
    """An open box ``lows <= x <= ups`` with its relaxation's bound, joint play and hint;
    ``local_stamp`` is the local bound's build count when the box was tested against it."""

    bound: float
    lows: Box
    ups: Box
    joint: NDArray[np.float64]
    hint: object
    local_stamp: int = -1


class BranchAndBound:
    """The search state of one stage solve, and the node loop.

    Attributes
    ----------
    heap
        Open nodes, ordered by decreasing bound (ties: first pushed first).
    pruned_max
        The largest bound of any closed box (closed: its bound did not beat the pruning level).
    nodes
        Relaxations solved (the root counts one).
    quick_prunes
        Boxes closed by their parent's hint without an LP.
    tightened
        Boxes that bound tightening shrank.
    target
        The absolute gap the search closes (the stage solver lowers it when rounding ate the slack).
    root_bound
        The root relaxation's bound (set by the stage solver once the root is solved).
    local
        The local bound around the incumbent (:mod:`.local`), tried on every box before its
        relaxation; ``local.closes`` counts the boxes it closed.
    """

    def __init__(self, relax: Relaxation, lp: LPKernel, primal: Primal, *, target: float) -> None:
        self.relax = relax
        self.lp = lp
        self.primal = primal
        self.local = IncumbentBound(primal.Qt)
        self.target = target
        self.heap: list[tuple[float, int, Node]] = []
        self.pruned_max = -math.inf
        self.nodes = 1
        self.quick_prunes = 0
        self.tightened = 0
        self.root_bound = math.inf
        self._counter = itertools.count()

    def prune_level(self) -> float:
        """Boxes bounded at or below this level cannot improve the incumbent by half the target."""
        best = self.primal.best_value
        return best - 1e-12 * max(1.0, abs(best)) + 0.5 * self.target

    def evaluate(self, lows: Box, ups: Box, hint: object, level: float) -> NodeBound | None:
        """The box's relaxation (None when its LP failed)."""
        res = self.relax.bound_box(self.lp, lows, ups, hint, level)
        if res is not None and res.joint is None:
            self.quick_prunes += 1
        return res

    def close(self, bound: float) -> None:
        """Record a closed box's bound."""
        self.pruned_max = max(self.pruned_max, bound)

    def push(self, bound: float, lows: Box, ups: Box, joint: NDArray[np.float64], hint: object, *,
             local_stamp: int = -1) -> None:
        """Open a box, or close it when its bound does not beat the pruning level."""
        if bound <= self.prune_level():
            self.close(bound)
        else:
            node = Node(bound, lows, ups, joint, hint, local_stamp)
            heapq.heappush(self.heap, (-bound, next(self._counter), node))

    def open_max(self) -> float:
        """The largest bound of an open box (``-inf`` when none is open)."""
        return max((entry[2].bound for entry in self.heap), default=-math.inf)

    def run(self, *, deadline: float, max_nodes: int | None) -> Status:
        """Process nodes best-bound first until the gap is below ``target`` or a limit is hit."""
        while self.heap:
            best_open = max(self.heap[0][2].bound, self.pruned_max)
            if best_open - self.primal.best_value <= self.target:
                return Status.OPTIMAL
            if time.perf_counter() > deadline:
                return Status.TIME_LIMIT
            if max_nodes is not None and self.nodes >= max_nodes:
                return Status.NODE_LIMIT
            node = heapq.heappop(self.heap)[2]
            if node.bound <= self.prune_level():
                self.close(node.bound)
                continue
            if node.local_stamp != self.local.stamp(self.primal.best):
                # the incumbent changed since the box was tested against the local bound
                local = self.local.bound(self.primal.best, node.lows, node.ups)
                if local <= self.prune_level():
                    self.local.closes += 1
                    self.close(min(local, node.bound))
                    continue
            self._expand(node)
        return Status.OPTIMAL

    def _expand(self, node: Node) -> None:
        relax, primal = self.relax, self.primal
        lo, up = node.lows, node.ups
        i, a, cut = self._choice(node.joint, lo, up)
        # optimality-based bound tightening: cut away the profiles that score below the incumbent
        # (not the pruning level: the cut-away part's bound is then the incumbent's value, which
        # keeps the reported upper bound as tight as the search made it)
        level = primal.best_value
        tight = relax.tighten(self.lp, lo, up, level)
        if tight.changed:
            self.close(level)  # every profile cut away scores below the incumbent
            self.tightened += 1
            if tight.empty:
                return
            lo, up = tight.lows, tight.ups
            i, a, cut = self._choice(node.joint, lo, up)
        for side in (0, 1):
            clo = [x.copy() for x in lo]
            cup = [x.copy() for x in up]
            if side == 0:
                cup[i][a] = cut
            else:
                clo[i][a] = cut
            if not propagate(clo, cup, relax.orders):
                continue  # the box misses the (restricted) simplex: no strategy lies there
            local = self.local.bound(primal.best, clo, cup)
            if local <= self.prune_level():
                self.local.closes += 1
                self.close(min(local, node.bound))
                continue
            res = self.evaluate(clo, cup, node.hint, self.prune_level())
            self.nodes += 1
            if res is None:
                # keep the parent's (valid) bound; the child is split again later
                self.push(node.bound, clo, cup, node.joint, node.hint)
                continue
            cb = min(res.bound, node.bound, local)
            if res.joint is None:  # bounded below the incumbent by the parent's multipliers
                self.close(cb)
                continue
            if self.nodes % _PRIMAL_EVERY == 0:
                self._primal_heuristic(res.joint, clo, cup, cb)
            self.push(cb, clo, cup, res.joint, res.hint, local_stamp=self.local.stamp(primal.best))

    def _choice(self, joint: NDArray[np.float64], lo: Box, up: Box) -> tuple[int, int, float]:
        """Where to split: around the incumbent when the box holds it and the local bound closes a
        window about it (cut at the window's edge on the coordinate reaching farthest beyond it, so
        that the box left around the incumbent shrinks to the window instead of the incumbent
        becoming a corner of ever more boxes), else :func:`branching_choice`."""
        best = self.primal.best
        if best is not None:
            r = self.local.window(best, self.prune_level())
            if r > 0:
                cut = _window_cut(best, lo, up, r)
                if cut is not None:
                    return cut
        return branching_choice(self.relax, joint, lo, up, best)

    def _primal_heuristic(self, joint: NDArray[np.float64], lows: Box, ups: Box, bound: float) -> None:
        """The relaxation's marginals with the last member's exact best response, then local search
        when they come close to the box's bound (the incumbent is usually found early, the LPs cost
        time, so this runs every ``_PRIMAL_EVERY``-th node only)."""
        primal, T = self.primal, self.relax.T
        _, cm = joint_marginals(joint, self.relax.dims)
        cand = [np.clip(x, l_, u_) for x, l_, u_ in zip(cm, lows, ups, strict=True)]
        cand = [x / x.sum() if x.sum() > 0 else np.full(x.size, 1.0 / x.size) for x in cand]
        cand[-1] = primal.best_response(cand, T - 1)
        v0 = primal.value(cand)
        if bound - v0 <= 4 * self.target or self.nodes % 32 == 0:
            before = primal.best_value
            primal.local_search(cand, rounds=10)
            if primal.best is not None and primal.best_value > before + self.target:
                primal.polish(primal.best)


def _window_cut(centre: Sequence[NDArray[np.float64]], lo: Box, up: Box, r: float
                ) -> tuple[int, int, float] | None:
    """The cut at ``centre +- r`` on the coordinate whose edge reaches farthest beyond it, when the
    box holds ``centre``; None otherwise (or when every edge lies within the window)."""
    slack = 1e-12
    if any(bool(((c < l_ - slack) | (c > u_ + slack)).any()) for c, l_, u_ in zip(centre, lo, up, strict=True)):
        return None
    best = (0.0, 0, 0, 0.0)
    for i, (c, l_, u_) in enumerate(zip(centre, lo, up, strict=True)):
        above = u_ - (c + r)
        below = (c - r) - l_
        a = int(np.argmax(np.maximum(above, below)))
        reach = float(max(above[a], below[a]))
        if reach > best[0]:
            best = (reach, i, a, float(c[a] + r) if above[a] >= below[a] else float(c[a] - r))
    return None if best[0] <= 1e-9 else best[1:]


def branching_choice(relax: Relaxation, joint: NDArray[np.float64], lo: Sequence[NDArray[np.float64]],
                     up: Sequence[NDArray[np.float64]],
                     incumbent: Sequence[NDArray[np.float64]] | None) -> tuple[int, int, float]:
    """The member-action whose product constraint is most violated, and where to cut its edge.

    The cut is at the incumbent's coordinate when it lies inside the edge: the incumbent then
    becomes a vertex of the child boxes, where the McCormick envelopes are exact, so boxes around a
    sharp optimum are closed without shrinking them to the tolerance.  Otherwise the cut is at the
    relaxation's value, kept in the middle half of the edge.
    """
    T, dims = relax.T, relax.dims
    w, margs = joint_marginals(joint, dims)
    wt = w.reshape(dims)
    best = (-1.0, 0, 0, 0.5)
    for i in range(T):
        shape = [1] * T
        shape[i] = dims[i]
        prod = margs[i].reshape(shape) * (np.expand_dims(wt.sum(axis=i), i) if T > 1 else 1.0)
        axes = tuple(k for k in range(T) if k != i)
        viol = np.abs(wt - prod).sum(axis=axes) if axes else np.zeros(dims[i])
        width = up[i] - lo[i]
        score = viol * (0.1 + width)
        score[width <= 1e-9] = -1.0
        a = int(np.argmax(score))
        if score[a] > best[0]:
            best = (float(score[a]), i, a, float(margs[i][a]))
    _, i, a, xv = best
    if best[0] < 0:  # every edge is tiny: split the widest one
        _, i = max((float((up[k] - lo[k]).max()), k) for k in range(T))
        a = int(np.argmax(up[i] - lo[i]))
        xv = 0.5 * (lo[i][a] + up[i][a])
    l_, u_ = float(lo[i][a]), float(up[i][a])
    if incumbent is not None:
        xi = float(incumbent[i][a])
        if l_ + 0.02 * (u_ - l_) < xi < u_ - 0.02 * (u_ - l_):
            return i, a, xi
    return i, a, min(max(xv, l_ + 0.25 * (u_ - l_)), u_ - 0.25 * (u_ - l_))
