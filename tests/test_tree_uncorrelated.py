"""TME (tree/uncorrelated.py): certified intervals checked against facts that hold for other reasons.

* a fine grid over the members' behavioral strategies, evaluated by brute force over the adversary's
  pure plans (its best response is pure): TME is at least the grid's best and at most the grid's best
  plus the grid's Lipschitz error;
* three-player matching pennies as a tree: TME = 0, TMECor = 1 (derived in docs/games.md);
* a team of one: TME is the zero-sum value (the communication LP, a second algorithm; Kuhn poker's
  -1/18, Kuhn 1950);
* TME <= TMECor <= TMECom on small random trees;
* where every member sees the state (an acyclic stochastic game unfolded into its tree), TME is the
  stochastic model's E_dec: the subgame after each step is the same stage game whatever the history,
  so TME decomposes into the backward induction of the stage team-maxmin problems that
  ``solve_decentralized`` certifies (a second algorithm on a second model).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from teamgames.errors import GameValidationError, ParameterError
from teamgames.tree import TreeBuilder, TreeGame
from teamgames.tree.communication import solve_communication
from teamgames.tree.correlated import solve_correlated
from teamgames.tree.evaluate import worst_case
from teamgames.tree.uncorrelated import solve_uncorrelated


def matching_pennies(n_team: int = 2) -> TreeGame:
    """OpenSpiel's matching_pennies_3p as a tree (n_team=2), or the two-player game (n_team=1).

    Three players: the team gets 2 on (H,H,H) and (T,T,T), -2 when the adversary matches member 0
    but member 1 does not, else 0 (the payoffs behind the formulas of docs/games.md).
    """
    b = TreeBuilder(n_team=n_team)
    r = b.decision(player=0, infoset="p0", actions=2, team_keys=("p0",) + ("-",) * (n_team - 1))
    for a in range(2):
        if n_team == 1:
            h = b.decision(player=1, infoset="adv", actions=2, parent=r, action=a)
            for d in range(2):
                b.leaf(payoff=1 if a == d else -1, parent=h, action=d)
            continue
        h = b.decision(player=1, infoset="p1", actions=2, parent=r, action=a, team_keys=(f"p0:{a}", "p1"))
        for c in range(2):
            k = b.decision(player=2, infoset="adv", actions=2, parent=h, action=c)
            for d in range(2):
                b.leaf(payoff=2 if a == c == d else (-2 if a == d != c else 0), parent=k, action=d)
    return b.build()


def chance_game(u: np.ndarray) -> TreeGame:
    """A fair coin c; member 0 sees c and plays a; member 1 sees nothing and plays b; the adversary
    sees nothing and plays d; the team gets ``u[c, a, b, d]`` (integers)."""
    b = TreeBuilder(n_team=2)
    root = b.chance()
    for c in range(2):
        n0 = b.decision(player=0, infoset=f"m0:{c}", actions=2, parent=root, prob="1/2",
                        team_keys=(f"m0:{c}", "m1"))
        for a in range(2):
            n1 = b.decision(player=1, infoset="m1", actions=2, parent=n0, action=a,
                            team_keys=(f"m0:{c}:{a}", "m1"))
            for bb in range(2):
                n2 = b.decision(player=2, infoset="adv", actions=2, parent=n1, action=bb)
                for d in range(2):
                    b.leaf(payoff=int(u[c, a, bb, d]), parent=n2, action=d)
    return b.build()


def team_of_three() -> TreeGame:
    """A one-path tree with three members, one action each (TME takes a team of at most two)."""
    b = TreeBuilder(n_team=3)
    r = b.decision(player=0, infoset="a", actions=1)
    h = b.decision(player=1, infoset="b", actions=1, parent=r, action=0)
    k = b.decision(player=2, infoset="c", actions=1, parent=h, action=0)
    m = b.decision(player=3, infoset="d", actions=1, parent=k, action=0)
    b.leaf(payoff=0, parent=m, action=0)
    return b.build()


def grid_best(u: np.ndarray, n: int) -> float:
    """max over p0, p1, q on a grid of min over d of the team's expected payoff (brute force)."""
    g = np.linspace(0.0, 1.0, n + 1)
    p0, p1, q = np.meshgrid(g, g, g, indexing="ij")
    P = [np.stack([p0, 1 - p0]), np.stack([p1, 1 - p1])]  # member 0's action probs per coin side
    Q = np.stack([q, 1 - q])
    vals = []
    for d in range(2):
        v = sum(0.5 * P[c][a] * Q[bb] * u[c, a, bb, d]
                for c, a, bb in itertools.product(range(2), repeat=3))
        vals.append(v)
    return float(np.minimum(*vals).max())


# TME < TMECor at both seeds, the grid's best not at a pure profile
@pytest.mark.parametrize("seed", [pytest.param(19, marks=pytest.mark.slow), 20])
def test_grid_brackets_the_certified_interval(seed: int) -> None:
    u = np.random.default_rng(seed).integers(-3, 4, size=(2, 2, 2, 2))
    tol, n = 1e-3, 40
    res = solve_uncorrelated(chance_game(u), tol=tol)
    assert res.status == "optimal" and res.gap <= tol
    best = grid_best(u, n)
    # every partial derivative of the payoff is at most sum |c_z| = sum |u| / 2 in absolute value;
    # the optimum is within h/2 of a grid point in each of the 3 coordinates
    lipschitz = float(np.abs(u).sum()) / 2 * 3 * (0.5 / n)
    assert best <= res.upper + 1e-12
    assert res.lower >= best - tol - 1e-12
    assert res.lower <= best + lipschitz
    # the returned profile attains the lower bound, re-evaluated exactly
    ev = worst_case(chance_game(u), list(res.team_strategy), exact=True)  # type: ignore[arg-type]
    assert ev.exact == res.lower_exact and ev.exact is not None and float(ev.exact) >= res.lower


def test_matching_pennies_tme_zero_tmecor_one() -> None:
    g = matching_pennies()
    res = solve_uncorrelated(g, tol=1e-3)
    assert res.status == "optimal"
    assert res.lower <= 0.0 <= res.upper and res.gap <= 1e-3
    assert res.lower_exact is not None and res.lower_exact <= 0
    cor = solve_correlated(g, exact=True)
    assert cor.exact == 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_team_of_one_is_the_zero_sum_value(seed: int) -> None:
    rng = np.random.default_rng(seed)
    b = TreeBuilder(n_team=1)
    root = b.chance()
    for c in range(2):
        n0 = b.decision(player=0, infoset=f"t:{c}", actions=2, parent=root, prob="1/2", team_keys=(f"t:{c}",))
        for a in range(2):
            n1 = b.decision(player=1, infoset=f"adv:{a}", actions=3, parent=n0, action=a)
            for d in range(3):
                b.leaf(payoff=int(rng.integers(-4, 5)), parent=n1, action=d)
    g = b.build()
    res = solve_uncorrelated(g, tol=1e-9)
    com = solve_communication(g, exact=True)
    assert res.status == "optimal" and res.iterations <= 1
    assert com.exact is not None
    assert res.lower - 1e-9 <= float(com.exact) <= res.upper + 1e-12
    assert res.lower_exact == com.exact  # the LP's vertex rounds to the exact optimum here


def test_matching_pennies_team_of_one() -> None:
    res = solve_uncorrelated(matching_pennies(1), exact=True)
    assert res.lower_exact == 0 and res.upper >= 0 and res.gap <= 1e-6


@pytest.mark.parametrize("seed", [3, 4, pytest.param(20, marks=pytest.mark.slow)])
def test_tme_below_tmecor_below_tmecom(seed: int) -> None:
    u = np.random.default_rng(seed).integers(-3, 4, size=(2, 2, 2, 2))
    g = chance_game(u)
    tme = solve_uncorrelated(g, tol=1e-3)
    cor = solve_correlated(g, tol=1e-9)
    com = solve_communication(g, tol=1e-9)
    assert tme.lower <= cor.upper + 1e-9 and cor.lower <= com.upper + 1e-9
    assert tme.upper <= cor.upper + 1e-12  # the cap


def test_bad_options_and_teams_of_three() -> None:
    g = matching_pennies()
    with pytest.raises(ParameterError, match="max_nodes"):
        solve_uncorrelated(g, max_nodes=0)
    with pytest.raises(ParameterError, match="tol"):
        solve_uncorrelated(g, tol=-1.0)
    with pytest.raises(GameValidationError, match="n_team"):
        solve_uncorrelated(team_of_three())


@pytest.mark.slow
def test_kuhn_three_players_adversary_seat_0() -> None:
    """Kuhn poker, 3 players, player 0 the adversary: certified to 1e-6, below TMECor = 5/132
    (column generation, exact), the returned profile's exact worst case being the lower bound."""
    from fractions import Fraction

    from teamgames.openspiel_tree import import_openspiel_tree

    g = import_openspiel_tree("kuhn_poker(players=3)", team=[1, 2], adversary=0)
    res = solve_uncorrelated(g, tol=1e-6, max_nodes=2000)
    assert res.status == "optimal" and res.gap <= 1e-6
    assert res.lower_exact is not None and res.lower_exact <= Fraction(5, 132)
    ev = worst_case(g, list(res.team_strategy), exact=True)  # type: ignore[arg-type]
    assert ev.exact == res.lower_exact


# ---------------------------------------------------------------------------- the command line
def _save(tmp_path, game: TreeGame, name: str = "t.json") -> str:
    from teamgames.tree.format import save_tree

    save_tree(game, tmp_path / name)
    return name


@pytest.mark.slow
def test_cli_solve_all_on_a_tree_prints_tme(tmp_path, capsys, monkeypatch) -> None:
    """Three-player matching pennies: TME = 0 (docs/games.md), TMECor = 1, so TMECor - TME = 1 and
    no ratio (TME's lower bound is not positive); the text gives the three values first."""
    import json

    from cli_run import run_main

    monkeypatch.chdir(tmp_path)
    f = _save(tmp_path, matching_pennies())
    code, out, _ = run_main(capsys, "solve", f, "--equilibrium", "all", "--tol", "1e-6", "--format", "json")
    data = json.loads(out)
    dec = data["decentralized"]
    assert code == 0 and dec["status"] == "optimal" and dec["lower"] <= 0.0 <= dec["upper"]
    assert dec["upper"] - dec["lower"] <= 1e-6 and data["correlated"]["exact"] == "1"
    d = data["versus_decentralized"]["correlated"]
    assert d["difference"]["lower"] <= 1.0 <= d["difference"]["upper"] and d["ratio"]["lower"] is None
    code, out, _ = run_main(capsys, "solve", f, "--equilibrium", "all", "--tol", "1e-6")
    lines = out.splitlines()
    assert code == 0 and [ln.split(":")[0] for ln in lines[:3]] == [
        "TMECor (correlated)", "TMECom (communication)", "TME (decentralized)"]
    assert "TMECor - TME: in [" in out and "TMECor / TME" not in out
    assert max(map(len, lines)) <= 100


@pytest.mark.slow
def test_cli_tme_moves_with_a_shift_of_the_payoffs(tmp_path, capsys, monkeypatch) -> None:
    """Adding 10 to every payoff adds 10 to TME and TMECor (each is a max-min of an expectation over a
    probability distribution of leaves): the difference is unchanged, and with both values positive the
    ratio is printed and brackets (TMECor + 10) / (TME + 10)."""
    import json

    from cli_run import run_main

    monkeypatch.chdir(tmp_path)
    u = np.random.default_rng(20).integers(-3, 4, size=(2, 2, 2, 2))
    out = {}
    for shift in (0, 10):
        f = _save(tmp_path, chance_game(u + shift), f"g{shift}.json")
        code, text, _ = run_main(capsys, "solve", f, "--equilibrium", "both", "--tol", "1e-4",
                                 "--format", "json")
        assert code == 0
        out[shift] = json.loads(text)
    a, b = out[0], out[10]
    for eq in ("correlated", "decentralized"):
        assert b[eq]["lower"] - 10 <= a[eq]["upper"] + 1e-9 and a[eq]["lower"] <= b[eq]["upper"] - 10 + 1e-9
    r = b["versus_decentralized"]["correlated"]["ratio"]
    assert r["lower"] is not None and b["decentralized"]["lower"] > 0
    cor, tme = b["correlated"], b["decentralized"]
    assert r["lower"] <= cor["upper"] / tme["lower"] and cor["lower"] / tme["upper"] <= r["upper"] + 1e-12
    code, text, _ = run_main(capsys, "solve", "g10.json", "--equilibrium", "both", "--tol", "1e-4")
    assert "TMECor / TME: in [" in text and "TMECor - TME: in [" in text


def test_cli_tme_node_limit_and_refusals(tmp_path, capsys, monkeypatch) -> None:
    import json

    from cli_run import assert_refused, run_main

    monkeypatch.chdir(tmp_path)
    u = np.random.default_rng(20).integers(-3, 4, size=(2, 2, 2, 2))
    f = _save(tmp_path, chance_game(u))
    code, text, _ = run_main(capsys, "solve", f, "--equilibrium", "decentralized", "--max-iter", "1",
                             "--tol", "1e-9", "--format", "json")
    dec = json.loads(text)["decentralized"]
    assert code == 0 and dec["status"] == "node_limit" and dec["iterations"] == 1
    assert dec["lower"] <= dec["upper"] and dec["parameters"]["max_nodes"] == 1
    assert_refused(capsys, "solve", f, "--equilibrium", "correlated", "--max-iter", "3",
                   fragment="--max-iter")
    assert_refused(capsys, "solve", f, "--equilibrium", "decentralized", "--save-policy", "s.json",
                   fragment="--save-policy")
    g3 = _save(tmp_path, team_of_three(), "three.json")
    assert_refused(capsys, "solve", g3, "--equilibrium", "all", fragment="team of 1 or 2")
    assert_refused(capsys, "solve", g3, "--equilibrium", "both", fragment="has 3")


# ---------------------------------------------------------------------------- cross-checks
def two_step_game(seed: int):
    """An acyclic exact game: two members x 2 actions, adversary 2; S0 -> S1 | S2 -> end."""
    import random
    from fractions import Fraction

    from teamgames.game import TeamGame

    rng = random.Random(seed)
    reward = [[[[Fraction(rng.randint(-4, 4), rng.choice((1, 2))) for _ in range(2)] for _ in range(2)]
               for _ in range(2)] for _ in range(3)]
    entries = []
    for a1, a2, b in itertools.product(range(2), repeat=3):
        entries += [[0, a1, a2, b, 1, Fraction(rng.randint(0, 4), 8)],
                    [0, a1, a2, b, 2, Fraction(rng.randint(0, 4), 8)]]
    return TeamGame.from_arrays(reward=reward, transition={"sparse": entries}, discount=1,
                                initial=[1, 0, 0], states=["S0", "S1", "S2"], name=f"two-step {seed}")


# seed 1: TME < TMECor, the branch-and-bound's own bound certifies it; seeds 0, 2: TME = TMECor
@pytest.mark.parametrize("seed", [1, pytest.param(0, marks=pytest.mark.slow),
                                  pytest.param(2, marks=pytest.mark.slow)])
def test_unfolded_stochastic_game_has_tme_equal_to_e_dec(seed: int) -> None:
    from teamgames.decentralized import solve_decentralized
    from teamgames.tree.from_stochastic import tree_from_stochastic

    game = two_step_game(seed)
    dec = solve_decentralized(game, tol=1e-9)
    tme = solve_uncorrelated(tree_from_stochastic(game), tol=1e-5)
    assert tme.status == "optimal" and dec.status == "optimal"
    assert tme.lower <= dec.upper + 1e-12 and dec.lower <= tme.upper + 1e-12


@pytest.mark.slow
def test_kuhn_two_players_team_of_one_is_minus_one_eighteenth() -> None:
    """Kuhn (1950): the first player's value of two-player Kuhn poker is -1/18."""
    from fractions import Fraction

    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree

    res = solve_uncorrelated(import_openspiel_tree("kuhn_poker", team=[0], adversary=1), tol=1e-9)
    assert res.status == "optimal" and res.lower - 1e-9 <= -1 / 18 <= res.upper + 1e-12
    assert res.lower_exact is not None and res.lower_exact <= Fraction(-1, 18)


@pytest.mark.slow
def test_kuhn_three_players_seat_2_tme_equals_tmecor() -> None:
    """Player 2 the adversary: TME = TMECor = -1/24 (a pure profile in TMECor's support attains it),
    proven exactly, below TMECom = 0."""
    from fractions import Fraction

    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree

    g = import_openspiel_tree("kuhn_poker(players=3)", team=[0, 1], adversary=2)
    cor = solve_correlated(g, exact=True)
    res = solve_uncorrelated(g, exact=True, correlated=cor)
    com = solve_communication(g, exact=True)
    assert cor.exact == res.exact == Fraction(-1, 24) and com.exact is not None and com.exact >= cor.exact


@pytest.mark.slow  # about 4 s: the stochastic import and E_dec, the tree import and TME
def test_goofspiel_perfect_information_three_cards_tme_is_the_stochastic_e_dec():
    # members who see the state gain nothing from a hidden-information solver: the tree's TME is
    # the stochastic model's decentralized value of the same game, two algorithms on two models
    pytest.importorskip("pyspiel")
    import teamgames as tg
    from teamgames.openspiel import from_openspiel
    from teamgames.openspiel_tree import import_openspiel_tree

    spec = "goofspiel(players=3,imp_info=False,num_cards=3)"
    dec = tg.solve_decentralized(from_openspiel(spec, team=[0, 1], adversary=2))
    tme = solve_uncorrelated(import_openspiel_tree(spec, team=[0, 1], adversary=2))
    assert dec.status == "optimal" and tme.status == "optimal"
    assert tme.lower <= dec.upper + 1e-9 and dec.lower <= tme.upper + 1e-9
    assert tme.exact is not None and tme.exact == dec.lower_exact


@pytest.mark.slow  # about 3 s: the branch-and-bound to 1e-9 and TMECor exactly, for the comparison
def test_without_a_relaxation_tmecor_bounds_and_an_equal_profile_proves(monkeypatch) -> None:
    """Above MAX_PRODUCTS no box is relaxed: the interval is [a profile's exact worst case, TMECor].
    Matching pennies keeps the interval [<= 0, 1] (TME = 0, TMECor = 1, docs/games.md); on a tree
    whose TMECor (column generation, exact) is attained by a pure profile of its support (seed 21)
    the profile proves TME = TMECor, which the branch-and-bound with its relaxations confirms."""
    import teamgames.tree.uncorrelated as unc

    u = np.random.default_rng(21).integers(-3, 4, size=(2, 2, 2, 2))
    full = solve_uncorrelated(chance_game(u), tol=1e-9)
    cor = solve_correlated(chance_game(u), exact=True)
    monkeypatch.setattr(unc, "MAX_PRODUCTS", 0)
    res = solve_uncorrelated(matching_pennies(), tol=1e-6)
    assert res.status == "node_limit" and res.info["stop"] == "products"
    assert res.upper == 1.0 and res.lower_exact is not None and res.lower_exact <= 0 <= res.upper
    res = solve_uncorrelated(chance_game(u), tol=1e-9, exact=True)
    assert res.status == "optimal" and res.exact is not None and res.exact == cor.exact
    assert res.iterations == 0 and full.lower - 1e-9 <= float(res.exact) <= full.upper + 1e-9
