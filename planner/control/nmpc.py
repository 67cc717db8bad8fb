"""Nonlinear model predictive control: one parametric receding-horizon OCP, built once and solved
at every control sample from the measured state.

The OCP over N steps of length dt [s] (multiple shooting, RK4 with M sub-steps on
``robot.dynamics``)

    min   sum_{k<N} dt (|x_k - x_ref,k|_Q^2 + |u_k - u_ref,k|_R^2) + |x_N - x_ref,N|_P^2
    s.t.  x_0 = x(t)                                   (the measured state, a parameter)
          x_{k+1} = F(x_k, u_k)                        (k = 0 .. N-1)
          |u_k| <= u_max                               (``robot.effort_limit``)
          q_min <= q_k <= q_max, |v_k| <= v_max         (k >= 1, optional joint limits)

tracks the reference window x_ref,k = x_ref(t + k dt), u_ref,k = u_ref(t + (k + 1/2) dt) of a
:class:`~planner.trajectory.Trajectory` (its goal after its end), or holds a fixed goal state.
P, the terminal weight, is the Riccati solution of the continuous LQR (Q, R) at the goal
equilibrium: the cost-to-go of the infinite tail that the horizon cuts off (Q where the goal is
no equilibrium).

Variables are ordered stage by stage (x_0, u_0, x_1, ..., x_N) and constraints as
(gap_0, x_0 - x(t), gap_1, ..., gap_{N-1}), the block layout that fatrop and HPIPM detect.

Solvers: ``sqpmethod`` in real-time iteration (one Gauss-Newton SQP step per sample, the QP of
``qrqp``, ``osqp`` or ``hpipm``, no line search), or ``fatrop`` and ``ipopt`` solved to
convergence. Every solve is warm-started with the previous solution shifted by the elapsed
samples (primal and dual; the real-time iteration keeps only the constraint multipliers). The
first solve of a run (in ``reset``, untimed) starts from IPOPT for the real-time iteration, whose
full Gauss-Newton steps may diverge from a poor guess, then runs RTI steps until they stall (at
most ``warmup_iterations``; the plan is used either way).
With ``codegen=True`` the real-time iteration is generated as C as a whole (sqpmethod with
qrqp), or the NLP's functions are (the other solvers); the library is compiled once with the
system compiler, cached by a hash and loaded with ``casadi.external``. The generated real-time
iteration does not report its QP's status: its steps are accepted when finite, consistent with
the measured state and within the torque bounds.

The Gauss-Newton Hessian ignores the constraint curvature, which matters when the multipliers are
large: far from the goal with the LQR terminal weight (e.g. 0.3 rad off the Acrobot's upright with
Q = diag(100, 100, 10, 10)) the RTI loses the solution; ``hessian="exact"`` or a converging
solver then does better.

Failure policy: a solve that fails, raises, or takes longer than ``time_budget`` [s] is not
applied. The controller applies the last accepted plan, shifted, while it lasts, then the fallback
controller (feedforward plus TVLQR along the reference, or LQR at the goal), and logs it. The log
has one row per solve: solve time, iterations, status, whether and which fallback was applied.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ..codegen import compile_function, compile_library, compiler
from ..errors import InputError
from ..robot import Robot
from ..trajectory import Trajectory
from .base import Controller, ControllerLog, wrap_angles
from .feedforward import FeedforwardReplay, Zero
from .lqr import LQR, TVLQR, equilibrium_input, linearization, lqr_gain, nearest_equilibrium, parse_matrix

SOLVERS: tuple[str, ...] = ("sqpmethod", "fatrop", "ipopt")
QP_SOLVERS: tuple[str, ...] = ("qrqp", "osqp", "hpipm")
CODEGEN_FLAGS: tuple[str, ...] = ("-O3", "-march=native")
"""No ``-ffast-math``: the generated QP solver tests bounds for infinity."""


# ------------------------------------------------------------------------------ the OCP
@dataclass(frozen=True)
class ShootingLayout:
    """Where x_k, u_k sit in the decision vector w = (x_0, u_0, ..., x_{N-1}, u_{N-1}, x_N) and the
    multipliers in the constraint vector g = (gap_0, x_0 - x(t), gap_1, ..., gap_{N-1})."""

    nx: int
    nu: int
    N: int

    @property
    def nw(self) -> int:
        return self.N * (self.nx + self.nu) + self.nx

    @property
    def ng(self) -> int:
        return (self.N + 1) * self.nx

    @property
    def np(self) -> int:
        return self.nx + (self.N + 1) * self.nx + self.N * self.nu

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(X, U) with rows x_0 .. x_N and u_0 .. u_{N-1}."""
        nx, N = self.nx, self.N
        Z = w[: N * (nx + self.nu)].reshape(N, nx + self.nu)
        return np.vstack([Z[:, :nx], w[None, -nx:]]), Z[:, nx:]

    def join(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        return np.concatenate([np.hstack([X[:-1], U]).ravel(), X[-1]])

    def u_slice(self, k: int) -> slice:
        start = k * (self.nx + self.nu) + self.nx
        return slice(start, start + self.nu)

    def shift_multipliers(
        self, lam_x: np.ndarray, lam_g: np.ndarray, n: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Multipliers moved n stages earlier, the last stage repeated at the end (the multiplier
        of the initial-state constraint x_0 - x(t) is kept as it was)."""
        X, U = self.split(lam_x)
        X, U = _shift_rows(X, n), _shift_rows(U, n)
        gaps = np.vstack([lam_g[None, : self.nx], lam_g[2 * self.nx :].reshape(self.N - 1, self.nx)])
        gaps = _shift_rows(gaps, n)
        lam_g = np.concatenate([gaps[0], lam_g[self.nx : 2 * self.nx], gaps[1:].ravel()])
        return self.join(X, U), lam_g


def _check_discretization(what: str, horizon, dt, substeps) -> None:
    if isinstance(horizon, bool) or int(horizon) != horizon or horizon < 1:
        raise InputError(f"{what} horizon: expected a whole number of steps >= 1, got {horizon}")
    if int(substeps) != substeps or substeps < 1:
        raise InputError(f"{what} substeps: expected a whole number >= 1, got {substeps}")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"{what} dt: expected a finite step > 0 [s], got {dt}")


def _torque_bound(robot: Robot, u_max) -> np.ndarray:
    """|u| bound per actuated joint [N m]: u_max (scalar or one per joint) or the effort limits."""
    value = np.asarray(robot.effort_limit if u_max is None else u_max, dtype=float)
    if value.ndim > 1 or (value.ndim == 1 and value.shape != (robot.nu,)):
        raise InputError(
            f"NMPC u_max: expected a scalar or {robot.nu} values [N m] for {robot.actuated}, "
            f"got {value.tolist()}"
        )
    value = np.broadcast_to(value, (robot.nu,)).copy()
    if np.any(np.isnan(value)) or np.any(value <= 0):
        raise InputError(f"NMPC u_max: expected bounds > 0 [N m] for {robot.actuated}, got {value.tolist()}")
    return value


def _shift_rows(A: np.ndarray, n: int) -> np.ndarray:
    if n <= 0:
        return A.copy()
    return np.vstack([A[n:], np.repeat(A[-1:], min(n, len(A)), axis=0)])[: len(A)]


def rk4_step(robot: Robot, dt: float, substeps: int = 1) -> ca.Function:
    """F(x, u) -> x after dt [s]: ``substeps`` RK4 steps of ``robot.dynamics`` with u held (SX)."""
    x, u = ca.SX.sym("x", robot.nx), ca.SX.sym("u", robot.nu)
    f, h, xk = robot.dynamics, dt / substeps, x
    for _ in range(substeps):
        k1 = f(xk, u)
        k2 = f(xk + h / 2 * k1, u)
        k3 = f(xk + h / 2 * k2, u)
        k4 = f(xk + h * k3, u)
        xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("rk4_step", [x, u], [xk], ["x", "u"], ["x_next"])


def shooting_nlp(
    layout: ShootingLayout, F: ca.Function, Q: np.ndarray, R: np.ndarray, P: np.ndarray, dt: float
):
    """The parametric NLP {x: w, p: (x(t), X_ref, U_ref), f, g} (MX, F mapped over the stages)
    and its Gauss-Newton Hessian 2 blockdiag(Q dt, R dt, ..., P), a constant."""
    nx, nu, N = layout.nx, layout.nu, layout.N
    w, p = ca.MX.sym("w", layout.nw), ca.MX.sym("p", layout.np)
    Z = ca.reshape(w[: N * (nx + nu)], nx + nu, N)
    X = ca.horzcat(Z[:nx, :], w[N * (nx + nu) :])
    U = Z[nx:, :]
    x_now = p[:nx]
    X_ref = ca.reshape(p[nx : nx + (N + 1) * nx], nx, N + 1)
    U_ref = ca.reshape(p[nx + (N + 1) * nx :], nu, N)
    gaps = X[:, 1:] - F.map(N, "serial")(X[:, :-1], U)
    g = ca.vertcat(gaps[:, 0], X[:, 0] - x_now, ca.vec(gaps[:, 1:]))
    E, D = X - X_ref, U - U_ref
    Qd, Rd, Pd = ca.DM(Q), ca.DM(R), ca.DM(P)
    f = dt * ca.sum1(ca.sum2(E[:, :N] * ca.mtimes(Qd, E[:, :N]))) + dt * ca.sum1(
        ca.sum2(D * ca.mtimes(Rd, D))
    )
    f = f + ca.bilin(Pd, E[:, N], E[:, N])
    H = np.zeros((layout.nw, layout.nw))
    stage = nx + nu
    for k in range(N):
        o = k * stage
        H[o : o + nx, o : o + nx] = dt * Q
        H[o + nx : o + stage, o + nx : o + stage] = dt * R
    H[N * stage :, N * stage :] = P
    H = ca.DM(ca.sparsify(ca.DM(2.0 * (H + H.T) / 2)))
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", layout.ng)
    hessian = ca.Function(
        "gauss_newton_hessian",
        [w, p, lam_f, lam_g],
        [lam_f * H],
        ["x", "p", "lam_f", "lam_g"],
        ["hess_gamma_x_x"],
    )
    return {"x": w, "p": p, "f": f, "g": g}, hessian


# ------------------------------------------------------------------------------ solvers
def _qp_options(qpsol: str, layout: ShootingLayout) -> dict[str, Any]:
    if qpsol == "qrqp":
        return {"print_iter": False, "print_header": False, "error_on_fail": False}
    if qpsol == "osqp":
        return {
            "error_on_fail": False,
            "warm_start_primal": True,
            "warm_start_dual": True,
            "osqp": {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": 4000, "polish": True},
        }
    if qpsol == "hpipm":
        N, nx, nu = layout.N, layout.nx, layout.nu
        return {
            "N": N,
            "nx": [nx] * (N + 1),
            "nu": [nu] * N + [0],
            "ng": [nx] + [0] * N,
            "error_on_fail": False,
            "hpipm": {"mode": "robust", "iter_max": 50},
        }
    raise InputError(f"NMPC qpsol: unknown QP solver {qpsol!r}; expected one of {QP_SOLVERS}")


def _solver_options(
    solver: str,
    qpsol: str,
    rti: bool,
    hessian: str,
    max_iterations: int,
    tolerance: float,
    layout: ShootingLayout,
    gauss_newton: ca.Function,
    time_budget: float | None,
) -> dict[str, Any]:
    if solver == "ipopt":
        inner = {
            "print_level": 0,
            "sb": "yes",
            "max_iter": max_iterations,
            "tol": tolerance,
            "warm_start_init_point": "yes",
            "mu_init": 1e-3,
        }
        if time_budget is not None:
            inner["max_wall_time"] = float(time_budget)
        return {"print_time": False, "ipopt": inner}
    if solver == "fatrop":
        return {
            "print_time": False,
            "structure_detection": "auto",
            "equality": [True] * layout.ng,
            "fatrop": {"print_level": 0, "max_iter": max_iterations, "tol": tolerance},
        }
    if solver == "sqpmethod":
        options = {
            "print_time": False,
            "print_header": False,
            "print_iteration": False,
            "print_status": False,
            "max_iter": 1 if rti else max_iterations,
            "tol_pr": tolerance,
            "tol_du": tolerance,
            "qpsol": qpsol,
            "qpsol_options": _qp_options(qpsol, layout),
        }
        if rti:
            options["max_iter_ls"] = 0
        if hessian == "gauss-newton":
            options["hess_lag"] = gauss_newton
        else:
            options["convexify_strategy"] = "regularize"
        return options
    raise InputError(f"NMPC solver: unknown solver {solver!r}; expected one of {SOLVERS}")


def compile_nlp_functions(solver: ca.Function, flags: Sequence[str] = CODEGEN_FLAGS) -> Path | None:
    """The functions an NLP solver evaluates (its oracle and derivatives) generated as C, compiled
    into one library (cached by a hash of the source) for ``casadi.nlpsol(name, solver, library)``.
    None, with a warning, without a working compiler."""
    functions = [solver.oracle()] + [solver.get_function(name) for name in solver.get_function()]
    return compile_library(functions, "nlp", flags, what="NLP functions")


# ------------------------------------------------------------------------------ the controller
@dataclass
class _Solution:
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    cost: float
    status: str
    iterations: int
    success: bool
    valid: bool
    """Finite, with x_0 at the measured state and u within its bounds."""
    solve_time: float


class NMPC(Controller):
    """Nonlinear MPC tracking a trajectory or holding a goal state; see the module docstring.

    Args:
        robot: the model the controller plans with (the plant may differ).
        reference: a :class:`Trajectory` to track, or a goal state x = [q; v] to hold.
        horizon: N, the number of shooting steps.
        dt: step length [s]; the controller re-solves every dt (see ``hold``).
        substeps: RK4 steps per shooting step.
        Q, R: stage weights on x - x_ref [1/rad^2, 1/(rad/s)^2] and u - u_ref [1/(N m)^2]: a
            scalar, a diagonal or a matrix (default: 10 per q, 1 per v; R = 0.1).
        Qf: terminal weight: ``"lqr"`` (the Riccati solution at the goal equilibrium) or a matrix.
        solver: ``sqpmethod``, ``fatrop`` or ``ipopt``.
        qpsol: QP solver of sqpmethod: ``qrqp``, ``osqp`` or ``hpipm``.
        rti: sqpmethod only: one SQP step per sample (real-time iteration) instead of converging.
        hessian: sqpmethod only: ``gauss-newton`` (the cost's constant Hessian) or ``exact``.
        max_iterations, tolerance: of the converging solvers (default 100, 1e-6).
        u_max: torque bounds [N m] (default: ``robot.effort_limit``; inf: unbounded).
        joint_limits: also bound q by the model's position limits and v by ``robot.velocity_limit``
            on stages 1..N (finite limits only).
        codegen: generate, compile and load C (see the module docstring); falls back to the
            interpreted functions with a warning if there is no compiler.
        time_budget: a solve slower than this [s] (``time.perf_counter``) is not applied.
        fallback: the controller applied when no accepted plan covers the time: ``"auto"`` (TVLQR
            along the trajectory, LQR at a goal), a :class:`Controller`, or None (zero torque).
        wrap: compare angles modulo 2 pi with the reference (default: unless ``joint_limits``).
        hold: solve only every dt and apply the plan in between (for a loop faster than 1/dt).
        warmup_iterations: in :meth:`reset`, iterate the first OCP to convergence (RTI steps, or
            one converging solve), untimed, before the loop starts.
    """

    name = "nmpc"

    def __init__(
        self,
        robot: Robot,
        reference: Trajectory | Sequence[float] | np.ndarray,
        *,
        horizon: int = 25,
        dt: float = 0.02,
        substeps: int = 2,
        Q=None,
        R=None,
        Qf: str | np.ndarray | Sequence[float] = "lqr",
        solver: str = "sqpmethod",
        qpsol: str = "qrqp",
        rti: bool = True,
        hessian: str = "gauss-newton",
        max_iterations: int = 100,
        tolerance: float = 1e-6,
        u_max: float | Sequence[float] | None = None,
        joint_limits: bool = False,
        codegen: bool = False,
        time_budget: float | None = None,
        fallback: Controller | str | None = "auto",
        wrap: bool | None = None,
        hold: bool = True,
        warmup_iterations: int = 20,
    ) -> None:
        super().__init__()
        if solver not in SOLVERS:
            raise InputError(f"NMPC solver: unknown solver {solver!r}; expected one of {SOLVERS}")
        if hessian not in ("gauss-newton", "exact"):
            raise InputError(f"NMPC hessian: expected 'gauss-newton' or 'exact', got {hessian!r}")
        _check_discretization("NMPC", horizon, dt, substeps)
        if time_budget is not None and not (math.isfinite(time_budget) and time_budget > 0):
            raise InputError(f"NMPC time_budget: expected a finite time > 0 [s] or None, got {time_budget}")
        if solver == "sqpmethod" and qpsol not in QP_SOLVERS:
            raise InputError(f"NMPC qpsol: unknown QP solver {qpsol!r}; expected one of {QP_SOLVERS}")
        self.robot = robot
        nx, nu, nq = robot.nx, robot.nu, robot.nq
        self.layout = layout = ShootingLayout(nx, nu, int(horizon))
        self.N, self.dt = int(horizon), float(dt)
        self.solver_name, self.qpsol, self.hessian = solver, qpsol, hessian
        self.rti = bool(rti) and solver == "sqpmethod"
        self.time_budget = time_budget
        self.hold = hold
        self.warmup_iterations = int(warmup_iterations)
        self.wrap = (not joint_limits) if wrap is None else bool(wrap)
        self.Q = parse_matrix(np.r_[np.full(nq, 10.0), np.ones(robot.nv)] if Q is None else Q, nx, "Q")
        self.R = parse_matrix(0.1 if R is None else R, nu, "R")

        self.trajectory = reference if isinstance(reference, Trajectory) else None
        self.goal, self.u_goal, equilibrium = self._goal(reference)
        self.P, self.terminal = self._terminal_weight(Qf, equilibrium)

        self.F = rk4_step(robot, self.dt, substeps)
        self.lbw, self.ubw = self._bounds(u_max, joint_limits)
        self.lbg = self.ubg = np.zeros(layout.ng)
        self.solver, self.generated = self._build(codegen, max_iterations, tolerance)
        self.fallback = self._fallback(fallback)
        self._guess: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._plan: tuple[float, np.ndarray] | None = None
        self._last_solve: float | None = None
        self.warmup: dict[str, Any] = {}
        self._ipopt: ca.Function | None = None
        self._u_index = np.concatenate([np.arange(layout.nw)[layout.u_slice(k)] for k in range(layout.N)])
        self._u_lo, self._u_hi = self.lbw[layout.u_slice(0)], self.ubw[layout.u_slice(0)]

    # -------------------------------------------------------------- construction
    def _goal(self, reference) -> tuple[np.ndarray, np.ndarray, bool]:
        robot = self.robot
        if self.trajectory is None:
            goal = np.asarray(reference, dtype=float).reshape(-1)
            if goal.shape != (robot.nx,):
                raise InputError(
                    f"NMPC reference: expected a Trajectory or a goal state of {robot.nx} values, "
                    f"got {goal.shape}"
                )
        else:
            goal = self.trajectory.state(self.trajectory.tf)[0]
            try:
                goal = nearest_equilibrium(robot, goal)
            except InputError:
                return goal, self.trajectory.u(self.trajectory.tf)[0], False
        try:
            return goal, equilibrium_input(robot, goal[: robot.nq]), bool(np.allclose(goal[robot.nq :], 0.0))
        except InputError:
            u = np.zeros(robot.nu) if self.trajectory is None else self.trajectory.u(self.trajectory.tf)[0]
            return goal, u, False

    def _terminal_weight(self, Qf, equilibrium: bool) -> tuple[np.ndarray, str]:
        if not (isinstance(Qf, str) and Qf == "lqr"):
            return parse_matrix(Qf, self.robot.nx, "Qf"), "given"
        if equilibrium:
            A, B = (np.asarray(m) for m in linearization(self.robot)(self.goal, self.u_goal))
            try:
                _, P = lqr_gain(A, B, self.Q, self.R)
                return 0.5 * (P + P.T), "lqr"
            except (InputError, np.linalg.LinAlgError, ValueError):  # not stabilizable: Q below
                pass
        return self.Q.copy(), "Q"

    def _bounds(self, u_max, joint_limits: bool) -> tuple[np.ndarray, np.ndarray]:
        robot, layout = self.robot, self.layout
        umax = _torque_bound(robot, u_max)
        x_lo, x_hi = np.full(robot.nx, -np.inf), np.full(robot.nx, np.inf)
        if joint_limits:
            lo, hi = robot.model.lowerPositionLimit.copy(), robot.model.upperPositionLimit.copy()
            usable = np.isfinite(lo) & np.isfinite(hi) & (hi > lo) & (np.abs(lo) < 1e10) & (np.abs(hi) < 1e10)
            x_lo[: robot.nq][usable], x_hi[: robot.nq][usable] = lo[usable], hi[usable]
            vmax = np.asarray(robot.velocity_limit, dtype=float)
            x_lo[robot.nq :], x_hi[robot.nq :] = -vmax, vmax
        X_lo = np.vstack([np.full(robot.nx, -np.inf)] + [x_lo] * layout.N)
        X_hi = np.vstack([np.full(robot.nx, np.inf)] + [x_hi] * layout.N)
        return layout.join(X_lo, np.tile(-umax, (layout.N, 1))), layout.join(
            X_hi, np.tile(umax, (layout.N, 1))
        )

    def _build(self, codegen: bool, max_iterations: int, tolerance: float) -> tuple[ca.Function, bool]:
        nlp, gauss_newton = shooting_nlp(self.layout, self.F, self.Q, self.R, self.P, self.dt)
        options = _solver_options(
            self.solver_name,
            self.qpsol,
            self.rti,
            self.hessian,
            max_iterations,
            tolerance,
            self.layout,
            gauss_newton,
            self.time_budget,
        )
        if codegen and compiler() is not None:
            # MX graphs (the stage function called in a loop) keep the C source small: seconds to compile
            solver = ca.nlpsol("nmpc", self.solver_name, nlp, {**options, "expand": False})
            if self.rti and self.qpsol == "qrqp":
                with warnings.catch_warnings():
                    warnings.simplefilter("error", RuntimeWarning)
                    try:
                        return compile_function(solver, CODEGEN_FLAGS), True
                    except RuntimeWarning as exc:
                        warnings.warn(f"NMPC: {exc}", RuntimeWarning, stacklevel=3)
            else:
                library = compile_nlp_functions(solver)
                if library is not None:
                    return ca.nlpsol("nmpc", self.solver_name, str(library), options), True
        elif codegen:
            warnings.warn(
                "NMPC: no C compiler found: using the interpreted solver", RuntimeWarning, stacklevel=3
            )
        return ca.nlpsol("nmpc", self.solver_name, nlp, {**options, "expand": True}), False

    def _fallback(self, fallback) -> Controller:
        if isinstance(fallback, Controller):
            return fallback
        if fallback is None:
            return Zero(self.robot.nu)
        if fallback != "auto":
            raise InputError(f"NMPC fallback: expected 'auto', a Controller or None, got {fallback!r}")
        try:
            if self.trajectory is not None:
                return TVLQR(self.robot, self.trajectory, Q=self.Q, R=self.R)
            return LQR(self.robot, self.goal, Q=self.Q, R=self.R)
        except (InputError, np.linalg.LinAlgError, ValueError):
            return FeedforwardReplay(self.trajectory) if self.trajectory is not None else Zero(self.robot.nu)

    # -------------------------------------------------------------- the reference window
    def reference_window(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(X_ref, U_ref): rows x_ref(t + k dt), k = 0..N, and u_ref(t + (k + 1/2) dt), k < N."""
        N, dt = self.N, self.dt
        if self.trajectory is None:
            return np.tile(self.goal, (N + 1, 1)), np.tile(self.u_goal, (N, 1))
        traj = self.trajectory
        times = t + dt * np.arange(N + 1)
        mid = times[:-1] + dt / 2
        X, U = traj.state(times), traj.u(mid)
        X[times > traj.tf] = self.goal
        U[mid > traj.tf] = self.u_goal
        return X, U

    # -------------------------------------------------------------- the loop
    def reset(self, t0: float, x0: np.ndarray) -> None:
        """Start a run; unless ``warmup_iterations`` is 0, solve the first OCP to convergence
        (untimed): with IPOPT for a real-time iteration, whose full Gauss-Newton steps may diverge
        from a poor guess, then RTI steps until they stall; one solve for the other solvers."""
        super().reset(t0, x0)
        self.fallback.reset(t0, x0)
        self._guess, self._plan, self._last_solve = None, None, None
        self.warmup = {}
        if self.warmup_iterations <= 0:
            return
        started = time.perf_counter()
        x0 = np.asarray(x0, dtype=float)
        sol, rounds = None, 0
        if self.rti:
            sol = self._solve(t0, x0, self._converging_solver())
            rounds = 1
        for _ in range(self.warmup_iterations if self.rti else 1):
            previous = None if self._guess is None else self._guess[1]
            sol = self._solve(t0, x0)
            rounds += 1
            if not sol.valid or (previous is not None and np.max(np.abs(sol.w - previous)) < 1e-8):
                break
        assert sol is not None
        if sol.valid and (sol.success or self.rti):
            self._plan = (t0, self.layout.split(sol.w)[1])
        self.warmup = {"iterations": rounds, "time": time.perf_counter() - started, "status": sol.status}

    def _converging_solver(self) -> ca.Function:
        """IPOPT on the same NLP (interpreted, built on first use): the warm-up of the RTI."""
        if self._ipopt is None:
            nlp, _ = shooting_nlp(self.layout, self.F, self.Q, self.R, self.P, self.dt)
            options = _solver_options("ipopt", "", False, "exact", 200, 1e-8, self.layout, None, None)
            self._ipopt = ca.nlpsol("nmpc_warmup", "ipopt", nlp, {**options, "expand": True})
        return self._ipopt

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self.hold and self._last_solve is not None and t < self._last_solve + self.dt - 1e-9:
            return self._apply(t, x)[0]
        started = time.perf_counter()
        self._last_solve = t
        sol = self._solve(t, x)
        late = self.time_budget is not None and sol.solve_time > self.time_budget
        accepted = sol.valid and sol.success and not late
        if accepted:
            self._plan = (t, self.layout.split(sol.w)[1])
        u, from_plan = self._apply(t, x)
        kind = "nmpc" if accepted else ("plan" if from_plan else self.fallback.name)
        self.log.append(
            t,
            u=u.tolist(),
            solve_time=sol.solve_time,
            step_time=time.perf_counter() - started,
            iterations=sol.iterations,
            status=sol.status,
            success=bool(sol.success and sol.valid),
            late=bool(late),
            fallback=kind != "nmpc",
            fallback_kind="" if kind == "nmpc" else kind,
            cost=sol.cost,
        )
        return u

    def _apply(self, t: float, x: np.ndarray) -> tuple[np.ndarray, bool]:
        """u of the last accepted plan where it covers t, else of the fallback controller (and
        whether it came from the plan); clipped to the torque bounds."""
        u, from_plan = None, False
        if self._plan is not None:
            t_plan, U = self._plan
            k = int(math.floor((t - t_plan) / self.dt + 1e-9))
            if 0 <= k < self.N:
                u, from_plan = U[k], True
        if u is None:
            u = np.asarray(self.fallback(t, x), dtype=float).reshape(self.robot.nu)
        return np.clip(u, self._u_lo, self._u_hi), from_plan

    def _measured(self, x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
        if not self.wrap:
            return x.copy()
        return x_ref + wrap_angles(x - x_ref, self.robot.nq)

    def _warm_start(self, t: float, x: np.ndarray, X_ref: np.ndarray, U_ref: np.ndarray):
        """The previous solution shifted to t (tail: the reference inputs, propagated through F);
        the reference window for the first solve."""
        layout = self.layout
        n = None
        if self._guess is not None:
            n = int(round((t - self._guess[0]) / self.dt))
        if n is None or n < 0 or n >= self.N:
            X, U = X_ref.copy(), U_ref.copy()
            X[0] = x
            return layout.join(X, U), np.zeros(layout.nw), np.zeros(layout.ng)
        _, w, lam_x, lam_g = self._guess
        X, U = layout.split(w)
        X, U = X.copy(), U.copy()
        if n > 0:
            X[: self.N + 1 - n], U[: self.N - n] = X[n:], U[n:]
            for k in range(self.N - n, self.N):
                U[k] = U_ref[k]
                X[k + 1] = np.asarray(self.F(X[k], U[k])).ravel()
            lam_x, lam_g = layout.shift_multipliers(lam_x, lam_g, n)
        X[0] = x
        if self.rti:
            # qrqp guesses its active set from the bound multipliers; shifted ones of a saturated
            # plan make it fail (u far outside the bounds, seen from 0.03 rad off upright)
            lam_x = np.zeros_like(lam_x)
        return layout.join(X, U), lam_x, lam_g

    def _solve(self, t: float, x: np.ndarray, solver: ca.Function | None = None) -> _Solution:
        layout = self.layout
        own = solver is None
        solver = self.solver if own else solver
        X_ref, U_ref = self.reference_window(t)
        x = self._measured(x, X_ref[0])
        w0, lam_x0, lam_g0 = self._warm_start(t, x, X_ref, U_ref)
        w0 = np.clip(w0, self.lbw, self.ubw)
        p = np.concatenate([x, X_ref.ravel(), U_ref.ravel()])
        started = time.perf_counter()
        try:
            out = solver.call([w0, p, self.lbw, self.ubw, self.lbg, self.ubg, lam_x0, lam_g0])
        except RuntimeError as exc:  # evaluation errors (NaN) inside the solver
            elapsed = time.perf_counter() - started
            return _Solution(w0, lam_x0, lam_g0, math.nan, f"error: {exc}"[:200], 0, False, False, elapsed)
        elapsed = time.perf_counter() - started
        w = np.asarray(out[0]).ravel()
        lam_x, lam_g = np.asarray(out[3]).ravel(), np.asarray(out[4]).ravel()
        if own and self.generated and self.rti and self.qpsol == "qrqp":
            status, iterations, success = "rti_step", 1, True  # the generated solver has no stats
        else:
            stats = solver.stats()
            status = str(stats.get("return_status", "unknown"))
            iterations = int(stats.get("iter_count", -1))
            success = bool(stats.get("success", False)) or (
                own and self.rti and status == "Maximum_Iterations_Exceeded"
            )
        u, ulo, uhi = w[self._u_index], self.lbw[self._u_index], self.ubw[self._u_index]
        valid = bool(
            np.all(np.isfinite(w))
            and np.all(np.isfinite(lam_g))
            and np.max(np.abs(w[: layout.nx] - x)) <= 1e-6 * (1.0 + np.max(np.abs(x)))
            and np.all(u >= ulo - 1e-6)
            and np.all(u <= uhi + 1e-6)
        )
        if not valid and status in ("rti_step", "Maximum_Iterations_Exceeded", "Solve_Succeeded"):
            status = "invalid_solution"
        if valid:
            self._guess = (t, w, lam_x, lam_g)
        return _Solution(w, lam_x, lam_g, float(out[1]), status, iterations, success, valid, elapsed)

    # -------------------------------------------------------------- results
    def plan(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The last accepted plan: (times [s], X rows x_0..x_N, U rows u_0..u_{N-1}), or None;
        X is None when the last solve was not accepted (its states are not the plan's)."""
        if self._plan is None or self._guess is None:
            return None
        t_plan, U = self._plan
        X = self.layout.split(self._guess[1])[0] if self._guess[0] == t_plan else None
        return t_plan + self.dt * np.arange(self.N + 1), X, U


# ------------------------------------------------------------------------------ book 4.6
class NMPCSlidingMode(Controller):
    """Book 4.6: NMPC plans the active-joint motion online toward a target end point, and fast
    terminal sliding mode (:class:`~planner.control.SlidingModeTracker`) tracks it.

    Every ``replan`` [s] the planner solves, from the measured state and on the (nominal) model,

        min   sum_{k<N} dt (w_p |p(q_k) - p_d|^2 + R |u_k|^2) + W_p |p(q_N) - p_d|^2 + W_v |v_N|^2
        s.t.  x_0 = x(t),  x_{k+1} = F(x_k, u_k),  |u_k| <= u_max

    (multiple shooting, RK4; p the planar (x, y) position of ``frame``), with IPOPT warm-started by
    the previous plan shifted. The planned active-joint motion (q, v, and the accelerations of the
    model at the nodes, a cubic Hermite spline) is the reference the sliding-mode tracker follows
    at the control rate; the passive joints follow it through the dynamics. Replanning from the
    measured passive angle is what corrects for the model errors: the passive joint of a planar
    arm moves by the conserved momentum, so its final angle depends on the real inertias.

    Args:
        robot: the planning model (the plant may differ).
        target: the end point [m], (x, y) in the world.
        frame: the frame that must reach it.
        horizon, dt: N steps of dt [s] (a receding horizon of N dt).
        replan: re-planning period [s] (default dt).
        end_weight, stage_weight: W_p and w_p [1/m^2 and 1/(m^2 s)]; velocity_weight: W_v [s^2/rad^2].
        R: torque weight [1/(N m)^2 s].
        u_max: torque bounds of the plan [N m] (default ``robot.effort_limit``).
        ftsm: keyword arguments of the sliding-mode tracker (alpha, beta, p, k1, k2, r).
        max_iterations: IPOPT's cap per re-plan.
    """

    name = "nmpc_ftsm"

    def __init__(
        self,
        robot: Robot,
        target: Sequence[float],
        *,
        frame: str = "tip",
        horizon: int = 20,
        dt: float = 0.1,
        substeps: int = 2,
        replan: float | None = None,
        end_weight: float = 1e4,
        stage_weight: float = 10.0,
        velocity_weight: float = 100.0,
        R: float = 0.01,
        u_max: float | Sequence[float] | None = None,
        ftsm: dict | None = None,
        max_iterations: int = 100,
    ) -> None:
        super().__init__()
        from .pfl import SlidingModeTracker

        if len(robot.passive_v) == 0:
            raise InputError(f"NMPC + sliding mode: '{robot.name}' has no passive joint")
        target = np.asarray(target, dtype=float).reshape(-1)
        if target.shape != (2,) or not np.all(np.isfinite(target)):
            raise InputError(
                f"NMPC + sliding mode target: expected a finite end point (x, y) [m], got {target.tolist()}"
            )
        _check_discretization("NMPC + sliding mode", horizon, dt, substeps)
        self.robot, self.target, self.frame = robot, target, frame
        self.fid = robot.frame_index(frame)
        self.N, self.dt = int(horizon), float(dt)
        self.replan = float(dt if replan is None else replan)
        if self.replan <= 0:
            raise InputError(f"NMPC + sliding mode: replan ({self.replan} s) must be > 0")
        nx, nu, nq = robot.nx, robot.nu, robot.nq
        self.layout = layout = ShootingLayout(nx, nu, self.N)
        self.F = rk4_step(robot, self.dt, substeps)
        q = ca.SX.sym("q", nq)
        self.tip = ca.Function("tip", [q], [robot.casadi.frame_placement(q)[0][:2, self.fid]])
        w, x_now = ca.MX.sym("w", layout.nw), ca.MX.sym("x_now", nx)
        Z = ca.reshape(w[: self.N * (nx + nu)], nx + nu, self.N)
        X = ca.horzcat(Z[:nx, :], w[self.N * (nx + nu) :])
        U = Z[nx:, :]
        gaps = X[:, 1:] - self.F.map(self.N, "serial")(X[:, :-1], U)
        g = ca.vertcat(gaps[:, 0], X[:, 0] - x_now, ca.vec(gaps[:, 1:]))
        E = self.tip.map(self.N + 1, "serial")(X[:nq, :]) - ca.repmat(ca.DM(target), 1, self.N + 1)
        f = self.dt * (stage_weight * ca.sumsqr(E[:, : self.N]) + R * ca.sumsqr(U))
        f = f + end_weight * ca.sumsqr(E[:, self.N]) + velocity_weight * ca.sumsqr(X[nq:, self.N])
        options = {
            "print_time": False,
            "expand": True,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "max_iter": int(max_iterations),
                "tol": 1e-8,
                "warm_start_init_point": "yes",
                "mu_init": 1e-4,
            },
        }
        self.solver = ca.nlpsol("nmpc_plan", "ipopt", {"x": w, "p": x_now, "f": f, "g": g}, options)
        umax = _torque_bound(robot, u_max)
        X_lo, X_hi = np.full((self.N + 1, nx), -np.inf), np.full((self.N + 1, nx), np.inf)
        self.lbw = layout.join(X_lo, np.tile(-umax, (self.N, 1)))
        self.ubw = layout.join(X_hi, np.tile(umax, (self.N, 1)))
        self.tracker = SlidingModeTracker(robot, self._hold_reference(0.0, np.zeros(nx)), **(ftsm or {}))
        self._guess: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._last_plan: float | None = None

    def _hold_reference(self, t: float, x: np.ndarray) -> Trajectory:
        """Rest at x's angles from t on: the reference before the first plan or after a failure."""
        robot = self.robot
        q = np.tile(x[: robot.nq], (2, 1))
        z = np.zeros((2, robot.nv))
        return Trajectory.from_samples(
            np.array([t, t + self.dt]),
            q,
            z,
            z,
            np.zeros((2, robot.nu)),
            joint_names=robot.joint_names,
            actuated=robot.actuated,
            B=robot.B,
        )

    def end_point(self, q: np.ndarray) -> np.ndarray:
        """The (x, y) position of the frame [m] at q (the model's kinematics)."""
        return np.asarray(self.tip(q)).ravel()

    def reset(self, t0: float, x0: np.ndarray) -> None:
        super().reset(t0, x0)
        x0 = np.asarray(x0, dtype=float)
        self.tracker.trajectory = self._hold_reference(t0, x0)
        self.tracker.reset(t0, x0)
        self._guess, self._last_plan = None, None

    def _plan(self, t: float, x: np.ndarray) -> None:
        layout, robot = self.layout, self.robot
        if self._guess is None:
            X = np.tile(x, (self.N + 1, 1))
            w0, lam_x, lam_g = (
                layout.join(X, np.zeros((self.N, robot.nu))),
                np.zeros(layout.nw),
                np.zeros(layout.ng),
            )
        else:
            _, w_prev, lam_x, lam_g = self._guess
            n = max(0, int(round((t - self._guess[0]) / self.dt)))
            X, U = (_shift_rows(m, n) for m in layout.split(w_prev))
            X[0] = x
            w0 = layout.join(X, U)
            lam_x, lam_g = layout.shift_multipliers(lam_x, lam_g, n)
        started = time.perf_counter()
        try:
            sol = self.solver(
                x0=w0, p=x, lbx=self.lbw, ubx=self.ubw, lbg=0.0, ubg=0.0, lam_x0=lam_x, lam_g0=lam_g
            )
            stats = self.solver.stats()
            status, iterations = str(stats.get("return_status", "unknown")), int(stats.get("iter_count", -1))
            success = bool(stats.get("success", False))
        except RuntimeError as exc:
            sol, status, iterations, success = None, f"error: {exc}"[:200], 0, False
        elapsed = time.perf_counter() - started
        w = None if sol is None else np.asarray(sol["x"]).ravel()
        usable = (
            w is not None and np.all(np.isfinite(w)) and (success or status == "Maximum_Iterations_Exceeded")
        )
        if usable:
            self._guess = (t, w, np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
            X, U = layout.split(w)
            X[0] = x
            A = np.vstack(
                [
                    np.asarray(self.robot.dynamics(X[k], U[min(k, self.N - 1)])).ravel()[robot.nq :]
                    for k in range(self.N + 1)
                ]
            )
            A[-1] = 0.0  # the plan ends (near) rest; beyond it the tracker holds its last angles
            times = t + self.dt * np.arange(self.N + 1)
            self.tracker.trajectory = Trajectory.from_samples(
                times,
                X[:, : robot.nq],
                X[:, robot.nq :],
                A,
                np.vstack([U, U[-1:]]),
                joint_names=robot.joint_names,
                actuated=robot.actuated,
                B=robot.B,
                control_hold=True,
            )
        elif self._guess is None:
            self.tracker.trajectory = self._hold_reference(t, x)
        end = self.end_point(x[: robot.nq])
        self.log.append(
            t,
            solve_time=elapsed,
            iterations=iterations,
            status=status,
            success=bool(usable),
            fallback=not usable,
            fallback_kind="" if usable else ("previous plan" if self._guess is not None else "hold"),
            end_error=float(np.linalg.norm(end - self.target)),
        )

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self._last_plan is None or t >= self._last_plan + self.replan - 1e-9:
            self._last_plan = t
            self._plan(t, x)
        return self.tracker(t, x)


def timing_summary(log: ControllerLog) -> dict[str, float]:
    """Median, p99 and max solve time [s] of a log with a ``solve_time`` column, and the fraction
    of samples applied from a fallback."""
    times = log.column("solve_time")
    times = times[np.isfinite(times)]
    fallback = log.column("fallback")
    if len(times) == 0:
        return {
            "samples": 0,
            "median": math.nan,
            "p99": math.nan,
            "max": math.nan,
            "fallback_fraction": math.nan,
        }
    return {
        "samples": len(times),
        "median": float(np.median(times)),
        "p99": float(np.percentile(times, 99)),
        "max": float(np.max(times)),
        "fallback_fraction": float(np.mean(fallback.astype(float))) if len(fallback) else 0.0,
    }


__all__ = [
    "NMPC",
    "NMPCSlidingMode",
    "QP_SOLVERS",
    "SOLVERS",
    "ShootingLayout",
    "compile_nlp_functions",
    "rk4_step",
    "shooting_nlp",
    "timing_summary",
]
