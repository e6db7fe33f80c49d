"""Game and policy files: ``teamgames.game/1`` and ``teamgames.policy/1`` (JSON).

Both formats are documented in ``docs/reference/formats.md``.  In short:

* numbers are JSON numbers or strings ``"p/q"`` (parsed by :class:`fractions.Fraction`, never
  evaluated).  A JSON integer or a number string is exact; a JSON number with a fraction or an
  exponent (``0.5``, ``1e-3``) is a float.  A game or policy all of whose numbers are exact keeps
  its exact rational data; one float anywhere makes it a float game;
* a game file holds the discount, the action counts, the state names, the initial state (a name) or
  distribution, the reward as a dense nested list ``[S, m_1, .., m_T, m_adv]`` and the transition as
  a dense nested list ``[S, m_1, .., m_T, m_adv, S]`` or sparse entries
  ``{"sparse": [[s, a_1, .., a_T, b, s', p], ..]}``;
* a policy file holds its kind (``joint``, ``product`` or ``signal``), the members' action counts
  and its probabilities per state, keyed by state name.

Reading refuses every violation with :class:`~teamgames.errors.FormatError` (a malformed file) or
:class:`~teamgames.errors.GameValidationError` / :class:`~teamgames.errors.PolicyValidationError`
(data that violate the model), each with a one-line message naming the key and the index.  JSON's
``NaN`` and ``Infinity``, duplicate keys, unknown keys, over-long numbers and files larger than
:data:`MAX_FILE_BYTES` are refused too.  Writing is exact: rationals are written as ``"p/q"``
strings and floats with ``repr`` precision, so reading a written file gives back the same data,
bit for bit.

>>> import teamgames as tg
>>> g = tg.prop1(2, 2, "1/2")
>>> obj = game_to_json(g)
>>> obj["discount"], obj["initial"], obj["transition"][0][1][1]
('1/2', 'S1', [0, 1])
>>> game_from_json(obj).exact.discount
Fraction(1, 2)
"""

from __future__ import annotations

import errno
import json
import math
import os
import re
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .errors import FormatError, GameValidationError, PolicyValidationError, ResourceLimitError
from .game import FLOAT_SUM_TOL, MAX_DENSE_ENTRIES, MAX_JOINT_ROWS, TeamGame, to_fraction
from .policy import JointPolicy, ProductPolicy, SignalPolicy, TeamPolicy

__all__ = [
    "GAME_FORMAT",
    "POLICY_FORMAT",
    "RUN_FORMAT",
    "MAX_FILE_BYTES",
    "MAX_INT_DIGITS",
    "MAX_MEMBERS",
    "DENSE_WRITE_LIMIT",
    "read_json_file",
    "loads_json",
    "load_game",
    "save_game",
    "game_to_json",
    "game_from_json",
    "dumps_game",
    "load_policy",
    "save_policy",
    "policy_to_json",
    "policy_from_json",
]

#: The format tag of a game file.
GAME_FORMAT = "teamgames.game/1"
#: The format tag of a policy file.
POLICY_FORMAT = "teamgames.policy/1"
#: The format tag of a learning run file (its team policy sits under the key ``"policy"``).
RUN_FORMAT = "teamgames.run/1"
#: Largest file :func:`read_json_file` reads (512 MiB); larger files are refused before parsing.
MAX_FILE_BYTES = 512 * 2**20
#: Longest JSON integer accepted, in digits.
MAX_INT_DIGITS = 4000
#: Largest team a file may describe (arrays have one axis per member; NumPy allows 64 axes).
MAX_MEMBERS = 32
#: :func:`game_to_json` writes the transition densely when ``S * J * B * S`` is at most this.
DENSE_WRITE_LIMIT = 2**16

_GAME_REQUIRED = ("format", "discount", "team_actions", "adversary_actions", "states", "reward",
                  "transition")
_GAME_OPTIONAL = ("name", "initial")
_POLICY_KEYS = {
    "joint": ("format", "kind", "team_actions", "probabilities"),
    "product": ("format", "kind", "team_actions", "probabilities"),
    "signal": ("format", "kind", "team_actions", "level_probabilities", "actions"),
}
_POLICY_OPTIONAL = ("name",)


# ---------------------------------------------------------------------------- JSON reading
class _BadToken(Exception):
    """Raised by the decoder hooks: a literal the strict reader refuses (located afterwards)."""

    def __init__(self, token: str, reason: str) -> None:
        super().__init__(reason)
        self.token = token
        self.reason = reason


def _refuse_constant(name: str) -> Any:
    raise _BadToken(name, f"{name} is not a JSON number (NaN and Infinity are refused)")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise FormatError(f"duplicate key {k!r}")
        out[k] = v
    return out


def _parse_int(text: str) -> int:
    digits = len(text.lstrip("-"))
    if digits > MAX_INT_DIGITS:
        raise _BadToken(text, f"an integer with {digits} digits is longer than {MAX_INT_DIGITS} digits")
    return int(text)


def _parse_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        shown = text if len(text) <= 30 else text[:27] + "..."
        raise _BadToken(text, f"the number {shown} is out of the range of a float")
    return value


#: A JSON string (skipped) or a bare token outside strings.
_TOKEN_RE = re.compile(r'"(?:[^"\\]|\\.)*"|([^\s"\[\]{},:]+)')


def _locate(text: str, token: str) -> str:
    """``"line L column C"`` of the first occurrence of ``token`` outside strings, or ``""``."""
    for m in _TOKEN_RE.finditer(text):
        if m.group(1) is not None and m.group(1) == token:
            pos = m.start(1)
            line = text.count("\n", 0, pos) + 1
            return f"line {line} column {pos - (text.rfind(chr(10), 0, pos) + 1) + 1}: "
    return ""


def loads_json(text: str, *, what: str = "JSON") -> Any:
    """Parse JSON text strictly.

    Refuses ``NaN``/``Infinity``, numbers out of float range, integers longer than
    :data:`MAX_INT_DIGITS` digits, duplicate keys and excessive nesting.

    Parameters
    ----------
    text
        The JSON text.
    what
        What the text is, for messages (``"game file x.json"``).

    Returns
    -------
    Any
        The decoded value (dicts, lists, str, int, float, bool, None).

    Raises
    ------
    FormatError
        On any of the above, with a one-line message.

    Examples
    --------
    >>> loads_json('{"a": [1, "1/2", 0.5]}')
    {'a': [1, '1/2', 0.5]}
    >>> loads_json('{"a": 1, "a": 2}')
    Traceback (most recent call last):
    ...
    teamgames.errors.FormatError: JSON: duplicate key 'a'
    """
    try:
        return json.loads(text, parse_constant=_refuse_constant, object_pairs_hook=_unique_keys,
                          parse_int=_parse_int, parse_float=_parse_float)
    except json.JSONDecodeError as exc:
        raise FormatError(f"{what}: not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
                          ) from None
    except _BadToken as exc:
        raise FormatError(f"{what}: {_locate(text, exc.token)}{exc.reason}") from None
    except FormatError as exc:
        raise FormatError(f"{what}: {exc}") from None
    except RecursionError:
        raise FormatError(f"{what}: JSON nested too deeply") from None
    except ValueError as exc:  # e.g. Python's limit on int digits
        raise FormatError(f"{what}: {str(exc).splitlines()[0]}") from None


def read_json_file(path: str | os.PathLike[str], *, what: str,
                   max_bytes: int = MAX_FILE_BYTES) -> Any:
    """Read and strictly parse a JSON file (see :func:`loads_json`).

    Parameters
    ----------
    path
        The file.
    what
        What the file holds (``"game"``, ``"policy"``, ``"payoff"``), for messages.
    max_bytes
        Files larger than this are refused before they are parsed.

    Returns
    -------
    Any
        The decoded JSON value.

    Raises
    ------
    FormatError
        If the file is not UTF-8 or not valid JSON (or uses NaN, duplicate keys, ...).
    ResourceLimitError
        If the file is larger than ``max_bytes``.
    OSError
        If the file cannot be read (missing, a directory, ...).
    """
    label = f"{what} file {os.fspath(path)}"
    with open(path, "rb") as fh:
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise ResourceLimitError(f"{label}: larger than the limit of {max_bytes} bytes")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{label}: not UTF-8 text (byte {exc.start})") from None
    return loads_json(text, what=label)


# ---------------------------------------------------------------------------- numbers
def _json_type(x: object) -> str:
    if x is None:
        return "null"
    if isinstance(x, bool):
        return "a boolean"
    if isinstance(x, str):
        return "a string"
    if isinstance(x, dict):
        return "an object"
    if isinstance(x, list):
        return "a list"
    if isinstance(x, (int, float)):
        return "a number"
    return type(x).__name__


def _idx(index: Sequence[int]) -> str:
    return f"[{', '.join(str(int(i)) for i in index)}]" if len(index) else ""


def _numbers(leaves: list[Any], where: Callable[[int], str]) -> tuple[list[Any], bool]:
    """Convert JSON number leaves: ``(values, exact)``.

    Exact values are ``Fraction``/``int``; if any leaf is a JSON float every value becomes a float.
    """
    out = list(leaves)
    exact = True
    for i, x in enumerate(leaves):
        t = type(x)
        if t is int or t is Fraction:
            continue
        if t is float:
            if not math.isfinite(x):
                raise FormatError(f"{where(i)}: {x!r} is not a finite number")
            exact = False
        elif t is str:
            try:
                out[i] = to_fraction(x, where=where(i))
            except GameValidationError as exc:
                raise FormatError(str(exc)) from None
        else:
            raise FormatError(f"{where(i)}: expected a number or a 'p/q' string, got {_json_type(x)}")
    if not exact:
        for i, v in enumerate(out):
            try:
                out[i] = float(v)
            except OverflowError:
                raise FormatError(f"{where(i)}: {leaves[i]!r} is too large for a float") from None
    return out, exact


def _number(x: Any, where: str) -> Fraction | int | float:
    return _numbers([x], lambda _: where)[0][0]


def _array(values: list[Any], exact: bool, shape: tuple[int, ...]) -> np.ndarray:
    if exact:
        arr = np.empty(len(values), dtype=object)
        arr[:] = values
        return arr.reshape(shape)
    return np.asarray(values, dtype=np.float64).reshape(shape)


def _flatten(obj: Any, shape: tuple[int, ...], axes: Sequence[str], key: str) -> list[Any]:
    """The leaves of a nested list of exactly ``shape``, in C order (refuses any other shape)."""
    out: list[Any] = []
    last = len(shape) - 1

    def walk(x: Any, depth: int, index: list[int]) -> None:
        if type(x) is not list:
            raise FormatError(f"{key}{_idx(index)}: expected a list of {shape[depth]} entries, one per "
                              f"{axes[depth]}, got {_json_type(x)}")
        if len(x) != shape[depth]:
            raise FormatError(f"{key}{_idx(index)}: expected {shape[depth]} entries, one per "
                              f"{axes[depth]}, got {len(x)}")
        if depth == last:
            out.extend(x)
        else:
            for k, v in enumerate(x):
                walk(v, depth + 1, [*index, k])

    walk(obj, 0, [])
    return out


def _where_nested(key: str, shape: tuple[int, ...]) -> Callable[[int], str]:
    """``i -> "key[i_1, .., i_d]"``: the name of the ``i``-th leaf (C order) of an array of ``shape``."""

    def where(i: int) -> str:
        return f"{key}{_idx([int(x) for x in np.unravel_index(i, shape)])}"

    return where


def _dense(obj: Any, shape: tuple[int, ...], axes: Sequence[str], key: str) -> np.ndarray:
    leaves = _flatten(obj, shape, axes, key)
    values, exact = _numbers(leaves, _where_nested(key, shape))
    return _array(values, exact, shape)


def _to_json_number(x: Any) -> Any:
    """A Fraction as a JSON int or ``"p/q"`` string; a float stays a float."""
    if isinstance(x, Fraction):
        return int(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return int(x)
    return float(x)


def _json_list(arr: np.ndarray) -> Any:
    if arr.dtype == object:
        conv = np.empty(arr.shape, dtype=object)
        flat = conv.reshape(-1)
        for i, v in enumerate(arr.reshape(-1)):
            flat[i] = _to_json_number(v)
        return conv.tolist()
    return np.asarray(arr, dtype=np.float64).tolist()


# ---------------------------------------------------------------------------- games
def _check_keys(obj: Any, *, required: Sequence[str], optional: Sequence[str], what: str,
                prefix: str) -> None:
    if type(obj) is not dict:
        raise FormatError(f"{prefix or what}: expected a JSON object, got {_json_type(obj)}")
    for k in obj:
        if k not in required and k not in optional:
            raise FormatError(f"{prefix}{k}: unknown key in a {what} (allowed: "
                              f"{', '.join([*required, *optional])})")
    for k in required:
        if k not in obj:
            raise FormatError(f"{prefix}{k}: missing (a {what} needs {', '.join(required)})")


def _check_format(obj: dict[str, Any], tag: str, prefix: str = "") -> None:
    fmt = obj.get("format")
    if fmt != tag:
        raise FormatError(f"{prefix}format: {fmt!r} is not {tag!r}")


def _count(x: Any, where: str) -> int:
    if type(x) is not int or x < 1:
        raise FormatError(f"{where}: expected an integer >= 1, got {x!r}"[:200])
    return x


def _team_actions(x: Any, where: str) -> tuple[int, ...]:
    if type(x) is not list or not x:
        raise FormatError(f"{where}: expected a non-empty list of action counts, got {_json_type(x)}")
    if len(x) > MAX_MEMBERS:
        raise ResourceLimitError(f"{where}: {len(x)} team members, more than the limit of {MAX_MEMBERS}")
    return tuple(_count(m, f"{where}[{i}]") for i, m in enumerate(x))


def _state_names(x: Any, where: str) -> tuple[str, ...]:
    if type(x) is not list or not x:
        raise FormatError(f"{where}: expected a non-empty list of state names, got {_json_type(x)}")
    seen: dict[str, int] = {}
    for i, nm in enumerate(x):
        if type(nm) is not str or not nm:
            raise FormatError(f"{where}[{i}]: a state name must be a non-empty string")
        if nm in seen:
            raise FormatError(f"{where}[{i}]: duplicate state name {nm!r} (also {where}[{seen[nm]}])")
        seen[nm] = i
    return tuple(x)


def _sparse_transition(entries: Any, *, n_states: int, t_actions: tuple[int, ...], b_actions: int
                       ) -> tuple[np.ndarray, np.ndarray, Any]:
    key = "transition.sparse"
    if type(entries) is not list:
        raise FormatError(f"{key}: expected a list of entries [s, a_1, ..., a_T, b, s', p], got "
                          f"{_json_type(entries)}")
    width = len(t_actions) + 4
    if not (set(map(type, entries)) <= {list} and set(map(len, entries)) <= {width}):
        k, e = next((k, e) for k, e in enumerate(entries) if type(e) is not list or len(e) != width)
        got = f"{len(e)} items" if type(e) is list else _json_type(e)
        raise FormatError(f"{key}[{k}]: expected [s, a_1, ..., a_T, b, s', p] ({width} items), "
                              f"got {got}")
    dims = np.array([n_states, *t_actions, b_actions, n_states], dtype=np.int64)
    n = len(entries)
    flat_idx = [v for e in entries for v in e[:-1]]
    if not set(map(type, flat_idx)) <= {int}:
        pos = next(i for i, v in enumerate(flat_idx) if type(v) is not int)
        k, p = divmod(pos, width - 1)
        raise FormatError(f"{key}[{k}][{p}]: expected an integer index, got {_json_type(flat_idx[pos])}")
    try:
        idx = np.array(flat_idx, dtype=np.int64).reshape(n, width - 1)
    except OverflowError:
        idx = np.array([min(max(v, -1), 2**62) for v in flat_idx], dtype=np.int64).reshape(n, width - 1)
    bad = (idx < 0) | (idx >= dims[None, :])
    if bad.any():
        k, p = (int(i) for i in np.argwhere(bad)[0])
        raise FormatError(f"{key}[{k}][{p}]: index {entries[k][p]!r} is not in [0, {int(dims[p])})")
    rows = (np.ravel_multi_index(tuple(idx[:, i] for i in range(width - 2)),
                                 (n_states, *t_actions, b_actions)) if n else np.zeros(0, np.int64))
    cols = idx[:, -1] if n else np.zeros(0, np.int64)
    pair = np.asarray(rows, dtype=np.int64) * n_states + cols
    order = np.argsort(pair, kind="stable")
    dup = np.flatnonzero(np.diff(pair[order]) == 0)
    if dup.size:
        first, second = int(order[dup[0]]), int(order[dup[0] + 1])
        k0, k1 = min(first, second), max(first, second)
        raise FormatError(f"{key}[{k1}]: duplicate entry for {entries[k1][:-1]} "
                          f"(also {key}[{k0}])")
    values, exact = _numbers([e[-1] for e in entries], lambda k: f"{key}[{k}][{width - 1}]")
    for k, v in enumerate(values):
        if not 0 <= v <= 1:
            raise GameValidationError(f"{key}[{k}][{width - 1}]: probability {entries[k][-1]!r} is "
                                      f"outside [0, 1]")
    vals: Any = values if exact else np.asarray(values, dtype=np.float64)
    return np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64), vals


def game_from_json(obj: Any) -> TeamGame:
    """Build a game from a decoded ``teamgames.game/1`` object.

    Parameters
    ----------
    obj
        The JSON object (as decoded by :func:`loads_json`).

    Returns
    -------
    TeamGame
        Exact when every number in ``obj`` is exact (JSON integers and number strings).

    Raises
    ------
    FormatError
        If the object is malformed: wrong format tag, unknown or missing keys, wrong types or
        shapes, bad number strings.  The message names the key and the index.
    GameValidationError
        If the data violate the model (a probability outside [0, 1], a row summing above 1, a
        discount outside [0, 1), an initial distribution not summing to 1, ...).
    ResourceLimitError
        If the declared sizes are too large to hold in memory.
    """
    if type(obj) is not dict:
        raise FormatError(f"game: expected a JSON object, got {_json_type(obj)}")
    _check_format(obj, GAME_FORMAT)  # first: a file of another format is named as such
    _check_keys(obj, required=_GAME_REQUIRED, optional=_GAME_OPTIONAL, what="teamgames.game/1 object",
                prefix="")
    name = obj.get("name", "game")
    if type(name) is not str:
        raise FormatError(f"name: expected a string, got {_json_type(name)}")
    t_actions = _team_actions(obj["team_actions"], "team_actions")
    b_actions = _count(obj["adversary_actions"], "adversary_actions")
    states = _state_names(obj["states"], "states")
    n_states = len(states)
    n_rows = n_states * math.prod(t_actions) * b_actions
    if n_rows > MAX_JOINT_ROWS:
        raise ResourceLimitError(f"team_actions, adversary_actions, states: {n_rows} (state, joint "
                                 f"action) rows exceed the limit of {MAX_JOINT_ROWS}")
    dense_shape = (n_states, *t_actions, b_actions, n_states)
    if type(obj["transition"]) is list and math.prod(dense_shape) > MAX_DENSE_ENTRIES:
        raise ResourceLimitError(f"transition: a dense array of shape {list(dense_shape)} is too large; "
                                 f"use the sparse form")
    discount = _number(obj["discount"], "discount")

    initial: Any = states[0]
    if "initial" in obj:
        init = obj["initial"]
        if type(init) is str:
            if init not in states:
                raise GameValidationError(f"initial: unknown state {init!r}")
            initial = init
        elif type(init) is list:
            if len(init) != n_states:
                raise FormatError(f"initial: expected {n_states} probabilities, one per state, got "
                                  f"{len(init)}")
            initial, _ = _numbers(init, lambda i: f"initial[{i}]")
        else:
            raise FormatError(f"initial: expected a state name or a list of {n_states} probabilities, "
                              f"got {_json_type(init)}")

    members = [f"action of member {i + 1}" for i in range(len(t_actions))]
    reward = _dense(obj["reward"], (n_states, *t_actions, b_actions),
                    ["state", *members, "adversary action"], "reward")

    trans = obj["transition"]
    transition: Any
    if type(trans) is dict:
        if set(trans) != {"sparse"}:
            extra = sorted(set(trans) - {"sparse"})
            raise FormatError(f"transition.{extra[0] if extra else 'sparse'}: a sparse transition is "
                              f"{{\"sparse\": [[s, a_1, ..., a_T, b, s', p], ...]}}"
                              + (" (unknown key)" if extra else " (missing)"))
        transition = _sparse_transition(trans["sparse"], n_states=n_states, t_actions=t_actions,
                                        b_actions=b_actions)
    elif type(trans) is list:
        transition = _dense(trans, dense_shape, ["state", *members, "adversary action", "next state"],
                            "transition")
    else:
        raise FormatError(f"transition: expected a nested list or {{\"sparse\": [...]}}, got "
                          f"{_json_type(trans)}")
    return TeamGame.from_arrays(reward=reward, transition=transition, discount=discount,
                                initial=initial, states=states, name=name)


def game_to_json(game: TeamGame, *, transition_form: str = "auto") -> dict[str, Any]:
    """The ``teamgames.game/1`` object of a game.

    Parameters
    ----------
    game
        The game.
    transition_form
        ``"dense"``, ``"sparse"``, or ``"auto"``: dense when ``S * J * B * S`` is at most
        :data:`DENSE_WRITE_LIMIT`, else sparse.

    Returns
    -------
    dict
        A JSON-ready object.  An exact game is written with JSON integers and ``"p/q"`` strings, a
        float game with JSON floats (``repr`` precision: reading them back is bit-exact).
    """
    if transition_form not in ("auto", "dense", "sparse"):
        raise ValueError(f"transition_form: {transition_form!r} is not 'auto', 'dense' or 'sparse'")
    S, t, B = game.n_states, game.team_actions, game.adversary_actions
    dense_shape = (S, *t, B, S)
    n_dense = math.prod(dense_shape)
    form = transition_form
    if form == "auto":
        form = "dense" if n_dense <= DENSE_WRITE_LIMIT else "sparse"
    if form == "dense" and n_dense > MAX_DENSE_ENTRIES:
        raise ResourceLimitError(f"transition: a dense array of shape {list(dense_shape)} is too large")
    ex = game.exact
    rows: np.ndarray
    cols: np.ndarray
    vals: list[Any]
    if ex is not None:
        acc: dict[tuple[int, int], Fraction] = {}
        for r, c, v in zip(ex.transition_rows.tolist(), ex.transition_cols.tolist(), ex.transition_values, strict=False):
            acc[(r, c)] = acc.get((r, c), Fraction(0)) + v
        keys = sorted(k for k, v in acc.items() if v != 0)
        rows = np.array([k[0] for k in keys], dtype=np.int64)
        cols = np.array([k[1] for k in keys], dtype=np.int64)
        vals = [_to_json_number(acc[k]) for k in keys]
        reward = _json_list(ex.reward.reshape(S, *t, B))
        discount: Any = _to_json_number(ex.discount)
        p0: list[Any] = [_to_json_number(x) for x in ex.initial]
    else:
        coo = game.transition_matrix.tocoo()
        order = np.lexsort((coo.col, coo.row))
        rows = np.asarray(coo.row, dtype=np.int64)[order]
        cols = np.asarray(coo.col, dtype=np.int64)[order]
        vals = np.asarray(coo.data, dtype=np.float64)[order].tolist()
        reward = game.reward_tensor().tolist()
        discount = float(game.discount)
        p0 = game.initial.tolist()
    transition: Any
    if form == "dense":
        zero: Any = 0 if ex is not None else 0.0
        dense = np.full((S * game.n_joint * B, S), zero, dtype=object)
        for r, c, v in zip(rows.tolist(), cols.tolist(), vals, strict=False):
            dense[r, c] = v
        transition = dense.reshape(dense_shape).tolist()
    else:
        index = np.unravel_index(rows, (S, *t, B)) if rows.size else tuple(
            np.zeros(0, np.int64) for _ in range(len(t) + 2))
        cells = np.column_stack([*index, cols]).astype(np.int64).tolist() if rows.size else []
        transition = {"sparse": [[*c, v] for c, v in zip(cells, vals, strict=False)]}
    ones = [i for i, x in enumerate(p0) if x != 0]
    initial: Any = game.states[ones[0]] if len(ones) == 1 and p0[ones[0]] == 1 else p0
    return {
        "format": GAME_FORMAT,
        "name": game.name,
        "discount": discount,
        "team_actions": list(t),
        "adversary_actions": B,
        "states": list(game.states),
        "initial": initial,
        "reward": reward,
        "transition": transition,
    }


def _dump_rows(items: list[Any], indent: str) -> str:
    if not items:
        return "[]"
    inner = f",\n{indent}  ".join(json.dumps(x, separators=(",", ":"), allow_nan=False) for x in items)
    return f"[\n{indent}  {inner}\n{indent}]"


def dumps_game(obj: dict[str, Any]) -> str:
    """Serialize a game (or policy) object: one key per line, one state or sparse entry per line."""
    parts = []
    for k, v in obj.items():
        if k == "transition" and isinstance(v, dict) and set(v) == {"sparse"}:
            # entries are flat lists of numbers and strings "p/q": no "],[" inside one entry
            flat = json.dumps(v["sparse"], separators=(",", ":"), allow_nan=False)
            text = '{"sparse": ' + (flat if not v["sparse"] else
                                    "[\n    " + flat[1:-1].replace("],[", "],\n    [") + "\n  ]") + "}"
        elif isinstance(v, list) and v and isinstance(v[0], list):
            text = _dump_rows(v, "  ")
        elif isinstance(v, dict) and v and all(isinstance(x, list) for x in v.values()):
            inner = ",\n    ".join(f"{json.dumps(sk)}: {json.dumps(sv, separators=(',', ':'), allow_nan=False)}"
                                   for sk, sv in v.items())
            text = "{\n    " + inner + "\n  }"
        else:
            text = json.dumps(v, allow_nan=False)
        parts.append(f"  {json.dumps(k)}: {text}")
    return "{\n" + ",\n".join(parts) + "\n}\n"


def _write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write a file atomically (a temporary file in the same directory, then a rename)."""
    target = Path(path)
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "Is a directory", str(target))
    if not target.parent.is_dir():
        raise FileNotFoundError(errno.ENOENT, "No such directory", str(target.parent))
    tmp = target.parent / f".{target.name}.{os.getpid()}.tmp"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def save_game(game: TeamGame, path: str | os.PathLike[str], *, transition_form: str = "auto") -> None:
    """Write a game to a ``teamgames.game/1`` file, atomically.

    Parameters
    ----------
    game
        The game.
    path
        The file to write (replaced if it exists; its directory must exist).
    transition_form
        ``"auto"``, ``"dense"`` or ``"sparse"`` (see :func:`game_to_json`).

    Examples
    --------
    >>> import tempfile, pathlib, teamgames as tg
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "chain.json"
    >>> save_game(tg.chain(2, 3, 2, "9/10"), path)
    >>> load_game(path).exact.discount
    Fraction(9, 10)
    """
    _write_text(path, dumps_game(game_to_json(game, transition_form=transition_form)))


def _with_path(exc: Exception, path: str | os.PathLike[str]) -> Exception:
    return type(exc)(f"{os.fspath(path)}: {exc}")


def load_game(path: str | os.PathLike[str]) -> TeamGame:
    """Read a ``teamgames.game/1`` file.

    Raises
    ------
    FormatError, GameValidationError, ResourceLimitError
        As :func:`read_json_file` and :func:`game_from_json`; the message starts with the path.
    OSError
        If the file cannot be read.
    """
    obj = read_json_file(path, what="game")
    try:
        return game_from_json(obj)
    except (GameValidationError, ResourceLimitError) as exc:
        raise _with_path(exc, path) from None


# ---------------------------------------------------------------------------- policies
def _per_state(x: Any, key: str, game: TeamGame | None) -> list[tuple[str, Any]]:
    """``[(state name, value)]`` in the game's state order (or the file's when no game is given)."""
    if type(x) is not dict or (not x and game is None):
        raise FormatError(f"{key}: expected an object keyed by state name, got "
                          f"{_json_type(x) if x != {} else 'an empty object'}")
    if game is None:
        return list(x.items())
    for nm in x:
        if nm not in game.states:
            raise PolicyValidationError(f"{key}[{nm!r}]: unknown state (the game's states are "
                                        f"{', '.join(game.states[:10])}{', ...' if game.n_states > 10 else ''})")
    for nm in game.states:
        if nm not in x:
            raise PolicyValidationError(f"{key}: state {nm!r} of the game is missing")
    return [(nm, x[nm]) for nm in game.states]


def _check_distribution(values: list[Any], exact: bool, where: str) -> None:
    for i, v in enumerate(values):
        if not 0 <= v <= 1:
            raise PolicyValidationError(f"{where}[{i}]: probability {v} is outside [0, 1]")
    total = sum(values)
    if exact:
        if total != 1:
            raise PolicyValidationError(f"{where}: probabilities sum to {total}, not 1")
    elif abs(total - 1) > FLOAT_SUM_TOL * max(1, len(values)):
        raise PolicyValidationError(f"{where}: probabilities sum to {total!r}, not 1")


def _policy_numbers(blocks: list[tuple[list[Any], Callable[[int], str]]]) -> tuple[list[list[Any]], bool]:
    """Convert several groups of leaves together: exact only if all of them are exact."""
    converted = [_numbers(leaves, where) for leaves, where in blocks]
    exact = all(e for _, e in converted)
    if exact:
        return [[Fraction(v) for v in vals] for vals, _ in converted], True
    return [[float(v) for v in vals] for vals, _ in converted], False


def policy_from_json(obj: Any, game: TeamGame | None = None, *, prefix: str = "") -> TeamPolicy:
    """Build a team policy from a decoded ``teamgames.policy/1`` (or ``teamgames.run/1``) object.

    Parameters
    ----------
    obj
        The JSON object.  A learning run object (format ``teamgames.run/1``) is accepted too: its
        policy is read from its key ``"policy"``.
    game
        If given, the policy is checked against it (state names, action counts) and its states are
        put in the game's order.
    prefix
        Prepended to key names in messages.

    Returns
    -------
    JointPolicy, ProductPolicy or SignalPolicy
        Exact when every probability is exact.

    Raises
    ------
    FormatError
        If the object is malformed (format tag, kind, keys, types, shapes).
    PolicyValidationError
        If a row is not a distribution, an action is out of range, or the policy does not fit
        ``game``.
    """
    if type(obj) is dict and obj.get("format") == RUN_FORMAT:
        if "policy" not in obj:
            raise FormatError(f"{prefix}policy: missing (a {RUN_FORMAT} object carries its team "
                              f"policy under 'policy')")
        return policy_from_json(obj["policy"], game, prefix=f"{prefix}policy.")
    if type(obj) is not dict:
        raise FormatError(f"{prefix or 'policy'}: expected a JSON object, got {_json_type(obj)}")
    _check_format(obj, POLICY_FORMAT, prefix)
    kind = obj.get("kind")
    if kind not in _POLICY_KEYS:
        raise FormatError(f"{prefix}kind: {kind!r} is not one of 'joint', 'product', 'signal'")
    _check_keys(obj, required=_POLICY_KEYS[kind], optional=_POLICY_OPTIONAL,
                what=f"{kind} policy", prefix=prefix)
    if "name" in obj and type(obj["name"]) is not str:
        raise FormatError(f"{prefix}name: expected a string, got {_json_type(obj['name'])}")
    t_actions = _team_actions(obj["team_actions"], f"{prefix}team_actions")
    if game is not None and t_actions != game.team_actions:
        raise PolicyValidationError(f"{prefix}team_actions: {list(t_actions)} does not match the game's "
                                    f"{list(game.team_actions)}")
    n_joint = math.prod(t_actions)
    if kind == "signal":
        return _signal_from_json(obj, game, t_actions, prefix)
    key = f"{prefix}probabilities"
    items = _per_state(obj["probabilities"], key, game)
    blocks: list[tuple[list[Any], Callable[[int], str]]] = []
    if kind == "joint":
        if n_joint > MAX_JOINT_ROWS:
            raise ResourceLimitError(f"{prefix}team_actions: {n_joint} joint actions are too many")
        axes = [f"action of member {i + 1}" for i in range(len(t_actions))]
        for nm, x in items:
            where = f"{key}[{nm!r}]"
            leaves = _flatten(x, t_actions, axes, where)
            blocks.append((leaves, _where_nested(where, t_actions)))
        values, exact = _policy_numbers(blocks)
        for (nm, _), vals in zip(items, values, strict=False):
            _check_distribution(vals, exact, f"{key}[{nm!r}]")
        probs = _array([v for vals in values for v in vals], exact, (len(items), n_joint))
        pol: TeamPolicy = JointPolicy.from_array(probs, t_actions)
    else:
        for nm, x in items:
            where = f"{key}[{nm!r}]"
            if type(x) is not list or len(x) != len(t_actions):
                got = f"{len(x)} entries" if type(x) is list else _json_type(x)
                raise FormatError(f"{where}: expected {len(t_actions)} lists, one per member, got {got}")
            for i, (m, row) in enumerate(zip(t_actions, x, strict=False)):
                w = f"{where}[{i}]"
                leaves = _flatten(row, (m,), [f"action of member {i + 1}"], w)
                blocks.append((leaves, _where_nested(w, (m,))))
        values, exact = _policy_numbers(blocks)
        n_members = len(t_actions)
        marginals: list[np.ndarray] = []
        for i, m in enumerate(t_actions):
            member_rows = values[i::n_members]
            for (nm, _), vals in zip(items, member_rows, strict=False):
                _check_distribution(vals, exact, f"{key}[{nm!r}][{i}]")
            marginals.append(_array([v for r in member_rows for v in r], exact, (len(items), m)))
        pol = ProductPolicy.from_arrays(marginals)
    if game is not None:
        pol.check_fits(game)
    return pol


def _signal_from_json(obj: dict[str, Any], game: TeamGame | None, t_actions: tuple[int, ...],
                      prefix: str) -> SignalPolicy:
    lkey = f"{prefix}level_probabilities"
    levels = obj["level_probabilities"]
    if type(levels) is not list or not levels:
        raise FormatError(f"{lkey}: expected a non-empty list of probabilities, got "
                          f"{_json_type(levels) if levels != [] else 'an empty list'}")
    (w,), exact = _policy_numbers([(levels, lambda k: f"{lkey}[{k}]")])
    _check_distribution(w, exact, lkey)
    akey = f"{prefix}actions"
    items = _per_state(obj["actions"], akey, game)
    K, T = len(w), len(t_actions)
    acts = np.zeros((len(items), K, T), dtype=np.int64)
    for s, (nm, x) in enumerate(items):
        where = f"{akey}[{nm!r}]"
        if type(x) is not list or len(x) != K:
            got = f"{len(x)} entries" if type(x) is list else _json_type(x)
            raise FormatError(f"{where}: expected {K} lists, one per signal level, got {got}")
        for k, row in enumerate(x):
            if type(row) is not list or len(row) != T:
                got = f"{len(row)} entries" if type(row) is list else _json_type(row)
                raise FormatError(f"{where}[{k}]: expected {T} actions, one per member, got {got}")
            for i, a in enumerate(row):
                if type(a) is not int:
                    raise FormatError(f"{where}[{k}][{i}]: expected an integer action, got {_json_type(a)}")
                if not 0 <= a < t_actions[i]:
                    raise PolicyValidationError(f"{where}[{k}][{i}]: action {a} is not in "
                                                f"[0, {t_actions[i]})")
                acts[s, k, i] = a
    probs = _array(w, exact, (K,))
    pol = SignalPolicy.from_arrays(probs, acts, t_actions)
    if game is not None:
        pol.check_fits(game)
    return pol


def _state_names_for(policy: TeamPolicy, game: TeamGame | None) -> tuple[str, ...]:
    if game is None:
        return tuple(f"S{i + 1}" for i in range(policy.n_states))
    policy.check_fits(game)
    return game.states


def policy_to_json(policy: TeamPolicy, game: TeamGame | None = None) -> dict[str, Any]:
    """The ``teamgames.policy/1`` object of a team policy.

    Parameters
    ----------
    policy
        A joint, product or signal policy.
    game
        Its game: names the states (and is checked to fit).  Without it the states are named
        ``S1 .. S|S|``.

    Returns
    -------
    dict
        Exact probabilities are written as JSON integers and ``"p/q"`` strings, float ones as floats.
    """
    states = _state_names_for(policy, game)
    out: dict[str, Any] = {"format": POLICY_FORMAT, "kind": policy.kind,
                           "team_actions": [int(m) for m in policy.team_actions]}
    t = tuple(int(m) for m in policy.team_actions)
    if isinstance(policy, JointPolicy):
        arr = policy.exact_probs if policy.exact_probs is not None else policy.probs
        out["probabilities"] = {nm: _json_list(np.asarray(arr[s]).reshape(t)) for s, nm in enumerate(states)}
    elif isinstance(policy, ProductPolicy):
        margs = policy.exact_marginals if policy.exact_marginals is not None else policy.marginals
        out["probabilities"] = {nm: [_json_list(np.asarray(m[s])) for m in margs]
                                for s, nm in enumerate(states)}
    elif isinstance(policy, SignalPolicy):
        w = policy.exact_level_probs if policy.exact_level_probs is not None else policy.level_probs
        out["level_probabilities"] = _json_list(np.asarray(w))
        out["actions"] = {nm: policy.actions[s].tolist() for s, nm in enumerate(states)}
    else:
        raise PolicyValidationError(f"policy: cannot write a {type(policy).__name__}")
    return out


def save_policy(policy: TeamPolicy, path: str | os.PathLike[str], game: TeamGame | None = None) -> None:
    """Write a team policy to a ``teamgames.policy/1`` file, atomically.

    Parameters
    ----------
    policy
        A joint, product or signal policy.
    path
        The file to write.
    game
        The policy's game: names the states (see :func:`policy_to_json`).

    Examples
    --------
    >>> import tempfile, pathlib, teamgames as tg
    >>> g = tg.prop1(2, 3, "1/2")
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "uniform.json"
    >>> save_policy(tg.uniform_product_policy(g), path, g)
    >>> load_policy(path, g).joint(exact=True)[0].tolist()
    [Fraction(1, 4), Fraction(1, 4), Fraction(1, 4), Fraction(1, 4)]
    """
    _write_text(path, dumps_game(policy_to_json(policy, game)))


def load_policy(path: str | os.PathLike[str], game: TeamGame | None = None) -> TeamPolicy:
    """Read a ``teamgames.policy/1`` file, or the policy of a ``teamgames.run/1`` file.

    Parameters
    ----------
    path
        The file.
    game
        If given, the policy is validated against it (state names, action counts).

    Raises
    ------
    FormatError, PolicyValidationError, ResourceLimitError
        As :func:`read_json_file` and :func:`policy_from_json`; the message starts with the path.
    """
    obj = read_json_file(path, what="policy")
    try:
        return policy_from_json(obj, game)
    except (GameValidationError, PolicyValidationError, ResourceLimitError) as exc:
        raise _with_path(exc, path) from None
