"""The default mesh refinement on robots nobody tuned (issue 11, item 5): from the same converged
fine solution of a zoo robot's minimal problem file, the default refinement (re-solve at degree 7,
split by the residual, halve where a bounded control is off its bounds until the cost settles)
against the residual-only refinement at the transcription's own degree (the former default, an
independent way to the same optimum).

The claim: the default reaches a passive residual of 1e-7 N m on at most 400 intervals and on no
more than the former (measured: 120 against 188 on pendubot_heavy_base, 231 against 471 on
acrobot_damped), and its T is not above the former's (the halving refines the piecewise-constant
control where the residual cannot see it: 3.618662 against 3.618721 s on acrobot_damped); both
pass the pipeline's verification at 1e-7 N m. The former refinement is the damaged case of the
interval count: on acrobot_damped it needs more than 400."""

from __future__ import annotations

from pathlib import Path

import pytest

from planner import Problem, plan
from planner.planning.steps import make_trajectory, ocp_solver, refine_mesh, verify_plan
from planner.problem import MeshRefinementSpec

ZOO = Path(__file__).parent / "zoo"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pendubot_heavy_base", "acrobot_damped"])
def test_the_default_refinement_reaches_1e_7_on_a_few_hundred_intervals(name):
    problem = Problem.from_yaml(ZOO / f"{name}.yaml")
    coarse_problem = problem.model_copy(deep=True)
    coarse_problem.transcription.mesh_refinement = None
    result = plan(coarse_problem)
    fine = result.solution
    assert fine.success, result.reason
    solver = ocp_solver(problem, result.task)
    tolerance = 1e-7
    tr_new = problem.transcription.model_copy(deep=True)
    tr_new.mesh_refinement = MeshRefinementSpec(tolerance=tolerance)
    tr_old = problem.transcription.model_copy(deep=True)
    tr_old.mesh_refinement = MeshRefinementSpec(
        tolerance=tolerance, degree=problem.transcription.degree, cost_tolerance=None
    )
    new = refine_mesh(solver, fine, tr_new)
    old = refine_mesh(solver, fine, tr_old)
    assert new.success and old.success
    for refined in (new, old):
        trajectory_problem = problem.model_copy(deep=True)
        trajectory_problem.outputs.verification.passive_residual = tolerance
        trajectory = make_trajectory(result.task, refined)
        verification = verify_plan(trajectory_problem, result.task, trajectory, refined.T)
        assert verification.ok and verification.max_passive_residual <= tolerance, verification
    assert new.disc.method.degree == 7 and old.disc.method.degree == problem.transcription.degree
    assert new.disc.N <= 400 and new.disc.N <= old.disc.N, (new.disc.N, old.disc.N)
    assert new.T <= old.T + 1e-9, (new.T, old.T)
    if name == "acrobot_damped":
        assert old.disc.N > 400, old.disc.N


@pytest.mark.slow
def test_the_refinement_stops_where_the_residual_stops_falling():
    """A refinement round that splits for the residual alone and does not lower the largest
    residual ends the refinement on the mesh before it (the residual is at its floor, the NLP's
    accuracy, which shorter intervals amplify). Spong's Acrobot at 1e-7 N m, started 1e-10 off its
    guess (seed 2): the plan ends on the unperturbed plan's 194 intervals at its T to 1e-9 s,
    verified. Without the rule it went on splitting (1.04e-7 N m on 194 intervals to 1.2e-4 on
    685), failed the check, and was refined again to 3365 intervals at T = 2.74199 s, 1e-4 s off:
    the damaged case these assertions reject."""
    from planner.problem import PerturbationSpec

    problem = Problem.from_yaml(Path(__file__).parents[1] / "problems" / "spong_acrobot_min_time.yaml")
    reference = plan(problem)
    problem.initial_guess.perturbation = PerturbationSpec(relative=1e-10, seed=2)
    perturbed = plan(problem)
    assert reference.solved and perturbed.solved, perturbed.reason
    kept = [s for s in perturbed.solution.steps if "residual not lower" in s.label]
    assert len(kept) == 1 and kept[0].label.endswith("kept 194 intervals)"), [s.label for s in kept]
    assert perturbed.solution.disc.N == reference.solution.disc.N == 194
    assert perturbed.solution.T == pytest.approx(reference.solution.T, abs=1e-9)


@pytest.mark.slow
def test_a_refinement_that_stops_above_its_tolerance_says_so(tmp_path, capsys):
    """Claim: when the refinement ends with its residual above the tolerance (here Spong's
    shipped problem refined to 1e-9 N m in one round: 1.5e-7 is left), `planner solve` says so in
    its log, with the residual; refined to 1e-6 in one round it meets the tolerance and the line
    is not there (the damaged twin: a message that always or never shows fails one of the two)."""
    from planner.cli import main

    text = (Path(__file__).parents[1] / "problems" / "spong_acrobot_min_time.yaml").read_text()
    logs = {}
    for tolerance in ("1.0e-9", "1.0e-6"):
        path = tmp_path / f"spong_{tolerance}.yaml"
        path.write_text(
            text.replace(
                "mesh_refinement: {tolerance: 1.0e-7}",
                f"mesh_refinement: {{tolerance: {tolerance}, max_rounds: 1}}",
            )
        )
        assert main(["solve", str(path), "--out", str(tmp_path / tolerance)]) == 0
        logs[tolerance] = " ".join(capsys.readouterr().err.split())
    assert "above the tolerance: the refinement stopped" in logs["1.0e-9"], logs["1.0e-9"][-400:]
    assert "above the tolerance" not in logs["1.0e-6"]
