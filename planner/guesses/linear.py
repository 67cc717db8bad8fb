"""The straight line between the boundary guesses, at zero torque."""

from __future__ import annotations

from ..ocp.guess import Guess, linear
from ..tasks import TaskOCP
from .base import GuessRequest, Provided


def linear_guess(task: TaskOCP) -> Guess:
    """Straight line from the initial to the final guess point over the horizon guess."""
    ocp = task.ocp
    return linear(task.x0_guess, task.xT_guess, ocp.T or ocp.T_guess, ocp.nu)


def provide(request: GuessRequest) -> Provided:
    return Provided([linear_guess(request.task)])
