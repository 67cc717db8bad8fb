"""``planner check`` / :func:`planner.check`: an independent check of a trajectory file.

One good trajectory is planned once per module (book 4.2's planar Acrobot, about 15 s) and
written as ``planner solve`` writes it (1 ms samples); each test then damages a copy in one way
and asserts that the check named for that damage fails, by the amount the damage implies. The
same is done on a file of the zoo's fastest arm (acrobot_tiny) that is exact by construction (a
bang-bang motion integrated to 1e-12, no solve), where the kinematics and re-simulation
tolerances, derived from the file and the robot, must hold although the former fixed ones did not."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import planner
from planner.checking import DEFAULT_TOLERANCES, parse_column_map, read_samples
from planner.checking.check import _period
from planner.cli import main
from planner.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "book_4_2_planar_acrobot.yaml"


@pytest.fixture(scope="module")
def good_result():
    """Book 4.2 planned by the pipeline (the module's one solve, about 15 s)."""
    result = planner.plan(planner.Problem.from_yaml(PROBLEM))
    assert result.solved, result.reason
    return result


@pytest.fixture(scope="module")
def good(good_result, tmp_path_factory):
    """(problem, trajectory, CSV path, header, rows) of a solved, written plan."""
    problem = good_result.problem
    traj = good_result.trajectory
    path = tmp_path_factory.mktemp("check") / "trajectory.csv"
    traj.to_csv(path, traj.uniform_times(problem.outputs.sample_period))
    with path.open() as f:
        rows = list(csv.reader(f))
    return problem, traj, path, rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def good_report(good):
    """The check of the good CSV (computed once)."""
    problem, _, path, _, _ = good
    return planner.check(path, problem)


def _write(path: Path, header: list[str], data: np.ndarray) -> Path:
    with path.open("w") as f:
        f.write(",".join(header) + "\n")
        for row in data:
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    return path


def _variant(problem_text_edit) -> planner.Problem:
    """The book 4.2 problem with its text edited (same file location)."""
    return planner.Problem.from_text(problem_text_edit(PROBLEM.read_text()), PROBLEM)


def test_a_good_plan_passes_every_check(good, good_report):
    """The written plan passes every item, with the figures and the file-derived tolerances
    measured when the rules were chosen (Tolerances docstrings), each within a factor 3: passive
    residual 5.0e-3 N m; kinematics 6.7e-7 rad against 1.6e-5 rad (the cubic-trapezoid quadrature
    difference, about h^2/12 x the file's acceleration range); re-simulation over the horizon
    1.9e-4 against 1.0e-2 (3 x its sensitivity to adverse half-sample torque shifts, 3.4e-3), final
    3.7e-6, windowed (50 ms = T / 40: no gravity in the horizontal plane) 1.0e-5 against 3.5e-5
    (2 x (the window's sensitivity + 1e-3 x the largest));
    boundary 1e-12. The Trajectory object checks as its CSV does (figures equal to 1e-9 relative)."""
    problem, traj, _, _, _ = good
    report = good_report
    assert report.ok, report.failure_lines()
    assert report.samples == 2015
    assert 5.0e-3 / 3 < report["passive residual"].figure < 5.0e-3 * 3
    kinematics = report["kinematics"]
    assert kinematics.figure < 6.7e-7 * 3 and 1.6e-5 / 3 < kinematics.tolerance < 1.6e-5 * 3
    assert 1.9e-4 / 3 < report["simulation max"].figure < 1.9e-4 * 3
    assert 1.0e-2 / 3 < report["simulation max"].tolerance < 1.0e-2 * 3
    assert report["simulation final"].figure < 3.7e-6 * 3
    window = report["simulation window"]
    assert window.figure < 1.0e-5 * 3 and 3.5e-5 / 3 < window.tolerance < 3.5e-5 * 3
    assert "restarts every 0.0503 s = 0.025 x T" in window.where
    assert report["final state"].figure < 1e-9
    assert report["torque limits"].figure == 0.0
    same = planner.check(traj, problem)
    for a, b in zip(report.items, same.items, strict=True):
        assert a.name == b.name
        assert a.figure == pytest.approx(b.figure, rel=1e-9, abs=1e-12)


def test_one_torque_sample_flipped_fails_the_windowed_simulation(good, tmp_path):
    """One torque sample (t = 0.6 s, |u| = 2.595 N m at the limit) flipped in sign: the windowed
    re-simulation deviation (measured 8.0e-4) rises above its window's tolerance (4.0e-4, twice
    the window's half-sample sensitivity; measured ratio 2.0, asserted > 1.3), in the window
    holding t = 0.6 s, while the limits and the residual (which do not depend on u) still hold."""
    problem, _, _, header, data = good
    k, col = 600, header.index("u_joint2")
    damaged = data.copy()
    assert abs(damaged[k, col]) == pytest.approx(2.595, abs=1e-4)
    damaged[k, col] = -damaged[k, col]
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem)
    item = report["simulation window"]
    assert not item.ok and item.figure > 1.3 * item.tolerance
    first, last = (float(x) for x in item.where.split("window t = ")[1].split(" s")[0].split(".."))
    assert first <= 0.6 <= last
    assert report["torque limits"].ok and report["passive residual"].ok


def test_a_shifted_time_column_fails_the_horizon(good, tmp_path):
    """Every time + 0.01 s: the horizon check fails by exactly 0.01 s (t_0 != 0)."""
    problem, _, _, header, data = good
    damaged = data.copy()
    damaged[:, 0] += 0.01
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem, simulate=False)
    assert report.failures[0].name == "horizon"
    assert report["horizon"].figure == pytest.approx(0.01, abs=1e-12)


def test_a_stretched_time_column_fails_the_kinematics(good, tmp_path):
    """Times stretched by 0.1 %: q no longer integrates v; the drift is about 0.1 % of the
    joint-2 travel 14.1 rad (1.4e-2 rad, within 20 %), far above the file's quadrature-error
    tolerance (1.6e-5 rad, which the stretch leaves within 1 %)."""
    problem, _, _, header, data = good
    damaged = data.copy()
    damaged[:, 0] *= 1.001
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem, simulate=False)
    assert not report["kinematics"].ok
    assert report["kinematics"].figure == pytest.approx(1.41e-2, rel=0.2)
    assert report["kinematics"].tolerance == pytest.approx(1.6e-5, rel=0.01)


def test_a_consistent_passive_joint_detour_fails_the_residual(good, tmp_path):
    """q1 += 0.05 sin^2(pi t / T) with v1 changed consistently (the ends unchanged): the
    kinematics and boundary checks still hold, the passive residual fails (> 2e-2 N m)."""
    problem, _, _, header, data = good
    t = data[:, 0]
    T = t[-1]
    damaged = data.copy()
    damaged[:, header.index("q_joint1")] += 0.05 * np.sin(np.pi * t / T) ** 2
    damaged[:, header.index("v_joint1")] += 0.05 * np.pi / T * np.sin(2 * np.pi * t / T)
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem, simulate=False)
    assert report["kinematics"].ok and report["initial state"].ok and report["final state"].ok
    assert not report["passive residual"].ok
    assert report["passive residual"].figure > 2 * DEFAULT_TOLERANCES.passive_residual


def test_an_end_point_1_mrad_off_fails_the_final_state(good, tmp_path):
    """The last sample's q2 moved by 1e-3 rad: the final state fails by 1e-3 rad (to 1e-9)."""
    problem, _, _, header, data = good
    damaged = data.copy()
    damaged[-1, header.index("q_joint2")] += 1e-3
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem, simulate=False)
    assert report["final state"].figure == pytest.approx(1e-3, abs=1e-9)
    assert "q_joint2" in report["final state"].where


def test_an_end_effector_target_1_mm_off_fails(good):
    """The same plan against the problem with a final tip target at the plan's own tip position
    passes (figure < 1e-12 m), and with the target 1 mm off in x fails by 1 mm (to 1e-9 m)."""
    problem, traj, path, _, _ = good
    robot = planner.tasks.load_robot(problem)
    tip, _ = robot.frame_placement_numeric(traj.q(traj.tf)[0], "tip")

    def with_target(x: float):
        return _variant(
            lambda s: s.replace(
                "final: {q: [free, 14.106370614359172], v: 0}",
                f"final: {{q: [free, 14.106370614359172], v: 0, "
                f"end_effector: {{frame: tip, position: [{x!r}, {float(tip[1])!r}, free]}}}}",
            )
        )

    exact = planner.check(path, with_target(float(tip[0])), simulate=False)
    assert exact["end effector"].ok and exact["end effector"].figure < 1e-12
    off = planner.check(path, with_target(float(tip[0]) + 1e-3), simulate=False)
    assert [i.name for i in off.failures] == ["end effector"]
    assert off["end effector"].figure == pytest.approx(1e-3, abs=1e-9)


@pytest.mark.parametrize(
    "edit, item, excess",
    [
        (("joint2: {effort_limit: 2.595}", "joint2: {effort_limit: 2.5}"), "torque limits", 0.095),
        (
            ("joint2: {effort_limit: 2.595}", "joint2: {effort_limit: 2.595, velocity_limit: 21.0}"),
            "velocity limits",
            0.220,
        ),
        (
            ("joint2: {effort_limit: 2.595}", "joint2: {effort_limit: 2.595, position_limits: [-10, 14.0]}"),
            "position limits",
            0.106,
        ),
    ],
)
def test_a_lowered_limit_fails_its_check(good, edit, item, excess):
    """The plan against its problem with one joint-2 limit lowered below what the plan uses
    (peak |u2| 2.595 N m, peak |v2| 21.22 rad/s, final q2 14.106 rad) fails that limit check
    by the excess (to 2e-3), and only that one."""
    _, _, path, _, _ = good
    report = planner.check(path, _variant(lambda s: s.replace(*edit)), simulate=False)
    assert [i.name for i in report.failures] == [item]
    assert report[item].figure == pytest.approx(excess, abs=2e-3)


def test_the_cli_exits_0_on_the_good_file_and_1_naming_the_failure(good, tmp_path, capsys):
    """Exit 0 with the table on stdout for the good file; exit 1 with one stderr line per
    failing check (name and excess) for the end point moved 1e-3 rad."""
    _, _, path, header, data = good
    assert main(["check", str(path), "--problem", str(PROBLEM)]) == 0
    out = capsys.readouterr().out
    assert "simulation window" in out and "FAIL" not in out
    damaged = data.copy()
    damaged[-1, header.index("q_joint2")] += 1e-3
    bad = _write(tmp_path / "t.csv", header, damaged)
    assert main(["check", str(bad), "--problem", str(PROBLEM)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert any(line.startswith("planner check: FAIL final state: 1.000e-03") for line in err)


def test_a_dropped_column_exits_2_with_one_line(good, tmp_path, capsys):
    """Without the u_joint2 column: exit 2, one stderr line naming the missing column."""
    problem, _, _, header, data = good
    keep = [i for i, h in enumerate(header) if h != "u_joint2"]
    bad = _write(tmp_path / "t.csv", [header[i] for i in keep], data[:, keep])
    assert main(["check", str(bad), "--problem", str(PROBLEM)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing column 'u_joint2'" in err[0]
    assert main(["check", str(tmp_path / "none.csv"), "--problem", str(PROBLEM)]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_a_realaigym_csv_is_read_through_a_column_map(good, good_report, tmp_path, capsys):
    """The plan rewritten as time,pos1,pos2,vel1,vel2,tau1,tau2 (tau1 = 0, tau2 = u2) checks
    with the map time=time,q1=pos1,q2=pos2,v1=vel1,v2=vel2,u2=tau2 exactly as our CSV does
    (figures equal to 1e-12 relative; the simulation only through the CLI); without the map
    it is bad input (exit 2)."""
    problem, _, path, header, data = good
    c = {h: i for i, h in enumerate(header)}
    cols = ["t", "q_joint1", "q_joint2", "v_joint1", "v_joint2"]
    other = np.column_stack([data[:, [c[h] for h in cols]], np.zeros(len(data)), data[:, c["u_joint2"]]])
    file = _write(tmp_path / "realaigym.csv", ["time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2"], other)
    mapping = "time=time,q1=pos1,q2=pos2,v1=vel1,v2=vel2,u2=tau2"
    theirs = planner.check(file, problem, column_map=parse_column_map(mapping), simulate=False)
    ours = good_report
    assert theirs.ok
    for b in theirs.items:
        a = ours[b.name]
        assert a.figure == pytest.approx(b.figure, rel=1e-12, abs=1e-15), a.name
    assert main(["check", str(file), "--problem", str(PROBLEM), "--columns", mapping]) == 0
    capsys.readouterr()
    assert main(["check", str(file), "--problem", str(PROBLEM)]) == 2
    assert "missing column 'q_joint1'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "text, message",
    [
        ("time", "expected canonical=file_column"),
        ("q9=pos9", "joint number 9 out of range"),
        ("w1=x", "unknown canonical column 'w1'"),
    ],
)
def test_a_bad_column_map_is_rejected(text, message):
    """A malformed map, a joint number out of range and an unknown column name raise InputError."""
    with pytest.raises(InputError, match=message):
        read_samples(PROBLEM, ["joint1", "joint2"], ["joint2"], parse_column_map(text))


def test_non_increasing_times_are_bad_input(good, tmp_path):
    """A repeated time is rejected naming the row (row 3: the second sample)."""
    _, _, _, header, data = good
    damaged = data.copy()
    damaged[1, 0] = damaged[0, 0]
    with pytest.raises(InputError, match="row 3, column 't': times must increase"):
        read_samples(_write(tmp_path / "t.csv", header, damaged), ["joint1", "joint2"], ["joint2"])


# ------------------------------------------------------------ a fast zoo robot (issue 12, item 1)
ZOO_TINY = ROOT / "tests" / "zoo" / "acrobot_tiny.yaml"
SWITCHES = (0.1234, 0.2871, 0.4519, 0.6302)
"""Switch times of the bang-bang torque [s], between the 1 ms samples."""


@pytest.fixture(scope="module")
def fast(tmp_path_factory):
    """(problem, robot, header, rows, path) of a file that is exact by construction on the zoo's
    fastest arm (acrobot_tiny: 0.2 m links, u_max 0.294 N m, slowest period 1.05 s): from hanging
    at rest, u = +-u_max switching at SWITCHES, integrated arc by arc with DOP853 (rtol = atol =
    1e-12) on the numeric plant and sampled every 1 ms for 0.8 s, the torque column as the plan
    would write it (the arc's value at each sample). No solve: about 0.5 s."""
    problem = planner.Problem.from_yaml(ZOO_TINY)
    robot = planner.tasks.load_robot(problem)
    u_max = float(robot.effort_limit[0])
    t = np.arange(801) * 1e-3
    edges = np.r_[0.0, SWITCHES, t[-1]]
    x = np.array([np.pi, 0.0, 0.0, 0.0])
    rows = []
    for k in range(len(edges) - 1):
        u = u_max * (-1) ** k

        def f(_t, y, u=u):
            return np.r_[y[2:], robot.forward_dynamics_numeric(y[:2], y[2:], np.array([u]))]

        sol = solve_ivp(f, edges[k : k + 2], x, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
        x = sol.y[:, -1]
        inside = (t >= edges[k]) & ((t < edges[k + 1]) | (k == len(edges) - 2))
        rows.append(np.column_stack([t[inside], sol.sol(t[inside]).T, np.full(inside.sum(), u)]))
    header = ["t", "q_joint1", "q_joint2", "v_joint1", "v_joint2", "u_joint2"]
    data = np.vstack(rows)
    path = _write(tmp_path_factory.mktemp("fast") / "trajectory.csv", header, data)
    return problem, robot, header, data, path


@pytest.fixture(scope="module")
def fast_report(fast):
    """The check of the exact fast file (about 2-4 s: 800 samples, six plant copies)."""
    problem, robot, _, _, path = fast
    return planner.check(path, problem, robot=robot)


def test_an_exact_file_of_the_fastest_zoo_arm_passes_the_file_derived_tolerances(fast, fast_report):
    """The exact bang-bang file of acrobot_tiny passes kinematics and the three simulation items,
    whose figures exceed the former fixed tolerances (1e-5 rad, 1e-2, 5e-4: measured 2.7e-5 rad,
    2.5e-2, 6.2e-3) but not the rules': measured figure / tolerance 0.30 (kinematics, against
    9.1e-5 rad), 0.14 (max, against 0.18 = 3 x the adverse half-sample sensitivity), 0.08
    (final), 0.40 (window, 21 ms = 0.02 x the 1.05 s period, against 2 x S), each asserted < 0.9
    and above half the measured ratio; the figures to within a factor 2. The boundary items
    are not asserted (the file is not a swing-up). Cost: the fixtures, about 3-5 s."""
    report = fast_report
    for name, figure, ratio in (
        ("kinematics", 2.7e-5, 0.30),
        ("simulation max", 2.5e-2, 0.14),
        ("simulation final", 1.4e-2, 0.08),
        ("simulation window", 6.2e-3, 0.40),
    ):
        item = report[name]
        assert item.ok and item.figure / item.tolerance < 0.9, (name, item)
        assert figure / 2 < item.figure < figure * 2, (name, item.figure)
        assert ratio / 2 < item.figure / item.tolerance, (name, item.figure / item.tolerance)
    assert "restarts every 0.021 s = 0.02 x period 1.05 s" in report["simulation window"].where


def test_the_window_follows_the_robots_slowest_period(fast):
    """The check's period of acrobot_tiny about hanging equals the search's
    (``planner.guesses.scales.robot_scales``, computed apart) to 1e-9 relative: 1.048 s; and it is
    the same about upright (|omega^2|, to 1e-6), so an upright start gets the same window."""
    from planner.guesses.scales import robot_scales

    problem, robot, _, _, _ = fast
    period = _period(robot, np.array([np.pi, 0.0]))
    assert period == pytest.approx(robot_scales(planner.tasks.build_ocp(problem, robot)).period, rel=1e-9)
    assert period == pytest.approx(1.048, abs=1e-3)
    assert _period(robot, np.zeros(2)) == pytest.approx(period, rel=1e-6)


def test_a_flipped_saturated_sample_of_the_fast_arm_fails_the_windowed_simulation(fast, tmp_path):
    """The sample at t = 0.35 s (inside a saturated arc, u = +u_max) flipped in sign: the window
    holding it fails (measured 1.97x its tolerance, asserted > 1.3x); kinematics still holds (u
    plays no part in it). The horizon items do not see it (final 0.36x its tolerance): this arm's
    open loop grows adverse half-sample shifts alone to 5e-2 by 0.8 s, a local error needs the
    windows."""
    problem, robot, header, data, _ = fast
    damaged = data.copy()
    k = 350
    assert damaged[k, 5] == pytest.approx(float(robot.effort_limit[0]), abs=1e-12)
    damaged[k, 5] = -damaged[k, 5]
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem, robot=robot)
    window = report["simulation window"]
    assert not window.ok and window.figure > 1.3 * window.tolerance
    first, last = (float(x) for x in window.where.split("window t = ")[1].split(" s")[0].split(".."))
    assert first <= 0.35 <= last
    assert report["kinematics"].ok


def test_a_stretched_time_column_of_the_fast_arm_fails_the_kinematics(fast, tmp_path):
    """Times of the fast file stretched by 0.1 %: the kinematics drift (measured 1.8e-3 rad) is
    about 20x its tolerance (9.1e-5 rad), asserted > 10x."""
    problem, robot, header, data, _ = fast
    damaged = data.copy()
    damaged[:, 0] *= 1.001
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem, robot=robot, simulate=False)
    item = report["kinematics"]
    assert item.figure > 10 * item.tolerance
    assert item.tolerance == pytest.approx(9.1e-5, rel=0.05)


def test_the_pipeline_fails_a_converged_verified_plan_whose_independent_check_fails(good_result):
    """The pipeline's status follows the independent check (issue 12, item 1): book 4.2's plan
    (converged, verified) with its own problem is "solved"; against the problem with the joint-2
    effort limit lowered to 2.5 N m (the plan uses 2.595) it is "failed", the reason naming the
    torque-limit item and its excess 0.095 N m (printed to 4 digits); a check that cannot run (the
    3-joint PAA's problem for this 2-joint plan) is "failed" naming the mismatch. Cost: three
    checks without re-simulation, under 1 s."""
    from planner.planning.pipeline import _independent_check, outcome
    from planner.planning.steps import Planned

    r = good_result
    planned = Planned(r.solution, r.trajectory, r.verification)
    said: list[str] = []
    independent = _independent_check(planned, r.problem, r.robot, said.append)
    assert independent == r.check
    assert independent["ok"] and outcome(planned, independent) == ("solved", "converged and verified")
    lowered = _variant(lambda s: s.replace("joint2: {effort_limit: 2.595}", "joint2: {effort_limit: 2.5}"))
    independent = _independent_check(planned, lowered, planner.tasks.load_robot(lowered), said.append)
    status, reason = outcome(planned, independent)
    assert status == "failed" and reason.startswith("independent check failed: torque limits 9.500e-02 N m")
    assert said[-1].startswith("independent check: torque limits")
    paa = planner.Problem.from_yaml(ROOT / "problems" / "book_4_3_planar_paa.yaml")
    independent = _independent_check(planned, paa, planner.tasks.load_robot(paa), said.append)
    status, reason = outcome(planned, independent)
    assert status == "failed" and "could not run" in reason and "do not match" in reason


def _velocity_file(tmp_path: Path, v2, q2) -> Path:
    """A 1 ms file of book 4.2's arm with joint 1 at rest and joint 2 moving as v2, q2 (functions
    of t, q2 the exact integral of v2), u = 0: only its limit items are asserted below."""
    t = np.round(np.arange(1001) * 1e-3, 12)
    zero = np.zeros_like(t)
    data = np.column_stack([t, zero, q2(t), zero, v2(t), zero])
    return _write(tmp_path / "v.csv", ["t", "q_joint1", "q_joint2", "v_joint1", "v_joint2", "u_joint2"], data)


def _velocity_limited() -> planner.Problem:
    return _variant(
        lambda s: s.replace(
            "joint2: {effort_limit: 2.595}", "joint2: {effort_limit: 2.595, velocity_limit: 20.0}"
        )
    )


def test_a_velocity_that_leaves_its_limit_with_a_kink_passes_its_limit_check(tmp_path):
    """v2 ramps at 40 rad/s^2 to its 20 rad/s limit at t = 0.5003 s (between samples) and stays
    there: every sample and the motion itself are within the limit. The cubic spline of v alone
    rings past it at a midpoint (asserted > 1e-5 rad/s, 10x the tolerance), the Hermite
    derivative of (q, v) does not; the check's figure is below 1e-12 rad/s, rounding (it takes
    the reconstruction that violates less: the zoo's RealAIGym plan failed on exactly this, by
    5.1e-4 rad/s)."""
    from scipy.interpolate import CubicSpline

    knee = 0.5003

    def v2(t):
        return 20.0 * np.minimum(1.0, t / knee)

    def q2(t):
        return np.where(t < knee, 20.0 * t**2 / (2 * knee), 10.0 * knee + 20.0 * (t - knee))

    path = _velocity_file(tmp_path, v2, q2)
    t = np.round(np.arange(1001) * 1e-3, 12)
    mid = 0.5 * (t[1:] + t[:-1])
    assert CubicSpline(t, v2(t))(mid).max() - 20.0 > 1e-5
    report = planner.check(path, _velocity_limited(), simulate=False)
    assert report["velocity limits"].ok and report["velocity limits"].figure < 1e-12


def test_a_velocity_over_its_limit_between_samples_only_fails(tmp_path):
    """Damaged: v2 = 20.00002 cos(sqrt(20) (t - 0.6005)) peaks 2e-5 rad/s over its 20 rad/s limit
    at a midpoint, every sample is within it (19.99992 at the nearest ones). Both
    reconstructions see the peak: the figure is 2e-5 rad/s (to 1e-6), 20x the tolerance."""
    peak, w, tp = 20.00002, np.sqrt(20.0), 0.6005

    def v2(t):
        return peak * np.cos(w * (t - tp))

    def q2(t):
        return peak / w * np.sin(w * (t - tp))

    path = _velocity_file(tmp_path, v2, q2)
    t = np.round(np.arange(1001) * 1e-3, 12)
    assert np.abs(v2(t)).max() < 20.0
    report = planner.check(path, _velocity_limited(), simulate=False)
    assert not report["velocity limits"].ok
    assert report["velocity limits"].figure == pytest.approx(2e-5, abs=1e-6)
    assert "v_joint2" in report["velocity limits"].where


# Book 3.3's UTGR swung up from the book's [pi, 0, pi/6] under the peaks of the book's own law
# (38.2 / 12.1 N m), time nearly alone: a plan of 0.82 s with accelerations to 1765 rad/s^2.
UTGR_FAST = """\
name: utgr_fast
robot:
  name: book_utgr
  joints:
    joint2: {effort_limit: 38.2}
    joint3: {effort_limit: 12.1}
task:
  kind: swing_up
  initial: {q: [pi, 0, pi/6], v: 0}
  final: {q: [0, 0, 0], v: 0}
objective: {time: 1.0, effort: 1.0e-4}
horizon: {T: free}
"""


@pytest.mark.slow
def test_a_plan_too_fast_for_1_ms_samples_is_written_at_a_period_the_check_resolves(tmp_path):
    """A violent plan (UTGR_FAST, T* 0.824 s, about 70 s to plan): at the default 1 ms samples the
    check's spline of v gives accelerations whose passive torque errs by more than its tolerance
    (0.0764 N m at these torques), while the plan's own polynomials hold to 1e-5 N m. The
    pipeline checks again at half the period, where every item holds: the plan is "solved", its
    summary says at which period and why, the CSV and MCAP are written at 0.5 ms, and `planner
    check` of the CSV (at its own samples, with the re-simulation) exits 0. Damaged: the same plan
    checked at 1 ms fails, on the passive residual alone; and a file that sets
    `outputs.sample_period: 1.0e-3` itself keeps it, so the same plan is not solved."""
    import json

    from planner.output import write_outputs
    from planner.planning.pipeline import _independent_check, outcome
    from planner.planning.steps import Planned

    path = tmp_path / "utgr_fast.yaml"
    path.write_text(UTGR_FAST)
    problem = planner.Problem.from_yaml(path)
    result = planner.plan(problem)
    assert result.solved, result.reason
    assert result.sample_period == 5e-4 and result.verification.max_passive_residual < 1e-5  # README
    assert result.trajectory.duration == pytest.approx(0.824, abs=5e-4)  # README
    grid = result.trajectory.uniform_times(1e-3)
    assert np.max(np.abs(result.trajectory.a(grid))) > 1000.0  # README: accelerations above 1000 rad/s^2
    out = tmp_path / "out"
    write_outputs(result, out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["check"]["sample_period"] == 5e-4
    assert summary["check"]["sampling"].startswith("written at 0.5 ms samples: at 1 ms")
    t = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1, usecols=0)
    assert np.allclose(np.diff(t)[:-1], 5e-4, rtol=0, atol=1e-9)
    assert main(["check", str(out / "trajectory.csv"), "--problem", str(path)]) == 0
    coarse = planner.check(
        result.trajectory,
        problem,
        robot=result.robot,
        simulate=False,
        times=result.trajectory.uniform_times(1e-3),
    )
    assert [f.name for f in coarse.failures] == ["passive residual"]
    residual = coarse["passive residual"]
    assert residual.figure > 0.1 and residual.tolerance == pytest.approx(0.0764, abs=5e-5)  # README
    fixed = planner.Problem.from_text(UTGR_FAST + "outputs: {sample_period: 1.0e-3}\n", path)
    planned = Planned(result.solution, result.trajectory, result.verification)
    independent = _independent_check(planned, fixed, result.robot, lambda _msg: None)
    assert "sample_period" not in independent
    status, reason = outcome(planned, independent)
    assert status == "failed" and reason.startswith("independent check failed: passive residual")
