"""A trajectory file (``initial_guess.path``) as the guess."""

from __future__ import annotations

from ..errors import ProblemError
from ..ocp.guess import from_trajectory
from ..trajectory import Trajectory
from .base import GuessRequest, Provided


def provide(request: GuessRequest) -> Provided:
    problem, task = request.problem, request.task
    traj = Trajectory.from_csv(problem.resolve(problem.initial_guess.path))
    if traj.joint_names != task.robot.joint_names:
        raise ProblemError(
            f"field 'initial_guess.path': the CSV joints {traj.joint_names} differ from the robot's "
            f"{task.robot.joint_names}"
        )
    return Provided([from_trajectory(traj, task.ocp.nu, "csv")])
