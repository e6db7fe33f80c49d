r"""Tree games in sweeps: their tasks (a ``teamgames.tree/1`` file, or an OpenSpiel game imported as
a tree) and their solves.

A tree task's solvers are the tree model's team values, each a certified interval in the row's
``<prefix>_value / _lower / _upper / _status`` columns:

* ``correlated`` -- TMECor, the ex-ante correlated value (:func:`teamgames.tree.correlated.solve_correlated`),
  columns ``cor_*``;
* ``communication`` -- TMECom, the team as one player who knows what every member knows
  (:func:`teamgames.tree.communication.solve_communication`), columns ``com_*``;
* ``decentralized`` -- TME, members playing independent behavioral strategies
  (:func:`teamgames.tree.uncorrelated.solve_uncorrelated`; a team of one or two members), columns
  ``dec_*``: the tree's counterpart of the stochastic model's ``E_dec`` (no shared signal), so the
  row's ``ratio`` is ``TMECor / TME`` where both are positive.

Without its own ``solvers`` (or the configuration's), a tree task runs ``correlated`` and
``communication``; ``decentralized`` runs only when asked, and a team of three or more members is
refused for it by name, when the configuration is read.  The settings ``tol`` and ``time_limit``
apply (the time limit is opt-in wall clock for TMECor and TME; TMECom is one LP).  The task runs in
:func:`teamgames.sweep.tasks.run_task`, as every other.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

from ..errors import FormatError, TeamGamesError
from .spec import SweepTask, check_solvers, fmt_list

__all__ = ["TREE_SOLVERS", "TREE_DEFAULT_SOLVERS", "tree_file_task", "openspiel_tree_tasks", "build_tree",
           "solve_tree"]

#: Every solver a tree task accepts, and those it runs by default.
TREE_SOLVERS = ("correlated", "communication", "decentralized")
TREE_DEFAULT_SOLVERS = ("correlated", "communication")
#: The most team members the uncorrelated solver (TME) takes.
_TME_MAX_TEAM = 2


def tree_solvers(entry: Mapping[str, Any], where: str, base: Mapping[str, Any], n_team: int) -> list[str]:
    """A tree block's solvers: its own, else the configuration's, else :data:`TREE_DEFAULT_SOLVERS`.

    Raises
    ------
    FormatError
        ``decentralized`` (TME) for a team of more than two members.
    """
    if "solvers" in entry:
        out, at = list(check_solvers(entry["solvers"], f"{where}.solvers")), f"{where}.solvers"
    else:
        out, at = list(base["solvers"] or TREE_DEFAULT_SOLVERS), f"{where} (the top-level solvers)"
    if "decentralized" in out and n_team > _TME_MAX_TEAM:
        raise FormatError(f"{at}: solver 'decentralized' on a tree (TME) takes a team of 1 or 2 "
                          f"members, not {n_team}")
    return out


def _settings(base: Mapping[str, Any]) -> dict[str, Any]:
    return {"tol": base["tol"], "time_limit": base["time_limit"]}


def tree_file_task(entry: Mapping[str, Any], where: str, at: str, base: Mapping[str, Any], name: str,
                   path: Path) -> SweepTask:
    """The task of one ``teamgames.tree/1`` file of a ``game`` block, read and checked now.

    Raises
    ------
    FormatError
        If the file cannot be read or is not a valid tree (naming ``at``, the block's ``where`` and
        the file's index), or a solver does not apply.
    """
    from ..tree.format import load_tree

    try:
        tree = load_tree(path)
        data = path.read_bytes()
    except OSError as exc:
        raise FormatError(f"{at}: {name}: {exc.strerror or exc}") from None
    except TeamGamesError as exc:
        raise FormatError(f"{at}: {exc}") from None
    solvers = tree_solvers(entry, where, base, tree.n_team)
    return SweepTask(f"tree:{name}", "tree", {
        "game": name, "source": "file", "path": str(path.resolve()),
        "game_sha256": hashlib.sha256(data).hexdigest(), "solvers": solvers, **_settings(base)})


def openspiel_tree_tasks(entry: Mapping[str, Any], where: str, base: Mapping[str, Any],
                         specs: Sequence[str], team: list[int], adversary: int) -> Iterator[SweepTask]:
    """The tasks of an ``openspiel`` block with ``model = "tree"``, imported when each task runs
    (:func:`teamgames.openspiel_tree.import_openspiel_tree`)."""
    solvers = tree_solvers(entry, where, base, len(team))
    for spec in specs:
        yield SweepTask(f"openspiel:{spec}:team={fmt_list(team)}:adv={adversary}:model=tree", "tree", {
            "game": f"openspiel:{spec} team={fmt_list(team)} adversary={adversary} model=tree",
            "source": "openspiel", "spec": spec, "team": team, "adversary": adversary,
            "solvers": solvers, **_settings(base)})


def build_tree(p: Mapping[str, Any]) -> Any:
    """The task's tree; a file whose content changed since the sweep was configured is refused."""
    if p["source"] == "openspiel":
        from ..openspiel_tree import import_openspiel_tree

        return import_openspiel_tree(p["spec"], team=p["team"], adversary=p["adversary"],
                                     memory_limit=p.get("memory_limit"))
    from ..io import loads_json
    from ..tree.format import tree_from_json

    data = Path(p["path"]).read_bytes()
    if hashlib.sha256(data).hexdigest() != p["game_sha256"]:
        raise FormatError(f"{p['game']}: the tree file changed since the sweep was configured")
    return tree_from_json(loads_json(data.decode("utf-8-sig"), what=f"tree file {p['game']}"),
                          memory_limit=p.get("memory_limit"))


def solve_tree(tree: Any, solver: str, *, tol: float, time_limit: float | None) -> Any:
    """One tree solver's certified result (the names of :data:`TREE_SOLVERS`)."""
    if solver == "communication":
        from ..tree.communication import solve_communication

        return solve_communication(tree, tol=tol)
    if solver == "correlated":
        from ..tree.correlated import solve_correlated

        return solve_correlated(tree, tol=tol, time_limit=time_limit)
    from ..tree.uncorrelated import solve_uncorrelated

    return solve_uncorrelated(tree, tol=tol, time_limit=time_limit)
