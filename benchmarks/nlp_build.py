"""NLP build benchmark: the IPOPT solver of Spong's swing-up at N Radau-3 intervals, with the
derivatives assembled from one interval's (planner.ocp.derivatives, the default) against CasADi
differentiating the whole expanded NLP (``SolverSettings(assembled=False)``).

Run: ``.venv/bin/python benchmarks/nlp_build.py [--repeat 3]``. Prints a Markdown table of CPU
seconds (``time.process_time``: the machines are shared; wall time would measure the neighbours),
medians over the repeats (CasADi's own at N >= 1000: one run, it takes tens of seconds), and one
cold solve from the linear guess at N = 100 with each, so the build's saving is not paid back in
the solve. A mesh refinement builds one solver per round.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from _common import print_table

ROOT = Path(__file__).resolve().parents[1]
SIZES = [100, 500, 1000, 2000]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    from planner.guesses import linear_guess
    from planner.ocp import SolverSettings, make_transcription
    from planner.ocp.nlp import Solver
    from planner.problem import Problem
    from planner.tasks import build_ocp, load_robot

    problem = Problem.from_yaml(ROOT / "problems" / "spong_acrobot_min_time.yaml")
    task = build_ocp(problem, load_robot(problem))
    method = make_transcription("radau", 3)

    def build(N: int, assembled: bool) -> tuple[float, Solver]:
        disc = method.build(task.ocp, np.full(N, 1.0 / N))
        t0 = time.process_time()
        solver = Solver(disc, SolverSettings(assembled=assembled))
        return time.process_time() - t0, solver

    rows = []
    for N in SIZES:
        ours = statistics.median(build(N, True)[0] for _ in range(args.repeat))
        theirs = statistics.median(build(N, False)[0] for _ in range(1 if N >= 1000 else args.repeat))
        rows.append([str(N), f"{ours:.2f}", f"{theirs:.2f}", f"{theirs / ours:.0f}x"])
    print_table(["N", "assembled build [s CPU]", "CasADi's own [s CPU]", "ratio"], rows)

    guess = linear_guess(task)
    weights = task.ocp.weight_vector({})
    solve_rows = []
    for assembled in (True, False):
        _, solver = build(100, assembled)
        w0 = solver.disc.guess(guess.state, guess.control, guess.T)
        t0 = time.process_time()
        result = solver.solve(w0, weights)
        cpu = time.process_time() - t0
        solve_rows.append(
            [
                "assembled" if assembled else "CasADi's own",
                f"{cpu:.2f}",
                str(result.iterations),
                f"{1e3 * cpu / max(result.iterations, 1):.2f}",
                f"{result.cost:.8f}",
            ]
        )
    print()
    print_table(["N = 100, cold solve", "solve [s CPU]", "iterations", "ms / iteration", "cost"], solve_rows)


if __name__ == "__main__":
    main()
