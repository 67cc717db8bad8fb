"""Design sweeps: one base problem planned at many points of a grid or random design.

A sweep file (YAML)::

    name: acrobot_design
    problem: spong_acrobot_min_time.yaml        # relative to the sweep file
    grid:                                       # the Cartesian product, or:
      robot.joints.joint2.effort_limit: [4, 6, 8]
      robot.scale.link2.length: [0.8, 1.0, 1.2]
    # random: {samples: 50, seed: 1, fields: {horizon.max: [6, 10]}}
    fixed: {transcription.intervals: 60}        # set at every point
    trajectories: false                         # per-point trajectory CSVs

A field is a dotted path into the problem file (``robot.joints.joint2.effort_limit``,
``horizon.max``, ``task.final.q.1`` for a list entry), set on the file's data and validated like
the file; ``robot.scale.<link>.mass`` and ``robot.scale.<link>.length`` are factors on a link of
the robot's URDF (:func:`scaled_urdf`). Every point is built and its robot loaded before any solve:
an unknown path or an invalid value is a :class:`~planner.errors.ProblemError` naming the sweep
file, the point and the field.

A point is planned by :func:`run_point` in a worker, from the problem file's text and path (the
worker rebuilds the robot and the NLPs), and gives one row. :func:`run_sweep` writes the rows to
``DIR/points.parquet``, rewritten atomically after each batch of finished points, so an
interrupted sweep leaves the last complete data set, which ``resume=True`` continues.
"""

from __future__ import annotations

import datetime as _dt
import itertools
import math
import os
import socket
import tempfile
import time
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import Field, ValidationError, field_validator, model_validator

from ._atomic import write_atomic
from .errors import InputError, PlannerError, ProblemError
from .problem import Number, Problem, StrictModel, format_validation_error

SCALE_PREFIX = "robot.scale."
SCALES = ("mass", "length")
DATA_FILE = "points.parquet"
FINISHED = ("solved", "failed", "error")
"""Statuses of a finished point (``error``: its solve raised); a ``lost`` point (its task never
came back: the workers died too often, the scheduler went away) is run again by a resume."""

Log = Callable[[str], None]


# ---------------------------------------------------------------------------- the sweep file
class RandomDesign(StrictModel):
    """Points drawn uniformly and independently in a box."""

    samples: int = Field(ge=1, description="number of points [-]")
    seed: int = Field(0, ge=0, description="seed of the draws, recorded in every row [-]")
    fields: dict[str, tuple[Number, Number]] = Field(
        description="field path -> [low, high] of its uniform draws (in the field's unit)"
    )

    @field_validator("fields")
    @classmethod
    def _ranges(cls, value):
        if not value:
            raise ValueError("needs at least one field")
        for name, (low, high) in value.items():
            if not low < high:
                raise ValueError(f"{name}: low must be below high, got [{low}, {high}]")
        return value


class SweepSpec(StrictModel):
    """A sweep file's content (see the module docstring)."""

    name: str | None = Field(None, description="the sweep's name (default: the file's stem) [-]")
    description: str = Field("", description="what the sweep studies [-]")
    problem: str = Field(description="the base problem file, relative to the sweep file [path]")
    grid: dict[str, list[Number]] | None = Field(
        None, description="field path -> values: every combination is a point (in the field's unit)"
    )
    random: RandomDesign | None = Field(None, description="points drawn at random in a box [-]")
    fixed: dict[str, Any] = Field(
        default_factory=dict, description="field path -> value set at every point (in the field's unit)"
    )
    time_budget: Number | None = Field(
        None, gt=0, description="wall time of each point's plan (solver.time_budget) [s]"
    )
    trajectories: bool = Field(
        False, description="write each point's trajectory: trajectories/point_<index>.csv and .mcap [-]"
    )
    verify: bool = Field(
        False,
        description=(
            "track each solved point's plan in closed loop: the problem's verify controllers in its "
            "verify cases; each controller's successes and runs, and its nominal final error, in the row [-]"
        ),
    )

    @field_validator("grid")
    @classmethod
    def _values(cls, value):
        if value is not None:
            if not value:
                raise ValueError("needs at least one field")
            for name, values in value.items():
                if not values:
                    raise ValueError(f"{name}: needs at least one value")
        return value

    @model_validator(mode="after")
    def _one_design(self):
        if (self.grid is None) == (self.random is None):
            raise ValueError("give exactly one design: grid or random")
        return self


@dataclass(frozen=True)
class Point:
    index: int
    values: dict[str, float]

    def label(self) -> str:
        return ", ".join(f"{k} = {v:.6g}" for k, v in self.values.items())


@dataclass
class Sweep:
    """A validated sweep: its file, the base problem's text and every point."""

    spec: SweepSpec
    path: Path
    problem_path: Path
    problem_text: str
    urdf_text: str | None
    """The base robot's URDF, when a field scales a link (the workers rewrite it)."""
    urdf_gravity: float | None
    """A built-in robot's gravity (kept when its URDF is rewritten)."""
    points: list[Point]

    @property
    def name(self) -> str:
        return self.spec.name or self.path.stem

    @property
    def fields(self) -> list[str]:
        return list(self.spec.grid) if self.spec.grid is not None else list(self.spec.random.fields)

    @property
    def seed(self) -> int | None:
        return self.spec.random.seed if self.spec.random is not None else None

    @classmethod
    def from_yaml(
        cls, path: str | Path, *, points: Sequence[int] | None = None, fixed: dict | None = None
    ) -> Sweep:
        """Read a sweep file and check every point (``points``: only these indices of the design;
        ``fixed``: more fields set at every point, over the file's).

        Raises:
            ProblemError: the file, its design, its base problem, or a point's field or value.
        """
        path = Path(path)
        if not path.is_file():
            raise ProblemError(f"sweep file '{path}' does not exist")
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ProblemError(f"{path}: YAML syntax error: {str(exc).splitlines()[0]}") from None
        if not isinstance(data, dict):
            raise ProblemError(f"{path}: expected a mapping of sweep fields at the top level")
        try:
            spec = SweepSpec.model_validate(data)
        except ValidationError as exc:
            raise ProblemError(f"{path}: {format_validation_error(exc)}") from None
        if fixed:
            spec = spec.model_copy(update={"fixed": {**spec.fixed, **fixed}})
        problem_path = Path(spec.problem) if Path(spec.problem).is_absolute() else path.parent / spec.problem
        if not problem_path.is_file():
            raise ProblemError(f"{path}: field 'problem': problem file '{problem_path}' does not exist")
        text = problem_path.read_text()
        base = Problem.from_text(text, problem_path)  # a bad base problem names its own file
        design = _design(spec)
        if points is not None:
            bad = [i for i in points if not 0 <= i < len(design)]
            if bad:
                raise ProblemError(
                    f"{path}: point {bad[0]} is not in the design (points 0 to {len(design) - 1})"
                )
            design = [design[i] for i in dict.fromkeys(points)]
        scales = any(f.startswith(SCALE_PREFIX) for f in [*spec.fixed, *(design[0].values if design else {})])
        urdf_text, gravity = _urdf_of(base) if scales else (None, None)
        sweep = cls(spec, path, problem_path, text, urdf_text, gravity, design)
        sweep._check_points()
        return sweep

    def job(self, point: Point, time_budget: float | None = None) -> dict:
        """The task of a point: plain data (see :func:`run_point`)."""
        return {
            "index": point.index,
            "values": dict(point.values),
            "fixed": dict(self.spec.fixed),
            "problem_text": self.problem_text,
            "problem_path": str(self.problem_path),
            "urdf_text": self.urdf_text,
            "urdf_gravity": self.urdf_gravity,
            "time_budget": time_budget if time_budget is not None else self.spec.time_budget,
            "trajectory": self.spec.trajectories,
            "verify": self.spec.verify,
            "seed": self.seed,
        }

    def _check_points(self) -> None:
        from .closed_loop import check_tracking
        from .tasks import load_robot

        with tempfile.TemporaryDirectory(prefix="planner-sweep-") as scratch:
            for point in self.points:
                where = f"{self.path}: point {point.index} ({point.label()})"
                try:
                    problem = point_problem(self.job(point), Path(scratch))
                    robot = load_robot(problem)  # joint names, joint options, the scaled URDF
                    if self.spec.verify:  # what the closed loop would refuse after the plan
                        check_tracking(problem, robot)
                except InputError as exc:
                    raise ProblemError(f"{where}: {_without_file(str(exc), self.problem_path)}") from None


def _without_file(message: str, path: Path) -> str:
    return message.removeprefix(f"{path}: ")


def _design(spec: SweepSpec) -> list[Point]:
    if spec.grid is not None:
        names = list(spec.grid)
        combos = itertools.product(*(spec.grid[n] for n in names))
        return [Point(i, dict(zip(names, map(float, c), strict=True))) for i, c in enumerate(combos)]
    rnd = spec.random
    rng = np.random.default_rng(rnd.seed)
    names = list(rnd.fields)
    low = np.array([rnd.fields[n][0] for n in names])
    high = np.array([rnd.fields[n][1] for n in names])
    draws = rng.uniform(low, high, size=(rnd.samples, len(names)))
    return [Point(i, dict(zip(names, map(float, row), strict=True))) for i, row in enumerate(draws)]


def _urdf_of(problem: Problem) -> tuple[str, float | None]:
    from . import robots

    name = problem.robot.name
    source = str(problem.resolve(name)) if name.endswith(".urdf") else name
    try:
        path = robots.urdf_path(source)
    except InputError as exc:
        raise ProblemError(f"{problem.path}: field 'robot.name': {exc}") from None
    gravity = robots.BUILTIN[name].gravity if name in robots.BUILTIN else None
    return path.read_text(), gravity


# ---------------------------------------------------------------------------- one point's problem
def point_problem(job: dict, scratch: Path) -> Problem:
    """The problem of a point: the base file's data with the fixed fields and the point's values
    set, validated like the file; a scaled robot's URDF is written to ``scratch``.

    Raises:
        ProblemError: a path that is not in the file's data or schema, or a value that does not
            validate (the message names the field).
    """
    path = Path(job["problem_path"])
    data = yaml.safe_load(job["problem_text"])
    scales: dict[str, dict[str, float]] = {}
    for name, value in {**job["fixed"], **job["values"]}.items():
        if name.startswith(SCALE_PREFIX):
            link, _, what = name.removeprefix(SCALE_PREFIX).rpartition(".")
            if not link or what not in SCALES:
                raise ProblemError(
                    f"field '{name}': expected robot.scale.<link>.mass or robot.scale.<link>.length"
                )
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ProblemError(
                    f"field '{name}': a scale factor must be a positive number [-], got {value!r}"
                )
            scales.setdefault(link, {})[what] = float(value)
        else:
            _assign(data, name, value)
    if scales:
        if job["urdf_text"] is None:
            raise ProblemError("robot.scale: the robot's URDF was not read")
        try:
            text = scaled_urdf(job["urdf_text"], scales)
        except ValueError as exc:
            raise ProblemError(f"field 'robot.scale': {exc}") from None
        urdf = Path(scratch) / f"point_{job['index']}.urdf"
        urdf.write_text(text)
        robot = data.setdefault("robot", {})
        robot["name"] = str(urdf.resolve())
        if robot.get("gravity") is None and job["urdf_gravity"] is not None:
            robot["gravity"] = job["urdf_gravity"]
    if job.get("time_budget") is not None:
        data.setdefault("solver", {})["time_budget"] = job["time_budget"]
    problem = Problem.from_text(yaml.safe_dump(data, sort_keys=False), path)
    return problem


def _assign(data: dict, name: str, value: Any) -> None:
    """Set a dotted path in a problem file's data (mappings are made where the file has none; the
    schema then judges the key)."""
    parts = name.split(".")
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here = ".".join(parts[: depth + 1])
        if isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if not isinstance(node.get(part), dict | list):
                    if node.get(part) is not None:
                        raise ProblemError(
                            f"field '{name}': '{here}' is {node[part]!r}, not a mapping or list"
                        )
                    node[part] = {}
                node = node[part]
        elif isinstance(node, list):
            if not (part.isdigit() and int(part) < len(node)):
                raise ProblemError(f"field '{name}': '{here}': no entry {part} in a list of {len(node)}")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        else:  # pragma: no cover - caught above
            raise ProblemError(f"field '{name}': not a path into the problem")


def scaled_urdf(text: str, scales: dict[str, dict[str, float]]) -> str:
    """The URDF with links scaled, ``scales[link] = {"mass": m, "length": s}`` (factors):

    * mass m: the link's mass and its inertia tensor times m;
    * length s: the link as a copy of itself s times the size at the same mass: the origins of
      the joints it carries (its children: the next link, a tip frame) and of its centre of mass
      times s, its inertia tensor about the centre of mass times s^2.

    Visual and collision geometry is left as it is (the planner's dynamics do not read it).

    Raises:
        ValueError: malformed XML, a link that is not in the URDF or has no inertial.
    """
    try:
        root = ET.fromstring(text.encode())
    except ET.ParseError as exc:
        raise ValueError(f"malformed URDF ({exc})") from None
    links = {link.get("name"): link for link in root.findall("link")}
    for name, factors in scales.items():
        link = links.get(name)
        if link is None:
            raise ValueError(f"no link '{name}' in the URDF; links are {list(links)}")
        inertial = link.find("inertial")
        if inertial is None:
            raise ValueError(f"link '{name}' has no <inertial> to scale")
        m, s = factors.get("mass", 1.0), factors.get("length", 1.0)
        mass = inertial.find("mass")
        if mass is not None:
            mass.set("value", _g(float(mass.get("value", 0.0)) * m))
        inertia = inertial.find("inertia")
        if inertia is not None:
            for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                if key in inertia.attrib:
                    inertia.set(key, _g(float(inertia.get(key)) * m * s * s))
        origins = [inertial.find("origin")]
        for joint in root.findall("joint"):
            parent = joint.find("parent")
            if parent is not None and parent.get("link") == name:
                origins.append(joint.find("origin"))
        for origin in origins:
            if origin is not None and "xyz" in origin.attrib:
                xyz = [float(c) * s for c in origin.get("xyz").split()]
                origin.set("xyz", " ".join(_g(c) for c in xyz))
    return ET.tostring(root, encoding="unicode")


def _g(x: float) -> str:
    return repr(float(x))


# ---------------------------------------------------------------------------- the task
def run_point(job: dict) -> dict:
    """Plan one point (in a worker) and return its row: plain data. A point whose problem or plan
    raises gives a row of status ``error`` with the exception's text: the sweep goes on."""
    started = time.perf_counter()
    row: dict[str, Any] = {"index": job["index"], **job["values"]}
    row.update(status="error", reason="", worker=f"{socket.gethostname()}:{os.getpid()}", seed=job["seed"])
    try:
        with tempfile.TemporaryDirectory(prefix="planner-point-") as scratch:
            problem = point_problem(job, Path(scratch))
            row["guess_seed"] = problem.initial_guess.random.seed
            from .planning import plan

            result = plan(problem)
            row.update(_figures(result.summary()))
            if job.get("verify") and result.solved:
                row.update(_closed_loop(problem, result))
            if job["trajectory"] and result.trajectory is not None:
                csv, mcap = Path(scratch) / "trajectory.csv", Path(scratch) / "trajectory.mcap"
                traj = result.trajectory
                times = traj.uniform_times(result.sample_period)
                traj.to_csv(csv, times)
                traj.to_mcap(mcap, times, {"point": {k: str(v) for k, v in job["values"].items()}})
                row["_trajectory_csv"], row["_trajectory_mcap"] = csv.read_text(), mcap.read_bytes()
        row["error"] = None
    except Exception as exc:  # recorded, not raised: one point's failure ends no sweep
        row["status"] = "error"
        row["reason"] = "the point raised"
        row["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    row["time_s"] = time.perf_counter() - started
    return row


def _figures(summary: dict) -> dict:
    out = {
        "status": summary["status"],
        "reason": summary["reason"],
        "final_time": summary["final_time"],
        "cost": summary["cost"],
        "max_passive_residual": summary["max_passive_residual"],
        "max_bound_violation": summary["max_bound_violation"],
        "iterations": summary["iterations_total"],
        "solve_time_s": summary["solve_time_total_s"],
        "plan_time_s": summary["total_time_s"],
    }
    check = summary.get("check")
    if check is not None:
        out["check_ok"] = bool(check.get("ok"))
        for item in check.get("items", []):
            out[f"check_{item['name'].replace(' ', '_')}"] = item["figure"]
    return out


def _closed_loop(problem: Problem, result) -> dict:
    """The verify columns of a solved point: per controller of ``verify.controllers``, its
    successes and runs over ``verify.cases`` and its nominal run's final error."""
    from .closed_loop import run_study
    from .robustness import initial_state

    reference = result.trajectory
    study = run_study(problem, result.robot, reference, x0=initial_state(result.task, reference))
    out: dict[str, Any] = {}
    for name in dict.fromkeys(r.controller for r in study.runs):
        ok, total = study.successes(name)
        out[f"verify_{name}_successes"], out[f"verify_{name}_runs"] = ok, total
        nominal = [r for r in study.runs if r.controller == name and r.case == "nominal"]
        if nominal:
            out[f"verify_{name}_nominal_final_error"] = float(nominal[0].scores.final_error)
    return out


# ---------------------------------------------------------------------------- the data set
def read_rows(path: Path) -> list[dict]:
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path).to_pylist()
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise InputError(f"{path}: cannot read the sweep's data set ({exc})") from None


def write_rows(path: Path, rows: list[dict], fields: Sequence[str]) -> Path:
    """All rows (sorted by index) to a Parquet file, atomically: a crash leaves the previous file."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = sorted(rows, key=lambda r: r["index"])
    names = list(dict.fromkeys(["index", *fields, *(k for r in rows for k in r)]))
    table = pa.table({n: [r.get(n) for r in rows] for n in names})
    return write_atomic(path, lambda f: pq.write_table(table, f))


def _same_values(row: dict, point: Point) -> bool:
    return all(
        row.get(k) is not None and math.isclose(row[k], v, rel_tol=1e-12, abs_tol=0.0)
        for k, v in point.values.items()
    )


@dataclass
class SweepReport:
    sweep: Sweep
    rows: list[dict]
    """Every finished point's row, by index (the earlier runs' too)."""
    ran: list[int] = field(default_factory=list)
    """The indices planned by this run."""
    wall_time_s: float = 0.0
    data: Path | None = None

    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in (*FINISHED, "lost")}
        for row in self.rows:
            out[row["status"]] = out.get(row["status"], 0) + 1
        return out


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    executor: Executor,
    *,
    resume: bool = False,
    time_budget: float | None = None,
    log: Log | None = None,
    on_row: Callable[[dict], None] | None = None,
    progress=None,
    in_flight: int | None = None,
) -> SweepReport:
    """Plan the sweep's points on ``executor`` and write ``out/points.parquet`` (see the module
    docstring). ``resume``: keep the data set's finished rows whose index and values match the
    design's (a ``lost`` row is planned again); without it an existing data set is an error.
    ``on_row(row)`` is called after each finished point is written; ``progress``: an object with
    ``start(total, done, failed, fields)`` and ``update(row, running)`` (:class:`Progress`);
    ``in_flight``: tasks submitted ahead (default: twice the executor's workers, counted again
    before each batch, so a cluster that grows mid-sweep is kept busy).

    Raises:
        InputError: an existing data set without ``resume``, or one of another design.
    """
    started = time.perf_counter()
    say = log or (lambda _msg: None)
    out = Path(out)
    data = out / DATA_FILE
    design = design_digest(sweep, time_budget)
    rows = _previous_rows(sweep, data, resume, design)
    todo = [p for p in sweep.points if p.index not in rows]
    previous = [rows[p.index] for p in sweep.points if p.index in rows]
    if resume and rows:
        say(f"resuming {data}: {len(previous)} finished, {len(todo)} to plan")
    run = uuid.uuid4().hex[:12]
    report = SweepReport(sweep, [], data=data)
    if progress is not None:
        failed = sum(r["status"] != "solved" for r in previous)
        progress.start(len(sweep.points), len(previous), failed, sweep.fields)
    pending: dict[Future, Point] = {}
    queue = iter(todo)
    try:
        while True:
            workers = _workers_now(executor)  # a cluster that grows gets more tasks in flight
            window = max(1, in_flight or 2 * workers)
            for point in itertools.islice(queue, window - len(pending)):
                try:
                    pending[executor.submit(run_point, sweep.job(point, time_budget))] = point
                except BrokenExecutor as exc:  # a local pool whose worker died takes no more tasks
                    write_rows(data, list(rows.values()), sweep.fields)
                    raise PlannerError(
                        f"sweep {sweep.name}: the executor broke ({type(exc).__name__}: a worker process "
                        f"died); {len(rows)} points are in {data}: run again with --resume"
                    ) from None
            if not pending:
                break
            done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            finished = []
            for future in sorted(done, key=lambda f: pending[f].index):
                point = pending.pop(future)
                row = _row_of(future, point, sweep)
                row.update(
                    run=run, design=design, finished=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
                )
                csv, mcap = row.pop("_trajectory_csv", None), row.pop("_trajectory_mcap", None)
                if csv is not None:
                    write_atomic(out / "trajectories" / f"point_{point.index:05d}.csv", csv)
                if mcap is not None:
                    write_atomic(out / "trajectories" / f"point_{point.index:05d}.mcap", mcap)
                rows[point.index] = row
                report.ran.append(point.index)
                finished.append(row)
            write_rows(data, list(rows.values()), sweep.fields)
            for row in finished:
                if progress is not None:
                    progress.update(row, min(len(pending), workers))
                if on_row is not None:
                    on_row(row)
    finally:
        for future in pending:
            future.cancel()
    report.rows = sorted((rows[p.index] for p in sweep.points if p.index in rows), key=lambda r: r["index"])
    report.wall_time_s = time.perf_counter() - started
    return report


def _workers_now(executor: Executor) -> int:
    """How many tasks the executor runs at once now (:meth:`planner.executors.Backend.workers_now`;
    1 for a plain executor)."""
    now = getattr(executor, "workers_now", None)
    return int(now() if now is not None else getattr(executor, "workers", 1))


def design_digest(sweep: Sweep, time_budget: float | None) -> str:
    """What the points' rows depend on besides their values: the base problem's text, its URDF,
    the fixed fields and the time budget, hashed (16 hex digits; every row records it)."""
    import hashlib
    import json

    budget = time_budget if time_budget is not None else sweep.spec.time_budget
    fixed = json.dumps(sweep.spec.fixed, sort_keys=True)
    parts = [sweep.problem_text, sweep.urdf_text or "", fixed, repr(budget)]
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:16]


def _previous_rows(sweep: Sweep, data: Path, resume: bool, design: str) -> dict[int, dict]:
    if not data.exists():
        return {}
    if not resume:
        raise InputError(f"{data} exists: pass --resume to continue that sweep, or another --out")
    by_index = {p.index: p for p in sweep.points}
    kept = {}
    for row in read_rows(data):
        point = by_index.get(row.get("index"))
        if point is None:  # a point outside this run's subset (--points): it stays in the data set
            kept[row["index"]] = row
            continue
        if not _same_values(row, point):
            raise InputError(
                f"{data}: point {point.index} was planned at other values than the sweep's "
                f"({point.label()}): the data set is of another design; use another --out"
            )
        if row.get("design") not in (None, design):
            raise InputError(
                f"{data}: point {point.index} was planned from another base problem, fixed fields or "
                f"time budget (design {row['design']}, now {design}); use another --out"
            )
        if row.get("status") in FINISHED:
            kept[point.index] = row
    return kept


def _row_of(future: Future, point: Point, sweep: Sweep) -> dict:
    """The task's row, or a ``lost`` row when the task itself did not come back."""
    try:
        return future.result()
    except Exception as exc:  # KilledWorker, a lost scheduler, an unpicklable result
        return {
            "index": point.index,
            **point.values,
            "status": "lost",
            "reason": "the task did not come back",
            "error": f"{type(exc).__name__}: {' '.join(str(exc).split())}",
            "seed": sweep.seed,
        }


# ---------------------------------------------------------------------------- progress
class Progress:
    """Points done, failed and running, and the estimated time left: a rich bar on a terminal,
    else one plain line per finished point (``log``)."""

    def __init__(self, console, live: bool, log: Log) -> None:
        self.console, self.live, self.log = console, live, log
        self.bar = None
        self.total = self.done = self.failed = 0
        self.fields: list[str] = []

    def start(self, total: int, done: int, failed: int, fields: Sequence[str] = ()) -> None:
        self.total, self.done, self.failed, self.fields = total, done, failed, list(fields)
        if self.live:
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as Bar

            self.bar = Bar(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("failed {task.fields[failed]}, running {task.fields[running]}"),
                TextColumn("left"),
                TimeRemainingColumn(),
                console=self.console,
                transient=True,
            )
            self.bar.start()
            self.task = self.bar.add_task("points", total=total, completed=done, failed=failed, running=0)

    def update(self, row: dict, running: int) -> None:
        self.done += 1
        self.failed += row["status"] != "solved"
        if self.bar is not None:
            self.bar.update(self.task, advance=1, failed=self.failed, running=running)
        else:
            t = row.get("final_time")
            values = ", ".join(f"{k} = {row[k]:.6g}" for k in self.fields if row.get(k) is not None)
            self.log(
                f"point {row['index']} ({values}): {row['status']}"
                + (f", T* = {t:.6g} s" if t is not None else "")
                + f", {row.get('time_s', 0.0):.1f} s on {row.get('worker', '?')}"
                + f" [{self.done}/{self.total} done, {self.failed} failed, {running} running]"
                + (f": {row['error']}" if row.get("error") else "")
            )

    def stop(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def summary_table(report: SweepReport):
    """A rich table: one line per point (fields, status, T*, cost, residual, times, worker)."""
    from rich.table import Table

    sweep = report.sweep
    table = Table(title=f"sweep {sweep.name}: {len(report.rows)} of {len(sweep.points)} points")
    table.add_column("#", justify="right")
    for name in sweep.fields:
        table.add_column(name, justify="right")
    for col in ("status", "T* [s]", "cost", "residual [N m]", "time [s]", "worker"):
        table.add_column(col, justify="left" if col in ("status", "worker") else "right")

    def num(value, fmt):
        return (
            "-" if value is None or (isinstance(value, float) and math.isnan(value)) else format(value, fmt)
        )

    for row in report.rows:
        table.add_row(
            str(row["index"]),
            *(num(row.get(f), ".6g") for f in sweep.fields),
            row["status"],
            num(row.get("final_time"), ".6g"),
            num(row.get("cost"), ".6g"),
            num(row.get("max_passive_residual"), ".1e"),
            num(row.get("time_s"), ".1f"),
            row.get("worker") or "-",
        )
    return table


__all__ = [
    "DATA_FILE",
    "Point",
    "Progress",
    "RandomDesign",
    "Sweep",
    "SweepReport",
    "SweepSpec",
    "point_problem",
    "read_rows",
    "run_point",
    "run_sweep",
    "scaled_urdf",
    "summary_table",
    "write_rows",
]
