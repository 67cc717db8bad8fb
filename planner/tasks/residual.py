"""The passive-joint torque residual of a trajectory polynomial, for mesh refinement."""

from __future__ import annotations

import casadi as ca

from ..robot import Robot


def passive_residual(robot: Robot, x: ca.SX, u: ca.SX) -> ca.Function:
    """r(x, x', u) = [RNEA(q, v, v') - B u - tau_passive(q, v)] of the passive joints [N m]."""
    nq, nu = robot.nq, robot.nu
    xd = ca.SX.sym("xdot", 2 * nq)
    q, v, a = x[:nq], x[nq:], xd[nq:]
    tau = ca.mtimes(ca.DM(robot.B), u[:nu]) + robot.passive_torque(q, v)
    r = robot.casadi.inverse_dynamics(q, v, a) - tau
    passive = r[robot.passive_v.tolist()] if len(robot.passive_v) else ca.SX(0, 1)
    return ca.Function("residual", [x, xd, u], [passive])
