"""Import OpenSpiel games as team-minimax stochastic games (needs the ``openspiel`` extra).

:func:`from_openspiel` enumerates the reachable states of an OpenSpiel game whose players see the
state (``PERFECT_INFORMATION`` or ``ONE_SHOT``; simultaneous-move or turn-based) and builds a
:class:`~teamgames.game.TeamGame`:

* **Players.**  The team is a list of OpenSpiel players (members in that order), the adversary one
  more player; every player of the game must be one of them.
* **States.**  Every decision node is a state, identified by OpenSpiel's state string together
  with its move number (so the imported game is acyclic, and the OpenSpiel horizon is kept).  State
  names are OpenSpiel's strings, put on one line (lines stripped, joined by ``" | "``); a string
  shared by nodes at different move numbers gets ``" (move k)"`` appended, and one still shared
  (strings that differ only in the padding of their lines) ``" #i"``, its rank in the order found.
  Chance nodes are not states: their outcomes are folded into the
  transition probabilities, and the root's chance outcomes into the initial distribution.
  Terminal nodes end the game (the missing mass of a sub-stochastic row).  ``discount = 1``.
* **Reward.**  The team's reward for a transition is the sum over the team's players of the change
  of OpenSpiel's ``returns()`` (the players' accumulated rewards) from the state to the next state
  or terminal, averaged over the chance outcomes in between.  It counts intermediate rewards and
  terminal returns once each; the adversary minimizes it (the team-minimax model: in a zero-sum
  game of team against adversary, that is the adversary's own objective).
* **Actions.**  Member ``i`` has ``m_i`` = the largest number of legal actions it ever has.  In a
  state where it has ``k < m_i`` legal actions (in OpenSpiel's order), action index ``a`` plays the
  ``a``-th legal action for ``a < k`` and the last legal one otherwise.  A repeated action adds a
  duplicate row (or column) to the stage game, which changes neither value.  A player not to move
  (turn-based games) has one action.  Action names are kept in :attr:`OpenSpielImport.action_names`.
* **Numbers.**  Rewards and probabilities that are floats of small-denominator rationals
  (``1/3``, ``-1/2``: denominators up to 10000, checked to round back to the same float) are kept
  as exact Fractions; if any is not, the game is a float game.

* **Input and sizes.**  A file named in the game string (``nfg_game(filename=...)``) must be a
  regular file of at most :data:`teamgames.io.MAX_FILE_BYTES` bytes (a FIFO is never opened); the
  team has at most :data:`teamgames.io.MAX_MEMBERS` members; the states, rows and memory are
  checked as the states are found (:mod:`teamgames.openspiel_enumerate`), so a game too large is
  refused before it is enumerated.  OpenSpiel's own messages on the standard error are kept out;
  its errors are reported in one line.

The game's name records the source: ``openspiel:<game string> team=0,1 adversary=2
reward=sum of team returns``.
"""

from __future__ import annotations

import collections
import contextlib
import functools
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping, Sequence

from .errors import (
    FormatError,
    GameValidationError,
    ResourceLimitError,
    TeamGamesError,
    printable,
    shorten_value,
)
from .game import MAX_JOINT_ROWS, TeamGame
from .openspiel_enumerate import Enumerator, state_line
from .openspiel_layout import layout

__all__ = ["OpenSpielImport", "from_openspiel", "import_openspiel", "spec_files", "MAX_IMPORT_STATES"]

#: Default limit on the number of decision states enumerated.
MAX_IMPORT_STATES = 200_000


@dataclass(frozen=True)
class OpenSpielImport:
    """An imported OpenSpiel game and what the file format does not hold.

    Attributes
    ----------
    game
        The team game.
    source
        The OpenSpiel game string (``str(pyspiel_game)``).
    team, adversary
        The OpenSpiel player ids of the members (in order) and of the adversary.
    legal_counts
        ``legal_counts[s][i]``: how many of agent ``i``'s action indices in state ``s`` are distinct
        legal actions (the first ones; the rest repeat the last legal action).
    action_names
        ``action_names[s][i][a]``: the OpenSpiel name of agent ``i``'s action index ``a`` in state
        ``s`` (agents: the members, then the adversary; a repeated action repeats its name); asked
        of OpenSpiel when first read.
    """

    game: TeamGame
    source: str
    team: tuple[int, ...]
    adversary: int
    legal_counts: tuple[tuple[int, ...], ...]
    _names: tuple[Any, ...] = field(default=(), repr=False, compare=False)

    @functools.cached_property
    def action_names(self) -> tuple[tuple[tuple[str, ...], ...], ...]:
        """See the class docstring."""
        states, legal, counts = self._names
        agents = (*self.team, self.adversary)
        return tuple(_action_names(st, lg, counts, agents) for st, lg in zip(states, legal, strict=True))


def _pyspiel() -> Any:
    try:
        import pyspiel  # type: ignore[import-not-found, unused-ignore]
    except ImportError:
        raise GameValidationError(
            "openspiel: OpenSpiel is not installed (pip install 'teamgames[openspiel]')") from None
    return pyspiel


@contextlib.contextmanager
def _quiet_stderr() -> Iterator[None]:
    """Send what OpenSpiel's C++ code prints on file descriptor 2 to a discarded file (its errors
    come back as exceptions, reported in one line)."""
    try:
        saved = os.dup(2)
    except OSError:  # no standard error to protect
        yield
        return
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)


#: OpenSpiel game parameters that name a file the game reads.
_FILE_PARAMETERS = frozenset({"filename"})
#: Games that need a file and have no default one.
_FILE_GAMES = frozenset({"nfg_game", "efg_game"})


def spec_files(spec: str) -> list[str]:
    """The files named in an OpenSpiel game string (``nfg_game(filename=v.nfg)``, nested games
    included), so that a command can refuse to overwrite them; none if OpenSpiel is missing.

    Raises
    ------
    GameValidationError
        If OpenSpiel cannot read the string's parameters.
    """
    try:
        pyspiel = _pyspiel()
    except GameValidationError:
        return []
    with _quiet_stderr():
        return _files_of(_spec_parameters(pyspiel, spec))


def _files_of(params: Mapping[str, Any]) -> list[str]:
    out: list[str] = []
    for key, value in params.items():
        if isinstance(value, Mapping):
            out.extend(_files_of(value))
        elif key in _FILE_PARAMETERS and isinstance(value, str):
            out.append(value)
    return out


def _spec_parameters(pyspiel: Any, spec: str) -> dict[str, Any]:
    try:
        return dict(pyspiel.game_parameters_from_string(spec))
    except (pyspiel.SpielError, RuntimeError, ValueError, IndexError) as exc:
        raise GameValidationError(f"openspiel: {shorten_value(printable(spec))!r}: "
                                  f"{_first_line(exc)}") from None


def _check_spec_files(pyspiel: Any, spec: str) -> None:
    """Apply the toolkit's file checks to every file the spec names: a regular file (never opened
    here, so a FIFO cannot block), at most :data:`teamgames.io.MAX_FILE_BYTES` bytes."""
    from .io.json_reader import MAX_FILE_BYTES, check_regular_file

    params = _spec_parameters(pyspiel, spec)

    def check(p: Mapping[str, Any]) -> None:
        if p.get("name") in _FILE_GAMES and "filename" not in p:
            raise GameValidationError(f"openspiel: {p['name']} needs a file: {p['name']}(filename=FILE)")
        for value in p.values():
            if isinstance(value, Mapping):
                check(value)

    check(params)
    for path in _files_of(params):
        label = f"openspiel: filename={shorten_value(printable(path))}"
        try:
            st = check_regular_file(path, label=label)
        except FormatError:
            raise
        except OSError as exc:
            raise GameValidationError(f"{label}: {exc.strerror or exc}") from None
        if st.st_size > MAX_FILE_BYTES:
            raise ResourceLimitError(f"{label}: {st.st_size} bytes, more than the limit of "
                                     f"{MAX_FILE_BYTES}")


def _load(pyspiel: Any, game_or_spec: Any) -> Any:
    if isinstance(game_or_spec, str):
        # OpenSpiel prints its whole list of games to stderr for an unknown name: check it first
        name = game_or_spec.split("(", 1)[0].strip()
        if name not in pyspiel.registered_names():
            raise GameValidationError(f"openspiel: {printable(name)!r} is not a registered OpenSpiel game "
                                      f"(pyspiel.registered_names() lists them)")
        _check_spec_files(pyspiel, game_or_spec)
        try:
            return pyspiel.load_game(game_or_spec)
        except (pyspiel.SpielError, RuntimeError, ValueError, IndexError, MemoryError) as exc:
            raise GameValidationError(f"openspiel: {shorten_value(printable(game_or_spec))!r}: "
                                      f"{_first_line(exc)}") from None
    if not hasattr(game_or_spec, "new_initial_state"):
        raise GameValidationError(
            f"openspiel: expected a game string or a pyspiel game, got {type(game_or_spec).__name__}")
    return game_or_spec


def _check_game(pyspiel: Any, game: Any, team: Sequence[int], adversary: int) -> tuple[int, ...]:
    gt = game.get_type()
    name = str(game)
    if gt.information not in (pyspiel.GameType.Information.PERFECT_INFORMATION,
                              pyspiel.GameType.Information.ONE_SHOT):
        raise GameValidationError(
            f"openspiel: {name} has imperfect information; the model needs players who see the state")
    if gt.dynamics not in (pyspiel.GameType.Dynamics.SIMULTANEOUS, pyspiel.GameType.Dynamics.SEQUENTIAL):
        raise GameValidationError(f"openspiel: {name} has {gt.dynamics} dynamics (simultaneous or "
                                  f"sequential games only)")
    if gt.chance_mode == pyspiel.GameType.ChanceMode.SAMPLED_STOCHASTIC:
        raise GameValidationError(f"openspiel: {name} samples its chance outcomes (explicit chance only)")
    n = game.num_players()
    members = tuple(int(p) for p in team)
    if not members:
        raise GameValidationError("team: give at least one player")
    from .io.game_format import MAX_MEMBERS

    if len(members) > MAX_MEMBERS:
        raise ResourceLimitError(f"team: {len(members)} team members, more than the limit of "
                                 f"{MAX_MEMBERS} (the file format's)")
    for p in (*members, adversary):
        if isinstance(p, bool) or not 0 <= int(p) < n:
            raise GameValidationError(f"team: player {p} is not a player of {name} (0 .. {n - 1})")
    if len(set(members)) != len(members) or adversary in members:
        raise GameValidationError("team: the members and the adversary must be distinct players")
    rest = sorted(set(range(n)) - set(members) - {int(adversary)})
    if rest:
        shown = ", ".join(map(str, rest[:4])) + (f", ... ({len(rest)} players)" if len(rest) > 4 else "")
        who = f"player {rest[0]} is" if len(rest) == 1 else f"players {shown} are"
        raise GameValidationError(
            f"team: {who} neither a member nor the adversary; the model has one adversary, so every "
            f"other player must be in the team")
    return members


def _action_names(state: Any, legal: tuple[tuple[int, ...], ...], counts: Sequence[int],
                  agents: tuple[int, ...]) -> tuple[tuple[str, ...], ...]:
    names = []
    for p, acts, m in zip(agents, legal, counts, strict=True):
        names.append(tuple(state.action_to_string(p, acts[min(a, len(acts) - 1)]) if acts else "-"
                           for a in range(m)))
    return tuple(names)


def _state_names(keys: Sequence[tuple[str, int]]) -> list[str]:
    """Unique one-line state names: OpenSpiel's string on one line; a line shared by several nodes
    gets ``" (move k)"``, and one still shared (strings that differ only in the padding of their
    lines) also ``" #i"``, its rank among them in the order of enumeration."""
    lines = [state_line(k[0]) for k in keys]
    count = collections.Counter(lines)
    if len(count) == len(lines):  # every line unique (the usual case)
        return lines
    names = [x if count[x] == 1 else f"{x} (move {m})" for x, (_, m) in zip(lines, keys, strict=True)]
    again = collections.Counter(names)
    rank: dict[str, int] = {}
    for s, x in enumerate(names):
        if again[x] > 1:
            rank[x] = rank.get(x, 0) + 1
            names[s] = f"{x} #{rank[x]}"
    return names


def import_openspiel(game_or_spec: Any, *, team: Sequence[int], adversary: int,
                     max_states: int = MAX_IMPORT_STATES,
                     memory_limit: int | None = None) -> OpenSpielImport:
    """Import an OpenSpiel game, keeping its action names and source (see the module docstring).

    Parameters
    ----------
    game_or_spec
        A game string for ``pyspiel.load_game`` (e.g.
        ``"goofspiel(players=3,num_cards=4,imp_info=False,points_order=descending)"``) or a loaded
        ``pyspiel.Game``.  A file named in the string (``nfg_game(filename=...)``) must be a
        regular file of at most :data:`teamgames.io.MAX_FILE_BYTES` bytes.
    team
        The OpenSpiel players forming the team, in member order (at most
        :data:`teamgames.io.MAX_MEMBERS`).
    adversary
        The OpenSpiel player who is the adversary; every other player must be in the team.
    max_states
        Refuse games with more reachable decision states.
    memory_limit
        Bytes the imported game may need (None: :data:`teamgames.memory.DEFAULT_MEMORY_LIMIT`),
        checked as the states are found and again when the game is built.

    Returns
    -------
    OpenSpielImport

    Raises
    ------
    GameValidationError
        If OpenSpiel is missing, the game cannot be loaded or enumerated (OpenSpiel's own message,
        first line; what OpenSpiel prints is kept out of the standard error), has imperfect
        information, sampled chance or unsupported dynamics, a non-finite number, a decision state
        without legal actions, or the players do not split into a team and one adversary.
    ResourceLimitError
        If the game has more than ``max_states`` states or too many (state, action) rows (checked
        as the states are enumerated), or the team more members than the file format holds.
    """
    pyspiel = _pyspiel()
    with _quiet_stderr():
        game = _load(pyspiel, game_or_spec)
        members = _check_game(pyspiel, game, team, adversary)
        agents = (*members, int(adversary))
        try:
            en = Enumerator(game, agents, int(max_states), memory_limit).run()
        except TeamGamesError:
            raise
        except (pyspiel.SpielError, RuntimeError, ValueError, IndexError, MemoryError) as exc:
            raise GameValidationError(f"openspiel: {game}: {_first_line(exc)}") from None
    return _build(en, agents, str(game), memory_limit)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    first = text.splitlines()[0] if text else type(exc).__name__
    first = _SOURCE_PREFIX.sub("", first.removeprefix("OpenSpiel exception: "))
    return shorten_value(printable(first))


#: OpenSpiel's messages start with the C++ source place (``/project/.../x.cc:394 ``).
_SOURCE_PREFIX = re.compile(r"^\S+\.(?:cc|h):\d+\s+")


def _build(en: Enumerator, agents: tuple[int, ...], source: str,
           memory_limit: int | None) -> OpenSpielImport:
    """The team game of a finished enumeration (the duplication rule, :mod:`.openspiel_layout`)."""
    S = len(en.states)
    J, B = math.prod(en.counts[:-1]), en.counts[-1]
    if S * J * B > MAX_JOINT_ROWS:
        raise ResourceLimitError(f"openspiel: {S} states x {J * B} action profiles exceed the limit "
                                 f"of {MAX_JOINT_ROWS} rows")
    lay = layout(en)
    team_str = ",".join(map(str, agents[:-1]))
    name = f"openspiel:{source} team={team_str} adversary={agents[-1]} reward=sum of team returns"
    metadata = {"source": f"openspiel:{source}", "team": team_str, "adversary": str(agents[-1]),
                "reward": "sum of the team players' rewards (intermediate and terminal); the adversary "
                          "minimizes it"}
    game = TeamGame.from_arrays(
        reward=lay.reward, transition=(lay.rows, lay.cols, lay.values), discount=1,
        initial=lay.initial, states=_state_names(list(en.index)), name=name, metadata=metadata,
        memory_limit=memory_limit)
    counts = tuple(en.counts)
    per_shape = [tuple(max(1, m) for m in lens) for _, lens in en.shapes]
    legal_counts = tuple([per_shape[c] for c in en.shape_of])
    return OpenSpielImport(game=game, source=source, team=agents[:-1], adversary=agents[-1],
                           legal_counts=legal_counts,
                           _names=(tuple(en.states), tuple(en.legal), counts))


def from_openspiel(game_or_spec: Any, *, team: Sequence[int], adversary: int,
                   max_states: int = MAX_IMPORT_STATES, memory_limit: int | None = None) -> TeamGame:
    """Import an OpenSpiel game as a :class:`~teamgames.game.TeamGame` (see the module docstring).

    The same as ``import_openspiel(...).game``.

    Examples
    --------
    >>> import teamgames as tg
    >>> g = tg.from_openspiel("matching_pennies_3p", team=[0, 1], adversary=2)  # doctest: +SKIP
    >>> g.n_states, g.team_actions, g.adversary_actions, g.discount          # doctest: +SKIP
    (1, (2, 2), 2, 1.0)
    """
    return import_openspiel(game_or_spec, team=team, adversary=adversary, max_states=max_states,
                            memory_limit=memory_limit).game
