"""Tasks: from a Problem and its Robot to an OCP, and nothing else.

The planning pipeline is in :mod:`planner.planning`, the initial guesses in
:mod:`planner.guesses`, the book's planners that need no OCP in :mod:`planner.methods`. The old
names of this package (``plan``, ``rewinding``, ``rest_to_rest``, ...) still import from here for
one release, with a ``DeprecationWarning``.
"""

from __future__ import annotations

import importlib
import warnings

from .boundary import BoundaryValue
from .build import TaskOCP, build_ocp
from .end_effector import EndPointTarget
from .entries import StateBound
from .robot_from_problem import load_robot
from .torque_states import with_torque_states

_MOVED = {
    "plan": "planner.planning",
    "PlanResult": "planner.planning",
    "SmoothPlan": "planner.planning",
    "smooth_rest_to_rest": "planner.planning",
    "RewindingResult": "planner.guesses.rewinding",
    "rewinding": "planner.guesses.rewinding",
    "FlatnessPlan": "planner.methods.flatness",
    "rest_to_rest": "planner.methods.flatness",
    "seed002_plan": "planner.methods.flatness",
}


def __getattr__(name: str):
    if name in _MOVED:
        warnings.warn(
            f"planner.tasks.{name} moved to {_MOVED[name]}.{name}", DeprecationWarning, stacklevel=2
        )
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module 'planner.tasks' has no attribute {name!r}")


__all__ = [
    "BoundaryValue",
    "EndPointTarget",
    "StateBound",
    "TaskOCP",
    "build_ocp",
    "load_robot",
    "with_torque_states",
]
