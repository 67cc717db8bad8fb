"""A dynamically consistent initial guess for robots with cyclic passive joints (book chapter 4).

For a planar PA^(n-1) (passive joints cyclic, no gravity, no passive springs) row p of the dynamics
is d/dt (M_p(q) v) = 0. Any motion of the active joints, with the passive joints integrated from the
conserved momentum

    v_p = M_pp(q)^-1 (M_p(q0) v0 - M_pa(q) v_a),

therefore satisfies the passive dynamics exactly, whatever its timing; only the torque bounds and
the end condition remain for the NLP to fix. This guess moves the active joints in stages (those
of a stage together, on a quintic minimum-jerk profile, the stages one after another, splitting the
horizon equally) to targets that are consistent with the passive constraint:

- a final configuration given by the task: its active angles, all in one stage (for the planar
  Acrobot the passive angle then ends exactly at the target: its constraint is holonomic);
- a final end-effector position: the targets of the book's sequential scheme (one active joint per
  stage, :func:`planner.methods.target_angles.sequential_targets`), which do reach the end point.

For other robots (gravity, springs) the passive rows are not conserved and the guess is only
kinematic: it still starts and ends at rest, at the targets.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from ..errors import ProblemError
from ..methods.target_angles import StageTargets, sequential_targets
from ..ocp.guess import Guess, from_trajectory
from ..robot import Robot
from ..trajectory import Trajectory
from .base import GuessRequest, Provided, robot_content


def _quintic(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk profile on s in [0, 1]: value, first and second derivative in s."""
    s = np.clip(s, 0.0, 1.0)
    return (
        10 * s**3 - 15 * s**4 + 6 * s**5,
        30 * s**2 - 60 * s**3 + 30 * s**4,
        60 * s - 180 * s**2 + 120 * s**3,
    )


# 81 lines: the staged active motion and the momentum integration of the passive joints, one
# sample loop.
def passive_path(
    robot: Robot,
    x0: np.ndarray,
    stages: Sequence[dict[str, float]],
    T: float,
    *,
    samples_per_stage: int = 400,
) -> Trajectory:
    """The trajectory that moves the active joints through ``stages`` (``{joint: target [rad]}``,
    one dict per stage, each lasting T / len(stages) [s]) with the passive joints following the
    conserved momentum; accelerations and torques from the numeric model (``pin.rnea``)."""
    if not stages:
        raise ProblemError("passive_path needs at least one stage")
    x0 = np.asarray(x0, dtype=float)
    nq = robot.nq
    p, a = robot.passive_v, robot.actuated_v
    if robot.nq != robot.nv:
        raise ProblemError(
            f"passive_path needs nq == nv; robot '{robot.name}' has nq = {robot.nq}, nv = {robot.nv}"
        )
    for stage in stages:
        for joint in stage:
            if joint not in robot.actuated:
                raise ProblemError(
                    f"passive_path stage joint '{joint}': not an actuated joint of '{robot.name}' {robot.actuated}"
                )
    h = T / len(stages)
    starts = [x0[:nq][a].copy()]
    for stage in stages:
        nxt = starts[-1].copy()
        for joint, target in stage.items():
            nxt[robot.actuated.index(joint)] = target
        starts.append(nxt)

    def active(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = int(min(max(t // h, 0), len(stages) - 1))
        s, ds, dds = _quintic(np.array((t - k * h) / h))
        d = starts[k + 1] - starts[k]
        return starts[k] + s * d, ds * d / h, dds * d / h**2

    model, data = robot.model, robot.model.createData()
    q0, v0 = x0[:nq], x0[nq:]
    momentum = robot.mass_matrix_numeric(q0)[p] @ v0

    def config(t: float, qp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        qa, va, _ = active(t)
        q = q0.copy()
        q[a], q[p] = qa, qp
        M = robot.mass_matrix_numeric(q)
        vp = np.linalg.solve(M[np.ix_(p, p)], momentum - M[np.ix_(p, a)] @ va)
        v = np.zeros(robot.nv)
        v[a], v[p] = va, vp
        return q, v, M

    sol = solve_ivp(
        lambda t, y: config(t, y)[1][p],
        (0.0, T),
        q0[p],
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        dense_output=True,
        max_step=h / 20,
    )
    t = np.linspace(0.0, T, samples_per_stage * len(stages) + 1)
    Q, V, A, U = [], [], [], []
    for tk in t:
        q, v, M = config(tk, sol.sol(tk))
        acc = np.zeros(robot.nv)
        acc[a] = active(tk)[2]
        # passive accelerations from the passive rows: M_pp a_p = tau_p - (M_pa a_a + h_p)
        rest = pin.rnea(model, data, q, v, acc) - robot.passive_torque_numeric(q, v)
        acc[p] = np.linalg.solve(M[np.ix_(p, p)], -rest[p])
        tau = pin.rnea(model, data, q, v, acc) - robot.passive_torque_numeric(q, v)
        Q.append(q)
        V.append(v)
        A.append(acc)
        U.append(tau[a])
    return Trajectory.of_robot(
        robot, t, np.array(Q), np.array(V), np.array(A), np.array(U), passive_torque=False
    )


def stage_targets(
    task, stages: list[list[str]] | None = None, *, starts: int = 60, seed: int = 0
) -> list[dict[str, float]]:
    """The targets of each stage (``{joint: angle [rad]}``): from the task's final configuration,
    or the sequential targets of an end-effector final position (``stages`` names the active
    joints of each stage)."""
    robot: Robot = task.robot
    x0 = task.x0_guess
    ee = getattr(task, "end_effector", None)
    if ee is None:
        qT = task.xT_guess[: robot.nq]
        groups = stages or [list(robot.actuated)]
        return [{j: float(qT[robot.v_index(j)]) for j in group} for group in groups]
    frame, target = ee
    groups = stages or [[j] for j in robot.actuated]
    if any(len(g) != 1 for g in groups) or len(groups) != 2:
        raise ProblemError(
            "initial_guess.passive_path: an end-effector target needs two stages of one active joint each "
            f"(the book's sequential scheme), got {groups}"
        )
    order = [g[0] for g in groups]
    key = (robot_content(robot), np.asarray(target, float).tobytes(), frame, tuple(order))
    key += (np.asarray(x0[: robot.nq], float).tobytes(), starts, seed)
    if key not in _TARGETS:
        if len(_TARGETS) >= _KEPT:
            _TARGETS.pop(next(iter(_TARGETS)))
        _TARGETS[key] = sequential_targets(
            robot, target, order, q0=x0[: robot.nq], frame=frame, starts=starts, seed=seed
        )
    found = _TARGETS[key]
    return [{g[0]: found.targets[g[0]]} for g in groups]


_TARGETS: dict[tuple, StageTargets] = {}
"""The sequential targets this process found, by their inputs (the robot's content, the end
point, the frame, the stage order, the start, the multistart's size and seed), at most
:data:`_KEPT`: a multistart of SciPy's least squares (about 1.7 s of CPU per stage order on book
4.4) that does not depend on the horizon, the transcription or a rounding-level perturbation of
the guesses, so a study of one problem (its fragility seeds, other meshes and horizons) runs
it once."""
_KEPT = 8


def guess_of_plan(task, plan: list[dict[str, float]], T: float) -> Guess:
    """The passive-path guess through the stage targets ``plan`` over a horizon T [s]."""
    trajectory = passive_path(task.robot, task.x0_guess, plan, T)
    guess = from_trajectory(trajectory, task.ocp.nu, "passive path")
    guess.info = {"stages": plan, "order": " then ".join("+".join(stage) for stage in plan)}
    return guess


def passive_path_guess(
    task, stages: list[list[str]] | None = None, *, starts: int = 60, seed: int = 0
) -> Guess:
    """The passive-path guess of a task (:class:`planner.tasks.TaskOCP`) over its horizon guess
    (:func:`stage_targets`, then :func:`guess_of_plan`)."""
    plan = stage_targets(task, stages, starts=starts, seed=seed)
    return guess_of_plan(task, plan, task.ocp.T or task.ocp.T_guess)


def stage_orders(task, stages: list[list[str]] | None, orders: str) -> list[list[list[str]] | None]:
    """The stage lists to try: the given (or default) one, and with ``orders="all"`` every
    permutation of its stages."""
    robot: Robot = task.robot
    if stages is None:
        groups = [list(robot.actuated)] if task.end_effector is None else [[j] for j in robot.actuated]
    else:
        groups = [list(g) for g in stages]
    if orders == "given" or len(groups) == 1:
        return [stages]
    return [stages] + [list(p) for p in itertools.permutations(groups) if list(p) != groups]


def provide(request: GuessRequest) -> Provided:
    """The passive-path guesses: every stage order (``orders``) at every horizon factor
    (``horizon_factors`` of the horizon guess, free final time), for the pipeline to screen."""
    spec = request.problem.initial_guess.passive_path
    task = request.task
    request.log("passive path: active joints in stages, passive joints from the conserved momentum ...")
    factors = spec.horizon_factors if task.ocp.T is None else [1.0]
    plans = [
        stage_targets(task, s, starts=spec.starts, seed=spec.seed)
        for s in stage_orders(task, spec.stages, spec.orders)
    ]
    guesses = []
    for factor in factors:  # interleaved: every order at one horizon before the next horizon
        for plan in plans:
            T = (task.ocp.T or task.ocp.T_guess) * factor
            guess = guess_of_plan(task, plan, T)
            guess.label = f"passive path ({guess.info['order']}, T = {T:.3g} s)"
            guesses.append(guess)
    return Provided(guesses, screen=len(guesses) > 1)


__all__ = ["passive_path", "passive_path_guess"]
