"""Bridge benchmark: generation time (cold and cached), SX sizes, forward-dynamics evaluation.

Run: ``.venv/bin/python benchmarks/bridge.py`` (or ``make bench``). Prints a Markdown table.

Columns
- cold [ms]: ``robots.load(name)`` plus the bridge run (URDF -> Pinocchio on SX -> serialized
  functions -> disk cache) plus deserializing ``forward_dynamics``, with an empty cache.
- cached [ms]: the same with the cache filled (median of 5 fresh Robot objects).
- ABA instr.: instructions of the SX ``forward_dynamics`` function.
- SX / codegen [us]: per-evaluation kernel time of ``forward_dynamics`` interpreted (SX virtual
  machine) and code-generated (``planner.codegen``, gcc -O3), amortized over a ``map`` of 2000
  states so that Python's call overhead is excluded.
- pin.aba C++ [us]: Pinocchio's numeric ABA timed in C++ on random states (no Python).
- codegen / pin.aba: the ratio of the two kernel times (target: <= 3 for the Panda).
- py call [us]: one call from Python of the code-generated function and of ``pin.aba`` with
  NumPy arguments (what a Python loop pays).
"""

from __future__ import annotations

import os
import tempfile

import pinocchio as pin
from _common import median_time, print_table

EXTERNAL = [
    "example-robot-data:double_pendulum",
    "example-robot-data:ur5",
    "example-robot-data:panda",
]
"""Robots from example-robot-data, after every built-in robot (``robots.BUILTIN``)."""
N_MAP = 2000


def main() -> None:
    os.environ["PLANNER_CACHE_DIR"] = tempfile.mkdtemp(prefix="planner-bench-")
    from planner import codegen, robots
    from planner._bridge import _extension
    from planner.robots.check import random_states

    rows = []
    for name in [*robots.BUILTIN, *EXTERNAL]:
        cold = median_time(lambda: robots.load(name).casadi.forward_dynamics, 1)
        cached = median_time(lambda: robots.load(name).casadi.forward_dynamics, 5)
        robot = robots.load(name)
        f = robot.casadi.forward_dynamics
        Q, V, T = random_states(robot, N_MAP, seed=0)
        sx_map = f.map(N_MAP)
        cg_map = codegen.compile_function(f.map(N_MAP))
        cg_single = codegen.compile_function(f)
        sx_map(Q, V, T), cg_map(Q, V, T)
        t_sx = median_time(lambda: sx_map(Q, V, T), 5) / N_MAP
        t_cg = median_time(lambda: cg_map(Q, V, T), 11) / N_MAP
        t_pin = _extension().aba_seconds_per_call(robot.urdf_xml, 200, 100)
        q, v, tau = Q[:, 0].copy(), V[:, 0].copy(), T[:, 0].copy()
        data = robot.model.createData()
        t_py_cg = median_time(lambda: [cg_single(q, v, tau) for _ in range(200)], 5) / 200
        t_py_pin = median_time(lambda: [pin.aba(robot.model, data, q, v, tau) for _ in range(2000)], 5) / 2000
        rows.append(
            [
                name.replace("example-robot-data:", "erd:"),
                f"{robot.nv}",
                f"{cold * 1e3:.1f}",
                f"{cached * 1e3:.1f}",
                f"{f.n_instructions()}",
                f"{t_sx * 1e6:.2f}",
                f"{t_cg * 1e6:.2f}",
                f"{t_pin * 1e6:.2f}",
                f"{t_cg / t_pin:.2f}",
                f"{t_py_cg * 1e6:.1f} / {t_py_pin * 1e6:.1f}",
            ]
        )
    header = [
        "robot",
        "nv",
        "cold [ms]",
        "cached [ms]",
        "ABA instr.",
        "SX [us]",
        "codegen [us]",
        "pin.aba C++ [us]",
        "codegen / pin.aba",
        "py call codegen / pin.aba [us]",
    ]
    print_table(header, rows)


if __name__ == "__main__":
    main()
