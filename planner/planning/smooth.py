"""Fixed-horizon plans whose torques start and end at zero: a smooth start from rest and a smooth stop.

The transcriptions hold the torque constant on each interval, so a plan from rest starts with
u(0+) != 0 and the joint accelerations jump from zero at t = 0 (and to zero at t = T). Here the
torques become states and their rates w = u' [N m/s] the controls
(:func:`planner.tasks.with_torque_states`):

    x_s = [q; v; u],   x_s' = [v; ddq(q, v, B u + tau_passive); w],   u(0) = u(T) = 0,

minimizing  w_effort int |u|^2 dt + r int |w|^2 dt  (r [s^2]). Torques and accelerations are
then continuous and vanish at both ends. Everything else (joint, velocity and torque limits,
boundary conditions, the end-effector condition, the passive-joint residual for mesh refinement)
is the problem's own OCP from :func:`~planner.tasks.build_ocp`; the torque limits become
bounds on the torque states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PPoly

from ..ocp.guess import Guess
from ..ocp.solve import OCPSolution, OCPSolver
from ..problem import Problem
from ..tasks import TaskOCP, build_ocp, load_robot, with_torque_states
from ..trajectory import Trajectory
from .steps import Planned, solve_refine_verify, solver_settings, transcription_of


@dataclass
class SmoothPlan(Planned):
    """A solve of :func:`smooth_rest_to_rest`: its trajectory has q, v from the state polynomial
    and u = the torque states (continuous, zero at both ends)."""

    task: TaskOCP | None = None


def _torque_state_trajectory(task: TaskOCP, solution: OCPSolution) -> Trajectory:
    """q, v from the lifted state polynomial; u = its torque states."""
    nx, pp = task.ocp.nx, solution.state_pp()
    return Trajectory.of_robot_pp(
        task.robot, PPoly(pp.c[:, :, :nx], pp.x), PPoly(pp.c[:, :, nx:], pp.x), solution.breaks
    )


def _start(task: TaskOCP, guess: Trajectory | None) -> Guess:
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

    return Guess(state, lambda t: np.zeros((len(np.atleast_1d(t)), nu)), T, "smooth guess")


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
    task = build_ocp(problem, load_robot(problem))
    ocp = with_torque_states(task, rate_weight)
    solver = OCPSolver(
        ocp,
        transcription_of(problem.transcription),
        solver_settings(problem),
        label=f"{problem.name} (smooth ends)",
    )
    planned = solve_refine_verify(
        problem, task, solver, _start(task, guess), trajectory_of=_torque_state_trajectory
    )
    return SmoothPlan(planned.solution, planned.trajectory, planned.verification, task=task)
