"""Motion-state constraints of planar manipulators with passive cyclic joints (book 4.1).

For a robot in a horizontal plane whose passive joint p does not appear in M(q) (it is cyclic)
and feels no gravity, row p of the dynamics is d/dt (M_p(q) v) = 0: the generalized momentum

    M_p(q) v = M_p(q0) v0          (book (4.11), the velocity constraint)

is conserved. It is an angle constraint as well when the distribution annihilated by the 1-form
M_p dq is involutive (Frobenius; book (4.31)-(4.37)); that is the case for the planar Acrobot
(n = 2), where (4.15) integrates in closed form, and not for the PAA (n = 3) or longer chains.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import PlanningError, RobotError
from ..robot import Robot


# ----------------------------------------------------------------------------- velocity constraint
def momentum_function(robot: Robot) -> ca.Function:
    """CasADi function (q, v) -> M_p(q) v: the rows of M(q) v of the passive joints."""
    if len(robot.passive_v) == 0:
        raise RobotError(f"robot '{robot.name}' has no passive joint; the motion-state constraint needs one")
    q, v = ca.SX.sym("q", robot.nq), ca.SX.sym("v", robot.nv)
    M = robot.casadi.mass_matrix(q)
    return ca.Function(
        "passive_momentum", [q, v], [ca.mtimes(M[robot.passive_v.tolist(), :], v)], ["q", "v"], ["p"]
    )


def velocity_constraint(robot: Robot, q0: np.ndarray, v0: np.ndarray) -> ca.Function:
    """CasADi function (q, v) -> M_p(q) v - M_p(q0) v0 (zero along every motion, book (4.11))."""
    f = momentum_function(robot)
    p0 = np.asarray(f(q0, v0)).ravel()
    q, v = ca.SX.sym("q", robot.nq), ca.SX.sym("v", robot.nv)
    return ca.Function("velocity_constraint", [q, v], [f(q, v) - ca.DM(p0)], ["q", "v"], ["residual"])


def momentum_drift(robot: Robot, q: np.ndarray, v: np.ndarray) -> float:
    """max_k |M_p(q_k) v_k - M_p(q_0) v_0| over the rows of q and v (a check of simulations)."""
    f = momentum_function(robot).map(len(q))
    p = np.asarray(f(np.asarray(q).T, np.asarray(v).T))
    return float(np.max(np.abs(p - p[:, :1])))


# ----------------------------------------------------------------------------- integrability
@dataclass(frozen=True)
class Integrability:
    """Which motion-state constraints a robot with one passive joint has (book 4.1.1)."""

    partially: bool
    """Velocity constraint: the passive coordinate is cyclic (absent from M) and the gravity
    torque on it is constant."""
    completely: bool
    """Angle constraint as well: the annihilated distribution of M_p dq is involutive."""
    frobenius_max: float
    """max over the samples of |omega ^ d omega| / |omega|^2 (0 if involutive)."""

    @property
    def angle_constraint(self) -> bool:
        return self.partially and self.completely


def frobenius_function(robot: Robot) -> ca.Function:
    """q -> the components (i < j < k) of omega ^ d omega for omega = M_p(q) dq, with
    (omega ^ d omega)_ijk = w_i (d_j w_k - d_k w_j) + w_j (d_k w_i - d_i w_k) + w_k (d_i w_j - d_j w_i).
    For n = 3 this is, up to the factor m11, the determinant z(q2, q3) of book (4.36)-(4.37)."""
    if len(robot.passive_v) != 1:
        raise RobotError(
            f"the integrability test is for one passive joint; '{robot.name}' has {len(robot.passive_v)}"
        )
    q = ca.SX.sym("q", robot.nq)
    w = robot.casadi.mass_matrix(q)[int(robot.passive_v[0]), :].T
    dw = ca.jacobian(w, q)  # dw[i, j] = d_j w_i
    terms = []
    for i, j, k in itertools.combinations(range(robot.nq), 3):
        terms.append(
            w[i] * (dw[k, j] - dw[j, k]) + w[j] * (dw[i, k] - dw[k, i]) + w[k] * (dw[j, i] - dw[i, j])
        )
    out = ca.vertcat(*terms) if terms else ca.SX(0, 1)
    return ca.Function("frobenius", [q], [out, ca.sumsqr(w)])


def integrability(robot: Robot, samples: int = 200, seed: int = 0, tolerance: float = 1e-10) -> Integrability:
    """The integrability test of book 4.1.1 on random configurations (an identity test: a
    polynomial-trigonometric expression that vanishes on 200 random points is zero)."""
    if len(robot.passive_v) != 1:
        raise RobotError(
            f"the integrability test is for one passive joint; '{robot.name}' has {len(robot.passive_v)}"
        )
    p = int(robot.passive_v[0])
    rng = np.random.default_rng(seed)
    qs = rng.uniform(-np.pi, np.pi, (samples, robot.nq))
    q = ca.SX.sym("q", robot.nq)
    M = robot.casadi.mass_matrix(q)
    g = robot.casadi.gravity(q)
    dM = ca.Function("dM", [q], [ca.jacobian(ca.vec(M), q)[:, p], ca.jacobian(g[p], q)])
    cyclic = all(
        np.max(np.abs(np.asarray(a))) < tolerance and np.max(np.abs(np.asarray(b))) < tolerance
        for a, b in (dM(x) for x in qs)
    )
    frob = frobenius_function(robot)
    worst = 0.0
    for x in qs:
        terms, norm = (np.asarray(m).ravel() for m in frob(x))
        if terms.size:
            worst = max(worst, float(np.max(np.abs(terms)) / norm[0]))
    return Integrability(partially=cyclic, completely=worst < tolerance, frobenius_max=worst)


# ----------------------------------------------------------------------------- planar Acrobot
@dataclass(frozen=True)
class AcrobotAngleConstraint:
    """The planar Acrobot's angle constraint, integrated in closed form from book (4.15),

        q1' = -(a2 + a3 cos q2) / (a1 + a2 + 2 a3 cos q2) q2',
        q1(t) = q1(0) - [Phi(q2(t)) - Phi(q2(0))],   Phi(q2) = q2 / 2 + gamma G(q2),
        gamma = (a2 - a1) / sqrt((a1 + a2)^2 - 4 a3^2),  rho = sqrt((a1 + a2 - 2 a3) / (a1 + a2 + 2 a3)),

    with G the continuous branch of arctan(rho tan(q2 / 2)) (G(q2 + 2 pi) = G(q2) + pi), valid for
    any multi-turn q2. Each full turn of q2 moves q1 by -(gamma + 1) pi.
    """

    a1: float
    a2: float
    a3: float

    @classmethod
    def of(cls, robot: Robot) -> AcrobotAngleConstraint:
        """Coefficients from the robot's own mass matrix: m11(0) = a1 + a2 + 2 a3, m22 = a2,
        m12(pi/2) = a2."""
        if robot.nq != 2 or list(robot.passive_v) != [0]:
            raise RobotError(
                f"the closed-form angle constraint is for a planar Acrobot (joint 1 passive); got {robot!r}"
            )
        M0 = robot.mass_matrix_numeric(np.zeros(2))
        Mpi = robot.mass_matrix_numeric(np.array([0.0, np.pi]))
        a2 = M0[1, 1]
        a3 = 0.5 * (M0[0, 1] - Mpi[0, 1])
        a1 = M0[0, 0] - a2 - 2 * a3
        return cls(float(a1), float(a2), float(a3))

    @property
    def gamma(self) -> float:
        return (self.a2 - self.a1) / math.sqrt((self.a1 + self.a2) ** 2 - 4 * self.a3**2)

    @property
    def rho(self) -> float:
        return math.sqrt((self.a1 + self.a2 - 2 * self.a3) / (self.a1 + self.a2 + 2 * self.a3))

    @property
    def shift_per_turn(self) -> float:
        """Change of q1 when q2 makes one full positive turn [rad]: -(gamma + 1) pi."""
        return -(self.gamma + 1) * math.pi

    def G(self, q2):
        q2 = np.asarray(q2, dtype=float)
        turns = np.round(q2 / (2 * np.pi))
        return np.arctan(self.rho * np.tan(q2 / 2 - turns * np.pi)) + turns * np.pi

    def phi(self, q2):
        return np.asarray(q2, dtype=float) / 2 + self.gamma * self.G(q2)

    def q1(self, q2, q1_start: float = 0.0, q2_start: float = 0.0):
        """q1 reached when q2 moves from q2_start to q2 (any path) [rad]."""
        return q1_start - (self.phi(q2) - self.phi(q2_start))

    def slope(self, q2):
        """dq1/dq2 of book (4.15)."""
        c = np.cos(q2)
        return -(self.a2 + self.a3 * c) / (self.a1 + self.a2 + 2 * self.a3 * c)


@dataclass(frozen=True)
class AcrobotTargets:
    """Reachable rest targets of the planar Acrobot (book (4.48)-(4.51))."""

    n1: int
    n2: int
    q1: float
    """Final q1 actually reached (the constraint's value) [rad]."""
    q2: float
    """Final q2 = q2d + 2 pi n2 [rad]."""
    error: float
    """e = q1 - (q1d + 2 pi n1): how far q1 lands from the wanted angle modulo 2 pi [rad]."""


def acrobot_targets(
    constraint: AcrobotAngleConstraint,
    q1d: float,
    q2d: float,
    *,
    q_start: tuple[float, float] = (0.0, 0.0),
    tolerance: float = 0.008,
    turns: int = 40,
) -> AcrobotTargets:
    """Integer enumeration of book (4.48)-(4.51): among n1, n2 in [-turns, turns] with
    |e(n1, n2)| <= tolerance, e = q1(q2d + 2 pi n2) - (q1d + 2 pi n1), the one with the smallest
    |n2| (then the smallest |e|)."""
    best = None
    for n2 in sorted(range(-turns, turns + 1), key=lambda n: (abs(n), n)):
        q2 = q2d + 2 * math.pi * n2
        q1 = float(constraint.q1(q2, q_start[0], q_start[1]))
        for n1 in range(-turns, turns + 1):
            e = q1 - (q1d + 2 * math.pi * n1)
            if abs(e) <= tolerance and (best is None or (abs(n2), abs(e)) < (abs(best.n2), abs(best.error))):
                best = AcrobotTargets(n1, n2, q1, q2, e)
        if best is not None and abs(n2) > abs(best.n2):
            break
    if best is None:
        raise PlanningError(f"no target within {tolerance} rad for |n1|, |n2| <= {turns}")
    return best
