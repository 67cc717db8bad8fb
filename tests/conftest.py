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


# Seconds of the xdist groups of 15 s or more in a full run on this 2-core machine (the
# --durations=0 of 2026-12-25 summed per group: cold caches, every search in its test's process).
# The groups start heaviest first, so that no long group is left to run alone at the end; groups
# not listed follow in collection order. A stale figure only costs wall time, never a result.
GROUP_SECONDS = {
    "test_sweep": 165,
    "test_closed_loop": 125,
    "test_swing_up-book_4_4_planar_pa3": 115,
    "test_swing_up-seed003_obstacles_min_time": 105,
    "test_planar": 95,
    "test_nmpc": 95,
    "notebook-05_brakes_and_obstacles": 75,
    "test_search": 75,
    "test_check": 70,
    "test_refinement": 65,
    "zoo-acrobot_spong_weak": 55,
    "zoo-paa_three_link": 50,
    "zoo-acrobot_unit": 45,
    "test_obstacles": 45,
    "zoo-acrobot_large_strong": 45,
    "notebook-02_closed_loop": 40,
    "test_brakes_planning": 40,
    "test_trajectory": 35,
    "test_swing_up-spong_acrobot_min_time": 35,
    "zoo-acrobot_large": 30,
    "viewer": 30,
    "test_seed001": 30,
    "notebook-03_planar_passive_first_joint": 30,
    "zoo-realaigym_acrobot": 30,
    "zoo-acrobot_tiny_strong": 30,
    "test_flexible": 25,
    "test_swing_up-nmpc_planar_paa": 25,
    "notebook-06_beyond_rigid_chains": 25,
    "test_swing_up-book_3_2_rewinding_acrobot": 25,
    "notebook-01_time_optimal_swing_up": 25,
    "zoo-pendubot_unit_weak": 25,
    "test_swing_up-seed001_ppr_min_time": 25,
    "notebook-04_nmpc": 25,
    "test_swing_up-N-book_3_2_rewinding_acrobot": 25,
    "test_swing_up-N-spong_acrobot_min_time": 20,
    "zoo-acrobot_tiny": 20,
    "zoo-pendubot_tiny": 15,
    "test_swing_up-book_3_1_pendubot_swing_up": 15,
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
