"""The improvement step of an uncertified sweep, batched over every state of the game.

Policy iteration needs, in every state ``s``, team strategies ``x'(s)`` at least as good as the
current ones on the stage ``Q_V(s)``: ``min_b g_b(x'(s)) >= min_b g_b(x(s))``, with
``g_b(x) = sum_a prod_i x_i(a_i) Q_V(s, a, b)``.  The closer ``x'(s)`` comes to the *global* stage
optimum, the fewer certified sweeps (one global stage solve per state each) the outer loop needs.
Here every stage of the sweep is improved at once, with NumPy arrays over states and the batched
matrix-game simplex (:func:`teamgames.matrix_game.solve_matrix_games`; best-response games with
two rows in closed form, :func:`teamgames.matrix_game.two_row_strategies`):

* **Alternating best responses.**  With the other members fixed, member ``i``'s problem is the
  matrix game ``max_{x_i} min_b x_i^T R_i``, ``R_i(a_i, b) = sum_{a_{-i}} prod_{k != i} x_k(a_k)
  Q(a, b)``; a state keeps a member's answer only where it raises the state's value.
* **One member with two actions, in a team of two.**  Member ``k`` plays ``(p, 1 - p)``; for a
  fixed ``p`` the other member's problem is the matrix game ``R(p) = p Q_{k=0} + (1 - p)
  Q_{k=1}``, so the stage value is ``max_p val(R(p))``, a function of one variable: it is scanned
  on a grid of ``p`` (every state's games in one batch) and refined by a batched zoom
  around the best few local maxima of the grid.  This finds the global stage optimum up to the grid's resolution
  (a peak narrower than one grid cell can be missed; the certified sweeps catch it).

Every candidate's value is computed from its own strategies, and a state keeps the best of its
candidates and its incumbent, so the step never decreases a state's value (up to the rounding of
the float evaluation; the policy's certified value is computed afterwards in any case).  Nothing
here is a bound: the lower bound of the solve is the evaluated policy, the upper bound comes from
the certified sweeps.
"""

from __future__ import annotations

import string
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..matrix_game import solve_matrix_games, two_row_strategies

__all__ = ["BatchImprovement", "batch_improvable", "improve_batch", "adversary_mixes"]

#: Points of the grid over ``p``, grid peaks refined, the most points of a zoom level, the final width.
_GRID = 65
_PEAKS = 3
_ZOOM_POINTS = 32
_ZOOM_WIDTH = 1e-11
#: The fewest points of a zoom level, and the games per level above which a level has fewer than
#: ``_ZOOM_POINTS`` points (:func:`_zoom_points`).
_ZOOM_MIN_POINTS = 4
_ZOOM_GAMES = 2048
_LOCAL_ROUNDS = 10
#: Best-response games with two rows and at most this many columns are solved in closed form.
_TWO_ROW_MAX_COLS = 32


@dataclass(frozen=True, eq=False)
class BatchImprovement:
    """Improved float strategies of every state, their values and the adversary's stage mixes.

    Attributes
    ----------
    strategies
        One array of shape ``(S, m_i)`` per member (rows on the simplex).
    values
        ``min_b g_b`` of those strategies per state (float evaluation).
    mixes
        An adversary mix per state, ``(S, B)``: the dual of the last member's best-response game
        (used only for Newton points, never in a bound).
    """

    strategies: tuple[NDArray[np.float64], ...]
    values: NDArray[np.float64]
    mixes: NDArray[np.float64]


def batch_improvable(dims: Sequence[int]) -> bool:
    """True when :func:`improve_batch` searches the stage globally: a team of two, one member with two actions."""
    return len(dims) == 2 and 2 in dims


def _payoffs(Qt: NDArray[np.float64], xs: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
    """``g_b(x(s))`` for every state: shape ``(S, B)``."""
    out = Qt
    for x in xs:  # contract the first remaining member axis each time
        out = np.einsum("sa...,sa->s...", out, x)
    return out


def _reduced(Qt: NDArray[np.float64], xs: Sequence[NDArray[np.float64]], i: int) -> NDArray[np.float64]:
    """``R_i(s, a_i, b)`` for every state: shape ``(S, m_i, B)``."""
    T = len(xs)
    letters = string.ascii_lowercase[:T]
    operands: list[NDArray[np.float64]] = [Qt]
    subs = ["z" + letters + "y"]
    for k in range(T):
        if k != i:
            operands.append(xs[k])
            subs.append("z" + letters[k])
    return np.einsum(",".join(subs) + "->z" + letters[i] + "y", *operands)


def _best_responses(R: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """An optimal row strategy of every matrix game ``R`` (shape ``(N, m, B)``) and its value.

    Two-row games with few columns by enumeration (:func:`~teamgames.matrix_game.two_row_strategies`,
    no pivots, rows ``(p, 1 - p)`` with ``0 <= p <= 1``), the others by the batched simplex (rows
    normalized onto the simplex); either way the strategies are only candidates, and the value
    returned is ``min_b x^T R[:, b]`` of the strategies returned (a float evaluation).
    """
    if R.shape[1] == 2 and R.shape[2] <= _TWO_ROW_MAX_COLS:
        return two_row_strategies(R)
    x = _simplex_rows(solve_matrix_games(R).team)
    return x, np.einsum("nab,na->nb", R, x).min(axis=1)


def _simplex_rows(x: NDArray[np.float64]) -> NDArray[np.float64]:
    x = np.clip(x, 0.0, None)
    total = x.sum(axis=1, keepdims=True)
    return np.where(total > 0, x / np.where(total > 0, total, 1.0), 1.0 / x.shape[1])


def _keep_better(best: list[NDArray[np.float64]], best_val: NDArray[np.float64],
                 cand: Sequence[NDArray[np.float64]], val: NDArray[np.float64]) -> NDArray[np.float64]:
    """Replace, in place, the states' profiles where ``cand`` scores higher; the new values."""
    better = val > best_val
    for i, x in enumerate(cand):
        best[i] = np.where(better[:, None], x, best[i])
    return np.where(better, val, best_val)


def _local_search(Qt: NDArray[np.float64], xs: Sequence[NDArray[np.float64]], rounds: int
                  ) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]]:
    """Alternating exact best responses in every state at once; never decreasing a state's value."""
    cur = [np.array(x, dtype=np.float64) for x in xs]
    val = _payoffs(Qt, cur).min(axis=1)
    for _ in range(rounds):
        old = val
        for i in range(len(cur)):
            cand = list(cur)
            cand[i] = _best_responses(_reduced(Qt, cur, i))[0]
            val = _keep_better(cur, val, cand, _payoffs(Qt, cand).min(axis=1))
        if not np.any(val > old + 1e-13 * np.maximum(1.0, np.abs(old))):
            break
    return cur, val


def _line_values(Q0: NDArray[np.float64], Q1: NDArray[np.float64], p: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """For ``p`` of shape ``(S, G)``: the other member's best response to ``(p, 1 - p)`` and its value.

    Returns the strategies ``(S, G, m)`` and the values ``(S, G)`` of the profiles, each the
    minimum over ``b`` of the payoffs of the strategies returned (not the LP's own value).
    """
    S, G = p.shape
    R = p[:, :, None, None] * Q0[:, None] + (1.0 - p[:, :, None, None]) * Q1[:, None]
    R = R.reshape(S * G, *Q0.shape[1:])
    x, vals = _best_responses(R)
    return x.reshape(S, G, -1), vals.reshape(S, G)


class _Best:
    """The best point ``(p, x, value)`` seen so far per row, updated in place."""

    def __init__(self, p: NDArray[np.float64], x: NDArray[np.float64], v: NDArray[np.float64]) -> None:
        self.p, self.x, self.v = p, x, v

    def offer(self, p: NDArray[np.float64], x: NDArray[np.float64], v: NDArray[np.float64],
              rows: NDArray[np.intp] | None = None) -> None:
        """Keep ``(p, x, v)`` where ``v`` is better, for every row or for the rows given."""
        if rows is None:
            rows = np.arange(self.v.size)
        better = v > self.v[rows]
        at = rows[better]
        self.p[at], self.x[at], self.v[at] = p[better], x[better], v[better]


def _zoom_points(rows: int) -> int:
    """Points per row of one zoom level: many while the call's fixed cost dominates (few rows), few
    once the games themselves do.  With ``P`` points a level costs about ``P`` games per row and
    shrinks the bracket by ``(P + 1) / 2``, so the games per halving, ``P / log2((P + 1) / 2)``, are
    fewest at ``P = 3`` or ``4`` (4.3, against 5.3 at ``P = 8`` and 11.4 at ``P = 32``)."""
    return max(_ZOOM_MIN_POINTS, min(_ZOOM_POINTS, _ZOOM_GAMES // max(rows, 1)))


def _refine(Q0: NDArray[np.float64], Q1: NDArray[np.float64], a: NDArray[np.float64],
            b: NDArray[np.float64], best: _Best, tol: float = 0.0) -> None:
    """Zoom in on the best value of ``val(R(p))`` on ``[a, b]`` per row, all rows at once.

    Each level evaluates ``P`` evenly spaced points of every open row's bracket in one batched
    simplex call (:func:`_zoom_points`) and keeps the two spacings around the best point, so the
    bracket shrinks by a factor ``(P + 1) / 2`` per call (a golden-section step shrinks it by 1.618
    per call).  A row's levels stop when its bracket is below :data:`_ZOOM_WIDTH`, or, with ``tol >
    0``, below ``tol / (4 L)``: ``val(R(p))`` is ``L``-Lipschitz in ``p`` with ``L = max |Q0 -
    Q1|`` (a matrix game's value moves by at most the largest change of an entry), and the best
    point lies inside the bracket, so no further level could gain more than ``L`` times half its
    width, ``tol / 8``.  Like golden section it finds the maximum of a unimodal function on the
    bracket, and it tries more points besides.
    """
    a, b = np.array(a, dtype=np.float64), np.array(b, dtype=np.float64)
    lip = np.abs(Q0 - Q1).reshape(Q0.shape[0], -1).max(axis=1)
    with np.errstate(divide="ignore"):
        enough = np.maximum(_ZOOM_WIDTH, (tol / 4) / lip)
    while True:
        act = np.flatnonzero(b - a > enough)
        if act.size == 0:
            return
        P = _zoom_points(act.size)
        t = np.arange(1, P + 1) / (P + 1)
        width = b[act] - a[act]
        p = a[act, None] + width[:, None] * t[None, :]
        xs_, vs = _line_values(Q0[act], Q1[act], p)
        j = np.argmax(vs, axis=1)
        r = np.arange(act.size)
        best.offer(p[r, j], xs_[r, j], vs[r, j], act)
        h = width / (P + 1)
        a[act], b[act] = np.maximum(a[act], p[r, j] - h), np.minimum(b[act], p[r, j] + h)


def _scan_two_action_member(Qt: NDArray[np.float64], k: int, tol: float = 0.0
                            ) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]]:
    """``max_p val(R(p))`` per state for the two-action member ``k`` of a team of two.

    A grid over ``p``, then a batched zoom (:func:`_refine`) around each of the ``_PEAKS`` best local maxima
    of the grid (a kink peak between two grid points can score below a smooth rise elsewhere),
    each zoom to ``tol / 8`` of its bracket's maximum (``tol = 0``: to :data:`_ZOOM_WIDTH`).
    """
    S = Qt.shape[0]
    Q0, Q1 = np.take(Qt, 0, axis=1 + k), np.take(Qt, 1, axis=1 + k)
    grid = np.broadcast_to(np.linspace(0.0, 1.0, _GRID), (S, _GRID))
    xo, vals = _line_values(Q0, Q1, grid)
    padded = np.pad(vals, ((0, 0), (1, 1)), constant_values=-np.inf)
    peak = (vals >= padded[:, :-2]) & (vals >= padded[:, 2:])
    order = np.argsort(-np.where(peak, vals, -np.inf), axis=1, kind="stable")[:, :_PEAKS]   # (S, K)
    rows = np.repeat(np.arange(S), _PEAKS)
    g = order.reshape(-1)
    best = _Best(grid[rows, g].copy(), xo[rows, g], vals[rows, g])
    step = 1.0 / (_GRID - 1)
    _refine(Q0[rows], Q1[rows], np.clip(best.p - step, 0.0, 1.0), np.clip(best.p + step, 0.0, 1.0),
            best, tol)
    pick = np.arange(S) * _PEAKS + np.argmax(best.v.reshape(S, _PEAKS), axis=1)
    xk = np.stack([best.p[pick], 1.0 - best.p[pick]], axis=1)
    profile = [xk, best.x[pick]] if k == 0 else [best.x[pick], xk]
    return profile, _payoffs(Qt, profile).min(axis=1)


def improve_batch(Qt: NDArray[np.float64], incumbents: Sequence[NDArray[np.float64]], *,
                  mixes: bool, tol: float = 0.0) -> BatchImprovement:
    """Improve every state's strategies on its stage ``Qt[s]`` (shape ``(S, m_1, .., m_T, B)``).

    Alternating best responses from the incumbents; for a team of two with a two-action member
    (:func:`batch_improvable`) also the scan over that member's probability, followed by best
    responses from its best point.  ``mixes`` asks for the adversary mixes (Newton points);
    ``tol > 0`` (payoff units) lets the scan's zoom stop once it cannot gain ``tol / 8`` more.
    """
    inc = [_simplex_rows(np.asarray(x, dtype=np.float64)) for x in incumbents]
    best = list(inc)
    best_val = _payoffs(Qt, best).min(axis=1)
    cand, val = _local_search(Qt, inc, _LOCAL_ROUNDS)
    best_val = _keep_better(best, best_val, cand, val)
    dims = Qt.shape[1:-1]
    if batch_improvable(dims):
        scan, val = _scan_two_action_member(Qt, list(dims).index(2), tol)
        cand, val = _local_search(Qt, scan, 2)
        best_val = _keep_better(best, best_val, cand, val)
    S, B = Qt.shape[0], Qt.shape[-1]
    y = adversary_mixes(Qt, best) if mixes else np.full((S, B), 1.0 / B)
    return BatchImprovement(tuple(best), best_val, y)


def adversary_mixes(Qt: NDArray[np.float64], xs: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
    """An adversary mix per state that leaves no member a profitable deviation, shape ``(S, B)``.

    The matrix game whose rows are every member's actions, row ``(i, a_i)`` being ``R_i(a_i, .)``
    (the others at ``xs``): its adversary strategy ``y`` minimizes the best gain of any single
    member's deviation.  At a local optimum of the stage where several members mix, ``y`` is the
    multiplier of the constraints ``v <= g_b(x)`` (every member's support indifferent against it),
    which is what a Newton step needs; the dual of one member's best-response game alone need not
    make the others indifferent.  Used only to form Newton points (never in a bound).
    """
    rows = np.concatenate([_reduced(Qt, xs, i) for i in range(len(xs))], axis=1)
    if rows.shape[2] == 2 and rows.shape[1] <= _TWO_ROW_MAX_COLS:
        # two adversary actions: its game, transposed and negated, has two rows
        return _simplex_rows(two_row_strategies(-np.swapaxes(rows, 1, 2))[0])
    return solve_matrix_games(rows).adversary
