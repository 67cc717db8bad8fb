"""Boundary conditions: the initial and final state entries and their modulo-2-pi constraints."""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from ..errors import ProblemError
from ..ocp import Constraint
from ..problem import Problem
from .entries import StateBound, parse_entries


class BoundaryValue(NamedTuple):
    """A fixed, non-wrapped state entry at one end of the horizon."""

    at: str
    """``initial`` or ``final``."""
    index: int
    """Index in x = [q; v]."""
    value: float
    """[rad or rad/s]."""


def boundary_entries(problem: Problem, names: list[str]) -> tuple[list[StateBound], list[StateBound]]:
    """The initial and final entries of x = [q; v] (velocities default to rest)."""
    task = problem.task
    q0 = parse_entries(task.initial.q, names, None, "task.initial.q")
    v0 = parse_entries(task.initial.v, names, 0.0, "task.initial.v")
    qT = parse_entries(task.final.q, names, None, "task.final.q")
    vT = parse_entries(task.final.v, names, 0.0, "task.final.v")
    initial, final = q0 + v0, qT + vT
    nq = len(names)
    for kind, entries in (("initial", initial), ("final", final)):
        if any(e.wrap for e in entries[nq:]):
            raise ProblemError(f"field 'task.{kind}.v': wrap applies to angles only")
    return initial, final


def wrap_constraints(entries: list[StateBound], x: ca.SX, name: str) -> list[Constraint]:
    """q = q* + 2 pi k for the wrapped entries, as sin(q - q*) = 0 and cos(q - q*) >= 0 (smooth
    and well conditioned)."""
    idx = [i for i, e in enumerate(entries) if e.wrap]
    if not idx:
        return []
    target = np.array([entries[i].value for i in idx])
    d = x[idx] - ca.DM(target)
    g = ca.vertcat(ca.sin(d), ca.cos(d))
    n = len(idx)
    return [
        Constraint(
            ca.Function(name, [x], [g]),
            np.r_[np.zeros(n), np.zeros(n)],
            np.r_[np.zeros(n), np.full(n, np.inf)],
            name,
        )
    ]


def fixed_values(initial: list[StateBound], final: list[StateBound]) -> list[BoundaryValue]:
    """The fixed, non-wrapped entries, which verification checks."""
    out = [
        BoundaryValue("initial", i, e.value)
        for i, e in enumerate(initial)
        if e.value is not None and not e.wrap
    ]
    out += [
        BoundaryValue("final", i, e.value) for i, e in enumerate(final) if e.value is not None and not e.wrap
    ]
    return out
