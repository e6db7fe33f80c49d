"""One sweep task: build (or read) its game, run the configured solvers, or check a claim."""

from __future__ import annotations

import math
import os
import socket
import time
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from .config import SOLVERS, SweepTask

__all__ = ["run_task", "execute", "check_task_sizes"]


def _gamma_value(g: str | float) -> Any:
    return Fraction(g) if isinstance(g, str) else float(g)


def _load_game_file(p: Mapping[str, Any]) -> Any:
    """The task's game file, refused if its content is not the one the sweep was configured with."""
    import hashlib

    from ..errors import FormatError
    from ..io import game_from_json, loads_json

    data = Path(p["path"]).read_bytes()
    if hashlib.sha256(data).hexdigest() != p["game_sha256"]:
        raise FormatError(f"{p['game']}: the game file changed since the sweep was configured")
    return game_from_json(loads_json(data.decode("utf-8-sig"), what=f"game file {p['game']}"))


def _build_game(task: SweepTask) -> Any:
    from .. import families
    from ..family_registry import get_family

    p = task.params
    if task.kind == "game":
        return _load_game_file(p)
    if task.kind == "openspiel":
        from ..openspiel import from_openspiel

        return from_openspiel(p["spec"], team=p["team"], adversary=p["adversary"])
    limit = p.get("memory_limit")
    if task.kind == "family":
        fam = get_family(p["family"])
        return fam.build(fam.parameters_of(p), memory_limit=limit)
    return families.random_game(p["states"], p["team_actions"], p["adversary_actions"],
                                gamma=_gamma_value(p["gamma"]), successors=p["successors"], rng=p["seed"],
                                memory_limit=limit)


def check_task_sizes(tasks: Iterable[SweepTask]) -> None:
    """Refuse a sweep with a family or random task whose game is too large to build.

    Each game's size is known from its parameters (tasks without them, made by hand for another
    ``task_function``, are not checked); the memory building it needs is estimated as
    the builders do (the family's :attr:`~teamgames.family_registry.Family.size_check`,
    :func:`teamgames.families.check_random_game_size`) against the task's ``memory_limit``
    parameter (``sweep --memory-limit``; the default 4 GiB without it), before any task runs.

    Raises
    ------
    ResourceLimitError
        Naming the first such task, the estimate and the limit.
    """
    from .. import families
    from ..errors import ResourceLimitError
    from ..family_registry import FAMILIES

    for task in tasks:
        p = task.params
        try:
            if task.kind == "family" and p.get("family") in FAMILIES:
                fam = FAMILIES[p["family"]]
                given = fam.parameters_of(p)
                if all(k in given for k in (q.name for q in fam.parameters if q.required)):
                    fam.check_size(given, memory_limit=p.get("memory_limit"))
            elif task.kind == "random" and {"states", "team_actions", "adversary_actions"} <= p.keys():
                families.check_random_game_size(p["states"], p["team_actions"], p["adversary_actions"],
                                                successors=p.get("successors"),
                                                memory_limit=p.get("memory_limit"))
                _check_solve_size(p)
        except ResourceLimitError as exc:
            raise ResourceLimitError(f"task {task.task_id}: {exc}") from None


def _check_solve_size(p: Mapping[str, Any]) -> None:
    """Refuse a random task whose solve would pass the memory limit (:func:`memory.solve_bytes`)."""
    from ..decentralized.relaxations import VERTEX_GAME_LIMIT
    from ..memory import check_memory, solve_bytes

    team = tuple(int(m) for m in p["team_actions"])
    rows = int(p["states"]) * math.prod(team) * int(p["adversary_actions"])
    entries = rows * int(p.get("successors") or p["states"])
    decentralized = "decentralized" in p.get("solvers", ())
    check_memory(solve_bytes(rows=rows, entries=entries, team_actions=team,
                             adversary_actions=int(p["adversary_actions"]),
                             decentralized=decentralized, vertex_limit=VERTEX_GAME_LIMIT),
                 limit=p.get("memory_limit"), what="solve",
                 detail=f"{rows} rows, {len(team)} members{', decentralized' if decentralized else ''}")


def _solve(game: Any, solver: str, *, tol: float, time_limit: float | None) -> Any:
    if solver == "correlated":
        from ..correlated import solve_correlated

        return solve_correlated(game, tol=tol)
    from ..decentralized import solve_decentralized

    kwargs: dict[str, Any] = {"tol": tol}
    if time_limit is not None:
        kwargs["time_limit"] = time_limit
    return solve_decentralized(game, **kwargs)


def _ratio(cor: Any, dec: Any) -> tuple[float | None, float | None, float | None]:
    """``E_cor / E_dec`` and its certified interval (:func:`teamgames.results.ratio_interval`), or
    None each when the ratio is undefined (a bound is not positive)."""
    from ..results import ratio_interval

    ends = ratio_interval((cor.lower, cor.upper), (dec.lower, dec.upper))
    if ends is None:
        return None, None, None
    return cor.value / dec.value, ends[0], ends[1]


def _run_verify(params: Mapping[str, Any]) -> dict[str, Any]:
    from ..audit import verify_report

    g = params.get("gamma")
    rep = verify_report(params["claim"], m=params["m"], n=params["n"], k=params.get("k") or 3,
                        gamma=None if g is None else _gamma_value(g)).to_json()
    statuses = "; ".join(f"{c['claim']}={c['status']}" for c in rep["claims"])
    return {"cor_value": rep.get("e_cor"), "dec_value": rep.get("e_dec"), "ratio": rep.get("ratio"),
            "verify_status": "consistent" if rep["consistent"] else "inconsistent", "detail": statuses}


def run_task(task: SweepTask) -> dict[str, Any]:
    """Run one sweep task and return its result columns (see :data:`SWEEP_COLUMNS`).

    Family, random and game-file tasks build (or read) the game and call each configured solver
    (:func:`teamgames.correlated.solve_correlated`, :func:`teamgames.decentralized.solve_decentralized`),
    recording value, certified bounds, status and time (the times, ``cor_seconds`` and
    ``dec_seconds``, go to the timings file, not the results); with both solvers the row also holds the
    ratio ``E_cor / E_dec`` and its certified interval ``[cor_lower / dec_upper, cor_upper / dec_lower]``.
    Verify tasks run :func:`teamgames.audit.verify_report` and record whether the toolkit's numbers
    agree with its proofs (``verify_status``: ``consistent`` or ``inconsistent``), the values it
    computed, and every claim's status (``detail``).  Tree tasks (:mod:`teamgames.sweep.trees`)
    run the tree solvers the same way (``com_*`` for TMECom; the ratio is ``TMECor / TME``).
    """
    if task.kind == "verify":
        return _run_verify(task.params)
    p = task.params
    solve: Callable[..., Any] = _solve
    if task.kind == "tree":
        from .trees import build_tree, solve_tree

        game, solve = build_tree(p), solve_tree
    else:
        game = _build_game(task)
    out: dict[str, Any] = {}
    results = {}
    for solver in p["solvers"]:
        res = solve(game, solver, tol=p["tol"], time_limit=p["time_limit"])
        results[solver] = res
        pre = SOLVERS[solver]
        out.update({f"{pre}_value": res.value, f"{pre}_lower": res.lower, f"{pre}_upper": res.upper,
                    f"{pre}_status": res.status, f"{pre}_seconds": res.seconds})
    if "correlated" in results and "decentralized" in results:
        cor, dec = results["correlated"], results["decentralized"]
        out["ratio"], out["ratio_lower"], out["ratio_upper"] = _ratio(cor, dec)
    return out


def execute(task_function: Callable[[SweepTask], Mapping[str, Any]], task: SweepTask) -> dict[str, Any]:
    """Run a task in a worker, timing it and turning an exception into an ``error`` column.

    ``seconds`` and ``worker`` (``host:pid``) are measurements of the run, written to the timings
    file (:mod:`teamgames.sweep.timings`).
    """
    start = time.perf_counter()
    try:
        result = dict(task_function(task))
        error = ""
    except Exception as exc:  # noqa: BLE001 - a failed task is recorded, the sweep goes on
        result = {}
        error = f"{type(exc).__name__}: {exc}"
    result.update(task_id=task.task_id, error=error, seconds=time.perf_counter() - start,
                  worker=f"{socket.gethostname()}:{os.getpid()}")
    return result
