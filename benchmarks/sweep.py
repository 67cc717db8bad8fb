"""Sweeps (issue 16): points per minute serially and on a LocalCluster, the scheduling overhead
per task, and verify's Monte-Carlo runs in this process and on a LocalCluster.

Run: ``.venv/bin/python benchmarks/sweep.py [--points 8] [--workers N] [--samples 200]``. The
sweep is 8 points of Spong's Acrobot (30 Radau intervals from the straight line, the
default mesh refinement: a few seconds a point) over the torque limit and the second link's length. Prints a
Markdown table: per executor,
the wall time of the whole sweep (the cluster's start-up and its workers' imports included, as
``planner sweep`` pays them) and of the points alone, points per minute, and the speed-up over
serial; then the overhead per task: the median round trip of a trivial task on the started
cluster against the median point's plan time. Then ``--samples`` Monte-Carlo runs of TVLQR
tracking the shipped Spong problem's reference (planned once, not timed), one after another in
this process (``planner verify``'s default) and as tasks of a LocalCluster (``--executor dask``,
its start-up included): the wall time of each, which says when the cluster pays.
Targets (issue 16, this 2-core machine): about 2x over serial; overhead under 5 % of a median task.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml
from _common import print_table

from planner.executors import default_workers, open_executor
from planner.sweep import Sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]

PROBLEM = (ROOT / "benchmarks" / "cheap_acrobot.yaml").read_text()
"""The sweep's base problem (tests/test_sweep.py sweeps it too)."""


def noop(x):
    return x


def sweep_file(directory: Path, points: int) -> Path:
    (directory / "bench.yaml").write_text(PROBLEM)
    limits = [8.0 + k for k in range((points + 1) // 2)]
    design = {"grid": {"robot.joints.joint2.effort_limit": limits, "robot.scale.link2.length": [0.9, 1.0]}}
    path = directory / "sweep.yaml"
    path.write_text(yaml.safe_dump({"name": "bench", "problem": "bench.yaml", **design}))
    return path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=8)
    parser.add_argument("--workers", type=int, default=default_workers())
    parser.add_argument("--samples", type=int, default=200, help="Monte-Carlo runs (0: none)")
    args = parser.parse_args()
    rows, results = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        path = sweep_file(Path(tmp), args.points)
        sweep = Sweep.from_yaml(path, points=list(range(args.points)))
        for kind in ("serial", "dask"):
            started = time.perf_counter()
            with open_executor(kind, workers=args.workers) as executor:
                report = run_sweep(sweep, Path(tmp) / kind, executor)
                where = executor.describe()
                total = time.perf_counter() - started
                if kind == "dask":
                    trips = []
                    for k in range(50):
                        t0 = time.perf_counter()
                        executor.submit(noop, k).result()
                        trips.append(time.perf_counter() - t0)
                    results["round_trip"] = statistics.median(trips)
            solved = sum(r["status"] == "solved" for r in report.rows)
            results[kind] = (total, report.wall_time_s, report.rows)
            rows.append(
                [
                    f"{kind} ({where})",
                    f"{total:.1f}",
                    f"{report.wall_time_s:.1f}",
                    f"{len(report.rows) / (total / 60):.1f}",
                    f"{results['serial'][0] / total:.2f}x",
                    f"{solved}/{len(report.rows)}",
                ]
            )
    print_table(["executor", "wall [s]", "points only [s]", "points/min", "speed-up", "solved"], rows)
    median_task = statistics.median(r["time_s"] for r in results["serial"][2])
    trip = results["round_trip"]
    print(
        f"\nscheduling overhead: median round trip of a trivial task {trip * 1e3:.1f} ms; "
        f"median point (serial) {median_task:.2f} s: {100 * trip / median_task:.2f} % of a task\n"
    )
    if args.samples > 0:
        monte_carlo(args.samples, args.workers)
    return 0


def monte_carlo(samples: int, workers: int) -> None:
    """verify's Monte-Carlo runs of the shipped Spong problem in this process and on Dask."""
    from planner.closed_loop import run_study
    from planner.planning import plan_reference
    from planner.problem import Problem
    from planner.robustness import initial_state
    from planner.tasks import load_robot

    problem = Problem.from_yaml(ROOT / "problems" / "spong_acrobot_min_time.yaml")
    problem.verify.controllers = ["tvlqr"]
    problem.verify.cases = [{"monte_carlo": {"samples": samples, "seed": 1, "params": 10, "delay": 2}}]
    robot = load_robot(problem)
    planned = plan_reference(problem, robot)
    reference = planned.trajectory
    x0 = initial_state(planned.task, reference)
    rows, walls = [], {}
    for kind in ("in process", "dask"):
        started = time.perf_counter()
        if kind == "dask":
            with open_executor("dask", workers=workers) as executor:
                study = run_study(problem, robot, reference, x0=x0, executor=executor)
                where = executor.describe()
        else:
            study = run_study(problem, robot, reference, x0=x0)
            where = "1 worker (this process)"
        walls[kind] = time.perf_counter() - started
        ok, total = study.successes()
        rows.append(
            [
                f"{kind} ({where})",
                f"{walls[kind]:.1f}",
                f"{1e3 * walls[kind] / total:.0f}",
                f"{walls['in process'] / walls[kind]:.2f}x",
                f"{ok}/{total}",
            ]
        )
    print(f"verify: {samples} Monte-Carlo runs of TVLQR on {problem.name}'s reference")
    print_table(["where", "wall [s]", "per run [ms]", "speed-up", "succeeded"], rows)


if __name__ == "__main__":
    sys.exit(main())
