"""Brakes on passive joints (seed 003): a bounded, dissipative brake torque, and given modes.

A braked joint j receives the brake torque tau_j = tau_b + lambda, from two OCP controls per
brake after the robot's inputs: tau_b, a torque of its own (|tau_b| <= brake_torque), and the
hold h in [0, 1], which adds lambda, the torque that locks the joint (its acceleration zero), by
the fraction h. With h = 1 the arm moves exactly as the reduced model with the joint locked (a
held brake's torque follows the motion within an interval, which a piecewise-constant tau_b
cannot); with h = 0, tau_j = tau_b. Path constraints: |tau_j| <= brake_torque and
tau_j v_j <= 0 (a brake only resists motion, as a friction brake does).

Two ways to plan with brakes:

- **searched** (no ``task.modes``): h = 0 and the planner chooses tau_b; the optimum shows the
  modes: tau_b = 0 where the brake is off (the seed's mode P), tau_b != 0 on a moving joint where
  it slips and takes energy out. One single-phase OCP finds the modes, their number and their
  switching times; no sequence is enumerated. A hold is reached only where the lock torque is
  constant over an interval (tau_b is piecewise constant).
- **given** (``task.modes``: per braked joint, A or P in each phase): phases of free duration;
  in an A phase the joint is at rest at the phase's start and h = 1 holds it (tau_b = 0, the
  lock torque within the limit), in a P phase tau_b = h = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ProblemError
from ..ocp import Constraint
from ..ocp.problem import PhaseBounds
from ..problem import Problem
from ..robot import Robot

BETWEEN_POWER = 5e-7
"""Between collocation points a brake may put in power up to this fraction of the peak power (its
limit times its joint's largest speed, the largest over the brakes) before the mesh refinement
splits there: half of what the independent check accepts (``planner.checking.Tolerances``'
``brake_power``), so that its samples, 1 ms apart, hold too. A brake torque is constant over an
interval while the joint's velocity may cross zero inside it."""

MODE_TOLERANCE = 1e-3
"""|v| [rad/s] below which a braked joint counts as held (mode A) where its brake torque is
non-zero, and |tau_b| / brake_torque below which the brake counts as released (mode P)."""


@dataclass(frozen=True)
class Brakes:
    """The braked joints of a robot: names, brake torque limits [N m] and velocity indices."""

    joints: list[str]
    limits: np.ndarray
    v_index: np.ndarray

    @property
    def count(self) -> int:
        return len(self.joints)

    def selection(self, nv: int) -> np.ndarray:
        """S (nv x count): the generalized force of the brake torques is S tau_b."""
        S = np.zeros((nv, self.count))
        S[self.v_index, np.arange(self.count)] = 1.0
        return S


def brakes_of(problem: Problem, robot: Robot) -> Brakes | None:
    """The problem's brakes (``robot.joints.<j>.brake_torque``; ``all_joints.brake_torque`` brakes
    every passive joint), or None.

    Raises:
        ProblemError: a brake on an actuated joint (naming it and the passive joints).
    """
    joints, limits = [], []
    for name in robot.joint_names:
        spec = problem.robot.joints.get(name)
        value = spec.brake_torque if spec is not None else None
        if value is not None and name not in robot.passive:
            raise ProblemError(
                f"field 'robot.joints.{name}.brake_torque': joint '{name}' is actuated; brakes are for "
                f"passive joints {robot.passive}"
            )
        if value is None and name in robot.passive and problem.robot.all_joints is not None:
            value = problem.robot.all_joints.brake_torque
        if value is not None:
            joints.append(name)
            limits.append(float(value))
    if not joints:
        return None
    return Brakes(joints, np.array(limits), np.array([robot.v_index(j) for j in joints], dtype=int))


def _accelerations(robot: Robot, brakes: Brakes, x: ca.SX, u: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(ddq, brake torques tau_b + lambda) with u = [u_a (nu); tau_b (nb); h (nb); ...]
    (:meth:`planner.Robot.braked_accelerations`)."""
    nu, nb = robot.nu, brakes.count
    return robot.braked_accelerations(
        x, u[:nu], brakes.v_index.tolist(), u[nu : nu + nb], u[nu + nb : nu + 2 * nb]
    )


def braked_dynamics(robot: Robot, brakes: Brakes, x: ca.SX, u: ca.SX) -> ca.SX:
    """x' = [v; ddq] with the brake torques (see :func:`_accelerations`)."""
    return ca.vertcat(x[robot.nq :], _accelerations(robot, brakes, x, u)[0])


def brake_torque_function(robot: Robot, brakes: Brakes, x: ca.SX, u: ca.SX) -> ca.Function:
    """(x, u) -> the brake torques tau_b + lambda of the braked joints [N m]."""
    return ca.Function("brake_torque", [x, u], [_accelerations(robot, brakes, x, u)[1]])


def brake_constraints(
    robot: Robot, brakes: Brakes, x: ca.SX, u: ca.SX, relaxation: float = 0.0
) -> list[Constraint]:
    """|tau_j| / brake_torque <= 1 [-] and tau_j v_j / brake_torque <= ``relaxation`` [rad/s]
    (0: exact)."""
    torque = _accelerations(robot, brakes, x, u)[1] / ca.DM(brakes.limits)
    v = x[robot.nq :][brakes.v_index.tolist()]
    columns = robot.nq + brakes.v_index

    def between(x_samples: np.ndarray, _g: np.ndarray) -> np.ndarray:
        """BETWEEN_POWER x the peak power (each brake's limit times its joint's largest speed,
        the largest of them) [W], in the constraint's units (divided by each brake's limit)."""
        peak = float(np.max(brakes.limits * np.max(np.abs(x_samples[:, columns]), axis=0)))
        return np.maximum(BETWEEN_POWER * peak, 1e-12) / brakes.limits

    return [
        Constraint(ca.Function("brake_limit", [x, u], [torque]), -1.0, 1.0, "brake limit"),
        Constraint(
            ca.Function("brake_dissipation", [x, u], [torque * v]),
            -np.inf,
            float(relaxation),
            "brake",
            between,
        ),
    ]


def brake_modes(brake: np.ndarray, velocity: np.ndarray, limit: float) -> list[str]:
    """The mode of every interval of one braked joint from its brake torque (constant per
    interval) and its largest |velocity| on the interval: ``A`` held (brake torque on, joint at
    rest), ``P`` released (no brake torque), ``S`` slipping (brake torque on a moving joint)."""
    out = []
    for tau, speed in zip(np.abs(brake), np.abs(velocity), strict=True):
        if tau <= MODE_TOLERANCE * limit:
            out.append("P")
        elif speed <= MODE_TOLERANCE:
            out.append("A")
        else:
            out.append("S")
    return out


def mode_sequence(modes: list[str], durations: np.ndarray, shortest: float = 0.0) -> list[tuple[str, float]]:
    """Runs of equal modes as (mode, duration [s]), runs shorter than ``shortest`` [s] merged into
    the run before them."""
    runs: list[list] = []
    for mode, h in zip(modes, durations, strict=True):
        if runs and runs[-1][0] == mode:
            runs[-1][1] += float(h)
        else:
            runs.append([mode, float(h)])
    merged: list[list] = []
    for mode, h in runs:
        if merged and (h < shortest or merged[-1][0] == mode):
            merged[-1][1] += h
        else:
            merged.append([mode, h])
    return [(m, h) for m, h in merged]


def mode_phases(
    problem: Problem, robot: Robot, brakes: Brakes | None, nx: int, nu_ocp: int
) -> list[PhaseBounds]:
    """The phases of ``task.modes``: in a phase where a braked joint is ``A`` it is held (h = 1,
    tau_b = 0: the arm moves as the reduced model with the joint locked, its lock torque within
    the limit), at rest where the hold begins (the phase's start, unless the joint was held in the
    phase before: a second bound there would repeat the first); where it is ``P`` tau_b = h = 0.
    Empty without ``task.modes``.

    Raises:
        ProblemError: a mode sequence for an unknown joint or for a joint without a brake.
    """
    modes = problem.task.modes
    if not modes:
        return []
    braked = [] if brakes is None else brakes.joints
    for joint in modes:
        if joint not in robot.joint_names:
            raise ProblemError(f"field 'task.modes.{joint}': unknown joint; joints are {robot.joint_names}")
        if joint not in braked:
            raise ProblemError(
                f"field 'task.modes.{joint}': joint '{joint}' has no brake (give "
                f"robot.joints.{joint}.brake_torque [N m]); braked joints: {braked}"
            )
    count = len(next(iter(modes.values())))
    phases = []
    for k in range(count):
        x0_lower, x0_upper = np.full(nx, -np.inf), np.full(nx, np.inf)
        u_lower, u_upper = np.full(nu_ocp, -np.inf), np.full(nu_ocp, np.inf)
        held = []
        for i, joint in enumerate(brakes.joints):
            sequence = modes.get(joint, [None] * count)
            mode = sequence[k]
            tau_b, hold = robot.nu + i, robot.nu + brakes.count + i
            if mode == "A":  # at rest where it engages (not again where it stays held), then held
                v = robot.nq + int(brakes.v_index[i])
                if k == 0 or sequence[k - 1] != "A":
                    x0_lower[v] = x0_upper[v] = 0.0
                held.append(v)
                u_lower[[tau_b, hold]], u_upper[[tau_b, hold]] = (0.0, 1.0), (0.0, 1.0)
            elif mode == "P":
                u_lower[[tau_b, hold]] = u_upper[[tau_b, hold]] = 0.0
            else:  # searched within the phase
                u_lower[hold] = u_upper[hold] = 0.0
        label = ", ".join(f"{j} {m[k]}" for j, m in modes.items())
        phases.append(
            PhaseBounds(x0_lower, x0_upper, u_lower, u_upper, f"phase {k + 1} ({label})", np.array(held, int))
        )
    return phases
