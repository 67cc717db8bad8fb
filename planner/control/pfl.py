"""Partial feedback linearization (Spong) and a fast terminal sliding-mode tracker.

With the joints split into passive p and active a, M a + n = B u (n = h - tau_passive):

- collocated PFL makes the active joints follow a_a = w:
  u = (M_aa - M_ap M_pp^-1 M_pa) w + n_a - M_ap M_pp^-1 n_p;
- non-collocated PFL makes the passive joints follow a_p = w (needs M_pa of full row rank):
  a_a = -M_pa^+ (M_pp w + n_p), u = M_ap w + M_aa a_a + n_a.

Tracking of a reference q_ref(t): w = a_ref + Kd (v_ref - v) + Kp (q_ref - q) on the controlled
joints, or, for :class:`SlidingModeTracker`, the fast terminal sliding-mode law on the active
joints (book 4.6): s = e' + alpha e + beta |e|^p sign(e) with 0 < p < 1 (e = q_ref - q) and the
reaching law s' = -k1 s - k2 |s|^r sign(s), so that e reaches 0 in finite time.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..robot import Robot
from ..trajectory import Trajectory
from .base import Controller


def dynamics_terms(robot: Robot, data, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M(q) and n = h(q, v) - tau_passive(q, v) of M a + n = B u (numeric, Pinocchio)."""
    M = robot.mass_matrix_numeric(q)
    n = pin.nonLinearEffects(robot.model, data, q, v) - robot.passive_torque_numeric(q, v)
    return M, n


def collocated_torque(
    M: np.ndarray, n: np.ndarray, p: np.ndarray, a: np.ndarray, w: np.ndarray
) -> np.ndarray:
    """The collocated PFL law: u = (M_aa - M_ap M_pp^-1 M_pa) w + n_a - M_ap M_pp^-1 n_p [N m],
    which makes the active joints' accelerations equal w."""
    Mpp_inv_Mpa = np.linalg.solve(M[np.ix_(p, p)], M[np.ix_(p, a)])
    Mpp_inv_np = np.linalg.solve(M[np.ix_(p, p)], n[p])
    return (M[np.ix_(a, a)] - M[np.ix_(a, p)] @ Mpp_inv_Mpa) @ w + n[a] - M[np.ix_(a, p)] @ Mpp_inv_np


class _PFL(Controller):
    def __init__(self, robot: Robot, trajectory: Trajectory) -> None:
        super().__init__()
        if len(robot.passive_v) == 0:
            raise InputError(f"partial feedback linearization needs a passive joint; '{robot.name}' has none")
        self.robot = robot
        self.trajectory = trajectory
        self.p, self.a = robot.passive_v, robot.actuated_v
        self._data = robot.model.createData()

    def _terms(self, q, v):
        return dynamics_terms(self.robot, self._data, q, v)

    def reference(self, t: float):
        traj = self.trajectory
        tt = min(t, traj.tf)
        s = traj.sample(tt)
        if t > traj.tf:
            return s.q[0], np.zeros_like(s.v[0]), np.zeros_like(s.a[0])
        return s.q[0], s.v[0], s.a[0]


class CollocatedPFL(_PFL):
    """Collocated PFL tracking the active joints of a trajectory with PD on the outer loop."""

    name = "collocated_pfl"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        kp: float | Sequence[float] = 100.0,
        kd: float | Sequence[float] = 20.0,
    ) -> None:
        super().__init__(robot, trajectory)
        self.kp = np.broadcast_to(np.asarray(kp, dtype=float), (len(self.a),))
        self.kd = np.broadcast_to(np.asarray(kd, dtype=float), (len(self.a),))

    def outer_loop(self, t, q, v, q_ref, v_ref, a_ref) -> np.ndarray:
        a = self.a
        return a_ref[a] + self.kd * (v_ref[a] - v[a]) + self.kp * (q_ref[a] - q[a])

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        nq = self.robot.nq
        q, v = x[:nq], x[nq:]
        q_ref, v_ref, a_ref = self.reference(t)
        w = self.outer_loop(t, q, v, q_ref, v_ref, a_ref)
        M, n = self._terms(q, v)
        u = collocated_torque(M, n, self.p, self.a, w)
        self.log.append(t, u=u.tolist(), w=w.tolist())
        return u


class NonCollocatedPFL(_PFL):
    """Non-collocated PFL: the passive joints track the trajectory, the active ones follow."""

    name = "noncollocated_pfl"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        kp: float | Sequence[float] = 100.0,
        kd: float | Sequence[float] = 20.0,
    ) -> None:
        super().__init__(robot, trajectory)
        if len(self.a) < len(self.p):
            raise InputError("non-collocated PFL needs at least as many actuated as passive joints")
        self.kp = np.broadcast_to(np.asarray(kp, dtype=float), (len(self.p),))
        self.kd = np.broadcast_to(np.asarray(kd, dtype=float), (len(self.p),))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        nq = self.robot.nq
        q, v = x[:nq], x[nq:]
        q_ref, v_ref, a_ref = self.reference(t)
        p, a = self.p, self.a
        w = a_ref[p] + self.kd * (v_ref[p] - v[p]) + self.kp * (q_ref[p] - q[p])
        M, n = self._terms(q, v)
        acc_a = -np.linalg.pinv(M[np.ix_(p, a)]) @ (M[np.ix_(p, p)] @ w + n[p])
        u = M[np.ix_(a, p)] @ w + M[np.ix_(a, a)] @ acc_a + n[a]
        self.log.append(t, u=u.tolist(), w=w.tolist())
        return u


class SlidingModeTracker(CollocatedPFL):
    """Fast terminal sliding-mode tracking of the active joints (book 4.6) through collocated PFL.

    ``e_min`` [rad] bounds |e|^(p-1) near e = 0, where the terminal term is singular.
    """

    name = "ftsm"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        alpha: float = 5.0,
        beta: float = 2.0,
        p: float = 0.6,
        k1: float = 10.0,
        k2: float = 5.0,
        r: float = 0.6,
        e_min: float = 1e-4,
    ) -> None:
        super().__init__(robot, trajectory)
        if not 0 < p < 1 or not 0 < r < 1:
            raise InputError(f"sliding mode: the exponents p and r must lie in (0, 1), got p={p}, r={r}")
        self.alpha, self.beta, self.pw, self.k1, self.k2, self.r, self.e_min = (
            alpha,
            beta,
            p,
            k1,
            k2,
            r,
            e_min,
        )

    def outer_loop(self, t, q, v, q_ref, v_ref, a_ref) -> np.ndarray:
        a = self.a
        e, de = q_ref[a] - q[a], v_ref[a] - v[a]
        s = de + self.alpha * e + self.beta * np.abs(e) ** self.pw * np.sign(e)
        slope = self.beta * self.pw * np.maximum(np.abs(e), self.e_min) ** (self.pw - 1)
        # s' = a_ref - a + (alpha + slope) e' = -k1 s - k2 |s|^r sign(s)
        return a_ref[a] + (self.alpha + slope) * de + self.k1 * s + self.k2 * np.abs(s) ** self.r * np.sign(s)
