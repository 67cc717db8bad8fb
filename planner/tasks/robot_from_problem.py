"""The robot of a problem: loaded once, with the problem's actuation, gravity and joint options."""

from __future__ import annotations

from .. import robots
from ..errors import ProblemError, RobotError
from ..problem import Problem
from ..robot import JOINT_OPTIONS, Robot
from ..robots.flexible import FlexibleJoint, with_flexible_joints


def problem_label(problem: Problem) -> str:
    """The problem's file, for error messages (``problem`` for one built in Python)."""
    return str(problem.path) if problem.path is not None else "problem"


def load_robot(problem: Problem) -> Robot:
    """The problem's robot with its actuation and joint options (errors name the file and field).

    The URDF is parsed once: the robot is loaded with its actuation and gravity, then the joint
    options (``robot.joints`` over ``robot.all_joints``) are applied to the same model. Flexible
    joints (``robot.flexible``) are split into motor and spring first (a URDF of their own, parsed
    once more), so the joint options may name the springs (``<joint>_spring``).
    """
    spec = problem.robot
    name = str(problem.resolve(spec.name)) if spec.name.endswith(".urdf") else spec.name
    label = problem_label(problem)
    base: dict = {}
    if spec.gravity is not None:
        base["gravity"] = spec.gravity
    try:
        robot = robots.load(name, **base)
    except RobotError as exc:
        raise ProblemError(f"{label}: field 'robot.name': {exc}") from None
    for joint in spec.actuated or []:
        if joint not in robot.joint_names:
            raise ProblemError(
                f"{label}: field 'robot.actuated': unknown joint '{joint}'; joints are {robot.joint_names}"
            )
    actuated = spec.actuated
    if spec.flexible:
        if actuated is not None:
            robot, actuated = _actuated(robot, actuated, label), None
        try:
            robot = with_flexible_joints(
                robot,
                {j: FlexibleJoint(f.rotor_inertia, f.stiffness, f.damping) for j, f in spec.flexible.items()},
            )
        except RobotError as exc:
            raise ProblemError(f"{label}: field 'robot.flexible': {exc}") from None
    names = robot.joint_names
    for joint in spec.joints:
        if joint not in names:
            raise ProblemError(f"{label}: field 'robot.joints.{joint}': unknown joint; joints are {names}")
    options: dict = {}
    for option in JOINT_OPTIONS:
        values = {j: spec.joint_option(j, option) for j in names}
        values = {j: v for j, v in values.items() if v is not None}
        if values:
            options[option] = values
    try:
        return robot.with_options(actuated, **options)
    except RobotError as exc:
        raise ProblemError(f"{label}: field 'robot': {exc}") from None


def _actuated(robot: Robot, actuated: list[str], label: str) -> Robot:
    """The robot with the problem's actuation (before its flexible joints are split)."""
    try:
        return robot.with_options(actuated)
    except RobotError as exc:
        raise ProblemError(f"{label}: field 'robot.actuated': {exc}") from None
