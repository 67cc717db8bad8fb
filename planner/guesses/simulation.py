"""A closed-loop simulation of the numeric plant as the guess: zero torque, a constant torque, or
PD on the active joints toward the final guess point (``initial_guess.simulation``)."""

from __future__ import annotations

import math

import numpy as np

from ..ocp.guess import Guess, from_trajectory
from ..sim.plant import Plant
from ..trajectory import Trajectory
from .base import GuessRequest, Provided


def simulation_guess(request: GuessRequest) -> Guess:
    spec = request.problem.initial_guess.simulation
    task = request.task
    robot = task.robot
    duration = spec.duration or task.ocp.T or task.ocp.T_guess
    dt = 1e-3
    nq = robot.nq
    target = task.xT_guess[:nq][robot.actuated_v]
    u_const = np.broadcast_to(np.asarray(spec.u, dtype=float), (robot.nu,))
    lo, hi = task.u_bounds

    def feedback(x: np.ndarray) -> np.ndarray:
        if spec.controller == "zero":
            u = np.zeros(robot.nu)
        elif spec.controller == "constant":
            u = u_const.copy()
        else:
            u = spec.kp * (target - x[:nq][robot.actuated_v]) - spec.kd * x[nq:][robot.actuated_v]
        return np.clip(u, lo, hi)

    plant = Plant(robot)
    xs, us = plant.rollout_feedback(task.x0_guess, feedback, dt, int(math.ceil(duration / dt)))
    t = dt * np.arange(len(xs))
    acc = np.array([plant.xdot(x, u)[nq:] for x, u in zip(xs, us)])
    traj = Trajectory.of_robot(robot, t, xs[:, :nq], xs[:, nq:], acc, us, passive_torque=False)
    return from_trajectory(traj, task.ocp.nu, f"simulation ({spec.controller})")


def provide(request: GuessRequest) -> Provided:
    return Provided([simulation_guess(request)])
