"""The book's staged Lyapunov controllers for planar manipulators with a passive first joint
(sections 4.2, 4.3 and stage 1 of 4.4).

In every stage each active joint i follows the critically-damped-like error dynamics

    q_i'' = -K (q_i - q_i*) - lambda q_i',

which is what the Lyapunov laws V = 1/2 (q_i - q_i*)^2 + 1/2 q_i'^2 give, solved for the active
torques through the collocated coupling (book 4.2: tau2 = (-q2 + q2* - A2 - lambda q2') / B2, with
A = M^-1 (-H), B = M^-1 [0; 1]; book (4.85): the 2 x 2 system for (tau2, tau3)). Joints a stage does
not move are held at their current targets. The controller switches to the next stage when every
active joint is within ``tolerance`` of its target in angle [rad] and velocity [rad/s] (book:
0.001 for both).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..robot import Robot
from .base import Controller
from .pfl import collocated_torque, dynamics_terms


class StagedLyapunov(Controller):
    """Stages of targets for the active joints: ``stages[k][joint] = target [rad]``; a joint
    missing from a stage keeps its previous target (its value at the start for stage 0)."""

    name = "staged_lyapunov"

    def __init__(
        self,
        robot: Robot,
        stages: Sequence[Mapping[str, float]],
        *,
        K: float | Sequence[float] = 1.0,
        lam: float | Sequence[float] = 1.8,
        tolerance: float = 1e-3,
    ) -> None:
        super().__init__()
        if len(robot.passive_v) == 0:
            raise InputError(f"the staged controller needs a passive joint; '{robot.name}' has none")
        for stage in stages:
            for joint in stage:
                if joint not in robot.actuated:
                    raise InputError(
                        f"stage target for '{joint}': not an actuated joint of '{robot.name}' ({robot.actuated})"
                    )
        self.robot = robot
        self.stages = [dict(s) for s in stages]
        self.K = np.broadcast_to(np.asarray(K, dtype=float), (robot.nu,))
        self.lam = np.broadcast_to(np.asarray(lam, dtype=float), (robot.nu,))
        self.tolerance = tolerance
        self.p, self.a = robot.passive_v, robot.actuated_v
        self._data = robot.model.createData()
        self.stage = 0
        self.switch_times: list[float] = []
        self.targets = np.zeros(robot.nu)

    def reset(self, t0: float, x0: np.ndarray) -> None:
        super().reset(t0, x0)
        self.stage = 0
        self.switch_times = []
        self.targets = np.asarray(x0[: self.robot.nq], dtype=float)[self.a].copy()
        self._apply(0)

    def _apply(self, k: int) -> None:
        for joint, value in self.stages[k].items():
            self.targets[self.robot.actuated.index(joint)] = value

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        robot, p, a = self.robot, self.p, self.a
        q, v = x[: robot.nq], x[robot.nq :]
        done = np.all(np.abs(q[a] - self.targets) <= self.tolerance) and np.all(
            np.abs(v[a]) <= self.tolerance
        )
        if done and self.stage + 1 < len(self.stages):
            self.stage += 1
            self.switch_times.append(t)
            self._apply(self.stage)
        w = -self.K * (q[a] - self.targets) - self.lam * v[a]
        M, n = dynamics_terms(robot, self._data, q, v)
        u = collocated_torque(M, n, p, a, w)
        self.log.append(t, u=u.tolist(), stage=self.stage)
        return u
