"""Parameter sweeps: grids of solves and verifications, run locally or on a Dask cluster, resumable.

A sweep is a list of independent :class:`SweepTask` objects expanded from a configuration (a JSON or
TOML file, see :func:`parse_sweep_config`):

* **family** tasks solve the paper's games (``chain``, ``prop1``) over a grid of ``(m, n, k, gamma)``;
* **random** tasks solve seeded random games (:func:`teamgames.families.random_game`) over sizes;
* **verify** tasks check claims of the paper's registry (:mod:`teamgames.verify`).

:func:`run_sweep` runs the pending tasks serially, on local processes (joblib) or on a Dask
distributed scheduler, and appends one CSV row per finished task (flushed and ``fsync``-ed, so a
killed sweep loses at most the row being written).  Every row is keyed by its task id; restarting
the same sweep on the same file skips the ids already present, repairs a partial last line left by
a kill, and therefore ends with exactly one row per task.

Examples
--------
>>> cfg = parse_sweep_config({"family": [{"family": "chain", "m": [2, 3], "n": 3, "k": 2,
...                                       "gamma": ["1/2", "9/10"]}]})
>>> [t.task_id for t in cfg.tasks]  # doctest: +NORMALIZE_WHITESPACE
['chain:m=2:n=3:k=2:gamma=1/2', 'chain:m=2:n=3:k=2:gamma=9/10',
 'chain:m=3:n=3:k=2:gamma=1/2', 'chain:m=3:n=3:k=2:gamma=9/10']
"""

from __future__ import annotations

import contextlib
import csv
import functools
import io
import itertools
import json
import math
import os
import socket
import statistics
import time
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

from .errors import FormatError

__all__ = [
    "SWEEP_COLUMNS",
    "SOLVERS",
    "SweepTask",
    "SweepConfig",
    "SweepReport",
    "parse_sweep_config",
    "load_sweep_config",
    "run_task",
    "run_sweep",
    "read_sweep",
    "summarize_sweep",
]

#: The columns of a sweep's CSV file, in order.  Parameters that do not apply to a task are empty.
SWEEP_COLUMNS: tuple[str, ...] = (
    "task_id", "kind", "family", "m", "n", "k", "gamma",
    "states", "team_actions", "adversary_actions", "successors", "seed", "claim",
    "tol", "time_limit",
    "cor_value", "cor_lower", "cor_upper", "cor_status", "cor_seconds",
    "dec_value", "dec_lower", "dec_upper", "dec_status", "dec_seconds",
    "ratio", "ratio_lower", "ratio_upper",
    "verify_status", "detail", "error", "seconds", "worker",
)

#: Solver names accepted in a configuration, with their column prefix.
SOLVERS: dict[str, str] = {"correlated": "cor", "decentralized": "dec"}

_FAMILIES = ("chain", "prop1")
_TOP_KEYS = {"format", "name", "solvers", "tol", "time_limit", "family", "random", "verify"}
_FAMILY_KEYS = {"family", "m", "n", "k", "gamma", "solvers"}
_RANDOM_KEYS = {"states", "team_actions", "members", "actions", "adversary_actions", "gamma",
                "successors", "seeds", "solvers"}
_VERIFY_KEYS = {"propositions", "m", "n", "k", "gamma"}


@dataclass(frozen=True)
class SweepTask:
    """One independent unit of a sweep.

    Attributes
    ----------
    task_id
        A readable, deterministic key made of the task's parameters (the CSV's primary key).
    kind
        ``"family"``, ``"random"`` or ``"verify"``.
    params
        The task's parameters (JSON-ready values), also copied into the CSV row.
    """

    task_id: str
    kind: str
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SweepConfig:
    """A parsed sweep configuration: its name, its settings and its expanded tasks."""

    name: str
    solvers: tuple[str, ...]
    tol: float
    time_limit: float | None
    tasks: tuple[SweepTask, ...]


@dataclass(frozen=True)
class SweepReport:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    output
        The CSV file.
    total
        Tasks in the sweep.
    skipped
        Tasks already present in the file when the run started (resumed).
    completed
        Tasks run and written by this call.
    errors
        Rows of this call whose ``error`` column is not empty.
    seconds
        Wall time of this call.
    backend
        ``"serial"``, ``"processes"`` or ``"dask"`` (``"none"`` when every task was already done).
    """

    output: Path
    total: int
    skipped: int
    completed: int
    errors: int
    seconds: float
    backend: str


# ----------------------------------------------------------------------------------- configuration


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, (list, tuple)) else [value]


def _check_keys(entry: Any, allowed: set[str], where: str) -> Mapping[str, Any]:
    if not isinstance(entry, Mapping):
        raise FormatError(f"{where}: expected a table/object, got {type(entry).__name__}")
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise FormatError(f"{where}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})")
    return entry


def _ints(value: Any, where: str, *, low: int) -> list[int]:
    out = []
    for i, v in enumerate(_as_list(value)):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise FormatError(f"{where}[{i}]: expected an integer >= {low}, got {v!r}")
        out.append(v)
    if not out:
        raise FormatError(f"{where}: empty list")
    return out


def _gammas(value: Any, where: str) -> list[str | float]:
    """Discounts: ``"p/q"`` strings stay exact (kept as canonical strings), numbers are floats."""
    out: list[str | float] = []
    for i, v in enumerate(_as_list(value)):
        if isinstance(v, str):
            try:
                f = Fraction(v.strip())
            except (ValueError, ZeroDivisionError):
                raise FormatError(f"{where}[{i}]: {v!r} is not a rational 'p/q'") from None
            g: str | float = f"{f.numerator}/{f.denominator}" if f.denominator != 1 else str(f.numerator)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            f = Fraction(v)
            g = float(v)
        else:
            raise FormatError(f"{where}[{i}]: expected a number or 'p/q', got {v!r}")
        if not (0 <= f < 1):
            raise FormatError(f"{where}[{i}]: discount {v!r} is outside [0, 1)")
        out.append(g)
    if not out:
        raise FormatError(f"{where}: empty list")
    return out


def _solvers(value: Any, where: str) -> tuple[str, ...]:
    out = tuple(_as_list(value))
    for i, s in enumerate(out):
        if s not in SOLVERS:
            raise FormatError(f"{where}[{i}]: unknown solver {s!r} (choose from {', '.join(SOLVERS)})")
    if not out:
        raise FormatError(f"{where}: empty list")
    return out


def _team_configs(entry: Mapping[str, Any], where: str) -> list[list[int]]:
    if "team_actions" in entry:
        if "members" in entry or "actions" in entry:
            raise FormatError(f"{where}: give team_actions or members/actions, not both")
        raw = entry["team_actions"]
        configs = raw if isinstance(raw, list) and raw and isinstance(raw[0], list) else [raw]
        return [_ints(c, f"{where}.team_actions[{i}]", low=1) for i, c in enumerate(configs)]
    if "members" not in entry or "actions" not in entry:
        raise FormatError(f"{where}: needs team_actions, or members and actions")
    return [[a] * t for t in _ints(entry["members"], f"{where}.members", low=1)
            for a in _ints(entry["actions"], f"{where}.actions", low=1)]


def _fmt(x: Any) -> str:
    return "x".join(map(str, x)) if isinstance(x, list) else str(x)


def _family_tasks(entry: Mapping[str, Any], where: str, base: Mapping[str, Any]) -> Iterator[SweepTask]:
    entry = _check_keys(entry, _FAMILY_KEYS, where)
    fam = entry.get("family", "chain")
    if fam not in _FAMILIES:
        raise FormatError(f"{where}.family: unknown family {fam!r} (choose from {', '.join(_FAMILIES)})")
    for key in ("m", "n"):
        if key not in entry:
            raise FormatError(f"{where}: missing key {key!r}")
    ms = _ints(entry["m"], f"{where}.m", low=1)
    ns = _ints(entry["n"], f"{where}.n", low=2)
    if fam == "prop1":
        if "k" in entry:
            raise FormatError(f"{where}.k: family 'prop1' has k = 2; use family 'chain' for other k")
        ks = [2]
    else:
        if "k" not in entry:
            raise FormatError(f"{where}: missing key 'k'")
        ks = _ints(entry["k"], f"{where}.k", low=1)
    gammas = _gammas(entry.get("gamma", "9/10"), f"{where}.gamma")
    solvers = _solvers(entry["solvers"], f"{where}.solvers") if "solvers" in entry else base["solvers"]
    for m, n, k, g in itertools.product(ms, ns, ks, gammas):
        tid = f"{fam}:m={m}:n={n}:k={k}:gamma={g}" if fam == "chain" else f"{fam}:m={m}:n={n}:gamma={g}"
        yield SweepTask(tid, "family", {"family": fam, "m": m, "n": n, "k": k, "gamma": g,
                                        "solvers": list(solvers), "tol": base["tol"],
                                        "time_limit": base["time_limit"]})


def _random_tasks(entry: Mapping[str, Any], where: str, base: Mapping[str, Any]) -> Iterator[SweepTask]:
    entry = _check_keys(entry, _RANDOM_KEYS, where)
    for key in ("states", "adversary_actions", "seeds"):
        if key not in entry:
            raise FormatError(f"{where}: missing key {key!r}")
    states = _ints(entry["states"], f"{where}.states", low=1)
    teams = _team_configs(entry, where)
    advs = _ints(entry["adversary_actions"], f"{where}.adversary_actions", low=1)
    gammas = _gammas(entry.get("gamma", 0.9), f"{where}.gamma")
    succ_raw = entry.get("successors")
    succs: list[int | None] = [None] if succ_raw is None else list(_ints(succ_raw, f"{where}.successors", low=1))
    seeds_raw = entry["seeds"]
    if isinstance(seeds_raw, int) and not isinstance(seeds_raw, bool):
        seeds = list(range(_ints(seeds_raw, f"{where}.seeds", low=1)[0]))
    else:
        seeds = _ints(seeds_raw, f"{where}.seeds", low=0)
    solvers = _solvers(entry["solvers"], f"{where}.solvers") if "solvers" in entry else base["solvers"]
    for s, t, b, g, succ, seed in itertools.product(states, teams, advs, gammas, succs, seeds):
        if succ is not None and succ > s:
            raise FormatError(f"{where}.successors: {succ} is more than states={s}")
        tid = (f"random:states={s}:team={_fmt(t)}:adv={b}:gamma={g}"
               + (f":succ={succ}" if succ is not None else "") + f":seed={seed}")
        yield SweepTask(tid, "random", {"states": s, "team_actions": t, "adversary_actions": b,
                                        "gamma": g, "successors": succ, "seed": seed,
                                        "solvers": list(solvers), "tol": base["tol"],
                                        "time_limit": base["time_limit"]})


def _verify_tasks(entry: Mapping[str, Any], where: str) -> Iterator[SweepTask]:
    entry = _check_keys(entry, _VERIFY_KEYS, where)
    from .verify import PROPOSITIONS

    props = entry.get("propositions", "all")
    props_list = list(PROPOSITIONS) if props == "all" else _as_list(props)
    for i, prop in enumerate(props_list):
        if prop not in PROPOSITIONS:
            raise FormatError(f"{where}.propositions[{i}]: unknown proposition {prop!r} "
                              f"(choose from {', '.join(PROPOSITIONS)}, or 'all')")
    ms = _ints(entry.get("m", 2), f"{where}.m", low=1)
    ns = _ints(entry.get("n", 3), f"{where}.n", low=2)
    ks = _ints(entry.get("k", 3), f"{where}.k", low=1)
    gammas: list[str | float | None] = [None] if "gamma" not in entry else list(_gammas(entry["gamma"], f"{where}.gamma"))
    seen: set[str] = set()
    for prop, m, n, k, g in itertools.product(props_list, ms, ns, ks, gammas):
        uses_k = prop in ("prop2", "prop3")
        tid = (f"verify:{prop}:m={m}:n={n}" + (f":k={k}" if uses_k else "")
               + (f":gamma={g}" if g is not None else ""))
        if tid in seen:  # k does not enter prop1 and pou
            continue
        seen.add(tid)
        yield SweepTask(tid, "verify", {"claim": prop, "m": m, "n": n, "k": k if uses_k else None,
                                        "gamma": g})


def parse_sweep_config(data: Mapping[str, Any], *, where: str = "config", default_name: str = "sweep") -> SweepConfig:
    """Validate a sweep configuration and expand it into tasks.

    The configuration is a mapping (the content of a JSON or TOML file)::

        name = "ratios"                        # optional
        solvers = ["correlated", "decentralized"]   # default: both
        tol = 1e-6                             # solver tolerance (default 1e-6)
        time_limit = 60                        # seconds per decentralized solve (default: none)

        [[family]]                             # chain or prop1 games, full grid of the lists
        family = "chain"
        m = [2, 3]
        n = [3, 4]
        k = [2, 3]
        gamma = ["1/2", "9/10"]                # "p/q" keeps the game exact

        [[random]]                             # seeded random games
        states = [2, 4]
        team_actions = [[2, 2], [3, 3]]        # or: members = [2, 3] and actions = [2, 3]
        adversary_actions = 2
        gamma = 0.9
        successors = 2                         # optional, sparse rows
        seeds = 10                             # 0..9, or an explicit list of seeds

        [[verify]]                             # the paper's claims (teamgames verify)
        propositions = ["prop1", "prop2"]      # or "all" (prop1, prop2, prop3, pou)
        m = 2
        n = [3, 4]
        k = 3                                  # prop2 and prop3 only
        gamma = "9/10"                         # optional: default, the symbolic statements

    Every scalar may be a list; a block expands to the product of its lists.

    Parameters
    ----------
    data
        The configuration.
    where
        Name used in error messages.
    default_name
        The sweep's name when the configuration has no ``name``.

    Returns
    -------
    SweepConfig

    Raises
    ------
    FormatError
        On an unknown key, a wrong type, a discount outside ``[0, 1)``, duplicate tasks or no task.
    """
    data = _check_keys(data, _TOP_KEYS, where)
    fmt = data.get("format", "teamgames.sweep/1")
    if fmt != "teamgames.sweep/1":
        raise FormatError(f"{where}.format: expected 'teamgames.sweep/1', got {fmt!r}")
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise FormatError(f"{where}.name: expected a string")
    solvers = _solvers(data.get("solvers", list(SOLVERS)), f"{where}.solvers")
    tol = data.get("tol", 1e-6)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol < 1):
        raise FormatError(f"{where}.tol: expected a number in (0, 1), got {tol!r}")
    tl = data.get("time_limit")
    if tl is not None and (isinstance(tl, bool) or not isinstance(tl, (int, float)) or tl <= 0):
        raise FormatError(f"{where}.time_limit: expected a positive number of seconds, got {tl!r}")
    base = {"solvers": solvers, "tol": float(tol), "time_limit": None if tl is None else float(tl)}
    tasks: list[SweepTask] = []
    for section, make in (("family", _family_tasks), ("random", _random_tasks)):
        for i, entry in enumerate(_as_list(data.get(section, []))):
            tasks.extend(make(entry, f"{where}.{section}[{i}]", base))
    for i, entry in enumerate(_as_list(data.get("verify", []))):
        tasks.extend(_verify_tasks(entry, f"{where}.verify[{i}]"))
    if not tasks:
        raise FormatError(f"{where}: no tasks (give at least one family, random or verify block)")
    seen: set[str] = set()
    for t in tasks:
        if t.task_id in seen:
            raise FormatError(f"{where}: task {t.task_id!r} appears twice")
        seen.add(t.task_id)
    return SweepConfig(name, solvers, float(tol), base["time_limit"], tuple(tasks))  # type: ignore[arg-type]


def load_sweep_config(path: str | os.PathLike[str]) -> SweepConfig:
    """Read a sweep configuration from a ``.json`` or ``.toml`` file (see :func:`parse_sweep_config`).

    Raises
    ------
    FormatError
        If the file is not valid JSON/TOML or the configuration is invalid.
    OSError
        If the file cannot be read.
    """
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    if p.suffix.lower() == ".toml":
        import tomllib

        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise FormatError(f"{p}: not valid TOML: {exc}") from None
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FormatError(f"{p}: not valid JSON: line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    return parse_sweep_config(data, where=p.name, default_name=p.stem)


# --------------------------------------------------------------------------------------- one task


def _gamma_value(g: str | float) -> Any:
    return Fraction(g) if isinstance(g, str) else float(g)


def _build_game(task: SweepTask) -> Any:
    from . import families

    p = task.params
    if task.kind == "family":
        return families.chain(p["m"], p["n"], p["k"], _gamma_value(p["gamma"]))
    return families.random_game(p["states"], p["team_actions"], p["adversary_actions"],
                                gamma=_gamma_value(p["gamma"]), successors=p["successors"], rng=p["seed"])


def _solve(game: Any, solver: str, *, tol: float, time_limit: float | None) -> Any:
    if solver == "correlated":
        from .correlated import solve_correlated

        return solve_correlated(game, tol=tol)
    from .decentralized import solve_decentralized

    kwargs: dict[str, Any] = {"tol": tol}
    if time_limit is not None:
        kwargs["time_limit"] = time_limit
    return solve_decentralized(game, **kwargs)


def _ratio(num: float, den: float) -> float | None:
    if den > 0:
        return num / den
    return math.inf if num > 0 else None


def _run_verify(params: Mapping[str, Any]) -> dict[str, Any]:
    from .verify import verify_report

    g = params.get("gamma")
    rep = verify_report(params["claim"], m=params["m"], n=params["n"], k=params.get("k") or 3,
                        gamma=None if g is None else _gamma_value(g))
    statuses = "; ".join(f"{c['claim']}={c['status']}" for c in rep["claims"])
    return {"cor_value": rep.get("e_cor"), "dec_value": rep.get("e_dec"), "ratio": rep.get("ratio"),
            "verify_status": "consistent" if rep["consistent"] else "inconsistent", "detail": statuses}


def run_task(task: SweepTask) -> dict[str, Any]:
    """Run one sweep task and return its result columns (see :data:`SWEEP_COLUMNS`).

    Family and random tasks build the game and call each configured solver
    (:func:`teamgames.correlated.solve_correlated`, :func:`teamgames.decentralized.solve_decentralized`),
    recording value, certified bounds, status and time; with both solvers the row also holds the
    ratio ``E_cor / E_dec`` and its certified interval ``[cor_lower / dec_upper, cor_upper / dec_lower]``.
    Verify tasks run :func:`teamgames.verify.verify_report` and record whether the toolkit's numbers
    agree with its proofs (``verify_status``: ``consistent`` or ``inconsistent``), the values it
    computed, and every claim's status (``detail``).
    """
    if task.kind == "verify":
        return _run_verify(task.params)
    p = task.params
    game = _build_game(task)
    out: dict[str, Any] = {}
    results = {}
    for solver in p["solvers"]:
        res = _solve(game, solver, tol=p["tol"], time_limit=p["time_limit"])
        results[solver] = res
        pre = SOLVERS[solver]
        out.update({f"{pre}_value": res.value, f"{pre}_lower": res.lower, f"{pre}_upper": res.upper,
                    f"{pre}_status": res.status, f"{pre}_seconds": res.seconds})
    if "correlated" in results and "decentralized" in results:
        cor, dec = results["correlated"], results["decentralized"]
        out["ratio"] = _ratio(cor.value, dec.value)
        out["ratio_lower"] = _ratio(cor.lower, dec.upper)
        out["ratio_upper"] = _ratio(cor.upper, dec.lower)
    return out


def _execute(task_function: Callable[[SweepTask], Mapping[str, Any]], task: SweepTask) -> dict[str, Any]:
    """Run a task in a worker, timing it and turning an exception into an ``error`` column."""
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


# ------------------------------------------------------------------------------------ the CSV file


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf" if value < 0 else "")
    if isinstance(value, list):
        return _fmt(value)
    if hasattr(value, "item"):  # numpy scalar
        return _cell(value.item())
    return " ".join(str(value).split())  # one physical line per row, whatever the text


def _row(task: SweepTask, result: Mapping[str, Any]) -> list[str]:
    merged: dict[str, Any] = {"kind": task.kind}
    merged.update({k: v for k, v in task.params.items() if k in SWEEP_COLUMNS})
    merged.update(result)
    return [_cell(merged.get(c)) for c in SWEEP_COLUMNS]


def _open_output(path: Path, *, retry_errors: bool = False) -> tuple[set[str], int]:
    """Prepare ``path`` for appending: header check, partial last line removed; return done ids.

    With ``retry_errors`` the rows whose ``error`` column is set are removed first (the file is
    rewritten to a temporary file, fsync-ed and renamed over the original, so a kill leaves either
    the old or the new file).
    """
    header = ",".join(SWEEP_COLUMNS)
    if not path.exists() or path.stat().st_size == 0:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", encoding="utf-8", newline="") as f:
            f.write(header + "\n")
            f.flush()
            os.fsync(f.fileno())
        return set(), 0
    with open(path, "rb+") as f:
        data = f.read()
        if not data.endswith(b"\n"):  # a kill in the middle of a row: drop the partial row
            cut = data.rfind(b"\n") + 1
            f.truncate(cut)
            data = data[:cut]
            f.flush()
            os.fsync(f.fileno())
    if not data:
        return _open_output(path)
    text = data.decode("utf-8")
    first = text.split("\n", 1)[0]
    if first != header:
        raise FormatError(f"{path}: not a sweep file of this version (its header differs from the sweep columns)")
    done: set[str] = set()
    err_col = SWEEP_COLUMNS.index("error")
    kept, dropped = [], 0
    for i, (rec, line) in enumerate(zip(csv.reader(io.StringIO(text)), text.splitlines(keepends=True),
                                        strict=False)):
        if i == 0 or not rec:
            continue
        if len(rec) != len(SWEEP_COLUMNS):
            raise FormatError(f"{path}: line {i + 1} has {len(rec)} fields, expected {len(SWEEP_COLUMNS)}")
        if retry_errors and rec[err_col]:
            dropped += 1
            continue
        kept.append(line)
        done.add(rec[0])
    if dropped:
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(header + "\n" + "".join(kept))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    return done, len(done)


def read_sweep(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Read a sweep CSV into dicts; numeric columns become floats (empty cells None).

    A partial last line (from a killed run) is ignored.  Columns ``m, n, k, states, adversary_actions,
    successors, seed`` become ints and ``gamma`` a float (``"p/q"`` parsed exactly, then converted).

    Raises
    ------
    FormatError
        If the file's header is not :data:`SWEEP_COLUMNS`.
    """
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None or tuple(header) != SWEEP_COLUMNS:
        raise FormatError(f"{p}: not a teamgames sweep file (unexpected header)")
    ints = {"m", "n", "k", "states", "adversary_actions", "successors", "seed"}
    floats = {"tol", "time_limit", "seconds", "ratio", "ratio_lower", "ratio_upper"} | {
        f"{pre}_{c}" for pre in SOLVERS.values() for c in ("value", "lower", "upper", "seconds")}
    rows: list[dict[str, Any]] = []
    for rec in reader:
        if len(rec) != len(SWEEP_COLUMNS):
            continue
        row: dict[str, Any] = {}
        for c, v in zip(SWEEP_COLUMNS, rec, strict=True):
            if c in ints:
                row[c] = int(v) if v else None
            elif c in floats:
                row[c] = float(v) if v else None
            elif c == "gamma":
                row[c] = float(Fraction(v)) if v else None
                row["gamma_text"] = v
            else:
                row[c] = v
        rows.append(row)
    return rows


# --------------------------------------------------------------------------------------- backends


def _serial(fn: Callable[[SweepTask], dict[str, Any]], tasks: Sequence[SweepTask]) -> Iterator[tuple[SweepTask, dict[str, Any]]]:
    for t in tasks:
        yield t, fn(t)


def _processes(fn: Callable[[SweepTask], dict[str, Any]], tasks: Sequence[SweepTask],
               n_jobs: int) -> Iterator[tuple[SweepTask, dict[str, Any]]]:
    from joblib import Parallel, delayed

    by_id = {t.task_id: t for t in tasks}
    par = Parallel(n_jobs=n_jobs, backend="loky", batch_size=1, return_as="generator_unordered")
    for result in par(delayed(fn)(t) for t in tasks):
        yield by_id[result["task_id"]], result


def _dask(fn: Callable[[SweepTask], dict[str, Any]], tasks: Sequence[SweepTask],
          scheduler: Any) -> Iterator[tuple[SweepTask, dict[str, Any]]]:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:  # pragma: no cover - depends on the installation
        raise FormatError("--scheduler needs Dask distributed: pip install 'teamgames[dask]'") from None
    own = isinstance(scheduler, str)
    client = Client(scheduler, timeout="30s") if own else scheduler
    try:
        by_id = {t.task_id: t for t in tasks}
        futures = client.map(fn, list(tasks), pure=False)
        for fut in as_completed(futures):
            result = fut.result()
            fut.release()
            yield by_id[result["task_id"]], result
    finally:
        if own:
            client.close()


def run_sweep(
    tasks: Iterable[SweepTask],
    output: str | os.PathLike[str],
    *,
    n_jobs: int = -1,
    scheduler: Any = None,
    task_function: Callable[[SweepTask], Mapping[str, Any]] = run_task,
    progress: Callable[[float, float | None, str], None] | None = None,
    retry_errors: bool = False,
) -> SweepReport:
    """Run the tasks not yet in ``output`` and append one CSV row per task as each finishes.

    Parameters
    ----------
    tasks
        The sweep's tasks (e.g. ``load_sweep_config(path).tasks``); ids must be unique.
    output
        The CSV file; created with its header if missing, else resumed.
    n_jobs
        Local worker processes (joblib's loky backend); ``1`` runs serially in this process,
        ``-1`` uses every core.  Ignored with ``scheduler``.
    scheduler
        A Dask distributed scheduler address (``"tcp://host:8786"``) or a ``dask.distributed.Client``;
        the tasks then run on that cluster.
    task_function
        Computes a task's result columns; :func:`run_task` by default.  Must be picklable for the
        process and Dask backends.
    progress
        Called as ``progress(done, pending, note)`` after each row (``done`` of the ``pending`` tasks
        of this call, so that a rate and a time left can be shown; the note gives the rate).
    retry_errors
        Remove the rows of failed tasks from ``output`` first, so that those tasks run again.

    Returns
    -------
    SweepReport

    Raises
    ------
    FormatError
        If ``output`` exists and is not a sweep file, or task ids repeat.

    Notes
    -----
    Rows are written by this process only, each followed by ``flush`` and ``fsync``, while it holds
    an exclusive lock on ``OUTPUT.lock`` (a second sweep on the same file is refused).  A kill can
    leave at most one partial line, which the next run removes before appending; tasks whose row is
    complete are never run again, so a restarted sweep ends with exactly one row per task.  A task
    that raises is recorded with its ``error`` column set and is not run again on resume unless
    ``retry_errors`` is set.
    """
    start = time.perf_counter()
    task_list = list(tasks)
    ids = [t.task_id for t in task_list]
    if len(set(ids)) != len(ids):
        raise FormatError("sweep: task ids repeat")
    path = Path(output)
    path.parent.mkdir(parents=True, exist_ok=True)
    with _exclusive(path):
        return _run_locked(task_list, path, n_jobs=n_jobs, scheduler=scheduler,
                           task_function=task_function, progress=progress, retry_errors=retry_errors,
                           start=start)


@contextlib.contextmanager
def _exclusive(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``OUTPUT.lock`` so that two sweeps never append to one file."""
    import fcntl

    with open(path.with_name(path.name + ".lock"), "a+") as lock:
        try:
            fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FormatError(f"{path}: another sweep is writing to this file") from None
        try:
            yield
        finally:
            fcntl.flock(lock.fileno(), fcntl.LOCK_UN)


def _run_locked(task_list: list[SweepTask], path: Path, *, n_jobs: int, scheduler: Any,
                task_function: Callable[[SweepTask], Mapping[str, Any]],
                progress: Callable[[float, float | None, str], None] | None, retry_errors: bool,
                start: float) -> SweepReport:
    done, _ = _open_output(path, retry_errors=retry_errors)
    pending = [t for t in task_list if t.task_id not in done]
    skipped = len(task_list) - len(pending)
    fn = functools.partial(_execute, task_function)
    if not pending:
        backend, results = "none", _serial(fn, pending)
    elif scheduler is not None:
        backend, results = "dask", _dask(fn, pending, scheduler)
    elif n_jobs == 1 or len(pending) <= 1:
        backend, results = "serial", _serial(fn, pending)
    else:
        backend, results = "processes", _processes(fn, pending, n_jobs)
    completed = errors = 0
    total = len(task_list)
    resumed = f", {skipped} done before" if skipped else ""
    if progress is not None:
        progress(0, len(pending), resumed)
    with open(path, "a", encoding="utf-8", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        for task, result in results:
            writer.writerow(_row(task, result))
            f.flush()
            os.fsync(f.fileno())
            completed += 1
            errors += bool(result.get("error"))
            if progress is not None:
                rate = completed / max(time.perf_counter() - start, 1e-9)
                progress(completed, len(pending), f"{rate:.2f} tasks/s{resumed}")
    return SweepReport(path, total, skipped, completed, errors, time.perf_counter() - start, backend)


# ---------------------------------------------------------------------------------------- summary


def _group(row: Mapping[str, Any]) -> str:
    if row["kind"] == "family":
        return f"{row['family']} m={row['m']} n={row['n']} k={row['k']}"
    if row["kind"] == "random":
        return (f"random S={row['states']} team={row['team_actions']} adv={row['adversary_actions']}"
                + (f" succ={row['successors']}" if row.get("successors") else ""))
    return f"verify {row['claim']} m={row['m']} n={row['n']}" + (f" k={row['k']}" if row.get("k") else "")


def summarize_sweep(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Group a sweep's rows (from :func:`read_sweep`) by game family and size.

    Returns
    -------
    list of dict
        One dict per group, in first-seen order, with ``group``, ``tasks``, ``errors``,
        ``ratio_min``, ``ratio_median``, ``ratio_max`` (over rows with a finite ratio; None if none),
        ``certified`` (rows whose solvers all reached ``optimal``), ``verified`` (verify rows whose
        numbers agree with the proofs) and ``mean_seconds``.
    """
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(_group(r), []).append(r)
    out = []
    for name, rs in groups.items():
        ratios = [r["ratio"] for r in rs if r.get("ratio") is not None and math.isfinite(r["ratio"])]
        secs = [r["seconds"] for r in rs if r.get("seconds") is not None]
        certified = sum(
            1 for r in rs if r["kind"] != "verify" and not r.get("error")
            and all(r.get(f"{p}_status") in ("", None, "optimal") for p in SOLVERS.values())
            and any(r.get(f"{p}_status") for p in SOLVERS.values()))
        out.append({
            "group": name,
            "tasks": len(rs),
            "errors": sum(1 for r in rs if r.get("error")),
            "ratio_min": min(ratios) if ratios else None,
            "ratio_median": statistics.median(ratios) if ratios else None,
            "ratio_max": max(ratios) if ratios else None,
            "certified": certified,
            "verified": sum(1 for r in rs if r["kind"] == "verify" and r.get("verify_status") == "consistent"),
            "mean_seconds": statistics.fmean(secs) if secs else None,
        })
    return out
