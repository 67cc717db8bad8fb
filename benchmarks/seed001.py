"""Seed 001's PPR arm (issue 15's benchmark row; target: each shipped problem plans in under 30 s on
the 2-core machine): the shipped minimum-time problem and the same task under the
geometric-phase run's peak forces, against the seed's 11.95 s.

    python benchmarks/seed001.py [--repeat 3]

Per variant: the median whole-pipeline wall time of ``planner.plan`` (``total_time_s``), T*, the
intervals after refinement, and T* / 11.95 s.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from _common import print_table

from planner.planning import plan
from planner.problem import Problem

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "problems" / "seed001_ppr_min_time.yaml"
SEED_TIME = 11.95
"""Seed 001, 3.3.2: the geometric-phase method's xi3 = 0 after 11.95 s."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    text = SHIPPED.read_text()
    peaks = "joints: {joint1: {effort_limit: 2.598}, joint2: {effort_limit: 1.464}}"
    variants = (
        (r"\|F\| <= 1 N (shipped)", Problem.from_text(text, SHIPPED)),
        (
            "the method's peaks 2.598 / 1.464 N",
            Problem.from_text(text.replace("all_joints: {effort_limit: 1.0}", peaks)),
        ),
    )
    rows = []
    for label, problem in variants:
        walls, result = [], None
        for _ in range(args.repeat):
            result = plan(problem)
            walls.append(result.total_time_s)
        T = result.trajectory.duration
        rows.append(
            [
                label,
                result.status,
                f"{T:.4f}",
                f"{statistics.median(walls):.1f}",
                f"{min(walls):.1f}-{max(walls):.1f}",
                str(result.summary()["transcription"]["intervals"]),
                f"{T / SEED_TIME:.3f}",
            ]
        )
    print_table(
        ["variant", "status", "T* [s]", "median wall [s]", "range [s]", "intervals", "T* / 11.95 s"], rows
    )


if __name__ == "__main__":
    main()
