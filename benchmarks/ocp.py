"""Optimal-control benchmark: time-optimal swing-ups on N = 40, 100, 200 Radau intervals (degree 3).

Run: ``.venv/bin/python benchmarks/ocp.py [--repeat 3]``. Prints a Markdown table.

For each shipped swing-up problem the warm start is the problem's rewinding trajectory (the
Pendubot: the linear guess, which wins in its pipeline), the same for every N, and the problem's continuation schedule is solved on one NLP (the effort weights
are NLP parameters). Columns:
- build [s]: NLP construction (the mapped interval function, IPOPT with the exact Hessian
  assembled from one interval's: planner.ocp.derivatives, benchmarks/nlp_build.py), median over
  repeats;
- solve [s]: all solves of the schedule, median; iterations: their total;
- T* [s]: minimal time at the last step (no mesh refinement: the raw N-interval solution);
- build + solve [s], and solve / N relative to N = 40 (linear growth gives 1.0).
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import numpy as np
from _common import print_table

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ["spong_acrobot_min_time", "book_3_2_rewinding_acrobot", "book_3_1_pendubot_swing_up"]
SIZES = [40, 100, 200]
# the candidate that wins in the pipeline (summary.json "winner"); the others start from rewinding
WINNING_GUESS = {"book_3_1_pendubot_swing_up": "linear"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--problems", nargs="*", default=PROBLEMS)
    args = parser.parse_args()

    from planner.guesses.rewinding import rewinding
    from planner.ocp import SolverSettings, make_transcription
    from planner.ocp.guess import from_trajectory, linear
    from planner.ocp.solve import OCPSolver, uniform_fractions
    from planner.planning import continuation_schedule
    from planner.problem import Problem
    from planner.tasks import build_ocp, load_robot

    rows = []
    for name in args.problems:
        problem = Problem.from_yaml(ROOT / "problems" / f"{name}.yaml")
        robot = load_robot(problem)
        task = build_ocp(problem, robot)
        if WINNING_GUESS.get(name) == "linear":
            guess = linear(task.x0_guess, task.xT_guess, task.ocp.T_guess, task.ocp.nu)
        else:
            rw = rewinding(robot, task.xT_guess, task.x0_guess, problem.initial_guess.rewinding)
            if problem.initial_guess.rewinding.torque_bound:
                task.ocp.u_lower[: task.nu], task.ocp.u_upper[: task.nu] = -rw.max_abs_u, rw.max_abs_u
            guess = from_trajectory(rw.trajectory, task.ocp.nu, "rewinding")
            guess.T = float(np.clip(guess.T, *task.ocp.T_bounds))
        schedule = continuation_schedule(problem)
        s = problem.solver
        base = None
        for N in SIZES:
            builds, solves = [], []
            for _ in range(args.repeat):
                solver = OCPSolver(
                    task.ocp,
                    make_transcription("radau", 3),
                    SolverSettings(s.name, s.max_iterations, s.tolerance),
                )
                solution = solver.solve(guess, uniform_fractions(N), schedule)
                builds.append(solution.build_time_s)
                solves.append(solution.solve_time_s)
            build, solve = statistics.median(builds), statistics.median(solves)
            base = base or solve / N
            rows.append(
                [
                    name,
                    str(N),
                    f"{build:.3f}",
                    f"{solve:.3f}",
                    str(solution.iterations),
                    "yes" if solution.success else solution.result.status,
                    f"{solution.T:.5f}",
                    f"{build + solve:.3f}",
                    f"{(solve / N) / base:.2f}",
                ]
            )
    header = [
        "problem",
        "N",
        "build [s]",
        "solve [s]",
        "iterations",
        "converged",
        "T* [s]",
        "build + solve [s]",
        "solve/N vs N=40",
    ]
    print_table(header, rows)


if __name__ == "__main__":
    main()
