"""Transcriptions against problems with known solutions (double integrator x'' = u)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from planner.ocp import OCP, SolverSettings, make_transcription
from planner.ocp.guess import linear
from planner.ocp.problem import Constraint
from planner.ocp.solve import OCPSolver, Schedule, uniform_fractions

METHODS = [("radau", 3), ("radau", 5), ("legendre", 3), ("hermite_simpson", 3), ("multiple_shooting", 3)]


def double_integrator(T: float | None, u_max: float = np.inf) -> OCP:
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
    f = ca.Function("f", [x, u], [ca.vertcat(x[1], u)])
    return OCP(
        dynamics=f,
        x_lower=-np.inf,
        x_upper=np.inf,
        u_lower=-u_max,
        u_upper=u_max,
        x0_lower=[0, 0],
        x0_upper=[0, 0],
        xT_lower=[1, 0],
        xT_upper=[1, 0],
        running_costs={"effort": ca.Function("L", [x, u], [ca.sumsqr(u)])},
        weights={"time": 0.0 if T is not None else 1.0, "effort": 1.0 if T is not None else 0.0},
        T=T,
        T_bounds=(0.1, 10.0),
        T_guess=3.0,
    )


@pytest.mark.parametrize("method,degree", METHODS)
def test_minimum_effort_rest_to_rest(method, degree):
    """min int u^2 for x'' = u from rest at 0 to rest at 1 in T = 1: the continuous optimum is
    u = 6 - 12 t with cost 12; with controls constant on N equal intervals the exact discrete
    optimum costs 12 N^2 / (N^2 - 1) (every transcription here integrates x'' = u exactly),
    checked to 1e-9 relative; the controls follow 6 - 12 t at the interval midpoints."""
    ocp = double_integrator(T=1.0)
    solver = OCPSolver(ocp, make_transcription(method, degree, 4), SolverSettings())
    sol = solver.solve(linear([0, 0], [1, 0], 1.0, 1), uniform_fractions(100))
    assert sol.success
    assert sol.cost == pytest.approx(12.0 * 100**2 / (100**2 - 1), rel=1e-9)
    mid = sol.breaks[:-1] + 0.5 * np.diff(sol.breaks)
    np.testing.assert_allclose(sol.controls[:, 0], 6 - 12 * mid, atol=2e-3)
    pp = sol.state_pp()
    t = np.linspace(0, 1, 301)
    np.testing.assert_allclose(pp(t)[:, 0], 3 * t**2 - 2 * t**3, atol=1e-4)


@pytest.mark.parametrize("method,degree", METHODS)
def test_minimum_time_bang_bang(method, degree):
    """min T for x'' = u, |u| <= 1, from rest at 0 to rest at 1: T* = 2 (bang-bang switching at
    T/2, which an even number of uniform intervals represents exactly)."""
    ocp = double_integrator(T=None, u_max=1.0)
    solver = OCPSolver(ocp, make_transcription(method, degree, 4), SolverSettings())
    sol = solver.solve(linear([0, 0], [1, 0], 3.0, 1), uniform_fractions(40))
    assert sol.success
    assert sol.T == pytest.approx(2.0, abs=1e-6)
    np.testing.assert_allclose(sol.controls[:20, 0], 1.0, atol=1e-5)  # interior point: 1e-5 of the bound
    np.testing.assert_allclose(sol.controls[20:, 0], -1.0, atol=1e-5)


def test_optimized_interval_lengths_capture_an_off_grid_switch():
    """With |u| <= 1 from rest at 0 to rest at 1 but x(0)' free... here: an odd number of
    intervals cannot switch at T/2 on a uniform mesh; optimized lengths can (T* = 2 exactly)."""
    ocp = double_integrator(T=None, u_max=1.0)
    uniform = OCPSolver(ocp, make_transcription("radau", 3), SolverSettings())
    optimized = OCPSolver(ocp, make_transcription("radau", 3), SolverSettings(), optimize_lengths=True)
    guess = linear([0, 0], [1, 0], 3.0, 1)
    t_uniform = uniform.solve(guess, uniform_fractions(15)).T
    t_optimized = optimized.solve(guess, uniform_fractions(15)).T
    assert t_uniform > 2.0 + 1e-4  # the uniform mesh pays for the misplaced switch
    assert t_optimized == pytest.approx(2.0, abs=1e-6)


def test_weight_continuation_reuses_one_solver():
    """A schedule of effort weights runs on one NLP (weights are parameters): one build."""
    ocp = double_integrator(T=None, u_max=1.0)
    solver = OCPSolver(ocp, make_transcription("radau", 3), SolverSettings())
    sol = solver.solve(
        linear([0, 0], [1, 0], 3.0, 1), uniform_fractions(40), Schedule([({"effort": 1.0}, 1.0), ({}, 1.0)])
    )
    assert [s.build_time_s > 0 for s in sol.steps] == [True, False]
    assert sol.steps[0].T > sol.steps[1].T  # the effort weight slows the first solve down
    assert sol.T == pytest.approx(2.0, abs=1e-6)


def test_torque_scale_continuation():
    ocp = double_integrator(T=None, u_max=1.0)
    solver = OCPSolver(ocp, make_transcription("hermite_simpson"), SolverSettings())
    sol = solver.solve(
        linear([0, 0], [1, 0], 3.0, 1), uniform_fractions(40), Schedule([({}, 4.0), ({}, 1.0)])
    )
    assert sol.steps[0].T == pytest.approx(1.0, abs=1e-6)  # |u| <= 4: T* = 2 / sqrt(4)
    assert sol.T == pytest.approx(2.0, abs=1e-6)


@pytest.mark.parametrize("name", ["fatrop", "sqpmethod"])
def test_other_nlp_solvers_by_name(name):
    """The same fixed-time problem with CasADi's fatrop and sqpmethod (qrqp) solvers."""
    ocp = double_integrator(T=1.0)
    solver = OCPSolver(
        ocp,
        make_transcription("multiple_shooting", rk4_steps=2),
        SolverSettings(name=name, max_iterations=200),
    )
    sol = solver.solve(linear([0, 0], [1, 0], 1.0, 1), uniform_fractions(20))
    assert sol.success, sol.result.status
    assert sol.cost == pytest.approx(12.0 * 20**2 / (20**2 - 1), rel=1e-6)


def test_mesh_refinement_reaches_its_tolerance():
    """A pendulum swing with a residual function: refinement splits intervals until the largest
    sampled residual is below the tolerance."""
    x, u, xd = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("xd", 2)
    f = ca.Function("f", [x, u], [ca.vertcat(x[1], -9.81 * ca.sin(x[0]) + u)])
    residual = ca.Function("r", [x, xd, u], [xd[1] - (-9.81 * ca.sin(x[0]) + u)])
    ocp = OCP(
        dynamics=f,
        x_lower=-np.inf,
        x_upper=np.inf,
        u_lower=-15,
        u_upper=15,
        x0_lower=[0, 0],
        x0_upper=[0, 0],
        xT_lower=[np.pi, 0],
        xT_upper=[np.pi, 0],
        running_costs={"effort": ca.Function("L", [x, u], [ca.sumsqr(u)])},
        weights={"time": 1.0, "effort": 1e-3},
        T=None,
        T_bounds=(0.2, 10),
        T_guess=2,
        residual=residual,
    )
    solver = OCPSolver(ocp, make_transcription("radau", 3), SolverSettings())
    sol = solver.solve(linear([0, 0], [np.pi, 0], 2.0, 1), uniform_fractions(20))
    assert sol.success
    before = solver.interval_residuals(sol).max()
    refined = solver.refine(sol, 1e-6)
    after = solver.interval_residuals(refined).max()
    assert before > 1e-4 and after <= 1e-6
    assert refined.disc.N > 20
    # finer intervals also refine the piecewise-constant control: the time can only shrink a little
    assert 0.99 * sol.T < refined.T <= sol.T * (1 + 1e-9)


def _double_integrator(u_upper: float = 1.0) -> OCP:
    """p'' = u, -1 <= u <= u_upper, from rest at 0 to rest at 1 in minimum time: for u_upper = 1,
    T* = 2 s exactly, one switch from +1 to -1 at t = 1 s (the independent reference: Pontryagin
    by hand); for u_upper = 2, +2 for t1 then -1 for 2 t1, 3 t1^2 = 1: T* = sqrt(3) s."""
    x, u, xd = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("xd", 2)
    return OCP(
        dynamics=ca.Function("f", [x, u], [ca.vertcat(x[1], u)]),
        x_lower=-np.inf,
        x_upper=np.inf,
        u_lower=-1.0,
        u_upper=u_upper,
        x0_lower=[0.0, 0.0],
        x0_upper=[0.0, 0.0],
        xT_lower=[1.0, 0.0],
        xT_upper=[1.0, 0.0],
        weights={"time": 1.0},
        T_bounds=(0.1, 10.0),
        T_guess=3.0,
        residual=ca.Function("r", [x, xd, u], [xd[1] - u[0]]),
    )


def test_switch_aligned_refinement_finds_the_exact_bang_bang_time():
    """On 11 uniform Radau-3 intervals the switch at t = 1 s falls inside interval 6, which takes
    an intermediate torque: T = 2.0083 s (4e-3 relative), and the residual-based refinement
    cannot see it (the collocation is exact for p'' = u: residual 2e-14, nothing is split). With
    ``align_switches`` the mesh is re-solved as phases of free duration (+1 | switch | -1), the
    switch interval shrinks to its 1e-6 s bound and is removed: T = 2 s to 1e-10 on 10 intervals,
    the switch at 1 s to 1e-9."""
    from planner.ocp.solve import switch_phases

    ocp = _double_integrator()
    guess = linear(np.zeros(2), np.array([1.0, 0.0]), 3.0, 1)
    results = {}
    for align in (False, True):
        solver = OCPSolver(ocp, make_transcription("radau", 3, 3), SolverSettings(tolerance=1e-12))
        coarse = solver.solve(guess, uniform_fractions(11))
        assert coarse.success and coarse.T == pytest.approx(2.0083, abs=1e-4)
        np.testing.assert_array_equal(
            switch_phases(coarse, ocp.u_lower, ocp.u_upper), [0] * 5 + [1] + [2] * 5
        )
        results[align] = solver.refine(coarse, 1e-9, align_switches=align)
    plain, aligned = results[False], results[True]
    assert plain.disc.N == 11 and plain.T - 2.0 > 4e-3  # blind: the damaged (unaligned) case
    assert aligned.success and abs(aligned.T - 2.0) < 1e-10 and aligned.disc.N == 10
    U, breaks = aligned.values["U"][0], aligned.breaks
    switch = breaks[int(np.argmax(U < 0))]
    assert abs(switch - 1.0) < 1e-9
    np.testing.assert_allclose(np.abs(U), 1.0, atol=1e-8)


def test_the_cost_refinement_halves_the_switch_interval_until_the_time_converges():
    """The residual cannot see an unaligned switch (the collocation of p'' = u is exact), but the
    interval that holds it has its control off the bounds: with ``cost_tolerance`` it is halved
    round after round. On p'' = u, -1 <= u <= 2 (T* = sqrt(3) s, the switch at T*/3, never on a
    halved uniform mesh), from 11 Radau-3 intervals: the error of T shrinks by about 4 per
    halving (order h^2), each round adds 1 interval (only the switch's is split), T ends within
    1e-5 of T*, never below it, and the halving stops at the first round that lowered the cost by
    at most 3 x 1e-6 x T. Without ``cost_tolerance`` (the damaged case) nothing is split."""
    ocp = _double_integrator(u_upper=2.0)
    guess = linear(np.zeros(2), np.array([1.0, 0.0]), 3.0, 1)
    solver = OCPSolver(ocp, make_transcription("radau", 3, 3), SolverSettings(tolerance=1e-12))
    coarse = solver.solve(guess, uniform_fractions(11))
    T_star = np.sqrt(3.0)
    assert coarse.success and coarse.T - T_star > 1e-3
    plain = solver.refine(coarse, 1e-9)
    assert plain.disc.N == 11 and plain.T == coarse.T
    refined = solver.refine(coarse, 1e-9, cost_tolerance=1e-6)
    rounds = [s for s in refined.steps if "refinement" in s.label]
    errors = np.array([coarse.T] + [s.T for s in rounds]) - T_star
    assert refined.success and 0.0 <= refined.T - T_star < 1e-5, refined.T
    assert [s.intervals for s in rounds] == [12 + k for k in range(len(rounds))]
    assert np.all(errors[1:] < errors[:-1] / 2.5)
    assert 0 < rounds[-2].cost - rounds[-1].cost <= 3e-6 * rounds[-1].cost
    assert rounds[-3].cost - rounds[-2].cost > 3e-6 * rounds[-2].cost  # it stopped at the first


def test_a_time_budget_limits_each_refinement_solve_and_ends_the_refinement_once_spent():
    """Issue 11, item 7: the budget's hook runs before each of the refinement's NLP solves. While
    time remains it sets IPOPT's max_wall_time to what remains (only lowering a file's own), so a
    round that starts late cannot run for the budget left when the refinement began (measured:
    a 240 s budget ended at 358 s, a 111 s round started with nothing left); once spent it
    returns False, the refinement ends on the mesh it has, and the skipped solve is recorded.
    On p'' = u, -1 <= u <= 2 with the cost halving (the test above: one interval added per
    round), a hook that allows two rounds ends at 13 intervals, where the undisturbed refinement
    (the damaged case for the stop) goes on to more rounds."""
    import dataclasses
    import time

    from planner.planning.budget import Budget

    ocp = _double_integrator(u_upper=2.0)
    guess = linear(np.zeros(2), np.array([1.0, 0.0]), 3.0, 1)
    solver = OCPSolver(ocp, make_transcription("radau", 3, 3), SolverSettings(tolerance=1e-12))
    coarse = solver.solve(guess, uniform_fractions(11))
    asked: list[str] = []

    def two_rounds(_solver, what: str) -> bool:
        asked.append(what)
        return len(asked) <= 2

    stopped = solver.refine(coarse, 1e-9, cost_tolerance=1e-6, before_solve=two_rounds)
    assert asked == [f"mesh refinement round {k} ({11 + k} intervals)" for k in (1, 2, 3)], asked
    assert stopped.success and stopped.disc.N == 13
    full = solver.refine(coarse, 1e-9, cost_tolerance=1e-6)
    assert full.disc.N > 13 and full.T < stopped.T
    budget = Budget(100.0)
    assert budget.before_solve(solver, "a round")
    assert 98.0 < solver.settings.options["max_wall_time"] <= 100.0
    solver.settings = dataclasses.replace(solver.settings, options={"max_wall_time": 5.0})
    assert budget.before_solve(solver, "a round") and solver.settings.options["max_wall_time"] == 5.0
    spent = Budget(1e-3)
    time.sleep(0.01)
    assert not spent.before_solve(solver, "mesh refinement round 4") and spent.skipped == [
        "mesh refinement round 4"
    ]


def test_refine_mesh_falls_back_to_the_transcriptions_degree_when_the_raised_re_solve_fails(monkeypatch):
    """``refine_mesh`` first re-solves the converged mesh at degree 7. When that re-solve fails
    (here it is given one IPOPT iteration: a real solver that really stops short), the rounds run
    at the transcription's own degree 3 and the failed attempt stays among the steps. Both ways the
    cost halving ends within 1e-5 s of T* = sqrt(3) s on p'' = u, -1 <= u <= 2. The damaged case is
    the undisturbed re-solve: it converges, and the plan ends at degree 7."""
    import dataclasses

    from planner.planning.steps import refine_mesh
    from planner.problem import TranscriptionSpec

    ocp = _double_integrator(u_upper=2.0)
    guess = linear(np.zeros(2), np.array([1.0, 0.0]), 3.0, 1)
    solver = OCPSolver(ocp, make_transcription("radau", 3, 3), SolverSettings(tolerance=1e-12))
    coarse = solver.solve(guess, uniform_fractions(11))
    assert coarse.success
    tr = TranscriptionSpec(
        method="radau", degree=3, intervals=11, mesh_refinement={"tolerance": 1e-9, "cost_tolerance": 1e-6}
    )
    raised = OCPSolver.with_transcription

    def starved(self, transcription):
        other = raised(self, transcription)
        other.settings = dataclasses.replace(other.settings, max_iterations=1)
        return other

    monkeypatch.setattr(OCPSolver, "with_transcription", starved)
    fallback = refine_mesh(solver, coarse, tr)
    attempts = [s for s in fallback.steps if "degree 7" in s.label]
    assert len(attempts) == 1 and not attempts[0].success and attempts[0].iterations == 1
    assert fallback.disc.method.degree == 3
    assert fallback.success and 0.0 <= fallback.T - np.sqrt(3.0) < 1e-5, fallback.T
    monkeypatch.undo()
    normal = refine_mesh(solver, coarse, tr)
    assert [s.success for s in normal.steps if "degree 7" in s.label] == [True]
    assert normal.disc.method.degree == 7
    assert normal.success and 0.0 <= normal.T - np.sqrt(3.0) < 1e-5, normal.T


_BLAS_PROBE = """
import ctypes, json, casadi as ca
from planner.ocp.options import nlp_options
x = ca.SX.sym("x")
solver = ca.nlpsol("s", "ipopt", {"x": x, "f": (x - 1) ** 2}, nlp_options("ipopt", 10, 1e-8))
solver(x0=0)
mapped = sorted({l.split()[-1] for l in open("/proc/self/maps") if "casadi-tp-openblas" in l})
threads = ctypes.CDLL(mapped[0]).openblas_get_num_threads() if len(mapped) == 1 else None
print(json.dumps({"mapped": mapped, "threads": threads}))
"""


@pytest.mark.skipif(
    not Path("/proc/self/maps").exists() or (os.cpu_count() or 1) < 2,
    reason="needs Linux's /proc and 2+ cores (one thread is the default of a 1-core machine)",
)
@pytest.mark.parametrize("user_threads", [None, "2"])
def test_ipopt_factorizes_on_one_blas_thread_unless_the_user_chose(user_threads):
    """planner/_blas.py: the OpenBLAS inside the casadi wheel, which IPOPT's MUMPS runs on, starts
    one thread per core; a solver made with the planner's IPOPT options runs it on one (the
    library IPOPT loaded: the only one of its copies mapped). With OPENBLAS_NUM_THREADS=2 set
    (the damaged case for this check: the thread count the check reads is the user's) it stays
    at 2: the user's choice stands."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    if user_threads is not None:
        env["OPENBLAS_NUM_THREADS"] = user_threads
    out = subprocess.run(
        [sys.executable, "-c", _BLAS_PROBE], env=env, capture_output=True, text=True, check=True
    )
    probe = json.loads(out.stdout.strip().splitlines()[-1])
    assert len(probe["mapped"]) == 1 and re.search(r"\.so\.\d+$", probe["mapped"][0]), probe
    assert probe["threads"] == (1 if user_threads is None else int(user_threads)), probe


def _around_a_disc(between) -> OCP:
    """A point mass p'' = u in the plane from (-1, 0) to (1, 0) at rest in T = 2 s at minimum
    effort, kept out of the unit-half disc |p| >= 0.5 (a path constraint, ``between`` as given):
    the optimum runs along the disc's edge, and the polynomial between two nodes on that arc cuts
    the corner into the disc."""
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u", 2)
    f = ca.Function("f", [x, u], [ca.vertcat(x[2:], u)])
    gap = ca.Function("gap", [x, u], [ca.norm_2(x[:2]) - 0.5])
    return OCP(
        dynamics=f,
        x_lower=-np.inf,
        x_upper=np.inf,
        u_lower=-np.inf,
        u_upper=np.inf,
        x0_lower=[-1, 0, 0, 0],
        x0_upper=[-1, 0, 0, 0],
        xT_lower=[1, 0, 0, 0],
        xT_upper=[1, 0, 0, 0],
        running_costs={"effort": ca.Function("L", [x, u], [ca.sumsqr(u)])},
        weights={"effort": 1.0},
        T=2.0,
        path=[Constraint(gap, 0.0, np.inf, "gap", between)],
    )


def test_the_refinement_splits_where_a_path_constraint_is_violated_between_nodes():
    """Claim: on 6 intervals the path between the nodes enters the disc by more than the 20 um
    that the constraint allows (at least 5x); the refinement (with no residual to refine for)
    splits until no interval enters it by more than 20 um, measured apart from the solver on
    4001 samples of the refined path. Damaged (the same constraint without ``between``), the
    refinement keeps the 6 intervals and an entry above 0.1 mm."""

    def allowed(_x, g):
        return np.full(g.shape[1], 2e-5)

    guess = linear([-1, 0.01, 0, 0], [1, 0.01, 0, 0], 2.0, 2)
    entries = {}
    for label, between in (("checked", allowed), ("damaged", None)):
        solver = OCPSolver(_around_a_disc(between), make_transcription("radau", 3), SolverSettings())
        coarse = solver.solve(guess, uniform_fractions(6))
        assert coarse.success
        refined = solver.refine(coarse, 1.0)
        t = np.linspace(0.0, 2.0, 4001)
        p = refined.state_pp()(t)[:, :2]
        entries[label] = (refined.disc.N, 0.5 - np.min(np.linalg.norm(p, axis=1)))
        if label == "checked":
            assert solver.interval_path_violations(coarse).max() > 5.0
            assert solver.interval_path_violations(refined).max() <= 1.0
    N, entry = entries["checked"]
    assert N > 6 and entry <= 2e-5
    N, entry = entries["damaged"]
    assert N == 6 and entry > 1e-4
