"""The check itself: a trajectory's samples against the problem and the numeric plant.

Everything here is independent of the planner's transcription and its polynomials: the samples
are interpolated afresh with SciPy splines, the dynamics are Pinocchio's (``pin.rnea`` for the
residual, ``Robot.forward_dynamics_numeric`` = ``pin.aba`` with the passive forces for the
re-simulation), and the boundary values and limits come straight from the problem file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from ..errors import InputError, ProblemError, RobotError
from ..problem import Problem
from ..robot import Robot
from ..tasks import load_robot
from ..tasks.boundary import boundary_entries
from ..tasks.build import path_bounds
from ..tasks.entries import StateBound, parse_entries
from ..trajectory import Trajectory
from .samples import FileSamples, read_samples, samples_of_trajectory


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of :func:`check`, in one place (SI units).

    Measured on the shipped plans (1 ms samples, as ``planner solve`` writes them) before they
    were chosen; the figures are in the field docstrings.
    """

    passive_residual: float = 2e-2
    """max |rnea(q, v, a) - tau_passive(q, v)| on the passive joints, at the samples and midway
    between them [N m]. ``a`` is the derivative of a not-a-knot cubic spline of the sampled v, so
    it carries the spline's O(h^2) error and rings where the plan's piecewise-constant torque
    jumps: measured 5.4e-5 N m on the Spong swing-up, 5.0e-3 N m on book 4.2 (at a torque
    switch, where the sampled v has a kink the spline smooths). Scaled with the robot's torques:
    the tolerance applied is this x max(1, largest finite effort limit / 10 N m) (a 588 N m arm
    measured 0.37 N m, 6e-4 of its limit)."""
    kinematics: float = 1e-5
    """max |q(t_i) - q(t_0) - int_{t_0}^{t_i} v dt| with v the cubic spline of the sampled v [rad]:
    do q and v agree, on the file's own time column? Measured below 1e-7 rad on the shipped plans;
    stretching the time column by 0.1 % gives about 1e-3 rad."""
    simulation: float = 1e-2
    """max over the horizon of |x_sim - x_file| / scale, componentwise (scale 1 + max |q| for
    angles, 1 + max |v| for velocities), for the re-simulation of the file's torques (linear
    between samples), open loop from the file's initial state with DOP853 (rtol = atol =
    1e-10). The swing-up is unstable: a difference grows like exp(lambda t), and a file sampled
    every 1 ms places the plan's torque switches only to within a sample, so the figure is
    not small even for a good plan. Measured: 3.1e-3 on the shipped Spong swing-up (2.74 s,
    bang-bang at 8 N m; 2.4e-2 if the samples are held instead), 1.9e-4 on book 4.2. The
    tolerance leaves a factor 3 over the Spong figure; it catches gross errors (wrong robot,
    wrong torques, a shifted time column), and ``simulation window`` catches local ones."""
    final_simulation: float = 1e-2
    """the same relative deviation at the final time (3.1e-3 Spong, 3.7e-6 book 4.2) [-]."""
    window: float = 0.05
    """restart period of ``simulation window`` [s]."""
    simulation_window: float = 5e-4
    """the same relative deviation, restarting the simulation from the file's state every
    ``window`` seconds, so that the instability's growth is bounded by exp(lambda window) and
    a local error is not hidden by (or blamed on) the horizon's length. Measured 1.4e-4 (Spong)
    and 1.9e-4 (book 4.2), both at a torque switch; one torque sample of either plan flipped
    in sign (|u| at its limit, 1 ms) gives 7.4e-4 to 8.7e-4 [-]."""
    boundary: float = 1e-6
    """fixed initial and final q and v of the problem (modulo 2 pi where ``wrap: true``), and
    their bounds [rad, rad/s]: the planner's NLP meets them to its tolerance (~1e-8)."""
    end_effector: float = 1e-6
    """final end-effector position against the problem's target or bounds [m]."""
    limits: float = 1e-6
    """torque [N m], velocity [rad/s] and position [rad] limits at the samples and midpoints."""
    horizon: float = 1e-9
    """t_0 = 0 and the horizon T against the problem's fixed T or [min, max] [s]."""


DEFAULT_TOLERANCES = Tolerances()


@dataclass(frozen=True)
class CheckItem:
    """One check: its figure (the worst value found) against its tolerance."""

    name: str
    figure: float
    tolerance: float
    unit: str
    where: str = ""
    """where the worst value was found (a time, a joint)."""

    @property
    def ok(self) -> bool:
        return bool(self.figure <= self.tolerance)

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "figure": self.figure,
            "tolerance": self.tolerance,
            "unit": self.unit,
            "where": self.where,
            "ok": self.ok,
        }


@dataclass(frozen=True)
class CheckReport:
    """The items of a check; ``ok`` when every one holds."""

    source: str
    samples: int
    items: list[CheckItem] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    """Checks that do not apply to this problem, and why."""

    @property
    def ok(self) -> bool:
        return all(item.ok for item in self.items)

    @property
    def failures(self) -> list[CheckItem]:
        return [item for item in self.items if not item.ok]

    def __getitem__(self, name: str) -> CheckItem:
        for item in self.items:
            if item.name == name:
                return item
        raise KeyError(name)

    def table(self) -> str:
        """A plain-text table, one line per item."""
        width = max(len(i.name) for i in self.items)
        lines = [f"check of {self.source} ({self.samples} samples)"]
        lines.append(f"{'check':<{width}}  {'figure':>10}  {'tolerance':>10}  unit      ok    where")
        for i in self.items:
            mark = "ok" if i.ok else "FAIL"
            figures = f"{i.figure:>10.3e}  {i.tolerance:>10.1e}  {i.unit:<8}"
            lines.append(f"{i.name:<{width}}  {figures}  {mark:<4}  {i.where}")
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def failure_lines(self) -> list[str]:
        """One line per failing check, naming it and by how much it fails."""
        return [
            f"{i.name}: {i.figure:.3e} {i.unit} > tolerance {i.tolerance:.1e} "
            f"({i.figure / i.tolerance:.3g}x){' at ' + i.where if i.where else ''}"
            for i in self.failures
        ]

    def as_dict(self) -> dict:
        return {
            "ok": self.ok,
            "source": self.source,
            "samples": self.samples,
            "items": [i.as_dict() for i in self.items],
            "notes": list(self.notes),
        }


def check(
    trajectory: Trajectory | str | Path,
    problem: Problem,
    *,
    robot: Robot | None = None,
    column_map: dict[str, str] | None = None,
    hold: str = "linear",
    simulate: bool = True,
    tolerances: Tolerances = DEFAULT_TOLERANCES,
) -> CheckReport:
    """Check a trajectory (a :class:`Trajectory` or a CSV file) against a problem.

    A :class:`Trajectory` is sampled as ``planner solve`` would write it (the problem's
    ``outputs.sample_period``, final time included), so the check sees what its CSV holds.

    Items (each with figure, tolerance, ok; see :class:`Tolerances` for the defaults and how
    they were chosen):

    - ``horizon``: t_0 = 0, and T = t_N - t_0 equals the problem's fixed T or lies in [min, max].
    - ``kinematics``: the sampled q equals the integral of the cubic spline of the sampled v.
    - ``passive residual``: ``pin.rnea(q, v, a)`` minus the passive forces on the passive joints,
      at every sample and midway between samples: q from the cubic Hermite spline of (q, v), v
      from a not-a-knot cubic spline of the sampled v, a its derivative.
    - ``simulation max`` / ``simulation final`` / ``simulation window``: the file's actuated
      torques (linear between samples with ``hold="linear"``, the default; held over each sample
      period with ``hold="zoh"``) applied open loop from the file's initial state to the numeric
      plant (``pin.aba`` with the passive forces) with ``solve_ivp(DOP853, rtol=atol=1e-10)``,
      sample interval by sample interval; the deviation from the file's states, relative to the
      state's scale, over the horizon, at its end, and restarting every ``window`` seconds.
      Linear is the default although the planner's torques are piecewise constant: the file
      samples them every 1 ms, off the mesh, and a linear ramp places each switch mid-sample
      (measured 8x smaller deviation on the Spong swing-up than holding).
    - ``initial state`` / ``final state``: the problem's fixed entries (modulo 2 pi with
      ``wrap: true``) and bounded entries.
    - ``end effector``: the final frame position against ``task.final.end_effector``.
    - ``torque limits``, ``velocity limits``, ``position limits``: at samples and midpoints.

    The problem's path constraints are the velocity and position limits (checked above); the only
    other one, the power split of an energy objective, binds the OCP's slack controls, which no
    trajectory file carries (a note says so).

    Args:
        robot: the problem's robot (default: loaded from the problem).
        column_map: canonical -> file column names (see :mod:`planner.checking.samples`).
        hold: ``"zoh"`` or ``"linear"``: how the torques act between samples.
        simulate: re-simulate (about 1-2 s per 1000 samples); without it the three simulation
            items are left out and a note says so.

    Raises:
        InputError: a missing file or column, joints that do not match the problem's robot, a
            bad problem.
    """
    if hold not in ("zoh", "linear"):
        raise InputError(f"check: hold must be 'zoh' or 'linear', got {hold!r}")
    robot = load_robot(problem) if robot is None else robot
    try:
        robot.require_nq_equals_nv("checking")
    except RobotError as exc:
        raise ProblemError(f"{problem.path or 'problem'}: {exc}") from None
    joints, actuated = list(robot.joint_names), list(robot.actuated)
    if isinstance(trajectory, Trajectory):
        s = samples_of_trajectory(
            trajectory, trajectory.uniform_times(float(problem.outputs.sample_period)), joints, actuated
        )
    else:
        s = read_samples(trajectory, joints, actuated, column_map)
    tol = tolerances
    items: list[CheckItem] = []
    notes: list[str] = []

    items.append(_horizon(s, problem, tol.horizon))
    q_spline = CubicHermiteSpline(s.t, s.q, s.v, axis=0)
    v_spline = CubicSpline(s.t, s.v, axis=0)
    items.append(_kinematics(s, v_spline, tol.kinematics))
    mid = 0.5 * (s.t[:-1] + s.t[1:])
    t_all = np.concatenate([s.t, mid])
    q_all, v_all, a_all = q_spline(t_all), v_spline(t_all), v_spline(t_all, 1)
    if len(robot.passive_v):
        scale = max(
            1.0, float(np.max(robot.effort_limit[np.isfinite(robot.effort_limit)], initial=0.0)) / 10.0
        )
        items.append(_passive_residual(robot, t_all, q_all, v_all, a_all, tol.passive_residual * scale))
    else:
        notes.append("passive residual: the robot has no passive joint")
    if simulate:
        items += _simulation(robot, s, hold, tol)
    else:
        notes.append("simulation: not run (simulate=False)")
    initial, final = boundary_entries(problem, joints)
    items.append(_boundary("initial state", initial, s.q[0], s.v[0], s.t[0], joints, tol.boundary))
    items.append(_boundary("final state", final, s.q[-1], s.v[-1], s.t[-1], joints, tol.boundary))
    ee = _end_effector(problem, robot, s, tol.end_effector)
    if ee is None:
        notes.append("end effector: the problem sets no end-effector target")
    else:
        items.append(ee)
    items += _limits(problem, robot, s, t_all, q_all, v_all, hold, tol.limits)
    if problem.objective.energy > 0:
        notes.append(
            "path constraint 'power' (energy objective) binds the OCP's slack controls: not in a file"
        )
    return CheckReport(source=s.source, samples=len(s.t), items=items, notes=notes)


# ---------------------------------------------------------------------------- the items
def _horizon(s: FileSamples, problem: Problem, tol: float) -> CheckItem:
    T = float(s.t[-1] - s.t[0])
    h = problem.horizon
    errors = {"t_0": abs(float(s.t[0]))}
    if h.free:
        errors["T"] = max(float(h.min) - T, T - float(h.max), 0.0)
        expected = f"in [{h.min:g}, {h.max:g}] s"
    else:
        errors["T"] = abs(T - float(h.T))
        expected = f"= {float(h.T):g} s"
    worst = max(errors, key=errors.get)
    return CheckItem(
        "horizon", errors[worst], tol, "s", f"{worst} (t_0 = {s.t[0]:g} s, T = {T:.6g} s {expected})"
    )


def _kinematics(s: FileSamples, v_spline: CubicSpline, tol: float) -> CheckItem:
    integral = v_spline.antiderivative()
    drift = np.abs(s.q - s.q[0] - (integral(s.t) - integral(s.t[0])))
    i, j = np.unravel_index(int(np.argmax(drift)), drift.shape)
    return CheckItem("kinematics", float(drift[i, j]), tol, "rad", f"t = {s.t[i]:.6g} s, joint {j + 1}")


def _passive_residual(robot: Robot, t, q, v, a, tol: float) -> CheckItem:
    data = robot.model.createData()
    passive = robot.passive_v
    worst, where = 0.0, ""
    for ti, qi, vi, ai in zip(t, q, v, a, strict=True):
        r = pin.rnea(robot.model, data, qi, vi, ai) - robot.passive_torque_numeric(qi, vi)
        r = np.abs(r[passive])
        k = int(np.argmax(r))
        if r[k] > worst:
            worst, where = float(r[k]), f"t = {ti:.6g} s, joint {robot.joint_names[passive[k]]}"
    return CheckItem("passive residual", worst, tol, "N m", where)


def _control(s: FileSamples, hold: str):
    """u(i, t) on the sample interval i: linear between its ends, or its first sample held."""
    if hold == "linear":
        return lambda i, t: s.u[i] + (s.u[i + 1] - s.u[i]) * ((t - s.t[i]) / (s.t[i + 1] - s.t[i]))
    return lambda i, t: s.u[i]


def _resimulate(robot: Robot, s: FileSamples, hold: str, window: float, offset: float = 0.0) -> np.ndarray:
    """States at the samples of the open-loop re-simulation, restarted from the file's state at
    the first sample at or after ``offset + k window`` (window inf: never); rows NaN after a
    failed integration. One ``solve_ivp`` call per sample interval: the torques have a kink
    (linear) or a jump (held) at every sample, which DOP853 must not step across (one call over
    a bang-bang stretch was measured 4x slower, its steps rejected at every kink)."""
    n = robot.nv
    control = _control(s, hold)
    x_file = np.hstack([s.q, s.v])
    sim = np.full_like(x_file, np.nan)
    restarts = {0}
    if np.isfinite(window):
        marks = s.t[0] + offset + window * np.arange(int((s.t[-1] - s.t[0]) / window) + 2)
        restarts |= set(np.searchsorted(s.t, marks - 1e-12).tolist())
    bounds = list(range(len(s.t)))

    x = x_file[0].copy()
    sim[0] = x
    for i, j in zip(bounds[:-1], bounds[1:], strict=True):
        if i in restarts:
            x = x_file[i].copy()

        def f(t, y, i=i):
            return np.concatenate([y[n:], robot.forward_dynamics_numeric(y[:n], y[n:], control(i, t))])

        sol = solve_ivp(f, (s.t[i], s.t[j]), x, method="DOP853", rtol=1e-10, atol=1e-10)
        if not sol.success:
            sim[i:] = np.nan
            break
        x = sol.y[:, -1]
        sim[j] = x
    return sim


def _simulation(robot: Robot, s: FileSamples, hold: str, tol: Tolerances) -> list[CheckItem]:
    n = robot.nv
    x_file = np.hstack([s.q, s.v])
    scale = np.r_[np.full(n, 1.0 + np.max(np.abs(s.q))), np.full(n, 1.0 + np.max(np.abs(s.v)))]
    names = [f"q_{j}" for j in robot.joint_names] + [f"v_{j}" for j in robot.joint_names]

    def deviation(window: float, offset: float = 0.0) -> np.ndarray:
        dev = np.abs(_resimulate(robot, s, hold, window, offset) - x_file) / scale
        return np.where(np.isfinite(dev), dev, np.inf)

    full = deviation(np.inf)
    windowed = np.maximum(deviation(tol.window), deviation(tol.window, 0.5 * tol.window))
    out = []
    for name, dev, limit, k in (
        ("simulation max", full, tol.simulation, None),
        ("simulation final", full, tol.final_simulation, len(s.t) - 1),
        ("simulation window", windowed, tol.simulation_window, None),
    ):
        k = int(np.argmax(np.max(dev, axis=1))) if k is None else k
        where = f"t = {s.t[k]:.6g} s, {names[int(np.argmax(dev[k]))]}"
        if name == "simulation max":
            where += f" ({hold}; scale 1 + max|q|, 1 + max|v|)"
        elif name == "simulation window":
            where += f" (restarts every {tol.window:g} s, two staggered sets)"
        out.append(CheckItem(name, float(np.max(dev[k])), limit, "rel", where))
    return out


def _angle_error(value: float, target: float) -> float:
    return abs((value - target + np.pi) % (2 * np.pi) - np.pi)


def _boundary(name: str, entries: list[StateBound], q, v, t, joints: list[str], tol: float) -> CheckItem:
    x = np.r_[q, v]
    n = len(joints)
    worst, where = 0.0, "no fixed entries"
    for i, e in enumerate(entries):
        label = f"{'q' if i < n else 'v'}_{joints[i % n]}"
        if e.value is not None:
            err = _angle_error(x[i], e.value) if e.wrap else abs(x[i] - e.value)
            expected = f"{e.value:g}" + (" mod 2 pi" if e.wrap else "")
        else:
            err = max(e.lower - x[i], x[i] - e.upper, 0.0)
            expected = f"in [{e.lower:g}, {e.upper:g}]"
        if err >= worst:
            worst, where = float(err), f"{label} = {x[i]:.9g} at t = {t:.6g} s, expected {expected}"
    return CheckItem(name, worst, tol, "rad|rad/s", where)


def _end_effector(problem: Problem, robot: Robot, s: FileSamples, tol: float) -> CheckItem | None:
    ee = problem.task.final.end_effector
    if ee is None:
        return None
    try:
        p, _ = robot.frame_placement_numeric(s.q[-1], ee.frame)
    except RobotError as exc:
        raise ProblemError(
            f"{problem.path or 'problem'}: field 'task.final.end_effector.frame': {exc}"
        ) from None
    entries = parse_entries(ee.position, ["x", "y", "z"], None, "task.final.end_effector.position")
    worst, where = 0.0, "no bounded coordinate"
    for axis, e, pi in zip("xyz", entries, p, strict=True):
        err = max(e.lower - pi, pi - e.upper, 0.0)
        if err >= worst and (np.isfinite(e.lower) or np.isfinite(e.upper)):
            expected = f"{e.value:g}" if e.value is not None else f"in [{e.lower:g}, {e.upper:g}]"
            worst, where = float(err), f"{ee.frame} {axis} = {pi:.9g} m, expected {expected}"
    return CheckItem("end effector", worst, tol, "m", where)


def _violation(name: str, t, values, lower, upper, labels, unit: str, tol: float) -> CheckItem:
    excess = np.maximum(values - upper, lower - values)
    excess = np.where(np.isfinite(excess), excess, 0.0) if np.all(np.isfinite(values)) else excess
    if excess.size == 0:
        return CheckItem(name, 0.0, tol, unit, "no limits")
    i, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    worst = max(float(excess[i, j]), 0.0)
    where = f"t = {t[i]:.6g} s, {labels[j]} = {values[i, j]:.6g}, limits [{lower[j]:g}, {upper[j]:g}]"
    return CheckItem(name, worst, tol, unit, where if worst > 0 else "within limits")


def _limits(problem, robot, s: FileSamples, t_all, q_all, v_all, hold: str, tol: float) -> list[CheckItem]:
    lower, upper = path_bounds(problem, robot)
    n = robot.nq
    u_all = s.u if hold == "zoh" else np.vstack([s.u, 0.5 * (s.u[:-1] + s.u[1:])])
    t_u = s.t if hold == "zoh" else t_all
    effort = robot.effort_limit
    return [
        _violation(
            "torque limits", t_u, u_all, -effort, effort, [f"u_{j}" for j in robot.actuated], "N m", tol
        ),
        _violation(
            "velocity limits",
            t_all,
            v_all,
            lower[n:],
            upper[n:],
            [f"v_{j}" for j in robot.joint_names],
            "rad/s",
            tol,
        ),
        _violation(
            "position limits",
            t_all,
            q_all,
            lower[:n],
            upper[:n],
            [f"q_{j}" for j in robot.joint_names],
            "rad",
            tol,
        ),
    ]
