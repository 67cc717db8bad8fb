"""Book chapter 4: planar manipulators with a passive first joint.

Motion-state constraints (4.1), target angles (4.2-4.4), the staged Lyapunov controllers in the
Pinocchio plant, and the optimal rest-to-rest alternative tracked with TVLQR, side by side with the
staged method (problems/book_4_2_planar_acrobot.yaml, book_4_3_planar_paa.yaml).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from planner import robots
from planner.closed_loop.staged_vs_optimal import run_staged, run_tvlqr
from planner.errors import PlanningError, RobotError
from planner.guesses.passive_path import passive_path, passive_path_guess
from planner.methods.motion_constraints import (
    AcrobotAngleConstraint,
    acrobot_targets,
    integrability,
    momentum_drift,
    momentum_function,
    velocity_constraint,
)
from planner.methods.target_angles import (
    end_point,
    sequential_final,
    sequential_targets,
    stage_shift,
    two_stage_targets,
)
from planner.planning import plan
from planner.problem import PerturbationSpec, Problem
from planner.tasks import build_ocp, load_robot
from planner.trajectory import verify

PROBLEMS = Path(__file__).parents[1] / "problems"
BOOK_42_Q1, BOOK_42_Q2 = -1.99917, 14.10637  # the digest's [CHECK] values, book 4.2
PAA_TARGET = (1.7, -1.2)  # book (4.102) [m]
PA3_TARGET = (-0.5, 1.8)  # the planner's 4.4 example [m] (the book's numbers are not in the file)


@pytest.fixture(scope="module")
def acrobot():
    return robots.load("planar_acrobot")


@pytest.fixture(scope="module")
def paa():
    return robots.load("planar_paa")


@pytest.fixture(scope="module")
def paa_targets(paa):
    return sequential_targets(paa, PAA_TARGET, ["joint2", "joint3"], starts=60)


# ----------------------------------------------------------------------------- 4.1 constraints
def test_momentum_function_is_the_passive_row_of_M_v(paa):
    """M_p(q) v from CasADi equals row 1 of pin.crba(q) v at random states (1e-12)."""
    f = momentum_function(paa)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, v = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 3)
        assert float(f(q, v)) == pytest.approx(float(paa.mass_matrix_numeric(q)[0] @ v), abs=1e-12)
    g = velocity_constraint(paa, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    assert float(g(np.zeros(3), np.array([0.0, 1.0, 0.0]))) == pytest.approx(0.0, abs=1e-14)


def test_acrobot_closed_form_matches_quadrature_over_several_turns(acrobot):
    """The closed form of (4.15) (correct sqrt, continuous branch) equals a numerical quadrature
    of q1' = slope(q2) q2' for multi-turn q2 in both directions (1e-10 rad); the digest's
    coefficients: gamma = -0.75047, rho = 0.49981, shift per turn 0.78392 rad."""
    c = AcrobotAngleConstraint.of(acrobot)
    assert c.gamma == pytest.approx(-0.75047, abs=1e-5)
    assert c.rho == pytest.approx(0.49981, abs=1e-5)
    assert c.shift_per_turn == pytest.approx(-0.78392, abs=1e-5)
    for start, end in [(0.0, 14.10637), (0.3, -9.0), (-2.0, 20.0), (1.0, 1.5)]:
        integral, _ = quad(c.slope, start, end, limit=400, epsabs=1e-13, epsrel=1e-13)
        assert float(c.q1(end, 0.2, start)) == pytest.approx(0.2 + integral, abs=1e-10)
    # the quadrature of target_angles (64-point Gauss per half turn) agrees as well
    assert stage_shift(acrobot, np.zeros(2), "joint2", 14.10637) == pytest.approx(
        float(c.q1(14.10637)), abs=1e-12
    )


def test_integrability_test_says_yes_for_n2_and_no_for_the_paa():
    """Frobenius test of (4.31)-(4.37): the planar Acrobot has an angle constraint, the PAA and
    the PA^3 only a velocity constraint, the vertical Acrobot (gravity on the passive joint)
    neither."""
    planar = integrability(robots.load("planar_acrobot"))
    assert planar.partially and planar.completely
    for name in ("planar_paa", "planar_pa3"):
        result = integrability(robots.load(name))
        assert result.partially and not result.completely
        assert result.frobenius_max > 1e-2
    assert not integrability(robots.load("spong_acrobot")).partially


# ----------------------------------------------------------------------------- target angles
def test_acrobot_target_enumeration_reproduces_the_book_and_finds_its_sign_error(acrobot):
    """(4.48)-(4.51) with the min-|n2| rule: n1 = -1, n2 = 2, q1 = -1.999, q2 = 14.106 rad for
    q1d = +4.284 rad; the printed q1d = -4.284 rad has no target within 0.008 rad for |n| <= 40."""
    c = AcrobotAngleConstraint.of(acrobot)
    t = acrobot_targets(c, 4.284, 1.54)
    assert (t.n1, t.n2) == (-1, 2)
    assert t.q1 == pytest.approx(BOOK_42_Q1, abs=1e-5)
    assert t.q2 == pytest.approx(BOOK_42_Q2, abs=1e-5)
    with pytest.raises(PlanningError, match="no target"):
        acrobot_targets(c, -4.284, 1.54)


def test_paa_targets_satisfy_the_constraint_and_the_printed_ones_do_not(paa, paa_targets):
    """4.3: our stage targets put the end point at (1.7, -1.2) m (1e-9) and reproduce the digest's
    solution (q2, q3) = (-4.5531, 10.9839), q1 = 3.4032 rad (1e-4); the book's printed
    [5.505, -7.804, 5.686] make q1 end at 5.7157 rad and the end point about 0.44 m off."""
    assert paa_targets.error < 1e-9
    assert paa_targets.targets["joint2"] == pytest.approx(-4.5531, abs=1e-4)
    assert paa_targets.targets["joint3"] == pytest.approx(10.9839, abs=1e-4)
    assert paa_targets.q_final[0] == pytest.approx(3.4032, abs=1e-4)
    book = sequential_final(paa, np.zeros(3), [("joint2", -7.804), ("joint3", 5.686)])
    assert book[0] == pytest.approx(5.7157, abs=1e-3)
    off = np.linalg.norm(end_point(paa, book) - PAA_TARGET)
    assert off == pytest.approx(0.439, abs=0.005)
    # the printed angles do satisfy the kinematics with the printed q1 (the error is the constraint)
    assert np.linalg.norm(end_point(paa, np.array([5.505, -7.804, 5.686])) - PAA_TARGET) < 0.01


# ----------------------------------------------------------------------------- staged controllers
def test_book_4_2_staged_controller_converges_to_the_targets(acrobot):
    """4.2 reproduced in the Pinocchio plant: q -> (-1.999, 14.106) rad (errors < 1e-3),
    max |tau2| < 3 N m as the book says (2.883), M_p v below 1e-9."""
    c = AcrobotAngleConstraint.of(acrobot)
    t = acrobot_targets(c, 4.284, 1.54)
    target = end_point(acrobot, np.array([t.q1, t.q2]))
    row, result, _ = run_staged(acrobot, [{"joint2": t.q2}], target, 20.0, lam=1.8)
    q = result.x[-1, :2]
    assert abs(q[0] - BOOK_42_Q1) < 1e-3 and abs(q[1] - BOOK_42_Q2) < 1e-3
    assert row.max_abs_u["joint2"] == pytest.approx(2.883, abs=0.002)
    assert row.max_abs_u["joint2"] < 3.0
    assert row.momentum_drift < 1e-9
    assert row.time_to_target == pytest.approx(11.11, abs=0.05)  # within 1 mm of the end point


@pytest.mark.slow  # a book reproduction of 30-40 s: make test-fast stays under 3 minutes
def test_book_4_3_staged_controller_reaches_the_end_point_with_our_targets_not_the_books(paa, paa_targets):
    """4.3 in the Pinocchio plant (two stages, thresholds 0.001, lambda = 1.9): our targets put
    the end point within 1e-3 m of (1.7, -1.2); the printed targets land about 0.44 m off.
    M_p v stays below 1e-9 in both runs."""
    stages = [{"joint2": paa_targets.targets["joint2"]}, {"joint3": paa_targets.targets["joint3"]}]
    row, _, controller = run_staged(paa, stages, PAA_TARGET, 30.0, lam=1.9)
    assert row.final_error < 1e-3
    assert len(controller.switch_times) == 1 and 8.0 < controller.switch_times[0] < 10.0
    assert row.momentum_drift < 1e-9
    book, result, _ = run_staged(paa, [{"joint2": -7.804}, {"joint3": 5.686}], PAA_TARGET, 30.0, lam=1.9)
    assert book.final_error == pytest.approx(0.439, abs=0.01)
    assert result.x[-1, 0] == pytest.approx(5.7157, abs=2e-3)
    assert book.momentum_drift < 1e-9


@pytest.mark.slow  # a book reproduction of 30-40 s: make test-fast stays under 3 minutes
def test_book_4_4_two_stage_scheme_for_a_pa3():
    """4.4 (n = 4): stage 1 moves joints 2 and 3 together (joint 4 held), stage 2 the virtual
    Acrobot's joint 4. q1mid from the stage-1 motion matches the simulated q1 at the switch
    (1e-4 rad), and the closed loop puts the end point within 1e-6 m of the target (README)."""
    robot = robots.load("planar_pa3")
    found = two_stage_targets(robot, PA3_TARGET, ["joint2", "joint3"], "joint4", starts=6, seed=0)
    assert found.error < 1e-9
    stages = [found.stage1, dict([found.virtual])]
    row, result, controller = run_staged(robot, stages, PA3_TARGET, 30.0, lam=1.8, tolerance=1e-4)
    assert len(controller.switch_times) == 1
    k = int(np.searchsorted(result.t, controller.switch_times[0]))
    assert result.x[k, 0] == pytest.approx(found.q_mid[0], abs=1e-4)
    assert row.final_error < 1e-6, row.final_error  # README: "end point within 1e-6 m"
    assert row.momentum_drift < 1e-9
    with pytest.raises(RobotError, match="virtual joint"):
        two_stage_targets(robot, PA3_TARGET, ["joint2", "joint4"], "joint4")


# ----------------------------------------------------------------------------- optimal alternative
def test_passive_path_guess_is_dynamically_consistent(paa, paa_targets):
    """The passive-path guess (active joints on minimum-jerk stages, q1 from the conserved
    momentum) satisfies the passive dynamics: pin.rnea's passive torque on the interpolated guess
    is the interpolation error only (below 5e-4 N m at 400 samples per stage, and 8x smaller, to
    within 2x, at twice the samples: third order), M_p v = 0 (1e-10), it reaches the stage
    targets' end point (1e-8 m), and replaying its torques open loop follows it (1e-3 rad)."""
    from planner.control import FeedforwardReplay
    from planner.sim import simulate

    stages = [{"joint2": paa_targets.targets["joint2"]}, {"joint3": paa_targets.targets["joint3"]}]
    traj = passive_path(paa, np.zeros(6), stages, 3.0)
    coarse = verify(traj, paa, per_interval=20).max_passive_residual
    fine = verify(
        passive_path(paa, np.zeros(6), stages, 3.0, samples_per_stage=800), paa, per_interval=20
    ).max_passive_residual
    assert coarse < 5e-4
    assert 4.0 < coarse / fine < 16.0
    x = traj.state(traj.knots)  # the samples themselves (between them: interpolation error)
    assert momentum_drift(paa, x[:, :3], x[:, 3:]) < 1e-10
    assert np.linalg.norm(end_point(paa, x[-1, :3]) - PAA_TARGET) < 1e-8
    replay = simulate(paa, FeedforwardReplay(traj), np.zeros(6), 3.0, plant_dt=1e-4, control_dt=1e-4)
    assert np.max(np.abs(replay.x[-1] - x[-1])) < 1e-3
    problem = Problem.from_yaml(PROBLEMS / "book_4_3_planar_paa.yaml")
    task = build_ocp(problem, load_robot(problem))
    guess = passive_path_guess(task, starts=60)
    assert guess.info["stages"] == [
        {"joint2": pytest.approx(paa_targets.targets["joint2"])},
        {"joint3": pytest.approx(paa_targets.targets["joint3"])},
    ]


@pytest.fixture(scope="module")
def book_4_3_plan():
    return plan(Problem.from_yaml(PROBLEMS / "book_4_3_planar_paa.yaml"))


@pytest.fixture(scope="module")
def book_4_2_plan():
    return plan(Problem.from_yaml(PROBLEMS / "book_4_2_planar_acrobot.yaml"))


def _optimal_vs_staged(name, robot, stages, target, lam, Q, R, result=None):
    """Plan the problem (unless planned), run the staged method, then track the plan with TVLQR
    saturated at the staged method's own peak torques (so the *applied* peak is at most the staged
    one by construction: the tests compare the *commanded* torque, see ``_commanded``)."""
    result = result or plan(Problem.from_yaml(PROBLEMS / f"{name}.yaml"))
    assert result.solved, result.reason
    staged, _, _ = run_staged(robot, stages, target, 30.0, lam=lam)
    traj = result.trajectory
    ours, sim = run_tvlqr(robot, traj, target, traj.duration + 2.0, Q=Q, R=R, saturation=staged.max_abs_u)
    return result, staged, ours, sim


def _commanded(robot, sim, saturation):
    """Per active joint: the peak of the TVLQR's commanded (unsaturated) torque [N m] and the
    fraction of control samples at which the command exceeds the saturation (so is clipped)."""
    u = np.abs(sim.commanded)
    return {
        j: (float(np.max(u[:, i])), float(np.mean(u[:, i] > saturation[j])))
        for i, j in enumerate(robot.actuated)
    }


@pytest.mark.slow
def test_book_4_2_optimal_rest_to_rest_beats_the_staged_method(acrobot, book_4_2_plan):
    """4.2: minimum time under 90 % of the staged method's peak torque (2.595 N m): T* = 2.013 s
    (5e-4), ending at q1 = -1.99917 rad. Tracked with TVLQR saturated at the staged peak (2.8828
    N m): within 1 mm at 2.00 s (5e-3) vs 11.11 s, ratio 0.180 (5e-4); the applied peak 2.70-2.71
    N m (the README's range, 5e-3 outside it: the TVLQR's feedback peak follows the plan's refined
    mesh, 2.7005 N m on 286 intervals, 2.7108 on 287, from two plans whose T* agree to 1e-7 s and
    whose NLP derivatives agree to rounding), ratio 0.94 to the staged peak (5e-3), and the *commanded* peak is below the saturation
    too (never clipped: the 0.94 is a result, not the clip); int u^2 ratio 2.35 (5e-3); final error
    3.8e-6 m (5e-8), M_p v below 1e-9. These are the README's figures at the precision printed."""
    c = AcrobotAngleConstraint.of(acrobot)
    t = acrobot_targets(c, 4.284, 1.54)
    target = end_point(acrobot, np.array([t.q1, t.q2]))
    result, staged, ours, sim = _optimal_vs_staged(
        "book_4_2_planar_acrobot",
        acrobot,
        [{"joint2": t.q2}],
        target,
        1.8,
        [1000, 1000, 100, 100],
        0.01,
        book_4_2_plan,
    )
    assert result.trajectory.duration == pytest.approx(2.013, abs=5e-4)
    assert result.trajectory.state(result.trajectory.tf)[0][0] == pytest.approx(BOOK_42_Q1, abs=1e-4)
    assert ours.time_to_target == pytest.approx(2.00, abs=5e-3)
    assert ours.time_to_target / staged.time_to_target == pytest.approx(0.180, abs=5e-4)
    assert 2.695 <= ours.max_abs_u["joint2"] <= 2.715, ours.max_abs_u
    assert ours.max_abs_u["joint2"] / staged.max_abs_u["joint2"] == pytest.approx(0.94, abs=5e-3)
    peak, clipped = _commanded(acrobot, sim, staged.max_abs_u)["joint2"]
    assert peak < staged.max_abs_u["joint2"] and clipped == 0.0, (peak, clipped)
    assert ours.effort / staged.effort == pytest.approx(2.35, abs=5e-3)
    assert ours.final_error == pytest.approx(3.8e-6, abs=5e-8)
    assert ours.momentum_drift < 1e-9


@pytest.mark.slow
def test_book_4_3_optimal_rest_to_rest_beats_the_staged_method(paa, paa_targets, book_4_3_plan):
    """4.3: minimum time under 90 % of the staged method's peak torques (7.03, 1.71 N m), all
    active joints at once: T* = 1.562 s (5e-4; the screened passive-path guesses reach this basin
    from several stage-order and horizon starts; the single guess of the first wave ended at
    2.0305 s, or 1.9729 s on another machine). The staged method: peaks 7.806 / 1.897 N m (5e-4),
    within 1 mm at 17.78 s (0.05). Tracked with TVLQR saturated at those peaks: within 1 mm of
    (1.7, -1.2) m at 1.55 s (5e-3), ratio 0.087 (5e-4) to the staged time; applied peaks 7.12 N m
    (5e-3) and joint 3 at its clip. The *commanded* (unsaturated) torque shows what the clip hides:
    joint 2 peaks at 7.12 N m (5e-3; ratio 0.91 to the staged peak) and is never clipped; joint 3's
    command peaks at 1.897 N m (5e-4; ratio 1.00), above the clip by less than 1e-3 N m and clipped
    on less than 0.1 % of the control samples (1 of 3562 here). int u^2 ratio 1.98 (5e-3); final
    error < 1e-5 m, M_p v below 1e-9. The README's figures at the precision printed."""
    stages = [{"joint2": paa_targets.targets["joint2"]}, {"joint3": paa_targets.targets["joint3"]}]
    result, staged, ours, sim = _optimal_vs_staged(
        "book_4_3_planar_paa",
        paa,
        stages,
        PAA_TARGET,
        1.9,
        [1000, 1000, 1000, 100, 100, 100],
        0.01,
        book_4_3_plan,
    )
    assert result.trajectory.duration == pytest.approx(1.562, abs=5e-4)
    coarse = [row["T"] for row in result.screening.rows if row["success"]]
    assert sum(abs(T - min(coarse)) < 1e-3 * min(coarse) for T in coarse) >= 2  # not one lucky start
    assert staged.time_to_target == pytest.approx(17.78, abs=0.05)
    assert staged.max_abs_u["joint2"] == pytest.approx(7.806, abs=5e-4)
    assert staged.max_abs_u["joint3"] == pytest.approx(1.897, abs=5e-4)
    assert ours.time_to_target / staged.time_to_target == pytest.approx(0.087, abs=5e-4)
    assert ours.time_to_target == pytest.approx(1.55, abs=0.005)
    assert ours.max_abs_u["joint2"] == pytest.approx(7.12, abs=0.005)
    assert ours.effort / staged.effort == pytest.approx(1.98, abs=0.005)
    commanded = _commanded(paa, sim, staged.max_abs_u)
    (peak2, clipped2), (peak3, clipped3) = commanded["joint2"], commanded["joint3"]
    assert peak2 == pytest.approx(7.12, abs=5e-3) and clipped2 == 0.0, commanded
    assert peak2 / staged.max_abs_u["joint2"] == pytest.approx(0.91, abs=5e-3), commanded
    assert peak3 == pytest.approx(1.897, abs=5e-4), commanded
    assert peak3 / staged.max_abs_u["joint3"] == pytest.approx(1.00, abs=5e-3), commanded
    assert peak3 - staged.max_abs_u["joint3"] < 1e-3 and clipped3 < 1e-3, commanded
    assert ours.final_error < 1e-5
    assert ours.momentum_drift < 1e-9
    assert staged.final_error < 1e-3


def _iterations(result) -> int:
    """NLP iterations of a plan: its screened starts and its fine solves."""
    return sum(r["iterations"] for r in result.screening.rows) + sum(c.iterations for c in result.candidates)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_book_4_3_minimum_time_does_not_hang_on_rounding(book_4_3_plan, seed):
    """The 4.3 plan from guesses perturbed at rounding level (every guess scaled by 1 + 1e-10 r,
    r ~ N(0, 1), seeded) reaches the same T* within 0.1 % with at most twice the NLP iterations
    (screening and fine solves together). The first wave's single-guess solve did not: on other
    machines it ended at 1.9729 s after 40 minutes, or at 2.122 s."""
    problem = Problem.from_yaml(PROBLEMS / "book_4_3_planar_paa.yaml")
    problem.initial_guess.perturbation = PerturbationSpec(relative=1e-10, seed=seed)
    perturbed = plan(problem)
    assert perturbed.solved, perturbed.reason
    assert perturbed.trajectory.duration == pytest.approx(book_4_3_plan.trajectory.duration, rel=1e-3)
    assert _iterations(perturbed) <= 2 * _iterations(book_4_3_plan)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_book_4_2_minimum_time_does_not_hang_on_rounding(book_4_2_plan, seed):
    """Issue 11's fragility test on 4.2: its passive-path guesses perturbed at rounding level
    (1 + 1e-10 r, r ~ N(0, 1), seeded) reach the same T* within 0.1 %, solved, with at most twice
    the NLP iterations of the unperturbed plan."""
    problem = Problem.from_yaml(PROBLEMS / "book_4_2_planar_acrobot.yaml")
    problem.initial_guess.perturbation = PerturbationSpec(relative=1e-10, seed=seed)
    perturbed = plan(problem)
    assert perturbed.solved, perturbed.reason
    assert perturbed.trajectory.duration == pytest.approx(book_4_2_plan.trajectory.duration, rel=1e-3)
    assert _iterations(perturbed) <= 2 * _iterations(book_4_2_plan)


def test_end_point_of_the_book_4_2_target(acrobot):
    """The 4.2 end point used as the 1 mm target: q = (-1.99917, 14.10637) rad (x = -sum L sin,
    y = sum L cos per (4.68))."""
    q = np.array([BOOK_42_Q1, BOOK_42_Q2])
    expected = np.array([-math.sin(q[0]) - math.sin(q[0] + q[1]), math.cos(q[0]) + math.cos(q[0] + q[1])])
    assert np.allclose(end_point(acrobot, q), expected, atol=1e-4)
