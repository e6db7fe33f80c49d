"""Matrix games ``max_x min_b x^T Q[:, b]``: the stage LP of both solvers, solved in batches, certified.

The LP of one matrix game (``Q`` of shape ``(J, B)``, the team maximizing over rows ``j``, the adversary
minimizing over columns ``b``; the adversary's pure actions suffice against a fixed ``x``):

.. code-block:: text

    maximize    v
    subject to  sum_j x_j Q[j, b] >= v      for every adversary action b
                sum_j x_j = 1,   x >= 0

Its dual gives the adversary's optimal mixed action ``y``.  Every answer is certified by its duality
gap: ``lower = min_b (x^T Q)_b <= val(Q) <= max_j (Q y)_j = upper``.  The correlated solver
(:mod:`teamgames.correlated`) solves one per state and sweep; the decentralized solver solves one
per exact best response (:mod:`teamgames.decentralized.primal`).

Backends:

* ``"simplex"`` (default): a batched dense simplex method in NumPy that pivots the LPs of all states
  at once (Tucker's condensed tableau of the shifted game, Bland's rule, so no cycling).  Each
  state's result is checked by its own duality gap; any state that fails is re-solved by HiGHS.
* ``"highs"``: HiGHS (through :func:`scipy.optimize.linprog`), one block LP per call.
* ``"clarabel"``: cvxpy with the Clarabel interior-point solver, one block LP per call.

Every solver status is checked; anything but optimal raises :class:`~teamgames.errors.SolverError`.

Small games in closed form (uncertified floats, for the callers that certify or score them
themselves): :func:`two_row_strategies` (the team's strategies of ``(S, 2, B)`` games) and
:func:`two_column_strategies` (both strategies of one ``(K, 2)`` game), by enumerating the
breakpoints of a piecewise-linear payoff instead of pivoting.

Internal API (not exported, stable for the toolkit's own modules and its tests, which replace them to
exercise the failure paths): the three backend kernels :func:`simplex_batch` (returns ``(x, y,
finished)``), :func:`highs_batch` and :func:`clarabel_batch` (return ``(x, y)``), each on a ``(S, J,
B)`` array, uncertified; :func:`solve_matrix_games` looks them up at call time and certifies what
they return.

References
----------
A. W. Tucker, condensed simplex tableaux; see e.g. J. D. Williams, *The Compleat Strategyst* (1954).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .errors import GameValidationError, SolverError
from .options import check_choice
from .results import StageSolution

__all__ = ["BACKENDS", "STAGE_GAP_RTOL", "BatchStageSolution", "adversary_mix_estimates", "normalize_rows",
           "solve_matrix_games",
           "solve_matrix_game", "two_column_strategies", "two_row_strategies"]

BACKENDS = ("simplex", "highs", "clarabel")

#: A stage solution is accepted when its duality gap is below this times ``max(1, |Q|_max)``.
STAGE_GAP_RTOL = 1e-10


@dataclass(frozen=True, eq=False)
class BatchStageSolution:
    """Certified solutions of ``S`` matrix games at once (arrays over the leading axis).

    Its role: every state's correlated stage at one value ``V`` (the correlated solver's sweeps and
    backward pass); one stage on its own is a :class:`~teamgames.results.StageSolution`.

    Attributes
    ----------
    team
        ``(S, J)``.
    adversary
        ``(S, B)``.
    lower, upper
        ``(S,)``: certified bounds on each stage value.
    fallbacks
        How many states the batched simplex could not certify and HiGHS re-solved.
    """

    team: NDArray[np.float64]
    adversary: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    fallbacks: int = 0

    @property
    def value(self) -> NDArray[np.float64]:
        return 0.5 * (self.lower + self.upper)


def normalize_rows(p: NDArray[np.float64]) -> NDArray[np.float64]:
    p = np.clip(p, 0.0, None)
    s = p.sum(axis=-1, keepdims=True)
    bad = ~(s > 0)
    if bad.any():
        p = np.where(bad, 1.0, p)
        s = p.sum(axis=-1, keepdims=True)
    return p / s


def _certify(Q: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Normalize ``x, y`` and return them with ``lower = min_b x^T Q``, ``upper = max_j Q y``."""
    x = normalize_rows(x)
    y = normalize_rows(y)
    lower = np.einsum("sj,sjb->sb", x, Q).min(axis=1)
    upper = np.einsum("sjb,sb->sj", Q, y).max(axis=1)
    return x, y, lower, upper


def _gap_ok(Q: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64]
            ) -> NDArray[np.bool_]:
    scale = np.maximum(1.0, np.abs(Q).max(axis=(1, 2)))
    return (upper - lower) <= STAGE_GAP_RTOL * scale


# ---------------------------------------------------------------------------- two rows, closed form
def two_row_strategies(Q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Optimal team strategies of ``S`` games with two rows, ``(S, 2, B)``, by enumeration.

    With ``x = (p, 1 - p)`` the team's payoff ``f(p) = min_b (Q[1, b] + p (Q[0, b] - Q[1, b]))`` is
    concave and piecewise linear on ``[0, 1]``, so a maximizer lies at ``p = 0``, ``p = 1`` or
    where two of the lines cross: ``p = (Q[1, c] - Q[1, b]) / (d_b - d_c)``, ``d_b = Q[0, b] -
    Q[1, b]`` (clipped to ``[0, 1]``).  Every candidate is evaluated and the best kept (the first
    among equals), which costs ``2 + B (B - 1) / 2`` evaluations and no pivots.

    Returns ``(x, lower)``: the strategies ``(S, 2)`` and ``lower = f(p)`` evaluated from them (a
    float evaluation; uncertified: no adversary strategy is formed, so no upper bound).
    """
    S, J, B = Q.shape
    if J != 2:
        raise GameValidationError(f"Q: expected an (S, 2, B) array, got shape {Q.shape}")
    q1 = Q[:, 1, :]
    d = Q[:, 0, :] - q1                                           # (S, B) slopes
    b, c = _pairs(B)
    p = np.empty((S, 2 + b.size))                                 # the candidates, (S, C)
    p[:, 0], p[:, 1] = 0.0, 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = (q1[:, c] - q1[:, b]) / (d[:, b] - d[:, c])
    np.clip(cross, 0.0, 1.0, out=p[:, 2:])
    p[:, 2:][~np.isfinite(cross)] = 0.0                           # parallel lines: no crossing
    f = (q1[:, None, :] + p[:, :, None] * d[:, None, :]).min(axis=2)
    pb = p[np.arange(S), np.argmax(f, axis=1)]
    x = np.empty((S, 2))
    x[:, 0], x[:, 1] = pb, 1.0 - pb
    return x, np.einsum("sj,sjb->sb", x, Q).min(axis=1)


def two_column_strategies(G: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Optimal strategies ``(mu, lam)`` of one small game ``G`` with two columns, ``(K, 2)``, by enumeration.

    The adversary plays ``lam = (q, 1 - q)``: its loss ``max_k (G[k, 1] + q (G[k, 0] - G[k, 1]))``
    is convex and piecewise linear, minimized at ``q = 0``, ``q = 1`` or where two rows' lines
    cross.  The team's problem ``max_mu min(mu^T G[:, 0], mu^T G[:, 1])`` is an LP with two
    constraints besides the simplex, so some optimal ``mu`` has at most two positive entries (a
    basic solution): the best single row or two-row mix (each at its ends or its crossing, as in
    :func:`two_row_strategies`) is optimal.  ``O(K^3)`` float operations in plain Python (meant for
    the few rows of a vertex game, where array calls cost more than the arithmetic); uncertified.
    """
    g = [(float(a), float(b)) for a, b in np.asarray(G, dtype=np.float64).tolist()]
    K = len(g)
    d = [a - b for a, b in g]                  # slopes in q (and in the team's mixing weight)
    qs = [0.0, 1.0]
    ts: list[tuple[float, int, int]] = []
    for k in range(K):
        for r in range(k + 1, K):
            den = d[k] - d[r]
            if den != 0.0:
                qs.append(min(1.0, max(0.0, (g[r][1] - g[k][1]) / den)))
                # team weight t on row k: t d_k + (1 - t) d_r = 0 equalizes the two columns
                ts.append((min(1.0, max(0.0, -d[r] / den)), k, r))
    q = min(qs, key=lambda q: max(b + q * dk for (_, b), dk in zip(g, d, strict=True)))
    best, mu_k, mu_l, t_best = -math.inf, 0, 0, 1.0
    for k in range(K):
        v = min(g[k])
        if v > best:
            best, mu_k, mu_l, t_best = v, k, k, 1.0
    for t, k, r in ts:
        v = min(t * g[k][0] + (1 - t) * g[r][0], t * g[k][1] + (1 - t) * g[r][1])
        if v > best:
            best, mu_k, mu_l, t_best = v, k, r, t
    mu = np.zeros(K)
    mu[mu_k] += t_best
    mu[mu_l] += 1.0 - t_best
    return mu, np.array([q, 1.0 - q])


def adversary_mix_estimates(Q: NDArray[np.float64]) -> NDArray[np.float64]:
    """An adversary mix per stage of ``Q`` (shape ``(S, J, B)``), rows summing to one within ``B eps``.

    The stage LP's (the batched simplex, :func:`teamgames.matrix_game.simplex_batch`, all states at
    once; where it does not finish, the uniform mix; with two adversary actions the closed form
    :func:`~teamgames.matrix_game.two_row_strategies` of the adversary's game).  Every bound that
    uses them holds for any mix: they only decide how tight it is.
    """
    if Q.shape[2] == 2 and Q.shape[1] <= 32:  # two adversary actions: its mix in closed form
        y, finished = two_row_strategies(-np.swapaxes(Q, 1, 2))[0], np.ones(Q.shape[0], dtype=bool)
    else:
        _, y, finished = simplex_batch(Q)
    y = np.clip(np.asarray(y, dtype=np.float64), 0.0, None)
    total = y.sum(axis=1, keepdims=True)
    ok = finished[:, None] & np.isfinite(total) & (total > 0)
    return np.where(ok, y / np.where(ok, total, 1.0), 1.0 / Q.shape[2])


@functools.lru_cache(maxsize=64)
def _pairs(B: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The index pairs ``b < c`` of ``B`` columns (cached: the same few sizes recur)."""
    b, c = np.triu_indices(B, k=1)
    return b, c


# ---------------------------------------------------------------------------- batched simplex
@dataclass
class _Tableaux:
    """The condensed simplex tableaux of the states :func:`simplex_batch` is still pivoting.

    ``T[k]`` is state ``ids[k]``'s tableau ``(J + 1, B + 1)`` (last row: the objective; last
    column: the right-hand side); ``row_lab``/``col_lab`` label its basic and nonbasic variables
    (structurals ``w_b`` are ``b``, slacks ``s_j`` are ``B + j``); ``eps`` its pivot threshold.
    """

    T: NDArray[np.float64]
    row_lab: NDArray[np.int64]
    col_lab: NDArray[np.int64]
    eps: NDArray[np.float64]
    ids: NDArray[np.int64]

    @classmethod
    def start(cls, Q: NDArray[np.float64]) -> "_Tableaux":
        """The slack basis of ``max 1^T w  s.t.  A w <= 1, w >= 0`` with ``A = Q - min(Q) + 1``."""
        S, J, B = Q.shape
        shift = Q.reshape(S, -1).min(axis=1) - 1.0
        T = np.empty((S, J + 1, B + 1))
        T[:, :J, :B] = Q - shift[:, None, None]
        T[:, :J, B] = 1.0
        T[:, J, :B] = -1.0
        T[:, J, B] = 0.0
        eps = 1e-12 * np.maximum(1.0, np.abs(T[:, :J, :B]).max(axis=(1, 2)))[:, None]
        return cls(T, np.broadcast_to(np.arange(B, B + J), (S, J)).copy(),
                   np.broadcast_to(np.arange(B), (S, B)).copy(), eps, np.arange(S))

    def keep(self, mask: NDArray[np.bool_]) -> None:
        """Keep only the states of ``mask`` (the others are finished or left to the fallback)."""
        self.T, self.row_lab, self.col_lab = self.T[mask], self.row_lab[mask], self.col_lab[mask]
        self.eps, self.ids = self.eps[mask], self.ids[mask]

    def read_off(self, sel: NDArray[np.bool_], x: NDArray[np.float64], y: NDArray[np.float64],
                 finished: NDArray[np.bool_]) -> None:
        """Write the optimal ``x`` (the objective row under the slacks) and ``y`` (the basic ``w``),
        both scaled by ``v' = 1 / objective``, of the states ``sel``; a state whose ``v'`` is not
        positive and finite stays unfinished."""
        J, B = self.T.shape[1] - 1, self.T.shape[2] - 1
        Ts, rl, cl, who = self.T[sel], self.row_lab[sel], self.col_lab[sel], self.ids[sel]
        n = who.size
        with np.errstate(divide="ignore", invalid="ignore"):
            vprime = 1.0 / Ts[:, J, B]
        good = np.isfinite(vprime) & (vprime > 0)
        w = np.zeros((n, B))
        u = np.zeros((n, J))
        rr, cc = np.nonzero(rl < B)
        w[rr, rl[rr, cc]] = Ts[rr, cc, B]
        rr, cc = np.nonzero(cl >= B)
        u[rr, cl[rr, cc] - B] = Ts[rr, J, cc]
        v = np.where(good, vprime, 0.0)[:, None]
        x[who] = u * v
        y[who] = w * v
        finished[who] = good

    def pivot(self, elig: NDArray[np.bool_]) -> None:
        """One pivot of every state (Bland's rule for both the entering column and the leaving row);
        a state with no positive entry in its entering column (rounding only: ``A > 0`` bounds the
        LP) is dropped, unfinished, for the fallback."""
        J, B = self.T.shape[1] - 1, self.T.shape[2] - 1
        big = np.iinfo(np.int64).max
        idx = np.arange(self.ids.size)
        q = np.argmin(np.where(elig, self.col_lab, big), axis=1)
        colq = self.T[idx, :J, q]                                   # (n, J)
        pos = colq > self.eps
        bad = np.asarray(~pos.any(axis=1))
        if bad.any():
            self.keep(~bad)
            q, colq, pos = q[~bad], colq[~bad], pos[~bad]
            idx = np.arange(self.ids.size)
            if self.ids.size == 0:
                return
        T = self.T
        rhs = T[:, :J, B]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(pos, rhs / np.where(pos, colq, 1.0), np.inf)
        rmin = ratio.min(axis=1, keepdims=True)
        ties = ratio <= rmin + 1e-12 * np.maximum(1.0, np.abs(rmin))
        p = np.argmin(np.where(ties, self.row_lab, big), axis=1)
        # Tucker pivot on (p, q)
        piv = T[idx, p, q]                                     # (n,)
        prow = T[idx, p, :] / piv[:, None]                     # (n, B+1)
        pcol = T[idx, :, q]                                    # (n, J+1), a copy
        T -= pcol[:, :, None] * prow[:, None, :]
        T[idx, p, :] = prow
        T[idx, :, q] = -pcol / piv[:, None]
        T[idx, p, q] = 1.0 / piv
        # swap labels
        rl = self.row_lab[idx, p].copy()
        self.row_lab[idx, p] = self.col_lab[idx, q]
        self.col_lab[idx, q] = rl


def simplex_batch(Q: NDArray[np.float64], *, max_pivots: int | None = None
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Solve all stage games with a vectorized condensed-tableau simplex method.

    Each game is shifted to ``A = Q - min(Q) + 1 > 0`` and written as
    ``max 1^T w  s.t.  A w <= 1, w >= 0`` (``w = y / v'``, ``v'`` the value of ``A``); the slack basis
    is feasible, so no phase one is needed.  At the optimum the objective is ``1 / v'``, the basic
    ``w`` give the adversary's ``y`` and the objective row under the slack columns gives the team's
    ``x`` (the dual).  All unfinished states pivot together (Bland's rule: no cycling); finished
    states are read off and dropped from the working arrays (:class:`_Tableaux`).  Returns
    ``(x, y, finished)``; unfinished states (pivot limit, rounding trouble) are left to the caller.
    """
    S, J, B = Q.shape
    tab = _Tableaux.start(Q)
    x = np.zeros((S, J))
    y = np.zeros((S, B))
    finished = np.zeros(S, dtype=bool)
    for _ in range(max_pivots if max_pivots is not None else 50 + 10 * (J + B)):
        if tab.ids.size == 0:
            break
        elig = tab.T[:, J, :B] < -tab.eps
        done = np.asarray(~elig.any(axis=1))
        if done.any():
            tab.read_off(done, x, y, finished)
            tab.keep(~done)
            elig = elig[~done]
            if tab.ids.size == 0:
                break
        tab.pivot(elig)
    return x, y, finished


# ---------------------------------------------------------------------------- HiGHS block LP
_HIGHS_CHUNK = 4096


def highs_batch(Q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """All stage LPs as one block-diagonal LP per chunk of states, solved by HiGHS."""
    from scipy.optimize import linprog

    S, J, B = Q.shape
    x_out = np.empty((S, J))
    y_out = np.empty((S, B))
    for start in range(0, S, _HIGHS_CHUNK):
        Qc = Q[start:start + _HIGHS_CHUNK]
        n = Qc.shape[0]
        # per-state shift keeps v near 1 for good scaling; the solutions are unchanged
        shift = Qc.reshape(n, -1).min(axis=1) - 1.0
        A = Qc - shift[:, None, None]
        nv = J + 1
        base = np.arange(n) * nv
        # A_ub rows (s, b): v_s - sum_j A[s,j,b] x_{s,j} <= 0
        r_idx = np.repeat(np.arange(n * B), J + 1)
        cols = np.concatenate([base[:, None, None] + np.arange(J)[None, None, :] + 0 * np.arange(B)[None, :, None],
                               np.broadcast_to((base + J)[:, None, None], (n, B, 1))], axis=2)
        vals = np.concatenate([-np.transpose(A, (0, 2, 1)), np.ones((n, B, 1))], axis=2)
        A_ub = sp.csr_array((vals.reshape(-1), (r_idx, cols.reshape(-1))), shape=(n * B, n * nv))
        e_rows = np.repeat(np.arange(n), J)
        e_cols = (base[:, None] + np.arange(J)[None, :]).reshape(-1)
        A_eq = sp.csr_array((np.ones(n * J), (e_rows, e_cols)), shape=(n, n * nv))
        c = np.zeros(n * nv)
        c[base + J] = -1.0
        lb = np.zeros(n * nv)
        lb[base + J] = -np.inf
        bounds = np.stack([lb, np.full(n * nv, np.inf)], axis=1)
        res = linprog(c, A_ub=A_ub, b_ub=np.zeros(n * B), A_eq=A_eq, b_eq=np.ones(n),
                      bounds=bounds, method="highs",
                      options={"primal_feasibility_tolerance": 1e-10,
                               "dual_feasibility_tolerance": 1e-10})
        if res.status != 0 or res.x is None:
            raise SolverError("HiGHS failed on the stage LPs", status=f"{res.status}: {res.message}")
        xs = np.asarray(res.x).reshape(n, nv)[:, :J]
        duals = -np.asarray(res.ineqlin.marginals).reshape(n, B)
        x_out[start:start + n] = xs
        y_out[start:start + n] = duals
    return x_out, y_out


# ---------------------------------------------------------------------------- cvxpy + Clarabel
def clarabel_batch(Q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """All stage LPs as one block LP through cvxpy, solved by Clarabel (interior point)."""
    import cvxpy as cp

    S, J, B = Q.shape
    shift = Q.reshape(S, -1).min(axis=1) - 1.0
    A = Q - shift[:, None, None]
    # G @ X_flat - v_rep >= 0, with G[(s, b), (s, j)] = A[s, j, b]
    rows = np.repeat(np.arange(S * B), J)
    cols = (np.arange(S)[:, None, None] * J + np.arange(J)[None, None, :]
            + 0 * np.arange(B)[None, :, None]).reshape(-1)
    G = sp.csr_array((np.transpose(A, (0, 2, 1)).reshape(-1), (rows, cols)), shape=(S * B, S * J))
    R = sp.csr_array((np.ones(S * B), (np.arange(S * B), np.repeat(np.arange(S), B))), shape=(S * B, S))
    E = sp.csr_array((np.ones(S * J), (np.repeat(np.arange(S), J), np.arange(S * J))), shape=(S, S * J))
    x = cp.Variable(S * J, nonneg=True)
    v = cp.Variable(S)
    cons = [G @ x - R @ v >= 0, E @ x == 1]
    prob = cp.Problem(cp.Maximize(cp.sum(v)), cons)
    try:
        prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12,
                   max_iter=500)
    except cp.error.SolverError as exc:
        raise SolverError(f"Clarabel failed on the stage LPs: {exc}", status="solver_error") from None
    if prob.status != cp.OPTIMAL or x.value is None or cons[0].dual_value is None:
        raise SolverError("Clarabel did not solve the stage LPs", status=prob.status)
    xs = np.asarray(x.value).reshape(S, J)
    ys = np.asarray(cons[0].dual_value).reshape(S, B)
    return xs, ys


def solve_matrix_games(Q: NDArray[np.float64], *, backend: str = "simplex") -> BatchStageSolution:
    """Solve the correlated stage LP of every state of a ``(S, J, B)`` array at once.

    For every ``s``: ``max v  s.t.  sum_j x_j Q[s, j, b] >= v  (all b),  x in the simplex``, and the
    adversary's optimal ``y`` from the dual.  Every state's answer is certified by its duality gap
    (``lower = min_b x^T Q[s, :, b]``, ``upper = max_j (Q[s] y)_j``).

    Parameters
    ----------
    Q
        Stage payoffs ``(S, J, B)`` (team maximizes over ``j``, adversary minimizes over ``b``).
    backend
        ``"simplex"`` (batched NumPy simplex, failures re-solved by HiGHS), ``"highs"`` or
        ``"clarabel"``.

    Raises
    ------
    SolverError
        If a backend reports a status other than optimal, or a state cannot be certified.

    Examples
    --------
    >>> sol = solve_matrix_games(np.array([[[1.0, 0.0], [0.0, 1.0]]]))   # matching pennies
    >>> sol.lower.round(12), sol.upper.round(12), sol.team.round(12)
    (array([0.5]), array([0.5]), array([[0.5, 0.5]]))
    """
    Q = np.asarray(Q, dtype=np.float64)
    if Q.ndim != 3 or 0 in Q.shape:
        raise GameValidationError(f"Q: expected a non-empty (S, J, B) array, got shape {Q.shape}")
    if not np.isfinite(Q).all():
        raise GameValidationError("Q: entries must be finite")
    check_choice(backend, BACKENDS, "backend")
    fallbacks = 0
    if backend == "simplex":
        x, y, ok = simplex_batch(Q)
        x, y, lo, hi = _certify(Q, x, y)
        bad = ~(ok & _gap_ok(Q, lo, hi))
        if bad.any():
            fallbacks = int(bad.sum())
            xb, yb = highs_batch(Q[bad])
            xb, yb, lob, hib = _certify(Q[bad], xb, yb)
            x[bad], y[bad], lo[bad], hi[bad] = xb, yb, lob, hib
    elif backend == "highs":
        x, y = highs_batch(Q)
        x, y, lo, hi = _certify(Q, x, y)
    else:
        x, y = clarabel_batch(Q)
        x, y, lo, hi = _certify(Q, x, y)
    # an interior-point or rounding-level gap is tolerated up to 1e-7 of the scale; beyond: failure
    scale = np.maximum(1.0, np.abs(Q).max(axis=(1, 2)))
    if not ((hi - lo) <= 1e-7 * scale).all():
        s = int(np.argmax((hi - lo) / scale))
        raise SolverError(f"stage LP of state {s} not certified: duality gap {hi[s] - lo[s]:.3g}",
                          status="gap")
    return BatchStageSolution(team=x, adversary=y, lower=lo, upper=hi, fallbacks=fallbacks)


def solve_matrix_game(Q: Any, *, backend: str = "simplex") -> StageSolution:
    """Solve one matrix game ``max_x min_b x^T Q[:, b]`` (a ``(J, B)`` array), certified.

    The LP::

        maximize    v
        subject to  sum_j x_j Q[j, b] >= v   for every b,   sum_j x_j = 1,   x >= 0

    Returns a :class:`~teamgames.results.StageSolution` whose ``team`` is ``x`` (its one strategy)
    and whose ``adversary`` is ``y``; ``value = (lower + upper) / 2``.

    Examples
    --------
    >>> s = solve_matrix_game([[3.0, -1.0], [-1.0, 1.0]])
    >>> round(s.value, 12), s.team.round(12).tolist(), s.adversary.round(12).tolist()
    (0.333333333333, [0.333333333333, 0.666666666667], [0.333333333333, 0.666666666667])
    """
    Qa = np.asarray(Q, dtype=np.float64)
    if Qa.ndim != 2:
        raise ValueError(f"Q: expected a (J, B) matrix, got shape {Qa.shape}")
    sol = solve_matrix_games(Qa[None], backend=backend)
    return StageSolution(value=float(sol.value[0]), lower=float(sol.lower[0]), upper=float(sol.upper[0]),
                         strategies=(sol.team[0],), adversary=sol.adversary[0])


