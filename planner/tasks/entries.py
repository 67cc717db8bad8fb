"""State entries of a task: the schema's number | ``free`` | ``{min, max}`` | ``{value, wrap}``,
by joint name, as a list or one value for all, interpreted as bounds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ProblemError
from ..problem import Bounded, EntryField


@dataclass
class StateBound:
    """One state entry: fixed value (maybe modulo 2 pi), bounds, or free [rad or rad/s]."""

    value: float | None = None
    lower: float = -math.inf
    upper: float = math.inf
    wrap: bool = False


Entry = StateBound
"""The former name of :class:`StateBound`."""


def parse_entries(
    field: EntryField | None, names: list[str], default: float | None, where: str
) -> list[StateBound]:
    """Per-joint entries from a problem field (mapping by name, list, or one value)."""
    if field is None:
        raw = [default if default is not None else "free"] * len(names)
    elif isinstance(field, dict):
        unknown = [k for k in field if k not in names]
        if unknown:
            raise ProblemError(f"field '{where}.{unknown[0]}': unknown joint; joints are {names}")
        raw = [field.get(n, default if default is not None else "free") for n in names]
    elif isinstance(field, list):
        if len(field) != len(names):
            raise ProblemError(
                f"field '{where}': expected {len(names)} entries (joints {names}), got {len(field)}"
            )
        raw = list(field)
    else:
        raw = [field] * len(names)
    return [_entry(value) for value in raw]


def _entry(value) -> StateBound:
    if value == "free":
        return StateBound()
    if isinstance(value, Bounded):
        if value.value is not None:
            return StateBound(value=value.value, lower=value.value, upper=value.value, wrap=value.wrap)
        lo = -math.inf if value.min is None else value.min
        hi = math.inf if value.max is None else value.max
        return StateBound(lower=lo, upper=hi)
    v = float(value)
    return StateBound(value=v, lower=v, upper=v)


def bounds_of(entries: list[StateBound]) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the entries (a wrapped entry is unbounded: its constraint is
    :func:`planner.tasks.boundary.wrap_constraints`)."""
    lo = np.array([-np.inf if e.wrap else e.lower for e in entries])
    hi = np.array([np.inf if e.wrap else e.upper for e in entries])
    return lo, hi


def guess_point(entries: list[StateBound]) -> np.ndarray:
    """A point for initial guesses: the fixed value, else the middle of finite bounds, else the
    finite bound, else 0."""
    out = []
    for e in entries:
        if e.value is not None:
            out.append(e.value)
        elif np.isfinite(e.lower) and np.isfinite(e.upper):
            out.append(0.5 * (e.lower + e.upper))
        elif np.isfinite(e.lower):
            out.append(e.lower)
        elif np.isfinite(e.upper):
            out.append(e.upper)
        else:
            out.append(0.0)
    return np.array(out)
