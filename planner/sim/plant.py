"""The numeric plant: x' = [v; aba(q, v, B u + tau_passive)] with Pinocchio, and fixed-step RK4.

The plant never uses the planner's CasADi functions: it is the independent reference the
planned trajectories and the controllers are checked against.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..robot import Robot


class Plant:
    """x' = f(x, u) of a robot through ``pin.aba`` (its own model copy and data)."""

    def __init__(self, robot: Robot, model: pin.Model | None = None) -> None:
        self.robot = robot
        self.model = (model if model is not None else robot.model).copy()
        self.data = self.model.createData()
        self.nq, self.nv = robot.nq, robot.nv
        self._B = robot.B
        self._passive = robot.passive_torque_numeric
        self._compiled = None

    def compiled(self):
        """The same plant in C++ (``planner._bridge._core.NumericPlant``), for long rollouts
        under linear state feedback (:meth:`rollout_linear_feedback`)."""
        if self._compiled is None:
            from .._bridge import _extension

            r = self.robot
            p = r.passive_parameters()
            self._compiled = _extension().NumericPlant(
                r.urdf_xml,
                list(r.gravity),
                list(p["armature"]),
                list(p["stiffness"]),
                list(p["rest"]),
                list(p["damping"]),
                list(p["friction"]),
                list(p["sharpness"]),
                list(np.asarray(r.B, dtype=float).ravel(order="F")),
                r.nu,
                list(r.locked_joints),
                r.reference_configuration(),
            )
        return self._compiled

    def rollout_linear_feedback(
        self,
        x0: np.ndarray,
        K: np.ndarray,
        dt: float,
        steps: int,
        *,
        u0: np.ndarray | None = None,
        stop: str = "never",
        center: np.ndarray | None = None,
        tolerance: np.ndarray | None = None,
        energy_threshold: float = -np.inf,
    ) -> np.ndarray:
        """RK4 under u = u0 - K x (evaluated in every stage), in C++ with ``pinocchio::aba``.

        ``stop``: ``never``, ``enter`` (the box |x - center| < tolerance, angles modulo 2 pi),
        ``enter_angles`` (the angles only), ``energy`` (total energy <= energy_threshold [J]).
        Returns the states (rows), the initial one included.
        """
        nx = self.nq + self.nv
        modes = {"never": 0, "enter": 1, "enter_angles": 2, "energy": 3}
        center = np.zeros(nx) if center is None else np.asarray(center, dtype=float)
        tolerance = np.full(nx, np.inf) if tolerance is None else np.asarray(tolerance, dtype=float)
        u0 = np.zeros(self.robot.nu) if u0 is None else np.asarray(u0, dtype=float)
        return np.asarray(
            self.compiled().rollout(
                np.asarray(x0, dtype=float),
                np.atleast_2d(np.asarray(K, dtype=float)),
                u0,
                float(dt),
                int(steps),
                modes[stop],
                center,
                tolerance,
                float(energy_threshold),
            )
        )

    def xdot(self, x: np.ndarray, u: np.ndarray, tau_extra: np.ndarray | None = None) -> np.ndarray:
        """[v; ddq] at state x with actuator torques u [N m] (and extra joint torques)."""
        q, v = x[: self.nq], x[self.nq :]
        tau = self._B @ u + self._passive(q, v)
        if tau_extra is not None:
            tau = tau + tau_extra
        out = np.empty(self.nq + self.nv)
        out[: self.nq] = v
        out[self.nq :] = pin.aba(self.model, self.data, q, v, tau)
        return out

    def rk4_step(
        self, x: np.ndarray, u: np.ndarray, dt: float, tau_extra: np.ndarray | None = None
    ) -> np.ndarray:
        """One classical RK4 step of length dt [s] with u held constant."""
        return _rk4_step(lambda y: self.xdot(y, u, tau_extra), x, dt)

    def rollout_feedback(
        self,
        x0: np.ndarray,
        feedback: Callable[[np.ndarray], np.ndarray],
        dt: float,
        steps: int,
        stop: Callable[[int, np.ndarray], bool] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate x' = f(x, feedback(x)) with RK4, the feedback evaluated inside every stage
        (a continuous-time state feedback, not a sampled controller).

        Returns (states (k+1) x nx, torques (k+1) x nu) up to ``steps`` or until ``stop(k, x)``.
        """
        xs = [np.asarray(x0, dtype=float)]
        us = [np.asarray(feedback(xs[0]), dtype=float)]
        x = xs[0]

        def f(y: np.ndarray) -> np.ndarray:
            return self.xdot(y, feedback(y))

        for k in range(steps):
            x = _rk4_step(f, x, dt)
            xs.append(x)
            us.append(np.asarray(feedback(x), dtype=float))
            if not np.all(np.isfinite(x)):
                break
            if stop is not None and stop(k + 1, x):
                break
        return np.array(xs), np.array(us)


def _rk4_step(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, dt: float) -> np.ndarray:
    """One classical RK4 step of length dt [s] of x' = f(x) (numeric; the planner's symbolic RK4
    is :func:`planner.ocp.integrators.rk4`)."""
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
