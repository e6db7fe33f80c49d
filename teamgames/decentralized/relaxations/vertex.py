"""The vertex game: the convex-hull relaxation of the stage problem on a box, certified by multipliers.

The matrix game between the team, choosing a distribution over *products of vertices* of the
members' polytopes ``{x_i in Delta(m_i) : l_i <= x_i <= u_i}``, and the adversary.  It never exceeds
the McCormick/RLT bound (:mod:`.mccormick`, which bounds the boxes too thin for the vertex
enumeration) and is certified by the adversary's multipliers alone (Rikun 1997).  It implements
:class:`~.protocol.Relaxation`, with optimality-based tightening (:func:`..tightening.tighten_box`).

References
----------
.. [Rik97] A. D. Rikun, "A convex envelope formula for multilinear functions", Journal of Global
   Optimization 10 (1997) 425-437.
.. [She97] H. D. Sherali, "Convex envelopes of multilinear functions over a unit hypercube and over
   special discrete sets", Acta Mathematica Vietnamica 22 (1997) 245-270.
"""

from __future__ import annotations

import itertools
import math
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ...errors import SolverError
from ...matrix_game import solve_matrix_game, two_column_strategies
from ..lp import EPS, LPKernel
from ..symmetry import Order
from .mccormick import McCormickRelaxation
from .obbt import tighten_box
from .protocol import NodeBound, Tightened

__all__ = ["VertexRelaxation"]

_INF = math.inf
# stages whose boxes can have more vertex profiles than this solve the vertex game of a box with
# that many profiles (ranked by the parent's multipliers) and add the violated ones, for at most
# _GENERATION_ROUNDS rounds: the LPs' time grows with their columns (3 x 4 boxes: up to 1,728)
_RESTRICTED_COLUMNS = 320
_GENERATION_ROUNDS = 4
#: Vertex games with two columns and at most this many rows are solved in closed form.
_CLOSED_FORM_ROWS = 8


class VertexRelaxation:
    """The convex-hull relaxation of one stage problem on a box: the vertex game.

    On a box, each member's feasible set ``P_i = {x_i in Delta(m_i) : l_i <= x_i <= u_i}`` is a
    polytope, and the closed convex hull of the product set ``{x_1 (x) .. (x) x_T : x_i in P_i}`` is
    the convex hull of the products of vertices ``v_1 (x) .. (x) v_T`` (the map is multilinear, so a
    product of convex combinations is a convex combination of vertex products).  Relaxing the joint
    play to that hull gives the matrix game ``G[k, b] = g_b(v^k)`` between the team, choosing a
    distribution ``mu`` over vertex profiles ``k``, and the adversary.  Its value is the tightest
    bound any convex relaxation of the joint play can give (it never exceeds the McCormick/RLT
    bound), and it is certified by the adversary's side alone: for *every* ``lambda`` in the
    simplex over the adversary's actions and every ``x`` in the box,

    .. math::

        \\min_b g_b(x) \\le \\sum_b \\lambda_b g_b(x) \\le \\max_k \\sum_b \\lambda_b G[k, b],

    the last step because ``sum_b lambda_b g_b`` is multilinear in ``(x_1, .., x_T)``, so its maximum
    over ``P_1 x .. x P_T`` is attained at a product of vertices (Rikun 1997; the vertex-polyhedral
    property of multilinear functions, Sherali 1997).  The LP gives the best ``lambda``; any
    other (e.g. the parent node's, the hint) gives a valid bound without an LP.

    Soundness against rounding: every vertex has ``m_i - 1`` coordinates equal to box bounds
    (stored exactly) and one computed as ``1 - sum`` (error at most ``m_i eps``), and candidates up
    to ``1e-12`` outside the box are kept (extra points only enlarge the maximum), so every true
    vertex is within ``2 m_i eps`` (1-norm) of a computed one; the objective is Lipschitz with
    constant ``max |Q|`` per member in the 1-norm on the simplices.  The contraction ``G`` sums
    ``J`` products of ``T + 1`` factors, and ``G lambda`` with a float-normalized ``lambda`` adds
    ``2 B`` roundings; the margin :attr:`margin` covers all of these (Higham, section 3.1) with a
    factor four to spare.  Boxes too thin for the vertex enumeration (a member's box meets the
    simplex only within rounding) are bounded by the McCormick/RLT LP.
    """

    name = "vertex"

    def __init__(self, Qt: NDArray[np.float64], orders: Sequence[Order] = ()) -> None:
        self.Qt = Qt
        self.dims = tuple(int(d) for d in Qt.shape[:-1])
        self.T = len(self.dims)
        self.B = int(Qt.shape[-1])
        self.J = math.prod(self.dims)
        self.qmin, self.qmax = float(Qt.min()), float(Qt.max())
        qabs = float(np.abs(Qt).max())
        self.margin = 4.0 * (self.J + self.T + 2 * self.B + 2 * self.T * max(self.dims) + 8) * EPS * qabs
        self.orders = tuple(orders)
        self._patterns: dict[int, tuple[NDArray[np.bool_], NDArray[np.int64]]] = {}
        for m in set(self.dims):
            bits = np.array(list(itertools.product((False, True), repeat=max(m - 1, 0))),
                            dtype=bool).reshape(-1, max(m - 1, 0))
            masks, free = [], []
            for j in range(m):
                masks.append(np.insert(bits, j, False, axis=1))
                free.append(np.full(bits.shape[0], j))
            self._patterns[m] = (np.concatenate(masks), np.concatenate(free))
        # per game shape (K, B): the LP's constant arrays (column starts, row indices, cost,
        # column and row bounds) and a buffer for its values
        self._index: dict[tuple[int, int], tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.float64],
                                                 NDArray[np.float64], NDArray[np.float64],
                                                 NDArray[np.float64], NDArray[np.float64]]] = {}
        self._integrality: dict[int, NDArray[np.int32]] = {}
        self._mccormick: McCormickRelaxation | None = None

    def vertices(self, lo: NDArray[np.float64], up: NDArray[np.float64]) -> NDArray[np.float64]:
        """The vertices of ``{x : lo <= x <= up, sum x = 1}`` (plus near-duplicates), one per row."""
        m = lo.size
        if m == 1:
            return np.ones((1, 1))
        mask, free = self._patterns[m]
        X = np.where(mask, up, lo)
        rows = np.arange(X.shape[0])
        X[rows, free] = 0.0
        X[rows, free] = 1.0 - X.sum(axis=1)
        xf = X[rows, free]
        keep = (xf >= lo[free] - 1e-12) & (xf <= up[free] + 1e-12)
        X = X[keep]
        if X.shape[0] < 2:
            return X
        # drop exact duplicates (degenerate vertices are found from several patterns)
        order = np.lexsort(X.T[::-1])
        X = X[order]
        first = np.concatenate([[True], (X[1:] != X[:-1]).any(axis=1)])
        return X[first]

    def game(self, lows: Sequence[NDArray[np.float64]], ups: Sequence[NDArray[np.float64]]
             ) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]] | None:
        """The vertices of each member's box and the vertex game ``G``, shape ``(K, B)``.

        None when some member's box yields no vertex (it meets the simplex only within rounding).
        """
        Vs = [self.vertices(lo, up) for lo, up in zip(lows, ups, strict=True)]
        if any(V.shape[0] == 0 for V in Vs):
            return None
        G = self.Qt
        for V in Vs:  # contracting the leading action axis appends that member's vertex axis last
            G = np.tensordot(G, V, axes=([0], [1]))
        # axes are now (b, k_1, .., k_T)
        return Vs, np.ascontiguousarray(np.moveaxis(G, 0, -1).reshape(-1, self.B))

    def size(self) -> int:
        """An upper bound on the number of vertex profiles of any box.

        A vertex of ``{x : l <= x <= u, sum x = 1}`` lies on an edge of the box ``[l, u]`` that the
        hyperplane ``sum x = 1`` cuts, and a hyperplane cuts at most ``ceil(m/2) C(m, floor(m/2))``
        edges of an ``m``-cube (O'Neil 1971; a box is combinatorially a cube): 6 for ``m = 3``, 12
        for ``m = 4``, where the ``m 2^(m-1)`` patterns of :meth:`vertices` number 12 and 32.
        """
        return math.prod(-(-m // 2) * math.comb(m, m // 2) if m > 1 else 1 for m in self.dims)

    def bound(self, G: NDArray[np.float64], lam: NDArray[np.float64]) -> float:
        """The rounding-safe bound ``max_k sum_b lambda_b G[k, b]`` for any nonnegative ``lam``."""
        lam = np.clip(lam, 0.0, None)
        s = float(lam.sum())
        if not s > 0:
            return _INF
        return float((G @ (lam / s)).max()) + self.margin

    def continuous(self, n: int) -> NDArray[np.int32]:
        """HiGHS' integrality vector of ``n`` continuous columns (cached)."""
        arr = self._integrality.get(n)
        if arr is None:
            arr = self._integrality[n] = np.zeros(n, dtype=np.int32)
        return arr

    def solve(self, lp: LPKernel, G: NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], float] | None:
        """The vertex game's LP: ``(mu, lambda, safe bound)``, or None if HiGHS failed.

        ``max v  s.t.  v <= sum_k mu_k G[k, b]  for all b,  sum mu = 1,  mu >= 0`` (``B + 1`` rows,
        so the simplex bases stay tiny however many vertex profiles there are); the adversary's
        ``lambda`` is read from the row duals and certified by :meth:`bound`.  When HiGHS does not
        report optimal, :func:`teamgames.matrix_game.solve_matrix_game` solves the same game; with
        two adversary actions (and at most ``_CLOSED_FORM_ROWS`` rows) the game is solved in closed
        form instead (:func:`teamgames.matrix_game.two_column_strategies`).
        """
        K, B = G.shape
        if B == 2 and K <= _CLOSED_FORM_ROWS:   # two adversary actions: both strategies, no LP
            mu, lam = two_column_strategies(G)
            bound = self.bound(G, lam)
            if not math.isfinite(bound):
                lp.failures += 1
                return None
            return mu, lam, bound
        hs = lp.highspy
        idx = self._index.get((K, B))
        if idx is None:
            inf = lp.inf
            start = (np.arange(K + 1) * (B + 1)).astype(np.int32)
            index = np.concatenate([np.tile(np.arange(B + 1), K), np.arange(B)]).astype(np.int32)
            cost = np.zeros(K + 1)
            cost[K] = 1.0
            idx = self._index[K, B] = (
                start, index, cost, np.concatenate([np.zeros(K), [-inf]]), np.concatenate([np.ones(K), [inf]]),
                np.concatenate([np.full(B, -inf), [1.0]]), np.concatenate([np.zeros(B), [1.0]]))
        # column-wise: K columns mu_k with entries -G[k, :] and 1, then the column v
        vals = np.empty(K * (B + 1) + B)
        grid = vals[:K * (B + 1)].reshape(K, B + 1)
        np.negative(G, out=grid[:, :B])
        grid[:, B] = 1.0
        vals[K * (B + 1):] = 1.0
        h = lp.highs
        h.clearSolver()
        h.passModel(K + 1, B + 1, K * (B + 1) + B, int(hs.MatrixFormat.kColwise),
                    int(hs.ObjSense.kMaximize), 0.0, idx[2], idx[3], idx[4], idx[5], idx[6],
                    idx[0], idx[1], vals, self.continuous(K + 1))
        h.run()
        if lp.optimal():
            sol = h.getSolution()
            mu = np.asarray(sol.col_value, dtype=np.float64)[:K]
            lam = np.abs(np.asarray(sol.row_dual, dtype=np.float64)[:B])
        else:
            # HiGHS gave up (status unknown on nearly degenerate payoffs): the vertex game is a
            # matrix game, so the shared matrix-game kernel (its own simplex, checked by the duality
            # gap) supplies the multipliers instead; the bound below certifies them either way
            try:
                mg = solve_matrix_game(G)
            except SolverError:
                return None
            assert mg.adversary is not None
            mu, lam = mg.team, mg.adversary
        mu = np.clip(mu, 0.0, None)
        s = float(mu.sum())
        mu = mu / s if s > 0 else np.full(K, 1.0 / K)
        bound = self.bound(G, lam)
        if not math.isfinite(bound):
            lp.failures += 1
            return None
        return mu, lam, bound

    def joint(self, Vs: Sequence[NDArray[np.float64]], mu: NDArray[np.float64]) -> NDArray[np.float64]:
        """The joint distribution ``sum_k mu_k v^k_1 (x) .. (x) v^k_T``, flat (length J)."""
        W = mu.reshape([V.shape[0] for V in Vs])
        for V in Vs:  # consume the leading vertex axis, append that member's action axis
            W = np.tensordot(W, V, axes=([0], [0]))
        return np.asarray(W, dtype=np.float64).reshape(-1)

    def bound_box(self, lp: LPKernel, lows: Sequence[NDArray[np.float64]],
                  ups: Sequence[NDArray[np.float64]], hint: object, level: float) -> NodeBound | None:
        """The vertex game's bound; the parent's multipliers (``hint``) first, pruning without an LP
        when they already bound the box at or below ``level``."""
        game = self.game(lows, ups)
        if game is None:  # a box too thin for the vertex enumeration
            if self._mccormick is None:
                self._mccormick = McCormickRelaxation(self.Qt, self.orders)
            res = lp.solve(self._mccormick.build(lows, ups), safe=True)
            return None if res is None else NodeBound(res.bound, res.z[:self.J], None)
        Vs, G = game
        if hint is not None:
            quick = self.bound(G, np.asarray(hint, dtype=np.float64))
            if quick <= level:
                return NodeBound(quick, None, hint)
        if hint is not None and G.shape[0] > _RESTRICTED_COLUMNS and self.size() > _RESTRICTED_COLUMNS:
            res_v = self.solve_by_columns(lp, G, np.asarray(hint, dtype=np.float64))
        else:
            res_v = self.solve(lp, G)
        if res_v is None:
            return None
        mu, lam, bnd = res_v
        return NodeBound(bnd, self.joint(Vs, mu), lam)

    def solve_by_columns(self, lp: LPKernel, G: NDArray[np.float64], lam0: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64], float] | None:
        """The vertex game by column generation: :meth:`solve` on the profiles scoring best against
        ``lam0`` (the parent's multipliers), then again with the profiles that beat the restricted
        optimum's multipliers added, until none does (at most ``_GENERATION_ROUNDS`` rounds).

        The bound is :meth:`bound` over *every* profile, so it is sound after any round; when no
        profile outside the restricted game beats its multipliers, they are optimal for the whole
        game too (the restricted optimum satisfies the whole game's optimality conditions).
        """
        K = G.shape[0]
        cols = np.sort(np.argpartition(-(G @ np.clip(lam0, 0.0, None)), _RESTRICTED_COLUMNS)[:_RESTRICTED_COLUMNS])
        res = None
        solved = cols
        for _ in range(_GENERATION_ROUNDS):
            res = self.solve(lp, G[cols])
            if res is None:
                return self.solve(lp, G)
            solved = cols  # the profiles of the game just solved (cols may grow below)
            mu_c, lam, _ = res
            score = G @ (lam / max(float(lam.sum()), 1e-300))
            inside = float(score[cols].max())
            outside = np.setdiff1d(np.flatnonzero(score > inside + 1e-13), cols)
            if outside.size == 0:
                break
            if cols.size + outside.size >= K:
                return self.solve(lp, G)
            keep = outside[np.argsort(-score[outside])[:_RESTRICTED_COLUMNS]]
            cols = np.union1d(cols, keep)
        assert res is not None
        mu_c, lam, _ = res
        mu = np.zeros(K)
        mu[solved] = mu_c
        bound = self.bound(G, lam)
        if not math.isfinite(bound):
            lp.failures += 1
            return None
        return mu, lam, bound

    def tighten(self, lp: LPKernel, lows: Sequence[NDArray[np.float64]],
                ups: Sequence[NDArray[np.float64]], level: float) -> Tightened:
        """Optimality-based bound tightening against ``level`` (:func:`.tightening.tighten_box`)."""
        return tighten_box(self, lp, lows, ups, level)
