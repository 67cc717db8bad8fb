"""Self-collision (issue 13, item 1): links kept apart from each other, ``scene.self_collision``.

Claims checked, each against a reference that does not share the planner's code:
- the planner's segment-to-segment distance (CasADi) equals GEOS's (shapely) in the plane to
  1e-9 m where the segments are 1e-5 m or more apart, and a dense sampling in 3-D to the
  sampling's error, also for parallel and zero-length segments;
- ``self_collision: true`` pairs exactly the links that no joint joins (a three-link chain:
  link1 / link3 only; a flexible joint's rotor between two links does not make them a pair);
  a list names its own pairs;
- a three-link arm turning link 3 from one side of link 1 to the other (final angle fixed
  modulo 2 pi) keeps 1 cm from link 1 at every 1 ms sample (to 1e-5 m), verified and passed
  by the independent check, by turning link 3 the long way round (cost 4.3115 against 0.7246);
  the plan without self-collision crosses link 1, and the check of the same scene rejects it by
  the two capsule radii (its axes cross);
- bad input (a pair naming a link without a capsule, a link twice, overlapping links at the
  start): exit 2 with one line.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import shapely

from planner.checking import check
from planner.checking.clearance import clearances
from planner.cli import main
from planner.planning import plan
from planner.problem import Problem
from planner.robot import Robot
from planner.robots import serial_chain
from planner.robots.flexible import FlexibleJoint, with_flexible_joints
from planner.tasks.obstacles import pair_labels, scene_of, segment_segment_distance


def _distance_function(dim: int) -> ca.Function:
    ends = [ca.SX.sym(name, dim) for name in ("p1", "q1", "p2", "q2")]
    return ca.Function("d", ends, [segment_segment_distance(*ends)])


def test_segment_distances_match_geos_in_the_plane_and_sampling_in_space():
    """Claim: in the plane the distance equals GEOS's to 1e-9 m (segments 1e-5 m or more
    apart) and is below 1e-6 m where they cross; in 3-D it is never above a 1001 x 1001 point
    sampling of the two segments and below it by at most the sampling's spacing. Damaged (the
    distances of the end points to the other segment alone), it stays positive on crossings."""
    rng = np.random.default_rng(3)
    planar, spatial = _distance_function(2), _distance_function(3)
    crossing, apart, missed = 0, 0, 0
    for k in range(400):
        p = rng.normal(size=(4, 3))
        if k % 8 == 0:
            p[1] = p[0]  # a point
        if k % 8 == 1:
            p[3] = p[2] + 0.6 * (p[1] - p[0])  # parallel
        a, b = shapely.LineString(p[:2, :2]), shapely.LineString(p[2:, :2])
        reference = shapely.distance(a, b)
        d = float(planar(*p[:, :2]))
        if reference >= 1e-5:
            assert d == pytest.approx(reference, abs=1e-9)
            apart += 1
        else:
            assert d < 1e-6
            crossing += 1
        if reference < 1e-5:  # damaged: the end points' distances alone miss every crossing
            naive = min(
                shapely.distance(shapely.Point(x), other)
                for x, other in ((p[0, :2], b), (p[1, :2], b), (p[2, :2], a), (p[3, :2], a))
            )
            missed += naive >= 1e-6
        if k % 16 < 2 or k % 16 == 5:
            s = np.linspace(0.0, 1.0, 1001)[:, None]
            A, B = p[0] + s * (p[1] - p[0]), p[2] + s * (p[3] - p[2])
            sampled = np.min(np.linalg.norm(A[:, None] - B[None], axis=-1))
            spacing = (np.linalg.norm(p[1] - p[0]) + np.linalg.norm(p[3] - p[2])) / 1000
            d3 = float(spatial(*p))
            assert sampled - spacing - 1e-12 <= d3 <= sampled + 1e-12
    assert crossing > 10 and apart > 300
    assert missed >= crossing - 2  # the crossings' check rejects the damaged distance


def _chain(tmp_path, n: int = 3) -> str:
    path = tmp_path / f"rods{n}.urdf"
    serial_chain(n, 1.0, 1.0, 0.5, 1.0 / 12.0, planar=True, name=f"rods{n}", path=path)
    return str(path)


SCENE = """
name: self_collision
robot: {{name: {urdf}, gravity: 0, all_joints: {{effort_limit: 20}}}}
task:
  kind: rest_to_rest
  initial: {{q: [0, 2.6, {q3}]}}
  final: {{q: [0, 2.6, {{value: 3.8, wrap: true}}]}}
objective: effort
horizon: {{T: 2.0}}
"""
"""Three uniform 1 m, 1 kg rods in a horizontal plane, all joints actuated (|tau| <= 20 N m),
link 2 folded back 2.6 rad over link 1: link 3 turns from q3 = 1 rad to 3.8 rad (modulo 2 pi).
Through q3 = pi its tip meets joint 2 (equal lengths), so the short way, through pi, crosses
link 1; the way through 0 is 1.3 rad longer and clear."""


def _problem(tmp_path, scene: str = "scene: {self_collision: true, link_radius: 0.02}", q3: float = 1.0):
    text = SCENE.format(urdf=_chain(tmp_path), q3=q3) + scene
    return Problem.from_text(text, tmp_path / "self_collision.yaml")


def test_the_pairs_are_the_links_no_joint_joins(tmp_path):
    """Claim: ``true`` on a three-link chain pairs link1 with link3 only; a four-link chain gets
    (1, 3), (1, 4), (2, 4); with joint 2 made flexible (a rotor link between link 1 and link 2)
    link1 / link2 is still not a pair; a list keeps its own pairs; a two-link arm has none (no
    scene: nothing is constrained or checked). Damaged (the adjacency
    ignored), the three-link chain would pair all three."""
    p = _problem(tmp_path)
    robot = Robot.from_urdf(_chain(tmp_path), gravity=0.0)
    assert [x for x in pair_labels(p, scene_of(p, robot))] == ["link1 / link3 (self)"]
    four = Robot.from_urdf(_chain(tmp_path, 4), gravity=0.0)
    assert pair_labels(p, scene_of(p, four)) == [
        "link1 / link3 (self)",
        "link1 / link4 (self)",
        "link2 / link4 (self)",
    ]
    flexible = with_flexible_joints(robot, {"joint2": FlexibleJoint(rotor_inertia=0.01, stiffness=50.0)})
    assert pair_labels(p, scene_of(p, flexible)) == ["link1 / link3 (self)"]
    listed = _problem(tmp_path, "scene: {self_collision: [[link2, link4]]}")
    assert pair_labels(listed, scene_of(listed, four)) == ["link2 / link4 (self)"]
    two = Robot.from_urdf(_chain(tmp_path, 2), gravity=0.0)
    assert scene_of(p, two) is None  # every two links of a two-link arm are joined: nothing to keep apart
    assert clearances(p, two, np.zeros((3, 2)))[0].shape == (3, 0)
    every = len(scene_of(p, robot).capsules)
    assert every * (every - 1) // 2 == 3  # what pairing every link would give


@pytest.mark.slow
def test_a_plan_keeps_link_3_off_link_1_by_turning_the_long_way(tmp_path):
    """Claim: verified and passed by the independent check; the least self-clearance on 1 ms
    samples is the 1 cm margin to 1e-5 m; link 3 turns through 0 to 3.8 - 2 pi rad, cost 4.3115
    (to 1e-4); without self-collision the plan (cost 0.7246) turns through pi, and the check
    of the self-collision scene rejects it by 4 cm (its axes cross: twice the 2 cm radius)."""
    p = _problem(tmp_path)
    result = plan(p)
    assert result.solved, result.reason
    report = check(result.trajectory, p, robot=result.robot)
    assert report.ok, report.failure_lines()
    t = result.trajectory.uniform_times(1e-3)
    q = result.trajectory.q(t)
    values, labels = clearances(p, result.robot, q)
    assert labels == ["link1 / link3 (self)"]
    assert values.min() == pytest.approx(0.01, abs=1e-5)
    assert q[-1, 2] == pytest.approx(3.8 - 2 * np.pi, abs=1e-6) and q[:, 2].max() <= 1.0 + 1e-9
    assert result.solution.cost == pytest.approx(4.3115, abs=1e-4)
    free = _problem(tmp_path, "")
    crossing = plan(free)
    assert crossing.solved and crossing.solution.cost == pytest.approx(0.7246, abs=1e-4)
    damaged = check(crossing.trajectory, p, robot=crossing.robot, simulate=False)
    assert not damaged["clearance"].ok and damaged["clearance"].figure == pytest.approx(0.04, abs=1e-6)


@pytest.mark.parametrize(
    "scene, q3, message",
    [
        (
            "scene: {self_collision: [[link1, link9]]}",
            1.0,
            "scene.self_collision[0]': link 'link9' has no capsule",
        ),
        ("scene: {self_collision: [[link1, link1]]}", 1.0, "each pair names two different links"),
        ("scene: {self_collision: true}", 2.5, "link 'link1' is overlapping link 'link3'"),
    ],
    ids=["unknown_link", "same_link", "overlapping_start"],
)
def test_bad_self_collision_input_exits_2_with_one_line(tmp_path, capsys, scene, q3, message):
    path = tmp_path / "bad.yaml"
    path.write_text(SCENE.format(urdf=_chain(tmp_path), q3=q3) + scene)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
