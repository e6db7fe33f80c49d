"""The sweeps of the decentralized policy iteration: :class:`PolicyIteration` and its state.

One sweep improves (or, when certifying, solves globally) every state's stage at ``Q_V``, evaluates
the new product policy's worst case (:func:`teamgames.evaluate.worst_case_value`) and, after a
certified sweep, lowers the upper bound ``U + gamma delta / (1 - gamma)``; the derivation is in
:mod:`teamgames.decentralized`, the loop and its options in :mod:`.policy_iteration`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from ..evaluate import evaluate_chain, pair_chain, worst_case_value
from ..game import TeamGame
from ..numerics import float_down
from ..policy import ProductPolicy, uniform_product_policy
from ..results import Status
from ..super_solution import duration_bound, horizon, super_solution_upper
from .improve import adversary_mixes
from .lp import EPS
from .parallel import ImproveBlockJob, StagePool, improve_block_jobs
from .primal import ExactStrategies
from .stage_tolerance import floored_tolerances
from .store import OutOfTime, StageCache

__all__ = ["Evaluated", "SweepState", "PolicyIteration"]


#: States per block of the batched improvement (the unit of work sent to a worker).
_BLOCK = 256
#: Fewer states than this are improved in one block (below the pool's default ``min_batch`` they
#: run serially anyway, and a second block would only double the fixed cost of a batched call).
_SPLIT_FROM = 16


@dataclass(frozen=True, eq=False)
class Evaluated:
    """A policy with its certified per-state lower bounds (exact rationals when evaluated so)."""

    policy: ProductPolicy
    lower: NDArray[np.float64]
    exact_values: tuple[Fraction, ...] | None
    exact: Fraction | None
    best_response: NDArray[np.int64] | None = None


def _product_policy(strategies: list[list[tuple[Fraction, ...]]]) -> ProductPolicy:
    """The product policy of exact per-state strategies (one list per member).

    Every strategy here sums to one exactly by construction (the stage solver's and the improvement
    step's exact strategies), so :meth:`ProductPolicy.from_arrays`'s check in rationals, which costs
    more than a sweep's improvement on thousands of states, is not repeated.
    """
    exact = tuple(np.array(x, dtype=object) for x in strategies)
    floats = tuple(e.astype(np.float64) for e in exact)
    for a in (*exact, *floats):
        a.flags.writeable = False
    return ProductPolicy(marginals=floats, exact_marginals=exact)


def _q_rounding_error(game: TeamGame, V: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per state, a bound on the rounding error of ``game.q_values(V)`` (float sums of products)."""
    P = game.transition_matrix
    nnz = int(np.diff(P.indptr).max()) if P.nnz else 0
    mag = np.abs(game.reward_matrix) + game.discount * (abs(P) @ np.abs(V)).reshape(
        game.n_states, game.n_joint, game.adversary_actions)
    return 4.0 * (nnz + 4) * EPS * mag.reshape(game.n_states, -1).max(axis=1)


def _evaluate(game: TeamGame, policy: ProductPolicy, use_exact: bool,
              start: NDArray[np.int64] | None = None) -> Evaluated:
    """Certified per-state lower bounds: the policy's worst-case value (exact when possible).

    ``start`` warm-starts the adversary's policy iteration (the best response to the previous
    sweep's policy, which differs from the new one in a few states late in a solve).
    """
    wc = worst_case_value(game, policy, exact_arithmetic=use_exact, start=start)
    if use_exact and wc.exact_values is not None:
        return Evaluated(policy, np.array([float_down(v) for v in wc.exact_values]),
                          tuple(wc.exact_values), wc.exact, wc.best_response)
    scale = float(np.abs(wc.values).max()) if wc.values.size else 0.0
    margin = wc.error_bound + 64 * EPS * max(1.0, scale) * game.n_states
    return Evaluated(policy, wc.values - margin, None, None, wc.best_response)


@dataclass
class SweepState:
    """The mutable state of one policy-iteration run (owned by :class:`PolicyIteration`)."""

    current: Evaluated
    best: Evaluated
    values_upper: NDArray[np.float64]
    stage_tol: float
    point: NDArray[np.float64]
    newton_point: bool = False
    newton_rejected: int = 0
    certify: bool = False
    final: bool = False
    improve_since: int = 0
    iterations: int = 0
    status: Status = Status.ITERATION_LIMIT
    improve_sweeps: int = 0
    certify_sweeps: int = 0
    stage_status: dict[str, int] = field(default_factory=dict)
    trace: list[dict[str, Any]] = field(default_factory=list)
    upper_by: str = "none"  # the bound of the last certified sweep: contraction or super-solution
    # the certified stages raised to their rounding floor (.stage_tolerance), the range of the
    # tolerances they were asked for, and those that reached the node limit (all, and the last sweep's)
    raised_to_floor: int = 0
    tol_range: tuple[float, float] = (math.inf, 0.0)
    node_limited: int = 0
    last_node_limited: int = 0


class PolicyIteration:
    """One run of policy iteration with certified sweeps (see :func:`.policy_iteration.solve_decentralized`)."""

    def __init__(self, game: TeamGame, *, eps: float, use_exact: bool, cache: StageCache,
                 pool: StagePool, deadline: float, max_nodes: int | None, accelerate: bool,
                 progress: Callable[..., None] | None, t0: float) -> None:
        self.game, self.eps, self.use_exact, self.cache, self.pool = game, eps, use_exact, cache, pool
        self.accelerate = accelerate
        self.deadline, self.max_nodes, self.progress, self.t0 = deadline, max_nodes, progress, t0
        gamma = game.discount
        # the factor stage errors are multiplied by: 1 / (1 - gamma), or the game's longest
        # discounted duration where play ends sooner (teamgames.super_solution)
        self.duration = duration_bound(game)
        self.rate = max(1.0 - gamma, 1.0 / horizon(self.duration))
        self.stage_target = 0.5 * eps * self.rate
        start = _evaluate(game, uniform_product_policy(game), use_exact)
        r_max = float(game.reward_matrix.max())
        # a trivial sound start: no policy earns more than r_max per step (rows may end the game)
        trivial = r_max / (1.0 - gamma) if r_max >= 0 else r_max
        upper = np.full(game.n_states, trivial + 4 * EPS * abs(trivial))  # covers the division's rounding
        self.run = SweepState(current=start, best=start, values_upper=upper,
                        stage_tol=max(self.stage_target, 1e-4 * max(1.0, game.reward_range)),
                        point=start.lower.copy())

    def _sweep(self) -> tuple[list[list[tuple[Fraction, ...]]], NDArray[np.float64], NDArray[np.float64]]:
        """Improve (or solve, when certifying) every state's stage at ``Q_V``, ``V = run.point``.

        Returns the new strategies, the certified stage upper bounds (certified sweeps) and, when
        accelerating, the adversary's stage mixes (for the next Newton point).  Raises OutOfTime.
        """
        game, run = self.game, self.run
        V = run.point
        Q = game.q_values(V)
        margs = [np.asarray(m, dtype=np.float64) for m in run.current.policy.marginals]
        U = np.empty(game.n_states)
        Qt = Q.reshape(game.n_states, *game.team_actions, -1)
        if run.certify:
            strategies = self._certified(Q, V, margs, U)
            ys = adversary_mixes(Qt, [np.array([[float(p) for p in xs[i]] for xs in strategies])
                                      for i in range(len(game.team_actions))])
        else:
            strategies, ys = self._improved_batch(Qt, margs)
        new_x: list[list[tuple[Fraction, ...]]] = [[] for _ in game.team_actions]
        for s, xs in enumerate(strategies):
            if self.progress is not None:
                self.progress(s + 1, game.n_states, f"sweep {run.iterations}")
            for i, x in enumerate(xs):
                new_x[i].append(x)
        return new_x, U, ys

    def _certified(self, Q: NDArray[np.float64], V: NDArray[np.float64], margs: list[NDArray[np.float64]],
                   U: NDArray[np.float64]) -> list[ExactStrategies]:
        """Every stage solved globally (one batch: they are independent at a fixed ``V``); fills ``U``."""
        game, run = self.game, self.run
        qerr = _q_rounding_error(game, V)
        spread = float((Q.max(axis=(1, 2)) - Q.min(axis=(1, 2))).max())
        repeat_tol = self.stage_target / max(spread, 1e-300)
        incs = [[m[s] for m in margs] for s in range(game.n_states)]
        ex = run.current.policy.exact_marginals
        current = None if ex is None else [tuple(tuple(m[s]) for m in ex) for s in range(game.n_states)]
        # no stage is asked for a gap below the rounding of its payoffs; the gaps reached are in U,
        # from which the contraction bound is formed, so a raised stage only widens the interval
        tols, raised = floored_tolerances(run.stage_tol, Q, game.team_actions)
        run.raised_to_floor += raised
        run.tol_range = (min(run.tol_range[0], float(tols.min())), max(run.tol_range[1], float(tols.max())))
        solved = self.cache.solve_all(list(Q), tol=run.stage_tol, incumbents=incs,
                                      deadline=self.deadline, repeat_tol=repeat_tol,
                                      max_nodes=self.max_nodes, current=current, floors=list(tols))
        run.last_node_limited = 0
        for s, out in enumerate(solved):
            run.stage_status[str(out.status)] = run.stage_status.get(str(out.status), 0) + 1
            run.last_node_limited += out.status == Status.NODE_LIMIT
            U[s] = out.upper + qerr[s]
        run.node_limited += run.last_node_limited
        return [out.strategies for out in solved]

    def _improved_batch(self, Qt: NDArray[np.float64], margs: list[NDArray[np.float64]]
                        ) -> tuple[list[ExactStrategies], NDArray[np.float64]]:
        """The uncertified step of every state, in blocks of states improved at once
        (:func:`.improve.improve_batch`); the blocks are the same whatever the workers, so the
        answers are too; they go to the workers when the game has at least
        :attr:`~.parallel.Workers.min_improve` states."""
        S = Qt.shape[0]
        # at least two blocks (a sweep can use two workers) from _SPLIT_FROM states on, else blocks
        # of at most _BLOCK states; the split depends on the number of states only
        n_blocks = 1 if S < _SPLIT_FROM else max(2, -(-S // _BLOCK))
        size = -(-S // n_blocks)
        jobs = [ImproveBlockJob(Qt[lo:lo + size], tuple(m[lo:lo + size] for m in margs), self.stage_target,
                                self.accelerate, self.use_exact) for lo in range(0, S, size)]
        blocks = self.pool.run(improve_block_jobs, jobs, units=S, minimum=self.pool.workers.min_improve)
        answers = [a for block in blocks for a in block]
        ys = np.array([a.mix if a.mix is not None else np.full(Qt.shape[-1], 1.0 / Qt.shape[-1])
                       for a in answers])
        return [a.strategies for a in answers], ys

    def _certify_bound(self, U: NDArray[np.float64]) -> None:
        """``V* <= U + gamma delta / (1 - gamma)`` with ``delta = max_s (U - V)^+`` at the sweep's
        point ``V`` (any ``V`` will do: the derivation needs only ``U >= T V``), a running minimum."""
        run, gamma = self.run, self.game.discount
        delta = max(0.0, float(np.max(U - run.point)))
        bound = U + gamma * delta / (1.0 - gamma)
        bound += 4 * EPS * (np.abs(U) + gamma * delta / (1.0 - gamma))
        sup = super_solution_upper(U, run.point, self.duration)  # V* <= U + delta (h - 1)
        p0 = self.game.initial
        run.upper_by = "super-solution" if float(p0 @ sup) < float(p0 @ bound) else "contraction"
        run.values_upper = np.minimum(run.values_upper, np.minimum(bound, sup))

    def step(self, max_iter: int) -> bool:
        """One sweep; True when the run is over (its status set)."""
        run, game = self.run, self.game
        if time.perf_counter() > self.deadline:
            run.status = Status.TIME_LIMIT
            return True
        run.iterations += 1
        if not run.certify and (run.iterations == max_iter or
                                time.perf_counter() - self.t0 > 0.5 * (self.deadline - self.t0)):
            run.certify = run.final = True  # leave a certified sweep for the end
            run.stage_tol = self.stage_target
        if run.certify:
            run.certify_sweeps += 1
        else:
            run.improve_sweeps += 1
            run.improve_since += 1
        try:
            new_x, U, ys = self._sweep()
        except OutOfTime:
            run.status = Status.TIME_LIMIT
            return True
        if run.certify:
            self._certify_bound(U)
        previous = run.current.lower
        run.current = _evaluate(game, _product_policy(new_x), self.use_exact, run.current.best_response)
        improvement = max(0.0, float(np.max(run.current.lower - previous)))
        self._next_point(ys, improvement)
        p0 = game.initial
        run.trace.append({"sweep": run.iterations, "certified": run.certify,
                          "lower": float(p0 @ run.current.lower), "upper": float(p0 @ run.values_upper),
                          "seconds": time.perf_counter() - self.t0})
        run.best = self._better(run.best, run.current)
        if float(np.max(run.values_upper - run.best.lower)) <= self.eps:
            run.status = Status.OPTIMAL
            return True
        if time.perf_counter() > self.deadline:
            run.status = Status.TIME_LIMIT
            return True
        if run.certify:
            # tighten the stages as the policy settles: once an improvement step gains little,
            # the remaining gap is the stages' own, and the next sweep solves them to the target
            run.stage_tol = max(self.stage_target, min(run.stage_tol, 0.1 * improvement * self.rate))
            if not run.final and run.improve_since > 1:
                run.certify = False
            run.improve_since = 0
        elif improvement <= 0.1 * self.eps:
            # local improvement has stalled: certify at the target (and improve globally)
            run.certify = True
            run.stage_tol = self.stage_target
        return False

    def _better(self, best: Evaluated, current: Evaluated) -> Evaluated:
        """The better of the best policy so far and the sweep's, state by state.

        Where neither policy's certified values dominate the other's, the policy that plays, in each
        state, the strategies of the one with the higher value there is evaluated: its value is at
        least the larger of the two in every state.  (With ``W = max(V_1, V_2)`` and the switched
        policy ``pi``, ``T_pi W >= W`` state by state, because the worst-case Bellman operator of a
        fixed team strategy is monotone; so ``V_pi = lim T_pi^k W >= W``, as in policy improvement
        for Markov decision processes, Puterman 1994, Sec. 6.4.)  Without the switch, a policy that
        gains at states the initial distribution weighs little would be dropped, and those states'
        gaps would never close.
        """
        p0 = self.game.initial
        if np.all(current.lower >= best.lower):
            return current
        if np.all(best.lower >= current.lower):
            return best
        take = current.lower >= best.lower
        margs: list[list[tuple[Fraction, ...]]] = []
        bx, cx = best.policy.exact_marginals, current.policy.exact_marginals
        if bx is None or cx is None:  # every policy of a run has exact marginals; guard the type
            return current if float(p0 @ current.lower) >= float(p0 @ best.lower) else best
        for b_m, c_m in zip(bx, cx, strict=True):
            margs.append([tuple(c_m[s]) if take[s] else tuple(b_m[s]) for s in range(self.game.n_states)])
        switched = _evaluate(self.game, _product_policy(margs), self.use_exact, current.best_response)
        kept = max((current, best), key=lambda e: float(p0 @ e.lower))
        # the switched policy's value is at least both in exact terms; its certified float value can
        # fall below by the evaluations' error bounds, so it is taken when it gains more than the
        # tolerance at some state and loses at most a thousandth of it at the initial distribution
        gain = float(np.max(switched.lower - kept.lower))
        loss = float(p0 @ kept.lower) - float(p0 @ switched.lower)
        return switched if gain > self.eps and loss <= 1e-3 * self.eps else kept

    def _next_point(self, ys: NDArray[np.float64], improvement: float) -> None:
        """Where the next sweep forms its stages: a safeguarded Newton point, else the policy's value.

        With mixed stage equilibria the plain step (stages at the policy's own value) converges only
        linearly, at a rate near ``gamma``: each sweep moves the mixing a little.  The Newton step for
        ``T V = V`` is the value of the *pair* of stage strategies, the team's ``x`` against the
        adversary's mix ``y`` (Pollatschek & Avi-Itzhak 1969, as in :mod:`teamgames.correlated`),
        clipped to the certified interval.  It is kept while the policy keeps improving; a Newton
        sweep that does not improve it is followed by a plain one.  Only the point moves: the lower
        bound is always the evaluated policy, the upper bound holds at any point.
        """
        run, game = self.run, self.game
        plain = run.current.lower.copy()
        if not self.accelerate or (run.newton_point and improvement <= 0.0):
            run.newton_rejected += int(self.accelerate)
            run.point, run.newton_point = plain, False
            return
        joint = np.ones((game.n_states, 1))
        for m in run.current.policy.marginals:
            joint = (joint[:, :, None] * np.asarray(m, dtype=np.float64)[:, None, :]).reshape(game.n_states, -1)
        V_n = evaluate_chain(*pair_chain(game, joint, ys), game.discount, plain)
        run.point = np.minimum(np.maximum(V_n, plain), run.values_upper)
        run.newton_point = True
