"""The steps every planner shares: transcription and solver from the problem, mesh refinement,
the trajectory of a solution, and the independent verification.

    solve_refine_verify(problem, task, solver, guess) -> Planned(solution, trajectory, verification)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import ProblemError
from ..ocp import SolverSettings, Transcription, make_transcription
from ..ocp.guess import Guess
from ..ocp.solve import OCPSolution, OCPSolver, Schedule, uniform_fractions
from ..problem import Problem, TranscriptionSpec
from ..tasks import TaskOCP
from ..trajectory import Trajectory, Verification, piecewise_constant, verify

TrajectoryOf = Callable[[TaskOCP, OCPSolution], Trajectory]


@dataclass
class Planned:
    """A solution, its trajectory and its verification."""

    solution: OCPSolution
    trajectory: Trajectory
    verification: Verification

    @property
    def solved(self) -> bool:
        return self.solution.success and self.verification.ok


def transcription_of(spec: TranscriptionSpec) -> Transcription:
    try:
        return make_transcription(spec.method, spec.degree, spec.rk4_steps)
    except ValueError as exc:
        raise ProblemError(f"field 'transcription': {exc}") from None


def solver_settings(problem: Problem, progress: bool = False, codegen: bool = False) -> SolverSettings:
    s = problem.solver
    return SolverSettings(s.name, s.max_iterations, s.tolerance, dict(s.options), progress, codegen=codegen)


def ocp_solver(
    problem: Problem,
    task: TaskOCP,
    *,
    progress: bool = False,
    label: str | None = None,
    codegen: bool = False,
) -> OCPSolver:
    """The solver of the task's OCP with the problem's transcription and solver settings;
    ``codegen``: its NLPs' functions compiled (:attr:`planner.ocp.SolverSettings.codegen`)."""
    tr = problem.transcription
    return OCPSolver(
        task.ocp,
        transcription_of(tr),
        solver_settings(problem, progress, codegen),
        optimize_lengths=tr.interval_lengths == "optimized",
        label=problem.name if label is None else label,
    )


def residual_tolerance(task: TaskOCP, given: float | None) -> float:
    """A passive-residual tolerance [N m]: ``given``, else 1e-6 N m scaled with the robot's
    torques, 1e-6 x max(1, largest finite torque limit / 10 N m) (a 600 N m arm is not held to
    the 1e-6 N m of a 10 N m one)."""
    if given is not None:
        return float(given)
    bounds = np.abs(np.concatenate([np.ravel(task.u_bounds[0]), np.ravel(task.u_bounds[1])]))
    finite = bounds[np.isfinite(bounds)]
    return 1e-6 * max(1.0, float(finite.max(initial=0.0)) / 10.0)


def refinement_degree(tr: TranscriptionSpec) -> int | None:
    """The collocation degree the mesh refinement re-solves at: ``mesh_refinement.degree``, by
    default the transcription's, at least 7; None for the other transcriptions."""
    if tr.method not in ("radau", "legendre") or tr.mesh_refinement is None:
        return None
    return tr.mesh_refinement.degree if tr.mesh_refinement.degree is not None else max(tr.degree, 7)


def refine_mesh(
    solver: OCPSolver,
    solution: OCPSolution,
    tr: TranscriptionSpec,
    tolerance: float | None = None,
    bound_tolerance: float | None = None,
    before_solve: Callable[[OCPSolver, str], bool] | None = None,
) -> OCPSolution:
    """Mesh refinement as the problem's transcription section asks (``tr.mesh_refinement`` set),
    with the local error order of the transcription (collocation: its degree; Hermite-Simpson: 3;
    RK4 shooting: 4). ``tolerance`` [N m]: the refinement's own, when it gives none.

    Collocation refines at ``mesh_refinement.degree`` (default: the transcription's, at least 7):
    the solution is first re-solved on its own mesh at that degree; if that re-solve fails, the
    rounds refine at the transcription's own degree (the fallback). ``before_solve``: see
    :meth:`OCPSolver.refine` (here also before the re-solve at the raised degree)."""
    mr = tr.mesh_refinement
    order = tr.degree if tr.method in ("radau", "legendre") else (3 if tr.method == "hermite_simpson" else 4)
    tolerance = mr.tolerance if mr.tolerance is not None else tolerance
    if tolerance is None:
        raise ValueError("refine_mesh: the mesh refinement has no tolerance and none was given")
    degree = refinement_degree(tr)
    may = before_solve or (lambda _solver, _what: True)
    if degree is not None and degree != tr.degree and may(solver, f"the re-solve at degree {degree}"):
        raised = solver.with_transcription(make_transcription(tr.method, degree, tr.rk4_steps))
        fractions = np.diff(solution.breaks) / solution.T
        lifted = raised.solve(solution.as_guess("refinement degree"), fractions, warm=True)
        lifted.steps[-1].label = f"{solver.label} degree {degree} on {lifted.disc.N} intervals".strip()
        lifted.steps = [*solution.steps, *lifted.steps]
        if lifted.success:
            solver, solution, order = raised, lifted, degree
        else:  # the fallback: the rounds at the transcription's degree, the failed re-solve on record
            solution = dataclasses.replace(solution, steps=lifted.steps)
    return solver.refine(
        solution,
        tolerance,
        max_rounds=mr.max_rounds,
        max_intervals=mr.max_intervals,
        samples=mr.samples_per_interval,
        order=order,
        bound_tolerance=bound_tolerance,
        align_switches=mr.align_switches,
        cost_tolerance=mr.cost_tolerance,
        before_solve=before_solve,
    )


def make_trajectory(task: TaskOCP, solution: OCPSolution) -> Trajectory:
    """The robot trajectory of an OCP solution (slack controls dropped)."""
    breaks = solution.breaks
    control = piecewise_constant(breaks, solution.controls[:, : task.nu])
    state = solution.state_pp()
    if task.brakes is None:
        return Trajectory.of_robot_pp(task.robot, state, control, breaks)
    controls, torque = piecewise_constant(breaks, solution.controls), task.brake_torque

    def brake(t: np.ndarray) -> np.ndarray:  # tau_b + lambda(x(t), u(t)): a hold follows the motion
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.asarray(torque.map(len(t))(state(t).T, controls(t).T)).T

    return Trajectory.of_robot_pp(task.robot, state, control, breaks, brakes=task.brakes.joints, brake=brake)


def verify_plan(problem: Problem, task: TaskOCP, trajectory: Trajectory, T: float) -> Verification:
    """The independent check of a planned trajectory with the problem's verification settings."""
    spec = problem.outputs.verification
    return verify(
        trajectory,
        task.robot,
        per_interval=spec.samples_per_interval,
        u_bounds=task.u_bounds,
        x_bounds=task.x_bounds,
        boundary=task.boundary_times(T),
        passive_tolerance=residual_tolerance(task, spec.passive_residual),
        bound_tolerance=spec.bounds,
        brake_limits=None if task.brakes is None else task.brakes.limits,
        brake_power_tolerance=spec.brake_power,
    )


def refine_verify(
    problem: Problem,
    task: TaskOCP,
    solver: OCPSolver,
    solution: OCPSolution,
    *,
    trajectory_of: TrajectoryOf = make_trajectory,
    log: Callable[[str], None] = lambda _msg: None,
    before_solve: Callable[[OCPSolver, str], bool] | None = None,
) -> Planned:
    """Refine a converged solution's mesh (when the problem asks), then verify it.
    ``before_solve``: see :meth:`OCPSolver.refine`."""
    tr = problem.transcription
    if solution.success and tr.mesh_refinement is not None:
        tolerance = residual_tolerance(task, tr.mesh_refinement.tolerance)
        log(f"mesh refinement to {tolerance:g} N m ...")
        bounds = problem.outputs.verification.bounds  # the state may not overshoot its bounds between nodes
        solution = refine_mesh(solver, solution, tr, tolerance, bounds, before_solve)
        degree = getattr(solution.disc.method, "degree", None)
        of = f" of degree {degree}" if degree is not None else ""
        log(f"  {solution.disc.N} intervals{of}, T = {solution.T:.6g} s")
        samples = tr.mesh_refinement.samples_per_interval
        residual = float(solver.interval_residuals(solution, samples).max(initial=0.0))
        if solution.success and residual > tolerance:
            log(
                f"  the residual stays at {residual:.3g} N m, above the tolerance: the refinement "
                "stopped (its rounds or intervals ran out, or splitting no longer lowered it; "
                "summary.json's steps)"
            )
    trajectory = trajectory_of(task, solution)
    return Planned(solution, trajectory, verify_plan(problem, task, trajectory, solution.T))


def solve_refine_verify(
    problem: Problem,
    task: TaskOCP,
    solver: OCPSolver,
    guess: Guess,
    schedule: Schedule | None = None,
    *,
    trajectory_of: TrajectoryOf = make_trajectory,
    log: Callable[[str], None] = lambda _msg: None,
) -> Planned:
    """Solve from a guess on the problem's uniform mesh, then :func:`refine_verify`."""
    solution = solver.solve(guess, uniform_fractions(problem.transcription.intervals), schedule)
    return refine_verify(problem, task, solver, solution, trajectory_of=trajectory_of, log=log)
