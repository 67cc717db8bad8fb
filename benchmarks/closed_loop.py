"""Closed-loop benchmark: 10 s of TVLQR at 1 kHz on the 2-link Acrobot (plant RK4 at 1 kHz).

Run: ``.venv/bin/python benchmarks/closed_loop.py [--repeat 5]``. Prints a Markdown table.

The reference is the time-optimal swing-up of problems/spong_acrobot_min_time.yaml, planned
once here (not timed) as its verify section says. Columns, medians over repeats:
- total [s] and real-time factor (10 s / total);
- plant [us/step]: one C++ RK4 step (4 x pinocchio::aba) called from Python;
- controller [us/call]: one TVLQR evaluation (reference lookup, gain, u = u_ff - K e);
- the rest of the loop (noise, delay queue, logging) [us/step].
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from _common import median_time

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    from planner.control import TVLQR
    from planner.planning import plan_reference
    from planner.problem import Problem
    from planner.sim import Plant, simulate

    problem = Problem.from_yaml(ROOT / "problems" / "spong_acrobot_min_time.yaml")
    planned = plan_reference(problem)
    robot = planned.robot
    traj = planned.trajectory
    spec = problem.verify.tvlqr
    controller = TVLQR(robot, traj, Q=spec.Q, R=spec.R)
    x0 = np.array([np.pi, 0.0, 0.0, 0.0])
    total = median_time(lambda: simulate(robot, controller, x0, 10.0, plant_dt=1e-3), args.repeat)

    plant = Plant(robot).compiled()
    x, u, extra = x0.copy(), np.zeros(1), np.zeros(2)
    n = 20000
    t_plant = median_time(lambda: [plant.step(x, u, extra, 1e-3) for _ in range(n)], args.repeat) / n
    times = np.linspace(0, 10, n)
    controller.reset(0.0, x0)
    t_ctrl = median_time(lambda: [controller(t, x0) for t in times], args.repeat) / n
    steps = 10000
    rest = total / steps - t_plant - t_ctrl
    print(
        "| run | total [s] | real-time factor | plant [us/step] | controller [us/call] | rest of loop [us/step] |"
    )
    print("|---|---|---|---|---|---|")
    print(
        f"| 10 s TVLQR at 1 kHz, Spong Acrobot | {total:.3f} | {10.0 / total:.1f}x | {t_plant * 1e6:.1f} | "
        f"{t_ctrl * 1e6:.1f} | {rest * 1e6:.1f} |"
    )


if __name__ == "__main__":
    main()
