"""Initial guesses: functions of time for the state and the control, and a horizon."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

TimeFunction = Callable[[np.ndarray], np.ndarray]


@dataclass
class Guess:
    """x(t) and u(t) on [0, T] (functions of a time array returning rows)."""

    state: TimeFunction
    control: TimeFunction
    T: float
    label: str = "guess"
    info: dict = field(default_factory=dict)


def linear(x0: np.ndarray, xT: np.ndarray, T: float, nu: int) -> Guess:
    """Straight line from x0 to xT, velocities consistent with it, zero control."""
    x0, xT = np.asarray(x0, dtype=float), np.asarray(xT, dtype=float)
    nq = len(x0) // 2
    slope = (xT[:nq] - x0[:nq]) / T

    def state(t):
        s = np.clip(np.atleast_1d(t) / T, 0.0, 1.0)[:, None]
        q = x0[:nq] + s * (xT[:nq] - x0[:nq])
        v = np.broadcast_to(slope, q.shape)
        return np.hstack([q, v])

    return Guess(state, lambda t: np.zeros((len(np.atleast_1d(t)), nu)), T, "linear")


def from_trajectory(trajectory, nu_total: int, label: str = "trajectory") -> Guess:
    """A guess from a :class:`planner.Trajectory`, shifted to start at t = 0; extra OCP
    controls (slack variables) are zero."""
    t0, T = trajectory.t0, trajectory.duration

    def state(t):
        return trajectory.state(np.atleast_1d(t) + t0)

    def control(t):
        u = trajectory.u(np.atleast_1d(t) + t0)
        if u.shape[1] < nu_total:
            u = np.hstack([u, np.zeros((u.shape[0], nu_total - u.shape[1]))])
        return u

    return Guess(state, control, T, label)


def from_piecewise(
    state_pp, breaks: np.ndarray, controls: np.ndarray, label: str, info: dict | None = None
) -> Guess:
    """A guess from a state ``PPoly`` and piecewise-constant controls (intervals x nu)."""
    T = float(breaks[-1] - breaks[0])

    def control(t):
        k = np.clip(
            np.searchsorted(breaks, np.atleast_1d(t) + breaks[0], side="right") - 1, 0, len(controls) - 1
        )
        return controls[k]

    return Guess(
        lambda t: np.atleast_2d(state_pp(np.clip(np.atleast_1d(t) + breaks[0], breaks[0], breaks[-1]))),
        control,
        T,
        label,
        info or {},
    )
