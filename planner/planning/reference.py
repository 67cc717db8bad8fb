"""The reference a closed-loop study tracks: the problem planned within a fraction of its torque
limits (``verify.plan_torque_fraction``), so that the tracking controller has a margin."""

from __future__ import annotations

from ..problem import Problem
from ..robot import Robot
from .pipeline import plan
from .result import PlanResult


def with_torque_fraction(problem: Problem, fraction: float) -> Problem:
    """A copy of the problem whose effort limits, brake torques (the brakes' margin, which a
    controller can spend where the plan slips) and the rewinding's torque cap are scaled by
    ``fraction``; the copy is validated like the file."""
    if fraction >= 1.0:
        return problem
    scaled = problem.model_copy(deep=True)
    for joint in scaled.robot.joints.values():
        if isinstance(joint.effort_limit, float):  # not 'none'
            joint.effort_limit = joint.effort_limit * fraction
        if joint.brake_torque is not None:
            joint.brake_torque = joint.brake_torque * fraction
    every = scaled.robot.all_joints
    if every is not None and isinstance(every.effort_limit, float):
        every.effort_limit = every.effort_limit * fraction
    if every is not None and every.brake_torque is not None:
        every.brake_torque = every.brake_torque * fraction
    rw = scaled.initial_guess.rewinding
    if rw.max_torque is not None:
        rw.max_torque = rw.max_torque * fraction
    return scaled


def plan_reference(problem: Problem, robot: Robot | None = None) -> PlanResult:
    """Plan the problem's reference, within ``verify.plan_torque_fraction`` of the limits.
    ``robot``: the problem's own robot (used when the fraction is 1: the limits are unchanged)."""
    fraction = problem.verify.plan_torque_fraction
    scaled = with_torque_fraction(problem, fraction)
    return plan(scaled, robot=robot if scaled is problem else None)


plan_for_study = plan_reference
"""The former name of :func:`plan_reference`."""
