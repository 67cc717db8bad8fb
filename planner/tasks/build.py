"""From a :class:`~planner.problem.Problem` and its :class:`~planner.robot.Robot` to an
:class:`~planner.ocp.OCP`, composed of small pieces: boundary conditions
(:mod:`.boundary`), an end-effector target (:mod:`.end_effector`), the objective
(:mod:`.objective`) and the passive-joint residual (:mod:`.residual`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import ProblemError, RobotError
from ..ocp import OCP
from ..problem import Problem
from ..robot import Robot
from .boundary import BoundaryValue, boundary_entries, fixed_values, wrap_constraints
from .brakes import (
    Brakes,
    brake_constraints,
    brake_torque_function,
    braked_dynamics,
    brakes_of,
    mode_phases,
)
from .checks import check_boundary_within_limits, check_final_rest_is_held
from .end_effector import EndPointTarget, end_effector_constraint, final_configuration_guess
from .entries import StateBound, bounds_of, guess_point
from .objective import objective
from .obstacles import check_boundary_clear, clearance_function, obstacle_constraints, scene_of
from .residual import passive_residual
from .robot_from_problem import problem_label


@dataclass
class TaskOCP:
    """An OCP with what the task layer needs to read its solutions back."""

    ocp: OCP
    robot: Robot
    nu: int
    """Robot inputs (the first nu OCP controls; then the brakes' controls, then slack variables)."""
    initial: list[StateBound]
    final: list[StateBound]
    x0_guess: np.ndarray
    xT_guess: np.ndarray
    u_bounds: tuple[np.ndarray, np.ndarray]
    """Bounds of the robot's inputs [N m]."""
    x_bounds: tuple[np.ndarray, np.ndarray]
    """Path bounds of x = [q; v] [rad, rad/s]."""
    boundary: list[BoundaryValue] = field(default_factory=list)
    """Fixed, non-wrapped entries (what verification checks at the ends)."""
    end_effector: EndPointTarget | None = None
    """Final end-effector target, when the task gives fixed (x, y)."""
    brakes: Brakes | None = None
    """Braked passive joints: their controls (tau_b, then the holds h) follow the robot's inputs."""
    brake_torque: ca.Function | None = None
    """(x, u) -> the brake torques [N m] (:func:`~planner.tasks.brakes.brake_torque_function`)."""

    def boundary_times(self, T: float) -> list[tuple[float, int, float]]:
        """The fixed entries as (time [s], state index, value) on a horizon [0, T]."""
        return [(0.0 if b.at == "initial" else T, b.index, b.value) for b in self.boundary]

    def with_torque_bound(self, bound: np.ndarray) -> TaskOCP:
        """This task with |u| <= bound [N m] on the robot's inputs (a new OCP; slacks unchanged)."""
        bound = np.asarray(bound, dtype=float)
        u_lower, u_upper = self.ocp.u_lower.copy(), self.ocp.u_upper.copy()
        u_lower[: self.nu], u_upper[: self.nu] = -bound, bound
        ocp = dataclasses.replace(self.ocp, u_lower=u_lower, u_upper=u_upper)
        return dataclasses.replace(self, ocp=ocp, u_bounds=(-bound.copy(), bound.copy()))

    def with_brake_relaxation(self, relaxation: float) -> TaskOCP:
        """This task with its brakes' dissipation bounded by ``relaxation`` [rad/s] (tau v /
        brake_torque; ``transcription.brake_relaxation``) instead of its own bound; the same task
        where it has no brakes or that bound already."""
        bound = float(relaxation)
        if all(c.name != "brake" or np.all(c.upper == bound) for c in self.ocp.path):
            return self
        path = [
            dataclasses.replace(c, upper=np.full(c.size, bound)) if c.name == "brake" else c
            for c in self.ocp.path
        ]
        return dataclasses.replace(self, ocp=dataclasses.replace(self.ocp, path=path))

    def with_robot_scaling(self) -> TaskOCP:
        """This task with its NLP variables scaled by the robot (``transcription.scaling: robot``,
        :func:`variable_scales`; the torques by the OCP's present bounds)."""
        x_scale, u_scale = variable_scales(self.robot, self.x0_guess, self.ocp.u_upper)
        return dataclasses.replace(self, ocp=dataclasses.replace(self.ocp, x_scale=x_scale, u_scale=u_scale))


def build_ocp(problem: Problem, robot: Robot) -> TaskOCP:
    """The OCP of a problem: dynamics, bounds, boundary conditions and costs.

    Raises:
        ProblemError: naming the problem file and the field (joint counts, wraps, frames).
    """
    label = problem_label(problem)
    try:
        return _compose(problem, robot)
    except (ProblemError, RobotError) as exc:
        message = str(exc)
        raise ProblemError(message if message.startswith(label) else f"{label}: {message}") from None


def path_bounds(problem: Problem, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of x = [q; v] along the path: the robot's position limits (the URDF's unless the
    problem file overrides them; +-inf where there is none) and its velocity limits.

    The problem file's ``position_limits`` are applied again here, so a robot built without
    :func:`~planner.tasks.load_robot` gets them too (for one that was, they are the same)."""
    nq = robot.nq
    lower, upper = np.full(2 * nq, -np.inf), np.full(2 * nq, np.inf)
    lower[:nq], upper[:nq] = robot.position_limits
    for j, name in enumerate(robot.joint_names):
        limits = problem.robot.joint_option(name, "position_limits")
        if isinstance(limits, str):  # "none": no position limit
            lower[j], upper[j] = -np.inf, np.inf
        elif limits is not None:
            lower[j], upper[j] = limits
    lower[nq:], upper[nq:] = -robot.velocity_limit, robot.velocity_limit
    return lower, upper


def horizon_of(problem: Problem) -> tuple[float | None, float]:
    """The fixed horizon (None: free) and the horizon guess [s]."""
    horizon = problem.horizon
    T = None if horizon.free else float(horizon.T)
    guess = horizon.guess or (
        T if T is not None else min(max(horizon.min, 0.5 * (horizon.min + horizon.max)), horizon.max)
    )
    return T, float(guess)


def variable_scales(robot: Robot, q0: np.ndarray, u_upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x_scale, u_scale) of the OCP: positions 1; every velocity 4 pi / P, P the slowest
    small-oscillation period about the initial configuration (twice the natural frequency: the
    peak speed of a swing of about 2 rad at that period), else the smallest finite velocity limit,
    else 1 rad/s; each control its finite upper bound (effort limit), else 1."""
    nq = robot.nq
    omega = robot.slowest_frequency(np.asarray(q0, dtype=float)[:nq])
    limits = np.array([robot.joints[j].velocity_limit for j in robot.joint_names], dtype=float)
    if omega is not None:
        v_scale = 2.0 * omega
    elif np.isfinite(limits).any():
        v_scale = float(np.min(limits[np.isfinite(limits)]))
    else:
        v_scale = 1.0
    bound = np.abs(np.asarray(u_upper, dtype=float))
    u_scale = np.where(np.isfinite(bound) & (bound > 0), bound, 1.0)
    return np.r_[np.ones(nq), np.full(nq, v_scale)], u_scale


def _compose(problem: Problem, robot: Robot) -> TaskOCP:
    robot.require_nq_equals_nv("planning")
    names, nq, nu = robot.joint_names, robot.nq, robot.nu
    initial, final = boundary_entries(problem, names)
    x_lower, x_upper = path_bounds(problem, robot)
    check_boundary_within_limits(robot, initial, x_lower, x_upper, "initial")
    check_boundary_within_limits(robot, final, x_lower, x_upper, "final")
    check_final_rest_is_held(robot, final, robot.effort_limit)
    scene = scene_of(problem, robot)
    clearance = None if scene is None else clearance_function(problem, robot, scene)
    for at, entries in (("initial", initial), ("final", final)):
        fixed = [e.value for e in entries[:nq]]
        check_boundary_clear(problem, scene, clearance, None if None in fixed else np.array(fixed), at)
    x = ca.SX.sym("x", 2 * nq)
    initial_constraints = wrap_constraints(initial, x, "initial_wrap")
    final_constraints = wrap_constraints(final, x, "final_wrap")
    ee_constraints, ee_target = end_effector_constraint(problem, robot, x)
    brakes = brakes_of(problem, robot)
    nb = 0 if brakes is None else brakes.count
    cost = objective(problem, robot, x, extra=2 * nb)
    hold = 1.0 if problem.task.modes else 0.0  # the holds of A phases; none when searched
    limits = brakes.limits if nb else np.zeros(0)
    u_lower, u_upper = cost.control_bounds(
        -robot.effort_limit,
        robot.effort_limit.copy(),
        (np.r_[-limits, np.zeros(nb)], np.r_[limits, np.full(nb, hold)]),
    )
    xdot = robot.dynamics(x, cost.u[:nu]) if brakes is None else braked_dynamics(robot, brakes, x, cost.u)
    dynamics = ca.Function("f", [x, cost.u], [xdot], ["x", "u"], ["xdot"])
    brake_path = (
        []
        if brakes is None
        else brake_constraints(robot, brakes, x, cost.u, problem.transcription.brake_relaxation)
    )
    brake_torque = None if brakes is None else brake_torque_function(robot, brakes, x, cost.u)
    T, T_guess = horizon_of(problem)
    (x0_lower, x0_upper), (xT_lower, xT_upper) = bounds_of(initial), bounds_of(final)
    ocp = OCP(
        dynamics=dynamics,
        x_lower=x_lower,
        x_upper=x_upper,
        u_lower=u_lower,
        u_upper=u_upper,
        x0_lower=x0_lower,
        x0_upper=x0_upper,
        xT_lower=xT_lower,
        xT_upper=xT_upper,
        running_costs=cost.running,
        weights=cost.weights,
        initial=initial_constraints,
        final=final_constraints + ee_constraints,
        path=cost.path + brake_path + obstacle_constraints(problem, clearance, x, cost.u),
        T=T,
        T_bounds=(float(problem.horizon.min), float(problem.horizon.max)),
        T_guess=T_guess,
        residual=passive_residual(robot, x, cost.u, brakes, brake_torque),
        state_names=[f"q_{n}" for n in names] + [f"v_{n}" for n in names],
        control_names=[f"u_{n}" for n in robot.actuated]
        + [f"brake_{n}" for n in (brakes.joints if brakes is not None else [])]
        + [f"hold_{n}" for n in (brakes.joints if brakes is not None else [])]
        + [f"slack{i}" for i in range(2 * cost.slack)],
        phases=mode_phases(problem, robot, brakes, 2 * nq, cost.u.numel()),
        halving_controls=None if nb == 0 else np.r_[np.ones(nu), np.zeros(2 * nb), np.ones(2 * cost.slack)],
    )
    x0_guess, xT_guess = guess_point(initial), guess_point(final)
    if problem.transcription.scaling == "robot":
        ocp.x_scale, ocp.u_scale = variable_scales(robot, x0_guess, u_upper)
    xT_guess[:nq] = final_configuration_guess(
        problem, robot, final, xT_guess[:nq], x0_guess[:nq], (x_lower, x_upper)
    )
    return TaskOCP(
        ocp=ocp,
        robot=robot,
        nu=nu,
        initial=initial,
        final=final,
        x0_guess=x0_guess,
        xT_guess=xT_guess,
        u_bounds=(u_lower[:nu], u_upper[:nu]),
        x_bounds=(x_lower, x_upper),
        boundary=fixed_values(initial, final),
        end_effector=ee_target,
        brakes=brakes,
        brake_torque=brake_torque,
    )
