"""Fixed-horizon plans whose torques start and end at zero: a smooth start from rest and a smooth stop.

The transcriptions hold the torque constant on each interval, so a plan from rest starts with
u(0+) != 0 and the joint accelerations jump from zero at t = 0 (and to zero at t = T). Here the
torques become states and their rates w = u' [N m/s] the controls:

    x_s = [q; v; u],   x_s' = [v; ddq(q, v, B u + tau_passive); w],   u(0) = u(T) = 0,

minimizing  w_effort int |u|^2 dt + r int |w|^2 dt  (r [s^2]). Torques and accelerations are
then continuous and vanish at both ends. Everything else (joint, velocity and torque limits,
boundary conditions, the end-effector condition, the passive-joint residual for mesh refinement)
is the problem's own OCP from :func:`~planner.tasks.build.build_ocp`; the torque limits become
bounds on the torque states.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.interpolate import PPoly

from ..errors import ProblemError
from ..ocp import OCP, Constraint, SolverSettings, make_transcription
from ..ocp.guess import Guess
from ..ocp.solve import OCPSolution, OCPSolver, uniform_fractions
from ..problem import Problem
from ..trajectory import Trajectory, Verification, verify
from .build import TaskOCP, build_ocp, load_robot
from .pipeline import refine_mesh


def with_torque_states(task: TaskOCP, rate_weight: float) -> OCP:
    """The task's fixed-horizon OCP with the torques as states (see the module docstring).

    Raises:
        ProblemError: a free final time, a time cost or an energy objective (slack controls).
    """
    ocp = task.ocp
    if ocp.T is None or ocp.weights.get("time", 0.0) > 0:
        raise ProblemError("smooth ends: needs a fixed horizon (horizon.T) and no time cost")
    if ocp.nu != task.nu:
        raise ProblemError("smooth ends: the energy objective (slack controls) is not supported; use effort")
    if rate_weight < 0:
        raise ProblemError(f"smooth ends: the torque-rate weight must be >= 0 [s^2], got {rate_weight}")
    nx, nu = ocp.nx, task.nu
    X, W, Xd = ca.SX.sym("x", nx + nu), ca.SX.sym("w", nu), ca.SX.sym("xdot", nx + nu)
    x, u = X[:nx], X[nx:]

    def lifted(c: Constraint) -> Constraint:
        return Constraint(ca.Function(c.name or "boundary", [X], [c.function(x)]), c.lower, c.upper, c.name)

    zeros = np.zeros(nu)
    return OCP(
        dynamics=ca.Function("f", [X, W], [ca.vertcat(ocp.dynamics(x, u), W)], ["x", "u"], ["xdot"]),
        x_lower=np.r_[ocp.x_lower, ocp.u_lower],
        x_upper=np.r_[ocp.x_upper, ocp.u_upper],
        u_lower=np.full(nu, -np.inf),
        u_upper=np.full(nu, np.inf),
        x0_lower=np.r_[ocp.x0_lower, zeros],
        x0_upper=np.r_[ocp.x0_upper, zeros],
        xT_lower=np.r_[ocp.xT_lower, zeros],
        xT_upper=np.r_[ocp.xT_upper, zeros],
        running_costs={
            "effort": ca.Function("effort", [X, W], [ca.sumsqr(u)]),
            "rate": ca.Function("rate", [X, W], [ca.sumsqr(W)]),
        },
        weights={"effort": ocp.weights.get("effort", 1.0) or 1.0, "rate": float(rate_weight)},
        initial=[lifted(c) for c in ocp.initial],
        final=[lifted(c) for c in ocp.final],
        T=ocp.T,
        residual=ca.Function("residual", [X, Xd, W], [ocp.residual(x, Xd[:nx], u)])
        if ocp.residual is not None
        else None,
        state_names=[*ocp.state_names, *ocp.control_names[:nu]],
        control_names=[f"rate_{n}" for n in ocp.control_names[:nu]],
    )


@dataclass
class SmoothPlan:
    """A solve of :func:`smooth_rest_to_rest`."""

    task: TaskOCP
    solution: OCPSolution
    trajectory: Trajectory
    """q, v from the state polynomial; u = the torque states (continuous, zero at both ends)."""
    verification: Verification

    @property
    def solved(self) -> bool:
        return self.solution.success and self.verification.ok


def smooth_rest_to_rest(
    problem: Problem, *, rate_weight: float = 1e-2, guess: Trajectory | None = None
) -> SmoothPlan:
    """Solve a fixed-horizon problem with torques that start and end at zero.

    Uses the problem's transcription (intervals, degree, mesh refinement), solver and
    verification settings.

    Args:
        rate_weight: r, the weight of int |u'|^2 dt relative to the effort [s^2].
        guess: a trajectory to start from (e.g. the problem's own plan); default: the straight
            line between the boundary guesses at rest with zero torque.
    """
    robot = load_robot(problem)
    task = build_ocp(problem, robot)
    ocp = with_torque_states(task, rate_weight)
    tr, s = problem.transcription, problem.solver
    nx, nu, T = task.ocp.nx, task.nu, float(task.ocp.T)
    if guess is None:
        x0, xT = task.x0_guess, task.xT_guess

        def state(t):
            r = np.clip(np.atleast_1d(t) / T, 0.0, 1.0)[:, None]
            x = x0 + r * (xT - x0)
            x[:, nx // 2 :] = (xT - x0)[: nx // 2] / T
            return np.hstack([x, np.zeros((len(r), nu))])
    else:

        def state(t):
            t = np.atleast_1d(t) + guess.t0
            return np.hstack([guess.state(t), guess.u(t)])

    start = Guess(state, lambda t: np.zeros((len(np.atleast_1d(t)), nu)), T, "smooth guess")
    method = make_transcription(tr.method, tr.degree, tr.rk4_steps)
    solver = OCPSolver(
        ocp,
        method,
        SolverSettings(s.name, s.max_iterations, s.tolerance, dict(s.options)),
        label=f"{problem.name} (smooth ends)",
    )
    solution = solver.solve(start, uniform_fractions(tr.intervals))
    if solution.success and tr.mesh_refinement is not None:
        solution = refine_mesh(solver, solution, tr)
    pp = solution.state_pp()
    trajectory = Trajectory(
        PPoly(pp.c[:, :, :nx], pp.x),
        PPoly(pp.c[:, :, nx:], pp.x),
        joint_names=robot.joint_names,
        actuated=robot.actuated,
        B=robot.B,
        passive_torque=robot.passive_torque_numeric,
        knots=solution.breaks,
    )
    vspec = problem.outputs.verification
    verification = verify(
        trajectory,
        robot,
        per_interval=vspec.samples_per_interval,
        u_bounds=task.u_bounds,
        x_bounds=task.x_bounds,
        boundary=[(0.0 if where == "initial" else T, i, value) for where, i, value in task.boundary],
        passive_tolerance=vspec.passive_residual,
        bound_tolerance=vspec.bounds,
    )
    return SmoothPlan(task, solution, trajectory, verification)
