"""Brute-force reference of the shipped obstacle scenario (issue 13): the zoo's independent
multistart (``benchmarks/zoo_reference.py``: its own Hermite-Simpson transcription, random starts
and basin refinement, none of planner's transcription, guesses or planning) with the scene's
clearances as a path constraint (>= scene.margin at every knot and midpoint).

    .venv/bin/python benchmarks/obstacles_reference.py [--starts 100] [--seed 0]

The clearances are the planner's CasADi signed distances
(:func:`planner.tasks.obstacles.clearance_function`), so the obstacle geometry is shared; what is
independent is the transcription and the search. Writes ``benchmarks/obstacles_reference.json``
(atomically) with the seed and the reference's figures; ``tests/test_obstacles.py`` reads it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from zoo_reference import SETTINGS, Case, reference, summary_line, write_atomic  # noqa: E402

from planner.tasks.obstacles import clearance_function, scene_of  # noqa: E402

SCENARIO = ROOT / "problems" / "seed003_obstacles_min_time.yaml"
OUT = ROOT / "benchmarks" / "obstacles_reference.json"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    case = Case(SCENARIO.stem, SCENARIO)
    case.path_constraint = clearance_function(case.problem, case.robot, scene_of(case.problem, case.robot))
    case.path_lower = float(case.problem.scene.margin)
    lo, hi = case.T0_range
    print(f"{case.name}: P={case.period:.4g}s T0 in [{lo:.3g}, {hi:.3g}]", flush=True)
    entry = reference(case, args.starts, args.seed, 0, lambda s: print(s, flush=True))
    data = {"seed": args.seed, "settings": SETTINGS, "problem": SCENARIO.name, "reference": entry}
    data["wall_s_this_run"] = time.perf_counter() - t0
    write_atomic(args.out, data)
    if "T_star_s" in entry:
        print(f"{summary_line(entry)} -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
