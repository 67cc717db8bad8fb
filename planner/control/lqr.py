"""LQR at an equilibrium and TVLQR along a trajectory.

Linearizations come from the robot's CasADi dynamics (automatic differentiation of Pinocchio's
ABA on SX); the Riccati equations are SciPy's (``solve_continuous_are``) for the equilibrium,
and the discrete recursion on the trajectory's own grid for TVLQR.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np
import pinocchio as pin
import scipy.linalg

from ..errors import InputError
from ..ocp.integrators import rk4
from ..robot import Robot
from ..trajectory import Trajectory
from .base import Controller, wrap_angles
from .schedule import LinearSchedule


def linearization(robot: Robot):
    """CasADi function (x, u) -> (A, B) of x' = f(x, u)."""
    x, u = ca.SX.sym("x", robot.nx), ca.SX.sym("u", robot.nu)
    f = robot.dynamics(x, u)
    return ca.Function("linearization", [x, u], [ca.jacobian(f, x), ca.jacobian(f, u)])


def rk4_step_linearization(robot: Robot):
    """CasADi function (x, u, h) -> (A_d, B_d): Jacobians of one RK4 step of length h."""
    x, u, h = ca.SX.sym("x", robot.nx), ca.SX.sym("u", robot.nu), ca.SX.sym("h")
    xn = rk4(robot.dynamics, x, u, h)
    return ca.Function("rk4_linearization", [x, u, h], [ca.jacobian(xn, x), ca.jacobian(xn, u)])


def equilibrium_input(robot: Robot, q: np.ndarray) -> np.ndarray:
    """u holding the robot at rest at q: B u = g(q) - tau_passive(q, 0).

    Raises:
        InputError: q is not an equilibrium (a passive joint would need torque).
    """
    q = np.asarray(q, dtype=float)
    need = pin.computeGeneralizedGravity(
        robot.model, robot.model.createData(), q
    ) - robot.passive_torque_numeric(q, np.zeros(robot.nv))
    u, *_ = np.linalg.lstsq(robot.B, need, rcond=None)
    if len(robot.passive_v) and np.max(np.abs((robot.B @ u - need)[robot.passive_v])) > 1e-9:
        raise InputError(
            f"q = {q.tolist()} is not an equilibrium of '{robot.name}': its passive joints need torque"
        )
    return u


def nearest_equilibrium(robot: Robot, x: np.ndarray) -> np.ndarray:
    """x itself if it is an equilibrium at rest; else the angles rounded to multiples of pi at
    rest (e.g. the end of a rewound trajectory, epsilon from upright)."""
    x = np.asarray(x, dtype=float)
    candidates = [np.concatenate([x[: robot.nq], np.zeros(robot.nv)])]
    candidates.append(np.concatenate([np.round(x[: robot.nq] / np.pi) * np.pi, np.zeros(robot.nv)]))
    for c in candidates:
        try:
            equilibrium_input(robot, c[: robot.nq])
        except InputError:
            continue
        return c
    raise InputError(f"no equilibrium at rest near x = {x.tolist()} for '{robot.name}'")


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time LQR: K = R^-1 B^T P with P from the algebraic Riccati equation.

    Raises:
        InputError: (A, B) is not stabilizable (e.g. a planar robot's cyclic passive joint).
    """
    try:
        P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        eig = np.linalg.eigvals(A)
        raise InputError(
            f"LQR: the linearization is not stabilizable (Riccati: {exc}); eigenvalues of A: {np.round(eig, 6).tolist()}"
        ) from None
    return np.linalg.solve(R, B.T @ P), P


def _matrix(value, n: int, name: str) -> np.ndarray:
    m = np.asarray(value, dtype=float)
    if m.ndim == 0:
        return m * np.eye(n)
    if m.ndim == 1:
        if m.shape != (n,):
            raise InputError(f"{name}: expected {n} diagonal entries, got {m.shape[0]}")
        return np.diag(m)
    if m.shape != (n, n):
        raise InputError(f"{name}: expected a {n} x {n} matrix, got {m.shape}")
    return m


class LQR(Controller):
    """u = u_eq - K wrap(x - x_eq) at an equilibrium x_eq (angles wrapped into [-pi, pi))."""

    name = "lqr"

    def __init__(self, robot: Robot, x_eq: np.ndarray, Q=1.0, R=1.0, K: np.ndarray | None = None) -> None:
        super().__init__()
        self.robot = robot
        self.x_eq = np.asarray(x_eq, dtype=float)
        self.u_eq = equilibrium_input(robot, self.x_eq[: robot.nq])
        A, Bm = (np.asarray(m) for m in linearization(robot)(self.x_eq, self.u_eq))
        self.A, self.Bm = A, Bm
        self.Q, self.R = _matrix(Q, robot.nx, "Q"), _matrix(R, robot.nu, "R")
        if K is None:
            K, self.P = lqr_gain(A, Bm, self.Q, self.R)
        self.K = np.atleast_2d(np.asarray(K, dtype=float))
        self._angular = robot.angular_states

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        e = wrap_angles(x - self.x_eq, self.robot.nq, self._angular)
        u = self.u_eq - self.K @ e
        self.log.append(t, u=u.tolist())
        return u

    def linear_schedule(self, t: np.ndarray) -> LinearSchedule:
        """The law at the control samples t [s]: one gain, angle errors wrapped."""
        return LinearSchedule.constant(t, self.u_eq, self.x_eq, self.K, wrap=True)


class TVLQR(Controller):
    """Time-varying LQR along a trajectory, handing over to an LQR at its final equilibrium.

    On the trajectory's knots t_k, the RK4-step linearization (A_k, B_k) of the CasADi dynamics
    over h_k = t_{k+1} - t_k gives the discrete recursion with stage costs Q h_k and R h_k,

        K_k = (R h_k + B_k^T P_{k+1} B_k)^-1 B_k^T P_{k+1} A_k,
        P_k = Q h_k + A_k^T P_{k+1} (A_k - B_k K_k),    P_N = P of the final LQR (Qf default Q),

    so that it tends to the continuous-time TVLQR as the grid is refined. Then
    u = u_ref(t) - K_k (x - x_ref(t)) on [t_k, t_{k+1}), and the final LQR after t_N. With
    ``final_lqr=False``, or by default where the final equilibrium is not linearly stabilizable
    (planar robots with a cyclic passive joint), the last gain holds the final state after t_N,
    with the input that holds it at rest.
    """

    name = "tvlqr"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        Q=None,
        R=None,
        Qf=None,
        final_lqr: bool | None = None,
        max_step: float | None = None,
    ) -> None:
        super().__init__()
        self.robot = robot
        self.trajectory = trajectory
        nx, nu = robot.nx, robot.nu
        self.Q = _matrix(np.r_[np.full(robot.nq, 10.0), np.ones(robot.nv)] if Q is None else Q, nx, "Q")
        self.R = _matrix(0.1 if R is None else R, nu, "R")
        knots = np.asarray(trajectory.knots, dtype=float)
        if max_step is not None:  # refine a coarse grid
            pieces = np.maximum(1, np.ceil(np.diff(knots) / max_step)).astype(int)
            knots = np.concatenate(
                [np.linspace(a, b, n, endpoint=False) for a, b, n in zip(knots[:-1], knots[1:], pieces)]
                + [[knots[-1]]]
            )
        self.knots = knots
        h = np.diff(knots)
        mid = knots[:-1] + 0.5 * h
        xs = trajectory.state(knots[:-1])
        us = trajectory.u(mid)
        N = len(h)
        A_all, B_all = rk4_step_linearization(robot).map(N)(xs.T, us.T, h[None, :])
        A_all = np.asarray(A_all).reshape(nx, N, nx).transpose(1, 0, 2)
        B_all = np.asarray(B_all).reshape(nx, N, nu).transpose(1, 0, 2)
        x_goal = nearest_equilibrium(robot, trajectory.state(trajectory.tf)[0])
        self.final = None
        if final_lqr is None or final_lqr:
            try:
                self.final = LQR(robot, x_goal, self.Q if Qf is None else Qf, self.R)
            except InputError:
                if final_lqr:  # asked for explicitly
                    raise
        # without a final LQR the last gain holds the final state after the end; its feedforward
        # is the input that holds that state at rest (not the plan's last, maybe saturated, u)
        x_end = trajectory.state(trajectory.tf)[0]
        try:
            self._u_hold = (
                equilibrium_input(robot, x_end[: robot.nq])
                if np.allclose(x_end[robot.nq :], 0, atol=1e-6)
                else None
            )
        except InputError:
            self._u_hold = None
        P = self.final.P if self.final is not None else _matrix(self.Q if Qf is None else Qf, nx, "Qf")
        K = np.zeros((N, nu, nx))
        for k in range(N - 1, -1, -1):
            A, Bk = A_all[k], B_all[k]
            BtP = Bk.T @ P
            K[k] = np.linalg.solve(self.R * h[k] + BtP @ Bk, BtP @ A)
            P = self.Q * h[k] + A.T @ P @ (A - Bk @ K[k])
            P = 0.5 * (P + P.T)
        self.K = K
        self.P0 = P
        # nominal values at the knots, for a fast evaluation inside each interval
        self._u_ref = us

    def gain(self, t: float) -> np.ndarray:
        k = int(np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.K) - 1))
        return self.K[k]

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        traj = self.trajectory
        if t > traj.tf and self.final is not None:
            u = self.final(t, x)
            self.log.append(t, u=u.tolist(), mode="lqr")
            return u
        k = int(np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.K) - 1))
        e = x - traj.state_at(t)  # state_at / u_at clip t to the plan's horizon
        u_ff = self._u_hold if t > traj.tf and self._u_hold is not None else traj.u_at(t)
        u = u_ff - self.K[k] @ e
        self.log.append(t, u=u.tolist(), mode="tvlqr", error=float(np.linalg.norm(e)))
        return u

    def linear_schedule(self, t: np.ndarray) -> LinearSchedule:
        """The law at the control samples t [s], sampled as :meth:`__call__` samples it (the same
        reference polynomials, gains and hand-over to the final LQR after the plan's end)."""
        t = np.asarray(t, dtype=float)
        traj = self.trajectory
        after = t > traj.tf
        k = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.K) - 1)
        K, x_ref, u_ff = self.K[k], traj.states_at(t), traj.us_at(t)
        if self._u_hold is not None:
            u_ff[after] = self._u_hold
        wrap = np.zeros(len(t), dtype=bool)
        if self.final is not None:
            K[after], x_ref[after], u_ff[after], wrap[after] = (
                self.final.K,
                self.final.x_eq,
                self.final.u_eq,
                True,
            )
        final = self.final

        def rows(ts: np.ndarray, measured: np.ndarray, u: np.ndarray) -> list[dict]:
            n = len(ts)
            error = np.sqrt(np.sum((measured - x_ref[:n]) ** 2, axis=1)).tolist()
            lqr = (after[:n] & (final is not None)).tolist()
            out = [
                {"t": ti, "u": ui, "mode": "lqr"}
                if handed
                else {"t": ti, "u": ui, "mode": "tvlqr", "error": ei}
                for ti, ui, ei, handed in zip(ts.tolist(), u.tolist(), error, lqr, strict=True)
            ]
            if final is not None:  # what the final LQR's own calls log
                final.log = type(final.log).of_rows(
                    [{"t": r["t"], "u": r["u"]} for r in out if r["mode"] == "lqr"]
                )
            return out

        return LinearSchedule(t=t, u_ff=u_ff, x_ref=x_ref, K=K, wrap=wrap, log_rows=rows)


def parse_matrix(value, n: int, name: str) -> np.ndarray:
    """Public form of the Q/R parser: a scalar, a diagonal or a full matrix."""
    return _matrix(value, n, name)


__all__: Sequence[str] = [
    "LQR",
    "TVLQR",
    "equilibrium_input",
    "linearization",
    "lqr_gain",
    "rk4_step_linearization",
]
