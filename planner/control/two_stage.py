"""Book 3.4's reduced-order two-stage control of an n-link vertical arm with any one passive joint.

Joint 1 and a break joint v split the arm into two composite links; the other n - 2 joints are
actuated and "folded" straight. With i0 the passive joint: v is a chosen actuated joint when
i0 = 1 (the reduced arm is an Acrobot, U2 = tau_v) and v = i0 otherwise (a Pendubot, U2 = tau1).

- **Stage 1** (Sigma_1): the folded joints' torques U1 make each folded joint obey
  x_k'' = -x_k - gamma_k x_k' (book (3.177), x_k wrapped into [-pi, pi)): with f = M^-1 (-h),
  the folded rows of M^-1 give B1 (on U1, a principal submatrix of M^-1, so invertible) and B2
  (on U2), and

      U1 = -B1^-1 (x_hat + Gamma x_hat' + f_hat + B2 U2),   U2 = 0 in stage 1.

- **Stage 2** once every folded joint is within rho_1k [rad] and rho_2k [rad/s] of rest (3.166):
  U1 keeps the law above; U2 swings up the reduced arm z = [q1, qv, q1', qv'] with book (3.198),
  the 3.1 law with a constant damping gamma_c (:meth:`EnergySwingUp.law` on the arm with the folded
  joints locked straight), then, in the attractive area (3.168: |wrap(q1)| <= rho_11,
  |wrap(q1 + qv)| <= rho_1v, |E - E0| <= rho_e), balances with U2 = -K z (the reduced arm's LQR;
  book 3.4's printed gains are those of the locked arm, ``tests/test_vertical_arms.py``).

Each switch happens once; ``stage2_at`` and ``switched_at`` [s] record when.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..robot import Robot
from .base import Controller, wrap_angles
from .energy import EnergySwingUp


class TwoStageSwingUp(Controller):
    """Book 3.4's two-stage swing-up and balance (see the module docstring)."""

    name = "two_stage"

    def __init__(
        self,
        robot: Robot,
        *,
        gammas: Mapping[str, float],
        mu1: float,
        mu2: float,
        gamma_c: float,
        eta: float,
        break_joint: str | None = None,
        E0: float | None = None,
        K: Sequence[float] | None = None,
        Q=1.0,
        R=0.5,
        rho_fold: tuple[float, float] = (1e-5, 1e-5),
        rho_q: tuple[float, float] = (np.pi / 6, np.pi / 6),
        rho_e: float = 0.5,
    ) -> None:
        super().__init__()
        n = robot.nq
        passive = [int(j) for j in robot.passive_v]
        if n < 3 or len(passive) != 1 or robot.nv != n:
            raise InputError(
                f"book 3.4's two-stage control needs an n >= 3 link arm with one passive joint, got {robot!r}"
            )
        names = robot.joint_names
        i0 = passive[0]
        if i0 == 0:
            v = 1 if break_joint is None else names.index(break_joint) if break_joint in names else -1
            if v <= 0:
                raise InputError(f"two-stage control: break_joint {break_joint!r} is not one of {names[1:]}")
        else:
            if break_joint not in (None, names[i0]):
                raise InputError(
                    f"two-stage control: with {names[i0]} passive the break joint is {names[i0]}"
                )
            v = i0
        self.robot, self.v = robot, v
        self.folded = [j for j in range(n) if j not in (0, v)]
        folded_names = [names[j] for j in self.folded]
        if set(gammas) != set(folded_names):
            raise InputError(
                f"two-stage control: gammas must name the folded joints {folded_names}, got {sorted(gammas)}"
            )
        self.gamma = np.array([float(gammas[name]) for name in folded_names])
        actuated = [int(i) for i in robot.actuated_v]
        self.u1_index = [actuated.index(j) for j in self.folded]
        self.u2_joint = v if i0 == 0 else 0
        self.u2_index = actuated.index(self.u2_joint)
        self.reduced_robot = robot.locked(folded_names, 0.0)
        self.E0 = robot.energy(np.zeros(n), np.zeros(n)) if E0 is None else float(E0)
        self.reduced = EnergySwingUp(
            self.reduced_robot,
            alpha1=mu1,
            alpha2=mu2,
            eta=eta,
            gamma0=1.0,
            eps=0.0,
            E0=self.E0,
            F=None if K is None else np.atleast_2d(np.asarray(K, dtype=float)),
            Q=Q,
            R=R,
            eps_q=rho_q,
            eps_E=rho_e,
        )
        self.K = self.reduced.F
        self.gamma_c, self.rho_fold = float(gamma_c), (float(rho_fold[0]), float(rho_fold[1]))
        self.stage2_at: float | None = None
        self.switched_at: float | None = None

    def reset(self, t0: float, x0: np.ndarray) -> None:
        super().reset(t0, x0)
        self.stage2_at = self.switched_at = None

    def reduced_state(self, x: np.ndarray) -> np.ndarray:
        """z = [q1, qv, q1', qv'] of the reduced two-link arm."""
        n, v = self.robot.nq, self.v
        return np.array([x[0], x[v], x[n], x[n + v]])

    def lyapunov(self, x: np.ndarray) -> float:
        """Book (3.192)'s V_a = mu1/2 Ez^2 + mu2/2 z_a^2 + 1/2 beta(z) z_(a+2)^2 of the reduced arm
        (a: its actuated joint), the function stage 2's swing-up makes fall."""
        n, z = self.robot.nq, self.reduced_state(x)
        return self.reduced.lyapunov(z[:2], z[2:], self.robot.energy(x[:n], x[n:]))

    def folded_at_rest(self, x: np.ndarray) -> bool:
        """Book (3.166): every folded joint within rho_1k of 0 (on the circle) and rho_2k of rest."""
        n, k = self.robot.nq, self.folded
        angles = np.abs(wrap_angles(x[k], len(k)))
        return bool(
            np.all(angles <= self.rho_fold[0]) and np.all(np.abs(x[[n + j for j in k]]) <= self.rho_fold[1])
        )

    def torques(self, x: np.ndarray, u2: float) -> np.ndarray:
        """The full torque vector with U2 = ``u2`` and U1 from book (3.177)."""
        robot, n, k = self.robot, self.robot.nq, self.folded
        q, dq = x[:n], x[n:]
        Minv = np.linalg.inv(robot.mass_matrix_numeric(q))
        f = robot.forward_dynamics_numeric(q, dq, np.zeros(robot.nu))
        B1 = Minv[np.ix_(k, k)]
        B2 = Minv[k, self.u2_joint]
        target = wrap_angles(q[k], len(k)) + self.gamma * dq[k] + f[k] + B2 * u2
        u = np.zeros(robot.nu)
        u[self.u1_index] = -np.linalg.solve(B1, target)
        u[self.u2_index] = u2
        return u

    def _energy(self, x: np.ndarray) -> float:
        n = self.robot.nq
        return self.robot.energy(x[:n], x[n:])

    def update(self, t: float, x: np.ndarray, energy: float | None = None) -> str:
        """Make the switches the state x at time t [s] calls for (each once); the mode now.
        ``energy``: E(x) [J] where the caller has it."""
        if self.stage2_at is None and self.folded_at_rest(x):
            self.stage2_at = t
        if self.stage2_at is not None and self.switched_at is None:
            energy = self._energy(x) if energy is None else energy
            if self.reduced.attractive(self.reduced_state(x), energy):
                self.switched_at = t
        return self.mode

    @property
    def mode(self) -> str:
        """``stage1``, ``swing_up`` (stage 2 before the attractive area) or ``balance``."""
        if self.stage2_at is None:
            return "stage1"
        return "swing_up" if self.switched_at is None else "balance"

    def law(self, x: np.ndarray, energy: float | None = None) -> np.ndarray:
        """The torques of the present mode at x, with no switch: a state feedback that a
        continuous-time rollout may evaluate inside its steps (:meth:`Plant.rollout_feedback`
        with :meth:`update` after each step). ``energy``: E(x) [J] where the caller has it."""
        mode = self.mode
        if mode == "stage1":
            u2 = 0.0
        elif mode == "swing_up":
            z = self.reduced_state(x)
            energy = self._energy(x) if energy is None else energy
            u2 = self.reduced.law(z[:2], z[2:], energy, self.gamma_c)
        else:
            u2 = float(-(self.K @ wrap_angles(self.reduced_state(x), 2))[0])
        return self.torques(x, u2)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        energy = self._energy(x)
        mode = self.update(t, x, energy)
        u = self.law(x, energy)
        self.log.append(t, u=u.tolist(), mode=mode, energy=energy)
        return u


__all__ = ["TwoStageSwingUp"]
