"""Book 4.6: NMPC plans the active-joint motion online toward a target end point, and fast
terminal sliding mode (:class:`~planner.control.SlidingModeTracker`) tracks it.

Every ``replan`` [s] the planner solves, from the measured state and on the (nominal) model,

    min   sum_{k<N} dt (w_p |p(q_k) - p_d|^2 + R |u_k|^2) + W_p |p(q_N) - p_d|^2 + W_v |v_N|^2
    s.t.  x_0 = x(t),  x_{k+1} = F(x_k, u_k),  |u_k| <= u_max

(the multiple shooting of :mod:`planner.ocp.receding`, RK4; p the planar (x, y) position of
``frame``), with IPOPT warm-started by the previous plan shifted. The planned active-joint motion
(q, v, and the accelerations of the model at the nodes, a cubic Hermite spline) is the reference
the sliding-mode tracker follows at the control rate; the passive joints follow it through the
dynamics. Replanning from the measured passive angle is what corrects for the model errors: the
passive joint of a planar arm moves by the conserved momentum, so its final angle depends on the
real inertias.

Failure policy: a plan is used only when IPOPT reports success (``stats()["success"]``: solved,
or solved to its acceptable level) and it is finite. Any other plan (the iteration cap reached,
infeasible, an evaluation error) is a failure: the tracker keeps the previous plan (or holds the
measured angles before the first one), and the log row says so (``success`` False, ``fallback``
True, ``fallback_kind`` "previous plan" or "hold", the status); :meth:`NMPCSlidingMode.counts`
sums them.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InputError
from ..ocp.integrators import rk4_function
from ..ocp.options import ipopt_warm_start, nlp_options
from ..ocp.receding import ShootingLayout, check_discretization, shooting_constraints
from ..options import NMPCSlidingModeOptions
from ..robot import Robot
from ..trajectory import Trajectory
from .base import Controller
from .nmpc import torque_bound
from .pfl import SlidingModeTracker


class NMPCSlidingMode(Controller):
    """Book 4.6: NMPC plans toward a target end point, FTSM tracks the plan; see the module
    docstring.

    Args:
        robot: the planning model (the plant may differ).
        target: the end point [m], (x, y) in the world.
        options: the settings (:class:`NMPCSlidingModeOptions`).
        overrides: fields of :class:`NMPCSlidingModeOptions` that replace those of ``options``.
    """

    name = "nmpc_ftsm"

    def __init__(
        self,
        robot: Robot,
        target: Sequence[float],
        options: NMPCSlidingModeOptions = NMPCSlidingModeOptions(),
        **overrides: Any,
    ) -> None:
        super().__init__()
        options = replace(options, **overrides) if overrides else options
        if len(robot.passive_v) == 0:
            raise InputError(f"NMPC + sliding mode: '{robot.name}' has no passive joint")
        target = np.asarray(target, dtype=float).reshape(-1)
        if target.shape != (2,) or not np.all(np.isfinite(target)):
            raise InputError(
                f"NMPC + sliding mode target: expected a finite end point (x, y) [m], got {target.tolist()}"
            )
        check_discretization("NMPC + sliding mode", options.horizon, options.dt, options.substeps)
        self.options, self.robot, self.target, self.frame = options, robot, target, options.frame
        self.fid = robot.frame_index(options.frame)
        self.N, self.dt = int(options.horizon), float(options.dt)
        self.replan = float(options.dt if options.replan is None else options.replan)
        if self.replan <= 0:
            raise InputError(f"NMPC + sliding mode: replan ({self.replan} s) must be > 0")
        self.layout = layout = ShootingLayout(robot.nx, robot.nu, self.N)
        self.F = rk4_function(robot.dynamics, self.dt, int(options.substeps))
        q = ca.SX.sym("q", robot.nq)
        self.tip = ca.Function("tip", [q], [robot.casadi.frame_placement(q)[0][:2, self.fid]])
        self.solver = self._build()
        umax = torque_bound(robot, options.u_max)
        X_lo, X_hi = np.full((self.N + 1, robot.nx), -np.inf), np.full((self.N + 1, robot.nx), np.inf)
        self.lbw = layout.join(X_lo, np.tile(-umax, (self.N, 1)))
        self.ubw = layout.join(X_hi, np.tile(umax, (self.N, 1)))
        tracker_gains = dict(options.ftsm or {})
        self.tracker = SlidingModeTracker(
            robot, self._hold_reference(0.0, np.zeros(robot.nx)), **tracker_gains
        )
        self._guess: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._last_plan: float | None = None

    def _build(self) -> ca.Function:
        """IPOPT on the end-point NLP, the measured state its parameter."""
        o, layout, N, nq = self.options, self.layout, self.N, self.robot.nq
        w, x_now = ca.MX.sym("w", layout.nw), ca.MX.sym("x_now", layout.nx)
        X, U, g = shooting_constraints(layout, self.F, w, x_now)
        E = self.tip.map(N + 1, "serial")(X[:nq, :]) - ca.repmat(ca.DM(self.target), 1, N + 1)
        f = self.dt * (o.stage_weight * ca.sumsqr(E[:, :N]) + o.R * ca.sumsqr(U))
        f = f + o.end_weight * ca.sumsqr(E[:, N]) + o.velocity_weight * ca.sumsqr(X[nq:, N])
        options = nlp_options("ipopt", int(o.max_iterations), 1e-8, table=ipopt_warm_start(1e-4), expand=True)
        return ca.nlpsol("nmpc_plan", "ipopt", {"x": w, "p": x_now, "f": f, "g": g}, options)

    def _hold_reference(self, t: float, x: np.ndarray) -> Trajectory:
        """Rest at x's angles from t on: the reference before the first plan or after a failure."""
        robot = self.robot
        q = np.tile(x[: robot.nq], (2, 1))
        z = np.zeros((2, robot.nv))
        return Trajectory.of_robot(
            robot, np.array([t, t + self.dt]), q, z, z, np.zeros((2, robot.nu)), passive_torque=False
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

    def _warm_start(self, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(w, lam_x, lam_g): the previous plan shifted to t, or rest at x for the first plan."""
        layout = self.layout
        if self._guess is None:
            X = np.tile(x, (self.N + 1, 1))
            return layout.join(X, np.zeros((self.N, layout.nu))), np.zeros(layout.nw), np.zeros(layout.ng)
        t_prev, w_prev, lam_x, lam_g = self._guess
        n = max(0, int(round((t - t_prev) / self.dt)))
        X, U, lam_x, lam_g = layout.shift(w_prev, lam_x, lam_g, n)
        X[0] = x
        return layout.join(X, U), lam_x, lam_g

    def _planned_reference(self, t: float, x: np.ndarray, w: np.ndarray) -> Trajectory:
        """The plan w from t as the tracker's reference: q, v, the model's accelerations at the
        nodes (zero at the end: beyond it the tracker holds its last angles) and u held."""
        robot = self.robot
        X, U = self.layout.split(w)
        X[0] = x
        A = np.vstack(
            [
                np.asarray(robot.dynamics(X[k], U[min(k, self.N - 1)])).ravel()[robot.nq :]
                for k in range(self.N + 1)
            ]
        )
        A[-1] = 0.0  # the plan ends (near) rest
        return Trajectory.of_robot(
            robot,
            t + self.dt * np.arange(self.N + 1),
            X[:, : robot.nq],
            X[:, robot.nq :],
            A,
            np.vstack([U, U[-1:]]),
            passive_torque=False,
            control_hold=True,
        )

    def _plan(self, t: float, x: np.ndarray) -> None:
        w0, lam_x, lam_g = self._warm_start(t, x)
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
        # an iteration-limited (or otherwise unsuccessful) plan is a failure: the fallback runs
        usable = bool(success and w is not None and np.all(np.isfinite(w)))
        if usable:
            self._guess = (t, w, np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
            self.tracker.trajectory = self._planned_reference(t, x, w)
        elif self._guess is None:
            self.tracker.trajectory = self._hold_reference(t, x)
        end = self.end_point(x[: self.robot.nq])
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

    def counts(self) -> dict[str, int]:
        """Sums over the log: ``plans`` (solves), ``failures`` (plans not used: not successful
        or not finite), ``iteration_limited`` (of those, IPOPT's iteration cap reached),
        ``fallbacks`` (re-plans after which the tracker followed the previous plan or held)."""
        rows = self.log.rows()
        return {
            "plans": len(rows),
            "failures": sum(not r["success"] for r in rows),
            "iteration_limited": sum(r["status"] == "Maximum_Iterations_Exceeded" for r in rows),
            "fallbacks": sum(bool(r["fallback"]) for r in rows),
        }

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self._last_plan is None or t >= self._last_plan + self.replan - 1e-9:
            self._last_plan = t
            self._plan(t, x)
        return self.tracker(t, x)


__all__ = ["NMPCSlidingMode", "NMPCSlidingModeOptions"]
