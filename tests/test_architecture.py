"""The package's shape, checked from its source: no import cycles, imports only down the layers, sizes.

The rules are those of ``docs/explanation/architecture.md`` and ``CONTRIBUTING.md``: data flows one
way, model -> solvers -> results -> reports, nothing imports upward and there are no import cycles;
one concept per module (about 500 lines at most), functions under about 100 lines.  The test reads
every module of the package with :mod:`ast` (nothing is imported but the package itself, to find its
directory), so it is fast and sees imports that a run would only meet on some code path.

Every import counts, wherever it stands: at module level (including ``try``/``if`` blocks and class
bodies), inside a function, or under ``if TYPE_CHECKING:``.  A lazy or annotation-only import is still
a dependency of its module on the imported one, so it must go down the layers and may not close a
cycle; a command that keeps ``teamgames --help`` fast by importing inside ``run`` still imports
downwards only.  The layers, the data path of a solve and where each kind of change goes are
explained in ``docs/explanation/architecture.md``.

A module missing from :data:`LAYER_OF` fails the test: a new module is placed in a layer on purpose.
The exceptions (:data:`MODULE_EXCEPTIONS`, :data:`FUNCTION_EXCEPTIONS`, :data:`LAYER_EXCEPTIONS`) are
debts, each with its reason; an exception that no longer matches a violation fails the test too, so
the lists stay true.
"""

from __future__ import annotations

import ast
import functools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import teamgames

PACKAGE = "teamgames"
PACKAGE_DIR = Path(teamgames.__file__).resolve().parent

#: The most lines a module may have (the architecture page's "about 500", with a margin).
MAX_MODULE_LINES = 550
#: The most lines a function or method may span, from its ``def`` (or first decorator) to its last
#: line, docstring included (the architecture page's "under about 100", with a margin).
MAX_FUNCTION_LINES = 120

# ---------------------------------------------------------------------------- the layer table
#: The layer of every module, by dotted name; a subpackage's entry covers its submodules.  Listed
#: in the order data flows.  Entries for modules that do not exist (yet) are harmless.
LAYER_OF: dict[str, str] = {
    # base: helpers that know nothing of games
    "teamgames._rng": "base",
    "teamgames.errors": "base",
    "teamgames.options": "base",
    "teamgames.numerics": "base",
    "teamgames.rounding": "base",
    "teamgames.memory": "base",
    "teamgames.workers": "base",
    # model: games, policies, their families and file formats
    "teamgames.game": "model",
    "teamgames.game_data": "model",
    "teamgames.coded_values": "model",
    "teamgames.policy": "model",
    "teamgames.families": "model",
    "teamgames.family_registry": "model",
    "teamgames.pursuit": "model",
    "teamgames.game_graph": "model",
    "teamgames.io": "model",
    "teamgames.tree": "model",  # the tree model: game, builder, sequence form (its solvers below)
    # importers of outside games (optional extras): the model never imports them (docs/explanation/architecture.md)
    "teamgames.openspiel": "importers",
    "teamgames.openspiel_enumerate": "importers",
    "teamgames.openspiel_layout": "importers",
    "teamgames.openspiel_tree": "importers",
    "teamgames.gambit": "importers",
    # results: the certified result and stage-solution types the solvers return
    "teamgames.results": "results",
    "teamgames.tree.results": "results",
    # solvers: exact re-checks, stage LPs, evaluation, the equilibria, learning against them
    "teamgames.exact": "solvers",
    "teamgames.matrix_game": "solvers",
    "teamgames.evaluate": "solvers",
    "teamgames.correlated": "solvers",
    "teamgames.super_solution": "solvers",
    "teamgames.decentralized": "solvers",
    "teamgames.acyclic": "solvers",
    "teamgames.acyclic_exact": "solvers",
    "teamgames.decentralized.two_member": "solvers",
    "teamgames.signal": "solvers",
    "teamgames.signal.levels": "solvers",
    "teamgames.signal.values": "solvers",
    "teamgames.learning": "solvers",
    "teamgames.learning.tree_play": "solvers",
    "teamgames.learning.tree_learners": "solvers",
    "teamgames.env": "solvers",
    "teamgames.tree.best_response": "solvers",
    "teamgames.tree.communication": "solvers",
    "teamgames.tree.correlated": "solvers",
    "teamgames.tree.evaluate": "solvers",
    "teamgames.tree.team_oracle": "solvers",
    "teamgames.tree.uncorrelated": "solvers",
    "teamgames.tree.bilinear": "solvers",
    "teamgames.tree.mccormick": "solvers",
    "teamgames.tree.team_ascent": "solvers",
    # reports: the audit, sweeps, plots, the CLI, and the package's lazy facade
    "teamgames.audit": "reports",
    "teamgames.sweep": "reports",
    "teamgames.plot": "reports",
    "teamgames.commands": "reports",
    "teamgames.cli": "reports",
    "teamgames": "reports",  # only the root itself: it re-exports every layer lazily
}

#: The layers each layer may import (itself included).
MAY_IMPORT: dict[str, frozenset[str]] = {
    "base": frozenset({"base"}),
    "model": frozenset({"base", "model"}),
    "importers": frozenset({"base", "model", "importers"}),
    "results": frozenset({"base", "model", "results"}),
    "solvers": frozenset({"base", "model", "results", "solvers"}),
    "reports": frozenset({"base", "model", "importers", "results", "solvers", "reports"}),
}

# ---------------------------------------------------------------------------- the debts
#: Modules allowed over :data:`MAX_MODULE_LINES`, with the reason.
MODULE_EXCEPTIONS: dict[str, str] = {
}

#: Functions allowed over :data:`MAX_FUNCTION_LINES` (``module.Class.function``), with the reason.
FUNCTION_EXCEPTIONS: dict[str, str] = {
}

#: Imports allowed against :data:`MAY_IMPORT`, as ``(importer, imported)``, with the reason.
LAYER_EXCEPTIONS: dict[tuple[str, str], str] = {}


# ---------------------------------------------------------------------------- reading the source
@dataclass(frozen=True)
class Import:
    """One import of a package module by another, as written in the source."""

    source: str
    target: str
    line: int
    kind: str  # "module" (runs at import time), "function" (lazy) or "type-checking"

    def __str__(self) -> str:
        return f"{self.source} -> {self.target} ({self.kind}-level import, line {self.line})"


def module_files(root: Path, package: str = PACKAGE) -> dict[str, Path]:
    """Every module of the package under ``root``, by dotted name (a package by its ``__init__``)."""
    out: dict[str, Path] = {}
    for path in sorted(root.rglob("*.py")):
        parts = [package, *path.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _resolve(name: str, modules: Mapping[str, Path]) -> str | None:
    """The deepest package module that ``name`` (a dotted name) lies in, or None outside it."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def _is_type_checking(test: ast.expr) -> bool:
    return ((isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
            or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


_BODIES = ("body", "orelse", "finalbody", "handlers", "cases")


def _walk(body: list[ast.stmt] | list[ast.AST], kind: str) -> Iterator[tuple[ast.AST, str]]:
    """Every statement under ``body`` with the kind of code it is in (module, function,
    type-checking).  An import is a statement, so only statement lists are entered (bodies of
    blocks, ``except`` handlers, ``match`` cases), never expressions: no expression holds one."""
    stack: list[tuple[ast.AST, str]] = [(node, kind) for node in reversed(body)]
    while stack:
        node, here = stack.pop()
        yield node, here
        inner = here
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            inner = "function"
        elif isinstance(node, ast.If) and _is_type_checking(node.test):
            inner = "function" if here == "function" else "type-checking"
            stack.extend((c, here) for c in reversed(node.orelse))
            stack.extend((c, inner) for c in reversed(node.body))
            continue
        for field in reversed(_BODIES):
            stack.extend((c, inner) for c in reversed(getattr(node, field, None) or []))


def imports_of(name: str, source: str, modules: Mapping[str, Path], *, is_package: bool) -> list[Import]:
    """The package modules that module ``name`` (source text ``source``) imports."""
    found: list[Import] = []
    here = name.split(".") if is_package else name.split(".")[:-1]
    for node, kind in _walk(ast.parse(source).body, "module"):
        targets: list[str] = []
        line = 0
        if isinstance(node, ast.Import):
            targets, line = [a.name for a in node.names], node.lineno
        elif isinstance(node, ast.ImportFrom):
            line = node.lineno
            if node.level:
                base = ".".join(here[:len(here) - (node.level - 1)] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            # ``from pkg import sub`` imports the submodule ``pkg.sub`` when there is one
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        for t in targets:
            resolved = _resolve(t, modules) if t.split(".")[0] == PACKAGE else None
            if resolved is not None and resolved != name:
                found.append(Import(name, resolved, line, kind))
    return found


@functools.lru_cache(maxsize=1)
def package_imports() -> tuple[Import, ...]:
    modules = module_files(PACKAGE_DIR)
    out: list[Import] = []
    for name, path in modules.items():
        out += imports_of(name, path.read_text(encoding="utf-8"), modules,
                          is_package=path.name == "__init__.py")
    return tuple(out)


def layer_of(name: str) -> str | None:
    """The layer of a module: its own entry or its nearest package's (the root only for itself)."""
    probe = name
    while probe:
        if probe in LAYER_OF and (probe != PACKAGE or name == PACKAGE):
            return LAYER_OF[probe]
        probe = probe.rpartition(".")[0]
    return None


def find_cycle(edges: Mapping[str, set[str]]) -> list[str] | None:
    """Some directed cycle ``[a, b, .., a]`` of the graph, or None (depth-first, three colours)."""
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        colour[v] = 1
        stack.append(v)
        for w in sorted(edges.get(v, ())):
            if colour.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if w not in colour and (cycle := visit(w)) is not None:
                return cycle
        colour[v] = 2
        stack.pop()
        return None

    for v in sorted(edges):
        if v not in colour and (cycle := visit(v)) is not None:
            return cycle
    return None


# ---------------------------------------------------------------------------- the reader, on known text
def test_the_reader_sees_every_kind_of_import():
    modules = {n: Path() for n in ("teamgames", "teamgames.game", "teamgames.errors", "teamgames.evaluate",
                                   "teamgames.evaluate.mdp", "teamgames.pkg", "teamgames.pkg.sub",
                                   "teamgames.pkg.other")}
    src = "\n".join([
        "from __future__ import annotations",              # 1: not the package
        "import numpy as np",                              # 2: not the package
        "from typing import TYPE_CHECKING",                # 3
        "from ..errors import SolverError",                # 4: relative, two levels
        "from . import other",                             # 5: a submodule by ``from . import``
        "from .. import evaluate as ev",                   # 6: a subpackage
        "import teamgames.evaluate.mdp",                   # 7: absolute, dotted
        "from teamgames.game import TeamGame",             # 8: absolute from
        "if TYPE_CHECKING:",                               # 9
        "    from ..game import Gamey",                    # 10: annotation only
        "else:",                                           # 11
        "    from ..game import Game2",                    # 12: runs
        "class C:",                                        # 13
        "    from teamgames import errors",                # 14: class body: import time
        "    def m(self):",                                # 15
        "        from .. import __version__",              # 16: lazy, the root
        "def f():",                                        # 17
        "    g = lambda: __import__('x')",                 # 18
        "    from ..evaluate.mdp import dense_transition",  # 19: lazy
    ])
    got = {(i.target, i.line, i.kind) for i in imports_of("teamgames.pkg.sub", src, modules, is_package=False)}
    assert got == {
        ("teamgames.errors", 4, "module"), ("teamgames.pkg.other", 5, "module"),
        ("teamgames.evaluate", 6, "module"), ("teamgames.evaluate.mdp", 7, "module"),
        ("teamgames.game", 8, "module"), ("teamgames.game", 10, "type-checking"),
        ("teamgames.game", 12, "module"), ("teamgames.errors", 14, "module"),
        ("teamgames", 16, "function"), ("teamgames.evaluate.mdp", 19, "function"),
    }
    # in a package's __init__, one dot is the package itself
    init = imports_of("teamgames.pkg", "from .sub import x\nfrom . import other\n", modules, is_package=True)
    assert {i.target for i in init} == {"teamgames.pkg.sub", "teamgames.pkg.other"}


def test_the_cycle_finder_on_small_graphs():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None      # a diamond is no cycle
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"x": {"a"}, "a": {"b"}, "b": {"a"}}) == ["a", "b", "a"]


def test_the_reader_finds_the_package_and_its_known_imports():
    # guards against a reader that silently finds nothing: edges that the source plainly has
    edges = {(i.source, i.target, i.kind) for i in package_imports()}
    assert ("teamgames.correlated.solve", "teamgames.evaluate", "module") in edges  # from .. import evaluate
    assert ("teamgames.evaluate.values", "teamgames.evaluate.mdp", "module") in edges
    assert ("teamgames.cli", "teamgames", "function") in edges              # from . import __version__
    assert len(module_files(PACKAGE_DIR)) > 50


# ---------------------------------------------------------------------------- the rules
def _import_graph() -> dict[str, set[str]]:
    """Every import of the package, module-level, lazy and annotation-only alike, as a graph."""
    edges: dict[str, set[str]] = {}
    for imp in package_imports():
        edges.setdefault(imp.source, set()).add(imp.target)
    return edges


def test_no_import_cycles():
    cycle = find_cycle(_import_graph())
    assert cycle is None, "import cycle (every import counts, wherever it stands): " + " -> ".join(cycle or [])


def test_every_module_has_a_layer():
    missing = sorted(n for n in module_files(PACKAGE_DIR) if layer_of(n) is None)
    assert not missing, f"modules without a layer (add them to LAYER_OF in {__name__}): {missing}"
    assert set(LAYER_OF.values()) <= set(MAY_IMPORT)


def test_imports_go_down_the_layers_only():
    bad = []
    for imp in package_imports():
        src, dst = layer_of(imp.source), layer_of(imp.target)
        if src is None or dst is None or (imp.source, imp.target) in LAYER_EXCEPTIONS:
            continue  # a module without a layer fails test_every_module_has_a_layer
        if dst not in MAY_IMPORT[src]:
            bad.append(f"{imp}: a {src} module imports a {dst} module")
    assert not bad, "upward imports (docs/explanation/architecture.md):\n  " + "\n  ".join(bad)


def test_layer_exceptions_are_still_needed():
    edges = {(i.source, i.target) for i in package_imports()}
    stale = [e for e in LAYER_EXCEPTIONS
             if e not in edges or layer_of(e[1]) in MAY_IMPORT.get(layer_of(e[0]) or "", frozenset())]
    assert not stale, f"LAYER_EXCEPTIONS entries that no longer break a rule (remove them): {stale}"


def _module_lengths() -> dict[str, int]:
    return {n: len(p.read_text(encoding="utf-8").splitlines()) for n, p in module_files(PACKAGE_DIR).items()}


@functools.lru_cache(maxsize=1)  # two tests read it; walking every module's tree takes half a second
def _function_lengths() -> dict[str, int]:
    """Every function and method by qualified name (``module.Class.function``), and its length."""
    out: dict[str, int] = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                first = min([child.lineno, *(d.lineno for d in child.decorator_list)])
                name = f"{prefix}.{child.name}"
                out[name] = max(out.get(name, 0), (child.end_lineno or child.lineno) - first + 1)
                visit(child, name)
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}.{child.name}")
            else:
                visit(child, prefix)

    for name, path in module_files(PACKAGE_DIR).items():
        visit(ast.parse(path.read_text(encoding="utf-8")), name)
    return out


def test_modules_are_small():
    long = {n: k for n, k in _module_lengths().items() if k > MAX_MODULE_LINES and n not in MODULE_EXCEPTIONS}
    assert not long, (f"modules over {MAX_MODULE_LINES} lines (split along their seams, or add a "
                      f"reasoned entry to MODULE_EXCEPTIONS): {long}")


def test_functions_are_short():
    long = {n: k for n, k in _function_lengths().items()
            if k > MAX_FUNCTION_LINES and n not in FUNCTION_EXCEPTIONS}
    assert not long, (f"functions over {MAX_FUNCTION_LINES} lines, docstring included (split them, or "
                      f"add a reasoned entry to FUNCTION_EXCEPTIONS): {long}")


def test_size_exceptions_are_still_needed():
    modules, functions = _module_lengths(), _function_lengths()
    stale = [n for n in MODULE_EXCEPTIONS if modules.get(n, 0) <= MAX_MODULE_LINES]
    stale += [n for n in FUNCTION_EXCEPTIONS if functions.get(n, 0) <= MAX_FUNCTION_LINES]
    assert not stale, f"size exceptions that are within the limits now (remove them): {stale}"


def test_the_architecture_page_names_every_layer_and_top_module():
    page = (PACKAGE_DIR.parent / "docs" / "explanation" / "architecture.md").read_text(encoding="utf-8")
    table = {line.split("|")[1].strip(): line for line in page.splitlines() if line.startswith("| ")}
    assert set(MAY_IMPORT) <= set(table), "a layer is missing from the table of the architecture page"
    for name, layer in LAYER_OF.items():
        top = name.split(".")[1] if "." in name else name
        if name.count(".") <= 1:  # the package's direct modules and subpackages
            assert f"`{top}`" in table[layer], f"{name} ({layer}) is not listed on the architecture page"
