"""The clearance item of the check: every link capsule against every obstacle, and the pairs of
``scene.self_collision`` against each other, at every sample and midway between samples,
computed apart from the planner.

The planner's constraint (:mod:`planner.tasks.obstacles`) is CasADi arithmetic on the bridge's
frame placements; here the same capsules (:func:`planner.tasks.obstacles.scene_of`: which links,
their ends and radii, the robot's plane) are placed by Pinocchio's numeric forward kinematics and the
planar distances are GEOS's (``shapely``: a segment's distance to a point or a polygon, which is
zero when they meet, so a capsule whose axis enters an obstacle has clearance at most minus its
radius). Spheres and cuboids are measured on 201 points along each capsule's axis (the largest
error, for a sphere, is below spacing^2 / (8 R)); a cuboid's point distance is the Euclidean one.
"""

from __future__ import annotations

import numpy as np
import shapely

from ..problem import Problem
from ..robot import Robot
from ..robots.collision import capsule_points_numeric
from ..tasks.obstacles import pair_labels, scene_of

AXIS_POINTS = 201


def _planar_geometry(o):
    if o.type == "circle":
        return shapely.Point(o.center), float(o.radius)
    return shapely.Polygon(o.polygon()), 0.0


def _point_distance_3d(points: np.ndarray, o) -> np.ndarray:
    """Distance of points (..., 3) to a sphere or cuboid obstacle (negative inside)."""
    c = np.asarray(o.center, dtype=float)
    if o.type == "sphere":
        return np.linalg.norm(points - c, axis=-1) - float(o.radius)
    q = np.abs(points - c) - np.asarray(o.size, dtype=float) / 2
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    return np.where(np.max(q, axis=-1) > 0, outside, np.max(q, axis=-1))


def clearances(problem: Problem, robot: Robot, q: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Signed clearance [m] of every (capsule, obstacle) pair at each configuration (rows of q):
    (n_configurations, n_pairs), and the pairs' labels ('link / obstacle').

    Raises:
        ProblemError: the scene does not fit the robot (see :func:`planner.tasks.obstacles.scene_of`)."""
    scene = scene_of(problem, robot)
    if scene is None:  # nothing to keep apart (self-collision on a two-link arm)
        return np.zeros((len(np.atleast_2d(q)), 0)), []
    capsules, plane, obstacles = scene.capsules, scene.plane, problem.scene.obstacles
    ends = capsule_points_numeric(robot, capsules, q)
    s = np.linspace(0.0, 1.0, AXIS_POINTS)
    out = np.empty((len(ends), len(capsules) * len(obstacles)))
    for ci, c in enumerate(capsules):
        a, b = ends[:, ci, 0], ends[:, ci, 1]
        for oi, o in enumerate(obstacles):
            col = ci * len(obstacles) + oi
            if o.type in ("circle", "box", "polygon"):
                i, j = plane
                shape, inflate = _planar_geometry(o)
                axes = shapely.linestrings(np.stack([a[:, [i, j]], b[:, [i, j]]], axis=1))
                out[:, col] = shapely.distance(axes, shape) - inflate - c.radius
            else:
                points = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
                out[:, col] = np.min(_point_distance_3d(points, o), axis=1) - c.radius
    self_columns = [_self_clearance(ends, capsules, plane, i, j) for i, j in scene.self_pairs]
    return np.hstack([out, *[c[:, None] for c in self_columns]]), pair_labels(problem, scene)


def _point_segment_3d(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points (n, k, 3) to the segments [a, b] (n, 3), one segment per row."""
    d = (b - a)[:, None, :]
    t = np.clip(
        np.sum((points - a[:, None, :]) * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), 1e-300), 0, 1
    )
    return np.linalg.norm(points - (a[:, None, :] + t[..., None] * d), axis=-1)


def _self_clearance(ends: np.ndarray, capsules, plane, i: int, j: int) -> np.ndarray:
    """Clearance [m] between capsules i and j at every configuration: GEOS's distance of their
    axes in the robot's plane (zero where they cross), or in 3-D the least exact distance of 201
    points along each axis to the other axis."""
    radii = capsules[i].radius + capsules[j].radius
    if plane is not None:
        axes = [shapely.linestrings(ends[:, c][:, :, list(plane)]) for c in (i, j)]
        return shapely.distance(axes[0], axes[1]) - radii
    s = np.linspace(0.0, 1.0, AXIS_POINTS)[None, :, None]
    gaps = []
    for one, other in ((i, j), (j, i)):
        a, b = ends[:, one, 0], ends[:, one, 1]
        points = a[:, None, :] + s * (b - a)[:, None, :]
        gaps.append(np.min(_point_segment_3d(points, ends[:, other, 0], ends[:, other, 1]), axis=1))
    return np.minimum(*gaps) - radii
