"""The bridge's CasADi functions equal Pinocchio's numeric algorithms (issue: foundation).

Claim: for every built-in robot and example-robot-data's double pendulum, UR5 and Panda, each
bridge function equals the corresponding Pinocchio algorithm on 200 random states to 1e-9
relative (|sym - pin| <= 1e-9 max(1, |pin|)); the inertia-parametric twins agree with Pinocchio
on models whose inertias are the nominal ones or perturbed the same way.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from planner import robots
from planner.robots.check import random_states

ROBOTS = [
    *robots.BUILTIN,
    "example-robot-data:double_pendulum",
    "example-robot-data:ur5",
    "example-robot-data:panda",
]
N_STATES = 200
RTOL = 1e-9


def assert_close(symbolic, numeric, what: str) -> None:
    numeric = np.asarray(numeric, dtype=float)
    symbolic = np.asarray(symbolic, dtype=float).reshape(numeric.shape)
    scale = max(1.0, float(np.max(np.abs(numeric))))
    err = float(np.max(np.abs(symbolic - numeric))) / scale
    assert err <= RTOL, f"{what}: relative error {err:.2e} > {RTOL}"


def numeric_reference(model: pin.Model, q, v, tau, a) -> dict[str, np.ndarray]:
    """Pinocchio's numeric results for one state."""
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    pin.framesForwardKinematics(model, data, q)
    p = np.column_stack([data.oMf[i].translation for i in range(model.nframes)])
    R = np.hstack([data.oMf[i].rotation for i in range(model.nframes)])
    J = np.hstack(  # reshaped: for nv = 1 Pinocchio's Python binding returns the 6 x 1 Jacobian flat
        [
            np.reshape(pin.computeFrameJacobian(model, data, q, i, pin.LOCAL_WORLD_ALIGNED), (6, model.nv))
            for i in range(model.nframes)
        ]
    )
    return {
        "forward_dynamics": pin.aba(model, data, q, v, tau).copy(),
        "inverse_dynamics": pin.rnea(model, data, q, v, a).copy(),
        "mass_matrix": M,
        "nonlinear_effects": pin.nonLinearEffects(model, data, q, v).copy(),
        "gravity": pin.computeGeneralizedGravity(model, data, q).copy(),
        "kinetic_energy": pin.computeKineticEnergy(model, data, q, v),
        "potential_energy": pin.computePotentialEnergy(model, data, q),
        "com": pin.centerOfMass(model, data, q).copy(),
        "frame_placement": (p, R),
        "frame_jacobian": J,
    }


def symbolic_results(functions, q, v, tau, a, theta=None) -> dict:
    extra = () if theta is None else (theta,)
    return {
        "forward_dynamics": functions.forward_dynamics(q, v, tau, *extra),
        "inverse_dynamics": functions.inverse_dynamics(q, v, a, *extra),
        "mass_matrix": functions.mass_matrix(q, *extra),
        "nonlinear_effects": functions.nonlinear_effects(q, v, *extra),
        "gravity": functions.gravity(q, *extra),
        "kinetic_energy": functions.kinetic_energy(q, v, *extra),
        "potential_energy": functions.potential_energy(q, *extra),
        "com": functions.com(q, *extra),
        "frame_placement": functions.frame_placement(q, *extra),
        "frame_jacobian": functions.frame_jacobian(q, *extra),
    }


def compare(model, functions, n, seed, robot, theta=None) -> None:
    Q, V, T = random_states(robot, n, seed)
    A = np.random.default_rng(seed + 1).uniform(-3, 3, V.shape)
    for k in range(n):
        q, v, tau, a = Q[:, k], V[:, k], T[:, k], A[:, k]
        ref = numeric_reference(model, q, v, tau, a)
        sym = symbolic_results(functions, q, v, tau, a, theta)
        for name, value in ref.items():
            if name == "frame_placement":
                assert_close(sym[name][0], value[0], f"{robot.name} {name} p, state {k}")
                assert_close(sym[name][1], value[1], f"{robot.name} {name} R, state {k}")
            else:
                assert_close(sym[name], value, f"{robot.name} {name}, state {k}")


@pytest.mark.parametrize("name", ROBOTS)
def test_every_bridge_function_equals_pinocchio(name):
    robot = robots.load(name)
    compare(robot.model, robot.casadi, N_STATES, seed=0, robot=robot)


@pytest.mark.parametrize("name", ROBOTS)
def test_parametric_functions_with_nominal_theta_equal_pinocchio(name):
    robot = robots.load(name)
    compare(robot.model, robot.casadi.parametric, 50, seed=3, robot=robot, theta=robot.theta)


def perturbed_model(model: pin.Model, rng: np.random.Generator) -> tuple[pin.Model, np.ndarray]:
    """A copy of model with every body's mass, COM and rotational inertia perturbed
    (physically consistent), and the stacked dynamic parameters of the copy."""
    model = model.copy()
    thetas = []
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        scaled = pin.Inertia(
            inertia.mass * rng.uniform(0.8, 1.2),
            inertia.lever + rng.uniform(-0.02, 0.02, 3),
            inertia.inertia * rng.uniform(0.8, 1.2),
        )
        model.inertias[i] = scaled
        thetas.append(scaled.toDynamicParameters())
    return model, np.concatenate(thetas)


@pytest.mark.parametrize("name", ROBOTS)
def test_parametric_functions_follow_perturbed_inertias(name):
    robot = robots.load(name)
    model, theta = perturbed_model(robot.model, np.random.default_rng(7))
    assert not np.allclose(theta, robot.theta)
    compare(model, robot.casadi.parametric, 50, seed=5, robot=robot, theta=theta)


def test_armature_and_locked_joints_reach_the_symbolic_model():
    """Armature is in M and ABA on both paths; a locked robot's functions equal Pinocchio's
    reduced model (buildReducedModel)."""
    robot = robots.load("planar_paa", armature={"joint2": 0.01, "joint3": 0.02})
    compare(robot.model, robot.casadi, 20, seed=11, robot=robot)
    braked = robot.locked(["joint3"], at=[0.7])
    assert braked.joint_names == ["joint1", "joint2"]
    assert braked.actuated == ["joint2"]
    compare(braked.model, braked.casadi, 20, seed=12, robot=braked)


def test_cached_load_does_not_call_the_extension(tmp_path, monkeypatch):
    """The second load of the same robot reads the on-disk cache (keyed by URDF and options)."""
    from planner import _bridge

    monkeypatch.setenv("PLANNER_CACHE_DIR", str(tmp_path))
    robot = robots.load("spong_acrobot")
    first = _bridge.generate(robot.urdf_xml, gravity=robot.gravity, armature=robot.armature)
    assert len(list(tmp_path.glob("*.json"))) == 1

    class Exploding:
        pinocchio_version = pin.__version__
        __file__ = _bridge._extension().__file__

        def generate(self, *args):
            raise AssertionError("the cache was not used")

    monkeypatch.setattr(_bridge, "_extension", lambda: Exploding())
    again = _bridge.generate(robot.urdf_xml, gravity=robot.gravity, armature=robot.armature)
    assert again == first
    with pytest.raises(AssertionError, match="cache was not used"):
        _bridge.generate(robot.urdf_xml, gravity=[0, 0, -1.0], armature=robot.armature)


def test_invalid_urdf_reaching_the_extension_raises_robot_error():
    """Even past the Python-side checks, the extension reports a clear error, not an abort."""
    from planner import _bridge
    from planner.errors import RobotError

    with pytest.raises(RobotError, match="URDF"):
        _bridge.generate(
            "<robot name='x'><joint name='j' type='revolute'/></robot>", gravity=[0, 0, -9.81], armature=[]
        )
    robot = robots.load("spong_acrobot")
    with pytest.raises(RobotError, match="armature"):
        _bridge.generate(robot.urdf_xml, gravity=[0, 0, -9.81], armature=[0.0])
    with pytest.raises(RobotError, match="unknown joint to lock: nope"):
        _bridge.generate(
            robot.urdf_xml, gravity=[0, 0, -9.81], armature=[0.0], locked_joints=["nope"], reference_q=[0, 0]
        )


def _every_joint_type_urdf(base: str) -> str:
    """A chain on a `base` root joint (floating or planar) with every other joint type a URDF has,
    on aligned and unaligned axes: continuous, prismatic, revolute (-z, x) and a fixed joint."""

    def link(name: str, mass: float) -> str:
        return (
            f'<link name="{name}"><inertial><origin xyz="0.02 -0.01 -0.2" rpy="0.1 0.2 0.3"/>'
            f'<mass value="{mass}"/><inertia ixx="0.011" ixy="0.001" ixz="0" iyy="0.021" iyz="0.002" '
            'izz="0.031"/></inertial></link>'
        )

    def joint(name, kind, parent, child, axis, xyz="0 0 -0.3"):
        limit = (
            '<limit lower="-1" upper="1" effort="5" velocity="3"/>'
            if kind in ("revolute", "prismatic")
            else ""
        )
        return (
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="0.1 0 0.2"/><axis xyz="{axis}"/>{limit}</joint>'
        )

    links = "".join(
        link(n, m)
        for n, m in [("base", 2.0), ("l1", 1.0), ("l2", 0.8), ("l3", 0.6), ("l4", 0.5), ("tip", 0.1)]
    )
    joints = "".join(
        [
            f'<joint name="root" type="{base}"><parent link="world"/><child link="base"/></joint>',
            joint("j1", "continuous", "base", "l1", "0.6 0 0.8"),
            joint("j2", "prismatic", "l1", "l2", "0 1 1"),
            joint("j3", "revolute", "l2", "l3", "0 0 -1"),
            joint("j4", "revolute", "l3", "l4", "1 0 0"),
            joint("j5", "fixed", "l4", "tip", "1 0 0"),
        ]
    )
    return f'<robot name="every_joint_{base}"><link name="world"/>{links}{joints}</robot>'


@pytest.mark.parametrize("base", ["floating", "planar"])
def test_every_urdf_joint_type_reaches_the_symbolic_model(base):
    """The bridge instantiates Pinocchio's algorithms on casadi::SX for the joint types a URDF
    can yield only (src/bridge.hpp's collection: 14 of the 25 types of Pinocchio's default one, which
    more than halves the compile time of the four SX files). Claim: a robot with every URDF joint type
    (a floating or planar root joint, continuous, prismatic and revolute joints on aligned and
    unaligned axes, a fixed joint) gets every bridge function, equal to Pinocchio's numeric
    algorithms on 20 random states to 1e-9 relative; a model one body mass apart (the damaged
    reference) is rejected by the same comparison."""
    from planner import _bridge

    xml = _every_joint_type_urdf(base)
    model = pin.buildModelFromXML(xml)
    model.gravity.linear[:] = [0, 0, -9.81]
    assert model.nv == {"floating": 6, "planar": 3}[base] + 4
    out = _bridge.generate(xml, gravity=[0, 0, -9.81], armature=[0.0] * model.nv, use_cache=False)
    functions = _bridge.function_set(out)
    model.lowerPositionLimit[:] = np.maximum(model.lowerPositionLimit, -2.0)
    model.upperPositionLimit[:] = np.minimum(model.upperPositionLimit, 2.0)
    rng = np.random.default_rng(17)
    pin.seed(17)
    damaged = model.copy()
    damaged.inertias[3].mass *= 1.01
    for k in range(20):
        q = pin.randomConfiguration(model)
        v, tau, a = (rng.uniform(-2, 2, model.nv) for _ in range(3))
        sym = symbolic_results(functions, q, v, tau, a)
        for name, value in numeric_reference(model, q, v, tau, a).items():
            if name == "frame_placement":
                assert_close(sym[name][0], value[0], f"{base} {name} p, state {k}")
                assert_close(sym[name][1], value[1], f"{base} {name} R, state {k}")
            else:
                assert_close(sym[name], value, f"{base} {name}, state {k}")
        with pytest.raises(AssertionError, match="relative error"):
            assert_close(
                sym["forward_dynamics"],
                numeric_reference(damaged, q, v, tau, a)["forward_dynamics"],
                "damaged",
            )
