"""The TME relaxation and its local ascent (tree/mccormick.py, tree/team_ascent.py), by independent facts.

* a box that contains a profile's plans has a bound at least that profile's worst case (the
  relaxation is a relaxation), whatever basis the simplex starts from;
* the warm-started LP of a box has the value of a fresh model's cold solve of the same box (the model
  edits between boxes leave nothing behind), and the safe bound sits just above that value;
* a member's best-response LP (one persistent model, coefficients replaced) matches the
  sequence-form LP solved by scipy on the matrix built independently, and no random plan of that
  member does better against the others' plans.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from test_tree_uncorrelated import chance_game, matching_pennies

from teamgames.tree.bilinear import bilinear_program, root_box, tighten
from teamgames.tree.communication import zero_sum_lp
from teamgames.tree.mccormick import BoxRelaxation
from teamgames.tree.sequence_form import sequence_form
from teamgames.tree.strategy import realization_plan
from teamgames.tree.team_ascent import MemberResponse, profile_value


def _random_plans(sf, members, rng):
    out = []
    for m in members:
        probs = {int(i): rng.dirichlet(np.ones(int(sf.infoset_actions[i]))) for i in sf.infosets_of(m)}
        out.append(realization_plan(sf, m, probs))
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_box_bounds_cover_their_profiles_and_warm_equals_cold(seed: int) -> None:
    rng = np.random.default_rng(seed)
    game = chance_game(rng.integers(-3, 4, size=(2, 2, 2, 2))) if seed == 0 else matching_pennies()
    sf = sequence_form(game)
    P = bilinear_program(game, sf)
    lo0, hi0 = root_box(P)
    warm = BoxRelaxation(P, lo0, hi0)
    basis = warm.solve(lo0, hi0).basis
    for _ in range(12):
        plans = _random_plans(sf, P.members, rng)
        x = np.concatenate(plans)
        lo = np.maximum(lo0, x - rng.uniform(0, 0.4, x.size))
        hi = np.minimum(hi0, x + rng.uniform(0, 0.4, x.size))
        assert tighten(P, lo, hi) and np.all(lo <= x + 1e-12) and np.all(x <= hi + 1e-12)
        a = warm.solve(lo, hi, basis=basis)
        b = BoxRelaxation(P, lo, hi).solve(lo, hi)
        assert a is not None and b is not None
        assert abs(a.lp_value - b.lp_value) <= 1e-9
        assert a.lp_value <= a.upper <= a.lp_value + 1e-8
        assert a.upper >= profile_value(sf, P.members, plans)
        basis = a.basis  # the next box starts from an unrelated box's basis


def test_member_response_is_the_sequence_form_lp() -> None:
    rng = np.random.default_rng(3)
    game = chance_game(rng.integers(-3, 4, size=(2, 2, 2, 2)))
    sf = sequence_form(game)
    P = bilinear_program(game, sf)
    adv = game.adversary
    for k in (0, 1):
        resp = MemberResponse(sf, P.members, k)
        for _ in range(3):
            plans = _random_plans(sf, P.members, rng)
            x = resp.solve(plans)
            # the LP built from the leaves directly, solved by scipy's HiGHS wrapper
            other = P.members[1 - k]
            c = sf.leaf_reach * sf.leaf_payoff * plans[1 - k][sf.leaf_seq[other]]
            Mk = sp.csr_array((c, (sf.leaf_seq[adv], sf.leaf_seq[P.members[k]])),
                              shape=(sf.n_sequences[adv], sf.n_sequences[P.members[k]]))
            E, e = sf.constraints(P.members[k])
            ref = zero_sum_lp(Mk, E, e, P.F, P.f)
            best = list(plans)
            best[k] = x
            assert abs(profile_value(sf, P.members, best) - ref.value) <= 1e-8
            for _ in range(5):  # no random plan of member k does better
                alt = list(plans)
                alt[k] = _random_plans(sf, P.members, rng)[k]
                assert profile_value(sf, P.members, alt) <= ref.value + 1e-9
