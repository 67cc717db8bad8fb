"""Initial guesses: one provider per module behind a registry, one signature
(``provide(GuessRequest) -> Provided``).

A new guess type is a new module plus one line in :data:`PROVIDERS`.
"""

from __future__ import annotations

from ..problem import Problem
from . import ap_chain, csv, free_path, linear, multistart, passive_path, random_paths, rewinding, simulation
from .base import GuessRequest, Provided, Provider
from .linear import linear_guess

PROVIDERS: dict[str, Provider] = {
    "linear": Provider(linear.provide),
    "csv": Provider(csv.provide),
    "simulation": Provider(simulation.provide),
    "passive_path": Provider(passive_path.provide),
    "rewinding": Provider(rewinding.provide),
    "multistart": Provider(multistart.provide, after_candidates=True),
    "random": Provider(random_paths.provide),
    "free_path": Provider(free_path.provide),
    "ap_chain": Provider(ap_chain.provide),
}


def guess_types(problem: Problem) -> list[str]:
    """The guess types of a problem: ``initial_guess.type``, or for ``auto`` the task kind's
    default: seed 003's A/P chain where ``task.modes`` gives brake phases, the global search of
    random paths when time is optimized (any task kind), the
    rewinding guess for a swing-up of fixed time, else the straight line (a collision-free path
    when the scene has obstacles)."""
    kind = problem.initial_guess.type
    if kind == "auto":
        if problem.task.modes:
            return ["ap_chain"]
        if problem.objective.time > 0:
            return ["random"]
        if problem.task.kind == "swing_up":
            return ["rewinding"]
        return ["free_path"] if problem.scene.active else ["linear"]
    return list(kind) if isinstance(kind, list) else [kind]


__all__ = ["PROVIDERS", "GuessRequest", "Provided", "Provider", "guess_types", "linear_guess"]
