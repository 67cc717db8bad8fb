"""A wall-time budget for a whole plan (``planner solve --time-budget S``).

The pipeline starts no new solve once the budget is spent, and every NLP it builds gets IPOPT's
``max_wall_time`` set to what remains, so no single solve runs far past the budget. The plan then
reports the best result found as such (``summary.json``: ``time_budget``).

``PLANNER_TIME_BUDGET`` (seconds) is the default budget of every plan when neither the caller nor
the problem file gives one (the test suite sets it, so a slow path fails fast with its reason).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass, field

from ..errors import ProblemError
from ..problem import Problem

ENVIRONMENT = "PLANNER_TIME_BUDGET"


@dataclass
class Budget:
    seconds: float | None
    """The budget [s]; None: unlimited."""
    started: float = field(default_factory=time.perf_counter)
    skipped: list[str] = field(default_factory=list)
    """What was not run because the budget was spent."""

    @classmethod
    def of(cls, problem: Problem, seconds: float | None = None) -> Budget:
        """The caller's budget, else the problem's ``solver.time_budget``, else the environment's."""
        if seconds is None:
            seconds = problem.solver.time_budget
        if seconds is None and os.environ.get(ENVIRONMENT):
            text = os.environ[ENVIRONMENT]
            try:
                seconds = float(text)
            except ValueError:
                raise ProblemError(f"{ENVIRONMENT}: expected a number of seconds, got {text!r}") from None
        if seconds is not None and not (seconds > 0 and math.isfinite(seconds)):
            raise ProblemError(f"time budget: expected a positive number of seconds, got {seconds}")
        return cls(seconds)

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    @property
    def remaining(self) -> float:
        return math.inf if self.seconds is None else self.seconds - self.elapsed

    @property
    def spent(self) -> bool:
        return self.remaining <= 0.0

    def allows(self, what: str) -> bool:
        """Whether ``what`` may start; recorded as skipped if not."""
        if self.spent:
            self.skipped.append(what)
            return False
        return True

    def limit(self, problem: Problem) -> Problem:
        """The problem with IPOPT's ``max_wall_time`` set to the remaining budget (unchanged when
        unlimited or for other solvers)."""
        if self.seconds is None or problem.solver.name != "ipopt":
            return problem
        limited = problem.model_copy(deep=True)
        limited.solver.options = self._capped(limited.solver.options)
        return limited

    def _capped(self, options: dict) -> dict:
        """``options`` with IPOPT's ``max_wall_time`` at most the remaining budget (at least 1 s):
        a lower limit already there (the file's, or one set before) is kept."""
        remaining = max(self.remaining, 1.0)
        own = options.get("max_wall_time")
        return {**options, "max_wall_time": min(float(own), remaining) if own else remaining}

    def before_solve(self, solver, what: str) -> bool:
        """A hook for the solves of a loop (the mesh refinement's rounds): False (and ``what``
        recorded as skipped) once the budget is spent; else ``solver``'s IPOPT ``max_wall_time``
        is set to what remains, so each new NLP gets the budget left when it starts, not the one
        left when the loop began."""
        if not self.allows(what):
            return False
        if self.seconds is not None and solver.settings.name == "ipopt":
            options = self._capped(solver.settings.options)
            solver.settings = dataclasses.replace(solver.settings, options=options)
        return True

    def summary(self) -> dict | None:
        if self.seconds is None:
            return None
        return {
            "seconds": self.seconds,
            "elapsed_s": self.elapsed,
            "spent": self.spent or bool(self.skipped),
            "skipped": self.skipped,
        }


__all__ = ["ENVIRONMENT", "Budget"]
