"""What every initial-guess provider receives and returns.

A provider is a function ``provide(request) -> Provided``. It returns its guesses and anything
the pipeline must apply (a torque bound), instead of changing the OCP in place.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..ocp.guess import Guess
from ..problem import Problem
from ..robot import Robot
from ..tasks import TaskOCP


@dataclass
class GuessRequest:
    """The inputs of a provider."""

    problem: Problem
    task: TaskOCP
    log: Callable[[str], None] = lambda _msg: None
    best_T: float | None = None
    """Horizon of the best converged candidate so far [s] (None before any), for providers that
    run after the others (``after_candidates``)."""


@dataclass
class Provided:
    """The output of a provider."""

    guesses: list[Guess] = field(default_factory=list)
    torque_bound: np.ndarray | None = None
    """|u| <= bound [N m] per actuated joint, for the OCP the guesses are solved in."""
    record: dict[str, Any] = field(default_factory=dict)
    """Results to keep with the plan (``rewinding``, ``search``), by name."""
    screen: bool = False
    """Many raw guesses: solve them on the coarse transcription first (``initial_guess.screening``)
    and keep the best distinct ones."""
    screening: dict[str, Any] = field(default_factory=dict)
    """Overrides of ``initial_guess.screening`` for these guesses (``intervals``, ``agree``,
    ``min_starts``, ``max_iterations``, ``start_options``, ``scaling``, ``hops``, ``hop_patience``,
    ``hop_chains``, ``hop_round``, ``hop_check``, ``hop_iterations``; see
    :func:`planner.planning.screening.screen`)."""
    modes: dict[str, list[str]] | None = None
    """``task.modes`` for the OCP the guesses are solved in (phases of brake modes), when the
    provider chose them."""
    hop: Callable[[Guess, int], Guess] | None = None
    """``hop(centre, index)``: a perturbation of a converged coarse solution, for the screening's
    basin hops (None: no hops)."""


def perturbed(guess: Guess, relative: float, rng: np.random.Generator) -> Guess:
    """The guess with its state, control and horizon each scaled by (1 + relative r), r ~ N(0, 1)
    drawn once per component (a rounding-level change of the start)."""
    x0 = np.atleast_2d(guess.state(np.zeros(1)))
    u0 = np.atleast_2d(guess.control(np.zeros(1)))
    sx = 1.0 + relative * rng.standard_normal(x0.shape[1])
    su = 1.0 + relative * rng.standard_normal(u0.shape[1])
    sT = 1.0 + relative * rng.standard_normal()
    state, control = guess.state, guess.control
    return Guess(
        lambda t: np.atleast_2d(state(t)) * sx,
        lambda t: np.atleast_2d(control(t)) * su,
        guess.T * sT,
        guess.label,
        {**guess.info, "perturbed": relative},
    )


@dataclass(frozen=True)
class Provider:
    """A registered guess type."""

    provide: Callable[[GuessRequest], Provided]
    after_candidates: bool = False
    """Runs once the other guesses have been solved (it reads ``GuessRequest.best_T``)."""


def robot_content(robot: Robot) -> bytes:
    """What a provider's search depends on, as bytes for a key of the searches a process keeps:
    every body's inertial parameters, every joint's and frame's placement (the link lengths, the
    end effector), gravity, the joints' passive parameters (armature included) and effort limits,
    and which joints are actuated. Content, not identity: a robot loaded again is the same robot,
    a perturbed copy (a robustness study's) or one with a longer link is another."""
    model = robot.model
    parts = [model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)]
    parts += [model.jointPlacements[i].homogeneous for i in range(1, model.njoints)]
    parts += [frame.placement.homogeneous for frame in model.frames]
    parts += [np.asarray(model.gravity.linear), np.asarray(robot.effort_limit, dtype=float)]
    parts += list(robot.passive_parameters().values())
    parts.append(np.asarray(robot.actuated_v, dtype=float))
    names = [robot.joint_names, [frame.name for frame in model.frames]]
    return (
        np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in parts]).tobytes() + repr(names).encode()
    )
