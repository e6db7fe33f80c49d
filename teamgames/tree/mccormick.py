r"""The McCormick-RLT relaxation of TME's bilinear program on a box: one warm-started HiGHS model.

On a box ``[lo, hi]`` of the sequence variables each product ``w = a b`` met at a leaf is relaxed by
its McCormick envelope (McCormick 1976, "Computability of global solutions to factorable nonconvex
programs", Math. Programming 10)

.. math::

    l_a b + l_b a - w \le l_a l_b, \quad u_a b + u_b a - w \le u_a u_b, \quad
    w - u_a b - l_b a \le -u_a l_b, \quad w - l_a b - u_b a \le -l_a u_b,

and every product is boxed by ``[l_a l_b, u_a u_b]``; with the dual rows ``F^T v <= M (x, w)`` and
the plan and RLT rows of :mod:`teamgames.tree.bilinear`, the LP ``max f.v`` bounds the box's best
value from above.  At the root it is at least TMECor: its products contain every distribution over
pairs of pure plans.

**One model per search.**  The LP's structure is the same on every box: only column bounds, the
envelopes' coefficients and right-hand sides change.  :class:`BoxRelaxation` keeps one
``highspy.Highs`` model, changes what differs from the box last loaded (``changeColsBounds``,
``changeCoeff``, ``changeRowsBounds``) and starts HiGHS's dual simplex from the basis of the box's
parent (Bixby 2002, "Solving real-world linear programs", Operations Research 50: warm-started dual
simplex after bound changes is the workhorse of branch-and-bound).

**Certificate.**  The bound returned is not the LP's reported value but the Lagrangian bound of
Neumaier and Shcherbina (2004, "Safe bounds in linear and mixed-integer linear programming", Math.
Programming 99), valid for any multipliers (here HiGHS's row duals, sign-clipped), every variable
being boxed (``|v| <= sum_z |c_z| + 1``, which the bottom-up solution meets, so the LP's value is
unchanged), recomputed in numpy from the box's own data.  A margin covers (i) the rounding of that
evaluation, ``gamma_k`` times the sum of the absolute values of its terms, (ii) the rounding of the
envelopes' right-hand sides (products of numbers in ``[0, 1]``: a true product point violates a row
by at most ``8u``, weighted by the row's multiplier) and (iii) the rounding of ``c_z``.  So the
bound does not depend on where the simplex started: a warm start changes the work, not the bound's
validity.  A box HiGHS reports infeasible from a warm start is solved again cold before it is
dropped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import highspy
import numpy as np
from numpy.typing import NDArray

from ..errors import SolverError
from .bilinear import BilinearProgram, gamma

__all__ = ["BoxRelaxation", "Relaxed"]

_U = 2.0 ** -53
_INF = highspy.kHighsInf


@dataclass(frozen=True, eq=False)
class Relaxed:
    """The relaxation of one box: its proven bound, its point and where it violates the products."""

    upper: float  # the proven bound of the box (of the team's value, a maximum)
    lp_value: float  # HiGHS's reported optimum (not used as a bound)
    x: NDArray[np.float64]  # the relaxation's sequence variables (joint vector), clipped to the box
    violation: NDArray[np.float64]  # |w - x_a x_b| weighted by the product's sum |c_z|
    basis: Any  # the optimal basis (a highspy.HighsBasis), to warm-start the box's children
    iterations: int


class BoxRelaxation:
    """The McCormick-RLT LP of a bilinear program, one persistent HiGHS model (module docstring).

    Parameters
    ----------
    P
        The bilinear program (:func:`~teamgames.tree.bilinear.bilinear_program`).
    lo, hi
        The box first loaded (the root box).
    """

    def __init__(self, P: BilinearProgram, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> None:
        self.P = P
        n_x, nz, nv = P.n_x, P.n_x + P.n_products, P.F.shape[0]
        self.n_col = nz + nv
        mcp = np.flatnonzero(P.pair_weight > 0)  # envelopes for the products met at a leaf
        self._a, self._b, self._w = P.pair_a[mcp], P.pair_b[mcp], n_x + mcp
        self._mcp = mcp
        self.n_top, self.n_mc, self.n_eq = P.top.shape[0], 4 * mcp.size, P.A_eq.shape[0]
        self.cost = np.concatenate([np.zeros(nz), -P.f])
        self._lo, self._hi = lo.copy(), hi.copy()
        cb, ca, rhs = self._envelopes(lo, hi)
        r4 = np.arange(self.n_mc)
        self._rb, self._ra, self._rw = np.repeat(self._b, 4), np.repeat(self._a, 4), np.repeat(self._w, 4)
        self._cw = np.tile([-1.0, -1.0, 1.0, 1.0], mcp.size)
        import scipy.sparse as sp

        mc = sp.csr_array((np.concatenate([cb, ca, self._cw]),
                           (np.concatenate([r4] * 3), np.concatenate([self._rb, self._ra, self._rw]))),
                          shape=(self.n_mc, self.n_col))
        A = sp.vstack([P.top, mc, P.A_eq], format="csc")
        # the McCormick coefficients' positions among A's stored entries: rows [n_top, n_top + n_mc)
        self._topT, self._eqT = P.top.T.tocsr(), P.A_eq.T.tocsr()
        self._abs_topT, self._abs_eqT = abs(self._topT), abs(self._eqT)
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = self.n_col, A.shape[0]
        zlo, zhi = self._col_bounds(lo, hi)
        lp.col_cost_, lp.col_lower_, lp.col_upper_ = self.cost, zlo, zhi
        lp.row_lower_ = np.concatenate([np.full(self.n_top + self.n_mc, -_INF), P.g])
        lp.row_upper_ = np.concatenate([np.zeros(self.n_top), rhs, P.g])
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
        h = highspy.Highs()
        h.silent()
        for key, val in (("solver", "simplex"), ("presolve", "off"), ("threads", 1)):
            h.setOptionValue(key, val)
        if h.passModel(lp) != highspy.HighsStatus.kOk:
            raise SolverError("uncorrelated: HiGHS refused the McCormick relaxation", status="passModel")
        self.h = h
        self._cb, self._ca, self._rhs = cb, ca, rhs
        self._zlo, self._zhi = zlo, zhi

    def _envelopes(self, lo: NDArray[np.float64], hi: NDArray[np.float64]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The envelope rows' coefficients on ``b`` and on ``a`` and their right-hand sides."""
        la, ua, lb, ub = lo[self._a], hi[self._a], lo[self._b], hi[self._b]
        cb = np.stack([la, ua, -ua, -la], axis=1).ravel()
        ca = np.stack([lb, ub, -lb, -ub], axis=1).ravel()
        rhs = np.stack([la * lb, ua * ub, -ua * lb, -la * ub], axis=1).ravel()
        return cb, ca, rhs

    def _col_bounds(self, lo: NDArray[np.float64], hi: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Column bounds: the box, the products' boxes widened by ``2u`` (so that the rounded corner
        products hold every true product) and ``|v| <= v_bound``."""
        P, nv = self.P, self.P.F.shape[0]
        lo = np.minimum(lo, hi)
        zlo = np.concatenate([lo, lo[P.pair_a] * lo[P.pair_b] * (1 - 2 * _U), np.full(nv, -P.v_bound)])
        zhi = np.concatenate([hi, hi[P.pair_a] * hi[P.pair_b] * (1 + 2 * _U), np.full(nv, P.v_bound)])
        return zlo, zhi

    def _load(self, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> None:
        """Change the model from the box last loaded to ``[lo, hi]`` (only what differs)."""
        changed = (lo != self._lo) | (hi != self._hi)
        if not changed.any():
            return
        h = self.h
        cb, ca, rhs = self._envelopes(lo, hi)
        rows = np.flatnonzero((cb != self._cb) | (ca != self._ca) | (rhs != self._rhs))
        for r in rows.tolist():
            i = self.n_top + r
            h.changeCoeff(i, int(self._rb[r]), float(cb[r]))
            h.changeCoeff(i, int(self._ra[r]), float(ca[r]))
        if rows.size:
            h.changeRowsBounds(  # type: ignore[attr-defined]  # in highspy, not in its stubs
                rows.size, (self.n_top + rows).astype(np.int32), np.full(rows.size, -_INF), rhs[rows])
        zlo, zhi = self._col_bounds(lo, hi)
        cols = np.flatnonzero((zlo != self._zlo) | (zhi != self._zhi))
        if cols.size:
            h.changeColsBounds(cols.size, cols.astype(np.int32), zlo[cols], zhi[cols])
        self._lo, self._hi, self._cb, self._ca, self._rhs = lo.copy(), hi.copy(), cb, ca, rhs
        self._zlo, self._zhi = zlo, zhi

    def _run(self, basis: Any) -> highspy.HighsModelStatus:
        h = self.h
        if basis is not None:
            h.setBasis(basis)
        h.run()
        status = h.getModelStatus()
        if status != highspy.HighsModelStatus.kOptimal and basis is not None:
            h.clearSolver()  # a warm start that did not end at an optimum: confirm cold
            h.run()
            status = h.getModelStatus()
        return status

    def solve(self, lo: NDArray[np.float64], hi: NDArray[np.float64], *, basis: Any = None
              ) -> Relaxed | None:
        """The relaxation of the box ``[lo, hi]`` and its safe bound (None: the box is infeasible).

        ``basis`` (a :attr:`Relaxed.basis`, e.g. the parent box's) warm-starts the simplex; the
        bound's validity does not depend on it.
        """
        self._load(lo, hi)
        status = self._run(basis)
        if status == highspy.HighsModelStatus.kInfeasible:
            return None
        if status != highspy.HighsModelStatus.kOptimal:
            raise SolverError("uncorrelated: HiGHS did not solve a McCormick relaxation",
                              status=self.h.modelStatusToString(status))
        sol = self.h.getSolution()
        z = np.asarray(sol.col_value, dtype=np.float64)
        y = np.asarray(sol.row_dual, dtype=np.float64)
        upper = self.safe_bound(y)
        P = self.P
        x = np.clip(z[:P.n_x], self._zlo[:P.n_x], self._hi)
        viol = np.abs(z[P.n_x:P.n_x + P.n_products] - x[P.pair_a] * x[P.pair_b]) * P.pair_weight
        info = self.h.getInfo()
        return Relaxed(upper=upper, lp_value=-float(info.objective_function_value), x=x, violation=viol,
                       basis=self.h.getBasis(), iterations=int(info.simplex_iteration_count))

    def safe_bound(self, y: NDArray[np.float64]) -> float:
        """The Neumaier-Shcherbina bound of the loaded box from row multipliers ``y`` (any values).

        For the minimization of ``cost.z`` (``cost = -f`` on ``v``) with rows ``A z <= r`` (top and
        envelopes, multipliers clipped to ``<= 0``), ``A_eq z = g`` and the columns boxed,
        ``cost.z >= y.(r, g) + sum_j min(red_j zlo_j, red_j zhi_j)`` with ``red = cost - A^T y``;
        the team's value is at most minus that, plus the margin of the module docstring.
        """
        P, nt, nm = self.P, self.n_top, self.n_mc
        yt = np.minimum(y[:nt], 0.0)
        ym = np.minimum(y[nt:nt + nm], 0.0)
        ye = y[nt + nm:]
        n = self.n_col
        coef = np.concatenate([self._cb, self._ca, self._cw])
        cols = np.concatenate([self._rb, self._ra, self._rw])
        ym3 = np.concatenate([ym, ym, ym])
        aty = (self._topT @ yt + self._eqT @ ye + np.bincount(cols, weights=coef * ym3, minlength=n))
        abs_aty = (self._abs_topT @ np.abs(yt) + self._abs_eqT @ np.abs(ye)
                   + np.bincount(cols, weights=np.abs(coef * ym3), minlength=n))
        red = self.cost - aty
        zlo, zhi = self._zlo, self._zhi
        terms = np.concatenate([ym * self._rhs, ye * P.g, np.minimum(red * zlo, red * zhi)])
        bound = -float(terms.sum())
        scale = np.maximum(np.abs(zlo), np.abs(zhi))
        absum = float(np.abs(terms).sum()) + float(scale @ (np.abs(self.cost) + abs_aty))
        k = nt + nm + self.n_eq + n + 4
        margin = 2.0 * gamma(k) * absum + 8 * _U * float(np.abs(ym).sum()) + P.c_error
        return bound + margin + 1e-300
