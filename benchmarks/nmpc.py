"""NMPC benchmark: the Spong Acrobot tracking its time-optimal swing-up, horizon 25 steps of 20 ms.

Run: ``.venv/bin/python benchmarks/nmpc.py [--variants rti-gen,rti,ipopt]``. Prints a Markdown table.

The reference is planned once (not timed) as problems/nmpc_spong_tracking.yaml says. Every
variant runs the same 10 s closed loop (the 1 kHz C++ plant saturating at 8 N m, NMPC re-solved
every 20 ms from the measured state, nominal parameters) and reports, per control step:
- the solve time (``time.perf_counter`` around the solver call): median, p99 and max [ms];
- the real-time factor of the whole 10 s loop (10 s / wall-clock time, plant and logging included);
- the median solve time relative to the generated RTI (the speed-up of code generation and RTI);
- the final state error, to check that every variant actually does the job;
- the failure counts of the controller's log (``NMPC.counts``): solves that failed (not applied),
  of which QP failures (real-time iteration only: steps whose KKT residual in their QP exceeds
  ``qp_tolerance``; sqpmethod reports no QP status, see planner/control/nmpc.py), and the
  fallback fraction (samples where the last plan or TVLQR ran instead of a new solve).

A second table splits the generated RTI's control period into its shares, means per sample [ms]: the
solver call, the rest of ``NMPC.__call__`` (reference window, warm start, the QP check, bounds,
log), and the loop outside the controller (plant steps, hold, noise, logs), for the Python loop
(``simulate(..., compiled=False)``) and the C++ loop that calls the controller once per sample
(``simulate``'s default for Python controllers), both in the same run, ``--repeat`` runs each
(medians).

Python's garbage collector is collected and frozen after the planning (see main); without it,
full collections of the planner's leftover objects land in the loop and dominate the p99.

Variants: ``rti-gen`` sqpmethod real-time iteration (one Gauss-Newton SQP step, qrqp) generated as
C as a whole; ``rti`` the same interpreted; ``rti-hpipm-gen`` the RTI with HPIPM as the QP solver
and generated NLP functions; ``fatrop-gen`` and ``ipopt-gen`` converged solves with
generated NLP functions; ``ipopt`` interpreted IPOPT, converged.
"""

from __future__ import annotations

import argparse
import gc
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

VARIANTS = {
    "rti-gen": ("sqpmethod RTI (qrqp), generated C", {"solver": "sqpmethod", "codegen": True}),
    "rti": ("sqpmethod RTI (qrqp), interpreted", {"solver": "sqpmethod", "codegen": False}),
    "rti-hpipm-gen": (
        "sqpmethod RTI (hpipm), generated NLP functions",
        {"solver": "sqpmethod", "qpsol": "hpipm", "codegen": True},
    ),
    "fatrop-gen": ("fatrop (converged), generated NLP functions", {"solver": "fatrop", "codegen": True}),
    "ipopt-gen": ("IPOPT (converged), generated NLP functions", {"solver": "ipopt", "codegen": True}),
    "ipopt": ("IPOPT (converged), interpreted", {"solver": "ipopt", "codegen": False}),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--variants", default=",".join(VARIANTS), help="comma-separated: " + ", ".join(VARIANTS)
    )
    parser.add_argument("--duration", type=float, default=10.0, help="closed-loop time [s]")
    parser.add_argument("--repeat", type=int, default=3, help="runs per loop in the shares table")
    args = parser.parse_args()

    from planner.control import NMPC
    from planner.control.base import wrap_angles
    from planner.metrics import timing_summary
    from planner.planning import plan_reference
    from planner.problem import Problem
    from planner.sim import simulate

    problem = Problem.from_yaml(ROOT / "problems" / "nmpc_spong_tracking.yaml")
    planned = plan_reference(problem)
    robot, traj = planned.robot, planned.trajectory
    spec = problem.verify.nmpc
    x0 = np.array([np.pi, 0.0, 0.0, 0.0])
    # the planning leaves ~1e6 Python objects behind: a full garbage collection during the loop
    # costs milliseconds (it set the p99). Collect once and freeze them, as a real-time loop would.
    gc.collect()
    gc.freeze()
    rows = []
    for key in args.variants.split(","):
        label, options = VARIANTS[key]
        started = time.perf_counter()
        controller = NMPC(robot, traj, horizon=spec.horizon, dt=spec.dt, Q=spec.Q, R=spec.R, **options)
        build = time.perf_counter() - started
        started = time.perf_counter()
        result = simulate(robot, controller, x0, args.duration, plant_dt=1e-3, control_dt=spec.dt)
        wall = time.perf_counter() - started
        s = timing_summary(controller.log)
        error = float(np.linalg.norm(wrap_angles(result.x[-1], robot.nq)))
        counts = controller.counts()
        qp = f"{counts['qp_failures']}" if controller.rti else "–"
        failures = f"{counts['failures']} / {counts['solves']}, QP {qp}"
        rows.append((key, label, controller.generated, build, s, wall, error, failures))
    reference = next((r[4]["median"] for r in rows if r[0] == "rti-gen"), rows[0][4]["median"])
    print(
        f"Acrobot tracking NMPC, N = {spec.horizon} x {spec.dt * 1e3:g} ms, {args.duration:g} s closed loop "
        f"(reference T = {traj.duration:.3f} s), {len(rows[0][4]) and rows[0][4]['samples']} solves per run"
    )
    print()
    print(
        "| variant | generated | build [s] | median [ms] | p99 [ms] | max [ms] | median / rti-gen | "
        "real-time factor | failed solves | fallback | final error |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for _, label, generated, build, s, wall, error, failures in rows:
        print(
            f"| {label} | {'yes' if generated else 'no'} | {build:.1f} | {s['median'] * 1e3:.3f} | "
            f"{s['p99'] * 1e3:.3f} | "
            f"{s['max'] * 1e3:.3f} | {s['median'] / reference:.1f}x | {args.duration / wall:.1f}x | "
            f"{failures} | {s['fallback_fraction'] * 100:.0f} % | {error:.1e} |"
        )
    shares(robot, traj, spec, x0, args.duration, args.repeat)


def shares(robot, traj, spec, x0, duration: float, repeat: int) -> None:
    """The generated RTI's per-sample shares through both loops (see the module docstring)."""
    from planner.control import NMPC
    from planner.sim import simulate

    results = {}
    for _ in range(repeat):
        for loop, compiled in (("Python loop", False), ("C++ loop, one controller call per sample", None)):
            controller = NMPC(
                robot,
                traj,
                horizon=spec.horizon,
                dt=spec.dt,
                Q=spec.Q,
                R=spec.R,
                solver="sqpmethod",
                codegen=True,
            )
            started = time.perf_counter()
            simulate(robot, controller, x0, duration, plant_dt=1e-3, control_dt=spec.dt, compiled=compiled)
            wall = time.perf_counter() - started - controller.warmup.get("time", 0.0)
            rows = controller.log.rows()
            solver = sum(r["solve_time"] for r in rows)
            call = sum(r["step_time"] for r in rows)
            n = len(rows)
            results.setdefault(loop, []).append(
                (
                    solver / n,
                    (call - solver) / n,
                    (wall - call) / n,
                    duration / (wall + controller.warmup["time"]),
                )
            )
    print()
    print(
        f"Generated RTI, the mean share of one control sample of {spec.dt * 1e3:g} ms (sums over the "
        f"run / samples, warm-up excluded), medians of {repeat} runs"
    )
    print()
    print(
        "| loop | solver call [ms] | rest of NMPC call [ms] | loop outside the controller [ms] | real-time factor |"
    )
    print("|---|---|---|---|---|")
    for loop, runs in results.items():
        m = np.median(np.array(runs), axis=0)
        print(f"| {loop} | {m[0] * 1e3:.3f} | {m[1] * 1e3:.3f} | {m[2] * 1e3:.3f} | {m[3]:.1f}x |")


if __name__ == "__main__":
    main()
