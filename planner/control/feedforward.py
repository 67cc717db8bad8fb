"""Open-loop and naive baseline controllers: zero torque, feedforward replay, PD + feedforward."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..trajectory import Trajectory
from .base import Controller


class Zero(Controller):
    """u = 0."""

    name = "zero"

    def __init__(self, nu: int) -> None:
        super().__init__()
        self.nu = nu

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        return np.zeros(self.nu)


class FeedforwardReplay(Controller):
    """u(t) = u_ref(t) of a planned trajectory (held at its last value afterwards)."""

    name = "feedforward"

    def __init__(self, trajectory: Trajectory) -> None:
        super().__init__()
        self.trajectory = trajectory

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        u = self.trajectory.u_at(t)
        self.log.append(t, u=u.tolist())
        return u


class PDFeedforward(Controller):
    """u = u_ref(t) + Kp (q_ref - q)_a + Kd (v_ref - v)_a on the actuated joints (the naive
    baseline: it ignores the passive joints entirely)."""

    name = "pd"

    def __init__(
        self,
        trajectory: Trajectory,
        actuated_v: Sequence[int],
        kp: float | Sequence[float] = 50.0,
        kd: float | Sequence[float] = 5.0,
    ) -> None:
        super().__init__()
        self.trajectory = trajectory
        self.act = np.asarray(actuated_v, dtype=int)
        self.kp = np.broadcast_to(np.asarray(kp, dtype=float), (len(self.act),))
        self.kd = np.broadcast_to(np.asarray(kd, dtype=float), (len(self.act),))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        ref = self.trajectory.state_at(t)  # clipped to the plan's horizon
        nq = len(ref) // 2
        u_ff = self.trajectory.u_at(t) if t <= self.trajectory.tf else np.zeros(len(self.act))
        e_q = ref[:nq][self.act] - x[:nq][self.act]
        e_v = ref[nq:][self.act] - x[nq:][self.act]
        u = u_ff + self.kp * e_q + self.kd * e_v
        self.log.append(t, u=u.tolist())
        return u
