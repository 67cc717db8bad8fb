"""Solving an OCP: continuation schedules and mesh refinement on one transcription."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .guess import Guess, from_piecewise
from .nlp import NLPResult, Solver, SolverSettings
from .problem import OCP
from .transcription import Discretization, Transcription

if TYPE_CHECKING:  # SciPy's interpolate module loads lazily (light commands start fast)
    from scipy.interpolate import PPoly


@dataclass
class Step:
    """One NLP solve of a continuation or a mesh-refinement round."""

    label: str
    weights: dict[str, float]
    torque_scale: float
    intervals: int
    status: str
    success: bool
    iterations: int
    cost: float
    T: float
    build_time_s: float
    solve_time_s: float
    max_residual: float | None = None

    def as_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items()}


@dataclass
class OCPSolution:
    """The last solve of a schedule, with its history."""

    disc: Discretization
    values: dict[str, np.ndarray]
    result: NLPResult
    steps: list[Step] = field(default_factory=list)

    @property
    def T(self) -> float:
        return float(self.values["T"])

    @property
    def success(self) -> bool:
        return self.result.success

    @property
    def cost(self) -> float:
        return self.result.cost

    @property
    def breaks(self) -> np.ndarray:
        return self.disc.breaks(self.values)

    @property
    def controls(self) -> np.ndarray:
        """Interval controls (N x nu of the OCP, slack variables included)."""
        return self.disc.control_values(self.values)

    def state_pp(self) -> PPoly:
        return self.disc.state_pp(self.values)[0]

    def as_guess(self, label: str = "previous solution") -> Guess:
        return from_piecewise(self.state_pp(), self.breaks, self.controls, label)

    @property
    def build_time_s(self) -> float:
        return sum(s.build_time_s for s in self.steps)

    @property
    def solve_time_s(self) -> float:
        return sum(s.solve_time_s for s in self.steps)

    @property
    def iterations(self) -> int:
        return sum(s.iterations for s in self.steps)


@dataclass(frozen=True)
class ContinuationStep:
    """One solve of a continuation schedule."""

    weights: Mapping[str, float] = field(default_factory=dict)
    """Overrides of the OCP's weights for this solve."""
    torque_scale: float = 1.0
    """Factor on the torque bounds [-]."""
    fix_time: bool = False
    """Hold the final time at its warm-start value (a fixed-horizon solve that makes a rough
    guess dynamically consistent before the time is optimized)."""


@dataclass
class Schedule:
    """Solves in order, each warm-starting the next. Steps are :class:`ContinuationStep`s (a tuple
    ``(weights, torque_scale[, fix_time])`` is read as one)."""

    steps: list[ContinuationStep]

    def __post_init__(self) -> None:
        self.steps = [s if isinstance(s, ContinuationStep) else ContinuationStep(*s) for s in self.steps]

    @classmethod
    def single(cls) -> Schedule:
        return cls([ContinuationStep()])


REFINE_IPOPT_OPTIONS = {"mu_init": 1e-6, "bound_push": 1e-9, "bound_frac": 1e-9}
"""IPOPT options of the re-solves of mesh refinement: the guess (the coarse solution) is already
near the optimum, with controls on their bounds; the default barrier (mu_init 0.1) and bound push
(1e-2) would first move it far away. The problem's own solver options take precedence."""


class OCPSolver:
    """Builds (and caches) the NLP of an OCP on a mesh, and runs schedules on it."""

    def __init__(
        self,
        ocp: OCP,
        transcription: Transcription,
        settings: SolverSettings,
        *,
        optimize_lengths: bool = False,
        length_bounds: tuple[float, float] = (0.2, 5.0),
        absolute_length_bounds: tuple[float, float] | None = None,
        label: str = "",
    ) -> None:
        self.ocp = ocp
        self.transcription = transcription
        self.settings = settings
        self.optimize_lengths = optimize_lengths
        self.length_bounds = length_bounds
        self.absolute_length_bounds = absolute_length_bounds
        self.label = label
        self._cache: dict[tuple, tuple[Discretization, Solver, float]] = {}

    def with_transcription(self, transcription: Transcription) -> OCPSolver:
        """A solver of the same OCP and settings on another transcription (its own NLP cache)."""
        return self._copy(transcription, self.settings)

    def with_settings(self, settings: SolverSettings) -> OCPSolver:
        """A solver of the same OCP and transcription with other settings (its own NLP cache)."""
        return self._copy(self.transcription, settings)

    def _copy(self, transcription: Transcription, settings: SolverSettings) -> OCPSolver:
        return OCPSolver(
            self.ocp,
            transcription,
            settings,
            optimize_lengths=self.optimize_lengths,
            length_bounds=self.length_bounds,
            absolute_length_bounds=self.absolute_length_bounds,
            label=self.label,
        )

    def solver(
        self, fractions: np.ndarray, warm: bool = False, groups: np.ndarray | None = None
    ) -> tuple[Discretization, Solver, float]:
        """(discretization, solver, build time [s]); the build time is 0 when cached. ``warm``:
        IPOPT set up for a guess that is already near the optimum (mesh refinement). ``groups``:
        phases of free duration (see ``Transcription.build``'s ``length_groups``)."""
        key = (*np.round(np.asarray(fractions, dtype=float) / np.sum(fractions), 15), warm)
        if groups is not None:
            key = (*key, "phases", *np.asarray(groups, dtype=np.int64).tolist())
        if key in self._cache:
            disc, solver, _ = self._cache[key]
            return disc, solver, 0.0
        t0 = time.perf_counter()
        disc = self.transcription.build(
            self.ocp,
            np.asarray(fractions, dtype=float),
            optimize_lengths=self.optimize_lengths,
            length_bounds=self.length_bounds,
            absolute_length_bounds=self.absolute_length_bounds if groups is None else None,
            length_groups=groups,
        )
        settings = self.settings
        if warm and settings.name == "ipopt":
            settings = dataclasses.replace(settings, options={**REFINE_IPOPT_OPTIONS, **settings.options})
        solver = Solver(disc, settings, self.label)
        build = time.perf_counter() - t0
        self._cache[key] = (disc, solver, build)
        return disc, solver, build

    def solve(
        self,
        guess: Guess | np.ndarray,
        fractions: np.ndarray,
        schedule: Schedule | None = None,
        *,
        warm: bool = False,
        groups: np.ndarray | None = None,
    ) -> OCPSolution:
        """Run the schedule from the guess; returns the last solve (even if it failed).

        A step that fails keeps the previous step's solution as the next warm start. ``warm``:
        the guess is a solution on a coarser mesh (see :data:`REFINE_IPOPT_OPTIONS`). ``groups``:
        phases of free duration on the mesh (:meth:`solver`).
        """
        schedule = schedule or Schedule.single()
        disc, solver, build = self.solver(fractions, warm, groups)
        w = guess if isinstance(guess, np.ndarray) else disc.guess(guess.state, guess.control, guess.T)
        steps: list[Step] = []
        for i, step in enumerate(schedule.steps):
            weights, scale, fix_time = dict(step.weights), step.torque_scale, step.fix_time
            lbw, ubw = self._scaled_bounds(disc, scale)
            if fix_time and "T" in disc.index:
                t_index = disc.index["T"]
                lbw[t_index] = ubw[t_index] = np.clip(w[t_index], disc.lbw[t_index], disc.ubw[t_index])
            elif fix_time and "H" in disc.index:  # optimized lengths (phases): the mesh held as it is
                h_index = disc.index["H"]
                lbw[h_index] = ubw[h_index] = np.clip(w[h_index], disc.lbw[h_index], disc.ubw[h_index])
            result = solver.solve(w, self.ocp.weight_vector(weights), lbw=lbw, ubw=ubw)
            values = disc.unpack(result.w)
            steps.append(
                Step(
                    label=f"{self.label} step {i + 1}/{len(schedule.steps)}{' (fixed T)' if fix_time else ''}".strip(),
                    weights={**self.ocp.weights, **weights},
                    torque_scale=scale,
                    intervals=disc.N,
                    status=result.status,
                    success=result.success,
                    iterations=result.iterations,
                    cost=result.cost,
                    T=float(values["T"]),
                    build_time_s=build if i == 0 else 0.0,
                    solve_time_s=result.solve_time_s,
                )
            )
            if result.success or i == 0:
                w = result.w
            last = result
        values = disc.unpack(last.w)
        return OCPSolution(disc, values, last, steps)

    def _scaled_bounds(self, disc: Discretization, scale: float) -> tuple[np.ndarray, np.ndarray]:
        lbw, ubw = disc.lbw.copy(), disc.ubw.copy()
        if scale != 1.0:
            idx = disc.index["U"]
            lbw[idx] = lbw[idx] * scale
            ubw[idx] = ubw[idx] * scale
        return lbw, ubw

    # ------------------------------------------------------------------ mesh refinement
    def interval_bound_violations(self, solution: OCPSolution, samples: int = 20) -> np.ndarray:
        """Largest violation of the state's path bounds in each interval, on ``samples`` evenly
        spaced points from its start (the transcription bounds the state at its nodes only; the
        polynomial between them can overshoot)."""
        lower, upper = self.ocp.x_lower, self.ocp.x_upper
        bounded = np.isfinite(lower) | np.isfinite(upper)
        if not bounded.any():
            return np.zeros(solution.disc.N)
        t = interval_samples(solution.breaks, samples)
        x = solution.state_pp()(t)[:, bounded]
        over = np.maximum(x - upper[bounded], lower[bounded] - x)
        return np.maximum(over.max(axis=1), 0.0).reshape(-1, samples).max(axis=1)

    def interval_path_violations(self, solution: OCPSolution, samples: int = 20) -> np.ndarray:
        """Largest violation of the path constraints' bounds in each interval, in units of what
        each constraint allows between nodes (:attr:`~planner.ocp.problem.Constraint.between`;
        > 1: more than it allows), on ``samples`` evenly spaced points from its start; zeros
        where no constraint says."""
        checked = [c for c in self.ocp.path if c.between is not None]
        N = solution.disc.N
        if not checked:
            return np.zeros(N)
        t = interval_samples(solution.breaks, samples)
        x = solution.state_pp()(t)
        u = np.repeat(solution.controls, samples, axis=0)
        worst = np.zeros(len(t))
        for c in checked:
            g = np.asarray(c.function.map(len(t))(x.T, u.T), dtype=float).T  # samples x size
            over = np.maximum(np.maximum(g - c.upper, c.lower - g), 0.0)
            allowed = np.asarray(c.between(x, g), dtype=float).reshape(-1)
            worst = np.maximum(worst, np.max(over / allowed, axis=1, initial=0.0))
        return worst.reshape(N, samples).max(axis=1)

    def interval_residuals(self, solution: OCPSolution, samples: int = 20) -> np.ndarray:
        """Largest |residual| in each interval, on ``samples`` evenly spaced points from its start."""
        ocp = self.ocp
        if ocp.residual is None or ocp.residual.size1_out(0) == 0:
            return np.zeros(solution.disc.N)
        pp = solution.state_pp()
        dpp = pp.derivative()
        # interval starts included: for Radau and Legendre they are not collocation points
        t = interval_samples(solution.breaks, samples)
        x, xd = pp(t), dpp(t)
        u = np.repeat(solution.controls, samples, axis=0)
        r = np.asarray(ocp.residual.map(len(t))(x.T, xd.T, u.T))
        return np.max(np.abs(r), axis=0).reshape(-1, samples).max(axis=1)

    def _without_empty_phases(
        self, solution: OCPSolution, groups: np.ndarray, steps: list[Step]
    ) -> tuple[OCPSolution, np.ndarray | None]:
        """The phase solution with the intervals its solve shrank to nothing removed (a switch
        interval whose phase vanished to its 1e-6 s bound, or below 1e-4 of the mean: their
        residual, a derivative over h, is meaningless) and the rest re-solved."""
        h = np.diff(solution.breaks)
        keep = h > max(1e-4 * h.mean(), 2e-6)
        if keep.all():
            return solution, groups
        kept = groups[keep]
        kept = np.concatenate([[0], np.cumsum(kept[1:] != kept[:-1])]).astype(np.int64)
        pruned = self.solve(solution.as_guess("phases"), h[keep], warm=True, groups=kept)
        pruned.steps[-1].label = f"{self.label} {int(kept[-1]) + 1} phases on {len(kept)} intervals".strip()
        steps += pruned.steps
        if not pruned.success:
            return solution, groups
        return pruned, kept

    def refine(
        self,
        solution: OCPSolution,
        tolerance: float,
        *,
        max_rounds: int = 10,
        max_intervals: int = 6000,
        samples: int = 20,
        order: int | None = None,
        bound_tolerance: float | None = None,
        align_switches: bool = False,
        cost_tolerance: float | None = None,
        before_solve: Callable[[OCPSolver, str], bool] | None = None,
    ) -> OCPSolution:
        """Split the intervals whose residual exceeds ``tolerance`` (or whose state overshoots its
        path bounds between nodes by more than ``bound_tolerance``, or where a path constraint
        with :attr:`~planner.ocp.problem.Constraint.between` is violated between nodes by more
        than it allows: a capsule's clearance, a brake's power) and re-solve warm-started,
        until the tolerances hold (or the limits are reached). Each interval with error e is
        split into ceil((e / tolerance)^(1/order)) pieces (at most 8 per round).

        An OCP with :attr:`~planner.ocp.problem.OCP.phases` keeps them: its intervals are split
        within their phases, and ``align_switches`` does not apply.

        ``align_switches``: first re-solve the solution's mesh as phases of free duration, one per
        run of intervals where the controls keep their saturation pattern (:func:`switch_phases`),
        so that each switch of a bang-bang control falls on an interval boundary instead of
        inside an interval (where no polynomial resolves it, and splitting only brackets it);
        the splitting rounds then keep the phases. Without switches, or if that solve fails,
        the uniform splitting alone.

        ``cost_tolerance`` (relative): the controls are piecewise constant, so where a bounded
        control is off its bounds (an interior or singular arc, or the interval that holds a
        switch) the cost keeps a discretization error that the residual does not see (of order
        h^2). Those intervals are also halved, round after round, until the last halving lowered
        the cost by at most 3 x ``cost_tolerance`` x |cost| (the error left after it is about a
        third of its decrease), the cost did not go down, or the mesh would grow beyond 4 x the
        intervals it started from. A control without finite bounds counts as off them
        everywhere.

        A round that splits for the residual alone (no halving, no bound overshoot) and does not
        lower the largest residual ends the refinement on the mesh before it: the residual has
        reached its floor, the NLP's own accuracy, which shorter intervals amplify (on Spong's
        Acrobot at 1e-7 N m, a plan started 1e-10 off its guess went from 1.04e-7 N m on 194
        intervals to 1.2e-4 on 685 by splitting). The round stays on record in the steps.

        ``before_solve(self, what)``, where given, is called before each of the refinement's NLP
        solves (it may change :attr:`settings`, e.g. a wall-time limit for what remains of a
        budget); when it returns False the refinement ends there, on the mesh it has."""
        order = order or getattr(self.transcription, "degree", 3)
        may = before_solve or (lambda _solver, _what: True)
        steps = list(solution.steps)
        if self.ocp.phases:  # the OCP's own phases, kept as they are
            groups = solution.disc.groups
        else:
            groups = switch_phases(solution, self.ocp.u_lower, self.ocp.u_upper) if align_switches else None
        if groups is not None and not self.ocp.phases and may(self, "the switch-aligned re-solve"):
            aligned = self.solve(
                solution.as_guess("phases"), np.diff(solution.breaks), warm=True, groups=groups
            )
            aligned.steps[
                -1
            ].label = f"{self.label} {int(groups[-1]) + 1} phases on {len(groups)} intervals".strip()
            steps += aligned.steps
            if aligned.success:
                solution, groups = self._without_empty_phases(aligned, groups, steps)
            else:
                groups = None
            solution.steps = steps

        def scaled_errors(solution: OCPSolution) -> tuple[np.ndarray, bool]:
            """Per interval, the residual in units of ``tolerance``, or a bound overshoot in units
            of ``bound_tolerance``, or a path constraint's violation in units of what it allows
            between nodes, where larger (> 1: split), and whether any interval overshoots or
            violates; the step records the residual."""
            residuals = self.interval_residuals(solution, samples)
            solution.steps[-1].max_residual = float(residuals.max(initial=0.0))
            ratio = residuals / tolerance
            overshoot = self.interval_path_violations(solution, samples)
            if bound_tolerance is not None:
                overshoot = np.maximum(
                    overshoot, self.interval_bound_violations(solution, samples) / bound_tolerance
                )
            return np.maximum(ratio, overshoot), bool((overshoot > 1.0).any())

        errors, overshoot = scaled_errors(solution)
        stalls = 0
        halving = cost_tolerance is not None
        halving_limit = min(max_intervals, 4 * solution.disc.N)
        for _round in range(max_rounds):
            interior = (
                off_bounds(solution, self.ocp.u_lower, self.ocp.u_upper, mask=self.ocp.halving_controls)
                if halving
                else None
            )
            if errors.max(initial=0.0) <= 1.0 and (interior is None or not interior.any()):
                break
            h = np.diff(solution.breaks)
            pieces = np.ones(len(h), dtype=int)
            over = errors > 1.0
            pieces[over] = np.clip(np.ceil(errors[over] ** (1.0 / order) * 1.2), 2, 8).astype(int)
            halved_round = False
            if interior is not None:
                halved = pieces.copy()
                halved[interior] = np.maximum(halved[interior], 2)
                if halved.sum() <= halving_limit:
                    halved_round = bool(interior.any())
                    pieces = halved
                else:  # the halving ends at 4 x the mesh it started from
                    halving = False
                    if not over.any():
                        break
            if pieces.sum() > max_intervals:
                halving = False  # the residual first; the cost's refinement ends at the limit
                budget = max_intervals - len(h)
                if budget <= 0:
                    break
                ranked = np.argsort(-errors)
                pieces[:] = 1
                for k in ranked:
                    if errors[k] <= 1.0 or budget <= 0:
                        break
                    extra = min(int(np.clip(np.ceil(errors[k] ** (1.0 / order) * 1.2), 2, 8)) - 1, budget)
                    pieces[k] += extra
                    budget -= extra
                if pieces.sum() == len(h):
                    break
            fractions = np.concatenate([np.full(n, hk / n) for hk, n in zip(h, pieces)])
            split = None if groups is None else np.repeat(groups, pieces)
            guess = solution.as_guess("refinement")
            if not may(self, f"mesh refinement round {_round + 1} ({len(fractions)} intervals)"):
                break
            refined = self.solve(guess, fractions, warm=True, groups=split)
            if not refined.success:  # the near-optimum settings can fail where a cold start does not
                refined.steps[-1].label = f"{self.label} refinement {len(fractions)} intervals (warm)".strip()
                steps += refined.steps
                if not may(self, f"the cold re-solve of refinement round {_round + 1}"):
                    break  # the mesh before the round is kept
                refined = self.solve(guess, fractions, groups=split)
            refined.steps[-1].label = f"{self.label} refinement {len(fractions)} intervals".strip()
            if not refined.success:
                steps += refined.steps
                solution = OCPSolution(refined.disc, refined.values, refined.result, steps)
                break
            if halving:
                decrease = solution.cost - refined.cost
                halving = decrease > 3.0 * cost_tolerance * max(abs(refined.cost), 1e-12)
            before = solution.steps[-1].max_residual
            refined_errors, refined_overshoot = scaled_errors(refined)
            steps += refined.steps
            residual_only = not halved_round and not overshoot and before is not None
            if residual_only and refined.steps[-1].max_residual >= before:
                # Split for the residual alone, and the largest residual did not go down: it is
                # at its floor (the NLP's own accuracy, which shorter intervals amplify), and more
                # rounds only grow the mesh. The mesh before the round is kept.
                refined.steps[-1].label += f" (residual not lower: kept {solution.disc.N} intervals)"
                break
            stalled = overshoot and refined_overshoot and refined_errors.max() >= errors.max()
            stalls = stalls + 1 if stalled else 0
            solution, groups, errors, overshoot = refined, split, refined_errors, refined_overshoot
            solution.steps = steps
            if stalls >= 2:  # split twice for a violation between nodes that did not go down
                refined.steps[-1].label += " (violation between nodes not lower twice)"
                break
        solution.steps = steps
        return solution


def interval_samples(breaks: np.ndarray, samples: int) -> np.ndarray:
    """``samples`` evenly spaced times from the start of each interval of ``breaks``, interval
    after interval (the refinement's dense samples)."""
    s = np.arange(samples) / samples
    return (breaks[:-1, None] + np.diff(breaks)[:, None] * s[None, :]).ravel()


def _saturation(
    solution: OCPSolution, lower: np.ndarray, upper: np.ndarray, tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """(pattern, bounded): per control (rows) and interval, +1 at its upper bound, -1 at its lower
    bound (within ``tolerance`` x its range), 0 between them; and per control, whether it has
    finite bounds (the pattern of the others is 0)."""
    U = np.asarray(solution.values["U"], dtype=float)  # nu x N
    lo, hi = np.asarray(lower, dtype=float)[:, None], np.asarray(upper, dtype=float)[:, None]
    bounded = (np.isfinite(lo) & np.isfinite(hi) & (hi > lo))[:, 0]
    span = np.where(bounded[:, None], hi - lo, 1.0)
    pattern = np.where(U >= hi - tolerance * span, 1, np.where(U <= lo + tolerance * span, -1, 0))
    return np.where(bounded[:, None], pattern, 0), bounded


def switch_phases(
    solution: OCPSolution, lower: np.ndarray, upper: np.ndarray, tolerance: float = 1e-3
) -> np.ndarray | None:
    """Per interval, the number of its phase: the runs of intervals in which every control with
    finite bounds stays at its upper bound, at its lower bound, or between them (within
    ``tolerance`` x its range); None when the whole mesh is one phase."""
    pattern = _saturation(solution, lower, upper, tolerance)[0]
    if pattern.shape[1] < 2:
        return None
    change = np.any(pattern[:, 1:] != pattern[:, :-1], axis=0)
    groups = np.concatenate([[0], np.cumsum(change)]).astype(np.int64)
    return None if groups[-1] == 0 else groups


def off_bounds(
    solution: OCPSolution,
    lower: np.ndarray,
    upper: np.ndarray,
    tolerance: float = 1e-3,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """Per interval, whether a control with finite bounds is off them (by more than ``tolerance``
    x its range): an interior or singular arc, or an interval that holds a switch. A control
    without finite bounds is never on them: every interval, when there is one. ``mask``: the
    controls considered (default: all)."""
    pattern, bounded = _saturation(solution, lower, upper, tolerance)
    mask = np.ones(len(bounded), dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    return np.any(pattern[bounded & mask] == 0, axis=0) | bool(not bounded[mask].all())


def uniform_fractions(n: int) -> np.ndarray:
    return np.full(n, 1.0 / n)
