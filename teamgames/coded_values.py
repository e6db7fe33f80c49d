"""Arrays given by their distinct values: an integer code per entry and a table of the values.

A game imported from elsewhere has millions of reward and transition entries but few distinct
numbers (goofspiel with 4 cards in random order: 1.66 million rewards, five distinct values).
:class:`CodedValues` holds such an array as ``codes`` (integers, in the array's shape) and
``table`` (the values): entry ``k`` is ``table[codes[k]]``.

:meth:`teamgames.game.TeamGame.from_arrays` accepts it wherever it takes an array of numbers
(``reward``, the values of a ``(rows, cols, values)`` transition, ``initial``), and the converters of
:mod:`teamgames.game_data` read each *used* table value once instead of each entry.  The result is
defined to be that of the array ``table[codes]`` entry by entry: the same float and exact arrays,
the same checks and the same error (naming the first entry, in C order, that holds a bad value);
an unused table value is never read.  Only the codes are checked here: integers, each an index of
the table.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from .errors import GameValidationError

__all__ = ["CodedValues"]


class CodedValues:
    """The array ``table[codes]``, kept as its codes and its table of values.

    Parameters
    ----------
    codes
        Integer array-like, of the array's shape; every code indexes ``table``.
    table
        The values (any numbers :meth:`teamgames.game.TeamGame.from_arrays` accepts), usually
        distinct.

    Examples
    --------
    >>> from fractions import Fraction
    >>> v = CodedValues([[0, 1], [1, 1]], [Fraction(1, 3), 2])
    >>> v.shape, v.decode().tolist()
    ((2, 2), [[Fraction(1, 3), 2], [2, 2]])
    """

    __slots__ = ("codes", "table")

    def __init__(self, codes: Any, table: Sequence[Any]) -> None:
        c = np.asarray(codes)
        # an empty list gives a float array: no entry, so no code to refuse
        self.codes: NDArray[Any] = c.astype(np.int64) if c.size == 0 else c
        self.table: tuple[Any, ...] = tuple(table)

    @property
    def shape(self) -> tuple[int, ...]:
        """The array's shape (that of the codes)."""
        return tuple(int(d) for d in self.codes.shape)

    def __len__(self) -> int:
        """The length of the array's first axis, as for a NumPy array."""
        if self.codes.ndim == 0:
            raise TypeError("len() of a 0-d CodedValues")
        return int(self.codes.shape[0])

    def __repr__(self) -> str:
        return f"CodedValues(shape={list(self.shape)}, {len(self.table)} values)"

    def check(self, field_name: str) -> None:
        """Refuse codes that are not integers or not indices of the table, naming the field (and
        the first bad entry's index)."""
        c = self.codes
        if not np.issubdtype(c.dtype, np.integer):
            raise GameValidationError(f"{field_name}: codes must be integers, got dtype {c.dtype}")
        if c.size == 0:
            return
        bad = (c < 0) | (c >= len(self.table))
        if bad.any():
            idx = [int(i) for i in np.argwhere(bad)[0]] if c.ndim else []
            raise GameValidationError(f"{field_name}{idx}: code {int(c[tuple(idx)])} is not an index "
                                      f"of the table of {len(self.table)} values")

    def used(self) -> NDArray[np.bool_]:
        """Whether each table value is held by some entry."""
        flat = self.codes.reshape(-1).astype(np.intp, copy=False)
        return np.bincount(flat, minlength=len(self.table)) > 0

    def counts(self) -> NDArray[np.int64]:
        """How many entries hold each table value."""
        flat = self.codes.reshape(-1).astype(np.intp, copy=False)
        return np.bincount(flat, minlength=len(self.table)).astype(np.int64)

    def first_index(self, code: int) -> list[int]:
        """The index (in C order) of the first entry holding ``code``."""
        k = int(np.flatnonzero(self.codes.reshape(-1) == code)[0])
        return [int(i) for i in np.unravel_index(k, self.codes.shape)]

    def decode(self, converted: Sequence[Any] | NDArray[Any] | None = None) -> NDArray[Any]:
        """The array ``table[codes]``, or ``converted[codes]`` for a table already converted
        (one value per table entry): an object array, or the dtype of ``converted``."""
        if converted is None:
            tab = np.empty(len(self.table), dtype=object)
            tab[:] = self.table
        elif isinstance(converted, np.ndarray):
            tab = converted
        else:
            tab = np.empty(len(converted), dtype=object)
            tab[:] = list(converted)
        return tab[self.codes]
