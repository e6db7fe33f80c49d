"""The team-minimax stochastic game: an immutable, validated model.

A game has states ``S``, a team of ``T = n - 1`` members with action counts ``m_1 .. m_T`` and one
adversary with ``m_adv`` actions.  The team's reward is ``r(s, a_1, .., a_T, b)`` (the adversary gets
``-r``), transitions ``P(s' | s, a, b)`` may be sub-stochastic (the missing mass ends the game) and the
value is discounted by ``gamma`` in ``[0, 1)``.  See the project guide, section 1.

Internally every solver works on *flat* joint team actions: the joint action ``(a_1, .., a_T)`` is
the C-order index ``j = ravel_multi_index(a, team_actions)``, so

* :attr:`TeamGame.reward_matrix` has shape ``(S, J, B)`` with ``J = prod(team_actions)``,
  ``B = adversary_actions``;
* :attr:`TeamGame.transition_matrix` is a ``scipy.sparse.csr_array`` of shape ``(S * J * B, S)``
  whose row ``(s * J + j) * B + b`` is ``P(. | s, j, b)``.

``game.expected_next(V)`` returns ``sum_s' P(s' | s, j, b) V(s')`` with shape ``(S, J, B)``; a Bellman
backup is ``reward_matrix + discount * expected_next(V)``.

Games built from rationals (:class:`fractions.Fraction` or ``int`` entries, or ``"p/q"`` strings read
by :mod:`teamgames.io`) keep their exact data in :attr:`TeamGame.exact`, which the exact re-checks use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property
from numbers import Rational
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .errors import GameValidationError, ResourceLimitError, shorten_value
from .game_data import (
    FLOAT_SUM_TOL,
    check_prob_entries,
    entry_count,
    exact_array,
    first_exact_overflow,
    float_array,
    initial_distribution,
    is_exact_scalar,
    parse_transition,
    renormalize_rows,
    row_index,
    state_names,
    to_fraction,
)
from .game_graph import pattern_matrix, require_surely_ends
from .memory import check_memory, check_team_size, game_bytes
from .numerics import discount_problem

__all__ = [
    "TeamGame",
    "ExactData",
    "MAX_DENSE_ENTRIES",
    "MAX_JOINT_ROWS",
    "FLOAT_SUM_TOL",
    "MAX_VALUE_SCALE",
    "to_fraction",
]

#: Largest dense transition array (number of float entries) the library will build: 2**28 entries
#: (2 GiB of float64).  Larger games must use the sparse transition form.
MAX_DENSE_ENTRIES = 2**28
#: Largest number of (state, joint team action, adversary action) rows a game may have.
MAX_JOINT_ROWS = 2**27
@dataclass(frozen=True)
class ExactData:
    """Exact rational data of a game (kept when the game was built from rationals).

    Attributes
    ----------
    reward
        Object array of :class:`~fractions.Fraction`, shape ``(S, J, B)`` (flat joint team actions).
    transition_rows, transition_cols
        Integer arrays: the nonzero entries of the flat transition matrix ``(S*J*B, S)``.
    transition_values
        Tuple of Fractions, one per nonzero entry.
    discount
        The exact discount factor.
    initial
        Tuple of Fractions, the initial distribution.
    """

    reward: NDArray[np.object_]
    transition_rows: NDArray[np.int64]
    transition_cols: NDArray[np.int64]
    transition_values: tuple[Fraction, ...]
    discount: Fraction
    initial: tuple[Fraction, ...]

    def transition_pattern(self, n_rows: int, n_states: int) -> sp.csr_array:
        """The flat ``(S*J*B, S)`` matrix with a 1 at every positive exact entry.

        It is the exact data's state graph, for :mod:`teamgames.game_graph`: a probability too small
        for a float (below 5e-324) is an edge here although it is 0 in the float matrix.
        """
        return pattern_matrix(self.transition_rows, self.transition_cols, (n_rows, n_states))

    def transition_row_lists(self, n_rows: int) -> list[list[tuple[int, Fraction]]]:
        """Return, for every flat row ``(s, j, b)``, its list of ``(s', p)`` entries."""
        rows: list[list[tuple[int, Fraction]]] = [[] for _ in range(n_rows)]
        for r, c, v in zip(self.transition_rows.tolist(), self.transition_cols.tolist(),
                           self.transition_values, strict=False):
            rows[r].append((c, v))
        return rows


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    """``a``, made read-only."""
    a.flags.writeable = False
    return a


def _metadata(metadata: Mapping[str, str] | None) -> tuple[tuple[str, str], ...]:
    """The ``metadata`` argument as sorted ``(key, value)`` string pairs, or GameValidationError."""
    if metadata is None:
        return ()
    if not isinstance(metadata, Mapping):
        raise GameValidationError(f"metadata: expected a mapping of strings, got {type(metadata).__name__}")
    for key, value in metadata.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise GameValidationError(f"metadata[{key!r}]: keys and values must be strings")
    return tuple(sorted(metadata.items()))


def _discount(discount: Any) -> tuple[float, Fraction | None]:
    """``(gamma, exact gamma or None)`` of a discount given as a number or a number string.

    The range is checked on the exact value (:func:`~teamgames.numerics.discount_problem`) before any conversion to a
    float, so that no discount, however large, overflows.
    """
    if isinstance(discount, bool) or discount is None:
        raise GameValidationError("discount: expected a number in [0, 1)")
    if is_exact_scalar(discount) or isinstance(discount, Rational):
        value = to_fraction(discount, where="discount")
        exact: Fraction | None = value
    else:
        try:
            f = float(discount)
        except (TypeError, ValueError, OverflowError):
            raise GameValidationError(f"discount: {discount!r} is not a number") from None
        if not math.isfinite(f):
            raise GameValidationError(f"discount: {discount!r} is outside [0, 1)")
        value, exact = Fraction(f), None
    problem = discount_problem(value)
    if problem is not None:
        shown = discount if isinstance(discount, str) else (str(value) if exact is not None else repr(discount))
        raise GameValidationError(f"discount: {shorten_value(str(shown))} {problem}")
    return float(value), exact


def _reward_arrays(reward: Any, team_actions: Sequence[int] | None, adversary_actions: int | None
                   ) -> tuple[NDArray[np.float64], NDArray[np.object_] | None]:
    """``(float reward, exact reward or None)``, shape ``(S, m_1, .., m_T, B)`` checked."""
    if team_actions is not None:
        check_team_size(len(team_actions))
    r_exact = exact_array(reward)
    r = float_array(reward, field_name="reward")
    check_team_size(r.ndim - 2, where="reward")
    if r.ndim < 3:
        raise GameValidationError(
            f"reward: expected shape [S, m_1, ..., m_T, m_adv] with at least one team member, "
            f"got {list(r.shape)}")
    shape = r.shape
    if team_actions is not None and tuple(int(m) for m in team_actions) != tuple(shape[1:-1]):
        raise GameValidationError(
            f"reward: shape {list(shape)} does not match team_actions {list(team_actions)}")
    if adversary_actions is not None and int(adversary_actions) != shape[-1]:
        raise GameValidationError(
            f"reward: shape {list(shape)} does not match adversary_actions {adversary_actions}")
    if any(d < 1 for d in shape):
        raise GameValidationError(f"reward: every dimension must be at least 1, got {list(shape)}")
    return r, r_exact


#: Largest value scale ``max |r| * horizon`` a game may have (the horizon is ``1 / (1 - gamma)``, or
#: the number of states when ``gamma = 1`` and every play ends, visiting each state at most once).
#: The stage LPs hold values of that size, and LP solvers treat coefficients near ``1e20`` as
#: infinite (HiGHS fails with a model error on rewards of ``1e18``); the float certificates also
#: need room to bound their own rounding.
MAX_VALUE_SCALE = 1e15


def _check_value_scale(r: NDArray[np.float64], gamma: float) -> None:
    """Refuse rewards whose values ``max |r| * horizon`` exceed :data:`MAX_VALUE_SCALE`."""
    if r.size == 0:
        return
    big = float(np.max(np.abs(r)))
    horizon = float(r.shape[0]) if gamma >= 1 else 1.0 / (1.0 - gamma)
    scale = big * horizon
    if not scale <= MAX_VALUE_SCALE:
        where = tuple(int(i) for i in np.unravel_index(int(np.argmax(np.abs(r))), r.shape))
        raise GameValidationError(
            f"reward{list(where)}: {big:.6g} gives values up to {scale:.3g} (|r| times the horizon "
            f"{horizon:.3g}), more than the {MAX_VALUE_SCALE:.0e} the float solvers can certify; "
            f"rescale the rewards")


def _check_size(transition: Any, *, n_rows: int, shape: tuple[int, ...], exact: bool,
                memory_limit: int | None) -> None:
    """Refuse a game with too many rows, too large a dense transition, or beyond the memory limit."""
    n_states = shape[0]
    if n_rows > MAX_JOINT_ROWS:
        raise ResourceLimitError(
            f"reward: {n_rows} (state, joint action) rows exceed the limit of {MAX_JOINT_ROWS}")
    entries = entry_count(transition, n_rows=n_rows, n_states=n_states)
    if entries > MAX_DENSE_ENTRIES and entries == n_rows * n_states:
        raise ResourceLimitError(
            f"transition: a dense array of shape {[*shape, n_states]} has {entries} entries, more "
            f"than the limit {MAX_DENSE_ENTRIES}; use the sparse form")
    check_memory(game_bytes(rows=n_rows, entries=entries, exact=exact), limit=memory_limit,
                 what="transition",
                 detail=f"{n_states} states x {math.prod(shape[1:-1])} joint actions x {shape[-1]} "
                        f"adversary actions x {entries // max(n_rows, 1)} successors")


def _transition_matrix(transition: Any, *, n_states: int, t_actions: tuple[int, ...], b_actions: int,
                       check_exact: bool) -> tuple[sp.csr_array, NDArray[np.int64], NDArray[np.int64],
                                                   list[Fraction] | None]:
    """The CSR transition with its entries; refuses entries outside [0, 1] and rows above 1."""
    n_rows = n_states * math.prod(t_actions) * b_actions
    rows, cols, vals_f, vals_exact = parse_transition(
        transition, n_states=n_states, t_actions=t_actions, b_actions=b_actions)
    check_prob_entries(vals_f, field_name="transition",
                       index_of=lambda k: row_index(int(rows[k]), int(cols[k]), n_states, t_actions,
                                                    b_actions))
    P = sp.csr_array((vals_f, (rows, cols)), shape=(n_rows, n_states))
    P.sum_duplicates()
    P.eliminate_zeros()
    if check_exact and vals_exact is not None:
        over = first_exact_overflow(rows, vals_exact, n_rows)
        if over is not None:
            idx = row_index(over, None, n_states, t_actions, b_actions)
            raise GameValidationError(f"transition{idx}: probabilities sum to more than 1")
    sums = np.asarray(P.sum(axis=1)).reshape(-1)
    over_rows = np.flatnonzero(sums > 1 + FLOAT_SUM_TOL)
    if over_rows.size:
        k = int(over_rows[0])
        idx = row_index(k, None, n_states, t_actions, b_actions)
        raise GameValidationError(f"transition{idx}: probabilities sum to {float(sums[k])!r}, more than 1")
    return P, rows, cols, (vals_exact if check_exact else None)


def _forward_only(rows: NDArray[np.int64], cols: NDArray[np.int64], block: int) -> bool:
    """Whether every entry (flat row ``(s, j, b)`` of ``block`` rows per state, next state ``s'``)
    has ``s' > s``: then no cycle exists (states strictly increase along every play), a
    sufficient test for :func:`~teamgames.game_graph.require_surely_ends`.  ``rows``/``cols`` may
    hold entries of probability 0 (a superset of the edges): the test stays sufficient."""
    return bool(np.all(np.asarray(cols) > np.asarray(rows) // block))


@dataclass(frozen=True, eq=False)
class TeamGame:
    """An immutable team-minimax stochastic game.

    Build one with :meth:`TeamGame.from_arrays` (dense or sparse data) or from a family in
    :mod:`teamgames.families`; read one with :func:`teamgames.io.load_game`.

    Attributes
    ----------
    name
        A label.
    states
        State names, in order.
    team_actions
        Action count of each team member, ``(m_1, .., m_T)``.
    adversary_actions
        Action count of the adversary.
    reward_matrix
        Float array ``(S, J, B)``: the team's reward per state, flat joint team action and adversary
        action.
    transition_matrix
        ``scipy.sparse.csr_array`` of shape ``(S*J*B, S)``; rows may sum to less than one.
    discount
        ``gamma`` in ``[0, 1)``, or ``1`` for a game that surely ends.
    initial
        Initial distribution over states, shape ``(S,)``.
    exact
        Exact rational data, or None for a float game.
    renormalized_rows
        How many float transition rows summed to more than 1 (by at most :data:`FLOAT_SUM_TOL`,
        the float slack) and were rescaled to sum to at most 1 when the game was built.
    metadata
        Free-form ``(key, value)`` string pairs recorded with the game (e.g. the source of an imported
        game); they never change a value.
    """

    name: str
    states: tuple[str, ...]
    team_actions: tuple[int, ...]
    adversary_actions: int
    reward_matrix: NDArray[np.float64]
    transition_matrix: sp.csr_array
    discount: float
    initial: NDArray[np.float64]
    exact: ExactData | None = field(default=None, repr=False)
    renormalized_rows: int = 0
    metadata: tuple[tuple[str, str], ...] = ()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_arrays(
        cls,
        *,
        reward: Any,
        transition: Any,
        discount: Any,
        initial: Any = None,
        team_actions: Sequence[int] | None = None,
        adversary_actions: int | None = None,
        states: Sequence[str] | None = None,
        name: str = "game",
        memory_limit: int | None = None,
        metadata: Mapping[str, str] | None = None,
    ) -> "TeamGame":
        """Validate data and build a game.

        Parameters
        ----------
        reward
            Array-like of shape ``(S, m_1, .., m_T, m_adv)``.
        transition
            Either an array-like of shape ``(S, m_1, .., m_T, m_adv, S)`` (dense), or a sparse
            matrix / ``(rows, cols, values)`` triple for the flat ``(S*J*B, S)`` matrix, or a list of
            entries ``[s, a_1, .., a_T, b, s', p]`` (the file format's sparse form).
        discount
            ``gamma`` in ``[0, 1)``: a float, int, Fraction or ``"p/q"`` string; exactly ``1`` only
            for a game that surely ends (no cycle among its states, :mod:`teamgames.game_graph`).
        initial
            A state index, a state name, or a length-``S`` distribution.  Defaults to state 0.
            Any array of numbers here (``reward``, the values of a transition triple, ``initial``)
            may be a :class:`~teamgames.coded_values.CodedValues` (integer codes into a table of
            the distinct values): each used value is then converted and checked once, with the
            result and the errors of the array ``table[codes]``.
        team_actions, adversary_actions
            Action counts; inferred from ``reward``'s shape when omitted.
        states
            State names; default ``S1 .. S|S|``.
        name
            A label.
        memory_limit
            Bytes building the game may use (None: :data:`teamgames.memory.DEFAULT_MEMORY_LIMIT`),
            checked from the sizes before the transition is built.
        metadata
            Free-form string pairs kept with the game (:attr:`metadata`).

        Returns
        -------
        TeamGame
            Float rows whose probabilities sum to more than 1, but by at most
            :data:`FLOAT_SUM_TOL`, are rescaled to sum to at most 1 (their count is
            :attr:`renormalized_rows`); rows further above 1 are refused.

        Raises
        ------
        GameValidationError
            If any field violates the model; the message names the field and the index.
        ResourceLimitError
            If the game is too large to hold in memory, or exceeds ``memory_limit``.

        Examples
        --------
        >>> g = TeamGame.from_arrays(reward=[[[1, 0], [0, 1]]], transition=[[[[0], [0]], [[0], [0]]]],
        ...                          discount=0)
        >>> g.team_actions, g.adversary_actions, g.n_states
        ((2,), 2, 1)
        """
        gamma, gamma_exact = _discount(discount)
        r, r_exact = _reward_arrays(reward, team_actions, adversary_actions)
        _check_value_scale(r, gamma)
        n_states, *t_list, b_actions = (int(d) for d in r.shape)
        t_actions = tuple(t_list)
        n_joint = math.prod(t_actions)
        n_rows = n_states * n_joint * b_actions
        _check_size(transition, n_rows=n_rows, shape=(n_states, *t_actions, b_actions),
                    exact=r_exact is not None, memory_limit=memory_limit)
        names = state_names(states, n_states)
        P, rows, cols, vals_exact = _transition_matrix(
            transition, n_states=n_states, t_actions=t_actions, b_actions=b_actions,
            check_exact=r_exact is not None)
        # gamma = 1 is allowed exactly when the state graph is acyclic (every play ends); edges
        # that all go to later states (an OpenSpiel import's, in the order found) prove it at once
        if gamma == 1 and not _forward_only(rows, cols, n_joint * b_actions):
            require_surely_ends(P if vals_exact is None else pattern_matrix(rows, cols, P.shape), names)
        p0, init_exact = initial_distribution(initial, names)
        exact: ExactData | None = None
        if (r_exact is not None and vals_exact is not None and gamma_exact is not None
                and init_exact is not None):
            exact = ExactData(
                reward=_readonly(r_exact.reshape(n_states, n_joint, b_actions)),
                transition_rows=_readonly(np.asarray(rows, dtype=np.int64)),
                transition_cols=_readonly(np.asarray(cols, dtype=np.int64)),
                transition_values=tuple(vals_exact),
                discount=gamma_exact,
                initial=init_exact,
            )
        renormalized = renormalize_rows(P) if exact is None else 0
        P.data.flags.writeable = False
        return cls(
            name=str(name),
            states=names,
            team_actions=t_actions,
            adversary_actions=b_actions,
            # copies: the caller's arrays must not alias the immutable game's
            reward_matrix=_readonly(np.array(r.reshape(n_states, n_joint, b_actions), dtype=np.float64)),
            transition_matrix=P,
            discount=gamma,
            initial=_readonly(np.array(p0, dtype=np.float64)),
            exact=exact,
            renormalized_rows=renormalized,
            metadata=_metadata(metadata),
        )

    # ------------------------------------------------------------------ derived sizes
    @property
    def n_states(self) -> int:
        """Number of states ``S``."""
        return len(self.states)

    @property
    def n_members(self) -> int:
        """Number of team members ``T`` (the paper's ``n - 1``)."""
        return len(self.team_actions)

    @property
    def n_agents(self) -> int:
        """Number of agents counting the adversary (the paper's ``n``)."""
        return len(self.team_actions) + 1

    @property
    def n_joint(self) -> int:
        """Number of joint team actions ``J = prod(team_actions)``."""
        return math.prod(self.team_actions)

    @property
    def is_exact(self) -> bool:
        """Whether the game carries exact rational data."""
        return self.exact is not None

    @cached_property
    def continue_probability(self) -> NDArray[np.float64]:
        """``sum_s' P(s' | s, j, b)``, shape ``(S, J, B)``: one minus the probability of ending."""
        s = np.asarray(self.transition_matrix.sum(axis=1)).reshape(
            self.n_states, self.n_joint, self.adversary_actions)
        return _readonly(s)

    @cached_property
    def reward_range(self) -> float:
        """``max r - min r`` (at least the size of the payoff scale used for relative tolerances)."""
        return float(self.reward_matrix.max() - self.reward_matrix.min())

    def expected_next(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """``sum_s' P(s' | s, j, b) values[s']`` as an array of shape ``(S, J, B)``."""
        v = np.asarray(values, dtype=np.float64)
        if v.shape != (self.n_states,):
            raise ValueError(f"values: expected shape ({self.n_states},), got {v.shape}")
        return (self.transition_matrix @ v).reshape(self.n_states, self.n_joint, self.adversary_actions)

    def q_values(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Stage payoffs ``r + gamma * E[V(s')]``, shape ``(S, J, B)``."""
        return self.reward_matrix + self.discount * self.expected_next(values)

    def reward_tensor(self) -> NDArray[np.float64]:
        """The reward with one axis per member: shape ``(S, m_1, .., m_T, m_adv)``."""
        return self.reward_matrix.reshape(self.n_states, *self.team_actions, self.adversary_actions)

    def transition_dense(self) -> NDArray[np.float64]:
        """The transition as a dense array ``(S, m_1, .., m_T, m_adv, S)`` (small games only)."""
        shape = (self.n_states, *self.team_actions, self.adversary_actions, self.n_states)
        if math.prod(shape) > MAX_DENSE_ENTRIES:
            raise ResourceLimitError(f"transition: a dense array of shape {list(shape)} is too large")
        return self.transition_matrix.toarray().reshape(shape)

    def joint_index(self, actions: Sequence[int]) -> int:
        """Flat index of the joint team action ``(a_1, .., a_T)``."""
        return int(np.ravel_multi_index(tuple(actions), self.team_actions))

    def joint_actions(self) -> NDArray[np.int64]:
        """All joint team actions, shape ``(J, T)``, row ``j`` is the action tuple of index ``j``."""
        grids = np.indices(self.team_actions).reshape(self.n_members, -1).T
        return np.ascontiguousarray(grids, dtype=np.int64)

    def with_initial(self, initial: Any) -> "TeamGame":
        """A copy of this game with another initial distribution (state index, name or vector)."""
        return self.replace(initial=initial)

    def replace(self, **changes: Any) -> "TeamGame":
        """A re-validated copy with some fields changed (``reward``, ``transition``, ``discount``,
        ``initial``, ``states``, ``name``), in the forms :meth:`from_arrays` accepts."""
        ex = self.exact
        base: dict[str, Any] = {
            "name": self.name,
            "states": self.states,
        }
        if ex is not None:
            base["reward"] = ex.reward.reshape(self.n_states, *self.team_actions, self.adversary_actions)
            base["transition"] = (ex.transition_rows, ex.transition_cols, list(ex.transition_values))
            base["discount"] = ex.discount
            base["initial"] = list(ex.initial)
        else:
            base["reward"] = self.reward_tensor()
            P = self.transition_matrix.tocoo()
            base["transition"] = sp.csr_array(P)
            base["discount"] = self.discount
            base["initial"] = self.initial
        base.update(changes)
        return TeamGame.from_arrays(**base)

    def __repr__(self) -> str:
        return (f"TeamGame(name={self.name!r}, states={self.n_states}, team_actions="
                f"{list(self.team_actions)}, adversary_actions={self.adversary_actions}, "
                f"discount={self.discount}, exact={self.is_exact})")
