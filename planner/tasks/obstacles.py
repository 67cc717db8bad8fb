"""Obstacles as path constraints: every link capsule's signed distance to every obstacle is at
least ``scene.margin`` at every collocation point.

The signed distances are exact for a capsule against a circle, a sphere, a box or a convex
polygon (negative inside: the separating-axis depth), and a lower bound against a cuboid (the
capsule's axis sampled at spheres that cover it). Between collocation points the clearance can
be lower than at them; the margin is what covers that, and the independent check
(:mod:`planner.checking.clearance`) measures the clearance on the dense samples of the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ProblemError, RobotError
from ..ocp import Constraint
from ..problem import Problem
from ..robot import Robot
from ..robots.collision import (
    Capsule,
    LinkGeometry,
    capsule_points,
    capsule_points_numeric,
    link_capsules,
    plane_axes,
)

_EPS2 = 1e-14
"""Added under square roots [m^2], so that a distance of zero has a gradient (shifts it by 1e-7 m)."""


@dataclass(frozen=True)
class Scene:
    """The problem's obstacles with the robot's capsules and plane."""

    capsules: list[Capsule]
    plane: tuple[int, int] | None
    notes: list[str]


def scene_of(problem: Problem, robot: Robot) -> Scene | None:
    """The robot's capsules and plane for ``problem.scene`` (None without obstacles).

    Raises:
        ProblemError: a planar obstacle for a robot that is not planar; an unknown link; a link
            without geometry.
    """
    spec = problem.scene
    if not spec.obstacles:
        return None
    links = {n: LinkGeometry(g.radius, g.segment, g.collide) for n, g in spec.links.items()}
    try:
        capsules, notes = link_capsules(robot, float(spec.link_radius), links)
    except RobotError as exc:
        raise ProblemError(f"field 'scene.links': {exc}") from None
    plane = plane_axes(robot)
    for i, o in enumerate(spec.obstacles):
        if o.type in ("circle", "box", "polygon") and plane is None:
            raise ProblemError(
                f"field '{spec.obstacle_label(i)}': a planar obstacle needs a planar robot (every joint "
                f"axis along one world axis); robot '{robot.name}' is not: use sphere or cuboid"
            )
    if not capsules:
        raise ProblemError("field 'scene.links': no link is checked against the obstacles")
    return Scene(capsules, plane, notes)


# ---------------------------------------------------------------------------- distances (CasADi)
def _norm(v):
    return ca.sqrt(ca.sumsqr(v) + _EPS2)


def point_segment_distance(p, a, b):
    """Distance from point p to the segment [a, b] (any dimension)."""
    d = b - a
    t = ca.fmin(ca.fmax(ca.dot(p - a, d) / (ca.dot(d, d) + _EPS2), 0), 1)
    return _norm(p - (a + t * d))


def segment_polygon_distance(a, b, vertices: np.ndarray):
    """Signed distance from the segment [a, b] to a convex polygon (counter-clockwise vertices):
    the exact distance when they are apart, minus the separating-axis depth when they overlap."""
    vertices = np.asarray(vertices, dtype=float)
    V = [ca.DM(v) for v in vertices]
    k = len(V)
    edges = [(V[i], V[(i + 1) % k]) for i in range(k)]
    gaps = []
    for i in range(k):
        e = vertices[(i + 1) % k] - vertices[i]
        n = np.array([e[1], -e[0]]) / np.linalg.norm(e)  # outward for counter-clockwise vertices
        gaps.append(ca.fmin(ca.dot(ca.DM(n), a), ca.dot(ca.DM(n), b)) - float(n @ vertices[i]))
    d = b - a
    m = ca.vertcat(-d[1], d[0]) / _norm(d)
    proj = [ca.dot(m, v) for v in V]
    ma = ca.dot(m, a)
    gaps.append(ca.fmax(ca.mmin(ca.vertcat(*proj)) - ma, ma - ca.mmax(ca.vertcat(*proj))))
    depth = ca.mmax(ca.vertcat(*gaps))
    apart = [point_segment_distance(p, p0, p1) for p in (a, b) for p0, p1 in edges]
    apart += [point_segment_distance(v, a, b) for v in V]
    return ca.if_else(depth > 0, ca.mmin(ca.vertcat(*apart)), depth)


def _cuboid_distance(p, center: np.ndarray, half: np.ndarray):
    q = ca.fabs(p - ca.DM(center)) - ca.DM(half)
    outside = ca.sqrt(ca.sumsqr(ca.fmax(q, 0)) + _EPS2)
    return ca.if_else(ca.mmax(q) > 0, outside, ca.mmax(q))


def cuboid_samples(length: float, radius: float) -> tuple[int, float]:
    """Spheres along a capsule's axis for the cuboid distance: their number and the radius that
    covers the capsule (spacing at most 0.9 radius, so the spheres' radius is at most 1.1 times
    the capsule's)."""
    n = max(2, int(np.ceil(length / (0.9 * radius))) + 1)
    spacing = length / (n - 1)
    return n, float(np.sqrt(radius**2 + (spacing / 2) ** 2))


def capsule_distance(a, b, radius: float, length: float, obstacle, plane):
    """Signed distance [m] from a capsule (axis a-b in the world frame, its length) to one
    obstacle of the problem file."""
    if obstacle.type in ("circle", "box", "polygon"):
        i, j = plane
        a2, b2 = ca.vertcat(a[i], a[j]), ca.vertcat(b[i], b[j])
        if obstacle.type == "circle":
            return point_segment_distance(ca.DM(obstacle.center), a2, b2) - radius - obstacle.radius
        return segment_polygon_distance(a2, b2, np.array(obstacle.polygon())) - radius
    if obstacle.type == "sphere":
        return point_segment_distance(ca.DM(obstacle.center), a, b) - radius - obstacle.radius
    n, r = cuboid_samples(length, radius)
    center, half = np.asarray(obstacle.center, float), np.asarray(obstacle.size, float) / 2
    return ca.mmin(
        ca.vertcat(*[_cuboid_distance(a + (s / (n - 1)) * (b - a), center, half) - r for s in range(n)])
    )


# ---------------------------------------------------------------------------- the constraint
def clearance_function(problem: Problem, robot: Robot, scene: Scene) -> ca.Function:
    """q -> the signed distances [m] of every (capsule, obstacle) pair, capsule-major."""
    q = ca.SX.sym("q", robot.nq)
    ends = capsule_points(robot, scene.capsules, q)
    lengths = capsule_lengths(robot, scene)
    values = [
        capsule_distance(a, b, c.radius, L, o, scene.plane)
        for (a, b), c, L in zip(ends, scene.capsules, lengths, strict=True)
        for o in problem.scene.obstacles
    ]
    return ca.Function("clearance", [q], [ca.vertcat(*values)])


def capsule_lengths(robot: Robot, scene: Scene) -> list[float]:
    """Length of each capsule's axis [m] (constant: both ends on one rigid body)."""
    ends = capsule_points_numeric(robot, scene.capsules, np.zeros(robot.nq))[0]
    return [float(np.linalg.norm(e[1] - e[0])) for e in ends]


def pair_labels(problem: Problem, scene: Scene) -> list[str]:
    """Names of the (capsule, obstacle) pairs in the order of :func:`clearance_function`."""
    return [
        f"{c.link} / {problem.scene.obstacle_label(i)}"
        for c in scene.capsules
        for i in range(len(problem.scene.obstacles))
    ]


def obstacle_constraints(
    problem: Problem, clearance: ca.Function | None, x: ca.SX, u: ca.SX
) -> list[Constraint]:
    """The path constraint clearance >= scene.margin (none without obstacles: ``clearance``
    None), ``clearance`` the scene's :func:`clearance_function`."""
    if clearance is None:
        return []
    g = clearance(x[: clearance.size1_in(0)])
    return [
        Constraint(ca.Function("clearance", [x, u], [g]), float(problem.scene.margin), np.inf, "clearance")
    ]


def check_boundary_clear(
    problem: Problem, scene: Scene | None, clearance: ca.Function | None, q: np.ndarray | None, at: str
) -> None:
    """Raise when a fixed boundary configuration (``at``: 'initial', 'final') is within
    ``scene.margin`` of an obstacle (the OCP could not hold its constraint there)."""
    if scene is None or clearance is None or q is None:
        return
    values = np.asarray(clearance(q)).ravel()
    worst = int(np.argmin(values))
    margin = float(problem.scene.margin)
    if values[worst] < margin:
        link, obstacle = pair_labels(problem, scene)[worst].split(" / ", 1)
        what = "inside" if values[worst] < 0 else "closer than scene.margin to"
        raise ProblemError(
            f"field 'task.{at}.q': at the {at} configuration link '{link}' is {what} {obstacle}: "
            f"clearance {values[worst]:.4g} m, at least {margin:g} m expected"
        )
