"""Book 3.3's partition control of the UTGR and book 3.4's two-stage control of the four-link arm
(issue 14, items 2 and 3): each law checked against the property it is built on (computed
independently of its algebra), then run from the book's initial state against the book's
printed results."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from planner import robots
from planner.angles import wrap
from planner.control.partition import PartitionSwingUp, xi
from planner.control.two_stage import TwoStageSwingUp
from planner.sim import simulate
from planner.sim.plant import Plant

# Book (3.152)'s UTGR gain (Q = I6, R = I2), its sign typo in K[1, 3] mended (tests/test_vertical_arms.py).
UTGR_K = np.array(
    [
        [-436.6618, -169.9226, -51.5224, -111.4562, -50.6082, -17.0817],
        [-341.8794, -149.3111, -38.0969, -87.6154, -41.2934, -12.8450],
    ]
)
UTGR_X0 = np.array([np.pi, 0, np.pi / 6, 0, 0, 0])
# Book 3.4's two cases: robot, the digest's gains and thresholds, initial state.
FOUR_LINK = {
    1: (
        "book_four_link_passive1",
        dict(
            gammas={"joint3": 2.25, "joint4": 1.58},
            mu1=0.28,
            mu2=20.0,
            gamma_c=118.0,
            eta=32642.0,
            K=[-631.179, -313.731, -183.149, -104.573],
        ),
        np.array([np.pi, 0, np.pi / 8, np.pi / 8, 0, 0, 0, 0]),
    ),
    2: (
        "book_four_link_passive3",
        dict(
            gammas={"joint2": 1.7, "joint4": 0.41},
            mu1=0.05,
            mu2=195.0,
            gamma_c=83.0,
            eta=8271.0,
            K=[-337.011, -337.034, -128.512, -82.206],
        ),
        np.array([np.pi, np.pi / 8, 0, np.pi / 8, 0, 0, 0, 0]),
    ),
}


def _flow_derivative(V, robot, x: np.ndarray, u: np.ndarray, h: float = 1e-6, scaled: bool = False) -> float:
    """dV/dt along x' = f(x, u) by a central difference (independent of the law's algebra);
    ``scaled``: the step h / sqrt(max(1, |x'|)), for states where the law's torques are large
    (the truncation error falls with the step, the rounding error grows as it shrinks)."""
    n = robot.nq
    xdot = np.concatenate([x[n:], robot.forward_dynamics_numeric(x[:n], x[n:], u)])
    if scaled:
        h = h / math.sqrt(max(1.0, float(np.max(np.abs(xdot)))))
    return (V(x + h * xdot) - V(x - h * xdot)) / (2 * h)


@pytest.mark.parametrize("wrapped", [False, True])
def test_partition_swing_up_makes_its_lyapunov_function_fall_as_printed(wrapped):
    """Book (3.110): under the virtual coupling (3.104) and the law (3.109), dV/dt =
    -(lambda2 x5^2 + lambda1 x6^2), V of (3.102), at 20 random states (|q|, |v| <= 3), both
    readings of the angles, within 1e-6 relative (a central difference of V along the flow).
    Damaged: tau3 1 % larger breaks it by more than 1e-3."""
    robot = robots.load("book_utgr")
    ctrl = PartitionSwingUp(robot, K=UTGR_K, wrap=wrapped)
    rng = np.random.default_rng(3)
    worst = damaged = 0.0
    for _ in range(20):
        x = rng.uniform(-3, 3, 6)
        u, _ = ctrl.swing_up(x)
        want = -(ctrl.lambda2 * x[4] ** 2 + ctrl.lambda1 * x[5] ** 2)
        got = _flow_derivative(ctrl.lyapunov, robot, x, u)
        worst = max(worst, abs(got - want) / max(1.0, abs(want)))
        bad = _flow_derivative(ctrl.lyapunov, robot, x, u * [1.0, 1.01])
        damaged = max(damaged, abs(bad - want) / max(1.0, abs(want)))
    assert worst < 1e-6
    assert damaged > 1e-3


def test_partition_attractive_area_is_the_books():
    """Book (3.100) with Xi(y) = min(mod(y, 2 pi), 2 pi - mod(y, 2 pi)): the cumulative sums of
    Xi(x1..x3) within eps1..eps3 (pi/6) and |E - E0| <= eps4 (0.1 J). Upright at rest is in it;
    2 pi + 0.1 counts as 0.1; the sum rule rejects 0.2 + 0.2 + 0.2 (0.6 > pi/6); a 0.5 J energy
    error is outside."""
    robot = robots.load("book_utgr")
    ctrl = PartitionSwingUp(robot, K=UTGR_K)
    assert xi(np.array([2 * np.pi + 0.1, -0.1, np.pi]))[0] == pytest.approx(0.1)
    up = np.zeros(6)
    assert ctrl.attractive(up, ctrl.E0)
    assert ctrl.attractive(np.array([2 * np.pi + 0.1, 0.1, 0.1, 0, 0, 0]), ctrl.E0)
    assert not ctrl.attractive(np.array([0.2, 0.2, 0.2, 0, 0, 0]), ctrl.E0)
    assert not ctrl.attractive(up, ctrl.E0 + 0.5)


@pytest.mark.slow
def test_book_3_3_partition_control_does_not_reach_the_attractive_area():
    """Book 3.3 (Table 3.3, the digest's gains, 1 kHz zero-order hold, RK4) from [pi, 0, pi/6]:
    the book enters Sigma_b at 6 s with |tau2| < 45 and |tau3| < 15 N m. Neither reading does
    within 30 s:
    - as printed (V with x2, x3 as they are): link 2 stays folded (|wrap(x2)| > 2.5 rad over the
      last 10 s) while the passive link spins; peak |tau2| 104.5 N m, |tau3| 30.6 N m;
    - x2, x3 wrapped: the arm stretches out (|x2|, |x3| < 0.03 rad after 15 s) under peaks of
      38.2 and 12.1 N m, inside the book's 45 / 15 N m; it passes near upright every few seconds
      (at 6 s the three cumulative angles are 0.22, 0.62, 0.68 rad), but its energy settles
      1.1-1.3 J below E0 (between -1.30 and -1.13 J over 10-30 s) and eps4 = 0.1 J is never met.
    The Lyapunov function falls in both, from 45.47 to 6.02 (as printed) and to 0.0069 (wrapped);
    sampled every 10 ms it rises at most 4e-5 of its start between samples (the zero-order hold:
    it falls monotonically only in continuous time)."""
    robot = robots.load("book_utgr")
    runs = {}
    for wrapped in (False, True):
        ctrl = PartitionSwingUp(robot, K=UTGR_K, wrap=wrapped)
        result = simulate(robot, ctrl, UTGR_X0, 30.0)
        assert result.status == "ok"
        assert ctrl.switched_at is None
        V = np.array([ctrl.lyapunov(x) for x in result.x[::10]])
        assert np.max(np.diff(V)) < 4e-5 * V[0]
        assert V[-1] == pytest.approx(0.0069 if wrapped else 6.02, abs=5e-5 if wrapped else 5e-3)
        runs[wrapped] = (ctrl, result)
    ctrl, literal = runs[False]
    assert np.min(np.abs(wrap(literal.x[20000:, 1]))) > 2.5
    np.testing.assert_allclose(np.max(np.abs(literal.applied), axis=0), [104.5, 30.6], atol=0.05)
    ctrl, wrapped = runs[True]
    np.testing.assert_allclose(np.max(np.abs(wrapped.applied), axis=0), [38.2, 12.1], atol=0.05)
    assert np.max(np.abs(wrap(wrapped.x[15000:, 1:3]))) < 0.03
    np.testing.assert_allclose(np.cumsum(xi(wrapped.x[6000, :3])), [0.22, 0.62, 0.68], atol=0.005)
    ex = np.array([robot.energy(x[:3], x[3:]) for x in wrapped.x[10000::10]]) - ctrl.E0
    assert ex.min() == pytest.approx(-1.30, abs=5e-3) and ex.max() == pytest.approx(-1.13, abs=5e-3)


@pytest.mark.parametrize("case", [1, 2])
def test_two_stage_folds_the_other_joints_exactly_linearly(case):
    """Book (3.177): with U1 from the law, every folded joint obeys x_k'' = -x_k - gamma_k x_k'
    whatever U2 is (stage 1: U2 = 0; stage 2: the swing-up's or the balance's U2), at 20 random
    states of each case, to 1e-9 rad/s^2 (the plant's own forward dynamics). Damaged: U1
    computed without U2's coupling (B2 U2 dropped) misses by more than 1e-2."""
    name, gains, _ = FOUR_LINK[case]
    robot = robots.load(name)
    ctrl = TwoStageSwingUp(robot, **gains)
    k = ctrl.folded
    rng = np.random.default_rng(case)
    for _ in range(20):
        x = rng.uniform(-1, 1, 8)
        u2 = rng.uniform(-20, 20)
        u = ctrl.torques(x, u2)
        assert u[ctrl.u2_index] == u2
        qdd = robot.forward_dynamics_numeric(x[:4], x[4:], u)
        np.testing.assert_allclose(qdd[k], -x[k] - ctrl.gamma * x[[4 + j for j in k]], atol=1e-9)
        uncoupled = ctrl.torques(x, 0.0)
        uncoupled[ctrl.u2_index] = u2
        qdd = robot.forward_dynamics_numeric(x[:4], x[4:], uncoupled)
        assert np.max(np.abs(qdd[k] + x[k] + ctrl.gamma * x[[4 + j for j in k]])) > 1e-2


def _stage_one_end(gammas, x0: float, rho: float, dt: float = 1e-3, horizon: float = 80.0) -> float:
    """The first sample time [s] at which every folded joint, each on x'' = -x - gamma x' from
    (x0, 0), is within rho [rad] and rho [rad/s] of rest (book (3.166)), from the exact
    discretization expm(A dt)."""
    steps = int(horizon / dt)
    inside = np.ones(steps + 1, dtype=bool)
    for g in gammas:
        step = expm(np.array([[0.0, 1.0], [-1.0, -g]]) * dt)
        x, trace = np.array([x0, 0.0]), np.empty((steps + 1, 2))
        for i in range(steps + 1):
            trace[i] = x
            x = step @ x
        inside &= np.all(np.abs(trace) <= rho, axis=1)
    return float(np.argmax(inside) * dt)


def test_book_3_4_stage_one_times_follow_from_its_linear_folding():
    """Stage 1 is exactly linear (the test above), so its end follows from gamma_k and the
    thresholds alone: with the printed rho = 1e-5 case 1 ends at 18.115 s (book 14.42 s) and
    case 2 at 50.453 s (book 13.32 s: joint 4's gamma 0.41 decays at 0.205 1/s). With rho =
    1e-4, case 1 ends at 14.338 s (0.6 % from the book's 14.42 s), case 2 at 39.386 s; joint 2
    of case 2 alone (gamma 1.7) is at rest to 1e-5 at 13.105 s. No threshold reconciles both."""
    assert _stage_one_end([2.25, 1.58], np.pi / 8, 1e-5) == pytest.approx(18.115, abs=1e-9)
    assert _stage_one_end([1.7, 0.41], np.pi / 8, 1e-5) == pytest.approx(50.453, abs=1e-9)
    assert _stage_one_end([2.25, 1.58], np.pi / 8, 1e-4) == pytest.approx(14.338, abs=1e-9)
    assert _stage_one_end([1.7, 0.41], np.pi / 8, 1e-4) == pytest.approx(39.386, abs=1e-9)
    assert _stage_one_end([1.7], np.pi / 8, 1e-5) == pytest.approx(13.105, abs=1e-9)


@pytest.mark.slow
def test_book_3_4_case_1_two_stage_control_in_continuous_time():
    """Case 1 (joint 1 passive, break joint 2) as continuous-time feedback (RK4 at 2 ms, the law
    evaluated inside every stage; the switches checked after each step), 24 s from the book's
    initial state: the folded joints follow the closed-form linear response (1e-6 rad at 10 s),
    stage 2 starts at 18.116 s (the linear prediction 18.115 s at 1 ms samples; book 14.42 s),
    and the reduced arm's Lyapunov function V_a (3.192) falls through stage 2, but the arm is far
    from the attractive area at the book's switch to balance, 19.85 s (E - E0 = -109 J), and has
    not reached it by 24 s."""
    name, gains, x0 = FOUR_LINK[1]
    robot = robots.load(name)
    ctrl = TwoStageSwingUp(robot, **gains)
    dt, duration = 2e-3, 24.0
    xs, _ = Plant(robot).rollout_feedback(
        x0, ctrl.law, dt, int(round(duration / dt)), stop=lambda k, x: ctrl.update(k * dt, x) == "never"
    )
    assert ctrl.stage2_at == pytest.approx(18.116, abs=1e-9)
    assert ctrl.switched_at is None
    for j, g in zip(ctrl.folded, ctrl.gamma, strict=True):
        linear = expm(np.array([[0.0, 1.0], [-1.0, -g]]) * 10.0) @ np.array([np.pi / 8, 0.0])
        np.testing.assert_allclose(xs[5000, [j, 4 + j]], linear, atol=1e-6)
    at = xs[int(round(19.85 / dt))]
    assert robot.energy(at[:4], at[4:]) - ctrl.E0 == pytest.approx(-109, abs=0.5)
    start = int(round(ctrl.stage2_at / dt)) + 1
    Va = np.array([ctrl.lyapunov(x) for x in xs[start::5]])
    assert np.max(np.diff(Va)) < 0


def test_the_book_controllers_refuse_arms_and_gains_they_do_not_fit():
    """Bad input is an InputError naming what was expected: the partition law on a two-link arm,
    the two-stage law with gammas for other joints than the folded ones, or a break joint that
    is not the passive one when joint 1 is actuated."""
    from planner.errors import InputError

    with pytest.raises(InputError, match="three-link arm with joint 1 passive"):
        PartitionSwingUp(robots.load("spong_acrobot"))
    name, gains, _ = FOUR_LINK[1]
    with pytest.raises(InputError, match=r"folded joints \['joint3', 'joint4'\]"):
        TwoStageSwingUp(robots.load(name), **{**gains, "gammas": {"joint2": 1.0, "joint4": 1.0}})
    name, gains, _ = FOUR_LINK[2]
    with pytest.raises(InputError, match="the break joint is joint3"):
        TwoStageSwingUp(robots.load(name), **gains, break_joint="joint2")


@pytest.mark.parametrize(
    ("passive", "break_joint"), [(1, "joint3"), (2, None), (4, None)], ids=["p1-break3", "p2", "p4"]
)
def test_two_stage_folds_exactly_on_an_arm_the_book_does_not_have(passive, break_joint):
    """The folding law (3.177) on a five-link vertical arm of uneven links (0.4-3 kg, 0.2-0.7 m,
    off-centre COMs, built by ``serial_chain``), with joint 1, 2 or 4 passive (and break joint 3
    where joint 1 is): x_k'' = -x_k - gamma_k x_k' for its three folded joints at 10 random
    states and U2, to 1e-9 rad/s^2; the reduced arm is the two-link arm with them locked.
    Damaged: gamma read for the wrong joints (reversed) misses by more than 1e-2."""
    from planner.robot import Robot
    from planner.robots import serial_chain

    masses, lengths = [3.0, 0.4, 1.7, 0.9, 2.2], [0.7, 0.2, 0.5, 0.35, 0.6]
    urdf = serial_chain(
        5,
        masses,
        lengths,
        [0.3 * L for L in lengths],
        [m * L**2 / 10 for m, L in zip(masses, lengths, strict=True)],
        passive=[passive],
        name="five",
    )
    robot = Robot.from_urdf(urdf, gravity=9.81)
    v = 2 if break_joint else passive - 1
    folded = [j for j in range(5) if j not in (0, v)]
    gammas = {f"joint{j + 1}": g for j, g in zip(folded, (0.7, 1.3, 2.1), strict=True)}
    ctrl = TwoStageSwingUp(
        robot, gammas=gammas, mu1=0.1, mu2=10.0, gamma_c=50.0, eta=1e4, break_joint=break_joint
    )
    assert ctrl.folded == folded and ctrl.reduced_robot.nq == 2
    rng = np.random.default_rng(passive)
    for _ in range(10):
        x = rng.uniform(-1, 1, 10)
        u = ctrl.torques(x, rng.uniform(-5, 5))
        qdd = robot.forward_dynamics_numeric(x[:5], x[5:], u)
        speeds = x[[5 + j for j in folded]]
        np.testing.assert_allclose(qdd[folded], -x[folded] - ctrl.gamma * speeds, atol=1e-9)
        assert np.max(np.abs(qdd[folded] + x[folded] + ctrl.gamma[::-1] * speeds)) > 1e-2


def test_partition_swing_up_on_a_three_link_arm_of_other_masses():
    """The partition law's Lyapunov identity (3.110) holds on a UTGR-shaped arm the book does not
    have (links 0.5 / 2.0 / 4.0 kg, 0.6 / 0.3 / 0.25 m, COMs off centre, g = 9.81), at 20 random
    states, to 1e-6 relative; the damaged tau3 (1 % larger) misses by more than 1e-3. One of the
    states lies near the singularity F1 = 0 that the book's choice of k avoids (3.126): F1 =
    -0.005 there, torques of 2379 / 571 N m, so the difference step is scaled by the flow's size."""
    from planner.robot import Robot
    from planner.robots import serial_chain

    masses, lengths = [0.5, 2.0, 4.0], [0.6, 0.3, 0.25]
    urdf = serial_chain(
        3,
        masses,
        lengths,
        [0.35 * L for L in lengths],
        [m * L**2 / 12 for m, L in zip(masses, lengths, strict=True)],
        passive=[1],
        name="gymnast",
    )
    robot = Robot.from_urdf(urdf, gravity=9.81)
    ctrl = PartitionSwingUp(robot, k1=0.02)
    rng = np.random.default_rng(7)
    worst = damaged = 0.0
    denominators = []
    for _ in range(20):
        x = rng.uniform(-3, 3, 6)
        u, d = ctrl.swing_up(x)
        denominators.append(d["F1"])
        want = -(ctrl.lambda2 * x[4] ** 2 + ctrl.lambda1 * x[5] ** 2)
        got = _flow_derivative(ctrl.lyapunov, robot, x, u, scaled=True)
        worst = max(worst, abs(got - want) / max(1.0, abs(want)))
        bad = _flow_derivative(ctrl.lyapunov, robot, x, u * [1.0, 1.01], scaled=True)
        damaged = max(damaged, abs(bad - want) / max(1.0, abs(want)))
    assert worst < 1e-6
    assert damaged > 1e-3
    assert min(abs(f) for f in denominators) == pytest.approx(0.005, abs=5e-4)


ROOT = Path(__file__).parents[1]


@pytest.mark.parametrize("case", [1, 2])
def test_book_3_4_files_hold_the_digests_gains_and_reach_the_controller(case):
    """Issue 14, item 2: problems/book_3_4_case{1,2}_two_stage.yaml hold book 3.4's gains and
    thresholds (the digest's, FOUR_LINK above) and its X(0), and `verify.two_stage` reaches
    the controller that `planner verify` builds (the gains differ per case, so the schema has no
    defaults for them; the thresholds default to the book's)."""
    from planner.closed_loop import make_controller
    from planner.problem import Problem

    name, gains, x0 = FOUR_LINK[case]
    p = Problem.from_yaml(ROOT / "problems" / f"book_3_4_case{case}_two_stage.yaml")
    assert p.robot.name == name and p.verify.controllers == ["two_stage"]
    np.testing.assert_allclose(p.task.initial.q, x0[:4], atol=1e-15)
    robot = robots.load(name)
    ctrl = make_controller("two_stage", robot, None, p.verify, goal=np.zeros(8))
    book = TwoStageSwingUp(robot, **gains)
    np.testing.assert_array_equal(ctrl.gamma, book.gamma)
    np.testing.assert_array_equal(ctrl.K, book.K)
    assert ctrl.folded == book.folded and ctrl.v == book.v
    for attr in ("alpha1", "alpha2", "eta", "eps_q", "eps_E"):
        assert getattr(ctrl.reduced, attr) == pytest.approx(getattr(book.reduced, attr)), attr
    assert (ctrl.gamma_c, ctrl.rho_fold) == (book.gamma_c, (1e-5, 1e-5))
    assert p.verify.two_stage.rho_q == pytest.approx([math.pi / 6] * 2) and p.verify.two_stage.rho_e == 0.5


def test_two_stage_without_its_gains_or_with_gains_of_another_arm_exits_2(tmp_path, capsys):
    """Damaged book 3.4 files: the two_stage controller without verify.two_stage is refused by
    `planner validate` (the gains have no defaults), and case 1's gains on case 2's arm (joint 3
    passive: its folded joints are joint2 and joint4) by `planner verify` before any run; each
    exits 2 with one line naming verify.two_stage."""
    import yaml

    from planner.cli import main

    data = yaml.safe_load((ROOT / "problems" / "book_3_4_case1_two_stage.yaml").read_text())
    bare = {**data, "verify": {k: v for k, v in data["verify"].items() if k != "two_stage"}}
    path = tmp_path / "bare.yaml"
    path.write_text(yaml.safe_dump(bare))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "verify.two_stage" in err, err
    other = {**copy.deepcopy(data), "robot": {"name": "book_four_link_passive3"}}
    del other["verify"]["two_stage"]["break_joint"]  # (else the break joint is refused first)
    path = tmp_path / "other.yaml"
    path.write_text(yaml.safe_dump(other))
    assert main(["verify", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "verify.two_stage" in err and "joint2" in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_book_3_4_case_1_sampled_at_1_khz_never_leaves_stage_1(tmp_path, capsys):
    """Issue 14, item 3, refuted under sampling: `planner verify` of case 1's file (the book's
    gains and thresholds; the study's plant RK4 and zero-order-hold control at 1 ms) for 20 s.
    In continuous time stage 2 starts at 18.116 s (test above); sampled, the folding law holds
    only to the hold's residual, so the folded joints move at up to 1e-3 to 5e-2 rad/s, far above
    the book's rho_2k = 1e-5 rad/s, and stage 1 never ends: no mode switch is logged, and the run
    fails (exit 1). Damaged: the thresholds widened to 1e-2 rad and 5e-2 rad/s, stage 2 starts
    (at 6.84 s)."""
    import yaml

    from planner.cli import main

    data = yaml.safe_load((ROOT / "problems" / "book_3_4_case1_two_stage.yaml").read_text())
    data["verify"]["duration"] = 20.0
    path = tmp_path / "case1.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["verify", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 1
    capsys.readouterr()
    (run,) = json.loads((tmp_path / "out" / "verify.json").read_text())["runs"]
    assert run["mode_switches"] == [] and not run["success"], run
    csv = np.genfromtxt(tmp_path / "out" / "closed_loop_two_stage.csv", delimiter=",", names=True)
    late = csv[csv["t"] >= 10.0]
    folded_v = np.abs(np.column_stack([late["v_joint3"], late["v_joint4"]]))
    assert 1e-3 < folded_v.max() < 5e-2, folded_v.max()
    data["verify"]["two_stage"]["rho_fold"] = [1e-2, 5e-2]
    path.write_text(yaml.safe_dump(data))
    assert main(["verify", str(path), "--quiet", "--out", str(tmp_path / "wide")]) == 1
    (run,) = json.loads((tmp_path / "wide" / "verify.json").read_text())["runs"]
    assert [mode for _, mode in run["mode_switches"]] == ["swing_up"], run["mode_switches"]
    assert run["mode_switches"][0][0] == pytest.approx(6.841, abs=1e-9)
