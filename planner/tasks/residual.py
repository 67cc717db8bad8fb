"""The passive-joint torque residual of a trajectory polynomial, for mesh refinement."""

from __future__ import annotations

import casadi as ca

from ..robot import Robot
from .brakes import Brakes


def passive_residual(
    robot: Robot,
    x: ca.SX,
    u: ca.SX,
    brakes: Brakes | None = None,
    brake_torque: ca.Function | None = None,
) -> ca.Function:
    """r(x, x', u) = [RNEA(q, v, v') - B u - tau_passive(q, v) - S tau_brake(x, u)] of the passive
    joints [N m] (``brake_torque``: the brake torques of ``brakes`` from the state and controls)."""
    nq, nu = robot.nq, robot.nu
    xd = ca.SX.sym("xdot", 2 * nq)
    q, v, a = x[:nq], x[nq:], xd[nq:]
    tau = ca.mtimes(ca.DM(robot.B), u[:nu]) + robot.passive_torque(q, v)
    if brakes is not None:
        tau = tau + ca.mtimes(ca.DM(brakes.selection(robot.nv)), brake_torque(x, u))
    r = robot.casadi.inverse_dynamics(q, v, a) - tau
    passive = r[robot.passive_v.tolist()] if len(robot.passive_v) else ca.SX(0, 1)
    return ca.Function("residual", [x, xd, u], [passive])
