"""Closed-loop simulation: the numeric Pinocchio plant at a plant rate, a controller sampled at
its own rate (zero-order hold), and the plant-only perturbations of :mod:`.perturbations`.

Two integrators: fixed-step RK4 at the plant rate (default 1 kHz), in C++ (``pinocchio::aba``);
and, for reference runs, SciPy's adaptive DOP853 between control samples.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SimulationError
from ..robot import Robot
from ..trajectory import Trajectory
from .perturbations import Perturbations


@dataclass
class SimulationResult:
    """A closed-loop run: the true trajectory, what the controller saw and commanded, its log."""

    trajectory: Trajectory
    t: np.ndarray
    x: np.ndarray
    """True states at the plant steps (rows)."""
    measured: np.ndarray
    """States the controller saw, at the control samples (rows)."""
    t_control: np.ndarray
    commanded: np.ndarray
    """Controller outputs at the control samples, before delay and saturation."""
    applied: np.ndarray
    """Torques applied at the plant steps, after delay and saturation."""
    status: str
    """``ok``, or ``diverged`` (state not finite or above ``max_state``)."""
    message: str
    controller_log: list[dict] = field(default_factory=list)
    seed: int = 0

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def final_state(self) -> np.ndarray:
        return self.x[-1]


def _plant(robot: Robot, perturbations: Perturbations):
    """The C++ plant, with the perturbed inertias, springs and rotors and the extra friction."""
    from ..sim.plant import Plant

    compiled = Plant(robot).compiled()
    names = robot.joint_names
    model = perturbations.scaled_model(robot.model)
    theta = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)])
    compiled.set_inertial_parameters(theta)
    compiled.set_armature(np.asarray(model.armature, dtype=float))
    p = robot.passive_parameters()
    compiled.set_passive(
        p["stiffness"] * perturbations.joint_factors(names)[0],
        p["rest"],
        p["damping"] + perturbations.per_joint(perturbations.extra_damping, names, "extra_damping"),
        p["friction"] + perturbations.per_joint(perturbations.extra_friction, names, "extra_friction"),
        p["sharpness"],
    )
    return compiled


def loop_grid(duration: float, plant_dt: float, control_dt: float | None) -> tuple[int, int]:
    """(plant steps per control sample, plant steps) of a run of ``duration`` [s].

    Raises:
        SimulationError: control_dt is not a whole multiple of plant_dt.
    """
    control_dt = control_dt or plant_dt
    ratio = control_dt / plant_dt
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise SimulationError(
            f"control_dt ({control_dt} s) must be a whole multiple of plant_dt ({plant_dt} s)"
        )
    return int(round(ratio)), int(round(duration / plant_dt))


def loop_setup(robot: Robot, perturbations: Perturbations):
    """The loop's perturbations as arrays, validated: (saturation limits [N m] (nu), measurement
    noise amplitudes (nx) or None, impulses [(t_start, t_end, torque (nv))], torque-noise windows
    [(t0, t1, amplitude, joint mask (nv))])."""
    nq, nv = robot.nq, robot.nv
    names = robot.joint_names
    limits = np.asarray(robot.effort_limit, dtype=float).copy()
    if perturbations.saturation is not None:
        for joint, value in perturbations.saturation.items():
            if joint not in robot.actuated:
                raise SimulationError(f"saturation: '{joint}' is not an actuated joint {robot.actuated}")
            limits[robot.actuated.index(joint)] = value
    noise = perturbations.measurement_noise
    amp = None
    if noise is not None:
        q_amp = np.broadcast_to(np.asarray(noise.q, dtype=float), (nq,))
        v_amp = np.broadcast_to(np.asarray(noise.v, dtype=float), (nv,))
        amp = np.concatenate([q_amp, v_amp])
    impulses = [
        (imp.t, imp.t + imp.duration, np.asarray(imp.torque, dtype=float)) for imp in perturbations.impulses
    ]
    for _, _, torque in impulses:
        if torque.shape != (nv,):
            raise SimulationError(f"impulse torque: expected {nv} values (one per joint), got {torque.shape}")
    windows = []
    for w in perturbations.torque_noise:
        mask = np.zeros(nv)
        for j in w.joints or names:
            if j not in names:
                raise SimulationError(f"torque noise: unknown joint '{j}'")
            mask[names.index(j)] = 1.0
        windows.append((w.t0, w.t1, w.amplitude, mask))
    return limits, amp, impulses, windows


# Longer than 80 lines: the loop that applies saturation, noise, delays, impulses and windows in
# order; with rk4 the loops of .compiled run instead unless compiled=False (they reproduce it).
def simulate(
    robot: Robot,
    controller,
    x0: np.ndarray,
    duration: float,
    *,
    plant_dt: float = 1e-3,
    control_dt: float | None = None,
    perturbations: Perturbations | None = None,
    method: str = "rk4",
    seed: int = 0,
    t0: float = 0.0,
    max_state: float = 1e4,
    rtol: float = 1e-10,
    compiled: bool | None = None,
) -> SimulationResult:
    """Run ``controller`` on the numeric plant for ``duration`` [s] from ``x0``.

    Args:
        plant_dt: plant step [s] (RK4), or the output step of DOP853.
        control_dt: controller period [s], a whole multiple of plant_dt (default: plant_dt).
        method: ``rk4`` (fixed step) or ``dop853`` (adaptive, tolerance ``rtol``).
        seed: seeds the measurement and torque noise.
        max_state: |x| above this (or a NaN) stops the run with status ``diverged``.
        compiled: the controller's law in C++ (:mod:`.compiled`). Default (None), with rk4: the
            whole loop in C++ for a schedule of linear feedback (``linear_schedule``), else the
            loop in C++ calling the Python controller once per control sample (the same run as
            the Python loop, without its per-step Python); dop853 keeps the Python loop.
            ``False`` forces the Python loop; ``True`` the compiled law, a SimulationError where
            there is none.
    """
    perturbations = perturbations or Perturbations()
    if method not in ("rk4", "dop853"):
        raise SimulationError(f"unknown integrator {method!r}; expected rk4 or dop853")
    every, steps = loop_grid(duration, plant_dt, control_dt)
    if method == "rk4" and compiled is not False:
        from .compiled import has_linear_schedule, simulate_compiled

        if compiled is None or has_linear_schedule(controller):
            return simulate_compiled(
                robot, controller, x0, t0, plant_dt, every, steps, perturbations, seed, max_state, duration
            )
    if compiled:
        raise SimulationError(
            f"compiled=True: the controller {type(controller).__name__} is not a schedule of linear "
            f"feedback (no linear_schedule) or the integrator {method!r} is not rk4"
        )
    nv, nu = robot.nv, robot.nu
    rng = np.random.default_rng(seed)
    plant = _plant(robot, perturbations)

    limits, amp, impulses, windows = loop_setup(robot, perturbations)
    noise = perturbations.measurement_noise
    x = np.asarray(x0, dtype=float).copy()
    controller.reset(t0, x.copy())
    queue: deque = deque([np.zeros(nu)] * perturbations.delay)
    ts, xs, applied_log = [t0], [x.copy()], []
    t_ctrl, measured_log, commanded_log = [], [], []
    u = np.zeros(nu)
    tau_noise = np.zeros(nv)
    status, message = "ok", f"simulated {duration:g} s"
    zero = np.zeros(nv)
    lower = -limits
    # The arrays the loop keeps are never changed in place (every step makes new ones), so the
    # logs take them without copies; the divergence test is one comparison (False for NaN).
    for k in range(steps):
        t = t0 + k * plant_dt
        if k % every == 0:
            measured = x.copy()
            if noise is not None:
                draw = (
                    rng.uniform(-1.0, 1.0, x.shape)
                    if noise.kind == "uniform"
                    else rng.standard_normal(x.shape)
                )
                measured = measured + amp * draw
            command = np.asarray(controller(t, measured), dtype=float).reshape(nu)
            queue.append(command)
            u = np.minimum(np.maximum(queue.popleft(), lower), limits)  # np.clip's values
            t_ctrl.append(t)
            measured_log.append(measured)
            commanded_log.append(command)
            if windows:
                tau_noise = zero.copy()
                for a, b, amplitude, mask in windows:
                    if a <= t < b:
                        tau_noise = tau_noise + amplitude * mask * rng.uniform(-1.0, 1.0, nv)
        tau_extra = tau_noise
        for a, b, torque in impulses:
            if a <= t < b:
                tau_extra = tau_extra + torque
        if method == "rk4":
            x = np.asarray(plant.step(x, u, tau_extra, plant_dt))
        else:
            sol = solve_ivp(
                lambda _t, z: np.asarray(plant.xdot_extra(z, u, tau_extra)),
                (t, t + plant_dt),
                x,
                method="DOP853",
                rtol=rtol,
                atol=rtol,
            )
            x = sol.y[:, -1].copy()
        applied_log.append(u)
        ts.append(t + plant_dt)
        xs.append(x)
        if not np.abs(x).max() <= max_state:
            status = "diverged"
            message = f"the state left |x| <= {max_state:g} (or became NaN) at t = {t + plant_dt:.6g} s"
            break
    applied_log.append(u.copy())
    t_arr, x_arr, applied = np.array(ts), np.array(xs), np.array(applied_log)
    finite = np.all(np.isfinite(x_arr), axis=1)
    t_arr, x_arr, applied = t_arr[finite], x_arr[finite], applied[finite]
    trajectory = _closed_loop_trajectory(robot, plant, t_arr, x_arr, applied)
    return SimulationResult(
        trajectory=trajectory,
        t=t_arr,
        x=x_arr,
        measured=np.array(measured_log),
        t_control=np.array(t_ctrl),
        commanded=np.array(commanded_log),
        applied=applied,
        status=status,
        message=message,
        controller_log=controller.log.rows() if hasattr(controller, "log") else [],
        seed=seed,
    )


def _closed_loop_trajectory(robot: Robot, plant, t, x, u, acc=None) -> Trajectory:
    """The run as a Trajectory; acc [rad/s^2] (rows) = the plant's ddq at (x, u), computed here
    when not given. tau = B u + tau_passive of the robot's own model (not the perturbed one)."""
    nq = robot.nq
    if acc is None:
        acc = np.array([np.asarray(plant.xdot(xi, ui))[nq:] for xi, ui in zip(x, u, strict=True)])
    if len(t) < 2:
        t = np.array([t[0], t[0] + 1e-9])
        x, u, acc = (np.vstack([m[0], m[0]]) for m in (x, u, acc))
    tau = u @ robot.B.T + robot.passive_torque_numeric(x[:, :nq], x[:, nq:])
    return Trajectory.of_robot(
        robot, t, x[:, :nq], x[:, nq:], acc, u, tau=tau, passive_torque=False, control_hold=True
    )


def energy_drift(robot: Robot, x0: np.ndarray, duration: float, dt: float) -> float:
    """Largest relative change of the total energy of the unforced plant over ``duration`` with
    RK4 at step dt: max |E(t) - E(0)| / max(|E(0)|, max kinetic-potential exchange)."""
    from ..control.feedforward import Zero

    result = simulate(robot, Zero(robot.nu), x0, duration, plant_dt=dt)
    energies = np.array([robot.energy(xi[: robot.nq], xi[robot.nq :]) for xi in result.x])
    scale = max(abs(energies[0]), float(np.ptp(energies)), 1e-12)
    return float(np.max(np.abs(energies - energies[0])) / scale) if math.isfinite(scale) else math.inf
