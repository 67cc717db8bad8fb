"""Solving a :class:`~planner.ocp.transcription.Discretization` with a CasADi NLP solver."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..codegen import EXACT_FLAGS, compiled_nlpsol, nlp_codegen_enabled
from ..errors import SolveError
from .derivatives import assembled_nlp, scaled_nlp
from .options import NLP_SOLVERS, nlp_options
from .transcription import Discretization

SOLVERS = NLP_SOLVERS


@dataclass
class SolverSettings:
    """Which NLP solver, with what limits; ``options`` go to the solver's own option table
    (for IPOPT, e.g. ``{"mu_strategy": "adaptive"}``)."""

    name: str = "ipopt"
    max_iterations: int = 3000
    tolerance: float = 1e-8
    options: dict[str, Any] = field(default_factory=dict)
    progress: bool = False
    """Show live iteration, objective and infeasibility on the terminal (stderr)."""
    assembled: bool = True
    """IPOPT's derivatives assembled from one interval's (:mod:`planner.ocp.derivatives`);
    False: CasADi differentiates the whole NLP (the reference they are tested against)."""
    codegen: bool = False
    """The NLP's functions (f, g and the derivatives IPOPT calls) generated as C and compiled
    (:data:`planner.codegen.EXACT_FLAGS`, cached on disk): the same iterates to the last bit, 36 %
    less CPU in a coarse solve of the zoo's acrobot_unit (the rest is IPOPT's linear algebra), for
    a compile of 1-2 s on a coarse mesh (3.5-6.5 s on a fine degree-5 one) the first time a mesh
    is seen.
    Worth it where one NLP is solved from many starts (the screening); the interpreted functions
    where no compiler works (with a warning) or ``PLANNER_CODEGEN=0``."""


@dataclass
class NLPResult:
    w: np.ndarray
    cost: float
    success: bool
    status: str
    iterations: int
    solve_time_s: float
    infeasibility: float


class _ProgressCallback(ca.Callback):
    """Prints iteration, objective and infeasibility in place on stderr (rich)."""

    def __init__(self, name: str, nw: int, ng: int, lbg: np.ndarray, ubg: np.ndarray, label: str) -> None:
        ca.Callback.__init__(self)
        self.nw, self.ng, self.lbg, self.ubg, self.label = nw, ng, lbg, ubg, label
        self.iteration = 0
        self.last = 0.0
        from rich.console import Console

        self.console = Console(stderr=True)
        self.construct(name, {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name in ("f",):
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nw)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        self.iteration += 1
        now = time.perf_counter()
        if now - self.last > 0.1:
            self.last = now
            g = np.asarray(arg[2]).ravel()
            infeasibility = float(np.max(np.maximum(self.lbg - g, g - self.ubg), initial=0.0))
            self.console.print(
                f"  {self.label} iter {self.iteration:4d}  objective {float(arg[1]):.6g}  "
                f"infeasibility {infeasibility:.2e}",
                end="\r",
                highlight=False,
            )
        return [0]


def _solver_options(settings: SolverSettings) -> dict[str, Any]:
    name = settings.name
    if name not in SOLVERS:
        raise SolveError(f"unknown NLP solver {name!r}; expected one of {SOLVERS}")
    table = dict(settings.options)
    if name == "ipopt":
        table = {"constr_viol_tol": settings.tolerance, **table}
    elif name == "sqpmethod":
        table = {"convexify_strategy": "regularize", **table}
    return nlp_options(name, settings.max_iterations, settings.tolerance, table=table, expand=True)


class Solver:
    """An NLP solver for one discretization, built once and called with different guesses
    and cost weights (the weights are NLP parameters)."""

    def __init__(self, disc: Discretization, settings: SolverSettings, label: str = "") -> None:
        self.disc = disc
        self.settings = settings
        t0 = time.perf_counter()
        opts = _solver_options(settings)
        if settings.name == "fatrop":
            opts["equality"] = [bool(lo == hi) for lo, hi in zip(disc.lbg, disc.ubg)]
        self._callback = None
        if settings.progress and sys.stderr.isatty():
            self._callback = _ProgressCallback(
                f"progress_{id(self)}", disc.w.numel(), disc.g.numel(), disc.lbg, disc.ubg, label
            )
            opts["iteration_callback"] = self._callback
        problem = {"x": disc.w, "p": disc.p, "f": disc.f, "g": disc.g}
        self.scale = disc.variable_scale()
        if settings.name == "ipopt" and settings.assembled and disc.block is not None:
            problem, derivatives = assembled_nlp(disc.w, disc.p, disc.g, disc.block)
            if disc.ocp.scaled:
                problem, derivatives = scaled_nlp(problem, derivatives, self.scale)
            opts.update(derivatives, expand=False)
        elif disc.ocp.scaled:
            problem = scaled_nlp(problem, {}, self.scale)[0]
        try:
            self.nlpsol = ca.nlpsol("nlp", settings.name, problem, opts)
            compiled = None
            if settings.codegen and nlp_codegen_enabled():
                compiled = compiled_nlpsol("nlp", settings.name, self.nlpsol, opts, EXACT_FLAGS)
            self.compiled = compiled is not None
            if compiled is not None:
                self.nlpsol = compiled
        except RuntimeError as exc:
            raise SolveError(f"solver {settings.name}: {exc}") from exc
        self.build_time_s = time.perf_counter() - t0

    def solve(
        self,
        w0: np.ndarray,
        weights: np.ndarray,
        lbw: np.ndarray | None = None,
        ubw: np.ndarray | None = None,
    ) -> NLPResult:
        disc = self.disc
        lbw = disc.lbw if lbw is None else lbw
        ubw = disc.ubw if ubw is None else ubw
        w0 = np.clip(np.nan_to_num(np.asarray(w0, dtype=float)), lbw, ubw)
        d = self.scale
        t0 = time.perf_counter()
        try:
            out = self.nlpsol(x0=w0 / d, p=weights, lbx=lbw / d, ubx=ubw / d, lbg=disc.lbg, ubg=disc.ubg)
        except RuntimeError as exc:  # evaluation errors (NaN) inside the solver
            return NLPResult(
                w0, float("nan"), False, f"error: {exc}"[:200], 0, time.perf_counter() - t0, float("inf")
            )
        elapsed = time.perf_counter() - t0
        stats = self.nlpsol.stats()
        w = np.asarray(out["x"]).ravel() * d
        g = np.asarray(out["g"]).ravel()
        infeasibility = float(np.max(np.maximum(disc.lbg - g, g - disc.ubg), initial=0.0))
        infeasibility = max(infeasibility, float(np.max(np.maximum(lbw - w, w - ubw), initial=0.0)))
        status = str(stats.get("return_status", "unknown"))
        iterations = int(stats.get("iter_count", 0))
        success = bool(stats.get("success", False))
        if self._callback is not None:
            self._callback.console.print(" " * 100, end="\r")
        return NLPResult(w, float(out["f"]), success, status, iterations, elapsed, infeasibility)
