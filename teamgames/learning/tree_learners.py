r"""Tabular team learners on the information sets of a game tree, with and without a signal ``z``.

Every team member ``i`` keeps a table ``Q_i(I, z, a)`` over its *own* information sets ``I``, the
signal level ``z`` and the actions of ``I``, and learns it from episodes sampled through chance
(:func:`teamgames.learning.tree_play.sample_episodes`): every-visit constant-alpha Monte-Carlo
control (Sutton and Barto 2018, section 5.4),

.. math::

    Q_i(I, z, a) \leftarrow Q_i(I, z, a) + \alpha \big[\bar G(I, z, a) - Q_i(I, z, a)\big],

with ``bar G`` the mean team payoff of the batch's episodes that played ``a`` at ``(I, z)``.  It is
sound for a tree: with perfect recall ``E[G | I, z, a]`` is the member's expected payoff of ``a``
given all it knows, ``sum_{h in I} P(h | I, z) Q(h, a)``, and ``P(h | I, z)`` is proportional to
the other players' and chance's reach of ``h`` (the member's own reach is the same at every
``h in I``), so its argmax is the member's best local reply, the counterfactual one (Zinkevich et
al. 2007).  Members act epsilon-greedily; the learned strategy is the greedy rule
``mu_i(I, z) = argmax_a Q_i(I, z, a)`` (plus the MI bonus below, when on).

The signal ``z`` (uniform on ``K`` levels, hidden from the adversary) comes in three modes:

* ``"none"`` -- ``K = 1``: each member's learned strategy is a pure behavioral one; the team's is a
  profile of independent behavioral strategies, so its worst case is at most **TME**;
* ``"shared"`` -- one ``z`` per episode, seen by every member (the seed's device): the team plays
  the profile of pure plans ``(mu_i(., z))_i`` with probability ``1/K``, a distribution over
  profiles (:class:`~teamgames.tree.strategy.ProfileDistribution`), at most **TMECor**;
* ``"each"`` -- a fresh ``z`` at every decision, seen by the deciding member only: member ``i``
  plays ``a`` at ``I`` with probability ``#{z : mu_i(I, z) = a} / K``, independently of the others --
  a profile of behavioral strategies again, at most **TME**.

Each learned strategy's worst case is computed exactly by :func:`teamgames.tree.evaluate.worst_case`
(exact rationals on an exact game: the probabilities are multiples of ``1/K``).

The paper's training settings (:data:`TREE_SETTINGS`, as in :mod:`teamgames.learning.experiment`):
``NP`` no mistakes, no signal; ``VA`` a member makes Eq. 2 mistakes (plays its argmin-Q action) at
a rate during training; ``GV`` VA with the shared ``z``; ``GM`` GV with the mutual-information
bonus, carried over from :mod:`teamgames.learning.qlearning`: the decision rule is
``argmax_a Q_i(I, z, a) + lambda_t (log q_i(z | I, a) + log K)`` with ``q_i`` the exponentially
weighted frequency of the levels at which ``a`` was played at ``I``, and
``lambda_t = lambda_I * (payoff range) / log K * eps_t / eps_0`` (on a tree the payoff range
replaces the stochastic model's ``1 - gamma`` scale).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._rng import RngLike, as_generator
from ..errors import ParameterError
from ..options import check_choice, check_count, check_fraction, check_nonnegative
from ..tree.evaluate import worst_case
from ..tree.model import TreeGame
from ..tree.strategy import Behavioral, ProfileDistribution, realization_plan
from .adversaries import MistakeModel
from .qlearning import _bonus_table, _schedule
from .tree_play import Episodes, TreeTables, batch_mean_step, make_tree_adversary, sample_episodes

__all__ = ["TreeQConfig", "TreeLearningResult", "train_tree", "train_tree_setting", "TREE_SETTINGS",
           "SIGNAL_MODES", "greedy_tree_strategy"]

#: The signal modes (see the module docstring).
SIGNAL_MODES = ("none", "shared", "each")
#: The paper's training settings carried over to trees.
TREE_SETTINGS = ("NP", "VA", "GV", "GM")


@dataclass(frozen=True)
class TreeQConfig:
    """The hyperparameters of :func:`train_tree`, checked when the record is made.

    Attributes
    ----------
    signal, levels
        The signal mode (:data:`SIGNAL_MODES`) and its number of levels ``K`` (1 exactly for
        ``"none"``, at least 2 otherwise).
    episodes, batch
        Episodes in total, and episodes sampled together per update.
    eval_points
        Points of the learning curve (each an exact worst case).
    alpha
        Monte-Carlo step size, in ``(0, 1]``.
    epsilon, decay
        Exploration, linear from ``epsilon[0]`` to ``epsilon[1]`` over the first ``decay``
        fraction of training.
    mi
        ``lambda_I``, the weight of the mutual-information bonus (0: off; needs ``"shared"``).
    mi_rate
        Step size of the level posterior ``q_i(z | I, a)``.
    refresh
        Batches between two best responses of the best-response adversary.
    adversary_epsilon, adversary_alpha
        The learning adversary's exploration and step size.
    """

    signal: str = "none"
    levels: int = 1
    episodes: int = 20_000
    batch: int = 200
    eval_points: int = 10
    alpha: float = 0.1
    epsilon: tuple[float, float] = (0.3, 0.02)
    decay: float = 0.8
    mi: float = 0.0
    mi_rate: float = 0.05
    refresh: int = 1
    adversary_epsilon: float = 0.1
    adversary_alpha: float = 0.1

    def __post_init__(self) -> None:
        check_choice(self.signal, SIGNAL_MODES, "signal")
        for name in ("levels", "episodes", "batch", "refresh", "eval_points"):
            check_count(getattr(self, name), name)
        if self.signal == "none" and self.levels != 1:
            raise ParameterError(f"levels: {self.levels} levels with signal 'none' (give 1)")
        if self.signal != "none" and self.levels < 2:
            raise ParameterError(f"levels: signal {self.signal!r} needs at least 2 levels, not {self.levels}")
        check_nonnegative(self.mi, "mi")
        if self.mi > 0 and self.signal != "shared":
            raise ParameterError("mi: the mutual-information bonus needs the shared signal")
        for name in ("alpha", "mi_rate", "adversary_alpha"):
            check_fraction(getattr(self, name), name, open_low=True)
        if not (isinstance(self.epsilon, (tuple, list)) and len(self.epsilon) == 2):
            raise ParameterError(f"epsilon: {self.epsilon!r} must be a pair (start, end)")
        for e in self.epsilon:
            check_fraction(e, "epsilon")
        check_fraction(self.decay, "decay")
        check_fraction(self.adversary_epsilon, "adversary_epsilon")


@dataclass(frozen=True, eq=False)
class TreeLearningResult:
    """A finished learning run on a tree.

    Attributes
    ----------
    strategy
        The learned team strategy: a :class:`~teamgames.tree.strategy.ProfileDistribution`
        (shared signal) or one :class:`~teamgames.tree.strategy.Behavioral` per member.
    value, exact
        Its worst case (a proven lower bound; :func:`teamgames.tree.evaluate.worst_case`) and the
        exact rational value when the game is exact.
    curve_episodes, curve_values
        After ``curve_episodes[j]`` episodes the greedy strategy's worst case was ``curve_values[j]``.
    adversary, config, mistakes
        The training adversary's name, the hyperparameters and the mistake model (or None).
    """

    strategy: ProfileDistribution | tuple[Behavioral, ...]
    value: float
    exact: Fraction | None
    curve_episodes: NDArray[np.int64]
    curve_values: NDArray[np.float64]
    adversary: str
    config: TreeQConfig
    mistakes: MistakeModel | None

    def to_json(self) -> dict[str, Any]:
        """JSON-ready summary (no wall time: the same seed gives the same record)."""
        return {"value": float(self.value), "exact": None if self.exact is None else str(self.exact),
                "curve_episodes": self.curve_episodes.tolist(),
                "curve_values": [float(v) for v in self.curve_values], "adversary": self.adversary,
                "config": {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self.config).items()},
                "mistakes": None if self.mistakes is None else asdict(self.mistakes)}


class _Team:
    """The members' tables and their epsilon-greedy play (rows: the game's information sets)."""

    def __init__(self, tables: TreeTables, cfg: TreeQConfig, mistakes: MistakeModel | None) -> None:
        g = tables.game
        self.tables, self.cfg, self.mistakes = tables, cfg, mistakes
        K, A = cfg.levels, tables.A
        self.Q = np.where(tables.valid[:, None, :], 0.0, -np.inf).repeat(K, axis=1)
        self.post = np.full((g.n_infosets, A, K), 1.0 / K)
        self.owner = np.asarray(g.infoset_player, dtype=np.int64)
        self.eps = cfg.epsilon[0]
        self.lam = 0.0
        self.who = np.zeros(cfg.batch, dtype=np.int64)  # the mistaken member of each episode

    def decision_values(self) -> NDArray[np.float64]:
        """``(I, K, A)``: ``Q`` plus the MI bonus (``-inf`` at missing actions)."""
        if self.lam <= 0:
            return self.Q
        return self.Q + self.lam * _bonus_table(self.post)

    def act(self, infosets: NDArray[np.int64], levels: NDArray[np.int64], episodes: NDArray[np.int64],
            rng: np.random.Generator) -> NDArray[np.int64]:
        vals = self.decision_values()[infosets, levels]
        greedy = np.argmax(vals, axis=1)
        m = self.tables.n_actions[infosets]
        rand = np.floor(rng.random(infosets.size) * m).astype(np.int64)
        out = np.where(rng.random(infosets.size) < self.eps, rand, greedy)
        if self.mistakes is not None:
            err = (rng.random(infosets.size) < self.mistakes.rate) & (self.owner[infosets] == self.who[episodes])
            if self.mistakes.kind == "worst":
                worst = np.argmin(np.where(np.isfinite(self.Q[infosets, levels]), self.Q[infosets, levels],
                                           np.inf), axis=1)
                out = np.where(err, worst, out)
            else:
                out = np.where(err, rand, out)
        return out

    def observe(self, ep: Episodes) -> None:
        rows = ep.team
        if not rows.size:
            return
        batch_mean_step(self.Q, (rows[:, 1], rows[:, 2], rows[:, 3]), ep.payoff[rows[:, 0]], self.cfg.alpha)
        if self.cfg.mi > 0:
            onehot = np.zeros((rows.shape[0], self.cfg.levels))
            onehot[np.arange(rows.shape[0]), rows[:, 2]] = 1.0
            for k in range(self.cfg.levels):
                batch_mean_step(self.post, (rows[:, 1], rows[:, 3], np.full(rows.shape[0], k)),
                                onehot[:, k], self.cfg.mi_rate)

    def play(self) -> NDArray[np.float64]:
        """``(I, K, A)``: the current epsilon-greedy play per level, without mistakes."""
        t = self.tables
        greedy = np.argmax(self.decision_values(), axis=2)
        onehot = (np.arange(t.A)[None, None, :] == greedy[:, :, None]).astype(np.float64)
        unif = t.valid[:, None, :] / t.n_actions[:, None, None]
        return (1.0 - self.eps) * onehot + self.eps * unif


def _with_mistakes(team: _Team, probs: NDArray[np.float64], member: int) -> NDArray[np.float64]:
    """The play ``(I, K, A)`` when ``member`` errs at each of its decisions with the model's rate."""
    mk = team.mistakes
    if mk is None:
        return probs
    t = team.tables
    if mk.kind == "worst":
        worst = np.argmin(np.where(np.isfinite(team.Q), team.Q, np.inf), axis=2)
        alt = (np.arange(t.A)[None, None, :] == worst[:, :, None]).astype(np.float64)
    else:
        alt = np.broadcast_to(t.valid[:, None, :] / t.n_actions[:, None, None], probs.shape)
    rows = team.owner == member
    out = probs.copy()
    out[rows] = (1.0 - mk.rate) * probs[rows] + mk.rate * alt[rows]
    return out


def _team_reach(team: _Team) -> NDArray[np.float64]:
    """``rho(z)`` at every leaf of the team's current training play (signal and mistakes included)."""
    t, cfg = team.tables, team.cfg
    sf, g = t.sf, t.game
    base = team.play()
    if team.mistakes is None:
        cases = [(1.0, base)]
    elif team.mistakes.member is not None:
        cases = [(1.0, _with_mistakes(team, base, int(team.mistakes.member)))]
    else:
        cases = [(1.0 / g.n_team, _with_mistakes(team, base, j)) for j in g.team]
    rho = np.zeros(sf.leaves.size)
    for weight, probs in cases:
        if cfg.signal == "shared":
            for z in range(cfg.levels):
                rho += weight / cfg.levels * _product_reach(t, probs[:, z, :])
        else:
            rho += weight * _product_reach(t, probs.mean(axis=1))
    return rho


def _product_reach(t: TreeTables, probs: NDArray[np.float64]) -> NDArray[np.float64]:
    """``prod_i r_i(sigma_i(z))`` of the members' behavioral strategies ``probs[I, a]``."""
    sf = t.sf
    out = np.ones(sf.leaves.size)
    for i in t.game.team:
        plan = realization_plan(sf, i, {int(s): probs[int(s), :int(t.n_actions[s])] for s in sf.infosets_of(i)})
        out *= plan[sf.leaf_seq[i]]
    return out


def greedy_tree_strategy(tables: TreeTables, decision: NDArray[np.float64], signal: str
                         ) -> ProfileDistribution | tuple[Behavioral, ...]:
    """The greedy team strategy of decision values ``(I, K, A)`` in signal mode ``signal``."""
    g, sf = tables.game, tables.sf
    K = decision.shape[1]
    greedy = np.argmax(decision, axis=2)  # (I, K)
    if signal == "shared":
        plans = np.where((np.asarray(g.infoset_player) < g.n_team)[None, :], greedy.T, -1)
        return ProfileDistribution(weights=np.full(K, 1.0 / K), plans=plans.astype(np.int64),
                                   exact_weights=(Fraction(1, K),) * K)
    out = []
    for i in g.team:
        isets = sf.infosets_of(i)
        probs, exact = [], []
        for s in isets.tolist():
            counts = np.bincount(greedy[s], minlength=int(tables.n_actions[s]))
            probs.append(counts / K)
            exact.append(tuple(Fraction(int(c), K) for c in counts))
        out.append(Behavioral(owner=i, infosets=isets, probs=tuple(probs), exact=tuple(exact)))
    return tuple(out)


def train_tree(game: TreeGame, config: TreeQConfig | None = None, *, adversary: str = "best-response",
               mistakes: MistakeModel | None = None, rng: RngLike = None) -> TreeLearningResult:
    """Train the team's tables on ``game``'s information sets (see the module docstring).

    Parameters
    ----------
    game
        A tree (any team size).
    config
        The hyperparameters (default :class:`TreeQConfig`).
    adversary
        The training adversary (:data:`~teamgames.learning.tree_play.TREE_ADVERSARIES`).
    mistakes
        A member's mistakes during training (the paper's VA / GV / GM), or None.
    rng
        The run's randomness (same seed, same result).

    Returns
    -------
    TreeLearningResult
        The greedy strategy at the end, its exact worst case and the learning curve.

    Raises
    ------
    ParameterError
        A bad adversary name, mistake member or configuration.
    """
    cfg = config if config is not None else TreeQConfig()
    if not isinstance(cfg, TreeQConfig):
        raise ParameterError(f"config: expected a TreeQConfig, got {type(cfg).__name__}")
    if mistakes is not None:
        if not isinstance(mistakes, MistakeModel):
            raise ParameterError(f"mistakes: expected a MistakeModel, got {type(mistakes).__name__}")
        mistakes.check_fits(game.n_team)
    gen = as_generator(rng)
    tables = TreeTables(game)
    adv = make_tree_adversary(adversary, tables, alpha=cfg.adversary_alpha, epsilon=cfg.adversary_epsilon)
    team = _Team(tables, cfg, mistakes)
    n_batches = max(1, -(-cfg.episodes // cfg.batch))
    marks = set(np.unique(np.linspace(0, n_batches, cfg.eval_points + 1).round().astype(int)[1:]).tolist())
    curve_e: list[int] = []
    curve_v: list[float] = []
    scale = game.payoff_range / math.log(cfg.levels) if cfg.levels > 1 else 0.0
    done = 0
    for b in range(n_batches):
        frac = b / n_batches
        team.eps = _schedule(cfg.epsilon[0], cfg.epsilon[1], frac, cfg.decay)
        team.lam = cfg.mi * scale * team.eps / max(cfg.epsilon[0], 1e-12)
        if b % cfg.refresh == 0:
            adv.refresh(_team_reach(team))
        n = min(cfg.batch, cfg.episodes - done)
        shared = gen.integers(0, cfg.levels, size=n) if cfg.signal == "shared" else None
        team.who = (np.full(n, -1) if mistakes is None
                    else np.full(n, mistakes.member) if mistakes.member is not None
                    else gen.integers(0, game.n_team, size=n))
        ep = sample_episodes(tables, team, adv, n=n, shared=shared, levels=cfg.levels, rng=gen)
        team.observe(ep)
        adv.observe(ep)
        done += n
        if b + 1 in marks:
            curve_e.append(done)
            curve_v.append(worst_case(game, greedy_tree_strategy(tables, team.decision_values(), cfg.signal)).value)
    strategy = greedy_tree_strategy(tables, team.decision_values(), cfg.signal)
    ev = worst_case(game, strategy)
    return TreeLearningResult(strategy=strategy, value=ev.value, exact=ev.exact,
                              curve_episodes=np.asarray(curve_e, dtype=np.int64),
                              curve_values=np.asarray(curve_v), adversary=adv.name, config=cfg,
                              mistakes=mistakes)


def train_tree_setting(game: TreeGame, setting: str, *, levels: int, member: int | None = 0,
                       train_rate: float = 0.3, mi: float = 0.1, episodes: int = 20_000,
                       adversary: str = "best-response", rng: RngLike = None,
                       **options: Any) -> TreeLearningResult:
    """Train one of the paper's settings ``NP``, ``VA``, ``GV``, ``GM`` on a tree.

    ``levels`` is ``K`` of the shared signal of ``GV`` and ``GM``; ``member`` the mistaken member
    (None: a uniformly random member each episode) and ``train_rate`` its Eq. 2 mistake rate in
    ``VA``, ``GV``, ``GM``; ``options`` go to :class:`TreeQConfig`.
    """
    check_choice(setting, TREE_SETTINGS, "setting")
    mistakes = None if setting == "NP" else MistakeModel("worst", train_rate, member)
    shared = setting in ("GV", "GM")
    cfg = TreeQConfig(signal="shared" if shared else "none", levels=levels if shared else 1,
                      mi=mi if setting == "GM" else 0.0, episodes=episodes, **options)
    return train_tree(game, cfg, adversary=adversary, mistakes=mistakes, rng=rng)

