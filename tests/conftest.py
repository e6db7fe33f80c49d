"""Shared test configuration: a non-interactive matplotlib backend and hypothesis profiles.

Profiles: ``ci`` (the default: the full run, ``python -m pytest``), ``dev``, and ``fast``, which
the edit-test loop ``python -m pytest -m "not slow"`` loads unless ``HYPOTHESIS_PROFILE`` names
one.  Tests that ask for more examples than the profile's default write
``@settings(max_examples=examples(N))`` (``strategies.examples``): ``N`` in a ``ci`` run, scaled
down with the profile in the fast loop.
"""

import os
import sys
from pathlib import Path

# tests import their shared hypothesis strategies as ``from strategies import ...``
sys.path.insert(0, str(Path(__file__).resolve().parent))

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402
from slow_cases import LONG_FIRST, read_slow_cases  # noqa: E402

settings.register_profile("ci", max_examples=30, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=15, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("fast", max_examples=10, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_configure(config: pytest.Config) -> None:
    """The edit-test loop (``-m "not slow"``) draws fewer examples; the full run keeps ``ci``."""
    chosen = "HYPOTHESIS_PROFILE" in os.environ or config.getoption("hypothesis_profile", None)
    if not chosen and config.getoption("markexpr").strip() == "not slow":
        settings.load_profile("fast")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark ``slow`` every case listed in ``slow_cases.txt`` (measured, see its header), before
    ``-m "not slow"`` deselects; put the longest tests (``slow_cases.LONG_FIRST``) first."""
    listed = read_slow_cases()
    for item in items:
        if item.nodeid in listed:
            item.add_marker(pytest.mark.slow)
    # the longest first (a stable sort: the rest keep their order)
    items.sort(key=lambda item: -LONG_FIRST.get(item.nodeid, 0))
