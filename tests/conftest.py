"""Every plan in the test suite runs under a wall-time budget (planner.planning.budget): a solve
that takes a slow path fails with its reason within minutes instead of running into CI's limit.
The budget is about three times the slowest plan of the suite on a loaded 2-core machine."""

import os

os.environ.setdefault("PLANNER_TIME_BUDGET", "480")
