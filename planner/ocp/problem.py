"""The continuous-time optimal control problem that every transcription discretizes.

    minimize    w_T T + sum_i w_i int_0^T L_i(x, u) dt
    subject to  x' = f(x, u),
                x_lo <= x(t) <= x_hi,  u_lo <= u(t) <= u_hi,  g_lo <= g(x, u) <= g_hi,
                x0_lo <= x(0) <= x0_hi,  b0_lo <= b0(x(0)) <= b0_hi,
                xT_lo <= x(T) <= xT_hi,  bT_lo <= bT(x(T)) <= bT_hi,
                T fixed, or T_lo <= T <= T_hi,
                and, with phases p = 0, 1, ... in turn, each of free duration starting at t_p:
                u_lo,p <= u(t) <= u_hi,p on the phase, x0_lo,p <= x(t_p) <= x0_hi,p.

The weights w_T, w_i are NLP parameters, so a continuation in the weights reuses one solver.
Everything is a CasADi function or a NumPy array: the OCP knows nothing of robots or tasks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np


@dataclass
class Constraint:
    """Bounds lower <= function(...) <= upper (a boundary constraint takes x, a path one x, u)."""

    function: ca.Function
    lower: np.ndarray
    upper: np.ndarray
    name: str = ""
    between: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    """For a path constraint: ``between(x, g)`` -> the violation of the bounds allowed between
    collocation points (> 0, one per component), from the state ``x`` (samples x nx) and the
    constraint's values ``g`` (samples x size) on dense samples of a solution. The transcription
    holds the bounds at its nodes only; the mesh refinement splits the intervals where the
    polynomial between them violates them by more (:meth:`planner.ocp.OCPSolver.refine`). None:
    not checked between nodes."""

    def __post_init__(self) -> None:
        n = self.function.size1_out(0)
        self.lower = np.broadcast_to(np.asarray(self.lower, dtype=float), (n,)).copy()
        self.upper = np.broadcast_to(np.asarray(self.upper, dtype=float), (n,)).copy()

    @property
    def size(self) -> int:
        return int(self.function.size1_out(0))


@dataclass
class PhaseBounds:
    """Bounds of one phase of an OCP, on top of its path bounds (+-inf: none): on the state where
    the phase starts, and on the controls throughout."""

    x0_lower: np.ndarray
    x0_upper: np.ndarray
    u_lower: np.ndarray
    u_upper: np.ndarray
    name: str = ""
    held: np.ndarray | None = None
    """Indices of states the phase keeps at 0 throughout (a held joint's velocity: at rest where
    the hold begins, then locked). Where the last phase holds one and the final bounds allow 0,
    the transcription leaves its final node unbounded: the bound would repeat what the phase
    implies, a dependent equality row that IPOPT's linear algebra does not tolerate."""


@dataclass
class OCP:
    """See the module docstring. Arrays are 1-D of length nx or nu; +-inf means unbounded."""

    dynamics: ca.Function
    """f(x, u) -> x' (SX)."""
    x_lower: np.ndarray
    x_upper: np.ndarray
    u_lower: np.ndarray
    u_upper: np.ndarray
    x0_lower: np.ndarray
    x0_upper: np.ndarray
    xT_lower: np.ndarray
    xT_upper: np.ndarray
    running_costs: dict[str, ca.Function] = field(default_factory=dict)
    """L_i(x, u) -> scalar, by name; their weights are in :attr:`weights`."""
    weights: dict[str, float] = field(default_factory=dict)
    """w_i of the running costs and ``"time"`` (w_T)."""
    initial: list[Constraint] = field(default_factory=list)
    final: list[Constraint] = field(default_factory=list)
    path: list[Constraint] = field(default_factory=list)
    T: float | None = None
    """Fixed horizon [s], or None for a free final time."""
    T_bounds: tuple[float, float] = (1e-2, 1e3)
    T_guess: float = 1.0
    residual: ca.Function | None = None
    """r(x, x', u) -> vector that vanishes on exact solutions (e.g. passive-joint torque
    residual [N m]); mesh refinement estimates the local error with it."""
    state_names: list[str] = field(default_factory=list)
    control_names: list[str] = field(default_factory=list)
    x_scale: np.ndarray | None = None
    """Typical magnitude of each state (nx): the NLP is solved in x / x_scale, so that its
    variables are near unit size (None: 1)."""
    u_scale: np.ndarray | None = None
    """Typical magnitude of each control (nu), as ``x_scale``."""
    T_scale: float | None = None
    """Typical horizon [s], as ``x_scale`` (the interval lengths of optimized meshes: T_scale / N)."""
    halving_controls: np.ndarray | None = None
    """Per control, whether its interior arcs count for the cost's refinement (the halving of
    :meth:`~planner.ocp.solve.OCPSolver.refine`; None: every control). A brake's torque is off
    its bounds wherever the brake is released, with no discretization error to halve."""
    phases: list[PhaseBounds] = field(default_factory=list)
    """A sequence of phases, each with its own bounds and a free duration (empty: one phase
    with the path bounds alone). Every mesh of the OCP is then split into as many runs of
    intervals (``Transcription.build``'s ``length_groups``), each phase's bounds on the first
    node of its run and on its controls."""

    def __post_init__(self) -> None:
        for name in ("x_lower", "x_upper", "x0_lower", "x0_upper", "xT_lower", "xT_upper"):
            setattr(
                self, name, np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (self.nx,)).copy()
            )
        for name in ("u_lower", "u_upper"):
            setattr(
                self, name, np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (self.nu,)).copy()
            )
        self.weights = {"time": 0.0, **{k: 0.0 for k in self.running_costs}, **self.weights}
        for name, n in (("x_scale", self.nx), ("u_scale", self.nu)):
            value = getattr(self, name)
            if value is not None:
                value = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
                if not np.all(np.isfinite(value) & (value > 0)):
                    raise ValueError(f"OCP.{name} must be finite and positive, got {value}")
                setattr(self, name, value)
        if self.T_scale is not None and not (np.isfinite(self.T_scale) and self.T_scale > 0):
            raise ValueError(f"OCP.T_scale must be finite and positive, got {self.T_scale}")
        for phase in self.phases:
            for name in ("x0_lower", "x0_upper", "u_lower", "u_upper"):
                n = self.nx if name.startswith("x") else self.nu
                value = np.broadcast_to(np.asarray(getattr(phase, name), dtype=float), (n,)).copy()
                setattr(phase, name, value)

    @property
    def scaled(self) -> bool:
        """Whether any variable has a scale other than 1."""
        return any(v is not None for v in (self.x_scale, self.u_scale, self.T_scale))

    @property
    def nx(self) -> int:
        return int(self.dynamics.size1_in(0))

    @property
    def nu(self) -> int:
        return int(self.dynamics.size1_in(1))

    @property
    def free_time(self) -> bool:
        return self.T is None

    @property
    def cost_names(self) -> list[str]:
        return list(self.running_costs)

    def weight_vector(self, weights: dict[str, float] | None = None) -> np.ndarray:
        """NLP parameter vector [w_T, w_1, ...] from ``weights`` (default: the OCP's)."""
        w = {**self.weights, **(weights or {})}
        return np.array([w["time"], *(w[k] for k in self.cost_names)], dtype=float)

    def path_function(self) -> tuple[ca.Function | None, np.ndarray, np.ndarray]:
        """All path constraints stacked: g(x, u), lower, upper."""
        if not self.path:
            return None, np.zeros(0), np.zeros(0)
        x, u = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu)
        g = ca.vertcat(*[c.function(x, u) for c in self.path])
        lo = np.concatenate([c.lower for c in self.path])
        hi = np.concatenate([c.upper for c in self.path])
        return ca.Function("path", [x, u], [g]), lo, hi
