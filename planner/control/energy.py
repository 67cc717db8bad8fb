"""The book's unified energy-based swing-up with LQR balance for the two-link Acrobot and
Pendubot (book section 3.1).

Swing-up (weak-control Lyapunov function V1 = 1/2 (a1 Ex^2 + a2 q_a^2 + beta(x) v_a^2) with
Ex = E - E0, dE/dt = v_a tau_a): with the active joint a,

    tau_a = (-a2 q_a - beta f_a - 1/2 beta' v_a - gamma v_a) / (a1 Ex + beta b_a),
    beta(x) = eta / b_a(q),   beta' = d beta/dt along the flow,   gamma(x) = gamma0 (E + E0 + eps),

where f = M^-1 (-h) is the unforced acceleration and b = M^-1 B the input direction, so that
dV1/dt = -gamma v_a^2. For the Acrobot a = joint 2 (b_a = m11 / det M), for the Pendubot a =
joint 1 (b_a = m22 / det M): the mirror law. The denominator stays positive if eta > 2 a1 E0.

Attractive area (the reading of the garbled (3.5)-(3.6) adopted here): |wrap(q1)| <= eps1,
|wrap(q1 + q2)| <= eps2 and |E - E0| <= eps_E (the velocity test with eps5 = 1e3 is inactive);
there the controller switches, once, to the balance law tau = -F wrap(x).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..robot import Robot
from .base import Controller, wrap_angles
from .lqr import LQR


class EnergySwingUp(Controller):
    """Book 3.1 swing-up and LQR balance for a two-link robot with one actuated joint."""

    name = "energy_swing_up"

    def __init__(
        self,
        robot: Robot,
        *,
        alpha1: float,
        alpha2: float,
        eta: float,
        gamma0: float,
        eps: float,
        E0: float | None = None,
        F: np.ndarray | None = None,
        Q=1.0,
        R=0.5,
        eps_q: tuple[float, float] = (np.pi / 6, np.pi / 6),
        eps_E: float = 1.0,
    ) -> None:
        super().__init__()
        if robot.nq != 2 or robot.nu != 1:
            raise InputError(
                f"the book 3.1 swing-up needs a two-link robot with one actuated joint, got {robot!r}"
            )
        self.robot = robot
        self.a = int(robot.actuated_v[0])
        self.alpha1, self.alpha2, self.eta, self.gamma0, self.eps = alpha1, alpha2, eta, gamma0, eps
        self.E0 = robot.energy(np.zeros(2), np.zeros(2)) if E0 is None else float(E0)
        self.eps_q, self.eps_E = eps_q, eps_E
        self.balance = LQR(robot, np.zeros(4), Q=Q, R=R, K=F)
        self.F = self.balance.K
        q = ca.SX.sym("q", 2)
        M = robot.casadi.mass_matrix(q)
        b = ca.solve(M, ca.DM(robot.B))
        beta = eta / b[self.a]
        self._beta = ca.Function("beta", [q], [beta, ca.jacobian(beta, q), b])
        self._data = robot.model.createData()
        self.switched_at: float | None = None

    def reset(self, t0: float, x0: np.ndarray) -> None:
        super().reset(t0, x0)
        self.switched_at = None

    def attractive(self, x: np.ndarray, energy: float) -> bool:
        return (
            abs(wrap_angles(x[:1], 1)[0]) <= self.eps_q[0]
            and abs(wrap_angles(np.array([x[0] + x[1]]), 1)[0]) <= self.eps_q[1]
            and abs(energy - self.E0) <= self.eps_E
        )

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        robot = self.robot
        q, v = x[:2], x[2:]
        energy = robot.energy(q, v)
        if self.switched_at is None and self.attractive(x, energy):
            self.switched_at = t
        if self.switched_at is not None:
            u = self.balance(t, x)
            self.log.append(t, u=float(u[0]), mode="balance", energy=energy)
            return u
        u = self.law(q, v, energy, self.gamma0 * (energy + self.E0 + self.eps))
        self.log.append(t, u=float(u), mode="swing_up", energy=energy)
        return np.array([u])

    def lyapunov(self, q: np.ndarray, v: np.ndarray, energy: float) -> float:
        """V1 - Delta = 1/2 (alpha1 Ex^2 + alpha2 q_a^2 + beta(q) v_a^2) at (q, v) with total energy
        ``energy`` [J]: the function the swing-up law makes fall (book (3.7); 3.4's V_a (3.192))."""
        a = self.a
        beta = float(np.asarray(self._beta(q)[0]).ravel()[0])
        ex = energy - self.E0
        return float(0.5 * (self.alpha1 * ex**2 + self.alpha2 * q[a] ** 2 + beta * v[a] ** 2))

    def law(self, q: np.ndarray, v: np.ndarray, energy: float, gamma: float) -> float:
        """The swing-up torque [N m] at (q, v) with total energy ``energy`` [J] and damping
        ``gamma`` (3.1: gamma0 (E + E0 + eps); book 3.4's reduced arm: a constant gamma_c)."""
        robot, a = self.robot, self.a
        beta, dbeta, b = (np.asarray(m).ravel() for m in self._beta(q))
        beta = float(beta[0])
        beta_dot = float(dbeta @ v)
        f = pin.aba(robot.model, self._data, q, v, robot.passive_torque_numeric(q, v))
        ex = energy - self.E0
        numerator = -self.alpha2 * q[a] - beta * f[a] - 0.5 * beta_dot * v[a] - gamma * v[a]
        return float(numerator / (self.alpha1 * ex + beta * b[a]))
