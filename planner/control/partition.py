"""Book 3.3's partition control of the three-link gymnast robot (UTGR): a swing-up law with a
virtual coupling between the two actuated torques, an attractive-area test, and LQR balance.

The arm: joint 1 passive, joints 2 and 3 actuated, x = [q1, q2, q3, q1', q2', q3'] with q = 0
upright. With f = M^-1 (-h) the unforced accelerations and b, c = M^-1 B the accelerations per
unit tau2 and tau3, the Lyapunov function (3.102)

    V = k1/2 Ex^2 + x2^2/2 + x3^2/2 + k2/2 x5^2 + k3/2 x6^2,   Ex = E - E0,   dE/dt = tau2 x5 + tau3 x6,

decreases as dV/dt = -(lambda2 x5^2 + lambda1 x6^2) under the virtual coupling (3.104) and the law
(3.109):

    Lambda = k1 Ex + k3 c3,
    tau3 = (-k3 f3 - x3 - lambda1 x6 - k3 b3 tau2) / Lambda,
    F1 = k1 Ex + k2 b2 - k2 k3 b3 c2 / Lambda,
    F3 = k2 c2 (k3 f3 + x3 + lambda1 x6) / Lambda,   F2 = x2 + k2 f2 - F3,
    tau2 = -(F2 + lambda2 x5) / F1.

(b_i, c_i: entry i, counted from 1, of the two columns.) The attractive area (3.100) is
Xi(x1) <= eps1, Xi(x1) + Xi(x2) <= eps2, Xi(x1) + Xi(x2) + Xi(x3) <= eps3 and |E - E0| <= eps4,
Xi(y) = min(mod(y, 2 pi), 2 pi - mod(y, 2 pi)); the first time the state is in it the controller
switches, once, to the balance law tau = -K wrap(x) (book (3.152): LQR with Q = I6, R = I2).

``wrap``: the angles x2, x3 in V and in the law as printed (False, the default), or wrapped into
[-pi, pi) (True). As printed, the arm can stay folded with x2 at 3.5-3.9 rad while the passive
link spins (V's x2^2 / 2 term grows whichever way link 2 turns back); wrapped, it stretches out.
``tests/test_book_controllers.py`` gives the numbers of both readings against the book's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..angles import wrap as wrap_angle
from ..errors import InputError
from ..robot import Robot
from .base import Controller
from .lqr import LQR


def xi(y: np.ndarray) -> np.ndarray:
    """Book (3.100)'s Xi(y, 2 pi) = min(mod(y, 2 pi), 2 pi - mod(y, 2 pi)): the distance of an
    angle from 0 on the circle [rad]."""
    r = np.mod(np.asarray(y, dtype=float), 2 * np.pi)
    return np.minimum(r, 2 * np.pi - r)


class PartitionSwingUp(Controller):
    """Book 3.3's swing-up (virtual coupling) and LQR balance for a three-link arm whose first
    joint is passive and the other two actuated."""

    name = "partition"

    def __init__(
        self,
        robot: Robot,
        *,
        k1: float = 0.01,
        k2: float = 1.0,
        k3: float = 1.0,
        lambda1: float = 0.5,
        lambda2: float = 1.5,
        eps: Sequence[float] = (np.pi / 6, np.pi / 6, np.pi / 6, 0.1),
        E0: float | None = None,
        K: np.ndarray | None = None,
        Q=1.0,
        R=1.0,
        wrap: bool = False,
    ) -> None:
        super().__init__()
        if robot.nq != 3 or list(robot.actuated_v) != [1, 2]:
            raise InputError(
                "book 3.3's partition control needs a three-link arm with joint 1 passive and joints "
                f"2 and 3 actuated, got {robot!r}"
            )
        if len(eps) != 4:
            raise InputError(f"partition control: eps needs 4 thresholds (eps1..eps4), got {len(eps)}")
        for label, value in (("k1", k1), ("k2", k2), ("k3", k3), ("lambda1", lambda1), ("lambda2", lambda2)):
            if not value > 0:
                raise InputError(f"partition control: {label} must be > 0, got {value}")
        self.robot = robot
        self.k1, self.k2, self.k3, self.lambda1, self.lambda2 = k1, k2, k3, lambda1, lambda2
        self.eps = tuple(float(e) for e in eps)
        self.wrap = bool(wrap)
        self.E0 = robot.energy(np.zeros(3), np.zeros(3)) if E0 is None else float(E0)
        self.balance = LQR(robot, np.zeros(6), Q=Q, R=R, K=K)
        self.K = self.balance.K
        self.switched_at: float | None = None

    def reset(self, t0: float, x0: np.ndarray) -> None:
        super().reset(t0, x0)
        self.switched_at = None

    def attractive(self, x: np.ndarray, energy: float) -> bool:
        """Book (3.100): the state is in the attractive area Sigma_b."""
        a = np.cumsum(xi(x[:3]))
        return bool(np.all(a <= self.eps[:3]) and abs(energy - self.E0) <= self.eps[3])

    def _angles(self, x: np.ndarray) -> np.ndarray:
        """x with x2, x3 wrapped into [-pi, pi) where the reading asks for it (``wrap``)."""
        if not self.wrap:
            return x
        y = np.array(x, dtype=float)
        y[1:3] = wrap_angle(y[1:3])
        return y

    def lyapunov(self, x: np.ndarray) -> float:
        """V(x) of book (3.102), the function the swing-up law makes decrease (in the book's
        mixed units: k1 Ex^2 in J^2 times k1's unit, the angles in rad^2)."""
        ex = self.robot.energy(x[:3], x[3:]) - self.E0
        x = self._angles(x)
        return float(
            0.5 * (self.k1 * ex**2 + x[1] ** 2 + x[2] ** 2 + self.k2 * x[4] ** 2 + self.k3 * x[5] ** 2)
        )

    def swing_up(self, x: np.ndarray, energy: float | None = None) -> tuple[np.ndarray, dict[str, float]]:
        """The swing-up torques [tau2, tau3] at x, and the law's denominators (Lambda, F1).
        ``energy``: E(x) [J] where the caller has it."""
        robot = self.robot
        q, v = x[:3], x[3:]
        ex = (robot.energy(q, v) if energy is None else energy) - self.E0
        x = self._angles(x)
        f = robot.forward_dynamics_numeric(q, v, np.zeros(2))
        bc = np.linalg.solve(robot.mass_matrix_numeric(q), robot.B)
        b, c = bc[:, 0], bc[:, 1]
        k1, k2, k3, l1, l2 = self.k1, self.k2, self.k3, self.lambda1, self.lambda2
        lam = k1 * ex + k3 * c[2]
        f1 = k1 * ex + k2 * b[1] - k2 * k3 * b[2] * c[1] / lam
        f3 = k2 * c[1] * (k3 * f[2] + x[2] + l1 * x[5]) / lam
        f2 = x[1] + k2 * f[1] - f3
        tau2 = -(f2 + l2 * x[4]) / f1
        tau3 = (-k3 * f[2] - x[2] - l1 * x[5] - k3 * b[2] * tau2) / lam
        return np.array([tau2, tau3]), {"Lambda": float(lam), "F1": float(f1)}

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        energy = self.robot.energy(x[:3], x[3:])
        if self.switched_at is None and self.attractive(x, energy):
            self.switched_at = t
        if self.switched_at is not None:
            u = self.balance(t, x)
            self.log.append(t, u=u.tolist(), mode="balance", energy=energy)
            return u
        u, denominators = self.swing_up(x, energy)
        self.log.append(t, u=u.tolist(), mode="swing_up", energy=energy, **denominators)
        return u


__all__ = ["PartitionSwingUp", "xi"]
