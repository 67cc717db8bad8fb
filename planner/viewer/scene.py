"""What a robot looks like, and where each part of it is along a trajectory: the geometry that the
animation (:mod:`planner.viewer.html`), the Foxglove scene of the MCAP file and the GIF/MP4
writers draw.

A link is drawn from its URDF ``<visual>`` elements where it has them (``box``, ``cylinder``,
``sphere``, ``capsule``, and ``mesh`` files in STL, OBJ or DAE that can be found: relative to the
URDF's directory, ``package://`` under a package directory, or ``file://``); a link with none, or
whose mesh cannot be found, is drawn as the capsules of :func:`planner.robots.collision.link_capsules`
(the same segments the obstacle constraints and the clearance check use), and a note says which
mesh was not found. Placements come from Pinocchio's numeric forward kinematics of the robot's
model (the planner's model, locked joints and flexible joints included).

Conventions: every placement is a 4x4 homogeneous transform in the world frame; a cylinder's and a
capsule's axis is its local z, centred on its origin (as in URDF).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..robot import Robot
from ..robots.collision import capsule_points_numeric, link_capsules

PALETTE = (
    (0.20, 0.45, 0.75),
    (0.85, 0.45, 0.15),
    (0.25, 0.62, 0.35),
    (0.70, 0.25, 0.55),
    (0.55, 0.55, 0.60),
    (0.80, 0.70, 0.20),
)
MESH_FORMATS = (".stl", ".obj", ".dae")


@dataclass(frozen=True)
class Visual:
    """One drawn part fixed in a link's frame (from the URDF's ``<visual>``)."""

    link: str
    frame: int
    """the link's body frame in the robot's model"""
    kind: str
    """'box' (size: x, y, z), 'cylinder' or 'capsule' (radius, length), 'sphere' (radius,), 'mesh'"""
    size: tuple[float, ...]
    origin: np.ndarray
    """(4, 4) placement in the link's frame"""
    color: tuple[float, float, float, float]
    mesh: Path | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Segment:
    """One capsule drawn between two points of the robot (a link without visuals)."""

    link: str
    radius: float
    color: tuple[float, float, float, float]


@dataclass(frozen=True)
class Obstacle3D:
    """An obstacle in the world frame: 'sphere' (size: radius), 'cuboid' (x, y, z), or 'prism'
    (a planar obstacle's polygon extruded along the robot's plane normal: ``vertices`` (k, 3)
    of its bottom face, ``height`` along ``normal``)."""

    name: str
    kind: str
    center: np.ndarray
    size: tuple[float, ...] = ()
    vertices: np.ndarray | None = None
    normal: np.ndarray | None = None
    height: float = 0.0

    def triangles(self) -> tuple[np.ndarray, np.ndarray]:
        """A prism's vertices (2k, 3) and triangles (faces, 3) for mesh viewers."""
        bottom = np.asarray(self.vertices, dtype=float)
        top = bottom + self.height * np.asarray(self.normal, dtype=float)
        k = len(bottom)
        faces = []
        for i in range(1, k - 1):
            faces += [(0, i + 1, i), (k, k + i, k + i + 1)]
        for i in range(k):
            j = (i + 1) % k
            faces += [(i, j, k + j), (i, k + j, k + i)]
        return np.vstack([bottom, top]), np.array(faces, dtype=np.int64)


@dataclass
class RobotScene:
    """A robot's drawn geometry: visuals fixed in link frames, capsules between frame points, and
    the problem's obstacles. Build it with :func:`robot_scene`."""

    robot: Robot
    visuals: list[Visual]
    capsules: list
    """:class:`planner.robots.collision.Capsule` of the links drawn as capsules"""
    segments: list[Segment]
    obstacles: list[Obstacle3D] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    skeleton: list = field(default_factory=list)
    """the capsules of the links drawn by meshes (for views that do not read mesh files: GIF/MP4)"""

    @property
    def links(self) -> list[str]:
        """The moving links that are drawn, in model order."""
        seen: list[str] = []
        for name in [v.link for v in self.visuals] + [s.link for s in self.segments]:
            if name not in seen:
                seen.append(name)
        return seen

    def link_frames(self) -> dict[str, int]:
        """Every link's body frame id (the fixed base included), by link name."""
        return {f.name: i for i, f in enumerate(self.robot.model.frames) if f.type == pin.FrameType.BODY}

    def frame_poses(self, qs: np.ndarray, frames: Sequence[int]) -> np.ndarray:
        """World placements (n, len(frames), 4, 4) of the given model frames at each row of ``qs``."""
        model = self.robot.model
        data = model.createData()
        qs = np.asarray(qs, dtype=float).reshape(-1, model.nq)
        out = np.empty((len(qs), len(frames), 4, 4))
        for n, q in enumerate(qs):
            pin.framesForwardKinematics(model, data, q)
            for i, f in enumerate(frames):
                out[n, i] = data.oMf[f].homogeneous
        return out

    def visual_poses(self, qs: np.ndarray) -> np.ndarray:
        """World placements (n, n_visuals, 4, 4) of every visual."""
        frames = [v.frame for v in self.visuals]
        poses = self.frame_poses(qs, frames)
        origins = np.array([v.origin for v in self.visuals]).reshape(-1, 4, 4)
        return np.einsum("nkij,kjl->nkil", poses, origins)

    def segment_ends(self, qs: np.ndarray) -> np.ndarray:
        """World end points (n, n_segments, 2, 3) of every capsule [m]."""
        qs = np.asarray(qs, dtype=float).reshape(-1, self.robot.nq)
        if not self.capsules:
            return np.zeros((len(qs), 0, 2, 3))
        return capsule_points_numeric(self.robot, self.capsules, qs)

    def skeleton_ends(self, qs: np.ndarray) -> np.ndarray:
        """World end points (n, n_skeleton, 2, 3) of the mesh links' capsules [m]."""
        qs = np.asarray(qs, dtype=float).reshape(-1, self.robot.nq)
        if not self.skeleton:
            return np.zeros((len(qs), 0, 2, 3))
        return capsule_points_numeric(self.robot, self.skeleton, qs)

    def reach(self) -> float:
        """A length scale of the robot [m]: the largest distance of a drawn point from the base at
        the neutral configuration (at least 0.1 m)."""
        q = pin.neutral(self.robot.model)
        points = [self.segment_ends(q).reshape(-1, 3)]
        if self.visuals:
            points.append(self.visual_poses(q)[0, :, :3, 3])
        return _farthest(np.vstack(points))


def _farthest(points: np.ndarray) -> float:
    """The largest distance [m] of the points (..., 3) from the origin, at least 0.1 m."""
    return max(0.1, float(np.max(np.linalg.norm(np.reshape(points, (-1, 3)), axis=1), initial=0.0)))


def quaternion_xyzw(R: np.ndarray) -> tuple[float, float, float, float]:
    """A rotation matrix's unit quaternion as (x, y, z, w) (three.js's and Foxglove's order), w >= 0."""
    x, y, z, w = pin.Quaternion(np.asarray(R, dtype=float)).normalized().coeffs()
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    return float(x), float(y), float(z), float(w)


def _origin(element: ET.Element | None) -> np.ndarray:
    M = np.eye(4)
    if element is None:
        return M
    xyz = [float(v) for v in element.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in element.get("rpy", "0 0 0").split()]
    M[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
    M[:3, 3] = xyz
    return M


def _materials(root: ET.Element) -> dict[str, tuple[float, ...]]:
    out = {}
    for m in root.findall("material"):
        color = m.find("color")
        if m.get("name") and color is not None and color.get("rgba"):
            out[m.get("name")] = tuple(float(v) for v in color.get("rgba").split())
    return out


def _find_mesh(filename: str, urdf_dir: Path | None, package_dirs: Sequence[Path]) -> Path | None:
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        for d in package_dirs:
            for candidate in (Path(d) / rest, Path(d) / rest.split("/", 1)[-1]):
                if candidate.is_file():
                    return candidate
        return None
    if filename.startswith("file://"):
        p = Path(filename[len("file://") :])
        return p if p.is_file() else None
    p = Path(filename)
    if not p.is_absolute() and urdf_dir is not None:
        p = urdf_dir / p
    return p if p.is_file() else None


def _urdf_visuals(
    robot: Robot, urdf_dir: Path | None, package_dirs: Sequence[Path]
) -> tuple[dict[str, list[Visual]], list[str]]:
    root = ET.fromstring(robot.urdf_xml)
    materials = _materials(root)
    frames = {f.name: i for i, f in enumerate(robot.model.frames) if f.type == pin.FrameType.BODY}
    out: dict[str, list[Visual]] = {}
    notes: list[str] = []
    for k, link in enumerate(root.iter("link")):
        name = link.get("name")
        if name not in frames:
            continue
        default = (*PALETTE[k % len(PALETTE)], 1.0)
        visuals: list[Visual] = []
        missing = False
        for vis in link.findall("visual"):
            geometry = vis.find("geometry")
            shape = None if geometry is None or len(geometry) == 0 else geometry[0]
            if shape is None:
                continue
            mat = vis.find("material")
            color = default
            if mat is not None:
                c = mat.find("color")
                if c is not None and c.get("rgba"):
                    color = tuple(float(v) for v in c.get("rgba").split())
                elif mat.get("name") in materials:
                    color = materials[mat.get("name")]
            origin = _origin(vis.find("origin"))
            tag = shape.tag
            args = dict(link=name, frame=frames[name], origin=origin, color=tuple(color))
            if tag == "box":
                size = tuple(float(v) for v in shape.get("size", "0 0 0").split())
                visuals.append(Visual(kind="box", size=size, **args))
            elif tag in ("cylinder", "capsule"):
                size = (float(shape.get("radius", 0)), float(shape.get("length", 0)))
                visuals.append(Visual(kind=tag, size=size, **args))
            elif tag == "sphere":
                visuals.append(Visual(kind="sphere", size=(float(shape.get("radius", 0)),), **args))
            elif tag == "mesh":
                filename = shape.get("filename", "")
                path = _find_mesh(filename, urdf_dir, package_dirs)
                if path is None or path.suffix.lower() not in MESH_FORMATS:
                    why = "not found" if path is None else f"format {path.suffix} not drawn"
                    notes.append(f"link '{name}': visual mesh '{filename}' {why}; drawn as capsules")
                    missing = True
                    continue
                scale = tuple(float(v) for v in shape.get("scale", "1 1 1").split())
                visuals.append(Visual(kind="mesh", size=(), mesh=path, scale=scale, **args))
        if missing:
            visuals = []
        if visuals:
            out[name] = visuals
    return out, notes


def _obstacles(problem, robot: Robot, thickness: float) -> list[Obstacle3D]:
    if problem is None or not problem.scene.obstacles:
        return []
    from ..robots.collision import plane_axes

    out: list[Obstacle3D] = []
    plane = plane_axes(robot)
    for i, o in enumerate(problem.scene.obstacles):
        name = problem.scene.obstacle_label(i)
        if o.type == "sphere":
            out.append(Obstacle3D(name, "sphere", np.asarray(o.center, float), (float(o.radius),)))
            continue
        if o.type == "cuboid":
            out.append(Obstacle3D(name, "cuboid", np.asarray(o.center, float), tuple(map(float, o.size))))
            continue
        a, b = plane if plane is not None else (0, 1)
        n = 3 - a - b
        if o.type == "circle":
            (ca_, cb), r = o.center, float(o.radius)
            poly = [
                (ca_ + r * math.cos(t), cb + r * math.sin(t)) for t in np.linspace(0, 2 * math.pi, 48, False)
            ]
        else:
            poly = o.polygon()
        vertices = np.zeros((len(poly), 3))
        vertices[:, a], vertices[:, b] = np.array(poly).T
        vertices[:, n] = -thickness / 2
        normal = np.zeros(3)
        normal[n] = 1.0
        center = vertices.mean(axis=0)
        center[n] = 0.0
        out.append(Obstacle3D(name, "prism", center, vertices=vertices, normal=normal, height=thickness))
    return out


def robot_scene(
    robot: Robot,
    problem=None,
    *,
    radius: float | None = None,
    urdf_dir: str | Path | None = None,
    package_dirs: Sequence[str | Path] = (),
) -> RobotScene:
    """The drawn geometry of ``robot`` (and of ``problem``'s obstacles, with its ``scene.links``
    capsule settings).

    Args:
        robot: the planner's robot.
        problem: a :class:`planner.problem.Problem` (optional): its obstacles, its links' capsule
            radii and segments.
        radius: the radius of capsules drawn for links without visuals [m] (default: the problem's
            ``scene.link_radius`` if it has obstacles, else 3 % of the robot's reach).
        urdf_dir: where relative mesh file names are looked up (default: the directory of the
            robot's URDF file, ``robot.source_dir``).
        package_dirs: where ``package://`` mesh file names are looked up, besides the URDF's
            directory and the five above it.
    """
    from ..robots.collision import LinkGeometry

    if urdf_dir is None:
        urdf_dir = robot.source_dir
    urdf_dir = Path(urdf_dir) if urdf_dir is not None else None
    dirs = [Path(d) for d in package_dirs]
    if urdf_dir is not None:
        dirs += [urdf_dir, *list(urdf_dir.parents)[:5]]
    visuals, notes = _urdf_visuals(robot, urdf_dir, dirs)
    links = {}
    if problem is not None:
        links = {n: LinkGeometry(g.radius, g.segment, g.collide) for n, g in problem.scene.links.items()}
    has_obstacles = problem is not None and bool(problem.scene.obstacles)
    r = radius if radius is not None else (float(problem.scene.link_radius) if has_obstacles else None)
    bare = _drop_bare_links(robot, links)
    if r is None:
        probe, _ = link_capsules(robot, 1.0, links)
        r = 0.03 * _farthest(capsule_points_numeric(robot, probe, pin.neutral(robot.model)))
    every, capsule_notes = link_capsules(robot, r, links)  # every moving link's, visuals or not
    capsules = [c for c in every if c.link not in visuals]
    meshed = {v.link for vs in visuals.values() for v in vs if v.kind == "mesh"}
    order = {name: k for k, name in enumerate([c.link for c in capsules])}
    segments = [Segment(c.link, c.radius, (*PALETTE[order[c.link] % len(PALETTE)], 1.0)) for c in capsules]
    drawn = [v for vs in visuals.values() for v in vs]
    scene = RobotScene(robot, drawn, capsules, segments, [], notes)
    scene.skeleton = [c for c in every if c.link in meshed]
    scene.notes += [n for n in bare + capsule_notes if not any(n.startswith(f"link '{v}'") for v in visuals)]
    scene.obstacles = _obstacles(problem, robot, thickness=4 * r)
    return scene


def _drop_bare_links(robot: Robot, links: dict) -> list[str]:
    """Give the links that :func:`link_capsules` finds bare (no visual, no collision element, no
    child joint or frame: an end link with no ``tip``) the segment from their origin to twice
    their centre of mass, with a note; a link with its mass at its origin (a carriage, a wheel)
    is drawn as a ball there, and a massless one is not drawn."""
    from ..robots.collision import LinkGeometry

    model = robot.model
    body = {f.name: f for f in model.frames if f.type == pin.FrameType.BODY}
    bare: list[str] = []
    link_capsules(robot, 1.0, links, bare=bare)
    notes = []
    for name in bare:
        frame = body[name]
        inertia = model.inertias[frame.parentJoint]
        com = frame.placement.inverse().act(inertia.lever)
        if np.linalg.norm(com) > 1e-9:
            links[name] = LinkGeometry(segment=[[0.0, 0.0, 0.0], list(2.0 * com)])
            notes.append(f"link '{name}': no geometry; drawn from its joint to twice its centre of mass")
        elif inertia.mass > 0:
            links[name] = LinkGeometry(segment=[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
            notes.append(f"link '{name}': no geometry and its mass at its origin; drawn as a ball there")
        else:
            links[name] = LinkGeometry(collide=False)
            notes.append(f"link '{name}': no geometry and no mass; not drawn")
    return notes
