"""The rewinding method of book section 3.2.

Start epsilon away from the target equilibrium (upright), let the robot fall under artificial
friction on its active joints, tau_a = -mu v_a, until it settles near the start state
(hanging); this takes t_d(mu). Reversing time and velocities,

    x_u(t) = [q_d(t_d - t), -v_d(t_d - t)],   u_u(t) = u_d(t_d - t) = +mu v_a,u(t)   (3.79),

is an exact solution of the (undamped) dynamics that swings the robot up: a dynamically feasible
warm start, and the book's own swing-up. The book picks mu by a 1-D sweep minimizing t_d. An
independent check found t_d(mu) very irregular, so :func:`rewinding` searches mu globally
(a fine grid, then a bounded scalar refinement around the best grid points; the grid's range from
the robot unless the file gives it, :func:`mu_range`) and says which definition of t_d it used:

- ``first_entry``: the first time the state enters the settling set (3.78);
- ``stay``: the time after which the state never leaves it (within ``max_time``);
- ``angles``: the first time the angles alone enter it.

With joint damping or friction the time reversal is no longer exact (reversed damping would
inject energy); the result says so (``exact``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from ..angles import wrap
from ..errors import ProblemError
from ..ocp.guess import from_trajectory
from ..problem import ANGLE_TOLERANCE, RewindingSpec
from ..robot import Robot
from ..sim.plant import Plant
from ..trajectory import Trajectory
from .base import GuessRequest, Provided, robot_content


@dataclass
class RewindingResult:
    """The best fall and its rewound trajectory."""

    mu: float
    """Friction coefficient [N m s/rad]."""
    t_d: float
    """Settling time of the fall [s] (duration of the rewound trajectory)."""
    definition: str
    """Which t_d: first_entry, stay, angles, or energy_fraction (nothing settled)."""
    settled: bool
    exact: bool
    """True when the robot has no joint damping or friction (time reversal is exact)."""
    trajectory: Trajectory
    """The rewound (swing-up) trajectory on [0, t_d]."""
    max_abs_u: np.ndarray
    """Peak |u| of the rewound feedforward per actuated joint [N m]."""
    mu_grid: np.ndarray
    t_d_grid: np.ndarray
    """t_d on the grid (inf where the fall did not settle within max_time or broke max_torque)."""
    evaluations: int

    def summary(self) -> dict:
        return {
            "mu": self.mu,
            "t_d": self.t_d,
            "definition": self.definition,
            "settled": self.settled,
            "exact": self.exact,
            "max_abs_u": self.max_abs_u.tolist(),
            "grid": {
                "mu_min": float(self.mu_grid[0]),
                "mu_max": float(self.mu_grid[-1]),
                "points": len(self.mu_grid),
            },
            "evaluations": self.evaluations,
        }


def _per_joint(value, robot: Robot, field: str) -> np.ndarray:
    """A settling half-width per joint: a number for every joint, or one value per joint; the
    default angle list (book (3.78), two joints) gives its second value to every joint after the
    first on a longer arm.

    Raises:
        ProblemError: a list of another length than the robot's joints, naming the field.
    """
    values = np.atleast_1d(np.asarray(value, dtype=float))
    nq = robot.nq
    if values.size == 1:
        return np.full(nq, values[0])
    if field == "angle_tolerance" and list(value) == ANGLE_TOLERANCE and nq > 2:
        return np.concatenate([values, np.full(nq - 2, values[1])])
    if values.size != nq:
        raise ProblemError(
            f"initial_guess.rewinding.{field}: expected one value or {nq} (one per joint of "
            f"{robot.joint_names}), got {values.size}"
        )
    return values


class _Fall:
    """Falls from x_eps under tau_a = -mu v_a, with settling tests around x_bottom."""

    def __init__(self, robot: Robot, x_eps: np.ndarray, x_bottom: np.ndarray, spec: RewindingSpec) -> None:
        self.robot = robot
        self.plant = Plant(robot)
        self.x_eps = x_eps
        self.spec = spec
        nq = robot.nq
        self.q_bottom = x_bottom[:nq]
        self.tol_q = _per_joint(spec.angle_tolerance, robot, "angle_tolerance")
        self.tol_v = _per_joint(spec.velocity_tolerance, robot, "velocity_tolerance")
        self.steps = int(math.ceil(spec.max_time / spec.step))
        self.evaluations = 0
        self.e_bottom = robot.energy(self.q_bottom, np.zeros(nq))
        self.e_top = robot.energy(x_eps[:nq], x_eps[nq:])

    def inside(self, x: np.ndarray, angles_only: bool = False) -> bool:
        nq = self.robot.nq
        ok = np.all(np.abs(wrap(x[:nq] - self.q_bottom)) < self.tol_q)
        return bool(ok and (angles_only or np.all(np.abs(x[nq:]) < self.tol_v)))

    def simulate(self, mu: float, definition: str) -> tuple[np.ndarray, np.ndarray]:
        """States and torques of the fall (numeric Pinocchio plant, RK4 in C++)."""
        self.evaluations += 1
        robot, nq = self.robot, self.robot.nq
        K = np.zeros((robot.nu, 2 * nq))
        K[np.arange(robot.nu), nq + robot.actuated_v] = mu  # tau_a = -mu v_a
        stop = {
            "first_entry": "enter",
            "angles": "enter_angles",
            "stay": "never",
            "energy_fraction": "energy",
        }[definition]
        threshold = self.e_bottom + self.spec.fallback_energy_fraction * (self.e_top - self.e_bottom)
        xs = self.plant.rollout_linear_feedback(
            self.x_eps,
            K,
            self.spec.step,
            self.steps,
            stop=stop,
            center=np.concatenate([self.q_bottom, np.zeros(nq)]),
            tolerance=np.concatenate([self.tol_q, self.tol_v]),
            energy_threshold=threshold,
        )
        return xs, -xs @ K.T

    def settling_time(self, xs: np.ndarray, us: np.ndarray, definition: str) -> float:
        spec = self.spec
        if spec.max_torque is not None and us.size and np.max(np.abs(us)) > spec.max_torque:
            return math.inf
        if not np.all(np.isfinite(xs[-1])):
            return math.inf
        n = len(xs) - 1
        if definition == "stay":
            inside = np.array([self.inside(x) for x in xs])
            if not inside[-1]:
                return math.inf
            outside = np.flatnonzero(~inside)
            first = 0 if len(outside) == 0 else outside[-1] + 1
            return first * spec.step
        if definition in ("first_entry", "angles"):
            return n * spec.step if self.inside(xs[-1], definition == "angles") else math.inf
        # energy_fraction
        threshold = self.e_bottom + spec.fallback_energy_fraction * (self.e_top - self.e_bottom)
        return (
            n * spec.step
            if self.robot.energy(xs[-1][: self.robot.nq], xs[-1][self.robot.nq :]) <= threshold
            else math.inf
        )

    def t_d(self, mu: float, definition: str) -> float:
        xs, us = self.simulate(mu, definition)
        return self.settling_time(xs, us, definition)


MU_RANGE = (0.02, 1.0)
"""The default friction range, as multiples of the robot's mu_s (:func:`mu_range`)."""
MU_POINTS = 80
"""Grid steps over the range when ``mu_step`` is not given."""


def mu_range(robot: Robot, fall: _Fall, spec: RewindingSpec) -> dict:
    """``mu_min``, ``mu_max``, ``mu_step`` of the search: the file's, else from the robot's
    mu_s = |E_top - E_bottom| / (2 pi omega n_a) [N m s/rad], the friction that dissipates the
    fall's energy in one period 2 pi / omega of the slowest oscillation about the bottom state at
    a swing of 1 rad (power mu (omega x 1 rad)^2 on each of the n_a actuated joints); omega = 1 rad/s
    where nothing restores the arm. Book 3.2's Acrobot: mu_s = 0.0112, its printed mu 0.00182.

    Raises:
        ProblemError: a range that is empty once the defaults are filled in.
    """
    omega = robot.slowest_frequency(fall.q_bottom) or 1.0
    scale = abs(fall.e_top - fall.e_bottom) / (2 * math.pi * omega * max(1, len(robot.actuated_v)))
    scale = max(scale, 1e-9)
    lo = spec.mu_min if spec.mu_min is not None else MU_RANGE[0] * scale
    hi = spec.mu_max if spec.mu_max is not None else MU_RANGE[1] * scale
    if not lo < hi:
        raise ProblemError(
            f"initial_guess.rewinding: mu_min {lo:.6g} must be below mu_max {hi:.6g} [N m s/rad] (the "
            f"default of the one not given is {MU_RANGE} x the robot's mu_s = {scale:.6g})"
        )
    step = spec.mu_step if spec.mu_step is not None else (hi - lo) / MU_POINTS
    return {"mu_min": float(lo), "mu_max": float(hi), "mu_step": float(step)}


def rewinding(robot: Robot, x_top: np.ndarray, x_bottom: np.ndarray, spec: RewindingSpec) -> RewindingResult:
    """Search mu for the fastest fall from near ``x_top`` into the settling set around
    ``x_bottom``, then rewind it (see the module docstring)."""
    joint = spec.joint_offset or robot.joint_names[0]
    x_eps = np.asarray(x_top, dtype=float).copy()
    x_eps[robot.v_index(joint)] += spec.epsilon
    fall = _Fall(robot, x_eps, np.asarray(x_bottom, dtype=float), spec)

    spec = spec.model_copy(update=mu_range(robot, fall, spec))
    grid = np.arange(spec.mu_min, spec.mu_max + 0.5 * spec.mu_step, spec.mu_step)
    definition = spec.settling
    values = np.array([fall.t_d(mu, definition) for mu in grid])
    settled = bool(np.isfinite(values).any())
    if not settled:
        definition = "energy_fraction"
        values = np.array([fall.t_d(mu, definition) for mu in grid])
    if not np.isfinite(values).any():
        best_mu = float(grid[0])
        best_t = math.inf
    else:
        order = np.argsort(values, kind="stable")
        best_mu, best_t = float(grid[order[0]]), float(values[order[0]])
        if spec.refine:
            for i in order[:3]:
                if not np.isfinite(values[i]):
                    continue
                lo = max(spec.mu_min, grid[i] - spec.mu_step)
                hi = min(spec.mu_max, grid[i] + spec.mu_step)
                seen: dict[float, float] = {}

                def objective(mu: float) -> float:
                    seen[mu] = fall.t_d(mu, definition)
                    return seen[mu] if np.isfinite(seen[mu]) else 1e6

                minimize_scalar(
                    objective,
                    bounds=(lo, hi),
                    method="bounded",
                    options={"xatol": spec.mu_step / 50, "maxiter": 12},
                )
                for mu, t in seen.items():
                    if t < best_t:
                        best_mu, best_t = float(mu), float(t)
    xs, us = fall.simulate(best_mu, definition)
    if definition == "stay" and np.isfinite(best_t):
        xs, us = xs[: int(round(best_t / spec.step)) + 1], us[: int(round(best_t / spec.step)) + 1]
    if not np.isfinite(best_t):
        best_t = (len(xs) - 1) * spec.step
    trajectory = _rewind(robot, fall.plant, xs, us, spec.step)
    passive_free = all(p.damping == 0 and p.friction == 0 for p in robot.joints.values())
    return RewindingResult(
        mu=best_mu,
        t_d=float(best_t),
        definition=definition,
        settled=settled,
        exact=passive_free,
        trajectory=trajectory,
        max_abs_u=np.max(np.abs(us), axis=0) if us.size else np.zeros(robot.nu),
        mu_grid=grid,
        t_d_grid=values,
        evaluations=fall.evaluations,
    )


def _rewind(robot: Robot, plant: Plant, xs: np.ndarray, us: np.ndarray, dt: float) -> Trajectory:
    """x_u(t) = R x_d(t_d - t), u_u(t) = u_d(t_d - t); accelerations are even under reversal."""
    nq = robot.nq
    n = len(xs)
    t = dt * np.arange(n)
    accelerations = np.array([plant.xdot(x, u)[nq:] for x, u in zip(xs, us)])
    xs_up = xs[::-1].copy()
    xs_up[:, nq:] *= -1
    return Trajectory.of_robot(robot, t, xs_up[:, :nq], xs_up[:, nq:], accelerations[::-1], us[::-1])


_SEARCHED: dict[tuple, RewindingResult] = {}
"""The searches of this process by their inputs (the robot's physical content, the two states,
the rewinding settings), at most :data:`_KEPT`: the search is a deterministic sweep of ~100
simulations (about 20 s of CPU on book 3.2) that does not depend on the transcription, so a
study of the same problem on several meshes runs it once."""
_KEPT = 4


def _search(request: GuessRequest) -> RewindingResult:
    spec, task = request.problem.initial_guess.rewinding, request.task
    key = (
        robot_content(task.robot),
        np.asarray(task.xT_guess, dtype=float).tobytes(),
        np.asarray(task.x0_guess, dtype=float).tobytes(),
        spec.model_dump_json(),
    )
    if key in _SEARCHED:
        request.log("rewinding: the search of these inputs was run before in this process; reused")
        return _SEARCHED[key]
    request.log("rewinding: searching the friction coefficient mu ...")
    rewound = rewinding(task.robot, task.xT_guess, task.x0_guess, spec)
    if len(_SEARCHED) >= _KEPT:
        _SEARCHED.pop(next(iter(_SEARCHED)))
    _SEARCHED[key] = rewound
    return rewound


def provide(request: GuessRequest) -> Provided:
    """The rewound swing-up as the guess; with ``torque_bound`` its peak |u| bounds the OCP. The
    search runs once per set of inputs in a process (:data:`_SEARCHED`)."""
    spec = request.problem.initial_guess.rewinding
    task = request.task
    rewound = _search(request)
    request.log(
        f"rewinding: mu = {rewound.mu:.6g} N m s/rad, t_d = {rewound.t_d:.4g} s ({rewound.definition})"
    )
    guess = from_trajectory(rewound.trajectory, task.ocp.nu, "rewinding")
    ocp = task.ocp
    if ocp.T is None and not ocp.T_bounds[0] <= guess.T <= ocp.T_bounds[1]:
        guess.T = float(np.clip(guess.T, *ocp.T_bounds))
    bound = rewound.max_abs_u.copy() if spec.torque_bound else None
    return Provided([guess], torque_bound=bound, record={"rewinding": rewound})
