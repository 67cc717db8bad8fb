"""Seed 002: the 3R arm with a passive third joint in a horizontal plane.

The seed's flatness-based plan (center of percussion as flat output, dynamic compensator,
7th-degree polynomials), what it really does with the seed's numbers, and the optimal-control
alternative (problems/seed002_reorientation.yaml).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner import robots
from planner.methods.flatness import (
    FreeLink,
    center_of_percussion,
    flat_output,
    link_motion,
    seed002_plan,
)
from planner.planning import plan
from planner.planning.smooth import smooth_rest_to_rest
from planner.problem import Problem
from planner.trajectory import verify

PROBLEM = Path(__file__).parents[1] / "problems" / "seed002_reorientation.yaml"
K = 2.0 / 3.0


@pytest.fixture(scope="module")
def robot():
    return robots.load("seed002_3r")


@pytest.fixture(scope="module")
def seed_plan(robot):
    return seed002_plan(robot)


def link3_angle(robot, q: np.ndarray) -> np.ndarray:
    """Absolute angle of link 3 from +x [rad], from the frames (joint3 -> tip), continuous."""
    angles = []
    for qi in np.atleast_2d(q):
        a, _ = robot.frame_placement_numeric(qi, "joint3")
        b, _ = robot.frame_placement_numeric(qi, "tip")
        angles.append(np.arctan2(b[1] - a[1], b[0] - a[0]))
    return np.unwrap(angles)


def seed_effort(plan) -> float:
    """int u^T u dt of the seed's actuated torques [N^2 m^2 s] (trapezoid over its samples)."""
    return float(np.trapezoid(np.sum(plan.tau[:, :2] ** 2, axis=1), plan.t))


def passive_joint_position(robot, q: np.ndarray) -> np.ndarray:
    return robot.frame_placement_numeric(q, "joint3")[0][:2]


# ------------------------------------------------------------------------------ the free link
def test_center_of_percussion_of_a_uniform_rod_is_two_thirds_of_its_length():
    """k = (I_G + m l^2) / (m l) = (1/12 + 1/4) / (1/2) = 2/3 m for a uniform 1 kg, 1 m rod
    pivoting at one end (seed Table 1), exact to rounding."""
    assert center_of_percussion(1.0, 0.5, 1.0 / 12.0) == pytest.approx(K, abs=1e-15)


def test_seed002_3r_link3_has_its_center_of_percussion_at_two_thirds_of_a_metre(robot):
    """Read from the URDF (inertia written to 12 significant digits): 2/3 m to 1e-12 m."""
    link = FreeLink.of_robot(robot, "joint3")
    assert (link.mass, link.com) == pytest.approx((1.0, 0.5), abs=1e-12)
    assert link.k == pytest.approx(K, abs=1e-12)
    assert link.com_angle == pytest.approx(np.pi / 2, abs=1e-15)


# ------------------------------------------------------------------------------ the flat output
def _random_flat_output(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    flat = rng.normal(size=(5, n, 2))
    flat[2] += 0.5 * np.sign(flat[2])  # |y''| well away from the singularity xi = 0
    return flat


def test_flat_output_map_round_trip():
    """(y, ..., y'''') -> link and compensator state -> (y, y', y'', y''') reproduces the flat
    output, and y'''' = (sigma1 - xi th'^2) e + (2 eta th' + xi th'') e_perp (seed (14)), to
    1e-12 on 200 random points with |y''| >= 0.5."""
    flat = _random_flat_output(200)
    for sign in (-1.0, 1.0):
        m = link_motion(flat, K, sign)
        assert np.all(np.sign(m.xi) == sign)
        again = flat_output(m.p, m.dp, m.theta, m.dtheta, m.xi, m.eta, K)
        np.testing.assert_allclose(again, flat[:4], atol=1e-12)
        e = np.column_stack([np.cos(m.theta), np.sin(m.theta)])
        n = np.column_stack([-np.sin(m.theta), np.cos(m.theta)])
        along, across = m.sigma - m.xi * m.dtheta**2, 2 * m.eta * m.dtheta + m.xi * m.ddtheta
        y4 = along[:, None] * e + across[:, None] * n
        np.testing.assert_allclose(y4, flat[4], atol=1e-12)


def test_link_state_round_trip():
    """Link state (p, p', th, th') with the compensator (xi, eta) -> flat output -> the same
    state, to 1e-12 (angles modulo 2 pi)."""
    rng = np.random.default_rng(1)
    n = 200
    p, dp = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    theta, dtheta = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n)
    xi, eta = -rng.uniform(0.1, 2.0, n), rng.normal(size=n)
    flat = np.concatenate([flat_output(p, dp, theta, dtheta, xi, eta, K), rng.normal(size=(1, n, 2))])
    m = link_motion(flat, K, sign=-1.0)
    np.testing.assert_allclose(np.cos(m.theta - theta), 1.0, atol=1e-12)
    for got, want in ((m.p, p), (m.dp, dp), (m.dtheta, dtheta), (m.xi, xi), (m.eta, eta)):
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_inverse_map_satisfies_the_passive_link_constraint():
    """-x'' sin th + y'' cos th + k th'' = 0 (seed (2)) for every inverse-mapped sample, to 1e-12 m/s^2."""
    m = link_motion(_random_flat_output(200, seed=2), K, sign=-1.0)
    residual = -m.ddp[:, 0] * np.sin(m.theta) + m.ddp[:, 1] * np.cos(m.theta) + K * m.ddtheta
    assert np.max(np.abs(residual)) < 1e-12


# ------------------------------------------------------------------------------ the seed's plan
def test_flatness_plan_leaves_the_passive_joint_torque_free(robot, seed_plan):
    """pin.rnea of (q, v, a) from the flat output: the passive joint's torque is zero to rounding
    (measured 1.5e-15 N m, while joint 1 needs up to 28 N m); tolerance 1e-12 N m."""
    assert np.max(np.abs(seed_plan.passive_torque)) < 1e-12
    assert np.max(np.abs(seed_plan.tau[:, :2])) > 1.0


def test_flatness_trajectory_verifies_between_its_samples(robot):
    """The Trajectory (Hermite splines through 4001 samples of q, v, a) passes the project's
    verification: passive residual < 1e-6 N m on 20 points per sample interval (interpolation
    error, measured 2.5e-7 N m), so q, v and a are consistent derivatives."""
    trajectory = seed002_plan(robot, samples=4001).trajectory
    assert verify(trajectory, robot, passive_tolerance=1e-6).ok


def test_flatness_plan_rests_at_the_seeds_start_and_goal(robot, seed_plan):
    """Seed (24)-(25): passive joint at (0.5, 1.0) m at t = 0 and T = 10 s, link 3 at 90 deg
    then 0 deg (modulo 360), at rest: all to 1e-12."""
    traj = seed_plan.trajectory
    assert traj.duration == pytest.approx(10.0, abs=1e-15)
    q0, qT = traj.q(0.0)[0], traj.q(10.0)[0]
    for q in (q0, qT):
        np.testing.assert_allclose(passive_joint_position(robot, q), [0.5, 1.0], atol=1e-12)
    assert link3_angle(robot, q0)[0] == pytest.approx(np.pi / 2, abs=1e-12)
    assert np.cos(link3_angle(robot, qT)[0]) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(traj.v(0.0)[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(traj.v(10.0)[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(seed_plan.link.xi[[0, -1]], [-0.1, -0.1], atol=1e-12)


def test_seed_compensator_spins_link3_by_plus_270_degrees_not_minus_90(robot, seed_plan):
    """With xi = -0.1 m/s^2 and eta = 0 at both ends (the seed gives no eta), the link turns by
    +270 deg: the center of percussion's acceleration first points along its displacement
    (+2/3, -2/3) m, then against it, and the link, antiparallel to y'', follows. Measured both
    from the flat output and from the robot's frames along the motion, to 1e-9 rad."""
    assert seed_plan.link_rotation == pytest.approx(1.5 * np.pi, abs=1e-9)
    angle = link3_angle(robot, seed_plan.q)
    assert angle[-1] - angle[0] == pytest.approx(1.5 * np.pi, abs=1e-9)


def test_seed_plan_accelerations_jump_at_both_ends(seed_plan):
    """At rest the center of percussion still accelerates (y'' = xi e): the passive joint starts
    with e . p'' = xi = -0.1 m/s^2 along the link (exact) and p''(0) = (-0.0267, -0.1) m/s^2,
    so every joint acceleration and both torques jump from zero at t = 0 and back at t = T
    (values for seed002_3r's 2 kg links; to 1e-6)."""
    m = seed_plan.link
    e0 = np.array([np.cos(m.theta[0]), np.sin(m.theta[0])])
    assert e0 @ m.ddp[0] == pytest.approx(-0.1, abs=1e-12)
    np.testing.assert_allclose(m.ddp[0], [-0.4 / 15, -0.1], atol=1e-9)
    np.testing.assert_allclose(m.ddp[-1], [-0.1, -0.4 / 15], atol=1e-9)
    np.testing.assert_allclose(seed_plan.start_acceleration, [-0.0550793, 0.0728252, -0.0577459], atol=1e-6)
    np.testing.assert_allclose(seed_plan.end_acceleration, [0.0447013, 0.0492641, -0.0539654], atol=1e-6)
    np.testing.assert_allclose(seed_plan.tau[0, :2], [-0.286523, 0.223105], atol=1e-6)
    np.testing.assert_allclose(seed_plan.tau[-1, :2], [0.280489, 0.187191], atol=1e-6)


def test_seed_plan_spins_through_a_near_singularity(seed_plan):
    """On the way |xi| drops to 0.0141 m/s^2 (xi = 0 is the singularity): the link whips at up
    to 3.14 rad/s and joint 1 needs 28.1 N m (to 1e-3 relative); joint 2 peaks at 10.2 N m and the
    effort int u^T u dt (trapezoid over the plan's samples) is 414 N^2 m^2 s (the README's
    figures, to the digits printed: 0.05 N m and 0.5)."""
    assert np.min(np.abs(seed_plan.link.xi)) == pytest.approx(0.0140633, rel=1e-3)
    assert np.max(np.abs(seed_plan.link.dtheta)) == pytest.approx(3.140, rel=1e-3)
    assert np.max(np.abs(seed_plan.tau[:, 0])) == pytest.approx(28.087, rel=1e-3)
    assert np.max(np.abs(seed_plan.tau[:, 1])) == pytest.approx(10.2, abs=0.05)
    assert seed_effort(seed_plan) == pytest.approx(414, abs=0.5)


@pytest.mark.parametrize("xi", [-1.0, -0.5, -0.2, -0.1, -0.05, 0.05, 0.1, 0.2])
def test_no_equal_compensator_values_with_eta_zero_turn_the_link_by_minus_90_degrees(robot, xi):
    """With eta = 0 and xi_start = xi_goal: +270 deg for small negative xi, -450 deg otherwise;
    never -90 deg (rotations are -90 + 360 n; to 1e-6 rad)."""
    rotation = seed002_plan(robot, xi=(xi, xi), samples=1001).link_rotation
    turns = (rotation + np.pi / 2) / (2 * np.pi)
    assert turns == pytest.approx(round(turns), abs=1e-6)
    assert round(turns) != 0


def test_a_nonzero_eta_turns_the_link_by_minus_90_degrees_at_a_higher_torque(robot, seed_plan):
    """The seed's xi = -0.1 m/s^2 with eta = +0.2 then -0.2 m/s^3 turns the link by -90 deg, but
    it still passes close to xi = 0 (0.0178 m/s^2) and joint 1 needs 42.8 N m (1e-3 relative)."""
    other = seed002_plan(robot, eta=(0.2, -0.2))
    assert other.link_rotation == pytest.approx(-np.pi / 2, abs=1e-9)
    assert np.max(np.abs(other.passive_torque)) < 1e-12
    assert np.min(np.abs(other.link.xi)) == pytest.approx(0.017787, rel=1e-3)
    assert np.max(np.abs(other.tau[:, 0])) == pytest.approx(42.79, rel=1e-3)


# ------------------------------------------------------------------------------ optimal control
@pytest.fixture(scope="module")
def optimal():
    return plan(Problem.from_yaml(PROBLEM))


@pytest.mark.slow
def test_optimal_reorientation_solves_and_verifies(optimal):
    """problems/seed002_reorientation.yaml: converged, passive residual < 1e-6 N m on the dense
    resampling, joint, velocity and torque limits and boundary conditions to 1e-6."""
    s = optimal.summary()
    assert optimal.solved, optimal.reason
    assert s["max_passive_residual"] < 1e-6
    assert s["max_bound_violation"] < 1e-6 and s["max_boundary_error"] < 1e-6


@pytest.mark.slow
def test_optimal_reorientation_turns_link3_by_minus_90_degrees_without_a_spin(robot, optimal):
    """Link 3 goes from 90 deg to 0 deg and never leaves [0, 90] deg (1e-6 rad); the passive
    joint ends where it started, at (0.5, 1.0) m (1e-6 m, the end-effector condition)."""
    traj = optimal.trajectory
    angle = link3_angle(robot, traj.q(traj.dense_times(5)))
    assert angle[0] == pytest.approx(np.pi / 2, abs=1e-9)
    assert angle[-1] - angle[0] == pytest.approx(-np.pi / 2, abs=1e-6)
    assert angle.min() > -1e-6 and angle.max() < np.pi / 2 + 1e-6
    for t in (0.0, traj.tf):
        np.testing.assert_allclose(passive_joint_position(robot, traj.q(t)[0]), [0.5, 1.0], atol=1e-6)


@pytest.mark.slow
def test_optimal_reorientation_needs_a_seventieth_of_the_flatness_torque(optimal, seed_plan):
    """Minimum effort int u^2 dt = 0.3844 N^2 m^2 s (1e-3 relative), peak |u| = 0.367 N m
    (joint 2), against 28.1 N m and 414 N^2 m^2 s for the seed's +270 deg spin: the README's
    effort ratio 9e-4 (to the one digit printed: 5e-5)."""
    s = optimal.summary()
    assert s["cost"] == pytest.approx(0.38435, rel=1e-3)
    assert s["cost"] / seed_effort(seed_plan) == pytest.approx(9e-4, abs=5e-5)
    peak = max(s["max_abs_u"].values())
    assert peak == pytest.approx(0.367, rel=1e-2)
    assert 70 * peak < np.max(np.abs(seed_plan.tau[:, :2]))


@pytest.mark.slow
def test_smooth_ends_start_and_stop_with_zero_torque_and_acceleration(robot, optimal):
    """Torques as states (planner.tasks.smooth, rate weight 1e-2 s^2): u(0) = u(T) = 0 (1e-9 N m),
    accelerations at both ends below 1e-6 rad/s^2 (the collocation polynomial's derivative at
    the non-collocated start), the same -90 deg turn, verified (residual < 1e-6 N m), for at most
    5% more effort than the piecewise-constant plan."""
    smooth = smooth_rest_to_rest(Problem.from_yaml(PROBLEM), rate_weight=1e-2, guess=optimal.trajectory)
    assert smooth.solved, smooth.solution.result.status
    traj = smooth.trajectory
    s = traj.sample(traj.dense_times(20))
    np.testing.assert_allclose(s.u[[0, -1]], 0.0, atol=1e-9)
    np.testing.assert_allclose(s.a[[0, -1]], 0.0, atol=1e-6)
    assert np.max(np.abs(optimal.trajectory.a(0.0))) > 0.1  # the piecewise-constant plan jumps
    angle = link3_angle(robot, s.q[::5])
    assert angle[-1] - angle[0] == pytest.approx(-np.pi / 2, abs=1e-6)
    effort = np.trapezoid(np.sum(s.u**2, axis=1), s.t)
    assert optimal.solution.cost < effort < 1.05 * optimal.solution.cost
