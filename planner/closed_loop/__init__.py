"""The closed loop: robustness studies of controllers tracking a planned trajectory on the
numeric plant, and book chapter 4's staged-versus-optimal comparison."""

from .cases import CASE_SETS, Case, cases_for
from .controllers import FACTORIES, make_controller
from .study import (
    GOAL_CONTROLLERS,
    ONLINE_CONTROLLERS,
    Run,
    Study,
    check_tracking,
    goal_state,
    run_goal_study,
    run_online_study,
    run_study,
)

__all__ = [
    "CASE_SETS",
    "FACTORIES",
    "GOAL_CONTROLLERS",
    "ONLINE_CONTROLLERS",
    "Case",
    "Run",
    "Study",
    "cases_for",
    "check_tracking",
    "goal_state",
    "make_controller",
    "run_goal_study",
    "run_online_study",
    "run_study",
]
