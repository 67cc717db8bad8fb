"""Obstacles (issue 13, item 1): link capsules, signed distances, the path constraint, the
collision-free guess and the independent clearance check.

Claims checked, each against a reference that does not share the planner's code:
- the planner's planar signed distances (CasADi) equal GEOS's (shapely) to 1e-9 m wherever the
  capsule's axis and the obstacle are apart, and are <= 0 wherever they meet;
- the sphere distance equals a 20001-point sampling of the axis to 1e-6 m, and the cuboid
  distance (spheres along the axis) is positive only where the capsule is clear;
- capsules come from the URDF's collision geometry, the problem file, or the joints;
- a plan among obstacles that the obstacle-free plan hits keeps the margin, verified by the
  independent check, while the obstacle-free plan fails that check (here the three-link arm
  with a box; the shipped seed-003 scenario in tests/test_swing_up.py);
- bad input exits 2 with one line; a scene with no free path exits 1 with the reason.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import shapely

from planner.checking import check
from planner.checking.clearance import clearances
from planner.cli import main
from planner.errors import ProblemError, RobotError
from planner.guesses import GuessRequest, guess_types
from planner.guesses.free_path import free_waypoints, path_guess
from planner.planning import plan
from planner.problem import Problem
from planner.robot import Robot
from planner.robots import load, serial_chain
from planner.robots.collision import (
    LinkGeometry,
    capsule_points_numeric,
    link_capsules,
    plane_axes,
)
from planner.tasks import build_ocp
from planner.tasks.obstacles import capsule_distance, clearance_function, scene_of

ROOT = Path(__file__).resolve().parents[1]
FREE = (ROOT / "problems" / "seed003_rest_to_rest.yaml").read_text().replace("type: random", "type: auto")
"""The shipped seed-003 effort problem with the default guess (the straight line; with
obstacles, the free path)."""
TWO_CIRCLES = """
scene:
  obstacles:
    - {type: circle, name: near, center: [-0.33, 0.38], radius: 0.05}
    - {type: circle, name: far, center: [-0.40, 0.15], radius: 0.04}
"""
"""On the seed-003 arm's way from [0, 0] to [pi/2, 0]: the straight joint-space line passes
through both."""


def problem_with(scene: str, base: str = FREE) -> Problem:
    return Problem.from_text(base + scene, ROOT / "problems" / "scene.yaml")


def _distance(obstacle: dict, radius: float = 0.0, dim: int = 2):
    """The planner's capsule distance to one obstacle of a problem file, as a function of the
    axis end points (a, b) [m] (in the plane x, y for dim 2)."""
    p = problem_with(f"scene: {{obstacles: [{obstacle_yaml(obstacle)}]}}")
    a, b = ca.SX.sym("a", 3), ca.SX.sym("b", 3)
    length = ca.SX.sym("L")
    plane = (0, 1) if dim == 2 else None
    if obstacle["type"] == "cuboid":  # its sphere count depends on the length: a fixed one here
        d = capsule_distance(a, b, radius, 1.0, p.scene.obstacles[0], plane)
    else:
        d = capsule_distance(a, b, radius, length, p.scene.obstacles[0], plane)
    f = ca.Function("d", [a, b, length], [d])

    def distance(a, b):
        pad = [0.0] * (3 - dim)
        return float(f(np.r_[a, pad], np.r_[b, pad], float(np.linalg.norm(np.subtract(b, a)))))

    return distance


def obstacle_yaml(o: dict) -> str:
    return (
        "{"
        + ", ".join(f"{k}: {v if not isinstance(v, np.ndarray) else v.tolist()}" for k, v in o.items())
        + "}"
    )


def test_planar_signed_distances_match_geos():
    """Claim: capsule-axis to circle, rotated box and convex polygon distances equal shapely's
    to 1e-9 m when apart, and are <= 0 when the axis meets the obstacle (300 random segments
    each). A damaged distance (the polygon's last vertex dropped in ours only) is caught."""
    rng = np.random.default_rng(3)
    hull = shapely.MultiPoint(rng.uniform(-0.3, 0.3, (9, 2))).convex_hull
    vertices = np.array(hull.exterior.coords)[:-1]
    obstacles = [
        ({"type": "circle", "center": [0.1, -0.05], "radius": 0.2}, shapely.Point(0.1, -0.05), 0.2),
        (
            {"type": "box", "center": [0.05, 0.1], "size": [0.5, 0.2], "angle": 0.6},
            shapely.affinity.rotate(
                shapely.box(-0.2, 0.0, 0.3, 0.2), 0.6, origin=(0.05, 0.1), use_radians=True
            ),
            0.0,
        ),
        ({"type": "polygon", "vertices": vertices[::-1].tolist()}, shapely.Polygon(vertices), 0.0),
    ]
    for spec, shape, inflate in obstacles:
        apart = met = 0
        ours_of = _distance(spec)
        for _ in range(300):
            a, b = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
            ours = ours_of(a, b)
            theirs = shape.distance(shapely.LineString([a, b])) - inflate
            if theirs > 1e-9:
                apart += 1
                assert ours == pytest.approx(theirs, abs=1e-9), (spec["type"], a, b)
            else:
                met += 1
                assert ours <= 1e-9, (spec["type"], a, b, ours)
        assert apart > 50 and met > 20, (spec["type"], apart, met)
    damaged = _distance({"type": "polygon", "vertices": vertices[:-1].tolist()})
    worst = max(
        abs(damaged(a, b) - shapely.Polygon(vertices).distance(shapely.LineString([a, b])))
        for a, b in (rng.uniform(-1, 1, (2, 2)) for _ in range(200))
    )
    assert worst > 1e-3


def test_sphere_and_cuboid_distances():
    """Claim: the capsule-to-sphere distance is exact (a 20001-point sampling of the axis agrees
    to 1e-6 m); the capsule-to-cuboid one is positive only where the capsule is clear (sampled
    capsule distance > 0) and within 0.5 capsule radius of it."""
    rng = np.random.default_rng(5)
    s = np.linspace(0, 1, 20001)[:, None]
    center, half, r = np.array([0.1, 0.0, -0.1]), np.array([0.2, 0.1, 0.3]), 0.03
    sphere = _distance({"type": "sphere", "center": [0.1, 0.0, -0.1], "radius": 0.25}, r, 3)
    cuboid = _distance({"type": "cuboid", "center": center.tolist(), "size": (2 * half).tolist()}, r, 3)
    for _ in range(200):
        a = rng.uniform(-0.8, 0.8, 3)
        b = a + 0.5 * rng.uniform(-1, 1, 3) / np.sqrt(3)  # at most 0.5 m: the cuboid's spheres cover it
        axis = a + s * (b - a)
        sampled = np.min(np.linalg.norm(axis - center, axis=1)) - 0.25 - r
        assert sphere(a, b) == pytest.approx(sampled, abs=1e-6)
        q = np.abs(axis - center) - half
        sdf = np.where(q.max(axis=1) > 0, np.linalg.norm(np.maximum(q, 0), axis=1), q.max(axis=1))
        true = float(np.min(sdf)) - r
        ours = cuboid(a, b)
        if ours > 0:
            assert true > 0
        assert abs(ours - true) <= 0.5 * r


URDF_WITH_COLLISION = serial_chain(2, 1.0, 0.5, 0.25, 0.02, passive=[2], planar=True).replace(
    '<link name="link2">',
    '<link name="link2">\n    <collision><origin xyz="0 0.25 0" rpy="1.5707963267948966 0 0"/>'
    '<geometry><cylinder radius="0.04" length="0.5"/></geometry></collision>',
)


def test_capsules_from_the_urdf_the_file_or_the_joints():
    """Claim: link2's capsule is the URDF's cylinder (radius 0.04, from its joint to its tip);
    link1's is its joint segment with the default radius; a segment or radius in the problem
    file replaces them; collide: false drops a link; an unknown link and a link that ends
    nowhere are refused naming the link."""
    robot = Robot.from_urdf(URDF_WITH_COLLISION)
    capsules, notes = link_capsules(robot, 0.02)
    by_link = {c.link: c for c in capsules}
    assert set(by_link) == {"link1", "link2"} and notes == []
    assert by_link["link2"].radius == 0.04 and by_link["link2"].source == "urdf <cylinder>"
    assert by_link["link1"].radius == 0.02 and by_link["link1"].source == "joints"
    ends = capsule_points_numeric(robot, capsules, np.array([0.0, np.pi / 2]))[0]
    np.testing.assert_allclose(ends[0], [[0, 0, 0], [0, 0.5, 0]], atol=1e-12)
    np.testing.assert_allclose(sorted(ends[1].tolist()), sorted([[0, 0.5, 0], [-0.5, 0.5, 0]]), atol=1e-12)
    capsules, _ = link_capsules(
        robot,
        0.02,
        {
            "link1": LinkGeometry(radius=0.05, segment=[[0, 0.1, 0], [0, 0.2, 0]]),
            "link2": LinkGeometry(collide=False),
        },
    )
    assert [(c.link, c.radius, c.source) for c in capsules] == [("link1", 0.05, "segment")]
    with pytest.raises(RobotError, match="unknown or fixed link 'link9'"):
        link_capsules(robot, 0.02, {"link9": LinkGeometry()})
    chain = serial_chain(1, 1.0, 0.5, 0.25, 0.02)
    start, end = chain.index('  <joint name="tip_joint"'), chain.index('<link name="tip"/>')
    no_tip = chain[:start] + chain[end + len('<link name="tip"/>') :]
    with pytest.raises(RobotError, match="link 'link1' has no child joint or frame"):
        link_capsules(Robot.from_urdf(no_tip), 0.02)


def test_plane_of_a_robot():
    """Claim: a horizontal arm turns about z (plane x, y), a vertical one about y (x, z); an arm
    with joint axes along y and z is not planar."""
    assert plane_axes(load("seed003_arm")) == (0, 1)
    assert plane_axes(load("spong_acrobot")) == (0, 2)
    spatial = serial_chain(2, 1.0, 0.5, 0.25, 0.02).replace('<axis xyz="0 1 0"/>', '<axis xyz="0 0 1"/>', 1)
    assert plane_axes(Robot.from_urdf(spatial)) is None


def test_the_free_path_guess_is_clear_and_the_line_is_not():
    """Claim: the straight line from [0, 0] to [pi/2, 0] enters both obstacles (independent
    clearance < 0), the free path's guess keeps at least the margin at every one of 2001 times
    (independent clearance), and auto picks it when the scene has obstacles."""
    p = problem_with(TWO_CIRCLES)
    assert guess_types(p) == ["free_path"]
    task = build_ocp(p, load("seed003_arm"))
    line = np.linspace([0, 0], [np.pi / 2, 0], 2001)
    values, labels = clearances(p, task.robot, line)
    assert values[:, [1, 3]].min() < -0.01, labels  # link2 through both circles
    guess = path_guess(task, free_waypoints(GuessRequest(p, task)))
    x = guess.state(np.linspace(0, guess.T, 2001))
    np.testing.assert_allclose(x[[0, -1], :2], [[0, 0], [np.pi / 2, 0]], atol=1e-12)
    values, _ = clearances(p, task.robot, x[:, :2])
    assert values.min() >= 0.01 - 1e-9


PAA_BOX = """
name: paa_box
robot: {name: planar_paa}
task:
  kind: rest_to_rest
  initial: {q: [0, 0, 0]}
  final: {q: [0.5, -1.0, 0.5]}
objective: effort
horizon: {T: 3.0}
"""
"""A minimal file for the three-link arm with a passive first joint (book 4.3's PAA): its
obstacle-free plan (cost 1.872) folds link 3 down, its tip to (0.57, 1.64) m at about 1.3 s,
through the box below (top edge at y = 1.66 m). Among it the plan folds less (cost 1.888, 18 s
here). A box at (0.6, 1.85) m across the whole fold led to a plan of cost 368 after 85 s (a poor
local optimum, noted in issue 13) and is not the claim here."""


@pytest.mark.slow
@pytest.mark.parametrize(
    "base, scene, least",
    [
        (
            PAA_BOX,
            "scene: {obstacles: [{type: box, center: [0.6, 1.58], size: [0.24, 0.16], angle: 0.0}]}",
            1e-3,
        ),
    ],
    ids=["paa_box"],
)
def test_a_plan_among_obstacles_keeps_the_margin(base, scene, least):
    """Claim: planned among obstacles that its obstacle-free plan enters, the plan is verified,
    the independent check finds no entry, and the least clearance on 1 ms samples is the margin
    (1 cm) to within ``least`` (the constraint is active; between collocation points it dips
    below the margin by less: measured 0.6 mm); the obstacle-free plan (its first solve, not
    refined), checked against the same scene, fails the clearance item by at least its link
    radius (2 cm: its axis meets the obstacle)."""
    p = problem_with(scene, base)
    result = plan(p)
    assert result.solved, result.reason
    report = check(result.trajectory, p, robot=result.robot)
    assert report.ok, report.failure_lines()
    t = result.trajectory.uniform_times(1e-3)
    assert clearances(p, result.robot, result.trajectory.q(t))[0].min() == pytest.approx(0.01, abs=least)
    free = Problem.from_text(base, ROOT / "problems" / "free.yaml")
    free.transcription.mesh_refinement = None  # where it goes is all this needs
    free = plan(free)
    assert free.solution.success, free.reason
    damaged = check(free.trajectory, p, robot=free.robot, simulate=False)
    assert not damaged["clearance"].ok and damaged["clearance"].figure >= 0.02 - 1e-9


FURUTA = f"""
name: furuta_obstacle
robot: {{name: {ROOT / "tests" / "urdf" / "furuta.urdf"}, gravity: 9.81}}
task:
  kind: rest_to_rest
  initial: {{q: [0, 0]}}
  final: {{q: [pi/2, 0]}}
objective: effort
horizon: {{T: 1.5}}
"""
"""A spatial arm, not planar: the arm turns about z by 90 deg with the passive pendulum hanging
from its end; the obstacle-free plan carries the pendulum's tip through (0.21, 0.21, -0.3)."""


@pytest.mark.slow
@pytest.mark.parametrize(
    "obstacle, above",
    [
        ("{type: sphere, center: [0.2121, 0.2121, -0.3], radius: 0.05}", 1e-5),
        ("{type: cuboid, center: [0.2121, 0.2121, -0.3], size: [0.08, 0.08, 0.08]}", 0.002),
    ],
    ids=["sphere", "cuboid"],
)
def test_a_spatial_arm_swings_its_passive_link_around_a_3d_obstacle(obstacle, above):
    """Claim: on a robot that is not planar, a sphere or a cuboid on the way of the hanging
    passive link is passed with at least the margin (the cuboid's covering spheres keep up to 10 %
    of the 2 cm capsule radius more: ``above``), verified by the independent check; the
    obstacle-free plan enters it by more than 5 cm."""
    p = problem_with(f"scene: {{obstacles: [{obstacle}]}}", FURUTA)
    result = plan(p)
    assert result.solved, result.reason
    report = check(result.trajectory, p, robot=result.robot)
    assert report.ok, report.failure_lines()
    t = result.trajectory.uniform_times(1e-3)
    least = clearances(p, result.robot, result.trajectory.q(t))[0].min()
    assert 0.01 - 1e-4 <= least <= 0.01 + above
    free = plan(Problem.from_text(FURUTA, ROOT / "problems" / "furuta.yaml"))
    assert free.solved, free.reason
    damaged = check(free.trajectory, p, robot=free.robot, simulate=False)
    assert damaged["clearance"].figure > 0.05


def test_a_planar_obstacle_for_a_spatial_arm_is_refused():
    """Claim: a circle for the spatial arm is refused naming the obstacle and what to use."""
    p = problem_with("scene: {obstacles: [{type: circle, center: [0.2, 0.2], radius: 0.05}]}", FURUTA)
    with pytest.raises(
        ProblemError, match=r"scene.obstacles\[0\] \(circle\)': a planar obstacle needs a planar robot"
    ):
        build_ocp(p, Robot.from_urdf(ROOT / "tests" / "urdf" / "furuta.urdf"))


def test_validate_says_when_a_mesh_is_not_read(tmp_path, capsys):
    """Claim: a link whose URDF collision geometry is a mesh falls back to its joint segments,
    and `planner validate` says so naming the link."""
    urdf = (ROOT / "tests" / "urdf" / "furuta.urdf").read_text()
    urdf = urdf.replace(
        '<link name="pendulum">',
        '<link name="pendulum">\n    <collision><geometry><mesh filename="p.stl"/></geometry></collision>',
    )
    (tmp_path / "furuta_mesh.urdf").write_text(urdf)
    scene = "scene: {obstacles: [{type: sphere, center: [0.2121, 0.2121, -0.3], radius: 0.05}]}"
    path = tmp_path / "mesh.yaml"
    path.write_text(FURUTA.replace(str(ROOT / "tests" / "urdf" / "furuta.urdf"), "furuta_mesh.urdf") + scene)
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "link 'pendulum': urdf <mesh> collision geometry not read; its joint segments are used" in out


@pytest.mark.slow
def test_seed003_rest_to_rest_has_a_lower_optimum(tmp_path):
    """README, results: from the straight-line guess alone, the seed-003 effort problem stops at
    cost 9.72 (the figure the shipped file had), a local optimum. Among one disc on the straight
    line's way, from the free-path guess, it reaches cost 1.297, the disc never within 14 cm of
    the plan; started from that plan without the disc, the same cost 1.297: a lower optimum of
    the same problem, which the shipped file's random search now finds (tests/test_swing_up.py
    asserts it)."""
    line = plan(Problem.from_text(FREE, tmp_path / "line.yaml"))
    assert line.solved, line.reason
    assert line.solution.cost == pytest.approx(9.72, abs=5e-3)
    p = problem_with("scene: {obstacles: [{type: circle, center: [-0.354, 0.354], radius: 0.05}]}")
    among = plan(p)
    assert among.solved, among.reason
    assert among.solution.cost == pytest.approx(1.297, abs=5e-4)
    t = among.trajectory.uniform_times(1e-3)
    assert clearances(p, among.robot, among.trajectory.q(t))[0].min() > 0.14
    guess = among.trajectory.to_csv(tmp_path / "guess.csv")
    again = plan(
        Problem.from_text(FREE.replace("type: auto", f"type: csv\n  path: {guess}"), tmp_path / "p.yaml")
    )
    assert again.solved, again.reason
    assert again.solution.cost == pytest.approx(1.297, abs=5e-4)


def test_constraint_values_at_the_boundary_are_refused():
    """Claim: an obstacle over the start or within the margin of the goal is refused before any
    solve, naming the field, the link, the obstacle and the clearance."""
    inside = problem_with("scene: {obstacles: [{type: circle, center: [0, 0.5], radius: 0.05}]}")
    with pytest.raises(ProblemError, match=r"task.initial.q.*link 'link2' is inside scene.obstacles\[0\]"):
        build_ocp(inside, load("seed003_arm"))
    close = problem_with("scene: {obstacles: [{type: circle, center: [-0.5, 0.075], radius: 0.05}]}")
    with pytest.raises(ProblemError, match=r"task.final.q.*closer than scene.margin.*clearance 0.005 m"):
        build_ocp(close, load("seed003_arm"))
    clear = problem_with("scene: {obstacles: [{type: circle, center: [-0.5, 0.1], radius: 0.05}]}")
    scene = scene_of(clear, load("seed003_arm"))
    values = np.asarray(clearance_function(clear, load("seed003_arm"), scene)([np.pi / 2, 0])).ravel()
    assert values.min() == pytest.approx(0.03, abs=1e-9)


@pytest.mark.parametrize(
    "scene, message",
    [
        (
            "scene: {obstacles: [{type: circle, center: [0.3, 0.3], radius: 0}]}",
            "radius': Input should be greater than 0",
        ),
        (
            "scene: {obstacles: [{type: circle, center: [0, 0.5], radius: 0.05}]}",
            "is inside scene.obstacles[0]",
        ),
        (
            "scene: {obstacles: [{type: polygon, vertices: [[0, 0], [1, 0], [0.5, 0.1], [1, 1]]}]}",
            "convex polygon",
        ),
        (
            "scene: {obstacles: [{type: box, center: [1, 1], size: [0.1, 0.1]}],"
            " links: {link7: {radius: 0.1}}}",
            "unknown or fixed link 'link7'",
        ),
    ],
)
def test_cli_bad_scene_exits_2_with_one_line(tmp_path, capsys, scene, message):
    """Claim: each bad scene gives exit 2 and one line on stderr naming what is wrong."""
    path = tmp_path / "bad.yaml"
    path.write_text(FREE + scene)
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not (tmp_path / "out").exists()


def test_cli_no_free_path_exits_1_with_the_reason(tmp_path, capsys):
    """Claim: a circle that link 1 must sweep through on any way from [0, 0] to [pi/2, 0]
    (0.25 m from the base at 155 deg, link 1 reaches 0.282 m) ends with exit 1 and the reason."""
    path = tmp_path / "blocked.yaml"
    path.write_text(FREE + "scene: {obstacles: [{type: circle, center: [-0.24, 0.11], radius: 0.02}]}")
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    err = capsys.readouterr().err.strip()
    assert "no collision-free path" in err and len(err.splitlines()) == 1, err


@pytest.mark.parametrize("name", ["planar_paa", "book_utgr"])
def test_a_locked_joint_keeps_its_links_shapes(name):
    """robot.locked(joint2, 0.3): Pinocchio merges link 2 into joint 1's body, and link 2 keeps
    its own capsule, from its origin to joint 3 (its end points equal the unlocked robot's at
    q2 = 0.3, 1e-12 m; the merged body's segments had run from the shoulder straight to joint 3)."""
    robot = load(name)
    locked = robot.locked("joint2", 0.3)
    free, _ = link_capsules(robot, 0.05)
    held, _ = link_capsules(locked, 0.05)
    assert [c.link for c in held] == [c.link for c in free] == ["link1", "link2", "link3"]
    q = np.array([0.2, 0.3, -0.4])
    np.testing.assert_allclose(
        capsule_points_numeric(locked, held, q[[0, 2]]), capsule_points_numeric(robot, free, q), atol=1e-12
    )
