"""Tasks: from a Problem to an OCP, the book's methods (rewinding), and the planning pipeline."""

from .build import TaskOCP, build_ocp, load_robot
from .flatness import FlatnessPlan, rest_to_rest, seed002_plan
from .pipeline import PlanResult, plan
from .rewinding import RewindingResult, rewinding
from .smooth import SmoothPlan, smooth_rest_to_rest

__all__ = [
    "FlatnessPlan",
    "PlanResult",
    "RewindingResult",
    "SmoothPlan",
    "TaskOCP",
    "build_ocp",
    "load_robot",
    "plan",
    "rest_to_rest",
    "rewinding",
    "seed002_plan",
    "smooth_rest_to_rest",
]
