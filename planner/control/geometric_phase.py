"""Seed 001's geometric-phase control (its chapter 3): bang-bang moves of the base variables, then
closed loops in their plane whose geometric phase drives the fiber variable to its goal. For the
PPR arm (:class:`GeometricPhasePPR`) through the chained form, for the icebot
(:class:`GeometricPhaseIcebot`) through its zero-momentum map; both share :func:`bang_bang`.

**PPR.**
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
``tests/test_seed001.py`` gives our numbers, and the icebot's.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..robot import Robot
from .base import Controller
from .pfl import collocated_torque, dynamics_terms

_AXES = (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))


def _checked(goal, what: str, **positive: float) -> np.ndarray:
    """``goal`` as three finite numbers, and every keyword > 0; an InputError naming the first that
    is not."""
    goal = np.asarray(goal, dtype=float)
    if goal.shape != (3,) or not np.all(np.isfinite(goal)):
        raise InputError(f"geometric phase: goal must be {what}, got {goal!r}")
    for label, value in positive.items():
        if not value > 0:
            raise InputError(f"geometric phase: {label} must be > 0, got {value}")
    return goal


def bang_bang(z: float, dz: float, target: float, k: float, h: float, switching: float) -> float:
    """Section 3.1.1's time-optimal law for z'' = u, |u| <= k, to (target, 0): u = -k sign(s) off
    the switching curve s = (z - target) + z'|z'| / (2 k) = 0, and within |s| < ``switching`` the
    braking that lands on (target, 0) (-k sign(z') on the curve itself). Sampled with period h,
    the last two samples are the dead-beat pair that lands exactly (the double integrator's
    zero-order hold is exact); without it the sampled law chatters along the curve."""
    e = z - target
    # dead-beat in two samples: e + 2 h dz + h^2 (3 u0 + u1) / 2 = 0 and dz + h (u0 + u1) = 0
    u0 = -(e / h**2 + 1.5 * dz / h)
    u1 = -dz / h - u0
    if abs(u0) <= k and abs(u1) <= k:
        return u0
    s = e + dz * abs(dz) / (2.0 * k)
    if abs(s) > switching or e == 0.0:
        return -k * math.copysign(1.0, s)
    return float(np.clip(dz * dz / (2.0 * e), -k, k))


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
        goal = _checked(
            goal,
            "(x, y, theta) [m, m, rad]",
            gain=gain,
            side=side,
            switching=switching,
            tolerance=tolerance,
            period=period,
        )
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
            u[var] = bang_bang(xi[var], dxi[var], target, self.gain, self.period, self.switching)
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


class GeometricPhaseIcebot(Controller):
    """Seed 001's geometric-phase control of the icebot (section 3.2): three bars floating freely
    in the plane with zero momentum, joints psi1, psi2 actuated, the first bar's angle theta the
    fiber variable, theta' = g(psi) . psi' (``g``: the passive rows of M v = 0 solved for theta').

    The base variables psi follow psi'' = u with |u_i| <= ``gain`` (the torques are the inverse
    dynamics of that acceleration with the passive joints free): first both go to the goal's
    shape at once (bang-bang, section 3.1.1), then squares (0, 0) -> (z, 0) -> (z, z) -> (0, z) ->
    (0, 0) about the goal's shape, one joint at a time, each turning theta by its geometric phase
    alpha(z), the loop integral of g . d psi (:meth:`alpha`). A square of side z = alpha^-1(delta)
    brings theta to the goal when |delta| <= alpha's range within |z| <= ``side_limit``; otherwise
    a square of the largest side goes first.

    Args:
        robot: five joints: passive x, y carriages and theta (a free-floating planar base), then
            the two actuated joint angles (``seed001_icebot``).
        goal: (psi1, psi2, theta) [rad], reached at rest.
        gain: the bound on the joint accelerations psi'' [rad/s^2] (the seed: 5).
        side_limit: the largest square side [rad] (the seed's psi_max = pi).
        switching, tolerance, period: as for :class:`GeometricPhasePPR`.
        angle_tolerance: no further square once |theta - theta_d| is below it [rad]: the phase of
            a small square grows as its area, so a square for an error of the moves' own size
            (1e-4 rad after the seed's two squares) is ill-conditioned and adds more than it takes.
    """

    name = "geometric_phase"

    def __init__(
        self,
        robot: Robot,
        goal=(0.0, 0.0, 0.0),
        *,
        gain: float = 5.0,
        side_limit: float = math.pi,
        switching: float = 1e-3,
        tolerance: float = 1e-4,
        period: float = 1e-3,
        angle_tolerance: float = 1e-3,
    ) -> None:
        super().__init__()
        floating = robot.nq == robot.nv == 5 and list(robot.revolute) == [False, False, True, True, True]
        if not floating or list(robot.actuated_v) != [3, 4]:
            raise InputError(
                f"geometric phase: robot '{robot.name}' must be an icebot (passive x, y carriages and "
                f"angle, then two actuated revolute joints), got nq = {robot.nq}, actuated joints "
                f"{robot.actuated}"
            )
        goal = _checked(
            goal,
            "(psi1, psi2, theta) [rad]",
            gain=gain,
            side_limit=side_limit,
            switching=switching,
            tolerance=tolerance,
            period=period,
            angle_tolerance=angle_tolerance,
        )
        self.robot, self.goal = robot, goal
        self.gain, self.side_limit = float(gain), float(side_limit)
        self.switching, self.tolerance, self.period = float(switching), float(tolerance), float(period)
        self.angle_tolerance = float(angle_tolerance)
        self._data = robot.model.createData()
        self._passive, self._actuated = np.asarray(robot.passive_v), np.asarray(robot.actuated_v)
        nodes, weights = np.polynomial.legendre.leggauss(24)
        self._nodes, self._weights = 0.5 * (nodes + 1.0), 0.5 * weights  # on [0, 1]
        self.reset(0.0, np.zeros(10))

    def g(self, psi) -> np.ndarray:
        """theta' per psi' at shape ``psi`` with zero momentum: the row of theta in
        -M_pp^-1 M_pa (independent of the base's position and angle)."""
        M = self.robot.mass_matrix_numeric(np.concatenate([np.zeros(3), np.asarray(psi, dtype=float)]))
        return -np.linalg.solve(M[:3, :3], M[:3, 3:])[2]

    def _along(self, start, end) -> float:
        """The integral of g . d psi along the segment from ``start`` to ``end`` (Gauss-Legendre)."""
        start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        d = end - start
        return float(
            sum(w * self.g(start + s * d) @ d for s, w in zip(self._nodes, self._weights, strict=True))
        )

    def alpha(self, z: float) -> float:
        """The geometric phase [rad] of the square of side ``z`` [rad] about the goal's shape."""
        c = self.goal[:2]
        corners = [c, c + [z, 0.0], c + [z, z], c + [0.0, z], c]
        return sum(self._along(a, b) for a, b in zip(corners[:-1], corners[1:], strict=True))

    def side_for(self, delta: float) -> float:
        """The square side z [rad], |z| <= ``side_limit``, whose phase is ``delta`` [rad], or the
        largest square turning the same way where no square reaches it."""
        from scipy.optimize import brentq

        ends = {z: self.alpha(z) for z in (-self.side_limit, self.side_limit)}
        z_far = max(ends, key=lambda z: ends[z] * delta)  # the side whose phase has delta's sign
        if abs(delta) >= abs(ends[z_far]):
            return z_far
        return float(brentq(lambda z: self.alpha(z) - delta, 0.0, z_far, xtol=1e-12))

    def torques(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Joint torques [N m] that give psi'' = ``u`` at state ``x``, the base free: the collocated
        partial feedback linearization (:func:`planner.control.pfl.collocated_torque`)."""
        q, v = np.asarray(x[:5], dtype=float), np.asarray(x[5:], dtype=float)
        M, n = dynamics_terms(self.robot, self._data, q, v)
        return collocated_torque(M, n, self._passive, self._actuated, np.asarray(u, dtype=float))

    def reset(self, t0: float, x0: np.ndarray) -> None:
        super().reset(t0, x0)
        c = self.goal[:2]
        self.moves: list[tuple[tuple[int, ...], tuple[float, ...]]] = [((0, 1), (c[0], c[1]))]
        self.step, self.sides, self.done_at = 0, [], None

    def _plan_square(self, theta: float) -> None:
        delta = self.goal[2] - theta
        if abs(delta) < self.angle_tolerance:
            return
        z = self.side_for(delta)
        c = self.goal[:2]
        self.sides.append(z)
        self.moves += [((0,), (c[0] + z,)), ((1,), (c[1] + z,)), ((0,), (c[0],)), ((1,), (c[1],))]

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        psi, dpsi, theta = np.asarray(x[3:5], dtype=float), np.asarray(x[8:10], dtype=float), float(x[2])
        u = np.zeros(2)
        while self.step < len(self.moves):
            joints, targets = self.moves[self.step]
            if all(
                abs(psi[j] - z) < self.tolerance and abs(dpsi[j]) < self.tolerance
                for j, z in zip(joints, targets, strict=True)
            ):
                self.step += 1
                if self.step == len(self.moves):  # at the goal's shape: another square if theta is off
                    self._plan_square(theta)
                continue
            for j, z in zip(joints, targets, strict=True):
                u[j] = bang_bang(psi[j], dpsi[j], z, self.gain, self.period, self.switching)
            break
        else:
            if self.done_at is None:
                self.done_at = float(t)
        self.log.append(t, step=self.step, u1=u[0], u2=u[1], theta=theta)
        return self.torques(x, u)
