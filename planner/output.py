"""Writing the results of a solve: summary.json, trajectory.csv, trajectory.mcap, plots, and
animation.html (the 3-D animation of :mod:`planner.viewer`).

Every file is written atomically. A failed solve writes its summary (which says why) and removes
trajectory files a previous run left in the directory, so no stale trajectory survives next to a
failed summary.
"""

from __future__ import annotations

from pathlib import Path

from ._atomic import write_atomic
from ._json import json_dumps
from .errors import PlannerError

FADED = 0.4
"""The opacity of the motions drawn over the first one (the plan under its closed loop)."""

TRAJECTORY_FILES = (
    "trajectory.csv",
    "trajectory.mcap",
    "rewinding.csv",
    "animation.html",
    "foxglove_layout.json",
)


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
        times = traj.uniform_times(result.sample_period)
        scene, why = _drawable(result.robot, problem) if spec.mcap or spec.animation else (None, None)
        if why is not None:
            summary["outputs_note"] = why
        if spec.csv:
            written["csv"] = traj.to_csv(directory / "trajectory.csv", times)
        if spec.mcap:
            metadata = {"problem": problem_metadata(problem), "summary": {"json": json_dumps(summary)}}
            written.update(_mcap_with_foxglove(traj, scene, directory / "trajectory.mcap", times, metadata))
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
        if spec.animation and scene is not None:
            from .viewer import Motion

            motions = [Motion("plan", traj)]
            if result.rewinding is not None:
                motions.append(Motion("rewinding", result.rewinding.trajectory, FADED))
            info = [f"{problem.name}: {summary['status']}", _plan_line(summary)]
            try:
                written["animation"] = write_animation_of(scene, problem, motions, directory, info)
            except (PlannerError, OSError, ValueError) as exc:  # a mesh file that does not read, say
                summary["outputs_note"] = f"animation.html not written: {type(exc).__name__}: {exc}"
    else:
        for name in TRAJECTORY_FILES:
            (directory / name).unlink(missing_ok=True)
    written["summary"] = write_atomic(directory / "summary.json", json_dumps(summary) + "\n")
    return written


def problem_metadata(problem) -> dict[str, str]:
    """The MCAP metadata record of a problem: its name, its content, and its file (so that
    ``planner show`` finds the URDF a relative path names)."""
    record = {"name": problem.name, "json": problem.model_dump_json()}
    if problem.path is not None:
        record["file"] = str(Path(problem.path).resolve())
    return record


def _plan_line(summary: dict) -> str:
    T, cost = summary.get("final_time"), summary.get("cost")
    if T is None:
        return ""
    return f"T = {T:.6g} s, cost = {cost:.6g}" if cost is not None else f"T = {T:.6g} s"


def _drawable(robot, problem):
    """(the robot's scene, None), or (None, why) when it cannot be drawn (a URDF visual that does
    not parse, say): a plan is never lost to its pictures; the summary says what was left out."""
    from .viewer import robot_scene

    try:
        return robot_scene(robot, problem), None
    except (PlannerError, OSError, ValueError) as exc:
        why = f"{type(exc).__name__}: {exc}"
        return None, f"animation.html and the MCAP file's Foxglove scene not written: {why}"


def _mcap_with_foxglove(traj, scene, path: Path, times, metadata) -> dict[str, Path]:
    """The MCAP file with Foxglove's topics (:mod:`planner.viewer.foxglove`), and beside it
    ``foxglove_layout.json`` (a 3-D panel and the torque plot of the robot's actuated joints);
    without a scene, the file without them."""
    from .viewer.foxglove import foxglove_topics, write_layout

    if scene is None:
        return {"mcap": traj.to_mcap(path, times, metadata)}
    return {
        "mcap": traj.to_mcap(path, times, metadata, extra=foxglove_topics(scene, traj)),
        "foxglove_layout": write_layout(path.parent / "foxglove_layout.json", traj.actuated),
    }


def write_animation_of(
    scene, problem, motions, directory: str | Path, info=(), name: str = "animation.html"
) -> Path:
    """Write ``animation.html`` in ``directory``: the motions (:class:`planner.viewer.Motion`)
    drawn with ``scene`` (:func:`planner.viewer.robot_scene`; ``problem`` may be None)."""
    from .viewer import write_animation

    robot = scene.robot
    title = f"{robot.name}" if problem is None else f"{problem.name} ({robot.name})"
    return write_animation(Path(directory) / name, scene, motions, title=title, info=[i for i in info if i])


def write_simulation(
    run, robot, directory: str | Path, problem=None, plan=None, plan_period: float | None = None
) -> dict[str, Path]:
    """Write one closed-loop run (:class:`planner.closed_loop.Run`): closed_loop.csv, .mcap, the
    controller log (controller_log.csv), scores.json, plots, and animation.html (the closed loop,
    with the ``plan`` trajectory it tracked overlaid when given, and written as plan.csv at
    ``plan_period``, default the problem's sample period; ``problem``: its obstacles, and its
    record in the MCAP file)."""
    import csv
    import io

    directory = Path(directory)
    result = run.result
    traj = result.trajectory
    scene, why = _drawable(robot, problem)
    metadata = {
        "run": {
            "controller": run.controller,
            "case": run.case,
            "status": result.status,
            "seed": str(result.seed),
        },
        **({"problem": problem_metadata(problem)} if problem is not None else {}),
    }
    written = {
        "csv": traj.to_csv(directory / "closed_loop.csv", result.t),
        **_mcap_with_foxglove(traj, scene, directory / "closed_loop.mcap", result.t, metadata),
    }
    if plan is not None:
        period = plan_period or (problem.outputs.sample_period if problem is not None else 1e-3)
        written["plan_csv"] = plan.to_csv(directory / "plan.csv", plan.uniform_times(period))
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
    if scene is not None and (problem is None or problem.outputs.animation):
        from .viewer import Motion

        motions = [Motion("closed loop", traj)]
        if plan is not None:
            motions.append(Motion("plan", plan, FADED))
        info = [f"{run.controller}, case {run.case}: {result.status}"]
        written["animation"] = write_animation_of(scene, problem, motions, directory, info)
    summary = {
        "controller": run.controller,
        "case": run.case,
        "status": result.status,
        "message": result.message,
        "success": run.converged,
        "seed": result.seed,
        "scores": run.scores.as_dict(),
        **({"outputs_note": why} if why is not None else {}),
    }
    written["scores"] = write_atomic(directory / "scores.json", json_dumps(summary) + "\n")
    return written


RESULT_TRAJECTORIES = (
    ("closed_loop.csv", "closed loop"),
    ("trajectory.csv", "plan"),
    ("plan.csv", "plan"),
    ("rewinding.csv", "rewinding"),
)
"""The trajectory files ``planner show`` draws from a result directory, with their labels, the
first found solid and the others faded (solve writes trajectory.csv and rewinding.csv; simulate
closed_loop.csv and plan.csv, the plan it tracked)."""


def problem_from_results(directory: str | Path):
    """The problem recorded in a result directory's MCAP file (trajectory.mcap or
    closed_loop.mcap), with its file (for relative URDF paths); None if none is recorded.

    Raises:
        InputError: a recorded problem that does not validate.
    """
    from . import _mcap
    from .errors import InputError
    from .problem import Problem

    directory = Path(directory)
    for name in ("trajectory.mcap", "closed_loop.mcap"):
        path = directory / name
        if not path.is_file():
            continue
        record = _mcap.read_metadata(path).get("problem")
        if not record or "json" not in record:
            continue
        try:
            problem = Problem.model_validate_json(record["json"])
        except ValueError as exc:
            raise InputError(f"{path}: the recorded problem does not validate ({exc})") from None
        if record.get("file"):
            problem._path = Path(record["file"])
        return problem
    return None


def show(
    directory: str | Path, robot, problem=None, *, gif: bool = False, mp4: bool = False, view: str = "moving"
) -> dict[str, Path]:
    """``planner show``: animation.html (and animation.gif / .mp4) of the trajectories a result
    directory holds (trajectory.csv: the plan; closed_loop.csv: a closed-loop run), overlaid.

    Raises:
        InputError: the directory has neither trajectory file, or one does not fit the robot.
    """
    from .errors import InputError
    from .trajectory import Trajectory
    from .viewer import Motion

    directory = Path(directory)
    found: dict[str, Path] = {}
    for name, label in RESULT_TRAJECTORIES:
        if (directory / name).is_file():
            found.setdefault(label, directory / name)
    if not found:
        names = ", ".join(f for f, _ in RESULT_TRAJECTORIES)
        raise InputError(f"result directory '{directory}': none of {names} to show")
    motions = []
    for label, path in found.items():
        traj = Trajectory.from_csv(path)
        if list(traj.joint_names) != list(robot.joint_names):
            raise InputError(
                f"{path}: joints {list(traj.joint_names)} are not those of robot '{robot.name}' "
                f"({list(robot.joint_names)})"
            )
        motions.append(Motion(label, traj, 1.0 if not motions else FADED))
    scene, why = _drawable(robot, problem)
    if scene is None:
        raise InputError(f"planner show {directory}: {why}")
    written = {"animation": write_animation_of(scene, problem, motions, directory, [str(directory)])}
    if gif or mp4:
        from .viewer import write_video

        for flag, suffix in ((gif, ".gif"), (mp4, ".mp4")):
            if flag:
                written[suffix[1:]] = write_video(directory / f"animation{suffix}", scene, motions, view=view)
    return written
