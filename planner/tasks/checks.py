"""Checks of a task before any solve: what no solver can fix is reported at once, naming the
joint, the value and the limit (``planner validate`` and the start of ``planner solve``)."""

from __future__ import annotations

import numpy as np

from ..errors import ProblemError
from ..robot import Robot
from .entries import StateBound

TOLERANCE = 1e-12
"""Slack of the comparisons [rad, rad/s, N m]: a boundary value 3e-8 outside a limit is outside."""


def check_boundary_within_limits(
    robot: Robot, entries: list[StateBound], lower: np.ndarray, upper: np.ndarray, where: str
) -> None:
    """Every fixed boundary entry inside the path bounds: the robot's position and velocity limits
    (the URDF's, or the problem file's where it sets them)."""
    nq = robot.nq
    for i, e in enumerate(entries):
        if e.value is None or e.wrap:
            continue
        joint = robot.joint_names[i % nq]
        kind, unit = ("q", "rad") if i < nq else ("v", "rad/s")
        if e.value < lower[i] - TOLERANCE or e.value > upper[i] + TOLERANCE:
            limit = "position_limits" if i < nq else "velocity_limit"
            raise ProblemError(
                f"field 'task.{where}.{kind}.{joint}': {e.value:.10g} {unit} is outside the {limit} of joint "
                f"'{joint}' [{lower[i]:.10g}, {upper[i]:.10g}] {unit} (from the URDF unless "
                f"robot.joints.{joint}.{limit} sets it)"
            )


def check_final_rest_is_held(robot: Robot, final: list[StateBound], u_bound: np.ndarray) -> None:
    """A final state fixed at rest must be an equilibrium the actuators can hold: no torque needed
    at a passive joint, and at most the effort limit at an actuated one (gravity and springs)."""
    nq = robot.nq
    if any(e.value is None for e in final) or any(e.value != 0.0 for e in final[nq:]):
        return
    q = np.array([e.value for e in final[:nq]])
    hold = robot.static_torque_numeric(q)
    for i in robot.passive_v:
        if abs(hold[i]) > 1e-9 * max(1.0, float(np.max(np.abs(hold)))):
            raise ProblemError(
                f"field 'task.final.q': the final rest state is not an equilibrium: passive joint "
                f"'{robot.joint_names[i]}' would need {hold[i]:.4g} N m to stay at rest"
            )
    for k, i in enumerate(robot.actuated_v):
        if abs(hold[i]) > u_bound[k] + TOLERANCE:
            raise ProblemError(
                f"field 'task.final.q': holding the final rest state needs {abs(hold[i]):.4g} N m at joint "
                f"'{robot.joint_names[i]}', above its effort limit {u_bound[k]:.4g} N m"
            )
