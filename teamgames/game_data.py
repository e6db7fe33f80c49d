"""Converting and validating a game's data: numbers, arrays, the transition in its accepted forms.

:meth:`teamgames.game.TeamGame.from_arrays` builds a game from these pieces: exact and float arrays
of the entries (every number string read by :func:`teamgames.io.numbers.parse_number`), the
transition's flat ``(rows, cols, values)`` in any of its accepted forms, the checks that every
probability lies in ``[0, 1]`` and every row sums to at most 1 (floats within
:data:`FLOAT_SUM_TOL`), and the renormalization of float rows inside that slack.
"""

from __future__ import annotations

import math
from fractions import Fraction
from numbers import Integral, Rational
from typing import Any, Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .coded_values import CodedValues
from .errors import GameValidationError
from .io.numbers import parse_number
from .io.sparse import parse_sparse_entries

__all__ = [
    "FLOAT_SUM_TOL",
    "to_fraction",
    "is_exact_scalar",
    "exact_array",
    "float_array",
    "check_prob_entries",
    "row_index",
    "first_exact_overflow",
    "parse_transition",
    "entry_count",
    "renormalize_rows",
    "state_names",
    "initial_distribution",
]

#: Rounding slack allowed when float probabilities of one row are summed (exact data get none).
FLOAT_SUM_TOL = 1e-9


def to_fraction(x: object, *, where: str) -> Fraction:
    """Convert an exact number (int, Fraction, ``"p/q"`` string) to a Fraction, or raise.

    Floats are converted exactly (``Fraction(0.1)`` is the binary value of ``0.1``).  Strings are
    read by the bounded parser :func:`teamgames.io.numbers.parse_number` (never evaluated; a bad
    string raises its :class:`~teamgames.errors.FormatError`, a GameValidationError).
    """
    if isinstance(x, bool):
        raise GameValidationError(f"{where}: expected a number, got a boolean")
    if isinstance(x, Fraction):
        return x
    if isinstance(x, Integral):
        return Fraction(int(x))
    if isinstance(x, Rational):
        return Fraction(int(x.numerator), int(x.denominator))
    if isinstance(x, (float, np.floating)):
        if not math.isfinite(float(x)):
            raise GameValidationError(f"{where}: {x!r} is not a finite number")
        return Fraction(float(x))
    if isinstance(x, str):
        return parse_number(x, where=where)
    raise GameValidationError(f"{where}: expected a number, got {type(x).__name__}")


def is_exact_scalar(x: object) -> bool:
    """Whether ``x`` is an exact number (Fraction, integer or number string), not a bool."""
    return isinstance(x, (Fraction, Integral, str)) and not isinstance(x, bool)


def exact_array(values: Any) -> NDArray[np.object_] | None:
    """An object array of Fractions if every entry of ``values`` is exact, else None (a
    :class:`~teamgames.coded_values.CodedValues`: each used table value converted once)."""
    if isinstance(values, CodedValues):
        table = _exact_table(values)
        return None if table is None else values.decode(table)
    if isinstance(values, np.ndarray) and values.dtype != object:
        if np.issubdtype(values.dtype, np.integer):
            # one Fraction per distinct value, shared by every entry holding it
            distinct, where = np.unique(values.reshape(-1), return_inverse=True)
            fractions = np.empty(distinct.size, dtype=object)
            fractions[:] = [Fraction(int(v)) for v in distinct]
            return fractions[where].reshape(values.shape)
        return None
    try:
        arr = np.array(values, dtype=object)
    except ValueError:
        return None
    flat = arr.reshape(-1)
    first, inverse = _by_identity(flat)
    objects = [flat[i] for i in first.tolist()]  # each object once (a game's zeros are shared)
    if not all(is_exact_scalar(x) for x in objects):
        return None
    conv = np.empty(len(objects), dtype=object)
    shared: dict[int, Fraction] = {}  # one Fraction per distinct small integer (zeros abound)
    for d, x in enumerate(objects):
        if type(x) is int and -256 <= x <= 256:
            f = shared.get(x)
            if f is None:
                f = shared[x] = Fraction(x)
            conv[d] = f
            continue
        try:
            conv[d] = to_fraction(x, where="value")
        except GameValidationError:
            return None  # not exact; _float_array reports the bad entry with its field and index
    return conv[inverse].reshape(arr.shape)


def _exact_table(values: CodedValues) -> NDArray[np.object_] | None:
    """The Fraction of each used table value (None where unused), or None if the codes are bad
    or a used value is not exact (:func:`float_array` then names the entry)."""
    try:
        values.check("value")
    except GameValidationError:
        return None
    table = np.empty(len(values.table), dtype=object)
    for d, (x, u) in enumerate(zip(values.table, values.used().tolist(), strict=True)):
        if u:
            if not is_exact_scalar(x):
                return None
            try:
                table[d] = to_fraction(x, where="value")
            except GameValidationError:
                return None
    return table


def _by_identity(flat: NDArray[np.object_]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``(first, inverse)``: the first position of each distinct object of ``flat`` (distinct by
    identity, in the order of their first occurrence) and each entry's rank among them.

    Converting each object once is what makes an array that shares its number objects (an import
    holds a few distinct Fractions in millions of entries) cheap; equal values held by different
    objects are simply converted twice."""
    if flat.size == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    ids = np.fromiter(map(id, flat), dtype=np.uint64, count=flat.size)
    _, first, inverse = np.unique(ids, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return first[order], rank[inverse.reshape(-1)]


def float_array(values: Any, *, field_name: str) -> NDArray[np.float64]:
    """``values`` as a finite float array; a bad entry is named by ``field_name`` and its index.

    A :class:`~teamgames.coded_values.CodedValues` is converted through its used table values,
    each once, with the result and the error of its array ``table[codes]``."""
    if isinstance(values, CodedValues):
        values.check(field_name)
        used = values.used().tolist()
        conv = _object_floats([x for x, u in zip(values.table, used, strict=True) if u],
                              values.first_index, field_name,
                              codes=[d for d, u in enumerate(used) if u])
        full = np.full(len(values.table), np.nan)
        full[np.asarray(used, dtype=bool)] = conv
        arr: Any = full[values.codes]
    elif isinstance(values, np.ndarray) and values.dtype != object:
        arr = values
    else:
        try:
            arr = np.array(values, dtype=object)
        except ValueError as exc:  # ragged nesting
            raise GameValidationError(f"{field_name}: nested lists are ragged ({exc})") from None
        if arr.dtype == object:
            flat = arr.reshape(-1)
            first, inverse = _by_identity(flat)
            positions = first.tolist()  # each distinct object once, in entry order
            shape = arr.shape

            def index_of(d: int) -> list[int]:
                return [int(j) for j in np.unravel_index(positions[d], shape)]

            conv = _object_floats([flat[i] for i in positions], index_of, field_name)
            arr = conv[inverse].reshape(arr.shape)
    try:
        out = np.asarray(arr, dtype=np.float64)
    except (TypeError, ValueError):
        raise GameValidationError(f"{field_name}: entries must be numbers") from None
    bad = ~np.isfinite(out)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise GameValidationError(f"{field_name}{list(idx)}: {float(out[idx])!r} is not a finite number")
    return out


def _object_floats(objects: Sequence[Any], index_of: Any, field_name: str, *,
                   codes: Sequence[int] | None = None) -> NDArray[np.float64]:
    """The float of each object, in order; a bad one raises naming the entry ``index_of(d)``
    (``d``: the object's position, or ``codes[position]`` for a table's used values, when the
    entry named is the first in C order holding a bad value, as an elementwise pass finds)."""
    conv = np.empty(len(objects), dtype=np.float64)
    failed: list[int] = []
    for d, x in enumerate(objects):
        if isinstance(x, (list, tuple, np.ndarray)):
            raise GameValidationError(f"{field_name}: nested lists are ragged")
        try:
            conv[d] = float(x) if isinstance(x, (float, np.floating)) else float(
                to_fraction(x, where=field_name))
        except (GameValidationError, OverflowError):
            if codes is None:
                _raise_float_error(x, index_of(d), field_name)
            failed.append(d)
    if failed and codes is not None:  # a table: the bad value of the first entry holding one
        _, d = min((index_of(codes[d]), d) for d in failed)
        _raise_float_error(objects[d], index_of(codes[d]), field_name)
    return conv


def _raise_float_error(x: Any, index: list[int], field_name: str) -> None:
    """Raise the error of converting ``x`` (which failed), naming the entry at ``index``."""
    where = f"{field_name}{index}"
    try:
        to_fraction(x, where=where)  # raises again, naming the entry's index, unless x overflowed
    except OverflowError:
        pass
    raise GameValidationError(f"{where}: entry {x!r} overflows a float") from None


def check_prob_entries(values: NDArray[np.float64], *, field_name: str,
                        index_of: Any = None) -> None:
    """Refuse an entry outside ``[0, 1]``, naming it (``index_of(k)`` maps a flat position to an index)."""
    bad = (values < 0) | (values > 1)
    if bad.any():
        k = int(np.argwhere(bad.reshape(-1))[0][0])
        idx = index_of(k) if index_of is not None else list(np.unravel_index(k, values.shape))
        raise GameValidationError(
            f"{field_name}{[int(i) for i in idx]}: probability {float(values.reshape(-1)[k])!r} is outside [0, 1]")


def entry_count(transition: Any, *, n_rows: int, n_states: int) -> int:
    """Stored transition entries a ``transition`` argument of :meth:`TeamGame.from_arrays` holds."""
    if sp.issparse(transition):
        return int(transition.nnz)
    if isinstance(transition, tuple) and len(transition) == 3:
        return len(transition[2])
    if isinstance(transition, dict):
        entries = transition.get("sparse")
        return len(entries) if isinstance(entries, (list, tuple)) else 0
    return n_rows * n_states


def renormalize_rows(P: sp.csr_array) -> int:
    """Rescale, in place, every row of ``P`` whose sum exceeds 1 so that its sum is at most 1.

    Only rows within the float slack reach here (rows further above 1 are refused before).  Each row
    is divided by its sum, then shrunk by one part in 2**52 until its float sum, computed as
    :attr:`teamgames.game.TeamGame.continue_probability` computes it, is at most 1.  Returns the number of rows.
    """
    counts = np.diff(P.indptr)
    sums = np.asarray(P.sum(axis=1)).reshape(-1)
    over = np.flatnonzero(sums > 1)
    if over.size:
        scale = np.ones_like(sums)
        scale[over] = 1 / sums[over]
        P.data *= np.repeat(scale, counts)
        for _ in range(8):  # one or two rounds: each shrinks a row by one part in 2**52
            sums = np.asarray(P.sum(axis=1)).reshape(-1)
            still = sums > 1
            if not still.any():
                break
            P.data *= np.repeat(np.where(still, 1 - 2.0**-52, 1.0), counts)
    return int(over.size)


def row_index(row: int, col: int | None, n_states: int, t_actions: tuple[int, ...],
               b_actions: int) -> list[int]:
    n_joint = math.prod(t_actions)
    s, rest = divmod(row, n_joint * b_actions)
    j, b = divmod(rest, b_actions)
    idx = [s, *[int(a) for a in np.unravel_index(j, t_actions)], b]
    if col is not None:
        idx.append(col)
    return idx

def first_exact_overflow(rows: NDArray[np.int64], vals: list[Fraction], n_rows: int) -> int | None:
    """The first flat row whose exact probabilities sum to more than 1, or None.

    When the values' common denominator ``L`` is small, the row sums are sums of the integers
    ``v L`` (exact in int64 while ``L`` times the longest row stays below ``2**62``)."""
    fast = _integer_row_sums(rows, vals)
    if fast is not None:
        over_rows, over = fast
        return int(over_rows[over][0]) if over.any() else None
    sums: dict[int, Fraction] = {}
    for r, v in zip(rows.tolist(), vals, strict=False):
        sums[r] = sums.get(r, Fraction(0)) + v
    for r in sorted(sums):
        if sums[r] > 1:
            return r
    return None


def _integer_row_sums(rows: NDArray[np.int64], vals: list[Fraction]
                      ) -> tuple[NDArray[np.int64], NDArray[np.bool_]] | None:
    """``(row ids, sum > 1)`` in increasing row order by integer arithmetic, or None when the
    values' common denominator is too large for int64."""
    if not vals:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool)
    flat = np.empty(len(vals), dtype=object)
    flat[:] = vals
    first, inverse = _by_identity(flat)
    distinct = [Fraction(flat[i]) for i in first.tolist()]
    den = math.lcm(*(v.denominator for v in distinct))
    longest = int(np.bincount(np.asarray(rows, dtype=np.int64)).max())
    top = max(abs(v.numerator) * (den // v.denominator) for v in distinct)
    if den.bit_length() + longest.bit_length() > 62 or top * longest >= 2**62:
        return None
    nums = np.array([v.numerator * (den // v.denominator) for v in distinct], dtype=np.int64)[inverse]
    order = np.argsort(rows, kind="stable")
    r_sorted = np.asarray(rows, dtype=np.int64)[order]
    starts = np.flatnonzero(np.r_[True, r_sorted[1:] != r_sorted[:-1]])
    sums = np.add.reduceat(nums[order], starts)
    return r_sorted[starts], sums > den

def parse_transition(transition: Any, *, n_states: int, t_actions: tuple[int, ...],
                      b_actions: int) -> tuple[NDArray[np.int64], NDArray[np.int64],
                                               NDArray[np.float64], list[Fraction] | None]:
    """``(rows, cols, float values, exact values or None)`` of a transition in any accepted form.

    The forms: a SciPy sparse matrix ``(S J B, S)``, a ``(rows, cols, values)`` triple, the file
    format's ``{"sparse": [[s, a_1, .., a_T, b, s', p], ..]}`` (read by
    :func:`teamgames.io.sparse.parse_sparse_entries`) or a dense array ``(S, m_1, .., m_T, B, S)``.
    The values of a triple may be a :class:`~teamgames.coded_values.CodedValues`.  When the values
    are exact, the entries whose exact value is 0 are left out (the exact data keep positive
    entries only, and the float matrix drops its zeros).
    """
    n_joint = math.prod(t_actions)
    n_rows = n_states * n_joint * b_actions
    if sp.issparse(transition):
        m = sp.coo_array(transition)
        if m.shape != (n_rows, n_states):
            raise GameValidationError(
                f"transition: sparse matrix shape {list(m.shape)} != [{n_rows}, {n_states}]")
        vals = float_array(m.data, field_name="transition")
        return (np.asarray(m.row, np.int64), np.asarray(m.col, np.int64), vals, None)
    if isinstance(transition, tuple) and len(transition) == 3:
        rows = np.asarray(transition[0], dtype=np.int64)
        cols = np.asarray(transition[1], dtype=np.int64)
        raw = transition[2]
        if rows.shape != cols.shape or rows.ndim != 1 or len(raw) != rows.shape[0]:
            raise GameValidationError("transition: (rows, cols, values) must be 1-D of one length")
        if rows.size and (rows.min() < 0 or rows.max() >= n_rows):
            raise GameValidationError("transition: a row index is out of range")
        if cols.size and (cols.min() < 0 or cols.max() >= n_states):
            raise GameValidationError("transition: a next-state index is out of range")
        vals = float_array(raw, field_name="transition")
        if vals.shape != rows.shape:
            raise GameValidationError("transition: (rows, cols, values) must be 1-D of one length")
        if isinstance(raw, CodedValues):  # the exact values, and their zeros, from the table
            table = _exact_table(raw)
            if table is None:
                return rows, cols, vals, None
            zero = np.array([v is not None and v == 0 for v in table.tolist()], dtype=bool)
            return _positive(rows, cols, vals, raw.decode(table).tolist(),
                             zero[raw.codes] if zero.any() else None)
        ex = exact_array(raw)
        if ex is None:
            return rows, cols, vals, None
        listed = ex.tolist()
        return _positive(rows, cols, vals, listed, np.array([v == 0 for v in listed], dtype=bool))
    if isinstance(transition, dict):
        if set(transition) != {"sparse"}:
            raise GameValidationError(
                f"transition: a sparse transition is {{'sparse': [...]}}, got keys {sorted(transition)}")
        rows, cols, vals = parse_sparse_entries(transition["sparse"], n_states=n_states,
                                                team_actions=t_actions, adversary_actions=b_actions)
        if isinstance(vals, list):
            fractions = [Fraction(v) for v in vals]
            return _positive(rows, cols, np.array([float(v) for v in vals], dtype=np.float64),
                             fractions, np.array([v == 0 for v in fractions], dtype=bool))
        return rows, cols, vals, None
    # dense (its size was checked by the caller)
    expected = (n_states, *t_actions, b_actions, n_states)
    dense = float_array(transition, field_name="transition")
    if dense.shape != expected:
        raise GameValidationError(
            f"transition: expected shape {list(expected)}, got {list(dense.shape)}")
    check_prob_entries(dense, field_name="transition")
    flat = dense.reshape(n_rows, n_states)
    rows, cols = np.nonzero(flat)
    vals = flat[rows, cols]
    ex_vals: list[Fraction] | None = None
    if isinstance(transition, np.ndarray) and np.issubdtype(transition.dtype, np.integer):
        # exact values of the nonzero entries only: no object array of the whole dense shape
        ex_vals = [Fraction(int(v)) for v in transition.reshape(n_rows, n_states)[rows, cols]]
    else:
        ex = exact_array(transition)
        if ex is not None:
            ex_vals = list(ex.reshape(n_rows, n_states)[rows, cols].tolist())
    return rows.astype(np.int64), cols.astype(np.int64), vals, ex_vals


def _positive(rows: NDArray[np.int64], cols: NDArray[np.int64], vals: NDArray[np.float64],
              ex_vals: list[Fraction], zero: NDArray[np.bool_] | None
              ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], list[Fraction]]:
    """The entries without those whose exact value is 0 (``zero``; None: none is), which the exact
    data do not keep; the float matrix drops them too, where they add nothing."""
    if zero is None or not zero.any():
        return rows, cols, vals, ex_vals
    keep = np.flatnonzero(~zero)
    return rows[keep], cols[keep], vals[keep], [ex_vals[k] for k in keep.tolist()]


def state_names(states: Sequence[str] | None, n_states: int) -> tuple[str, ...]:
    """The state names (default ``S1 .. S|S|``): ``n_states`` distinct non-empty strings."""
    if states is None:
        return tuple(f"S{i + 1}" for i in range(n_states))
    names = tuple(states)
    if len(names) != n_states:
        raise GameValidationError(f"states: {len(names)} names given for {n_states} states in reward")
    for i, nm in enumerate(names):
        if not isinstance(nm, str) or not nm:
            raise GameValidationError(f"states[{i}]: state names must be non-empty strings")
    if len(set(names)) != len(names):
        dup = next(nm for nm in names if names.count(nm) > 1)
        raise GameValidationError(f"states: duplicate state name {dup!r}")
    return names


def initial_distribution(initial: Any, names: tuple[str, ...]
                         ) -> tuple[NDArray[np.float64], tuple[Fraction, ...] | None]:
    """``(p0, exact p0 or None)`` of an initial state (index or name, default 0) or distribution."""
    n_states = len(names)
    init_exact: tuple[Fraction, ...] | None = None
    if initial is None:
        initial = 0
    if isinstance(initial, str):
        if initial not in names:
            raise GameValidationError(f"initial: unknown state {initial!r}")
        initial = names.index(initial)
    if isinstance(initial, Integral) and not isinstance(initial, bool):
        if not 0 <= int(initial) < n_states:
            raise GameValidationError(f"initial: state index {initial} is out of range")
        init_exact = tuple(Fraction(int(i == int(initial))) for i in range(n_states))
        return np.array([float(x) for x in init_exact]), init_exact
    p0 = float_array(initial, field_name="initial")
    if p0.shape != (n_states,):
        raise GameValidationError(f"initial: expected {n_states} probabilities, got shape {list(p0.shape)}")
    check_prob_entries(p0, field_name="initial")
    ie = exact_array(initial)
    if ie is not None:
        init_exact = tuple(ie.tolist())
        total = _exact_sum(initial, init_exact)
        if total != 1:
            raise GameValidationError(f"initial: probabilities sum to {total}, not 1")
    elif abs(p0.sum() - 1) > FLOAT_SUM_TOL:
        raise GameValidationError(f"initial: probabilities sum to {float(p0.sum())!r}, not 1")
    return p0, init_exact


def _exact_sum(values: Any, exact: Sequence[Fraction]) -> Fraction:
    """The sum of the exact entries; of a :class:`~teamgames.coded_values.CodedValues`, as the sum
    over its used table values of value times count (the same rational)."""
    if isinstance(values, CodedValues):
        table = _exact_table(values)
        if table is not None:
            counts = values.counts().tolist()
            return sum((table[d] * n for d, n in enumerate(counts) if n), Fraction(0))
    return sum(exact, Fraction(0))
