"""Global search by multistart on a coarse multiple-shooting transcription.

Time-optimal swing-ups have many local minima (one per swing pattern); a collocation solve on
a fine uniform mesh stays in the basin of its guess. The search below optimizes a few
constant-control arcs whose durations are variables (a switching-time parameterization of
bang-bang control, integrated with RK4), from random bang-bang controls simulated forward with
the OCP's own dynamics, and returns the best distinct solutions as guesses for the fine
transcription. Starts are drawn from a seeded generator, so the search is deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .guess import Guess, from_piecewise
from .nlp import SolverSettings
from .problem import OCP
from .solve import OCPSolver, Schedule, uniform_fractions
from .transcription import MultipleShooting


@dataclass
class SearchResult:
    guesses: list[Guess]
    """Best distinct solutions, best first."""
    costs: list[float]
    starts: int
    successes: int
    solve_time_s: float
    seed: int


# Longer than 80 lines: one start (random arcs, rollout, solve) inline in the loop; the global
# search of the planning issue (parallel starts behind an executor) replaces it.
def multistart(
    ocp: OCP,
    x0: np.ndarray,
    *,
    starts: int = 8,
    arcs: int = 12,
    rk4_step: float = 0.05,
    max_arc: float | None = None,
    keep: int = 3,
    seed: int = 0,
    settings: SolverSettings | None = None,
    torque_scale: float | None = None,
    T_reference: float | None = None,
    schedule: Schedule | None = None,
) -> SearchResult:
    """Multistart search (see the module docstring).

    Args:
        x0: start state of the forward simulations (the OCP's initial state).
        arcs: constant-control arcs; their durations are bounded by [0, max_arc].
        rk4_step: largest RK4 step inside an arc [s].
        max_arc: default 1.25 T_reference / arcs.
        torque_scale: amplitude of the random controls where the control is unbounded [N m].
        T_reference: typical horizon [s] for the random starts (default: the OCP's guess).
    """
    rng = np.random.default_rng(seed)
    T_hi = ocp.T if ocp.T is not None else ocp.T_bounds[1]
    T_lo = ocp.T if ocp.T is not None else ocp.T_bounds[0]
    reference = ocp.T if ocp.T is not None else (T_reference or ocp.T_guess)
    max_arc = max_arc or 1.25 * reference / arcs
    steps = max(1, math.ceil(max_arc / rk4_step))
    method = MultipleShooting(steps)
    settings = settings or SolverSettings(max_iterations=150)
    solver = OCPSolver(
        ocp, method, settings, optimize_lengths=True, absolute_length_bounds=(0.0, max_arc), label="search"
    )
    disc, _, _ = solver.solver(uniform_fractions(arcs))
    integrate = method.interval_integrator(ocp)
    nu = ocp.nu
    amplitude = np.where(np.isfinite(ocp.u_upper), ocp.u_upper, torque_scale or 1.0)
    amplitude = np.where(np.isfinite(ocp.u_lower) & (ocp.u_lower == 0), 0.0, amplitude)  # slack variables
    found: list[tuple[float, Guess]] = []
    successes, elapsed = 0, 0.0
    for start in range(starts):
        if ocp.T is not None:
            T0 = ocp.T
        else:
            T0 = float(np.clip(reference * rng.uniform(0.5, 1.5), T_lo, min(T_hi, arcs * max_arc)))
        h = np.minimum(rng.dirichlet(np.ones(arcs)) * T0, max_arc)
        if ocp.T is not None:
            h = h * (ocp.T / h.sum())
        signs = rng.choice([-1.0, 1.0], size=nu) * (-1.0) ** np.arange(arcs)[:, None]
        U = (signs * rng.uniform(0.5, 1.0, (arcs, nu)) * amplitude).T  # nu x arcs
        X = [np.asarray(x0, dtype=float)]
        for k in range(arcs):
            X.append(np.asarray(integrate(X[-1], U[:, k], h[k])[0])[:, -1])
        X = np.array(X).T
        if not np.all(np.isfinite(X)):
            continue
        w0 = disc.pack({"X": X, "inner": np.zeros((0, arcs)), "U": U, "h": h, "T": float(h.sum())})
        solution = solver.solve(w0, uniform_fractions(arcs), schedule)
        elapsed += solution.solve_time_s
        if not solution.success:
            continue
        successes += 1
        guess = from_piecewise(
            solution.state_pp(),
            solution.breaks,
            solution.controls,
            f"multistart {start}",
            {"start": start, "T": solution.T},
        )
        found.append((solution.cost, guess))
    found.sort(key=lambda item: item[0])
    distinct: list[tuple[float, Guess]] = []
    for cost, guess in found:
        if all(abs(cost - c) > 1e-3 * max(1.0, abs(c)) for c, _ in distinct):
            distinct.append((cost, guess))
        if len(distinct) == keep:
            break
    return SearchResult(
        guesses=[g for _, g in distinct],
        costs=[c for c, _ in distinct],
        starts=starts,
        successes=successes,
        solve_time_s=elapsed,
        seed=seed,
    )
