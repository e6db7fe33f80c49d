"""Upper bounds of the stage problem on a box: the McCormick/RLT LP and the vertex game.

Both relaxations implement one small protocol, :class:`Relaxation`: :meth:`~Relaxation.bound_box`
bounds ``max_x min_b g_b(x)`` over a box ``l_i <= x_i <= u_i`` (every bound rounding-safe) and returns
the relaxation's joint play for branching; :meth:`~Relaxation.tighten` shrinks a box to the profiles
that can still beat a level (a no-op where the relaxation offers no such step).
:func:`make_relaxation` picks the vertex game while it stays small, else McCormick/RLT.

* **McCormick/RLT** (:class:`McCormickRelaxation`).  A joint distribution ``w(a)`` with marginals
  ``x_i`` replaces the product; every product ``w_S(a_S) = x_i(a_i) w_{S-i}(a_{S-i})`` is relaxed by
  its four McCormick (1976) inequalities on the box, the level-one RLT constraints of Sherali & Adams
  (1990).  Without boxes it is the correlated LP; its gap shrinks with the product of the widths.
* **The vertex game** (:class:`VertexRelaxation`), the convex hull of the joint play on the box: the
  matrix game between the team, choosing a distribution over *products of vertices* of the members'
  polytopes ``{x_i in Delta(m_i) : l_i <= x_i <= u_i}``, and the adversary.  It never exceeds the
  McCormick/RLT bound and is certified by the adversary's multipliers alone (Rikun 1997).

Parts: :mod:`.protocol` (the protocol, :class:`NodeBound`, :func:`joint_marginals`),
:mod:`.mccormick` (:class:`McCormickRelaxation`) and :mod:`.vertex` (:class:`VertexRelaxation`).

The references are in the submodules' docstrings (:mod:`.mccormick`, :mod:`.vertex`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..symmetry import Order
from .mccormick import McCormickRelaxation
from .protocol import NodeBound, Relaxation, joint_marginals
from .vertex import VertexRelaxation

__all__ = ["VERTEX_GAME_LIMIT", "NodeBound", "Relaxation", "McCormickRelaxation", "VertexRelaxation",
           "joint_marginals", "make_relaxation"]

#: Largest number of vertex profiles for which the vertex game is used.
VERTEX_GAME_LIMIT = 8192


def make_relaxation(Qt: NDArray[np.float64], orders: Sequence[Order] = ()) -> Relaxation:
    """The vertex game while it stays small (a box has at most ``prod_i ceil(m_i/2) C(m_i,
    floor(m_i/2))`` vertex profiles, :meth:`VertexRelaxation.size`: 216 for 3 x 3, 1,728 for 3 x 4,
    1,296 for 4 x 3), else the McCormick/RLT LP, whose size grows with the number of joint actions
    only."""
    vertex = VertexRelaxation(Qt, orders)
    return vertex if vertex.size() <= VERTEX_GAME_LIMIT else McCormickRelaxation(Qt, orders)
