"""Target angles of staged position control for planar PA^(n-1) manipulators (book 4.2-4.4).

In a stage where only the active joint j moves (the others frozen), the arm is a virtual
Acrobot and the passive angle follows its angle constraint: from m11 q1' + m1j qj' = 0,

    q1(end) = q1(start) - integral_{qj,start}^{qj,end} m1j(q) / m11(q) dqj,

integrated here with Gauss-Legendre quadrature (exact to ~1e-14 for these smooth periodic
integrands; for the planar Acrobot it equals the closed form of :mod:`planner.constraints`). Where
several active joints move at once (stage 1 of book 4.4) the end of q1 depends on the path; it is
obtained from the stage's own closed-loop motion (the active joints follow linear error dynamics
under the staged controller, so their path is known in closed form) by a quadrature of the
velocity constraint q1' = -sum_j m1j qj' / m11 along it (q1 does not appear in M).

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
from scipy.optimize import least_squares, minimize

from ..codegen import EXACT_FLAGS, compile_function, nlp_codegen_enabled
from ..errors import PlanningError, RobotError
from ..robot import Robot

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(64)


def stage_shift(robot: Robot, q: np.ndarray, joint: str, target: float) -> float:
    """Change of the passive angle q1 [rad] when only ``joint`` moves from q[joint] to ``target``."""
    j = robot.v_index(joint)
    start = float(q[j])
    travel = target - start
    if travel == 0:
        return 0.0
    pieces = max(1, int(math.ceil(abs(travel) / math.pi)))
    n = len(_NODES)
    nodes = np.tile(np.asarray(q, dtype=float)[:, None], (1, pieces * n))
    ends = [(start + travel * k / pieces, start + travel * (k + 1) / pieces) for k in range(pieces)]
    for k, (a, b) in enumerate(ends):
        nodes[j, k * n : (k + 1) * n] = 0.5 * (a + b) + 0.5 * (b - a) * _NODES
    ratio = np.asarray(_passive_row(robot, pieces * n)(nodes))[j]  # m1j / m11 at every node, one call
    total = 0.0
    for k, (a, b) in enumerate(ends):  # the pieces summed in order, each as a 64-node dot product
        total += 0.5 * (b - a) * float(np.ascontiguousarray(ratio[k * n : (k + 1) * n]) @ _WEIGHTS)
    return -total


def sequential_final(robot: Robot, q0: np.ndarray, sequence: Sequence[tuple[str, float]]) -> np.ndarray:
    """Final configuration after moving the listed joints one at a time to their targets."""
    q = np.array(q0, dtype=float)
    p = int(robot.passive_v[0])
    for joint, target in sequence:
        q[p] += stage_shift(robot, q, joint, target)
        q[robot.v_index(joint)] = target
    return q


def simultaneous_final(
    robot: Robot,
    q0: np.ndarray,
    targets: dict[str, float],
    K: float = 1.0,
    lam: float = 1.8,
    tolerance: float = 1e-3,
    converged: bool = False,
) -> tuple[np.ndarray, float]:
    """Final configuration of a stage moving several active joints at once under the staged
    controller's error dynamics q'' = -K (q - q*) - lam q' from rest, and its duration [s] (the
    time at which every moving joint is within ``tolerance`` of its target, angle and velocity).
    With ``converged`` the configuration is the stage's limit (joints at their targets, q1
    integrated until the joints are within 1e-10): a smooth function of the targets, for solvers."""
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

    def duration(tolerance: float) -> float:
        # the first 1 ms sample at which every joint is within tolerance (the controller's test)
        z0 = np.linalg.solve(V, np.array([1.0, 0.0]))
        for chunk in range(100):
            t = 1e-3 * np.arange(chunk * 10000, (chunk + 1) * 10000)
            z = (V @ (np.exp(np.outer(lam_eig, t)) * z0[:, None])).real
            e = np.abs(np.outer(start - goal, z[0]))
            de = np.abs(np.outer(start - goal, z[1]))
            ok = np.all(e <= tolerance, axis=0) & np.all(de <= tolerance, axis=0)
            if ok.any():
                return float(t[np.argmax(ok)])
        raise PlanningError("staged motion does not settle within 1000 s")

    T = duration(tolerance)
    T_end = duration(1e-10) if converged else T
    # q1 is cyclic (absent from M): q1(T) - q1(0) = -int_0^T M_pa(q_a(t)) v_a(t) / M_pp dt is a
    # quadrature over the known active motion (Gauss-Legendre, 32 nodes per 0.5 s piece)
    pieces = max(1, int(math.ceil(T_end / 0.5)))
    nodes, weights = np.polynomial.legendre.leggauss(32)
    edges = np.linspace(0.0, T_end, pieces + 1)
    half = 0.5 * np.diff(edges)
    t = (0.5 * (edges[:-1] + edges[1:])[:, None] + half[:, None] * nodes[None, :]).ravel()
    w = (half[:, None] * weights[None, :]).ravel()
    z0 = np.linalg.solve(V, np.array([1.0, 0.0]))
    z = (V @ (np.exp(np.outer(lam_eig, t)) * z0[:, None])).real
    Q = np.tile(np.asarray(q0, dtype=float)[:, None], (1, len(t)))
    Q[idx] = goal[:, None] + np.outer(start - goal, z[0])
    Va = np.outer(start - goal, z[1])
    rows = np.asarray(_passive_row(robot, len(t))(Q))  # M_p(q) / M_pp at every node (nv x nodes)
    rate = -np.sum(rows[idx] * Va, axis=0)
    q = np.array(q0, dtype=float)
    q[idx] = goal if converged else active(T)[0]
    q[p] = q0[p] + float(rate @ w)
    return q, T


def _passive_row(robot: Robot, n: int):
    """CasADi function q -> M_p(q) / M_pp(q) (the passive row of M), mapped over n columns (cached;
    the column compiled as C where a compiler works, ``PLANNER_CODEGEN`` not 0: the multistarts of
    :func:`sequential_targets` evaluate it some 10^5 times)."""
    cache = robot.__dict__.setdefault("_passive_row_cache", {})
    if n not in cache:
        if None not in cache:  # one column, compiled once (EXACT_FLAGS: the VM's rounding, bit for bit)
            q = ca.SX.sym("q", robot.nq)
            M = robot.casadi.mass_matrix(q)
            p = int(robot.passive_v[0])
            row = ca.Function("passive_row", [q], [M[p, :].T / M[p, p]])
            cache[None] = compile_function(row, EXACT_FLAGS) if nlp_codegen_enabled() else row
        cache[n] = cache[None].map(n)
    return cache[n]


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
        raise PlanningError(f"no stage targets reach {goal.tolist()} m")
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


@dataclass(frozen=True)
class TwoStageTargets:
    """Targets of the book's two-stage scheme for a planar PA^(n-1), n > 3 (section 4.4)."""

    stage1: dict[str, float]
    """Targets of the joints moved together in stage 1 [rad]."""
    virtual: tuple[str, float]
    """The virtual Acrobot's active joint (held in stage 1) and its stage-2 target [rad]."""
    q_mid: np.ndarray
    """Configuration at the end of stage 1; its passive angle is the book's q1mid [rad]."""
    q_final: np.ndarray
    """Final configuration [rad]."""
    stage1_duration: float
    """Time at which stage 1 meets the switching test [s]."""
    error: float
    """|end point - target| [m]."""
    travel: float
    """Total joint travel of the active joints [rad]."""
    solutions: int
    """Distinct solutions found by the multistart."""


def two_stage_final(
    robot: Robot,
    q0: np.ndarray,
    stage1: dict[str, float],
    virtual: tuple[str, float],
    *,
    K: float = 1.0,
    lam: float = 1.8,
    tolerance: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray, float]:
    """(q_mid, q_final, stage-1 duration [s]) of the two-stage scheme: stage 1 drives the
    ``stage1`` joints together under the staged controller (q1mid from that motion), stage 2
    moves only the virtual Acrobot's joint. q_mid is stage 1's limit (its joints at their
    targets); the duration is the controller's switching test with ``tolerance``."""
    q_mid, T1 = simultaneous_final(robot, q0, stage1, K, lam, tolerance, converged=True)
    return q_mid, sequential_final(robot, q_mid, [virtual]), T1


# Longer than 80 lines: the book's 4.4 scheme (stage-1 simulation, then the virtual joint's
# root finding) with its argument checks, kept together as the text states it.
def two_stage_targets(
    robot: Robot,
    target: Sequence[float],
    stage1_joints: Sequence[str],
    virtual_joint: str,
    *,
    q0: np.ndarray | None = None,
    frame: str = "tip",
    K: float = 1.0,
    lam: float = 1.8,
    tolerance: float = 1e-3,
    starts: int = 24,
    box: float = math.pi,
    seed: int = 0,
) -> TwoStageTargets:
    """Stage-1 targets and the virtual joint's target that put the frame at ``target`` (x, y)
    [m] at rest (book 4.4). n - 1 unknowns for 2 equations: a multistart of SciPy's
    ``least_squares`` finds points of the solution set, SLSQP slides each along the set to the
    least squared travel, and the one of least joint travel wins (the book's GA-PSO is not in the
    file; this is the planner's global strategy). The held joint
    stays at its initial angle in stage 1 (the book's q_u0 = q_u(0))."""
    q0 = np.zeros(robot.nq) if q0 is None else np.asarray(q0, dtype=float)
    goal = np.asarray(target, dtype=float)
    names = list(stage1_joints) + [virtual_joint]
    if virtual_joint in stage1_joints or len(set(names)) != len(names):
        raise RobotError(
            f"two-stage scheme: the virtual joint '{virtual_joint}' must not be one of the stage-1 joints {list(stage1_joints)}"
        )
    for joint in names:
        if joint not in robot.actuated:
            raise RobotError(
                f"two-stage scheme: '{joint}' is not an actuated joint of '{robot.name}' {robot.actuated}"
            )
    idx = [robot.v_index(j) for j in names]

    def final(x):
        return two_stage_final(
            robot,
            q0,
            dict(zip(stage1_joints, x[:-1])),
            (virtual_joint, x[-1]),
            K=K,
            lam=lam,
            tolerance=tolerance,
        )

    radius = float(np.linalg.norm(goal))
    direction = goal / radius

    def residual(x):
        # radius and direction separately (the direction as a unit vector: no wrap of angles)
        p = end_point(robot, final(x)[1], frame)
        n = float(np.linalg.norm(p))
        return np.r_[n - radius, radius * (p / n - direction)]

    rng = np.random.default_rng(seed)
    found: list[np.ndarray] = []
    for _ in range(starts):
        x0 = q0[idx] + rng.uniform(-box, box, len(names))
        sol = least_squares(residual, x0, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=60, diff_step=1e-7)
        if np.linalg.norm(sol.fun) < 1e-8:
            # slide along the solution set to the least (squared) travel
            polished = minimize(
                lambda x: float(np.sum((x - q0[idx]) ** 2)),
                sol.x,
                jac=lambda x: 2 * (x - q0[idx]),
                method="SLSQP",
                constraints={"type": "eq", "fun": residual},
                options={"ftol": 1e-12, "maxiter": 100},
            )
            x = polished.x if polished.success and np.linalg.norm(residual(polished.x)) < 1e-8 else sol.x
            if not any(np.allclose(x, f, atol=1e-5) for f in found):
                found.append(x)
    if not found:
        raise PlanningError(f"no two-stage targets reach {goal.tolist()} m")
    travel = [float(np.sum(np.abs(f - q0[idx]))) for f in found]
    best = found[int(np.argmin(travel))]
    q_mid, q_final, T1 = final(best)
    return TwoStageTargets(
        stage1=dict(zip(stage1_joints, map(float, best[:-1]))),
        virtual=(virtual_joint, float(best[-1])),
        q_mid=q_mid,
        q_final=q_final,
        stage1_duration=T1,
        error=float(np.linalg.norm(end_point(robot, q_final, frame) - goal)),
        travel=float(min(travel)),
        solutions=len(found),
    )
