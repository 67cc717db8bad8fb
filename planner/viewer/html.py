"""``animation.html``: one self-contained file that plays a plan (and its closed loop) in 3-D.

The 3-D view is MeshCat's browser viewer (three.js inside it), read from the ``meshcat`` Python
package and written into the file, with the scene sent to it as MeshCat's own msgpack commands
(``set_object``, ``set_property``, ``set_animation``), each embedded in the file: nothing is
fetched, no server runs, and the file works opened from disk. MeshCat was chosen because it is
the viewer robotics people already use with Pinocchio, it ships its bundle on PyPI, and it has
animation clips (play, pause, a time scrubber and a speed) built in; a viewer of our own would
re-write that on a vendored three.js.

Beside the view: the torques against time with a cursor that follows the animation, the
controls (play/pause, time, speed) and the notes of the scene (meshes not found).
The page exposes ``window.planner`` (the scene's part paths, the duration, ``seek(t)``,
``play()``, ``project(point)``: a world point's pixel) for the tests that drive it in a browser.
"""

from __future__ import annotations

import base64
import html
import io
import json
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .._atomic import write_atomic
from ..errors import InputError
from .scene import RobotScene, quaternion_xyzw

FPS = 60
"""animation frames per second of trajectory time (the clip interpolates between them)"""
MAX_FRAMES = 6000


@dataclass(frozen=True)
class Motion:
    """One trajectory to draw: its label ('plan', 'closed loop', ...), the trajectory, and how it
    is drawn (opacity 1 is solid)."""

    label: str
    trajectory: object
    opacity: float = 1.0


def _meshcat():
    try:
        with warnings.catch_warnings():  # meshcat's server module imports a deprecated pyzmq loop
            warnings.simplefilter("ignore", DeprecationWarning)
            import umsgpack
            from meshcat import animation, commands, geometry
            from meshcat.path import Path as MPath
    except ImportError as exc:  # pragma: no cover - a dependency of the package
        raise InputError(f"the animation needs the 'meshcat' package ({exc})") from None
    return umsgpack, animation, commands, geometry, MPath


def _bundle() -> str:
    return resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text()


def _color(rgb) -> int:
    r, g, b = (int(round(255 * float(c))) for c in rgb[:3])
    return (r << 16) + (g << 8) + b


_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
"""Rotation +90 degrees about x: three.js cylinders lie along y; URDF's along z."""


def _axis_pose(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """The pose of a y-axis cylinder from a to b (rotation y -> b - a, at the midpoint), its length."""
    d = b - a
    length = float(np.linalg.norm(d))
    y = d / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    M = np.eye(4)
    M[:3, 0], M[:3, 1], M[:3, 2], M[:3, 3] = x, y, z, 0.5 * (a + b)
    return M, length


def _sample_times(trajectory, fps: int) -> np.ndarray:
    t0, tf = float(trajectory.t0), float(trajectory.tf)
    n = int(min(MAX_FRAMES, max(2, np.ceil((tf - t0) * fps) + 1)))
    return np.linspace(t0, tf, n)


def _camera(scene: RobotScene) -> list[float]:
    """The camera's position in MeshCat's camera frame (three.js: y up; world z = its y)."""
    from ..robots.collision import plane_axes

    d = 2.0 * scene.reach()
    plane = plane_axes(scene.robot)
    world = np.array([0.9, -1.2, 0.8])
    if plane is not None:
        n = 3 - sum(plane)
        world = np.zeros(3)
        world[n] = -1.0 if n == 1 else 1.0
        if n == 2:
            world[1] = -0.35
    world = d * world / np.linalg.norm(world)
    return [float(world[0]), float(world[2]), float(-world[1])]


def scene_commands(scene: RobotScene, motions: Sequence[Motion], fps: int = FPS) -> tuple[list[bytes], dict]:
    """MeshCat's commands (msgpack bytes) that build and animate the scene, and what the page
    tells its tests: the part paths by motion, the duration, the number of obstacles."""
    umsgpack, animation, commands, geometry, MPath = _meshcat()
    root = MPath(("planner",))
    out: list[bytes] = []

    def send(cmd) -> None:
        out.append(umsgpack.packb(cmd.lower()))

    def material(rgba, opacity):
        return geometry.MeshLambertMaterial(color=_color(rgba), opacity=float(rgba[3]) * opacity)

    for prop, path in (("visible", ("Grid",)), ("visible", ("Axes",))):
        send(commands.SetProperty(prop, False, MPath(path)))
    send(
        commands.SetProperty("position", _camera(scene), MPath(("Cameras", "default", "rotated", "<object>")))
    )
    for i, ob in enumerate(scene.obstacles):
        path = root.append(f"obstacles/{i}")
        mat = geometry.MeshLambertMaterial(color=0x8A8A8A, opacity=0.8)
        M = np.eye(4)
        M[:3, 3] = ob.center
        if ob.kind == "sphere":
            geo = geometry.Sphere(ob.size[0])
        elif ob.kind == "cuboid":
            geo = geometry.Box(list(ob.size))
        else:
            vertices, faces = ob.triangles()
            geo = geometry.TriangularMeshGeometry(vertices, faces)
            M = np.eye(4)
        send(commands.SetObject(geo, mat, path))
        send(commands.SetTransform(M, path))

    clip = animation.Animation(default_framerate=fps)
    parts: dict[str, list[str]] = {}
    duration = 0.0
    for m, motion in enumerate(motions):
        traj = motion.trajectory
        times = _sample_times(traj, fps)
        duration = max(duration, float(times[-1] - times[0]))
        frames = (times - times[0]) * fps
        qs = np.asarray(traj.q(times), dtype=float).reshape(len(times), -1)
        if qs.shape[1] != scene.robot.nq:
            raise InputError(
                f"animation: trajectory '{motion.label}' has {qs.shape[1]} positions, robot "
                f"'{scene.robot.name}' has {scene.robot.nq}"
            )
        base = root.append(f"motion{m}")
        names: list[str] = []
        tracks: list[tuple[MPath, np.ndarray, np.ndarray | None]] = []
        poses = scene.visual_poses(qs) if scene.visuals else np.zeros((len(qs), 0, 4, 4))
        for k, v in enumerate(scene.visuals):
            path = base.append(f"{v.link}/visual{k}")
            if v.kind == "box":
                geo = geometry.Box(list(v.size))
            elif v.kind == "sphere":
                geo = geometry.Sphere(v.size[0])
            elif v.kind == "cylinder":
                geo = geometry.Cylinder(v.size[1], v.size[0])
            elif v.kind == "capsule":
                geo = geometry.Cylinder(v.size[1], v.size[0])
                for e, sign in enumerate((-1.0, 1.0)):  # its two round ends
                    ball = base.append(f"{v.link}/visual{k}/end{e}")
                    sphere = geometry.Sphere(v.size[0])
                    send(commands.SetObject(sphere, material(v.color, motion.opacity), ball))
                    shift = np.eye(4)
                    shift[2, 3] = sign * v.size[1] / 2
                    tracks.append((ball, poses[:, k] @ shift, None))
                    names.append(ball.lower())
            else:
                suffix = v.mesh.suffix.lower()
                loader = {".stl": geometry.StlMeshGeometry, ".obj": geometry.ObjMeshGeometry}
                geo = loader.get(suffix, geometry.DaeMeshGeometry).from_file(str(v.mesh))
            send(commands.SetObject(geo, material(v.color, motion.opacity), path))
            pose = poses[:, k] @ _Y_TO_Z if v.kind in ("cylinder", "capsule") else poses[:, k]
            scale = np.tile(np.asarray(v.scale, float), (len(qs), 1)) if v.kind == "mesh" else None
            tracks.append((path, pose, scale))
            names.append(path.lower())
        ends = scene.segment_ends(qs)
        for k, seg in enumerate(scene.segments):
            mat = material(seg.color, motion.opacity)
            rod = base.append(f"{seg.link}/capsule{k}/rod")
            send(commands.SetObject(geometry.Cylinder(1.0, seg.radius), mat, rod))
            pose = np.empty((len(qs), 4, 4))
            scale = np.ones((len(qs), 3))
            for n in range(len(qs)):
                pose[n], scale[n, 1] = _axis_pose(ends[n, k, 0], ends[n, k, 1])
            scale[:, 1] = np.maximum(scale[:, 1], 1e-9)
            tracks.append((rod, pose, scale))
            names.append(rod.lower())
            for e in range(2):
                ball = base.append(f"{seg.link}/capsule{k}/end{e}")
                send(commands.SetObject(geometry.Sphere(seg.radius), mat, ball))
                pose = np.tile(np.eye(4), (len(qs), 1, 1))
                pose[:, :3, 3] = ends[:, k, e]
                tracks.append((ball, pose, None))
                names.append(ball.lower())
        for path, pose, scale in tracks:
            c = clip.clips.setdefault(path, animation.AnimationClip(fps=fps))
            for n, frame in enumerate(frames):
                c.set_property(float(frame), "position", "vector3", [float(x) for x in pose[n, :3, 3]])
                turn = list(quaternion_xyzw(pose[n, :3, :3]))
                c.set_property(float(frame), "quaternion", "quaternion", turn)
                if scale is not None:
                    c.set_property(float(frame), "scale", "vector3", [float(x) for x in scale[n]])
        parts[motion.label] = names
    send(commands.SetAnimation(clip, play=False, repetitions=1))
    return out, {"parts": parts, "duration": duration, "fps": fps, "obstacles": len(scene.obstacles)}


def _torque_svg(motions: Sequence[Motion], duration: float) -> tuple[str, list[float]]:
    """The actuator torques of every motion against time, as SVG text, and the plot area's
    horizontal extent in figure fractions (for the time cursor)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2, 3.2), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    styles = ["-", "--", ":", "-."]
    for m, motion in enumerate(motions):
        traj = motion.trajectory
        times = _sample_times(traj, FPS)
        u = np.asarray(traj.u(times), dtype=float).reshape(len(times), -1)
        for j, name in enumerate(traj.actuated):
            ax.plot(times - times[0], u[:, j], styles[m % 4], color=f"C{j}", label=f"{name} ({motion.label})")
    ax.set_xlim(0.0, max(duration, 1e-9))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque [N m]")
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    box = ax.get_position()
    buffer = io.StringIO()
    fig.savefig(buffer, format="svg")
    text = buffer.getvalue()
    text = text[text.index("<svg") :]
    return text, [float(box.x0), float(box.x1)]


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; font-family: sans-serif; display: flex; height: 100vh; }}
#view {{ flex: 1 1 auto; min-width: 0; height: 100vh; overflow: hidden; }}
#side {{ flex: 0 0 540px; padding: 10px; overflow-y: auto; font-size: 13px; }}
#plot {{ position: relative; }}
#plot svg {{ width: 100%; height: auto; display: block; }}
#cursor {{ position: absolute; top: 4%; bottom: 14%; width: 2px; background: #c0392b; left: 0; }}
.controls {{ margin: 8px 0; }}
.controls input[type=range] {{ width: 60%; vertical-align: middle; }}
</style>
</head>
<body>
<div id="view"></div>
<div id="side">
<h3 style="margin:4px 0">{title}</h3>
<div>{info}</div>
<div class="controls">
<button id="play">play</button>
<input id="time" type="range" min="0" max="{duration}" step="0.001" value="0">
<span id="clock">0.000 s</span>
<label>speed <select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option>
<option>2</option><option>4</option></select></label>
</div>
<div id="plot">{svg}<div id="cursor"></div></div>
<ul>{notes}</ul>
</div>
<script>{bundle}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("view"));
var commands = {commands};
function b64(s) {{ var b = atob(s), a = new Uint8Array(b.length);
  for (var i = 0; i < b.length; i++) a[i] = b.charCodeAt(i); return a; }}
for (var i = 0; i < commands.length; i++) viewer.handle_command_bytearray(b64(commands[i]));
var meta = {meta};
var plotBox = meta.plot_box;
var slider = document.getElementById("time"), clock = document.getElementById("clock");
var cursor = document.getElementById("cursor"), button = document.getElementById("play");
function show(t) {{
  slider.value = t; clock.textContent = t.toFixed(3) + " s";
  var f = plotBox[0] + (plotBox[1] - plotBox[0]) * (meta.duration > 0 ? t / meta.duration : 0);
  cursor.style.left = (100 * f) + "%";
}}
window.planner = {{
  parts: meta.parts, duration: meta.duration,
  time: function () {{ return viewer.animator.time; }},
  seek: function (t) {{
    var an = viewer.animator; an.pause();
    an.actions.forEach(function (a) {{ a.play(); a.paused = true;
      a.time = Math.max(0, Math.min(a.getClip().duration, t)); }});
    an.mixer.update(0); an.display_progress(t); show(t); viewer.set_dirty(); }},
  play: function () {{
    var an = viewer.animator, t = an.time >= meta.duration - 1e-9 ? 0 : an.time;
    an.actions.forEach(function (a) {{ a.play(); a.paused = false; a.time = t; }});
    an.play(); }},
  pause: function () {{ viewer.animator.pause(); }},
  playing: function () {{ return viewer.animator.playing; }},
  project: function (p) {{
    var v = new MeshCat.THREE.Vector3(p[0], p[1], p[2]).applyMatrix4(viewer.scene.matrixWorld)
      .project(viewer.camera);
    var r = viewer.renderer.domElement.getBoundingClientRect();
    return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height]; }},
  found: function (path) {{
    var node = viewer.scene_tree, names = path.split("/").filter(Boolean).concat(["<object>"]);
    for (var i = 0; i < names.length && node !== undefined; i++) node = node.children[names[i]];
    return node !== undefined && node.object.isMesh === true; }}
}};
button.onclick = function () {{ if (viewer.animator.playing) planner.pause(); else planner.play(); }};
slider.oninput = function () {{ planner.seek(parseFloat(slider.value)); }};
document.getElementById("speed").onchange = function (e) {{
  viewer.animator.mixer.timeScale = parseFloat(e.target.value); }};
var wasPlaying = false;
(function tick() {{
  var playing = viewer.animator.playing;
  if (playing || wasPlaying) show(viewer.animator.time);  // and once more when it stops: at its end
  wasPlaying = playing;
  button.textContent = viewer.animator.playing ? "pause" : "play";
  requestAnimationFrame(tick);
}})();
planner.seek(0);
</script>
</body>
</html>
"""


def animation_html(
    scene: RobotScene, motions: Sequence[Motion], *, title: str = "planner", info: Sequence[str] = ()
) -> str:
    """The page's text (see the module's doc)."""
    if not motions:
        raise InputError("animation: no trajectory to draw")
    packed, meta = scene_commands(scene, motions)
    svg, box = _torque_svg(motions, meta["duration"])
    meta["plot_box"] = box
    encoded = [base64.b64encode(c).decode("ascii") for c in packed]
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in scene.notes)
    return _PAGE.format(
        title=html.escape(title),
        info="<br>".join(html.escape(line) for line in info),
        duration=f"{meta['duration']:.6f}",
        svg=svg,
        notes=notes,
        bundle=_bundle().replace("</script", "<\\/script"),
        commands=json.dumps(encoded),
        meta=json.dumps(meta).replace("</", "<\\/"),
    )


def write_animation(
    path: str | Path,
    scene: RobotScene,
    motions: Sequence[Motion],
    *,
    title: str = "planner",
    info: Sequence[str] = (),
) -> Path:
    """Write ``animation.html`` (atomically) and return its path."""
    return write_atomic(Path(path), animation_html(scene, motions, title=title, info=info))
