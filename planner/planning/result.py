"""The result of :func:`planner.planning.plan` and its ``summary.json``."""

from __future__ import annotations

import platform
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin

from .._version import __version__
from ..guesses.rewinding import RewindingResult
from ..ocp.search import SearchResult
from ..ocp.solve import OCPSolution
from ..problem import Problem
from ..robot import Robot
from ..tasks import TaskOCP
from ..trajectory import Trajectory, Verification
from .candidates import Candidate
from .screening import Screening


@dataclass
class PlanResult:
    """Everything a solve produced; :meth:`summary` is what ``summary.json`` holds."""

    problem: Problem
    robot: Robot
    task: TaskOCP
    status: str
    reason: str
    solution: OCPSolution | None
    trajectory: Trajectory | None
    verification: Verification | None
    rewinding: RewindingResult | None = None
    search: SearchResult | None = None
    screening: Screening | None = None
    scales: dict | None = None
    """The robot's scales that set the search's defaults (random-path search)."""
    check: dict | None = None
    """The independent check of the trajectory (:func:`planner.check`, without re-simulation:
    ``planner check`` runs that on the written CSV)."""
    time_budget: dict | None = None
    """The plan's wall-time budget: seconds, elapsed, spent, what was skipped."""
    candidates: list[Candidate] = field(default_factory=list)
    winner: str = ""
    total_time_s: float = 0.0

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    @property
    def sample_period(self) -> float:
        """The outputs' sample period [s]: ``outputs.sample_period``, or the finer one at which the
        independent check resolves the plan (:func:`planner.planning.pipeline._independent_check`)."""
        finer = (self.check or {}).get("sample_period")
        return float(finer if finer is not None else self.problem.outputs.sample_period)

    def summary(self) -> dict:
        """The ``summary.json`` record: status and reason, solver figures (iterations, build and
        solve times [s]), T* [s], cost, peak |u| per joint [N m], verification figures, the
        transcription, the guesses' records (rewinding, multistart), candidates, steps, versions."""
        sol, ver = self.solution, self.verification
        out = {
            "status": self.status,
            "reason": self.reason,
            "problem": self.problem.name,
            "robot": self.robot.name,
            "solver": self.problem.solver.name,
            **_solver_figures(sol),
            "total_time_s": self.total_time_s,
            "final_time": sol.T if sol else None,
            "cost": sol.cost if sol else None,
            "max_abs_u": self._max_abs_u(),
            "max_passive_residual": ver.max_passive_residual if ver else None,
            "max_bound_violation": ver.max_bound_violation if ver else None,
            "max_boundary_error": ver.max_boundary_error if ver else None,
            "transcription": self._transcription(),
        }
        if ver is not None:
            out["verification"] = {
                "ok": ver.ok,
                "samples": ver.samples,
                "passive_tolerance": ver.passive_tolerance,
                "bound_tolerance": ver.bound_tolerance,
            }
        out.update(self._comparisons())
        if self.search is not None:
            out["multistart"] = {
                "seed": self.search.seed,
                "starts": self.search.starts,
                "successes": self.search.successes,
                "best_costs": self.search.costs,
                "solve_time_s": self.search.solve_time_s,
            }
        if self.screening is not None:
            out["screening"] = self.screening.summary()
        if self.scales is not None:
            out["scales"] = self.scales
        if self.check is not None:
            out["check"] = self.check
        if self.time_budget is not None:
            out["time_budget"] = self.time_budget
        out["candidates"] = [c.as_dict() for c in self.candidates]
        out["winner"] = self.winner
        out["steps"] = [s.as_dict() for s in sol.steps] if sol else []
        out["versions"] = {
            "planner": __version__,
            "pinocchio": pin.__version__,
            "casadi": ca.__version__,
            "python": platform.python_version(),
        }
        return out

    def _max_abs_u(self) -> dict[str, float]:
        if self.trajectory is None:
            return {}
        per_interval = self.problem.outputs.verification.samples_per_interval
        u = self.trajectory.u(self.trajectory.dense_times(per_interval))
        return {j: float(np.max(np.abs(u[:, k]))) for k, j in enumerate(self.robot.actuated)}

    def _transcription(self) -> dict:
        tr, sol = self.problem.transcription, self.solution
        return {
            "method": tr.method,
            "degree": tr.degree if tr.method in ("radau", "legendre") else None,
            "rk4_steps": tr.rk4_steps if tr.method == "multiple_shooting" else None,
            "intervals_initial": tr.intervals,
            "intervals": sol.disc.N if sol else None,
            "degree_final": getattr(sol.disc.method, "degree", None) if sol else None,
            "interval_lengths": tr.interval_lengths,
        }

    def _comparisons(self) -> dict:
        sol, out = self.solution, {}
        if self.rewinding is not None:
            out["rewinding"] = self.rewinding.summary()
            if sol is not None and self.rewinding.t_d > 0:
                out["comparison"] = {
                    "rewinding_t_d": self.rewinding.t_d,
                    "final_time": sol.T,
                    "final_time_over_rewinding_t_d": sol.T / self.rewinding.t_d,
                }
        if sol is not None and self.problem.references:
            comparison = out.setdefault("comparison", {"final_time": sol.T})
            for name, value in self.problem.references.items():
                comparison[name] = value
                comparison[f"final_time_over_{name}"] = sol.T / value
        return out


def _solver_figures(sol: OCPSolution | None) -> dict:
    return {
        "solver_status": sol.result.status if sol else "not run",
        "iterations": sol.steps[-1].iterations if sol else 0,
        "iterations_total": sol.iterations if sol else 0,
        "build_time_s": sol.steps[0].build_time_s if sol else 0.0,
        "solve_time_s": sol.steps[-1].solve_time_s if sol else 0.0,
        "build_time_total_s": sum(s.build_time_s for s in sol.steps) if sol else 0.0,
        "solve_time_total_s": sol.solve_time_s if sol else 0.0,
    }
