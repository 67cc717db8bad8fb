"""Screening: many raw guesses are solved first on a coarse transcription (cheap: a few seconds
each), and only the best distinct coarse solutions go on to the problem's own transcription.

Local optima abound in minimum-time problems (book 4.3's PAA converges to T = 2.81, 2.36, 2.03 or
1.56 s depending on the stage order and the horizon of its passive-path guess); a fine solve from a
single guess lands in the basin of that guess, and which basin can change with rounding. Screening
makes the choice from many starts instead, and a basin reached from several starts is a result
that does not hang on the last digits of one of them: screening stops once ``agree`` starts (after
at least ``min_starts``) have reached the best cost so far.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field

import numpy as np

from ..ocp.guess import Guess
from ..ocp.solve import OCPSolution, Schedule, uniform_fractions
from ..problem import Problem, ScreeningSpec
from ..tasks import TaskOCP
from .budget import Budget
from .parallel import CoarseJob, can_fork_workers, local_pool, solve_start
from .steps import ocp_solver, transcription_of


@dataclass
class Screening:
    """The coarse solves of one provider's guesses."""

    transcription: str
    rows: list[dict] = field(default_factory=list)
    """Per guess: label, status, success, T [s], cost, iterations, solve time [s], which solve it
    ran (``solve``: continuation or objective) and its number of solves (``steps``)."""
    kept: list[str] = field(default_factory=list)
    stopped_early: bool = False
    """The best basin was reached by ``agree`` starts before every guess was screened."""
    workers: int = 1
    """Processes the starts ran in."""
    batch: int = 1
    """Starts read before the agreement rule is applied (the plan does not depend on ``workers``)."""
    schedule: list[dict] = field(default_factory=list)
    """The solves of each start: weights, torque scale and whether the horizon was fixed."""
    hops: list[dict] = field(default_factory=list)
    """Per basin hop (after the starts, see :func:`screen`): the row of a start, and ``improved``
    (it became the centre of the next hops)."""
    wall_time_s: float = 0.0

    @property
    def counts(self) -> dict[str, int]:
        """Starts screened, converged, failed, and failed on NaN or Inf (discarded, never silently)."""
        nan = sum(_non_finite(r) for r in self.rows)
        converged = sum(bool(r["success"]) for r in self.rows)
        return {
            "screened": len(self.rows),
            "converged": converged,
            "failed": len(self.rows) - converged - nan,
            "non_finite": nan,
        }

    def summary(self) -> dict:
        return {
            "transcription": self.transcription,
            "starts": self.rows,
            "counts": self.counts,
            "kept": self.kept,
            "stopped_early": self.stopped_early,
            "workers": self.workers,
            "batch": self.batch,
            "schedule": self.schedule,
            "hops": self.hops,
            "hop_counts": {
                "hops": len(self.hops),
                "converged": sum(bool(r["success"]) for r in self.hops),
                "improved": sum(bool(r["improved"]) for r in self.hops),
            },
            "wall_time_s": self.wall_time_s,
        }


def _row(label: str, solution: OCPSolution, say: Callable[[str], None]) -> dict:
    """The record of one coarse solve (and its progress line)."""
    say(f"  {label}: {solution.result.status}, T = {solution.T:.5g} s, cost = {solution.cost:.5g}")
    return {
        "label": label,
        "status": solution.result.status,
        "success": solution.success,
        "T": solution.T,
        "cost": solution.cost,
        "iterations": solution.iterations,
        "solve_time_s": solution.solve_time_s,
    }


AGREEMENT = 1e-3
"""Relative cost difference within which two converged starts count as reaching the same basin."""


def _distinct(found: list[tuple[float, OCPSolution, str]]) -> list[tuple[float, OCPSolution, str]]:
    """The distinct basins of ``found`` (costs more than :data:`AGREEMENT` relative apart), best first."""
    basins: list[tuple[float, OCPSolution, str]] = []
    for item in sorted(found, key=lambda item: item[0]):
        if all(abs(item[0] - c) > AGREEMENT * max(1.0, abs(c)) for c, _, _ in basins):
            basins.append(item)
    return basins


def _hop(
    runner: _Serial | _Pooled,
    hop: Callable[[Guess, int], Guess],
    found: list[tuple[float, OCPSolution, str]],
    record: Screening,
    say: Callable[[str], None],
    *,
    hops: int,
    patience: int,
    chains: int,
    rounds: int,
    budget: Budget | None,
    check: int | None = None,
) -> None:
    """Monotonic basin hopping (see :func:`screen`): ``chains`` chains, each from the next best
    distinct basin of the starts, sharing ``hops``, in rounds of ``rounds`` hops from one centre;
    the converged hops are added to ``found`` and recorded in ``record.hops``."""
    index = 0
    for chain, (cost, solution, label) in enumerate(_distinct(found)[:chains]):
        centre, since = solution.as_guess(label), 0
        limit = patience if check is None else check
        say(
            f"basin hopping from cost {cost:.5g} (chain {chain + 1}, "
            + (
                f"{patience} hops in a row without gain) ..."
                if check is None
                else f"{check} hops to test the agreement) ..."
            )
        )
        while index < hops and since < limit:
            if budget is not None and not budget.allows(f"basin hopping ({hops - index} hops)"):
                say(f"  time budget spent: {hops - index} hops not run")
                return
            moved = [hop(centre, index + i) for i in range(min(rounds, hops - index))]
            futures = [
                runner.submit(runner.disc.guess(g.state, g.control, g.T), Schedule.single()) for g in moved
            ]
            for guess, future in zip(moved, futures, strict=True):
                index += 1
                result = runner.solution(future)
                row = _row(guess.label, result, say)
                row["chain"], row["improved"] = chain + 1, False
                record.hops.append(row)
                if not result.success or _non_finite(row):
                    since += 1
                    continue
                found.append((result.cost, result, guess.label))
                if result.cost < cost - 1e-4 * max(1.0, abs(cost)):
                    if cost - result.cost > AGREEMENT * max(1.0, abs(cost)):
                        limit = patience  # another basin: the agreement is refuted, the chain goes on
                    cost, centre, since, row["improved"] = result.cost, result.as_guess(guess.label), 0, True
                    say(f"  new centre: cost {cost:.5g}, T = {result.T:.5g} s")
                else:
                    since += 1


def _non_finite(row: dict) -> bool:
    """A start whose evaluation gave NaN or Inf (IPOPT's Invalid_Number_Detected, an evaluation
    error, or a non-finite cost or horizon)."""
    status = str(row["status"])
    return (
        "Invalid_Number" in status
        or status.startswith("error")
        or not (math.isfinite(row["cost"]) and math.isfinite(row["T"]))
    )


def _agreeing(found: list[tuple[float, OCPSolution, str]]) -> int:
    """How many converged starts reached the best cost so far (within :data:`AGREEMENT` relative)."""
    if not found:
        return 0
    best = min(c for c, _, _ in found)
    return sum(abs(c - best) <= AGREEMENT * max(1.0, abs(best)) for c, _, _ in found)


COARSE_IPOPT_OPTIONS: dict[str, float] = {"max_hessian_perturbation": 1e8}
"""IPOPT options of every coarse solve (starts and hops), under the problem's own.

``max_hessian_perturbation`` caps the regularization IPOPT adds to the Lagrangian's Hessian to
correct its inertia (default 1e20). A coarse solve of a minimum-time problem can enter a region
where the correction climbs to 1e16-1e19 while the dual infeasibility reaches 1e17: each
iteration then factorizes the KKT matrix a dozen times or more (MUMPS reallocating its work
space) for a step of about 1e-16 of the gradient. Capped, IPOPT goes to its restoration phase
instead. Book 4.4's first start took 248 iterations in 8.1 s (its last solve 146 in 8.0 s, 55 ms
each) before, 377 in 2.6 s (7 ms each) after; its three starts 25.3 -> 11.9 s, its plan 39.4 ->
26.7 s, the same T* to 1e-9 s. Over the robot zoo the plans keep their T* on 12 of 13 robots and
the walls sum to 13 % less (README, Benchmarks). A capped solve can also end elsewhere: one Spong
start of tests/test_search.py converges to cost 4.783 (a point its rescaled hops leave), against
4.624 uncapped."""


def coarse_problem(
    problem: Problem, intervals: int | None = None, spec: ScreeningSpec | None = None
) -> Problem:
    """The problem on the screening's transcription (its method, the screening's degree and
    intervals or ``intervals``, its iteration limit, its brake relaxation, no mesh refinement,
    IPOPT's :data:`COARSE_IPOPT_OPTIONS` under the problem's own solver options);
    ``spec``: the screening settings (default: the problem's)."""
    spec = spec or problem.initial_guess.screening
    coarse = problem.model_copy(deep=True)
    tr = coarse.transcription
    tr.intervals = intervals if intervals is not None else min(tr.intervals, spec.intervals)
    tr.degree = min(tr.degree, spec.degree)
    tr.mesh_refinement = None
    tr.brake_relaxation = max(tr.brake_relaxation, spec.brake_relaxation)
    coarse.solver.max_iterations = min(coarse.solver.max_iterations, spec.max_iterations)
    if coarse.solver.name == "ipopt":
        coarse.solver.options = {**COARSE_IPOPT_OPTIONS, **coarse.solver.options}
    return coarse


class _Serial:
    """The starts solved one by one in this process (the NLP built once)."""

    lookahead = 0

    def __init__(self, coarse: Problem, task: TaskOCP) -> None:
        self.solver = ocp_solver(coarse, task, label=f"{coarse.name} (screening)", codegen=True)
        self.fractions = uniform_fractions(coarse.transcription.intervals)
        self.disc = self.solver.solver(self.fractions)[0]

    def submit(self, w0: np.ndarray, schedule: Schedule) -> Future:
        future: Future = Future()
        future.set_result(self.solver.solve(w0, self.fractions, schedule))
        return future

    def solution(self, future: Future) -> OCPSolution:
        return future.result()


class _Pooled:
    """The starts solved as independent tasks of an executor (see :mod:`.parallel`). The pool is
    kept fed ``lookahead`` starts beyond the batch being read (a batch, or one start per worker
    where there are more workers), so a worker whose start finished early takes the next one
    instead of waiting for the slowest start of its batch; results are read in order."""

    def __init__(self, coarse: Problem, task: TaskOCP, executor: Executor, lookahead: int) -> None:
        self.coarse, self.executor, self.lookahead = coarse, executor, lookahead
        self.bound = tuple(float(b) for b in task.u_bounds[1])
        tr = coarse.transcription
        self.disc = transcription_of(tr).build(task.ocp, uniform_fractions(tr.intervals))

    def submit(self, w0: np.ndarray, schedule: Schedule) -> Future:
        return self.executor.submit(solve_start, CoarseJob(self.coarse, self.bound, schedule, w0))

    def solution(self, future: Future) -> OCPSolution:
        result, steps = future.result()
        return OCPSolution(self.disc, self.disc.unpack(result.w), result, steps)


def _starts(
    runner: _Serial | _Pooled,
    guesses: list[Guess],
    schedule: Schedule,
    record: Screening,
    found: list[tuple[float, OCPSolution, str]],
    say: Callable[[str], None],
    spec: ScreeningSpec,
    batch: int,
    budget: Budget | None,
) -> bool:
    """Screen ``guesses`` in batches (see :func:`screen`) until the agreement rule holds; after
    that only the guesses marked ``info["after_agreement"]`` are screened. The converged starts
    are added to ``found``; returns whether the starts agreed."""
    pending = deque(guesses)
    queued: deque[tuple[Guess, Future]] = deque()
    agreed = False
    while pending or queued:
        if budget is not None and not budget.allows(f"screening of {len(pending) + len(queued)} starts"):
            say(f"  time budget spent: {len(pending) + len(queued)} starts not screened")
            break
        while pending and len(queued) < batch + runner.lookahead:
            g = pending.popleft()
            solve = Schedule.single() if g.info.get("solve") == "objective" else schedule
            queued.append((g, runner.submit(runner.disc.guess(g.state, g.control, g.T), solve)))
        for _ in range(min(batch, len(queued))):
            guess, future = queued.popleft()
            solution = runner.solution(future)
            record.rows.append(_row(guess.label, solution, say))
            record.rows[-1].update(solve=guess.info.get("solve", "continuation"), steps=len(solution.steps))
            if solution.success and not _non_finite(record.rows[-1]):
                found.append((solution.cost, solution, guess.label))
        if not agreed and len(record.rows) >= spec.min_starts and _agreeing(found) >= spec.agree:
            agreed, before = True, len(pending) + len(queued)
            for g, future in queued:  # the starts ahead that the stop rule did not need
                if not g.info.get("after_agreement"):
                    future.cancel()
            queued = deque((g, f) for g, f in queued if g.info.get("after_agreement"))
            pending = deque(g for g in pending if g.info.get("after_agreement"))
            record.stopped_early = len(pending) + len(queued) < before
            if pending or queued:
                say(f"  the starts agree; {len(pending) + len(queued)} marked to run after agreement follow")
    for _, future in queued:  # what the budget left unread
        future.cancel()
    return agreed


# Longer than 60 lines: the loop of batches with its stop rules (agreement, budget) and the
# record of every start read best together.
def screen(
    problem: Problem,
    task: TaskOCP,
    guesses: list[Guess],
    schedule: Schedule,
    say: Callable[[str], None] = lambda _msg: None,
    overrides: dict | None = None,
    *,
    executor: Executor | None = None,
    workers: int = 1,
    budget: Budget | None = None,
    hop: Callable[[Guess, int], Guess] | None = None,
) -> tuple[list[Guess], Screening]:
    """The best ``initial_guess.screening.keep`` distinct coarse solutions (by cost; distinct: 1e-3
    relative), as guesses marked converged (``info["converged"]``), best first.

    ``overrides``: screening settings of the provider (``intervals``, ``agree``, ``min_starts``,
    ``keep_within``: keep a distinct basin only within this relative cost of the best;
    ``start_options``: solver options of the starts' solves, under the problem's own;
    ``max_iterations`` of a start's solves, ``hop_iterations`` of a hop's; ``scaling``: the
    coarse NLP's variable scaling, ``transcription.scaling``'s choices). A guess runs
    ``schedule``, or the objective alone where it is marked ``info["solve"] == "objective"``.
    ``executor`` (or ``workers`` > 1: a local pool of that many processes) solves the starts as
    independent tasks, queued ahead of the batch being read. The agreement rule is applied after
    each batch of results (``overrides`` ``batch``, default 1) in the order of ``guesses``, in
    this process as in any pool, so the result depends neither on which worker finished first
    nor on how many there are (the queued starts the rule did not need are cancelled, or run out
    unread). Once it holds, only the guesses marked
    ``info["after_agreement"]`` are still screened. ``budget``: no batch is read once it is spent.

    Basin hopping (``overrides`` ``hops`` > 0 and a ``hop(centre, index)`` perturbation, see
    :func:`planner.guesses.random_paths.hopper`): when the starts did not agree, the best coarse
    solution so far is perturbed and the perturbation solved for the objective alone (one solve
    from a path that is nearly dynamic, a fraction of a start's cost); a hop that lowers the best
    cost by more than 1e-4 relative becomes the centre of the next ones (monotonic basin hopping).
    Hopping stops after ``hop_patience`` hops in a row without such a gain, after ``hops`` hops, or
    at the budget. When the starts agreed (and the guesses screened after agreement found nothing
    better), ``hop_check`` hops test the agreement: without a gain hopping stops after them; a
    gain of more than the agreement's 1e-3 relative refutes it and the chain goes on as above; a
    smaller one (the same basin, a shade lower) moves the centre and starts another ``hop_check``
    hops. The hops run in rounds of ``hop_round`` from the same centre
    (in parallel where there are workers), read in order, so the result depends neither on the
    workers' timing nor on their number. Their solutions join the starts' in the choice of the
    kept basins."""
    overrides = dict(overrides or {})
    intervals, keep_within = overrides.pop("intervals", None), overrides.pop("keep_within", math.inf)
    hops, patience = overrides.pop("hops", 0), overrides.pop("hop_patience", 1)
    chains, rounds = overrides.pop("hop_chains", 1), overrides.pop("hop_round", 1)
    check, hop_iterations = overrides.pop("hop_check", 0), overrides.pop("hop_iterations", None)
    start_options, scaling = overrides.pop("start_options", {}), overrides.pop("scaling", None)
    batch = max(1, int(overrides.pop("batch", 1)))
    spec = problem.initial_guess.screening.model_copy(update=overrides)
    coarse = coarse_problem(budget.limit(problem) if budget else problem, intervals, spec)
    task = task.with_brake_relaxation(coarse.transcription.brake_relaxation)  # as the pool's workers build it
    if scaling is not None:
        coarse.transcription.scaling = scaling
    if coarse.transcription.scaling == "robot":
        task = task.with_robot_scaling()
    hop_coarse = coarse.model_copy(deep=True)  # the hops keep the problem's own options
    coarse.solver.options = {**start_options, **coarse.solver.options}
    if hop_iterations is not None:
        hop_coarse.solver.max_iterations = min(coarse.solver.max_iterations, hop_iterations)
    if hop_coarse.solver == coarse.solver:  # the same NLP solver: built once
        hop_coarse = coarse
    tr = coarse.transcription
    started = time.perf_counter()
    scaled = ", scaled by the robot" if tr.scaling == "robot" else ""
    record = Screening(f"{tr.method} degree {tr.degree}, N = {tr.intervals}{scaled}")
    record.schedule = [dataclasses.asdict(step) for step in schedule.steps]
    with contextlib.ExitStack() as stack:
        if executor is None and workers > 1 and len(guesses) > 1 and not can_fork_workers():
            say(
                f"screening: {workers} workers asked, but this process is a worker itself (a Dask worker's "
                "tasks are daemonic); the starts run here, one after another"
            )
            workers = 1
        if executor is None and workers > 1 and len(guesses) > 1:
            executor = stack.enter_context(local_pool(min(workers, len(guesses))))
        lookahead = max(batch, workers)

        def runner_of(problem: Problem) -> _Serial | _Pooled:
            if executor is None:
                return _Serial(problem, task)
            return _Pooled(problem, task, executor, lookahead)

        runner = runner_of(coarse)
        record.workers, record.batch = (workers if executor is not None else 1), batch
        say(
            f"screening {len(guesses)} guesses on {record.transcription}"
            + (f", {batch} at a time" if batch > 1 else "")
            + (f", in {record.workers} worker processes" if executor is not None else "")
            + " ..."
        )
        found: list[tuple[float, OCPSolution, str]] = []
        agreed = _starts(runner, guesses, schedule, record, found, say, spec, batch, budget)
        agreed = agreed and _agreeing(found) >= spec.agree  # the guesses screened after it may beat it
        if hop is not None and hops > 0 and found and (check > 0 or not agreed):
            _hop(
                runner if hop_coarse is coarse else runner_of(hop_coarse),
                hop,
                found,
                record,
                say,
                hops=hops,
                patience=patience,
                chains=chains,
                rounds=rounds,
                budget=budget,
                check=check if agreed else None,
            )
    record.wall_time_s = time.perf_counter() - started
    counts = record.counts
    if counts["non_finite"]:
        say(
            f"  {counts['non_finite']} of {counts['screened']} starts discarded: NaN or Inf in their evaluation"
        )
    basins = _distinct(found)
    best = basins[0][0] if basins else 0.0
    kept = [b for b in basins if b[0] <= best + keep_within * max(1.0, abs(best))][: spec.keep]
    record.kept = [label for _, _, label in kept]
    out = []
    for _, solution, label in kept:
        guess = solution.as_guess(f"{label}, screened")
        guess.info = {"converged": True, "coarse_T": solution.T}
        out.append(guess)
    return out, record
