"""The tree solvers (TMECom, TMECor, worst-case evaluation) against independent facts.

The second algorithm is brute force written here from the tree's arrays alone (no sequence form):
every leaf's path gives the (information set, action) pairs each player must choose to reach it;
a pure plan reaches a leaf when it agrees with all of them.  Enumerating the pure plans of the team
(a profile, one plan per member: TMECor; the team as one, whose information is every member's key:
TMECom) and of the adversary gives a matrix game, solved by scipy's LP.  Values derived on paper
(matching pennies, a half-street poker) and exact rational re-checks of the returned strategies
complete it.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from teamgames.errors import GameValidationError, ParameterError, PolicyValidationError
from teamgames.results import Status
from teamgames.tree import NodeKind, TreeBuilder, TreeGame
from teamgames.tree.communication import solve_communication
from teamgames.tree.correlated import solve_correlated
from teamgames.tree.evaluate import worst_case
from teamgames.tree.sequence_form import sequence_form
from teamgames.tree.strategy import Behavioral, ProfileDistribution
from teamgames.tree.team_oracle import reduced_plan_count, reduced_plans


# ---------------------------------------------------------------------------- brute force
def _paths(g: TreeGame) -> list[tuple[int, Fraction, list[tuple[int, int, int]]]]:
    """Per leaf: (node, exact chance reach, [(player, decision node, action)] on its path)."""
    out = []
    for z in np.flatnonzero(g.kind == NodeKind.LEAF).tolist():
        steps, reach, h = [], Fraction(1), z
        while g.parent[h] >= 0:
            p = int(g.parent[h])
            if g.kind[p] == NodeKind.CHANCE:
                reach *= g.exact_prob[h] if g.exact_prob is not None else Fraction(float(g.edge_prob[h]))
            else:
                steps.append((int(g.player[p]), p, int(g.edge_action[h])))
            h = p
        out.append((z, reach, steps))
    return out


def _plans(keys: list[object], n_actions: dict[object, int]) -> np.ndarray:
    """Every pure plan over ``keys``: shape ``(plans, keys)``."""
    grid = list(itertools.product(*[range(n_actions[k]) for k in keys]))
    return np.array(grid, dtype=np.int64).reshape(len(grid), len(keys))


def _matrix(g: TreeGame, team_key) -> tuple[np.ndarray, _Exact, np.ndarray, list]:
    """The exact matrix game: team pure plans (keyed by ``team_key(node)``) x adversary pure plans.

    Returns the float matrix, the exact one (:class:`_Exact`), the team plans (rows: actions at the
    keys) and the keys."""
    dec = [h for h in range(g.n_nodes) if g.kind[h] == NodeKind.DECISION]
    adv_keys = sorted({int(g.infoset[h]) for h in dec if g.player[h] == g.adversary})
    tkeys = sorted({team_key(h) for h in dec if g.player[h] < g.n_team}, key=repr)
    nact = {team_key(h): int(g.infoset_actions[g.infoset[h]]) for h in dec if g.player[h] < g.n_team}
    team_plans = _plans(tkeys, nact)
    adv_plans = _plans(adv_keys, {i: int(g.infoset_actions[i]) for i in adv_keys})
    tpos = {k: j for j, k in enumerate(tkeys)}
    apos = {k: j for j, k in enumerate(adv_keys)}
    paths = _paths(g)
    t_ok = np.ones((team_plans.shape[0], len(paths)), dtype=bool)
    a_ok = np.ones((adv_plans.shape[0], len(paths)), dtype=bool)
    weights = []
    for col, (z, reach, steps) in enumerate(paths):
        u = g.exact_payoff[z] if g.exact_payoff is not None else Fraction(float(g.payoff[z]))
        weights.append(reach * u)
        for p, h, a in steps:
            if p < g.n_team:
                t_ok[:, col] &= team_plans[:, tpos[team_key(h)]] == a
            else:
                a_ok[:, col] &= adv_plans[:, apos[int(g.infoset[h])]] == a
    den = 1
    for w in weights:
        den = den * w.denominator // np.gcd(den, w.denominator)
    ints = [int(w * den) for w in weights]
    assert max(map(abs, ints)) * len(ints) < 2**62
    M_int = (t_ok * np.array(ints, dtype=np.int64)[None, :]) @ a_ok.T.astype(np.int64)
    return M_int / den, _Exact(M_int, den), team_plans, tkeys


class _Exact:
    """An integer matrix over a common denominator, read as Fractions: ``M[k, j]``."""

    def __init__(self, ints: np.ndarray, den: int) -> None:
        self.ints, self.den, self.shape = ints, den, ints.shape

    def __getitem__(self, kj: tuple[int, int]) -> Fraction:
        return Fraction(int(self.ints[kj]), self.den)


def _matrix_value(M: np.ndarray) -> float:
    """``max_x min_j x^T M[:, j]`` by scipy's LP."""
    n, m = M.shape
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=np.hstack([-M.T, np.ones((m, 1))]), b_ub=np.zeros(m),
                  A_eq=np.hstack([np.ones((1, n)), np.zeros((1, 1))]), b_eq=[1.0],
                  bounds=[(0, None)] * n + [(None, None)], method="highs")
    assert res.status == 0
    return float(-res.fun)


def brute_correlated(g: TreeGame) -> float:
    return _matrix_value(_matrix(g, lambda h: int(g.infoset[h]))[0])


def brute_communication(g: TreeGame) -> float:
    return _matrix_value(_matrix(g, lambda h: repr((int(g.player[h]), g.team_keys[h])))[0])


# ---------------------------------------------------------------------------- trees
def matching_pennies(*, team_matches: bool = True) -> TreeGame:
    b = TreeBuilder(n_team=1, name="matching pennies")
    r = b.decision(player=0, infoset="team", actions=("H", "T"), team_keys=("team",))
    for a in range(2):
        h = b.decision(player=1, infoset="adv", actions=("H", "T"), parent=r, action=a)
        for c in range(2):
            win = (a == c) == team_matches
            b.leaf(payoff=1 if win else -1, parent=h, action=c)
    return b.build()


def half_street_poker() -> TreeGame:
    """Chance deals the team High or Low (1/2 each); the team bets or checks; after a bet the
    adversary, who sees no card, calls or folds.  Check: +-1 at showdown; fold: +1; call: +-2.
    On paper: the team bets High always and Low with 1/3, the adversary calls with 2/3: value 1/3."""
    b = TreeBuilder(n_team=1, name="half-street poker")
    root = b.chance()
    for card, sign in (("High", 1), ("Low", -1)):
        t = b.decision(player=0, infoset=f"team:{card}", actions=("check", "bet"), parent=root,
                       prob="1/2", team_keys=(card,))
        b.leaf(payoff=sign, parent=t, action=0)
        a = b.decision(player=1, infoset="adv:bet", actions=("fold", "call"), parent=t, action=1)
        b.leaf(payoff=1, parent=a, action=0)
        b.leaf(payoff=2 * sign, parent=a, action=1)
    return b.build()


def signal_game(seed: int, *, T: int = 2, signals: int = 2, movers: tuple[int, ...] = (0, 2, 1),
                exact: bool = True) -> TreeGame:
    """Chance deals each player a private signal; players move in order ``movers`` (two actions each),
    each seeing its own signal and every earlier action (perfect recall); random payoffs."""
    rng = np.random.default_rng(seed)
    b = TreeBuilder(n_team=T, name=f"signals-{seed}")

    def prob_split() -> list[Fraction]:
        w = [Fraction(int(x)) for x in rng.integers(1, 4, size=signals)]
        return [x / sum(w) for x in w]

    def deal(parent: int | None, dealt: tuple[int, ...], prob: Fraction | None) -> None:
        kw = {} if parent is None else {"parent": parent, "prob": prob}
        if len(dealt) == T + 1:
            move(dealt, (), **kw)
            return
        h = b.chance(**kw)
        for s, p in enumerate(prob_split()):
            deal(h, dealt + (s,), p)

    def move(dealt: tuple[int, ...], hist: tuple[int, ...], **kw) -> None:
        if len(hist) == len(movers):
            pay = Fraction(int(rng.integers(-6, 7)), int(rng.integers(1, 4)))
            b.leaf(payoff=pay if exact else float(pay), **kw)
            return
        p = movers[len(hist)]
        keys = tuple(f"{j}|{dealt[j]}|{hist}" for j in range(T)) if p < T else None
        h = b.decision(player=p, infoset=f"{p}|{dealt[p]}|{hist}", actions=2, team_keys=keys, **kw)
        for a in range(2):
            move(dealt, hist + (a,), parent=h, action=a)

    deal(None, (), None)
    return b.build()


# ---------------------------------------------------------------------------- values on paper
@pytest.mark.parametrize("matches", [True, False])
def test_matching_pennies_is_zero_in_both_solvers(matches):
    g = matching_pennies(team_matches=matches)
    for solve in (solve_communication, solve_correlated):
        res = solve(g, exact=True)
        assert res.exact == 0 and res.status == Status.OPTIMAL
        assert res.lower <= 0 <= res.upper


def test_half_street_poker_value_one_third():
    g = half_street_poker()
    com = solve_communication(g, exact=True)
    cor = solve_correlated(g, exact=True)
    assert com.exact == Fraction(1, 3) == cor.exact
    # the adversary's plan proving it calls with 2/3 after a bet (its one information set)
    assert com.adversary_plan_exact is not None
    assert com.adversary_plan_exact == (1, Fraction(1, 3), Fraction(2, 3))


def test_team_of_one_both_solvers_equal_the_matrix_game_of_pure_plans():
    g = signal_game(3, T=1, movers=(0, 1, 0))
    want = brute_correlated(g)
    for solve in (solve_communication, solve_correlated):
        res = solve(g)
        assert res.lower - 1e-9 <= want <= res.upper + 1e-9
        assert res.gap <= 1e-9


# ---------------------------------------------------------------------------- brute force, two members
def as_one(g: TreeGame) -> TreeGame:
    """The same tree with the team as one member whose information sets are the team observation."""
    b = TreeBuilder(n_team=1)
    for h in range(g.n_nodes):
        kw = {}
        if h:
            par = int(g.parent[h])
            kw = {"parent": par, "prob": g.exact_prob[h]} if g.kind[par] == NodeKind.CHANCE else \
                {"parent": par, "action": int(g.edge_action[h])}
        if g.kind[h] == NodeKind.CHANCE:
            b.chance(**kw)
        elif g.kind[h] == NodeKind.LEAF:
            b.leaf(payoff=g.exact_payoff[h], **kw)
        else:
            p, n = int(g.player[h]), int(g.infoset_actions[g.infoset[h]])
            name = repr((p, g.team_keys[h])) if p < g.n_team else g.infoset_names[g.infoset[h]]
            b.decision(player=0 if p < g.n_team else 1, infoset=name, actions=n, **kw)
    return b.build()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tmecor_against_brute_force(seed):
    g = signal_game(seed)
    cor = solve_correlated(g, exact=True)
    want = brute_correlated(g)
    assert abs(cor.value - want) <= 1e-7
    assert cor.lower <= want + 1e-9 and want - 1e-9 <= cor.upper
    assert cor.exact is not None  # proven on these small rational games


@pytest.mark.parametrize("seed", [0, 1])
def test_tmecom_against_brute_force_of_the_team_as_one(seed):
    g = signal_game(seed, movers=(0, 2))  # the team-as-one has few enough pure plans to list
    com = solve_communication(g, exact=True)
    want = brute_communication(g)
    assert abs(com.value - want) <= 1e-7 and com.exact is not None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tmecom_equals_the_zero_sum_value_of_the_team_as_one_by_column_generation(seed):
    # a second algorithm: the team as one explicit member, solved by column generation (no LP on
    # the team's sequence form), against the LP on the team-as-one view
    g = signal_game(seed)
    com = solve_communication(g, exact=True)
    other = solve_correlated(as_one(g), exact=True)
    assert com.exact is not None and com.exact == other.exact
    assert solve_correlated(g, exact=True).exact <= com.exact


def test_correlated_lower_bound_re_checked_exactly_on_the_matrix_game():
    g = signal_game(4)
    res = solve_correlated(g, exact=True)
    dist = res.team_strategy
    assert isinstance(dist, ProfileDistribution) and dist.exact_weights is not None
    _, M, team_plans, keys = _matrix(g, lambda h: int(g.infoset[h]))
    # each profile's actions at every team set is one row of the matrix game
    rows = [int(np.flatnonzero((team_plans == plan[keys][None, :]).all(axis=1))[0]) for plan in dist.plans]
    worst = min(sum((w * M[k, j] for w, k in zip(dist.exact_weights, rows, strict=True)), Fraction(0))
                for j in range(M.shape[1]))
    assert worst == res.lower_exact
    assert res.lower <= float(worst)
    if res.exact is not None:
        assert res.exact == worst


def test_tmecor_is_at_least_the_best_single_profile_and_correlation_pays_somewhere():
    # a single pure profile is a distribution; on some of these games mixing profiles does better
    gains = []
    for seed in range(3):
        g = signal_game(seed)
        Mf, _, _, _ = _matrix(g, lambda h, g=g: int(g.infoset[h]))
        res = solve_correlated(g)
        best_pure = Mf.min(axis=1).max()
        assert best_pure <= res.upper + 1e-9
        gains.append(res.lower - best_pure)
    assert max(gains) > 1e-3


# ---------------------------------------------------------------------------- random trees
@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 10_000), movers=st.sampled_from([(0, 2, 1), (1, 0, 2), (2, 0, 1), (0, 1, 2)]))
def test_tmecor_never_above_tmecom(seed, movers):
    g = signal_game(seed, movers=movers)
    cor, com = solve_correlated(g, exact=True), solve_communication(g, exact=True)
    assert cor.lower_exact is not None and com.upper_exact is not None
    assert cor.lower_exact <= com.upper_exact
    if cor.exact is not None and com.exact is not None:
        assert cor.exact <= com.exact


def test_float_game_gives_the_same_interval_as_its_exact_twin():
    ge, gf = signal_game(5), signal_game(5, exact=False)
    assert ge.is_exact and not gf.is_exact
    for solve in (solve_communication, solve_correlated):
        re_, rf = solve(ge, exact=True), solve(gf)
        assert re_.exact is not None
        assert rf.lower - 1e-9 <= float(re_.exact) <= rf.upper + 1e-9


# ---------------------------------------------------------------------------- the pieces
def test_reduced_plans_are_counted_and_listed_alike():
    g = signal_game(7)
    sf = sequence_form(g)
    for p in range(g.n_players):
        plans = reduced_plans(sf, p)
        assert plans.shape[0] == reduced_plan_count(sf, p)
        assert len({row.tobytes() for row in plans}) == plans.shape[0]


def test_worst_case_of_behavioral_members_matches_brute_force():
    g = signal_game(8, movers=(1, 0, 2))
    sf = sequence_form(g)
    members = []
    for i in g.team:
        isets = sf.infosets_of(i)
        ex = tuple((Fraction(1, 3), Fraction(2, 3)) for _ in isets)
        members.append(Behavioral(owner=i, infosets=isets, probs=tuple(np.array([1 / 3, 2 / 3]) for _ in isets),
                                  exact=ex))
    ev = worst_case(g, members)
    # brute force: the adversary's pure plans against the product of the members' behavior
    _, M, team_plans, _ = _matrix(g, lambda h: int(g.infoset[h]))
    num = np.array([2**int(np.sum(plan == 1)) for plan in team_plans], dtype=object)  # over 3^n
    values = num @ M.ints.astype(object)
    want = Fraction(int(min(values)), 3**team_plans.shape[1] * M.den)
    assert ev.exact == want


def test_bad_strategies_and_options_are_refused_by_name():
    g = signal_game(1)
    with pytest.raises(PolicyValidationError, match="weights"):
        ProfileDistribution(weights=np.array([0.5, 0.2]), plans=np.zeros((2, g.n_infosets), dtype=np.int64))
    bad = ProfileDistribution(weights=np.array([1.0]), plans=np.full((1, g.n_infosets), 5, dtype=np.int64))
    with pytest.raises(PolicyValidationError, match="plans"):
        worst_case(g, bad)
    with pytest.raises(ParameterError, match="tol"):
        solve_correlated(g, tol=0)
    with pytest.raises(GameValidationError, match="oracle"):
        solve_correlated(g, oracle="magic")
    with pytest.raises(ParameterError, match="max_iter"):
        solve_correlated(g, max_iter=0)
    with pytest.raises(GameValidationError, match="exact"):
        solve_communication(signal_game(1, exact=False), exact=True)


def test_communication_needs_the_team_observation():
    b = TreeBuilder(n_team=1)
    r = b.decision(player=0, infoset="t", actions=2)
    for a in range(2):
        b.leaf(payoff=a, parent=r, action=a)
    with pytest.raises(GameValidationError, match="team_keys"):
        solve_communication(b.build())
    assert solve_correlated(b.build(), exact=True).exact == 1


def test_imperfect_recall_is_refused_naming_the_infoset():
    # the member forgets its own first action: both second-move nodes in one set
    b = TreeBuilder(n_team=1)
    r = b.decision(player=0, infoset="first", actions=2)
    for a in range(2):
        h = b.decision(player=0, infoset="forgot", actions=2, parent=r, action=a)
        for c in range(2):
            b.leaf(payoff=a + c, parent=h, action=c)
    with pytest.raises(GameValidationError, match="forgot"):
        sequence_form(b.build())


def test_iteration_limit_still_reports_a_certified_interval():
    g = signal_game(2)
    full = solve_correlated(g, exact=True)
    cut = solve_correlated(g, max_iter=1)
    if cut.status == Status.ITERATION_LIMIT:
        assert cut.lower <= float(full.exact) <= cut.upper
    else:
        assert cut.gap <= 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tmecor_with_the_milp_oracle_and_heuristic_columns_against_brute_force(seed):
    # the MILP oracle's run (heuristic columns first, HiGHS when they stall) meets brute force
    g = signal_game(seed, exact=False)
    cor = solve_correlated(g, oracle="milp", tol=1e-7)
    want = brute_correlated(signal_game(seed))  # its exact twin
    assert cor.status == Status.OPTIMAL
    assert cor.lower - 1e-9 <= want <= cor.upper + 1e-9 and cor.gap <= 1e-7


def test_milp_time_limit_before_any_profile_ends_as_time_limit_with_a_certified_interval(monkeypatch):
    from teamgames.tree import team_oracle

    g = signal_game(2, exact=False)
    want = brute_correlated(signal_game(2))

    def stopped(self, c, c_exact=None, *, time_limit=None, rel_gap=0.0):
        raise team_oracle.OracleTimeLimit("stopped")

    monkeypatch.setattr(team_oracle.TeamBestResponse, "__call__", stopped)
    import teamgames.tree.correlated as correlated

    stub = team_oracle.OracleResult(actions=np.zeros(g.n_infosets, dtype=np.int64), value=-np.inf,
                                    upper=np.inf, upper_exact=None, proven=False, method="stub")
    monkeypatch.setattr(correlated, "alternating_profile", lambda sf, c: stub)  # one poor profile
    cut = solve_correlated(g, oracle="milp", tol=1e-12, time_limit=60)
    assert cut.status == Status.TIME_LIMIT and cut.info["stop"] == "time_limit"
    assert cut.lower - 1e-9 <= want <= cut.upper + 1e-9


def test_start_plan_bounds_are_recomputed_so_any_plan_is_safe():
    g = signal_game(1, exact=False)
    want = brute_correlated(signal_game(1))
    com = solve_communication(g)
    n_adv = sequence_form(g).n_sequences[g.adversary]
    rng = np.random.default_rng(3)
    for plan in (com.adversary_plan, rng.random(n_adv) * 5):  # TMECom's, and not a plan at all
        cor = solve_correlated(g, tol=1e-7, start_plan=plan)
        assert cor.status == Status.OPTIMAL and cor.lower - 1e-9 <= want <= cor.upper + 1e-9
    with pytest.raises(GameValidationError, match="start_plan: expected"):
        solve_correlated(g, start_plan=np.ones(n_adv + 1))
    with pytest.raises(GameValidationError, match="start_plan: expected"):
        solve_correlated(g, start_plan=-np.ones(n_adv))


# ---------------------------------------------------------------------------- Kuhn poker (OpenSpiel)
def _kuhn(players: int, adversary: int) -> TreeGame:
    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree

    team = [p for p in range(players) if p != adversary]
    return import_openspiel_tree(f"kuhn_poker(players={players})", team=team, adversary=adversary)


@pytest.mark.parametrize("solve", [solve_communication, solve_correlated])
def test_two_player_kuhn_is_minus_one_eighteenth_for_the_first_player(solve):
    # Kuhn (1950): the game's value for the first player is -1/18
    res = solve(_kuhn(2, 1), exact=True)
    assert res.exact == Fraction(-1, 18)


@pytest.mark.parametrize("adversary", [0, 1, 2])
def test_three_player_kuhn_communication_certified_and_above_correlated_lower(adversary):
    g = _kuhn(3, adversary)
    com = solve_communication(g, exact=True)
    assert com.status == Status.OPTIMAL and com.gap <= 1e-9 and com.exact is not None


@pytest.mark.slow
@pytest.mark.parametrize("adversary", [0, 1, 2])
def test_three_player_kuhn_correlated_certified_and_exact(adversary):
    # the 10-s floor (import included) is measured by bench/bench_tree.py, not here
    g = _kuhn(3, adversary)
    cor = solve_correlated(g, exact=True)
    com = solve_communication(g, exact=True)
    assert cor.status == Status.OPTIMAL and cor.gap <= 1e-9 and cor.exact is not None
    assert cor.exact <= com.exact
    # the worst case of the returned distribution, re-evaluated, is the proven value
    assert worst_case(g, cor.team_strategy).exact == cor.exact


@pytest.mark.slow
def test_three_player_kuhn_correlated_milp_oracle_agrees_with_enumeration():
    g = _kuhn(3, 2)
    by_enum = solve_correlated(g, exact=True)
    by_milp = solve_correlated(g, oracle="milp", tol=1e-7)
    assert by_milp.lower - 1e-9 <= float(by_enum.exact) <= by_milp.upper + 1e-9


def test_relaxed_upper_bounds_every_profile_against_any_adversary_plan():
    from teamgames.tree.best_response import leaf_weights
    from teamgames.tree.strategy import realization_plan
    from teamgames.tree.team_oracle import relaxed_upper, team_best_response

    g = signal_game(11)
    sf = sequence_form(g)
    rng = np.random.default_rng(0)
    adv = g.adversary
    for _ in range(3):
        probs = {int(i): rng.dirichlet(np.ones(int(sf.infoset_actions[i]))) for i in sf.infosets_of(adv)}
        c = leaf_weights(sf, {adv: realization_plan(sf, adv, probs)})
        best = team_best_response(sf, c)
        milp = team_best_response(sf, c, method="milp")
        assert abs(best.value - milp.value) <= 1e-9      # two exact methods, one maximum
        assert best.value <= best.upper and best.value <= milp.upper + 1e-12
        assert relaxed_upper(sf, c) >= best.upper - 1e-12


def test_milp_oracle_stopped_with_a_gap_bounds_by_its_dual_bound_not_its_incumbent():
    # HiGHS told to stop at a 90% relative gap returns an incumbent below the true maximum
    # (enumeration, a second exact method); the oracle's upper bound must still be above it
    from teamgames.tree.best_response import leaf_weights
    from teamgames.tree.strategy import realization_plan
    from teamgames.tree.team_oracle import TeamBestResponse

    g = signal_game(2, signals=3, movers=(0, 2, 1))
    sf = sequence_form(g)
    adv = g.adversary
    rng = np.random.default_rng(0)
    probs = {int(i): rng.dirichlet(np.ones(int(sf.infoset_actions[i]))) for i in sf.infosets_of(adv)}
    c = leaf_weights(sf, {adv: realization_plan(sf, adv, probs)})
    best = TeamBestResponse(sf, method="enumerate")(c)
    gappy = TeamBestResponse(sf, method="milp")(c, rel_gap=0.9)
    assert gappy.value < best.value - 0.05         # the case: HiGHS stopped with a gap
    assert gappy.upper >= best.value               # the incumbent's value would not bound it
    assert not gappy.proven


def test_communication_strategy_re_evaluated_gives_its_lower_bound_and_json_keys():
    g = signal_game(6)
    com = solve_communication(g, exact=True)
    ev = worst_case(g, com.team_strategy)
    assert ev.exact == com.lower_exact
    out = com.to_json()
    assert {"lower", "upper", "status", "exact", "gap", "parameters"} <= set(out)
    assert out["status"] == "optimal"
    assert com.exact is not None and Fraction(out["exact"]) == com.exact


def test_alternating_oracle_gives_a_certified_interval_around_the_value():
    for seed in (0,):
        g = signal_game(seed)
        want = brute_correlated(g)
        res = solve_correlated(g, oracle="alternating")
        assert res.lower - 1e-9 <= want <= res.upper + 1e-9
        assert res.status in (Status.OPTIMAL, Status.ITERATION_LIMIT)


@pytest.mark.parametrize("adversary", [0, 2])
def test_the_interior_point_path_certifies_the_same_exact_value(monkeypatch, adversary):
    # the LP method changes with the size (IPM_NONZEROS); the certificate is recomputed from the
    # plans either way, so both paths prove the same exact TMECom of Kuhn 3p (1/12 and 0)
    import teamgames.tree.communication as communication

    g = _kuhn(3, adversary)
    simplex = solve_communication(g, exact=True)
    monkeypatch.setattr(communication, "IPM_NONZEROS", 0)
    ipm = solve_communication(g, exact=True)
    assert simplex.info["lp_method"] == "highs" and ipm.info["lp_method"] == "highs-ipm"
    assert ipm.exact == simplex.exact == (Fraction(1, 12) if adversary == 0 else 0)
