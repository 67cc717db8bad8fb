"""Closed-loop robustness studies: controllers track a planned (or rewound) trajectory on the
numeric plant under named sets of cases (:mod:`.cases`), and every run is scored.

The study receives its reference; it does not plan. :func:`planner.robustness.robustness` plans
the reference of a problem file and runs its study (what ``planner verify`` does).

``nmpc_ftsm`` (book 4.6) plans online toward an end-point target: it needs no reference, and its
runs are scored by the end-point error [m] (``final_error``), see :func:`run_online_study`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np

from ..angles import wrap
from ..checking.clearance import clearances
from ..control.brake_tvlqr import BrakeTVLQR
from ..errors import PlannerError, ProblemError, SimulationError
from ..metrics import Scores, scores_of
from ..problem import Problem, VerifySpec
from ..robot import Robot
from ..sim import SimulationResult, simulate
from ..sim.braked import simulate_braked
from ..trajectory import Trajectory
from .cases import Case, cases_for
from .controllers import GOAL_FACTORIES, make_controller


@dataclass
class Run:
    controller: str
    case: str
    result: SimulationResult
    scores: Scores
    converged: bool
    """Success (RealAIGym) and a final state error below the tolerance."""
    wall_time: float = math.nan
    """Wall-clock time of the closed-loop simulation [s]."""
    clearance: float | None = None
    """Least clearance of the links to the problem's obstacles along the run [m] (None: no
    obstacles); below zero the run collided, and it is not a success."""

    def row(self) -> dict:
        s = self.scores
        return {
            "controller": self.controller,
            "case": self.case,
            "status": self.result.status,
            "success": self.converged,
            "seed": self.result.seed,
            "swingup_time": s.swingup_time,
            "final_error": s.final_error,
            "max_abs_u": s.max_abs_u,
            "torque_cost": s.torque_cost,
            "torque_smoothness": s.torque_smoothness,
            "energy": s.energy,
            "realai_score": s.realai_score,
            "least_clearance": self.clearance,
            "mode_switches": self.mode_switches(),
        }

    def mode_switches(self) -> list[tuple[float, str]]:
        """(time [s], mode) where the controller's logged mode changed, for controllers that log
        one (the swing-up laws: energy, partition, two-stage); empty for the others."""
        switches, last = [], None
        for entry in self.result.controller_log:
            mode = entry.get("mode")
            if mode is not None and mode != last:
                if last is not None:
                    switches.append((float(entry["t"]), str(mode)))
                last = mode
        return switches


@dataclass
class Study:
    problem: Problem
    robot: Robot
    reference: Trajectory | None
    runs: list[Run]
    plan: object | None = None
    """The plan the reference came from (:class:`planner.planning.PlanResult`), when planned."""

    def table(self) -> list[dict]:
        return [r.row() for r in self.runs]

    def successes(self, controller: str | None = None) -> tuple[int, int]:
        runs = [r for r in self.runs if controller is None or r.controller == controller]
        return sum(r.converged for r in runs), len(runs)


ONLINE_CONTROLLERS = ("nmpc_ftsm",)
"""Controllers that plan online toward the task's end point: no reference is planned first."""

GOAL_CONTROLLERS = tuple(GOAL_FACTORIES)
"""Controllers that steer to the task's final state by their own law (seed 001's geometric phase,
book 3.3's partition control, book 3.4's two-stage control): no reference is planned first
(:func:`run_goal_study`)."""


def study_spec(problem: Problem, case_sets: list[str] | None = None) -> VerifySpec:
    """The problem's verify section, with other case sets if given (validated)."""
    spec = problem.verify
    if case_sets is None:
        return spec
    spec = spec.model_copy(deep=True)
    spec.cases = case_sets  # validated on assignment
    return spec


def check_tracking(problem: Problem, robot: Robot, controllers: list[str] | None = None) -> None:
    """What a study of a planned reference would refuse, checked before the plan: controllers
    that need no reference (they are studied apart) and a TVLQR state weight that does not fit
    the robot (``controllers``: default ``verify.controllers``).

    Raises:
        ProblemError: naming the field and what was expected.
    """
    names = controllers or problem.verify.controllers
    apart = [n for n in names if n in ONLINE_CONTROLLERS + GOAL_CONTROLLERS]
    if apart:
        raise ProblemError(
            f"verify.controllers: {apart} need no reference and are studied apart (planner verify), "
            f"not tracking a plan ({names})"
        )
    if "tvlqr" in names:
        problem.verify.tvlqr.state_weights(robot.nq)


def run_study(
    problem: Problem,
    robot: Robot,
    reference: Trajectory,
    *,
    x0: np.ndarray | None = None,
    controllers: list[str] | None = None,
    case_sets: list[str] | None = None,
    progress: bool = False,
    executor=None,
) -> Study:
    """Simulate every controller tracking ``reference`` in every case, from ``x0`` (default:
    the reference's start). ``executor`` (a :class:`concurrent.futures.Executor`, e.g.
    :func:`planner.executors.open_executor`'s): each run is a task (:func:`run_case`) that
    rebuilds the robot and the controller from the problem in its worker; the same runs, in the
    same order (arms with brakes run here)."""
    spec = study_spec(problem, case_sets)
    names = controllers or spec.controllers
    check_tracking(problem, robot, names)
    cases = cases_for(robot, spec, reference)
    duration = spec.duration or reference.duration + 5.0
    x0 = reference.state(reference.t0)[0] if x0 is None else np.asarray(x0, dtype=float)
    x_goal = goal_state(problem, robot, reference)
    runs: list[Run] = []
    bar = _progress(progress, len(names) * len(cases))
    limits = _brake_limits(problem, reference, names)
    if executor is not None and limits is None:
        portable = reference.with_passive_torque(None)
        keys = _worker_keys(problem, portable, spec)  # once for the study, not per run
        jobs = [
            CaseJob(problem, portable, n, c, x0, duration, x_goal, spec, *keys) for n in names for c in cases
        ]
        futures = [executor.submit(run_case, job) for job in jobs]
        for job, future in zip(jobs, futures, strict=True):
            try:
                result, s, converged, wall, clearance = future.result()
            except PlannerError:
                raise
            except Exception as exc:  # a lost worker (KilledWorker), a cancelled task, a broken pool
                raise SimulationError(
                    f"verify: the run of {job.controller} in case {job.case.name!r} did not come back "
                    f"({type(exc).__name__}: {' '.join(str(exc).split())})"
                ) from None
            result.trajectory = result.trajectory.with_passive_torque(robot.passive_torque_numeric)
            runs.append(Run(job.controller, job.case.name, result, s, converged, wall, clearance))
            if bar is not None:
                bar.advance(bar.task_ids[0])
    else:
        for name in names:
            if limits is None:
                controller = make_controller(name, robot, reference, spec)
            else:
                controller = BrakeTVLQR(
                    robot, reference, limits, Q=spec.tvlqr.state_weights(robot.nq), R=spec.tvlqr.R
                )
            for case in cases:
                scored = _scored_run(problem, robot, controller, x0, duration, spec, case, x_goal, limits)
                runs.append(Run(name, case.name, *scored))
                if bar is not None:
                    bar.advance(bar.task_ids[0])
    if bar is not None:
        bar.stop()
    return Study(problem, robot, reference, runs)


@dataclass(frozen=True)
class CaseJob:
    """One closed-loop run as a task: plain data and the problem (no robot, no CasADi object)."""

    problem: Problem
    reference: Trajectory
    """without passive forces (:meth:`Trajectory.with_passive_torque`): arrays and polynomials"""
    controller: str
    case: Case
    x0: np.ndarray
    duration: float
    x_goal: np.ndarray
    spec: VerifySpec
    robot_key: tuple
    """What the worker's robot is built from: the problem's content, its path, its URDF's digest."""
    law_key: tuple
    """What a controller is built from besides the robot: the verify section, the reference's digest."""


_WORKER = threading.local()


def _cached(key: tuple, build):
    """A worker thread's robot and controllers, built once per problem (and reference and verify
    section, for a law): a controller keeps state between calls, so threads do not share one."""
    cache = _WORKER.__dict__.setdefault("cache", {})
    if key not in cache:
        while len(cache) >= 8:
            del cache[next(iter(cache))]
        cache[key] = build()
    return cache[key]


def run_case(job: CaseJob) -> tuple[SimulationResult, Scores, bool, float, float | None]:
    """Simulate and score one run (in a worker): its result (with a trajectory that carries no
    robot), scores, success, wall time and least clearance."""
    from ..tasks.robot_from_problem import load_robot

    problem, spec = job.problem, job.spec
    robot = _cached(job.robot_key, lambda: load_robot(problem))
    reference = job.reference.with_passive_torque(robot.passive_torque_numeric)
    law = (job.controller, *job.law_key)
    controller = _cached(
        (*job.robot_key, *law), lambda: make_controller(job.controller, robot, reference, spec)
    )
    scored = _scored_run(problem, robot, controller, job.x0, job.duration, spec, job.case, job.x_goal)
    scored[0].trajectory = scored[0].trajectory.with_passive_torque(None)
    return scored


def _scored_run(problem, robot, controller, x0, duration, spec, case, x_goal, brakes=None):
    """One run simulated and scored: (result, scores, success, wall time, least clearance)."""
    result, wall = _simulate_case(robot, controller, x0, duration, spec, case, brakes)
    s = scores_of(result, robot, x_goal)
    clearance = least_clearance(problem, robot, result)
    return result, s, _succeeded(result, s, clearance, spec), wall, clearance


def _worker_keys(problem: Problem, reference: Trajectory, spec: VerifySpec) -> tuple[tuple, tuple]:
    """The cache keys of a worker's robot and of its controllers (see :class:`CaseJob`): the
    problem's content, path and URDF digest; the verify section and the reference's polynomials,
    hashed."""
    polynomials = (reference.state_pp.c, reference.state_pp.x, reference.control_pp.c, reference.control_pp.x)
    digest = hashlib.sha256(b"".join(a.tobytes() for a in (*polynomials, reference.knots))).hexdigest()
    return (problem.model_dump_json(), str(problem.path), _urdf_digest(problem)), (
        spec.model_dump_json(),
        digest,
    )


def _urdf_digest(problem: Problem) -> str:
    """The content of a problem's URDF file, hashed ('' for a built-in robot): a worker that
    lives on keeps no robot of a file that changed."""
    name = problem.robot.name
    if not name.endswith(".urdf"):
        return ""
    path = problem.resolve(name)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""


def _succeeded(result: SimulationResult, s: Scores, clearance: float | None, spec: VerifySpec) -> bool:
    """A run succeeds: it did not diverge, ends within the tolerance of the goal (and, for a
    swing-up, got there), and never touched an obstacle."""
    return bool(
        result.ok
        and s.final_error < spec.success_tolerance
        and (s.success or s.swingup_time is None)
        and (clearance is None or clearance >= 0.0)
    )


def run_online_study(
    problem: Problem,
    robot: Robot,
    x0: np.ndarray,
    target: tuple[str, np.ndarray],
    *,
    controllers: list[str] | None = None,
    case_sets: list[str] | None = None,
) -> Study:
    """Every online controller in every case from ``x0``; final_error is the end-point distance [m]
    to ``target`` (frame, (x, y) [m]) at the end, success that it is below
    ``verify.success_tolerance``."""
    spec = study_spec(problem, case_sets)
    names = controllers or spec.controllers
    if not all(n in ONLINE_CONTROLLERS for n in names):
        raise ProblemError(
            f"verify.controllers: {ONLINE_CONTROLLERS} plan online; study them apart ({names})"
        )
    duration = spec.duration or 15.0
    runs: list[Run] = []
    for name in names:
        controller = make_controller(name, robot, None, spec, target=target)
        for case in cases_for(robot, spec, None):
            result, wall = _simulate_case(robot, controller, x0, duration, spec, case)
            end = robot.frame_placement_numeric(result.x[-1][: robot.nq], target[0])[0][:2]
            error = float(np.linalg.norm(end - target[1]))
            s = dataclasses.replace(scores_of(result, robot, None), final_error=error)
            runs.append(
                Run(name, case.name, result, s, bool(result.ok and error < spec.success_tolerance), wall)
            )
    return Study(problem, robot, None, runs)


def run_goal_study(
    problem: Problem,
    robot: Robot,
    x0: np.ndarray,
    x_goal: np.ndarray,
    *,
    controllers: list[str] | None = None,
    case_sets: list[str] | None = None,
) -> Study:
    """Every controller of :data:`GOAL_CONTROLLERS` in every case from ``x0`` for
    ``verify.duration`` (default 30 s); final_error is |x - x_goal| at the end (revolute angles
    wrapped), success that it is below ``verify.success_tolerance``."""
    spec = study_spec(problem, case_sets)
    names = controllers or spec.controllers
    if not all(n in GOAL_CONTROLLERS for n in names):
        raise ProblemError(
            f"verify.controllers: {GOAL_CONTROLLERS} steer to the final state by their own law; study "
            f"them apart ({names})"
        )
    duration = spec.duration or 30.0
    x0, x_goal = np.asarray(x0, dtype=float), np.asarray(x_goal, dtype=float)
    runs: list[Run] = []
    for name in names:
        controller = make_controller(name, robot, None, spec, goal=x_goal)
        for case in cases_for(robot, spec, None):
            result, wall = _simulate_case(robot, controller, x0, duration, spec, case)
            s = scores_of(result, robot, x_goal)
            runs.append(
                Run(
                    name,
                    case.name,
                    result,
                    s,
                    bool(result.ok and s.final_error < spec.success_tolerance),
                    wall,
                )
            )
    return Study(problem, robot, None, runs)


def least_clearance(problem: Problem, robot: Robot, result: SimulationResult) -> float | None:
    """The least clearance [m] of a closed-loop run's links to the problem's obstacles, at every
    plant sample (the independent check's distances, :func:`planner.checking.clearance.clearances`,
    on the nominal robot's geometry); None without obstacles, -inf for a run that diverged."""
    if not problem.scene.obstacles:
        return None
    q = np.asarray(result.x, dtype=float)[:, : robot.nq]
    if not np.all(np.isfinite(q)):
        return -math.inf  # a run that diverged
    return float(clearances(problem, robot, q)[0].min())


def _brake_limits(problem: Problem, reference: Trajectory, names: list[str]) -> np.ndarray | None:
    """The brake torques [N m] of a reference with brakes (None without): its runs are tracked
    by :class:`planner.control.BrakeTVLQR` on the braked plant (:func:`planner.sim.simulate_braked`)."""
    if not reference.brakes:
        return None
    if names != ["tvlqr"]:
        raise ProblemError(
            f"verify.controllers: a plan with brakes is tracked by tvlqr (per phase) alone, got {names}"
        )
    return np.array([float(problem.robot.joints[j].brake_torque) for j in reference.brakes])


def _simulate_case(
    robot: Robot,
    controller,
    x0,
    duration: float,
    spec: VerifySpec,
    case: Case,
    brakes: np.ndarray | None = None,
):
    """One closed-loop run of a study and its wall-clock time [s] (``brakes``: the brake torques
    of the reference's braked joints, on the braked plant)."""
    started = time.perf_counter()
    options = {
        "plant_dt": spec.plant_dt,
        "control_dt": spec.control_dt,
        "perturbations": case.perturbations,
        "seed": spec.seed if case.seed is None else case.seed,
    }
    if brakes is not None:
        braked = controller.trajectory.brakes
        result = simulate_braked(robot, braked, brakes, controller, x0, duration, **options)
    else:
        result = simulate(robot, controller, x0, duration, **options)
    return result, time.perf_counter() - started


def goal_state(problem: Problem, robot: Robot, reference: Trajectory) -> np.ndarray:
    """The state the runs are scored against: the reference's end, revolute angles wrapped to
    [-pi, pi) (a rewound reference ends epsilon from the equilibrium: rounded to it, at rest)."""
    x = reference.state(reference.tf)[0].copy()
    x[: robot.nq] = np.where(robot.revolute, wrap(x[: robot.nq]), x[: robot.nq])
    if problem.verify.reference == "rewinding":
        x[: robot.nq] = np.round(x[: robot.nq], 1)
        x[robot.nq :] = 0.0
    return x


def _progress(enabled: bool, total: int):
    if not enabled or not sys.stderr.isatty():
        return None
    from rich.progress import Progress

    bar = Progress(transient=True)
    bar.add_task("closed-loop runs", total=total)
    bar.start()
    return bar
