"""Closed-loop simulation of an arm whose passive joints have friction brakes.

A brake j clamps with a capacity c_j(t) in [0, brake_torque_j] that the controller commands
(``controller.brake_command(t, x)``; released where it has none). The plant is the numeric
Pinocchio model (``pin.aba``, ``pin.computeMinverse``) with stick-slip friction:

- **stuck** (the joint at rest with its brake clamped): the joint is locked, a = a_free + M^-1 S
  lambda with the lock torque lambda (a_j = 0); it stays stuck while |lambda_j| <= c_j, the
  torque shown in the log, else it slips;
- **slipping** (the joint moving, or the lock asks more than c_j): the brake torque is
  -c_j sign(v_j) (sign(a_free,j) from rest), held over the step; a joint whose velocity changes
  sign within a step is stopped at its end (v_j = 0) and sticks if the capacity holds it.

Fixed-step classical RK4 at the plant rate; the controller is sampled at its own rate (zero-order
hold), as :func:`planner.sim.simulate`. Perturbations: body scaling, extra damping and friction,
measurement noise, torque impulses and noise windows, saturation (a control delay is refused).
This loop runs in Python: the C++ loops of :mod:`planner.sim.compiled` have no brakes.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import SimulationError
from ..robot import Robot
from ..trajectory import Trajectory
from .perturbations import Perturbations
from .simulate import SimulationResult, loop_grid, loop_setup

STICK_SPEED = 1e-9
"""|v| [rad/s] at or below which a braked joint counts as at rest."""


class BrakedPlant:
    """x' of the arm with its brakes in a given state (see the module docstring)."""

    def __init__(self, robot: Robot, brake_v: list[int], perturbations: Perturbations) -> None:
        self.robot = robot
        self.model = perturbations.scaled_model(robot.model)
        self.data = self.model.createData()
        self.nq = robot.nq
        self.brake_v = list(brake_v)
        names = robot.joint_names
        p = robot.passive_parameters()
        self._damping = p["damping"] + perturbations.per_joint(
            perturbations.extra_damping, names, "extra_damping"
        )
        self._friction = p["friction"] + perturbations.per_joint(
            perturbations.extra_friction, names, "extra_friction"
        )
        self._stiffness = p["stiffness"] * perturbations.joint_factors(names)[0]
        self._rest, self._sharpness = p["rest"], p["sharpness"]

    def _tau(self, q: np.ndarray, v: np.ndarray, u: np.ndarray, extra: np.ndarray) -> np.ndarray:
        passive = (
            -self._stiffness * (q - self._rest)
            - self._damping * v
            - self._friction * np.tanh(self._sharpness * v)
        )
        return self.robot.B @ u + passive + extra

    def accelerations(
        self, x: np.ndarray, u: np.ndarray, extra: np.ndarray, stuck: np.ndarray, slip: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(ddq, brake torques [N m]): ``stuck`` brakes lock their joints, the others apply
        ``slip`` (their torque, one per brake)."""
        q, v = x[: self.nq], x[self.nq :]
        brake = np.where(stuck, 0.0, slip)
        tau = self._tau(q, v, u, extra)
        tau[self.brake_v] += brake
        a = pin.aba(self.model, self.data, q, v, tau).copy()
        if stuck.any():
            Minv = pin.computeMinverse(self.model, self.data, q)
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
            held = [self.brake_v[i] for i in np.flatnonzero(stuck)]
            lam = np.linalg.solve(Minv[np.ix_(held, held)], -a[held])
            a = a + Minv[:, held] @ lam
            a[held] = 0.0
            brake[np.flatnonzero(stuck)] = lam
        return a, brake

    def step(
        self, x: np.ndarray, u: np.ndarray, extra: np.ndarray, stuck: np.ndarray, slip: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step with the brakes' state held: (x after dt, the brake torques at x)."""

        def f(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            a, brake = self.accelerations(y, u, extra, stuck, slip)
            v = y[self.nq :].copy()
            v[[self.brake_v[i] for i in np.flatnonzero(stuck)]] = 0.0
            return np.r_[v, a], brake

        k1, brake = f(x)
        k2 = f(x + 0.5 * dt * k1)[0]
        k3 = f(x + 0.5 * dt * k2)[0]
        k4 = f(x + dt * k3)[0]
        return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), brake


# Longer than 80 lines: the loop of planner.sim.simulate (saturation, noise, impulses) with the
# brakes' stick-slip state between its steps.
def simulate_braked(
    robot: Robot,
    brakes: list[str],
    limits: np.ndarray,
    controller,
    x0: np.ndarray,
    duration: float,
    *,
    plant_dt: float = 1e-3,
    control_dt: float | None = None,
    perturbations: Perturbations | None = None,
    seed: int = 0,
    max_state: float = 1e4,
) -> SimulationResult:
    """Run ``controller`` (``u = controller(t, x)``, capacities ``controller.brake_command(t, x)``
    [N m], clipped to [0, limits]) on the braked plant for ``duration`` [s] from ``x0``. The
    result's trajectory carries the brake torques (``brake_<joint>``)."""
    perturbations = perturbations or Perturbations()
    if perturbations.delay:
        raise SimulationError("the braked plant has no control delay (perturbations.delay)")
    every, steps = loop_grid(duration, plant_dt, control_dt)
    names = robot.joint_names
    brake_v = [names.index(j) for j in brakes]
    limits = np.asarray(limits, dtype=float)
    plant = BrakedPlant(robot, brake_v, perturbations)
    saturation, amp, impulses, windows = loop_setup(robot, perturbations)
    rng = np.random.default_rng(seed)
    nq, nv, nb = robot.nq, robot.nv, len(brakes)
    x = np.asarray(x0, dtype=float).copy()
    controller.reset(0.0, x.copy())
    command = getattr(controller, "brake_command", None)
    stuck = np.zeros(nb, dtype=bool)
    u, capacity = np.zeros(robot.nu), np.zeros(nb)
    ts, xs, us, bs = [0.0], [x.copy()], [], []
    t_ctrl, measured_log, commanded_log = [], [], []
    status, message = "ok", f"simulated {duration:g} s"
    noise = perturbations.measurement_noise
    for k in range(steps):
        t = k * plant_dt
        if k % every == 0:
            measured = x.copy()
            if noise is not None:
                draw = (
                    rng.uniform(-1.0, 1.0, x.shape)
                    if noise.kind == "uniform"
                    else rng.standard_normal(x.shape)
                )
                measured = measured + amp * draw
            commanded = np.asarray(controller(t, measured), dtype=float).reshape(robot.nu)
            u = np.clip(commanded, -saturation, saturation)
            capacity = np.zeros(nb) if command is None else np.clip(command(t, measured), 0.0, limits)
            t_ctrl.append(t)
            measured_log.append(measured)
            commanded_log.append(commanded)
        extra = np.zeros(nv)
        for a, b, amplitude, mask in windows:
            if a <= t < b:
                extra = extra + amplitude * mask * rng.uniform(-1.0, 1.0, nv)
        for a, b, torque in impulses:
            if a <= t < b:
                extra = extra + torque
        v_b = x[nq:][brake_v]
        stuck = stuck & (capacity > 0)
        stuck |= (np.abs(v_b) <= STICK_SPEED) & (capacity > 0)
        if stuck.any():  # does each lock hold?
            _, lock = plant.accelerations(x, u, extra, stuck, np.zeros(nb))
            stuck &= np.abs(lock) <= capacity
        direction = np.sign(v_b)
        at_rest = np.abs(v_b) <= STICK_SPEED
        if at_rest.any():  # from rest, a slipping brake opposes the free acceleration
            free_a, _ = plant.accelerations(x, u, extra, np.zeros(nb, bool), np.zeros(nb))
            direction = np.where(at_rest, np.sign(free_a[brake_v]), direction)
        slip = -capacity * direction
        x_new, brake = plant.step(x, u, extra, stuck, slip, plant_dt)
        crossed = (~stuck) & (capacity > 0) & (x_new[nq:][brake_v] * v_b < 0)
        for i in np.flatnonzero(crossed | stuck):
            x_new[nq + brake_v[i]] = 0.0
        stuck = stuck | crossed
        x = x_new
        us.append(u)
        bs.append(brake)
        ts.append(t + plant_dt)
        xs.append(x.copy())
        if not np.abs(x).max() <= max_state:
            status = "diverged"
            message = f"the state left |x| <= {max_state:g} (or became NaN) at t = {t + plant_dt:.6g} s"
            break
    us.append(u)
    bs.append(bs[-1] if bs else np.zeros(nb))
    t_arr, x_arr = np.array(ts), np.array(xs)
    u_arr, b_arr = np.array(us), np.array(bs)
    finite = np.all(np.isfinite(x_arr), axis=1)
    t_arr, x_arr, u_arr, b_arr = t_arr[finite], x_arr[finite], u_arr[finite], b_arr[finite]
    acc = np.array(
        [
            plant.accelerations(xi, ui, np.zeros(nv), np.zeros(nb, bool), bi)[0]
            for xi, ui, bi in zip(x_arr, u_arr, b_arr, strict=True)
        ]
    )
    tau = u_arr @ robot.B.T + robot.passive_torque_numeric(x_arr[:, :nq], x_arr[:, nq:])
    tau[:, brake_v] += b_arr
    trajectory = Trajectory.from_samples(
        t_arr,
        x_arr[:, :nq],
        x_arr[:, nq:],
        acc,
        u_arr,
        tau=tau,
        joint_names=names,
        actuated=robot.actuated,
        B=robot.B,
        control_hold=True,
        brakes=brakes,
        brake=b_arr,
    )
    return SimulationResult(
        trajectory=trajectory,
        t=t_arr,
        x=x_arr,
        measured=np.array(measured_log),
        t_control=np.array(t_ctrl),
        commanded=np.array(commanded_log),
        applied=u_arr,
        status=status,
        message=message,
        controller_log=controller.log.rows() if hasattr(controller, "log") else [],
        seed=seed,
    )
