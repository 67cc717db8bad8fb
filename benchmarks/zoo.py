"""The robot zoo (tests/zoo, issue 11): the default pipeline on minimal problem files, against
the brute-force references of ``benchmarks/zoo_reference.json`` (``benchmarks/zoo_reference.py``).

Run: ``.venv/bin/python benchmarks/zoo.py [--robots a,b] [--seed S] [--json out.json]``
(``--seed``: the random search's seed, ``initial_guess.random.seed``; default the files' 0: the
plans of other seeds show how much a result owes to its draw). Prints a Markdown
table: per robot, T* ours and the reference [s], cost ours / reference, whole-pipeline wall time
[s] (robot loading, screening, fine solve, refinement, verification) and three parts of it
(the screening's wall time; the builds and the solves of the fine and refinement NLPs), intervals
after refinement, starts screened (converged / screened), basin hops (improved / run, and the
last that improved), and the status; then the medians.
Targets (issue 11, this 2-core machine): zoo median <= 10 s, no robot above 60 s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

from _common import print_table

ROOT = Path(__file__).resolve().parents[1]
ZOO = ROOT / "tests" / "zoo"
REFERENCE = Path(__file__).resolve().parent / "zoo_reference.json"


def run(name: str, seed: int | None = None) -> dict:
    from planner import Problem, plan

    problem = Problem.from_yaml(ZOO / f"{name}.yaml")
    if seed is not None:
        problem.initial_guess.random.seed = seed
    started = time.perf_counter()
    result = plan(problem)
    wall = time.perf_counter() - started
    summary = result.summary()
    screening = summary.get("screening") or {}
    counts = screening.get("counts", {})
    hops = screening.get("hops", [])
    gains = [i + 1 for i, h in enumerate(hops) if h["improved"]]
    steps = summary.get("steps", [])
    return {
        "robot": name,
        "seed": problem.initial_guess.random.seed,
        "status": result.status,
        "T": summary["final_time"],
        "cost": summary["cost"],
        "wall_s": wall,
        "intervals": summary["transcription"]["intervals"],
        "screened": counts.get("screened"),
        "converged": counts.get("converged"),
        "hops": len(hops),
        "hops_improved": len(gains),
        "last_gain": gains[-1] if gains else 0,
        "hop_s": sum(h["solve_time_s"] for h in hops),
        # where the time went: the screening's wall time (its starts in worker processes), and
        # the NLP builds and solves of the fine mesh and the refinement rounds in this process
        "screening_s": (summary.get("screening") or {}).get("wall_time_s", 0.0),
        "build_s": sum(st["build_time_s"] for st in steps),
        "solve_s": sum(st["solve_time_s"] for st in steps),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", help="comma-separated zoo robots (default: all)")
    parser.add_argument("--seed", type=int, help="seed of the random search (default: the files' own, 0)")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    reference = json.loads(REFERENCE.read_text())["robots"]
    names = args.robots.split(",") if args.robots else sorted(p.stem for p in ZOO.glob("*.yaml"))
    rows, records = [], []
    for name in names:
        r = run(name, args.seed)
        ref = reference[name]
        r["T_reference"], r["cost_reference"] = ref["T_star_s"], ref["cost"]
        r["cost_ratio"] = r["cost"] / ref["cost"] if r["cost"] is not None else float("nan")
        records.append(r)
        rows.append(
            [
                name,
                f"{r['T']:.4f}",
                f"{ref['T_star_s']:.4f}",
                f"{r['cost_ratio']:.4f}",
                f"{r['wall_s']:.1f}",
                f"{r['screening_s']:.1f}",
                f"{r['build_s']:.1f}",
                f"{r['solve_s']:.1f}",
                str(r["intervals"]),
                f"{r['converged']}/{r['screened']}",
                f"{r['hops_improved']}/{r['hops']} ({r['last_gain']})",
                r["status"],
            ]
        )
        print(
            f"{name}: {r['status']}, T = {r['T']:.5g} s (reference {ref['T_star_s']:.5g}), {r['wall_s']:.1f} s",
            file=sys.stderr,
        )
    print_table(
        [
            "robot",
            "T* ours [s]",
            "T* reference [s]",
            "cost ours / ref",
            "wall [s]",
            "screening [s]",
            "NLP builds [s]",
            "NLP solves [s]",
            "intervals",
            "starts",
            "hops",
            "status",
        ],
        rows,
    )
    walls = [r["wall_s"] for r in records]
    ratios = [r["cost_ratio"] for r in records]
    print(
        f"\nmedian wall {statistics.median(walls):.1f} s, max {max(walls):.1f} s; "
        f"median cost ratio {statistics.median(ratios):.4f}, max {max(ratios):.4f}; "
        f"within 0.5 % of the reference (or below it) {sum(x <= 1.005 for x in ratios)} of {len(ratios)}; "
        f"solved {sum(r['status'] == 'solved' for r in records)} of {len(records)}"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
