"""Sweep configurations: validate a ``teamgames.sweep/1`` mapping and expand it into tasks.

A configuration's blocks expand to the product of their lists.  The number of tasks is counted from
the lengths of the lists *before* any task is built, so a grid of ``200 x 200 x 200 x 100`` tasks or
``seeds = 1000000000`` is refused with its count in constant memory (:data:`MAX_TASKS`).
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

from ..errors import FormatError, shorten_value
from ..numerics import discount_problem
from ..options import DEFAULT_TOL
from .spec import SOLVERS, STOCHASTIC_SOLVERS, SweepTask, fmt_list
from .spec import check_solvers as _solvers

__all__ = [
    "SOLVERS",
    "STOCHASTIC_SOLVERS",
    "MAX_TASKS",
    "MAX_CONFIG_BYTES",
    "SweepTask",
    "SweepConfig",
    "parse_sweep_config",
    "load_sweep_config",
]

#: The most tasks one configuration may expand to (counted before any is built).
MAX_TASKS = 100_000

#: Configuration files larger than this are refused before they are parsed.
MAX_CONFIG_BYTES = 4 * 2**20

_TOP_KEYS = {"format", "name", "solvers", "tol", "time_limit", "family", "random", "verify", "game",
             "openspiel"}
_RANDOM_KEYS = {"states", "team_actions", "members", "actions", "adversary_actions", "gamma",
                "successors", "seeds", "solvers"}
_VERIFY_KEYS = {"propositions", "m", "n", "k", "gamma"}
_GAME_KEYS = {"file", "solvers"}
_OPENSPIEL_KEYS = {"spec", "team", "adversary", "solvers", "model"}
#: Longest OpenSpiel game string a sweep accepts.
MAX_SPEC_CHARS = 1000


@dataclass(frozen=True)
class SweepConfig:
    """A parsed sweep configuration: its name, its settings and its expanded tasks."""

    name: str
    solvers: tuple[str, ...]
    tol: float
    time_limit: float | None
    tasks: tuple[SweepTask, ...]


# ------------------------------------------------------------------------------------ the values


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, (list, tuple)) else [value]


def _check_keys(entry: Any, allowed: set[str], where: str, *, required: Sequence[str] = ()) -> Mapping[str, Any]:
    """``entry`` as a mapping with only ``allowed`` keys and every ``required`` one, or FormatError."""
    if not isinstance(entry, Mapping):
        raise FormatError(f"{where}: expected a table/object, got {type(entry).__name__}")
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise FormatError(f"{where}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})")
    for key in required:
        if key not in entry:
            raise FormatError(f"{where}: missing key {key!r}")
    return entry


#: The largest integer a configuration may give (sizes, seeds): what a sweep file's cell may hold.
MAX_CONFIG_INT = 10**18


def _ints(value: Any, where: str, *, low: int) -> list[int]:
    out = []
    for i, v in enumerate(_as_list(value)):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise FormatError(f"{where}[{i}]: expected an integer >= {low}, got {_short(v)}")
        if v > MAX_CONFIG_INT:  # its row could not be read back
            raise FormatError(f"{where}[{i}]: {_short(v)} is more than the limit of 10**18")
        out.append(v)
    if not out:
        raise FormatError(f"{where}: empty list")
    return out


def _short(v: Any) -> str:
    return shorten_value(repr(v))


def bounded_fraction(text: str, where: str) -> Fraction:
    """``Fraction`` of a bounded decimal or ``"p/q"`` (:func:`teamgames.io.numbers.parse_number`).

    Raises
    ------
    FormatError
        For anything else (``"abc"``, ``"1e-100000000"``, non-ASCII digits, ``"1/0"``, ...).
    """
    from ..io.numbers import parse_number

    return parse_number(text, where=where)


def _gammas(value: Any, where: str) -> list[str | float]:
    """Discounts: ``"p/q"`` strings stay exact (kept as canonical strings), numbers are floats."""
    out: list[str | float] = []
    for i, v in enumerate(_as_list(value)):
        if isinstance(v, str):
            f = bounded_fraction(v, f"{where}[{i}]")
            g: str | float = f"{f.numerator}/{f.denominator}" if f.denominator != 1 else str(f.numerator)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            if not math.isfinite(v):
                raise FormatError(f"{where}[{i}]: discount {v!r} is not a finite number")
            f = Fraction(v)
            g = float(v)
        else:
            raise FormatError(f"{where}[{i}]: expected a number or 'p/q', got {_short(v)}")
        problem = discount_problem(f, allow_one=False)  # the same reason as the game's
        if problem is not None:
            raise FormatError(f"{where}[{i}]: discount {_short(v)} {problem}")
        out.append(g)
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


class _Budget:
    """Counts the tasks of the blocks before they are built; refuses past :data:`MAX_TASKS`."""

    def __init__(self, where: str) -> None:
        self.where = where
        self.total = 0

    def take(self, block: str, *lengths: int) -> None:
        self.total += math.prod(lengths)
        if self.total > MAX_TASKS:
            raise FormatError(f"{block}: the sweep would have {self.total} tasks, more than the limit "
                              f"of {MAX_TASKS}; split it into several sweeps")


# ------------------------------------------------------------------------------------ the blocks


def _block_solvers(entry: Mapping[str, Any], where: str, base: Mapping[str, Any]) -> list[str]:
    """A stochastic block's solvers: its own, else the top level's, else both; TMECom refused."""
    if "solvers" in entry:
        out, at = list(_solvers(entry["solvers"], f"{where}.solvers")), f"{where}.solvers"
    else:
        out, at = list(base["solvers"] or STOCHASTIC_SOLVERS), f"{where} (the top-level solvers)"
    if "communication" in out:
        raise FormatError(f"{at}: solver 'communication' (TMECom) applies to tree games only")
    return out


def _family_tasks(entry: Mapping[str, Any], where: str, base: Mapping[str, Any],
                  budget: _Budget) -> Iterator[SweepTask]:
    from ..errors import GameValidationError
    from ..family_registry import FAMILIES, get_family

    fam_name = entry.get("family", "chain") if isinstance(entry, Mapping) else "chain"
    if not isinstance(fam_name, str) or fam_name not in FAMILIES:
        raise FormatError(f"{where}.family: unknown family {_short(fam_name)} "
                          f"(choose from {', '.join(FAMILIES)})")
    fam = get_family(fam_name)
    if fam_name == "prop1" and isinstance(entry, Mapping) and "k" in entry:
        raise FormatError(f"{where}.k: family 'prop1' has k = 2; use family 'chain' for other k")
    allowed = {"family", "solvers"} | {p.name for p in fam.parameters}
    entry = _check_keys(entry, allowed, where,
                        required=tuple(p.name for p in fam.parameters if p.required))
    if fam.takes("gamma") and "gamma" not in entry and fam.parameter("gamma").default is not None:
        entry = {**entry, "gamma": _default_discount(fam.parameter("gamma").default)}
    try:
        axes = fam.config_axes(entry, where)
    except GameValidationError as exc:
        raise FormatError(str(exc)) from None
    solvers = _block_solvers(entry, where, base)
    budget.take(where, *(len(v) for _, v in axes))
    for combo in itertools.product(*(v for _, v in axes)):
        params = dict(zip((n for n, _ in axes), combo, strict=True))
        try:
            fam.resolve(params)
        except GameValidationError as exc:
            raise FormatError(f"{where}: {exc}") from None
        yield SweepTask(fam.task_id(params), "family",
                        {"family": fam_name, **params, "solvers": solvers, "tol": base["tol"],
                         "time_limit": base["time_limit"]})


def _default_discount(value: Any) -> Any:
    """A family's default discount as a configuration would write it (``"9/10"``, or a float)."""
    return f"{value.numerator}/{value.denominator}" if isinstance(value, Fraction) else value


def _seeds(raw: Any, where: str) -> Sequence[int]:
    if isinstance(raw, int) and not isinstance(raw, bool):
        return range(_ints(raw, where, low=1)[0])  # a range: counted, never listed
    return _ints(raw, where, low=0)


def _random_tasks(entry: Mapping[str, Any], where: str, base: Mapping[str, Any],
                  budget: _Budget) -> Iterator[SweepTask]:
    entry = _check_keys(entry, _RANDOM_KEYS, where, required=("states", "adversary_actions", "seeds"))
    states = _ints(entry["states"], f"{where}.states", low=1)
    teams = _team_configs(entry, where)
    advs = _ints(entry["adversary_actions"], f"{where}.adversary_actions", low=1)
    gammas = _gammas(entry.get("gamma", 0.9), f"{where}.gamma")
    succ_raw = entry.get("successors")
    succs: list[int | None] = [None] if succ_raw is None else list(_ints(succ_raw, f"{where}.successors", low=1))
    for succ in succs:
        if succ is not None and succ > max(states):
            raise FormatError(f"{where}.successors: {succ} is more than states={max(states)}")
    seeds = _seeds(entry["seeds"], f"{where}.seeds")
    solvers = _block_solvers(entry, where, base)
    budget.take(where, len(states), len(teams), len(advs), len(gammas), len(succs), len(seeds))
    for s, t, b, g, succ, seed in itertools.product(states, teams, advs, gammas, succs, seeds):
        if succ is not None and succ > s:
            raise FormatError(f"{where}.successors: {succ} is more than states={s}")
        tid = (f"random:states={s}:team={fmt_list(t)}:adv={b}:gamma={g}"
               + (f":succ={succ}" if succ is not None else "") + f":seed={seed}")
        yield SweepTask(tid, "random", {"states": s, "team_actions": t, "adversary_actions": b,
                                        "gamma": g, "successors": succ, "seed": seed,
                                        "solvers": solvers, "tol": base["tol"],
                                        "time_limit": base["time_limit"]})


def _game_tasks(entry: Mapping[str, Any], where: str, base: Mapping[str, Any], budget: _Budget,
                base_dir: Path) -> Iterator[SweepTask]:
    from ..errors import TeamGamesError
    from ..io import load_game
    from ..tree.format import is_tree_file
    from .trees import tree_file_task

    entry = _check_keys(entry, _GAME_KEYS, where, required=("file",))
    files = _as_list(entry["file"])
    if not files:
        raise FormatError(f"{where}.file: empty list")
    budget.take(where, len(files))
    for i, name in enumerate(files):
        if not isinstance(name, str) or not name:
            raise FormatError(f"{where}.file[{i}]: expected a file name, got {_short(name)}")
        path = Path(name) if os.path.isabs(name) else base_dir / name
        if is_tree_file(path):
            yield tree_file_task(entry, where, f"{where}.file[{i}]", base, name, path)
            continue
        solvers = _block_solvers(entry, where, base)
        try:
            game = load_game(path)  # refuses a FIFO or a device before anything reads it
            data = path.read_bytes()
        except OSError as exc:
            raise FormatError(f"{where}.file[{i}]: {name}: {exc.strerror or exc}") from None
        except TeamGamesError as exc:
            raise FormatError(f"{where}.file[{i}]: {exc}") from None
        yield SweepTask(f"game:{name}", "game", {
            "game": name, "path": str(path.resolve()), "game_sha256": hashlib.sha256(data).hexdigest(),
            "states": game.n_states, "team_actions": list(game.team_actions),
            "adversary_actions": game.adversary_actions, "solvers": solvers, "tol": base["tol"],
            "time_limit": base["time_limit"]})


def _openspiel_tasks(entry: Mapping[str, Any], where: str, base: Mapping[str, Any],
                     budget: _Budget) -> Iterator[SweepTask]:
    """Games imported from OpenSpiel (:func:`teamgames.openspiel.from_openspiel`) when the task runs."""
    entry = _check_keys(entry, _OPENSPIEL_KEYS, where, required=("spec", "team", "adversary"))
    specs = _as_list(entry["spec"])
    if not specs:
        raise FormatError(f"{where}.spec: empty list")
    for i, spec in enumerate(specs):
        if not isinstance(spec, str) or not spec or len(spec) > MAX_SPEC_CHARS or not spec.isprintable():
            raise FormatError(f"{where}.spec[{i}]: expected an OpenSpiel game string of at most "
                              f"{MAX_SPEC_CHARS} printable characters, got {_short(spec)}")
    team = list(_ints(entry["team"], f"{where}.team", low=0))
    adversary = _ints(entry["adversary"], f"{where}.adversary", low=0)
    if len(adversary) != 1:
        raise FormatError(f"{where}.adversary: expected one player number")
    model = entry.get("model", "stochastic")
    if model not in ("stochastic", "tree"):
        raise FormatError(f"{where}.model: expected 'stochastic' or 'tree', got {_short(model)}")
    budget.take(where, len(specs))
    if model == "tree":
        from .trees import openspiel_tree_tasks

        yield from openspiel_tree_tasks(entry, where, base, specs, team, adversary[0])
        return
    solvers = _block_solvers(entry, where, base)
    for spec in specs:
        yield SweepTask(f"openspiel:{spec}:team={fmt_list(team)}:adv={adversary[0]}", "openspiel", {
            "game": f"openspiel:{spec} team={fmt_list(team)} adversary={adversary[0]}",
            "spec": spec, "team": team, "adversary": adversary[0], "solvers": solvers,
            "tol": base["tol"], "time_limit": base["time_limit"]})


def _verify_tasks(entry: Mapping[str, Any], where: str, budget: _Budget) -> Iterator[SweepTask]:
    entry = _check_keys(entry, _VERIFY_KEYS, where)
    from ..audit import PROPOSITIONS

    props = entry.get("propositions", "all")
    props_list = list(PROPOSITIONS) if props == "all" else _as_list(props)
    for i, prop in enumerate(props_list):
        if not isinstance(prop, str) or prop not in PROPOSITIONS:
            raise FormatError(f"{where}.propositions[{i}]: unknown proposition {_short(prop)} "
                              f"(choose from {', '.join(PROPOSITIONS)}, or 'all')")
    ms = _ints(entry.get("m", 2), f"{where}.m", low=1)
    ns = _ints(entry.get("n", 3), f"{where}.n", low=2)
    ks = _ints(entry.get("k", 3), f"{where}.k", low=1)
    gammas: list[str | float | None] = [None] if "gamma" not in entry else list(_gammas(entry["gamma"], f"{where}.gamma"))
    budget.take(where, len(props_list), len(ms), len(ns), len(ks), len(gammas))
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


def _positive_finite(value: Any, where: str, *, below: float | None = None) -> float:
    ok = (not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
          and value > 0 and (below is None or value < below))
    if not ok:
        need = f"a number in (0, {below:g})" if below is not None else "a positive finite number"
        raise FormatError(f"{where}: expected {need}, got {_short(value)}")
    return float(value)


def parse_sweep_config(data: Mapping[str, Any], *, where: str = "config", default_name: str = "sweep",
                       base_dir: str | os.PathLike[str] | None = None) -> SweepConfig:
    """Validate a sweep configuration and expand it into tasks.

    The configuration is a mapping (the content of a JSON or TOML file)::

        name = "ratios"                        # optional
        solvers = ["correlated", "decentralized"]   # default: both
        tol = 1e-8                             # solver tolerance (default: options.DEFAULT_TOL)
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

        [[game]]                               # teamgames.game/1 files
        file = ["games/a.json", "b.json"]      # relative to the configuration's directory

        [[openspiel]]                          # OpenSpiel games, imported when the task runs
        spec = ["goofspiel(players=3,num_cards=3,imp_info=False)"]
        team = [0, 1]
        adversary = 2
        model = "tree"                         # optional: the tree import (hidden information)

        [[verify]]                             # the paper's claims: see docs/reference/sweeps.md
        propositions = ["prop1", "prop2"]      # or "all" (prop1, prop2, prop3, pou)

    Every scalar may be a list; a block expands to the product of its lists.

    Parameters
    ----------
    data
        The configuration.
    where
        Name used in error messages.
    default_name
        The sweep's name when the configuration has no ``name``.
    base_dir
        The directory game files are relative to (default: the current directory).

    Returns
    -------
    SweepConfig

    Raises
    ------
    FormatError
        On an unknown key, a wrong type, a discount outside ``[0, 1)`` or not finite, an unreadable
        game file, duplicate tasks, no task, or more than :data:`MAX_TASKS` tasks.
    """
    data = _check_keys(data, _TOP_KEYS, where)
    fmt = data.get("format", "teamgames.sweep/1")
    if fmt != "teamgames.sweep/1":
        raise FormatError(f"{where}.format: expected 'teamgames.sweep/1', got {_short(fmt)}")
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise FormatError(f"{where}.name: expected a string")
    solvers = None if "solvers" not in data else _solvers(data["solvers"], f"{where}.solvers")
    tol = _positive_finite(data.get("tol", DEFAULT_TOL), f"{where}.tol", below=1.0)
    tl = data.get("time_limit")
    time_limit = None if tl is None else _positive_finite(tl, f"{where}.time_limit")
    base = {"solvers": solvers, "tol": tol, "time_limit": time_limit}
    budget = _Budget(where)
    directory = Path(base_dir) if base_dir is not None else Path(".")
    tasks: list[SweepTask] = []
    for section in ("family", "random", "game", "openspiel", "verify"):
        for i, entry in enumerate(_as_list(data.get(section, []))):
            at = f"{where}.{section}[{i}]"
            if section == "family":
                tasks.extend(_family_tasks(entry, at, base, budget))
            elif section == "random":
                tasks.extend(_random_tasks(entry, at, base, budget))
            elif section == "game":
                tasks.extend(_game_tasks(entry, at, base, budget, directory))
            elif section == "openspiel":
                tasks.extend(_openspiel_tasks(entry, at, base, budget))
            else:
                tasks.extend(_verify_tasks(entry, at, budget))
    if not tasks:
        raise FormatError(f"{where}: no tasks (give at least one family, random, game, openspiel or verify block)")
    seen: set[str] = set()
    for t in tasks:
        if t.task_id in seen:
            raise FormatError(f"{where}: task {t.task_id!r} appears twice")
        seen.add(t.task_id)
    return SweepConfig(name, solvers or STOCHASTIC_SOLVERS, tol, time_limit, tuple(tasks))


def _read_config_text(p: Path) -> str:
    from ..io import check_regular_file

    size = check_regular_file(p, label=str(p)).st_size  # a FIFO would block the reader forever
    if size > MAX_CONFIG_BYTES:
        raise FormatError(f"{p}: larger than the limit of {MAX_CONFIG_BYTES} bytes for a sweep configuration")
    with open(p, "rb") as fh:
        raw = fh.read(MAX_CONFIG_BYTES + 1)
    if len(raw) > MAX_CONFIG_BYTES:
        raise FormatError(f"{p}: larger than the limit of {MAX_CONFIG_BYTES} bytes for a sweep configuration")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise FormatError(f"{p}: not UTF-8 text (line {line}, byte {exc.start})") from None


def load_sweep_config(path: str | os.PathLike[str]) -> SweepConfig:
    """Read a sweep configuration from a ``.json`` or ``.toml`` file (see :func:`parse_sweep_config`).

    JSON is read strictly (:func:`teamgames.io.loads_json`: no ``NaN``/``Infinity``, no number out of
    float range, no duplicate key); TOML refuses duplicate keys itself, and ``nan``/``inf`` are
    refused where a number is expected.  Game files are relative to the configuration's directory.

    Raises
    ------
    FormatError
        If the file is not UTF-8, not valid JSON/TOML, nested too deeply, larger than
        :data:`MAX_CONFIG_BYTES`, or the configuration is invalid.
    OSError
        If the file cannot be read.
    """
    p = Path(path)
    text = _read_config_text(p)
    if p.suffix.lower() == ".toml":
        import tomllib

        from ..io.numbers import float_literal

        def toml_float(literal: str) -> float:  # nan and inf pass, to be refused where they appear
            if literal.lstrip("+-") in ("nan", "inf"):
                return float(literal)
            return float_literal(literal.replace("_", ""), where=f"{p}: the number")

        try:
            data = tomllib.loads(text, parse_float=toml_float)
        except tomllib.TOMLDecodeError as exc:
            raise FormatError(f"{p}: not valid TOML: {exc}") from None
        except RecursionError:
            raise FormatError(f"{p}: not valid TOML: nested too deeply") from None
    else:
        from ..io import loads_json

        data = loads_json(text, what=str(p))
    return parse_sweep_config(data, where=p.name, default_name=p.stem, base_dir=p.parent)
