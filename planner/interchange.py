"""Trajectories in other tools' formats: the RealAIGym double-pendulum benchmark's CSV and a ROS 2
``trajectory_msgs/msg/JointTrajectory`` in an MCAP file (``planner export``; ``planner check
--format realaigym`` reads the first back).

**The RealAIGym CSV** (GitHub repository dfki-ric-underactuated-lab/double_pendulum, at commit
1e8544e6; paths relative to that repository). Their writer (``save_trajectory`` in
``src/python/double_pendulum/utils/csv_trajectory.py``, lines 30-75 and 163) writes a header line
without a comment sign, then ``time,pos1,pos2,vel1,vel2`` and ``tau1,tau2`` and, optionally,
``acc1,acc2``; their reader (the same file, lines 201-215) takes the columns by name with pandas,
so other columns (the gains ``K11..k2`` of their iLQR files) and another order (their
``dircol_1/acrobot_tmotors_swingup_1000Hz.csv`` puts ``acc1, jerk1`` after ``vel1``) are
allowed. Units are SI (rad, rad/s, rad/s^2, N m). ``tau1, tau2`` are the motor torques of both
joints, 0 at the passive one: their plant multiplies them by B = diag(0, 1) for an Acrobot
(``model/plant.py`` lines 110-116) and models friction and damping separately.

**Their angles.** q = 0 hangs straight down and q2 is relative: the elbow is at
(l1 sin q1, -l1 cos q1), y up (``model/plant.py`` lines 137-141), the potential energy is
m1 g (-lc1 cos q1) + m2 g (-l1 cos q1 - lc2 cos(q1 + q2)), least at q = 0 (lines 326-328), and
the gravity term G1 = -(m1 lc1 + m2 l1) g sin q1 - m2 lc2 g sin(q1 + q2) on the right-hand side of
M q'' = G + B tau - C q' (lines 244-247, 375-383; ``symbolic_plant.py`` lines 346-351, 520)
restores q = 0. Their files swing up from (0, 0) to (pi, 0) (``data/trajectories/design_C.1/
model_1.1/acrobot/ilqr_1/trajectory.csv``: pos1 from 0 to 3.14087). The sense of rotation is
the URDF's: ``data/urdfs/design_A.0/model_1.0/double_pendulum.urdf`` has both joint axes +x
(lines 89-90, 143-144), link 1's centre of mass at -z (line 51), and joint 2's frame turned by
-pi about x (line 138), which leaves its axis on +x, with link 2's centre of mass at +z in that
frame (line 105), i.e. below the elbow. So a positive angle is right-handed about the joint axis
in both conventions, and with their joint axis identified with ours (+x there, +y here: a turn of
their world by 90 degrees about the vertical, which gravity does not see) link 1's direction is
-z turned by their q1 there and +z turned by our q1 here. Hence

    pos1 = q1 - pi,  pos2 = q2,  vel = v,  acc = a,  tau = B u  (each joint's motor torque),

not wrapped (the columns stay continuous: our hanging start q1 = pi is their 0; our upright
q1 = 0 is their -pi, the same state as their goal pi). A planar pendulum is its own mirror image,
so the dynamics alone also admit the mirror map pos1 = pi - q1, pos2 = -q2 with v, a and tau
negated; only the joint axis tells the two apart (``tests/test_export.py`` pins the map on a
model written in their URDF's layout, by its centres of mass and by ``pin.rnea``).

**ROS 2.** One ``trajectory_msgs/msg/JointTrajectory`` on ``/joint_trajectory`` (joint names and
one point per sample: positions, velocities, accelerations, effort, time_from_start from the
first sample; header stamp 0, "start now") and one ``sensor_msgs/msg/JointState`` per sample on
``/joint_states`` (log time = time from the first sample), CDR-encoded with ``mcap_ros2``, in
OUR angles (the URDF's joint positions: there is no other convention to map to). ``effort`` is
each joint's input, B u plus the brake torques (0 at a passive joint), not the passive forces
(springs, damping), which a joint exerts itself.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

from ._atomic import write_atomic
from ._csv import numeric_columns, read_rows
from .errors import InputError
from .trajectory import Trajectory, selection_matrix

REALAIGYM_COLUMNS = ("time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2")
"""The columns a RealAIGym trajectory CSV must have; ``acc1, acc2`` are optional."""
REALAIGYM_ACC = ("acc1", "acc2")
PASSIVE_TORQUE_TOLERANCE = 1e-9
"""|tau| [N m] above which a RealAIGym torque column of a joint that is passive in the robot
read into is refused (it would be dropped: the passive joint has no motor)."""


def _inputs(trajectory: Trajectory, times: np.ndarray | None):
    """(samples, each joint's input torque B u + S tau_b) at ``times`` (default: the knots)."""
    s = trajectory.sample(trajectory.knots if times is None else times)
    effort = s.u @ trajectory.B.T
    if trajectory.brakes:
        index = [trajectory.joint_names.index(j) for j in trajectory.brakes]
        effort[:, index] += s.brake
    return s, effort


# ---------------------------------------------------------------------------- RealAIGym CSV
def realaigym_offset(robot) -> float:
    """The offset of RealAIGym's first angle for ``robot``: pos1 = q1 - offset. Theirs is a double
    pendulum of two revolute joints with parallel axes (turning the same way), swinging in the
    vertical plane, with q = 0 hanging down. A robot whose q = 0 points the chain up (ours: its
    centre of mass above the base, against gravity) has offset pi; one whose q = 0 hangs (their
    own URDF's, say) has offset 0.

    Raises:
        InputError: a robot their convention does not describe, naming it and what does not fit.
    """
    from .robots.collision import plane_axes

    label = f"RealAIGym CSV: robot '{robot.name}'"
    if robot.nq != 2 or robot.nv != 2 or not np.all(robot.revolute):
        raise InputError(f"{label} is not two revolute joints ({robot.joint_names})")
    plane = plane_axes(robot)
    g = np.asarray(robot.gravity, dtype=float)
    model, data = robot.model, robot.model.createData()
    J = np.asarray(pin.computeJointJacobians(model, data, np.zeros(2))).reshape(6, 2)
    axes = [J[3:, 0], J[3:, 1]]  # the joints' axes in the world frame
    if plane is None or np.linalg.norm(g) == 0 or abs(g[3 - sum(plane)]) > 1e-9 * np.linalg.norm(g):
        raise InputError(
            f"{label} does not swing in a vertical plane (parallel joint axes, gravity in their plane)"
        )
    if float(axes[0] @ axes[1]) < 0:
        raise InputError(f"{label}: its two joint axes point opposite ways (their q2 turns as q1 does)")
    up = -g / np.linalg.norm(g)
    height = [float(up @ pin.centerOfMass(model, data, np.array(q))) for q in ((0, 0.0), (math.pi, 0))]
    if height[0] > 0 > height[1]:
        return math.pi
    if height[0] < 0 < height[1]:
        return 0.0
    raise InputError(
        f"{label}: neither q = 0 nor q = (pi, 0) hangs it straight down (centre of mass "
        f"{height[0]:+.3g} m and {height[1]:+.3g} m above the base)"
    )


def to_realaigym(
    trajectory: Trajectory, path: str | Path, times: np.ndarray | None = None, offset: float = math.pi
) -> Path:
    """Write ``time,pos1,pos2,vel1,vel2,tau1,tau2,acc1,acc2`` in RealAIGym's angles (module
    docstring: pos1 = q1 - offset, pi for our robots (:func:`realaigym_offset`), the rest
    unchanged; tau = B u), full double precision, atomically. ``times``: default the
    trajectory's knots (for a trajectory read from a CSV, its samples).

    Raises:
        InputError: not two joints (their CSV has pos1, pos2 only), or braked joints (their CSV
            has no brake torque).
    """
    if trajectory.nv != 2:
        raise InputError(
            f"RealAIGym CSV: it holds two joints (pos1, pos2), the trajectory has {trajectory.nv}: "
            f"{trajectory.joint_names}"
        )
    if trajectory.brakes:
        raise InputError(
            f"RealAIGym CSV: it has no brake torques; the trajectory brakes the joints {trajectory.brakes}"
        )
    s, tau = _inputs(trajectory, times)
    pos = s.q.copy()
    pos[:, 0] -= offset
    rows = np.column_stack([s.t, pos, s.v, tau, s.a])
    buffer = io.StringIO()
    buffer.write(",".join(REALAIGYM_COLUMNS + REALAIGYM_ACC) + "\n")
    for row in rows:
        buffer.write(",".join(repr(float(x)) for x in row) + "\n")
    return write_atomic(path, buffer.getvalue())


def _read_columns(path: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    """(header, name -> column) of a CSV with a header row (a leading '#' allowed, as
    ``np.savetxt`` writes one by default); every value a finite number."""
    rows = read_rows(path, "RealAIGym file")
    header = [h.strip() for h in rows[0]]
    if header:
        header[0] = header[0].lstrip("#").strip()
    missing = [c for c in REALAIGYM_COLUMNS if c not in header]
    if missing:
        raise InputError(
            f"RealAIGym file '{path}': missing column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(repr(c) for c in missing)}; the file has {header}; expected "
            f"{','.join(REALAIGYM_COLUMNS)} (acc1, acc2 optional)"
        )
    wanted = [c for c in REALAIGYM_COLUMNS + REALAIGYM_ACC if c in header]
    data = numeric_columns(rows, [header.index(n) for n in wanted], wanted, path, "RealAIGym file")
    return header, {name: data[:, c] for c, name in enumerate(wanted)}


def from_realaigym(
    path: str | Path, joint_names: Sequence[str], actuated: Sequence[str], offset: float = math.pi
) -> Trajectory:
    """Read a RealAIGym trajectory CSV into a :class:`Trajectory` in OUR angles (q1 = pos1 +
    offset, pi for our robots (:func:`realaigym_offset`), q2 = pos2, v = vel; module docstring)
    for a two-joint robot with these joint names (model order) and actuated joints.

    Accelerations: the file's ``acc1, acc2`` where it has both, else the derivative of the
    not-a-knot cubic spline of the sampled velocities (as ``planner check`` derives its own).
    Torques: u = the actuated joints' ``tau`` columns; a passive joint's column must be zero (to
    ``PASSIVE_TORQUE_TOLERANCE``), or the file drives a joint the robot cannot. The trajectory's
    joint torques are the file's ``tau1, tau2`` (no passive-force model).

    Raises:
        InputError: a missing file or column, a non-numeric value, fewer than 2 rows, times that
            do not increase, not two joints, or torque on a passive joint; the message names the
            file and the column or joint.
    """
    path = Path(path)
    joint_names, actuated = list(joint_names), list(actuated)
    if len(joint_names) != 2:
        raise InputError(
            f"RealAIGym file '{path}': it holds two joints (pos1, pos2), the robot has "
            f"{len(joint_names)}: {joint_names}"
        )
    unknown = [j for j in actuated if j not in joint_names]
    if unknown:
        raise InputError(f"RealAIGym file '{path}': actuated joints {unknown} are not among {joint_names}")
    _, col = _read_columns(path)
    t = col["time"]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        raise InputError(
            f"RealAIGym file '{path}': row {int(bad[0]) + 3}, column 'time': times must increase, "
            f"got {t[bad[0] + 1]!r} after {t[bad[0]]!r}"
        )
    q = np.column_stack([col["pos1"] + offset, col["pos2"]])
    v = np.column_stack([col["vel1"], col["vel2"]])
    tau = np.column_stack([col["tau1"], col["tau2"]])
    if all(c in col for c in REALAIGYM_ACC):
        a = np.column_stack([col["acc1"], col["acc2"]])
    else:
        a = CubicSpline(t, v, axis=0)(t, 1)
    for k, joint in enumerate(joint_names):
        worst = float(np.max(np.abs(tau[:, k])))
        if joint not in actuated and worst > PASSIVE_TORQUE_TOLERANCE:
            row = int(np.argmax(np.abs(tau[:, k]))) + 2
            raise InputError(
                f"RealAIGym file '{path}': column 'tau{k + 1}' drives joint '{joint}', which is passive "
                f"(|tau{k + 1}| = {worst:.3g} N m at row {row}); actuated joints: {actuated}"
            )
    u = tau[:, [joint_names.index(j) for j in actuated]]
    return Trajectory.from_samples(
        t,
        q,
        v,
        a,
        u,
        tau=tau,
        joint_names=joint_names,
        actuated=actuated,
        B=selection_matrix(joint_names, actuated),
    )


# ---------------------------------------------------------------------------- ROS 2 MCAP
_RULE = "=" * 80
_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
JOINT_TRAJECTORY_MSGDEF = (
    "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n"
    f"{_RULE}\nMSG: std_msgs/Header\n{_HEADER}"
    f"{_RULE}\nMSG: builtin_interfaces/Time\n{_TIME}"
    f"{_RULE}\nMSG: trajectory_msgs/JointTrajectoryPoint\n"
    "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n"
    "builtin_interfaces/Duration time_from_start\n"
    f"{_RULE}\nMSG: builtin_interfaces/Duration\n{_TIME}"
)
"""``trajectory_msgs/msg/JointTrajectory`` and its dependencies (std_msgs/Header,
builtin_interfaces/Time, trajectory_msgs/JointTrajectoryPoint, builtin_interfaces/Duration) in
the ros2msg concatenated-definition format (the fields only)."""
JOINT_STATE_MSGDEF = (
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
    f"{_RULE}\nMSG: std_msgs/Header\n{_HEADER}"
    f"{_RULE}\nMSG: builtin_interfaces/Time\n{_TIME}"
)
"""``sensor_msgs/msg/JointState`` and its dependencies, in the same format."""
TRAJECTORY_TOPIC = "/joint_trajectory"
JOINT_STATE_TOPIC = "/joint_states"


def _stamp(nanoseconds: int) -> dict[str, int]:
    sec, nanosec = divmod(int(nanoseconds), 1_000_000_000)
    return {"sec": sec, "nanosec": nanosec}


def to_ros_mcap(trajectory: Trajectory, path: str | Path, times: np.ndarray | None = None) -> Path:
    """Write one ``trajectory_msgs/msg/JointTrajectory`` (one point per sample) on
    ``/joint_trajectory`` and a ``sensor_msgs/msg/JointState`` per sample on ``/joint_states``
    (module docstring), CDR in an MCAP file (profile ros2), atomically. Times are taken from the
    first sample and rounded to the nanosecond. ``times``: default the trajectory's knots."""
    from mcap_ros2.writer import Writer

    s, effort = _inputs(trajectory, times)
    offsets = [round((float(t) - float(s.t[0])) * 1e9) for t in s.t]
    points = [
        {
            "positions": s.q[i].tolist(),
            "velocities": s.v[i].tolist(),
            "accelerations": s.a[i].tolist(),
            "effort": effort[i].tolist(),
            "time_from_start": _stamp(ns),
        }
        for i, ns in enumerate(offsets)
    ]
    message = {
        "header": {"stamp": _stamp(0), "frame_id": ""},
        "joint_names": list(trajectory.joint_names),
        "points": points,
    }

    def fill(f) -> None:
        writer = Writer(f)
        schema = writer.register_msgdef("trajectory_msgs/msg/JointTrajectory", JOINT_TRAJECTORY_MSGDEF)
        writer.write_message(TRAJECTORY_TOPIC, schema, message, log_time=0, publish_time=0, sequence=0)
        states = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_MSGDEF)
        for i, ns in enumerate(offsets):
            state = {
                "header": {"stamp": _stamp(ns), "frame_id": ""},
                "name": list(trajectory.joint_names),
                "position": s.q[i].tolist(),
                "velocity": s.v[i].tolist(),
                "effort": effort[i].tolist(),
            }
            writer.write_message(JOINT_STATE_TOPIC, states, state, log_time=ns, publish_time=ns, sequence=i)
        writer.add_metadata(
            "planner",
            {
                "angles": "planner's (models/README.md): the URDF's joint positions",
                "actuated": ",".join(trajectory.actuated),
                "effort": "each joint's input: B u plus brake torques (0 at a passive joint) [N m]",
            },
        )
        writer.finish()

    return write_atomic(path, fill)
