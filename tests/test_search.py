"""The default global search of a minimum-time problem (issue 11): robot scales, random-path
starts, NaN-safe screening in worker processes, and the wall-time budget."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from planner.cli import main
from planner.errors import InputError, ProblemError
from planner.guesses import GuessRequest, guess_types, random_paths
from planner.guesses.random_paths import hopper, random_guesses, random_path
from planner.guesses.scales import robot_scales
from planner.ocp.guess import Guess
from planner.ocp.solve import uniform_fractions
from planner.planning import continuation_schedule, plan
from planner.planning.budget import ENVIRONMENT, Budget
from planner.planning.parallel import WORKERS_ENV, default_workers
from planner.planning.screening import AGREEMENT, coarse_problem, screen
from planner.planning.steps import ocp_solver
from planner.problem import Problem
from planner.robots import serial_chain
from planner.tasks import build_ocp, load_robot

MINIMAL = """
name: minimal_spong
robot:
  name: spong_acrobot
  joints:
    joint2: {effort_limit: 8.0}
task:
  kind: swing_up
  initial: {q: [pi, 0]}
  final: {q: [0, 0]}
objective: {time: 1.0, effort: 1.0e-3}
horizon: {T: free}
"""


def _task(text: str = MINIMAL, path=None):
    problem = Problem.from_text(text, path)
    return problem, build_ocp(problem, load_robot(problem))


def test_a_minimal_minimum_time_file_gets_the_random_path_search():
    """`initial_guess.type: auto` of a minimum-time problem is the random-path search (any task
    kind); of a fixed-time swing-up the rewinding guess; else the straight line."""
    problem = Problem.from_text(MINIMAL)
    assert guess_types(problem) == ["random"]
    fixed = Problem.from_text(
        MINIMAL.replace("time: 1.0, effort: 1.0e-3", "effort: 1.0").replace("T: free", "T: 3.0")
    )
    assert guess_types(fixed) == ["rewinding"]
    assert problem.transcription.mesh_refinement is not None  # refinement is on by default
    off = Problem.from_text(MINIMAL + "transcription: {mesh_refinement: null}\n")
    assert off.transcription.mesh_refinement is None


def test_scales_of_a_pendulum_are_its_analytic_period_and_holding_torque(tmp_path):
    """A single link (m = 0.7 kg, L = 0.4 m, lc = 0.25 m, I = 3e-3 kg m^2) hanging at rest: the
    period is 2 pi sqrt((m lc^2 + I) / (m g lc)) and the holding torque m g lc (to 1e-6
    relative); a horizontal-plane arm has no period (nothing restores it)."""
    m, L, lc, inertia, g = 0.7, 0.4, 0.25, 3e-3, 9.81
    serial_chain(1, m, L, lc, inertia, path=tmp_path / "pendulum.urdf", effort_limits=2.0)
    text = f"""
name: pendulum
robot: {{name: pendulum.urdf, gravity: {g}}}
task: {{kind: swing_up, initial: {{q: [pi]}}, final: {{q: [0]}}}}
objective: {{time: 1.0, effort: 1.0e-3}}
"""
    (tmp_path / "p.yaml").write_text(text)
    problem, task = _task(text, tmp_path / "p.yaml")
    scales = robot_scales(task)
    period = 2 * math.pi * math.sqrt((m * lc**2 + inertia) / (m * g * lc))
    assert scales.period == pytest.approx(period, rel=1e-6)
    assert scales.holding[0] == pytest.approx(m * g * lc, rel=1e-6)
    assert scales.energy == pytest.approx(2 * m * g * lc, rel=1e-9)
    assert scales.torque[0] == 2.0
    planar = serial_chain(2, 1.0, 1.0, 0.5, 0.1, planar=True, path=tmp_path / "planar.urdf")
    assert planar
    text = """
name: planar
robot: {name: planar.urdf, actuated: [joint1]}
task: {kind: rest_to_rest, initial: {q: [0, 0]}, final: {q: [1, 0]}}
objective: {time: 1.0}
"""
    (tmp_path / "q.yaml").write_text(text)
    _, planar_task = _task(text, tmp_path / "q.yaml")
    assert robot_scales(planar_task).period is None


def _assert_ends_and_velocities(guess: Guess, task) -> None:
    """The guess's angles at t = 0 and T are the boundary angles (1e-12), and its velocity is the
    time derivative of its angles (central differences, 1e-6)."""
    ends = guess.state(np.array([0.0, guess.T]))
    assert np.allclose(ends[0, :2], task.x0_guess[:2], atol=1e-12)
    assert np.allclose(ends[1, :2], task.xT_guess[:2], atol=1e-12)
    t = np.linspace(0.1, 0.9, 9) * guess.T
    h = 1e-6 * guess.T
    dq = (guess.state(t + h)[:, :2] - guess.state(t - h)[:, :2]) / (2 * h)
    assert np.allclose(dq, guess.state(t)[:, 2:], atol=1e-6 * max(1.0, np.abs(dq).max()))


def test_random_paths_meet_the_boundary_states_with_consistent_velocities():
    """Each random path starts and ends exactly at the boundary states (to 1e-12), at rest, and
    its velocity is the time derivative of its angles (central differences, 1e-6)."""
    problem, task = _task()
    guesses, scales = random_guesses(GuessRequest(problem, task))
    assert len(guesses) > problem.initial_guess.random.starts  # the plain paths and the turned copies
    lo, hi = (f * scales.horizon for f in problem.initial_guess.random.horizons)
    for guess in guesses:
        assert lo * (1 - 1e-12) <= guess.T <= hi * (1 + 1e-12)
        _assert_ends_and_velocities(guess, task)
    # a damaged path (amplitudes that do not vanish at the ends) is caught by the same check
    bad = random_path(task.x0_guess, task.xT_guess, 3.0, np.ones((2, 2)), task.ocp.nu, "bad")
    bent = Guess(lambda t: bad.state(t) + 0.1, bad.control, bad.T)
    assert not np.allclose(bent.state(np.array([0.0]))[0, :2], task.x0_guess[:2], atol=1e-12)


def test_a_share_of_the_random_paths_turns_a_free_joint_around_and_back():
    """The fastest swing-ups of the zoo's Acrobots turn the elbow a revolution and back (the
    reference optima reach q2 = -7.0 rad on realaigym_acrobot, -9.1 rad on acrobot_unit). For a
    share ``initial_guess.random.revolutions`` (0.5) of the plain starts, those whose drawn joint
    is not the base, a copy that adds to that joint a bump of pi to 3 pi rad follows the plain
    starts, which stay those of ``revolutions: 0`` bit for bit. A joint whose position limits are
    less than 4 pi apart is never turned."""
    problem, task = _task()
    guesses, _ = random_guesses(GuessRequest(problem, task))
    plain_problem = Problem.from_text(MINIMAL + "initial_guess: {random: {revolutions: 0}}\n")
    plain, _ = random_guesses(GuessRequest(plain_problem, task))
    starts = problem.initial_guess.random.starts
    assert len(plain) == starts
    s = np.linspace(0.0, 1.0, 401)
    for guess, base in zip(guesses[:starts], plain, strict=True):
        assert guess.T == base.T and guess.label == base.label
        assert np.array_equal(guess.state(s * guess.T), base.state(s * base.T))
    copies = guesses[starts:]
    assert 0.1 * starts <= len(copies) <= 0.6 * starts, len(copies)  # 0.5 x 1/2 x 16 = 4 expected, 5 here
    by_label = {g.label.rsplit(")", 1)[0]: g for g in plain}
    turned: dict[int, int] = {}
    for copy in copies:
        assert "around" in copy.label
        base = by_label[copy.label.split(", joint")[0]]
        assert copy.T == base.T
        dq = copy.state(s * copy.T)[:, :2] - base.state(s * base.T)[:, :2]
        joint = int(np.argmax(np.abs(dq).max(axis=0)))
        assert np.abs(dq[:, 1 - joint]).max() == 0.0, copy.label
        assert math.pi * (1 - 1e-9) <= np.abs(dq[:, joint]).max() <= 3 * math.pi * (1 + 1e-9), copy.label
        turned[joint] = turned.get(joint, 0) + 1
    assert set(turned) == {1}, turned  # the elbow; the base is not turned
    # joint 2 limited to [-3, 3] rad: no joint but the base may turn, so no copies
    limited = MINIMAL.replace("{effort_limit: 8.0}", "{effort_limit: 8.0, position_limits: [-3, 3]}")
    problem, task = _task(limited)
    assert len(random_guesses(GuessRequest(problem, task))[0]) == starts


PAA_TO_POINT = """
name: paa_to_point
robot: {name: planar_paa}
task:
  kind: rest_to_rest
  initial: {q: [0, 0, 0], v: 0}
  final: {v: 0, end_effector: {frame: tip, position: [1.7, -1.2, free]}}
objective: {effort: 1.0}
horizon: {T: 5.0}
"""


def test_the_random_screening_runs_one_default_effort_step():
    """Each continuation start of the random-path screening (every other start; the others solve
    the objective alone) is solved as the fixed-horizon minimum-effort solve, one effort step (0.1)
    and the objective (``random.effort_steps: 1``); measured when every start ran it: the default
    continuation's second step (0.01) mostly ran into the iteration limit: without it Spong's plan
    takes 9 % fewer iterations (means of 9 runs: 1684 against 1855). With no effort step at all
    the starts were cheaper but fragile: perturbed at rounding level, 3 of 8 seeds of Spong's
    plan needed 12-14 starts to agree instead of 8. A file's own
    ``continuation.effort_weights`` stay whatever the count."""
    problem, task = _task()
    fixed = {"time": 0.0, "effort": 1.0, "energy": 0.0}

    def weights(p, n=None):
        return [step.weights for step in continuation_schedule(p, effort_steps=n).steps]

    assert weights(problem) == [fixed, {"effort": 0.1}, {"effort": 0.01}, {}]
    assert weights(problem, 1) == [fixed, {"effort": 0.1}, {}]
    assert weights(problem, 0) == [fixed, {}]
    own = Problem.from_text(MINIMAL + "continuation: {effort_weights: [0.05]}\n")
    assert weights(own, 0) == [fixed, {"effort": 0.05}, {}]
    from planner.guesses import PROVIDERS

    assert PROVIDERS["random"].provide(GuessRequest(problem, task)).screening["effort_steps"] == 1
    two = Problem.from_text(MINIMAL + "initial_guess: {random: {effort_steps: 2}}\n")
    assert PROVIDERS["random"].provide(GuessRequest(two, task)).screening["effort_steps"] == 2


def test_the_guesses_of_a_free_final_configuration_put_the_end_effector_on_its_target():
    """A rest-to-rest task to an end-effector point leaves the final angles free. The guesses
    (random paths, the straight line) end at a configuration whose tip is on the target (1e-9 m,
    Pinocchio's frame placement), not at q = 0, which would send every path back to the start.
    Final angles with bounds of their own keep the middle of their bounds; a target out of reach
    leaves the guess at q = 0 (the OCP's constraint still holds the target)."""
    problem, task = _task(PAA_TO_POINT)
    robot = task.robot
    qT = task.xT_guess[: robot.nq]
    tip = robot.frame_placement_numeric(qT, "tip")[0]
    assert np.linalg.norm(tip[:2] - [1.7, -1.2]) <= 1e-9, tip
    assert np.array_equal(task.xT_guess[robot.nq :], np.zeros(robot.nv))
    path = random_guesses(GuessRequest(problem, task))[0][0]
    assert np.allclose(path.state(np.array([path.T]))[0, : robot.nq], qT, atol=1e-12)
    bounded = PAA_TO_POINT.replace("final: {v: 0,", "final: {q: {joint1: {min: -1.1, max: -0.9}}, v: 0,")
    _, task = _task(bounded)
    assert task.xT_guess[0] == pytest.approx(-1.0, abs=1e-15)
    tip = task.robot.frame_placement_numeric(task.xT_guess[:3], "tip")[0]
    assert np.linalg.norm(tip[:2] - [1.7, -1.2]) <= 1e-9, tip
    _, far = _task(PAA_TO_POINT.replace("[1.7, -1.2, free]", "[10.0, 10.0, free]"))
    assert np.array_equal(far.xT_guess, np.zeros(2 * robot.nq))


def test_screening_discards_and_counts_starts_that_evaluate_to_nan():
    """A start whose evaluation gives NaN or Inf (here a path with 1e200 rad amplitudes) is
    discarded and counted as non-finite in the summary; a sound start beside it still converges
    and is the one kept."""
    problem, task = _task()
    good = random_guesses(GuessRequest(problem, task))[0][2]
    huge = random_path(task.x0_guess, task.xT_guess, 3.0, np.full((2, 2), 1e200), task.ocp.nu, "huge")
    kept, record = screen(
        problem, task, [huge, good], continuation_schedule(problem), overrides={"intervals": 30}
    )
    counts = record.counts
    assert counts == {"screened": 2, "converged": 1, "failed": 0, "non_finite": 1}, record.rows
    assert record.kept == [good.label]
    assert record.summary()["counts"]["non_finite"] == 1


@pytest.mark.slow
def test_screening_in_worker_processes_equals_screening_in_this_process():
    """The starts solved by a pool of 2 spawned workers give the same statuses, costs and
    horizons as in this process (to 1e-9 relative: the same NLP, rebuilt from the problem), also
    with the coarse NLP scaled by the robot (``random.scaling: robot``), and so do the basin hops
    after them (rounds of ``hop_round`` hops from one centre)."""
    problem, task = _task()
    guesses = random_guesses(GuessRequest(problem, task))[0][:4]
    schedule = continuation_schedule(problem)
    overrides = {"intervals": 30, "min_starts": 4, "agree": 4}
    _, serial = screen(problem, task, guesses, schedule, overrides=overrides)
    _, pooled = screen(problem, task, guesses, schedule, overrides=overrides, workers=2)
    assert pooled.workers == 2 and serial.workers == 1
    assert [r["status"] for r in pooled.rows] == [r["status"] for r in serial.rows]
    for a, b in zip(serial.rows, pooled.rows, strict=True):
        assert b["cost"] == pytest.approx(a["cost"], rel=1e-9)
        assert b["T"] == pytest.approx(a["T"], rel=1e-9)
    # the agreement rule is applied after each batch of results (``batch``), in this process as
    # in the pool (fed ahead of the batch being read): a stop by agreement reads the starts in
    # order up to the end of the batch where the rule first holds (here: one converged start),
    # whatever the number of workers; the pool cancels (or leaves unread) the starts behind them
    more = random_guesses(GuessRequest(problem, task))[0][:8]
    for batch in (1, 2):
        early = {"intervals": 30, "min_starts": 1, "agree": 1, "batch": batch}
        _, serial = screen(problem, task, more, schedule, overrides=early)
        _, pooled = screen(problem, task, more, schedule, overrides=early, workers=2)
        first = next(i for i, r in enumerate(serial.rows) if r["success"])
        read = batch * (first // batch + 1)
        assert len(serial.rows) == len(pooled.rows) == read < len(more), (batch, first)
        assert [r["label"] for r in pooled.rows] == [g.label for g in more[:read]]
        assert [r["status"] for r in serial.rows] == [r["status"] for r in pooled.rows]
        assert (serial.batch, pooled.batch, serial.workers, pooled.workers) == (batch, batch, 1, 2)
    # the coarse NLP scaled by the robot: the workers scale it as this process does
    scaled = {**overrides, "scaling": "robot"}
    _, serial = screen(problem, task, guesses[:2], schedule, overrides=scaled)
    _, pooled = screen(problem, task, guesses[:2], schedule, overrides=scaled, workers=2)
    assert pooled.transcription == serial.transcription == "radau degree 3, N = 30, scaled by the robot"
    for a, b in zip(serial.rows, pooled.rows, strict=True):
        assert (b["status"], b["iterations"]) == (a["status"], a["iterations"])
        assert b["cost"] == pytest.approx(a["cost"], rel=1e-9)
    # basin hops run in rounds of ``hop_round`` from one centre: the same hops in this process
    # and in the pool, whatever the number of workers
    hopping = {**overrides, "agree": 5, "hops": 8, "hop_patience": 8, "hop_round": 2}
    hop = random_paths.hopper(task, problem.initial_guess.random)
    _, serial = screen(problem, task, guesses[:2], schedule, overrides=hopping, hop=hop)
    _, pooled = screen(problem, task, guesses[:2], schedule, overrides=hopping, hop=hop, workers=2)
    assert len(serial.hops) == 8 and [r["label"] for r in pooled.hops] == [r["label"] for r in serial.hops]
    for a, b in zip(serial.hops, pooled.hops, strict=True):
        assert (b["status"], b["improved"]) == (a["status"], a["improved"])
        assert b["cost"] == pytest.approx(a["cost"], rel=1e-9)


def test_planner_workers_sets_the_processes_of_auto_and_a_bad_value_is_refused(monkeypatch, tmp_path, capsys):
    """``$PLANNER_WORKERS`` replaces the cores as the worker processes of ``auto`` (the test suite
    sets 1: pytest-xdist runs one test per core already); unset, ``auto`` is the usable cores (at
    most 8). Damaged: 0, a negative or a word is an input error naming the variable, and
    ``planner solve`` exits 2 with that one line."""
    monkeypatch.setenv(WORKERS_ENV, "3")
    assert default_workers() == 3
    monkeypatch.delenv(WORKERS_ENV)
    assert default_workers() == max(1, min(8, len(os.sched_getaffinity(0))))
    for bad in ("0", "-2", "two"):
        monkeypatch.setenv(WORKERS_ENV, bad)
        with pytest.raises(InputError, match=rf"\$PLANNER_WORKERS: expected a whole number .* got '{bad}'"):
            default_workers()
    path = tmp_path / "minimal.yaml"
    path.write_text(MINIMAL)
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "planner: error: $PLANNER_WORKERS: expected a whole number of worker processes >= 1, got 'two'"
    ]
    assert not (tmp_path / "out").exists()


def test_the_compiled_screening_nlp_takes_the_interpreted_path_to_the_last_bit(monkeypatch):
    """The screening's NLP functions compiled as C (``SolverSettings.codegen``: no fast-math, no
    contraction into fused multiply-adds) give IPOPT the same iterates as CasADi's virtual
    machine: over the whole continuation schedule the same statuses, iteration counts and
    solution, bit for bit. The equality can fail: a start 1e-12 relative away from the same guess
    ends on other bits. ``PLANNER_CODEGEN=0`` keeps the functions interpreted."""
    problem, task = _task()
    coarse = coarse_problem(problem, intervals=30)
    schedule, fractions = continuation_schedule(problem), uniform_fractions(30)
    interpreted = ocp_solver(coarse, task)
    compiled = ocp_solver(coarse, task, codegen=True)
    disc, solver, _ = compiled.solver(fractions)
    assert solver.compiled and not interpreted.solver(fractions)[1].compiled
    guess = random_guesses(GuessRequest(problem, task))[0][0]
    w0 = disc.guess(guess.state, guess.control, guess.T)
    a = interpreted.solve(w0, fractions, schedule)
    b = compiled.solve(w0, fractions, schedule)
    assert a.success, a.result.status
    assert (b.result.status, b.iterations) == (a.result.status, a.iterations)
    assert np.array_equal(b.result.w, a.result.w)
    nudged = compiled.solve(w0 * (1 + 1e-12), fractions, schedule)
    assert not np.array_equal(nudged.result.w, a.result.w)
    monkeypatch.setenv("PLANNER_CODEGEN", "0")
    assert not ocp_solver(coarse, task, codegen=True).solver(fractions)[1].compiled


def _compile_after(barrier, cache: str) -> tuple[int, str]:
    """(compiler runs, library path) of one process compiling a function once the barrier opens."""
    import casadi as ca

    from planner import codegen

    os.environ["PLANNER_CACHE_DIR"] = cache
    runs = []
    real = codegen.subprocess.run
    codegen.subprocess.run = lambda *a, **k: runs.append(1) or real(*a, **k)
    x = ca.SX.sym("x", 40)
    f = ca.Function("f", [x], [ca.sumsqr(ca.sin(x) * ca.cos(x[::-1]))])
    barrier.wait()
    library = codegen.compile_library([f], "lockcheck", codegen.EXACT_FLAGS)
    return len(runs), str(library)


@pytest.mark.skipif(sys.platform == "win32", reason="fcntl locks (Windows compiles one copy per process)")
def test_processes_that_need_the_same_library_compile_it_once(tmp_path):
    """The workers of a screening build the same coarse NLP at the same moment: the first compiles
    its library (about 2 s for Spong's, 7 s for book 4.4's), the others wait for it and load the
    same file instead of compiling copies. Three forked processes released by one barrier: one
    compiler run in all, one library path. Without the lock each process finds no library and
    compiles (three runs): the check fails then."""
    import multiprocessing

    context = multiprocessing.get_context("fork")
    with context.Manager() as manager:
        barrier = manager.Barrier(3)
        with context.Pool(3) as pool:
            results = pool.starmap(_compile_after, [(barrier, str(tmp_path / "cache"))] * 3)
    assert sum(runs for runs, _ in results) == 1, results
    assert len({path for _, path in results}) == 1 and Path(results[0][1]).is_file()


def test_a_spent_time_budget_stops_the_plan_with_its_reason():
    """With a 2 s budget the plan stops starting solves once the budget is spent, finishes within
    a minute, and says so (reason and summary); the environment's budget is read and checked."""
    problem = Problem.from_text(MINIMAL + "initial_guess: {random: {workers: 1}}\n")
    started = time.perf_counter()
    result = plan(problem, time_budget=2.0)
    elapsed = time.perf_counter() - started
    assert elapsed < 60.0
    summary = result.summary()
    assert summary["time_budget"]["seconds"] == 2.0
    assert summary["time_budget"]["spent"] is True
    # the screening ran each start through one default effort step (random.effort_steps: 1)
    assert [step["weights"] for step in summary["screening"]["schedule"]] == [
        {"time": 0.0, "effort": 1.0, "energy": 0.0},
        {"effort": 0.1},
        {},
    ]
    assert "time budget of 2 s spent" in result.reason
    assert summary["screening"]["counts"]["screened"] < problem.initial_guess.random.starts


def test_the_budget_comes_from_the_caller_the_file_or_the_environment(monkeypatch):
    """Caller over problem file over PLANNER_TIME_BUDGET; a budget that is not a positive number
    is refused naming where it came from."""
    problem = Problem.from_text(MINIMAL + "solver: {time_budget: 30}\n")
    monkeypatch.setenv(ENVIRONMENT, "100")
    assert Budget.of(problem, 5.0).seconds == 5.0
    assert Budget.of(problem).seconds == 30.0
    assert Budget.of(Problem.from_text(MINIMAL)).seconds == 100.0
    monkeypatch.setenv(ENVIRONMENT, "soon")
    with pytest.raises(ProblemError, match="PLANNER_TIME_BUDGET: expected a number of seconds"):
        Budget.of(Problem.from_text(MINIMAL))
    with pytest.raises(ProblemError, match="time budget: expected a positive number"):
        Budget.of(problem, -1.0)
    limited = Budget.of(problem, 5.0).limit(problem)
    assert 0 < limited.solver.options["max_wall_time"] <= 5.0
    assert "max_wall_time" not in problem.solver.options


def test_cli_time_budget_is_validated(tmp_path):
    """`planner solve --time-budget -1` exits 2 with one line naming the option."""
    path = tmp_path / "p.yaml"
    path.write_text(MINIMAL)
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "planner.cli",
            "solve",
            str(path),
            "--time-budget",
            "-1",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
    assert "time-budget" in run.stderr or "time_budget" in run.stderr


def test_a_script_without_a_main_guard_can_plan_in_worker_processes(tmp_path):
    """A user's plain script (no ``if __name__ == "__main__"``) plans with the screening in worker
    processes: the workers do not re-import it (as "spawn" would, and fail)."""
    (tmp_path / "p.yaml").write_text(
        MINIMAL + "initial_guess: {random: {starts: 2, min_starts: 2, workers: 2}}\n"
    )
    script = tmp_path / "user_script.py"
    script.write_text(
        "from planner import Problem, plan\n"
        f"result = plan(Problem.from_yaml({str(tmp_path / 'p.yaml')!r}))\n"
        "print('screened', result.summary()['screening']['counts']['screened'], 'workers', "
        "result.summary()['screening']['workers'])\n"
    )
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "screened 2 workers 2" in run.stdout


@pytest.mark.slow
def test_the_sequential_stage_targets_run_once_per_inputs_in_a_process():
    """Book 4.3's sequential stage targets (a multistart of least squares, about 1 s of CPU per
    stage order) depend neither on the horizon nor on the mesh: a second request of the same
    problem with another horizon guess and mesh reuses them (the same object). A robot whose
    second link is longer with the same inertias (one joint placement moved: a key of inertias
    alone missed it) or another end point computes them again, and finds other targets."""
    from planner.guesses import passive_path as pp
    from planner.guesses.base import robot_content
    from planner.robot import Robot

    p = Problem.from_yaml("problems/book_4_3_planar_paa.yaml")
    stages = p.initial_guess.passive_path.stages
    pp._TARGETS.clear()
    first = pp.stage_targets(build_ocp(p, load_robot(p)), stages, starts=8)
    q = p.model_copy(deep=True)
    q.horizon.guess, q.transcription.intervals = 5.0, 37
    assert pp.stage_targets(build_ocp(q, load_robot(q)), stages, starts=8) == first
    assert len(pp._TARGETS) == 1
    (cached,) = pp._TARGETS.values()
    pp.stage_targets(build_ocp(q, load_robot(q)), stages, starts=8)
    assert next(iter(pp._TARGETS.values())) is cached
    robot = load_robot(p)
    urdf = Path(robot.source_dir) / "planar_paa.urdf"
    text = urdf.read_text()
    assert text.count('<origin xyz="0 1.2 0" rpy="0 0 0"/>') == 1
    limits = dict(zip(robot.actuated, map(float, robot.effort_limit), strict=True))

    def from_text(urdf_text: str) -> Robot:
        return Robot.from_urdf(
            urdf_text, robot.actuated, gravity=robot.model.gravity.linear, effort_limit=limits
        )

    assert robot_content(from_text(text)) == robot_content(robot)  # all else equal
    longer = from_text(text.replace('<origin xyz="0 1.2 0"', '<origin xyz="0 1.3 0"'))
    other = pp.stage_targets(build_ocp(p, longer), stages, starts=8)
    assert len(pp._TARGETS) == 2 and other != first
    moved = p.model_copy(deep=True)
    moved.task.final.end_effector.position[1] += 0.1
    pp.stage_targets(build_ocp(moved, load_robot(moved)), stages, starts=8)
    assert len(pp._TARGETS) == 3


def test_the_rewinding_search_runs_once_per_inputs_in_a_process():
    """The rewinding search (book 3.2's mu sweep, about 20 s of CPU) does not depend on the
        transcription: a second plan of the same problem on another mesh reuses it (same mu, t_d and
        guess, to the bit), and a change of its inputs (the robot's physics, here a caller's robot with
    joint damping; the settings, here mu_max) runs it again."""
    from planner.guesses import rewinding as rw

    p = Problem.from_yaml("problems/book_3_2_rewinding_acrobot.yaml")
    p.initial_guess.rewinding.mu_step = 2e-4  # 10 grid points: a fast sweep, the same code
    task = build_ocp(p, load_robot(p))
    said: list[str] = []
    first = rw.provide(GuessRequest(p, task, said.append))
    q = p.model_copy(deep=True)
    q.transcription.intervals = 37
    second = rw.provide(GuessRequest(q, build_ocp(q, load_robot(q)), said.append))
    assert any("reused" in line for line in said), said
    a, b = first.record["rewinding"], second.record["rewinding"]
    assert a is b and a.mu == b.mu and a.t_d == b.t_d
    np.testing.assert_array_equal(
        first.guesses[0].state(np.linspace(0, a.t_d, 7)), second.guesses[0].state(np.linspace(0, a.t_d, 7))
    )
    # the same problem with a caller's robot of other physics (joint-2 damping): searched again
    damped = load_robot(p).with_options(damping={"joint2": 0.01})
    said.clear()
    other = rw.provide(GuessRequest(p, build_ocp(p, damped), said.append))
    assert not any("reused" in line for line in said) and other.record["rewinding"] is not a
    r = p.model_copy(deep=True)
    r.initial_guess.rewinding.mu_max = 0.0028
    said.clear()
    third = rw.provide(GuessRequest(r, build_ocp(r, load_robot(r)), said.append))
    assert not any("reused" in line for line in said) and third.record["rewinding"] is not a


def test_basin_hops_keep_the_boundary_states_and_turn_a_free_joint_once_around():
    """A basin hop (``random_paths.hopper``) of a coarse solution: the same boundary angles
    (1e-12), velocities the time derivative of its angles (1e-6), a horizon within
    exp(+-1.25) of the centre's (5 standard deviations), the same hop for the same index, and for
    a share ``hop_revolutions`` (0.3) of the hops one revolution added to the elbow (its peak
    2 pi to 1e-9 rad, seen on 401 samples to 1e-3), never to the base. The horizon stays within
    the problem's bounds and is kept where the problem fixes it. A joint limited to less than 4 pi
    is never turned."""
    problem, task = _task()
    spec = problem.initial_guess.random.model_copy(update={"hop_amplitudes": (1e-12, 1e-12)})
    centre = random_guesses(GuessRequest(problem, task))[0][2]
    hop = hopper(task, spec)
    s = np.linspace(0.0, 1.0, 401)
    turned = 0
    for index in range(40):
        moved = hop(centre, index)
        assert moved.label == hop(centre, index).label
        assert np.array_equal(moved.state(s * moved.T), hop(centre, index).state(s * moved.T))
        assert math.exp(-1.25) <= moved.T / centre.T <= math.exp(1.25)
        _assert_ends_and_velocities(moved, task)
        change = moved.state(s * moved.T)[:, :2] - centre.state(s * centre.T)[:, :2]
        assert np.abs(change[:, 0]).max() <= 1e-9, moved.label
        if "around" in moved.label:
            turned += 1
            # the bump's top lies between the 401 samples: at most 2 pi, within 1e-3 of it
            assert 2 * math.pi * (1 - 1e-3) <= np.abs(change[:, 1]).max() <= 2 * math.pi + 1e-9, moved.label
        else:
            assert np.abs(change[:, 1]).max() <= 1e-9, moved.label
    assert 4 <= turned <= 20, turned  # 0.3 x 40 = 12 expected
    # the horizon stays within the problem's bounds (here at most 30 s), and fixed where it is fixed
    late = Guess(centre.state, centre.control, 29.0, "late")
    assert max(hop(late, i).T for i in range(40)) == task.ocp.T_bounds[1] == 30.0
    _, fixed = _task(MINIMAL.replace("time: 1.0, effort: 1.0e-3", "effort: 1.0").replace("T: free", "T: 3.0"))
    assert {hopper(fixed, spec)(centre, i).T for i in range(10)} == {centre.T}
    limited = MINIMAL.replace("{effort_limit: 8.0}", "{effort_limit: 8.0, position_limits: [-3, 3]}")
    problem, task = _task(limited)
    assert not any("around" in hopper(task, spec)(centre, i).label for i in range(40))


def test_basin_hopping_runs_after_starts_that_do_not_agree_and_lowers_the_cost():
    """Screening with hops (``random.hops``, ``hop_patience``): when the starts do not agree, the
    best coarse solution is perturbed and re-solved; a hop whose cost is more than 1e-4 below the
    centre's becomes the centre (every improved hop is below the one before it), hopping stops
    after ``hop_patience`` hops in a row without a gain (or at ``hops``), and the kept best is the
    best of the starts and the hops. From one start of Spong's Acrobot (a slow basin) the hops
    reach a lower cost. With ``hops: 0``, or when the starts agree, there are no hops."""
    problem, task = _task()
    provided = random_paths.provide(GuessRequest(problem, task))
    starts = provided.guesses[:1]
    schedule = continuation_schedule(problem, effort_steps=1)
    overrides = {
        "intervals": 30,
        "max_iterations": 150,
        "min_starts": 1,
        "agree": 2,
        "hops": 24,
        "hop_patience": 8,
    }
    kept, record = screen(problem, task, starts, schedule, overrides=overrides, hop=provided.hop)
    start_cost = record.rows[0]["cost"]
    assert record.rows[0]["success"], record.rows
    hops = record.hops
    assert 8 <= len(hops) <= 24, len(hops)
    centre = start_cost
    for row in hops:
        if row["improved"]:
            assert row["success"] and row["cost"] < centre - 1e-4 * max(1.0, centre), row
            centre = row["cost"]
    gains = [i for i, row in enumerate(hops) if row["improved"]]
    assert gains, [(r["status"], r["cost"]) for r in hops]  # the hops found a better basin
    assert len(hops) == 24 or len(hops) - 1 - gains[-1] == 8  # stopped by patience, else at the cap
    best = min([start_cost] + [r["cost"] for r in hops if r["success"]])
    assert centre < start_cost and best == pytest.approx(centre, rel=1e-4)  # a hop within 1e-4 is no gain
    assert kept[0].info["coarse_T"] == pytest.approx(
        min((r for r in hops if r["success"]), key=lambda r: r["cost"])["T"]
    )
    summary = record.summary()["hop_counts"]
    assert summary == {
        "hops": len(hops),
        "converged": sum(r["success"] for r in hops),
        "improved": len(gains),
    }
    _, none = screen(problem, task, starts, schedule, overrides={**overrides, "hops": 0}, hop=provided.hop)
    assert none.hops == [] and [r["cost"] for r in none.rows] == [r["cost"] for r in record.rows]
    _, agreed = screen(problem, task, starts, schedule, overrides={**overrides, "agree": 1}, hop=provided.hop)
    assert agreed.hops == []


def test_a_warm_solve_from_a_screened_guess_that_runs_long_gives_way_to_the_cold_solve(monkeypatch):
    """A screened guess (a converged coarse solution) is solved warm on the fine mesh within
    ``pipeline.WARM_ITERATIONS`` (500) iterations, and cold when that fails: one of acrobot_large's
    kept basins wandered 3000 iterations (80 s) to T = 29 s warm where its cold solve converged in
    65. Here the limit is 1 iteration: every warm solve of Spong's screened guesses stops at it,
    the cold solve follows, and the plan is solved. With the default limit the warm solves of the
    kept guesses converge: the first calls are warm and succeed."""
    from planner.ocp import solve as solve_module
    from planner.planning import pipeline

    calls = []
    original = solve_module.OCPSolver.solve

    def spy(self, guess, fractions, schedule=None, *, warm=False, groups=None):
        solution = original(self, guess, fractions, schedule, warm=warm, groups=groups)
        if "screening" not in self.label:  # the fine solves: the candidates', then the refinement's
            calls.append((warm, solution.success, solution.iterations))
        return solution

    monkeypatch.setattr(solve_module.OCPSolver, "solve", spy)
    problem = Problem.from_text(MINIMAL)
    result = plan(problem)
    assert result.solved, result.reason
    kept = len(result.screening.kept)
    assert all(warm and ok for warm, ok, _ in calls[:kept]), calls
    calls.clear()
    monkeypatch.setattr(pipeline, "WARM_ITERATIONS", 1)
    result = plan(problem)
    assert result.solved, result.reason
    assert len(result.screening.kept) == kept
    assert [(warm, iterations) for warm, _, iterations in calls[0 : 2 * kept : 2]] == [(True, 1)] * kept, (
        calls
    )
    assert all(not warm and ok for warm, ok, _ in calls[1 : 2 * kept : 2]), calls


def test_the_starts_alternate_between_the_continuation_and_the_objective_alone():
    """``random.start_solve: alternate`` (the default): the odd starts (1st, 3rd, ...) run the
    continuation (the fixed-horizon minimum-effort solve, one effort step, the objective: 3
    solves), the even ones the objective alone (1 solve: on the zoo's strong robots as good and a
    third of the cost; the weak ones need the continuation's pumping swings); a turned copy is
    solved as its plain start is. The screening records the kind and the solves of each start.
    ``objective`` and ``continuation`` make every start one kind."""
    problem, task = _task()
    guesses, _ = random_guesses(GuessRequest(problem, task))
    starts = problem.initial_guess.random.starts
    assert [g.info["solve"] for g in guesses[:starts]] == ["continuation", "objective"] * (starts // 2)
    plain = {g.label.rsplit(")", 1)[0]: g for g in guesses[:starts]}
    assert len(guesses) > starts
    for copy in guesses[starts:]:
        assert copy.info["after_agreement"], copy.label
        assert copy.info["solve"] == plain[copy.label.split(", joint")[0]].info["solve"], copy.label
    assert not any(g.info.get("after_agreement") for g in guesses[:starts])
    for kind in ("objective", "continuation"):
        one = Problem.from_text(MINIMAL + f"initial_guess: {{random: {{start_solve: {kind}}}}}\n")
        assert {g.info["solve"] for g in random_guesses(GuessRequest(one, task))[0]} == {kind}
    schedule = continuation_schedule(problem, effort_steps=1)
    overrides = {"intervals": 30, "min_starts": 2, "agree": 3}
    _, record = screen(problem, task, guesses[:2], schedule, overrides=overrides)
    assert [(r["solve"], r["steps"]) for r in record.rows] == [("continuation", 3), ("objective", 1)]


def test_the_guesses_marked_to_follow_agreement_are_screened_after_the_starts_agree():
    """Once ``agree`` starts have reached the best cost, the plain starts left are dropped
    (``stopped_early``), but the guesses marked ``info["after_agreement"]`` (the turned copies:
    on acrobot_tiny_strong 6 of the first 8 starts agreed on T = 1.07 s, and a copy that turns the
    elbow reached the basin of T* = 0.77 s) are still screened. Unmarked, the same copy is dropped
    with the others."""
    problem, task = _task()
    guesses = random_guesses(GuessRequest(problem, task))[0]
    good = guesses[2]
    twin = Guess(good.state, good.control, good.T, "twin")  # the same start: it agrees
    marked = next(g for g in guesses if g.info.get("after_agreement"))
    unmarked = Guess(marked.state, marked.control, marked.T, "unmarked copy")
    schedule = continuation_schedule(problem, effort_steps=1)
    overrides = {"intervals": 30, "min_starts": 2, "agree": 2}
    order = [good, twin, guesses[3], unmarked, marked]
    _, record = screen(problem, task, order, schedule, overrides=overrides)
    assert record.rows[0]["success"] and record.rows[1]["cost"] == record.rows[0]["cost"]
    assert [r["label"] for r in record.rows] == [good.label, "twin", marked.label]
    assert record.stopped_early
    _, unmarked_only = screen(problem, task, order[:4], schedule, overrides=overrides)
    assert [r["label"] for r in unmarked_only.rows] == [good.label, "twin"]
    _, all_of_them = screen(problem, task, order, schedule, overrides={**overrides, "agree": 9})
    assert len(all_of_them.rows) == 5 and not all_of_them.stopped_early


def test_hops_after_starts_that_agree_test_the_agreement():
    """After starts that agreed, ``hop_check`` hops test the agreement (a wide basin can gather
    several starts and still not be the best); without a gain in them hopping stops there, a gain
    of more than the agreement's 1e-3 relative turns them into the usual chain of
    ``hop_patience`` (a smaller one, the same basin a shade lower, only starts another
    ``hop_check``: tests/test_search.py's next test). ``hop_check: 0``: no hops after
    agreement."""
    problem, task = _task()
    provided = random_paths.provide(GuessRequest(problem, task))
    start = provided.guesses[0]
    twin = Guess(start.state, start.control, start.T, "twin")
    schedule = continuation_schedule(problem, effort_steps=1)
    overrides = {"intervals": 30, "min_starts": 2, "agree": 2, "hops": 30, "hop_patience": 6}
    _, record = screen(
        problem, task, [start, twin], schedule, overrides={**overrides, "hop_check": 3}, hop=provided.hop
    )
    assert record.rows[0]["success"] and record.rows[1]["cost"] == record.rows[0]["cost"]
    gains = [i for i, row in enumerate(record.hops) if row["improved"]]
    # Spong's start 1 is a slow basin: the check finds a better one
    assert gains and gains[0] < 3, [(r["status"], r["cost"]) for r in record.hops]
    best, refuted = record.rows[0]["cost"], False
    for row in record.hops:
        if row["improved"]:
            refuted = refuted or best - row["cost"] > AGREEMENT * max(1.0, abs(best))
            best = row["cost"]
    assert refuted  # by more than the agreement's 1e-3: the chain goes on for hop_patience
    assert len(record.hops) == 30 or len(record.hops) - 1 - gains[-1] == 6
    _, quiet = screen(
        problem, task, [start, twin], schedule, overrides={**overrides, "hop_check": 0}, hop=provided.hop
    )
    assert quiet.hops == []
    # hops that only rescale the horizon find the same basin again: the check stops after its 3.
    # With the coarse solves' regularization cap this start ends at cost 4.7830 (548 iterations), a
    # stationary point that the first rescaled hop leaves for 4.6622; with IPOPT's default 1e20 it
    # reaches 4.6242 (667 iterations), where the rescaled hops stay: the rule needs a true optimum.
    spec = problem.initial_guess.random.model_copy(
        update={"hop_amplitudes": (1e-12, 1e-12), "hop_revolutions": 0}
    )
    uncapped = problem.model_copy(deep=True)
    uncapped.solver.options["max_hessian_perturbation"] = 1e20
    _, stuck = screen(
        uncapped,
        task,
        [start, twin],
        schedule,
        overrides={**overrides, "hop_check": 3},
        hop=hopper(task, spec),
    )
    assert len(stuck.hops) == 3 and not any(r["improved"] for r in stuck.hops), stuck.hops


def test_a_gain_within_the_agreement_only_starts_another_check():
    """Claim (the rule's bookkeeping, with stand-in solves of given costs): after starts that
    agreed at cost 1.0, a hop at 0.9998 (a gain of 2e-4, inside the agreement's 1e-3) moves the
    centre and 3 more check hops follow, then hopping stops (5 hops in all); a hop at 0.99 (1e-2)
    refutes the agreement and the chain runs its 6 hops of patience after it. Damaged (the rule
    before: any gain above 1e-4 refutes), the first sequence runs 2 + 6 hops."""
    from types import SimpleNamespace

    from planner.planning.screening import Screening, _hop

    assert AGREEMENT == 1e-3

    def run(costs: list[float]) -> list[dict]:
        queue = iter(costs)

        def solved(cost: float):
            return SimpleNamespace(
                cost=cost,
                T=1.0,
                success=True,
                iterations=1,
                solve_time_s=0.0,
                result=SimpleNamespace(status="Solve_Succeeded"),
                as_guess=lambda label: label,
            )

        runner = SimpleNamespace(
            disc=SimpleNamespace(guess=lambda state, control, T: None),
            submit=lambda guess, schedule: next(queue),
            solution=solved,
        )
        hop = lambda centre, index: SimpleNamespace(state=None, control=None, T=1.0, label=f"hop {index}")  # noqa: E731
        record = Screening(transcription="stand-in")
        found = [(1.0, solved(1.0), "start")]
        _hop(
            runner,
            hop,
            found,
            record,
            lambda _m: None,
            hops=40,
            patience=6,
            chains=1,
            rounds=1,
            budget=None,
            check=3,
        )
        return record.hops

    small = run([1.0, 0.9998] + [0.9998] * 20)
    assert len(small) == 5 and [r["improved"] for r in small] == [False, True, False, False, False]
    large = run([1.0, 0.99] + [0.99] * 20)
    assert len(large) == 2 + 6 and large[1]["improved"]


def test_the_starts_solve_with_their_own_options_and_the_hops_with_the_problems(monkeypatch):
    """The starts' coarse solves take ``random.start_options`` (default IPOPT's adaptive barrier:
    from paths far from dynamic, 7 of 21 realaigym_acrobot starts converged against 2 with the
    monotone one) under the problem's own solver options, and ``random.max_iterations`` (200);
    the hops, which start near a dynamic path (with the adaptive barrier too, acrobot_large_strong's
    screening took 82 s against 30 s), keep the problem's options, at ``random.hop_iterations``
    (150). Both take the coarse solves' cap on IPOPT's Hessian regularization
    (``screening.COARSE_IPOPT_OPTIONS``) under the problem's own options, which win."""
    from planner.planning import screening

    seen = []

    class Recording(screening._Serial):
        def __init__(self, coarse, task):
            seen.append((dict(coarse.solver.options), coarse.solver.max_iterations))
            super().__init__(coarse, task)

    monkeypatch.setattr(screening, "_Serial", Recording)
    problem, task = _task()
    provided = random_paths.provide(GuessRequest(problem, task))
    assert provided.screening["start_options"] == {"mu_strategy": "adaptive"}
    assert (provided.screening["max_iterations"], provided.screening["hop_iterations"]) == (200, 150)
    schedule = continuation_schedule(problem, effort_steps=1)
    overrides = {
        **{k: provided.screening[k] for k in ("start_options", "max_iterations", "hop_iterations")},
        "intervals": 30,
        "min_starts": 1,
        "agree": 5,
        "hops": 1,
    }
    screen(problem, task, provided.guesses[:1], schedule, overrides=overrides, hop=provided.hop)
    cap = screening.COARSE_IPOPT_OPTIONS
    assert cap == {"max_hessian_perturbation": 1e8}
    assert seen == [({**cap, "mu_strategy": "adaptive"}, 200), (cap, 150)]
    seen.clear()
    own = Problem.from_text(
        MINIMAL + "solver: {options: {mu_strategy: monotone, max_hessian_perturbation: 1.0e+20}}\n"
    )
    screen(own, task, provided.guesses[:1], schedule, overrides=overrides, hop=provided.hop)
    mine = {"mu_strategy": "monotone", "max_hessian_perturbation": 1e20}
    assert seen == [(mine, 200), (mine, 150)]


def test_robot_scaling_of_a_task_follows_its_present_torque_bound():
    """``TaskOCP.with_robot_scaling`` (``random.scaling: robot``): the NLP works in angles of
    unit size, velocities divided by twice the slowest natural frequency about the start, torques
    divided by the OCP's present bound (the provider's torque bound where one applies, as in the
    workers); the task it came from stays unscaled."""
    problem, task = _task()
    omega = task.robot.slowest_frequency(task.x0_guess[:2])
    scaled = task.with_robot_scaling()
    assert task.ocp.x_scale is None and task.ocp.u_scale is None
    assert np.array_equal(scaled.ocp.x_scale[:2], [1.0, 1.0])
    assert scaled.ocp.x_scale[2:] == pytest.approx([2 * omega, 2 * omega], rel=1e-12)
    assert np.array_equal(scaled.ocp.u_scale, [8.0])
    assert np.array_equal(task.with_torque_bound(np.array([4.0])).with_robot_scaling().ocp.u_scale, [4.0])


@pytest.mark.slow
def test_the_coarse_nlp_scaled_by_the_robot_converges_where_the_raw_one_does_not():
    """acrobot_large_strong (2 m, 20 kg links, 588.6 N m): the first 6 random starts, each solved
    for the objective alone on the coarse mesh (200 iterations, IPOPT's adaptive barrier): in raw
    units (torques of hundreds of N m beside angles of 1 rad) none converges, each running to the
    iteration limit; scaled by the robot (``random.scaling: robot``) 5 of 6 do, in fewer than half
    the iterations. Not the default: over the zoo and 3 seeds the scaled search reached the best basin
    less often (31 of 39 plans within 0.5 % against 33), see README."""
    problem = Problem.from_yaml(Path(__file__).parent / "zoo" / "acrobot_large_strong.yaml")
    problem.initial_guess.random.start_solve = "objective"
    task = build_ocp(problem, load_robot(problem))
    guesses = random_guesses(GuessRequest(problem, task))[0][:6]
    overrides = {
        "intervals": 40,
        "max_iterations": 200,
        "start_options": {"mu_strategy": "adaptive"},
        "min_starts": 6,
        "agree": 7,
    }
    counts = {}
    for scaling in ("none", "robot"):
        _, record = screen(
            problem,
            task,
            guesses,
            continuation_schedule(problem),
            overrides={**overrides, "scaling": scaling},
        )
        counts[scaling] = (record.counts["converged"], sum(r["iterations"] for r in record.rows))
    assert record.transcription.endswith("scaled by the robot")
    assert counts["none"] == (0, 1200), counts
    assert counts["robot"][0] == 5 and counts["robot"][1] < 0.5 * 1200, counts


def test_a_fixed_horizon_gets_intervals_for_its_periods_unless_the_file_gives_them():
    """Issue 11, item 3: a fixed horizon of several of the robot's periods gets at least 20 fine
    intervals per period of its slowest oscillation about the initial state. Spong's Acrobot at
    minimum effort over 20 s (7.1 periods of 2.81 s) gets 143 (on the default 60 the plan had cost
    1362 and a passive residual of 261 N m it never lost; on 143 it is solved, measured once at
    cost 146.68). Unchanged (the damaged inputs): the intervals given in the file, a free
    horizon, a horizon of under three periods, and an arm that nothing restores (the horizontal
    PAA)."""
    from planner.planning.pipeline import horizon_intervals

    fixed = MINIMAL.replace("time: 1.0, effort: 1.0e-3", "effort: 1.0").replace("T: free", "T: 20.0")
    problem, task = _task(fixed)
    said: list[str] = []
    assert horizon_intervals(problem, task, said.append).transcription.intervals == 143
    assert said == ["transcription: 143 intervals, 20 per period of 2.81 s over T = 20 s"]
    assert problem.transcription.intervals == 60  # the caller's problem is not changed
    given, task = _task(fixed + "transcription: {intervals: 80}\n")
    assert horizon_intervals(given, task) is given
    free, task = _task(MINIMAL)
    assert horizon_intervals(free, task) is free
    short, task = _task(fixed.replace("T: 20.0", "T: 8.0"))
    assert horizon_intervals(short, task).transcription.intervals == 60
    planar, task = _task(PAA_TO_POINT)
    assert horizon_intervals(planar, task) is planar
