"""Policy evaluation: the linear system ``(I - gamma P) V = r`` of one stationary policy, dense or sparse.

Systems with at most :data:`DENSE_SOLVE_LIMIT` states (or given as dense arrays, or sparse with more
than a tenth of their entries set) are solved by dense LU: its cubic cost passes a sparse solve's
near 300 states for a few dozen entries per row.  Larger sparse systems use a direct sparse LU when they are chain-like (at most four entries per
row), else GMRES with iterative refinement down to rounding level, and value iteration on the fixed
policy (a ``gamma``-contraction) as the last resort.  The callers certify every solution by its
Bellman residual, so a solver's own tolerance never enters a certificate.  :data:`DENSE_SOLVE_LIMIT`
is read at call time from this module (a test lowers it here to force the sparse path).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import SolverError
from .mdp import MDPTransition

__all__ = ["DENSE_SOLVE_LIMIT", "evaluate_chain", "apply_transition", "select_rows"]

#: Linear systems with at most this many states are solved by dense LU.
DENSE_SOLVE_LIMIT = 300


def select_rows(P: MDPTransition, policy: NDArray[np.int64], n_actions: int) -> MDPTransition:
    """The ``(S, S)`` transition of the deterministic policy ``policy`` in the MDP transition ``P``.

    ``P`` is dense ``(S, A, S)`` or sparse ``(S * A, S)`` with row ``s * A + a``.
    """
    S = policy.shape[0]
    if isinstance(P, np.ndarray):
        return P[np.arange(S), policy, :]
    return P[np.arange(S) * n_actions + policy]


def apply_transition(P: MDPTransition, V: NDArray[np.float64]) -> NDArray[np.float64]:
    """``P @ V`` for a dense ``(S, A, S)`` or ``(S, S)`` array or a sparse matrix, shaped like ``P[..., 0]``."""
    if isinstance(P, np.ndarray):
        return P @ V
    return np.asarray(P @ V)


def evaluate_chain(r: NDArray[np.float64], P: MDPTransition, gamma: float,
                   x0: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Solve ``V = r + gamma P V`` for a Markov reward process (dense LU or a sparse solver).

    ``P`` is the ``(S, S)`` transition (dense or sparse), ``r`` the rewards ``(S,)``; ``x0`` is an
    optional starting point for the iterative sparse solver.

    Raises
    ------
    SolverError
        If the linear solve fails.
    """
    gamma = float(gamma)
    S = r.shape[0]
    if gamma == 0.0:
        return r.astype(np.float64, copy=True)
    if isinstance(P, np.ndarray) or S <= DENSE_SOLVE_LIMIT or P.nnz > 0.1 * S * S:
        M = np.eye(S) - gamma * (P if isinstance(P, np.ndarray) else P.toarray())
        try:
            return np.asarray(np.linalg.solve(M, r), dtype=np.float64)
        except np.linalg.LinAlgError as exc:  # impossible for a discounted system
            raise SolverError(f"policy evaluation: singular system ({exc})") from None
    return _solve_sparse(sp.csr_array(P), r, gamma, x0)


def _solve_sparse(Pb: sp.csr_array, rb: NDArray[np.float64], gamma: float,
                  x0: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """Sparse solve: direct LU for very sparse (chain-like) systems, else preconditioned GMRES.

    A random sparse system with tens of entries per row fills in catastrophically under LU, while
    the spectrum of ``gamma P`` for such a matrix is clustered near 0 apart from the Perron value,
    so GMRES converges in a handful of iterations.  The answer is refined until its residual is at
    rounding level, and the caller certifies it by the Bellman residual anyway.
    """
    import scipy.sparse.linalg as spla

    S = rb.shape[0]
    M = (sp.identity(S, format="csr") - gamma * Pb).tocsc()
    horizon = 1.0 / (1.0 - gamma) if gamma < 1 else float(max(1, S))  # gamma = 1: acyclic, S steps
    scale = max(1.0, float(np.max(np.abs(rb))) * horizon)
    target = 1e-13 * scale / horizon
    if Pb.nnz <= 4 * S:
        try:
            x = spla.splu(M).solve(rb)
        except RuntimeError as exc:
            raise SolverError(f"policy evaluation: sparse LU failed ({exc})") from None
        return np.asarray(x)
    x = np.array(x0 if x0 is not None else rb, dtype=np.float64)
    for _ in range(20):
        res = rb - M @ x
        if float(np.max(np.abs(res))) <= target:
            return x
        dx, info = spla.gmres(M, res, rtol=1e-12, atol=0.0, restart=50, maxiter=20)
        if info < 0:
            raise SolverError("policy evaluation: GMRES breakdown", status=info)
        x = x + dx
    res = rb - M @ x
    if float(np.max(np.abs(res))) <= 1e3 * target:
        return x
    # last resort: value iteration on the fixed policy (a gamma-contraction)
    for _ in range(100_000):
        nx = rb + gamma * (Pb @ x)
        if float(np.max(np.abs(nx - x))) <= target:
            return nx
        x = nx
    raise SolverError("policy evaluation: iterative solve did not converge")
