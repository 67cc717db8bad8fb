"""Planning a problem end to end: guesses, continuation, the best candidate, mesh refinement,
and the independent verification.

    plan(problem) -> PlanResult(trajectory, verification, summary, rewinding, ...)
"""

from __future__ import annotations

import math
import platform
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin

from .. import __version__
from ..errors import ProblemError
from ..ocp import SolverSettings, make_transcription
from ..ocp.guess import Guess, from_trajectory, linear
from ..ocp.search import SearchResult, multistart
from ..ocp.solve import OCPSolution, OCPSolver, Schedule, uniform_fractions
from ..problem import Problem, TranscriptionSpec
from ..robot import Robot
from ..sim.plant import Plant
from ..trajectory import Trajectory, Verification, piecewise_constant, verify
from .build import TaskOCP, build_ocp, load_robot
from .passive_path import passive_path_guess
from .rewinding import RewindingResult, rewinding


@dataclass
class Candidate:
    label: str
    status: str
    success: bool
    final_time: float
    cost: float
    iterations: int
    solve_time_s: float

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class PlanResult:
    """Everything a solve produced; :meth:`summary` is what ``summary.json`` holds."""

    problem: Problem
    robot: Robot
    task: TaskOCP
    status: str
    reason: str
    solution: OCPSolution | None
    trajectory: Trajectory | None
    verification: Verification | None
    rewinding: RewindingResult | None = None
    search: SearchResult | None = None
    candidates: list[Candidate] = field(default_factory=list)
    winner: str = ""
    total_time_s: float = 0.0

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    def summary(self) -> dict:
        sol, ver, robot = self.solution, self.verification, self.robot
        out: dict = {
            "status": self.status,
            "reason": self.reason,
            "problem": self.problem.name,
            "robot": robot.name,
            "solver": self.problem.solver.name,
            "solver_status": sol.result.status if sol else "not run",
            "iterations": sol.steps[-1].iterations if sol else 0,
            "iterations_total": sol.iterations if sol else 0,
            "build_time_s": sol.steps[0].build_time_s if sol else 0.0,
            "solve_time_s": sol.steps[-1].solve_time_s if sol else 0.0,
            "build_time_total_s": sum(s.build_time_s for s in sol.steps) if sol else 0.0,
            "solve_time_total_s": sol.solve_time_s if sol else 0.0,
            "total_time_s": self.total_time_s,
            "final_time": sol.T if sol else None,
            "cost": sol.cost if sol else None,
            "max_abs_u": {},
            "max_passive_residual": ver.max_passive_residual if ver else None,
            "max_bound_violation": ver.max_bound_violation if ver else None,
            "max_boundary_error": ver.max_boundary_error if ver else None,
        }
        if self.trajectory is not None:
            u = self.trajectory.u(
                self.trajectory.dense_times(self.problem.outputs.verification.samples_per_interval)
            )
            out["max_abs_u"] = {j: float(np.max(np.abs(u[:, k]))) for k, j in enumerate(robot.actuated)}
        tr = self.problem.transcription
        out["transcription"] = {
            "method": tr.method,
            "degree": tr.degree if tr.method in ("radau", "legendre") else None,
            "rk4_steps": tr.rk4_steps if tr.method == "multiple_shooting" else None,
            "intervals_initial": tr.intervals,
            "intervals": sol.disc.N if sol else None,
            "interval_lengths": tr.interval_lengths,
        }
        if ver is not None:
            out["verification"] = {
                "ok": ver.ok,
                "samples": ver.samples,
                "passive_tolerance": ver.passive_tolerance,
                "bound_tolerance": ver.bound_tolerance,
            }
        if self.rewinding is not None:
            out["rewinding"] = self.rewinding.summary()
            if sol is not None and self.rewinding.t_d > 0:
                out["comparison"] = {
                    "rewinding_t_d": self.rewinding.t_d,
                    "final_time": sol.T,
                    "final_time_over_rewinding_t_d": sol.T / self.rewinding.t_d,
                }
        if sol is not None and self.problem.references:
            comparison = out.setdefault("comparison", {"final_time": sol.T})
            for name, value in self.problem.references.items():
                comparison[name] = value
                comparison[f"final_time_over_{name}"] = sol.T / value
        if self.search is not None:
            out["multistart"] = {
                "seed": self.search.seed,
                "starts": self.search.starts,
                "successes": self.search.successes,
                "best_costs": self.search.costs,
                "solve_time_s": self.search.solve_time_s,
            }
        out["candidates"] = [c.as_dict() for c in self.candidates]
        out["winner"] = self.winner
        out["steps"] = [s.as_dict() for s in sol.steps] if sol else []
        out["versions"] = {
            "planner": __version__,
            "pinocchio": pin.__version__,
            "casadi": ca.__version__,
            "python": platform.python_version(),
        }
        return out


def continuation_schedule(problem: Problem) -> Schedule:
    """The solves before the objective's own: a fixed-horizon minimum-effort solve (free-time
    problems, unless disabled), torque-bound scales, then decreasing effort weights."""
    objective, cont = problem.objective, problem.continuation
    efforts = cont.effort_weights
    if efforts is None:
        efforts = [w for w in (0.1, 0.01) if w > objective.effort] if objective.time > 0 else []
    first = {"effort": efforts[0]} if efforts else {}
    steps: list[tuple] = []
    if problem.horizon.free and objective.time > 0 and cont.fixed_time_first:
        steps.append(
            ({"time": 0.0, "effort": max(objective.effort, 1.0), "energy": objective.energy}, 1.0, True)
        )
    steps += [(first, float(s)) for s in cont.torque_scales]
    steps += [({"effort": float(w)}, 1.0) for w in efforts]
    steps.append(({}, 1.0))
    return Schedule(steps)


def guess_types(problem: Problem) -> list[str]:
    kind = problem.initial_guess.type
    if kind == "auto":
        if problem.task.kind == "swing_up":
            return ["rewinding", "multistart"] if problem.objective.time > 0 else ["rewinding"]
        return ["linear"]
    return list(kind) if isinstance(kind, list) else [kind]


def _simulation_guess(problem: Problem, task: TaskOCP) -> Guess:
    spec = problem.initial_guess.simulation
    robot = task.robot
    duration = spec.duration or task.ocp.T or task.ocp.T_guess
    dt = 1e-3
    nq = robot.nq
    target = task.xT_guess[:nq][robot.actuated_v]
    u_const = np.broadcast_to(np.asarray(spec.u, dtype=float), (robot.nu,))
    lo, hi = task.u_bounds

    def feedback(x: np.ndarray) -> np.ndarray:
        if spec.controller == "zero":
            u = np.zeros(robot.nu)
        elif spec.controller == "constant":
            u = u_const.copy()
        else:
            u = spec.kp * (target - x[:nq][robot.actuated_v]) - spec.kd * x[nq:][robot.actuated_v]
        return np.clip(u, lo, hi)

    plant = Plant(robot)
    xs, us = plant.rollout_feedback(task.x0_guess, feedback, dt, int(math.ceil(duration / dt)))
    t = dt * np.arange(len(xs))
    acc = np.array([plant.xdot(x, u)[nq:] for x, u in zip(xs, us)])
    traj = Trajectory.from_samples(
        t, xs[:, :nq], xs[:, nq:], acc, us, joint_names=robot.joint_names, actuated=robot.actuated, B=robot.B
    )
    return from_trajectory(traj, task.ocp.nu, f"simulation ({spec.controller})")


def refine_mesh(solver: OCPSolver, solution: OCPSolution, tr: TranscriptionSpec) -> OCPSolution:
    """Mesh refinement as the problem's transcription section asks (``tr.mesh_refinement`` set),
    with the local error order of the transcription (collocation: its degree; Hermite-Simpson: 3;
    RK4 shooting: 4)."""
    mr = tr.mesh_refinement
    order = tr.degree if tr.method in ("radau", "legendre") else (3 if tr.method == "hermite_simpson" else 4)
    return solver.refine(
        solution,
        mr.tolerance,
        max_rounds=mr.max_rounds,
        max_intervals=mr.max_intervals,
        samples=mr.samples_per_interval,
        order=order,
    )


def make_trajectory(task: TaskOCP, solution: OCPSolution) -> Trajectory:
    """The robot trajectory of an OCP solution (slack controls dropped)."""
    robot = task.robot
    breaks = solution.breaks
    return Trajectory(
        solution.state_pp(),
        piecewise_constant(breaks, solution.controls[:, : task.nu]),
        joint_names=robot.joint_names,
        actuated=robot.actuated,
        B=robot.B,
        passive_torque=robot.passive_torque_numeric,
        knots=breaks,
    )


def plan(problem: Problem, *, progress: bool = False, log=None) -> PlanResult:
    """Solve a problem: see the module docstring. ``log(str)`` receives progress messages."""
    started = time.perf_counter()
    say = log or (lambda _msg: None)
    robot = load_robot(problem)
    task = build_ocp(problem, robot)
    ocp = task.ocp
    tr = problem.transcription
    try:
        method = make_transcription(tr.method, tr.degree, tr.rk4_steps)
    except ValueError as exc:
        raise ProblemError(f"field 'transcription': {exc}") from None
    s = problem.solver
    settings = SolverSettings(s.name, s.max_iterations, s.tolerance, dict(s.options), progress)
    schedule = continuation_schedule(problem)
    guesses: list[Guess] = []
    rewound: RewindingResult | None = None
    search: SearchResult | None = None
    types = guess_types(problem)
    for kind in types:
        if kind == "linear":
            guesses.append(linear(task.x0_guess, task.xT_guess, ocp.T or ocp.T_guess, ocp.nu))
        elif kind == "csv":
            traj = Trajectory.from_csv(problem.resolve(problem.initial_guess.path))
            if traj.joint_names != robot.joint_names:
                raise ProblemError(
                    f"field 'initial_guess.path': the CSV joints {traj.joint_names} differ from the robot's {robot.joint_names}"
                )
            guesses.append(from_trajectory(traj, ocp.nu, "csv"))
        elif kind == "simulation":
            guesses.append(_simulation_guess(problem, task))
        elif kind == "passive_path":
            spec = problem.initial_guess.passive_path
            say("passive path: active joints in stages, passive joints from the conserved momentum ...")
            guesses.append(passive_path_guess(task, spec.stages, starts=spec.starts, seed=spec.seed))
        elif kind == "rewinding":
            say("rewinding: searching the friction coefficient mu ...")
            spec = problem.initial_guess.rewinding
            rewound = rewinding(robot, task.xT_guess, task.x0_guess, spec)
            say(
                f"rewinding: mu = {rewound.mu:.6g} N m s/rad, t_d = {rewound.t_d:.4g} s ({rewound.definition})"
            )
            if spec.torque_bound:
                bound = rewound.max_abs_u
                ocp.u_lower[: task.nu], ocp.u_upper[: task.nu] = -bound, bound
                task.u_bounds = (-bound.copy(), bound.copy())
            guess = from_trajectory(rewound.trajectory, ocp.nu, "rewinding")
            if ocp.T is None and not ocp.T_bounds[0] <= guess.T <= ocp.T_bounds[1]:
                guess.T = float(np.clip(guess.T, *ocp.T_bounds))
            guesses.append(guess)
    solver = OCPSolver(
        ocp, method, settings, optimize_lengths=tr.interval_lengths == "optimized", label=problem.name
    )
    fractions = uniform_fractions(tr.intervals)
    candidates: list[Candidate] = []
    best: tuple[OCPSolution, str] | None = None

    def solve_from(guess: Guess) -> None:
        nonlocal best
        say(f"solving from the {guess.label} guess ({tr.method}, N = {tr.intervals}) ...")
        solution = solver.solve(guess, fractions, schedule)
        candidates.append(
            Candidate(
                guess.label,
                solution.result.status,
                solution.success,
                solution.T,
                solution.cost,
                solution.iterations,
                solution.solve_time_s,
            )
        )
        say(f"  {guess.label}: {solution.result.status}, T = {solution.T:.6g} s, cost = {solution.cost:.6g}")
        if best is None or (
            solution.success and (not best[0].success or solution.cost < best[0].cost - 1e-9)
        ):
            best = (solution, guess.label)

    for guess in guesses:
        solve_from(guess)
    if "multistart" in types:
        # The search explores around the best horizon found so far (or the problem's guess).
        ms = problem.initial_guess.multistart
        reference = best[0].T if best is not None and best[0].success else problem.horizon.guess
        say(
            f"multistart: {ms.starts} starts on {ms.arcs} arcs around T = {reference or ocp.T_guess:.4g} s ..."
        )
        search = multistart(
            ocp,
            task.x0_guess,
            starts=ms.starts,
            arcs=ms.arcs,
            rk4_step=ms.rk4_step,
            max_arc=ms.max_arc,
            keep=ms.keep,
            seed=ms.seed,
            settings=SolverSettings(
                s.name if s.name != "fatrop" else "ipopt", ms.max_iterations, s.tolerance, {}, False
            ),
            torque_scale=ms.torque_scale,
            T_reference=reference,
        )
        say(
            f"multistart: {search.successes}/{search.starts} converged, best costs {[round(c, 4) for c in search.costs]}"
        )
        for guess in search.guesses:
            solve_from(guess)
    if best is None:  # the search found nothing and no other guess was asked for
        solve_from(linear(task.x0_guess, task.xT_guess, ocp.T or ocp.T_guess, ocp.nu))
    solution, winner = best
    if solution.success and tr.mesh_refinement is not None:
        say(f"mesh refinement to {tr.mesh_refinement.tolerance:g} N m ...")
        solution = refine_mesh(solver, solution, tr)
        say(f"  {solution.disc.N} intervals, T = {solution.T:.6g} s")

    trajectory = make_trajectory(task, solution)
    vspec = problem.outputs.verification
    boundary = [(0.0 if where == "initial" else solution.T, i, value) for where, i, value in task.boundary]
    verification = verify(
        trajectory,
        robot,
        per_interval=vspec.samples_per_interval,
        u_bounds=task.u_bounds,
        x_bounds=task.x_bounds,
        boundary=boundary,
        passive_tolerance=vspec.passive_residual,
        bound_tolerance=vspec.bounds,
    )
    if not solution.success:
        status, reason = "failed", f"the NLP did not converge ({solution.result.status})"
    elif not verification.ok:
        status = "failed"
        reason = (
            f"verification failed: passive residual {verification.max_passive_residual:.2e} N m "
            f"(tolerance {verification.passive_tolerance:g}), bound violation {verification.max_bound_violation:.2e}, "
            f"boundary error {verification.max_boundary_error:.2e} (tolerance {verification.bound_tolerance:g})"
        )
    else:
        status, reason = "solved", "converged and verified"
    return PlanResult(
        problem=problem,
        robot=robot,
        task=task,
        status=status,
        reason=reason,
        solution=solution,
        trajectory=trajectory,
        verification=verification,
        rewinding=rewound,
        search=search,
        candidates=candidates,
        winner=winner,
        total_time_s=time.perf_counter() - started,
    )
