"""Seed 003's planner: a chain of A and P segments through the free constrained configuration
space of an arm whose passive joints all have brakes.

- **A** (every brake on): the actuated joints move, the passive joints stay where they are;
- **P_p** (the brake of passive joint p released, the others on): joint p moves through the
  dynamic coupling and the actuated joints follow the first-order curve of mode P,
  M_pp dq_p + M_pa dq_a = 0 (:mod:`planner.methods.brakes`; the least-norm dq_a where several
  actuated joints share the motion; the held joints' rows are taken by their brakes).

The search is A* over a lattice of joint-space steps of one size: an A move steps one actuated
joint by +-step, a P_p move steps q_p by +-step and the actuated joints by the curve's
displacement (RK4, two stages per step), so the passive joints stay on the lattice of the start
and the actuated joints drift off it (states are visited once per lattice cell and mode). A move
is free when ``free`` accepts its end and its midpoint (the moves of a state tested in one
call). The cost is the joint-space length plus ``switch_cost`` per change of mode (a brake
event); the heuristic, the straight distance to the goal, never overestimates it. The goal is
reached by a last A move where every passive joint is at its goal angle and the actuated joints
are within a step of theirs.

A given ``sequence`` of modes (e.g. ``["P", "A", "P"]`` for one passive joint) restricts the
search to chains with exactly those segments in that order (a segment may be empty only where
two equal modes would meet).

The chain is geometry: where the arm is in each segment, not when. The OCP with the chain's
modes (``task.modes``) gives it its time law under the exact dynamics, which depart from the
first-order curve (:func:`planner.methods.brakes.exact_response`).
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..robot import Robot

Mode = str
"""``"A"``, or the name of the released passive joint."""


@dataclass(frozen=True)
class Segment:
    """One segment of a chain: its mode and the configurations along it (rows, [rad])."""

    mode: Mode
    path: np.ndarray

    @property
    def length(self) -> float:
        return float(np.sum(np.linalg.norm(np.diff(self.path, axis=0), axis=1)))


@dataclass(frozen=True)
class Chain:
    """A chain of segments from start to goal, and what the search took."""

    segments: list[Segment]
    expanded: int

    @property
    def modes(self) -> list[Mode]:
        return [s.mode for s in self.segments]

    @property
    def events(self) -> int:
        """Brake events along the chain: the mode changes between its segments."""
        return sum(1 for a, b in itertools.pairwise(self.modes) if a != b)

    def task_modes(self, braked: Sequence[str]) -> dict[str, list[str]]:
        """``task.modes`` of the chain: per braked joint, P in the segments that release it."""
        return {j: ["P" if m == j else "A" for m in self.modes] for j in braked}


def curve_step(robot: Robot, q: np.ndarray, p: int, actuated: np.ndarray, dq_p: float) -> np.ndarray:
    """The configuration after q_p moves by dq_p [rad] along the first-order curve of mode P
    (classical RK4 in q_p, two stages of dq_p / 2)."""

    def rate(x: np.ndarray) -> np.ndarray:
        M = robot.mass_matrix_numeric(x)
        out = np.zeros(len(x))
        out[p] = 1.0
        out[actuated] = -np.linalg.lstsq(M[[p]][:, actuated], M[[p], p], rcond=None)[0]
        return out

    x, h = np.asarray(q, dtype=float).copy(), 0.5 * dq_p
    for _ in range(2):
        k1 = rate(x)
        k2 = rate(x + 0.5 * h * k1)
        k3 = rate(x + 0.5 * h * k2)
        k4 = rate(x + h * k3)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


# Longer than 80 lines: one A* loop whose moves, sequence bookkeeping and goal test share its
# state; split, the pieces would pass the same ten variables around.
def search_chain(
    robot: Robot,
    braked: Sequence[str],
    start: np.ndarray,
    goal: np.ndarray,
    free: Callable[[np.ndarray], np.ndarray],
    *,
    step: float = np.radians(5.0),
    switch_cost: float = 0.5,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
    sequence: Sequence[Mode] | None = None,
    max_expansions: int = 200_000,
) -> Chain | None:
    """The cheapest chain from ``start`` to ``goal`` (see the module docstring), or None when no
    chain within the bounds and ``max_expansions`` reaches it.

    Args:
        braked: the passive joints, every one with a brake (in any order).
        free: rows of configurations -> whether each is collision-free.
        step: the lattice step [rad]; each passive joint's step is adjusted so that its goal lies
            on its lattice (a whole number of steps from the start).
        lower, upper: joint bounds [rad] (default: none).
        sequence: the modes of the segments in order (``"A"`` or a passive joint's name).

    Raises:
        InputError: an unbraked passive joint, an actuated joint in ``braked``, or a start or
            goal that is not free.
    """
    names = robot.joint_names
    if sorted(braked) != sorted(robot.passive):
        raise InputError(
            f"A/P chain: every passive joint needs a brake; passive {robot.passive}, braked {list(braked)}"
        )
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    for label, q, ok in zip(("start", "goal"), (start, goal), free(np.vstack([start, goal])), strict=True):
        if not ok:
            raise InputError(f"A/P chain: the {label} configuration {np.round(q, 6).tolist()} is not free")
    actuated = np.array([names.index(j) for j in robot.actuated])
    passive = {j: names.index(j) for j in braked}
    steps = np.full(len(names), float(step))
    for i in passive.values():
        span = goal[i] - start[i]
        if abs(span) > 1e-12:
            steps[i] = abs(span) / max(1, round(abs(span) / step))
    lower = np.full(len(names), -np.inf) if lower is None else np.asarray(lower, dtype=float)
    upper = np.full(len(names), np.inf) if upper is None else np.asarray(upper, dtype=float)
    modes: list[Mode] = ["A", *braked]
    sequence = list(sequence) if sequence is not None else None
    if sequence is not None and any(m not in modes for m in sequence):
        raise InputError(f"A/P chain: modes {sequence} name joints outside {modes}")

    def cell(q: np.ndarray) -> tuple:
        return tuple(np.round((q - start) / steps).astype(int).tolist())

    def moves(q: np.ndarray, mode: Mode) -> list[np.ndarray]:
        out = []
        if mode == "A":
            for i in actuated:
                for sign in (1.0, -1.0):
                    x = q.copy()
                    x[i] += sign * steps[i]
                    out.append(x)
        else:
            p = passive[mode]
            for sign in (1.0, -1.0):
                out.append(curve_step(robot, q, p, actuated, sign * steps[p]))
        return [x for x in out if np.all(x >= lower) and np.all(x <= upper)]

    counter = itertools.count()
    first = [(0, m) for m in modes] if sequence is None else [(0, sequence[0])]
    frontier = [
        (float(np.linalg.norm(goal - start)), next(counter), 0.0, start, phase, m, None) for phase, m in first
    ]
    parents: dict = {}
    done: set = set()
    expanded = 0
    while frontier and expanded < max_expansions:
        _, _, g, q, phase, mode, parent = heapq.heappop(frontier)
        key = (cell(q), phase, mode)
        if key in done:
            continue
        done.add(key)
        parents[key] = (parent, q, mode)
        expanded += 1
        near = all(abs(q[i] - goal[i]) < 1e-9 for i in passive.values()) and np.all(
            np.abs(q[actuated] - goal[actuated]) <= steps[actuated] + 1e-12
        )
        last = (
            sequence is None
            or phase == len(sequence) - 1
            or (phase == len(sequence) - 2 and sequence[-1] == "A")
        )
        if near and last and (mode == "A" or np.allclose(q, goal)):
            mid = 0.5 * (q + goal)
            if np.allclose(q, goal) or free(np.vstack([mid, goal])).all():
                return _chain(parents, key, goal, expanded)
        options = [(phase, mode)]
        if sequence is None:
            options += [(0, m) for m in modes if m != mode]
        elif phase + 1 < len(sequence):
            options.append((phase + 1, sequence[phase + 1]))
        candidates = [
            (next_phase, next_mode, x)
            for next_phase, next_mode in options
            for x in moves(q, next_mode)
            if (cell(x), next_phase, next_mode) not in done
        ]
        if not candidates:
            continue
        ends = np.array([x for _, _, x in candidates])
        ok = free(np.vstack([0.5 * (q + ends), ends])).reshape(2, -1).all(axis=0)  # one call a node
        for (next_phase, next_mode, x), clear in zip(candidates, ok, strict=True):
            if not clear:
                continue
            gx = g + (switch_cost if next_mode != mode else 0.0) + float(np.linalg.norm(x - q))
            heapq.heappush(
                frontier,
                (gx + float(np.linalg.norm(goal - x)), next(counter), gx, x, next_phase, next_mode, key),
            )
    return None


def _chain(parents: dict, key, goal: np.ndarray, expanded: int) -> Chain:
    points: list[tuple[np.ndarray, Mode]] = []
    while key is not None:
        parent, q, mode = parents[key]
        points.append((q, mode))
        key = parent
    points.reverse()
    segments: list[Segment] = []
    # a point's mode is the mode of the move that reached it; the start takes the first move's
    for i, (q, mode) in enumerate(points):
        if i == 0:
            continue
        if segments and segments[-1].mode == mode:
            segments[-1] = Segment(mode, np.vstack([segments[-1].path, q]))
        else:
            segments.append(Segment(mode, np.vstack([points[i - 1][0], q])))
    if not np.allclose(points[-1][0], goal):
        if segments and segments[-1].mode == "A":
            segments[-1] = Segment("A", np.vstack([segments[-1].path, goal]))
        else:
            segments.append(Segment("A", np.vstack([points[-1][0], goal])))
    return Chain(segments, expanded)
