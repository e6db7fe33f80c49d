"""Built-in games: the paper's Proposition 1 and 2 games, normal-form games and seeded random games.

The paper's games (Section 4.1 and Appendix A.2) have ``n`` agents: a team of ``n - 1`` members and
one adversary, all with ``m`` actions.  "Agreement" means every agent, the adversary included, plays
the same action.  In the ``k``-state chain ``S_1 .. S_k`` (start ``S_1``):

* ``S_i`` for ``i < k``: reward 0; on agreement move to ``S_{i+1}``, otherwise stay;
* ``S_k``: reward 1 on agreement and the game ends; otherwise reward 0 and stay.

``k = 2`` is the game of Proposition 1.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import scipy.sparse as sp

from ._rng import RngLike, as_generator
from .errors import GameValidationError, ResourceLimitError
from .game import MAX_DENSE_ENTRIES, MAX_JOINT_ROWS, TeamGame, to_fraction
from .memory import check_memory, game_bytes

if TYPE_CHECKING:
    from .policy import JointPolicy

__all__ = ["chain", "prop1", "normal_form", "random_game", "parse_discount", "agreement_game",
           "repeated_agreement_game", "uniform_agreement_policy", "check_chain_size",
           "check_random_game_size"]


#: Bytes per row of the index and value lists :func:`chain` builds before the game.
_CHAIN_LIST_BYTES = 120


def parse_discount(gamma: Any) -> Fraction | float:
    """Read a discount given as a float, int, Fraction or ``"p/q"`` string; keep it exact if it is."""
    if isinstance(gamma, str):
        return to_fraction(gamma, where="discount")
    if isinstance(gamma, (int, Fraction)) and not isinstance(gamma, bool):
        return Fraction(gamma)
    if isinstance(gamma, float):
        return gamma
    raise GameValidationError(f"discount: {gamma!r} is not a number")


def _check_int(name: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < low:
        raise GameValidationError(f"{name}: expected an integer >= {low}, got {value!r}")
    return int(value)


def check_chain_size(m: int, n: int, k: int, *, memory_limit: int | None = None) -> None:
    """Refuse, before anything is allocated, a :func:`chain` game too large to build.

    The game has ``R = k m^(n-1) m`` rows and one transition entry per row, exact; its memory is
    estimated by :func:`teamgames.memory.game_bytes` plus the lists built on the way.

    Raises
    ------
    ResourceLimitError
        If ``R`` exceeds the row limits, or the estimate exceeds ``memory_limit`` (None: the
        default 4 GiB), naming the estimate and the limit.
    """
    if (n - 1) * math.log2(m) > 64:  # m^(n-1) itself would be a huge integer: refuse it unbuilt
        raise ResourceLimitError(f"chain: m={m}, n={n}, k={k} gives more than 2^64 rows, too large")
    n_joint = m ** (n - 1)
    rows = k * n_joint * m
    if rows > MAX_JOINT_ROWS or rows * k > MAX_DENSE_ENTRIES:
        raise ResourceLimitError(f"chain: m={m}, n={n}, k={k} gives {rows} rows, too large")
    check_memory(game_bytes(rows=rows, entries=rows, exact=True) + rows * _CHAIN_LIST_BYTES,
                 limit=memory_limit, what="chain",
                 detail=f"m={m}, n={n}, k={k}: {k} states x {n_joint} joint actions x {m} adversary "
                        f"actions, exact")


def chain(m: int, n: int, k: int, gamma: Any = Fraction(9, 10), *,
          memory_limit: int | None = None) -> TeamGame:
    """The ``k``-state chain game of the paper's Proposition 2 (``k = 2``: Proposition 1).

    Parameters
    ----------
    m
        Actions per agent, ``m >= 1``.
    n
        Agents counting the adversary, ``n >= 2`` (the team has ``n - 1`` members).
    k
        Number of states, ``k >= 1``.
    gamma
        Discount in ``[0, 1)``; a Fraction or ``"p/q"`` keeps the game exact.
    memory_limit
        Bytes building the game may use (None: the default 4 GiB); refused before allocating.

    Returns
    -------
    TeamGame
        With exact rational data when ``gamma`` is exact.

    Examples
    --------
    >>> g = chain(2, 3, 3, "1/2")
    >>> g.n_states, g.team_actions, g.adversary_actions, g.is_exact
    (3, (2, 2), 2, True)
    """
    m = _check_int("m", m, 1)
    n = _check_int("n", n, 2)
    k = _check_int("k", k, 1)
    g = parse_discount(gamma)
    check_chain_size(m, n, k, memory_limit=memory_limit)
    team = n - 1
    n_joint = m**team
    one, zero = Fraction(1), Fraction(0)
    shape = (k, *([m] * team), m)
    reward = np.full(shape, zero, dtype=object)
    # agreement rows: joint action (c, .., c) against adversary action c
    agree = [tuple([c] * team + [c]) for c in range(m)]
    for c in agree:
        reward[(k - 1, *c)] = one
    t_rows: list[int] = []
    t_cols: list[int] = []
    t_vals: list[Fraction] = []
    agree_flat = {(int(np.ravel_multi_index(c[:-1], [m] * team)) if team else 0, c[-1]) for c in agree}
    for s in range(k):
        for j in range(n_joint):
            for b in range(m):
                r = (s * n_joint + j) * m + b
                if (j, b) in agree_flat:
                    if s + 1 < k:
                        t_rows.append(r)
                        t_cols.append(s + 1)
                        t_vals.append(one)
                else:
                    t_rows.append(r)
                    t_cols.append(s)
                    t_vals.append(one)
    return TeamGame.from_arrays(
        reward=reward,
        transition=(np.array(t_rows, dtype=np.int64), np.array(t_cols, dtype=np.int64), t_vals),
        discount=g,
        initial=0,
        states=[f"S{i + 1}" for i in range(k)],
        name=f"chain-m{m}-n{n}-k{k}",
        memory_limit=memory_limit,
    )


def prop1(m: int, n: int, gamma: Any = Fraction(9, 10), *,
          memory_limit: int | None = None) -> TeamGame:
    """The two-state game of the paper's Proposition 1 (the chain with ``k = 2``)."""
    g = chain(m, n, 2, gamma, memory_limit=memory_limit)
    return g.replace(name=f"prop1-m{m}-n{n}")


def normal_form(payoff: Any, *, name: str = "normal-form") -> TeamGame:
    """A one-shot team game: one state, no continuation (``gamma = 0``).

    Parameters
    ----------
    payoff
        Array-like of shape ``(m_1, .., m_T, m_adv)``: the team's payoff.

    Examples
    --------
    >>> g = normal_form([[1, 0], [0, 1]])
    >>> g.team_actions, g.adversary_actions
    ((2,), 2)
    """
    try:
        arr = np.array(payoff, dtype=object)
    except ValueError:
        raise GameValidationError("payoff: nested lists are ragged") from None
    if any(isinstance(x, (list, tuple, np.ndarray)) for x in arr.reshape(-1)):
        raise GameValidationError("payoff: nested lists are ragged")
    if arr.ndim < 2:
        raise GameValidationError(
            f"payoff: expected shape [m_1, ..., m_T, m_adv] with at least one team member, "
            f"got {list(arr.shape)}")
    reward = arr[None, ...]
    if isinstance(payoff, np.ndarray) and payoff.dtype != object:
        reward = np.asarray(payoff)[None, ...]
    return TeamGame.from_arrays(
        reward=reward,
        transition=(np.zeros(0, np.int64), np.zeros(0, np.int64), []),
        discount=Fraction(0),
        initial=0,
        states=["S1"],
        name=name,
    )


def check_random_game_size(n_states: int, team_actions: Sequence[int], adversary_actions: int, *,
                           successors: int | None = None, memory_limit: int | None = None) -> None:
    """Refuse, before anything is drawn, a :func:`random_game` too large to build.

    The game has ``R = S J B`` rows (``J`` the product of ``team_actions``) and ``R`` times the row
    length transition entries (``S`` for dense rows; ``successors`` for sparse ones, drawn from a
    dense permutation when they are more than a quarter of ``S``), estimated by
    :func:`teamgames.memory.game_bytes`.

    Raises
    ------
    ResourceLimitError
        If ``R`` or a dense transition exceeds the limits of :mod:`teamgames.game`, or the estimate
        exceeds ``memory_limit`` (None: the default 4 GiB), naming the estimate and the limit.
    """
    n_joint = math.prod(team_actions)
    b = adversary_actions
    n_rows = n_states * n_joint * b
    if n_rows > MAX_JOINT_ROWS:
        raise ResourceLimitError(f"random_game: {n_rows} rows exceed the limit {MAX_JOINT_ROWS}")
    if successors is None and n_rows * n_states > MAX_DENSE_ENTRIES:
        raise ResourceLimitError(
            f"random_game: a dense transition with {n_rows * n_states} entries is too large; "
            f"pass successors=")
    per_row = n_states if successors is None else min(int(successors), n_states)
    if successors is not None and per_row * 4 > n_states:
        per_row = n_states  # the successors are drawn from a dense random permutation per row
    check_memory(game_bytes(rows=n_rows, entries=n_rows * per_row, exact=False), limit=memory_limit,
                 what="random_game",
                 detail=f"{n_states} states x {n_joint} joint actions x {b} adversary actions x "
                        f"{per_row} {'successors' if successors is not None else 'states per dense row'}")


def random_game(
    n_states: int,
    team_actions: Sequence[int],
    adversary_actions: int,
    *,
    gamma: Any = 0.9,
    successors: int | None = None,
    end_probability: float = 0.0,
    reward_low: float = 0.0,
    reward_high: float = 1.0,
    rng: RngLike = None,
    name: str | None = None,
    memory_limit: int | None = None,
) -> TeamGame:
    """A seeded random game with uniform rewards and Dirichlet(1) transition rows.

    Parameters
    ----------
    n_states
        Number of states.
    team_actions
        Action count of each member.
    adversary_actions
        Action count of the adversary.
    gamma
        Discount.
    successors
        If given, every (state, joint action, adversary action) row has exactly this many distinct
        random successor states (the game is stored sparse); else rows are dense over all states.
    end_probability
        Each row's mass is ``1 - end_probability`` (the rest ends the game).
    reward_low, reward_high
        Rewards are uniform on this interval.
    rng
        A :class:`numpy.random.Generator`, an int seed or None.
    memory_limit
        Bytes building the game may use (None: the default 4 GiB), checked from ``n_rows`` times
        the row length before anything is drawn.

    Examples
    --------
    >>> g1 = random_game(4, [2, 2], 2, rng=0); g2 = random_game(4, [2, 2], 2, rng=0)
    >>> bool((g1.reward_matrix == g2.reward_matrix).all())
    True
    """
    n_states = _check_int("n_states", n_states, 1)
    t = tuple(_check_int(f"team_actions[{i}]", a, 1) for i, a in enumerate(team_actions))
    if not t:
        raise GameValidationError("team_actions: the team needs at least one member")
    b = _check_int("adversary_actions", adversary_actions, 1)
    if not (0.0 <= float(end_probability) <= 1.0):
        raise GameValidationError(f"end_probability: {end_probability!r} is outside [0, 1]")
    if not (math.isfinite(reward_low) and math.isfinite(reward_high) and reward_low <= reward_high):
        raise GameValidationError("reward_low, reward_high: need finite reward_low <= reward_high")
    gen = as_generator(rng)
    check_random_game_size(n_states, t, b, successors=successors, memory_limit=memory_limit)
    n_rows = n_states * math.prod(t) * b
    reward = gen.uniform(reward_low, reward_high, size=(n_states, *t, b))
    mass = 1.0 - float(end_probability)
    if successors is None:
        w = gen.exponential(size=(n_rows, n_states))
        w *= mass / w.sum(axis=1, keepdims=True)
        P = sp.csr_array(w)
    else:
        succ = _check_int("successors", successors, 1)
        if succ > n_states:
            raise GameValidationError(f"successors: {succ} is more than n_states={n_states}")
        if succ * 4 <= n_states:
            cols = gen.integers(0, n_states, size=(n_rows, succ))
            # resample rows with repeated successors (rare when succ << n_states)
            while True:
                srt = np.sort(cols, axis=1)
                dup = (np.diff(srt, axis=1) == 0).any(axis=1) if succ > 1 else np.zeros(n_rows, bool)
                if not dup.any():
                    break
                cols[dup] = gen.integers(0, n_states, size=(int(dup.sum()), succ))
        else:
            cols = np.argsort(gen.random((n_rows, n_states)), axis=1)[:, :succ]
        w = gen.exponential(size=(n_rows, succ))
        w *= mass / w.sum(axis=1, keepdims=True)
        rows = np.repeat(np.arange(n_rows), succ)
        P = sp.csr_array((w.reshape(-1), (rows, cols.reshape(-1))), shape=(n_rows, n_states))
    label = name or (f"random-s{n_states}-t{'x'.join(map(str, t))}-b{b}"
                     + (f"-succ{successors}" if successors else ""))
    return TeamGame.from_arrays(reward=reward, transition=P, discount=gamma, initial=0, name=label,
                                memory_limit=memory_limit)


def agreement_game(m: int, n: int, *, shift: Fraction = Fraction(0)) -> TeamGame:
    """The normal-form agreement game of ``n`` agents with ``m`` actions each (Section 4.1).

    The team's payoff is ``1 - shift`` when all ``n`` agents, the adversary included, play the same
    action and ``-shift`` otherwise.  Unshifted, ``v_cor = 1/m`` and ``v_dec = m^-(n-1)``: the
    normal-form bound ``m^(n-2)`` of Basilico et al. (2016) is tight.

    >>> agreement_game(2, 3).reward_matrix[0, :, 0].tolist()
    [1.0, 0.0, 0.0, 0.0]
    """
    m = _check_int("m", m, 1)
    n = _check_int("n", n, 2)
    pay = np.full((m,) * n, Fraction(0) - Fraction(shift), dtype=object)
    for c in range(m):
        pay[(c,) * n] = Fraction(1) - Fraction(shift)
    return normal_form(pay, name=f"agreement-m{m}-n{n}")


def repeated_agreement_game(m: int, n: int, gamma: Any) -> TeamGame:
    """The agreement game repeated forever: one state, reward 1 on agreement, never ending.

    A repeated normal-form game, hence a stochastic game; its values are those of
    :func:`agreement_game` times ``1 / (1 - gamma)``.
    """
    m = _check_int("m", m, 1)
    n = _check_int("n", n, 2)
    rew = np.full((1,) + (m,) * n, Fraction(0), dtype=object)
    for c in range(m):
        rew[(0,) + (c,) * n] = Fraction(1)
    trans = np.full((1,) + (m,) * n + (1,), Fraction(1), dtype=object)
    return TeamGame.from_arrays(reward=rew, transition=trans, discount=parse_discount(gamma), initial=0,
                                name=f"repeated-agreement-m{m}-n{n}")


def uniform_agreement_policy(game: TeamGame) -> "JointPolicy":
    """The correlated policy of the paper's games: ``(c, .., c)`` with probability ``1/m`` in every state.

    The team's optimal correlated policy of :func:`chain`, :func:`agreement_game` and
    :func:`repeated_agreement_game` (proof of Proposition 1), exact.  Every member must have the same
    number ``m`` of actions.
    """
    from .policy import JointPolicy

    t = game.team_actions
    if len(set(t)) != 1:
        raise GameValidationError(f"team_actions: the members need equal action counts, got {list(t)}")
    m = t[0]
    x = np.full((game.n_states, game.n_joint), Fraction(0), dtype=object)
    for c in range(m):
        x[:, int(np.ravel_multi_index([c] * len(t), t))] = Fraction(1, m)
    return JointPolicy.from_array(x, t)
