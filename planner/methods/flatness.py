"""Flatness-based rest-to-rest planning of a free link on a passive revolute joint (seed 002).

The free link: mass m [kg], center of mass G at the distance l [m] from its passive joint O,
inertia I_G [kg m^2] about G (about the joint axis). Actuated joints move O = p = (x, y) [m] in
a horizontal plane; th [rad] is the direction O -> G, measured from +x. The passive joint's
equation (seed (1) with tau_th = 0), divided by m l, is the second-order nonholonomic
constraint (seed (2))

    -x'' sin th + y'' cos th + k th'' = 0,      k = (I_G + m l^2) / (m l)  [m],

k being the distance from O to the link's center of percussion (2 L / 3 for a uniform rod of
length L). The seed's text after (1) writes k = I_G / (m l), which is the distance from G, not
from O; its (7) has the right k.

The flat output is the center of percussion y = p + k e(th), e(th) = (cos th, sin th) (seed (8)).
With e_perp = (-sin th, cos th), the constraint says e_perp . y'' = 0: the center of percussion
accelerates along the link, y'' = xi e(th). Differentiating (seed (11)-(15)), with the seed's
compensator states xi' = eta, eta' = sigma1 (13):

    y''  = xi e,
    y''' = eta e + xi th' e_perp,
    y'''' = (sigma1 - xi th'^2) e + (2 eta th' + xi th'') e_perp,

so the inverse map (seed (16)-(20)) is, where xi != 0 (the regularity condition),

    th = atan2(sign(xi) y2'', sign(xi) y1''),       xi = e . y'',
    eta = e . y''',                                   th' = e_perp . y''' / xi,
    sigma1 = e . y'''' + xi th'^2,                    th'' = (e_perp . y'''' - 2 eta th') / xi,
    p = y - k e,   p' = y' - k th' e_perp,   p'' = y'' - k th'' e_perp + k th'^2 e.

At rest (p' = 0, th' = 0) the center of percussion still accelerates, y'' = xi e, so a plan
whose compensator starts and ends at xi != 0 (the seed's xi = -0.1 m/s^2) starts and ends with
the passive joint accelerating: the joint accelerations and torques jump at t = 0 and t = T.
Rest-to-rest plans are 7th-degree polynomials y(t) matching (y, y', y'', y''') at both ends
(seed (21)-(23)). Which way the link turns is decided by the path of y'', not by the boundary
angles: see :func:`seed002_plan`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..robot import Robot
from ..trajectory import Trajectory


# ---------------------------------------------------------------------------- the free link
def center_of_percussion(mass: float, com: float, inertia: float) -> float:
    """k = (I_G + m l^2) / (m l) [m]: distance from the passive joint to the center of percussion.

    Args:
        mass: m [kg]; com: l = |OG| [m] (> 0); inertia: I_G about the COM [kg m^2].
    """
    if mass <= 0 or com <= 0 or inertia < 0:
        raise InputError(
            f"center of percussion: need mass > 0 [kg], com > 0 [m], inertia >= 0 [kg m^2]; "
            f"got {mass}, {com}, {inertia}"
        )
    return (inertia + mass * com**2) / (mass * com)


@dataclass(frozen=True)
class FreeLink:
    """A rigid link on a passive revolute joint, seen from that joint."""

    mass: float
    """m [kg]."""
    com: float
    """l = |OG|, joint to center of mass [m]."""
    inertia: float
    """I_G about the center of mass, about the joint axis [kg m^2]."""
    com_angle: float = math.pi / 2
    """Direction of O -> G in the joint's frame [rad] (pi/2: along +y, the built-in robots)."""

    @property
    def k(self) -> float:
        """Distance from the joint to the center of percussion [m]."""
        return center_of_percussion(self.mass, self.com, self.inertia)

    @classmethod
    def of_robot(cls, robot: Robot, joint: str) -> FreeLink:
        """The link carried by ``joint`` of a planar robot (joint axes +z), from its Pinocchio inertia."""
        if joint not in robot.joint_names:
            raise InputError(f"free link: unknown joint '{joint}'; joints are {robot.joint_names}")
        inertia = robot.model.inertias[robot.model.getJointId(joint)]
        c = np.asarray(inertia.lever)
        if abs(c[2]) > 1e-12 or np.hypot(c[0], c[1]) == 0:
            raise InputError(
                f"free link of joint '{joint}': the COM must lie in the plane, off the axis; got {c} [m]"
            )
        return cls(
            mass=float(inertia.mass),
            com=float(np.hypot(c[0], c[1])),
            inertia=float(inertia.inertia[2, 2]),
            com_angle=float(math.atan2(c[1], c[0])),
        )


# ---------------------------------------------------------------------------- flat output
def _e(th):
    return np.stack([np.cos(th), np.sin(th)], axis=-1)


def _e_perp(th):
    return np.stack([-np.sin(th), np.cos(th)], axis=-1)


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def flat_output(p, dp, theta, dtheta, xi, eta, k: float) -> np.ndarray:
    """(y, y', y'', y''') of the center of percussion, shape (4, ..., 2) [m, m/s, m/s^2, m/s^3],
    from the link state and the compensator state (seed (8), (11), (12)).

    Args:
        p, dp: joint position [m] and velocity [m/s], shape (..., 2).
        theta, dtheta: direction O -> G [rad] and its rate [rad/s], shape (...).
        xi, eta: compensator states [m/s^2], [m/s^3], shape (...).
        k: center-of-percussion distance [m].
    """
    theta, dtheta, xi, eta = (np.asarray(a, dtype=float) for a in (theta, dtheta, xi, eta))
    e, n = _e(theta), _e_perp(theta)
    y = np.asarray(p, dtype=float) + k * e
    dy = np.asarray(dp, dtype=float) + k * dtheta[..., None] * n
    ddy = xi[..., None] * e
    dddy = eta[..., None] * e + (xi * dtheta)[..., None] * n
    return np.stack([y, dy, ddy, dddy])


@dataclass(frozen=True)
class LinkMotion:
    """Motion of the free link and of the compensator (rows: samples)."""

    p: np.ndarray
    """Passive joint position (x, y) [m]."""
    dp: np.ndarray
    """[m/s]"""
    ddp: np.ndarray
    """[m/s^2]"""
    theta: np.ndarray
    """Direction O -> G from +x [rad], continuous along the samples."""
    dtheta: np.ndarray
    """[rad/s]"""
    ddtheta: np.ndarray
    """[rad/s^2]"""
    xi: np.ndarray
    """Compensator state: acceleration of the center of percussion along the link [m/s^2]."""
    eta: np.ndarray
    """xi' [m/s^3]."""
    sigma: np.ndarray
    """eta' = sigma1, the compensator's input [m/s^4]."""


def link_motion(flat: np.ndarray, k: float, sign: float = -1.0) -> LinkMotion:
    """Invert the flat output (seed (16)-(20)): link and compensator motion from (y, ..., y'''').

    Args:
        flat: (5, n, 2) derivatives 0..4 of the center of percussion [m, m/s, ..., m/s^4].
        k: center-of-percussion distance [m].
        sign: sign of xi (the branch of (16)): -1 for the seed's xi < 0.

    Raises:
        InputError: y'' vanishes somewhere (xi = 0, the singularity of the linearization).
    """
    y, dy, ddy, dddy, ddddy = np.asarray(flat, dtype=float)
    s = 1.0 if sign > 0 else -1.0
    if np.min(np.linalg.norm(ddy, axis=-1)) < 1e-12:
        raise InputError("flat output: y'' = 0 somewhere, the linearization is singular there (xi = 0)")
    theta = np.unwrap(np.arctan2(s * ddy[:, 1], s * ddy[:, 0]))
    e, n = _e(theta), _e_perp(theta)
    xi = _dot(e, ddy)
    eta = _dot(e, dddy)
    dtheta = _dot(n, dddy) / xi
    ddtheta = (_dot(n, ddddy) - 2 * eta * dtheta) / xi
    sigma = _dot(e, ddddy) + xi * dtheta**2
    p = y - k * e
    dp = dy - k * dtheta[:, None] * n
    ddp = ddy - k * ddtheta[:, None] * n + k * (dtheta**2)[:, None] * e
    return LinkMotion(p, dp, ddp, theta, dtheta, ddtheta, xi, eta, sigma)


# ---------------------------------------------------------------------------- 7th-degree polynomials
def septic_coefficients(start: np.ndarray, goal: np.ndarray, T: float) -> np.ndarray:
    """Coefficients a_0..a_7 of y(t) = sum a_j t^j matching (y, y', y'', y''') at t = 0 and T
    (seed (21), (22)); shape (8, d) for boundary values of shape (4, d)."""
    start, goal = (np.atleast_2d(np.asarray(b, dtype=float).reshape(4, -1)) for b in (start, goal))
    low = np.stack([start[j] / math.factorial(j) for j in range(4)])
    A = np.array([[math.perm(j, d) * T ** (j - d) for j in range(4, 8)] for d in range(4)])
    rest = np.stack(
        [goal[d] - sum(math.perm(j, d) * T ** (j - d) * low[j] for j in range(d, 4)) for d in range(4)]
    )
    return np.vstack([low, np.linalg.solve(A, rest)])


def polynomial_derivatives(coefficients: np.ndarray, t: np.ndarray, order: int = 4) -> np.ndarray:
    """Derivatives 0..order of sum a_j t^j at times t: shape (order + 1, len(t), d)."""
    c = np.asarray(coefficients, dtype=float)
    t = np.asarray(t, dtype=float)
    out = []
    for _ in range(order + 1):
        out.append(
            np.stack([np.polynomial.polynomial.polyval(t, c[:, i]) for i in range(c.shape[1])], axis=-1)
        )
        c = (c[1:] * np.arange(1, len(c))[:, None]) if len(c) > 1 else np.zeros_like(c)
    return np.stack(out)


# ---------------------------------------------------------------------------- the active arm
@dataclass(frozen=True)
class TwoLinkArm:
    """The two active links that carry the passive joint (planar, links along +y at q = 0, so the
    passive joint is at (-L1 sin q1 - L2 sin(q1 + q2), L1 cos q1 + L2 cos(q1 + q2)))."""

    L1: float
    """[m]"""
    L2: float
    """[m]"""
    elbow: int = 1
    """Branch of the inverse kinematics: +1 for sin q2 > 0, -1 for sin q2 < 0."""

    @classmethod
    def of_robot(cls, robot: Robot, passive_joint: str, elbow: int = 1) -> TwoLinkArm:
        """The two joints before ``passive_joint`` of a planar chain built like the built-in robots."""
        j = robot.joint_names.index(passive_joint) if passive_joint in robot.joint_names else -1
        if j != 2 or len(robot.actuated) != 2:
            raise InputError(
                f"two-link arm: expected two actuated joints before the passive joint '{passive_joint}'; "
                f"joints are {robot.joint_names}, actuated {robot.actuated}"
            )
        lengths = []
        for name in robot.joint_names[1:3]:
            offset = np.asarray(robot.model.jointPlacements[robot.model.getJointId(name)].translation)
            if abs(offset[0]) > 1e-12 or abs(offset[2]) > 1e-12:
                raise InputError(
                    f"two-link arm: joint '{name}' is not offset along +y of its parent, got {offset} [m]"
                )
            lengths.append(float(offset[1]))
        return cls(lengths[0], lengths[1], elbow)

    def inverse_kinematics(self, p, dp, ddp) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a) of the two joints [rad, rad/s, rad/s^2], rows = samples, that put the passive
        joint at p [m] with velocity dp [m/s] and acceleration ddp [m/s^2]; q1 continuous.

        Raises:
            InputError: a point out of reach or on the stretched/folded singularity.
        """
        p, dp, ddp = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (p, dp, ddp))
        L1, L2 = self.L1, self.L2
        c2 = (np.sum(p**2, axis=1) - L1**2 - L2**2) / (2 * L1 * L2)
        if np.max(np.abs(c2)) >= 1 - 1e-9:
            raise InputError(
                "two-link arm: the passive joint leaves the reachable annulus "
                f"{abs(L1 - L2):g} < r < {L1 + L2:g} m (or reaches its boundary, a singularity)"
            )
        q2 = self.elbow * np.arccos(c2)
        # absolute link angles from +x: alpha1 = q1 + pi/2, alpha2 = alpha1 + q2
        alpha1 = np.unwrap(np.arctan2(p[:, 1], p[:, 0]) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2)))
        alpha2 = alpha1 + q2
        J = np.stack([L1 * _e_perp(alpha1), L2 * _e_perp(alpha2)], axis=-1)  # columns: d p / d alpha_i
        dalpha = np.linalg.solve(J, dp[..., None])[..., 0]
        bias = L1 * dalpha[:, :1] ** 2 * _e(alpha1) + L2 * dalpha[:, 1:] ** 2 * _e(alpha2)
        ddalpha = np.linalg.solve(J, (ddp + bias)[..., None])[..., 0]
        q = np.column_stack([alpha1 - np.pi / 2, q2])
        v = np.column_stack([dalpha[:, 0], dalpha[:, 1] - dalpha[:, 0]])
        a = np.column_stack([ddalpha[:, 0], ddalpha[:, 1] - ddalpha[:, 0]])
        return q, v, a


# ---------------------------------------------------------------------------- plans
@dataclass(frozen=True)
class LinkRest:
    """A rest configuration of the free link: passive joint position and link direction."""

    x: float
    """[m]"""
    y: float
    """[m]"""
    theta: float
    """Direction O -> G from +x [rad] (for the built-in robots the link's own direction)."""


@dataclass(frozen=True)
class FlatnessPlan:
    """A rest-to-rest plan of the flat output and what it implies for the robot (rows: samples)."""

    t: np.ndarray
    """[s]"""
    flat: np.ndarray
    """(5, n, 2) derivatives 0..4 of the center of percussion [m, m/s, ..., m/s^4]."""
    link: LinkMotion
    q: np.ndarray
    """Joint angles [rad] (model order)."""
    v: np.ndarray
    """[rad/s]"""
    a: np.ndarray
    """[rad/s^2]"""
    tau: np.ndarray
    """Inverse dynamics ``pin.rnea(q, v, a)`` [N m], every joint; the passive ones vanish."""
    trajectory: Trajectory
    """Hermite splines through (q, v, a); u = the actuated joints' ``tau`` minus their passive
    torques (springs, damping, friction), linear between samples."""
    passive_v: np.ndarray
    """Indices of the passive joints in v."""

    @property
    def link_rotation(self) -> float:
        """theta(T) - theta(0) along the motion [rad] (continuous, so a full turn counts 2 pi)."""
        return float(self.link.theta[-1] - self.link.theta[0])

    @property
    def passive_torque(self) -> np.ndarray:
        """``pin.rnea`` torque of the passive joints along the samples [N m] (zero if the plan is right)."""
        return self.tau[:, self.passive_v]

    @property
    def start_acceleration(self) -> np.ndarray:
        """a(0) [rad/s^2]: the jump from rest, which has zero acceleration."""
        return self.a[0]

    @property
    def end_acceleration(self) -> np.ndarray:
        """a(T) [rad/s^2]: the jump to rest."""
        return self.a[-1]


def rest_to_rest(
    robot: Robot,
    start: LinkRest,
    goal: LinkRest,
    T: float,
    *,
    passive_joint: str | None = None,
    xi: tuple[float, float] = (-0.1, -0.1),
    eta: tuple[float, float] = (0.0, 0.0),
    samples: int = 2001,
    elbow: int = 1,
) -> FlatnessPlan:
    """Rest-to-rest plan of a planar robot whose last joint is passive and whose two actuated
    joints move it: 7th-degree polynomials of the center of percussion (seed (21)-(23)).

    The boundary values are those of a rest state with the compensator at (xi, eta):
    y = p + k e(th), y' = 0, y'' = xi e(th), y''' = eta e(th).

    Args:
        start, goal: rest configurations of the link.
        T: duration [s].
        passive_joint: the free link's joint (default: the robot's only passive joint).
        xi: compensator xi at t = 0 and T [m/s^2]; both of one sign (the branch of seed (16)).
        eta: compensator eta = xi' at t = 0 and T [m/s^3].
        samples: time samples, uniform on [0, T].
        elbow: inverse-kinematics branch of the active links, see :class:`TwoLinkArm`.

    Raises:
        InputError: xi = 0 or of mixed signs, y'' = 0 on the way, a point out of reach.
    """
    if passive_joint is None:
        if len(robot.passive) != 1:
            raise InputError(
                f"rest_to_rest: name the passive joint; robot '{robot.name}' has {robot.passive}"
            )
        passive_joint = robot.passive[0]
    if xi[0] * xi[1] <= 0:
        raise InputError(f"rest_to_rest: xi at both ends must be nonzero and of one sign, got {xi} [m/s^2]")
    props = robot.joints.get(passive_joint)
    if props is not None and (props.stiffness or props.damping or props.friction):
        raise InputError(
            f"rest_to_rest: the passive joint '{passive_joint}' must be free (no spring, damping, friction)"
        )
    link = FreeLink.of_robot(robot, passive_joint)
    arm = TwoLinkArm.of_robot(robot, passive_joint, elbow)
    k = link.k

    def boundary(rest: LinkRest, xi_: float, eta_: float) -> np.ndarray:
        return flat_output(np.array([rest.x, rest.y]), np.zeros(2), rest.theta, 0.0, xi_, eta_, k)

    coefficients = septic_coefficients(boundary(start, xi[0], eta[0]), boundary(goal, xi[1], eta[1]), T)
    t = np.linspace(0.0, T, samples)
    flat = polynomial_derivatives(coefficients, t, order=4)
    motion = link_motion(flat, k, sign=xi[0])
    shift = 2 * np.pi * np.round((start.theta - motion.theta[0]) / (2 * np.pi))
    motion = replace(motion, theta=motion.theta + shift)

    qa, va, aa = arm.inverse_kinematics(motion.p, motion.dp, motion.ddp)
    # theta = q1 + q2 + q3 + com_angle
    q3 = motion.theta - link.com_angle - qa.sum(axis=1)
    v3 = motion.dtheta - va.sum(axis=1)
    a3 = motion.ddtheta - aa.sum(axis=1)
    q, v, a = (np.column_stack([m, m3]) for m, m3 in ((qa, q3), (va, v3), (aa, a3)))
    data = robot.model.createData()
    tau = np.array(
        [pin.rnea(robot.model, data, qi, vi, ai).copy() for qi, vi, ai in zip(q, v, a, strict=True)]
    )
    # tau = B u + tau_passive (springs, damping, friction of the active joints)
    passive = np.array([robot.passive_torque_numeric(qi, vi) for qi, vi in zip(q, v, strict=True)])
    trajectory = Trajectory.of_robot(robot, t, q, v, a, (tau - passive)[:, robot.actuated_v])
    return FlatnessPlan(t, flat, motion, q, v, a, tau, trajectory, robot.passive_v.copy())


SEED002_START = LinkRest(0.5, 1.0, math.pi / 2)
"""Seed 002 (24): passive joint at (0.5, 1) m, link 3 at 90 deg, at rest."""
SEED002_GOAL = LinkRest(0.5, 1.0, 0.0)
"""Seed 002 (25): the same joint position, link 3 at 0 deg, at rest."""
SEED002_T = 10.0
"""Seed 002: duration [s]."""
SEED002_XI = (-0.1, -0.1)
"""Seed 002 (26): compensator xi at the start and the goal [m/s^2]."""


def seed002_plan(
    robot: Robot | None = None,
    *,
    eta: tuple[float, float] = (0.0, 0.0),
    xi: tuple[float, float] = SEED002_XI,
    samples: int = 2001,
    elbow: int = 1,
) -> FlatnessPlan:
    """The seed's task on ``seed002_3r``: link 3 from 90 deg to 0 deg in 10 s, the passive joint
    at (0.5, 1) m at both ends, xi = -0.1 m/s^2 at both ends. The seed does not give eta; with
    eta = 0 at both ends the link turns by +270 deg, not -90 deg: the polynomial's y'' first
    points along the displacement of the center of percussion, (+2/3, -2/3) m, then against it,
    and the link, antiparallel to y'' (xi < 0), follows it through 135, 225 and 315 deg."""
    from .. import robots

    robot = robots.load("seed002_3r") if robot is None else robot
    return rest_to_rest(
        robot, SEED002_START, SEED002_GOAL, SEED002_T, xi=xi, eta=eta, samples=samples, elbow=elbow
    )
