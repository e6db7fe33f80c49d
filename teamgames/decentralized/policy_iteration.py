"""The stochastic game: policy iteration for the team over stationary product policies.

:func:`solve_decentralized` finds an optimal stationary product policy and certifies its value
(the derivation of the bounds is in :mod:`teamgames.decentralized`).  Cheap sweeps first: in every
state the current strategies are improved at ``Q_{V_k}``, every state at once (:mod:`.improve`:
alternating best responses on the batched simplex, and for a team of two with a two-action member
a search of the stage's global optimum); when that stalls, a certified sweep solves every
stage globally (:class:`.store.StageCache`), and its upper bounds ``U`` give ``V*(s) <= U(s) + gamma
delta / (1 - gamma)``, ``delta = max_s (U(s) - V(s))^+``.  A certified sweep that does not close
the gap is followed by cheap sweeps again (from its globally optimal strategies), then by another
certified sweep; the stages of that one have mostly moved little, and their previous certificates,
moved by ``max(Q' - Q)``, answer them without a solve (:class:`.store.StageCache`).

The steps (the sweeps themselves are :class:`.iteration.PolicyIteration`):

1. ``pi_0`` = uniform play; ``V_k`` = the certified worst-case value of ``pi_k``
   (:func:`teamgames.evaluate.worst_case_value`; exact rationals for exact games).
2. In every state solve ``max_x min_b sum_a prod_i x_i(a_i) Q_{V_k}(s, a, b)`` globally, warm
   started at ``pi_k(s)``; the strategies form ``pi_{k+1}``, the stage upper bounds ``U_k(s)``.
3. Certified bounds: ``V_{pi_best} <= E_dec(s) <= U_k(s) + gamma delta_k / (1 - gamma)`` with
   ``delta_k = max_s (U_k(s) - V_k(s))^+`` (derivation in :mod:`teamgames.decentralized`), the
   upper bound being the running minimum over sweeps.
4. Stop when every state's gap is at most ``tol + rtol * (reward range)``.

The entry point :func:`solve_decentralized` checks the options (:mod:`teamgames.options`), runs the
sweeps and assembles the result; on a game that surely ends it runs the backward pass of
:mod:`.acyclic` instead.

References
----------
.. [HK66] A. J. Hoffman and R. M. Karp, "On nonterminating stochastic games", Management Science
   12 (1966) 359-370.
"""

from __future__ import annotations

import math
import time
from fractions import Fraction
from typing import Any, Callable

import numpy as np

from .._rng import RngLike
from ..errors import ParameterError
from ..game import TeamGame
from ..numerics import float_down
from ..options import (
    DECENTRALIZED_MAX_ITER,
    DEFAULT_CONNECT_TIMEOUT,
    DEFAULT_RTOL,
    DEFAULT_TOL,
    check_optional_count,
    check_optional_flag,
    refuse_inapplicable,
)
from ..results import ProofStatus, SolveResult, Status
from .acyclic import DecentralizedOptions, solve_decentralized_acyclic
from .iteration import PolicyIteration
from .lp import EPS
from .lumping import find_lumping, lift_result
from .parallel import StagePool, Workers, one_blas_thread, start_workers
from .stage import DEFAULT_MAX_NODES
from .store import StageCache, StageStore

__all__ = ["solve_decentralized"]

def _check_options(game: TeamGame, *, tol: Any, rtol: Any, time_limit: Any, max_iter: Any, max_nodes: Any,
                   accelerate: Any, exact: Any, exact_arithmetic: Any) -> DecentralizedOptions:
    """Every option checked (:mod:`teamgames.options`), the sweeps' defaults filled in."""
    max_iter = check_optional_count(max_iter, "max_iter")
    accelerate = check_optional_flag(accelerate, "accelerate")
    return DecentralizedOptions.check(
        game, tol=tol, rtol=rtol, exact=exact, exact_arithmetic=exact_arithmetic, time_limit=time_limit,
        max_nodes=max_nodes, max_iter=DECENTRALIZED_MAX_ITER if max_iter is None else max_iter,
        accelerate=True if accelerate is None else accelerate)


def _workers(n_jobs: int, scheduler: str | None, connect_timeout: float | None,
             workers: Workers | None) -> Workers:
    """The one :class:`Workers` choice of the options (``workers`` or ``n_jobs``/``scheduler``)."""
    if workers is not None:
        if n_jobs != 1 or scheduler is not None or connect_timeout is not None:
            raise ParameterError("workers: give either workers or n_jobs/scheduler, not both")
        return workers
    if scheduler is None:
        refuse_inapplicable({"connect_timeout": connect_timeout}, "without a scheduler")
    return Workers(n_jobs=n_jobs, scheduler=scheduler,
                   connect_timeout=DEFAULT_CONNECT_TIMEOUT if connect_timeout is None else connect_timeout)


def solve_decentralized(
    game: TeamGame,
    *,
    tol: float = DEFAULT_TOL,
    rtol: float = DEFAULT_RTOL,
    time_limit: float | None = None,
    max_iter: int | None = None,
    max_nodes: int | None = DEFAULT_MAX_NODES,
    accelerate: bool | None = None,
    exact: bool = False,
    exact_arithmetic: bool | None = None,
    store: StageStore | None = None,
    rng: RngLike = 0,
    progress: Callable[..., None] | None = None,
    n_jobs: int = 1,
    scheduler: str | None = None,
    connect_timeout: float | None = None,
    workers: Workers | None = None,
    symmetry: bool | None = None,
) -> SolveResult:
    """The decentralized value ``E_dec`` of a team game and an optimal stationary product policy.

    Policy iteration for the team over stationary product policies (Hoffman & Karp 1966), each greedy
    step a certified global stage solve; steps and bounds: the module docstring.

    Parameters
    ----------
    game
        The game.  If it surely ends (``gamma = 1``), one backward pass in this process
        (:func:`~teamgames.decentralized.solve_decentralized_acyclic`), and the options of the sweeps,
        ``store``, ``symmetry`` and the workers (other than ``n_jobs=1``) are refused by name.
    tol
        Absolute bound on every state's certified gap ``upper - lower``, in reward units (default
        :data:`~teamgames.options.DEFAULT_TOL`).
    rtol
        Relative tolerance (default 0): the gap bound is ``tol + rtol * (reward range)``.
    time_limit
        Opt-in wall-clock seconds for the whole solve; at the limit the certified interval reached
        is returned with status ``"time_limit"``.
    max_iter
        The outer work limit: policy-iteration sweeps (default
        :data:`~teamgames.options.DECENTRALIZED_MAX_ITER`; status ``"iteration_limit"`` when
        exhausted, with the certified interval reached).
    max_nodes
        Branch-and-bound nodes per stage solve (default :data:`.stage.DEFAULT_MAX_NODES`, None: no
        limit); status ``"node_limit"`` if the last certified sweep had some (``info["node_limited"]``)
        and the gap is not met.  No stage is asked below its payoffs' rounding (:mod:`.stage_tolerance`).
    accelerate
        Stages at safeguarded Newton points (the pair of stage strategies' value; default True).
    exact
        Try to prove the exact rational value (``lower == upper`` in rationals; rational games only;
        never raises): it succeeds only when the floating-point upper bound meets the policy's exact
        value (``lower_exact`` either way); ``proof`` says how it went.
    exact_arithmetic
        Evaluate the policy's worst-case value in exact rationals (default: when the game is
        exact; True on a float game raises); the result's ``lower_exact``.
    store
        A :class:`~.store.StageStore` of stage certificates to read and extend (default: a new one).
    rng
        Seed of the stage solves' random starts (each stage's from it, the sweep and the state,
        :mod:`.parallel`): no answer depends on where or in which order it is solved.
    progress
        Optional callback ``progress(done, total, note)`` called after every state's stage solve.
    n_jobs
        Local worker processes (joblib's loky) for the certified stage solves of a sweep (``1``:
        in this process; ``-1``: every core); the result is that of the serial run.
    scheduler
        A Dask distributed scheduler address (``"tcp://host:8786"``) to run the stage solves on
        instead (``n_jobs`` is then ignored); same results.
    connect_timeout
        ``scheduler`` only: seconds to connect and get a first answer (default
        :data:`~teamgames.options.DEFAULT_CONNECT_TIMEOUT`; OSError after that).
    workers
        The same choice as one :class:`~.parallel.Workers` object (not with ``n_jobs``/``scheduler``).
    symmetry
        Solve the quotient by the symmetries found in the data (default True; :mod:`.lumping`), its
        policy lifted and evaluated on the game itself; ``info["lumping"]`` counts the classes.

    Returns
    -------
    SolveResult
        ``equilibrium="decentralized"``; ``team_policy`` a :class:`~teamgames.policy.ProductPolicy`
        whose worst-case value is ``lower`` (exactly ``lower_exact`` when evaluated in rationals);
        ``adversary_policy`` None (the upper bound comes from the stage relaxations).

    Raises
    ------
    ParameterError
        On an option out of range or that does not apply, or exact arithmetic asked of a float
        game (``scheduler``: :class:`~teamgames.errors.FormatError`).
    OSError
        If ``scheduler`` does not answer within ``connect_timeout``.
    SolverError
        If a stage relaxation fails at the root.

    Examples
    --------
    The two-state game of Proposition 1 with two actions and a team of two, ``gamma = 1/2``: per
    stage the agreement probability under uniform play is ``1/4``.

    >>> import teamgames as tg
    >>> res = solve_decentralized(tg.prop1(2, 3, "1/2"))    # gamma q^2 / (1 - (1 - q) gamma)^2
    >>> res.status, res.lower_exact, res.upper - res.lower <= 1e-8
    ('optimal', Fraction(2, 25), True)
    """
    if game.discount == 1:  # a game that surely ends: one backward pass in this process
        refuse_inapplicable({"max_iter": max_iter, "accelerate": accelerate, "store": store, "n_jobs":
                             None if n_jobs == 1 else n_jobs, "scheduler": scheduler, "connect_timeout":
                             connect_timeout, "workers": workers, "symmetry": symmetry},
                            "at gamma = 1 (one backward pass in this process)")
        return solve_decentralized_acyclic(game, tol=tol, rtol=rtol, exact=exact, exact_arithmetic=exact_arithmetic,
                                           time_limit=time_limit, max_nodes=max_nodes, rng=rng, progress=progress)
    t0 = time.perf_counter()
    pool_workers = _workers(n_jobs, scheduler, connect_timeout, workers)
    opts = _check_options(game, tol=tol, rtol=rtol, time_limit=time_limit, max_iter=max_iter,
                          max_nodes=max_nodes, accelerate=accelerate, exact=exact,
                          exact_arithmetic=exact_arithmetic)
    lumped = (None if check_optional_flag(symmetry, "symmetry") is False else
              _solve_lumped(game, opts, t0, store=store, rng=rng, progress=progress, workers=pool_workers))
    return lumped or _assemble(game, opts, *_iterate(game, opts, pool_workers, store, rng, progress, t0), t0)


def _solve_lumped(game: TeamGame, opts: DecentralizedOptions, t0: float, **options: Any) -> SolveResult | None:
    """The solve of the game's quotient by its lumping (:mod:`.lumping`), lifted; None without one.

    The quotient is solved with the checked options ``opts`` (the time limit less the search's
    time) and :func:`solve_decentralized`'s other ``options``.
    """
    starting = start_workers(options["workers"], game.n_states)  # the processes start while the search runs
    lumping = find_lumping(game)
    if starting is not None:
        starting.join()
    if lumping is None:
        return None
    found = time.perf_counter() - t0
    left = None if opts.time_limit is None else max(opts.time_limit - found, 1e-3)
    res = solve_decentralized(lumping.quotient(game), tol=opts.tol, rtol=opts.rtol, time_limit=left,
                              max_iter=opts.max_iter, max_nodes=opts.max_nodes, accelerate=opts.accelerate,
                              exact=opts.exact, exact_arithmetic=opts.exact_arithmetic, symmetry=False, **options)
    return lift_result(game, lumping, res, seconds=time.perf_counter() - t0, lumping_seconds=found)


def _iterate(game: TeamGame, opts: DecentralizedOptions, workers: Workers, store: StageStore | None, rng: RngLike,
             progress: Callable[..., None] | None, t0: float) -> tuple[PolicyIteration, StageCache, StagePool]:
    """The sweeps, until the tolerance, a limit or ``max_iter`` (:class:`.iteration.PolicyIteration`)."""
    assert opts.max_iter is not None and opts.accelerate is not None  # set by _check_options
    # BLAS on one thread for the whole solve, whatever the workers: the thread count changes the
    # rounding of its sums (so a serial and a parallel run would differ in the last bits), and
    # threads of the parent spinning beside the workers' processes slow every product down
    with one_blas_thread(), StagePool(workers) as pool:
        cache = StageCache(game.team_actions, rng, StageStore() if store is None else store, pool)
        pi = PolicyIteration(game, eps=opts.width, use_exact=opts.exact_arithmetic, cache=cache, pool=pool,
                             deadline=math.inf if opts.time_limit is None else t0 + opts.time_limit,
                             max_nodes=opts.max_nodes, accelerate=opts.accelerate, progress=progress, t0=t0)
        while pi.run.iterations < opts.max_iter:
            if pi.step(opts.max_iter):
                break
    return pi, cache, pool


def _assemble(game: TeamGame, opts: DecentralizedOptions, pi: PolicyIteration, cache: StageCache, pool: StagePool,
              t0: float) -> SolveResult:
    """The result of a run: the best policy's bounds widened for rounding, the proof, the counters."""
    run = pi.run
    best = run.best
    values_upper = np.maximum(run.values_upper, best.lower)
    S = game.n_states
    lo = float(game.initial @ best.lower)
    lo = lo - 4 * EPS * max(1.0, abs(lo)) * S if best.exact is None else float_down(best.exact)
    up = float(game.initial @ values_upper)
    up = up + 4 * EPS * max(1.0, abs(up)) * S
    info: dict[str, Any] = {
        "stage_solves": cache.solves, "stage_cache_hits": cache.hits, "stage_moved": cache.moved,
        "stage_correlated": cache.correlated, "stage_intervals": cache.intervals,
        "nodes": cache.nodes,
        "stage_status": run.stage_status, "sweeps": {"improve": run.improve_sweeps,
                                                     "certify": run.certify_sweeps},
        "tol_abs": opts.width, "newton_rejected": run.newton_rejected, "trace": run.trace,
        "upper_bound": run.upper_by, "node_limited": run.node_limited,
        "stage_tol_split": {"even": pi.stage_target, "smallest": min(run.tol_range[0], run.tol_range[1]),
                            "largest": run.tol_range[1], "raised_to_floor": run.raised_to_floor},
        "workers": {"backend": pool.backend, "dispatched": pool.dispatched}}
    status = run.status
    if status == Status.ITERATION_LIMIT and run.last_node_limited:
        status = Status.NODE_LIMIT
    proven = opts.exact and best.exact is not None and Fraction(max(up, lo)) == best.exact
    proof = (ProofStatus.PROVEN if proven else
             ProofStatus.NOT_PROVEN if opts.exact else ProofStatus.NOT_ATTEMPTED)
    note = ("the upper bound comes from floating-point relaxations and stays above the policy's exact "
            "value; lower_exact is proven" if proof == ProofStatus.NOT_PROVEN else "")
    return SolveResult(
        equilibrium="decentralized", value=lo, lower=lo, upper=max(up, lo),
        values=best.lower, values_lower=best.lower, values_upper=values_upper,
        team_policy=best.policy, adversary_policy=None, status=status,
        iterations=run.iterations, seconds=time.perf_counter() - t0,
        method="policy-iteration/branch-and-bound", backend="highs", parameters=opts.parameters(),
        exact=best.exact if proven else None, exact_values=best.exact_values if proven else None,
        lower_exact=best.exact, lower_exact_values=best.exact_values, proof=proof, proof_note=note,
        info=info)
