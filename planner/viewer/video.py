"""Animations for papers and READMEs: a GIF or an MP4 of one or more motions of a robot, drawn with
matplotlib (Agg) from the geometry of :mod:`planner.viewer.scene`.

What is drawn:

* a planar robot (:func:`planner.robots.collision.plane_axes` finds its plane) in 2-D, in that
  plane, the first plane axis to the right and the second up, with equal scales; any other robot
  in a 3-D view (``mpl_toolkits.mplot3d``), z up;
* the links without URDF visuals as capsules (2-D: the exact outline of each capsule between its
  two end points, in the scene's segment colours; 3-D: thick lines with round ends);
* the URDF visuals: a box or a cylinder as its silhouette (2-D: the convex hull of its projected
  corners or rims; 3-D: its wire frame), a sphere as a disc, a capsule as a capsule; a link drawn
  by a mesh (whose vertices are not read) as its capsules, in the mesh's colour
  (:attr:`RobotScene.skeleton`: its joint to its child joints);
* the joints as white dots, the fixed base as a dark square, the obstacles as grey patches (2-D: a
  prism's polygon, a sphere's and a cuboid's outline seen along the plane's normal; 3-D: their
  surfaces);
* the time in the top-left corner (the trajectory's time since its start, and the playback speed
  when it is not 1), and a legend of the motions when there are several: the first is usually the
  plan (solid), the others drawn with their :class:`~planner.viewer.html.Motion` opacity.

The view holds every drawn point of every frame of every motion, with a margin (obstacles are
clipped by it).

Frames (both views): frame k shows trajectory time ``min(k speed / fps, T)`` after each motion's
start, for k = 0 ... N with N = round(T fps / speed), T the longest motion's duration: N + 1 frames,
the last one exactly at T (a shorter motion holds its last pose). ``view="moving"`` draws the pose
at each frame; ``view="strobe"`` also keeps earlier poses, faded, at ``ghosts`` evenly spaced
frames, so the motion builds up and the last frame is a stroboscopic picture (like
``strobe.png`` of :mod:`planner.plot`, in the links' colours). Every frame carries its own time
label, so no two consecutive frames are identical (GIF writers merge identical frames).

GIF frames last ``int(1000 / fps)`` ms (the format counts hundredths of a second: 30 fps plays at
about 33 fps), and a GIF's frames are held in memory until it is written (3 bytes a pixel: prefer
MP4 for long motions); an MP4 is H.264 (yuv420p) written by the ffmpeg of the ``imageio-ffmpeg``
wheel, streamed. Either is written to a temporary file beside ``path``, then renamed over it.
"""

from __future__ import annotations

import contextlib
import math
import numbers
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .._atomic import move_into_place
from ..errors import InputError
from .scene import RobotScene, Visual

VIEWS = ("moving", "strobe")
SUFFIXES = (".gif", ".mp4")
MAX_FRAMES = 20000
GHOST_ALPHA = 0.28
"""opacity of the faded poses of the strobe view (times the motion's opacity)"""
OBSTACLE_COLOR = (0.55, 0.55, 0.55)
BASE_COLOR = (0.2, 0.2, 0.2)
_RING = 24
"""points on a drawn circle (rims of cylinders, sphere outlines)"""


def frame_times(duration: float, fps: float, speed: float = 1.0) -> np.ndarray:
    """The trajectory times [s] since the start shown by the frames (see the module's doc)."""
    n = int(round(duration * fps / speed))
    if n + 1 > MAX_FRAMES:
        raise InputError(
            f"video: {n + 1} frames for {duration:g} s at fps={fps:g} and speed={speed:g}; "
            f"at most {MAX_FRAMES} are written (raise speed or lower fps)"
        )
    t = np.minimum(np.arange(n + 1) * speed / fps, duration)
    t[-1] = duration
    return t


# ---------------------------------------------------------------------------------- geometry
@dataclass
class _Part:
    """One drawn part of the robot along a motion: 'poly' (2-D polygon), 'line' (a thick line with
    round ends: 2-D or 3-D) or 'wire' (3-D polylines); ``coords[k]`` its points at frame k."""

    kind: str
    color: tuple[float, float, float]
    alpha: float
    radius: float
    coords: list = field(default_factory=list)


@dataclass
class _Track:
    """One motion sampled at the frame times."""

    label: str
    opacity: float
    parts: list[_Part]
    joints: np.ndarray
    """(n, joints, d) joint origins, d = 2 (planar) or 3"""


def _circle(center: np.ndarray, r: float, n: int = _RING) -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.asarray(center)[None, :2] + r * np.column_stack([np.cos(a), np.sin(a)])


def _capsule_outline(a: np.ndarray, b: np.ndarray, r: float, n: int = 12) -> np.ndarray:
    """The outline (2n, 2) of the 2-D capsule of radius r between a and b."""
    d = b - a
    angle = math.atan2(d[1], d[0]) if float(np.hypot(*d)) > 1e-12 else 0.0
    arc = np.linspace(0.0, math.pi, n)
    ta, tb = angle + math.pi / 2 + arc, angle - math.pi / 2 + arc
    return np.vstack(
        [a + r * np.column_stack([np.cos(ta), np.sin(ta)]), b + r * np.column_stack([np.cos(tb), np.sin(tb)])]
    )


def _hull(points: np.ndarray) -> np.ndarray:
    """The convex hull (counter-clockwise, k x 2) of 2-D points (Andrew's monotone chain)."""
    pts = np.unique(np.round(points, 12), axis=0)
    if len(pts) < 3:
        return pts

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-1] - out[-2], p - out[-2]
                if ax * by - ay * bx > 0:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _local_wire(v: Visual) -> list[np.ndarray]:
    """A visual's wire frame (not a mesh's): polylines (k, 3) in its own frame."""
    if v.kind == "box":
        hx, hy, hz = (0.5 * s for s in v.size)
        c = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
        return [c[[i, j]] for i, j in edges]
    ring = _circle(np.zeros(2), 1.0, _RING)
    ring = np.vstack([ring, ring[:1]])
    if v.kind in ("cylinder", "capsule"):
        r, length = v.size
        rims = [np.column_stack([r * ring, np.full(len(ring), z)]) for z in (-length / 2, length / 2)]
        sides = [np.array([[r * x, r * y, -length / 2], [r * x, r * y, length / 2]]) for x, y in ring[:-1:6]]
        return rims + sides
    if v.kind == "sphere":
        r = v.size[0]
        zeros = np.zeros(len(ring))
        return [
            r * np.column_stack([ring[:, 0], ring[:, 1], zeros]),
            r * np.column_stack([ring[:, 0], zeros, ring[:, 1]]),
            r * np.column_stack([zeros, ring[:, 0], ring[:, 1]]),
        ]
    raise InputError(f"video: no wire frame for a {v.kind} visual (link '{v.link}')")


def _transform(M: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ M[:3, :3].T + M[:3, 3]


def _joint_origins(robot, qs: np.ndarray) -> np.ndarray:
    model = robot.model
    data = model.createData()
    out = np.empty((len(qs), model.njoints - 1, 3))
    for n, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        for j in range(1, model.njoints):
            out[n, j - 1] = data.oMi[j].translation
    return out


def base_points(robot) -> np.ndarray:
    """World positions (k, 3) of the fixed base: the placements of the joints on the world."""
    model = robot.model
    pts = [model.jointPlacements[j].translation for j in range(1, model.njoints) if model.parents[j] == 0]
    return np.array(pts).reshape(-1, 3)


def _track(
    scene: RobotScene, motion, times: np.ndarray, plane: tuple[int, int] | None, width: float
) -> _Track:
    traj = motion.trajectory
    qs = np.asarray(traj.q(float(traj.t0) + times), dtype=float).reshape(len(times), -1)
    if qs.shape[1] != scene.robot.nq:
        raise InputError(
            f"video: trajectory '{motion.label}' has {qs.shape[1]} positions, robot "
            f"'{scene.robot.name}' has {scene.robot.nq}"
        )
    axes = list(plane) if plane is not None else [0, 1, 2]
    n = len(times)
    parts: list[_Part] = []
    ends = scene.segment_ends(qs)
    mesh_color = {v.link: v.color for v in scene.visuals if v.kind == "mesh"}
    skeleton = [
        (tuple(mesh_color[c.link][:3]), float(mesh_color[c.link][3]), c.radius, k)
        for k, c in enumerate(scene.skeleton)
    ]
    bones = scene.skeleton_ends(qs)
    for rgb, alpha, radius, k in skeleton:  # a mesh link: its capsules (meshes are not read)
        if plane is not None:
            coords = [_capsule_outline(bones[f, k, 0][axes], bones[f, k, 1][axes], radius) for f in range(n)]
            parts.append(_Part("poly", rgb, alpha, radius, coords))
        else:
            parts.append(_Part("line", rgb, alpha, radius, [bones[f, k] for f in range(n)]))
    for s, seg in enumerate(scene.segments):
        rgb, alpha = tuple(seg.color[:3]), float(seg.color[3])
        if plane is not None:
            coords = [
                _capsule_outline(ends[k, s, 0][axes], ends[k, s, 1][axes], seg.radius) for k in range(n)
            ]
            parts.append(_Part("poly", rgb, alpha, seg.radius, coords))
        else:
            parts.append(_Part("line", rgb, alpha, seg.radius, [ends[k, s] for k in range(n)]))
    if scene.visuals:
        poses = scene.visual_poses(qs)
        for i, v in enumerate(scene.visuals):
            if v.kind == "mesh":
                continue  # drawn as its link's capsules above
            rgb, alpha = tuple(v.color[:3]), float(v.color[3])
            wire = _local_wire(v)
            world = [[_transform(poses[k, i], w) for w in wire] for k in range(n)]
            if plane is None:
                parts.append(_Part("wire", rgb, alpha, width, world))
            elif v.kind == "sphere":
                coords = [_circle(poses[k, i, :3, 3][axes], v.size[0]) for k in range(n)]
                parts.append(_Part("poly", rgb, alpha, 0.0, coords))
            elif v.kind == "capsule":
                r, length = v.size
                tips = [
                    _transform(poses[k, i], np.array([[0, 0, -length / 2], [0, 0, length / 2]]))
                    for k in range(n)
                ]
                coords = [_capsule_outline(p[0, axes], p[1, axes], r) for p in tips]
                parts.append(_Part("poly", rgb, alpha, 0.0, coords))
            else:
                coords = [_hull(np.vstack(w)[:, axes]) for w in world]
                parts.append(_Part("poly", rgb, alpha, 0.0, coords))
    joints = _joint_origins(scene.robot, qs)[:, :, axes]
    return _Track(motion.label, float(motion.opacity), parts, joints)


def _bounds(tracks: Sequence[_Track], base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The lowest and highest coordinates of every drawn point of the robot in every frame."""
    pts = [base, *(t.joints.reshape(-1, base.shape[1]) for t in tracks)]
    lo, hi = [np.min(np.vstack(pts), axis=0)], [np.max(np.vstack(pts), axis=0)]
    for t in tracks:
        for p in t.parts:
            for c in p.coords:
                arr = np.vstack(c) if isinstance(c, list) else np.asarray(c)
                grow = p.radius if p.kind == "line" else 0.0
                lo.append(arr.min(axis=0) - grow)
                hi.append(arr.max(axis=0) + grow)
    return np.min(lo, axis=0), np.max(hi, axis=0)


def _obstacle_box(ob) -> tuple[np.ndarray, np.ndarray]:
    """An obstacle's lowest and highest world coordinates (3,)."""
    if ob.kind == "sphere":
        return ob.center - ob.size[0], ob.center + ob.size[0]
    if ob.kind == "cuboid":
        h = 0.5 * np.asarray(ob.size, dtype=float)
        return ob.center - h, ob.center + h
    vertices, _ = ob.triangles()
    return vertices.min(axis=0), vertices.max(axis=0)


def view_box(
    tracks: Sequence[_Track], base: np.ndarray, obstacles: Sequence, axes: Sequence[int]
) -> tuple[np.ndarray, np.ndarray]:
    """What the view holds: the robot in every frame, and the obstacles as far as they lie within
    half the robot's extent of it (farther parts are clipped)."""
    lo, hi = _bounds(tracks, base)
    size = float(np.max(hi - lo))
    far_lo, far_hi = lo - 0.5 * size, hi + 0.5 * size
    for ob in obstacles:
        olo, ohi = (b[list(axes)] for b in _obstacle_box(ob))
        if np.all(olo <= far_hi) and np.all(ohi >= far_lo):
            lo, hi = np.minimum(lo, np.maximum(olo, far_lo)), np.maximum(hi, np.minimum(ohi, far_hi))
    return lo, hi


# ---------------------------------------------------------------------------------- drawing
class _Planar:
    """The 2-D view in the robot's plane."""

    def __init__(self, fig, scene, tracks, plane, base, inches, dpi, margin=0.06):
        from matplotlib.patches import Circle, Polygon, Rectangle

        self.Polygon = Polygon
        lo, hi = view_box(tracks, base, scene.obstacles, plane)
        span = hi - lo
        size = max(float(span.max()), 0.1 * scene.reach(), 1e-3)
        lo, hi = lo - margin * size, hi + margin * size
        hi[1] += 0.04 * size  # room for the time label
        span = np.maximum(hi - lo, 0.5 * size)
        mid = 0.5 * (lo + hi)
        aspect = float(np.clip(span[0] / span[1], 0.5, 2.0))
        w, h = (inches, inches / aspect) if aspect >= 1 else (inches * aspect, inches)
        wpx, hpx = 2 * max(8, round(w * dpi / 2)), 2 * max(8, round(h * dpi / 2))
        fig.set_size_inches(wpx / dpi, hpx / dpi)
        scale = min(wpx / span[0], hpx / span[1])  # pixels per metre
        half = 0.5 * np.array([wpx, hpx]) / scale
        self.ax = ax = fig.add_axes((0, 0, 1, 1))
        ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
        ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
        ax.set_aspect("equal")
        ax.set_axis_off()
        self.points_per_m = scale * 72.0 / dpi
        a, b = plane
        for ob in scene.obstacles:
            style = dict(fc=OBSTACLE_COLOR, ec=(0.4, 0.4, 0.4), lw=0.8, alpha=0.85, zorder=1)
            if ob.kind == "sphere":
                ax.add_patch(Circle((ob.center[a], ob.center[b]), ob.size[0], **style))
            elif ob.kind == "cuboid":
                sa, sb = ob.size[a], ob.size[b]
                ax.add_patch(Rectangle((ob.center[a] - sa / 2, ob.center[b] - sb / 2), sa, sb, **style))
            else:
                ax.add_patch(Polygon(np.asarray(ob.vertices)[:, [a, b]], closed=True, **style))
        self.radius = min(
            [p.radius for t in tracks for p in t.parts if p.radius > 0] or [0.03 * scene.reach()]
        )
        ms = 2 * self.radius * self.points_per_m
        ax.plot(base[:, 0], base[:, 1], "s", color=BASE_COLOR, ms=1.5 * ms, zorder=30)
        self.joint_ms = 0.9 * ms

    def pose(self, track: _Track, alpha: float, zorder: float, joints: bool) -> list:
        out = []
        for p in track.parts:
            if p.kind == "poly":
                artist = self.Polygon(p.coords[0], closed=True, fc=p.color, ec="none", lw=0, zorder=zorder)
                self.ax.add_patch(artist)
            else:
                lw = 2 * p.radius * self.points_per_m
                (artist,) = self.ax.plot(
                    [], [], "-", color=p.color, lw=lw, solid_capstyle="round", zorder=zorder
                )
            artist.set_alpha(p.alpha * alpha)
            out.append(artist)
        if joints:
            (dots,) = self.ax.plot(
                [], [], "o", ls="none", mfc="white", mec=(0.15, 0.15, 0.15), mew=0.8, ms=self.joint_ms
            )
            dots.set_alpha(alpha)
            dots.set_zorder(zorder + 0.5)
            out.append(dots)
        return out

    def update(self, artists: list, track: _Track, k: int) -> None:
        for artist, p in zip(artists, track.parts, strict=False):
            c = p.coords[k]
            if p.kind == "poly":
                artist.set_xy(c)
            else:
                artist.set_data(c[:, 0], c[:, 1])
        if len(artists) > len(track.parts):
            artists[-1].set_data(track.joints[k, :, 0], track.joints[k, :, 1])


class _Spatial:
    """The 3-D view of a robot that does not move in a plane."""

    def __init__(self, fig, scene, tracks, base, inches, dpi):
        from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

        self.Line3DCollection = Line3DCollection
        px = 2 * max(8, round(inches * dpi / 2))
        fig.set_size_inches(px / dpi, px / dpi)
        self.ax = ax = fig.add_axes((0, 0, 1, 1), projection="3d")
        lo, hi = view_box(tracks, base, scene.obstacles, (0, 1, 2))
        mid, half = 0.5 * (lo + hi), 0.5 * max(float((hi - lo).max()), 0.1 * scene.reach()) * 1.05
        for i in range(3):
            getattr(ax, f"set_{'xyz'[i]}lim")(mid[i] - half, mid[i] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x [m]", fontsize=7)
        ax.set_ylabel("y [m]", fontsize=7)
        ax.set_zlabel("z [m]", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.view_init(elev=20, azim=-60)
        # the cube of side 2 half fills roughly 0.55 of the figure's width once projected
        self.points_per_m = 0.55 * px / (2 * half) * 72.0 / dpi
        style = dict(facecolor=OBSTACLE_COLOR, edgecolor=(0.4, 0.4, 0.4), linewidths=0.3, alpha=0.5)
        for ob in scene.obstacles:
            if ob.kind == "sphere":
                u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 16), np.linspace(0, np.pi, 9))
                r = ob.size[0]
                ax.plot_surface(
                    ob.center[0] + r * np.cos(u) * np.sin(v),
                    ob.center[1] + r * np.sin(u) * np.sin(v),
                    ob.center[2] + r * np.cos(v),
                    color=OBSTACLE_COLOR,
                    alpha=0.5,
                    linewidth=0,
                )
                continue
            if ob.kind == "cuboid":
                h = 0.5 * np.asarray(ob.size)
                c = (
                    np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
                    + ob.center
                )
                faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
                polys = [c[f] for f in faces]
            else:
                vertices, triangles = ob.triangles()
                polys = [vertices[t] for t in triangles]
            ax.add_collection3d(Poly3DCollection(polys, **style))
        ax.scatter(base[:, 0], base[:, 1], base[:, 2], marker="s", color=BASE_COLOR, s=30, depthshade=False)

    def _lw(self, r: float) -> float:
        return float(np.clip(2 * r * self.points_per_m, 1.5, 14.0))

    def pose(self, track: _Track, alpha: float, zorder: float, joints: bool) -> list:
        out = []
        for p in track.parts:
            if p.kind == "wire":
                artist = self.Line3DCollection(p.coords[0], colors=[p.color], linewidths=1.2)
                self.ax.add_collection3d(artist, autolim=False)
            else:
                (artist,) = self.ax.plot(
                    [], [], [], "-", color=p.color, lw=self._lw(p.radius), solid_capstyle="round"
                )
            artist.set_alpha(p.alpha * alpha)
            out.append(artist)
        if joints:
            (dots,) = self.ax.plot([], [], [], "o", ls="none", mfc="white", mec=(0.15, 0.15, 0.15), ms=4)
            dots.set_alpha(alpha)
            out.append(dots)
        return out

    def update(self, artists: list, track: _Track, k: int) -> None:
        for artist, p in zip(artists, track.parts, strict=False):
            c = p.coords[k]
            if p.kind == "wire":
                artist.set_segments(c)
            else:
                artist.set_data_3d(c[:, 0], c[:, 1], c[:, 2])
        if len(artists) > len(track.parts):
            j = track.joints[k]
            artists[-1].set_data_3d(j[:, 0], j[:, 1], j[:, 2])


# ---------------------------------------------------------------------------------- writing
def _writer(suffix: str, fps: float):
    from matplotlib.animation import FFMpegWriter, PillowWriter

    if suffix == ".gif":
        return PillowWriter(fps=fps), None
    try:
        import imageio_ffmpeg
    except ImportError as exc:  # pragma: no cover - a dependency of the package
        raise InputError(f"video: writing MP4 needs the 'imageio-ffmpeg' package ({exc})") from None
    exe = imageio_ffmpeg.get_ffmpeg_exe()
    return FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"]), exe


def _check(path: Path, view: str, fps: float, speed: float, ghosts: int, motions) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(
            f"video '{path}': unknown file type '{path.suffix}'; expected one of {', '.join(SUFFIXES)}"
        )
    if view not in VIEWS:
        raise InputError(f"video: unknown view '{view}'; expected one of {', '.join(VIEWS)}")
    for name, value in (("fps", fps), ("speed", speed)):
        if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0):
            raise InputError(f"video: {name} must be a positive number, not {value!r}")
    if not (isinstance(ghosts, int) and ghosts >= 2):
        raise InputError(f"video: ghosts must be an integer of at least 2, not {ghosts!r}")
    if not motions:
        raise InputError("video: no trajectory to draw")
    return suffix


def write_video(
    path: str | Path,
    scene: RobotScene,
    motions: Sequence,
    *,
    view: str = "moving",
    fps: float = 30,
    speed: float = 1.0,
    dpi: float = 100,
    inches: float = 5.0,
    ghosts: int = 24,
    title: str = "",
) -> Path:
    """Write an animation of ``motions`` (atomically) and return its path.

    Args:
        path: the file: ``.gif`` (matplotlib's PillowWriter) or ``.mp4`` (H.264 by ffmpeg).
        scene: the robot's drawn geometry (:func:`planner.viewer.scene.robot_scene`).
        motions: :class:`planner.viewer.html.Motion` (label, trajectory, opacity), drawn in order.
        view: 'moving' (the pose at each frame) or 'strobe' (earlier poses kept, faded).
        fps: frames per second of the video.
        speed: trajectory seconds per video second.
        dpi: pixels per inch of the frames.
        inches: the frame's longer side (2-D: the other side follows the drawing's aspect ratio,
            within 1:2 and 2:1) [in]; frame sizes in pixels are even.
        ghosts: how many faded poses the strobe view keeps over the whole motion.
        title: written before the time label.

    Raises:
        InputError: an unknown suffix or view, a non-positive fps or speed, no motion, a
            trajectory that does not fit the robot, or too many frames.
    """
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from ..robots.collision import plane_axes

    path = Path(path)
    suffix = _check(path, view, fps, speed, ghosts, motions)
    duration = max(float(m.trajectory.tf) - float(m.trajectory.t0) for m in motions)
    times = frame_times(duration, fps, speed)
    plane = plane_axes(scene.robot)
    width = 0.03 * scene.reach()
    tracks = [_track(scene, m, times, plane, width) for m in motions]
    base = base_points(scene.robot)
    base = base[:, list(plane)] if plane is not None else base

    fig = Figure(dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    if plane is not None:
        drawer = _Planar(fig, scene, tracks, plane, base, inches, dpi)
    else:
        drawer = _Spatial(fig, scene, tracks, base, inches, dpi)
    current = [drawer.pose(t, t.opacity, 10 + 2 * i, joints=True) for i, t in enumerate(tracks)]
    if len(tracks) > 1:
        handles = [
            Line2D([], [], color=(t.parts[0].color if t.parts else BASE_COLOR), alpha=t.opacity, lw=3)
            for t in tracks
        ]
        fig.legend(handles, [t.label for t in tracks], loc="upper right", fontsize=8, frameon=False)
    step = speed / fps
    decimals = min(6, max(2, math.ceil(math.log10(2 / step))))  # consecutive labels differ
    extra = "" if speed == 1 else f"  ({speed:g}x)"
    label = fig.text(0.02, 0.98, "", ha="left", va="top", fontsize=9, color="black", zorder=40)
    keep = set(np.unique(np.round(np.linspace(0, len(times) - 1, ghosts)).astype(int)).tolist())

    writer, exe = _writer(suffix, fps)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        with matplotlib.rc_context({"animation.ffmpeg_path": exe} if exe else {}):
            writer.setup(fig, tmp, dpi)
            try:
                for k, t in enumerate(times):
                    if view == "strobe" and k in keep:
                        for i, track in enumerate(tracks):
                            drawer.update(
                                drawer.pose(track, GHOST_ALPHA * track.opacity, 3 + i, False), track, k
                            )
                    for artists, track in zip(current, tracks, strict=True):
                        drawer.update(artists, track, k)
                    label.set_text(f"{title + '   ' if title else ''}t = {t:.{decimals}f} s{extra}")
                    writer.grab_frame()
            except BaseException:
                with contextlib.suppress(Exception):  # ends ffmpeg; the first error is the one raised
                    writer.finish()
                raise
            writer.finish()
        move_into_place(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
