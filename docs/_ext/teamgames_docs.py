"""Local Sphinx extension of the teamgames docs: the CLI and API references, generated at build time.

* ``.. teamgames-cli::`` renders the ``--help`` of ``teamgames`` and of every command (and
  sub-command) from the argparse parser of :func:`teamgames.cli.build_parser`, so the CLI reference
  cannot drift from the code.
* ``.. teamgames-families::`` renders the built-in game families, their parameters and defaults from
  :data:`teamgames.family_registry.FAMILIES` (the table the CLI and sweeps read).
* ``.. teamgames-api::`` documents every public module (``automodule`` with its members, numpydoc
  docstrings) in a fixed order; a module that is not part of this checkout is skipped.
* Pages listed in :data:`OPTIONAL_PAGES` are dropped from toctrees while they do not exist, so the
  site builds without warnings at every stage of the project.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

#: Public modules documented by ``teamgames-api``, in reading order.
API_MODULES: tuple[str, ...] = (
    "teamgames.game", "teamgames.game_data", "teamgames.coded_values", "teamgames.families",
    "teamgames.family_registry", "teamgames.policy", "teamgames.results",
    "teamgames.io", "teamgames.io.numbers", "teamgames.io.json_reader", "teamgames.io.arrays",
    "teamgames.io.sparse", "teamgames.io.writing", "teamgames.io.game_format",
    "teamgames.io.policy_format", "teamgames.memory", "teamgames.evaluate", "teamgames.rounding", "teamgames.matrix_game",
    "teamgames.correlated", "teamgames.decentralized", "teamgames.game_graph", "teamgames.acyclic", "teamgames.pursuit",
    "teamgames.openspiel",
    "teamgames.exact", "teamgames.signal", "teamgames.signal.levels", "teamgames.signal.values",
    "teamgames.audit", "teamgames.audit.closed_forms", "teamgames.audit.evidence", "teamgames.audit.proofs",
    "teamgames.audit.proof_cache", "teamgames.audit.claims", "teamgames.audit.assessors",
    "teamgames.audit.checks", "teamgames.audit.chain_checks", "teamgames.audit.signal_checks",
    "teamgames.audit.pou_checks", "teamgames.audit.report", "teamgames.audit.claims_page",
    "teamgames.learning", "teamgames.learning.qlearning", "teamgames.learning.policy_gradient",
    "teamgames.learning.adversaries", "teamgames.learning.signal", "teamgames.learning.result",
    "teamgames.learning.run", "teamgames.learning.experiment",
    "teamgames.env", "teamgames.sweep", "teamgames.plot", "teamgames.errors", "teamgames.options",
)

#: Packages whose ``__init__`` only re-exports their submodules' names: their docstring is shown,
#: their members are documented under the submodules (documenting both would describe every object
#: twice).
_DOCSTRING_ONLY: frozenset[str] = frozenset({"teamgames.learning", "teamgames.audit", "teamgames.io",
                                            "teamgames.signal"})

#: Pages maintained beside the rest of the site; a toctree entry naming one is dropped while absent.
OPTIONAL_PAGES: tuple[str, ...] = (
    "claims", "learning", "benchmarks", "howto/pettingzoo", "explanation/decentralized",
    "reference/formats",
)

_HELP_WIDTH = "100"


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, argparse.ArgumentParser]]:
    out = []
    for action in parser._actions:  # argparse keeps sub-parsers here and nowhere public
        if isinstance(action, argparse._SubParsersAction):
            seen: set[int] = set()
            for name, sub in action.choices.items():
                if id(sub) not in seen:
                    seen.add(id(sub))
                    out.append((name, sub))
    return out


def cli_reference_lines() -> list[str]:
    """reStructuredText of the whole CLI's help, one section per command."""
    from teamgames.cli import build_parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = _HELP_WIDTH  # argparse wraps to the terminal; fix the width
    try:
        root = build_parser()
        lines: list[str] = []

        def emit(prog: str, parser: argparse.ArgumentParser, level: str) -> None:
            title = f"``{prog}``"
            lines.extend([title, level * len(title), "", ".. code-block:: text", ""])
            lines.extend("   " + ln if ln else "" for ln in parser.format_help().rstrip().splitlines())
            lines.append("")
            for name, sub in _subcommands(parser):
                emit(f"{prog} {name}", sub, "-" if level == "=" else "~")

        emit("teamgames", root, "=")
        return lines
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


class CliReference(SphinxDirective):
    """``.. teamgames-cli::`` (no arguments)."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        node = nodes.section()
        node.document = self.state.document
        nested_parse_with_titles(self.state, StringList(cli_reference_lines(), source="teamgames-cli"), node)
        return node.children


def family_reference_lines() -> list[str]:
    """The families of the registry as a reST list: name, summary, then each parameter."""
    from teamgames.family_registry import FAMILIES

    lines: list[str] = []
    for fam in FAMILIES.values():
        lines += [f"* ``{fam.name}``: {fam.summary}.", ""]
        for par in fam.parameters:
            need = "required" if par.required else (
                f"default ``{par.default}``" if par.default is not None else "optional")
            lines += [f"  * ``{par.name}`` (CLI ``{par.option}``; {par.kind}, {need}): {par.help}", ""]
    return lines


class FamilyReference(SphinxDirective):
    """``.. teamgames-families::`` (no arguments)."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        node = nodes.section()
        node.document = self.state.document
        nested_parse_with_titles(self.state, StringList(family_reference_lines(), source="teamgames-families"),
                                 node)
        return node.children


def _importable(name: str) -> bool:
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and name.startswith(exc.name):
            return False
        raise
    return True


class ApiReference(SphinxDirective):
    """``.. teamgames-api::`` (no arguments)."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        lines: list[str] = []
        for name in API_MODULES:
            if not _importable(name):
                continue
            title = f"``{name}``"
            lines += [title, "-" * len(title), "", f".. automodule:: {name}"]
            if name in _DOCSTRING_ONLY:
                lines.append("   :no-members:")
            lines.append("")
        node = nodes.section()
        node.document = self.state.document
        nested_parse_with_titles(self.state, StringList(lines, source="teamgames-api"), node)
        return node.children


_TOCTREE_START = re.compile(r"^(`{3,}|:{3,})\{toctree\}")


def _drop_missing_pages(app: Any, docname: str, source: list[str]) -> None:
    srcdir = Path(app.srcdir)
    missing = {p for p in OPTIONAL_PAGES
               if not any((srcdir / f"{p}{ext}").exists() for ext in (".md", ".rst", ".ipynb"))}
    if not missing:
        return
    base = Path(docname).parent
    out, fence = [], None
    for line in source[0].splitlines(keepends=True):
        m = _TOCTREE_START.match(line)
        if fence is None and m:
            fence = m.group(1)
        elif fence is not None and line.strip() == fence:
            fence = None
        elif fence is not None and not line.lstrip().startswith(":"):
            entry = line.strip()
            target = entry.split("<")[-1].rstrip(">").strip() if "<" in entry else entry
            full = target.lstrip("/") if target.startswith("/") else (base / target).as_posix()
            if full in missing:
                continue
        out.append(line)
    source[0] = "".join(out)


def setup(app: Any) -> dict[str, Any]:
    app.add_directive("teamgames-cli", CliReference)
    app.add_directive("teamgames-api", ApiReference)
    app.add_directive("teamgames-families", FamilyReference)
    app.connect("source-read", _drop_missing_pages)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
