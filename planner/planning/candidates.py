"""Candidates of a plan: one converged (or not) solve per guess, and the best of them."""

from __future__ import annotations

from dataclasses import dataclass

from ..ocp.solve import OCPSolution


@dataclass
class Candidate:
    """The outcome of the solve from one guess."""

    label: str
    status: str
    success: bool
    final_time: float
    """[s]"""
    cost: float
    iterations: int
    solve_time_s: float

    @classmethod
    def of(cls, label: str, solution: OCPSolution) -> Candidate:
        return cls(
            label,
            solution.result.status,
            solution.success,
            solution.T,
            solution.cost,
            solution.iterations,
            solution.solve_time_s,
        )

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def better(solution: OCPSolution, best: OCPSolution | None) -> bool:
    """Whether ``solution`` replaces ``best``: the first one, or a converged one that is the first
    converged or cheaper by more than 1e-9."""
    return best is None or (solution.success and (not best.success or solution.cost < best.cost - 1e-9))
