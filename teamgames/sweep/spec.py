"""A sweep's task and its solvers: what the configuration (:mod:`teamgames.sweep.config`) builds
and the runners (:mod:`teamgames.sweep.tasks`, :mod:`teamgames.sweep.trees`) run."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from ..errors import FormatError, shorten_value

__all__ = ["SOLVERS", "STOCHASTIC_SOLVERS", "SweepTask", "check_solvers", "fmt_list"]

#: Solver names accepted in a configuration, with their column prefix (``communication``, TMECom,
#: applies to tree games only: :mod:`teamgames.sweep.trees`).
SOLVERS: dict[str, str] = {"correlated": "cor", "decentralized": "dec", "communication": "com"}

#: The solvers of a stochastic game's task, and its default.
STOCHASTIC_SOLVERS = ("correlated", "decentralized")


@dataclass(frozen=True)
class SweepTask:
    """One independent unit of a sweep.

    Attributes
    ----------
    task_id
        A readable, deterministic key made of the task's parameters (the CSV's primary key).
    kind
        ``"family"``, ``"random"``, ``"game"`` (a game file), ``"openspiel"`` (an imported game),
        ``"tree"`` (a game tree: :mod:`teamgames.sweep.trees`) or ``"verify"``.
    params
        The task's parameters (JSON-ready values), also copied into the CSV row.  A game task's
        ``path`` (where the file is on this machine) is the one parameter that does not identify
        the task: its ``game_sha256`` does.
    """

    task_id: str
    kind: str
    params: Mapping[str, Any] = field(default_factory=dict)


def check_solvers(value: Any, where: str) -> tuple[str, ...]:
    """A configuration's list of solver names (one name is a list of one), each known and given once.

    Raises
    ------
    FormatError
        Naming ``where`` and the index of an unknown or repeated name, or an empty list.
    """
    out = tuple(value) if isinstance(value, (list, tuple)) else (value,)
    for i, s in enumerate(out):
        if not isinstance(s, str) or s not in SOLVERS:
            raise FormatError(f"{where}[{i}]: unknown solver {shorten_value(repr(s))} (choose from {', '.join(SOLVERS)})")
        if s in out[:i]:
            raise FormatError(f"{where}[{i}]: solver {s!r} is given twice")
    if not out:
        raise FormatError(f"{where}: empty list")
    return out


def fmt_list(x: Any) -> str:
    """A list of action counts as ``2x3``, anything else as ``str``."""
    return "x".join(map(str, x)) if isinstance(x, list) else str(x)
