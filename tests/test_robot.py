"""The robot layer: book closed forms, physics invariants, joint options, locking, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import planner
from planner import robots
from planner.errors import RobotError
from planner.robots import BUILTIN

TWO_LINK = [n for n, spec in BUILTIN.items() if len(spec.links) == 2 and n != "inertia_wheel_pendulum"]


@pytest.mark.parametrize("name", TWO_LINK)
def test_mass_matrix_and_potential_match_book_2_17(name):
    """Book (2.17): m11 = a1 + a2 + 2 a3 cos q2, m12 = a2 + a3 cos q2, m22 = a2, and
    P = a4 cos q1 + a5 cos(q1 + q2) (vertical robots; zero for horizontal ones). The URDF angles
    are the book's angles (identity map, models/README.md). Tolerance 1e-12 absolute."""
    spec = BUILTIN[name]
    robot = robots.load(name)
    c = spec.book_coefficients()
    rng = np.random.default_rng(1)
    for q in rng.uniform(-np.pi, np.pi, (50, 2)):
        M = np.asarray(robot.casadi.mass_matrix(q))
        book = np.array(
            [
                [c["a1"] + c["a2"] + 2 * c["a3"] * np.cos(q[1]), c["a2"] + c["a3"] * np.cos(q[1])],
                [c["a2"] + c["a3"] * np.cos(q[1]), c["a2"]],
            ]
        )
        np.testing.assert_allclose(M, book, atol=1e-12, rtol=0)
        P = float(robot.casadi.potential_energy(q))
        P_book = 0.0 if spec.planar else c["a4"] * np.cos(q[0]) + c["a5"] * np.cos(q[0] + q[1])
        assert P == pytest.approx(P_book, abs=1e-12)


def test_spong_acrobot_upright_energy_is_book_value():
    """Book 3.1: E0 = a4 + a5 = 24.5 J for Table 3.1's Acrobot at g = 9.8 (q = 0 is upright)."""
    robot = robots.load("spong_acrobot")
    assert robot.energy(np.zeros(2), np.zeros(2)) == pytest.approx(24.5, abs=1e-12)
    tip, _ = robot.frame_placement_numeric(np.zeros(2), "tip")
    np.testing.assert_allclose(tip, [0, 0, 3.0], atol=1e-15)


def test_book_acrobot_3_2_coefficients():
    """Digest check for Table 3.2 at g = 9.8: a4 = 0.16057, a5 = 0.08428, E0 = 0.2449 J."""
    c = BUILTIN["book_acrobot_3_2"].book_coefficients()
    assert c["a4"] == pytest.approx(0.16057, abs=5e-6)
    assert c["a5"] == pytest.approx(0.08428, abs=5e-6)
    assert c["a4"] + c["a5"] == pytest.approx(0.2449, abs=5e-5)


def test_inertia_wheel_pendulum_matches_book_2_11():
    """Book (2.11): m11 = m1 Lc1^2 + m2 L1^2 + J1 + J2, m12 = m22 = J2, gravity torque
    -M0 sin q1 with M0 = (m1 Lc1 + m2 L1) g on the pendulum joint, none on the wheel."""
    spec = BUILTIN["inertia_wheel_pendulum"]
    (m1, l1, c1, j1), (m2, _, _, j2) = ((k.mass, k.length, k.com, k.inertia) for k in spec.links)
    robot = robots.load("inertia_wheel_pendulum")
    for q in np.random.default_rng(2).uniform(-np.pi, np.pi, (20, 2)):
        M = np.asarray(robot.casadi.mass_matrix(q))
        np.testing.assert_allclose(M, [[m1 * c1**2 + m2 * l1**2 + j1 + j2, j2], [j2, j2]], atol=1e-14)
        g = np.asarray(robot.casadi.gravity(q)).ravel()
        M0 = (m1 * c1 + m2 * l1) * spec.gravity
        # Pinocchio's generalized gravity is the torque gravity demands: tau_g = -M0 sin q1.
        np.testing.assert_allclose(g, [-M0 * np.sin(q[0]), 0.0], atol=1e-14)


@pytest.mark.parametrize("name", ["spong_acrobot", "book_pendubot", "planar_paa", "example-robot-data:ur5"])
def test_unactuated_undamped_robot_conserves_energy(name):
    """Numeric path (pin.aba), RK45 with rtol = atol = 1e-12 over 10 s: the relative drift of
    kinetic + potential energy stays below 1e-8."""
    robot = robots.load(name)
    rng = np.random.default_rng(4)
    q0, v0 = robot.random_state(rng, velocity_scale=1.0)
    zero = np.zeros(robot.nu)

    def f(_t, x):
        return np.concatenate(
            [x[robot.nq :], robot.forward_dynamics_numeric(x[: robot.nq], x[robot.nq :], zero)]
        )

    sol = solve_ivp(
        f, (0, 10), np.concatenate([q0, v0]), method="RK45", rtol=1e-12, atol=1e-12, dense_output=False
    )
    assert sol.success
    energies = np.array([robot.energy(x[: robot.nq], x[robot.nq :]) for x in sol.y.T])
    kinetic_scale = max(abs(energies[0]), np.max(energies - np.min(energies)), 1e-12)
    drift = np.max(np.abs(energies - energies[0])) / kinetic_scale
    assert drift < 1e-8, f"relative energy drift {drift:.2e}"


@pytest.mark.parametrize("name", ["planar_acrobot", "planar_paa"])
def test_planar_passive_first_joint_conserves_base_momentum(name):
    """Book (4.11): driving only the active joints from rest, M_p(q) v stays 0 (to 1e-9)."""
    robot = robots.load(name)

    def u(t):
        return np.array([np.sin(1.3 * t + k) * (1 + k) for k in range(robot.nu)])

    def f(t, x):
        return np.concatenate(
            [x[robot.nq :], robot.forward_dynamics_numeric(x[: robot.nq], x[robot.nq :], u(t))]
        )

    sol = solve_ivp(f, (0, 10), np.zeros(2 * robot.nq), method="RK45", rtol=1e-12, atol=1e-12)
    assert sol.success
    momentum = [abs(robot.passive_momentum(x[: robot.nq], x[robot.nq :])[0]) for x in sol.y.T]
    assert np.max(np.abs(sol.y[robot.nq :])) > 0.5  # the arm really moved
    assert max(momentum) < 1e-9


def test_symbolic_and_numeric_paths_agree_with_passive_forces():
    """state_derivative (CasADi) equals forward_dynamics_numeric (pin.aba) with springs,
    damping, smooth Coulomb friction and armature, to 1e-10."""
    robot = robots.load(
        "planar_paa",
        stiffness={"joint1": 2.0},
        rest_angle={"joint1": 0.3},
        damping=0.1,
        friction={"joint2": 0.05, "joint3": 0.02},
        armature={"joint3": 0.01},
    )
    rng = np.random.default_rng(5)
    for _ in range(20):
        q, v = robot.random_state(rng)
        u = rng.uniform(-2, 2, robot.nu)
        xdot = np.asarray(robot.state_derivative(np.concatenate([q, v]), u)).ravel()
        np.testing.assert_allclose(xdot[: robot.nq], v, atol=0)
        np.testing.assert_allclose(
            xdot[robot.nq :], robot.forward_dynamics_numeric(q, v, u), atol=1e-10, rtol=1e-10
        )
    tau = robot.passive_torque_numeric(np.array([0.3, 0, 0]), np.array([0.0, 1.0, -1.0]))
    np.testing.assert_allclose(tau, [0, -0.1 - 0.05 * np.tanh(100), 0.1 + 0.02 * np.tanh(100)])


def test_state_derivative_builds_symbolic_expressions():
    import casadi as ca

    robot = robots.load("spong_acrobot")
    x, u = ca.MX.sym("x", 4), ca.MX.sym("u", 1)
    assert isinstance(robot.state_derivative(x, u), ca.MX)
    xs, us = ca.SX.sym("x", 4), ca.SX.sym("u", 1)
    assert isinstance(robot.state_derivative(xs, us), ca.SX)


def test_actuation_spec():
    robot = robots.load("planar_paa")
    assert robot.actuated == ["joint2", "joint3"] and robot.passive == ["joint1"]
    np.testing.assert_array_equal(robot.B, [[0, 0], [1, 0], [0, 1]])
    assert np.all(np.isinf(robot.effort_limit))  # the book sets no torque limit
    limited = robots.load("spong_acrobot", effort_limit={"joint2": 8.0})
    np.testing.assert_array_equal(limited.effort_limit, [8.0])
    ur5 = robots.load("example-robot-data:ur5")
    assert ur5.nu == 6
    np.testing.assert_array_equal(ur5.effort_limit, [150, 150, 150, 28, 28, 28])  # from the URDF


def test_locked_joint_merges_the_body():
    """Locking joint 2 of the planar Acrobot at q2 = 0 leaves one rigid body whose inertia about
    the base is a1 + a2 + 2 a3 (book (2.17) at q2 = 0)."""
    robot = robots.load("planar_acrobot")
    braked = robot.locked("joint2", at=0.0)
    assert (braked.nq, braked.nv, braked.nu) == (1, 1, 0)
    c = BUILTIN["planar_acrobot"].book_coefficients()
    M = float(np.asarray(braked.casadi.mass_matrix([0.4])).item())
    assert M == pytest.approx(c["a1"] + c["a2"] + 2 * c["a3"], abs=1e-12)
    assert braked.locked_joints == {"joint2": 0.0}


def test_serial_chain_generator_writes_n_link_urdfs(tmp_path):
    """A planar 4-link PA^3 chain: joint 1 passive, end point (4.68)
    x = -sum L_i sin(q1+..+qi), y = sum L_i cos(q1+..+qi)."""
    lengths = [0.5, 0.4, 0.3, 0.2]
    xml = robots.serial_chain(
        4,
        masses=[1, 0.8, 0.6, 0.4],
        lengths=lengths,
        coms=[0.25, 0.2, 0.15, 0.1],
        inertias=[0.02, 0.01, 0.005, 0.002],
        passive=[1],
        planar=True,
        path=tmp_path / "pa3.urdf",
    )
    assert (tmp_path / "pa3.urdf").read_text() == xml
    robot = planner.Robot.from_urdf(tmp_path / "pa3.urdf", gravity=0.0)
    assert robot.passive == ["joint1"] and robot.nu == 3
    q = np.array([0.3, -0.7, 1.1, 0.4])
    tip, _ = robot.frame_placement_numeric(q, "tip")
    angles = np.cumsum(q)
    np.testing.assert_allclose(
        tip[:2], [-np.sum(lengths * np.sin(angles)), np.sum(lengths * np.cos(angles))], atol=1e-14
    )
    vertical = planner.Robot.from_urdf(robots.serial_chain(3, 1.0, 1.0, 0.5, 0.1, passive=[2]))
    assert vertical.actuated == ["joint1", "joint3"]
    tip, _ = vertical.frame_placement_numeric(np.array([0.2, 0, 0]), "tip")
    np.testing.assert_allclose(tip, [3 * np.sin(0.2), 0, 3 * np.cos(0.2)], atol=1e-14)


def test_committed_urdfs_match_the_catalog():
    """models/urdf/*.urdf are exactly what the catalog writes (regenerate with write_urdfs)."""
    for spec in BUILTIN.values():
        assert (robots.models_dir() / spec.urdf_file).read_text() == spec.urdf(), spec.name


def test_every_builtin_robot_states_its_source():
    for spec in BUILTIN.values():
        text = (robots.models_dir() / spec.urdf_file).read_text()
        assert "Source:" in text and spec.source in text


# ---------------------------------------------------------------------------- bad input
def test_missing_file():
    with pytest.raises(RobotError, match="does-not-exist.urdf' does not exist"):
        planner.Robot.from_urdf("does-not-exist.urdf")


def test_malformed_xml():
    with pytest.raises(RobotError, match="malformed XML"):
        planner.Robot.from_urdf("<robot name='x'><link name='a'></robot>")


def test_valid_xml_but_invalid_urdf():
    with pytest.raises(RobotError, match="not a valid URDF"):
        planner.Robot.from_urdf("<robot name='x'><joint name='j' type='revolute'/></robot>")


def test_unknown_actuated_joint_is_named():
    with pytest.raises(RobotError, match="unknown joint 'elbow'"):
        robots.load("spong_acrobot", actuated=["elbow"])


def test_negative_stiffness_is_named():
    with pytest.raises(RobotError, match=r"stiffness of joint 'joint1' must be >= 0 \[N m/rad\], got -1"):
        robots.load("spong_acrobot", stiffness={"joint1": -1.0})


def test_unknown_joint_option_and_joint():
    with pytest.raises(RobotError, match="unknown joint option 'stifness'"):
        robots.load("spong_acrobot", stifness=1.0)
    with pytest.raises(RobotError, match="damping: unknown joint 'joint9'"):
        robots.load("spong_acrobot", damping={"joint9": 1.0})


def test_passive_joint_required():
    robot = robots.load("spong_acrobot", actuated=["joint1", "joint2"])
    with pytest.raises(RobotError, match="has no passive joint"):
        robot.passive_momentum(np.zeros(2), np.zeros(2))


def test_unknown_robot_name_lists_valid_ones():
    with pytest.raises(ValueError, match="spong_acrobot"):
        robots.load("acrobat")
    with pytest.raises(ValueError, match="example-robot-data has no URDF 'nope'"):
        robots.load("example-robot-data:nope")
    assert "example-robot-data:double_pendulum" in robots.names()
    assert robots.names()[: len(BUILTIN)] == list(BUILTIN)


def _with_fixed_world_joint(declare_world: bool) -> str:
    """Spong's Acrobot URDF with its base fixed to a parent link ``world`` (declared or not)."""
    text = (robots.models_dir() / "spong_acrobot.urdf").read_text()
    joint = '<joint name="fix" type="fixed"><parent link="world"/><child link="base"/></joint>'
    link = '<link name="world"/>' if declare_world else ""
    return text.replace('<link name="base"/>', f'{link}<link name="base"/>{joint}', 1)


def test_an_undeclared_world_link_is_the_universe():
    """Many published URDFs fix their base to a parent link ``world`` that they do not declare
    (Drake reads it as the world): it loads, with the same joints and the same dynamics as the
    file that declares it."""
    implicit = planner.Robot.from_urdf(_with_fixed_world_joint(False), actuated=["joint2"])
    explicit = planner.Robot.from_urdf(_with_fixed_world_joint(True), actuated=["joint2"])
    assert implicit.joint_names == explicit.joint_names == ["joint1", "joint2"]
    q, v, u = np.array([0.3, -0.7]), np.array([0.2, 0.1]), np.array([0.5])
    assert np.array_equal(
        implicit.forward_dynamics_numeric(q, v, u), explicit.forward_dynamics_numeric(q, v, u)
    )


def test_another_undeclared_parent_link_is_still_refused():
    """Only ``world`` is implicit: a joint whose parent link is missing otherwise is an error."""
    broken = _with_fixed_world_joint(False).replace('<parent link="world"/>', '<parent link="table"/>')
    with pytest.raises(RobotError, match="not a valid URDF"):
        planner.Robot.from_urdf(broken)


# ---------------------------------------------------------------------------- URDF limits (issue 11)
EXPORTED = Path(__file__).parent / "urdf" / "exported_3link.urdf"


def _spong_with_joint1(joint_type: str, limit: str) -> str:
    """Spong's Acrobot URDF with joint 1 of another type and <limit> (joint axis turned to +x,
    so that keeping the axis is visible)."""
    text = (robots.models_dir() / "spong_acrobot.urdf").read_text()
    head, tail = text.split('<joint name="joint1" type="continuous">', 1)
    joint1, rest = tail.split("</joint>", 1)
    joint1 = joint1.replace('<axis xyz="0 1 0"/>', '<axis xyz="1 0 0"/>')
    joint1 = joint1.replace('<limit effort="0" velocity="0"/>', limit)
    return f'{head}<joint name="joint1" type="{joint_type}">{joint1}</joint>{rest}'


def test_a_continuous_joint_is_a_revolute_joint_without_position_limit():
    """Pinocchio alone builds a URDF continuous joint with nq = 2, nv = 1; the robot reads it as a
    revolute joint (nq = nv = 1) with the same axis, effort and velocity and no position limit:
    its dynamics equal those of the same joint written as revolute with wide limits (to 1e-14)."""
    continuous = _spong_with_joint1("continuous", '<limit effort="3" velocity="4"/>')
    revolute = _spong_with_joint1("revolute", '<limit lower="-50" upper="50" effort="3" velocity="4"/>')
    raw = pin.buildModelFromXML(continuous)  # both joints continuous: unit circles
    assert (raw.nq, raw.nv) == (4, 2)  # what the rewrite is for
    robot = planner.Robot.from_urdf(continuous)
    reference = planner.Robot.from_urdf(revolute)
    assert (robot.nq, robot.nv) == (2, 2)
    lower, upper = robot.position_limits
    assert lower[0] == -np.inf and upper[0] == np.inf and robot.limit_notes == []
    assert reference.position_limits[1][0] == 50.0
    assert robot.joints["joint1"].effort_limit == 3.0 and robot.velocity_limit.tolist() == [4.0, np.inf]
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, v, u = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-1, 1, 1)
        np.testing.assert_allclose(
            robot.forward_dynamics_numeric(q, v, u), reference.forward_dynamics_numeric(q, v, u), atol=1e-14
        )
        tip, _ = robot.frame_placement_numeric(q, "tip")
        np.testing.assert_allclose(tip, reference.frame_placement_numeric(q, "tip")[0], atol=1e-14)
    assert abs(robot.frame_placement_numeric(np.array([0.5, 0.0]), "tip")[0][1]) > 0.1  # axis +x kept


def test_urdf_limits_are_read_and_pi_to_rounding_is_no_position_limit():
    """An exported URDF (undeclared world, a continuous joint, ±3.1415926 on joint2, ±2.5 rad and
    6 rad/s on joint3, transmissions on joints 2 and 3): the limits are the URDF's exactly,
    velocity="0" and effort="0" are unspecified, ±pi is no position limit and one note says so."""
    robot = planner.Robot.from_urdf(EXPORTED)
    assert robot.actuated == ["joint2", "joint3"] and robot.passive == ["joint1"]  # transmissions
    lower, upper = robot.position_limits
    assert lower.tolist() == [-np.inf, -np.inf, -2.5] and upper.tolist() == [np.inf, np.inf, 2.5]
    assert robot.velocity_limit.tolist() == [np.inf, np.inf, 6.0]
    assert robot.effort_limit.tolist() == [12.0, 6.0]
    assert robot.limit_notes == ["joint2: URDF limits ±3.1415926 read as no position limit"]
    assert robot.model.upperPositionLimit.tolist() == [np.inf, np.inf, 2.5]  # the model agrees
    rng = np.random.default_rng(0)
    samples = [robot.random_state(rng) for _ in range(400)]
    Q, V = np.array([s[0] for s in samples]), np.array([s[1] for s in samples])
    assert np.all(np.abs(Q[:, 2]) <= 2.5) and np.max(np.abs(Q[:, 2])) > 2.4
    assert np.all(np.abs(Q[:, :2]) <= np.pi) and np.all(np.abs(V) <= 2.0)


@pytest.mark.parametrize(
    "limits, expected",
    [
        ('lower="-3.14159" upper="3.14159"', (-3.14159, 3.14159)),  # 2.7e-6 below pi: a limit
        ('lower="-3.1415926" upper="3.0"', (-3.1415926, 3.0)),  # not symmetric
        ('lower="-6.2831853" upper="6.2831853"', (-6.2831853, 6.2831853)),  # two turns: a limit
        ('lower="-3.1416" upper="3.1416"', (-np.inf, np.inf)),  # pi rounded up: none
        ('lower="0" upper="0"', (-np.inf, np.inf)),  # CAD exporters' "not set": none
        ('upper="1.5"', (-np.inf, 1.5)),  # a missing side: no limit on that side
    ],
)
def test_only_pi_to_rounding_is_read_as_no_position_limit(limits, expected):
    """The ±pi rule takes symmetric limits with pi - 1e-6 <= |limit| <= pi + 1e-4 only; nearby
    limits stay limits (exactly as written)."""
    robot = planner.Robot.from_urdf(
        _spong_with_joint1("revolute", f'<limit {limits} effort="0" velocity="0"/>')
    )
    lower, upper = robot.position_limits
    assert (lower[0], upper[0]) == expected
    assert len(robot.limit_notes) == (1 if expected == (-np.inf, np.inf) else 0)


def test_bad_urdf_limits_are_named():
    """A limit that is not a number, or lower above upper: a RobotError naming the joint and value."""
    with pytest.raises(RobotError, match="joint 'joint1': <limit lower=\"-x\"> is not a number"):
        planner.Robot.from_urdf(
            _spong_with_joint1("revolute", '<limit lower="-x" upper="1" effort="0" velocity="0"/>')
        )
    with pytest.raises(
        RobotError, match='joint \'joint1\': <limit lower="2" upper="1">: expected lower <= upper'
    ):
        planner.Robot.from_urdf(
            _spong_with_joint1("revolute", '<limit lower="2" upper="1" effort="0" velocity="0"/>')
        )


def test_limits_are_overridable_per_joint_including_no_limit():
    """Joint options replace the URDF's limits; 'none' (or inf) is no limit; an override of
    joint2's position limits drops its note. Bad values are refused naming the joint."""
    robot = planner.Robot.from_urdf(EXPORTED)
    free = robot.with_options(
        position_limits={"joint3": "none", "joint2": (-1.0, 2.0)}, velocity_limit={"joint3": np.inf}
    )
    lower, upper = free.position_limits
    assert lower.tolist() == [-np.inf, -1.0, -np.inf] and upper.tolist() == [np.inf, 2.0, np.inf]
    assert free.velocity_limit[2] == np.inf and free.limit_notes == []
    assert robot.with_options(effort_limit={"joint3": "None"}).effort_limit.tolist() == [12.0, np.inf]
    for options, message in (
        (
            {"position_limits": {"joint3": (1.0, -1.0)}},
            "position_limits of joint 'joint3': expected lower < upper",
        ),
        (
            {"position_limits": {"joint3": "wide"}},
            "position_limits of joint 'joint3': expected \\(lower, upper\\)",
        ),
        ({"velocity_limit": {"joint3": 0.0}}, "velocity_limit of joint 'joint3' must be > 0"),
        ({"damping": {"joint3": "none"}}, "damping of joint 'joint3': expected a number \\[N m s/rad\\]"),
    ):
        with pytest.raises(RobotError, match=message):
            robot.with_options(**options)


def test_transmissions_give_the_default_actuation():
    """The joints named by <transmission> elements are the actuated ones; without any, all are."""
    assert planner.Robot.from_urdf(EXPORTED).actuated == ["joint2", "joint3"]
    text = EXPORTED.read_text()
    bare = text[: text.index("  <transmission")] + "</robot>\n"
    assert planner.Robot.from_urdf(bare).actuated == ["joint1", "joint2", "joint3"]


def test_builtin_robots_and_serial_chains_have_no_position_limit():
    """The built-in URDFs and serial_chain's default output are continuous joints: no position or
    velocity limit reaches the robot (and so none the OCP), nq = nv, no note."""
    for name in BUILTIN:
        robot = robots.load(name)
        lower, upper = robot.position_limits
        assert robot.nq == robot.nv and np.all(lower == -np.inf) and np.all(upper == np.inf), name
        assert np.all(robot.velocity_limit == np.inf) and robot.limit_notes == [], name
    text = robots.serial_chain(2, 1.0, 1.0, 0.5, 0.1)
    assert text.count('type="continuous"') == 2 and "lower=" not in text
