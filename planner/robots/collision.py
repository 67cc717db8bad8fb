"""The links as capsules (a segment with a radius) for collision avoidance, and a robot's plane.

A capsule's two end points are each a point fixed in one frame of the robot's model, so that
the planner (CasADi, :meth:`planner.Robot.casadi` ``frame_placement``) and the independent check
(Pinocchio's numeric forward kinematics) place the same geometry. Where a link's capsules come
from, in order:

1. ``segment`` given for the link (two points in the link's frame);
2. the URDF's ``<collision>`` elements of the link: a ``cylinder`` or ``capsule`` is its axis
   (along the element's z) with its radius; a ``sphere`` a zero-length segment; a ``box`` the
   capsule that covers it (axis along its longest side, radius half the diagonal of the other
   two); a ``mesh`` is not read (the link falls back to 3, and a note says so);
3. the segments from the link's joint to each child joint and each fixed child frame (a link's
   ``tip``), with the default radius.

A link attached to its parent by a fixed joint (a ``tip``) has no capsule of its own unless the
URDF or the problem gives it geometry: its origin is already an end point of its parent's. A
link below a locked joint (``robot.locked``, merged by Pinocchio into its parent's body) keeps
its own segments, and its origin ends its parent's.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ..errors import RobotError
from ..robot import Robot


@dataclass(frozen=True)
class Capsule:
    """One capsule of a link: end points ``offsets[k]`` in the model's frame ``frames[k]``."""

    link: str
    frames: tuple[int, int]
    offsets: np.ndarray
    """(2, 3) end points, each in its frame [m]."""
    radius: float
    """[m]"""
    source: str
    """where it came from: 'segment', 'urdf <cylinder>', 'joints', ..."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "offsets", np.asarray(self.offsets, dtype=float).reshape(2, 3))


@dataclass(frozen=True)
class LinkGeometry:
    """The problem file's geometry of one link (see :class:`planner.problem.LinkGeometrySpec`)."""

    radius: float | None = None
    segment: Sequence[Sequence[float]] | None = None
    collide: bool = True


def _rotation(origin: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    if origin is None:
        return np.zeros(3), np.eye(3)
    xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
    rpy = np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
    return xyz, pin.rpy.rpyToMatrix(*rpy)


def _urdf_collisions(urdf_xml: str) -> dict[str, list[tuple[np.ndarray, float, str]]]:
    """Per link name, its collision elements as (end points (2, 3) in the link frame, radius,
    source); a mesh as (None, 0, 'urdf <mesh>')."""
    out: dict[str, list] = {}
    for link in ET.fromstring(urdf_xml).iter("link"):
        for col in link.findall("collision"):
            geometry = col.find("geometry")
            shape = None if geometry is None or len(geometry) == 0 else geometry[0]
            if shape is None:
                continue
            xyz, R = _rotation(col.find("origin"))
            tag = shape.tag
            if tag in ("cylinder", "capsule"):
                half, radius, axis = 0.5 * float(shape.get("length", 0)), float(shape.get("radius", 0)), 2
            elif tag == "sphere":
                half, radius, axis = 0.0, float(shape.get("radius", 0)), 2
            elif tag == "box":
                size = np.array([float(v) for v in shape.get("size", "0 0 0").split()])
                axis = int(np.argmax(size))
                others = np.delete(size, axis)
                half, radius = 0.5 * float(size[axis]), 0.5 * float(np.hypot(*others))
            else:
                out.setdefault(link.get("name"), []).append((None, 0.0, f"urdf <{tag}>"))
                continue
            ends = np.array([xyz - half * R[:, axis], xyz + half * R[:, axis]])
            out.setdefault(link.get("name"), []).append((ends, radius, f"urdf <{tag}>"))
    return out


def moving_links(robot: Robot) -> list[str]:
    """Names of the links that move (a body frame below a joint of the model)."""
    return [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY and f.parentJoint > 0]


def link_capsules(
    robot: Robot,
    default_radius: float,
    links: Mapping[str, LinkGeometry] | None = None,
    bare: list[str] | None = None,
) -> tuple[list[Capsule], list[str]]:
    """The capsules of the robot's moving links, and notes (what was not read and why).
    ``bare``: a list that receives the names of the links with no geometry at all (no child joint
    or frame, no ``<collision>``, no segment), which then get no capsule instead of raising.

    Raises:
        RobotError: ``links`` names a link the robot does not have, or (without ``bare``) a
            moving link with no child joint or frame and no geometry (naming it and what to give).
    """
    links = dict(links or {})
    model = robot.model
    known = moving_links(robot)
    for name in links:
        if name not in known:
            raise RobotError(f"unknown or fixed link '{name}'; the moving links are {known}")
    urdf = _urdf_collisions(robot.urdf_xml)
    primary = _primary_links(robot)
    capsules: list[Capsule] = []
    notes: list[str] = []
    for fid, frame in enumerate(model.frames):
        if frame.type != pin.FrameType.BODY or frame.parentJoint == 0:
            continue
        name = frame.name
        spec = links.get(name, LinkGeometry())
        if not spec.collide:
            continue
        radius = spec.radius
        if spec.segment is not None:
            capsules.append(Capsule(name, (fid, fid), spec.segment, radius or default_radius, "segment"))
            continue
        from_urdf = [c for c in urdf.get(name, []) if c[0] is not None]
        for ends, r, source in from_urdf:
            capsules.append(Capsule(name, (fid, fid), ends, radius or r, source))
        if from_urdf:
            continue
        for _, _, source in urdf.get(name, []):
            notes.append(f"link '{name}': {source} collision geometry not read; its joint segments are used")
        if fid not in primary:
            continue  # a fixed child: its origin ends its parent's segments
        ends = [
            k
            for k, f in enumerate(model.frames)
            if k != fid
            and (
                f.type == pin.FrameType.JOINT
                or (
                    f.type == pin.FrameType.BODY
                    and model.frames[f.parentFrame].type == pin.FrameType.FIXED_JOINT
                )
            )
            and _owner(model, k, primary) == fid
        ]
        if ends and all(np.linalg.norm(_origin_in(model, fid, k)) <= 1e-12 for k in ends):
            if bare is not None:
                bare.append(name)
            continue  # a connector of no length (a carriage, a flexible joint's rotor): a point, no capsule
        ends = [k for k in ends if np.linalg.norm(_origin_in(model, fid, k)) > 1e-12]
        if not ends and bare is not None:
            bare.append(name)
            continue
        if not ends:
            raise RobotError(
                f"link '{name}' has no child joint or frame and no <collision> cylinder, capsule, "
                f"sphere or box in the URDF: give scene.links.{name}.segment (two points in its frame) [m]"
            )
        for k in ends:
            capsules.append(Capsule(name, (fid, k), np.zeros((2, 3)), radius or default_radius, "joints"))
    return capsules, notes


def adjacent_links(robot: Robot, links: Sequence[str]) -> set[frozenset[str]]:
    """The pairs of ``links`` that touch by construction: joined by a URDF joint (of any type,
    locked or not), or through links outside ``links`` (a flexible joint's rotor, a massless
    frame), so that they are never checked against each other for self-collision."""
    chosen = set(links)
    graph: dict[str, set[str]] = {}
    for joint in ET.fromstring(robot.urdf_xml).iter("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue
        a, b = parent.get("link"), child.get("link")
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set()).add(a)
    out: set[frozenset[str]] = set()
    for start in chosen:
        seen, todo = {start}, [start]
        while todo:
            for nxt in graph.get(todo.pop(), ()):
                if nxt in seen:
                    continue
                seen.add(nxt)
                if nxt in chosen:
                    out.add(frozenset((start, nxt)))
                else:
                    todo.append(nxt)
    return out


def _primary_links(robot: Robot) -> set[int]:
    """The body frames that carry segments of their own: a moving link below its joint, or below
    a locked joint (``robot.locked``: the link merged into its parent's joint still has its own
    shape, from its origin to its children); not a fixed child (a ``tip``)."""
    model, locked = robot.model, set(robot.locked_joints)
    out = set()
    for fid, f in enumerate(model.frames):
        if f.type != pin.FrameType.BODY or f.parentJoint == 0:
            continue
        parent = model.frames[f.parentFrame]
        below_locked = parent.type == pin.FrameType.FIXED_JOINT and parent.name in locked
        if parent.type == pin.FrameType.JOINT or below_locked:
            out.add(fid)
    return out


def _owner(model: pin.Model, k: int, primary: set[int]) -> int | None:
    """The link (a frame of ``primary``) that frame k hangs from: up its parent frames through the
    fixed ones. In a reduced model a locked joint's frame is its own parent; it hangs from the
    nearest link before it on the same joint."""
    f, seen = model.frames[k].parentFrame, set()
    while f not in primary:
        frame = model.frames[f]
        if frame.parentFrame == f or f in seen:
            before = [b for b in primary if b < f and model.frames[b].parentJoint == frame.parentJoint]
            return max(before) if before else None
        seen.add(f)
        f = frame.parentFrame
    return f


def _origin_in(model: pin.Model, fid: int, k: int) -> np.ndarray:
    """Position of frame k's origin in frame fid, both on the same joint (their placements in
    the joint's frame are constant)."""
    a, b = model.frames[fid].placement, model.frames[k].placement
    if model.frames[k].parentJoint != model.frames[fid].parentJoint:  # a child joint's frame
        b = model.jointPlacements[model.frames[k].parentJoint] * b
    return (a.inverse() * b).translation


def plane_axes(robot: Robot) -> tuple[int, int] | None:
    """For a planar robot (every revolute joint's axis along one world axis n, every prismatic
    one perpendicular to it, at the neutral configuration), the two other world axes in x, y, z
    order; else None."""
    model, data = robot.model, robot.model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    normals = set()
    for j in range(1, model.njoints):
        J = np.asarray(pin.getJointJacobian(model, data, j, pin.ReferenceFrame.WORLD)).reshape(6, model.nv)
        for c in range(model.joints[j].idx_v, model.joints[j].idx_v + model.joints[j].nv):
            w, v = J[3:, c], J[:3, c]
            if np.linalg.norm(w) > 1e-9:
                axis = np.flatnonzero(np.abs(w) > 1e-9 * np.linalg.norm(w))
                if len(axis) != 1:
                    return None
                normals.add(int(axis[0]))
            else:
                normals.add(("prismatic", tuple(np.round(v, 12))))
    axes = {n for n in normals if isinstance(n, int)}
    if len(axes) != 1:
        return None
    n = axes.pop()
    for item in normals:
        if not isinstance(item, int) and abs(item[1][n]) > 1e-9:
            return None
    a, b = (i for i in range(3) if i != n)
    return a, b


def capsule_points(robot: Robot, capsules: Sequence[Capsule], q) -> list[tuple[ca.SX, ca.SX]]:
    """The capsules' end points in the world frame as CasADi expressions of q (3-vectors)."""
    p, R = robot.casadi.frame_placement(q)
    out = []
    for c in capsules:
        ends = []
        for k in range(2):
            f = c.frames[k]
            ends.append(p[:, f] + ca.mtimes(R[:, 3 * f : 3 * f + 3], ca.DM(c.offsets[k])))
        out.append((ends[0], ends[1]))
    return out


def capsule_points_numeric(robot: Robot, capsules: Sequence[Capsule], qs: np.ndarray) -> np.ndarray:
    """The capsules' end points in the world frame, (n_configurations, n_capsules, 2, 3) [m], at
    each row of ``qs`` (or one configuration), from Pinocchio's ``framesForwardKinematics``."""
    model, data = robot.model, robot.model.createData()
    qs = np.asarray(qs, dtype=float).reshape(-1, robot.nq)
    out = np.empty((len(qs), len(capsules), 2, 3))
    for n, q in enumerate(qs):
        pin.framesForwardKinematics(model, data, q)
        for i, c in enumerate(capsules):
            for k in range(2):
                M = data.oMf[c.frames[k]]
                out[n, i, k] = M.translation + M.rotation @ c.offsets[k]
    return out
