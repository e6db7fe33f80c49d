"""The measured list of cases that run only in the full suite: ``tests/slow_cases.txt``.

``conftest.py`` marks each listed node id ``slow``; ``bench/fast_subset.py`` extends the list.
"""

from __future__ import annotations

from pathlib import Path

SLOW_CASES = Path(__file__).resolve().parent / "slow_cases.txt"

#: The longest tests of the full suite, measured (seconds on one worker, 2026-12-23/24), started
#: first so that the other worker's queue runs beside them instead of after them.
LONG_FIRST = {
    "tests/test_tree_crosschecks.py::test_goofspiel_perfect_information_four_cards_both_ways": 221,
    "tests/test_decentralized_sweeps.py::test_improvement_blocks_on_two_processes_give_the_serial_result": 73,
}


def read_slow_cases(path: Path = SLOW_CASES) -> set[str]:
    """The node ids listed in ``slow_cases.txt``: one per line, ``#`` comments and the trailing
    ``  # seconds`` note ignored."""
    ids: set[str] = set()
    for line in path.read_text(encoding="utf-8").splitlines():
        node = line.rsplit("  #", 1)[0].strip() if "  #" in line else line.strip()
        if node and not node.startswith("#"):
            ids.add(node)
    return ids
