"""Writing a benchmark's table into ``docs/benchmarks.md``, shared by the bench scripts.

A section runs from its ``## `` heading to the next ``## `` heading (or the end of the page); a
script replaces its own section and leaves the others as they are.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["BENCHMARKS_PAGE", "replace_section"]

BENCHMARKS_PAGE = Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"


def replace_section(heading: str, section: str, page: Path = BENCHMARKS_PAGE) -> None:
    """Put ``section`` (which starts with ``heading``) in place of the page's section ``heading``.

    The section is appended when the page has none of that heading; the page is created with a
    ``# Benchmarks`` title when it does not exist.
    """
    if not section.startswith(heading):
        raise ValueError(f"section must start with its heading {heading!r}")
    text = page.read_text(encoding="utf-8") if page.exists() else "# Benchmarks\n"
    body = section.rstrip("\n") + "\n"
    start = text.find(heading + "\n")
    if start == -1:
        text = text.rstrip("\n") + "\n\n" + body
    else:
        nxt = text.find("\n## ", start + len(heading))
        text = text[:start] + body + ("" if nxt == -1 else "\n" + text[nxt + 1:])
    page.write_text(text, encoding="utf-8")
