"""Every plan in the test suite runs under a wall-time budget (planner.planning.budget): a solve
that takes a slow path fails with its reason within minutes instead of running into CI's limit.
The budget is about three times the slowest plan of the suite on a loaded 2-core machine."""

import os

os.environ.setdefault("PLANNER_TIME_BUDGET", "480")


def pytest_collection_modifyitems(config, items):
    """Tests run on every core with ``--dist loadgroup`` (Makefile): a module's tests stay on one
    worker (its module fixtures are computed once), except tests that carry their own
    ``xdist_group`` (the zoo's robots: independent plans of a minute each, spread over the
    workers instead of queued on one)."""
    import pytest

    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
