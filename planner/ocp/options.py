"""The option tables of CasADi's NLP and QP solvers, in one place.

The planner's :class:`~planner.ocp.nlp.Solver` and both NMPC controllers build their
``casadi.nlpsol`` options here: quiet output, the iteration cap and the tolerance in each
solver's own words, plus what the caller adds (IPOPT's warm start, fatrop's equality flags,
sqpmethod's Hessian and QP solver).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .._blas import single_threaded_solver_blas
from ..options import QP_SOLVERS  # noqa: F401  (one list, casadi-free)

if TYPE_CHECKING:
    from .receding import ShootingLayout

NLP_SOLVERS: tuple[str, ...] = ("ipopt", "fatrop", "sqpmethod")


def qp_options(
    qpsol: str, layout: ShootingLayout | None = None, max_iterations: int | None = None
) -> dict[str, Any]:
    """Options of sqpmethod's QP solver: quiet, no error on failure (sqpmethod reports no QP
    status either way; :class:`~planner.control.NMPC` checks the step itself); OSQP
    warm-started and tight; HPIPM told the stage structure of ``layout``. ``max_iterations``
    [-] replaces the QP solver's iteration cap (None: qrqp's own 1000, OSQP 4000, HPIPM 50)."""
    if max_iterations is not None and (isinstance(max_iterations, bool) or int(max_iterations) < 1):
        raise ValueError(f"QP max_iterations: expected a whole number >= 1, got {max_iterations}")
    if qpsol == "qrqp":
        options: dict[str, Any] = {"print_iter": False, "print_header": False, "error_on_fail": False}
        if max_iterations is not None:
            options["max_iter"] = int(max_iterations)
        return options
    if qpsol == "osqp":
        cap = 4000 if max_iterations is None else int(max_iterations)
        return {
            "error_on_fail": False,
            "warm_start_primal": True,
            "warm_start_dual": True,
            "osqp": {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": cap, "polish": True},
        }
    if qpsol == "hpipm":
        if layout is None:
            raise ValueError("hpipm needs the stage structure of a shooting layout")
        N, nx, nu = layout.N, layout.nx, layout.nu
        return {
            "N": N,
            "nx": [nx] * (N + 1),
            "nu": [nu] * N + [0],
            "ng": [nx] + [0] * N,
            "error_on_fail": False,
            "hpipm": {"mode": "robust", "iter_max": 50 if max_iterations is None else int(max_iterations)},
        }
    raise ValueError(f"unknown QP solver {qpsol!r}; expected one of {QP_SOLVERS}")


def ipopt_warm_start(mu_init: float, wall_time: float | None = None) -> dict[str, Any]:
    """IPOPT options for a solve that starts at a previous solution: its point and a small
    barrier parameter ``mu_init`` [-]; ``wall_time`` [s] caps the solve's duration."""
    options: dict[str, Any] = {"warm_start_init_point": "yes", "mu_init": mu_init}
    if wall_time is not None:
        options["max_wall_time"] = float(wall_time)
    return options


def nlp_options(
    name: str,
    max_iterations: int,
    tolerance: float,
    *,
    table: Mapping[str, Any] | None = None,
    qpsol: str = "qrqp",
    qpsol_options: Mapping[str, Any] | None = None,
    **nlpsol: Any,
) -> dict[str, Any]:
    """The ``casadi.nlpsol`` options of solver ``name`` (one of :data:`NLP_SOLVERS`), quiet. For
    IPOPT it also sets the OpenBLAS of its linear solver to one thread, once per process
    (:func:`planner._blas.single_threaded_solver_blas`, which says why).

    Args:
        max_iterations: the iteration cap [-]; tolerance: the convergence tolerance [-]
            (sqpmethod: on the primal and the dual infeasibility).
        table: more options of the solver's own table (IPOPT's ``ipopt``, fatrop's ``fatrop``;
            sqpmethod's top level); they win over the defaults here.
        qpsol, qpsol_options: sqpmethod's QP solver and its options (default :func:`qp_options`).
        nlpsol: options of CasADi's nlpsol itself (``expand``, ``equality``, ``hess_lag``, ...).
    """
    table = dict(table or {})
    if name == "ipopt":
        single_threaded_solver_blas()  # MUMPS on one BLAS thread: planner/_blas.py
    if name in ("ipopt", "fatrop"):
        quiet = {"print_level": 0, "sb": "yes"} if name == "ipopt" else {"print_level": 0}
        outer: dict[str, Any] = {"print_time": False}
        if name == "fatrop":
            outer["structure_detection"] = "auto"
        return {**outer, **nlpsol, name: {**quiet, "max_iter": max_iterations, "tol": tolerance, **table}}
    if name == "sqpmethod":
        options = {
            "print_time": False,
            "print_header": False,
            "print_iteration": False,
            "print_status": False,
            "max_iter": max_iterations,
            "tol_pr": tolerance,
            "tol_du": tolerance,
            "qpsol": qpsol,
            "qpsol_options": dict(qp_options(qpsol) if qpsol_options is None else qpsol_options),
        }
        return {**options, **nlpsol, **table}
    raise ValueError(f"unknown NLP solver {name!r}; expected one of {NLP_SOLVERS}")


__all__ = ["NLP_SOLVERS", "QP_SOLVERS", "ipopt_warm_start", "nlp_options", "qp_options"]
