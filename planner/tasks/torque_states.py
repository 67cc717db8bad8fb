"""Torques as states: x_s = [q; v; u], controls w = u' [N m/s] (see
:mod:`planner.planning.smooth`, which plans with it)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import ProblemError
from ..ocp import OCP, Constraint
from .build import TaskOCP


def with_torque_states(task: TaskOCP, rate_weight: float) -> OCP:
    """The task's fixed-horizon OCP with the torques as states (see the module docstring).

    Raises:
        ProblemError: a free final time, a time cost or an energy objective (slack controls).
    """
    ocp = task.ocp
    if ocp.T is None or ocp.weights.get("time", 0.0) > 0:
        raise ProblemError("smooth ends: needs a fixed horizon (horizon.T) and no time cost")
    if ocp.nu != task.nu:
        raise ProblemError("smooth ends: the energy objective (slack controls) is not supported; use effort")
    if rate_weight < 0:
        raise ProblemError(f"smooth ends: the torque-rate weight must be >= 0 [s^2], got {rate_weight}")
    nx, nu = ocp.nx, task.nu
    X, W, Xd = ca.SX.sym("x", nx + nu), ca.SX.sym("w", nu), ca.SX.sym("xdot", nx + nu)
    x, u = X[:nx], X[nx:]

    def lifted(c: Constraint) -> Constraint:
        return Constraint(ca.Function(c.name or "boundary", [X], [c.function(x)]), c.lower, c.upper, c.name)

    zeros = np.zeros(nu)
    return OCP(
        dynamics=ca.Function("f", [X, W], [ca.vertcat(ocp.dynamics(x, u), W)], ["x", "u"], ["xdot"]),
        x_lower=np.r_[ocp.x_lower, ocp.u_lower],
        x_upper=np.r_[ocp.x_upper, ocp.u_upper],
        u_lower=np.full(nu, -np.inf),
        u_upper=np.full(nu, np.inf),
        x0_lower=np.r_[ocp.x0_lower, zeros],
        x0_upper=np.r_[ocp.x0_upper, zeros],
        xT_lower=np.r_[ocp.xT_lower, zeros],
        xT_upper=np.r_[ocp.xT_upper, zeros],
        running_costs={
            "effort": ca.Function("effort", [X, W], [ca.sumsqr(u)]),
            "rate": ca.Function("rate", [X, W], [ca.sumsqr(W)]),
        },
        weights={"effort": ocp.weights.get("effort", 1.0) or 1.0, "rate": float(rate_weight)},
        initial=[lifted(c) for c in ocp.initial],
        final=[lifted(c) for c in ocp.final],
        T=ocp.T,
        residual=ca.Function("residual", [X, Xd, W], [ocp.residual(x, Xd[:nx], u)])
        if ocp.residual is not None
        else None,
        state_names=[*ocp.state_names, *ocp.control_names[:nu]],
        control_names=[f"rate_{n}" for n in ocp.control_names[:nu]],
    )
