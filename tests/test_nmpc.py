"""NMPC in the closed loop (issue 6): the OCP layout, code generation, the failure policy, and
the three use cases (a) tracking the time-optimal Acrobot swing-up next to TVLQR, (b) holding the
upright from perturbed states, (c) book 4.6 on the planar PAA (NMPC plans, FTSM tracks)."""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from planner.closed_loop import cases_for, make_controller
from planner.control import NMPC, NMPCSlidingMode
from planner.control.base import wrap_angles
from planner.errors import InputError
from planner.metrics import timing_summary
from planner.ocp.receding import ShootingLayout
from planner.problem import Problem
from planner.robustness import robustness
from planner.sim import simulate
from planner.tasks import load_robot

ROOT = Path(__file__).resolve().parents[1]
UPRIGHT = ROOT / "problems" / "nmpc_spong_upright.yaml"


@pytest.fixture(scope="module")
def upright():
    problem = Problem.from_yaml(UPRIGHT)
    return problem, load_robot(problem)


def test_layout_split_join_and_shift():
    """w = (x_0, u_0, ..., x_N) splits and joins back exactly; shifting the multipliers by one
    stage moves stage k + 1 to k and repeats the last one."""
    layout = ShootingLayout(nx=4, nu=1, N=5)
    w = np.arange(layout.nw, dtype=float)
    X, U = layout.split(w)
    assert X.shape == (6, 4) and U.shape == (5, 1)
    np.testing.assert_array_equal(layout.join(X, U), w)
    lam_g = np.arange(layout.ng, dtype=float)
    lx, lg = layout.shift_multipliers(w, lam_g, 1)
    Xs, Us = layout.split(lx)
    np.testing.assert_array_equal(Xs[:-1], X[1:])
    np.testing.assert_array_equal(Us[:-1], U[1:])
    np.testing.assert_array_equal(lg[4:8], lam_g[4:8])  # the x_0 = x(t) multipliers stay
    np.testing.assert_array_equal(lg[:4], lam_g[8:12])  # gap_1 becomes gap_0


def test_bad_input_is_an_input_error(upright):
    _, robot = upright
    with pytest.raises(InputError, match="unknown solver"):
        NMPC(robot, np.zeros(4), solver="snopt")
    with pytest.raises(InputError, match="goal state of 4 values"):
        NMPC(robot, np.zeros(3))
    with pytest.raises(InputError, match="horizon"):
        NMPC(robot, np.zeros(4), horizon=0)
    with pytest.raises(InputError, match="unknown QP solver"):
        NMPC(robot, np.zeros(4), qpsol="quadprog")
    for bad, field in [
        ({"dt": float("nan")}, "dt"),
        ({"horizon": 2.5}, "horizon"),
        ({"u_max": [1.0, 2.0, 3.0]}, "u_max"),
        ({"u_max": -1.0}, "u_max"),
        ({"time_budget": 0.0}, "time_budget"),
    ]:
        with pytest.raises(InputError, match=field):
            NMPC(robot, np.zeros(4), **bad)
    with pytest.raises(InputError, match="no passive joint|end point"):
        NMPCSlidingMode(robot, [1.0, 2.0, 3.0])


def test_generated_rti_equals_interpreted_and_falls_back_without_compiler(upright, monkeypatch):
    """The code-generated real-time iteration applies the same torques as the interpreted one
    (|du| < 1e-8 N m over 1 s from a perturbed state); without a compiler NMPC warns and uses the
    interpreted solver."""
    _, robot = upright
    x0 = np.array([0.03, 0.0, 0.0, 0.0])
    runs = []
    for codegen in (False, True):
        c = NMPC(robot, np.zeros(4), Q=[100, 100, 10, 10], codegen=codegen)
        assert c.generated == codegen
        runs.append(simulate(robot, c, x0, 1.0, plant_dt=1e-3, control_dt=0.02))
    np.testing.assert_allclose(runs[0].commanded, runs[1].commanded, atol=1e-8)
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        c = NMPC(robot, np.zeros(4), codegen=True)
    assert not c.generated


def test_failure_policy_keeps_the_loop_running_on_the_fallback(upright):
    """An iteration cap of 1 (IPOPT never converges) and a time budget no solve meets: no solve
    is applied, the 4 s loop runs to its end on the fallback (LQR at the goal, 1 kHz) and holds
    the robot (|x| < 1e-2), and every log row says fallback with its kind and the solver status."""
    _, robot = upright
    x0 = np.array([0.03, 0.0, 0.0, 0.0])
    capped = NMPC(robot, np.zeros(4), Q=[100, 100, 10, 10], solver="ipopt", max_iterations=1)
    result = simulate(robot, capped, x0, 4.0, plant_dt=1e-3, control_dt=1e-3)
    assert result.ok and result.t[-1] == pytest.approx(4.0)
    rows = capped.log.rows()
    assert len(rows) == 200  # one solve per 20 ms; the fallback runs at the 1 kHz loop rate in between
    assert all(
        r["fallback"] and not r["success"] and r["status"] == "Maximum_Iterations_Exceeded" for r in rows
    )
    assert {r["fallback_kind"] for r in rows} == {"lqr"}
    assert np.linalg.norm(wrap_angles(result.x[-1], 2)) < 1e-2
    assert timing_summary(capped.log)["fallback_fraction"] == 1.0

    late = NMPC(robot, np.zeros(4), Q=[100, 100, 10, 10], time_budget=1e-9)
    result = simulate(robot, late, x0, 4.0, plant_dt=1e-3, control_dt=1e-3)
    rows = late.log.rows()
    assert result.ok and all(r["late"] and r["fallback"] for r in rows)
    kinds = [r["fallback_kind"] for r in rows]
    # the warm-up plan (solved in reset, untimed) covers the first N steps, then the fallback
    assert kinds[: late.N] == ["plan"] * late.N and set(kinds[late.N :]) == {"lqr"}
    assert np.linalg.norm(wrap_angles(result.x[-1], 2)) < 1e-2


@pytest.mark.slow
def test_a_nmpc_tracks_the_swing_up_in_every_10_percent_case(tmp_path):
    """(a) problems/nmpc_spong_tracking.yaml: the time-optimal swing-up (planned within 70 % of
    8 N m) tracked by code-generated RTI NMPC (25 x 20 ms) and by TVLQR on the 1 kHz plant
    saturating at 8 N m. NMPC succeeds nominally and in all 10 +-10 % cases (final |x - x_goal|
    < 1e-2); TVLQR fails joint2 inertia +10 % (and at most one more case, as in test_closed_loop). The per-solve log
    (solve time, iterations, status) is written with the trajectory, and planner verify's timing
    lines report median, p99, max and the real-time factor."""
    from planner.cli import _solve_time_lines
    from planner.output import write_simulation

    problem = Problem.from_yaml(ROOT / "problems" / "nmpc_spong_tracking.yaml")
    study = robustness(problem)
    by = {(r.controller, r.case): r for r in study.runs}
    nmpc = [r for r in study.runs if r.controller == "nmpc"]
    assert len(nmpc) == 11
    assert all(r.converged for r in nmpc), [(r.case, r.scores.final_error) for r in nmpc if not r.converged]
    tvlqr_failing = sorted(r.case for r in study.runs if r.controller == "tvlqr" and not r.converged)
    # the rate of test_closed_loop: nominal succeeds, at most 2 of the 10 +-10 % cases fail
    assert (
        "nominal" not in tvlqr_failing and len(tvlqr_failing) <= 2 and "joint2 inertia +10 %" in tvlqr_failing
    )
    nominal = by[("nmpc", "nominal")]
    assert nominal.scores.final_error < 1e-6 and nominal.scores.max_abs_u <= 8.0 + 1e-12
    assert not any(row["fallback"] for r in nmpc for row in r.result.controller_log)

    written = write_simulation(nominal, study.robot, tmp_path, problem, plan=study.reference)
    meta = json.loads(written["animation"].read_text().split("var meta = ", 1)[1].split(";\n", 1)[0])
    assert sorted(meta["parts"]) == ["closed loop", "plan"]  # the plan it tracked, overlaid
    with open(written["log"]) as f:
        rows = list(csv.DictReader(f))
    assert {"t", "solve_time", "iterations", "status", "fallback"} <= set(rows[0])
    assert abs(len(rows) - problem.verify.duration / problem.verify.nmpc.dt) <= 1  # one row per solve
    lines = _solve_time_lines(study)
    assert len(lines) == 1 and "median" in lines[0] and "p99" in lines[0] and "real-time factor" in lines[0]


PERTURBED = [(0.03, 0.0, 0.0, 0.0), (0.05, -0.05, 0.0, 0.0), (0.0, 0.1, 0.0, 0.0), (0.0, 0.0, 0.2, -0.2)]


@pytest.mark.slow
def test_b_nmpc_holds_the_upright_from_perturbed_states(upright):
    """(b) problems/nmpc_spong_upright.yaml: NMPC holding the upright (code-generated RTI, LQR
    terminal cost) from 4 perturbed states (0.03 rad on q1; 0.05, -0.05 rad; 0.1 rad on q2;
    0.2, -0.2 rad/s), nominally and in every +-10 % case, 8 s on the 1 kHz plant saturating at
    8 N m: final |wrap(x)| < 1e-2 (in fact < 1e-3) in all 44 runs, no fallback."""
    problem, robot = upright
    spec = problem.verify
    goal = np.zeros(robot.nx)
    controller = make_controller("nmpc", robot, goal, spec)
    assert controller.terminal == "lqr" and controller.generated
    errors = []
    for x0 in PERTURBED:
        for case in cases_for(robot, spec, None):
            r = simulate(
                robot,
                controller,
                np.array(x0),
                spec.duration,
                plant_dt=spec.plant_dt,
                control_dt=spec.control_dt,
                perturbations=case.perturbations,
            )
            errors.append(np.linalg.norm(wrap_angles(r.x[-1], robot.nq)))
            assert r.ok and timing_summary(controller.log)["fallback_fraction"] == 0.0, (x0, case.name)
    assert len(errors) == 44
    assert max(errors) < 1e-3, max(errors)


@pytest.mark.slow
def test_c_book_4_6_nmpc_plans_ftsm_tracks_the_planar_paa():
    """(c) problems/nmpc_planar_paa.yaml, book 4.6: NMPC re-plans every 0.1 s toward the end
    point (1.7, -1.2) m on the nominal model, FTSM tracks the active joints at 1 kHz. Nominally
    and with the masses and inertias 10 % off plus 0.5 N m torque noise on joint 3 (2-8 s), the
    end point ends within 1e-3 m of the target (in fact < 1e-5 m). Planned once and tracked by the
    same FTSM (no re-planning), the perturbed arm misses by more than 1 cm: the re-planning from
    the measured passive angle is what reaches the target."""
    problem = Problem.from_yaml(ROOT / "problems" / "nmpc_planar_paa.yaml")
    study = robustness(problem)
    assert [r.case for r in study.runs][0] == "nominal" and len(study.runs) == 2
    for run in study.runs:
        assert run.converged and run.scores.final_error < 1e-5, (run.case, run.scores.final_error)
        assert not any(row["fallback"] for row in run.result.controller_log)

    robot, spec = study.robot, problem.verify
    book = cases_for(robot, spec, None)[1]
    once = make_controller("nmpc_ftsm", robot, None, spec, target=("tip", np.array([1.7, -1.2])))
    once.replan = 1e3
    r = simulate(robot, once, np.zeros(6), spec.duration, perturbations=book.perturbations)
    end = once.end_point(r.x[-1][:3])
    assert np.linalg.norm(end - once.target) > 1e-2


def test_nmpc_controllers_are_selectable_from_problem_files():
    """verify.controllers accepts nmpc and nmpc_ftsm; bad NMPC settings are schema errors."""
    from planner.errors import ProblemError

    problem = Problem.from_yaml(UPRIGHT)
    assert problem.verify.controllers == ["nmpc"] and problem.verify.nmpc.horizon == 25
    data = problem.model_dump()
    data["verify"]["nmpc"]["solver"] = "snopt"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises((ProblemError, ValueError)):
            Problem.model_validate(data)


# ------------------------------------------------------------------ failures are visible (issue 12, item 4)
SATURATING = np.array([0.05, 0.0, 0.0, 0.0])
"""0.05 rad off the upright: the first plans saturate at 8 N m (active bounds in the RTI's QPs).
(From 0.08 rad on, with these weights, the RTI's QPs fail and the arm falls: see the NMPC
docstring on the Gauss-Newton Hessian.)"""


def test_nmpc_failure_options_are_input_errors(upright):
    """qp_max_iterations and qp_tolerance outside their ranges raise InputError naming the field."""
    _, robot = upright
    for bad, field in [
        ({"qp_max_iterations": 0}, "qp_max_iterations"),
        ({"qp_max_iterations": 2.5}, "qp_max_iterations"),
        ({"qp_tolerance": 0.0}, "qp_tolerance"),
        ({"qp_tolerance": float("nan")}, "qp_tolerance"),
    ]:
        with pytest.raises(InputError, match=field):
            NMPC(robot, np.zeros(4), **bad)


def test_qp_step_check_accepts_the_qp_step_and_rejects_a_damaged_one(upright):
    """The RTI's QP check (planner.ocp.receding.qp_step_check) on one real step from 0.05 rad off
    the upright: the step qrqp returned has a relative KKT residual < 1e-9 (measured ~1e-12);
    the same step with one torque moved by 1e-3 N m (still within the bounds and x_0, so the
    old validity check would pass it), or with one gap multiplier moved by 1e-3 of the largest,
    has a residual > qp_tolerance (1e-6): either is a QP failure."""
    _, robot = upright
    c = NMPC(robot, np.zeros(4), Q=[100, 100, 10, 10], warmup_iterations=0)
    c.reset(0.0, SATURATING)
    X_ref, U_ref = c.reference_window(0.0)
    w0, lam_x0, lam_g0 = c._warm_start(0.0, SATURATING, X_ref, U_ref)
    w0 = np.clip(w0, c.lbw, c.ubw)
    p = np.concatenate([SATURATING, X_ref.ravel(), U_ref.ravel()])
    out = c.solver.call([w0, p, c.lbw, c.ubw, c.lbg, c.ubg, lam_x0, lam_g0])
    w, lam_x, lam_g = (np.asarray(out[i]).ravel() for i in (0, 3, 4))
    assert c._qp_residual(w0, p, w, lam_x, lam_g) < 1e-9
    k = c.layout.u_slice(3).start
    bumped = w.copy()
    bumped[k] += 1e-3
    assert c._qp_residual(w0, p, bumped, lam_x, lam_g) > c.qp_tolerance
    lam_bumped = lam_g.copy()
    lam_bumped[0] += 1e-3 * np.max(np.abs(lam_g))
    assert c._qp_residual(w0, p, w, lam_x, lam_bumped) > c.qp_tolerance


@pytest.mark.parametrize("codegen", [False, True], ids=["interpreted", "generated"])
def test_rti_qp_failures_are_counted_and_take_the_fallback(upright, codegen):
    """A QP iteration cap of 1 (qp_max_iterations, interpreted and generated RTI) from 0.05 rad
    off the upright, 1 s loop: QP failures are detected (> 0, each row qp_failed with a residual
    > qp_tolerance, status 'qp_failed', not success, fallback to the last plan or LQR), and
    counts() sums them; the same run with the default cap has 0 QP failures, 0 fallbacks and
    residuals < 1e-9."""
    _, robot = upright
    runs = {}
    for cap in (None, 1):
        c = NMPC(robot, np.zeros(4), Q=[100, 100, 10, 10], codegen=codegen, qp_max_iterations=cap)
        assert c.generated == codegen
        result = simulate(robot, c, SATURATING, 1.0, plant_dt=1e-3, control_dt=0.02)
        assert result.ok
        runs[cap] = (c, c.counts(), c.log.rows())
    _, nominal, rows = runs[None]
    assert nominal["solves"] == 50 and nominal["qp_failures"] == 0 and nominal["fallbacks"] == 0
    assert max(r["qp_residual"] for r in rows) < 1e-9
    capped, counts, rows = runs[1]
    failed = [r for r in rows if r["qp_failed"]]
    assert counts["qp_failures"] == len(failed) > 0
    assert counts["fallbacks"] >= counts["qp_failures"] and counts["failures"] >= counts["qp_failures"]
    for r in failed:
        assert not (r["qp_residual"] <= capped.qp_tolerance)
        assert r["status"] == "qp_failed" and not r["success"] and r["fallback"]
        assert r["fallback_kind"] in ("plan", "lqr")


def test_nmpc_sliding_mode_counts_iteration_limited_plans_as_failures():
    """Book 4.6's planner (problems/nmpc_planar_paa.yaml) with IPOPT capped at 1 iteration, 1 s
    (10 re-plans): every plan is iteration-limited, none is used (success False, fallback True,
    the tracker holds the start: |q(1 s) - q(0)| < 1e-6 on the active joints), and counts() says
    10 failures, 10 iteration-limited; with the problem's own cap the same 1 s has 0 failures."""
    problem = Problem.from_yaml(ROOT / "problems" / "nmpc_planar_paa.yaml")
    robot = load_robot(problem)
    spec = problem.verify
    target = ("tip", np.array([1.7, -1.2]))
    counts = {}
    for cap in (None, 1):
        c = make_controller("nmpc_ftsm", robot, None, spec, target=target)
        if cap is not None:
            c = NMPCSlidingMode(robot, c.target, c.options, max_iterations=cap)
        r = simulate(robot, c, np.zeros(6), 1.0, plant_dt=spec.plant_dt, control_dt=spec.control_dt)
        assert r.ok
        counts[cap] = c.counts()
        if cap == 1:
            rows = c.log.rows()
            assert all(not row["success"] and row["fallback"] for row in rows)
            assert {row["fallback_kind"] for row in rows} == {"hold"}
            held = float(np.max(np.abs(r.x[:, robot.actuated_v])))
            assert held < 1e-6, held
    assert counts[1] == {"plans": 10, "failures": 10, "iteration_limited": 10, "fallbacks": 10}
    assert counts[None]["plans"] == 10 and counts[None]["failures"] == 0 and counts[None]["fallbacks"] == 0
