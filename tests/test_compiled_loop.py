"""The compiled closed loop (planner/sim/compiled.py, _bridge/src/closed_loop.cpp) against the
Python loop of planner.sim.simulate: the same run agrees to 1e-12 for every controller that is a
schedule of linear feedback and every perturbation the compiled loop applies."""

from __future__ import annotations

import numpy as np
import pytest

from planner import robots
from planner.control import LQR, TVLQR, FeedforwardReplay, PDFeedforward, Zero
from planner.control.base import Controller
from planner.control.pole_placement import PolePlacement
from planner.errors import SimulationError
from planner.sim import (
    BodyScaling,
    Impulse,
    MeasurementNoise,
    Perturbations,
    TorqueNoise,
    simulate,
    simulate_batch,
)
from planner.sim.compiled import has_linear_schedule
from planner.trajectory import Trajectory

TOL = 1e-12
DOWN = np.array([np.pi, 0.0, 0.0, 0.0])


class Sine(Controller):
    """u = 0.4 sin(4 t) [N m]: a gentle swing about the hanging rest (a Python controller)."""

    def __call__(self, t, x):
        return np.array([0.4 * np.sin(4.0 * t)])


@pytest.fixture(scope="module")
def acrobot():
    return robots.load("spong_acrobot", effort_limit={"joint2": 5.0})


@pytest.fixture(scope="module")
def reference(acrobot):
    """A dynamically feasible 1 s swing from the hanging rest (the plant's own motion under
    Sine, sampled every 10 ms), u piecewise linear."""
    run = simulate(acrobot, Sine(), DOWN, 1.0, plant_dt=1e-3)
    k = slice(None, None, 10)
    nq = acrobot.nq
    return Trajectory.of_robot(
        acrobot, run.t[k], run.x[k, :nq], run.x[k, nq:], run.trajectory.a(run.t[k]), run.applied[k]
    )


def _controllers(robot, reference):
    return {
        "tvlqr": lambda: TVLQR(robot, reference),
        "lqr": lambda: LQR(robot, DOWN, Q=1.0, R=0.5),
        "pd": lambda: PDFeedforward(reference, robot.actuated_v, kp=20.0, kd=2.0),
        "pole_placement": lambda: PolePlacement(robot, reference),
        "feedforward": lambda: FeedforwardReplay(reference),
        "zero": lambda: Zero(1),
    }


PERTURBATIONS = {
    "nominal": Perturbations(),
    "uniform noise": Perturbations(measurement_noise=MeasurementNoise("uniform", q=0.01, v=0.05)),
    "gaussian noise": Perturbations(measurement_noise=MeasurementNoise("gaussian", q=0.01, v=(0.02, 0.05))),
    "torque noise": Perturbations(
        torque_noise=(TorqueNoise(0.2, 0.9, 0.3), TorqueNoise(0.5, 1.2, 0.2, ("joint1",))),
        measurement_noise=MeasurementNoise("uniform", q=0.005),
    ),
    "delay": Perturbations(delay=3),
    "impulse": Perturbations(impulses=(Impulse(0.3, (0.5, -0.3), 0.05), Impulse(0.32, (0.0, 0.4), 0.02))),
    "saturation": Perturbations(saturation={"joint2": 0.15}),
    "bodies and friction": Perturbations(
        bodies={"joint2": BodyScaling(mass=1.1, inertia=0.9)}, extra_damping={"joint1": 0.05}
    ),
}


def _gap(a, b) -> float:
    """Largest difference between two runs: times, states, measured and commanded, applied
    torques, the trajectory's accelerations and torques, the log's u (and error / gain)."""
    assert a.status == b.status and a.x.shape == b.x.shape and len(a.controller_log) == len(b.controller_log)
    gaps = [
        np.max(np.abs(p - q), initial=0.0)
        for p, q in [
            (a.t, b.t),
            (a.x, b.x),
            (a.measured, b.measured),
            (a.t_control, b.t_control),
            (a.commanded, b.commanded),
            (a.applied, b.applied),
            (a.trajectory.a(a.t), b.trajectory.a(b.t)),
            (a.trajectory.tau(a.t), b.trajectory.tau(b.t)),
        ]
    ]
    for ra, rb in zip(a.controller_log, b.controller_log, strict=True):
        assert ra.keys() == rb.keys() and ra.get("mode") == rb.get("mode")
        gaps += [abs(ra["t"] - rb["t"]), np.max(np.abs(np.subtract(ra["u"], rb["u"])))]
        gaps += [abs(ra[key] - rb[key]) for key in ("error", "gain") if key in ra]
    return float(max(gaps))


def _both(robot, make, x0, duration, **kwargs):
    compiled = simulate(robot, make(), x0, duration, compiled=True, **kwargs)
    python = simulate(robot, make(), x0, duration, compiled=False, **kwargs)
    return compiled, python


@pytest.mark.parametrize("kind", list(PERTURBATIONS))
@pytest.mark.parametrize("name", ["tvlqr", "lqr", "pd", "pole_placement", "feedforward", "zero"])
def test_the_compiled_loop_equals_the_python_loop(acrobot, reference, name, kind):
    """Each controller x each perturbation, 1.5 s (past the reference's end, so the TVLQR's
    hand-over to its final LQR and the pole placement's hold run too) at a 1 kHz plant, control
    every 2 ms, seed 7: the compiled and the Python loop agree to 1e-12 in every output."""
    make = _controllers(acrobot, reference)[name]
    x0 = DOWN + np.array([0.02, -0.03, 0.0, 0.1])
    compiled, python = _both(
        acrobot, make, x0, 1.5, control_dt=2e-3, perturbations=PERTURBATIONS[kind], seed=7
    )
    assert compiled.ok and len(compiled.t) == 1501
    assert _gap(compiled, python) <= TOL


def test_each_perturbation_acts(acrobot, reference):
    """The agreement above is not vacuous: under TVLQR each perturbation changes the run by more
    than 1e-4 (states or applied torque), and saturation clips the command."""
    make = _controllers(acrobot, reference)["tvlqr"]
    x0 = DOWN + np.array([0.02, -0.03, 0.0, 0.1])
    nominal = simulate(acrobot, make(), x0, 1.5, control_dt=2e-3, seed=7)
    for kind, p in PERTURBATIONS.items():
        if kind == "nominal":
            continue
        run = simulate(acrobot, make(), x0, 1.5, control_dt=2e-3, perturbations=p, seed=7)
        change = max(np.max(np.abs(run.x - nominal.x)), np.max(np.abs(run.applied - nominal.applied)))
        assert change > 1e-4, kind
    clipped = simulate(acrobot, make(), x0, 1.5, control_dt=2e-3, perturbations=PERTURBATIONS["saturation"])
    assert np.max(np.abs(clipped.commanded)) > 0.2 and np.max(np.abs(clipped.applied)) == 0.15


def test_a_damaged_run_disagrees(acrobot, reference, monkeypatch):
    """The 1e-12 check can fail: a TVLQR schedule shifted by one control sample, the wrong seed
    for the noise, a delay one sample longer, and LQR errors left unwrapped each disagree with the
    Python loop by more than 1e-6."""
    make = _controllers(acrobot, reference)["tvlqr"]
    x0 = DOWN + np.array([0.02, -0.03, 0.0, 0.1])
    noisy = PERTURBATIONS["uniform noise"]
    python = simulate(acrobot, make(), x0, 1.5, control_dt=2e-3, perturbations=noisy, seed=7, compiled=False)
    assert (
        _gap(simulate(acrobot, make(), x0, 1.5, control_dt=2e-3, perturbations=noisy, seed=7), python) <= TOL
    )

    shifted = make()
    schedule = shifted.linear_schedule
    shifted.linear_schedule = lambda t: schedule(t + 2e-3)
    run = simulate(acrobot, shifted, x0, 1.5, control_dt=2e-3, perturbations=noisy, seed=7)
    assert np.max(np.abs(run.x - python.x)) > 1e-6
    run = simulate(acrobot, make(), x0, 1.5, control_dt=2e-3, perturbations=noisy, seed=8)
    assert np.max(np.abs(run.x - python.x)) > 1e-6
    late = Perturbations(measurement_noise=noisy.measurement_noise, delay=1)
    run = simulate(acrobot, make(), x0, 1.5, control_dt=2e-3, perturbations=late, seed=7)
    assert np.max(np.abs(run.x - python.x)) > 1e-6

    # a start one turn away: only the wrapped error of the LQR brings it to the same motion
    turned = DOWN + np.array([2 * np.pi + 0.05, 0.0, 0.0, 0.0])
    lqr = _controllers(acrobot, reference)["lqr"]
    compiled, python = _both(acrobot, lqr, turned, 1.0)
    assert _gap(compiled, python) <= TOL
    unwrapped = lqr()
    schedule = unwrapped.linear_schedule

    def no_wrap(t):
        s = schedule(t)
        return type(s)(t=s.t, u_ff=s.u_ff, x_ref=s.x_ref, K=s.K, wrap=np.zeros_like(s.wrap))

    unwrapped.linear_schedule = no_wrap
    run = simulate(acrobot, unwrapped, turned, 1.0)
    assert np.max(np.abs(run.x - python.x)) > 1e-6


def test_divergence_stops_both_loops_alike():
    """A destabilizing gain (LQR at the hanging rest with its sign flipped): both loops stop with
    status diverged at the same step, the same message and states within 1e-12 (relative to
    max_state = 1e2); a max_state of 2e2 stops at another step (the check can fail)."""
    robot = robots.load("spong_acrobot", effort_limit={"joint2": 1e3})

    def make():
        c = LQR(robot, DOWN, Q=1.0, R=0.5)
        c.K = -10.0 * c.K
        return c

    compiled, python = _both(robot, make, DOWN + np.array([0.01, 0, 0, 0]), 5.0, max_state=1e2)
    assert compiled.status == python.status == "diverged" and compiled.message == python.message
    assert compiled.x.shape == python.x.shape and compiled.t[-1] < 5.0
    assert np.max(np.abs(compiled.x - python.x)) <= 1e-12 * 1e2
    later = simulate(robot, make(), DOWN + np.array([0.01, 0, 0, 0]), 5.0, max_state=2e2)
    assert later.status == "diverged" and later.x.shape != python.x.shape  # the check sees the step


def test_states_at_equals_state_at_to_the_last_bit(reference):
    """Trajectory.states_at / us_at (the compiled loop's reference sampling) equal state_at /
    u_at call by call, exactly, at knots, between them and outside the horizon; a time 1e-9 s
    later does not."""
    t = np.concatenate([reference.knots, np.linspace(-0.1, 1.2, 307)])
    assert np.array_equal(reference.states_at(t), np.array([reference.state_at(ti) for ti in t]))
    assert np.array_equal(reference.us_at(t), np.array([reference.u_at(ti) for ti in t]))
    inside = np.linspace(0.01, 0.99, 50)
    assert not np.array_equal(reference.states_at(inside + 1e-9), [reference.state_at(ti) for ti in inside])


def test_simulate_picks_the_loop_and_rejects_bad_input(acrobot, reference, monkeypatch):
    """simulate uses the compiled loop by default for a schedule of linear feedback (its calls
    are not made), the Python loop for Python controllers and for subclasses that change the
    law; compiled=True where it cannot, or a schedule of the wrong shape, is a SimulationError."""
    calls = []

    class Counted(LQR):
        def __call__(self, t, x):
            calls.append(t)
            return super().__call__(t, x)

    assert has_linear_schedule(LQR(acrobot, DOWN)) and not has_linear_schedule(Counted(acrobot, DOWN))
    assert not has_linear_schedule(Sine())

    def refuse(self, t, x):
        raise AssertionError("called")

    monkeypatch.setattr(LQR, "__call__", refuse)
    assert simulate(acrobot, LQR(acrobot, DOWN), DOWN, 0.1).ok  # no call made
    with pytest.raises(AssertionError, match="called"):
        simulate(acrobot, LQR(acrobot, DOWN), DOWN, 0.1, compiled=False)
    monkeypatch.undo()
    simulate(acrobot, Counted(acrobot, DOWN), DOWN, 0.1)
    assert len(calls) == 100
    with pytest.raises(SimulationError, match="not a schedule of linear feedback"):
        simulate(acrobot, Sine(), DOWN, 0.1, compiled=True)
    with pytest.raises(SimulationError, match="not rk4"):
        simulate(acrobot, LQR(acrobot, DOWN), DOWN, 0.1, method="dop853", compiled=True)
    broken = LQR(acrobot, DOWN)
    schedule = broken.linear_schedule

    def short(t):
        s = schedule(t)
        return type(s)(t=s.t, u_ff=s.u_ff, x_ref=s.x_ref[:, :3], K=s.K, wrap=s.wrap)

    broken.linear_schedule = short
    with pytest.raises(SimulationError, match="linear schedule: expected"):
        simulate(acrobot, broken, DOWN, 0.1)


def test_a_batch_equals_its_cases_run_one_by_one(acrobot, reference):
    """simulate_batch of 5 cases (their own start, body mass, noise seed) in one compiled call:
    each case equals the Python loop of that case to 1e-12; the cases differ from one another by
    more than 1e-4, and a batch given the seeds in another order disagrees by more than 1e-6. On
    2 threads the batch is the same to the last bit; with log=False the same runs without logs."""
    make = _controllers(acrobot, reference)["tvlqr"]
    rng = np.random.default_rng(0)
    x0s = DOWN + rng.uniform(-0.05, 0.05, (5, 4))
    noise = MeasurementNoise("gaussian", q=0.005, v=0.02)
    cases = [
        Perturbations(bodies={"joint2": BodyScaling(mass=m)}, measurement_noise=noise, delay=d)
        for m, d in zip([0.9, 0.95, 1.0, 1.05, 1.1], [0, 1, 0, 2, 0], strict=True)
    ]
    seeds = [11, 12, 13, 14, 15]
    runs = simulate_batch(acrobot, make(), x0s, 1.5, control_dt=2e-3, perturbations=cases, seeds=seeds)
    assert len(runs) == 5
    for run, x0, p, s in zip(runs, x0s, cases, seeds, strict=True):
        python = simulate(acrobot, make(), x0, 1.5, control_dt=2e-3, perturbations=p, seed=s, compiled=False)
        assert run.seed == s and _gap(run, python) <= TOL
    assert min(np.max(np.abs(a.x - b.x)) for a, b in zip(runs[:-1], runs[1:], strict=True)) > 1e-4
    threaded = simulate_batch(
        acrobot, make(), x0s, 1.5, control_dt=2e-3, perturbations=cases, seeds=seeds, workers=2
    )
    assert all(
        np.array_equal(a.x, b.x) and np.array_equal(a.applied, b.applied)
        for a, b in zip(runs, threaded, strict=True)
    )
    bare = simulate_batch(
        acrobot, make(), x0s, 1.5, control_dt=2e-3, perturbations=cases, seeds=seeds, log=False
    )
    assert all(b.controller_log == [] and np.array_equal(a.x, b.x) for a, b in zip(runs, bare, strict=True))
    assert len(runs[0].controller_log) == 750
    swapped = simulate_batch(
        acrobot, make(), x0s, 1.5, control_dt=2e-3, perturbations=cases, seeds=seeds[::-1]
    )
    assert np.max(np.abs(swapped[0].x - runs[0].x)) > 1e-6
    with pytest.raises(SimulationError, match="numbers of cases"):
        simulate_batch(acrobot, make(), x0s, 1.0, perturbations=cases[:4], seeds=seeds)


def test_a_two_input_robot_agrees_too():
    """The planar PAA (2 inputs, 6 states, damped) under u = -K x with PD-shaped gains on its
    actuated joints, uniform noise and a one-sample delay, 2 s: the loops agree to 1e-12; a gain
    one sample late (delay 2) disagrees by more than 1e-6. (numpy's 2 x 6 product K @ e sums in
    its BLAS kernel's order: with a dense gain the loops differ at the rounding of K e, amplified
    by the run; see the README.)"""
    robot = robots.load("planar_paa", damping=0.05)
    act, nq = np.asarray(robot.actuated_v), robot.nq
    K = np.zeros((robot.nu, robot.nx))
    K[np.arange(2), act] = [20.0, 10.0]
    K[np.arange(2), nq + act] = [2.0, 1.0]

    def make():
        return LQR(robot, np.zeros(robot.nx), K=K)

    noise = MeasurementNoise("uniform", q=0.01)
    p = Perturbations(measurement_noise=noise, delay=1)
    compiled, python = _both(robot, make, np.full(robot.nx, 0.1), 2.0, perturbations=p)
    assert compiled.ok and _gap(compiled, python) <= TOL
    late = simulate(
        robot,
        make(),
        np.full(robot.nx, 0.1),
        2.0,
        perturbations=Perturbations(measurement_noise=noise, delay=2),
    )
    assert np.max(np.abs(late.x - python.x)) > 1e-6


# ------------------------------------------------------------ Python controllers in the C++ loop
class Remembering(Controller):
    """A Python law with memory: u = -0.3 (x2 - x2 one sample ago) / dt_c - 0.2 x2 + 0.3 sin(5 t),
    keeping every state it was given (the loop must hand each call its own array)."""

    def reset(self, t0, x0):
        super().reset(t0, x0)
        self.seen = []

    def __call__(self, t, x):
        self.seen.append(x)
        previous = self.seen[-2] if len(self.seen) > 1 else x
        u = np.array([-0.3 * (x[1] - previous[1]) / 2e-3 - 0.2 * x[1] + 0.3 * np.sin(5.0 * t)])
        self.log.append(t, u=u.tolist())
        return u


def _equal_runs(a, b) -> bool:
    """Bit for bit the same run: :func:`_gap` of 0 and the same message and log."""
    return a.message == b.message and _gap(a, b) == 0.0 and a.controller_log == b.controller_log


@pytest.mark.parametrize("kind", list(PERTURBATIONS))
def test_a_python_controller_in_the_compiled_loop_equals_the_python_loop(acrobot, kind):
    """Issue 18 item 3: a Python controller is called once per control sample from the C++ loop
    (simulate's default with rk4) and the run equals the Python loop's bit for bit (states,
    samples, commands, torques, log) under each perturbation; each call got its own state (the
    states it kept are the measured ones)."""
    x0 = DOWN + np.array([0.02, -0.03, 0.0, 0.1])
    a, b = Remembering(), Remembering()
    kw = dict(control_dt=2e-3, perturbations=PERTURBATIONS[kind], seed=7)
    sampled, python = simulate(acrobot, a, x0, 1.5, **kw), simulate(acrobot, b, x0, 1.5, compiled=False, **kw)
    assert sampled.ok and len(sampled.t) == 1501 and len(a.seen) == 750
    assert _equal_runs(sampled, python)
    assert np.array_equal(np.array(a.seen), sampled.measured)


def test_the_python_controller_check_can_fail(acrobot, monkeypatch):
    """The bit-for-bit comparison above can fail: another seed, a delay one sample longer and a
    controller that sees the state of the sample before each differ; a controller's exception
    leaves simulate as itself, and a wrong-sized command is numpy's ValueError as in the Python
    loop; the Python loop is not run by default (its delay queue refused)."""
    x0 = DOWN + np.array([0.02, -0.03, 0.0, 0.1])
    noisy = PERTURBATIONS["uniform noise"]
    python = simulate(
        acrobot, Remembering(), x0, 1.0, control_dt=2e-3, perturbations=noisy, seed=7, compiled=False
    )
    other = simulate(acrobot, Remembering(), x0, 1.0, control_dt=2e-3, perturbations=noisy, seed=8)
    assert not _equal_runs(other, python)
    late = Perturbations(measurement_noise=noisy.measurement_noise, delay=1)
    assert not _equal_runs(
        simulate(acrobot, Remembering(), x0, 1.0, control_dt=2e-3, perturbations=late, seed=7), python
    )

    class Stale(Remembering):
        def __call__(self, t, x):
            return super().__call__(t, self.seen[-1] if self.seen else x)

    assert not _equal_runs(
        simulate(acrobot, Stale(), x0, 1.0, control_dt=2e-3, perturbations=noisy, seed=7), python
    )

    class Failing(Controller):
        def __call__(self, t, x):
            if t > 0.5:
                raise KeyError("the controller's own error")
            return np.zeros(1)

    with pytest.raises(KeyError, match="own error"):
        simulate(acrobot, Failing(), x0, 1.0)

    class Wide(Controller):
        def __call__(self, t, x):
            return np.zeros(2)

    with pytest.raises(ValueError, match="reshape"):
        simulate(acrobot, Wide(), x0, 1.0)
    with pytest.raises(ValueError, match="reshape"):
        simulate(acrobot, Wide(), x0, 1.0, compiled=False)

    import importlib

    module = importlib.import_module("planner.sim.simulate")  # the module, not its function

    def refuse(*args):
        raise AssertionError("the Python loop ran")

    monkeypatch.setattr(module, "deque", refuse)
    assert _equal_runs(
        simulate(acrobot, Remembering(), x0, 1.0, control_dt=2e-3, perturbations=noisy, seed=7), python
    )
    with pytest.raises(AssertionError, match="Python loop ran"):
        simulate(acrobot, Remembering(), x0, 1.0, control_dt=2e-3, compiled=False)


def test_prismatic_errors_are_not_wrapped():
    """Claim: the laws wrap the errors of the revolute joints only (``robot.angular_states``),
    in Python and in the compiled loop. On seed001_ppr (x, y carriages [m], then an angle) an LQR
    at (2 m, 2 m, pi/6) with PD gains on the carriages, from 4 m short in x and a whole turn off
    in the angle: the command uses e = (-4 m, 0, 0.1 rad), not x's -4 wrapped to 2.28 (which
    changes the force by more than 1 N), the loops agree to 1e-12 over 5 s, and the carriage
    arrives within 1 cm (a wrapped error would hold it at 2 - 2 pi = -4.28 m)."""
    from planner.angles import wrap_angles

    robot = robots.load("seed001_ppr")
    x_eq = np.array([2.0, 2.0, np.pi / 6, 0.0, 0.0, 0.0])
    K = np.zeros((2, 6))
    K[[0, 1], [0, 1]], K[[0, 1], [3, 4]] = 12.0, 12.0  # about 3 kg on each: 2 rad/s, critically damped
    x0 = x_eq + np.array([-4.0, 0.0, 2 * np.pi + 0.1, 0.0, 0.0, 0.0])
    law = LQR(robot, x_eq, K=K)
    e = np.array([-4.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    assert np.allclose(law(0.0, x0), law.u_eq - K @ e, rtol=0, atol=1e-12)
    assert np.max(np.abs(K @ (wrap_angles(x0 - x_eq, robot.nq) - e))) > 1.0  # the first-nq wrap
    compiled, python = _both(robot, lambda: LQR(robot, x_eq, K=K), x0, 5.0)
    assert compiled.ok and _gap(compiled, python) <= TOL
    assert abs(compiled.x[-1, 0] - 2.0) <= 1e-2, compiled.x[-1, :3]


def test_a_run_s_errors_are_wrapped_at_once_as_row_by_row():
    """Claim: ``wrap_angles`` of a 2-D array (a run's states, as the scores take them) wraps the
    same entries of every row as the 1-D call does row by row, bit for bit, with the mask of
    ``robot.angular_states`` (seed001_ppr: carriages in metres, an angle) and without it (the
    first nq). Damaged: wrapping every column (the carriages too) changes 2-D results."""
    from planner.angles import wrap, wrap_angles

    robot = robots.load("seed001_ppr")
    rng = np.random.default_rng(3)
    e = rng.uniform(-20.0, 20.0, (4000, robot.nx))
    for mask in (robot.angular_states, None):
        rows = np.array([wrap_angles(row, robot.nq, mask) for row in e])
        assert np.array_equal(wrap_angles(e, robot.nq, mask), rows)
    assert not np.array_equal(wrap_angles(e, robot.nq, robot.angular_states), wrap(e))
