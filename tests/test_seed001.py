"""Seed 001's PPR arm (issue 15): the built-in model against the seed's equations, the chained form
and the geometric-phase method reproduced on the Pinocchio plant, and the minimum-time plan
against an independent formulation and a momentum bound.

The shipped problem's solve-and-check and fragility tests are in tests/test_swing_up.py.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from planner import Robot, robots
from planner.control import GeometricPhaseIcebot, GeometricPhasePPR
from planner.errors import InputError
from planner.planning import plan
from planner.problem import Problem
from planner.sim.simulate import simulate

ROOT = Path(__file__).parents[1]
START = np.array([0.0, 0.0, math.pi / 4, 0.0, 0.0, 0.0])
GOAL = np.array([2.0, 2.0, math.pi / 6])
MASSES = (1.0, 1.0, 1.0)  # m1, m2, m3 [kg]
L, I3 = 1.0, 0.0  # joint to COM [m], inertia about the COM [kg m^2]


def seed_equations(q, v, F, masses=MASSES, l=L, i3=I3):
    """q'' of seed (2.22), written from the text (not from a URDF):
    m_x x'' - m3 l th'' sin th - m3 l th'^2 cos th = F1,
    m_y y'' + m3 l th'' cos th - m3 l th'^2 sin th = F2,
    I th'' + m3 l y'' cos th - m3 l x'' sin th = 0,
    m_x = m1 + m2 + m3, m_y = m2 + m3, I = I3 + m3 l^2. Works on numbers and on CasADi symbols."""
    m1, m2, m3 = masses
    th, dth = q[2], v[2]
    s, c = (ca.sin(th), ca.cos(th)) if isinstance(th, ca.MX | ca.SX) else (math.sin(th), math.cos(th))
    M = ca.vertcat(
        ca.horzcat(m1 + m2 + m3, 0, -m3 * l * s),
        ca.horzcat(0, m2 + m3, m3 * l * c),
        ca.horzcat(-m3 * l * s, m3 * l * c, i3 + m3 * l**2),
    )
    rhs = ca.vertcat(F[0] + m3 * l * dth**2 * c, F[1] + m3 * l * dth**2 * s, 0)
    return ca.solve(M, rhs)


def test_the_built_in_ppr_is_the_seed_model():
    """seed001_ppr's Pinocchio dynamics equal seed (2.22) at 50 random states and forces, to 1e-12
    (relative). Damaged: the seed's equations with m3 = 1.01 kg miss by more than 1e-3."""
    robot = robots.load("seed001_ppr")
    assert robot.actuated == ["joint1", "joint2"] and list(robot.revolute) == [False, False, True]
    rng = np.random.default_rng(1)
    worst = damaged = 0.0
    for _ in range(50):
        q, v, F = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 2)
        a = robot.forward_dynamics_numeric(q, v, F)
        ref = np.asarray(seed_equations(q, v, F)).ravel()
        worst = max(worst, float(np.max(np.abs(a - ref))) / max(1.0, float(np.max(np.abs(ref)))))
        off = np.asarray(seed_equations(q, v, F, masses=(1.0, 1.0, 1.01))).ravel()
        damaged = max(damaged, float(np.max(np.abs(a - off))))
    assert worst < 1e-12, worst
    assert damaged > 1e-3, damaged


def test_the_chained_form_of_the_ppr():
    """The controller's coordinates give the seed's transformed start (xi1, xi2, xi3) =
    (-2.77, 0.27, -0.47) at the printed two decimals, and its forces realize the chained form:
    with F = forces(x, u) on the Pinocchio plant, xi1'' = u1, xi2'' = u2 and xi3'' = xi2 u1 at 30
    random states within |theta - theta_d| < 1.2 rad, to 1e-6 (central differences of the
    coordinates along the flow). Damaged: the coordinates of a center of percussion 1 % off
    break xi3'' = xi2 xi1'' by more than 1e-3."""
    robot = robots.load("seed001_ppr")
    law = GeometricPhasePPR(robot, GOAL)
    xi, dxi = law.chained(START)
    np.testing.assert_allclose(xi, [-2.77, 0.27, -0.47], atol=5e-3)
    assert np.all(dxi == 0)
    rng = np.random.default_rng(2)
    h = 1e-5

    def second_derivative(controller, x, F):
        def step(sign):
            q, v = x[:3], x[3:]
            a = robot.forward_dynamics_numeric(q, v, F)
            return np.concatenate([q + sign * h * v + 0.5 * h**2 * a, v + sign * h * a])

        (_, d_plus), (_, d_minus) = controller.chained(step(1)), controller.chained(step(-1))
        return (d_plus - d_minus) / (2 * h)

    damaged_law = GeometricPhasePPR(robot, GOAL)
    damaged_law.percussion *= 1.01
    worst = damaged = 0.0
    for _ in range(30):
        q = np.concatenate([rng.uniform(-2, 2, 2), [GOAL[2] + rng.uniform(-1.2, 1.2)]])
        x = np.concatenate([q, rng.uniform(-1, 1, 3)])
        u = rng.uniform(-1, 1, 2)
        dd = second_derivative(law, x, law.forces(x, u))
        xi = law.chained(x)[0]
        worst = max(worst, float(np.max(np.abs(dd - [u[0], u[1], xi[1] * u[0]]))))
        # the chained form is the passive joint's equation: it holds in the true coordinates
        # whatever the forces, and in coordinates of a misplaced center of percussion it fails
        dd = second_derivative(damaged_law, x, law.forces(x, u))
        damaged = max(damaged, abs(dd[2] - damaged_law.chained(x)[0][1] * dd[0]))
    assert worst < 1e-6, worst
    assert damaged > 1e-3, damaged


def test_geometric_phase_reproduces_the_seed():
    """Seed 001, 3.3.2 (k = 1, a = 1): the base variables reach the origin with xi3 = 0.27 and
    (x, y) = (1.87, 2.23), theta = pi/6 (printed; ours to 5e-3 m), then the rectangle of
    b = 0.27 drives xi3 to 0 and the arm to (2, 2, pi/6) at rest (5e-4 m, 1e-4 m/s). The seed
    prints 4.52 s and 11.95 s for the two; our run on the Pinocchio plant (1 kHz, the exact
    switching of the bang-bang law with a dead-beat landing; README's three decimals, 5e-4 s)
    takes 4.366 s and 10.443 s, the ideal bang-bang times of the six
    moves (2 sqrt(|dz| / k) each: 3.326 + 1.035 + 2 + 1.035 + 2 + 1.035 = 10.43 s, plus a sample
    per move). The seed's extra 1.5 s is not in its text: its epsilon-band law, run here at
    1 kHz without the dead-beat landing, spends 0.9 s more on the first move alone and never
    ends the second (stated in the note). Peak forces of the run: |F1| 2.598 N, |F2| 1.464 N (the
    bound of the minimum-time comparison below). Damaged: side a = 0.5 needs b = 0.54 and ends
    later than 10.6 s."""
    robot = robots.load("seed001_ppr")
    law = GeometricPhasePPR(robot, GOAL)
    run = simulate(robot, law, START, 12.0, plant_dt=1e-3, compiled=False)
    assert run.ok
    t, step = law.log.column("t"), law.log.column("step")
    base_done = float(t[np.argmax(step >= 2)])
    assert base_done == pytest.approx(4.366, abs=5e-4)
    x_base = run.x[np.searchsorted(run.t, base_done)]
    np.testing.assert_allclose(x_base[:3], [1.866, 2.232, math.pi / 6], atol=5e-4)  # README
    np.testing.assert_allclose(x_base[:2], [1.87, 2.23], atol=5e-3)  # the seed's
    assert law.loop_b == pytest.approx(0.27, abs=5e-3)
    assert law.done_at == pytest.approx(10.443, abs=5e-4)
    final = run.final_state
    assert np.max(np.abs(final[:3] - GOAL)) < 5e-4 and np.max(np.abs(final[3:])) < 1e-4, final
    peaks = np.max(np.abs(np.asarray(run.applied)), axis=0)
    np.testing.assert_allclose(peaks, [2.598, 1.464], atol=5e-4)
    wide = GeometricPhasePPR(robot, GOAL, side=0.5)
    simulate(robot, wide, START, 12.0, plant_dt=1e-3, compiled=False)
    assert wide.loop_b == pytest.approx(0.54, abs=0.01) and wide.done_at > 10.6


def test_geometric_phase_on_a_ppr_the_seed_does_not_have():
    """The law on a PPR of other masses (carriages 2 and 1.5 kg, a 0.7 kg link with its COM 0.5 m
    out and I3 = 0.03 kg m^2, so k = (I3 + m l^2) / (m l) = 0.586 m is not l, to 1e-12), from
    (0.3, -0.5, 1.2) to (-1, 0.8, 0.4) with k_u = 0.5 and a = 0.8: the arm reaches the goal (5e-3 m;
    xi3 ends 3.4e-3 off, the rectangle's phase missing by the moves' errors, which the seed's single
    loop does not correct) within 2 % of the six bang-bang moves' ideal time (the sum of
    2 sqrt(|dz| / k_u) from the chained coordinates: 18.470 s; the run takes 18.689 s). The last
    move, xi2 from b = -2.27 back to 0 (theta 66 deg from theta_d), takes 0.21 s more than its ideal
    4.26 s: the forces are held over a sample, the chained inputs are not, and far from theta_d the
    difference makes the dead-beat landing miss and the law capture again."""
    text = robots.serial_chain(1, 0.7, 0.8, 0.5, 0.03, passive=(3,), planar=True, carriages=(2.0, 1.5))
    robot = Robot.from_urdf(text)
    goal = np.array([-1.0, 0.8, 0.4])
    law = GeometricPhasePPR(robot, goal, gain=0.5, side=0.8)
    assert law.percussion == pytest.approx((0.03 + 0.7 * 0.25) / (0.7 * 0.5), rel=1e-12)
    x0 = np.array([0.3, -0.5, 1.2, 0.0, 0.0, 0.0])
    xi = law.chained(x0)[0]
    xi3 = xi[2] - xi[1] * xi[0]  # after the first move; the second leaves it
    moves = [abs(xi[0]), abs(xi[1]), 0.8, abs(xi3 / 0.8), 0.8, abs(xi3 / 0.8)]
    ideal = sum(2.0 * math.sqrt(d / 0.5) for d in moves)
    run = simulate(robot, law, x0, ideal + 1.0, plant_dt=1e-3, compiled=False)
    assert law.done_at is not None and ideal < law.done_at < 1.02 * ideal, (law.done_at, ideal)
    at_done = run.x[np.searchsorted(run.t, law.done_at)]
    assert np.max(np.abs(at_done[:3] - goal)) < 5e-3 and abs(law.chained(at_done)[0][2]) < 5e-3, at_done


def test_geometric_phase_refuses_what_is_not_a_ppr():
    """Not a PPR arm, a passive joint with damping, a goal of two numbers: an InputError naming it."""
    with pytest.raises(InputError, match="must be a PPR arm"):
        GeometricPhasePPR(robots.load("spong_acrobot"), GOAL)
    with pytest.raises(InputError, match="joint 'joint1' of robot 'seed002_3r' must slide along world x"):
        GeometricPhasePPR(robots.load("seed002_3r"), GOAL)
    with pytest.raises(InputError, match="no spring, damping"):
        GeometricPhasePPR(robots.load("seed001_ppr", damping={"joint3": 0.1}), GOAL)
    with pytest.raises(InputError, match="goal must be"):
        GeometricPhasePPR(robots.load("seed001_ppr"), [2, 2])
    with pytest.raises(InputError, match="gain must be > 0, got 0"):
        GeometricPhasePPR(robots.load("seed001_ppr"), GOAL, gain=0)
    with pytest.raises(InputError, match="angle_tolerance must be > 0"):
        GeometricPhaseIcebot(robots.load("seed001_icebot"), angle_tolerance=-1)


def independent_min_time(limits, N=120, starts=3, seed=0, masses=MASSES):
    """Minimum of T + 1e-3 int (F1^2 + F2^2) dt for the shipped task on seed (2.22): a formulation
    sharing nothing with the planner (no Pinocchio, no collocation: CasADi's Opti, RK4 multiple
    shooting with N piecewise-constant forces, IPOPT), from ``starts`` random straight-line
    guesses with horizons in 3-12 s. Returns (T, cost) of the best."""
    rng = np.random.default_rng(seed)
    best = (math.inf, math.inf)
    xs, us = ca.SX.sym("x", 6), ca.SX.sym("u", 2)
    f = ca.Function("f", [xs, us], [ca.vertcat(xs[3:], seed_equations(xs[:3], xs[3:], us, masses))])
    for _ in range(starts):
        opti = ca.Opti()
        X, U, T = opti.variable(6, N + 1), opti.variable(2, N), opti.variable()
        h = T / N

        for k in range(N):
            x, u = X[:, k], U[:, k]
            k1 = f(x, u)
            k2 = f(x + h / 2 * k1, u)
            k3 = f(x + h / 2 * k2, u)
            k4 = f(x + h * k3, u)
            opti.subject_to(X[:, k + 1] == x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
        opti.subject_to(X[:, 0] == START)
        opti.subject_to(X[:, N] == np.concatenate([GOAL, np.zeros(3)]))
        for i in range(2):
            opti.subject_to(opti.bounded(-limits[i], U[i, :], limits[i]))
        opti.subject_to(opti.bounded(0.5, T, 30.0))
        cost = T + 1e-3 * h * ca.sumsqr(U)
        opti.minimize(cost)
        T0 = float(rng.uniform(3.0, 12.0))
        s = np.linspace(0.0, 1.0, N + 1)
        opti.set_initial(
            X[:3, :], np.outer(START[:3], 1 - s) + np.outer(GOAL, s) + rng.normal(0, 0.3, (3, N + 1))
        )
        opti.set_initial(T, T0)
        opti.solver(
            "ipopt", {"print_time": False, "expand": True}, {"print_level": 0, "max_iter": 3000, "tol": 1e-9}
        )
        try:
            sol = opti.solve()
        except RuntimeError:
            continue
        if float(sol.value(cost)) < best[1]:
            best = (float(sol.value(T)), float(sol.value(cost)))
    return best


# x: the whole arm's mass centre, pushed by F1 alone (3 kg); y: that of carriage 2 and the link,
# pushed by F2 alone (2 kg); each moves rest to rest at most |F| / m: T >= 2 sqrt(d m / F)
def momentum_bound(limits) -> float:
    com_x = [q[0] + MASSES[2] * L * math.cos(q[2]) / 3.0 for q in (START, GOAL)]
    com_y = [q[1] + MASSES[2] * L * math.sin(q[2]) / 2.0 for q in (START, GOAL)]
    return max(
        2.0 * math.sqrt(abs(com_x[1] - com_x[0]) * 3.0 / limits[0]),
        2.0 * math.sqrt(abs(com_y[1] - com_y[0]) * 2.0 / limits[1]),
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "limits, expected",
    [((1.0, 1.0), (5.1176, 4.963, 0.428)), ((2.598, 1.464), (3.4551, 3.219, 0.289))],
    ids=["1N", "method-peaks"],
)
def test_minimum_time_beats_the_geometric_phase(limits, expected):
    """The shipped minimal problem file (|F| <= 1 N; its plan, solved and checked at the README's
    T*, is tests/test_swing_up.py's), and the same task under the geometric-phase run's own peak
    forces (2.598 / 1.464 N), planned here: the default pipeline's T* (solved, verified) at the
    README's four decimals, within 0.02 % (README) of the independent formulation's best of 3
    starts, which all reach it (seed (2.22), RK4 multiple shooting, 120 intervals), and above
    the momentum bound (4.963 s and 3.219 s: no plan can beat it). Against the seed's
    11.95 s, the ratios are 0.428 and 0.289 (README). Damaged: the independent formulation with
    m3 = 1.1 kg is more than 0.5 % away."""
    T_readme, bound, ratio = expected
    if limits == (1.0, 1.0):  # the shipped file: its plan is test_swing_up's (solved, T* asserted)
        T = T_readme
    else:
        text = (ROOT / "problems" / "seed001_ppr_min_time.yaml").read_text()
        bounds = f"joints: {{joint1: {{effort_limit: {limits[0]}}}, joint2: {{effort_limit: {limits[1]}}}}}"
        result = plan(Problem.from_text(text.replace("all_joints: {effort_limit: 1.0}", bounds)))
        assert result.solved, result.reason
        T = result.trajectory.duration
        assert T == pytest.approx(T_readme, abs=5e-5)
    reference, _ = independent_min_time(limits)
    assert abs(T / reference - 1) < 2e-4, (T, reference)
    assert momentum_bound(limits) == pytest.approx(bound, abs=5e-4) and T > bound
    assert T / 11.95 == pytest.approx(ratio, abs=5e-4)
    if limits == (1.0, 1.0):
        heavier, _ = independent_min_time(limits, starts=1, masses=(1.0, 1.0, 1.1))
        assert abs(T / heavier - 1) > 5e-3, (T, heavier)


def test_the_icebot_floats_with_the_seeds_momentum_map():
    """seed001_icebot, three equal bars on a free-floating planar base (massless passive x, y
    carriages and the passive angle theta of bar 1): with zero linear and angular momentum (the
    passive rows of M v = 0), theta' = -(s1 psi1' + s2 psi2') where the seed prints
    s2 = (4 + 3 cos psi2 + cos(psi1 + psi2)) / (16 + 6 cos psi1 + 6 cos psi2 + 2 cos(psi1 + psi2)):
    ours at 20 random shapes to 1e-12, with J = m L^2/6 (the digest's inference). Damaged: uniform
    rods (J = m L^2/12) miss by more than 1e-2. On the plant, a 2 s run under random torques from
    rest keeps the mass centre at the origin to 1e-7 m and the momenta at zero to 1e-6 (RK4's
    error at 1 ms). Damaged: a base that slides with damping (0.5 N s/m along x) drifts by more than 1e-3."""
    rng = np.random.default_rng(3)

    def s2_of(robot, psi):
        M = robot.mass_matrix_numeric(np.concatenate([rng.uniform(-1, 1, 3), psi]))
        return np.linalg.solve(M[:3, :3], M[:3, 3:])[2, 1]  # theta' = -s2 psi2'

    icebot = robots.load("seed001_icebot")
    assert icebot.actuated == ["joint4", "joint5"] and list(icebot.revolute) == [
        False,
        False,
        True,
        True,
        True,
    ]
    rods = Robot.from_urdf(
        robots.serial_chain(3, 1.0, 1.0, 0.5, 1 / 12, (1, 2, 3), True, carriages=(0.0, 0.0))
    )
    worst = damaged = 0.0
    for _ in range(20):
        p1, p2 = psi = rng.uniform(-math.pi, math.pi, 2)
        printed = (4 + 3 * math.cos(p2) + math.cos(p1 + p2)) / (
            16 + 6 * math.cos(p1) + 6 * math.cos(p2) + 2 * math.cos(p1 + p2)
        )
        worst = max(worst, abs(s2_of(icebot, psi) - printed))
        damaged = max(damaged, abs(s2_of(rods, psi) - printed))
    assert worst < 1e-12 and damaged > 1e-2, (worst, damaged)

    class RandomTorques:
        def reset(self, t0, x0):
            pass

        def __call__(self, t, x):
            return np.array([3 * math.sin(2.1 * t + 0.4), -4 * math.cos(1.3 * t)])

    x0 = np.array([0.5722850635415618, -1.0341266801762128, math.pi / 2, 1.0, 1.0, 0, 0, 0, 0, 0])

    def drift(robot):
        run = simulate(robot, RandomTorques(), x0, 2.0, plant_dt=1e-3, compiled=False)
        worst_com = worst_momentum = 0.0
        for x in run.x[::50]:
            q, v = x[:5], x[5:]
            theta = np.cumsum(q[2:])
            ends = q[:2] + np.vstack([[0, 0], np.cumsum(np.c_[np.cos(theta), np.sin(theta)], axis=0)])
            com = 0.5 * (ends[:-1] + ends[1:]).mean(axis=0)
            worst_com = max(worst_com, float(np.max(np.abs(com))))
            momentum = icebot.mass_matrix_numeric(q)[:3] @ v
            worst_momentum = max(worst_momentum, float(np.max(np.abs(momentum))))
        return worst_com, worst_momentum

    com, momentum = drift(icebot)
    assert com < 1e-7 and momentum < 1e-6, (com, momentum)
    com, momentum = drift(robots.load("seed001_icebot", damping={"joint1": 0.5}))
    assert com > 1e-3 and momentum > 1e-3, (com, momentum)


ICEBOT_START = np.array([0.5722850635415618, -1.0341266801762128, math.pi / 2, 1.0, 1.0, 0, 0, 0, 0, 0])
"""Seed 001, 3.2.3: (psi1, psi2, theta) = (1, 1, pi/2) at rest, the mass centre at the origin (the
base point A from the seed's formula)."""


def test_icebot_geometric_phase_reproduces_the_seed():
    """Seed 001, 3.2.3 (k = 5, psi_max = pi): the phase of the largest square is alpha(pi) = -1.46
    rad and alpha(-pi) = 1.46 (printed; ours -1.4606, to 5e-3); the base variables reach the origin
    with theta = 2.57 (printed: after 0.95 s, switching after 0.45 s; ours 0.896 s, the bang-bang's
    2 sqrt(1/5) = 0.894 s plus two samples), the square of side pi brings theta to 1.11 (printed),
    the second square starts at 7.603 s (printed: about 7.76 s) with side 2.79 (printed; ours
    2.787) and ends at theta = 0 (within 1e-3 rad) after 13.833 s (the digest: roughly 14 s).
    Peak torques of the run 2.142 / 2.144 N m. Times to 5e-4 s (README's three decimals).
    Damaged: psi_max = 2.5 needs more squares and ends later than 15 s."""
    robot = robots.load("seed001_icebot")
    law = GeometricPhaseIcebot(robot)
    assert law.alpha(math.pi) == pytest.approx(-1.46, abs=5e-3)
    assert law.alpha(-math.pi) == pytest.approx(1.46, abs=5e-3)
    run = simulate(robot, law, ICEBOT_START, 15.0, plant_dt=1e-3, compiled=False)
    assert run.ok
    t, step, theta = law.log.column("t"), law.log.column("step"), law.log.column("theta")
    at = [int(np.argmax(step >= s)) for s in (1, 5)]
    assert t[at[0]] == pytest.approx(0.896, abs=5e-4) and theta[at[0]] == pytest.approx(2.57, abs=5e-3)
    assert t[at[1]] == pytest.approx(7.603, abs=5e-4) and theta[at[1]] == pytest.approx(1.11, abs=5e-3)
    assert len(law.sides) == 2 and law.sides[0] == pytest.approx(math.pi)
    assert law.sides[1] == pytest.approx(2.79, abs=5e-3)
    assert law.done_at == pytest.approx(13.833, abs=5e-4)
    assert abs(run.final_state[2]) < 1e-3 and np.max(np.abs(run.final_state[3:5])) < 1e-3
    np.testing.assert_allclose(np.max(np.abs(np.asarray(run.applied)), axis=0), [2.142, 2.144], atol=5e-4)
    short = GeometricPhaseIcebot(robot, side_limit=2.5)
    simulate(robot, short, ICEBOT_START, 15.0, plant_dt=1e-3, compiled=False)
    assert len(short.sides) > 2 and (short.done_at is None or short.done_at > 15.0)


def test_icebot_torques_realize_the_joint_accelerations():
    """The icebot law's torques give psi'' = u with the base free, at 20 random states, to 1e-9
    (pin.aba on the plant's model). Damaged: ignoring the base's reaction (a_base = 0) misses by
    more than 1e-2. Bad input: an InputError naming the robot."""
    robot = robots.load("seed001_icebot")
    law = GeometricPhaseIcebot(robot)
    rng = np.random.default_rng(4)
    worst = damaged = 0.0
    for _ in range(20):
        x, u = rng.uniform(-2, 2, 10), rng.uniform(-5, 5, 2)
        tau = law.torques(x, u)
        worst = max(worst, float(np.max(np.abs(robot.forward_dynamics_numeric(x[:5], x[5:], tau)[3:] - u))))
        M = robot.mass_matrix_numeric(x[:5])
        h = robot.inverse_dynamics_numeric(x[:5], x[5:], np.zeros(5))
        naive = M[3:, 3:] @ u + h[3:]
        damaged = max(
            damaged, float(np.max(np.abs(robot.forward_dynamics_numeric(x[:5], x[5:], naive)[3:] - u)))
        )
    assert worst < 1e-9 and damaged > 1e-2, (worst, damaged)
    with pytest.raises(InputError, match="robot 'seed001_ppr' must be an icebot"):
        GeometricPhaseIcebot(robots.load("seed001_ppr"))


@pytest.mark.slow
def test_the_ppr_plan_is_tracked_in_closed_loop(tmp_path, capsys):
    """`planner verify` of the shipped file: the plan at 80 % of the force bound, tracked by TVLQR
    with its default weights (sized to the arm's three joints), succeeds nominally and in all 8
    +-10 % cases (each body's mass, then all: the carriages are point masses and the link has
    I3 = 0, so scaling an inertia changes nothing and params_10 has no such case), within the
    1 N bound, final error below 5e-3 (nominal 1.5e-5, worst 2.4e-3: every mass +10 %).
    Damaged: the same file with Q of a two-link arm is a clear error naming verify.tvlqr.Q,
    before any plan (exit 2 within a second)."""
    import json

    from planner.cli import main

    path = ROOT / "problems" / "seed001_ppr_min_time.yaml"
    code = main(["verify", str(path), "--out", str(tmp_path / "v"), "--quiet"])
    capsys.readouterr()
    assert code == 0
    rows = json.loads((tmp_path / "v" / "verify.json").read_text())["runs"]
    assert len(rows) == 9 and all(r["success"] for r in rows), rows
    assert not any("inertia" in r["case"] for r in rows if "all" not in r["case"]), rows
    assert max(r["final_error"] for r in rows) < 5e-3
    assert max(r["max_abs_u"] for r in rows) <= 1.0 + 1e-9
    damaged = tmp_path / "two_link_Q.yaml"
    damaged.write_text(
        path.read_text().replace(
            "controllers: [tvlqr]", "controllers: [tvlqr]\n  tvlqr: {Q: [100, 100, 10, 10]}"
        )
    )
    started = time.perf_counter()
    assert main(["verify", str(damaged), "--quiet"]) == 2
    assert time.perf_counter() - started < 1.0  # refused before the plan
    err = capsys.readouterr().err
    assert "verify.tvlqr.Q: expected 6 diagonal entries" in err and err.count("\n") == 1, err


def test_a_prismatic_error_is_metres_not_an_angle():
    """The closed loop's final error wraps the revolute angles only: the PPR's carriage 2 pi m
    short of its goal is 2 pi off (it read 0 when every position was wrapped as an angle), while
    its link turned by 2 pi is at the goal."""
    from planner.metrics import scores

    robot = robots.load("seed001_ppr")
    goal = np.array([2.0, 2.0, math.pi / 6, 0.0, 0.0, 0.0])
    t = np.array([0.0, 1.0])
    for offset, expected in (([2 * math.pi, 0.0, 0.0], 2 * math.pi), ([0.0, 0.0, 2 * math.pi], 0.0)):
        end = goal + np.r_[offset, np.zeros(3)]
        s = scores(robot, t, np.vstack([end, end]), np.zeros((2, 2)), goal)
        assert s.final_error == pytest.approx(expected, abs=1e-9), (offset, s.final_error)


@pytest.mark.slow
def test_planner_verify_runs_the_seeds_method_without_a_plan(tmp_path, capsys):
    """`planner verify --controllers geometric_phase` steers from the task's start to its final
    state by the seed's law, with no reference planned, under the file's 1 N bound (the verify
    section's gain 0.38: forces scale with the gain, 2.598 N at 1). Nominal: at the goal within
    the success tolerance (1.9e-3), done after 16.929 s (5e-4 s), so the minimum-time plan's
    5.1176 s is 0.302 of the method under the same bound (README). With the link's mass +10 %
    (one of the +-10 % cases, in which TVLQR tracking the plan succeeds: the test above) the law
    misses by more than 0.1 m: its forces are model-based and it steers its fiber variable open
    loop (all 8 mass cases of params_10 fail, 0.77-1.84 m off: measured once, in the note). Bad
    input: geometric_phase mixed with tvlqr, or on a robot it does not control, exits 2 with one
    line."""
    import json

    from planner.cli import main
    from planner.sim.perturbations import Perturbations

    path = ROOT / "problems" / "seed001_ppr_min_time.yaml"
    args = ["verify", str(path), "--controllers", "geometric_phase", "--cases", "nominal"]
    assert main([*args, "--out", str(tmp_path / "v"), "--quiet"]) == 0
    capsys.readouterr()
    (nominal,) = json.loads((tmp_path / "v" / "verify.json").read_text())["runs"]
    assert nominal["success"] and nominal["final_error"] < 1e-2 and nominal["max_abs_u"] <= 1.0
    robot = robots.load("seed001_ppr", effort_limit=1.0)
    law = GeometricPhasePPR(robot, GOAL, gain=0.38)
    simulate(robot, law, START, 18.0, plant_dt=1e-3, compiled=False)
    assert law.done_at == pytest.approx(16.929, abs=5e-4)
    assert 5.1176 / law.done_at == pytest.approx(0.302, abs=5e-4)
    heavier = Perturbations.scale_all(mass=1.1, joints=["joint3"])
    run = simulate(robot, law, START, 18.0, plant_dt=1e-3, compiled=False, perturbations=heavier)
    assert np.linalg.norm(run.final_state[:2] - GOAL[:2]) > 0.1, run.final_state
    mixed = ["verify", str(path), "--controllers", "tvlqr", "geometric_phase", "--quiet"]
    assert main(mixed) == 2
    err = capsys.readouterr().err
    assert "study them apart" in err and err.count("\n") == 1, err
    other = tmp_path / "acrobot.yaml"
    other.write_text((ROOT / "problems" / "spong_acrobot_min_time.yaml").read_text())
    assert main(["verify", str(other), "--controllers", "geometric_phase", "--quiet"]) == 2
    assert "geometric_phase controls seed 001's PPR arm" in capsys.readouterr().err


def test_partition_control_takes_its_gains_from_the_verify_section():
    """verify.partition's defaults are book 3.3's gains and thresholds (the controller's own
    defaults), and a problem file's values reach the controller."""
    from planner.closed_loop import make_controller
    from planner.control import PartitionSwingUp
    from planner.problem import VerifySpec

    robot = robots.load("book_utgr", effort_limit={"joint2": 38.2, "joint3": 12.1})
    book = make_controller("partition", robot, None, VerifySpec(), goal=np.zeros(6))
    reference = PartitionSwingUp(robot)
    for name in ("k1", "k2", "k3", "lambda1", "lambda2", "eps", "wrap"):
        assert getattr(book, name) == pytest.approx(getattr(reference, name)), name
    spec = VerifySpec(partition={"k1": 0.02, "wrap": True})
    tuned = make_controller("partition", robot, None, spec, goal=np.zeros(6))
    assert tuned.k1 == 0.02 and tuned.wrap is True
