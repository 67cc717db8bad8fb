"""planner verify and planner simulate on a small planar problem."""

from __future__ import annotations

import json

import yaml

from planner.cli import main

TINY = {
    "name": "tiny_closed_loop",
    "robot": {"name": "seed003_arm", "joints": {"joint1": {"effort_limit": 5.0}}},
    "task": {"kind": "rest_to_rest", "initial": {"q": [0, 0]}, "final": {"q": ["pi/4", 0]}},
    "objective": "effort",
    "horizon": {"T": 2.0},
    "transcription": {
        "method": "radau",
        "degree": 5,
        "intervals": 40,
        "mesh_refinement": {"tolerance": 5e-7},
    },
    "initial_guess": {"type": "linear"},
    "verify": {
        "controllers": ["tvlqr", "collocated_pfl"],
        "cases": ["nominal", "delays"],
        "duration": 3.0,
        "tvlqr": {"Q": [10, 10, 1, 1], "R": 0.1},
    },
}


def test_verify_prints_the_table_and_writes_json(tmp_path, capsys):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    code = main(["verify", str(path), "--out", str(tmp_path / "v"), "--quiet"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "tvlqr" in out and "delay 5 samples" in out
    rows = json.loads((tmp_path / "v" / "verify.json").read_text())["runs"]
    assert len(rows) == 2 * 6
    nominal = [r for r in rows if r["case"] == "nominal"]
    assert all(r["success"] for r in nominal), nominal
    assert (tmp_path / "v" / "closed_loop_tvlqr.csv").is_file()


def test_simulate_writes_closed_loop_outputs(tmp_path, capsys):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "sim"
    assert main(["simulate", str(path), "--controller", "tvlqr", "--out", str(out)]) == 0
    capsys.readouterr()
    for name in (
        "closed_loop.csv",
        "closed_loop.mcap",
        "controller_log.csv",
        "scores.json",
        "angles.png",
        "strobe.png",
    ):
        assert (out / name).is_file(), name
    scores = json.loads((out / "scores.json").read_text())
    assert scores["success"] and scores["scores"]["final_error"] < 1e-2
    # plan.csv at the plan's own sample period (1 ms here: the check resolved it there), and at a
    # finer one where `planner solve` needed it (PlanResult.sample_period)
    import numpy as np

    from planner.output import write_simulation
    from planner.problem import Problem
    from planner.robustness import robustness

    t = np.loadtxt(out / "plan.csv", delimiter=",", skiprows=1, usecols=0)
    assert np.allclose(np.diff(t)[:-1], 1e-3, rtol=0, atol=1e-9)
    study = robustness(Problem.from_yaml(path), controllers=["tvlqr"], case_sets=["nominal"])
    assert study.plan.sample_period == 1e-3
    write_simulation(study.runs[0], study.robot, tmp_path / "fine", plan=study.reference, plan_period=5e-4)
    t = np.loadtxt(tmp_path / "fine" / "plan.csv", delimiter=",", skiprows=1, usecols=0)
    assert np.allclose(np.diff(t)[:-1], 5e-4, rtol=0, atol=1e-9)
