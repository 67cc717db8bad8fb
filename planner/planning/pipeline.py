"""Planning a problem end to end:

    build -> guesses -> candidates -> refine -> verify

    plan(problem) -> PlanResult(trajectory, verification, summary, rewinding, ...)

The robot is loaded once, the OCP built once (a guess provider may return a torque bound, which
gives the task a new OCP before any solve), every guess is solved on one solver, the best
candidate is refined and checked independently with ``pin.rnea``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import replace

import numpy as np

from ..checking import check
from ..errors import PlannerError
from ..guesses import PROVIDERS, GuessRequest, guess_types, linear_guess
from ..guesses.base import perturbed
from ..guesses.scales import oscillation_period
from ..ocp.guess import Guess
from ..ocp.solve import OCPSolution, OCPSolver, Schedule, uniform_fractions
from ..problem import Problem
from ..robot import Robot
from ..tasks import build_ocp, load_robot
from .budget import Budget
from .candidates import Candidate, better
from .continuation import continuation_schedule
from .parallel import default_workers
from .result import PlanResult
from .screening import screen
from .steps import Planned, ocp_solver, refine_verify, refinement_degree, solver_settings, transcription_of

Log = Callable[[str], None]


INTERVALS_PER_PERIOD = 20
"""Fine intervals per period of the robot's slowest oscillation that a fixed horizon gets by default
(:func:`horizon_intervals`)."""


def horizon_intervals(problem: Problem, task, say: Callable[[str], None] = lambda _msg: None) -> Problem:
    """The problem, with ``transcription.intervals`` scaled to a fixed horizon when the file does not
    set it: at least :data:`INTERVALS_PER_PERIOD` per period of the robot's slowest oscillation about
    the initial state (the default 60 intervals otherwise). A swing-up of Spong's Acrobot at minimum
    effort over 20 s (7.1 periods of 2.81 s) converged on 60 intervals to a plan of cost 1362 whose
    passive residual stayed at 261 N m through the refinement; on 143 it is solved. Unchanged: a
    free horizon (its length is not known yet), an arm that nothing restores (no period), or a file
    that gives the intervals."""
    tr, T = problem.transcription, task.ocp.T
    if T is None or "intervals" in tr.model_fields_set:
        return problem
    period = oscillation_period(task.robot, np.asarray(task.x0_guess[: task.robot.nq], dtype=float))
    if period is None:
        return problem
    wanted = int(np.ceil(INTERVALS_PER_PERIOD * float(T) / period))
    if wanted <= tr.intervals:
        return problem
    wanted = min(wanted, 20000)
    say(
        f"transcription: {wanted} intervals, {INTERVALS_PER_PERIOD} per period of {period:.3g} s "
        f"over T = {T:g} s"
    )
    scaled = problem.model_copy(deep=True)
    scaled.transcription.intervals = wanted
    return scaled


WARM_ITERATIONS = 500
"""Iteration limit of the warm solve from a screened guess (a converged coarse solution). Those
took 4-371 iterations on the shipped problems (4.2, 4.3, 4.4, Spong); one of acrobot_large's kept basins
wandered off to T = 29 s in the 3000 of the problem's limit (80 s) where its cold solve converged
in 65. A warm start that needs more than this is not near its optimum: the cold solve decides."""


class _Candidates:
    """The solves from each guess on one solver, and the best so far."""

    def __init__(self, problem: Problem, solver: OCPSolver, schedule: Schedule, say: Log) -> None:
        self.problem, self.solver, self.schedule, self.say = problem, solver, schedule, say
        self.fractions = uniform_fractions(problem.transcription.intervals)
        self.rows: list[Candidate] = []
        self.best: OCPSolution | None = None
        self.winner = ""
        self._warm: OCPSolver | None = None

    def _warm_solver(self) -> OCPSolver:
        if self._warm is None:
            limit = min(self.solver.settings.max_iterations, WARM_ITERATIONS)
            self._warm = self.solver.with_settings(replace(self.solver.settings, max_iterations=limit))
        return self._warm

    def solve(self, guess: Guess) -> None:
        tr = self.problem.transcription
        self.say(f"solving from the {guess.label} guess ({tr.method}, N = {tr.intervals}) ...")
        # a screened guess is a converged coarse solution: no continuation, and the solver starts
        # near the optimum (as in mesh refinement), within WARM_ITERATIONS; cold if that fails
        converged = bool(guess.info.get("converged"))
        schedule = Schedule.single() if converged else self.schedule
        if converged:
            solution = self._warm_solver().solve(guess, self.fractions, schedule, warm=True)
        else:
            solution = self.solver.solve(guess, self.fractions, schedule)
        if converged and not solution.success:
            solution = self.solver.solve(guess, self.fractions, schedule)
        self.rows.append(Candidate.of(guess.label, solution))
        self.say(
            f"  {guess.label}: {solution.result.status}, T = {solution.T:.6g} s, cost = {solution.cost:.6g}"
        )
        if better(solution, self.best):
            self.best, self.winner = solution, guess.label

    @property
    def best_T(self) -> float | None:
        return self.best.T if self.best is not None and self.best.success else None


def plan(
    problem: Problem,
    *,
    robot: Robot | None = None,
    progress: bool = False,
    log: Log | None = None,
    time_budget: float | None = None,
    executor: Executor | None = None,
) -> PlanResult:
    """Solve a problem: see the module docstring. ``robot``: the problem's robot, when the caller
    has loaded it already (:func:`planner.tasks.load_robot`); ``log(str)`` receives progress.
    ``time_budget`` [s]: the best result within it (default: ``solver.time_budget``, else
    ``PLANNER_TIME_BUDGET``; see :mod:`.budget`). ``executor``: a
    :class:`concurrent.futures.Executor` (a process pool, a Dask client's executor) that solves
    the screened starts; default: a local pool for the random-path search."""
    started = time.perf_counter()
    say = log or (lambda _msg: None)
    budget = Budget.of(problem, time_budget)
    robot = robot or load_robot(problem)
    task = build_ocp(problem, robot)
    transcription_of(problem.transcription)  # a bad transcription fails before any guess is made
    problem = horizon_intervals(problem, task, say)
    types = guess_types(problem)
    schedule = continuation_schedule(problem)
    perturb = _perturbation(problem)
    records: dict = {}
    guesses: list[Guess] = []
    for kind in (k for k in types if not PROVIDERS[k].after_candidates):
        provided = PROVIDERS[kind].provide(GuessRequest(problem, task, say))
        if provided.modes is not None:  # the provider chose the brake phases
            problem = problem.model_copy(deep=True)
            problem.task.modes = provided.modes
            task = build_ocp(problem, robot)
            say(f"brake phases: {provided.modes}")
        if provided.torque_bound is not None:
            task = task.with_torque_bound(provided.torque_bound)
        provided.guesses = [perturb(g) for g in provided.guesses]
        if provided.screen:
            overrides = dict(provided.screening)
            workers = overrides.pop("workers", 1)
            workers = default_workers() if workers == "auto" else int(workers)
            effort_steps = overrides.pop("effort_steps", None)
            screened, records["screening"] = screen(
                problem,
                task,
                provided.guesses,
                continuation_schedule(problem, effort_steps=effort_steps),
                say,
                overrides,
                executor=executor,
                workers=workers,
                budget=budget,
                hop=provided.hop,
            )
            guesses += screened
        else:
            guesses += provided.guesses
        records.update(provided.record)
    candidates = _Candidates(
        problem, ocp_solver(budget.limit(problem), task, progress=progress), schedule, say
    )
    for guess in guesses:
        if candidates.best is None or budget.allows(f"fine solve from the {guess.label} guess"):
            candidates.solve(guess)
    for kind in (k for k in types if PROVIDERS[k].after_candidates):
        if not budget.allows(f"the {kind} guesses"):
            continue
        provided = PROVIDERS[kind].provide(GuessRequest(problem, task, say, candidates.best_T))
        records.update(provided.record)
        for guess in provided.guesses:
            candidates.solve(perturb(guess))
    if candidates.best is None:  # the search found nothing and no other guess was asked for
        candidates.solve(linear_guess(task))
    refine_problem = problem
    if budget.seconds is not None:  # the refinement's NLPs get what remains of the budget
        refine_problem = budget.limit(problem)
        candidates.solver.settings = solver_settings(refine_problem, progress)
        if problem.transcription.mesh_refinement is not None and not budget.allows("mesh refinement"):
            refine_problem.transcription.mesh_refinement = None
    planned = refine_verify(
        refine_problem, task, candidates.solver, candidates.best, log=say, before_solve=budget.before_solve
    )
    independent = _independent_check(planned, problem, robot, say)
    former = _residual_refinement(refine_problem)
    fails = not (planned.solved and independent.get("ok"))
    if fails and former is not None and budget.allows("the fallback refinement"):
        say("refining again at the transcription's degree, by the residual alone ...")
        again = refine_verify(
            former, task, candidates.solver, candidates.best, log=say, before_solve=budget.before_solve
        )
        checked = _independent_check(again, problem, robot, say)
        first = len(candidates.best.steps)  # both refinements on record
        again.solution.steps = [*planned.solution.steps, *again.solution.steps[first:]]
        if again.solved and checked.get("ok"):
            planned, independent = again, checked
    status, reason = outcome(planned, independent)
    if budget.spent or budget.skipped:
        reason = f"{reason}; time budget of {budget.seconds:g} s spent" + (
            f" (not run: {', '.join(budget.skipped)})" if budget.skipped else ""
        )
    return PlanResult(
        problem=problem,
        robot=robot,
        task=task,
        status=status,
        reason=reason,
        solution=planned.solution,
        trajectory=planned.trajectory,
        verification=planned.verification,
        rewinding=records.get("rewinding"),
        search=records.get("search"),
        screening=records.get("screening"),
        scales=records.get("scales"),
        check=independent,
        time_budget=budget.summary(),
        candidates=candidates.rows,
        winner=candidates.winner,
        total_time_s=time.perf_counter() - started,
    )


def _residual_refinement(problem: Problem) -> Problem | None:
    """The problem with the former mesh refinement (the transcription's own degree, split by the
    residual alone): the fallback when the default's plan fails its verification or the
    independent check (whose splines of the 1 ms samples see the torque's steps: the default's
    longer degree-7 intervals can put them past its tolerance where the plan itself holds). None
    when the problem's refinement is that one already, or off."""
    tr = problem.transcription
    mr = tr.mesh_refinement
    if mr is None:
        return None
    if refinement_degree(tr) in (None, tr.degree) and mr.cost_tolerance is None:
        return None
    former = problem.model_copy(deep=True)
    former.transcription.mesh_refinement.degree = tr.degree
    former.transcription.mesh_refinement.cost_tolerance = None
    return former


SAMPLED_ITEMS = ("passive residual", "kinematics")
"""The check's items whose figures come from splines of the file's samples: at a sample period
too long for the plan's motion their estimators' own error exceeds the tolerance."""

FINER_SAMPLING = (2, 4, 8)
"""Divisions of the default sample period tried when only :data:`SAMPLED_ITEMS` fail."""


def _independent_check(planned: Planned, problem: Problem, robot: Robot, say: Log) -> dict:
    """The figures of :func:`planner.check` on the plan, as ``planner check`` computes them on the
    written CSV (the problem's sample period), without its open-loop re-simulation (six copies of
    the plant through every sample, 2-20 s a plan; ``planner check`` runs it on the CSV). A check
    that cannot run (bad input it raises) is a failed check: ``{"ok": False, "error": ...}``.

    Where only the items computed from splines of the samples fail (:data:`SAMPLED_ITEMS`) and the
    file does not set ``outputs.sample_period``, the check runs again at half, a quarter and an
    eighth of the period: a violent plan (the UTGR's swing-up in 0.82 s: accelerations to 1765
    rad/s^2) is not resolved by 1 ms samples, whose spline's acceleration then errs by 0.11 N m
    of passive torque where the plan's own polynomials hold to 3e-6. The first period at which
    every item holds is the outputs' (``"sample_period"`` in the returned dict, and why)."""
    try:
        report = check(planned.trajectory, problem, robot=robot, simulate=False)
    except PlannerError as exc:
        say(f"independent check not run: {exc}")
        return {"ok": False, "error": str(exc), "items": [], "notes": []}
    if report.ok:
        return report.as_dict()
    say("independent check: " + "; ".join(report.failure_lines()))
    period = float(problem.outputs.sample_period)
    if "sample_period" in problem.outputs.model_fields_set or any(
        f.name not in SAMPLED_ITEMS for f in report.failures
    ):
        return report.as_dict()
    for k in FINER_SAMPLING:
        times = planned.trajectory.uniform_times(period / k)
        finer = check(planned.trajectory, problem, robot=robot, simulate=False, times=times)
        if finer.ok:
            why = (
                f"written at {1e3 * period / k:g} ms samples: at {1e3 * period:g} ms the check's splines "
                f"do not resolve the motion ({'; '.join(report.failure_lines())})"
            )
            say(f"independent check at {1e3 * period / k:g} ms samples: every item holds; {why}")
            return {**finer.as_dict(), "sample_period": period / k, "sampling": why}
    return report.as_dict()


def _perturbation(problem: Problem) -> Callable[[Guess], Guess]:
    """Identity, or the rounding-level change of ``initial_guess.perturbation``."""
    spec = problem.initial_guess.perturbation
    if spec is None:
        return lambda guess: guess
    rng = np.random.default_rng(spec.seed)
    return lambda guess: perturbed(guess, spec.relative, rng)


def outcome(planned: Planned, independent: dict | None = None) -> tuple[str, str]:
    """(status, reason) of a plan: ``solved`` only when the NLP converged, the trajectory passed
    verification, and (when given) the independent check (:func:`_independent_check`'s dict) holds
    every item; otherwise ``failed`` naming what failed (the check's failing items, each with
    figure, tolerance and where)."""
    solution, verification = planned.solution, planned.verification
    if not solution.success:
        return "failed", f"the NLP did not converge ({solution.result.status})"
    if not verification.ok:
        v = verification
        brakes = (
            f", brake power {v.max_brake_power:.2e} W (tolerance {v.brake_power_tolerance:g})"
            if v.max_brake_power > 0 or v.brake_power_tolerance > 0
            else ""
        )
        return "failed", (
            f"verification failed: passive residual {v.max_passive_residual:.2e} N m "
            f"(tolerance {v.passive_tolerance:g}), bound violation {v.max_bound_violation:.2e}, "
            f"boundary error {v.max_boundary_error:.2e} (tolerance {v.bound_tolerance:g}){brakes}"
        )
    if independent is not None and not independent.get("ok", False):
        if "error" in independent:
            return "failed", f"independent check failed: it could not run: {independent['error']}"
        failing = [
            f"{i['name']} {i['figure']:.3e} {i['unit']} > {i['tolerance']:.1e}"
            + (f" at {i['where']}" if i.get("where") else "")
            for i in independent.get("items", [])
            if not i["ok"]
        ]
        return "failed", "independent check failed: " + "; ".join(failing)
    return "solved", "converged and verified"


__all__ = ["PlanResult", "outcome", "plan"]
