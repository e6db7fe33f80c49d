"""The bounds of one two-member region: the vertex-game relaxation, its tightening, and the exact
completion of a candidate ``x`` by LPs in ``y``.

For a region ``X'`` (a simplex of the first member's strategies, :class:`~.simplices.Region`) with a
box ``l <= y <= u``, the relaxation is the *vertex game* of :mod:`..relaxations.vertex` with the
region's vertices ``e_j`` for the first member and points ``w_k`` whose hull contains
``{y in Delta : l <= y <= u}`` for the second, payoffs ``G[(j, k), b] = e_j^T Q_b w_k``.  It is
certified by the adversary's multipliers alone: for every ``lambda`` in the simplex and every
feasible ``(x, y)``, ``min_b x^T Q_b y <= sum_b lambda_b x^T Q_b y <= max_{j, k} (G lambda)_{(j, k)}``
(the middle term is bilinear, so its maximum over a product of polytopes is at a pair of vertices),
evaluated with the vertex game's rounding margin (Neumaier & Shcherbina 2004).

Tightening.  *Optimality-based* (:meth:`RegionBounds.obbt`): over the vertex game's polytope
``{nu : G^T nu >= L}`` (``L`` the incumbent's value) LPs bound each barycentric weight from below
and each ``y(a_2)`` from both sides (:func:`..tightening.coordinate_ranges`, each bound re-derived
from the LP duals); lower bounds ``q`` on the barycentric weights replace the simplex by its
sub-simplex (:func:`~.simplices.shrink`).  *Feasibility-based* (:meth:`RegionBounds.tighten_y`):
for each ``b`` (and the parent's ``lambda``) ``c . y >= L`` with ``c(a_2) = max_j (e_j^T Q_b)(a_2)``;
since ``sum y = 1``, ``c . y <= c(a) y(a) + (1 - y(a)) max_{a' != a} c(a')`` bounds ``y(a)``, with
directed slack.  Whatever either cuts away scores below ``L``.

References
----------
.. [NS04] A. Neumaier and O. Shcherbina, "Safe bounds in linear and mixed-integer linear
   programming", Mathematical Programming 99 (2004) 283-296.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ...errors import SolverError
from ..lp import EPS, LPKernel
from ..primal import Primal
from ..relaxations import VertexRelaxation
from ..tightening import coordinate_ranges, tighten_simplex
from .local import LocalBound, local_bound
from .simplices import Region, shrink

__all__ = ["SLACK", "Relaxed", "RegionBounds", "Shrunk"]

#: Directed slack of the feasibility-based tightening, in normalized payoff units ([0, 1]); far
#: above the rounding of the O(1) sums it covers.
SLACK = 1e-12
# the y-box's own vertices are used while at most this many coordinates are free (else the
# simplex {y >= lo}, which contains it), and while there are at most this many of them
_Y_BOX_FREE = 8
_Y_BOX_VERTICES = 256
# a tightening round follows another while the last one shrank the region by this fraction
_OBBT_CONTINUE = 0.05
# optimality-based tightening rounds per region (repeated while the region keeps shrinking)
_OBBT_ROUNDS = 16
# multipliers kept for bounds without an LP (the incumbent's KKT multiplier, the centre's saddle)
_KEPT = 4


@dataclass(frozen=True, eq=False)
class Shrunk:
    """The outcome of :meth:`RegionBounds.obbt`: the tightened region (None when no point of it
    scores ``>= level``) and a sound bound on it (``inf`` when none was computed)."""

    region: Region | None
    bound: float = math.inf


@dataclass(frozen=True, eq=False)
class Relaxed:
    """A region's relaxation: its sound bound, multipliers, and the candidate ``x`` (or None)."""

    bound: float
    lam: NDArray[np.float64]
    x: NDArray[np.float64] | None


class RegionBounds:
    """Bounds and best responses on the normalized stage ``Qn`` in ``[0, 1]``, shape ``(m_1, m_2, B)``.

    The LPs are the vertex game's (:meth:`VertexRelaxation.solve`), whose rounding margin,
    ``4 (m1 m2 + 2 B + 4 max(m1, m2) + 10) eps`` for payoffs in ``[0, 1]``, covers the rounding
    here: ``G`` (``m1 m2`` products of three factors), the ``y``-vertices (``2 m2 eps`` in the
    1-norm), the region vertices' floats (``m1 eps``) and ``G @ lambda`` (``B`` terms).

    Attributes
    ----------
    primal
        The incumbent's keeper (:class:`..primal.Primal`): every profile evaluated here is offered.
    lps
        Linear programs solved (relaxations, best responses, tightening).
    """

    def __init__(self, Qn: NDArray[np.float64]) -> None:
        self.Q = Qn
        self.m1, self.m2, self.B = (int(d) for d in Qn.shape)
        self.vertex = VertexRelaxation(Qn)
        self.kernel = LPKernel()
        self.primal = Primal(Qn)
        self.lps = 0
        self.local: LocalBound | None = None
        self._centre: NDArray[np.float64] | None = None
        self.local_closes = 0
        self.multipliers: list[NDArray[np.float64]] = []

    @property
    def failures(self) -> int:
        """LPs HiGHS did not solve (a tightening skipped, or a parent's bound kept)."""
        return int(self.kernel.failures)

    # ---------------------------------------------------------------- exact completions
    def _game(self, G: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """The matrix game ``max_mu min_b mu^T G``: ``(mu, lambda)``, or None if the LP failed."""
        self.lps += 1
        res = self.vertex.solve(self.kernel, G)
        return None if res is None else (res[0], res[1])

    def game_bound(self, G: NDArray[np.float64]) -> float:
        """The vertex game ``G``'s sound bound under its LP's multipliers (``inf`` if the LP failed)."""
        res = self._solve(G)
        return math.inf if res is None else res[2]

    def known_bound(self, G: NDArray[np.float64]) -> float:
        """The vertex game ``G``'s sound bound under the kept multipliers (no LP; ``inf`` if none)."""
        return min((self.vertex.bound(G, lam) for lam in self.multipliers), default=math.inf)

    def _solve(self, G: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], float] | None:
        self.lps += 1
        return self.vertex.solve(self.kernel, G)

    def stationary(self, xs: list[NDArray[np.float64]], *, tol: float = 1e-12) -> bool:
        """Whether ``(x, y)`` satisfies the first-order (KKT) conditions of ``max v  s.t.
        v <= x^T Q_b y`` with *some* adversary multiplier (then a local ascent cannot move).

        With ``v = min_b x^T Q_b y`` and ``A`` the actions ``b`` within ``tol`` of it, the conditions
        ask for ``lambda`` in the simplex over ``A`` with ``(Q y) lambda <= v`` for every action of
        the first member and ``(x^T Q) lambda <= v`` for every action of the second (both are then
        equal to ``v`` on the strategies' supports, whose weighted sums are ``v``).  The least
        violation is the matrix game ``min_lambda max_rows R lambda``, ``R`` those ``m_1 + m_2``
        rows: one LP, whose sound bound is compared with ``v``.  Unlike
        :meth:`..primal.Primal.is_kkt_point`, which tries the one multiplier of the second
        member's best-response game, every multiplier is tried (at a kink of a pure best response
        the multipliers are not unique).  Used only to skip a polish that could not gain.
        """
        x, y = xs
        g = np.einsum("a,abc,b->c", x, self.Q, y)
        v = float(g.min())
        active = g <= v + tol
        R = np.vstack([np.einsum("abc,b->ac", self.Q, y), np.einsum("a,abc->bc", x, self.Q)])[:, active]
        res = self._solve(np.ascontiguousarray(R))
        if res is None or not res[2] <= v + tol:
            return False
        lam = np.zeros(self.B)
        lam[active] = res[1]
        self.keep(lam)   # the incumbent's multiplier bounds the regions around it
        return True

    def local_search(self, x: NDArray[np.float64], rounds: int, y: NDArray[np.float64] | None = None
                     ) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
        """Alternating exact best responses from ``x``: ``(value, x, y)``, never decreasing.

        ``y`` is first the exact LP best response to ``x`` (unless given: a best response already
        computed); a round stops as soon as the first member's best response gains nothing (the
        pair is then a fixed point), and a best-response LP that fails ends the search (the value
        returned is always that of the strategies returned; ``-inf`` when no LP was solved).
        """
        if y is None:
            res = self._game(np.einsum("a,abc->bc", x, self.Q))
            if res is None:
                return -math.inf, x, np.full(self.m2, 1.0 / self.m2)
            y = res[0]
        val = self.primal.value([x, y])
        for _ in range(rounds):
            rx = self._game(np.einsum("abc,b->ac", self.Q, y))
            if rx is None:
                break
            v1 = self.primal.value([rx[0], y])
            if v1 <= val + 1e-13:
                break
            x, val = rx[0], v1
            ry = self._game(np.einsum("a,abc->bc", x, self.Q))
            if ry is None:
                break
            v2 = self.primal.value([x, ry[0]])
            if v2 <= val + 1e-13:
                break
            y, val = ry[0], v2
        return val, x, y

    def recentre(self, x: NDArray[np.float64]) -> None:
        """Move the second-order local bound (:mod:`.local`) to ``x``; it is built when first used
        (a solve closed at the root never needs it)."""
        self._centre = x.copy()
        self.local = None

    def local_bound(self, region: Region) -> float:
        """The local bound on ``region`` (``inf`` without one, e.g. at a degenerate centre)."""
        if self._centre is not None:
            x, self._centre = self._centre, None
            R = np.einsum("a,abc->bc", x, self.Q)
            saddle = _pure_saddle(R)
            if saddle is not None:
                # both optimal mixes are pure: the multiplier is constant, the cubic bound linear,
                # and the vertex game under that multiplier (kept, no LP) bounds every region at
                # least as well
                lam = np.zeros(self.B)
                lam[saddle] = 1.0
                self.keep(lam)
                self.local = None
            else:
                res = self._game(R)
                self.local = None if res is None else local_bound(self.Q, x, res[0], res[1])
        return math.inf if self.local is None else self.local.bound(region.V)

    def keep(self, lam: NDArray[np.float64]) -> None:
        """Keep ``lam`` among the multipliers tried on every region (:meth:`known_bound`)."""
        self.multipliers = [lam, *self.multipliers[:_KEPT - 1]]

    # ---------------------------------------------------------------- relaxation
    def y_vertices(self, lo: NDArray[np.float64], up: NDArray[np.float64]) -> NDArray[np.float64]:
        """Points whose hull contains ``{y in Delta : lo <= y <= up}``: its vertices while at most
        ``_Y_BOX_FREE`` coordinates are free and they are at most ``_Y_BOX_VERTICES``, else the
        ``m_2`` vertices ``lo + (1 - sum lo) e_i`` of the simplex ``{y in Delta : y >= lo}`` (a
        superset; ``m 2^(m - 1)`` box vertices would make the relaxation's LPs large for little gain)."""
        if int((up > lo).sum()) <= _Y_BOX_FREE:
            W = self.vertex.vertices(lo, up)
            if 0 < W.shape[0] <= _Y_BOX_VERTICES:
                return W
        return lo[None, :] + (1.0 - float(lo.sum())) * np.eye(lo.size)

    def vertex_game(self, region: Region) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(W, G)``: the ``y``-points and ``G[(j, k), b] = v_j^T Q_b w_k``."""
        W = self.y_vertices(region.ylo, region.yup)
        return W, np.einsum("ja,abc,kb->jkc", region.V, self.Q, W).reshape(-1, self.B)

    def relax(self, region: Region, parent_lam: NDArray[np.float64] | None, level: float) -> Relaxed:
        """The region's certified bound; without an LP when the parent's ``lambda`` suffices.

        The candidate ``x`` is the ``x``-marginal ``sum_{j, k} nu_{jk} e_j`` of the LP's solution.
        """
        _, G = self.vertex_game(region)
        local = math.inf
        if parent_lam is not None:
            quick = min(self.vertex.bound(G, parent_lam), self.known_bound(G))
            if quick <= level:
                return Relaxed(quick, parent_lam, None)
            local = self.local_bound(region)
            if local <= level:
                self.local_closes += 1
                return Relaxed(local, parent_lam, None)
        res = self._game(G)
        if res is None:
            if parent_lam is None:
                raise SolverError("two-member stage: the root relaxation LP was not solved to optimality")
            # the parent's multipliers still give a sound bound; the region is split again later
            return Relaxed(self.vertex.bound(G, parent_lam), parent_lam, None)
        mu, lam = res
        x = np.clip(mu.reshape(self.m1, -1).sum(axis=1) @ region.V, 0.0, None)
        b = min(self.vertex.bound(G, lam), local)
        if parent_lam is not None:
            b = min(b, self.vertex.bound(G, parent_lam))
        return Relaxed(b, lam, x / x.sum())

    # ---------------------------------------------------------------- tightening
    def obbt(self, region: Region, level: float, prune: float = -math.inf) -> Shrunk:
        """Optimality-based tightening: the region itself when nothing moved, a smaller one, or None
        when no point of it scores ``>= level`` (see the module docstring).  The rounds stop early
        once the local bound (:mod:`.local`) or the vertex game's bound of the region is at most
        ``prune`` (the latter is returned: one LP that often saves a round of ``2 (m_1 + m_2)``).
        Only the lower ends of the barycentric weights are used (:func:`~.simplices.shrink`), and
        ends attained by an earlier LP's optimum are skipped (``skip_attained``)."""
        cur = region
        for _ in range(_OBBT_ROUNDS):
            if cur is not region:
                if self.local_bound(cur) <= prune:
                    break
                W, G = self.vertex_game(cur)
                bound = self.known_bound(G)
                if bound > prune:
                    bound = min(bound, self.game_bound(G))
                if bound <= prune:
                    return Shrunk(cur, bound)
            else:
                W, G = self.vertex_game(cur)
            # the vertex game's polytope has the product structure (region vertex j) x (w_k):
            # member 0's "vertices" are the barycentric unit vectors, member 1's the w_k
            live = [a for a in range(self.m2) if cur.yup[a] > cur.ylo[a]]
            # the second member's coordinates first: their LPs' optima often put no weight on
            # some region vertices, and then those weights' lower ends are skipped (attained)
            coords = [(1, a) for a in live] + [(0, j) for j in range(self.m1)]
            runs = self.kernel.runs
            seed = self._incumbent_weights(cur, W)
            ends = coordinate_ranges(self.vertex, self.kernel, [np.eye(self.m1), W], G, coords, level,
                                     lower_only=(0,), skip_attained=True,
                                     feasible=() if seed is None else (seed,))
            self.lps += self.kernel.runs - runs
            nl = len(live)
            low = np.array([0.0 if e is None else max(e[0], 0.0) for e in ends[nl:]])
            ylo, yup = cur.ylo.copy(), cur.yup.copy()
            for e, a in zip(ends[:nl], live, strict=True):
                if e is not None:
                    ylo[a] = max(ylo[a], e[0])
                    yup[a] = min(yup[a], e[1])
            if float(low.sum()) > 1.0 + 1e-9 or (ylo > yup).any() or not tighten_simplex(ylo, yup):
                return Shrunk(None)
            width0 = float((cur.yup - cur.ylo).sum())
            moved_x = float(low.sum())
            E = shrink(cur.E, low) if moved_x > 1e-6 else cur.E
            moved_y = width0 - float((yup - ylo).sum())
            if E is cur.E and moved_y <= 1e-12:
                break
            cur = Region(E, ylo, yup)
            if moved_x < _OBBT_CONTINUE and moved_y < _OBBT_CONTINUE * width0:
                break
        return Shrunk(cur)

    def _incumbent_weights(self, region: Region, W: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """The incumbent ``(x, y)`` as weights on the vertex game's profiles ``(j, k)``: ``x``'s
        barycentric weights in the region times the ``y``-point ``w_k = y`` (None when ``y`` is
        not one of the points or ``x`` is outside the region).  It scores the level, so it is a
        point of the tightening LPs' polytope (used only to skip LPs)."""
        if self.primal.best is None:
            return None
        x, y = self.primal.best
        hit = np.flatnonzero(np.abs(W - y).max(axis=1) <= 0.0)
        if hit.size == 0:
            return None
        try:
            alpha = np.linalg.solve(region.V.T, x)
        except np.linalg.LinAlgError:
            return None
        if not np.isfinite(alpha).all() or (alpha < -1e-12).any():
            return None
        alpha = np.clip(alpha, 0.0, None)
        mu = np.zeros((self.m1, W.shape[0]))
        mu[:, hit[0]] = alpha / alpha.sum()
        return mu.reshape(-1)

    def tighten_y(self, region: Region, level: float, lam: NDArray[np.float64] | None) -> Region | None:
        """Shrink the ``y``-box to the ``y`` that can score ``>= level`` with some ``x`` in the
        region (None when none can).  Sound for any ``lam``."""
        Wx = np.einsum("ja,abc->jcb", region.V, self.Q)       # (j, b, a2)
        C = Wx.max(axis=0)                                     # (B, m2): max over the vertices
        if lam is not None and lam.sum() > 0:
            lw = lam / lam.sum()
            C = np.vstack([C, np.einsum("c,jcb->jb", lw, Wx).max(axis=0)])
        lo, up = region.ylo.copy(), region.yup.copy()
        for _ in range(3):
            before = float((up - lo).sum())
            for c in C:
                if not _tighten_row(c, level, lo, up) or not tighten_simplex(lo, up):
                    return None
            if float((up - lo).sum()) > 0.9 * before:
                break
        return Region(region.E, lo, up)


def _tighten_row(c: NDArray[np.float64], level: float, lo: NDArray[np.float64],
                 up: NDArray[np.float64]) -> bool:
    """Apply ``c . y >= level`` to the box in place; False when no ``y`` of the box meets it.

    With ``M_a = max_{a' != a, up(a') > 0} c(a')``: ``c(a) t + M_a (1 - t) >= level`` for
    ``t = y(a)``.  Numerators get ``+ slack``, denominators ``- slack`` (directed), so the
    computed bound is looser than the exact one.
    """
    live = up > 0
    cl = np.where(live, c, -math.inf)
    if float(cl.max()) < level - SLACK:
        return False
    order = np.argsort(-cl)
    top1, top2 = cl[order[0]], (cl[order[1]] if c.size > 1 else -math.inf)
    M = np.where(np.arange(c.size) == order[0], top2, top1)
    for a in range(c.size):
        if not live[a] or not math.isfinite(M[a]):
            continue
        ca, Ma = float(c[a]), float(M[a])
        den_up = Ma - ca - SLACK
        if den_up > 0:   # t <= (M - L) / (M - c)
            t = (Ma - level + SLACK) / den_up * (1 + 4 * EPS)
            if t < up[a]:
                up[a] = max(t, 0.0)
        den_lo = ca - Ma - SLACK
        if den_lo > 0:   # t >= (L - M) / (c - M)
            t = (level - Ma - SLACK) / (ca - Ma + SLACK) * (1 - 4 * EPS)
            if t > lo[a]:
                lo[a] = min(t, 1.0)
    return bool((lo <= up).all())


def _pure_saddle(R: NDArray[np.float64], tol: float = 1e-12) -> int | None:
    """The adversary's action ``b`` of a pure saddle point of ``max_y min_b y^T R[:, b]`` (an
    entry that is, to ``tol``, the smallest of its row and the largest of its column), or None.

    Used only to choose between bounds (every multiplier gives a sound one)."""
    a = int(np.argmax(R.min(axis=1)))
    row = R[a]
    for b in np.flatnonzero(row <= float(row.min()) + tol):
        if float(row[b]) >= float(R[:, b].max()) - tol:
            return int(b)
    return None
