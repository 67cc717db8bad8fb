"""Initial guesses: one provider per module behind a registry, one signature
(``provide(GuessRequest) -> Provided``).

A new guess type is a new module plus one line in :data:`PROVIDERS`.
"""

from __future__ import annotations

from ..problem import Problem
from . import csv, linear, multistart, passive_path, rewinding, simulation
from .base import GuessRequest, Provided, Provider
from .linear import linear_guess

PROVIDERS: dict[str, Provider] = {
    "linear": Provider(linear.provide),
    "csv": Provider(csv.provide),
    "simulation": Provider(simulation.provide),
    "passive_path": Provider(passive_path.provide),
    "rewinding": Provider(rewinding.provide),
    "multistart": Provider(multistart.provide, after_candidates=True),
}


def guess_types(problem: Problem) -> list[str]:
    """The guess types of a problem: ``initial_guess.type``, or for ``auto`` the task kind's
    default (a swing-up: rewinding, and the multistart search when time is optimized)."""
    kind = problem.initial_guess.type
    if kind == "auto":
        if problem.task.kind == "swing_up":
            return ["rewinding", "multistart"] if problem.objective.time > 0 else ["rewinding"]
        return ["linear"]
    return list(kind) if isinstance(kind, list) else [kind]


__all__ = ["PROVIDERS", "GuessRequest", "Provided", "Provider", "guess_types", "linear_guess"]
