"""The certified stage solves of one sweep, run serially, on local processes or on a Dask scheduler.

Within a certified sweep of :func:`~teamgames.decentralized.solve_decentralized` the states' stage
problems are independent once the sweep's point ``V`` is fixed.  Each solve is described by a
:class:`StageJob` (the normalized payoffs, the tolerance, the warm start, the node limit and the seed
of its random starts) and answered by :func:`solve_stage_job`, a function of the job alone: its
random starts come from a generator seeded by the job's own ``seed`` (the solve's seed, the sweep and
the state), never from a generator shared across stages, and with BLAS on one thread (the
thread count changes the rounding of its sums).  The store of certificates is read and
written by the parent process only, in state order (:class:`~.store.StageCache`), so a run on
workers gives the same values, bounds, strategies, statuses and node counts as the serial run.

A :class:`StagePool` is opened by one solve and closed at its end: local processes (joblib's
loky, ``n_jobs``) or a Dask distributed scheduler (``scheduler``, an address checked and connected
with the bounds of :mod:`teamgames.workers`).  Batches of fewer than :attr:`Workers.min_batch`
solves run in the parent: starting and feeding workers costs more than a few small stages, and
an uncertified sweep goes to the workers only with at least :attr:`Workers.min_improve` states
(measured on pursuit 5 x 5, 989 classes: a sweep's batched improvement took about 0.25 s in
one process and 0.38 s on two workers, its strategies, Fractions, pickled back and forth).  The certified
jobs of a sweep are sent in many small chunks (a few stages cost most of a sweep, and many
chunks spread them over the workers), and :func:`start_workers` starts the processes in the
background while the parent does serial work (the lumping search).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence, TypeVar

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError, ParameterError, SolverError
from ..options import check_count, check_positive
from ..results import Status
from ..workers import check_connect_timeout, check_jobs, check_scheduler_address, connect_scheduler
from .duplicates import merge_duplicates
from .lp import EPS
from .primal import ExactStrategies, adversary_mix, improve_stage
from .stage import solve_stage_decentralized

__all__ = ["Workers", "StageJob", "StageAnswer", "ImproveJob", "ImproveAnswer", "ImproveBlockJob", "StagePool",
           "solve_stage_job", "solve_stage_jobs", "improve_stage_jobs", "improve_block_jobs",
           "correlated_upper_bounds", "one_blas_thread", "start_workers"]

#: threadpoolctl's controller and the number of imported modules when it scanned the libraries.
_BLAS: list[Any] = []

_Job = TypeVar("_Job")
_Answer = TypeVar("_Answer")


def one_blas_thread() -> Any:
    """A context manager holding BLAS to one thread (threadpoolctl).

    Scanning the loaded libraries costs about 10 ms, more than a sweep's improvement step on a
    small game, so the controller is kept and scanned again only when modules were imported since
    (a library loaded later, e.g. by SciPy's optimizer, is then limited as well).
    """
    import sys

    from threadpoolctl import ThreadpoolController

    if _BLAS and _BLAS[0] == len(sys.modules):
        return _BLAS[1].limit(limits=1, user_api="blas")
    controller = ThreadpoolController()
    limit = controller.limit(limits=1, user_api="blas")
    _BLAS[:] = [len(sys.modules), controller]  # counted after the scan's own imports
    return limit


@dataclass(frozen=True)
class Workers:
    """Where the certified stage solves of a sweep run.

    Attributes
    ----------
    n_jobs
        Local worker processes (``1``: serially in this process; ``-1``: every core); at most
        :func:`teamgames.workers.max_jobs`.  Ignored with ``scheduler``.
    scheduler
        A Dask distributed scheduler address ``PROTOCOL://HOST:PORT``, or None.
    connect_timeout
        Seconds to connect to ``scheduler`` and get its first answer.
    min_batch
        Fewer solves than this in one sweep run in this process.
    min_improve
        An uncertified sweep of fewer states than this runs in this process.
    """

    n_jobs: int = 1
    scheduler: str | None = None
    connect_timeout: float = 10.0
    min_batch: int = 16
    min_improve: int = 4096

    def __post_init__(self) -> None:
        if self.scheduler is None:
            try:
                check_jobs(self.n_jobs)
            except FormatError as exc:  # the same check as sweep --jobs, named as the solver's option
                raise ParameterError(f"n_{exc}") from None
        else:
            check_scheduler_address(self.scheduler)
        check_positive(self.connect_timeout, "connect_timeout")
        try:
            check_connect_timeout(self.connect_timeout)  # (0, MAX_CONNECT_TIMEOUT], before any work
        except FormatError as exc:  # a solver option: refused as the options contract refuses
            raise ParameterError(str(exc)) from None
        check_count(self.min_batch, "min_batch")
        check_count(self.min_improve, "min_improve")

    @property
    def serial(self) -> bool:
        """True when every solve runs in this process."""
        return self.scheduler is None and self.n_jobs == 1


@dataclass(frozen=True, eq=False)
class StageJob:
    """One normalized stage solve: everything its answer depends on.

    Attributes
    ----------
    normalized
        Payoffs in ``[0, 1]``, shape ``(J, B)`` over flat joint team actions.
    dims
        The members' action counts.
    tol
        Absolute tolerance on the normalized payoffs.
    incumbent
        The warm start, one strategy per member.
    max_nodes
        The node limit (None for none).
    deadline
        Opt-in: the wall-clock time (``time.time()``) at which the solve stops with the interval
        reached (None: the answer does not depend on the clock).
    seed
        Seeds the random starts (``numpy.random.default_rng(seed)``).
    """

    normalized: NDArray[np.float64]
    dims: tuple[int, ...]
    tol: float
    incumbent: tuple[NDArray[np.float64], ...]
    max_nodes: int | None
    deadline: float | None
    seed: tuple[int, ...]


@dataclass(frozen=True, eq=False)
class StageAnswer:
    """A certified normalized stage: ``val(Qn) <= upper``, the exact strategies, the work done."""

    upper: float
    gap: float
    strategies: ExactStrategies
    status: Status
    nodes: int


def solve_stage_job(job: StageJob) -> StageAnswer:
    """Solve one job with :func:`~teamgames.decentralized.solve_stage_decentralized`.

    A job that starts past its (opt-in) deadline is answered without a search: the correlated
    bound (:func:`_correlated_answer`) and the incumbent.  Duplicate actions are merged first
    (:mod:`.duplicates`: the same value, and no continuum of optimal splits to close around).
    """
    if job.deadline is not None and time.time() >= job.deadline:
        return _correlated_answer(job)
    limit = None if job.deadline is None else max(job.deadline - time.time(), 1e-3)
    merged = merge_duplicates(job.normalized, job.dims)
    stage, dims, inc = ((job.normalized, job.dims, job.incumbent) if merged is None else
                        (merged.stage, merged.dims, merged.reduce(job.incumbent)))
    sol = solve_stage_decentralized(stage, dims, tol=job.tol, time_limit=limit,
                                    max_nodes=job.max_nodes, incumbent=list(inc),
                                    rng=np.random.default_rng(list(job.seed)))
    if sol.exact_strategies is None:  # pragma: no cover - always set by the stage solver
        raise SolverError("decentralized stage: no exact strategies returned")
    xs = sol.exact_strategies if merged is None else merged.expand(sol.exact_strategies, job.dims)
    return StageAnswer(sol.upper, max(sol.gap, 0.0), xs, Status(sol.status), int(sol.nodes))


def correlated_upper_bounds(Q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Proven upper bounds on ``val_dec(Q[s])`` for stages ``Q`` of shape ``(S, J, B)``: the correlated bound.

    Product play is one correlated play, so ``val_dec(Q) <= val_cor(Q)``, and for any adversary mix
    ``y`` the correlated value is at most the team's best reply ``max_j (Q y)_j``; ``y`` is
    :func:`adversary_mix_estimates`'s.  The float product is within ``(B + 2) eps max|Q|`` of the
    exact one and the normalized ``y`` sums to one within ``B eps``, so the margin below makes
    each bound hold for the exact distribution ``y``.  The bound never exceeds ``max Q``.
    """
    from ..matrix_game import adversary_mix_estimates

    y = adversary_mix_estimates(Q)
    B = Q.shape[2]
    scale = np.maximum(np.abs(Q).max(axis=(1, 2)), 1e-300)
    upper = np.einsum("sjb,sb->sj", Q, y).max(axis=1) + 4 * (2 * B + 4) * EPS * scale
    return np.minimum(upper, Q.max(axis=(1, 2)))


def _correlated_answer(job: StageJob) -> StageAnswer:
    """The incumbent and the correlated stage bound (:func:`correlated_upper_bounds`), no search."""
    from .payoff import exact_value
    from .primal import binary_distribution

    Qn = job.normalized
    upper = float(correlated_upper_bounds(Qn[None])[0])
    xs = tuple(binary_distribution(x) for x in job.incumbent)
    lower = float(exact_value(Qn.reshape(*job.dims, Qn.shape[1]), xs))
    upper = max(upper, lower)
    return StageAnswer(upper, max(upper - lower, 0.0), xs, Status.TIME_LIMIT, 0)


def solve_stage_jobs(jobs: Sequence[StageJob]) -> list[StageAnswer]:
    """Solve a chunk of jobs in order (one call per worker task), BLAS on one thread.

    OpenBLAS splits a product differently across threads, and the split changes the last bits of
    its sums; the parent process and the workers (which joblib and Dask start with fewer BLAS
    threads) therefore solve every stage with one BLAS thread, so that their answers agree bit for
    bit (on machines with the same CPU kernels).
    """
    with one_blas_thread():
        return [solve_stage_job(job) for job in jobs]


@dataclass(frozen=True, eq=False)
class ImproveJob:
    """One stage of an uncertified sweep: improve ``incumbent`` on ``stage`` (shape ``(m_1, .., m_T, B)``).

    ``mix`` asks for the adversary's stage mix at the improved strategies as well (Newton points);
    ``exact`` for strategies with small denominators, chosen by their exact value (rational games,
    whose policies are evaluated in rationals), else the floats' own binary values.  Past the
    opt-in ``deadline`` (``time.time()``) the incumbent is kept as it is (an improvement step
    only needs not to lose value).
    """

    stage: NDArray[np.float64]
    incumbent: tuple[NDArray[np.float64], ...]
    tol: float
    mix: bool
    exact: bool = True
    deadline: float | None = None


@dataclass(frozen=True, eq=False)
class ImproveAnswer:
    """The improved exact strategies and, when asked, the adversary's mix against them."""

    strategies: ExactStrategies
    mix: NDArray[np.float64] | None


def improve_stage_jobs(jobs: Sequence[ImproveJob]) -> list[ImproveAnswer]:
    """:func:`~.primal.improve_stage` (and :func:`~.primal.adversary_mix`) of each job, BLAS on one thread."""
    from ..exact import rationalize_distribution
    from .primal import binary_distribution

    out = []
    with one_blas_thread():
        for job in jobs:
            if job.deadline is not None and time.time() >= job.deadline:
                keep = (tuple(tuple(rationalize_distribution(x)) for x in job.incumbent) if job.exact
                        else tuple(binary_distribution(x) for x in job.incumbent))
                out.append(ImproveAnswer(keep, None))
                continue
            xs = improve_stage(job.stage, list(job.incumbent), job.tol, exact=job.exact)
            y = adversary_mix(job.stage, [np.array([float(p) for p in x]) for x in xs]) if job.mix else None
            out.append(ImproveAnswer(xs, y))
    return out


@dataclass(frozen=True, eq=False)
class ImproveBlockJob:
    """A block of states of an uncertified sweep, improved at once (:func:`~.improve.improve_batch`).

    ``stages`` has shape ``(n, m_1, .., m_T, B)``, ``incumbents`` one ``(n, m_i)`` array per
    member; ``exact`` asks for small-denominator strategies chosen by their exact value (rational
    games), else the floats' own binary values; ``tol`` is the tolerance of that choice and of
    the improvement's own search (payoff units).
    """

    stages: NDArray[np.float64]
    incumbents: tuple[NDArray[np.float64], ...]
    tol: float
    mix: bool
    exact: bool


def improve_block_jobs(jobs: Sequence[ImproveBlockJob]) -> list[tuple[ImproveAnswer, ...]]:
    """Per block, its states' exact strategies and (when asked) the adversary's mixes, in order."""
    from .improve import improve_batch
    from .primal import binary_distribution, exact_strategies

    out = []
    with one_blas_thread():
        for job in jobs:
            res = improve_batch(job.stages, job.incumbents, mixes=job.mix, tol=job.tol)
            block = []
            for s in range(job.stages.shape[0]):
                xs = [x[s] for x in res.strategies]
                exact = (exact_strategies(job.stages[s], xs, 10**6, job.tol)[0] if job.exact
                         else tuple(binary_distribution(x) for x in xs))
                block.append(ImproveAnswer(exact, res.mixes[s] if job.mix else None))
            out.append(tuple(block))
    return out


class StagePool:
    """The workers of one solve; :meth:`map` answers jobs in their order.  A context manager.

    The Dask client (when ``workers.scheduler`` is set) is connected on entry, so a bad or silent
    scheduler is refused before any work, and closed on exit.
    """

    def __init__(self, workers: Workers) -> None:
        self.workers = workers
        self._client: Any = None
        self._parallel: Any = None
        self.dispatched = 0

    def __enter__(self) -> StagePool:
        if self.workers.scheduler is not None:
            self._client = connect_scheduler(self.workers.scheduler, self.workers.connect_timeout)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._parallel is not None:
            self._parallel.__exit__(None, None, None)
            self._parallel = None
        if self._client is not None:
            self._client.close()
            self._client = None

    @property
    def backend(self) -> str:
        """``"serial"``, ``"processes"`` or ``"dask"``."""
        if self.workers.scheduler is not None:
            return "dask"
        return "serial" if self.workers.serial else "processes"

    def map(self, jobs: Sequence[StageJob]) -> list[StageAnswer]:
        """The answers of certified stage ``jobs``, in order (:func:`solve_stage_jobs`), in chunks
        of a few stages each: a sweep's cost is mostly a few hard stages, which many small chunks
        spread over the workers."""
        return self.run(solve_stage_jobs, jobs, per_worker=16)

    def run(self, fn: Callable[[Sequence[_Job]], list[_Answer]], jobs: Sequence[_Job], *,
            units: int | None = None, minimum: int | None = None, per_worker: int = 4) -> list[_Answer]:
        """``fn`` over chunks of ``jobs``, answers in the jobs' order; here when the batch has fewer
        than ``minimum`` (default :attr:`Workers.min_batch`) units of work (``units``, default: one
        per job; a job that is a block of states counts its states).  At most ``per_worker``
        chunks per worker, job ``k`` in chunk ``k mod n``."""
        least = self.workers.min_batch if minimum is None else minimum
        if self.workers.serial or (len(jobs) if units is None else units) < least:
            return fn(jobs)
        self.dispatched += len(jobs)
        if self._client is not None:
            n_workers = max(1, len(self._client.scheduler_info().get("workers", {})))
            chunks = _chunks(jobs, n_workers * per_worker)
            futures = self._client.map(fn, chunks, pure=False)
            parts = self._client.gather(futures)
        else:
            from joblib import Parallel, cpu_count, delayed

            n_workers = cpu_count() if self.workers.n_jobs == -1 else self.workers.n_jobs
            if self._parallel is None:  # kept open for the solve: the workers are started once
                self._parallel = Parallel(n_jobs=self.workers.n_jobs, backend="loky").__enter__()
            chunks = _chunks(jobs, n_workers * per_worker)
            parts = self._parallel(delayed(fn)(c) for c in chunks)
        # chunk i holds jobs i, i + n, i + 2n, ...: put the answers back in the jobs' order
        out: list[_Answer | None] = [None] * len(jobs)
        n = len(chunks)
        for i, part in enumerate(parts):
            for k, answer in enumerate(part):
                out[i + k * n] = answer
        if any(a is None for a in out):  # pragma: no cover - a backend that lost a result
            raise SolverError("decentralized stage: a worker returned fewer answers than jobs")
        return [a for a in out if a is not None]


def _chunks(jobs: Sequence[_Job], n: int) -> list[list[_Job]]:
    """``jobs`` in at most ``n`` chunks, job ``k`` in chunk ``k mod n`` (neighbours apart)."""
    n = max(1, min(len(jobs), n))
    return [list(jobs[i::n]) for i in range(n)]


def _ready() -> int:
    """A worker's first task: its process started and this module (and the solvers) imported."""
    import os

    return os.getpid()


def start_workers(workers: Workers, states: int) -> threading.Thread | None:
    """Start the local worker processes of ``workers`` in a background thread for a game of
    ``states`` states (None: nothing started, also when ``states < workers.min_improve``, a game
    whose sweeps may not need the workers at all).

    joblib's loky executor is reused by every ``Parallel`` of the same size, so the processes a
    :class:`StagePool` opened later uses are these, already running with the solver imported.
    The thread only starts processes: a failure there is left to the pool's own first call,
    which raises it.  Join the thread before the pool is used.
    """
    if workers.scheduler is not None or workers.serial or states < workers.min_improve:
        return None

    def warm() -> None:
        from joblib import Parallel, cpu_count, delayed

        n = cpu_count() if workers.n_jobs == -1 else workers.n_jobs
        try:
            with Parallel(n_jobs=workers.n_jobs, backend="loky") as parallel:
                parallel(delayed(_ready)() for _ in range(n))
        except Exception:  # noqa: BLE001 - the pool's own first call raises the same failure
            return

    thread = threading.Thread(target=warm, name="teamgames-start-workers", daemon=True)
    thread.start()
    return thread
