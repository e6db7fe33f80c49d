r"""Sampled play on a game tree, and the adversary models that train a team on its information sets.

Episodes are sampled by *outcome sampling* (Lanctot, Waugh, Zinkevich and Bowling 2009): a batch of
``E`` episodes walks down the tree together, each chance node drawing one outcome with its
probability ``sigma_c(h, o)`` and each decision node one action from its player's current
behavioral strategy at the node's information set, until every episode has reached a leaf.  A
player's strategy is read at its *own information set only* (its table row), so what a member
learns depends on nothing it could not observe.  The path's records (episode, information set,
signal level, action) are what the learners of :mod:`teamgames.learning.tree_learners` update.

The adversary models mirror :mod:`teamgames.learning.adversaries` on trees; none is given the team's
signal ``z``:

* :class:`TreeBestResponseAdversary` -- the exact best response to the team's current play: one
  bottom-up pass over the adversary's sequences (:mod:`teamgames.tree.best_response`) against the
  team reach ``rho(z)`` of that play, mixing uniformly the actions within a tie threshold of the
  optimum at each of its information sets (every such mixture is again a best response; the
  deterministic ``best-response-pure`` plays the first optimal action); ``fictitious-play`` plays
  instead the average of all its past best responses (the average of their realization plans, read
  back as a behavioral strategy), as in fictitious play (Brown 1951; on sequence forms, Heinrich,
  Lanctot and Silver 2015), which damps the cycling of best-response dynamics;
* :class:`TreeLearningAdversary` -- epsilon-greedy Monte-Carlo control on its own information sets,
  ``Q(I, b) <- Q(I, b) + alpha [G - Q(I, b)]`` with ``G`` the episode's team payoff, minimized
  (Sutton and Barto 2018, section 5.4, every-visit constant-alpha);
* :class:`TreeUniformAdversary` -- uniform at every information set.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..options import check_fraction, check_nonnegative
from ..tree.best_response import leaf_weights
from ..tree.model import NodeKind, TreeGame
from ..tree.sequence_form import SequenceForm, sequence_form
from ..tree.strategy import behavioral_from_plan, realization_plan

__all__ = ["TreeTables", "Episodes", "sample_episodes", "TreeAdversary", "TreeBestResponseAdversary",
           "TreeLearningAdversary", "TreeUniformAdversary", "make_tree_adversary", "TREE_ADVERSARIES",
           "mixed_best_response", "batch_mean_step", "sample_behavior"]

#: Names accepted by :func:`make_tree_adversary`.
TREE_ADVERSARIES = ("best-response", "best-response-pure", "fictitious-play", "learning", "uniform")


class TreeTables:
    """The tree's arrays for sampling: padded children and chance CDFs, and the sequence form.

    Attributes
    ----------
    game, sf
        The tree and its sequence form (:func:`teamgames.tree.sequence_form.sequence_form`).
    kids
        ``(N, A)``: the children of every node, padded with ``-1``.
    cdf
        ``(N, A)``: at chance nodes the cumulative outcome probabilities (padded with 2).
    n_actions
        ``(I,)``: the action count of every information set; ``A = max`` of them and the outcomes.
    valid
        ``(I, A)``: which action indices exist at each information set.
    """

    def __init__(self, game: TreeGame) -> None:
        self.game = game
        self.sf: SequenceForm = sequence_form(game)
        counts = np.diff(game.child_start)
        A = int(max(1, counts.max(initial=1)))
        N = game.n_nodes
        self.kids = np.full((N, A), -1, dtype=np.int64)
        self.cdf = np.full((N, A), 2.0)
        pos = np.arange(game.child.size) - np.repeat(game.child_start[:-1], counts)
        par = np.repeat(np.arange(N), counts)
        self.kids[par, pos] = game.child
        prob = np.zeros((N, A))
        prob[par, pos] = game.edge_prob[game.child]
        chance = game.kind == NodeKind.CHANCE
        cum = np.cumsum(prob, axis=1)
        cum[np.arange(A)[None, :] >= counts[:, None]] = 2.0
        self.cdf[chance] = cum[chance]
        self.n_actions = np.asarray(game.infoset_actions, dtype=np.int64)
        self.A = A
        self.valid = np.arange(A)[None, :] < self.n_actions[:, None]


@dataclass(frozen=True)
class Episodes:
    """A batch of sampled episodes: the team's and the adversary's decisions and the payoffs.

    Attributes
    ----------
    payoff
        ``(E,)``: the team's payoff at each episode's leaf.
    team
        ``(D, 4)`` rows ``(episode, information set, signal level, action)``, one per team decision.
    adversary
        ``(D', 3)`` rows ``(episode, information set, action)``, one per adversary decision.
    """

    payoff: NDArray[np.float64]
    team: NDArray[np.int64]
    adversary: NDArray[np.int64]


class TeamActor(Protocol):
    """The team's side of sampling: an action per decision (own information set and level only)."""

    def act(self, infosets: NDArray[np.int64], levels: NDArray[np.int64], episodes: NDArray[np.int64],
            rng: np.random.Generator) -> NDArray[np.int64]: ...


class TreeAdversary(Protocol):
    """What a training loop needs from an adversary on a tree (its information sets; no signal)."""

    name: str

    def act(self, infosets: NDArray[np.int64], rng: np.random.Generator) -> NDArray[np.int64]: ...

    def observe(self, episodes: Episodes) -> None: ...

    def refresh(self, team_reach: NDArray[np.float64]) -> None: ...


def sample_behavior(probs: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.int64]:
    """One action per row of ``probs`` ``(D, A)`` (inverse CDF; rows sum to 1)."""
    cdf = np.cumsum(probs, axis=1)
    u = np.asarray(rng.random(probs.shape[0]))[:, None] * cdf[:, -1:]
    return np.minimum((u >= cdf).sum(axis=1), probs.shape[1] - 1).astype(np.int64)


def sample_episodes(tables: TreeTables, team: TeamActor, adversary: TreeAdversary, *, n: int,
                    shared: NDArray[np.int64] | None, levels: int, rng: np.random.Generator) -> Episodes:
    """Sample ``n`` episodes from the root by outcome sampling (see the module docstring).

    ``shared`` holds each episode's shared signal level (drawn once per episode), or None for a fresh
    level at every team decision (``levels`` values, uniform; ``levels = 1``: no signal).
    """
    g = tables.game
    node = np.zeros(n, dtype=np.int64)
    ep = np.arange(n)
    team_rows: list[NDArray[np.int64]] = []
    adv_rows: list[NDArray[np.int64]] = []
    while True:
        kind = g.kind[node]
        live = kind != NodeKind.LEAF
        if not live.any():
            break
        act = np.zeros(n, dtype=np.int64)
        ch = np.flatnonzero(kind == NodeKind.CHANCE)
        if ch.size:
            u = rng.random(ch.size)
            act[ch] = (u[:, None] >= tables.cdf[node[ch]]).sum(axis=1)
            act[ch] = np.minimum(act[ch], np.diff(g.child_start)[node[ch]] - 1)
        dec = np.flatnonzero(kind == NodeKind.DECISION)
        if dec.size:
            pl = g.player[node[dec]]
            iset = g.infoset[node[dec]].astype(np.int64)
            mem = dec[pl < g.n_team]
            if mem.size:
                im = iset[pl < g.n_team]
                z = shared[mem] if shared is not None else rng.integers(0, levels, size=mem.size)
                a = team.act(im, np.asarray(z, dtype=np.int64), mem, rng)
                act[mem] = a
                team_rows.append(np.stack([ep[mem], im, z, a], axis=1))
            adv = dec[pl == g.n_team]
            if adv.size:
                ia = iset[pl == g.n_team]
                a = adversary.act(ia, rng)
                act[adv] = a
                adv_rows.append(np.stack([ep[adv], ia, a], axis=1))
        moving = np.flatnonzero(live)
        node[moving] = tables.kids[node[moving], act[moving]]
    return Episodes(payoff=g.payoff[node].astype(np.float64),
                    team=np.concatenate(team_rows) if team_rows else np.zeros((0, 4), dtype=np.int64),
                    adversary=np.concatenate(adv_rows) if adv_rows else np.zeros((0, 3), dtype=np.int64))


def mixed_best_response(sf: SequenceForm, owner: int, w: NDArray[np.float64], *, tie_rtol: float,
                        width: int) -> tuple[float, NDArray[np.float64]]:
    """The minimizing owner's best-response value against leaf weights ``w``, mixing tied actions.

    The bottom-up pass of :func:`teamgames.tree.best_response.best_response` (``maximize=False``);
    at every information set the actions within ``tie_rtol * max(1, |v|)`` of the minimum ``v``
    are mixed uniformly (``tie_rtol = 0``: the first minimum only).  Returns the value and the
    behavioral strategy ``(I, width)`` (rows of the owner's information sets filled).
    """
    V = np.bincount(sf.leaf_seq[owner], weights=w, minlength=sf.n_sequences[owner]).astype(np.float64)
    out = np.zeros((sf.n_infosets, width))
    for i in sf.bottom_up(owner):
        s0, m = int(sf.infoset_seq_start[i]), int(sf.infoset_actions[i])
        vals = V[s0:s0 + m]
        best = float(vals.min())
        if tie_rtol > 0:
            opt = vals <= best + tie_rtol * max(1.0, abs(best))
        else:
            opt = np.arange(m) == int(np.argmin(vals))
        out[int(i), :m] = opt / opt.sum()
        V[sf.infoset_parent_seq[i]] += best
    return float(V[0]), out


class TreeBestResponseAdversary:
    """An exact best response to the team's current play (see the module docstring)."""

    def __init__(self, tables: TreeTables, *, ties: str = "uniform", tie_rtol: float = 1e-9,
                 average: bool = False) -> None:
        if ties not in ("uniform", "pure"):
            raise ParameterError(f"ties: {ties!r} is not 'uniform' or 'pure'")
        self.tables = tables
        self.name = ("fictitious-play" if average else "best-response" if ties == "uniform"
                     else "best-response-pure")
        self.tie_rtol = check_nonnegative(tie_rtol, "tie_rtol") if ties == "uniform" else 0.0
        self.average = bool(average)
        self.plan_sum = np.zeros(tables.sf.n_sequences[tables.game.adversary])
        self.probs = np.where(tables.valid, 1.0, 0.0) / tables.n_actions[:, None]

    def act(self, infosets: NDArray[np.int64], rng: np.random.Generator) -> NDArray[np.int64]:
        return sample_behavior(self.probs[infosets], rng)

    def observe(self, episodes: Episodes) -> None:
        return None

    def refresh(self, team_reach: NDArray[np.float64]) -> None:
        """Best-respond to the team reach ``rho(z)`` of the team's current play."""
        sf = self.tables.sf
        adv = sf.game.adversary
        w = leaf_weights(sf, {}, team_reach=team_reach)
        _, probs = mixed_best_response(sf, adv, w, tie_rtol=self.tie_rtol, width=self.tables.A)
        if not self.average:
            self.probs = probs
            return
        n = self.tables.n_actions
        self.plan_sum += realization_plan(sf, adv, {int(i): probs[int(i), :n[i]] for i in sf.infosets_of(adv)})
        for i, b in behavioral_from_plan(sf, adv, self.plan_sum).items():
            self.probs[i, :b.size] = b


class TreeLearningAdversary:
    """Epsilon-greedy Monte-Carlo control minimizing the team's payoff on its information sets."""

    name = "learning"

    def __init__(self, tables: TreeTables, *, alpha: float = 0.1, epsilon: float = 0.1) -> None:
        self.tables = tables
        self.alpha = check_fraction(alpha, "adversary_alpha", open_low=True)
        self.epsilon = check_fraction(epsilon, "adversary_epsilon")
        self.Q = np.where(tables.valid, 0.0, np.inf)

    def act(self, infosets: NDArray[np.int64], rng: np.random.Generator) -> NDArray[np.int64]:
        greedy = np.argmin(self.Q[infosets], axis=1)
        m = self.tables.n_actions[infosets]
        rand = np.floor(rng.random(infosets.size) * m).astype(np.int64)
        return np.where(rng.random(infosets.size) < self.epsilon, rand, greedy)

    def observe(self, episodes: Episodes) -> None:
        rows = episodes.adversary
        if rows.size:
            batch_mean_step(self.Q, (rows[:, 1], rows[:, 2]), episodes.payoff[rows[:, 0]], self.alpha)

    def refresh(self, team_reach: NDArray[np.float64]) -> None:
        return None


class TreeUniformAdversary:
    """Uniform at every information set (a non-strategic opponent)."""

    name = "uniform"

    def __init__(self, tables: TreeTables) -> None:
        self.tables = tables

    def act(self, infosets: NDArray[np.int64], rng: np.random.Generator) -> NDArray[np.int64]:
        return np.floor(rng.random(infosets.size) * self.tables.n_actions[infosets]).astype(np.int64)

    def observe(self, episodes: Episodes) -> None:
        return None

    def refresh(self, team_reach: NDArray[np.float64]) -> None:
        return None


def batch_mean_step(table: NDArray[np.float64], index: tuple[NDArray[np.int64], ...],
                    target: NDArray[np.float64], alpha: float) -> None:
    """Move every visited entry of ``table`` by ``alpha`` toward the mean target of its visits."""
    flat = np.ravel_multi_index(index, table.shape)
    s = np.bincount(flat, weights=target, minlength=table.size)
    c = np.bincount(flat, minlength=table.size)
    hit = np.flatnonzero(c)
    view = table.reshape(-1)
    view[hit] += alpha * (s[hit] / c[hit] - view[hit])


def make_tree_adversary(name: str, tables: TreeTables, *, alpha: float = 0.1, epsilon: float = 0.1
                        ) -> TreeAdversary:
    """The adversary model ``name`` (one of :data:`TREE_ADVERSARIES`) on ``tables``' tree."""
    if name in ("best-response", "best-response-pure", "fictitious-play"):
        return TreeBestResponseAdversary(tables, ties="pure" if name == "best-response-pure" else "uniform",
                                         average=name == "fictitious-play")
    if name == "learning":
        return TreeLearningAdversary(tables, alpha=alpha, epsilon=epsilon)
    if name == "uniform":
        return TreeUniformAdversary(tables)
    raise ParameterError(f"adversary: {name!r} is not one of {', '.join(TREE_ADVERSARIES)}")
