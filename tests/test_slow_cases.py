"""The measured list of slow cases (``tests/slow_cases.txt``) stays true to the suite.

A renamed or removed test would leave a stale line behind and silently return its replacement to
the fast loop; these checks fail instead.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from slow_cases import LONG_FIRST, SLOW_CASES, read_slow_cases

ROOT = SLOW_CASES.parent.parent


def test_every_listed_case_names_an_existing_test_function_or_doctest():
    listed = read_slow_cases()
    assert listed, "the list is read"
    for node in sorted(listed):
        path, _, rest = node.partition("::")
        assert (ROOT / path).is_file(), f"{node}: no file {path}"
        name = rest.split("[", 1)[0]
        if path.startswith("tests/"):
            source = (ROOT / path).read_text(encoding="utf-8")
            assert re.search(rf"^def {re.escape(name)}\(", source, re.M), f"{node}: no test {name}"


def test_a_listed_id_with_a_comment_is_read_without_it(tmp_path: Path):
    f = tmp_path / "cases.txt"
    f.write_text("# header\n\ntests/test_a.py::test_b[x-1]  # 0.60 s\ntests/test_a.py::test_c\n")
    assert read_slow_cases(f) == {"tests/test_a.py::test_b[x-1]", "tests/test_a.py::test_c"}


@pytest.mark.slow
def test_every_listed_case_is_collected():
    """The exact node ids, parameters included, against pytest's own collection."""
    out = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-n", "0"],
                         cwd=ROOT, capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr[-2000:]
    collected = {line.strip() for line in out.stdout.splitlines() if "::" in line}
    missing = sorted((read_slow_cases() | set(LONG_FIRST)) - collected)
    assert not missing, f"listed but not collected: {missing[:5]}"
