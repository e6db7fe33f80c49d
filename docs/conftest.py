"""pytest collects the docs' Markdown pages as doctests; the Sphinx configuration is not a test.

Pages whose examples run for seconds are marked ``slow``: they run in the full suite, not in the
edit-test loop (``-m "not slow"``).
"""

from pathlib import Path

import pytest

collect_ignore = ["conf.py"]
collect_ignore_glob = ["_ext/*", "_build/*"]

_SLOW_PAGES = {
    # about 2 s: 30,000 steps of an outside learner on the PettingZoo environment (tests/test_env.py
    # runs the environment and PettingZoo's API test in the fast loop)
    Path(__file__).parent / "howto" / "pettingzoo.md",
    # a dask LocalCluster (test_sweep.py's dask runs are slow-marked too; its serial sweeps stay fast)
    Path(__file__).parent / "howto" / "sweep-cluster.md",
}


@pytest.hookimpl(tryfirst=True)  # before ``-m`` deselects by marker
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.path in _SLOW_PAGES:
            item.add_marker(pytest.mark.slow)
