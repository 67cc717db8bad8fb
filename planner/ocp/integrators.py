"""Integrators of x' = f(x, u) for the transcriptions and controllers, symbolic (CasADi SX or MX).

The one classical Runge-Kutta formula of the planner's CasADi code lives here: multiple shooting
(with its cost quadrature), the NMPC's shooting step and the TVLQR's discrete linearization all
call :func:`rk4`. (The numeric plant integrates with Pinocchio's ABA in ``planner.sim``.)
"""

from __future__ import annotations

import casadi as ca


def rk4(f: ca.Function, x, u, h, steps: int = 1):
    """x after h [s] of x' = f(x, u) with u held: ``steps`` classical RK4 steps of h / steps.

    ``x``, ``u`` and ``h`` may be symbolic (SX or MX) or numbers; the result has x's type.
    """
    dt = h / steps
    for _ in range(steps):
        k1 = f(x, u)
        k2 = f(x + dt / 2 * k1, u)
        k3 = f(x + dt / 2 * k2, u)
        k4 = f(x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def rk4_function(f: ca.Function, h: float, steps: int = 1) -> ca.Function:
    """SX function F(x, u) -> x after h [s] (:func:`rk4` with ``steps`` steps), sized by f."""
    x, u = ca.SX.sym("x", f.size1_in(0)), ca.SX.sym("u", f.size1_in(1))
    return ca.Function("rk4_step", [x, u], [rk4(f, x, u, h, steps)], ["x", "u"], ["x_next"])


__all__ = ["rk4", "rk4_function"]
