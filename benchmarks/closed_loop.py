"""Closed-loop benchmark: 10 s of TVLQR at 1 kHz on the 2-link Acrobot (plant RK4 at 1 kHz),
through the Python loop and the compiled loop, and a 100-case batch.

Run: ``.venv/bin/python benchmarks/closed_loop.py [--repeat 5] [--cases 100]``. Prints two
Markdown tables.

The reference is the time-optimal swing-up of problems/spong_acrobot_min_time.yaml, planned
once here (not timed) as its verify section says. First table, the Python loop
(``simulate(..., compiled=False)``), medians over repeats:
- total [s] and real-time factor (10 s / total);
- plant [us/step]: one C++ RK4 step (4 x pinocchio::aba) called from Python;
- controller [us/call]: one TVLQR evaluation (reference lookup, gain, u = u_ff - K e);
- the rest of the loop (noise, delay queue, logging) [us/step].

Second table, in the same run: the compiled loop (``simulate``'s default for TVLQR: the schedule
sampled once, the loop in C++) against the Python loop, and a batch of ``--cases`` 10 s runs
(masses of both links scaled by 0.9 to 1.1, Gaussian measurement noise, a seed each) in one
``simulate_batch`` call, its real-time factor summed over the cases (cases x 10 s / wall time),
on 1 and 2 threads, and on 2 threads without the controller logs (``log=False``).
The batch's Python figure is ``--python-cases`` of its cases run one by one through the Python
loop, scaled to the batch (the full Python batch would take minutes).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from _common import median_time, print_table

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--python-cases", type=int, default=5)
    args = parser.parse_args()

    from planner.control import TVLQR
    from planner.planning import plan_reference
    from planner.problem import Problem
    from planner.sim import BodyScaling, MeasurementNoise, Perturbations, Plant, simulate, simulate_batch

    problem = Problem.from_yaml(ROOT / "problems" / "spong_acrobot_min_time.yaml")
    planned = plan_reference(problem)
    robot = planned.robot
    traj = planned.trajectory
    spec = problem.verify.tvlqr
    controller = TVLQR(robot, traj, Q=spec.Q, R=spec.R)
    x0 = np.array([np.pi, 0.0, 0.0, 0.0])
    total = median_time(
        lambda: simulate(robot, controller, x0, 10.0, plant_dt=1e-3, compiled=False), args.repeat
    )
    compiled = median_time(lambda: simulate(robot, controller, x0, 10.0, plant_dt=1e-3), args.repeat)

    plant = Plant(robot).compiled()
    x, u, extra = x0.copy(), np.zeros(1), np.zeros(2)
    n = 20000
    t_plant = median_time(lambda: [plant.step(x, u, extra, 1e-3) for _ in range(n)], args.repeat) / n
    times = np.linspace(0, 10, n)
    controller.reset(0.0, x0)
    t_ctrl = median_time(lambda: [controller(t, x0) for t in times], args.repeat) / n
    steps = 10000
    rest = total / steps - t_plant - t_ctrl
    print_table(
        [
            "run",
            "total [s]",
            "real-time factor",
            "plant [us/step]",
            "controller [us/call]",
            "rest of loop [us/step]",
        ],
        [
            [
                "10 s TVLQR at 1 kHz, Spong Acrobot (Python loop)",
                f"{total:.3f}",
                f"{10.0 / total:.1f}x",
                f"{t_plant * 1e6:.1f}",
                f"{t_ctrl * 1e6:.1f}",
                f"{rest * 1e6:.1f}",
            ]
        ],
    )
    print()

    rng = np.random.default_rng(0)
    scales = rng.uniform(0.9, 1.1, (args.cases, 2))
    noise = MeasurementNoise("gaussian", q=1e-3, v=1e-2)
    cases = [
        Perturbations(
            bodies={j: BodyScaling(mass=s) for j, s in zip(robot.joint_names, row, strict=True)},
            measurement_noise=noise,
        )
        for row in scales
    ]
    seeds = np.arange(args.cases)
    batch, ok = {}, {}
    configs = [(1, True), (2, True), (2, False)]  # (threads, controller log)
    for workers, log in configs:
        samples = []
        for _ in range(max(1, args.repeat // 2)):
            t0 = time.perf_counter()
            runs = simulate_batch(
                robot, controller, x0, 10.0, perturbations=cases, seeds=seeds, workers=workers, log=log
            )
            samples.append(time.perf_counter() - t0)
        batch[workers, log], ok[workers, log] = float(np.median(samples)), sum(r.ok for r in runs)
    k = min(args.python_cases, args.cases)
    t0 = time.perf_counter()
    for p, s in zip(cases[:k], seeds[:k], strict=True):
        simulate(robot, controller, x0, 10.0, perturbations=p, seed=int(s), compiled=False)
    python_batch = (time.perf_counter() - t0) / k * args.cases
    print_table(
        [
            "run",
            "Python loop [s]",
            "compiled [s]",
            "Python real-time factor",
            "compiled real-time factor",
            "speed-up",
        ],
        [
            [
                "10 s TVLQR at 1 kHz, Spong Acrobot",
                f"{total:.3f}",
                f"{compiled:.3f}",
                f"{10.0 / total:.1f}x",
                f"{10.0 / compiled:.0f}x",
                f"{total / compiled:.0f}x",
            ]
        ]
        + [
            [
                f"batch of {args.cases} x 10 s TVLQR, masses x U(0.9, 1.1), noise, {w} thread{'s' * (w > 1)}"
                f"{'' if log else ', no controller log'} ({ok[w, log]} ok)",
                f"{python_batch:.1f} (from {k} cases)",
                f"{batch[w, log]:.3f}",
                f"{10.0 * args.cases / python_batch:.1f}x summed",
                f"{10.0 * args.cases / batch[w, log]:.0f}x summed",
                f"{python_batch / batch[w, log]:.0f}x",
            ]
            for w, log in configs
        ],
    )


if __name__ == "__main__":
    main()
