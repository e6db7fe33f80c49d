r"""The bilinear program of TME on the sequence form: its data, its RLT rows and its box propagation.

For a team of two with realization plans ``x1 in Q1``, ``x2 in Q2`` (``E_i x_i = e_i``, ``x_i >= 0``)
and the adversary's ``y`` (``F y = f``), the inner minimum of

.. math::

    \mathrm{TME} = \max_{x_1, x_2} \min_{y \in Q_{adv}} \sum_z c_z\, x_1(\sigma_1(z))\,
        x_2(\sigma_2(z))\, y(\sigma_{adv}(z)), \qquad c_z = \pi_c(z) u(z),

is an LP whose dual is ``max f.v s.t. F^T v <= M (x, w)``, where ``M`` collects ``c_z`` by the
adversary's sequence and ``w_{st} = x1(s) x2(t)`` is one product variable per pair of nonempty
sequences (von Stengel and Koller 1997, "Team-maxmin equilibria", Games and Economic Behavior 21;
the sequence-form LP of Koller, Megiddo and von Stengel 1996).  So TME is ``max f.v`` over
``x1, x2, w, v`` with ``w = x1 x2`` the only nonconvex constraint.

The products are tied together by the reformulation-linearization rows of the two plan polytopes
(Sherali and Adams 1990): each plan equality ``sum_s E1[k, s] x1(s) = 0`` (``k >= 1``) times a
sequence variable ``x2(t)`` gives ``sum_s E1[k, s] w(s, t) = 0`` (with ``w(0, t) = x2(t)``), and
symmetrically -- rows met by every true product point.

A box ``[lo, hi]`` of the sequence variables is shrunk by interval propagation through the
sequence-form equalities ``x(sigma_I) = sum_a x(sigma_I a)`` (:func:`tighten`).  A team of one has
no products: the program is the zero-sum sequence-form LP.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .model import TreeGame
from .sequence_form import SequenceForm

__all__ = ["BilinearProgram", "bilinear_program", "tighten", "root_box", "gamma"]

_U = 2.0 ** -53


def gamma(k: int) -> float:
    """Higham's ``gamma_k = k u / (1 - k u)``: the relative error bound of ``k`` roundings."""
    return k * _U / (1.0 - k * _U)


@dataclass(frozen=True, eq=False)
class BilinearProgram:
    """The bilinear program of a team of one or two on the sequence form (static data).

    The joint vector of sequence variables puts member ``k``'s sequences from ``offsets[k]`` on
    (its empty sequence first); the LP's columns are ``z = (x, w, v)``.
    """

    sf: SequenceForm
    members: tuple[int, ...]
    offsets: tuple[int, ...]
    n_x: int
    pair_a: NDArray[np.int64]  # joint index of the first factor of each product
    pair_b: NDArray[np.int64]
    pair_weight: NDArray[np.float64]  # sum |c_z| over the product's leaves (0: met at no leaf)
    M: sp.csr_array  # adversary sequences x (x, w): the dual's right-hand side b = M (x, w)
    F: sp.csr_array
    f: NDArray[np.float64]
    G: sp.csr_array  # the members' plan rows and the RLT rows, over (x, w)
    g: NDArray[np.float64]
    v_bound: float  # |v| <= v_bound holds at the bottom-up dual solution
    c_error: float  # a bound on the rounding of the c_z
    top: sp.csr_array  # the dual rows [-M, F^T] of every box's LP (<= 0)
    A_eq: sp.csr_array  # the rows [G, 0] of every box's LP (= g)
    schedule: tuple[tuple[int, int, int], ...]  # (first child, actions, parent) per set, top down

    @property
    def n_products(self) -> int:
        return int(self.pair_a.size)


def bilinear_program(game: TreeGame, sf: SequenceForm) -> BilinearProgram:
    """The program's data for ``game``'s team (one or two members) on its sequence form ``sf``."""
    members, adv = tuple(game.team), game.adversary
    n = [sf.n_sequences[i] for i in members]
    offsets = tuple(int(o) for o in np.concatenate([[0], np.cumsum(n)[:-1]]))
    n_x = int(sum(n))
    c = sf.leaf_reach * sf.leaf_payoff
    s1 = sf.leaf_seq[members[0]] + offsets[0]
    if len(members) == 1:
        col, pa, pb, pw = s1, np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    else:
        s2 = sf.leaf_seq[members[1]] + offsets[1]
        both = (s1 != offsets[0]) & (s2 != offsets[1])
        col = np.where(s1 == offsets[0], s2, s1).astype(np.int64)
        n2 = n[1] - 1  # every pair of nonempty sequences is a product variable (for the RLT rows)
        idx = (s1[both] - offsets[0] - 1) * n2 + (s2[both] - offsets[1] - 1)
        col[both] = n_x + idx
        grid = np.arange((n[0] - 1) * n2)
        pa = (grid // n2 + offsets[0] + 1).astype(np.int64)
        pb = (grid % n2 + offsets[1] + 1).astype(np.int64)
        pw = np.bincount(idx, weights=np.abs(c[both]), minlength=pa.size).astype(np.float64)
    nz = n_x + pa.size
    M = sp.csr_array((c, (sf.leaf_seq[adv], col)), shape=(sf.n_sequences[adv], nz))
    F, f = sf.constraints(adv)
    blocks = [sf.constraints(i) for i in members]
    G = sp.block_diag([E for E, _ in blocks], format="csr")
    G = sp.hstack([G, sp.csr_array((G.shape[0], pa.size))], format="csr")
    g = np.concatenate([e for _, e in blocks])
    if len(members) == 2:
        R = _rlt_rows(blocks[0][0], blocks[1][0], offsets, n_x)
        G = sp.vstack([G, R], format="csr")
        g = np.concatenate([g, np.zeros(R.shape[0])])
    total = float(np.abs(c).sum())
    nv = F.shape[0]
    top = sp.hstack([-M, F.T], format="csr")
    A_eq = sp.hstack([G, sp.csr_array((G.shape[0], nv))], format="csr")
    schedule = tuple((off + int(sf.infoset_seq_start[i]), int(sf.infoset_actions[i]),
                      off + int(sf.infoset_parent_seq[i]))
                     for m, off in zip(members, offsets, strict=True) for i in sf.bottom_up(m)[::-1])
    return BilinearProgram(sf=sf, members=members, offsets=offsets, n_x=n_x, pair_a=pa, pair_b=pb,
                           pair_weight=pw, M=M, F=F, f=f, G=G, g=g, v_bound=total + 1.0,
                           c_error=gamma(sf.depth + 2) * total, top=top, A_eq=A_eq, schedule=schedule)


def _rlt_rows(E1: sp.csr_array, E2: sp.csr_array, offsets: tuple[int, ...], n_x: int) -> sp.csr_array:
    """The reformulation-linearization rows of the two plan polytopes (module docstring)."""
    n1, n2 = E1.shape[1] - 1, E2.shape[1] - 1
    rows, cols, vals = [], [], []
    nrow = 0

    def var(s: int, t: int) -> int:  # s, t: member-local sequence numbers, not both 0
        if s == 0:
            return offsets[1] + t
        if t == 0:
            return offsets[0] + s
        return n_x + (s - 1) * n2 + (t - 1)

    for E, other, first in ((E1, n2, True), (E2, n1, False)):
        E = E.tocsr()
        for k in range(1, E.shape[0]):
            seqs, coef = E.indices[E.indptr[k]:E.indptr[k + 1]], E.data[E.indptr[k]:E.indptr[k + 1]]
            for t in range(1, other + 1):
                for s_, a in zip(seqs.tolist(), coef.tolist(), strict=True):
                    rows.append(nrow)
                    cols.append(var(s_, t) if first else var(t, s_))
                    vals.append(a)
                nrow += 1
    return sp.csr_array((vals, (rows, cols)), shape=(nrow, n_x + n1 * n2))


def root_box(P: BilinearProgram) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The box ``[0, 1]`` of every sequence variable, the empty sequences fixed at 1, propagated."""
    lo, hi = np.zeros(P.n_x), np.ones(P.n_x)
    lo[list(P.offsets)] = 1.0
    tighten(P, lo, hi)
    return lo, hi


def tighten(P: BilinearProgram, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> bool:
    """Propagate ``x(sigma) = sum_a x(sigma_I a)`` into the box, in place; False if it is empty.

    Each child sequence lies in ``[x(parent) - sum of its siblings' upper bounds, x(parent)]`` and
    each parent in ``[sum of its children's lower bounds, sum of their upper bounds]``; two sweeps,
    each bound moved out by ``1e-12`` against rounding (a box only needs to contain the feasible
    points, so any widening is sound).
    """
    slack = 1e-12
    lo_, hi_ = lo.tolist(), hi.tolist()  # plain floats: the sets are small, numpy's overhead is not
    for _ in range(2):
        for s0, k, p in P.schedule:
            kids = range(s0, s0 + k)
            for c in kids:
                if hi_[c] > hi_[p]:
                    hi_[c] = hi_[p]
            tot = sum(hi_[c] for c in kids)
            for c in kids:
                low = lo_[p] - (tot - hi_[c]) - slack
                if low > lo_[c]:
                    lo_[c] = low
            hi_[p] = min(hi_[p], sum(hi_[c] for c in kids) + slack)
            lo_[p] = max(lo_[p], sum(lo_[c] for c in kids) - slack)
    lo[:], hi[:] = lo_, hi_
    return bool(np.all(lo <= hi + 1e-12))
