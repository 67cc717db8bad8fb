"""Brakes in the problem file and the OCP, seed 003's A/P chain, and the shipped brake scenario
(issue 13, items 2, 3, 5 and 6).

Claims checked, each against a reference that does not share the planner's code:
- a held brake (h = 1) locks its joint: the planner's accelerations have the joint's at 0, and
  the brake torque is the lock torque computed independently with Pinocchio (ABA and M^-1),
  within 1e-9 N m; released (h = 0) the brake torque is tau_b alone;
- the phases of task.modes bound the brake controls and the braked joint's velocity where a
  phase starts, and nothing else;
- the A/P chain of the shipped scenario is P, A, P (fold link 2, turn, unfold: 2 brake events), every lattice
  point of it free by GEOS's distances, its P segments on the first-order curve of mode P;
- the shipped scenario (problems/seed003_brakes_two_obstacles.yaml): the minimum-time
  brake-assisted plan T* = 0.7982 s (README, to the digits printed), verified and passed by
  planner check, which rejects the written CSV with its brake torques doubled (brake limits), of
  the opposite sign (brake power, passive residual) or zeroed (passive residual); the three plans
  side by side (the straight path and the open-plane brake-free optimum entering the discs, the
  brake-free plan among them 1.562 s, the plan on the chain's modes 1.684 s) are asserted by
  notebooks/05_brakes_and_obstacles.ipynb, which tests/test_notebooks.py runs;
- bad input: a brake on an actuated joint, modes for a joint without a brake or an unknown one,
  modes of different lengths: exit 2 with one line.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from planner.checking import check
from planner.checking.clearance import clearances
from planner.cli import main
from planner.errors import InputError, ProblemError
from planner.guesses import ap_chain as ap_chain_guesses
from planner.guesses.base import GuessRequest
from planner.methods.ap_chain import curve_step, search_chain
from planner.planning import plan
from planner.problem import Problem
from planner.tasks import build_ocp, load_robot
from planner.tasks.brakes import brake_modes, mode_sequence

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "problems" / "seed003_brakes_two_obstacles.yaml"
NO_SCENE = """
name: brake_probe
robot:
  name: seed003_arm
  joints: {joint1: {effort_limit: 2.0}, joint2: {brake_torque: 2.0}}
task:
  kind: rest_to_rest
  initial: {q: [0, 0]}
  final: {q: [pi/2, 0]}
objective: {time: 1, effort: 1.0e-3}
horizon: {T: free}
"""


def scenario() -> Problem:
    return Problem.from_yaml(SCENARIO)


def _lock_torque(robot, q, v, u, tau_b) -> tuple[np.ndarray, float]:
    """Pinocchio's accelerations with joint 2 locked, and the lock's torque (independent of the
    planner's CasADi): a = aba(tau) + M^-1 e2 lambda with (M^-1)_22 lambda = -aba(tau)_2."""
    model, data = robot.model, robot.model.createData()
    tau = robot.B @ u + robot.passive_torque_numeric(q, v) + np.array([0.0, tau_b])
    free = pin.aba(model, data, q, v, tau).copy()
    Minv = np.linalg.inv(pin.crba(model, data, q))
    lam = -free[1] / Minv[1, 1]
    return free + Minv[:, 1] * lam, tau_b + lam


def test_a_held_brake_locks_its_joint_with_the_lock_torque():
    """Claim: with h = 1 the OCP's dynamics give joint 2 zero acceleration and the brake torque
    equals Pinocchio's lock torque (1e-9); with h = 0 they are the free dynamics with tau_b. A
    damaged reference (the lock torque of the wrong joint) misses by far more."""
    p = Problem.from_text(
        NO_SCENE.replace("final: {q: [pi/2, 0]}", "final: {q: [pi/2, 0]}\n  modes: {joint2: [A]}")
    )
    robot = load_robot(p)
    task = build_ocp(p, robot)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2)
        u, tau_b = rng.uniform(-2, 2, 1), float(rng.uniform(-1, 1))
        held = np.asarray(task.ocp.dynamics(np.r_[q, v], np.r_[u, tau_b, 1.0])).ravel()
        a_ref, torque_ref = _lock_torque(robot, q, v, u, tau_b)
        assert abs(held[3]) < 1e-9
        np.testing.assert_allclose(held[2:], a_ref, atol=1e-9)
        torque = float(task.brake_torque(np.r_[q, v], np.r_[u, tau_b, 1.0]))
        assert torque == pytest.approx(torque_ref, abs=1e-9)
        wrong = -pin.aba(robot.model, robot.model.createData(), q, v, robot.B @ u)[0]
        assert abs(torque - wrong) > 1e-3
        free = np.asarray(task.ocp.dynamics(np.r_[q, v], np.r_[u, tau_b, 0.0])).ravel()
        ref = pin.aba(robot.model, robot.model.createData(), q, v, robot.B @ u + np.array([0.0, tau_b]))
        np.testing.assert_allclose(free[2:], ref, atol=1e-9)
        assert float(task.brake_torque(np.r_[q, v], np.r_[u, tau_b, 0.0])) == pytest.approx(tau_b, abs=1e-12)


def test_between_nodes_a_brake_may_put_in_half_the_power_the_check_accepts():
    """Claim: the brake's dissipation constraint allows, between collocation points, 5e-7 x the
    peak power (brake limit x the joint's largest speed) [W] divided by the brake's limit (its
    units), half of the check's default brake-power tolerance; a two-brake arm's peak is the
    larger of its brakes'. The clearance allows half the margin. Damaged (the speeds of the
    wrong joint), the allowance differs."""
    from planner.checking import Tolerances
    from planner.tasks.brakes import BETWEEN_POWER
    from planner.tasks.obstacles import BETWEEN_MARGIN

    assert BETWEEN_POWER == pytest.approx(0.5 * Tolerances().brake_power, rel=1e-12)
    p = Problem.from_text(NO_SCENE)
    task = build_ocp(p, load_robot(p))
    brake = next(c for c in task.ocp.path if c.name == "brake")
    x = np.array([[0.0, 0.0, 3.0, -0.5], [0.0, 0.0, -1.0, 0.25]])  # q1, q2, v1, v2
    assert brake.between(x, np.zeros((2, 1))) == pytest.approx([BETWEEN_POWER * 2.0 * 0.5 / 2.0], rel=1e-12)
    assert brake.between(x[:, [0, 1, 3, 2]], np.zeros((2, 1)))[0] != pytest.approx(BETWEEN_POWER * 0.5)
    scene = Problem.from_text(
        NO_SCENE + "scene: {margin: 0.02, obstacles: [{type: circle, center: [1, 1], radius: 0.1}]}"
    )
    clearance = next(c for c in build_ocp(scene, load_robot(scene)).ocp.path if c.name == "clearance")
    assert clearance.between(x, np.zeros((2, 2))).tolist() == [BETWEEN_MARGIN * 0.02] * 2


def test_a_plan_failed_for_its_brake_power_says_so():
    """Claim: a converged plan whose verification fails on the brake power alone is "failed"
    with a reason that names the brake power and its tolerance (before, the reason listed only
    the passive residual, bounds and boundary, all within their tolerances). Without brakes the
    reason does not mention them."""
    from types import SimpleNamespace

    from planner.planning.pipeline import outcome
    from planner.trajectory import Verification

    figures = dict(max_passive_residual=1.6e-7, max_bound_violation=0.0, max_boundary_error=2e-12)
    figures.update(samples=100, passive_tolerance=1e-6, bound_tolerance=1e-6)
    braked = Verification(**figures, max_brake_power=2.9e-5, brake_power_tolerance=1e-6)
    planned = SimpleNamespace(solution=SimpleNamespace(success=True), verification=braked)
    status, reason = outcome(planned)
    assert status == "failed" and reason.endswith("brake power 2.90e-05 W (tolerance 1e-06)"), reason
    planned.verification = Verification(**{**figures, "max_passive_residual": 2e-6})
    status, reason = outcome(planned)
    assert status == "failed" and "brake" not in reason, reason


def test_modes_become_phase_bounds():
    """Claim: task.modes [P, A, P] gives three phases: P fixes tau_b = h = 0; A fixes tau_b = 0,
    h = 1 and v2 = 0 where it starts; no other bound. Without modes the hold is 0 everywhere."""
    p = Problem.from_text(
        NO_SCENE.replace("final: {q: [pi/2, 0]}", "final: {q: [pi/2, 0]}\n  modes: {joint2: [P, A, P]}")
    )
    task = build_ocp(p, load_robot(p))
    phases = task.ocp.phases
    assert [ph.name for ph in phases] == ["phase 1 (joint2 P)", "phase 2 (joint2 A)", "phase 3 (joint2 P)"]
    assert phases[0].u_lower.tolist() == [-np.inf, 0.0, 0.0] and phases[0].u_upper.tolist() == [
        np.inf,
        0.0,
        0.0,
    ]
    assert phases[1].u_lower.tolist() == [-np.inf, 0.0, 1.0] and phases[1].u_upper.tolist() == [
        np.inf,
        0.0,
        1.0,
    ]
    assert phases[1].x0_lower.tolist() == [-np.inf, -np.inf, -np.inf, 0.0]
    assert np.isinf(phases[0].x0_lower).all() and np.isinf(phases[2].x0_upper).all()
    searched = build_ocp(Problem.from_text(NO_SCENE), load_robot(p)).ocp
    assert searched.phases == [] and searched.u_upper.tolist() == [2.0, 2.0, 0.0]


def test_mode_runs():
    """Claim: brake_modes and mode_sequence name A (held), P (released) and S (slipping) runs."""
    modes = brake_modes(np.array([0.0, 0.0, 1.5, 2.0, 2.0]), np.array([1.0, 1.0, 0.0, 2.0, 2.0]), 2.0)
    assert modes == ["P", "P", "A", "S", "S"]
    assert mode_sequence(modes, np.full(5, 0.1)) == [("P", 0.2), ("A", 0.1), ("S", pytest.approx(0.2))]
    assert mode_sequence(modes, np.full(5, 0.1), shortest=0.15) == [
        ("P", pytest.approx(0.3)),
        ("S", pytest.approx(0.2)),
    ]


def _free(p: Problem):
    robot = load_robot(p)

    def free(q):
        return clearances(p, robot, np.atleast_2d(q))[0].min(axis=1) >= 2 * p.scene.margin

    return robot, free


def test_the_chain_of_the_scenario_folds_turns_and_unfolds():
    """Claim: the A/P chain of the shipped scenario is P, A, P with 2 brake events; every point
    is free by GEOS's distances (2 x margin); A segments keep q2, P segments follow the
    first-order curve (each step of the lattice reproduced by curve_step to 1e-12); the search
    restricted to [A] alone (the straight sweep) finds nothing; a goal inside the sweep disc is
    refused, named. A damaged curve (the P steps with q1's displacement doubled) fails the
    curve check."""
    robot, free = _free(scenario())
    start, goal = np.zeros(2), np.array([np.pi / 2, 0.0])
    chain = search_chain(robot, ["joint2"], start, goal, free)
    assert chain.modes == ["joint2", "A", "joint2"] and chain.events == 2
    for seg in chain.segments:
        assert free(seg.path).all()
        if seg.mode == "A":
            assert np.ptp(seg.path[:, 1]) == 0.0
        else:
            for a, b in zip(seg.path[:-1], seg.path[1:], strict=True):
                np.testing.assert_allclose(curve_step(robot, a, 1, np.array([0]), b[1] - a[1]), b, atol=1e-12)
            damaged = seg.path.copy()
            damaged[1:, 0] = damaged[0, 0] + 2 * (damaged[1:, 0] - damaged[0, 0])
            assert not np.allclose(
                curve_step(robot, damaged[0], 1, np.array([0]), damaged[1, 1] - damaged[0, 1]), damaged[1]
            )
    np.testing.assert_allclose(chain.segments[-1].path[-1], goal, atol=1e-12)
    assert search_chain(robot, ["joint2"], start, goal, free, sequence=["A"]) is None
    blocked = np.array([np.pi / 4, 0.0])  # the stretched arm through the 'sweep' disc
    assert not free(blocked[None, :])[0]
    with pytest.raises(InputError, match=r"the goal configuration \[0.785398, 0.0\] is not free"):
        search_chain(robot, ["joint2"], start, blocked, free)


@pytest.mark.parametrize(
    "edit, message",
    [
        (
            ("joint2: {brake_torque: 2.0}", "joint1: {effort_limit: 2.0, brake_torque: 1.0}"),
            "joint 'joint1' is actuated",
        ),
        (
            ("final: {q: [pi/2, 0]}", "final: {q: [pi/2, 0]}\n  modes: {joint1: [A]}"),
            "joint 'joint1' has no brake",
        ),
        (
            ("final: {q: [pi/2, 0]}", "final: {q: [pi/2, 0]}\n  modes: {elbow: [A]}"),
            "task.modes.elbow': unknown joint",
        ),
        (("joint2: {brake_torque: 2.0}", "joint2: {brake_torque: 0.0}"), "brake_torque"),
    ],
    ids=["actuated", "unbraked", "unknown", "zero"],
)
def test_bad_brake_input_exits_2_with_one_line(tmp_path, capsys, edit, message):
    """Claim (item 6): a brake on an actuated joint, modes naming a joint without a brake or an
    unknown joint, a brake torque <= 0: planner solve exits 2 with one line naming the field."""
    text = NO_SCENE.replace(*edit)
    if "joint1: {effort_limit: 2.0, brake_torque" in text:
        text = text.replace(", joint2: {brake_torque: 2.0}", "")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and str(path) in err, err


def test_a_chain_from_a_state_within_its_clearance_exits_2_naming_it(tmp_path, capsys):
    """A start 15 mm from a disc passes the boundary check (1 x the 10 mm margin) but not the A/P
    chain's free test (2 x, ``initial_guess.ap_chain.clearance``): planner solve exits 2 with one
    line naming the state, its clearance and the setting; with clearance 1.4 the chain runs."""
    disc = "scene:\n  margin: 0.01\n  link_radius: 0.02\n  obstacles:\n"
    disc += "    - {type: circle, center: [0.05, 0.3], radius: 0.015}\ninitial_guess: {type: ap_chain}\n"
    path = tmp_path / "near.yaml"
    path.write_text(NO_SCENE + disc)
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert (
        "initial configuration keeps 15.0 mm" in err and "ap_chain.clearance" in err and "20.0 mm" in err
    ), err
    loose = Problem.from_text(
        (NO_SCENE + disc).replace("{type: ap_chain}", "{type: ap_chain, ap_chain: {clearance: 1.4}}")
    )
    robot = load_robot(loose)
    provided = ap_chain_guesses.provide(GuessRequest(loose, build_ocp(loose, robot), lambda _m: None))
    assert provided.modes is not None


def test_modes_of_different_lengths_are_refused():
    with pytest.raises(ProblemError, match="one mode per phase"):
        Problem.from_text(
            NO_SCENE.replace("effort_limit: 2.0}", "effort_limit: 2.0}, joint3: {brake_torque: 1.0}").replace(
                "final: {q: [pi/2, 0]}", "final: {q: [pi/2, 0]}\n  modes: {joint2: [A, P], joint3: [A]}"
            )
        )


# ------------------------------------------------------------------------- the shipped scenario
def test_the_screening_relaxes_the_brake_and_the_fine_solves_do_not():
    """Claim: the screening's coarse problems bound the brake power tau v / brake_torque by
    initial_guess.screening.brake_relaxation (0.01 rad/s by default) and the problem's own OCP by
    0 (exact: the plans that are verified and written); 0 in the screening's settings keeps the
    coarse solves exact too. (Its effect, measured on a three-link arm with two brakes: 7 of 24
    coarse starts converge instead of 1, in a run of session 17.)"""
    from planner.planning.screening import coarse_problem

    def bound(problem: Problem) -> float:
        task = build_ocp(problem, load_robot(problem))
        [dissipation] = [c for c in task.ocp.path if c.name == "brake"]
        return float(np.max(dissipation.upper))

    p = scenario()
    assert bound(p) == 0.0
    assert bound(coarse_problem(p)) == 0.01
    # the screening's own process relaxes the task it was given, as its pool's workers build it
    task = build_ocp(p, load_robot(p))
    [relaxed] = [c for c in task.with_brake_relaxation(0.01).ocp.path if c.name == "brake"]
    assert relaxed.upper.tolist() == [0.01] and task.with_brake_relaxation(0.0) is task
    p.initial_guess.screening.brake_relaxation = 0.0
    assert bound(coarse_problem(p)) == 0.0


@pytest.fixture(scope="module")
def searched():
    return plan(scenario())


def _written(result, tmp_path: Path) -> Path:
    from planner.output import write_outputs

    out = tmp_path / "plan"
    written = write_outputs(result, out)
    page = written["animation"].read_text()
    meta = json.loads(page.split("var meta = ", 1)[1].split(";\n", 1)[0])
    assert meta["obstacles"] == len(result.problem.scene.obstacles) == 2  # the scene's obstacles drawn
    return out / "trajectory.csv"


def _damaged(path: Path, tmp_path: Path, factor: float) -> Path:
    rows = list(csv.reader(path.open()))
    col = rows[0].index("brake_joint2")
    for row in rows[1:]:
        row[col] = repr(float(row[col]) * factor)
    out = tmp_path / f"damaged_{factor:g}.csv"
    with out.open("w", newline="") as f:
        csv.writer(f).writerows(rows)
    return out


@pytest.mark.slow
def test_the_brake_assisted_plan_is_fastest_and_checked(searched, tmp_path, capsys):
    """Claim: the shipped scenario's plan (searched brake torques) is solved at T* = 0.7982 s
    (README, 4 digits), keeps the margin (1 cm, less 2 mm at most on 1 ms samples), releases,
    slips, releases and slips (the brake torque reaching the 2 N m limit, to IPOPT's bound
    relaxation, 1e-5), and planner check of the written CSV exits 0; the CSV with the brake
    torques doubled fails the brake limits, with their sign flipped the brake power and the
    passive residual, zeroed the passive residual."""
    assert searched.solved, searched.reason
    T = searched.trajectory.duration
    assert T == pytest.approx(0.7982, abs=5e-5)
    tr, knots = searched.trajectory, searched.trajectory.knots
    brake = tr.brake(0.5 * (knots[:-1] + knots[1:]))[:, 0]
    speed = [
        np.abs(tr.v(np.linspace(a, b, 9))[:, 1]).max() for a, b in zip(knots[:-1], knots[1:], strict=True)
    ]
    runs = mode_sequence(brake_modes(brake, np.array(speed), 2.0), np.diff(knots), shortest=0.01 * T)
    assert [m for m, _ in runs] == ["P", "S", "P", "S"], runs  # released, slipping, released, slipping
    p = scenario()
    t = searched.trajectory.uniform_times(1e-3)
    least = clearances(p, searched.robot, searched.trajectory.q(t))[0].min()
    assert least >= 0.01 - 2e-3, least  # the margin, less what it dips between collocation points
    assert np.max(np.abs(searched.trajectory.brake(t))) == pytest.approx(2.0, abs=1e-5)
    path = _written(searched, tmp_path)
    assert main(["check", str(path), "--problem", str(SCENARIO)]) == 0, capsys.readouterr().err
    capsys.readouterr()
    for factor, failing in (
        (2.0, {"brake limits"}),
        (-1.0, {"brake power", "passive residual"}),
        (0.0, {"passive residual"}),
    ):
        report = check(_damaged(path, tmp_path, factor), p, robot=searched.robot, simulate=False)
        assert failing <= {item.name for item in report.failures}, (factor, report.failure_lines())


# ------------------------------------------------------------------------- brakes in closed loop
class _Hold:
    """A test controller: constant torque u, constant brake capacity c."""

    def __init__(self, u: float, c: float) -> None:
        self.u, self.c = u, c

    def reset(self, t0, x0) -> None:
        pass

    def __call__(self, t, x):
        return np.array([self.u])

    def brake_command(self, t, x):
        return np.array([self.c])


def test_the_braked_plant_sticks_and_slips():
    """Claim: a clamped brake whose capacity exceeds the lock torque holds joint 2 exactly at rest
    (v2 = 0 at every step) while joint 1 turns, its torque Pinocchio's lock torque (1e-9 N m);
    below it, the joint slips with the brake torque -c sign(v2) and follows scipy's DOP853 on the
    same Coulomb-braked dynamics to 1e-6 rad; released (c = 0), the free plant."""
    from scipy.integrate import solve_ivp

    from planner.sim.braked import simulate_braked

    p = Problem.from_text(NO_SCENE)
    robot = load_robot(p)
    x0 = np.array([0.0, 0.5, 0.0, 0.0])
    held = simulate_braked(robot, ["joint2"], [2.0], _Hold(1.0, 2.0), x0, 0.3)
    assert np.all(held.x[:, 3] == 0.0) and np.all(held.x[:, 1] == 0.5) and held.x[-1, 2] > 1.0
    brake = held.trajectory.brake(held.t[10:12])[:, 0]
    _, lock = _lock_torque(robot, held.x[10, :2], held.x[10, 2:], np.array([1.0]), 0.0)
    assert brake[0] == pytest.approx(lock, abs=1e-9) and abs(lock) < 2.0
    c = 0.2 * abs(lock)  # too weak to hold: it slips from the start
    slip = simulate_braked(robot, ["joint2"], [2.0], _Hold(1.0, c), x0, 0.3)
    sign = np.sign(slip.x[5, 3])
    assert np.all(np.sign(slip.x[1:, 3]) == sign)

    def f(t, y):
        tau = robot.B @ np.array([1.0]) + np.array([0.0, -c * sign])
        return np.r_[y[2:], pin.aba(robot.model, robot.model.createData(), y[:2], y[2:], tau)]

    ref = solve_ivp(f, (0.0, 0.3), x0, method="DOP853", rtol=1e-11, atol=1e-11, dense_output=True)
    np.testing.assert_allclose(slip.x[:, :2], ref.sol(slip.t).T[:, :2], atol=1e-6)
    assert np.abs(slip.trajectory.brake(slip.t[1:])[:, 0] + c * sign).max() < 1e-12
    free = simulate_braked(robot, ["joint2"], [2.0], _Hold(1.0, 0.0), x0, 0.3)
    assert np.abs(free.x[:, :2] - slip.x[:, :2]).max() > 1e-3


@pytest.mark.slow
def test_brake_tvlqr_tracks_the_scenario_without_collision(searched):
    """Claim (item 4): TVLQR per phase with the brake torque as its second input where the plan
    slips tracks the full-torque plan on the braked plant: the nominal run ends within 1e-2 of the
    goal and never nearer an obstacle than 5 mm; with the brake left released (a controller
    without brake commands) the same run misses the goal by more than 0.1."""
    from planner.closed_loop.study import run_study

    p = scenario()
    study = run_study(p, searched.robot, searched.trajectory, case_sets=["nominal"])
    (row,) = study.table()
    assert row["success"] and row["final_error"] < 1e-2 and row["least_clearance"] > 0.005, row
    from planner.control.brake_tvlqr import BrakeTVLQR
    from planner.sim.braked import simulate_braked

    controller = BrakeTVLQR(searched.robot, searched.trajectory, [2.0])
    controller.brake_command = lambda t, x: np.zeros(1)
    tr = searched.trajectory
    result = simulate_braked(searched.robot, ["joint2"], [2.0], controller, tr.state(0)[0], tr.duration + 3.0)
    assert np.linalg.norm(result.x[-1] - tr.state(tr.tf)[0]) > 0.1


THREE_LINK = """
name: three_link_two_brakes
robot:
  name: {urdf}
  joints: {{joint1: {{effort_limit: 5.0}}, joint2: {{brake_torque: 3.0}}, joint3: {{brake_torque: 3.0}}}}
task:
  kind: rest_to_rest
  initial: {{q: [0, 0, 0]}}
  final: {{q: [pi/2, 0.6, -0.6]}}
objective: {{time: 1, effort: 1.0e-3}}
horizon: {{T: free}}
scene:
  obstacles:
    - {{type: circle, name: wall, center: [-0.9, 0.9], radius: 0.15}}
"""
"""A planar three-link arm of our own (uniform 1 kg, 0.6 m rods), joint 1 actuated, joints 2 and 3
passive with brakes: a second robot for the brakes' code, which was written on the seed's arm."""


def _three_link(tmp_path: Path) -> Problem:
    from planner.robots import serial_chain

    urdf = tmp_path / "three.urdf"
    serial_chain(3, 1.0, 0.6, 0.3, 1.0 * 0.6**2 / 12, passive=[2, 3], planar=True, path=urdf)
    return Problem.from_text(THREE_LINK.format(urdf=urdf), tmp_path / "three.yaml")


def test_two_brakes_lock_any_subset(tmp_path):
    """Claim: on a three-link arm with brakes on joints 2 and 3, holding either one, both or
    none gives Pinocchio's accelerations with the held joints locked (1e-9), the lock torques
    solving M^-1's held block (an independent numpy solve)."""
    p = _three_link(tmp_path)
    robot = load_robot(p)
    task = build_ocp(p, robot)
    rng = np.random.default_rng(5)
    model, data = robot.model, robot.model.createData()
    for hold in ([1, 0], [0, 1], [1, 1], [0, 0]):
        q, v = rng.uniform(-2, 2, 3), rng.uniform(-3, 3, 3)
        u, tau_b = rng.uniform(-5, 5, 1), rng.uniform(-1, 1, 2)
        z = np.r_[u, tau_b, hold]
        a = np.asarray(task.ocp.dynamics(np.r_[q, v], z)).ravel()[3:]
        tau = robot.B @ u + np.r_[0.0, tau_b]
        free = pin.aba(model, data, q, v, tau).copy()
        Minv = np.linalg.inv(pin.crba(model, data, q))
        held = [1 + i for i in range(2) if hold[i]]
        ref = free.copy()
        if held:
            lam = np.linalg.solve(Minv[np.ix_(held, held)], -free[held])
            ref = free + Minv[:, held] @ lam
        np.testing.assert_allclose(a, ref, atol=1e-9)
        assert np.all(np.abs(a[held]) < 1e-9)


CHAIN_MODES = {"joint2": ["A", "P", "A", "A", "P", "A"], "joint3": ["P", "A", "A", "P", "A", "A"]}
"""The modes the A/P chain chooses for the three-link scene (10 deg lattice): each joint held
in two phases in a row, and both held at the end."""


def _dependent_rows(problem: Problem, task, intervals: int) -> int:
    """Equality rows of the phased NLP (optimized phase lengths, as the pipeline builds it) that
    depend on the others: its equality Jacobian's rank deficiency in the free variables, at a
    random point within the bounds (numpy's SVD rank)."""
    import casadi as ca

    from planner.planning.steps import transcription_of

    disc = transcription_of(problem.transcription).build(
        task.ocp, np.full(intervals, 1.0 / intervals), optimize_lengths=True
    )
    eq, free = np.flatnonzero(disc.lbg == disc.ubg), np.flatnonzero(disc.lbw != disc.ubw)
    lb, ub = np.clip(disc.lbw, -1, 1), np.clip(disc.ubw, -1, 1)
    w = np.where(lb == ub, lb, np.random.default_rng(0).uniform(lb, ub))
    jac = ca.Function("equality_jacobian", [disc.w, disc.p], [ca.jacobian(disc.g, disc.w)])
    J = np.array(jac(w, np.zeros(disc.p.numel())))[np.ix_(eq, free)]
    return len(eq) - int(np.linalg.matrix_rank(J))


def test_a_joint_held_across_phases_adds_no_dependent_rows(tmp_path):
    """Claim: with the chain's modes on the three-link arm (a joint held in consecutive phases and
    at the end of a rest-to-rest task), the phased NLP's equality Jacobian has full row rank: the
    held joint is bounded at rest only where its hold begins, and the final node leaves its
    velocity to the hold. Damaged: bounding it again where a hold continues and keeping the
    final bound gives 5 dependent rows (2 continued holds of joint 3, 1 of joint 2, 2 final
    velocities): IPOPT had not solved that NLP from the chain's guess after 10 min, and solved
    it without them in 82 s (N = 60)."""
    import dataclasses

    p = _three_link(tmp_path)
    p.task.modes = CHAIN_MODES
    p.transcription.intervals = 30
    task = build_ocp(p, load_robot(p))
    held = [ph.held.tolist() for ph in task.ocp.phases]
    assert held == [[4], [5], [4, 5], [4], [5], [4, 5]]  # v2, v3
    assert _dependent_rows(p, task, 30) == 0
    damaged = []
    for ph in task.ocp.phases:
        x0_lower, x0_upper = ph.x0_lower.copy(), ph.x0_upper.copy()
        x0_lower[ph.held] = x0_upper[ph.held] = 0.0
        damaged.append(dataclasses.replace(ph, x0_lower=x0_lower, x0_upper=x0_upper, held=None))
    task.ocp.phases = damaged
    assert _dependent_rows(p, task, 30) == 5
