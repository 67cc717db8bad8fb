"""Plan time of the shipped obstacle scenario (issue 13's benchmark; target: under 10 s on the
2-core machine), against the same file without its obstacles.

    python benchmarks/obstacles.py [--repeat 3]

Per variant: the median whole-pipeline wall time of ``planner.plan`` (``total_time_s``), T*, the
least clearance on the plan's 1 ms samples (independent check's distances), and the starts the
random search screened.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from _common import print_table

from planner.checking.clearance import clearances
from planner.planning import plan
from planner.problem import Problem

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "problems" / "seed003_obstacles_min_time.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scenario = Problem.from_yaml(SCENARIO)
    free = scenario.model_copy(deep=True)
    free.scene.obstacles = []
    rows = []
    for label, problem in (("three discs", scenario), ("no obstacles", free)):
        walls, result = [], None
        for _ in range(args.repeat):
            result = plan(problem)
            walls.append(result.total_time_s)
        t = result.trajectory.uniform_times(1e-3)
        least = clearances(scenario, result.robot, result.trajectory.q(t))[0].min()  # the discs' both times
        rows.append(
            [
                label,
                result.status,
                f"{result.trajectory.duration:.4f}",
                f"{statistics.median(walls):.1f}",
                f"{min(walls):.1f}-{max(walls):.1f}",
                f"{least:.4f}",
                str(len(result.screening.rows) if result.screening else 0),
            ]
        )
    print_table(
        ["variant", "status", "T* [s]", "median wall [s]", "range [s]", "least clearance [m]", "starts"], rows
    )


if __name__ == "__main__":
    main()
