"""Scales of a robot and its task, read from the model instead of from a book.

A minimal problem file gives a robot and a boundary; every default of the global search (the
horizons its starts try, how many swings their paths make, how fine the coarse mesh must be) comes
from these numbers:

- ``period``: the slowest small-oscillation period about the initial configuration, from the
  gravity (and spring) stiffness K = d tau_g / dq and the mass matrix M: omega^2 = eig(M^-1 K);
  None when nothing restores the arm (a horizontal-plane arm, or a start at an unstable state).
- ``holding``: the largest torque each actuated joint needs to hold the arm still in any
  configuration (gravity and springs): the best of sampled configurations, maximized locally.
- ``torque``: the effort limits (the holding torque where a joint has none).
- ``energy``: the potential energy the motion must add from the initial to the final state [J].
- ``horizon``: an estimate of the motion's duration [s]: the longest of a bang-bang move of the
  heaviest inertia through the largest joint distance, and the time to pump ``energy`` in at
  about two radians of actuated motion per half period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..robot import Robot
from ..tasks import TaskOCP


@dataclass(frozen=True)
class Scales:
    period: float | None
    """Slowest small-oscillation period about the initial configuration [s]."""
    holding: np.ndarray
    """Largest static torque per actuated joint [N m]."""
    torque: np.ndarray
    """Effort limit per actuated joint [N m] (the holding torque where unlimited)."""
    energy: float
    """Potential energy from the initial to the final configuration [J]."""
    horizon: float
    """Estimated duration of the motion [s]."""

    def as_dict(self) -> dict:
        return {
            "period_s": self.period,
            "holding_torque_Nm": self.holding.tolist(),
            "torque_Nm": self.torque.tolist(),
            "energy_J": self.energy,
            "horizon_s": self.horizon,
        }


def oscillation_period(robot: Robot, q0: np.ndarray) -> float | None:
    """The slowest small-oscillation period about ``q0`` [s]; None when nothing restores the arm."""
    omega = robot.slowest_frequency(q0)
    return None if omega is None else float(2 * math.pi / omega)


def robot_scales(task: TaskOCP, *, samples: int = 256, seed: int = 0) -> Scales:
    """The scales of ``task`` (its robot and boundary guesses); see the module docstring."""
    robot = task.robot
    nq = robot.nq
    q0, qT = task.x0_guess[:nq], task.xT_guess[:nq]
    rng = np.random.default_rng(seed)
    configurations = np.vstack([q0, qT, rng.uniform(-math.pi, math.pi, (samples, nq))])
    static = np.array([robot.static_torque_numeric(q) for q in configurations])
    holding = np.empty(len(robot.actuated_v))
    for k, j in enumerate(robot.actuated_v):  # the best sample, then a local maximization
        best = configurations[int(np.argmax(np.abs(static[:, j])))]
        found = minimize(
            lambda q, j=j: -abs(robot.static_torque_numeric(q)[j]),
            best,
            method="Nelder-Mead",
            options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 400 * nq},
        )
        holding[k] = max(float(np.max(np.abs(static[:, j]))), -float(found.fun))
    limits = np.asarray(task.u_bounds[1], dtype=float)
    torque = np.where(np.isfinite(limits), limits, np.maximum(holding, 1e-3))
    zero = np.zeros(robot.nv)
    energy = max(0.0, robot.energy(qT, zero) - robot.energy(q0, zero))
    period = oscillation_period(robot, q0)
    # a bang-bang move of the heaviest inertia through the largest joint distance
    inertia = float(np.max(np.linalg.eigvalsh(robot.mass_matrix_numeric(q0))))
    distance = float(np.max(np.abs(qT - q0), initial=0.0))
    horizon = 2.0 * math.sqrt(max(distance, 1e-3) * inertia / float(np.min(torque)))
    if period is not None and energy > 0:
        # about two radians of actuated motion against the full torque each half period
        half_periods = energy / (2.0 * float(np.sum(torque)))
        horizon = max(horizon, 0.5 * period * max(1.0, half_periods))
    return Scales(period, holding, torque, float(energy), float(horizon))


__all__ = ["Scales", "oscillation_period", "robot_scales"]
