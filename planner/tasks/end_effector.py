"""A final end-effector position: bounds on a frame's world position at the end."""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from ..errors import ProblemError, RobotError
from ..ocp import Constraint
from ..problem import Problem
from ..robot import Robot
from .entries import parse_entries


class EndPointTarget(NamedTuple):
    """A final end-effector target with fixed x and y."""

    frame: str
    xy: np.ndarray
    """(x, y) [m] in the world frame."""


def end_effector_constraint(
    problem: Problem, robot: Robot, x: ca.SX
) -> tuple[list[Constraint], EndPointTarget | None]:
    """The final constraint on ``task.final.end_effector`` (none without it) and the fixed (x, y)
    target it names, when x and y are both fixed."""
    ee = problem.task.final.end_effector
    if ee is None:
        return [], None
    try:
        fid = robot.frame_index(ee.frame)
    except RobotError as exc:
        raise ProblemError(f"field 'task.final.end_effector.frame': {exc}") from None
    entries = parse_entries(ee.position, ["x", "y", "z"], None, "task.final.end_effector.position")
    idx = [i for i, e in enumerate(entries) if e.lower > -np.inf or e.upper < np.inf]
    target = None
    if all(entries[i].value is not None for i in (0, 1)):
        target = EndPointTarget(ee.frame, np.array([entries[0].value, entries[1].value]))
    if not idx:
        return [], target
    p_all, _ = robot.casadi.frame_placement(x[: robot.nq])
    p = p_all[:, fid][idx]
    constraint = Constraint(
        ca.Function("end_effector", [x], [p]),
        np.array([entries[i].lower for i in idx]),
        np.array([entries[i].upper for i in idx]),
        "end_effector",
    )
    return [constraint], target
