"""The flexible-joint swing-up (issue 15's benchmark row; target: each shipped problem plans in under
30 s on the 2-core machine), and a brute-force reference of its optimum.

    python benchmarks/flexible.py [--repeat 3] [--starts 60] [--seed 0]

Rows: the median whole-pipeline wall time of ``planner.plan`` on
``problems/flexible_joint_swing_up.yaml`` (``total_time_s``) with T* and its cost; then an
independent multistart: book (2.43) in its own angles (from hanging down), RK4 multiple shooting on
100 steps in CasADi's Opti, piecewise-constant torque, the same objective, from ``--starts`` random
horizons, torque sequences and swings towards either upright (both are the goal), with the best
cost, its T, and how many starts end within 0.5 % of it.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import casadi as ca
import numpy as np
from _common import print_table

from planner.planning import plan
from planner.problem import Problem

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "problems" / "flexible_joint_swing_up.yaml"
M, LC, G = 1.0, 0.5, 9.81
I_PIVOT = M / 12 + M * LC**2  # the built-in single_link: a uniform 1 kg, 1 m rod
_FILE = Problem.from_yaml(SHIPPED)  # its rotor, spring, torque bound and effort weight, read once
JM, K = _FILE.robot.flexible["joint1"].rotor_inertia, _FILE.robot.flexible["joint1"].stiffness
U_MAX, W = _FILE.robot.joints["joint1"].effort_limit, _FILE.objective.effort


def _rate(x, u):
    q1, theta = x[0], x[1]
    return ca.vertcat(
        x[2], x[3], (-K * (q1 - theta) - M * G * LC * ca.sin(q1)) / I_PIVOT, (u + K * (q1 - theta)) / JM
    )


def multistart(starts: int, seed: int, N: int = 100) -> list[tuple[float, float]]:
    """(T, cost) of each converged start of the independent formulation."""
    opti = ca.Opti()
    X, U, T = opti.variable(4, N + 1), opti.variable(1, N), opti.variable()
    h = T / N
    for i in range(N):
        x, u = X[:, i], U[0, i]
        k1 = _rate(x, u)
        k2 = _rate(x + h / 2 * k1, u)
        k3 = _rate(x + h / 2 * k2, u)
        k4 = _rate(x + h * k3, u)
        opti.subject_to(X[:, i + 1] == x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    goal = opti.parameter()
    opti.subject_to(X[:, 0] == 0)
    opti.subject_to(X[:, N] == ca.vertcat(goal, goal, 0, 0))
    opti.subject_to(opti.bounded(-U_MAX, U, U_MAX))
    opti.subject_to(opti.bounded(0.1, T, 15.0))
    opti.minimize(T + W * h * ca.sumsqr(U))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "max_iter": 1000})
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, N + 1)
    out = []
    for _ in range(starts):
        T0, sign, waves = rng.uniform(1.0, 6.0), rng.choice([-1.0, 1.0]), rng.integers(1, 5)
        amplitude = rng.uniform(0.2, 1.5) * (1 + rng.uniform(0, 2))
        q1 = sign * np.pi * s + amplitude * np.sin(2 * np.pi * waves * s) * np.sin(np.pi * s)
        v1 = np.gradient(q1, s) / T0
        opti.set_value(goal, sign * np.pi)
        opti.set_initial(X, np.vstack([q1, q1, v1, v1]))
        opti.set_initial(U, U_MAX * np.clip(rng.normal(0.0, 0.7, (1, N)), -1, 1))
        opti.set_initial(T, T0)
        try:
            sol = opti.solve()
        except RuntimeError:
            continue
        out.append((float(sol.value(T)), float(sol.value(opti.f))))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--starts", type=int, default=60)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    problem = _FILE
    walls, result = [], None
    for _ in range(args.repeat):
        result = plan(problem)
        walls.append(result.total_time_s)
    rows = [
        [
            "planner (shipped file)",
            result.status,
            f"{result.trajectory.duration:.4f}",
            f"{result.solution.cost:.4f}",
            f"{statistics.median(walls):.1f} (median of {args.repeat})",
            str(result.summary()["transcription"]["intervals"]),
        ]
    ]
    found = multistart(args.starts, args.seed)
    T_best, best = min(found, key=lambda r: r[1])
    hits = sum(cost <= 1.005 * best for _, cost in found)
    rows.append(
        [
            f"(2.43) RK4 multistart, seed {args.seed}",
            f"{len(found)} of {args.starts} converged, {hits} within 0.5 %",
            f"{T_best:.4f}",
            f"{best:.4f}",
            "-",
            "100 (RK4)",
        ]
    )
    print_table(["solver", "status", "T* [s]", "cost", "wall [s]", "intervals"], rows)


if __name__ == "__main__":
    main()
