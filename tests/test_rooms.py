"""The restructured rooms keep their contracts: the package-level API, validated overrides,
planning failures reported as such (exit 1, not "bad input"), the robot built once, the old import
paths still working with a DeprecationWarning, and guess providers that return what they need."""

from __future__ import annotations

import importlib
import sys
import warnings

import numpy as np
import pytest
import yaml
from pydantic import ValidationError

import planner
from planner import robot as robot_module
from planner.cli import main
from planner.errors import PlanningError
from planner.guesses import PROVIDERS, GuessRequest
from planner.problem import Problem
from planner.tasks import build_ocp, load_robot

PAA_FAR = {
    "name": "paa_unreachable",
    "robot": {"name": "planar_paa"},
    "task": {
        "kind": "rest_to_rest",
        "initial": {"q": [0, 0, 0]},
        "final": {"end_effector": {"frame": "tip", "position": [10.0, 10.0, "free"]}},
    },
    "objective": "time",
    "horizon": {"T": "free", "min": 0.5, "max": 10.0, "guess": 3.0},
    "initial_guess": {"type": "passive_path", "passive_path": {"starts": 4}},
}


def test_the_package_api_reads_like_the_readme():
    """planner.plan, Problem, Trajectory, Robot, robots and the errors at package level."""
    for name in ("plan", "Problem", "Trajectory", "Robot", "robots", "PlanningError", "ProblemError"):
        assert hasattr(planner, name), name
    assert planner.plan is importlib.import_module("planner.planning").plan


def test_a_cli_override_is_validated_like_the_file(capsys):
    """--intervals 0 is refused (transcription.intervals >= 2) with exit 2 and one line, before
    any solve (it used to end in a ZeroDivisionError)."""
    code = main(
        ["solve", "problems/spong_acrobot_min_time.yaml", "--intervals", "0", "--out", "/nonexistent"]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "--intervals" in err and "spong_acrobot_min_time.yaml" in err


def test_assignments_to_a_problem_are_validated():
    problem = Problem.from_yaml("problems/spong_acrobot_min_time.yaml")
    with pytest.raises(ValidationError):
        problem.transcription.intervals = 1
    problem.transcription.intervals = 40
    assert problem.transcription.intervals == 40


def test_a_planning_failure_exits_1_not_2(tmp_path, capsys):
    """An end point 14 m away from a 3 m arm: the input is valid, the method finds no stage
    targets: PlanningError, exit 1 (not 2, "bad input")."""
    path = tmp_path / "far.yaml"
    path.write_text(yaml.safe_dump(PAA_FAR))
    assert main(["validate", str(path)]) == 0
    capsys.readouterr()
    code = main(["solve", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1 and "PlanningError" in err and "no stage targets reach" in err
    problem = Problem.from_yaml(path)
    with pytest.raises(PlanningError):
        planner.plan(problem)


def test_the_robot_is_built_once_and_the_urdf_parsed_once(monkeypatch):
    """load_robot parses the URDF once (the joint options go onto the same model)."""
    calls = []
    original = robot_module._parse_model
    monkeypatch.setattr(robot_module, "_parse_model", lambda *a: calls.append(a) or original(*a))
    problem = Problem.from_yaml("problems/spong_acrobot_min_time.yaml")
    robot = load_robot(problem)
    assert len(calls) == 1
    assert robot.effort_limit.tolist() == [8.0]
    assert robot.joints["joint1"].damping == 0.1 and robot.joints["joint2"].damping == 0.1


@pytest.mark.parametrize(
    "old, name, new",
    [
        ("planner.tasks", "plan", "planner.planning"),
        ("planner.tasks", "rewinding", "planner.guesses.rewinding"),
        ("planner.tasks", "rest_to_rest", "planner.methods.flatness"),
        ("planner.tasks.pipeline", "plan", "planner.planning.pipeline"),
        ("planner.tasks.target_angles", "sequential_targets", "planner.methods.target_angles"),
        ("planner.constraints", "momentum_drift", "planner.methods.motion_constraints"),
        ("planner.compare", "run_staged", "planner.closed_loop.staged_vs_optimal"),
        ("planner.study", "run_study", "planner.robustness"),
    ],
)
def test_old_import_paths_work_with_a_deprecation_warning(old, name, new):
    if old != "planner.tasks":  # a shim module warns when imported: import it afresh
        sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = getattr(importlib.import_module(old), name)
    assert any(issubclass(w.category, DeprecationWarning) for w in caught)
    target = importlib.import_module(new)
    expected = target.robustness if name == "run_study" else getattr(target, name)
    assert value is expected


@pytest.mark.slow  # two full solves (20-30 s): make test-fast stays under 3 minutes
def test_the_rewinding_provider_returns_its_torque_bound_instead_of_changing_the_ocp():
    """The rewinding guess of book 3.2 bounds |u| by its own peak: the provider returns the bound;
    the task it was given keeps its OCP bounds."""
    problem = Problem.from_yaml("problems/book_3_2_rewinding_acrobot.yaml")
    task = build_ocp(problem, load_robot(problem))
    before = task.ocp.u_upper.copy()
    provided = PROVIDERS["rewinding"].provide(GuessRequest(problem, task))
    assert np.array_equal(task.ocp.u_upper, before)
    assert provided.torque_bound is not None
    assert provided.torque_bound == pytest.approx([0.0737], abs=5e-4)
    bounded = task.with_torque_bound(provided.torque_bound)
    assert (
        bounded.ocp.u_upper[0] == pytest.approx(0.0737, abs=5e-4)
        and bounded.u_bounds[1][0] == bounded.ocp.u_upper[0]
    )


def test_every_registered_provider_has_the_one_signature():
    import inspect

    for name, provider in PROVIDERS.items():
        params = list(inspect.signature(provider.provide).parameters)
        assert params == ["request"], name
