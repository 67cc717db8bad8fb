"""The MCAP file for Foxglove (issue 17, item 3): frame transforms, scene entities, plottable
torques, the URDF attachment and the layout, written next to the planner's own topics.

Claims checked, each against a reference that does not share the writer's code: the kinematic
tree of ``/tf`` is the URDF's (parsed here with ElementTree), the transforms composed from
``world`` equal Pinocchio's ``data.oMf`` (computed here), the drawn capsules' ends equal
``capsule_points_numeric``, the torques equal ``Trajectory.u``; and a damaged frame tree (a
perturbed quaternion, a wrong parent) fails the same composition check.
"""

from __future__ import annotations

import base64
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from mcap.reader import make_reader

from planner import robots
from planner.errors import InputError
from planner.problem import Problem
from planner.robot import Robot
from planner.robots.collision import capsule_points_numeric
from planner.tasks.robot_from_problem import load_robot
from planner.trajectory import Trajectory
from planner.viewer import robot_scene
from planner.viewer.foxglove import foxglove_layout, foxglove_topics, layout_path, write_layout

ROOT = Path(__file__).resolve().parents[1]
N = 41
"""samples of the test trajectories"""


def smooth_trajectory(robot, T: float = 2.0, n: int = N) -> tuple[Trajectory, np.ndarray]:
    """Sines through every joint (distinct frequencies, offsets), u a sine per actuated joint,
    sampled at n times (the samples are the file's times)."""
    t = np.linspace(0.0, T, n)
    k = np.arange(1, robot.nq + 1)
    w, c = 0.7 + 0.45 * k, 0.3 * k
    q = c + np.sin(np.outer(t, w))
    v = w * np.cos(np.outer(t, w))
    a = -(w**2) * np.sin(np.outer(t, w))
    u = np.column_stack([np.sin((2.0 + j) * t) * (1.5 + j) for j in range(robot.nu)])
    return Trajectory.of_robot(robot, t, q, v, a, u), t


def read(path: Path) -> dict:
    """Everything in the file: schema name and encodings by topic, decoded messages (with log
    times) by topic, attachments."""
    out: dict = {"schema": {}, "messages": {}, "log_time": {}}
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            out["schema"][channel.topic] = (schema.name, schema.encoding, channel.message_encoding)
            out.setdefault("schema_body", {})[channel.topic] = json.loads(schema.data)
        for _s, channel, message in reader.iter_messages():
            out["messages"].setdefault(channel.topic, []).append(json.loads(message.data))
            out["log_time"].setdefault(channel.topic, []).append(message.log_time)
        out["attachments"] = list(reader.iter_attachments())
    return out


def written(robot, tmp_path: Path, problem=None, name="t.mcap", **scene_options) -> tuple:
    """(trajectory, times, scene, path, file contents) of a smooth trajectory's MCAP with its scene."""
    traj, t = smooth_trajectory(robot)
    scene = robot_scene(robot, problem, **scene_options)
    path = traj.to_mcap(tmp_path / name, t, extra=foxglove_topics(scene, traj))
    return traj, t, scene, path, read(path)


def homogeneous(transform: dict) -> np.ndarray:
    p, r = transform["translation"], transform["rotation"]
    M = np.eye(4)
    M[:3, :3] = pin.Quaternion(r["w"], r["x"], r["y"], r["z"]).matrix()  # not normalized: as written
    M[:3, 3] = [p["x"], p["y"], p["z"]]
    return M


def compose(transforms: list[dict], child: str) -> np.ndarray:
    """The placement of frame ``child`` in ``world``: the product of the transforms on its path."""
    by_child = {tr["child_frame_id"]: tr for tr in transforms}
    M, frame, seen = np.eye(4), child, set()
    while frame != "world":
        assert frame not in seen, f"cycle through {frame}"
        seen.add(frame)
        tr = by_child[frame]
        M = homogeneous(tr) @ M
        frame = tr["parent_frame_id"]
    return M


def composition_error(transforms: list[dict], robot, q: np.ndarray) -> float:
    """max over the links of |compose(world -> link) - data.oMf[link]| (entries of the 4x4)."""
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    err = 0.0
    for i, f in enumerate(model.frames):
        if f.type == pin.FrameType.BODY and f.name != "world":
            err = max(err, float(np.max(np.abs(compose(transforms, f.name) - data.oMf[i].homogeneous))))
    return err


def urdf_parents(urdf_xml: str) -> dict[str, str]:
    """child link -> parent link of the URDF's joints; the roots' parent is 'world'."""
    root = ET.fromstring(urdf_xml)
    parents = {j.find("child").get("link"): j.find("parent").get("link") for j in root.findall("joint")}
    for link in root.findall("link"):
        parents.setdefault(link.get("name"), "world")
    return parents


@pytest.fixture(scope="module")
def acrobot(tmp_path_factory):
    robot = robots.load("spong_acrobot")
    return (robot, *written(robot, tmp_path_factory.mktemp("acrobot")))


def test_schemas_topics_and_counts(acrobot):
    """Claim: the Foxglove topics carry Foxglove's schema names (JSON schema, JSON messages)
    next to the unchanged planner topics; one /tf message per sample with one transform per link
    of the model, one /scene message, one /actuator_torques message per sample, log times
    round(t 1e9) ns and message stamps the same instant (exact integers)."""
    robot, traj, t, scene, path, f = acrobot
    assert f["schema"] == {
        "/joint_states": ("planner.JointState", "jsonschema", "json"),
        "/torques": ("planner.JointTorques", "jsonschema", "json"),
        "/tf": ("foxglove.FrameTransforms", "jsonschema", "json"),
        "/scene": ("foxglove.SceneUpdate", "jsonschema", "json"),
        "/actuator_torques": ("planner.ActuatorTorques", "jsonschema", "json"),
    }
    counts = {topic: len(m) for topic, m in f["messages"].items()}
    assert counts == {"/joint_states": N, "/torques": N, "/tf": N, "/scene": 1, "/actuator_torques": N}
    stamps = [int(round(x * 1e9)) for x in t]
    links = set(scene.link_frames())
    assert links == {"base", "link1", "link2", "tip"}
    for k, message in enumerate(f["messages"]["/tf"]):
        assert f["log_time"]["/tf"][k] == stamps[k]
        assert {tr["child_frame_id"] for tr in message["transforms"]} == links
        assert len(message["transforms"]) == len(links)
        for tr in message["transforms"]:
            assert tr["timestamp"]["sec"] * 10**9 + tr["timestamp"]["nsec"] == stamps[k]
    assert f["log_time"]["/scene"] == [stamps[0]]
    back = Trajectory.from_mcap(path)  # the planner's reader skips the Foxglove topics
    np.testing.assert_allclose(back.q(t), traj.q(t), rtol=0, atol=1e-14)
    np.testing.assert_allclose(back.u(t), traj.u(t), rtol=0, atol=1e-14)


def test_tf_tree_is_the_urdf_tree(acrobot):
    """Claim: every transform's parent is the child link's parent in the URDF's joints (the
    root's is 'world'), at every sample."""
    robot, _traj, _t, _scene, _path, f = acrobot
    parents = urdf_parents(robot.urdf_xml)
    for message in f["messages"]["/tf"]:
        assert {tr["child_frame_id"]: tr["parent_frame_id"] for tr in message["transforms"]} == parents


def test_tf_composes_to_pinocchio_placements(acrobot):
    """Claim: at every sample, the /tf chain from world to each link (the last one included)
    equals Pinocchio's data.oMf of its frame at the trajectory's q, to 1e-12; a transform with a
    perturbed quaternion (1e-6) or a wrong parent fails that check (error > 1e-7)."""
    robot, traj, t, _scene, _path, f = acrobot
    q = traj.q(t)
    for k, message in enumerate(f["messages"]["/tf"]):
        assert composition_error(message["transforms"], robot, q[k]) <= 1e-12
    k = N // 2
    damaged = json.loads(json.dumps(f["messages"]["/tf"][k]["transforms"]))
    link1 = next(tr for tr in damaged if tr["child_frame_id"] == "link1")
    link1["rotation"]["x"] += 1e-6
    assert composition_error(damaged, robot, q[k]) > 1e-7
    wrong = json.loads(json.dumps(f["messages"]["/tf"][k]["transforms"]))
    next(tr for tr in wrong if tr["child_frame_id"] == "link2")["parent_frame_id"] = "base"
    assert composition_error(wrong, robot, q[k]) > 1e-7


def _robot(name: str):
    if name == "book_utgr_locked":
        return robots.load("book_utgr").locked("joint2", 0.4)
    if name == "flexible":
        return load_robot(Problem.from_yaml(ROOT / "problems" / "flexible_joint_swing_up.yaml"))
    return robots.load(name)


@pytest.mark.parametrize("name", ["seed001_ppr", "book_utgr_locked", "flexible"])
def test_tf_of_prismatic_locked_and_flexible_robots(name, tmp_path):
    """Claim: the composition check (1e-12) and the URDF tree hold for a robot with prismatic
    joints, for one with a locked joint (Pinocchio's reduced model, where the locked joint's
    frame is its own parent frame) and for a flexible-joint robot (its rotor links)."""
    robot = _robot(name)
    traj, t, scene, _path, f = written(robot, tmp_path)
    parents = urdf_parents(robot.urdf_xml)
    q = traj.q(t)
    for k, message in enumerate(f["messages"]["/tf"]):
        assert len(message["transforms"]) == len(scene.link_frames())
        assert composition_error(message["transforms"], robot, q[k]) <= 1e-12
        assert all(parents[tr["child_frame_id"]] == tr["parent_frame_id"] for tr in message["transforms"])


def test_a_root_link_named_world_is_the_world_frame(tmp_path):
    """Claim: a URDF whose root link is 'world' gets no transform for it (it is the fixed frame);
    its child's parent is 'world' and the composition check holds (1e-12)."""
    urdf = f"""<robot name="w">
  <link name="world"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.1 0 0.5" rpy="0 0 0.3"/></joint>
  <link name="base"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/><axis xyz="0 1 0"/>
    <limit effort="5" velocity="10" lower="-3" upper="3"/></joint>
  <link name="link1">{_INERTIA}</link>
  <joint name="tip_joint" type="fixed"><parent link="link1"/><child link="tip"/>
    <origin xyz="0 0 0.7"/></joint>
  <link name="tip"/>
</robot>"""
    robot = Robot.from_urdf(urdf, actuated=["joint1"])
    traj, t, _scene, _path, f = written(robot, tmp_path)
    q = traj.q(t)
    for k, message in enumerate(f["messages"]["/tf"]):
        parents = {tr["child_frame_id"]: tr["parent_frame_id"] for tr in message["transforms"]}
        assert parents == {"base": "world", "link1": "base", "tip": "link1"}
        assert composition_error(message["transforms"], robot, q[k]) <= 1e-12


def test_torques_are_plottable_and_equal_u(acrobot):
    """Claim: /actuator_torques holds per sample a 'timestamp' and one number per actuated joint
    (its schema says so), equal to Trajectory.u at the sample to 1e-12."""
    robot, traj, t, _scene, _path, f = acrobot
    schema = f["schema_body"]["/actuator_torques"]
    assert set(schema["properties"]) == {"timestamp", *robot.actuated}
    u = traj.u(t)
    messages = f["messages"]["/actuator_torques"]
    for k, m in enumerate(messages):
        assert set(m) == {"timestamp", *robot.actuated}
        assert m["timestamp"]["sec"] * 10**9 + m["timestamp"]["nsec"] == int(round(t[k] * 1e9))
        for j, name in enumerate(robot.actuated):
            assert abs(m[name] - u[k, j]) <= 1e-12
    assert max(abs(m["joint2"]) for m in messages) > 0.5  # not a zero signal


def test_urdf_attachment(acrobot):
    """Claim: the file has one attachment, robot_description.urdf (application/xml), whose text
    is the robot's URDF exactly."""
    robot, *_, f = acrobot
    (attachment,) = f["attachments"]
    assert attachment.name == "robot_description.urdf"
    assert attachment.media_type == "application/xml"
    assert attachment.data.decode() == robot.urdf_xml


def _entities(f, topic: str = "/scene", k: int = 0) -> dict[str, dict]:
    return {e["id"]: e for e in f["messages"][topic][k]["entities"]}


def _pose(p: dict) -> np.ndarray:
    M = np.eye(4)
    o = p["orientation"]
    M[:3, :3] = pin.Quaternion(o["w"], o["x"], o["y"], o["z"]).matrix()
    M[:3, 3] = [p["position"][c] for c in "xyz"]
    return M


def _capsule_ends(entity: dict, link_pose: np.ndarray) -> list[np.ndarray]:
    """World end points of the entity's capsules: each cylinder's axis ends (its pose's z axis,
    half its length either side of its centre), mapped through the link's world placement; each
    checked against the entity's end spheres."""
    out = []
    spheres = [_pose(s["pose"])[:3, 3] for s in entity["spheres"]]
    for c in entity["cylinders"]:
        M = _pose(c["pose"])
        half = 0.5 * c["size"]["z"] * M[:3, 2]
        a, b = M[:3, 3] - half, M[:3, 3] + half
        assert min(np.linalg.norm(s - a) for s in spheres) <= 1e-12
        assert min(np.linalg.norm(s - b) for s in spheres) <= 1e-12
        out.append(np.array([link_pose[:3, :3] @ p + link_pose[:3, 3] for p in (a, b)]))
    return out


def test_capsules_are_attached_to_their_links(acrobot):
    """Claim: a link drawn as capsules is one entity in its link's frame, locked to it, and at
    every sample its capsule ends placed by the /tf chain equal capsule_points_numeric (1e-12):
    attaching them to the link frame is exact for this revolute chain; the cylinders' diameter is
    twice the capsule radius; there is no /scene/moving topic."""
    robot, traj, t, scene, _path, f = acrobot
    entities = _entities(f)
    assert set(entities) == {"link/link1", "link/link2"}
    ends = capsule_points_numeric(robot, scene.capsules, traj.q(t))
    for c, capsule in enumerate(scene.capsules):
        entity = entities[f"link/{capsule.link}"]
        assert entity["frame_id"] == capsule.link and entity["frame_locked"] is True
        assert entity["lifetime"] == {"sec": 0, "nsec": 0}
        (cylinder,) = entity["cylinders"]
        assert cylinder["size"]["x"] == pytest.approx(2 * capsule.radius, abs=1e-15)
        for k in range(N):
            pose = compose(f["messages"]["/tf"][k]["transforms"], capsule.link)
            (drawn,) = _capsule_ends(entity, pose)
            assert np.max(np.abs(drawn - ends[k, c])) <= 1e-12
    assert "/scene/moving" not in f["messages"]


def test_a_capsule_that_moves_in_its_link_is_published_per_sample(tmp_path):
    """Claim: a capsule ending on a prismatic child joint (it stretches in its link's frame) is
    published at every sample on /scene/moving, in its link's frame, and its ends placed by /tf
    equal capsule_points_numeric at each sample (1e-12); the static capsule stays in /scene."""
    urdf = f"""<robot name="telescope">
  <link name="base"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/><axis xyz="0 1 0"/>
    <limit effort="5" velocity="10" lower="-3" upper="3"/></joint>
  <link name="link1">{_INERTIA}</link>
  <joint name="joint2" type="prismatic"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit effort="5" velocity="10" lower="-0.3" upper="0.3"/></joint>
  <link name="link2">{_INERTIA}</link>
  <joint name="tip_joint" type="fixed"><parent link="link2"/><child link="tip"/>
    <origin xyz="0 0 0.4"/></joint>
  <link name="tip"/>
</robot>"""
    robot = Robot.from_urdf(urdf, actuated=["joint1", "joint2"])
    traj, t, scene, _path, f = written(robot, tmp_path)
    assert len(f["messages"]["/scene/moving"]) == N
    assert f["schema"]["/scene/moving"] == ("foxglove.SceneUpdate", "jsonschema", "json")
    assert set(_entities(f)) == {"link/link2"}
    ends = capsule_points_numeric(robot, scene.capsules, traj.q(t))
    index = {c.link: i for i, c in enumerate(scene.capsules)}
    stretch = []
    for k in range(N):
        transforms = f["messages"]["/tf"][k]["transforms"]
        moving = _entities(f, "/scene/moving", k)
        assert set(moving) == {"moving/link1"}
        entity = moving["moving/link1"]
        assert entity["frame_id"] == "link1" and entity["frame_locked"] is True
        (drawn,) = _capsule_ends(entity, compose(transforms, "link1"))
        assert np.max(np.abs(drawn - ends[k, index["link1"]])) <= 1e-12
        (fixed,) = _capsule_ends(_entities(f)["link/link2"], compose(transforms, "link2"))
        assert np.max(np.abs(fixed - ends[k, index["link2"]])) <= 1e-12
        stretch.append(entity["cylinders"][0]["size"]["z"])
    assert np.ptp(stretch) > 0.1  # it does move


_INERTIA = (
    '<inertial><origin xyz="0 0 0.3"/><mass value="1"/>'
    '<inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/></inertial>'
)
_STL = """solid part
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.1 0 0
vertex 0 0.1 0
endloop
endfacet
endsolid part
"""


def test_urdf_visuals_become_primitives(tmp_path):
    """Claim: a link's URDF <visual> box is a CubePrimitive of that size at its origin (xyz, rpy)
    in the link's frame (1e-15), a sphere a SpherePrimitive of twice its radius, a cylinder a
    CylinderPrimitive (diameter, length), and an STL mesh a ModelPrimitive whose embedded bytes
    are the file's (model/stl, the URDF scale); all in one entity locked to the link."""
    (tmp_path / "part.stl").write_text(_STL)
    urdf = f"""<robot name="shapes">
  <link name="base"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/><axis xyz="0 1 0"/>
    <limit effort="5" velocity="10" lower="-3" upper="3"/></joint>
  <link name="link1">{_INERTIA}
    <visual><origin xyz="0 0 0.3" rpy="0.1 0.2 0.3"/><geometry><box size="0.05 0.06 0.6"/></geometry>
      <material name="red"><color rgba="0.9 0.1 0.1 1"/></material></visual>
    <visual><origin xyz="0 0 0.6"/><geometry><sphere radius="0.04"/></geometry></visual>
    <visual><origin xyz="0.1 0 0"/><geometry><cylinder radius="0.02" length="0.3"/></geometry></visual>
    <visual><origin xyz="0 0.1 0"/><geometry><mesh filename="part.stl" scale="2 2 2"/></geometry></visual>
  </link>
  <joint name="tip_joint" type="fixed"><parent link="link1"/><child link="tip"/>
    <origin xyz="0 0 0.6"/></joint>
  <link name="tip"/>
</robot>"""
    (tmp_path / "shapes.urdf").write_text(urdf)
    robot = Robot.from_urdf(tmp_path / "shapes.urdf", actuated=["joint1"])
    _traj, _t, scene, _path, f = written(robot, tmp_path, urdf_dir=tmp_path)
    assert [v.kind for v in scene.visuals] == ["box", "sphere", "cylinder", "mesh"]
    entity = _entities(f)["link/link1"]
    assert entity["frame_id"] == "link1" and entity["frame_locked"] is True
    (cube,) = entity["cubes"]
    assert [cube["size"][c] for c in "xyz"] == [0.05, 0.06, 0.6]
    expected = np.eye(4)
    expected[:3, :3] = pin.rpy.rpyToMatrix(0.1, 0.2, 0.3)
    expected[:3, 3] = [0, 0, 0.3]
    assert np.max(np.abs(_pose(cube["pose"]) - expected)) <= 1e-15
    assert cube["color"] == {"r": 0.9, "g": 0.1, "b": 0.1, "a": 1.0}
    (sphere,) = entity["spheres"]
    assert [sphere["size"][c] for c in "xyz"] == [0.08, 0.08, 0.08]
    assert [sphere["pose"]["position"][c] for c in "xyz"] == [0.0, 0.0, 0.6]
    (cylinder,) = entity["cylinders"]
    assert [cylinder["size"][c] for c in "xyz"] == [0.04, 0.04, 0.3]
    (model,) = entity["models"]
    assert model["media_type"] == "model/stl" and model["url"] == ""
    assert base64.b64decode(model["data"]) == (tmp_path / "part.stl").read_bytes()
    assert [model["scale"][c] for c in "xyz"] == [2.0, 2.0, 2.0]
    assert [model["pose"]["position"][c] for c in "xyz"] == [0.0, 0.1, 0.0]


OBSTACLES = (
    "\nscene:\n  obstacles:\n"
    "    - {type: circle, name: disc, center: [1.5, 1.0], radius: 0.2}\n"
    "    - {type: box, name: slab, center: [-1.5, 1.0], size: [0.4, 0.2], angle: 0.3}\n"
)
OBSTACLES_3D = (
    "\nscene:\n  obstacles:\n"
    "    - {type: sphere, name: ball, center: [1.5, 0.0, 1.0], radius: 0.2}\n"
    "    - {type: cuboid, name: crate, center: [-1.5, 0.0, 1.0], size: [0.4, 0.3, 0.2]}\n"
)


@pytest.mark.parametrize("obstacles", [OBSTACLES, OBSTACLES_3D], ids=["planar", "3d"])
def test_obstacles_appear_in_world(obstacles, tmp_path):
    """Claim: a problem's obstacles are entities in 'world': a sphere a SpherePrimitive (size
    twice its radius, at its centre), a cuboid a CubePrimitive (its sides), a planar circle or
    box a TriangleListPrimitive whose points are the prism's vertices and indices its triangles
    (exactly as the scene's Obstacle3D gives them); the links are still drawn."""
    base = (ROOT / "problems" / "spong_acrobot_min_time.yaml").read_text()
    problem = Problem.from_text(base + obstacles, ROOT / "problems" / "scene.yaml")
    robot = load_robot(problem)
    _traj, _t, scene, _path, f = written(robot, tmp_path, problem)
    entities = _entities(f)
    assert {"link/link1", "link/link2"} <= set(entities)
    assert len(scene.obstacles) == 2
    for i, ob in enumerate(scene.obstacles):
        e = entities[f"obstacle/{i}"]
        assert e["frame_id"] == "world"
        assert {m["key"]: m["value"] for m in e["metadata"]}["obstacle"] == ob.name
        if ob.kind == "sphere":
            (s,) = e["spheres"]
            assert [s["size"][c] for c in "xyz"] == [2 * ob.size[0]] * 3
            assert [s["pose"]["position"][c] for c in "xyz"] == list(ob.center)
        elif ob.kind == "cuboid":
            (c_,) = e["cubes"]
            assert [c_["size"][c] for c in "xyz"] == list(ob.size)
            assert [c_["pose"]["position"][c] for c in "xyz"] == list(ob.center)
        else:
            (tri,) = e["triangles"]
            vertices, faces = ob.triangles()
            assert np.array([[p[c] for c in "xyz"] for p in tri["points"]]).tolist() == vertices.tolist()
            assert tri["indices"] == faces.ravel().tolist()
            assert len(tri["indices"]) % 3 == 0
    kinds = sorted(o.kind for o in scene.obstacles)
    assert kinds == (["prism", "prism"] if obstacles == OBSTACLES else ["cuboid", "sphere"])


def test_messages_match_their_schemas(acrobot, tmp_path):
    """Claim: every message of the Foxglove topics validates against the JSON schema its channel
    registered (the jsonschema package's validator), meshes and obstacles included."""
    jsonschema = pytest.importorskip("jsonschema")
    base = (ROOT / "problems" / "spong_acrobot_min_time.yaml").read_text()
    problem = Problem.from_text(base + OBSTACLES, ROOT / "problems" / "scene.yaml")
    files = [acrobot[-1], written(load_robot(problem), tmp_path, problem)[-1]]
    for f in files:
        for topic in ("/tf", "/scene", "/actuator_torques"):
            validator = jsonschema.Draft202012Validator(f["schema_body"][topic])
            for message in f["messages"][topic]:
                validator.validate(message)


def test_without_a_scene_the_file_is_unchanged(tmp_path):
    """Claim: with no scene, the file has only /joint_states and /torques and no attachment."""
    traj, t = smooth_trajectory(robots.load("spong_acrobot"))
    f = read(traj.to_mcap(tmp_path / "plain.mcap", t))
    assert set(f["schema"]) == {"/joint_states", "/torques"}
    assert f["attachments"] == []


def test_a_scene_of_another_robot_is_refused(tmp_path):
    """Claim: a scene whose robot has other joints than the trajectory is an InputError naming both."""
    traj, t = smooth_trajectory(robots.load("spong_acrobot"))
    scene = robot_scene(robots.load("book_utgr"))
    with pytest.raises(InputError, match=r"has joints \['joint1', 'joint2', 'joint3'\]"):
        traj.to_mcap(tmp_path / "x.mcap", t, extra=foxglove_topics(scene, traj))
    assert not (tmp_path / "x.mcap").exists()


def test_layout(acrobot, tmp_path):
    """Claim: the shipped layout is a Foxglove layout (configById + layout) with a 3-D panel that
    follows 'world' and shows /scene, and a Plot panel whose series are fields of
    /actuator_torques that the file has; foxglove_layout gives one series per actuated joint."""
    _robot, *_, f = acrobot
    layout = json.loads(layout_path().read_text())
    assert layout_path().parent == Path(__file__).resolve().parents[1] / "planner" / "viewer"
    three_d = layout["configById"][layout["layout"]["first"]]
    plot = layout["configById"][layout["layout"]["second"]]
    assert layout["layout"]["first"].startswith("3D!") and layout["layout"]["second"].startswith("Plot!")
    assert three_d["followTf"] == "world" and three_d["topics"]["/scene"]["visible"] is True
    fields = set(f["messages"]["/actuator_torques"][0]) - {"timestamp"}
    for series in plot["paths"]:
        topic, field = series["value"].split(".")
        assert topic == "/actuator_torques" and field in fields
    mine = foxglove_layout(["joint2", "joint3"])
    paths = [s["value"] for s in mine["configById"]["Plot!torques"]["paths"]]
    assert paths == ["/actuator_torques.joint2", "/actuator_torques.joint3"]
    path = write_layout(tmp_path / "layout.json", ["joint2"])
    assert json.loads(path.read_text()) == foxglove_layout(["joint2"])
