"""Certified two-member stage values by branch and bound over one member's simplex only.

For a team of two members with payoffs ``Q(a_1, a_2, b)`` the decentralized stage value is

.. math::

    \\operatorname{val}(Q) = \\max_{x \\in \\Delta(m_1)} \\; f(x), \\qquad
    f(x) = \\max_{y \\in \\Delta(m_2)} \\min_b \\; x^{\\top} Q_b\\, y ,

the team-maxmin equilibrium of von Stengel & Koller (1997) for two members.  For a fixed ``x``,
``f(x)`` is the value of the matrix game ``R_x(a_2, b) = sum_{a_1} x(a_1) Q(a_1, a_2, b)``, a linear
program.  So the nonconvex search runs over one simplex, that of the member with fewer actions
(members are swapped internally), and every candidate ``x`` is completed by an exact LP in ``y``.
Basilico, Celli, De Nittis & Gatti (2017) solve the team-maxmin program with a general global
solver and approximate it by support enumeration and correlated-strategy rounding; Zhang & An (2020)
approximate the multilinear terms by a mixed-integer disaggregation.  Neither gives a certificate in
floating point; the method here does.

Parts:

* :mod:`.simplices` -- the regions (exact rational simplices of ``x`` with a box on ``y``) and their
  splits: bisection, the omega-subdivision at the incumbent (Horst & Tuy 1996), shrinking.
* :mod:`.bounds` -- a region's certified bound (the vertex game of
  :mod:`teamgames.decentralized.relaxations.vertex`, certified by the adversary's multipliers,
  and the multipliers kept from the incumbent's KKT test and the local bound's centre, tried on
  every region without an LP), optimality-based tightening (filtered as in Gleixner et al. 2017,
  and stopped as soon as the shrunk region's vertex game closes it) and feasibility-based
  tightening, exact best responses.
* :mod:`.local` -- a second-order bound around the incumbent (the adversary's mix followed as a
  quadratic function of ``x``), which closes the cluster of regions around a nondegenerate mixed
  optimum in one test; the search keeps the smaller of it and the vertex game's bound.
* :mod:`.search` -- the best-bound search (:class:`~.search.RegionSearch`).
* :mod:`.stage` -- :func:`solve_stage_two_member`: scaling to ``[0, 1]``, the exact lower bound
  (the returned rational strategies evaluated exactly on the caller's payoffs), statuses from
  :class:`teamgames.results.Status`.

With the relaxation unrestricted in ``y`` its error is of first order in the region's diameter (for
the agreement stage on ``[1/2 - h, 1/2 + h]`` it is ``h / 2``); the ``y``-box, which shrinks with
the region near a nondegenerate optimum, makes it second order.

:func:`teamgames.decentralized.solve_stage_decentralized` uses this solver for two-member stages
with ``method="two-member"`` (see its docstring for the default).

References
----------
.. [vSK97] B. von Stengel and D. Koller, "Team-maxmin equilibria", Games and Economic Behavior 21
   (1997) 309-321.
.. [BCDG17] N. Basilico, A. Celli, G. De Nittis and N. Gatti, "Team-maxmin equilibrium: efficiency
   bounds and algorithms", AAAI 2017.
.. [ZA20] Y. Zhang and B. An, "Computing team-maxmin equilibria in zero-sum multiplayer
   extensive-form games", AAAI 2020.
.. [HT96] R. Horst and H. Tuy, *Global Optimization: Deterministic Approaches*, 3rd ed.,
   Springer (1996), chapter on simplicial branch and bound.
"""

from __future__ import annotations

from .stage import DEFAULT_MAX_NODES, solve_stage_two_member

__all__ = ["DEFAULT_MAX_NODES", "solve_stage_two_member"]
