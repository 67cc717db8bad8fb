"""The check itself: a trajectory's samples against the problem and the numeric plant.

Everything here is independent of the planner's transcription and its polynomials: the samples
are interpolated afresh with SciPy splines, the dynamics are Pinocchio's (``pin.rnea`` for the
residual, ``Robot.forward_dynamics_numeric`` = ``pin.aba`` with the passive forces for the
re-simulation), and the boundary values and limits come straight from the problem file.
"""

from __future__ import annotations

import dataclasses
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
from ..tasks.brakes import Brakes, brakes_of
from ..tasks.build import path_bounds
from ..tasks.entries import StateBound, parse_entries
from ..trajectory import Trajectory
from .clearance import clearances
from .samples import FileSamples, read_samples, samples_of_trajectory


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of :func:`check`, in one place (SI units).

    The kinematics and re-simulation tolerances are not numbers but rules: each follows from the
    file (its sample spacing, accelerations and torques) and the robot (its time scale, its
    growth rate along the file), so that one rule holds from a 0.2 m / 0.3 kg arm to a 2 m / 20 kg
    one. The factors below were measured on the shipped plans and the zoo's fast robots (1 ms
    samples, as ``planner solve`` writes them); the figures are in the field docstrings.
    """

    passive_residual: float = 2e-2
    """max |rnea(q, v, a) - tau_passive(q, v)| on the passive joints, at the samples and midway
    between them [N m]. ``a`` is the derivative of a not-a-knot cubic spline of the sampled v, so
    it carries the spline's O(h^2) error and rings where the plan's piecewise-constant torque
    jumps: measured 5.4e-5 N m on the Spong swing-up, 5.0e-3 N m on book 4.2 (at a torque
    switch, where the sampled v has a kink the spline smooths). Scaled with the robot's torques:
    the tolerance applied is this x max(1, largest finite effort limit / 10 N m) (a 588 N m arm
    measured 0.37 N m, 6e-4 of its limit)."""
    kinematics_factor: float = 1.0
    """``kinematics`` compares q(t_i) - q(t_0) with int_{t_0}^{t_i} v dt, v the not-a-knot cubic
    spline of the sampled v [rad]. Its error in a good file is the quadrature error of the sampled
    velocity, which grows with the sample spacing h and the accelerations (kinks in v where the
    torque switches). The rule estimates it by a second, coarser quadrature: the tolerance is this
    factor x max_i |cubic(t_i) - trapezoid(t_i)| (cumulative, over joints) plus
    ``kinematics_floor``. The trapezoid's error is about h^2/12 |a(t_i) - a(t_0)| (Euler-Maclaurin,
    plus O(h^2 |jump a|) at kinks); the cubic's is smaller, so the difference bounds it. Measured
    drift / estimate: 0.04 on book 4.2 (6.7e-7 rad of 1.6e-5), 0.01 on Spong (1.6e-7 of 1.6e-5),
    0.45 on book 3.1 (1.8e-6 of 4.0e-6, the largest), 0.20 book 3.2, 0.27 book 4.4, 0.06 seed 003;
    on the zoo 0.09 acrobot_tiny (8.4e-6 of 9.6e-5), 0.12 acrobot_tiny_strong (2.5e-5 of 2.0e-4:
    2.5x the former fixed 1e-5 rad), 0.18 pendubot_tiny, 0.12 acrobot_large_strong, 0.30 on an
    exact file of acrobot_tiny (2.7e-5 of 9.1e-5). Stretching the time column by 0.1 % gives
    1.4e-2 rad on book 4.2 (900x the tolerance) and 1.8e-3 on the exact file (20x)."""
    kinematics_floor: float = 1e-9
    """absolute part of the kinematics tolerance, x (1 + max |q|) [rad]: rounding, for a file
    whose v is linear (where both quadratures are exact)."""
    simulation_factor: float = 2.0
    """The file's actuated torques (linear between samples) are applied open loop from the file's
    initial state to the numeric plant with DOP853 (rtol = atol = 1e-10); the deviation from the
    file's states is taken relative to the state's scale (1 + max |q| for angles, 1 + max |v|
    for velocities), componentwise. A good file cannot make it zero: its samples place each of
    the plan's torque switches only to within one sample (a jump of 2 u_max misplaced by up to
    h/2 either way, an impulse error of up to u_max h), and the swing-up is unstable, so the
    error grows like exp(lambda t). The rule measures what the file's own sampling allows on this
    plant: the same re-simulation with every torque sample delayed by half a sample (u_i ->
    (u_{i-1} + u_i) / 2, an impulse error of exactly u_max h at each switch, propagated by the
    plant's own growth along the file) is the *sensitivity* S; the windowed item's tolerance is
    this factor x S (S reported in its ``where``; see ``simulation_floor``) plus
    ``simulation_absolute``. Within a window a good file's one switch errs by at most the delay's
    impulse, so the deviation is about S at most, and 2 leaves a factor 2 (``horizon_factor`` for
    the horizon items). Measured deviation / S in the worst window: book 4.2 0.59, Spong 0.38,
    book 3.1 Pendubot 0.85, book 3.2 0.47, seed 003 0.84, book 4.4 0.91, book 4.3 0.59, seed 002
    1.24, NMPC PAA reference 1.06, zoo acrobot_tiny 0.94, acrobot_tiny_strong 0.85, pendubot_tiny
    0.94, acrobot_large_strong 0.92, pendubot_heavy_base 0.86, acrobot_spong_weak 1.49 (the
    largest), acrobot_damped 1.18, pendubot_large_strong 0.65; an exact file of acrobot_tiny 0.80.
    One torque sample flipped in sign at its limit gives 4.0 on book 4.2 (t = 0.6 s) and 3.9 on
    the exact file (tests/test_check.py). Where S over the horizon is itself O(1) (the 0.2 m
    arms, book 3.1's 5.6 s Pendubot: 1.0 to 2.9) the open loop over the horizon cannot tell a good
    file from a bad one, and a note says so (S > 0.1); the windowed item still can. The former
    fixed tolerances (1e-2 over the horizon, 5e-4 in 50 ms windows) failed the shipped book 3.1
    plan too (2.06 and 1.6e-3)."""
    horizon_factor: float = 3.0
    """``simulation max`` / ``simulation final``: over the horizon many switches add, each with the
    sign of its own error, and a uniform delay is nearly a shift of the whole motion in time, to
    which the plant is neutral: it underestimated the deviation of good files by up to 4.9x
    (acrobot_spong_weak, 5.6 s). So over the horizon S is the deviation of a twin whose torque is
    shifted by half a sample on every interval with the sign that pushes it further from the
    nominal re-simulation (``_resimulate``'s ``adverse``: a greedy worst case), and the tolerance
    is this x S (the largest S; at the end S there, at least ``simulation_floor`` x the largest)
    + ``simulation_absolute``. Measured deviation / S: acrobot_spong_weak 1.59 (the largest),
    pendubot_tiny 1.14, book 3.2 0.76, acrobot_tiny 0.73, book 3.1 0.72, NMPC PAA 0.61, the others
    0.01 to 0.46, the exact acrobot_tiny file 0.42; 3 leaves a factor 1.9. A flipped sample is
    not seen here on the unstable arms (the exact file's: 0.36x), only in the windows."""
    simulation_floor: float = 1e-3
    """``simulation window`` restarts the re-simulation (and its delayed twin) from the file's
    state at the start of every window, in two sets staggered by half a window, so that the
    instability's growth is bounded and a local error is neither hidden by the horizon's length
    nor blamed on it; each window's tolerance is ``simulation_factor`` x (its own S + this x the
    largest S of any window) + ``simulation_absolute``. A window inside a saturated arc has S
    about 0 (a constant torque delayed is the same torque), so a flipped sample there stands out
    against the floor; the floor admits the plan's own transcription error, which the file cannot
    show (measured worst window ratios above with it)."""
    simulation_absolute: float = 1e-9
    """absolute part of every simulation tolerance [-]: the integrator's 1e-10 tolerances."""
    window_fraction: float = 0.02
    """restart period of ``simulation window``: this x the robot's slowest small-oscillation period
    P about the file's initial configuration (omega^2 = |eig(M^-1 dtau_g/dq)|, as
    ``planner.guesses.scales`` computes it; |.| so that an unstable start gives its e-folding
    time), so that a growth rate of about 2 pi / P multiplies an error by at most
    exp(2 pi x 0.02) = 1.13 over a window. Spong: P = 2.81 s, window 56 ms; zoo acrobot_tiny:
    P = 1.05 s, 21 ms. Without a restoring force (a horizontal arm) nothing grows at a rate set
    by gravity, and the window is ``window_horizon`` x T instead. At least ``window_samples``
    sample intervals."""
    window_horizon: float = 0.025
    """the window as a fraction of the horizon when nothing restores the arm (book 4.2: 50 ms)."""
    window_samples: int = 10
    """the least number of sample intervals in a window."""
    boundary: float = 1e-6
    """fixed initial and final q and v of the problem (modulo 2 pi where ``wrap: true``), and
    their bounds [rad, rad/s]: the planner's NLP meets them to its tolerance (~1e-8)."""
    end_effector: float = 1e-6
    """final end-effector position against the problem's target or bounds [m]."""
    limits: float = 1e-6
    """torque [N m], velocity [rad/s] and position [rad] limits at the samples and midpoints."""
    horizon: float = 1e-9
    """t_0 = 0 and the horizon T against the problem's fixed T or [min, max] [s]."""
    clearance: float = 0.0
    """depth by which a link capsule enters an obstacle, at the samples and midpoints [m]: none
    is accepted (the plan keeps ``scene.margin``, 1 cm by default, at its collocation points)."""
    brake_power: float = 1e-6
    """the largest power a brake puts into its joint, tau_b v at the samples, relative to the
    brake's peak power brake_torque x max|v| of the file [-]: a brake only resists motion (the
    plan holds tau_b v <= 0 at its collocation points; between them, and where a brake torque
    that is constant on an interval holds a joint whose lock torque varies, the joint creeps:
    measured 1.7e-6 W at 1.8e-6 rad/s under 0.94 N m, 1.1e-7 of that peak power)."""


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
            f"{f'({i.figure / i.tolerance:.3g}x)' if i.tolerance > 0 else '(none accepted)'}"
            f"{' at ' + i.where if i.where else ''}"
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
    times: np.ndarray | None = None,
    source: str | None = None,
) -> CheckReport:
    """Check a trajectory (a :class:`Trajectory` or a CSV file) against a problem.

    A :class:`Trajectory` is sampled as ``planner solve`` would write it (the problem's
    ``outputs.sample_period``, final time included), so the check sees what its CSV holds.

    Items (each with figure, tolerance, ok; see :class:`Tolerances` for the defaults and how
    they were chosen):

    - ``horizon``: t_0 = 0, and T = t_N - t_0 equals the problem's fixed T or lies in [min, max].
    - ``kinematics``: the sampled q equals the integral of the cubic spline of the sampled v, to
      the quadrature error estimated from the file (``Tolerances.kinematics_factor``).
    - ``passive residual``: ``pin.rnea(q, v, a)`` minus the passive forces on the passive joints,
      at every sample and midway between samples: q from the cubic Hermite spline of (q, v), v
      from a not-a-knot cubic spline of the sampled v, a its derivative.
    - ``simulation max`` / ``simulation final`` / ``simulation window``: the file's actuated
      torques (linear between samples with ``hold="linear"``, the default; held over each sample
      period with ``hold="zoh"``) applied open loop from the file's initial state to the numeric
      plant (``pin.aba`` with the passive forces) with ``solve_ivp(DOP853, rtol=atol=1e-10)``,
      sample interval by sample interval; the deviation from the file's states, relative to the
      state's scale, over the horizon, at its end, and restarting every window (a fraction of the
      robot's slowest period). Each tolerance is a factor over the same re-simulation's
      sensitivity to the torque samples shifted by half a sample (delayed in the windows, signed
      adversely over the horizon: ``Tolerances.simulation_factor``, ``horizon_factor``), which the
      item's ``where`` reports. Linear is the default although the planner's torques are
      piecewise constant: the file samples them every 1 ms, off the mesh, and a linear ramp places
      each switch mid-sample (measured 8x smaller deviation on the Spong swing-up than holding).
    - ``initial state`` / ``final state``: the problem's fixed entries (modulo 2 pi with
      ``wrap: true``) and bounded entries.
    - ``end effector``: the final frame position against ``task.final.end_effector``.
    - ``clearance``: every link capsule against every obstacle of ``scene``, at samples and
      midpoints (:mod:`planner.checking.clearance`: Pinocchio's placements, GEOS's distances);
      its figure is the depth of the deepest entry, its ``where`` the least clearance.
    - ``torque limits``, ``velocity limits``, ``position limits``: at samples and midpoints. A
      velocity at a midpoint has two reconstructions from the file, the cubic spline of v and the
      derivative of the Hermite spline of (q, v); it violates a limit only when both put it
      outside (where v runs along its limit and leaves it with a kink, the spline of v alone
      rings past the limit by up to 5e-4 rad/s at 1 ms samples while every sample and the
      plan's own polynomial stay inside: the zoo's RealAIGym Acrobot).

    The problem's path constraints are the velocity and position limits and the clearance
    (checked above); the only other one, the power split of an energy objective, binds the OCP's
    slack controls, which no trajectory file carries (a note says so).

    Args:
        robot: the problem's robot (default: loaded from the problem).
        column_map: canonical -> file column names (see :mod:`planner.checking.samples`).
        hold: ``"zoh"`` or ``"linear"``: how the torques act between samples.
        simulate: re-simulate (six copies of the plant integrated together, about 2-5 s per 1000
            samples); without it the three simulation items are left out and a note says so.
        times: where to sample a :class:`Trajectory` (default: the problem's uniform
            ``outputs.sample_period`` grid); a trajectory read from another tool's file is
            checked at its own samples with ``times=trajectory.knots``.
        source: the report's name of a :class:`Trajectory` (default "trajectory").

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
    try:
        brakes = brakes_of(problem, robot)
    except ProblemError as exc:
        raise ProblemError(f"{problem.path or 'problem'}: {exc}") from None
    braked = [] if brakes is None else brakes.joints
    if isinstance(trajectory, Trajectory):
        if times is None:
            times = trajectory.uniform_times(float(problem.outputs.sample_period))
        s = samples_of_trajectory(trajectory, np.asarray(times, dtype=float), joints, actuated, braked)
        if source is not None:
            s = dataclasses.replace(s, source=source)
    elif times is not None:
        raise InputError("check: times applies to a Trajectory, not to a file (its samples are its times)")
    else:
        s = read_samples(trajectory, joints, actuated, column_map, braked)
    # the brake torques act as inputs of their joints: B u + S tau_b
    B = robot.B if brakes is None else np.hstack([robot.B, brakes.selection(robot.nv)])
    inputs = s.u if brakes is None else np.hstack([s.u, s.brake])
    tol = tolerances
    items: list[CheckItem] = []
    notes: list[str] = []

    items.append(_horizon(s, problem, tol.horizon))
    q_spline = CubicHermiteSpline(s.t, s.q, s.v, axis=0)
    v_spline = CubicSpline(s.t, s.v, axis=0)
    items.append(_kinematics(s, v_spline, tol))
    mid = 0.5 * (s.t[:-1] + s.t[1:])
    t_all = np.concatenate([s.t, mid])
    q_all, v_all, a_all = q_spline(t_all), v_spline(t_all), v_spline(t_all, 1)
    if len(robot.passive_v):
        scale = max(
            1.0, float(np.max(robot.effort_limit[np.isfinite(robot.effort_limit)], initial=0.0)) / 10.0
        )
        tolerance = tol.passive_residual * scale
        if brakes is None:
            items.append(_passive_residual(robot, t_all, q_all, v_all, a_all, tolerance))
        else:
            items.append(_braked_residual(robot, brakes, s, q_spline, tolerance))
    else:
        notes.append("passive residual: the robot has no passive joint")
    if simulate:
        simulated, more = _simulation(robot, dataclasses.replace(s, u=inputs), hold, tol, B)
        items += simulated
        notes += more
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
    lower, upper = path_bounds(problem, robot)
    v_limits = _least_violating(v_all, np.concatenate([s.v, q_spline(mid, 1)]), lower, upper, robot.nq)
    items += _limits(problem, robot, s, t_all, q_all, v_limits, hold, tol.limits)
    if brakes is not None:
        items += _brake_items(brakes, s, tol)
    clearance = _clearance(problem, robot, t_all, q_all, tol.clearance) if problem.scene.active else None
    if clearance is not None:
        items.append(clearance)
    else:
        notes.append("clearance: the problem has no obstacles and no self-collision pairs")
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


def _kinematics(s: FileSamples, v_spline: CubicSpline, tol: Tolerances) -> CheckItem:
    integral = v_spline.antiderivative()
    cubic = integral(s.t) - integral(s.t[0])
    drift = np.abs(s.q - s.q[0] - cubic)
    steps = 0.5 * (s.v[1:] + s.v[:-1]) * np.diff(s.t)[:, None]
    trapezoid = np.vstack([np.zeros((1, s.v.shape[1])), np.cumsum(steps, axis=0)])
    estimate = float(np.max(np.abs(cubic - trapezoid)))
    limit = tol.kinematics_factor * estimate + tol.kinematics_floor * (1.0 + float(np.max(np.abs(s.q))))
    i, j = np.unravel_index(int(np.argmax(drift)), drift.shape)
    where = (
        f"t = {s.t[i]:.6g} s, joint {j + 1} (tolerance {tol.kinematics_factor:g} x the quadrature "
        f"error estimate max|cubic - trapezoid| = {estimate:.2e} rad)"
    )
    return CheckItem("kinematics", float(drift[i, j]), limit, "rad", where)


def _brake_items(brakes: Brakes, s: FileSamples, tol: Tolerances) -> list[CheckItem]:
    """``brake limits``: |tau_b| <= brake_torque; ``brake power``: tau_b v <= 0 (at the samples)."""
    labels = [f"brake_{j}" for j in brakes.joints]
    lo, hi = -brakes.limits, brakes.limits
    limits = _violation("brake limits", s.t, s.brake, lo, hi, labels, "N m", tol.limits)
    v = s.v[:, brakes.v_index]
    power = s.brake * v
    i, j = np.unravel_index(int(np.argmax(power)), power.shape)
    worst = max(float(power[i, j]), 0.0)
    where = f"t = {s.t[i]:.6g} s, {labels[j]} = {s.brake[i, j]:.6g} N m at v = {v[i, j]:.6g} rad/s"
    peak = float(np.max(brakes.limits * np.max(np.abs(v), axis=0)))
    where = (
        f"{where if worst > 0 else 'dissipative'}; tolerance {tol.brake_power:g} x peak power {peak:.3g} W"
    )
    power_item = CheckItem("brake power", worst, tol.brake_power * peak, "W", where)
    return [limits, power_item]


def _braked_residual(
    robot: Robot, brakes: Brakes, s: FileSamples, q_spline: CubicHermiteSpline, tol: float
) -> CheckItem:
    """The passive residual with brake torques: ``pin.rnea(q, v, a)`` minus the passive forces
    minus the brake torques of the file.

    A brake torque that jumps by more than the tolerance between two samples puts a kink into
    the passive joint's velocity, and one cubic spline of the sampled v across it rings: its
    derivative is off by a fraction of the jump over there (measured 0.81 N m on a 2 N m jump at
    1 ms samples), and unlike an actuator's jump, a brake's is not balanced on the passive row.
    So the velocity is splined piecewise, split at those sample intervals, and the residual is
    taken at the samples and at the midpoints of all other intervals (q from the Hermite spline,
    the brake torques linear between samples); a lone sample between two such jumps has no
    spline of its own and is left out."""
    jump = np.max(np.abs(np.diff(s.brake, axis=0)), axis=1) > tol
    ends = np.r_[np.flatnonzero(jump) + 1, len(s.t)]
    starts = np.r_[0, ends[:-1]]
    t_parts, v_parts, a_parts, b_parts = [], [], [], []
    for a, b in zip(starts, ends, strict=True):
        t = s.t[a:b]
        mids = 0.5 * (t[:-1] + t[1:])
        points = np.concatenate([t, mids])
        if b - a < 2:  # one sample between two jumps: no derivative of its own to check
            continue
        spline = CubicSpline(t, s.v[a:b], axis=0)
        v, acc = spline(points), spline(points, 1)
        t_parts.append(points)
        v_parts.append(v)
        a_parts.append(acc)
        b_parts.append(np.vstack([s.brake[a:b], 0.5 * (s.brake[a : b - 1] + s.brake[a + 1 : b])]))
    if not t_parts:
        return CheckItem("passive residual", np.inf, tol, "N m", "a brake jump in every sample interval")
    t_all = np.concatenate(t_parts)
    extra = np.vstack(b_parts) @ brakes.selection(robot.nv).T
    q_all = q_spline(t_all)
    return _passive_residual(robot, t_all, q_all, np.vstack(v_parts), np.vstack(a_parts), tol, extra)


def _passive_residual(robot: Robot, t, q, v, a, tol: float, extra: np.ndarray | None = None) -> CheckItem:
    data = robot.model.createData()
    passive = robot.passive_v
    worst, where = 0.0, ""
    for i, (ti, qi, vi, ai) in enumerate(zip(t, q, v, a, strict=True)):
        r = pin.rnea(robot.model, data, qi, vi, ai) - robot.passive_torque_numeric(qi, vi)
        if extra is not None:
            r = r - extra[i]
        r = np.abs(r[passive])
        k = int(np.argmax(r))
        if r[k] > worst:
            worst, where = float(r[k]), f"t = {ti:.6g} s, joint {robot.joint_names[passive[k]]}"
    return CheckItem("passive residual", worst, tol, "N m", where)


def _period(robot: Robot, q0: np.ndarray) -> float | None:
    """The slowest small-oscillation period about ``q0`` [s]: omega^2 = |eig(M^-1 K)|
    (:meth:`Robot.small_oscillation_eigenvalues`, as ``planner.guesses.scales`` uses it about the
    task's initial guess). The absolute value makes an unstable equilibrium's e-folding rate a
    time scale too; None when nothing restores or repels the arm (a horizontal plane)."""
    w2 = np.abs(robot.small_oscillation_eigenvalues(q0))
    w2 = w2[w2 > 1e-9 * max(1.0, float(np.max(w2, initial=0.0)))]
    return None if len(w2) == 0 else float(2 * np.pi / np.sqrt(w2.min()))


def _window(robot: Robot, s: FileSamples, tol: Tolerances) -> tuple[float, str]:
    """The restart period of ``simulation window`` [s] and how it was chosen."""
    period = _period(robot, s.q[0])
    if period is None:
        window, why = tol.window_horizon * float(s.t[-1] - s.t[0]), f"{tol.window_horizon:g} x T"
    else:
        window, why = tol.window_fraction * period, f"{tol.window_fraction:g} x period {period:.3g} s"
    least = tol.window_samples * float(np.max(np.diff(s.t)))
    if window < least:
        window, why = least, f"{tol.window_samples} samples"
    return window, why


def _delayed(u: np.ndarray) -> np.ndarray:
    """The torque samples delayed by half a sample: u_i -> (u_{i-1} + u_i) / 2 (u_0 kept)."""
    return np.vstack([u[:1], 0.5 * (u[:-1] + u[1:])])


def _restarts(s: FileSamples, window: float, offset: float) -> np.ndarray:
    """Sample indices where a windowed re-simulation restarts from the file's state: the first
    sample at or after ``t_0 + offset + k window`` (0 always; window inf: never else)."""
    marks = [0]
    if np.isfinite(window):
        at = s.t[0] + offset + window * np.arange(int((s.t[-1] - s.t[0]) / window) + 2)
        marks += np.searchsorted(s.t, at - 1e-12).tolist()
    return np.unique(np.clip(marks, 0, len(s.t) - 1))


def _resimulate(
    robot: Robot,
    s: FileSamples,
    hold: str,
    runs: list[tuple[np.ndarray, np.ndarray]],
    adverse: dict[int, int] | None = None,
    shift: np.ndarray | None = None,
    B: np.ndarray | None = None,
) -> list[np.ndarray]:
    """States at the samples of open-loop re-simulations, one per ``(u, restarts)`` of ``runs``:
    the torque samples ``u`` (linear between samples, or held), restarted from the file's state at
    the sample indices ``restarts``. All runs are integrated together, as one state vector, one
    ``solve_ivp`` call per sample interval: the torques have a kink (linear) or a jump (held) at
    every sample, which DOP853 must not step across (one call over a bang-bang stretch was
    measured 4x slower, its steps rejected at every kink), and one call for all runs pays the
    call's overhead once; its first step is the whole interval (1 ms intervals take one step of
    DOP853 at these tolerances: measured 2016 steps for 2014 intervals of book 4.2). Rows NaN
    after a failed integration.

    ``adverse`` maps a run r to a reference run r0 (same torques): on each sample interval run r
    adds the torque perturbation ``shift`` (per sample, linear between samples) with the sign
    that pushes its velocity further from run r0's (sign of dv . M^-1 B int shift dt, +1 when
    they agree), so that the perturbations of successive samples add up instead of cancelling."""
    n, m = robot.nv, len(runs)
    x_file = np.hstack([s.q, s.v])
    sim = np.full((m, len(s.t), 2 * n), np.nan)
    restart = np.zeros((m, len(s.t)), bool)
    for r, (_, marks) in enumerate(runs):
        restart[r, marks] = True
    us = np.stack([u for u, _ in runs])  # (run, sample, actuated)
    B, model = np.asarray(robot.B if B is None else B, dtype=float), robot.model
    data = model.createData()
    x = np.tile(x_file[0], m)
    sim[:, 0] = x_file[0]
    for i in range(len(s.t) - 1):
        x = x.reshape(m, 2 * n)
        x[restart[:, i]] = x_file[i]
        x = x.ravel()
        t0, t1 = float(s.t[i]), float(s.t[i + 1])
        u0, du = us[:, i].copy(), (us[:, i + 1] - us[:, i] if hold == "linear" else 0.0 * us[:, i])
        for r, r0 in (adverse or {}).items():
            x2 = x.reshape(m, 2 * n)
            push = shift[i] + (shift[i + 1] if hold == "linear" else shift[i])
            dv = x2[r, n:] - x2[r0, n:]
            sign = -1.0 if dv @ np.linalg.solve(robot.mass_matrix_numeric(x2[r0, :n]), B @ push) < 0 else 1.0
            u0[r] = u0[r] + sign * shift[i]
            if hold == "linear":
                du[r] = du[r] + sign * (shift[i + 1] - shift[i])

        def f(t, y, t0=t0, t1=t1, u0=u0, du=du):
            y = y.reshape(m, 2 * n)
            u = u0 + du * ((t - t0) / (t1 - t0))
            # robot.forward_dynamics_numeric for every run: the passive forces of all runs at once
            tau = u @ B.T + robot.passive_torque_numeric(y[:, :n], y[:, n:])
            out = np.empty_like(y)
            out[:, :n] = y[:, n:]
            for r in range(m):
                out[r, n:] = pin.aba(model, data, y[r, :n], y[r, n:], tau[r])
            return out.ravel()

        sol = solve_ivp(f, (t0, t1), x, method="DOP853", rtol=1e-10, atol=1e-10, first_step=t1 - t0)
        if not sol.success or not np.all(np.isfinite(sol.y[:, -1])):
            break
        x = sol.y[:, -1]
        sim[:, i + 1] = x.reshape(m, 2 * n)
    return list(sim)


def _simulation(
    robot: Robot, s: FileSamples, hold: str, tol: Tolerances, B: np.ndarray | None = None
) -> tuple[list[CheckItem], list[str]]:
    """The re-simulation items; ``s.u`` are the inputs of ``B`` (default: the robot's actuators;
    with brakes, their torques after the actuators')."""
    n = robot.nv
    x_file = np.hstack([s.q, s.v])
    scale = np.r_[np.full(n, 1.0 + np.max(np.abs(s.q))), np.full(n, 1.0 + np.max(np.abs(s.v)))]
    names = [f"q_{j}" for j in robot.joint_names] + [f"v_{j}" for j in robot.joint_names]
    window, why = _window(robot, s, tol)
    delayed = _delayed(s.u)
    sets = [_restarts(s, np.inf, 0.0), _restarts(s, window, 0.0), _restarts(s, window, 0.5 * window)]
    runs = [(u, marks) for marks in sets for u in (s.u, delayed)]
    runs[1] = (s.u, sets[0])  # over the horizon: the adverse half-sample shifts
    sims = _resimulate(robot, s, hold, runs, adverse={1: 0}, shift=delayed - s.u, B=B)

    def relative(a: np.ndarray, b: np.ndarray, failed: float = np.inf) -> np.ndarray:
        # after a failed integration (NaN rows) a deviation is inf and a sensitivity 0, so that
        # the item fails rather than its tolerance growing with it
        d = np.abs(a - b) / scale
        return np.where(np.isfinite(d), d, failed)

    c, floor, absolute = tol.simulation_factor, tol.simulation_floor, tol.simulation_absolute
    ch = tol.horizon_factor
    rule = f"tolerance {ch:g} x S, S the deviation when the torques are shifted by half a sample adversely"
    out, notes = [], []
    # over the horizon and at its end
    dev, sens = relative(sims[0], x_file), relative(sims[1], sims[0], 0.0)
    S_max = float(np.max(sens))
    k = int(np.argmax(np.max(dev, axis=1)))
    out.append(
        CheckItem(
            "simulation max",
            float(np.max(dev[k])),
            ch * S_max + absolute,
            "rel",
            f"t = {s.t[k]:.6g} s, {names[int(np.argmax(dev[k]))]} ({hold}; scale 1 + max|q|, 1 + max|v|; "
            f"S = {S_max:.2e}; {rule})",
        )
    )
    S_end = max(float(np.max(sens[-1])), floor * S_max)
    out.append(
        CheckItem(
            "simulation final",
            float(np.max(dev[-1])),
            ch * S_end + absolute,
            "rel",
            f"t = {s.t[-1]:.6g} s, {names[int(np.argmax(dev[-1]))]} (S = {S_end:.2e})",
        )
    )
    if S_max > 0.1:
        notes.append(
            f"simulation max / final: shifting the torques by half a sample alone moves the open-loop "
            f"re-simulation by {S_max:.2g} (the plant's growth over the horizon): those two items cannot "
            "tell a good file from a damaged one here; 'simulation window' does"
        )
    # windowed: each window against its own sensitivity
    windows = []  # (figure, S, first sample, last sample)
    for marks, nominal, shifted in ((sets[1], sims[2], sims[3]), (sets[2], sims[4], sims[5])):
        dev = np.max(relative(nominal, x_file), axis=1)
        sens = np.max(relative(shifted, nominal, 0.0), axis=1)
        ends = np.r_[marks[1:], len(s.t) - 1]
        for a, b in zip(marks, ends, strict=True):
            if b > a:
                windows.append((float(np.max(dev[a + 1 : b + 1])), float(np.max(sens[a + 1 : b + 1])), a, b))
    S_all = max(w[1] for w in windows)
    limits = [c * (w[1] + floor * S_all) + absolute for w in windows]
    worst = int(np.argmax([w[0] / lim for w, lim in zip(windows, limits, strict=True)]))
    figure, S_w, a, b = windows[worst]
    out.append(
        CheckItem(
            "simulation window",
            figure,
            limits[worst],
            "rel",
            f"window t = {s.t[a]:.6g}..{s.t[b]:.6g} s (restarts every {window:.3g} s = {why}, two staggered "
            f"sets; this window's S = {S_w:.2e}, tolerance {c:g} x (S + {floor:g} x largest S {S_all:.2e}))",
        )
    )
    return out, notes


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


def _clearance(problem: Problem, robot: Robot, t, q, tol: float) -> CheckItem | None:
    """The clearance item; None where the scene keeps nothing apart (self-collision on an arm
    whose links are all joined to each other)."""
    try:
        values, labels = clearances(problem, robot, q)
    except ProblemError as exc:
        raise ProblemError(f"{problem.path or 'problem'}: {exc}") from None
    if values.shape[1] == 0:
        return None
    i, j = np.unravel_index(int(np.argmin(values)), values.shape)
    least = float(values[i, j])
    where = f"least clearance {least:.4g} m at t = {t[i]:.6g} s, {labels[j]}"
    return CheckItem("clearance", max(-least, 0.0), tol, "m", where)


def _least_violating(
    a: np.ndarray, b: np.ndarray, lower: np.ndarray, upper: np.ndarray, n: int
) -> np.ndarray:
    """Per point and joint, the one of two reconstructions of the velocity (rows: times) that
    violates the velocity limits (``lower[n:]``, ``upper[n:]``) less."""
    lo, hi = lower[n:], upper[n:]
    excess_a = np.maximum(a - hi, lo - a)
    excess_b = np.maximum(b - hi, lo - b)
    return np.where(excess_b < excess_a, b, a)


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
