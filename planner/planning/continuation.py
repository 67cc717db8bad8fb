"""The continuation schedule of a problem: the solves before the objective's own."""

from __future__ import annotations

from ..ocp.solve import ContinuationStep, Schedule
from ..problem import Problem


def continuation_schedule(problem: Problem, *, effort_steps: int | None = None) -> Schedule:
    """A fixed-horizon minimum-effort solve (free-time problems, unless disabled), torque-bound
    scales, then decreasing effort weights, then the objective itself. ``effort_steps``: at most
    this many of the default effort weights, the largest first (None: all; a file's own
    ``continuation.effort_weights`` always stay): the random-path screening runs one (see
    ``RandomPathSpec.effort_steps``)."""
    objective, cont = problem.objective, problem.continuation
    efforts = cont.effort_weights
    if efforts is None:
        efforts = [w for w in (0.1, 0.01) if w > objective.effort] if objective.time > 0 else []
        efforts = efforts if effort_steps is None else efforts[:effort_steps]
    first = {"effort": efforts[0]} if efforts else {}
    steps: list[ContinuationStep] = []
    if problem.horizon.free and objective.time > 0 and cont.fixed_time_first:
        fixed = {"time": 0.0, "effort": max(objective.effort, 1.0), "energy": objective.energy}
        steps.append(ContinuationStep(fixed, 1.0, fix_time=True))
    steps += [ContinuationStep(first, float(s)) for s in cont.torque_scales]
    steps += [ContinuationStep({"effort": float(w)}) for w in efforts]
    steps.append(ContinuationStep())
    return Schedule(steps)
