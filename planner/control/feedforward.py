"""Open-loop and naive baseline controllers: zero torque, feedforward replay, PD + feedforward."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..trajectory import Trajectory
from .base import Controller
from .schedule import LinearSchedule


class Zero(Controller):
    """u = 0."""

    name = "zero"

    def __init__(self, nu: int) -> None:
        super().__init__()
        self.nu = nu

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        return np.zeros(self.nu)

    def linear_schedule(self, t: np.ndarray) -> LinearSchedule:
        """No feedback, no feedforward, no log."""
        n = len(t)
        return LinearSchedule(
            t=np.asarray(t, dtype=float),
            u_ff=np.zeros((n, self.nu)),
            x_ref=np.zeros((n, 0)),
            K=np.zeros((n, self.nu, 0)),
            wrap=np.zeros(n, dtype=bool),
            log_rows=None,
        )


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

    def linear_schedule(self, t: np.ndarray) -> LinearSchedule:
        """The plan's u at the control samples t [s], no feedback."""
        t = np.asarray(t, dtype=float)
        u_ff = self.trajectory.us_at(t)
        n, nu = u_ff.shape
        nx = self.trajectory.state_pp.c.shape[-1]
        return LinearSchedule(
            t=t, u_ff=u_ff, x_ref=np.zeros((n, nx)), K=np.zeros((n, nu, nx)), wrap=np.zeros(n, dtype=bool)
        )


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

    def linear_schedule(self, t: np.ndarray) -> LinearSchedule:
        """The law at the control samples t [s] as u_ff - K (x - x_ref): K holds kp and kd in the
        actuated joints' columns (so the compiled loop's u differs from a call by rounding only)."""
        t = np.asarray(t, dtype=float)
        traj = self.trajectory
        x_ref = traj.states_at(t)
        u_ff = traj.us_at(t)
        u_ff[t > traj.tf] = 0.0
        n, nx = x_ref.shape
        nq, m = nx // 2, len(self.act)
        K = np.zeros((n, m, nx))
        K[:, np.arange(m), self.act] = self.kp
        K[:, np.arange(m), nq + self.act] = self.kd
        return LinearSchedule(t=t, u_ff=u_ff, x_ref=x_ref, K=K, wrap=np.zeros(n, dtype=bool))
