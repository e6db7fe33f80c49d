"""A sweep's CSV file: its identity header, strict reading, appending under a per-file lock, and
the final order.

The file starts with two header lines::

    # teamgames.sweep/4 sweep=<SHA-256 of the sweep's tasks>
    task_id,kind,family,game,m,...

The first names the sweep that owns the file (:func:`sweep_digest`); a different sweep is refused
rather than appending to it, and a file of an older format (``teamgames.sweep/2``, with timing
columns) is refused with that reason, never rewritten.  A file that is not recognisably a sweep
file is never modified: it is read and checked *before* anything is written, and only a recognised
sweep file has a partial last line (left by a kill) cut.  While a sweep appends, it holds an
exclusive ``flock`` on the CSV file itself, so two sweeps on one file (through a symlink or a hard
link too) cannot both run, and no lock file is left behind.

Every cell is a function of the configuration: rows are appended as tasks finish, and when the
sweep ends they are put in task order (:meth:`SweepFile.finish`, an atomic rename), so one sweep
gives the same bytes whatever ``-j``, the scheduling or the interruptions.  What a run measures is
kept apart, in the timings file (:mod:`teamgames.sweep.timings`).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

from ..errors import FormatError
from . import _files
from .config import MAX_CONFIG_INT, SOLVERS, SweepTask, bounded_fraction, fmt_list
from .timings import TIMING_COLUMNS, Timings, TimingsFile, read_timings

__all__ = ["SWEEP_COLUMNS", "FILE_FORMAT", "sweep_digest", "read_sweep", "sweep_timings", "SweepFile",
           "task_cells"]

#: The columns of a sweep's CSV file, in order.  Parameters that do not apply to a task are empty.
#: No column holds a measurement of the run (times, workers: :data:`~teamgames.sweep.timings.TIMING_COLUMNS`).
SWEEP_COLUMNS: tuple[str, ...] = (
    "task_id", "kind", "family", "game", "m", "n", "k", "gamma",
    "states", "team_actions", "adversary_actions", "successors", "seed", "claim",
    "tol", "time_limit",
    "cor_value", "cor_lower", "cor_upper", "cor_status",
    "dec_value", "dec_lower", "dec_upper", "dec_status",
    "com_value", "com_lower", "com_upper", "com_status",
    "ratio", "ratio_lower", "ratio_upper",
    "verify_status", "detail", "error",
)

#: The tag of the identity line.
FILE_FORMAT = "teamgames.sweep/4"

_IDENTITY = re.compile(r"# teamgames\.sweep/4 sweep=([0-9a-f]{64})")
#: The largest count a CSV cell may hold (sizes, seeds): what a configuration may give.
_MAX_COUNT = MAX_CONFIG_INT
_INTS = {"m", "n", "k", "states", "adversary_actions", "successors", "seed"}
_FLOATS = {"tol", "time_limit", "ratio", "ratio_lower", "ratio_upper"} | {
    f"{pre}_{c}" for pre in SOLVERS.values() for c in ("value", "lower", "upper")}


def sweep_digest(tasks: Iterable[SweepTask]) -> str:
    """The SHA-256 (hex) that identifies a sweep: every task's id, kind and parameters, in order.

    A game task's ``path`` is left out (the file's content is in ``game_sha256``), so a sweep keeps
    its identity when its directory moves; so is ``memory_limit`` (``sweep --memory-limit``), which
    decides whether a task may run, not its result.
    """
    h = hashlib.sha256()
    for t in tasks:
        params = {k: v for k, v in t.params.items()
                  if k != "memory_limit" and not (t.kind in ("game", "tree") and k == "path")}
        h.update(json.dumps([t.task_id, t.kind, params], sort_keys=True, default=str).encode())
        h.update(b"\n")
    return h.hexdigest()


def _header(digest: str) -> str:
    return f"# {FILE_FORMAT} sweep={digest}\n" + ",".join(SWEEP_COLUMNS) + "\n"


# ------------------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class _Parsed:
    digest: str
    records: list[list[str]]  # the complete rows, fields as text
    lines: list[str]  # the same rows' lines, with their newline
    complete: int  # bytes up to the end of the last complete line


_TAG = f"# {FILE_FORMAT} sweep=".encode()
#: Identity lines of earlier formats of the file, refused with their reason.
_OLD_TAGS = {b"# teamgames.sweep/2 sweep=": "teamgames.sweep/2, whose rows hold timing columns",
             b"# teamgames.sweep/3 sweep=": "teamgames.sweep/3, without the com_* columns"}


def _read_checked(path: Path) -> bytes:
    """The file's bytes, after a look at its first bytes: a file that does not start like a sweep
    file is refused without reading the rest (it may be large, or a device)."""
    with open(path, "rb") as fh:
        head = fh.read(len(_TAG))
        if not _TAG.startswith(head) or (len(head) == len(_TAG) and head != _TAG):
            for tag, what in _OLD_TAGS.items():
                if head.startswith(tag):
                    raise FormatError(
                        f"{path}: a sweep file of an older format ({what}); this version reads and "
                        f"writes {FILE_FORMAT}: run the sweep again to another file (this one is "
                        "left as it is)")
            raise FormatError(f"{path}: not a teamgames sweep file (its first line is not the header "
                              f"'# {FILE_FORMAT} sweep=...'); refusing to use it")
        return head + fh.read()


def _parse(data: bytes, label: str) -> _Parsed:
    """Check a sweep file's bytes; raise FormatError (naming the line) for anything else."""
    complete = data.rfind(b"\n") + 1
    body = data[:complete]
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = body.count(b"\n", 0, exc.start) + 1
        raise FormatError(f"{label}: line {line} is not UTF-8 text; not a sweep file") from None
    first, _, rest = text.partition("\n")
    match = _IDENTITY.fullmatch(first)
    if match is None:
        raise FormatError(f"{label}: not a teamgames sweep file (its first line is not the header "
                          f"'# {FILE_FORMAT} sweep=...'); refusing to use it")
    columns, _, rows = rest.partition("\n")
    if columns != ",".join(SWEEP_COLUMNS):
        raise FormatError(f"{label}: not a sweep file of this version (its column header differs "
                          "from the sweep columns)")
    lines = [ln + "\n" for ln in rows.split("\n")[:-1]]  # rows ends with a newline
    try:
        records = [next(csv.reader([ln])) if ln.strip() else [] for ln in lines]
    except csv.Error as exc:
        raise FormatError(f"{label}: not a valid CSV row ({exc})") from None
    for i, rec in enumerate(records):
        if rec and len(rec) != len(SWEEP_COLUMNS):
            raise FormatError(f"{label}: line {i + 3} has {len(rec)} fields, expected {len(SWEEP_COLUMNS)}")
    kept = [(r, ln, i + 3) for i, (r, ln) in enumerate(zip(records, lines, strict=True)) if r]
    first_line: dict[str, int] = {}
    for rec, _, number in kept:
        if rec[0] in first_line:
            raise FormatError(f"{label}: line {number} repeats task {_shown_id(rec[0])} (first on line "
                              f"{first_line[rec[0]]}): a sweep file holds one row per task")
        first_line[rec[0]] = number
    return _Parsed(match.group(1), [r for r, _, _ in kept], [ln for _, ln, _ in kept], complete)


def _shown_id(task_id: str) -> str:
    """A task id for a one-line message: printable, at most 80 characters."""
    from ..errors import printable

    text = printable(task_id)
    return f"'{text if len(text) <= 80 else text[:77] + '...'}'"


#: The columns that hold a task's parameters (after ``task_id``): they must be the task's own.
_PARAMETER_COLUMNS = SWEEP_COLUMNS[1:SWEEP_COLUMNS.index("cor_value")]


def task_cells(tasks: Iterable[SweepTask]) -> dict[str, dict[str, str]]:
    """Task id -> the cells its row must hold in the parameter columns (``kind`` and its params)."""
    out: dict[str, dict[str, str]] = {}
    for task in tasks:
        cells = {"kind": _cell(task.kind)}
        cells.update({c: _cell(task.params[c]) for c in _PARAMETER_COLUMNS if c in task.params})
        out[task.task_id] = cells
    return out


def _check_rows(parsed: _Parsed, label: str, expected: Mapping[str, Mapping[str, str]] | None) -> None:
    """Refuse a row whose task is not one of the sweep's, or whose parameters are another task's."""
    if expected is None:
        return
    index = {c: SWEEP_COLUMNS.index(c) for c in _PARAMETER_COLUMNS}
    for number, rec in enumerate(parsed.records, start=1):
        cells = expected.get(rec[0])
        if cells is None:
            raise FormatError(f"{label}: row {number}: task {_shown_id(rec[0])} is not a task of this "
                              "sweep; write this sweep to another file")
        for column, want in cells.items():
            if rec[index[column]] != want:
                raise FormatError(
                    f"{label}: row {number} (task {_shown_id(rec[0])}): column {column!r} holds "
                    f"{_shown_id(rec[index[column]])}, this sweep's task has {_shown_id(want)}")


def _value(column: str, text: str, where: str) -> Any:
    from ..io.numbers import parse_float, parse_integer

    if not text:
        return None
    at = f"{where}: column {column!r}"
    if column in _INTS:
        v = parse_integer(text, where=at, low=0)
        if v > _MAX_COUNT:
            raise FormatError(f"{at}: {v:.3e} is too large for a count")
        return v
    if column in _FLOATS:
        if text in ("inf", "-inf"):  # an infinite ratio, as written by the sweep
            return float(text)
        return parse_float(text, where=at)
    return text


def sweep_timings(path: str | os.PathLike[str]) -> Timings:
    """The timings of the sweep file ``path`` (:func:`teamgames.sweep.timings.read_timings`).

    Raises
    ------
    FormatError
        If ``path`` is not a sweep file.
    """
    p = Path(path)
    return read_timings(p, _parse(_read_checked(p), str(p)).digest)


def read_sweep(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Read a sweep CSV into dicts; numeric columns become numbers (empty cells None).

    A partial last line (from a killed run) is ignored.  Columns ``m, n, k, states,
    adversary_actions, successors, seed`` become ints and ``gamma`` a float (``"p/q"`` parsed
    exactly, then converted; the text is kept as ``gamma_text``).  The measurements of the run
    (:data:`~teamgames.sweep.timings.TIMING_COLUMNS`: ``seconds``, ``cor_seconds``, ``dec_seconds``,
    ``worker``) are joined from the timings file beside it, by task id; they are None where it has
    none (or is missing: :func:`sweep_timings` says why).

    Raises
    ------
    FormatError
        If the file is not a sweep file (identity line, column header, UTF-8, field counts), or a
        cell of a numeric column is not a number (named by line and column).
    """
    p = Path(path)
    parsed = _parse(_read_checked(p), str(p))
    timings = read_timings(p, parsed.digest).by_task
    rows: list[dict[str, Any]] = []
    for i, rec in enumerate(parsed.records):
        where = f"{p}: row {i + 1}"
        row: dict[str, Any] = {}
        for c, v in zip(SWEEP_COLUMNS, rec, strict=True):
            if c == "gamma":
                f = bounded_fraction(v, f"{where}: column 'gamma'") if v else None
                row[c] = None if f is None else float(f)
                row["gamma_text"] = v
            else:
                row[c] = _value(c, v, where)
        measured = timings.get(row["task_id"], {})
        row.update({c: measured.get(c) for c in TIMING_COLUMNS})
        rows.append(row)
    return rows


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf" if value < 0 else "")
    if isinstance(value, list):
        return fmt_list(value)
    if hasattr(value, "item"):  # numpy scalar
        return _cell(value.item())
    return " ".join(str(value).split())  # one physical line per row, whatever the text


def row_cells(task: SweepTask, result: Mapping[str, Any]) -> list[str]:
    """The CSV cells of a finished task: its parameters, then its results."""
    merged: dict[str, Any] = {"kind": task.kind}
    merged.update({k: v for k, v in task.params.items() if k in SWEEP_COLUMNS})
    merged.update(result)
    return [_cell(merged.get(c)) for c in SWEEP_COLUMNS]


# ------------------------------------------------------------------------------------- writing


def _check_digest(parsed: _Parsed, digest: str, label: str) -> None:
    if parsed.digest != digest:
        raise FormatError(f"{label}: written by a different sweep (sweep={parsed.digest[:12]}..., this "
                          f"one is {digest[:12]}...); write this sweep to another file")


def inspect(path: Path, digest: str, expected: Mapping[str, Mapping[str, str]] | None = None
            ) -> set[str]:
    """The ids already done in ``path`` (read only; nothing is written).

    ``expected`` (:func:`task_cells` of the sweep's tasks) makes a row of a task that is not the
    sweep's, or whose parameter cells are not its task's, refused too.

    Raises
    ------
    FormatError
        If ``path`` exists and is not a sweep file of this sweep, or a file that is not a sweep's
        timings file stands where its timings go.
    """
    st = _files.stat_regular(path)
    TimingsFile(path, digest).check()
    if st is None or st.st_size == 0:
        return set()
    data = _read_checked(path)
    if _header(digest).encode().startswith(data):  # a header cut by a kill
        return set()
    parsed = _parse(data, str(path))
    _check_digest(parsed, digest, str(path))
    _check_rows(parsed, str(path), expected)
    return {r[0] for r in parsed.records}


def _line(cells: list[str]) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue().encode("utf-8")


class SweepFile:
    """A sweep's CSV file, opened for appending under an exclusive lock on the file itself.

    Use as a context manager: ``with SweepFile(path, digest) as f: f.append(task, result)``, then
    ``f.finish(order)`` once every task is done.  The timings file is written alongside, under the
    same lock.
    """

    def __init__(self, path: Path, digest: str, *, retry_errors: bool = False,
                 expected: Mapping[str, Mapping[str, str]] | None = None) -> None:
        self.path = path
        self.digest = digest
        self.expected = expected  # task_cells of the sweep's tasks: every row must be one of them
        self.retry_errors = retry_errors
        self.done: set[str] = set()
        self._fd = -1
        self._held: list[int] = []  # every inode this sweep locked: held until it ends
        self.timings = TimingsFile(path, digest)

    def __enter__(self) -> "SweepFile":
        inspect(self.path, self.digest, self.expected)  # refuse a foreign file before creating anything
        self._fd = _files.lock(self.path)
        self._held.append(self._fd)
        try:
            self._prepare()
            self.timings.open()
        except BaseException:
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.timings.close()
        for fd in self._held:  # closing the descriptors releases the locks
            os.close(fd)
        self._held.clear()

    def _prepare(self) -> None:
        data = _files.read_all(self._fd)
        header = _header(self.digest).encode()
        if header.startswith(data):  # new, empty, or a header cut by a kill
            os.ftruncate(self._fd, 0)
            _files.write_all(self._fd, header)
            return
        parsed = _parse(data, str(self.path))
        _check_digest(parsed, self.digest, str(self.path))
        _check_rows(parsed, str(self.path), self.expected)
        if parsed.complete < len(data):  # a row cut by a kill: this is a sweep file, repair it
            os.ftruncate(self._fd, parsed.complete)
            os.fsync(self._fd)
        err = SWEEP_COLUMNS.index("error")
        if self.retry_errors and any(r[err] for r in parsed.records):
            kept = [ln for r, ln in zip(parsed.records, parsed.lines, strict=True) if not r[err]]
            self._replace(header + "".join(kept).encode())
            parsed = _parse(_files.read_all(self._fd), str(self.path))
        self.done = {r[0] for r in parsed.records}

    def _replace(self, data: bytes) -> None:
        """Rename a new file with ``data`` over the CSV; the old inode's lock is kept (another name,
        a hard link, may still lead to it)."""
        self._fd = _files.replace(self.path, data)
        self._held.append(self._fd)

    def append(self, task: SweepTask, result: Mapping[str, Any]) -> None:
        """Append one finished task: its row (flushed and ``fsync``-ed), then its timings."""
        _files.write_all(self._fd, _line(row_cells(task, result)))
        self.timings.append(task.task_id, result)

    def finish(self, order: Sequence[str]) -> None:
        """Put the rows (and the timings) in the order of the task ids ``order``.

        The file is rewritten only if its rows are out of that order, by an atomic rename (a kill
        leaves the rows in the old order or the new one, never a mix).
        """
        self.timings.finish(order)  # first: once the CSV is renamed, another sweep may take it
        data = _files.read_all(self._fd)
        parsed = _parse(data, str(self.path))
        rank = {t: i for i, t in enumerate(order)}
        ids = [r[0] for r in parsed.records]
        keyed = sorted(range(len(ids)), key=lambda i: (rank.get(ids[i], len(rank)), i))
        if keyed != list(range(len(ids))) or parsed.complete < len(data):
            self._replace(_header(self.digest).encode() + "".join(parsed.lines[i] for i in keyed).encode())


@contextlib.contextmanager
def exclusive(path: Path) -> Iterator[None]:
    """Hold the lock a sweep holds on ``path`` (as if a sweep were writing to it); for tests."""
    fd = _files.lock(path)
    try:
        yield
    finally:
        os.close(fd)
