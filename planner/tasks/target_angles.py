"""Target angles of staged position control for planar PA^(n-1) manipulators (book 4.2-4.4).

In a stage where only the active joint j moves (the others frozen), the arm is a virtual
Acrobot and the passive angle follows its angle constraint: from m11 q1' + m1j qj' = 0,

    q1(end) = q1(start) - integral_{qj,start}^{qj,end} m1j(q) / m11(q) dqj,

integrated here with Gauss-Legendre quadrature (exact to ~1e-14 for these smooth periodic
integrands; for the planar Acrobot it equals the closed form of :mod:`planner.constraints`). Where
several active joints move at once (stage 1 of book 4.4) the end of q1 depends on the path; it is
obtained from the stage's own closed-loop motion (the active joints follow linear error dynamics
under the staged controller, so their path is known in closed form) by integrating the velocity
constraint q1' = -sum_j m1j qj' / m11.

The targets of a stage sequence are found by a global multistart of SciPy's ``least_squares``
(random starts in a box, like the book's PSO initialization), keeping the solution with the
smallest total joint travel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

from ..errors import RobotError
from ..robot import Robot

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(64)


def _ratio(robot: Robot, joint_index: int):
    """CasADi function q -> m1j(q) / m11(q), mapped over 64 quadrature nodes (cached)."""
    cache = robot.__dict__.setdefault("_stage_ratio_cache", {})
    if joint_index not in cache:
        q = ca.SX.sym("q", robot.nq)
        M = robot.casadi.mass_matrix(q)
        p = int(robot.passive_v[0])
        cache[joint_index] = ca.Function("ratio", [q], [M[p, joint_index] / M[p, p]]).map(len(_NODES))
    return cache[joint_index]


def stage_shift(robot: Robot, q: np.ndarray, joint: str, target: float) -> float:
    """Change of the passive angle q1 [rad] when only ``joint`` moves from q[joint] to ``target``."""
    j = robot.v_index(joint)
    start = float(q[j])
    travel = target - start
    if travel == 0:
        return 0.0
    pieces = max(1, int(math.ceil(abs(travel) / math.pi)))
    ratio = _ratio(robot, j)
    total = 0.0
    for k in range(pieces):
        a = start + travel * k / pieces
        b = start + travel * (k + 1) / pieces
        nodes = np.tile(np.asarray(q, dtype=float)[:, None], (1, len(_NODES)))
        nodes[j] = 0.5 * (a + b) + 0.5 * (b - a) * _NODES
        total += 0.5 * (b - a) * float(np.asarray(ratio(nodes)).ravel() @ _WEIGHTS)
    return -total


def sequential_final(robot: Robot, q0: np.ndarray, sequence: Sequence[tuple[str, float]]) -> np.ndarray:
    """Final configuration after moving the listed joints one at a time to their targets."""
    q = np.array(q0, dtype=float)
    p = int(robot.passive_v[0])
    for joint, target in sequence:
        q[p] += stage_shift(robot, q, joint, target)
        q[robot.v_index(joint)] = target
    return q


def simultaneous_final(robot: Robot, q0: np.ndarray, targets: dict[str, float], K: float = 1.0, lam: float = 1.8,
                       tolerance: float = 1e-3) -> tuple[np.ndarray, float]:
    """Final configuration of a stage moving several active joints at once under the staged
    controller's error dynamics q'' = -K (q - q*) - lam q' from rest, and its duration [s] (the
    time at which every moving joint is within ``tolerance`` of its target, angle and velocity)."""
    p = int(robot.passive_v[0])
    idx = [robot.v_index(j) for j in targets]
    start = np.array([q0[i] for i in idx])
    goal = np.array(list(targets.values()))
    A = np.array([[0.0, 1.0], [-K, -lam]])
    lam_eig, V = np.linalg.eig(A)

    def active(t):
        # x(t) = V exp(L t) V^-1 x0 for the error (e, e') of every joint, from rest
        z = (V @ np.diag(np.exp(lam_eig * t)) @ np.linalg.solve(V, np.array([1.0, 0.0]))).real
        return goal + (start - goal) * z[0], (start - goal) * z[1]

    def duration() -> float:
        t = 0.0
        while True:
            e, de = active(t)
            if np.all(np.abs(e - goal) <= tolerance) and np.all(np.abs(de) <= tolerance):
                return t
            t += 1e-3
            if t > 1e3:
                raise RobotError("staged motion does not settle")

    T = duration()
    data = robot.model.createData()

    def rhs(t, y):
        q = np.array(q0, dtype=float)
        qa, va = active(t)
        q[idx] = qa
        q[p] = y[0]
        M = pin.crba(robot.model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        return [-(M[p, idx] @ va) / M[p, p]]

    sol = solve_ivp(rhs, (0.0, T), [q0[p]], method="DOP853", rtol=1e-12, atol=1e-12)
    q = np.array(q0, dtype=float)
    q[idx] = active(T)[0]
    q[p] = sol.y[0, -1]
    return q, T


def end_point(robot: Robot, q: np.ndarray, frame: str = "tip") -> np.ndarray:
    """The frame's (x, y) [m] at configuration q."""
    p, _ = robot.frame_placement_numeric(q, frame)
    return p[:2]


@dataclass(frozen=True)
class StageTargets:
    """Targets of a sequence of single-joint stages and where they lead."""

    targets: dict[str, float]
    """Final angle of each active joint [rad]."""
    q_final: np.ndarray
    """Final configuration, passive angle from the constraint [rad]."""
    error: float
    """|end point - target| [m]."""
    travel: float
    """Total joint travel of the active joints [rad]."""
    solutions: int
    """Distinct solutions found by the multistart."""


def sequential_targets(
    robot: Robot,
    target: Sequence[float],
    order: Sequence[str],
    *,
    q0: np.ndarray | None = None,
    frame: str = "tip",
    starts: int = 200,
    box: float = 10.0,
    seed: int = 0,
) -> StageTargets:
    """Targets (one per joint of ``order``, moved in that order) putting the frame at ``target``
    (x, y) [m] at rest, consistent with the passive constraint of every stage."""
    q0 = np.zeros(robot.nq) if q0 is None else np.asarray(q0, dtype=float)
    goal = np.asarray(target, dtype=float)
    if len(order) != 2:
        raise RobotError("sequential_targets solves the 2 end-point equations for exactly 2 stage joints")

    def final(x):
        return sequential_final(robot, q0, list(zip(order, x)))

    def residual(x):
        return end_point(robot, final(x), frame) - goal

    rng = np.random.default_rng(seed)
    found: list[np.ndarray] = []
    for _ in range(starts):
        x0 = rng.uniform(-box, box, len(order))
        sol = least_squares(residual, x0, xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=200)
        if np.linalg.norm(sol.fun) < 1e-10 and not any(np.allclose(sol.x, f, atol=1e-6) for f in found):
            found.append(sol.x)
    if not found:
        raise RobotError(f"no stage targets reach {goal.tolist()} m")
    travel = [float(np.sum(np.abs(f - q0[[robot.v_index(j) for j in order]]))) for f in found]
    best = found[int(np.argmin(travel))]
    qf = final(best)
    return StageTargets(
        targets=dict(zip(order, map(float, best))),
        q_final=qf,
        error=float(np.linalg.norm(end_point(robot, qf, frame) - goal)),
        travel=float(min(travel)),
        solutions=len(found),
    )
