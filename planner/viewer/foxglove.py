"""The robot in Foxglove: the MCAP file's ``/tf``, ``/scene`` and ``/actuator_torques`` topics, the
URDF as an attachment, and a layout that shows them.

Written by :func:`write_foxglove` next to the planner's own topics
(``Trajectory.to_mcap(..., extra=foxglove_topics(scene, trajectory))``), all JSON messages with
the JSON schemas of Foxglove's well-known types (:mod:`.foxglove_schemas`):

- ``/tf`` (``foxglove.FrameTransforms``): at every sample, one transform per link of the robot's
  model (:meth:`RobotScene.link_frames`), from its parent link in the kinematic tree (``world``
  for the root) to the link: the child's origin and orientation in the parent's frame, from
  Pinocchio's forward kinematics. A root link named ``world`` is the world frame itself.
- ``/scene`` (``foxglove.SceneUpdate``): one message at the first sample. One entity per drawn
  link, in the link's frame and locked to it, holding its URDF visuals (cubes, cylinders, spheres,
  capsules as a cylinder and two spheres, meshes as models with the file's bytes embedded) or its
  capsules; one entity per obstacle, in ``world``.
- ``/scene/moving`` (``foxglove.SceneUpdate``), only for a robot that needs it: a capsule whose
  end points move in its link's frame (an end on a prismatic child joint) is published at every
  sample, still in its link's frame, with the end points of that sample.
- ``/actuator_torques`` (``planner.ActuatorTorques``): per sample a flat object, a ``timestamp``
  and one number per actuated joint [N m], for the Plot panel (``/actuator_torques.joint2``).
- the attachment ``robot_description.urdf`` (``application/xml``): the robot's URDF text.

Capsules are attached to their link frames rather than drawn in ``world`` at each sample: a
capsule's first end is fixed in its link's frame and its second in a child frame, which for a
revolute child joint (or a fixed child frame) does not move in the link's frame either. So one
static entity per link is exact and follows the link between samples as Foxglove interpolates
``/tf``; only the capsules that do move in their link's frame are published per sample.

Times: the MCAP log time of a sample at t [s] is round(t 1e9) ns, and message time stamps are
the same instant as ``{"sec", "nsec"}``.
"""

from __future__ import annotations

import base64
import json
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from .._atomic import write_atomic
from .._mcap import stamp_ns
from ..errors import InputError
from .foxglove_schemas import PRIMITIVE_FIELDS, frame_transforms, scene_update
from .foxglove_schemas import time as time_schema
from .scene import RobotScene, quaternion_xyzw

TF_TOPIC = "/tf"
SCENE_TOPIC = "/scene"
MOVING_TOPIC = "/scene/moving"
TORQUE_TOPIC = "/actuator_torques"
WORLD = "world"
URDF_ATTACHMENT = "robot_description.urdf"
URDF_MEDIA_TYPE = "application/xml"
LAYOUT_FILE = "foxglove_layout.json"
OBSTACLE_COLOR = (0.54, 0.54, 0.54, 0.8)
MESH_MEDIA_TYPES = {".stl": "model/stl", ".obj": "model/obj", ".dae": "model/vnd.collada+xml"}
_MOVING_TOLERANCE = 1e-9
"""[m] (relative to the capsule's size, at least 1 m): a capsule end that moves more than this in
its link's frame over the samples is published per sample."""


@dataclass(frozen=True)
class Link:
    """One frame of ``/tf``: a link of the model and its parent link."""

    name: str
    frame: int
    """its body frame in the robot's model"""
    parent: str
    """the parent link's name, or ``world``"""
    parent_frame: int | None
    """the parent link's body frame (None: the world)"""


def _time(ns: int) -> dict[str, int]:
    if ns < 0:
        raise InputError(f"Foxglove messages: time stamps must not be negative (t = {ns * 1e-9} s)")
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _urdf_parents(urdf_xml: str) -> dict[str, str]:
    """child link -> parent link of the URDF's joints."""
    root = ET.fromstring(urdf_xml)
    out = {}
    for joint in root.findall("joint"):
        child, parent = joint.find("child"), joint.find("parent")
        if child is not None and parent is not None:
            out[child.get("link")] = parent.get("link")
    return out


def _model_parent(model: pin.Model, fid: int) -> int:
    """The body frame above frame fid through joint and fixed-joint frames (0: the universe)."""
    p, seen = model.frames[fid].parentFrame, {fid}
    while p != 0 and model.frames[p].type != pin.FrameType.BODY:
        if p in seen:
            raise InputError(
                f"Foxglove frames: the model's frame tree loops at frame '{model.frames[p].name}'"
            )
        seen.add(p)
        p = model.frames[p].parentFrame
    return p


def link_tree(scene: RobotScene) -> list[Link]:
    """The links of ``/tf`` in model order (parents first): every body frame of the model with its
    parent link, ``world`` for the root.

    The parent is the URDF's (the parent link of the joint whose child is the link, skipping links
    that are not in the model), since Pinocchio's reduced models (locked joints) can leave a frame
    that is its own parent; a body frame that is not a URDF link takes the model's parent frame.

    Raises:
        InputError: a link named ``world`` that is not the robot's fixed root at the origin.
    """
    model = scene.robot.model
    frames = scene.link_frames()
    urdf = _urdf_parents(scene.robot.urdf_xml)
    links: list[Link] = []
    for name, fid in frames.items():
        if name in urdf or model.frames[model.frames[fid].parentFrame].name == "universe":
            parent, seen = urdf.get(name), {name}
            while parent is not None and parent not in frames and parent not in seen:
                seen.add(parent)
                parent = urdf.get(parent)
            if parent is None or parent not in frames:
                links.append(Link(name, fid, WORLD, None))
            else:
                links.append(Link(name, fid, parent, frames[parent]))
        else:
            p = _model_parent(model, fid)
            links.append(Link(name, fid, model.frames[p].name, p) if p != 0 else Link(name, fid, WORLD, None))
    named_world = [k for k in links if k.name == WORLD]
    for k in named_world:
        frame = model.frames[k.frame]
        at_origin = np.allclose(frame.placement.homogeneous, np.eye(4), rtol=0.0, atol=1e-12)
        if k.parent_frame is not None or frame.parentJoint != 0 or not at_origin:
            raise InputError(
                f"Foxglove frames: the link named '{WORLD}' is not the robot's fixed root at the origin, "
                f"and '{WORLD}' is the fixed frame of the 3-D scene; rename the link"
            )
    world_frames = {k.frame for k in named_world}
    return [
        Link(k.name, k.frame, WORLD, None) if k.parent_frame in world_frames else k
        for k in links
        if k.name != WORLD
    ]


def _inverse(M: np.ndarray) -> np.ndarray:
    """Inverses of homogeneous transforms (..., 4, 4)."""
    R, p = M[..., :3, :3], M[..., :3, 3]
    out = np.zeros_like(M)
    Rt = np.swapaxes(R, -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, p)
    out[..., 3, 3] = 1.0
    return out


def relative_transforms(scene: RobotScene, links: Sequence[Link], qs: np.ndarray) -> np.ndarray:
    """Each link's placement in its parent link's frame (n, len(links), 4, 4) at each row of qs."""
    poses = scene.frame_poses(qs, [k.frame for k in links])
    index = {k.frame: i for i, k in enumerate(links)}
    out = poses.copy()
    for i, k in enumerate(links):
        if k.parent_frame is not None:
            out[:, i] = _inverse(poses[:, index[k.parent_frame]]) @ poses[:, i]
    return out


def _quaternion(R: np.ndarray) -> dict[str, float]:
    return dict(zip("xyzw", quaternion_xyzw(R), strict=True))


def _vector(p) -> dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def _pose(M: np.ndarray) -> dict:
    return {"position": _vector(M[:3, 3]), "orientation": _quaternion(M[:3, :3])}


def _color(rgba) -> dict[str, float]:
    r, g, b, a = (float(c) for c in rgba)
    return {"r": r, "g": g, "b": b, "a": a}


def _at(p) -> np.ndarray:
    M = np.eye(4)
    M[:3, 3] = p
    return M


def _sphere(M: np.ndarray, radius: float, rgba) -> dict:
    d = 2.0 * float(radius)
    return {"pose": _pose(M), "size": _vector((d, d, d)), "color": _color(rgba)}


def _cylinder(M: np.ndarray, radius: float, length: float, rgba) -> dict:
    d = 2.0 * float(radius)
    return {
        "pose": _pose(M),
        "size": _vector((d, d, float(length))),
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": _color(rgba),
    }


def _capsule(a: np.ndarray, b: np.ndarray, radius: float, rgba) -> dict[str, list]:
    """A capsule from a to b: a cylinder along its axis (Foxglove's cylinders are along their
    local z) and a sphere at each end; a zero-length one is a sphere."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.linalg.norm(d))
    if length <= 1e-12:
        return {"spheres": [_sphere(_at(a), radius, rgba)], "cylinders": []}
    M = _at(0.5 * (a + b))
    M[:3, :3] = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), d / length).matrix()
    return {
        "spheres": [_sphere(_at(a), radius, rgba), _sphere(_at(b), radius, rgba)],
        "cylinders": [_cylinder(M, radius, length, rgba)],
    }


def _entity(ns: int, frame_id: str, entity_id: str, *, locked: bool, metadata: dict[str, str], **primitives):
    entity = {
        "timestamp": _time(ns),
        "frame_id": frame_id,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": locked,
        "metadata": [{"key": k, "value": v} for k, v in metadata.items()],
    }
    for name in PRIMITIVE_FIELDS:
        entity[name] = list(primitives.get(name, []))
    return entity


def _visual_primitives(visual) -> dict[str, list]:
    M, rgba = np.asarray(visual.origin, float), visual.color
    if visual.kind == "box":
        return {"cubes": [{"pose": _pose(M), "size": _vector(visual.size), "color": _color(rgba)}]}
    if visual.kind == "sphere":
        return {"spheres": [_sphere(M, visual.size[0], rgba)]}
    if visual.kind == "cylinder":
        return {"cylinders": [_cylinder(M, visual.size[0], visual.size[1], rgba)]}
    if visual.kind == "capsule":
        half = 0.5 * visual.size[1] * M[:3, 2]
        return _capsule(M[:3, 3] - half, M[:3, 3] + half, visual.size[0], rgba)
    path = Path(visual.mesh)
    media_type = MESH_MEDIA_TYPES.get(path.suffix.lower())
    if media_type is None:
        raise InputError(f"Foxglove scene: link '{visual.link}': mesh format '{path.suffix}' is not drawn")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"Foxglove scene: link '{visual.link}': cannot read mesh '{path}' ({exc})") from None
    model = {
        "pose": _pose(M),
        "scale": _vector(visual.scale),
        "color": _color(rgba),
        # an STL or OBJ carries no colors of its own (an OBJ's .mtl is not embedded): the URDF's
        # material (or the palette) colors it; a COLLADA file keeps its own materials
        "override_color": media_type != MESH_MEDIA_TYPES[".dae"],
        "url": "",
        "media_type": media_type,
        "data": base64.b64encode(data).decode("ascii"),
    }
    return {"models": [model]}


def _obstacle_entity(ns: int, i: int, obstacle) -> dict:
    meta = {"obstacle": obstacle.name, "kind": obstacle.kind}
    if obstacle.kind == "sphere":
        prim = {"spheres": [_sphere(_at(obstacle.center), obstacle.size[0], OBSTACLE_COLOR)]}
    elif obstacle.kind == "cuboid":
        cube = {
            "pose": _pose(_at(obstacle.center)),
            "size": _vector(obstacle.size),
            "color": _color(OBSTACLE_COLOR),
        }
        prim = {"cubes": [cube]}
    else:
        vertices, faces = obstacle.triangles()
        triangles = {
            "pose": _pose(np.eye(4)),
            "points": [_vector(v) for v in vertices],
            "color": _color(OBSTACLE_COLOR),
            "colors": [],
            "indices": [int(k) for k in faces.ravel()],
        }
        prim = {"triangles": [triangles]}
    return _entity(ns, WORLD, f"obstacle/{i}", locked=False, metadata=meta, **prim)


def capsule_ends_in_links(scene: RobotScene, qs: np.ndarray) -> np.ndarray:
    """Every capsule's end points in its link's frame (n, n_capsules, 2, 3) [m] at each row of qs."""
    qs = np.asarray(qs, dtype=float).reshape(-1, scene.robot.nq)
    if not scene.capsules:
        return np.zeros((len(qs), 0, 2, 3))
    world = scene.segment_ends(qs)
    frames = scene.link_frames()
    poses = scene.frame_poses(qs, [frames[c.link] for c in scene.capsules])
    R, o = poses[:, :, :3, :3], poses[:, :, :3, 3]
    return np.einsum("ncji,nckj->ncki", R, world - o[:, :, None, :])


def _merge(parts: Sequence[dict[str, list]]) -> dict[str, list]:
    out: dict[str, list] = {}
    for part in parts:
        for name, items in part.items():
            out.setdefault(name, []).extend(items)
    return out


def scene_messages(scene: RobotScene, stamps: Sequence[int], qs: np.ndarray) -> tuple[dict, list[dict]]:
    """The ``/scene`` message (at the first stamp) and the ``/scene/moving`` messages (one per
    stamp, none if no capsule moves in its link's frame)."""
    qs = np.asarray(qs, dtype=float).reshape(-1, scene.robot.nq)
    t0 = stamps[0]
    ends = capsule_ends_in_links(scene, qs)
    size = np.max(np.abs(ends), axis=(0, 2, 3), initial=0.0) if ends.size else np.zeros(0)
    drift = np.max(np.abs(ends - ends[:1]), axis=(0, 2, 3), initial=0.0) if ends.size else np.zeros(0)
    moving = [bool(d > _MOVING_TOLERANCE * max(1.0, s)) for d, s in zip(drift, size, strict=True)]
    parts: dict[str, list[dict[str, list]]] = {}
    for v in scene.visuals:
        parts.setdefault(v.link, []).append(_visual_primitives(v))
    for c, (capsule, seg) in enumerate(zip(scene.capsules, scene.segments, strict=True)):
        if not moving[c]:
            parts.setdefault(capsule.link, []).append(_capsule(*ends[0, c], seg.radius, seg.color))
    entities = [
        _entity(t0, link, f"link/{link}", locked=True, metadata={"link": link}, **_merge(items))
        for link, items in parts.items()
    ]
    entities += [_obstacle_entity(t0, i, o) for i, o in enumerate(scene.obstacles)]
    static = {"deletions": [], "entities": entities}
    movers = [c for c in range(len(scene.capsules)) if moving[c]]
    updates = []
    if movers:
        for n, ns in enumerate(stamps):
            by_link: dict[str, list[dict[str, list]]] = {}
            for c in movers:
                seg = scene.segments[c]
                by_link.setdefault(scene.capsules[c].link, []).append(
                    _capsule(*ends[n, c], seg.radius, seg.color)
                )
            entities = [
                _entity(ns, link, f"moving/{link}", locked=True, metadata={"link": link}, **_merge(items))
                for link, items in by_link.items()
            ]
            updates.append({"deletions": [], "entities": entities})
    return static, updates


def torque_schema(actuated: Sequence[str]) -> dict:
    """The JSON schema of ``/actuator_torques``: a time stamp and one number per actuated joint."""
    properties = {"timestamp": time_schema()}
    properties.update({name: {"type": "number", "description": f"u of {name} [N m]"} for name in actuated})
    return {"title": "planner.ActuatorTorques", "type": "object", "properties": properties}


def write_foxglove(writer, scene: RobotScene, trajectory, samples) -> None:
    """Add the Foxglove topics and the URDF attachment to an MCAP ``writer`` (started, not
    finished) for the trajectory's ``samples`` (:class:`planner.trajectory.Samples`).

    Raises:
        InputError: the scene's robot is not the trajectory's (joint names), an actuated joint is
            named ``timestamp``, or a time is negative.
    """
    robot = scene.robot
    if list(robot.joint_names) != list(trajectory.joint_names) or robot.nq != trajectory.nv:
        raise InputError(
            f"Foxglove scene: the robot '{robot.name}' has joints {list(robot.joint_names)}, the "
            f"trajectory {list(trajectory.joint_names)}"
        )
    if "timestamp" in trajectory.actuated:
        raise InputError(
            "Foxglove torques: an actuated joint named 'timestamp' clashes with the time stamp field"
        )
    stamps = [stamp_ns(t) for t in samples.t]
    times = [_time(ns) for ns in stamps]
    links = link_tree(scene)
    relative = relative_transforms(scene, links, samples.q)
    static, moving = scene_messages(scene, stamps, samples.q)

    def schema(name: str, body: dict) -> int:
        return writer.register_schema(name, "jsonschema", json.dumps(body).encode())

    transforms_schema = schema("foxglove.FrameTransforms", frame_transforms())
    update_schema = schema("foxglove.SceneUpdate", scene_update())
    torques_schema = schema("planner.ActuatorTorques", torque_schema(trajectory.actuated))
    tf = writer.register_channel(TF_TOPIC, "json", transforms_schema)
    sc = writer.register_channel(SCENE_TOPIC, "json", update_schema)
    mv = writer.register_channel(MOVING_TOPIC, "json", update_schema) if moving else None
    tq = writer.register_channel(TORQUE_TOPIC, "json", torques_schema)

    def add(channel_id: int, i: int, message: dict) -> None:
        ns = stamps[i]
        writer.add_message(
            channel_id, log_time=ns, publish_time=ns, sequence=i, data=json.dumps(message).encode()
        )

    for i in range(len(stamps)):
        transforms = [
            {
                "timestamp": times[i],
                "parent_frame_id": link.parent,
                "child_frame_id": link.name,
                "translation": _vector(relative[i, k, :3, 3]),
                "rotation": _quaternion(relative[i, k, :3, :3]),
            }
            for k, link in enumerate(links)
        ]
        add(tf, i, {"transforms": transforms})
        if i == 0:
            add(sc, 0, static)
        if mv is not None:
            add(mv, i, moving[i])
        torques = {"timestamp": times[i]}
        torques.update({name: float(u) for name, u in zip(trajectory.actuated, samples.u[i], strict=True)})
        add(tq, i, torques)
    writer.add_attachment(
        create_time=stamps[0],
        log_time=stamps[0],
        name=URDF_ATTACHMENT,
        media_type=URDF_MEDIA_TYPE,
        data=robot.urdf_xml.encode(),
    )


# ---------------------------------------------------------------- layout
def foxglove_topics(scene: RobotScene, trajectory):
    """The ``extra`` of :meth:`planner.trajectory.Trajectory.to_mcap` that writes this module's
    topics and attachment for ``trajectory`` drawn with ``scene``."""

    def extra(writer, samples) -> None:
        write_foxglove(writer, scene, trajectory, samples)

    return extra


def layout_path() -> Path:
    """The shipped Foxglove layout (``foxglove_layout.json``): a 3-D panel following ``world``
    with ``/scene`` and ``/scene/moving``, and a Plot panel of ``/actuator_torques`` (its series
    are Spong's Acrobot's; :func:`foxglove_layout` gives them for any robot). Import it in
    Foxglove with Layouts > Import from file."""
    return Path(str(resources.files(__package__).joinpath(LAYOUT_FILE)))


def foxglove_layout(actuated: Sequence[str]) -> dict:
    """The shipped layout with one Plot series ``/actuator_torques.<joint>`` per actuated joint."""
    layout = json.loads(layout_path().read_text())
    for key, config in layout["configById"].items():
        if key.startswith("Plot!"):
            template = config["paths"][0]
            config["paths"] = [
                {**template, "value": f"{TORQUE_TOPIC}.{name}", "label": f"u {name} [N m]"}
                for name in actuated
            ]
    return layout


def write_layout(path: str | Path, actuated: Sequence[str]) -> Path:
    """Write :func:`foxglove_layout` for these actuated joints to ``path``, atomically."""
    return write_atomic(Path(path), json.dumps(foxglove_layout(actuated), indent=2) + "\n")
