"""Scores of closed-loop runs, with the definitions of the RealAIGym double-pendulum benchmark
(``double_pendulum.analysis.leaderboard``) so that numbers can be compared with theirs:

- swing-up time: the first time after which the end effector stays above ``height`` (0.9) of
  its maximal height (the tip height upright) for the rest of the run; success if it is reached
  before the end [s];
- max |u| [N m]; integrated torque sum_j int |u_j| dt [N m s]; torque cost int u^T u dt
  [N^2 m^2 s]; torque smoothness sum_j std(diff u_j) [N m]; mechanical energy
  sum_j sum_k |dq_j,k u_j,k| over the actuated joints [J]; velocity cost int v^T v dt [rad^2/s];
- the RealAI score (their version 1): success (1 - sum_i w_i c_i / n_i) with their weights and
  normalizations (below).

Plus: the final state error |wrap(x_end - x_goal)| (revolute angles wrapped) and the settling time
into a tolerance.
Sums use left endpoints, as theirs do. :func:`timing_summary` gives the solve-time statistics of
an online controller's log (NMPC).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .control.base import wrap_angles
from .robot import Robot

if TYPE_CHECKING:
    from .control.base import ControllerLog

REALAIGYM_WEIGHTS = {
    "swingup_time": 0.2,
    "max_tau": 0.1,
    "energy": 0.0,
    "integ_tau": 0.1,
    "tau_cost": 0.0,
    "tau_smoothness": 0.6,
    "velocity_cost": 0.2,
}
REALAIGYM_NORMALIZE = {
    "swingup_time": 10.0,
    "max_tau": 1.0,
    "energy": 1.0,
    "integ_tau": 10.0,
    "tau_cost": 10.0,
    "tau_smoothness": 1.0,
    "velocity_cost": 1000.0,
}


@dataclass(frozen=True)
class Scores:
    success: bool
    swingup_time: float | None
    final_error: float
    settling_time: float | None
    max_abs_u: float
    integrated_torque: float
    torque_cost: float
    torque_smoothness: float
    energy: float
    velocity_cost: float
    realai_score: float

    def as_dict(self) -> dict:
        return asdict(self)


def swingup_time(
    robot: Robot, t: np.ndarray, x: np.ndarray, frame: str = "tip", height: float = 0.9
) -> float | None:
    """First time after which the frame stays above ``height`` times its upright height, or None
    (never, or the robot moves in a horizontal plane)."""
    fid = robot.frame_index(frame)
    data = robot.model.createData()
    top = np.zeros(robot.nq)
    pin.framesForwardKinematics(robot.model, data, top)
    z_max = data.oMf[fid].translation[2]
    if robot.gravity[2] == 0 or z_max <= 0:
        return None
    z = np.empty(len(t))
    for k, xk in enumerate(x):
        pin.framesForwardKinematics(robot.model, data, xk[: robot.nq])
        z[k] = data.oMf[fid].translation[2]
    up = z > height * z_max
    if not up[-1]:
        return None
    down = np.flatnonzero(~up)
    return float(t[0] if len(down) == 0 else t[down[-1] + 1])


def settling_time(t: np.ndarray, errors: np.ndarray, tolerance: float) -> float | None:
    """First time after which every later error stays below the tolerance."""
    inside = errors < tolerance
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(t[0] if len(outside) == 0 else t[outside[-1] + 1])


def scores(
    robot: Robot,
    t: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    x_goal: np.ndarray | None = None,
    *,
    frame: str = "tip",
    height: float = 0.9,
    tolerance: float = 1e-2,
) -> Scores:
    """Scores of a run (rows of x and u at the times t; u holds the actuated joints' torques)."""
    t, x, u = (
        np.asarray(t, dtype=float),
        np.asarray(x, dtype=float),
        np.atleast_2d(np.asarray(u, dtype=float)),
    )
    if u.shape[0] != len(t):
        u = u.T
    nq = robot.nq
    x_goal = np.zeros(robot.nx) if x_goal is None else np.asarray(x_goal, dtype=float)
    angular = robot.angular_states  # a prismatic joint's error is metres: never wrapped
    errors = np.linalg.norm(wrap_angles(x - x_goal, nq, angular), axis=1)  # every row at once
    dt = np.diff(t)
    v = x[:, nq:]
    su = swingup_time(robot, t, x, frame, height)
    success = su is not None and su < t[-1]
    q_act = x[:, :nq][:, robot.actuated_v]
    values = {
        "swingup_time": su if su is not None else np.inf,
        "max_tau": float(np.max(np.abs(u))) if u.size else 0.0,
        "energy": float(np.sum(np.abs(np.diff(q_act, axis=0) * u[:-1]))),
        "integ_tau": float(np.sum(np.abs(u[:-1]) * dt[:, None])),
        "tau_cost": float(np.sum(np.sum(u[:-1] ** 2, axis=1) * dt)),
        "tau_smoothness": float(np.sum(np.std(np.diff(u, axis=0), axis=0))) if len(u) > 2 else 0.0,
        "velocity_cost": float(np.sum(np.sum(v[:-1] ** 2, axis=1) * dt)),
    }
    penalty = sum(REALAIGYM_WEIGHTS[k] * values[k] / REALAIGYM_NORMALIZE[k] for k in REALAIGYM_WEIGHTS)
    return Scores(
        success=bool(success),
        swingup_time=su,
        final_error=float(errors[-1]),
        settling_time=settling_time(t, errors, tolerance),
        max_abs_u=values["max_tau"],
        integrated_torque=values["integ_tau"],
        torque_cost=values["tau_cost"],
        torque_smoothness=values["tau_smoothness"],
        energy=values["energy"],
        velocity_cost=values["velocity_cost"],
        realai_score=(1.0 - penalty) if success else 0.0,
    )


def scores_of(result, robot: Robot, x_goal: np.ndarray | None = None, **kwargs) -> Scores:
    """Scores of a :class:`planner.sim.SimulationResult` (true states, applied torques)."""
    return scores(robot, result.t, result.x, result.applied, x_goal, **kwargs)


def timing_summary(log: ControllerLog) -> dict[str, float]:
    """Median, p99 and max solve time [s] of a log with a ``solve_time`` column, and the fraction
    of samples applied from a fallback."""
    times = log.column("solve_time")
    times = times[np.isfinite(times)]
    fallback = log.column("fallback")
    if len(times) == 0:
        return {
            "samples": 0,
            "median": math.nan,
            "p99": math.nan,
            "max": math.nan,
            "fallback_fraction": math.nan,
        }
    return {
        "samples": len(times),
        "median": float(np.median(times)),
        "p99": float(np.percentile(times, 99)),
        "max": float(np.max(times)),
        "fallback_fraction": float(np.mean(fallback.astype(float))) if len(fallback) else 0.0,
    }
