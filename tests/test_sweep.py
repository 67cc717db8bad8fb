"""planner sweep (issue 16): sweep files, their points' problems, the URDF's scaled links, the
executors, the Parquet data set (atomic, resumed), and the faults on a real LocalCluster of two
worker processes: a worker killed mid-task, a point that raises, an interrupted run."""

from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import Executor
from pathlib import Path

import numpy as np
import pytest
import yaml

from planner.cli import main
from planner.errors import InputError, ProblemError
from planner.executors import open_executor
from planner.robot import Robot
from planner.robots import urdf_path
from planner.sweep import Sweep, read_rows, run_sweep, scaled_urdf, write_rows
from planner.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[1]

CHEAP = (ROOT / "benchmarks" / "cheap_acrobot.yaml").read_text()
"""Spong's Acrobot on 30 intervals from the straight line, refined by the default: 1-4 s a point."""


def sweep_file(tmp_path: Path, design: dict, **extra) -> Path:
    (tmp_path / "cheap.yaml").write_text(CHEAP)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"name": "test", "problem": "cheap.yaml", **design, **extra}))
    return path


def grid(**fields) -> dict:
    return {"grid": {k.replace("__", "."): v for k, v in fields.items()}}


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of two single-threaded worker processes, as ``planner sweep`` opens it."""
    with open_executor("dask", workers=2) as executor:
        yield executor


# ---------------------------------------------------------------------------- the sweep file
def test_a_grid_is_the_cartesian_product_and_a_random_design_is_seeded(tmp_path):
    """A grid of 3 x 2 values gives 6 points, the last field varying fastest, values exact; a
    random design of 20 samples lies in its box, is the same for the same seed and differs
    (by more than 1e-3) for another seed. Damaged: a design with both grid and random, or with
    neither, or low >= high, is rejected."""
    path = sweep_file(tmp_path, grid(horizon__max=[6, 7, 8], robot__joints__joint2__effort_limit=[8, 9]))
    sweep = Sweep.from_yaml(path)
    assert [p.index for p in sweep.points] == list(range(6))
    assert [tuple(p.values.values()) for p in sweep.points] == [
        (6, 8), (6, 9), (7, 8), (7, 9), (8, 8), (8, 9)
    ]  # fmt: skip
    box = {"horizon.max": [6.0, 9.0], "robot.joints.joint2.effort_limit": [7.0, 10.0]}

    def draws(seed):
        path = sweep_file(tmp_path, {"random": {"samples": 20, "seed": seed, "fields": box}})
        return np.array([list(p.values.values()) for p in Sweep.from_yaml(path).points])

    a, b = draws(3), draws(4)
    assert a.shape == (20, 2)
    assert np.all(a >= [6, 7]) and np.all(a <= [9, 10])
    assert np.array_equal(a, draws(3))
    assert np.max(np.abs(a - b)) > 1e-3
    for damaged in (
        {**grid(horizon__max=[6]), "random": {"samples": 2, "fields": box}},
        {},
        {"random": {"samples": 2, "fields": {"horizon.max": [9, 6]}}},
    ):
        with pytest.raises(ProblemError, match="sweep.yaml"):
            Sweep.from_yaml(sweep_file(tmp_path, damaged))


@pytest.mark.parametrize(
    "design, words",
    [
        (grid(horizon__maxx=[6, 7]), ["point 0", "horizon.maxx", "unknown key"]),
        (grid(robot__joints__joint2__effort_limit=[8, -1]), ["point 1", "effort_limit", "must be > 0"]),
        (grid(robot__joints__joint9__effort_limit=[8]), ["point 0", "joint9", "unknown joint"]),
        (grid(task__final__q__5=[0.1]), ["point 0", "task.final.q.5", "no entry 5"]),
        (grid(horizon__T__x=[1]), ["point 0", "horizon.T.x", "not a mapping"]),
        (grid(robot__scale__link7__mass=[2]), ["point 0", "robot.scale", "no link 'link7'"]),
        (grid(robot__scale__link2__mass=[1, 0]), ["point 1", "robot.scale.link2.mass", "positive"]),
        (grid(robot__scale__link2__width=[1]), ["point 0", "robot.scale.link2.width", "mass or"]),
        (
            {**grid(horizon__max=[8]), "verify": True, "fixed": {"verify.controllers": ["geometric_phase"]}},
            ["point 0", "verify.controllers", "studied apart"],
        ),
        (
            {**grid(horizon__max=[8]), "verify": True, "fixed": {"verify.tvlqr.Q": [1.0, 1.0]}},
            ["point 0", "verify.tvlqr.Q", "expected 4 diagonal entries"],
        ),
    ],
)
def test_a_bad_field_or_value_is_a_problem_error_before_any_solve(
    tmp_path, monkeypatch, capsys, design, words
):
    """Each damaged sweep (unknown path, invalid value, unknown joint, a list entry that is not
    there, a path through a scalar, an unknown link, a zero scale, an unknown scale; with
    `verify: true`, a controller that tracks no plan and a TVLQR weight of the wrong size) is a
    ProblemError naming the sweep file, the point and the field; ``planner sweep`` exits 2 with
    one stderr line, and no point was planned (the plan function is never called)."""
    import planner.planning

    monkeypatch.setattr(planner.planning, "plan", lambda *a, **k: pytest.fail("a point was planned"))
    path = sweep_file(tmp_path, design)
    with pytest.raises(ProblemError) as info:
        Sweep.from_yaml(path)
    for word in [str(path), *words]:
        assert word in str(info.value)
    code = main(["sweep", str(path), "--executor", "serial", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and words[1] in err
    assert not (tmp_path / "out" / "points.parquet").exists()


def test_the_base_problem_must_exist_and_validate(tmp_path):
    """Damaged: a sweep naming a missing problem file, and one whose base problem is invalid, are
    ProblemErrors naming the file."""
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"problem": "missing.yaml", **grid(horizon__max=[6])}))
    with pytest.raises(ProblemError, match="missing.yaml"):
        Sweep.from_yaml(path)
    (tmp_path / "bad.yaml").write_text(CHEAP.replace("max: 8.0", "max: -8.0"))
    path.write_text(yaml.safe_dump({"problem": "bad.yaml", **grid(horizon__max=[6])}))
    with pytest.raises(ProblemError, match="bad.yaml"):
        Sweep.from_yaml(path)


# ---------------------------------------------------------------------------- robot parameters
def test_a_scaled_link_has_the_scaled_mass_inertia_and_lengths():
    """robot.scale.link2: mass x2 and length x1.5 on Spong's Acrobot: link 2's mass 2 kg, its
    centre of mass at 1.5 m, its inertia 0.33 x 2 x 1.5^2 kg m^2 and the tip frame at 3 m from
    joint 2; link 1 and joint 2's origin (link 1's length) unchanged; all to 1e-12. Damaged: an
    unknown link, a link without inertial and malformed XML raise ValueError."""
    text = urdf_path("spong_acrobot").read_text()
    base = Robot.from_urdf(urdf_path("spong_acrobot"))
    scaled_text = scaled_urdf(text, {"link2": {"mass": 2.0, "length": 1.5}})
    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"scaled_{os.getpid()}.urdf"
    path.write_text(scaled_text)
    try:
        scaled = Robot.from_urdf(path)
    finally:
        path.unlink()
    m0, m1 = base.model, scaled.model
    assert m1.inertias[2].mass == pytest.approx(2.0, abs=1e-12)
    assert np.allclose(m1.inertias[2].lever, [0, 0, 1.5], atol=1e-12)
    assert np.allclose(m1.inertias[2].inertia, 0.33 * 2 * 1.5**2 * np.eye(3), atol=1e-12)
    tip = m1.frames[m1.getFrameId("tip")].placement.translation
    assert np.allclose(tip, [0, 0, 3.0], atol=1e-12)
    assert np.allclose(m1.jointPlacements[2].translation, m0.jointPlacements[2].translation, atol=1e-12)
    assert m1.inertias[1] == m0.inertias[1]
    for scales, match in (
        ({"link9": {"mass": 2.0}}, "no link"),
        ({"base": {"mass": 2.0}}, "no <inertial>"),
    ):
        with pytest.raises(ValueError, match=match):
            scaled_urdf(text, scales)
    with pytest.raises(ValueError, match="malformed"):
        scaled_urdf(text[:-20], {"link2": {"mass": 2.0}})


# ---------------------------------------------------------------------------- executors
def square(x):
    return x * x, os.getpid()


@pytest.mark.slow
def test_the_executor_kinds_run_a_task_and_bad_ones_are_input_errors(monkeypatch):
    """serial runs the task in this process, processes in another (pid differs), both give the
    result exactly; damaged: an unknown kind, workers = 0, a scheduler with the processes kind
    and an unreachable PLANNER_SCHEDULER are InputErrors."""
    with open_executor("serial") as ex:
        assert ex.submit(square, 7).result() == (49, os.getpid())
    with open_executor("processes", workers=1) as ex:
        value, pid = ex.submit(square, 7).result()
        assert value == 49 and pid != os.getpid()
    with pytest.raises(InputError, match="expected one of"):
        open_executor("threads").__enter__()
    with pytest.raises(InputError, match="workers"):
        open_executor("serial", workers=0).__enter__()
    with pytest.raises(InputError, match="needs the dask executor"):
        open_executor("processes", scheduler="tcp://127.0.0.1:1").__enter__()
    monkeypatch.setenv("PLANNER_SCHEDULER", "tcp://127.0.0.1:1")
    with pytest.raises(InputError, match="cannot connect"):
        open_executor("dask").__enter__()


def test_a_local_cluster_serves_the_dask_dashboard_and_names_its_address(cluster, monkeypatch):
    """The two-worker LocalCluster serves the Dask dashboard (bokeh is a dependency) on a free
    port: its status page answers HTTP 200 and is Dask's, and the address is what
    ``open_executor`` logs ("Dask dashboard: ..."). Damaged: without bokeh (its module hidden) no
    address is claimed, since the scheduler would answer only health and metrics there."""
    import importlib.util
    import urllib.request

    from planner import executors

    assert cluster.dashboard and cluster.dashboard.startswith("http://")
    with urllib.request.urlopen(cluster.dashboard, timeout=30) as page:
        assert page.status == 200 and b"Dask" in page.read()
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name: None if name == "bokeh" else find_spec(name)
    )
    assert not executors._dashboard()
    said: list[str] = []
    with open_executor("dask", workers=1, log=said.append) as ex:
        assert ex.dashboard is None
    assert not any("dashboard" in line for line in said) and said[0].startswith("running on 1 worker")


@pytest.mark.slow
def test_a_script_without_a_main_guard_is_told_why_its_local_cluster_did_not_start(tmp_path):
    """Dask spawns a LocalCluster's workers, which import the caller's script again: a plain
    script that opens the dask executor at its top level cannot start them. It gets a
    PlannerError naming the script, the main guard and the forked 'processes' executor (not
    Dask's "Nanny failed to start." alone); the same code under the guard runs its task."""
    import subprocess
    import sys

    task = 'with open_executor("dask", workers=1) as ex:\n    print("ran", ex.submit(abs, -3).result())\n'
    plain, guarded = tmp_path / "plain.py", tmp_path / "guarded.py"
    plain.write_text("from planner.executors import open_executor\n" + task)
    indented = "".join(f"    {line}\n" for line in task.splitlines())
    guarded.write_text('from planner.executors import open_executor\nif __name__ == "__main__":\n' + indented)
    run = subprocess.run([sys.executable, str(plain)], capture_output=True, text=True, timeout=300)
    last = run.stderr.strip().splitlines()[-1]
    assert run.returncode == 1 and last.startswith("planner.errors.PlannerError"), run.stderr[-2000:]
    assert str(plain) in last and 'if __name__ == "__main__":' in last and "'processes'" in last
    run = subprocess.run([sys.executable, str(guarded)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and run.stdout.strip() == "ran 3", run.stderr[-2000:]


# ---------------------------------------------------------------------------- the data set
def test_a_crash_while_writing_leaves_the_previous_data_set(tmp_path, monkeypatch):
    """A write of the data set that dies half-way (pyarrow raising after writing some bytes)
    leaves the previous file: it reads back with its 2 rows, equal, and no temporary file is left.
    Damaged: a truncated Parquet file is an InputError naming it."""
    import pyarrow.parquet as pq

    data = tmp_path / "points.parquet"
    rows = [{"index": 0, "a": 1.0, "status": "solved"}, {"index": 1, "a": 2.0, "status": "failed"}]
    write_rows(data, rows, ["a"])

    def dies(table, f, **_):
        f.write(b"PAR1 half a file")
        raise OSError("disk full")

    monkeypatch.setattr(pq, "write_table", dies)
    with pytest.raises(OSError, match="disk full"):
        write_rows(data, [*rows, {"index": 2, "a": 3.0, "status": "solved"}], ["a"])
    monkeypatch.undo()
    assert read_rows(data) == rows
    assert sorted(p.name for p in tmp_path.iterdir()) == ["points.parquet"]
    damaged = tmp_path / "damaged.parquet"
    damaged.write_bytes(data.read_bytes()[:-30])
    with pytest.raises(InputError, match="damaged.parquet"):
        read_rows(damaged)


def test_planner_sweep_writes_rows_plots_and_trajectories_and_resumes(tmp_path, capsys):
    """``planner sweep`` (serial) of 2 points of the cheap problem: exit 0, one plain progress line
    per point on stderr (not a terminal), the data set has one row per point with its values
    (exact), status solved, T* in [1, 8] s, passive residual < 1e-6 N m, the check's figures,
    times, worker and run; a T* plot per field and a trajectory CSV and MCAP per point (its last
    time = T* to 1e-9 s; the MCAP's positions the CSV's, 1e-12). Damaged: running again without
    --resume exits 2 (the data set exists); with --resume it plans nothing and the rows are
    unchanged."""
    path = sweep_file(tmp_path, grid(robot__joints__joint2__effort_limit=[8, 10]), trajectories=True)
    out = tmp_path / "out"
    code = main(["sweep", str(path), "--executor", "serial", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    lines = [line for line in captured.err.splitlines() if line.startswith("point ")]
    assert len(lines) == 2 and all("solved, T* = " in line for line in lines), captured.err
    rows = read_rows(out / "points.parquet")
    assert [r["index"] for r in rows] == [0, 1]
    assert [r["robot.joints.joint2.effort_limit"] for r in rows] == [8.0, 10.0]
    for row in rows:
        assert row["status"] == "solved" and 1.0 <= row["final_time"] <= 8.0
        assert row["max_passive_residual"] < 1e-6 and row["check_ok"] is True
        assert row["check_passive_residual"] is not None and row["solve_time_s"] > 0
        assert row["worker"].endswith(f":{os.getpid()}") and row["error"] is None
        csv = np.loadtxt(out / "trajectories" / f"point_{row['index']:05d}.csv", delimiter=",", skiprows=1)
        assert csv[-1, 0] == pytest.approx(row["final_time"], abs=1e-9)
        mcap = Trajectory.from_mcap(out / "trajectories" / f"point_{row['index']:05d}.mcap")
        np.testing.assert_allclose(mcap.q(mcap.knots), csv[:, 1:3], rtol=0, atol=1e-12)  # the same samples
    assert (out / "final_time_vs_robot.joints.joint2.effort_limit.png").stat().st_size > 1000
    assert "2/2 points: 2 solved" in captured.out
    code = main(["sweep", str(path), "--executor", "serial", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "--resume" in err and err.count("\n") == 1
    code = main(["sweep", str(path), "--executor", "serial", "--out", str(out), "--resume"])
    assert code == 0 and "planned 0" in capsys.readouterr().out
    assert read_rows(out / "points.parquet") == rows


def test_a_resume_refuses_a_data_set_of_another_design(tmp_path):
    """Damaged: a data set whose point 1 was planned at another value than the sweep's (8.5 for
    10) is an InputError on resume naming point 1, and the data set is left as it was."""
    path = sweep_file(tmp_path, grid(robot__joints__joint2__effort_limit=[8, 10]))
    out = tmp_path / "out"
    rows = [
        {"index": 0, "robot.joints.joint2.effort_limit": 8.0, "status": "solved"},
        {"index": 1, "robot.joints.joint2.effort_limit": 8.5, "status": "solved"},
    ]
    write_rows(out / "points.parquet", rows, ["robot.joints.joint2.effort_limit"])
    with open_executor("serial") as ex, pytest.raises(InputError, match="point 1"):
        run_sweep(Sweep.from_yaml(path), out, ex, resume=True)
    assert read_rows(out / "points.parquet") == rows


def test_a_resume_refuses_rows_of_another_base_problem_or_fixed_fields(tmp_path):
    """Every row records the design it was planned from (the base problem, its URDF, the fixed
    fields, the time budget: design_digest); resuming with other fixed fields (30 intervals, now
    40) is an InputError naming the point, and the data set is left as it was; the same sweep
    file resumes (its digest is the rows')."""
    from planner.sweep import design_digest

    design = grid(robot__joints__joint2__effort_limit=[8, 10])
    path = sweep_file(tmp_path, design, fixed={"transcription.intervals": 30})
    before = design_digest(Sweep.from_yaml(path), None)
    rows = [
        {"index": i, "robot.joints.joint2.effort_limit": v, "status": "solved", "design": before}
        for i, v in enumerate([8.0, 10.0])
    ]
    out = tmp_path / "out"
    write_rows(out / "points.parquet", rows, ["robot.joints.joint2.effort_limit"])
    with open_executor("serial") as ex:
        assert run_sweep(Sweep.from_yaml(path), out, ex, resume=True).ran == []
    changed = sweep_file(tmp_path, design, fixed={"transcription.intervals": 40})
    assert design_digest(Sweep.from_yaml(changed), None) != before
    with open_executor("serial") as ex, pytest.raises(InputError, match="point 0 was planned from another"):
        run_sweep(Sweep.from_yaml(changed), out, ex, resume=True)
    assert read_rows(out / "points.parquet") == rows


# ---------------------------------------------------------------------------- faults on a LocalCluster
@pytest.mark.slow
def test_a_point_that_raises_is_recorded_and_the_others_go_on(tmp_path, cluster):
    """On 2 Dask workers: point 1 sets the final joint-2 angle to 0.5 rad, which validates but
    makes the task invalid when its OCP is built in the worker (the upright rest state is no
    equilibrium): its row has status error and the ProblemError's text; points 0 and 2, the same
    design with 0.0 there, are solved; each index appears once."""
    path = sweep_file(tmp_path, grid(task__final__q__1=[0.0, 0.5, 0.0]))
    report = run_sweep(Sweep.from_yaml(path), tmp_path / "out", cluster)
    rows = read_rows(tmp_path / "out" / "points.parquet")
    assert [r["index"] for r in rows] == [0, 1, 2]
    assert [r["status"] for r in rows] == ["solved", "error", "solved"]
    assert rows[1]["error"].startswith("ProblemError") and "not an equilibrium" in rows[1]["error"]
    assert rows[0]["error"] is None and report.counts()["error"] == 1
    assert {r["worker"] for r in rows} <= _worker_names(cluster)


def _worker_names(executor) -> set[str]:
    import socket

    return {f"{socket.gethostname()}:{pid}" for pid in executor.client.run(os.getpid).values()}


@pytest.mark.slow
def test_an_interrupted_sweep_resumes_without_redoing_finished_points(tmp_path, cluster):
    """On 2 Dask workers: a 5-point sweep interrupted (KeyboardInterrupt) after its 2nd finished
    point leaves a data set of the finished rows (those 2, and any finished in the same batch);
    the resume plans only the others (counted: ``report.ran``), the earlier rows keep their run
    id and values, and every index 0-4 appears once. Damaged: resuming without --resume is an
    InputError."""
    path = sweep_file(tmp_path, grid(robot__joints__joint2__effort_limit=[8, 9, 10, 11, 12]))
    out = tmp_path / "out"
    seen: list[int] = []

    def stop(row):
        seen.append(row["index"])
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(Sweep.from_yaml(path), out, cluster, on_row=stop)
    first = read_rows(out / "points.parquet")
    done = {r["index"] for r in first}
    assert set(seen) <= done and len(done) < 5
    with pytest.raises(InputError, match="--resume"):
        run_sweep(Sweep.from_yaml(path), out, cluster)
    report = run_sweep(Sweep.from_yaml(path), out, cluster, resume=True)
    assert sorted(report.ran) == sorted(set(range(5)) - done)
    rows = read_rows(out / "points.parquet")
    assert [r["index"] for r in rows] == [0, 1, 2, 3, 4]
    assert all(r["status"] == "solved" for r in rows)
    earlier = {r["index"]: r for r in first}
    for row in rows:
        if row["index"] in earlier:
            assert row["run"] == earlier[row["index"]]["run"] and row == earlier[row["index"]]
        else:
            assert row["run"] != first[0]["run"]


@pytest.mark.slow
def test_a_sweep_process_killed_mid_run_resumes_from_its_data_set(tmp_path, capsys):
    """`planner sweep` as its own process (serial executor) is killed by SIGKILL (no handler, no
    cleanup: a crash) once its data set holds 2 finished rows; the data set it leaves is complete
    Parquet with only finished rows (2 to 4: one more may land before the signal); `planner
    sweep --resume` plans only the missing points and every index 0-5 appears once, the earlier
    rows unchanged. Damaged: a data set cut short (the first half of its bytes, as a crash in the
    middle of a non-atomic write would leave it) is refused on --resume with an input error."""
    import subprocess
    import sys

    path = sweep_file(tmp_path, grid(robot__joints__joint2__effort_limit=[8, 9, 10, 11, 12, 13]))
    out = tmp_path / "out"
    data = out / "points.parquet"
    planner = Path(sys.executable).with_name("planner")
    command = [str(planner), "sweep", str(path), "--executor", "serial", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True
    )
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if data.exists() and len(read_rows(data)) >= 2:
                break
            time.sleep(0.05)
        assert proc.poll() is None, proc.stderr.read().decode()
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    first = read_rows(data)
    assert 2 <= len(first) < 6 and all(r["status"] == "solved" for r in first)
    assert main(["sweep", str(path), "--executor", "serial", "--out", str(out), "--resume", "--quiet"]) == 0
    assert f"planned {6 - len(first)} in" in capsys.readouterr().out
    rows = read_rows(data)
    assert [r["index"] for r in rows] == list(range(6))
    assert [r for r in rows if r["index"] in {f["index"] for f in first}] == first
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "points.parquet").write_bytes(data.read_bytes()[: data.stat().st_size // 2])
    resume = ["sweep", str(path), "--executor", "serial", "--out", str(cut), "--resume", "--quiet"]
    assert main(resume) == 2
    assert "points.parquet" in capsys.readouterr().err


@pytest.mark.slow
def test_a_worker_killed_mid_task_is_retried_and_its_point_appears_once(tmp_path):
    """On a fresh LocalCluster of 2 worker processes: while the sweep of 4 points runs, the worker
    process running a point is killed (SIGKILL, by its pid from ``client.run(os.getpid)``) 0.5 s
    into its task; the scheduler reruns the task on another worker: the data set has each index
    0-3 exactly once, all solved, and no row was computed by the killed pid. Damaged: the pid
    killed is gone from the cluster's workers (it really died)."""
    path = sweep_file(tmp_path, grid(robot__joints__joint2__effort_limit=[8, 9, 10, 11]))
    out = tmp_path / "out"
    with open_executor("dask", workers=2) as ex:
        client = ex.client
        pids = client.run(os.getpid)
        result: dict = {}
        thread = threading.Thread(
            target=lambda: result.setdefault("report", run_sweep(Sweep.from_yaml(path), out, ex))
        )
        thread.start()
        deadline = time.monotonic() + 30
        busy = []
        while not busy and time.monotonic() < deadline:
            busy = [w for w, keys in client.processing().items() if keys]
            time.sleep(0.05)
        assert busy, "no task started"
        time.sleep(0.5)
        killed = pids[busy[0]]
        os.kill(killed, signal.SIGKILL)
        thread.join(timeout=600)  # a loaded 2-core machine: the nanny restarts the worker
        assert not thread.is_alive()
        alive = set(client.run(os.getpid).values())
    assert killed not in alive
    rows = read_rows(out / "points.parquet")
    assert [r["index"] for r in rows] == [0, 1, 2, 3]
    assert all(r["status"] == "solved" for r in rows), [(r["status"], r["error"]) for r in rows]
    assert all(not r["worker"].endswith(f":{killed}") for r in rows)
    assert sorted(result["report"].ran) == [0, 1, 2, 3]


class _InFlight(Executor):
    """A real executor, counted: the most tasks submitted and not yet done at any moment."""

    def __init__(self, inner) -> None:
        self.inner, self.running, self.most = inner, 0, []
        self.lock = threading.Lock()

    def workers_now(self) -> int:
        return self.inner.workers_now()

    def submit(self, fn, /, *args, **kwargs):
        with self.lock:
            self.running += 1
            self.most.append(self.running)
        future = self.inner.submit(fn, *args, **kwargs)
        future.add_done_callback(lambda _f: self._done())
        return future

    def _done(self) -> None:
        with self.lock:
            self.running -= 1


@pytest.mark.slow
def test_a_cluster_that_grows_mid_sweep_gets_more_tasks_in_flight(tmp_path):
    """On a LocalCluster of 1 worker, a 6-point sweep keeps 2 tasks in flight (twice the
    workers); when the cluster is scaled to 2 workers after the first finished point, the sweep
    counts them again before its next batch and keeps up to 4 in flight, so both run. Damaged:
    before the scaling no more than 2 were ever in flight."""
    path = sweep_file(tmp_path, grid(robot__joints__joint2__effort_limit=[8, 9, 10, 11, 12, 13]))
    with open_executor("dask", workers=1) as ex:
        counted = _InFlight(ex)
        assert ex.workers_now() == 1
        before: list[int] = []

        def grow(row):
            if not before:
                before.extend(counted.most)
                ex.client.cluster.scale(2)
                ex.client.wait_for_workers(2, timeout=120)

        report = run_sweep(Sweep.from_yaml(path), tmp_path / "out", counted, on_row=grow)
        assert ex.workers_now() == 2
    assert max(before) == 2
    assert max(counted.most[len(before) :]) >= 3
    assert sorted(report.ran) == list(range(6)) and len({r["worker"] for r in report.rows}) == 2


# ---------------------------------------------------------------------------- the shipped sweep
@pytest.mark.slow
def test_the_shipped_sweep_has_100_points_and_a_subset_of_it_runs(tmp_path):
    """problems/sweep_acrobot_design.yaml: 10 torque limits x 10 link-2 lengths = 100 points,
    every one valid; 3 of them (0, 55, 99: the corners and the middle), cheapened by fixed fields
    (30 intervals, no mesh refinement, the straight-line guess), run serially: one row each at
    the design's values, each a finished status, and the solved ones within [1, 8] s. Damaged:
    a subset index outside the design (100) is a ProblemError."""
    shipped = ROOT / "problems" / "sweep_acrobot_design.yaml"
    sweep = Sweep.from_yaml(shipped)
    assert len(sweep.points) == 100 and sweep.fields == [
        "robot.joints.joint2.effort_limit",
        "robot.scale.link2.length",
    ]
    cheap = {
        "transcription.intervals": 30,
        "transcription.mesh_refinement": None,
        "initial_guess": {"type": "linear"},
    }
    subset = Sweep.from_yaml(shipped, points=[0, 55, 99], fixed=cheap)
    with open_executor("serial") as ex:
        report = run_sweep(subset, tmp_path, ex)
    assert [r["index"] for r in report.rows] == [0, 55, 99]
    for row, point in zip(report.rows, subset.points, strict=True):
        assert all(row[k] == v for k, v in point.values.items())
        assert row["status"] in ("solved", "failed"), row["error"]
        if row["status"] == "solved":
            assert 1.0 <= row["final_time"] <= 8.0
    with pytest.raises(ProblemError, match="point 100"):
        Sweep.from_yaml(shipped, points=[100])


@pytest.mark.slow
def test_the_shipped_sweep_s_nominal_point_plans_on_dask_as_the_shipped_problem(tmp_path, cluster):
    """Point 44 of problems/sweep_acrobot_design.yaml (|tau2| <= 8 N m, link 2 at 1.0 x: the
    shipped Spong problem itself), with the whole default pipeline, on the two-worker Dask
    cluster: solved at the shipped plan's T* = 2.74189 s (5e-6 s, as tests/test_swing_up.py
    asserts it). The random search's screening asks for worker processes ("auto"), which a Dask
    worker (daemonic) may not start: it runs its starts in the worker instead (before that, every
    point of the shipped sweep raised "daemonic processes are not allowed to have children")."""
    subset = Sweep.from_yaml(ROOT / "problems" / "sweep_acrobot_design.yaml", points=[44])
    report = run_sweep(subset, tmp_path, cluster)
    (row,) = report.rows
    assert row["status"] == "solved", row["error"]
    assert row["final_time"] == pytest.approx(2.74189, abs=5e-6)


@pytest.mark.slow
def test_planner_verify_runs_its_cases_on_dask(tmp_path, capsys):
    """`planner verify FILE --executor dask` (a LocalCluster of this machine's workers): the same
    verify.json rows as the run in this process (every number bit for bit), and the line that
    says where the runs went."""
    import json

    import yaml
    from test_cli_closed_loop import TINY

    data = json.loads(json.dumps(TINY))
    data["verify"]["controllers"] = ["tvlqr"]
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["verify", str(path), "--out", str(tmp_path / "here"), "--quiet"]) == 0
    assert main(["verify", str(path), "--out", str(tmp_path / "dask"), "--executor", "dask"]) == 0
    err = capsys.readouterr().err
    assert "Dask at tcp://" in err and "Dask dashboard: http://" in err
    here, there = (json.loads((tmp_path / d / "verify.json").read_text())["runs"] for d in ("here", "dask"))
    drop = ("wall_time",)
    assert [{k: v for k, v in r.items() if k not in drop} for r in there] == [
        {k: v for k, v in r.items() if k not in drop} for r in here
    ]


def test_a_sweep_can_track_each_plan_in_closed_loop(tmp_path):
    """`verify: true`: each solved point's plan is tracked by the problem's verify controllers in
    its verify cases (here seed 003's arm from tests/test_cli_closed_loop.py, TVLQR, nominal and 5
    delays: the plan is tracked as planned, at the full torque limit), and the row has TVLQR's
    successes out of 6 runs and its nominal final error: the nominal run ends within the 1e-2
    success tolerance and at least it succeeds. Without `verify` the row has no such column."""
    from test_cli_closed_loop import TINY

    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(TINY))  # seed 003's arm, rest to rest
    fixed = {"verify.controllers": ["tvlqr"], "verify.cases": ["nominal", "delays"]}
    design = {"grid": {"robot.joints.joint1.effort_limit": [5.0]}, "verify": True, "fixed": fixed}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"name": "tracked", "problem": "tiny.yaml", **design}))
    with open_executor("serial") as ex:
        (row,) = run_sweep(Sweep.from_yaml(path), tmp_path / "v", ex).rows
    assert row["status"] == "solved", row["error"]
    assert row["verify_tvlqr_runs"] == 6 and 0 <= row["verify_tvlqr_successes"] <= 6
    assert row["verify_tvlqr_successes"] >= 1 and row["verify_tvlqr_nominal_final_error"] < 1e-2
    (tmp_path / "p").mkdir()
    plain = sweep_file(tmp_path / "p", grid(robot__joints__joint2__effort_limit=[8.0]))
    with open_executor("serial") as ex:
        (row,) = run_sweep(Sweep.from_yaml(plain), tmp_path / "p" / "out", ex).rows
    assert not any(k.startswith("verify_") for k in row)


# Added to test_search's minimal Spong file: a random-path search of 6 starts (and its basin hops)
# screened 2 at a time; no plots or page (the summaries are compared).
SCREENED = """\
transcription: {intervals: 40}
initial_guess:
  type: random
  random: {starts: 6, workers: 2}
  screening: {intervals: 20, min_starts: 6, agree: 6, keep: 1}
outputs: {plots: false, animation: false}
"""


def _untimed(record):
    """A summary without its wall-clock figures (keys ending in ``_s``)."""
    if isinstance(record, dict):
        return {k: _untimed(v) for k, v in record.items() if not k.endswith("_s")}
    if isinstance(record, list):
        return [_untimed(v) for v in record]
    return record


@pytest.mark.slow
def test_planner_solve_screens_its_starts_on_dask_as_in_a_local_pool(tmp_path, capsys):
    """`planner solve FILE --executor dask --workers 2` (a LocalCluster of 2 worker processes):
    the search's starts and basin hops are tasks of the cluster, and the whole summary (every
    start's and hop's status, cost and horizon, the candidates, T* and the cost) equals the run
    on the default local pool, bit for bit, but for wall-clock times; the plan is solved. Damaged:
    `--workers` without an executor and a scheduler nobody serves are input errors (exit 2, one
    line)."""
    import json

    from test_search import MINIMAL

    path = tmp_path / "screened.yaml"
    path.write_text(MINIMAL.lstrip() + SCREENED)
    assert main(["solve", str(path), "--out", str(tmp_path / "pool"), "--quiet"]) == 0
    capsys.readouterr()
    dask = ["solve", str(path), "--out", str(tmp_path / "dask"), "--executor", "dask", "--workers", "2"]
    assert main(dask) == 0
    assert "2 workers (Dask at tcp://" in capsys.readouterr().err
    pool, there = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("pool", "dask"))
    assert there["status"] == "solved" and len(there["screening"]["starts"]) >= 6
    assert there["screening"]["hops"], "the search hopped"
    assert _untimed(there) == _untimed(pool)
    assert main(["solve", str(path), "--workers", "2"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "planner: error: --workers: needs --executor (or --scheduler)"
    ]
    assert main(["solve", str(path), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("planner: error: scheduler tcp://127.0.0.1:9: cannot connect")
