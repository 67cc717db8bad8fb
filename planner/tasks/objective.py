"""The running costs: effort int |u|^2 dt [N^2 m^2 s] and actuator work int |u v| dt [J], the
latter through slack controls s+ - s- = u v (s+-, >= 0)."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..ocp import Constraint
from ..problem import Problem
from ..robot import Robot


@dataclass
class Objective:
    """Costs, weights and the extra controls and constraints they need."""

    u: ca.SX
    """All OCP controls: the robot's inputs, the extra controls (brake torques), then the slack
    pairs."""
    running: dict[str, ca.Function] = field(default_factory=dict)
    weights: dict[str, float] = field(default_factory=dict)
    path: list[Constraint] = field(default_factory=list)
    slack: int = 0
    """Slack pairs (one per actuated joint with an energy cost)."""

    def control_bounds(
        self,
        u_lower: np.ndarray,
        u_upper: np.ndarray,
        extra: tuple[np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0)),
    ) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of all controls from those of the robot's inputs and of the extra controls
        (slacks are >= 0)."""
        return (
            np.r_[u_lower, extra[0], np.zeros(2 * self.slack)],
            np.r_[u_upper, extra[1], np.full(2 * self.slack, np.inf)],
        )


def objective(problem: Problem, robot: Robot, x: ca.SX, extra: int = 0) -> Objective:
    """The costs of the problem's objective; ``extra`` controls (brake torques, which cost
    nothing) follow the robot's inputs."""
    spec, nu, nq = problem.objective, robot.nu, robot.nq
    slack = nu if spec.energy > 0 else 0
    u = ca.SX.sym("u", nu + extra + 2 * slack)
    out = Objective(u=u, slack=slack)
    if spec.effort > 0 or problem.continuation.effort_weights or spec.time > 0:
        out.running["effort"] = ca.Function("effort", [x, u], [ca.sumsqr(u[:nu])])
    if slack:
        v_act = x[nq:][robot.actuated_v.tolist()]
        s_plus, s_minus = u[nu + extra : nu + extra + slack], u[nu + extra + slack :]
        out.running["energy"] = ca.Function("energy", [x, u], [ca.sum1(s_plus + s_minus)])
        out.path.append(
            Constraint(
                ca.Function("power_split", [x, u], [u[:nu] * v_act - s_plus + s_minus]), 0.0, 0.0, "power"
            )
        )
    weights = {"time": spec.time, "effort": spec.effort, "energy": spec.energy}
    out.weights = {k: v for k, v in weights.items() if k == "time" or k in out.running}
    return out
