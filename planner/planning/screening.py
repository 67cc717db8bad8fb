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

from collections.abc import Callable
from dataclasses import dataclass, field

from ..ocp.guess import Guess
from ..ocp.solve import OCPSolution, Schedule, uniform_fractions
from ..problem import Problem
from ..tasks import TaskOCP
from .steps import ocp_solver


@dataclass
class Screening:
    """The coarse solves of one provider's guesses."""

    transcription: str
    rows: list[dict] = field(default_factory=list)
    """Per guess: label, status, success, T [s], cost, iterations, solve time [s]."""
    kept: list[str] = field(default_factory=list)
    stopped_early: bool = False
    """The best basin was reached by ``agree`` starts before every guess was screened."""

    def summary(self) -> dict:
        return {
            "transcription": self.transcription,
            "starts": self.rows,
            "kept": self.kept,
            "stopped_early": self.stopped_early,
        }


def _agreeing(found: list[tuple[float, OCPSolution, str]]) -> int:
    """How many converged starts reached the best cost so far (within 1e-3 relative)."""
    if not found:
        return 0
    best = min(c for c, _, _ in found)
    return sum(abs(c - best) <= 1e-3 * max(1.0, abs(best)) for c, _, _ in found)


def coarse_problem(problem: Problem) -> Problem:
    """The problem on the screening's transcription (its method, the screening's degree and
    intervals, no mesh refinement)."""
    spec = problem.initial_guess.screening
    coarse = problem.model_copy(deep=True)
    tr = coarse.transcription
    tr.intervals = min(tr.intervals, spec.intervals)
    tr.degree = min(tr.degree, spec.degree)
    tr.mesh_refinement = None
    coarse.solver.max_iterations = min(coarse.solver.max_iterations, spec.max_iterations)
    return coarse


def screen(
    problem: Problem,
    task: TaskOCP,
    guesses: list[Guess],
    schedule: Schedule,
    say: Callable[[str], None] = lambda _msg: None,
) -> tuple[list[Guess], Screening]:
    """The best ``initial_guess.screening.keep`` distinct coarse solutions (by cost; distinct: 1e-3
    relative), as guesses marked converged (``info["converged"]``), best first."""
    spec = problem.initial_guess.screening
    coarse = coarse_problem(problem)
    tr = coarse.transcription
    solver = ocp_solver(coarse, task, label=f"{problem.name} (screening)")
    record = Screening(f"{tr.method} degree {tr.degree}, N = {tr.intervals}")
    say(f"screening {len(guesses)} guesses on {record.transcription} ...")
    found: list[tuple[float, OCPSolution, str]] = []
    for guess in guesses:
        solution = solver.solve(guess, uniform_fractions(tr.intervals), schedule)
        record.rows.append(
            {
                "label": guess.label,
                "status": solution.result.status,
                "success": solution.success,
                "T": solution.T,
                "cost": solution.cost,
                "iterations": solution.iterations,
                "solve_time_s": solution.solve_time_s,
            }
        )
        say(f"  {guess.label}: {solution.result.status}, T = {solution.T:.5g} s, cost = {solution.cost:.5g}")
        if solution.success:
            found.append((solution.cost, solution, guess.label))
        if len(record.rows) >= spec.min_starts and _agreeing(found) >= spec.agree:
            record.stopped_early = len(record.rows) < len(guesses)
            break
    found.sort(key=lambda item: item[0])
    kept: list[tuple[float, OCPSolution, str]] = []
    for cost, solution, label in found:
        if all(abs(cost - c) > 1e-3 * max(1.0, abs(c)) for c, _, _ in kept):
            kept.append((cost, solution, label))
        if len(kept) == spec.keep:
            break
    record.kept = [label for _, _, label in kept]
    out = []
    for _, solution, label in kept:
        guess = solution.as_guess(f"{label}, screened")
        guess.info = {"converged": True, "coarse_T": solution.T}
        out.append(guess)
    return out, record
