"""The ``planner`` command line.

Exit codes: 0 success, 1 a solve or check that did not succeed, 2 bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import InputError, PlannerError


def _cmd_robots(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from . import robots
    from .robots.check import forward_dynamics_error

    selected = args.names or [
        *robots.BUILTIN,
        "example-robot-data:double_pendulum",
        "example-robot-data:ur5",
        "example-robot-data:panda",
    ]
    table = Table(title="planner robots")
    table.add_column("robot", no_wrap=True)
    for col in ("nq", "nv", "nu", "passive"):
        table.add_column(col)
    if args.check:
        table.add_column("ABA rel. err.", justify="right")
    failed = False
    for name in selected:
        robot = robots.load(name)
        row = [name, str(robot.nq), str(robot.nv), str(robot.nu), ", ".join(robot.passive) or "-"]
        if args.check:
            err = forward_dynamics_error(robot, n=args.states, seed=args.seed)
            failed |= not err < 1e-9
            row.append(f"{err:.1e}")
        table.add_row(*row)
    if args.check:
        table.caption = (
            f"ABA rel. err.: max |ddq - pin.aba| / max(1, |pin.aba|) over {args.states} random states"
        )
    Console().print(table)
    if args.all:
        print("\n".join(robots.names()))
    return 1 if failed else 0


def _stderr_console(quiet: bool):
    from rich.console import Console

    return Console(stderr=True, quiet=quiet, highlight=False)


def _load_problem(path: str):
    from .problem import Problem

    return Problem.from_yaml(path)


def _override(problem, field: str, value) -> None:
    """Set a problem field from the command line, validated like the file (exit 2 if invalid)."""
    from pydantic import ValidationError

    from .errors import ProblemError

    *parents, name = field.split(".")
    model = problem
    for parent in parents:
        model = getattr(model, parent)
    try:
        setattr(model, name, value)
    except ValidationError as exc:
        message = exc.errors()[0]["msg"]
        raise ProblemError(f"{problem.path or 'problem'}: --{name}: {message}, got {value!r}") from None


def _executor_of(args: argparse.Namespace, console):
    """The executor that ``--executor``/``--scheduler``/``--workers`` (or ``PLANNER_SCHEDULER``)
    name, as a context manager; None (the command's own default) when none is named."""
    from contextlib import nullcontext

    from .executors import SCHEDULER_ENV, open_executor

    if (args.scheduler or os.environ.get(SCHEDULER_ENV)) and args.executor is None:
        args.executor = "dask"  # a cluster named: the tasks go there
    if args.executor is None:
        if args.workers is not None:
            raise InputError("--workers: needs --executor (or --scheduler)")
        return nullcontext(None)
    return open_executor(
        args.executor, args.scheduler, workers=args.workers, log=lambda msg: console.print(msg)
    )


def _cmd_solve(args: argparse.Namespace) -> int:
    from .output import write_outputs
    from .planning import plan

    problem = _load_problem(args.problem)
    if args.intervals is not None:
        _override(problem, "transcription.intervals", args.intervals)
    if args.solver is not None:
        _override(problem, "solver.name", args.solver)
    if args.time_budget is not None:
        _override(problem, "solver.time_budget", args.time_budget)
    console = _stderr_console(args.quiet)
    live = not args.quiet and sys.stderr.isatty()
    with _executor_of(args, console) as executor:
        result = plan(problem, progress=live, log=lambda msg: console.print(msg), executor=executor)
    out = Path(args.out) if args.out else Path("results") / problem.name
    summary = result.summary()
    write_outputs(result, out, summary)
    line = (
        f"{result.status}: {problem.name}, T = {summary['final_time']:.6g} s, cost = {summary['cost']:.6g}, "
        f"passive residual {summary['max_passive_residual']:.1e} N m -> {out}"
        + "".join(f"; {note}" for note in result.robot.limit_notes)
        + (f"; {summary['outputs_note']}" if summary.get("outputs_note") else "")
    )
    if result.solved:
        print(line)
        return 0
    print(f"{line} ({result.reason})", file=sys.stderr)
    return 1


def _cmd_validate(args: argparse.Namespace) -> int:
    from .tasks import build_ocp, load_robot
    from .tasks.obstacles import scene_of

    problem = _load_problem(args.problem)
    robot = load_robot(problem)
    build_ocp(problem, robot)  # boundary conditions, joints, frames and the scene are checked here
    scene = scene_of(problem, robot)
    notes = robot.limit_notes + (scene.notes if scene is not None else [])
    print(
        f"{args.problem}: valid ({problem.name}: {robot.name}, {problem.task.kind}, {problem.transcription.method})"
        + "".join(f"; {note}" for note in notes)
    )
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    from .checking import check, parse_column_map

    problem = _load_problem(args.problem)
    if args.format == "realaigym":
        from .interchange import from_realaigym, realaigym_offset
        from .tasks import load_robot

        if args.columns:
            raise InputError("--columns: not with --format realaigym, whose columns are fixed")
        robot = load_robot(problem)
        offset = realaigym_offset(robot)
        trajectory = from_realaigym(args.trajectory, robot.joint_names, robot.actuated, offset)
        report = check(
            trajectory, problem, robot=robot, hold=args.hold, times=trajectory.knots, source=args.trajectory
        )
    else:
        report = check(args.trajectory, problem, column_map=parse_column_map(args.columns), hold=args.hold)
    print(report.table())
    if report.ok:
        return 0
    for line in report.failure_lines():
        print(f"planner check: FAIL {line}", file=sys.stderr)
    return 1


EXPORTS = {"realaigym": "trajectory_realaigym.csv", "ros": "trajectory_ros.mcap"}


def _cmd_export(args: argparse.Namespace) -> int:
    from .interchange import to_realaigym, to_ros_mcap
    from .trajectory import Trajectory

    source = Path(args.source)
    csv_path = source / "trajectory.csv" if source.is_dir() else source
    if not csv_path.is_file():
        raise InputError(f"export: '{csv_path}' does not exist (give a result directory or a trajectory CSV)")
    trajectory = Trajectory.from_csv(csv_path)
    out = Path(args.out) if args.out else csv_path.parent / EXPORTS[args.format]
    if args.format == "realaigym":
        from .interchange import realaigym_offset
        from .output import problem_from_results
        from .tasks.robot_from_problem import load_robot

        problem = _load_problem(args.problem) if args.problem else problem_from_results(csv_path.parent)
        offset = math.pi if problem is None else realaigym_offset(load_robot(problem))
        to_realaigym(trajectory, out, offset=offset)
        if problem is None:
            print(
                f"planner export: note: no problem recorded beside {csv_path} (give --problem); the robot is "
                "taken to be a double pendulum upright at q = 0 (pos1 = q1 - pi), unchecked",
                file=sys.stderr,
            )
        what = f"RealAIGym CSV, their angles: pos1 = q1 - {'pi' if offset else '0'}, pos2 = q2"
    else:
        to_ros_mcap(trajectory, out)
        what = "ROS 2 MCAP: trajectory_msgs/msg/JointTrajectory on /joint_trajectory, /joint_states"
    print(f"{csv_path} -> {out} ({len(trajectory.knots)} samples; {what})")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    import json

    from .problem import schema

    print(json.dumps(schema(), indent=2))
    return 0


def _study_table(study):
    from rich.table import Table

    table = Table(title=f"closed loop: {study.problem.name} ({study.robot.name})")
    for col, justify in (
        ("controller", "left"),
        ("case", "left"),
        ("success", "center"),
        ("swing-up [s]", "right"),
        ("final |x - x_goal|", "right"),
        ("max |u| [N m]", "right"),
        ("int u^2 [N^2 m^2 s]", "right"),
        ("smoothness [N m]", "right"),
        ("RealAI score", "right"),
    ):
        table.add_column(col, justify=justify)
    obstacles = any(row["least_clearance"] is not None for row in study.table())
    if obstacles:
        table.add_column("least clearance [m]", justify="right")
    for row in study.table():
        su = row["swingup_time"]
        extra = [f"{row['least_clearance']:.4f}"] if obstacles else []
        table.add_row(
            row["controller"],
            row["case"],
            "yes" if row["success"] else ("NO" if row["status"] == "ok" else row["status"]),
            "-" if su is None else f"{su:.3f}",
            f"{row['final_error']:.1e}",
            f"{row['max_abs_u']:.3g}",
            f"{row['torque_cost']:.4g}",
            f"{row['torque_smoothness']:.3g}",
            f"{row['realai_score']:.3f}",
            *extra,
        )
    return table


def _solve_time_lines(study) -> list[str]:
    """Per controller that logs solve times (NMPC): median, p99, max solve time [ms] over all its
    runs' samples and the real-time factor (simulated time / wall-clock time of the loops)."""
    import numpy as np

    lines = []
    for name in dict.fromkeys(r.controller for r in study.runs):
        runs = [r for r in study.runs if r.controller == name]
        times = [row["solve_time"] for r in runs for row in r.result.controller_log if "solve_time" in row]
        if not times:
            continue
        times = np.asarray(times, dtype=float)
        simulated = sum(float(r.result.t[-1] - r.result.t[0]) for r in runs)
        wall = sum(r.wall_time for r in runs)
        rows = [row for r in runs for row in r.result.controller_log if "solve_time" in row]
        fallback = sum(bool(row.get("fallback")) for row in rows)
        median, p99 = np.median(times) * 1e3, np.percentile(times, 99) * 1e3
        lines.append(
            f"{name} solve time: median {median:.3f} ms, p99 {p99:.3f} ms, max {times.max() * 1e3:.3f} ms "
            f"over {len(times)} solves; real-time factor {simulated / wall:.1f}x (simulated / wall-clock "
            f"time of the closed loops; {simulated / times.sum():.1f}x counting solves only); "
            f"fallback on {fallback} solves"
        )
    return lines


def _monte_carlo_lines(rates: dict) -> list[str]:
    """One line per controller with Monte-Carlo runs: successes, runs, rate and its 95 % interval."""
    return [
        f"{name} monte carlo: {k}/{n} succeeded ({100 * k / n:.1f} %, 95 % Wilson interval "
        f"{100 * lo:.1f}-{100 * hi:.1f} %)"
        for name, (k, n, lo, hi) in rates.items()
    ]


def _cmd_verify(args: argparse.Namespace) -> int:
    from rich.console import Console

    from ._atomic import write_atomic
    from ._json import json_dumps
    from .closed_loop.cases import success_rates
    from .robustness import robustness

    problem = _load_problem(args.problem)
    console = _stderr_console(args.quiet)
    from .closed_loop import GOAL_CONTROLLERS, ONLINE_CONTROLLERS

    names = args.controllers or problem.verify.controllers
    if all(n in GOAL_CONTROLLERS + ONLINE_CONTROLLERS for n in names):
        console.print(f"{problem.name}: {names} steer from task.initial by their own law (nothing to plan)")
    else:
        console.print(f"planning the reference of {problem.name} ...")
    with _executor_of(args, console) as executor:
        study = robustness(
            problem,
            controllers=args.controllers,
            case_sets=args.cases,
            progress=not args.quiet and executor is None,
            executor=executor,
        )
    Console(width=None if sys.stdout.isatty() else 160).print(_study_table(study))
    rates = success_rates(study.runs)
    if args.out:
        out = Path(args.out)
        rows = study.table()
        monte_carlo = {
            name: {"successes": k, "runs": n, "wilson_95": [lo, hi]} for name, (k, n, lo, hi) in rates.items()
        }
        record = {"problem": problem.name, "runs": rows, "monte_carlo": monte_carlo}
        write_atomic(out / "verify.json", json_dumps(record) + "\n")
        nominal = [r for r in study.runs if r.case == "nominal"]
        for run in nominal:
            run.result.trajectory.to_csv(out / f"closed_loop_{run.controller}.csv", run.result.t)
    for line in _solve_time_lines(study) + _monte_carlo_lines(rates):
        print(line)
    ok, total = study.successes()
    console.print(f"{ok}/{total} runs succeeded")
    return 0 if all(r.converged for r in study.runs if r.case == "nominal") else 1


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .output import write_simulation
    from .robustness import robustness

    problem = _load_problem(args.problem)
    study = robustness(problem, controllers=[args.controller], case_sets=["nominal"], progress=False)
    run = study.runs[0]
    out = Path(args.out) if args.out else Path("results") / f"{problem.name}_{args.controller}"
    period = study.plan.sample_period if study.plan is not None else None  # as `planner solve` writes it
    write_simulation(run, study.robot, out, problem=problem, plan=study.reference, plan_period=period)
    print(
        f"{'success' if run.converged else 'failure'}: {args.controller} on {problem.name}, final error "
        f"{run.scores.final_error:.2e}, max |u| {run.scores.max_abs_u:.3g} N m -> {out}"
    )
    return 0 if run.converged else 1


def _cmd_show(args: argparse.Namespace) -> int:
    from .output import problem_from_results, show
    from .tasks.robot_from_problem import load_robot

    directory = Path(args.result)
    if not directory.is_dir():
        raise InputError(f"result directory '{directory}' does not exist")
    problem = _load_problem(args.problem) if args.problem else problem_from_results(directory)
    if problem is None:
        raise InputError(
            f"result directory '{directory}': no problem recorded in its MCAP file; give --problem FILE"
        )
    written = show(directory, load_robot(problem), problem, gif=args.gif, mp4=args.mp4, view=args.view)
    print(" ".join(str(p) for p in written.values()))
    return 0


def _point_list(text: str) -> list[int]:
    """``0,3,5-7`` -> [0, 3, 5, 6, 7] (exit 2 if malformed)."""
    out: list[int] = []
    for part in text.split(","):
        low, dash, high = part.strip().partition("-")
        if not (low.isdigit() and (not dash or high.isdigit())):
            raise InputError(f"--points: expected indices such as 0,3,5-7, got {text!r}")
        out += list(range(int(low), int(high) + 1)) if dash else [int(low)]
    return out


def _cmd_sweep(args: argparse.Namespace) -> int:
    from rich.console import Console

    from .executors import open_executor
    from .plot import plot_sweep
    from .sweep import DATA_FILE, Progress, Sweep, run_sweep, summary_table

    if args.time_budget is not None and not args.time_budget > 0:
        raise InputError(f"--time-budget: expected a positive number of seconds, got {args.time_budget}")
    points = _point_list(args.points) if args.points else None
    sweep = Sweep.from_yaml(args.sweep, points=points)
    out = Path(args.out) if args.out else Path("results") / f"sweep_{sweep.name}"
    if (out / DATA_FILE).exists() and not args.resume:  # before a cluster is started
        raise InputError(f"{out / DATA_FILE} exists: pass --resume to continue that sweep, or another --out")
    console = _stderr_console(args.quiet)

    def say(message: str) -> None:
        console.print(message, soft_wrap=True)

    progress = Progress(console, live=not args.quiet and sys.stderr.isatty(), log=say)
    say(f"sweep {sweep.name}: {len(sweep.points)} points of {sweep.problem_path} -> {out}")
    with open_executor(args.executor, scheduler=args.scheduler, workers=args.workers, log=say) as executor:
        try:
            report = run_sweep(
                sweep,
                out,
                executor,
                resume=args.resume,
                time_budget=args.time_budget,
                log=say,
                progress=progress,
            )
        finally:
            progress.stop()
    Console(width=None if sys.stdout.isatty() else 160).print(summary_table(report))
    plots = plot_sweep(report.rows, sweep.fields, out, title=f"sweep {sweep.name}")
    counts = report.counts()
    minutes = report.wall_time_s / 60
    rate = f", {len(report.ran) / minutes:.2g} points/min" if report.ran and minutes > 0 else ""
    print(
        f"{len(report.rows)}/{len(sweep.points)} points: {counts['solved']} solved, "
        f"{counts['failed']} failed, {counts['error']} raised, {counts['lost']} lost; "
        f"planned {len(report.ran)} in {report.wall_time_s:.1f} s{rate} -> {report.data}, {len(plots)} plots"
    )
    complete = len(report.rows) == len(sweep.points)
    return 0 if complete and counts["error"] == 0 and counts["lost"] == 0 else 1


def _executor_options(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--executor", choices=["dask", "processes", "serial"], help=what)
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="a Dask scheduler, tcp://HOST:PORT (or PLANNER_SCHEDULER; implies --executor dask)",
    )
    p.add_argument(
        "--workers",
        type=int,
        help="local workers of --executor (default: PLANNER_WORKERS, else the usable cores, at most 8)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="planner", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("robots", help="list the built-in robots (and check their symbolic dynamics)")
    p.add_argument(
        "names", nargs="*", help="robots to show (default: the built-ins and three example-robot-data arms)"
    )
    p.add_argument(
        "--check", action="store_true", help="compare the CasADi ABA with pin.aba on random states"
    )
    p.add_argument("--states", type=int, default=200, help="random states for --check")
    p.add_argument("--seed", type=int, default=0, help="seed of the random states")
    p.add_argument("--all", action="store_true", help="also print every loadable robot name")
    p.set_defaults(func=_cmd_robots)

    p = sub.add_parser("solve", help="solve a planning problem and write its results")
    p.add_argument("problem", help="problem YAML file")
    p.add_argument("--out", help="output directory (default: results/<problem name>)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--intervals", type=int, help="override transcription.intervals")
    p.add_argument("--solver", choices=["ipopt", "fatrop", "sqpmethod"], help="override solver.name")
    p.add_argument(
        "--time-budget",
        type=float,
        metavar="S",
        help="wall time of the whole plan [s]: the best result within it, reported as such (solver.time_budget)",
    )
    _executor_options(p, "solve the search's starts as tasks there (default: a local process pool)")
    p.set_defaults(func=_cmd_solve)

    p = sub.add_parser("validate", help="check a problem file (schema, robot, joints, frames)")
    p.add_argument("problem", help="problem YAML file")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("verify", help="closed-loop robustness study of a problem's plan (its verify section)")
    p.add_argument("problem", help="problem YAML file")
    p.add_argument("--controllers", nargs="*", help="override verify.controllers")
    p.add_argument("--cases", nargs="*", help="override verify.cases")
    p.add_argument("--out", help="write verify.json and the nominal closed-loop CSVs here")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    _executor_options(p, "run the closed loops as tasks there (default: one after another in this process)")
    p.set_defaults(func=_cmd_verify)

    p = sub.add_parser("simulate", help="one nominal closed-loop run of a problem's plan, with outputs")
    p.add_argument("problem", help="problem YAML file")
    p.add_argument("--controller", default="tvlqr", help="controller name (see verify.controllers)")
    p.add_argument("--out", help="output directory")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("check", help="independent check of a trajectory CSV against a problem")
    p.add_argument("trajectory", help="trajectory CSV (ours, or another tool's with --columns)")
    p.add_argument("--problem", required=True, help="problem YAML file")
    p.add_argument(
        "--columns", help="column map canonical=file_column,..., e.g. time=time,q1=pos1,v1=vel1,u2=tau2"
    )
    p.add_argument(
        "--hold", choices=["linear", "zoh"], default="linear", help="torques between samples (default linear)"
    )
    p.add_argument(
        "--format",
        choices=["ours", "realaigym"],
        default="ours",
        help="the file's layout and angles: ours (default) or a RealAIGym CSV (q = 0 hanging down)",
    )
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("export", help="write a plan's trajectory in another tool's format")
    p.add_argument("source", help="result directory (its trajectory.csv) or a trajectory CSV of ours")
    p.add_argument(
        "--format",
        required=True,
        choices=sorted(EXPORTS),
        help="realaigym: their CSV and angles; ros: a ROS 2 JointTrajectory in an MCAP file",
    )
    p.add_argument("--out", help=f"output file (default: next to the CSV, {' or '.join(EXPORTS.values())})")
    p.add_argument("--problem", help="the problem file (default: the one recorded in the directory's MCAP)")
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("show", help="3-D animation (animation.html, GIF, MP4) of a result directory")
    p.add_argument("result", help="a result directory of solve or simulate (trajectory.csv, closed_loop.csv)")
    p.add_argument("--problem", help="the problem file (default: the one recorded in the directory's MCAP)")
    p.add_argument("--gif", action="store_true", help="also write animation.gif")
    p.add_argument("--mp4", action="store_true", help="also write animation.mp4")
    p.add_argument("--view", choices=["moving", "strobe"], default="moving", help="the GIF/MP4's view")
    p.set_defaults(func=_cmd_show)

    p = sub.add_parser("sweep", help="plan a base problem at every point of a design (grid or random)")
    p.add_argument("sweep", help="sweep YAML file (base problem, design, fixed fields)")
    p.add_argument(
        "--executor",
        choices=["dask", "processes", "serial"],
        default="dask",
        help="where the points run (default dask: a LocalCluster, or --scheduler's cluster)",
    )
    p.add_argument(
        "--scheduler", metavar="ADDR", help="a Dask scheduler, tcp://HOST:PORT (or PLANNER_SCHEDULER)"
    )
    p.add_argument(
        "--workers",
        type=int,
        help="local workers (default: PLANNER_WORKERS, else the machine's cores, at most 8)",
    )
    p.add_argument("--resume", action="store_true", help="continue DIR/points.parquet: skip finished points")
    p.add_argument("--out", metavar="DIR", help="output directory (default: results/sweep_<name>)")
    p.add_argument("--time-budget", type=float, metavar="S", help="wall time of each point's plan [s]")
    p.add_argument("--points", help="only these points of the design, e.g. 0,3,5-7")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("schema", help="print the JSON Schema of problem files")
    p.set_defaults(func=_cmd_schema)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        message = " ".join(str(exc).split())  # one line
        print(f"planner: error: {message}", file=sys.stderr)
        return 2
    except PlannerError as exc:
        print(f"planner: {type(exc).__name__}: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
