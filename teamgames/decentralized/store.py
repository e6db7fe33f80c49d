"""Stage certificates reused up to an affine change of payoffs or a small move, in a store that a
solve owns or receives.

``val(alpha Q + beta) = alpha val(Q) + beta`` for ``alpha > 0``, so a stage is normalized to
``Qn = round((Q - min Q) / (max Q - min Q), 10)`` and its certificate (an upper bound on ``val(Qn)``
and exact strategies) is kept in a :class:`StageStore`, keyed by the exact bytes of ``Qn``.
:class:`StageCache` maps it back: the upper bound adds ``max |Q - (alpha Qn + beta)|`` (``val`` is
1-Lipschitz in the sup norm) and a rounding margin; the lower bound is always the exact value of the
strategies on ``Q`` itself.  A reused entry is therefore exactly as sound as a fresh solve.

**Moved stages.**  ``val`` is monotone and commutes with adding a constant, so for any two stages of
the same shape ``val(Q') <= val(Q + max(Q' - Q)) = val(Q) + max(Q' - Q)``.  The cache keeps, per
position of the batch (the state, in a stochastic solve), the last stage ``Q`` it certified and
that certificate's upper bound ``U >= val(Q)``; at the next batch ``U' = U + max(Q' - Q)`` (plus the
rounding of the float difference and sum) is an upper bound on ``val(Q')``.  When the strategies
handed in for that position (the current policy's, :meth:`StageCache.solve_all`'s ``current``)
score within the stage's tolerance of ``U'`` on ``Q'`` itself (exact rational evaluation), the
pair ``(U', current)`` is the position's certificate and no solve is made: the same interval a
solve would be asked for, derived from a bound proven earlier.  Late in a stochastic solve the
point ``V`` of consecutive certified sweeps moves little, and most stages are answered so.

A store is an ordinary object: :func:`~teamgames.decentralized.solve_decentralized` makes a fresh
one unless it is handed one (e.g. to share stage solves across the discounts of one family).
"""

from __future__ import annotations

import functools
import math
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .._rng import RngLike
from ..numerics import float_down
from ..results import Status
from .interval import interval_upper_bounds
from .lp import EPS
from .parallel import StageJob, StagePool, correlated_upper_bounds, solve_stage_jobs
from .payoff import exact_value, payoff_vector
from .primal import ExactStrategies

__all__ = ["StoreEntry", "StageStore", "StageOutcome", "StageCache", "OutOfTime"]

StoreKey = tuple[tuple[int, ...], bytes]


@dataclass(frozen=True, eq=False)
class StoreEntry:
    """One normalized stage's certificate.

    Attributes
    ----------
    upper
        A proven upper bound on ``val(Qn)``.
    gap
        The gap the solve reached on ``Qn``.
    strategies
        Exact strategies (re-evaluated exactly on every use).
    status
        The solve's :class:`~teamgames.results.Status`.
    owner
        The :class:`StageCache` that made it: an entry that did not reach its tolerance is reused
        only by its owner.
    """

    upper: float
    gap: float
    strategies: ExactStrategies
    status: Status
    owner: object


class StageStore:
    """A bounded store of normalized stage certificates (least recently used dropped; thread-safe)."""

    def __init__(self, max_entries: int = 1024) -> None:
        self.max_entries = max_entries
        self._data: OrderedDict[StoreKey, StoreEntry] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: StoreKey) -> StoreEntry | None:
        """The entry of ``key``, or None."""
        with self._lock:
            hit = self._data.get(key)
            if hit is not None:
                self._data.move_to_end(key)
            return hit

    def put(self, key: StoreKey, entry: StoreEntry) -> None:
        """Store ``entry`` under ``key``, dropping the least recently used beyond ``max_entries``."""
        with self._lock:
            self._data[key] = entry
            self._data.move_to_end(key)
            while len(self._data) > self.max_entries:
                self._data.popitem(last=False)

    def __len__(self) -> int:
        return len(self._data)


@dataclass(frozen=True, eq=False)
class StageOutcome:
    """A certified stage of the stochastic solver: ``lower <= val(Q) <= upper``.

    Its role: one state's stage in a certified sweep of the decentralized policy iteration, answered
    by a solve or by a stored certificate moved to it (one stage solved on its own is a
    :class:`~teamgames.results.StageSolution`).

    ``upper`` is proven; ``exact_lower`` (the exact value of ``strategies`` on the stage ``Qt``) and
    ``lower`` (it rounded down) are evaluated in rationals when first read: the stochastic solver
    needs only ``upper`` and the strategies (its lower bound is the evaluated policy).
    """

    upper: float
    strategies: ExactStrategies
    status: Status
    Qt: NDArray[np.float64]

    @functools.cached_property
    def exact_lower(self) -> Fraction:
        """``min_b g_b(strategies)`` on ``Qt``, exactly."""
        return exact_value(self.Qt, self.strategies)

    @functools.cached_property
    def lower(self) -> float:
        """:attr:`exact_lower` rounded down."""
        return float_down(self.exact_lower)


class OutOfTime(Exception):
    """Raised inside the outer loop when the time limit is reached before a stage solve."""


class StageCache:
    """Stage solves of one stochastic solve, through a :class:`StageStore`, up to affine maps.

    The store is read and written here, in the parent process and in state order; the solves
    themselves (:class:`~.parallel.StageJob`) are functions of their inputs, seeded by
    ``(seed, batch, state)``, and may run on workers (:class:`~.parallel.StagePool`) with the same
    answers as in this process.

    Attributes
    ----------
    hits, solves, nodes
        Stages answered by the store (or by a solve of the same batch), stages solved, and their
        branch-and-bound nodes.
    moved, correlated, intervals
        Stages answered by the certificate of the stage last certified at their position, moved,
        by the correlated bound, and by the batched interval bisection (see the module docstring).
    seed
        The integer from which every stage solve's random starts are seeded.
    """

    def __init__(self, dims: tuple[int, ...], rng: RngLike, store: StageStore,
                 pool: StagePool | None = None) -> None:
        self.dims = dims
        self.seed = _seed_of(rng)
        self.store = store
        self.pool = pool
        self.hits = 0
        self.solves = 0
        self.nodes = 0
        self.batches = 0
        self.moved = 0
        self.correlated = 0
        self.intervals = 0
        # per batch position: the last stage certified there and its proven upper bound
        self._last: list[tuple[NDArray[np.float64], float]] = []

    def solve(self, Q: NDArray[np.float64], *, tol: float, incumbent: Sequence[NDArray[np.float64]],
              deadline: float, repeat_tol: float, max_nodes: int | None = None) -> StageOutcome:
        """The certified stage ``Q`` (shape ``(J, B)``): :meth:`solve_all` of one stage."""
        return self.solve_all([Q], tol=tol, incumbents=[incumbent], deadline=deadline,
                              repeat_tol=repeat_tol, max_nodes=max_nodes)[0]

    def solve_all(self, Qs: Sequence[NDArray[np.float64]], *, tol: float,
                  incumbents: Sequence[Sequence[NDArray[np.float64]]], deadline: float,
                  repeat_tol: float, max_nodes: int | None = None,
                  current: Sequence[ExactStrategies] | None = None,
                  floors: Sequence[float] | None = None) -> list[StageOutcome]:
        """The certified stages ``Qs`` (each of shape ``(J, B)``) to absolute tolerance ``tol``.

        Stages are solved at the normalized tolerance ``min(tol / alpha, repeat_tol)``, where
        ``repeat_tol`` is the tightest any stage of the sweep can ask for, so that a structure
        repeated across states and sweeps is solved once; stages of the batch with the same
        normalized payoffs are solved once, at the tightest tolerance any of them needs, warm
        started at the first one's incumbent.  With ``current`` (exact strategies per stage), a
        stage whose moved certificate already meets its tolerance with those strategies is not
        solved (module docstring).  With ``floors`` (payoff units, per stage) no stage is asked for
        a gap below its floor (:func:`.stage_tolerance.floored_tolerances`).  Raises
        :class:`OutOfTime` when solves are needed after the deadline.
        """
        self.batches += 1
        fl = [0.0] * len(Qs) if floors is None else [float(f) for f in floors]
        stages = [self._normalize(Q, tol, repeat_tol, f) for Q, f in zip(Qs, fl, strict=True)]
        values = (None if current is None else  # the current strategies' float values, once
                  [_payoff_float(st.Qt, current[s]) if st.key is not None else math.nan
                   for s, st in enumerate(stages)])
        moved = self._moved(Qs, stages, current, values)
        moved.update(self._correlated(Qs, stages, current, values, moved))
        moved.update(self._intervals(stages, current, values, moved))
        # the store is consulted in state order; misses are grouped by key (first state first)
        groups: dict[StoreKey, list[int]] = {}
        found: dict[StoreKey, StoreEntry | None] = {}
        answered: dict[int, tuple[float, ExactStrategies, Status]] = {}
        for s, st in enumerate(stages):
            if st.key is None or s in moved:
                continue
            if st.key in groups:
                groups[st.key].append(s)
                continue
            hit = self.store.get(st.key)
            if hit is not None and (hit.gap <= st.need or (hit.status != Status.OPTIMAL and hit.owner is self)):
                self.hits += 1
                answered[s] = (hit.upper, hit.strategies, hit.status)
            else:
                groups[st.key], found[st.key] = [s], hit
        if groups:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                raise OutOfTime
            jobs = [StageJob(stages[g[0]].normalized, self.dims, min(stages[s].need for s in g),
                             tuple(np.asarray(x, dtype=np.float64) for x in incumbents[g[0]]),
                             max_nodes, None if math.isinf(deadline) else time.time() + remaining,
                             (self.seed, self.batches, g[0]))
                    for g in groups.values()]
            answers = self.pool.map(jobs) if self.pool is not None else solve_stage_jobs(jobs)
            for (key, members), ans in zip(groups.items(), answers, strict=True):
                self.solves += 1
                self.hits += len(members) - 1
                self.nodes += ans.nodes
                hit = found[key]
                if hit is None or ans.gap <= hit.gap or ans.status == Status.OPTIMAL:
                    self.store.put(key, StoreEntry(ans.upper, ans.gap, ans.strategies, ans.status, self))
                for s in members:
                    answered[s] = (ans.upper, ans.strategies, ans.status)
        out = [moved[s] if s in moved else self._outcome(st, answered.get(s)) for s, st in enumerate(stages)]
        self._last = [(np.array(Q, dtype=np.float64), o.upper) for Q, o in zip(Qs, out, strict=True)]
        return out

    def _correlated(self, Qs: Sequence[NDArray[np.float64]], stages: Sequence[_Normalized],
                    current: Sequence[ExactStrategies] | None, values: list[float] | None,
                    skip: dict[int, StageOutcome]) -> dict[int, StageOutcome]:
        """The positions whose correlated bound the current strategies meet, with their outcomes."""
        todo = [s for s, st in enumerate(stages) if st.key is not None and s not in skip]
        if current is None or values is None or not todo:
            return {}
        bounds = correlated_upper_bounds(np.stack([np.asarray(Qs[s], dtype=np.float64) for s in todo]))
        out = {s: o for s, upper in zip(todo, bounds.tolist(), strict=True)
               if (o := _accept(stages[s], upper, current[s], values[s])) is not None}
        self.correlated += len(out)
        return out

    def _intervals(self, stages: Sequence[_Normalized], current: Sequence[ExactStrategies] | None,
                   values: list[float] | None, skip: dict[int, StageOutcome]) -> dict[int, StageOutcome]:
        """The positions certified by the batched interval bisection (a team of two, one with two actions)."""
        todo = [s for s, st in enumerate(stages) if st.key is not None and s not in skip]
        if current is None or values is None or not todo or len(self.dims) != 2 or 2 not in self.dims:
            return {}
        Qt = np.stack([stages[s].Qt for s in todo])
        level = np.array([values[s] + 0.5 * stages[s].alpha * stages[s].need for s in todo])
        upper, closed = interval_upper_bounds(Qt, list(self.dims).index(2), level)
        out = {s: o for s, up, ok in zip(todo, upper.tolist(), closed.tolist(), strict=True)
               if ok and (o := _accept(stages[s], up, current[s], values[s])) is not None}
        self.intervals += len(out)
        return out

    def _moved(self, Qs: Sequence[NDArray[np.float64]], stages: Sequence[_Normalized],
               current: Sequence[ExactStrategies] | None, values: list[float] | None
               ) -> dict[int, StageOutcome]:
        """The positions answered by their moved certificate, with their outcomes."""
        if current is None or values is None or len(self._last) != len(Qs):
            return {}
        out: dict[int, StageOutcome] = {}
        for s, (Q, st) in enumerate(zip(Qs, stages, strict=True)):
            Q_old, U_old = self._last[s]
            if st.key is None or Q_old.shape != Q.shape:
                continue
            # U' >= U + max(Q' - Q): the float difference is within EPS (|Q'| + |Q|) of the true one
            shift = float((Q - Q_old).max()) + 2 * EPS * float((np.abs(Q) + np.abs(Q_old)).max())
            upper = U_old + shift
            upper += 4 * EPS * (abs(U_old) + abs(shift) + abs(upper))
            upper = min(upper, float(Q.max()))  # never looser than the trivial bound max Q
            accepted = _accept(st, upper, current[s], values[s])
            if accepted is not None:
                out[s] = accepted
        self.moved += len(out)
        return out

    def _normalize(self, Q: NDArray[np.float64], tol: float, repeat_tol: float, floor: float = 0.0
                   ) -> _Normalized:
        Qt = Q.reshape(*self.dims, Q.shape[-1])
        beta = float(Q.min())
        alpha = float(Q.max()) - beta
        scale = float(np.abs(Q).max()) + 1e-300
        if alpha <= 1e-14 * max(1.0, scale):
            return _Normalized(Qt, alpha, beta, 0.0, Q, None, 0.0)
        Qn = np.round((Q - beta) / alpha, 10)
        err = float(np.abs(Q - (alpha * Qn + beta)).max()) + 8 * EPS * (scale + alpha)
        return _Normalized(Qt, alpha, beta, err, Qn, (self.dims, Qn.tobytes()),
                           max(min(tol / alpha, repeat_tol), floor / alpha, 1e-11))

    def _outcome(self, st: _Normalized, answer: tuple[float, ExactStrategies, Status] | None) -> StageOutcome:
        """Map a normalized certificate back onto the stage (a constant stage needs none)."""
        if answer is None:  # a constant stage: uniform play attains its value
            xs = tuple(tuple([Fraction(1, m)] * m) for m in self.dims)
            return StageOutcome(float(st.Qt.max()), xs, Status.OPTIMAL, st.Qt)
        upper_n, xs, status = answer
        upper = st.alpha * upper_n + st.beta + st.err
        upper += 4 * EPS * (abs(st.alpha * upper_n) + abs(st.beta) + abs(upper))
        return StageOutcome(upper, xs, status, st.Qt)


@dataclass(frozen=True, eq=False)
class _Normalized:
    """A stage ``Q = alpha Qn + beta + (an error of at most err)``, its store key and tolerance."""

    Qt: NDArray[np.float64]
    alpha: float
    beta: float
    err: float
    normalized: NDArray[np.float64]
    key: StoreKey | None  # None: a constant stage
    need: float


def _payoff_float(Qt: NDArray[np.float64], xs: ExactStrategies) -> float:
    """``min_b g_b(xs)`` in floats."""
    return float(payoff_vector(Qt, [np.array([float(p) for p in x]) for x in xs]).min())


def _accept(st: _Normalized, upper: float, xs: ExactStrategies, value: float) -> StageOutcome | None:
    """``(upper, xs)`` as the stage's certificate when ``xs`` (of float value ``value``) scores within
    the stage's tolerance of the proven ``upper`` (less a bound on that value's rounding), else None."""
    J = int(np.prod(st.Qt.shape[:-1]))
    value -= 4 * (J + 2) * EPS * float(np.abs(st.Qt).max())
    if upper - value > st.alpha * st.need:
        return None
    return StageOutcome(upper, tuple(xs), Status.OPTIMAL, st.Qt)


def _seed_of(rng: RngLike) -> int:
    """One integer seed: an int as it is, one draw from a Generator, fresh entropy for None."""
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(2**63))
    if rng is None:
        return int(np.random.SeedSequence().generate_state(1, np.uint64)[0]) >> 1
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return int(rng)
    raise TypeError(f"rng: expected a numpy Generator, a nonnegative int seed or None, got {rng!r}")
