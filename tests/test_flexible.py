"""Flexible joints (issue 15, item 2; book section 2.1.4): an actuated joint split into a motor and
a spring (planner/robots/flexible.py), checked against the book's model (2.43) written from the
text, against the rigid arm's own energy, through the problem file, and planned and tracked."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from planner import Problem, Robot, robots
from planner.errors import ProblemError, RobotError
from planner.robots.flexible import FlexibleJoint, spring_joint, with_flexible_joints
from planner.sim.plant import Plant
from planner.tasks import load_robot

ROOT = Path(__file__).resolve().parents[1]
M, L, LC, G = 1.0, 1.0, 0.5, 9.81  # the built-in single_link: a uniform rod
I_PIVOT = M * L**2 / 12 + M * LC**2
JM, K = 0.05, 20.0


def _book_2_43(q1, theta, dq1, dtheta, tau, k=K):
    """(q1'', theta'') of (2.43): I q1'' + k (q1 - theta) + m g Lc sin q1 = 0 and
    J theta'' - k (q1 - theta) = tau, q1 the link's angle from hanging down, theta the motor's."""
    return (-k * (q1 - theta) - M * G * LC * np.sin(q1)) / I_PIVOT, (tau + k * (q1 - theta)) / JM


def test_a_flexible_joint_is_the_books_model_2_43():
    """Claim: single_link with joint1 flexible (J_m = 0.05 kg m^2, k = 20 N m/rad) has the motor
    angle theta and the deflection delta as coordinates (joint1, joint1_spring: the link's angle is
    theta + delta, from upright), and at 50 random states and torques its accelerations through
    Pinocchio, CasADi (the planner's) and the C++ plant all equal (2.43)'s, written from the text
    with the book's angles from hanging down (q1 = theta + delta + pi, theta1 = theta + pi), to
    1e-9 rad/s^2 (they reach 1e3). Damaged: (2.43) with k 1 % off misses by more than 1e-3."""
    robot = with_flexible_joints(robots.load("single_link"), {"joint1": FlexibleJoint(JM, K)})
    assert robot.joint_names == ["joint1", "joint1_spring"] and robot.actuated == ["joint1"]
    assert robot.passive == ["joint1_spring"] and robot.revolute.tolist() == [True, True]
    plant = Plant(robot).compiled()
    rng = np.random.default_rng(3)
    worst, damaged = 0.0, np.inf
    for _ in range(50):
        theta, delta, dtheta, ddelta, tau = rng.uniform(-3.0, 3.0, 5)
        x, u = np.array([theta, delta, dtheta, ddelta]), np.array([tau])
        q1, theta1 = theta + delta + np.pi, theta + np.pi  # the book's angles, from hanging down
        book = np.array(_book_2_43(q1, theta1, dtheta + ddelta, dtheta, tau))
        off = np.array(_book_2_43(q1, theta1, dtheta + ddelta, dtheta, tau, k=1.01 * K))
        for a in (
            robot.forward_dynamics_numeric(x[:2], x[2:], u),
            np.asarray(robot.state_derivative(x, u)).ravel()[2:],
            np.asarray(plant.xdot(x, u)).ravel()[2:],
        ):
            ours = np.array([a[0] + a[1], a[0]])  # (q1'', theta'')
            worst = max(worst, float(np.max(np.abs(ours - book))))
            damaged = min(damaged, float(np.max(np.abs(ours - off))))
    assert worst <= 1e-9, worst
    assert damaged > 1e-3, damaged


def test_the_spring_adds_its_energy_to_the_rigid_arms():
    """Claim: on Spong's Acrobot with joint2 flexible (J_m = 0.02, k = 50, damping 0.1), the
    kinetic and potential energies are the rigid arm's at (q1, theta + delta) plus J_m theta'^2 / 2
    and k delta^2 / 2 (the reduced model), to 1e-12 J at 20 random states, and the spring's
    damping is its passive torque -0.1 delta'. Damaged: the rigid arm at (q1, theta) misses by
    more than 1e-3 J."""
    rigid = robots.load("spong_acrobot")
    flex = with_flexible_joints(rigid, {"joint2": FlexibleJoint(0.02, 50.0, 0.1)})
    assert flex.joint_names == ["joint1", "joint2", "joint2_spring"] and flex.actuated == ["joint2"]
    rng = np.random.default_rng(5)
    worst, damaged = 0.0, np.inf
    for _ in range(20):
        q1, th, de, v1, vth, vde = rng.uniform(-3.0, 3.0, 6)
        q, v = np.array([q1, th, de]), np.array([v1, vth, vde])
        expected = (
            rigid.energy(np.array([q1, th + de]), np.array([v1, vth + vde])) + 0.01 * vth**2 + 25 * de**2
        )
        worst = max(worst, abs(flex.energy(q, v) - expected))
        wrong = rigid.energy(np.array([q1, th]), np.array([v1, vth + vde])) + 0.01 * vth**2 + 25 * de**2
        damaged = min(damaged, abs(flex.energy(q, v) - wrong))
        passive = flex.passive_torque_numeric(q, v)
        assert passive[2] == pytest.approx(-50.0 * de - 0.1 * vde, abs=1e-12)
    assert worst <= 1e-12, worst
    assert damaged > 1e-3, damaged


def _problem(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load((ROOT / "problems" / "flexible_joint_swing_up.yaml").read_text())
    edit(data)
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_problem_file_makes_joints_flexible(tmp_path):
    """Claim: ``robot.flexible`` in a problem file gives the robot above (the motor keeps the
    joint's effort limit, and joint options may name the spring); bad input is refused naming the
    field and the joint: an unknown joint, a passive joint, a rotor inertia of 0 (the schema); and
    in Python a prismatic joint, a joint made flexible twice, a taken rotor link name, k = 0."""
    p = Problem.from_yaml(ROOT / "problems" / "flexible_joint_swing_up.yaml")
    robot = load_robot(p)
    assert robot.joint_names == ["joint1", spring_joint("joint1")]
    assert robot.effort_limit.tolist() == [3.0] and robot.armature.tolist() == [0.05, 0.0]

    def damp(d):
        d["robot"].setdefault("joints", {})["joint1_spring"] = {"damping": 0.2}

    damped = load_robot(Problem.from_yaml(_problem(tmp_path, damp)))
    assert damped.passive_torque_numeric(np.zeros(2), np.array([0.0, 1.0]))[1] == pytest.approx(-0.2)
    for edit, message in (
        (
            lambda d: d["robot"]["flexible"].update(joint7=d["robot"]["flexible"]["joint1"]),
            "'joint7': unknown",
        ),
        (
            lambda d: d["robot"].update(
                name="spong_acrobot", flexible={"joint1": {"rotor_inertia": 0.1, "stiffness": 5.0}}
            ),
            "expected an actuated joint",
        ),
    ):
        with pytest.raises(ProblemError, match=message) as info:
            load_robot(Problem.from_yaml(_problem(tmp_path, edit)))
        assert "robot.flexible" in str(info.value)
    with pytest.raises(ProblemError, match="rotor_inertia"):
        Problem.from_yaml(
            _problem(tmp_path, lambda d: d["robot"]["flexible"]["joint1"].update(rotor_inertia=0))
        )
    with pytest.raises(RobotError, match="expected a revolute joint"):
        with_flexible_joints(robots.load("seed001_ppr"), {"joint1": FlexibleJoint(0.1, 1.0)})
    flexible = with_flexible_joints(robots.load("single_link"), {"joint1": FlexibleJoint(JM, K)})
    with pytest.raises(RobotError, match="already has a joint 'joint1_spring'"):
        with_flexible_joints(flexible, {"joint1": FlexibleJoint(JM, K)})
    taken = Robot.from_urdf(robots.load("single_link").urdf_xml.replace('"link1"', '"joint1_rotor"'))
    with pytest.raises(RobotError, match="already has a link 'joint1_rotor'"):
        with_flexible_joints(taken, {"joint1": FlexibleJoint(JM, K)})
    with pytest.raises(RobotError, match="stiffness = 0"):
        with_flexible_joints(robots.load("single_link"), {"joint1": FlexibleJoint(JM, 0.0)})


def _reference_2_43(trajectory, N: int = 300) -> tuple[float, float]:
    """(T, cost) of an independent formulation of the shipped problem: (2.43) in the book's own
    angles, RK4 multiple shooting on N steps in CasADi's Opti, piecewise-constant torque, the same
    objective, started from ``trajectory``."""
    import casadi as ca

    def f(x, u):
        return ca.vertcat(
            x[2],
            x[3],
            (-K * (x[0] - x[1]) - M * G * LC * ca.sin(x[0])) / I_PIVOT,
            (u + K * (x[0] - x[1])) / JM,
        )

    ts = np.linspace(0.0, trajectory.duration, N + 1)
    q, v = trajectory.q(ts), trajectory.v(ts)
    opti = ca.Opti()
    X, U, T = opti.variable(4, N + 1), opti.variable(1, N), opti.variable()
    h = T / N
    for i in range(N):
        x, u = X[:, i], U[0, i]
        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        opti.subject_to(X[:, i + 1] == x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    opti.subject_to(X[:, 0] == 0)  # hanging at rest (the book's angles)
    opti.subject_to(X[:, N] == ca.DM([-np.pi, -np.pi, 0.0, 0.0]))  # upright at rest, turned as ours
    opti.subject_to(opti.bounded(-3.0, U, 3.0))
    opti.subject_to(opti.bounded(0.1, T, 10.0))
    opti.minimize(T + 0.0111 * h * ca.sumsqr(U))
    opti.set_initial(X, np.vstack([q[:, 0] + q[:, 1] - np.pi, q[:, 0] - np.pi, v[:, 0] + v[:, 1], v[:, 0]]))
    opti.set_initial(U, trajectory.u(0.5 * (ts[:-1] + ts[1:]))[:, 0][None, :])
    opti.set_initial(T, trajectory.duration)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-10})
    sol = opti.solve()
    return float(sol.value(T)), float(sol.value(opti.f))


def test_the_flexible_joint_swing_up_is_planned_checked_and_tracked(tmp_path, capsys):
    """Claim: problems/flexible_joint_swing_up.yaml (a minimal file: no guess, no tuning) plans with
    the default pipeline to T* = 1.8772 s (README, 5e-5 s) at cost 2.0287 (5e-5), the torque on
    its 3 N m bound, verified and `planner check`-ed; an independent formulation ((2.43) in the
    book's angles, RK4 shooting on 300 steps, started from the plan) ends at the same cost to
    1e-4 relative and T within 5e-4 s (the brute-force multistart of that formulation, 60 random
    starts in benchmarks/flexible.py, finds no lower cost). `planner verify`: TVLQR tracks the plan
    at 80 % of the bound nominally and in all 10 +-10 % cases (the link's mass and inertia, the
    spring's stiffness, the rotor's inertia, all), final error below 1e-6, |u| within 3 N m."""
    import json

    from planner.cli import main

    path = ROOT / "problems" / "flexible_joint_swing_up.yaml"
    out = tmp_path / "plan"
    assert main(["solve", str(path), "--out", str(out), "--quiet"]) == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["final_time"] == pytest.approx(1.8772, abs=5e-5)
    assert summary["cost"] == pytest.approx(2.0287, abs=5e-5)
    assert summary["max_abs_u"]["joint1"] == pytest.approx(3.0, abs=1e-6)
    assert main(["check", str(out / "trajectory.csv"), "--problem", str(path)]) == 0, capsys.readouterr().err
    from planner.trajectory import Trajectory

    trajectory = Trajectory.from_csv(out / "trajectory.csv")
    T, cost = _reference_2_43(trajectory)
    assert abs(cost / summary["cost"] - 1) <= 1e-4 and abs(T - summary["final_time"]) <= 5e-4, (T, cost)
    assert main(["verify", str(path), "--out", str(tmp_path / "v"), "--quiet"]) == 0
    capsys.readouterr()
    rows = json.loads((tmp_path / "v" / "verify.json").read_text())["runs"]
    names = {r["case"] for r in rows}
    assert len(rows) == 11 and all(r["success"] for r in rows), rows
    assert {"joint1_spring stiffness +10 %", "joint1 rotor inertia -10 %"} <= names, names
    assert max(r["final_error"] for r in rows) < 1e-6
    assert max(r["max_abs_u"] for r in rows) <= 3.0 + 1e-9


def test_a_spring_and_a_rotor_perturbation_act_alike_in_both_loops():
    """Claim: JointScaling (a spring's stiffness, a rotor's inertia) changes the plant, not the
    controller: under a constant 1 N m on the motor of the flexible single link, stiffness x 1.1 or
    rotor inertia x 0.9 moves the 1 s run by more than 1e-3 rad, and the compiled and the Python
    loops agree to 1e-12 in each case (tests/test_compiled_loop.py's measure)."""
    from planner.control import LQR
    from planner.sim import JointScaling, Perturbations, simulate

    robot = with_flexible_joints(robots.load("single_link"), {"joint1": FlexibleJoint(JM, K)})
    K_gain = np.zeros((1, 4))
    x_eq = np.array([np.pi, 0.0, 0.0, 0.0])
    runs = {}
    for name, p in (
        ("nominal", Perturbations()),
        ("stiffness", Perturbations(joints={"joint1_spring": JointScaling(stiffness=1.1)})),
        ("rotor", Perturbations(joints={"joint1": JointScaling(armature=0.9)})),
    ):
        law = LQR(robot, x_eq, K=K_gain)
        law.u_eq = np.array([1.0])
        compiled = simulate(robot, law, x_eq, 1.0, perturbations=p, compiled=True)
        law = LQR(robot, x_eq, K=K_gain)
        law.u_eq = np.array([1.0])
        python = simulate(robot, law, x_eq, 1.0, perturbations=p, compiled=False)
        assert np.max(np.abs(compiled.x - python.x)) <= 1e-12, name
        runs[name] = compiled.x
    for name in ("stiffness", "rotor"):
        assert np.max(np.abs(runs[name][:, :2] - runs["nominal"][:, :2])) > 1e-3, name


@pytest.mark.slow
def test_a_stiff_spring_plans_the_rigid_arms_optimum():
    """Claim (an independent check of planning through a spring: the limit k -> inf): the shipped
    problem with k = 2000 N m/rad instead of 20 plans to the optimum of the rigid single link
    whose motor has the rotor inertia as armature (the same bound, weight and task), T* within
    5e-4 s and cost within 2e-4 relative (measured: 1.85811 s against 1.85790 s, costs 7.8e-5
    apart); the shipped soft spring takes 1 % longer (1.8772 s), more than 1e-2 s."""
    from planner import plan

    text = (ROOT / "problems" / "flexible_joint_swing_up.yaml").read_text()
    stiff = Problem.from_text(text.replace("stiffness: 20.0", "stiffness: 2000.0"))
    rigid = Problem.from_text(text)
    rigid.robot.flexible = {}
    rigid.robot.joints["joint1"].armature = JM
    rigid.task.initial.q, rigid.task.final.q = [np.pi], [0.0]
    flexible, reference = plan(stiff), plan(rigid)
    assert flexible.solved and reference.solved, (flexible.reason, reference.reason)
    assert load_robot(stiff).nq == 2 and load_robot(rigid).nq == 1
    T, T_rigid = flexible.trajectory.duration, reference.trajectory.duration
    assert abs(T - T_rigid) <= 5e-4, (T, T_rigid)
    assert T == pytest.approx(1.8581, abs=5e-5) and T_rigid == pytest.approx(1.8579, abs=5e-5)  # README
    assert abs(flexible.solution.cost / reference.solution.cost - 1) <= 2e-4
    assert 1.8772 - T_rigid > 1e-2
