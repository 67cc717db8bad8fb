"""Seed 001's geometric-phase control of the PPR arm: the chained form, bang-bang moves of its base
variables, and a rectangle loop whose geometric phase drives the fiber variable to zero.

The arm: joints x and y prismatic and actuated (forces F1, F2), joint theta revolute and passive,
in a horizontal plane. With k = I / (m3 l) (I the link's inertia about its joint, l the joint to
COM distance) the point P = (x, y) + k (cos theta, sin theta), the link's center of percussion,
has its acceleration along the link (the passive joint's equation, seed (2.22):
k theta'' + y'' cos theta - x'' sin theta = 0). In the goal's link frame (angle theta_d, P_d the
goal's P) the chained coordinates

    xi1 = along-link component of P - P_d,   xi2 = tan(theta - theta_d),
    xi3 = across-link component of P - P_d,

obey the second-order chained form xi1'' = u1, xi2'' = u2, xi3'' = xi2 u1 (valid for
|theta - theta_d| < pi/2). The goal at rest is the origin. Section 3.3's steps, each a rest-to-rest
move of one base variable under the time-optimal bang-bang law of section 3.1.1 (|u| <= k_u,
switching function s = (z - z_d) + z'|z'| / (2 k_u)) while the other input is zero, so that
w = xi3' - xi2 xi1' stays zero:

1. xi1 to 0 (xi3 moves by -xi2 xi1);
2. xi2 to 0;
3. the rectangle (0, 0) -> (a, 0) -> (a, b) -> (0, b) -> (0, 0) in the (xi1, xi2) plane, which moves
   xi3 by the loop's geometric phase, the integral of xi2 d xi1 = -a b; b = xi3 / a brings it to 0.

The forces are the inverse of the input transformation: the commanded u gives theta'' and P'',
hence (x'', y'', theta''), and F = the actuated rows of the robot's inverse dynamics (its passive
row is zero by construction). The seed uses k_u = 1, a = 1 and reports xi3 = 0 after 11.95 s;
``tests/test_seed001.py`` gives our numbers.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..robot import Robot
from .base import Controller

_AXES = (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))


class GeometricPhasePPR(Controller):
    """Seed 001's geometric-phase rest-to-rest control of a PPR arm (see the module docstring).

    Args:
        robot: three joints, the first two prismatic along world x and y (actuated), the third
            revolute about +z (passive, without damping, friction or spring).
        goal: the goal configuration (x_d [m], y_d [m], q3_d [rad]), reached at rest.
        gain: the bang-bang bound k_u on the chained inputs [m/s^2, 1/s^2].
        side: the rectangle's side a along xi1 [m] (b follows from xi3 at the loop's start).
        switching: the band |s| < switching in which the law brakes along the switching curve.
        tolerance: a move ends when |z - z_d| and |z'| are both below it.
        period: the controller's sampling period [s] (the simulator's ``control_dt``).
    """

    name = "geometric_phase"

    def __init__(
        self,
        robot: Robot,
        goal,
        *,
        gain: float = 1.0,
        side: float = 1.0,
        switching: float = 1e-3,
        tolerance: float = 1e-4,
        period: float = 1e-3,
    ) -> None:
        super().__init__()
        self.robot = robot
        self.percussion, self.offset = _ppr_geometry(robot)
        goal = np.asarray(goal, dtype=float)
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            raise InputError(f"geometric phase: goal must be (x, y, theta) [m, m, rad], got {goal!r}")
        for label, value in (
            ("gain", gain),
            ("side", side),
            ("switching", switching),
            ("tolerance", tolerance),
            ("period", period),
        ):
            if not value > 0:
                raise InputError(f"geometric phase: {label} must be > 0, got {value}")
        self.goal = goal
        self.gain, self.side = float(gain), float(side)
        self.switching, self.tolerance, self.period = float(switching), float(tolerance), float(period)
        self.theta_d = goal[2] + self.offset
        c, s = math.cos(self.theta_d), math.sin(self.theta_d)
        self._frame = np.array([[c, s], [-s, c]])  # world -> goal link frame
        self._P_d = goal[:2] + self.percussion * np.array([c, s])
        self.reset(0.0, np.concatenate([goal, np.zeros(3)]))

    def chained(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(xi, xi'): the chained coordinates of state ``x`` and their rates."""
        q, v = np.asarray(x[:3], dtype=float), np.asarray(x[3:], dtype=float)
        k, theta = self.percussion, q[2] + self.offset
        phi = theta - self.theta_d
        P = q[:2] + k * np.array([math.cos(theta), math.sin(theta)])
        dP = v[:2] + k * v[2] * np.array([-math.sin(theta), math.cos(theta)])
        a, c = self._frame @ (P - self._P_d), self._frame @ dP
        return (
            np.array([a[0], math.tan(phi), a[1]]),
            np.array([c[0], v[2] / math.cos(phi) ** 2, c[1]]),
        )

    def forces(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(F1, F2) [N] that give the chained accelerations (xi1'', xi2'') = ``u`` at state ``x``."""
        q, v = np.asarray(x[:3], dtype=float), np.asarray(x[3:], dtype=float)
        k, theta = self.percussion, q[2] + self.offset
        phi = theta - self.theta_d
        cos_phi = math.cos(phi)
        theta_dd = (u[1] - 2.0 * math.tan(phi) * v[2] ** 2 / cos_phi**2) * cos_phi**2
        along = np.array([math.cos(theta), math.sin(theta)])
        across = np.array([-math.sin(theta), math.cos(theta)])
        P_dd = (u[0] / cos_phi) * along  # the center of percussion accelerates along the link
        xy_dd = P_dd - k * theta_dd * across + k * v[2] ** 2 * along
        a = np.array([xy_dd[0], xy_dd[1], theta_dd])
        tau = self.robot.inverse_dynamics_numeric(q, v, a) - self.robot.passive_torque_numeric(q, v)
        return tau[:2]

    def reset(self, t0: float, x0: np.ndarray) -> None:
        super().reset(t0, x0)
        self.moves: list[tuple[int, float]] = [(0, 0.0), (1, 0.0)]  # (base variable, target)
        self.step, self.loop_b, self.done_at = 0, None, None

    def _bang_bang(self, z: float, dz: float, target: float) -> float:
        """Section 3.1.1's law for z'' = u, |u| <= k_u: u = -k_u sign(s) off the switching curve,
        and on it (|s| < ``switching``) the braking that lands on (target, 0), which is -k_u
        sign(z') on the curve itself. Sampled with period h, the last two samples are the
        dead-beat pair that lands exactly (the double integrator's zero-order hold is exact)."""
        k, h, e = self.gain, self.period, z - target
        # dead-beat in two samples: e + 2 h dz + h^2 (3 u0 + u1) / 2 = 0 and dz + h (u0 + u1) = 0
        u0 = -(e / h**2 + 1.5 * dz / h)
        u1 = -dz / h - u0
        if abs(u0) <= k and abs(u1) <= k:
            return u0
        s = e + dz * abs(dz) / (2.0 * k)
        if abs(s) > self.switching or e == 0.0:
            return -k * math.copysign(1.0, s)
        return float(np.clip(dz * dz / (2.0 * e), -k, k))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        xi, dxi = self.chained(x)
        u = np.zeros(2)
        while self.step < len(self.moves):
            var, target = self.moves[self.step]
            if abs(xi[var] - target) < self.tolerance and abs(dxi[var]) < self.tolerance:
                self.step += 1
                if self.step == 2 and self.loop_b is None:  # the rectangle, from xi3 now
                    a = self.side
                    self.loop_b = xi[2] / a
                    self.moves += [(0, a), (1, self.loop_b), (0, 0.0), (1, 0.0)]
                continue
            u[var] = self._bang_bang(xi[var], dxi[var], target)
            break
        else:
            if self.done_at is None:
                self.done_at = float(t)
        F = self.forces(x, u)
        self.log.append(t, step=self.step, u1=u[0], u2=u[1], xi1=xi[0], xi2=xi[1], xi3=xi[2])
        return F


def _ppr_geometry(robot: Robot) -> tuple[float, float]:
    """(k, beta): the center of percussion's distance from the revolute joint, I / (m l) [m], and
    the angle beta [rad] of the link's COM direction from world x at q3 = 0; an InputError unless
    ``robot`` is a PPR arm (two actuated prismatic joints along world x and y, then a passive
    revolute joint about +z)."""
    if robot.nq != 3 or robot.nv != 3 or list(robot.actuated_v) != [0, 1]:
        raise InputError(
            f"geometric phase: robot '{robot.name}' must be a PPR arm (three joints, the first two "
            f"actuated, the third passive), got nq = {robot.nq}, actuated joints {robot.actuated}"
        )
    model = robot.model
    joint = model.names[3]
    q0 = np.zeros(3)
    base, _ = robot.frame_placement_numeric(q0, joint)
    for i, axis in enumerate(_AXES):
        moved, _ = robot.frame_placement_numeric(q0 + np.eye(3)[i], joint)
        if not np.allclose(moved - base, axis, atol=1e-9):
            raise InputError(
                f"geometric phase: joint '{model.names[i + 1]}' of robot '{robot.name}' must slide "
                f"along world {'xy'[i]}; one unit moves joint '{joint}' by {np.round(moved - base, 6)}"
            )
    _, rotation = robot.frame_placement_numeric(q0, joint)
    if not np.allclose(rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-9):
        raise InputError(f"geometric phase: joint '{joint}' of robot '{robot.name}' must turn about world +z")
    passive = robot.passive_parameters()
    if any(abs(passive[key][2]) > 0 for key in ("stiffness", "damping", "friction", "armature")):
        raise InputError(
            f"geometric phase: the passive joint '{joint}' of robot '{robot.name}' must have no spring, "
            "damping, friction or armature (the chained form assumes a free joint)"
        )
    inertia = model.inertias[3]
    com = rotation @ inertia.lever
    lever = math.hypot(com[0], com[1])
    if not lever > 0:
        raise InputError(f"geometric phase: the link of joint '{joint}' has its COM on the joint axis")
    about_joint = inertia.inertia[2, 2] + inertia.mass * (inertia.lever[0] ** 2 + inertia.lever[1] ** 2)
    return float(about_joint / (inertia.mass * lever)), float(math.atan2(com[1], com[0]))
