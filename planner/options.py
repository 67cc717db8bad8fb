"""The options of the algorithms whose settings a problem file carries: plain frozen dataclasses
(no CasADi, no Pinocchio), taken by the algorithms and read by the problem schema for its
defaults, so that every default exists once."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

QP_SOLVERS: tuple[str, ...] = ("qrqp", "osqp", "hpipm")
"""The QP solvers of sqpmethod."""
NMPC_SOLVERS: tuple[str, ...] = ("sqpmethod", "fatrop", "ipopt")
"""The NLP solvers NMPC runs."""


@dataclass(frozen=True)
class NMPCOptions:
    """The settings of :class:`planner.control.NMPC` (see its module docstring), every one with its default; the
    problem schema (``verify.nmpc``) takes its defaults from here."""

    horizon: int = 25
    """N, the number of shooting steps [-]."""
    dt: float = 0.02
    """Step length [s]; the controller re-solves every dt (see ``hold``)."""
    substeps: int = 2
    """RK4 steps per shooting step [-]."""
    Q: float | Sequence[float] | np.ndarray | None = None
    """Stage weight on x - x_ref [1/rad^2, 1/(rad/s)^2]: a scalar, a diagonal or a matrix
    (None: 10 per angle, 1 per velocity, sized by the robot)."""
    R: float | Sequence[float] | np.ndarray = 0.1
    """Stage weight on u - u_ref [1/(N m)^2]: a scalar, a diagonal or a matrix."""
    Qf: str | Sequence[float] | np.ndarray = "lqr"
    """Terminal weight: ``"lqr"`` (the Riccati solution at the goal equilibrium) or a matrix."""
    solver: str = "sqpmethod"
    """NLP solver: ``sqpmethod``, ``fatrop`` or ``ipopt``."""
    qpsol: str = "qrqp"
    """QP solver of sqpmethod: ``qrqp``, ``osqp`` or ``hpipm``."""
    rti: bool = True
    """sqpmethod only: one SQP step per sample (real-time iteration) instead of converging."""
    hessian: str = "gauss-newton"
    """sqpmethod only: ``gauss-newton`` (the cost's constant Hessian) or ``exact``."""
    max_iterations: int = 100
    """Iteration cap of the converging solvers [-]."""
    tolerance: float = 1e-6
    """Convergence tolerance of the converging solvers [-]."""
    qp_max_iterations: int | None = None
    """sqpmethod only: the QP solver's iteration cap [-] (qrqp ``max_iter``, OSQP ``max_iter``,
    HPIPM ``iter_max``; None: the defaults of :func:`planner.ocp.options.qp_options`)."""
    qp_tolerance: float = 1e-6
    """Real-time iteration only: a step whose KKT residual in the QP it solved exceeds this
    (relative to the QP's data, see :mod:`planner.control.nmpc`) is a QP failure [-]."""
    u_max: float | Sequence[float] | None = None
    """Torque bounds [N m], a scalar or one per actuated joint (None: ``robot.effort_limit``;
    inf: unbounded)."""
    joint_limits: bool = False
    """Also bound q by the model's position limits and v by ``robot.velocity_limit`` on stages
    1..N (finite limits only)."""
    codegen: bool = False
    """Generate, compile and load C (see the module docstring); falls back to the interpreted
    functions with a warning if there is no compiler."""
    time_budget: float | None = None
    """A solve slower than this [s] (``time.perf_counter``) is not applied (None: no budget)."""
    wrap: bool | None = None
    """Compare angles modulo 2 pi with the reference (None: unless ``joint_limits``)."""
    hold: bool = True
    """Solve only every dt and apply the plan in between (for a loop faster than 1/dt)."""
    warmup_iterations: int = 20
    """In :meth:`planner.control.NMPC.reset`, iterate the first OCP to convergence (RTI steps, or one converging
    solve), untimed, before the loop starts [-]; 0: no warm-up."""


@dataclass(frozen=True)
class NMPCSlidingModeOptions:
    """The settings of :class:`planner.control.NMPCSlidingMode`, every one with its default; the problem schema
    (``verify.nmpc_ftsm``) takes its defaults from here."""

    frame: str = "tip"
    """The frame that must reach the target."""
    horizon: int = 20
    """N, the number of shooting steps [-] (a receding horizon of N dt)."""
    dt: float = 0.1
    """Shooting step [s]."""
    substeps: int = 2
    """RK4 steps per shooting step [-]."""
    replan: float | None = None
    """Re-planning period [s] (None: dt)."""
    end_weight: float = 1e4
    """W_p, the terminal weight on the end-point error [1/m^2]."""
    stage_weight: float = 10.0
    """w_p, the stage weight on the end-point error [1/(m^2 s)]."""
    velocity_weight: float = 100.0
    """W_v, the terminal weight on the joint velocities [s^2/rad^2]."""
    R: float = 0.01
    """Torque weight [1/(N^2 m^2 s)]."""
    u_max: float | Sequence[float] | None = None
    """Torque bounds of the plan [N m] (None: ``robot.effort_limit``)."""
    ftsm: Mapping[str, float] | None = None
    """Keyword arguments of the sliding-mode tracker (alpha, beta, p, k1, k2, r; None: its own
    defaults)."""
    max_iterations: int = 100
    """IPOPT's iteration cap per re-plan [-]."""
