"""Random smooth paths between the boundary states: the starts of the global search.

A minimal problem file names a robot and a boundary and nothing about how to get there. The
search then does what a plain direct-collocation multistart does, with its scales read from the
robot (:mod:`planner.guesses.scales`) instead of from a book: each start is a path

    q(s) = q0 + (qT - q0) rho(s) + sum_{k=1..K} a_k sin(k pi s),   s = t / T,

with rho(s) = s for every other start and, for the others, a swing of growing amplitude that turns
back 1 to about 2 T / period times before it arrives (:func:`_progress`), a_k ~ N(0, amplitude^2)
rad per joint, its consistent velocities, zero torque, and a horizon
T drawn log-uniformly from ``horizons`` x the robot's horizon estimate. For a share ``revolutions``
of these starts (those whose drawn joint is not the base joint), a copy that adds to that joint a
full-revolution excursion (a raised-cosine bump of pi to 3 pi rad, :func:`_excursion`) follows
them all: the fastest swing-ups of the zoo's Acrobots turn the elbow once around and back (the
reference optima reach q2 = -7.0 and -9.1 rad), which paths of 1 rad waves never start near.
The copies are screened after the plain starts, and also when those agreed on a best basin
(``info["after_agreement"]``): on acrobot_tiny_strong 6 of the first 8 starts agreed on
T = 1.07 s, and a copy that turns the elbow led to T* = 0.77 s.

Every other start (``start_solve: alternate``) is solved for the objective alone on the coarse
mesh, the others through the continuation (at its own horizon for minimum effort, one effort
step, the objective), each under IPOPT's adaptive barrier (``start_options``): the objective
alone costs a third and serves the strong robots, the continuation finds the pumping swing-ups
of weak motors (``info["solve"]``; a copy is solved as its plain start).
K, the number of half-swings the path makes, is drawn from 1 to about 2 T / period (a swing-up
that needs several pumps starts from paths that swing). The paths satisfy the boundary states
but not the dynamics: the coarse collocation solves of the screening make them dynamic, and the
best basins reached by several independent starts go on to the fine mesh.

When the starts do not agree (on the zoo's Acrobots every converged start lands in a basin of its
own), the screening hops (:func:`hopper`, monotonic basin hopping): the best coarse solution is
replayed on a perturbed horizon with waves added to its path, and now and then a revolution of a
free joint, and solved again for the objective. A hop starts near a dynamic path, so it costs a
fraction of a start (0.1-0.3 s against about 1 s on acrobot_unit's coarse mesh), and a sequence
of hops walks down a funnel of basins that independent starts reach only by chance: from the
best of 16 starts, realaigym_acrobot's hops reach the reference's T* = 1.778 s, which 1 of the
reference's 200 starts found.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..ocp.guess import Guess
from ..problem import RandomPathSpec
from ..tasks import TaskOCP
from .base import GuessRequest, Provided
from .scales import Scales, robot_scales


def _progress(s: np.ndarray, swings: int) -> tuple[np.ndarray, np.ndarray]:
    """rho(s) and d rho / ds: the fraction of the way from q0 to qT. ``swings`` = 0: the straight
    line rho = s; K > 0: rho = (-1)^K sigma cos(pi K sigma) on the minimum-jerk sigma(s), a swing of
    growing amplitude that turns back K times and arrives at rest (rho(1) = 1, rho'(1) = 0)."""
    if swings == 0:
        return s, np.ones_like(s)
    sigma = 10 * s**3 - 15 * s**4 + 6 * s**5
    dsigma = 30 * s**2 - 60 * s**3 + 30 * s**4
    sign = -1.0 if swings % 2 else 1.0
    phase = math.pi * swings * sigma
    rho = sign * sigma * np.cos(phase)
    drho = sign * (np.cos(phase) - phase * np.sin(phase)) * dsigma
    return rho, drho


def _excursion(s: np.ndarray, centre: float, width: float) -> tuple[np.ndarray, np.ndarray]:
    """b(s) and d b / ds of the raised-cosine bump (1 + cos(pi z)) / 2, z = (s - centre) / width,
    zero outside |z| < 1 (b = 1 at the centre; smooth: b and b' vanish at the edges)."""
    z = (s - centre) / width
    inside = np.abs(z) < 1.0
    b = np.where(inside, 0.5 * (1.0 + np.cos(math.pi * z)), 0.0)
    db = np.where(inside, -0.5 * math.pi * np.sin(math.pi * z) / width, 0.0)
    return b, db


Excursion = tuple[int, float, float, float]
"""(joint index, amplitude [rad], centre, half-width) of a bump in s = t / T."""


def _add_excursion(q: np.ndarray, v: np.ndarray, s: np.ndarray, excursion: Excursion, T: float) -> None:
    """Add the bump ``excursion`` to the angles ``q`` and velocities ``v`` (rows at s = t / T),
    in place."""
    joint, amplitude, centre, width = excursion
    b, db = _excursion(s, centre, width)
    q[:, joint] += amplitude * b
    v[:, joint] += amplitude * db / T


def random_path(
    x0: np.ndarray,
    xT: np.ndarray,
    T: float,
    amplitudes: np.ndarray,
    nu: int,
    label: str,
    swings: int = 0,
    excursion: Excursion | None = None,
) -> Guess:
    """The guess q(s) = q0 + (qT - q0) rho(s) + sum_k a_k sin(k pi s) (``amplitudes``: K x nq;
    rho: see :func:`_progress`), plus ``A b(s)`` on one joint for an ``excursion`` (joint, A,
    centre, half-width; b: :func:`_excursion`)."""
    nq = len(x0) // 2
    q0, qT = np.asarray(x0[:nq], dtype=float), np.asarray(xT[:nq], dtype=float)
    k = np.arange(1, amplitudes.shape[0] + 1, dtype=float)

    def state(t):
        s = np.clip(np.atleast_1d(t) / T, 0.0, 1.0)[:, None]
        rho, drho = _progress(s, swings)
        waves = np.sin(math.pi * s * k[None, :])
        slopes = math.pi * k[None, :] * np.cos(math.pi * s * k[None, :])
        q = q0 + rho * (qT - q0) + waves @ amplitudes
        v = (drho * (qT - q0) + slopes @ amplitudes) / T
        if excursion is not None:
            _add_excursion(q, v, s[:, 0], excursion, T)
        return np.hstack([q, v])

    return Guess(state, lambda t: np.zeros((len(np.atleast_1d(t)), nu)), T, label)


def coarse_intervals(scales: Scales, T_max: float, per_period: int, minimum: int) -> int:
    """Intervals of a coarse mesh that resolves ``per_period`` intervals per oscillation period
    over the longest horizon tried (at least ``minimum``; at most 400)."""
    if scales.period is None:
        return minimum
    return int(min(400, max(minimum, math.ceil(per_period * T_max / scales.period))))


def random_guesses(request: GuessRequest) -> tuple[list[Guess], Scales]:
    spec = request.problem.initial_guess.random
    task = request.task
    scales = robot_scales(task)
    rng = np.random.default_rng(spec.seed)
    low, high = (math.log(f * scales.horizon) for f in spec.horizons)
    lo_T, hi_T = task.ocp.T_bounds
    nq = task.robot.nq
    turning = _turning_joints(task)
    revolutions = np.random.default_rng([spec.seed, 1])  # apart: the plain starts stay as they were
    guesses, turned = [], []
    for i in range(spec.starts):
        T = float(np.clip(math.exp(rng.uniform(low, high)), lo_T, hi_T)) if task.ocp.T is None else task.ocp.T
        swings = 1 if scales.period is None else max(1, round(2.0 * T / scales.period))
        K = int(rng.integers(1, swings + 2))
        amplitudes = rng.normal(0.0, spec.amplitude, (K, nq))
        turns = int(rng.integers(1, swings + 1)) if i % 2 else 0  # every other start swings
        label = f"random {i + 1} (T = {T:.3g} s, {K} waves" + (f", {turns} turns" if turns else "")
        solve = (
            spec.start_solve
            if spec.start_solve != "alternate"
            else ("objective" if i % 2 else "continuation")
        )
        guesses.append(
            random_path(task.x0_guess, task.xT_guess, T, amplitudes, task.ocp.nu, label + ")", turns)
        )
        guesses[-1].info["solve"] = solve
        draw = revolutions.uniform(size=6)  # drawn for every start: each start's draw is its own
        joint = turning[min(int(draw[1] * len(turning)), len(turning) - 1)] if turning else 0
        # not the base joint: turned once more around, it repeats the swing-up's own motion (on
        # the zoo no such copy ever won; the winning copies all turn the elbow)
        if joint > 0 and draw[0] < spec.revolutions:
            amplitude = math.copysign(math.pi * (1.0 + 2.0 * draw[2]), draw[3] - 0.5)
            centre = 0.3 + 0.5 * draw[4]  # the bump inside (0, 1): the boundary states stay exact
            excursion = (joint, amplitude, centre, (0.5 + 0.5 * draw[5]) * min(centre, 1.0 - centre))
            label += f", joint {joint + 1} around by {amplitude:.2g} rad)"
            copy = random_path(
                task.x0_guess, task.xT_guess, T, amplitudes, task.ocp.nu, label, turns, excursion
            )
            copy.info.update(after_agreement=True, solve=solve)
            turned.append(copy)
    return guesses + turned, scales


def hopper(task: TaskOCP, spec: RandomPathSpec) -> Callable[[Guess, int], Guess]:
    """The basin hops of the screening (:func:`planner.planning.screening.screen`): ``hop(centre,
    index)`` is the converged coarse solution ``centre`` moved to another basin's neighbourhood,
    drawn from its own stream (``numpy.random.default_rng([spec.seed, 2, index])``): the horizon
    scaled by exp(N(0, 0.25^2)) (the path replayed on it, velocities rescaled, the same torques),
    plus sum_{k=1..4} a_k sin(k pi s) on every joint with a_k ~ N(0, (sigma / k)^2) and sigma
    log-uniform in ``spec.hop_amplitudes``, and for a share ``spec.hop_revolutions`` a revolution
    (+-2 pi, the raised-cosine bump of :func:`_excursion`) on a joint free to turn other than the
    base. The horizon stays within the problem's bounds (and fixed where the problem fixes it).
    The boundary angles stay exact; the waves' slopes change the end velocities, which the
    collocation's boundary conditions restore."""
    nq = task.robot.nq
    turning = [j for j in _turning_joints(task) if j > 0]
    low, high = (math.log(a) for a in spec.hop_amplitudes)
    k = np.arange(1, 5, dtype=float)
    lo_T, hi_T = task.ocp.T_bounds

    def hop(centre: Guess, index: int) -> Guess:
        rng = np.random.default_rng([spec.seed, 2, index])
        draw = rng.uniform(size=6)
        T = float(np.clip(centre.T * math.exp(0.25 * rng.standard_normal()), lo_T, hi_T))
        if task.ocp.T is not None:
            T = centre.T
        sigma = math.exp(low + (high - low) * draw[0])
        amplitudes = rng.normal(0.0, sigma, (len(k), nq)) / k[:, None]
        label = f"hop {index + 1} (T = {T:.3g} s, waves of {sigma:.2g} rad"
        bump: Excursion | None = None
        if turning and draw[1] < spec.hop_revolutions:
            centre_s = 0.3 + 0.5 * draw[3]
            joint = turning[min(int(draw[2] * len(turning)), len(turning) - 1)]
            turn = math.copysign(2.0 * math.pi, draw[4] - 0.5)
            bump = (joint, turn, centre_s, 0.8 * min(centre_s, 1 - centre_s))
            label += f", joint {joint + 1} around by {bump[1]:.2g} rad"

        def state(t):
            s = np.clip(np.atleast_1d(t) / T, 0.0, 1.0)
            x = np.array(np.atleast_2d(centre.state(s * centre.T)), dtype=float)
            x[:, nq:] *= centre.T / T
            x[:, :nq] += np.sin(math.pi * s[:, None] * k[None, :]) @ amplitudes
            x[:, nq:] += (math.pi * k[None, :] * np.cos(math.pi * s[:, None] * k[None, :])) @ amplitudes / T
            if bump is not None:
                _add_excursion(x[:, :nq], x[:, nq:], s, bump, T)
            return x

        def control(t):
            s = np.clip(np.atleast_1d(t) / T, 0.0, 1.0)
            return np.atleast_2d(centre.control(s * centre.T))

        return Guess(state, control, T, label + ")")

    return hop


def _turning_joints(task: TaskOCP) -> list[int]:
    """The revolute joints free to turn a revolution and back in a path: position bounds at least
    4 pi apart (unbounded: continuous joints, or +-pi URDF limits read as none), and no spring (a
    turned spring is not the same state: a flexible joint's deflection). A prismatic joint never
    turns."""
    nq = task.robot.nq
    lower, upper = task.x_bounds[0][:nq], task.x_bounds[1][:nq]
    revolute = task.robot.revolute
    sprung = np.asarray(task.robot.passive_parameters()["stiffness"]) > 0
    return [j for j in range(nq) if revolute[j] and not sprung[j] and upper[j] - lower[j] >= 4.0 * math.pi]


def provide(request: GuessRequest) -> Provided:
    spec = request.problem.initial_guess.random
    guesses, scales = random_guesses(request)
    T_max = max(g.T for g in guesses)
    intervals = coarse_intervals(
        scales, T_max, spec.intervals_per_period, request.problem.initial_guess.screening.intervals
    )
    request.log(
        f"random paths: {len(guesses)} starts, horizons {min(g.T for g in guesses):.3g} to {T_max:.3g} s "
        f"(robot scales: period {scales.period if scales.period is None else round(scales.period, 3)} s, "
        f"horizon estimate {scales.horizon:.3g} s), coarse N = {intervals}"
    )
    return Provided(
        guesses,
        record={"scales": scales.as_dict()},
        screen=True,
        hop=hopper(request.task, spec) if spec.hops > 0 else None,
        screening={
            "intervals": intervals,
            "agree": spec.agree,
            "min_starts": spec.min_starts,
            "max_iterations": spec.max_iterations,
            "start_options": dict(spec.start_options),
            "scaling": spec.scaling,
            "effort_steps": spec.effort_steps,
            "hops": spec.hops,
            "hop_patience": spec.hop_patience,
            "hop_chains": spec.hop_chains,
            "hop_round": spec.hop_round,
            "hop_check": spec.hop_check,
            "hop_iterations": spec.hop_iterations,
            "keep": spec.keep,
            "keep_within": spec.keep_within,
            "workers": spec.workers,
            "batch": spec.batch,
        },
    )


__all__ = ["hopper", "provide", "random_guesses", "random_path"]
