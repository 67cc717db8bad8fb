"""The book's pole placement along a trajectory (section 3.2.3), in its frozen-time form.

The error dynamics e' = A(t) e + B(t) v along the reference (A, B from the CasADi dynamics) get,
at every instant, the gain of Ackermann's formula for the frozen pair (A(t), B(t)):

    K(t) = e_n^T [B, A B, ..., A^(n-1) B]^-1 Delta(A(t)),   Delta(s) = prod_i (s - lambda_i),

so that A(t) - B(t) K(t) has the eigenvalues lambda_i (the book: -5.5, -8, -10, -15) at every t,
and tau = tau_ref(t) - K(t) e. After the reference ends the controller holds the final
equilibrium with the frozen gain there and zero feedforward (book (3.80)).

The exact time-varying construction of the book (R_0 = B, R_i = -A R_(i-1) + R_(i-1)', the
transformation t_1 = e_n^T [R_0 .. R_3]^-1, t_(k+1) = t_k A + t_k') is not used: along the
rewound trajectory of Table 3.2 the matrix [R_0 .. R_3] is singular at six instants, where its
gains reach 1e15 (independent check); the frozen form stays bounded.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import InputError
from ..robot import Robot
from ..trajectory import Trajectory
from .base import Controller, wrap_angles
from .lqr import equilibrium_input, linearization, nearest_equilibrium
from .schedule import LinearSchedule


def ackermann(A: np.ndarray, B: np.ndarray, poles: Sequence[float]) -> np.ndarray:
    """Single-input Ackermann gain: eig(A - B K) = poles."""
    n = A.shape[0]
    C = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(n)])
    coefficients = np.real(np.poly(poles))  # s^n + c1 s^(n-1) + ... + cn
    delta = sum(c * np.linalg.matrix_power(A, n - i) for i, c in enumerate(coefficients))
    last = np.zeros(n)
    last[-1] = 1.0
    return np.atleast_2d(np.linalg.solve(C.T, last) @ delta)


class PolePlacement(Controller):
    """Frozen-time pole placement along a trajectory, then hold its final equilibrium."""

    name = "pole_placement"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        poles: Sequence[float] = (-5.5, -8.0, -10.0, -15.0),
        hold: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        if robot.nu != 1:
            raise InputError(f"pole placement is single-input; '{robot.name}' has {robot.nu} inputs")
        if len(poles) != robot.nx:
            raise InputError(f"pole placement: expected {robot.nx} poles, got {len(poles)}")
        self.robot = robot
        self._angular = robot.angular_states
        self.trajectory = trajectory
        self.poles = list(poles)
        lin = linearization(robot)
        self.knots = np.asarray(trajectory.knots, dtype=float)
        xs, us = trajectory.state(self.knots), trajectory.u(self.knots)
        A, B = lin.map(len(self.knots))(xs.T, us.T)
        nx = robot.nx
        A = np.asarray(A).reshape(nx, -1, nx).transpose(1, 0, 2)
        B = np.asarray(B).reshape(nx, -1, 1).transpose(1, 0, 2)
        self.K = np.array([ackermann(a, b, self.poles) for a, b in zip(A, B)])
        if hold is None:
            hold = nearest_equilibrium(robot, trajectory.state(trajectory.tf)[0])
        self.hold = np.asarray(hold, dtype=float)
        self.u_hold = equilibrium_input(robot, self.hold[: robot.nq])
        A_eq, B_eq = (np.asarray(m) for m in lin(self.hold, self.u_hold))
        self.K_hold = ackermann(A_eq, B_eq, self.poles)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        traj, nq = self.trajectory, self.robot.nq
        if t > traj.tf:
            u = self.u_hold - self.K_hold @ wrap_angles(x - self.hold, nq, self._angular)
            self.log.append(t, u=u.tolist(), mode="hold")
            return u
        k = int(np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.K) - 1))
        e = x - traj.state_at(t)
        e = wrap_angles(e, nq, self._angular)
        u = traj.u_at(t) - self.K[k] @ e
        self.log.append(t, u=u.tolist(), mode="track", gain=float(np.linalg.norm(self.K[k])))
        return u

    def linear_schedule(self, t: np.ndarray) -> LinearSchedule:
        """The law at the control samples t [s]: the frozen gains along the reference (angle
        errors wrapped), then the hold of the final equilibrium."""
        t = np.asarray(t, dtype=float)
        traj = self.trajectory
        after = t > traj.tf
        k = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.K) - 1)
        K, x_ref, u_ff = self.K[k], traj.states_at(t), traj.us_at(t)
        K[after], x_ref[after], u_ff[after] = self.K_hold, self.hold, self.u_hold
        norms = np.array([float(np.linalg.norm(g)) for g in self.K])[k]

        def rows(ts: np.ndarray, measured: np.ndarray, u: np.ndarray) -> list[dict]:
            n = len(ts)
            return [
                {"t": ti, "u": ui, "mode": "hold"}
                if hold
                else {"t": ti, "u": ui, "mode": "track", "gain": gain}
                for ti, ui, hold, gain in zip(
                    ts.tolist(), u.tolist(), after[:n].tolist(), norms[:n].tolist(), strict=True
                )
            ]

        return LinearSchedule(
            t=t, u_ff=u_ff, x_ref=x_ref, K=K, wrap=np.ones(len(t), dtype=bool), log_rows=rows
        )
