"""TVLQR per phase for an arm with friction brakes on its passive joints (seed 003).

Along the reference's knot intervals the brake of joint j is, in the plan, **held** (the joint
at rest, the brake torque non-zero), **released** (no brake torque) or **slipping** (a non-zero
brake torque on a moving joint). The controller linearizes each interval's own dynamics: held,
the reduced model with the joint locked (:meth:`planner.Robot.braked_accelerations` with hold
1); released or slipping, the arm with the plan's brake torque as a known torque (its
derivative is zero away from v_j = 0), where the brake's torque is a second input (a
friction brake's torque is set by its clamp, -c sign(v_j), c in [0, brake_torque]). One
discrete Riccati recursion over all intervals (stage costs Q h, R h), as
:class:`planner.control.TVLQR`, gives [u; tau_b] = [u_ref; tau_b,ref] - K (x - x_ref). The
brakes are commanded to the corrected brake torque where the plan slips (released should it ask
for a push), to their full capacity where it holds (a margin against the lock torque of a
perturbed arm) and after the plan's end (where the last gain keeps the final state), released
elsewhere.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np
import scipy.linalg

from ..ocp.integrators import rk4
from ..robot import Robot
from ..trajectory import Trajectory
from .base import Controller
from .lqr import _matrix

USE_TOLERANCE = 1e-3
"""|tau_b| / brake_torque above which the plan uses a brake on an interval, and |v| [rad/s]
below which its joint is at rest there (held)."""


class BrakeTVLQR(Controller):
    """See the module docstring. ``reference``: a trajectory with brakes (``brake_<joint>``);
    ``limits``: their brake torques [N m]; Q, R as :class:`planner.control.TVLQR` (defaults
    10 on angles, 1 on velocities, 0.1 on torques), ``R_brake`` the weight of the brake torques."""

    name = "tvlqr"

    def __init__(
        self,
        robot: Robot,
        reference: Trajectory,
        limits: Sequence[float],
        Q=None,
        R=None,
        R_brake: float = 0.1,
    ) -> None:
        super().__init__()
        self.robot, self.trajectory = robot, reference
        self.limits = np.asarray(limits, dtype=float)
        nq, nx, nu, nb = robot.nq, robot.nx, robot.nu, len(reference.brakes)
        self.brake_v = [robot.joint_names.index(j) for j in reference.brakes]
        self.Q = _matrix(np.r_[np.full(nq, 10.0), np.ones(robot.nv)] if Q is None else Q, nx, "Q")
        R = _matrix(0.1 if R is None else R, nu, "R")
        self.R = scipy.linalg.block_diag(R, np.eye(nb) * R_brake)
        knots = np.asarray(reference.knots, dtype=float)
        h = np.diff(knots)
        mid = knots[:-1] + 0.5 * h
        brake = reference.brake(mid)
        speed = np.array(
            [
                np.abs(reference.v(np.linspace(a, b, 5))[:, self.brake_v]).max(axis=0)
                for a, b in zip(knots[:-1], knots[1:], strict=True)
            ]
        ).reshape(len(h), nb)
        used = np.abs(brake) > USE_TOLERANCE * self.limits
        held = used & (speed <= USE_TOLERANCE)
        self.slipping = used & ~held
        x, u, w = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("w", 2 * nb)
        a, _ = robot.braked_accelerations(x, u, self.brake_v, w[:nb], w[nb:])
        f = ca.Function("f", [x, ca.vertcat(u, w)], [ca.vertcat(x[nq:], a)])
        hs = ca.SX.sym("h")
        z = ca.vertcat(u, w)
        xn = rk4(f, x, z, hs)
        lin = ca.Function("lin", [x, z, hs], [ca.jacobian(xn, x), ca.jacobian(xn, z[: nu + nb])])
        xs = reference.state(knots[:-1])
        us = reference.u(mid)
        ws = np.hstack([np.where(held, 0.0, brake), held.astype(float)])
        A_all, B_all = lin.map(len(h))(xs.T, np.hstack([us, ws]).T, h[None, :])
        A_all = np.asarray(A_all).reshape(nx, len(h), nx).transpose(1, 0, 2)
        B_all = np.asarray(B_all).reshape(nx, len(h), nu + nb).transpose(1, 0, 2)
        B_all[:, :, nu:] *= self.slipping[:, None, :]  # the brake torque is an input where it slips
        P = self.Q.copy()
        K = np.zeros((len(h), nu + nb, nx))
        for k in range(len(h) - 1, -1, -1):
            A, Bk = A_all[k], B_all[k]
            BtP = Bk.T @ P
            K[k] = np.linalg.solve(self.R * h[k] + BtP @ Bk, BtP @ A)
            P = self.Q * h[k] + A.T @ P @ (A - Bk @ K[k])
            P = 0.5 * (P + P.T)
        self.K, self.knots, self._brake_ref = K, knots, brake
        self.held = held
        self._capacity = np.where(held, self.limits, 0.0)

    def _interval(self, t: float) -> int:
        return int(np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.K) - 1))

    def _law(self, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        traj, nu = self.trajectory, self.robot.nu
        k = self._interval(t)
        e = x - traj.state_at(t)
        du = self.K[k] @ e
        u_ff = traj.u_at(t) if t <= traj.tf else np.zeros(nu)
        u = u_ff - du[:nu]
        if t > traj.tf:
            return u, self.limits.copy(), e
        ref = self._brake_ref[k]
        torque = ref - du[nu:]
        # a slipping brake takes |torque| as its capacity while it still resists the motion
        slip = np.where(torque * ref > 0, np.minimum(np.abs(torque), self.limits), 0.0)
        return u, np.where(self.slipping[k], slip, self._capacity[k]), e

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        u, capacity, e = self._law(t, x)
        self.log.append(
            t, u=u.tolist(), brake=capacity.tolist(), mode="tvlqr", error=float(np.linalg.norm(e))
        )
        return u

    def brake_command(self, t: float, x: np.ndarray) -> np.ndarray:
        """The brakes' capacities [N m]: where the plan slips, the plan's brake torque corrected by
        the gain (the brake torque is the second input there); full where it holds a joint (a
        margin against the lock torque of a perturbed arm) and after the plan's end; none where it
        is released."""
        return self._law(t, x)[1]
