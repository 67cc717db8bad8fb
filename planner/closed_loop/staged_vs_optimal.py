"""Book chapter 4 side by side: the staged Lyapunov method and the optimal rest-to-rest plan
tracked with TVLQR, both run in closed loop on the numeric plant and scored alike.

Per method (one :class:`MethodRow`): the time after which the end point stays within
``tolerance`` (1 mm) of the target, the largest |u| of every active joint, the torque cost
integral of u^T u [N^2 m^2 s], and the final end-point error. Planar robots with a cyclic passive
joint have no linearly controllable equilibrium (book 2.2), so the TVLQR keeps its last gain and
the plan's final state after the plan ends instead of handing over to an LQR.

Both methods run with the same actuator saturation (``saturation``, by joint [N m]; the staged
method's own peak makes the comparison fair) and the same rates: controller 1 kHz (zero-order
hold), plant RK4 at ``plant_dt`` (default 0.25 ms, so that the integrator's drift of the conserved
momentum stays far below 1e-9).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..control import TVLQR
from ..control.staged import StagedLyapunov
from ..methods.motion_constraints import momentum_drift
from ..methods.target_angles import end_point
from ..metrics import settling_time
from ..robot import Robot
from ..sim import Perturbations, SimulationResult, simulate
from ..trajectory import Trajectory


@dataclass(frozen=True)
class MethodRow:
    method: str
    time_to_target: float | None
    """Time after which the end point stays within the tolerance of the target [s] (None: never)."""
    max_abs_u: dict[str, float]
    """Largest |u| per active joint [N m]."""
    effort: float
    """Integral of u^T u over the run [N^2 m^2 s]."""
    final_error: float
    """|end point - target| at the end of the run [m]."""
    momentum_drift: float
    """max |M_p v - M_p(q0) v0| along the run [kg m^2/s] (rest start: should stay ~0)."""

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def score_run(
    robot: Robot,
    method: str,
    result: SimulationResult,
    target: Sequence[float],
    *,
    frame: str = "tip",
    tolerance: float = 1e-3,
) -> MethodRow:
    """Score one closed-loop run against an end-point target (x, y) [m]."""
    nq = robot.nq
    q = result.x[:, :nq]
    points = np.array([end_point(robot, qk, frame) for qk in q])
    errors = np.linalg.norm(points - np.asarray(target, dtype=float), axis=1)
    u = result.applied
    effort = float(np.sum(np.sum(u[:-1] ** 2, axis=1) * np.diff(result.t))) if len(u) > 1 else 0.0
    return MethodRow(
        method=method,
        time_to_target=settling_time(result.t, errors, tolerance),
        max_abs_u={j: float(np.max(np.abs(u[:, i]))) for i, j in enumerate(robot.actuated)},
        effort=effort,
        final_error=float(errors[-1]),
        momentum_drift=momentum_drift(robot, q, result.x[:, nq:]),
    )


def run_staged(
    robot: Robot,
    stages: Sequence[Mapping[str, float]],
    target: Sequence[float],
    duration: float,
    *,
    K: float = 1.0,
    lam: float = 1.8,
    tolerance: float = 1e-3,
    frame: str = "tip",
    saturation: Mapping[str, float] | None = None,
    plant_dt: float = 2.5e-4,
) -> tuple[MethodRow, SimulationResult, StagedLyapunov]:
    """The book's staged controller from rest at q = 0 and its scores."""
    controller = StagedLyapunov(robot, stages, K=K, lam=lam, tolerance=tolerance)
    result = simulate(
        robot,
        controller,
        np.zeros(robot.nq + robot.nv),
        duration,
        plant_dt=plant_dt,
        control_dt=1e-3,
        perturbations=Perturbations(saturation=saturation),
    )
    return score_run(robot, "staged Lyapunov (book)", result, target, frame=frame), result, controller


def run_tvlqr(
    robot: Robot,
    trajectory: Trajectory,
    target: Sequence[float],
    duration: float,
    *,
    Q=None,
    R=None,
    frame: str = "tip",
    saturation: Mapping[str, float] | None = None,
    plant_dt: float = 2.5e-4,
    max_step: float | None = 1e-3,
) -> tuple[MethodRow, SimulationResult]:
    """An optimal plan tracked with TVLQR (no final LQR: see the module docstring; gains on the
    plan's grid refined to ``max_step`` [s]) and its scores."""
    controller = TVLQR(robot, trajectory, Q=Q, R=R, final_lqr=False, max_step=max_step)
    result = simulate(
        robot,
        controller,
        trajectory.state(trajectory.t0)[0],
        duration,
        plant_dt=plant_dt,
        control_dt=1e-3,
        perturbations=Perturbations(saturation=saturation),
    )
    return score_run(robot, "optimal plan + TVLQR", result, target, frame=frame), result


def comparison_table(rows: Sequence[MethodRow]) -> str:
    """A Markdown table of the rows, with the ratios of the last row to the first."""
    lines = [
        "| method | time to 1 mm [s] | max abs u [N m] | int u^2 [N^2 m^2 s] | final error [m] |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        t = f"{r.time_to_target:.3f}" if r.time_to_target is not None else "never"
        u = ", ".join(f"{v:.3f}" for v in r.max_abs_u.values())
        lines.append(f"| {r.method} | {t} | {u} | {r.effort:.4g} | {r.final_error:.2e} |")
    if len(rows) >= 2 and rows[0].time_to_target and rows[-1].time_to_target:
        a, b = rows[0], rows[-1]
        peak = max(b.max_abs_u[j] / a.max_abs_u[j] for j in a.max_abs_u)
        lines.append(
            f"| ratio (last / first) | {b.time_to_target / a.time_to_target:.3f} | {peak:.3f} (largest) | "
            f"{b.effort / a.effort:.3f} | |"
        )
    return "\n".join(lines)


__all__ = ["MethodRow", "comparison_table", "run_staged", "run_tvlqr", "score_run"]
