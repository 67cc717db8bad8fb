"""Obstacles as path constraints: every link capsule's signed distance to every obstacle, and
to the capsules of ``scene.self_collision``, is at least ``scene.margin`` at every collocation
point.

The signed distances are exact for a capsule against a circle, a sphere, a box or a convex
polygon (negative inside: the separating-axis depth), and a lower bound against a cuboid (the
capsule's axis sampled at spheres that cover it); between two capsules, the exact distance of
their axes. Between collocation points the clearance can be lower than at them; the margin is
what covers that: the mesh refinement splits the intervals where it dips below half the margin
(:data:`BETWEEN_MARGIN`), and the independent check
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
    adjacent_links,
    capsule_points,
    capsule_points_numeric,
    link_capsules,
    plane_axes,
)

BETWEEN_MARGIN = 0.5
"""Between collocation points the clearance may dip below ``scene.margin`` by this fraction of it
(the mesh refinement splits where it dips further), so that the independent check's clearance,
which accepts no entry, holds on its own samples with half the margin to spare."""

_EPS2 = 1e-14
"""Added under square roots [m^2], so that a distance of zero has a gradient (shifts it by 1e-7 m)."""


@dataclass(frozen=True)
class Scene:
    """The problem's obstacles with the robot's capsules and plane."""

    capsules: list[Capsule]
    plane: tuple[int, int] | None
    notes: list[str]
    self_pairs: tuple[tuple[int, int], ...] = ()
    """Pairs of capsules (indices into ``capsules``) kept apart: ``scene.self_collision``."""


def scene_of(problem: Problem, robot: Robot) -> Scene | None:
    """The robot's capsules and plane for ``problem.scene`` (None without obstacles and without
    self-collision pairs).

    Raises:
        ProblemError: a planar obstacle for a robot that is not planar; an unknown link; a link
            without geometry; a self-collision pair naming a link without a capsule.
    """
    spec = problem.scene
    if not spec.active:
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
    pairs = _self_pairs(spec, robot, capsules)
    if not spec.obstacles and not pairs:
        return None  # self-collision asked for, but every two links are joined (a two-link arm)
    return Scene(capsules, plane, notes, pairs)


def _self_pairs(spec, robot: Robot, capsules: list[Capsule]) -> tuple[tuple[int, int], ...]:
    """The capsule pairs of ``scene.self_collision``: of every two links that no joint joins
    directly (true), or of the pairs listed, each pair of links once per pair of their capsules."""
    if not spec.self_collision:
        return ()
    names = list(dict.fromkeys(c.link for c in capsules))
    if spec.self_collision is True:
        adjacent = adjacent_links(robot, names)
        wanted = [
            (a, b) for i, a in enumerate(names) for b in names[i + 1 :] if frozenset((a, b)) not in adjacent
        ]
    else:
        wanted = []
        for k, (a, b) in enumerate(spec.self_collision):
            for name in (a, b):
                if name not in names:
                    raise ProblemError(
                        f"field 'scene.self_collision[{k}]': link '{name}' has no capsule; the links "
                        f"with capsules are {names}"
                    )
            wanted.append((a, b))
    return tuple(
        (i, j)
        for a, b in wanted
        for i, ci in enumerate(capsules)
        if ci.link == a
        for j, cj in enumerate(capsules)
        if cj.link == b
    )


# ---------------------------------------------------------------------------- distances (CasADi)
def _norm(v):
    return ca.sqrt(ca.sumsqr(v) + _EPS2)


def point_segment_distance(p, a, b):
    """Distance from point p to the segment [a, b] (any dimension)."""
    d = b - a
    t = ca.fmin(ca.fmax(ca.dot(p - a, d) / (ca.dot(d, d) + _EPS2), 0), 1)
    return _norm(p - (a + t * d))


def segment_segment_distance(p1, q1, p2, q2):
    """Distance between the segments [p1, q1] and [p2, q2] (any dimension): the closest points
    s, t on each (parameters in [0, 1]) by the clamped line solution, t re-clamped and s
    recomputed where t leaves [0, 1] (Ericson, Real-Time Collision Detection, 5.1.9); continuous
    in the end points, zero where the segments cross."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = ca.dot(d1, d1), ca.dot(d2, d2), ca.dot(d2, r)
    c, b = ca.dot(d1, r), ca.dot(d1, d2)

    def clamp(x):
        return ca.fmin(ca.fmax(x, 0), 1)

    s0 = clamp((b * f - c * e) / (a * e - b * b + _EPS2))
    t0 = (b * s0 + f) / (e + _EPS2)
    s = ca.if_else(t0 < 0, clamp(-c / (a + _EPS2)), ca.if_else(t0 > 1, clamp((b - c) / (a + _EPS2)), s0))
    t = clamp(t0)
    return _norm(p1 + s * d1 - (p2 + t * d2))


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
    values += [self_distance(ends[i], ends[j], scene, i, j) for i, j in scene.self_pairs]
    return ca.Function("clearance", [q], [ca.vertcat(*values)])


def self_distance(ends_i, ends_j, scene: Scene, i: int, j: int):
    """Signed distance [m] between capsules i and j of the scene (in the robot's plane for a
    planar robot, as its obstacles are)."""
    if scene.plane is not None:
        k, m = scene.plane
        ends_i = [ca.vertcat(p[k], p[m]) for p in ends_i]
        ends_j = [ca.vertcat(p[k], p[m]) for p in ends_j]
    radii = scene.capsules[i].radius + scene.capsules[j].radius
    return segment_segment_distance(ends_i[0], ends_i[1], ends_j[0], ends_j[1]) - radii


def capsule_lengths(robot: Robot, scene: Scene) -> list[float]:
    """Length of each capsule's axis [m] (constant: both ends on one rigid body)."""
    ends = capsule_points_numeric(robot, scene.capsules, np.zeros(robot.nq))[0]
    return [float(np.linalg.norm(e[1] - e[0])) for e in ends]


def pair_labels(problem: Problem, scene: Scene) -> list[str]:
    """Names of the (capsule, obstacle) pairs, then of the self-collision pairs ('link1 / link3
    (self)'), in the order of :func:`clearance_function`."""
    return [
        f"{c.link} / {problem.scene.obstacle_label(i)}"
        for c in scene.capsules
        for i in range(len(problem.scene.obstacles))
    ] + [f"{scene.capsules[i].link} / {scene.capsules[j].link} (self)" for i, j in scene.self_pairs]


def obstacle_constraints(
    problem: Problem, clearance: ca.Function | None, x: ca.SX, u: ca.SX
) -> list[Constraint]:
    """The path constraint clearance >= scene.margin (none without obstacles: ``clearance``
    None), ``clearance`` the scene's :func:`clearance_function`."""
    if clearance is None:
        return []
    g = clearance(x[: clearance.size1_in(0)])
    margin = float(problem.scene.margin)
    allowed = max(BETWEEN_MARGIN * margin, 1e-6)

    def between(_x: np.ndarray, values: np.ndarray) -> np.ndarray:
        return np.full(values.shape[1], allowed)

    return [Constraint(ca.Function("clearance", [x, u], [g]), margin, np.inf, "clearance", between)]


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
        if obstacle.endswith(" (self)"):  # scene.self_collision
            obstacle = f"link '{obstacle[: -len(' (self)')]}' (scene.self_collision)"
            what = "overlapping" if values[worst] < 0 else "closer than scene.margin to"
        raise ProblemError(
            f"field 'task.{at}.q': at the {at} configuration link '{link}' is {what} {obstacle}: "
            f"clearance {values[worst]:.4g} m, at least {margin:g} m expected"
        )
