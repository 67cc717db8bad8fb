"""``planner export`` and ``planner check --format realaigym`` (issue 17, item 5): a plan in the
RealAIGym double-pendulum CSV (their angles) and as a ROS 2 JointTrajectory in an MCAP file.

One real plan (the shipped Spong swing-up, about 6 s) is solved per module and written as
``planner solve`` writes it (1 ms samples); the convention itself is pinned on a model written
in the layout of RealAIGym's URDF, by physics (where its links are, its inverse dynamics), not by
restating the map."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

import planner
from planner.cli import main
from planner.errors import InputError
from planner.interchange import from_realaigym, to_realaigym, to_ros_mcap
from planner.robot import Robot
from planner.robots import serial_chain
from planner.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[1]
SPONG = ROOT / "problems" / "spong_acrobot_min_time.yaml"
COLUMNS = ["time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2", "acc1", "acc2"]


@pytest.fixture(scope="module")
def spong(tmp_path_factory):
    """(problem, result directory, its trajectory.csv read back) of the shipped Spong swing-up,
    written at the problem's sample period as ``planner solve`` writes it."""
    result = planner.plan(planner.Problem.from_yaml(SPONG))
    assert result.solved, result.reason
    out = tmp_path_factory.mktemp("spong")
    traj = result.trajectory
    traj.to_csv(out / "trajectory.csv", traj.uniform_times(result.problem.outputs.sample_period))
    return result.problem, out, Trajectory.from_csv(out / "trajectory.csv")


def _read(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open() as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _write(path: Path, header: list[str], data: np.ndarray, sep: str = ",") -> Path:
    lines = [sep.join(header)] + [sep.join(repr(float(x)) for x in row) for row in data]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_round_trip_ours_realaigym_ours_is_exact(spong, tmp_path):
    """ours -> RealAIGym -> ours on the Spong plan's 2743 samples gives back t, q, v, a and u to
    1e-12 (absolute, SI): the file holds repr(float) and the map is a shift by pi. The file has
    their header, tau1 = 0 exactly at the passive shoulder and tau2 = u (the motor torque, not
    our tau with the joint's damping)."""
    _, _, ours = spong
    path = to_realaigym(ours, tmp_path / "theirs.csv")
    header, data = _read(path)
    assert header == COLUMNS
    back = from_realaigym(path, ours.joint_names, ours.actuated)
    a, b = ours.sample(ours.knots), back.sample(back.knots)
    assert len(b.t) == len(a.t) == 2743
    for name in ("t", "q", "v", "a", "u"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-12, err_msg=name)
    assert np.all(data[:, COLUMNS.index("tau1")] == 0.0)
    np.testing.assert_array_equal(data[:, COLUMNS.index("tau2")], a.u[:, 0])


# ---------------------------------------------------------------------------- the convention
M, L, LC, J = (1.0, 1.0), (1.0, 2.0), (0.5, 1.0), (0.083, 0.33)  # Spong's links (book Table 3.1)


def _their_layout_urdf() -> str:
    """A double pendulum in the layout of RealAIGym's URDF (data/urdfs/design_A.0/model_1.0/
    double_pendulum.urdf: joint axes +x, links below their joints at q = 0, joint 2's frame
    turned by -pi about x with link 2's centre of mass at +z in it), with Spong's links."""

    def inertial(z: float, m: float, j: float) -> str:
        return (
            f'<inertial><origin xyz="0 0 {z!r}" rpy="0 0 0"/><mass value="{m!r}"/>'
            f'<inertia ixx="{j!r}" ixy="0" ixz="0" iyy="{j!r}" iyz="0" izz="{j!r}"/></inertial>'
        )

    limit = '<limit lower="-20" upper="20" effort="0" velocity="0"/>'  # revolute: nq = 1 in Pinocchio
    return f"""<robot name="their_layout">
  <link name="base_link"/>
  <link name="link1">{inertial(-LC[0], M[0], J[0])}</link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>{limit}
  </joint>
  <link name="link2">{inertial(LC[1], M[1], J[1])}</link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 {-L[0]!r}" rpy="{-math.pi!r} 0 0"/><axis xyz="1 0 0"/>{limit}
  </joint>
</robot>"""


def _coms(model, data, q) -> np.ndarray:
    pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
    return np.array([data.oMi[j].act(model.inertias[j].lever) for j in (1, 2)])


def test_the_map_is_pinned_by_a_model_in_their_urdf_layout(tmp_path):
    """Exported columns describe the same physical arm in RealAIGym's model (their URDF's layout,
    Spong's links): (1) our hanging rest (pi, 0) becomes their (0, 0) exactly, the state of least
    potential energy of their model (against a 1-degree grid of both angles); (2) at every row of
    200 random states, both links' centres of mass from their model's positions equal ours to
    1e-12 m, once their world is turned a quarter turn about the vertical so that their joint
    axis (+x) is ours (+y); (3) their model's pin.rnea at the row's pos, vel, acc equals the row's
    tau1, tau2 (our pin.rnea, the arm fully actuated) to 1e-11 N m (1e-12 relative). The mirror
    map (pos1 = pi - q1, pos2 = -q2) fits the dynamics as well but puts the links on the other
    side (> 0.5 m off): the joint axis, not the physics, decides the sense of rotation."""
    theirs = pin.buildModelFromXML(_their_layout_urdf())
    theirs.gravity.linear = np.array([0.0, 0.0, -9.81])
    their_data = theirs.createData()
    ours = Robot.from_urdf(serial_chain(2, list(M), list(L), list(LC), list(J), passive=[]), gravity=9.81)
    our_data = ours.model.createData()
    rng = np.random.default_rng(17)
    n = 200
    t = np.arange(n) * 0.01
    q = rng.uniform(-2 * math.pi, 2 * math.pi, (n, 2))
    q[0] = (math.pi, 0.0)
    v, a = rng.uniform(-8.0, 8.0, (n, 2)), rng.uniform(-40.0, 40.0, (n, 2))
    v[0] = a[0] = 0.0
    tau = np.array([pin.rnea(ours.model, our_data, *x) for x in zip(q, v, a, strict=True)])
    traj = Trajectory.of_robot(ours, t, q, v, a, tau, passive_torque=False)
    header, data = _read(to_realaigym(traj, tmp_path / "theirs.csv"))
    col = {h: data[:, [header.index(f"{h}1"), header.index(f"{h}2")]] for h in ("pos", "vel", "acc", "tau")}

    assert col["pos"][0].tolist() == [0.0, 0.0]
    grid = np.radians(np.arange(0.0, 360.0, 1.0))
    energy = [pin.computePotentialEnergy(theirs, their_data, np.array([x, y])) for x in grid for y in grid]
    lowest = min(energy)
    assert pin.computePotentialEnergy(theirs, their_data, col["pos"][0]) <= lowest + 1e-12

    quarter = pin.utils.rotate("z", math.pi / 2)  # their +x -> our +y
    for k in range(n):
        turned = _coms(theirs, their_data, col["pos"][k]) @ quarter.T
        np.testing.assert_allclose(turned, _coms(ours.model, our_data, q[k]), rtol=0, atol=1e-12)
        tau_theirs = pin.rnea(theirs, their_data, col["pos"][k], col["vel"][k], col["acc"][k])
        np.testing.assert_allclose(tau_theirs, col["tau"][k], rtol=0, atol=1e-11)
    mirror = np.column_stack([math.pi - q[:, 0], -q[:, 1]])
    k = 1
    np.testing.assert_allclose(
        pin.rnea(theirs, their_data, mirror[k], -v[k], -a[k]), -col["tau"][k], rtol=0, atol=1e-11
    )
    off = np.abs(_coms(theirs, their_data, mirror[k]) @ quarter.T - _coms(ours.model, our_data, q[k]))
    assert off.max() > 0.5


# ---------------------------------------------------------------------------- the command line
def test_an_exported_plan_read_back_passes_planner_check(spong, capsys):
    """`planner export RESULT_DIR --format realaigym` writes trajectory_realaigym.csv next to the
    plan's CSV (exit 0), and `planner check FILE --format realaigym` on the shipped Spong problem
    passes every item (exit 0; the check's own tolerances, Tolerances), at the file's 2743 samples."""
    problem, out, _ = spong
    assert main(["export", str(out), "--format", "realaigym", "--problem", str(SPONG)]) == 0
    file = out / "trajectory_realaigym.csv"
    assert str(file) in capsys.readouterr().out
    assert main(["check", str(file), "--problem", str(SPONG), "--format", "realaigym"]) == 0
    table = capsys.readouterr().out
    assert f"check of {file} (2743 samples)" in table and "FAIL" not in table


def test_a_realaigym_file_missing_a_column_is_bad_input(spong, tmp_path, capsys):
    """Without its vel2 column the exported file is bad input: exit 2 and one line on stderr
    naming the file and the column; so is the check's --columns with --format realaigym."""
    _, _, ours = spong
    header, data = _read(to_realaigym(ours, tmp_path / "theirs.csv"))
    keep = [i for i, h in enumerate(header) if h != "vel2"]
    damaged = _write(tmp_path / "damaged.csv", [header[i] for i in keep], data[:, keep])
    assert main(["check", str(damaged), "--problem", str(SPONG), "--format", "realaigym"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing column 'vel2'" in err[0] and str(damaged) in err[0]
    args = ["check", str(tmp_path / "theirs.csv"), "--problem", str(SPONG), "--format", "realaigym"]
    assert main([*args, "--columns", "q1=pos1"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_angles_written_without_their_map_fail_the_check(spong, tmp_path, capsys):
    """A file with our angles in pos1, pos2 (their map skipped: q = 0 up, not down) is read as
    the arm turned by pi: `planner check --format realaigym` fails (exit 1), the initial state by
    pi rad (q1 = 2 pi where the problem starts at pi; printed to 4 digits, tolerance 1e-6) and
    the passive residual (gravity reversed: > 1 N m against 2e-2)."""
    _, _, ours = spong
    header, data = _read(to_realaigym(ours, tmp_path / "theirs.csv"))
    skipped = data.copy()
    skipped[:, header.index("pos1")] += math.pi
    file = _write(tmp_path / "skipped.csv", header, skipped)
    assert main(["check", str(file), "--problem", str(SPONG), "--format", "realaigym"]) == 1
    captured = capsys.readouterr()
    fails = captured.err.strip().splitlines()
    assert all(line.startswith("planner check: FAIL ") for line in fails)
    initial = next(line for line in fails if "FAIL initial state:" in line)
    assert float(initial.split(": ")[2].split()[0]) == pytest.approx(math.pi, rel=1e-3)  # printed %.3e
    residual = next(line for line in fails if "FAIL passive residual:" in line)
    assert float(residual.split(": ")[2].split()[0]) > 1.0


def test_the_ros_mcap_holds_one_joint_trajectory_of_every_sample(spong, capsys):
    """`planner export RESULT_DIR --format ros` writes trajectory_ros.mcap (profile ros2): one
    trajectory_msgs/msg/JointTrajectory on /joint_trajectory, decoded by mcap_ros2, with the
    joint names and one point per sample (2743) whose positions, velocities, accelerations
    equal the CSV's q, v, a exactly (float64 in CDR), whose effort is B u (0 at the passive
    shoulder, u at the elbow) and whose time_from_start is the sample time to 1 ns; and one
    sensor_msgs/msg/JointState per sample on /joint_states with the same positions."""
    _, out, ours = spong
    assert main(["export", str(out / "trajectory.csv"), "--format", "ros"]) == 0
    capsys.readouterr()
    s = ours.sample(ours.knots)
    with (out / "trajectory_ros.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        decoded = list(reader.iter_decoded_messages())
    trajectory = [(sc, m) for sc, ch, _, m in decoded if ch.topic == "/joint_trajectory"]
    states = [m for _, ch, _, m in decoded if ch.topic == "/joint_states"]
    assert len(trajectory) == 1
    schema, message = trajectory[0]
    assert schema.name == "trajectory_msgs/msg/JointTrajectory"
    assert list(message.joint_names) == ["joint1", "joint2"]
    assert len(message.points) == len(s.t) == 2743
    for name, values in (("positions", s.q), ("velocities", s.v), ("accelerations", s.a)):
        np.testing.assert_array_equal(np.array([getattr(p, name) for p in message.points]), values, name)
    effort = np.array([p.effort for p in message.points])
    np.testing.assert_array_equal(effort, np.column_stack([np.zeros(len(s.t)), s.u[:, 0]]))
    stamps = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in message.points])
    np.testing.assert_allclose(stamps, s.t, rtol=0, atol=1e-9)
    assert len(states) == len(s.t)
    np.testing.assert_array_equal(np.array([m.position for m in states]), s.q)


def test_a_three_link_trajectory_is_refused_for_realaigym(tmp_path, capsys):
    """RealAIGym's CSV holds two joints: a three-link trajectory raises InputError naming its
    joints (to_realaigym, from_realaigym), and `planner export` of its CSV exits 2 with one line
    saying so; the ROS export takes any number of joints (3 per point)."""
    t = np.linspace(0.0, 1.0, 5)
    q = np.outer(t, [1.0, 2.0, 3.0])
    names = ["joint1", "joint2", "joint3"]
    traj = Trajectory.from_samples(
        t, q, np.ones_like(q), np.zeros_like(q), np.zeros((5, 2)),
        joint_names=names, actuated=["joint2", "joint3"], B=np.eye(3)[:, 1:],
    )  # fmt: skip
    with pytest.raises(InputError, match=r"two joints .* has 3: \['joint1', 'joint2', 'joint3'\]"):
        to_realaigym(traj, tmp_path / "x.csv")
    with pytest.raises(InputError, match=r"robot has 3: \['joint1', 'joint2', 'joint3'\]"):
        from_realaigym(tmp_path / "x.csv", names, ["joint2"])
    assert not (tmp_path / "x.csv").exists()
    traj.to_csv(tmp_path / "three.csv")
    assert main(["export", str(tmp_path / "three.csv"), "--format", "realaigym"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "joint3" in err[0] and "two joints" in err[0]
    to_ros_mcap(traj, tmp_path / "three.mcap")
    with (tmp_path / "three.mcap").open("rb") as f:
        (_, _, _, message), *_ = make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
    assert len(message.points) == 5 and len(message.points[-1].positions) == 3


def test_their_layouts_are_read_by_column_name(tmp_path):
    """Files laid out as RealAIGym writes them are read by column name, as their pandas reader
    does: a '# ' header, ', ' separators, acc and jerk columns between the others (their dircol
    file's order) and extra gain columns. With acc1, acc2 the accelerations are the file's
    (exactly); without them, the derivative of the cubic spline of the velocities (exact for a
    velocity quadratic in time: 1e-9 rad/s^2 at 1e-2 s samples). A torque on the passive joint
    is refused, naming the column and the joint."""
    t = np.linspace(0.0, 1.0, 101)
    pos1, pos2 = 0.5 * t**2 + t**3 / 3, -(t**2)
    vel1, vel2 = t + t**2, -2 * t
    acc1, acc2 = 1 + 2 * t, -2 * np.ones_like(t)
    zeros = np.zeros_like(t)
    header = ["# time", "pos1", "vel1", "acc1", "jerk1", "tau1"]
    header += ["pos2", "vel2", "acc2", "jerk2", "tau2", "K11"]
    data = np.column_stack([t, pos1, vel1, acc1, zeros, zeros, pos2, vel2, acc2, zeros, np.sin(t), zeros])
    file = _write(tmp_path / "dircol.csv", header, data, sep=", ")
    traj = from_realaigym(file, ["shoulder", "elbow"], ["elbow"])
    s = traj.sample(traj.knots)
    np.testing.assert_allclose(s.q, np.column_stack([pos1 + math.pi, pos2]), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(s.a, np.column_stack([acc1, acc2]))
    np.testing.assert_array_equal(s.u[:, 0], np.sin(t))
    no_acc = [i for i, h in enumerate(header) if not h.startswith("acc")]
    file = _write(tmp_path / "no_acc.csv", [header[i] for i in no_acc], data[:, no_acc])
    derived = from_realaigym(file, ["shoulder", "elbow"], ["elbow"]).sample(t)
    np.testing.assert_allclose(derived.a, np.column_stack([acc1, acc2]), rtol=0, atol=1e-9)
    with pytest.raises(InputError, match=r"column 'tau2' drives joint 'elbow', which is passive"):
        from_realaigym(file, ["shoulder", "elbow"], ["shoulder"])


def test_the_offset_follows_the_robot_and_refuses_what_is_not_a_double_pendulum(spong, tmp_path, capsys):
    """pos1 = q1 - offset: pi for a robot upright at q = 0 (Spong's, example-robot-data's double
    pendulum), 0 for one hanging at q = 0 (RealAIGym's own URDF, in the zoo: their angles are its
    angles, and a round trip through the file is exact, 1e-12 rad); refused with an InputError
    naming the robot: a horizontal arm (no gravity in its plane), the Furuta pendulum (axes not
    parallel), one joint. `planner export --problem` of the horizontal book 4.2 arm exits 2."""
    from planner import robots
    from planner.interchange import realaigym_offset

    assert realaigym_offset(robots.load("spong_acrobot")) == math.pi
    assert realaigym_offset(robots.load("example-robot-data:double_pendulum")) == math.pi
    theirs = robots.load(str(ROOT / "tests" / "zoo" / "realaigym_acrobot.urdf"))
    assert realaigym_offset(theirs) == 0.0
    for name, why in (
        ("planar_acrobot", "vertical plane"),
        (str(ROOT / "tests" / "urdf" / "furuta.urdf"), "vertical plane"),
        ("single_link", "two revolute joints"),
    ):
        with pytest.raises(InputError, match=why):
            realaigym_offset(robots.load(name))

    _, out, ours = spong
    path = to_realaigym(ours, tmp_path / "theirs.csv", offset=0.0)
    back = from_realaigym(path, ours.joint_names, ours.actuated, offset=0.0)
    np.testing.assert_allclose(back.q(back.knots), ours.q(ours.knots), rtol=0, atol=1e-12)

    planar = ROOT / "problems" / "book_4_2_planar_acrobot.yaml"
    assert main(["export", str(out), "--format", "realaigym", "--problem", str(planar)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "planar_acrobot" in err and "vertical plane" in err
