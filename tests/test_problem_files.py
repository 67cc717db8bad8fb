"""Problem files: schema, validation, and the CLI's answer to bad input (exit code 2, one line
on stderr naming the field, never a traceback)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.cli import main
from planner.errors import ProblemError
from planner.problem import Problem, evaluate_expression, schema

PROBLEMS = sorted(  # sweep_*.yaml are sweep files (planner sweep; tests/test_sweep.py)
    p for p in (Path(__file__).parents[1] / "problems").glob("*.yaml") if not p.stem.startswith("sweep_")
)
MINIMAL = {
    "name": "tiny",
    "robot": {"name": "spong_acrobot"},
    "task": {"kind": "swing_up", "initial": {"q": ["pi", 0]}, "final": {"q": [0, 0]}},
    "objective": "time",
}


def write(tmp_path: Path, data) -> Path:
    path = tmp_path / "problem.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def run_cli(args, capsys) -> tuple[int, str, str]:
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_shipped_problems_validate(path, capsys):
    code, out, _ = run_cli(["validate", str(path)], capsys)
    assert code == 0 and "valid" in out


def test_shipped_problem_names():
    """The issue's file names, exactly."""
    names = {p.name for p in PROBLEMS}
    assert {
        "book_3_2_rewinding_acrobot.yaml",
        "spong_acrobot_min_time.yaml",
        "book_3_1_pendubot_swing_up.yaml",
        "seed003_rest_to_rest.yaml",
        "seed002_reorientation.yaml",
    } <= names


def test_schema_has_a_unit_in_every_field_description(capsys):
    """Every leaf field of the JSON Schema says its unit in brackets ([-] if dimensionless)."""
    code, out, _ = run_cli(["schema"], capsys)
    assert code == 0
    doc = json.loads(out)
    assert doc == schema()
    missing = [
        f"{model}.{key}"
        for model, definition in [("Problem", doc), *doc["$defs"].items()]
        for key, sub in definition.get("properties", {}).items()
        if "$ref" not in json.dumps(sub)
        and not ("[" in sub.get("description", "") and "]" in sub.get("description", ""))
    ]
    assert not missing, f"fields without a [unit] in their description: {missing}"


def test_expressions():
    assert evaluate_expression("pi/2") == pytest.approx(1.5707963267948966)
    assert evaluate_expression("-2*pi") == pytest.approx(-6.283185307179586)
    assert evaluate_expression("90 deg") == pytest.approx(1.5707963267948966)
    for bad in ("__import__('os')", "pi/0", "x", "1e999", ""):
        with pytest.raises(ValueError):
            evaluate_expression(bad)


@pytest.mark.parametrize(
    "mutation,field",
    [
        (lambda d: d["robot"].update(name="no_such_robot"), "robot.name"),
        (lambda d: d["robot"].update(actuated=["elbow"]), "robot.actuated"),
        (lambda d: d["robot"].update(joints={"elbow": {"damping": 0.1}}), "robot.joints.elbow"),
        (lambda d: d["robot"].update(joints={"joint1": {"damping": -0.1}}), "robot.joints.joint1.damping"),
        (
            lambda d: d["robot"].update(joints={"joint2": {"effort_limit": -8}}),
            "robot.joints.joint2.effort_limit",
        ),
        (lambda d: d.update(horizon={"T": "free", "min": 5, "max": 1}), "horizon"),
        (lambda d: d.update(horizon={"T": -1}), "horizon"),
        (lambda d: d.update(transcription={"intervals": "many"}), "transcription.intervals"),
        (lambda d: d.update(transcription={"method": "euler"}), "transcription.method"),
        (lambda d: d.update(bogus=1), "bogus"),
        (lambda d: d["task"].update(speed=3), "task.speed"),
        (lambda d: d["task"]["initial"].update(q=[0, 0, 0]), "task.initial.q"),
        (lambda d: d["task"]["final"].update(q={"joint7": 0}), "task.final.q.joint7"),
        (lambda d: d["task"]["final"].update(q=["pie", 0]), "task.final.q.0"),
        (lambda d: d.update(objective="fastest"), "objective"),
        (lambda d: d.update(objective={"time": -1}), "objective.time"),
        (lambda d: d.update(solver={"name": "snopt"}), "solver.name"),
        (
            lambda d: d["task"]["final"].update(end_effector={"frame": "hand", "position": [0, 0, 1]}),
            "task.final.end_effector.frame",
        ),
        (lambda d: d.pop("robot"), "robot"),
    ],
)
def test_bad_problems_exit_2_naming_the_field(tmp_path, capsys, mutation, field):
    data = json.loads(json.dumps(MINIMAL))
    mutation(data)
    path = write(tmp_path, data)
    code, out, err = run_cli(["validate", str(path)], capsys)
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"'{field}" in err or f"field '{field}'" in err, err
    assert str(path) in err


@pytest.mark.parametrize(
    "text,expected",
    [
        ("name: [unclosed\n", "YAML syntax error at line 2"),
        ("- just\n- a list\n", "expected a mapping"),
        ("", "expected a mapping"),
        ("name: x\nrobot: {name: spong_acrobot}\n\tbad: tab\n", "YAML syntax error"),
    ],
)
def test_yaml_errors(tmp_path, capsys, text, expected):
    code, _, err = run_cli(["validate", str(write(tmp_path, text))], capsys)
    assert code == 2 and expected in err and err.count("\n") == 1


def test_missing_problem_file(capsys):
    code, _, err = run_cli(["solve", "nope.yaml"], capsys)
    assert code == 2 and "problem file 'nope.yaml' does not exist" in err


def _scalar():
    return st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-(10**6), 10**6),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=12),
        st.lists(st.integers(), max_size=3),
    )


PATHS = [
    ("name",),
    ("robot",),
    ("robot", "name"),
    ("robot", "gravity"),
    ("robot", "actuated"),
    ("robot", "joints"),
    ("task",),
    ("task", "kind"),
    ("task", "initial"),
    ("task", "initial", "q"),
    ("task", "final", "v"),
    ("objective",),
    ("horizon",),
    ("horizon", "T"),
    ("horizon", "min"),
    ("transcription", "intervals"),
    ("transcription", "degree"),
    ("initial_guess", "type"),
    ("solver", "name"),
    ("outputs", "sample_period"),
    ("unknown_key",),
    ("task", "final", "end_effector"),
]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(PATHS), value=_scalar())
def test_hypothesis_broken_files_never_crash(tmp_path, path, value):
    """Random fields set to random values: validation either accepts the file or raises
    ProblemError naming a field or the file; nothing else escapes."""
    data = json.loads(json.dumps(MINIMAL))
    node = data
    for key in path[:-1]:
        node = node.setdefault(key, {}) if isinstance(node, dict) else {}
        if not isinstance(node, dict):
            return
    node[path[-1]] = value
    p = tmp_path / "h.yaml"
    p.write_text(yaml.safe_dump(data))
    try:
        problem = Problem.from_yaml(p)
    except ProblemError as exc:
        message = str(exc)
        assert str(p) in message and ("field '" in message or "YAML" in message or "expected" in message)
        return
    # accepted by the schema: the robot and task checks must also fail cleanly, if at all
    from planner.tasks import build_ocp, load_robot

    try:
        build_ocp(problem, load_robot(problem))
    except ProblemError:
        pass


@settings(max_examples=40, deadline=None)
@given(text=st.text(max_size=80))
def test_hypothesis_garbage_text(text):
    try:
        Problem.from_text(text, "garbage.yaml")
    except ProblemError as exc:
        assert "garbage.yaml" in str(exc)


def test_cli_subprocess_prints_one_line_and_no_traceback(tmp_path):
    """The console script itself: exit code 2 and exactly one stderr line."""
    data = json.loads(json.dumps(MINIMAL))
    data["horizon"] = {"T": "free", "min": 3, "max": 1}
    path = write(tmp_path, data)
    exe = Path(sys.executable).with_name("planner")
    proc = subprocess.run(
        [str(exe), "solve", str(path), "--out", str(tmp_path / "out")], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "field 'horizon'" in proc.stderr
    assert not (tmp_path / "out").exists()


def _shipped(name: str) -> dict:
    return yaml.safe_load((Path(__file__).parents[1] / "problems" / f"{name}.yaml").read_text())


def _position_limit(d):
    d["robot"]["joints"]["joint1"] = {"position_limits": [-3.1415926, 3.1415926]}  # pi is 2.7e-8 outside


def _velocity_limit(d):
    d["robot"]["all_joints"]["velocity_limit"] = 2.0
    d["task"]["final"]["v"] = [0, 5]


def _not_an_equilibrium(d):
    d["task"]["final"]["q"] = [0.5, 0]


@pytest.mark.parametrize(
    "name, damage, expected",
    [
        (
            "spong_acrobot_min_time",
            _position_limit,
            "'task.initial.q.joint1': 3.141592654 rad is outside the position_limits of joint 'joint1' "
            "[-3.1415926, 3.1415926] rad",
        ),
        (
            "spong_acrobot_min_time",
            _velocity_limit,
            "'task.final.v.joint2': 5 rad/s is outside the velocity_limit of joint 'joint2' [-2, 2] rad/s",
        ),
        (
            "spong_acrobot_min_time",
            _not_an_equilibrium,
            "not an equilibrium: passive joint 'joint1' would need -11.75 N m to stay at rest",
        ),
        (
            "book_3_1_pendubot_swing_up",
            lambda d: d["task"]["final"].update(q=["pi/2", "-pi/2"]),
            "holding the final rest state needs 3.499 N m at joint 'joint1', above its effort limit 2 N m",
        ),
    ],
)
def test_what_no_solver_can_fix_is_refused_before_solving(tmp_path, capsys, name, damage, expected):
    """Boundary states outside the limits, and a final rest state that is no equilibrium or needs
    more than the effort limit to hold: exit 2 at validation (and at the start of a solve), one
    line naming the joint, the value and the limit. The shipped files pass the same checks
    (test_shipped_problems_validate)."""
    data = _shipped(name)
    damage(data)
    path = write(tmp_path, data)
    for command in (["validate", str(path)], ["solve", str(path), "--out", str(tmp_path / "out")]):
        code, _, err = run_cli(command, capsys)
        assert code == 2 and err.count("\n") == 1 and expected in err, err
    assert not (tmp_path / "out" / "trajectory.csv").exists()


# ---------------------------------------------------------------------------- URDF limits (issue 11)
EXPORTED_URDF = Path(__file__).parent / "urdf" / "exported_3link.urdf"


def _exported_problem(tmp_path: Path, **changes) -> Path:
    """A minimal swing-up on tests/urdf/exported_3link.urdf (undeclared world, continuous joint1,
    ±3.1415926 on joint2, ±2.5 rad and 6 rad/s on joint3, transmissions on joints 2 and 3)."""
    data = {
        "name": "exported",
        "robot": {"name": str(EXPORTED_URDF), "gravity": 9.81},
        "task": {"kind": "swing_up", "initial": {"q": ["pi", "pi", 0]}, "final": {"q": [0, 0, 0]}},
        "objective": {"time": 1.0, "effort": 1.0e-3},
    }
    for key, value in changes.items():
        data["robot" if key == "joints" else "task"][key] = value
    return write(tmp_path, data)


def _cli(*args: str) -> subprocess.CompletedProcess:
    """The installed ``planner`` command's result."""
    exe = Path(sys.executable).with_name("planner")
    return subprocess.run([str(exe), *args], capture_output=True, text=True)


class NLPBuilt(Exception):
    """Raised by the trap of the test below when anything builds an NLP solver."""


def test_a_boundary_state_outside_a_urdf_limit_exits_2_at_once(tmp_path, capsys, monkeypatch):
    """`planner validate` and `planner solve` on a boundary state outside the URDF's ±2.5 rad limit
    of joint3 (or its 6 rad/s): exit 2, one line naming the joint, the value and the limit, before
    any NLP is built ("at once": the bug this guards against ran a 4.5-minute solve first). Checked
    by behaviour, not by a CPU bound (which failed on busy machines): with the NLP solver's
    constructor replaced by one that raises, both commands still exit 2 with the limit's line; the
    trap is armed (the damaged case): `planner solve` on the valid file reaches it. The ±pi joint
    is no limit (q2 = pi is 2.7e-8 outside ±3.1415926) and the valid line says so; the problem
    file's `position_limits: none` lifts joint3's limit."""
    from planner.ocp import nlp

    def trap(*args, **kwargs):
        raise NLPBuilt("an NLP was built")

    monkeypatch.setattr(nlp.Solver, "__init__", trap)
    bad = _exported_problem(tmp_path, final={"q": [0, 0, 3.0]})
    for command in ("validate", "solve"):
        code, _, err = run_cli(
            [command, str(bad), "--out", str(tmp_path / "out")]
            if command == "solve"
            else [command, str(bad)],
            capsys,
        )
        assert code == 2 and err.count("\n") == 1, (command, err)
        assert "3 rad is outside the position_limits of joint 'joint3' [-2.5, 2.5] rad" in err, err
    with pytest.raises(NLPBuilt):
        main(["solve", str(_exported_problem(tmp_path)), "--out", str(tmp_path / "out")])
    monkeypatch.undo()
    bad = _exported_problem(tmp_path, final={"q": [0, 0, 3.0]})  # the same path: rewrite it
    proc = _cli("validate", str(bad))  # the installed command: one line, no traceback
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert (
        "field 'task.final.q.joint3': 3 rad is outside the position_limits of joint 'joint3' [-2.5, 2.5] rad"
        in proc.stderr
    ), proc.stderr
    proc = _cli("validate", str(_exported_problem(tmp_path, final={"q": [0, 0, 0], "v": [0, 0, 7]})))
    assert (
        proc.returncode == 2
        and "7 rad/s is outside the velocity_limit of joint 'joint3' [-6, 6] rad/s" in (proc.stderr)
    )
    proc = _cli("validate", str(_exported_problem(tmp_path)))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("\n") == 1
    assert "valid (exported: exported_3link" in proc.stdout
    assert "; joint2: URDF limits ±3.1415926 read as no position limit" in proc.stdout
    moving = {"q": [0, 0, 3.0], "v": [0, 0, 1.0]}  # not at rest: the holding-torque check is off
    proc = _cli("validate", str(_exported_problem(tmp_path, final=moving)))
    assert proc.returncode == 2 and "3 rad is outside the position_limits of joint 'joint3'" in proc.stderr
    lifted = _exported_problem(tmp_path, final=moving, joints={"joint3": {"position_limits": "none"}})
    proc = _cli("validate", str(lifted))
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize(
    "options, accepted",
    [
        ({"position_limits": "none"}, "none"),
        ({"position_limits": [-1, "2 deg"]}, (-1.0, math.radians(2))),
        ({"velocity_limit": float("inf")}, "none"),
        ({"effort_limit": "None"}, "none"),
        ({"position_limits": [2, 1]}, None),
        ({"velocity_limit": 0}, None),
        ({"position_limits": "unlimited"}, None),
    ],
)
def test_limit_options_take_none_and_inf(tmp_path, capsys, options, accepted):
    """robot.joints.<name>: 'none' (any case) and .inf are "no limit"; a wrong order, 0 or another
    word exits 2 naming the field."""
    data = json.loads(json.dumps(MINIMAL))
    data["robot"]["joints"] = {"joint2": options}
    code, _, err = run_cli(["validate", str(write(tmp_path, data))], capsys)
    if accepted is None:
        assert code == 2 and "robot.joints.joint2" in err and err.count("\n") == 1, err
    else:
        assert code == 0, err
        value = getattr(Problem.model_validate(data).robot.joints["joint2"], next(iter(options)))
        assert value == (pytest.approx(accepted, abs=1e-15) if isinstance(accepted, tuple) else accepted)


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_shipped_problems_keep_their_state_bounds(path):
    """Reading the URDFs' limits adds no bound to a shipped problem: the OCP's path bounds of
    x = [q; v] and its torque bounds are exactly those its problem file states (±inf elsewhere),
    the transcription's variable bounds of every state node equal them, and IPOPT sees no new
    finite bound. (A one-off comparison of lbx/ubx/lbg/ubg before and after found them identical.)"""
    from planner.ocp import make_transcription
    from planner.tasks import build_ocp, load_robot

    problem = Problem.from_yaml(path)
    robot = load_robot(problem)
    task = build_ocp(problem, robot)
    nq = robot.nq
    lower, upper = np.full(2 * nq, -np.inf), np.full(2 * nq, np.inf)
    for j, name in enumerate(robot.joint_names):
        limits = problem.robot.joint_option(name, "position_limits")
        if limits is not None:
            lower[j], upper[j] = limits
        speed = problem.robot.joint_option(name, "velocity_limit")
        if speed is not None:
            lower[nq + j], upper[nq + j] = -speed, speed
    assert np.array_equal(task.ocp.x_lower, lower) and np.array_equal(task.ocp.x_upper, upper)
    efforts = [problem.robot.joint_option(n, "effort_limit") or np.inf for n in robot.actuated]
    assert np.array_equal(task.u_bounds[1], efforts)
    disc = make_transcription("radau", 3).build(task.ocp, np.full(4, 0.25))
    X = disc.index["X"][:, 1:-1]
    assert np.array_equal(disc.lbw[X], np.tile(lower[:, None], (1, X.shape[1])))
    assert np.array_equal(disc.ubw[X], np.tile(upper[:, None], (1, X.shape[1])))
