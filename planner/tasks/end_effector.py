"""A final end-effector position: bounds on a frame's world position at the end."""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np
from scipy.optimize import least_squares

from ..errors import ProblemError, RobotError
from ..ocp import Constraint
from ..problem import Problem
from ..robot import Robot
from .entries import StateBound, parse_entries


class EndPointTarget(NamedTuple):
    """A final end-effector target with fixed x and y."""

    frame: str
    xy: np.ndarray
    """(x, y) [m] in the world frame."""


def _position_entries(ee) -> list[StateBound]:
    """The x, y, z entries of ``task.final.end_effector.position``."""
    return parse_entries(ee.position, ["x", "y", "z"], None, "task.final.end_effector.position")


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
    entries = _position_entries(ee)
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


def final_configuration_guess(
    problem: Problem,
    robot: Robot,
    final: list[StateBound],
    q_guess: np.ndarray,
    q_start: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
) -> np.ndarray:
    """The final configuration of the guesses when ``task.final.end_effector`` bounds the frame's
    position and some final angles are free (no value, no bounds of their own): those angles
    solved (``scipy.optimize.least_squares`` on Pinocchio's frame placement, within the position
    bounds) so that the frame meets the target box, nearest to the initial configuration
    ``q_start`` among the starts tried; the other final angles stay. Without such a target, or
    when no start meets it to 1e-9 m, ``q_guess`` unchanged (the OCP still holds the constraint;
    only its guesses start elsewhere)."""
    ee = problem.task.final.end_effector
    free = np.array(
        [e.value is None and not (np.isfinite(e.lower) or np.isfinite(e.upper)) for e in final[: robot.nq]]
    )
    if ee is None or not free.any():
        return q_guess
    entries = _position_entries(ee)
    lower = np.array([e.lower for e in entries])
    upper = np.array([e.upper for e in entries])
    box = np.isfinite(lower) | np.isfinite(upper)
    if not box.any():
        return q_guess
    lo, hi = bounds[0][: robot.nq][free], bounds[1][: robot.nq][free]

    def q_of(z: np.ndarray) -> np.ndarray:
        q = np.array(q_guess, dtype=float)
        q[free] = z
        return q

    def outside(z: np.ndarray) -> np.ndarray:
        p = robot.frame_placement_numeric(q_of(z), ee.frame)[0]
        return (np.maximum(lower - p, 0.0) + np.minimum(upper - p, 0.0))[box]

    best = None
    for start in (np.asarray(q_start, dtype=float)[free], np.asarray(q_guess, dtype=float)[free]):
        for nudge in (0.0, 0.5, -0.5):  # a start at a singular configuration (a stretched arm) moves
            z0 = np.clip(start + nudge, lo, hi)
            found = least_squares(outside, z0, bounds=(lo, hi), xtol=1e-14, ftol=1e-14, gtol=1e-14)
            distance = float(np.linalg.norm(found.x - np.asarray(q_start, dtype=float)[free]))
            meets = np.max(np.abs(outside(found.x)), initial=0.0) <= 1e-9
            if meets and (best is None or distance < best[0]):
                best = (distance, found.x)
    return q_guess if best is None else q_of(best[1])
