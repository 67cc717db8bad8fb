"""planner: optimal-control trajectory planning for underactuated manipulators.

Pinocchio computes the dynamics of any URDF, CasADi turns them into direct-collocation and NMPC
problems, and an independent Pinocchio plant verifies the results in closed loop.

    import planner
    problem = planner.Problem.from_yaml("problems/spong_acrobot_min_time.yaml")
    result = planner.plan(problem)          # a verified planner.Trajectory in result.trajectory
"""

from importlib import import_module

from ._version import __version__
from .errors import (
    InputError,
    PlannerError,
    PlanningError,
    ProblemError,
    RobotError,
    SimulationError,
    SolveError,
)

# The public names load their modules on first use (PEP 562): `planner validate` and other light
# commands then start without importing the solver stack.
_LAZY = {
    "robots": (".robots", None),
    "CheckReport": (".checking", "CheckReport"),
    "check": (".checking", "check"),
    "PlanResult": (".planning", "PlanResult"),
    "plan": (".planning", "plan"),
    "Problem": (".problem", "Problem"),
    "JointProperties": (".robot", "JointProperties"),
    "Robot": (".robot", "Robot"),
    "Trajectory": (".trajectory", "Trajectory"),
}


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module 'planner' has no attribute {name!r}")
    module, attribute = _LAZY[name]
    value = import_module(module, __name__)
    value = value if attribute is None else getattr(value, attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "CheckReport",
    "InputError",
    "JointProperties",
    "PlanResult",
    "PlannerError",
    "PlanningError",
    "Problem",
    "ProblemError",
    "Robot",
    "RobotError",
    "SimulationError",
    "SolveError",
    "Trajectory",
    "__version__",
    "check",
    "plan",
    "robots",
]
