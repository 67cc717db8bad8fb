"""Every plan in the test suite runs under a wall-time budget (planner.planning.budget): a solve
that takes a slow path fails with its reason within minutes instead of running into CI's limit.
The budget is about three times the slowest plan of the suite on a loaded 2-core machine."""

import os

os.environ.setdefault("PLANNER_TIME_BUDGET", "480")

# pytest-xdist runs one test per core already (Makefile: -n auto): a search's own pool of one
# worker per core on top of it only adds processes (each rebuilding the coarse NLP) and the
# starts it solves ahead of the agreement rule. A plan does not depend on its number of workers
# (initial_guess.random.batch; tests/test_search.py compares a pool's screening with this
# process's), so the suite's plans run their starts in the test's own process. The tests of the
# pools and of Dask ask for their workers explicitly.
os.environ.setdefault("PLANNER_WORKERS", "1")


# Seconds of the heaviest xdist groups in CI on this 2-core machine (--durations=30 of the runs of
# 2026-12-18 summed per group; test_obstacles and test_brakes_planning after their changes
# estimated from standalone times). The groups start heaviest first, so that no long group is
# left to run alone at the end; groups not listed follow in collection order. A stale figure
# only costs wall time, never a result.
GROUP_SECONDS = {
    "test_closed_loop": 175,
    "test_swing_up-book_4_4_planar_pa3": 180,
    "notebook-05_brakes_and_obstacles": 130,
    "test_brakes_planning": 100,
    "test_check": 100,  # book 4.2's plan and the UTGR's 70 s plan at finer samples
    "test_swing_up-nmpc_planar_paa": 85,
    "test_swing_up-spong_acrobot_min_time": 80,
    "test_planar": 80,
    "zoo-acrobot_large_strong": 75,
    "zoo-acrobot_unit": 65,
    "test_obstacles": 60,
    "test_book_controllers": 60,
    "zoo-acrobot_spong_weak": 60,
    "zoo-acrobot_large": 55,
    "notebook-02_closed_loop": 50,
    "test_swing_up-seed003_obstacles_min_time": 50,
    "zoo-paa_three_link": 50,
    "notebook-03_planar_passive_first_joint": 45,
    "zoo-realaigym_acrobot": 40,
    "test_sweep": 55,
    "viewer": 30,
    "test_flexible": 35,
    "notebook-06_beyond_rigid_chains": 30,
}


def _group(item) -> str:
    """An item's xdist group: its own ``xdist_group`` mark (the zoo's robots), else the module's
    ``xdist_group_of(item)`` (test_swing_up: the problem a test plans), else its module."""
    marker = item.get_closest_marker("xdist_group")
    if marker is not None:
        return marker.args[0]
    module = item.module.__name__
    of = getattr(item.module, "xdist_group_of", None)
    key = of(item) if of is not None else None
    return f"{module}-{key}" if key else module


def pytest_collection_modifyitems(config, items):
    """Tests run on every core with ``--dist loadgroup --no-loadscope-reorder`` (Makefile): the
    tests of a group stay on one worker (its module fixtures and shared plans are computed once),
    and the groups are handed out in the order of ``items``, which this sorts heaviest group first
    (GROUP_SECONDS; stable, so a group's tests keep their order)."""
    import pytest

    groups = {}
    for item in items:
        group = _group(item)
        groups.setdefault(group, len(groups))
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(group))
    items.sort(key=lambda item: (-GROUP_SECONDS.get(_group(item), 0), groups[_group(item)]))
