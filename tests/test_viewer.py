"""animation.html (issue 17, items 1 and 2): the scene it draws, and the page in a real browser.

The browser is Debian's Chromium driven by Playwright (`make test` installs the `chromium` package
where apt-get can; the README has the line). The page is opened from a ``file://`` path with every
non-file request refused, played to its end, and photographed at t = 0 and t = T; the pixels are
checked where the robot was and went (projected by the page's own camera), not as a whole.
"""

from __future__ import annotations

import os
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

from planner import robots
from planner.cli import main
from planner.errors import InputError
from planner.problem import Problem
from planner.trajectory import Trajectory
from planner.viewer import Motion, animation_html, robot_scene, write_animation

pytestmark = pytest.mark.xdist_group("viewer")

ROOT = Path(__file__).resolve().parents[1]


def swing(robot, T=2.0, n=41, q0=None, q1=None) -> Trajectory:
    """A smooth rest-to-rest motion from q0 to q1 (default: hanging to upright for link 1)."""
    t = np.linspace(0.0, T, n)
    q0 = np.zeros(robot.nq) if q0 is None else np.asarray(q0, float)
    q1 = np.zeros(robot.nq) if q1 is None else np.asarray(q1, float)
    s = t / T
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    dblend = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    ddblend = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    d = q1 - q0
    q = q0 + blend[:, None] * d
    v = dblend[:, None] * d
    a = ddblend[:, None] * d
    u = np.column_stack([np.sin(2 * t + k) for k in range(robot.nu)])
    return Trajectory.of_robot(robot, t, q, v, a, u)


def spong_swing():
    robot = robots.load("spong_acrobot")
    return robot, swing(robot, q0=[np.pi, 0.0], q1=[0.0, 0.0])


# ------------------------------------------------------------------------------------- scene
def test_scene_capsules_follow_forward_kinematics():
    """Links without URDF visuals are drawn as the collision capsules, placed by Pinocchio: at
    q = (pi, 0) Spong's Acrobot hangs, so link 2's far end is at z = -3 m (1e-12 m); the radius
    default is 3 % of the 3 m reach (1e-12)."""
    robot, _ = spong_swing()
    scene = robot_scene(robot)
    assert scene.links == ["link1", "link2"] and not scene.visuals and not scene.notes
    ends = scene.segment_ends(np.array([np.pi, 0.0]))
    assert ends.shape == (1, 2, 2, 3)
    np.testing.assert_allclose(ends[0, 1, 1], [0.0, 0.0, -3.0], atol=1e-12)
    np.testing.assert_allclose(ends[0, 0, 0], [0.0, 0.0, 0.0], atol=1e-12)
    assert scene.reach() == pytest.approx(3.0, abs=1e-12)
    assert [s.radius for s in scene.segments] == pytest.approx([0.09, 0.09], abs=1e-12)


def _stl_box(path: Path, size=(0.1, 0.1, 0.1)) -> Path:
    """A binary STL of a box (12 triangles)."""
    x, y, z = (s / 2 for s in size)
    corners = np.array([[sx * x, sy * y, sz * z] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    faces = [
        (0, 1, 3),
        (0, 3, 2),
        (4, 6, 7),
        (4, 7, 5),
        (0, 4, 5),
        (0, 5, 1),
        (2, 3, 7),
        (2, 7, 6),
        (0, 2, 6),
        (0, 6, 4),
        (1, 5, 7),
        (1, 7, 3),
    ]
    data = bytearray(b"planner test box".ljust(80, b" ") + struct.pack("<I", len(faces)))
    for f in faces:
        data += struct.pack("<3f", 0, 0, 0)
        for i in f:
            data += struct.pack("<3f", *corners[i])
        data += b"\0\0"
    path.write_bytes(bytes(data))
    return path


URDF = """<robot name="vis">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="world"/>
  <joint name="j1" type="revolute"><parent link="world"/><child link="a"/><axis xyz="0 1 0"/>
    <limit effort="5" velocity="0" lower="-10" upper="10"/></joint>
  <link name="a">
    <inertial><origin xyz="0 0 0.25"/><mass value="1"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.25"/><geometry><box size="0.05 0.05 0.5"/></geometry>
      <material name="red"/></visual>
  </link>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/>
    <limit effort="5" velocity="0" lower="-10" upper="10"/></joint>
  <link name="b">
    <inertial><origin xyz="0 0 0.25"/><mass value="1"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.5"/><geometry><mesh filename="MESH"/></geometry></visual>
  </link>
</robot>
"""


def test_scene_reads_urdf_visuals_meshes_and_falls_back_with_a_note(tmp_path):
    """A URDF's <visual> box is drawn at its size and colour, placed at its origin in the link's
    frame (1e-12 m); an STL mesh next to the URDF is read (relative path); a mesh that is not
    there makes its link a capsule and a note names the file. The damaged case is the missing
    mesh: the link's visual is refused and the capsule takes its place."""
    _stl_box(tmp_path / "tip.stl")
    urdf = tmp_path / "vis.urdf"
    urdf.write_text(URDF.replace("MESH", "tip.stl"))
    robot = robots.load(str(urdf))
    scene = robot_scene(robot, urdf_dir=tmp_path)
    kinds = {(v.link, v.kind) for v in scene.visuals}
    assert kinds == {("a", "box"), ("b", "mesh")} and not scene.segments and not scene.notes
    box = next(v for v in scene.visuals if v.kind == "box")
    assert box.size == (0.05, 0.05, 0.5) and box.color == (1.0, 0.0, 0.0, 1.0)
    poses = scene.visual_poses(np.array([np.pi / 2, 0.0]))
    np.testing.assert_allclose(poses[0, 0, :3, 3], [0.25, 0.0, 0.0], atol=1e-12)  # +z turned to +x
    np.testing.assert_allclose(poses[0, 1, :3, 3], [1.0, 0.0, 0.0], atol=1e-12)

    urdf.write_text(URDF.replace("MESH", "missing.stl"))
    damaged = robot_scene(robots.load(str(urdf)), urdf_dir=tmp_path)
    assert [v.link for v in damaged.visuals] == ["a"]
    assert [s.link for s in damaged.segments] == ["b"]
    assert any("missing.stl" in n and "not found" in n for n in damaged.notes)
    ends = damaged.segment_ends(np.array([0.0, 0.0]))  # no child: joint to twice the COM
    np.testing.assert_allclose(ends[0, 0], [[0, 0, 0.5], [0, 0, 1.0]], atol=1e-12)
    html = animation_html(damaged, [Motion("plan", swing(damaged.robot, q1=[1.0, 0.5]))])
    assert "missing.stl" in html


def test_scene_draws_a_carriage_as_a_ball_and_leaves_out_massless_frames():
    """A link with no geometry and its mass at its origin is drawn as a ball there: the PPR's two
    1 kg carriages sit at (q1, 0, 0) and (q1, q2, 0), and its link (1 m) ends 1 m from the second
    at angle q3 (1e-12 m). The icebot's massless carriages are left out, each with a note."""
    scene = robot_scene(robots.load("seed001_ppr"))
    q = np.array([1.0, 2.0, 0.3])
    ends = scene.segment_ends(q)[0]
    assert [s.link for s in scene.segments] == ["carriage1", "carriage2", "link1"]
    np.testing.assert_allclose(ends[0], [[1, 0, 0], [1, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(ends[1], [[1, 2, 0], [1, 2, 0]], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(ends[2, 1] - ends[2, 0]), 1.0, atol=1e-12)
    icebot = robot_scene(robots.load("seed001_icebot"))
    assert "carriage1" not in icebot.links and sum("no mass; not drawn" in n for n in icebot.notes) == 2


def test_scene_reads_package_meshes_of_example_robot_data():
    """example-robot-data's UR5 names its meshes package://example-robot-data/...: all seven of
    its visual DAE files are found from the URDF's own directory, with no note."""
    scene = robot_scene(robots.load("example-robot-data:ur5"))
    assert len(scene.visuals) == 7 and {v.kind for v in scene.visuals} == {"mesh"} and not scene.notes
    assert all(v.mesh.is_file() and v.mesh.suffix == ".dae" for v in scene.visuals)


def test_scene_obstacles_of_a_problem(tmp_path):
    """The problem's planar obstacles become prisms around the robot's plane (seed 003's two
    discs, in the x-y plane: their 48 vertices lie on the circle, 1e-12 m)."""
    problem = Problem.from_yaml(ROOT / "problems" / "seed003_obstacles_min_time.yaml")
    from planner.tasks.robot_from_problem import load_robot

    scene = robot_scene(load_robot(problem), problem)
    specs = problem.scene.obstacles
    assert len(scene.obstacles) == len(specs)
    page = write_animation(Path(tmp_path) / "obstacles.html", scene, [Motion("plan", swing(scene.robot))])
    assert _meta(page)["obstacles"] == len(specs)
    for ob, spec in zip(scene.obstacles, specs, strict=True):
        assert ob.kind == "prism"
        if spec.type == "circle":
            r = np.linalg.norm(ob.vertices[:, :2] - np.asarray(spec.center), axis=1)
            np.testing.assert_allclose(r, spec.radius, atol=1e-12)
        vertices, faces = ob.triangles()
        assert faces.max() == len(vertices) - 1


def test_a_one_joint_robot_is_drawn(tmp_path):
    """A robot with one joint (Pinocchio gives its Jacobian as a vector) is planar like the others:
    its page and its GIF are written; at q = pi/2 its link lies along +x (1e-12 m)."""
    from planner.viewer import write_video

    robot = robots.load("single_link")
    scene = robot_scene(robot)
    np.testing.assert_allclose(scene.segment_ends(np.array([np.pi / 2]))[0, 0, 1], [1.0, 0, 0], atol=1e-12)
    traj = swing(robot, q0=[np.pi], q1=[0.0])
    assert write_animation(tmp_path / "a.html", scene, [Motion("plan", traj)]).stat().st_size > 0
    assert write_video(tmp_path / "a.gif", scene, [Motion("plan", traj)], fps=5).stat().st_size > 0


def test_animation_refuses_a_trajectory_of_another_robot():
    """A trajectory whose positions do not fit the robot is an InputError naming both."""
    robot, _ = spong_swing()
    other = robots.load("planar_paa")
    with pytest.raises(InputError, match="3 positions.*spong_acrobot"):
        animation_html(robot_scene(robot), [Motion("plan", swing(other))])
    with pytest.raises(InputError, match="no trajectory"):
        animation_html(robot_scene(robot), [])


# ------------------------------------------------------------------------------------ browser
def _chromium() -> str | None:
    return os.environ.get("PLANNER_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def browser():
    exe = _chromium()
    if exe is None:
        pytest.skip(
            "no Chromium on this machine (Debian: apt-get install chromium; `make test` does it as root)"
        )
    playwright = pytest.importorskip("playwright.sync_api")
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=exe,
            args=["--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
        )
        yield b
        b.close()


def _open(browser, path: Path):
    page = browser.new_page(viewport={"width": 1200, "height": 700})
    requests, errors = [], []
    page.on("request", lambda r: requests.append(r.url))
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.route(
        "**/*",
        lambda route: (
            route.continue_() if route.request.url.startswith(("file:", "data:")) else route.abort()
        ),
    )
    page.goto(path.resolve().as_uri())
    page.wait_for_function("window.planner !== undefined", timeout=30000)
    return page, requests, errors


def _view_pixels(page, t: float) -> np.ndarray:
    from io import BytesIO

    from PIL import Image

    page.evaluate(f"planner.seek({t!r})")
    page.wait_for_timeout(250)
    return np.asarray(Image.open(BytesIO(page.screenshot())).convert("RGB")).astype(int)


def _moved(a: np.ndarray, b: np.ndarray, xy, r: int = 3) -> bool:
    x, y = (int(round(c)) for c in xy)
    return bool(
        np.abs(a[y - r : y + r + 1, x - r : x + r + 1] - b[y - r : y + r + 1, x - r : x + r + 1]).max() > 40
    )


def test_animation_plays_in_chromium_and_shows_the_motion(browser, tmp_path):
    """The page, opened from disk with the network refused, makes no request but file: and data:,
    raises no error, has every part of both motions (plan and closed loop: 2 links x 3 parts each),
    lasts T = 2 s (1e-9), plays to its end at 4x speed (the clock stops at T, 1e-6 s), and its
    pictures at t = 0 and t = T differ at the middle of link 2 where it hung and where it stands
    (projected by the page's camera; a 7x7 patch, a colour change > 40 of 255), and agree at the
    view's corner. The damaged case is a motion that does not move (q0 = q1): the same pixels
    then agree, so the check fails on a page that does not animate."""
    robot, traj = spong_swing()
    scene = robot_scene(robot)
    path = write_animation(
        tmp_path / "animation.html", scene, [Motion("plan", traj), Motion("closed loop", traj, 0.4)]
    )
    page, requests, errors = _open(browser, path)
    assert not errors, errors
    assert all(u.startswith(("file:", "data:")) for u in requests), requests
    parts = page.evaluate("planner.parts")
    assert sorted(parts) == ["closed loop", "plan"] and all(len(p) == 6 for p in parts.values())
    assert all(page.evaluate(f"planner.found({p!r})") for ps in parts.values() for p in ps)
    assert not page.evaluate("planner.found('/planner/motion0/link9')")
    assert page.evaluate("planner.duration") == pytest.approx(2.0, abs=1e-9)

    mid = scene.segment_ends(np.array([[np.pi, 0.0], [0.0, 0.0]]))[:, 1].mean(axis=1)  # link 2's middle
    hung, stood = (page.evaluate(f"planner.project({list(map(float, p))})") for p in mid)
    first, last = _view_pixels(page, 0.0), _view_pixels(page, 2.0)
    assert stood[1] < hung[1] - 100  # upright is higher on the screen than hanging
    assert _moved(first, last, hung) and _moved(first, last, stood)
    assert not _moved(first, last, (20, 680))

    page.evaluate("planner.seek(0)")
    page.select_option("#speed", "4")  # the page's own controls: speed, then play
    page.click("#play")
    page.wait_for_function("!planner.playing()", timeout=20000)
    assert page.evaluate("planner.time()") == pytest.approx(2.0, abs=1e-6)
    assert page.evaluate("viewer.animator.mixer.timeScale") == 4.0
    page.wait_for_timeout(100)
    assert page.text_content("#play") == "play" and page.text_content("#clock") == "2.000 s"
    cursor = float(page.evaluate("parseFloat(document.getElementById('cursor').style.left)"))
    box = page.evaluate("meta.plot_box")
    assert cursor == pytest.approx(100 * box[1], abs=0.5)  # the torque plot's cursor at t = T
    page.close()

    still = swing(robot, q0=[np.pi, 0.0], q1=[np.pi, 0.0])
    path = write_animation(tmp_path / "still.html", scene, [Motion("plan", still)])
    page, _, _ = _open(browser, path)
    first, last = _view_pixels(page, 0.0), _view_pixels(page, 2.0)
    assert not _moved(first, last, hung) and not _moved(first, last, stood)
    page.close()


def test_meshes_and_obstacles_are_in_the_browser_s_scene(browser, tmp_path):
    """In Chromium: the UR5's page has a mesh object at each of its seven visuals' paths (the DAE
    files embedded and loaded), and seed 003's page its three obstacles (and no fourth); no page
    error."""
    from planner.tasks.robot_from_problem import load_robot

    ur5 = robot_scene(robots.load("example-robot-data:ur5"))
    traj = swing(ur5.robot, T=0.5, n=6, q1=[1.0, -1.0, 1.0, 0.5, 0.5, 0.5])
    page, _, errors = _open(browser, write_animation(tmp_path / "ur5.html", ur5, [Motion("plan", traj)]))
    visuals = [p for p in page.evaluate("planner.parts")["plan"] if "/visual" in p]
    assert len(visuals) == 7 and all(page.evaluate(f"planner.found({p!r})") for p in visuals), visuals
    assert not errors, errors
    page.close()
    problem = Problem.from_yaml(ROOT / "problems" / "seed003_obstacles_min_time.yaml")
    scene = robot_scene(load_robot(problem), problem)
    path = write_animation(tmp_path / "s3.html", scene, [Motion("plan", swing(scene.robot))])
    page, _, errors = _open(browser, path)
    found = [page.evaluate(f"planner.found('/planner/obstacles/{i}')") for i in range(4)]
    assert len(problem.scene.obstacles) == 3 and found == [True, True, True, False]
    assert not errors, errors
    page.close()


def test_planner_show_draws_a_result_directory(browser, tmp_path, capsys):
    """`planner show DIR` on a directory holding a plan and a closed loop (trajectory.csv,
    closed_loop.csv; the problem from --problem) writes animation.html with both motions; bad
    input exits 2 with one line: a directory with no trajectory, one with no recorded problem."""
    problem = ROOT / "problems" / "spong_acrobot_min_time.yaml"
    robot, traj = spong_swing()
    traj.to_csv(tmp_path / "trajectory.csv")
    traj.to_csv(tmp_path / "closed_loop.csv")
    assert main(["show", str(tmp_path), "--problem", str(problem)]) == 0
    assert "animation.html" in capsys.readouterr().out
    page, _, errors = _open(browser, tmp_path / "animation.html")
    assert not errors and sorted(page.evaluate("planner.parts")) == ["closed loop", "plan"]
    page.close()

    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["show", str(empty), "--problem", str(problem)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none of closed_loop.csv, trajectory.csv" in err
    assert main(["show", str(tmp_path)]) == 2
    assert "give --problem" in capsys.readouterr().err


def _meta(page: Path) -> dict:
    import json

    return json.loads(page.read_text().split("var meta = ", 1)[1].split(";\n", 1)[0])


@pytest.mark.slow
def test_solve_simulate_and_show_from_the_recorded_problem(tmp_path, capsys):
    """End to end on a small problem file: `planner solve` writes animation.html and records its
    problem (with its file) in trajectory.mcap, so `planner show DIR --gif` needs no --problem and
    writes animation.gif; `planner simulate` writes the closed loop with the plan it tracked
    (plan.csv), and `show` of that directory draws both again; `outputs.animation: false` writes
    no page. Damaged: a trajectory.mcap that is not MCAP makes `show` exit 2 with one line."""
    import yaml
    from PIL import Image
    from test_cli_closed_loop import TINY

    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "solve"
    assert main(["solve", str(path), "--out", str(out), "--quiet"]) == 0
    assert sorted(_meta(out / "animation.html")["parts"]) == ["plan"]
    assert main(["show", str(out), "--gif"]) == 0
    assert Image.open(out / "animation.gif").n_frames > 2

    sim = tmp_path / "sim"
    assert main(["simulate", str(path), "--out", str(sim)]) == 0
    assert sorted(_meta(sim / "animation.html")["parts"]) == ["closed loop", "plan"]
    (sim / "animation.html").unlink()
    assert main(["show", str(sim)]) == 0
    assert sorted(_meta(sim / "animation.html")["parts"]) == ["closed loop", "plan"]
    capsys.readouterr()

    (out / "trajectory.mcap").write_bytes(b"not an mcap file at all")
    assert main(["show", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a readable MCAP file" in err

    data = dict(TINY, outputs={"animation": False})
    path.write_text(yaml.safe_dump(data))
    quiet = tmp_path / "no_page"
    assert main(["solve", str(path), "--out", str(quiet), "--quiet"]) == 0
    assert (quiet / "trajectory.csv").is_file() and not (quiet / "animation.html").exists()


def test_a_mesh_robot_is_drawn_in_a_gif_by_its_links_capsules(tmp_path):
    """A GIF does not read mesh files: the UR5's meshed links are drawn as their capsules, in their
    colours (more than 100 pixels within 40 levels of the saturated ones in the last frame; grey
    is left out, the 3-D view's panes are grey). Damaged: without
    those capsules (the scene's skeleton emptied) fewer than 10 such pixels remain."""
    from PIL import Image

    from planner.viewer import write_video

    robot = robots.load("example-robot-data:ur5")
    scene = robot_scene(robot)
    traj = swing(robot, T=0.5, n=6, q1=[1.0, -1.0, 1.0, 0.5, 0.5, 0.5])
    colors = np.array(sorted({v.color[:3] for v in scene.visuals if np.ptp(v.color[:3]) > 0.2})) * 255

    def colored(path: Path) -> int:
        im = Image.open(path)
        im.seek(im.n_frames - 1)
        px = np.asarray(im.convert("RGB")).astype(float)
        return int(sum((np.abs(px - c).max(axis=-1) < 40).sum() for c in colors))

    drawn = write_video(tmp_path / "ur5.gif", scene, [Motion("plan", traj)], fps=4, dpi=50, inches=3)
    scene.skeleton = []
    bare = write_video(tmp_path / "bare.gif", scene, [Motion("plan", traj)], fps=4, dpi=50, inches=3)
    assert colored(drawn) > 100 and colored(bare) < 10


def test_a_3_s_swing_up_page_is_under_3_mb(tmp_path):
    """The benchmark's target as a size (benchmarks/viewer.py measures the time): a 3 s motion of
    Spong's Acrobot at 60 frames per second makes a page under 3 MB, plan and closed loop
    overlaid, and its clip lasts the 3 s at 60 frames per second."""
    robot = robots.load("spong_acrobot")
    traj = swing(robot, T=3.0, n=61, q0=[np.pi, 0.0], q1=[0.0, 0.0])
    path = write_animation(
        tmp_path / "a.html", robot_scene(robot), [Motion("closed loop", traj), Motion("plan", traj, 0.4)]
    )
    assert path.stat().st_size < 3e6
    assert _meta(path)["duration"] == pytest.approx(3.0, abs=1e-12) and _meta(path)["fps"] == 60


def test_the_readme_gif_is_the_demo_swing_up():
    """The README's first screen shows docs/spong_swing_up.gif, made by `make demo` from its plan:
    the file the README names exists, and it has the frames of the demo's T = 2.74189 s (the time
    tests/test_swing_up.py asserts) at the GIF's 30 frames per second: round(T x 30) + 1 = 83."""
    from PIL import Image

    readme = (ROOT / "README.md").read_text().splitlines()
    assert any("](docs/spong_swing_up.gif)" in line for line in readme[:12])
    assert Image.open(ROOT / "docs" / "spong_swing_up.gif").n_frames == round(2.74189 * 30) + 1


def test_a_robot_that_cannot_be_drawn_loses_no_plan(tmp_path):
    """A URDF visual that does not parse (a box of size "a b c") makes the scene fail with a
    ValueError; the solve's outputs then leave out the page and the Foxglove scene and say why
    (output._drawable), and the MCAP file is written without them (its plan reads back)."""
    from planner.output import _drawable, _mcap_with_foxglove
    from planner.trajectory import Trajectory as T

    urdf = tmp_path / "bad.urdf"
    urdf.write_text(URDF.replace('size="0.05 0.05 0.5"', 'size="a b c"').replace("MESH", "none.stl"))
    robot = robots.load(str(urdf))
    with pytest.raises(ValueError):
        robot_scene(robot)
    scene, why = _drawable(robot, None)
    assert scene is None and why.startswith("animation.html and the MCAP file's Foxglove scene not written")
    assert "ValueError" in why
    traj = swing(robot, q1=[1.0, 0.5])
    written = _mcap_with_foxglove(traj, None, tmp_path / "t.mcap", traj.knots, {})
    assert list(written) == ["mcap"]
    np.testing.assert_allclose(T.from_mcap(written["mcap"]).q(traj.knots), traj.q(traj.knots), atol=1e-12)
