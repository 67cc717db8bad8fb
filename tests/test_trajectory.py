"""Trajectories: interpolation consistent with the transcription, CSV/MCAP round trips,
verification against pin.rnea, and deterministic outputs."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from planner import _mcap
from planner.cli import main
from planner.planning import plan
from planner.problem import Problem
from planner.trajectory import Trajectory, verify

TINY = {
    "name": "tiny_rest_to_rest",
    "robot": {"name": "seed003_arm"},
    "task": {"kind": "rest_to_rest", "initial": {"q": [0, 0]}, "final": {"q": ["pi/4", 0]}},
    "objective": "effort",
    "horizon": {"T": 2.0},
    "transcription": {
        "method": "radau",
        "degree": 5,
        "intervals": 60,
        # residual-only refinement at degree 5 (88 intervals): the knot-sample rebuild of the
        # residual test below needs the fine mesh it gives
        "mesh_refinement": {"tolerance": 5e-7, "degree": 5, "cost_tolerance": None},
    },
    "initial_guess": {"type": "linear"},
    "outputs": {"sample_period": 0.01},
}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    path = tmp_path_factory.mktemp("tiny") / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    problem = Problem.from_yaml(path)
    return problem, plan(problem)


def test_tiny_problem_solves_and_verifies(tiny):
    """Degree-5 Radau from 60 intervals with mesh refinement: the independent pin.rnea check of
    the dense resampling (20 points per interval) finds the passive-joint residual below 1e-6 N m."""
    _, result = tiny
    assert result.solved, result.reason
    assert result.verification.max_passive_residual < 1e-6
    assert result.verification.samples >= 20 * result.solution.disc.N


def test_interpolation_is_the_collocation_polynomial(tiny):
    """At the collocation points the trajectory reproduces the NLP's state variables exactly,
    and its acceleration is the derivative of the velocity polynomial (the collocation equations
    make it equal the dynamics there)."""
    _, result = tiny
    sol, robot = result.solution, result.robot
    method = sol.disc.method
    breaks = sol.breaks
    k = 7
    times = breaks[k] + method.tau * (breaks[k + 1] - breaks[k])
    Z = sol.values["inner"][:, k].reshape(robot.nx, -1, order="F").T
    np.testing.assert_allclose(result.trajectory.state(times), Z, atol=1e-12)
    x = result.trajectory.state(times)
    u = result.trajectory.u(times)
    for xi, ui, ai in zip(x, u, result.trajectory.a(times)):
        ddq = robot.forward_dynamics_numeric(xi[:2], xi[2:], ui)
        np.testing.assert_allclose(ai, ddq, atol=1e-7)


def test_one_time_evaluation_is_the_same_polynomial(tiny):
    """state_at / u_at (what closed-loop controllers call at every sample) equal state / u
    (SciPy's PPoly) to 1e-13 at random times, at every knot (the interval SciPy picks there) and
    outside the horizon (clipped); a time a knot off is caught (the check can fail)."""
    traj = tiny[1].trajectory
    rng = np.random.default_rng(0)
    t = np.concatenate([rng.uniform(traj.t0 - 0.2, traj.tf + 0.2, 500), traj.knots])
    np.testing.assert_allclose(np.array([traj.state_at(ti) for ti in t]), traj.state(t), rtol=0, atol=1e-13)
    np.testing.assert_allclose(np.array([traj.u_at(ti) for ti in t]), traj.u(t), rtol=0, atol=1e-13)
    shifted = np.array([traj.u_at(ti) for ti in traj.knots[1:-1] - 1e-9])
    assert np.abs(shifted - traj.u(traj.knots[1:-1])).max() > 1e-6


def test_a_pickled_trajectory_is_the_same_to_the_bit_and_carries_no_caches(tiny):
    """A trajectory travels to worker processes and back as a pickle: the copy (without its
    robot's passive forces, as it travels) gives the same state, u, a and one-time evaluations
    at 1001 times and every knot, bit for bit, and its pickle leaves out what the polynomials
    give again (the velocity's derivative, the Horner caches): it is less than 0.7 x the pickle of
    everything it holds. Damaged: a copy whose derivative was not rebuilt cannot give a."""
    import pickle

    traj = tiny[1].trajectory.with_passive_torque(None)
    t = np.concatenate([np.linspace(traj.t0, traj.tf, 1001), traj.knots])
    traj.states_at(t)  # the Horner caches filled, as after a closed loop
    data = pickle.dumps(traj)
    back = pickle.loads(data)
    for name in ("state", "u", "a", "states_at", "us_at"):
        assert np.array_equal(getattr(back, name)(t), getattr(traj, name)(t)), name
    assert len(data) < 0.7 * len(pickle.dumps(traj.__dict__))
    broken = object.__new__(Trajectory)
    broken.__dict__.update(traj.__getstate__())
    with pytest.raises(AttributeError):
        broken.a(t)


def test_verification_measures_the_passive_residual_in_newton_metres(tiny):
    """Adding delta = 0.1 rad/s^2 to the passive joint's acceleration must make the check report
    a residual of m22 delta = (m2 lc2^2 + I2) delta = 8.46e-3 N m (rnea is linear in a), to 1e-6."""
    _, result = tiny
    traj = result.trajectory
    s = traj.sample(traj.knots)
    a = s.a.copy()
    a[:, 1] += 0.1
    bad = Trajectory.from_samples(
        s.t, s.q, s.v, a, s.u, joint_names=traj.joint_names, actuated=traj.actuated, B=traj.B
    )
    m2, lc2, I2 = 0.932, 0.237, 0.0322
    expected = (m2 * lc2**2 + I2) * 0.1
    residual = verify(bad, result.robot).max_passive_residual
    assert residual == pytest.approx(expected, abs=1e-6)


def test_csv_round_trip_reproduces_the_samples(tiny, tmp_path):
    """Float precision: the CSV holds repr(float), so reading it back gives the same numbers
    (up to the last ulps of the spline evaluated at its final breakpoint: 1e-14)."""
    _, result = tiny
    traj = result.trajectory
    times = traj.uniform_times(0.01)
    traj.to_csv(tmp_path / "t.csv", times)
    back = Trajectory.from_csv(tmp_path / "t.csv")
    a, b = traj.sample(times), back.sample(times)
    for name in ("t", "q", "v", "a", "tau", "u"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-14, atol=1e-14, err_msg=name)
    header = (tmp_path / "t.csv").read_text().splitlines()[0].split(",")
    assert header == [
        "t",
        "q_joint1",
        "q_joint2",
        "v_joint1",
        "v_joint2",
        "a_joint1",
        "a_joint2",
        "tau_joint1",
        "tau_joint2",
        "u_joint1",
    ]


def test_mcap_round_trip_and_metadata(tiny, tmp_path):
    _, result = tiny
    traj = result.trajectory
    times = traj.uniform_times(0.01)
    traj.to_mcap(tmp_path / "t.mcap", times, {"summary": {"json": json.dumps({"a": 1})}})
    back = Trajectory.from_mcap(tmp_path / "t.mcap")
    a, b = traj.sample(times), back.sample(times)
    for name in ("t", "q", "v", "a", "tau", "u"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-14, atol=1e-14, err_msg=name)
    assert _mcap.read_metadata(tmp_path / "t.mcap") == {"summary": {"json": '{"a": 1}'}}
    from mcap.reader import make_reader

    with (tmp_path / "t.mcap").open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = sorted(c.topic for c in summary.channels.values())
        assert topics == ["/joint_states", "/torques"]
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        assert summary.statistics.message_count == 2 * len(times)


@pytest.mark.slow  # two full solves (20-30 s): make test-fast stays under 3 minutes
def test_same_problem_gives_byte_identical_csv(tmp_path, capsys):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    assert main(["solve", str(path), "--out", str(tmp_path / "a"), "--quiet"]) == 0
    assert main(["solve", str(path), "--out", str(tmp_path / "b"), "--quiet"]) == 0
    capsys.readouterr()
    assert (tmp_path / "a" / "trajectory.csv").read_bytes() == (
        tmp_path / "b" / "trajectory.csv"
    ).read_bytes()
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    for key in (
        "status",
        "solver_status",
        "iterations",
        "build_time_s",
        "solve_time_s",
        "final_time",
        "cost",
        "max_abs_u",
        "max_passive_residual",
        "max_bound_violation",
    ):
        assert key in summary
    assert summary["status"] == "solved" and set(summary["max_abs_u"]) == {"joint1"}
    for png in ("angles", "velocities", "torques", "energy", "strobe"):
        assert (tmp_path / "a" / f"{png}.png").stat().st_size > 1000
    # the written file passes the independent check (10 ms samples, with the re-simulation)
    assert main(["check", str(tmp_path / "a" / "trajectory.csv"), "--problem", str(path)]) == 0


def test_failed_solve_exits_1_and_leaves_no_trajectory(tmp_path, capsys):
    """An iteration cap of 2 cannot converge: exit code 1, the summary says why, and a stale
    trajectory.csv from an earlier run is removed, never half-written."""
    data = json.loads(json.dumps(TINY))
    data["solver"] = {"max_iterations": 2}
    path = tmp_path / "fail.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    out.mkdir()
    (out / "trajectory.csv").write_text("stale")
    assert main(["solve", str(path), "--out", str(out), "--quiet"]) == 1
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "did not converge" in summary["reason"]
    assert not (out / "trajectory.csv").exists()
    assert not list(out.glob("*.tmp"))


def test_a_converged_plan_that_fails_verification_exits_1(tmp_path, capsys):
    """Issue 12, item 2: the NLP converges but its plan does not hold (8 intervals, no mesh
    refinement: the passive residual between the collocation points is far above the 1e-6 N m
    tolerance): `planner solve` exits 1, the summary is "failed" with the verification's figures,
    and no trajectory.csv is left. The same file refined (the default) is solved: the failure is
    the plan's, not the input's."""
    data = json.loads(json.dumps(TINY))
    data["transcription"] = {"method": "radau", "degree": 3, "intervals": 8, "mesh_refinement": None}
    path = tmp_path / "coarse.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["solve", str(path), "--out", str(out), "--quiet"]) == 1
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["solver_status"] == "Solve_Succeeded", summary["solver_status"]
    assert summary["status"] == "failed" and summary["reason"].startswith("verification failed"), summary[
        "reason"
    ]
    assert summary["max_passive_residual"] > 1e-6
    assert not (out / "trajectory.csv").exists()
    data["transcription"]["mesh_refinement"] = {"tolerance": 5e-7}
    path.write_text(yaml.safe_dump(data))
    assert main(["solve", str(path), "--out", str(tmp_path / "refined"), "--quiet"]) == 0


def test_csv_and_simulation_guesses(tiny, tmp_path):
    """A CSV trajectory (here the solution itself) and a simulated PD controller both seed the
    solve; from its own solution the NLP converges at once to the same cost (to 1e-9)."""
    problem, result = tiny
    result.trajectory.to_csv(tmp_path / "guess.csv", result.trajectory.uniform_times(0.005))
    data = json.loads(json.dumps(TINY))
    data["transcription"]["mesh_refinement"] = None  # off: compare the raw solves
    data["initial_guess"] = {"type": "csv", "path": "guess.csv"}
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(data))
    from_csv = plan(Problem.from_yaml(tmp_path / "p.yaml"))
    assert from_csv.solution.success
    data["initial_guess"] = {"type": "linear"}
    (tmp_path / "q.yaml").write_text(yaml.safe_dump(data))
    from_linear = plan(Problem.from_yaml(tmp_path / "q.yaml"))
    assert from_csv.solution.cost == pytest.approx(from_linear.solution.cost, rel=1e-9)
    assert from_csv.solution.iterations < from_linear.solution.iterations
    data["initial_guess"] = {"type": "simulation", "simulation": {"controller": "pd", "kp": 5.0, "kd": 1.0}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    from_sim = plan(Problem.from_yaml(tmp_path / "s.yaml"))
    assert from_sim.solution.success
    assert from_sim.solution.cost == pytest.approx(from_linear.solution.cost, rel=1e-6)
    assert from_sim.candidates[0].label == "simulation (pd)"
