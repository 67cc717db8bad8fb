"""Writing the results of a solve: summary.json, trajectory.csv, trajectory.mcap, plots.

Every file is written atomically. A failed solve writes its summary (which says why) and removes
trajectory files a previous run left in the directory, so no stale trajectory survives next to a
failed summary.
"""

from __future__ import annotations

from pathlib import Path

from ._atomic import write_atomic
from ._json import json_dumps

TRAJECTORY_FILES = ("trajectory.csv", "trajectory.mcap", "rewinding.csv")


def write_outputs(result, directory: str | Path, summary: dict | None = None) -> dict[str, Path]:
    """Write a :class:`planner.planning.PlanResult` into ``directory`` (``summary``: its
    :meth:`~planner.planning.PlanResult.summary`, when the caller has it); returns the paths by name."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    problem = result.problem
    spec = problem.outputs
    summary = result.summary() if summary is None else summary
    written: dict[str, Path] = {}
    if result.solved and result.trajectory is not None:
        traj = result.trajectory
        times = traj.uniform_times(spec.sample_period)
        if spec.csv:
            written["csv"] = traj.to_csv(directory / "trajectory.csv", times)
        if spec.mcap:
            metadata = {
                "problem": {"name": problem.name, "json": problem.model_dump_json()},
                "summary": {"json": json_dumps(summary)},
            }
            written["mcap"] = traj.to_mcap(directory / "trajectory.mcap", times, metadata)
        if spec.rewinding and result.rewinding is not None:
            rw = result.rewinding.trajectory
            written["rewinding_csv"] = rw.to_csv(
                directory / "rewinding.csv", rw.uniform_times(spec.sample_period)
            )
        if spec.plots:
            from .plot import plot_trajectory

            compare = [("rewinding", result.rewinding.trajectory)] if result.rewinding is not None else []
            for path in plot_trajectory(traj, result.robot, directory, compare=compare):
                written[path.stem] = path
    else:
        for name in TRAJECTORY_FILES:
            (directory / name).unlink(missing_ok=True)
    written["summary"] = write_atomic(directory / "summary.json", json_dumps(summary) + "\n")
    return written


def write_simulation(run, robot, directory: str | Path) -> dict[str, Path]:
    """Write one closed-loop run (:class:`planner.closed_loop.Run`): closed_loop.csv, .mcap, the
    controller log (controller_log.csv), scores.json and plots."""
    import csv
    import io

    directory = Path(directory)
    result = run.result
    traj = result.trajectory
    written = {
        "csv": traj.to_csv(directory / "closed_loop.csv", result.t),
        "mcap": traj.to_mcap(
            directory / "closed_loop.mcap",
            result.t,
            {
                "run": {
                    "controller": run.controller,
                    "case": run.case,
                    "status": result.status,
                    "seed": str(result.seed),
                }
            },
        ),
    }
    rows = result.controller_log
    if rows:
        names: list[str] = []
        for row in rows:
            names += [k for k in row if k not in names]
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=names)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (row[k] if k in row else "") for k in names})
        written["log"] = write_atomic(directory / "controller_log.csv", buffer.getvalue())
    from .plot import plot_trajectory

    for path in plot_trajectory(traj, robot, directory):
        written[path.stem] = path
    summary = {
        "controller": run.controller,
        "case": run.case,
        "status": result.status,
        "message": result.message,
        "success": run.converged,
        "seed": result.seed,
        "scores": run.scores.as_dict(),
    }
    written["scores"] = write_atomic(directory / "scores.json", json_dumps(summary) + "\n")
    return written
