"""Plan time of the shipped brake scenario and the real-time factor of its closed loop (issue 13's
benchmark; target: plan under 10 s on the 2-core machine).

    python benchmarks/brakes.py [--repeat 3]

Per plan (brake torques searched; the A/P chain's modes): the median whole-pipeline wall time of
``planner.plan`` (``total_time_s``) and T*. Then the closed loop of the searched plan on the
braked plant (``planner.sim.simulate_braked``, 1 kHz, TVLQR per phase): simulated seconds per
wall second, median of the repeats.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from _common import print_table

from planner.control.brake_tvlqr import BrakeTVLQR
from planner.planning import plan
from planner.problem import Problem
from planner.sim.braked import simulate_braked

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "problems" / "seed003_brakes_two_obstacles.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scenario = Problem.from_yaml(SCENARIO)
    chained = scenario.model_copy(deep=True)
    chained.initial_guess.type = "ap_chain"
    rows, searched = [], None
    for label, problem in (("brake torques searched", scenario), ("A/P chain's modes", chained)):
        walls, result = [], None
        for _ in range(args.repeat):
            result = plan(problem)
            walls.append(result.total_time_s)
        searched = searched or result
        rows.append(
            [
                label,
                result.status,
                f"{result.trajectory.duration:.4f}",
                f"{statistics.median(walls):.1f}",
                f"{min(walls):.1f}-{max(walls):.1f}",
            ]
        )
    print_table(["plan", "status", "T* [s]", "median wall [s]", "range [s]"], rows)
    tr = searched.trajectory
    duration = tr.duration + 3.0
    factors = []
    for _ in range(args.repeat):
        controller = BrakeTVLQR(searched.robot, tr, [2.0])
        started = time.perf_counter()
        simulate_braked(searched.robot, tr.brakes, [2.0], controller, tr.state(0)[0], duration)
        factors.append(duration / (time.perf_counter() - started))
    factor = statistics.median(factors)
    print(f"closed loop (braked plant, 1 kHz, {duration:.2f} s): real-time factor {factor:.2f}")


if __name__ == "__main__":
    main()
