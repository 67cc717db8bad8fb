"""GIF and MP4 animations (planner.viewer.video): frame counts by the documented rule, the drawing
checked against the physics of the pose (a hanging Acrobot is drawn below its base), the strobe
view, several motions, URDF visuals, the 3-D view, and the errors."""

from __future__ import annotations

import math
from pathlib import Path

import imageio_ffmpeg
import matplotlib.animation
import matplotlib.axes
import numpy as np
import pytest
from PIL import Image, ImageSequence

from planner import robots
from planner.errors import InputError
from planner.trajectory import Trajectory
from planner.viewer import video
from planner.viewer.html import Motion
from planner.viewer.scene import robot_scene
from planner.viewer.video import frame_times, write_video

SMALL = {"dpi": 60, "inches": 3.5}
T = 1.0
FPS = 12


def smooth(robot, q0, q1, duration=T, samples=21) -> Trajectory:
    """A rest-to-rest quintic from q0 to q1 (joint-wise), with its exact v and a."""
    t = np.linspace(0.0, duration, samples)
    s = t / duration
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    ddp = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    d = np.asarray(q1, float) - np.asarray(q0, float)
    u = np.zeros((len(t), len(robot.actuated)))
    return Trajectory.of_robot(robot, t, q0 + np.outer(p, d), np.outer(dp, d), np.outer(ddp, d), u)


def frames(path) -> list[np.ndarray]:
    """A GIF's frames as (h, w, 3) uint8 arrays."""
    with Image.open(path) as im:
        return [np.asarray(f.convert("RGB")).copy() for f in ImageSequence.Iterator(im)]


@pytest.fixture(scope="module")
def acrobot():
    robot = robots.load("spong_acrobot")
    return robot, robot_scene(robot), smooth(robot, [math.pi, 0.0], [0.0, 0.0])


@pytest.fixture(scope="module")
def moving(acrobot, tmp_path_factory):
    """The swing-up from hanging (q1 = pi) to upright (q1 = 0), 'moving' view, and its frames."""
    _, scene, traj = acrobot
    path = write_video(
        tmp_path_factory.mktemp("moving") / "swing.gif", scene, [Motion("plan", traj)], fps=FPS, **SMALL
    )
    return path, frames(path)


def near(image: np.ndarray, rgb, tol: int = 40) -> np.ndarray:
    """Pixels within tol (each channel, of 255) of a colour given in [0, 1]."""
    target = np.round(255 * np.asarray(rgb[:3]))
    return np.all(np.abs(image.astype(int) - target) <= tol, axis=-1)


def link_pixels(image: np.ndarray, scene) -> np.ndarray:
    return np.any([near(image, s.color) for s in scene.segments], axis=0)


def drawn(image: np.ndarray) -> int:
    """How many pixels are not the white background."""
    return int(np.count_nonzero(np.any(image < 235, axis=-1)))


def below_base(image: np.ndarray, scene, base_rgb) -> float:
    """The fraction of the links' pixels drawn below the centre row of the base marker."""
    base_rows = np.nonzero(near(image, base_rgb, 30))[0]
    assert len(base_rows) > 4, "the base marker is drawn"
    rows = np.nonzero(link_pixels(image, scene))[0]
    assert len(rows) > 50, "the links are drawn"
    return float(np.mean(rows > base_rows.mean()))


def test_frame_rule():
    """frame_times: N + 1 frames with N = round(T fps / speed), frame k at k speed / fps, the last
    exactly at T (exact equality)."""
    t = frame_times(1.3, 10, 0.7)
    assert len(t) == round(1.3 * 10 / 0.7) + 1 == 20
    assert np.array_equal(t[:-1], np.arange(19) * 0.7 / 10) and t[-1] == 1.3
    assert np.all(np.diff(t) > 0)
    assert len(frame_times(0.0, 30)) == 1


def test_gif_frame_count_and_size(moving):
    """The moving GIF has exactly round(T fps / speed) + 1 frames (read back with PIL), all of one
    even size."""
    path, imgs = moving
    assert path.suffix == ".gif" and not list(path.parent.glob(".*"))  # no temporary file left
    assert len(imgs) == round(T * FPS / 1.0) + 1
    h, w, _ = imgs[0].shape
    assert h % 2 == 0 and w % 2 == 0 and all(f.shape == imgs[0].shape for f in imgs)


@pytest.mark.parametrize("fps, speed", [(10, 0.7), (8, 2.0)])
def test_gif_frame_count_with_speed(acrobot, tmp_path, fps, speed):
    """With speed != 1 the count is still round(T fps / speed) + 1 exactly (20 and 5 frames)."""
    _, scene, traj = acrobot
    path = write_video(
        tmp_path / "s.gif", scene, [Motion("plan", traj)], fps=fps, speed=speed, dpi=40, inches=2
    )
    assert len(frames(path)) == round(T * fps / speed) + 1


def test_robot_at_rest_keeps_every_frame(acrobot, tmp_path):
    """A robot at rest, slowed down (0.2 s at speed 0.1, 30 fps): still round(T fps / speed) + 1 =
    61 frames exactly. Pillow merges identical consecutive GIF frames; the time label, printed to
    enough digits (here 3), keeps them apart."""
    robot, scene, _ = acrobot
    rest = smooth(robot, [math.pi, 0.0], [math.pi, 0.0], duration=0.2)
    path = write_video(
        tmp_path / "rest.gif", scene, [Motion("plan", rest)], fps=30, speed=0.1, dpi=40, inches=2
    )
    assert len(frames(path)) == round(0.2 * 30 / 0.1) + 1 == 61


def test_first_and_last_frames_differ_where_the_robot_moved(acrobot, moving):
    """Every link pixel of the first frame (hanging) has changed in the last (upright) and vice
    versa, beyond 3 % (antialiased edges and the base's neighbourhood); the three corners away
    from the time label hold no robot and are identical (exactly)."""
    _, scene, _ = acrobot
    first, last = moving[1][0], moving[1][-1]
    changed = np.any(first != last, axis=-1)
    for image in (first, last):
        robot = link_pixels(image, scene)
        assert robot.sum() > 100
        assert changed[robot].mean() > 0.97
    for rows, cols in (
        (slice(-12, None), slice(0, 12)),
        (slice(-12, None), slice(-12, None)),
        (slice(0, 12), slice(-12, None)),
    ):
        assert (
            not link_pixels(first, scene)[rows, cols].any() and not link_pixels(last, scene)[rows, cols].any()
        )
        assert np.array_equal(first[rows, cols], last[rows, cols])


MAGENTA = (1.0, 0.0, 1.0)


def test_hanging_is_drawn_below_the_base(acrobot, moving, tmp_path, monkeypatch):
    """Physics of the drawing: at t = 0 (q1 = pi, hanging) at least 95 % of the links' pixels lie
    below the base marker's centre row, at T (q1 = 0, upright) at most 5 %. The base marker is drawn
    in magenta here to be found; the same file with the default colour is the fixture's."""
    _, scene, traj = acrobot
    monkeypatch.setattr(video, "BASE_COLOR", MAGENTA)
    path = write_video(tmp_path / "a.gif", scene, [Motion("plan", traj)], fps=4, **SMALL)
    imgs = frames(path)
    assert below_base(imgs[0], scene, MAGENTA) > 0.95
    assert below_base(imgs[-1], scene, MAGENTA) < 0.05
    assert len(imgs) == round(T * 4) + 1


def test_the_physical_check_sees_a_flipped_drawing(acrobot, tmp_path, monkeypatch):
    """The check above is not vacuous: with the vertical axis flipped (matplotlib's set_ylim given
    its limits the other way round: a damaged mapping), the hanging pose has at most 5 % of its
    link pixels below the base and the upright one at least 95 %. (Negating q1 would not show it:
    q1 = -pi hangs like q1 = pi; reversing the motion in time flips the check too.)"""
    _, scene, traj = acrobot
    monkeypatch.setattr(video, "BASE_COLOR", MAGENTA)
    set_ylim = matplotlib.axes.Axes.set_ylim

    def flipped(self, bottom=None, top=None, **kw):
        return set_ylim(self, top, bottom, **kw)

    with monkeypatch.context() as m:
        m.setattr(matplotlib.axes.Axes, "set_ylim", flipped)
        imgs = frames(write_video(tmp_path / "flip.gif", scene, [Motion("plan", traj)], fps=1, **SMALL))
    assert below_base(imgs[0], scene, MAGENTA) < 0.05
    assert below_base(imgs[-1], scene, MAGENTA) > 0.95

    robot = scene.robot
    reverse = smooth(robot, [0.0, 0.0], [math.pi, 0.0])
    imgs = frames(write_video(tmp_path / "rev.gif", scene, [Motion("plan", reverse)], fps=1, **SMALL))
    assert below_base(imgs[0], scene, MAGENTA) < 0.05
    assert below_base(imgs[-1], scene, MAGENTA) > 0.95


def test_mp4_reads_back(acrobot, moving, tmp_path):
    """An MP4 (H.264 by imageio-ffmpeg's ffmpeg) read back with imageio_ffmpeg.read_frames: the
    same frame count and size as the GIF, and its first frame within 6 grey levels (mean absolute
    difference) of the GIF's (both lossy)."""
    _, scene, traj = acrobot
    path = write_video(tmp_path / "swing.mp4", scene, [Motion("plan", traj)], fps=FPS, **SMALL)
    assert path.is_file() and not list(tmp_path.glob(".*"))
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    raw = list(reader)
    gif = moving[1]
    h, w, _ = gif[0].shape
    assert tuple(meta["size"]) == (w, h)
    assert len(raw) == len(gif) == round(T * FPS) + 1
    first = np.frombuffer(raw[0], dtype=np.uint8).reshape(h, w, 3)
    assert np.mean(np.abs(first.astype(int) - gif[0].astype(int))) < 6


def test_strobe_keeps_earlier_poses(acrobot, moving, tmp_path):
    """The strobe view has the moving view's frame count; its last frame (the stroboscopic
    picture) has at least twice the moving view's last frame's drawn pixels, and its first frame
    matches the moving view's first within 2 % of the drawn pixels."""
    _, scene, traj = acrobot
    path = write_video(
        tmp_path / "strobe.gif", scene, [Motion("plan", traj)], view="strobe", fps=FPS, **SMALL
    )
    strobe, still = frames(path), moving[1]
    assert len(strobe) == len(still)
    assert drawn(strobe[-1]) > 2 * drawn(still[-1])
    assert abs(drawn(strobe[0]) - drawn(still[0])) < 0.02 * drawn(still[0])


def test_two_motions_overlaid(acrobot, tmp_path):
    """A plan and a 'closed loop' at opacity 0.4 ending elsewhere: the last frame shows the plan's
    links in their colour and the other's faded (the link colour at 40 % over white, within 25
    levels), and a legend names both."""
    robot, scene, traj = acrobot
    other = smooth(robot, [math.pi, 0.0], [math.pi / 2, 0.0], duration=0.8)
    motions = [Motion("plan", traj), Motion("closed loop", other, 0.4)]
    imgs = frames(write_video(tmp_path / "two.gif", scene, motions, fps=4, **SMALL))
    assert len(imgs) == round(T * 4) + 1  # the longer motion sets the length
    last = imgs[-1]
    faded = 0.4 * np.asarray(scene.segments[1].color[:3]) + 0.6
    assert near(last, scene.segments[1].color).sum() > 50
    assert near(last, faded, 25).sum() > 50


VISUALS = """<?xml version="1.0"?>
<robot name="vis2">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 0.25"/><mass value="1"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.25"/><geometry><box size="0.1 0.1 0.5"/></geometry>
      <material name="red"><color rgba="0.9 0.1 0.1 1"/></material></visual>
  </link>
  <link name="l2">
    <inertial><origin xyz="0 0 0.2"/><mass value="1"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.03" length="0.2"/></geometry>
      <material name="green"><color rgba="0.1 0.7 0.1 1"/></material></visual>
    <visual><origin xyz="0 0 0.45"/><geometry><sphere radius="0.06"/></geometry>
      <material name="blue"><color rgba="0.1 0.1 0.9 1"/></material></visual>
    <visual><origin xyz="0 0 0.3"/><geometry><mesh filename="part.stl"/></geometry>
      <material name="yellow"><color rgba="0.9 0.8 0.1 1"/></material></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit effort="10" lower="-10" upper="10" velocity="10"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
    <origin xyz="0 0 0.5"/><limit effort="10" lower="-10" upper="10" velocity="10"/></joint>
</robot>
"""
STL = """solid p
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.05 0 0
vertex 0 0.05 0
endloop
endfacet
endsolid p
"""


@pytest.mark.parametrize("planar", [True, False])
def test_urdf_visuals(tmp_path, planar):
    """URDF visuals are drawn in their colours (box, cylinder, sphere, and a mesh as its link's
    capsule, from its joint to twice its centre of mass here: at least 10 pixels each within 40
    levels), in the 2-D view of a planar robot (joint axes y: the x-z
    plane) and in the 3-D view when the second joint turns about x."""
    text = (
        VISUALS
        if planar
        else VISUALS.replace('<axis xyz="0 1 0"/>\n    <origin', '<axis xyz="1 0 0"/>\n    <origin')
    )
    (tmp_path / "vis.urdf").write_text(text)
    (tmp_path / "part.stl").write_text(STL)
    robot = robots.load(str(tmp_path / "vis.urdf"))
    scene = robot_scene(robot, urdf_dir=tmp_path)
    assert sorted(v.kind for v in scene.visuals) == ["box", "cylinder", "mesh", "sphere"]
    traj = smooth(robot, [0.0, 0.3], [1.0, -1.0], duration=0.5)
    imgs = frames(write_video(tmp_path / "v.gif", scene, [Motion("plan", traj)], fps=4, **SMALL))
    assert len(imgs) == 3
    for v in scene.visuals:
        assert near(imgs[-1], v.color).sum() >= 10, v.kind


def test_three_d_view(tmp_path):
    """A non-planar robot (the Furuta pendulum) is drawn in 3-D: frame count by the rule, both
    links' colours present in the last frame (at least 20 pixels each), and the frames differ."""
    robot = robots.load(str(Path(__file__).parent / "urdf" / "furuta.urdf"))
    scene = robot_scene(robot)
    traj = smooth(robot, [0.0, math.pi], [math.pi / 2, 0.0], duration=0.5)
    imgs = frames(write_video(tmp_path / "f.gif", scene, [Motion("plan", traj)], fps=6, **SMALL))
    assert len(imgs) == round(0.5 * 6) + 1
    for s in scene.segments:
        assert near(imgs[-1], s.color).sum() >= 20
    assert np.any(imgs[0] != imgs[-1])


@pytest.mark.parametrize(
    "name, kw, expected",
    [
        ("a.avi", {}, "'.avi'; expected one of .gif, .mp4"),
        ("a", {}, "expected one of .gif, .mp4"),
        ("a.gif", {"view": "sideways"}, "unknown view 'sideways'; expected one of moving, strobe"),
        ("a.gif", {"fps": 0}, "fps must be a positive number"),
        ("a.mp4", {"speed": -1.0}, "speed must be a positive number"),
    ],
)
def test_bad_arguments(acrobot, tmp_path, name, kw, expected):
    """An unknown suffix or view, or a non-positive fps or speed, raises InputError naming what
    was expected, and writes nothing."""
    _, scene, traj = acrobot
    with pytest.raises(InputError, match=expected.replace(".", r"\.").replace("(", r"\(")):
        write_video(tmp_path / name, scene, [Motion("plan", traj)], **kw)
    assert list(tmp_path.iterdir()) == []


def test_wrong_robot_and_no_motion(acrobot, tmp_path):
    """A trajectory of another robot, or no motion at all, raises InputError."""
    _, scene, _ = acrobot
    paa = robots.load("planar_paa")
    with pytest.raises(InputError, match="has 3 positions"):
        write_video(tmp_path / "a.gif", scene, [Motion("plan", smooth(paa, [0, 0, 0], [1, 1, 1]))])
    with pytest.raises(InputError, match="no trajectory"):
        write_video(tmp_path / "a.gif", scene, [])


def test_failure_keeps_the_old_file(acrobot, tmp_path, monkeypatch):
    """A failure while frames are written leaves the existing file as it was (byte for byte) and
    no temporary file."""
    _, scene, traj = acrobot
    target = tmp_path / "keep.gif"
    target.write_bytes(b"old")

    def broken(self, **kw):
        raise RuntimeError("disk full")

    monkeypatch.setattr(matplotlib.animation.PillowWriter, "grab_frame", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        write_video(target, scene, [Motion("plan", traj)], fps=2, **SMALL)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.gif"]
