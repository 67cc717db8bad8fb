"""Closed loop: the simulator, the seeds' controllers, and the reproductions of book 3.1 and 3.2."""

from __future__ import annotations

import numpy as np
import pytest

from planner import robots
from planner.control import LQR, TVLQR, EnergySwingUp, FeedforwardReplay, PDFeedforward, Zero, lqr_gain
from planner.control.base import Controller, wrap_angles
from planner.control.lqr import linearization
from planner.control.pole_placement import PolePlacement, ackermann
from planner.guesses.rewinding import rewinding
from planner.metrics import scores
from planner.problem import RewindingSpec
from planner.sim import BodyScaling, Impulse, MeasurementNoise, Perturbations, energy_drift, simulate

BOOK_ACROBOT_F = np.array([[-260.559, -104.448, -112.604, -52.944]])
BOOK_ACROBOT_GAINS = dict(alpha1=0.5, alpha2=30.0, eta=25.0, gamma0=1.6, eps=0.5)


# ------------------------------------------------------------------------------ simulator
def test_unforced_plant_conserves_energy():
    """RK4 at 1e-4 s on the undamped Acrobot for 10 s: relative energy drift < 1e-6."""
    robot = robots.load("spong_acrobot")
    assert energy_drift(robot, np.array([2.0, 1.0, 0.5, -1.0]), 10.0, 1e-4) < 1e-6


def test_rk4_and_dop853_agree():
    """The fixed-step plant (C++ RK4, 1 ms) and the adaptive reference (DOP853, 1e-11) agree
    to 1e-6 on 2 s of an unforced damped swing."""
    robot = robots.load("spong_acrobot", damping=0.1)
    x0 = np.array([1.0, 0.5, 0, 0])
    a = simulate(robot, Zero(1), x0, 2.0, plant_dt=1e-3)
    b = simulate(robot, Zero(1), x0, 2.0, plant_dt=1e-3, method="dop853", rtol=1e-11)
    np.testing.assert_allclose(a.x, b.x, atol=1e-6)


def test_compiled_plant_equals_the_python_plant():
    from planner.sim import Plant

    robot = robots.load("planar_paa", damping=0.05, friction={"joint2": 0.1}, stiffness={"joint1": 1.0})
    plant = Plant(robot)
    rng = np.random.default_rng(0)
    for _ in range(10):
        q, v = robot.random_state(rng)
        x, u = np.concatenate([q, v]), rng.uniform(-1, 1, 2)
        np.testing.assert_allclose(np.asarray(plant.compiled().xdot(x, u)), plant.xdot(x, u), atol=1e-12)
        np.testing.assert_allclose(
            np.asarray(plant.compiled().step(x, u, np.zeros(3), 1e-3)), plant.rk4_step(x, u, 1e-3), atol=1e-12
        )


def test_simulation_is_deterministic_for_a_seed():
    robot = robots.load("spong_acrobot")
    noise = Perturbations(measurement_noise=MeasurementNoise("gaussian", q=0.01, v=0.05))
    ctrl = LQR(robot, np.zeros(4), Q=1.0, R=0.5)
    runs = [
        simulate(robot, ctrl, np.array([0.05, 0, 0, 0]), 2.0, perturbations=noise, seed=s) for s in (3, 3, 4)
    ]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    assert not np.array_equal(runs[0].x, runs[2].x)


class Broken(Controller):
    def __init__(self, value):
        super().__init__()
        self.value = value

    def __call__(self, t, x):
        return np.array([self.value if t > 0.1 else 0.0])


@pytest.mark.parametrize("value", [np.nan, 1e9])
def test_nan_or_divergence_stops_the_run_with_a_status(value):
    robot = robots.load("spong_acrobot")
    result = simulate(robot, Broken(value), np.array([0.1, 0, 0, 0]), 2.0)
    assert result.status == "diverged" and "t = " in result.message
    assert result.t[-1] < 2.0 and np.all(np.isfinite(result.x))


def test_plant_only_effects():
    """Delay shifts the applied torque by whole samples; saturation clips it; scaled bodies and
    an impulse change the motion; the controller never sees any of it."""
    robot = robots.load("spong_acrobot", effort_limit={"joint2": 1.0})

    class Ramp(Controller):
        def __call__(self, t, x):
            return np.array([2.0 * t])

    x0 = np.array([np.pi, 0, 0, 0])
    base = simulate(robot, Ramp(), x0, 1.0, control_dt=0.01)
    delayed = simulate(robot, Ramp(), x0, 1.0, control_dt=0.01, perturbations=Perturbations(delay=3))
    np.testing.assert_allclose(delayed.applied[330], base.applied[300])
    assert np.max(np.abs(base.applied)) == pytest.approx(1.0)  # saturated at the effort limit
    heavy = simulate(
        robot,
        Zero(1),
        np.array([1.0, 0, 0, 0]),
        1.0,
        perturbations=Perturbations(bodies={"joint2": BodyScaling(mass=1.2)}),
    )
    nominal = simulate(robot, Zero(1), np.array([1.0, 0, 0, 0]), 1.0)
    assert np.max(np.abs(heavy.x - nominal.x)) > 1e-2
    kicked = simulate(
        robot, Zero(1), x0, 1.0, perturbations=Perturbations(impulses=(Impulse(0.2, (1.0, 0.0), 0.05),))
    )
    assert np.max(np.abs(kicked.x[:, 0] - np.pi)) > 1e-3 and np.max(np.abs(nominal.x[:, 0] - 1.0)) > 0


# ------------------------------------------------------------------------------ metrics
def test_scores_follow_the_realaigym_definitions():
    """A hand-made run: swing-up time is the start of the final stretch above 90 % of the tip's
    upright height; integrated torque, torque cost and smoothness by their formulas."""
    robot = robots.load("spong_acrobot")
    t = np.linspace(0, 2, 201)
    q1 = np.where(t < 1.0, np.pi, 0.0)
    x = np.column_stack([q1, 0 * t, 0 * t, 0 * t])
    u = np.sin(t)[:, None]
    s = scores(robot, t, x, u)
    assert s.success and s.swingup_time == pytest.approx(1.0)
    dt = np.diff(t)
    assert s.integrated_torque == pytest.approx(np.sum(np.abs(u[:-1, 0]) * dt))
    assert s.torque_cost == pytest.approx(np.sum(u[:-1, 0] ** 2 * dt))
    assert s.torque_smoothness == pytest.approx(np.std(np.diff(u[:, 0])))
    assert s.final_error == pytest.approx(0.0)


# ------------------------------------------------------------------------------ controllers
def test_tvlqr_at_rest_tends_to_the_lqr_gain():
    """Along a trajectory sitting at the upright equilibrium, TVLQR's discrete recursion (stage
    costs Q h, R h) tends to the continuous LQR gain at first order in h: relative gap 9.3e-3 at
    h = 1 ms and 9.4e-4 at h = 0.1 ms (ratio 10 within 5 %)."""
    from planner.trajectory import Trajectory

    robot = robots.load("spong_acrobot")
    gaps = []
    for n in (2001, 20001):
        t = np.linspace(0, 2, n)
        zeros = np.zeros((n, 2))
        traj = Trajectory.from_samples(
            t,
            zeros,
            zeros,
            zeros,
            np.zeros((n, 1)),
            joint_names=robot.joint_names,
            actuated=robot.actuated,
            B=robot.B,
            control_hold=True,
        )
        tv = TVLQR(robot, traj, Q=1.0, R=0.5)
        gaps.append(np.max(np.abs(tv.gain(0.0) - tv.final.K) / np.abs(tv.final.K)))
    assert gaps[1] < 1e-3
    assert gaps[0] / gaps[1] == pytest.approx(10.0, rel=0.05)


def test_book_3_1_acrobot_lqr_gain():
    """Table 3.1 Acrobot at upright, Q = I4, R = 0.5: the recomputed gain is
    [-260.36, -104.34, -112.53, -52.90] (printed: [-260.559, -104.448, -112.604, -52.944],
    0.1 % off: the book's rounding or g); the printed gain also stabilizes (tau = -F x)."""
    robot = robots.load("spong_acrobot")
    A, B = (np.asarray(m) for m in linearization(robot)(np.zeros(4), np.zeros(1)))
    K, _ = lqr_gain(A, B, np.eye(4), 0.5 * np.eye(1))
    np.testing.assert_allclose(-K, [[260.3605, 104.3383, 112.5267, 52.9010]], atol=2e-3)
    assert np.all(np.linalg.eigvals(A - B @ BOOK_ACROBOT_F).real < 0)


def test_book_3_1_pendubot_row_is_inconsistent():
    """Table 3.1 Pendubot as printed: E0 = 4.1219 J (not 13.35 J); its LQR gain (Q = I, R = 0.5)
    is [-141.159, -140.628, -53.526, -48.320], and the printed gain (3.57) does not stabilize it."""
    robot = robots.load("book_pendubot")
    E0 = robot.energy(np.zeros(2), np.zeros(2))
    assert E0 == pytest.approx(4.1219, abs=5e-5)
    A, B = (np.asarray(m) for m in linearization(robot)(np.zeros(4), np.zeros(1)))
    K, _ = lqr_gain(A, B, np.eye(4), 0.5 * np.eye(1))
    np.testing.assert_allclose(-K, [[141.159, 140.628, 53.526, 48.320]], atol=5e-3)
    printed = np.array([[-109.544, -109.697, -14.311, -18.558]])
    assert np.max(np.linalg.eigvals(A - B @ printed).real) > 0


@pytest.mark.slow
def test_book_3_1_acrobot_switch_time():
    """Book 3.1, Acrobot, the literal law (beta' exact, gamma = gamma0 (E + E0 + eps)), 1 kHz
    zero-order hold, nudged start [pi - 1e-6, 0, 0, 0]: the book says the balance controller takes
    over at 7.664 s. In the Pinocchio plant it takes over at 28.36 s (E - E0 = -0.99 J, just inside
    eps_E), then balances. Why not 7.664 s: near the invariant set the energy creeps up at
    q2'' ~ (alpha1 Ex / eta) f2 with alpha1 / eta = 0.02, and the passive link passes upright only
    every ~2.9 s with |E - E0| = 1.15, 1.24, 1.22 J at the first passages (outside eps_E = 1 J);
    7.664 s falls between the first two passages. An independent study of readings (beta' omitted
    or flipped, other gamma, the velocity test, the energy offset, the nudge, Euler/RK3/RK4 at
    0.5-10 ms, continuous feedback: 25.67 s) found none that gives 7.664 s robustly."""
    robot = robots.load("spong_acrobot")
    ctrl = EnergySwingUp(robot, **BOOK_ACROBOT_GAINS, F=BOOK_ACROBOT_F, eps_E=1.0)
    result = simulate(robot, ctrl, np.array([np.pi - 1e-6, 0, 0, 0]), 40.0)
    assert ctrl.switched_at == pytest.approx(28.361, abs=2e-3)
    x_book = result.x[7664]  # the state at the book's switch time is outside the attractive area
    assert not ctrl.attractive(x_book, robot.energy(x_book[:2], x_book[2:]))
    assert np.linalg.norm(wrap_angles(result.x[-1], 2)) < 1e-6
    assert np.max(np.abs(result.applied)) == pytest.approx(35.37, abs=0.05)


@pytest.mark.slow
def test_book_3_1_pendubot_does_not_switch():
    """Table 3.1 Pendubot (printed row), the book's gains (alpha1 0.5, alpha2 10, eta 15,
    gamma0 0.13, eps 0.5) with the recomputed E0 = 4.12 J and LQR gain, from [pi, 0, 0, 0]: the
    book switches at 1.400 s; here the energy stalls (E - E0 about -0.7 J after 10 s) and the
    controller never reaches the attractive area within 30 s. From the printed [0, pi, 0, 0] (an
    equilibrium) nothing moves. The row itself is inconsistent, see the test above."""
    robot = robots.load("book_pendubot")
    ctrl = EnergySwingUp(robot, alpha1=0.5, alpha2=10.0, eta=15.0, gamma0=0.13, eps=0.5, R=0.5)
    result = simulate(robot, ctrl, np.array([np.pi - 1e-6, 0, 0, 0]), 30.0)
    assert ctrl.switched_at is None
    ex = robot.energy(result.x[10000, :2], result.x[10000, 2:]) - ctrl.E0
    assert -0.9 < ex < -0.5


@pytest.fixture(scope="module")
def rewound():
    robot = robots.load("book_acrobot_3_2")
    book = RewindingSpec(mu_min=0.0012, mu_max=0.003, mu_step=2e-5)  # book 3.2's grid
    return robot, rewinding(robot, np.zeros(4), np.array([np.pi, 0, 0, 0]), book)


def test_ackermann_places_the_book_poles(rewound):
    robot, rw = rewound
    pp = PolePlacement(robot, rw.trajectory)
    A, B = (np.asarray(m) for m in linearization(robot)(pp.hold, pp.u_hold))
    np.testing.assert_allclose(
        np.sort(np.linalg.eigvals(A - B @ pp.K_hold).real), [-15, -10, -8, -5.5], atol=1e-6
    )
    K = ackermann(A, B, [-1, -2, -3, -4])
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A - B @ K).real), [-4, -3, -2, -1], atol=1e-8)


@pytest.mark.slow
def test_book_3_2_pole_placement_stabilizes_nominally(rewound):
    """Book 3.2: from rest straight down, the rewound trajectory tracked with (frozen-time)
    pole placement at -5.5, -8, -10, -15, then held 2 s at upright: |x - x_up| = 1.04e-4 on the
    true state (the README's figure, to the 3 digits printed: 5e-7)."""
    robot, rw = rewound
    result = simulate(robot, PolePlacement(robot, rw.trajectory), np.array([np.pi, 0, 0, 0]), rw.t_d + 2.0)
    assert np.linalg.norm(wrap_angles(result.x[-1], 2)) == pytest.approx(1.04e-4, abs=5e-7)


@pytest.mark.slow
def test_book_3_2_perturbed_case_does_not_reproduce(rewound):
    """The book's robustness case (m1, J1 +10 %, m2, J2 -10 %, uniform noise peak 0.1 rad and
    0.3 rad/s, friction 0.0002 and 0.002 N m s/rad): 'still stabilized' does not reproduce.
    Pole placement diverges with the parameter errors alone; TVLQR (Q = diag(1, 1, 0.01, 0.01),
    R = 10) handles parameters and friction (|x - x_up| = 1.5e-6, the README's figure to the 2
    digits printed: 5e-8) but no linear controller survives
    the noise: 0.1 rad times a gain of ~1.5 is ~0.15 N m of torque noise, twice the whole
    feedforward peak (0.074 N m) of this 0.19 kg robot."""
    robot, rw = rewound
    x0 = np.array([np.pi, 0, 0, 0])
    T = rw.t_d + 2.0
    scaled = {"joint1": BodyScaling(mass=1.1, inertia=1.1), "joint2": BodyScaling(mass=0.9, inertia=0.9)}
    friction = {"joint1": 0.0002, "joint2": 0.002}
    params = Perturbations(bodies=scaled, extra_damping=friction)
    book = Perturbations(
        bodies=scaled, extra_damping=friction, measurement_noise=MeasurementNoise("uniform", 0.1, 0.3)
    )

    def final(ctrl, pert):
        return np.linalg.norm(wrap_angles(simulate(robot, ctrl, x0, T, perturbations=pert).x[-1], 2))

    pp = PolePlacement(robot, rw.trajectory)
    tv = TVLQR(robot, rw.trajectory, Q=[1, 1, 0.01, 0.01], R=10.0)
    assert final(pp, Perturbations(bodies=scaled)) > 1.0
    assert final(tv, params) == pytest.approx(1.5e-6, abs=5e-8)
    assert final(pp, book) > 1e-1 and final(tv, book) > 1e-1


@pytest.mark.slow
def test_tvlqr_tracks_the_time_optimal_swing_up():
    """Spong's Acrobot, the time-optimal swing-up planned within 70 % of |u| <= 8 N m, tracked by
    TVLQR (Q = diag(1000, 100, 100, 10), R = 0.1) on a plant saturating at 8 N m: success
    nominally, with each control delay of 1 to 5 ms and with the mid-trajectory impulse (the
    README's claims; the delay and impulse cases track the same planned reference, no second
    plan), and in at least 8 of the 10 +-10 % cases (each mass, each inertia, all together),
    a rate: the joint-2 inertia +10 % case fails with every plan seen, joint-2 mass -10 % with
    the plan of another local optimum (T = 3.988 s, which the former rewinding + multistart
    guesses reached from starts perturbed at rounding level), and the passing cases have 2-4 % of
    margin (the test below), so an exact set of cases is not a claim that holds; PD +
    feedforward and feedforward alone fail even nominally. The nominal TVLQR's *commanded*
    torque (before the plant's 8 N m clip) peaks at 5.89 N m (the README's figure, 5e-3): the
    clip never acts, the success is the controller's (this replaces max |applied u| <= 8, which
    the clip guarantees)."""
    from planner.closed_loop import run_study
    from planner.problem import Problem
    from planner.robustness import initial_state, robustness
    from planner.tasks import load_robot

    problem = Problem.from_yaml("problems/spong_acrobot_min_time.yaml")
    study = robustness(
        problem, controllers=["tvlqr", "pd", "feedforward"], case_sets=["nominal", "params_10"]
    )
    by = {(r.controller, r.case): r.converged for r in study.runs}
    assert by[("tvlqr", "nominal")]
    ten = [k for k in by if k[0] == "tvlqr" and "10 %" in k[1]]
    assert len(ten) == 10
    failing = sorted(k[1] for k in ten if not by[k])
    assert len(failing) <= 2 and "joint2 inertia +10 %" in failing, failing
    assert not by[("pd", "nominal")] and not by[("feedforward", "nominal")]
    nominal = next(r for r in study.runs if r.controller == "tvlqr" and r.case == "nominal")
    assert nominal.scores.final_error < 1e-6
    commanded = np.abs(nominal.result.commanded[:, 0])
    assert commanded.max() == pytest.approx(5.89, abs=5e-3), commanded.max()
    reference = study.plan.trajectory
    extra = run_study(
        problem,
        load_robot(problem),
        reference,
        x0=initial_state(study.plan.task, reference),
        controllers=["tvlqr"],
        case_sets=["delays", "impulse"],
    )
    cases = {r.case: (r.converged, r.scores.final_error) for r in extra.runs}
    assert len(cases) == 6 and sum("delay" in c for c in cases) == 5, cases
    assert all(ok for ok, _ in cases.values()), cases


SPONG_T_STAR_70 = 3.3111  # [s] the 70 % plan of the Spong problem, unperturbed guesses


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 5])
def test_tvlqr_rates_hold_over_plans_perturbed_at_rounding(seed):
    """Issue 12 item 6: the closed-loop claim of the test above as a rate over plans perturbed at
    rounding level. Spong's problem planned within 70 % of its limit from guesses scaled by
    1 + 1e-10 r (r ~ N(0, 1), the seed's), tracked by TVLQR: the plan is the unperturbed one
    (T* = 3.3111 s, 5e-4) and nominal, all five delays and the impulse succeed, with at least 8 of
    the 10 +-10 % cases (9 measured unperturbed and with each of seeds 1, 2 and 5: the joint-2
    inertia +10 % case fails). Measured with a 1 % sweep of each body parameter on the
    unperturbed plan, the success ranges are joint-1 mass 0.88-1.13, joint-1 inertia 0.80-1.18,
    joint-2 mass 0.87-1.14, joint-2 inertia 0.87-1.07: the passing cases have 2-4 % of margin.
    Seed 5 is the case that failed while the file asked for rewinding + multistart guesses: the
    rewinding candidate converged to 4.404 s (3.993 s unperturbed), the multistart sized around
    it converged 0 of 8 starts, and the plan stayed in another local optimum (T = 3.988 s, where
    joint-2 mass -10 % fails as well: the 8 of 10 another machine reported). The default random
    search of the minimal file reaches 3.311 s from all four."""
    from planner.problem import PerturbationSpec, Problem
    from planner.robustness import robustness

    problem = Problem.from_yaml("problems/spong_acrobot_min_time.yaml")
    problem.initial_guess.perturbation = PerturbationSpec(relative=1e-10, seed=seed)
    study = robustness(
        problem, controllers=["tvlqr"], case_sets=["nominal", "params_10", "delays", "impulse"]
    )
    assert study.plan.trajectory.duration == pytest.approx(SPONG_T_STAR_70, abs=5e-4)
    by = {r.case: r.converged for r in study.runs}
    ten = [c for c in by if "10 %" in c]
    others = [c for c in by if c not in ten]
    assert len(ten) == 10 and len(others) == 7, sorted(by)
    assert all(by[c] for c in others), {c: by[c] for c in others}
    assert sum(by[c] for c in ten) >= 8, sorted(c for c in ten if not by[c])


def test_pd_and_replay_interfaces():
    from planner.trajectory import Trajectory

    robot = robots.load("spong_acrobot")
    t = np.linspace(0, 1, 11)
    z = np.zeros((11, 2))
    traj = Trajectory.from_samples(
        t,
        z,
        z,
        z,
        np.ones((11, 1)),
        joint_names=robot.joint_names,
        actuated=robot.actuated,
        B=robot.B,
        control_hold=True,
    )
    ff = FeedforwardReplay(traj)
    assert ff(0.5, np.zeros(4))[0] == pytest.approx(1.0)
    pd = PDFeedforward(traj, robot.actuated_v, kp=2.0, kd=0.0)
    assert pd(0.5, np.array([0, 0.5, 0, 0]))[0] == pytest.approx(1.0 - 1.0)
    assert len(pd.log) == 1
    pd(0.7, np.zeros(4))
    assert len(pd.log) == 2  # the log records every call
