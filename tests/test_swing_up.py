"""Book 3.2's rewinding method, the time-optimal swing-ups, and every shipped problem.

Slow: these are full solves (rewinding searches, multistart, mesh refinement).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from planner.cli import main
from planner.guesses.rewinding import _Fall
from planner.planning import plan
from planner.problem import Problem, RewindingSpec
from planner.robots import load

ROOT = Path(__file__).parents[1]
pytestmark = pytest.mark.slow


def problem(name: str) -> Problem:
    return Problem.from_yaml(ROOT / "problems" / f"{name}.yaml")


_PLANS: dict[str, object] = {}


def planned(p: Problem):
    """``plan(p)``, computed once per module for the same problem content: the module fixtures
    below and the CLI test of the same shipped file (`planner solve` plans exactly this problem)
    share one plan instead of computing it twice. Problems changed by a test (N, perturbations)
    have other content and plan afresh."""
    key = p.model_dump_json()
    if key not in _PLANS:
        _PLANS[key] = plan(p)
    return _PLANS[key]


# the problem each module fixture plans (with `planned`)
FIXTURE_PROBLEM = {
    "book_3_2": "book_3_2_rewinding_acrobot",
    "spong": "spong_acrobot_min_time",
    "book_3_1": "book_3_1_pendubot_swing_up",
    "book_4_4": "book_4_4_planar_pa3",
    "seed003_obstacles": "seed003_obstacles_min_time",
    "seed001_ppr": "seed001_ppr_min_time",
}


def xdist_group_of(item) -> str | None:
    """The xdist group of a test of this module (tests/conftest.py): the problem it plans, so that
    the tests of one problem share a worker and its one plan (`planned`; the fragility tests'
    references are these plans), and different problems spread over the workers. The N test
    plans other transcriptions: a group of its own."""
    callspec = getattr(item, "callspec", None)
    name = callspec.params.get("name") if callspec is not None else None
    if name is not None and item.originalname == "test_minimal_time_does_not_depend_on_N":
        return f"N-{name}"
    if name is None:
        name = next((FIXTURE_PROBLEM[f] for f in item.fixturenames if f in FIXTURE_PROBLEM), None)
    return name


@pytest.fixture(scope="module")
def book_3_2():
    return planned(problem("book_3_2_rewinding_acrobot"))


def test_book_3_2_settling_time_is_irregular_in_mu():
    """Book: t_d = 4.0 s, smallest at mu = 0.00182 (eps = 0.01, 1 ms steps, set (3.78)).

    With t_d = the first entry into (3.78) (our RK4 at 1 ms on the Pinocchio plant):
    t_d(0.00182) = 7.268 s but t_d(0.00138) = 4.196 s; the independent check behind the digest
    found 7.72 s and 4.23 s (its integrator differs slightly; the first entry is a threshold
    crossing, sensitive to the last digits). With the angles alone the set is entered in
    1.239 s, while the arm is still swinging through the bottom. So the book's 4.0 s at 0.00182
    does not reproduce under any of these definitions; its magnitude (about 4 s) does, at a
    different mu. Values to one integration step (1 ms)."""
    robot = load("book_acrobot_3_2")
    fall = _Fall(robot, np.array([0.01, 0, 0, 0]), np.array([np.pi, 0, 0, 0]), RewindingSpec())
    assert fall.t_d(0.00182, "first_entry") == pytest.approx(7.268, abs=1e-3)
    assert fall.t_d(0.00138, "first_entry") == pytest.approx(4.196, abs=1e-3)
    assert fall.t_d(0.00182, "angles") == pytest.approx(1.239, abs=1e-3)


def test_book_3_2_global_mu_search(book_3_2):
    """The grid (0.00002 steps on [0.0012, 0.003]) then bounded refinement: the search keeps the
    best settling time it saw, at least as good as the best grid point (4.196 s at 0.00138): 2.247 s
    at mu = 0.001825 (the README's figures, at the precision printed), and
    the rewound trajectory is an exact solution (undamped plant) from the settling set to 0.01 rad
    off upright at rest."""
    rw = book_3_2.rewinding
    assert rw.definition == "first_entry" and rw.settled and rw.exact
    assert len(rw.mu_grid) == 91
    assert rw.t_d <= np.nanmin(rw.t_d_grid[np.isfinite(rw.t_d_grid)]) + 1e-12
    assert np.nanmin(rw.t_d_grid) == pytest.approx(4.196, abs=1e-3)
    assert rw.t_d < 4.0
    assert rw.t_d == pytest.approx(2.247, abs=5e-4) and rw.mu == pytest.approx(0.001825, abs=5e-7)  # README
    end = rw.trajectory.state(rw.trajectory.tf)[0]
    np.testing.assert_allclose(end, [0.01, 0, 0, 0], atol=1e-12)
    start = rw.trajectory.state(0.0)[0]
    assert abs(start[0] - np.pi) < 0.05 * np.pi and np.all(np.abs(start[2:]) < 0.05)
    assert rw.max_abs_u[0] == pytest.approx(0.0737, abs=5e-4)  # the digest's ~0.073 N m


def test_book_3_2_time_optimal_beats_the_book_and_the_rewinding(book_3_2):
    """Under the rewinding trajectory's own torque bound, the time-optimal swing-up from rest to
    rest is strictly shorter than the book's 4.0 s and than our t_d: T* = 0.9526 s (README, to
    the 4 decimals printed); the summary's ratios equal the README's 0.238 (vs the book's 4.0 s)
    and 0.424 (vs our t_d = 2.247 s), to the 3 decimals printed; the plan is bang-bang at that
    bound (its peak equals the rewinding's peak to 1e-6 relative: a plan that left torque unused
    would fail); the solution verifies (passive residual < 1e-6 N m, bounds to 1e-6)."""
    s = book_3_2.summary()
    assert book_3_2.solved, book_3_2.reason
    T, t_d = s["final_time"], s["rewinding"]["t_d"]
    assert T < 4.0 and T < t_d
    assert T == pytest.approx(0.9526, abs=5e-5)  # README
    assert s["comparison"]["final_time_over_book_t_d"] == pytest.approx(0.238, abs=5e-4)  # README
    assert s["comparison"]["final_time_over_rewinding_t_d"] == pytest.approx(0.424, abs=5e-4)  # README
    assert s["max_abs_u"]["joint2"] == pytest.approx(s["rewinding"]["max_abs_u"][0], rel=1e-6)
    assert s["max_passive_residual"] < 1e-6 and s["max_bound_violation"] < 1e-6


# README, Results: Spong's T* at N = 40 / 100 / 200 (no refinement), to the 4 decimals printed
T_BY_N = {"spong_acrobot_min_time": (2.7420, 2.7425, 2.7421)}


@pytest.mark.parametrize("name", ["spong_acrobot_min_time", "book_3_2_rewinding_acrobot"])
def test_minimal_time_does_not_depend_on_N(name):
    """A local minimum is a defect: for N = 40, 100 and 200 intervals (no mesh refinement) the
    minimal time agrees within 1 %. For Spong's Acrobot the README prints each T* (2.7420 /
    2.7425 / 2.7421 s, asserted to 5e-5 s) and the N-spread max/min - 1 = 0.02 % (asserted to
    the one digit printed: in [0.015, 0.025) %)."""
    times = []
    for N in (40, 100, 200):
        p = problem(name)
        p.transcription.intervals = N
        p.transcription.mesh_refinement = None
        result = plan(p)
        assert result.solution.success, (N, result.solution.result.status)
        times.append(result.solution.T)
    assert max(times) / min(times) - 1 < 0.01, times
    if name in T_BY_N:
        np.testing.assert_allclose(times, T_BY_N[name], atol=5e-5, err_msg=str(times))
        assert 1.5e-4 <= max(times) / min(times) - 1 < 2.5e-4, times


# solved and verified by their own tests (with more checks): tests/test_planar.py plans the
# chapter-4 problems, tests/test_nmpc.py the reference of the NMPC tracking problem,
# tests/test_brakes_planning.py the brake scenario (written, then passed by planner check); book
# 3.4's two files are the two-stage law's (`planner verify` with no plan, tests/test_book_controllers.py)
SOLVED_ELSEWHERE = {
    "book_4_2_planar_acrobot",
    "book_4_3_planar_paa",
    "nmpc_spong_tracking",
    "seed003_brakes_two_obstacles",
    "book_3_4_case1_two_stage",
    "book_3_4_case2_two_stage",
}
SHIPPED = sorted(  # sweep_*.yaml are sweep files (planner sweep; tests/test_sweep.py)
    p.stem
    for p in (ROOT / "problems").glob("*.yaml")
    if p.stem not in SOLVED_ELSEWHERE and not p.stem.startswith("sweep_")
)


# README, Results: the figures of each shipped problem's summary.json, (value, tolerance) at the
# precision printed. Seed 003's interval count after refinement is not asserted (nor printed any more):
# it follows the refinement's settings and changed with the code (972 when the README row was
# written, at d085ee1; 1211 now), so it is not a result of the problem.
PUBLISHED = {
    "spong_acrobot_min_time": {"final_time": (2.74189, 5e-6)},
    "book_3_2_rewinding_acrobot": {"final_time": (0.9526, 5e-5)},
    "book_3_1_pendubot_swing_up": {"final_time": (5.5856, 5e-5)},
    "seed003_rest_to_rest": {"cost": (1.297, 5e-4)},
    "book_4_4_planar_pa3": {"final_time": (2.363, 5e-4)},
    "seed002_reorientation": {"cost": (0.384, 5e-4)},
    "seed003_obstacles_min_time": {"final_time": (1.6083, 5e-5)},
    "seed001_ppr_min_time": {"final_time": (5.1176, 5e-5)},
}


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_problem_solves_and_verifies(name, tmp_path, capsys):
    """planner solve exits 0; passive-joint residual < 1e-6 N m on the dense resampling and
    bounds respected to 1e-6; CSV, MCAP, summary and plots written; the README's T* or cost of
    the problem (PUBLISHED) to the precision printed; and `planner check` of the written
    trajectory.csv against the problem (re-read from the file at its 1 ms samples, with the
    open-loop re-simulation) exits 0: every item within its tolerance. Its damaged inputs are in
    tests/test_check.py."""
    import planner.planning

    out = tmp_path / name
    with pytest.MonkeyPatch.context() as patch:  # the module's one plan of this file (planned)
        patch.setattr(planner.planning, "plan", lambda p, **_options: planned(p))
        code = main(["solve", str(ROOT / "problems" / f"{name}.yaml"), "--out", str(out), "--quiet"])
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert code == 0, summary["reason"]
    assert summary["status"] == "solved"
    assert summary["max_passive_residual"] < 1e-6
    assert summary["max_bound_violation"] < 1e-6
    for key, (value, tolerance) in PUBLISHED.get(name, {}).items():
        assert summary[key] == pytest.approx(value, abs=tolerance), (key, summary[key])
    if name == "spong_acrobot_min_time":  # README: fewer than 200 intervals of degree 7, below 1e-7 N m
        tr = summary["transcription"]
        assert tr["degree_final"] == 7 and tr["intervals"] < 200, tr
        assert summary["max_passive_residual"] < 1e-7
    for f in ("trajectory.csv", "trajectory.mcap", "angles.png", "torques.png", "strobe.png"):
        assert (out / f).is_file()
    problem_file = str(ROOT / "problems" / f"{name}.yaml")
    code = main(["check", str(out / "trajectory.csv"), "--problem", problem_file])
    assert code == 0, capsys.readouterr().err


@pytest.fixture(scope="module")
def spong():
    return planned(problem("spong_acrobot_min_time"))


@pytest.fixture(scope="module")
def book_3_1():
    return planned(problem("book_3_1_pendubot_swing_up"))


@pytest.fixture(scope="module")
def book_4_4():
    return planned(problem("book_4_4_planar_pa3"))


@pytest.fixture(scope="module")
def seed003_obstacles():
    return planned(problem("seed003_obstacles_min_time"))


@pytest.fixture(scope="module")
def seed001_ppr():
    return planned(problem("seed001_ppr_min_time"))


def test_seed003_obstacles_cost_time_and_keep_the_margin(seed003_obstacles):
    """README, obstacles: among its three discs the seed-003 arm needs T* = 1.6083 s (within 0.5 %
    of the independent brute-force reference, 1.6082 s: at most 1.005 times it), against
    1.5223 s for the same file without them (whose plan the independent check finds 1.6 cm
    inside a disc); the plan keeps the 1 cm margin, reached (to 1e-4 m on its 1 ms samples: the
    constraint is active) and checked independently."""
    from planner.checking import check
    from planner.checking.clearance import clearances

    p = problem("seed003_obstacles_min_time")
    result = seed003_obstacles
    assert result.solved, result.reason
    # the independent multistart (benchmarks/obstacles_reference.py, 100 starts, seed recorded)
    ref = json.loads((ROOT / "benchmarks" / "obstacles_reference.json").read_text())
    assert ref["seed"] == 0 and ref["reference"]["starts"] == 100
    assert result.trajectory.duration <= 1.005 * ref["reference"]["T_star_s"]
    t = result.trajectory.uniform_times(1e-3)
    assert clearances(p, result.robot, result.trajectory.q(t))[0].min() == pytest.approx(0.01, abs=1e-4)
    free = p.model_copy(deep=True)
    free.scene.obstacles = []
    unobstructed = planned(free)
    assert unobstructed.solved, unobstructed.reason
    assert unobstructed.trajectory.duration == pytest.approx(1.5223, abs=5e-5)
    damaged = check(unobstructed.trajectory, p, robot=unobstructed.robot, simulate=False)
    assert not damaged["clearance"].ok, damaged["clearance"]
    assert damaged["clearance"].figure == pytest.approx(0.016, abs=5e-4), damaged["clearance"]


def test_seed003_obstacles_closed_loop_reports_clearance_and_fails_on_collision(seed003_obstacles):
    """Claim: `planner verify`'s study (TVLQR tracking the plan, nominal plant) reports the least
    clearance along the closed loop, here positive (the loop passes the discs) with the goal
    reached; with every disc 2 cm larger in the problem (the same reference and loop), the run
    reaches the goal as before but enters a disc, and is not a success."""
    from planner.closed_loop.study import run_study

    p = problem("seed003_obstacles_min_time")
    result = seed003_obstacles
    study = run_study(p, result.robot, result.trajectory, controllers=["tvlqr"], case_sets=["nominal"])
    (row,) = study.table()
    assert row["success"] and 0 < row["least_clearance"] < 0.02, row
    grown = p.model_copy(deep=True)
    for disc in grown.scene.obstacles:
        disc.radius += 0.02
    study = run_study(grown, result.robot, result.trajectory, controllers=["tvlqr"], case_sets=["nominal"])
    (damaged,) = study.table()
    assert damaged["final_error"] == pytest.approx(row["final_error"], rel=1e-9)
    assert damaged["least_clearance"] < 0 and not damaged["success"], damaged


FRAGILITY_REFERENCE = {
    "spong_acrobot_min_time": "spong",
    "book_3_2_rewinding_acrobot": "book_3_2",
    "book_3_1_pendubot_swing_up": "book_3_1",
    "book_4_4_planar_pa3": "book_4_4",
    "seed003_obstacles_min_time": "seed003_obstacles",
    "seed001_ppr_min_time": "seed001_ppr",
}


def _iterations(result) -> int:
    """NLP iterations of a plan's search: its screened starts (if it screens) and its fine solves."""
    screened = sum(r["iterations"] for r in result.screening.rows) if result.screening else 0
    return screened + sum(c.iterations for c in result.candidates)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("name", sorted(FRAGILITY_REFERENCE))
def test_a_shipped_minimum_time_plan_does_not_hang_on_rounding(name, seed, request):
    """Issue 11's fragility test for the shipped minimum-time problems besides book 4.2 and 4.3
    (their own tests are in test_planar.py; 4.4's reference is the plan of the shipped-problem
    test above, 60-70 s, shared): every guess scaled by 1 + 1e-10 r, r ~ N(0, 1)
    seeded, reaches the unperturbed plan's T* within 0.1 % with at most twice its NLP
    iterations, and solved (verified, independent check)."""
    from planner.problem import PerturbationSpec

    reference = request.getfixturevalue(FRAGILITY_REFERENCE[name])
    p = problem(name)
    p.initial_guess.perturbation = PerturbationSpec(relative=1e-10, seed=seed)
    perturbed = plan(p)
    assert perturbed.solved, perturbed.reason
    assert perturbed.trajectory.duration == pytest.approx(reference.trajectory.duration, rel=1e-3)
    iterations = (_iterations(perturbed), _iterations(reference))
    assert iterations[0] <= 2 * iterations[1], iterations
