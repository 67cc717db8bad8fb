"""Trajectories: time grid, q, v, a, tau and u with honest interpolation, resampling,
verification against Pinocchio's inverse dynamics, and CSV / MCAP I/O.

A :class:`Trajectory` stores the state as a piecewise polynomial (``scipy.interpolate.PPoly``)
exactly as the transcription that produced it represents it (the collocation polynomial of each
interval, the Hermite cubic of Hermite-Simpson, the RK4 sub-steps of multiple shooting), and the
control as a piecewise polynomial too (piecewise constant for the planner's transcriptions).
Accelerations are the time derivative of the velocity polynomial. Joint torques are
``tau = B u + tau_passive(q, v)`` (DESIGN.md conventions), so a trajectory carries the passive
torque model of the robot it was planned for; trajectories read back from files carry their
sampled torques instead.
"""

from __future__ import annotations

import bisect
import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.interpolate import PPoly

from . import _mcap
from ._atomic import write_atomic
from ._json import json_dumps  # noqa: F401  (its former home)
from .errors import InputError
from .splines import hermite_pp, linear_pp, piecewise_constant  # noqa: F401  (piecewise_constant: its former home)

PassiveTorque = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Samples:
    """Values of a trajectory at given times (rows are samples)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    u: np.ndarray
    brake: np.ndarray | None = None
    """Brake torques [N m] of the braked joints (None: the trajectory has no brakes)."""


class Trajectory:
    """A joint-space trajectory of a robot with ``nq == nv`` (revolute and prismatic joints).

    Args:
        state: piecewise polynomial of x = [q; v] (``PPoly`` with vector values, 2 nv wide).
        control: piecewise polynomial of u (actuated joints).
        joint_names, actuated: names in model order.
        B: nv x nu actuation matrix.
        passive_torque: tau_passive(q, v) [N m] of the robot (default: zero).
        knots: interval boundaries of the representation (default: the state's breakpoints);
            verification samples each interval between knots densely.
        tau_samples: for trajectories read from files, (times, tau) to interpolate linearly
            instead of computing B u + tau_passive.
        brakes, brake: the braked joints and their brake torques [N m] (a piecewise polynomial,
            or any function of a time array returning one row per time and one column per
            braked joint), which tau includes: tau = B u + S tau_b + tau_passive.
    """

    def __init__(
        self,
        state: PPoly,
        control: PPoly,
        *,
        joint_names: Sequence[str],
        actuated: Sequence[str],
        B: np.ndarray,
        passive_torque: PassiveTorque | None = None,
        knots: np.ndarray | None = None,
        tau_samples: tuple[np.ndarray, np.ndarray] | None = None,
        brakes: Sequence[str] = (),
        brake: PPoly | Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        self.state_pp = state
        self.control_pp = control
        self._velocity_derivative = state.derivative()
        self.joint_names = list(joint_names)
        self.actuated = list(actuated)
        self.B = np.asarray(B, dtype=float)
        self.nv = len(self.joint_names)
        self._passive = passive_torque
        self.knots = np.asarray(state.x if knots is None else knots, dtype=float)
        self._tau_samples = tau_samples
        self.brakes = list(brakes)
        if self.brakes and brake is None:
            raise InputError(f"trajectory: brake torques are missing for the braked joints {self.brakes}")
        self.brake_pp = brake if self.brakes else None
        self._brake_v = [self.joint_names.index(j) for j in self.brakes]
        self._state_at: _Horner | None = None
        self._u_at: _Horner | None = None

    def with_passive_torque(self, passive_torque: PassiveTorque | None) -> Trajectory:
        """A copy whose joint-space passive forces are ``passive_torque`` (None: none). With None
        the copy holds only arrays and polynomials, no robot: it travels to a worker process,
        which gives it its own robot's ``passive_torque_numeric`` back."""
        copy = object.__new__(Trajectory)
        copy.__dict__.update(self.__dict__)
        copy._passive = passive_torque
        return copy

    def __getstate__(self) -> dict:
        """What a pickle carries (to a worker and back): the polynomials and data, not what they
        give again (the velocity's derivative, the Horner caches: 40 % of a closed-loop run's
        bytes); :meth:`__setstate__` rebuilds them, to the bit."""
        state = dict(self.__dict__)
        state.pop("_velocity_derivative", None)
        state["_state_at"] = state["_u_at"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._velocity_derivative = self.state_pp.derivative()

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_samples(
        cls,
        t: np.ndarray,
        q: np.ndarray,
        v: np.ndarray,
        a: np.ndarray,
        u: np.ndarray,
        *,
        joint_names: Sequence[str],
        actuated: Sequence[str],
        B: np.ndarray,
        tau: np.ndarray | None = None,
        passive_torque: PassiveTorque | None = None,
        control_hold: bool = False,
        brakes: Sequence[str] = (),
        brake: np.ndarray | None = None,
    ) -> Trajectory:
        """A trajectory through samples: q and v are cubic Hermite splines through (q, v) and
        (v, a), so the samples are reproduced exactly; u (and the brake torques of ``brakes``)
        piecewise linear (or held with ``control_hold``), tau piecewise linear if given."""
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
            raise InputError("trajectory samples: times must be strictly increasing, at least 2 samples")
        q, v, a, u = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (q, v, a, u))
        u = u.reshape(len(t), -1)
        state = hermite_pp(t, np.hstack([q, v]), np.hstack([v, a]))
        control = piecewise_constant(t, u) if control_hold else linear_pp(t, u)
        brake_pp = None
        if brakes:
            b = np.asarray(brake, dtype=float).reshape(len(t), len(brakes))
            brake_pp = piecewise_constant(t, b) if control_hold else linear_pp(t, b)
        tau_samples = None if tau is None else (t, np.asarray(tau, dtype=float))
        return cls(
            state,
            control,
            joint_names=joint_names,
            actuated=actuated,
            B=B,
            passive_torque=passive_torque,
            tau_samples=tau_samples,
            brakes=brakes,
            brake=brake_pp,
        )

    @classmethod
    def of_robot(
        cls,
        robot,
        t: np.ndarray,
        q: np.ndarray,
        v: np.ndarray,
        a: np.ndarray,
        u: np.ndarray,
        *,
        tau: np.ndarray | None = None,
        passive_torque: bool = True,
        control_hold: bool = False,
    ) -> Trajectory:
        """:meth:`from_samples` with the robot's joint names, actuation and (with
        ``passive_torque``) joint-space passive forces."""
        return cls.from_samples(
            t,
            q,
            v,
            a,
            u,
            tau=tau,
            joint_names=robot.joint_names,
            actuated=robot.actuated,
            B=robot.B,
            passive_torque=robot.passive_torque_numeric if passive_torque else None,
            control_hold=control_hold,
        )

    @classmethod
    def of_robot_pp(
        cls,
        robot,
        state: PPoly,
        control: PPoly,
        knots: np.ndarray | None = None,
        *,
        brakes: Sequence[str] = (),
        brake: PPoly | Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> Trajectory:
        """A trajectory of the robot from polynomials held exactly as a transcription represents
        them (state x = [q; v], control u, brake torques of ``brakes``), with its passive forces."""
        return cls(
            state,
            control,
            joint_names=robot.joint_names,
            actuated=robot.actuated,
            B=robot.B,
            passive_torque=robot.passive_torque_numeric,
            knots=knots,
            brakes=brakes,
            brake=brake,
        )

    # ---------------------------------------------------------------- evaluation
    @property
    def t0(self) -> float:
        return float(self.state_pp.x[0])

    @property
    def tf(self) -> float:
        return float(self.state_pp.x[-1])

    @property
    def duration(self) -> float:
        """tf - t0 [s]."""
        return self.tf - self.t0

    def state(self, t) -> np.ndarray:
        """x = [q; v] at times t (rows)."""
        return np.atleast_2d(self.state_pp(np.clip(t, self.t0, self.tf)))

    def state_at(self, t: float) -> np.ndarray:
        """x = [q; v] at one time (1-D): :meth:`state` without SciPy's per-call overhead, for
        controllers called at every sample of a closed loop (the same polynomial by Horner's rule)."""
        if self._state_at is None:
            self._state_at = _Horner(self.state_pp)
        return self._state_at(t)

    def u_at(self, t: float) -> np.ndarray:
        """u at one time (1-D); see :meth:`state_at`."""
        if self._u_at is None:
            self._u_at = _Horner(self.control_pp)
        return self._u_at(t)

    def states_at(self, t: np.ndarray) -> np.ndarray:
        """:meth:`state_at` at many times (rows), the same operations vectorized: equal to it
        to the last bit (the compiled closed loop samples its references with it)."""
        if self._state_at is None:
            self._state_at = _Horner(self.state_pp)
        return self._state_at.many(t)

    def us_at(self, t: np.ndarray) -> np.ndarray:
        """:meth:`u_at` at many times (rows); see :meth:`states_at`."""
        if self._u_at is None:
            self._u_at = _Horner(self.control_pp)
        return self._u_at.many(t)

    def q(self, t) -> np.ndarray:
        return self.state(t)[:, : self.nv]

    def v(self, t) -> np.ndarray:
        return self.state(t)[:, self.nv :]

    def a(self, t) -> np.ndarray:
        """Accelerations [rad/s^2]: the time derivative of the velocity polynomial."""
        return np.atleast_2d(self._velocity_derivative(np.clip(t, self.t0, self.tf)))[:, self.nv :]

    def u(self, t) -> np.ndarray:
        """Actuator torques [N m] (actuated joints) at times t."""
        return np.atleast_2d(self.control_pp(np.clip(t, self.t0, self.tf)))

    def brake(self, t) -> np.ndarray:
        """Brake torques [N m] of the braked joints (:attr:`brakes`) at times t (rows)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.brake_pp is None:
            return np.zeros((len(t), 0))
        return np.atleast_2d(self.brake_pp(np.clip(t, self.t0, self.tf))).reshape(len(t), len(self.brakes))

    def tau(self, t) -> np.ndarray:
        """Joint torques [N m], all joints: B u + S tau_b + tau_passive(q, v)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self._tau_samples is not None:
            ts, taus = self._tau_samples
            return np.column_stack([np.interp(t, ts, taus[:, j]) for j in range(self.nv)])
        tau = self.u(t) @ self.B.T
        if self.brakes:
            tau[:, self._brake_v] += self.brake(t)
        if self._passive is not None:
            x = self.state(t)
            tau = tau + np.array([self._passive(xi[: self.nv], xi[self.nv :]) for xi in x])
        return tau

    def sample(self, t) -> Samples:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        x = self.state(t)
        brake = self.brake(t) if self.brakes else None
        return Samples(
            t=t, q=x[:, : self.nv], v=x[:, self.nv :], a=self.a(t), tau=self.tau(t), u=self.u(t), brake=brake
        )

    def uniform_times(self, dt: float) -> np.ndarray:
        """t0, t0 + dt, ..., and tf (the final time always included) [s]."""
        n = int(np.floor(self.duration / dt + 1e-9))
        t = self.t0 + dt * np.arange(n + 1)
        return t if abs(t[-1] - self.tf) < 1e-12 else np.append(t, self.tf)

    def resample(self, dt: float) -> Samples:
        """Samples on a uniform grid of period dt [s] (plus the final time)."""
        return self.sample(self.uniform_times(dt))

    def dense_times(self, per_interval: int = 20) -> np.ndarray:
        """``per_interval`` evenly spaced points in every knot interval (both ends included)."""
        k = self.knots
        s = np.linspace(0.0, 1.0, per_interval + 1)
        return np.unique(np.concatenate([a + (b - a) * s for a, b in zip(k[:-1], k[1:])]))

    # ---------------------------------------------------------------- files
    def to_csv(self, path: str | Path, times: np.ndarray | None = None) -> Path:
        """Write ``t, q_<j>, v_<j>, a_<j>, tau_<j>`` (every joint), ``u_<j>`` (actuated) and
        ``brake_<j>`` (braked joints) columns, SI units, full double precision, atomically."""
        s = self.sample(self.knots if times is None else times)
        header = (
            ["t"]
            + [f"{p}_{j}" for p in ("q", "v", "a", "tau") for j in self.joint_names]
            + [f"u_{j}" for j in self.actuated]
            + [f"brake_{j}" for j in self.brakes]
        )
        brake = s.brake if s.brake is not None else np.zeros((len(s.t), 0))
        rows = np.column_stack([s.t, s.q, s.v, s.a, s.tau, s.u, brake])
        buffer = io.StringIO()
        buffer.write(",".join(header) + "\n")
        for row in rows:
            buffer.write(",".join(repr(float(x)) for x in row) + "\n")
        return write_atomic(path, buffer.getvalue())

    @classmethod
    def from_csv(cls, path: str | Path, B: np.ndarray | None = None) -> Trajectory:
        """Read a trajectory written by :meth:`to_csv` (or any CSV with those columns)."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"trajectory file '{path}' does not exist")
        with path.open() as f:
            reader = csv.reader(f)
            try:
                header = next(reader)
            except StopIteration:
                raise InputError(f"trajectory file '{path}' is empty") from None
            try:
                data = np.array([[float(x) for x in row] for row in reader if row])
            except ValueError as exc:
                raise InputError(f"trajectory file '{path}': non-numeric value ({exc})") from None
        if "t" not in header or data.ndim != 2 or len(data) < 2:
            raise InputError(f"trajectory file '{path}': expected a 't' column and at least 2 rows")
        col = {name: i for i, name in enumerate(header)}
        joints = [h[2:] for h in header if h.startswith("q_")]
        actuated = [h[2:] for h in header if h.startswith("u_")]
        brakes = [h[6:] for h in header if h.startswith("brake_")]
        missing = [f"{p}_{j}" for p in ("v", "a", "tau") for j in joints if f"{p}_{j}" not in col]
        missing += [f"brake_{j} (not a q_ column)" for j in brakes if j not in joints]
        if not joints or missing:
            raise InputError(f"trajectory file '{path}': missing columns {missing or ['q_<joint>']}")

        def cols(prefix: str, names: list[str]) -> np.ndarray:
            return data[:, [col[f"{prefix}_{n}"] for n in names]] if names else np.zeros((len(data), 0))

        return cls.from_samples(
            data[:, col["t"]],
            cols("q", joints),
            cols("v", joints),
            cols("a", joints),
            cols("u", actuated),
            tau=cols("tau", joints),
            joint_names=joints,
            actuated=actuated,
            B=selection_matrix(joints, actuated) if B is None else B,
            brakes=brakes,
            brake=cols("brake", brakes),
        )

    def to_mcap(
        self,
        path: str | Path,
        times: np.ndarray | None = None,
        metadata: dict[str, dict[str, str]] | None = None,
        extra=None,
    ) -> Path:
        """Write JSON messages (JSON schemas) on ``/joint_states`` and ``/torques``, one per
        sample, with ``metadata`` records (name -> string map), atomically. ``extra(writer,
        samples)`` adds the caller's topics to the file, e.g. Foxglove's ``/tf``, ``/scene``,
        ``/actuator_torques`` and the URDF (:func:`planner.viewer.foxglove.foxglove_topics`)."""

        times = self.knots if times is None else times
        return _mcap.write(self, Path(path), times, metadata or {}, extra=extra)

    @classmethod
    def from_mcap(cls, path: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`to_mcap`."""

        d = _mcap.read(Path(path))
        return cls.from_samples(
            d["t"],
            d["q"],
            d["v"],
            d["a"],
            d["u"],
            tau=d["tau"],
            joint_names=d["joint_names"],
            actuated=d["actuated"],
            B=selection_matrix(d["joint_names"], d["actuated"]),
            brakes=d["brakes"],
            brake=d["brake"],
        )


@dataclass(frozen=True)
class Verification:
    """Independent check of a trajectory against Pinocchio's inverse dynamics (``pin.rnea``)."""

    max_passive_residual: float
    """max over dense samples and passive joints of |rnea(q, v, a) - tau| [N m]."""
    max_bound_violation: float
    """max violation of torque, velocity and position bounds on the dense samples [SI]."""
    max_boundary_error: float
    """max error of the fixed initial and final state entries [rad, rad/s]."""
    samples: int
    passive_tolerance: float
    bound_tolerance: float
    max_brake_power: float = 0.0
    """max over dense samples and braked joints of tau_b v [W]: a brake that drives its joint
    (tau_b v > 0) is not a brake (0 where there is none)."""
    brake_power_tolerance: float = 0.0

    @property
    def ok(self) -> bool:
        return (
            self.max_passive_residual <= self.passive_tolerance
            and self.max_bound_violation <= self.bound_tolerance
            and self.max_boundary_error <= self.bound_tolerance
            and self.max_brake_power <= self.brake_power_tolerance
        )


def verify(
    trajectory: Trajectory,
    robot,
    *,
    per_interval: int = 20,
    u_bounds: tuple[np.ndarray, np.ndarray] | None = None,
    x_bounds: tuple[np.ndarray, np.ndarray] | None = None,
    boundary: Sequence[tuple[float, int, float]] = (),
    passive_tolerance: float = 1e-6,
    bound_tolerance: float = 1e-6,
    brake_limits: Sequence[float] | None = None,
    brake_power_tolerance: float = 1e-6,
) -> Verification:
    """Resample densely (``per_interval`` points per interval) and check the trajectory with the
    robot's numeric Pinocchio model, independently of the CasADi functions that planned it.

    Args:
        robot: the :class:`planner.Robot` (its ``model`` and passive torques are used).
        u_bounds: (lower, upper) actuator torques [N m]; default the robot's effort limits.
        x_bounds: (lower, upper) on x = [q; v].
        boundary: fixed state entries as (time, state index, value).
        brake_limits: the brake torque limits [N m] of the trajectory's braked joints (its
            ``brakes``); |tau_b| beyond them is a bound violation, tau_b v > 0 a brake power [W],
            accepted up to ``brake_power_tolerance`` x brake_torque x max|v| (relative).
    """
    times = trajectory.dense_times(per_interval)
    s = trajectory.sample(times)
    data = robot.model.createData()
    residual = 0.0
    passive = robot.passive_v
    if len(passive):
        for q, v, a, tau in zip(s.q, s.v, s.a, s.tau):
            r = pin.rnea(robot.model, data, q, v, a) - tau
            residual = max(residual, float(np.max(np.abs(r[passive]))))
    lo, hi = u_bounds if u_bounds is not None else (-robot.effort_limit, robot.effort_limit)
    violation = float(np.max(np.maximum(s.u - hi, lo - s.u), initial=0.0))
    if x_bounds is not None:
        x = np.hstack([s.q, s.v])
        violation = max(violation, float(np.max(np.maximum(x - x_bounds[1], x_bounds[0] - x), initial=0.0)))
    power = 0.0
    if trajectory.brakes:
        if brake_limits is None or len(brake_limits) != len(trajectory.brakes):
            raise InputError(f"verify: give the brake limits of the braked joints {trajectory.brakes} [N m]")
        excess = np.abs(s.brake) - np.asarray(brake_limits, dtype=float)
        violation = max(violation, float(np.max(excess, initial=0.0)))
        v_b = s.v[:, [trajectory.joint_names.index(j) for j in trajectory.brakes]]
        power = max(0.0, float(np.max(s.brake * v_b)))
        # relative to the brakes' peak power, brake_torque x max|v|
        brake_power_tolerance *= float(np.max(np.asarray(brake_limits) * np.max(np.abs(v_b), axis=0)))
    boundary_error = 0.0
    for t, index, value in boundary:
        boundary_error = max(boundary_error, abs(float(trajectory.state(t)[0, index]) - value))
    return Verification(
        max_passive_residual=residual,
        max_bound_violation=max(violation, 0.0),
        max_boundary_error=boundary_error,
        samples=len(times),
        passive_tolerance=passive_tolerance,
        bound_tolerance=bound_tolerance,
        max_brake_power=power,
        brake_power_tolerance=brake_power_tolerance,
    )


def selection_matrix(joint_names: Sequence[str], actuated: Sequence[str]) -> np.ndarray:
    """B with B[i, k] = 1 where actuated joint k is joint i (one-degree-of-freedom joints)."""
    B = np.zeros((len(joint_names), len(actuated)))
    for k, name in enumerate(actuated):
        B[list(joint_names).index(name), k] = 1.0
    return B


class _Horner:
    """A piecewise polynomial at one time at a time, on the interval SciPy picks (x[i] <= t <
    x[i+1], the last one closed; t clipped to the breakpoints). SciPy's PPoly costs ~37 us per
    call (its attributes alone ~2 us each); this a few."""

    def __init__(self, pp: PPoly) -> None:
        x = np.asarray(pp.x, dtype=float)
        self.breaks = x.tolist()
        self.c = np.ascontiguousarray(np.asarray(pp.c, dtype=float).swapaxes(0, 1))  # (m, k, ...)
        self.lo, self.hi, self.last = float(x[0]), float(x[-1]), len(x) - 2
        self.order = self.c.shape[1]

    def __call__(self, t: float) -> np.ndarray:
        t = min(max(float(t), self.lo), self.hi)
        i = min(max(bisect.bisect_right(self.breaks, t) - 1, 0), self.last)
        c = self.c[i]
        if self.order == 1:
            return c[0].copy()
        s = t - self.breaks[i]
        value = c[0] * s + c[1]
        for row in c[2:]:
            value *= s
            value += row
        return value

    def many(self, t: np.ndarray) -> np.ndarray:
        """The values at the times t (rows): :meth:`__call__`'s clip, interval and Horner steps
        on arrays, so every row equals a call to the last bit."""
        t = np.minimum(np.maximum(np.asarray(t, dtype=float).ravel(), self.lo), self.hi)
        breaks = np.asarray(self.breaks)
        i = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, self.last)
        c = self.c[i]  # (n, k, ...)
        if self.order == 1:
            return c[:, 0].copy()
        s = (t - breaks[i]).reshape((-1,) + (1,) * (c.ndim - 2))
        value = c[:, 0] * s + c[:, 1]
        for r in range(2, self.order):
            value *= s
            value += c[:, r]
        return value
