"""``planner check`` / :func:`planner.check`: an independent check of a trajectory file.

One good trajectory is planned once per module (book 4.2's planar Acrobot, about 15 s) and
written as ``planner solve`` writes it (1 ms samples); each test then damages a copy in one way
and asserts that the check named for that damage fails, by the amount the damage implies."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.checking import DEFAULT_TOLERANCES, parse_column_map, read_samples
from planner.cli import main
from planner.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "book_4_2_planar_acrobot.yaml"


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """(problem, trajectory, CSV path, header, rows) of a solved, written plan."""
    problem = planner.Problem.from_yaml(PROBLEM)
    result = planner.plan(problem)
    assert result.solved
    traj = result.trajectory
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
    """The written plan passes every item, with the figures measured when the tolerances were
    chosen (Tolerances docstrings): passive residual 5.0e-3 N m, window deviation 1.9e-4, final
    deviation 3.7e-6, boundary 1e-12 (each within a factor 3); the Trajectory object checks as
    its CSV does (figures equal to 1e-9 relative)."""
    problem, traj, _, _, _ = good
    report = good_report
    assert report.ok, report.failure_lines()
    assert report.samples == 2015
    assert 5.0e-3 / 3 < report["passive residual"].figure < 5.0e-3 * 3
    assert 1.9e-4 / 3 < report["simulation window"].figure < 1.9e-4 * 3
    assert report["simulation final"].figure < 3.7e-6 * 3
    assert report["final state"].figure < 1e-9
    assert report["torque limits"].figure == 0.0
    same = planner.check(traj, problem)
    for a, b in zip(report.items, same.items, strict=True):
        assert a.name == b.name
        assert a.figure == pytest.approx(b.figure, rel=1e-9, abs=1e-12)


def test_one_torque_sample_flipped_fails_the_windowed_simulation(good, tmp_path):
    """One torque sample (t = 0.6 s, |u| = 2.595 N m at the limit) flipped in sign: the windowed
    re-simulation deviation rises above its tolerance 5e-4 (measured 8e-4), while the limits and
    the residual (which do not depend on u) still hold."""
    problem, _, _, header, data = good
    k, col = 600, header.index("u_joint2")
    damaged = data.copy()
    assert abs(damaged[k, col]) == pytest.approx(2.595, abs=1e-4)
    damaged[k, col] = -damaged[k, col]
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem)
    item = report["simulation window"]
    assert not item.ok and item.figure > 1.3 * DEFAULT_TOLERANCES.simulation_window
    assert "t = 0.6" in item.where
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
    joint-2 travel 14.1 rad (1.4e-2 rad, within 20 %), far above 1e-5 rad."""
    problem, _, _, header, data = good
    damaged = data.copy()
    damaged[:, 0] *= 1.001
    report = planner.check(_write(tmp_path / "t.csv", header, damaged), problem, simulate=False)
    assert not report["kinematics"].ok
    assert report["kinematics"].figure == pytest.approx(1.41e-2, rel=0.2)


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
