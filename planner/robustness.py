"""A problem file's closed-loop robustness study, end to end (what ``planner verify`` runs): load
the robot once, plan the reference once (:func:`planner.planning.plan_reference`), then run the
study on it (:func:`planner.closed_loop.run_study`)."""

from __future__ import annotations

import numpy as np

from .closed_loop import (
    GOAL_CONTROLLERS,
    ONLINE_CONTROLLERS,
    Study,
    check_tracking,
    run_goal_study,
    run_online_study,
    run_study,
)
from .errors import PlanningError, ProblemError
from .planning import PlanResult, plan_reference
from .problem import Problem
from .tasks import TaskOCP, build_ocp, load_robot


def robustness(
    problem: Problem,
    *,
    controllers: list[str] | None = None,
    case_sets: list[str] | None = None,
    progress: bool = False,
    executor=None,
) -> Study:
    """Plan the problem's reference (unless its controllers plan online or steer to the final state
    by their own law), then simulate every
    controller in every case of its verify section (or of ``controllers`` / ``case_sets``);
    ``executor``: where the runs of a planned reference go (:func:`planner.closed_loop.run_study`)."""
    robot = load_robot(problem)
    names = controllers or problem.verify.controllers
    if any(n in ONLINE_CONTROLLERS for n in names):
        task = build_ocp(problem, robot)
        if task.end_effector is None:
            raise ProblemError(
                f"verify.controllers: {names} need task.final.end_effector with fixed x and y [m]"
            )
        return run_online_study(
            problem, robot, task.x0_guess.copy(), task.end_effector, controllers=names, case_sets=case_sets
        )
    if any(n in GOAL_CONTROLLERS for n in names):  # steer to the final state: nothing to plan
        task = build_ocp(problem, robot)
        return run_goal_study(
            problem, robot, task.x0_guess.copy(), task.xT_guess.copy(), controllers=names, case_sets=case_sets
        )
    check_tracking(problem, robot, names)  # a wrong Q fails here, not after the plan
    planned = plan_reference(problem, robot)
    if not planned.solved:
        raise PlanningError(f"verify: the reference could not be planned ({planned.reason})")
    if problem.verify.reference == "rewinding":
        if planned.rewinding is None:
            raise ProblemError("verify.reference: rewinding needs initial_guess type rewinding")
        reference = planned.rewinding.trajectory
        x0 = reference.state(reference.t0)[0]
    else:
        reference = planned.trajectory
        x0 = initial_state(planned.task, reference)
    study = run_study(
        problem,
        robot,
        reference,
        x0=x0,
        controllers=names,
        case_sets=case_sets,
        progress=progress,
        executor=executor,
    )
    study.plan = planned
    return study


def initial_state(task: TaskOCP, reference) -> np.ndarray:
    """The study's start: the task's fixed initial entries, the reference's start elsewhere."""
    fixed = [e.value is not None for e in task.initial]
    return np.where(fixed, task.x0_guess, reference.state(reference.t0)[0])


__all__ = ["PlanResult", "initial_state", "robustness"]
