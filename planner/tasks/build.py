"""From a :class:`~planner.problem.Problem` to a robot and an :class:`~planner.ocp.OCP`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .. import robots
from ..errors import ProblemError, RobotError
from ..ocp import OCP, Constraint
from ..problem import Bounded, EntryField, Problem
from ..robot import JOINT_OPTIONS, Robot


def load_robot(problem: Problem) -> Robot:
    """The problem's robot with its actuation and joint options (errors name the field)."""
    spec = problem.robot
    name = str(problem.resolve(spec.name)) if spec.name.endswith(".urdf") else spec.name
    label = _label(problem)
    try:
        joint_names = robots.load(name).joint_names
    except RobotError as exc:
        raise ProblemError(f"{label}: field 'robot.name': {exc}") from None
    for joint in spec.joints:
        if joint not in joint_names:
            raise ProblemError(
                f"{label}: field 'robot.joints.{joint}': unknown joint; joints are {joint_names}"
            )
    for joint in spec.actuated or []:
        if joint not in joint_names:
            raise ProblemError(
                f"{label}: field 'robot.actuated': unknown joint '{joint}'; joints are {joint_names}"
            )
    options: dict = {}
    if spec.actuated is not None:
        options["actuated"] = spec.actuated
    if spec.gravity is not None:
        options["gravity"] = spec.gravity
    for option in JOINT_OPTIONS:
        values = {}
        for joint in joint_names:
            value = getattr(spec.joints[joint], option) if joint in spec.joints else None
            if value is None and spec.all_joints is not None:
                value = getattr(spec.all_joints, option)
            if value is not None:
                values[joint] = value
        if values:
            options[option] = values
    try:
        return robots.load(name, **options)
    except RobotError as exc:
        raise ProblemError(f"{label}: field 'robot': {exc}") from None


def _label(problem: Problem) -> str:
    return str(problem.path) if problem.path is not None else "problem"


@dataclass
class Entry:
    """One state entry: fixed value (maybe modulo 2 pi), bounds, or free."""

    value: float | None = None
    lower: float = -math.inf
    upper: float = math.inf
    wrap: bool = False


def parse_entries(
    field: EntryField | None, names: list[str], default: float | None, where: str
) -> list[Entry]:
    """Per-joint entries from a problem field (mapping by name, list, or one value)."""
    if field is None:
        raw = [default if default is not None else "free"] * len(names)
    elif isinstance(field, dict):
        unknown = [k for k in field if k not in names]
        if unknown:
            raise ProblemError(f"field '{where}.{unknown[0]}': unknown joint; joints are {names}")
        raw = [field.get(n, default if default is not None else "free") for n in names]
    elif isinstance(field, list):
        if len(field) != len(names):
            raise ProblemError(
                f"field '{where}': expected {len(names)} entries (joints {names}), got {len(field)}"
            )
        raw = list(field)
    else:
        raw = [field] * len(names)
    out = []
    for value in raw:
        if value == "free":
            out.append(Entry())
        elif isinstance(value, Bounded):
            if value.value is not None:
                out.append(Entry(value=value.value, lower=value.value, upper=value.value, wrap=value.wrap))
            else:
                lo = -math.inf if value.min is None else value.min
                hi = math.inf if value.max is None else value.max
                out.append(Entry(lower=lo, upper=hi))
        else:
            v = float(value)
            out.append(Entry(value=v, lower=v, upper=v))
    return out


@dataclass
class TaskOCP:
    """An OCP with what the task layer needs to read its solutions back."""

    ocp: OCP
    robot: Robot
    nu: int
    """Robot inputs (the first nu OCP controls; the rest are slack variables)."""
    initial: list[Entry]
    final: list[Entry]
    x0_guess: np.ndarray
    xT_guess: np.ndarray
    u_bounds: tuple[np.ndarray, np.ndarray]
    x_bounds: tuple[np.ndarray, np.ndarray]
    boundary: list[tuple[str, int, float]] = field(default_factory=list)
    """Fixed, non-wrapped entries as ("initial" | "final", state index, value)."""
    end_effector: tuple[str, np.ndarray] | None = None
    """Final end-effector target: (frame, fixed (x, y) [m]), when the task gives one."""


def build_ocp(problem: Problem, robot: Robot) -> TaskOCP:
    """The OCP of a problem: dynamics, bounds, boundary conditions and costs.

    Raises:
        ProblemError: naming the problem file and the field (joint counts, wraps, frames).
    """
    label = _label(problem)
    try:
        return _build_ocp(problem, robot)
    except (ProblemError, RobotError) as exc:
        message = str(exc)
        raise ProblemError(message if message.startswith(label) else f"{label}: {message}") from None


def _build_ocp(problem: Problem, robot: Robot) -> TaskOCP:
    robot._require_nq_equals_nv("planning")
    names, nq, nu = robot.joint_names, robot.nq, robot.nu
    task = problem.task
    q0 = parse_entries(task.initial.q, names, None, "task.initial.q")
    v0 = parse_entries(task.initial.v, names, 0.0, "task.initial.v")
    qT = parse_entries(task.final.q, names, None, "task.final.q")
    vT = parse_entries(task.final.v, names, 0.0, "task.final.v")
    initial, final = q0 + v0, qT + vT
    for kind, entries in (("initial", initial), ("final", final)):
        if any(e.wrap for e in entries[nq:]):
            raise ProblemError(f"field 'task.{kind}.v': wrap applies to angles only")

    # path bounds: joint limits and effort limits
    x_lower, x_upper = np.full(2 * nq, -np.inf), np.full(2 * nq, np.inf)
    for j, name in enumerate(names):
        spec = problem.robot.joints.get(name)
        limits = spec.position_limits if spec is not None and spec.position_limits is not None else None
        if limits is None and problem.robot.all_joints is not None:
            limits = problem.robot.all_joints.position_limits
        if limits is not None:
            x_lower[j], x_upper[j] = limits
    x_lower[nq:], x_upper[nq:] = -robot.velocity_limit, robot.velocity_limit
    u_upper = robot.effort_limit.copy()
    u_lower = -u_upper

    def bounds(entries: list[Entry]) -> tuple[np.ndarray, np.ndarray]:
        lo = np.array([-np.inf if e.wrap else e.lower for e in entries])
        hi = np.array([np.inf if e.wrap else e.upper for e in entries])
        return lo, hi

    x0_lower, x0_upper = bounds(initial)
    xT_lower, xT_upper = bounds(final)
    x = ca.SX.sym("x", 2 * nq)

    def wrapped(entries: list[Entry], name: str) -> list[Constraint]:
        idx = [i for i, e in enumerate(entries) if e.wrap]
        if not idx:
            return []
        target = np.array([entries[i].value for i in idx])
        d = x[idx] - ca.DM(target)
        # sin(q - q*) = 0 and cos(q - q*) >= 0: q = q* + 2 pi k, smooth and well conditioned
        g = ca.vertcat(ca.sin(d), ca.cos(d))
        n = len(idx)
        return [
            Constraint(
                ca.Function(name, [x], [g]),
                np.r_[np.zeros(n), np.zeros(n)],
                np.r_[np.zeros(n), np.full(n, np.inf)],
                name,
            )
        ]

    initial_constraints = wrapped(initial, "initial_wrap")
    final_constraints = wrapped(final, "final_wrap")
    ee = task.final.end_effector
    ee_target = None
    if ee is not None:
        try:
            fid = robot.frame_index(ee.frame)
        except RobotError as exc:
            raise ProblemError(f"field 'task.final.end_effector.frame': {exc}") from None
        entries = parse_entries(ee.position, ["x", "y", "z"], None, "task.final.end_effector.position")
        idx = [i for i, e in enumerate(entries) if e.lower > -np.inf or e.upper < np.inf]
        if all(entries[i].value is not None for i in (0, 1)):
            ee_target = (ee.frame, np.array([entries[0].value, entries[1].value]))
        if idx:
            p_all, _ = robot.casadi.frame_placement(x[:nq])
            p = p_all[:, fid][idx]
            final_constraints.append(
                Constraint(
                    ca.Function("end_effector", [x], [p]),
                    np.array([entries[i].lower for i in idx]),
                    np.array([entries[i].upper for i in idx]),
                    "end_effector",
                )
            )

    # controls: robot inputs, plus slack pairs for the actuator work |u v|
    objective = problem.objective
    n_slack = nu if objective.energy > 0 else 0
    n_controls = nu + 2 * n_slack
    u = ca.SX.sym("u", n_controls)
    xdot = robot.dynamics(x, u[:nu])
    dynamics = ca.Function("f", [x, u], [xdot], ["x", "u"], ["xdot"])
    running = {}
    path = []
    if objective.effort > 0 or problem.continuation.effort_weights or objective.time > 0:
        running["effort"] = ca.Function("effort", [x, u], [ca.sumsqr(u[:nu])])
    if n_slack:
        v_act = x[nq:][robot.actuated_v.tolist()]
        s_plus, s_minus = u[nu : nu + n_slack], u[nu + n_slack :]
        running["energy"] = ca.Function("energy", [x, u], [ca.sum1(s_plus + s_minus)])
        path.append(
            Constraint(
                ca.Function("power_split", [x, u], [u[:nu] * v_act - s_plus + s_minus]), 0.0, 0.0, "power"
            )
        )
        u_lower = np.r_[u_lower, np.zeros(2 * n_slack)]
        u_upper = np.r_[u_upper, np.full(2 * n_slack, np.inf)]
    weights = {"time": objective.time, "effort": objective.effort, "energy": objective.energy}
    weights = {k: v for k, v in weights.items() if k == "time" or k in running}

    # residual for mesh refinement: passive-joint torque of the polynomial's (q, v, v')
    xd = ca.SX.sym("xdot", 2 * nq)
    q, v, a = x[:nq], x[nq:], xd[nq:]
    tau = ca.mtimes(ca.DM(robot.B), u[:nu]) + robot.passive_torque(q, v)
    r = robot.casadi.inverse_dynamics(q, v, a) - tau
    residual = ca.Function(
        "residual", [x, xd, u], [r[robot.passive_v.tolist()] if len(robot.passive_v) else ca.SX(0, 1)]
    )

    horizon = problem.horizon
    T = None if horizon.free else float(horizon.T)
    T_guess = horizon.guess or (
        T if T is not None else min(max(horizon.min, 0.5 * (horizon.min + horizon.max)), horizon.max)
    )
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
        running_costs=running,
        weights=weights,
        initial=initial_constraints,
        final=final_constraints,
        path=path,
        T=T,
        T_bounds=(float(horizon.min), float(horizon.max)),
        T_guess=float(T_guess),
        residual=residual,
        state_names=[f"q_{n}" for n in names] + [f"v_{n}" for n in names],
        control_names=[f"u_{n}" for n in robot.actuated] + [f"slack{i}" for i in range(2 * n_slack)],
    )

    def guess_point(entries: list[Entry]) -> np.ndarray:
        out = []
        for e in entries:
            if e.value is not None:
                out.append(e.value)
            elif np.isfinite(e.lower) and np.isfinite(e.upper):
                out.append(0.5 * (e.lower + e.upper))
            elif np.isfinite(e.lower):
                out.append(e.lower)
            elif np.isfinite(e.upper):
                out.append(e.upper)
            else:
                out.append(0.0)
        return np.array(out)

    boundary = [("initial", i, e.value) for i, e in enumerate(initial) if e.value is not None and not e.wrap]
    boundary += [("final", i, e.value) for i, e in enumerate(final) if e.value is not None and not e.wrap]
    return TaskOCP(
        ocp=ocp,
        robot=robot,
        nu=nu,
        initial=initial,
        final=final,
        x0_guess=guess_point(initial),
        xT_guess=guess_point(final),
        u_bounds=(u_lower[:nu], u_upper[:nu]),
        x_bounds=(x_lower, x_upper),
        boundary=boundary,
        end_effector=ee_target,
    )
