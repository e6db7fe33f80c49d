"""The LP kernel of the decentralized solver: one quiet HiGHS instance per thread, status checks,
and bounds derived from the LP duals that hold whatever the solver returned.

Soundness against rounding.  An LP optimum is never trusted: for ``max c z`` over
``row_lo <= A z <= row_hi``, ``col_lo <= z <= col_hi`` and *any* multipliers ``y``, weak duality gives

.. math::

    c z \\le \\sum_r \\max_{t \\in [lo_r, hi_r]} y_r t
          + \\sum_j \\max_{z_j \\in [lo_j, hi_j]} (c - A^T y)_j z_j ,

evaluated from HiGHS' row duals with a margin covering the floating-point error of the evaluation
(:func:`safe_dual_bound`; the approach of Neumaier & Shcherbina 2004).

References
----------
.. [NS04] A. Neumaier and O. Shcherbina, "Safe bounds in linear and mixed-integer linear
   programming", Mathematical Programming 99 (2004) 283-296.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["EPS", "CSRMatrix", "LPProblem", "LPSolution", "LPKernel", "quiet_highs", "safe_dual_bound"]

#: Unit roundoff of float64 arithmetic.
EPS = float(np.finfo(np.float64).eps)
_INF = math.inf


class CSRMatrix:
    """A CSR matrix as plain arrays (what HiGHS takes), with each entry's row for ``A^T y``."""

    __slots__ = ("indptr", "indices", "data", "shape", "row_of")

    def __init__(self, indptr: NDArray[np.int32], indices: NDArray[np.int32], data: NDArray[np.float64],
                 shape: tuple[int, int], row_of: NDArray[np.int64] | None = None) -> None:
        self.indptr, self.indices, self.data, self.shape = indptr, indices, data, shape
        self.row_of = (np.repeat(np.arange(shape[0]), np.diff(indptr)) if row_of is None else row_of)

    def rmatvec(self, y: NDArray[np.float64], *, absolute: bool = False) -> NDArray[np.float64]:
        """``A^T y`` (or ``|A|^T |y|``)."""
        if absolute:
            w = np.abs(self.data) * np.abs(y)[self.row_of]
        else:
            w = self.data * y[self.row_of]
        return np.asarray(np.bincount(self.indices, weights=w, minlength=self.shape[1]), dtype=np.float64)


@dataclass(frozen=True, eq=False)
class LPProblem:
    """``max c z  s.t.  row_lo <= A z <= row_hi,  col_lo <= z <= col_hi`` (infinite sides allowed)."""

    c: NDArray[np.float64]
    A: CSRMatrix
    row_lo: NDArray[np.float64]
    row_hi: NDArray[np.float64]
    col_lo: NDArray[np.float64]
    col_hi: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LPSolution:
    """A primal point ``z`` and a bound on the optimum (rounding-safe when asked for)."""

    z: NDArray[np.float64]
    bound: float


_HIGHS = threading.local()


def quiet_highs() -> Any:
    """This thread's HiGHS instance, created with its start-up banner kept off standard output.

    HiGHS prints a banner from C++ when an instance is created, before any option can silence
    it; on the CLI that would corrupt ``--format json`` output.  The file descriptor is redirected
    to the null device while the instance is created (C buffers flushed before restoring).  One
    instance per thread is reused by every LP of that thread.
    """
    h = getattr(_HIGHS, "instance", None)
    if h is not None:
        return h
    import ctypes
    import os
    import sys

    import highspy

    sys.stdout.flush()
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("log_to_console", False)
        try:
            ctypes.CDLL(None).fflush(None)
        except (OSError, AttributeError):  # pragma: no cover - no C library to flush
            pass
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)
    _HIGHS.instance = h
    return h


class LPKernel:
    """A reusable HiGHS instance with status checks and a rounding-safe dual bound.

    Attributes
    ----------
    highs
        The HiGHS instance (shared by the relaxations that build their own models on it).
    highspy
        The ``highspy`` module (enums).
    inf
        HiGHS' infinity.
    failures
        LPs that HiGHS did not solve to optimality, or whose dual bound was not finite.
    runs
        LPs whose status was checked (:meth:`optimal`): every run of the shared instance.
    last_basis
        The basis of the last LP solved by :meth:`solve` with ``safe=True``.
    """

    #: Dual simplex (HiGHS' default), restored after the objective-only LP sequences of tightening.
    SIMPLEX_STRATEGY = 1

    def __init__(self) -> None:
        import highspy

        self.highspy = highspy
        self.highs = quiet_highs()
        self.highs.setOptionValue("threads", 1)
        # tight tolerances keep the dual bound close to the optimum (it is sound regardless)
        self.highs.setOptionValue("primal_feasibility_tolerance", 1e-10)
        self.highs.setOptionValue("dual_feasibility_tolerance", 1e-10)
        self.highs.setOptionValue("presolve", "off")
        self.highs.setOptionValue("simplex_strategy", self.SIMPLEX_STRATEGY)
        self.failures = 0
        self.runs = 0
        self.last_basis: Any = None
        self.inf = highspy.kHighsInf

    def optimal(self) -> bool:
        """Whether the last run ended optimal; counts a failure otherwise."""
        self.runs += 1
        if self.highs.getModelStatus() == self.highspy.HighsModelStatus.kOptimal:
            return True
        self.failures += 1
        return False

    def solve(self, problem: LPProblem, *, safe: bool, basis: Any = None) -> LPSolution | None:
        """Solve ``problem``; None if HiGHS did not report an optimal solution.

        The bound is rounding-safe (:func:`safe_dual_bound`) when ``safe``, else HiGHS' objective.
        ``basis`` (a parent's: same rows and columns, new coefficients) warm-starts the simplex.
        """
        hs = self.highspy
        A = problem.A
        lp = hs.HighsLp()
        n_row, n_col = A.shape
        lp.num_col_ = n_col
        lp.num_row_ = n_row
        lp.col_cost_ = problem.c
        lp.col_lower_ = problem.col_lo
        lp.col_upper_ = problem.col_hi
        lp.row_lower_ = np.maximum(problem.row_lo, -self.inf)
        lp.row_upper_ = np.minimum(problem.row_hi, self.inf)
        lp.sense_ = hs.ObjSense.kMaximize
        lp.a_matrix_.format_ = hs.MatrixFormat.kRowwise
        lp.a_matrix_.num_col_ = n_col
        lp.a_matrix_.num_row_ = n_row
        lp.a_matrix_.start_ = A.indptr
        lp.a_matrix_.index_ = A.indices
        lp.a_matrix_.value_ = A.data
        h = self.highs
        h.clearSolver()
        h.passModel(lp)
        if basis is not None:
            h.setBasis(basis)
        h.run()
        if not self.optimal():
            return None
        sol = h.getSolution()
        z = np.asarray(sol.col_value, dtype=np.float64)
        if not safe:
            return LPSolution(z, float(h.getInfo().objective_function_value))
        self.last_basis = h.getBasis()
        bound = safe_dual_bound(problem, np.asarray(sol.row_dual, dtype=np.float64))
        if not math.isfinite(bound):
            self.failures += 1
            return None
        return LPSolution(z, bound)


def safe_dual_bound(problem: LPProblem, y: NDArray[np.float64]) -> float:
    """A rounding-safe weak-duality bound on ``max c z`` for any multipliers ``y`` (Neumaier & Shcherbina 2004).

    For any multipliers ``y``, ``c z = y^T A z + d^T z`` with ``d = c - A^T y``; maximizing each term
    over the row range and the column box gives ``sum_r max_{t in [lo_r, hi_r]} y_r t +
    sum_j max_{z_j in [lo_j, hi_j]} d_j z_j``.  Multipliers pointing at an infinite side are set to
    zero.  Both sign conventions of ``y`` are tried (each gives a valid bound) and the smaller is
    kept.  The floating-point error of the evaluation is added: ``d_j`` is a sum of ``nnz_j + 1``
    products, so its error is at most ``(nnz_j + 2) eps (|c_j| + (|A|^T |y|)_j)``, which costs at
    most ``max(|lo_j|, |hi_j|)`` times that; the final sums of ``n`` terms add ``n eps`` times the sum
    of their absolute values (the classical bounds of Higham, *Accuracy and Stability of Numerical
    Algorithms*, section 4.2, taken with a factor 2 to spare).
    """
    c, A = problem.c, problem.A
    row_lo, row_hi, col_lo, col_hi = problem.row_lo, problem.row_hi, problem.col_lo, problem.col_hi
    fin_hi = np.isfinite(row_hi)
    fin_lo = np.isfinite(row_lo)
    hi0 = np.where(fin_hi, row_hi, 0.0)
    lo0 = np.where(fin_lo, row_lo, 0.0)
    nnz_col = np.bincount(A.indices, minlength=A.shape[1]) + 2.0
    reach = np.maximum(np.abs(col_lo), np.abs(col_hi))
    n_terms = A.shape[0] + A.shape[1] + 2
    best = _INF
    for sgn in (1.0, -1.0):
        ys = sgn * y
        ys = np.where(ys > 0, np.where(fin_hi, ys, 0.0), np.where(fin_lo, ys, 0.0))
        h = np.where(ys > 0, ys * hi0, ys * lo0)
        d = c - A.rmatvec(ys)
        g = np.maximum(d * col_lo, d * col_hi)
        total = float(h.sum() + g.sum())
        err_d = nnz_col * EPS * (np.abs(c) + A.rmatvec(ys, absolute=True))
        err = float((err_d * reach).sum()) + n_terms * EPS * float(np.abs(h).sum() + np.abs(g).sum())
        best = min(best, total + 2.0 * err + 1e-300)
    return best
