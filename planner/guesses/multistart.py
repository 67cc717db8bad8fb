"""The global search (:func:`planner.ocp.search.multistart`) as a guess provider: its best
distinct solutions, explored around the best horizon found by the other guesses."""

from __future__ import annotations

from ..ocp import SolverSettings
from ..ocp.search import multistart
from .base import GuessRequest, Provided


def provide(request: GuessRequest) -> Provided:
    problem, task = request.problem, request.task
    ocp, ms, s = task.ocp, problem.initial_guess.multistart, problem.solver
    reference = request.best_T if request.best_T is not None else problem.horizon.guess
    request.log(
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
    request.log(
        f"multistart: {search.successes}/{search.starts} converged, best costs "
        f"{[round(c, 4) for c in search.costs]}"
    )
    return Provided(list(search.guesses), record={"search": search})
