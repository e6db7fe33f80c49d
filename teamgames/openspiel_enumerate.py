"""Enumerating an OpenSpiel game's decision states, with no arithmetic on the way.

:class:`Enumerator` walks the reachable decision nodes breadth first (chance folded in) and keeps,
for every OpenSpiel action profile of every node, its *outcomes*: the decision node reached (or the
end), the chance probabilities on the way and the team's returns there, all as OpenSpiel's floats.
The sizes are checked as the walk goes (states, stored rows, legal actions), so that a game too
large is refused before it is enumerated.

The walk costs what OpenSpiel's own calls cost plus a few dictionary look-ups per outcome: an
outcome is stored as four integers ``(profile, next node or -1, chance path, team returns)``, the
last two codes of the distinct tuples of floats met (a game has few: goofspiel with 4 cards in
random order has 243,840 outcomes, 4 chance paths and 7 return tuples), each checked once when
first met (:func:`rational`).  :mod:`teamgames.openspiel_layout` then does the arithmetic once, at
the end, on arrays.

The node of a state is keyed by ``(str(state), move_number)``, OpenSpiel's string of the state
(the import's documented identity, :mod:`teamgames.openspiel`); every decision node reached is
asked for it, which with ``clone``/``apply_actions`` (or ``child``) per profile and ``returns`` per
outcome is most of the walk's time.
"""

from __future__ import annotations

import itertools
import math
import operator
from array import array
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import GameValidationError, ResourceLimitError, printable
from .game import MAX_JOINT_ROWS
from .memory import DEFAULT_MEMORY_LIMIT, check_memory, game_bytes

__all__ = ["Enumerator", "rational", "state_line", "MAX_DENOMINATOR"]

#: OpenSpiel's special player ids (``pyspiel.PlayerId``): ``current_player()`` of a chance node,
#: a simultaneous node and a terminal state.  OpenSpiel defines ``is_chance_node()`` and
#: ``is_simultaneous_node()`` as the first two tests; the walk asks ``is_terminal()`` only of a state
#: whose player is not :data:`TERMINAL` (the player OpenSpiel's API gives a terminal state).
CHANCE, SIMULTANEOUS, TERMINAL = -1, -2, -4

#: Largest denominator of a float read as an exact rational.
MAX_DENOMINATOR = 10_000


def rational(x: float, what: str, where: str) -> Fraction | float:
    """A Fraction when ``x`` is the float of a rational of denominator at most
    :data:`MAX_DENOMINATOR` (it rounds back to ``x``), else ``x``; a non-finite ``x`` is refused."""
    if not math.isfinite(x):
        raise GameValidationError(f"openspiel: {where}: a {what} of {x!r}; OpenSpiel's numbers must "
                                  f"be finite")
    q = Fraction(x).limit_denominator(MAX_DENOMINATOR)
    return q if float(q) == x else float(x)


def state_line(text: str) -> str:
    """OpenSpiel's state string on one line: lines stripped and joined by ``" | "``."""
    return " | ".join([line.strip() for line in text.strip().splitlines()])


class Enumerator:
    """Breadth-first walk of the decision nodes of a loaded OpenSpiel game.

    Parameters
    ----------
    game
        A loaded ``pyspiel.Game``.
    agents
        The OpenSpiel players of the members, then the adversary's.
    max_states
        Refuse more decision nodes.
    memory_limit
        Bytes the imported game may need (None: :data:`teamgames.memory.DEFAULT_MEMORY_LIMIT`),
        checked, from the states found so far, as they are found.

    Attributes
    ----------
    states, legal, index
        The decision nodes in the order found (OpenSpiel states), each agent's legal actions there
        (``()`` for a player not to move) and the node of each key ``(str(state), move_number)``.
    counts
        The largest legal count of each agent.
    sizes
        The number of profiles of each node (the product of its agents' legal counts, at least 1
        each); node ``s``'s profiles are numbered ``sum(sizes[:s]) ..`` in agents-order radix.
    shape_of, shapes
        Each node's shape code, and per code ``(simultaneous, legal counts per agent)``.
    outcomes
        Flat ``int64`` quadruples ``(profile, next node or -1, path code, return code)``, one per
        outcome, each profile's together in OpenSpiel's order.
    initial
        ``(node, path code)`` per outcome of the initial chance.
    paths, returns
        The distinct chance paths (tuples of probabilities, ``paths[0] = ()``) and team returns
        (tuples, members' order) met, by code.
    base
        The return code of each node (the team's returns there).
    exact
        Whether every number met is a small-denominator rational (:func:`rational`).
    """

    def __init__(self, game: Any, agents: tuple[int, ...], max_states: int,
                 memory_limit: int | None = None) -> None:
        self.game = game
        self.where = str(game)
        self.memory_limit = memory_limit
        self.exact = True
        self.agents = agents
        self.team = agents[:-1]
        self.n = game.num_players()
        self.max_states = max_states
        self.index: dict[tuple[str, int], int] = {}
        self.states: list[Any] = []
        self.legal: list[tuple[tuple[int, ...], ...]] = []
        self.counts = [1] * len(agents)
        self.sizes: list[int] = []
        self.shape_of = array("q")
        self.shapes: list[tuple[bool, tuple[int, ...]]] = []
        self.base: list[int] = []
        self.outcomes: NDArray[np.int64] = np.zeros(0, dtype=np.int64)
        self._out: list[int] = []  # the outcomes, flat, as the walk finds them
        self._joint: dict[tuple[tuple[int, ...], ...], list[list[int]]] = {}  # joint actions of a legal tuple
        self.initial: list[tuple[int, int]] = []
        self.paths: list[tuple[float, ...]] = [()]
        self.returns: list[tuple[float, ...]] = []
        self._path_code: dict[tuple[float, ...], int] = {(): 0}
        self._return_code: dict[tuple[float, ...], int] = {}
        self._shape_code: dict[tuple[bool, tuple[int, ...]], int] = {}
        self._shape_of_legal: dict[tuple[bool, tuple[tuple[int, ...], ...]], int] = {}  # -> shape
        self._rows_per_state = 1  # the product of the action counts so far
        self._sizes: list[int] = []  # per shape code: its number of profiles
        self._radix: list[list[int] | None] = []  # per shape code, when first expanded
        self._rows_allowed: dict[bool, int] = {}  # per exactness: the most rows the limits allow
        self._n_profiles = 0
        pos_of = {p: i for i, p in enumerate(agents)}
        self._by_player = [pos_of[p] for p in range(self.n)]
        team = self.team
        pick = operator.itemgetter(*team)
        #: the team's returns, as a tuple, from OpenSpiel's list of every player's
        self.team_of: Any = pick if len(team) > 1 else (lambda ret: (ret[team[0]],))

    # ------------------------------------------------------------------ the walk
    def run(self) -> "Enumerator":
        """Walk every reachable decision node (breadth first; the node list grows as it is walked)."""
        found: list[int] = []
        self.reach(self.game.new_initial_state(), (), -1, found)
        self.initial = [(found[i + 1], found[i + 2]) for i in range(0, len(found), 4)]
        if any(t < 0 for t, _ in self.initial):
            raise GameValidationError(f"openspiel: {self.where} can end before anyone moves")
        s = 0
        while s < len(self.states):
            self._expand(s)
            s += 1
        self.outcomes = np.array(self._out, dtype=np.int64)
        self._out = []
        return self

    def reach(self, state: Any, probs: tuple[float, ...], g: int, out: list[int]) -> None:
        """Append to ``out`` the outcomes of profile ``g`` reached from ``state`` through chance."""
        cp = state.current_player()
        if cp == CHANCE:
            for a, p in state.chance_outcomes():
                self.reach(state.child(a), (*probs, p), g, out)
            return
        ret = self.team_of(state.returns())
        rc = self._return_code.get(ret)
        if rc is None:
            rc = self._new(ret, self._return_code, self.returns, "return")
        pc = self._path_code.get(probs)
        if pc is None:
            pc = self._new(probs, self._path_code, self.paths, "probability")
        if cp == TERMINAL or state.is_terminal():
            t = -1
        else:
            k = (str(state), state.move_number())
            t = self.index.get(k, -1)
            if t < 0:
                t = self._add(state, k, rc, cp)
        out += (g, t, pc, rc)

    def _new(self, numbers: tuple[float, ...], codes: dict[tuple[float, ...], int],
             table: list[tuple[float, ...]], what: str) -> int:
        """Code a tuple of numbers met for the first time, checking them (finite; exact?)."""
        for x in numbers:
            if not isinstance(rational(float(x), what, self.where), Fraction):
                self.exact = False
        c = codes[numbers] = len(table)
        table.append(numbers)
        return c

    def _add(self, state: Any, k: tuple[str, int], rc: int, mover: int) -> int:
        """Add a decision node (with the size checks); ``rc`` codes the team's returns there,
        ``mover`` is its current player (:data:`SIMULTANEOUS` at a simultaneous node)."""
        n = len(self.states)
        if n >= self.max_states:
            raise ResourceLimitError(
                f"openspiel: {self.where} has more than {self.max_states} reachable states "
                f"(max_states); choose smaller parameters")
        simultaneous = mover == SIMULTANEOUS
        if simultaneous:
            legal = tuple([tuple(state.legal_actions(p)) for p in self.agents])
            ok = all(legal)
        else:
            legal = tuple([tuple(state.legal_actions(p)) if p == mover else () for p in self.agents])
            ok = any(legal)
        if not ok:
            empty = [p for p, acts in zip(self.agents, legal, strict=True) if not acts]
            raise GameValidationError(
                f"openspiel: {self.where}: player {empty[0] if simultaneous else mover} has no legal "
                f"action in the non-terminal state {printable(state_line(k[0]))[:60]!r}")
        shape = self._shape_of_legal.get((simultaneous, legal))
        if shape is None:
            key = (simultaneous, tuple([len(acts) for acts in legal]))
            shape = self._shape_code.get(key)
            if shape is None:
                shape = self._new_shape(key)
            self._shape_of_legal[simultaneous, legal] = shape
            self._rows_per_state = math.prod(self.counts)
        allowed = self._rows_allowed.get(self.exact)
        if allowed is None:
            allowed = self._rows_allowed[self.exact] = self._most_rows(self.exact)
        if (n + 1) * self._rows_per_state > allowed:
            self._refuse(n + 1)
        self.index[k] = n
        self.states.append(state)
        self.legal.append(legal)
        self.base.append(rc)
        self.shape_of.append(shape)
        self.sizes.append(self._sizes[shape])
        return n

    def _most_rows(self, exact: bool) -> int:
        """The most rows (states x profiles) within :data:`MAX_JOINT_ROWS` and the memory limit
        (the memory estimate grows with the rows)."""
        limit = DEFAULT_MEMORY_LIMIT if self.memory_limit is None else int(self.memory_limit)

        def fits(rows: int) -> bool:
            return game_bytes(rows=rows, entries=0, exact=exact) <= limit

        if fits(MAX_JOINT_ROWS):
            return MAX_JOINT_ROWS
        lo, hi = 0, MAX_JOINT_ROWS  # fits(lo), not fits(hi)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if fits(mid) else (lo, mid)
        return lo

    def _refuse(self, states: int) -> None:
        """Raise the size refusal of ``states`` states with the current action counts."""
        profiles = math.prod(self.counts)
        rows = states * profiles
        detail = f"openspiel: {self.where}: at least {states} states x {profiles} action profiles"
        if rows > MAX_JOINT_ROWS:
            raise ResourceLimitError(f"{detail}, more than the limit of {MAX_JOINT_ROWS} rows; "
                                     f"choose smaller parameters")
        # the game built from them needs at least this much (no transition entry counted)
        check_memory(game_bytes(rows=rows, entries=0, exact=self.exact), limit=self.memory_limit,
                     what=detail)
        raise AssertionError("the size limits refuse less than _most_rows says")

    def _new_shape(self, key: tuple[bool, tuple[int, ...]]) -> int:
        """Code a new node shape and raise the action counts to it."""
        for i, m in enumerate(key[1]):
            if m > self.counts[i]:
                self.counts[i] = m
        code = self._shape_code[key] = len(self.shapes)
        self.shapes.append(key)
        self._sizes.append(math.prod(max(1, m) for m in key[1]))
        return code

    def _radix_of(self, shape: int) -> list[int]:
        """The agents-order radix position of each profile of a node shape, in the order the walk
        applies them (OpenSpiel's player order, the order that numbers the new nodes); made when
        the first node of the shape is expanded (after the size checks)."""
        while len(self._radix) <= shape:
            self._radix.append(None)
        radix = self._radix[shape]
        if radix is not None:
            return radix
        simultaneous, lens = self.shapes[shape]
        ks = [max(1, m) for m in lens]
        strides = [math.prod(ks[i + 1:]) for i in range(len(ks))]
        if simultaneous:
            offsets = [[a * strides[i] for a in range(lens[i])] for i in self._by_player]
            radix = [sum(offs) for offs in itertools.product(*offsets)]
        else:
            i = next(i for i, m in enumerate(lens) if m)
            radix = [a * strides[i] for a in range(lens[i])]
        self._radix[shape] = radix
        return radix

    def _expand(self, s: int) -> None:
        """Record the outcomes of every profile of node ``s``.

        The same as :meth:`reach` on every child, with what a decision child needs inlined
        (no chance path: its code is 0) -- this loop is the walk's own cost per profile move."""
        state, legal, shape = self.states[s], self.legal[s], self.shape_of[s]
        radix = self._radix_of(shape)
        g0 = self._n_profiles
        self._n_profiles += len(radix)
        out, index, codes, team_of = self._out, self.index, self._return_code, self.team_of
        simultaneous = self.shapes[shape][0]
        moves: list[Any] = self._joint_actions(legal) if simultaneous else list(
            next(acts for acts in legal if acts))
        clone, step, code_of, node_of = state.clone, state.child, codes.get, index.get
        chance, terminal = CHANCE, TERMINAL  # locals: this loop runs once per profile move
        for move, pos in zip(moves, radix, strict=True):
            if simultaneous:
                child = clone()
                child.apply_actions(move)
            else:
                child = step(move)
            cp = child.current_player()
            if cp == chance:
                self.reach(child, (), g0 + pos, out)
                continue
            ret = team_of(child.returns())
            rc = code_of(ret)
            if rc is None:
                rc = self._new(ret, codes, self.returns, "return")
            if cp == terminal or child.is_terminal():
                out += (g0 + pos, -1, 0, rc)
                continue
            k = (str(child), child.move_number())
            t = node_of(k, -1)
            if t < 0:
                t = self._add(child, k, rc, cp)
            out += (g0 + pos, t, 0, rc)

    def _joint_actions(self, legal: tuple[tuple[int, ...], ...]) -> list[list[int]]:
        """The joint actions of a simultaneous node in OpenSpiel's player order, as
        ``apply_actions`` takes them (listed once per tuple of legal actions)."""
        joint = self._joint.get(legal)
        if joint is None:
            by_player = [legal[i] for i in self._by_player]
            joint = self._joint[legal] = [list(acts) for acts in itertools.product(*by_player)]
        return joint
