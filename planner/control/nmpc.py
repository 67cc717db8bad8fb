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

The OCP, its layout (variables stage by stage, the block structure that fatrop and HPIPM detect)
and the warm-start shift are :mod:`planner.ocp.receding`'s; the solver options are
:mod:`planner.ocp.options`'; the settings are one :class:`NMPCOptions`.

Solvers: ``sqpmethod`` in real-time iteration (one Gauss-Newton SQP step per sample, the QP of
``qrqp``, ``osqp`` or ``hpipm``, no line search), or ``fatrop`` and ``ipopt`` solved to
convergence. Every solve is warm-started with the previous solution shifted by the elapsed
samples (primal and dual; the real-time iteration keeps only the constraint multipliers). The
first solve of a run (in ``reset``, untimed) starts from IPOPT for the real-time iteration, whose
full Gauss-Newton steps may diverge from a poor guess, then runs RTI steps until they stall (at
most ``warmup_iterations``, or until a step is invalid or its QP fails); the last step's plan is
used whether or not the steps stalled, unless it is invalid or its QP failed.
With ``codegen=True`` the real-time iteration is generated as C as a whole (sqpmethod with
qrqp), or the NLP's functions are (the other solvers); the library is compiled once with the
system compiler, cached by a hash and loaded with ``casadi.external``.

QP failures of the real-time iteration: sqpmethod reports no QP status. Its ``stats()`` after one
step say ``iter_count`` 1 and ``Maximum_Iterations_Exceeded`` whatever the QP did (with
``error_on_fail`` off, which the RTI needs to return a step at all), and the generated C discards
the QP solver's return code (only its ``iter_count`` is kept, internally). So every RTI step,
interpreted or generated, is checked against the QP it came from
(:func:`planner.ocp.receding.qp_step_check`, compiled with the solver when generated): the
relative KKT residual of the step (stationarity with the Gauss-Newton Hessian, the bounds and the
linearized constraints, the multipliers' signs) must be <= ``qp_tolerance``, else the step is a
QP failure: not applied, not used as the next warm start, and counted (``qp_failed`` and
``qp_residual`` in the log, :meth:`NMPC.counts`). The converging solvers' success is their own
``stats()["success"]``.

The Gauss-Newton Hessian ignores the constraint curvature, which matters when the multipliers are
large: far from the goal with the LQR terminal weight (e.g. 0.3 rad off the Acrobot's upright with
Q = diag(100, 100, 10, 10)) the RTI loses the solution; ``hessian="exact"`` or a converging
solver then does better.

Failure policy: a solve that fails, raises, or takes longer than ``time_budget`` [s] is not
applied. The controller applies the last accepted plan, shifted, while it lasts, then the fallback
controller (feedforward plus TVLQR along the reference, or LQR at the goal), and logs it. The log
has one row per solve: solve time, iterations, status, the RTI's QP residual and whether it
failed, whether and which fallback was applied; :meth:`NMPC.counts` sums them.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np

from ..codegen import compile_function, compiled_nlpsol, compiler
from ..errors import InputError, SolveError
from ..ocp.integrators import rk4_function
from ..ocp.options import QP_SOLVERS, ipopt_warm_start, nlp_options, qp_options
from ..ocp.receding import ShootingLayout, check_discretization, qp_step_check, shooting_nlp
from ..options import NMPC_SOLVERS as SOLVERS
from ..options import NMPCOptions
from ..robot import Robot
from ..trajectory import Trajectory
from .base import Controller, wrap_angles
from .feedforward import FeedforwardReplay, Zero
from .lqr import LQR, TVLQR, equilibrium_input, linearization, lqr_gain, nearest_equilibrium, parse_matrix

CODEGEN_FLAGS: tuple[str, ...] = ("-O3", "-march=native")
"""No ``-ffast-math``: the generated QP solver tests bounds for infinity."""
HESSIANS: tuple[str, ...] = ("gauss-newton", "exact")


def _check_options(o: NMPCOptions) -> None:
    if o.solver not in SOLVERS:
        raise InputError(f"NMPC solver: unknown solver {o.solver!r}; expected one of {SOLVERS}")
    if o.hessian not in HESSIANS:
        raise InputError(f"NMPC hessian: expected 'gauss-newton' or 'exact', got {o.hessian!r}")
    check_discretization("NMPC", o.horizon, o.dt, o.substeps)
    budget = o.time_budget
    if budget is not None and not (math.isfinite(budget) and budget > 0):
        raise InputError(f"NMPC time_budget: expected a finite time > 0 [s] or None, got {budget}")
    if o.solver == "sqpmethod" and o.qpsol not in QP_SOLVERS:
        raise InputError(f"NMPC qpsol: unknown QP solver {o.qpsol!r}; expected one of {QP_SOLVERS}")
    cap = o.qp_max_iterations
    if cap is not None and (isinstance(cap, bool) or not float(cap).is_integer() or cap < 1):
        raise InputError(f"NMPC qp_max_iterations: expected a whole number >= 1 or None, got {cap}")
    tol = o.qp_tolerance
    if isinstance(tol, bool) or not (math.isfinite(tol) and tol > 0):
        raise InputError(f"NMPC qp_tolerance: expected a finite relative residual > 0, got {tol}")


def torque_bound(robot: Robot, u_max) -> np.ndarray:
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


def _solver_options(o: NMPCOptions, layout: ShootingLayout, gauss_newton: ca.Function) -> dict[str, Any]:
    """nlpsol options of the receding-horizon NLP: IPOPT warm-started (within the time budget),
    fatrop told that every constraint is an equality, or sqpmethod (one full step without line
    search for the real-time iteration; the Gauss-Newton or the regularized exact Hessian)."""
    if o.solver == "ipopt":
        table = ipopt_warm_start(1e-3, o.time_budget)
        return nlp_options("ipopt", o.max_iterations, o.tolerance, table=table)
    if o.solver == "fatrop":
        return nlp_options("fatrop", o.max_iterations, o.tolerance, equality=[True] * layout.ng)
    rti = bool(o.rti)
    extra: dict[str, Any] = {"max_iter_ls": 0} if rti else {}
    if o.hessian == "gauss-newton":
        extra["hess_lag"] = gauss_newton
    else:
        extra["convexify_strategy"] = "regularize"
    return nlp_options(
        "sqpmethod",
        1 if rti else o.max_iterations,
        o.tolerance,
        qpsol=o.qpsol,
        qpsol_options=qp_options(o.qpsol, layout, o.qp_max_iterations),
        **extra,
    )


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
    qp_residual: float = math.nan
    """The RTI step's relative KKT residual in its QP (nan: not an RTI step)."""
    qp_failed: bool = False
    """An RTI step whose residual exceeds ``qp_tolerance`` (or is not finite)."""


class NMPC(Controller):
    """Nonlinear MPC tracking a trajectory or holding a goal state; see the module docstring.

    Args:
        robot: the model the controller plans with (the plant may differ).
        reference: a :class:`Trajectory` to track, or a goal state x = [q; v] to hold.
        options: the settings (:class:`NMPCOptions`).
        fallback: the controller applied when no accepted plan covers the time: ``"auto"`` (TVLQR
            along the trajectory, LQR at a goal), a :class:`Controller`, or None (zero torque).
        overrides: fields of :class:`NMPCOptions` that replace those of ``options``
            (``NMPC(robot, x_goal, horizon=40, codegen=True)``).
    """

    name = "nmpc"

    def __init__(
        self,
        robot: Robot,
        reference: Trajectory | Sequence[float] | np.ndarray,
        options: NMPCOptions = NMPCOptions(),
        *,
        fallback: Controller | str | None = "auto",
        **overrides: Any,
    ) -> None:
        super().__init__()
        options = replace(options, **overrides) if overrides else options
        _check_options(options)
        self.options, self.robot = options, robot
        nx, nu, nq = robot.nx, robot.nu, robot.nq
        self.layout = layout = ShootingLayout(nx, nu, int(options.horizon))
        self.N, self.dt = int(options.horizon), float(options.dt)
        self.solver_name, self.qpsol, self.hessian = options.solver, options.qpsol, options.hessian
        self.rti = bool(options.rti) and options.solver == "sqpmethod"
        self.time_budget = options.time_budget
        self.hold = options.hold
        self.warmup_iterations = int(options.warmup_iterations)
        self.wrap = (not options.joint_limits) if options.wrap is None else bool(options.wrap)
        self._angular = robot.angular_states
        Q = np.r_[np.full(nq, 10.0), np.ones(robot.nv)] if options.Q is None else options.Q
        self.Q = parse_matrix(Q, nx, "Q")
        self.R = parse_matrix(NMPCOptions.R if options.R is None else options.R, nu, "R")

        self.trajectory = reference if isinstance(reference, Trajectory) else None
        self.goal, self.u_goal, equilibrium = self._goal(reference)
        self.P, self.terminal = self._terminal_weight(options.Qf, equilibrium)

        self.F = rk4_function(robot.dynamics, self.dt, int(options.substeps))
        self.lbw, self.ubw = self._bounds(options.u_max, options.joint_limits)
        self.lbg = self.ubg = np.zeros(layout.ng)
        # the bounds as casadi.DM once: converting a numpy array per call costs ~70 us each
        self._bounds_dm = [ca.DM(b) for b in (self.lbw, self.ubw, self.lbg, self.ubg)]
        self.qp_tolerance = float(options.qp_tolerance)
        self._qp_check: ca.Function | None = None
        self.solver, self.generated = self._build(options.codegen)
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
        umax = torque_bound(robot, u_max)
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

    def _build(self, codegen: bool) -> tuple[ca.Function, bool]:
        nlp, gauss_newton = shooting_nlp(self.layout, self.F, self.Q, self.R, self.P, self.dt)
        options = _solver_options(self.options, self.layout, gauss_newton)
        if self.rti:
            check = qp_step_check(nlp, gauss_newton if self.hessian == "gauss-newton" else None)
            self._qp_check = check.expand()
        if codegen and compiler() is not None:
            # MX graphs (the stage function called in a loop) keep the C source small: seconds to compile
            solver = ca.nlpsol("nmpc", self.solver_name, nlp, {**options, "expand": False})
            if self.rti and self.qpsol == "qrqp":
                with warnings.catch_warnings():
                    warnings.simplefilter("error", RuntimeWarning)
                    try:
                        generated = compile_function(solver, CODEGEN_FLAGS)
                        self._qp_check = compile_function(check, CODEGEN_FLAGS)
                        return generated, True
                    except RuntimeWarning as exc:
                        warnings.warn(f"NMPC: {exc}", RuntimeWarning, stacklevel=3)
            else:
                generated = compiled_nlpsol("nmpc", self.solver_name, solver, options, CODEGEN_FLAGS)
                if generated is not None:
                    return generated, True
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
        sol, rounds, qp_failures = None, 0, 0
        if self.rti:
            sol = self._solve(t0, x0, self._converging_solver())
            rounds = 1
        for _ in range(self.warmup_iterations if self.rti else 1):
            previous = None if self._guess is None else self._guess[1]
            sol = self._solve(t0, x0)
            rounds += 1
            qp_failures += int(sol.qp_failed)
            if (
                not sol.valid
                or sol.qp_failed
                or (previous is not None and np.max(np.abs(sol.w - previous)) < 1e-8)
            ):
                break
        if sol is None:  # unreachable: the loop above runs at least once
            raise SolveError("NMPC warm-up: no solve ran")
        if sol.valid and not sol.qp_failed and (sol.success or self.rti):  # a failed QP: the fallback
            self._plan = (t0, self.layout.split(sol.w)[1])
        self.warmup = {
            "iterations": rounds,
            "time": time.perf_counter() - started,
            "status": sol.status,
            "qp_failures": qp_failures,
        }

    def _converging_solver(self) -> ca.Function:
        """IPOPT on the same NLP (interpreted, built on first use): the warm-up of the RTI."""
        if self._ipopt is None:
            nlp, _ = shooting_nlp(self.layout, self.F, self.Q, self.R, self.P, self.dt)
            ipopt = replace(
                self.options, solver="ipopt", max_iterations=200, tolerance=1e-8, time_budget=None
            )
            options = _solver_options(ipopt, self.layout, None)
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
            qp_residual=sol.qp_residual,
            qp_failed=bool(sol.qp_failed),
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
        return x_ref + wrap_angles(x - x_ref, self.robot.nq, self._angular)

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
        X, U, lam_x, lam_g = layout.shift(w, lam_x, lam_g, n)
        for k in range(self.N - n, self.N):
            U[k] = U_ref[k]
            X[k + 1] = np.asarray(self.F(X[k], U[k])).ravel()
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
        w0_dm, p_dm = ca.DM(w0), ca.DM(p)
        started = time.perf_counter()
        try:
            out = solver.call([w0_dm, p_dm, *self._bounds_dm, ca.DM(lam_x0), ca.DM(lam_g0)])
        except RuntimeError as exc:  # evaluation errors (NaN) inside the solver
            elapsed = time.perf_counter() - started
            return _Solution(w0, lam_x0, lam_g0, math.nan, f"error: {exc}"[:200], 0, False, False, elapsed)
        elapsed = time.perf_counter() - started
        w = np.asarray(out[0]).ravel()
        lam_x, lam_g = np.asarray(out[3]).ravel(), np.asarray(out[4]).ravel()
        qp_residual, qp_failed = math.nan, False
        if own and self.rti:
            # sqpmethod reports no QP status (see the module docstring): check the step itself
            qp_residual = self._qp_residual(w0_dm, p_dm, out[0], out[3], out[4])
            qp_failed = not qp_residual <= self.qp_tolerance
            status, iterations, success = ("qp_failed" if qp_failed else "rti_step"), 1, not qp_failed
        else:
            stats = solver.stats()
            status = str(stats.get("return_status", "unknown"))
            iterations = int(stats.get("iter_count", -1))
            success = bool(stats.get("success", False))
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
        if valid and not qp_failed:
            self._guess = (t, w, lam_x, lam_g)
        return _Solution(
            w,
            lam_x,
            lam_g,
            float(out[1]),
            status,
            iterations,
            success,
            valid,
            elapsed,
            qp_residual,
            qp_failed,
        )

    def _qp_residual(self, w0, p, w, lam_x, lam_g) -> float:
        """The largest relative KKT residual of the step w - w0 in the QP at w0 [-] (nan if not
        finite). Arguments as numpy arrays or casadi.DM (the loop passes the solver's own DMs:
        no conversions)."""
        if self._qp_check is None:  # unreachable: built with every real-time iteration
            raise SolveError("NMPC: no QP check was built")
        w0, p, w, lam_x, lam_g = (a if isinstance(a, ca.DM) else ca.DM(a) for a in (w0, p, w, lam_x, lam_g))
        if not (w.is_regular() and lam_x.is_regular() and lam_g.is_regular()):
            return math.nan
        check = self._qp_check.call([w0, p, w - w0, lam_x, lam_g, *self._bounds_dm])
        return float(max(float(v) for v in check))

    def counts(self) -> dict[str, int]:
        """Sums over the log (the loop's solves, not the warm-up's, see ``warmup``): ``solves``,
        ``failures`` (not successful or not valid), ``qp_failures`` (RTI steps whose QP check
        failed), ``late`` (over the time budget), ``fallbacks`` (solves whose plan was not
        applied: the last plan or the fallback controller ran instead)."""
        rows = self.log.rows()
        return {
            "solves": len(rows),
            "failures": sum(not r["success"] for r in rows),
            "qp_failures": sum(bool(r["qp_failed"]) for r in rows),
            "late": sum(bool(r["late"]) for r in rows),
            "fallbacks": sum(bool(r["fallback"]) for r in rows),
        }

    # -------------------------------------------------------------- results
    def plan(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The last accepted plan: (times [s], X rows x_0..x_N, U rows u_0..u_{N-1}), or None;
        X is None when the last solve was not accepted (its states are not the plan's)."""
        if self._plan is None or self._guess is None:
            return None
        t_plan, U = self._plan
        X = self.layout.split(self._guess[1])[0] if self._guess[0] == t_plan else None
        return t_plan + self.dt * np.arange(self.N + 1), X, U


__all__ = ["NMPC", "QP_SOLVERS", "SOLVERS", "NMPCOptions"]
