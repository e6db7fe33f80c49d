"""Learners on the information sets of a game tree: soundness, determinism, the worst-case bounds.

The guessing game below is worked out on paper.  Members 0 and 1 each pick A or B without seeing
the other; the adversary, seeing neither, guesses a letter; the team wins 1 when the members agree
and the adversary guessed the other letter, else 0.

* TMECor = 1/2: the team plays (A, A) and (B, B) with probability 1/2 each and wins whenever the
  guess is wrong (probability 1/2 whatever the adversary does); no team strategy gets more against
  a uniform guess, which is wrong with probability 1/2 on every profile.
* TME = 1/4: with ``p = P(member 0 plays A)`` and ``q`` member 1's, guessing B costs ``pq`` and A
  ``(1-p)(1-q)``; ``min(pq, (1-p)(1-q)) <= sqrt(p(1-p) q(1-q)) <= 1/4``, met at ``p = q = 1/2``.
* Every pure profile is worth 0 (agreeing members are guessed), so a learner without a signal, whose
  greedy strategy is pure, gets 0.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from teamgames.errors import ParameterError
from teamgames.learning.adversaries import MistakeModel
from teamgames.learning.tree_learners import TreeQConfig, train_tree, train_tree_setting
from teamgames.learning.tree_play import TreeTables, TreeUniformAdversary, sample_episodes
from teamgames.tree.model import TreeBuilder
from teamgames.tree.strategy import Behavioral, ProfileDistribution


def guessing_game():
    b = TreeBuilder(n_team=2, name="guess")
    r = b.decision(player=0, infoset="m0", actions=("A", "B"))
    for a in range(2):
        h = b.decision(player=1, infoset="m1", actions=("A", "B"), parent=r, action=a)
        for c in range(2):
            x = b.decision(player=2, infoset="adv", actions=("A", "B"), parent=h, action=c)
            for d in range(2):
                b.leaf(payoff=1 if (a == c and d != a) else 0, parent=x, action=d)
    return b.build()


GAME = guessing_game()


def _guess_value_behavioral(strategy):
    p = {s.owner: s.exact[0][0] for s in strategy}  # probability of A
    return min(p[0] * p[1], (1 - p[0]) * (1 - p[1]))


def _guess_value_profiles(dist: ProfileDistribution):
    wins = {0: Fraction(0), 1: Fraction(0)}  # guess A / guess B
    for w, plan in zip(dist.exact_weights, dist.plans.tolist(), strict=True):
        a0, a1 = plan[0], plan[1]
        for guess in (0, 1):
            if a0 == a1 and guess != a0:
                wins[guess] += w
    return min(wins.values())


def test_shared_signal_reaches_tmecor_on_paper():
    r = train_tree(GAME, TreeQConfig(signal="shared", levels=2, episodes=4000), rng=0)
    assert isinstance(r.strategy, ProfileDistribution)
    assert r.exact == Fraction(1, 2) == _guess_value_profiles(r.strategy)


def test_no_signal_is_pure_and_worth_zero():
    for seed in range(3):
        r = train_tree(GAME, TreeQConfig(episodes=1000), rng=seed)
        assert all(isinstance(s, Behavioral) for s in r.strategy)
        assert all(max(q) == 1 for s in r.strategy for q in s.exact)
        assert r.exact == 0 == _guess_value_behavioral(r.strategy)


def test_fresh_signal_each_step_stays_below_tme_and_can_reach_it():
    values = []
    for seed in range(4):
        r = train_tree(GAME, TreeQConfig(signal="each", levels=2, episodes=4000), rng=seed)
        assert r.exact == _guess_value_behavioral(r.strategy) <= Fraction(1, 4)
        assert np.all(r.curve_values <= 0.25 + 1e-12)
        values.append(r.exact)
    assert Fraction(1, 4) in values


def test_shared_signal_never_exceeds_tmecor_over_levels_and_adversaries():
    for levels, adversary in ((3, "best-response"), (4, "learning"), (2, "uniform"), (2, "best-response-pure"),
                              (2, "fictitious-play")):
        r = train_tree(GAME, TreeQConfig(signal="shared", levels=levels, episodes=1000), adversary=adversary,
                       rng=1)
        assert r.exact == _guess_value_profiles(r.strategy) <= Fraction(1, 2)
        assert r.adversary == adversary


def test_same_seed_same_run():
    cfg = TreeQConfig(signal="shared", levels=3, episodes=1500, batch=300, eval_points=5)
    a = train_tree(GAME, cfg, adversary="learning", rng=7)
    b = train_tree(GAME, cfg, adversary="learning", rng=7)
    assert a.to_json() == b.to_json()
    assert np.array_equal(a.strategy.plans, b.strategy.plans)
    assert a.curve_episodes.tolist() == [300, 600, 900, 1200, 1500]


def test_settings_run_with_their_signal_and_mistakes():
    for setting in ("NP", "VA", "GV", "GM"):
        r = train_tree_setting(GAME, setting, levels=2, member=None, episodes=1000, rng=3)
        shared = setting in ("GV", "GM")
        assert isinstance(r.strategy, ProfileDistribution) == shared
        assert (r.mistakes is None) == (setting == "NP")
        assert r.config.mi == (0.1 if setting == "GM" else 0.0)
        bound = Fraction(1, 2) if shared else Fraction(0)  # pure profiles without a signal: 0
        assert r.exact <= bound


def test_outcome_sampling_matches_the_exact_expectation():
    # chance deals member 0 a card H (1/3) or L (2/3); member 0 stops (payoff 1 if H else 0) or goes on;
    # then the adversary picks left (payoff 2) or right (payoff -1).  Uniform play everywhere:
    # E = 1/3 (1/2 * 1 + 1/2 * 1/2) + 2/3 (1/2 * 0 + 1/2 * 1/2) = 1/4 + 1/6 = 5/12.
    b = TreeBuilder(n_team=1)
    root = b.chance()
    for card, p, stop in (("H", "1/3", 1), ("L", "2/3", 0)):
        h = b.decision(player=0, infoset=card, actions=("stop", "go"), parent=root, prob=p)
        b.leaf(payoff=stop, parent=h, action=0)
        x = b.decision(player=1, infoset="adv", actions=("left", "right"), parent=h, action=1)
        b.leaf(payoff=2, parent=x, action=0)
        b.leaf(payoff=-1, parent=x, action=1)
    game = b.build()
    tables = TreeTables(game)
    uniform = TreeUniformAdversary(tables)

    class Team:
        def act(self, infosets, levels, episodes, rng):
            return uniform.act(infosets, rng)

    ep = sample_episodes(tables, Team(), uniform, n=40_000, shared=None, levels=1,
                         rng=np.random.default_rng(5))
    sd = ep.payoff.std() / np.sqrt(ep.payoff.size)
    assert abs(ep.payoff.mean() - 5 / 12) < 4 * sd
    # the team's records are its own information sets only, one per episode
    assert set(ep.team[:, 1].tolist()) <= set(game.infosets_of(0).tolist())
    assert ep.team.shape[0] == 40_000


@pytest.mark.parametrize("kwargs", [
    {"signal": "z"}, {"levels": 0}, {"signal": "none", "levels": 2}, {"signal": "shared", "levels": 1},
    {"signal": "each", "levels": 2, "mi": 0.1}, {"mi": -1.0}, {"alpha": 0.0}, {"epsilon": (2.0, 0.0)},
    {"epsilon": 0.1}, {"episodes": 0}, {"batch": 1.5}, {"decay": 2.0}, {"refresh": 0},
])
def test_bad_config_raises_parameter_error(kwargs):
    with pytest.raises(ParameterError):
        TreeQConfig(**kwargs)


def test_bad_arguments_raise_parameter_error():
    with pytest.raises(ParameterError, match="adversary"):
        train_tree(GAME, adversary="oracle", rng=0)
    with pytest.raises(ParameterError, match="mistake member"):
        train_tree(GAME, mistakes=MistakeModel("worst", 0.2, 5), rng=0)
    with pytest.raises(ParameterError, match="config"):
        train_tree(GAME, {"episodes": 10}, rng=0)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="setting"):
        train_tree_setting(GAME, "XX", levels=2, rng=0)


@pytest.mark.slow
def test_solvers_agree_with_the_paper_values_and_bound_the_learners():
    from teamgames.tree.correlated import solve_correlated
    from teamgames.tree.uncorrelated import solve_uncorrelated

    cor = solve_correlated(GAME, exact=True)
    tme = solve_uncorrelated(GAME, tol=1e-2)  # a loose certificate keeps the test cheap
    assert cor.exact == Fraction(1, 2)
    assert tme.lower - 1e-9 <= 0.25 <= tme.upper + 1e-9 and tme.upper < 0.5
    r = train_tree(GAME, TreeQConfig(signal="each", levels=4, episodes=2000), rng=2)
    assert r.value <= tme.upper + 1e-9


@pytest.mark.slow
def test_kuhn_learned_worst_cases_stay_below_the_certified_values():
    pytest.importorskip("pyspiel")
    from teamgames.openspiel_tree import import_openspiel_tree
    from teamgames.tree.correlated import solve_correlated
    from teamgames.tree.uncorrelated import solve_uncorrelated

    game = import_openspiel_tree("kuhn_poker(players=3)", team=[0, 1], adversary=2)
    cor, tme = solve_correlated(game), solve_uncorrelated(game)
    for signal, levels in (("none", 1), ("shared", 4), ("each", 4)):
        r = train_tree(game, TreeQConfig(signal=signal, levels=levels, episodes=2000, eval_points=4), rng=0)
        bound = cor.upper if signal == "shared" else tme.upper
        assert r.value <= bound + 1e-9
        assert np.all(r.curve_values <= bound + 1e-9)


@pytest.mark.parametrize("signal, levels, member", [("shared", 3, None), ("each", 2, 1), ("none", 1, 0)])
def test_team_reach_of_the_training_play_matches_its_samples(signal, levels, member):
    # the best-response adversary answers the reach of the team's training play (exploration and
    # mistakes included): it must be the leaf frequencies that play produces
    from teamgames.learning.tree_learners import _Team, _team_reach

    cfg = TreeQConfig(signal=signal, levels=levels, batch=20_000)
    tables = TreeTables(GAME)
    team = _Team(tables, cfg, MistakeModel("worst", 0.4, member))
    gen = np.random.default_rng(11)
    team.Q = np.where(tables.valid[:, None, :], gen.normal(size=team.Q.shape), -np.inf)
    team.eps = 0.2
    rho = _team_reach(team)
    n = cfg.batch
    team.who = gen.integers(0, 2, size=n) if member is None else np.full(n, member)
    shared = gen.integers(0, levels, size=n) if signal == "shared" else None
    ep = sample_episodes(tables, team, TreeUniformAdversary(tables), n=n, shared=shared, levels=levels,
                         rng=gen)
    # the leaf of an episode: its two members' actions and the adversary's (rows in episode order)
    acts = ep.team[np.lexsort((ep.team[:, 1], ep.team[:, 0])), 3].reshape(n, 2)
    leaf = acts[:, 0] * 4 + acts[:, 1] * 2 + ep.adversary[:, 2]
    freq = np.bincount(leaf, minlength=8) / n
    want = rho * 0.5  # uniform adversary: each leaf's reach times 1/2
    order = np.argsort(tables.sf.leaves)  # leaves of the sequence form, in node order
    want = want[order]
    assert np.all(np.abs(freq - want) < 4 * np.sqrt(want * (1 - want) / n) + 1e-3)
